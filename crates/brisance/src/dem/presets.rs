//! Soil presets: dry and saturated sand for the buried-charge case
//! (docs/validation/buried-charge.md section 2). The seed paper (Teng 2016) documents only
//! that its results were insensitive to the contact stiffness and to friction or damping
//! above 0.3, and that wet sand had a reduced friction and a larger density; every number
//! below is therefore a reconstructed baseline, each with its reason in `source`.

use super::contact::{
    Cohesion, ContactModel, Damping, LinearStiffness, Normal, Rolling, Tangential,
    TangentialStiffness,
};
use super::SphereMaterial;

/// A soil: the grain material, the sphere-sphere law, the laws against the sand box walls
/// and against a plate, and the bulk density the sphere density is usually scaled to.
#[derive(Debug, Clone, PartialEq)]
pub struct SoilPreset {
    pub name: &'static str,
    /// Grain E and nu; the density is the sphere density of docs/validation/buried-charge.md
    /// section 2 (the soil mass over the sphere volume of the 600 mm box at a packing
    /// fraction of 0.60).
    pub material: SphereMaterial,
    pub contact: ContactModel,
    pub box_wall: ContactModel,
    pub plate: ContactModel,
    /// Bulk density of the soil, kg/m^3.
    pub bulk_density: f64,
    pub source: &'static str,
}

fn law(friction: f64, rolling: f64, sfp: f64) -> ContactModel {
    ContactModel {
        normal: Normal::Linear(LinearStiffness::Bulk { normk: 0.01 }),
        damping: Damping::CriticalFraction {
            normal: 0.5,
            tangential: 0.5,
        },
        tangential: Tangential::History {
            stiffness: TangentialStiffness::Ratio(2.0 / 7.0),
            friction_static: friction,
            friction_dynamic: friction,
            decay: 0.0,
        },
        rolling: if rolling > 0.0 {
            Rolling::ConstantTorque {
                coefficient: rolling,
            }
        } else {
            Rolling::None
        },
        cohesion: Cohesion::None,
        tension: false,
        stiffness_scale: sfp,
    }
}

const SOURCE_COMMON: &str = "NORMK 0.01 and SHEARK 2/7: the LS-DYNA defaults \
     (*CONTROL_DISCRETE_ELEMENT); NDAMP = TDAMP 0.5: above the seed's 0.3 insensitivity \
     threshold (a head-on restitution of about 0.30 with the clipped normal force, 0.16 \
     without the clip) [reconstructed]; FRICR: no documented value (wet 0.1 \
     [reconstructed], dry 0.3 from its angle of repose); grain E 70 GPa, nu 0.2: typical quartz-sand values \
     [reconstructed], so K = 38.9 GPa; no capillary force (CAP = 0) [reconstructed]; \
     DEM-plate: friction 0.3, SFP 1, no rolling resistance [reconstructed]; \
     docs/validation/buried-charge.md section 2";

/// Dry sand: grain density 2700 kg/m^3, bulk 1620 kg/m^3 (porosity 0.40), friction 0.5.
pub fn sand_dry() -> SoilPreset {
    SoilPreset {
        name: "sand_dry",
        material: SphereMaterial {
            density: 2700.0,
            youngs_modulus: 70e9,
            poisson_ratio: 0.2,
        },
        contact: law(0.5, 0.3, 1.0),
        box_wall: law(0.5, 0.0, 1.0),
        plate: law(0.3, 0.0, 1.0),
        bulk_density: 1620.0,
        source: "dry sand. FRICS = FRICD 0.5 (spheres and box walls) [reconstructed]; \
                 FRICR 0.3, calibrated to an angle of repose of 31.5 deg (brisance repose, \
                 decision D29; 30-35 deg is typical of dry sand); \
                 grain density 2700 kg/m^3 [seed]; bulk 1620 kg/m^3 (porosity 0.40) \
                 [reconstructed, typical]. See also the common note.",
    }
}

/// Saturated sand: the dry procedure with friction 0.1 and the pore water's mass in the
/// spheres: sphere density 3370 kg/m^3, bulk 2020 kg/m^3.
pub fn sand_wet() -> SoilPreset {
    SoilPreset {
        name: "sand_wet",
        material: SphereMaterial {
            density: 3370.0,
            youngs_modulus: 70e9,
            poisson_ratio: 0.2,
        },
        contact: law(0.1, 0.1, 1.0),
        box_wall: law(0.1, 0.0, 1.0),
        plate: law(0.3, 0.0, 1.0),
        bulk_density: 2020.0,
        source: "saturated sand: reduced friction and larger density [seed]. FRICS = FRICD 0.1 \
                 (spheres and box walls; sensitivity 0.05-0.2) [reconstructed]; bulk 2020 \
                 kg/m^3, pores filled with water [reconstructed, typical]; sphere density \
                 3370 kg/m^3 = 1093 kg of wet soil over the spheres of the 600 mm box \
                 (docs/validation/buried-charge.md section 2). See also the common note.",
    }
}

/// A preset by name (`sand_dry`, `sand_wet`), with the note common to both.
pub fn preset(name: &str) -> Option<(SoilPreset, &'static str)> {
    match name {
        "sand_dry" => Some((sand_dry(), SOURCE_COMMON)),
        "sand_wet" => Some((sand_wet(), SOURCE_COMMON)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contact::{Body, Pair};

    /// The stiffness docs/validation/buried-charge.md section 2 quotes: k_n about 1.1e6 N/m
    /// for two 5.5 mm spheres.
    #[test]
    fn sand_stiffness_as_quoted() {
        let p = sand_dry();
        let m = p.material;
        let b = Body {
            radius: 5.5e-3,
            mass: 1.0,
            inertia: 1.0,
            youngs_modulus: m.youngs_modulus,
            poisson_ratio: m.poisson_ratio,
        };
        let k = 0.01 * Pair::new(&b, &b).bulk_radius;
        assert!((k / 1.07e6 - 1.0).abs() < 0.01, "{k}");
        assert!(preset("sand_wet").is_some() && preset("clay").is_none());
        assert_eq!(sand_wet().contact.damping_ratios(), (0.5, 0.5));
    }
}

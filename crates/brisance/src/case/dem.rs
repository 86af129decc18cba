//! The `[dem]` section: the soil preset filled in, the contact laws built from the preset's
//! keywords and the case's overrides, and validation with the key and the allowed range.

use super::{check, range, Dem, Domain, Invalid};
use crate::dem::{preset, ContactModel};

/// The three contact laws of a case's soil (spheres, box walls, plate), the preset's
/// keywords overridden by the case's.
pub struct SoilLaws {
    pub contact: ContactModel,
    pub box_contact: ContactModel,
    pub plate_contact: ContactModel,
}

fn merged(base: &ContactModel, over: &toml::Table, key: &str) -> Result<ContactModel, Invalid> {
    let mut t = base.keywords();
    for (k, v) in over {
        t.insert(k.clone(), v.clone());
    }
    ContactModel::from_keywords(&t).map_err(|m| {
        // the law's messages start with "contact.KEY: ..."
        let (k, rest) = m.split_once(':').unwrap_or(("", &m));
        let k = k.strip_prefix("contact.").unwrap_or(k);
        let path = if k.is_empty() || k.contains(' ') {
            format!("dem.{key}")
        } else {
            format!("dem.{key}.{k}")
        };
        (path, rest.trim().to_string())
    })
}

/// The laws of the case (its preset's, with its overrides).
pub fn soil_laws(d: &Dem) -> Result<SoilLaws, Invalid> {
    let p = match preset(&d.preset) {
        Some((p, _)) => p,
        None => crate::dem::sand_dry(), // "user": the keyword defaults over dry sand's
    };
    Ok(SoilLaws {
        contact: merged(&p.contact, &d.contact, "contact")?,
        box_contact: merged(&p.box_wall, &d.box_contact, "box_contact")?,
        plate_contact: merged(&p.plate, &d.plate_contact, "plate_contact")?,
    })
}

/// Fill the preset's values that the case does not give, so that the resolved case shows
/// every value used (the contact laws with every keyword spelt out).
pub(super) fn fill_dem(d: &mut Dem) {
    if let Some((p, _)) = preset(&d.preset) {
        d.youngs_modulus.get_or_insert(p.material.youngs_modulus);
        d.poisson_ratio.get_or_insert(p.material.poisson_ratio);
        d.bulk_density.get_or_insert(p.bulk_density);
    }
    if let Ok(l) = soil_laws(d) {
        d.contact = l.contact.keywords();
        d.box_contact = l.box_contact.keywords();
        d.plate_contact = l.plate_contact.keywords();
    }
}

pub(super) fn validate_dem(d: &Dem, domain: &Domain) -> Result<(), Invalid> {
    check(
        d.preset == "user" || preset(&d.preset).is_some(),
        "dem.preset",
        format!(
            "`{}` is not a soil preset: allowed \"sand_dry\", \"sand_wet\" or \"user\"",
            d.preset
        ),
    )?;
    let get = |v: Option<f64>, k: &str| -> Result<f64, Invalid> {
        v.ok_or((
            format!("dem.{k}"),
            "missing (needed with preset = \"user\")".into(),
        ))
    };
    let e = get(d.youngs_modulus, "youngs_modulus")?;
    let nu = get(d.poisson_ratio, "poisson_ratio")?;
    let rho = get(d.bulk_density, "bulk_density")?;
    range("dem.youngs_modulus", e, 0.0, f64::INFINITY, true, "Pa")?;
    range("dem.poisson_ratio", nu, -1.0, 0.5, true, "")?;
    check(nu < 0.5, "dem.poisson_ratio", "must be < 0.5")?;
    range("dem.bulk_density", rho, 0.0, 1e5, true, "kg/m^3")?;
    let s = &d.soil;
    for k in 0..3 {
        check(
            s.max[k] > s.min[k],
            format!("dem.soil.max.{k}"),
            format!(
                "the soil box max {:?} must exceed its min {:?}",
                s.max, s.min
            ),
        )?;
        check(
            s.min[k] >= domain.min[k] && s.max[k] <= domain.max[k],
            "dem.soil",
            format!(
                "the soil box {:?}..{:?} must lie inside the domain {:?}..{:?}",
                s.min, s.max, domain.min, domain.max
            ),
        )?;
    }
    let edge = (0..3)
        .map(|k| s.max[k] - s.min[k])
        .fold(f64::INFINITY, f64::min);
    range(
        "dem.radius",
        d.radius,
        0.0,
        0.25 * edge,
        true,
        "m (a quarter of the soil box's smallest edge at most)",
    )?;
    range("dem.radius_spread", d.radius_spread, 0.0, 0.5, false, "")?;
    range(
        "dem.packing_friction",
        d.packing_friction,
        0.0,
        10.0,
        false,
        "",
    )?;
    range(
        "dem.packing_gravity_factor",
        d.packing_gravity_factor,
        1.0,
        1000.0,
        false,
        "(times dem.gravity)",
    )?;
    range(
        "dem.gas_contact_margin",
        d.gas_contact_margin,
        0.0,
        d.radius,
        false,
        "m (dem.radius at most)",
    )?;
    for (k, g) in d.gravity.iter().enumerate() {
        check(g.is_finite(), format!("dem.gravity.{k}"), "must be finite")?;
    }
    soil_laws(d)?;
    Ok(())
}

//! The `[dem]` table of the case file: the soil as discrete element spheres (docs/dem-model.md):
//! its preset, the box it fills, the packing to load, and the contact laws.

use crate::geometry::Vec3;
use crate::units::*;
use serde::{Deserialize, Serialize};

/// The soil: spheres of one grain material filling a box up to its top face.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dem {
    /// "sand_dry" or "sand_wet" (docs/dem-model.md, with their sources), or "user" with
    /// every value given.
    #[serde(default = "sand_dry")]
    pub preset: String,
    /// Grain elastic constants (those the contact stiffness is built from).
    #[serde(
        default,
        deserialize_with = "de_opt_pressure",
        skip_serializing_if = "Option::is_none"
    )]
    pub youngs_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Bulk density of the soil. The sphere density is scaled so that the spheres' mass is
    /// this density times the soil volume (the box less the charges in it), as the seed does.
    #[serde(
        default,
        deserialize_with = "de_opt_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub bulk_density: Option<f64>,
    /// The soil box: sand from its bottom up to its top face (the sand surface).
    pub soil: SoilBox,
    /// Rigid frictional walls on the bottom and the four sides of the soil box (the sand
    /// box of the experiment).
    #[serde(default = "yes")]
    pub box_walls: bool,
    /// A packing written by `brisance pack` (sphere centres and radii), relative to the case
    /// file. `brisance run` needs it; `brisance pack` writes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packing: Option<String>,
    /// Mean sphere radius of a new packing.
    #[serde(default = "radius", deserialize_with = "de_length")]
    pub radius: f64,
    /// Half-width of the uniform radius distribution, as a fraction of the mean.
    #[serde(default = "spread")]
    pub radius_spread: f64,
    /// Friction of the deposition while packing (low, to reach a dense packing); the
    /// preset's friction is restored for the final settling.
    #[serde(default = "packing_friction")]
    pub packing_friction: f64,
    /// Gravity of the deposition while packing, as a multiple of `gravity` (1 to 1000);
    /// the pile is unloaded back to `gravity` before the cut and the final settling. A
    /// larger one packs faster: the fall and the creep to rest shorten by its square root.
    /// The overlaps grow with it (at 100, the 11 mm box packed 3% denser than at 1;
    /// docs/soil-coupling.md section 5).
    #[serde(default = "packing_gravity_factor")]
    pub packing_gravity_factor: f64,
    /// Added to a sphere's radius for its contacts with gas particles (0: a gas particle
    /// is a point against a sphere, decision D22). Set to the explosive particles'
    /// reconstruction radius for the physics.md reading |x - X| < r + R.
    #[serde(default, deserialize_with = "de_length")]
    pub gas_contact_margin: f64,
    /// m/s^2, plain numbers.
    #[serde(default = "gravity")]
    pub gravity: Vec3,
    /// Contact-law keywords (docs/dem-model.md) that override the preset's: between
    /// spheres, against the soil box walls, and against shell parts.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub contact: toml::Table,
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub box_contact: toml::Table,
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub plate_contact: toml::Table,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoilBox {
    #[serde(deserialize_with = "de_length3")]
    pub min: Vec3,
    #[serde(deserialize_with = "de_length3")]
    pub max: Vec3,
}

fn sand_dry() -> String {
    "sand_dry".into()
}
fn yes() -> bool {
    true
}
fn radius() -> f64 {
    5.5e-3
}
fn spread() -> f64 {
    0.1
}
fn packing_friction() -> f64 {
    0.1
}
fn packing_gravity_factor() -> f64 {
    1.0
}
fn gravity() -> Vec3 {
    [0.0, 0.0, -9.81]
}

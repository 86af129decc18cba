//! What tests/dem_physics.rs and tests/dem_piles.rs share: the grain material of their
//! spheres (2700 kg/m^3, E 70 GPa, nu 0.2: the sand grains of docs/validation/buried-charge.md
//! section 2).
#![allow(dead_code)]

use brisance::dem::SphereMaterial;
use std::f64::consts::PI;

pub const GRAIN: SphereMaterial = SphereMaterial {
    density: 2700.0,
    youngs_modulus: 70e9,
    poisson_ratio: 0.2,
};

/// Mass of a sphere of radius `r` of the grain material, kg.
pub fn sphere_mass(r: f64) -> f64 {
    GRAIN.density * 4.0 / 3.0 * PI * r.powi(3)
}

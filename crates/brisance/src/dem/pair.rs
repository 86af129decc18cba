//! The two sides of a contact and the effective properties the law of `contact.rs` sees:
//! radius, mass, inertia and elastic constants in series (a flat or rigid side drops out by
//! its infinite values), and the constants one grain material gives every sphere pair.

use std::f64::consts::PI;

/// One side of a contact. A flat surface has an infinite radius, a rigid one infinite mass,
/// inertia and Young's modulus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub radius: f64,
    pub mass: f64,
    pub inertia: f64,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
}

impl Body {
    pub fn bulk_modulus(&self) -> f64 {
        self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
    }
    pub fn volume(&self) -> f64 {
        4.0 / 3.0 * PI * self.radius.powi(3)
    }
}

/// `1 / (1/a + 1/b)`: the effective value of two sides in series; an infinite side drops out.
#[inline]
pub fn series(a: f64, b: f64) -> f64 {
    1.0 / (1.0 / a + 1.0 / b)
}

/// The effective properties of two bodies in contact (symmetric in the two).
#[derive(Debug, Clone, Copy)]
pub struct Pair {
    /// Lever arms of the tangential force: the radii (an infinite one is not used).
    pub radius_i: f64,
    pub radius_j: f64,
    /// `R* = R_i R_j / (R_i + R_j)`.
    pub radius: f64,
    /// `m* = M_i M_j / (M_i + M_j)`.
    pub mass: f64,
    /// `1/I_i + 1/I_j`.
    pub inverse_inertia: f64,
    /// `E* = 1 / ((1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j)`.
    pub youngs: f64,
    /// `G* = 1 / ((2 - nu_i)/G_i + (2 - nu_j)/G_j)`.
    pub shear: f64,
    /// `K_i R_i K_j R_j / (K_i R_i + K_j R_j)`.
    pub bulk_radius: f64,
    /// Volume of the smaller body.
    pub volume: f64,
}

/// Constants of one grain material that every sphere pair of a part shares.
#[derive(Debug, Clone, Copy)]
pub struct Grain {
    /// `E / (1 - nu^2) / 2`: `E*` of two grains.
    pub youngs: f64,
    /// `G / (2 - nu) / 2`: `G*` of two grains.
    pub shear: f64,
    pub bulk_modulus: f64,
}

impl Grain {
    pub fn new(youngs_modulus: f64, poisson_ratio: f64) -> Grain {
        let nu = poisson_ratio;
        Grain {
            youngs: 0.5 * youngs_modulus / (1.0 - nu * nu),
            shear: 0.5 * youngs_modulus / (2.0 * (1.0 + nu) * (2.0 - nu)),
            bulk_modulus: youngs_modulus / (3.0 * (1.0 - 2.0 * nu)),
        }
    }
}

impl Pair {
    /// Two spheres of one material (the same values as `Pair::new` up to rounding, with three
    /// divisions instead of fifteen; symmetric in the two bit for bit).
    #[inline]
    pub fn spheres(g: &Grain, a: &Body, b: &Body) -> Pair {
        let radius = a.radius * b.radius / (a.radius + b.radius);
        Pair {
            radius_i: a.radius,
            radius_j: b.radius,
            radius,
            mass: a.mass * b.mass / (a.mass + b.mass),
            inverse_inertia: (a.inertia + b.inertia) / (a.inertia * b.inertia),
            youngs: g.youngs,
            shear: g.shear,
            bulk_radius: g.bulk_modulus * radius,
            volume: 4.0 / 3.0 * PI * a.radius.min(b.radius).powi(3),
        }
    }

    pub fn new(a: &Body, b: &Body) -> Pair {
        let e = |x: &Body| x.youngs_modulus / (1.0 - x.poisson_ratio * x.poisson_ratio);
        let g =
            |x: &Body| x.youngs_modulus / (2.0 * (1.0 + x.poisson_ratio) * (2.0 - x.poisson_ratio));
        Pair {
            radius_i: a.radius,
            radius_j: b.radius,
            radius: series(a.radius, b.radius),
            mass: series(a.mass, b.mass),
            inverse_inertia: 1.0 / a.inertia + 1.0 / b.inertia,
            youngs: series(e(a), e(b)),
            shear: series(g(a), g(b)),
            bulk_radius: series(a.bulk_modulus() * a.radius, b.bulk_modulus() * b.radius),
            volume: a.volume().min(b.volume()),
        }
    }
}

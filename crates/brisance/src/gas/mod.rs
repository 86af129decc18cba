//! Gas particles: air and detonation products as equal-mass particles that carry
//! translational and spin energy and collide elastically (docs/gas-model.md).

pub mod collide;
pub mod part;
pub mod ranks;
pub mod seed;

use crate::geometry::Vec3;
use crate::grid::gather;
use serde::{Deserialize, Serialize};

/// Per-species constants (docs/physics.md section 2.2).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Species {
    pub name: String,
    pub is_air: bool,
    /// Particle mass, kg.
    pub mass: f64,
    pub gamma: f64,
    /// Equilibrium translational fraction of the internal energy, 3(gamma-1)/2.
    pub xi: f64,
    /// Spin degrees of freedom f_s = 2/(gamma-1) - 3.
    pub spin_dof: f64,
    /// Collision diameter, m: sets the collision rate (cross-section pi d^2).
    pub diameter: f64,
    /// Dimensionless co-volume b at `reference_density` (0: ideal gas).
    pub co_volume: f64,
    pub reference_density: f64,
    /// Consistent-Boltzmann displacement of a same-species collision, m (0 without co-volume).
    pub displacement: f64,
    /// Energy an explosive particle receives at activation, J (0 for air).
    pub activation_energy: f64,
}

impl Species {
    pub fn new(name: &str, is_air: bool, mass: f64, gamma: f64) -> Species {
        let xi = 1.5 * (gamma - 1.0);
        Species {
            name: name.to_string(),
            is_air,
            mass,
            gamma,
            xi,
            spin_dof: (2.0 / (gamma - 1.0) - 3.0).max(0.0),
            diameter: 0.0,
            co_volume: 0.0,
            reference_density: 1.0,
            displacement: 0.0,
            activation_energy: 0.0,
        }
    }

    /// Give the species the co-volume `b` at `rho0`, realised as hard spheres whose second
    /// virial coefficient equals `b / n0` (docs/physics.md section 5.2): the collision diameter
    /// follows, and the consistent-Boltzmann displacement equals it.
    pub fn set_co_volume(&mut self, b: f64, rho0: f64) {
        self.co_volume = b;
        self.reference_density = rho0;
        if b > 0.0 {
            let n0 = rho0 / self.mass;
            self.diameter = (3.0 * b / (2.0 * std::f64::consts::PI * n0)).cbrt();
            self.displacement = self.diameter;
        }
    }

    /// Speed of an explosive particle at activation: its translational share xi of the
    /// activation energy (docs/physics.md section 4).
    pub fn activation_speed(&self) -> f64 {
        (2.0 * self.xi * self.activation_energy / self.mass).sqrt()
    }

    /// Enskog factor that makes the collisional virial give the Noble-Abel equation of state
    /// p = n k T / (1 - b rho/rho0) exactly at the local density `rho` of this species.
    #[inline]
    pub fn enskog_factor(&self, rho: f64) -> f64 {
        if self.co_volume == 0.0 {
            return 1.0;
        }
        let eta = (self.co_volume * rho / self.reference_density).min(MAX_EXCLUDED_FRACTION);
        1.0 / (1.0 - eta)
    }
}

/// Cap of b rho/rho0 in the Enskog factor: a cell momentarily denser than rho0/b would
/// otherwise get an infinite collision rate. Reached only in single cells during the burn.
pub const MAX_EXCLUDED_FRACTION: f64 = 0.9;

/// Active gas particles, structure of arrays, kept sorted by collision cell.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Particles {
    pub pos: Vec<Vec3>,
    pub vel: Vec<Vec3>,
    /// Spin (rotational + vibrational) energy, J.
    pub spin: Vec<f64>,
    pub species: Vec<u8>,
    /// Stable identity, for snapshots and per-particle random streams.
    pub id: Vec<u64>,
}

/// Species index that marks a particle to be removed at the next sort.
pub const REMOVED: u8 = u8::MAX;

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    pub fn push(&mut self, x: Vec3, v: Vec3, spin: f64, species: u8, id: u64) {
        self.pos.push(x);
        self.vel.push(v);
        self.spin.push(spin);
        self.species.push(species);
        self.id.push(id);
    }

    /// Put the particles in the order a cell sort returned (`order[k]`: the particle that
    /// goes to place `k`; those it left out are dropped), through `spare`, whose buffers
    /// are reused.
    pub fn permute(&mut self, order: &[u32], spare: &mut Particles) {
        gather(&mut spare.pos, &self.pos, order);
        gather(&mut spare.vel, &self.vel, order);
        gather(&mut spare.spin, &self.spin, order);
        gather(&mut spare.species, &self.species, order);
        gather(&mut spare.id, &self.id, order);
        std::mem::swap(self, spare);
    }
}

/// An explosive particle waiting for the burn front.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Pending {
    pub pos: Vec3,
    pub activation_time: f64,
    pub species: u8,
    pub id: u64,
}

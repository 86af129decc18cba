//! Sensors: patches of the surfaces (a domain face, a rigid wall, a shell part) that sum the
//! normal impulse of the particles that hit them.

use super::surface::Exchange;
use super::DriftTally;
use crate::geometry::{dot, sub, Vec3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SensorTarget {
    /// Domain face 0..6 (x_min, x_max, y_min, ...).
    Face(usize),
    /// Index into the model's walls.
    Wall(usize),
    /// Index into the model's shell parts.
    Part(usize),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SensorDef {
    pub name: String,
    pub target: SensorTarget,
    pub patch: Option<(Vec3, f64)>,
    /// Patch area, m^2.
    pub area: f64,
}

impl SensorDef {
    #[inline]
    pub fn catches(&self, target: SensorTarget, hit: Vec3) -> bool {
        self.target == target
            && self.patch.is_none_or(|(c, r)| {
                let d = sub(hit, c);
                dot(d, d) <= r * r
            })
    }
}

/// Add the normal impulse of a rebound at `x` on `target` to every sensor that catches it.
#[inline]
pub fn book_sensors(
    sensors: &[SensorDef],
    target: SensorTarget,
    x: Vec3,
    e: &Exchange,
    tally: &mut DriftTally,
) {
    for (k, s) in sensors.iter().enumerate() {
        if s.catches(target, x) {
            tally.sensor[k] += e.normal_impulse;
        }
    }
}

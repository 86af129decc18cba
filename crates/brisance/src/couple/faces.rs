//! The faces of the particle domain as surfaces: what each does to a particle that reaches
//! it. The case file names a condition per face (`domain.faces`).

use super::sensors::{book_sensors, SensorDef, SensorTarget};
use super::surface::{Arrival, Contact, Exchange, Meeting, Path, Surface};
use super::{CellLists, DriftTally};
use crate::geometry::Vec3;
use crate::grid::Grid;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaceCondition {
    /// Particles crossing the face are removed (their energy is logged as outflow).
    Free,
    /// Rigid specular wall.
    Reflect,
    /// Same physics as `reflect`: a mirror plane.
    Symmetry,
    /// Free outflow, and ambient air flowing in as through an open boundary to still air
    /// (the Maxwellian inflow flux of the air's ambient state).
    Ambient,
}

impl FaceCondition {
    /// Whether the face reflects particles (a wall or a mirror plane).
    pub fn reflects(self) -> bool {
        matches!(self, FaceCondition::Reflect | FaceCondition::Symmetry)
    }
}

/// The six faces of the particle domain as a surface: items 0..6 are x_min, x_max, y_min,
/// and so on. They are planes along the grid's own faces, so they are found by comparing
/// coordinates, without cell lists.
pub struct DomainFaces<'a> {
    pub lo: Vec3,
    pub hi: Vec3,
    pub faces: &'a [FaceCondition; 6],
    pub sensors: &'a [SensorDef],
}

impl Surface for DomainFaces<'_> {
    fn lists(&self) -> Option<&CellLists> {
        None
    }

    #[inline]
    fn hit(&self, item: u32, path: &Path) -> Option<Contact> {
        let (f, x, d) = (item as usize, path.x, path.d);
        let k = f / 2;
        let e = x[k] + d[k];
        let (beyond, plane, sign) = if f.is_multiple_of(2) {
            (e < self.lo[k], self.lo[k], 1.0)
        } else {
            (e > self.hi[k], self.hi[k], -1.0)
        };
        beyond.then(|| {
            let mut normal = [0.0; 3];
            normal[k] = sign;
            Contact {
                s: ((plane - x[k]) / d[k]).clamp(0.0, 1.0),
                item,
                normal,
                weights: [0.0; 3],
            }
        })
    }

    /// The face the path leaves the domain through first (a path can pass beyond one face
    /// of each axis at most).
    #[inline(always)]
    fn first_hit(
        &self,
        _grid: &Grid,
        _cells: ([usize; 3], [usize; 3]),
        path: &Path,
        _scratch: &mut Vec<u32>,
        best_s: f64,
    ) -> Option<Contact> {
        let (x, d) = (path.x, path.d);
        let mut best: Option<(usize, f64)> = None;
        let mut best_s = best_s;
        for k in 0..3 {
            let e = x[k] + d[k];
            let (f, plane) = if e < self.lo[k] {
                (2 * k, self.lo[k])
            } else if e > self.hi[k] {
                (2 * k + 1, self.hi[k])
            } else {
                continue;
            };
            let s = ((plane - x[k]) / d[k]).clamp(0.0, 1.0);
            if s < best_s {
                best_s = s;
                best = Some((f, s));
            }
        }
        best.map(|(f, s)| {
            let mut normal = [0.0; 3];
            normal[f / 2] = if f.is_multiple_of(2) { 1.0 } else { -1.0 };
            Contact {
                s,
                item: f as u32,
                normal,
                weights: [0.0; 3],
            }
        })
    }

    #[inline]
    fn arrive(&self, c: &Contact, x: &mut Vec3) -> Arrival {
        let f = c.item as usize;
        if matches!(self.faces[f], FaceCondition::Free | FaceCondition::Ambient) {
            return Arrival::Leaves;
        }
        // land exactly on the face
        let k = f / 2;
        x[k] = if f.is_multiple_of(2) {
            self.lo[k]
        } else {
            self.hi[k]
        };
        Arrival::Rebound
    }

    #[inline]
    fn meet(&self, _c: &Contact, _tally: &mut DriftTally, _path_start: usize) -> Meeting {
        Meeting::FIXED
    }

    #[inline]
    fn book(&self, c: &Contact, x: Vec3, _m: f64, e: &Exchange, tally: &mut DriftTally) {
        book_sensors(
            self.sensors,
            SensorTarget::Face(c.item as usize),
            x,
            e,
            tally,
        );
    }

    /// Outside the domain's box.
    #[inline]
    fn blocks(&self, x: Vec3) -> bool {
        !(0..3).all(|k| x[k] >= self.lo[k] && x[k] <= self.hi[k])
    }
}

//! Rigid walls as a surface: fixed shapes of the case (planes, spheres, boxes, cylinders)
//! that reflect the gas specularly and pass their load to the fixed world (and to the
//! sensors on them).

use super::sensors::{book_sensors, SensorDef, SensorTarget};
use super::surface::{Contact, Exchange, Meeting, Path, Surface};
use super::{CellLists, DriftTally};
use crate::geometry::{dot, first_hit, on_gas_side, GasSide, Shape, Vec3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RigidWall {
    pub name: String,
    pub shape: Shape,
    pub gas_side: GasSide,
}

/// Whether a wall's surface passes through the box `lo..hi` (conservatively).
pub fn wall_touches(w: &RigidWall, lo: Vec3, hi: Vec3) -> bool {
    let corners = (0..8).map(|m| {
        [
            if m & 1 == 0 { lo[0] } else { hi[0] },
            if m & 2 == 0 { lo[1] } else { hi[1] },
            if m & 4 == 0 { lo[2] } else { hi[2] },
        ]
    });
    match w.shape {
        Shape::Plane { point, normal } => {
            let (mut neg, mut pos) = (false, false);
            for c in corners {
                let s = dot(crate::geometry::sub(c, point), normal);
                neg |= s <= 0.0;
                pos |= s >= 0.0;
            }
            neg && pos
        }
        Shape::Sphere { center, radius } => {
            // nearest and farthest distance from the centre to the box
            let (mut near, mut far) = (0.0, 0.0);
            for k in 0..3 {
                let a = (lo[k] - center[k]).abs();
                let b = (hi[k] - center[k]).abs();
                let d = if center[k] < lo[k] {
                    lo[k] - center[k]
                } else if center[k] > hi[k] {
                    center[k] - hi[k]
                } else {
                    0.0
                };
                near += d * d;
                far += a.max(b).powi(2);
            }
            near <= radius * radius && far >= radius * radius
        }
        Shape::Box { min, max } => {
            // overlaps the box but is not strictly inside it
            let overlaps = (0..3).all(|k| hi[k] >= min[k] && lo[k] <= max[k]);
            let inside = (0..3).all(|k| lo[k] > min[k] && hi[k] < max[k]);
            overlaps && !inside
        }
        Shape::Cylinder { .. } => true,
    }
}

/// The case's rigid walls, listed by the cells their surfaces pass through.
pub struct WallSet<'a> {
    pub walls: &'a [RigidWall],
    pub lists: &'a CellLists,
    pub sensors: &'a [SensorDef],
}

impl Surface for WallSet<'_> {
    #[inline]
    fn lists(&self) -> Option<&CellLists> {
        (!self.lists.is_empty()).then_some(self.lists)
    }

    #[inline]
    fn hit(&self, item: u32, path: &Path) -> Option<Contact> {
        let wall = &self.walls[item as usize];
        first_hit(&wall.shape, wall.gas_side, path.x, path.d).map(|(s, normal)| Contact {
            s,
            item,
            normal,
            weights: [0.0; 3],
        })
    }

    #[inline]
    fn meet(&self, _c: &Contact, _tally: &mut DriftTally, _path_start: usize) -> Meeting {
        Meeting::FIXED
    }

    #[inline]
    fn book(&self, c: &Contact, x: Vec3, _m: f64, e: &Exchange, tally: &mut DriftTally) {
        book_sensors(
            self.sensors,
            SensorTarget::Wall(c.item as usize),
            x,
            e,
            tally,
        );
    }

    /// On the solid side of some wall. Every wall is asked: a point deep inside a wall's
    /// solid lies in no cell its surface passes through.
    #[inline]
    fn blocks(&self, x: Vec3) -> bool {
        !self
            .walls
            .iter()
            .all(|w| on_gas_side(&w.shape, w.gas_side, x))
    }
}

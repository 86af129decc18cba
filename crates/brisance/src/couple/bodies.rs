//! Rigid bodies as the gas meets them: each body's triangles moving linearly from where
//! they were at the start of the gas step to where the body has taken them by its end (the
//! bodies advance first, as the shells do), and the rebound against the body at the
//! contact point. The body meets a particle with the velocity of its material there at
//! the end of the step, `v + omega x r`, and the effective mass of that point along the
//! normal, `1/M_n = n.n_free / M + (r x n) . I_free^-1 (r x n)` (the free degrees of
//! freedom only); the impulse and its point are booked for the body, which takes them as a
//! kick at its next advance. Momentum and angular momentum of particle and body are then
//! conserved exactly, and so is energy for one hit per body and step.

use super::facets::{segment_crosses, step_off, swept_triangle_hit};
use super::surface::{Arrival, Contact, Exchange, Meeting, Path, Surface};
use super::{CellLists, DriftTally};
use crate::geometry::{add, cross, dot, scale, sub, Vec3};
use crate::grid::Grid;
use crate::rigid::math::solve_free;
use crate::rigid::{Mat3, RigidBody};

/// One body over a gas step.
#[derive(Debug, Clone, Default)]
pub struct BodyFacets {
    pub tris: Vec<[u32; 3]>,
    /// Vertices at the start and the end of the step.
    pub x0: Vec<Vec3>,
    pub x1: Vec<Vec3>,
    /// Mean vertex velocity over the step, (x1 - x0) / dt.
    pub vel: Vec<Vec3>,
    /// The body at the end of the step: centre of mass, velocity, angular velocity.
    pub center: Vec3,
    pub velocity: Vec3,
    pub angular_velocity: Vec3,
    /// Inverse mass on each free translation (0 on the fixed ones), 1/kg.
    pub inv_mass: Vec3,
    /// World inertia about the centre and which rotations are free.
    pub inertia: Mat3,
    pub free_rotations: [bool; 3],
}

impl BodyFacets {
    /// The body `b`, whose vertices were at `x0` at the start of a step of length `dt`
    /// and are at `x1` now.
    pub fn new(b: &RigidBody, tris: &[[u32; 3]], x0: Vec<Vec3>, x1: Vec<Vec3>, dt: f64) -> Self {
        let vel = x0
            .iter()
            .zip(&x1)
            .map(|(a, c)| scale(sub(*c, *a), 1.0 / dt))
            .collect();
        let t = b.dofs().translations();
        let m = b.mass();
        BodyFacets {
            tris: tris.to_vec(),
            x0,
            x1,
            vel,
            center: b.position(),
            velocity: b.velocity(),
            angular_velocity: b.angular_velocity(),
            inv_mass: [0, 1, 2].map(|k| if t[k] { 1.0 / m } else { 0.0 }),
            inertia: b.inertia_world(),
            free_rotations: b.dofs().rotations(),
        }
    }

    /// The box triangle `k` sweeps over the step.
    pub fn swept_box(&self, k: usize) -> (Vec3, Vec3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &i in &self.tris[k] {
            for x in [self.x0[i as usize], self.x1[i as usize]] {
                for a in 0..3 {
                    lo[a] = lo[a].min(x[a]);
                    hi[a] = hi[a].max(x[a]);
                }
            }
        }
        (lo, hi)
    }

    /// The inverse effective mass of the body's point `p` along the unit normal `n`.
    fn inverse_mass_along(&self, p: Vec3, n: Vec3) -> f64 {
        let translation: f64 = (0..3).map(|k| n[k] * n[k] * self.inv_mass[k]).sum();
        let rn = cross(sub(p, self.center), n);
        let rotation =
            solve_free(&self.inertia, self.free_rotations, rn).map_or(0.0, |w| dot(rn, w));
        translation + rotation
    }
}

/// A gas particle's hit on a rigid body in a drift.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct RigidHit {
    /// The body, by its index among the rigid bodies.
    pub body: u32,
    /// Where on the body, m, and the impulse on it, N s.
    pub point: Vec3,
    pub impulse: Vec3,
    /// Kinetic energy the particle gave, J.
    pub work: f64,
}

/// The rigid bodies of one gas step as a surface, their triangles listed by the cells of
/// the boxes they sweep.
#[derive(Default)]
pub struct BodySet {
    pub bodies: Vec<BodyFacets>,
    /// (body, triangle) of each listed item.
    pub ids: Vec<(u32, u32)>,
    pub boxes: Vec<(Vec3, Vec3)>,
    pub lists: CellLists,
}

impl BodySet {
    /// List the bodies' triangles by the cells of `grid` their swept boxes touch.
    pub fn list(&mut self, grid: &Grid) {
        self.ids.clear();
        self.boxes.clear();
        if self.bodies.is_empty() {
            self.lists = CellLists::default();
            return;
        }
        for (b, body) in self.bodies.iter().enumerate() {
            for k in 0..body.tris.len() {
                self.ids.push((b as u32, k as u32));
                self.boxes.push(body.swept_box(k));
            }
        }
        self.lists.build_filled(grid, self.boxes.iter().copied());
    }
}

impl Surface for BodySet {
    #[inline]
    fn lists(&self) -> Option<&CellLists> {
        (!self.lists.is_empty()).then_some(&self.lists)
    }

    #[inline]
    fn hit(&self, item: u32, path: &Path) -> Option<Contact> {
        let (lo, hi) = self.boxes[item as usize];
        if (0..3).any(|a| hi[a] < path.lo[a] || lo[a] > path.hi[a]) {
            return None;
        }
        let (b, k) = self.ids[item as usize];
        let body = &self.bodies[b as usize];
        let [i0, i1, i2] = body.tris[k as usize].map(|i| i as usize);
        let at = |i: usize| add(body.x0[i], scale(body.vel[i], path.theta0));
        let by = |i: usize| scale(body.vel[i], path.tau);
        swept_triangle_hit(
            [at(i0), at(i1), at(i2)],
            [by(i0), by(i1), by(i2)],
            path.x,
            path.d,
        )
        .map(|h| h.contact(item))
    }

    #[inline]
    fn arrive(&self, c: &Contact, x: &mut Vec3) -> Arrival {
        step_off(c, x)
    }

    /// The body's material at the contact, where the body is at the end of the step (the
    /// particle is, to the standoff, on the swept triangle there).
    fn meet(&self, c: &Contact, _tally: &mut DriftTally, _path_start: usize) -> Meeting {
        let body = &self.bodies[self.ids[c.item as usize].0 as usize];
        let p = self.point(c);
        Meeting {
            velocity: add(
                body.velocity,
                cross(body.angular_velocity, sub(p, body.center)),
            ),
            inv_mass: body.inverse_mass_along(p, c.normal),
        }
    }

    fn book(&self, c: &Contact, _x: Vec3, _m: f64, e: &Exchange, tally: &mut DriftTally) {
        tally.rigid_hits.push(RigidHit {
            body: self.ids[c.item as usize].0,
            point: self.point(c),
            impulse: e.impulse,
            work: e.work,
        });
    }
}

impl BodySet {
    /// Whether the straight move `from -> to`, within one instant, crosses a body's
    /// triangle where it is at the end of the step.
    pub fn crosses_now(&self, grid: &Grid, from: Vec3, to: Vec3, scratch: &mut Vec<u32>) -> bool {
        segment_crosses(grid, &self.lists, from, to, scratch, |f| {
            let (b, k) = self.ids[f as usize];
            let body = &self.bodies[b as usize];
            body.tris[k as usize].map(|i| body.x1[i as usize])
        })
    }

    /// The contact point on the body where it is at the end of the step: the triangle's
    /// end position at the contact's barycentric weights.
    fn point(&self, c: &Contact) -> Vec3 {
        let (b, k) = self.ids[c.item as usize];
        let body = &self.bodies[b as usize];
        let t = body.tris[k as usize];
        (0..3).fold([0.0; 3], |a, j| {
            add(a, scale(body.x1[t[j] as usize], c.weights[j]))
        })
    }
}

//! Shell facets as the gas sees them: the triangles of each part's mid-surface, moving
//! linearly from their position at the start of the gas step to the one at its end, with
//! the swept hit test of a particle against such a triangle.

use super::sensors::{book_sensors, SensorDef, SensorTarget};
use super::smoothing::LoadKernel;
use super::surface::{Arrival, Contact, Exchange, Meeting, Path, Surface};
use super::{segment_box, CellLists, DriftTally};
use crate::geometry::{add, cross, dot, scale, sub, Vec3};
use crate::grid::Grid;
use std::sync::Arc;

/// The triangles of one shell part over one gas step.
#[derive(Debug, Clone, Default)]
pub struct FacetPart {
    /// Node triples of the mid-surface triangles (each quad split along its 0-2 diagonal).
    pub tris: Vec<[u32; 3]>,
    /// Whether the triangle is part of a rigid element (all its nodes fixed): it reflects
    /// the gas but takes no load and is not sensed.
    pub rigid: Vec<bool>,
    /// Node positions at the start and end of the gas step.
    pub x0: Vec<Vec3>,
    pub x1: Vec<Vec3>,
    /// Mean nodal velocity over the step, (x1 - x0) / dt.
    pub vel: Vec<Vec3>,
    /// Inverse translational nodal mass (0 for a fixed node).
    pub inv_mass: Vec<f64>,
    /// Spatial load smoothing, if the part has it.
    pub smoothing: Option<Arc<LoadKernel>>,
}

/// A crossing found by `swept_hit`.
#[derive(Debug, Clone, Copy)]
pub struct FacetHit {
    /// Fraction of the particle's path at the crossing.
    pub s: f64,
    /// Unit normal of the triangle at the crossing, pointing to the side the particle came from.
    pub normal: Vec3,
    /// Barycentric weights of the crossing point (the linear shape functions).
    pub weights: [f64; 3],
}

impl FacetHit {
    /// The hit as a contact with item `item` of its surface.
    #[inline]
    pub fn contact(self, item: u32) -> Contact {
        Contact {
            s: self.s,
            item,
            normal: self.normal,
            weights: self.weights,
        }
    }
}

/// Barycentric tolerance: a crossing this close outside a triangle still counts, so that a
/// path through a shared edge or vertex is caught by at least one of its triangles.
const EDGE_TOLERANCE: f64 = 1e-9;

impl FacetPart {
    /// First crossing of triangle `k` by the particle path `x + s d`, `s` in `[0, 1]`, which
    /// spans the step times `theta0 .. theta0 + tau` while the nodes move with `vel`.
    pub fn swept_hit(&self, k: usize, x: Vec3, d: Vec3, theta0: f64, tau: f64) -> Option<FacetHit> {
        let [i0, i1, i2] = self.tris[k].map(|i| i as usize);
        let at = |i: usize| add(self.x0[i], scale(self.vel[i], theta0));
        swept_triangle_hit(
            [at(i0), at(i1), at(i2)],
            [
                scale(self.vel[i0], tau),
                scale(self.vel[i1], tau),
                scale(self.vel[i2], tau),
            ],
            x,
            d,
        )
    }
}

/// First crossing of the path `x + s d`, `s` in `[0, 1]`, through the triangle whose
/// vertices move from `a[k]` by `b[k]` over the same path (`a[k] + s b[k]`). The crossing
/// is where the point and the moving triangle become coplanar (a cubic in `s`, solved on
/// its monotone pieces), inside the triangle at that moment.
pub fn swept_triangle_hit(a: [Vec3; 3], b: [Vec3; 3], x: Vec3, d: Vec3) -> Option<FacetHit> {
    {
        let [a0, a1, a2] = a;
        let [b0, b1, b2] = b;
        let (e1a, e1b) = (sub(a1, a0), sub(b1, b0));
        let (e2a, e2b) = (sub(a2, a0), sub(b2, b0));
        let (ra, rb) = (sub(x, a0), sub(d, b0));
        let c0 = cross(e1a, e2a);
        let c1 = add(cross(e1a, e2b), cross(e1b, e2a));
        let c2 = cross(e1b, e2b);
        let k0 = dot(c0, ra);
        let k1 = dot(c0, rb) + dot(c1, ra);
        let k2 = dot(c1, rb) + dot(c2, ra);
        let k3 = dot(c2, rb);
        let f = |s: f64| ((k3 * s + k2) * s + k1) * s + k0;
        // monotone pieces of the cubic on [0, 1]
        let mut cuts = [0.0, 1.0, 1.0, 1.0];
        let mut nc = 1;
        let (qa, qb, qc) = (3.0 * k3, 2.0 * k2, k1);
        if qa != 0.0 {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc > 0.0 {
                let r = disc.sqrt();
                let mut s1 = (-qb - r) / (2.0 * qa);
                let mut s2 = (-qb + r) / (2.0 * qa);
                if s1 > s2 {
                    std::mem::swap(&mut s1, &mut s2);
                }
                for s in [s1, s2] {
                    if s > 0.0 && s < 1.0 {
                        cuts[nc] = s;
                        nc += 1;
                    }
                }
            }
        } else if qb != 0.0 {
            let s = -qc / qb;
            if s > 0.0 && s < 1.0 {
                cuts[nc] = s;
                nc += 1;
            }
        }
        cuts[nc] = 1.0;
        // A particle exactly on the plane (it rebounded off a coincident surface, such as
        // a rigid wall over a clamped border) leaves to the side it moves to: no crossing
        // at the start.
        let mut side = if k0 != 0.0 { k0 } else { k1 };
        if side == 0.0 {
            return None;
        }
        let mut lo = 0.0;
        for &hi in &cuts[1..=nc] {
            let fhi = f(hi);
            if fhi == 0.0 || (fhi < 0.0) != (side < 0.0) {
                let s = bisect(&f, lo, hi, side);
                if let Some(h) = inside(a0, a1, a2, b0, b1, b2, x, d, s, side) {
                    return Some(h);
                }
                side = -side;
            }
            lo = hi;
        }
        None
    }
}

/// Root of `f` in `[lo, hi]`, where `f(lo)` has the sign of `side` and `f(hi)` does not.
fn bisect(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64, side: f64) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let fm = f(mid);
        if fm != 0.0 && (fm < 0.0) == (side < 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // the side the particle was on until the crossing: report the crossing at `lo`
    lo
}

#[allow(clippy::too_many_arguments)]
fn inside(
    a0: Vec3,
    a1: Vec3,
    a2: Vec3,
    b0: Vec3,
    b1: Vec3,
    b2: Vec3,
    x: Vec3,
    d: Vec3,
    s: f64,
    side: f64,
) -> Option<FacetHit> {
    let p0 = add(a0, scale(b0, s));
    let p1 = add(a1, scale(b1, s));
    let p2 = add(a2, scale(b2, s));
    let p = add(x, scale(d, s));
    let (v0, v1, v2) = (sub(p1, p0), sub(p2, p0), sub(p, p0));
    let (d00, d01, d11) = (dot(v0, v0), dot(v0, v1), dot(v1, v1));
    let (d20, d21) = (dot(v2, v0), dot(v2, v1));
    let den = d00 * d11 - d01 * d01;
    if den <= 0.0 {
        return None;
    }
    let beta = (d11 * d20 - d01 * d21) / den;
    let gamma = (d00 * d21 - d01 * d20) / den;
    let alpha = 1.0 - beta - gamma;
    if alpha < -EDGE_TOLERANCE || beta < -EDGE_TOLERANCE || gamma < -EDGE_TOLERANCE {
        return None;
    }
    let n = cross(v0, v1);
    let len = dot(n, n).sqrt();
    let n = scale(n, side.signum() / len);
    let (alpha, beta, gamma) = (alpha.max(0.0), beta.max(0.0), gamma.max(0.0));
    let sum = alpha + beta + gamma;
    Some(FacetHit {
        s,
        normal: n,
        weights: [alpha / sum, beta / sum, gamma / sum],
    })
}

/// Whether the straight move `from -> to`, within one instant, crosses one of the triangles
/// listed in `lists` (item `f`'s corners `corners(f)`, where they are now).
pub fn segment_crosses(
    grid: &Grid,
    lists: &CellLists,
    from: Vec3,
    to: Vec3,
    scratch: &mut Vec<u32>,
    corners: impl Fn(u32) -> [Vec3; 3],
) -> bool {
    if lists.is_empty() {
        return false;
    }
    let (lo, hi) = segment_box(from, to);
    lists.gather(grid, lo, hi, scratch);
    let d = sub(to, from);
    scratch
        .iter()
        .any(|&f| swept_triangle_hit(corners(f), [[0.0; 3]; 3], from, d).is_some())
}

/// Distance a particle is put off a shell facet or a sphere after it rebounds, m: far above
/// round-off of the coordinates and far below any length of the model, so that the next
/// search starts unambiguously on the side it rebounded to.
pub const STANDOFF: f64 = 1e-9;

/// Put a particle at contact `c` just off the surface on its side, rebounded or not (the
/// arrival of facets, spheres and rigid bodies).
#[inline]
pub fn step_off(c: &Contact, x: &mut Vec3) -> Arrival {
    *x = add(*x, scale(c.normal, STANDOFF));
    Arrival::Rebound
}

/// The facets of every shell part over one gas step, listed by the cells their swept boxes
/// touch.
pub struct FacetSet<'a> {
    pub grid: &'a Grid,
    pub parts: &'a [FacetPart],
    /// Facets listed by cell: item = index into `ids`.
    pub lists: &'a CellLists,
    /// (part, triangle) of each listed facet.
    pub ids: &'a [(u32, u32)],
    /// Box each facet sweeps over the step (same index as `ids`).
    pub boxes: &'a [(Vec3, Vec3)],
    pub sensors: &'a [SensorDef],
}

impl FacetSet<'_> {
    fn facet(&self, item: u32) -> (u32, &FacetPart, usize) {
        let (p, k) = self.ids[item as usize];
        (p, &self.parts[p as usize], k as usize)
    }
}

impl Surface for FacetSet<'_> {
    #[inline]
    fn lists(&self) -> Option<&CellLists> {
        (!self.lists.is_empty()).then_some(self.lists)
    }

    #[inline]
    fn hit(&self, item: u32, path: &Path) -> Option<Contact> {
        let (flo, fhi) = self.boxes[item as usize];
        if (0..3).any(|a| fhi[a] < path.lo[a] || flo[a] > path.hi[a]) {
            return None;
        }
        let (_, part, k) = self.facet(item);
        part.swept_hit(k, path.x, path.d, path.theta0, path.tau)
            .map(|h| h.contact(item))
    }

    #[inline]
    fn arrive(&self, c: &Contact, x: &mut Vec3) -> Arrival {
        step_off(c, x)
    }

    /// A held facet is fixed. A free one meets the particle with the momentum-consistent
    /// point of its nodes: the velocity `sum N_a v_a` and the effective mass
    /// `M_s = (sum N_a^2 / M_a)^-1`, where `N_a` are the shape functions at the contact or
    /// the smoothing kernel's weights about it (kept in `tally.weights` for the booking).
    fn meet(&self, c: &Contact, tally: &mut DriftTally, _path_start: usize) -> Meeting {
        let (_, part, k) = self.facet(c.item);
        if part.rigid[k] {
            return Meeting::FIXED;
        }
        let nodes = part.tris[k];
        let weights = &mut tally.weights;
        match &part.smoothing {
            Some(kernel) => kernel.weights(k, nodes, c.weights, weights),
            None => {
                weights.clear();
                weights.extend(nodes.iter().zip(c.weights).map(|(&i, w)| (i, w)));
            }
        }
        let mut velocity = [0.0; 3];
        let mut inv_mass = 0.0;
        for &(i, wa) in weights.iter() {
            velocity = add(velocity, scale(part.vel[i as usize], wa));
            inv_mass += wa * wa * part.inv_mass[i as usize];
        }
        Meeting { velocity, inv_mass }
    }

    /// The nodes receive `N_a I`. A held facet's load goes to the support, booked as the
    /// part's (a load cell under the holder reads it); it is not sensed.
    fn book(&self, c: &Contact, x: Vec3, _m: f64, e: &Exchange, tally: &mut DriftTally) {
        let (p, part, k) = self.facet(c.item);
        if part.rigid[k] {
            tally.held_impulses.push((p, e.impulse));
            return;
        }
        tally.work_on_shells += e.work;
        for &(i, wa) in &tally.weights {
            tally.node_impulses.push((p, i, scale(e.impulse, wa)));
        }
        book_sensors(self.sensors, SensorTarget::Part(p as usize), x, e, tally);
    }

    fn crosses(&self, from: Vec3, to: Vec3, scratch: &mut Vec<u32>) -> bool {
        segment_crosses(self.grid, self.lists, from, to, scratch, |f| {
            let (_, part, k) = self.facet(f);
            part.tris[k].map(|i| part.x1[i as usize])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_triangle(vel: Vec3) -> FacetPart {
        FacetPart {
            tris: vec![[0, 1, 2]],
            rigid: vec![false],
            x0: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            x1: vec![],
            vel: vec![vel; 3],
            inv_mass: vec![1.0; 3],
            smoothing: None,
        }
    }

    #[test]
    fn static_triangle_hit_from_either_side() {
        let f = one_triangle([0.0; 3]);
        let h = f
            .swept_hit(0, [0.2, 0.2, -1.0], [0.0, 0.0, 4.0], 0.0, 1.0)
            .unwrap();
        assert!((h.s - 0.25).abs() < 1e-12);
        assert!((h.normal[2] + 1.0).abs() < 1e-12);
        assert!((h.weights[0] - 0.6).abs() < 1e-9 && (h.weights[1] - 0.2).abs() < 1e-9);
        let h = f
            .swept_hit(0, [0.2, 0.2, 1.0], [0.0, 0.0, -2.0], 0.0, 1.0)
            .unwrap();
        assert!((h.s - 0.5).abs() < 1e-12 && h.normal[2] > 0.0);
        assert!(f
            .swept_hit(0, [0.8, 0.8, -1.0], [0.0, 0.0, 2.0], 0.0, 1.0)
            .is_none());
    }

    #[test]
    fn moving_triangle_overtakes_a_slow_particle() {
        // triangle moving at +10 m/s in z from z = 0; particle at z = 0.5 moving +1 m/s:
        // they meet at t = 0.5/9 s, within a 1 s path, whatever the particle's speed
        let f = one_triangle([0.0, 0.0, 10.0]);
        let h = f
            .swept_hit(0, [0.2, 0.2, 0.5], [0.0, 0.0, 1.0], 0.0, 1.0)
            .unwrap();
        assert!((h.s - 0.5 / 9.0).abs() < 1e-12, "{}", h.s);
        assert!(h.normal[2] > 0.0);
        // the same from the step time 0.1 s on: the triangle is at z = 1, past the particle
        assert!(f
            .swept_hit(0, [0.2, 0.2, 0.5], [0.0, 0.0, 1.0], 0.1, 1.0)
            .is_none());
    }
}

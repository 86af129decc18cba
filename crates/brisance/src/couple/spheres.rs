//! DEM spheres as the gas sees them: hard spheres whose centres move linearly from where
//! they were at the start of the gas step to where the DEM part has taken them by its end
//! (the DEM advances first, as the shells do), with the swept hit test of a particle
//! against such a sphere. The rebound ([`super::surface::rebound`]) is elastic in the sphere's frame and
//! through its centre: it carries no torque (docs/physics.md section 9). The hit test uses
//! the mean velocity of the step, the rebound the velocity the impulse will meet.

use super::facets::step_off;
use super::surface::{Arrival, Contact, Exchange, Meeting, Path, Surface};
use super::{CellLists, DriftTally};
use crate::fixed::Fixed;
use crate::geometry::{add, dot, scale, sub, Vec3};
use crate::grid::Grid;
use serde::{Deserialize, Serialize};

/// The spheres of the DEM over one gas step.
#[derive(Debug, Clone, Default)]
pub struct SphereSet {
    /// Centres at the start of the gas step.
    pub x0: Vec<Vec3>,
    /// Mean velocity over the step, (x1 - x0) / dt: how the sphere moves for the hit test.
    pub vel: Vec<Vec3>,
    /// Velocity at the end of the step, the one the gas impulses are given to (as a kick
    /// at the start of the next DEM advance): the rebound is elastic relative to it, so that
    /// the energy the gas gives is the energy the sphere gains (for one hit per step; see
    /// docs/soil-coupling.md for several).
    pub v_end: Vec<Vec3>,
    /// Contact radius against a gas particle, m.
    pub radius: Vec<f64>,
    /// Inverse mass (0 for a fixed sphere).
    pub inv_mass: Vec<f64>,
    /// The spheres' ids: the replay of several hits goes sphere by sphere in their order.
    pub id: Vec<u64>,
}

impl SphereSet {
    pub fn len(&self) -> usize {
        self.x0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x0.is_empty()
    }

    /// The box sphere `i` sweeps over the step of length `dt`.
    pub fn swept_box(&self, i: usize, dt: f64) -> (Vec3, Vec3) {
        let a = self.x0[i];
        let b = add(a, scale(self.vel[i], dt));
        let r = self.radius[i];
        (
            [a[0].min(b[0]) - r, a[1].min(b[1]) - r, a[2].min(b[2]) - r],
            [a[0].max(b[0]) + r, a[1].max(b[1]) + r, a[2].max(b[2]) + r],
        )
    }

    /// First contact of the particle path `x + s d`, `s` in `[0, 1]`, spanning the step
    /// times `theta0 .. theta0 + tau`, with sphere `i`: (s, outward unit normal).
    pub fn swept_hit(
        &self,
        i: usize,
        x: Vec3,
        d: Vec3,
        theta0: f64,
        tau: f64,
    ) -> Option<(f64, Vec3)> {
        let c = add(self.x0[i], scale(self.vel[i], theta0));
        swept_sphere_hit(c, scale(self.vel[i], tau), self.radius[i], x, d)
    }

    /// Whether the point `x` lies inside sphere `i` at the end of a step of length `dt`.
    pub fn contains(&self, i: usize, x: Vec3, dt: f64) -> bool {
        let c = add(self.x0[i], scale(self.vel[i], dt));
        let r = sub(x, c);
        dot(r, r) < self.radius[i] * self.radius[i]
    }
}

/// The spheres of one gas step as a surface, listed by the cells of the boxes they sweep.
pub struct SphereSurface<'a> {
    pub grid: &'a Grid,
    pub set: &'a SphereSet,
    pub lists: &'a CellLists,
    /// Length of the gas step the spheres move over, s.
    pub dt: f64,
}

impl Surface for SphereSurface<'_> {
    #[inline]
    fn lists(&self) -> Option<&CellLists> {
        (!self.lists.is_empty()).then_some(self.lists)
    }

    #[inline]
    fn hit(&self, item: u32, path: &Path) -> Option<Contact> {
        self.set
            .swept_hit(item as usize, path.x, path.d, path.theta0, path.tau)
            .map(|(s, normal)| Contact {
                s,
                item,
                normal,
                weights: [0.0; 3],
            })
    }

    #[inline]
    fn arrive(&self, c: &Contact, x: &mut Vec3) -> Arrival {
        step_off(c, x)
    }

    /// The sphere moves at its end-of-step velocity plus what this particle's earlier hits
    /// on it in this step gave it: a particle rattling in a closing pore meets the sphere as
    /// its own hits left it, one binary collision after the other, and its hits make no
    /// energy among themselves. The rebound goes through the centre: the spin is untouched.
    fn meet(&self, c: &Contact, tally: &mut DriftTally, path_start: usize) -> Meeting {
        let i = c.item as usize;
        let inv_mass = self.set.inv_mass[i];
        let mut velocity = self.set.v_end[i];
        for h in &tally.sphere_hits[path_start..] {
            if h.sphere == c.item {
                velocity = add(velocity, scale(h.impulse, inv_mass));
            }
        }
        Meeting { velocity, inv_mass }
    }

    fn book(&self, c: &Contact, _x: Vec3, m: f64, e: &Exchange, tally: &mut DriftTally) {
        tally.work_on_spheres += e.work;
        let i = c.item as usize;
        tally.sphere_hits.push(SphereHit {
            sphere: c.item,
            id: self.set.id[i],
            v_end: self.set.v_end[i],
            inv_mass: self.set.inv_mass[i],
            particle: u32::MAX,
            last: false,
            left: false,
            mass: m,
            normal: c.normal,
            v_pre: e.v_pre,
            v_post: e.v_post,
            impulse: e.impulse,
        });
    }

    /// Inside a sphere where the spheres are at the end of the step. A sphere is listed in
    /// every cell its box touches, so the cell holding `x` lists every candidate (no
    /// gather, no allocation: the collisions ask this for every displaced particle).
    #[inline]
    fn blocks(&self, x: Vec3) -> bool {
        if self.lists.is_empty() {
            return false;
        }
        let (c, _) = self.grid.cell_range(x, x);
        let n = self.grid.n;
        let cell = (c[2] * n[1] + c[1]) * n[0] + c[0];
        let l = self.lists;
        l.items[l.start()[cell] as usize..l.start()[cell + 1] as usize]
            .iter()
            .any(|&i| self.set.contains(i as usize, x, self.dt))
    }
}

/// One gas particle's hit on a sphere in a drift.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct SphereHit {
    /// Index in the sphere set.
    pub sphere: u32,
    /// The sphere's id, its velocity at the end of the step and its inverse mass: what the
    /// replay needs of it, so that a rank can replay the hits on spheres it does not hold.
    pub id: u64,
    pub v_end: Vec3,
    pub inv_mass: f64,
    /// Index of the gas particle.
    pub particle: u32,
    /// Whether the rebound left the particle with its final velocity of the step (no other
    /// surface changed it afterwards, it did not leave the domain).
    pub last: bool,
    /// Whether the particle left the domain later in the step.
    pub left: bool,
    /// Mass of the gas particle, kg.
    pub mass: f64,
    /// Outward unit normal of the sphere at the hit.
    pub normal: Vec3,
    /// Particle velocity before and after the rebound.
    pub v_pre: Vec3,
    pub v_post: Vec3,
    /// Impulse on the sphere, N s.
    pub impulse: Vec3,
}

/// Under ranks, the gas particles of a drift's hits on spheres, every rank's, in the order
/// of their keys (which is one process's order of the particles): the `particle` of each
/// hit indexes them. The replay changes their velocities on every rank alike; each rank
/// then takes back those of its own particles.
#[derive(Debug, Clone, Default)]
pub struct Hitters {
    /// The particles' velocities at the end of the drift.
    pub vel: Vec<Vec3>,
    /// Each particle's index on this rank, `u32::MAX` for another rank's.
    pub local: Vec<u32>,
}

impl Hitters {
    /// This rank's particles' velocities (`vel`) set to what the replay left them.
    pub fn write_back(&self, vel: &mut [Vec3]) {
        for (&i, v) in self.local.iter().zip(&self.vel) {
            if i != u32::MAX {
                vel[i as usize] = *v;
            }
        }
    }
}

/// Replay the hits of each sphere that was hit more than once in a drift, one after the
/// other against the sphere's velocity as the earlier hits of the step have changed it.
///
/// The drift finds every hit against the same end-of-step velocity `v_end` (the particles
/// move in parallel), so n hits of one step give the gas energy loss `J.v_end + sum |j|^2/2M`
/// while the sphere, kicked by their sum J, gains `J.v_end + |J|^2/2M`: the cross terms
/// `j_a.j_b / M` would be made from nothing (0.38% of the charge's energy in the first
/// 0.2 ms of the coarse buried case, docs/soil-coupling.md). In the replay the hits that left their particle with its final
/// velocity are redone in hit order against `v_end` plus what the earlier hits gave; their
/// particles' velocities and impulses are replaced. The other hits (the particle hit
/// something else afterwards or left the domain) keep theirs and are counted first; the
/// cross terms among those (in the buried case 7% of the hits on spheres hit several times)
/// are then taken from the gas by [`balance_cross_terms`]. Returns the change of the energy
/// the gas gives the spheres, J.
pub fn replay_hits(hits: &mut [SphereHit], vel: &mut [Vec3]) -> f64 {
    // (sphere, hit) sorted by the spheres' ids; stable, so each sphere's hits stay in hit
    // order (the particle order). A particle cooled by two spheres' cross terms in one step
    // (`balance_cross_terms`) depends on the order of the spheres, so it is one that no
    // storage of the spheres changes (decision D71).
    let mut order: Vec<(u64, u32)> = (0..hits.len() as u32)
        .map(|k| (hits[k as usize].id, k))
        .collect();
    order.sort_by_key(|&(id, _)| id);
    let mut de = Fixed::ZERO;
    let several = || order.chunk_by(|a, b| a.0 == b.0).filter(|g| g.len() > 1);
    for group in several() {
        let first = &hits[group[0].1 as usize];
        let inv_big_m = first.inv_mass;
        let mut u = first.v_end;
        for &(_, k) in group {
            let h = &hits[k as usize];
            if !h.last {
                u = add(u, scale(h.impulse, inv_big_m));
            }
        }
        for &(_, k) in group {
            let h = &mut hits[k as usize];
            if !h.last {
                continue;
            }
            let m = h.mass;
            let w = dot(sub(h.v_pre, u), h.normal);
            let (v_post, impulse) = if w < 0.0 {
                let factor = 2.0 / (1.0 + m * inv_big_m);
                (
                    add(h.v_pre, scale(h.normal, -factor * w)),
                    scale(h.normal, m * factor * w),
                )
            } else {
                // the sphere, sped up by the earlier hits, now recedes faster than the
                // particle approaches: no hit
                (h.v_pre, [0.0; 3])
            };
            let p = h.particle as usize;
            de += 0.5 * m * (dot(vel[p], vel[p]) - dot(v_post, v_post));
            vel[p] = v_post;
            h.v_post = v_post;
            h.impulse = impulse;
            u = add(u, scale(impulse, inv_big_m));
        }
    }
    // after every replay, which sets its particle's final velocity: the cooling acts on the
    // velocities the particles leave the step with
    let mut scratch = CrossScratch::default();
    for group in several() {
        let inv_big_m = hits[group[0].1 as usize].inv_mass;
        de += balance_cross_terms(group, hits, inv_big_m, vel, &mut scratch);
    }
    de.to_f64()
}

/// Take from the gas what the cross terms of a sphere's hits that could not be replayed
/// would make from nothing, by cooling the particles that hit the sphere in the step in
/// their own centre-of-mass frame: their momentum, and so the exchange's, stays what it was.
///
/// One particle's hits on a sphere already follow one another (`SphereSurface::meet`),
/// so its not-replayed hits act as one of impulse `J_p` and cost the gas `J_p.v_end +
/// |J_p|^2 / 2M`. Kicked by their sum the sphere gains the cross terms `J_p.J_q / M` of
/// different particles more. In a sequence of binary collisions the later particles would
/// have rebounded from a sphere already receding a little faster and lost that energy; the
/// cooling puts it on the particles of the same sphere and step, spread over their relative
/// motion (docs/soil-coupling.md section 4). Left undone where fewer than two of them are
/// still in the domain or the excess is more than half their energy of relative motion.
/// Returns the gas's loss, J.
fn balance_cross_terms(
    group: &[(u64, u32)],
    hits: &[SphereHit],
    inv_big_m: f64,
    vel: &mut [Vec3],
    scratch: &mut CrossScratch,
) -> f64 {
    // the not-replayed impulses, summed per particle in particle order
    let impulses = &mut scratch.impulses;
    impulses.clear();
    impulses.extend(
        group
            .iter()
            .map(|&(_, k)| &hits[k as usize])
            .filter(|h| !h.last)
            .map(|h| (h.particle, h.impulse)),
    );
    if impulses.len() < 2 {
        return 0.0;
    }
    impulses.sort_by_key(|&(p, _)| p);
    let mut sum = [0.0; 3];
    let mut squares = 0.0;
    for run in impulses.chunk_by(|a, b| a.0 == b.0) {
        let j = run.iter().fold([0.0; 3], |a, &(_, j)| add(a, j));
        sum = add(sum, j);
        squares += dot(j, j);
    }
    let excess = 0.5 * inv_big_m * (dot(sum, sum) - squares);
    if excess == 0.0 {
        return 0.0;
    }
    // the distinct particles of the sphere's hits still in the domain, with their masses
    let particles = &mut scratch.particles;
    particles.clear();
    particles.extend(
        group
            .iter()
            .map(|&(_, k)| &hits[k as usize])
            .filter(|h| !h.left)
            .map(|h| (h.particle, h.mass)),
    );
    particles.sort_by_key(|&(p, _)| p);
    particles.dedup_by_key(|&mut (p, _)| p);
    if particles.len() < 2 {
        return 0.0;
    }
    let (mut total_m, mut momentum) = (0.0, [0.0; 3]);
    for &(p, m) in particles.iter() {
        total_m += m;
        momentum = add(momentum, scale(vel[p as usize], m));
    }
    let centre = scale(momentum, 1.0 / total_m);
    let mut relative = 0.0;
    for &(p, m) in particles.iter() {
        let c = sub(vel[p as usize], centre);
        relative += 0.5 * m * dot(c, c);
    }
    // the cross terms are of order m/M of the particles' energy
    if excess > 0.5 * relative {
        return 0.0;
    }
    let f = (1.0 - excess / relative).sqrt();
    let mut lost = 0.0;
    for &(p, m) in particles.iter() {
        let v = &mut vel[p as usize];
        let after = add(centre, scale(sub(*v, centre), f));
        lost += 0.5 * m * (dot(*v, *v) - dot(after, after));
        *v = after;
    }
    lost
}

/// Scratch of [`balance_cross_terms`].
#[derive(Default)]
struct CrossScratch {
    /// (particle, impulse) of the hits not replayed.
    impulses: Vec<(u32, Vec3)>,
    /// (particle, mass) of the particles still in the domain.
    particles: Vec<(u32, f64)>,
}

/// First contact of the path `x + s d`, `s` in `[0, 1]`, with the sphere of radius `r`
/// whose centre moves from `c` by `b` over the same path: the smaller root of
/// |x - c + s (d - b)|^2 = r^2 while the two approach. A particle that starts inside
/// (round-off after a rebound) and moves inwards is caught at s = 0.
pub fn swept_sphere_hit(c: Vec3, b: Vec3, r: f64, x: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
    let r0 = sub(x, c);
    let rd = sub(d, b);
    let bq = dot(r0, rd);
    if bq >= 0.0 {
        return None; // not approaching
    }
    let cq = dot(r0, r0) - r * r;
    let normal = |s: f64| {
        let p = add(r0, scale(rd, s));
        let l = dot(p, p).sqrt();
        (l > 0.0).then(|| scale(p, 1.0 / l))
    };
    if cq <= 0.0 {
        return normal(0.0).map(|n| (0.0, n));
    }
    let aq = dot(rd, rd);
    // roots of aq s^2 + 2 bq s + cq; the smaller one as cq / q (no cancellation)
    let disc = bq * bq - aq * cq;
    if disc < 0.0 {
        return None;
    }
    let q = -bq + disc.sqrt();
    let s = cq / q;
    if s > 1.0 {
        return None;
    }
    normal(s).map(|n| (s, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_sphere(u: Vec3, big_m: f64) -> SphereSet {
        SphereSet {
            x0: vec![[0.0; 3]],
            vel: vec![u],
            v_end: vec![u],
            radius: vec![0.01],
            inv_mass: vec![1.0 / big_m],
            id: vec![0],
        }
    }

    /// Particle `k`'s hit on sphere 0 with normal `n`, as the drift finds it: against the
    /// sphere's end-of-step velocity.
    fn found_hit(k: usize, m: f64, n: Vec3, v: Vec3, set: &SphereSet, last: bool) -> SphereHit {
        let w = dot(sub(v, set.v_end[0]), n);
        assert!(w < 0.0, "particle {k} approaches");
        let factor = 2.0 / (1.0 + m * set.inv_mass[0]);
        SphereHit {
            sphere: 0,
            id: set.id[0],
            v_end: set.v_end[0],
            inv_mass: set.inv_mass[0],
            particle: k as u32,
            last,
            left: false,
            mass: m,
            normal: n,
            v_pre: v,
            v_post: add(v, scale(n, -factor * w)),
            impulse: scale(n, m * factor * w),
        }
    }

    /// Three particles hit one free sphere in a step, each found (as in the drift) against
    /// the same end-of-step velocity. After the replay the gas's loss of kinetic energy is
    /// what the sphere gains when kicked by their summed impulse, `J.u + |J|^2 / 2M`, and
    /// each particle's momentum change is its impulse; without it the cross terms are off.
    #[test]
    fn replayed_hits_give_the_sphere_exactly_the_energy_the_gas_loses() {
        let big_m = 1.0e-3;
        let u = [3.0, -1.0, 0.5];
        let set = one_sphere(u, big_m);
        let m = 2.0e-5;
        let normals = [[-1.0, 0.0, 0.0], [-0.6, 0.8, 0.0], [0.0, -0.6, -0.8]];
        let v_pre = [
            [900.0, 10.0, 0.0],
            [700.0, -650.0, 5.0],
            [-20.0, 400.0, 550.0],
        ];
        let hits: Vec<SphereHit> = (0..3)
            .map(|k| found_hit(k, m, normals[k], v_pre[k], &set, true))
            .collect();
        let mut vel: Vec<Vec3> = hits.iter().map(|h| h.v_post).collect();
        let mut hits = hits;
        let e = |v: Vec3| 0.5 * m * dot(v, v);
        let lost =
            |vel: &[Vec3]| -> f64 { v_pre.iter().zip(vel).map(|(a, b)| e(*a) - e(*b)).sum() };
        // the gas's loss less the sphere's gain when kicked by the summed impulse
        let balance = |hits: &[SphereHit], vel: &[Vec3]| {
            let j = hits.iter().fold([0.0; 3], |a, h| add(a, h.impulse));
            lost(vel) - (dot(j, u) + 0.5 * dot(j, j) / big_m)
        };
        let (before, lost_before) = (balance(&hits, &vel), lost(&vel));
        let de = replay_hits(&mut hits, &mut vel);
        let after = balance(&hits, &vel);
        let scale_e = e(v_pre[0]);
        assert!(
            before.abs() > 1e-4 * scale_e,
            "the cross terms matter: {before}"
        );
        assert!(after.abs() < 1e-12 * scale_e, "after the replay: {after}");
        assert!(
            (lost(&vel) - lost_before - de).abs() < 1e-12 * scale_e,
            "returned change {de}"
        );
        for (k, h) in hits.iter().enumerate() {
            let dp = scale(sub(v_pre[k], vel[k]), m);
            for (a, b) in dp.iter().zip(&h.impulse) {
                assert!((a - b).abs() < 1e-15, "momentum of hit {k}");
            }
        }
    }

    /// Four hits on one sphere, two of them not replayable (their particles went on to hit
    /// something else): after the replay and the cooling the gas loses exactly what the
    /// sphere gains, and the gas's momentum changes by minus the summed impulse.
    #[test]
    fn cross_terms_of_hits_not_replayed_are_taken_from_the_gas() {
        let big_m = 1.0e-3;
        let u = [3.0, -1.0, 0.5];
        let set = one_sphere(u, big_m);
        let masses = [2.0e-5, 3.0e-5, 2.0e-5, 1.0e-5];
        let normals = [
            [-1.0, 0.0, 0.0],
            [-0.6, 0.8, 0.0],
            [-0.6, 0.0, -0.8],
            [-0.8, 0.0, -0.6],
        ];
        let v_pre = [
            [900.0, 10.0, 0.0],
            [700.0, -650.0, 5.0],
            [-20.0, 400.0, 550.0],
            [300.0, 50.0, 800.0],
        ];
        let last = [false, true, false, true];
        let mut hits: Vec<SphereHit> = (0..4)
            .map(|k| found_hit(k, masses[k], normals[k], v_pre[k], &set, last[k]))
            .collect();
        let mut vel: Vec<Vec3> = hits.iter().map(|h| h.v_post).collect();
        let energy = |vel: &[Vec3]| -> f64 {
            vel.iter()
                .zip(masses)
                .map(|(v, m)| 0.5 * m * dot(*v, *v))
                .sum()
        };
        let momentum = |vel: &[Vec3]| -> Vec3 {
            vel.iter()
                .zip(masses)
                .fold([0.0; 3], |a, (v, m)| add(a, scale(*v, m)))
        };
        let e_pre = energy(&v_pre);
        let e_post = energy(&vel);
        let de = replay_hits(&mut hits, &mut vel);
        let j = hits.iter().fold([0.0; 3], |a, h| add(a, h.impulse));
        let gain = dot(j, u) + 0.5 * dot(j, j) / big_m;
        let lost = e_pre - energy(&vel);
        assert!(
            (lost - gain).abs() < 1e-12 * e_pre,
            "gas lost {lost}, sphere gains {gain}"
        );
        assert!((e_post - energy(&vel) - de).abs() < 1e-12 * e_pre);
        // the cross term of the two not replayed is what the cooling took
        let (a, b) = (hits[0].impulse, hits[2].impulse);
        assert!(
            dot(a, b) / big_m > 1e-3 * e_pre,
            "a cross term that matters"
        );
        let dp = sub(momentum(&v_pre), momentum(&vel));
        for c in 0..3 {
            assert!(
                (dp[c] - j[c]).abs() < 1e-14,
                "momentum {dp:?} against {j:?}"
            );
        }
    }

    #[test]
    fn head_on_path_meets_the_sphere_at_its_surface() {
        // a particle at x = -2 moving +3 against a unit sphere at the origin moving -1:
        // relative path -2 + 4 s reaches -1 at s = 1/4
        let (s, n) = swept_sphere_hit(
            [0.0; 3],
            [-1.0, 0.0, 0.0],
            1.0,
            [-2.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
        )
        .expect("hit");
        assert!((s - 0.25).abs() < 1e-15, "s = {s}");
        assert!((n[0] + 1.0).abs() < 1e-15 && n[1] == 0.0 && n[2] == 0.0);
    }

    #[test]
    fn grazing_miss_receding_and_short_paths_do_not_hit() {
        let c = [0.0; 3];
        // passes at distance 1.01 from the centre
        assert!(swept_sphere_hit(c, [0.0; 3], 1.0, [-2.0, 1.01, 0.0], [4.0, 0.0, 0.0]).is_none());
        // moving away
        assert!(swept_sphere_hit(c, [0.0; 3], 1.0, [-2.0, 0.0, 0.0], [-1.0, 0.0, 0.0]).is_none());
        // stops short of the surface
        assert!(swept_sphere_hit(c, [0.0; 3], 1.0, [-2.0, 0.0, 0.0], [0.9, 0.0, 0.0]).is_none());
        // a sphere overtaking a slower particle from behind still hits it
        let (s, n) = swept_sphere_hit(c, [4.0, 0.0, 0.0], 1.0, [2.0, 0.0, 0.0], [1.0, 0.0, 0.0])
            .expect("overtaken");
        assert!((s - 1.0 / 3.0).abs() < 1e-15 && (n[0] - 1.0).abs() < 1e-15);
    }
}

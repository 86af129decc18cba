//! The time step: velocity Verlet, with the velocity-dependent forces evaluated at a
//! predicted end-of-step velocity.
//!
//! One step of length `h`, from positions `x^n`, velocities `v^n` and forces `f^n`:
//! 1. `v^{n+1/2} = v^n + h/2 a^n`, `x^{n+1} = x^n + h v^{n+1/2}` (the same for the spins);
//!    the predicted `v* = v^{n+1/2} + h/2 a^n`;
//! 2. walls move with their velocities;
//! 3. contacts at `x^{n+1}`: springs incremented by the relative motion `h v^{n+1/2}`,
//!    dashpots, friction decay and rolling resistance driven by `v*` (which is off the true
//!    end-of-step velocity by O(h^2), where `v^{n+1/2}` is off by O(h));
//! 4. `v^{n+1} = v^{n+1/2} + h/2 a^{n+1}`, sphere by sphere as the contact pass's second
//!    pass finishes its forces (one pass over the spheres fewer).
//!
//! `a = f / M + g` (external impulses are kicks between steps, `DemPart::advance`). The
//! contact pass of step 3 is `pass.rs`.

use super::cells::Cells;
use super::contact::Grain;
use super::history::History;
use super::neighbours::{split_by_start, Verlet};
use super::pass::{
    sphere_contacts, sum_contacts, wall_body, ChunkScratch, Hit, Record, Results, View, CHUNK,
};
use super::ranks::{self, Split};
use super::walls::{Wall, WallShape};
use super::{DemPart, Tally, SORT_INTERVAL};
use crate::geometry::Vec3;
use crate::parallel::Comm;
use rayon::prelude::*;

/// Scratch of the part, rebuilt as needed (not part of a checkpoint).
#[derive(Debug, Default, Clone)]
pub(super) struct Work {
    pub v_pred: Vec<Vec3>,
    pub w_pred: Vec<Vec3>,
    /// Cells of the current positions: the sort into cell order, and the triangles of meshes.
    pub cells: Cells,
    /// The Verlet list of the sphere pairs.
    pub verlet: Verlet,
    chunks: Vec<ChunkScratch>,
    /// The sphere pairs' results, in the half list's order.
    records: Vec<Record>,
    hits: Vec<Hit>,
    zeta_walls: Vec<(f64, f64)>,
    pub spare_v: Vec<Vec3>,
    pub spare_f: Vec<f64>,
    pub spare_u: Vec<u64>,
    pub spare_t: Vec<Tally>,
    pub spare_h: History,
    /// Where each sphere was at the last `DemPart::mark_positions` (empty: never marked).
    pub mark: Vec<Vec3>,
    /// Under ranks: this rank's share of the soil and its ghosts (`ranks.rs`).
    pub split: Option<Split>,
}

/// `v[k] <- v[order[k]]`, through `spare` (swapped in).
pub(super) fn gather<T: Copy>(v: &mut Vec<T>, spare: &mut Vec<T>, order: &[u32]) {
    spare.clear();
    spare.extend(order.iter().map(|&k| v[k as usize]));
    std::mem::swap(v, spare);
}

impl DemPart {
    /// Contact forces of the initial state, if not yet computed.
    /// Collective under ranks.
    pub(super) fn ensure_forces(&mut self, comm: &dyn Comm) {
        if self.forces_current {
            return;
        }
        self.work.v_pred.clone_from(&self.v);
        self.work.w_pred.clone_from(&self.omega);
        self.compute_forces(0.0, comm);
        self.forces_current = true;
    }

    /// Collective under ranks: every rank steps, whether it holds spheres or not.
    pub(super) fn substep(&mut self, h: f64, comm: &dyn Comm) {
        if self.is_empty() && self.work.split.is_none() {
            self.move_walls(h);
            self.time += h;
            self.steps += 1;
            return;
        }
        self.ensure_forces(comm);
        self.first_half(h);
        self.move_walls(h);
        self.time += h;
        self.compute_forces(h, comm);
        self.steps += 1;
        self.last_step = h;
        self.sphere_steps += self.len() as u64;
    }

    fn move_walls(&mut self, h: f64) {
        for w in &mut self.walls {
            match &mut w.shape {
                WallShape::Plane(p) => {
                    for k in 0..3 {
                        p.point[k] += h * p.velocity[k];
                    }
                }
                WallShape::Box(_) => {}
                WallShape::Mesh(m) => {
                    for (x, v) in m.x.iter_mut().zip(&m.v) {
                        for k in 0..3 {
                            x[k] += h * v[k];
                        }
                    }
                }
            }
        }
    }

    /// Half-kick and drift of the own spheres (a ghost's state comes from its rank); the
    /// predicted end-of-step velocities.
    fn first_half(&mut self, h: f64) {
        let hh = 0.5 * h;
        let g = self.gravity;
        let n = self.len();
        let w = &mut self.work;
        w.v_pred.resize(self.x.len(), [0.0; 3]);
        w.w_pred.resize(self.x.len(), [0.0; 3]);
        self.x[..n]
            .par_iter_mut()
            .zip(self.v[..n].par_iter_mut())
            .zip(w.v_pred[..n].par_iter_mut())
            .zip(self.force.par_iter().zip(self.mass.par_iter()))
            .with_min_len(1024)
            .for_each(|(((x, v), vp), (f, m))| {
                let inv = 1.0 / m;
                for k in 0..3 {
                    let a = f[k] * inv + g[k];
                    v[k] += hh * a;
                    vp[k] = v[k] + hh * a;
                    x[k] += h * v[k];
                }
            });
        if self.contact.rotations() {
            self.omega[..n]
                .par_iter_mut()
                .zip(w.w_pred[..n].par_iter_mut())
                .zip(self.torque.par_iter().zip(self.inertia.par_iter()))
                .with_min_len(1024)
                .for_each(|((o, op), (t, i))| {
                    let inv = 1.0 / i;
                    for k in 0..3 {
                        let a = t[k] * inv;
                        o[k] += hh * a;
                        op[k] = o[k] + hh * a;
                    }
                });
        }
    }

    /// Contact forces and torques at the current positions, springs advanced by `h`
    /// (0: the initial state), mesh reactions added to the meshes' impulses; for `h > 0`,
    /// the closing half-kick of the step too (step 4). Under ranks the ghosts first take
    /// their ranks' new state, and the mesh reactions are every rank's (collective).
    pub(super) fn compute_forces(&mut self, h: f64, comm: &dyn Comm) {
        if self.work.split.is_some() {
            ranks::refresh_ghosts(self, comm);
        }
        let (size, r_max, reach_pairs, reach_walls) = self.refresh_neighbours(comm);
        let owned = self.len();
        let ranked = self.work.split.is_some();
        let nch = self.x.len().div_ceil(CHUNK);
        if self.work.chunks.len() < nch {
            self.work.chunks.resize_with(nch, Default::default);
        }
        let DemPart {
            id,
            x,
            v,
            omega,
            radius,
            mass,
            inertia,
            force,
            torque,
            history,
            tally,
            walls,
            contact,
            material,
            gravity,
            work,
            ..
        } = self;
        let Work {
            v_pred,
            w_pred,
            cells,
            verlet,
            chunks,
            records,
            hits,
            zeta_walls,
            ..
        } = work;
        zeta_walls.clear();
        zeta_walls.extend(walls.iter().map(|w| w.contact.damping_ratios()));
        let meshes = walls.iter().any(|w| matches!(w.shape, WallShape::Mesh(_)));
        if meshes {
            cells.build(x, size);
            cells.bin_triangles(walls, r_max + reach_walls);
        } else {
            cells.clear_triangles();
        }
        let view = View {
            id,
            x,
            v,
            w: omega,
            v_pred,
            w_pred,
            radius,
            mass,
            inertia,
            cells,
            meshes,
            walls,
            contact,
            material: *material,
            grain: Grain::new(material.youngs_modulus, material.poisson_ratio),
            zeta: contact.damping_ratios(),
            zeta_walls,
            reach: reach_pairs,
            owned,
            h,
        };
        // the history is stored in blocks of CHUNK spheres: block k is chunk k's
        assert_eq!(history.blocks.len(), nch);
        assert!(
            !history.is_parked(),
            "the pairs' springs in the list's slots"
        );
        records.resize(verlet.pair_start[x.len()] as usize, [[0.0; 3]; 3]);
        first_pass(&view, verlet, history, tally, &mut chunks[..nch], records);
        let results = Results {
            records,
            chunks: &chunks[..nch],
        };
        let kick = (h, *gravity, contact.rotations());
        second_pass(
            &results,
            (verlet, owned),
            (force, torque),
            tally,
            (v, omega),
            (mass, inertia),
            kick,
        );
        let comm = ranked.then_some(comm);
        mesh_reactions(hits, &chunks[..nch], walls, h, comm);
    }

    /// Rebuild the Verlet list if it is stale (sorting the spheres into cell order first,
    /// at most every SORT_INTERVAL steps). Returns the cell size, the largest radius and
    /// the largest gaps a sphere-pair and a wall contact act across.
    fn refresh_neighbours(&mut self, comm: &dyn Comm) -> (f64, f64, f64, f64) {
        let (r_max, reach_pairs, reach_walls) = self.reaches();
        let size = (2.0 * r_max + reach_pairs.max(reach_walls)).max(f64::MIN_POSITIVE);
        self.work.verlet.since_build += 1;
        let mut rebuild = self.work.verlet.stale(&self.x, &self.id, size, reach_pairs);
        if self.work.split.is_some() {
            // (every rank rebuilds together: the spheres move between them)
            rebuild = crate::parallel::any(comm, rebuild);
        }
        if rebuild {
            // the list's slots are renumbered: the springs parked by key meanwhile
            self.history.park();
            self.work.verlet.begin_build(size, reach_pairs);
            if self.work.split.is_some() {
                ranks::redistribute(self, size, comm);
            } else {
                let mut skins = self.work.verlet.sphere_skins(&self.x, &self.id);
                self.sort_if_due(&mut skins);
                let DemPart {
                    x,
                    id,
                    radius,
                    work,
                    ..
                } = self;
                work.verlet.set_skins(&skins);
                work.verlet.build(x, id, radius, x.len());
            }
        }
        // the pairs' springs into the list's slots (after a rebuild, a re-sort, a new
        // sphere or a loaded checkpoint)
        self.history
            .unpark(&self.work.verlet, &self.id, &mut self.tally);
        (size, r_max, reach_pairs, reach_walls)
    }

    /// Sort the spheres into cell order when the list is rebuilt anyway, at most every
    /// SORT_INTERVAL steps (no ghosts stored); `skins`, one per sphere, sorted with them.
    pub(super) fn sort_if_due(&mut self, skins: &mut Vec<f64>) {
        let due = self
            .work
            .verlet
            .last_sort
            .is_none_or(|s| self.steps >= s + SORT_INTERVAL);
        if due {
            self.sort_by_cell();
            let order = &self.work.cells.items;
            *skins = order.iter().map(|&k| skins[k as usize]).collect();
            self.work.verlet.last_sort = Some(self.steps);
        }
    }

    /// Largest radius (under ranks, of every rank's spheres); largest gap a sphere-pair
    /// contact and a wall contact act across.
    pub(super) fn reaches(&self) -> (f64, f64, f64) {
        let r_max = match &self.work.split {
            Some(s) => s.bounds.r_max,
            None => self.radius.iter().fold(0.0f64, |a, &b| a.max(b)),
        };
        let big = self.body_of_radius(r_max);
        let pairs = self.contact.range(&big, &big);
        let walls = self
            .walls
            .iter()
            .map(|w| w.contact.range(&big, &wall_body(w, f64::INFINITY)))
            .fold(0.0, f64::max);
        (r_max, pairs, walls)
    }
}

/// The contact pass's first pass: each sphere evaluates the pairs it owns into its part of
/// `records` (the half list) and its walls; each chunk's new history block is swapped in
/// for its old one.
fn first_pass(
    view: &View,
    verlet: &Verlet,
    history: &mut History,
    tally: &mut [Tally],
    chunks: &mut [ChunkScratch],
    records: &mut [Record],
) {
    let parts = split_by_start(records, &verlet.pair_start, CHUNK);
    let (blocks, springs) = history.blocks_and_slots();
    let slots = springs.into_par_iter().zip(parts.into_par_iter());
    blocks
        .par_iter_mut()
        .zip(tally.par_chunks_mut(CHUNK))
        .zip(chunks.par_iter_mut())
        .zip(slots)
        .enumerate()
        .for_each(|(k, (((block, ts), sc), (mut springs, mut rec)))| {
            sc.hits.clear();
            sc.next.clear();
            sc.walls_out.clear();
            sc.walls_start.clear();
            sc.walls_start.push(0);
            for (m, t) in ts.iter_mut().enumerate() {
                let i = k * CHUNK + m;
                let own = (verlet.pair_start[i + 1] - verlet.pair_start[i]) as usize;
                let (here, rest) = rec.split_at_mut(own);
                rec = rest;
                let (mine, rest) = springs.split_at_mut(own);
                springs = rest;
                let old = (block.sphere(m), block.surface_forces(m));
                sphere_contacts(i, view, verlet, sc, old, (mine, here), t);
            }
            std::mem::swap(block, &mut sc.next);
        });
}

/// The second pass: each own sphere (those before `owned`) sums its contacts from the first
/// pass's `results` into `force` and `torque`, then, for a step `h > 0`, takes the closing
/// half-kick of its velocity and (with `rotations`) its spin under gravity `g`.
fn second_pass(
    results: &Results,
    (verlet, owned): (&Verlet, usize),
    (force, torque): (&mut [Vec3], &mut [Vec3]),
    tally: &mut [Tally],
    (v, omega): (&mut [Vec3], &mut [Vec3]),
    (mass, inertia): (&[f64], &[f64]),
    (h, g, rotations): (f64, Vec3, bool),
) {
    let hh = 0.5 * h;
    force
        .par_chunks_mut(CHUNK)
        .zip(torque.par_chunks_mut(CHUNK))
        .zip(tally.par_chunks_mut(CHUNK))
        .zip(v.par_chunks_mut(CHUNK).zip(omega.par_chunks_mut(CHUNK)))
        .zip(mass.par_chunks(CHUNK).zip(inertia.par_chunks(CHUNK)))
        .enumerate()
        .for_each(|(k, ((((f, t), ts), (v, w)), (ms, is)))| {
            // (a ghost's forces are its rank's)
            for m in 0..f.len().min(owned.saturating_sub(k * CHUNK)) {
                let (a, b) = sum_contacts(
                    (k * CHUNK + m, k, m),
                    verlet,
                    results,
                    (v[m], w[m], h),
                    (f[m], t[m]),
                    &mut ts[m],
                );
                f[m] = a;
                t[m] = b;
                if h > 0.0 {
                    let inv = 1.0 / ms[m];
                    for c in 0..3 {
                        v[m][c] += hh * (a[c] * inv + g[c]);
                    }
                    if rotations {
                        let inv = 1.0 / is[m];
                        for c in 0..3 {
                            w[m][c] += hh * b[c] * inv;
                        }
                    }
                }
            }
        });
}

/// Reactions of the chunks' triangle contacts on the mesh nodes over a step `h`, summed in
/// (wall, triangle, sphere id) order into the nodes' impulses (`hits`: scratch); under
/// ranks (`comm`), every rank's, so that every rank's meshes take the same impulses.
fn mesh_reactions(
    hits: &mut Vec<Hit>,
    chunks: &[ChunkScratch],
    walls: &mut [Wall],
    h: f64,
    comm: Option<&dyn Comm>,
) {
    hits.clear();
    for ch in chunks {
        hits.extend_from_slice(&ch.hits);
    }
    let meshes = walls.iter().any(|w| matches!(w.shape, WallShape::Mesh(_)));
    if let Some(comm) = comm.filter(|_| meshes && h > 0.0) {
        let all: Vec<Vec<Hit>> = crate::parallel::gather_all(comm, hits);
        hits.clear();
        hits.extend(all.into_iter().flatten());
    }
    if h > 0.0 && !hits.is_empty() {
        hits.sort_unstable_by_key(|a| (a.wall, a.tri, a.id));
        for a in hits.iter() {
            let WallShape::Mesh(mesh) = &mut walls[a.wall as usize].shape else {
                unreachable!()
            };
            let nodes = mesh.tris[a.tri as usize];
            for (&node, &wk) in nodes.iter().zip(&a.weights) {
                let j = &mut mesh.impulse[node as usize];
                for (jc, fc) in j.iter_mut().zip(a.force) {
                    *jc += fc * (wk * h);
                }
            }
        }
    }
}

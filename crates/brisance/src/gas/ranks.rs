//! The gas split among ranks by cells (docs/parallel.md): each rank holds the particles of
//! the cells it owns, and every result is the one a single process gives, bit for bit.
//!
//! That rests on one order. In one process the particles are stored by cell, and within a
//! cell in the order they came (`GasPart::sort`); that order decides which pairs collide
//! (the collision streams are keyed by cell and place) and the order in which the hits on
//! a shell add up. Under ranks every particle carries a key that grows with its place in
//! that order: after a sort, `cell << 32 | place`; for a particle the burn or an inflow
//! face let out during the step, `NEW |` its rank in the step's releases, which one process
//! appends after every other particle. A particle that moves to another rank takes its key
//! along, so the receiving rank puts it where one process would have; the hits of a drift
//! are put in key order on every rank before any is applied.

use super::{Particles, REMOVED};
use crate::couple::bodies::RigidHit;
use crate::couple::{DriftTally, Hitters, SphereHit};
use crate::fixed::Fixed;
use crate::geometry::Vec3;
use crate::grid::{CellSort, Grid};
use crate::parallel::rcb::Decomposition;
use crate::parallel::{exchange, gather_all, gather_as, Comm};
use serde::{Deserialize, Serialize};

/// The key bit of the particles released during the step: after every particle stored
/// before it.
pub const NEW: u64 = 1 << 63;

/// How many entries of each of a drift's hit lists one particle made: (the particle's
/// index, node impulses, held-element impulses, rigid-body hits, sphere hits).
#[derive(Debug, Clone, Copy)]
pub struct HitRun {
    particle: u32,
    counts: [u32; 4],
}

impl HitRun {
    /// The lengths of the tally's hit lists.
    pub fn counts(t: &DriftTally) -> [usize; 4] {
        [
            t.node_impulses.len(),
            t.held_impulses.len(),
            t.rigid_hits.len(),
            t.sphere_hits.len(),
        ]
    }

    /// Note what particle `i` added to the lists since they were `before` long.
    pub fn record(runs: &mut Vec<HitRun>, i: usize, before: [usize; 4], t: &DriftTally) {
        let now = HitRun::counts(t);
        if now != before {
            runs.push(HitRun {
                particle: i as u32,
                counts: [0, 1, 2, 3].map(|k| (now[k] - before[k]) as u32),
            });
        }
    }
}

/// One particle's hits, with its key.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct KeyedHits {
    key: u64,
    nodes: Vec<(u32, u32, Vec3)>,
    held: Vec<(u32, Vec3)>,
    rigid: Vec<RigidHit>,
    spheres: Option<ParticleOnSpheres>,
}

/// A particle's hits on spheres, with its index on the rank that sent them and its velocity
/// at the end of the drift, which their replay reads and changes.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct ParticleOnSpheres {
    particle: u32,
    vel: Vec3,
    hits: Vec<SphereHit>,
}

/// A drift's sums and counts over the ranks; its hits from every rank, in the order of
/// the particles that made them, on every rank.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct DriftShare {
    fixed: Vec<Fixed>,
    removed: u64,
    hits: Vec<KeyedHits>,
}

/// Reduce a drift over the ranks: the sensors' impulses, the work on shells and spheres
/// and the outflow (`outflow`: energy and explosive mass) summed exactly, the removed
/// particles counted, and the hit lists replaced by every rank's, in key order. The sphere
/// hits then name their particles by place among every rank's particles that hit spheres,
/// whose velocities (`vel`: this rank's particles' at the end of the drift) the tally's
/// `hitters` holds.
pub fn reduce_drift(
    comm: &dyn Comm,
    total: &mut DriftTally,
    outflow: [&mut Fixed; 2],
    runs: &[HitRun],
    (keys, vel): (&[u64], &[Vec3]),
) {
    let mut fixed = total.sensor.clone();
    fixed.extend([
        total.work_on_shells,
        total.work_on_spheres,
        *outflow[0],
        *outflow[1],
    ]);
    let share = DriftShare {
        fixed,
        removed: total.removed,
        hits: keyed_hits(total, runs, (keys, vel)),
    };
    let all = gather_all(comm, &share);
    let ns = total.sensor.len();
    let sum = |k: usize| all.iter().fold(Fixed::ZERO, |a, s| a + s.fixed[k]);
    for k in 0..ns {
        total.sensor[k] = sum(k);
    }
    total.work_on_shells = sum(ns);
    total.work_on_spheres = sum(ns + 1);
    *outflow[0] = sum(ns + 2);
    *outflow[1] = sum(ns + 3);
    total.removed = all.iter().map(|s| s.removed).sum();
    // each particle's hits stay together and in the order it made them
    let me = comm.rank();
    let mut merged: Vec<(bool, KeyedHits)> = all
        .into_iter()
        .enumerate()
        .flat_map(|(r, s)| s.hits.into_iter().map(move |h| (r == me, h)))
        .collect();
    merged.sort_by_key(|(_, h)| h.key);
    merge_hits(total, merged);
}

/// The tally's hits grouped by the particle that made them, with its key (`runs`: what
/// each particle added to each list).
fn keyed_hits(
    total: &DriftTally,
    runs: &[HitRun],
    (keys, vel): (&[u64], &[Vec3]),
) -> Vec<KeyedHits> {
    let mut hits = Vec::with_capacity(runs.len());
    let mut at = [0usize; 4];
    for r in runs {
        let [n, h, g, s] = r.counts.map(|c| c as usize);
        let i = r.particle as usize;
        hits.push(KeyedHits {
            key: keys[i],
            nodes: total.node_impulses[at[0]..at[0] + n].to_vec(),
            held: total.held_impulses[at[1]..at[1] + h].to_vec(),
            rigid: total.rigid_hits[at[2]..at[2] + g].to_vec(),
            spheres: (s > 0).then(|| ParticleOnSpheres {
                particle: r.particle,
                vel: vel[i],
                hits: total.sphere_hits[at[3]..at[3] + s].to_vec(),
            }),
        });
        at = [at[0] + n, at[1] + h, at[2] + g, at[3] + s];
    }
    hits
}

/// The tally's hit lists made again from every rank's hits in key order (`merged`, each
/// marked whether this rank's).
fn merge_hits(total: &mut DriftTally, merged: Vec<(bool, KeyedHits)>) {
    total.node_impulses.clear();
    total.held_impulses.clear();
    total.rigid_hits.clear();
    total.sphere_hits.clear();
    let mut hitters = Hitters::default();
    for (mine, h) in merged {
        total.node_impulses.extend(h.nodes);
        total.held_impulses.extend(h.held);
        total.rigid_hits.extend(h.rigid);
        let Some(on) = h.spheres else {
            continue;
        };
        let place = hitters.vel.len() as u32;
        total
            .sphere_hits
            .extend(on.hits.into_iter().map(|s| SphereHit {
                particle: place,
                ..s
            }));
        hitters.vel.push(on.vel);
        hitters
            .local
            .push(if mine { on.particle } else { u32::MAX });
    }
    total.hitters = Some(hitters);
}

/// `keys` in the order of a cell sort (`order[k]`: the particle that goes to place `k`).
pub fn permuted(keys: &[u64], order: &[u32]) -> Vec<u64> {
    let mut out = vec![];
    crate::grid::gather(&mut out, keys, order);
    out
}

/// After the cell sort of a rank's particles (`keys` sorted with them, `sort` the sort):
/// within each cell, the particles in key order, as one process stores them (the sort is
/// stable, so only cells that took in particles from other ranks can be out of order); then
/// each particle's new key, its cell and place. It walks the particles, not the cells: a
/// rank's particles fill only its block of the grid.
pub fn order_cells(p: &mut Particles, mut keys: Vec<u64>, sort: &CellSort) -> Vec<u64> {
    let order = sort.order();
    let cell_at = |k: usize| sort.cell[order[k] as usize];
    let n = keys.len();
    let mut a = 0;
    while a < n {
        let c = cell_at(a);
        let mut b = a + 1;
        while b < n && cell_at(b) == c {
            b += 1;
        }
        if !keys[a..b].windows(2).all(|w| w[0] < w[1]) {
            let mut by_key: Vec<usize> = (a..b).collect();
            by_key.sort_by_key(|&i| keys[i]);
            reorder(&mut p.pos[a..b], &by_key, a);
            reorder(&mut p.vel[a..b], &by_key, a);
            reorder(&mut p.spin[a..b], &by_key, a);
            reorder(&mut p.species[a..b], &by_key, a);
            reorder(&mut p.id[a..b], &by_key, a);
            reorder(&mut keys[a..b], &by_key, a);
        }
        for (place, k) in keys[a..b].iter_mut().enumerate() {
            *k = (c as u64) << 32 | place as u64;
        }
        a = b;
    }
    keys
}

/// `v[k]` becomes what was at `order[k] - offset`.
fn reorder<T: Copy>(v: &mut [T], order: &[usize], offset: usize) {
    let moved: Vec<T> = order.iter().map(|&i| v[i - offset]).collect();
    v.copy_from_slice(&moved);
}

/// A particle on its way to the rank that owns its cell.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct Migrant {
    pos: Vec3,
    vel: Vec3,
    spin: f64,
    species: u8,
    id: u64,
    key: u64,
}

/// Send every particle that is not in one of this rank's cells to the rank that owns its
/// cell, and take in the ones sent here (at the end, with their keys; the sort puts them
/// in place). The ones sent are marked removed, for the sort to drop.
pub fn migrate(
    p: &mut Particles,
    keys: &mut Vec<u64>,
    grid: &Grid,
    d: &Decomposition,
    comm: &dyn Comm,
) {
    let me = comm.rank();
    let mut out: Vec<Vec<Migrant>> = vec![vec![]; comm.size()];
    for (i, &key) in keys.iter().enumerate() {
        if p.species[i] == REMOVED {
            continue;
        }
        let owner = d.owner_of(grid.cell_of(p.pos[i]));
        if owner != me {
            out[owner].push(Migrant {
                pos: p.pos[i],
                vel: p.vel[i],
                spin: p.spin[i],
                species: p.species[i],
                id: p.id[i],
                key,
            });
            p.species[i] = REMOVED;
        }
    }
    for from in exchange(comm, &out) {
        for m in from {
            p.push(m.pos, m.vel, m.spin, m.species, m.id);
            keys.push(m.key);
        }
    }
}

/// Keep the particles of a whole gas (stored in the order of one process) that lie in this
/// rank's cells, keyed by their place in it.
pub fn share_of(
    p: &Particles,
    grid: &Grid,
    d: &Decomposition,
    rank: usize,
) -> (Particles, Vec<u64>) {
    let mut mine = Particles::default();
    let mut keys = vec![];
    for i in 0..p.len() {
        if d.owner_of(grid.cell_of(p.pos[i])) == rank {
            mine.push(p.pos[i], p.vel[i], p.spin[i], p.species[i], p.id[i]);
            keys.push(i as u64);
        }
    }
    (mine, keys)
}

/// The whole gas on rank 0, in the order one process stores it, which is the keys'
/// order; None on the other ranks.
pub fn gather_whole(p: &Particles, keys: &[u64], comm: &dyn Comm) -> Option<Particles> {
    let all: Vec<(Particles, Vec<u64>)> = gather_as(comm, &(p, keys));
    if comm.rank() != 0 {
        return None;
    }
    let mut order: Vec<(u64, usize, usize)> = vec![];
    for (r, (_, keys)) in all.iter().enumerate() {
        order.extend(keys.iter().enumerate().map(|(i, &k)| (k, r, i)));
    }
    order.sort_unstable_by_key(|&(k, _, _)| k);
    let mut whole = Particles::default();
    for (_, r, i) in order {
        let q = &all[r].0;
        whole.push(q.pos[i], q.vel[i], q.spin[i], q.species[i], q.id[i]);
    }
    Some(whole)
}

/// The single cells' excluded fractions of this rank's cells next to each other rank's,
/// sent to it, and theirs taken in: every cell within one cell (faces, edges and corners)
/// of this rank's block then holds its value.
pub fn halo_cells(eta: &mut [f64], d: &Decomposition, comm: &dyn Comm) {
    let me = comm.rank();
    let n = d.n;
    let mine = d.blocks[me];
    let mut out: Vec<Vec<(u32, f64)>> = vec![vec![]; comm.size()];
    for (r, b) in d.blocks.iter().enumerate() {
        if r == me || b.cells() == 0 {
            continue;
        }
        // my cells inside the other block grown by one cell
        let lo: [usize; 3] = [0, 1, 2].map(|a| mine.lo[a].max(b.lo[a].saturating_sub(1)));
        let hi: [usize; 3] = [0, 1, 2].map(|a| mine.hi[a].min(b.hi[a] + 1));
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                for i in lo[0]..hi[0] {
                    let c = (k * n[1] + j) * n[0] + i;
                    if eta[c] != 0.0 {
                        out[r].push((c as u32, eta[c]));
                    }
                }
            }
        }
    }
    for from in exchange(comm, &out) {
        for (c, e) in from {
            eta[c as usize] = e;
        }
    }
}

/// A collision step's counts and sums over the ranks.
pub fn reduce_collisions(comm: &dyn Comm, t: &mut super::collide::CellTally) {
    let share = (
        [t.collisions, t.candidates, t.saturated, t.dense_particles],
        [t.virial, t.dense_collision_sum],
    );
    let all = gather_all(comm, &share);
    let counts = |k: usize| all.iter().map(|s| s.0[k]).sum::<u64>();
    let sum = |k: usize| all.iter().fold(Fixed::ZERO, |a, s| a + s.1[k]);
    t.collisions = counts(0);
    t.candidates = counts(1);
    t.saturated = counts(2);
    t.dense_particles = counts(3);
    t.virial = sum(0);
    t.dense_collision_sum = sum(1);
}

/// The fastest speed over the ranks (NaN if any rank has a non-finite one), the particles
/// of the whole gas, and the most any rank holds.
pub fn reduce_speed(comm: &dyn Comm, v_max: f64, particles: u64) -> (f64, u64, u64) {
    let all = gather_all(comm, &(v_max, particles));
    let v = all.iter().fold(0.0f64, |a, &(v, _)| {
        if a.is_finite() && v.is_finite() {
            a.max(v)
        } else {
            f64::NAN
        }
    });
    let most = all.iter().map(|s| s.1).max().unwrap_or(0);
    (v, all.iter().map(|s| s.1).sum(), most)
}

/// Drop the particles marked removed, keeping the others' order and keys.
pub fn compact(p: &mut Particles, keys: &mut Vec<u64>) {
    let keep: Vec<u32> = (0..p.len() as u32)
        .filter(|&i| p.species[i as usize] != REMOVED)
        .collect();
    *keys = permuted(keys, &keep);
    let mut spare = Particles::default();
    p.permute(&keep, &mut spare);
}

/// The grid cut again among the ranks by the particles each holds now (each layer's load
/// summed over the ranks, one more per cell, as at the start). Collective.
pub fn cut_again(p: &Particles, grid: &Grid, comm: &dyn Comm) -> Decomposition {
    let n = grid.n;
    let mut mine = vec![0u64; grid.cell_count()];
    for &x in &p.pos {
        mine[grid.cell_of(x)] += 1;
    }
    Decomposition::bisect(n, comm.size(), &mut |b, axis| {
        let mut load = crate::parallel::rcb::profile_of(n, &mine, b, axis);
        crate::parallel::sum_u64(comm, &mut load);
        let cells_per_layer: usize = (0..3)
            .filter(|&a| a != axis)
            .map(|a| b.hi[a] - b.lo[a])
            .product();
        load.iter_mut().for_each(|l| *l += cells_per_layer as u64);
        load
    })
}

/// The gas's energies per species, (translational, spin), summed over the ranks.
pub fn reduce_energies(comm: &dyn Comm, sums: Vec<(Fixed, Fixed)>) -> Vec<(Fixed, Fixed)> {
    let all = gather_all(comm, &sums);
    (0..sums.len())
        .map(|k| {
            all.iter().fold((Fixed::ZERO, Fixed::ZERO), |a, s| {
                (a.0 + s[k].0, a.1 + s[k].1)
            })
        })
        .collect()
}

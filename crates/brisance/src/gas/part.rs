//! The gas as a part of the time loop: its state (particles, explosive still waiting, the
//! tallies of what crossed its boundaries) and its stages, detonate, drift, inject, sort,
//! collide, each called by the schedule in `sim`.

use super::collide::{
    collide_cell, excluded_fraction, CellParticles, CellTally, CollisionRules, ExcludedRegion,
    Scratch,
};
use super::ranks::HitRun;
use super::{Particles, Pending, Species, MAX_EXCLUDED_FRACTION, REMOVED};
use crate::couple::{DriftTally, Surfaces};
use crate::fixed::Fixed;
use crate::geometry::{dot, Vec3};
use crate::grid::{CellSort, Grid};
use crate::parallel::Comm;
use crate::rng::{stream, Stream};
use rand::Rng as _;
use rand_distr::{Distribution, Gamma, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Particles per drift chunk; fixed so that reductions do not depend on the thread count.
pub const CHUNK: usize = 8192;
/// Particles per collision block (a block is a run of whole cells).
const BLOCK: usize = 4096;

/// Everything of the gas that changes during a run (part of a checkpoint).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GasState {
    pub particles: Particles,
    pub pending: Vec<Pending>,
    pub next_pending: usize,
    /// Fastest particle speed after the last step, m/s (sets the next step).
    pub v_max: f64,
    /// Energy and explosive mass that left through free faces.
    pub outflow_energy: f64,
    pub outflow_explosive_mass: f64,
    pub removed: u64,
    /// Energy of the ambient particles injected through `ambient` faces, J, and their count.
    pub inflow_energy: f64,
    pub injected: u64,
    /// Fractional particle counts carried to the next step, per face.
    pub injection_carry: [f64; 6],
    /// Next free particle id (injected particles get new ones).
    pub next_id: u64,
    pub released_energy: f64,
    pub initial_energy: f64,
    /// Energy of the particles dropped at the end of the blast phase, J.
    pub dropped_energy: f64,
    /// Energy the gas gave to shell parts by its impacts, J (their work on the gas, negated).
    pub work_on_shells: f64,
    /// Energy the gas gave to DEM spheres by its impacts, J.
    pub work_on_spheres: f64,
    pub collisions: u64,
    pub candidates: u64,
    /// Mean collision frequency of co-volume particles in the last step, 1/s.
    pub dense_collision_frequency: f64,
    /// Candidate pairs faster than their group's selection bound (see `collide_group`).
    pub saturated: u64,
    /// Cumulative collisional virial, J (see `CellTally::virial`).
    pub collision_virial: f64,
    pub particle_steps: u64,
}

/// An ambient inflow boundary: the air's ambient state, injected through a face.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Inflow {
    pub face: usize,
    pub species: u8,
    /// Number density, 1/m^3, and thermal speed sqrt(kT/m), m/s.
    pub number_density: f64,
    pub thermal_speed: f64,
}

/// The bounds on the gas step (`run.cell_courant`, `run.max_dt`, `run.collision_courant`).
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct StepLimits {
    /// Fraction of a cell the fastest particle may cross in one step.
    pub cell_courant: f64,
    /// Longest step, s (0: none).
    pub max_dt: f64,
    /// Collisions a co-volume particle may make in one step (0: no bound).
    pub collision_courant: f64,
}

/// The gas part: its state and the scratch buffers its stages reuse every step.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GasPart {
    pub state: GasState,
    pub limits: StepLimits,
    /// Whether the gas hits shell facets, and DEM spheres: their exchanges are terms of
    /// its ledger.
    pub touches_shells: bool,
    pub touches_soil: bool,
    /// The blast phase is over: the particles were dropped and the gas takes no more steps.
    pub ended: bool,
    #[serde(skip)]
    sort: CellSort,
    /// The particles' buffers of the last sort, reused by the next.
    #[serde(skip)]
    spare: Particles,
    #[serde(skip)]
    taus: Vec<f64>,
    #[serde(skip)]
    eta: Vec<f64>,
    #[serde(skip)]
    eta_tmp: Vec<f64>,
    /// Under several ranks: each particle's place in the order one process would store the
    /// whole gas in, aligned with the particles (see `gas::ranks`).
    #[serde(skip)]
    pub(crate) keys: Vec<u64>,
    /// Whether this gas is one rank's share of the gas: then `keys` is kept.
    #[serde(skip)]
    pub(crate) ranked: bool,
    /// Under ranks, the particles of the whole gas after the last step.
    #[serde(skip)]
    pub(crate) whole_count: u64,
    /// Under ranks, the most particles a rank holds over the mean, after the last step.
    #[serde(skip)]
    pub(crate) imbalance: f64,
}

impl GasPart {
    pub fn new(state: GasState, limits: StepLimits) -> GasPart {
        GasPart {
            state,
            limits,
            ..Default::default()
        }
    }

    /// The particles of the whole gas (over every rank, as of the last step under ranks).
    pub fn particle_count(&self) -> usize {
        if self.ranked {
            self.whole_count as usize
        } else {
            self.state.particles.len()
        }
    }

    /// Whether the gas takes part in the step: not after the blast phase, and only while
    /// it has particles, explosive waiting or an inflow.
    pub fn is_active(&self, has_inflow: bool) -> bool {
        let g = &self.state;
        !self.ended && (self.particle_count() > 0 || g.next_pending < g.pending.len() || has_inflow)
    }

    /// The fastest speed the next step has to resolve: the particles', or the activation
    /// speed of explosive still waiting for the burn. (A maximum is exact and the same in
    /// any order; `f64::max` passes over a NaN wherever it comes, and `update_v_max` catches
    /// one after the first step.)
    pub fn initial_v_max(&mut self, species: &[Species]) {
        let vmax_air = self
            .state
            .particles
            .vel
            .iter()
            .map(|v| dot(*v, *v))
            .fold(0.0, f64::max)
            .sqrt();
        let vmax_he = species
            .iter()
            .filter(|s| s.activation_energy > 0.0)
            .map(|s| s.activation_speed())
            .fold(0.0, f64::max);
        self.state.v_max = vmax_air.max(vmax_he);
    }

    /// Largest step the gas allows: the fastest particle crosses `cell_courant` of a cell,
    /// and the co-volume particles make at most `collision_courant` collisions.
    pub fn stable_dt(&self, grid: &Grid) -> f64 {
        let run = &self.limits;
        let mut dt = run.cell_courant * grid.min_edge() / self.state.v_max.max(1e-300);
        if run.max_dt > 0.0 {
            dt = dt.min(run.max_dt);
        }
        if run.collision_courant > 0.0 && self.state.dense_collision_frequency > 0.0 {
            dt = dt.min(run.collision_courant / self.state.dense_collision_frequency);
        }
        dt
    }

    /// Put the particles in cell order. The sort is stable, so within a cell they keep the
    /// order they had: by their cell before the sort, then their place in it, the particles
    /// detonated or let in since then last, in the order they came. That order decides
    /// which pairs collide, and it is a function of the state, not of how the particles
    /// were stored, once the first sort has started it from the ids (`sort_canonical`).
    pub fn sort(&mut self, grid: &Grid) {
        let p = &mut self.state.particles;
        self.sort.sort(grid, &p.pos, &p.species, REMOVED);
        if self.ranked {
            let keys = super::ranks::permuted(&self.keys, self.sort.order());
            p.permute(self.sort.order(), &mut self.spare);
            self.keys = super::ranks::order_cells(p, keys, &self.sort);
        } else {
            p.permute(self.sort.order(), &mut self.spare);
        }
    }

    /// The first sort of a run: into cell order with each cell's particles in id order
    /// (a stable sort of the particles in id order), whatever order they are stored in.
    /// Seeding stores them in id order, so this is then the plain sort.
    pub fn sort_canonical(&mut self, grid: &Grid) {
        let p = &mut self.state.particles;
        if !p.id.windows(2).all(|w| w[0] < w[1]) {
            let mut order: Vec<u32> = (0..p.len() as u32).collect();
            // (ids are unique: an unstable sort is the one order)
            order.sort_unstable_by_key(|&i| p.id[i as usize]);
            p.permute(&order, &mut self.spare);
        }
        self.sort(grid);
    }

    /// Store the particles in a random order (`seed`): for the tests that the results do
    /// not depend on the storage order.
    #[doc(hidden)]
    pub fn shuffle_storage(&mut self, seed: u64) {
        let p = &mut self.state.particles;
        let order = crate::rng::permutation(p.len(), seed);
        p.permute(&order, &mut self.spare);
    }

    /// Activate the antiparallel pairs whose later member the burn has reached by `t1`;
    /// of those, this rank takes the particles in its cells (`owns`). Returns the index of
    /// the first new particle, and how many particles the burn released in all; each new
    /// particle drifts only for the time since its activation.
    pub fn detonate(
        &mut self,
        species: &[Species],
        seed: u64,
        t1: f64,
        owns: &dyn Fn(Vec3) -> bool,
    ) -> (usize, u64) {
        let ranked = self.ranked;
        let s = &mut self.state;
        let first_new = s.particles.len();
        let first_pending = s.next_pending;
        self.taus.clear();
        while s.next_pending + 1 < s.pending.len() {
            let k = s.next_pending;
            let (a, b) = (s.pending[k], s.pending[k + 1]);
            if b.activation_time > t1 {
                break;
            }
            let sp = &species[a.species as usize];
            let e = sp.activation_energy;
            let speed = sp.activation_speed();
            let mut rng = stream(seed, Stream::Detonation, (k / 2) as u64, 0);
            let z: f64 = 2.0 * rng.gen::<f64>() - 1.0;
            let phi: f64 = std::f64::consts::TAU * rng.gen::<f64>();
            let r = (1.0 - z * z).sqrt();
            let v = [speed * r * phi.cos(), speed * r * phi.sin(), speed * z];
            let spin = (1.0 - sp.xi) * e;
            let tau = t1 - b.activation_time;
            for (q, v, place) in [(a, v, k), (b, [-v[0], -v[1], -v[2]], k + 1)] {
                if owns(q.pos) {
                    s.particles.push(q.pos, v, spin, q.species, q.id);
                    self.taus.push(tau);
                    if ranked {
                        self.keys
                            .push(super::ranks::NEW | (place - first_pending) as u64);
                    }
                }
            }
            s.released_energy += 2.0 * e;
            s.next_pending += 2;
        }
        (first_new, (s.next_pending - first_pending) as u64)
    }

    /// Move every particle for the step `dt` (new ones for their time since activation),
    /// reflecting off every surface on the way; particles leaving through free faces are
    /// marked for removal and their energy logged.
    pub fn drift(
        &mut self,
        species: &[Species],
        surfaces: &Surfaces,
        dt: f64,
        first_new: usize,
        comm: &dyn Comm,
    ) -> DriftTally {
        let taus = &self.taus;
        let ranked = self.ranked;
        let p = &mut self.state.particles;
        // (the outflow in fixed point, per chunk: its sum does not depend on the chunking)
        let tallies: Vec<(DriftTally, Fixed, Fixed, Vec<HitRun>)> = p
            .pos
            .par_chunks_mut(CHUNK)
            .zip(p.vel.par_chunks_mut(CHUNK))
            .zip(p.species.par_chunks_mut(CHUNK))
            .zip(p.spin.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (((pos, vel), spec), spin))| {
                let mut t = surfaces.tally();
                let (mut out_energy, mut out_mass) = (Fixed::ZERO, Fixed::ZERO);
                let mut scratch = vec![];
                let mut runs = vec![];
                for i in 0..pos.len() {
                    let gi = c * CHUNK + i;
                    let tau = if gi >= first_new {
                        taus[gi - first_new]
                    } else {
                        dt
                    };
                    let s = spec[i] as usize;
                    let m = species[s].mass;
                    let hits_before = t.sphere_hits.len();
                    let before = ranked.then(|| HitRun::counts(&t));
                    let moved = surfaces.move_particle(
                        &mut pos[i],
                        &mut vel[i],
                        dt,
                        tau,
                        m,
                        &mut t,
                        &mut scratch,
                    );
                    // the hits name their particle; one that left it in the domain with its
                    // final velocity can be replayed against the sphere's motion
                    // (couple::spheres::replay_hits)
                    let hits = &mut t.sphere_hits[hits_before..];
                    for h in hits.iter_mut() {
                        h.particle = gi as u32;
                        h.left = !moved;
                    }
                    if let Some(h) = hits.last_mut() {
                        h.last = moved && h.v_post == vel[i];
                    }
                    if let Some(before) = before {
                        HitRun::record(&mut runs, gi, before, &t);
                    }
                    if !moved {
                        let v = vel[i];
                        out_energy += 0.5 * m * dot(v, v) + spin[i];
                        if !species[s].is_air {
                            out_mass += m;
                        }
                        t.removed += 1;
                        spec[i] = REMOVED;
                    }
                }
                (t, out_energy, out_mass, runs)
            })
            .collect();
        let mut total = surfaces.tally();
        let (mut out_energy, mut out_mass) = (Fixed::ZERO, Fixed::ZERO);
        let mut runs = vec![];
        for (t, e, m, r) in &tallies {
            total.add(t);
            out_energy += *e;
            out_mass += *m;
            runs.extend_from_slice(r);
        }
        if ranked {
            let outflow = [&mut out_energy, &mut out_mass];
            super::ranks::reduce_drift(comm, &mut total, outflow, &runs, (&self.keys, &p.vel));
        }
        total.outflow_energy = out_energy.to_f64();
        total.outflow_explosive_mass = out_mass.to_f64();
        let s = &mut self.state;
        s.outflow_energy += total.outflow_energy;
        s.outflow_explosive_mass += total.outflow_explosive_mass;
        s.removed += total.removed;
        s.work_on_shells += total.work_on_shells.to_f64();
        s.work_on_spheres += total.work_on_spheres.to_f64();
        total
    }

    /// Ambient particles that entered through the inflow faces during the step `dt`
    /// (DSMC inflow): the count follows the one-sided Maxwellian flux `n sigma / sqrt(2 pi)`
    /// per unit area (fractions carried to the next step, so no extra noise), the normal
    /// speed is Rayleigh-distributed `sigma sqrt(-2 ln U)`, the tangential components normal
    /// with variance sigma^2, the spin Gamma(f_s/2) as at seeding, and each particle starts
    /// at a random depth along its path of the step. Every rank draws every face's
    /// particles and keeps those in its cells (`owns`); `released` is how many the burn
    /// let out this step, which come before these in the order of the whole gas.
    #[allow(clippy::too_many_arguments)]
    pub fn inject(
        &mut self,
        species: &[Species],
        inflows: &[Inflow],
        (lo, hi): (Vec3, Vec3),
        seed: u64,
        step: u64,
        dt: f64,
        admissible: &dyn Fn(Vec3) -> bool,
        (owns, released): (&dyn Fn(Vec3) -> bool, u64),
    ) {
        let s = &mut self.state;
        let mut order = released;
        for f in inflows {
            let k = f.face / 2;
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            let area = (hi[a] - lo[a]) * (hi[b] - lo[b]);
            let rate = f.number_density * f.thermal_speed / (2.0 * std::f64::consts::PI).sqrt();
            let expected = rate * area * dt + s.injection_carry[f.face];
            let n = expected.floor();
            s.injection_carry[f.face] = expected - n;
            let sp = &species[f.species as usize];
            let sigma = f.thermal_speed;
            let gamma = (sp.spin_dof > 0.0)
                .then(|| Gamma::new(0.5 * sp.spin_dof, sp.mass * sigma * sigma).unwrap());
            let inward = if f.face % 2 == 0 { 1.0 } else { -1.0 };
            let mut rng = stream(seed, Stream::Injection, step, f.face as u64);
            for _ in 0..n as u64 {
                let u: f64 = rng.gen();
                let vn = sigma * (-2.0 * (1.0 - u).ln()).sqrt();
                let mut v = [0.0; 3];
                v[k] = inward * vn;
                v[a] = sigma
                    * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng);
                v[b] = sigma
                    * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng);
                let mut x = [0.0; 3];
                x[k] = if f.face % 2 == 0 { lo[k] } else { hi[k] };
                x[a] = lo[a] + rng.gen::<f64>() * (hi[a] - lo[a]);
                x[b] = lo[b] + rng.gen::<f64>() * (hi[b] - lo[b]);
                let depth: f64 = rng.gen::<f64>() * dt;
                for j in 0..3 {
                    x[j] = (x[j] + v[j] * depth).clamp(lo[j], hi[j]);
                }
                let spin = gamma.map_or(0.0, |g| g.sample(&mut rng));
                if !admissible(x) {
                    continue;
                }
                s.inflow_energy += 0.5 * sp.mass * dot(v, v) + spin;
                s.injected += 1;
                if owns(x) {
                    s.particles.push(x, v, spin, f.species, s.next_id);
                    if self.ranked {
                        self.keys.push(super::ranks::NEW | order);
                    }
                }
                order += 1;
                s.next_id += 1;
            }
        }
    }

    /// Collisions in every cell, in blocks of whole cells run in parallel; the blocks'
    /// tallies are integers and fixed-point sums, the same for any blocks and thread count.
    #[allow(clippy::too_many_arguments)]
    pub fn collide(
        &mut self,
        rules: &CollisionRules,
        grid: &Grid,
        seed: u64,
        step: u64,
        admissible: &(dyn Fn(Vec3, Vec3) -> bool + Sync),
        around: ExcludedRegion,
        comm: &dyn Comm,
    ) -> CellTally {
        let start = &self.sort.start;
        let blocks = cell_blocks(start, grid.cell_count());
        let species = rules.species;
        let dense = species.iter().any(|s| s.co_volume > 0.0) && self.state.next_pending > 0;
        if dense {
            excluded_fraction(
                species,
                &self.state.particles.species,
                start,
                grid.n,
                grid.cell_volume(),
                &mut self.eta,
                &mut self.eta_tmp,
                around,
            );
        }
        let eta = &self.eta;
        let mut views = block_views(&mut self.state.particles, start, &blocks);
        let tallies: Vec<CellTally> = views
            .par_iter_mut()
            .map_init(Scratch::default, |scratch, (a, b, view)| {
                let mut t = CellTally::default();
                let base = start[*a] as usize;
                for c in *a..*b {
                    let (i0, i1) = (start[c] as usize - base, start[c + 1] as usize - base);
                    if i1 - i0 < 2 {
                        continue;
                    }
                    let mut cell = CellParticles {
                        pos: &mut view.pos[i0..i1],
                        vel: &mut view.vel[i0..i1],
                        spin: &mut view.spin[i0..i1],
                        species: &view.species[i0..i1],
                    };
                    let mut rng = stream(seed, Stream::Collisions, step, c as u64);
                    let chi = if dense {
                        1.0 / (1.0 - eta[c].min(MAX_EXCLUDED_FRACTION))
                    } else {
                        1.0
                    };
                    let ct = collide_cell(
                        rules,
                        &mut cell,
                        grid.corner(c),
                        chi,
                        &mut rng,
                        scratch,
                        admissible,
                    );
                    t.add(&ct);
                }
                t
            })
            .collect();
        let mut total = CellTally::default();
        for t in &tallies {
            total.add(t);
        }
        self.book_collisions(total, comm)
    }

    /// The step's collision counts and sums (over the ranks, under ranks) into the state,
    /// and the co-volume particles' mean collision frequency, which bounds the next step.
    fn book_collisions(&mut self, mut total: CellTally, comm: &dyn Comm) -> CellTally {
        if self.ranked {
            super::ranks::reduce_collisions(comm, &mut total);
        }
        let s = &mut self.state;
        s.collisions += total.collisions;
        s.candidates += total.candidates;
        s.collision_virial += total.virial.to_f64();
        s.saturated += total.saturated;
        s.dense_collision_frequency = if total.dense_particles > 0 {
            total.dense_collision_sum.to_f64() / total.dense_particles as f64
        } else {
            0.0
        };
        total
    }

    /// The fastest speed after the step (it sets the next step); false if some velocity
    /// is not finite. The reduction is the same for any order and any grouping of the
    /// particles: the maximum of finite squares is exact, and a non-finite one anywhere
    /// gives NaN whatever it is combined with.
    pub fn update_v_max(&mut self, species: &[Species], comm: &dyn Comm) -> bool {
        let s = &mut self.state;
        s.v_max = s
            .particles
            .vel
            .par_iter()
            .map(|v| dot(*v, *v))
            // f64::max would drop a NaN; a non-finite speed must reach the check below
            .reduce(
                || 0.0,
                |a, b| {
                    if a.is_finite() && b.is_finite() {
                        a.max(b)
                    } else {
                        f64::NAN
                    }
                },
            )
            .sqrt();
        let mut particles = s.particles.len() as u64;
        if self.ranked {
            let most;
            (s.v_max, particles, most) = super::ranks::reduce_speed(comm, s.v_max, particles);
            self.whole_count = particles;
            self.imbalance = most as f64 * comm.size() as f64 / (particles as f64).max(1.0);
        }
        if !s.v_max.is_finite() {
            return false;
        }
        // explosive still waiting keeps the step bounded by its activation speed
        if s.next_pending < s.pending.len() {
            let sp = &species[s.pending[s.next_pending].species as usize];
            s.v_max = s.v_max.max(sp.activation_speed());
        }
        s.particle_steps += particles;
        true
    }

    /// Per-species laboratory translational and spin energy, summed in fixed point: the
    /// same bits for any storage order of the particles and any chunking.
    pub fn energies(&self, species: &[Species]) -> (Vec<f64>, Vec<f64>) {
        self.energies_on(species, &crate::parallel::Serial::default())
    }

    /// [`GasPart::energies`] of the whole gas, summed over the ranks of `comm` when this gas
    /// is one rank's share of it.
    pub fn energies_on(&self, species: &[Species], comm: &dyn Comm) -> (Vec<f64>, Vec<f64>) {
        let ns = species.len();
        let p = &self.state.particles;
        let add = |mut a: Vec<(Fixed, Fixed)>, b: Vec<(Fixed, Fixed)>| {
            for (x, y) in a.iter_mut().zip(b) {
                x.0 += y.0;
                x.1 += y.1;
            }
            a
        };
        let sums = p
            .vel
            .par_chunks(CHUNK)
            .zip(p.spin.par_chunks(CHUNK))
            .zip(p.species.par_chunks(CHUNK))
            .map(|((v, s), k)| {
                let mut e = vec![(Fixed::ZERO, Fixed::ZERO); ns];
                for i in 0..v.len() {
                    let sp = k[i] as usize;
                    e[sp].0 += 0.5 * species[sp].mass * dot(v[i], v[i]);
                    e[sp].1 += s[i];
                }
                e
            })
            .reduce(|| vec![(Fixed::ZERO, Fixed::ZERO); ns], add);
        let sums = if self.ranked {
            super::ranks::reduce_energies(comm, sums)
        } else {
            sums
        };
        sums.iter().map(|e| (e.0.to_f64(), e.1.to_f64())).unzip()
    }

    /// Remove every particle and the explosive still waiting (the end of the blast phase).
    pub fn clear(&mut self, species: &[Species], comm: &dyn Comm) {
        let (et, es) = self.energies_on(species, comm);
        let s = &mut self.state;
        s.dropped_energy += et.iter().sum::<f64>() + es.iter().sum::<f64>();
        s.particles = Particles::default();
        s.next_pending = s.pending.len();
        s.v_max = 0.0;
        s.dense_collision_frequency = 0.0;
        self.keys.clear();
        self.whole_count = 0;
    }
}

/// Runs of whole cells holding about `BLOCK` particles each (`start`: the cells' starts
/// after the sort), the units the collisions run in parallel.
fn cell_blocks(start: &[u32], nc: usize) -> Vec<(usize, usize)> {
    let mut blocks = vec![];
    let mut c0 = 0;
    for c in 0..nc {
        if (start[c + 1] - start[c0]) as usize >= BLOCK {
            blocks.push((c0, c + 1));
            c0 = c + 1;
        }
    }
    if c0 < nc {
        blocks.push((c0, nc));
    }
    blocks
}

/// Each block's particles as its own mutable view: (first cell, end cell, particles).
fn block_views<'p>(
    p: &'p mut Particles,
    start: &[u32],
    blocks: &[(usize, usize)],
) -> Vec<(usize, usize, CellParticles<'p>)> {
    let mut views = Vec::with_capacity(blocks.len());
    let (mut pos, mut vel, mut spin, mut spec) = (
        &mut p.pos[..],
        &mut p.vel[..],
        &mut p.spin[..],
        &p.species[..],
    );
    for &(a, b) in blocks {
        let len = (start[b] - start[a]) as usize;
        let (p1, p2) = std::mem::take(&mut pos).split_at_mut(len);
        let (v1, v2) = std::mem::take(&mut vel).split_at_mut(len);
        let (s1, s2) = std::mem::take(&mut spin).split_at_mut(len);
        let (k1, k2) = spec.split_at(len);
        pos = p2;
        vel = v2;
        spin = s2;
        spec = k2;
        views.push((
            a,
            b,
            CellParticles {
                pos: p1,
                vel: v1,
                spin: s1,
                species: k1,
            },
        ));
    }
    views
}

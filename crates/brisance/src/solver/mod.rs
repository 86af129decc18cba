//! The step loop: detonate, drift (with walls and faces), sort into cells, collide,
//! sense, output. One place per part; DEM and shells will join between drift and sense.

pub mod setup;

use crate::case::{Case, FaceCondition};
use crate::gas::collide::{
    collide_cell, excluded_fraction, CellParticles, CellTally, CollisionRules, Scratch,
};
use crate::gas::{Particles, Pending, MAX_EXCLUDED_FRACTION, REMOVED};
use crate::geometry::{dot, first_hit, Vec3};
use crate::grid::CellSort;
use crate::output::Writer;
use crate::rng::{stream, Stream};
use crate::sense::{FrontReading, SensorTarget};
use rand::Rng as _;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
pub use setup::Model;
use std::time::Instant;

/// Particles per drift chunk; fixed so that reductions do not depend on the thread count.
const CHUNK: usize = 8192;
/// Particles per collision block (a block is a run of whole cells).
const BLOCK: usize = 4096;
/// Relative energy-ledger residual beyond which a run is declared unstable. The exchange
/// rules conserve energy exactly, so anything above round-off is a defect.
pub const LEDGER_TOLERANCE: f64 = 1e-8;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Timing {
    pub detonate: f64,
    pub drift: f64,
    pub sort: f64,
    pub collide: f64,
    pub sense: f64,
    pub output: f64,
}

impl Timing {
    pub fn total(&self) -> f64 {
        self.detonate + self.drift + self.sort + self.collide + self.sense + self.output
    }
    pub fn phases(&self) -> [(&'static str, f64); 6] {
        [
            ("detonate", self.detonate),
            ("drift+walls", self.drift),
            ("cell sort", self.sort),
            ("collisions", self.collide),
            ("sensors+diagnostics", self.sense),
            ("output", self.output),
        ]
    }
}

/// Everything that changes during a run; a checkpoint is this plus the resolved case.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct State {
    pub t: f64,
    pub step: u64,
    pub particles: Particles,
    pub pending: Vec<Pending>,
    pub next_pending: usize,
    /// Fastest particle speed after the last step, m/s (sets the next step).
    pub v_max: f64,
    /// Cumulative normal impulse per sensor, N s.
    pub sensor_impulse: Vec<f64>,
    pub sensor_impulse_last: Vec<f64>,
    pub t_last_history: f64,
    /// Energy and explosive mass that left through free faces.
    pub outflow_energy: f64,
    pub outflow_explosive_mass: f64,
    pub removed: u64,
    pub released_energy: f64,
    pub initial_energy: f64,
    pub collisions: u64,
    pub candidates: u64,
    /// Mean collision frequency of co-volume particles in the last step, 1/s.
    pub dense_collision_frequency: f64,
    /// Candidate pairs faster than their group's selection bound (see `collide_group`).
    pub saturated: u64,
    /// Cumulative collisional virial, J (see `CellTally::virial`).
    pub collision_virial: f64,
    pub particle_steps: u64,
    pub next_history: u64,
    pub next_snapshot: u64,
    pub snapshot_times_done: usize,
    pub energy_rows: Vec<Vec<f64>>,
    pub sensor_rows: Vec<Vec<f64>>,
    pub front_rows: Vec<Vec<f64>>,
    pub snapshots: Vec<(f64, String)>,
    pub max_ledger_residual: f64,
    pub timing: Timing,
    pub last_front: Option<FrontReading>,
}

#[derive(Debug)]
pub enum RunError {
    Setup(String),
    Io(String),
    Unstable(String),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Setup(m) => write!(f, "setup failed: {m}"),
            RunError::Io(m) => write!(f, "output failed: {m}"),
            RunError::Unstable(m) => write!(f, "run stopped, unstable: {m}"),
        }
    }
}
impl std::error::Error for RunError {}

/// What a progress callback sees after each step.
pub struct Progress {
    pub t: f64,
    pub end_time: f64,
    pub step: u64,
    pub particles: usize,
}

#[derive(Default)]
struct DriftTally {
    sensor: Vec<f64>,
    outflow_energy: f64,
    outflow_explosive_mass: f64,
    removed: u64,
}

pub struct Simulation {
    pub model: Model,
    pub state: State,
    sort: CellSort,
    taus: Vec<f64>,
    eta: Vec<f64>,
    eta_tmp: Vec<f64>,
    pub writer: Option<Writer>,
    pub checkpoint_every: Option<f64>,
    next_checkpoint: f64,
    /// Stop (with a checkpoint) once simulated time reaches this; resume continues.
    pub stop_at: Option<f64>,
}

impl Simulation {
    pub fn new(case: &Case) -> Result<Simulation, RunError> {
        let (model, init) = setup::build(case).map_err(RunError::Setup)?;
        let mut state = State {
            particles: init.particles,
            pending: init.pending,
            ..Default::default()
        };
        state.initial_energy = init.air_energy;
        state.sensor_impulse = vec![0.0; model.sensors.len()];
        state.sensor_impulse_last = vec![0.0; model.sensors.len()];
        let vmax_air = state
            .particles
            .vel
            .iter()
            .map(|v| dot(*v, *v))
            .fold(0.0, f64::max)
            .sqrt();
        let vmax_he = model
            .species
            .iter()
            .filter(|s| s.activation_energy > 0.0)
            .map(|s| s.activation_speed())
            .fold(0.0, f64::max);
        state.v_max = vmax_air.max(vmax_he);
        let mut sim = Simulation {
            model,
            state,
            sort: CellSort::default(),
            taus: vec![],
            eta: vec![],
            eta_tmp: vec![],
            writer: None,
            checkpoint_every: None,
            next_checkpoint: 0.0,
            stop_at: None,
        };
        sim.sort.sort(&sim.model.grid, &mut sim.state.particles);
        Ok(sim)
    }

    /// Rebuild a simulation from a checkpoint's resolved case and state.
    pub fn from_checkpoint(case: &Case, state: State) -> Result<Simulation, RunError> {
        let mut sim = Simulation::new(case)?;
        // no sort here: the straight run sorts only after the next drift, and the order of
        // particles within a cell decides which pairs collide
        sim.state = state;
        Ok(sim)
    }

    pub fn end_time(&self) -> f64 {
        self.model.case.run.end_time
    }

    fn next_event(&self) -> f64 {
        let o = &self.model.case.output;
        let end = self.end_time();
        let mut e = end;
        e = e.min(self.state.next_history as f64 * o.history_interval);
        if o.vtk {
            e = e.min(self.state.next_snapshot as f64 * o.snapshot_interval);
            if let Some(t) = o.snapshot_times.get(self.state.snapshot_times_done) {
                e = e.min(*t);
            }
        }
        // k * interval may land a rounding error short of the end time: one event, not two
        if end - e <= 1e-9 * end {
            end
        } else {
            e
        }
    }

    /// Record the initial rows (t = 0) and open the outputs.
    pub fn start(&mut self) -> Result<(), RunError> {
        self.next_checkpoint = self
            .checkpoint_every
            .map_or(f64::INFINITY, |c| ((self.state.t / c).floor() + 1.0) * c);
        if self.state.step == 0 && self.state.next_history == 0 {
            self.events()?;
        }
        Ok(())
    }

    /// Run to the end time, calling `progress` after every step.
    pub fn run(&mut self, progress: &mut dyn FnMut(&Progress)) -> Result<(), RunError> {
        self.start()?;
        while self.state.t < self.end_time() {
            self.step()?;
            progress(&Progress {
                t: self.state.t,
                end_time: self.end_time(),
                step: self.state.step,
                particles: self.state.particles.len(),
            });
            if self.stop_at.is_some_and(|t| self.state.t >= t) && self.state.t < self.end_time() {
                return self.write_checkpoint();
            }
            if self.state.t >= self.next_checkpoint {
                self.write_checkpoint()?;
                let c = self.checkpoint_every.unwrap();
                self.next_checkpoint = ((self.state.t / c).floor() + 1.0) * c;
            }
        }
        if let Some(w) = self.writer.as_mut() {
            let t0 = Instant::now();
            w.finish(&self.model, &self.state).map_err(RunError::Io)?;
            self.state.timing.output += t0.elapsed().as_secs_f64();
        }
        Ok(())
    }

    pub fn write_checkpoint(&mut self) -> Result<(), RunError> {
        if let Some(w) = self.writer.as_ref() {
            w.checkpoint(&self.model, &self.state)
                .map_err(RunError::Io)?;
        }
        Ok(())
    }

    /// One gas step.
    pub fn step(&mut self) -> Result<(), RunError> {
        let run = &self.model.case.run;
        let t0 = self.state.t;
        let mut dt = run.cell_courant * self.model.grid.min_edge() / self.state.v_max.max(1e-300);
        if run.max_dt > 0.0 {
            dt = dt.min(run.max_dt);
        }
        if run.collision_courant > 0.0 && self.state.dense_collision_frequency > 0.0 {
            dt = dt.min(run.collision_courant / self.state.dense_collision_frequency);
        }
        let event = self.next_event();
        let t1 = if t0 + dt >= event - 1e-12 * event.abs() {
            event
        } else {
            t0 + dt
        };
        let dt = t1 - t0;

        // detonate: activate antiparallel pairs whose later member the burn has reached
        let clock = Instant::now();
        let first_new = self.state.particles.len();
        self.taus.clear();
        let seed = run.seed;
        while self.state.next_pending + 1 < self.state.pending.len() {
            let k = self.state.next_pending;
            let (a, b) = (self.state.pending[k], self.state.pending[k + 1]);
            if b.activation_time > t1 {
                break;
            }
            let sp = &self.model.species[a.species as usize];
            let e = sp.activation_energy;
            let speed = sp.activation_speed();
            let mut rng = stream(seed, Stream::Detonation, (k / 2) as u64, 0);
            let z: f64 = 2.0 * rng.gen::<f64>() - 1.0;
            let phi: f64 = std::f64::consts::TAU * rng.gen::<f64>();
            let r = (1.0 - z * z).sqrt();
            let v = [speed * r * phi.cos(), speed * r * phi.sin(), speed * z];
            let spin = (1.0 - sp.xi) * e;
            let p = &mut self.state.particles;
            p.push(a.pos, v, spin, a.species, a.id);
            p.push(b.pos, [-v[0], -v[1], -v[2]], spin, b.species, b.id);
            let tau = t1 - b.activation_time;
            self.taus.push(tau);
            self.taus.push(tau);
            self.state.released_energy += 2.0 * e;
            self.state.next_pending += 2;
        }
        self.state.timing.detonate += clock.elapsed().as_secs_f64();

        // drift, reflecting off walls and mirror faces within the step
        let clock = Instant::now();
        let tally = self.drift(dt, first_new);
        for (acc, d) in self.state.sensor_impulse.iter_mut().zip(&tally.sensor) {
            *acc += d;
        }
        self.state.outflow_energy += tally.outflow_energy;
        self.state.outflow_explosive_mass += tally.outflow_explosive_mass;
        self.state.removed += tally.removed;
        self.state.timing.drift += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        self.sort.sort(&self.model.grid, &mut self.state.particles);
        self.state.timing.sort += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let ct = self.collide(dt);
        self.state.collisions += ct.collisions;
        self.state.candidates += ct.candidates;
        self.state.collision_virial += ct.virial;
        self.state.saturated += ct.saturated;
        self.state.dense_collision_frequency = if ct.dense_particles > 0 {
            ct.dense_collision_sum / ct.dense_particles as f64
        } else {
            0.0
        };
        self.state.timing.collide += clock.elapsed().as_secs_f64();

        // the fastest speed after collisions sets the next step
        self.state.v_max = self
            .state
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
        if !self.state.v_max.is_finite() {
            return self.fail(format!(
                "non-finite particle velocity at t = {t1:.6e} s (step {})",
                self.state.step + 1
            ));
        }
        // explosive still waiting keeps the step bounded by its activation speed
        if self.state.next_pending < self.state.pending.len() {
            let s =
                &self.model.species[self.state.pending[self.state.next_pending].species as usize];
            self.state.v_max = self.state.v_max.max(s.activation_speed());
        }
        self.state.particle_steps += self.state.particles.len() as u64;
        self.state.t = t1;
        self.state.step += 1;
        self.events()
    }

    fn fail(&mut self, why: String) -> Result<(), RunError> {
        if let Some(w) = self.writer.as_mut() {
            let _ = w.checkpoint(&self.model, &self.state);
            let _ = w.finish(&self.model, &self.state);
        }
        Err(RunError::Unstable(why))
    }

    fn drift(&mut self, dt: f64, first_new: usize) -> DriftTally {
        let model = &self.model;
        let nsens = model.sensors.len();
        let taus = &self.taus;
        let p = &mut self.state.particles;
        let tallies: Vec<DriftTally> = p
            .pos
            .par_chunks_mut(CHUNK)
            .zip(p.vel.par_chunks_mut(CHUNK))
            .zip(p.species.par_chunks_mut(CHUNK))
            .zip(p.spin.par_chunks(CHUNK))
            .enumerate()
            .map(|(c, (((pos, vel), spec), spin))| {
                let mut t = DriftTally {
                    sensor: vec![0.0; nsens],
                    ..Default::default()
                };
                for i in 0..pos.len() {
                    let gi = c * CHUNK + i;
                    let tau = if gi >= first_new {
                        taus[gi - first_new]
                    } else {
                        dt
                    };
                    let s = spec[i] as usize;
                    let m = model.species[s].mass;
                    if !move_particle(model, &mut pos[i], &mut vel[i], tau, m, &mut t.sensor) {
                        let v = vel[i];
                        t.outflow_energy += 0.5 * m * dot(v, v) + spin[i];
                        if !model.species[s].is_air {
                            t.outflow_explosive_mass += m;
                        }
                        t.removed += 1;
                        spec[i] = REMOVED;
                    }
                }
                t
            })
            .collect();
        let mut total = DriftTally {
            sensor: vec![0.0; nsens],
            ..Default::default()
        };
        for t in tallies {
            for (a, b) in total.sensor.iter_mut().zip(&t.sensor) {
                *a += b;
            }
            total.outflow_energy += t.outflow_energy;
            total.outflow_explosive_mass += t.outflow_explosive_mass;
            total.removed += t.removed;
        }
        total
    }

    fn collide(&mut self, dt: f64) -> CellTally {
        let model = &self.model;
        let grid = &model.grid;
        let rules = CollisionRules::new(
            &model.species,
            model.exchange,
            dt,
            grid.h,
            model.case.gas.subcell_target as usize,
        );
        let start = &self.sort.start;
        // blocks of whole cells holding about BLOCK particles each
        let mut blocks: Vec<(usize, usize)> = vec![];
        let nc = grid.cell_count();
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
        let dense = model.species.iter().any(|s| s.co_volume > 0.0) && self.state.next_pending > 0;
        if dense {
            excluded_fraction(
                &model.species,
                &self.state.particles.species,
                start,
                grid.n,
                grid.cell_volume(),
                &mut self.eta,
                &mut self.eta_tmp,
            );
        }
        let eta = &self.eta;
        let p = &mut self.state.particles;
        let mut views: Vec<(usize, usize, CellParticles)> = Vec::with_capacity(blocks.len());
        {
            let (mut pos, mut vel, mut spin, mut spec) = (
                &mut p.pos[..],
                &mut p.vel[..],
                &mut p.spin[..],
                &p.species[..],
            );
            for &(a, b) in &blocks {
                let len = (start[b] - start[a]) as usize;
                let (p1, p2) = std::mem::take(&mut pos).split_at_mut(len);
                let (v1, v2) = std::mem::take(&mut vel).split_at_mut(len);
                let (s1, s2) = std::mem::take(&mut spin).split_at_mut(len);
                let (k1, k2) = spec.split_at(len);
                pos = p2;
                vel = v2;
                spin = s2;
                spec = k1;
                views.push((
                    a,
                    b,
                    CellParticles {
                        pos: p1,
                        vel: v1,
                        spin: s1,
                        species: spec,
                    },
                ));
                spec = k2;
            }
        }
        let seed = model.case.run.seed;
        let step = self.state.step;
        let admissible = |x: Vec3| model.admissible(x);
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
                        &rules,
                        &mut cell,
                        grid.corner(c),
                        chi,
                        &mut rng,
                        scratch,
                        &admissible,
                    );
                    t.add(&ct);
                }
                t
            })
            .collect();
        // in block order, so that the float sums do not depend on the thread count
        let mut total = CellTally::default();
        for t in &tallies {
            total.add(t);
        }
        total
    }

    /// Per-species laboratory translational and spin energy, in a fixed reduction order.
    pub fn energies(&self) -> (Vec<f64>, Vec<f64>) {
        let ns = self.model.species.len();
        let p = &self.state.particles;
        let parts: Vec<(Vec<f64>, Vec<f64>)> = p
            .vel
            .par_chunks(CHUNK)
            .zip(p.spin.par_chunks(CHUNK))
            .zip(p.species.par_chunks(CHUNK))
            .map(|((v, s), k)| {
                let mut et = vec![0.0; ns];
                let mut es = vec![0.0; ns];
                for i in 0..v.len() {
                    let sp = k[i] as usize;
                    et[sp] += 0.5 * self.model.species[sp].mass * dot(v[i], v[i]);
                    es[sp] += s[i];
                }
                (et, es)
            })
            .collect();
        let mut et = vec![0.0; ns];
        let mut es = vec![0.0; ns];
        for (a, b) in parts {
            for k in 0..ns {
                et[k] += a[k];
                es[k] += b[k];
            }
        }
        (et, es)
    }

    /// Histories, snapshots and the energy check at the event times that `t` has reached.
    fn events(&mut self) -> Result<(), RunError> {
        let o = &self.model.case.output;
        let (history_interval, snapshot_interval, vtk) =
            (o.history_interval, o.snapshot_interval, o.vtk);
        let t = self.state.t;
        let reached = |e: f64| t >= e - 1e-12 * e.abs();
        let clock = Instant::now();
        let last_row = self.state.energy_rows.last().map(|r| r[0]);
        let due = reached(self.state.next_history as f64 * history_interval);
        if due || (reached(self.end_time()) && last_row.is_none_or(|r| r < t * (1.0 - 1e-12))) {
            while reached(self.state.next_history as f64 * history_interval) {
                self.state.next_history += 1;
            }
            self.history()?;
        }
        self.state.timing.sense += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        if vtk {
            let mut snap = false;
            while reached(self.state.next_snapshot as f64 * snapshot_interval) {
                self.state.next_snapshot += 1;
                snap = true;
            }
            let times = &self.model.case.output.snapshot_times;
            while let Some(&ts) = times.get(self.state.snapshot_times_done) {
                if !reached(ts) {
                    break;
                }
                self.state.snapshot_times_done += 1;
                snap = true;
            }
            if snap
                || (reached(self.end_time()) && self.state.snapshots.last().is_none_or(|s| s.0 < t))
            {
                if let Some(w) = self.writer.as_mut() {
                    let name = w.snapshot(&self.model, &self.state).map_err(RunError::Io)?;
                    self.state.snapshots.push((t, name));
                    w.write_series(&self.state.snapshots)
                        .map_err(RunError::Io)?;
                }
            }
        }
        self.state.timing.output += clock.elapsed().as_secs_f64();
        Ok(())
    }

    fn history(&mut self) -> Result<(), RunError> {
        let t = self.state.t;
        let (et, es) = self.energies();
        let ttot: f64 = et.iter().sum();
        let stot: f64 = es.iter().sum();
        let total = ttot + stot;
        let reference = self.state.initial_energy + self.state.released_energy;
        let residual = if reference > 0.0 {
            (total + self.state.outflow_energy - reference) / reference
        } else {
            0.0
        };
        let mut row = vec![t, ttot, stot, total];
        for k in 0..et.len() {
            row.push(et[k]);
            row.push(es[k]);
        }
        row.push(self.state.outflow_energy);
        row.push(self.state.released_energy);
        row.push(residual);
        self.state.energy_rows.push(row);
        self.state.max_ledger_residual = self.state.max_ledger_residual.max(residual.abs());

        let dt = t - self.state.t_last_history;
        let mut srow = vec![t];
        for (k, s) in self.model.sensors.iter().enumerate() {
            let dj = self.state.sensor_impulse[k] - self.state.sensor_impulse_last[k];
            let force = if dt > 0.0 { dj / dt } else { 0.0 };
            srow.extend([force, force / s.area, self.state.sensor_impulse[k]]);
        }
        self.state.sensor_rows.push(srow);
        self.state
            .sensor_impulse_last
            .clone_from(&self.state.sensor_impulse);
        self.state.t_last_history = t;

        if let Some(f) = &self.model.front {
            let removed_he = self.state.outflow_explosive_mass;
            let r = f.measure(
                &self.state.particles,
                &self.state.pending[self.state.next_pending..],
                &self.model.species,
                removed_he,
            );
            self.state.front_rows.push(vec![
                t,
                r.radius,
                r.peak_air_density,
                r.he_99_radius,
                r.peak_air_density_radius,
                r.peak_air_pressure,
            ]);
            self.state.last_front = Some(r);
        }
        if let Some(w) = self.writer.as_mut() {
            w.append_histories(&self.model, &self.state)
                .map_err(RunError::Io)?;
        }
        if !total.is_finite() || residual.abs() > LEDGER_TOLERANCE {
            return self.fail(format!(
                "energy ledger residual {residual:.3e} (relative) at t = {t:.6e} s, step {}: gas {total:.6e} J + outflow {:.6e} J against initial {:.6e} J + released {:.6e} J",
                self.state.step, self.state.outflow_energy, self.state.initial_energy, self.state.released_energy
            ));
        }
        Ok(())
    }
}

/// Move one particle for `tau`, reflecting off walls and mirror faces on the way (swept:
/// hits are found along the whole path, so no step length lets a particle pass through a
/// wall). Returns false if it left through a free face.
#[inline]
fn move_particle(
    model: &Model,
    x: &mut Vec3,
    v: &mut Vec3,
    mut tau: f64,
    m: f64,
    sensor: &mut [f64],
) -> bool {
    let lo = model.domain_lo;
    let hi = model.domain_hi;
    for _ in 0..32 {
        let d = [v[0] * tau, v[1] * tau, v[2] * tau];
        let mut best_s = f64::INFINITY;
        let mut best: Option<(SensorTarget, Vec3)> = None;
        for k in 0..3 {
            let e = x[k] + d[k];
            if e < lo[k] {
                let s = ((lo[k] - x[k]) / d[k]).clamp(0.0, 1.0);
                if s < best_s {
                    best_s = s;
                    let mut n = [0.0; 3];
                    n[k] = 1.0;
                    best = Some((SensorTarget::Face(2 * k), n));
                }
            } else if e > hi[k] {
                let s = ((hi[k] - x[k]) / d[k]).clamp(0.0, 1.0);
                if s < best_s {
                    best_s = s;
                    let mut n = [0.0; 3];
                    n[k] = -1.0;
                    best = Some((SensorTarget::Face(2 * k + 1), n));
                }
            }
        }
        for (w, wall) in model.walls.iter().enumerate() {
            if let Some((s, n)) = first_hit(&wall.shape, wall.gas_side, *x, d) {
                if s < best_s {
                    best_s = s;
                    best = Some((SensorTarget::Wall(w), n));
                }
            }
        }
        let Some((target, n)) = best else {
            *x = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
            return true;
        };
        *x = [
            x[0] + best_s * d[0],
            x[1] + best_s * d[1],
            x[2] + best_s * d[2],
        ];
        tau *= 1.0 - best_s;
        if let SensorTarget::Face(f) = target {
            if model.faces[f] == FaceCondition::Free {
                return false;
            }
            // land exactly on the face
            let k = f / 2;
            x[k] = if f % 2 == 0 { lo[k] } else { hi[k] };
        }
        let vn = dot(*v, n);
        if vn < 0.0 {
            *v = [
                v[0] - 2.0 * vn * n[0],
                v[1] - 2.0 * vn * n[1],
                v[2] - 2.0 * vn * n[2],
            ];
            let j = -2.0 * m * vn;
            for (k, s) in model.sensors.iter().enumerate() {
                if s.catches(target, *x) {
                    sensor[k] += j;
                }
            }
        }
        if tau <= 0.0 {
            break;
        }
    }
    for k in 0..3 {
        x[k] = x[k].clamp(lo[k], hi[k]);
    }
    true
}

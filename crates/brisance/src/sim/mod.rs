//! The clock, the schedule and the energy ledger: parts (the gas now; shells and DEM
//! spheres join the same way) own their state and stages, and one gas step calls them in
//! the order of the pipeline: detonate, drift against every surface, inject, sort, collide.
//! Output and checkpoints are the driver's (`crate::driver`), not this module's.

pub mod dem;
mod ledger;
pub mod packing;
pub mod setup;
pub mod shells;

use crate::couple::{CellLists, FacetPart, SphereSet, Surfaces};
use crate::gas::collide::CollisionRules;
use crate::gas::part::{GasPart, GasState};
use crate::geometry::{add, Vec3};
use dem::DemBody;
pub use ledger::{EnergyTerm, Role, COUPLED_LEDGER_TOLERANCE, LEDGER_TOLERANCE};
use serde::{Deserialize, Serialize};
pub use setup::Model;
use shells::ShellBody;
use std::time::Instant;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Timing {
    pub detonate: f64,
    pub drift: f64,
    pub sort: f64,
    pub collide: f64,
    pub shells: f64,
    pub dem: f64,
    pub sense: f64,
    pub output: f64,
}

impl Timing {
    pub fn total(&self) -> f64 {
        self.detonate
            + self.drift
            + self.sort
            + self.collide
            + self.shells
            + self.dem
            + self.sense
            + self.output
    }
    pub fn phases(&self) -> [(&'static str, f64); 8] {
        [
            ("detonate", self.detonate),
            ("drift+walls", self.drift),
            ("cell sort", self.sort),
            ("collisions", self.collide),
            ("shells", self.shells),
            ("dem", self.dem),
            ("sensors+diagnostics", self.sense),
            ("output", self.output),
        ]
    }
}

/// Everything of the simulation that changes during a run (with the driver's counters,
/// a checkpoint).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SimState {
    pub t: f64,
    pub step: u64,
    pub gas: GasState,
    pub shells: Vec<ShellBody>,
    /// Cumulative normal impulse per sensor, N s.
    pub sensor_impulse: Vec<f64>,
    pub timing: Timing,
    pub blast_over: bool,
    pub done: bool,
    pub shell_substeps: u64,
    pub dem: Option<DemBody>,
    pub dem_substeps: u64,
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

/// The shell facets of the current gas step, listed by cell (rebuilt every step).
#[derive(Default)]
struct FacetScratch {
    parts: Vec<FacetPart>,
    lists: CellLists,
    ids: Vec<(u32, u32)>,
    boxes: Vec<(Vec3, Vec3)>,
}

/// The DEM spheres of the current gas step, listed by cell.
#[derive(Default)]
struct SphereScratch {
    set: SphereSet,
    lists: dem::SphereLists,
}

/// The model and its parts on one clock.
pub struct Sim {
    pub model: Model,
    pub t: f64,
    pub step: u64,
    pub gas: GasPart,
    pub shells: Vec<ShellBody>,
    pub sensor_impulse: Vec<f64>,
    pub timing: Timing,
    /// The blast phase is over (particles dropped, shells ringing down).
    pub blast_over: bool,
    /// The shells have rung down: the run is complete before its end time.
    pub done: bool,
    /// Shell sub-steps taken so far.
    pub shell_substeps: u64,
    /// The soil, if the case has one.
    pub dem: Option<DemBody>,
    /// DEM sub-steps taken so far.
    pub dem_substeps: u64,
    facets: FacetScratch,
    spheres: SphereScratch,
}

impl Sim {
    pub fn new(case: &crate::Case) -> Result<Sim, RunError> {
        let (model, init) = setup::build(case).map_err(RunError::Setup)?;
        let gas = GasState {
            particles: init.particles,
            pending: init.pending,
            initial_energy: init.air_energy,
            next_id: init.next_id,
            ..Default::default()
        };
        let mut sim = Sim {
            sensor_impulse: vec![0.0; model.sensors.len()],
            gas: GasPart::new(gas),
            shells: init.shells,
            dem: init.dem,
            dem_substeps: 0,
            blast_over: false,
            done: false,
            shell_substeps: 0,
            model,
            t: 0.0,
            step: 0,
            timing: Timing::default(),
            facets: FacetScratch::default(),
            spheres: SphereScratch::default(),
        };
        sim.gas.initial_v_max(&sim.model.species);
        sim.gas.sort(&sim.model.grid);
        Ok(sim)
    }

    pub fn state(&self) -> SimState {
        SimState {
            t: self.t,
            step: self.step,
            gas: self.gas.state.clone(),
            shells: self.shells.clone(),
            sensor_impulse: self.sensor_impulse.clone(),
            timing: self.timing.clone(),
            blast_over: self.blast_over,
            done: self.done,
            shell_substeps: self.shell_substeps,
            dem: self.dem.clone(),
            dem_substeps: self.dem_substeps,
        }
    }

    /// Continue from a saved state. No sort here: the straight run sorts only after the
    /// next drift, and the order of particles within a cell decides which pairs collide.
    pub fn restore(&mut self, s: SimState) {
        self.t = s.t;
        self.step = s.step;
        self.gas.state = s.gas;
        self.shells = s.shells;
        self.sensor_impulse = s.sensor_impulse;
        self.timing = s.timing;
        self.blast_over = s.blast_over;
        self.done = s.done;
        self.shell_substeps = s.shell_substeps;
        self.dem = s.dem;
        self.dem_substeps = s.dem_substeps;
    }

    /// Whether the gas takes part in the step: not after the blast phase, and only while
    /// it has particles, explosive waiting or an inflow.
    pub fn gas_active(&self) -> bool {
        let g = &self.gas.state;
        !self.blast_over
            && (!g.particles.is_empty()
                || g.next_pending < g.pending.len()
                || !self.model.inflows.is_empty())
    }

    /// The shells' sub-step limit: their Courant step times `run.shell_courant`.
    fn shell_dt(&self) -> f64 {
        let c = self.model.case.run.shell_courant;
        self.shells
            .iter()
            .map(|b| c * b.stable_dt())
            .fold(f64::INFINITY, f64::min)
    }

    pub fn end_time(&self) -> f64 {
        self.model.case.run.end_time
    }

    /// How often the gas grid's lists of the spheres were rebuilt.
    pub fn sphere_list_builds(&self) -> u64 {
        self.spheres.lists.builds
    }

    /// The DEM's stable step (infinite without spheres).
    fn dem_dt(&self) -> f64 {
        match &self.dem {
            Some(d) if !d.frozen => d.part.stable_dt(),
            _ => f64::INFINITY,
        }
    }

    /// The step of the schedule: the gas step while the gas is active (the shells and the
    /// DEM sub-cycle inside it), the shells' or the DEM's own step after.
    pub fn stable_dt(&self) -> f64 {
        if !self.gas_active() {
            return self.shell_dt().min(self.dem_dt());
        }
        let g = self.gas.stable_dt(&self.model.grid, &self.model.case.run);
        let h = self.shell_dt();
        // a gas step longer than the shells' is a whole number of their steps, so that the
        // shells sub-cycle with one constant step instead of one that changes every gas step
        if g > h {
            (g / h).floor() * h
        } else {
            g
        }
    }

    /// The time the blast phase ends, if the case has one and it is still ahead (the phase
    /// ends at the first step that reaches it).
    pub fn blast_end(&self) -> Option<f64> {
        let t = self.model.case.run.particle_end_time;
        (t > 0.0 && !self.blast_over).then_some(t)
    }

    fn end_blast(&mut self) {
        self.gas.clear(&self.model.species);
        let start = 0.2 * self.model.case.run.particle_end_time;
        for b in &mut self.shells {
            // the loads still held in a part's impulse reservoir are dropped with the gas
            if b.impulse_decay_time > 0.0 {
                self.gas.state.dropped_energy += b.reservoir_energy();
            }
            b.start_ring_down(start);
        }
        // the sand's load ends with the gas's: the spheres are held where they are and no
        // longer touch the plate, which rings down alone
        if let Some(d) = self.dem.as_mut() {
            d.frozen = true;
        }
        self.blast_over = true;
    }

    /// One step of the schedule, ending at `event` if the stable step would pass it. With
    /// the shells alone (no gas), the steps up to `event` share its interval evenly instead
    /// of the last one being cut short: see [`even_step`].
    pub fn advance(&mut self, event: f64) -> Result<(), RunError> {
        if let Some(te) = self.blast_end() {
            if self.t >= te * (1.0 - 1e-12) {
                self.end_blast();
            }
        }
        let t0 = self.t;
        let dt = self.stable_dt();
        let t1 = if t0 + dt >= event - 1e-12 * event.abs() {
            event
        } else if self.gas_active() {
            t0 + dt
        } else {
            t0 + even_step(event - t0, dt)
        };
        let dt = t1 - t0;

        // shells first: their facets then move from where they were to where they are
        let clock = Instant::now();
        let max_sub = self.shell_dt();
        // (the gas takes part or not for the whole step: the shells do not change that)
        let gas = self.gas_active();
        self.facets.parts.clear();
        let mut shell_x0 = vec![];
        for b in &mut self.shells {
            let x0 = (gas || self.dem.is_some()).then(|| b.part.x.clone());
            self.shell_substeps += b.advance(t0, dt, max_sub);
            if let Some(x0) = x0 {
                if gas {
                    self.facets.parts.push(b.facets(x0.clone(), dt));
                }
                shell_x0.push(x0);
            }
        }
        self.timing.shells += clock.elapsed().as_secs_f64();
        // then the soil, against the shells' facets moving over the step
        let mut sphere_x0 = vec![];
        if let Some(d) = self.dem.as_mut().filter(|d| !d.frozen) {
            let clock = Instant::now();
            if gas {
                sphere_x0 = d.positions_by_id();
            }
            self.dem_substeps += d
                .advance(dt, &mut self.shells, &shell_x0)
                .map_err(|m| RunError::Unstable(format!("{m} (at t = {t1:.6e} s)")))?;
            if gas {
                d.sphere_set(&sphere_x0, dt, &mut self.spheres.set);
                self.spheres
                    .lists
                    .update(&self.model.grid, &self.spheres.set, &d.part.id, dt);
            }
            self.timing.dem += clock.elapsed().as_secs_f64();
        }
        if gas {
            self.gas_step(t0, t1)?;
        }
        if self.blast_over
            && self.shells.iter().all(|b| {
                b.kinetic_energy() <= self.model.case.run.ring_down_fraction * b.peak_kinetic
            })
        {
            self.done = true;
        }
        self.t = t1;
        self.step += 1;
        Ok(())
    }

    /// The gas stages of one step, from `t0` to `t1`.
    fn gas_step(&mut self, t0: f64, t1: f64) -> Result<(), RunError> {
        let dt = t1 - t0;
        let seed = self.model.case.run.seed;
        let model = &self.model;
        if !self.facets.parts.is_empty() {
            let f = &mut self.facets;
            f.ids.clear();
            for (p, part) in f.parts.iter().enumerate() {
                f.ids
                    .extend((0..part.tris.len() as u32).map(|k| (p as u32, k)));
            }
            let parts = &f.parts;
            f.boxes.clear();
            f.boxes.extend(f.ids.iter().map(|&(p, k)| {
                let part = &parts[p as usize];
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for &i in &part.tris[k as usize] {
                    for x in [part.x0[i as usize], part.x1[i as usize]] {
                        for a in 0..3 {
                            lo[a] = lo[a].min(x[a]);
                            hi[a] = hi[a].max(x[a]);
                        }
                    }
                }
                (lo, hi)
            }));
            f.lists
                .build(&model.grid, f.boxes.iter().copied(), &|_, _, _| true);
        }

        let clock = Instant::now();
        let first_new = self.gas.detonate(&model.species, seed, t1);
        self.timing.detonate += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let surfaces = Surfaces {
            grid: &model.grid,
            lo: model.domain_lo,
            hi: model.domain_hi,
            faces: &model.faces,
            walls: &model.walls,
            wall_lists: &model.wall_lists,
            parts: &self.facets.parts,
            facet_lists: &self.facets.lists,
            facet_ids: &self.facets.ids,
            facet_boxes: &self.facets.boxes,
            spheres: &self.spheres.set,
            sphere_lists: &self.spheres.lists.cells,
            dt,
            sensors: &model.sensors,
        };
        let mut tally = self.gas.drift(&model.species, &surfaces, dt, first_new);
        if !tally.sphere_hits.is_empty() {
            let de = crate::couple::spheres::replay_hits(
                &mut tally.sphere_hits,
                &self.spheres.set,
                &mut self.gas.state.particles.vel,
            );
            self.gas.state.work_on_spheres += de;
        }
        for (acc, d) in self.sensor_impulse.iter_mut().zip(&tally.sensor) {
            *acc += d;
        }
        if let Some(d) = self.dem.as_mut() {
            d.take_gas_impulses(&tally.sphere_hits);
        }
        for &(p, i, j) in &tally.node_impulses {
            let b = &mut self.shells[p as usize];
            let q = &mut b.pending_impulse[i as usize];
            *q = [q[0] + j[0], q[1] + j[1], q[2] + j[2]];
            b.impulse = [
                b.impulse[0] + j[0],
                b.impulse[1] + j[1],
                b.impulse[2] + j[2],
            ];
        }
        for &(p, j) in &tally.held_impulses {
            let b = &mut self.shells[p as usize];
            b.impulse = add(b.impulse, j);
            b.held_impulse = add(b.held_impulse, j);
        }
        if !model.inflows.is_empty() {
            let admissible = |x: Vec3| surfaces.admissible(x);
            self.gas.inject(
                &model.species,
                &model.inflows,
                model.domain_lo,
                model.domain_hi,
                seed,
                self.step,
                dt,
                &admissible,
            );
        }
        self.timing.drift += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        self.gas.sort(&model.grid);
        self.timing.sort += clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let rules = CollisionRules::new(
            &model.species,
            model.exchange,
            dt,
            model.grid.h,
            model.case.gas.subcell_target as usize,
        );
        let admissible = |from: Vec3, to: Vec3| {
            surfaces.admissible(to) && !surfaces.crosses_facet(from, to, &mut vec![])
        };
        self.gas
            .collide(&rules, &model.grid, seed, self.step, &admissible);
        self.timing.collide += clock.elapsed().as_secs_f64();

        if !self.gas.update_v_max(&model.species) {
            return Err(RunError::Unstable(format!(
                "non-finite particle velocity at t = {t1:.6e} s (step {})",
                self.step + 1
            )));
        }
        Ok(())
    }
}

/// The step that divides `remaining` (the time to the next event) into equal steps no
/// longer than `dt`. Taken again at every step it stays the same while `dt` does, so an
/// event costs no short step: an explicit shell integrator whose step size jumps every
/// so many steps (a short step before each output time, then full ones) pumps energy into
/// its highest modes, which sit close to the stability limit, and the run blows up after
/// some tens of such jumps. A non-finite `remaining` gives `dt`.
pub fn even_step(remaining: f64, dt: f64) -> f64 {
    if !(remaining.is_finite() && dt > 0.0) || remaining <= dt {
        return remaining.min(dt);
    }
    // (1 - 1e-12): a quotient a rounding error above an integer takes no extra step.
    let n = (remaining / dt * (1.0 - 1e-12)).ceil().max(1.0);
    remaining / n
}

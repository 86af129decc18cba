//! The clock, the schedule and the energy ledger: parts (the gas now; shells and DEM
//! spheres join the same way) own their state and stages, and one gas step calls them in
//! the order of the pipeline: detonate, drift against every surface, inject, sort, collide.
//! Output and checkpoints are the driver's (`crate::driver`), not this module's.

pub mod setup;

use crate::couple::{CellLists, FacetPart, Surfaces};
use crate::gas::collide::CollisionRules;
use crate::gas::part::{GasPart, GasState};
use crate::geometry::Vec3;
use serde::{Deserialize, Serialize};
pub use setup::Model;
use std::time::Instant;

/// Relative energy-ledger residual beyond which a gas-only run is declared unstable. The
/// exchange rules and rigid rebounds conserve energy exactly, so anything above round-off
/// is a defect.
pub const LEDGER_TOLERANCE: f64 = 1e-8;

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Timing {
    pub detonate: f64,
    pub drift: f64,
    pub sort: f64,
    pub collide: f64,
    pub shells: f64,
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
            + self.sense
            + self.output
    }
    pub fn phases(&self) -> [(&'static str, f64); 7] {
        [
            ("detonate", self.detonate),
            ("drift+walls", self.drift),
            ("cell sort", self.sort),
            ("collisions", self.collide),
            ("shells", self.shells),
            ("sensors+diagnostics", self.sense),
            ("output", self.output),
        ]
    }
}

/// How a term of the energy ledger counts: energy held by a part, energy brought in
/// (detonation, inflow, work of prescribed loads), energy taken out (outflow, dissipation),
/// or a breakdown shown for information only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Stored,
    Source,
    Sink,
    Detail,
}

/// One column of `energy.csv`: names and values come from the same code, so that no list
/// of columns is written twice.
#[derive(Debug, Clone)]
pub struct EnergyTerm {
    pub name: String,
    pub value: f64,
    pub role: Role,
}

fn term(name: impl Into<String>, value: f64, role: Role) -> EnergyTerm {
    EnergyTerm {
        name: name.into(),
        value,
        role,
    }
}

/// Everything of the simulation that changes during a run (with the driver's counters,
/// a checkpoint).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SimState {
    pub t: f64,
    pub step: u64,
    pub gas: GasState,
    /// Cumulative normal impulse per sensor, N s.
    pub sensor_impulse: Vec<f64>,
    pub timing: Timing,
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
}

/// The model and its parts on one clock.
pub struct Sim {
    pub model: Model,
    pub t: f64,
    pub step: u64,
    pub gas: GasPart,
    pub sensor_impulse: Vec<f64>,
    pub timing: Timing,
    facets: FacetScratch,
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
            model,
            t: 0.0,
            step: 0,
            timing: Timing::default(),
            facets: FacetScratch::default(),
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
            sensor_impulse: self.sensor_impulse.clone(),
            timing: self.timing.clone(),
        }
    }

    /// Continue from a saved state. No sort here: the straight run sorts only after the
    /// next drift, and the order of particles within a cell decides which pairs collide.
    pub fn restore(&mut self, s: SimState) {
        self.t = s.t;
        self.step = s.step;
        self.gas.state = s.gas;
        self.sensor_impulse = s.sensor_impulse;
        self.timing = s.timing;
    }

    pub fn end_time(&self) -> f64 {
        self.model.case.run.end_time
    }

    /// The largest step every part allows.
    pub fn stable_dt(&self) -> f64 {
        self.gas.stable_dt(&self.model.grid, &self.model.case.run)
    }

    /// One step of the schedule, ending at `event` if the stable step would pass it.
    pub fn advance(&mut self, event: f64) -> Result<(), RunError> {
        let t0 = self.t;
        let dt = self.stable_dt();
        let t1 = if t0 + dt >= event - 1e-12 * event.abs() {
            event
        } else {
            t0 + dt
        };
        let dt = t1 - t0;
        let seed = self.model.case.run.seed;
        let model = &self.model;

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
            sensors: &model.sensors,
        };
        let tally = self.gas.drift(&model.species, &surfaces, dt, first_new);
        for (acc, d) in self.sensor_impulse.iter_mut().zip(&tally.sensor) {
            *acc += d;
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
        self.t = t1;
        self.step += 1;
        Ok(())
    }

    /// The named energy terms of every part, in column order.
    pub fn energy_terms(&self) -> Vec<EnergyTerm> {
        let species = &self.model.species;
        let g = &self.gas.state;
        let (et, es) = self.gas.energies(species);
        let ttot: f64 = et.iter().sum();
        let stot: f64 = es.iter().sum();
        let mut v = vec![
            term("translational_J", ttot, Role::Detail),
            term("spin_J", stot, Role::Detail),
            term("total_J", ttot + stot, Role::Stored),
        ];
        for (k, s) in species.iter().enumerate() {
            v.push(term(
                format!("{}_translational_J", s.name),
                et[k],
                Role::Detail,
            ));
            v.push(term(format!("{}_spin_J", s.name), es[k], Role::Detail));
        }
        v.push(term("outflow_J", g.outflow_energy, Role::Sink));
        v.push(term("released_J", g.released_energy, Role::Source));
        if !self.model.inflows.is_empty() {
            v.push(term("inflow_J", g.inflow_energy, Role::Source));
        }
        v
    }

    /// The ledger residual of the terms, relative to the initial plus supplied energy:
    /// stored + taken out - brought in - initial.
    pub fn ledger_residual(&self, terms: &[EnergyTerm]) -> f64 {
        let sum = |r: Role| {
            terms
                .iter()
                .filter(|t| t.role == r)
                .fold(0.0, |a, t| a + t.value)
        };
        let stored = sum(Role::Stored);
        let sinks = sum(Role::Sink);
        let reference = self.gas.state.initial_energy + sum(Role::Source);
        if reference > 0.0 {
            (stored + sinks - reference) / reference
        } else {
            0.0
        }
    }

    pub fn ledger_tolerance(&self) -> f64 {
        LEDGER_TOLERANCE
    }
}

//! The schedule: the clock, the stages of one step and the scratch they reuse. The parts
//! (`crate::part`) own their state; one step advances the structures (the rigid bodies, then
//! the shells, the nodes tied to a body driven by it) over the step with the loads of the
//! last one held, then the soil against the structures as they move, then the gas against
//! every surface: detonate, drift, inject, sort, collide. The
//! structures and the soil sub-cycle inside the gas step. Output and checkpoints are the
//! driver's (`crate::driver`), not this module's.

pub mod packing;
pub mod setup;

use crate::couple::{
    BodySet, CellLists, DomainFaces, DriftTally, FacetPart, FacetSet, SphereSet, SphereSurface,
    Surfaces, WallSet,
};
use crate::gas::collide::{CollisionRules, ExcludedRegion};
use crate::gas::part::GasPart;
use crate::gas::ranks;
use crate::geometry::{add, Vec3};
use crate::model::Model;
use crate::parallel::rcb::Decomposition;
use crate::parallel::{Comm, CommLog, CommStats, Serial};
use crate::part::ledger::{residual, EnergyTerm};
use crate::part::rigid::RigidPart;
use crate::part::shell::ShellBody;
use crate::part::soil::{DemBody, SphereLists};
use crate::part::{AnyPart, Structure};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Wall time spent in each stage of the schedule, s, in the order the stages were first
/// named (the gas's stages, each kind of part's own, sensors and output).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Stages {
    names: Vec<String>,
    seconds: Vec<f64>,
}

impl Stages {
    /// Name a stage, so that reports list it (with 0 s) before it first runs.
    pub fn declare(&mut self, name: &str) {
        if !self.names.iter().any(|n| n == name) {
            self.names.push(name.to_string());
            self.seconds.push(0.0);
        }
    }

    pub fn add(&mut self, name: &str, seconds: f64) {
        self.declare(name);
        let k = self.names.iter().position(|n| n == name).unwrap();
        self.seconds[k] += seconds;
    }

    /// Seconds spent in a stage so far (0 for one that has not run).
    pub fn get(&self, name: &str) -> f64 {
        self.names
            .iter()
            .position(|n| n == name)
            .map_or(0.0, |k| self.seconds[k])
    }

    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// (name, seconds) of every stage, in order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.seconds.iter().copied())
    }

    /// Every stage back to 0 s.
    pub fn reset(&mut self) {
        self.seconds.iter_mut().for_each(|s| *s = 0.0);
    }
}

/// The gas's stages, as the timing report names them.
pub const DETONATE: &str = "detonate";
pub const DRIFT: &str = "drift+walls";
pub const SORT: &str = "cell sort";
pub const COLLIDE: &str = "collisions";
/// The driver's stages.
pub const SENSE: &str = "sensors+diagnostics";
pub const OUTPUT: &str = "output";

/// Where the run is.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Clock {
    pub t: f64,
    pub step: u64,
    /// The blast phase is over (particles dropped, shells ringing down).
    pub blast_over: bool,
    /// The shells have rung down: the run is complete before its end time.
    pub done: bool,
    pub stages: Stages,
}

/// Everything of the run that changes: the clock, the parts and the sensors' impulses.
/// A checkpoint is this state, serialised as it is.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct State {
    pub clock: Clock,
    /// The gas first, then the soil, then the shells: the order of the ledger's columns
    /// and of the snapshot's pieces.
    pub parts: Vec<AnyPart>,
    /// Cumulative normal impulse per sensor, N s.
    pub sensor_impulse: Vec<f64>,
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
    lists: SphereLists,
}

/// The parts of a state by kind, for the stages that couple them.
struct ByKind<'a> {
    gas: &'a mut GasPart,
    soil: Option<&'a mut DemBody>,
    shells: Vec<&'a mut ShellBody>,
    rigid: Vec<&'a mut RigidPart>,
}

fn by_kind(parts: &mut [AnyPart]) -> ByKind<'_> {
    let mut gas = None;
    let mut soil = None;
    let mut shells = vec![];
    let mut rigid = vec![];
    for p in parts {
        match p {
            AnyPart::Gas(g) => gas = Some(g),
            AnyPart::Soil(d) => soil = Some(d),
            AnyPart::Shell(b) => shells.push(b),
            AnyPart::Rigid(r) => rigid.push(r),
        }
    }
    ByKind {
        gas: gas.expect("a model has a gas part"),
        soil,
        shells,
        rigid,
    }
}

impl ByKind<'_> {
    /// What the soil meets: the shells, then the rigid bodies (the order of the soil's
    /// structure walls).
    fn structures(&mut self) -> Vec<&mut dyn Structure> {
        let shells = self
            .shells
            .iter_mut()
            .map(|b| &mut **b as &mut dyn Structure);
        let rigid = self
            .rigid
            .iter_mut()
            .map(|b| &mut **b as &mut dyn Structure);
        shells.chain(rigid).collect()
    }
}

/// The model, its parts on one clock, and the schedule's scratch.
pub struct Sim {
    pub model: Model,
    pub state: State,
    facets: FacetScratch,
    spheres: SphereScratch,
    bodies: BodySet,
    /// The ranks this run is split among (one without MPI).
    comm: Box<dyn Comm>,
    /// Which rank owns which cells, when there are several.
    ranks: Option<Decomposition>,
    /// What this rank sent, by phase, since this process started the run.
    pub comm_log: CommLog,
    rebalances: u64,
}

impl Sim {
    pub fn new(case: &crate::Case) -> Result<Sim, RunError> {
        Sim::build(case, None, Box::new(Serial::default()))
    }

    /// The run of `case` split among the ranks of `comm` (each rank calls this).
    pub fn new_on(case: &crate::Case, comm: Box<dyn Comm>) -> Result<Sim, RunError> {
        Sim::build(case, None, comm)
    }

    /// The run of `case` with the gas particles and the spheres stored in a random order
    /// (`seed`) after setup, before the first sort: for the tests that the results do not
    /// depend on the storage order.
    #[doc(hidden)]
    pub fn new_shuffled(case: &crate::Case, seed: u64) -> Result<Sim, RunError> {
        Sim::build(case, Some(seed), Box::new(Serial::default()))
    }

    fn build(
        case: &crate::Case,
        shuffle: Option<u64>,
        comm: Box<dyn Comm>,
    ) -> Result<Sim, RunError> {
        let (model, mut parts) = setup::build(case).map_err(RunError::Setup)?;
        if let Some(seed) = shuffle {
            for p in &mut parts {
                match p {
                    AnyPart::Gas(g) => g.shuffle_storage(seed),
                    AnyPart::Soil(d) => d.shuffle_storage(seed.wrapping_add(1)),
                    AnyPart::Shell(_) | AnyPart::Rigid(_) => {}
                }
            }
        }
        let mut clock = Clock::default();
        for s in [DETONATE, DRIFT, SORT, COLLIDE] {
            clock.stages.declare(s);
        }
        for p in &parts {
            if !matches!(p, AnyPart::Gas(_)) {
                clock.stages.declare(p.part().stage());
            }
        }
        clock.stages.declare(SENSE);
        clock.stages.declare(OUTPUT);
        let mut sim = Sim {
            state: State {
                clock,
                parts,
                sensor_impulse: vec![0.0; model.sensors.len()],
            },
            model,
            facets: FacetScratch::default(),
            spheres: SphereScratch::default(),
            bodies: BodySet::default(),
            comm,
            ranks: None,
            comm_log: CommLog::default(),
            rebalances: 0,
        };
        let (species, grid) = (sim.model.species.clone(), sim.model.grid.clone());
        let gas = sim.gas_mut();
        gas.initial_v_max(&species);
        gas.sort_canonical(&grid);
        sim.split_among_ranks()?;
        Ok(sim)
    }

    /// Under several ranks, keep this rank's share of the gas, which every rank has set up
    /// whole (the seeding, or the checkpoint): the cells cut among the ranks by their
    /// particles (`parallel::rcb`), and each rank's particles keyed by their place in the
    /// whole; and its share of the soil, by a cut of its own (`dem::ranks`). The rigid
    /// bodies and the shells' nodes stay whole on every rank (each rank steps its share of
    /// the shells' elements), their loads gathered from every rank and applied in one order.
    fn split_among_ranks(&mut self) -> Result<(), RunError> {
        let ranks = self.comm.size();
        if ranks == 1 {
            return Ok(());
        }
        let grid = self.model.grid.clone();
        let me = self.comm.rank();
        let gas = self.gas();
        let mut load = vec![1u64; grid.cell_count()];
        for &x in &gas.state.particles.pos {
            load[grid.cell_of(x)] += 1;
        }
        let d = Decomposition::bisect(grid.n, ranks, &mut |b, a| {
            crate::parallel::rcb::profile_of(grid.n, &load, b, a)
        });
        let gas = self.gas_mut();
        let (mine, keys) = ranks::share_of(&gas.state.particles, &grid, &d, me);
        gas.whole_count = gas.state.particles.len() as u64;
        gas.state.particles = mine;
        gas.keys = keys;
        gas.ranked = true;
        let limit = self.model.case.run.rebalance_imbalance;
        if let Some(soil) = by_kind(&mut self.state.parts).soil {
            crate::dem::ranks::split(&mut soil.part, &grid, &d, me, limit);
        }
        self.ranks = Some(d);
        Ok(())
    }

    /// Under ranks, cut the grid again when the rank with the most particles holds more
    /// than `run.rebalance_imbalance` times the mean, and send the particles to their new
    /// ranks. Which rank holds a particle changes no result: the particles keep their keys.
    fn rebalance(&mut self) {
        let limit = self.model.case.run.rebalance_imbalance;
        let Some(old) = &self.ranks else {
            return;
        };
        let gas = self.gas();
        if limit == 0.0 || gas.imbalance <= limit {
            return;
        }
        let sent = self.comm.stats();
        let grid = &self.model.grid;
        let d = ranks::cut_again(&gas.state.particles, grid, &*self.comm);
        if d != *old {
            let gas = by_kind(&mut self.state.parts).gas;
            ranks::migrate(
                &mut gas.state.particles,
                &mut gas.keys,
                grid,
                &d,
                &*self.comm,
            );
            ranks::compact(&mut gas.state.particles, &mut gas.keys);
            if let Some(soil) = by_kind(&mut self.state.parts).soil {
                crate::dem::ranks::set_gas_ranks(&mut soil.part, &d);
            }
            self.ranks = Some(d);
            self.rebalances += 1;
        }
        self.comm_log.since("rebalance", &*self.comm, sent);
    }

    /// Under ranks, every shell's elements whole on every rank (each rank steps only its
    /// share of them): before anything reads their state, the energies, the fields of a
    /// snapshot, a checkpoint. Collective.
    pub fn gather_shells(&mut self) {
        if self.ranks.is_none() {
            return;
        }
        let sent = self.comm.stats();
        let comm = &*self.comm;
        for b in by_kind(&mut self.state.parts).shells {
            b.part.gather_elements(comm);
        }
        self.comm_log.since("shell elements", comm, sent);
    }

    /// How often the grid was cut again among the ranks since this process started.
    pub fn rebalances(&self) -> u64 {
        self.rebalances
    }

    /// Whether this run is split among several ranks.
    pub fn is_ranked(&self) -> bool {
        self.ranks.is_some()
    }

    /// This process's rank (0 without MPI).
    pub fn rank(&self) -> usize {
        self.comm.rank()
    }

    pub fn comm(&self) -> &dyn Comm {
        &*self.comm
    }

    /// Call `f` with the whole gas and soil in this rank's state, as one process would hold
    /// them, on rank 0 (the one that writes); the other ranks only send their particles and
    /// spheres. Collective.
    pub fn with_whole_gas<R>(&mut self, f: impl FnOnce(&Sim) -> R) -> Option<R> {
        if self.ranks.is_none() {
            return Some(f(self));
        }
        self.gather_shells();
        let gas = self.gas();
        let whole = ranks::gather_whole(&gas.state.particles, &gas.keys, &*self.comm);
        let soil = self.whole_soil();
        let whole = whole?;
        let gas = self.gas_mut();
        let mine = std::mem::replace(&mut gas.state.particles, whole);
        gas.ranked = false;
        let saved = self.ranks.take();
        let my_soil = self.swap_soil(soil);
        let r = f(self);
        self.swap_soil(my_soil);
        self.ranks = saved;
        let gas = self.gas_mut();
        gas.state.particles = mine;
        gas.ranked = true;
        Some(r)
    }

    /// Call `f` with the whole soil in this rank's state on rank 0 (see
    /// [`Sim::with_whole_gas`]); `None` on the other ranks. Collective under ranks.
    pub fn with_whole_soil<R>(&mut self, f: impl FnOnce(&Sim) -> R) -> Option<R> {
        if self.ranks.is_none() {
            return Some(f(self));
        }
        let soil = self.whole_soil();
        if self.rank() != 0 {
            return None;
        }
        let mine = self.swap_soil(soil);
        let r = f(self);
        self.swap_soil(mine);
        Some(r)
    }

    /// Under ranks, the whole soil on rank 0 (`None` elsewhere, or without soil).
    /// Collective.
    fn whole_soil(&self) -> Option<crate::dem::DemPart> {
        let d = self.soil().filter(|d| d.part.is_split())?;
        crate::dem::ranks::gather_whole(&d.part, &*self.comm)
    }

    /// Put `part` in the soil's place, if both are there; returns what was there.
    fn swap_soil(&mut self, part: Option<crate::dem::DemPart>) -> Option<crate::dem::DemPart> {
        let (Some(part), Some(d)) = (part, by_kind(&mut self.state.parts).soil) else {
            return None;
        };
        Some(std::mem::replace(&mut d.part, part))
    }

    /// The run of `case` continued from a saved state. The model is built around the
    /// state's own shells and soil, so no mesh or packing file is read again. No sort here:
    /// the straight run sorts only after the next drift, and the order of particles within
    /// a cell decides which pairs collide.
    pub fn resume(case: &crate::Case, state: State) -> Result<Sim, RunError> {
        Sim::resume_on(case, state, Box::new(Serial::default()))
    }

    /// [`Sim::resume`] split among the ranks of `comm` (each rank reads the whole state).
    pub fn resume_on(
        case: &crate::Case,
        state: State,
        comm: Box<dyn Comm>,
    ) -> Result<Sim, RunError> {
        let mut s = setup::Structures::default();
        for p in &state.parts {
            match p {
                AnyPart::Shell(b) => s.shells.push(b.clone()),
                AnyPart::Rigid(b) => s.rigid.push(b.clone()),
                AnyPart::Soil(d) => s.soil = Some(d.clone()),
                AnyPart::Gas(_) => {}
            }
        }
        let (model, _) = setup::assemble(case, s).map_err(RunError::Setup)?;
        let mut sim = Sim {
            model,
            state,
            facets: FacetScratch::default(),
            spheres: SphereScratch::default(),
            bodies: BodySet::default(),
            comm,
            ranks: None,
            comm_log: CommLog::default(),
            rebalances: 0,
        };
        sim.split_among_ranks()?;
        Ok(sim)
    }

    pub fn t(&self) -> f64 {
        self.state.clock.t
    }

    pub fn step(&self) -> u64 {
        self.state.clock.step
    }

    pub fn parts(&self) -> impl Iterator<Item = &AnyPart> {
        self.state.parts.iter()
    }

    pub fn gas(&self) -> &GasPart {
        self.parts()
            .find_map(|p| match p {
                AnyPart::Gas(g) => Some(g),
                _ => None,
            })
            .expect("a model has a gas part")
    }

    pub fn gas_mut(&mut self) -> &mut GasPart {
        self.state
            .parts
            .iter_mut()
            .find_map(|p| match p {
                AnyPart::Gas(g) => Some(g),
                _ => None,
            })
            .expect("a model has a gas part")
    }

    pub fn shells(&self) -> impl Iterator<Item = &ShellBody> {
        self.parts().filter_map(|p| match p {
            AnyPart::Shell(b) => Some(b),
            _ => None,
        })
    }

    pub fn rigid_bodies(&self) -> impl Iterator<Item = &RigidPart> {
        self.parts().filter_map(|p| match p {
            AnyPart::Rigid(b) => Some(b),
            _ => None,
        })
    }

    /// The `i`-th shell part, in the case's order.
    pub fn shell(&self, i: usize) -> &ShellBody {
        self.shells().nth(i).expect("no such shell part")
    }

    pub fn soil(&self) -> Option<&DemBody> {
        self.parts().find_map(|p| match p {
            AnyPart::Soil(d) => Some(d),
            _ => None,
        })
    }

    /// The front tracker's reading of the whole gas (collective under ranks).
    pub fn front_reading(&self, f: &crate::sense::FrontTracker) -> crate::sense::FrontReading {
        let g = &self.gas().state;
        let species = &self.model.species;
        let mut tally = f.tally(&g.particles, species);
        if self.is_ranked() {
            let all: Vec<crate::sense::FrontTally> =
                crate::parallel::gather_all(&*self.comm, &tally);
            tally = all[0].clone();
            for t in &all[1..] {
                tally.add(t);
            }
        }
        let pending = &g.pending[g.next_pending..];
        f.reading(tally, pending, species, g.outflow_explosive_mass)
    }

    /// The named energy terms of every part, in column order.
    pub fn energy_terms(&self) -> Vec<EnergyTerm> {
        let mut v = vec![];
        for p in self.parts() {
            match p {
                // the gas's energy is a sum over every rank's particles
                AnyPart::Gas(g) => g.energy_terms_on(&self.model, &*self.comm, &mut v),
                // and a split soil's over every rank's spheres
                AnyPart::Soil(d) => d.energy_terms_on(&*self.comm, &mut v),
                _ => p.part().energy_terms(&self.model, &mut v),
            }
        }
        v
    }

    /// The ledger residual of the terms (see [`residual`]), against the parts' initial
    /// energy.
    pub fn ledger_residual(&self, terms: &[EnergyTerm]) -> f64 {
        let initial = self.parts().fold(0.0, |a, p| a + p.part().initial_energy());
        residual(terms, initial)
    }

    /// The loosest tolerance of the parts: energy balances only as well as the least
    /// exact integration.
    pub fn ledger_tolerance(&self) -> f64 {
        self.parts()
            .map(|p| p.part().ledger_tolerance())
            .fold(0.0, f64::max)
    }

    /// Whether the gas takes part in the step (see [`GasPart::is_active`]).
    pub fn gas_active(&self) -> bool {
        self.gas().is_active(!self.model.inflows.is_empty())
    }

    pub fn end_time(&self) -> f64 {
        self.model.case.run.end_time
    }

    /// How often the gas grid's lists of the spheres were rebuilt.
    pub fn sphere_list_builds(&self) -> u64 {
        self.spheres.lists.builds
    }

    /// The longest sub-step of the parts that align the schedule (infinite: none).
    fn aligned_substep(&self) -> f64 {
        self.parts()
            .map(AnyPart::part)
            .filter(|p| p.aligns_schedule())
            .map(|p| p.max_substep(&self.model))
            .fold(f64::INFINITY, f64::min)
    }

    /// The step of the schedule: while a part leads (the active gas), its step, cut to a
    /// whole number of the aligning parts' sub-steps (so that they sub-cycle with one
    /// constant step instead of one that changes every step); otherwise the shortest
    /// sub-step of all parts.
    pub fn stable_dt(&self) -> f64 {
        let m = &self.model;
        let lead = self
            .parts()
            .map(AnyPart::part)
            .filter(|p| p.leads(m))
            .map(|p| p.max_substep(m))
            .fold(f64::INFINITY, f64::min);
        if lead == f64::INFINITY {
            return self
                .parts()
                .map(|p| p.part().max_substep(m))
                .fold(f64::INFINITY, f64::min);
        }
        let h = self.aligned_substep();
        if lead > h {
            (lead / h).floor() * h
        } else {
            lead
        }
    }

    /// The time the blast phase ends, if the case has one and it is still ahead (the phase
    /// ends at the first step that reaches it).
    pub fn blast_end(&self) -> Option<f64> {
        let t = self.model.case.run.particle_end_time;
        (t > 0.0 && !self.state.clock.blast_over).then_some(t)
    }

    /// Every part ends its blast phase in list order; the loads that parts drop with the
    /// gas count as the gas's dropped energy.
    fn end_blast(&mut self) {
        let t_end = self.model.case.run.particle_end_time;
        let mut dropped = vec![];
        for p in &mut self.state.parts {
            if let AnyPart::Gas(g) = p {
                // the gas's energy is a sum over every rank's particles
                g.clear(&self.model.species, &*self.comm);
                g.ended = true;
                continue;
            }
            dropped.push(p.part_mut().end_blast(&self.model, t_end));
        }
        let gas = self.gas_mut();
        for e in dropped {
            gas.state.dropped_energy += e;
        }
        self.state.clock.blast_over = true;
    }

    /// One step of the schedule, ending at `event` if the stable step would pass it. With
    /// the shells alone (no gas), the steps up to `event` share its interval evenly instead
    /// of the last one being cut short: see [`even_step`].
    pub fn advance(&mut self, event: f64) -> Result<(), RunError> {
        if let Some(te) = self.blast_end() {
            if self.t() >= te * (1.0 - 1e-12) {
                self.end_blast();
            }
        }
        let t0 = self.t();
        let dt = self.stable_dt();
        // (the gas takes part or not for the whole step: the other parts do not change that)
        let gas = self.gas_active();
        let t1 = if t0 + dt >= event - 1e-12 * event.abs() {
            event
        } else if gas {
            t0 + dt
        } else {
            t0 + even_step(event - t0, dt)
        };
        let dt = t1 - t0;
        let shell_x0 = self.advance_structures(t0, dt, gas);
        self.advance_soil(t1, dt, gas, &shell_x0)?;
        if gas {
            self.gas_step(t0, t1)?;
            self.rebalance();
        }
        let c = &mut self.state.clock;
        let f = self.model.case.run.ring_down_fraction;
        if c.blast_over && self.state.parts.iter().all(|p| p.part().rung_down(f)) {
            c.done = true;
        }
        c.t = t1;
        c.step += 1;
        Ok(())
    }

    /// The structures first: the rigid bodies take the impulses of the last step and move,
    /// and drive the shell nodes tied to them; then the shells advance, and their tied
    /// nodes pass on what they took. Returns the surface nodes of every structure at the
    /// start of the step (the shells', then the bodies'), which the soil and the gas see
    /// them move from.
    fn advance_structures(&mut self, t0: f64, dt: f64, gas: bool) -> Vec<Vec<Vec3>> {
        let max_sub = self.aligned_substep();
        // under ranks, each rank computes its share of every shell's elements
        let share = self.ranks.is_some().then_some(&*self.comm);
        let parts = by_kind(&mut self.state.parts);
        let moves_against = gas || parts.soil.is_some();
        self.facets.parts.clear();
        self.bodies.bodies.clear();
        let mut x0 = vec![];
        if parts.shells.is_empty() && parts.rigid.is_empty() {
            return x0;
        }
        let (mut shells, mut rigid) = (parts.shells, parts.rigid);
        let stages = &mut self.state.clock.stages;
        let clock = Instant::now();
        let body_x0: Vec<Vec<Vec3>> = rigid
            .iter_mut()
            .map(|r| {
                let x0 = r.vertices.clone();
                r.advance(dt);
                x0
            })
            .collect();
        for b in shells.iter_mut().filter(|b| !b.ties.is_empty()) {
            for (k, r) in rigid.iter().enumerate() {
                let body = &r.body;
                b.drive_ties(
                    k as u32,
                    body.velocity(),
                    body.angular_velocity(),
                    body.position(),
                );
            }
        }
        if !rigid.is_empty() {
            stages.add("rigid bodies", clock.elapsed().as_secs_f64());
        }
        let clock = Instant::now();
        let sent = self.comm.stats();
        for b in shells.iter_mut() {
            let start = moves_against.then(|| b.part.x.clone());
            b.advance_on(t0, dt, max_sub, share);
            b.pass_tie_reactions(|k, x, j, h| rigid[k as usize].take_tie_impulse(x, j, h));
            if let Some(start) = start {
                if gas {
                    self.facets.parts.push(b.facets(start.clone(), dt));
                }
                x0.push(start);
            }
        }
        if !shells.is_empty() {
            stages.add("shells", clock.elapsed().as_secs_f64());
            if share.is_some() {
                self.comm_log.since("shell forces", &*self.comm, sent);
            }
        }
        for (r, start) in rigid.iter().zip(body_x0) {
            if gas {
                self.bodies.bodies.push(r.gas_facets(start.clone(), dt));
            }
            if moves_against {
                x0.push(start);
            }
        }
        x0
    }

    /// Then the soil, against the shells' facets moving over the step; the gas will see the
    /// spheres move over the same step.
    fn advance_soil(
        &mut self,
        t1: f64,
        dt: f64,
        gas: bool,
        shell_x0: &[Vec<Vec3>],
    ) -> Result<(), RunError> {
        let mut parts = by_kind(&mut self.state.parts);
        let Some(d) = parts.soil.take().filter(|d| !d.frozen) else {
            return Ok(());
        };
        let clock = Instant::now();
        let comm = &*self.comm;
        let sent = comm.stats();
        // a particle of this rank starts the drift in its block and moves at most the
        // fastest particle's speed, or more after rebounds off surfaces moving towards it:
        // three times the fastest particle's path holds surfaces up to that speed
        let reach = 3.0 * parts.gas.state.v_max * dt;
        let mut structures = parts.structures();
        d.advance(dt, &mut structures, shell_x0, comm)
            .map_err(|m| RunError::Unstable(format!("{m} (at t = {t1:.6e} s)")))?;
        let ranked = d.part.is_split();
        if ranked {
            self.comm_log.since("soil sub-steps", comm, sent);
        }
        let sent = comm.stats();
        if gas {
            let set = &mut self.spheres.set;
            d.sphere_set(dt, reach, comm, set);
            self.spheres
                .lists
                .update(&self.model.grid, set, &set.id, dt);
        }
        if ranked {
            self.comm_log.since("soil for the gas", comm, sent);
        }
        self.state
            .clock
            .stages
            .add("dem", clock.elapsed().as_secs_f64());
        Ok(())
    }

    /// The facets of this step listed by the cells their swept boxes touch.
    fn list_facets(&mut self) {
        let f = &mut self.facets;
        if f.parts.is_empty() {
            return;
        }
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
            .build(&self.model.grid, f.boxes.iter().copied(), &|_, _, _| true);
    }

    /// The gas stages of one step, from `t0` to `t1`.
    fn gas_step(&mut self, t0: f64, t1: f64) -> Result<(), RunError> {
        let dt = t1 - t0;
        self.list_facets();
        self.bodies.list(&self.model.grid);
        let seed = self.model.case.run.seed;
        let step = self.step();
        let model = &self.model;
        let stages = &mut self.state.clock.stages;
        let parts = by_kind(&mut self.state.parts);
        let gas = parts.gas;
        let comm = &*self.comm;
        let ranks = self.ranks.as_ref();
        let me = comm.rank();
        let owns = |x: Vec3| ranks.is_none_or(|d| d.owner_of(model.grid.cell_of(x)) == me);

        let clock = Instant::now();
        let (first_new, released) = gas.detonate(&model.species, seed, t1, &owns);
        stages.add(DETONATE, clock.elapsed().as_secs_f64());

        let log = &mut self.comm_log;
        let clock = Instant::now();
        let surfaces = surfaces(model, &self.facets, &self.spheres, &self.bodies, dt);
        let sent = comm.stats();
        let mut tally = gas.drift(&model.species, &surfaces, dt, first_new, comm);
        log.since("drift sums and hits", comm, sent);
        let loaded = Loaded {
            soil: parts.soil,
            shells: parts.shells,
            rigid: parts.rigid,
        };
        book_hits(&mut tally, gas, loaded, &mut self.state.sensor_impulse);
        if !model.inflows.is_empty() {
            let admissible = |x: Vec3| surfaces.admissible(x);
            gas.inject(
                &model.species,
                &model.inflows,
                (model.domain_lo, model.domain_hi),
                seed,
                step,
                dt,
                &admissible,
                (&owns, released),
            );
        }
        stages.add(DRIFT, clock.elapsed().as_secs_f64());

        let clock = Instant::now();
        if let Some(d) = ranks {
            let p = &mut gas.state.particles;
            let sent = comm.stats();
            ranks::migrate(p, &mut gas.keys, &model.grid, d, comm);
            log.since("migration", comm, sent);
        }
        gas.sort(&model.grid);
        stages.add(SORT, clock.elapsed().as_secs_f64());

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
        let sent = comm.stats();
        let mut halo_sent = CommStats::default();
        let mut halo = |eta: &mut [f64]| {
            if let Some(d) = ranks {
                let before = comm.stats();
                ranks::halo_cells(eta, d, comm);
                halo_sent.add(&(comm.stats() - before));
            }
        };
        // the excluded fraction's cells: the grid, or this rank's block and one cell around
        let n = model.grid.n;
        let region = ranks.map_or(([0; 3], n), |d| {
            let b = d.blocks[me];
            (
                [0, 1, 2].map(|a| b.lo[a].saturating_sub(1)),
                [0, 1, 2].map(|a| (b.hi[a] + 1).min(n[a])),
            )
        });
        gas.collide(
            &rules,
            &model.grid,
            seed,
            step,
            &admissible,
            ExcludedRegion {
                halo: &mut halo,
                region,
            },
            comm,
        );
        stages.add(COLLIDE, clock.elapsed().as_secs_f64());
        log.add("halo", halo_sent);
        log.add("collision sums", comm.stats() - sent - halo_sent);

        let sent = comm.stats();
        let finite = gas.update_v_max(&model.species, comm);
        log.since("speed and count", comm, sent);
        if !finite {
            return Err(RunError::Unstable(format!(
                "non-finite particle velocity at t = {t1:.6e} s (step {})",
                step + 1
            )));
        }
        Ok(())
    }
}

/// Every surface of a gas step of length `dt`: the model's fixed ones, and the facets,
/// spheres and bodies where the structures and the soil move over the step.
fn surfaces<'a>(
    model: &'a Model,
    facets: &'a FacetScratch,
    spheres: &'a SphereScratch,
    bodies: &'a BodySet,
    dt: f64,
) -> Surfaces<'a> {
    Surfaces {
        grid: &model.grid,
        faces: DomainFaces {
            lo: model.domain_lo,
            hi: model.domain_hi,
            faces: &model.faces,
            sensors: &model.sensors,
        },
        walls: WallSet {
            walls: &model.walls,
            lists: &model.wall_lists,
            sensors: &model.sensors,
        },
        facets: FacetSet {
            grid: &model.grid,
            parts: &facets.parts,
            lists: &facets.lists,
            ids: &facets.ids,
            boxes: &facets.boxes,
            sensors: &model.sensors,
        },
        spheres: SphereSurface {
            grid: &model.grid,
            set: &spheres.set,
            lists: &spheres.lists.cells,
            dt,
        },
        rigid: bodies,
        sensors: &model.sensors,
    }
}

/// The parts the gas loads besides itself.
struct Loaded<'a> {
    soil: Option<&'a mut DemBody>,
    shells: Vec<&'a mut ShellBody>,
    rigid: Vec<&'a mut RigidPart>,
}

/// Book a drift's hits for what they load, in a fixed order: the spheres' hits replayed
/// (which sets their particles' final velocities), the sensors, the spheres, the shells'
/// nodes and held elements, the rigid bodies.
fn book_hits(tally: &mut DriftTally, gas: &mut GasPart, parts: Loaded, sensor_impulse: &mut [f64]) {
    if !tally.sphere_hits.is_empty() {
        let vel = &mut gas.state.particles.vel;
        let replay = crate::couple::spheres::replay_hits;
        // under ranks, every rank replays every rank's hits alike and keeps its particles'
        let de = match &mut tally.hitters {
            None => replay(&mut tally.sphere_hits, vel),
            Some(h) => {
                let de = replay(&mut tally.sphere_hits, &mut h.vel);
                h.write_back(vel);
                de
            }
        };
        gas.state.work_on_spheres += de;
    }
    for (acc, d) in sensor_impulse.iter_mut().zip(&tally.sensor) {
        *acc += d.to_f64();
    }
    if let Some(d) = parts.soil {
        d.take_gas_impulses(&tally.sphere_hits);
    }
    let mut shells = parts.shells;
    for &(p, i, j) in &tally.node_impulses {
        let b = &mut shells[p as usize];
        let q = &mut b.pending_impulse[i as usize];
        *q = [q[0] + j[0], q[1] + j[1], q[2] + j[2]];
        b.impulse = [
            b.impulse[0] + j[0],
            b.impulse[1] + j[1],
            b.impulse[2] + j[2],
        ];
    }
    for &(p, j) in &tally.held_impulses {
        let b = &mut shells[p as usize];
        b.impulse = add(b.impulse, j);
        b.held_impulse = add(b.held_impulse, j);
    }
    let mut rigid = parts.rigid;
    for h in &tally.rigid_hits {
        rigid[h.body as usize].take_gas_hit(h);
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

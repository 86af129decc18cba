//! The run: the simulation stepped from event to event (histories, snapshots, the end),
//! with the results folder, checkpoints, resume and stop. The command line and the Python
//! package call this and nothing below it: [`Driver::open`] or [`Driver::resume`], then
//! [`Driver::run`]; [`Driver::stop_flag`] stops a run from outside (a signal handler)
//! after its current step, with the histories flushed and a checkpoint.

use crate::output::{read_checkpoint, Histories, LedgerCheck, Writer};
use crate::parallel::{Comm, CommLog, CommStats, Serial};
use crate::sim::{RunError, Sim, State, OUTPUT, SENSE};
use crate::Case;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// What a progress callback sees after each step.
pub struct Progress {
    pub t: f64,
    pub end_time: f64,
    pub step: u64,
    pub particles: usize,
}

/// How a call of [`Driver::run`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// At the end time, or the shells rung down: the summary is final.
    Complete,
    /// At `stop_at`, with a checkpoint to resume from.
    Stopped,
    /// By the stop flag, with the histories flushed and a checkpoint.
    Interrupted,
}

/// A case checked as far as its setup: its model (for the resolved case and its derived
/// numbers), and the packing file it still waits for, if any.
pub struct Checked {
    pub model: crate::model::Model,
    pub awaiting_packing: Option<String>,
}

/// Check a case by setting it up as a run would (meshes read, the packing checked against
/// the case, the gas seeded), without running it; a packing still to be made is reported,
/// not refused.
pub fn check(case: &Case) -> Result<Checked, RunError> {
    let (model, awaiting_packing) =
        crate::sim::setup::build_for_check(case).map_err(RunError::Setup)?;
    Ok(Checked {
        model,
        awaiting_packing,
    })
}

pub struct Driver {
    pub sim: Sim,
    pub hist: Histories,
    /// The results folder, if the run writes one.
    pub writer: Option<Writer>,
    /// Write a checkpoint every so much simulated time, s.
    pub checkpoint_every: Option<f64>,
    next_checkpoint: f64,
    /// Stop (with a checkpoint) once simulated time reaches this; resume continues.
    pub stop_at: Option<f64>,
    stop: Arc<AtomicBool>,
    /// The step this process started at (0, or the checkpoint's).
    first_step: u64,
    /// The results folder, on every rank (each writes its pieces of a snapshot there).
    out_dir: Option<std::path::PathBuf>,
}

impl Driver {
    /// A run of `case` in memory, writing no files (tests, benchmarks).
    pub fn new(case: &Case) -> Result<Driver, RunError> {
        let sim = Sim::new(case)?;
        Ok(Driver::of(sim, None))
    }

    /// [`Driver::new`] for one rank of a run split among the ranks of `comm` (benchmarks).
    pub fn new_on(case: &Case, comm: Box<dyn Comm>) -> Result<Driver, RunError> {
        Ok(Driver::of(Sim::new_on(case, comm)?, None))
    }

    fn of(sim: Sim, hist: Option<Histories>) -> Driver {
        let hist = hist.unwrap_or_else(|| Histories::new(&sim));
        Driver {
            first_step: sim.step(),
            out_dir: None,
            sim,
            hist,
            writer: None,
            checkpoint_every: None,
            next_checkpoint: 0.0,
            stop_at: None,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }

    /// A run of `case` into the results folder `out` (refused if not empty, unless
    /// `force`, which first removes the files brisance writes there).
    pub fn open(case: &Case, out: &Path, force: bool) -> Result<Driver, RunError> {
        Driver::open_sim(Sim::new(case)?, out, force)
    }

    /// [`Driver::open`] with the particles and spheres stored in a random order (`seed`)
    /// before the first sort (see [`Sim::new_shuffled`]).
    #[doc(hidden)]
    pub fn open_shuffled(
        case: &Case,
        out: &Path,
        force: bool,
        seed: u64,
    ) -> Result<Driver, RunError> {
        Driver::open_sim(Sim::new_shuffled(case, seed)?, out, force)
    }

    /// [`Driver::open`] for one rank of a run split among the ranks of `comm`: every rank
    /// calls it; rank 0 writes the results folder.
    pub fn open_on(
        case: &Case,
        out: &Path,
        force: bool,
        comm: Box<dyn Comm>,
    ) -> Result<Driver, RunError> {
        Driver::open_sim(Sim::new_on(case, comm)?, out, force)
    }

    fn open_sim(sim: Sim, out: &Path, force: bool) -> Result<Driver, RunError> {
        let mut d = Driver::of(sim, None);
        let writer = (d.sim.rank() == 0).then(|| Writer::create(out, &d.sim, &d.hist, force));
        d.writer = d.agree(writer)?;
        d.out_dir = Some(out.to_path_buf());
        Ok(d)
    }

    /// The run whose checkpoint is in the results folder `dir`, to continue there. It
    /// needs nothing but the checkpoint: the parts come from it, not from the mesh and
    /// packing files the case names.
    pub fn resume(dir: &Path) -> Result<Driver, RunError> {
        Driver::resume_on(dir, Box::new(Serial::default()))
    }

    /// [`Driver::resume`] on the ranks of `comm`, whatever their number when the checkpoint
    /// was written: every rank reads the checkpoint and keeps its share.
    pub fn resume_on(dir: &Path, comm: Box<dyn Comm>) -> Result<Driver, RunError> {
        let (case, state, hist) = read_checkpoint(dir).map_err(RunError::Io)?;
        let sim = Sim::resume_on(&case, state, comm)?;
        let mut d = Driver::of(sim, Some(hist));
        let writer = (d.sim.rank() == 0).then(|| Writer::reopen(dir, &d.sim, &d.hist));
        d.writer = d.agree(writer)?;
        d.out_dir = Some(dir.to_path_buf());
        Ok(d)
    }

    /// What rank 0 did (`done`: None on the other ranks), once every rank knows whether it
    /// failed: a failure on rank 0 is an error on every rank, so that none goes on alone.
    fn agree<R>(&self, done: Option<Result<R, String>>) -> Result<Option<R>, RunError> {
        let failed = matches!(done, Some(Err(_)));
        let any_failed = if self.sim.is_ranked() {
            crate::parallel::any(self.sim.comm(), failed)
        } else {
            failed
        };
        match done {
            Some(Err(m)) => Err(RunError::Io(m)),
            _ if any_failed => Err(RunError::Io("rank 0 could not write the results".into())),
            Some(Ok(r)) => Ok(Some(r)),
            None => Ok(None),
        }
    }

    /// `f` on rank 0's writer with the whole gas in its state (see
    /// [`Sim::with_whole_gas`]); collective under ranks, and every rank learns whether it
    /// failed. Nothing is written when the run has no results folder.
    fn on_writer<R>(
        &mut self,
        f: impl FnOnce(&mut Writer, &Sim, &Histories) -> Result<R, String>,
    ) -> Result<Option<R>, RunError> {
        let sent = self.sim.comm().stats();
        let (writer, hist) = (&mut self.writer, &self.hist);
        let done = self
            .sim
            .with_whole_gas(|sim| writer.as_mut().map(|w| f(w, sim, hist)))
            .flatten();
        let r = self.agree(done);
        self.log_comm("output", sent);
        r
    }

    /// Count what the communicator sent since `before` as `phase`'s.
    fn log_comm(&mut self, phase: &str, before: CommStats) {
        let sim = &mut self.sim;
        let d = sim.comm().stats() - before;
        sim.comm_log.add(phase, d);
    }

    /// Under ranks, every rank's counts of what it sent, by phase, into `comm_stats.json`
    /// of the results folder (rank 0 writes it). Collective.
    fn write_comm_stats(&mut self) -> Result<(), RunError> {
        if !self.sim.is_ranked() {
            return Ok(());
        }
        let steps = self.sim.step() - self.first_step;
        let all: Vec<CommLog> = crate::parallel::gather_all(self.sim.comm(), &self.sim.comm_log);
        let Some(w) = self.writer.as_ref() else {
            return Ok(());
        };
        let mut doc = crate::output::comm_stats(&all, steps, rayon::current_num_threads());
        doc["rebalances"] = serde_json::json!(self.sim.rebalances());
        let path = w.dir.join("comm_stats.json");
        let text = serde_json::to_string_pretty(&doc).expect("json");
        std::fs::write(&path, text + "\n")
            .map_err(|e| RunError::Io(format!("{}: {e}", path.display())))
    }

    /// A run continued in memory from a state and histories taken from another run
    /// (benchmarks that time the same steps again).
    pub fn from_state(case: &Case, state: State, hist: Histories) -> Result<Driver, RunError> {
        Ok(Driver::of(Sim::resume(case, state)?, Some(hist)))
    }

    /// The flag that stops the run after its current step when set (from a signal
    /// handler or another thread).
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }

    /// Stop on a flag made elsewhere (before the driver was).
    pub fn set_stop_flag(&mut self, flag: Arc<AtomicBool>) {
        self.stop = flag;
    }

    pub fn end_time(&self) -> f64 {
        self.sim.end_time()
    }

    /// The time the next step must end at: the end time, and for gas-only runs the next
    /// history or snapshot time too. With parts that sub-cycle in a constant step (shells)
    /// only the end time cuts a step: an explicit shell integrator whose step is cut short
    /// every so often pumps energy into its highest modes, so their histories and snapshots
    /// are taken at the end of the first step that reaches each time (the row carries the
    /// step's own time).
    fn next_event(&self) -> f64 {
        let o = &self.sim.model.case.output;
        let end = self.end_time();
        if self.sim.parts().any(|p| p.part().aligns_schedule()) {
            return end;
        }
        let mut e = end;
        e = e.min(self.hist.next_history as f64 * o.history_interval);
        if let Some(t) = self.sim.blast_end() {
            e = e.min(t);
        }
        if o.vtk {
            e = e.min(self.hist.next_snapshot as f64 * o.snapshot_interval);
            if let Some(t) = o.snapshot_times.get(self.hist.snapshot_times_done) {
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

    /// Record the initial rows (t = 0) and set the checkpoint clock.
    pub fn start(&mut self) -> Result<(), RunError> {
        self.next_checkpoint = self
            .checkpoint_every
            .map_or(f64::INFINITY, |c| ((self.sim.t() / c).floor() + 1.0) * c);
        if self.sim.step() == 0 && self.hist.next_history == 0 {
            self.events()?;
        }
        Ok(())
    }

    /// Run to the end time, calling `progress` after every step; stop early at
    /// `stop_at` or when the stop flag is set, with a checkpoint.
    pub fn run(&mut self, progress: &mut dyn FnMut(&Progress)) -> Result<Ending, RunError> {
        self.start()?;
        while !self.finished() {
            self.step()?;
            progress(&Progress {
                t: self.sim.t(),
                end_time: self.end_time(),
                step: self.sim.step(),
                particles: self.sim.gas().particle_count(),
            });
            if self.stop_at.is_some_and(|t| self.sim.t() >= t) && !self.finished() {
                self.finish(false)?;
                self.write_checkpoint()?;
                return Ok(Ending::Stopped);
            }
            if self.stop_requested() {
                self.finish(false)?;
                self.write_checkpoint()?;
                return Ok(Ending::Interrupted);
            }
            if self.sim.t() >= self.next_checkpoint {
                self.write_checkpoint()?;
                let c = self.checkpoint_every.unwrap();
                self.next_checkpoint = ((self.sim.t() / c).floor() + 1.0) * c;
            }
        }
        self.finish(true)?;
        Ok(Ending::Complete)
    }

    /// Flush the histories and write the summary (`complete`: the run reached its end).
    fn finish(&mut self, complete: bool) -> Result<(), RunError> {
        let t0 = Instant::now();
        self.on_writer(|w, sim, hist| w.finish(sim, hist, complete))?;
        self.write_comm_stats()?;
        self.sim
            .state
            .clock
            .stages
            .add(OUTPUT, t0.elapsed().as_secs_f64());
        Ok(())
    }

    /// Whether the stop flag is set, on any rank: the ranks stop after the same step.
    fn stop_requested(&mut self) -> bool {
        let stop = self.stop.load(Ordering::Relaxed);
        if !self.sim.is_ranked() {
            return stop;
        }
        let sent = self.sim.comm().stats();
        let any = crate::parallel::any(self.sim.comm(), stop);
        self.log_comm("stop flag", sent);
        any
    }

    /// Whether the run is complete: at its end time, or the shells have rung down.
    pub fn finished(&self) -> bool {
        self.sim.t() >= self.end_time() || self.sim.state.clock.done
    }

    /// One step of the simulation up to the next event, then the events it reached.
    pub fn step(&mut self) -> Result<(), RunError> {
        let event = self.next_event();
        if let Err(e) = self.sim.advance(event) {
            return self.fail(e);
        }
        self.events()
    }

    pub fn write_checkpoint(&mut self) -> Result<(), RunError> {
        self.on_writer(|w, sim, hist| w.checkpoint(sim, hist))?;
        Ok(())
    }

    /// Keep what was written, add a checkpoint to inspect, and report.
    fn fail(&mut self, e: RunError) -> Result<(), RunError> {
        let _ = self.on_writer(|w, sim, hist| {
            let _ = w.checkpoint(sim, hist);
            w.finish(sim, hist, false)
        });
        Err(e)
    }

    /// Histories, snapshots and the energy check at the event times that `t` has reached.
    fn events(&mut self) -> Result<(), RunError> {
        let o = &self.sim.model.case.output;
        let (history_interval, snapshot_interval, vtk) =
            (o.history_interval, o.snapshot_interval, o.vtk);
        let t = self.sim.t();
        let end = self.end_time();
        let reached = |e: f64| t >= e - 1e-12 * e.abs();
        let at_end = reached(end) || self.sim.state.clock.done;
        let clock = Instant::now();
        let last_row = self.hist.energy_rows.last().map(|r| r[0]);
        let due = reached(self.hist.next_history as f64 * history_interval);
        if due || (at_end && last_row.is_none_or(|r| r < t * (1.0 - 1e-12))) {
            while reached(self.hist.next_history as f64 * history_interval) {
                self.hist.next_history += 1;
            }
            self.history()?;
        }
        self.sim
            .state
            .clock
            .stages
            .add(SENSE, clock.elapsed().as_secs_f64());
        let clock = Instant::now();
        if vtk {
            let mut snap = false;
            while reached(self.hist.next_snapshot as f64 * snapshot_interval) {
                self.hist.next_snapshot += 1;
                snap = true;
            }
            let times = &self.sim.model.case.output.snapshot_times;
            while let Some(&ts) = times.get(self.hist.snapshot_times_done) {
                if !reached(ts) {
                    break;
                }
                self.hist.snapshot_times_done += 1;
                snap = true;
            }
            if snap || (at_end && self.hist.snapshots.last().is_none_or(|s| s.0 < t)) {
                self.snapshot(t)?;
            }
        }
        self.sim
            .state
            .clock
            .stages
            .add(OUTPUT, clock.elapsed().as_secs_f64());
        Ok(())
    }

    /// The snapshot at `t`: every part's file, and under ranks the gas as a partitioned
    /// `.pvtp` over one piece per rank, each rank writing its own.
    fn snapshot(&mut self, t: f64) -> Result<(), RunError> {
        self.sim.gather_shells();
        let index = self.hist.snapshots.len();
        let ranks = self.sim.is_ranked().then(|| self.sim.comm().size());
        if ranks.is_some() {
            let sent = self.sim.comm().stats();
            let piece = self
                .out_dir
                .as_ref()
                .map(|dir| crate::output::write_gas_piece(dir, &self.sim, index));
            let failed = matches!(piece, Some(Err(_)));
            let any_failed = crate::parallel::any(self.sim.comm(), failed);
            self.log_comm("output", sent);
            if let Some(Err(m)) = piece {
                return Err(RunError::Io(m));
            }
            if any_failed {
                return Err(RunError::Io(
                    "a rank could not write its snapshot piece".into(),
                ));
            }
        }
        let (hist, writer) = (&self.hist, &mut self.writer);
        // (the spheres' file from the whole soil, which rank 0 gathers)
        let written = self
            .sim
            .with_whole_soil(|sim| {
                writer.as_mut().map(|w| {
                    w.snapshot(sim, index, ranks).and_then(|name| {
                        let mut series = hist.snapshots.clone();
                        series.push((t, name.clone()));
                        w.write_series(&series).map(|_| name)
                    })
                })
            })
            .flatten();
        let written = self.agree(written)?;
        // (the other ranks keep the times, which decide the next snapshot, not the names)
        if self.writer.is_some() || ranks.is_some() {
            self.hist.snapshots.push((t, written.unwrap_or_default()));
        }
        Ok(())
    }

    /// A row of every history, written at once; a ledger out of balance stops the run.
    fn history(&mut self) -> Result<(), RunError> {
        self.sim.gather_shells();
        let sent = self.sim.comm().stats();
        let check = self.hist.record(&self.sim);
        self.log_comm("histories", sent);
        if let Some(w) = self.writer.as_mut() {
            w.append_histories(&self.sim, &self.hist)
                .map_err(RunError::Io)?;
        }
        let LedgerCheck { residual, stored } = check;
        if !stored.is_finite() || residual.abs() > self.sim.ledger_tolerance() {
            let g = &self.sim.gas().state;
            let why = format!(
                "energy ledger residual {residual:.3e} (relative) at t = {:.6e} s, step {}: stored {stored:.6e} J + outflow {:.6e} J against initial {:.6e} J + released {:.6e} J",
                self.sim.t(), self.sim.step(), g.outflow_energy, g.initial_energy, g.released_energy
            );
            return self.fail(RunError::Unstable(why));
        }
        Ok(())
    }
}

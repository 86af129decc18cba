//! The run: the simulation stepped from event to event (histories, snapshots, the end),
//! with the results folder, checkpoints, resume and stop. The command line and the Python
//! package call this and nothing below it.

use crate::output::Writer;
use crate::sense::FrontReading;
use crate::sim::{RunError, Sim, SimState};
use crate::Case;
use serde::{Deserialize, Serialize};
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

/// The driver's counters and the histories so far (part of a checkpoint).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Histories {
    pub energy_columns: Vec<String>,
    pub energy_rows: Vec<Vec<f64>>,
    pub sensor_rows: Vec<Vec<f64>>,
    pub front_rows: Vec<Vec<f64>>,
    pub node_rows: Vec<Vec<f64>>,
    pub next_history: u64,
    pub next_snapshot: u64,
    pub snapshot_times_done: usize,
    pub snapshots: Vec<(f64, Vec<String>)>,
    pub t_last_history: f64,
    pub sensor_impulse_last: Vec<f64>,
    pub max_ledger_residual: f64,
    pub last_front: Option<FrontReading>,
}

pub struct Driver {
    pub sim: Sim,
    pub hist: Histories,
    pub writer: Option<Writer>,
    pub checkpoint_every: Option<f64>,
    next_checkpoint: f64,
    /// Stop (with a checkpoint) once simulated time reaches this; resume continues.
    pub stop_at: Option<f64>,
    /// Set from outside (a signal handler) to stop after the current step, with the
    /// histories flushed, a summary and a checkpoint.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Whether the last `run` ended on `interrupt`.
    pub interrupted: bool,
}

impl Driver {
    pub fn new(case: &Case) -> Result<Driver, RunError> {
        let sim = Sim::new(case)?;
        let hist = Histories {
            energy_columns: sim.energy_terms().into_iter().map(|t| t.name).collect(),
            sensor_impulse_last: vec![0.0; sim.model.sensors.len()],
            ..Default::default()
        };
        Ok(Driver {
            sim,
            hist,
            writer: None,
            checkpoint_every: None,
            next_checkpoint: 0.0,
            stop_at: None,
            interrupt: None,
            interrupted: false,
        })
    }

    /// Rebuild a run from a checkpoint's resolved case and state.
    pub fn from_checkpoint(
        case: &Case,
        sim: SimState,
        hist: Histories,
    ) -> Result<Driver, RunError> {
        let mut d = Driver::new(case)?;
        d.sim.restore(sim);
        d.hist = hist;
        Ok(d)
    }

    pub fn end_time(&self) -> f64 {
        self.sim.end_time()
    }

    /// The time the next step must end at: the end time, and for gas-only runs the next
    /// history or snapshot time too. With shell parts only the end time cuts a step: an
    /// explicit shell integrator whose step is cut short every so often pumps energy into its
    /// highest modes, so their histories and snapshots are taken at the end of the first step
    /// that reaches each time (the row carries the step's own time).
    fn next_event(&self) -> f64 {
        let o = &self.sim.model.case.output;
        let end = self.end_time();
        if !self.sim.shells.is_empty() {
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
            .map_or(f64::INFINITY, |c| ((self.sim.t / c).floor() + 1.0) * c);
        if self.sim.step == 0 && self.hist.next_history == 0 {
            self.events()?;
        }
        Ok(())
    }

    /// Run to the end time, calling `progress` after every step.
    pub fn run(&mut self, progress: &mut dyn FnMut(&Progress)) -> Result<(), RunError> {
        self.start()?;
        while !self.finished() {
            self.step()?;
            progress(&Progress {
                t: self.sim.t,
                end_time: self.end_time(),
                step: self.sim.step,
                particles: self.sim.gas.state.particles.len(),
            });
            if self.stop_at.is_some_and(|t| self.sim.t >= t) && !self.finished() {
                return self.write_checkpoint();
            }
            if self
                .interrupt
                .as_ref()
                .is_some_and(|f| f.load(Ordering::Relaxed))
            {
                self.interrupted = true;
                if let Some(w) = self.writer.as_mut() {
                    w.finish(&self.sim, &self.hist).map_err(RunError::Io)?;
                }
                return self.write_checkpoint();
            }
            if self.sim.t >= self.next_checkpoint {
                self.write_checkpoint()?;
                let c = self.checkpoint_every.unwrap();
                self.next_checkpoint = ((self.sim.t / c).floor() + 1.0) * c;
            }
        }
        if let Some(w) = self.writer.as_mut() {
            let t0 = Instant::now();
            w.finish(&self.sim, &self.hist).map_err(RunError::Io)?;
            self.sim.timing.output += t0.elapsed().as_secs_f64();
        }
        Ok(())
    }

    /// Whether the run is complete: at its end time, or the shells have rung down.
    pub fn finished(&self) -> bool {
        self.sim.t >= self.end_time() || self.sim.done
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
        if let Some(w) = self.writer.as_ref() {
            w.checkpoint(&self.sim, &self.hist).map_err(RunError::Io)?;
        }
        Ok(())
    }

    /// Keep what was written, add a checkpoint to inspect, and report.
    fn fail(&mut self, e: RunError) -> Result<(), RunError> {
        if let Some(w) = self.writer.as_mut() {
            let _ = w.checkpoint(&self.sim, &self.hist);
            let _ = w.finish(&self.sim, &self.hist);
        }
        Err(e)
    }

    /// Histories, snapshots and the energy check at the event times that `t` has reached.
    fn events(&mut self) -> Result<(), RunError> {
        let o = &self.sim.model.case.output;
        let (history_interval, snapshot_interval, vtk) =
            (o.history_interval, o.snapshot_interval, o.vtk);
        let t = self.sim.t;
        let end = self.end_time();
        let reached = |e: f64| t >= e - 1e-12 * e.abs();
        let at_end = reached(end) || self.sim.done;
        let clock = Instant::now();
        let last_row = self.hist.energy_rows.last().map(|r| r[0]);
        let due = reached(self.hist.next_history as f64 * history_interval);
        if due || (at_end && last_row.is_none_or(|r| r < t * (1.0 - 1e-12))) {
            while reached(self.hist.next_history as f64 * history_interval) {
                self.hist.next_history += 1;
            }
            self.history()?;
        }
        self.sim.timing.sense += clock.elapsed().as_secs_f64();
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
                if let Some(w) = self.writer.as_mut() {
                    let name = w
                        .snapshot(&self.sim, self.hist.snapshots.len())
                        .map_err(RunError::Io)?;
                    self.hist.snapshots.push((t, name));
                    w.write_series(&self.hist.snapshots).map_err(RunError::Io)?;
                }
            }
        }
        self.sim.timing.output += clock.elapsed().as_secs_f64();
        Ok(())
    }

    fn history(&mut self) -> Result<(), RunError> {
        let sim = &self.sim;
        let t = sim.t;
        let terms = sim.energy_terms();
        let residual = sim.ledger_residual(&terms);
        let total: f64 = terms
            .iter()
            .filter(|e| e.role == crate::sim::Role::Stored)
            .map(|e| e.value)
            .sum();
        let mut row = vec![t];
        row.extend(terms.iter().map(|e| e.value));
        row.push(residual);
        self.hist.energy_rows.push(row);
        self.hist.max_ledger_residual = self.hist.max_ledger_residual.max(residual.abs());

        let dt = t - self.hist.t_last_history;
        let mut srow = vec![t];
        for (k, s) in sim.model.sensors.iter().enumerate() {
            let dj = sim.sensor_impulse[k] - self.hist.sensor_impulse_last[k];
            let force = if dt > 0.0 { dj / dt } else { 0.0 };
            srow.extend([force, force / s.area, sim.sensor_impulse[k]]);
        }
        self.hist.sensor_rows.push(srow);
        self.hist
            .sensor_impulse_last
            .clone_from(&sim.sensor_impulse);
        self.hist.t_last_history = t;

        if let Some(f) = &sim.model.front {
            let g = &sim.gas.state;
            let r = f.measure(
                &g.particles,
                &g.pending[g.next_pending..],
                &sim.model.species,
                g.outflow_explosive_mass,
            );
            self.hist.front_rows.push(vec![
                t,
                r.radius,
                r.peak_air_density,
                r.he_99_radius,
                r.peak_air_density_radius,
                r.peak_air_pressure,
            ]);
            self.hist.last_front = Some(r);
        }
        if !sim.shells.is_empty() {
            let mut nrow = vec![t];
            for b in &sim.shells {
                for (_, i) in &b.points {
                    let u = crate::geometry::sub(b.part.x[*i], b.part.mesh.nodes[*i]);
                    nrow.extend(u);
                }
                nrow.push(b.deflection());
                nrow.extend(b.impulse);
                if sim.dem.is_some() {
                    nrow.extend(b.dem_impulse);
                }
            }
            self.hist.node_rows.push(nrow);
        }
        if let Some(w) = self.writer.as_mut() {
            w.append_histories(&self.sim, &self.hist)
                .map_err(RunError::Io)?;
        }
        if !total.is_finite() || residual.abs() > self.sim.ledger_tolerance() {
            let g = &self.sim.gas.state;
            let why = format!(
                "energy ledger residual {residual:.3e} (relative) at t = {t:.6e} s, step {}: stored {total:.6e} J + outflow {:.6e} J against initial {:.6e} J + released {:.6e} J",
                self.sim.step, g.outflow_energy, g.initial_energy, g.released_energy
            );
            return self.fail(RunError::Unstable(why));
        }
        Ok(())
    }
}

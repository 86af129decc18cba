//! The histories of a run (`energy.csv`, `sensors.csv`, `front.csv` and the parts' files,
//! `part::HISTORY_FILES`) as rows
//! kept in memory, with the counters that say which rows and snapshots are due: part of a
//! checkpoint, so that a resumed run writes the same files as a straight one.

use crate::part::ledger::Role;
use crate::part::{Columns, HISTORY_FILES};
use crate::sense::FrontReading;
use crate::sim::Sim;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Histories {
    pub energy_columns: Vec<String>,
    pub energy_rows: Vec<Vec<f64>>,
    pub sensor_rows: Vec<Vec<f64>>,
    pub front_rows: Vec<Vec<f64>>,
    /// Rows of each of the parts' history files, in the order of `HISTORY_FILES`.
    pub part_rows: Vec<Vec<Vec<f64>>>,
    pub next_history: u64,
    pub next_snapshot: u64,
    pub snapshot_times_done: usize,
    pub snapshots: Vec<(f64, Vec<String>)>,
    pub t_last_history: f64,
    pub sensor_impulse_last: Vec<f64>,
    pub max_ledger_residual: f64,
    pub last_front: Option<FrontReading>,
}

/// The energy ledger at the row just recorded.
pub struct LedgerCheck {
    pub residual: f64,
    /// Energy the parts hold, J.
    pub stored: f64,
}

/// The parts' columns of the history file `file`, names and values from the same calls.
pub fn part_columns(sim: &Sim, file: &str, named: bool) -> Columns {
    let mut c = if named {
        Columns::named()
    } else {
        Columns::default()
    };
    for p in sim.parts().map(|p| p.part()) {
        if p.history_file() == file {
            p.history(&mut c);
        }
    }
    c
}

impl Histories {
    /// The rows of the parts' history file `file` (e.g. `nodes.csv`).
    pub fn part_file_rows(&self, file: &str) -> &[Vec<f64>] {
        HISTORY_FILES
            .iter()
            .position(|f| *f == file)
            .map_or(&[], |k| &self.part_rows[k])
    }

    /// Histories of a run that starts now.
    pub fn new(sim: &Sim) -> Histories {
        Histories {
            energy_columns: sim.energy_terms().into_iter().map(|t| t.name).collect(),
            sensor_impulse_last: vec![0.0; sim.model.sensors.len()],
            part_rows: vec![vec![]; HISTORY_FILES.len()],
            ..Default::default()
        }
    }

    /// A row of every history at the simulation's present time.
    pub fn record(&mut self, sim: &Sim) -> LedgerCheck {
        let t = sim.t();
        let terms = sim.energy_terms();
        let residual = sim.ledger_residual(&terms);
        let stored: f64 = terms
            .iter()
            .filter(|e| e.role == Role::Stored)
            .map(|e| e.value)
            .sum();
        let mut row = vec![t];
        row.extend(terms.iter().map(|e| e.value));
        row.push(residual);
        self.energy_rows.push(row);
        self.max_ledger_residual = self.max_ledger_residual.max(residual.abs());
        self.record_sensors(sim);
        self.record_front(sim);
        for (file, rows) in HISTORY_FILES.iter().zip(&mut self.part_rows) {
            let values = part_columns(sim, file, false).values;
            if !values.is_empty() {
                let mut row = vec![t];
                row.extend(values);
                rows.push(row);
            }
        }
        LedgerCheck { residual, stored }
    }

    /// Force, pressure and impulse of each sensor: the impulse since the last row over the
    /// time since it.
    fn record_sensors(&mut self, sim: &Sim) {
        let t = sim.t();
        let impulse = &sim.state.sensor_impulse;
        let dt = t - self.t_last_history;
        let mut srow = vec![t];
        for (k, s) in sim.model.sensors.iter().enumerate() {
            let dj = impulse[k] - self.sensor_impulse_last[k];
            let force = if dt > 0.0 { dj / dt } else { 0.0 };
            srow.extend([force, force / s.area, impulse[k]]);
        }
        self.sensor_rows.push(srow);
        self.sensor_impulse_last.clone_from(impulse);
        self.t_last_history = t;
    }

    fn record_front(&mut self, sim: &Sim) {
        let Some(f) = &sim.model.front else {
            return;
        };
        let r = sim.front_reading(f);
        self.front_rows.push(vec![
            sim.t(),
            r.radius,
            r.peak_air_density,
            r.he_99_radius,
            r.peak_air_density_radius,
            r.peak_air_pressure,
        ]);
        self.last_front = Some(r);
    }
}

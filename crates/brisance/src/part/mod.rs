//! Parts: the gas, the soil, each shell plate and each rigid body are parts of one model, each with its own
//! state, which it serialises (a checkpoint is the parts), and with what the run asks of
//! every part through one interface, [`Part`]: its sub-step, its energy terms, its history
//! columns, its summary, its snapshot and what it does when the blast phase ends. The
//! schedule (`crate::sim`) holds the parts in one list of [`AnyPart`] and couples them in
//! its stages; the ledger, the histories, the summary and the snapshots go over that list
//! without knowing the kinds of part (docs/architecture.md).

pub mod gas;
pub mod ledger;
pub mod packing_file;
pub mod rigid;
pub mod shell;
pub mod soil;

use crate::dem::{ContactModel, Wall};
use crate::gas::part::GasPart;
use crate::geometry::Vec3;
use crate::model::Model;
use ledger::EnergyTerm;
use rigid::RigidPart;
use serde::{Deserialize, Serialize};
use shell::ShellBody;
use soil::DemBody;
use std::io::{self, Write};

/// Named history columns and their values, filled by one call per part so that a column's
/// name and its value come from the same line of code. The names are made only for the
/// header (`names` is `Some`), not for every row.
#[derive(Debug, Default)]
pub struct Columns {
    pub names: Option<Vec<String>>,
    pub values: Vec<f64>,
}

impl Columns {
    /// Columns that collect their names (for a header) as well as their values.
    pub fn named() -> Columns {
        Columns {
            names: Some(vec![]),
            values: vec![],
        }
    }

    pub fn push(&mut self, name: impl FnOnce() -> String, value: f64) {
        if let Some(n) = self.names.as_mut() {
            n.push(name());
        }
        self.values.push(value);
    }
}

/// The history files of the parts, in the order they are written: a shell's points and
/// impulses go to `nodes.csv`, a rigid body's motion to `rigid.csv`. A file is written when
/// some part has columns for it.
pub const HISTORY_FILES: &[&str] = &["nodes.csv", "rigid.csv"];

/// What the run asks of every part.
pub trait Part {
    /// The part's name in the outputs (a shell's own name; `gas`, `soil`).
    fn name(&self) -> &str;

    /// The stage of the schedule whose wall time this part's own integration counts in.
    fn stage(&self) -> &'static str;

    /// The longest sub-step the part's explicit integration allows now, s (infinite: the
    /// part sets no bound, or takes no more steps).
    fn max_substep(&self, model: &Model) -> f64;

    /// Whether the part leads the schedule now: the schedule's step is then the shortest
    /// leading part's sub-step, which the other parts sub-cycle in (the active gas).
    fn leads(&self, _model: &Model) -> bool {
        false
    }

    /// Whether a longer step of the schedule must be a whole number of this part's
    /// sub-steps (so that it sub-cycles with one constant step).
    fn aligns_schedule(&self) -> bool {
        false
    }

    /// Sub-steps the part has taken so far.
    fn substeps(&self) -> u64 {
        0
    }

    /// The part's terms of the energy ledger, in column order.
    fn energy_terms(&self, model: &Model, out: &mut Vec<EnergyTerm>);

    /// The energy the part held at the start, J.
    fn initial_energy(&self) -> f64;

    /// Relative ledger residual the part's integration is held to.
    fn ledger_tolerance(&self) -> f64;

    /// The history file the part's columns go to (one of [`HISTORY_FILES`]).
    fn history_file(&self) -> &'static str {
        "nodes.csv"
    }

    /// The part's columns of its history file (none by default).
    fn history(&self, _columns: &mut Columns) {}

    /// The part's fields of `summary.json`, added to `doc`; `stage_seconds`: wall time
    /// spent in the part's stage, `wall_seconds`: of the whole run.
    fn summary(
        &self,
        model: &Model,
        doc: &mut serde_json::Map<String, serde_json::Value>,
        stage_seconds: f64,
        wall_seconds: f64,
    );

    /// The name of the part's snapshot files (`None`: the part writes none).
    fn snapshot_name(&self) -> Option<&str>;

    /// The part's snapshot at time `t`, as VTK PolyData.
    fn write_snapshot(&self, model: &Model, t: f64, w: &mut dyn Write) -> io::Result<()>;

    /// The end of the blast phase at `t_end`: returns the energy of loads the part drops
    /// with the gas (booked by the gas as dropped), J.
    fn end_blast(&mut self, model: &Model, t_end: f64) -> f64;

    /// Whether the part has rung down after the blast phase (a part that does not ring
    /// down does not hold the run).
    fn rung_down(&self, _fraction: f64) -> bool {
        true
    }
}

/// A part whose surface the soil meets as a moving triangle mesh, one of the soil's walls,
/// and which takes the soil's contact impulses on the mesh's nodes (the shells, the rigid
/// bodies).
pub trait Structure {
    /// The soil's wall for the structure where it is now, with the contact law `contact`.
    fn soil_wall(&self, contact: ContactModel) -> Wall;

    /// Where the nodes of the mesh are now.
    fn surface_nodes(&self) -> &[Vec3];

    /// Take the soil's contact impulses on the mesh's nodes over a step, N s.
    fn take_soil_impulses(&mut self, impulses: &[Vec3]);
}

/// One part of any kind: the schedule's list holds these, and dispatches through them.
/// (A model has a handful of parts, so the size of the largest kind costs nothing.)
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum AnyPart {
    Gas(GasPart),
    Soil(DemBody),
    Shell(ShellBody),
    Rigid(RigidPart),
}

impl AnyPart {
    pub fn part(&self) -> &dyn Part {
        match self {
            AnyPart::Gas(p) => p,
            AnyPart::Soil(p) => p,
            AnyPart::Shell(p) => p,
            AnyPart::Rigid(p) => p,
        }
    }

    pub fn part_mut(&mut self) -> &mut dyn Part {
        match self {
            AnyPart::Gas(p) => p,
            AnyPart::Soil(p) => p,
            AnyPart::Shell(p) => p,
            AnyPart::Rigid(p) => p,
        }
    }
}

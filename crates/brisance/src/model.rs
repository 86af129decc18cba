//! The model: everything of a run that is fixed once the case is set up (the domain and its
//! faces, the gas species and their exchange rule, rigid walls, sensors, the cell grid) and
//! that every part and stage reads.

use crate::case::Case;
use crate::couple::{CellLists, FaceCondition, RigidWall};
use crate::gas::collide::Exchange;
use crate::gas::part::Inflow;
use crate::gas::Species;
use crate::geometry::Vec3;
use crate::grid::Grid;
use crate::sense::{FrontTracker, SensorDef};
use serde::{Deserialize, Serialize};

/// Everything fixed for the run; rebuilt from the resolved case on resume.
#[derive(Debug, Clone)]
pub struct Model {
    pub case: Case,
    pub species: Vec<Species>,
    pub exchange: Exchange,
    pub domain_lo: Vec3,
    pub domain_hi: Vec3,
    pub faces: [FaceCondition; 6],
    pub walls: Vec<RigidWall>,
    /// The walls listed by the cells their surfaces cross.
    pub wall_lists: CellLists,
    /// The `ambient` faces with the state of the air they let in.
    pub inflows: Vec<Inflow>,
    pub sensors: Vec<SensorDef>,
    pub grid: Grid,
    pub front: Option<FrontTracker>,
    /// Derived numbers shown in case.resolved.toml and summary.json.
    pub derived: Derived,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Derived {
    pub particle_mass_kg: f64,
    pub n_explosive: u64,
    pub n_air: u64,
    pub air_volume_m3: f64,
    pub air_energy: f64,
    pub air_pressure: f64,
    pub air_spacing_m: f64,
    pub explosive_energy: f64,
    pub cell_size_m: f64,
    pub cells: [usize; 3],
    pub species: Vec<(String, f64, f64)>,
    /// Further derived numbers of the parts (the DEM's), one line each.
    pub notes: Vec<String>,
    /// What the user should know before the run, one line each.
    pub warnings: Vec<String>,
}

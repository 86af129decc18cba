//! The case file: what a blast engineer describes. Every field has a default or is
//! required; `case.resolved.toml` is this structure serialised after defaults are filled.

pub use super::body_schema::*;
pub use super::shell_schema::*;
use super::Dem;
pub use crate::couple::faces::FaceCondition;
use crate::geometry::{GasSide, Shape, Vec3};
use crate::units::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    #[serde(default)]
    pub title: String,
    pub run: Run,
    pub domain: Domain,
    #[serde(default)]
    pub gas: Gas,
    #[serde(default)]
    pub charges: Vec<Charge>,
    pub air: Option<Air>,
    #[serde(default)]
    pub walls: Vec<Wall>,
    #[serde(default)]
    pub shells: Vec<Shell>,
    /// Rigid bodies (docs/rigid-bodies.md); left out of the resolved case when there are
    /// none, so that the cases written before them read and fingerprint as they did.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rigid_bodies: Vec<RigidBodyInput>,
    /// The soil as discrete element spheres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dem: Option<Dem>,
    #[serde(default)]
    pub sensors: Vec<Sensor>,
    pub front: Option<Front>,
    #[serde(default)]
    pub output: Output,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    #[serde(deserialize_with = "de_time")]
    pub end_time: f64,
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// Largest fraction of a collision cell that the fastest particle may cross in one step.
    #[serde(default = "half")]
    pub cell_courant: f64,
    /// Optional upper bound on the step (s); 0 means none.
    #[serde(default, deserialize_with = "de_time")]
    pub max_dt: f64,
    /// Largest mean number of collisions per step of the explosive particles (with
    /// co-volume) that share groups of four or more; 0: no such limit. The co-volume pressure needs the
    /// step to resolve these collisions (docs/gas-model.md).
    #[serde(default = "collision_courant")]
    pub collision_courant: f64,
    /// End of the blast phase (s; 0: none). With shell parts, the particles and their
    /// pending loads are then dropped, back pressures removed, mass-proportional damping
    /// switched on (critical for the fundamental mode, its period measured from the run)
    /// and the shells run until their kinetic energy has decayed (`ring_down_fraction` of
    /// its peak) or `end_time`, which bounds the whole run.
    #[serde(default, deserialize_with = "de_time")]
    pub particle_end_time: f64,
    #[serde(default = "ring_down_fraction")]
    pub ring_down_fraction: f64,
    /// Shell sub-steps are this fraction of the shells' Courant step.
    #[serde(default = "one_f64")]
    pub shell_courant: f64,
    /// Under MPI ranks, the grid is cut again among them once the rank with the most
    /// particles holds more than this many times the mean (0: never).
    #[serde(default = "rebalance_imbalance")]
    pub rebalance_imbalance: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faces {
    #[serde(default = "free")]
    pub x_min: FaceCondition,
    #[serde(default = "free")]
    pub x_max: FaceCondition,
    #[serde(default = "free")]
    pub y_min: FaceCondition,
    #[serde(default = "free")]
    pub y_max: FaceCondition,
    #[serde(default = "free")]
    pub z_min: FaceCondition,
    #[serde(default = "free")]
    pub z_max: FaceCondition,
}

impl Default for Faces {
    fn default() -> Self {
        Faces {
            x_min: FaceCondition::Free,
            x_max: FaceCondition::Free,
            y_min: FaceCondition::Free,
            y_max: FaceCondition::Free,
            z_min: FaceCondition::Free,
            z_max: FaceCondition::Free,
        }
    }
}

impl Faces {
    /// Condition of face `2*axis + (0 for min, 1 for max)`.
    pub fn get(&self, face: usize) -> FaceCondition {
        [
            self.x_min, self.x_max, self.y_min, self.y_max, self.z_min, self.z_max,
        ][face]
    }
}

pub const FACE_NAMES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    #[serde(deserialize_with = "de_length3")]
    pub min: Vec3,
    #[serde(deserialize_with = "de_length3")]
    pub max: Vec3,
    #[serde(default)]
    pub faces: Faces,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExchangeModel {
    /// Particle blast method: Larsen-Borgnakke exchange in the centre-of-mass frame.
    Pbm,
    /// Corpuscular method: equilibrium split imposed at every collision.
    Cpm,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CpmFrame {
    /// CPM-A: each partner's laboratory energy re-split to xi.
    Particle,
    /// CPM-B: the pair's centre-of-mass energy re-split deterministically.
    Pair,
}

/// A value or "auto". A string with a length unit (`"5 mm"`) reads as its value; any
/// other string stays a word, which validation refuses unless it is "auto".
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Auto {
    Word(String),
    Value(f64),
}

impl<'de> Deserialize<'de> for Auto {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Auto, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Num(f64),
            Int(i64),
            Str(String),
        }
        Ok(match Raw::deserialize(d)? {
            Raw::Num(x) => Auto::Value(x),
            Raw::Int(i) => Auto::Value(i as f64),
            Raw::Str(s) => match length_or_word(s) {
                Ok(x) => Auto::Value(x),
                Err(w) => Auto::Word(w),
            },
        })
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gas {
    #[serde(default = "pbm")]
    pub model: ExchangeModel,
    #[serde(default = "particle_frame")]
    pub cpm_frame: CpmFrame,
    /// Relaxation collision number Z of the PBM exchange (1: exchange at every collision).
    #[serde(default = "one_f64")]
    pub relaxation_number: f64,
    /// Collision cell edge (m), or "auto": `cell_factor` times the mean gas particle spacing
    /// over the domain.
    #[serde(default = "auto")]
    pub cell_size: Auto,
    #[serde(default = "one_f64")]
    pub cell_factor: f64,
    /// A cell holding more than this many particles is split into sub-cells for partner
    /// selection, so that dense regions collide locally.
    #[serde(default = "subcell_target")]
    pub subcell_target: u32,
    /// Air-air mean free path at ambient density, as a fraction of the ambient air spacing.
    #[serde(default = "air_mfp")]
    pub air_mean_free_path: f64,
}

impl Default for Gas {
    fn default() -> Self {
        toml::from_str("").unwrap()
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Detonation {
    #[serde(
        default,
        deserialize_with = "de_length3_list",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub points: Vec<Vec3>,
    #[serde(default, deserialize_with = "de_time")]
    pub time: f64,
}

impl Default for Detonation {
    fn default() -> Self {
        Detonation {
            points: vec![],
            time: 0.0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Charge {
    #[serde(default)]
    pub name: String,
    /// Preset name (see `case::presets`) or "user".
    #[serde(default = "user")]
    pub explosive: String,
    #[serde(
        default,
        deserialize_with = "de_opt_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub density: Option<f64>,
    #[serde(
        default,
        deserialize_with = "de_opt_energy_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub energy_density: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    #[serde(
        default,
        deserialize_with = "de_opt_velocity",
        skip_serializing_if = "Option::is_none"
    )]
    pub detonation_velocity: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub co_volume: Option<f64>,
    pub geometry: Shape,
    /// Particle count inside the domain. Required for the first charge; later charges
    /// default to the first charge's particle mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_particles: Option<u64>,
    #[serde(default)]
    pub detonation: Detonation,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Count {
    Number(u64),
    Rule(String),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Air {
    #[serde(default = "air_preset")]
    pub preset: String,
    #[serde(
        default,
        deserialize_with = "de_opt_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub density: Option<f64>,
    #[serde(
        default,
        deserialize_with = "de_opt_energy_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub energy_density: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// A number, or "equal_mass" (the paper's rule: air particles as heavy as HE particles).
    #[serde(default = "equal_mass")]
    pub n_particles: Count,
    /// Region the air fills; the whole domain when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<Shape>,
    /// Volumes without air, besides the charges and obstacle walls.
    #[serde(default)]
    pub exclude: Vec<Shape>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub name: String,
    pub geometry: Shape,
    /// "inside": the gas is inside the shape (closed vessel); "outside": an obstacle. For a
    /// plane, "outside" puts the gas on the side its normal points to.
    pub gas_side: GasSide,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    #[serde(deserialize_with = "de_length3")]
    pub center: Vec3,
    #[serde(deserialize_with = "de_length")]
    pub radius: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensor {
    pub name: String,
    /// A wall or shell part name, or a domain face as "domain.x_min" ... "domain.z_max".
    pub wall: String,
    /// Only impacts within `radius` of `center` count; the whole wall when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patch: Option<Patch>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Front {
    /// Defaults to the first charge's first detonation point.
    #[serde(
        default,
        deserialize_with = "de_opt_length3",
        skip_serializing_if = "Option::is_none"
    )]
    pub center: Option<Vec3>,
    #[serde(default = "shell_width", deserialize_with = "de_length")]
    pub shell_width: f64,
    /// The front is the largest radius where the air pressure is at least this many times
    /// the ambient pressure.
    #[serde(default = "two")]
    pub threshold: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Interval of energy, sensor and front histories (s); 0: end_time / 200.
    #[serde(default, deserialize_with = "de_time")]
    pub history_interval: f64,
    /// Interval of VTK snapshots (s); 0: end_time / 10.
    #[serde(default, deserialize_with = "de_time")]
    pub snapshot_interval: f64,
    /// Extra snapshot times (s), hit exactly.
    #[serde(default, deserialize_with = "de_time_list")]
    pub snapshot_times: Vec<f64>,
    #[serde(default = "yes")]
    pub vtk: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            history_interval: 0.0,
            snapshot_interval: 0.0,
            snapshot_times: vec![],
            vtk: true,
        }
    }
}

fn one_u64() -> u64 {
    1
}
fn one_f64() -> f64 {
    1.0
}
fn half() -> f64 {
    0.5
}
fn rebalance_imbalance() -> f64 {
    1.1
}
fn ring_down_fraction() -> f64 {
    1e-4
}
fn collision_courant() -> f64 {
    0.2
}
fn two() -> f64 {
    2.0
}
fn yes() -> bool {
    true
}
fn free() -> FaceCondition {
    FaceCondition::Free
}
fn pbm() -> ExchangeModel {
    ExchangeModel::Pbm
}
fn particle_frame() -> CpmFrame {
    CpmFrame::Particle
}
fn auto() -> Auto {
    Auto::Word("auto".into())
}
fn subcell_target() -> u32 {
    24
}
fn air_mfp() -> f64 {
    0.3
}
pub(super) fn user() -> String {
    "user".into()
}
fn air_preset() -> String {
    "air".into()
}
fn equal_mass() -> Count {
    Count::Rule("equal_mass".into())
}
fn shell_width() -> f64 {
    0.01
}

//! The `[[shells]]` tables of the case file: a generated plate or a keyword mesh, its
//! material, constraints, loads and named points.

use crate::geometry::{Shape, Vec3};
use crate::units::*;
use serde::{Deserialize, Serialize};

/// A shell part: a generated plate or a mesh from an LS-DYNA keyword file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shell {
    pub name: String,
    pub material: MaterialInput,
    /// Shell thickness; for a mesh file, overrides the thickness of its sections.
    #[serde(
        default,
        deserialize_with = "de_opt_length",
        skip_serializing_if = "Option::is_none"
    )]
    pub thickness: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate: Option<PlateInput>,
    /// LS-DYNA keyword file (*NODE, *ELEMENT_SHELL, *PART, *SECTION_SHELL), relative to the
    /// case file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Through-thickness integration points.
    #[serde(default = "five")]
    pub integration_points: u32,
    /// Hourglass stiffness coefficient.
    #[serde(default = "hourglass")]
    pub hourglass: f64,
    #[serde(default)]
    pub constraints: Vec<Constraint>,
    /// Uniform pressure on the face the element normals point to (the dry side), pushing
    /// the shell against its normal; removed at `run.particle_end_time`.
    #[serde(default, deserialize_with = "de_pressure")]
    pub back_pressure: f64,
    /// A prescribed pressure on the face opposite the normals (pushing along the normal),
    /// for verification: `value` times the piecewise-linear `curve` of [time s, factor].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<PressureLoad>,
    /// Spatial smoothing of the particle load: each hit loads the nodes within this
    /// radius of it, weighted by (1 - d / radius); 0 (the default) loads the struck
    /// triangle's nodes by its shape functions.
    #[serde(default, deserialize_with = "de_length")]
    pub smooth_radius: f64,
    /// Temporal smoothing of the particle load: the impulses enter a reservoir per node
    /// that releases them with this time constant; 0 (the default) applies each gas
    /// step's impulses over the next gas step.
    #[serde(default, deserialize_with = "de_time")]
    pub impulse_decay_time: f64,
    #[serde(default = "zero3", deserialize_with = "de_velocity3")]
    pub initial_velocity: Vec3,
    /// Named points whose displacement goes to nodes.csv (the nearest node is used).
    #[serde(default)]
    pub points: Vec<NamedPoint>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialInput {
    /// "AL-6XN", "Weldox-700E", or "user" with `model` and every value.
    #[serde(default = "super::schema::user")]
    pub preset: String,
    /// "elastic" or "modified_johnson_cook".
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    #[serde(
        default,
        deserialize_with = "de_opt_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub density: Option<f64>,
    #[serde(
        default,
        deserialize_with = "de_opt_pressure",
        skip_serializing_if = "Option::is_none"
    )]
    pub youngs_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    #[serde(
        default,
        deserialize_with = "de_opt_pressure",
        skip_serializing_if = "Option::is_none"
    )]
    pub yield_stress: Option<f64>,
    #[serde(
        default,
        deserialize_with = "de_opt_pressure",
        skip_serializing_if = "Option::is_none"
    )]
    pub hardening_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hardening_exponent: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_coefficient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_strain_rate: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal_exponent: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub room_temperature: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub melting_temperature: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub taylor_quinney: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heat_capacity: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adiabatic: Option<bool>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A flat rectangular plate normal to `normal` at `position`, spanning `min..max` in the
/// two other axes taken cyclically (for z: x, y; for x: y, z; for y: z, x). With a window,
/// the border outside it is clamped and rigid (edges on the plate's own edge excepted, for
/// symmetry planes); `elements` count across the window.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateInput {
    pub normal: Axis,
    #[serde(deserialize_with = "de_length")]
    pub position: f64,
    #[serde(deserialize_with = "de_length2")]
    pub min: [f64; 2],
    #[serde(deserialize_with = "de_length2")]
    pub max: [f64; 2],
    #[serde(
        default,
        deserialize_with = "de_opt_length2",
        skip_serializing_if = "Option::is_none"
    )]
    pub window_min: Option<[f64; 2]>,
    #[serde(
        default,
        deserialize_with = "de_opt_length2",
        skip_serializing_if = "Option::is_none"
    )]
    pub window_max: Option<[f64; 2]>,
    pub elements: [usize; 2],
}

/// Degrees of freedom fixed on the nodes inside `region`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fixity {
    /// All six.
    Clamped,
    /// The three translations.
    Pinned,
    /// Mirror planes normal to x, y or z: that translation and the rotations about the two
    /// other axes.
    SymmetryX,
    SymmetryY,
    SymmetryZ,
}

impl Fixity {
    pub fn dofs(self) -> [bool; 6] {
        match self {
            Fixity::Clamped => [true; 6],
            Fixity::Pinned => [true, true, true, false, false, false],
            Fixity::SymmetryX => [true, false, false, false, true, true],
            Fixity::SymmetryY => [false, true, false, true, false, true],
            Fixity::SymmetryZ => [false, false, true, true, true, false],
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    pub region: Shape,
    pub fix: Fixity,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureLoad {
    #[serde(deserialize_with = "de_pressure")]
    pub value: f64,
    /// [time s, factor] pairs, piecewise linear, constant beyond the last.
    pub curve: Vec<[f64; 2]>,
}

/// A piecewise-linear curve of [time, factor] pairs at `t`, constant beyond its ends.
pub fn curve_at(c: &[[f64; 2]], t: f64) -> f64 {
    match c.iter().position(|p| p[0] > t) {
        None => c.last().map_or(1.0, |p| p[1]),
        Some(0) => c[0][1],
        Some(i) => {
            let (a, b) = (c[i - 1], c[i]);
            a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedPoint {
    pub name: String,
    #[serde(deserialize_with = "de_length3")]
    pub position: Vec3,
}

fn five() -> u32 {
    5
}
fn hourglass() -> f64 {
    0.1
}
fn zero3() -> Vec3 {
    [0.0; 3]
}

//! The `[[rigid_bodies]]` tables of the case file: a box, a cylinder or a shell mesh taken
//! as rigid, how its mass is known, the motions held fixed, its initial velocities and the
//! shell nodes tied to it (docs/rigid-bodies.md section 6).

use crate::geometry::Vec3;
use crate::rigid::Region;
use crate::units::*;
use serde::{Deserialize, Serialize};

/// A rigid body. Give `density`, or `mass` (with, optionally, `inertia`, and
/// `center_of_mass` with it); what is not given follows from the shape at uniform density.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyInput {
    pub name: String,
    pub geometry: RigidGeometry,
    /// Density of a homogeneous body (for a shell mesh, of its material: the mass per area
    /// is density times thickness).
    #[serde(
        default,
        deserialize_with = "de_opt_density",
        skip_serializing_if = "Option::is_none"
    )]
    pub density: Option<f64>,
    /// kg, plain numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// With `mass` and `inertia`: the centre of mass, when it is not the shape's centroid.
    #[serde(
        default,
        deserialize_with = "de_opt_length3",
        skip_serializing_if = "Option::is_none"
    )]
    pub center_of_mass: Option<Vec3>,
    /// With `mass`: the inertia tensor about the centre of mass in the case's axes, kg m^2,
    /// plain numbers, as rows `[[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]` with the
    /// off-diagonal entries the negative products of inertia (`Ixy = -integral x y dm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[[f64; 3]; 3]>,
    /// Motions held at zero, in the case's axes at the centre of mass: any of "x", "y",
    /// "z" (translations) and "rx", "ry", "rz" (rotations about those axes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fixed: Vec<RigidDof>,
    #[serde(default = "zero3", deserialize_with = "de_velocity3")]
    pub initial_velocity: Vec3,
    /// rad/s, plain numbers, about the centre of mass.
    #[serde(default = "zero3")]
    pub initial_angular_velocity: Vec3,
    /// Whether gravity acts on the body: `dem.gravity` in a case with soil, else
    /// [0, 0, -9.81] m/s^2 ([`super::rigid_gravity`]).
    #[serde(default = "yes")]
    pub gravity: bool,
    /// Shell nodes that move with the body: those of shell `shell` inside `region`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ties: Vec<Tie>,
}

/// The shape of a rigid body, in the case's coordinates at t = 0 (the body's own axes
/// are the case's axes then).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "snake_case", deny_unknown_fields)]
pub enum RigidGeometry {
    Box {
        #[serde(deserialize_with = "de_length3")]
        min: Vec3,
        #[serde(deserialize_with = "de_length3")]
        max: Vec3,
    },
    /// `center` is the middle of the axis; the gas sees the prism on `facets` sides
    /// (automatic: a sag of the chords of 1e-3 of the radius, 72 facets).
    Cylinder {
        #[serde(deserialize_with = "de_length3")]
        center: Vec3,
        axis: Vec3,
        #[serde(deserialize_with = "de_length")]
        radius: f64,
        #[serde(deserialize_with = "de_length")]
        length: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        facets: Option<u32>,
    },
    /// An LS-DYNA keyword file (*NODE, *ELEMENT_SHELL, *SECTION_SHELL), relative to the
    /// case file, read as a shell mesh.
    Mesh {
        file: String,
        /// "shell": a shell of its sections' thickness; "solid": the homogeneous solid that
        /// its closed surface bounds (normals outward).
        #[serde(default = "shell_fill")]
        fill: MeshFill,
        /// With fill = "shell": overrides the thickness of the mesh's sections.
        #[serde(
            default,
            deserialize_with = "de_opt_length",
            skip_serializing_if = "Option::is_none"
        )]
        thickness: Option<f64>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshFill {
    Shell,
    Solid,
}

/// One degree of freedom of a rigid body, in the case's axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RigidDof {
    X,
    Y,
    Z,
    Rx,
    Ry,
    Rz,
}

impl RigidDof {
    /// Its index among (x, y, z, rx, ry, rz).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The nodes of a shell part inside a box region, moved with the body.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tie {
    /// The name of a `[[shells]]` part.
    pub shell: String,
    pub region: Region,
    /// Only the region's nodes inside this shape too (or on its surface), as a shell
    /// constraint's region takes them: e.g. a half-space plane cutting a holder's corner
    /// triangle out of the box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within: Option<crate::geometry::Shape>,
}

fn zero3() -> Vec3 {
    [0.0; 3]
}
fn yes() -> bool {
    true
}
fn shell_fill() -> MeshFill {
    MeshFill::Shell
}

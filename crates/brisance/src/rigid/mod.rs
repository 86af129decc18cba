//! Rigid bodies, as LS-DYNA's *MAT_RIGID parts: the test module of a blast rig, a vehicle
//! hull, a holder. See docs/rigid-bodies.md for the model and the tests that check it.
//!
//! - `surface.rs`: the body's triangles (a box, a faceted cylinder, a shell mesh) and the
//!   world triangles at a position and orientation;
//! - `mass.rs`: mass, centre of mass and inertia, in closed form, by the polyhedral volume
//!   integrals of a closed surface, or as thin laminas, and the checks of given values;
//! - `body.rs`: the motion: impulses and their moments, gravity, fixed degrees of freedom,
//!   the rotation scheme, the energy account;
//! - `model.rs`: a body built from its description;
//! - `ties.rs`: the regions of shell nodes that move with a body;
//! - `math.rs`: 3 x 3 matrices and quaternions.
//!
//! Nothing here knows the case file (case/ converts its tables) or the other parts.

pub mod body;
pub mod mass;
pub mod math;
pub mod model;
pub mod surface;
pub mod ties;

pub use body::{Dofs, RigidBody};
pub use mass::{check_inertia, MassProperties};
pub use math::{Mat3, Quat};
pub use model::{build, mass_properties, surface_of, Geometry, MassInput, RigidModel};
pub use surface::{auto_facets, TriSurface};
pub use ties::{nodes_in_region, Region};

#[cfg(test)]
mod tests;

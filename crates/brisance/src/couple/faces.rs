//! The faces of the particle domain as surfaces: what each does to a particle that reaches
//! it. The case file names a condition per face (`domain.faces`).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaceCondition {
    /// Particles crossing the face are removed (their energy is logged as outflow).
    Free,
    /// Rigid specular wall.
    Reflect,
    /// Same physics as `reflect`: a mirror plane.
    Symmetry,
    /// Free outflow, and ambient air flowing in as through an open boundary to still air
    /// (the Maxwellian inflow flux of the air's ambient state).
    Ambient,
}

impl FaceCondition {
    /// Whether the face reflects particles (a wall or a mirror plane).
    pub fn reflects(self) -> bool {
        matches!(self, FaceCondition::Reflect | FaceCondition::Symmetry)
    }
}

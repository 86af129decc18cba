//! Ties of shell nodes to a rigid body: the box region whose nodes move with the body (as
//! LS-DYNA's *CONSTRAINED_EXTRA_NODES makes nodes part of a rigid body), and which nodes of
//! a mesh lie in it.

use crate::geometry::{norm, sub, Vec3};
use serde::{Deserialize, Serialize};

/// An axis-aligned box, closed: a node on its faces is inside.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    #[serde(deserialize_with = "crate::units::de_length3")]
    pub min: Vec3,
    #[serde(deserialize_with = "crate::units::de_length3")]
    pub max: Vec3,
}

/// Slack of the region's faces, as a fraction of its diagonal: a node written to the same
/// coordinate as the face, but rounded differently (a mesh generator's 0.1 + 0.2), is in.
pub const REGION_TOLERANCE: f64 = 1e-9;

impl Region {
    /// Whether the region is a box of positive extent on every axis (a plane of nodes needs
    /// a region of some thickness around it).
    pub fn check(&self) -> Result<(), String> {
        let finite = self.min.iter().chain(&self.max).all(|x| x.is_finite());
        if !finite || (0..3).any(|k| self.max[k] <= self.min[k]) {
            return Err(format!(
                "the region max {:?} must exceed its min {:?} on every axis (give a plane of \
                 nodes a thickness around it)",
                self.max, self.min
            ));
        }
        Ok(())
    }

    pub fn contains(&self, p: Vec3) -> bool {
        let tol = REGION_TOLERANCE * norm(sub(self.max, self.min));
        (0..3).all(|k| p[k] >= self.min[k] - tol && p[k] <= self.max[k] + tol)
    }

    /// Whether two regions share a point (a node there would be tied twice).
    pub fn overlaps(&self, o: &Region) -> bool {
        (0..3).all(|k| self.min[k] <= o.max[k] && o.min[k] <= self.max[k])
    }
}

/// The indices of the nodes inside `region`, ascending.
pub fn nodes_in_region(nodes: &[Vec3], region: &Region) -> Vec<usize> {
    (0..nodes.len())
        .filter(|&i| region.contains(nodes[i]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_border_of_a_plate_is_found_and_its_faces_are_closed() {
        // a 1 m plate of 10 x 10 elements at z = 0: the strip x <= 0.1 holds two columns
        let (m, _) =
            crate::shell::generate_plate([0.5, 0.5, 0.0], 2, [1.0, 1.0], None, [10, 10], 0.01);
        let strip = Region {
            min: [-0.01, -0.01, -0.001],
            max: [0.1, 1.01, 0.001],
        };
        strip.check().unwrap();
        let got = nodes_in_region(&m.nodes, &strip);
        assert_eq!(got.len(), 22);
        assert!(got.iter().all(|&i| m.nodes[i][0] <= 0.1 + 1e-12));
        assert!(got.windows(2).all(|w| w[0] < w[1]));
        let flat = Region {
            min: [0.0, 0.0, 0.0],
            max: [1.0, 1.0, 0.0],
        };
        assert!(flat.check().unwrap_err().contains("thickness"));
        assert!(strip.overlaps(&Region {
            min: [0.1, 0.0, 0.0],
            max: [0.2, 0.1, 0.1]
        }));
        assert!(!strip.overlaps(&Region {
            min: [0.11, 0.0, 0.0],
            max: [0.2, 0.1, 0.1]
        }));
    }
}

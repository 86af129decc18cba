//! What a shell part reports about itself: fields per element for the snapshots and the
//! coupling (plastic work and strain, temperature, thickness, area normals, centroids, the
//! stress of a thickness point in the global frame) and its momentum.

use super::{element, element_area_normal, ShellPart};
use crate::geometry::{add, scale, Vec3};

impl ShellPart {
    /// Plastic work per element, J.
    pub fn element_plastic_work(&self) -> Vec<f64> {
        self.elements.iter().map(|e| e.plastic_work).collect()
    }

    /// Equivalent plastic strain per element: the largest over the thickness points.
    pub fn element_plastic_strain(&self) -> Vec<f64> {
        self.points
            .chunks(self.zeta.len())
            .map(|c| c.iter().map(|p| p.plastic_strain).fold(0.0, f64::max))
            .collect()
    }

    /// Temperature per element: the largest over the thickness points, K.
    pub fn element_temperature(&self) -> Vec<f64> {
        self.points
            .chunks(self.zeta.len())
            .map(|c| {
                c.iter()
                    .map(|p| p.temperature)
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect()
    }

    /// Current thickness per element.
    pub fn element_thickness(&self) -> Vec<f64> {
        self.elements.iter().map(|e| e.thickness).collect()
    }

    /// Current area normal (area times unit normal) per element.
    pub fn element_area_normals(&self) -> Vec<Vec3> {
        self.elements
            .iter()
            .map(|el| {
                let [a, b, c, d] = el.nodes.map(|n| self.x[n as usize]);
                element_area_normal(a, b, c, d)
            })
            .collect()
    }

    /// Corotational frame [e1, e2, n] of element `e` in the current configuration (the
    /// frame of the stored stresses).
    pub fn element_frame(&self, e: usize) -> [Vec3; 3] {
        let el = &self.elements[e];
        element::geometry(&el.nodes.map(|n| self.x[n as usize]), &el.bref).e
    }

    /// Stress of integration point `k` of element `e` in the global frame (3x3, Pa).
    pub fn point_stress_global(&self, e: usize, k: usize) -> [[f64; 3]; 3] {
        let f = self.element_frame(e);
        let s = self.points[e * self.zeta.len() + k].stress;
        let mut out = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                out[i][j] = s[0] * f[0][i] * f[0][j]
                    + s[1] * f[1][i] * f[1][j]
                    + s[2] * (f[0][i] * f[1][j] + f[1][i] * f[0][j]);
            }
        }
        out
    }

    /// Current centroid (mean of the four nodes) per element.
    pub fn element_centroids(&self) -> Vec<Vec3> {
        self.elements
            .iter()
            .map(|el| {
                let p = el.nodes.map(|n| self.x[n as usize]);
                scale(add(add(p[0], p[1]), add(p[2], p[3])), 0.25)
            })
            .collect()
    }

    /// Linear momentum sum m v.
    pub fn momentum(&self) -> Vec3 {
        let mut p = [0.0; 3];
        for a in 0..self.x.len() {
            p = add(p, scale(self.v[a], self.mass[a]));
        }
        p
    }
}

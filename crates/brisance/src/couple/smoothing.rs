//! Spatial smoothing of the particle load on a shell part (docs/shell-coupling.md, "Load
//! smoothing"). A particle hit normally loads the three nodes of the triangle it strikes,
//! by the triangle's shape functions. With a smoothing radius rho, it loads instead every
//! node within rho of the hit point, with weights w_a proportional to (1 - d_a / rho)+ and
//! summing to one. The same weights give the surface velocity and the effective mass of the
//! rebound, so momentum and energy stay exact. Distances are taken in the reference
//! configuration: the weights then depend only on where on the mesh the hit is, and a few
//! per cent of membrane strain changes them by as little.

use crate::geometry::{add, dot, scale, sub, Vec3};
use std::collections::BTreeMap;

/// The candidate nodes of each triangle of a part, for one smoothing radius.
#[derive(Debug, Clone)]
pub struct LoadKernel {
    pub radius: f64,
    /// Reference node positions.
    reference: Vec<Vec3>,
    /// Per triangle: every node that can lie within `radius` of a point of the triangle.
    candidates: Vec<Vec<u32>>,
}

impl LoadKernel {
    /// Candidates of each triangle found through a grid of cells of edge `radius` over the
    /// reference nodes, so that building the kernel costs about (triangles x candidates).
    pub fn new(radius: f64, reference: &[Vec3], tris: &[[u32; 3]]) -> LoadKernel {
        assert!(radius > 0.0, "LoadKernel: radius must be positive");
        let cell = |x: Vec3| x.map(|c| (c / radius).floor() as i64);
        let mut cells: BTreeMap<[i64; 3], Vec<u32>> = BTreeMap::new();
        for (i, &x) in reference.iter().enumerate() {
            cells.entry(cell(x)).or_default().push(i as u32);
        }
        let candidates = tris
            .iter()
            .map(|t| {
                let v = t.map(|i| reference[i as usize]);
                let centroid = scale(add(add(v[0], v[1]), v[2]), 1.0 / 3.0);
                let reach = radius
                    + v.iter()
                        .map(|&x| {
                            let d = sub(x, centroid);
                            dot(d, d).sqrt()
                        })
                        .fold(0.0, f64::max);
                let lo = cell(centroid.map(|c| c - reach));
                let hi = cell(centroid.map(|c| c + reach));
                let mut found = vec![];
                for i in lo[0]..=hi[0] {
                    for j in lo[1]..=hi[1] {
                        for k in lo[2]..=hi[2] {
                            for &n in cells.get(&[i, j, k]).map_or(&[][..], |v| &v[..]) {
                                let d = sub(reference[n as usize], centroid);
                                if dot(d, d) <= reach * reach {
                                    found.push(n);
                                }
                            }
                        }
                    }
                }
                found.sort_unstable();
                found
            })
            .collect();
        LoadKernel {
            radius,
            reference: reference.to_vec(),
            candidates,
        }
    }

    /// The nodes and weights of a hit on triangle `k` of nodes `nodes` at barycentric
    /// `shape` weights, written into `out` (cleared first). Falls back to the shape
    /// functions when no node lies within the radius (a radius below the element size).
    pub fn weights(&self, k: usize, nodes: [u32; 3], shape: [f64; 3], out: &mut Vec<(u32, f64)>) {
        out.clear();
        let mut p = [0.0; 3];
        for a in 0..3 {
            p = add(p, scale(self.reference[nodes[a] as usize], shape[a]));
        }
        let mut sum = 0.0;
        for &n in &self.candidates[k] {
            let d = sub(self.reference[n as usize], p);
            let w = 1.0 - dot(d, d).sqrt() / self.radius;
            if w > 0.0 {
                out.push((n, w));
                sum += w;
            }
        }
        if sum > 0.0 {
            out.iter_mut().for_each(|e| e.1 /= sum);
        } else {
            out.extend(nodes.iter().zip(shape).map(|(&n, w)| (n, w)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square of 10 x 10 elements split into triangles along 0-2 diagonals.
    fn square() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let n = 11;
        let nodes: Vec<Vec3> = (0..n * n)
            .map(|i| [(i % n) as f64 * 0.1, (i / n) as f64 * 0.1, 0.0])
            .collect();
        let mut tris = vec![];
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let q = [
                    j * n + i,
                    j * n + i + 1,
                    (j + 1) * n + i + 1,
                    (j + 1) * n + i,
                ];
                let q = q.map(|x| x as u32);
                tris.push([q[0], q[1], q[2]]);
                tris.push([q[0], q[2], q[3]]);
            }
        }
        (nodes, tris)
    }

    #[test]
    fn weights_sum_to_one_reach_every_node_in_radius_and_keep_the_centre() {
        let (nodes, tris) = square();
        let kernel = LoadKernel::new(0.25, &nodes, &tris);
        let mut out = vec![];
        // a hit at the node (0.5, 0.5): triangle 2 * (4 * 10 + 4) + 0 has it as vertex 2
        let k = 2 * (4 * 10 + 4);
        kernel.weights(k, tris[k], [0.0, 0.0, 1.0], &mut out);
        let sum: f64 = out.iter().map(|e| e.1).sum();
        assert!((sum - 1.0).abs() < 1e-14, "weights sum to {sum}");
        // every node strictly within 0.25 of (0.5, 0.5): 21 of them (distances 0, 0.1,
        // 0.141, 0.2, 0.224)
        assert_eq!(out.len(), 21);
        let centroid = out
            .iter()
            .fold([0.0; 3], |c, &(n, w)| add(c, scale(nodes[n as usize], w)));
        // symmetric weights about the hit point: the load's centre is the hit point
        assert!((centroid[0] - 0.5).abs() < 1e-14 && (centroid[1] - 0.5).abs() < 1e-14);
        // a radius below the element size falls back to the shape functions
        let tight = LoadKernel::new(0.01, &nodes, &tris);
        tight.weights(0, tris[0], [0.2, 0.3, 0.5], &mut out);
        assert_eq!(out, vec![(0, 0.2), (1, 0.3), (12, 0.5)]);
    }
}

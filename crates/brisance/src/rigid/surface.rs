//! The surface of a rigid body as triangles: a box, a faceted cylinder or a shell mesh,
//! its closedness check, and the world triangles at a position and orientation.

use super::math::{quat_rotate, Quat};
use crate::geometry::{add, cross, dot, norm, normalized, scale, sub, Vec3};
use crate::shell::ShellMesh;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// Triangles on vertices; each triangle's normal follows the right-hand rule of its vertex
/// order (outward for the closed box and cylinder). Built in world coordinates at t = 0;
/// a body keeps it in its body frame (see [`TriSurface::centred`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TriSurface {
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// Largest sag of a facet chord below the circle, as a fraction of the radius, that the
/// automatic facet count of a cylinder allows: 1e-3 gives 72 facets, a cross-section area
/// 0.13 % below the circle's and an axial inertia 0.25 % below it (mass.rs derives both).
pub const CYLINDER_SAG: f64 = 1e-3;
/// Fewest and most facets around a cylinder: below 8 the prism is no cylinder (its area
/// is 10 % short), above 4096 the facets are finer than anything the gas resolves.
pub const MIN_FACETS: u32 = 8;
pub const MAX_FACETS: u32 = 4096;

/// The automatic facet count of a cylinder: the smallest multiple of 4 whose chords sag at
/// most [`CYLINDER_SAG`] of the radius (`1 - cos(pi / n) <= sag`), so that the polygon has
/// vertices on both transverse axes. The sag is relative, so the count does not depend on
/// the radius: a relative accuracy of the shape is what the mass and the gas hits need.
pub fn auto_facets() -> u32 {
    let n = std::f64::consts::PI / (1.0 - CYLINDER_SAG).acos();
    (4.0 * (n / 4.0).ceil()) as u32
}

impl TriSurface {
    /// The axis-aligned box `min .. max`: 8 vertices, 12 triangles, normals outward.
    pub fn cuboid(min: Vec3, max: Vec3) -> TriSurface {
        // vertex of corner bits (bx, by, bz): index bx + 2 by + 4 bz
        let vertices = (0..8)
            .map(|i| {
                let pick = |k: usize| if i >> k & 1 == 1 { max[k] } else { min[k] };
                [pick(0), pick(1), pick(2)]
            })
            .collect();
        let mut triangles = Vec::with_capacity(12);
        for k in 0..3 {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            for side in 0..2u32 {
                let at = |ua: u32, ub: u32| (side << k) | (ua << a) | (ub << b);
                // counter-clockwise in (a, b) gives e_a x e_b = +e_k: outward on the max side
                let mut quad = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)];
                if side == 0 {
                    quad.reverse();
                }
                triangles.push([quad[0], quad[1], quad[2]]);
                triangles.push([quad[0], quad[2], quad[3]]);
            }
        }
        TriSurface {
            vertices,
            triangles,
        }
    }

    /// A circular cylinder of `radius` and `length` along `axis` (any length, not zero)
    /// centred at `center`, as a prism on the regular `facets`-gon inscribed in its circle:
    /// 2 `facets` side triangles and a fan of `facets` triangles on each cap from its
    /// centre, normals outward. Facets at least 3.
    pub fn cylinder(center: Vec3, axis: Vec3, radius: f64, length: f64, facets: u32) -> TriSurface {
        let a = normalized(axis);
        // any unit vector across the axis: the world axis least aligned with it, projected
        let k = (0..3)
            .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
            .unwrap_or(0);
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let u = normalized(sub(e, scale(a, dot(e, a))));
        let w = cross(a, u);
        let n = facets.max(3);
        let bottom = sub(center, scale(a, 0.5 * length));
        let top = add(center, scale(a, 0.5 * length));
        let mut vertices = Vec::with_capacity(2 * n as usize + 2);
        for base in [bottom, top] {
            for i in 0..n {
                let phi = 2.0 * std::f64::consts::PI * f64::from(i) / f64::from(n);
                let radial = add(scale(u, phi.cos()), scale(w, phi.sin()));
                vertices.push(add(base, scale(radial, radius)));
            }
        }
        vertices.push(bottom);
        vertices.push(top);
        let (bc, tc) = (2 * n, 2 * n + 1);
        let mut triangles = Vec::with_capacity(4 * n as usize);
        for i in 0..n {
            let j = (i + 1) % n;
            // u x w = a: increasing phi turns about +a, so (b_i, b_j, t_j) faces outward
            triangles.push([i, j, n + j]);
            triangles.push([i, n + j, n + i]);
            triangles.push([tc, n + i, n + j]);
            triangles.push([bc, j, i]);
        }
        TriSurface {
            vertices,
            triangles,
        }
    }

    /// A shell mesh's mid-surface, each quad split along its 0-2 diagonal as the gas sees
    /// shell facets (couple/facets.rs), with the thickness of each triangle's element.
    pub fn from_shell_mesh(mesh: &ShellMesh) -> (TriSurface, Vec<f64>) {
        let mut triangles = Vec::with_capacity(2 * mesh.quads.len());
        let mut thickness = Vec::with_capacity(2 * mesh.quads.len());
        for (q, t) in mesh.quads.iter().zip(&mesh.thickness) {
            triangles.push([q[0], q[1], q[2]]);
            triangles.push([q[0], q[2], q[3]]);
            thickness.extend([*t, *t]);
        }
        (
            TriSurface {
                vertices: mesh.nodes.clone(),
                triangles,
            },
            thickness,
        )
    }

    /// The three vertices of triangle `k`.
    pub fn corners(&self, k: usize) -> [Vec3; 3] {
        self.triangles[k].map(|i| self.vertices[i as usize])
    }

    /// Area-weighted normal of triangle `k` (half the cross product of two edges).
    pub fn area_normal(&self, k: usize) -> Vec3 {
        let [p0, p1, p2] = self.corners(k);
        scale(cross(sub(p1, p0), sub(p2, p0)), 0.5)
    }

    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|k| norm(self.area_normal(k)))
            .sum()
    }

    /// Axis-aligned bounding box (min, max) of the vertices.
    pub fn bounding_box(&self) -> (Vec3, Vec3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }

    /// Whether the triangles close a volume consistently: every edge is used by exactly two
    /// triangles, once in each direction (so the normals all point out, or all in). The
    /// divergence theorem that gives a solid's volume and inertia from its surface needs
    /// it. The message names an offending edge by its vertex indices.
    pub fn check_closed(&self) -> Result<(), String> {
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for e in 0..3 {
                *edges.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
            }
        }
        // deterministic message: the smallest offending edge
        let mut bad: Vec<(u32, u32, u32, u32)> = edges
            .iter()
            .filter_map(|(&(a, b), &n)| {
                let back = edges.get(&(b, a)).copied().unwrap_or(0);
                (n != 1 || back != 1).then_some((a, b, n, back))
            })
            .collect();
        bad.sort_unstable();
        match bad.first() {
            None if !self.triangles.is_empty() => Ok(()),
            None => Err("the surface has no triangles".into()),
            Some(&(a, b, n, back)) => Err(format!(
                "the surface is not closed: the edge from vertex {a} to vertex {b} is used {n} \
                 time(s) in that direction and {back} time(s) in the other (each edge needs one \
                 of each: holes, T-junctions or flipped elements break this; {} edges do)",
                bad.len()
            )),
        }
    }

    /// The same surface moved by `-origin`: world coordinates at t = 0 to the body frame
    /// whose origin is the centre of mass and whose axes are the world axes at t = 0.
    pub fn centred(&self, origin: Vec3) -> TriSurface {
        TriSurface {
            vertices: self.vertices.iter().map(|v| sub(*v, origin)).collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The vertices in the world: body-frame vertices rotated by `q` and moved to `x`.
    pub fn world_vertices(&self, x: Vec3, q: Quat) -> Vec<Vec3> {
        self.vertices
            .iter()
            .map(|v| add(x, quat_rotate(q, *v)))
            .collect()
    }

    /// The triangles in the world, by their corners, at position `x` and orientation `q`.
    pub fn world_triangles(&self, x: Vec3, q: Quat) -> Vec<[Vec3; 3]> {
        let w = self.world_vertices(x, q);
        self.triangles
            .iter()
            .map(|t| t.map(|i| w[i as usize]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::math::quat_exp;
    use super::*;

    /// Every normal points away from the centroid of the solid (true of convex shapes).
    fn outward(s: &TriSurface, centre: Vec3) -> bool {
        (0..s.triangles.len()).all(|k| {
            let [p0, p1, p2] = s.corners(k);
            let c = scale(add(add(p0, p1), p2), 1.0 / 3.0);
            dot(s.area_normal(k), sub(c, centre)) > 0.0
        })
    }

    #[test]
    fn box_is_closed_with_outward_normals_and_its_area() {
        let s = TriSurface::cuboid([1.0, 2.0, 3.0], [1.5, 4.0, 3.1]);
        assert_eq!((s.vertices.len(), s.triangles.len()), (8, 12));
        s.check_closed().unwrap();
        assert!(outward(&s, [1.25, 3.0, 3.05]));
        let want = 2.0 * (0.5 * 2.0 + 2.0 * 0.1 + 0.5 * 0.1);
        assert!((s.area() - want).abs() < 1e-14 * want);
    }

    #[test]
    fn cylinder_is_closed_with_outward_normals() {
        for axis in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [1.0, -2.0, 0.5]] {
            let c = [0.2, -0.1, 0.4];
            let s = TriSurface::cylinder(c, axis, 0.3, 0.8, 24);
            assert_eq!(s.triangles.len(), 4 * 24);
            s.check_closed().unwrap();
            assert!(outward(&s, c), "{axis:?}");
            // every ring vertex on the circle, at the cap planes
            let a = normalized(axis);
            for v in &s.vertices[..48] {
                let d = sub(*v, c);
                let h = dot(d, a);
                assert!((h.abs() - 0.4).abs() < 1e-14);
                assert!((norm(sub(d, scale(a, h))) - 0.3).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn automatic_facets_meet_the_sag() {
        let n = auto_facets();
        assert_eq!(n % 4, 0);
        let sag = |n: u32| 1.0 - (std::f64::consts::PI / f64::from(n)).cos();
        assert!(sag(n) <= CYLINDER_SAG && sag(n - 4) > CYLINDER_SAG, "{n}");
        assert_eq!(n, 72);
    }

    #[test]
    fn open_or_flipped_surfaces_are_not_closed() {
        let mut s = TriSurface::cuboid([0.0; 3], [1.0; 3]);
        s.triangles.pop();
        let e = s.check_closed().unwrap_err();
        assert!(e.contains("not closed") && e.contains("1 time(s)"), "{e}");
        let mut s = TriSurface::cuboid([0.0; 3], [1.0; 3]);
        s.triangles[0].swap(0, 1);
        assert!(s.check_closed().is_err());
    }

    #[test]
    fn shell_mesh_triangles_follow_the_quads() {
        let (m, _) = crate::shell::generate_plate([0.0; 3], 2, [1.0, 2.0], None, [2, 3], 0.01);
        let (s, t) = TriSurface::from_shell_mesh(&m);
        assert_eq!((s.triangles.len(), t.len()), (12, 12));
        assert!(t.iter().all(|x| *x == 0.01));
        for k in 0..12 {
            let n = s.area_normal(k);
            assert!(n[2] > 0.0 && n[0] == 0.0 && n[1] == 0.0);
        }
        assert!((s.area() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn world_triangles_turn_and_move_with_the_body() {
        let s = TriSurface::cuboid([-1.0, -0.5, -0.25], [1.0, 0.5, 0.25]);
        let q = quat_exp([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let x = [10.0, 20.0, 30.0];
        let w = s.world_vertices(x, q);
        // corner (1, 0.5, 0.25) of the body goes to x + (-0.5, 1, 0.25)
        let want = [9.5, 21.0, 30.25];
        for k in 0..3 {
            assert!((w[7][k] - want[k]).abs() < 1e-14, "{:?}", w[7]);
        }
        let t = s.world_triangles(x, q);
        assert_eq!(t[3][1], w[s.triangles[3][1] as usize]);
    }
}

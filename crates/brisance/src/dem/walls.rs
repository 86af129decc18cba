//! What a sphere can touch besides other spheres: planes (half-spaces), the faces of a box
//! (the sand box), and triangle meshes (shell facets). Each geometry routine gives the
//! contact's normal (from the sphere centre towards the surface), overlap (negative: the gap)
//! and contact point; the part adds the surface's velocity and effective mass there and
//! calls the one contact law of `contact.rs`.

use super::contact::ContactModel;
use crate::geometry::{add, cross, dot, norm, normalized, scale, sub, Vec3};
use serde::{Deserialize, Serialize};

/// A half-space wall: the solid is behind `point` against `normal`, the spheres in front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    pub point: Vec3,
    /// Unit normal out of the solid.
    pub normal: Vec3,
    /// Rigid translation, m/s (the plane moves with it).
    pub velocity: Vec3,
}

/// The inside of a box: up to six thin rectangular faces (`faces[2 k]`: the face at
/// `min[k]`, `faces[2 k + 1]`: at `max[k]`; false leaves it open, as the top of a sand box).
/// A sphere whose centre projects inside a face meets the face's plane; one beyond the
/// face's edges meets its rim, the nearest point of the rectangle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxWall {
    pub min: Vec3,
    pub max: Vec3,
    pub faces: [bool; 6],
}

/// A triangle mesh, two-sided, of thickness `2 half_thickness` about its nodes (a shell's
/// mid-surface). The nodes move with `v` over a step; contact reactions gather in `impulse`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TriangleMesh {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub tris: Vec<[u32; 3]>,
    /// Per node, 1/kg (0: fixed or rigid); sets the effective mass of the surface at a contact.
    pub inverse_mass: Vec<f64>,
    pub half_thickness: f64,
    /// Impulse of the spheres on each node since the caller last cleared it, N s.
    pub impulse: Vec<Vec3>,
}

impl TriangleMesh {
    /// A rigid, fixed mesh of zero thickness.
    pub fn rigid(x: Vec<Vec3>, tris: Vec<[u32; 3]>) -> TriangleMesh {
        let n = x.len();
        TriangleMesh {
            x,
            v: vec![[0.0; 3]; n],
            tris,
            inverse_mass: vec![0.0; n],
            half_thickness: 0.0,
            impulse: vec![[0.0; 3]; n],
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        let n = self.x.len();
        if self.v.len() != n || self.inverse_mass.len() != n || self.impulse.len() != n {
            return Err("dem mesh: x, v, inverse_mass and impulse need one entry per node".into());
        }
        for (k, t) in self.tris.iter().enumerate() {
            if t.iter().any(|&i| i as usize >= n) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(format!("dem mesh: triangle {k} has bad nodes {t:?}"));
            }
        }
        if self.half_thickness.is_nan() || self.half_thickness < 0.0 {
            return Err("dem mesh: half_thickness must be >= 0".into());
        }
        Ok(())
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    Plane(Plane),
    Box(BoxWall),
    Mesh(TriangleMesh),
}

/// A wall: its shape, the contact law of spheres against it, its elastic constants
/// (infinite Young's modulus: rigid).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub name: String,
    pub shape: WallShape,
    pub contact: ContactModel,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
}

impl Wall {
    /// A rigid wall.
    pub fn rigid(name: &str, shape: WallShape, contact: ContactModel) -> Wall {
        Wall {
            name: name.to_string(),
            shape,
            contact,
            youngs_modulus: f64::INFINITY,
            poisson_ratio: 0.0,
        }
    }

    /// A plane through `point` with `normal` (any length) out of the solid, at rest.
    pub fn plane(name: &str, point: Vec3, normal: Vec3, contact: ContactModel) -> Wall {
        Wall::rigid(
            name,
            WallShape::Plane(Plane {
                point,
                normal: normalized(normal),
                velocity: [0.0; 3],
            }),
            contact,
        )
    }
}

/// Where a sphere meets a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// Unit normal from the sphere centre towards the surface.
    pub normal: Vec3,
    /// Overlap, m (negative: the gap).
    pub overlap: f64,
    pub point: Vec3,
}

/// A sphere (centre `x`, radius `r`) against a plane, if the gap is below `range`.
#[inline]
pub fn sphere_plane(x: Vec3, r: f64, range: f64, p: &Plane) -> Option<Touch> {
    let d = dot(sub(x, p.point), p.normal);
    let overlap = r - d;
    (overlap > -range).then(|| Touch {
        normal: scale(p.normal, -1.0),
        overlap,
        point: sub(x, scale(p.normal, d)),
    })
}

/// A sphere against face `face` (0..6) of a box.
#[inline]
pub fn sphere_box_face(x: Vec3, r: f64, range: f64, b: &BoxWall, face: usize) -> Option<Touch> {
    let a = face / 2;
    let plane = if face & 1 == 0 { b.min[a] } else { b.max[a] };
    let mut q = x;
    q[a] = plane;
    let mut inside = true;
    for k in (0..3).filter(|&k| k != a) {
        if x[k] < b.min[k] || x[k] > b.max[k] {
            inside = false;
            q[k] = x[k].clamp(b.min[k], b.max[k]);
        }
    }
    if inside {
        let d = x[a] - plane;
        let overlap = r - d.abs();
        if overlap <= -range {
            return None;
        }
        let mut n = [0.0; 3];
        n[a] = if d >= 0.0 { -1.0 } else { 1.0 };
        return Some(Touch {
            normal: n,
            overlap,
            point: q,
        });
    }
    let v = sub(q, x);
    let dist = norm(v);
    let overlap = r - dist;
    (overlap > -range && dist > 0.0).then(|| Touch {
        normal: scale(v, 1.0 / dist),
        overlap,
        point: q,
    })
}

/// Which part of a triangle is nearest a point, named by global node ids (an edge's lower
/// id first), so that two triangles sharing it name it alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    Face,
    Edge(u32, u32),
    Vertex(u32),
}

/// The nearest point of triangle `p` (node ids `ids`) to `x`: the point, its barycentric
/// weights on the three nodes, and the feature it lies on. Edges are measured from their
/// lower node id, so that both triangles of a shared edge compute it alike.
pub fn closest_on_triangle(x: Vec3, p: [Vec3; 3], ids: [u32; 3]) -> (Vec3, [f64; 3], Feature) {
    let ab = sub(p[1], p[0]);
    let ac = sub(p[2], p[0]);
    let ap = sub(x, p[0]);
    let (d00, d01, d11) = (dot(ab, ab), dot(ab, ac), dot(ac, ac));
    let (d20, d21) = (dot(ap, ab), dot(ap, ac));
    let den = d00 * d11 - d01 * d01;
    if den > 0.0 {
        let v = (d11 * d20 - d01 * d21) / den;
        let w = (d00 * d21 - d01 * d20) / den;
        let u = 1.0 - v - w;
        if u >= 0.0 && v >= 0.0 && w >= 0.0 {
            let n = normalized(cross(ab, ac));
            let q = sub(x, scale(n, dot(ap, n)));
            return (q, [u, v, w], Feature::Face);
        }
    }
    // outside the face: the nearest of the three edges
    let mut best = (f64::INFINITY, [0.0; 3], [0.0; 3], Feature::Face);
    for (s, e) in [(0usize, 1usize), (1, 2), (2, 0)] {
        let (s, e) = if ids[s] < ids[e] { (s, e) } else { (e, s) };
        let se = sub(p[e], p[s]);
        let l2 = dot(se, se);
        let t = if l2 > 0.0 {
            (dot(sub(x, p[s]), se) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = add(p[s], scale(se, t));
        let d = sub(x, q);
        let d2 = dot(d, d);
        if d2 < best.0 {
            let mut w = [0.0; 3];
            w[s] = 1.0 - t;
            w[e] = t;
            let f = if t <= 0.0 {
                Feature::Vertex(ids[s])
            } else if t >= 1.0 {
                Feature::Vertex(ids[e])
            } else {
                Feature::Edge(ids[s], ids[e])
            };
            best = (d2, q, w, f);
        }
    }
    (best.1, best.2, best.3)
}

/// A sphere against one triangle of a mesh, if the gap is below `range`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    pub triangle: u32,
    pub touch: Touch,
    pub weights: [f64; 3],
    pub feature: Feature,
}

pub fn sphere_triangle(
    x: Vec3,
    r: f64,
    range: f64,
    m: &TriangleMesh,
    triangle: u32,
) -> Option<TriangleHit> {
    let ids = m.tris[triangle as usize];
    let p = ids.map(|i| m.x[i as usize]);
    let (q, weights, feature) = closest_on_triangle(x, p, ids);
    let reach = r + m.half_thickness;
    let (normal, dist) = if feature == Feature::Face {
        // the face's own normal: a flat mesh then gives exactly what a plane gives
        let n = normalized(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        let s = dot(sub(x, p[0]), n);
        (if s >= 0.0 { scale(n, -1.0) } else { n }, s.abs())
    } else {
        let v = sub(q, x);
        let d = norm(v);
        if d == 0.0 {
            return None;
        }
        (scale(v, 1.0 / d), d)
    };
    let overlap = reach - dist;
    (overlap > -range).then_some(TriangleHit {
        triangle,
        touch: Touch {
            normal,
            overlap,
            point: q,
        },
        weights,
        feature,
    })
}

/// Keep one contact per place where a sphere meets a mesh. `hits` are one sphere's hits on
/// one mesh in triangle order; on return `keep[k]` says whether hit `k` stays:
/// - an edge is dropped if a triangle holding both its nodes gives a face contact, and when
///   an earlier triangle already gave the same edge;
/// - a vertex is dropped if a face of a triangle holding it, or an edge through it, is hit,
///   and when an earlier triangle already gave it;
/// - a hit at the same point with the same normal as an earlier kept one (within 1e-9 of the
///   radius, 1e-12 in the normal) is dropped: the face contacts of two coplanar triangles
///   for a centre right above their shared edge.
pub fn filter_mesh_hits(hits: &[TriangleHit], tris: &[[u32; 3]], r: f64, keep: &mut Vec<bool>) {
    keep.clear();
    keep.resize(hits.len(), true);
    let holds = |t: u32, a: u32| tris[t as usize].contains(&a);
    for (k, h) in hits.iter().enumerate() {
        let drop = match h.feature {
            Feature::Face => false,
            Feature::Edge(a, b) => hits.iter().enumerate().any(|(g, o)| {
                g != k
                    && match o.feature {
                        Feature::Face => holds(o.triangle, a) && holds(o.triangle, b),
                        Feature::Edge(c, d) => g < k && (c, d) == (a, b),
                        Feature::Vertex(_) => false,
                    }
            }),
            Feature::Vertex(a) => hits.iter().enumerate().any(|(g, o)| {
                g != k
                    && match o.feature {
                        Feature::Face => holds(o.triangle, a),
                        Feature::Edge(c, d) => c == a || d == a,
                        Feature::Vertex(c) => g < k && c == a,
                    }
            }),
        };
        keep[k] = !drop;
    }
    let tol2 = (1e-9 * r) * (1e-9 * r);
    for k in 0..hits.len() {
        if !keep[k] {
            continue;
        }
        let h = &hits[k].touch;
        let twin = (0..k).any(|g| {
            let o = &hits[g].touch;
            keep[g] && {
                let d = sub(o.point, h.point);
                dot(d, d) <= tol2 && dot(o.normal, h.normal) > 1.0 - 1e-12
            }
        });
        if twin {
            keep[k] = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_feature_of_a_triangle() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let ids = [10, 11, 12];
        let (q, w, f) = closest_on_triangle([0.25, 0.25, 0.5], p, ids);
        assert_eq!(f, Feature::Face);
        assert_eq!(q, [0.25, 0.25, 0.0]);
        assert!((w[0] - 0.5).abs() < 1e-15 && (w[1] - 0.25).abs() < 1e-15);
        let (q, w, f) = closest_on_triangle([0.5, -1.0, 0.3], p, ids);
        assert_eq!(f, Feature::Edge(10, 11));
        assert_eq!(q, [0.5, 0.0, 0.0]);
        assert_eq!(w, [0.5, 0.5, 0.0]);
        let (q, _, f) = closest_on_triangle([2.0, -1.0, 0.0], p, ids);
        assert_eq!((q, f), ([1.0, 0.0, 0.0], Feature::Vertex(11)));
        // the hypotenuse, from the side beyond it
        let (q, w, f) = closest_on_triangle([1.0, 1.0, 0.0], p, ids);
        assert_eq!(f, Feature::Edge(11, 12));
        assert!((q[0] - 0.5).abs() < 1e-15 && (w[1] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn box_face_and_rim() {
        let b = BoxWall {
            min: [0.0; 3],
            max: [1.0, 1.0, 1.0],
            faces: [true; 6],
        };
        let t = sphere_box_face([0.5, 0.5, 0.05], 0.1, 0.0, &b, 4).unwrap();
        assert_eq!(t.normal, [0.0, 0.0, -1.0]);
        assert!((t.overlap - 0.05).abs() < 1e-15);
        assert!(sphere_box_face([0.5, 0.5, 0.5], 0.1, 0.0, &b, 4).is_none());
        // over the top rim of the x = 0 wall
        let t = sphere_box_face([0.03, 0.5, 1.04], 0.1, 0.0, &b, 0).unwrap();
        assert!((t.overlap - 0.05).abs() < 1e-12);
        assert!((t.normal[0] + 0.6).abs() < 1e-12 && (t.normal[2] + 0.8).abs() < 1e-12);
    }
}

//! Mass properties of a rigid body: the solid box and cylinder in closed form, any closed
//! triangle surface as a homogeneous solid by the polyhedral volume integrals, a shell
//! mesh as thin laminas, or values given, and the checks a given inertia must pass.
//!
//! The inertia tensor is the one of mechanics, `I = integral (|r|^2 1 - r r^T) dm` about the
//! centre of mass: its off-diagonal entries are the negative products of inertia
//! (`I_xy = -integral x y dm`), as LS-DYNA's *PART_INERTIA takes them.

use super::math::{mat_add, mat_scale, max_abs, outer, symmetric_eigen, Mat3, IDENTITY};
use super::surface::TriSurface;
use crate::geometry::{add, cross, dot, norm, normalized, scale, sub, Vec3};
use serde::{Deserialize, Serialize};

/// Mass, centre of mass and the inertia tensor about it, in world coordinates at t = 0
/// (which are the axes of the body frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassProperties {
    /// kg
    pub mass: f64,
    /// m
    pub center: Vec3,
    /// kg m^2, about `center`
    pub inertia: Mat3,
}

/// Relative tolerance of the checks on an inertia tensor: its symmetry, and the triangle
/// inequality of its principal moments (which a flat lamina meets with equality).
const INERTIA_TOLERANCE: f64 = 1e-9;

/// The inertia tensor of second moments `s = integral r r^T dm` (about any point):
/// `tr(s) 1 - s`.
fn inertia_of_second_moments(s: &Mat3) -> Mat3 {
    let tr = s[0][0] + s[1][1] + s[2][2];
    mat_add(&mat_scale(&IDENTITY, tr), &mat_scale(s, -1.0))
}

impl MassProperties {
    /// A homogeneous box `min .. max` of `density` (kg/m^3).
    pub fn solid_box(density: f64, min: Vec3, max: Vec3) -> MassProperties {
        let d = sub(max, min);
        let mass = density * d[0] * d[1] * d[2];
        let mut inertia = [[0.0; 3]; 3];
        for (k, row) in inertia.iter_mut().enumerate() {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            row[k] = mass * (d[a] * d[a] + d[b] * d[b]) / 12.0;
        }
        MassProperties {
            mass,
            center: scale(add(min, max), 0.5),
            inertia,
        }
    }

    /// A homogeneous circular cylinder: `m r^2 / 2` about its axis, `m (3 r^2 + l^2) / 12`
    /// about any axis across it through the centre.
    pub fn solid_cylinder(
        density: f64,
        center: Vec3,
        axis: Vec3,
        radius: f64,
        length: f64,
    ) -> MassProperties {
        let a = normalized(axis);
        let mass = density * std::f64::consts::PI * radius * radius * length;
        let along = 0.5 * mass * radius * radius;
        let across = mass * (3.0 * radius * radius + length * length) / 12.0;
        MassProperties {
            mass,
            center,
            inertia: mat_add(
                &mat_scale(&IDENTITY, across),
                &mat_scale(&outer(a, a), along - across),
            ),
        }
    }

    /// The homogeneous solid that a closed surface with outward normals bounds, by the
    /// divergence theorem: the volume integrals of 1, x, y, z, x^2, y^2, z^2, xy, yz, zx
    /// become sums over the triangles of polynomials in their vertices (Mirtich, "Fast and
    /// accurate computation of polyhedral mass properties", J. Graphics Tools 1(2), 1996;
    /// the triangle form of Eberly, "Polyhedral Mass Properties (Revisited)", Geometric
    /// Tools, 2002). Exact for the polyhedron, to round-off: the vertices are taken
    /// relative to the middle of the bounding box so that a body far from the origin
    /// loses no digits to the parallel-axis terms.
    pub fn solid_surface(density: f64, s: &TriSurface) -> Result<MassProperties, String> {
        s.check_closed()?;
        let (lo, hi) = s.bounding_box();
        let origin = scale(add(lo, hi), 0.5);
        let v = polyhedral_integrals(s, origin);
        let volume = v[0];
        let size = norm(sub(hi, lo));
        // (written so that a NaN volume is refused too)
        if volume.is_nan() || volume <= 1e-12 * size * size * size {
            let why = if volume < 0.0 {
                "its normals point inward (reverse the node order of every element)"
            } else {
                "it encloses no volume"
            };
            return Err(format!(
                "the closed surface bounds a volume of {volume:e} m^3: {why}"
            ));
        }
        let c = [v[1] / volume, v[2] / volume, v[3] / volume];
        // second moments about the centre of mass, per unit density
        let s_c = [
            [
                v[4] - volume * c[0] * c[0],
                v[7] - volume * c[0] * c[1],
                v[9] - volume * c[0] * c[2],
            ],
            [
                v[7] - volume * c[0] * c[1],
                v[5] - volume * c[1] * c[1],
                v[8] - volume * c[1] * c[2],
            ],
            [
                v[9] - volume * c[0] * c[2],
                v[8] - volume * c[1] * c[2],
                v[6] - volume * c[2] * c[2],
            ],
        ];
        Ok(MassProperties {
            mass: density * volume,
            center: add(origin, c),
            inertia: mat_scale(&inertia_of_second_moments(&s_c), density),
        })
    }

    /// A shell of `density` and, per triangle, `thickness`: each triangle a flat lamina of
    /// mass `density t A` with the second moments of a uniform triangle,
    /// `A / 12 (sum_k p_k p_k^T + 9 c c^T)` over its vertices `p_k` and centroid `c` (from
    /// the integrals of products of barycentric coordinates, `A/6` and `A/12`), plus the
    /// spread through the thickness, `m t^2 / 12` along its normal. A flat plate is then
    /// exact; a curved shell is exact to the facets and to `t / R`. Open or closed
    /// surfaces alike; no check of orientation (a lamina has no inside).
    pub fn thin_shell(
        density: f64,
        s: &TriSurface,
        thickness: &[f64],
    ) -> Result<MassProperties, String> {
        let (lo, hi) = s.bounding_box();
        let origin = scale(add(lo, hi), 0.5);
        let (mut mass, mut first, mut second) = (0.0, [0.0; 3], [[0.0; 3]; 3]);
        for (k, t) in thickness.iter().enumerate().take(s.triangles.len()) {
            let p = s.corners(k).map(|x| sub(x, origin));
            let an = scale(cross(sub(p[1], p[0]), sub(p[2], p[0])), 0.5);
            let area = norm(an);
            if area == 0.0 {
                continue;
            }
            let m = density * t * area;
            let c = scale(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
            let mut sk = mat_scale(&outer(c, c), 9.0);
            for pk in p {
                sk = mat_add(&sk, &outer(pk, pk));
            }
            let n = scale(an, 1.0 / area);
            let through = mat_scale(&outer(n, n), m * t * t / 12.0);
            second = mat_add(&second, &mat_add(&mat_scale(&sk, m / 12.0), &through));
            first = add(first, scale(c, m));
            mass += m;
        }
        if mass.is_nan() || mass <= 0.0 {
            return Err(format!(
                "the shell has a mass of {mass:e} kg: its elements have no area"
            ));
        }
        let c = scale(first, 1.0 / mass);
        let s_c = mat_add(&second, &mat_scale(&outer(c, c), -mass));
        Ok(MassProperties {
            mass,
            center: add(origin, c),
            inertia: inertia_of_second_moments(&s_c),
        })
    }

    /// The same body with its density scaled to give `mass`: the centre stays, the inertia
    /// scales with the mass.
    pub fn scaled_to(&self, mass: f64) -> MassProperties {
        MassProperties {
            mass,
            center: self.center,
            inertia: mat_scale(&self.inertia, mass / self.mass),
        }
    }

    /// The body with point masses `(mass, position)` added (the shell nodes it holds, as
    /// LS-DYNA adds a part's extra nodes to it): the centre of mass moves to the combined
    /// one, and each inertia moves there by the parallel-axis rule.
    pub fn with_point_masses(&self, points: &[(f64, Vec3)]) -> MassProperties {
        let mass = points.iter().fold(self.mass, |a, p| a + p.0);
        let center = scale(
            points
                .iter()
                .fold(scale(self.center, self.mass), |a, &(m, x)| {
                    add(a, scale(x, m))
                }),
            1.0 / mass,
        );
        // the inertia about a point at offset r from the centre of a mass m: m (|r|^2 1 - r r^T)
        let shifted = |m: f64, r: Vec3| {
            mat_add(
                &mat_scale(&IDENTITY, m * dot(r, r)),
                &mat_scale(&outer(r, r), -m),
            )
        };
        let mut inertia = mat_add(&self.inertia, &shifted(self.mass, sub(self.center, center)));
        for &(m, x) in points {
            inertia = mat_add(&inertia, &shifted(m, sub(x, center)));
        }
        MassProperties {
            mass,
            center,
            inertia,
        }
    }

    /// The principal moments (ascending) and axes (columns).
    pub fn principal(&self) -> (Vec3, Mat3) {
        symmetric_eigen(&self.inertia)
    }

    /// Whether these are the mass properties of a body: a positive finite mass, a finite
    /// centre and a physical inertia tensor ([`check_inertia`]).
    pub fn check(&self) -> Result<(), String> {
        if !(self.mass > 0.0 && self.mass.is_finite()) {
            return Err(format!("the mass {} kg must be > 0 and finite", self.mass));
        }
        if !self.center.iter().all(|x| x.is_finite()) {
            return Err(format!(
                "the centre of mass {:?} must be finite",
                self.center
            ));
        }
        check_inertia(&self.inertia)
    }
}

/// Whether `m` is the inertia tensor of a body (kg m^2): finite, symmetric (to a relative
/// 1e-9), positive definite, and with principal moments that meet the triangle inequality
/// `I_1 + I_2 >= I_3` (to a relative 1e-9), since `I_1 + I_2 - I_3 = 2 integral r_3^2 dm`
/// along the third principal axis; a tensor that fails it belongs to no mass distribution.
pub fn check_inertia(m: &Mat3) -> Result<(), String> {
    if !m.iter().flatten().all(|x| x.is_finite()) {
        return Err(format!("the inertia tensor {m:?} must be finite"));
    }
    let scale_m = max_abs(m);
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        if (m[i][j] - m[j][i]).abs() > INERTIA_TOLERANCE * scale_m {
            return Err(format!(
                "the inertia tensor must be symmetric: entry [{i}][{j}] = {} but [{j}][{i}] = {}",
                m[i][j], m[j][i]
            ));
        }
    }
    let (vals, _) = symmetric_eigen(m);
    if vals[0] <= INERTIA_TOLERANCE * scale_m {
        return Err(format!(
            "the inertia tensor must be positive definite: its principal moments are {vals:?} kg m^2"
        ));
    }
    if vals[0] + vals[1] < vals[2] * (1.0 - INERTIA_TOLERANCE) {
        return Err(format!(
            "the principal moments {vals:?} kg m^2 break the triangle inequality: the largest, \
             {}, exceeds the sum of the other two, {} (no mass distribution has them)",
            vals[2],
            vals[0] + vals[1]
        ));
    }
    Ok(())
}

/// The volume integrals of 1, x, y, z, x^2, y^2, z^2, xy, yz, zx (in that order) over the
/// solid a closed outward surface bounds, with coordinates relative to `origin`. Per
/// triangle `(p0, p1, p2)` with `d = (p1 - p0) x (p2 - p0)`, the integrand of each face
/// integral of the divergence theorem is a polynomial whose integral over the triangle is
/// a symmetric sum over its vertices (Eberly 2002, "Subexpressions"): `f1` the sum, `f2`
/// the sum of the degree-2 monomials, `f3` of degree 3, and `g_i` the derivatives of
/// `f3` by the i-th vertex, for the mixed products.
fn polyhedral_integrals(s: &TriSurface, origin: Vec3) -> [f64; 10] {
    let sub_expr = |w0: f64, w1: f64, w2: f64| {
        let t0 = w0 + w1;
        let f1 = t0 + w2;
        let t1 = w0 * w0;
        let t2 = t1 + w1 * t0;
        let f2 = t2 + w2 * f1;
        let f3 = w0 * t1 + w1 * t2 + w2 * f2;
        let g = [
            f2 + w0 * (f1 + w0),
            f2 + w1 * (f1 + w1),
            f2 + w2 * (f1 + w2),
        ];
        (f1, f2, f3, g)
    };
    let mut v = [0.0; 10];
    for k in 0..s.triangles.len() {
        let p = s.corners(k).map(|x| sub(x, origin));
        let d = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let (fx, fy, fz) = (
            sub_expr(p[0][0], p[1][0], p[2][0]),
            sub_expr(p[0][1], p[1][1], p[2][1]),
            sub_expr(p[0][2], p[1][2], p[2][2]),
        );
        v[0] += d[0] * fx.0;
        v[1] += d[0] * fx.1;
        v[2] += d[1] * fy.1;
        v[3] += d[2] * fz.1;
        v[4] += d[0] * fx.2;
        v[5] += d[1] * fy.2;
        v[6] += d[2] * fz.2;
        // xy through the x-face integral, yz through y, zx through z
        v[7] += d[0] * dot([p[0][1], p[1][1], p[2][1]], fx.3);
        v[8] += d[1] * dot([p[0][2], p[1][2], p[2][2]], fy.3);
        v[9] += d[2] * dot([p[0][0], p[1][0], p[2][0]], fz.3);
    }
    let mult = [
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 24.0,
        1.0 / 24.0,
        1.0 / 60.0,
        1.0 / 60.0,
        1.0 / 60.0,
        1.0 / 120.0,
        1.0 / 120.0,
        1.0 / 120.0,
    ];
    for (x, m) in v.iter_mut().zip(mult) {
        *x *= m;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::super::math::{quat_normalized, quat_to_mat, rotate_tensor};
    use super::*;
    use crate::shell::generate_plate;

    /// Relative difference of two tensors, against the larger's largest entry.
    fn rel(a: &Mat3, b: &Mat3) -> f64 {
        let d = mat_add(a, &mat_scale(b, -1.0));
        max_abs(&d) / max_abs(a).max(max_abs(b))
    }

    #[test]
    fn a_triangulated_box_integrates_exactly() {
        let (min, max) = ([3.0, -2.0, 5.0], [3.4, -1.0, 5.05]);
        let want = MassProperties::solid_box(7850.0, min, max);
        let got = MassProperties::solid_surface(7850.0, &TriSurface::cuboid(min, max)).unwrap();
        assert!((got.mass / want.mass - 1.0).abs() < 1e-13, "{got:?}");
        for k in 0..3 {
            assert!((got.center[k] - want.center[k]).abs() < 1e-14);
        }
        assert!(rel(&got.inertia, &want.inertia) < 1e-12, "{got:?} {want:?}");
        want.check().unwrap();
    }

    #[test]
    fn a_turned_box_has_the_turned_tensor_with_its_products_of_inertia() {
        let r = quat_to_mat(quat_normalized([0.8, 0.3, -0.2, 0.5]));
        let (min, max) = ([-0.3, -0.1, -0.05], [0.3, 0.1, 0.05]);
        let mut s = TriSurface::cuboid(min, max);
        let shift = [1.0, 2.0, 3.0];
        for v in &mut s.vertices {
            *v = add(super::super::math::mat_vec(&r, *v), shift);
        }
        let got = MassProperties::solid_surface(1000.0, &s).unwrap();
        let want = rotate_tensor(&r, &MassProperties::solid_box(1000.0, min, max).inertia);
        assert!(rel(&got.inertia, &want) < 1e-12);
        assert!(max_abs(&want) > 0.0 && want[0][1].abs() > 1e-3 * max_abs(&want));
        assert!(norm(sub(got.center, shift)) < 1e-14);
    }

    /// The faceted cylinder is the prism on the inscribed regular n-gon: its volume is
    /// `n/2 r^2 sin(theta) l` (theta = 2 pi / n), its axial moment `m r^2 (2 + cos theta)
    /// / 6` (the fan triangles from the centre) and its transverse moment half that plus
    /// `m l^2 / 12` (a regular polygon's in-plane second moments are isotropic). Against
    /// the circle these are short by `1 - sin(theta)/theta < theta^2/6` in volume and by
    /// `1 - sin(theta)/theta (2 + cos theta)/3 < theta^2/3` in the axial moment.
    #[test]
    fn a_faceted_cylinder_is_its_prism_and_near_the_circle_by_its_facet_count() {
        let (rho, r, l) = (2700.0, 0.25, 0.6);
        let axis = [1.0, -2.0, 0.5];
        let c = [0.1, 0.2, 0.3];
        for n in [16u32, 72, 256] {
            let th = 2.0 * std::f64::consts::PI / f64::from(n);
            let s = TriSurface::cylinder(c, axis, r, l, n);
            let got = MassProperties::solid_surface(rho, &s).unwrap();
            let m = rho * 0.5 * f64::from(n) * r * r * th.sin() * l;
            let along = m * r * r * (2.0 + th.cos()) / 6.0;
            let across = 0.5 * along + m * l * l / 12.0;
            let a = normalized(axis);
            let prism = mat_add(
                &mat_scale(&IDENTITY, across),
                &mat_scale(&outer(a, a), along - across),
            );
            assert!((got.mass / m - 1.0).abs() < 1e-12, "{n}");
            assert!(rel(&got.inertia, &prism) < 1e-12, "{n}");
            assert!(norm(sub(got.center, c)) < 1e-14);
            let exact = MassProperties::solid_cylinder(rho, c, axis, r, l);
            let dm = 1.0 - got.mass / exact.mass;
            let bound_m = th * th / 6.0;
            assert!(dm > 0.0 && dm < bound_m && dm > 0.9 * bound_m, "{n}: {dm}");
            let ax = |t: &Mat3| dot(a, super::super::math::mat_vec(t, a));
            let da = 1.0 - ax(&got.inertia) / ax(&exact.inertia);
            let bound_a = th * th / 3.0;
            assert!(da > 0.0 && da < bound_a && da > 0.9 * bound_a, "{n}: {da}");
        }
    }

    #[test]
    fn a_flat_square_plate_as_a_shell_is_the_thin_box() {
        // 0.5 m x 0.5 m, 10 mm, steel: m (a^2 + t^2) / 12 in the plane, m 2 a^2 / 12 across
        let (a, t, rho) = (0.5, 0.01, 7850.0);
        let (mesh, _) = generate_plate([1.0, -1.0, 2.0], 2, [a, a], None, [7, 5], t);
        let (s, th) = TriSurface::from_shell_mesh(&mesh);
        let got = MassProperties::thin_shell(rho, &s, &th).unwrap();
        let want = MassProperties::solid_box(
            rho,
            [1.0 - a / 2.0, -1.0 - a / 2.0, 2.0 - t / 2.0],
            [1.0 + a / 2.0, -1.0 + a / 2.0, 2.0 + t / 2.0],
        );
        assert!((got.mass / want.mass - 1.0).abs() < 1e-13);
        assert!(rel(&got.inertia, &want.inertia) < 1e-12, "{got:?} {want:?}");
        for k in 0..3 {
            assert!((got.center[k] - want.center[k]).abs() < 1e-14);
        }
        got.check().unwrap();
    }

    #[test]
    fn a_tilted_plate_as_a_shell_has_the_turned_tensor() {
        let (mesh, _) = generate_plate([0.0; 3], 2, [0.6, 0.2], None, [6, 2], 0.004);
        let r = quat_to_mat(quat_normalized([0.9, -0.2, 0.35, 0.1]));
        let flat = {
            let (s, th) = TriSurface::from_shell_mesh(&mesh);
            MassProperties::thin_shell(2700.0, &s, &th).unwrap()
        };
        let mut turned = mesh.clone();
        for v in &mut turned.nodes {
            *v = super::super::math::mat_vec(&r, *v);
        }
        let (s, th) = TriSurface::from_shell_mesh(&turned);
        let got = MassProperties::thin_shell(2700.0, &s, &th).unwrap();
        assert!(rel(&got.inertia, &rotate_tensor(&r, &flat.inertia)) < 1e-12);
        assert!((got.mass / flat.mass - 1.0).abs() < 1e-14);
    }

    #[test]
    fn solids_need_a_closed_outward_surface() {
        let mut s = TriSurface::cuboid([0.0; 3], [1.0; 3]);
        for t in &mut s.triangles {
            t.swap(1, 2);
        }
        let e = MassProperties::solid_surface(1.0, &s).unwrap_err();
        assert!(e.contains("point inward"), "{e}");
        s.triangles.truncate(10);
        let e = MassProperties::solid_surface(1.0, &s).unwrap_err();
        assert!(e.contains("not closed"), "{e}");
    }

    #[test]
    fn given_tensors_are_checked() {
        let ok = [[2.0, -0.1, 0.0], [-0.1, 3.0, 0.2], [0.0, 0.2, 4.0]];
        check_inertia(&ok).unwrap();
        let mut asym = ok;
        asym[0][1] = 0.1;
        assert!(check_inertia(&asym).unwrap_err().contains("symmetric"));
        let indefinite = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 2.0]];
        assert!(check_inertia(&indefinite)
            .unwrap_err()
            .contains("positive definite"));
        let unphysical = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.5]];
        assert!(check_inertia(&unphysical)
            .unwrap_err()
            .contains("triangle inequality"));
        let scaled = MassProperties::solid_box(1.0, [0.0; 3], [1.0, 2.0, 3.0]).scaled_to(12.0);
        assert_eq!(scaled.mass, 12.0);
        assert!((scaled.inertia[2][2] - 12.0 * 5.0 / 12.0).abs() < 1e-14);
    }
}

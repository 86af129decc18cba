//! The 4-node Belytschko-Lin-Tsay shell: one in-plane quadrature point, corotational frame,
//! velocity strains from nodal velocities and angular velocities, Mindlin transverse shear,
//! and Belytschko-Tsay-type hourglass resistance in stiffness form.
//!
//! Sign convention (right-hand rule throughout): in the local frame (x, y in the element
//! plane, z along the normal) a nodal angular velocity (tx, ty, tz) moves a point at height z
//! with (z ty, -z tx, 0), so
//!   d_xx = d_xx^m + z k_xx, k_xx = sum B1a ty_a,
//!   d_yy = d_yy^m + z k_yy, k_yy = -sum B2a tx_a,
//!   g_xy = g_xy^m + z k_xy, k_xy = sum (B2a ty_a - B1a tx_a),
//!   g_xz = sum B1a vz_a + 1/4 sum ty_a,  g_yz = sum B2a vz_a - 1/4 sum tx_a.
//! The nodal forces are the exact work conjugates of these rates.

use super::material::{Material, PointState};
use crate::geometry::{add, dot, norm, scale, sub, Vec3};
use serde::{Deserialize, Serialize};

/// Transverse shear correction factor.
pub const SHEAR_FACTOR: f64 = 5.0 / 6.0;
/// Hourglass base vector.
const HG: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Per-element state (besides the integration points).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ElementState {
    pub nodes: [u32; 4],
    /// Reference in-plane coordinates of the nodes (provisional frame, about the centroid).
    pub xref: [[f64; 2]; 4],
    /// Reference shape-function gradients at the centre, `[d/dx, d/dy][node]`.
    pub bref: [[f64; 4]; 2],
    /// Current thickness.
    pub thickness: f64,
    /// Element mass (constant).
    pub mass: f64,
    /// Transverse shear resultants (Q_x, Q_y), N/m, corotational frame.
    pub shear: [f64; 2],
    /// Hourglass resultants: membrane x, y (N), out-of-plane (N), rotational x, y (N m).
    pub hourglass: [f64; 5],
    /// Accumulated stress work (elastic + plastic), J.
    pub internal_energy: f64,
    /// Accumulated plastic work, J.
    pub plastic_work: f64,
    /// Accumulated hourglass work, J.
    pub hourglass_energy: f64,
}

/// Corotational geometry of an element in some configuration.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    /// Local basis: `e[0]`, `e[1]` in the plane, `e[2]` the normal.
    pub e: [Vec3; 3],
    /// Local in-plane nodal coordinates about the centroid.
    pub xl: [[f64; 2]; 4],
    /// Out-of-plane nodal offsets (warping; ignored by the formulation).
    pub zl: [f64; 4],
    pub area: f64,
    /// Shape-function gradients at the centre.
    pub b: [[f64; 4]; 2],
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Area and centre gradients of a planar quad from local in-plane coordinates.
pub fn area_and_b(xl: &[[f64; 2]; 4]) -> (f64, [[f64; 4]; 2]) {
    let [x, y] = [
        [xl[0][0], xl[1][0], xl[2][0], xl[3][0]],
        [xl[0][1], xl[1][1], xl[2][1], xl[3][1]],
    ];
    let a = 0.5 * ((x[2] - x[0]) * (y[3] - y[1]) - (x[3] - x[1]) * (y[2] - y[0]));
    let f = 0.5 / a;
    let b = [
        [
            f * (y[1] - y[3]),
            f * (y[2] - y[0]),
            f * (y[3] - y[1]),
            f * (y[0] - y[2]),
        ],
        [
            f * (x[3] - x[1]),
            f * (x[0] - x[2]),
            f * (x[1] - x[3]),
            f * (x[2] - x[0]),
        ],
    ];
    (a, b)
}

/// Provisional frame: normal from the diagonals, e1 along side 1-2 projected on the plane.
/// Returns (e, centroid, local coordinates, out-of-plane offsets).
fn provisional(x: &[Vec3; 4]) -> ([Vec3; 3], Vec3, [[f64; 2]; 4], [f64; 4]) {
    let c = scale(add(add(x[0], x[1]), add(x[2], x[3])), 0.25);
    let n = cross(sub(x[2], x[0]), sub(x[3], x[1]));
    let e3 = scale(n, 1.0 / norm(n));
    let r21 = sub(x[1], x[0]);
    let t = sub(r21, scale(e3, dot(r21, e3)));
    let e1 = scale(t, 1.0 / norm(t));
    let e2 = cross(e3, e1);
    let mut xl = [[0.0; 2]; 4];
    let mut zl = [0.0; 4];
    for a in 0..4 {
        let d = sub(x[a], c);
        xl[a] = [dot(d, e1), dot(d, e2)];
        zl[a] = dot(d, e3);
    }
    ([e1, e2, e3], c, xl, zl)
}

/// Reference data of an element: local coordinates and centre gradients, with the area.
pub fn reference(x: &[Vec3; 4]) -> ([[f64; 2]; 4], [[f64; 4]; 2], f64) {
    let (_, _, xl, _) = provisional(x);
    let (a, b) = area_and_b(&xl);
    (xl, b, a)
}

/// Shape checks of an element in its reference configuration.
pub fn check_quality(x: &[Vec3; 4]) -> Result<(), String> {
    let n = cross(sub(x[2], x[0]), sub(x[3], x[1]));
    if norm(n).is_nan() || norm(n) <= 0.0 || !n.iter().all(|v| v.is_finite()) {
        return Err("zero area (coincident nodes or collinear diagonals)".into());
    }
    let (_, _, xl, zl) = provisional(x);
    let (a, _) = area_and_b(&xl);
    let mut sides = [0.0; 4];
    for k in 0..4 {
        let p = xl[(k + 3) % 4];
        let q = xl[k];
        let r = xl[(k + 1) % 4];
        let j = (r[0] - q[0]) * (p[1] - q[1]) - (r[1] - q[1]) * (p[0] - q[0]);
        if j.is_nan() || j <= 1e-10 * a.abs() {
            return Err(format!(
                "zero or negative area at corner {} (node order twisted or element not convex)",
                k + 1
            ));
        }
        sides[k] = ((r[0] - q[0]).powi(2) + (r[1] - q[1]).powi(2)).sqrt();
    }
    let smax = sides.iter().cloned().fold(0.0, f64::max);
    let smin = sides.iter().cloned().fold(f64::INFINITY, f64::min);
    if smax > 50.0 * smin {
        return Err(format!(
            "aspect ratio {:.1} exceeds 50 (longest side / shortest side)",
            smax / smin
        ));
    }
    // Warp: angle between the normals of the triangles (1,2,3) and (1,3,4).
    let n1 = cross(sub(x[1], x[0]), sub(x[2], x[0]));
    let n2 = cross(sub(x[2], x[0]), sub(x[3], x[0]));
    let cw = dot(n1, n2) / (norm(n1) * norm(n2));
    let warp = cw.clamp(-1.0, 1.0).acos().to_degrees();
    if warp > 20.0 || zl.iter().any(|z| !z.is_finite()) {
        return Err(format!("warped by {warp:.1} degrees (limit 20)"));
    }
    Ok(())
}

/// Corotational geometry. The normal comes from the diagonals; the in-plane orientation is the
/// polar rotation of the in-plane deformation gradient at the centre relative to the
/// reference, so the frame follows the material's mean rotation whatever the node numbering
/// (stress rate of Green-Naghdi type).
pub fn geometry(x: &[Vec3; 4], bref: &[[f64; 4]; 2]) -> Geometry {
    let (ep, _, p, zl) = provisional(x);
    let mut f = [[0.0; 2]; 2];
    for a in 0..4 {
        for i in 0..2 {
            for j in 0..2 {
                f[i][j] += p[a][i] * bref[j][a];
            }
        }
    }
    let s = f[1][0] - f[0][1];
    let c = f[0][0] + f[1][1];
    let r = (s * s + c * c).sqrt();
    let (cs, sn) = (c / r, s / r);
    let e1 = add(scale(ep[0], cs), scale(ep[1], sn));
    let e2 = add(scale(ep[0], -sn), scale(ep[1], cs));
    let mut xl = [[0.0; 2]; 4];
    for a in 0..4 {
        xl[a] = [cs * p[a][0] + sn * p[a][1], -sn * p[a][0] + cs * p[a][1]];
    }
    let (area, b) = area_and_b(&xl);
    Geometry {
        e: [e1, e2, ep[2]],
        xl,
        zl,
        area,
        b,
    }
}

fn to_local(g: &Geometry, v: Vec3) -> Vec3 {
    [dot(g.e[0], v), dot(g.e[1], v), dot(g.e[2], v)]
}

/// Flanagan-Belytschko hourglass shape vector gamma_a = h_a - (h.x) B1a - (h.y) B2a.
fn gamma(g: &Geometry) -> [f64; 4] {
    let hx: f64 = (0..4).map(|a| HG[a] * g.xl[a][0]).sum();
    let hy: f64 = (0..4).map(|a| HG[a] * g.xl[a][1]).sum();
    let mut out = [0.0; 4];
    for a in 0..4 {
        out[a] = HG[a] - hx * g.b[0][a] - hy * g.b[1][a];
    }
    out
}

/// Gauss-Legendre points and weights on [-1, 1] (Newton on the Legendre polynomial).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut z = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 1 { x } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        z[n - 1 - i] = x;
        w[n - 1 - i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    if n % 2 == 1 {
        z[n / 2] = 0.0;
    }
    (z, w)
}

/// Everything the element kernels need besides the element itself.
pub struct Context<'a> {
    pub material: &'a Material,
    /// Gauss points and weights through the thickness, on [-1, 1].
    pub zeta: &'a [f64],
    pub weight: &'a [f64],
    pub hourglass: f64,
}

/// Internal nodal forces and moments (global frame) from the stored stress state, in the
/// configuration `x`: per node [fx, fy, fz, mx, my, mz].
pub fn internal_force(
    ctx: &Context,
    st: &ElementState,
    ips: &[PointState],
    x: &[Vec3; 4],
) -> [[f64; 6]; 4] {
    let g = geometry(x, &st.bref);
    let h = st.thickness;
    let mut n = [0.0; 3];
    let mut m = [0.0; 3];
    for (k, p) in ips.iter().enumerate() {
        let wn = 0.5 * h * ctx.weight[k];
        let wm = wn * 0.5 * h * ctx.zeta[k];
        for i in 0..3 {
            n[i] += wn * p.stress[i];
            m[i] += wm * p.stress[i];
        }
    }
    let q = st.shear;
    let hg = st.hourglass;
    let gm = gamma(&g);
    let a = g.area;
    let mut out = [[0.0; 6]; 4];
    for k in 0..4 {
        let (b1, b2) = (g.b[0][k], g.b[1][k]);
        let fl = [
            a * (b1 * n[0] + b2 * n[2]) + gm[k] * hg[0],
            a * (b2 * n[1] + b1 * n[2]) + gm[k] * hg[1],
            a * (b1 * q[0] + b2 * q[1]) + gm[k] * hg[2],
        ];
        let ml = [
            a * (-b2 * m[1] - b1 * m[2] - 0.25 * q[1]) + gm[k] * hg[3],
            a * (b1 * m[0] + b2 * m[2] + 0.25 * q[0]) + gm[k] * hg[4],
        ];
        for i in 0..3 {
            out[k][i] = fl[0] * g.e[0][i] + fl[1] * g.e[1][i] + fl[2] * g.e[2][i];
            out[k][3 + i] = ml[0] * g.e[0][i] + ml[1] * g.e[1][i];
        }
    }
    out
}

/// Stress update over a step: velocities `v` and angular velocities `w` (at the half step)
/// act for `dt` on the midpoint configuration `x`. Updates the integration points, transverse
/// shear, hourglass resultants, thickness and the energy accumulators.
pub fn update_stress(
    ctx: &Context,
    st: &mut ElementState,
    ips: &mut [PointState],
    x: &[Vec3; 4],
    v: &[Vec3; 4],
    w: &[Vec3; 4],
    dt: f64,
) {
    let g = geometry(x, &st.bref);
    let mut vl = [[0.0; 3]; 4];
    let mut tl = [[0.0; 3]; 4];
    for a in 0..4 {
        vl[a] = to_local(&g, v[a]);
        tl[a] = to_local(&g, w[a]);
    }
    let (b1, b2) = (&g.b[0], &g.b[1]);
    let mut em = [0.0; 3];
    let mut kap = [0.0; 3];
    let mut gs = [0.0; 2];
    for a in 0..4 {
        em[0] += b1[a] * vl[a][0];
        em[1] += b2[a] * vl[a][1];
        em[2] += b2[a] * vl[a][0] + b1[a] * vl[a][1];
        kap[0] += b1[a] * tl[a][1];
        kap[1] -= b2[a] * tl[a][0];
        kap[2] += b2[a] * tl[a][1] - b1[a] * tl[a][0];
        gs[0] += b1[a] * vl[a][2] + 0.25 * tl[a][1];
        gs[1] += b2[a] * vl[a][2] - 0.25 * tl[a][0];
    }
    for i in 0..3 {
        em[i] *= dt;
        kap[i] *= dt;
    }
    gs[0] *= dt;
    gs[1] *= dt;
    let h = st.thickness;
    let a = g.area;
    let mat = ctx.material;
    // Integration points.
    let mut work = 0.0;
    let mut wp = 0.0;
    let mut dzz = 0.0;
    for (k, p) in ips.iter_mut().enumerate() {
        let z = 0.5 * h * ctx.zeta[k];
        let de = [em[0] + z * kap[0], em[1] + z * kap[1], em[2] + z * kap[2]];
        let s0 = p.stress;
        let r = mat.update(p, de, dt);
        let wk = 0.5 * ctx.weight[k];
        let s1 = p.stress;
        work += wk
            * 0.5
            * ((s0[0] + s1[0]) * de[0] + (s0[1] + s1[1]) * de[1] + (s0[2] + s1[2]) * de[2]);
        wp += wk * r.plastic_work;
        dzz += wk * r.deps_zz;
    }
    let vol = a * h;
    // Transverse shear, elastic.
    let kg = SHEAR_FACTOR * mat.shear_modulus() * h;
    let q0 = st.shear;
    st.shear = [q0[0] + kg * gs[0], q0[1] + kg * gs[1]];
    let wshear = a * 0.5 * ((q0[0] + st.shear[0]) * gs[0] + (q0[1] + st.shear[1]) * gs[1]);
    st.internal_energy += vol * work + wshear;
    st.plastic_work += vol * wp;
    // Hourglass, stiffness form.
    if ctx.hourglass > 0.0 {
        let gm = gamma(&g);
        let nu = mat.poisson_ratio();
        let ep = mat.youngs_modulus() / (1.0 - nu * nu);
        let bb: f64 = (0..4).map(|k| b1[k] * b1[k] + b2[k] * b2[k]).sum();
        let km = ctx.hourglass * ep * h * a * bb / 8.0;
        let kt = ctx.hourglass * ep * h * h * h * a * bb / 192.0;
        let kw = kt * bb;
        let mut qd = [0.0; 5];
        for k in 0..4 {
            qd[0] += gm[k] * vl[k][0];
            qd[1] += gm[k] * vl[k][1];
            qd[2] += gm[k] * vl[k][2];
            qd[3] += gm[k] * tl[k][0];
            qd[4] += gm[k] * tl[k][1];
        }
        let kk = [km, km, kw, kt, kt];
        let mut e = 0.0;
        for i in 0..5 {
            let old = st.hourglass[i];
            st.hourglass[i] = old + kk[i] * qd[i] * dt;
            e += 0.5 * (old + st.hourglass[i]) * qd[i] * dt;
        }
        st.hourglass_energy += e;
    }
    st.thickness = h * (1.0 + dzz);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_rules() {
        for n in 1..=8 {
            let (z, w) = gauss_legendre(n);
            // Exact for polynomials of degree 2n - 1.
            for p in 0..2 * n {
                let s: f64 = z.iter().zip(&w).map(|(z, w)| w * z.powi(p as i32)).sum();
                let exact = if p % 2 == 1 {
                    0.0
                } else {
                    2.0 / (p as f64 + 1.0)
                };
                assert!((s - exact).abs() < 1e-13, "n={n} p={p}: {s} vs {exact}");
            }
        }
    }

    /// The centre gradients reproduce linear fields on a distorted quad (1e-14: rounding).
    #[test]
    fn b_reproduces_linear_fields() {
        let xl = [[-0.4, -0.6], [0.7, -0.3], [0.5, 0.8], [-0.6, 0.4]];
        let (a, b) = area_and_b(&xl);
        assert!(a > 0.0);
        for (i, bi) in b.iter().enumerate() {
            for j in 0..2 {
                let s: f64 = bi.iter().zip(&xl).map(|(b, x)| b * x[j]).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
            assert!(bi.iter().sum::<f64>().abs() < 1e-14);
        }
    }

    #[test]
    fn quality_refuses_bad_shapes() {
        let sq = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        assert!(check_quality(&sq).is_ok());
        let twisted = [sq[0], sq[2], sq[1], sq[3]];
        assert!(check_quality(&twisted).is_err());
        let flat = [sq[0], sq[1], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        assert!(check_quality(&flat).is_err());
        let warped = [sq[0], sq[1], [1.0, 1.0, 0.8], sq[3]];
        assert!(check_quality(&warped).unwrap_err().contains("warped"));
        let long = [sq[0], [100.0, 0.0, 0.0], [100.0, 1.0, 0.0], sq[3]];
        assert!(check_quality(&long).unwrap_err().contains("aspect"));
    }
}

//! Small dense algebra for rigid bodies: 3 x 3 matrices (row-major), unit quaternions
//! (w, x, y, z) as rotations, the symmetric eigenproblem and the reduced solves of the
//! locked degrees of freedom.

use crate::geometry::{add, cross, dot, scale, Vec3};

pub type Mat3 = [[f64; 3]; 3];
/// A quaternion `[w, x, y, z]`; a rotation when of unit length.
pub type Quat = [f64; 4];

pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

pub fn mat_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

pub fn transpose(m: &Mat3) -> Mat3 {
    let mut t = [[0.0; 3]; 3];
    for (i, row) in m.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            t[j][i] = *x;
        }
    }
    t
}

pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// `r m r^T`: a tensor of the body frame in the world frame, for the rotation matrix `r`.
pub fn rotate_tensor(r: &Mat3, m: &Mat3) -> Mat3 {
    mat_mul(&mat_mul(r, m), &transpose(r))
}

/// The outer product `a b^T`.
pub fn outer(a: Vec3, b: Vec3) -> Mat3 {
    [scale(b, a[0]), scale(b, a[1]), scale(b, a[2])]
}

pub fn mat_add(a: &Mat3, b: &Mat3) -> Mat3 {
    [add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2])]
}

pub fn mat_scale(a: &Mat3, s: f64) -> Mat3 {
    [scale(a[0], s), scale(a[1], s), scale(a[2], s)]
}

/// The largest absolute entry (the scale of a tensor, for relative tolerances).
pub fn max_abs(m: &Mat3) -> f64 {
    m.iter().flatten().fold(0.0, |a, x| a.max(x.abs()))
}

/// The Hamilton product `a b` (rotation `b`, then `a`).
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

pub fn quat_normalized(q: Quat) -> Quat {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// The rotation by the vector `phi` (axis `phi / |phi|`, angle `|phi|`): the exponential
/// map, written with sin and cos so that the result is of unit length to round-off for any
/// angle (a truncated series would not be).
pub fn quat_exp(phi: Vec3) -> Quat {
    let a = dot(phi, phi).sqrt();
    if a < 1e-8 {
        // sin(a/2)/a = 1/2 - a^2/48 + ...: the series' next term is below round-off here
        let s = 0.5 - a * a / 48.0;
        return quat_normalized([1.0 - a * a / 8.0, phi[0] * s, phi[1] * s, phi[2] * s]);
    }
    let s = (0.5 * a).sin() / a;
    [(0.5 * a).cos(), phi[0] * s, phi[1] * s, phi[2] * s]
}

/// The rotation matrix of a unit quaternion.
pub fn quat_to_mat(q: Quat) -> Mat3 {
    let [w, x, y, z] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// `v` rotated by the unit quaternion `q` (`q v q*`, without forming the matrix).
pub fn quat_rotate(q: Quat, v: Vec3) -> Vec3 {
    let u = [q[1], q[2], q[3]];
    let t = scale(cross(u, v), 2.0);
    add(add(v, scale(t, q[0])), cross(u, t))
}

/// Eigenvalues (ascending) and unit eigenvectors (the columns of the returned matrix) of a
/// symmetric matrix, by cyclic Jacobi rotations (Golub & Van Loan, Matrix Computations,
/// section 8.5): robust for the repeated eigenvalues of symmetric bodies, where closed
/// forms lose accuracy.
pub fn symmetric_eigen(m: &Mat3) -> (Vec3, Mat3) {
    let mut a = *m;
    let mut v = IDENTITY;
    let scale_m = max_abs(m);
    for _sweep in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off <= 1e-17 * scale_m || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            // the smaller root of t^2 + 2 theta t - 1 = 0 (a rotation of at most 45 degrees)
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A <- J^T A J with the rotation J in the (p, q) plane
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * row_p[k] - s * row_q[k];
                a[q][k] = s * row_p[k] + c * row_q[k];
            }
            for row in v.iter_mut() {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let vals = [
        a[order[0]][order[0]],
        a[order[1]][order[1]],
        a[order[2]][order[2]],
    ];
    let mut vecs = [[0.0; 3]; 3];
    for (col, &o) in order.iter().enumerate() {
        for r in 0..3 {
            vecs[r][col] = v[r][o];
        }
    }
    (vals, vecs)
}

/// Solves `m_FF x_F = b_F` on the free components `F` (where `free` is true) of a
/// symmetric positive definite `m`, with `x` zero on the others: the response of a body
/// whose locked components are held by reactions that act on those components only. By
/// Cholesky factorisation of the free block (at most 3 x 3). None if that block is not
/// positive definite.
pub fn solve_free(m: &Mat3, free: [bool; 3], b: Vec3) -> Option<Vec3> {
    let idx: Vec<usize> = (0..3).filter(|&k| free[k]).collect();
    let n = idx.len();
    let mut l = [[0.0; 3]; 3];
    for i in 0..n {
        for j in 0..=i {
            let s = m[idx[i]][idx[j]] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; 3];
    for i in 0..n {
        y[i] = (b[idx[i]] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut z = [0.0; 3];
    for i in (0..n).rev() {
        z[i] = (y[i] - (i + 1..n).map(|k| l[k][i] * z[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 3];
    for i in 0..n {
        x[idx[i]] = z[i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_map_is_unit_and_rotates_a_quarter_turn() {
        let q = quat_exp([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let n: f64 = q.iter().map(|x| x * x).sum();
        assert!((n - 1.0).abs() < 1e-15);
        let v = quat_rotate(q, [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-15 && (v[1] - 1.0).abs() < 1e-15, "{v:?}");
        let r = quat_to_mat(q);
        let w = mat_vec(&r, [1.0, 2.0, 3.0]);
        let u = quat_rotate(q, [1.0, 2.0, 3.0]);
        for k in 0..3 {
            assert!((w[k] - u[k]).abs() < 1e-15);
        }
        // the small-angle branch meets the closed form
        let a = quat_exp([1e-8 * 0.999, 0.0, 0.0]);
        assert!((a[1] - (0.5 * 0.999e-8f64).sin()).abs() < 1e-24);
    }

    #[test]
    fn eigen_of_a_rotated_diagonal() {
        let r = quat_to_mat(quat_normalized([0.9, 0.2, -0.3, 0.4]));
        let d = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 5.0]];
        let m = rotate_tensor(&r, &d);
        let (vals, vecs) = symmetric_eigen(&m);
        for (k, want) in [1.0, 2.0, 5.0].iter().enumerate() {
            assert!((vals[k] - want).abs() < 1e-14, "{vals:?}");
            let e = [vecs[0][k], vecs[1][k], vecs[2][k]];
            let me = mat_vec(&m, e);
            for c in 0..3 {
                assert!((me[c] - want * e[c]).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn solve_free_holds_the_locked_components_at_zero() {
        let m = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let b = [1.0, 2.0, 3.0];
        let x = solve_free(&m, [true; 3], b).unwrap();
        let mx = mat_vec(&m, x);
        for k in 0..3 {
            assert!((mx[k] - b[k]).abs() < 1e-14);
        }
        let x = solve_free(&m, [false, true, true], b).unwrap();
        assert_eq!(x[0], 0.0);
        // the free rows hold: m_11 x_1 + m_12 x_2 = b_1, m_21 x_1 + m_22 x_2 = b_2
        assert!((3.0 * x[1] + 0.2 * x[2] - 2.0).abs() < 1e-14);
        assert!((0.2 * x[1] + 2.0 * x[2] - 3.0).abs() < 1e-14);
        let x = solve_free(&m, [false, false, true], b).unwrap();
        assert!(
            x[0] == 0.0 && x[1] == 0.0 && (x[2] - 1.5).abs() < 1e-15,
            "{x:?}"
        );
        assert!(solve_free(
            &[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [true; 3],
            b
        )
        .is_none());
    }
}

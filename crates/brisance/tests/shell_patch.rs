//! Patch tests of the shell element (docs/shell-model.md reports the numbers): rigid
//! translation and rotation give no stress, a constant-strain patch gives the exact stress,
//! and the corotational frame does not depend on the node numbering. Run with
//! `cargo test --release --test shell_patch`.

use brisance::geometry::{add, dot, norm, scale, sub};
use brisance::shell::*;

mod shell_support;
use shell_support::*;

/// Test 1a: a rigid translation gives no stress. Tolerance 1e-3 Pa, 5e-15 E: the strain of
/// a translation is a sum of terms that cancel up to the rounding of the positions (1e-16
/// relative per step, 200 steps).
#[test]
fn patch_rigid_translation() {
    let r0 = rot(normalized_([1.0, 2.0, 0.5]), 0.7);
    let mut part = ShellPart::new(patch(|p| mul(&r0, [p[0], p[1], 0.0])), steel(), 3, 0.1).unwrap();
    for a in 0..part.nodes() {
        part.v[a] = [30.0, -20.0, 50.0];
    }
    let dt = part.stable_dt();
    for _ in 0..200 {
        part.step(dt, &[]);
    }
    let s = max_stress(&part);
    println!("rigid translation: max |stress| {s:.3e} Pa");
    assert!(s < 1e-3, "{s}");
    let p = part.momentum();
    let m: f64 = part.mass.iter().sum();
    assert!(norm(sub(p, scale([30.0, -20.0, 50.0], m))) < 1e-12 * norm(p));
}

/// Test 1b: a rigid rotation of 90 degrees in 300 increments about a skew axis gives no
/// stress from an unstressed state (tolerance 2e-2 Pa, 1e-13 E: the rounding of the
/// increments, ~1e-16 of the coordinates per step; an error of first order in the increment
/// would show as ~(pi/600)^2 E = 5e6 Pa), and leaves a membrane prestress
/// unchanged in the corotational frame (1e-9 relative) while the internal forces turn with
/// the body (1e-9 relative): the frame is objective.
#[test]
fn patch_rigid_rotation() {
    let axis = normalized_([1.0, -2.0, 3.0]);
    let c = [0.3, 0.2, -0.1];
    let mut part = ShellPart::new(patch(|p| [p[0], p[1], 0.0]), steel(), 3, 0.1).unwrap();
    let dt = 1e-6;
    rotate_rigidly(&mut part, axis, c, std::f64::consts::FRAC_PI_2, 300, dt);
    let s = max_stress(&part);
    println!("rigid rotation 90 deg, unstressed: max |stress| {s:.3e} Pa");
    assert!(s < 2e-2, "{s}");
    // Prestress: stretch every node with a homogeneous strain (1e-4), then rotate.
    let mut part = ShellPart::new(patch(|p| [p[0], p[1], 0.0]), steel(), 3, 0.1).unwrap();
    for a in 0..part.nodes() {
        part.fix(a, [true; 6]);
        let x = part.x[a];
        part.v[a] = [1e-4 * x[0] + 0.5e-4 * x[1], -0.3e-4 * x[1], 0.0];
    }
    part.step(1.0, &[]);
    let s0: Vec<[f64; 3]> = part.points.iter().map(|p| p.stress).collect();
    let f0 = part.internal_forces();
    let fmax = f0
        .iter()
        .flat_map(|f| f[..3].to_vec())
        .fold(0.0, |a: f64, v| a.max(v.abs()));
    assert!(max_stress(&part) > 1e6);
    rotate_rigidly(&mut part, axis, c, std::f64::consts::FRAC_PI_2, 300, dt);
    let r = rot(axis, std::f64::consts::FRAC_PI_2);
    let mut ds: f64 = 0.0;
    for (p, q) in part.points.iter().zip(&s0) {
        for (a, b) in p.stress.iter().zip(q) {
            ds = ds.max((a - b).abs());
        }
    }
    let f1 = part.internal_forces();
    let mut df: f64 = 0.0;
    for (a, b) in f1.iter().zip(&f0) {
        let fr = mul(&r, [b[0], b[1], b[2]]);
        df = df.max(norm(sub([a[0], a[1], a[2]], fr)));
    }
    let smax = max_stress(&part);
    println!(
        "rigid rotation 90 deg, prestressed: stress change {:.3e} relative, force mismatch {:.3e} relative",
        ds / smax,
        df / fmax
    );
    assert!(ds < 1e-9 * smax && df < 1e-9 * fmax);
}

/// Test 1c: constant-strain membrane patch in a skew plane. The eight boundary nodes follow a
/// homogeneous in-plane deformation (strain ~1e-7, with some rotation); the interior node is
/// free and relaxes under mass damping. Every integration point must hold the exact
/// plane-stress stress C eps to 1e-6 relative (geometric nonlinearity is O(strain) = 1e-7
/// relative; the relaxation is run until its residual is below 1e-9).
#[test]
fn patch_constant_strain() {
    let r0 = rot(normalized_([0.3, -1.0, 0.4]), 0.9);
    let map = |p: [f64; 2]| mul(&r0, [p[0], p[1], 0.0]);
    let mesh = patch(map);
    let (e, nu) = (210e9, 0.3);
    let mut part = ShellPart::new(mesh, steel(), 2, 0.1).unwrap();
    // Displacement gradient in the patch plane: eps_xx 1e-7, eps_yy -0.4e-7, gamma 1.5e-7.
    let hgrad = [[1e-7, 1.5e-7], [0.0, -0.4e-7]];
    let t_ramp = 2e-4;
    let dt = part.stable_dt();
    let nramp = (t_ramp / dt).ceil() as usize;
    let dt = t_ramp / nramp as f64;
    for a in 0..part.nodes() {
        part.fix(a, [false, false, false, true, true, true]);
        if a != 4 {
            part.fix(a, [true; 6]);
        }
    }
    // Local plane coordinates of the reference nodes.
    let ex = mul(&r0, [1.0, 0.0, 0.0]);
    let ey = mul(&r0, [0.0, 1.0, 0.0]);
    let ez = mul(&r0, [0.0, 0.0, 1.0]);
    let x0 = part.x.clone();
    for (a, xa) in x0.iter().enumerate() {
        if a == 4 {
            continue;
        }
        let (x, y) = (dot(*xa, ex), dot(*xa, ey));
        let u = [
            hgrad[0][0] * x + hgrad[0][1] * y,
            hgrad[1][0] * x + hgrad[1][1] * y,
        ];
        part.v[a] = scale(add(scale(ex, u[0]), scale(ey, u[1])), 1.0 / t_ramp);
    }
    // The interior node moves only in the plane (its normal velocity is removed each step).
    part.damping = 2e4;
    for _ in 0..nramp {
        part.step(dt, &[]);
        part.v[4] = sub(part.v[4], scale(ez, dot(part.v[4], ez)));
    }
    for a in 0..part.nodes() {
        if a != 4 {
            part.v[a] = [0.0; 3];
        }
    }
    for _ in 0..4000 {
        part.step(dt, &[]);
        part.v[4] = sub(part.v[4], scale(ez, dot(part.v[4], ez)));
    }
    let eps = [hgrad[0][0], hgrad[1][1], hgrad[0][1] + hgrad[1][0]];
    let ep = e / (1.0 - nu * nu);
    let sl = [
        ep * (eps[0] + nu * eps[1]),
        ep * (nu * eps[0] + eps[1]),
        e / (2.0 * (1.0 + nu)) * eps[2],
    ];
    // Expected global stress R0 s R0^T (in-plane tensor).
    let mut sg = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            sg[i][j] = sl[0] * ex[i] * ex[j]
                + sl[1] * ey[i] * ey[j]
                + sl[2] * (ex[i] * ey[j] + ey[i] * ex[j]);
        }
    }
    let smag = sl.iter().fold(0.0, |a: f64, s| a.max(s.abs()));
    let mut err: f64 = 0.0;
    for el in 0..4 {
        for k in 0..2 {
            let s = part.point_stress_global(el, k);
            for i in 0..3 {
                for j in 0..3 {
                    err = err.max((s[i][j] - sg[i][j]).abs());
                }
            }
        }
    }
    println!(
        "constant-strain patch: max stress error {:.3e} relative",
        err / smag
    );
    assert!(err < 1e-6 * smag, "{}", err / smag);
}

/// Test 1d: the corotational frame does not depend on the node numbering. One element is
/// sheared by gamma = 0.3 (large, with the rotation of simple shear) under the four cyclic
/// node orders; the global stress must agree to 1e-9 relative (a frame tied to side 1-2
/// would differ by the rotation between the sides, ~10 % here).
#[test]
fn frame_independent_of_node_order() {
    let base = [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.1, 0.1, 0.0],
        [0.0, 0.1, 0.0],
    ];
    let mut results = Vec::new();
    for shift in 0..4 {
        let mesh = ShellMesh {
            nodes: base.to_vec(),
            quads: vec![[0, 1, 2, 3].map(|k: u32| (k + shift) % 4)],
            thickness: vec![0.002],
        };
        let mut part = ShellPart::new(mesh, steel(), 1, 0.1).unwrap();
        for a in 0..4 {
            part.fix(a, [true; 6]);
        }
        let steps = 200;
        let dt = 1e-3 / steps as f64;
        for _ in 0..steps {
            for a in 0..4 {
                // simple shear v_x = gamma_dot * y on the current positions
                part.v[a] = [300.0 * part.x[a][1], 0.0, 0.0];
            }
            part.step(dt, &[]);
        }
        results.push(part.point_stress_global(0, 0));
    }
    let smax = results[0]
        .iter()
        .flatten()
        .fold(0.0, |a: f64, s| a.max(s.abs()));
    let mut dev: f64 = 0.0;
    for r in &results[1..] {
        for i in 0..3 {
            for j in 0..3 {
                dev = dev.max((r[i][j] - results[0][i][j]).abs());
            }
        }
    }
    println!(
        "node-order invariance: max stress difference {:.2e} relative",
        dev / smax
    );
    assert!(dev < 1e-9 * smax, "{}", dev / smax);
}

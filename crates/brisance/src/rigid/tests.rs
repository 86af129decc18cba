//! The motion of rigid bodies against its analytic values: the impulse-momentum laws,
//! free fall, spin about a principal axis, the torque-free asymmetric top (Jacobi's
//! elliptic functions), locked degrees of freedom and the energy account.

use super::math::{
    mat_vec, quat_exp, quat_normalized, quat_rotate, quat_to_mat, rotate_tensor, transpose, Mat3,
};
use super::*;
use crate::geometry::{add, cross, dot, norm, scale, sub, Vec3};
use rand::{Rng, SeedableRng};

/// A body with products of inertia in the world frame: a 0.6 x 0.3 x 0.1 m steel box
/// turned by a fixed rotation, at (1, 2, 3).
fn turned_box() -> (MassProperties, Mat3) {
    let r = quat_to_mat(quat_normalized([0.8, 0.3, -0.2, 0.5]));
    let b = MassProperties::solid_box(7850.0, [-0.3, -0.15, -0.05], [0.3, 0.15, 0.05]);
    (
        MassProperties {
            mass: b.mass,
            center: [1.0, 2.0, 3.0],
            inertia: rotate_tensor(&r, &b.inertia),
        },
        r,
    )
}

fn rel(a: Vec3, b: Vec3) -> f64 {
    norm(sub(a, b)) / norm(a).max(norm(b))
}

#[test]
fn an_impulse_at_a_point_changes_momentum_by_it_and_angular_momentum_by_its_moment() {
    let (p, _) = turned_box();
    let mut b = RigidBody::new(&p, Dofs::FREE, [1.0, -2.0, 0.5], [3.0, 1.0, -2.0]).unwrap();
    let (p0, l0) = (b.momentum(), b.angular_momentum());
    let hits = [
        ([1.2, 2.1, 3.05], [0.0, 0.0, -40.0]),
        ([0.8, 1.9, 2.95], [15.0, -3.0, 7.0]),
    ];
    let (mut j, mut h) = ([0.0; 3], [0.0; 3]);
    for (pt, imp) in hits {
        b.apply_impulse(pt, imp);
        j = add(j, imp);
        h = add(h, cross(sub(pt, p.center), imp));
    }
    b.advance(1e-7, [0.0; 3]);
    // round-off only: one division by the mass and one multiplication back
    assert!(rel(sub(b.momentum(), p0), j) < 1e-13, "{:?}", b.momentum());
    assert!(rel(sub(b.angular_momentum(), l0), h) < 1e-13);
    // and omega is the world inertia's answer to that L at the new orientation
    let il = mat_vec(&b.inertia_world(), b.angular_velocity());
    assert!(rel(il, b.angular_momentum()) < 1e-13);
    assert_eq!(b.impulse_received(), j);
    assert_eq!(b.angular_impulse_received(), h);
    assert_eq!(b.pending_impulse(), ([0.0; 3], [0.0; 3]));
    // the material velocity at a point: v + omega x r
    let pt = [1.3, 2.0, 3.0];
    let want = add(
        b.velocity(),
        cross(b.angular_velocity(), sub(pt, b.position())),
    );
    assert_eq!(b.velocity_at(pt), want);
}

#[test]
fn free_fall_follows_the_parabola_exactly() {
    let (p, _) = turned_box();
    let (v0, g) = ([1.0, 0.0, 2.0], [0.0, 0.0, -9.81]);
    let mut b = RigidBody::new(&p, Dofs::FREE, v0, [0.0; 3]).unwrap();
    let mut t = 0.0;
    for k in 0..20000 {
        // steps of varying length: the update is exact for a constant acceleration
        let dt = 1e-5 * (1.0 + 0.5 * ((k % 7) as f64) / 7.0);
        b.advance(dt, g);
        t += dt;
    }
    let want_x = add(p.center, add(scale(v0, t), scale(g, 0.5 * t * t)));
    let want_v = add(v0, scale(g, t));
    assert!(
        norm(sub(b.position(), want_x)) < 1e-12,
        "{:?} {want_x:?}",
        b.position()
    );
    assert!(norm(sub(b.velocity(), want_v)) < 1e-12);
    assert!(norm(sub(b.acceleration(), g)) < 1e-6);
    let drop = p.mass * dot(g, sub(b.position(), p.center));
    assert!((b.work_of_gravity() - drop).abs() < 1e-9 * drop.abs());
    assert!(b.energy_residual().abs() < 1e-10 * b.kinetic_energy());
}

#[test]
fn spin_about_a_principal_axis_stays() {
    // the turned box's largest principal axis is its body z turned into the world
    let (p, r) = turned_box();
    let axis = [r[0][2], r[1][2], r[2][2]];
    let w0 = scale(axis, 50.0);
    let mut b = RigidBody::new(&p, Dofs::FREE, [0.0; 3], w0).unwrap();
    let (dt, n) = (1e-6, 100_000);
    for _ in 0..n {
        b.advance(dt, [0.0; 3]);
    }
    assert!(
        rel(b.angular_velocity(), w0) < 1e-12,
        "{:?}",
        b.angular_velocity()
    );
    // the orientation: the turn by 50 rad/s x 0.1 s about the axis
    let q = quat_exp(scale(w0, dt * n as f64));
    let e = [0.3, -0.1, 0.2];
    assert!(rel(quat_rotate(b.orientation(), e), quat_rotate(q, e)) < 1e-9);
    assert!(b.energy_residual().abs() < 1e-12 * b.kinetic_energy());
}

/// Jacobi's elliptic functions sn, cn, dn of `u` at parameter `m` (`k^2`, below 1), by the
/// arithmetic-geometric mean (Abramowitz & Stegun 16.4); dn as `sqrt(1 - m sn^2)`, since
/// A&S's `cos phi_0 / cos(phi_1 - phi_0)` loses digits where cn is near zero.
fn jacobi(u: f64, m: f64) -> (f64, f64, f64) {
    let (mut a, mut c) = (vec![1.0], vec![m.sqrt()]);
    let mut b = (1.0 - m).sqrt();
    while c.last().unwrap().abs() > 1e-16 && a.len() < 30 {
        let an = *a.last().unwrap();
        a.push(0.5 * (an + b));
        c.push(0.5 * (an - b));
        b = (an * b).sqrt();
    }
    let n = a.len() - 1;
    let mut phi = 2f64.powi(n as i32) * a[n] * u;
    for k in (1..=n).rev() {
        phi = 0.5 * (phi + (c[k] / a[k] * phi.sin()).asin());
    }
    let sn = phi.sin();
    (sn, phi.cos(), (1.0 - m * sn * sn).sqrt())
}

#[test]
fn jacobis_functions_meet_their_quarter_period() {
    // sn(K) = 1 at the quarter period K(m) = pi / (2 AGM(1, sqrt(1 - m))); sin at m = 0
    let m: f64 = 0.1317;
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    for _ in 0..10 {
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    let k = std::f64::consts::PI / (2.0 * a);
    let (sn, cn, dn) = jacobi(k, m);
    assert!((sn - 1.0).abs() < 1e-15 && cn.abs() < 1e-7 && (dn - (1.0 - m).sqrt()).abs() < 1e-15);
    let (sn, cn, _) = jacobi(3.0 * k, m);
    assert!((sn + 1.0).abs() < 1e-14 && cn.abs() < 1e-7, "{sn} {cn}");
    let (sn, cn, dn) = jacobi(0.7, 0.0);
    assert!((sn - 0.7f64.sin()).abs() < 1e-16 && (cn - 0.7f64.cos()).abs() < 1e-16 && dn == 1.0);
}

/// The torque-free asymmetric top of principal moments I1 < I2 < I3 started at
/// omega = (w1, 0, w3) in the body frame, with L^2 > 2 E I2 (Landau & Lifshitz, Mechanics,
/// section 37): omega_1 = w1 cn(s t), omega_2 = w1 sqrt(I1 (I3 - I1) / (I2 (I3 - I2)))
/// sn(s t), omega_3 = w3 dn(s t), s^2 = (I3 - I2)(L^2 - 2 E I1) / (I1 I2 I3),
/// k^2 = (I2 - I1)(2 E I3 - L^2) / ((I3 - I2)(L^2 - 2 E I1)). Returns the largest
/// difference of the body-frame omega from it over the run, relative to |omega|, and the
/// largest relative change of the kinetic energy and of L.
fn asymmetric_top(dt: f64, t_end: f64) -> (f64, f64, f64) {
    let i: [f64; 3] = [0.02, 0.03, 0.045];
    let (w1, w3): (f64, f64) = (40.0, 60.0);
    let e2 = i[0] * w1 * w1 + i[2] * w3 * w3;
    let l2 = i[0] * i[0] * w1 * w1 + i[2] * i[2] * w3 * w3;
    assert!(l2 > e2 * i[1]);
    let s = ((i[2] - i[1]) * (l2 - e2 * i[0]) / (i[0] * i[1] * i[2])).sqrt();
    let m = (i[1] - i[0]) * (e2 * i[2] - l2) / ((i[2] - i[1]) * (l2 - e2 * i[0]));
    let w2 = w1 * (i[0] * (i[2] - i[0]) / (i[1] * (i[2] - i[1]))).sqrt();
    let props = MassProperties {
        mass: 10.0,
        center: [0.0; 3],
        inertia: [[i[0], 0.0, 0.0], [0.0, i[1], 0.0], [0.0, 0.0, i[2]]],
    };
    let mut b = RigidBody::new(&props, Dofs::FREE, [0.0; 3], [w1, 0.0, w3]).unwrap();
    let (k0, l0) = (b.kinetic_energy(), b.angular_momentum());
    let (mut err, mut de, mut dl) = (0.0f64, 0.0f64, 0.0f64);
    let steps = (t_end / dt).round() as usize;
    for n in 1..=steps {
        b.advance(dt, [0.0; 3]);
        if n % 100 != 0 && n != steps {
            continue;
        }
        let t = n as f64 * dt;
        let (sn, cn, dn) = jacobi(s * t, m);
        let want = [w1 * cn, w2 * sn, w3 * dn];
        let rt = transpose(&quat_to_mat(b.orientation()));
        let got = mat_vec(&rt, b.angular_velocity());
        err = err.max(norm(sub(got, want)) / norm(want));
        de = de.max((b.kinetic_energy() / k0 - 1.0).abs());
        let il = mat_vec(&b.inertia_world(), b.angular_velocity());
        dl = dl.max(rel(il, l0));
    }
    (err, de, dl)
}

/// At 1e-6 s, 0.3 s of tumbling (about 2 periods of the polhode at 40-60 rad/s) stay
/// within 1e-8 of Jacobi's solution (3.2e-9 measured) and the energy within 1e-10
/// (3.7e-11); halving a 2e-5 s step divides the error by 4 (second order: 1.27e-6 and
/// 3.19e-7). L is constant by the scheme's construction;
/// what is tested is that I(q) omega gives it back.
#[test]
fn the_asymmetric_top_follows_jacobis_solution_and_keeps_its_energy() {
    let (err, de, dl) = asymmetric_top(1e-6, 0.3);
    eprintln!("dt 1e-6: omega error {err:e}, energy {de:e}, L {dl:e}");
    assert!(
        err < 1e-8 && de < 1e-10 && dl < 1e-13,
        "{err:e} {de:e} {dl:e}"
    );
    let (e_coarse, _, _) = asymmetric_top(2e-5, 0.3);
    let (e_fine, _, _) = asymmetric_top(1e-5, 0.3);
    let order = (e_coarse / e_fine).log2();
    eprintln!("dt 2e-5: {e_coarse:e}, 1e-5: {e_fine:e}, order {order}");
    assert!((order - 2.0).abs() < 0.15, "{order}");
}

#[test]
fn locked_motions_stay_at_zero_and_the_free_rotation_uses_the_reduced_inertia() {
    // vertical motion and turning about z only, under hits everywhere
    let (p, _) = turned_box();
    let dofs = Dofs {
        fixed: [true, true, false, true, true, false],
    };
    let mut b = RigidBody::new(&p, dofs, [0.0, 0.0, 1.0], [0.0, 0.0, 2.0]).unwrap();
    let izz = b.inertia_world()[2][2];
    let lz0 = izz * 2.0;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    let mut hz = 0.0;
    for _ in 0..5000 {
        let pt = add(b.position(), [0, 1, 2].map(|_| rng.gen_range(-0.3..0.3)));
        let j = [0, 1, 2].map(|_| rng.gen_range(-1.0..1.0));
        hz += cross(sub(pt, b.position()), j)[2];
        b.apply_impulse(pt, j);
        b.advance(1e-6, [0.0, -3.0, -9.81]);
        let (v, w) = (b.velocity(), b.angular_velocity());
        assert!(v[0] == 0.0 && v[1] == 0.0 && w[0] == 0.0 && w[1] == 0.0);
    }
    assert_eq!([b.position()[0], b.position()[1]], [1.0, 2.0]);
    // the body's z axis stays the world's: the turn is about z only
    let ez = quat_rotate(b.orientation(), [0.0, 0.0, 1.0]);
    assert!(norm(sub(ez, [0.0, 0.0, 1.0])) < 1e-13, "{ez:?}");
    // I_zz does not change under turns about z; omega_z = L_z / I_zz with the world
    // I_zz (the free block), not the inverse tensor's entry
    assert!((b.inertia_world()[2][2] / izz - 1.0).abs() < 1e-13);
    let wz = (lz0 + hz) / izz;
    assert!((b.angular_velocity()[2] / wz - 1.0).abs() < 1e-12);
    // which differs from the whole tensor's inverse: (I^-1)_zz I_zz is 1.61 here
    let inv_zz =
        super::math::solve_free(&b.inertia_world(), [true; 3], [0.0, 0.0, 1.0]).unwrap()[2];
    assert!((inv_zz * izz - 1.0).abs() > 0.05);
    assert!(b.energy_residual().abs() < 1e-12 * b.kinetic_energy().max(1.0));

    // everything fixed: the body takes its hits and does not move
    let mut f = RigidBody::new(&p, Dofs { fixed: [true; 6] }, [0.0; 3], [0.0; 3]).unwrap();
    f.apply_impulse([1.3, 2.0, 3.0], [1.0, 2.0, 3.0]);
    f.advance(1e-6, [0.0, 0.0, -9.81]);
    assert_eq!(
        (f.position(), f.orientation()),
        (p.center, [1.0, 0.0, 0.0, 0.0])
    );
    assert_eq!(
        f.kinetic_energy() + f.work_of_impulses() + f.work_of_gravity(),
        0.0
    );
    assert_eq!(f.impulse_received(), [1.0, 2.0, 3.0]);
}

/// Random hits at random points and gravity for 20,000 steps of 1e-6 s, on a free body
/// and on one with two free rotations: the kinetic energy's change equals the work of
/// the impulses and of gravity within 1e-12 of the energy received (1.5e-9 and 3.0e-9 J
/// of 2.5e5 and 1.6e5 J measured: round-off and the rotation scheme's error, each
/// impulse's work being booked exactly; booked with the velocity before the kick, the
/// error would be j^2 / 2m a hit, some 5e3 J here).
#[test]
fn the_energy_account_closes() {
    let (p, _) = turned_box();
    for fixed in [[false; 6], [false, false, false, false, true, false]] {
        let dofs = Dofs { fixed };
        let w0 = if fixed[4] {
            [5.0, 0.0, -3.0]
        } else {
            [5.0, 2.0, -3.0]
        };
        let mut b = RigidBody::new(&p, dofs, [0.5, 0.0, 0.0], w0).unwrap();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let mut received = b.kinetic_energy();
        for _ in 0..20_000 {
            for _ in 0..3 {
                let pt = add(b.position(), [0, 1, 2].map(|_| rng.gen_range(-0.3..0.3)));
                let j = [0, 1, 2].map(|_| rng.gen_range(-2.0..2.0));
                b.apply_impulse(pt, j);
            }
            let w = b.work_of_impulses();
            b.advance(1e-6, [0.0, 0.0, -9.81]);
            received += (b.work_of_impulses() - w).abs();
        }
        eprintln!(
            "fixed {fixed:?}: residual {:e} of {received:e} J",
            b.energy_residual()
        );
        assert!(b.energy_residual().abs() < 1e-12 * received, "{fixed:?}");
        assert!(b.angular_velocity()[1] == 0.0 || !fixed[4]);
    }
}

#[test]
fn a_checkpointed_body_continues_bit_for_bit() {
    let (p, _) = turned_box();
    let mut a = RigidBody::new(&p, Dofs::FREE, [1.0, 0.0, 0.0], [3.0, -1.0, 2.0]).unwrap();
    a.apply_impulse([1.1, 2.0, 3.0], [0.0, 1.0, 0.0]);
    a.advance(1e-6, [0.0, 0.0, -9.81]);
    a.apply_impulse([1.1, 2.0, 3.0], [0.0, 1.0, 0.0]); // pending across the checkpoint
    let mut c: RigidBody = bincode::deserialize(&bincode::serialize(&a).unwrap()).unwrap();
    for _ in 0..100 {
        a.advance(1e-6, [0.0, 0.0, -9.81]);
        c.advance(1e-6, [0.0, 0.0, -9.81]);
    }
    assert_eq!(a, c);
}

#[test]
fn a_velocity_on_a_fixed_dof_is_refused() {
    let (p, _) = turned_box();
    let dofs = Dofs {
        fixed: [true, true, false, true, true, true],
    };
    let e = RigidBody::new(&p, dofs, [0.0, 0.0, 1.0], [0.0, 0.0, 0.1]).unwrap_err();
    assert!(e.contains("rz is fixed") && e.contains("rad/s"), "{e}");
    let e = RigidBody::new(&p, dofs, [0.2, 0.0, 1.0], [0.0; 3]).unwrap_err();
    assert!(e.contains("x is fixed"), "{e}");
}

#[test]
fn point_masses_join_by_the_parallel_axis_rule() {
    // a 2 kg box 1 x 1 x 1 at the origin and two 1 kg points at x = +-1 on its axis:
    // the centre stays, Ixx gains nothing, Iyy and Izz gain 2 x 1 kg x 1 m^2
    let b = MassProperties::solid_box(2.0, [-0.5; 3], [0.5; 3]);
    let p = b.with_point_masses(&[(1.0, [1.0, 0.0, 0.0]), (1.0, [-1.0, 0.0, 0.0])]);
    assert_eq!(p.mass, 4.0);
    assert!(p.center.iter().all(|c| c.abs() < 1e-15));
    let i0 = 2.0 / 6.0;
    assert!((p.inertia[0][0] - i0).abs() < 1e-12);
    assert!((p.inertia[1][1] - (i0 + 2.0)).abs() < 1e-12);
    assert!((p.inertia[2][2] - (i0 + 2.0)).abs() < 1e-12);
    // one point off centre: the centre moves to the mass-weighted mean
    let q = b.with_point_masses(&[(2.0, [0.0, 0.0, 1.0])]);
    assert!((q.center[2] - 0.5).abs() < 1e-15);
    // Ixx about the new centre: box i0 + 2 kg (0.5 m)^2, point 2 kg (0.5 m)^2
    assert!((q.inertia[0][0] - (i0 + 0.5 + 0.5)).abs() < 1e-12);
    q.check().unwrap();
}

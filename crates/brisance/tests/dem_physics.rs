//! Physics checks of the DEM spheres (docs/dem-model.md reports the numbers). Each test
//! states the theory, its tolerance and why. Run with
//! `cargo test --release -p brisance --test dem_physics -- --nocapture`.

use brisance::dem::*;
use brisance::geometry::{dot, norm, sub, Vec3};
use std::f64::consts::PI;

mod dem_support;
use dem_support::*;

/// Two spheres of radius `r` on the x axis, just apart, approaching at `v_rel`.
fn head_on(model: ContactModel, r: f64, v_rel: f64) -> DemPart {
    let mut p = DemPart::new(GRAIN, model, [0.0; 3]).unwrap();
    let gap = 1e-3 * r;
    p.add_sphere([-(r + gap), 0.0, 0.0], [0.5 * v_rel, 0.0, 0.0], r);
    p.add_sphere([r + gap, 0.0, 0.0], [-0.5 * v_rel, 0.0, 0.0], r);
    p
}

struct Impact {
    restitution: f64,
    contact_time: f64,
    max_overlap: f64,
    max_force: f64,
}

/// Run a head-on impact with step `h` until the spheres are apart again; times of contact
/// by linear interpolation of the overlap's zero crossings.
fn impact(mut p: DemPart, h: f64) -> Impact {
    let ids = (p.id[0], p.id[1]);
    let overlap = |p: &DemPart| 2.0 * p.radius[0] - norm(sub(p.x[1], p.x[0]));
    let vrel = |p: &DemPart| {
        let (a, b) = (p.index_of(ids.0).unwrap(), p.index_of(ids.1).unwrap());
        p.v[a][0] - p.v[b][0]
    };
    let v0 = vrel(&p);
    let (mut t_in, mut t_out) = (None, None);
    let (mut d_prev, mut t_prev) = (overlap(&p), 0.0);
    let (mut dmax, mut fmax) = (0.0f64, 0.0f64);
    for _ in 0..10_000_000 {
        p.step(h);
        let d = overlap(&p);
        dmax = dmax.max(d);
        fmax = fmax.max(norm(p.force[0]));
        if t_in.is_none() && d > 0.0 {
            t_in = Some(t_prev + h * (-d_prev) / (d - d_prev));
        }
        if t_in.is_some() && d <= 0.0 && d_prev > 0.0 {
            t_out = Some(t_prev + h * d_prev / (d_prev - d));
            // one more step: the last half-kick of the contact force
            p.step(h);
            break;
        }
        d_prev = d;
        t_prev = p.time;
    }
    Impact {
        restitution: -vrel(&p) / v0,
        contact_time: t_out.unwrap() - t_in.unwrap(),
        max_overlap: dmax,
        max_force: fmax,
    }
}

fn linear(k: f64, zeta: f64, tension: bool) -> ContactModel {
    ContactModel {
        normal: Normal::Linear(LinearStiffness::Direct { stiffness: k }),
        damping: Damping::CriticalFraction {
            normal: zeta,
            tangential: zeta,
        },
        tension,
        ..Default::default()
    }
}

/// Test 1: linear spring-dashpot, head-on. With the normal force allowed to pull, the
/// overlap is a damped oscillator's half period: e = exp(-pi z / sqrt(1 - z^2)),
/// t_c = pi / (w0 sqrt(1 - z^2)), w0 = sqrt(k / m*). Tolerance 1% (as asked); at 1000 steps
/// per contact the integrator's error is of order (w0 h)^2 ~ 1e-5, the interpolated crossing
/// times ~ 1e-6. With the clip at zero (the default) the dashpot cannot pull near
/// separation, so less energy is lost: e must come out higher than the formula, and the
/// contact ends earlier.
#[test]
fn linear_restitution_and_contact_time() {
    let (k, r, v) = (1e5, 1e-3, 0.5);
    let ms = 0.5 * sphere_mass(r);
    let w0 = (k / ms).sqrt();
    println!("linear head-on, k {k} N/m, R {r} m, m* {ms:.4e} kg, v_rel {v} m/s");
    for z in [0.0, 0.1, 0.3, 0.6] {
        let e_th = (-PI * z / (1.0f64 - z * z).sqrt()).exp();
        let tc_th = PI / (w0 * (1.0f64 - z * z).sqrt());
        let h = tc_th / 1000.0;
        let a = impact(head_on(linear(k, z, true), r, v), h);
        let b = impact(head_on(linear(k, z, false), r, v), h);
        println!(
            "  zeta {z}: e theory {e_th:.5}, tension allowed {:.5} ({:+.2e}), clipped {:.5}; \
             t_c theory {tc_th:.5e} s, tension allowed {:.5e} ({:+.2e}), clipped {:.5e}",
            a.restitution,
            a.restitution / e_th - 1.0,
            b.restitution,
            a.contact_time,
            a.contact_time / tc_th - 1.0,
            b.contact_time
        );
        assert!(
            (a.restitution / e_th - 1.0).abs() < 0.01,
            "e {}",
            a.restitution
        );
        assert!(
            (a.contact_time / tc_th - 1.0).abs() < 0.01,
            "t_c {}",
            a.contact_time
        );
        if z > 0.0 {
            assert!(b.restitution > a.restitution, "clip must raise e");
        } else {
            assert!((b.restitution - a.restitution).abs() < 1e-12);
        }
    }
}

/// Test 2: Hertz elastic impact of two equal spheres (Johnson, Contact Mechanics, ch. 11):
/// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), F_max = 4/3 E* sqrt(R*) delta_max^(3/2),
/// t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5). Tolerance 2% (as asked); at 2000 steps per
/// contact the sampled maxima and the integration are good to ~1e-5.
#[test]
fn hertz_impact() {
    let model = ContactModel {
        normal: Normal::Hertz,
        ..Default::default()
    };
    let (r, v) = (1e-3, 2.0);
    let ms = 0.5 * sphere_mass(r);
    let rs = 0.5 * r;
    let es = GRAIN.youngs_modulus / (1.0 - GRAIN.poisson_ratio.powi(2)) / 2.0;
    let dmax = (15.0 * ms * v * v / (16.0 * es * rs.sqrt())).powf(0.4);
    let fmax = 4.0 / 3.0 * es * rs.sqrt() * dmax.powf(1.5);
    let tc = 2.868 * (ms * ms / (rs * es * es * v)).powf(0.2);
    let a = impact(head_on(model, r, v), tc / 2000.0);
    println!(
        "Hertz impact, R {r} m, v {v} m/s: delta_max {:.5e} m (theory {dmax:.5e}, {:+.2e}), \
         F_max {:.5e} N (theory {fmax:.5e}, {:+.2e}), t_c {:.5e} s (theory {tc:.5e}, {:+.2e}), \
         e {:.6}",
        a.max_overlap,
        a.max_overlap / dmax - 1.0,
        a.max_force,
        a.max_force / fmax - 1.0,
        a.contact_time,
        a.contact_time / tc - 1.0,
        a.restitution
    );
    assert!((a.max_overlap / dmax - 1.0).abs() < 0.02);
    assert!((a.max_force / fmax - 1.0).abs() < 0.02);
    assert!((a.contact_time / tc - 1.0).abs() < 0.02);
    assert!(
        (a.restitution - 1.0).abs() < 1e-3,
        "elastic: e {}",
        a.restitution
    );
}

/// Test 2b: the Hertz damping set from a restitution coefficient (the LIGGGHTS relation)
/// gives a restitution that does not depend on the impact speed (Tsuji et al. 1992: damping
/// proportional to delta^(1/4)); reported against the input value for e = 0.2, 0.5, 0.9.
/// Tolerance: the measured e agrees to 1% between 0.5 and 5 m/s (the theory says exactly),
/// and with the input to 1% (the relation is not proven exact here; it reproduces the input
/// to about 1e-4, docs/dem-model.md). With the clip at zero, e comes out higher.
#[test]
fn hertz_restitution_does_not_depend_on_speed() {
    let r = 1e-3;
    let ms = 0.5 * sphere_mass(r);
    let es = GRAIN.youngs_modulus / (1.0 - GRAIN.poisson_ratio.powi(2)) / 2.0;
    for e_in in [0.2, 0.5, 0.9] {
        let model = ContactModel {
            normal: Normal::Hertz,
            damping: Damping::Restitution { restitution: e_in },
            tension: true,
            ..Default::default()
        };
        let mut es_meas = vec![];
        for v in [0.5, 5.0] {
            let tc = 2.868 * (ms * ms / (0.5 * r * es * es * v)).powf(0.2);
            let a = impact(head_on(model, r, v), tc / 2000.0);
            let clipped = ContactModel {
                tension: false,
                ..model
            };
            let b = impact(head_on(clipped, r, v), tc / 2000.0);
            println!(
                "Hertz, restitution {e_in} asked, v {v} m/s: e {:.5} (tension allowed), {:.5} \
                 (clipped)",
                a.restitution, b.restitution
            );
            es_meas.push(a.restitution);
        }
        assert!((es_meas[0] / es_meas[1] - 1.0).abs() < 0.01);
        assert!((es_meas[0] / e_in - 1.0).abs() < 0.01);
    }
}

/// A part of one sphere of radius `r` resting on the plane z = 0 (overlap at equilibrium),
/// under gravity `g` tilted by `theta` about y, with friction `mu`.
fn on_incline(theta: f64, mu: f64, wall: WallShape) -> DemPart {
    let g = 9.81;
    let k = 1e5;
    let mut model = linear(k, 0.5, false);
    model.tangential = Tangential::History {
        stiffness: TangentialStiffness::Ratio(2.0 / 7.0),
        friction_static: mu,
        friction_dynamic: mu,
        decay: 0.0,
    };
    let grav = [g * theta.sin(), 0.0, -g * theta.cos()];
    incline_part(model, grav, wall)
}

fn incline_part(model: ContactModel, grav: Vec3, wall: WallShape) -> DemPart {
    let r = 1e-3;
    let mut p = DemPart::new(GRAIN, model, grav).unwrap();
    let k = match model.normal {
        Normal::Linear(LinearStiffness::Direct { stiffness }) => stiffness,
        _ => unreachable!(),
    };
    let delta0 = sphere_mass(r) * -grav[2] / k;
    let x0 = match &wall {
        WallShape::Mesh(_) => [-10e-3, -6e-3, r - delta0],
        _ => [0.0, 0.0, r - delta0],
    };
    p.add_sphere(x0, [0.0; 3], r);
    p.add_wall(Wall::rigid("floor", wall, model)).unwrap();
    p
}

fn floor_plane() -> WallShape {
    WallShape::Plane(Plane {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        velocity: [0.0; 3],
    })
}

/// Least-squares acceleration of x(t) = a0 + a1 t + a2 t^2 / 2 through the samples.
fn fitted_acceleration(s: &[(f64, f64)]) -> f64 {
    // normal equations of the quadratic fit, in centred time for conditioning
    let tm = s.iter().map(|p| p.0).sum::<f64>() / s.len() as f64;
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    for &(t, x) in s {
        let u = t - tm;
        let phi = [1.0, u, u * u];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += phi[i] * phi[j];
            }
            b[i] += phi[i] * x;
        }
    }
    // Cramer's rule for the quadratic coefficient
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let mut a2 = a;
    for (row, bi) in a2.iter_mut().zip(b) {
        row[2] = bi;
    }
    2.0 * det(a2) / det(a)
}

/// Run a one-sphere part for `t_end`, sampling (t, x along `dir`) after `t_skip`.
fn roll(p: &mut DemPart, t_end: f64, t_skip: f64, dir: Vec3) -> Vec<(f64, f64)> {
    let h = p.stable_dt();
    let mut s = vec![];
    while p.time < t_end {
        p.step(h);
        if p.time > t_skip {
            s.push((p.time, dot(p.x[0], dir)));
        }
    }
    s
}

/// Test 3: a sphere on an incline. Below the friction limit (tan theta < 7/2 mu) it rolls
/// without slipping, a = 5/7 g sin theta, and omega R = v; above it slides,
/// a = g (sin theta - mu cos theta); with mu = 0 (FRICS = 0) the sphere does not turn at
/// all (3 DOF). Tolerance 1% (as asked): the tangential spring's start
/// transient is damped (TDAMP 0.5) within the skipped first 5 ms, the rest is the
/// integrator's O((w h)^2) ~ 1e-3 on an oscillation that averages out.
#[test]
fn sphere_on_incline_rolls_or_slides() {
    let g = 9.81;
    for (theta_deg, mu, rolls) in [(20.0f64, 0.5, true), (30.0, 0.1, false), (20.0, 0.0, false)] {
        let th = theta_deg.to_radians();
        assert_eq!(th.tan() < 3.5 * mu, rolls);
        let mut p = on_incline(th, mu, floor_plane());
        let s = roll(&mut p, 0.1, 0.005, [1.0, 0.0, 0.0]);
        let a = fitted_acceleration(&s);
        let a_th = if rolls {
            5.0 / 7.0 * g * th.sin()
        } else {
            g * (th.sin() - mu * th.cos())
        };
        let (v, w) = (p.v[0][0], p.omega[0][1]);
        println!(
            "incline {theta_deg} deg, mu {mu}: a {a:.5} m/s^2 (theory {a_th:.5}, {:+.2e}); \
             v {v:.5} m/s, omega R {:.5} m/s",
            a / a_th - 1.0,
            w * p.radius[0]
        );
        assert!((a / a_th - 1.0).abs() < 0.01);
        if mu == 0.0 {
            // FRICS = 0: 3 DOF, the spheres do not turn
            assert!(!p.rotations() && p.omega[0] == [0.0; 3]);
        } else if rolls {
            assert!((w * p.radius[0] / v - 1.0).abs() < 0.01, "no slip");
        } else {
            let w_th = 5.0 * mu * g * th.cos() / (2.0 * p.radius[0]) * p.time;
            assert!((w / w_th - 1.0).abs() < 0.02, "omega {w} {w_th}");
            assert!(w * p.radius[0] < 0.9 * v, "slips");
        }
    }
}

/// Test 3b: rolling resistance. A sphere rolling on a flat plane at 0.2 m/s with FRICR 0.1
/// decelerates at a = 5/7 FRICR g (the constant torque FRICR M g R against a sphere rolling
/// without slip: a = M_r R / (I + M R^2)) and stops at t = v0 / a. Tolerance 1% on a. After
/// the stop the sphere creeps back at a speed of order h T / I R, T the torque of the
/// tangential spring still loaded from the braking: the constant-torque model cannot hold a
/// static torque (the cap only keeps it from reversing the spin within a step), a known
/// first-order artefact of that model (docs/dem-model.md). Asserted: below 1e-5 v0.
#[test]
fn rolling_resistance_stops_a_rolling_sphere() {
    let (g, fricr, v0) = (9.81, 0.1, 0.2);
    let mut model = linear(1e5, 0.5, false);
    model.tangential = Tangential::History {
        stiffness: TangentialStiffness::Ratio(2.0 / 7.0),
        friction_static: 0.5,
        friction_dynamic: 0.5,
        decay: 0.0,
    };
    model.rolling = Rolling::ConstantTorque { coefficient: fricr };
    let mut p = incline_part(model, [0.0, 0.0, -g], floor_plane());
    let r = p.radius[0];
    p.v[0] = [v0, 0.0, 0.0];
    p.omega[0] = [0.0, v0 / r, 0.0];
    let a_th = 5.0 / 7.0 * fricr * g;
    let t_stop = v0 / a_th;
    let h = p.stable_dt();
    let (mut samples, mut x_max) = (vec![], f64::NEG_INFINITY);
    while p.time < 1.5 * t_stop {
        p.step(h);
        if p.time > 0.05 * t_stop && p.time < 0.9 * t_stop {
            samples.push((p.time, p.x[0][0]));
        }
        x_max = x_max.max(p.x[0][0]);
    }
    let a = -fitted_acceleration(&samples);
    println!(
        "rolling resistance FRICR {fricr}: deceleration {a:.5} m/s^2 (theory {a_th:.5}, \
         {:+.2e}); at 1.5 t_stop v {:.2e} m/s, omega R {:.2e} m/s, rolled back {:.2e} m",
        a / a_th - 1.0,
        p.v[0][0],
        p.omega[0][1] * r,
        x_max - p.x[0][0]
    );
    assert!((a / a_th - 1.0).abs() < 0.01);
    assert!(p.v[0][0].abs() < 1e-5 * v0 && (p.omega[0][1] * r).abs() < 1e-5 * v0);
}

/// Test 3c: a capillary bridge on a wall (Rabinovich et al. 2005 at zero gap, with the
/// effective radius 2R* = 2R against a plane): a sphere resting on a floor sinks to the
/// overlap (M g + 4 pi R gamma cos theta) / k; the bridge force across a gap follows the
/// Rabinovich expression and vanishes beyond the rupture distance (1 + theta/2) V^(1/3)
/// (Lian et al. 1993). Tolerances: 1e-6 on the settled overlap (the damped settling has
/// decayed by e^-40), 1e-12 on the force (the same formula).
#[test]
fn capillary_bridge_on_a_wall() {
    let (g, gamma, theta, vol, k) = (9.81, 0.072, 0.3, 1e-3, 1e5);
    let model = ContactModel {
        cohesion: Cohesion::Capillary {
            surface_tension: gamma,
            contact_angle: theta,
            volume_fraction: vol,
            max_gap: f64::INFINITY,
        },
        ..linear(k, 0.5, false)
    };
    let mut p = incline_part(model, [0.0, 0.0, -g], floor_plane());
    let r = p.radius[0];
    let m = p.mass[0];
    let f0 = 4.0 * PI * r * gamma * theta.cos();
    let h = p.stable_dt();
    while p.time < 0.01 {
        p.step(h);
    }
    let d_eq = (m * g + f0) / k;
    let d = r - p.x[0][2];
    println!(
        "capillary: settled overlap {d:.6e} m (theory {d_eq:.6e}, {:+.2e}); bridge force at \
         contact {f0:.4e} N = {:.2} M g",
        d / d_eq - 1.0,
        f0 / (m * g)
    );
    assert!((d / d_eq - 1.0).abs() < 1e-6);
    // across a gap, without gravity
    let vb = vol * 4.0 / 3.0 * PI * r.powi(3);
    let rupture = (1.0 + 0.5 * theta) * vb.cbrt();
    for (gap, acts) in [
        (0.3 * rupture, true),
        (0.99 * rupture, true),
        (1.01 * rupture, false),
    ] {
        let mut q = DemPart::new(GRAIN, model, [0.0; 3]).unwrap();
        q.add_sphere([0.0, 0.0, r + gap], [0.0; 3], r);
        q.add_wall(Wall::plane("floor", [0.0; 3], [0.0, 0.0, 1.0], model))
            .unwrap();
        q.refresh_forces();
        let f = -q.force[0][2];
        let rr = 2.0 * r;
        let want = if acts {
            let qq = (1.0 + 2.0 * vb / (PI * rr * gap * gap)).sqrt() - 1.0;
            f0 / (1.0 + 1.0 / qq)
        } else {
            0.0
        };
        println!(
            "  gap {:.3} rupture distance: force {f:.5e} N",
            gap / rupture
        );
        assert!((f - want).abs() <= 1e-12 * f0, "{f} {want}");
        assert_eq!(f > 0.0, acts);
    }
}

/// Test 4b: the reaction of a triangle contact goes to the triangle's nodes by the
/// barycentric weights of the contact point, and balances the sphere's momentum change. A
/// sphere falls (no gravity) at 0.5 m/s onto a fixed triangle at barycentric point
/// (0.2, 0.3, 0.5) and bounces (elastic: e = 1 within 1e-3 at 220 steps per contact); the
/// node impulses add up to minus the sphere's momentum change (1e-12 relative: each force is
/// given once to each side) and split 0.2, 0.3, 0.5 (1e-12).
#[test]
fn mesh_reactions_by_barycentric_weights() {
    let model = linear(1e5, 0.0, false);
    let (a, b, c) = ([0.0, 0.0, 0.0], [10e-3, 0.0, 0.0], [0.0, 10e-3, 0.0]);
    let w = [0.2, 0.3, 0.5];
    let pt: Vec3 = [w[1] * b[0] + w[2] * c[0], w[1] * b[1] + w[2] * c[1], 0.0];
    let mut p = DemPart::new(GRAIN, model, [0.0; 3]).unwrap();
    let r = 1e-3;
    p.add_sphere([pt[0], pt[1], r + 1e-6], [0.0, 0.0, -0.5], r);
    p.add_wall(Wall::rigid(
        "tri",
        WallShape::Mesh(TriangleMesh::rigid(vec![a, b, c], vec![[0, 1, 2]])),
        model,
    ))
    .unwrap();
    let p0 = p.mass[0] * p.v[0][2];
    let h = p.stable_dt() / 10.0;
    while p.time < 1e-4 {
        p.step(h);
    }
    let dp = p.mass[0] * p.v[0][2] - p0;
    let mass = p.mass[0];
    let m = p.mesh_mut(0).unwrap();
    let total: f64 = m.impulse.iter().map(|j| j[2]).sum();
    println!(
        "mesh reactions: sphere dp {dp:.6e} N s, node impulses {:?}, sum {total:.6e}",
        m.impulse.iter().map(|j| j[2]).collect::<Vec<_>>()
    );
    assert!((dp - 2.0 * 0.5 * mass).abs() < 1e-3 * dp, "elastic bounce");
    assert!((total + dp).abs() < 1e-12 * dp.abs());
    for (j, wk) in m.impulse.iter().zip(w) {
        assert!((j[2] / total - wk).abs() < 1e-12);
        assert!(j[0] == 0.0 && j[1] == 0.0);
    }
}

/// Test 3d: fast sliding with the dry-sand law. A sphere resting on a plane and sliding at
/// 5 m/s decelerates at mu g and spins up at (mu - FRICR) M g R / I = 5 (mu - FRICR) g / 2R
/// (friction and rolling resistance; the force stays on Coulomb's limit although the
/// tangential dashpot alone, c_t v_t = 5.6 N, is 10^5 times that limit); tolerance 1%. The slip rule of docs/physics.md 12.3 (spring + dashpot = the limit) then
/// loads the spring backwards, storing (c_t v_t - mu f_n)^2 / 2 k_t (asserted to 1e-6; here
/// comparable to the sphere's kinetic energy: an artefact of that rule, docs/dem-model.md
/// section 4), and the ledger, started after the initial force evaluation, closes to 1e-10.
#[test]
fn fast_sliding_on_a_plane() {
    let (g, v0, r) = (9.81, 5.0, 1e-3);
    let sand = sand_dry();
    let model = sand.contact;
    let mut p = DemPart::new(GRAIN, model, [0.0, 0.0, -g]).unwrap();
    let m = sphere_mass(r);
    let kn = 0.01 * GRAIN.youngs_modulus / (3.0 * (1.0 - 2.0 * GRAIN.poisson_ratio)) * r;
    p.add_sphere([0.0, 0.0, r - m * g / kn], [v0, 0.0, 0.0], r);
    p.add_wall(Wall::plane("floor", [0.0; 3], [0.0, 0.0, 1.0], model))
        .unwrap();
    p.refresh_forces();
    let b0 = p.energies().balance();
    let h = p.stable_dt();
    let mut s = vec![];
    while p.time < 0.01 {
        p.advance(h, h);
        if p.time > 1e-3 {
            s.push((p.time, p.x[0][0], p.omega[0][1]));
        }
    }
    let a = fitted_acceleration(&s.iter().map(|q| (q.0, q.1)).collect::<Vec<_>>());
    let n = s.len() - 1;
    let alpha = (s[n].2 - s[0].2) / (s[n].0 - s[0].0);
    let mu = 0.5;
    let fricr = match model.rolling {
        Rolling::ConstantTorque { coefficient } => coefficient,
        _ => 0.0,
    };
    let alpha_th = 5.0 * (mu - fricr) * g / (2.0 * r);
    let e = p.energies();
    let kt = 2.0 / 7.0 * kn;
    let ct = 2.0 * 0.5 * (m * kt).sqrt();
    let vt = p.v[0][0] - p.omega[0][1] * r;
    let u_rule = (ct * vt - mu * m * g).powi(2) / (2.0 * kt);
    println!(
        "fast slide: a {a:.5} (theory {:.5}), spin-up {alpha:.5e} (theory {:.5e}); spring \
         energy {:.4e} J (rule {u_rule:.4e}), kinetic {:.4e} J; ledger residual {:.2e} J",
        -mu * g,
        alpha_th,
        e.spring,
        e.translational + e.rotational,
        e.balance() - b0
    );
    assert!((a / (-mu * g) - 1.0).abs() < 0.01);
    assert!((alpha / alpha_th - 1.0).abs() < 0.01);
    assert!((e.spring / u_rule - 1.0).abs() < 1e-6);
    assert!((e.balance() - b0).abs() < 1e-10 * (e.translational + e.dissipated()));
}

/// A flat square mesh z = 0 of side 40 mm, two triangles split along the diagonal y = x.
fn two_triangles() -> WallShape {
    let l = 20e-3;
    WallShape::Mesh(TriangleMesh::rigid(
        vec![[-l, -l, 0.0], [l, -l, 0.0], [l, l, 0.0], [-l, l, 0.0]],
        vec![[0, 1, 2], [0, 2, 3]],
    ))
}

/// Test 4: a sphere rolling on a flat two-triangle mesh, across the shared edge, follows the
/// same trajectory as on the plane. The face contact uses the face's own normal and signed
/// distance, so a flat mesh gives the plane's numbers; across the edge one contact is kept
/// and inherits the spring. Tolerance 1e-12 m on the positions and 1e-9 m/s on the
/// velocities over 66,000 steps (round-off level; the run gives them bit for bit).
#[test]
fn triangle_mesh_is_the_plane() {
    let th = 20f64.to_radians();
    let g = 9.81;
    // downhill along (1, 0.3): from the triangle above the diagonal into the one below
    let dir = brisance::geometry::normalized([1.0, 0.3, 0.0]);
    let grav = [g * th.sin() * dir[0], g * th.sin() * dir[1], -g * th.cos()];
    let mut model = linear(1e5, 0.5, false);
    model.tangential = Tangential::History {
        stiffness: TangentialStiffness::Ratio(2.0 / 7.0),
        friction_static: 0.5,
        friction_dynamic: 0.5,
        decay: 0.0,
    };
    let mut mesh = incline_part(model, grav, two_triangles());
    let mut plane = incline_part(model, grav, floor_plane());
    plane.x[0] = mesh.x[0];
    let h = mesh.stable_dt();
    let (mut dx, mut dv, mut crossed) = (0.0f64, 0.0f64, None);
    let mut steps = 0;
    while mesh.time < 0.1 {
        mesh.step(h);
        plane.step(h);
        steps += 1;
        dx = dx.max(norm(sub(mesh.x[0], plane.x[0])));
        dv = dv.max(norm(sub(mesh.v[0], plane.v[0])));
        dv = dv.max(norm(sub(mesh.omega[0], plane.omega[0])) * mesh.radius[0]);
        assert_eq!(
            mesh.history.sphere(0).len(),
            1,
            "one contact at step {steps}"
        );
        let x = mesh.x[0];
        if crossed.is_none() && x[1] < x[0] {
            crossed = Some(steps);
        }
    }
    let x = mesh.x[0];
    println!(
        "mesh vs plane: {steps} steps, crossed the shared edge at step {crossed:?}, end \
         ({:.4}, {:.4}) mm; max |dx| {dx:.3e} m, max |dv| {dv:.3e} m/s",
        x[0] * 1e3,
        x[1] * 1e3
    );
    assert!(crossed.is_some() && x[0] < 20e-3 && x[1] < 20e-3);
    assert!(dx < 1e-12 && dv < 1e-9);
}

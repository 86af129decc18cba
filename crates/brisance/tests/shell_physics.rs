//! Physics checks of the explicit shell module (docs/shell-model.md reports the numbers).
//! Each test states its tolerance and why. Run with `cargo test --release --test shell_physics`.

use brisance::geometry::{add, norm, scale, sub};
use brisance::shell::*;
use brisance::{load_str, Driver, Overrides};

mod shell_support;
use shell_support::*;

/// Test 2: one element in uniaxial stress at 1000 1/s to 20 % true strain (AL-6XN), with and
/// without adiabatic heating, against the independently integrated curve: 1 % (the element
/// integrates with 20,000 steps, the reference with 400,000; both are first-order accurate
/// in the plastic rate, and the lateral inertia is made negligible by mass scaling).
#[test]
fn mjc_uniaxial_stress() {
    let eps_out = [0.005, 0.02, 0.05, 0.1, 0.15, 0.2];
    let rate = 1000.0;
    let (base, _) = preset("AL-6XN").unwrap();
    let mut last = Vec::new();
    for adiabatic in [true, false] {
        let mut m = base.clone();
        if let Material::ModifiedJohnsonCook { adiabatic: a, .. } = &mut m {
            *a = adiabatic;
        }
        let fe = uniaxial_element(&m, rate, &eps_out);
        let rf = reference_curve(&m, rate, &eps_out);
        for (k, eps) in eps_out.iter().enumerate() {
            let (s, syy, t) = fe[k];
            let (sr, tr) = rf[k];
            println!(
                "adiabatic {adiabatic}: eps {eps:.3} element {:.2} MPa (syy {:.2e}), reference {:.2} MPa, \
                 rel {:+.2e}; T {:.2} / {:.2} K",
                s / 1e6,
                syy / 1e6,
                sr / 1e6,
                s / sr - 1.0,
                t,
                tr
            );
            assert!(
                (s / sr - 1.0).abs() < 0.01,
                "{adiabatic} eps {eps}: {s} vs {sr}"
            );
            assert!(syy.abs() < 1e-3 * s.abs());
            assert!((t - tr).abs() <= 0.01 * (tr - 296.0) + 1e-9);
        }
        last.push(fe[eps_out.len() - 1].0);
    }
    // Heating matters more than the tolerance: the test can tell the two apart.
    assert!(last[1] / last[0] - 1.0 > 0.02, "{last:?}");
}

/// Test 2b: large plastic deflection in the membrane regime, where the blast plates of
/// Tables 4 and 6 work. A strip clamped at both ends (half-span L = 100 mm, H = 0.1 mm,
/// free lateral edges: uniaxial tension) is given a uniform transverse velocity V0. For a
/// rigid, perfectly plastic string under its yield tension sigma0 H, hinges run in from
/// the supports at c = sqrt(sigma0 / rho); the strip stops at t = L / c as a triangle with
/// mid-span deflection W = V0 L / c, its kinetic energy all plastic work (Symonds &
/// Mentel 1958; Jones, Structural Impact, chapter 7). Perfectly plastic material, no rate
/// term and no heating; E raised to 2100 GPa so that the elastic energy is small. Within
/// 3 %: the idealisation leaves out the elastic energy (sigma0 / (2 E eps), 1.4 % of the
/// energy at V0 = 0.1 c) and bending (H / W = 1 %), both of which lower W; a tension wrong
/// by 6 % moves W by 3 %. The peak comes at L / c within 5 %, and at least 97 % of the
/// energy ends as plastic work.
#[test]
fn impulsively_loaded_strip_against_the_plastic_string() {
    for v_over_c in [0.1, 0.2] {
        let r = plastic_strip(100, v_over_c, 2100e9);
        println!(
            "strip, V0 = {v_over_c} c: peak deflection {:.4} mm against V0 L / c = {:.4} mm \
             ({:+.2}%), at t = {:.3} L/c; plastic work {:.4} of the initial kinetic energy",
            r.peak * 1e3,
            r.theory * 1e3,
            100.0 * (r.peak / r.theory - 1.0),
            r.t_peak / r.hinge_time,
            r.plastic_fraction
        );
        assert!((r.peak / r.theory - 1.0).abs() < 0.03, "{r:?}");
        assert!((r.t_peak / r.hinge_time - 1.0).abs() < 0.05, "{r:?}");
        assert!(r.plastic_fraction > 0.97, "{r:?}");
    }
    // For the record (no assertion): the mesh, and steel's own modulus, whose larger
    // elastic energy makes the strip overshoot its plastic deflection and ring.
    for (n, e) in [(50, 2100e9), (200, 2100e9), (100, 210e9)] {
        let r = plastic_strip(n, 0.1, e);
        println!(
            "strip, {n} elements, E = {:.0} GPa: peak {:+.2}% against V0 L / c",
            e / 1e9,
            100.0 * (r.peak / r.theory - 1.0)
        );
    }
}

/// Test 3: clamped square plate, a/h = 100, w/h ~ 0.03 (linear), against the Kirchhoff
/// value w = 0.00126 q a^4 / D (Timoshenko & Woinowsky-Krieger, Table 35): within 3 % on the
/// 32x32 mesh (whole-plate counts; transverse shear adds ~0.15 % at a/h = 100 and the
/// coefficient is rounded to three digits, 0.0012653 unrounded), and the meshes converge:
/// the change from 16x16 to 32x32 is below 0.5 % and smaller than from 8x8 to 16x16.
#[test]
fn clamped_plate_under_pressure() {
    let (a, h, q): (f64, f64, f64) = (1.0, 0.01, 5000.0);
    let d = 210e9 * h.powi(3) / (12.0 * (1.0 - 0.09));
    let w_ref = 0.00126 * q * a.powi(4) / d;
    let mut ws = Vec::new();
    for n in [4, 8, 16] {
        let w = clamped_plate_deflection(n, a, h, q);
        println!(
            "clamped plate {}x{}: w = {:.5e} m, reference {:.5e} m, error {:+.2}%, w/h {:.3}",
            2 * n,
            2 * n,
            w,
            w_ref,
            100.0 * (w / w_ref - 1.0),
            w / h
        );
        ws.push(w);
    }
    assert!((ws[2] / w_ref - 1.0).abs() < 0.03, "{ws:?}");
    let (d1, d2) = ((ws[1] / ws[0] - 1.0).abs(), (ws[2] / ws[1] - 1.0).abs());
    assert!(d2 < 0.005 && d2 < d1, "{ws:?}");
}

/// Test 4: a small keyword deck (fixed-width and comma cards, comments, a skipped keyword,
/// an unused node) is read exactly; bad decks give errors that name the file and line.
#[test]
fn keyword_reader() {
    let d = keyword::parse_keyword_deck(DECK, "deck.k").unwrap();
    let m = &d.mesh;
    assert_eq!(d.node_ids, vec![10, 11, 12, 13, 14, 15]);
    assert_eq!(d.element_ids, vec![1, 2]);
    assert_eq!(m.nodes[4], [2.0, 0.0, 0.0]);
    assert_eq!(m.quads, vec![[0, 1, 2, 3], [1, 4, 5, 2]]);
    assert!(m.thickness.iter().all(|t| (t - 0.0055).abs() < 1e-15));
    assert!(ShellPart::new(m.clone(), steel(), 5, 0.1).is_ok());
    let bad = DECK.replace("2,7,11,14,15,12", "2,7,11,14,16,12");
    let e = parse_keyword(&bad, "deck.k").unwrap_err();
    println!("{e}");
    assert!(
        e.starts_with("deck.k:26:") && e.contains("unknown node id 16"),
        "{e}"
    );
    let tri = DECK.replace("2,7,11,14,15,12", "2,7,11,14,15,15");
    let e = parse_keyword(&tri, "deck.k").unwrap_err();
    println!("{e}");
    assert!(e.starts_with("deck.k:26:") && e.contains("triangle"), "{e}");
    let twisted = DECK.replace("2,7,11,14,15,12", "2,7,11,15,14,12");
    let e = parse_keyword(&twisted, "deck.k").unwrap_err();
    println!("{e}");
    assert!(
        e.starts_with("deck.k:26:") && e.contains("degenerate"),
        "{e}"
    );
    let nosec = DECK.replace(
        "         7         3         1",
        "         7         4         1",
    );
    let e = parse_keyword(&nosec, "deck.k").unwrap_err();
    println!("{e}");
    assert!(e.starts_with("deck.k:8:") && e.contains("section 4"), "{e}");
    let badnum = DECK.replace("      12             1.0", "      12             1.x");
    let e = parse_keyword(&badnum, "deck.k").unwrap_err();
    println!("{e}");
    assert!(e.starts_with("deck.k:18:"), "{e}");
}

/// Test 4b: ids are unique. A second *SECTION_SHELL with the id of the first (which would
/// give the elements its thickness, ten times the first's), a second element and a second
/// node with an id already used are refused, with the file, the line of the second one, the
/// id and the line of the first.
#[test]
fn keyword_reader_refuses_duplicate_ids() {
    let cases = [
        (
            DECK.replace(
                "*NODE\n",
                "*SECTION_SHELL\n         3         2    0.8333         5\n     0.055\n*NODE\n",
            ),
            "deck.k:15: section 3 is defined twice (first on line 11)",
        ),
        (
            DECK.replace("2,7,11,14,15,12", "1,7,11,14,15,12"),
            "deck.k:26: element 1 is defined twice (first on line 25)",
        ),
        (
            DECK.replace("      99            50.0", "      12            50.0"),
            "deck.k:22: node 12 is defined twice (first on line 18)",
        ),
        (
            DECK.replace(
                "*SECTION_SHELL\n",
                "*PART\nsecond\n         7         3         1\n*SECTION_SHELL\n",
            ),
            "deck.k:11: part 7 is defined twice (first on line 8)",
        ),
    ];
    for (deck, want) in cases {
        let e = parse_keyword(&deck, "deck.k").unwrap_err();
        println!("{e}");
        assert_eq!(e, want);
    }
}

/// Test 4c: the file is read as bytes. Latin-1 text (not UTF-8) in a comment, the title, a
/// part heading and the title card of a skipped keyword leaves the deck as it was; a
/// non-UTF-8 byte in a card the reader reads is refused with the file, line and column. A
/// folder and a missing file are told apart.
#[test]
fn keyword_reader_bytes_and_paths() {
    let latin1 = DECK
        .replace("$ a comment", "$ Bl\u{e9}ch, sch\u{f6}n")
        .replace("plate part", "Platte \u{fc}ber dem Rahmen")
        .replace("fixed and comma forms", "fix und Komma, \u{a7} 3")
        .replace("*MAT_ELASTIC\n", "*MAT_ELASTIC_TITLE\nSt\u{e4}hle\n");
    // Each of these characters is one byte in Latin-1 (U+0080..U+00FF).
    let bytes: Vec<u8> = latin1.chars().map(|ch| ch as u32 as u8).collect();
    assert!(std::str::from_utf8(&bytes).is_err());
    let want = keyword::parse_keyword_deck(DECK, "deck.k").unwrap();
    assert_eq!(
        keyword::parse_keyword_bytes(&bytes, "deck.k").unwrap(),
        want
    );

    let dir = std::env::temp_dir().join(format!("brisance-keyword-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("latin1.k");
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(keyword::read_keyword_deck(&path).unwrap(), want);
    assert_eq!(read_keyword(&path).unwrap(), want.mesh);

    let mut bad = bytes.clone();
    let at = bad.windows(4).position(|w| w == b"1.0 ").unwrap() + 3;
    bad[at] = 0xB0; // a degree sign in Latin-1, in node 11's card (line 17)
    let e = keyword::parse_keyword_bytes(&bad, "deck.k").unwrap_err();
    println!("{e}");
    assert!(
        e.starts_with("deck.k:17: byte 0xB0 at column 25 is not UTF-8"),
        "{e}"
    );

    let e = read_keyword(&dir).unwrap_err();
    println!("{e}");
    assert_eq!(
        e,
        format!("{}: is a folder, not a keyword file", dir.display())
    );
    let missing = dir.join("missing.k");
    let e = read_keyword(&missing).unwrap_err();
    println!("{e}");
    assert_eq!(e, format!("{}: not found", missing.display()));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Test 5: a free plate under external forces for some steps: the momentum change equals
/// sum F dt to 1e-12 relative (internal forces of each element sum to zero up to rounding).
#[test]
fn momentum_balance() {
    let (mesh, _) = generate_plate([0.1, 0.2, 0.3], 1, [0.4, 0.3], None, [8, 6], 0.004);
    let (mat, _) = preset("Weldox-700E").unwrap();
    let mut part = ShellPart::new(mesh, mat, 5, 0.1).unwrap();
    let dt = part.stable_dt();
    let nn = part.nodes();
    let mut impulse = [0.0; 3];
    let mut f = vec![[0.0; 3]; nn];
    for k in 0..400 {
        f.iter_mut().for_each(|v| *v = [0.0; 3]);
        if k < 200 {
            // Strong enough to yield the plate near the loaded nodes.
            f[3] = [2e4, -1e4, 3e4];
            f[nn / 2] = [-5e3, 4e4, 1e4];
            part.add_pressure(5e5, &mut f);
        }
        for v in &f {
            impulse = add(impulse, scale(*v, dt));
        }
        part.step(dt, &f);
    }
    let p = part.momentum();
    let err = norm(sub(p, impulse)) / norm(impulse);
    println!(
        "momentum: |p - sum F dt| / |sum F dt| = {err:.2e}, max plastic strain {:.3}",
        part.element_plastic_strain()
            .iter()
            .cloned()
            .fold(0.0, f64::max)
    );
    assert!(err < 1e-12, "{err}");
    assert!(part.element_plastic_strain().iter().any(|e| *e > 0.0));
    // Energy balance of the same plastic run: 1 % of the external work (the kinetic energy
    // is at the half step; hourglass and plastic work included).
    let e = part.energies();
    println!(
        "energy balance: external {:.4e} J, kinetic {:.4e}, internal {:.4e} (plastic {:.4e}), \
         hourglass {:.3e}: imbalance {:.2e} relative",
        e.external_work,
        e.kinetic,
        e.internal,
        e.plastic_work,
        e.hourglass,
        e.balance() / e.external_work
    );
    assert!(e.balance().abs() < 0.01 * e.external_work);
}

/// Test 6: a free elastic plate (a/h = 50) vibrating with a smooth initial velocity field
/// (saddle and twist shapes, consistent rotations) keeps kinetic + internal + hourglass
/// energy within 0.1 % over about 19 periods of its lowest mode (335 Hz; measured 3e-5,
/// tighter than the 1 % asked for); so does a plate spinning about its normal through 60
/// degrees while it vibrates (objectivity).
#[test]
fn energy_conservation() {
    let a = 0.2;
    let (mesh, _) = generate_plate([0.0; 3], 2, [a, a], None, [10, 10], 0.004);
    let mut part = ShellPart::new(mesh, steel(), 5, 0.1).unwrap();
    let s = 2.0 / a;
    let v0 = 1.0;
    for i in 0..part.nodes() {
        let [x, y, _] = part.x[i];
        let (u, w) = (x * s, y * s);
        part.v[i] = [0.0, 0.0, v0 * (u * u - w * w + 0.5 * u * w)];
        // theta_x = d vz / dy, theta_y = -d vz / dx
        part.omega[i] = [
            v0 * s * (-2.0 * w + 0.5 * u),
            -v0 * s * (2.0 * u + 0.5 * w),
            0.0,
        ];
    }
    let (dev, t) = vibrate(&mut part, 20_000);
    println!(
        "vibrating free plate: max energy deviation {:.3e} relative over {:.2} ms",
        dev,
        t * 1e3
    );
    assert!(dev < 1e-3, "{dev}");
    // Spinning: rigid rotation about z at 60 rad/s (about 60 degrees here) plus vibration.
    let (mesh, _) = generate_plate([0.0; 3], 2, [a, a], None, [10, 10], 0.004);
    let mut part = ShellPart::new(mesh, steel(), 5, 0.1).unwrap();
    let spin = 60.0;
    for i in 0..part.nodes() {
        let [x, y, _] = part.x[i];
        let (u, w) = (x * s, y * s);
        part.v[i] = [-spin * y, spin * x, v0 * (u * u - w * w)];
        part.omega[i] = [-v0 * s * 2.0 * w, -v0 * s * 2.0 * u, spin];
    }
    let (dev, t) = vibrate(&mut part, 6_000);
    let c = part.x[part.nodes() - 1];
    let turned = c[1].atan2(c[0]) - std::f64::consts::FRAC_PI_4;
    println!(
        "spinning plate: max energy deviation {:.3e} relative over {:.2} ms, turned {:.1} deg",
        dev,
        t * 1e3,
        turned.to_degrees()
    );
    assert!(dev < 1e-3, "{dev}");
    assert!(turned.to_degrees() > 45.0);
}

/// Test 7: positions, velocities, stresses and internal forces are bitwise identical after
/// 300 plastic steps with rayon pools of 1 and 2 threads; a checkpoint (bincode) round trip
/// continues bitwise identically too.
#[test]
fn determinism_and_checkpoint() {
    let mut a = determinism_run(1);
    let mut b = determinism_run(2);
    assert!(
        a.element_plastic_strain()
            .iter()
            .cloned()
            .fold(0.0, f64::max)
            > 0.01
    );
    let bits = |p: &mut ShellPart| -> Vec<u64> {
        let mut v: Vec<u64> = Vec::new();
        for x in p.x.iter().chain(&p.v).chain(&p.omega) {
            v.extend(x.iter().map(|c| c.to_bits()));
        }
        for q in &p.points {
            v.extend(q.stress.iter().map(|c| c.to_bits()));
            v.push(q.temperature.to_bits());
        }
        for f in p.internal_forces() {
            v.extend(f.iter().map(|c| c.to_bits()));
        }
        v.push(p.energies().internal.to_bits());
        v
    };
    let (ba, bb) = (bits(&mut a), bits(&mut b));
    assert_eq!(ba.len(), bb.len());
    let differ = ba.iter().zip(&bb).filter(|(x, y)| x != y).count();
    println!(
        "determinism: {differ} of {} values differ between 1 and 2 threads",
        ba.len()
    );
    assert_eq!(differ, 0);
    // Checkpoint round trip.
    let bytes = bincode::serialize(&a).unwrap();
    let mut c: ShellPart = bincode::deserialize(&bytes).unwrap();
    let dt = a.stable_dt();
    for p in [&mut a, &mut c] {
        for _ in 0..20 {
            let mut f = vec![[0.0; 3]; p.nodes()];
            p.add_pressure(3e7, &mut f);
            p.step(dt, &f);
        }
    }
    assert_eq!(bits(&mut a), bits(&mut c));
}

/// Test 8: the step size may change from step to step.
/// (a) A clamped elastic plate (quarter model, 10x10, a/h = 120) vibrating freely in a
/// smooth shape (vz ~ cos^2 cos^2, with the consistent rotations) is stepped with a step
/// size that varies smoothly between 0.5 and 1 times the stable step (period ~125 steps).
/// Kinetic + internal + hourglass energy (the kinetic energy averaged over the half steps
/// either side) must stay within 1e-4 over 10,000 steps, about 5 periods (measured 1.4e-5:
/// the velocity update spans (last step + step) / 2; over the new step alone the
/// velocities lag or lead by half the change and the energy wanders by 6e-4).
/// (b) A free flat plate under a uniform pressure accelerates rigidly; with step sizes
/// drawn between 0.3 and 1 times the stable step the momentum must equal the sum of the
/// impulses f dt to 1e-12, and kinetic energy minus the work of the load must vanish to
/// 1e-12 of the work (the work is measured with the mean velocity of each update, the
/// measure consistent with a half-step kinetic energy; f . dx is off by -4e-3 here).
#[test]
fn variable_step_size() {
    let (n, h, half) = (10, 0.0034, 0.203);
    let (mesh, clamped) = generate_plate_rect(
        [0.0, 0.0],
        [half + half / n as f64; 2],
        0.0,
        2,
        Some(([0.0, 0.0], [half, half])),
        [n, n],
        h,
    )
    .unwrap();
    let mut part = ShellPart::new(mesh, steel(), 5, 0.1).unwrap();
    for (i, c) in clamped.iter().enumerate() {
        if *c {
            part.fix(i, [true; 6]);
        }
    }
    part.symmetry_plane(0, 0.0, 1e-9);
    part.symmetry_plane(1, 0.0, 1e-9);
    let k = std::f64::consts::FRAC_PI_2 / half;
    for i in 0..part.nodes() {
        let [x, y, _] = part.x[i];
        let (cx, cy, sx, sy) = ((k * x).cos(), (k * y).cos(), (k * x).sin(), (k * y).sin());
        let f = part.fixed[i];
        // vz = cos^2(kx) cos^2(ky) (zero slope at the clamped edge), theta_x = d vz / dy,
        // theta_y = -d vz / dx
        if !f[2] {
            part.v[i][2] = cx * cx * cy * cy;
        }
        if !f[3] {
            part.omega[i][0] = -2.0 * k * cx * cx * cy * sy;
        }
        if !f[4] {
            part.omega[i][1] = 2.0 * k * cx * sx * cy * cy;
        }
    }
    let dt0 = part.stable_dt();
    let e0 = part.energies().kinetic;
    let (mut ke_prev, mut ie_prev) = (e0, 0.0);
    let mut dev: f64 = 0.0;
    for s in 0..10_000 {
        let dt = dt0 * (0.75 + 0.25 * (s as f64 / 20.0).sin());
        part.step(dt, &[]);
        let e = part.energies();
        dev = dev.max((0.5 * (ke_prev + e.kinetic) + ie_prev - e0).abs() / e0);
        ke_prev = e.kinetic;
        ie_prev = e.internal + e.hourglass;
    }
    println!(
        "variable steps, clamped plate: max energy deviation {dev:.2e} over {:.1} ms",
        part.time * 1e3
    );
    assert!(dev < 1e-4, "{dev}");

    let (mesh, _) = generate_plate([0.0; 3], 2, [0.3, 0.2], None, [6, 4], 0.004);
    let mut part = ShellPart::new(mesh, steel(), 3, 0.1).unwrap();
    let dt0 = part.stable_dt();
    let mut f = vec![[0.0; 3]; part.nodes()];
    let mut impulse = [0.0; 3];
    let mut r: u64 = 12345;
    for _ in 0..300 {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let dt = dt0 * (0.3 + 0.7 * (r >> 11) as f64 / (1u64 << 53) as f64);
        f.iter_mut().for_each(|v| *v = [0.0; 3]);
        part.add_pressure(2e5, &mut f);
        for v in &f {
            impulse = add(impulse, scale(*v, dt));
        }
        part.step(dt, &f);
    }
    let dp = norm(sub(part.momentum(), impulse)) / norm(impulse);
    let e = part.energies();
    let imbalance = (e.kinetic + e.internal + e.hourglass - e.external_work) / e.external_work;
    println!(
        "variable steps, rigid acceleration: momentum - impulse {dp:.2e} relative, kinetic - \
         work {imbalance:.2e} of the work"
    );
    assert!(dp < 1e-12, "{dp}");
    assert!(imbalance.abs() < 1e-12, "{imbalance}");
}

/// Test 9: a clamped elastic plate (quarter model, 406 mm window, 3.4 mm steel, 25x25)
/// loaded by a 0.5 MPa pulse for 0.1 ms and then left free, undamped, in the run schedule
/// (Driver: the plate's own stable step, histories every 0.1 ms) for 20 ms, about 4 periods
/// of its motion (5.1 ms: at w/h up to 0.9 the membrane stiffens the plate; the lowest
/// linear mode, 5.69 ms, is test 9b's): after the pulse the stored energy (kinetic +
/// internal + hourglass) must stay within 1 % of the work of the load (measured 2e-3 at
/// most, an oscillation about zero: the kinetic energy is at the half step), its mean over
/// the last 5 ms within 1e-3 of the mean over the first 5 ms after the pulse (no growth;
/// measured ~1e-5), and the ledger check of the run must pass. This caught the schedule's
/// step size jumping from step to step (a step split in two by a rounding error, a short
/// step before each output time, velocities updated over the new step alone): the highest
/// modes, which the clamped edge excites, gained energy without bound and the run stopped
/// unstable at 0.4 ms.
#[test]
fn clamped_plate_free_vibration() {
    let case = load_str(CLAMPED_PLATE, "clamped_plate.toml", &Overrides::default()).unwrap();
    let mut d = Driver::new(&case).unwrap();
    let r = d.run(&mut |_| {});
    let cols = &d.hist.energy_columns;
    let col = |n: &str| 1 + cols.iter().position(|c| c == n).unwrap();
    let (ck, ci, ch, cw) = (
        col("plate_kinetic_J"),
        col("plate_internal_J"),
        col("plate_hourglass_J"),
        col("plate_load_work_J"),
    );
    // Stored energy over the work of the load, minus 1, at each history time after the
    // pulse.
    let rel: Vec<f64> = d
        .hist
        .energy_rows
        .iter()
        .filter(|row| row[0] >= 2e-4)
        .map(|row| (row[ck] + row[ci] + row[ch]) / row[cw] - 1.0)
        .collect();
    let w = d.hist.energy_rows.last().map_or(0.0, |row| row[cw]);
    let dev = rel.iter().fold(0.0, |a: f64, r| a.max(r.abs()));
    // Drift: the mean over the last 5 ms against the mean over the first 5 ms.
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len().max(1) as f64;
    let q = rel.len() / 4;
    let drift = mean(&rel[rel.len() - q..]) - mean(&rel[..q]);
    let t = d.sim.t();
    println!(
        "clamped plate, free vibration: t = {:.1} ms, load work {w:.4e} J, stored energy \
         within {dev:.2e} of it after the pulse (drift of the mean {drift:+.2e}), max ledger \
         residual {:.2e}",
        t * 1e3,
        d.hist.max_ledger_residual
    );
    r.unwrap();
    assert!(t >= 20e-3 * (1.0 - 1e-9), "{t}");
    assert!(dev < 0.01 && drift.abs() < 1e-3, "{dev} {drift}");

    // For the record (not asserted): at this amplitude (w/h up to 0.9) the membrane
    // stiffens the plate and its motion is faster than the lowest linear mode (test 9b).
    let period = fitted_period(&centre_deflection(&d), 5.7e-3);
    println!(
        "clamped plate, 0.5 MPa: period {:.3} ms ({:+.1}% against the lowest linear mode)",
        period * 1e3,
        100.0 * (period / kirchhoff_period() - 1.0)
    );
}

/// Test 9b: the lowest mode of test 9's plate. The same run with a pulse a hundredth as
/// strong (w/h 0.01: linear) on a 12x12 mesh: the period of the centre's deflection (the
/// sinusoid fitted to its history after the pulse) within 1 % of the Kirchhoff value for a
/// clamped square plate, omega a^2 sqrt(rho h / D) = 35.99 (Leissa 1969, NASA SP-160,
/// section 4.3), 5.686 ms. The 1 %: the inflated rotary inertia slows a bending wave of 20
/// elements per wavelength by 0.6 % (docs/shell-model.md section 5; the mode's wavelength,
/// about the window, has 24 elements here), transverse shear lowers the frequency by less
/// than 0.1 % at a/h = 119, and the fit is good to about 0.1 %. Measured with 8x8, 12x12,
/// 16x16 and 25x25: +0.42 %, +0.15 %, +0.04 %, -0.01 %; with 0.05 MPa (w/h 0.1) the
/// membrane already shortens the period by 0.14 %. A fit, not the zero crossings: the
/// uniform load also excites the symmetric modes (1,3)+(3,1) at 3.7 times the frequency,
/// which move single crossings by up to 7 % of a period.
#[test]
fn clamped_plate_lowest_mode() {
    let text = CLAMPED_PLATE
        .replace("\"0.5 MPa\"", "\"0.005 MPa\"")
        .replace("elements = [25, 25]", "elements = [12, 12]");
    assert!(text.contains("0.005 MPa") && text.contains("[12, 12]"));
    let case = load_str(&text, "clamped_plate.toml", &Overrides::default()).unwrap();
    let mut d = Driver::new(&case).unwrap();
    d.run(&mut |_| {}).unwrap();
    let w = centre_deflection(&d);
    let peak = w.iter().fold(0.0, |a: f64, p| a.max(p.1.abs()));
    let period = fitted_period(&w, 5.7e-3);
    let t_ref = kirchhoff_period();
    println!(
        "clamped plate, lowest mode: period {:.4} ms, Kirchhoff {:.4} ms ({:+.2}%), w/h {:.3}",
        period * 1e3,
        t_ref * 1e3,
        100.0 * (period / t_ref - 1.0),
        peak / 3.4e-3
    );
    assert!(peak < 0.02 * 3.4e-3, "{peak}");
    assert!((period / t_ref - 1.0).abs() < 0.01, "{period} {t_ref}");
}

/// Period of the lowest mode of the 406 mm clamped square plate of test 9 (3.4 mm,
/// E = 195 GPa, nu = 0.3, rho = 8060): 2 pi a^2 / (35.99 sqrt(D / (rho h))).
fn kirchhoff_period() -> f64 {
    let (e, nu, rho, h, a): (f64, f64, f64, f64, f64) = (195e9, 0.3, 8060.0, 3.4e-3, 0.406);
    let stiffness = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    2.0 * std::f64::consts::PI * a * a / (35.99 * (stiffness / (rho * h)).sqrt())
}

/// (t, deflection) of the plate's centre point after the pulse (from 0.2 ms).
fn centre_deflection(d: &Driver) -> Vec<(f64, f64)> {
    let cols = brisance::output::part_file_columns(&d.sim, "nodes.csv");
    let c = cols.iter().position(|c| c == "plate_deflection_m").unwrap();
    d.hist
        .part_file_rows("nodes.csv")
        .iter()
        .filter(|row| row[0] >= 2e-4)
        .map(|row| (row[0], row[c]))
        .collect()
}

/// The period of the sinusoid (amplitude, phase and offset free) that fits the history
/// `w` = (t, w) best in least squares, searched within 30 % of `guess`, to 1e-4 relative.
fn fitted_period(w: &[(f64, f64)], guess: f64) -> f64 {
    let residual = |omega: f64| {
        // Normal equations of w ~ c0 cos + c1 sin + c2, solved by Cramer's rule.
        let mut m = [[0.0; 3]; 3];
        let mut r = [0.0; 3];
        let mut ww = 0.0;
        for &(t, y) in w {
            let b = [(omega * t).cos(), (omega * t).sin(), 1.0];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += b[i] * b[j];
                }
                r[i] += b[i] * y;
            }
            ww += y * y;
        }
        let det = |m: &[[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(&m);
        let mut fitted = 0.0;
        for k in 0..3 {
            let mut mk = m;
            for i in 0..3 {
                mk[i][k] = r[i];
            }
            fitted += det(&mk) / d * r[k];
        }
        ww - fitted
    };
    let omega0 = 2.0 * std::f64::consts::PI / guess;
    let best = (0..=6000)
        .map(|k| omega0 * (0.7 + 1e-4 * k as f64))
        .map(|om| (residual(om), om))
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
    2.0 * std::f64::consts::PI / best.1
}

const CLAMPED_PLATE: &str = r#"
[run]
end_time = "20 ms"
[domain]
min = [0, 0, -0.1]
max = [0.3, 0.3, 0.1]
[[shells]]
name = "plate"
thickness = "3.4 mm"
material = { model = "elastic", density = 8060, youngs_modulus = "195 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0, min = [0, 0], max = ["211.12 mm", "211.12 mm"], window_min = [0, 0], window_max = ["203 mm", "203 mm"], elements = [25, 25] }
pressure = { value = "0.5 MPa", curve = [[0, 1], [1e-4, 1], [1.01e-4, 0]] }
points = [{ name = "centre", position = [0, 0, 0] }]
[[shells.constraints]]
region = { shape = "box", min = [-0.001, -0.001, -0.001], max = [0.0, 0.3, 0.001] }
fix = "symmetry_x"
[[shells.constraints]]
region = { shape = "box", min = [-0.001, -0.001, -0.001], max = [0.3, 0.0, 0.001] }
fix = "symmetry_y"
[output]
history_interval = "0.1 ms"
vtk = false
"#;

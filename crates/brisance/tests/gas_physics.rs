//! Physics acceptance of the gas solver: each test states the reference value, its source
//! and the tolerance with its reason.

use brisance::case::{load_file, load_str, Case, Overrides};
use brisance::Driver as Simulation;
use std::path::PathBuf;

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
}

fn overrides(set: &[&str]) -> Overrides {
    Overrides {
        set: set.iter().map(|s| s.to_string()).collect(),
        resolution: None,
    }
}

fn run(case: &Case) -> Simulation {
    let mut sim = Simulation::new(case).expect("setup");
    sim.run(&mut |_| {}).expect("run");
    sim
}

/// A named column of a history (`energy`, `sensors` or `front`), as `energy.csv` names it.
fn column(sim: &Simulation, history: &str, name: &str) -> Vec<f64> {
    let (cols, rows) = match history {
        "energy" => (
            brisance::output::energy_columns(&sim.hist),
            &sim.hist.energy_rows,
        ),
        "sensors" => (
            brisance::output::sensor_columns(&sim.sim.model),
            &sim.hist.sensor_rows,
        ),
        _ => (brisance::output::front_columns(), &sim.hist.front_rows),
    };
    let k = cols
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {cols:?}"));
    rows.iter().map(|r| r[k]).collect()
}

/// Abramowitz & Stegun 7.1.26, |error| < 1.5e-7: far below the KS resolution used here.
fn erf(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.3275911 * x);
    let y = 1.0
        - (((((1.061405429 * t - 1.453152027) * t) + 1.421413741) * t - 0.284496736) * t
            + 0.254829592)
            * t
            * (-x * x).exp();
    s * y
}

const AIR_BOX: &str = r#"
[run]
end_time = "0.3 ms"
seed = 7
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }
[air]
preset = "air"
n_particles = 100000
[[sensors]]
name = "x_min"
wall = "domain.x_min"
[[sensors]]
name = "x_max"
wall = "domain.x_max"
[[sensors]]
name = "y_min"
wall = "domain.y_min"
[[sensors]]
name = "y_max"
wall = "domain.y_max"
[[sensors]]
name = "z_min"
wall = "domain.z_min"
[[sensors]]
name = "z_max"
wall = "domain.z_max"
[output]
history_interval = "10 us"
vtk = false
"#;

/// Air at rest in a closed reflecting box, 1e5 particles (issue acceptance 1):
/// - wall pressure from the sensors equals (gamma-1)E/V = 0.1 MPa within 2%
///   (shot noise of ~3e5 wall hits is 0.2%);
/// - translational fraction 0.60 within 1% (fluctuation of the sum of 1e5 energies: 0.3%);
/// - velocity components pass a Kolmogorov-Smirnov test against the Maxwellian of the
///   measured temperature at the 1% level;
/// - the collision rate equals hard-sphere kinetic theory, n^2 sigma <g> V / 2 with
///   <g> = 4 sqrt(kT/(pi m)), within 2%: partners chosen in cells miss no collisions.
#[test]
fn air_at_rest_in_closed_box() {
    let case = load_str(AIR_BOX, "air_box.toml", &Overrides::default()).unwrap();
    let sim = run(&case);
    let p0 = 0.4 * 0.25e6;
    let t_end = sim.sim.t();
    let impulse: f64 = sim.sim.state.sensor_impulse.iter().sum();
    let area: f64 = sim.sim.model.sensors.iter().map(|s| s.area).sum();
    let p = impulse / (area * t_end);
    assert!(
        (p / p0 - 1.0).abs() < 0.02,
        "wall pressure {p:.5e} Pa against {p0:.5e} Pa"
    );

    let (et, es) = sim.sim.gas().energies(&sim.sim.model.species);
    let xi = et[0] / (et[0] + es[0]);
    assert!((xi / 0.6 - 1.0).abs() < 0.01, "translational fraction {xi}");

    let m = sim.sim.model.species[0].mass;
    let n = sim.sim.gas().state.particles.len() as f64;
    let sigma2 = 2.0 * et[0] / (3.0 * n * m);
    let mut comps: Vec<f64> = sim
        .sim
        .gas()
        .state
        .particles
        .vel
        .iter()
        .flat_map(|v| v.iter().copied())
        .collect();
    comps.sort_by(|a, b| a.total_cmp(b));
    let nn = comps.len() as f64;
    let mut d: f64 = 0.0;
    for (i, v) in comps.iter().enumerate() {
        let cdf = 0.5 * (1.0 + erf(v / (2.0 * sigma2).sqrt()));
        d = d
            .max((cdf - i as f64 / nn).abs())
            .max((cdf - (i + 1) as f64 / nn).abs());
    }
    let critical = 1.628 / nn.sqrt(); // KS, alpha = 0.01
    assert!(
        d < critical,
        "KS distance {d:.2e} >= {critical:.2e}: not Maxwellian"
    );

    // kinetic-theory collision rate of the air's hard-sphere cross-section
    let dia = sim.sim.model.species[0].diameter;
    let vol = 1e-3;
    let kt = m * sigma2;
    let g_mean = 4.0 * (kt / (std::f64::consts::PI * m)).sqrt();
    let rate = 0.5 * (n / vol).powi(2) * std::f64::consts::PI * dia * dia * g_mean * vol;
    let measured = sim.sim.gas().state.collisions as f64 / t_end;
    eprintln!(
        "closed box: p/p0 = {:.4}, xi = {xi:.5}, KS D = {d:.2e} (critical {critical:.2e}), collision rate / theory = {:.4}, steps {}",
        p / p0,
        measured / rate,
        sim.sim.step()
    );
    assert!(
        (measured / rate - 1.0).abs() < 0.02,
        "collision rate {measured:.4e}/s against kinetic theory {rate:.4e}/s"
    );
}

/// The collision rate does not depend on the step: halving the cell Courant number (twice
/// the steps) gives the same count within its shot noise (4 sigma).
#[test]
fn collision_count_independent_of_step() {
    let small = AIR_BOX
        .replace("n_particles = 100000", "n_particles = 20000")
        .replace("end_time = \"0.3 ms\"", "end_time = \"0.2 ms\"");
    let a = run(&load_str(&small, "a.toml", &overrides(&["run.cell_courant=0.5"])).unwrap());
    let b = run(&load_str(&small, "b.toml", &overrides(&["run.cell_courant=0.2"])).unwrap());
    assert!(b.sim.step() > 2 * a.sim.step());
    let (ca, cb) = (
        a.sim.gas().state.collisions as f64,
        b.sim.gas().state.collisions as f64,
    );
    let sigma = ca.sqrt() + cb.sqrt();
    assert!(
        (ca - cb).abs() < 4.0 * sigma,
        "collisions {ca} ({} steps) vs {cb} ({} steps)",
        a.sim.step(),
        b.sim.step()
    );
}

/// The seed's Figure 1 (issue acceptance 2): TNT in a rigid sphere with air.
/// - total energy constant within 0.1% after the burn (the rules conserve it exactly);
/// - CPM: translational energy constant within 2% after the burn;
/// - PBM: rises clearly above that level (more than the 2% band) after detonation and
///   returns to within 3% of it (mean over 60-100 us, after several wall transits).
#[test]
fn closed_vessel_cpm_constant_pbm_rises_and_returns() {
    let set = ["charges.0.n_particles=20000", "output.vtk=false"];
    let cpm_case = load_file(
        &example("closed_vessel_tnt.toml"),
        &overrides(&[&set[..], &["gas.model=cpm"]].concat()),
    )
    .unwrap();
    let pbm_case = load_file(&example("closed_vessel_tnt.toml"), &overrides(&set)).unwrap();
    let burn = 0.010 / 6930.0;
    let cpm = run(&cpm_case);
    let pbm = run(&pbm_case);
    for sim in [&cpm, &pbm] {
        let t = column(sim, "energy", "time_s");
        let e = column(sim, "energy", "total_J");
        let after: Vec<f64> = t
            .iter()
            .zip(&e)
            .filter(|(t, _)| **t > 2.0 * burn)
            .map(|(_, e)| *e)
            .collect();
        let e0 = after[0];
        for x in &after {
            assert!(
                (x / e0 - 1.0).abs() < 1e-3,
                "total energy drifted: {x} vs {e0}"
            );
        }
        assert!(
            sim.hist.max_ledger_residual < 1e-10,
            "ledger residual {}",
            sim.hist.max_ledger_residual
        );
    }
    let series = |sim: &Simulation| -> Vec<(f64, f64)> {
        column(sim, "energy", "time_s")
            .into_iter()
            .zip(column(sim, "energy", "translational_J"))
            .filter(|(t, _)| *t > 2.0 * burn)
            .collect()
    };
    let c = series(&cpm);
    let level = c.iter().map(|x| x.1).sum::<f64>() / c.len() as f64;
    for (t, x) in &c {
        assert!(
            (x / level - 1.0).abs() < 0.02,
            "CPM translational energy {x} at {t} s off its level {level}"
        );
    }
    let p = series(&pbm);
    let peak = p.iter().map(|x| x.1).fold(0.0, f64::max);
    assert!(
        peak > 1.02 * level,
        "PBM peak {peak} does not rise above the CPM level {level}"
    );
    let late: Vec<f64> = p.iter().filter(|(t, _)| *t >= 60e-6).map(|x| x.1).collect();
    let late_mean = late.iter().sum::<f64>() / late.len() as f64;
    let cmax = c
        .iter()
        .map(|x| (x.1 / level - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "closed vessel: CPM level {level:.1} J (max deviation {:.2}%), PBM peak {peak:.1} J ({:.3} of level), PBM 60-100 us mean {late_mean:.1} J ({:+.2}% of level)",
        100.0 * cmax,
        peak / level,
        100.0 * (late_mean / level - 1.0)
    );
    assert!(
        (late_mean / level - 1.0).abs() < 0.03,
        "PBM late mean {late_mean} vs CPM level {level}"
    );
    assert!(
        peak > 1.2 * late_mean,
        "PBM rise {peak} not clearly above its return level {late_mean}"
    );
}

/// Front of the 15 kg TNT free-air case at 0.4 ms (issue acceptance 3), at the resolution
/// the example ships with. Reference: Kingery-Bulmash 1.27 m from the centre, +-10%.
/// A real shock: peak air density behind the front at least 3 rho0, and 99% of the
/// explosive mass inside the front. CPM-A lags PBM by 20-35% in travel from the charge
/// surface (seed: 80 cm against 113 cm, a 29% lag).
#[test]
fn free_air_front_at_shipped_resolution() {
    let at = |sim: &Simulation, t: f64| -> Vec<f64> {
        sim.hist
            .front_rows
            .iter()
            .find(|r| (r[0] - t).abs() < 1e-12)
            .cloned()
            .expect("front row at 0.4 ms")
    };
    let pbm = run(&load_file(
        &example("free_air_tnt_15kg.toml"),
        &overrides(&["output.vtk=false", "run.end_time=0.4e-3"]),
    )
    .unwrap());
    let f = at(&pbm, 0.4e-3);
    let (radius, peak, he99) = (f[1], f[2], f[3]);
    assert!(
        (1.143..=1.397).contains(&radius),
        "PBM front {radius} m outside 1.27 m +- 10%"
    );
    assert!(
        peak >= 3.0 * 1.275,
        "peak air density {peak} kg/m^3 below 3 rho0"
    );
    assert!(
        he99 < radius,
        "99% explosive radius {he99} m not inside the front {radius} m"
    );

    let cpm = run(&load_file(
        &example("free_air_tnt_15kg.toml"),
        &overrides(&["output.vtk=false", "run.end_time=0.4e-3", "gas.model=cpm"]),
    )
    .unwrap());
    let rc = 0.13003;
    let lag = 1.0 - (at(&cpm, 0.4e-3)[1] - rc) / (radius - rc);
    eprintln!("free air 0.4 ms: PBM front {radius} m, peak air density {:.2} rho0, HE99 {he99:.3} m; CPM front {} m, lag {lag:.3}", peak / 1.275, at(&cpm, 0.4e-3)[1]);
    assert!((0.20..=0.35).contains(&lag), "CPM lag {lag} outside 20-35%");
}

/// Co-volume of the products (docs/validation/closed-vessel.md, case A0): a closed box of TNT products at rest, all
/// detonated at once. The wall pressure must equal Noble-Abel, p = (gamma-1) rho e /
/// (1 - b rho/rho0), at the density of the bulk (the interior, where the wall layer of
/// a dense gas, with the contact density p/kT, has no effect): within 3% at rho/rho0 = 0.5,
/// 0.25 and 0.1 (co-volume share of the pressure 23%, 15%, 6%), and within 5% at rho0 (60%),
/// where the bulk-density estimate alone is uncertain by 1.2% and the step-size limit of the
/// collisions leaves a measured +4% (docs/gas-model.md). Cells of three mean spacings, as the
/// products have in a blast run, where a charge's cells hold hundreds of particles.
#[test]
fn products_follow_noble_abel() {
    for (ratio, n, tolerance) in [
        (1.0f64, 60_000u64, 0.05),
        (0.5, 60_000, 0.03),
        (0.25, 60_000, 0.03),
        (0.1, 60_000, 0.03),
    ] {
        let l = 0.05 / ratio.cbrt();
        let text = format!(
            r#"
[run]
end_time = "15 us"
[domain]
min = [0, 0, 0]
max = [{l}, {l}, {l}]
faces = {{ x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }}
[[charges]]
explosive = "TNT"
density = {rho}
energy_density = {e}
co_volume = {b}
detonation_velocity = 1e9
geometry = {{ shape = "box", min = [0, 0, 0], max = [{l}, {l}, {l}] }}
n_particles = {n}
[[sensors]]
name = "x_min"
wall = "domain.x_min"
[[sensors]]
name = "y_max"
wall = "domain.y_max"
[output]
history_interval = "1 us"
vtk = false
"#,
            rho = 1630.0 * ratio,
            e = 7.0e9 * ratio,
            b = 0.6 * ratio,
        );
        let case = load_str(&text, "dense_box.toml", &overrides(&["gas.cell_factor=3"])).unwrap();
        let sim = run(&case);
        // pressure averaged from 5 us (after the first collisions) to the end
        let t = column(&sim, "sensors", "time_s");
        let i5 = t.iter().position(|&x| x >= 5e-6 - 1e-12).unwrap();
        let at_5us = column(&sim, "sensors", "x_min_impulse_Ns")[i5]
            + column(&sim, "sensors", "y_max_impulse_Ns")[i5];
        let imp: f64 = sim.sim.state.sensor_impulse.iter().sum::<f64>() - at_5us;
        let area: f64 = sim.sim.model.sensors.iter().map(|s| s.area).sum();
        let p = imp / (area * (sim.sim.t() - t[i5]));
        // bulk density: particles in the central eighth of the box
        let m = sim.sim.model.species[0].mass;
        let inner = sim
            .sim
            .gas()
            .state
            .particles
            .pos
            .iter()
            .filter(|x| x.iter().all(|&c| c > 0.25 * l && c < 0.75 * l))
            .count();
        let rho = inner as f64 * m / (0.125 * l * l * l);
        let (et, es) = sim.sim.gas().energies(&sim.sim.model.species);
        let e_mass = (et[0] + es[0]) / (sim.sim.gas().state.particles.len() as f64 * m);
        let rho0_ref = 1630.0 * ratio;
        let na = 0.3 * rho * e_mass / (1.0 - 0.6 * ratio * rho / rho0_ref);
        eprintln!(
            "dense box rho/rho0 = {ratio}: p / Noble-Abel(bulk) = {:.4}",
            p / na
        );
        assert!((p / na - 1.0).abs() < tolerance, "rho/rho0 = {ratio}: wall pressure {p:.4e} Pa, Noble-Abel at bulk density {rho:.1} kg/m^3: {na:.4e} Pa");
    }
}

/// Same case and seed: bitwise-identical energy history with 1 and 2 threads.
#[test]
fn identical_results_with_any_thread_count() {
    // 140,000 explosive particles (and the vessel's air): several chunks of every
    // parallel pass, the cell sort's 65,536 particles the largest
    let case = load_file(
        &example("closed_vessel_tnt.toml"),
        &overrides(&[
            "charges.0.n_particles=140000",
            "run.end_time=4e-6",
            "output.vtk=false",
        ]),
    )
    .unwrap();
    let rows = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&case).hist.energy_rows)
    };
    let (a, b) = (rows(1), rows(2));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        for (u, v) in x.iter().zip(y) {
            assert_eq!(u.to_bits(), v.to_bits());
        }
    }
}

/// A run that goes non-finite stops with a diagnosis naming the time and step.
#[test]
fn non_finite_state_stops_the_run_with_a_diagnosis() {
    let case = load_str(
        AIR_BOX,
        "air_box.toml",
        &overrides(&["air.n_particles=1000"]),
    )
    .unwrap();
    let mut sim = Simulation::new(&case).unwrap();
    sim.start().unwrap();
    sim.step().unwrap();
    sim.sim.gas_mut().state.particles.vel[0] = [f64::NAN, 0.0, 0.0];
    let err = sim.step().unwrap_err().to_string();
    assert!(
        err.contains("unstable") && err.contains("non-finite") && err.contains("step 2"),
        "{err}"
    );
}

/// A plane wall inside the domain (the gas on the side of its normal) with a disc sensor
/// patch: the air fills only the gas side, its volume known to the lattice bound of 1/512 of
/// the box (0.28% of the gas volume here), and the patch reads the ideal-gas pressure 0.1 MPa
/// within 3% (shot noise of ~4e4 hits on the patch: 0.5%).
#[test]
fn plane_wall_with_patch_sensor_reads_ambient_pressure() {
    let text = AIR_BOX.replace(
        "[[sensors]]\nname = \"x_min\"",
        "[[walls]]\nname = \"plate\"\ngeometry = { shape = \"plane\", point = [0.07, 0, 0], normal = [-1, 0, 0] }\ngas_side = \"outside\"\n\n[[sensors]]\nname = \"plate\"\nwall = \"plate\"\npatch = { center = [0.07, 0.05, 0.05], radius = \"30 mm\" }\n\n[[sensors]]\nname = \"x_min\"",
    );
    let case = load_str(
        &text,
        "plate_box.toml",
        &overrides(&["air.n_particles=70000"]),
    )
    .unwrap();
    let sim = run(&case);
    assert!(
        sim.sim
            .gas()
            .state
            .particles
            .pos
            .iter()
            .all(|x| x[0] <= 0.07),
        "air behind the plate"
    );
    let vol = sim.sim.model.derived.air_volume_m3;
    assert!(
        (vol / 0.7e-3 - 1.0).abs() < 2e-3,
        "air volume {vol} m^3 against 0.7e-3"
    );
    let k = sim
        .sim
        .model
        .sensors
        .iter()
        .position(|s| s.name == "plate")
        .unwrap();
    let p = sim.sim.state.sensor_impulse[k] / (sim.sim.model.sensors[k].area * sim.sim.t());
    eprintln!("plate patch pressure {p:.5e} Pa");
    assert!(
        (p / 1e5 - 1.0).abs() < 0.03,
        "patch pressure {p:.5e} Pa against 1e5 Pa"
    );
}

/// A cylinder charge with a tilted axis and two detonation points: every explosive particle
/// lies inside the cylinder and becomes active at the burn time from the nearer point.
#[test]
fn tilted_cylinder_charge_with_two_detonation_points() {
    let text = r#"
[run]
end_time = "2 us"
[domain]
min = [-0.2, -0.2, -0.2]
max = [0.2, 0.2, 0.2]
[[charges]]
name = "m46"
explosive = "M46"
geometry = { shape = "cylinder", center = [0, 0, 0], axis = [1, 1, 0], radius = "62 mm", length = "41.4 mm" }
n_particles = 5001
detonation = { points = [[0, 0, 0.0207], [0, 0, -0.0207]], time = "1 us" }
[output]
vtk = false
"#;
    let case = load_str(text, "cylinder.toml", &Overrides::default()).unwrap();
    let sim = Simulation::new(&case).unwrap();
    let pend = &sim.sim.gas().state.pending;
    assert_eq!(pend.len(), 5002, "odd count rounded up to an even one");
    let shape = &case.charges[0].geometry;
    let pts = [[0.0, 0.0, 0.0207], [0.0, 0.0, -0.0207]];
    for q in pend {
        assert!(shape.contains(q.pos));
        let d = pts
            .iter()
            .map(|p| {
                ((q.pos[0] - p[0]).powi(2) + (q.pos[1] - p[1]).powi(2) + (q.pos[2] - p[2]).powi(2))
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!((q.activation_time - (1e-6 + d / 7680.0)).abs() < 1e-15);
    }
    let m = sim.sim.model.species[0].mass * pend.len() as f64;
    let expected = 1500.0 * std::f64::consts::PI * 0.062f64.powi(2) * 0.0414;
    assert!(
        (m / expected - 1.0).abs() < 1e-12,
        "charge mass {m} kg against {expected} kg"
    );
}

/// A sensor patch centred on the corner of two symmetry planes (an octant model's axis)
/// sees a quarter of its disc inside the domain: its area is that quarter, so it reads the
/// ambient pressure 0.1 MPa within 3% (before, it read a quarter of it).
#[test]
fn patch_cut_by_symmetry_planes_reads_the_pressure() {
    let text = AIR_BOX.replace(
        "[output]",
        "[[sensors]]\nname = \"corner\"\nwall = \"domain.x_max\"\npatch = { center = [0.1, 0, 0], radius = \"40 mm\" }\n\n[output]",
    );
    let case = load_str(
        &text,
        "air_box.toml",
        &overrides(&["air.n_particles=100000"]),
    )
    .unwrap();
    let sim = run(&case);
    let k = sim
        .sim
        .model
        .sensors
        .iter()
        .position(|s| s.name == "corner")
        .unwrap();
    let s = &sim.sim.model.sensors[k];
    let quarter = 0.25 * std::f64::consts::PI * 0.04 * 0.04;
    assert!(
        (s.area / quarter - 1.0).abs() < 1e-3,
        "area {} against {quarter}",
        s.area
    );
    let p = sim.sim.state.sensor_impulse[k] / (s.area * sim.sim.t());
    eprintln!("corner patch pressure {p:.5e} Pa");
    assert!(
        (p / 1e5 - 1.0).abs() < 0.03,
        "corner patch pressure {p:.5e} Pa"
    );
}

//! DEM spheres in the schedule: a free sphere in gas at rest, and a sphere dropped on a
//! shell plate. Each test states its reference value and tolerance.

use brisance::{load_str, Driver, Overrides};
use std::path::PathBuf;

fn run(text: &str) -> Driver {
    let case = load_str(text, "case.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut d = Driver::new(&case).unwrap_or_else(|e| panic!("{e}"));
    d.run(&mut |_| {}).expect("run");
    d
}

/// A packing file of the given spheres in a fresh temporary folder.
fn packing(name: &str, spheres: &[([f64; 3], f64)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("brisance-dem-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("packing.csv");
    let mut s = String::from("x_m,y_m,z_m,radius_m\n");
    for (x, r) in spheres {
        s.push_str(&format!("{:e},{:e},{:e},{:e}\n", x[0], x[1], x[2], r));
    }
    std::fs::write(&f, s).unwrap();
    f
}

/// The folder `packing` made, once the case has read its file.
fn remove_packing(file: &std::path::Path) {
    if let Some(dir) = file.parent() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// Eight free spheres (R = 5 mm, each of the mass of 100 gas particles, 50 mm apart) in air
/// at rest in a closed box, no gravity, for 2 ms. The gas rebounds off them elastically, so
/// kinetic theory gives:
/// - equipartition: a sphere's mean translational energy tends to 3/2 kT, with kT the gas
///   particles' m <c^2> / 3. Averaged over the spheres and the last 1.5 ms (about 70
///   relaxation times each, so a sampling error near 4%), within 12%. The gas impulses reach
///   a sphere one gas step late, which heats it by about dt / tau (here 3%; measured on one
///   sphere: +6% at M = 100 m, +20% at M = 25 m, where dt / tau = 0.13);
/// - Brownian motion, no drift: with Epstein's drag for specular reflection,
///   gamma = 4 pi / 3 R^2 rho c_mean, the diffusion coefficient is D = kT / gamma and the
///   displacement after T has rms sqrt(6 D T); the mean square displacement of the eight
///   must lie within a factor 3 of 6 D T.
#[test]
fn free_spheres_in_gas_at_rest_take_the_gas_temperature_and_do_not_drift() {
    let r = 5e-3;
    let starts: Vec<[f64; 3]> = (0..8)
        .map(|k| [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| 0.025 + 0.05 * b as f64))
        .collect();
    let spheres: Vec<([f64; 3], f64)> = starts.iter().map(|&c| (c, r)).collect();
    let file = packing("free", &spheres);
    let n_gas = 100000.0;
    let rho = 1.275;
    let volume: f64 = 1e-3;
    let m_gas = rho * volume / n_gas;
    let big_m = 100.0 * m_gas;
    // the spheres' mass is the bulk density times the soil box's volume (the whole box)
    let bulk = 8.0 * big_m / volume;
    let text = format!(
        r#"
[run]
end_time = "2 ms"
seed = 3
[domain]
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
faces = {{ x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }}
[air]
density = {rho}
n_particles = {n_gas}
[dem]
preset = "sand_dry"
packing = "{}"
soil = {{ min = [0, 0, 0], max = [0.1, 0.1, 0.1] }}
bulk_density = {bulk}
box_walls = false
gravity = [0, 0, 0]
[output]
history_interval = "5 us"
vtk = false
"#,
        file.display()
    );
    let d = run(&text);
    remove_packing(&file);
    let dem = d.sim.soil().unwrap();
    let m = dem.part.mass[0];
    assert!(
        (m / big_m - 1.0).abs() < 1e-9,
        "sphere mass {m} against {big_m}"
    );
    let p0 = d.sim.model.derived.air_pressure;
    let kt = p0 / (n_gas / volume);
    let cols = &d.hist.energy_columns;
    let k = cols
        .iter()
        .position(|c| c == "dem_translational_J")
        .unwrap();
    let rows: Vec<&Vec<f64>> = d
        .hist
        .energy_rows
        .iter()
        .filter(|r| r[0] >= 0.5e-3)
        .collect();
    let mean_ke = rows.iter().map(|r| r[k + 1]).sum::<f64>() / rows.len() as f64 / 8.0;
    let c_mean = (8.0 * kt / (std::f64::consts::PI * m_gas)).sqrt();
    let gamma = 4.0 * std::f64::consts::PI / 3.0 * r * r * rho * c_mean;
    let diffusion = kt / gamma;
    let msd = (0..8)
        .map(|i| {
            let x = dem.part.x[i];
            let c = starts[dem.part.id[i] as usize];
            (0..3).map(|a| (x[a] - c[a]).powi(2)).sum::<f64>()
        })
        .sum::<f64>()
        / 8.0;
    let expected = 6.0 * diffusion * d.sim.t();
    println!(
        "free spheres: mean translational energy {mean_ke:.4e} J against 3/2 kT = {:.4e} J ({:+.1}%); mean square displacement {msd:.3e} m^2 against 6 D T = {expected:.3e} m^2 (relaxation time {:.2e} s, step {:.2e} s)",
        1.5 * kt,
        100.0 * (mean_ke / (1.5 * kt) - 1.0),
        m / gamma,
        d.sim.t() / d.sim.step() as f64
    );
    assert!(
        (mean_ke / (1.5 * kt) - 1.0).abs() < 0.12,
        "mean energy {mean_ke}"
    );
    assert!(
        msd < 3.0 * expected && msd > expected / 3.0,
        "mean square displacement {msd}"
    );
    assert!(
        d.hist.max_ledger_residual < 1e-3,
        "ledger {}",
        d.hist.max_ledger_residual
    );
}

/// A 5 mm sphere of 10 g falls (gravity 100 g, to keep the run short) from 5 mm onto a free
/// elastic plate 2 mm thick, bounces and leaves. The contact reaction goes to the plate's
/// nodes by the shape functions of the triangle touched, so the impulse the sphere gave the
/// plate equals the plate's momentum change (plus what waits for its next step), and the
/// sphere's momentum change equals gravity's impulse less that impulse, both to round-off
/// (asserted to 1e-9 of the impulse). The impulse is about 2 M v at impact (less with the
/// contact damping); it must lie between 1 and 2 M v.
#[test]
fn sphere_dropped_on_a_plate_balances_momentum() {
    let r = 5e-3;
    let file = packing("drop", &[([0.0, 0.0, 0.001 + 0.005 + r], r)]);
    let big_m = 0.01;
    // soil box volume 0.02 x 0.02 x 0.02 m^3
    let bulk = big_m / 8e-6;
    let g = 981.0;
    let text = format!(
        r#"
[run]
end_time = "6 ms"
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.05]
[[shells]]
name = "plate"
thickness = "2 mm"
material = {{ model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }}
plate = {{ normal = "z", position = 0, min = [-0.04, -0.04], max = [0.04, 0.04], elements = [16, 16] }}
[dem]
preset = "sand_dry"
packing = "{}"
soil = {{ min = [-0.01, -0.01, 0.002], max = [0.01, 0.01, 0.022] }}
radius = "4 mm"
bulk_density = {bulk}
box_walls = false
gravity = [0, 0, -{g}]
[output]
history_interval = "0.1 ms"
vtk = false
"#,
        file.display()
    );
    let d = run(&text);
    remove_packing(&file);
    let dem = d.sim.soil().unwrap();
    let b = &d.sim.shell(0);
    let t = d.sim.t();
    let m = dem.part.mass[0];
    assert!((m / big_m - 1.0).abs() < 1e-9, "sphere mass {m}");
    let plate_p: f64 = b
        .part
        .v
        .iter()
        .zip(&b.part.mass)
        .map(|(v, m)| v[2] * m)
        .sum();
    let held: f64 = b.pending_impulse.iter().map(|j| j[2]).sum();
    let j = b.dem_impulse[2];
    let sphere_p = m * dem.part.v[0][2];
    let v_impact = (2.0 * g * 0.005f64).sqrt();
    println!(
        "drop: impulse on the plate {j:.6e} N s (M v at impact {:.4e}); plate momentum {plate_p:.6e} + held {held:.6e}; sphere momentum {sphere_p:.6e} against -M g t + ... = {:.6e}; sphere height {:.4e} m",
        m * v_impact,
        -m * g * t - j,
        dem.part.x[0][2]
    );
    assert!(j < -m * v_impact && j > -2.0 * m * v_impact, "impulse {j}");
    assert!(
        ((plate_p + held) - j).abs() < 1e-9 * j.abs(),
        "plate {plate_p} + {held} against {j}"
    );
    assert!(
        (sphere_p - (-m * g * t - j)).abs() < 1e-9 * j.abs(),
        "sphere {sphere_p}"
    );
}

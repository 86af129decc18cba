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

/// One free sphere (R = 5 mm, mass 100 gas particles) in air at rest in a closed box, no
/// gravity, for 2 ms. The gas rebounds off it elastically, so kinetic theory gives:
/// - equipartition: the sphere's mean translational energy tends to 3/2 kT, with kT the
///   gas particles' m <c^2> / 3; averaged over the last 1.5 ms (about 170 relaxation
///   times, so a sampling error near 5%), within 20%;
/// - Brownian motion, no drift: with Epstein's drag for specular reflection,
///   gamma = 4 pi / 3 R^2 rho c_mean, the diffusion coefficient is D = kT / gamma and the
///   displacement after T has rms sqrt(6 D T); the sphere must stay within 4 of those.
#[test]
fn free_sphere_in_gas_at_rest_takes_the_gas_temperature_and_does_not_drift() {
    let r = 5e-3;
    let c = [0.05, 0.05, 0.05];
    let file = packing("free", &[(c, r)]);
    let n_gas = 200000.0;
    let rho = 1.275;
    let volume: f64 = 1e-3;
    let m_gas = rho * volume / n_gas;
    let big_m = 100.0 * m_gas;
    // the sphere's mass is the bulk density times the soil box's volume (the whole box)
    let bulk = big_m / volume;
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
history_interval = "10 us"
vtk = false
"#,
        file.display()
    );
    let d = run(&text);
    let dem = d.sim.dem.as_ref().unwrap();
    let m = dem.part.mass[0];
    assert!((m / big_m - 1.0).abs() < 1e-9, "sphere mass {m} against {big_m}");
    let p0 = d.sim.model.derived.air_pressure;
    let kt = p0 / (n_gas / volume);
    let cols = &d.hist.energy_columns;
    let k = cols.iter().position(|c| c == "dem_translational_J").unwrap();
    let rows: Vec<&Vec<f64>> = d.hist.energy_rows.iter().filter(|r| r[0] >= 0.5e-3).collect();
    let mean_ke = rows.iter().map(|r| r[k + 1]).sum::<f64>() / rows.len() as f64;
    let c_mean = (8.0 * kt / (std::f64::consts::PI * m_gas)).sqrt();
    let gamma = 4.0 * std::f64::consts::PI / 3.0 * r * r * rho * c_mean;
    let diffusion = kt / gamma;
    let x = dem.part.x[0];
    let dx = ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2)).sqrt();
    let rms = (6.0 * diffusion * d.sim.t).sqrt();
    println!(
        "free sphere: mean translational energy {mean_ke:.4e} J against 3/2 kT = {:.4e} J; displacement {dx:.3e} m against rms {rms:.3e} m (relaxation time {:.2e} s); gas impulse {:?}",
        1.5 * kt,
        m / gamma,
        dem.gas_impulse
    );
    assert!((mean_ke / (1.5 * kt) - 1.0).abs() < 0.2, "mean energy {mean_ke}");
    assert!(dx < 4.0 * rms, "displacement {dx} m");
    assert!(d.hist.max_ledger_residual < 1e-3, "ledger {}", d.hist.max_ledger_residual);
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
    let dem = d.sim.dem.as_ref().unwrap();
    let b = &d.sim.shells[0];
    let t = d.sim.t;
    let m = dem.part.mass[0];
    assert!((m / big_m - 1.0).abs() < 1e-9, "sphere mass {m}");
    let plate_p: f64 = b.part.v.iter().zip(&b.part.mass).map(|(v, m)| v[2] * m).sum();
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
    assert!(((plate_p + held) - j).abs() < 1e-9 * j.abs(), "plate {plate_p} + {held} against {j}");
    assert!((sphere_p - (-m * g * t - j)).abs() < 1e-9 * j.abs(), "sphere {sphere_p}");
}

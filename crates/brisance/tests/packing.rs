//! `brisance pack`: a small sand box around a charge, deposited under 100 g and settled
//! back at 1 g (docs/soil-coupling.md section 5). Each test states its reference and band.

use brisance::{load_str, Overrides};

/// A 100 x 100 x 50 mm box of 3 mm spheres (about 3,100) with a cylinder charge of 30 mm
/// diameter whose top face is 10 mm under the surface; deposition under 100 g.
const CASE: &str = r#"
[run]
end_time = "1 ms"
[domain]
min = [0, 0, -0.06]
max = [0.1, 0.1, 0.05]
[[charges]]
explosive = "M46"
geometry = { shape = "cylinder", center = [0.05, 0.05, -0.02], axis = [0, 0, 1], radius = "15 mm", length = "20 mm" }
n_particles = 1000
[dem]
preset = "sand_dry"
soil = { min = [0, 0, -0.05], max = [0.1, 0.1, 0] }
radius = "3 mm"
packing_gravity_factor = 100
"#;

/// What the packing must give:
/// - inside the box, away from its walls, a packing fraction between 0.58 and 0.64, that of
///   spheres poured with a low friction (0.1 in the deposition): above random loose packing,
///   at most random close packing (the 600 mm box of 11 mm spheres gives 0.596-0.605 in its
///   inner slabs);
/// - the charge's cavity open: no sphere centre within the cylinder grown by half a radius;
/// - the spheres at rest at the end, the gravity back at 1 g: the deposition and the settling
///   each stopped on the rest criterion (kinetic energy below 1e-4 of M g R per sphere, or
///   1e-3 of its peak), not on their time bound;
/// - no sphere centre above the surface (the cut) and no sphere through the floor, by more
///   than a tenth of a radius: the column springs back by what 100 g compressed it, and
///   rests on the floor with an overlap of microns under 1 g.
#[test]
fn sand_box_packed_under_raised_gravity_is_dense_at_rest_and_leaves_the_cavity_open() {
    let case = load_str(CASE, "case.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let (body, report) = brisance::sim::packing::pack(&case, &mut |_, _, _| {}).unwrap();
    let p = &body.part;
    assert!(report.spheres > 2000, "{} spheres", report.spheres);
    // the packing fraction inside, two diameters from the walls, the floor, the surface and
    // the cavity (a box this small is 10% looser in the whole, its wall layers weighing
    // more), sampled at 20,000 points of a quasi-random sequence (sampling error 0.004)
    let margin = 12e-3;
    let (mut hits, mut n) = (0usize, 0usize);
    for k in 1..=40_000u64 {
        // the R3 sequence (Roberts): fractional parts of k times the powers of 1/phi_3
        let u = [0.7548776662466927, 0.5698402909980532, 0.4301597090019468]
            .map(|a| (a * k as f64).fract());
        let x = [
            margin + u[0] * (0.1 - 2.0 * margin),
            margin + u[1] * (0.1 - 2.0 * margin),
            -0.05 + margin + u[2] * (0.05 - 2.0 * margin),
        ];
        let rho = ((x[0] - 0.05).powi(2) + (x[1] - 0.05).powi(2)).sqrt();
        if rho < 0.015 + margin && (x[2] + 0.02).abs() < 0.01 + margin {
            continue;
        }
        n += 1;
        if (0..p.len()).any(|i| {
            let d = [0, 1, 2].map(|c| p.x[i][c] - x[c]);
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < p.radius[i] * p.radius[i]
        }) {
            hits += 1;
        }
        if n == 20_000 {
            break;
        }
    }
    let phi = hits as f64 / n as f64;
    assert!(
        (0.58..=0.64).contains(&phi),
        "packing fraction inside {phi} ({n} points)"
    );
    for i in 0..p.len() {
        let (x, r) = (p.x[i], p.radius[i]);
        let rho = ((x[0] - 0.05).powi(2) + (x[1] - 0.05).powi(2)).sqrt();
        let in_cavity = rho < 0.015 + 0.5 * r && (x[2] + 0.02).abs() < 0.01 + 0.5 * r;
        assert!(!in_cavity, "sphere {i} at {x:?} is in the charge's cavity");
        assert!(x[2] <= 0.1 * r, "sphere {i} at {x:?} is above the surface");
        assert!(
            x[2] - r > -0.05 - 0.1 * r,
            "sphere {i} at {x:?} is through the floor"
        );
    }
    // both phases stopped on the rest criterion, not on their time bound
    assert!(report.at_rest, "the packing did not come to rest");
    assert_eq!(p.gravity, [0.0, 0.0, -9.81]);
    // the profile's slabs cover the soil box
    assert_eq!(report.profile.len(), 10);
    assert_eq!(report.profile[0].0, -0.05);
    assert!(report.profile[9].1.abs() < 1e-12);
}

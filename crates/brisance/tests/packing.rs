//! `brisance pack`: a small sand box around a charge, deposited under 100 g and settled
//! back at 1 g (docs/soil-coupling.md section 5). Each test states its reference and band.

use brisance::part::packing_file::{
    check_against_case, read_packing, write_packing, PackingHeader,
};
use brisance::{load_str, Case, Overrides};
use std::path::{Path, PathBuf};

/// A scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brisance-packing-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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
/// - the spheres at rest at the end: the deposition and the settling each stopped on the
///   rest criterion (kinetic energy below 1e-4 of M g R per sphere, or 1e-3 of its peak),
///   not on their time bound;
/// - unloaded back to 1 g: no pair of spheres overlapping by more than 1e-3 of a radius;
/// - the file written with its header read back whole and accepted by the case;
/// - no sphere centre above the surface (the cut) and no sphere through the floor, by more
///   than a tenth of a radius: the column springs back by what 100 g compressed it, and
///   rests on the floor with an overlap of microns under 1 g.
#[test]
fn sand_box_packed_under_raised_gravity_is_dense_at_rest_and_leaves_the_cavity_open() {
    let case = load_str(CASE, "case.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let (body, report) = brisance::sim::packing::pack(&case, &mut |_, _, _| {}).unwrap();
    let p = &body.part;
    assert!(
        report.statistics.spheres > 2000,
        "{} spheres",
        report.statistics.spheres
    );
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
    // at rest under 1 g the contacts hold the weight above them with overlaps of microns:
    // no pair of spheres overlaps by more than 1e-3 of the smaller radius (measured: 7.8e-5;
    // a pile not unloaded from 100 g would overlap 20 to 100 times as deep, Hertz or linear)
    let mut worst: f64 = 0.0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = [0, 1, 2].map(|c| p.x[i][c] - p.x[j][c]);
            let gap = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - p.radius[i] - p.radius[j];
            worst = worst.max(-gap / p.radius[i].min(p.radius[j]));
        }
    }
    println!("largest overlap {:.3e} of the smaller radius", worst);
    assert!(worst < 1e-3, "spheres overlap by {worst:.3e} of a radius");
    // the file `brisance pack` writes comes back whole: the same spheres bit for bit, a
    // header the case accepts with no warning (its own box, count, radii and fingerprint)
    let dir = scratch("roundtrip");
    let file = dir.join("packing.csv");
    let header = PackingHeader::new(&case, p).unwrap();
    write_packing(&file, p, &header).unwrap();
    let back = read_packing(&file).unwrap();
    assert_eq!(back.header.as_ref().map(|h| &h.0), Some(&header));
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by_key(|&i| p.id[i]);
    let written: Vec<([f64; 3], f64)> = order.iter().map(|&i| (p.x[i], p.radius[i])).collect();
    assert_eq!(back.spheres, written);
    let d = case.dem.as_ref().unwrap();
    let volume = brisance::sim::setup::soil::soil_volume(&case, d);
    let notes = check_against_case(&case, "packing.csv", &back, volume).unwrap();
    assert!(
        notes.notes.is_empty() && notes.warnings.is_empty(),
        "{notes:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // the profile's slabs cover the soil box
    assert_eq!(report.statistics.profile.len(), 10);
    assert_eq!(report.statistics.profile[0].0, -0.05);
    assert!(report.statistics.profile[9].1.abs() < 1e-12);
    // a pile at rest under gravity holds itself up: inside, each sphere touches at least the
    // four contacts a frictional packing needs to be rigid (isostatic, d + 1), and not more
    // than a frictionless one's six by much (measured 5.04 in this box; 5.20-5.26 in the
    // 600 mm boxes)
    let z = report.statistics.coordination_inner;
    assert!((4.0..=6.5).contains(&z), "coordination number inside {z}");
}

/// A 60 x 60 x 30 mm box of 3 mm spheres, the charge in the air above it; `{packing}` is
/// the packing file, `{soil_max_x}` the box's upper x and `{seed}` the run's seed.
const SMALL: &str = r#"
[run]
end_time = "1 ms"
seed = {seed}
[domain]
min = [0, 0, -0.04]
max = [0.1, 0.1, 0.06]
[[charges]]
explosive = "M46"
geometry = { shape = "sphere", center = [0.03, 0.03, 0.04], radius = "5 mm" }
n_particles = 1000
[dem]
preset = "sand_dry"
soil = { min = [0, 0, -0.03], max = [{soil_max_x}, 0.06, 0] }
radius = "3 mm"
packing = "{packing}"
"#;

fn small_case(packing: &Path, soil_max_x: f64, seed: u64) -> Case {
    let text = SMALL
        .replace("{packing}", &packing.display().to_string())
        .replace("{soil_max_x}", &soil_max_x.to_string())
        .replace("{seed}", &seed.to_string());
    load_str(&text, "small.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The small box filled with a cubic lattice of 500 touching 3 mm spheres (packing fraction
/// pi/6 = 0.524), raised by `dz`, written with the header `case` gives (or none).
fn lattice(case: &Case, file: &Path, dz: f64, header: bool) {
    let mut body = brisance::sim::setup::soil::empty(case, &[], 2650.0).unwrap();
    for k in 0..500 {
        let (i, j, l) = (k % 10, (k / 10) % 10, k / 100);
        let x = [
            0.003 + 0.006 * i as f64,
            0.003 + 0.006 * j as f64,
            -0.027 + 0.006 * l as f64 + dz,
        ];
        body.part.add_sphere(x, [0.0; 3], 3e-3);
    }
    if header {
        let h = PackingHeader::new(case, &body.part).unwrap();
        write_packing(file, &body.part, &h).unwrap();
    } else {
        let mut s = String::from("x_m,y_m,z_m,radius_m\n");
        for i in 0..body.part.len() {
            let x = body.part.x[i];
            s += &format!(
                "{:e},{:e},{:e},{:e}\n",
                x[0], x[1], x[2], body.part.radius[i]
            );
        }
        std::fs::write(file, s).unwrap();
    }
}

fn refused(case: &Case) -> String {
    match brisance::sim::setup::soil::from_packing(case, &[]) {
        Ok(_) => panic!("the packing was not refused"),
        Err(e) => e,
    }
}

/// A packing written for the case loads: no note, no warning, its 500 spheres at the sphere
/// density that gives the bulk density (1620 / 0.5236 = 3094 kg/m^3, to 0.1%).
#[test]
fn a_packing_with_its_header_loads_without_a_note() {
    let dir = scratch("good");
    let file = dir.join("sand.csv");
    let case = small_case(&file, 0.06, 1);
    lattice(&case, &file, 0.0, true);
    let body =
        brisance::sim::setup::soil::from_packing(&case, &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(body.part.len(), 500);
    let n = &body.packing_notes;
    assert!(n.notes.is_empty() && n.warnings.is_empty(), "{n:?}");
    let expected = 1620.0 / (std::f64::consts::PI / 6.0);
    assert!(
        (body.sphere_density / expected - 1.0).abs() < 1e-3,
        "{}",
        body.sphere_density
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A packing cut at a line boundary (250 of its 500 spheres) is refused, naming the file,
/// both counts and that it is cut; without a header the same cut loads, with a note that
/// the file has no header and a warning of the sphere density it then gets (6188 kg/m^3).
#[test]
fn a_truncated_packing_is_refused() {
    let dir = scratch("cut");
    let file = dir.join("sand.csv");
    let case = small_case(&file, 0.06, 1);
    for header in [true, false] {
        lattice(&case, &file, 0.0, header);
        let text = std::fs::read_to_string(&file).unwrap();
        let keep = text.lines().count() - 250;
        let cut: String = text.lines().take(keep).map(|l| format!("{l}\n")).collect();
        std::fs::write(&file, cut).unwrap();
        if header {
            let e = refused(&case);
            assert!(
                e.contains("dem.packing")
                    && e.contains("sand.csv")
                    && e.contains("holds 250 spheres, its header says 500")
                    && e.contains("the file is cut"),
                "{e}"
            );
        } else {
            let body = brisance::sim::setup::soil::from_packing(&case, &[])
                .unwrap_or_else(|e| panic!("{e}"));
            let n = &body.packing_notes;
            assert!(
                n.notes.iter().any(|m| m.contains("sand.csv has no header")),
                "{n:?}"
            );
            assert!(
                n.warnings.iter().any(|m| m.contains("sand.csv")
                    && m.contains("0.262 of the soil volume")
                    && m.contains("sphere density is 6188")),
                "{n:?}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A packing of another box (60 mm wide, loaded by a case whose box is 70 mm wide) is
/// refused, naming the file, the header's line and `dem.soil`.
#[test]
fn a_packing_of_another_box_is_refused() {
    let dir = scratch("box");
    let file = dir.join("sand.csv");
    lattice(&small_case(&file, 0.06, 1), &file, 0.0, true);
    let e = refused(&small_case(&file, 0.07, 1));
    assert!(
        e.contains("dem.packing")
            && e.contains("sand.csv:2")
            && e.contains("packed for the soil box")
            && e.contains("dem.soil"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A packing with every sphere 2 m above the domain is refused, with or without a header,
/// naming the file, the first sphere's line and `dem.soil`.
#[test]
fn a_packing_above_the_soil_box_is_refused() {
    let dir = scratch("above");
    let file = dir.join("sand.csv");
    let case = small_case(&file, 0.06, 1);
    for (header, line) in [(true, 9), (false, 2)] {
        lattice(&case, &file, 2.0, header);
        let e = refused(&case);
        assert!(
            e.contains("dem.packing")
                && e.contains(&format!("sand.csv:{line}:"))
                && e.contains("outside the soil box dem.soil"),
            "{e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A packing made for a case with another seed (the same box, count and radii) loads, with a
/// warning naming the file and both fingerprints (decision D47).
#[test]
fn a_packing_of_another_case_loads_with_a_warning() {
    let dir = scratch("fingerprint");
    let file = dir.join("sand.csv");
    lattice(&small_case(&file, 0.06, 1), &file, 0.0, true);
    let body = brisance::sim::setup::soil::from_packing(&small_case(&file, 0.06, 2), &[]).unwrap();
    let n = &body.packing_notes;
    assert!(
        n.warnings.len() == 1
            && n.warnings[0].contains("sand.csv:7")
            && n.warnings[0].contains("fingerprint"),
        "{n:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `statistics` on a cubic lattice of 10 x 10 x 5 spheres of 3 mm filling the small box,
/// grown by a millionth so that neighbours overlap: the packing fraction is pi/6 times the
/// growth cubed, every sphere inside touches its six neighbours, and over all spheres the
/// mean is twice the 1,300 pairs of the lattice over its 500 spheres, 5.2.
#[test]
fn statistics_of_a_cubic_lattice() {
    let dir = scratch("lattice-statistics");
    let case = small_case(&dir.join("unused.csv"), 0.06, 1);
    let r = 3e-3 * (1.0 + 1e-6);
    let (mut x, mut radius) = (vec![], vec![]);
    for k in 0..500 {
        let (i, j, l) = (k % 10, (k / 10) % 10, k / 100);
        x.push([
            0.003 + 0.006 * i as f64,
            0.003 + 0.006 * j as f64,
            -0.027 + 0.006 * l as f64,
        ]);
        radius.push(r);
    }
    let s = brisance::sim::packing::statistics(&case, case.dem.as_ref().unwrap(), &x, &radius);
    let phi = std::f64::consts::PI / 6.0 * (1.0f64 + 1e-6).powi(3);
    assert!(
        (s.packing_fraction / phi - 1.0).abs() < 1e-9,
        "{}",
        s.packing_fraction
    );
    assert_eq!(s.coordination_inner, 6.0);
    assert!((s.coordination - 5.2).abs() < 1e-12, "{}", s.coordination);
    assert!((s.radius[0] - r).abs() < 1e-15 && s.radius[1] < 1e-15);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The packing does not depend on how its spheres are stored (the standard the runs meet,
/// decision D52): a 30 x 60 x 30 mm box of 3 mm spheres (257) with a cylinder charge buried
/// at its x face, packed under 100 g (the deposition, the unloading under the column's
/// drag, the cut and the settling), comes out
/// the same, sphere by sphere by id, bit for bit, with its spheres stored in a random order
/// after the start and after the cut; and so do its steps and its statistics.
#[test]
fn a_packing_is_the_same_for_any_storage_order() {
    let dir = scratch("storage-order");
    let text = SMALL
        .replace("{packing}", &dir.join("unused.csv").display().to_string())
        .replace("{soil_max_x}", "0.03")
        .replace("{seed}", "3")
        .replace("radius = \"3 mm\"", "radius = \"3 mm\"\npacking_gravity_factor = 100")
        .replace("shape = \"sphere\", center = [0.03, 0.03, 0.04]", "shape = \"cylinder\", center = [0.03, 0.03, -0.01], axis = [0, 0, 1], length = \"10 mm\"");
    let case =
        load_str(&text, "small.toml", &Overrides::default()).unwrap_or_else(|e| panic!("{e}"));
    let by_id = |p: &brisance::dem::DemPart| {
        let mut s: Vec<(u64, [f64; 3], f64)> = (0..p.len())
            .map(|i| (p.id[i], p.x[i], p.radius[i]))
            .collect();
        s.sort_unstable_by_key(|e| e.0);
        s
    };
    let (straight, report) = brisance::sim::packing::pack(&case, &mut |_, _, _| {}).unwrap();
    assert!(
        report.at_rest && report.statistics.spheres > 200,
        "{report:?}"
    );
    let (shuffled, other) =
        brisance::sim::packing::pack_shuffled(&case, &mut |_, _, _| {}, 11).unwrap();
    assert_eq!(report.steps, other.steps);
    assert_eq!(
        report.statistics.packing_fraction.to_bits(),
        other.statistics.packing_fraction.to_bits()
    );
    assert!(
        by_id(&straight.part) == by_id(&shuffled.part),
        "the spheres differ"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

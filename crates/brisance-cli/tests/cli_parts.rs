//! The command line with plates and sand: determinism across thread counts, checkpoint
//! and resume (also after SIGTERM), and bad shell and sand input refused.

mod support;

use std::process::Command;
use support::*;

/// The air-blast example, short: about 140,000 gas particles in the quarter (several
/// chunks of every parallel pass, the cell sort's 65,536 particles the largest), a 10 x 10
/// window, 0.3 ms.
const SMALL_PLATE: [&str; 10] = [
    "--resolution",
    "1.2",
    "--set",
    "shells.0.plate.elements=[10, 10]",
    "--set",
    "run.end_time=0.3e-3",
    "--set",
    "run.particle_end_time=0",
    "--set",
    "output.vtk=false",
];

/// Gas and plate together: the same histories bit for bit with one and two threads, and
/// after a stop and resume.
#[test]
fn plate_run_identical_with_any_thread_count_and_after_resume() {
    let case = root().join("examples/airblast_al6xn_150mm.toml");
    let (a, b, split) = (tmp("plate1"), tmp("plate2"), tmp("plate-split"));
    for (dir, n) in [(&a, "1"), (&b, "2")] {
        run_case(&case, dir, &[&["--quiet", "--threads", n], &SMALL_PLATE]);
    }
    run_case(
        &case,
        &split,
        &[&["--quiet", "--stop-at", "0.11e-3"], &SMALL_PLATE],
    );
    run_ok(&["resume", split.to_str().unwrap(), "--quiet"]);
    let files = &["energy.csv", "sensors.csv", "nodes.csv"];
    assert_same_files(&a, &b, files, "1 and 2 threads differ");
    assert_same_files(&a, &split, files, "differs after resume");
    // the plate moved: the comparison is not of empty histories
    let nodes = String::from_utf8(read(&a.join("nodes.csv"))).unwrap();
    let last: Vec<f64> = nodes
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(last[4] > 1e-4, "centre deflection {} m", last[4]);
}

/// A run stopped by SIGTERM (a cluster's time limit) or SIGINT (Ctrl-C) keeps its
/// histories, leaves a summary marked not complete and a checkpoint, says how to resume,
/// exits with 128 + the signal's number, and the resumed run ends as the straight run does.
#[test]
fn terminated_run_flushes_checkpoints_and_resumes() {
    let case = root().join("examples/free_air_tnt_15kg.toml");
    let small = [
        "--resolution",
        "0.05",
        "--set",
        "run.end_time=0.4e-3",
        "--set",
        "output.vtk=false",
    ];
    let straight = tmp("sigterm-straight");
    run_case(&case, &straight, &[&["--quiet"], &small]);
    for (signal, status) in [("TERM", 143), ("INT", 130)] {
        let cut = tmp(&format!("sig{signal}-cut"));
        let child = bin()
            .args(
                [
                    &[
                        "run",
                        case.to_str().unwrap(),
                        "--out",
                        cut.to_str().unwrap(),
                        "--quiet",
                    ][..],
                    &small,
                ]
                .concat(),
            )
            .stderr(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // wait until the run has written some history rows, then signal it
        let energy = cut.join("energy.csv");
        let t0 = std::time::Instant::now();
        while std::fs::read_to_string(&energy).map_or(0, |s| s.lines().count()) < 5 {
            assert!(t0.elapsed().as_secs() < 120, "the run wrote no history");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert_eq!(out.status.code(), Some(status), "SIG{signal}: {err}");
        assert!(
            err.contains("interrupted")
                && err.contains(&format!("brisance resume {}", cut.display())),
            "{err}"
        );
        assert!(cut.join("checkpoint.bin").exists());
        let summary: serde_json::Value =
            serde_json::from_slice(&read(&cut.join("summary.json"))).unwrap();
        assert_eq!(summary["complete"], serde_json::json!(false), "{summary}");
        let rows = std::fs::read_to_string(&energy).unwrap().lines().count();
        let all = std::fs::read_to_string(straight.join("energy.csv"))
            .unwrap()
            .lines()
            .count();
        assert!(rows >= 5 && rows < all, "{rows} of {all} rows kept");
        run_ok(&["resume", cut.to_str().unwrap(), "--quiet"]);
        let files = &["energy.csv", "sensors.csv", "front.csv"];
        assert_same_files(&straight, &cut, files, "differs after resume");
    }
}

/// Bad shell input: a degenerate element in a mesh file, a material value out of range and
/// a plate outside the domain are refused with the file, line and key, exit code 2, and
/// nothing runs.
#[test]
fn bad_shell_input_is_refused() {
    let good = std::fs::read_to_string(root().join("examples/airblast_al6xn_150mm.toml")).unwrap();
    let dir = tmp("bad-shells");
    std::fs::create_dir_all(&dir).unwrap();
    // a keyword deck whose second element has two coincident corners
    std::fs::write(
        dir.join("plate.k"),
        "*KEYWORD\n*NODE\n1,0,0,0\n2,0.1,0,0\n3,0.1,0.1,0\n4,0,0.1,0\n5,0.2,0,0\n*PART\nplate\n1,1,1\n*SECTION_SHELL\n1\n0.0034,0.0034,0.0034,0.0034\n*ELEMENT_SHELL\n1,1,1,2,3,4\n2,1,2,5,5,3\n*END\n",
    )
    .unwrap();
    let plate_line = good
        .lines()
        .find(|l| l.starts_with("plate = {"))
        .unwrap()
        .to_string();
    let cases = [
        (
            "degenerate",
            good.replace(&plate_line, "mesh = \"plate.k\""),
            vec!["shells.0.mesh", "plate.k", "element"],
        ),
        (
            "yield",
            good.replace(
                "material = { preset = \"AL-6XN\" }",
                "material = { preset = \"AL-6XN\", yield_stress = \"-410 MPa\" }",
            ),
            vec!["shells.0.material.yield_stress", "must be > 0"],
        ),
        (
            "outside",
            good.replace("position = 0,", "position = 0.2,"),
            vec!["shells.0.plate", "outside the domain"],
        ),
    ];
    assert_each_refused(&dir, &cases);
}

/// Bad sand input: a packing with a sphere in the charge, a missing packing file, a
/// negative friction coefficient and spheres larger than the soil box allows are refused
/// with the file, line and key, exit code 2, and nothing runs.
#[test]
fn bad_sand_input_is_refused() {
    let dir = tmp("bad-sand");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("pile.csv"),
        "x_m,y_m,z_m,radius_m\n0,0,0.007,0.004\n",
    )
    .unwrap();
    // the second sphere sits in the charge (centre (0, 0, 0.07) m, radius 5 mm)
    std::fs::write(
        dir.join("incharge.csv"),
        "x_m,y_m,z_m,radius_m\n0,0,0.007,0.004\n0.001,0,0.069,0.004\n",
    )
    .unwrap();
    let cases = [
        (
            "incharge",
            SAND_CASE.replace("packing = \"pile.csv\"", "packing = \"incharge.csv\""),
            vec!["dem.packing", "incharge.csv:3", "lies in charge"],
        ),
        (
            "missing",
            SAND_CASE.replace("packing = \"pile.csv\"", "packing = \"nothere.csv\""),
            vec!["dem.packing", "nothere.csv", "not found"],
        ),
        (
            "friction",
            SAND_CASE.replace(
                "radius = \"4 mm\"",
                "radius = \"4 mm\"\ncontact = { frics = -0.1 }",
            ),
            vec!["dem.contact.frics", ">= 0", "-0.1"],
        ),
        (
            "big",
            SAND_CASE.replace("radius = \"4 mm\"", "radius = \"30 mm\""),
            vec!["dem.radius", "soil box"],
        ),
    ];
    assert_each_refused(&dir, &cases);
}

/// Sand on a plate: 64 spheres in a touching 4 x 4 x 4 block fall onto a free plate (gravity
/// 100 g) and pile on it, blown down by a small charge above them, in 17,000 air particles
/// (with the charge's 2,000, three chunks of the gas drift at first, whose hits on the
/// spheres and the plate come from every chunk). The histories are the same bit for bit
/// with one and two threads, and after a stop in mid-contact and a resume (the contacts'
/// tangential springs travel in the checkpoint).
#[test]
fn sand_run_identical_with_any_thread_count_and_after_resume() {
    let base = tmp("sand-case");
    std::fs::create_dir_all(&base).unwrap();
    write_sand_pile(&base);
    let case = base.join("sand.toml");
    std::fs::write(&case, SAND_CASE).unwrap();
    let (a, b, split) = (tmp("sand1"), tmp("sand2"), tmp("sand-split"));
    let air = ["--quiet", "--set", "air.n_particles=17000"];
    for (dir, n) in [(&a, "1"), (&b, "2")] {
        run_case(&case, dir, &[&air, &["--threads", n]]);
    }
    run_case(&case, &split, &[&air, &["--stop-at", "3.2e-3"]]);
    run_ok(&["resume", split.to_str().unwrap(), "--quiet"]);
    let files = &["energy.csv", "nodes.csv"];
    assert_same_files(&a, &b, files, "1 and 2 threads differ");
    assert_same_files(&a, &split, files, "differs after resume");
    // the comparison is of a run with contacts: the spheres touch each other and the plate
    let s: serde_json::Value = serde_json::from_slice(&read(&a.join("summary.json"))).unwrap();
    let contacts = s["dem"]["contacts"].as_u64().unwrap();
    let on_plate = s["dem"]["wall_contacts"].as_u64().unwrap();
    let j_dem = s["plate_impulse_dem_Ns"].as_f64().unwrap();
    let j_gas = s["dem"]["gas_impulse_Ns"][2].as_f64().unwrap();
    println!("sand: {contacts} sphere contacts, {on_plate} on the plate at the end, plate impulse from the sand {j_dem:.4e} N s, gas impulse on the sand {j_gas:.4e} N s");
    assert!(
        contacts > 4 && on_plate > 0 && j_dem > 0.0 && j_gas < 0.0,
        "{s}"
    );
}

/// The sand case with the plate's corners tied to a module below it, free to move
/// vertically: the histories, `rigid.csv` included, are the same bit for bit with one and
/// two threads and after a stop and a resume (the body and its ties travel in the
/// checkpoint).
#[test]
fn module_run_identical_with_any_thread_count_and_after_resume() {
    let base = tmp("module-case");
    std::fs::create_dir_all(&base).unwrap();
    write_sand_pile(&base);
    let case = base.join("module.toml");
    std::fs::write(&case, format!("{SAND_CASE}{MODULE}")).unwrap();
    let (a, b, split) = (tmp("module1"), tmp("module2"), tmp("module-split"));
    let quiet = ["--quiet"];
    for (dir, n) in [(&a, "1"), (&b, "2")] {
        run_case(&case, dir, &[&quiet, &["--threads", n]]);
    }
    run_case(&case, &split, &[&quiet, &["--stop-at", "1.7e-3"]]);
    run_ok(&["resume", split.to_str().unwrap(), "--quiet"]);
    let files = &["energy.csv", "nodes.csv", "rigid.csv"];
    assert_same_files(&a, &b, files, "1 and 2 threads differ");
    assert_same_files(&a, &split, files, "differs after resume");
    let s: serde_json::Value = serde_json::from_slice(&read(&a.join("summary.json"))).unwrap();
    let v = s["rigid_bodies"][0]["velocity_m_s"][2].as_f64().unwrap();
    assert!(v < 0.0, "the module moves down: {s}");
}

const MODULE: &str = r#"
[[rigid_bodies]]
name = "module"
geometry = { shape = "box", min = [-0.045, -0.045, -0.045], max = [0.045, 0.045, -0.02] }
mass = 5
fixed = ["x", "y", "rx", "ry", "rz"]
ties = [
  { shell = "plate", region = { min = [-0.041, -0.041, -0.001], max = [-0.029, -0.029, 0.001] } },
  { shell = "plate", region = { min = [0.029, 0.029, -0.001], max = [0.041, 0.041, 0.001] } },
]
"#;

/// `brisance repose` refuses options that cannot make a pile or a measurement, before
/// pouring anything: exit code 2 and a message naming the option.
#[test]
fn repose_refuses_bad_options() {
    for (args, word) in [
        (&["--spheres", "10"][..], "spheres"),
        (&["--preset", "clay"][..], "preset"),
        (&["--friction=-0.5"][..], "friction must be"),
        (&["--rolling-friction=-1"][..], "rolling friction must be"),
        (&["--radius", "0"][..], "radius"),
        (&["--normk", "0"][..], "normk"),
    ] {
        let o = bin().arg("repose").args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(word), "{args:?}: {err}");
    }
}

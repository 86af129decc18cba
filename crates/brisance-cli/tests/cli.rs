//! The command line as a user meets it: results files, determinism across thread counts,
//! checkpoint and resume, and bad input refused before anything runs (gas cases; plates and
//! sand: `cli_parts.rs`).

mod support;

use support::*;

const SMALL: [&str; 6] = [
    "--set",
    "charges.0.n_particles=6000",
    "--set",
    "run.end_time=30e-6",
    "--set",
    "output.snapshot_interval=10e-6",
];

#[test]
fn results_folder_has_every_output() {
    let out = tmp("outputs");
    let case = root().join("examples/closed_vessel_tnt.toml");
    let text = run_case(&case, &out, &[&SMALL]);
    assert!(
        text.contains("[run]") && text.contains("particle-steps/s"),
        "start-up listing or timing block missing:\n{text}"
    );
    for f in [
        "case.resolved.toml",
        "energy.csv",
        "sensors.csv",
        "summary.json",
        "particles.pvd",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let energy = String::from_utf8(read(&out.join("energy.csv"))).unwrap();
    assert!(energy.starts_with(
        "time_s,translational_J,spin_J,total_J,tnt_translational_J,tnt_spin_J,air_translational_J"
    ));
    let sensors = String::from_utf8(read(&out.join("sensors.csv"))).unwrap();
    assert!(sensors.starts_with("time_s,vessel_force_N,vessel_pressure_Pa,vessel_impulse_Ns"));
    let pvd = String::from_utf8(read(&out.join("particles.pvd"))).unwrap();
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    assert!(files.len() >= 3);
    for f in files {
        assert!(out.join(f).exists(), "{f} listed in the .pvd but missing");
    }
    // the resolved case is itself a valid case that gives the same run
    let again = tmp("outputs-again");
    run_ok(&[
        "run",
        out.join("case.resolved.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        read(&out.join("energy.csv")),
        read(&again.join("energy.csv"))
    );
    // results are never overwritten silently
    let o = bin()
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("not empty"));
}

#[test]
fn energy_history_identical_with_one_and_two_threads() {
    let case = root().join("examples/closed_vessel_tnt.toml");
    let (a, b) = (tmp("threads1"), tmp("threads2"));
    // 140,000 explosive particles: several chunks of every parallel pass (the cell sort's
    // 65,536 particles the largest)
    let many = [
        "--set",
        "charges.0.n_particles=140000",
        "--set",
        "run.end_time=4e-6",
        "--set",
        "output.vtk=false",
    ];
    for (dir, n) in [(&a, "1"), (&b, "2")] {
        run_case(&case, dir, &[&["--quiet", "--threads", n], &many]);
    }
    assert_eq!(read(&a.join("energy.csv")), read(&b.join("energy.csv")));
    assert_eq!(read(&a.join("sensors.csv")), read(&b.join("sensors.csv")));
}

#[test]
fn resumed_run_equals_straight_run() {
    let case = root().join("examples/free_air_tnt_15kg.toml");
    let small = [
        "--resolution",
        "0.05",
        "--set",
        "run.end_time=0.1e-3",
        "--set",
        "output.vtk=false",
    ];
    let (straight, split) = (tmp("straight"), tmp("split"));
    run_case(&case, &straight, &[&["--quiet"], &small]);
    let text = run_case(&case, &split, &[&["--stop-at", "0.043e-3"], &small]);
    // a stop leaves a summary marked as not final, and the hint names the folder to resume
    assert!(
        text.contains("stopped at")
            && text.contains(&format!("brisance resume {}", split.display())),
        "{text}"
    );
    let summary = |dir: &std::path::Path| -> serde_json::Value {
        serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap()
    };
    let cut = summary(&split);
    assert_eq!(cut["complete"], serde_json::json!(false), "{cut}");
    let t = cut["end_time_s"].as_f64().unwrap();
    assert!((0.043e-3..0.05e-3).contains(&t), "stopped at {t} s");
    run_ok(&[
        "resume",
        split.to_str().unwrap(),
        "--quiet",
        "--threads",
        "1",
    ]);
    let files = &["energy.csv", "sensors.csv", "front.csv"];
    assert_same_files(&straight, &split, files, "differs after resume");
    assert_eq!(summary(&split)["complete"], serde_json::json!(true));
}

/// Each kind of bad input: exit code 2, a message naming the file, line, key and what is
/// allowed, and no results folder.
#[test]
fn bad_input_is_refused_with_file_line_key_and_range() {
    let good = std::fs::read_to_string(root().join("examples/closed_vessel_tnt.toml")).unwrap();
    let cases = [
        (
            "unknown_key",
            good.replace(
                "n_particles = 100000",
                "n_particles = 100000\nparticle_count = 5",
            ),
            vec!["particle_count", "expected one of"],
        ),
        (
            "negative_density",
            good.replace("density = 1.275", "density = -1.275"),
            vec!["air.density", "must be > 0"],
        ),
        (
            "charge_outside",
            good.replace(
                "center = [0, 0, 0], radius = \"10 mm\"",
                "center = [0.04, 0, 0], radius = \"10 mm\"",
            ),
            vec!["charges.0.geometry", "outside the domain", "x_max"],
        ),
        (
            "malformed",
            good.replace("end_time = \"0.1 ms\"", "end_time = [0.1]"),
            vec!["end_time", "invalid type"],
        ),
        (
            "snapshot_order",
            good.replace(
                "snapshot_interval = \"10 us\"",
                "snapshot_interval = \"10 us\"\nsnapshot_times = [2e-5, 1e-5]",
            ),
            vec!["output.snapshot_times.1", "must increase"],
        ),
    ];
    let dir = tmp("bad-input");
    std::fs::create_dir_all(&dir).unwrap();
    assert_each_refused(&dir, &cases);
}

#[test]
fn validate_prints_the_resolved_case_and_runs_nothing() {
    let case = root().join("examples/free_air_tnt_15kg.toml");
    let text = run_ok(&["validate", case.to_str().unwrap(), "--set", "gas.model=cpm"]);
    assert!(
        text.contains("model = \"cpm\"") && text.contains("cpm_frame = \"particle\""),
        "{text}"
    );
    assert!(
        text.contains("collision_courant = 0.2") && text.contains("detonation_velocity = 6930.0"),
        "{text}"
    );
    assert!(text.contains("# derived: particle mass"), "{text}");
    assert!(text.contains("valid"), "{text}");
}

#[test]
fn info_lists_presets_with_sources() {
    let text = run_ok(&["info"]);
    for needle in [
        "TNT",
        "C4",
        "M46",
        "Teng 2016, Table 3",
        "Dobratz",
        "air preset",
    ] {
        assert!(text.contains(needle), "`{needle}` missing from:\n{text}");
    }
}

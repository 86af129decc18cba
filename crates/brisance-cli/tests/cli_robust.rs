//! What the command line does with wrong options and with folders from earlier runs
//! (issue 23 section 5): each refusal names the option or key and what is allowed, with
//! exit status 2; `run --force` clears the old run's files; `resume` works from any folder.

mod support;

use std::process::Command;
use support::*;

const VESSEL: &str = "examples/closed_vessel_tnt.toml";

/// The closed vessel, small and short (0.3 s on one thread).
const SMALL: [&str; 6] = [
    "--resolution",
    "0.1",
    "--set",
    "run.end_time=0.02e-3",
    "--set",
    "output.vtk=false",
];

fn refused(args: &[&str], expect: &[&str]) {
    let out = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.starts_with("error:"), "{args:?}: {err}");
    for e in expect {
        assert!(err.contains(e), "{args:?}: `{e}` not in: {err}");
    }
}

/// `--checkpoint-every` and `--stop-at` take a time above 0, in seconds or with a time
/// unit; 0, a negative time, a word and another unit are refused before anything runs.
#[test]
fn time_options_take_units_and_refuse_what_is_not_a_time_above_zero() {
    let case = root().join(VESSEL);
    let dir = tmp("time-options");
    let c = case.to_str().unwrap();
    let d = dir.to_str().unwrap();
    for (opt, v, expect) in [
        ("--checkpoint-every", "0", "a time > 0"),
        ("--checkpoint-every", "-1", "a time > 0"),
        ("--checkpoint-every", "1 kg", "unknown unit `kg`"),
        ("--checkpoint-every", "soon", "not a number"),
        ("--stop-at", "0", "a time > 0"),
        ("--stop-at", "-0.1 ms", "a time > 0"),
    ] {
        refused(&["run", c, "--out", d, opt, v], &[opt, expect]);
        assert!(!dir.exists(), "{opt} {v}: the run started");
    }
    // with units: a checkpoint at 0.01 ms and a stop at 0.015 ms
    let text = run_case(
        &case,
        &dir,
        &[
            &SMALL,
            &["--checkpoint-every", "0.01 ms", "--stop-at", "15 us"],
        ],
    );
    assert!(text.contains("stopped at"), "{text}");
    let s: serde_json::Value = serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap();
    let t = s["end_time_s"].as_f64().unwrap();
    assert!((15e-6..17e-6).contains(&t), "stopped at {t} s");
    assert!(dir.join("checkpoint.bin").exists());
    refused(&["resume", d, "--checkpoint-every", "0"], &["a time > 0"]);
}

/// `run --force` into the folder of an earlier run removes that run's files first: no
/// checkpoint of the old case is left for a later `resume`, no old snapshot beside the new
/// ones; a file of the user's is kept.
#[test]
fn run_force_clears_the_earlier_runs_files_only() {
    let case = root().join(VESSEL);
    let dir = tmp("force");
    // the first run: snapshots and a checkpoint
    run_case(
        &case,
        &dir,
        &[
            &SMALL[..4],
            &["--set", "output.snapshot_interval=0.005e-3"],
            &["--checkpoint-every", "0.01e-3", "--quiet"],
        ],
    );
    let snaps = |d: &std::path::Path| std::fs::read_dir(d.join("snapshots")).unwrap().count();
    assert!(dir.join("checkpoint.bin").exists() && snaps(&dir) >= 4);
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    refused(
        &[
            "run",
            case.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ],
        &["not empty", "--force"],
    );
    // the second: no snapshots, no checkpoint
    run_case(&case, &dir, &[&SMALL, &["--force", "--quiet"]]);
    assert!(!dir.join("checkpoint.bin").exists());
    assert_eq!(snaps(&dir), 0);
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(dir.join("summary.json").exists() && dir.join("energy.csv").exists());
    refused(&["resume", dir.to_str().unwrap()], &["checkpoint.bin"]);
}

/// A run started from the case's own folder, with the case and its packing named by
/// relative paths, resumes from any other working directory: the checkpoint holds what it
/// needs (the spheres), and the histories equal the straight run's.
#[test]
fn resume_from_another_folder_needs_no_mesh_or_packing_file() {
    let base = tmp("resume-elsewhere");
    std::fs::create_dir_all(&base).unwrap();
    std::fs::write(base.join("sand.toml"), SAND_CASE).unwrap();
    write_sand_pile(&base);
    let in_base = |args: &[&str]| {
        let out = bin().args(args).current_dir(&*base).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {text}");
    };
    in_base(&["run", "sand.toml", "--out", "straight", "--quiet"]);
    in_base(&[
        "run",
        "sand.toml",
        "--out",
        "split",
        "--quiet",
        "--stop-at",
        "1 ms",
    ]);
    // the packing is gone and the resume runs from elsewhere
    std::fs::remove_file(base.join("pile.csv")).unwrap();
    let elsewhere = tmp("resume-elsewhere-cwd");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let split = base.join("split");
    let out = Command::new(env!("CARGO_BIN_EXE_brisance"))
        .args(["resume", split.to_str().unwrap(), "--quiet"])
        .current_dir(&*elsewhere)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let files = &["energy.csv", "nodes.csv"];
    assert_same_files(
        &base.join("straight"),
        &split,
        files,
        "differs after resume",
    );
}

/// A mesh path that is a folder is named as one, not as a missing file.
#[test]
fn a_mesh_path_that_is_a_folder_is_named_so() {
    let dir = tmp("mesh-folder");
    std::fs::create_dir_all(dir.join("plate.k")).unwrap();
    let good = std::fs::read_to_string(root().join("examples/airblast_al6xn_150mm.toml")).unwrap();
    let plate = good
        .lines()
        .find(|l| l.starts_with("plate = {"))
        .unwrap()
        .to_string();
    let case = dir.join("case.toml");
    std::fs::write(&case, good.replace(&plate, "mesh = \"plate.k\"")).unwrap();
    refused(
        &["validate", case.to_str().unwrap()],
        &["shells.0.mesh", "plate.k", "is a folder"],
    );
}

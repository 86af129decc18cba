//! `brisance run` of cases that cannot fit (issue 23 section 5): each is refused with its
//! key named before anything is allocated. The run is given 16 GiB by `BRISANCE_MEMORY`
//! (the same answer on any machine) and, on Unix, 2 GB of address space: a run that began
//! to allocate the case would die of it instead of answering. Nothing is written.

mod support;

use std::process::Command;
use std::time::Instant;
use support::*;

/// `brisance run CASE --out OUT ARGS...` that must be refused at once: its message.
fn refused(case: &str, args: &[&str], name: &str) -> String {
    let out = tmp(name);
    let case = root().join(case);
    let mut cmd = if cfg!(unix) {
        // the address space bounded, then the binary itself
        let mut c = Command::new("sh");
        c.args(["-c", "ulimit -v 2000000 && exec \"$@\"", "sh"]);
        c.arg(env!("CARGO_BIN_EXE_brisance"));
        c
    } else {
        bin()
    };
    cmd.env("BRISANCE_MEMORY", "16 GiB")
        .args(["run", case.to_str().unwrap(), "--quiet", "--out"])
        .arg(&*out)
        .args(args);
    let t = Instant::now();
    let o = cmd.output().unwrap();
    let secs = t.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {text}");
    assert!(secs < 10.0, "{args:?}: {secs} s: {text}");
    assert!(!out.exists(), "{args:?}: a results folder was made: {text}");
    text
}

#[test]
fn a_plate_of_ten_billion_elements_is_refused() {
    let m = refused(
        "examples/airblast_al6xn_150mm.toml",
        &["--set", "shells.0.plate.elements=[100000, 100000]"],
        "fit-plate",
    );
    assert!(
        m.contains("key `shells.0.plate.elements`")
            && m.contains("cannot fit in memory")
            && m.contains("17.2 GB available (BRISANCE_MEMORY)")
            && m.contains("elements fit"),
        "{m}"
    );
}

#[test]
fn a_billion_explosive_particles_are_refused() {
    let m = refused(
        "examples/closed_vessel_tnt.toml",
        &["--set", "charges.0.n_particles=1000000000"],
        "fit-charge",
    );
    assert!(
        m.contains("key `charges.0.n_particles`")
            && m.contains("cannot fit in memory")
            && m.contains("particles fit")
            && m.contains("(value set on the command line)"),
        "{m}"
    );
}

#[test]
fn a_set_key_ten_thousand_levels_deep_is_refused() {
    let key = vec!["a"; 10_000].join(".");
    let m = refused(
        "examples/free_air_tnt_15kg.toml",
        &["--set", &format!("{key}=1")],
        "fit-deep",
    );
    assert!(m.contains("10000 levels: at most 32"), "{m}");
}

#[test]
fn one_air_particle_is_refused() {
    let m = refused(
        "examples/free_air_tnt_15kg.toml",
        &["--set", "air.n_particles=1"],
        "fit-air",
    );
    assert!(
        m.contains("key `air.n_particles`") && m.contains("temperature"),
        "{m}"
    );
}

#[test]
fn a_resolution_of_1e_12_is_refused() {
    let m = refused(
        "examples/free_air_tnt_15kg.toml",
        &["--resolution", "1e-12"],
        "fit-resolution",
    );
    assert!(
        m.contains("examples/free_air_tnt_15kg.toml:25: key `charges.0.n_particles`")
            && m.contains("--resolution 1e-12 gives 0 particles"),
        "{m}"
    );
}

//! `brisance resume` of a damaged or foreign checkpoint: refused before anything is
//! written, with a message that names the file and says what is wrong (issue 23, section 5;
//! the frame's own tests: crates/brisance/tests/checkpoint_frame.rs).

mod support;

use support::*;

const SMALL: [&str; 10] = [
    "--quiet",
    "--set",
    "charges.0.n_particles=3000",
    "--set",
    "run.end_time=10e-6",
    "--set",
    "output.vtk=false",
    "--stop-at",
    "5e-6",
    "--force",
];

fn refused(dir: &std::path::Path, what: &str) {
    let before = read(&dir.join("energy.csv"));
    let o = bin()
        .args(["resume", dir.to_str().unwrap(), "--quiet"])
        .env("RUST_BACKTRACE", "0")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "resumed:\n{err}");
    assert!(
        err.contains("checkpoint.bin") && err.contains(what),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        before,
        read(&dir.join("energy.csv")),
        "a refused resume wrote"
    );
}

#[test]
fn damaged_and_foreign_checkpoints_are_refused() {
    let case = root().join("examples/closed_vessel_tnt.toml");
    let (a, b) = (tmp("ckpt-a"), tmp("ckpt-b"));
    run_case(&case, &a, &[&SMALL]);
    run_case(&case, &b, &[&SMALL, &["--set", "run.seed=2"]]);
    let good = read(&a.join("checkpoint.bin"));
    let mut bad = good.clone();
    bad[good.len() / 3] ^= 0x10;
    std::fs::write(a.join("checkpoint.bin"), &bad).unwrap();
    refused(&a, "damaged: checksum mismatch");
    std::fs::write(a.join("checkpoint.bin"), &good[..good.len() - 100]).unwrap();
    refused(&a, "truncated");
    std::fs::write(b.join("checkpoint.bin"), &good).unwrap();
    refused(&b, "another case");
    // the undamaged checkpoint in its own folder resumes
    std::fs::write(a.join("checkpoint.bin"), &good).unwrap();
    run_ok(&["resume", a.to_str().unwrap(), "--quiet"]);
    assert!(a.join("summary.json").exists());
}

/// The air-blast case: 64 zeroed bytes of a plate checkpoint (which changed the
/// plate impulse without a word) are refused, wherever they fall.
#[test]
fn zeroed_plate_checkpoint_is_refused() {
    let case = root().join("examples/airblast_al6xn_150mm.toml");
    let dir = tmp("ckpt-plate");
    let small = [
        "--quiet",
        "--resolution",
        "0.1",
        "--set",
        "shells.0.plate.elements=[10, 10]",
        "--set",
        "run.end_time=0.3e-3",
        "--set",
        "run.particle_end_time=0",
        "--set",
        "output.vtk=false",
        "--stop-at",
        "0.11e-3",
    ];
    run_case(&case, &dir, &[&small]);
    let good = read(&dir.join("checkpoint.bin"));
    let n = good.len();
    for at in [64, n / 4, n / 2, 3 * n / 4, n - 64] {
        let mut bad = good.clone();
        bad[at..at + 64].fill(0);
        if bad == good {
            continue;
        }
        std::fs::write(dir.join("checkpoint.bin"), &bad).unwrap();
        refused(&dir, "damaged: checksum mismatch");
    }
    std::fs::write(dir.join("checkpoint.bin"), &good).unwrap();
    run_ok(&["resume", dir.to_str().unwrap(), "--quiet"]);
    assert!(dir.join("nodes.csv").exists() && dir.join("summary.json").exists());
}

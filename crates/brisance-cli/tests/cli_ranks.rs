//! The same numbers on any rank count (docs/parallel.md): runs of the MPI build under
//! `mpirun` at 1 to 4 ranks (oversubscribed on two cores) give the histories and the
//! summary of the build without MPI byte for byte, wall times aside, and a checkpoint
//! written at 3 ranks resumes at 2 to the straight run's histories.
//!
//! They need the MPI build and Open MPI's `mpirun`: `scripts/test.sh` builds the one
//! (`cargo build --release -p brisance-cli --features mpi --target-dir target/mpi`), installs
//! the other where it is missing, and runs these with `BRISANCE_MPI_BIN` set to the binary.
//! A plain `cargo test` skips them (ignored) rather than pass without running.

#[path = "../../brisance/tests/sand_support/mod.rs"]
mod sand_support;
mod support;

use sand_support::{write_buried_sand, BURIED_CASE};
use std::path::Path;
use std::process::Command;
use support::{bin, read, root, tmp, Scratch};

/// The MPI build's binary, from `BRISANCE_MPI_BIN`.
fn mpi_bin() -> String {
    std::env::var("BRISANCE_MPI_BIN")
        .expect("BRISANCE_MPI_BIN: the brisance binary built with --features mpi")
}

/// `mpirun -np RANKS brisance ARGS` with the MPI build, which must succeed; its output.
fn mpirun(ranks: usize, args: &[&str]) -> String {
    let out = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-np"])
        .arg(ranks.to_string())
        .arg(mpi_bin())
        .args(args)
        .output()
        .expect("mpirun (Open MPI) on the PATH");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "mpirun -np {ranks} brisance {args:?} failed:\n{text}"
    );
    text
}

fn run_args<'a>(case: &'a str, out: &'a Path, options: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["run", case, "--out", out.to_str().unwrap(), "--quiet"];
    a.extend_from_slice(options);
    a
}

/// `summary.json` with the keys `drop` names taken out, at any depth.
fn summary_less(dir: &Path, drop: &dyn Fn(&str) -> bool) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value, drop: &dyn Fn(&str) -> bool) {
        if let serde_json::Value::Object(m) = v {
            m.retain(|k, _| !drop(k));
            for x in m.values_mut() {
                strip(x, drop);
            }
        }
    }
    let mut v: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap();
    strip(&mut v, drop);
    v
}

/// Whether a summary key holds seconds of wall time or a rate per second of it.
fn is_wall_time(k: &str) -> bool {
    k.contains("wall") || k.ends_with("_per_s") || k == "timing_s"
}

/// Whether a summary key says how the run did its work rather than what it computed: its
/// wall times, and how often the lists of neighbours were rebuilt (each rank rebuilds its
/// lists of the spheres as its share of them changes, and a process counts the builds
/// since it started, not since the run did). Decision D73.
fn is_bookkeeping(k: &str) -> bool {
    is_wall_time(k) || k.ends_with("_builds")
}

/// `summary.json` with its wall times taken out.
fn summary_less_wall_times(dir: &Path) -> serde_json::Value {
    summary_less(dir, &is_wall_time)
}

/// Every history file of `reference` and its summary, its bookkeeping aside, are those of
/// `other`.
fn assert_same_results(reference: &Path, other: &Path, what: &str) {
    let mut files = 0;
    for name in [
        "energy.csv",
        "sensors.csv",
        "nodes.csv",
        "rigid.csv",
        "front.csv",
    ] {
        let a = reference.join(name);
        if !a.exists() {
            continue;
        }
        files += 1;
        assert!(
            read(&a) == read(&other.join(name)),
            "{what}: {name} differs ({} against {})",
            reference.display(),
            other.display()
        );
    }
    assert!(
        files >= 2,
        "{}: too few histories to compare",
        reference.display()
    );
    let (a, b) = (
        summary_less(reference, &is_bookkeeping),
        summary_less(other, &is_bookkeeping),
    );
    assert_eq!(
        a["brisance_commit"], b["brisance_commit"],
        "the two builds are of different sources: build both again"
    );
    assert_eq!(a, b, "{what}: summary.json differs");
}

/// `brisance run CASE --out OUT` with the build without MPI, which must succeed.
fn run_serial(case: &str, out: &Path, options: &[&str]) {
    let done = bin().args(run_args(case, out, options)).output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{err}");
}

/// `mpirun -np RANKS brisance resume DIR` on one thread a rank, which must succeed.
fn resume_on(ranks: usize, dir: &Path) {
    mpirun(
        ranks,
        &["resume", dir.to_str().unwrap(), "--quiet", "--threads", "1"],
    );
}

/// `text` as the case file `NAME.toml` in a scratch folder (kept while the folder is).
fn case_file(name: &str, text: &str) -> (Scratch, std::path::PathBuf) {
    let dir = tmp(&format!("{name}-case"));
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join(format!("{name}.toml"));
    std::fs::write(&case, text).unwrap();
    (dir, case)
}

/// The case run by the build without MPI and by the MPI build at 1 to 4 ranks.
fn compare_rank_counts(name: &str, case: &str, options: &[&str]) -> Scratch {
    let reference = tmp(&format!("{name}-serial"));
    run_serial(case, &reference, options);
    for ranks in 1..=4 {
        let dir = tmp(&format!("{name}-{ranks}-ranks"));
        mpirun(ranks, &run_args(case, &dir, options));
        assert_same_results(&reference, &dir, &format!("{name} at {ranks} ranks"));
    }
    reference
}

/// A gas case with every kind of face (symmetry, reflect with a sensor, free, ambient), an
/// obstacle wall, a rigid body, and a charge whose products carry co-volume: the ranks
/// meet at their cells' faces, in the halo of the excluded fraction, in the outflow, the
/// inflow, the sensor's and the body's sums.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn gas_with_every_face_kind_is_the_same_on_any_rank_count() {
    let (_dir, case) = case_file("faces", FACES_CASE);
    let reference = compare_rank_counts("faces", case.to_str().unwrap(), &["--threads", "1"]);
    let s = summary_less_wall_times(&reference);
    // and with the grid cut again whenever a rank holds 1% more than the mean
    let often = ["--threads", "1", "--set", "run.rebalance_imbalance=1.01"];
    let dir = tmp("faces-rebalanced");
    mpirun(3, &run_args(case.to_str().unwrap(), &dir, &often));
    assert_same_results(&reference, &dir, "faces on 3 ranks, rebalanced");
    let stats: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("comm_stats.json"))).unwrap();
    assert!(
        stats["rebalances"].as_u64().unwrap() > 0,
        "never rebalanced: {stats}"
    );
    let removed = s["particles_removed"].as_u64().unwrap();
    let injected = s["particles_injected"].as_u64().unwrap();
    assert!(
        removed > 0 && injected > 0,
        "outflow and inflow both happened: {s}"
    );
}

const FACES_CASE: &str = r#"
[run]
end_time = "40 us"
seed = 5
[domain]
min = [0, -0.06, -0.06]
max = [0.12, 0.06, 0.06]
faces = { x_min = "symmetry", x_max = "free", y_min = "reflect", y_max = "ambient", z_min = "ambient", z_max = "free" }
[gas]
model = "pbm"
[[charges]]
name = "tnt"
explosive = "TNT"
geometry = { shape = "sphere", center = [0, 0, 0], radius = "8 mm" }
n_particles = 6000
[air]
n_particles = 20000
[[walls]]
name = "post"
geometry = { shape = "sphere", center = [0.06, 0.03, 0], radius = "10 mm" }
gas_side = "outside"
[[rigid_bodies]]
name = "cube"
geometry = { shape = "box", min = [0.05, -0.03, -0.01], max = [0.07, -0.01, 0.01] }
density = 2700
gravity = false
[[sensors]]
name = "floor"
wall = "domain.y_min"
[output]
history_interval = "2 us"
snapshot_interval = "20 us"
"#;

/// A charge alone in a closed box, no air: ranks whose cells the products have not yet
/// reached hold no particle, and still take every step with the others.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn ranks_without_particles_keep_step() {
    let (_dir, case) = case_file("charge", CHARGE_ALONE);
    compare_rank_counts("charge", case.to_str().unwrap(), &["--threads", "1"]);
}

const CHARGE_ALONE: &str = r#"
[run]
end_time = "30 us"
[domain]
min = [-0.1, -0.1, -0.1]
max = [0.1, 0.1, 0.1]
faces = { x_min = "reflect", x_max = "reflect", y_min = "reflect", y_max = "reflect", z_min = "reflect", z_max = "reflect" }
[gas]
model = "pbm"
[[charges]]
name = "tnt"
explosive = "TNT"
geometry = { shape = "sphere", center = [-0.05, -0.05, -0.05], radius = "10 mm" }
n_particles = 8000
[[sensors]]
name = "wall"
wall = "domain.x_max"
[output]
history_interval = "2 us"
vtk = false
"#;

/// The 150 mm air blast at a tenth of its resolution: the plate's node impulses come from
/// particles on every rank and are applied in one order.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn air_blast_is_the_same_on_any_rank_count() {
    let case = root().join("examples/airblast_al6xn_150mm.toml");
    compare_rank_counts("airblast", case.to_str().unwrap(), &AIR_BLAST);
}

const AIR_BLAST: [&str; 9] = [
    "--resolution",
    "0.1",
    "--set",
    "run.end_time=0.12e-3",
    "--set",
    "run.particle_end_time=0",
    "--set",
    "output.vtk=false",
    "--threads=1",
];

/// A checkpoint written at 3 ranks resumes at 2 (and at 1) to the histories of the
/// straight run of the build without MPI.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn a_checkpoint_at_three_ranks_resumes_at_two() {
    let case = root().join("examples/airblast_al6xn_150mm.toml");
    let case = case.to_str().unwrap();
    let straight = tmp("resume-straight");
    run_serial(case, &straight, &AIR_BLAST);
    for resume_ranks in [2, 1] {
        let split = tmp(&format!("resume-at-{resume_ranks}"));
        let mut options = AIR_BLAST.to_vec();
        options.extend(["--stop-at", "0.06e-3"]);
        mpirun(3, &run_args(case, &split, &options));
        resume_on(resume_ranks, &split);
        assert_same_results(
            &straight,
            &split,
            &format!("resumed at {resume_ranks} ranks"),
        );
    }
}

/// A charge buried in wet sand under a plate: the sand split among the ranks (ghost spheres
/// across the cuts, spheres moving between ranks), the gas of every rank hitting the spheres,
/// whose hits are replayed in one order on every rank, and the sand loading the plate. The same at
/// 1 to 4 ranks; a checkpoint written at 3 ranks in mid-blast resumes at 2 to the
/// straight run's histories (the spheres' contact springs travel in it).
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn buried_charge_is_the_same_on_any_rank_count() {
    let (dir, case) = case_file("buried", BURIED_CASE);
    write_buried_sand(&dir);
    let case = case.to_str().unwrap();
    let options = ["--threads", "1"];
    let reference = compare_rank_counts("buried", case, &options);
    let s = summary_less_wall_times(&reference);
    let j_gas = s["dem"]["gas_impulse_Ns"][2].as_f64().unwrap();
    let j_plate = s["plate_impulse_dem_Ns"].as_f64().unwrap();
    assert!(
        j_gas != 0.0 && j_plate > 0.0,
        "the gas drove the sand, and the sand hit the plate: {s}"
    );
    let split = tmp("buried-resumed");
    let mut stopped = options.to_vec();
    stopped.extend(["--stop-at", "0.4e-3"]);
    mpirun(3, &run_args(case, &split, &stopped));
    resume_on(2, &split);
    assert_same_results(&reference, &split, "buried, resumed at 2 ranks");
}

/// A bad case is refused on every rank with one message, from rank 0, and nothing runs.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn a_bad_case_is_refused_once() {
    let out_dir = tmp("bad-case");
    let case = root().join("examples/closed_vessel_tnt.toml");
    let out = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-np", "3"])
        .arg(mpi_bin())
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .args(["--set", "run.end_time=-1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a bad case ran: {err}");
    let messages = err.matches("error:").count();
    assert_eq!(messages, 1, "one message, not one per rank:\n{err}");
    assert!(
        err.contains("run.end_time"),
        "the message names the key:\n{err}"
    );
    assert!(!out_dir.join("energy.csv").exists(), "nothing runs");
}

/// The closed vessel on 3 ranks with a checkpoint every 5 us, started in the background,
/// with the first checkpoint waited for; returns the `mpirun` child and its ranks' pids.
fn start_with_checkpoints(out: &Path) -> (std::process::Child, Vec<u32>) {
    let case = root().join("examples/closed_vessel_tnt.toml");
    let child = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-np", "3"])
        .arg(mpi_bin())
        .args(run_args(case.to_str().unwrap(), out, &VESSEL))
        .args(["--checkpoint-every", "5e-6"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let checkpoint = out.join("checkpoint.bin");
    let t0 = std::time::Instant::now();
    while !checkpoint.exists() {
        assert!(t0.elapsed().as_secs() < 60, "no checkpoint after 60 s");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // Open MPI's mpirun starts the ranks of a one-node job as its own children
    let children = std::fs::read_to_string(format!("/proc/{0}/task/{0}/children", child.id()))
        .unwrap_or_default();
    let ranks = children
        .split_whitespace()
        .map(|p| p.parse().unwrap())
        .collect();
    (child, ranks)
}

const VESSEL: [&str; 8] = [
    "--set",
    "run.end_time=60e-6",
    "--set",
    "charges.0.n_particles=50000",
    "--set",
    "output.vtk=false",
    "--threads",
    "1",
];

/// The job of `child` within 60 s (not a hang): its exit status and what it printed.
fn ends(child: std::process::Child) -> (std::process::ExitStatus, String) {
    let id = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let out = rx
        .recv_timeout(std::time::Duration::from_secs(60))
        .unwrap_or_else(|_| {
            let _ = Command::new("kill").args(["-9", &id.to_string()]).status();
            panic!("the job did not end within 60 s")
        })
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status, text)
}

/// The vessel's run stopped in `split`, resumed on 2 ranks, has the histories of its
/// straight run by the build without MPI.
fn resumes_on_two_as_straight(split: &Path, name: &str, what: &str) {
    resume_on(2, split);
    let straight = tmp(&format!("{name}-straight"));
    let case = root().join("examples/closed_vessel_tnt.toml");
    run_serial(case.to_str().unwrap(), &straight, &VESSEL);
    assert_same_results(&straight, split, what);
}

/// A rank killed mid-run (SIGKILL) ends the job with a message naming it, not a hang, and
/// the last checkpoint resumes, on 2 ranks, to the straight run's histories.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn a_killed_rank_ends_the_job_and_the_checkpoint_resumes() {
    let split = tmp("killed");
    let (child, ranks) = start_with_checkpoints(&split);
    assert_eq!(ranks.len(), 3, "the ranks of mpirun: {ranks:?}");
    let killed = Command::new("kill")
        .args(["-9", &ranks[1].to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let (status, text) = ends(child);
    assert!(!status.success(), "the job reported success:\n{text}");
    assert!(
        text.contains("signal 9"),
        "no word of the killed rank:\n{text}"
    );
    resumes_on_two_as_straight(&split, "killed", "resumed after a killed rank");
}

/// SIGTERM to `mpirun` stops every rank after the same step, with a checkpoint and a
/// summary marked incomplete, and the run resumes on 2 ranks to the straight run's
/// histories.
#[test]
#[ignore = "needs the MPI build: scripts/test.sh runs it"]
fn sigterm_to_mpirun_checkpoints_every_rank() {
    let split = tmp("terminated");
    let (child, _) = start_with_checkpoints(&split);
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let (_, text) = ends(child);
    let s: serde_json::Value = serde_json::from_slice(&read(&split.join("summary.json"))).unwrap();
    assert_eq!(s["complete"], false, "{text}");
    assert_eq!(
        text.matches("interrupted at").count(),
        1,
        "rank 0 reports it:\n{text}"
    );
    resumes_on_two_as_straight(&split, "terminated", "resumed after SIGTERM");
}

//! Damaged and foreign checkpoints are refused by `read_checkpoint` with a message that
//! names the file and says what is wrong; reading never panics, and a checkpoint it accepts
//! resumes into the same run as the checkpoint that was written (issue 23, section 5).
//!
//! One small closed-vessel case (3000 TNT particles and its air, 10 us) is stopped at 5 us
//! with a checkpoint; its resume is the reference. Every test works on copies of that
//! checkpoint, made once.

use brisance::output::{self, checkpoint, CHECKPOINT};
use brisance::{Driver, Overrides};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const END: f64 = 10e-6;
const STOP: f64 = 5e-6;
/// More steps than a resume from STOP takes (the reference's resume takes far fewer).
const MAX_STEPS: u64 = 2000;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "brisance-checkpoint-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn vessel(seed: u64) -> brisance::Case {
    let ov = Overrides {
        set: vec![
            "charges.0.n_particles=3000".into(),
            format!("run.end_time={END:e}"),
            format!("run.seed={seed}"),
            "output.vtk=false".into(),
        ],
        resolution: None,
    };
    brisance::load_file(&root().join("examples/closed_vessel_tnt.toml"), &ov).unwrap()
}

/// A results folder of the vessel stopped at STOP with its checkpoint.
fn stopped_run(seed: u64, name: &str) -> PathBuf {
    let dir = scratch(name);
    let mut d = Driver::open(&vessel(seed), &dir, true).unwrap();
    d.stop_at = Some(STOP);
    d.run(&mut |_| {}).unwrap();
    assert!(!d.finished() && dir.join(CHECKPOINT).exists());
    dir
}

/// The histories of a run resumed from `dir`'s checkpoint to the end, as bytes; `Err` where
/// reading refuses the checkpoint. The resume writes nothing.
fn resume(dir: &Path) -> Result<Vec<u8>, String> {
    resume_counting(dir).map(|(h, _)| h)
}

/// `resume`, and the steps it took.
fn resume_counting(dir: &Path) -> Result<(Vec<u8>, u64), String> {
    let (case, state, hist) = output::read_checkpoint(dir)?;
    let mut d = Driver::from_state(&case, state, hist)
        .unwrap_or_else(|e| panic!("accepted, then refused by the driver: {e}"));
    // (step by step, so that a damaged state that would run for ever is caught)
    d.start().unwrap();
    let (first, limit) = (d.sim.step(), d.sim.step().saturating_add(MAX_STEPS));
    while !d.finished() {
        assert!(
            d.sim.step() < limit,
            "accepted, then {MAX_STEPS} steps did not finish"
        );
        d.step()
            .unwrap_or_else(|e| panic!("accepted, then the run failed: {e}"));
    }
    Ok((bincode::serialize(&d.hist).unwrap(), d.sim.step() - first))
}

struct Reference {
    resolved: String,
    bytes: Vec<u8>,
    histories: Vec<u8>,
}

/// The stopped vessel, its checkpoint's bytes and the histories of its resume (made once).
fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        let dir = stopped_run(1, "reference");
        let bytes = std::fs::read(dir.join(CHECKPOINT)).unwrap();
        let (histories, steps) =
            resume_counting(&dir).expect("the written checkpoint must be accepted");
        println!("reference: resumed from {STOP:e} s to {END:e} s in {steps} steps");
        assert!(steps < MAX_STEPS / 4);
        let resolved = std::fs::read_to_string(dir.join("case.resolved.toml")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        Reference {
            resolved,
            bytes,
            histories,
        }
    })
}

/// A copy of the reference folder with `bytes` as its checkpoint.
fn folder_with(name: &str, bytes: &[u8]) -> PathBuf {
    let d = scratch(name);
    std::fs::write(d.join("case.resolved.toml"), &reference().resolved).unwrap();
    std::fs::write(d.join(CHECKPOINT), bytes).unwrap();
    d
}

/// Reading `dir`'s checkpoint must refuse it, without a panic, with a message that names the
/// file and contains `what`.
fn assert_refused(dir: &Path, what: &[&str], label: &str) -> String {
    let r = catch_unwind(|| output::read_checkpoint(dir).map(|_| ()));
    let e = match r {
        Err(_) => panic!("{label}: reading panicked"),
        Ok(Ok(())) => panic!("{label}: accepted"),
        Ok(Err(e)) => e,
    };
    assert!(
        e.contains(CHECKPOINT),
        "{label}: the message does not name the file: {e}"
    );
    assert!(
        what.iter().any(|w| e.contains(w)),
        "{label}: expected one of {what:?} in: {e}"
    );
    e
}

/// Single-byte damage at random places, and at every byte of the header: each copy is
/// refused or resumes into byte-identical histories; never a panic, a failed resume or a
/// different result.
#[test]
fn flipped_bytes_are_refused_or_harmless() {
    let r = reference();
    let n = r.bytes.len();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(23);
    let mut at: Vec<usize> = (0..checkpoint::HEADER_LEN).collect();
    at.extend((0..1000).map(|_| rng.gen_range(0..n)));
    let dir = folder_with("flips", &r.bytes);
    let (mut refused, mut identical, mut bad) = (0, 0, vec![]);
    for &i in &at {
        let mut b = r.bytes.clone();
        b[i] ^= rng.gen_range(1..=255u8);
        std::fs::write(dir.join(CHECKPOINT), &b).unwrap();
        // (in a thread of its own, so that an accepted copy that runs for ever fails the
        // test instead of hanging it)
        let (tx, rx) = std::sync::mpsc::channel();
        let d = dir.clone();
        std::thread::spawn(move || {
            let _ = tx.send(catch_unwind(AssertUnwindSafe(|| resume(&d))));
        });
        let Ok(outcome) = rx.recv_timeout(std::time::Duration::from_secs(60)) else {
            bad.push(format!(
                "byte {i}: accepted, and its resume did not end in 60 s"
            ));
            break;
        };
        match outcome {
            Err(p) => {
                let m = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()));
                bad.push(format!("byte {i}: panic: {}", m.unwrap_or_default()));
            }
            Ok(Err(e)) => {
                assert!(e.contains(CHECKPOINT), "byte {i}: unnamed file: {e}");
                refused += 1;
            }
            Ok(Ok(h)) if h == r.histories => identical += 1,
            Ok(Ok(_)) => bad.push(format!("byte {i}: accepted with different histories")),
        }
    }
    println!(
        "{} single-byte flips of a {n}-byte checkpoint ({} in the header): {refused} refused, \
         {identical} identical, {} wrong",
        at.len(),
        checkpoint::HEADER_LEN,
        bad.len()
    );
    assert!(
        bad.is_empty(),
        "{} of {} flips:\n{}",
        bad.len(),
        at.len(),
        bad.join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn truncated_checkpoints_are_refused() {
    let r = reference();
    let n = r.bytes.len();
    let h = checkpoint::HEADER_LEN;
    for len in [0, 1, 15, 16, h - 1] {
        let d = folder_with("short", &r.bytes[..len]);
        assert_refused(&d, &["not a brisance checkpoint"], &format!("{len} bytes"));
    }
    for len in [h, h + 1, n / 2, n - 1] {
        let d = folder_with("truncated", &r.bytes[..len]);
        let e = assert_refused(&d, &["truncated"], &format!("{len} bytes"));
        assert!(e.contains(&format!("{len} bytes")), "{e}");
    }
}

#[test]
fn trailing_bytes_are_refused() {
    let r = reference();
    for extra in [1usize, 7, 4096] {
        let mut b = r.bytes.clone();
        b.extend(vec![0u8; extra]);
        let d = folder_with("trailing", &b);
        assert_refused(&d, &["trailing bytes"], &format!("{extra} extra"));
    }
    // a checkpoint written twice over itself
    let d = folder_with("twice", &[r.bytes.clone(), r.bytes.clone()].concat());
    assert_refused(&d, &["trailing bytes"], "twice");
}

/// 64 zero bytes at the start, in the header's fields, in the payload's first bytes, at
/// random places in the payload and at the end.
#[test]
fn zeroed_runs_are_refused() {
    let r = reference();
    let n = r.bytes.len();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(64);
    let mut starts = vec![0, 16, 40, checkpoint::HEADER_LEN, n / 2, n - 64];
    starts.extend((0..8).map(|_| rng.gen_range(checkpoint::HEADER_LEN..n - 64)));
    for s in starts {
        let mut b = r.bytes.clone();
        if b[s..s + 64].iter().all(|&x| x == 0) {
            continue; // nothing changed
        }
        b[s..s + 64].fill(0);
        let d = folder_with("zeroed", &b);
        assert_refused(
            &d,
            &[
                "damaged: checksum mismatch",
                "not a brisance checkpoint",
                "different version",
                "truncated",
                "trailing bytes",
            ],
            &format!("64 zeros at {s}"),
        );
    }
}

/// A checkpoint of case A in the results folder of case B (another seed) is refused, and
/// so is one whose stored case is not the case of its header; B's own checkpoint, and A's in
/// a folder without a resolved case, are accepted.
#[test]
fn foreign_checkpoints_are_refused() {
    let r = reference();
    let b = stopped_run(2, "case-b");
    output::read_checkpoint(&b).expect("B's own checkpoint");
    std::fs::write(b.join(CHECKPOINT), &r.bytes).unwrap();
    let e = assert_refused(&b, &["another case"], "A in B's folder");
    assert!(e.contains("case.resolved.toml"), "{e}");
    // alone, A's checkpoint vouches for its own case
    std::fs::remove_file(b.join("case.resolved.toml")).unwrap();
    output::read_checkpoint(&b).expect("A's checkpoint alone");
    // a well-formed frame (checksum right) whose fingerprint is not its stored case's
    let h = checkpoint::HEADER_LEN;
    let wrong = checkpoint::fingerprint("title = \"another case\"\n");
    let sealed = checkpoint::seal(read_version(&r.bytes), wrong, &r.bytes[h..]);
    std::fs::write(b.join(CHECKPOINT), &sealed).unwrap();
    assert_refused(&b, &["does not match the case fingerprint"], "relabelled");
    // and in a folder with a resolved case, the label itself is refused
    let d = folder_with("relabelled", &sealed);
    assert_refused(&d, &["another case"], "relabelled, with the folder's case");
    let _ = std::fs::remove_dir_all(&b);
}

/// A checkpoint of another version, and one of the unframed format written before, are
/// named as such.
#[test]
fn other_versions_and_the_old_format_are_named() {
    let r = reference();
    let h = checkpoint::HEADER_LEN;
    let v = read_version(&r.bytes);
    let fp: [u8; 16] = r.bytes[32..48].try_into().unwrap();
    let d = folder_with("older", &checkpoint::seal(v - 1, fp, &r.bytes[h..]));
    let e = assert_refused(&d, &["different version"], "older version");
    assert!(e.contains(&format!("checkpoint version {}", v - 1)), "{e}");
    let d = folder_with("unframed", &r.bytes[h..]);
    assert_refused(&d, &["not a brisance checkpoint"], "unframed");
}

/// A resumed run's checkpoint is of the folder's case too: stop, resume, stop again, and
/// the second checkpoint resumes into the reference's histories.
#[test]
fn a_resumed_runs_checkpoint_is_accepted() {
    let r = reference();
    let d = folder_with("again", &r.bytes);
    let mut drv = Driver::resume(&d).unwrap();
    drv.stop_at = Some(0.5 * (STOP + END));
    drv.run(&mut |_| {}).unwrap();
    assert!(!drv.finished());
    assert!(std::fs::read(d.join(CHECKPOINT)).unwrap() != r.bytes);
    assert_eq!(resume(&d).unwrap(), r.histories);
    let _ = std::fs::remove_dir_all(&d);
}

fn read_version(b: &[u8]) -> u32 {
    u32::from_le_bytes(b[20..24].try_into().unwrap())
}

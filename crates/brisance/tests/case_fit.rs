//! Cases that cannot fit are refused when the case is read, before anything is allocated
//! (issue 23 section 5): the message names the file, the line where there is one, the key
//! and what is allowed. Each test reads a case only, so it ends in milliseconds; the
//! estimate's figures are checked against a memory given here, not the machine's.

use brisance::case::memory::{check_against, estimate, Available};
use brisance::{load_file, load_str, CaseError, Overrides};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn example(name: &str) -> (String, String) {
    let p = root().join("examples").join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    (text, format!("examples/{name}"))
}

fn with(set: &[&str], resolution: Option<f64>) -> Overrides {
    Overrides {
        set: set.iter().map(|s| s.to_string()).collect(),
        resolution,
    }
}

/// `load_str` of an example with overrides, which must fail at once.
fn refused(name: &str, ov: &Overrides) -> CaseError {
    let (text, file) = example(name);
    let t = Instant::now();
    let e = load_str(&text, &file, ov).expect_err("the case was accepted");
    assert!(t.elapsed().as_secs_f64() < 2.0, "{:?}", t.elapsed());
    e
}

const SIXTEEN_GIB: f64 = 16.0 * 1024.0 * 1024.0 * 1024.0;

fn sixteen() -> Available {
    Available {
        bytes: SIXTEEN_GIB,
        source: "the test".into(),
    }
}

#[test]
fn a_plate_of_ten_billion_elements_is_refused_naming_its_key() {
    let ov = with(&["shells.0.plate.elements=[100000, 100000]"], None);
    let e = refused("airblast_al6xn_150mm.toml", &ov);
    let m = e.to_string();
    assert_eq!(e.key, "shells.0.plate.elements", "{m}");
    assert!(
        m.contains("cannot fit in memory") && m.contains("TB") && m.contains("elements fit"),
        "{m}"
    );
    // the same plate written in the file: its line is named
    let (text, file) = example("airblast_al6xn_150mm.toml");
    let text = text.replace("elements = [50, 50]", "elements = [100000, 100000]");
    let e = load_str(&text, &file, &Overrides::default()).unwrap_err();
    let line = text
        .lines()
        .position(|l| l.contains("elements = [100000"))
        .unwrap()
        + 1;
    assert_eq!(e.line, Some(line), "{e}");
    assert!(e
        .to_string()
        .starts_with(&format!("{file}:{line}: key `shells.0.plate.elements`")));
}

#[test]
fn a_billion_explosive_particles_do_not_fit_in_sixteen_gib() {
    let (text, file) = example("closed_vessel_tnt.toml");
    let ov = with(&["charges.0.n_particles=1000000000"], None);
    // (no machine memory here: the case is read with the check, then estimated)
    let case = match load_str(&text, &file, &ov) {
        Ok(c) => c,
        Err(e) => {
            // a machine of less than the ~280 GB it needs refuses it on reading
            assert_eq!(e.key, "charges.0.n_particles", "{e}");
            assert!(e.to_string().contains("cannot fit in memory"), "{e}");
            return;
        }
    };
    let (key, m) = check_against(&estimate(&case).unwrap(), &sixteen()).unwrap_err();
    assert_eq!(key, "charges.0.n_particles", "{m}");
    assert!(
        m.contains("GB (estimate)") && m.contains("particles fit"),
        "{m}"
    );
}

#[test]
fn an_equal_mass_air_is_booked_under_the_first_charge() {
    // the air-blast case's air is "equal_mass": a billion explosive particles take it to
    // 8.4 billion, and the key to change is the charge's
    let e = refused(
        "airblast_al6xn_150mm.toml",
        &with(&["charges.0.n_particles=1000000000"], None),
    );
    assert_eq!(e.key, "charges.0.n_particles", "{e}");
    assert!(e.to_string().contains("(estimate)"), "{e}");
}

#[test]
fn a_set_key_ten_thousand_levels_deep_is_refused_at_once() {
    let key = vec!["a"; 10_000].join(".");
    let e = refused(
        "free_air_tnt_15kg.toml",
        &with(&[&format!("{key}=1")], None),
    );
    let m = e.to_string();
    assert!(
        m.contains("10000 levels") && m.contains("at most 32"),
        "{}",
        &m[..m.len().min(400)]
    );
    // the message shows the key shortened, not 20,000 characters of it
    assert!(m.len() < 600, "{} characters", m.len());
    // 32 levels are still read (and refused as an unknown key, not for their depth)
    let key = vec!["a"; 32].join(".");
    let e = refused(
        "free_air_tnt_15kg.toml",
        &with(&[&format!("{key}=1")], None),
    );
    assert!(!e.to_string().contains("levels"), "{e}");
}

#[test]
fn one_air_particle_is_refused_it_has_no_temperature() {
    let e = refused(
        "free_air_tnt_15kg.toml",
        &with(&["air.n_particles=1"], None),
    );
    let m = e.to_string();
    assert_eq!(e.key, "air.n_particles", "{m}");
    assert!(m.contains(">= 2") && m.contains("temperature"), "{m}");
    // two are accepted
    let (text, file) = example("free_air_tnt_15kg.toml");
    load_str(&text, &file, &with(&["air.n_particles=2"], None)).unwrap();
}

#[test]
fn a_resolution_that_leaves_no_particle_is_refused_naming_the_count() {
    let e = refused(
        "free_air_tnt_15kg.toml",
        &Overrides {
            resolution: Some(1e-12),
            ..Default::default()
        },
    );
    let m = e.to_string();
    assert_eq!(e.key, "charges.0.n_particles", "{m}");
    assert!(e.line.is_some(), "{m}");
    assert!(
        m.contains("--resolution 1e-12") && m.contains("at least 2") && m.contains("factor"),
        "{m}"
    );
    // the air's count alone: a charge left as it is and an air of 1,000 at 1e-3
    let e = refused(
        "free_air_tnt_15kg.toml",
        &Overrides {
            set: vec![
                "charges.0.n_particles=1000000".into(),
                "air.n_particles=1000".into(),
            ],
            resolution: Some(1e-3),
        },
    );
    assert_eq!(e.key, "air.n_particles", "{e}");
}

#[test]
fn the_shipped_examples_fit_with_room_to_spare() {
    let mut files: Vec<PathBuf> = vec![];
    for dir in ["examples", "examples/buried_m46"] {
        for f in std::fs::read_dir(root().join(dir)).unwrap() {
            let p = f.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 7, "{files:?}");
    for p in &files {
        let case = load_file(Path::new(p), &Overrides::default())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let e = estimate(&case).unwrap();
        assert!(e.total() < 1e9, "{}: {:.3e} B", p.display(), e.total());
        check_against(&e, &sixteen()).unwrap();
    }
}

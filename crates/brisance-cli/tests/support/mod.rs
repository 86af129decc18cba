//! What the command-line tests share: the binary, scratch folders, and running and reading.

#![allow(dead_code)] // each test binary uses its own part of it

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brisance"))
}

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A scratch folder for one test's results, removed when the test ends well and kept for a
/// look when it fails.
pub struct Scratch(pub PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

pub fn tmp(name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("brisance-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    Scratch(d)
}

pub fn run_ok(args: &[&str]) -> String {
    let out = bin().args(args).output().unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "brisance {args:?} failed:\n{text}");
    text
}

/// `brisance run CASE --out OUT` with the option lists appended, which must succeed; its
/// output.
pub fn run_case(case: &Path, out: &Path, options: &[&[&str]]) -> String {
    let mut args = vec![
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for o in options {
        args.extend_from_slice(o);
    }
    run_ok(&args)
}

pub fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Each of `files` equal byte for byte in the results folders `a` and `b`; `what` names
/// the difference in the message ("1 and 2 threads differ").
pub fn assert_same_files(a: &Path, b: &Path, files: &[&str], what: &str) {
    for f in files {
        assert_eq!(read(&a.join(f)), read(&b.join(f)), "{f}: {what}");
    }
}

/// Writes each (name, case text, needles) into `dir` as NAME.toml and runs it: exit code 2,
/// a message naming NAME.toml and its line number and holding every needle, and no results
/// folder.
pub fn assert_each_refused(dir: &std::path::Path, cases: &[(&str, String, Vec<&str>)]) {
    for (name, text, needles) in cases {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = dir.join(format!("results-{name}"));
        let o = bin()
            .args([
                "run",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        let at = err
            .find(&format!("{name}.toml:"))
            .unwrap_or_else(|| panic!("{name}: no file name in {err}"));
        let line = &err[at + name.len() + 6..];
        assert!(
            line.starts_with(|c: char| c.is_ascii_digit()),
            "{name}: no line number in {err}"
        );
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` missing from: {err}");
        }
        assert!(!out.exists(), "{name}: a results folder was created");
    }
}

/// 64 spheres of 4 mm (pile.csv, written by `write_sand_pile`) on a free plate, a small charge above.
pub const SAND_CASE: &str = r#"
[run]
end_time = "4 ms"
[domain]
min = [-0.05, -0.05, -0.05]
max = [0.05, 0.05, 0.1]
[[charges]]
explosive = "M46"
geometry = { shape = "sphere", center = [0, 0, 0.07], radius = "5 mm" }
n_particles = 2000
[[shells]]
name = "plate"
thickness = "2 mm"
material = { model = "elastic", density = 7850, youngs_modulus = "210 GPa", poisson_ratio = 0.3 }
plate = { normal = "z", position = 0, min = [-0.04, -0.04], max = [0.04, 0.04], elements = [8, 8] }
[dem]
preset = "sand_dry"
packing = "pile.csv"
soil = { min = [-0.02, -0.02, 0.002], max = [0.02, 0.02, 0.04] }
radius = "4 mm"
box_walls = false
gravity = [0, 0, -981]
[output]
history_interval = "0.05 ms"
vtk = false
"#;

/// The 4 x 4 x 4 block of touching 4 mm spheres that `SAND_CASE` loads, as `dir/pile.csv`.
pub fn write_sand_pile(dir: &Path) {
    let r = 4e-3;
    let mut packing = String::from("x_m,y_m,z_m,radius_m\n");
    for k in 0..64 {
        let (i, j, l) = (k % 4, (k / 4) % 4, k / 16);
        let x = [
            -0.0123 + 2.05 * r * i as f64,
            -0.0123 + 2.05 * r * j as f64 + 1e-4 * l as f64,
            0.001 + 0.002 + r + 2.05 * r * l as f64,
        ];
        packing += &format!("{:e},{:e},{:e},{:e}\n", x[0], x[1], x[2], r);
    }
    std::fs::write(dir.join("pile.csv"), packing).unwrap();
}

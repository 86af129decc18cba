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

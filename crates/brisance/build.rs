//! Records the git commit the engine is built from as `BRISANCE_COMMIT`, so that every
//! `summary.json` and resolved case names the engine that made it (a results folder read
//! again months later, or a report over runs of different days, can then say which code
//! gave which numbers). `-modified` is appended when this crate's files differ from the
//! commit; `unknown` when the source is not a git checkout or git is missing.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = match git(&["rev-parse", "--short=7", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            // the crate's own files (the build script runs in the crate's folder)
            let modified =
                git(&["status", "--porcelain", "--", "."]).is_some_and(|s| !s.is_empty());
            if modified {
                format!("{c}-modified")
            } else {
                c
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=BRISANCE_COMMIT={commit}");
    // again after a commit, a checkout or a staged change, and after any source edit
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        for f in ["HEAD", "index", "refs/heads"] {
            let p = Path::new(&dir).join(f);
            if p.exists() {
                println!("cargo:rerun-if-changed={}", p.display());
            }
        }
    }
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
}

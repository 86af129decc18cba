//! `brisance validate` of a buried case before its packing is made (issue 23 section 5).

mod support;

use support::*;

/// The shipped DOB 50 case, in a folder without its packing: `validate` checks the rest,
/// says the packing is still to be made (naming the file and `brisance pack CASE`) and exits
/// 0; a bad value elsewhere in the same case is still refused (exit 2, its key named), and
/// `run` still refuses the missing packing.
#[test]
fn validate_before_the_packing_is_made_checks_the_rest() {
    let dir = tmp("validate-unpacked");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("examples/buried_m46/dob50_dry.toml")).unwrap();
    let case = dir.join("dob50_dry.toml");
    std::fs::write(&case, &text).unwrap();
    let out = run_ok(&["validate", case.to_str().unwrap()]);
    assert!(
        out.contains("sand_dob50_11mm.csv is still to be made")
            && out.contains(&format!("`brisance pack {}`", case.display()))
            && out.contains("valid"),
        "{out}"
    );
    // the resolved case names the packing to be made, not a stand-in
    assert!(
        out.contains(&format!(
            "packing = \"{}\"",
            dir.join("sand_dob50_11mm.csv").display()
        )),
        "{out}"
    );
    assert!(!dir.join("sand_dob50_11mm.csv").exists());
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        text.replace("thickness = \"8 mm\"", "thickness = \"-8 mm\""),
    )
    .unwrap();
    let o = bin()
        .args(["validate", bad.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("thickness"),
        "{err}"
    );
    let o = bin()
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            dir.join("results").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("dem.packing") && err.contains("not found"),
        "{err}"
    );
}

//! Reading, overriding and validating case files. A bad case is reported with the file,
//! line, key, the value given and what is allowed, and nothing runs.

mod bodies;
mod body_schema;
mod dem;
mod dem_schema;
pub mod memory;
pub mod presets;
pub mod schema;
mod shell_schema;
mod shells;
mod source;
mod validate;

use shells::fill_material;
use source::{apply_set, key_on_line, line_map, line_of};
pub use source::{locate, locate_message};
pub use validate::validate;

pub use bodies::{read_rigid_mesh, rigid_geometry, rigid_gravity, rigid_model};
pub use dem::{soil_laws, SoilLaws};
pub use dem_schema::*;
pub use schema::*;

use crate::geometry::Shape;
use std::fmt;
use std::path::Path;

#[derive(Debug, Clone)]
pub struct CaseError {
    pub file: String,
    pub line: Option<usize>,
    pub key: String,
    pub message: String,
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: ", self.file, l)?,
            None => write!(f, "{}: ", self.file)?,
        }
        if !self.key.is_empty() {
            write!(f, "key `{}`: ", self.key)?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for CaseError {}

/// How a case is to be modified before it is validated.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `KEY=VALUE` with a dotted path; array elements by index (`charges.0.n_particles`).
    pub set: Vec<String>,
    /// Multiplies every gas particle count given as a number.
    pub resolution: Option<f64>,
}

pub fn load_file(path: &Path, ov: &Overrides) -> Result<Case, CaseError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| CaseError {
        file: file.clone(),
        line: None,
        key: String::new(),
        message: format!("cannot read the case file: {e}"),
    })?;
    let mut case = load_str(&text, &file, ov)?;
    // mesh files are relative to the case file; the resolved case holds the full path
    let base = path.parent().unwrap_or(Path::new(""));
    for (i, sh) in case.shells.iter_mut().enumerate() {
        if let Some(m) = sh.mesh.as_mut() {
            let p = base.join(&*m);
            if !p.is_file() {
                let what = if p.is_dir() {
                    "is a folder, not a keyword file"
                } else {
                    "not found"
                };
                return Err(CaseError {
                    file: file.clone(),
                    line: locate(&text, &format!("shells.{i}.mesh")),
                    key: format!("shells.{i}.mesh"),
                    message: format!("mesh file {} {what}", p.display()),
                });
            }
            *m = p.display().to_string();
        }
    }
    // a rigid body's mesh is read here: its mass and extent are checked with the case
    if let Err((key, message)) = bodies::load_rigid_meshes(&mut case, base) {
        return Err(CaseError {
            file: file.clone(),
            line: locate(&text, &key),
            key,
            message,
        });
    }
    if let Some(d) = case.dem.as_mut() {
        if let Some(f) = d.packing.as_mut() {
            // (read by setup: `brisance validate` checks a case before its packing is made)
            *f = base.join(&*f).display().to_string();
        }
    }
    Ok(case)
}

pub fn load_str(text: &str, file: &str, ov: &Overrides) -> Result<Case, CaseError> {
    let err = |line: Option<usize>, key: &str, message: String| CaseError {
        file: file.to_string(),
        line,
        key: key.to_string(),
        message,
    };
    let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
        let line = e.span().map(|s| line_of(text, s.start));
        err(line, "", format!("malformed TOML: {}", e.message()))
    })?;
    for s in &ov.set {
        apply_set(&mut doc, s).map_err(|m| {
            let shown = abbreviate(s);
            err(None, &shown, format!("--set {shown}: {m}"))
        })?;
    }
    let edited = doc.to_string();
    // lines of the edited text back to the file's; None where --set wrote the line
    let lines = line_map(text, &edited);
    let original_line = |l: usize| {
        if ov.set.is_empty() {
            Some(l)
        } else {
            lines.get(l.wrapping_sub(1)).copied().flatten()
        }
    };
    let mut case: Case = toml::from_str(&edited).map_err(|e| {
        let line = e.span().map(|s| line_of(&edited, s.start));
        let key = e
            .span()
            .map(|s| key_on_line(&edited, s.start))
            .unwrap_or_default();
        match line {
            Some(l) if original_line(l).is_none() => err(
                None,
                &key,
                format!("{} (value set on the command line)", e.message()),
            ),
            _ => err(line.and_then(original_line), &key, e.message().to_string()),
        }
    })?;
    if let Some(f) = ov.resolution {
        if !(f > 0.0 && f.is_finite()) {
            return Err(err(
                None,
                "--resolution",
                format!("{f} is not allowed: must be > 0"),
            ));
        }
        // a count the factor takes below what gives a temperature is refused, not raised
        let scaled = |n: &mut u64, key: &str| -> Result<(), CaseError> {
            let m = ((*n as f64) * f).round();
            if m < memory::MIN_SPECIES_PARTICLES as f64 {
                return Err(err(
                    locate(&edited, key).and_then(original_line),
                    key,
                    format!(
                        "--resolution {f:e} gives {m} particles ({n} x {f:e}): at least {} per \
                         species are needed for a temperature (allowed: a factor of at least \
                         {:.3e} here)",
                        memory::MIN_SPECIES_PARTICLES,
                        (memory::MIN_SPECIES_PARTICLES as f64 - 0.5) / *n as f64
                    ),
                ));
            }
            *n = m.min(u64::MAX as f64) as u64;
            Ok(())
        };
        for (i, c) in case.charges.iter_mut().enumerate() {
            if let Some(n) = c.n_particles.as_mut() {
                scaled(n, &format!("charges.{i}.n_particles"))?;
            }
        }
        if let Some(Air {
            n_particles: Count::Number(n),
            ..
        }) = case.air.as_mut()
        {
            scaled(n, "air.n_particles")?;
        }
    }
    fill_defaults(&mut case);
    // the checks of the values, then whether the case fits in memory (before anything is
    // allocated for it)
    if let Err((path, message)) = validate(&case).and_then(|()| memory::check_fit(&case)) {
        // a value given with --set has no line in the file
        let from_command_line = ov.set.iter().any(|s| {
            s.split('=')
                .next()
                .is_some_and(|k| path.starts_with(k.trim()))
        });
        if from_command_line {
            let message = format!("{message} (value set on the command line)");
            return Err(err(None, &path, message));
        }
        return Err(err(
            locate(&edited, &path).and_then(original_line),
            &path,
            message,
        ));
    }
    Ok(case)
}

/// A `--set` assignment as messages show it: at most 80 characters.
fn abbreviate(s: &str) -> String {
    if s.chars().count() <= 80 {
        return s.to_string();
    }
    let head: String = s.chars().take(60).collect();
    format!("{head}... ({} characters)", s.chars().count())
}

/// Fill preset values and names so that the resolved case shows every value used.
fn fill_defaults(case: &mut Case) {
    for (i, c) in case.charges.iter_mut().enumerate() {
        if c.name.is_empty() {
            c.name = format!("charge{i}");
        }
        if let Some(p) = presets::explosive(&c.explosive) {
            c.explosive = p.name.to_string();
            c.density.get_or_insert(p.density);
            c.energy_density.get_or_insert(p.energy_density);
            c.gamma.get_or_insert(p.gamma);
            c.detonation_velocity.get_or_insert(p.detonation_velocity);
            c.co_volume.get_or_insert(p.co_volume);
        }
        if c.detonation.points.is_empty() {
            c.detonation.points.push(c.geometry.center());
        }
    }
    if let Some(a) = case.air.as_mut() {
        if a.preset == "air" {
            a.density.get_or_insert(presets::AIR.density);
            a.energy_density.get_or_insert(presets::AIR.energy_density);
            a.gamma.get_or_insert(presets::AIR.gamma);
        }
    }
    for sh in &mut case.shells {
        fill_material(&mut sh.material);
    }
    for b in &mut case.rigid_bodies {
        bodies::fill_rigid(b);
    }
    if let Some(d) = case.dem.as_mut() {
        dem::fill_dem(d);
    }
    if case.output.history_interval == 0.0 {
        case.output.history_interval = case.run.end_time / 200.0;
    }
    if case.output.snapshot_interval == 0.0 {
        case.output.snapshot_interval = case.run.end_time / 10.0;
    }
}

type Invalid = (String, String);

fn check(ok: bool, path: impl Into<String>, msg: impl Into<String>) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err((path.into(), msg.into()))
    }
}

fn range(path: &str, v: f64, lo: f64, hi: f64, lo_open: bool, unit: &str) -> Result<(), Invalid> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    let lo_s = if lo_open {
        format!("> {lo}")
    } else {
        format!(">= {lo}")
    };
    let hi_s = if hi.is_finite() {
        format!(" and <= {hi}")
    } else {
        String::new()
    };
    check(
        ok,
        path,
        format!("value {v} is not allowed: must be {lo_s}{hi_s} {unit}"),
    )
}

fn positive(path: &str, v: f64, unit: &str) -> Result<(), Invalid> {
    range(path, v, 0.0, f64::INFINITY, true, unit)
}

fn check_shape(path: &str, s: &Shape, allow_plane: bool) -> Result<(), Invalid> {
    match s {
        Shape::Sphere { radius, .. } => positive(&format!("{path}.radius"), *radius, "m"),
        Shape::Cylinder {
            axis,
            radius,
            length,
            ..
        } => {
            positive(&format!("{path}.radius"), *radius, "m")?;
            positive(&format!("{path}.length"), *length, "m")?;
            check(
                crate::geometry::norm(*axis) > 0.0,
                format!("{path}.axis"),
                "the axis must not be zero",
            )
        }
        Shape::Box { min, max } => check(
            (0..3).all(|k| max[k] > min[k]),
            format!("{path}.max"),
            format!("box max {max:?} must exceed min {min:?} on every axis"),
        ),
        Shape::Plane { normal, .. } => {
            check(
                allow_plane,
                format!("{path}.shape"),
                "a plane is allowed only for walls; use sphere, cylinder or box",
            )?;
            check(
                crate::geometry::norm(*normal) > 0.0,
                format!("{path}.normal"),
                "the normal must not be zero",
            )
        }
    }
}

/// Fraction of a shape's volume inside the domain, where the domain may cut it only on
/// mirror planes (reflecting faces through the shape's centre). `None` if the shape pokes
/// out elsewhere.
pub fn fraction_in_domain(s: &Shape, d: &Domain) -> Result<f64, String> {
    let (lo, hi) = s.bounding_box();
    let c = s.center();
    let mut frac = 1.0;
    let tol = 1e-9 * (0..3).map(|k| d.max[k] - d.min[k]).fold(0.0, f64::max);
    for k in 0..3 {
        for (side, bound, out) in [
            (0, d.min[k], lo[k] < d.min[k] - tol),
            (1, d.max[k], hi[k] > d.max[k] + tol),
        ] {
            if !out {
                continue;
            }
            let face = 2 * k + side;
            let mirror = d.faces.get(face).reflects();
            if mirror && (c[k] - bound).abs() <= tol && s.mirror_symmetric(k) {
                frac *= 0.5;
            } else {
                return Err(format!(
                    "it extends outside the domain across face {} ({:?}); a {} may be cut by the domain \
                     only on a reflect/symmetry face through its centre",
                    FACE_NAMES[face],
                    d.faces.get(face),
                    s.kind()
                ));
            }
        }
    }
    Ok(frac)
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = r#"
[run]
end_time = "0.1 ms"

[domain]
min = [0, 0, 0]
max = [1, 1, 1]

[[charges]]
explosive = "TNT"
n_particles = 1000
geometry = { shape = "sphere", center = [0.5, 0.5, 0.5], radius = 0.05 }
"#;

    fn load(t: &str, set: &[&str]) -> Result<Case, CaseError> {
        let ov = Overrides {
            set: set.iter().map(|s| s.to_string()).collect(),
            resolution: None,
        };
        load_str(t, "case.toml", &ov)
    }

    #[test]
    fn good_case_fills_preset() {
        let c = load(OK, &[]).unwrap();
        assert_eq!(c.charges[0].density, Some(1630.0));
        assert!((c.run.end_time - 1e-4).abs() < 1e-18);
    }

    #[test]
    fn unknown_key_names_line_and_key() {
        let t = OK.replace("explosive = \"TNT\"", "explosive = \"TNT\"\ndensty = 5");
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(e.contains("case.toml:11"), "{e}");
        assert!(e.contains("densty") && e.contains("expected one of"), "{e}");
    }

    #[test]
    fn negative_density_names_line_key_and_range() {
        let t = OK.replace("explosive = \"TNT\"", "explosive = \"TNT\"\ndensity = -5");
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(e.contains("case.toml:11"), "{e}");
        assert!(
            e.contains("charges.0.density") && e.contains("must be > 0"),
            "{e}"
        );
    }

    #[test]
    fn lists_points_and_cell_size_take_units() {
        let t = OK.replace(
            "radius = 0.05 }",
            "radius = 0.05 }\ndetonation = { points = [[0.5, \"0.5 m\", \"450 mm\"]] }\n\
             [gas]\ncell_size = \"20 mm\"\n[air]\nn_particles = 1000\n\
             [front]\ncenter = [\"50 cm\", 0.5, 0.5]\n\
             [output]\nsnapshot_times = [\"10 us\", 2e-5]",
        );
        let c = load(&t, &[]).unwrap();
        assert_eq!(c.charges[0].detonation.points, vec![[0.5, 0.5, 0.45]]);
        assert_eq!(c.gas.cell_size, Auto::Value(0.02));
        assert_eq!(c.front.as_ref().unwrap().center, Some([0.5, 0.5, 0.5]));
        assert!((c.output.snapshot_times[0] - 1e-5).abs() < 1e-18);
        assert_eq!(c.output.snapshot_times[1], 2e-5);
        let t = OK.replace(
            "end_time = \"0.1 ms\"",
            "end_time = \"0.1 ms\"\n[gas]\ncell_size = \"big\"",
        );
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(e.contains("gas.cell_size") && e.contains("`big`"), "{e}");
    }

    #[test]
    fn set_keeps_the_file_line_numbers() {
        // a key added to [run] by --set: the error further down keeps its file line
        let t = OK.replace("explosive = \"TNT\"", "explosive = \"TNT\"\ndensity = -5");
        let e = load(&t, &["run.seed=3"]).unwrap_err().to_string();
        assert!(
            e.contains("case.toml:11") && e.contains("charges.0.density"),
            "{e}"
        );
        // a bad value written by --set has no line in the file
        let e = load(OK, &["charges.0.n_particles=\"many\""])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("value set on the command line") && e.starts_with("case.toml: key"),
            "{e}"
        );
        // a bad value in the file, after a line --set changed, keeps its line
        let t = OK.replace("n_particles = 1000", "n_particles = \"many\"");
        let e = load(&t, &["run.end_time=\"0.2 ms\""])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("case.toml:11") && e.contains("n_particles"),
            "{e}"
        );
    }

    #[test]
    fn charge_outside_domain() {
        let t = OK.replace("center = [0.5, 0.5, 0.5]", "center = [0.98, 0.5, 0.5]");
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(e.contains("case.toml:12") && e.contains("x_max"), "{e}");
    }

    #[test]
    fn malformed_value() {
        let t = OK.replace("n_particles = 1000", "n_particles = \"many\"");
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(
            e.contains("case.toml:11") && e.contains("n_particles"),
            "{e}"
        );
        let t = OK.replace("end_time = \"0.1 ms\"", "end_time = \"0.1 fortnights\"");
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(
            e.contains("case.toml:3") && e.contains("allowed units"),
            "{e}"
        );
    }

    #[test]
    fn charge_names_must_be_unique_column_names() {
        let t = OK.replace("explosive = \"TNT\"", "explosive = \"TNT\"\nname = \"air\"");
        let e = load(&t, &[]).unwrap_err().to_string();
        assert!(
            e.contains("charges.0.name") && e.contains("not \"air\""),
            "{e}"
        );
    }

    #[test]
    fn set_overrides_by_dotted_path() {
        let c = load(
            OK,
            &[
                "gas.model=cpm",
                "run.end_time=0.2e-3",
                "charges.0.n_particles=64",
            ],
        )
        .unwrap();
        assert_eq!(c.gas.model, ExchangeModel::Cpm);
        assert_eq!(c.run.end_time, 0.2e-3);
        assert_eq!(c.charges[0].n_particles, Some(64));
        let e = load(OK, &["gas.model=lbm"]).unwrap_err().to_string();
        assert!(e.contains("model") && e.contains("pbm"), "{e}");
    }
}

//! Reading, overriding and validating case files. A bad case is reported with the file,
//! line, key, the value given and what is allowed, and nothing runs.

pub mod presets;
pub mod schema;
mod shell_schema;
mod shells;

use shells::{fill_material, validate_shell};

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
                return Err(CaseError {
                    file: file.clone(),
                    line: locate(&text, &format!("shells.{i}.mesh")),
                    key: format!("shells.{i}.mesh"),
                    message: format!("mesh file {} not found", p.display()),
                });
            }
            *m = p.display().to_string();
        }
    }
    // a mesh file is input too: its errors (with its own file and line) stop the run here
    for (i, sh) in case.shells.iter().enumerate() {
        if let Err(m) = crate::sim::shells::ShellBody::from_case(sh, Path::new("")) {
            let key = if sh.mesh.is_some() {
                format!("shells.{i}.mesh")
            } else {
                format!("shells.{i}.plate")
            };
            return Err(CaseError {
                file: file.clone(),
                line: locate(&text, &key),
                key,
                message: m,
            });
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
        apply_set(&mut doc, s).map_err(|m| err(None, s, format!("--set {s}: {m}")))?;
    }
    let edited = doc.to_string();
    let mut case: Case = toml::from_str(&edited).map_err(|e| {
        let line = e.span().map(|s| line_of(&edited, s.start));
        let key = e
            .span()
            .map(|s| key_on_line(&edited, s.start))
            .unwrap_or_default();
        err(line, &key, e.message().to_string())
    })?;
    if let Some(f) = ov.resolution {
        if !(f > 0.0 && f.is_finite()) {
            return Err(err(
                None,
                "--resolution",
                format!("{f} is not allowed: must be > 0"),
            ));
        }
        for c in &mut case.charges {
            if let Some(n) = c.n_particles.as_mut() {
                *n = ((*n as f64) * f).round().max(2.0) as u64;
            }
        }
        if let Some(Air {
            n_particles: Count::Number(n),
            ..
        }) = case.air.as_mut()
        {
            *n = ((*n as f64) * f).round().max(1.0) as u64;
        }
    }
    fill_defaults(&mut case);
    if let Err((path, message)) = validate(&case) {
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
        return Err(err(locate(&edited, &path), &path, message));
    }
    Ok(case)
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

pub fn validate(case: &Case) -> Result<(), Invalid> {
    let r = &case.run;
    positive("run.end_time", r.end_time, "s")?;
    range(
        "run.cell_courant",
        r.cell_courant,
        0.0,
        2.0,
        true,
        "(cells per step)",
    )?;
    range("run.max_dt", r.max_dt, 0.0, f64::INFINITY, false, "s")?;
    range(
        "run.collision_courant",
        r.collision_courant,
        0.0,
        100.0,
        false,
        "(collisions per step)",
    )?;
    let d = &case.domain;
    for k in 0..3 {
        check(
            d.max[k] > d.min[k] && d.max[k].is_finite() && d.min[k].is_finite(),
            "domain.max",
            format!(
                "domain max {:?} must exceed min {:?} on every axis",
                d.max, d.min
            ),
        )?;
    }
    let g = &case.gas;
    range(
        "gas.relaxation_number",
        g.relaxation_number,
        1.0,
        1e6,
        false,
        "",
    )?;
    match &g.cell_size {
        Auto::Word(w) => check(
            w == "auto",
            "gas.cell_size",
            format!("`{w}` is not allowed: a length in m or \"auto\""),
        )?,
        Auto::Value(v) => positive("gas.cell_size", *v, "m")?,
    }
    range("gas.cell_factor", g.cell_factor, 0.1, 10.0, false, "")?;
    range(
        "gas.subcell_target",
        g.subcell_target as f64,
        2.0,
        1e5,
        false,
        "particles",
    )?;
    range(
        "gas.air_mean_free_path",
        g.air_mean_free_path,
        0.0,
        100.0,
        true,
        "ambient spacings",
    )?;

    check(
        !case.charges.is_empty() || case.air.is_some() || !case.shells.is_empty(),
        "charges",
        "the case has nothing to simulate: give a [[charges]], an [air] or a [[shells]] table",
    )?;
    range(
        "run.particle_end_time",
        r.particle_end_time,
        0.0,
        r.end_time,
        false,
        "s (at most run.end_time)",
    )?;
    range(
        "run.ring_down_fraction",
        r.ring_down_fraction,
        0.0,
        1.0,
        true,
        "(of the peak kinetic energy)",
    )?;
    range("run.shell_courant", r.shell_courant, 0.0, 1.0, true, "")?;
    let mut charge_names: Vec<&str> = vec![];
    for (i, c) in case.charges.iter().enumerate() {
        let p = format!("charges.{i}");
        check(
            !c.name.is_empty()
                && c.name != "air"
                && !charge_names.contains(&c.name.as_str())
                && c.name
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-'),
            format!("{p}.name"),
            format!(
                "charge name `{}` is not allowed: names must be unique, not \"air\", and hold only \
                 letters, digits, '_' and '-' (they become CSV columns)",
                c.name
            ),
        )?;
        charge_names.push(&c.name);
        check(
            c.explosive == "user" || presets::explosive(&c.explosive).is_some(),
            format!("{p}.explosive"),
            format!(
                "unknown explosive `{}`; allowed: {}, or \"user\" with explicit values",
                c.explosive,
                presets::EXPLOSIVES
                    .iter()
                    .map(|e| e.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )?;
        let need = |v: Option<f64>, k: &str| -> Result<f64, Invalid> {
            v.ok_or((
                format!("{p}.{k}"),
                "missing: required when explosive = \"user\"".to_string(),
            ))
        };
        positive(
            &format!("{p}.density"),
            need(c.density, "density")?,
            "kg/m^3",
        )?;
        positive(
            &format!("{p}.energy_density"),
            need(c.energy_density, "energy_density")?,
            "J/m^3",
        )?;
        range(
            &format!("{p}.gamma"),
            need(c.gamma, "gamma")?,
            1.0,
            5.0 / 3.0,
            true,
            "",
        )?;
        positive(
            &format!("{p}.detonation_velocity"),
            need(c.detonation_velocity, "detonation_velocity")?,
            "m/s",
        )?;
        range(
            &format!("{p}.co_volume"),
            need(c.co_volume, "co_volume")?,
            0.0,
            0.9,
            false,
            "(fraction of the charge volume)",
        )?;
        check_shape(&format!("{p}.geometry"), &c.geometry, false)?;
        fraction_in_domain(&c.geometry, d)
            .map_err(|m| (format!("{p}.geometry"), format!("charge `{}`: {m}", c.name)))?;
        if i == 0 {
            check(
                c.n_particles.is_some(),
                format!("{p}.n_particles"),
                "missing: the first charge sets the particle mass",
            )?;
        }
        if let Some(n) = c.n_particles {
            range(
                &format!("{p}.n_particles"),
                n as f64,
                2.0,
                1e9,
                false,
                "particles",
            )?;
        }
        range(
            &format!("{p}.detonation.time"),
            c.detonation.time,
            0.0,
            f64::INFINITY,
            false,
            "s",
        )?;
        for (j, pt) in c.detonation.points.iter().enumerate() {
            check(
                pt.iter().all(|x| x.is_finite()),
                format!("{p}.detonation.points.{j}"),
                "must be finite",
            )?;
        }
    }
    if let Some(a) = &case.air {
        check(
            a.preset == "air" || a.preset == "user",
            "air.preset",
            format!(
                "unknown air preset `{}`; allowed: \"air\", or \"user\" with explicit values",
                a.preset
            ),
        )?;
        let need = |v: Option<f64>, k: &str| -> Result<f64, Invalid> {
            v.ok_or((
                format!("air.{k}"),
                "missing: required when preset = \"user\"".to_string(),
            ))
        };
        positive("air.density", need(a.density, "density")?, "kg/m^3")?;
        positive(
            "air.energy_density",
            need(a.energy_density, "energy_density")?,
            "J/m^3",
        )?;
        range(
            "air.gamma",
            need(a.gamma, "gamma")?,
            1.0,
            5.0 / 3.0,
            true,
            "",
        )?;
        match &a.n_particles {
            Count::Number(n) => range("air.n_particles", *n as f64, 1.0, 1e9, false, "particles")?,
            Count::Rule(w) => {
                check(
                    w == "equal_mass",
                    "air.n_particles",
                    format!("`{w}` is not allowed: a count or \"equal_mass\""),
                )?;
                check(
                    !case.charges.is_empty(),
                    "air.n_particles",
                    "\"equal_mass\" needs a charge to take the particle mass from",
                )?;
            }
        }
        if let Some(reg) = &a.region {
            check_shape("air.region", reg, false)?;
            fraction_in_domain(reg, d)
                .map_err(|m| ("air.region".to_string(), format!("air region: {m}")))?;
        }
        for (j, e) in a.exclude.iter().enumerate() {
            check_shape(&format!("air.exclude.{j}"), e, false)?;
        }
    }
    let mut names: Vec<&str> = vec![];
    for (i, w) in case.walls.iter().enumerate() {
        let p = format!("walls.{i}");
        check(
            !w.name.is_empty() && !names.contains(&w.name.as_str()),
            format!("{p}.name"),
            format!("wall name `{}` is empty or used twice", w.name),
        )?;
        names.push(&w.name);
        check_shape(&format!("{p}.geometry"), &w.geometry, true)?;
        check(
            !matches!(w.geometry, Shape::Cylinder { .. }),
            format!("{p}.geometry.shape"),
            "cylinder walls are not supported yet; allowed: plane, box, sphere",
        )?;
    }
    let mut part_names: Vec<&str> = vec![];
    for (i, sh) in case.shells.iter().enumerate() {
        validate_shell(&format!("shells.{i}"), sh, d)?;
        check(
            !names.contains(&sh.name.as_str()) && !part_names.contains(&sh.name.as_str()),
            format!("shells.{i}.name"),
            format!("shell name `{}` is used twice or by a wall", sh.name),
        )?;
        part_names.push(&sh.name);
    }
    let mut snames: Vec<&str> = vec![];
    for (i, s) in case.sensors.iter().enumerate() {
        let p = format!("sensors.{i}");
        check(
            !s.name.is_empty() && !snames.contains(&s.name.as_str()),
            format!("{p}.name"),
            format!("sensor name `{}` is empty or used twice", s.name),
        )?;
        check(
            s.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'),
            format!("{p}.name"),
            "sensor names may hold only letters, digits, '_' and '-' (they become CSV columns)",
        )?;
        snames.push(&s.name);
        let ok = if let Some(face) = s.wall.strip_prefix("domain.") {
            match FACE_NAMES.iter().position(|f| *f == face) {
                Some(k) => d.faces.get(k).reflects(),
                None => false,
            }
        } else {
            names.contains(&s.wall.as_str()) || part_names.contains(&s.wall.as_str())
        };
        check(
            ok,
            format!("{p}.wall"),
            format!(
                "`{}` is not a wall: allowed are the wall names [{}], the shell names [{}] and the reflecting domain faces as \"domain.x_min\" ... \"domain.z_max\"",
                s.wall,
                names.join(", "),
                part_names.join(", ")
            ),
        )?;
        if let Some(patch) = &s.patch {
            positive(&format!("{p}.patch.radius"), patch.radius, "m")?;
        }
    }
    if let Some(f) = &case.front {
        check(
            case.air.is_some(),
            "front",
            "the shock-front tracker measures the air: the case needs an [air] table",
        )?;
        check(
            f.center.is_some() || !case.charges.is_empty(),
            "front.center",
            "missing: no charge to take it from",
        )?;
        positive("front.shell_width", f.shell_width, "m")?;
        range(
            "front.threshold",
            f.threshold,
            1.0,
            1e6,
            true,
            "(times ambient pressure)",
        )?;
    }
    let o = &case.output;
    positive("output.history_interval", o.history_interval, "s")?;
    positive("output.snapshot_interval", o.snapshot_interval, "s")?;
    for (i, t) in o.snapshot_times.iter().enumerate() {
        range(
            &format!("output.snapshot_times.{i}"),
            *t,
            0.0,
            f64::INFINITY, // later than end_time: a shortened run just does not reach it
            false,
            "s",
        )?;
    }
    Ok(())
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())]
        .bytes()
        .filter(|&b| b == b'\n')
        .count()
        + 1
}

/// The key written at the start of the line holding `offset`, for messages of the TOML
/// reader that point at a value.
fn key_on_line(text: &str, offset: usize) -> String {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |p| p + 1);
    let line = text[start..].lines().next().unwrap_or("");
    match line.split_once('=') {
        Some((k, _)) => k.trim().to_string(),
        None => line
            .trim()
            .trim_matches(|c| c == '[' || c == ']')
            .to_string(),
    }
}

/// Line of the key at a dotted path (`charges.0.density`), or of the nearest existing parent.
pub fn locate(text: &str, path: &str) -> Option<usize> {
    let doc = toml_edit::ImDocument::parse(text.to_string()).ok()?;
    let segs: Vec<&str> = path.split('.').collect();
    let mut best = None;
    walk_table(text, doc.as_table(), &segs, &mut best);
    best
}

fn walk_table(text: &str, t: &dyn toml_edit::TableLike, segs: &[&str], best: &mut Option<usize>) {
    let Some((seg, rest)) = segs.split_first() else {
        return;
    };
    let Some(it) = t.get(seg) else { return };
    if let Some(s) = t.key(seg).and_then(|k| k.span()).or_else(|| it.span()) {
        *best = Some(line_of(text, s.start));
    }
    walk_item(text, it, rest, best);
}

fn walk_item(text: &str, it: &toml_edit::Item, segs: &[&str], best: &mut Option<usize>) {
    let Some((seg, rest)) = segs.split_first() else {
        return;
    };
    if let Ok(i) = seg.parse::<usize>() {
        match it {
            toml_edit::Item::ArrayOfTables(a) => {
                if let Some(t) = a.get(i) {
                    if let Some(s) = t.span() {
                        *best = Some(line_of(text, s.start));
                    }
                    walk_table(text, t, rest, best);
                }
            }
            toml_edit::Item::Value(toml_edit::Value::Array(a)) => {
                if let Some(v) = a.get(i) {
                    if let Some(s) = v.span() {
                        *best = Some(line_of(text, s.start));
                    }
                    if let toml_edit::Value::InlineTable(t) = v {
                        walk_table(text, t, rest, best);
                    }
                }
            }
            _ => {}
        }
    } else if let Some(t) = it.as_table_like() {
        walk_table(text, t, segs, best);
    }
}

fn apply_set(doc: &mut toml_edit::DocumentMut, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let key = key.trim();
    let value = value.trim();
    let parsed: toml_edit::Value = value
        .parse()
        .unwrap_or_else(|_| toml_edit::Value::from(value.to_string()));
    let segs: Vec<&str> = key.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("`{key}` is not a dotted key path"));
    }
    let mut item: &mut toml_edit::Item = doc.as_item_mut();
    for (n, seg) in segs.iter().enumerate() {
        let last = n + 1 == segs.len();
        if let Ok(i) = seg.parse::<usize>() {
            match item {
                toml_edit::Item::ArrayOfTables(a) => {
                    let len = a.len();
                    let t = a
                        .get_mut(i)
                        .ok_or(format!("index {i} out of range (there are {len})"))?;
                    if last {
                        return Err("cannot replace a whole table".into());
                    }
                    // continue inside the table: remaining segments
                    let rest = segs[n + 1..].join(".");
                    return set_in_table(t, &rest, parsed);
                }
                toml_edit::Item::Value(toml_edit::Value::Array(a)) => {
                    let len = a.len();
                    if last {
                        let slot = a
                            .get_mut(i)
                            .ok_or(format!("index {i} out of range (there are {len})"))?;
                        *slot = parsed;
                        return Ok(());
                    }
                    return Err("cannot descend into an array value".into());
                }
                _ => return Err(format!("`{seg}`: not an array")),
            }
        } else if last {
            let tl = item
                .as_table_like_mut()
                .ok_or(format!("`{seg}`: parent is not a table"))?;
            tl.insert(seg, toml_edit::Item::Value(parsed));
            return Ok(());
        } else {
            let tl = item
                .as_table_like_mut()
                .ok_or(format!("`{seg}`: parent is not a table"))?;
            if tl.get(seg).is_none() {
                tl.insert(seg, toml_edit::Item::Table(toml_edit::Table::new()));
            }
            item = tl.get_mut(seg).unwrap();
        }
    }
    Ok(())
}

fn set_in_table(t: &mut toml_edit::Table, rest: &str, v: toml_edit::Value) -> Result<(), String> {
    let mut doc = toml_edit::DocumentMut::new();
    std::mem::swap(doc.as_table_mut(), t);
    let r = apply_set(&mut doc, &format!("{rest}={v}"));
    std::mem::swap(doc.as_table_mut(), t);
    r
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

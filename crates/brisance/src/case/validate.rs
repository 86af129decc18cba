//! Validation of a whole case, section by section (the shells in `shells.rs`): each check
//! names the key, the value and what is allowed.

use super::shells::validate_shell;
use super::*;

pub fn validate(case: &Case) -> Result<(), Invalid> {
    validate_steps(&case.run)?;
    validate_domain(&case.domain)?;
    validate_gas(&case.gas)?;
    check(
        !case.charges.is_empty() || case.air.is_some() || !case.shells.is_empty(),
        "charges",
        "the case has nothing to simulate: give a [[charges]], an [air] or a [[shells]] table",
    )?;
    validate_phases(&case.run)?;
    validate_charges(case)?;
    validate_air(case)?;
    let names = validate_walls(case)?;
    let part_names = validate_shells(case, &names)?;
    let taken: Vec<&str> = names.iter().chain(&part_names).copied().collect();
    super::bodies::validate_rigid_bodies(case, &taken, &part_names)?;
    if let Some(dm) = &case.dem {
        super::dem::validate_dem(dm, &case.domain)?;
    }
    validate_sensors(case, &names, &part_names)?;
    validate_front(case)?;
    validate_output(case)
}

/// The bounds on the step: its end, the Courant numbers and the longest step.
fn validate_steps(r: &Run) -> Result<(), Invalid> {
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
    Ok(())
}

fn validate_domain(d: &Domain) -> Result<(), Invalid> {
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
    Ok(())
}

/// The gas's exchange rule and collision cells.
fn validate_gas(g: &Gas) -> Result<(), Invalid> {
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
    Ok(())
}

/// The blast phase and the shells' ring-down and sub-step.
fn validate_phases(r: &Run) -> Result<(), Invalid> {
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
    if r.rebalance_imbalance != 0.0 {
        range(
            "run.rebalance_imbalance",
            r.rebalance_imbalance,
            1.0,
            1e3,
            true,
            "(times the mean; or 0, never)",
        )?;
    }
    Ok(())
}

/// The rigid walls; returns their names.
fn validate_walls(case: &Case) -> Result<Vec<&str>, Invalid> {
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
    Ok(names)
}

/// The shell parts, each named once among the walls and the shells; returns their names.
fn validate_shells<'a>(case: &'a Case, names: &[&str]) -> Result<Vec<&'a str>, Invalid> {
    let d = &case.domain;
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
    Ok(part_names)
}

fn validate_charges(case: &Case) -> Result<(), Invalid> {
    let d = &case.domain;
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
    Ok(())
}

fn validate_air(case: &Case) -> Result<(), Invalid> {
    let d = &case.domain;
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
            Count::Number(n) => range(
                "air.n_particles",
                *n as f64,
                super::memory::MIN_SPECIES_PARTICLES as f64,
                1e9,
                false,
                "particles (a species needs at least 2 for a temperature)",
            )?,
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
    Ok(())
}

fn validate_sensors(case: &Case, names: &[&str], part_names: &[&str]) -> Result<(), Invalid> {
    let d = &case.domain;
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
    Ok(())
}

fn validate_front(case: &Case) -> Result<(), Invalid> {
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
    Ok(())
}

fn validate_output(case: &Case) -> Result<(), Invalid> {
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
        check(
            i == 0 || *t > o.snapshot_times[i - 1],
            format!("output.snapshot_times.{i}"),
            format!(
                "{t} s is not later than the time before it ({} s): the times must increase",
                o.snapshot_times[i.saturating_sub(1)]
            ),
        )?;
    }
    Ok(())
}

//! The `[[shells]]` section: material presets filled in, and validation of plates, meshes,
//! materials, points, pressures and constraints, with the key and the allowed range.

use super::{check, check_shape, positive, range, Invalid};
use super::{Domain, MaterialInput, Shell};

/// Fill the values of a material preset that the case does not give itself.
pub(super) fn fill_material(m: &mut MaterialInput) {
    use crate::shell::Material;
    let Some((p, _)) = crate::shell::preset(&m.preset) else {
        return;
    };
    match p {
        Material::Elastic {
            density,
            youngs_modulus,
            poisson_ratio,
        } => {
            m.model.get_or_insert("elastic".into());
            m.density.get_or_insert(density);
            m.youngs_modulus.get_or_insert(youngs_modulus);
            m.poisson_ratio.get_or_insert(poisson_ratio);
        }
        Material::ModifiedJohnsonCook {
            density,
            youngs_modulus,
            poisson_ratio,
            yield_stress,
            hardening_modulus,
            hardening_exponent,
            rate_coefficient,
            reference_strain_rate,
            thermal_exponent,
            room_temperature,
            melting_temperature,
            taylor_quinney,
            heat_capacity,
            adiabatic,
        } => {
            m.model.get_or_insert("modified_johnson_cook".into());
            m.density.get_or_insert(density);
            m.youngs_modulus.get_or_insert(youngs_modulus);
            m.poisson_ratio.get_or_insert(poisson_ratio);
            m.yield_stress.get_or_insert(yield_stress);
            m.hardening_modulus.get_or_insert(hardening_modulus);
            m.hardening_exponent.get_or_insert(hardening_exponent);
            m.rate_coefficient.get_or_insert(rate_coefficient);
            m.reference_strain_rate.get_or_insert(reference_strain_rate);
            m.thermal_exponent.get_or_insert(thermal_exponent);
            m.room_temperature.get_or_insert(room_temperature);
            m.melting_temperature.get_or_insert(melting_temperature);
            m.taylor_quinney.get_or_insert(taylor_quinney);
            m.heat_capacity.get_or_insert(heat_capacity);
            m.adiabatic.get_or_insert(adiabatic);
        }
    }
}

fn column_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

pub(super) fn validate_shell(p: &str, sh: &Shell, d: &Domain) -> Result<(), Invalid> {
    check(
        column_name(&sh.name),
        format!("{p}.name"),
        format!(
            "shell name `{}` is not allowed: letters, digits, '_' and '-' only (it names CSV columns)",
            sh.name
        ),
    )?;
    check(
        sh.plate.is_some() != sh.mesh.is_some(),
        format!("{p}.plate"),
        "give exactly one of `plate` (a generated plate) and `mesh` (a keyword file)",
    )?;
    if let Some(t) = sh.thickness {
        positive(&format!("{p}.thickness"), t, "m")?;
    } else {
        check(
            sh.mesh.is_some(),
            format!("{p}.thickness"),
            "missing: a generated plate needs a thickness",
        )?;
    }
    range(
        &format!("{p}.integration_points"),
        sh.integration_points as f64,
        1.0,
        10.0,
        false,
        "points",
    )?;
    range(&format!("{p}.hourglass"), sh.hourglass, 0.0, 1.0, false, "")?;
    range(
        &format!("{p}.back_pressure"),
        sh.back_pressure,
        0.0,
        f64::INFINITY,
        false,
        "Pa",
    )?;
    range(
        &format!("{p}.smooth_radius"),
        sh.smooth_radius,
        0.0,
        f64::INFINITY,
        false,
        "m",
    )?;
    range(
        &format!("{p}.impulse_decay_time"),
        sh.impulse_decay_time,
        0.0,
        f64::INFINITY,
        false,
        "s",
    )?;
    if let Some(pl) = &sh.plate {
        validate_plate(&format!("{p}.plate"), pl, d)?;
    }
    validate_material(&format!("{p}.material"), &sh.material)?;
    let mut seen: Vec<&str> = vec![];
    for (j, pt) in sh.points.iter().enumerate() {
        check(
            column_name(&pt.name) && !seen.contains(&pt.name.as_str()),
            format!("{p}.points.{j}.name"),
            "point names must be unique and hold only letters, digits, '_' and '-'",
        )?;
        seen.push(&pt.name);
    }
    if let Some(pr) = &sh.pressure {
        check(
            !pr.curve.is_empty() && pr.curve.windows(2).all(|w| w[1][0] > w[0][0]),
            format!("{p}.pressure.curve"),
            "the curve needs at least one [time, factor] pair, times increasing",
        )?;
    }
    for (j, c) in sh.constraints.iter().enumerate() {
        check_shape(&format!("{p}.constraints.{j}.region"), &c.region, true)?;
    }
    Ok(())
}

/// A generated plate: its mesh size, its extent inside the domain and its window.
fn validate_plate(q: &str, pl: &super::PlateInput, d: &Domain) -> Result<(), Invalid> {
    range(
        &format!("{q}.elements.0"),
        pl.elements[0] as f64,
        1.0,
        1e5,
        false,
        "",
    )?;
    range(
        &format!("{q}.elements.1"),
        pl.elements[1] as f64,
        1.0,
        1e5,
        false,
        "",
    )?;
    check(
        pl.max[0] > pl.min[0] && pl.max[1] > pl.min[1],
        format!("{q}.max"),
        format!("plate max {:?} must exceed min {:?}", pl.max, pl.min),
    )?;
    let n = pl.normal.index();
    let (a, b) = ((n + 1) % 3, (n + 2) % 3);
    let tol = 1e-9;
    let inside = pl.position >= d.min[n] - tol
        && pl.position <= d.max[n] + tol
        && pl.min[0] >= d.min[a] - tol
        && pl.max[0] <= d.max[a] + tol
        && pl.min[1] >= d.min[b] - tol
        && pl.max[1] <= d.max[b] + tol;
    check(
        inside,
        format!("{q}.min"),
        format!(
            "the plate ({} = {}, {:?} .. {:?} in the other axes) lies outside the domain {:?} .. {:?}",
            ["x", "y", "z"][n], pl.position, pl.min, pl.max, d.min, d.max
        ),
    )?;
    check(
        pl.window_min.is_some() == pl.window_max.is_some(),
        format!("{q}.window_min"),
        "give both window_min and window_max, or neither",
    )?;
    if let (Some(wa), Some(wb)) = (pl.window_min, pl.window_max) {
        check(
            (0..2).all(|k| wa[k] >= pl.min[k] - tol && wb[k] <= pl.max[k] + tol && wb[k] > wa[k]),
            format!("{q}.window_max"),
            "the window must lie within the plate, with max beyond min",
        )?;
    }

    Ok(())
}

fn validate_material(p: &str, m: &MaterialInput) -> Result<(), Invalid> {
    check(
        m.preset == "user" || crate::shell::preset(&m.preset).is_some(),
        format!("{p}.preset"),
        format!(
            "unknown material `{}`; allowed: AL-6XN, Weldox-700E, or \"user\" with `model` and its values",
            m.preset
        ),
    )?;
    let model = m.model.as_deref().unwrap_or("");
    check(
        model == "elastic" || model == "modified_johnson_cook",
        format!("{p}.model"),
        format!("`{model}` is not allowed: \"elastic\" or \"modified_johnson_cook\""),
    )?;
    let need = |v: Option<f64>, k: &str| -> Result<f64, Invalid> {
        v.ok_or((
            format!("{p}.{k}"),
            format!("missing: required by model = \"{model}\""),
        ))
    };
    positive(
        &format!("{p}.density"),
        need(m.density, "density")?,
        "kg/m^3",
    )?;
    positive(
        &format!("{p}.youngs_modulus"),
        need(m.youngs_modulus, "youngs_modulus")?,
        "Pa",
    )?;
    range(
        &format!("{p}.poisson_ratio"),
        need(m.poisson_ratio, "poisson_ratio")?,
        0.0,
        0.4999,
        false,
        "",
    )?;
    if model == "modified_johnson_cook" {
        range(
            &format!("{p}.yield_stress"),
            need(m.yield_stress, "yield_stress")?,
            0.0,
            f64::INFINITY,
            true,
            "Pa",
        )?;
        range(
            &format!("{p}.hardening_modulus"),
            need(m.hardening_modulus, "hardening_modulus")?,
            0.0,
            f64::INFINITY,
            false,
            "Pa",
        )?;
        range(
            &format!("{p}.hardening_exponent"),
            need(m.hardening_exponent, "hardening_exponent")?,
            0.0,
            5.0,
            true,
            "",
        )?;
        range(
            &format!("{p}.rate_coefficient"),
            need(m.rate_coefficient, "rate_coefficient")?,
            0.0,
            10.0,
            false,
            "",
        )?;
        positive(
            &format!("{p}.reference_strain_rate"),
            need(m.reference_strain_rate, "reference_strain_rate")?,
            "1/s",
        )?;
        range(
            &format!("{p}.thermal_exponent"),
            need(m.thermal_exponent, "thermal_exponent")?,
            0.0,
            10.0,
            true,
            "",
        )?;
        let tr = need(m.room_temperature, "room_temperature")?;
        positive(&format!("{p}.room_temperature"), tr, "K")?;
        range(
            &format!("{p}.melting_temperature"),
            need(m.melting_temperature, "melting_temperature")?,
            tr,
            f64::INFINITY,
            true,
            "K (above room_temperature)",
        )?;
        range(
            &format!("{p}.taylor_quinney"),
            need(m.taylor_quinney, "taylor_quinney")?,
            0.0,
            1.0,
            false,
            "",
        )?;
        positive(
            &format!("{p}.heat_capacity"),
            need(m.heat_capacity, "heat_capacity")?,
            "J/(kg K)",
        )?;
    }
    Ok(())
}

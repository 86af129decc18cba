//! A shell part from its case: the mesh (a generated plate or a keyword file), the
//! material, the holding, the initial velocity, the loads and the named points.

use crate::case::{Fixity, MaterialInput, Shell};
use crate::geometry::{add, dot, scale, sub, Vec3};
use crate::part::shell::{ShellBody, ShellSetup};
use crate::shell::{self, Material, ShellPart};
use std::path::Path;

/// The shell part of the case's shell `s`, its mesh file (if any) found from `base`.
pub fn shell_body(s: &Shell, base: &Path) -> Result<ShellBody, String> {
    let (mesh, window_clamped) = case_mesh(s, base)?;
    let mut part = ShellPart::new(
        mesh,
        material(&s.material)?,
        s.integration_points as usize,
        s.hourglass,
    )?;
    hold(&mut part, s, window_clamped.as_deref());
    for i in 0..part.x.len() {
        for k in 0..3 {
            if !part.fixed[i][k] {
                part.v[i][k] = s.initial_velocity[k];
            }
        }
    }
    let (points, reference_node) = named_points(&part, s);
    let setup = ShellSetup {
        name: s.name.clone(),
        smooth_radius: s.smooth_radius,
        impulse_decay_time: s.impulse_decay_time,
        back_pressure: s.back_pressure,
        pressure: s.pressure.as_ref().map(|p| (p.value, p.curve.clone())),
        points,
        reference_node,
    };
    Ok(ShellBody::new(part, setup))
}

/// The material of a case's shell, its preset filled in.
pub fn material(m: &MaterialInput) -> Result<Material, String> {
    let get = |v: Option<f64>, k: &str| -> Result<f64, String> {
        v.ok_or(format!(
            "material.{k}: missing (needed by model = {:?})",
            m.model
        ))
    };
    match m.model.as_deref() {
        Some("elastic") => Ok(Material::Elastic {
            density: get(m.density, "density")?,
            youngs_modulus: get(m.youngs_modulus, "youngs_modulus")?,
            poisson_ratio: get(m.poisson_ratio, "poisson_ratio")?,
        }),
        Some("modified_johnson_cook") => Ok(Material::ModifiedJohnsonCook {
            density: get(m.density, "density")?,
            youngs_modulus: get(m.youngs_modulus, "youngs_modulus")?,
            poisson_ratio: get(m.poisson_ratio, "poisson_ratio")?,
            yield_stress: get(m.yield_stress, "yield_stress")?,
            hardening_modulus: get(m.hardening_modulus, "hardening_modulus")?,
            hardening_exponent: get(m.hardening_exponent, "hardening_exponent")?,
            rate_coefficient: get(m.rate_coefficient, "rate_coefficient")?,
            reference_strain_rate: get(m.reference_strain_rate, "reference_strain_rate")?,
            thermal_exponent: get(m.thermal_exponent, "thermal_exponent")?,
            room_temperature: get(m.room_temperature, "room_temperature")?,
            melting_temperature: get(m.melting_temperature, "melting_temperature")?,
            taylor_quinney: get(m.taylor_quinney, "taylor_quinney")?,
            heat_capacity: get(m.heat_capacity, "heat_capacity")?,
            adiabatic: m.adiabatic.unwrap_or(true),
        }),
        other => Err(format!(
            "material.model: {other:?} is not allowed: \"elastic\" or \"modified_johnson_cook\""
        )),
    }
}

/// A case's shell mesh, generated or read from its keyword file, with the case's
/// thickness; for a plate with a window, which of its nodes the clamped border holds.
fn case_mesh(s: &Shell, base: &Path) -> Result<(shell::ShellMesh, Option<Vec<bool>>), String> {
    let mut mesh = if let Some(p) = &s.plate {
        let window = match (p.window_min, p.window_max) {
            (Some(a), Some(b)) => Some((a, b)),
            _ => None,
        };
        let t = s.thickness.unwrap_or(0.0);
        shell::generate_plate_rect(
            p.min,
            p.max,
            p.position,
            p.normal.index(),
            window,
            p.elements,
            t,
        )?
        .0
    } else {
        let file = s.mesh.as_ref().ok_or("a shell needs `plate` or `mesh`")?;
        shell::read_keyword(&base.join(file))?
    };
    if let Some(t) = s.thickness {
        mesh.thickness.iter_mut().for_each(|x| *x = t);
    }
    let window_clamped = match &s.plate {
        Some(p) if p.window_min.is_some() => Some(
            shell::generate_plate_rect(
                p.min,
                p.max,
                p.position,
                p.normal.index(),
                Some((p.window_min.unwrap(), p.window_max.unwrap())),
                p.elements,
                mesh.thickness[0],
            )?
            .1,
        ),
        _ => None,
    };
    Ok((mesh, window_clamped))
}

/// The case's holding of the part: the window's clamped border, then each constraint on
/// the nodes of its region (and on the region's surface).
fn hold(part: &mut ShellPart, s: &Shell, window_clamped: Option<&[bool]>) {
    if let Some(cl) = window_clamped {
        for (i, c) in cl.iter().enumerate() {
            if *c {
                part.fix(i, Fixity::Clamped.dofs());
            }
        }
    }
    for c in &s.constraints {
        for i in part.nodes_where(|x| in_region(&c.region, x)) {
            let mut f = part.fixed[i];
            for (k, d) in c.fix.dofs().iter().enumerate() {
                f[k] |= d;
            }
            part.fix(i, f);
        }
    }
}

/// The case's named points, each at the node nearest it, and the node whose displacement
/// is the part's deflection: the first named point, else the node nearest the centroid.
fn named_points(part: &ShellPart, s: &Shell) -> (Vec<(String, usize)>, usize) {
    let n = part.x.len();
    let nearest = |p: Vec3| {
        (0..n)
            .min_by(|&a, &b| {
                let da = sub(part.mesh.nodes[a], p);
                let db = sub(part.mesh.nodes[b], p);
                dot(da, da).total_cmp(&dot(db, db))
            })
            .unwrap()
    };
    let points: Vec<(String, usize)> = s
        .points
        .iter()
        .map(|p| (p.name.clone(), nearest(p.position)))
        .collect();
    let centroid = scale(
        part.mesh.nodes.iter().fold([0.0; 3], |a, &b| add(a, b)),
        1.0 / n as f64,
    );
    let reference_node = points.first().map_or_else(|| nearest(centroid), |p| p.1);
    (points, reference_node)
}

/// Whether `x` lies in a region or on its surface: the nodes a constraint (or a tie's
/// `within`) takes.
pub fn in_region(region: &crate::geometry::Shape, x: Vec3) -> bool {
    region.contains(x) || on_boundary(region, x)
}

/// Whether `x` lies on the surface of a region (a node set on a plane or box face).
fn on_boundary(s: &crate::geometry::Shape, x: Vec3) -> bool {
    use crate::geometry::Shape;
    let tol = 1e-9;
    match *s {
        Shape::Box { min, max } => (0..3).all(|k| x[k] >= min[k] - tol && x[k] <= max[k] + tol),
        Shape::Sphere { center, radius } => {
            let d = sub(x, center);
            dot(d, d).sqrt() <= radius * (1.0 + tol)
        }
        Shape::Plane { point, normal } => dot(sub(x, point), normal) <= tol,
        Shape::Cylinder { .. } => s.contains(x),
    }
}

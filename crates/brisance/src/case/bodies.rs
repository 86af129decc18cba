//! The `[[rigid_bodies]]` section: validation with the key and the allowed range, the
//! checks of a body's mesh once it is read, and the body as the rigid module describes it.

use super::{check, positive, range, Invalid};
use super::{Case, Domain, MeshFill, RigidBodyInput, RigidGeometry, FACE_NAMES};
use crate::geometry::{norm, Vec3};
use crate::rigid::{self, Dofs, Geometry, MassInput, Region, RigidModel};
use crate::shell::ShellMesh;
use std::path::Path;

/// Gravity as rigid bodies feel it: the soil's (`dem.gravity`) in a case with soil, so that
/// spheres and bodies fall alike, else standard gravity down the z axis.
pub fn rigid_gravity(case: &Case) -> Vec3 {
    case.dem.as_ref().map_or([0.0, 0.0, -9.81], |d| d.gravity)
}

const DOF_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

impl RigidBodyInput {
    /// The fixed degrees of freedom as the rigid module takes them.
    pub fn dofs(&self) -> Dofs {
        let mut d = Dofs::FREE;
        for f in &self.fixed {
            d.fixed[f.index()] = true;
        }
        d
    }

    /// How the mass is known (density, or mass with what else is given).
    pub fn mass_input(&self) -> MassInput {
        match (self.density, self.mass) {
            (Some(rho), _) => MassInput::Density(rho),
            (None, m) => MassInput::Given {
                mass: m.unwrap_or(f64::NAN), // validation refuses a body with neither
                center: self.center_of_mass,
                inertia: self.inertia,
            },
        }
    }
}

/// The body's shape as the rigid module takes it; a mesh body needs its mesh (from
/// [`read_rigid_mesh`]).
pub fn rigid_geometry(b: &RigidBodyInput, mesh: Option<&ShellMesh>) -> Result<Geometry, String> {
    Ok(match &b.geometry {
        RigidGeometry::Box { min, max } => Geometry::Box {
            min: *min,
            max: *max,
        },
        RigidGeometry::Cylinder {
            center,
            axis,
            radius,
            length,
            facets,
        } => Geometry::Cylinder {
            center: *center,
            axis: *axis,
            radius: *radius,
            length: *length,
            facets: facets.unwrap_or_else(rigid::auto_facets),
        },
        RigidGeometry::Mesh { fill, .. } => Geometry::Mesh {
            mesh: mesh
                .ok_or_else(|| format!("rigid body `{}`: its mesh has not been read", b.name))?
                .clone(),
            solid: *fill == MeshFill::Solid,
        },
    })
}

/// Reads a mesh body's keyword file (the path as `load_file` resolved it) with the case's
/// thickness in place of the sections' where it gives one; None for the other shapes.
pub fn read_rigid_mesh(b: &RigidBodyInput) -> Result<Option<ShellMesh>, String> {
    let RigidGeometry::Mesh {
        file, thickness, ..
    } = &b.geometry
    else {
        return Ok(None);
    };
    let mut mesh = crate::shell::read_keyword(Path::new(file))?;
    if let Some(t) = thickness {
        mesh.thickness.iter_mut().for_each(|x| *x = *t);
    }
    Ok(Some(mesh))
}

/// The body ready to move. Errors start with the key they concern (`rigid_bodies.N...: `),
/// as the checks made while the initial state is built write them.
pub fn rigid_model(
    i: usize,
    b: &RigidBodyInput,
    mesh: Option<&ShellMesh>,
) -> Result<RigidModel, String> {
    let key = match b.geometry {
        RigidGeometry::Mesh { .. } => format!("rigid_bodies.{i}.geometry.file"),
        _ => format!("rigid_bodies.{i}"),
    };
    let g = rigid_geometry(b, mesh).map_err(|m| format!("{key}: {m}"))?;
    rigid::build(
        &g,
        &b.mass_input(),
        b.dofs(),
        b.initial_velocity,
        b.initial_angular_velocity,
    )
    .map_err(|m| format!("{key}: rigid body `{}`: {m}", b.name))
}

/// Fill what the case leaves automatic, so that the resolved case shows the value used.
pub(super) fn fill_rigid(b: &mut RigidBodyInput) {
    if let RigidGeometry::Cylinder { facets, .. } = &mut b.geometry {
        facets.get_or_insert_with(rigid::auto_facets);
    }
}

/// Every rigid body: its name among the walls' and shells' (`taken`), its shape, mass,
/// motions and ties, and, where no mesh file is needed for it, the body built and inside
/// the domain (a mesh body is checked so once `load_file` has read its mesh).
pub(super) fn validate_rigid_bodies(
    case: &Case,
    taken: &[&str],
    shells: &[&str],
) -> Result<(), Invalid> {
    let mut names: Vec<&str> = vec![];
    let mut tied: Vec<(&str, Region, String)> = vec![];
    for (i, b) in case.rigid_bodies.iter().enumerate() {
        let p = format!("rigid_bodies.{i}");
        check(
            column_name(&b.name)
                && !taken.contains(&b.name.as_str())
                && !names.contains(&b.name.as_str()),
            format!("{p}.name"),
            format!(
                "rigid body name `{}` is not allowed: names must be unique among the walls, \
                 shells and rigid bodies and hold only letters, digits, '_' and '-' (they name \
                 CSV columns)",
                b.name
            ),
        )?;
        names.push(&b.name);
        validate_geometry(&p, &b.geometry)?;
        validate_mass(&p, b)?;
        validate_motion(&p, b)?;
        validate_ties(&p, b, shells, &mut tied)?;
        if !matches!(b.geometry, RigidGeometry::Mesh { .. }) {
            built_inside(&p, b, None, &case.domain)?;
        }
    }
    Ok(())
}

fn column_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn validate_geometry(p: &str, g: &RigidGeometry) -> Result<(), Invalid> {
    let q = format!("{p}.geometry");
    match g {
        RigidGeometry::Box { min, max } => check(
            (0..3).all(|k| max[k] > min[k] && min[k].is_finite() && max[k].is_finite()),
            format!("{q}.max"),
            format!("the box max {max:?} must exceed its min {min:?} on every axis"),
        ),
        RigidGeometry::Cylinder {
            center,
            axis,
            radius,
            length,
            facets,
        } => {
            check(
                center.iter().all(|x| x.is_finite()),
                format!("{q}.center"),
                "must be finite",
            )?;
            check(
                axis.iter().all(|x| x.is_finite()) && norm(*axis) > 0.0,
                format!("{q}.axis"),
                "the axis must be finite and not zero",
            )?;
            positive(&format!("{q}.radius"), *radius, "m")?;
            positive(&format!("{q}.length"), *length, "m")?;
            let f = facets.unwrap_or_else(rigid::auto_facets);
            range(
                &format!("{q}.facets"),
                f64::from(f),
                f64::from(rigid::surface::MIN_FACETS),
                f64::from(rigid::surface::MAX_FACETS),
                false,
                "facets around",
            )
        }
        RigidGeometry::Mesh {
            file,
            fill,
            thickness,
        } => {
            check(
                !file.trim().is_empty(),
                format!("{q}.file"),
                "missing: the keyword file of the mesh",
            )?;
            if let Some(t) = thickness {
                check(
                    *fill == MeshFill::Shell,
                    format!("{q}.thickness"),
                    "a thickness is for fill = \"shell\"; a solid's mass is its volume's",
                )?;
                positive(&format!("{q}.thickness"), *t, "m")?;
            }
            Ok(())
        }
    }
}

/// Exactly one of density and mass; centre and inertia only with a mass, the centre only
/// with an inertia; a given inertia a body's.
fn validate_mass(p: &str, b: &RigidBodyInput) -> Result<(), Invalid> {
    match (b.density, b.mass) {
        (None, None) => Err((
            format!("{p}.density"),
            "missing: give `density` (kg/m^3, the shape's material) or `mass` (kg)".into(),
        )),
        (Some(_), Some(_)) => Err((
            format!("{p}.mass"),
            "give `density` or `mass`, not both (the mass of a homogeneous shape follows from \
             its density)"
                .into(),
        )),
        (Some(rho), None) => {
            range(
                &format!("{p}.density"),
                rho,
                0.0,
                1e5,
                true,
                "kg/m^3 (give `mass` for a body that is not of one material)",
            )?;
            check(
                b.center_of_mass.is_none() && b.inertia.is_none(),
                format!(
                    "{p}.{}",
                    if b.inertia.is_some() {
                        "inertia"
                    } else {
                        "center_of_mass"
                    }
                ),
                "given with `density`: a centre of mass and an inertia go with `mass` (with a \
                 density they follow from the shape)",
            )
        }
        (None, Some(m)) => {
            positive(&format!("{p}.mass"), m, "kg")?;
            check(
                b.center_of_mass.is_none() || b.inertia.is_some(),
                format!("{p}.inertia"),
                "missing: a `center_of_mass` other than the shape's needs the inertia about it \
                 (it does not follow from the shape)",
            )?;
            if let Some(c) = b.center_of_mass {
                check(
                    c.iter().all(|x| x.is_finite()),
                    format!("{p}.center_of_mass"),
                    "must be finite",
                )?;
            }
            match &b.inertia {
                Some(i) => rigid::check_inertia(i).map_err(|m| (format!("{p}.inertia"), m)),
                None => Ok(()),
            }
        }
    }
}

/// Each fixed DOF named once; the initial velocities finite and zero on the fixed DOFs.
fn validate_motion(p: &str, b: &RigidBodyInput) -> Result<(), Invalid> {
    for (j, f) in b.fixed.iter().enumerate() {
        check(
            !b.fixed[..j].contains(f),
            format!("{p}.fixed.{j}"),
            format!("`{}` is listed twice", DOF_NAMES[f.index()]),
        )?;
    }
    let fixed = b.dofs().fixed;
    for k in 0..6 {
        let (key, v, unit, what) = if k < 3 {
            ("initial_velocity", b.initial_velocity[k], "m/s", "velocity")
        } else {
            let w = b.initial_angular_velocity[k - 3];
            ("initial_angular_velocity", w, "rad/s", "angular velocity")
        };
        let at = format!("{p}.{key}.{}", k % 3);
        check(v.is_finite(), at.clone(), "must be finite")?;
        check(
            !fixed[k] || v == 0.0,
            at,
            format!(
                "`{}` is fixed, so its initial {what} must be 0, not {v} {unit} (remove it \
                 from `fixed` or the {what})",
                DOF_NAMES[k]
            ),
        )?;
    }
    Ok(())
}

/// Each tie names a shell part and a box region; no node may be tied twice, so regions
/// of the same shell (of any body) may not overlap.
fn validate_ties<'a>(
    p: &str,
    b: &'a RigidBodyInput,
    shells: &[&str],
    tied: &mut Vec<(&'a str, Region, String)>,
) -> Result<(), Invalid> {
    for (j, t) in b.ties.iter().enumerate() {
        let q = format!("{p}.ties.{j}");
        check(
            shells.contains(&t.shell.as_str()),
            format!("{q}.shell"),
            format!(
                "`{}` is not a shell part: allowed are the shell names [{}]",
                t.shell,
                shells.join(", ")
            ),
        )?;
        t.region
            .check()
            .map_err(|m| (format!("{q}.region.max"), m))?;
        if let Some((_, _, other)) = tied
            .iter()
            .find(|(s, r, _)| *s == t.shell && r.overlaps(&t.region))
        {
            return Err((
                format!("{q}.region"),
                format!(
                    "overlaps the region of {other} on the same shell `{}`: a node may be \
                     tied only once",
                    t.shell
                ),
            ));
        }
        tied.push((&t.shell, t.region, q));
    }
    Ok(())
}

/// The body built (mass properties and state), and its surface inside the gas domain.
fn built_inside(
    p: &str,
    b: &RigidBodyInput,
    mesh: Option<&ShellMesh>,
    d: &Domain,
) -> Result<(), Invalid> {
    let key = match b.geometry {
        RigidGeometry::Mesh { .. } => format!("{p}.geometry.file"),
        _ => format!("{p}.geometry"),
    };
    let g = rigid_geometry(b, mesh).map_err(|m| (key.clone(), m))?;
    rigid::build(
        &g,
        &b.mass_input(),
        b.dofs(),
        b.initial_velocity,
        b.initial_angular_velocity,
    )
    .map_err(|m| (key.clone(), format!("rigid body `{}`: {m}", b.name)))?;
    let (lo, hi) = rigid::surface_of(&g).0.bounding_box();
    let tol = 1e-9 * (0..3).map(|k| d.max[k] - d.min[k]).fold(0.0, f64::max);
    for k in 0..3 {
        for (face, out) in [
            (2 * k, lo[k] < d.min[k] - tol),
            (2 * k + 1, hi[k] > d.max[k] + tol),
        ] {
            check(
                !out,
                key.clone(),
                format!(
                    "rigid body `{}` spans {lo:?} .. {hi:?}, out of the domain {:?} .. {:?} \
                     across face {}: a rigid body must lie inside the gas domain",
                    b.name, d.min, d.max, FACE_NAMES[face]
                ),
            )?;
        }
    }
    Ok(())
}

/// For `load_file`: each mesh body's file resolved against the case file's folder, read,
/// and the body built from it and checked inside the domain.
pub(super) fn load_rigid_meshes(case: &mut Case, base: &Path) -> Result<(), Invalid> {
    let domain = case.domain.clone();
    for (i, b) in case.rigid_bodies.iter_mut().enumerate() {
        let RigidGeometry::Mesh { file, .. } = &mut b.geometry else {
            continue;
        };
        let key = format!("rigid_bodies.{i}.geometry.file");
        let path = base.join(&*file);
        if !path.is_file() {
            let what = if path.is_dir() {
                "is a folder, not a keyword file"
            } else {
                "not found"
            };
            return Err((key, format!("mesh file {} {what}", path.display())));
        }
        *file = path.display().to_string();
        let mesh = read_rigid_mesh(b).map_err(|m| (key.clone(), m))?;
        built_inside(&format!("rigid_bodies.{i}"), b, mesh.as_ref(), &domain)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::{load_file, load_str, CaseError, Overrides};
    use super::*;

    /// A 1 m box domain, a charge, a plate and one rigid body (the table's lines 20-25).
    const CASE: &str = r#"
[run]
end_time = "0.1 ms"

[domain]
min = [0, 0, 0]
max = [1, 1, 1]

[[charges]]
explosive = "TNT"
n_particles = 1000
geometry = { shape = "sphere", center = [0.5, 0.5, 0.2], radius = 0.05 }

[[shells]]
name = "plate"
material = { preset = "AL-6XN" }
thickness = "5 mm"
plate = { normal = "z", position = 0.5, min = [0.2, 0.2], max = [0.8, 0.8], elements = [6, 6] }

[[rigid_bodies]]
name = "module"
geometry = { shape = "box", min = [0.1, 0.1, "500 mm"], max = [0.9, 0.9, 0.8] }
mass = 2000.0
fixed = ["x", "y", "rx", "ry", "rz"]
ties = [{ shell = "plate", region = { min = [0.19, 0.19, 0.49], max = [0.81, 0.25, 0.51] } }]
"#;

    fn load(t: &str) -> Result<super::super::Case, CaseError> {
        load_str(t, "case.toml", &Overrides::default())
    }

    /// The message of a case with `from` replaced by `to`, checked to name `line` and `key`.
    fn refused(from: &str, to: &str, line: usize, key: &str) -> String {
        assert!(CASE.contains(from), "{from}");
        let e = load(&CASE.replacen(from, to, 1)).unwrap_err();
        let s = e.to_string();
        assert_eq!((e.line, e.key.as_str()), (Some(line), key), "{s}");
        s
    }

    #[test]
    fn a_good_case_reads_and_builds_its_body() {
        let c = load(CASE).unwrap();
        let b = &c.rigid_bodies[0];
        assert_eq!(b.dofs().fixed, [true, true, false, true, true, true]);
        assert_eq!(rigid_gravity(&c), [0.0, 0.0, -9.81]);
        let m = rigid_model(0, b, None).unwrap();
        assert_eq!(m.body.mass(), 2000.0);
        assert!((m.body.position()[2] - 0.65).abs() < 1e-15);
        let region = b.ties[0].region;
        let (mesh, _) =
            crate::shell::generate_plate_rect([0.2, 0.2], [0.8, 0.8], 0.5, 2, None, [6, 6], 0.005)
                .unwrap();
        // the nodes of the strip y <= 0.25 along the plate's edge: one row of 7
        assert_eq!(rigid::nodes_in_region(&mesh.nodes, &region).len(), 7);
        // the automatic facet count is written into the resolved case
        let t = CASE.replace(
            "geometry = { shape = \"box\", min = [0.1, 0.1, \"500 mm\"], max = [0.9, 0.9, 0.8] }\nmass = 2000.0",
            "geometry = { shape = \"cylinder\", center = [0.5, 0.5, 0.65], axis = [0, 0, 1], radius = 0.3, length = 0.2 }\ndensity = \"2.7 g/cm3\"",
        );
        let c = load(&t).unwrap();
        let resolved = toml::to_string(&c).unwrap();
        assert!(resolved.contains("facets = 72"), "{resolved}");
        let m = rigid_model(0, &c.rigid_bodies[0], None).unwrap();
        let want = 2700.0 * std::f64::consts::PI * 0.09 * 0.2;
        assert!((m.body.mass() / want - 1.0).abs() < 1e-14);
    }

    #[test]
    fn a_case_without_rigid_bodies_resolves_as_before() {
        let t = &CASE[..CASE.find("[[rigid_bodies]]").unwrap()];
        let c = load(t).unwrap();
        assert!(c.rigid_bodies.is_empty());
        assert!(!toml::to_string(&c).unwrap().contains("rigid"));
    }

    #[test]
    fn the_mass_is_given_once_and_consistently() {
        let s = refused(
            "mass = 2000.0",
            "density = -5",
            23,
            "rigid_bodies.0.density",
        );
        assert!(
            s.contains("case.toml:23") && s.contains("must be > 0"),
            "{s}"
        );
        let s = refused("mass = 2000.0\n", "", 20, "rigid_bodies.0.density");
        assert!(s.contains("missing") && s.contains("`mass`"), "{s}");
        let s = refused(
            "mass = 2000.0",
            "mass = 2000.0\ndensity = 7850",
            23,
            "rigid_bodies.0.mass",
        );
        assert!(s.contains("not both"), "{s}");
        let s = refused("mass = 2000.0", "mass = -1", 23, "rigid_bodies.0.mass");
        assert!(s.contains("must be > 0 kg"), "{s}");
        let s = refused(
            "mass = 2000.0",
            "density = 7850\ncenter_of_mass = [0.5, 0.5, 0.6]",
            24,
            "rigid_bodies.0.center_of_mass",
        );
        assert!(s.contains("go with `mass`"), "{s}");
        let s = refused(
            "mass = 2000.0",
            "mass = 2000.0\ncenter_of_mass = [0.5, 0.5, 0.6]",
            20,
            "rigid_bodies.0.inertia",
        );
        assert!(s.contains("needs the inertia"), "{s}");
    }

    #[test]
    fn an_inertia_must_be_a_bodys() {
        let i = "mass = 2000.0\ninertia = [[100, 0, 0], [0, 100, 0], [0, 0, -5]]";
        let s = refused("mass = 2000.0", i, 24, "rigid_bodies.0.inertia");
        assert!(s.contains("positive definite"), "{s}");
        let i = "mass = 2000.0\ninertia = [[100, 0, 0], [0, 100, 0], [0, 0, 300]]";
        let s = refused("mass = 2000.0", i, 24, "rigid_bodies.0.inertia");
        assert!(s.contains("triangle inequality"), "{s}");
        let i = "mass = 2000.0\ninertia = [[100, 5, 0], [0, 100, 0], [0, 0, 150]]";
        let s = refused("mass = 2000.0", i, 24, "rigid_bodies.0.inertia");
        assert!(s.contains("symmetric"), "{s}");
        let i = "mass = 2000.0\ninertia = [[100, 5, 0], [5, 100, 0], [0, 0, 150]]\n\
                 center_of_mass = [0.5, 0.5, 0.6]";
        let c = load(&CASE.replacen("mass = 2000.0", i, 1)).unwrap();
        let m = rigid_model(0, &c.rigid_bodies[0], None).unwrap();
        assert_eq!(m.body.position(), [0.5, 0.5, 0.6]);
        assert_eq!(m.body.inertia_body()[0][1], 5.0);
    }

    #[test]
    fn a_velocity_on_a_fixed_motion_is_refused() {
        let s = refused(
            "fixed = [\"x\", \"y\", \"rx\", \"ry\", \"rz\"]",
            "fixed = [\"x\", \"y\", \"z\", \"rx\", \"ry\", \"rz\"]\ninitial_velocity = [0, 0, \"5 m/s\"]",
            25,
            "rigid_bodies.0.initial_velocity.2",
        );
        assert!(s.contains("`z` is fixed") && s.contains("not 5 m/s"), "{s}");
        let s = refused(
            "fixed = [\"x\", \"y\", \"rx\", \"ry\", \"rz\"]",
            "fixed = [\"x\", \"y\", \"rx\", \"ry\", \"rz\"]\ninitial_angular_velocity = [0, 0, 3]",
            25,
            "rigid_bodies.0.initial_angular_velocity.2",
        );
        assert!(s.contains("`rz` is fixed") && s.contains("rad/s"), "{s}");
        let s = refused("\"rz\"]", "\"rz\", \"x\"]", 24, "rigid_bodies.0.fixed.5");
        assert!(s.contains("listed twice"), "{s}");
        let e = load(&CASE.replacen("\"rz\"]", "\"w\"]", 1)).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("case.toml:24") && s.contains("unknown variant `w`"),
            "{s}"
        );
    }

    #[test]
    fn the_shape_must_be_a_body_inside_the_domain() {
        let s = refused(
            "max = [0.9, 0.9, 0.8]",
            "max = [0.9, 0.1, 0.8]",
            22,
            "rigid_bodies.0.geometry.max",
        );
        assert!(s.contains("must exceed its min"), "{s}");
        let s = refused(
            "max = [0.9, 0.9, 0.8]",
            "max = [0.9, 0.9, 1.2]",
            22,
            "rigid_bodies.0.geometry",
        );
        assert!(
            s.contains("z_max") && s.contains("inside the gas domain"),
            "{s}"
        );
        let cyl =
            "geometry = { shape = \"cylinder\", center = [0.5, 0.5, 0.65], axis = [0, 0, 1], \
                   radius = 0.3, length = 0.2, facets = 5 }";
        let from =
            "geometry = { shape = \"box\", min = [0.1, 0.1, \"500 mm\"], max = [0.9, 0.9, 0.8] }";
        let s = refused(from, cyl, 22, "rigid_bodies.0.geometry.facets");
        assert!(s.contains(">= 8 and <= 4096"), "{s}");
        let s = refused(
            from,
            &cyl.replace("radius = 0.3", "radius = 0"),
            22,
            "rigid_bodies.0.geometry.radius",
        );
        assert!(s.contains("must be > 0"), "{s}");
        let s = refused(
            "name = \"module\"",
            "name = \"plate\"",
            21,
            "rigid_bodies.0.name",
        );
        assert!(
            s.contains("unique among the walls, shells and rigid bodies"),
            "{s}"
        );
    }

    #[test]
    fn ties_name_a_shell_and_a_region_once() {
        let s = refused(
            "shell = \"plate\"",
            "shell = \"plat\"",
            25,
            "rigid_bodies.0.ties.0.shell",
        );
        assert!(
            s.contains("`plat` is not a shell part") && s.contains("[plate]"),
            "{s}"
        );
        let s = refused(
            "max = [0.81, 0.25, 0.51]",
            "max = [0.81, 0.25, 0.49]",
            25,
            "rigid_bodies.0.ties.0.region.max",
        );
        assert!(s.contains("thickness"), "{s}");
        let two = "ties = [{ shell = \"plate\", region = { min = [0.19, 0.19, 0.49], max = [0.81, 0.25, 0.51] } },\n\
                   { shell = \"plate\", region = { min = [0.19, 0.2, 0.49], max = [0.25, 0.81, 0.51] } }]";
        let from = "ties = [{ shell = \"plate\", region = { min = [0.19, 0.19, 0.49], max = [0.81, 0.25, 0.51] } }]";
        let s = refused(from, two, 26, "rigid_bodies.0.ties.1.region");
        assert!(
            s.contains("overlaps the region of rigid_bodies.0.ties.0"),
            "{s}"
        );
    }

    /// A folder of its own under the system's temporary one, emptied.
    fn folder(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("brisance-rigid-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// A keyword deck of the box `min .. max` as six shell quads, normals outward, 2 mm.
    fn cube_deck(min: Vec3, max: Vec3) -> String {
        let s = rigid::TriSurface::cuboid(min, max);
        let mut k = String::from("*KEYWORD\n*NODE\n");
        for (i, v) in s.vertices.iter().enumerate() {
            k += &format!("{},{},{},{}\n", i + 1, v[0], v[1], v[2]);
        }
        k += "*ELEMENT_SHELL\n";
        for f in 0..6 {
            let (a, b) = (s.triangles[2 * f], s.triangles[2 * f + 1]);
            let q = [a[0], a[1], a[2], b[2]].map(|n| n + 1);
            k += &format!("{},1,{},{},{},{}\n", f + 1, q[0], q[1], q[2], q[3]);
        }
        k + "*PART\nwalls\n1,1,1\n*SECTION_SHELL\n1,2,0.833,5\n0.002,0.002,0.002,0.002\n*END\n"
    }

    fn with_mesh(fill: &str) -> String {
        CASE.replacen(
            "geometry = { shape = \"box\", min = [0.1, 0.1, \"500 mm\"], max = [0.9, 0.9, 0.8] }\nmass = 2000.0",
            &format!("geometry = {{ shape = \"mesh\", file = \"holder.k\", fill = \"{fill}\" }}\ndensity = 7850"),
            1,
        )
    }

    #[test]
    fn a_mesh_body_is_read_with_the_case_and_checked() {
        let d = folder("mesh");
        let case = d.join("case.toml");
        std::fs::write(&case, with_mesh("shell")).unwrap();
        let e = load_file(&case, &Overrides::default()).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("case.toml:22") && s.contains("rigid_bodies.0.geometry.file"),
            "{s}"
        );
        assert!(s.contains("holder.k not found"), "{s}");

        let (lo, hi) = ([0.1, 0.1, 0.55], [0.9, 0.9, 0.8]);
        std::fs::write(d.join("holder.k"), cube_deck(lo, hi)).unwrap();
        // a shell of 2 mm steel: rho t times the area; a solid: rho times the volume
        let area = 2.0 * (0.8 * 0.8 + 2.0 * 0.8 * 0.25);
        for (fill, want) in [
            ("shell", 7850.0 * 0.002 * area),
            ("solid", 7850.0 * 0.8 * 0.8 * 0.25),
        ] {
            std::fs::write(&case, with_mesh(fill)).unwrap();
            let c = load_file(&case, &Overrides::default()).unwrap();
            let b = &c.rigid_bodies[0];
            let mesh = read_rigid_mesh(b).unwrap();
            let m = rigid_model(0, b, mesh.as_ref()).unwrap();
            assert!(
                (m.body.mass() / want - 1.0).abs() < 1e-13,
                "{fill}: {}",
                m.body.mass()
            );
        }

        // out of the domain, and open where it is meant to be solid
        std::fs::write(
            d.join("holder.k"),
            cube_deck([0.1, 0.1, 0.55], [0.9, 0.9, 1.3]),
        )
        .unwrap();
        let e = load_file(&case, &Overrides::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("z_max") && e.contains("rigid_bodies.0.geometry.file"),
            "{e}"
        );
        let open = cube_deck(lo, hi).replace("6,1,", "$6,1,");
        std::fs::write(d.join("holder.k"), open).unwrap();
        let e = load_file(&case, &Overrides::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("not closed") && e.contains("case.toml:22"),
            "{e}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}

//! The soil part from its case: the DEM's material and laws, its walls (the domain's
//! mirrors, the sand box, a mesh per structure) and its spheres from the packing file.

use crate::case::{soil_laws, Case, Dem, FaceCondition};
use crate::dem::{BoxWall, DemPart, SphereMaterial, Wall, WallShape};
use crate::part::packing_file::{check_against_case, read_packing, PackingNotes};
use crate::part::soil::DemBody;
use crate::part::Structure;
use std::f64::consts::PI;
use std::path::Path;

/// Volume of the soil: its box less the charges' volume inside it (the cavity).
pub fn soil_volume(case: &Case, d: &Dem) -> f64 {
    let s = &d.soil;
    let box_volume: f64 = (0..3).map(|k| s.max[k] - s.min[k]).product();
    let cavity: f64 = case
        .charges
        .iter()
        .filter(|c| {
            let x = c.geometry.center();
            (0..3).all(|k| x[k] > s.min[k] && x[k] < s.max[k])
        })
        .map(|c| c.geometry.volume())
        .sum();
    box_volume - cavity
}

/// An empty soil part with the case's material, laws, gravity and walls (the sand box and
/// one mesh per structure), and a given sphere density.
pub fn empty(
    case: &Case,
    structures: &[&dyn Structure],
    sphere_density: f64,
) -> Result<DemBody, String> {
    let d = case.dem.as_ref().ok_or("the case has no [dem] table")?;
    let laws = soil_laws(d).map_err(|(k, m)| format!("{k}: {m}"))?;
    let material = SphereMaterial {
        density: sphere_density,
        youngs_modulus: d.youngs_modulus.unwrap_or(70e9),
        poisson_ratio: d.poisson_ratio.unwrap_or(0.2),
    };
    let mut part = DemPart::new(material, laws.contact, d.gravity)?;
    let dom = &case.domain;
    // every reflecting face of the domain that the sand box does not cover is a mirror
    // for the spheres too: a frictionless plane
    for f in 0..6 {
        let k = f / 2;
        let covered = d.box_walls
            && f != 5
            && if f % 2 == 0 {
                d.soil.min[k] == dom.min[k]
            } else {
                d.soil.max[k] == dom.max[k]
            };
        if dom.faces.get(f).reflects() && !covered {
            let mut normal = [0.0; 3];
            normal[k] = if f % 2 == 0 { 1.0 } else { -1.0 };
            part.add_wall(Wall::plane(
                &format!("domain_{}", crate::case::FACE_NAMES[f]),
                if f % 2 == 0 { dom.min } else { dom.max },
                normal,
                frictionless(&laws.box_contact),
            ))?;
        }
    }
    if d.box_walls {
        // a box face on a symmetry face of the domain is a mirror: a frictionless
        // plane there instead of the box's frictional face
        let mut faces = [true, true, true, true, true, false];
        for (f, open) in faces.iter_mut().enumerate() {
            let k = f / 2;
            let (at, bound) = if f % 2 == 0 {
                (d.soil.min[k], dom.min[k])
            } else {
                (d.soil.max[k], dom.max[k])
            };
            if *open && at == bound && dom.faces.get(f) == FaceCondition::Symmetry {
                *open = false;
                let mut normal = [0.0; 3];
                normal[k] = if f % 2 == 0 { 1.0 } else { -1.0 };
                part.add_wall(Wall::plane(
                    &format!("symmetry_{}", crate::case::FACE_NAMES[f]),
                    if f % 2 == 0 { d.soil.min } else { d.soil.max },
                    normal,
                    frictionless(&laws.box_contact),
                ))?;
            }
        }
        part.add_wall(Wall::rigid(
            "soil_box",
            WallShape::Box(BoxWall {
                min: d.soil.min,
                max: d.soil.max,
                faces,
            }),
            laws.box_contact,
        ))?;
    }
    let mut structure_walls = vec![];
    for b in structures {
        structure_walls.push(part.add_wall(b.soil_wall(laws.plate_contact))?);
    }
    Ok(DemBody {
        part,
        structure_walls,
        gas_impulse: [0.0; 3],
        sphere_density,
        initial_energy: 0.0,
        frozen: false,
        gas_contact_margin: d.gas_contact_margin,
        packing_fnv1a: 0,
        packing: None,
        substeps: 0,
        packing_notes: PackingNotes::default(),
    })
}

/// The case's soil before its packing is made: its box, walls and laws without a
/// sphere, for checking the rest of the case (`brisance validate`).
pub fn awaiting_packing(
    case: &Case,
    structures: &[&dyn Structure],
    sphere_density: f64,
) -> Result<DemBody, String> {
    let d = case.dem.as_ref().ok_or("the case has no [dem] table")?;
    let mut body = empty(case, structures, sphere_density)?;
    body.packing.clone_from(&d.packing);
    Ok(body)
}

/// The case's soil from its packing file, the sphere density scaled so that the
/// spheres' mass is the bulk density times the soil volume.
pub fn from_packing(case: &Case, structures: &[&dyn Structure]) -> Result<DemBody, String> {
    let d = case.dem.as_ref().ok_or("the case has no [dem] table")?;
    let file = d
        .packing
        .as_ref()
        .ok_or("dem.packing: missing: `brisance pack CASE` writes a packing to load")?;
    let path = Path::new(file);
    if !path.is_file() {
        return Err(format!(
            "dem.packing: packing file {file} not found (`brisance pack` writes it)"
        ));
    }
    let packing = read_packing(path)?;
    let spheres = &packing.spheres;
    if spheres.is_empty() {
        return Err(format!("dem.packing: {file} holds no sphere"));
    }
    // the charge sits in a cavity: no sphere may start in it (more than half its radius
    // in, so that the facets of the packing's obstacle, inside the true surface by a
    // fraction of a millimetre, do not count)
    for (n, (x, r)) in spheres.iter().enumerate() {
        for c in &case.charges {
            let deep = c.geometry.contains(*x)
                || (0..6).any(|q| {
                    let mut p = *x;
                    p[q / 2] += if q % 2 == 0 { 0.5 * r } else { -0.5 * r };
                    c.geometry.contains(p)
                });
            if deep {
                return Err(format!(
                    "dem.packing: {file}:{}: the sphere at ({:.4}, {:.4}, {:.4}) m lies in \
                     charge `{}`; a packing must leave the charges' cavity open (`brisance \
                     pack` on this case makes one that does)",
                    packing.lines[n], x[0], x[1], x[2], c.name
                ));
            }
        }
    }
    // then the checks against the case (count, box, radii: decision D47)
    let notes = check_against_case(case, file, &packing, soil_volume(case, d))?;
    let sphere_volume: f64 = spheres.iter().map(|s| 4.0 / 3.0 * PI * s.1.powi(3)).sum();
    let density = d.bulk_density.unwrap_or(1620.0) * soil_volume(case, d) / sphere_volume;
    let mut body = empty(case, structures, density)?;
    body.packing_fnv1a = packing.fnv1a;
    body.packing = Some(file.clone());
    body.packing_notes = notes;
    for &(x, r) in spheres {
        body.part.add_sphere(x, [0.0; 3], r);
    }
    body.set_initial_energy();
    Ok(body)
}

fn frictionless(c: &crate::dem::ContactModel) -> crate::dem::ContactModel {
    let mut t = c.keywords();
    t.insert("tangential".into(), "none".into());
    for k in ["sheark", "frics", "fricd", "dc", "fricr"] {
        t.remove(k);
    }
    t.insert("rolling".into(), "none".into());
    crate::dem::ContactModel::from_keywords(&t).unwrap_or(*c)
}

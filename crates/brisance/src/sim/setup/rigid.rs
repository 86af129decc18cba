//! The rigid bodies of a case: each body's shape, mass and motions from its table, with
//! the shell nodes it holds tied to it, their masses added to its own.

use crate::case::{read_rigid_mesh, rigid_gravity, rigid_model, Case, RigidBodyInput};
use crate::geometry::{sub, Shape, Vec3};
use crate::part::rigid::RigidPart;
use crate::part::shell::ShellBody;
use crate::rigid::{nodes_in_region, RigidBody, TriSurface};

/// The case's rigid bodies, in its order, tying the shell nodes each holds (in `shells`)
/// to it.
pub fn rigid_parts(case: &Case, shells: &mut [ShellBody]) -> Result<Vec<RigidPart>, String> {
    let gravity = rigid_gravity(case);
    case.rigid_bodies
        .iter()
        .enumerate()
        .map(|(i, b)| rigid_part(i, b, gravity, shells))
        .collect()
}

fn rigid_part(
    i: usize,
    b: &RigidBodyInput,
    gravity: Vec3,
    shells: &mut [ShellBody],
) -> Result<RigidPart, String> {
    let mesh = read_rigid_mesh(b).map_err(|m| format!("rigid_bodies.{i}.geometry.file: {m}"))?;
    let model = rigid_model(i, b, mesh.as_ref())?;
    let tied = tie_nodes(i, b, shells)?;
    let props = model.mass_properties.with_point_masses(&tied);
    let body = RigidBody::new(
        &props,
        b.dofs(),
        b.initial_velocity,
        b.initial_angular_velocity,
    )
    .map_err(|m| format!("rigid_bodies.{i}: rigid body `{}`: {m}", b.name))?;
    // the surface and the tied nodes about the centre of mass with the nodes in
    let shift = sub(model.mass_properties.center, props.center);
    let surface = TriSurface {
        vertices: model
            .surface
            .vertices
            .iter()
            .map(|v| crate::geometry::add(*v, shift))
            .collect(),
        triangles: model.surface.triangles.clone(),
    };
    let offsets = tied
        .iter()
        .map(|&(m, x)| (m, sub(x, props.center)))
        .collect();
    for s in shells.iter_mut() {
        s.drive_ties(
            i as u32,
            body.velocity(),
            body.angular_velocity(),
            body.position(),
        );
    }
    let g = if b.gravity { gravity } else { [0.0; 3] };
    Ok(RigidPart::new(&b.name, body, surface, offsets, g))
}

/// Tie the nodes of each of the body's regions to it; their (mass, position).
fn tie_nodes(
    i: usize,
    b: &RigidBodyInput,
    shells: &mut [ShellBody],
) -> Result<Vec<(f64, Vec3)>, String> {
    let mut tied = vec![];
    for (k, t) in b.ties.iter().enumerate() {
        let s = shells
            .iter_mut()
            .find(|s| s.name == t.shell)
            .ok_or_else(|| format!("rigid_bodies.{i}.ties.{k}.shell: no shell `{}`", t.shell))?;
        let mut nodes = nodes_in_region(&s.part.x, &t.region);
        if let Some(w) = &t.within {
            nodes.retain(|&n| super::shell::in_region(w, s.part.x[n]));
        }
        if nodes.is_empty() {
            return Err(format!(
                "rigid_bodies.{i}.ties.{k}.region: holds no node of shell `{}` (min {:?}, max \
                 {:?})",
                t.shell, t.region.min, t.region.max
            ));
        }
        tied.extend(nodes.iter().map(|&n| (s.part.mass[n], s.part.x[n])));
        s.tie(i as u32, nodes.into_iter().map(|n| n as u32).collect());
    }
    Ok(tied)
}

/// The volumes of the bodies with an inside the air is kept out of (a box, a cylinder); a
/// mesh body's inside is the case's to exclude (`air.exclude`).
pub fn body_volumes(case: &Case) -> Vec<Shape> {
    use crate::case::RigidGeometry;
    case.rigid_bodies
        .iter()
        .filter_map(|b| match &b.geometry {
            RigidGeometry::Box { min, max } => Some(Shape::Box {
                min: *min,
                max: *max,
            }),
            RigidGeometry::Cylinder {
                center,
                axis,
                radius,
                length,
                ..
            } => Some(Shape::Cylinder {
                center: *center,
                axis: *axis,
                radius: *radius,
                length: *length,
            }),
            RigidGeometry::Mesh { .. } => None,
        })
        .collect()
}

/// The volume of `body` inside `region` and the domain `lo..hi`, m^3: counted on a grid of
/// 128^3 points over the body's box (exact for a box in a box region along the grid).
pub fn volume_in(body: &Shape, region: &Shape, lo: Vec3, hi: Vec3) -> f64 {
    const N: usize = 128;
    let (a, b) = body.bounding_box();
    let (a, b) = (
        [0, 1, 2].map(|k| a[k].max(lo[k])),
        [0, 1, 2].map(|k| b[k].min(hi[k])),
    );
    if (0..3).any(|k| b[k] <= a[k]) {
        return 0.0;
    }
    let at = |k: usize, i: usize| a[k] + (i as f64 + 0.5) / N as f64 * (b[k] - a[k]);
    let mut n = 0u64;
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let x = [at(0, i), at(1, j), at(2, k)];
                n += (body.contains(x) && region.contains(x)) as u64;
            }
        }
    }
    let box_volume: f64 = (0..3).map(|k| b[k] - a[k]).product();
    box_volume * n as f64 / (N * N * N) as f64
}

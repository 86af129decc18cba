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
    let mesh =
        read_rigid_mesh(b).map_err(|m| format!("rigid_bodies.{i}.geometry.file: {m}"))?;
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
    let offsets = tied.iter().map(|&(m, x)| (m, sub(x, props.center))).collect();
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
        let nodes = nodes_in_region(&s.part.x, &t.region);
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

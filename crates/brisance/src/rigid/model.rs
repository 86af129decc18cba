//! A rigid body from its description: the shape, how its mass is known, its free and
//! fixed motions and its initial velocities, to its surface in the body frame and its state.

use super::body::{Dofs, RigidBody};
use super::mass::{check_inertia, MassProperties};
use super::math::Mat3;
use super::surface::TriSurface;
use crate::geometry::Vec3;
use crate::shell::ShellMesh;

/// The shape of a body in world coordinates at t = 0.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// The axis-aligned box `min .. max`.
    Box { min: Vec3, max: Vec3 },
    /// A circular cylinder (`center` the middle of its axis) seen as the prism on the
    /// regular `facets`-gon inscribed in its circle; its mass is the circle's.
    Cylinder {
        center: Vec3,
        axis: Vec3,
        radius: f64,
        length: f64,
        facets: u32,
    },
    /// A shell mesh taken as rigid: with `solid`, the homogeneous solid its closed
    /// surface bounds; otherwise a shell of its elements' thickness.
    Mesh { mesh: ShellMesh, solid: bool },
}

/// How the mass is known.
#[derive(Clone, Debug, PartialEq)]
pub enum MassInput {
    /// Homogeneous material of this density (kg/m^3): everything from the shape.
    Density(f64),
    /// The mass (kg); the centre of mass (m) and the inertia about it (kg m^2, world axes
    /// at t = 0) given or, where `None`, those of the shape at uniform density. A centre
    /// without an inertia is not taken: the inertia about a centre other than the shape's
    /// does not follow from the shape.
    Given {
        mass: f64,
        center: Option<Vec3>,
        inertia: Option<Mat3>,
    },
}

/// A body ready to move: its state and its surface in the body frame.
#[derive(Clone, Debug)]
pub struct RigidModel {
    pub body: RigidBody,
    /// Vertices relative to the centre of mass, in the body frame.
    pub surface: TriSurface,
    pub mass_properties: MassProperties,
}

/// The surface of a shape in world coordinates at t = 0, and per triangle the thickness
/// of a shell mesh (empty for the solids).
pub fn surface_of(g: &Geometry) -> (TriSurface, Vec<f64>) {
    match g {
        Geometry::Box { min, max } => (TriSurface::cuboid(*min, *max), vec![]),
        Geometry::Cylinder {
            center,
            axis,
            radius,
            length,
            facets,
        } => (
            TriSurface::cylinder(*center, *axis, *radius, *length, *facets),
            vec![],
        ),
        Geometry::Mesh { mesh, .. } => TriSurface::from_shell_mesh(mesh),
    }
}

/// The mass properties of a shape at `density`, in closed form for the box and the
/// cylinder, by its surface for a mesh (see mass.rs).
fn shape_properties(
    g: &Geometry,
    density: f64,
    s: &TriSurface,
    thickness: &[f64],
) -> Result<MassProperties, String> {
    match g {
        Geometry::Box { min, max } => Ok(MassProperties::solid_box(density, *min, *max)),
        Geometry::Cylinder {
            center,
            axis,
            radius,
            length,
            ..
        } => Ok(MassProperties::solid_cylinder(
            density, *center, *axis, *radius, *length,
        )),
        Geometry::Mesh { solid: true, .. } => MassProperties::solid_surface(density, s),
        Geometry::Mesh { solid: false, .. } => MassProperties::thin_shell(density, s, thickness),
    }
}

/// The mass properties of a body (see [`MassInput`]), checked as a body's.
pub fn mass_properties(g: &Geometry, m: &MassInput) -> Result<MassProperties, String> {
    let (s, thickness) = surface_of(g);
    let p = match m {
        MassInput::Density(rho) => shape_properties(g, *rho, &s, &thickness)?,
        MassInput::Given {
            mass,
            center,
            inertia,
        } => {
            if center.is_some() && inertia.is_none() {
                return Err(
                    "a centre of mass is given without an inertia: give the inertia about it too"
                        .into(),
                );
            }
            if let Some(i) = inertia {
                check_inertia(i)?;
            }
            let shape = shape_properties(g, 1.0, &s, &thickness)?.scaled_to(*mass);
            MassProperties {
                mass: *mass,
                center: center.unwrap_or(shape.center),
                inertia: inertia.unwrap_or(shape.inertia),
            }
        }
    };
    p.check()?;
    Ok(p)
}

/// The body: mass properties, its surface about its centre of mass, and its state.
pub fn build(
    g: &Geometry,
    m: &MassInput,
    dofs: Dofs,
    velocity: Vec3,
    angular_velocity: Vec3,
) -> Result<RigidModel, String> {
    let props = mass_properties(g, m)?;
    let body = RigidBody::new(&props, dofs, velocity, angular_velocity)?;
    Ok(RigidModel {
        body,
        surface: surface_of(g).0.centred(props.center),
        mass_properties: props,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_given_its_mass_takes_the_shape_for_the_rest() {
        let g = Geometry::Box {
            min: [0.0, 0.0, 0.0],
            max: [2.0, 1.0, 0.5],
        };
        let m = build(
            &g,
            &MassInput::Given {
                mass: 5000.0,
                center: None,
                inertia: None,
            },
            Dofs::FREE,
            [0.0, 0.0, 1.0],
            [0.0; 3],
        )
        .unwrap();
        let p = m.mass_properties;
        assert_eq!(p.center, [1.0, 0.5, 0.25]);
        assert!((p.inertia[0][0] - 5000.0 * (1.0 + 0.25) / 12.0).abs() < 1e-9);
        // the surface about the centre of mass, back at the box in the world
        let w = m
            .surface
            .world_vertices(m.body.position(), m.body.orientation());
        assert_eq!(w[7], [2.0, 1.0, 0.5]);
        assert_eq!(m.body.velocity(), [0.0, 0.0, 1.0]);
    }

    #[test]
    fn a_centre_without_an_inertia_is_refused_and_given_tensors_are_checked() {
        let g = Geometry::Cylinder {
            center: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            radius: 0.1,
            length: 0.2,
            facets: 16,
        };
        let given = |center, inertia| MassInput::Given {
            mass: 1.0,
            center,
            inertia,
        };
        let e = mass_properties(&g, &given(Some([0.0, 0.0, 0.05]), None)).unwrap_err();
        assert!(e.contains("without an inertia"), "{e}");
        let bad = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
        let e = mass_properties(&g, &given(None, Some(bad))).unwrap_err();
        assert!(e.contains("positive definite"), "{e}");
        let e = mass_properties(&g, &MassInput::Density(-1.0)).unwrap_err();
        assert!(e.contains("must be > 0"), "{e}");
        let fixed_z = Dofs {
            fixed: [false, false, true, false, false, false],
        };
        let e = build(
            &g,
            &MassInput::Density(1.0),
            fixed_z,
            [0.0, 0.0, 2.0],
            [0.0; 3],
        )
        .unwrap_err();
        assert!(e.contains("z is fixed"), "{e}");
    }
}

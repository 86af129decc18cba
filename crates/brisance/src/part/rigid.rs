//! Rigid-body parts: each step a body first applies, as one kick, the impulses of the last
//! step (the gas's hits, the soil's contacts, what its tied shell nodes passed on), then
//! moves under gravity; the gas and the soil meet it where it moves over the step. Its
//! mass includes the shell nodes tied to it (docs/rigid-bodies.md).

use super::ledger::{term, EnergyTerm, Role, COUPLED_LEDGER_TOLERANCE};
use super::{Columns, Part, Structure};
use crate::couple::{BodyFacets, RigidHit};
use crate::dem::{ContactModel, TriangleMesh, Wall, WallShape};
use crate::geometry::{add, cross, dot, norm, scale, sub, Vec3};
use crate::model::Model;
use crate::rigid::math::{quat_rotate, solve_free};
use crate::rigid::{RigidBody, TriSurface};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::io::{self, Write};

/// Young's modulus and Poisson's ratio a rigid body shows the soil's contact law (steel):
/// the contact stiffness of sand on it, not a deformation of the body.
const CONTACT_YOUNGS_MODULUS: f64 = 210e9;
const CONTACT_POISSON_RATIO: f64 = 0.3;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RigidPart {
    pub name: String,
    /// The motion, with the mass of the tied shell nodes included.
    pub body: RigidBody,
    /// The triangles about the centre of mass, in the body frame.
    pub surface: TriSurface,
    /// The vertices in the world now.
    pub vertices: Vec<Vec3>,
    /// The tied shell nodes as point masses: (mass, offset from the centre of mass in the
    /// body frame). Their motion is the shell part's to count (kinetic energy, momentum).
    pub tied: Vec<(f64, Vec3)>,
    /// Impulse received so far from the gas, from the soil and through the ties, N s.
    pub gas_impulse: Vec3,
    pub soil_impulse: Vec3,
    pub tie_impulse: Vec3,
    /// Energy the gas gave the body in its rebounds, J.
    pub gas_work: f64,
    /// The body's own energy at the start (kinetic, tied nodes left out), J.
    pub initial_energy: f64,
    /// The largest speed of the centre of mass so far, m/s, and the momentum then, N s.
    pub peak_speed: f64,
    pub peak_momentum: Vec3,
    /// Velocity and centre of mass at the start, m/s and m.
    pub initial_velocity: Vec3,
    pub initial_center: Vec3,
    pub gravity: Vec3,
}

impl RigidPart {
    /// A body (`body`, its mass including the tied nodes `tied`) with the triangles
    /// `surface` about its centre of mass, under `gravity`.
    pub fn new(
        name: &str,
        body: RigidBody,
        surface: TriSurface,
        tied: Vec<(f64, Vec3)>,
        gravity: Vec3,
    ) -> RigidPart {
        let vertices = surface.world_vertices(body.position(), body.orientation());
        let mut p = RigidPart {
            name: name.to_string(),
            initial_velocity: body.velocity(),
            initial_center: body.position(),
            body,
            surface,
            vertices,
            tied,
            gas_impulse: [0.0; 3],
            soil_impulse: [0.0; 3],
            tie_impulse: [0.0; 3],
            gas_work: 0.0,
            initial_energy: 0.0,
            peak_speed: 0.0,
            peak_momentum: [0.0; 3],
            gravity,
        };
        p.initial_energy = p.own_kinetic_energy();
        p
    }

    /// Advance over a step of length `dt`: the impulses of the last step as a kick, then
    /// gravity and the motion over the step.
    pub fn advance(&mut self, dt: f64) {
        self.body.advance(dt, self.gravity);
        self.vertices = self
            .surface
            .world_vertices(self.body.position(), self.body.orientation());
        let speed = norm(self.body.velocity());
        if speed > self.peak_speed {
            self.peak_speed = speed;
            self.peak_momentum = self.body.momentum();
        }
    }

    /// The body as the gas meets it over a step of length `dt` that moved its vertices
    /// from `x0` to where they are.
    pub fn gas_facets(&self, x0: Vec<Vec3>, dt: f64) -> BodyFacets {
        BodyFacets::new(
            &self.body,
            &self.surface.triangles,
            x0,
            self.vertices.clone(),
            dt,
        )
    }

    /// Take a gas particle's hit.
    pub fn take_gas_hit(&mut self, h: &RigidHit) {
        self.body.apply_impulse(h.point, h.impulse);
        self.gas_impulse = add(self.gas_impulse, h.impulse);
        self.gas_work += h.work;
    }

    /// Take what a tied node at `point` passed on: the impulse `j` and the moment impulse
    /// `h` of its rotations.
    pub fn take_tie_impulse(&mut self, point: Vec3, j: Vec3, h: Vec3) {
        self.body.apply_impulse(point, j);
        self.body.apply_angular_impulse(h);
        self.tie_impulse = add(self.tie_impulse, j);
    }

    /// The kinetic energy of the tied nodes moving with the body (their translations), J.
    fn tied_kinetic_energy(&self) -> f64 {
        let b = &self.body;
        let (v, w) = (b.velocity(), b.angular_velocity());
        self.tied
            .iter()
            .map(|&(m, r)| {
                let u = add(v, cross(w, quat_rotate(b.orientation(), r)));
                0.5 * m * dot(u, u)
            })
            .sum()
    }

    /// The body's own kinetic energy: the tied nodes' is the shell part's, J.
    pub fn own_kinetic_energy(&self) -> f64 {
        self.body.kinetic_energy() - self.tied_kinetic_energy()
    }

    /// The kinetic energy the pending impulses will add at the next kick, J (the same kick
    /// as `RigidBody::advance` gives, on the free degrees of freedom).
    fn pending_energy(&self) -> f64 {
        let b = &self.body;
        let (j, h) = b.pending_impulse();
        let t = b.dofs().translations();
        let (v, m) = (b.velocity(), b.mass());
        let translation: f64 = (0..3)
            .filter(|&k| t[k])
            .map(|k| j[k] * (v[k] + 0.5 * j[k] / m))
            .sum();
        let r = b.dofs().rotations();
        let h = [0, 1, 2].map(|k| if r[k] { h[k] } else { 0.0 });
        let dw = solve_free(&b.inertia_world(), r, h).unwrap_or([0.0; 3]);
        translation + dot(h, add(b.angular_velocity(), scale(dw, 0.5)))
    }

    /// The energy gravity has given up, J (the potential's fall from the start).
    fn gravity_potential(&self) -> f64 {
        -self.body.work_of_gravity()
    }
}

impl Structure for RigidPart {
    /// The body's triangles, every vertex of the body's inverse mass.
    fn soil_wall(&self, contact: ContactModel) -> Wall {
        let n = self.vertices.len();
        let mesh = TriangleMesh {
            x: self.vertices.clone(),
            v: vec![[0.0; 3]; n],
            tris: self.surface.triangles.clone(),
            inverse_mass: vec![1.0 / self.body.mass(); n],
            half_thickness: 0.0,
            impulse: vec![[0.0; 3]; n],
        };
        let mut w = Wall::rigid(&self.name, WallShape::Mesh(mesh), contact);
        w.youngs_modulus = CONTACT_YOUNGS_MODULUS;
        w.poisson_ratio = CONTACT_POISSON_RATIO;
        w
    }

    fn surface_nodes(&self) -> &[Vec3] {
        &self.vertices
    }

    /// Each vertex's impulse at the vertex: the soil spreads a contact over the triangle's
    /// vertices by the contact point's weights, so the moment about the centre is the
    /// contact's.
    fn take_soil_impulses(&mut self, impulses: &[Vec3]) {
        for (x, j) in self.vertices.iter().zip(impulses) {
            if *j != [0.0; 3] {
                self.body.apply_impulse(*x, *j);
                self.soil_impulse = add(self.soil_impulse, *j);
            }
        }
    }
}

impl Part for RigidPart {
    fn name(&self) -> &str {
        &self.name
    }

    fn stage(&self) -> &'static str {
        "rigid bodies"
    }

    /// A rigid body sets no bound on the step: its motion is exact between kicks.
    fn max_substep(&self, _model: &Model) -> f64 {
        f64::INFINITY
    }

    fn energy_terms(&self, _model: &Model, v: &mut Vec<EnergyTerm>) {
        let n = &self.name;
        v.push(term(
            format!("{n}_kinetic_J"),
            self.own_kinetic_energy(),
            Role::Stored,
        ));
        v.push(term(
            format!("{n}_gravity_potential_J"),
            self.gravity_potential(),
            Role::Stored,
        ));
        v.push(term(
            format!("{n}_pending_kick_J"),
            self.pending_energy(),
            Role::Stored,
        ));
        v.push(term(format!("{n}_from_gas_J"), self.gas_work, Role::Detail));
        v.push(term(
            format!("{n}_impulse_work_J"),
            self.body.work_of_impulses(),
            Role::Detail,
        ));
    }

    fn initial_energy(&self) -> f64 {
        self.initial_energy
    }

    fn ledger_tolerance(&self) -> f64 {
        COUPLED_LEDGER_TOLERANCE
    }

    fn history_file(&self) -> &'static str {
        "rigid.csv"
    }

    fn history(&self, c: &mut Columns) {
        let n = &self.name;
        let b = &self.body;
        let vectors = [
            ("x_m", b.position()),
            ("v_m_s", b.velocity()),
            ("a_m_s2", b.acceleration()),
            ("omega_rad_s", b.angular_velocity()),
            ("impulse_Ns", b.impulse_received()),
        ];
        for (what, x) in vectors {
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                c.push(|| format!("{n}_{what}_{axis}"), x[k]);
            }
        }
    }

    fn summary(&self, _model: &Model, doc: &mut Map<String, Value>, _stage: f64, _wall: f64) {
        let b = &self.body;
        let entry = json!({
            "name": self.name,
            "mass_kg": b.mass(),
            "tied_mass_kg": self.tied.iter().map(|t| t.0).sum::<f64>(),
            "velocity_m_s": b.velocity(),
            "peak_speed_m_s": self.peak_speed,
            "momentum_Ns": b.momentum(),
            "impulse_from_momentum_Ns": scale(sub(b.velocity(), self.initial_velocity), b.mass()),
            "peak_momentum_Ns": self.peak_momentum,
            "impulse_gas_Ns": self.gas_impulse,
            "impulse_soil_Ns": self.soil_impulse,
            "impulse_ties_Ns": self.tie_impulse,
            "displacement_m": sub(b.position(), self.initial_center),
        });
        let list = doc.entry("rigid_bodies").or_insert_with(|| json!([]));
        if let Some(l) = list.as_array_mut() {
            l.push(entry);
        }
    }

    fn snapshot_name(&self) -> Option<&str> {
        Some(&self.name)
    }

    /// The triangles where they are (each as a quadrilateral with its last corner twice).
    fn write_snapshot(&self, _model: &Model, t: f64, w: &mut dyn Write) -> io::Result<()> {
        let quads: Vec<[u32; 4]> = self
            .surface
            .triangles
            .iter()
            .map(|&[a, b, c]| [a, b, c, c])
            .collect();
        let vel: Vec<[f32; 3]> = self
            .vertices
            .iter()
            .map(|x| self.body.velocity_at(*x).map(|c| c as f32))
            .collect();
        crate::vtk::write_quads(
            w,
            t,
            &self.vertices,
            &quads,
            &[crate::vtk::Field::vector("velocity", &vel)],
            &[],
        )
    }

    /// A body keeps moving after the blast phase; it drops no load.
    fn end_blast(&mut self, _model: &Model, _t_end: f64) -> f64 {
        0.0
    }
}

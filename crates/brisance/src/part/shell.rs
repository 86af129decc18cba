//! Shell parts: each gas step, a part first advances over the step in sub-steps of its own
//! stable size, loaded by the gas impulses of the previous gas step (held as a constant force
//! over the step) and by its prescribed pressures; the gas then drifts against the facets
//! moving from where the part was to where it now is, and the impulses of that drift wait for
//! the next step. The end of the blast phase drops the particles and their pending loads and
//! rings the part down with mass-proportional damping, critical for its fundamental mode.

use super::ledger::{term, EnergyTerm, Role, COUPLED_LEDGER_TOLERANCE};
use super::{Columns, Part, Structure};
use crate::couple::smoothing::LoadKernel;
use crate::couple::FacetPart;
use crate::dem::{ContactModel, TriangleMesh, Wall, WallShape};
use crate::geometry::{add, cross, dot, scale, sub, Vec3};
use crate::model::Model;
use crate::shell::{Material, ShellPart};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::io::{self, Write};
use std::sync::{Arc, OnceLock};

/// Sampling interval of the reference displacement history used to measure the period.
const SAMPLE_INTERVAL: f64 = 1e-6;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShellBody {
    pub name: String,
    pub part: ShellPart,
    /// Gas impulses not yet applied, per node, N s: those of the last gas step, applied
    /// over the next one; with `impulse_decay_time`, a reservoir released exponentially.
    pub pending_impulse: Vec<Vec3>,
    /// Spatial load smoothing radius (0: off), m.
    pub smooth_radius: f64,
    /// Time constant of the impulse reservoir (0: off), s.
    pub impulse_decay_time: f64,
    /// Impulse the gas has given the part so far, N s, its held (rigid) elements included.
    pub impulse: Vec3,
    /// The part of `impulse` on the held elements, which the support takes, N s.
    pub held_impulse: Vec3,
    /// Impulse the DEM spheres have given the part so far, N s.
    pub dem_impulse: Vec3,
    /// Back pressure now (0 after the blast phase), Pa.
    pub back_pressure: f64,
    /// Prescribed pressure: value (Pa) and [time s, factor] curve. Plain numbers (not the
    /// case's unit-aware type), so that the checkpoint's binary format reads it back.
    pub pressure: Option<(f64, Vec<[f64; 2]>)>,
    /// Work of the prescribed loads (back pressure, pressure), J.
    pub prescribed_work: f64,
    /// Kinetic energy at the start (initial velocity), J.
    pub initial_energy: f64,
    pub peak_kinetic: f64,
    /// Named points (name, nearest node).
    pub points: Vec<(String, usize)>,
    /// Node whose displacement along `normal` is the part's deflection (the first named
    /// point, else the node nearest the part's centre).
    pub reference_node: usize,
    pub normal: Vec3,
    pub max_deflection: f64,
    /// (t, deflection) every SAMPLE_INTERVAL, for the period of the ring-down damping.
    pub samples: Vec<(f64, f64)>,
    /// Period measured at the end of the blast phase, s (0 before).
    pub measured_period: f64,
    pub tris: Vec<[u32; 3]>,
    /// Sub-steps taken so far.
    pub substeps: u64,
    /// Whether DEM spheres touch the part: their impulse is then a column of its history.
    pub sand_contact: bool,
    /// Nodes held by rigid bodies.
    pub ties: Vec<Tie>,
    /// Whether each node is tied to a rigid body.
    pub tied: Vec<bool>,
    /// Work the rigid bodies' holding did on the part through its tied nodes, J.
    pub tie_work: f64,
    /// Scratch of `advance`: prescribed, gas and total nodal forces.
    #[serde(skip)]
    scratch: [Vec<Vec3>; 3],
    /// The smoothing kernel, built from the reference mesh when first needed (so a
    /// resumed run rebuilds the same one).
    #[serde(skip)]
    kernel: OnceLock<Arc<LoadKernel>>,
}

/// Nodes of a shell part held by a rigid body, as LS-DYNA's `*CONSTRAINED_EXTRA_NODES`
/// holds them: all six degrees of freedom follow the body, whose mass includes theirs, and
/// the body takes the forces the rest of the part and the loads put on them.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Tie {
    /// The rigid body, by its index among the rigid bodies.
    pub body: u32,
    pub nodes: Vec<u32>,
    /// Per node: the impulse the node passed to the body over the last advance, N s, and
    /// the moment impulse of its rotations, N m s.
    pub reaction: Vec<Vec3>,
    pub reaction_moment: Vec<Vec3>,
}

/// What a shell part takes from its case besides its mesh: its name, its loads and its
/// points.
pub struct ShellSetup {
    pub name: String,
    /// Radius of the spatial smoothing of the gas loads, m (0: none).
    pub smooth_radius: f64,
    /// Time over which a gas impulse is released, s (0: within its step).
    pub impulse_decay_time: f64,
    /// Pressure on the dry face, Pa.
    pub back_pressure: f64,
    /// A prescribed pressure: its value, Pa, and its time curve.
    pub pressure: Option<(f64, Vec<[f64; 2]>)>,
    /// Named points and the nodes they are at.
    pub points: Vec<(String, usize)>,
    /// The node whose displacement is the part's deflection.
    pub reference_node: usize,
}

impl ShellBody {
    /// A shell part around its mesh as the case holds it (`part`: its nodes fixed and
    /// their initial velocities given), with the case's loads and points.
    pub fn new(part: ShellPart, setup: ShellSetup) -> ShellBody {
        let tris = part
            .mesh
            .quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        let n = part.x.len();
        let initial_energy = part.energies().kinetic;
        let normal = part_normal(&part);
        ShellBody {
            name: setup.name,
            pending_impulse: vec![[0.0; 3]; n],
            smooth_radius: setup.smooth_radius,
            impulse_decay_time: setup.impulse_decay_time,
            impulse: [0.0; 3],
            held_impulse: [0.0; 3],
            dem_impulse: [0.0; 3],
            back_pressure: setup.back_pressure,
            pressure: setup.pressure,
            prescribed_work: 0.0,
            initial_energy,
            peak_kinetic: initial_energy,
            points: setup.points,
            reference_node: setup.reference_node,
            normal,
            max_deflection: 0.0,
            samples: vec![],
            measured_period: 0.0,
            tris,
            substeps: 0,
            sand_contact: false,
            ties: vec![],
            tied: vec![false; n],
            tie_work: 0.0,
            part,
            scratch: Default::default(),
            kernel: OnceLock::new(),
        }
    }

    pub fn stable_dt(&self) -> f64 {
        self.part.stable_dt()
    }

    /// Tie `nodes` to rigid body `body`: they are held in all six degrees of freedom and
    /// move as the body drives them ([`ShellBody::drive_ties`]).
    pub fn tie(&mut self, body: u32, nodes: Vec<u32>) {
        for &i in &nodes {
            self.part.fix(i as usize, [true; 6]);
            self.tied[i as usize] = true;
        }
        let n = nodes.len();
        self.ties.push(Tie {
            body,
            nodes,
            reaction: vec![[0.0; 3]; n],
            reaction_moment: vec![[0.0; 3]; n],
        });
    }

    /// Give the nodes tied to `body` its motion at the start of a step: the velocity
    /// `v + omega x (x - com)` of the body's point where each node is, and its spin.
    pub fn drive_ties(&mut self, body: u32, v: Vec3, omega: Vec3, com: Vec3) {
        let mut held = false;
        for t in self.ties.iter().filter(|t| t.body == body) {
            held = true;
            for &i in &t.nodes {
                let i = i as usize;
                let r = sub(self.part.x[i], com);
                self.part.v[i] = add(v, cross(omega, r));
                self.part.omega[i] = omega;
            }
        }
        if held {
            // the ring-down damping acts relative to the holder
            self.part.frame_velocity = v;
        }
    }

    /// After a sub-step of length `h` (internal forces over `hv`) under the nodal forces
    /// `f`: what each tied node, held at its velocity, passed to the body, `h f - hv f_int`,
    /// and the work the holding did on the part, the opposite of that on the nodes' motion.
    fn collect_tie_reactions(&mut self, h: f64, hv: f64, f: &[Vec3]) {
        let part = &self.part;
        let mut work = 0.0;
        for t in &mut self.ties {
            for (k, &i) in t.nodes.iter().enumerate() {
                let i = i as usize;
                let fi = part.nodal_force(i);
                let j = sub(scale(f[i], h), scale([fi[0], fi[1], fi[2]], hv));
                let l = scale([fi[3], fi[4], fi[5]], -hv);
                t.reaction[k] = add(t.reaction[k], j);
                t.reaction_moment[k] = add(t.reaction_moment[k], l);
                work -= dot(j, part.v[i]) + dot(l, part.omega[i]);
            }
        }
        self.tie_work += work;
    }

    /// Each node's inverse translational mass, 0 where it is held (fixed or tied).
    fn inverse_masses(&self) -> Vec<f64> {
        let p = &self.part;
        p.mass
            .iter()
            .zip(&p.fixed)
            .map(|(m, f)| if f[0] && f[1] && f[2] { 0.0 } else { 1.0 / m })
            .collect()
    }

    /// Hand each tied node's reaction since the last call to `take` (body, node position,
    /// impulse, moment impulse), and start the next from zero.
    pub fn pass_tie_reactions(&mut self, mut take: impl FnMut(u32, Vec3, Vec3, Vec3)) {
        for t in &mut self.ties {
            for (k, &i) in t.nodes.iter().enumerate() {
                take(
                    t.body,
                    self.part.x[i as usize],
                    t.reaction[k],
                    t.reaction_moment[k],
                );
                t.reaction[k] = [0.0; 3];
                t.reaction_moment[k] = [0.0; 3];
            }
        }
    }

    /// Whether element `e` is held by its support (all its nodes fixed, none of them tied
    /// to a rigid body): its load then goes to the support, not to the part.
    pub fn is_held(&self, e: usize) -> bool {
        self.part.is_rigid(e)
            && !self.part.mesh.quads[e]
                .iter()
                .any(|&i| self.tied[i as usize])
    }

    /// The impulse of the gas and the spheres on the part, along its normal (magnitude), N s.
    pub fn normal_impulse(&self) -> f64 {
        dot(add(self.impulse, self.dem_impulse), self.normal).abs()
    }

    /// Displacement of the reference node along the part's normal, m: relative to the
    /// holder (the mean displacement of the tied nodes) where the part is tied to a body.
    pub fn deflection(&self) -> f64 {
        let i = self.reference_node;
        dot(sub(self.part.x[i], self.part.mesh.nodes[i]), self.normal) - self.holder_displacement()
    }

    /// The mean displacement of the tied nodes along the part's normal, m (0 untied).
    fn holder_displacement(&self) -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for t in &self.ties {
            for &i in &t.nodes {
                let i = i as usize;
                sum += dot(sub(self.part.x[i], self.part.mesh.nodes[i]), self.normal);
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            sum / n as f64
        }
    }

    /// Advance over `[t0, t0 + dt]` in equal sub-steps no longer than `max_sub`, with the
    /// pending gas impulses spread evenly over the step, or with an `impulse_decay_time`
    /// tau, released by the fraction 1 - exp(-h / tau) of what is left at each sub-step h.
    pub fn advance(&mut self, t0: f64, dt: f64, max_sub: f64) -> u64 {
        self.advance_on(t0, dt, max_sub, None)
    }

    /// [`ShellBody::advance`] with the elements split among the ranks of `share`, if given
    /// (see [`crate::shell::ShellPart::step_on`]). Collective then.
    pub fn advance_on(
        &mut self,
        t0: f64,
        dt: f64,
        max_sub: f64,
        share: Option<&dyn crate::parallel::Comm>,
    ) -> u64 {
        // The schedule's step is t1 - t0 of a step meant to be max_sub long: a rounding
        // error above max_sub must not split it in two (the sub-step size would then jump
        // between max_sub and max_sub / 2 from one step to the next).
        let n_sub = (dt / max_sub * (1.0 - 1e-9)).ceil().max(1.0) as u64;
        let h = dt / n_sub as f64;
        let nn = self.part.x.len();
        let [mut prescribed, mut gas, mut f] = std::mem::take(&mut self.scratch);
        prescribed.resize(nn, [0.0; 3]);
        gas.resize(nn, [0.0; 3]);
        f.resize(nn, [0.0; 3]);
        let tau = self.impulse_decay_time;
        let released = if tau > 0.0 { -(-h / tau).exp_m1() } else { 0.0 };
        for k in 0..n_sub {
            let tm = t0 + (k as f64 + 0.5) * h;
            prescribed.iter_mut().for_each(|x| *x = [0.0; 3]);
            if self.back_pressure != 0.0 {
                // the dry face is the one the normals point to: it pushes against them
                self.part.add_pressure(-self.back_pressure, &mut prescribed);
            }
            if let Some((value, curve)) = &self.pressure {
                self.part
                    .add_pressure(value * crate::case::curve_at(curve, tm), &mut prescribed);
            }
            for i in 0..nn {
                gas[i] = if tau > 0.0 {
                    let q = self.pending_impulse[i];
                    self.pending_impulse[i] = scale(q, 1.0 - released);
                    scale(q, released / h)
                } else {
                    scale(self.pending_impulse[i], 1.0 / dt)
                };
                f[i] = add(gas[i], prescribed[i]);
            }
            // the internal forces act over the mean of the last and this sub-step
            let hv = self.part.last_dt.map_or(h, |d| 0.5 * (d + h));
            self.part.step_on(h, &f, share);
            self.prescribed_work += self.part.work_of(&prescribed);
            self.collect_tie_reactions(h, hv, &f);
        }
        self.scratch = [prescribed, gas, f];
        if tau == 0.0 {
            self.pending_impulse.iter_mut().for_each(|j| *j = [0.0; 3]);
        }
        let w = self.deflection();
        if w.abs() > self.max_deflection.abs() {
            self.max_deflection = w;
        }
        let t1 = t0 + dt;
        if self
            .samples
            .last()
            .is_none_or(|s| t1 - s.0 >= SAMPLE_INTERVAL)
        {
            self.samples.push((t1, w));
        }
        let ke = self.kinetic_energy();
        self.peak_kinetic = self.peak_kinetic.max(ke);
        self.substeps += n_sub;
        n_sub
    }

    /// The part's facets over a gas step that moved its nodes from `x0` to where they are.
    pub fn facets(&self, x0: Vec<Vec3>, dt: f64) -> FacetPart {
        let x1 = self.part.x.clone();
        let vel = x0
            .iter()
            .zip(&x1)
            .map(|(a, b)| scale(sub(*b, *a), 1.0 / dt))
            .collect();
        let inv_mass = self.inverse_masses();
        FacetPart {
            tris: self.tris.clone(),
            rigid: (0..self.tris.len()).map(|k| self.is_held(k / 2)).collect(),
            x0,
            x1,
            vel,
            inv_mass,
            smoothing: (self.smooth_radius > 0.0).then(|| {
                self.kernel
                    .get_or_init(|| {
                        Arc::new(LoadKernel::new(
                            self.smooth_radius,
                            &self.part.mesh.nodes,
                            &self.tris,
                        ))
                    })
                    .clone()
            }),
        }
    }

    /// End of the blast phase: no more gas loads or back pressure, and damping `2 omega_1`
    /// with the fundamental period measured from the deflection history over
    /// `window_start..` (spectral peak; see `period`).
    pub fn start_ring_down(&mut self, window_start: f64) {
        self.pending_impulse.iter_mut().for_each(|j| *j = [0.0; 3]);
        self.back_pressure = 0.0;
        let w: Vec<(f64, f64)> = self
            .samples
            .iter()
            .copied()
            .filter(|s| s.0 >= window_start)
            .collect();
        let t = period(&w).unwrap_or(0.0);
        self.measured_period = t;
        if t > 0.0 {
            self.part.damping = 2.0 * std::f64::consts::TAU / t;
        }
    }

    /// Area of the deformable elements whose centroid (reference configuration) lies within
    /// `r` of `c`: the area a sensor on the part sees (rigid elements take no load).
    pub fn area_within(&self, c: Vec3, r: f64) -> f64 {
        let m = &self.part.mesh;
        m.quads
            .iter()
            .enumerate()
            .filter(|(e, _)| !self.part.is_rigid(*e))
            .filter_map(|(_, q)| {
                let x = |i: usize| m.nodes[q[i] as usize];
                let centroid = scale(add(add(x(0), x(1)), add(x(2), x(3))), 0.25);
                let d = sub(centroid, c);
                let a = crate::geometry::cross(sub(x(2), x(0)), sub(x(3), x(1)));
                (dot(d, d) <= r * r).then(|| 0.5 * dot(a, a).sqrt())
            })
            .sum()
    }

    /// Energy the impulse reservoir would give the part if released at once: the sum over
    /// nodes of v . Q + |Q|^2 / 2 M. It is held, not lost, so the ledger counts it as stored.
    pub fn reservoir_energy(&self) -> f64 {
        let p = &self.part;
        let mut e = 0.0;
        for (i, q) in self.pending_impulse.iter().enumerate() {
            if p.fixed[i].iter().all(|&f| f) {
                continue;
            }
            e += dot(p.v[i], *q) + 0.5 * dot(*q, *q) / p.mass[i];
        }
        e
    }

    /// The kinetic energy of the part's motion, J: relative to its holder's translation
    /// where it is tied to a moving body (the ring-down ends when the plate is at rest on
    /// its holder, not when the holder stops).
    pub fn kinetic_energy(&self) -> f64 {
        if self.ties.is_empty() {
            return self.part.energies().kinetic;
        }
        let p = &self.part;
        let u = p.frame_velocity;
        let translation: f64 = (0..p.x.len())
            .map(|i| 0.5 * p.mass[i] * dot(sub(p.v[i], u), sub(p.v[i], u)))
            .sum();
        let rotation: f64 = (0..p.x.len())
            .map(|i| 0.5 * p.inertia[i] * dot(p.omega[i], p.omega[i]))
            .sum();
        translation + rotation
    }
}

impl Structure for ShellBody {
    /// The mid-surface's triangles, with the nodes' inverse masses (0 where held) and the
    /// material's elastic constants for the contact stiffness.
    fn soil_wall(&self, contact: ContactModel) -> Wall {
        let n = self.part.x.len();
        let inverse_mass = self.inverse_masses();
        let mesh = TriangleMesh {
            x: self.part.x.clone(),
            v: vec![[0.0; 3]; n],
            tris: self.tris.clone(),
            inverse_mass,
            half_thickness: 0.5 * self.part.mesh.thickness.iter().cloned().fold(0.0, f64::max),
            impulse: vec![[0.0; 3]; n],
        };
        let mut w = Wall::rigid(&self.name, WallShape::Mesh(mesh), contact);
        let (Material::Elastic {
            youngs_modulus,
            poisson_ratio,
            ..
        }
        | Material::ModifiedJohnsonCook {
            youngs_modulus,
            poisson_ratio,
            ..
        }) = self.part.material;
        w.youngs_modulus = youngs_modulus;
        w.poisson_ratio = poisson_ratio;
        w
    }

    fn surface_nodes(&self) -> &[Vec3] {
        &self.part.x
    }

    fn take_soil_impulses(&mut self, impulses: &[Vec3]) {
        for (q, j) in self.pending_impulse.iter_mut().zip(impulses) {
            *q = add(*q, *j);
            self.dem_impulse = add(self.dem_impulse, *j);
        }
    }
}

impl Part for ShellBody {
    fn name(&self) -> &str {
        &self.name
    }

    fn stage(&self) -> &'static str {
        "shells"
    }

    /// The Courant step times `run.shell_courant`.
    fn max_substep(&self, model: &Model) -> f64 {
        model.case.run.shell_courant * self.stable_dt()
    }

    fn aligns_schedule(&self) -> bool {
        true
    }

    fn substeps(&self) -> u64 {
        self.substeps
    }

    fn energy_terms(&self, _model: &Model, v: &mut Vec<EnergyTerm>) {
        let e = self.part.energies();
        let n = &self.name;
        v.push(term(format!("{n}_kinetic_J"), e.kinetic, Role::Stored));
        v.push(term(format!("{n}_internal_J"), e.internal, Role::Stored));
        v.push(term(
            format!("{n}_plastic_work_J"),
            e.plastic_work,
            Role::Detail,
        ));
        v.push(term(format!("{n}_hourglass_J"), e.hourglass, Role::Stored));
        v.push(term(format!("{n}_damping_J"), e.damping, Role::Sink));
        if self.impulse_decay_time > 0.0 {
            v.push(term(
                format!("{n}_load_reservoir_J"),
                self.reservoir_energy(),
                Role::Stored,
            ));
        }
        v.push(term(
            format!("{n}_load_work_J"),
            self.prescribed_work,
            Role::Source,
        ));
    }

    fn initial_energy(&self) -> f64 {
        self.initial_energy
    }

    fn ledger_tolerance(&self) -> f64 {
        COUPLED_LEDGER_TOLERANCE
    }

    /// The displacement of each named point, the deflection of the reference point along
    /// the part's normal, the impulse the gas gave the part and, with sand, the sand's.
    fn history(&self, c: &mut Columns) {
        let n = &self.name;
        const AXES: [&str; 3] = ["x", "y", "z"];
        for (p, i) in &self.points {
            let u = sub(self.part.x[*i], self.part.mesh.nodes[*i]);
            for (a, uk) in AXES.iter().zip(u) {
                c.push(|| format!("{n}_{p}_u{a}_m"), uk);
            }
        }
        c.push(|| format!("{n}_deflection_m"), self.deflection());
        for (a, j) in AXES.iter().zip(self.impulse) {
            c.push(|| format!("{n}_impulse_{a}_Ns"), j);
        }
        if self.sand_contact {
            for (a, j) in AXES.iter().zip(self.dem_impulse) {
                c.push(|| format!("{n}_dem_impulse_{a}_Ns"), j);
            }
        }
    }

    /// An entry of `shells`, and the headline numbers of the first shell at the top level.
    fn summary(&self, _model: &Model, doc: &mut Map<String, Value>, _stage: f64, _wall: f64) {
        let e = self.part.energies();
        let gas = dot(self.impulse, self.normal).abs();
        let dem = dot(self.dem_impulse, self.normal).abs();
        let entry = json!({
            "name": self.name,
            "center_max_deflection_m": self.max_deflection,
            "center_residual_deflection_m": self.deflection(),
            "plate_impulse_Ns": self.normal_impulse(),
            "plate_impulse_gas_Ns": gas,
            "plate_impulse_dem_Ns": dem,
            "impulse_Ns": self.impulse,
            "held_impulse_gas_Ns": self.held_impulse,
            "dem_impulse_Ns": self.dem_impulse,
            "ring_down_period_s": self.measured_period,
            "plastic_work_J": e.plastic_work,
            "max_plastic_strain": self.part.element_plastic_strain().into_iter().fold(0.0, f64::max),
            "nodes": self.part.x.len(),
            "elements": self.part.mesh.quads.len(),
        });
        let list = doc.entry("shells").or_insert_with(|| json!([]));
        let first = list.as_array().is_some_and(|l| l.is_empty());
        if let Some(l) = list.as_array_mut() {
            l.push(entry);
        }
        if first {
            for k in [
                "center_max_deflection_m",
                "center_residual_deflection_m",
                "plate_impulse_Ns",
                "plate_impulse_gas_Ns",
                "plate_impulse_dem_Ns",
            ] {
                let v = doc["shells"][0][k].clone();
                doc.insert(k.into(), v);
            }
        }
        let n = doc
            .get("shell_substeps")
            .and_then(Value::as_u64)
            .unwrap_or(0);
        doc.insert("shell_substeps".into(), json!(n + self.substeps));
    }

    fn snapshot_name(&self) -> Option<&str> {
        Some(&self.name)
    }

    fn write_snapshot(&self, _model: &Model, t: f64, w: &mut dyn Write) -> io::Result<()> {
        crate::vtk::write_shell(w, &self.part, t)
    }

    /// Drops the loads still held in the impulse reservoir, and rings down from a window
    /// that starts at a fifth of the blast phase.
    fn end_blast(&mut self, _model: &Model, t_end: f64) -> f64 {
        let dropped = if self.impulse_decay_time > 0.0 {
            self.reservoir_energy()
        } else {
            0.0
        };
        self.start_ring_down(0.2 * t_end);
        dropped
    }

    fn rung_down(&self, fraction: f64) -> bool {
        self.kinetic_energy() <= fraction * self.peak_kinetic
    }
}

/// Period of the strongest oscillation of a sampled history: the peak of its power
/// spectrum (resampled on 1,024 equal intervals, the straight-line trend removed, a direct Fourier sum on
/// frequencies four times finer than 1 / window, from two cycles per window up). Mean
/// crossings would count the shot noise of the particle impacts riding on the plate's
/// motion; the spectrum separates it from the fundamental, which dominates the plate's
/// oscillation about its deformed shape. `None` for fewer than 16 samples.
pub fn period(w: &[(f64, f64)]) -> Option<f64> {
    const N: usize = 1024;
    if w.len() < 16 {
        return None;
    }
    let (t0, t1) = (w[0].0, w[w.len() - 1].0);
    let span = t1 - t0;
    if span <= 0.0 {
        return None;
    }
    let mut y = vec![0.0; N];
    let mut j = 0;
    for (i, yi) in y.iter_mut().enumerate() {
        let t = t0 + span * i as f64 / (N - 1) as f64;
        while j + 2 < w.len() && w[j + 1].0 < t {
            j += 1;
        }
        let (a, b) = (w[j], w[j + 1]);
        let f = if b.0 > a.0 {
            ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        *yi = a.1 + f * (b.1 - a.1);
    }
    // remove the straight-line trend (the plate still creeping), not only the mean: a
    // trend would put its power into the lowest frequencies
    let n = N as f64;
    let xm = 0.5 * (n - 1.0);
    let ym = y.iter().sum::<f64>() / n;
    let sxy: f64 = y
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64 - xm) * (v - ym))
        .sum();
    let sxx: f64 = (0..N).map(|i| (i as f64 - xm).powi(2)).sum();
    let slope = sxy / sxx;
    for (i, v) in y.iter_mut().enumerate() {
        *v -= ym + slope * (i as f64 - xm);
    }
    let dt = span / (N - 1) as f64;
    let mut best = (0.0, None);
    // frequencies k / (4 span), from 2 cycles per window to the resampling's Nyquist / 4
    for k in 8..(N / 2) {
        let f = k as f64 / (4.0 * span);
        let (mut c, mut s) = (0.0, 0.0);
        for (i, v) in y.iter().enumerate() {
            let ph = std::f64::consts::TAU * f * i as f64 * dt;
            c += v * ph.cos();
            s += v * ph.sin();
        }
        let power = c * c + s * s;
        if power > best.0 {
            best = (power, Some(1.0 / f));
        }
    }
    best.1
}

/// Area-weighted mean unit normal of a part's elements (reference configuration).
fn part_normal(p: &ShellPart) -> Vec3 {
    let mut n = [0.0; 3];
    for q in &p.mesh.quads {
        let x = |i: usize| p.mesh.nodes[q[i] as usize];
        n = add(n, crate::geometry::cross(sub(x(2), x(0)), sub(x(3), x(1))));
    }
    let l = dot(n, n).sqrt();
    if l > 0.0 {
        scale(n, 1.0 / l)
    } else {
        [0.0, 0.0, 1.0]
    }
}

#[cfg(test)]
mod tests {
    use super::period;

    /// A 1.2 ms oscillation with a smaller 0.1 ms one and a drift four times its amplitude
    /// over the window riding on it, sampled
    /// unevenly: the period found is the 1.2 ms one within 3% (the frequency grid is a
    /// quarter of 1/window = 1.6% apart here).
    #[test]
    fn period_of_the_dominant_oscillation() {
        let mut w = vec![];
        let mut t = 2e-3;
        let mut k = 0u32;
        while t < 10e-3 {
            let y = 18e-3
                + 1e-3 * (std::f64::consts::TAU * t / 1.2e-3).sin()
                + 0.3e-3 * (std::f64::consts::TAU * t / 0.1e-3).sin()
                + 0.5 * (t - 2e-3);
            w.push((t, y));
            k += 1;
            t += 1e-6 * (1.0 + (k % 3) as f64);
        }
        let p = period(&w).unwrap();
        assert!((p / 1.2e-3 - 1.0).abs() < 0.03, "period {p}");
    }
}

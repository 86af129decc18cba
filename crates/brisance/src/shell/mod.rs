//! Explicit shell finite elements: 4-node Belytschko-Lin-Tsay shells with elastic or modified
//! Johnson-Cook material, central-difference time integration, lumped mass.
//! See docs/shell-model.md for the formulation and the tests that check it.
//!
//! Determinism: element forces are computed in parallel into per-element arrays and then
//! gathered per node in a fixed order (node -> element adjacency built once), and every sum
//! over elements or nodes is taken serially in index order, so results are bitwise the same
//! with any number of rayon threads.

pub mod element;
mod fields;
pub mod keyword;
pub mod material;
pub mod mesh;

pub use element::ElementState;
pub use keyword::{parse_keyword, read_keyword};
pub use material::{preset, Material, PointState};
pub use mesh::{generate_plate, generate_plate_rect, ShellMesh};

use crate::geometry::{add, dot, norm, scale, sub, Vec3};
use crate::parallel::{gather_all, Comm};
use element::Context;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The elements rank `rank` of `ranks` computes when a part's `ne` elements are split
/// among them: an equal share in index order.
pub fn element_range(ne: usize, rank: usize, ranks: usize) -> Range<usize> {
    ne * rank / ranks..ne * (rank + 1) / ranks
}

/// Safety factor on the Courant step of [`ShellPart::stable_dt`].
pub const COURANT_SAFETY: f64 = 0.9;
/// Usual number of Gauss points through the thickness.
pub const DEFAULT_INTEGRATION_POINTS: usize = 5;
/// Usual hourglass coefficient.
pub const DEFAULT_HOURGLASS: f64 = 0.1;

/// Energy account of a shell part, J.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct ShellEnergies {
    /// Translational plus rotational kinetic energy at the last half step.
    pub kinetic: f64,
    /// Stress work (elastic plus plastic), transverse shear included.
    pub internal: f64,
    /// Plastic part of `internal`.
    pub plastic_work: f64,
    /// Work of the hourglass resistance.
    pub hourglass: f64,
    /// Dissipated by mass-proportional damping.
    pub damping: f64,
    /// Accumulated work of the external forces (see [`ShellPart::work_of`] for the measure).
    pub external_work: f64,
}

impl ShellEnergies {
    /// kinetic + internal + hourglass + damping - external work: constant (the initial kinetic
    /// energy) when the energy balance holds.
    pub fn balance(&self) -> f64 {
        self.kinetic + self.internal + self.hourglass + self.damping - self.external_work
    }
}

/// A deformable shell part and its whole state (serializable, for checkpoints).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShellPart {
    /// Reference configuration.
    pub mesh: ShellMesh,
    /// Current nodal positions.
    pub x: Vec<Vec3>,
    /// Nodal velocities (central difference: at the half step).
    pub v: Vec<Vec3>,
    /// Nodal angular velocities (global frame, at the half step).
    pub omega: Vec<Vec3>,
    /// Lumped translational nodal mass.
    pub mass: Vec<f64>,
    /// Lumped rotational inertia per node (scalar, scaled: see `new`).
    pub inertia: Vec<f64>,
    /// Per node: ux uy uz rx ry rz fixed. A fixed degree of freedom keeps its velocity (zero
    /// unless the caller sets one: that prescribes a motion).
    pub fixed: Vec<[bool; 6]>,
    /// Mass-proportional damping coefficient, 1/s (0 = off): f = -damping * M (v - u), on
    /// the translations (relative to `frame_velocity` u) and the rotations.
    pub damping: f64,
    /// Velocity of the frame the damping acts in, m/s: the holder's, for a part held by a
    /// moving body (zero for a part held by the ground).
    #[serde(default)]
    pub frame_velocity: Vec3,
    pub material: Material,
    /// Through-thickness Gauss points and weights on [-1, 1].
    pub zeta: Vec<f64>,
    pub weight: Vec<f64>,
    /// Hourglass coefficient.
    pub hourglass: f64,
    pub elements: Vec<ElementState>,
    /// Integration points, `zeta.len()` per element, element by element.
    pub points: Vec<PointState>,
    /// Node -> (element, corner) adjacency in CSR form, in element order.
    pub adj_start: Vec<u32>,
    pub adj: Vec<(u32, u8)>,
    pub time: f64,
    pub steps: u64,
    pub damping_energy: f64,
    pub external_work: f64,
    /// Size of the last step (None before the first). The velocities live at the middle of
    /// the last step, so the internal forces of the next step act on them over half of it
    /// and half of the new one.
    #[serde(default)]
    pub last_dt: Option<f64>,
    /// Scratch: element forces of the last step (rebuilt when empty).
    #[serde(skip)]
    forces: Vec<[[f64; 6]; 4]>,
    /// Scratch: midpoint configuration of the last step.
    #[serde(skip)]
    x_mid: Vec<Vec3>,
    /// Scratch: per-node damping and external work of the last step, summed serially.
    #[serde(skip)]
    node_work: Vec<[f64; 2]>,
    /// Scratch: per-node work displacement of the last step (see [`ShellPart::work_of`]).
    #[serde(skip)]
    work_disp: Vec<Vec3>,
    /// Scratch: the internal force and moment on each node of the last step, its elements'
    /// summed in adjacency order.
    #[serde(skip)]
    node_force: Vec<[f64; 6]>,
    /// Scratch: what each rank sends of its elements' forces, for the rank count it was
    /// made for (see [`ForceShares`]).
    #[serde(skip)]
    shares: Option<ForceShares>,
}

/// What each rank of a split sends of its share of the elements' forces every sub-step: the
/// summed force of each node whose elements are all its own, and the forces of its elements
/// that touch a node of another rank's element (whose sum that node's ranks form alike from
/// every rank's). A fourth of the bytes of all its elements' forces on a plate.
#[derive(Clone, Debug, Default)]
struct ForceShares {
    ranks: usize,
    /// Per rank: the nodes all of whose elements are in its share.
    own_nodes: Vec<Vec<u32>>,
    /// Per rank: its elements with a node of another rank's element.
    edge_elements: Vec<Vec<u32>>,
    /// The nodes with elements of several ranks.
    shared_nodes: Vec<u32>,
}

impl ForceShares {
    fn new(adj_start: &[u32], adj: &[(u32, u8)], elements: &[ElementState], ranks: usize) -> Self {
        let ne = elements.len();
        let rank_of = |e: u32| {
            (0..ranks)
                .find(|&k| element_range(ne, k, ranks).contains(&(e as usize)))
                .expect("every element is in one rank's share")
        };
        let nn = adj_start.len() - 1;
        let mut owner = vec![None; nn];
        let mut own_nodes = vec![vec![]; ranks];
        let mut shared_nodes = vec![];
        for (a, o) in owner.iter_mut().enumerate() {
            let around = &adj[adj_start[a] as usize..adj_start[a + 1] as usize];
            let Some(&(first, _)) = around.first() else {
                continue;
            };
            let k = rank_of(first);
            if around
                .iter()
                .all(|&(e, _)| element_range(ne, k, ranks).contains(&(e as usize)))
            {
                own_nodes[k].push(a as u32);
                *o = Some(k);
            } else {
                shared_nodes.push(a as u32);
            }
        }
        let edge_elements = (0..ranks)
            .map(|k| {
                element_range(ne, k, ranks)
                    .filter(|&e| {
                        elements[e]
                            .nodes
                            .iter()
                            .any(|&n| owner[n as usize] != Some(k))
                    })
                    .map(|e| e as u32)
                    .collect()
            })
            .collect();
        ForceShares {
            ranks,
            own_nodes,
            edge_elements,
            shared_nodes,
        }
    }
}

impl ShellPart {
    /// Builds a part at rest in its reference configuration. `integration_points`: Gauss
    /// points through the thickness (1..=10; 5 is usual, 1 gives a membrane). `hourglass`:
    /// stiffness-form hourglass coefficient (0.1 is usual, 0 = none). Refuses degenerate
    /// elements (zero or negative area, twisted or non-convex, aspect ratio over 50, warp
    /// over 20 degrees), naming the element index.
    pub fn new(
        mesh: ShellMesh,
        material: Material,
        integration_points: usize,
        hourglass: f64,
    ) -> Result<ShellPart, String> {
        mesh.validate()?;
        material.validate()?;
        if !(1..=10).contains(&integration_points) {
            return Err(format!(
                "shell: integration_points must be 1 to 10, got {integration_points}"
            ));
        }
        if !(hourglass >= 0.0 && hourglass.is_finite()) {
            return Err(format!(
                "shell: hourglass coefficient must be >= 0, got {hourglass}"
            ));
        }
        let nn = mesh.nodes.len();
        let rho = material.density();
        let mut mass = vec![0.0; nn];
        let mut inertia = vec![0.0; nn];
        let mut elements = Vec::with_capacity(mesh.quads.len());
        for (e, q) in mesh.quads.iter().enumerate() {
            let xs = q.map(|n| mesh.nodes[n as usize]);
            element::check_quality(&xs).map_err(|m| format!("shell: element {e}: {m}"))?;
            let (xref, bref, area) = element::reference(&xs);
            let h = mesh.thickness[e];
            let me = rho * area * h;
            for &n in q {
                mass[n as usize] += 0.25 * me;
                // Rotary inertia scaled up from m h^2/12 so that the rotations (stiffened
                // by transverse shear) never limit the Courant step.
                inertia[n as usize] += 0.25 * me * (h * h / 12.0 + area / 8.0);
            }
            elements.push(ElementState {
                nodes: *q,
                xref,
                bref,
                thickness: h,
                mass: me,
                shear: [0.0; 2],
                hourglass: [0.0; 5],
                internal_energy: 0.0,
                plastic_work: 0.0,
                hourglass_energy: 0.0,
            });
        }
        // Adjacency in element order.
        let mut count = vec![0u32; nn + 1];
        for q in &mesh.quads {
            for &n in q {
                count[n as usize + 1] += 1;
            }
        }
        for i in 0..nn {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut adj = vec![(0u32, 0u8); count[nn] as usize];
        for (e, q) in mesh.quads.iter().enumerate() {
            for (c, &n) in q.iter().enumerate() {
                adj[fill[n as usize] as usize] = (e as u32, c as u8);
                fill[n as usize] += 1;
            }
        }
        // Nodes that no element uses carry no mass: they are fixed.
        let fixed: Vec<[bool; 6]> = mass.iter().map(|&m| [m == 0.0; 6]).collect();
        let (zeta, weight) = element::gauss_legendre(integration_points);
        let t0 = material.initial_temperature();
        let points = vec![
            PointState {
                temperature: t0,
                ..Default::default()
            };
            elements.len() * integration_points
        ];
        Ok(ShellPart {
            x: mesh.nodes.clone(),
            v: vec![[0.0; 3]; nn],
            omega: vec![[0.0; 3]; nn],
            mass,
            inertia,
            fixed,
            damping: 0.0,
            frame_velocity: [0.0; 3],
            material,
            zeta,
            weight,
            hourglass,
            elements,
            points,
            adj_start: count,
            adj,
            time: 0.0,
            steps: 0,
            damping_energy: 0.0,
            external_work: 0.0,
            last_dt: None,
            forces: Vec::new(),
            x_mid: Vec::new(),
            node_work: Vec::new(),
            work_disp: Vec::new(),
            node_force: Vec::new(),
            shares: None,
            mesh,
        })
    }

    pub fn nodes(&self) -> usize {
        self.x.len()
    }
    pub fn integration_points(&self) -> usize {
        self.zeta.len()
    }

    /// Fixes degrees of freedom (ux uy uz rx ry rz) of a node and zeroes their velocity.
    pub fn fix(&mut self, node: usize, dofs: [bool; 6]) {
        for (i, &d) in dofs.iter().enumerate() {
            if d {
                self.fixed[node][i] = true;
                if i < 3 {
                    self.v[node][i] = 0.0;
                } else {
                    self.omega[node][i - 3] = 0.0;
                }
            }
        }
    }

    /// Symmetry plane `x[axis] = coord` (nodes within `tol` of it): fixes the translation
    /// along `axis` and the rotations about the two other axes. Returns the node count.
    pub fn symmetry_plane(&mut self, axis: usize, coord: f64, tol: f64) -> usize {
        let mut d = [false; 6];
        d[axis] = true;
        d[3 + (axis + 1) % 3] = true;
        d[3 + (axis + 2) % 3] = true;
        let ns = self.nodes_where(|p| (p[axis] - coord).abs() <= tol);
        for &n in &ns {
            self.fix(n, d);
        }
        ns.len()
    }

    /// An element is rigid when every degree of freedom of its four nodes is fixed: it is
    /// skipped (no forces, no pressure, no stable step; stress updated only under a
    /// prescribed motion).
    pub fn is_rigid(&self, e: usize) -> bool {
        rigid(&self.fixed, &self.elements[e])
    }

    /// Nodes whose current position satisfies `f`, in index order.
    pub fn nodes_where(&self, f: impl Fn(Vec3) -> bool) -> Vec<usize> {
        (0..self.x.len()).filter(|&i| f(self.x[i])).collect()
    }

    /// Courant step: 0.9 (COURANT_SAFETY) times the smallest characteristic length over the
    /// plate wave speed sqrt(E / (rho (1 - nu^2))). The characteristic length of an element
    /// is its area over its longest side (LS-DYNA's default for quads), divided by
    /// sqrt(1 + nu): on a square mesh the highest mode of the one-point quad (dilatation
    /// alternating node by node) has omega = 2 c sqrt(1 + nu) / L, so area / longest side
    /// alone would put 0.9 of it above the stability limit. Rigid elements are skipped.
    pub fn stable_dt(&self) -> f64 {
        let c = self.material.plate_wave_speed() * (1.0 + self.material.poisson_ratio()).sqrt();
        // A minimum does not depend on the order of reduction: deterministic in parallel.
        let lmin = self
            .elements
            .par_iter()
            .filter(|el| !rigid(&self.fixed, el))
            .map(|el| {
                let xs = el.nodes.map(|n| self.x[n as usize]);
                let area = norm(element_area_normal(xs[0], xs[1], xs[2], xs[3]));
                let mut smax: f64 = 0.0;
                for k in 0..4 {
                    smax = smax.max(norm(sub(xs[(k + 1) % 4], xs[k])));
                }
                area / smax
            })
            .reduce(|| f64::INFINITY, f64::min);
        COURANT_SAFETY * lmin / c
    }

    fn ctx(&self) -> Context<'_> {
        Context {
            material: &self.material,
            zeta: &self.zeta,
            weight: &self.weight,
            hourglass: self.hourglass,
        }
    }

    /// Element forces of the current configuration and stress state, into `forces`, of
    /// the elements `mine` (all of them unless the part is split among ranks). With
    /// `all == false`, rigid elements (every node fully fixed) are skipped: their forces
    /// act on fixed nodes only.
    fn element_forces(&mut self, all: bool, mine: Range<usize>) {
        let ne = self.elements.len();
        let nip = self.zeta.len();
        let mut forces = std::mem::take(&mut self.forces);
        forces.resize(ne, [[0.0; 6]; 4]);
        {
            let ctx = self.ctx();
            let x = &self.x;
            let fixed = &self.fixed;
            let points = &self.points[mine.start * nip..mine.end * nip];
            forces[mine.clone()]
                .par_iter_mut()
                .zip(self.elements[mine].par_iter())
                .zip(points.par_chunks(nip))
                .for_each(|((f, el), ips)| {
                    if !all && rigid(fixed, el) {
                        *f = [[0.0; 6]; 4];
                    } else {
                        let xs = el.nodes.map(|n| x[n as usize]);
                        *f = element::internal_force(&ctx, el, ips, &xs);
                    }
                });
        }
        self.forces = forces;
    }

    /// Internal nodal forces and moments [fx fy fz mx my mz] of the current configuration
    /// (global frame), gathered per node, every element included.
    pub fn internal_forces(&mut self) -> Vec<[f64; 6]> {
        self.element_forces(true, 0..self.elements.len());
        (0..self.x.len()).map(|a| self.gather(a)).collect()
    }

    /// The internal force and moment [fx fy fz mx my mz] on node `a` that the last step
    /// applied (from the configuration at its start).
    pub fn nodal_force(&self, a: usize) -> [f64; 6] {
        match self.node_force.get(a) {
            Some(f) => *f,
            None => self.gather(a),
        }
    }

    #[inline]
    fn gather(&self, a: usize) -> [f64; 6] {
        gather(&self.forces, &self.adj_start, &self.adj, a)
    }

    /// Advances one central-difference step of size `dt`. `f_ext[a]` is the external force on
    /// node a during the step (translations only; empty = none): its impulse `f_ext dt`
    /// enters the velocity update at the start of the step, so momentum changes by exactly
    /// the sum of the external impulses. Internal forces from the current configuration;
    /// velocities (mass damping semi-implicit, unconditionally stable; constraints); then
    /// positions; then the stress update on the midpoint configuration with the new
    /// velocities.
    ///
    /// The step size may change from step to step: the velocities are those of the middle of
    /// the last step, so the internal forces (and the damping) act on them over
    /// (last dt + dt) / 2, from the middle of the last step to the middle of this one (just
    /// dt on the first step, where the given velocities stand for the middle of a step of
    /// the same size). Updating them over dt alone would shift the velocities in time by
    /// (dt - last dt) / 2 at every change, a first-order error. Even so, the step size must
    /// not jump about from one step to the next: the highest modes, close to the stability
    /// limit, then gain energy without bound (see [`crate::sim::even_step`]).
    ///
    /// Allocates nothing once the scratch buffers have their size.
    pub fn step(&mut self, dt: f64, f_ext: &[Vec3]) {
        self.step_on(dt, f_ext, None);
    }

    /// [`ShellPart::step`] with the elements split among the ranks of `share`, if given:
    /// each rank computes the forces and the stresses of its own elements
    /// ([`element_range`]), every rank forms every node's force from what each rank sends of
    /// its share (`share_node_forces`) and updates every node alike (the state of other
    /// ranks' elements goes stale until [`ShellPart::gather_elements`]).
    pub fn step_on(&mut self, dt: f64, f_ext: &[Vec3], share: Option<&dyn Comm>) {
        let nn = self.x.len();
        assert!(
            f_ext.is_empty() || f_ext.len() == nn,
            "shell step: f_ext has {} entries for {nn} nodes",
            f_ext.len()
        );
        let ne = self.elements.len();
        let mine = share.map_or(0..ne, |c| element_range(ne, c.rank(), c.size()));
        self.element_forces(false, mine.clone());
        match share {
            Some(comm) => self.share_node_forces(comm),
            None => self.sum_node_forces(),
        }
        let hv = match self.last_dt {
            Some(d) => 0.5 * (d + dt),
            None => dt,
        };
        let c = 0.5 * self.damping * hv;
        let (d1, d2) = ((1.0 - c) / (1.0 + c), 1.0 / (1.0 + c));
        let damping = self.damping;
        let frame = self.frame_velocity;
        self.x_mid.resize(nn, [0.0; 3]);
        self.node_work.resize(nn, [0.0; 2]);
        self.work_disp.resize(nn, [0.0; 3]);
        // Node update: velocities, positions, midpoint; per-node energy terms summed serially
        // after (deterministic).
        {
            let node_force = &self.node_force;
            let (mass, inertia, fixed) = (&self.mass, &self.inertia, &self.fixed);
            self.v
                .par_iter_mut()
                .zip(self.omega.par_iter_mut())
                .zip(self.x.par_iter_mut())
                .zip(self.x_mid.par_iter_mut())
                .zip(self.node_work.par_iter_mut())
                .zip(self.work_disp.par_iter_mut())
                .enumerate()
                .for_each(|(a, (((((vn, wn), x), xm), work), wd))| {
                    let f = node_force[a];
                    let fe = if f_ext.is_empty() { [0.0; 3] } else { f_ext[a] };
                    let (m, j) = (mass[a], inertia[a]);
                    let fx = fixed[a];
                    let mut ed = 0.0;
                    let mut ew = 0.0;
                    for i in 0..3 {
                        if !fx[i] {
                            let v0 = vn[i];
                            let u = frame[i];
                            vn[i] = u + d1 * (v0 - u) + d2 * (dt * fe[i] - hv * f[i]) / m;
                            let va = 0.5 * (v0 + vn[i]);
                            // the work of the damping force -c m (v - u) on the node
                            ed += damping * m * (va - u) * va * hv;
                            wd[i] = va * dt;
                        } else {
                            wd[i] = vn[i] * dt;
                        }
                        ew += fe[i] * wd[i];
                        if !fx[3 + i] {
                            let w0 = wn[i];
                            wn[i] = d1 * w0 - d2 * hv * f[3 + i] / j;
                            let wa = 0.5 * (w0 + wn[i]);
                            ed += damping * j * wa * wa * hv;
                        }
                    }
                    let x0 = *x;
                    let x1 = add(x0, scale(*vn, dt));
                    *xm = scale(add(x0, x1), 0.5);
                    *x = x1;
                    *work = [ed, ew];
                });
        }
        for w in &self.node_work {
            self.damping_energy += w[0];
            self.external_work += w[1];
        }
        if dt > 0.0 {
            let nip = self.zeta.len();
            let ctx = Context {
                material: &self.material,
                zeta: &self.zeta,
                weight: &self.weight,
                hourglass: self.hourglass,
            };
            let (v, w) = (&self.v, &self.omega);
            let xm = &self.x_mid;
            let fixed = &self.fixed;
            self.elements[mine.clone()]
                .par_iter_mut()
                .zip(self.points[mine.start * nip..mine.end * nip].par_chunks_mut(nip))
                .for_each(|(el, ips)| {
                    let vs = el.nodes.map(|n| v[n as usize]);
                    let ws = el.nodes.map(|n| w[n as usize]);
                    // A rigid element deforms only under a prescribed motion.
                    if rigid(fixed, el) && vs.iter().chain(&ws).all(|u| *u == [0.0; 3]) {
                        return;
                    }
                    let xs = el.nodes.map(|n| xm[n as usize]);
                    element::update_stress(&ctx, el, ips, &xs, &vs, &ws, dt);
                });
        }
        self.last_dt = Some(dt);
        self.time += dt;
        self.steps += 1;
    }

    /// Each node's internal force and moment from its elements' of this step.
    fn sum_node_forces(&mut self) {
        let (forces, adj_start, adj) = (&self.forces, &self.adj_start, &self.adj);
        self.node_force.resize(self.x.len(), [0.0; 6]);
        self.node_force
            .par_iter_mut()
            .enumerate()
            .for_each(|(a, f)| *f = gather(forces, adj_start, adj, a));
    }

    /// [`ShellPart::sum_node_forces`] with the elements split among the ranks of `comm`:
    /// each rank sums the nodes whose elements are all its own and sends the sums, and the
    /// forces of its elements next to another rank's, from which every rank sums the nodes
    /// they share in the same order as one process.
    fn share_node_forces(&mut self, comm: &dyn Comm) {
        let (me, size) = (comm.rank(), comm.size());
        if self.shares.as_ref().is_none_or(|s| s.ranks != size) {
            self.shares = Some(ForceShares::new(
                &self.adj_start,
                &self.adj,
                &self.elements,
                size,
            ));
        }
        let shares = self.shares.take().expect("made above");
        self.node_force.resize(self.x.len(), [0.0; 6]);
        let (forces, adj_start, adj) = (&self.forces, &self.adj_start, &self.adj);
        let sums: Vec<[f64; 6]> = shares.own_nodes[me]
            .iter()
            .map(|&a| gather(forces, adj_start, adj, a as usize))
            .collect();
        let edge: Vec<[[f64; 6]; 4]> = shares.edge_elements[me]
            .iter()
            .map(|&e| forces[e as usize])
            .collect();
        type Share = (Vec<[f64; 6]>, Vec<[[f64; 6]; 4]>);
        let all: Vec<Share> = gather_all(comm, &(sums, edge));
        for (k, (sums, edge)) in all.into_iter().enumerate() {
            for (&a, f) in shares.own_nodes[k].iter().zip(sums) {
                self.node_force[a as usize] = f;
            }
            for (&e, f) in shares.edge_elements[k].iter().zip(edge) {
                self.forces[e as usize] = f;
            }
        }
        for &a in &shares.shared_nodes {
            self.node_force[a as usize] =
                gather(&self.forces, &self.adj_start, &self.adj, a as usize);
        }
        self.shares = Some(shares);
    }

    /// Under a split among the ranks of `comm`, every rank's element states and thickness
    /// points on every rank: what the energies, the fields and a checkpoint read.
    /// Collective.
    pub fn gather_elements(&mut self, comm: &dyn Comm) {
        let (ne, nip) = (self.elements.len(), self.zeta.len());
        let size = comm.size();
        let mine = element_range(ne, comm.rank(), size);
        let share = (
            self.elements[mine.clone()].to_vec(),
            self.points[mine.start * nip..mine.end * nip].to_vec(),
        );
        let all: Vec<(Vec<ElementState>, Vec<PointState>)> = gather_all(comm, &share);
        for (k, (elements, points)) in all.into_iter().enumerate() {
            let theirs = element_range(ne, k, size);
            self.points[theirs.start * nip..theirs.end * nip].copy_from_slice(&points);
            self.elements[theirs].clone_from_slice(&elements);
        }
    }

    /// Work over the last step of nodal forces `f` (a part of that step's `f_ext`), measured
    /// like the part's external work: f . v_mean dt per free degree of freedom, with v_mean
    /// the mean of the velocities before and after the step (the kinetic energy changes by
    /// exactly that for the impulse f dt), and f . dx per fixed one. The kinetic energy is
    /// taken at the half step; with this measure kinetic energy minus work carries no offset
    /// of the order of 1/(steps under load), and it is exact for a rigid body (f . dx, with
    /// the velocity after the step, is not: -1.2 % after an 81-step pulse). Summed in node
    /// order.
    pub fn work_of(&self, f: &[Vec3]) -> f64 {
        assert_eq!(f.len(), self.work_disp.len(), "work_of: force array length");
        let mut w = 0.0;
        for (fa, d) in f.iter().zip(&self.work_disp) {
            w += fa[0] * d[0] + fa[1] * d[1] + fa[2] * d[2];
        }
        w
    }

    /// Adds to `f` the nodal forces of a uniform pressure `p` on every deformable element, on
    /// the current configuration, along +n (right-hand rule of the node order): A/4 per node,
    /// with A n = (x3 - x1) x (x4 - x2) / 2.
    pub fn add_pressure(&self, p: f64, f: &mut [Vec3]) {
        assert_eq!(f.len(), self.x.len(), "add_pressure: force array length");
        for el in &self.elements {
            if rigid(&self.fixed, el) {
                continue;
            }
            let [a, b, c, d] = el.nodes.map(|n| self.x[n as usize]);
            let an = element_area_normal(a, b, c, d);
            let fq = scale(an, 0.25 * p);
            for &n in &el.nodes {
                f[n as usize] = add(f[n as usize], fq);
            }
        }
    }

    pub fn energies(&self) -> ShellEnergies {
        let mut e = ShellEnergies {
            damping: self.damping_energy,
            external_work: self.external_work,
            ..Default::default()
        };
        for a in 0..self.x.len() {
            e.kinetic += 0.5 * self.mass[a] * dot(self.v[a], self.v[a])
                + 0.5 * self.inertia[a] * dot(self.omega[a], self.omega[a]);
        }
        for el in &self.elements {
            e.internal += el.internal_energy;
            e.plastic_work += el.plastic_work;
            e.hourglass += el.hourglass_energy;
        }
        e
    }
}

/// Sum of the element forces on node `a`, in the fixed (element) order of the adjacency.
#[inline]
fn gather(forces: &[[[f64; 6]; 4]], adj_start: &[u32], adj: &[(u32, u8)], a: usize) -> [f64; 6] {
    let mut s = [0.0; 6];
    for &(e, c) in &adj[adj_start[a] as usize..adj_start[a + 1] as usize] {
        let f = &forces[e as usize][c as usize];
        for i in 0..6 {
            s[i] += f[i];
        }
    }
    s
}

fn rigid(fixed: &[[bool; 6]], el: &ElementState) -> bool {
    el.nodes
        .iter()
        .all(|&n| fixed[n as usize].iter().all(|f| *f))
}

fn element_area_normal(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Vec3 {
    let (u, w) = (sub(c, a), sub(d, b));
    scale(
        [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ],
        0.5,
    )
}

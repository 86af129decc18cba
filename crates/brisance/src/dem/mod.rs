//! DEM soil: rigid spheres with Cundall-Strack contacts, as LS-DYNA's discrete element
//! spheres (docs/physics.md section 12; docs/dem-model.md for the model as implemented and
//! the tests that check it).
//!
//! - `contact.rs`: the one contact law, slot by slot (normal, damping, tangential, rolling,
//!   cohesion), for spheres and walls alike;
//! - `keywords.rs`: the law read from and written as LS-DYNA's keywords (NORMK, FRICS, ...);
//! - `walls.rs`: planes, boxes and triangle meshes, and their sphere-contact geometry;
//! - `cells.rs`: the cell grid and counting sort of the neighbour search;
//! - `neighbours.rs`: the Verlet list of sphere pairs (contact distance plus the spheres'
//!   skins) the contact pass takes them from;
//! - `history.rs`: the tangential springs, per sphere, keyed by the partner's id;
//! - `step.rs`: the velocity-Verlet step;
//! - `pass.rs`: the contact pass of each step (contacts found, matched to their springs,
//!   evaluated and booked);
//! - `presets.rs`: dry and saturated sand.
//!
//! Determinism: a sphere pair is evaluated once, by the sphere of smaller id, the partner
//! getting exactly the negative of its own evaluation; each sphere sums its contacts in the
//! order of the partners' keys, the mesh reactions are summed in (wall, triangle, sphere
//! id) order, totals in fixed point. Results are therefore bitwise the same for any thread
//! count and any order of the spheres in memory.

pub mod cells;
pub mod contact;
pub mod history;
pub mod keywords;
pub mod neighbours;
pub mod pair;
mod pass;
pub mod presets;
pub mod ranks;
mod step;
pub mod walls;

/// Packing fraction `brisance pack` makes its sphere count for: random close packing, the
/// densest a poured pile reaches, so that the pile always stands above the sand surface
/// and the cut leaves the surface full. A count made for 0.60 left the surface of the
/// paper's box of 5.5 mm spheres 10 mm low over the charge and up to 35 mm low in a corner,
/// where the pile packed at 0.61-0.62.
pub const FILL_PACKING_FRACTION: f64 = 0.64;

pub use contact::{
    Body, Cohesion, ContactModel, Damping, LinearStiffness, Normal, Rolling, Tangential,
    TangentialStiffness,
};
pub use history::{Entry, History};
pub use presets::{preset, sand_dry, sand_wet, SoilPreset};
pub use walls::{BoxWall, Plane, TriangleMesh, Wall, WallShape};

use crate::fixed::Fixed;
use crate::geometry::{dot, norm, Vec3};
use crate::parallel::{Comm, Serial};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The stable step of linear contacts is this times `sqrt(m*_min / k_max)` (docs/physics.md
/// section 11.2: `C_d = 0.2`, a tenth of the critical step `2 sqrt(m/k)` of one spring).
pub const LINEAR_STEP_FACTOR: f64 = 0.2;
/// The stable step of Hertz contacts is at most this fraction of the Rayleigh time...
pub const RAYLEIGH_STEP_FACTOR: f64 = 0.2;
/// ...and at most the Hertz contact time at the fastest approach over this many steps.
pub const HERTZ_STEPS_PER_CONTACT: f64 = 20.0;
/// Fewest steps between two sorts of the spheres into cell order, which happen when the
/// Verlet list is rebuilt (results do not depend on it).
pub const SORT_INTERVAL: u64 = 20;

/// The grain material of a part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SphereMaterial {
    /// kg/m^3 (sets the mass of the spheres added).
    pub density: f64,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
}

impl SphereMaterial {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.density > 0.0 && self.density.is_finite()) {
            return Err(format!("dem: density must be > 0, got {}", self.density));
        }
        if !(self.youngs_modulus > 0.0 && self.youngs_modulus.is_finite()) {
            return Err(format!(
                "dem: youngs_modulus must be > 0, got {}",
                self.youngs_modulus
            ));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(format!(
                "dem: poisson_ratio must be in (-1, 0.5), got {}",
                self.poisson_ratio
            ));
        }
        Ok(())
    }

    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// A sphere's share of the energy account, J: what its contacts store now (half of each
/// sphere pair, all of a wall contact) and what they have dissipated, received or given
/// since the start.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    pub stored: f64,
    pub damping: f64,
    pub friction: f64,
    pub rolling: f64,
    pub cohesion: f64,
    pub stiffness_change: f64,
    /// Work of the spheres on moving walls.
    pub surface_work: f64,
    /// Work of the external impulses on the sphere.
    pub external_work: f64,
    /// Sum of the jumps of the sphere's Verlet term where the step
    /// changed (see [`DemEnergies::verlet`]).
    pub verlet_shift: f64,
}

/// The extremes over the spheres that the stable step depends on (`DemPart::stable_dt`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepBounds {
    pub m_min: f64,
    pub r_min: f64,
    pub r_max: f64,
    /// Largest `|v| + |J|/M`.
    pub speed: f64,
}

impl StepBounds {
    /// The extremes of both.
    pub fn join(&self, o: &StepBounds) -> StepBounds {
        StepBounds {
            m_min: self.m_min.min(o.m_min),
            r_min: self.r_min.min(o.r_min),
            r_max: self.r_max.max(o.r_max),
            speed: self.speed.max(o.speed),
        }
    }
}

/// Energy account of a part, J.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct DemEnergies {
    pub translational: f64,
    pub rotational: f64,
    /// Stored in the normal and tangential springs of the touching contacts.
    pub spring: f64,
    /// `-sum M g . x`.
    pub gravity_potential: f64,
    /// Dissipated by the normal and tangential dashpots (and the energy left in a contact's
    /// springs when it opens).
    pub damping: f64,
    /// Dissipated by Coulomb slip.
    pub friction: f64,
    /// Dissipated by rolling resistance.
    pub rolling: f64,
    /// Given to liquid bridges.
    pub cohesion: f64,
    /// Added to the tangential springs by changes of their stiffness (Mindlin), not work.
    pub stiffness_change: f64,
    /// Work of the spheres on moving walls.
    pub surface_work: f64,
    /// Work of the external impulses on the spheres.
    pub external_work: f64,
    /// What the pending impulses will add as kicks at the next advance, `sum J.v + |J|^2 /
    /// 2M`: given by the gas, not yet the part's (not in `balance`).
    pub pending_kick: f64,
    /// What the velocity-Verlet kicks give the kinetic energy beyond the trapezoidal work of
    /// the forces: `sum h^2 |F|^2 / 8M + h^2 |T|^2 / 8I` over the spheres (`F`, `T` the total
    /// force, gravity included, and torque of the last half-kick, `h` the last step), less
    /// the jumps of that sum where the step changed. It telescopes:
    /// of order `(w h)^2` of the kinetic energy of colliding spheres, zero at rest.
    pub verlet: f64,
}

impl DemEnergies {
    /// Everything the part holds or has given away, less what it was given: constant (the
    /// initial value) when the energy balance holds.
    pub fn balance(&self) -> f64 {
        self.translational
            + self.rotational
            + self.spring
            + self.gravity_potential
            + self.damping
            + self.friction
            + self.rolling
            + self.cohesion
            + self.surface_work
            - self.stiffness_change
            - self.external_work
            - self.verlet
    }

    /// The account from its exact sums (`DemPart::energy_sums`, or their total over ranks).
    pub fn from_sums(s: &[Fixed; 13]) -> DemEnergies {
        let e = s.map(Fixed::to_f64);
        DemEnergies {
            translational: e[0],
            rotational: e[1],
            gravity_potential: e[2],
            verlet: e[3],
            spring: e[4],
            damping: e[5],
            friction: e[6],
            rolling: e[7],
            cohesion: e[8],
            stiffness_change: e[9],
            surface_work: e[10],
            external_work: e[11],
            pending_kick: e[12],
        }
    }

    /// Damping, friction, rolling and cohesion together.
    pub fn dissipated(&self) -> f64 {
        self.damping + self.friction + self.rolling + self.cohesion
    }
}

/// A part of DEM spheres: its whole state (serializable, for checkpoints) and its scratch.
/// Per-sphere columns are in the same (cell) order; `id` names a sphere for good.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemPart {
    pub id: Vec<u64>,
    pub x: Vec<Vec3>,
    /// Velocity at the current time (between steps).
    pub v: Vec<Vec3>,
    /// Angular velocity (stays zero with 3 DOF).
    pub omega: Vec<Vec3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// `2/5 M R^2`.
    pub inertia: Vec<f64>,
    /// Contact force and torque at the current state (the next step's first half-kick).
    pub force: Vec<Vec3>,
    pub torque: Vec<Vec3>,
    /// External impulse on each sphere, N s, given as a kick at the start of the next
    /// `advance` (see [`DemPart::add_impulse`]).
    pub impulse: Vec<Vec3>,
    /// Touching contacts of each sphere, sorted by key.
    pub history: History,
    pub tally: Vec<Tally>,
    pub gravity: Vec3,
    pub material: SphereMaterial,
    /// The sphere-sphere contact law.
    pub contact: ContactModel,
    pub walls: Vec<Wall>,
    pub time: f64,
    pub steps: u64,
    /// Length of the last step (0 before the first).
    pub last_step: f64,
    /// Sum over steps of the sphere count.
    pub sphere_steps: u64,
    pub next_id: u64,
    /// Whether `force` and `torque` belong to the current state.
    forces_current: bool,
    #[serde(skip)]
    work: step::Work,
}

impl DemPart {
    pub fn new(
        material: SphereMaterial,
        contact: ContactModel,
        gravity: Vec3,
    ) -> Result<DemPart, String> {
        material.validate()?;
        if contact.stiffness_scale.is_nan() || contact.stiffness_scale <= 0.0 {
            return Err("dem: the sphere contact's stiffness scale must be > 0".into());
        }
        Ok(DemPart {
            id: vec![],
            x: vec![],
            v: vec![],
            omega: vec![],
            radius: vec![],
            mass: vec![],
            inertia: vec![],
            force: vec![],
            torque: vec![],
            impulse: vec![],
            history: History::default(),
            tally: vec![],
            gravity,
            material,
            contact,
            walls: vec![],
            time: 0.0,
            steps: 0,
            last_step: 0.0,
            sphere_steps: 0,
            next_id: 0,
            forces_current: false,
            work: Default::default(),
        })
    }

    /// The spheres of the part (under ranks, this rank's own: the columns hold the ghost
    /// copies of other ranks' spheres after them, `ranks.rs`).
    pub fn len(&self) -> usize {
        self.x.len() - self.ghosts()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the part is this rank's share of a soil split among ranks (`ranks.rs`).
    pub fn is_split(&self) -> bool {
        self.work.split.is_some()
    }

    /// Ghost copies stored after the own spheres (none outside a run split among ranks).
    pub fn ghosts(&self) -> usize {
        self.work.split.as_ref().map_or(0, |s| s.ghosts)
    }

    /// Whether the spheres turn: LS-DYNA's FRICS = 0 gives 3 DOF.
    pub fn rotations(&self) -> bool {
        self.contact.rotations()
    }

    /// Add a sphere of the part's density; returns its id.
    pub fn add_sphere(&mut self, x: Vec3, v: Vec3, radius: f64) -> u64 {
        assert!(radius > 0.0 && radius.is_finite(), "dem: radius {radius}");
        assert!(
            self.work.split.is_none(),
            "spheres are added before a split"
        );
        let mass = self.material.density * 4.0 / 3.0 * PI * radius.powi(3);
        let id = self.next_id;
        self.next_id += 1;
        self.id.push(id);
        self.x.push(x);
        self.v.push(v);
        self.omega.push([0.0; 3]);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(0.4 * mass * radius * radius);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.impulse.push([0.0; 3]);
        self.history.push(&[], &[]);
        self.tally.push(Tally::default());
        self.forces_current = false;
        id
    }

    /// Add a wall; returns its index (the `wall` of its contacts' keys).
    pub fn add_wall(&mut self, wall: Wall) -> Result<u32, String> {
        if let WallShape::Mesh(m) = &wall.shape {
            m.validate()?;
        }
        if wall.contact.stiffness_scale.is_nan() || wall.contact.stiffness_scale <= 0.0 {
            return Err(format!(
                "dem wall {}: stiffness scale must be > 0",
                wall.name
            ));
        }
        self.walls.push(wall);
        self.forces_current = false;
        Ok(self.walls.len() as u32 - 1)
    }

    /// The mesh of wall `w`, if it is one (the coupling sets its nodes' positions and
    /// velocities before an `advance` and reads the impulses after).
    pub fn mesh_mut(&mut self, w: usize) -> Option<&mut TriangleMesh> {
        match &mut self.walls.get_mut(w)?.shape {
            WallShape::Mesh(m) => Some(m),
            _ => None,
        }
    }

    /// Index of the sphere with id `id` (a linear search).
    pub fn index_of(&self, id: u64) -> Option<usize> {
        self.id.iter().position(|&i| i == id)
    }

    /// Give sphere `i` the impulse `j`, N s, as a kick at the start of the next `advance`.
    pub fn add_impulse(&mut self, i: usize, j: Vec3) {
        let p = &mut self.impulse[i];
        for k in 0..3 {
            p[k] += j[k];
        }
    }

    /// Recompute the contact forces of the current state (after positions or velocities
    /// were changed from outside the part). Springs are kept.
    pub fn refresh_forces(&mut self) {
        self.forces_current = false;
        self.ensure_forces(&Serial::default());
    }

    /// The largest step the contacts allow (O(n), in parallel). Linear contacts:
    /// `LINEAR_STEP_FACTOR sqrt(m*_min / k_max)` with `m*_min` the smallest sphere-pair
    /// reduced mass and `k_max` the largest normal stiffness (or `7/2` of the tangential one,
    /// which rotation makes as fast), over spheres and walls. Hertz contacts: the smaller of
    /// `RAYLEIGH_STEP_FACTOR` Rayleigh times of the smallest sphere and the Hertz contact
    /// time of the fastest possible approach (twice the fastest sphere, its pending impulse
    /// included, plus the fastest wall) over `HERTZ_STEPS_PER_CONTACT`.
    ///
    /// Under ranks, from every rank's extremes at the last reduction (`ranks::stable_dt_on`,
    /// which each advance of a coupled run makes).
    pub fn stable_dt(&self) -> f64 {
        match &self.work.split {
            Some(s) => self.stable_dt_of(&s.bounds),
            None => self.stable_dt_of(&self.step_bounds()),
        }
    }

    /// What the stable step depends on, over this part's spheres: the smallest mass and
    /// radius, the largest radius (exact, so the same for any order of the spheres) and the
    /// fastest approach bound (`speed_bound`).
    pub(crate) fn step_bounds(&self) -> StepBounds {
        let (m_min, r_min, r_max) = (0..self.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| (self.mass[i], self.radius[i], self.radius[i]))
            .reduce(
                || (f64::INFINITY, f64::INFINITY, 0.0),
                |a, b| (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2)),
            );
        StepBounds {
            m_min,
            r_min,
            r_max,
            speed: self.speed_bound(),
        }
    }

    /// The stable step for the extremes `b` (of this part, or of every rank's share).
    pub(crate) fn stable_dt_of(&self, b: &StepBounds) -> f64 {
        if b.m_min == f64::INFINITY {
            return f64::INFINITY;
        }
        let vmax = b.speed * 2.0 + self.wall_speed();
        let mut dt = f64::INFINITY;
        let mut models: Vec<(&ContactModel, f64, f64)> = vec![(
            &self.contact,
            self.material.youngs_modulus,
            self.material.poisson_ratio,
        )];
        for w in &self.walls {
            models.push((&w.contact, w.youngs_modulus, w.poisson_ratio));
        }
        let m = &self.material;
        let k_bulk = m.youngs_modulus / (3.0 * (1.0 - 2.0 * m.poisson_ratio));
        let e_grain = m.youngs_modulus / (1.0 - m.poisson_ratio * m.poisson_ratio);
        let (m_min, r_min, r_max) = (b.m_min, b.r_min, b.r_max);
        for (k, &(c, e_w, nu_w)) in models.iter().enumerate() {
            let wall = k > 0;
            let tangential = match c.tangential {
                Tangential::History {
                    stiffness: TangentialStiffness::Ratio(r),
                    ..
                } => 3.5 * r,
                Tangential::History { .. } => 3.5 * 0.9,
                Tangential::None => 0.0,
            };
            let kf = 1.0f64.max(tangential);
            match c.normal {
                Normal::Linear(s) => {
                    let kn = c.stiffness_scale
                        * match s {
                            LinearStiffness::Bulk { normk } => {
                                normk * k_bulk * if wall { r_max } else { 0.5 * r_max }
                            }
                            LinearStiffness::Direct { stiffness } => stiffness,
                        };
                    dt = dt.min(LINEAR_STEP_FACTOR * (0.5 * m_min / (kn * kf)).sqrt());
                }
                Normal::Hertz => {
                    // Rayleigh time of the smallest sphere at its own density
                    let rho = m_min / (4.0 / 3.0 * PI * r_min.powi(3));
                    let g = m.shear_modulus();
                    let nu = m.poisson_ratio;
                    let tr = PI * r_min * (rho / g).sqrt() / (0.1631 * nu + 0.8766);
                    dt = dt.min(RAYLEIGH_STEP_FACTOR * tr);
                    if vmax > 0.0 {
                        let (rs, es) = if wall {
                            let ew = e_w / (1.0 - nu_w * nu_w);
                            (r_min, contact::series(e_grain, ew))
                        } else {
                            (0.5 * r_min, 0.5 * e_grain)
                        };
                        let es = es * c.stiffness_scale;
                        let ms = 0.5 * m_min;
                        let tc = 2.868 * (ms * ms / (rs * es * es * vmax)).powf(0.2);
                        dt = dt.min(tc / HERTZ_STEPS_PER_CONTACT);
                    }
                }
            }
        }
        dt
    }

    /// Largest `|v| + |J|/M` over the spheres: the same for any order of the spheres and
    /// any split of the reduction (a maximum is exact; `f64::max` passes over a NaN wherever
    /// it comes, and `part::soil::check_finite` stops a run on a sphere that is not finite).
    fn speed_bound(&self) -> f64 {
        (0..self.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| norm(self.v[i]) + norm(self.impulse[i]) / self.mass[i])
            .reduce(|| 0.0, f64::max)
    }

    fn wall_speed(&self) -> f64 {
        self.walls
            .iter()
            .map(|w| match &w.shape {
                WallShape::Plane(p) => norm(p.velocity),
                WallShape::Box(_) => 0.0,
                WallShape::Mesh(m) => m.v.iter().map(|v| norm(*v)).fold(0.0, f64::max),
            })
            .fold(0.0, f64::max)
    }

    /// Advance by `dt` in equal sub-steps no longer than `max_sub`, the pending impulses
    /// given at once at the start (a kick: the gas rebounds against the velocity the kick
    /// meets, the one at the end of the previous advance, so that the kinetic energy the
    /// kick adds is what the gas gave; docs/soil-coupling.md section 4); walls move with
    /// their velocities. Returns the number of sub-steps.
    pub fn advance(&mut self, dt: f64, max_sub: f64) -> u64 {
        self.advance_on(dt, max_sub, &Serial::default())
    }

    /// [`DemPart::advance`] of a part split among the ranks of `comm` (collective; each
    /// rank with the same `dt` and `max_sub`), or of a whole part.
    pub fn advance_on(&mut self, dt: f64, max_sub: f64, comm: &dyn Comm) -> u64 {
        // a rounding error above max_sub must not split the step in two (as ShellBody::advance)
        let n_sub = (dt / max_sub * (1.0 - 1e-9)).ceil().max(1.0) as u64;
        let h = dt / n_sub as f64;
        self.give_impulses();
        for _ in 0..n_sub {
            self.step_on(h, comm);
        }
        n_sub
    }

    /// Give the pending impulses as velocity kicks, booking `J.v + |J|^2 / 2M` as external
    /// work. The forces are untouched, so the Verlet term does not jump.
    fn give_impulses(&mut self) {
        for i in 0..self.len() {
            let j = self.impulse[i];
            if j == [0.0; 3] {
                continue;
            }
            let m = self.mass[i];
            let v = &mut self.v[i];
            self.tally[i].external_work += dot(j, *v) + 0.5 * dot(j, j) / m;
            for k in 0..3 {
                v[k] += j[k] / m;
            }
            self.impulse[i] = [0.0; 3];
        }
    }

    /// One step of length `h` (no external force).
    pub fn step(&mut self, h: f64) {
        self.step_on(h, &Serial::default());
    }

    fn step_on(&mut self, h: f64, comm: &dyn Comm) {
        if !self.is_empty() || self.work.split.is_some() {
            self.ensure_forces(comm);
            if h != self.last_step {
                self.shift_verlet(self.last_step, h);
            }
        }
        self.substep(h, comm);
    }

    /// Note where every sphere is now (the start of a gas step, which the gas sees the
    /// spheres move from): [`DemPart::marked`] until the next mark, whatever the sorts and
    /// the ranks do with the spheres meanwhile.
    pub fn mark_positions(&mut self) {
        let n = self.len();
        self.work.mark.clear();
        self.work.mark.extend_from_slice(&self.x[..n]);
    }

    /// Where sphere `i` was at the last [`DemPart::mark_positions`].
    pub fn marked(&self, i: usize) -> Vec3 {
        self.work.mark[i]
    }

    /// Energy account, summed in fixed point (`crate::fixed`): the same bits for any order
    /// of the spheres in memory, and partial sums of any subsets add up to it exactly.
    pub fn energies(&self) -> DemEnergies {
        DemEnergies::from_sums(&self.energy_sums())
    }

    /// The terms of [`DemPart::energies`] as exact sums over this part's spheres.
    pub(crate) fn energy_sums(&self) -> [Fixed; 13] {
        let mut s = [Fixed::ZERO; 13];
        for i in 0..self.len() {
            let (v, w, m) = (self.v[i], self.omega[i], self.mass[i]);
            let t = &self.tally[i];
            let j = self.impulse[i];
            let terms = [
                0.5 * m * dot(v, v),
                0.5 * self.inertia[i] * dot(w, w),
                -(m * dot(self.gravity, self.x[i])),
                self.verlet_term(i, self.last_step) - t.verlet_shift,
                t.stored,
                t.damping,
                t.friction,
                t.rolling,
                t.cohesion,
                t.stiffness_change,
                t.surface_work,
                t.external_work,
                dot(j, v) + 0.5 * dot(j, j) / m,
            ];
            for (a, x) in s.iter_mut().zip(terms) {
                *a += x;
            }
        }
        s
    }

    /// `h^2 |a|^2 M / 8 + h^2 |alpha|^2 I / 8` of sphere `i`.
    fn verlet_term(&self, i: usize, h: f64) -> f64 {
        let (f, m) = (self.force[i], self.mass[i]);
        let mut ft = [0.0; 3];
        for (k, c) in ft.iter_mut().enumerate() {
            *c = f[k] + m * self.gravity[k];
        }
        let mut v = dot(ft, ft) / m;
        if self.rotations() {
            v += dot(self.torque[i], self.torque[i]) / self.inertia[i];
        }
        0.125 * h * h * v
    }

    /// Book the jump of the Verlet terms when the step changes from `h0` to `h1`.
    fn shift_verlet(&mut self, h0: f64, h1: f64) {
        for i in 0..self.len() {
            let a = self.verlet_term(i, h0);
            let b = self.verlet_term(i, h1);
            self.tally[i].verlet_shift += b - a;
        }
    }

    /// Builds of the Verlet list of sphere pairs since the part was made or loaded (a
    /// diagnostic: results do not depend on when the list is rebuilt).
    pub fn neighbour_builds(&self) -> u64 {
        self.work.verlet.builds
    }

    /// Number of touching contacts: sphere pairs (one entry each) and wall contacts.
    pub fn contact_count(&self) -> (usize, usize) {
        let mut pairs = 0;
        let mut walls = 0;
        for i in 0..self.len() {
            for e in self.history.sphere(i) {
                if history::surface_of(e.key).is_some() {
                    walls += 1;
                } else {
                    pairs += 1;
                }
            }
        }
        (pairs, walls)
    }

    /// Reorder the spheres: the sphere at new index `k` is the one at `order[k]`. Nothing
    /// the part computes depends on the order.
    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(
            order.len(),
            self.x.len(),
            "no ghosts while the spheres are reordered"
        );
        self.reorder(order);
    }

    /// Keep the spheres `order` names, in its order (the sphere at new index `k` is the one
    /// at `order[k]`); the others are dropped.
    fn reorder(&mut self, order: &[u32]) {
        let n_old = self.x.len();
        let w = &mut self.work;
        step::gather(&mut self.id, &mut w.spare_u, order);
        step::gather(&mut self.x, &mut w.spare_v, order);
        step::gather(&mut self.v, &mut w.spare_v, order);
        step::gather(&mut self.omega, &mut w.spare_v, order);
        step::gather(&mut self.force, &mut w.spare_v, order);
        step::gather(&mut self.torque, &mut w.spare_v, order);
        step::gather(&mut self.impulse, &mut w.spare_v, order);
        step::gather(&mut self.radius, &mut w.spare_f, order);
        step::gather(&mut self.mass, &mut w.spare_f, order);
        step::gather(&mut self.inertia, &mut w.spare_f, order);
        step::gather(&mut self.tally, &mut w.spare_t, order);
        // (the predicted velocities: a sort may come between the drift and the contact pass)
        if w.v_pred.len() == n_old {
            step::gather(&mut w.v_pred, &mut w.spare_v, order);
        }
        if w.w_pred.len() == n_old {
            step::gather(&mut w.w_pred, &mut w.spare_v, order);
        }
        if w.mark.len() == n_old {
            step::gather(&mut w.mark, &mut w.spare_v, order);
        }
        // the Verlet list names spheres by index
        w.verlet.valid = false;
        self.history.permuted(order, &mut w.spare_h);
        std::mem::swap(&mut self.history, &mut w.spare_h);
    }

    /// Sort the spheres into cell order (neighbours near in memory).
    pub fn sort_by_cell(&mut self) {
        let size = self.contact_distance();
        self.work.cells.build(&self.x, size);
        let order = std::mem::take(&mut self.work.cells.items);
        self.permute(&order);
        self.work.cells.items = order;
    }

    /// The largest centre distance at which two spheres interact, m: twice the largest
    /// radius plus the reach of a liquid bridge (the cell size of the search).
    pub fn contact_distance(&self) -> f64 {
        let (r_max, pairs, walls) = self.reaches();
        (2.0 * r_max + pairs.max(walls)).max(f64::MIN_POSITIVE)
    }

    /// A part of no spheres with this one's law, walls and clock.
    fn empty_like(&self) -> DemPart {
        let mut p = DemPart::new(self.material, self.contact, self.gravity)
            .expect("the law of a part already made");
        p.walls.clone_from(&self.walls);
        p.time = self.time;
        p.steps = self.steps;
        p.last_step = self.last_step;
        p.next_id = self.next_id;
        p.forces_current = self.forces_current;
        p
    }

    fn body_of_radius(&self, r: f64) -> Body {
        let mass = self.material.density * 4.0 / 3.0 * PI * r.powi(3);
        Body {
            radius: r,
            mass,
            inertia: 0.4 * mass * r * r,
            youngs_modulus: self.material.youngs_modulus,
            poisson_ratio: self.material.poisson_ratio,
        }
    }
}

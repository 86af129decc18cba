//! The soil part: each gas step, after the shells have advanced, the DEM advances over the
//! step in sub-steps of its own stable size, loaded by the gas impulses of the previous gas
//! step (a kick at the start, decision D26) and touching the shells' facets as they move
//! from where they were to where they now are; the reactions of the spheres on a shell's
//! nodes wait for the shell's next step, as the gas impulses do. The gas then drifts against
//! the spheres moving from where they were to where they are.

use crate::couple::{CellLists, SphereHit, SphereSet};
use crate::dem::{DemEnergies, DemPart};
use crate::fixed::Fixed3;
use crate::geometry::{add, scale, sub, Vec3};
use crate::grid::Grid;
use crate::parallel::Comm;
use crate::part::packing_file::PackingNotes;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

use super::ledger::{term, EnergyTerm, Role, COUPLED_LEDGER_TOLERANCE};
use super::Part;
use super::Structure;
use crate::model::Model;
use serde_json::{json, Map, Value};
use std::io::{self, Write};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemBody {
    pub part: DemPart,
    /// Per structure (the shell parts in order): the index of its mesh among the part's
    /// walls.
    pub structure_walls: Vec<u32>,
    /// Impulse the gas has given the spheres so far, N s.
    pub gas_impulse: Vec3,
    /// Sphere density after the scaling to the soil mass, kg/m^3.
    pub sphere_density: f64,
    /// Energy the spheres held at the start (gravity potential, motion, springs), J.
    pub initial_energy: f64,
    /// Held still since the end of the blast phase: no more steps, no load on the shells.
    pub frozen: bool,
    /// Added to each sphere's radius against the gas particles, m (`dem.gas_contact_margin`).
    pub gas_contact_margin: f64,
    /// FNV-1a (64 bits) of the packing file's bytes, which the summary reports so that a
    /// result names the sand it started from (0: no packing file, as while packing).
    pub packing_fnv1a: u64,
    /// The packing file the spheres were read from, as the case names it.
    pub packing: Option<String>,
    /// Sub-steps taken so far.
    pub substeps: u64,
    /// What the check of the packing against the case found (for the run's listing).
    #[serde(skip)]
    pub packing_notes: PackingNotes,
}

pub use crate::part::packing_file::{fnv1a, read_packing, write_packing, PACKING_HEADER};

impl DemBody {
    /// Take the energy the spheres hold now as their initial energy (for the ledger).
    pub fn set_initial_energy(&mut self) {
        self.part.refresh_forces();
        let e = self.part.energies();
        self.initial_energy = e.translational + e.rotational + e.spring + e.gravity_potential;
    }

    /// Advance over a gas step of length `dt`, the structures' surfaces (their meshes among
    /// the soil's walls, `structure_walls`) moving linearly from `x0` (their nodes at the
    /// start) to where the structures now are; the structures take the contact impulses.
    /// Collective under ranks (`comm` of a split soil).
    pub fn advance(
        &mut self,
        dt: f64,
        structures: &mut [&mut dyn Structure],
        x0: &[Vec<Vec3>],
        comm: &dyn Comm,
    ) -> Result<u64, String> {
        for (s, b) in structures.iter().enumerate() {
            let w = self.structure_walls[s] as usize;
            let m = self.part.mesh_mut(w).expect("a structure's wall is a mesh");
            let x0 = &x0[s];
            for (i, x1) in b.surface_nodes().iter().enumerate() {
                m.x[i] = x0[i];
                m.v[i] = scale(sub(*x1, x0[i]), 1.0 / dt);
            }
        }
        let ranked = self.part.is_split();
        self.part.mark_positions();
        let max_sub = if ranked {
            crate::dem::ranks::stable_dt_on(&mut self.part, comm)
        } else {
            self.part.stable_dt()
        };
        let n = self.part.advance_on(dt, max_sub, comm);
        self.substeps += n;
        let finite = check_finite(&self.part);
        if ranked {
            crate::dem::ranks::agree(comm, finite)?;
        } else {
            finite?;
        }
        for (s, b) in structures.iter_mut().enumerate() {
            let w = self.structure_walls[s] as usize;
            let m = self.part.mesh_mut(w).expect("a structure's wall is a mesh");
            b.take_soil_impulses(&m.impulse);
            m.impulse.iter_mut().for_each(|j| *j = [0.0; 3]);
            // the mesh ends where the structure is (not where its velocity took it, to
            // round-off)
            m.x.clone_from_slice(b.surface_nodes());
        }
        Ok(n)
    }

    /// The spheres as the gas sees them over the step of length `dt` of the last advance,
    /// which moved them from where they were marked to where they are; their contact radius
    /// against a gas particle is their radius and `gas_contact_margin`. Under ranks, this
    /// rank's spheres and then the other ranks' whose paths come within `reach` of its block
    /// (collective).
    pub fn sphere_set(&self, dt: f64, reach: f64, comm: &dyn Comm, out: &mut SphereSet) {
        let p = &self.part;
        out.x0.clear();
        out.vel.clear();
        out.v_end.clear();
        out.radius.clear();
        out.inv_mass.clear();
        out.id.clear();
        for i in 0..p.len() {
            let x0 = p.marked(i);
            out.id.push(p.id[i]);
            out.x0.push(x0);
            out.vel.push(scale(sub(p.x[i], x0), 1.0 / dt));
            out.v_end.push(p.v[i]);
            out.radius.push(p.radius[i] + self.gas_contact_margin);
            out.inv_mass.push(1.0 / p.mass[i]);
        }
        if p.is_split() {
            crate::dem::ranks::share_sphere_set(p, out, dt, reach, comm);
        }
    }

    /// Store the spheres in a random order (`seed`): for the tests that the results do
    /// not depend on the storage order.
    #[doc(hidden)]
    pub fn shuffle_storage(&mut self, seed: u64) {
        let order = crate::rng::permutation(self.part.len(), seed);
        self.part.permute(&order);
    }

    /// Give the spheres the impulses of a drift's hits. Each sphere sums its own as floats
    /// in the order of the hits, the particles' order, in which `couple::spheres::replay_hits`
    /// redoes them (so a rank must hand a sphere its hits in that order anyway); fixed point
    /// would change the spheres' motion in its last bits (decision D52). The total over all
    /// spheres, a diagnostic, is in fixed point.
    ///
    /// Under ranks every rank has every rank's hits: each gives its own spheres theirs, found
    /// by id, and sums the total of all.
    pub fn take_gas_impulses(&mut self, hits: &[SphereHit]) {
        let mut total = Fixed3::ZERO;
        if self.part.is_split() {
            let p = &self.part;
            let mut index = vec![u32::MAX; p.next_id as usize];
            for i in 0..p.len() {
                index[p.id[i] as usize] = i as u32;
            }
            for h in hits {
                let i = index[h.id as usize];
                if i != u32::MAX {
                    self.part.add_impulse(i as usize, h.impulse);
                }
                total += h.impulse;
            }
        } else {
            for h in hits {
                self.part.add_impulse(h.sphere as usize, h.impulse);
                total += h.impulse;
            }
        }
        self.gas_impulse = add(self.gas_impulse, total.to_vec3());
    }

    /// The part's terms of the energy ledger (see `Part::energy_terms`), summed over the
    /// ranks of a split soil (collective then).
    pub fn energy_terms_on(&self, comm: &dyn Comm, v: &mut Vec<EnergyTerm>) {
        let e = if self.part.is_split() {
            crate::dem::ranks::energies_on(&self.part, comm)
        } else {
            self.part.energies()
        };
        push_energy_terms(&e, v);
    }
}

impl Part for DemBody {
    fn name(&self) -> &str {
        "soil"
    }

    fn stage(&self) -> &'static str {
        "dem"
    }

    /// The DEM's stable step, infinite once the spheres are held still.
    fn max_substep(&self, _model: &Model) -> f64 {
        if self.frozen {
            f64::INFINITY
        } else {
            self.part.stable_dt()
        }
    }

    fn substeps(&self) -> u64 {
        self.substeps
    }

    fn energy_terms(&self, _model: &Model, v: &mut Vec<EnergyTerm>) {
        push_energy_terms(&self.part.energies(), v);
    }

    fn initial_energy(&self) -> f64 {
        self.initial_energy
    }

    fn ledger_tolerance(&self) -> f64 {
        COUPLED_LEDGER_TOLERANCE
    }

    /// The `dem` object, with the sand the run started from: its file and the file's
    /// fingerprint.
    fn summary(&self, _model: &Model, doc: &mut Map<String, Value>, stage: f64, _wall: f64) {
        let (pairs, walls) = self.part.contact_count();
        let rate = if stage > 0.0 {
            self.part.sphere_steps as f64 / stage
        } else {
            0.0
        };
        let dem = json!({
            "spheres": self.part.len(),
            "sphere_density_kg_m3": self.sphere_density,
            "substeps": self.substeps,
            "sphere_steps": self.part.sphere_steps,
            "sphere_steps_per_s": rate,
            "gas_impulse_Ns": self.gas_impulse,
            "contacts": pairs,
            "wall_contacts": walls,
            "neighbour_builds": self.part.neighbour_builds(),
            "packing": self.packing,
            "packing_fnv1a": format!("{:016x}", self.packing_fnv1a),
        });
        doc.insert("dem".into(), dem);
    }

    fn snapshot_name(&self) -> Option<&str> {
        Some("spheres")
    }

    fn write_snapshot(&self, _model: &Model, t: f64, w: &mut dyn Write) -> io::Result<()> {
        crate::vtk::write_spheres(w, &self.part, t)
    }

    /// The sand's load ends with the gas's: the spheres are held where they are and no
    /// longer touch the plate, which rings down alone.
    fn end_blast(&mut self, _model: &Model, _t_end: f64) -> f64 {
        self.frozen = true;
        0.0
    }
}

/// The soil's terms of the energy ledger from its account `e`, in column order.
fn push_energy_terms(e: &DemEnergies, v: &mut Vec<EnergyTerm>) {
    // the same exchange with the gas as the spheres book it, with the gas's impulses of
    // the last step still to be given as kicks: the difference from the gas's
    // `to_spheres_J` is the coupling error
    v.push(term("dem_external_work_J", e.external_work, Role::Detail));
    v.push(term("dem_pending_kick_J", e.pending_kick, Role::Stored));
    v.push(term("dem_translational_J", e.translational, Role::Stored));
    v.push(term("dem_rotational_J", e.rotational, Role::Stored));
    v.push(term("dem_spring_J", e.spring, Role::Stored));
    v.push(term(
        "dem_gravity_potential_J",
        e.gravity_potential,
        Role::Stored,
    ));
    v.push(term("dem_damping_J", e.damping, Role::Sink));
    v.push(term("dem_friction_J", e.friction, Role::Sink));
    v.push(term("dem_rolling_J", e.rolling, Role::Sink));
    v.push(term("dem_cohesion_J", e.cohesion, Role::Sink));
    // what the velocity-Verlet kicks give beyond the forces' trapezoidal work, and
    // what a change of tangential stiffness adds to the springs: not work of a force
    v.push(term("dem_verlet_J", e.verlet, Role::Source));
    v.push(term(
        "dem_stiffness_change_J",
        e.stiffness_change,
        Role::Source,
    ));
    v.push(term("dem_on_surfaces_J", e.surface_work, Role::Detail));
}

/// A sphere whose position or velocity is no longer finite has blown up: name it. (Energy
/// made from nothing short of that, by contacts overlapping too far, shows in the ledger,
/// which stops the run above its tolerance. A speed bound would not do: sand thrown
/// free at 800 m/s by the charge moves most of its radius per sub-step harmlessly.)
pub fn check_finite(part: &DemPart) -> Result<(), String> {
    for i in 0..part.len() {
        let (x, v) = (part.x[i], part.v[i]);
        if !x.iter().chain(v.iter()).all(|c| c.is_finite()) {
            return Err(format!(
                "dem: sphere {} has a position {x:?} or velocity {v:?} that is not finite",
                part.id[i]
            ));
        }
    }
    Ok(())
}

/// Steps of its present motion a sphere's listing box reaches ahead.
const LIST_STEPS_AHEAD: f64 = 8.0;
/// Margin of a listing box all round, in sphere radii (room for the sphere to speed up).
const LIST_MARGIN: f64 = 0.05;

/// The spheres listed by the cells of the gas grid, kept over gas steps. Each sphere is
/// listed with a box larger than the one it sweeps: its step's displacement carried
/// `LIST_STEPS_AHEAD` steps further, and a margin. The lists are rebuilt only when a
/// sphere's swept box leaves the box it is listed with, or the spheres were reordered (the
/// DEM's sort). They then list every sphere a particle path can hit and some it cannot;
/// the hit tests are exact, so the hits, and the results, are those of lists rebuilt from
/// the swept boxes every step (most of the sand barely moves; listing all of it every step
/// took a quarter of a coarse buried run, BENCHMARKS.md).
#[derive(Debug, Default)]
pub struct SphereLists {
    pub cells: CellLists,
    /// The box each sphere is listed with, in the set's order.
    listed: Vec<(Vec3, Vec3)>,
    /// The spheres' ids in the set's order when the lists were built.
    ids: Vec<u64>,
    /// Rebuilds so far.
    pub builds: u64,
}

impl SphereLists {
    /// List the spheres of `set` (ids `ids`, in the set's order) for a step of length `dt`
    /// (a sphere outside the grid, thrown out of the domain, is listed nowhere: the gas no
    /// longer sees it).
    pub fn update(&mut self, grid: &Grid, set: &SphereSet, ids: &[u64], dt: f64) {
        let holds = |i: usize| {
            let (lo, hi) = set.swept_box(i, dt);
            let (a, b) = self.listed[i];
            (0..3).all(|k| lo[k] >= a[k] && hi[k] <= b[k])
        };
        if self.ids.as_slice() == ids && self.listed.len() == set.len() && (0..set.len()).all(holds)
        {
            return;
        }
        self.listed.clear();
        for i in 0..set.len() {
            let (mut lo, mut hi) = set.swept_box(i, dt);
            let m = LIST_MARGIN * set.radius[i];
            for k in 0..3 {
                let ahead = LIST_STEPS_AHEAD * set.vel[i][k] * dt;
                lo[k] += ahead.min(0.0) - m;
                hi[k] += ahead.max(0.0) + m;
            }
            self.listed.push((lo, hi));
        }
        self.ids.clear();
        self.ids.extend_from_slice(ids);
        self.cells.build_filled(grid, self.listed.iter().copied());
        self.builds += 1;
    }
}

/// Whether points lie inside any sphere of a packing, by a hash of cells of the largest
/// diameter (for seeding the air outside the spheres).
pub struct SphereLookup {
    cell: f64,
    cells: HashMap<[i64; 3], Vec<(Vec3, f64)>>,
}

impl SphereLookup {
    pub fn new(part: &DemPart) -> SphereLookup {
        let r_max = part.radius.iter().cloned().fold(0.0, f64::max);
        let cell = (2.0 * r_max).max(f64::MIN_POSITIVE);
        let mut cells: HashMap<[i64; 3], Vec<(Vec3, f64)>> = HashMap::new();
        for i in 0..part.len() {
            let x = part.x[i];
            cells
                .entry(x.map(|c| (c / cell).floor() as i64))
                .or_default()
                .push((x, part.radius[i]));
        }
        SphereLookup { cell, cells }
    }

    pub fn inside(&self, x: Vec3) -> bool {
        let c = x.map(|v| (v / self.cell).floor() as i64);
        for i in -1..=1 {
            for j in -1..=1 {
                for k in -1..=1 {
                    if let Some(list) = self.cells.get(&[c[0] + i, c[1] + j, c[2] + k]) {
                        for (s, r) in list {
                            let d = sub(x, *s);
                            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r * r {
                                return true;
                            }
                        }
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::{sand_dry, ContactModel};

    fn one_sphere(v: Vec3) -> DemPart {
        let p = sand_dry();
        let mut part = DemPart::new(p.material, ContactModel::default(), [0.0; 3]).unwrap();
        part.add_sphere([0.0; 3], v, 5e-3);
        part
    }

    /// The cells each sphere's swept box touches, as exact lists would have it.
    fn exact_cells(grid: &Grid, set: &SphereSet, dt: f64) -> Vec<Vec<usize>> {
        let mut exact = CellLists::default();
        exact.build(
            grid,
            (0..set.len()).map(|i| set.swept_box(i, dt)),
            &|i, lo, hi| {
                let (a, b) = set.swept_box(i as usize, dt);
                (0..3).all(|k| a[k] <= hi[k] && b[k] >= lo[k])
            },
        );
        let mut cells = vec![vec![]; set.len()];
        for c in 0..grid.cell_count() {
            for &i in &exact.items[exact.start()[c] as usize..exact.start()[c + 1] as usize] {
                cells[i as usize].push(c);
            }
        }
        cells
    }

    /// Spheres that stand, drift, speed up and leave the grid: over every step the kept lists
    /// list each sphere in every cell its swept box touches (so that no hit is missed), and
    /// they are rebuilt only when a sphere outgrows its listing box or the order changes.
    #[test]
    fn kept_sphere_lists_hold_every_cell_a_sphere_sweeps() {
        let grid = Grid::new([0.0; 3], [0.1; 3], 0.01);
        let dt = 1e-5;
        let mut set = SphereSet::default();
        let start = [
            [0.05, 0.05, 0.05],
            [0.02, 0.03, 0.04],
            [0.08, 0.01, 0.05],
            [0.095, 0.05, 0.05],
        ];
        let speed = [
            [0.0; 3],
            [30.0, -10.0, 5.0],
            [-80.0, 0.0, 0.0],
            [100.0, 0.0, 0.0],
        ];
        for (x, v) in start.iter().zip(&speed) {
            set.x0.push(*x);
            set.vel.push(*v);
            set.v_end.push(*v);
            set.radius.push(3e-3);
            set.inv_mass.push(1.0);
            set.id.push(set.id.len() as u64);
        }
        let mut ids = vec![0u64, 1, 2, 3];
        let mut lists = SphereLists::default();
        for step in 0..60 {
            if step == 30 {
                ids.swap(0, 1); // the DEM's sort reorders the spheres
            }
            let before = lists.builds;
            lists.update(&grid, &set, &ids, dt);
            if step == 30 {
                assert_eq!(lists.builds, before + 1, "a reorder rebuilds the lists");
            }
            for (i, cells) in exact_cells(&grid, &set, dt).iter().enumerate() {
                for &c in cells {
                    let l = &lists.cells;
                    let listed = &l.items[l.start()[c] as usize..l.start()[c + 1] as usize];
                    assert!(
                        listed.contains(&(i as u32)),
                        "step {step}: sphere {i} not in cell {c}"
                    );
                }
            }
            // move on; sphere 1 speeds up
            for i in 0..set.len() {
                set.x0[i] = add(set.x0[i], scale(set.vel[i], dt));
            }
            set.vel[1] = scale(set.vel[1], 1.1);
        }
        assert!(lists.builds < 30, "{} rebuilds in 60 steps", lists.builds);
    }

    #[test]
    fn a_sphere_not_finite_stops_the_run_naming_it() {
        assert!(check_finite(&one_sphere([800.0, 0.0, 0.0])).is_ok());
        let e = check_finite(&one_sphere([f64::NAN, 0.0, 0.0])).unwrap_err();
        assert!(e.contains("sphere 0") && e.contains("not finite"), "{e}");
    }
}

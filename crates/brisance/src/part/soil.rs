//! The soil part: each gas step, after the shells have advanced, the DEM advances over the
//! step in sub-steps of its own stable size, loaded by the gas impulses of the previous gas
//! step (a kick at the start, decision D26) and touching the shells' facets as they move
//! from where they were to where they now are; the reactions of the spheres on a shell's
//! nodes wait for the shell's next step, as the gas impulses do. The gas then drifts against
//! the spheres moving from where they were to where they are.

use crate::case::{soil_laws, Case, Dem, FaceCondition};
use crate::couple::{CellLists, SphereHit, SphereSet};
use crate::dem::{BoxWall, DemPart, SphereMaterial, TriangleMesh, Wall, WallShape};
use crate::fixed::Fixed3;
use crate::geometry::{add, scale, sub, Vec3};
use crate::grid::Grid;
use crate::part::packing_file::{check_against_case, PackingNotes};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::Path;

use super::ledger::{term, EnergyTerm, Role, COUPLED_LEDGER_TOLERANCE};
use super::shell::ShellBody;
use super::Part;
use crate::model::Model;
use serde_json::{json, Map, Value};
use std::io::{self, Write};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DemBody {
    pub part: DemPart,
    /// Per shell part: the index of its facets among the part's walls.
    pub plate_walls: Vec<u32>,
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

impl DemBody {
    /// An empty soil part with the case's material, laws, gravity and walls (the sand box
    /// and one mesh per shell part), and a given sphere density.
    pub fn empty(
        case: &Case,
        shells: &[ShellBody],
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
        let mut plate_walls = vec![];
        for b in shells {
            let n = b.part.x.len();
            let mesh = TriangleMesh {
                x: b.part.x.clone(),
                v: vec![[0.0; 3]; n],
                tris: b.tris.clone(),
                inverse_mass: inverse_masses(b),
                half_thickness: 0.5 * b.part.mesh.thickness.iter().cloned().fold(0.0, f64::max),
                impulse: vec![[0.0; 3]; n],
            };
            let mut w = Wall::rigid(&b.name, WallShape::Mesh(mesh), laws.plate_contact);
            let (crate::shell::Material::Elastic {
                youngs_modulus,
                poisson_ratio,
                ..
            }
            | crate::shell::Material::ModifiedJohnsonCook {
                youngs_modulus,
                poisson_ratio,
                ..
            }) = b.part.material;
            w.youngs_modulus = youngs_modulus;
            w.poisson_ratio = poisson_ratio;
            plate_walls.push(part.add_wall(w)?);
        }
        Ok(DemBody {
            part,
            plate_walls,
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
        shells: &[ShellBody],
        sphere_density: f64,
    ) -> Result<DemBody, String> {
        let d = case.dem.as_ref().ok_or("the case has no [dem] table")?;
        let mut body = DemBody::empty(case, shells, sphere_density)?;
        body.packing.clone_from(&d.packing);
        Ok(body)
    }

    /// The case's soil from its packing file, the sphere density scaled so that the
    /// spheres' mass is the bulk density times the soil volume.
    pub fn from_case(case: &Case, shells: &[ShellBody]) -> Result<DemBody, String> {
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
        let mut body = DemBody::empty(case, shells, density)?;
        body.packing_fnv1a = packing.fnv1a;
        body.packing = Some(file.clone());
        body.packing_notes = notes;
        for &(x, r) in spheres {
            body.part.add_sphere(x, [0.0; 3], r);
        }
        body.set_initial_energy();
        Ok(body)
    }

    /// Take the energy the spheres hold now as their initial energy (for the ledger).
    pub fn set_initial_energy(&mut self) {
        self.part.refresh_forces();
        let e = self.part.energies();
        self.initial_energy = e.translational + e.rotational + e.spring + e.gravity_potential;
    }

    /// Positions indexed by sphere id (ids are dense from 0), to follow the spheres across
    /// the re-sorts of an advance.
    pub fn positions_by_id(&self) -> Vec<Vec3> {
        let p = &self.part;
        let mut out = vec![[0.0; 3]; p.next_id as usize];
        for i in 0..p.len() {
            out[p.id[i] as usize] = p.x[i];
        }
        out
    }

    /// Advance over a gas step of length `dt`, the shells' facets moving linearly from
    /// `shell_x0` (their nodes at the start) to where the shells now are; the spheres'
    /// reactions on each shell's nodes go to its pending impulses, and are added to
    /// `dem_impulse` of the shell. Returns the sub-steps taken, or the diagnosis of a
    /// sphere that blew up (see [`check_finite`]).
    pub fn advance(
        &mut self,
        dt: f64,
        shells: &mut [&mut ShellBody],
        shell_x0: &[Vec<Vec3>],
    ) -> Result<u64, String> {
        for (s, b) in shells.iter().enumerate() {
            let w = self.plate_walls[s] as usize;
            let m = self.part.mesh_mut(w).expect("a shell's wall is a mesh");
            let x0 = &shell_x0[s];
            for (i, x1) in b.part.x.iter().enumerate() {
                m.x[i] = x0[i];
                m.v[i] = scale(sub(*x1, x0[i]), 1.0 / dt);
            }
        }
        let max_sub = self.part.stable_dt();
        let n = self.part.advance(dt, max_sub);
        self.substeps += n;
        check_finite(&self.part)?;
        for (s, b) in shells.iter_mut().enumerate() {
            let w = self.plate_walls[s] as usize;
            let m = self.part.mesh_mut(w).expect("a shell's wall is a mesh");
            for (i, j) in m.impulse.iter_mut().enumerate() {
                let q = &mut b.pending_impulse[i];
                *q = add(*q, *j);
                b.dem_impulse = add(b.dem_impulse, *j);
                *j = [0.0; 3];
            }
            // the mesh ends where the shell is (not where its velocity took it, to round-off)
            m.x.clone_from(&b.part.x);
        }
        Ok(n)
    }

    /// The spheres as the gas sees them over a step of length `dt` that moved them from
    /// `x0_by_id` to where they are; their contact radius against a gas particle is their
    /// radius and `gas_contact_margin`.
    pub fn sphere_set(&self, x0_by_id: &[Vec3], dt: f64, out: &mut SphereSet) {
        let p = &self.part;
        out.x0.clear();
        out.vel.clear();
        out.v_end.clear();
        out.radius.clear();
        out.inv_mass.clear();
        for i in 0..p.len() {
            let x0 = x0_by_id[p.id[i] as usize];
            out.x0.push(x0);
            out.vel.push(scale(sub(p.x[i], x0), 1.0 / dt));
            out.v_end.push(p.v[i]);
            out.radius.push(p.radius[i] + self.gas_contact_margin);
            out.inv_mass.push(1.0 / p.mass[i]);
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
    pub fn take_gas_impulses(&mut self, hits: &[SphereHit]) {
        let mut total = Fixed3::ZERO;
        for h in hits {
            self.part.add_impulse(h.sphere as usize, h.impulse);
            total += h.impulse;
        }
        self.gas_impulse = add(self.gas_impulse, total.to_vec3());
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
        let e = self.part.energies();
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

fn frictionless(c: &crate::dem::ContactModel) -> crate::dem::ContactModel {
    let mut t = c.keywords();
    t.insert("tangential".into(), "none".into());
    for k in ["sheark", "frics", "fricd", "dc", "fricr"] {
        t.remove(k);
    }
    t.insert("rolling".into(), "none".into());
    crate::dem::ContactModel::from_keywords(&t).unwrap_or(*c)
}

fn inverse_masses(b: &ShellBody) -> Vec<f64> {
    b.part
        .mass
        .iter()
        .zip(&b.part.fixed)
        .map(|(m, f)| if f[0] && f[1] && f[2] { 0.0 } else { 1.0 / m })
        .collect()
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
            for &i in &exact.items[exact.start[c] as usize..exact.start[c + 1] as usize] {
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
                    let listed = &l.items[l.start[c] as usize..l.start[c + 1] as usize];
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

//! Everything a gas particle can hit, behind one interface: the domain faces, rigid walls,
//! shell facets, DEM spheres and rigid bodies. Each surface has a velocity and an impulse sink; walls,
//! facets and spheres are found through the cell grid (each cell lists the surfaces that
//! cross it), not by a loop over all of them. Hits are swept along the whole path of a
//! step, so no step length lets a particle pass through a surface however thin.

pub mod bodies;
pub mod faces;
pub mod facets;
pub mod sensors;
pub mod smoothing;
pub mod spheres;
pub mod surface;
pub mod walls;

use crate::fixed::Fixed;
use crate::geometry::{add, Vec3};
use crate::grid::{CellSort, Grid};
pub use bodies::{BodyFacets, BodySet, RigidHit};
pub use faces::{DomainFaces, FaceCondition};
pub use facets::{FacetHit, FacetPart, FacetSet};
use sensors::SensorDef;
pub use spheres::{Hitters, SphereHit, SphereSet, SphereSurface};
use surface::{rebound, Contact, Path, Surface};
pub use walls::{wall_touches, RigidWall, WallSet};

/// For each cell of the grid, the items (walls or facets) whose bounding box, padded,
/// touches it; stored compressed (`start()[c]..start()[c+1]` index `items`).
#[derive(Debug, Clone, Default)]
pub struct CellLists {
    pub items: Vec<u32>,
    pairs: Vec<(u32, u32)>,
    /// The sort of the (cell, item) pairs: its `start` is the lists' cell starts.
    sort: CellSort,
}

impl CellLists {
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// `start()[c]..start()[c + 1]` are the places in `items` of cell `c`'s items.
    #[inline]
    pub fn start(&self) -> &[u32] {
        &self.sort.start
    }

    /// Rebuild from the items' boxes (`None`: the item lists itself wherever `touches` says).
    pub fn build(
        &mut self,
        grid: &Grid,
        boxes: impl Iterator<Item = (Vec3, Vec3)>,
        touches: &dyn Fn(u32, Vec3, Vec3) -> bool,
    ) {
        self.pairs.clear();
        for (i, (lo, hi)) in boxes.enumerate() {
            let (c0, c1) = grid.cell_range(lo, hi);
            for k in c0[2]..=c1[2] {
                for j in c0[1]..=c1[1] {
                    for ii in c0[0]..=c1[0] {
                        let c = (k * grid.n[1] + j) * grid.n[0] + ii;
                        let (clo, chi) = grid.cell_box(c);
                        if touches(i as u32, clo, chi) {
                            self.pairs.push((c as u32, i as u32));
                        }
                    }
                }
            }
        }
        self.sort_pairs(grid);
    }

    /// Rebuild from items that fill their boxes: each is listed in every cell its box
    /// overlaps. The same lists as `build` with a box-overlap test, without a test per cell:
    /// a box that overlaps the grid's cells (padded as `Grid::cell_box` pads them) overlaps
    /// every cell of its clamped `cell_range`, one that does not overlaps none.
    pub fn build_filled(&mut self, grid: &Grid, boxes: impl Iterator<Item = (Vec3, Vec3)>) {
        let (g_lo, _) = grid.cell_box(0);
        let (_, g_hi) = grid.cell_box(grid.cell_count() - 1);
        self.pairs.clear();
        for (i, (lo, hi)) in boxes.enumerate() {
            if !(0..3).all(|k| lo[k] <= g_hi[k] && hi[k] >= g_lo[k]) {
                continue;
            }
            let (c0, c1) = grid.cell_range(lo, hi);
            for k in c0[2]..=c1[2] {
                for j in c0[1]..=c1[1] {
                    let row = (k * grid.n[1] + j) * grid.n[0];
                    for ii in c0[0]..=c1[0] {
                        self.pairs.push(((row + ii) as u32, i as u32));
                    }
                }
            }
        }
        self.sort_pairs(grid);
    }

    fn sort_pairs(&mut self, grid: &Grid) {
        // the pairs come in item order and the sort is stable, so the items of a cell stay
        // ascending (the order a sort by (cell, item) gives)
        let cells = self.pairs.iter().map(|&(c, _)| c);
        self.sort.sort_keys(cells, grid.cell_count());
        self.items.clear();
        let pairs = &self.pairs;
        self.items
            .extend(self.sort.order().iter().map(|&k| pairs[k as usize].1));
    }

    /// The items listed in the cells of the box `lo..hi`, ascending and without repeats.
    #[inline]
    pub fn gather(&self, grid: &Grid, lo: Vec3, hi: Vec3, out: &mut Vec<u32>) {
        self.gather_cells(grid, grid.cell_range(lo, hi), out);
    }

    /// The items listed in the cells `c0..=c1` (a `Grid::cell_range`), ascending and
    /// without repeats: for callers that gather from several lists over one box.
    #[inline]
    pub fn gather_cells(
        &self,
        grid: &Grid,
        (c0, c1): ([usize; 3], [usize; 3]),
        out: &mut Vec<u32>,
    ) {
        out.clear();
        if self.items.is_empty() {
            return;
        }
        for k in c0[2]..=c1[2] {
            for j in c0[1]..=c1[1] {
                let row = (k * grid.n[1] + j) * grid.n[0];
                let (a, b) = (
                    self.start()[row + c0[0]] as usize,
                    self.start()[row + c1[0] + 1] as usize,
                );
                out.extend_from_slice(&self.items[a..b]);
            }
        }
        // one cell's items are ascending and unique already (`sort_pairs`)
        if out.len() > 1 && c0 != c1 {
            out.sort_unstable();
            out.dedup();
        }
    }
}

/// What a drift chunk tallies at the surfaces. The sums that only reach outputs (sensors,
/// work given) are in fixed point, the same in any order of the hits; the impulses that move
/// a part are kept per hit, in the order of the particles (which is canonical, D52), and
/// summed in that order where they are applied.
#[derive(Debug, Clone, Default)]
pub struct DriftTally {
    /// Normal impulse per sensor, N s.
    pub sensor: Vec<Fixed>,
    pub outflow_energy: f64,
    pub outflow_explosive_mass: f64,
    pub removed: u64,
    /// Energy given to shell facets, J.
    pub work_on_shells: Fixed,
    /// Impulses on shell nodes: (part, node, impulse), in the order the hits happened.
    pub node_impulses: Vec<(u32, u32, Vec3)>,
    /// Impulses on the held (rigid) elements of shell parts: (part, impulse), in the order
    /// the hits happened. They move nothing; the support takes them.
    pub held_impulses: Vec<(u32, Vec3)>,
    /// Energy given to DEM spheres, J.
    pub work_on_spheres: Fixed,
    /// Hits on DEM spheres, in the order they happened (see [`spheres::replay_hits`]).
    pub sphere_hits: Vec<SphereHit>,
    /// Under ranks, the particles the `sphere_hits` of every rank name (after the drift's
    /// reduction over the ranks).
    pub hitters: Option<Hitters>,
    /// Hits on rigid bodies: (body, point, impulse), in the order they happened.
    pub rigid_hits: Vec<RigidHit>,
    /// Scratch: the nodes and weights of one smoothed hit.
    pub weights: Vec<(u32, f64)>,
}

impl DriftTally {
    pub fn add(&mut self, t: &DriftTally) {
        for (a, b) in self.sensor.iter_mut().zip(&t.sensor) {
            *a += *b;
        }
        self.outflow_energy += t.outflow_energy;
        self.outflow_explosive_mass += t.outflow_explosive_mass;
        self.removed += t.removed;
        self.work_on_shells += t.work_on_shells;
        self.node_impulses.extend_from_slice(&t.node_impulses);
        self.held_impulses.extend_from_slice(&t.held_impulses);
        self.work_on_spheres += t.work_on_spheres;
        self.sphere_hits.extend_from_slice(&t.sphere_hits);
        self.rigid_hits.extend_from_slice(&t.rigid_hits);
    }
}

/// Every surface of one gas step: the fixed ones of the model and the facets and spheres of
/// the parts where they are during this step. A path is tested against them in this order;
/// at equal fractions of the path the earlier one is hit.
pub struct Surfaces<'a> {
    pub grid: &'a Grid,
    pub faces: DomainFaces<'a>,
    pub walls: WallSet<'a>,
    pub facets: FacetSet<'a>,
    pub spheres: SphereSurface<'a>,
    pub rigid: &'a BodySet,
    pub sensors: &'a [SensorDef],
}

/// Which surface a path meets first.
enum Struck {
    Face(Contact),
    Wall(Contact),
    Facet(Contact),
    Sphere(Contact),
    Rigid(Contact),
}

impl Surfaces<'_> {
    pub fn tally(&self) -> DriftTally {
        DriftTally {
            sensor: vec![Fixed::ZERO; self.sensors.len()],
            ..Default::default()
        }
    }

    /// Whether a point is inside the domain and in none of the surfaces' solids (the spheres
    /// where they are at the end of the step).
    pub fn admissible(&self, x: Vec3) -> bool {
        !self.faces.blocks(x) && !self.walls.blocks(x) && !self.spheres.blocks(x)
    }

    /// Whether the straight move `from -> to` (within one instant) crosses a shell facet or
    /// a rigid body's triangle.
    pub fn crosses_facet(&self, from: Vec3, to: Vec3, scratch: &mut Vec<u32>) -> bool {
        self.facets.crosses(from, to, scratch)
            || self.rigid.crosses_now(self.grid, from, to, scratch)
    }

    /// Whether any surface is listed by cell (else the cells of a path need not be found).
    fn any_listed(&self) -> bool {
        self.walls.lists().is_some()
            || self.facets.lists().is_some()
            || self.spheres.lists().is_some()
            || self.rigid.lists().is_some()
    }

    /// The surface the path meets first, if any; `listed`: whether any surface is listed
    /// by cell (else the path's cells are not needed). (Inlined: the drift calls it
    /// for every particle, most of which hit nothing.)
    #[inline(always)]
    fn first_contact(&self, path: Path, listed: bool, scratch: &mut Vec<u32>) -> Option<Struck> {
        let no_cells = ([0; 3], [0; 3]);
        let mut best = None;
        let mut best_s = f64::INFINITY;
        if let Some(c) = self
            .faces
            .first_hit(self.grid, no_cells, &path, scratch, best_s)
        {
            best_s = c.s;
            best = Some(Struck::Face(c));
        }
        if listed {
            let cells = self.grid.cell_range(path.lo, path.hi);
            if let Some(c) = self
                .walls
                .first_hit(self.grid, cells, &path, scratch, best_s)
            {
                best_s = c.s;
                best = Some(Struck::Wall(c));
            }
            if let Some(c) = self
                .facets
                .first_hit(self.grid, cells, &path, scratch, best_s)
            {
                best_s = c.s;
                best = Some(Struck::Facet(c));
            }
            if let Some(c) = self
                .spheres
                .first_hit(self.grid, cells, &path, scratch, best_s)
            {
                best_s = c.s;
                best = Some(Struck::Sphere(c));
            }
            if let Some(c) = self
                .rigid
                .first_hit(self.grid, cells, &path, scratch, best_s)
            {
                best = Some(Struck::Rigid(c));
            }
        }
        best
    }

    /// Move one particle for `tau` (the end of the gas step of length `dt`), rebounding
    /// off every surface on the way. Returns false if it left through a free face.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn move_particle(
        &self,
        x: &mut Vec3,
        v: &mut Vec3,
        dt: f64,
        mut tau: f64,
        m: f64,
        tally: &mut DriftTally,
        scratch: &mut Vec<u32>,
    ) -> bool {
        let path_start = tally.sphere_hits.len();
        let listed = self.any_listed();
        for _ in 0..32 {
            let d = [v[0] * tau, v[1] * tau, v[2] * tau];
            // the common case, first: nothing listed and the path inside the domain
            let (lo, hi) = (self.faces.lo, self.faces.hi);
            if !listed && (0..3).all(|k| x[k] + d[k] >= lo[k] && x[k] + d[k] <= hi[k]) {
                *x = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
                return true;
            }
            // the path built whole: filling in its box afterwards cost 10% of the drift
            // against a plate (the tests' reads of a partly rewritten struct stall, D58)
            let (lo, hi) = segment_box(*x, add(*x, d));
            let path = Path {
                x: *x,
                d,
                theta0: dt - tau,
                tau,
                lo,
                hi,
            };
            let Some(struck) = self.first_contact(path, listed, scratch) else {
                *x = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
                return true;
            };
            let c = match &struck {
                Struck::Face(c)
                | Struck::Wall(c)
                | Struck::Facet(c)
                | Struck::Sphere(c)
                | Struck::Rigid(c) => *c,
            };
            *x = [x[0] + c.s * d[0], x[1] + c.s * d[1], x[2] + c.s * d[2]];
            tau *= 1.0 - c.s;
            let stays = match struck {
                Struck::Face(c) => rebound(&self.faces, &c, x, v, m, tally, path_start),
                Struck::Wall(c) => rebound(&self.walls, &c, x, v, m, tally, path_start),
                Struck::Facet(c) => rebound(&self.facets, &c, x, v, m, tally, path_start),
                Struck::Sphere(c) => rebound(&self.spheres, &c, x, v, m, tally, path_start),
                Struck::Rigid(c) => rebound(self.rigid, &c, x, v, m, tally, path_start),
            };
            if !stays {
                return false;
            }
            if tau <= 0.0 {
                break;
            }
        }
        let (lo, hi) = (self.faces.lo, self.faces.hi);
        for k in 0..3 {
            x[k] = x[k].clamp(lo[k], hi[k]);
        }
        true
    }
}

/// Bounding box of a segment.
#[inline]
pub fn segment_box(a: Vec3, b: Vec3) -> (Vec3, Vec3) {
    (
        [a[0].min(b[0]), a[1].min(b[1]), a[2].min(b[2])],
        [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])],
    )
}

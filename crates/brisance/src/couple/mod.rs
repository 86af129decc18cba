//! Everything a gas particle can hit, behind one interface: the domain faces, rigid walls,
//! shell facets and DEM spheres. Each surface has a velocity and an impulse sink; walls,
//! facets and spheres are found through the cell grid (each cell lists the surfaces that
//! cross it), not by a loop over all of them. Hits are swept along the whole path of a
//! step, so no step length lets a particle pass through a surface however thin.

pub mod faces;
pub mod facets;
pub mod sensors;
pub mod smoothing;
pub mod spheres;

use crate::geometry::{add, dot, first_hit, on_gas_side, scale, GasSide, Shape, Vec3};
use crate::grid::Grid;
pub use faces::FaceCondition;
pub use facets::{FacetHit, FacetPart};
use sensors::{SensorDef, SensorTarget};
use serde::{Deserialize, Serialize};
pub use spheres::{SphereHit, SphereSet};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RigidWall {
    pub name: String,
    pub shape: Shape,
    pub gas_side: GasSide,
}

/// For each cell of the grid, the items (walls or facets) whose bounding box, padded,
/// touches it; stored compressed (`start[c]..start[c+1]` index `items`).
#[derive(Debug, Clone, Default)]
pub struct CellLists {
    pub start: Vec<u32>,
    pub items: Vec<u32>,
    pairs: Vec<(u32, u32)>,
    cursor: Vec<u32>,
}

impl CellLists {
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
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
        // a counting sort by cell: the pairs come in item order, so the scatter leaves the
        // items of a cell ascending (the order a sort by (cell, item) gives), in linear time
        let nc = grid.cell_count();
        self.start.clear();
        self.start.resize(nc + 1, 0);
        for &(c, _) in &self.pairs {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..nc {
            self.start[c + 1] += self.start[c];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..nc]);
        self.items.clear();
        self.items.resize(self.pairs.len(), 0);
        for &(c, i) in &self.pairs {
            let at = &mut self.cursor[c as usize];
            self.items[*at as usize] = i;
            *at += 1;
        }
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
                    self.start[row + c0[0]] as usize,
                    self.start[row + c1[0] + 1] as usize,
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

/// Whether a wall's surface passes through the box `lo..hi` (conservatively).
pub fn wall_touches(w: &RigidWall, lo: Vec3, hi: Vec3) -> bool {
    let corners = (0..8).map(|m| {
        [
            if m & 1 == 0 { lo[0] } else { hi[0] },
            if m & 2 == 0 { lo[1] } else { hi[1] },
            if m & 4 == 0 { lo[2] } else { hi[2] },
        ]
    });
    match w.shape {
        Shape::Plane { point, normal } => {
            let (mut neg, mut pos) = (false, false);
            for c in corners {
                let s = dot(crate::geometry::sub(c, point), normal);
                neg |= s <= 0.0;
                pos |= s >= 0.0;
            }
            neg && pos
        }
        Shape::Sphere { center, radius } => {
            // nearest and farthest distance from the centre to the box
            let (mut near, mut far) = (0.0, 0.0);
            for k in 0..3 {
                let a = (lo[k] - center[k]).abs();
                let b = (hi[k] - center[k]).abs();
                let d = if center[k] < lo[k] {
                    lo[k] - center[k]
                } else if center[k] > hi[k] {
                    center[k] - hi[k]
                } else {
                    0.0
                };
                near += d * d;
                far += a.max(b).powi(2);
            }
            near <= radius * radius && far >= radius * radius
        }
        Shape::Box { min, max } => {
            // overlaps the box but is not strictly inside it
            let overlaps = (0..3).all(|k| hi[k] >= min[k] && lo[k] <= max[k]);
            let inside = (0..3).all(|k| lo[k] > min[k] && hi[k] < max[k]);
            overlaps && !inside
        }
        Shape::Cylinder { .. } => true,
    }
}

/// What a drift chunk tallies at the surfaces.
#[derive(Debug, Clone, Default)]
pub struct DriftTally {
    /// Normal impulse per sensor, N s.
    pub sensor: Vec<f64>,
    pub outflow_energy: f64,
    pub outflow_explosive_mass: f64,
    pub removed: u64,
    /// Energy given to shell facets, J.
    pub work_on_shells: f64,
    /// Impulses on shell nodes: (part, node, impulse), in the order the hits happened.
    pub node_impulses: Vec<(u32, u32, Vec3)>,
    /// Impulses on the held (rigid) elements of shell parts: (part, impulse), in the order
    /// the hits happened. They move nothing; the support takes them.
    pub held_impulses: Vec<(u32, Vec3)>,
    /// Energy given to DEM spheres, J.
    pub work_on_spheres: f64,
    /// Hits on DEM spheres, in the order they happened (see [`spheres::replay_hits`]).
    pub sphere_hits: Vec<SphereHit>,
    /// Scratch: the nodes and weights of one smoothed hit.
    pub weights: Vec<(u32, f64)>,
}

impl DriftTally {
    pub fn add(&mut self, t: &DriftTally) {
        for (a, b) in self.sensor.iter_mut().zip(&t.sensor) {
            *a += b;
        }
        self.outflow_energy += t.outflow_energy;
        self.outflow_explosive_mass += t.outflow_explosive_mass;
        self.removed += t.removed;
        self.work_on_shells += t.work_on_shells;
        self.node_impulses.extend_from_slice(&t.node_impulses);
        self.held_impulses.extend_from_slice(&t.held_impulses);
        self.work_on_spheres += t.work_on_spheres;
        self.sphere_hits.extend_from_slice(&t.sphere_hits);
    }
}

/// Every surface of one gas step: the fixed ones of the model and the facets of the parts
/// where they are during this step.
pub struct Surfaces<'a> {
    pub grid: &'a Grid,
    pub lo: Vec3,
    pub hi: Vec3,
    pub faces: &'a [FaceCondition; 6],
    pub walls: &'a [RigidWall],
    pub wall_lists: &'a CellLists,
    pub parts: &'a [FacetPart],
    /// Facets listed by cell: item = index into `facet_ids`.
    pub facet_lists: &'a CellLists,
    pub facet_ids: &'a [(u32, u32)],
    /// Box each facet sweeps over the step (same index as `facet_ids`).
    pub facet_boxes: &'a [(Vec3, Vec3)],
    pub spheres: &'a SphereSet,
    /// Spheres listed by cell (the boxes they sweep over the step).
    pub sphere_lists: &'a CellLists,
    /// Length of the gas step the spheres move over, s.
    pub dt: f64,
    pub sensors: &'a [SensorDef],
}

/// Distance a particle is put off a shell facet after it rebounds, m: far above round-off
/// of the coordinates and far below any length of the model, so that the next search
/// starts unambiguously on the side it rebounded to.
const FACET_STANDOFF: f64 = 1e-9;

enum Target {
    Face(usize, Vec3),
    Wall(usize, Vec3),
    Facet(usize, FacetHit),
    Sphere(usize, Vec3),
}

impl Surfaces<'_> {
    pub fn tally(&self) -> DriftTally {
        DriftTally {
            sensor: vec![0.0; self.sensors.len()],
            ..Default::default()
        }
    }

    /// Whether a point is inside the domain, on the gas side of every wall and outside
    /// every sphere (where the spheres are at the end of the step).
    pub fn admissible(&self, x: Vec3) -> bool {
        (0..3).all(|k| x[k] >= self.lo[k] && x[k] <= self.hi[k])
            && self
                .walls
                .iter()
                .all(|w| on_gas_side(&w.shape, w.gas_side, x))
            && (self.sphere_lists.is_empty() || !self.in_sphere(x))
    }

    /// Whether `x` is inside a sphere: a sphere is listed in every cell its box touches,
    /// so the cell holding `x` lists every candidate (no gather, no allocation: the
    /// collisions ask this for every displaced particle).
    fn in_sphere(&self, x: Vec3) -> bool {
        let (c, _) = self.grid.cell_range(x, x);
        let n = self.grid.n;
        let cell = (c[2] * n[1] + c[1]) * n[0] + c[0];
        let l = self.sphere_lists;
        l.items[l.start[cell] as usize..l.start[cell + 1] as usize]
            .iter()
            .any(|&i| self.spheres.contains(i as usize, x, self.dt))
    }

    /// Whether the straight move `from -> to` (within one instant) crosses a shell facet.
    pub fn crosses_facet(&self, from: Vec3, to: Vec3, scratch: &mut Vec<u32>) -> bool {
        if self.facet_lists.is_empty() {
            return false;
        }
        let (lo, hi) = segment_box(from, to);
        self.facet_lists.gather(self.grid, lo, hi, scratch);
        let d = crate::geometry::sub(to, from);
        scratch.iter().any(|&f| {
            let (p, k) = self.facet_ids[f as usize];
            let part = &self.parts[p as usize];
            let t = part.tris[k as usize].map(|i| part.x1[i as usize]);
            facets::swept_triangle_hit(t, [[0.0; 3]; 3], from, d).is_some()
        })
    }

    /// Move one particle for `tau` (the end of the gas step of length `dt`), rebounding
    /// off every surface on the way. Returns false if it left through a free face.
    #[allow(clippy::too_many_arguments)]
    #[inline]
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
        let lo = self.lo;
        let hi = self.hi;
        let path_start = tally.sphere_hits.len();
        for _ in 0..32 {
            let d = [v[0] * tau, v[1] * tau, v[2] * tau];
            let mut best_s = f64::INFINITY;
            let mut best: Option<Target> = None;
            for k in 0..3 {
                let e = x[k] + d[k];
                if e < lo[k] {
                    let s = ((lo[k] - x[k]) / d[k]).clamp(0.0, 1.0);
                    if s < best_s {
                        best_s = s;
                        let mut n = [0.0; 3];
                        n[k] = 1.0;
                        best = Some(Target::Face(2 * k, n));
                    }
                } else if e > hi[k] {
                    let s = ((hi[k] - x[k]) / d[k]).clamp(0.0, 1.0);
                    if s < best_s {
                        best_s = s;
                        let mut n = [0.0; 3];
                        n[k] = -1.0;
                        best = Some(Target::Face(2 * k + 1, n));
                    }
                }
            }
            if !self.wall_lists.is_empty()
                || !self.facet_lists.is_empty()
                || !self.sphere_lists.is_empty()
            {
                let (blo, bhi) = segment_box(*x, add(*x, d));
                let cells = self.grid.cell_range(blo, bhi);
                self.wall_lists.gather_cells(self.grid, cells, scratch);
                for &w in scratch.iter() {
                    let wall = &self.walls[w as usize];
                    if let Some((s, n)) = first_hit(&wall.shape, wall.gas_side, *x, d) {
                        if s < best_s {
                            best_s = s;
                            best = Some(Target::Wall(w as usize, n));
                        }
                    }
                }
                self.facet_lists.gather_cells(self.grid, cells, scratch);
                for &f in scratch.iter() {
                    let (flo, fhi) = self.facet_boxes[f as usize];
                    if (0..3).any(|a| fhi[a] < blo[a] || flo[a] > bhi[a]) {
                        continue;
                    }
                    let (p, k) = self.facet_ids[f as usize];
                    let part = &self.parts[p as usize];
                    if let Some(h) = part.swept_hit(k as usize, *x, d, dt - tau, tau) {
                        if h.s < best_s {
                            best_s = h.s;
                            best = Some(Target::Facet(f as usize, h));
                        }
                    }
                }
                self.sphere_lists.gather_cells(self.grid, cells, scratch);
                for &i in scratch.iter() {
                    if let Some((s, n)) = self.spheres.swept_hit(i as usize, *x, d, dt - tau, tau) {
                        if s < best_s {
                            best_s = s;
                            best = Some(Target::Sphere(i as usize, n));
                        }
                    }
                }
            }
            let Some(target) = best else {
                *x = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
                return true;
            };
            *x = [
                x[0] + best_s * d[0],
                x[1] + best_s * d[1],
                x[2] + best_s * d[2],
            ];
            tau *= 1.0 - best_s;
            match target {
                Target::Face(f, n) => {
                    if matches!(self.faces[f], FaceCondition::Free | FaceCondition::Ambient) {
                        return false;
                    }
                    // land exactly on the face
                    let k = f / 2;
                    x[k] = if f % 2 == 0 { lo[k] } else { hi[k] };
                    self.rigid_rebound(v, n, m, SensorTarget::Face(f), *x, tally);
                }
                Target::Wall(w, n) => {
                    self.rigid_rebound(v, n, m, SensorTarget::Wall(w), *x, tally);
                }
                Target::Facet(f, h) => {
                    self.facet_rebound(x, v, m, f, &h, tally);
                }
                Target::Sphere(i, n) => {
                    self.sphere_rebound(x, v, m, i, n, path_start, tally);
                }
            }
            if tau <= 0.0 {
                break;
            }
        }
        for k in 0..3 {
            x[k] = x[k].clamp(lo[k], hi[k]);
        }
        true
    }

    /// Specular rebound off a fixed surface (infinite mass): v' = v - 2 (v.n) n.
    #[inline]
    fn rigid_rebound(
        &self,
        v: &mut Vec3,
        n: Vec3,
        m: f64,
        target: SensorTarget,
        x: Vec3,
        tally: &mut DriftTally,
    ) {
        let vn = dot(*v, n);
        if vn < 0.0 {
            *v = [
                v[0] - 2.0 * vn * n[0],
                v[1] - 2.0 * vn * n[1],
                v[2] - 2.0 * vn * n[2],
            ];
            let j = -2.0 * m * vn;
            for (k, s) in self.sensors.iter().enumerate() {
                if s.catches(target, x) {
                    tally.sensor[k] += j;
                }
            }
        }
    }

    /// Rebound off a moving shell facet in the facet's frame, with the momentum-consistent
    /// rule: the facet point has the effective mass `M_s = (sum N_a^2 / M_a)^-1` of its
    /// nodes, the particle leaves with `v' = v - 2 M_s/(m + M_s) w n` (w the normal
    /// approach speed relative to the facet point), and the nodes receive `N_a I` with
    /// `I = m (v - v')`. Momentum and kinetic energy of the pair are conserved exactly.
    fn facet_rebound(
        &self,
        x: &mut Vec3,
        v: &mut Vec3,
        m: f64,
        f: usize,
        h: &FacetHit,
        tally: &mut DriftTally,
    ) {
        let (p, k) = self.facet_ids[f];
        let part = &self.parts[p as usize];
        let nodes = part.tris[k as usize];
        let n = h.normal;
        if part.rigid[k as usize] {
            // a fixed surface: the specular rebound; the load goes to the support, and is
            // booked as the part's (a load cell under the holder reads it)
            *x = add(*x, scale(n, FACET_STANDOFF));
            let vn = dot(*v, n);
            if vn < 0.0 {
                *v = add(*v, scale(n, -2.0 * vn));
                tally.held_impulses.push((p, scale(n, 2.0 * m * vn)));
            }
            return;
        }
        // the nodes that take the hit and their weights: the shape functions, or the
        // smoothing kernel's weights about the hit point
        let mut weights = std::mem::take(&mut tally.weights);
        match &part.smoothing {
            Some(kernel) => kernel.weights(k as usize, nodes, h.weights, &mut weights),
            None => {
                weights.clear();
                weights.extend(nodes.iter().zip(h.weights).map(|(&i, w)| (i, w)));
            }
        }
        let mut vs = [0.0; 3];
        let mut inv_ms = 0.0;
        for &(i, wa) in &weights {
            vs = add(vs, scale(part.vel[i as usize], wa));
            inv_ms += wa * wa * part.inv_mass[i as usize];
        }
        let w = dot(crate::geometry::sub(*v, vs), n);
        // put the particle just off the surface on its side, rebounded or not
        *x = add(*x, scale(n, FACET_STANDOFF));
        if w >= 0.0 {
            tally.weights = weights;
            return;
        }
        let factor = 2.0 / (1.0 + m * inv_ms);
        let e0 = 0.5 * m * dot(*v, *v);
        *v = add(*v, scale(n, -factor * w));
        let e1 = 0.5 * m * dot(*v, *v);
        tally.work_on_shells += e0 - e1;
        let impulse = scale(n, m * factor * w);
        for &(i, wa) in &weights {
            tally.node_impulses.push((p, i, scale(impulse, wa)));
        }
        tally.weights = weights;
        let jn = -m * factor * w;
        for (s, sensor) in self.sensors.iter().enumerate() {
            if sensor.catches(SensorTarget::Part(p as usize), *x) {
                tally.sensor[s] += jn;
            }
        }
    }
}

impl Surfaces<'_> {
    /// Elastic rebound off a moving sphere, through its centre: with `w` the normal
    /// approach speed relative to the sphere's velocity `u` and M its mass, the particle
    /// leaves with `v' = v - 2 M/(m + M) w n` and the sphere receives `I = m (v - v')`.
    /// Momentum and kinetic energy of the pair are conserved exactly; the sphere's spin is
    /// untouched. `u` is the end-of-step velocity plus what this particle's earlier hits on
    /// the same sphere in this step gave it (from `path_start` in the tally): a particle
    /// rattling in a closing pore meets the sphere as its own hits left it, one binary
    /// collision after the other, and its hits make no energy among themselves.
    #[allow(clippy::too_many_arguments)]
    fn sphere_rebound(
        &self,
        x: &mut Vec3,
        v: &mut Vec3,
        m: f64,
        i: usize,
        n: Vec3,
        path_start: usize,
        tally: &mut DriftTally,
    ) {
        *x = add(*x, scale(n, FACET_STANDOFF));
        let inv_big_m = self.spheres.inv_mass[i];
        let mut u = self.spheres.v_end[i];
        for h in &tally.sphere_hits[path_start..] {
            if h.sphere == i as u32 {
                u = add(u, scale(h.impulse, inv_big_m));
            }
        }
        let w = dot(crate::geometry::sub(*v, u), n);
        if w >= 0.0 {
            return;
        }
        let factor = 2.0 / (1.0 + m * inv_big_m);
        let v_pre = *v;
        let e0 = 0.5 * m * dot(*v, *v);
        *v = add(*v, scale(n, -factor * w));
        let e1 = 0.5 * m * dot(*v, *v);
        tally.work_on_spheres += e0 - e1;
        tally.sphere_hits.push(SphereHit {
            sphere: i as u32,
            particle: u32::MAX,
            last: false,
            left: false,
            mass: m,
            normal: n,
            v_pre,
            v_post: *v,
            impulse: scale(n, m * factor * w),
        });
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

//! The soil split among ranks (docs/parallel.md): the cells of the gas grid are cut among
//! the ranks by the spheres' counts, each rank owns the spheres whose centres lie in its
//! block and holds, after them, ghost copies of the other ranks' spheres near its block.
//! Every result is the one a single process gives, bit for bit.
//!
//! - **Ghosts.** At every build of the Verlet list, each rank sends every other the spheres
//!   within the largest contact distance and both skins of that rank's block, with the
//!   springs of the pairs they own (a pair's spring is kept by its sphere of smaller id). At
//!   every sub-step, after the half-kick and drift, each rank sends the same spheres' new
//!   positions, velocities, spins and predicted ones, so that a ghost is its sphere.
//! - **A pair across two ranks** is evaluated on both: by its sphere of smaller id, a ghost
//!   on one of them, from the same inputs to the same bits. A ghost evaluates only its pairs
//!   with own spheres, touches no wall, and its forces and energy account are dropped: its
//!   own rank sums and books them. Each own sphere sums its contacts in the order of its
//!   partners' ids, as one process does.
//! - **The list is rebuilt by every rank at once**, when any rank's list is stale. The
//!   grid is then cut again if one rank holds too many spheres, the spheres move to the
//!   rank of their new cell with everything they carry (their state, their energy account,
//!   their springs and surface contacts, keyed by ids), the own spheres are sorted into
//!   cell order, and the ghosts are sent again.
//! - **The meshes' reactions** of every rank are gathered and summed on every rank in
//!   (wall, triangle, sphere id) order; the energies are exact sums over the ranks; the
//!   stable step comes from every rank's extremes.

use super::history::{surface_of, Entry};
use super::{DemPart, StepBounds, Tally};
use crate::fixed::Fixed;
use crate::geometry::Vec3;
use crate::grid::Grid;
use crate::parallel::rcb::Decomposition;
use crate::parallel::{exchange, gather_all, Comm};
use serde::{Deserialize, Serialize};

/// This rank's share of the soil and what it exchanges with the others.
#[derive(Debug, Clone)]
pub struct Split {
    pub me: usize,
    /// The gas grid: the soil's cut is of its cells.
    pub grid: Grid,
    /// The soil's own cut of the grid, by the spheres' counts (the gas's, by its particles,
    /// would leave one rank most of the sand: the stages wait for each other): a sphere
    /// belongs to the rank of the cell of its centre.
    pub cut: Decomposition,
    /// Each rank's block of the soil's cut in space, open where it meets the grid's faces
    /// (a sphere outside the grid belongs to the nearest cell's rank).
    pub boxes: Vec<(Vec3, Vec3)>,
    /// Each rank's block of the gas's cut in space: where its particles drift.
    pub gas_boxes: Vec<(Vec3, Vec3)>,
    /// The soil is cut again at a build of the lists when the rank with the most spheres
    /// holds more than this times the mean (`run.rebalance_imbalance`; 0: never).
    pub imbalance_limit: f64,
    /// How often the soil was cut again.
    pub cuts: u64,
    /// Ghosts stored after the own spheres.
    pub ghosts: usize,
    /// The own spheres each rank holds ghosts of, in the order that rank stores them.
    pub send: Vec<Vec<u32>>,
    /// The extremes of every rank's spheres: the masses and radii, which do not change,
    /// and the fastest approach at the last reduction ([`stable_dt_on`]).
    pub bounds: StepBounds,
}

impl Split {
    fn owner_of(&self, x: Vec3) -> usize {
        self.cut.owner_of(self.grid.cell_of(x))
    }
}

/// Each rank's block of the cut `d` of `grid`, in space, open where it meets the grid's
/// faces.
fn boxes_of(grid: &Grid, d: &Decomposition) -> Vec<(Vec3, Vec3)> {
    d.blocks
        .iter()
        .map(|b| {
            let mut lo = [f64::NEG_INFINITY; 3];
            let mut hi = [f64::INFINITY; 3];
            for a in 0..3 {
                if b.lo[a] > 0 {
                    lo[a] = grid.origin[a] + b.lo[a] as f64 * grid.h[a];
                }
                if b.hi[a] < grid.n[a] {
                    hi[a] = grid.origin[a] + b.hi[a] as f64 * grid.h[a];
                }
            }
            (lo, hi)
        })
        .collect()
}

/// The cut of `grid` among `ranks` ranks by the spheres at `x` (this rank's; with `comm`,
/// each layer's count summed over the ranks, collective).
fn cut_by_spheres(grid: &Grid, x: &[Vec3], ranks: usize, comm: Option<&dyn Comm>) -> Decomposition {
    let mut count = vec![0u64; grid.cell_count()];
    for &p in x {
        count[grid.cell_of(p)] += 1;
    }
    Decomposition::bisect(grid.n, ranks, &mut |b, axis| {
        let mut load = crate::parallel::rcb::profile_of(grid.n, &count, b, axis);
        if let Some(c) = comm {
            crate::parallel::sum_u64(c, &mut load);
        }
        load
    })
}

/// Distance from `x` to the box `lo..hi` (0 inside).
fn distance_to_box(x: Vec3, (lo, hi): (Vec3, Vec3)) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let d = (lo[a] - x[a]).max(x[a] - hi[a]).max(0.0);
        d2 += d * d;
    }
    d2.sqrt()
}

/// Keep, of a part every rank holds whole, this rank's spheres, by a cut of `grid` that
/// shares them evenly; `gas` is the gas's cut, and `imbalance_limit` when to cut again.
/// Every rank calls it for the same part.
pub fn split(
    part: &mut DemPart,
    grid: &Grid,
    gas: &Decomposition,
    me: usize,
    imbalance_limit: f64,
) {
    assert!(part.work.split.is_none(), "the soil is split once");
    part.history.park();
    let bounds = part.step_bounds();
    let cut = cut_by_spheres(grid, &part.x, gas.ranks(), None);
    let s = Split {
        me,
        grid: grid.clone(),
        boxes: boxes_of(grid, &cut),
        cut,
        gas_boxes: boxes_of(grid, gas),
        imbalance_limit,
        cuts: 0,
        ghosts: 0,
        send: vec![vec![]; gas.ranks()],
        bounds,
    };
    let mine: Vec<u32> = (0..part.len() as u32)
        .filter(|&i| s.owner_of(part.x[i as usize]) == me)
        .collect();
    part.reorder(&mine);
    // (the count so far once, on rank 0: the ranks' counts add up to the whole's)
    if me != 0 {
        part.sphere_steps = 0;
    }
    part.work.split = Some(s);
}

/// How often the soil was cut again since the split (0 for a whole part).
pub fn cuts(part: &DemPart) -> u64 {
    part.work.split.as_ref().map_or(0, |s| s.cuts)
}

/// The gas's cut made again (`gas`): which spheres each rank's gas sees.
pub fn set_gas_ranks(part: &mut DemPart, gas: &Decomposition) {
    if let Some(s) = part.work.split.as_mut() {
        s.gas_boxes = boxes_of(&s.grid, gas);
    }
}

/// At a build of the lists (no ghosts stored), the soil cut again when the rank with the
/// most spheres holds more than the limit times the mean (collective).
fn cut_again(part: &mut DemPart, comm: &dyn Comm) {
    let counts: Vec<u64> = gather_all(comm, &(part.len() as u64));
    let s = part.work.split.as_mut().expect("a split part");
    let total: u64 = counts.iter().sum();
    let most = counts.iter().copied().max().unwrap_or(0);
    let imbalance = most as f64 * counts.len() as f64 / (total as f64).max(1.0);
    if s.imbalance_limit == 0.0 || imbalance <= s.imbalance_limit {
        return;
    }
    let cut = cut_by_spheres(&s.grid, &part.x, comm.size(), Some(comm));
    s.boxes = boxes_of(&s.grid, &cut);
    s.cut = cut;
    s.cuts += 1;
}

/// The stable step from every rank's extremes (collective); the fastest approach is kept
/// for [`DemPart::stable_dt`] between reductions.
pub fn stable_dt_on(part: &mut DemPart, comm: &dyn Comm) -> f64 {
    let all: Vec<StepBounds> = gather_all(comm, &part.step_bounds());
    let joined = all[1..].iter().fold(all[0], |a, b| a.join(b));
    if let Some(s) = part.work.split.as_mut() {
        s.bounds.speed = joined.speed;
    }
    part.stable_dt_of(&joined)
}

/// The energy account over every rank's spheres (collective): exact sums, so the same bits
/// on every rank and for every rank count.
pub fn energies_on(part: &DemPart, comm: &dyn Comm) -> super::DemEnergies {
    let all: Vec<Vec<Fixed>> = gather_all(comm, &part.energy_sums().to_vec());
    let mut s = [Fixed::ZERO; 13];
    for r in &all {
        for (a, &b) in s.iter_mut().zip(r) {
            *a += b;
        }
    }
    super::DemEnergies::from_sums(&s)
}

/// A ghost's state of a sub-step: position, velocity, spin and the predicted velocity and
/// spin.
type GhostState = [Vec3; 5];

/// The ghosts take their spheres' state of this sub-step from their ranks (collective).
pub(super) fn refresh_ghosts(part: &mut DemPart, comm: &dyn Comm) {
    let s = part.work.split.as_ref().expect("a split part");
    let w = &part.work;
    let to: Vec<Vec<GhostState>> = s
        .send
        .iter()
        .map(|list| {
            list.iter()
                .map(|&i| {
                    let i = i as usize;
                    [
                        part.x[i],
                        part.v[i],
                        part.omega[i],
                        w.v_pred[i],
                        w.w_pred[i],
                    ]
                })
                .collect()
        })
        .collect();
    let got: Vec<Vec<GhostState>> = exchange(comm, &to);
    let mut k = part.len();
    for g in got.iter().flatten() {
        part.x[k] = g[0];
        part.v[k] = g[1];
        part.omega[k] = g[2];
        part.work.v_pred[k] = g[3];
        part.work.w_pred[k] = g[4];
        k += 1;
    }
    debug_assert_eq!(k, part.x.len(), "a ghost for every sphere sent");
}

/// A sphere as it leaves its rank, for another rank or for the whole part on rank 0: its
/// columns and its contacts.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Sphere {
    id: u64,
    /// Position, velocity, spin, force, torque and pending impulse.
    state: [Vec3; 6],
    radius: f64,
    mass: f64,
    inertia: f64,
    tally: Tally,
    entries: Vec<Entry>,
    surface_forces: Vec<Vec3>,
}

impl Sphere {
    /// Sphere `i` of `part` (the springs parked).
    fn of(part: &DemPart, i: usize) -> Sphere {
        Sphere {
            id: part.id[i],
            state: [
                part.x[i],
                part.v[i],
                part.omega[i],
                part.force[i],
                part.torque[i],
                part.impulse[i],
            ],
            radius: part.radius[i],
            mass: part.mass[i],
            inertia: part.inertia[i],
            tally: part.tally[i],
            entries: part.history.sphere(i),
            surface_forces: part.history.surface_forces(i).to_vec(),
        }
    }

    /// Append it to `part`'s columns (the springs parked; the scratch is the caller's).
    fn push_onto(self, part: &mut DemPart) {
        let [x, v, w, f, t, j] = self.state;
        part.id.push(self.id);
        part.x.push(x);
        part.v.push(v);
        part.omega.push(w);
        part.force.push(f);
        part.torque.push(t);
        part.impulse.push(j);
        part.radius.push(self.radius);
        part.mass.push(self.mass);
        part.inertia.push(self.inertia);
        part.tally.push(self.tally);
        part.history.push(&self.entries, &self.surface_forces);
    }
}

/// A sphere moving to another rank: all it carries.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Migrant {
    sphere: Sphere,
    /// The predicted velocity and spin, and the marked position.
    scratch: [Vec3; 3],
    /// Its own skin for the next list (0: the common one).
    skin: f64,
}

/// A ghost as its rank first sends it: its state, its body, its skin, and the springs of
/// the pairs it owns.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Ghost {
    id: u64,
    state: GhostState,
    radius: f64,
    mass: f64,
    inertia: f64,
    skin: f64,
    springs: Vec<Entry>,
}

/// The build of the list under ranks, every rank at once (collective; the springs parked,
/// the skin of the build begun): each own sphere's skin taken from its motion, the ghosts
/// dropped, the spheres that left the block sent to their ranks, the own spheres sorted
/// into cell order (at most every `SORT_INTERVAL` steps), the ghosts sent again, and the
/// list built.
pub(super) fn redistribute(part: &mut DemPart, size: f64, comm: &dyn Comm) {
    let own = part.len();
    let skins = part
        .work
        .verlet
        .sphere_skins(&part.x[..own], &part.id[..own]);
    drop_ghosts(part);
    cut_again(part, comm);
    let mut skins = migrate(part, skins, comm);
    part.sort_if_due(&mut skins);
    send_ghosts(part, size, &mut skins, comm);
    let owned = part.len();
    let DemPart {
        x,
        id,
        radius,
        work,
        ..
    } = part;
    work.verlet.set_skins(&skins);
    work.verlet.build(x, id, radius, owned);
}

/// Drop the ghosts (the springs parked).
fn drop_ghosts(part: &mut DemPart) {
    let n = part.len();
    part.x.truncate(n);
    part.v.truncate(n);
    part.omega.truncate(n);
    part.radius.truncate(n);
    part.mass.truncate(n);
    part.inertia.truncate(n);
    part.force.truncate(n);
    part.torque.truncate(n);
    part.impulse.truncate(n);
    part.id.truncate(n);
    part.tally.truncate(n);
    part.history.truncate(n);
    let w = &mut part.work;
    w.v_pred.truncate(n);
    w.w_pred.truncate(n);
    w.mark.truncate(n);
    let s = w.split.as_mut().expect("a split part");
    s.ghosts = 0;
    s.send.iter_mut().for_each(Vec::clear);
}

/// Send the own spheres (no ghosts stored) whose centres left the block to the ranks of
/// their cells, and take those that came; returns the skins (`skins`, one per own sphere)
/// in the new order: the staying spheres in their order, then the arrivals in the order
/// of their ranks.
fn migrate(part: &mut DemPart, skins: Vec<f64>, comm: &dyn Comm) -> Vec<f64> {
    let s = part.work.split.as_ref().expect("a split part");
    let me = s.me;
    let marked = part.work.mark.len() == part.len();
    let mut to: Vec<Vec<Migrant>> = vec![vec![]; comm.size()];
    let mut keep = vec![];
    for (i, &skin) in skins.iter().enumerate() {
        let r = s.owner_of(part.x[i]);
        if r == me {
            keep.push(i as u32);
            continue;
        }
        let w = &part.work;
        let mark = if marked { w.mark[i] } else { part.x[i] };
        to[r].push(Migrant {
            sphere: Sphere::of(part, i),
            scratch: [w.v_pred[i], w.w_pred[i], mark],
            skin,
        });
    }
    let got: Vec<Vec<Migrant>> = exchange(comm, &to);
    let mut skins: Vec<f64> = keep.iter().map(|&k| skins[k as usize]).collect();
    if keep.len() < part.len() {
        part.reorder(&keep);
    }
    for m in got.into_iter().flatten() {
        m.sphere.push_onto(part);
        let [vp, wp, mark] = m.scratch;
        let wk = &mut part.work;
        wk.v_pred.push(vp);
        wk.w_pred.push(wp);
        if marked {
            wk.mark.push(mark);
        }
        skins.push(m.skin);
    }
    if !marked {
        part.work.mark.clear();
    }
    skins
}

/// Send every other rank the own spheres (no ghosts stored) within the largest contact
/// distance `size`, their own skin and the widest skin of that rank's spheres of its block, and store theirs as ghosts (`skins` grows
/// by the ghosts' skins).
fn send_ghosts(part: &mut DemPart, size: f64, skins: &mut Vec<f64>, comm: &dyn Comm) {
    let common = 0.5 * part.work.verlet.skin;
    let mine = skins.iter().fold(common, |a, &k| a.max(k));
    // each rank's widest skin: its spheres' partners lie within their skin and the
    // partner's of them
    let widest: Vec<f64> = gather_all(comm, &mine);
    let s = part.work.split.as_mut().expect("a split part");
    let mut send = std::mem::take(&mut s.send);
    let (me, boxes) = (s.me, s.boxes.clone());
    // (a margin against the rounding of the blocks' faces)
    let margin = 1e-9 * size;
    let mut to: Vec<Vec<Ghost>> = vec![vec![]; comm.size()];
    for (r, list) in send.iter_mut().enumerate() {
        if r == me {
            continue;
        }
        for (i, &own_skin) in skins.iter().enumerate() {
            let reach = size + own_skin.max(common) + widest[r] + margin;
            if distance_to_box(part.x[i], boxes[r]) >= reach {
                continue;
            }
            list.push(i as u32);
            let w = &part.work;
            let springs = part
                .history
                .sphere(i)
                .into_iter()
                .filter(|e| surface_of(e.key).is_none())
                .collect();
            to[r].push(Ghost {
                id: part.id[i],
                state: [
                    part.x[i],
                    part.v[i],
                    part.omega[i],
                    w.v_pred[i],
                    w.w_pred[i],
                ],
                radius: part.radius[i],
                mass: part.mass[i],
                inertia: part.inertia[i],
                skin: own_skin,
                springs,
            });
        }
    }
    let got: Vec<Vec<Ghost>> = exchange(comm, &to);
    let marked = part.work.mark.len() == part.x.len();
    let mut ghosts = 0;
    for g in got.into_iter().flatten() {
        let [x, v, w, vp, wp] = g.state;
        part.id.push(g.id);
        part.x.push(x);
        part.v.push(v);
        part.omega.push(w);
        part.force.push([0.0; 3]);
        part.torque.push([0.0; 3]);
        part.impulse.push([0.0; 3]);
        part.radius.push(g.radius);
        part.mass.push(g.mass);
        part.inertia.push(g.inertia);
        part.tally.push(Tally::default());
        part.history.push(&g.springs, &[]);
        let wk = &mut part.work;
        wk.v_pred.push(vp);
        wk.w_pred.push(wp);
        if marked {
            wk.mark.push(x);
        }
        skins.push(g.skin);
        ghosts += 1;
    }
    let s = part.work.split.as_mut().expect("a split part");
    s.ghosts = ghosts;
    s.send = send;
}

/// A sphere of another rank as the gas sees it over a gas step: id, start, mean velocity,
/// end velocity, contact radius and inverse mass.
type SetSphere = (u64, [Vec3; 3], f64, f64);

/// The gas's spheres (`set`, this rank's own, in their order) joined by the other ranks'
/// whose swept boxes over the step `dt` come within `reach` of this rank's block, where its
/// particles drift (collective): each rank sends every other its spheres near that rank's
/// block, and they are appended in the order of their ranks.
pub fn share_sphere_set(
    part: &DemPart,
    set: &mut crate::couple::SphereSet,
    dt: f64,
    reach: f64,
    comm: &dyn Comm,
) {
    let s = part.work.split.as_ref().expect("a split part");
    let own = set.len();
    let mut to: Vec<Vec<SetSphere>> = vec![vec![]; comm.size()];
    for i in 0..own {
        let (lo, hi) = set.swept_box(i, dt);
        for (r, out) in to.iter_mut().enumerate() {
            if r == s.me {
                continue;
            }
            let (blo, bhi) = s.gas_boxes[r];
            let mut d2 = 0.0;
            for a in 0..3 {
                let gap = (blo[a] - hi[a]).max(lo[a] - bhi[a]).max(0.0);
                d2 += gap * gap;
            }
            if d2 < reach * reach {
                out.push((
                    set.id[i],
                    [set.x0[i], set.vel[i], set.v_end[i]],
                    set.radius[i],
                    set.inv_mass[i],
                ));
            }
        }
    }
    let got: Vec<Vec<SetSphere>> = exchange(comm, &to);
    for (id, [x0, vel, v_end], radius, inv_mass) in got.into_iter().flatten() {
        set.id.push(id);
        set.x0.push(x0);
        set.vel.push(vel);
        set.v_end.push(v_end);
        set.radius.push(radius);
        set.inv_mass.push(inv_mass);
    }
}

/// The whole soil, as one process would hold it (the spheres in id order), on rank 0;
/// `None` on the other ranks, which send it their spheres. Collective.
pub fn gather_whole(part: &DemPart, comm: &dyn Comm) -> Option<DemPart> {
    let mine: Vec<Sphere> = (0..part.len()).map(|i| Sphere::of(part, i)).collect();
    let mut to: Vec<(u64, Vec<Sphere>)> = vec![(0, vec![]); comm.size()];
    to[0] = (part.sphere_steps, mine);
    let got: Vec<(u64, Vec<Sphere>)> = exchange(comm, &to);
    if comm.rank() != 0 {
        return None;
    }
    let sphere_steps = got.iter().map(|g| g.0).sum();
    let mut all: Vec<Sphere> = got.into_iter().flat_map(|g| g.1).collect();
    all.sort_by_key(|w| w.id);
    let mut whole = part.empty_like();
    whole.sphere_steps = sphere_steps;
    whole.work.verlet.builds = part.work.verlet.builds;
    for w in all {
        w.push_onto(&mut whole);
    }
    Some(whole)
}

/// The spheres' share of ranks' checks: whether every rank's spheres are finite; the
/// first rank's message if not (collective).
pub fn agree(comm: &dyn Comm, mine: Result<(), String>) -> Result<(), String> {
    let all: Vec<Option<String>> = gather_all(comm, &mine.err());
    match all.into_iter().flatten().next() {
        Some(m) => Err(m),
        None => Ok(()),
    }
}

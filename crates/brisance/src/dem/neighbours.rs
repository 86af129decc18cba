//! Sphere pairs come from a Verlet list: each sphere has a skin, and its candidates are the
//! spheres whose centres were nearer than the pair's contact distance (the two radii and the
//! reach of the law) plus both skins when the list was built, found through the cells of
//! cells.rs, of the largest contact distance plus twice the common skin. The list is rebuilt
//! when a sphere has moved by its skin since (or the spheres, their order or the contact
//! distance changed), so that every pair nearer than its contact distance is always in it;
//! the contact pass then tests the candidates' distances exactly as it would test the cells'
//! spheres. The common skin is half the list's skin (below); a sphere that moved fast since
//! the last build gets a skin of `FAST_STEPS` steps of its motion instead, so that a few
//! spheres thrown by a blast do not rebuild the whole list every step or two.
//!
//! What the search finds depends only on the positions (the cut-off is a distance test), not
//! on the sphere order, the grid, the skin or the thread count.

use super::cells::Cells;
use crate::geometry::Vec3;
use rayon::prelude::*;

/// The skin of the Verlet list, as a fraction of the contact distance: at least this,
/// grown by `SKIN_GROWTH` up to `MAX_SKIN_FRACTION` while the lists last fewer than
/// `SHORT_LIST` steps (sand thrown by a blast), shrunk back while they last more than
/// `LONG_LIST` (a pile at rest). A larger skin lists more candidates and rebuilds less
/// often; the contacts found do not depend on it.
pub const SKIN_FRACTION: f64 = 0.1;
const MAX_SKIN_FRACTION: f64 = 0.5;
const SKIN_GROWTH: f64 = 1.5;
const SHORT_LIST: u64 = 5;
const LONG_LIST: u64 = 50;
/// Steps of its mean motion since the last build that a fast sphere's own skin holds.
const FAST_STEPS: f64 = 32.0;
/// Largest own skin, in contact distances (a sphere flung faster rebuilds more often).
const MAX_OWN_SKIN: f64 = 4.0;

/// The Verlet list: its state and the candidates of every sphere (sorted by the
/// partners' ids).
#[derive(Debug, Default, Clone)]
pub struct Verlet {
    /// Cells of edge `size + skin` over the positions of the build.
    pub cells: Cells,
    /// Positions, ids and radii of the spheres at the build.
    pub x_ref: Vec<Vec3>,
    pub id_ref: Vec<u64>,
    pub radius_ref: Vec<f64>,
    /// Largest contact distance and skin of the build, m (the common skin of a sphere is half
    /// of it).
    pub size: f64,
    pub skin: f64,
    /// The gap the law acts across, m: the contact distance of a pair is its two radii and
    /// this (a polydisperse sand's pairs of small spheres list fewer candidates apart).
    pub reach: f64,
    /// Each sphere's own skin at the build where larger than the common one, as (index, skin),
    /// ascending by index.
    pub fast: Vec<(u32, f64)>,
    /// The spheres from this index on are ghosts (under ranks, `ranks.rs`): copies of other
    /// ranks' spheres, listed only with the rank's own.
    pub owned: usize,
    /// False: rebuild at the next contact pass.
    pub valid: bool,
    /// Builds since the part was made (or loaded).
    pub builds: u64,
    /// Step of the last sort into cell order.
    pub last_sort: Option<u64>,
    /// The candidates of sphere `i` are `nbr[start[i]..start[i + 1]]`, sorted by the
    /// partner's id (the order the contact pass sums in: its sort per step then finds them
    /// in order).
    pub start: Vec<u32>,
    pub nbr: Vec<u32>,
    /// Where sphere `i`'s partners of larger id begin in its list (`own[i]..start[i + 1]`):
    /// the pairs it owns and evaluates (`pass.rs`).
    pub own: Vec<u32>,
    /// The pairs are numbered owner by owner, in the order of the owner's list: sphere `i`
    /// owns pairs `pair_start[i]..pair_start[i + 1]` (the half list, in which the contact
    /// pass keeps each pair's result).
    pub pair_start: Vec<u32>,
    /// For each place `c` in the lists (sphere `i`'s candidate `j`), the number of the pair
    /// (`i`, `j`), whichever of the two owns it: the lists are symmetric, and the partner
    /// reads the owner's result from there.
    pub pair_of: Vec<u32>,
    /// Per-chunk scratch of the build.
    parts: Vec<(Vec<u32>, Vec<u32>)>,
    /// The skin fraction of the last build (0 before the first) and the contact passes
    /// since.
    fraction: f64,
    pub since_build: u64,
}

/// Spheres per chunk of the parallel list build (the lists do not depend on it).
const LIST_CHUNK: usize = 256;

/// `v` cut into one part per `chunk` consecutive spheres, for lists in which sphere `i`
/// has the items `start[i]..start[i + 1]` of `v` (`start` has one entry per sphere and one
/// more): the parts the chunks write in parallel.
pub(super) fn split_by_start<'a, T>(
    mut v: &'a mut [T],
    start: &[u32],
    chunk: usize,
) -> Vec<&'a mut [T]> {
    let n = start.len() - 1;
    let mut parts = Vec::with_capacity(n.div_ceil(chunk));
    for lo in (0..n).step_by(chunk) {
        let hi = n.min(lo + chunk);
        let (here, rest) = v.split_at_mut((start[hi] - start[lo]) as usize);
        parts.push(here);
        v = rest;
    }
    parts
}

impl Verlet {
    /// Whether the list no longer holds every pair nearer than its contact distance, for the
    /// largest contact distance `size` and the law's gap `reach` (conservatively: a sphere
    /// moved by almost half the skin, or anything else changed; a sphere keeps its radius
    /// while it keeps its id).
    pub fn stale(&self, x: &[Vec3], id: &[u64], size: f64, reach: f64) -> bool {
        if !self.valid
            || x.len() != self.x_ref.len()
            || id.len() != x.len()
            || size > self.size
            || reach > self.reach
        {
            return true;
        }
        // a margin of 0.1% of the skin against the rounding of the distances
        let lim = 0.5 * self.skin * 0.999;
        let lim2 = lim * lim;
        let moved = |k: usize| {
            let (a, b) = (x[k], self.x_ref[k]);
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        };
        let fast_out = self.fast.iter().any(|&(k, s)| {
            let lim = s * 0.999;
            let d2 = moved(k as usize);
            d2.is_nan() || d2 >= lim * lim
        });
        fast_out
            || (0..x.len())
                .into_par_iter()
                .zip(id.par_iter().zip(self.id_ref.par_iter()))
                .with_min_len(4096)
                .any(|(k, (i, j))| {
                    let d2 = moved(k);
                    // (a NaN position rebuilds too)
                    i != j || d2.is_nan() || (d2 >= lim2 && !self.is_fast(k))
                })
    }

    /// Whether sphere `k` has its own skin.
    fn is_fast(&self, k: usize) -> bool {
        self.fast
            .binary_search_by_key(&(k as u32), |&(i, _)| i)
            .is_ok()
    }

    /// The own skin of each sphere at `x` (ids `id`) for the next build (after
    /// [`Verlet::begin_build`]), 0 for the common skin: half the list's skin, or, for a
    /// sphere whose mean motion since the last build (matched by id if the spheres were
    /// reordered) would take it further in `FAST_STEPS` steps, that motion, up to
    /// `MAX_OWN_SKIN` contact distances. A sphere not in the last build gets the common one.
    pub fn sphere_skins(&self, x: &[Vec3], id: &[u64]) -> Vec<f64> {
        let mut skins = vec![0.0; x.len()];
        if !self.valid || self.since_build == 0 {
            return skins;
        }
        // the positions at the last build, in the present order (the DEM's sort may have
        // reordered the spheres since)
        let reordered = id != self.id_ref;
        let mut old: Vec<(u64, Vec3)> = vec![];
        if reordered {
            old = self
                .id_ref
                .iter()
                .copied()
                .zip(self.x_ref.iter().copied())
                .collect();
            old.sort_unstable_by_key(|&(i, _)| i);
        }
        let common = 0.5 * self.skin;
        let per_step = FAST_STEPS / self.since_build as f64;
        for (k, a) in x.iter().enumerate() {
            let b = if reordered {
                match old.binary_search_by_key(&id[k], |&(i, _)| i) {
                    Ok(p) => old[p].1,
                    Err(_) => continue,
                }
            } else {
                self.x_ref[k]
            };
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let s = per_step * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if s > common {
                skins[k] = s.min(MAX_OWN_SKIN * self.size);
            }
        }
        skins
    }

    /// The own skins of the next build, one per sphere (0: the common skin).
    pub fn set_skins(&mut self, skins: &[f64]) {
        self.fast.clear();
        self.fast.extend(
            skins
                .iter()
                .enumerate()
                .filter(|&(_, &s)| s > 0.0)
                .map(|(k, &s)| (k as u32, s)),
        );
    }

    /// Record a build at positions `x` of spheres of radii `radius` for the largest contact
    /// distance `size`, of which `reach` is the law's gap, the spheres binned in cells of edge
    /// `size + skin` (the candidates are then gathered chunk by chunk).
    pub fn rebuild(&mut self, x: &[Vec3], id: &[u64], radius: &[f64], size: f64, reach: f64) {
        self.begin_build(size, reach);
        let skins = self.sphere_skins(x, id);
        self.set_skins(&skins);
        self.build(x, id, radius, x.len());
    }

    /// The skin of the next build, for the largest contact distance `size` and the law's
    /// gap `reach`: grown while the lists last short, shrunk while they last long.
    pub fn begin_build(&mut self, size: f64, reach: f64) {
        self.fraction = if self.fraction == 0.0 {
            SKIN_FRACTION
        } else if self.since_build < SHORT_LIST {
            (self.fraction * SKIN_GROWTH).min(MAX_SKIN_FRACTION)
        } else if self.since_build > LONG_LIST {
            (self.fraction / SKIN_GROWTH).max(SKIN_FRACTION)
        } else {
            self.fraction
        };
        self.skin = self.fraction * size;
        self.size = size;
        self.reach = reach;
    }

    /// The build itself (after [`Verlet::begin_build`] and the own skins), the spheres from
    /// `owned` on being ghosts.
    pub fn build(&mut self, x: &[Vec3], id: &[u64], radius: &[f64], owned: usize) {
        self.since_build = 0;
        self.owned = owned;
        self.cells.build(x, self.size + self.skin);
        self.x_ref.clear();
        self.x_ref.extend_from_slice(x);
        self.id_ref.clear();
        self.id_ref.extend_from_slice(id);
        self.radius_ref.clear();
        self.radius_ref.extend_from_slice(radius);
        self.valid = true;
        self.builds += 1;
        self.build_lists(id);
    }

    /// The candidate lists of all spheres (see `start`, `nbr`), from the cells of the build.
    fn build_lists(&mut self, id: &[u64]) {
        let n = self.x_ref.len();
        let nch = n.div_ceil(LIST_CHUNK);
        let mut parts = std::mem::take(&mut self.parts);
        if parts.len() < nch {
            parts.resize_with(nch, Default::default);
        }
        {
            let this = &*self;
            parts[..nch]
                .par_iter_mut()
                .enumerate()
                .for_each(|(k, (st, it))| {
                    let lo = k * LIST_CHUNK;
                    let hi = n.min(lo + LIST_CHUNK);
                    this.candidates(lo, hi, st, it);
                    // ids are unique: the order within a sphere's list is fixed
                    for m in 0..hi - lo {
                        it[st[m] as usize..st[m + 1] as usize]
                            .sort_unstable_by_key(|&j| id[j as usize]);
                    }
                });
        }
        self.start.clear();
        self.nbr.clear();
        self.start.push(0);
        for (st, it) in &parts[..nch] {
            let base = self.nbr.len() as u32;
            self.start.extend(st[1..].iter().map(|&a| a + base));
            self.nbr.extend_from_slice(it);
        }
        self.parts = parts;
        if !self.fast.is_empty() {
            self.add_fast_partners(id);
        }
        self.build_own(id);
        self.build_pairs(id);
    }

    /// `own` of the current lists.
    fn build_own(&mut self, id: &[u64]) {
        let n = self.start.len() - 1;
        let (start, nbr) = (&self.start, &self.nbr);
        self.own.clear();
        self.own
            .par_extend((0..n).into_par_iter().with_min_len(LIST_CHUNK).map(|i| {
                let (a, b) = (start[i] as usize, start[i + 1] as usize);
                start[i] + nbr[a..b].partition_point(|&k| id[k as usize] < id[i]) as u32
            }));
    }

    /// `pair_start` and `pair_of` of the current lists (after `own`).
    fn build_pairs(&mut self, id: &[u64]) {
        let n = self.start.len() - 1;
        self.pair_start.clear();
        self.pair_start.push(0);
        let mut total = 0;
        for i in 0..n {
            total += self.start[i + 1] - self.own[i];
            self.pair_start.push(total);
        }
        let (start, nbr, own, pair_start) = (&self.start, &self.nbr, &self.own, &self.pair_start);
        self.pair_of.clear();
        self.pair_of.resize(nbr.len(), 0);
        let parts = split_by_start(&mut self.pair_of, start, LIST_CHUNK);
        parts.into_par_iter().enumerate().for_each(|(k, out)| {
            let (lo, hi) = (k * LIST_CHUNK, n.min((k + 1) * LIST_CHUNK));
            let base = start[lo] as usize;
            for i in lo..hi {
                let (a, o, b) = (start[i] as usize, own[i] as usize, start[i + 1] as usize);
                for c in a..o {
                    // a partner of smaller id: the pair is its, at `i`'s place in its list
                    let j = nbr[c] as usize;
                    let list = &nbr[own[j] as usize..start[j + 1] as usize];
                    let p = list
                        .binary_search_by_key(&id[i], |&k| id[k as usize])
                        .expect("the Verlet lists are symmetric");
                    out[c - base] = pair_start[j] + p as u32;
                }
                for c in o..b {
                    out[c - base] = pair_start[i] + (c - o) as u32;
                }
            }
        });
    }

    /// A fast sphere's wide search found partners whose own search (narrower) may not have
    /// found it: give each of them the fast sphere too, keeping every list sorted by id and
    /// without repeats.
    fn add_fast_partners(&mut self, id: &[u64]) {
        let mut extra: Vec<(u32, u32)> = vec![];
        for &(i, _) in &self.fast {
            let (a, b) = (
                self.start[i as usize] as usize,
                self.start[i as usize + 1] as usize,
            );
            extra.extend(self.nbr[a..b].iter().map(|&j| (j, i)));
        }
        extra.sort_unstable_by_key(|&(j, _)| j);
        let n = self.start.len() - 1;
        let mut start = Vec::with_capacity(n + 1);
        let mut nbr = Vec::with_capacity(self.nbr.len() + extra.len());
        start.push(0u32);
        let mut merged: Vec<u32> = vec![];
        let mut e = 0;
        for k in 0..n {
            let own = &self.nbr[self.start[k] as usize..self.start[k + 1] as usize];
            let e0 = e;
            while e < extra.len() && extra[e].0 as usize == k {
                e += 1;
            }
            if e == e0 {
                nbr.extend_from_slice(own);
            } else {
                merged.clear();
                merged.extend_from_slice(own);
                merged.extend(extra[e0..e].iter().map(|&(_, i)| i));
                merged.sort_unstable_by_key(|&j| id[j as usize]);
                merged.dedup();
                nbr.extend_from_slice(&merged);
            }
            start.push(nbr.len() as u32);
        }
        self.start = start;
        self.nbr = nbr;
    }

    /// Sphere `k`'s skin: its own, or the common one.
    fn skin_of(&self, k: usize) -> f64 {
        match self.fast.binary_search_by_key(&(k as u32), |&(i, _)| i) {
            Ok(p) => self.fast[p].1,
            Err(_) => 0.5 * self.skin,
        }
    }

    /// The candidates of spheres `lo..hi` (every other sphere nearer than the pair's contact
    /// distance plus the skin at the build): those of sphere `lo + m` are
    /// `items[start[m]..start[m + 1]]`, in cell order.
    pub fn candidates(&self, lo: usize, hi: usize, start: &mut Vec<u32>, items: &mut Vec<u32>) {
        let (x, radius) = (&self.x_ref, &self.radius_ref);
        start.clear();
        items.clear();
        start.push(0);
        let mut runs = [(0u32, 0u32); 9];
        for i in lo..hi {
            let xi = x[i];
            if self.is_fast(i) {
                self.wide_candidates(i, items);
                start.push(items.len() as u32);
                continue;
            }
            let near = radius[i] + self.reach + self.skin;
            let m = self
                .cells
                .neighbour_runs(self.cells.cell[i] as usize, &mut runs);
            for &(a, b) in &runs[..m] {
                for &j in &self.cells.items[a as usize..b as usize] {
                    // (two ghosts: the pair of other ranks)
                    if i >= self.owned && j as usize >= self.owned {
                        continue;
                    }
                    let xj = x[j as usize];
                    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
                    let cut = near + radius[j as usize];
                    if j as usize != i && d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut {
                        items.push(j);
                    }
                }
            }
            start.push(items.len() as u32);
        }
    }

    /// The candidates of a fast sphere `i`: every sphere nearer than the pair's contact
    /// distance plus both skins, searched over the cells within the largest contact distance
    /// plus twice its own skin (a partner with a larger skin finds `i` from its side).
    fn wide_candidates(&self, i: usize, items: &mut Vec<u32>) {
        let x = &self.x_ref;
        let xi = x[i];
        let si = self.skin_of(i);
        let reach = self.size + 2.0 * si;
        let g = self.cells.grid.as_ref().expect("cells built");
        let (c0, c1) = g.cell_range(
            [xi[0] - reach, xi[1] - reach, xi[2] - reach],
            [xi[0] + reach, xi[1] + reach, xi[2] + reach],
        );
        for kk in c0[2]..=c1[2] {
            for jj in c0[1]..=c1[1] {
                let row = (kk * g.n[1] + jj) * g.n[0];
                let (a, b) = (
                    self.cells.start[row + c0[0]],
                    self.cells.start[row + c1[0] + 1],
                );
                for &j in &self.cells.items[a as usize..b as usize] {
                    if j as usize == i || (i >= self.owned && j as usize >= self.owned) {
                        continue;
                    }
                    let xj = x[j as usize];
                    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
                    let cut = self.radius_ref[i]
                        + self.radius_ref[j as usize]
                        + self.reach
                        + si
                        + self.skin_of(j as usize);
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut {
                        items.push(j);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spheres at rest, a few of them thrown through the rest at different speeds, some
    /// reordered on the way: after every step at which the list is not stale, every pair
    /// nearer than the contact distance is among the candidates of both spheres, and the
    /// thrown spheres' own skins keep the list from being rebuilt every step or two.
    #[test]
    fn the_verlet_list_holds_every_close_pair_with_fast_spheres() {
        let size = 0.011;
        let mut x = vec![];
        let mut id = vec![];
        for i in 0..6 {
            for j in 0..6 {
                for k in 0..6 {
                    x.push([i as f64 * 0.01, j as f64 * 0.01, k as f64 * 0.01]);
                    id.push(id.len() as u64);
                }
            }
        }
        let n = x.len();
        // radii from 0.4 to 0.55 of the spacing: the largest contact distance is `size`
        let mut radius: Vec<f64> = (0..n)
            .map(|i| 0.004 + 0.0015 * ((i * 7) % 11) as f64 / 10.0)
            .collect();
        // per-step displacements: three thrown spheres, the rest creeping
        let mut step = vec![[1e-6, -2e-6, 5e-7]; n];
        step[0] = [1.5e-3, 1.1e-3, 0.9e-3];
        step[40] = [-4e-4, 2e-4, 7e-4];
        step[100] = [0.0, 2.5e-3, -1e-4];
        let mut v = Verlet::default();
        let mut builds = 0;
        for t in 0..200 {
            if t == 90 {
                // the DEM's sort: a new order
                x.reverse();
                id.reverse();
                radius.reverse();
                step.reverse();
            }
            v.since_build += 1;
            if v.stale(&x, &id, size, 0.0) {
                v.rebuild(&x, &id, &radius, size, 0.0);
                builds += 1;
            }
            for i in 0..n {
                for j in 0..n {
                    let d = [x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]];
                    let contact = radius[i] + radius[j];
                    if i != j && (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) < contact * contact {
                        let list = &v.nbr[v.start[i] as usize..v.start[i + 1] as usize];
                        assert!(list.contains(&(j as u32)), "t {t}: pair {i}-{j} missing");
                    }
                }
                let list = &v.nbr[v.start[i] as usize..v.start[i + 1] as usize];
                assert!(
                    list.windows(2)
                        .all(|w| id[w[0] as usize] < id[w[1] as usize]),
                    "t {t}: the list of {i} is not sorted by id without repeats"
                );
                // each place names its pair's slot in the half list, which the sphere of
                // smaller id owns, at the place of the other in its list
                for (c, &j) in (v.start[i] as usize..).zip(list) {
                    let j = j as usize;
                    let (owner, other) = if id[i] < id[j] { (i, j) } else { (j, i) };
                    let p = v.pair_of[c] as usize;
                    let first = v.pair_start[owner] as usize;
                    assert!((first..v.pair_start[owner + 1] as usize).contains(&p));
                    let place = v.own[owner] as usize + (p - first);
                    assert_eq!(v.nbr[place] as usize, other, "t {t}: pair {i}-{j}");
                }
            }
            for (p, s) in x.iter_mut().zip(&step) {
                for k in 0..3 {
                    p[k] += s[k];
                }
            }
        }
        // with one common skin the fastest sphere (2.5 mm a step against half a skin of
        // at most 2.75 mm) would rebuild about every step
        assert!(builds < 40, "{builds} builds in 200 steps");
    }
}

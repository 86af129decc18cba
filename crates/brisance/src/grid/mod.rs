//! The one spatial grid of the model: uniform cells over the particle domain. Gas
//! particles are kept sorted in cell order (counting sort every step), so that a cell's
//! particles are contiguous in memory; DEM spheres will use the same cells for contacts.

use crate::geometry::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Grid {
    pub origin: Vec3,
    pub n: [usize; 3],
    pub h: Vec3,
    /// `1 / h`: the cell ranges of boxes multiply by it (the gas drift finds one for every
    /// particle path near a surface, and a division costs several multiplications).
    inv_h: Vec3,
}

impl Grid {
    /// Cells of edge close to `size` that tile the box `lo..hi` exactly.
    pub fn new(lo: Vec3, hi: Vec3, size: f64) -> Grid {
        let mut n = [1usize; 3];
        let mut h = [0.0; 3];
        for k in 0..3 {
            let l = hi[k] - lo[k];
            n[k] = ((l / size).round() as usize).max(1);
            h[k] = l / n[k] as f64;
        }
        Grid::with_cells(lo, n, h)
    }

    /// The grid of `n` cells of edge `h` from `origin`.
    pub fn with_cells(origin: Vec3, n: [usize; 3], h: Vec3) -> Grid {
        Grid {
            origin,
            n,
            h,
            inv_h: h.map(|e| 1.0 / e),
        }
    }

    pub fn cell_count(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    pub fn cell_volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    pub fn min_edge(&self) -> f64 {
        self.h[0].min(self.h[1]).min(self.h[2])
    }

    #[inline]
    pub fn cell_of(&self, x: Vec3) -> usize {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - self.origin[k]) / self.h[k]) as isize;
            c[k] = f.clamp(0, self.n[k] as isize - 1) as usize;
        }
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    /// Cell coordinates of the cells a box `lo..hi` touches (clamped to the grid). The cell
    /// of a coordinate is monotone in it, which is what the cell lists need: two boxes that
    /// overlap share a cell. For a point within rounding of a cell face it can be the
    /// neighbour of `cell_of`'s cell; every search that mixes the two pads its boxes by far
    /// more (D58).
    #[inline]
    pub fn cell_range(&self, lo: Vec3, hi: Vec3) -> ([usize; 3], [usize; 3]) {
        let mut a = [0usize; 3];
        let mut b = [0usize; 3];
        for k in 0..3 {
            let last = self.n[k] as isize - 1;
            // truncation, as `cell_of`: it differs from the floor only below zero, where
            // both clamp to cell 0 (and `floor` is a call into libm on the baseline x86-64
            // target, which the gas drift made several million times a step)
            let f = (lo[k] - self.origin[k]) * self.inv_h[k];
            let g = (hi[k] - self.origin[k]) * self.inv_h[k];
            a[k] = (f as isize).clamp(0, last) as usize;
            b[k] = (g as isize).clamp(0, last) as usize;
        }
        (a, b)
    }

    /// Box of cell `c`, padded by a millionth of a cell so that a surface on a cell
    /// boundary is listed in both cells.
    pub fn cell_box(&self, c: usize) -> (Vec3, Vec3) {
        let lo = self.corner(c);
        let mut a = lo;
        let mut b = lo;
        for k in 0..3 {
            let pad = 1e-6 * self.h[k];
            a[k] -= pad;
            b[k] += self.h[k] + pad;
        }
        (a, b)
    }

    /// Lower corner of cell `c`.
    pub fn corner(&self, c: usize) -> Vec3 {
        let i = c % self.n[0];
        let j = (c / self.n[0]) % self.n[1];
        let k = c / (self.n[0] * self.n[1]);
        [
            self.origin[0] + i as f64 * self.h[0],
            self.origin[1] + j as f64 * self.h[1],
            self.origin[2] + k as f64 * self.h[2],
        ]
    }
}

/// Particles per chunk of the sort (fixed: the chunking does not depend on the thread count,
/// and the order the sort gives depends neither on the chunking nor on the blocks).
const SORT_CHUNK: usize = 1 << 16;
/// Cells per block of the sort at least; doubled while the blocks would read too much.
const SORT_BLOCK: usize = 1 << 16;
/// Most cell values all blocks together may read in one pass, in particle counts.
const SORT_READS: usize = 4;

/// Buffers of the counting sort, reused every step.
///
/// The sort is a stable counting sort, done in parallel without changing its result: the
/// cells are cut into blocks of consecutive cells, and each block counts, then places, the
/// particles of its own cells in its own part of the permutation. A block finds them by
/// reading, in particle order, the chunks of particles whose cell range meets it. The
/// particles were in cell order at the previous step and have moved less than a cell since,
/// so a chunk meets one or two blocks; the block size is doubled until all blocks together
/// read at most `SORT_READS` times the particle count (one block is the serial sort).
#[derive(Debug, Clone, Default)]
pub struct CellSort {
    pub cell: Vec<u32>,
    /// `start[c]..start[c+1]` are the particles of cell `c` after the sort.
    pub start: Vec<u32>,
    order: Vec<u32>,
    fill: Vec<u32>,
    /// Lowest and highest cell of each chunk's kept particles (`lo > hi`: none kept).
    range: Vec<(u32, u32)>,
    /// Kept particles of each block, then the first slot of each block.
    block: Vec<u32>,
}

/// `dst[k] = src[order[k]]`: one column of a structure of arrays put in the order a sort
/// returned (in parallel: gathering the columns is most of a sort's memory traffic).
pub fn gather<T: Copy + Default + Send + Sync>(dst: &mut Vec<T>, src: &[T], order: &[u32]) {
    use rayon::prelude::*;
    dst.resize(order.len(), T::default());
    dst.par_iter_mut()
        .zip(order.par_iter())
        .with_min_len(4096)
        .for_each(|(d, &i)| *d = src[i as usize]);
}

/// What the blocks of one sort share: the particles' cells (values `>= nc`: removed), their
/// chunks' cell ranges, the block size.
struct Blocks<'a> {
    cell: &'a [u32],
    range: &'a [(u32, u32)],
    chunk: usize,
    nc: usize,
    size: usize,
}

impl<'a> Blocks<'a> {
    /// Cells of block `j`.
    fn cells(&self, j: usize) -> (usize, usize) {
        (j * self.size, ((j + 1) * self.size).min(self.nc))
    }

    /// The chunks whose cell range meets cells `a..b`, in particle order: (first particle,
    /// cells of its particles).
    fn chunks(&self, a: usize, b: usize) -> impl Iterator<Item = (usize, &'a [u32])> + 'a {
        let chunk = self.chunk;
        self.cell
            .chunks(chunk)
            .zip(self.range)
            .enumerate()
            .filter(move |(_, (_, &(lo, hi)))| lo <= hi && (lo as usize) < b && hi as usize >= a)
            .map(move |(k, (cs, _))| (k * chunk, cs))
    }

    /// Count the particles of block `j`'s cells into `count` (zeroed, one per cell); their sum.
    fn count(&self, j: usize, count: &mut [u32]) -> u32 {
        let (a, b) = self.cells(j);
        let len = b - a;
        for (_, cs) in self.chunks(a, b) {
            for &c in cs {
                let r = (c as usize).wrapping_sub(a);
                if r < len {
                    count[r] += 1;
                }
            }
        }
        count.iter().sum()
    }

    /// Place the particles of blocks `j0..j1` in `out`, their slots (`start[a]..start[b]`,
    /// `a..b` the blocks' cells), in cell order and, within a cell, in particle order; `fill`
    /// (one per cell of the blocks) is scratch. Halves the blocks in parallel.
    fn place(&self, start: &[u32], (j0, j1): (usize, usize), out: &mut [u32], fill: &mut [u32]) {
        if j1 - j0 > 1 {
            let jm = (j0 + j1) / 2;
            let (a, m) = (self.cells(j0).0, self.cells(jm).0);
            let (o0, o1) = out.split_at_mut((start[m] - start[a]) as usize);
            let (f0, f1) = fill.split_at_mut(m - a);
            rayon::join(
                || self.place(start, (j0, jm), o0, f0),
                || self.place(start, (jm, j1), o1, f1),
            );
            return;
        }
        let (a, b) = self.cells(j0);
        let len = b - a;
        for (f, &s) in fill.iter_mut().zip(&start[a..b]) {
            *f = s - start[a];
        }
        for (i0, cs) in self.chunks(a, b) {
            for (i, &c) in cs.iter().enumerate() {
                let r = (c as usize).wrapping_sub(a);
                if r < len {
                    let d = &mut fill[r];
                    out[*d as usize] = (i0 + i) as u32;
                    *d += 1;
                }
            }
        }
    }
}

/// Stable counting sort of the particles by `cell` (values `>= nc`: removed, left out):
/// `start` (length `nc + 1`) gets the first slot of each cell and `order` the particle in each
/// slot. `range` holds the lowest and highest kept cell of each `chunk` particles; `block` is
/// the smallest block size tried; `fill` and `sums` are scratch. The result depends neither
/// on `chunk` nor on `block` nor on the thread count.
#[allow(clippy::too_many_arguments)]
fn counting_sort(
    cell: &[u32],
    nc: usize,
    range: &[(u32, u32)],
    chunk: usize,
    block: usize,
    start: &mut Vec<u32>,
    order: &mut Vec<u32>,
    (fill, sums): (&mut Vec<u32>, &mut Vec<u32>),
) {
    use rayon::prelude::*;
    let n = cell.len();
    // block size: all blocks together read at most SORT_READS * n cell values
    let mut size = block.max(1);
    while size < nc {
        let reads: usize = cell
            .chunks(chunk)
            .zip(range)
            .filter(|(_, &(lo, hi))| lo <= hi)
            .map(|(cs, &(lo, hi))| cs.len() * (hi as usize / size - lo as usize / size + 1))
            .sum();
        if reads <= SORT_READS * n {
            break;
        }
        size *= 2;
    }
    let bl = Blocks {
        cell,
        range,
        chunk,
        nc,
        size: size.min(nc).max(1),
    };
    let nb = nc.div_ceil(bl.size);

    // count, each block its own cells, into start[c + 1]
    start.clear();
    start.resize(nc + 1, 0);
    sums.clear();
    sums.resize(nb, 0);
    start[1..]
        .par_chunks_mut(bl.size)
        .zip(sums.par_iter_mut())
        .enumerate()
        .for_each(|(j, (count, sum))| *sum = bl.count(j, count));
    // exclusive prefix: over the blocks (few, serial), then within each block
    let mut kept = 0u32;
    for s in sums.iter_mut() {
        let x = *s;
        *s = kept;
        kept += x;
    }
    start[1..]
        .par_chunks_mut(bl.size)
        .zip(sums.par_iter())
        .for_each(|(s, &base)| {
            let mut acc = base;
            for x in s {
                acc += *x;
                *x = acc;
            }
        });

    // place, each block its own particles in its own slots
    order.resize(kept as usize, 0);
    fill.resize(nc, 0);
    if nb > 0 {
        bl.place(start, (0, nb), order, fill);
    }
}

impl CellSort {
    /// Order the items at `pos` by cell (stable, so the order is deterministic), leaving out
    /// those whose `tag` is `removed`: afterwards `order()[k]` is the item that goes to
    /// place `k`, and `start[c]..start[c+1]` are the places of cell `c`. Each kind of
    /// particle permutes its own columns with [`gather`].
    pub fn sort(&mut self, grid: &Grid, pos: &[Vec3], tag: &[u8], removed: u8) {
        use rayon::prelude::*;
        let nc = grid.cell_count();
        // cells, and each chunk's range of kept cells
        self.cell.resize(pos.len(), 0);
        self.range.resize(pos.len().div_ceil(SORT_CHUNK), (0, 0));
        self.cell
            .par_chunks_mut(SORT_CHUNK)
            .zip(pos.par_chunks(SORT_CHUNK))
            .zip(tag.par_chunks(SORT_CHUNK))
            .zip(self.range.par_iter_mut())
            .for_each(|(((cs, xs), ss), r)| {
                let (mut lo, mut hi) = (u32::MAX, 0);
                for ((c, x), &s) in cs.iter_mut().zip(xs).zip(ss) {
                    *c = if s == removed {
                        nc as u32
                    } else {
                        let c = grid.cell_of(*x) as u32;
                        lo = lo.min(c);
                        hi = hi.max(c);
                        c
                    };
                }
                *r = (lo, hi);
            });
        self.count(nc);
    }

    /// Order any items by the keys `keys` (values `>= nc` left out), the same stable counting
    /// sort as [`CellSort::sort`]: the spheres of the DEM's cells, the (cell, surface) pairs
    /// of the cell lists, the triangles of the DEM's walls. Afterwards `order()` and `start`
    /// are as after `sort`.
    pub fn sort_keys(&mut self, keys: impl Iterator<Item = u32>, nc: usize) {
        use rayon::prelude::*;
        self.cell.clear();
        self.cell.extend(keys);
        self.range
            .resize(self.cell.len().div_ceil(SORT_CHUNK), (0, 0));
        self.range
            .par_iter_mut()
            .zip(self.cell.par_chunks(SORT_CHUNK))
            .for_each(|(r, ks)| {
                *r = ks
                    .iter()
                    .filter(|&&c| (c as usize) < nc)
                    .fold((u32::MAX, 0), |(lo, hi), &c| (lo.min(c), hi.max(c)));
            });
        self.count(nc);
    }

    /// The counting sort of the keys in `cell`, with each chunk's key range in `range`.
    fn count(&mut self, nc: usize) {
        counting_sort(
            &self.cell,
            nc,
            &self.range,
            SORT_CHUNK,
            SORT_BLOCK,
            &mut self.start,
            &mut self.order,
            (&mut self.fill, &mut self.block),
        );
    }

    /// The permutation of the last sort: the item that goes to each place.
    pub fn order(&self) -> &[u32] {
        &self.order
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gas::{Particles, REMOVED};
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The serial stable counting sort the parallel one must reproduce (the code of the sort
    /// before it was parallel, buffers reused likewise).
    fn serial(
        cell: &[u32],
        nc: usize,
        start: &mut Vec<u32>,
        order: &mut Vec<u32>,
        fill: &mut Vec<u32>,
    ) {
        start.clear();
        start.resize(nc + 2, 0);
        for &c in cell {
            start[c as usize + 1] += 1;
        }
        for c in 0..=nc {
            start[c + 1] += start[c];
        }
        order.resize(start[nc] as usize, 0);
        fill.clear();
        fill.extend_from_slice(&start[..nc]);
        for (i, &c) in cell.iter().enumerate() {
            if c as usize == nc {
                continue;
            }
            let d = fill[c as usize] as usize;
            fill[c as usize] += 1;
            order[d] = i as u32;
        }
        start.truncate(nc + 1);
    }

    fn ranges(cell: &[u32], nc: usize, chunk: usize) -> Vec<(u32, u32)> {
        cell.chunks(chunk)
            .map(|cs| {
                cs.iter()
                    .filter(|&&c| (c as usize) < nc)
                    .fold((u32::MAX, 0), |(lo, hi), &c| (lo.min(c), hi.max(c)))
            })
            .collect()
    }

    #[test]
    fn parallel_counting_sort_is_the_serial_one() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let (mut start, mut order, mut fill, mut sums) = Default::default();
        for &(n, nc, sorted) in &[
            (0usize, 5usize, false),
            (10, 1, false),
            (1000, 37, false),
            (5000, 4000, true),
            (5000, 4000, false),
            (20000, 900, true),
            (3000, 100_000, true),
        ] {
            // in cell order, then moved by a few cells (as after a step), or random; some
            // removed (cell nc)
            let mut cell: Vec<u32> = (0..n)
                .map(|i| {
                    if sorted {
                        let c = (i * nc / n.max(1)) as i64 + rng.gen_range(-3..=3);
                        c.clamp(0, nc as i64 - 1) as u32
                    } else {
                        rng.gen_range(0..nc as u32)
                    }
                })
                .collect();
            for c in cell.iter_mut() {
                if rng.gen::<f64>() < 0.05 {
                    *c = nc as u32;
                }
            }
            let mut want = (vec![], vec![]);
            serial(&cell, nc, &mut want.0, &mut want.1, &mut vec![]);
            for &(chunk, block) in &[(1, 1), (7, 3), (64, 50), (1000, 64), (1 << 16, 1 << 16)] {
                let range = ranges(&cell, nc, chunk);
                counting_sort(
                    &cell,
                    nc,
                    &range,
                    chunk,
                    block,
                    &mut start,
                    &mut order,
                    (&mut fill, &mut sums),
                );
                assert_eq!(
                    start, want.0,
                    "start, n {n} nc {nc} chunk {chunk} block {block}"
                );
                assert_eq!(
                    order, want.1,
                    "order, n {n} nc {nc} chunk {chunk} block {block}"
                );
            }
        }
    }

    /// The sort before it was parallel: serial histogram, prefix and permutation.
    fn sort_serial(sort: &mut CellSort, grid: &Grid, p: &mut Particles, spare: &mut Particles) {
        use rayon::prelude::*;
        let nc = grid.cell_count();
        sort.cell.resize(p.len(), 0);
        sort.cell
            .par_iter_mut()
            .zip(p.pos.par_iter())
            .zip(p.species.par_iter())
            .for_each(|((c, x), &s)| {
                *c = if s == REMOVED {
                    nc as u32
                } else {
                    grid.cell_of(*x) as u32
                }
            });
        serial(
            &sort.cell,
            nc,
            &mut sort.start,
            &mut sort.order,
            &mut sort.fill,
        );
        p.permute(&sort.order, spare);
    }

    fn sort_particles(sort: &mut CellSort, grid: &Grid, p: &mut Particles, spare: &mut Particles) {
        sort.sort(grid, &p.pos, &p.species, REMOVED);
        p.permute(sort.order(), spare);
    }

    fn min_median(t: &mut [f64]) -> (f64, f64) {
        t.sort_by(|a, b| a.partial_cmp(b).unwrap());
        (t[0], t[t.len() / 2])
    }

    /// Time of the sort, the one before (serial histogram, prefix and permutation) and this
    /// one, whole and permutation alone, alternated, on the state of `brisance bench gas
    /// --particles 1000000` after its warm-up, drifted by one step:
    /// `cargo test --release -p brisance --lib sort_timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn sort_timing() {
        use crate::{load_str, Driver, Overrides, Sim};
        use std::time::Instant;
        const FREE_AIR: &str = include_str!("../../../../examples/free_air_tnt_15kg.toml");
        let name = "free_air_tnt_15kg.toml";
        let base = load_str(FREE_AIR, name, &Overrides::default()).unwrap();
        let d = Sim::new(&base).unwrap().model.derived;
        let ov = Overrides {
            set: vec!["output.vtk=false".into(), "run.end_time=1.0".into()],
            resolution: Some(1e6 / (d.n_explosive + d.n_air) as f64),
        };
        let case = load_str(FREE_AIR, name, &ov).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut drv = pool.install(|| Driver::new(&case)).unwrap();
        pool.install(|| {
            drv.start().unwrap();
            while drv.sim.t() < 0.1e-3 {
                drv.step().unwrap();
            }
        });
        let grid = drv.sim.model.grid.clone();
        let nc = grid.cell_count();
        let mut p0 = drv.sim.gas().state.particles.clone();
        let dt = 0.5 * grid.min_edge() / drv.sim.gas().state.v_max;
        for (x, v) in p0.pos.iter_mut().zip(&p0.vel) {
            for k in 0..3 {
                x[k] += v[k] * dt;
            }
        }
        let mut cs = CellSort::default();
        sort_particles(&mut cs, &grid, &mut p0.clone(), &mut Particles::default());
        let (cell, range) = (cs.cell.clone(), cs.range.clone());
        println!("{} particles, {nc} cells, {} chunks", p0.len(), range.len());
        let reps = 25;
        for nt in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(nt)
                .build()
                .unwrap();
            let (mut old, mut new) = (CellSort::default(), CellSort::default());
            let (mut spare_old, mut spare_new) = (Particles::default(), Particles::default());
            let mut t = [vec![], vec![], vec![], vec![]];
            let mut p = [p0.clone(), p0.clone()];
            for _ in 0..reps {
                p[0].clone_from(&p0);
                let c = Instant::now();
                pool.install(|| sort_serial(&mut old, &grid, &mut p[0], &mut spare_old));
                t[0].push(c.elapsed().as_secs_f64());
                p[1].clone_from(&p0);
                let c = Instant::now();
                pool.install(|| sort_particles(&mut new, &grid, &mut p[1], &mut spare_new));
                t[1].push(c.elapsed().as_secs_f64());
                let c = Instant::now();
                serial(&cell, nc, &mut old.start, &mut old.order, &mut old.fill);
                t[2].push(c.elapsed().as_secs_f64());
                let c = Instant::now();
                pool.install(|| {
                    counting_sort(
                        &cell,
                        nc,
                        &range,
                        SORT_CHUNK,
                        SORT_BLOCK,
                        &mut new.start,
                        &mut new.order,
                        (&mut new.fill, &mut new.block),
                    )
                });
                t[3].push(c.elapsed().as_secs_f64());
            }
            assert_eq!((&old.start, &old.order), (&new.start, &new.order));
            let m: Vec<(f64, f64)> = t.iter_mut().map(|t| min_median(t)).collect();
            println!(
                "threads {nt}, s, min / median of {reps}: whole sort: before {:.4} / {:.4}, \
                 after {:.4} / {:.4}; permutation alone: before {:.4} / {:.4}, after {:.4} / {:.4}",
                m[0].0, m[0].1, m[1].0, m[1].1, m[2].0, m[2].1, m[3].0, m[3].1
            );
        }
    }
}

//! The one spatial grid of the model: uniform cells over the particle domain. Gas
//! particles are kept sorted in cell order (counting sort every step), so that a cell's
//! particles are contiguous in memory; DEM spheres will use the same cells for contacts.

use crate::gas::{Particles, REMOVED};
use crate::geometry::Vec3;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Grid {
    pub origin: Vec3,
    pub n: [usize; 3],
    pub h: Vec3,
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
        Grid { origin: lo, n, h }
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

    /// Cell coordinates of the cells a box `lo..hi` touches (clamped to the grid).
    #[inline]
    pub fn cell_range(&self, lo: Vec3, hi: Vec3) -> ([usize; 3], [usize; 3]) {
        let mut a = [0usize; 3];
        let mut b = [0usize; 3];
        for k in 0..3 {
            let last = self.n[k] as isize - 1;
            let f = ((lo[k] - self.origin[k]) / self.h[k]).floor();
            let g = ((hi[k] - self.origin[k]) / self.h[k]).floor();
            a[k] = (f.max(-1.0) as isize).clamp(0, last) as usize;
            b[k] = (g.min(self.n[k] as f64) as isize).clamp(0, last) as usize;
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

/// Buffers of the counting sort, reused every step.
#[derive(Default)]
pub struct CellSort {
    pub cell: Vec<u32>,
    /// `start[c]..start[c+1]` are the particles of cell `c` after the sort.
    pub start: Vec<u32>,
    order: Vec<u32>,
    fill: Vec<u32>,
    spare: Particles,
}

fn gather<T: Copy + Default + Send + Sync>(dst: &mut Vec<T>, src: &[T], order: &[u32]) {
    use rayon::prelude::*;
    dst.resize(order.len(), T::default());
    dst.par_iter_mut()
        .zip(order.par_iter())
        .with_min_len(4096)
        .for_each(|(d, &i)| *d = src[i as usize]);
}

impl CellSort {
    /// Sort `p` by cell (stable, so the order is deterministic) and drop removed particles.
    pub fn sort(&mut self, grid: &Grid, p: &mut Particles) {
        use rayon::prelude::*;
        let nc = grid.cell_count();
        self.cell.resize(p.len(), 0);
        self.cell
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
        self.start.clear();
        self.start.resize(nc + 2, 0);
        for &c in &self.cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..=nc {
            self.start[c + 1] += self.start[c];
        }
        let kept = self.start[nc] as usize;
        // serial: the permutation (stable, so deterministic); parallel: gathering the fields,
        // which is most of the memory traffic
        self.order.resize(kept, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..nc]);
        for (i, &c) in self.cell.iter().enumerate() {
            if c as usize == nc {
                continue;
            }
            let d = self.fill[c as usize] as usize;
            self.fill[c as usize] += 1;
            self.order[d] = i as u32;
        }
        let s = &mut self.spare;
        let order = &self.order;
        gather(&mut s.pos, &p.pos, order);
        gather(&mut s.vel, &p.vel, order);
        gather(&mut s.spin, &p.spin, order);
        gather(&mut s.species, &p.species, order);
        gather(&mut s.id, &p.id, order);
        std::mem::swap(p, s);
        self.start.truncate(nc + 1);
    }
}

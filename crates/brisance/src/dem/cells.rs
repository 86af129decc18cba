//! The cell grid of the neighbour search: a uniform grid over the spheres' bounding box, of
//! cells no smaller than the largest contact distance (largest diameter plus the reach of a
//! liquid bridge), and the sphere indices sorted by cell (the grid's stable counting sort). A sphere's
//! contacts then lie in the 27 cells around its own, three runs of consecutive cells.
//! Triangles of meshes are listed in every cell their bounding box, padded by the largest
//! contact distance, meets, so a sphere looks only at its own cell's list. The Verlet list
//! (neighbours.rs) is built through these cells.

use super::walls::{Wall, WallShape};
use crate::geometry::Vec3;
use crate::grid::{CellSort, Grid};
use rayon::prelude::*;

/// Most cells per sphere (plus a constant); beyond, the cells grow (spheres flung far from
/// the rest would otherwise make the grid as large as the space they span).
const CELLS_PER_SPHERE: usize = 8;

#[derive(Debug, Default, Clone)]
pub struct Cells {
    pub grid: Option<Grid>,
    /// Cell of each sphere.
    pub cell: Vec<u32>,
    /// `start[c]..start[c + 1]`: the spheres of cell `c` in `items`.
    pub start: Vec<u32>,
    /// Sphere indices in cell order, in index order within a cell.
    pub items: Vec<u32>,
    /// `tri_start[c]..tri_start[c + 1]`: the (wall, triangle) pairs listed in cell `c`.
    pub tri_start: Vec<u32>,
    pub tri_items: Vec<(u32, u32)>,
    tri_cells: Vec<(u32, u32, u32)>,
    sort: CellSort,
}

/// A grid of cells of edge at least `size` over the box `lo..hi`, with at most
/// `max_cells` cells.
pub fn grid_over(lo: Vec3, hi: Vec3, size: f64, max_cells: usize) -> Grid {
    let mut size = size;
    loop {
        let mut n = [1usize; 3];
        let mut h = [size; 3];
        for k in 0..3 {
            let l = hi[k] - lo[k];
            if l > size {
                n[k] = ((l / size).floor() as usize).max(1);
                h[k] = l / n[k] as f64;
            }
        }
        if n[0] * n[1] * n[2] <= max_cells {
            return Grid::with_cells(lo, n, h);
        }
        size *= 1.25;
    }
}

impl Cells {
    /// Sort the spheres at `x` into cells of edge at least `size`.
    pub fn build(&mut self, x: &[Vec3], size: f64) {
        let (lo, hi) = x
            .par_iter()
            .with_min_len(4096)
            .fold(
                || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
                |(mut lo, mut hi), p| {
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                    (lo, hi)
                },
            )
            .reduce(
                || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
                |(a, b), (c, d)| {
                    (
                        [a[0].min(c[0]), a[1].min(c[1]), a[2].min(c[2])],
                        [b[0].max(d[0]), b[1].max(d[1]), b[2].max(d[2])],
                    )
                },
            );
        let (lo, hi) = if x.is_empty() {
            ([0.0; 3], [0.0; 3])
        } else {
            (lo, hi)
        };
        let grid = grid_over(lo, hi, size, CELLS_PER_SPHERE * x.len() + 64);
        let nc = grid.cell_count();
        self.cell.resize(x.len(), 0);
        self.cell
            .par_iter_mut()
            .zip(x.par_iter())
            .with_min_len(4096)
            .for_each(|(c, p)| *c = grid.cell_of(*p) as u32);
        self.sort.sort_keys(self.cell.iter().copied(), nc);
        self.start.clear();
        self.start.extend_from_slice(&self.sort.start);
        self.items.clear();
        self.items.extend_from_slice(self.sort.order());
        self.grid = Some(grid);
    }

    /// The three runs of `items` that hold the spheres of the 27 cells around cell `c`
    /// (fewer at the grid's faces), each as a range of `items`, in a fixed order.
    #[inline]
    pub fn neighbour_runs(&self, c: usize, runs: &mut [(u32, u32); 9]) -> usize {
        let g = self.grid.as_ref().expect("cells built");
        let [n0, n1, n2] = g.n;
        let (i, j, k) = (c % n0, (c / n0) % n1, c / (n0 * n1));
        let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n0 - 1));
        let mut m = 0;
        for kk in k.saturating_sub(1)..=(k + 1).min(n2 - 1) {
            for jj in j.saturating_sub(1)..=(j + 1).min(n1 - 1) {
                let row = (kk * n1 + jj) * n0;
                runs[m] = (self.start[row + i0], self.start[row + i1 + 1]);
                m += 1;
            }
        }
        m
    }

    /// List the triangles of the walls' meshes in the cells they may touch: bounding box
    /// padded by `pad` plus the mesh's half thickness.
    pub fn bin_triangles(&mut self, walls: &[Wall], pad: f64) {
        let g = self.grid.as_ref().expect("cells built");
        let nc = g.cell_count();
        self.tri_cells.clear();
        for (w, wall) in walls.iter().enumerate() {
            let WallShape::Mesh(m) = &wall.shape else {
                continue;
            };
            let p = pad + m.half_thickness;
            for (t, tri) in m.tris.iter().enumerate() {
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for &i in tri {
                    let x = m.x[i as usize];
                    for k in 0..3 {
                        lo[k] = lo[k].min(x[k] - p);
                        hi[k] = hi[k].max(x[k] + p);
                    }
                }
                let (a, b) = g.cell_range(lo, hi);
                for kk in a[2]..=b[2] {
                    for jj in a[1]..=b[1] {
                        for ii in a[0]..=b[0] {
                            let c = (kk * g.n[1] + jj) * g.n[0] + ii;
                            self.tri_cells.push((c as u32, w as u32, t as u32));
                        }
                    }
                }
            }
        }
        // stable: within a cell, in (wall, triangle) order
        let cells = self.tri_cells.iter().map(|&(c, _, _)| c);
        self.sort.sort_keys(cells, nc);
        self.tri_start.clear();
        self.tri_start.extend_from_slice(&self.sort.start);
        self.tri_items.clear();
        let tri_cells = &self.tri_cells;
        self.tri_items.extend(
            self.sort
                .order()
                .iter()
                .map(|&k| (tri_cells[k as usize].1, tri_cells[k as usize].2)),
        );
    }

    /// The (wall, triangle) pairs listed in cell `c` (none before `bin_triangles`).
    #[inline]
    pub fn triangles(&self, c: usize) -> &[(u32, u32)] {
        if self.tri_start.len() <= c + 1 {
            return &[];
        }
        &self.tri_items[self.tri_start[c] as usize..self.tri_start[c + 1] as usize]
    }

    /// Forget the triangle lists (no meshes).
    pub fn clear_triangles(&mut self) {
        self.tri_start.clear();
        self.tri_items.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_no_smaller_than_asked_and_sort_is_stable() {
        let g = grid_over([0.0; 3], [2.6, 1.0, 0.0], 1.0, 1000);
        assert_eq!(g.n, [2, 1, 1]);
        assert!(g.h.iter().all(|&h| h >= 1.0));
        let g = grid_over([0.0; 3], [100.0; 3], 1.0, 1000);
        assert!(g.cell_count() <= 1000 && g.h[0] >= 1.0);
        let cell = [3u32, 1, 3, 0, 1, 3];
        let mut sort = CellSort::default();
        sort.sort_keys(cell.into_iter(), 4);
        assert_eq!(sort.start, vec![0, 1, 3, 3, 6]);
        assert_eq!(sort.order(), &[3, 1, 4, 0, 2, 5]);
        // keys beyond the count are left out
        sort.sort_keys([2, 9, 0, 2].into_iter(), 3);
        assert_eq!(sort.start, vec![0, 1, 1, 3]);
        assert_eq!(sort.order(), &[2, 0, 3]);
    }

    #[test]
    fn every_close_pair_is_in_the_runs() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let x: Vec<Vec3> = (0..600)
            .map(|_| {
                [
                    rng.gen::<f64>(),
                    rng.gen::<f64>() * 0.5,
                    rng.gen::<f64>() * 0.2,
                ]
            })
            .collect();
        let cut = 0.07;
        let mut cells = Cells::default();
        cells.build(&x, cut);
        let mut runs = [(0, 0); 9];
        for i in 0..x.len() {
            let m = cells.neighbour_runs(cells.cell[i] as usize, &mut runs);
            let mut found: Vec<u32> = runs[..m]
                .iter()
                .flat_map(|&(a, b)| cells.items[a as usize..b as usize].iter().copied())
                .filter(|&j| j as usize != i)
                .collect();
            found.sort();
            for j in 0..x.len() {
                let d = crate::geometry::norm(crate::geometry::sub(x[i], x[j]));
                if j != i && d < cut {
                    assert!(found.binary_search(&(j as u32)).is_ok(), "{i} {j}");
                }
            }
        }
    }
}

//! What a packing is, measured from its spheres alone: the packing fraction in the whole soil
//! volume and in horizontal slabs, the mean coordination number and the radii. `brisance
//! pack` prints it for the packing it made, `brisance pack --measure FILE` for a packing file.

use crate::case::{Case, Dem};
use crate::dem::cells::Cells;
use crate::fixed::Fixed;
use crate::geometry::{dot, sub, Vec3};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Slabs in the packing profile.
const PROFILE_SLABS: usize = 10;

#[derive(Debug, Clone)]
pub struct PackingStatistics {
    pub spheres: usize,
    /// Sphere volume inside the soil box over the soil volume (the box less the cavity).
    pub packing_fraction: f64,
    /// Mean number of spheres a sphere touches (overlaps), over all spheres.
    pub coordination: f64,
    /// The same over the spheres whose centres lie two largest diameters or more inside
    /// every face of the soil box, away from the walls' and the surface's looser layers.
    pub coordination_inner: f64,
    /// Mean, standard deviation, least and largest of the radii, m.
    pub radius: [f64; 4],
    /// The packing fraction in horizontal slabs of the soil box, bottom to top: (lower
    /// face, upper face, fraction), the slab's cavity left out. It shows whether the box is
    /// packed evenly or denser at the bottom.
    pub profile: Vec<(f64, f64, f64)>,
}

/// Measure the spheres at `x` of radii `radius` in the case's soil box.
pub fn statistics(case: &Case, d: &Dem, x: &[Vec3], radius: &[f64]) -> PackingStatistics {
    let n = x.len();
    let volume = crate::sim::setup::soil::soil_volume(case, d);
    // sums in fixed point, here and below: the same for any order of the spheres
    let sphere_volume = radius
        .iter()
        .map(|r| 4.0 / 3.0 * PI * r.powi(3))
        .sum::<Fixed>()
        .to_f64();
    let mean = radius.iter().copied().sum::<Fixed>().to_f64() / n.max(1) as f64;
    let var = radius
        .iter()
        .map(|r| (r - mean).powi(2))
        .sum::<Fixed>()
        .to_f64()
        / n.max(1) as f64;
    let (least, largest) = radius
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    let contacts = contacts_per_sphere(x, radius);
    let inset = 4.0 * largest;
    let s = &d.soil;
    let inner: Vec<usize> = (0..n)
        .filter(|&i| (0..3).all(|k| x[i][k] > s.min[k] + inset && x[i][k] < s.max[k] - inset))
        .collect();
    let mean_of = |set: &mut dyn Iterator<Item = usize>, count: usize| {
        set.map(|i| contacts[i] as f64).sum::<f64>() / count.max(1) as f64
    };
    PackingStatistics {
        spheres: n,
        packing_fraction: sphere_volume / volume,
        coordination: mean_of(&mut (0..n), n),
        coordination_inner: mean_of(&mut inner.iter().copied(), inner.len()),
        radius: [mean, var.sqrt(), least, largest],
        profile: profile(case, d, x, radius),
    }
}

/// How many spheres each sphere overlaps.
fn contacts_per_sphere(x: &[Vec3], radius: &[f64]) -> Vec<u32> {
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    let mut cells = Cells::default();
    cells.build(x, 2.0 * r_max);
    (0..x.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let mut k = 0;
            overlaps(&cells, x, radius, i, |_, _, _| k += 1);
            k
        })
        .collect()
}

/// Call `f(j, x_i - x_j, overlap)` for every sphere `j` that sphere `i` overlaps, in cell
/// order (`cells` built over `x` with cells of at least the largest diameter).
pub(super) fn overlaps(
    cells: &Cells,
    x: &[Vec3],
    radius: &[f64],
    i: usize,
    mut f: impl FnMut(usize, Vec3, f64),
) {
    let mut runs = [(0, 0); 9];
    let m = cells.neighbour_runs(cells.cell[i] as usize, &mut runs);
    for &(a, b) in &runs[..m] {
        for &j in &cells.items[a as usize..b as usize] {
            let j = j as usize;
            if j == i {
                continue;
            }
            let dx = sub(x[i], x[j]);
            let reach = radius[i] + radius[j];
            let d2 = dot(dx, dx);
            if d2 < reach * reach {
                f(j, dx, reach - d2.sqrt());
            }
        }
    }
}

/// Volume of the sphere (centre height `c`, radius `r`) between the heights `z1` < `z2`.
fn sphere_slice(c: f64, r: f64, z1: f64, z2: f64) -> f64 {
    let (a, b) = (z1.max(c - r), z2.min(c + r));
    if a >= b {
        return 0.0;
    }
    PI * (r * r * (b - a) - ((b - c).powi(3) - (a - c).powi(3)) / 3.0)
}

/// Packing fraction per slab (see `PackingStatistics::profile`). The cavity's volume in each
/// slab is counted on a grid of cells 1/500 of the soil box's smallest edge wide (a
/// relative error of order 1e-3 in the volume of a charge a quarter of the box wide).
fn profile(case: &Case, d: &Dem, x: &[Vec3], radius: &[f64]) -> Vec<(f64, f64, f64)> {
    let s = &d.soil;
    let dz = (s.max[2] - s.min[2]) / PROFILE_SLABS as f64;
    let cell = (0..3)
        .map(|k| s.max[k] - s.min[k])
        .fold(f64::INFINITY, f64::min)
        / 500.0;
    let n: Vec<usize> = (0..3)
        .map(|k| (((s.max[k] - s.min[k]) / cell).ceil() as usize).max(1))
        .collect();
    let h: Vec<f64> = (0..3)
        .map(|k| (s.max[k] - s.min[k]) / n[k] as f64)
        .collect();
    let mut cavity = [0.0; PROFILE_SLABS];
    if !case.charges.is_empty() {
        for kz in 0..n[2] {
            let z = s.min[2] + (kz as f64 + 0.5) * h[2];
            let slab = (((z - s.min[2]) / dz) as usize).min(PROFILE_SLABS - 1);
            for ky in 0..n[1] {
                for kx in 0..n[0] {
                    let p = [
                        s.min[0] + (kx as f64 + 0.5) * h[0],
                        s.min[1] + (ky as f64 + 0.5) * h[1],
                        z,
                    ];
                    if case.charges.iter().any(|c| c.geometry.contains(p)) {
                        cavity[slab] += h[0] * h[1] * h[2];
                    }
                }
            }
        }
    }
    let area = (s.max[0] - s.min[0]) * (s.max[1] - s.min[1]);
    (0..PROFILE_SLABS)
        .map(|j| {
            let (z1, z2) = (s.min[2] + j as f64 * dz, s.min[2] + (j + 1) as f64 * dz);
            let v = (0..x.len())
                .map(|i| sphere_slice(x[i][2], radius[i], z1, z2))
                .sum::<Fixed>()
                .to_f64();
            (z1, z2, v / (area * dz - cavity[j]))
        })
        .collect()
}

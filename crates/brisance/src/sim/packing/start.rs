//! The spheres' start before the deposition: drawn at random in a column over the soil box,
//! then pushed apart until none overlaps another.

use super::statistics::overlaps;
use crate::case::{Case, Dem};
use crate::dem::cells::Cells;
use crate::geometry::{add, norm, scale, Vec3};
use crate::part::soil::DemBody;
use crate::rng::{stream, Stream};
use rand::Rng;
use rayon::prelude::*;

/// Packing fraction of the random start the spheres fall from: dense enough that the fall
/// is short, loose enough that pushing the random draw apart takes few passes and leaves
/// room to rearrange.
pub(super) const START_PACKING_FRACTION: f64 = 0.5;

/// Bound on the passes of `push_apart`.
const PUSH_PASSES: usize = 2000;

/// The spheres of the deposition, `count` of them, at random in the column over the soil
/// box up to the height `top`, none in or touching a charge, then pushed apart until none
/// overlaps another or a wall (see `push_apart`): a random start with no spring energy
/// and no order a lattice would leave. Returns the passes `push_apart` made, or an error
/// if it left an overlap deeper than 1% of a radius (the deposition would fling those
/// spheres apart, and out of the box).
pub(super) fn place_spheres(
    case: &Case,
    d: &Dem,
    body: &mut DemBody,
    count: usize,
    top: f64,
) -> Result<usize, String> {
    let soil = &d.soil;
    let (r, s) = (d.radius, d.radius_spread);
    let margin = r * (1.0 + s);
    let lo = soil.min;
    let hi = [soil.max[0], soil.max[1], top];
    let touches_charge =
        |x: Vec3, reach: f64| case.charges.iter().any(|c| c.geometry.distance(x) < reach);
    // the move that takes a sphere of radius `ri` at `x` off the charges: along the
    // gradient of the distance to each charge it is nearer than `ri` to, by the difference
    let off_charges = |x: Vec3, ri: f64| {
        let mut mv = [0.0; 3];
        for c in &case.charges {
            let g = &c.geometry;
            let gap = g.distance(x);
            if gap >= ri || gap <= 0.0 {
                continue;
            }
            let h = 1e-6 * ri;
            let grad = [0, 1, 2].map(|k| {
                let (mut a, mut b) = (x, x);
                a[k] += h;
                b[k] -= h;
                (g.distance(a) - g.distance(b)) / (2.0 * h)
            });
            let n = norm(grad);
            if n > 0.0 {
                mv = add(mv, scale(grad, (ri - gap) / n));
            }
        }
        mv
    };
    let (mut x, mut radius) = (Vec::with_capacity(count), Vec::with_capacity(count));
    let mut k = 0u64;
    while x.len() < count {
        let mut rng = stream(case.run.seed, Stream::Packing, k, 0);
        k += 1;
        let p: Vec3 = [0, 1, 2].map(|c| rng.gen_range(lo[c] + margin..hi[c] - margin));
        if touches_charge(p, margin) {
            continue;
        }
        x.push(p);
        radius.push(r * (1.0 + rng.gen_range(-s..=s)));
    }
    let (passes, deepest) = push_apart(&mut x, &radius, (lo, hi), &off_charges);
    if deepest > 1e-2 {
        return Err(format!(
            "pack: the random start could not be pushed apart: after {passes} passes two \
             spheres still overlap by {deepest:.3} of a radius (too many spheres beside the \
             charges for the column?)"
        ));
    }
    for (p, rad) in x.into_iter().zip(radius) {
        body.part.add_sphere(p, [0.0; 3], rad);
    }
    Ok(passes)
}

/// Push overlapping spheres apart, each by half of every overlap it has, along the line of
/// centres, and back inside the box `lo..hi` by its overlap with a face (the top face
/// included), and off the obstacles by the move `obstacles(x, r)` gives (the charges).
/// Repeated until no overlap is deeper than 1e-3 of the smaller radius, or `PUSH_PASSES`
/// passes: the passes made and the deepest overlap left, in smaller radii. Every sphere's move is the sum over its neighbours in cell order,
/// from the positions of the pass before: the same for any thread count.
fn push_apart(
    x: &mut [Vec3],
    radius: &[f64],
    (lo, hi): (Vec3, Vec3),
    obstacles: &(dyn Fn(Vec3, f64) -> Vec3 + Sync),
) -> (usize, f64) {
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    let mut cells = Cells::default();
    let mut moves = vec![[0.0; 3]; x.len()];
    for pass in 0..PUSH_PASSES {
        cells.build(x, 2.0 * r_max);
        let deepest = moves
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .map(|(i, m)| {
                let (xi, ri) = (x[i], radius[i]);
                let mut mv = [0.0; 3];
                let mut deepest: f64 = 0.0;
                overlaps(&cells, x, radius, i, |j, dx, overlap| {
                    let dist = ri + radius[j] - overlap;
                    // coincident centres part along z, the lower index downwards
                    let n = if dist > 0.0 {
                        scale(dx, 1.0 / dist)
                    } else {
                        [0.0, 0.0, if i < j { -1.0 } else { 1.0 }]
                    };
                    mv = add(mv, scale(n, 0.5 * overlap));
                    deepest = deepest.max(overlap / ri.min(radius[j]));
                });
                let off = obstacles(xi, ri);
                if off != [0.0; 3] {
                    mv = add(mv, off);
                    deepest = deepest.max(norm(off) / ri);
                }
                for c in 0..3 {
                    let below = lo[c] - (xi[c] - ri);
                    let above = (xi[c] + ri) - hi[c];
                    if below > 0.0 {
                        mv[c] += below;
                        deepest = deepest.max(below / ri);
                    } else if above > 0.0 {
                        mv[c] -= above;
                        deepest = deepest.max(above / ri);
                    }
                }
                *m = mv;
                deepest
            })
            .reduce(|| 0.0, f64::max);
        if deepest < 1e-3 || pass + 1 == PUSH_PASSES {
            return (pass, deepest);
        }
        x.par_iter_mut()
            .zip(moves.par_iter())
            .for_each(|(p, m)| *p = add(*p, *m));
    }
    unreachable!("the last pass returns")
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// 3,000 spheres of 1 mm +- 10% drawn at random at a packing fraction of 0.5 in a
    /// 20 x 20 mm column (a Poisson draw: each overlaps about four others), pushed apart.
    fn drawn() -> (Vec<Vec3>, Vec<f64>, (Vec3, Vec3)) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let radius: Vec<f64> = (0..3000).map(|_| 1e-3 * rng.gen_range(0.9..=1.1)).collect();
        let volume: f64 = radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        let hi = [0.02, 0.02, volume / 0.5 / (0.02 * 0.02)];
        let x = (0..3000)
            .map(|_| [0, 1, 2].map(|c| rng.gen_range(1.1e-3..hi[c] - 1.1e-3)))
            .collect();
        (x, radius, ([0.0; 3], hi))
    }

    /// No overlap deeper than 1e-3 of the smaller radius is left (the stop criterion; the
    /// draw starts with overlaps of up to whole radii), every sphere inside the box to the
    /// same depth, and the result is bit for bit the same on one thread and on two.
    #[test]
    fn pushed_apart_no_sphere_overlaps_and_any_thread_count_agrees() {
        let run = |threads: usize| {
            let (mut x, radius, faces) = drawn();
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| push_apart(&mut x, &radius, faces, &|_, _| [0.0; 3]).0);
            (x, radius, faces)
        };
        let (x, radius, (lo, hi)) = run(1);
        let mut cells = Cells::default();
        cells.build(&x, 2.2e-3);
        let mut deepest: f64 = 0.0;
        for i in 0..x.len() {
            overlaps(&cells, &x, &radius, i, |j, _, overlap| {
                deepest = deepest.max(overlap / radius[i].min(radius[j]));
            });
            for c in 0..3 {
                let out = (lo[c] - (x[i][c] - radius[i])).max(x[i][c] + radius[i] - hi[c]);
                deepest = deepest.max(out / radius[i]);
            }
        }
        assert!(deepest < 1e-3, "deepest overlap {deepest:.3e} of a radius");
        assert_eq!(x, run(2).0);
    }
}

//! Initial gas state: air at rest in Maxwell-Boltzmann equilibrium, explosive particles
//! waiting for the burn front (docs/physics.md sections 3 and 4).

use super::{Particles, Pending, Species};
use crate::geometry::{dot, sub, Shape, Vec3};
use crate::rng::{stream, Stream};
use rand::Rng as _;
use rand_distr::{Distribution, Gamma, StandardNormal};

/// Uniform random point in `lo..hi` satisfying `accept`, from particle `i`'s own stream.
pub fn sample_point(
    seed: u64,
    purpose: Stream,
    group: u64,
    i: u64,
    lo: Vec3,
    hi: Vec3,
    accept: &dyn Fn(Vec3) -> bool,
) -> Option<Vec3> {
    let mut rng = stream(seed, purpose, group, i);
    for _ in 0..100_000 {
        let x = [
            lo[0] + (hi[0] - lo[0]) * rng.gen::<f64>(),
            lo[1] + (hi[1] - lo[1]) * rng.gen::<f64>(),
            lo[2] + (hi[2] - lo[2]) * rng.gen::<f64>(),
        ];
        if accept(x) {
            return Some(x);
        }
    }
    None
}

/// Seed `n` air particles of species `s` with total internal energy `energy`: positions
/// uniform in the admissible region, velocities Maxwellian with the sample mean removed and
/// rescaled to the exact translational share xi*E, spins Gamma(f_s/2) rescaled to (1-xi)*E.
#[allow(clippy::too_many_arguments)] // the seeding's inputs; a struct would only rename them
pub fn seed_air(
    p: &mut Particles,
    seed: u64,
    species_index: u8,
    sp: &Species,
    n: usize,
    energy: f64,
    lo: Vec3,
    hi: Vec3,
    accept: &(dyn Fn(Vec3) -> bool + Sync),
    first_id: u64,
) -> Result<(), String> {
    use rayon::prelude::*;
    let sigma = ((sp.gamma - 1.0) * energy / (n as f64 * sp.mass)).sqrt();
    let gamma = (sp.spin_dof > 0.0)
        .then(|| Gamma::new(0.5 * sp.spin_dof, sp.mass * sigma * sigma).unwrap());
    let drawn: Vec<Option<(Vec3, Vec3, f64)>> = (0..n as u64)
        .into_par_iter()
        .map(|i| {
            let x = sample_point(
                seed,
                Stream::AirSeeding,
                species_index as u64,
                i,
                lo,
                hi,
                accept,
            )?;
            let mut rng = stream(seed, Stream::AirSeeding, 1000 + species_index as u64, i);
            let v = [
                sigma * rng.sample::<f64, _>(StandardNormal),
                sigma * rng.sample::<f64, _>(StandardNormal),
                sigma * rng.sample::<f64, _>(StandardNormal),
            ];
            let e = gamma.as_ref().map_or(0.0, |g| g.sample(&mut rng));
            Some((x, v, e))
        })
        .collect();
    let start = p.len();
    for (k, d) in drawn.into_iter().enumerate() {
        let (x, v, e) = d.ok_or(
            "could not place an air particle: the air region has (almost) no admissible volume",
        )?;
        p.push(x, v, e, species_index, first_id + k as u64);
    }
    // exact totals
    let range = start..p.len();
    let mut mean = [0.0; 3];
    for v in &p.vel[range.clone()] {
        for k in 0..3 {
            mean[k] += v[k];
        }
    }
    for m in mean.iter_mut() {
        *m /= n as f64;
    }
    let mut et = 0.0;
    let mut es = 0.0;
    for i in range.clone() {
        for (c, m) in p.vel[i].iter_mut().zip(&mean) {
            *c -= m;
        }
        et += 0.5 * sp.mass * dot(p.vel[i], p.vel[i]);
        es += p.spin[i];
    }
    let ft = (sp.xi * energy / et).sqrt();
    let fs = if es > 0.0 {
        (1.0 - sp.xi) * energy / es
    } else {
        0.0
    };
    for i in range {
        for k in 0..3 {
            p.vel[i][k] *= ft;
        }
        p.spin[i] *= fs;
    }
    Ok(())
}

/// Seed `n` explosive particles uniformly in the charge, each with its activation time from
/// the nearest detonation point at the detonation velocity.
#[allow(clippy::too_many_arguments)]
pub fn seed_charge(
    seed: u64,
    charge_index: u64,
    species_index: u8,
    shape: &Shape,
    n: usize,
    points: &[Vec3],
    t_det: f64,
    velocity: f64,
    lo: Vec3,
    hi: Vec3,
    accept: &(dyn Fn(Vec3) -> bool + Sync),
    first_id: u64,
) -> Result<Vec<Pending>, String> {
    use rayon::prelude::*;
    let out: Vec<Option<Pending>> = (0..n as u64)
        .into_par_iter()
        .map(|i| {
            let x = sample_point(seed, Stream::ChargeSeeding, charge_index, i, lo, hi, &|x| {
                shape.contains(x) && accept(x)
            })?;
            let t = points
                .iter()
                .map(|p| {
                    let d = sub(x, *p);
                    dot(d, d).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            Some(Pending {
                pos: x,
                activation_time: t_det + t / velocity,
                species: species_index,
                id: first_id + i,
            })
        })
        .collect();
    out.into_iter()
        .map(|p| {
            p.ok_or_else(|| "could not place an explosive particle inside the charge".to_string())
        })
        .collect()
}

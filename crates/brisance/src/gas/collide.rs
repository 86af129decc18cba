//! Gas-gas collisions: partners are chosen within collision cells (no-time-counter
//! selection, Bird 1994), scattered elastically and isotropically in the centre-of-mass
//! frame (hard spheres), then the translational-spin exchange of the chosen rule is
//! applied. Products keep their co-volume through the consistent-Boltzmann displacement
//! (Alexander, Garcia & Alder 1995) with an Enskog factor that targets Noble-Abel.
//! Why this design and what it was measured against: docs/gas-model.md.

use super::Species;
use crate::fixed::Fixed;
use crate::geometry::Vec3;
use crate::rng::Rng;
use rand::Rng as _;
use rand_distr::{Distribution, Gamma};

/// The translational-spin exchange rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exchange {
    /// PBM: serial Larsen-Borgnakke in the centre-of-mass frame, relaxation number Z.
    LarsenBorgnakke { inverse_z: f64 },
    /// CPM-A: each partner's laboratory energy re-split to its equilibrium fraction xi.
    CpmParticle,
    /// CPM-B: the pair's relative + spin energy re-split to the equilibrium means.
    CpmPair,
}

/// Everything a cell's collisions need that is the same for all cells in a step.
pub struct CollisionRules<'a> {
    pub species: &'a [Species],
    /// Gamma(f_s/2) samplers per species (None for monatomic species).
    pub spin_gamma: Vec<Option<Gamma<f64>>>,
    pub gamma2: Gamma<f64>,
    pub exchange: Exchange,
    pub dt: f64,
    pub cell_volume: f64,
    pub cell_size: Vec3,
    pub subcell_target: usize,
}

impl<'a> CollisionRules<'a> {
    pub fn new(
        species: &'a [Species],
        exchange: Exchange,
        dt: f64,
        cell_size: Vec3,
        subcell_target: usize,
    ) -> Self {
        CollisionRules {
            species,
            spin_gamma: species
                .iter()
                .map(|s| (s.spin_dof > 0.0).then(|| Gamma::new(0.5 * s.spin_dof, 1.0).unwrap()))
                .collect(),
            gamma2: Gamma::new(2.0, 1.0).unwrap(),
            exchange,
            dt,
            cell_volume: cell_size[0] * cell_size[1] * cell_size[2],
            cell_size,
            subcell_target,
        }
    }
}

/// Relative speeds beyond this many thermal speeds `sqrt(kT/m)` (with all of a group's
/// energy counted as translational) are treated as this fast in the selection; in an
/// equilibrium gas that is beyond 5 standard deviations of the relative speed. The count of
/// such candidates is reported as `saturated_candidates` in summary.json.
const G_BOUND: f64 = 7.0;

/// Mutable view of the particles of one or more consecutive cells.
pub struct CellParticles<'p> {
    pub pos: &'p mut [Vec3],
    pub vel: &'p mut [Vec3],
    pub spin: &'p mut [f64],
    pub species: &'p [u8],
}

/// Reusable buffers of a worker (no allocation in the step loop).
#[derive(Default)]
pub struct Scratch {
    order: Vec<u32>,
    sub: Vec<u32>,
    counts: Vec<u32>,
    fill: Vec<u32>,
}

#[derive(Default, Clone, Copy)]
pub struct CellTally {
    pub collisions: u64,
    pub candidates: u64,
    /// Candidates whose rate exceeded the group's bound (accepted with probability 1).
    pub saturated: u64,
    /// Sum over co-volume particles in groups of four or more of their collision frequency
    /// (1/s), and their count: the mean sets the collision limit of the step. A mean, not the
    /// largest group's value, which Poisson-noisy small groups would dominate. In fixed
    /// point: the same bits however the cells are split among blocks, threads and ranks
    /// (decision D67; it was a float sum in the grid's block order, D52).
    pub dense_collision_sum: Fixed,
    pub dense_particles: u64,
    /// Sum over collisions of the momentum moved times the distance it moved (J): the
    /// collisional part of `3 p V` per unit time when divided by the step.
    pub virial: Fixed,
}

impl CellTally {
    pub fn add(&mut self, t: &CellTally) {
        self.collisions += t.collisions;
        self.candidates += t.candidates;
        self.saturated += t.saturated;
        self.dense_collision_sum += t.dense_collision_sum;
        self.dense_particles += t.dense_particles;
        self.virial += t.virial;
    }
}

#[inline]
fn random_unit(rng: &mut Rng) -> Vec3 {
    let z: f64 = 2.0 * rng.gen::<f64>() - 1.0;
    let phi: f64 = std::f64::consts::TAU * rng.gen::<f64>();
    let r = (1.0 - z * z).max(0.0).sqrt();
    [r * phi.cos(), r * phi.sin(), z]
}

/// Collide the particles of one cell with lower corner `origin`. `chi` is the cell's Enskog
/// factor for same-species pairs with co-volume (from the smoothed local excluded fraction,
/// see `excluded_fraction`). `admissible(from, to)` says whether a displaced position is still
/// inside the gas and reached without crossing a surface (the displacement is skipped otherwise).
#[allow(clippy::too_many_arguments)]
pub fn collide_cell(
    rules: &CollisionRules,
    p: &mut CellParticles,
    origin: Vec3,
    chi: f64,
    rng: &mut Rng,
    scratch: &mut Scratch,
    admissible: &dyn Fn(Vec3, Vec3) -> bool,
) -> CellTally {
    let n = p.pos.len();
    let mut tally = CellTally::default();
    if n < 2 {
        return tally;
    }
    // Sub-cells: split a crowded cell so that partners are near neighbours.
    let k = if n > rules.subcell_target {
        ((n as f64 / rules.subcell_target as f64).cbrt().ceil() as usize).max(1)
    } else {
        1
    };
    scratch.order.clear();
    if k == 1 {
        scratch.order.extend(0..n as u32);
        tally = collide_group(
            rules,
            p,
            &scratch.order,
            rules.cell_volume,
            chi,
            rng,
            admissible,
        );
        return tally;
    }
    let nsub = k * k * k;
    scratch.sub.clear();
    scratch.counts.clear();
    scratch.counts.resize(nsub + 1, 0);
    let inv = [
        k as f64 / rules.cell_size[0],
        k as f64 / rules.cell_size[1],
        k as f64 / rules.cell_size[2],
    ];
    for x in p.pos.iter() {
        let mut idx = [0usize; 3];
        for a in 0..3 {
            idx[a] = (((x[a] - origin[a]) * inv[a]) as isize).clamp(0, k as isize - 1) as usize;
        }
        let s = (idx[2] * k + idx[1]) * k + idx[0];
        scratch.sub.push(s as u32);
        scratch.counts[s + 1] += 1;
    }
    for s in 0..nsub {
        scratch.counts[s + 1] += scratch.counts[s];
    }
    scratch.order.resize(n, 0);
    scratch.fill.clear();
    scratch.fill.extend_from_slice(&scratch.counts);
    for (i, &s) in scratch.sub.iter().enumerate() {
        scratch.order[scratch.fill[s as usize] as usize] = i as u32;
        scratch.fill[s as usize] += 1;
    }
    let vsub = rules.cell_volume / nsub as f64;
    for s in 0..nsub {
        let (a, b) = (scratch.counts[s] as usize, scratch.counts[s + 1] as usize);
        if b - a >= 2 {
            tally.add(&collide_group(
                rules,
                p,
                &scratch.order[a..b],
                vsub,
                chi,
                rng,
                admissible,
            ));
        }
    }
    tally
}

/// No-time-counter collisions among the particles `idx` sharing the volume `volume`.
fn collide_group(
    rules: &CollisionRules,
    p: &mut CellParticles,
    idx: &[u32],
    volume: f64,
    chi: f64,
    rng: &mut Rng,
    admissible: &dyn Fn(Vec3, Vec3) -> bool,
) -> CellTally {
    let n = idx.len();
    // Upper bound of sigma * g * chi over the pairs present. The bound on g must not depend
    // on how the group's energy is shared out, only on what collisions conserve (momentum and
    // energy of the group): a candidate count that follows the instantaneous fastest particle
    // gives states with an outlier more exchanges, and the equilibrium drifts (measured:
    // translational fraction of air 0.6038 instead of 0.6, docs/gas-model.md). From the
    // group's energy E in its centre-of-mass frame (spin included, since the exchange can
    // move it into translation): rigorously g <= sqrt(4E/m_min); for larger groups the
    // Maxwellian bound G_BOUND sqrt(2E/(3 n m_min)) is tighter and exceeded only in the far tail.
    let mut mean = [0.0; 3];
    let mut mass = 0.0;
    let mut mmin = f64::INFINITY;
    let mut dmax = 0.0f64;
    let mut chimax = 1.0f64;
    for &i in idx {
        let v = p.vel[i as usize];
        let s = p.species[i as usize] as usize;
        let m = rules.species[s].mass;
        mean = [mean[0] + m * v[0], mean[1] + m * v[1], mean[2] + m * v[2]];
        mass += m;
        mmin = mmin.min(m);
        dmax = dmax.max(rules.species[s].diameter);
        if rules.species[s].co_volume > 0.0 {
            chimax = chi;
        }
    }
    mean = [mean[0] / mass, mean[1] / mass, mean[2] / mass];
    let mut energy = 0.0f64;
    let mut dense_n = 0usize;
    let mut dense_et = 0.0f64;
    let mut dense_sp = 0usize;
    for &i in idx {
        let i = i as usize;
        let v = p.vel[i];
        let d = [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]];
        let sp = p.species[i] as usize;
        let m = rules.species[sp].mass;
        let et = 0.5 * m * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        energy += et + p.spin[i];
        if rules.species[sp].co_volume > 0.0 {
            dense_n += 1;
            dense_et += et;
            dense_sp = sp;
        }
    }
    // collision frequency of the co-volume particles, nu = n sigma <g> chi, which the step
    // must resolve for the displacement to carry their co-volume pressure (docs/gas-model.md)
    let mut tally = CellTally::default();
    if dense_n >= 4 {
        let sp = &rules.species[dense_sp];
        let kt = 2.0 * dense_et / (3.0 * dense_n as f64);
        let g_mean = 4.0 * (kt / (std::f64::consts::PI * sp.mass)).sqrt();
        let nu = (dense_n - 1) as f64 / volume
            * std::f64::consts::PI
            * sp.diameter
            * sp.diameter
            * g_mean
            * chi;
        tally.dense_collision_sum = Fixed::from_f64(dense_n as f64 * nu);
        tally.dense_particles = dense_n as u64;
    }
    let gmax = (4.0 * energy / mmin)
        .sqrt()
        .min(G_BOUND * (2.0 * energy / (3.0 * n as f64 * mmin)).sqrt());
    let sigma_max = std::f64::consts::PI * dmax * dmax;
    let w = sigma_max * gmax * chimax;
    if w <= 0.0 {
        return tally;
    }
    let expected = 0.5 * n as f64 * (n as f64 - 1.0) * w * rules.dt / volume;
    let ncand = (expected + rng.gen::<f64>()) as u64;
    tally.candidates = ncand;
    for _ in 0..ncand {
        let a = rng.gen_range(0..n);
        let mut b = rng.gen_range(0..n - 1);
        if b >= a {
            b += 1;
        }
        let (i, j) = (idx[a] as usize, idx[b] as usize);
        let (si, sj) = (p.species[i] as usize, p.species[j] as usize);
        let vi = p.vel[i];
        let vj = p.vel[j];
        let g = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
        let gmag = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let d = 0.5 * (rules.species[si].diameter + rules.species[sj].diameter);
        let same_dense = si == sj && rules.species[si].co_volume > 0.0;
        let chi_ij = if same_dense { chi } else { 1.0 };
        let rate = std::f64::consts::PI * d * d * gmag * chi_ij;
        tally.saturated += (rate > w) as u64;
        if rng.gen::<f64>() * w >= rate {
            continue;
        }
        tally.collisions += 1;
        let (xi0, xj0, vi0) = (p.pos[i], p.pos[j], p.vel[i]);
        collide_pair(rules, p, i, j, gmag, rng);
        if same_dense {
            displace(rules, p, i, j, g, admissible);
        }
        // collisional virial: momentum moved across the partners' separation and by jumps
        let (mi, mj) = (rules.species[si].mass, rules.species[sj].mass);
        let (vi, vj) = (p.vel[i], p.vel[j]);
        let mut w = 0.0;
        for a in 0..3 {
            w += (xi0[a] - xj0[a]) * mi * (vi[a] - vi0[a]);
            w += (p.pos[i][a] - xi0[a]) * mi * vi[a] + (p.pos[j][a] - xj0[a]) * mj * vj[a];
        }
        tally.virial += w;
    }
    tally
}

/// Elastic isotropic scattering followed by the exchange rule. Conserves momentum and
/// energy exactly (CPM-A conserves each particle's energy but not momentum).
#[inline]
fn collide_pair(
    rules: &CollisionRules,
    p: &mut CellParticles,
    i: usize,
    j: usize,
    gmag: f64,
    rng: &mut Rng,
) {
    let (si, sj) = (p.species[i] as usize, p.species[j] as usize);
    let (spi, spj) = (&rules.species[si], &rules.species[sj]);
    let (mi, mj) = (spi.mass, spj.mass);
    let m = mi + mj;
    let mu = mi * mj / m;
    let vi = p.vel[i];
    let vj = p.vel[j];
    let vcm = [
        (mi * vi[0] + mj * vj[0]) / m,
        (mi * vi[1] + mj * vj[1]) / m,
        (mi * vi[2] + mj * vj[2]) / m,
    ];
    let dir = random_unit(rng);
    let mut gnew = gmag;
    match rules.exchange {
        Exchange::LarsenBorgnakke { inverse_z } => {
            let mut ed = 0.5 * mu * gmag * gmag;
            let first_i = rng.gen::<bool>();
            for &k in if first_i { &[0usize, 1] } else { &[1usize, 0] } {
                let (idx, s) = if k == 0 { (i, si) } else { (j, sj) };
                let Some(gs) = &rules.spin_gamma[s] else {
                    continue;
                };
                if inverse_z < 1.0 && rng.gen::<f64>() >= inverse_z {
                    continue;
                }
                ed += p.spin[idx];
                let x = gs.sample(rng);
                let y = rules.gamma2.sample(rng);
                let e_spin = ed * x / (x + y);
                p.spin[idx] = e_spin;
                ed -= e_spin;
            }
            gnew = (2.0 * ed.max(0.0) / mu).sqrt();
        }
        Exchange::CpmPair => {
            let fsum = spi.spin_dof + spj.spin_dof;
            if fsum > 0.0 {
                let ec = 0.5 * mu * gmag * gmag + p.spin[i] + p.spin[j];
                let alpha = 2.0 / (2.0 + 0.5 * fsum);
                let er = alpha * ec;
                p.spin[i] = spi.spin_dof / fsum * (1.0 - alpha) * ec;
                p.spin[j] = spj.spin_dof / fsum * (1.0 - alpha) * ec;
                gnew = (2.0 * er / mu).sqrt();
            }
        }
        Exchange::CpmParticle => {}
    }
    let gp = [dir[0] * gnew, dir[1] * gnew, dir[2] * gnew];
    p.vel[i] = [
        vcm[0] + mj / m * gp[0],
        vcm[1] + mj / m * gp[1],
        vcm[2] + mj / m * gp[2],
    ];
    p.vel[j] = [
        vcm[0] - mi / m * gp[0],
        vcm[1] - mi / m * gp[1],
        vcm[2] - mi / m * gp[2],
    ];
    if rules.exchange == Exchange::CpmParticle {
        for (idx, sp) in [(i, spi), (j, spj)] {
            let v = p.vel[idx];
            let et = 0.5 * sp.mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            let eps = et + p.spin[idx];
            let target = sp.xi * eps;
            p.spin[idx] = eps - target;
            if et > 0.0 {
                let f = (target / et).sqrt();
                p.vel[idx] = [v[0] * f, v[1] * f, v[2] * f];
            } else {
                let u = random_unit(rng);
                let s = (2.0 * target / sp.mass).sqrt();
                p.vel[idx] = [u[0] * s, u[1] * s, u[2] * s];
            }
        }
    }
}

/// Consistent-Boltzmann displacement (Alexander, Garcia & Alder 1995): move each partner
/// by the collision diameter along the change of its own velocity, so that the momentum
/// flux of the jump equals the collisional virial of hard spheres of that diameter
/// (sigma m g_n per collision for equal masses: the jumps carry the partners'
/// post-collision momenta, whose difference projected on the apse line is g_n, so each must
/// jump the full diameter). This adds the co-volume pressure without geometric contact
/// detection. (A variant that also subtracts the momentum the exchange moves across the
/// partners' separation in the cell was measured and not kept: docs/gas-model.md.)
#[inline]
fn displace(
    rules: &CollisionRules,
    p: &mut CellParticles,
    i: usize,
    j: usize,
    g_before: Vec3,
    admissible: &dyn Fn(Vec3, Vec3) -> bool,
) {
    let vi = p.vel[i];
    let vj = p.vel[j];
    let g_after = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
    let dg = [
        g_after[0] - g_before[0],
        g_after[1] - g_before[1],
        g_after[2] - g_before[2],
    ];
    let l = (dg[0] * dg[0] + dg[1] * dg[1] + dg[2] * dg[2]).sqrt();
    if l == 0.0 {
        return;
    }
    let (si, sj) = (p.species[i] as usize, p.species[j] as usize);
    let (mi, mj) = (rules.species[si].mass, rules.species[sj].mass);
    let a = 0.5 * (rules.species[si].displacement + rules.species[sj].displacement) / l;
    let (fi, fj) = (2.0 * a * mj / (mi + mj), 2.0 * a * mi / (mi + mj));
    let xi = p.pos[i];
    let xj = p.pos[j];
    let ni = [xi[0] + fi * dg[0], xi[1] + fi * dg[1], xi[2] + fi * dg[2]];
    let nj = [xj[0] - fj * dg[0], xj[1] - fj * dg[1], xj[2] - fj * dg[2]];
    if admissible(xi, ni) && admissible(xj, nj) {
        p.pos[i] = ni;
        p.pos[j] = nj;
    }
}

/// Where the excluded fraction of a rank's cells meets the other ranks: `halo` fills in the
/// cells next to this rank's from theirs, and `region` is the box of cells to compute,
/// `lo <= i < hi` on each axis (the whole grid in one process).
pub struct ExcludedRegion<'a> {
    pub halo: &'a mut dyn FnMut(&mut [f64]),
    pub region: ([usize; 3], [usize; 3]),
}

/// Local excluded-volume fraction `eta = sum_s b_s rho_s / rho0_s` of every cell, averaged
/// over the 3x3x3 block of cells around it (separably, within the domain). The Enskog factor
/// 1/(1 - eta) is strongly non-linear, so it must not be taken from a single cell's particle
/// count: with a few particles per cell that count is Poisson-noisy, and the cells where
/// collisions happen (two or more particles) would read a biased-high density.
///
/// The average needs the cells around each one: under several ranks, `around.halo` fills in
/// the single cells' fractions of the cells next to this rank's own before it is taken. Only
/// the cells of `around.region` (the whole grid, or a rank's block grown by one cell) are
/// computed; a cell of it whose 3x3x3 block lies inside it gets its average
/// exactly, the cells of its outer layer do not, and the others keep what they held.
#[allow(clippy::too_many_arguments)]
pub fn excluded_fraction(
    species: &[Species],
    cell_species: &[u8],
    start: &[u32],
    n: [usize; 3],
    cell_volume: f64,
    eta: &mut Vec<f64>,
    tmp: &mut Vec<f64>,
    around: ExcludedRegion,
) {
    let ExcludedRegion {
        halo,
        region: (lo, hi),
    } = around;
    use rayon::prelude::*;
    let nc = n[0] * n[1] * n[2];
    let weight: Vec<f64> = species
        .iter()
        .map(|s| {
            if s.co_volume > 0.0 {
                s.co_volume * s.mass / (s.reference_density * cell_volume)
            } else {
                0.0
            }
        })
        .collect();
    eta.resize(nc, 0.0);
    tmp.resize(nc, 0.0);
    let slab = n[0] * n[1];
    // each cell of the region, in z slabs run in parallel: f(cell, its value)
    let over_region = |v: &mut [f64], f: &(dyn Fn(usize) -> f64 + Sync)| {
        v.par_chunks_mut(slab)
            .enumerate()
            .filter(|(k, _)| (lo[2]..hi[2]).contains(k))
            .for_each(|(k, plane)| {
                for j in lo[1]..hi[1] {
                    for i in lo[0]..hi[0] {
                        let at = j * n[0] + i;
                        plane[at] = f(k * slab + at);
                    }
                }
            });
    };
    over_region(eta, &|c| {
        cell_species[start[c] as usize..start[c + 1] as usize]
            .iter()
            .map(|&s| weight[s as usize])
            .sum()
    });
    halo(eta);
    let stride = [1, n[0], slab];
    for axis in 0..3 {
        let src = &*eta;
        over_region(tmp, &|c| {
            let i = (c / stride[axis]) % n[axis];
            let mut sum = src[c];
            let mut k = 1.0;
            if i > 0 {
                sum += src[c - stride[axis]];
                k += 1.0;
            }
            if i + 1 < n[axis] {
                sum += src[c + stride[axis]];
                k += 1.0;
            }
            sum / k
        });
        std::mem::swap(eta, tmp);
    }
}

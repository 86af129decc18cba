//! `brisance repose`: the angle of repose of a poured pile of a soil preset's spheres, the
//! usual calibration check of a DEM sand (docs/dem-model.md, "Angle of repose").
//!
//! A narrow stream of spheres is poured from a low height onto a rough floor until the
//! requested number has been released; the pile is then left until its kinetic energy has
//! fallen to a small fraction of its peak, and the angle is read from the surface profile:
//! in each azimuthal sector, the top of the highest sphere in radial bins one diameter
//! wide, fitted by a straight line over the middle of the slope.
//!
//! The floor is a layer of fixed spheres of the same size distribution and contact law,
//! on a jittered hexagonal lattice. A flat floor lets the lowest spheres roll outwards under
//! the pile's weight, so the measured angle would be the floor's as much as the sand's;
//! glued particles are the usual rough base of repose tests, physical and numerical (a bumpy
//! bottom of fixed particles, as in Luding's heap simulations; Zhou et al. 2001 show how
//! strongly the angle depends on what the lowest spheres can do). The DEM part has no fixed
//! spheres, so a floor sphere is given a mass and moment of inertia `FIXED_MASS_FACTOR`
//! times its own and upward kicks that cancel its weight: it moves by well under
//! a micrometre over a pour, and acts on the pile with the sphere-sphere law.

mod fit;

pub use fit::{fit_angle, AngleFit, SectorFit};

use crate::dem::{
    preset, ContactModel, DemPart, LinearStiffness, Normal, Rolling, Tangential, Wall,
};
use crate::geometry::Vec3;
use crate::rng::{stream, Stream};
use rand::Rng;
use std::f64::consts::PI;

/// Mass and inertia factor of the floor spheres: a pile's weight on one floor sphere
/// (tens of grain weights) then accelerates it by about 1e-7 m/s^2.
pub const FIXED_MASS_FACTOR: f64 = 1e9;
/// Packing fraction assumed to size the floor for the pile (typical of a poured pile).
const PILE_PACKING_FRACTION: f64 = 0.6;
/// The floor reaches past the radius a pile of this angle would have (a lower angle
/// would reach the floor's edge, which the report flags).
const FLOOR_SIZING_ANGLE_DEG: f64 = 20.0;

/// What to pour and how to measure it.
#[derive(Debug, Clone, PartialEq)]
pub struct ReposeOptions {
    /// Soil preset (`sand_dry`, `sand_wet`): material and sphere-sphere law.
    pub preset: String,
    /// Spheres poured (the floor's are extra).
    pub spheres: usize,
    /// Mean sphere radius, m.
    pub radius: f64,
    /// Relative half-width of the uniform radius distribution (0.1: radii within +-10%).
    pub spread: f64,
    pub seed: u64,
    /// Sphere-sphere friction FRICS = FRICD instead of the preset's (0: no rotations, as
    /// LS-DYNA's FRICS = 0 means 3 DOF).
    pub friction: Option<f64>,
    /// Rolling friction FRICR instead of the preset's (0: none).
    pub rolling: Option<f64>,
    /// NORMK instead of the preset's (a linear bulk-modulus law only).
    pub normk: Option<f64>,
    /// Radius of the stream at release, in mean sphere diameters.
    pub stream_radius: f64,
    /// Release height above the top of the resting pile under the stream, in diameters.
    pub drop_height: f64,
    /// Settled once the kinetic energy is below this fraction of its peak...
    pub rest_fraction: f64,
    /// ...or, at the latest, this long after the last sphere was released, s.
    pub max_settling_time: f64,
    /// Number of azimuthal sectors of the profile.
    pub sectors: usize,
    /// The slope is fitted between these fractions of the pile radius.
    pub band: (f64, f64),
}

impl Default for ReposeOptions {
    fn default() -> ReposeOptions {
        ReposeOptions {
            preset: "sand_dry".into(),
            spheres: 3000,
            // the buried case's mean radius and spread (docs/validation/buried-charge.md)
            radius: 5.5e-3,
            spread: 0.1,
            seed: 1,
            friction: None,
            rolling: None,
            normk: None,
            stream_radius: 4.0,
            drop_height: 2.0,
            rest_fraction: 1e-3,
            max_settling_time: 3.0,
            sectors: 8,
            band: (0.2, 0.8),
        }
    }
}

impl ReposeOptions {
    /// Refuse what cannot make a pile or a measurement, with the reason.
    pub fn validate(&self) -> Result<(), String> {
        if preset(&self.preset).is_none() {
            return Err(format!(
                "unknown preset {:?} (sand_dry or sand_wet)",
                self.preset
            ));
        }
        if !(50..=1_000_000).contains(&self.spheres) {
            return Err(format!(
                "spheres must be between 50 and 1,000,000 (a smaller pile has no slope to fit), got {}",
                self.spheres
            ));
        }
        if !(self.radius > 0.0 && self.radius.is_finite()) {
            return Err(format!("radius must be > 0 m, got {}", self.radius));
        }
        if !(0.0..0.5).contains(&self.spread) {
            return Err(format!("spread must be in [0, 0.5), got {}", self.spread));
        }
        for (name, v) in [
            ("friction", self.friction),
            ("rolling friction", self.rolling),
        ] {
            if let Some(v) = v {
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(format!("{name} must be >= 0, got {v}"));
                }
            }
        }
        if let Some(k) = self.normk {
            if !(k > 0.0 && k.is_finite()) {
                return Err(format!("normk must be > 0, got {k}"));
            }
        }
        if !(self.stream_radius >= 1.0 && self.stream_radius <= 50.0) {
            return Err(format!(
                "stream radius must be 1 to 50 diameters, got {}",
                self.stream_radius
            ));
        }
        if !(self.drop_height >= 0.5 && self.drop_height <= 100.0) {
            return Err(format!(
                "drop height must be 0.5 to 100 diameters, got {}",
                self.drop_height
            ));
        }
        if !(self.rest_fraction > 0.0 && self.rest_fraction < 1.0) {
            return Err(format!(
                "rest fraction must be in (0, 1), got {}",
                self.rest_fraction
            ));
        }
        if !(self.max_settling_time > 0.0 && self.max_settling_time.is_finite()) {
            return Err("the settling time bound must be > 0 s".into());
        }
        if !(2..=64).contains(&self.sectors) {
            return Err(format!("sectors must be 2 to 64, got {}", self.sectors));
        }
        let (a, b) = self.band;
        if !(a >= 0.0 && a < b && b <= 1.0) {
            return Err(format!(
                "the fit band must satisfy 0 <= low < high <= 1 (fractions of the pile radius), got {a} to {b}"
            ));
        }
        Ok(())
    }
}

/// What a pour gave.
#[derive(Debug, Clone)]
pub struct ReposeReport {
    pub fit: AngleFit,
    /// Spheres poured, and the fixed ones of the floor.
    pub spheres: usize,
    pub floor_spheres: usize,
    /// Radius of the rough floor, m.
    pub floor_radius: f64,
    /// Pile height above the floor's mean top, m.
    pub height: f64,
    /// Mean of the sectors' pile radii, m.
    pub pile_radius: f64,
    /// Simulated time of the pour and of the settling after the last release, s.
    pub pour_time: f64,
    pub settling_time: f64,
    pub steps: u64,
    pub sphere_steps: u64,
    pub step: f64,
    /// Peak and final kinetic energy of the poured spheres, J.
    pub peak_kinetic: f64,
    pub final_kinetic: f64,
    /// Whether the kinetic energy fell below the rest fraction (else the time bound ended it).
    pub settled: bool,
    /// Poured spheres whose centre ended beyond the floor's edge.
    pub off_floor: usize,
}

/// Pour a pile as `opts` says and measure its angle. `progress` gets (simulated time,
/// spheres released, kinetic energy of the poured spheres). Deterministic: the same
/// options give the same pile for any thread count.
pub fn pour(
    opts: &ReposeOptions,
    progress: &mut dyn FnMut(f64, usize, f64),
) -> Result<(DemPart, ReposeReport), String> {
    opts.validate()?;
    let (soil, _) = preset(&opts.preset).ok_or("unknown preset")?;
    let (law, ground_law) = laws(opts, soil.contact, soil.box_wall)?;
    let g = 9.81;
    let mut part = DemPart::new(soil.material, law, [0.0, 0.0, -g])?;
    let (rm, s) = (opts.radius, opts.spread);
    let (d, r_max) = (2.0 * rm, rm * (1.0 + s));
    let floor = lay_floor(&mut part, opts, r_max);
    // below the floor, a plane with the box-wall law catches what rolls off its edge
    part.add_wall(Wall::plane("ground", [0.0; 3], [0.0, 0.0, 1.0], ground_law))?;
    let stream = Nozzle::new(opts, r_max);
    // released at the speed of a fall of one drop height, then falling that height again:
    // a batch clears its layer before the next
    let v0 = (2.0 * g * opts.drop_height * d).sqrt();
    let interval = {
        let clear = stream.spacing * 1.02;
        ((v0 * v0 + 2.0 * g * clear).sqrt() - v0) / g
    };
    let settle_chunk = 0.02;
    // one step for the whole pour: that of the smallest and largest spheres the stream can
    // release (the floor's huge masses would make the part's own bound meaningless)
    let h = {
        let mut probe = DemPart::new(soil.material, law, [0.0, 0.0, -g])?;
        probe.add_sphere([0.0; 3], [0.0; 3], rm * (1.0 - s));
        probe.add_sphere([1.0, 0.0, 0.0], [0.0; 3], r_max);
        probe.add_wall(part.walls[0].clone())?;
        probe.stable_dt()
    };
    let mut released = 0usize;
    let mut batch = 0u64;
    let mut release_z = floor.top + opts.drop_height * d;
    let mut peak: f64 = 0.0;
    let mut t_last_release = 0.0;
    let mut settled = false;
    let mut kinetic;
    let mut ordered: Vec<usize> = vec![];
    // a stream that cannot release (its slots kept blocked) must not spin for ever
    let batch_bound = 100 * opts.spheres.div_ceil(stream.slots.len().max(1)) as u64;
    loop {
        if batch > batch_bound {
            return Err(format!(
                "the stream released only {released} of {} spheres in {batch} batches",
                opts.spheres
            ));
        }
        if released < opts.spheres {
            // the release height follows the top of the resting spheres under the stream
            // (a funnel raised as the pile grows, never lowered)
            let top = resting_top(&part, stream.radius + d, v0, floor.top);
            release_z = release_z.max(top + opts.drop_height * d);
            released += stream.release(&mut part, opts, (batch, release_z, v0), released);
            batch += 1;
            t_last_release = part.time;
        }
        let dt = if released < opts.spheres {
            interval
        } else {
            settle_chunk
        };
        advance_pinned(&mut part, &floor, (dt, h, g));
        if floor.stop_rolled_off(&mut part) {
            part.refresh_forces();
        }
        kinetic = floor.poured_kinetic(&part, &mut ordered);
        peak = peak.max(kinetic);
        progress(part.time, released, kinetic);
        if released == opts.spheres {
            let since = part.time - t_last_release;
            // at least the time to fall to the floor and for a last avalanche to run
            if since > 0.1 && kinetic < opts.rest_fraction * peak {
                settled = true;
                break;
            }
            if since >= opts.max_settling_time {
                break;
            }
        }
    }
    let pile = measure(&part, opts, &floor, &ordered)?;
    let report = ReposeReport {
        height: pile.fit.top - floor.top,
        pile_radius: pile.radius,
        fit: pile.fit,
        spheres: opts.spheres,
        floor_spheres: floor.spheres,
        floor_radius: floor.radius,
        pour_time: t_last_release,
        settling_time: part.time - t_last_release,
        steps: part.steps,
        sphere_steps: part.sphere_steps,
        step: h,
        peak_kinetic: peak,
        final_kinetic: kinetic,
        settled,
        off_floor: pile.off_floor,
    };
    Ok((part, report))
}

/// The preset's sphere-sphere law and ground-plane law with the options' friction,
/// rolling friction and NORMK.
fn laws(
    opts: &ReposeOptions,
    mut law: ContactModel,
    mut ground_law: ContactModel,
) -> Result<(ContactModel, ContactModel), String> {
    if let Some(mu) = opts.friction {
        match &mut law.tangential {
            Tangential::History {
                friction_static,
                friction_dynamic,
                ..
            } => {
                *friction_static = mu;
                *friction_dynamic = mu;
            }
            Tangential::None => return Err("the preset's law has no friction to change".into()),
        }
    }
    if let Some(c) = opts.rolling {
        law.rolling = if c > 0.0 {
            Rolling::ConstantTorque { coefficient: c }
        } else {
            Rolling::None
        };
    }
    if let Some(k) = opts.normk {
        // the ground plane's too: its stiffness would otherwise set the step
        for l in [&mut law, &mut ground_law] {
            match &mut l.normal {
                Normal::Linear(LinearStiffness::Bulk { normk }) => *normk = k,
                _ => return Err("normk applies to a linear bulk-modulus law only".into()),
            }
        }
    }
    Ok((law, ground_law))
}

/// The rough floor under a pour: its fixed spheres are the part's first `spheres`.
struct Floor {
    spheres: usize,
    radius: f64,
    /// Mean top of its spheres, m.
    top: f64,
}

/// Lay the floor's spheres (the part's first) on a jittered hexagonal lattice, sized for a
/// pile of FLOOR_SIZING_ANGLE_DEG, and fix them by their mass and inertia.
fn lay_floor(part: &mut DemPart, opts: &ReposeOptions, r_max: f64) -> Floor {
    let (rm, s) = (opts.radius, opts.spread);
    let d = 2.0 * rm;
    let mean_volume = 4.0 / 3.0 * PI * rm.powi(3) * (1.0 + s * s);
    let pile_volume = opts.spheres as f64 * mean_volume / PILE_PACKING_FRACTION;
    let r_low = (3.0 * pile_volume / (PI * FLOOR_SIZING_ANGLE_DEG.to_radians().tan())).cbrt();
    let floor_radius = r_low + 4.0 * d;
    // lattice spacing leaves a gap between the largest spheres for the jitter; the holes
    // (a/sqrt 3 - r, at most 0.57 R for a 10% spread) are too small for a sphere to pass
    let a = 2.0 * r_max * 1.06;
    let jitter = 0.015 * a;
    let rows = (floor_radius / (a * 0.75f64.sqrt())).ceil() as i64;
    let cols = (floor_radius / a).ceil() as i64 + 1;
    let mut floor_top = 0.0;
    let mut floor = 0usize;
    for j in -rows..=rows {
        for i in -cols..=cols {
            let px = (i as f64 + 0.5 * (j.rem_euclid(2)) as f64) * a;
            let py = j as f64 * a * 0.75f64.sqrt();
            if px * px + py * py > floor_radius * floor_radius {
                continue;
            }
            let key = ((j + rows) as u64) << 32 | (i + cols) as u64;
            let mut rng = stream(opts.seed, Stream::Repose, 0, key);
            let radius = rm * (1.0 + rng.gen_range(-s..=s));
            // heights jittered too, so that the floor has no flat layer of tops
            let x = [
                px + rng.gen_range(-jitter..=jitter),
                py + rng.gen_range(-jitter..=jitter),
                r_max + rng.gen_range(0.0..=0.2 * rm),
            ];
            part.add_sphere(x, [0.0; 3], radius);
            floor_top += x[2] + radius;
            floor += 1;
        }
    }
    floor_top /= floor as f64;
    for i in 0..floor {
        part.mass[i] *= FIXED_MASS_FACTOR;
        part.inertia[i] *= FIXED_MASS_FACTOR;
    }
    Floor {
        spheres: floor,
        radius: floor_radius,
        top: floor_top,
    }
}

impl Floor {
    fn holds(&self, id: u64) -> bool {
        (id as usize) < self.spheres
    }

    /// Stop the poured spheres that rolled off the floor's edge where they lie: they are no
    /// part of the pile, and one rolling on for ever (no rolling friction) would keep the
    /// kinetic energy up and stretch the neighbour grid. Whether any was stopped.
    fn stop_rolled_off(&self, part: &mut DemPart) -> bool {
        let mut stopped = false;
        for i in 0..part.len() {
            let p = part.x[i];
            if !self.holds(part.id[i])
                && p[2] < self.top
                && p[0] * p[0] + p[1] * p[1] > self.radius * self.radius
                && (part.v[i] != [0.0; 3] || part.omega[i] != [0.0; 3])
            {
                part.v[i] = [0.0; 3];
                part.omega[i] = [0.0; 3];
                stopped = true;
            }
        }
        stopped
    }

    /// Kinetic energy of the poured spheres, summed in id order (thread-count
    /// independent); `ordered` is left holding their indices in that order.
    fn poured_kinetic(&self, part: &DemPart, ordered: &mut Vec<usize>) -> f64 {
        ordered.clear();
        ordered.extend((0..part.len()).filter(|&i| !self.holds(part.id[i])));
        ordered.sort_unstable_by_key(|&i| part.id[i]);
        ordered
            .iter()
            .map(|&i| {
                let (v, w) = (part.v[i], part.omega[i]);
                0.5 * part.mass[i] * crate::geometry::dot(v, v)
                    + 0.5 * part.inertia[i] * crate::geometry::dot(w, w)
            })
            .sum::<f64>()
    }
}

/// The stream's release slots: one hexagonal layer within the stream radius.
struct Nozzle {
    slots: Vec<[f64; 2]>,
    /// Slot spacing and the radius of the slots' centres, m.
    spacing: f64,
    radius: f64,
}

impl Nozzle {
    fn new(opts: &ReposeOptions, r_max: f64) -> Nozzle {
        let d = 2.0 * opts.radius;
        let a_s = 2.0 * r_max * 1.05;
        let r_stream = opts.stream_radius * d - r_max;
        let mut slots = vec![];
        let n_s = (r_stream / a_s).ceil() as i64 + 1;
        for j in -n_s..=n_s {
            for i in -n_s..=n_s {
                let px = (i as f64 + 0.5 * (j.rem_euclid(2)) as f64) * a_s;
                let py = j as f64 * a_s * 0.75f64.sqrt();
                if px * px + py * py <= r_stream * r_stream {
                    slots.push([px, py]);
                }
            }
        }
        Nozzle {
            slots,
            spacing: a_s,
            radius: r_stream,
        }
    }

    /// Release batch `batch` at height `release_z` and speed `v0`: a sphere at each slot
    /// left free, until `opts.spheres` are out (`released` so far). Returns how many it
    /// released.
    fn release(
        &self,
        part: &mut DemPart,
        opts: &ReposeOptions,
        (batch, release_z, v0): (u64, f64, f64),
        released: usize,
    ) -> usize {
        let (rm, s) = (opts.radius, opts.spread);
        let mut count = 0;
        for (k, slot) in self.slots.iter().enumerate() {
            if released + count == opts.spheres {
                break;
            }
            let mut rng = stream(opts.seed, Stream::Repose, batch + 1, k as u64);
            let jit = 0.02 * self.spacing;
            let x = [
                slot[0] + rng.gen_range(-jit..=jit),
                slot[1] + rng.gen_range(-jit..=jit),
                release_z,
            ];
            let radius = rm * (1.0 + rng.gen_range(-s..=s));
            let free = (0..part.len()).all(|j| {
                let p = part.x[j];
                let gap = part.radius[j] + radius;
                (p[2] - x[2]).abs() >= gap
                    || (p[0] - x[0]).powi(2) + (p[1] - x[1]).powi(2) + (p[2] - x[2]).powi(2)
                        >= gap * gap
            });
            if free {
                part.add_sphere(x, [0.0, 0.0, -v0], radius);
                count += 1;
            }
        }
        count
    }
}

/// Top of the highest sphere within `reach` of the stream's axis that moves slower than
/// `v0 / 2` (at rest on the pile, not falling), or `floor_top`.
fn resting_top(part: &DemPart, reach: f64, v0: f64, floor_top: f64) -> f64 {
    (0..part.len())
        .filter(|&i| {
            let p = part.x[i];
            p[0] * p[0] + p[1] * p[1] < reach * reach && crate::geometry::norm(part.v[i]) < 0.5 * v0
        })
        .map(|i| part.x[i][2] + part.radius[i])
        .fold(floor_top, f64::max)
}

/// Advance the part by `dt` in sub-steps of at most `h`, the floor spheres held under
/// gravity `g`.
fn advance_pinned(part: &mut DemPart, floor: &Floor, (dt, h, g): (f64, f64, f64)) {
    // the floor spheres' weight, cancelled by an upward kick of M g hs at each sub-step
    // hs, from a downward -g hs / 2: their velocity then swings between -+g hs / 2 and
    // they stay where they are (to g hs^2 / 8) instead of rising by g hs^2 / 2 a step
    let n_sub = (dt / h * (1.0 - 1e-9)).ceil().max(1.0);
    let hs = dt / n_sub;
    for _ in 0..n_sub as u64 {
        for i in 0..part.len() {
            if floor.holds(part.id[i]) {
                part.v[i] = [0.0, 0.0, -0.5 * g * hs];
                let j = part.mass[i] * g * hs;
                part.add_impulse(i, [0.0, 0.0, j]);
            }
        }
        part.advance(hs, hs);
    }
}

/// The angle fit of a pile and what else is measured of it.
struct Pile {
    fit: AngleFit,
    /// Mean of the sectors' pile radii, m.
    radius: f64,
    /// Poured spheres whose centre ended beyond the floor's edge.
    off_floor: usize,
}

/// Measure the pile of the poured spheres still on the floor (`ordered`: the poured ones in
/// id order).
fn measure(
    part: &DemPart,
    opts: &ReposeOptions,
    floor: &Floor,
    ordered: &[usize],
) -> Result<Pile, String> {
    let d = 2.0 * opts.radius;
    let on: Vec<usize> = ordered
        .iter()
        .copied()
        .filter(|&i| {
            let p = part.x[i];
            p[0] * p[0] + p[1] * p[1] <= floor.radius * floor.radius
        })
        .collect();
    let off_floor = ordered.len() - on.len();
    let xs: Vec<Vec3> = on.iter().map(|&i| part.x[i]).collect();
    let rs: Vec<f64> = on.iter().map(|&i| part.radius[i]).collect();
    let fit = fit_angle(&xs, &rs, d, opts.sectors, opts.band)?;
    let radius = fit.sectors.iter().map(|f| f.radius).sum::<f64>() / fit.sectors.len() as f64;
    Ok(Pile {
        fit,
        radius,
        off_floor,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_options_are_refused() {
        let ok = ReposeOptions::default();
        assert!(ok.validate().is_ok());
        let bad = [
            ReposeOptions {
                preset: "clay".into(),
                ..ok.clone()
            },
            ReposeOptions {
                spheres: 10,
                ..ok.clone()
            },
            ReposeOptions {
                radius: -1.0,
                ..ok.clone()
            },
            ReposeOptions {
                friction: Some(-0.1),
                ..ok.clone()
            },
            ReposeOptions {
                rolling: Some(f64::NAN),
                ..ok.clone()
            },
            ReposeOptions {
                normk: Some(0.0),
                ..ok.clone()
            },
            ReposeOptions {
                band: (0.8, 0.2),
                ..ok.clone()
            },
        ];
        for b in bad {
            assert!(b.validate().is_err(), "{b:?}");
        }
    }
}

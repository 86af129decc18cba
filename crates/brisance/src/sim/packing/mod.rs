//! `brisance pack`: fill the soil box of a case with spheres by gravity deposition, cut the
//! packing flat at the sand surface, settle it again, and write it for later runs
//! (docs/dem-model.md, "Packing"). Users settle a sand box once and blast it many times.
//!
//! The spheres start at random in a column over the box, pushed apart so that none overlaps
//! (`start`), their radii drawn uniformly within the case's spread; the charges are rigid
//! triangulated obstacles meanwhile, so their cavity stays open. The deposition runs with
//! the low `packing_friction` (to reach a dense packing) under a raised gravity, the
//! unloading back to the case's gravity under a drag on the column's motion
//! (`column_drag`), the final settling with the case's own laws and no drag.

use crate::case::{Case, Dem};
use crate::dem::{ContactModel, TriangleMesh, Wall, WallShape};
use crate::fixed::{Fixed, Fixed3};
use crate::geometry::{add, cross, dot, normalized, scale, Shape, Vec3};
use crate::part::soil::DemBody;
use std::f64::consts::PI;

mod start;
mod statistics;

use start::{place_spheres, START_PACKING_FRACTION};
pub use statistics::{statistics, PackingStatistics};

/// The sand's typical packing fraction (0.58-0.62), for the spheres' density during the
/// deposition (the run's density is scaled to the packing reached).
pub const TARGET_PACKING_FRACTION: f64 = 0.60;

/// Height of the slabs of `column_drag`, in mean radii: four diameters, a small part of the
/// lowest mode's wavelength (four column heights) in any box of more than a few layers.
const COLUMN_SLAB: f64 = 8.0;

pub use crate::dem::FILL_PACKING_FRACTION;

/// What the packing reached.
#[derive(Debug, Clone)]
pub struct PackingReport {
    pub statistics: PackingStatistics,
    /// Passes of pushing the random start apart, and their wall time, s.
    pub start: (usize, f64),
    /// The sphere density that gives the case's bulk density, kg/m^3.
    pub sphere_density: f64,
    /// Simulated time of the deposition, with the unloading back to the case's gravity.
    pub deposition_time: f64,
    pub settling_time: f64,
    /// DEM steps of the deposition, the unloading and the settling.
    pub steps: u64,
    /// Whether the deposition and the settling both stopped on the rest criterion rather
    /// than on their time bound.
    pub at_rest: bool,
}

/// Points and triangles of a closed surface approximating `shape` (sphere or cylinder).
pub fn surface_mesh(shape: &Shape, segments: usize) -> Option<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let n = segments.max(8);
    match *shape {
        Shape::Cylinder {
            center,
            axis,
            radius,
            length,
        } => {
            let a = normalized(axis);
            let t = if a[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let u = normalized(cross(a, t));
            let v = cross(a, u);
            let mut x = vec![];
            for end in [-0.5, 0.5] {
                let c = add(center, scale(a, end * length));
                x.push(c);
                for k in 0..n {
                    let phi = 2.0 * PI * k as f64 / n as f64;
                    x.push(add(
                        c,
                        add(scale(u, radius * phi.cos()), scale(v, radius * phi.sin())),
                    ));
                }
            }
            let ring = |e: usize, k: usize| (e * (n + 1) + 1 + k % n) as u32;
            let mut tris = vec![];
            for k in 0..n {
                tris.push([0, ring(0, k + 1), ring(0, k)]);
                tris.push([(n + 1) as u32, ring(1, k), ring(1, k + 1)]);
                tris.push([ring(0, k), ring(0, k + 1), ring(1, k + 1)]);
                tris.push([ring(0, k), ring(1, k + 1), ring(1, k)]);
            }
            Some((x, tris))
        }
        Shape::Sphere { center, radius } => {
            let rings = n / 2;
            let mut x = vec![add(center, [0.0, 0.0, -radius])];
            for i in 1..rings {
                let th = PI * i as f64 / rings as f64 - 0.5 * PI;
                for k in 0..n {
                    let phi = 2.0 * PI * k as f64 / n as f64;
                    x.push(add(
                        center,
                        scale(
                            [th.cos() * phi.cos(), th.cos() * phi.sin(), th.sin()],
                            radius,
                        ),
                    ));
                }
            }
            x.push(add(center, [0.0, 0.0, radius]));
            let at = |i: usize, k: usize| (1 + (i - 1) * n + k % n) as u32;
            let top = (x.len() - 1) as u32;
            let mut tris = vec![];
            for k in 0..n {
                tris.push([0, at(1, k + 1), at(1, k)]);
                tris.push([top, at(rings - 1, k), at(rings - 1, k + 1)]);
                for i in 1..rings - 1 {
                    tris.push([at(i, k), at(i, k + 1), at(i + 1, k + 1)]);
                    tris.push([at(i, k), at(i + 1, k + 1), at(i + 1, k)]);
                }
            }
            Some((x, tris))
        }
        _ => None,
    }
}

fn with_friction(c: &ContactModel, mu: f64) -> ContactModel {
    let mut t = c.keywords();
    if t.contains_key("frics") {
        t.insert("frics".into(), mu.into());
        t.insert("fricd".into(), mu.into());
    }
    ContactModel::from_keywords(&t).unwrap_or(*c)
}

/// Pack the case's soil. `progress` gets (phase, simulated time, kinetic energy).
pub fn pack(
    case: &Case,
    progress: &mut dyn FnMut(&str, f64, f64),
) -> Result<(DemBody, PackingReport), String> {
    pack_stored(case, progress, None)
}

/// [`pack`] with the spheres stored in a random order (`seed`) after the start and after
/// the cut: for the tests that the packing does not depend on the storage order.
#[doc(hidden)]
pub fn pack_shuffled(
    case: &Case,
    progress: &mut dyn FnMut(&str, f64, f64),
    seed: u64,
) -> Result<(DemBody, PackingReport), String> {
    pack_stored(case, progress, Some(seed))
}

fn pack_stored(
    case: &Case,
    progress: &mut dyn FnMut(&str, f64, f64),
    shuffle: Option<u64>,
) -> Result<(DemBody, PackingReport), String> {
    let d: &Dem = case.dem.as_ref().ok_or("the case has no [dem] table")?;
    let soil = &d.soil;
    let volume = super::setup::soil::soil_volume(case, d);
    let (r, s) = (d.radius, d.radius_spread);
    let mean_r3 = r.powi(3) * (1.0 + s * s); // mean of R^3 for R uniform in r (1 +- s)
    let count = (FILL_PACKING_FRACTION * volume / (4.0 / 3.0 * PI * mean_r3)).round() as usize;
    // the spheres' own density first: the scaled one is set once the packing is known
    let grain = d.bulk_density.unwrap_or(1620.0) / TARGET_PACKING_FRACTION;
    let mut body = super::setup::soil::empty(case, &[], grain)?;
    // deposition: low friction between spheres, charges as obstacles, side walls raised
    let sphere_law = body.part.contact;
    body.part.contact = with_friction(&sphere_law, d.packing_friction);
    // the column the spheres start in: the soil box's footprint, as high as holds them
    // at START_PACKING_FRACTION beside the cavity
    let area = (soil.max[0] - soil.min[0]) * (soil.max[1] - soil.min[1]);
    let box_volume = area * (soil.max[2] - soil.min[2]);
    let start_volume = count as f64 * 4.0 / 3.0 * PI * mean_r3 / START_PACKING_FRACTION;
    let top = soil.min[2] + (start_volume + box_volume - volume) / area;
    for w in &mut body.part.walls {
        if let WallShape::Box(b) = &mut w.shape {
            b.max[2] = b.max[2].max(top);
        }
    }
    add_cavities(case, &mut body)?;
    let clock = std::time::Instant::now();
    let passes = place_spheres(case, d, &mut body, count, top)?;
    let start = (passes, clock.elapsed().as_secs_f64());
    if let Some(seed) = shuffle {
        body.shuffle_storage(seed);
    }
    let schedule = Schedule::new(d, &body, top, grain * 4.0 / 3.0 * PI * mean_r3);
    let (mut deposition_time, mut deposited) = schedule.deposit(&mut body, progress);
    if schedule.factor > 1.0 {
        let (t, at_rest) = schedule.unload(&mut body, progress);
        deposition_time += t;
        deposited &= at_rest;
    }
    // cut flat at the surface, restore the laws and the walls, settle again
    let deposition_steps = body.part.steps;
    // (in id order: the settled box's ids, and with them the order its sums are taken
    // in, do not depend on where the sorts left the spheres in memory)
    let mut keep: Vec<u32> = (0..body.part.len() as u32)
        .filter(|&i| body.part.x[i as usize][2] <= soil.max[2])
        .collect();
    keep.sort_unstable_by_key(|&i| body.part.id[i as usize]);
    body = rebuilt(case, &body, &keep, sphere_law)?;
    if let Some(seed) = shuffle {
        body.shuffle_storage(seed + 1);
    }
    let (settling_time, settled) = schedule.settle(&mut body, progress);
    let p = &body.part;
    let statistics = statistics(case, d, &p.x, &p.radius);
    let report = PackingReport {
        sphere_density: d.bulk_density.unwrap_or(1620.0) / statistics.packing_fraction,
        statistics,
        start,
        deposition_time,
        settling_time,
        steps: deposition_steps + body.part.steps,
        at_rest: deposited && settled,
    };
    Ok((body, report))
}

/// The times and rest criteria of the packing's phases.
struct Schedule {
    gravity: Vec3,
    /// `packing_gravity_factor` G.
    factor: f64,
    /// Time of a free fall from the top of the start's column to the floor under G g, s.
    fall: f64,
    /// The column's lowest elastic period under the case's gravity (`column_period`), s.
    period: f64,
    /// Kinetic energy at rest under g: 1e-4 of M g R per sphere, J.
    rest: f64,
    /// The slabs of `column_drag`: the column's bottom and their height, m.
    slabs: (f64, f64),
}

impl Schedule {
    /// For the spheres of `body` starting in a column up to the height `top`, of mean
    /// mass `mean_mass`.
    fn new(d: &Dem, body: &DemBody, top: f64, mean_mass: f64) -> Schedule {
        let soil = &d.soil;
        let factor = d.packing_gravity_factor;
        let g = d
            .gravity
            .iter()
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
            .max(1e-12);
        Schedule {
            gravity: d.gravity,
            factor,
            fall: (2.0 * (top - soil.min[2]) / (factor * g)).sqrt(),
            period: column_period(&body.part, soil.max[2] - soil.min[2], g),
            rest: 1e-4 * mean_mass * g * d.radius * body.part.len() as f64,
            slabs: (soil.min[2], COLUMN_SLAB * d.radius),
        }
    }

    /// Bound on the unloading's and the settling's times.
    fn bound(&self) -> f64 {
        10.0 * self.factor.sqrt() * self.fall
    }

    /// The deposition runs until the spheres are at rest: kinetic energy below 1e-3 of its
    /// peak (the fall's), or per sphere below 1e-4 of M g R (a speed of about 1.4% of
    /// sqrt(g R)), or a time bound of 20 free-fall times over the column. It runs under
    /// `packing_gravity_factor` G times the gravity: every speed and time of the fall scales
    /// with the square root of gravity, the restitution and the friction do not, so it is
    /// the same deposition, faster, but for the overlaps: G m g / k at rest, and sqrt(G)
    /// times larger in the impacts (docs/soil-coupling.md section 5).
    fn deposit(&self, body: &mut DemBody, progress: &mut dyn FnMut(&str, f64, f64)) -> (f64, bool) {
        let f = self.factor;
        self.deposition()
            .run(body, "deposition", (f, f, 0.0), 20.0 * self.fall, progress)
    }

    fn deposition(&self) -> Settling {
        Settling {
            gravity: self.gravity,
            after: 0.5 * self.fall,
            rest: self.rest,
            peak_fraction: 1e-3,
            check: 0.25 * self.fall.min(0.05),
            drag: None,
        }
    }

    /// The pile is then unloaded: the gravity brought back down to the case's over one
    /// period of the column's lowest elastic mode, under a drag on the column's slabs
    /// (`column_drag`) that damps that mode critically, until at rest. Dropped at once, or
    /// over a ramp without the drag, the column would spring up and ring for many periods
    /// on the energy its springs held under G g (the contacts' dashpots hardly damp a mode
    /// whose spheres move together). The drag acts once the packing has formed and slows
    /// no sphere against its neighbours. Only then is the pile cut: cut under G g, the
    /// layers below the cut sprang up when the weight above them went.
    fn unload(&self, body: &mut DemBody, progress: &mut dyn FnMut(&str, f64, f64)) -> (f64, bool) {
        let t = self.period;
        Settling {
            after: t,
            check: 0.25 * t,
            peak_fraction: 0.0,
            drag: Some((t / (4.0 * PI), self.slabs)),
            ..self.deposition()
        }
        .run(
            body,
            "unloading",
            (self.factor, 1.0, t),
            t + self.bound(),
            progress,
        )
    }

    /// After the cut, the settling under the case's laws and gravity with no drag: the
    /// spheres of the cut surface that the layer above held roll into place.
    fn settle(&self, body: &mut DemBody, progress: &mut dyn FnMut(&str, f64, f64)) -> (f64, bool) {
        Settling {
            after: 0.25 * self.period,
            check: 0.125 * self.period,
            ..self.deposition()
        }
        .run(body, "settling", (1.0, 1.0, 0.0), self.bound(), progress)
    }
}

/// When a phase of the packing has come to rest: its kinetic energy below `peak_fraction`
/// of its peak, or below `rest` (1e-4 of M g R per sphere) times the gravity factor,
/// checked every `check` seconds after `after` seconds; with `drag` (a time constant, s,
/// and the slabs: the column's bottom and their height) the column's motion is damped
/// meanwhile (see `column_drag`).
struct Settling {
    gravity: Vec3,
    after: f64,
    rest: f64,
    peak_fraction: f64,
    check: f64,
    drag: Option<(f64, (f64, f64))>,
}

impl Settling {
    /// A phase under a gravity factor going from `from` to `to` over `ramp` (0: `to` at
    /// once), up to the time `bound`: the time it took, and whether it came to rest.
    fn run(
        &self,
        body: &mut DemBody,
        phase: &str,
        (from, to, ramp): (f64, f64, f64),
        bound: f64,
        progress: &mut dyn FnMut(&str, f64, f64),
    ) -> (f64, bool) {
        let check = self.check;
        let gravity_at = |t: f64| {
            if ramp > 0.0 {
                from + (to - from) * (t / ramp).min(1.0)
            } else {
                to
            }
        };
        let mut t = 0.0;
        let mut peak: f64 = 0.0;
        while t < bound {
            // within the ramp, the gravity changes every few sub-steps, not in jumps of
            // (G - 1)/8 g every check, each of which would set the column ringing; under the
            // drag, the damping comes as often
            let h = body.part.stable_dt();
            let chunk = if t < ramp || self.drag.is_some() {
                (16.0 * h).min(check)
            } else {
                check
            };
            let mut s = 0.0;
            while s < check * (1.0 - 1e-9) {
                let dt = chunk.min(check - s);
                body.part.gravity = scale(self.gravity, gravity_at(t + s + 0.5 * dt));
                body.part.advance(dt, h);
                if let Some((tau, slabs)) = self.drag {
                    column_drag(&mut body.part, slabs, dt / tau);
                }
                s += dt;
            }
            t += check;
            let f = gravity_at(t);
            let e = body.part.energies();
            let ke = e.translational + e.rotational;
            progress(phase, t, ke);
            peak = peak.max(ke);
            if t > self.after.max(ramp) && (ke < f * self.rest || ke < self.peak_fraction * peak) {
                body.part.gravity = self.gravity;
                return (t, true);
            }
        }
        body.part.gravity = self.gravity;
        (t, false)
    }
}

/// A drag on the column's long-wavelength motion: the spheres are binned in horizontal
/// slabs `slab` high, and each slab's mean velocity is damped by `exp(-x)` (as a drag
/// `-M v_slab / tau` over the time `x tau`), each sphere's velocity less the same amount.
/// The column's lowest elastic modes, whose motion is uniform across a slab and which the
/// contacts' dashpots, acting on relative velocities only, hardly damp, die in a few
/// periods; a sphere's own motion relative to its slab (a sphere falling onto its support)
/// is not slowed. The kinetic energy it takes is booked as external work, so the part's
/// energy account still closes. The slabs' momenta and masses are sums in fixed point
/// (`crate::fixed`): the same for any order of the spheres in memory and any thread count.
fn column_drag(part: &mut crate::dem::DemPart, (bottom, slab): (f64, f64), x: f64) {
    let c = 1.0 - (-x).exp();
    let slab_of = |z: f64| ((z - bottom) / slab).max(0.0) as usize;
    let n = (0..part.len())
        .map(|i| slab_of(part.x[i][2]))
        .max()
        .unwrap_or(0)
        + 1;
    let mut sums = vec![(Fixed3::ZERO, Fixed::ZERO); n];
    for i in 0..part.len() {
        let (p, m) = &mut sums[slab_of(part.x[i][2])];
        *p += scale(part.v[i], part.mass[i]);
        *m += part.mass[i];
    }
    let momentum: Vec<(Vec3, f64)> = sums
        .iter()
        .map(|(p, m)| (p.to_vec3(), m.to_f64()))
        .collect();
    for i in 0..part.len() {
        let (p, m) = momentum[slab_of(part.x[i][2])];
        let dv = scale(p, -c / m);
        let v = part.v[i];
        let after = add(v, dv);
        part.tally[i].external_work += 0.5 * part.mass[i] * (dot(after, after) - dot(v, v));
        part.v[i] = after;
    }
}

/// The lowest elastic period of a sand column of `height` under `gravity` (m/s^2), about:
/// four times the height over the speed of a compression wave, `sqrt(K / rho)`, with `K`
/// the bulk modulus of a random packing of spheres joined by springs of stiffness `k` (the
/// normal stiffness of two of the part's mean spheres; for Hertz, its slope under the weight
/// of half the column), `phi Z k / (12 pi R)` (Walton 1987, the springs' form), at six
/// contacts a sphere. With the sand presets this is 25 ms for the 600 mm boxes; the decay
/// of the column's slow mode measured under the drag gave about 27 ms.
fn column_period(part: &crate::dem::DemPart, height: f64, gravity: f64) -> f64 {
    use crate::dem::{LinearStiffness, Normal};
    // (sums in fixed point: the same for any order of the spheres)
    let n = part.len().max(1) as f64;
    let r = part.radius.iter().copied().sum::<Fixed>().to_f64() / n;
    let m = part.mass.iter().copied().sum::<Fixed>().to_f64() / n;
    let mat = &part.material;
    let nu = mat.poisson_ratio;
    let c = &part.contact;
    let k = match c.normal {
        Normal::Linear(LinearStiffness::Bulk { normk }) => {
            normk * mat.youngs_modulus / (3.0 * (1.0 - 2.0 * nu)) * 0.5 * r
        }
        Normal::Linear(LinearStiffness::Direct { stiffness }) => stiffness,
        Normal::Hertz => {
            // E* and R* of two spheres; the force of the column of half the height above
            // one sphere's square, at the bulk density of spheres at 0.6
            let (es, rs) = (0.5 * mat.youngs_modulus / (1.0 - nu * nu), 0.5 * r);
            let rho = m / (4.0 / 3.0 * PI * r.powi(3)) * TARGET_PACKING_FRACTION;
            let f = rho * gravity * 0.5 * height * 4.0 * r * r;
            let delta = (3.0 * f / (4.0 * es * rs.sqrt())).powf(2.0 / 3.0);
            2.0 * es * (rs * delta).sqrt()
        }
    } * c.stiffness_scale;
    // K / rho with rho = phi M / (4/3 pi R^3): phi cancels
    let z = 6.0;
    let speed = (z * k / (12.0 * PI * r) * (4.0 / 3.0 * PI * r.powi(3)) / m).sqrt();
    4.0 * height / speed
}

/// The charges as rigid triangulated obstacles with the spheres' present law, so that their
/// cavity stays open through the deposition and the settling (a run starts with no sphere
/// in a charge; `setup::soil::from_packing` refuses a packing that has one).
fn add_cavities(case: &Case, body: &mut DemBody) -> Result<(), String> {
    let law = body.part.contact;
    for (i, c) in case.charges.iter().enumerate() {
        if let Some((x, tris)) = surface_mesh(&c.geometry, 48) {
            body.part.add_wall(Wall::rigid(
                &format!("cavity{i}"),
                WallShape::Mesh(TriangleMesh::rigid(x, tris)),
                law,
            ))?;
        }
    }
    Ok(())
}

/// A fresh soil part (the case's walls and laws, the charges as obstacles) holding the
/// spheres `keep` of `old`, at rest.
fn rebuilt(case: &Case, old: &DemBody, keep: &[u32], law: ContactModel) -> Result<DemBody, String> {
    let mut b = super::setup::soil::empty(case, &[], old.sphere_density)?;
    b.part.contact = law;
    add_cavities(case, &mut b)?;
    for &i in keep {
        let i = i as usize;
        b.part
            .add_sphere(old.part.x[i], [0.0; 3], old.part.radius[i]);
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::{DemPart, SphereMaterial};

    /// Spheres in two slabs, each slab moving as a whole plus each sphere's own motion:
    /// the drag takes `exp(-x)` of each slab's mean velocity, leaves every sphere's velocity
    /// relative to its slab as it was, and books the kinetic energy it took as external work.
    #[test]
    fn column_drag_damps_each_slabs_mean_velocity_only() {
        let material = SphereMaterial {
            density: 2650.0,
            youngs_modulus: 70e9,
            poisson_ratio: 0.2,
        };
        let mut part = DemPart::new(material, ContactModel::default(), [0.0; 3]).unwrap();
        let slab_velocity = [[0.3, -0.1, 2.0], [-0.5, 0.2, -1.0]];
        for k in 0..40 {
            let (slab, i) = (k % 2, k / 2);
            let x = [
                0.01 * (i % 5) as f64,
                0.01 * (i / 5) as f64,
                0.005 + 0.01 * slab as f64,
            ];
            let own = [0.01 * (i as f64 - 9.5), 0.02 * ((i * 7) % 5) as f64, 0.0];
            part.add_sphere(
                x,
                add(slab_velocity[slab], own),
                1e-3 * (1.0 + 0.01 * i as f64),
            );
        }
        let mean = |p: &DemPart, slab: usize| {
            let (mut m, mut q) = (0.0, [0.0; 3]);
            for i in (slab..p.len()).step_by(2) {
                q = add(q, scale(p.v[i], p.mass[i]));
                m += p.mass[i];
            }
            scale(q, 1.0 / m)
        };
        let kinetic = |p: &DemPart| -> f64 {
            (0..p.len())
                .map(|i| 0.5 * p.mass[i] * dot(p.v[i], p.v[i]))
                .sum()
        };
        let before = part.clone();
        column_drag(&mut part, (0.0, 0.01), 0.7);
        for slab in 0..2 {
            let (m0, m1) = (mean(&before, slab), mean(&part, slab));
            for c in 0..3 {
                assert!(
                    (m1[c] - (-0.7f64).exp() * m0[c]).abs() < 1e-12,
                    "slab {slab}: {m0:?} -> {m1:?}"
                );
            }
            for i in (slab..part.len()).step_by(2) {
                for c in 0..3 {
                    let (r0, r1) = (before.v[i][c] - m0[c], part.v[i][c] - m1[c]);
                    assert!((r1 - r0).abs() < 1e-12, "sphere {i}: {r0} -> {r1}");
                }
            }
        }
        let booked: f64 = part.tally.iter().map(|t| t.external_work).sum();
        let taken = kinetic(&part) - kinetic(&before);
        assert!(
            taken < 0.0 && (booked - taken).abs() < 1e-12 * taken.abs(),
            "{booked} {taken}"
        );
    }
}

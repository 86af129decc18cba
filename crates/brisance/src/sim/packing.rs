//! `brisance pack`: fill the soil box of a case with spheres by gravity deposition, cut the
//! packing flat at the sand surface, settle it again, and write it for later runs
//! (docs/dem-model.md, "Packing"). Users settle a sand box once and blast it many times.
//!
//! The spheres start on a jittered cubic lattice over the box, extended upwards as far as
//! their number needs, their radii drawn uniformly within the case's spread; the charges
//! are rigid triangulated obstacles meanwhile, so their cavity stays open. Deposition runs
//! with the low `packing_friction` (to reach a dense packing), the final settling with the
//! case's own laws.

use crate::case::{Case, Dem};
use crate::dem::{ContactModel, TriangleMesh, Wall, WallShape};
use crate::geometry::{add, cross, normalized, scale, Shape, Vec3};
use crate::part::soil::DemBody;
use crate::rng::{stream, Stream};
use rand::Rng;
use std::f64::consts::PI;

/// The sand's typical packing fraction (0.58-0.62), for the spheres' density during the
/// deposition (the run's density is scaled to the packing reached).
pub const TARGET_PACKING_FRACTION: f64 = 0.60;

pub use crate::dem::FILL_PACKING_FRACTION;

/// What the packing reached.
#[derive(Debug, Clone)]
pub struct PackingReport {
    pub spheres: usize,
    /// Sphere volume inside the soil box over the soil volume (the box less the cavity).
    pub packing_fraction: f64,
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
    /// The packing fraction in horizontal slabs of the soil box, bottom to top: (lower
    /// face, upper face, fraction), the slab's cavity left out. It shows whether the box is
    /// packed evenly or denser at the bottom.
    pub profile: Vec<(f64, f64, f64)>,
}

/// Slabs in the packing profile.
const PROFILE_SLABS: usize = 10;

/// Volume of the sphere (centre height `c`, radius `r`) between the heights `z1` < `z2`.
fn sphere_slice(c: f64, r: f64, z1: f64, z2: f64) -> f64 {
    let (a, b) = (z1.max(c - r), z2.min(c + r));
    if a >= b {
        return 0.0;
    }
    PI * (r * r * (b - a) - ((b - c).powi(3) - (a - c).powi(3)) / 3.0)
}

/// Packing fraction per slab (see `PackingReport::profile`). The cavity's volume in each
/// slab is counted on a grid of cells 1/500 of the soil box's smallest edge wide (a
/// relative error of order 1e-3 in the volume of a charge a quarter of the box wide).
fn profile(case: &Case, d: &Dem, part: &crate::dem::DemPart) -> Vec<(f64, f64, f64)> {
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
                    let x = [
                        s.min[0] + (kx as f64 + 0.5) * h[0],
                        s.min[1] + (ky as f64 + 0.5) * h[1],
                        z,
                    ];
                    if case.charges.iter().any(|c| c.geometry.contains(x)) {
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
            let v: f64 = (0..part.len())
                .map(|i| sphere_slice(part.x[i][2], part.radius[i], z1, z2))
                .sum();
            (z1, z2, v / (area * dz - cavity[j]))
        })
        .collect()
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
    let a = 2.0 * r * (1.0 + s) * 1.02;
    let nx = ((soil.max[0] - soil.min[0]) / a).floor().max(1.0) as usize;
    let ny = ((soil.max[1] - soil.min[1]) / a).floor().max(1.0) as usize;
    let layers = count.div_ceil(nx * ny) + 1;
    let top = soil.min[2] + (layers as f64 + 1.0) * a;
    for w in &mut body.part.walls {
        if let WallShape::Box(b) = &mut w.shape {
            b.max[2] = b.max[2].max(top);
        }
    }
    add_cavities(case, &mut body)?;
    place_spheres(case, d, &mut body, count, layers, (nx, ny, a));
    // settle until the spheres are at rest: kinetic energy below 1e-3 of its peak (the
    // fall's), or per sphere below 1e-4 of M g R (a speed of about 1.4% of sqrt(g R)), or
    // a time bound of 20 free-fall times over the column. The deposition runs under
    // `packing_gravity_factor` G times the gravity: every speed and time of the fall scales
    // with the square root of gravity, the restitution and the friction do not, so it is the
    // same deposition, faster, but for the overlaps: G m g / k at rest, and sqrt(G) times
    // larger in the impacts (docs/soil-coupling.md section 5). The pile is then unloaded,
    // the gravity brought back down to the case's over `ramp` (two of the deposition's fall
    // times, several periods of the column's lowest elastic mode): dropped at once, the
    // column would spring up on the energy its springs held under G g. Only then is it cut:
    // cut under G g, the layers below the cut sprang up when the weight above them went.
    let factor = d.packing_gravity_factor;
    let g = d
        .gravity
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
        .max(1e-12);
    let fall = (2.0 * (top - soil.min[2]) / (factor * g)).sqrt();
    let ramp = 2.0 * fall;
    let mean_mass = grain * 4.0 / 3.0 * PI * mean_r3;
    let settling = Settling {
        gravity: d.gravity,
        fall,
        rest: 1e-4 * mean_mass * g * r * body.part.len() as f64,
        check: 0.25 * fall.min(0.05),
    };
    let mut settle = |body: &mut DemBody, phase: &str, gravity: (f64, f64, f64), bound: f64| {
        settling.run(body, phase, gravity, bound, progress)
    };
    let (mut deposition_time, mut deposited) =
        settle(&mut body, "deposition", (factor, factor, 0.0), 20.0 * fall);
    if factor > 1.0 {
        let (t, at_rest) = settle(
            &mut body,
            "unloading",
            (factor, 1.0, ramp),
            ramp + 10.0 * factor.sqrt() * fall,
        );
        deposition_time += t;
        deposited &= at_rest;
    }
    // cut flat at the surface, restore the laws and the walls, settle again
    let deposition_steps = body.part.steps;
    let keep: Vec<u32> = (0..body.part.len() as u32)
        .filter(|&i| body.part.x[i as usize][2] <= soil.max[2])
        .collect();
    body = rebuilt(case, &body, &keep, sphere_law)?;
    let (settling_time, settled) = settle(
        &mut body,
        "settling",
        (1.0, 1.0, 0.0),
        10.0 * factor.sqrt() * fall,
    );
    let sphere_volume: f64 = body
        .part
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * PI * r.powi(3))
        .sum();
    let phi = sphere_volume / volume;
    let report = PackingReport {
        spheres: body.part.len(),
        packing_fraction: phi,
        sphere_density: d.bulk_density.unwrap_or(1620.0) / phi,
        deposition_time,
        settling_time,
        steps: deposition_steps + body.part.steps,
        at_rest: deposited && settled,
        profile: profile(case, d, &body.part),
    };
    Ok((body, report))
}

/// The spheres of the deposition on a jittered lattice of `nx` x `ny` places of pitch `a`
/// a layer, `layers` layers (three times over, past the places a charge takes), until
/// `count` are placed: none in or touching a charge.
fn place_spheres(
    case: &Case,
    d: &Dem,
    body: &mut DemBody,
    count: usize,
    layers: usize,
    (nx, ny, a): (usize, usize, f64),
) {
    let soil = &d.soil;
    let (r, s) = (d.radius, d.radius_spread);
    let margin = r * (1.0 + s);
    let mut placed = 0;
    'fill: for layer in 0..layers * 3 {
        for j in 0..ny {
            for i in 0..nx {
                if placed == count {
                    break 'fill;
                }
                let k = (layer * ny + j) * nx + i;
                let mut rng = stream(case.run.seed, Stream::Packing, k as u64, 0);
                let jit = 0.01 * a;
                let x = [
                    soil.min[0] + (i as f64 + 0.5) * a + rng.gen_range(-jit..jit),
                    soil.min[1] + (j as f64 + 0.5) * a + rng.gen_range(-jit..jit),
                    soil.min[2] + (layer as f64 + 0.5) * a,
                ];
                // not in or touching a charge
                if case.charges.iter().any(|c| {
                    let g = &c.geometry;
                    g.contains(x)
                        || (0..6).any(|q| {
                            let mut p = x;
                            p[q / 2] += if q % 2 == 0 { margin } else { -margin };
                            g.contains(p)
                        })
                }) {
                    continue;
                }
                let radius = r * (1.0 + rng.gen_range(-s..=s));
                body.part.add_sphere(x, [0.0; 3], radius);
                placed += 1;
            }
        }
    }
}

/// When a phase of the packing has come to rest: its kinetic energy below 1e-3 of its
/// peak, or below `rest` (1e-4 of M g R per sphere), checked every `check` seconds after
/// half the fall time `fall`.
struct Settling {
    gravity: Vec3,
    fall: f64,
    rest: f64,
    check: f64,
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
            // (G - 1)/8 g every check, each of which would set the column ringing
            let h = body.part.stable_dt();
            let chunk = if t < ramp {
                (16.0 * h).min(check)
            } else {
                check
            };
            let mut s = 0.0;
            while s < check * (1.0 - 1e-9) {
                let dt = chunk.min(check - s);
                body.part.gravity = scale(self.gravity, gravity_at(t + s + 0.5 * dt));
                body.part.advance(dt, h);
                s += dt;
            }
            t += check;
            let f = gravity_at(t);
            let e = body.part.energies();
            let ke = e.translational + e.rotational;
            progress(phase, t, ke);
            peak = peak.max(ke);
            if t > (0.5 * self.fall).max(ramp) && (ke < f * self.rest || ke < 1e-3 * peak) {
                body.part.gravity = self.gravity;
                return (t, true);
            }
        }
        body.part.gravity = self.gravity;
        (t, false)
    }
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

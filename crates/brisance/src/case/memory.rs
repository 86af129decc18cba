//! Whether a case fits in the machine's memory: an estimate of what its run allocates,
//! made from the case alone (no seeding, no mesh or packing read), compared with the memory
//! available, so that a case that cannot fit is refused before anything is allocated, naming
//! the key of its biggest consumer (docs/case-file.md, "Memory"; decision D49).
//!
//! The estimate counts the arrays that grow with the case; it leaves out what does not (a
//! few MB of code, tables and per-thread scratch). Bytes per item, from the types they are
//! stored in (the unit test `byte_counts_cover_the_types` checks the ones it can), checked
//! against the peak resident memory of short runs (decision D49):
//!
//! - gas particle, 150 B: `gas::Particles` 65 B (position 24, velocity 24, spin 8, species 1,
//!   id 8) twice (the spare buffers of the cell sort), the sort's cell and order 8 B, the
//!   drift's time of flight 8 B: 146 B. With `output.vtk`, 135 B more for a snapshot's
//!   copies (its fields, the vertex cells and their compressed blocks, all held until the
//!   file is written: 125 B measured with 4-byte ids, the id now 8).
//! - explosive particle, 48 B more: its `gas::Pending` in the burn queue, kept for the run
//!   (seeding holds the queue twice for a moment, 88 B, which the particle's bytes, not yet
//!   allocated then, cover).
//! - collision cell, 32 B: the sort's start and fill 8 B, the per-cell density and its
//!   scratch 16 B, the wall lists' start and cursor 8 B. With the automatic cell size the
//!   cells follow the particle count and are booked with the particles.
//! - shell node, 400 B: reference, current, velocity, rotation, midpoint and work positions
//!   6 x 24 B, mass and inertia 16 B, fixity 6 B, adjacency start 4 B, nodal work 16 B,
//!   pending impulse 24 B, the advance's three force arrays 72 B, the gas facets' start and
//!   end positions, velocity and inverse mass 80 B: 362 B.
//! - shell element, 700 B: `shell::element::ElementState` 240 B, the quad and its thickness
//!   24 B, four adjacency entries 32 B, element forces 192 B, two triangles 24 B, the gas
//!   facets' two triangles 26 B and their entries in the collision cells' lists (about
//!   100 B): 638 B; plus 48 B (`shell::material::PointState`) per through-thickness
//!   integration point; with `smooth_radius` the smoothing kernel's candidate nodes, 4 B per
//!   node within the radius of each of the two triangles; with `output.vtk` 150 B for a
//!   snapshot (quads, element and node fields, compressed copies). A 755 x 755 plate of 5
//!   points measured 1230 B per element and its node without snapshots, 1330 B with them;
//!   the estimate is 1340 B and 1490 B.
//! - DEM sphere, 1680 B: `dem::DemPart`'s columns 248 B, the contact history (a spring of
//!   40 B and the partner's id for each of about 7 candidates it owns, in the half list's
//!   slots, and, while a list is built, about four touching pairs parked as
//!   `dem::history::Entry` of 48 B: 528 B), the Verlet lists (reference positions and
//!   ids 32 B, about 14 candidates with their pair numbers 112 B, where the owned ones
//!   begin 8 B), the results of the pairs a sphere owns (force and two torques, 72 B for
//!   each of about 7 candidates, a zero for those apart: 504 B), the cell lists of eight
//!   cells per sphere 40 B, the step's scratch and a snapshot's copies (about 200 B):
//!   about 1680 B. The count is that of `brisance pack`: the soil box filled at the fill
//!   packing fraction 0.64 with spheres of the mean radius cubed, the cavities not taken
//!   off.
//!
//! Meshes read from keyword files are not counted (their size is known only once read).

use super::{fraction_in_domain, Auto, Case, Count, Invalid};

pub const GAS_PARTICLE_BYTES: f64 = 150.0;
pub const GAS_SNAPSHOT_BYTES: f64 = 135.0;
pub const EXPLOSIVE_QUEUE_BYTES: f64 = 48.0;
pub const CELL_BYTES: f64 = 32.0;
pub const SHELL_NODE_BYTES: f64 = 400.0;
pub const SHELL_ELEMENT_BYTES: f64 = 700.0;
pub const SHELL_SNAPSHOT_BYTES: f64 = 150.0;
pub const INTEGRATION_POINT_BYTES: f64 = 48.0;
pub const SPHERE_BYTES: f64 = 1680.0;

/// Fewest particles of a species: one particle has no velocity spread, so no temperature
/// (the air's seeding divides its energy by a spread of zero: NaN at step 0); two have one.
/// The charges were held to two already (they burn in antiparallel pairs).
pub const MIN_SPECIES_PARTICLES: u64 = 2;

/// One consumer of the estimate: the key that sets its size, what it is and its bytes.
#[derive(Debug, Clone)]
pub struct Consumer {
    pub key: String,
    /// What it is, counted ("1.0e10 shell elements of 5 integration points").
    pub what: String,
    pub bytes: f64,
    /// Bytes per unit of `count`, and the count: what the key's value scales.
    pub per_item: f64,
    pub count: f64,
    /// The unit of `count` ("particles", "elements").
    pub unit: &'static str,
}

/// The memory a case's run needs, by consumer.
#[derive(Debug, Clone, Default)]
pub struct Estimate {
    pub consumers: Vec<Consumer>,
}

impl Estimate {
    pub fn total(&self) -> f64 {
        self.consumers.iter().map(|c| c.bytes).sum()
    }
    pub fn biggest(&self) -> Option<&Consumer> {
        self.consumers
            .iter()
            .max_by(|a, b| a.bytes.total_cmp(&b.bytes))
    }
    /// One consumer per key: the bytes of those booked under the same key added, the count
    /// the first one's (what the key's value sets), the bytes per item the sum over it.
    fn merge(&mut self) {
        let mut out: Vec<Consumer> = vec![];
        for c in self.consumers.drain(..) {
            match out.iter_mut().find(|o| o.key == c.key) {
                Some(o) => {
                    o.bytes += c.bytes;
                    o.per_item = o.bytes / o.count.max(1.0);
                    o.what = format!("{} and {}", o.what, c.what);
                }
                None => out.push(c),
            }
        }
        self.consumers = out;
    }
    fn add(&mut self, key: String, what: String, per_item: f64, count: f64, unit: &'static str) {
        self.consumers.push(Consumer {
            key,
            what,
            bytes: per_item * count,
            per_item,
            count,
            unit,
        });
    }
}

/// Gas particle counts as setup derives them (sim/setup.rs), without seeding: per charge
/// (rounded up to pairs), then the air (None without an [air] table). The air volume leaves
/// out the walls' share (setup measures it on a lattice): an upper bound of an equal-mass
/// count.
pub fn particle_counts(case: &Case) -> Result<(Vec<u64>, Option<u64>), Invalid> {
    let d = &case.domain;
    let mut particle_mass = 0.0;
    let mut charges = vec![];
    let mut charge_volume = 0.0;
    for (i, c) in case.charges.iter().enumerate() {
        let rho0 = c.density.unwrap_or(0.0);
        let frac =
            fraction_in_domain(&c.geometry, d).map_err(|m| (format!("charges.{i}.geometry"), m))?;
        let vol = c.geometry.volume() * frac;
        charge_volume += vol;
        let mut n = match c.n_particles {
            Some(n) => n,
            None => (rho0 * vol / particle_mass).round().max(2.0) as u64,
        };
        n += n % 2;
        if i == 0 {
            particle_mass = rho0 * vol / n as f64;
        }
        charges.push(n);
    }
    let air = match &case.air {
        None => None,
        Some(a) => Some(match &a.n_particles {
            Count::Number(n) => *n,
            Count::Rule(_) => {
                let region = a.region.clone().unwrap_or(crate::geometry::Shape::Box {
                    min: d.min,
                    max: d.max,
                });
                let mut vol =
                    region.volume() * fraction_in_domain(&region, d).unwrap_or(1.0) - charge_volume;
                for e in &a.exclude {
                    vol -= e.volume() * fraction_in_domain(e, d).unwrap_or(1.0);
                }
                let n = a.density.unwrap_or(0.0) * vol.max(0.0) / particle_mass;
                if n.is_nan() || n < MIN_SPECIES_PARTICLES as f64 {
                    return Err((
                        "air.n_particles".into(),
                        format!(
                            "\"equal_mass\" gives {n:.3} air particles (air mass {:.3e} kg over \
                             the particle mass {particle_mass:.3e} kg of charges.0): at least \
                             {MIN_SPECIES_PARTICLES} are needed for a temperature; give a count \
                             or more air",
                            a.density.unwrap_or(0.0) * vol.max(0.0)
                        ),
                    ));
                }
                n.round() as u64
            }
        }),
    };
    Ok((charges, air))
}

/// Elements along the two axes of a generated plate, as `shell::mesh` lays them out: the
/// window's count, and border strips of about the window's element size.
fn plate_elements(pl: &super::PlateInput) -> [f64; 2] {
    let mut out = [0.0; 2];
    for k in 0..2 {
        let (lo, hi) = (pl.min[k], pl.max[k]);
        let wlo = pl.window_min.map_or(lo, |w| w[k]);
        let whi = pl.window_max.map_or(hi, |w| w[k]);
        let n = pl.elements[k] as f64;
        let h = (whi - wlo) / n;
        let strip = |len: f64| {
            if len > 1e-9 * h {
                (len / h).round().max(1.0)
            } else {
                0.0
            }
        };
        out[k] = n + strip(wlo - lo) + strip(hi - whi);
    }
    out
}

/// The estimate of a validated case. Counts that follow another key are booked under it:
/// those of the charges without `n_particles` and an "equal_mass" air follow the particle
/// mass that `charges.0.n_particles` sets.
pub fn estimate(case: &Case) -> Result<Estimate, Invalid> {
    let mut e = Estimate::default();
    let (charges, air) = particle_counts(case)?;
    let first = "charges.0.n_particles";
    let snapshot = |b: f64| if case.output.vtk { b } else { 0.0 };
    let particle = GAS_PARTICLE_BYTES + snapshot(GAS_SNAPSHOT_BYTES);
    // the collision cell grid, as setup sizes it: with the automatic size its cells follow
    // the particle count, and are booked with the particles
    let total: u64 = charges.iter().sum::<u64>() + air.unwrap_or(0);
    let d = &case.domain;
    let ext: Vec<f64> = (0..3).map(|k| d.max[k] - d.min[k]).collect();
    let vdom: f64 = ext.iter().product();
    let h = match case.gas.cell_size {
        Auto::Value(v) => v,
        Auto::Word(_) if total == 0 => vdom.cbrt(),
        Auto::Word(_) => case.gas.cell_factor * (vdom / total as f64).cbrt(),
    };
    let cells: f64 = ext.iter().map(|l| (l / h).round().max(1.0)).product();
    let cell_share = match case.gas.cell_size {
        Auto::Word(_) if total > 0 => CELL_BYTES * cells / total as f64,
        _ => {
            e.add(
                "gas.cell_size".into(),
                format!("{cells:.3e} collision cells"),
                CELL_BYTES,
                cells,
                "cells",
            );
            0.0
        }
    };
    let with_cells = if cell_share > 0.0 {
        " with their collision cells"
    } else {
        ""
    };
    for (i, n) in charges.iter().enumerate() {
        let key = match case.charges[i].n_particles {
            Some(_) => format!("charges.{i}.n_particles"),
            None => first.to_string(),
        };
        let what = format!(
            "{n} explosive particles of charge `{}`{with_cells}",
            case.charges[i].name
        );
        e.add(
            key,
            what,
            particle + EXPLOSIVE_QUEUE_BYTES + cell_share,
            *n as f64,
            "particles",
        );
    }
    if let (Some(n), Some(a)) = (air, &case.air) {
        let key = match a.n_particles {
            Count::Number(_) => "air.n_particles",
            Count::Rule(_) => first,
        };
        e.add(
            key.into(),
            format!("{n} air particles{with_cells}"),
            particle + cell_share,
            n as f64,
            "particles",
        );
    }
    e.merge();
    for (i, sh) in case.shells.iter().enumerate() {
        let Some(pl) = &sh.plate else { continue };
        let [a, b] = plate_elements(pl);
        let elements = a * b;
        let nodes = (a + 1.0) * (b + 1.0);
        let ip = sh.integration_points as f64;
        let mut per_element =
            SHELL_ELEMENT_BYTES + INTEGRATION_POINT_BYTES * ip + snapshot(SHELL_SNAPSHOT_BYTES);
        if sh.smooth_radius > 0.0 {
            // nodes within the radius (plus an element) of a triangle, 4 B each, two triangles
            let hu = (pl.max[0] - pl.min[0]) / a;
            let hv = (pl.max[1] - pl.min[1]) / b;
            let r = sh.smooth_radius + hu.max(hv);
            let near = (std::f64::consts::PI * r * r / (hu * hv)).min(nodes);
            per_element += 2.0 * (24.0 + 4.0 * near);
        }
        e.add(
            format!("shells.{i}.plate.elements"),
            format!(
                "{elements:.3e} elements ({a} x {b}) of {ip} integration points and {nodes:.3e} \
                 nodes of shell `{}`",
                sh.name
            ),
            per_element + SHELL_NODE_BYTES * nodes / elements,
            elements,
            "elements",
        );
    }
    if let Some(dm) = &case.dem {
        let v: f64 = (0..3).map(|k| dm.soil.max[k] - dm.soil.min[k]).product();
        let (r, s) = (dm.radius, dm.radius_spread);
        let mean_r3 = r.powi(3) * (1.0 + s * s);
        let spheres =
            crate::dem::FILL_PACKING_FRACTION * v / (4.0 / 3.0 * std::f64::consts::PI * mean_r3);
        e.add(
            "dem.radius".into(),
            format!("{spheres:.3e} DEM spheres of radius {r} m"),
            SPHERE_BYTES,
            spheres,
            "spheres",
        );
    }
    Ok(e)
}

/// Bytes in human units (decimal: GB = 1e9 B, as `free -g` is not but most messages are).
pub fn human(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} B")
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// Where the figure of available memory comes from, and the figure, bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct Available {
    pub bytes: f64,
    pub source: String,
}

/// The memory a run may take now: `BRISANCE_MEMORY` when set (bytes, or a number with kB,
/// MB, GB, TB or KiB, MiB, GiB, TiB); otherwise on Linux `MemAvailable` of /proc/meminfo,
/// lowered to the control group's limit less its use where there is one; elsewhere None
/// (no figure: the estimate is then not compared).
pub fn available() -> Result<Option<Available>, String> {
    if let Ok(v) = std::env::var("BRISANCE_MEMORY") {
        let bytes = parse_size(&v).ok_or(format!(
            "BRISANCE_MEMORY=`{v}` is not a size: give bytes, or a number with kB, MB, GB, TB, \
             KiB, MiB, GiB or TiB"
        ))?;
        return Ok(Some(Available {
            bytes,
            source: "BRISANCE_MEMORY".into(),
        }));
    }
    Ok(linux_available())
}

fn parse_size(s: &str) -> Option<f64> {
    let s = s.trim();
    let split = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == 'E' || c == '+'))
        .unwrap_or(s.len());
    let (num, unit) = s.split_at(split);
    let v: f64 = num.trim().parse().ok()?;
    let f = match unit.trim() {
        "" | "B" => 1.0,
        "kB" | "KB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        "TB" => 1e12,
        "KiB" => 1024.0,
        "MiB" => 1024f64.powi(2),
        "GiB" => 1024f64.powi(3),
        "TiB" => 1024f64.powi(4),
        _ => return None,
    };
    (v.is_finite() && v > 0.0).then_some(v * f)
}

fn linux_available() -> Option<Available> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kb: f64 = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    let mut best = Available {
        bytes: kb * 1024.0,
        source: "MemAvailable in /proc/meminfo".into(),
    };
    let read = |p: &str| -> Option<f64> { std::fs::read_to_string(p).ok()?.trim().parse().ok() };
    // control group v2, then v1 (a v1 "no limit" is a huge number, above MemAvailable)
    let limits = [
        ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
        (
            "/sys/fs/cgroup/memory/memory.limit_in_bytes",
            "/sys/fs/cgroup/memory/memory.usage_in_bytes",
        ),
    ];
    for (max, cur) in limits {
        if let (Some(m), Some(c)) = (read(max), read(cur)) {
            let left = (m - c).max(0.0);
            if left < best.bytes {
                best = Available {
                    bytes: left,
                    source: format!("the control group's limit ({max} less {cur})"),
                };
            }
        }
    }
    Some(best)
}

/// Refuse a case whose estimate exceeds the memory available, naming its biggest consumer's
/// key, the estimate, the memory and how far the key could go.
pub fn check_fit(case: &Case) -> Result<(), Invalid> {
    let e = estimate(case)?;
    let avail = available().map_err(|m| ("run".to_string(), m))?;
    match avail {
        Some(a) => check_against(&e, &a),
        None => Ok(()),
    }
}

pub fn check_against(e: &Estimate, a: &Available) -> Result<(), Invalid> {
    let total = e.total();
    if total <= a.bytes {
        return Ok(());
    }
    let Some(big) = e.biggest() else {
        return Ok(());
    };
    let rest = total - big.bytes;
    let room = ((a.bytes - rest) / big.per_item).floor();
    let allowed = if room >= 1.0 {
        format!(
            "with the rest of the case as it is, at most about {room:.3e} {} fit",
            big.unit
        )
    } else {
        "the rest of the case alone does not fit".to_string()
    };
    Err((
        big.key.clone(),
        format!(
            "the case cannot fit in memory: it needs about {} (estimate), more than the {} \
             available ({}); the biggest part, {}, is {}: {:.0} B per {} of this key; {allowed}",
            human(total),
            human(a.bytes),
            a.source,
            human(big.bytes),
            big.what,
            big.per_item,
            big.unit.trim_end_matches('s'),
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::size_of;

    #[test]
    fn byte_counts_cover_the_types() {
        use crate::geometry::Vec3;
        let particle = 2 * size_of::<Vec3>() + size_of::<f64>() + 1 + size_of::<u64>();
        assert!(2 * particle + 16 <= GAS_PARTICLE_BYTES as usize);
        assert!(size_of::<crate::gas::Pending>() <= EXPLOSIVE_QUEUE_BYTES as usize);
        let element =
            size_of::<crate::shell::element::ElementState>() + 16 + 8 + 32 + 192 + 24 + 26 + 100;
        assert!(element <= SHELL_ELEMENT_BYTES as usize, "{element}");
        assert!(
            size_of::<crate::shell::material::PointState>() <= INTEGRATION_POINT_BYTES as usize
        );
        assert!(
            6 * size_of::<Vec3>() + 16 + 6 + 4 + 16 + 24 + 72 + 80 <= SHELL_NODE_BYTES as usize
        );
        let sphere_columns = 8 + 3 * 24 + 3 * 8 + 3 * 24 + size_of::<crate::dem::Tally>();
        let slot = size_of::<crate::dem::contact::Spring>() + size_of::<u64>();
        let history = 7 * slot + 4 * size_of::<crate::dem::history::Entry>();
        // the build's positions, ids and radii; the lists
        let verlet = 32 + 8 + 4 * 14 * 2 + 8;
        // a pair's result: force and torque on the owner, torque on the partner
        let results = 7 * size_of::<[Vec3; 3]>();
        assert!(sphere_columns + history + verlet + results + 40 + 200 <= SPHERE_BYTES as usize);
    }

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("8 GiB"), Some(8.0 * 1024f64.powi(3)));
        assert_eq!(parse_size("1e9"), Some(1e9));
        assert_eq!(parse_size("16GB"), Some(16e9));
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size("0"), None);
        assert_eq!(human(5.4e11), "540.0 GB");
    }
}

//! Packing files: the spheres `brisance pack` settled in a case's soil box, one a line, and
//! the header that says what they were packed for (docs/soil-coupling.md section 5, decision
//! D47). A run checks the file against the case that loads it before it uses a sphere.
//!
//! ```text
//! # brisance packing v2
//! # soil_min = [0e0, 0e0, -6e-1]
//! # soil_max = [4.75e-1, 4.75e-1, 0e0]
//! # spheres = 14456
//! # radius_min = 9.9e-3
//! # radius_max = 1.21e-2
//! # case_fingerprint = <16 hex digits>
//! x_m,y_m,z_m,radius_m
//! <x>,<y>,<z>,<radius>
//! ```
//!
//! A file without the header (the first line the column line, as every packing written
//! before v2, the shipped `examples/buried_m46/*.csv` among them) still loads, checked only
//! by what needs no header.

use crate::case::Case;
use crate::dem::DemPart;
use crate::geometry::Vec3;
use std::f64::consts::PI;
use std::path::Path;

/// FNV-1a, 64 bits, of `bytes`: a fingerprint of a file, not a checksum against tampering.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Column line of a packing file: one sphere a line, centre and radius in metres.
pub const PACKING_HEADER: &str = "x_m,y_m,z_m,radius_m";

/// First line of a packing file with a header (format version 2).
pub const PACKING_MAGIC: &str = "# brisance packing v2";

/// Packing fractions a sand packing lies within (sphere volume over the soil volume): 0.74
/// is the densest packing of equal spheres; 0.45 is well below random loose packing (0.55),
/// leaving room for the looser wall layers of a small box (the 100 mm test box of 3 mm
/// spheres packs at about 0.54 in the whole). Outside, the sphere density the run scales to
/// the bulk density is not a sand's (a file cut in half doubles it).
pub const PLAUSIBLE_PACKING_FRACTION: (f64, f64) = (0.45, 0.74);

/// What `brisance pack` wrote above the spheres.
#[derive(Debug, Clone, PartialEq)]
pub struct PackingHeader {
    /// The soil box packed (`dem.soil`), m.
    pub soil_min: Vec3,
    pub soil_max: Vec3,
    /// Spheres that follow.
    pub spheres: usize,
    /// The range the radii were drawn from (`dem.radius` times 1 -+ `dem.radius_spread`), m.
    pub radius_min: f64,
    pub radius_max: f64,
    /// [`case_fingerprint`] of the case packed.
    pub case_fingerprint: u64,
}

impl PackingHeader {
    /// The header of `part` packed for `case`.
    pub fn new(case: &Case, part: &DemPart) -> Result<PackingHeader, String> {
        let d = case.dem.as_ref().ok_or("the case has no [dem] table")?;
        let (r, s) = (d.radius, d.radius_spread);
        Ok(PackingHeader {
            soil_min: d.soil.min,
            soil_max: d.soil.max,
            spheres: part.len(),
            radius_min: r * (1.0 - s),
            radius_max: r * (1.0 + s),
            case_fingerprint: case_fingerprint(case),
        })
    }

    fn text(&self) -> String {
        let v = |x: Vec3| format!("[{:e}, {:e}, {:e}]", x[0], x[1], x[2]);
        format!(
            "{PACKING_MAGIC}\n# soil_min = {}\n# soil_max = {}\n# spheres = {}\n\
             # radius_min = {:e}\n# radius_max = {:e}\n# case_fingerprint = {:016x}\n",
            v(self.soil_min),
            v(self.soil_max),
            self.spheres,
            self.radius_min,
            self.radius_max,
            self.case_fingerprint
        )
    }
}

/// The values of a case that decide where `brisance pack` puts the spheres and that two
/// cases sharing a packing are expected to share, one `key = value` a line: the soil box and
/// its walls, the radii, the deposition's friction and gravity, the charges (their cavity)
/// and the seed. Left out: the soil's material (its contact laws, elastic constants and bulk
/// density: the shipped dry and wet DOB 50 cases share one packing, the final settling
/// under the case's own laws moving the spheres by a fraction of their overlaps), the
/// domain, the gas and the shells (not in the packing).
pub fn fingerprinted_values(case: &Case) -> String {
    let Some(d) = case.dem.as_ref() else {
        return String::new();
    };
    let mut s = format!(
        "dem.soil.min = {:?}\ndem.soil.max = {:?}\ndem.box_walls = {}\ndem.radius = {:?}\n\
         dem.radius_spread = {:?}\ndem.packing_friction = {:?}\n\
         dem.packing_gravity_factor = {:?}\ndem.gravity = {:?}\nrun.seed = {}\n",
        d.soil.min,
        d.soil.max,
        d.box_walls,
        d.radius,
        d.radius_spread,
        d.packing_friction,
        d.packing_gravity_factor,
        d.gravity,
        case.run.seed
    );
    for (i, c) in case.charges.iter().enumerate() {
        s += &format!("charges.{i}.geometry = {:?}\n", c.geometry);
    }
    s
}

/// FNV-1a of [`fingerprinted_values`].
pub fn case_fingerprint(case: &Case) -> u64 {
    fnv1a(fingerprinted_values(case).as_bytes())
}

/// A packing file as read.
#[derive(Debug, Clone)]
pub struct Packing {
    /// Centre and radius of each sphere, m.
    pub spheres: Vec<(Vec3, f64)>,
    /// The line of the file each sphere is on (from 1).
    pub lines: Vec<usize>,
    /// `fnv1a` of the file's bytes.
    pub fnv1a: u64,
    /// The header, with the line of each of its keys; None in a file written before v2.
    pub header: Option<(PackingHeader, HeaderLines)>,
}

/// The line (from 1) of each key of a header.
#[derive(Debug, Clone, Copy, Default)]
pub struct HeaderLines {
    pub soil: usize,
    pub spheres: usize,
    pub radius: usize,
    pub case_fingerprint: usize,
}

/// Read a packing file written by [`write_packing`] (or one without a header, written
/// before v2). Only the file's own form is checked here; [`check_against_case`] checks it
/// against the case.
pub fn read_packing(path: &Path) -> Result<Packing, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let at = |n: usize| format!("{}:{n}", path.display());
    let mut keys: Vec<(usize, &str, &str)> = vec![];
    let mut columns = None;
    let mut lines = text.lines().enumerate().map(|(n, l)| (n + 1, l));
    let versioned = text.lines().next().map(str::trim) == Some(PACKING_MAGIC);
    for (n, line) in lines.by_ref() {
        let line = line.trim();
        if line == PACKING_HEADER {
            columns = Some(n);
            break;
        }
        if n == 1 && !versioned {
            if line.starts_with("# brisance packing") {
                return Err(format!(
                    "{}: `{line}` is a format this brisance does not read (it reads \
                     `{PACKING_MAGIC}` and files without a header)",
                    at(1)
                ));
            }
            return Err(format!(
                "{}: not a packing file (first line `{PACKING_MAGIC}` or `{PACKING_HEADER}` \
                 expected)",
                at(1)
            ));
        }
        if n == 1 {
            continue;
        }
        match line.strip_prefix('#').and_then(|l| l.split_once('=')) {
            Some((k, v)) => keys.push((n, k.trim(), v.trim())),
            None if line.starts_with('#') || line.is_empty() => {}
            None => {
                return Err(format!(
                    "{}: `{line}` in the header (`# key = value` lines, then the column \
                     line `{PACKING_HEADER}`)",
                    at(n)
                ))
            }
        }
    }
    if columns.is_none() {
        return Err(format!(
            "{}: no column line `{PACKING_HEADER}` after the header",
            path.display()
        ));
    }
    let header = versioned.then(|| parse_header(path, &keys)).transpose()?;
    let (mut spheres, mut at_line) = (vec![], vec![]);
    for (n, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{}: {e}", at(n)))?;
        if v.len() != 4 || !v.iter().all(|x| x.is_finite()) || v[3] <= 0.0 {
            return Err(format!(
                "{}: expected x, y, z and a radius > 0, found `{line}`",
                at(n)
            ));
        }
        spheres.push(([v[0], v[1], v[2]], v[3]));
        at_line.push(n);
    }
    Ok(Packing {
        spheres,
        lines: at_line,
        fnv1a: fnv1a(text.as_bytes()),
        header,
    })
}

fn parse_header(
    path: &Path,
    keys: &[(usize, &str, &str)],
) -> Result<(PackingHeader, HeaderLines), String> {
    let get = |key: &str| -> Result<(usize, &str), String> {
        keys.iter()
            .find(|k| k.1 == key)
            .map(|k| (k.0, k.2))
            .ok_or(format!(
                "{}: the header has no `# {key} = ...` line",
                path.display()
            ))
    };
    let bad = |n: usize, key: &str, v: &str, what: &str| {
        format!(
            "{}:{n}: header `{key}`: `{v}` is not {what}",
            path.display()
        )
    };
    let number = |key: &str| -> Result<(usize, f64), String> {
        let (n, v) = get(key)?;
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok((n, x)),
            _ => Err(bad(n, key, v, "a number")),
        }
    };
    let point = |key: &str| -> Result<(usize, Vec3), String> {
        let (n, v) = get(key)?;
        let inner = v.strip_prefix('[').and_then(|v| v.strip_suffix(']'));
        let x: Option<Vec<f64>> = inner.and_then(|i| {
            i.split(',')
                .map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
                .collect()
        });
        match x.as_deref() {
            Some(&[a, b, c]) => Ok((n, [a, b, c])),
            _ => Err(bad(n, key, v, "a point [x, y, z]")),
        }
    };
    let (soil_line, soil_min) = point("soil_min")?;
    let (_, soil_max) = point("soil_max")?;
    let (spheres_line, spheres) = {
        let (n, v) = get("spheres")?;
        (
            n,
            v.parse::<usize>()
                .map_err(|_| bad(n, "spheres", v, "a count"))?,
        )
    };
    let (radius_line, radius_min) = number("radius_min")?;
    let (_, radius_max) = number("radius_max")?;
    let (fp_line, case_fingerprint) = {
        let (n, v) = get("case_fingerprint")?;
        let f = u64::from_str_radix(v, 16).map_err(|_| bad(n, "case_fingerprint", v, "hex"))?;
        (n, f)
    };
    Ok((
        PackingHeader {
            soil_min,
            soil_max,
            spheres,
            radius_min,
            radius_max,
            case_fingerprint,
        },
        HeaderLines {
            soil: soil_line,
            spheres: spheres_line,
            radius: radius_line,
            case_fingerprint: fp_line,
        },
    ))
}

/// Write the spheres of a part, in id order, with every digit of their positions, under
/// `header`.
pub fn write_packing(path: &Path, part: &DemPart, header: &PackingHeader) -> Result<(), String> {
    let mut order: Vec<usize> = (0..part.len()).collect();
    order.sort_unstable_by_key(|&i| part.id[i]);
    let mut s = String::with_capacity(80 * part.len() + 400);
    s.push_str(&header.text());
    s.push_str(PACKING_HEADER);
    s.push('\n');
    for i in order {
        let x = part.x[i];
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e}\n",
            x[0], x[1], x[2], part.radius[i]
        ));
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

/// What a packing's check leaves for the user: notes, and warnings of what may be wrong but
/// is not refused.
#[derive(Debug, Clone, Default)]
pub struct PackingNotes {
    pub notes: Vec<String>,
    pub warnings: Vec<String>,
}

/// Round-off allowed between a header's box and radii and the case's: values written with
/// every digit come back exactly, but a case may give them in other units.
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

/// Check `p`, the packing file `file` (as `dem.packing` names it), against `case`:
/// - with a header: the sphere count is the header's (a file cut short is refused), the
///   header's box is the case's `dem.soil`, its radius range the case's `dem.radius` and
///   `dem.radius_spread`, and every radius within it; a case fingerprint other than the
///   case's is a warning (decision D47);
/// - always: every sphere's centre inside the soil box, allowing half its radius (the
///   packer cuts at the centres and the column springs back by a fraction of the radius
///   after the cut); the packing fraction, which sets the sphere density, within
///   [`PLAUSIBLE_PACKING_FRACTION`] (a warning: hand-made piles for tests are sparse);
/// - without a header: a note that the file has none, so that the count and box could not
///   be checked.
///
/// `soil_volume` is the soil's volume (the box less the charges in it), m^3.
pub fn check_against_case(
    case: &Case,
    file: &str,
    p: &Packing,
    soil_volume: f64,
) -> Result<PackingNotes, String> {
    let d = case.dem.as_ref().ok_or("the case has no [dem] table")?;
    let mut out = PackingNotes::default();
    let fmt3 = |x: Vec3| format!("[{}, {}, {}]", x[0], x[1], x[2]);
    if let Some((h, at)) = &p.header {
        if p.spheres.len() != h.spheres {
            let why = if p.spheres.len() < h.spheres {
                "the file is cut (made again by `brisance pack CASE`)"
            } else {
                "spheres were added after it was written"
            };
            return Err(format!(
                "dem.packing: {file}: holds {} spheres, its header says {} (line {}): {why}",
                p.spheres.len(),
                h.spheres,
                at.spheres
            ));
        }
        if !(0..3).all(|k| same(h.soil_min[k], d.soil.min[k]) && same(h.soil_max[k], d.soil.max[k]))
        {
            return Err(format!(
                "dem.packing: {file}:{}: packed for the soil box min {} max {}, not the case's \
                 dem.soil (min {}, max {}); `brisance pack CASE` packs this box",
                at.soil,
                fmt3(h.soil_min),
                fmt3(h.soil_max),
                fmt3(d.soil.min),
                fmt3(d.soil.max)
            ));
        }
        let (r, s) = (d.radius, d.radius_spread);
        if !same(h.radius_min, r * (1.0 - s)) || !same(h.radius_max, r * (1.0 + s)) {
            return Err(format!(
                "dem.packing: {file}:{}: radii drawn from {:e} .. {:e} m, not from the case's \
                 dem.radius = {r:e} m and dem.radius_spread = {s} ({:e} .. {:e} m)",
                at.radius,
                h.radius_min,
                h.radius_max,
                r * (1.0 - s),
                r * (1.0 + s)
            ));
        }
        for (i, (_, radius)) in p.spheres.iter().enumerate() {
            if !(*radius >= h.radius_min * (1.0 - 1e-9) && *radius <= h.radius_max * (1.0 + 1e-9)) {
                return Err(format!(
                    "dem.packing: {file}:{}: radius {radius:e} m is outside the header's \
                     range {:e} .. {:e} m (line {})",
                    p.lines[i], h.radius_min, h.radius_max, at.radius
                ));
            }
        }
        let own = case_fingerprint(case);
        if h.case_fingerprint != own {
            out.warnings.push(format!(
                "dem.packing: {file}:{}: packed for a case of fingerprint {:016x}, this case's \
                 is {own:016x}: its soil box, sphere count and radii agree, so it loads, but \
                 one of the soil box's walls, the deposition's friction or gravity, the \
                 charges or the seed differs (docs/soil-coupling.md section 5)",
                at.case_fingerprint, h.case_fingerprint
            ));
        }
    } else {
        out.notes.push(format!(
            "dem.packing: {file} has no header (written before v2): its sphere count and soil \
             box cannot be checked against the case; `brisance pack CASE` writes one that has"
        ));
    }
    let (lo, hi) = (d.soil.min, d.soil.max);
    for (i, (x, r)) in p.spheres.iter().enumerate() {
        if !(0..3).all(|k| x[k] >= lo[k] - 0.5 * r && x[k] <= hi[k] + 0.5 * r) {
            return Err(format!(
                "dem.packing: {file}:{}: the sphere at ({:.4}, {:.4}, {:.4}) m lies outside \
                 the soil box dem.soil (min {}, max {}) by more than half its radius",
                p.lines[i],
                x[0],
                x[1],
                x[2],
                fmt3(lo),
                fmt3(hi)
            ));
        }
    }
    let sphere_volume: f64 = p.spheres.iter().map(|s| 4.0 / 3.0 * PI * s.1.powi(3)).sum();
    let phi = sphere_volume / soil_volume;
    let (a, b) = PLAUSIBLE_PACKING_FRACTION;
    if !(a..=b).contains(&phi) {
        let bulk = d.bulk_density.unwrap_or(1620.0);
        out.warnings.push(format!(
            "dem.packing: {file}: its {} spheres fill {phi:.3} of the soil volume, outside \
             {a} .. {b} for a sand: scaled to dem.bulk_density = {bulk} kg/m^3, the sphere \
             density is {:.0} kg/m^3 (a sand grain's is about 2650)",
            p.spheres.len(),
            bulk / phi
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference values of the 64-bit FNV-1a hash (Fowler, Noll and Vo).
    #[test]
    fn fnv1a_gives_the_published_values() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
    }
}

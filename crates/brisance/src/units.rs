//! SI values in case files, given as plain numbers or as strings with a unit
//! (`"150 mm"`, `"0.4 ms"`, `"6.93 km/s"`, `"1.275 kg/m3"`). Everything inside the engine is SI.

use serde::{Deserialize, Deserializer};

enum NumOrStr {
    Num(f64),
    Int(i64),
    Str(String),
}

impl<'de> Deserialize<'de> for NumOrStr {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = NumOrStr;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "a number in SI units or a string with a unit, such as 0.4e-3 or \"0.4 ms\"",
                )
            }
            fn visit_f64<E>(self, v: f64) -> Result<NumOrStr, E> {
                Ok(NumOrStr::Num(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<NumOrStr, E> {
                Ok(NumOrStr::Int(v))
            }
            fn visit_u64<E>(self, v: u64) -> Result<NumOrStr, E> {
                Ok(NumOrStr::Num(v as f64))
            }
            fn visit_str<E>(self, v: &str) -> Result<NumOrStr, E> {
                Ok(NumOrStr::Str(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Clone, Copy)]
pub enum Kind {
    Length,
    Time,
    Density,
    EnergyDensity,
    Velocity,
    Pressure,
}

impl Kind {
    fn units(self) -> &'static [(&'static str, f64)] {
        match self {
            Kind::Length => &[
                ("m", 1.0),
                ("cm", 1e-2),
                ("mm", 1e-3),
                ("um", 1e-6),
                ("km", 1e3),
            ],
            Kind::Time => &[
                ("s", 1.0),
                ("ms", 1e-3),
                ("us", 1e-6),
                ("µs", 1e-6),
                ("ns", 1e-9),
            ],
            Kind::Density => &[
                ("kg/m3", 1.0),
                ("kg/m^3", 1.0),
                ("g/cm3", 1e3),
                ("g/cm^3", 1e3),
            ],
            Kind::EnergyDensity => &[
                ("J/m3", 1.0),
                ("J/m^3", 1.0),
                ("kJ/m3", 1e3),
                ("kJ/m^3", 1e3),
                ("MJ/m3", 1e6),
                ("MJ/m^3", 1e6),
                ("GJ/m3", 1e9),
                ("GJ/m^3", 1e9),
            ],
            Kind::Velocity => &[("m/s", 1.0), ("km/s", 1e3), ("mm/us", 1e3)],
            Kind::Pressure => &[
                ("Pa", 1.0),
                ("kPa", 1e3),
                ("MPa", 1e6),
                ("GPa", 1e9),
                ("bar", 1e5),
            ],
        }
    }
}

pub fn parse(s: &str, kind: Kind) -> Result<f64, String> {
    let s = s.trim();
    let split = s
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .unwrap_or(s.len());
    // 'e' may start a unit only if no digit follows; the units used here never start with e
    let (num, unit) = s.split_at(split);
    let num: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number with a unit"))?;
    let unit = unit.trim();
    if unit.is_empty() {
        return Ok(num);
    }
    for (u, f) in kind.units() {
        if *u == unit {
            return Ok(num * f);
        }
    }
    let allowed: Vec<&str> = kind.units().iter().map(|(u, _)| *u).collect();
    Err(format!(
        "unknown unit `{unit}` in `{s}`; allowed units: {}",
        allowed.join(", ")
    ))
}

fn value<'de, D: Deserializer<'de>>(d: D, kind: Kind) -> Result<f64, D::Error> {
    match NumOrStr::deserialize(d)? {
        NumOrStr::Num(x) => Ok(x),
        NumOrStr::Int(i) => Ok(i as f64),
        NumOrStr::Str(s) => parse(&s, kind).map_err(serde::de::Error::custom),
    }
}

pub fn de_length<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    value(d, Kind::Length)
}
pub fn de_time<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    value(d, Kind::Time)
}
pub fn de_opt_density<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    value(d, Kind::Density).map(Some)
}
pub fn de_opt_energy_density<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    value(d, Kind::EnergyDensity).map(Some)
}
pub fn de_opt_velocity<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    value(d, Kind::Velocity).map(Some)
}

pub fn de_pressure<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    value(d, Kind::Pressure)
}
pub fn de_opt_pressure<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    value(d, Kind::Pressure).map(Some)
}

/// A vector of `N` components, each a number in SI units or a string with a unit of `kind`.
fn vector<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
    kind: Kind,
) -> Result<[f64; N], D::Error> {
    let v: Vec<NumOrStr> = Vec::deserialize(d)?;
    if v.len() != N {
        return Err(serde::de::Error::custom(format!(
            "expected {N} components, found {}",
            v.len()
        )));
    }
    let mut out = [0.0; N];
    for (o, c) in out.iter_mut().zip(v) {
        *o = component(c, kind)?;
    }
    Ok(out)
}

/// A point or vector whose components may carry length units.
pub fn de_length3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    vector(d, Kind::Length)
}
/// In-plane coordinates `[u, v]` whose components may carry length units.
pub fn de_length2<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    vector(d, Kind::Length)
}
/// A velocity vector whose components may carry velocity units.
pub fn de_velocity3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    vector(d, Kind::Velocity)
}
pub fn de_opt_length2<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    de_length2(d).map(Some)
}

pub fn de_opt_length<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    value(d, Kind::Length).map(Some)
}

/// A length, or a word (such as "auto") that the caller's validation checks: a string that
/// does not read as a number with a length unit is kept as the word.
pub fn length_or_word(s: String) -> Result<f64, String> {
    match parse(&s, Kind::Length) {
        Ok(x) => Ok(x),
        Err(_) => Err(s),
    }
}

/// An optional point whose components may carry length units.
pub fn de_opt_length3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    de_length3(d).map(Some)
}

/// One component of a list: a number in SI units or a string with a unit of `kind`.
fn component<E: serde::de::Error>(c: NumOrStr, kind: Kind) -> Result<f64, E> {
    match c {
        NumOrStr::Num(x) => Ok(x),
        NumOrStr::Int(i) => Ok(i as f64),
        NumOrStr::Str(s) => parse(&s, kind).map_err(E::custom),
    }
}

/// A list of times, each a number in seconds or a string with a time unit.
pub fn de_time_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v: Vec<NumOrStr> = Vec::deserialize(d)?;
    v.into_iter().map(|c| component(c, Kind::Time)).collect()
}

/// A list of points, each component a number in metres or a string with a length unit.
pub fn de_length3_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
    let v: Vec<Vec<NumOrStr>> = Vec::deserialize(d)?;
    v.into_iter()
        .map(|p| {
            if p.len() != 3 {
                return Err(serde::de::Error::custom(format!(
                    "expected 3 components, found {}",
                    p.len()
                )));
            }
            let mut out = [0.0; 3];
            for (o, c) in out.iter_mut().zip(p) {
                *o = component(c, Kind::Length)?;
            }
            Ok(out)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn parses_units() {
        assert_eq!(parse("150 mm", Kind::Length).unwrap(), 0.15);
        assert!((parse("0.4 ms", Kind::Time).unwrap() - 4e-4).abs() < 1e-18);
        assert_eq!(parse("6.93 km/s", Kind::Velocity).unwrap(), 6930.0);
        assert_eq!(parse("1e-3", Kind::Time).unwrap(), 1e-3);
        assert!(parse("3 furlongs", Kind::Length)
            .unwrap_err()
            .contains("allowed units"));
    }
}

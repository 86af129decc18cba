//! The contact law in the vocabulary of LS-DYNA's `*CONTROL_DISCRETE_ELEMENT` (NORMK,
//! SHEARK, NDAMP, TDAMP, FRICS, FRICR, ...): the keyword table a case file gives for a law,
//! read into a [`ContactModel`] with every value checked, and written back with the defaults
//! filled in. The law itself is `contact.rs`.

use super::contact::{
    Cohesion, ContactModel, Damping, LinearStiffness, Normal, Rolling, Tangential,
    TangentialStiffness,
};

/// The keywords of a contact law and what each means; `from_keywords` reads them and
/// `keywords` writes them back with every default filled in.
pub const KEYWORDS: &[(&str, &str)] = &[
    ("normal", "normal slot: \"linear\" (default) or \"hertz\""),
    ("normk", "linear: scale factor of the bulk-modulus stiffness (LS-DYNA NORMK), default 0.01"),
    ("stiffness", "linear: a direct normal stiffness, N/m (instead of normk)"),
    ("sfp", "scale factor of the normal stiffness (LS-DYNA SFP), default 1"),
    ("tension", "let the normal spring-dashpot force pull (default false: clipped at zero)"),
    ("damping", "damping slot: \"none\", \"critical_fraction\" (ndamp, tdamp) or \"restitution\""),
    ("ndamp", "normal damping, fraction of critical (LS-DYNA NDAMP)"),
    ("tdamp", "tangential damping, fraction of critical (LS-DYNA TDAMP), default ndamp"),
    ("restitution", "coefficient of restitution the damping is set from"),
    ("tangential", "tangential slot: \"none\" or \"history\" (default when frics is given)"),
    ("sheark", "tangential / normal stiffness (LS-DYNA SHEARK), default 2/7 (linear), or \"mindlin\" (default for hertz)"),
    ("frics", "static friction coefficient (LS-DYNA FRICS; 0: no rotations, 3 DOF)"),
    ("fricd", "dynamic friction coefficient (LS-DYNA FRICD), default frics"),
    ("dc", "exponential decay coefficient from static to dynamic friction, s/m (LS-DYNA DC), default 0"),
    ("rolling", "rolling slot: \"none\" or \"constant_torque\" (default when fricr > 0)"),
    ("fricr", "rolling friction coefficient (LS-DYNA FRICR)"),
    ("cohesion", "cohesion slot: \"none\" or \"capillary\" (default when gamma is given)"),
    ("gamma", "liquid surface tension, N/m (LS-DYNA GAMMA)"),
    ("vol", "liquid bridge volume / volume of the smaller sphere (reconstructed reading of LS-DYNA VOL)"),
    ("ang", "contact angle, rad (LS-DYNA ANG)"),
    ("gap", "largest gap a bridge spans, m (LS-DYNA GAP), default: the rupture distance alone"),
];

fn get_f64(t: &toml::Table, k: &str) -> Result<Option<f64>, String> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::Float(x)) => Ok(Some(*x)),
        Some(toml::Value::Integer(x)) => Ok(Some(*x as f64)),
        Some(v) => Err(format!("contact.{k}: expected a number, got {v}")),
    }
}

fn get_str<'a>(t: &'a toml::Table, k: &str) -> Result<Option<&'a str>, String> {
    match t.get(k) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(v) => Err(format!("contact.{k}: expected a string, got {v}")),
    }
}

fn nonneg(k: &str, x: f64) -> Result<f64, String> {
    if x >= 0.0 && x.is_finite() {
        Ok(x)
    } else {
        Err(format!(
            "contact.{k}: must be a finite number >= 0, got {x}"
        ))
    }
}

/// Refuse a key that is not one of [`KEYWORDS`], listing those allowed.
fn known_keys(t: &toml::Table) -> Result<(), String> {
    for k in t.keys() {
        if !KEYWORDS.iter().any(|(name, _)| name == k) {
            let names: Vec<&str> = KEYWORDS.iter().map(|(n, _)| *n).collect();
            return Err(format!(
                "contact.{k}: unknown keyword; allowed: {}",
                names.join(", ")
            ));
        }
    }
    Ok(())
}

/// The normal slot: `normal`, with `normk` or `stiffness` for a linear spring.
fn normal_slot(t: &toml::Table) -> Result<Normal, String> {
    let f = |k: &str| get_f64(t, k);
    Ok(match get_str(t, "normal")?.unwrap_or("linear") {
        "linear" => match (f("normk")?, f("stiffness")?) {
            (Some(_), Some(_)) => {
                return Err("contact: give normk or stiffness, not both".into());
            }
            (_, Some(k)) => Normal::Linear(LinearStiffness::Direct {
                stiffness: nonneg("stiffness", k)?,
            }),
            (k, None) => Normal::Linear(LinearStiffness::Bulk {
                normk: nonneg("normk", k.unwrap_or(0.01))?,
            }),
        },
        "hertz" => {
            if f("normk")?.is_some() || f("stiffness")?.is_some() {
                return Err("contact: normk and stiffness belong to normal = \"linear\"".into());
            }
            Normal::Hertz
        }
        other => {
            return Err(format!(
                "contact.normal: {other:?} is not allowed: \"linear\" or \"hertz\""
            ))
        }
    })
}

/// The damping slot: `damping` (by default the kind its values imply), with `ndamp` and
/// `tdamp` or `restitution`.
fn damping_slot(t: &toml::Table) -> Result<Damping, String> {
    let f = |k: &str| get_f64(t, k);
    let (ndamp, tdamp, e) = (f("ndamp")?, f("tdamp")?, f("restitution")?);
    let damping_kind = match get_str(t, "damping")? {
        Some(s) => s,
        None if e.is_some() => "restitution",
        None if ndamp.is_some() || tdamp.is_some() => "critical_fraction",
        None => "none",
    };
    Ok(match damping_kind {
        "none" => Damping::None,
        "critical_fraction" => {
            let n = nonneg("ndamp", ndamp.ok_or("contact.ndamp: missing")?)?;
            Damping::CriticalFraction {
                normal: n,
                tangential: nonneg("tdamp", tdamp.unwrap_or(n))?,
            }
        }
        "restitution" => {
            let e = e.ok_or("contact.restitution: missing")?;
            if !(e > 0.0 && e <= 1.0) {
                return Err(format!("contact.restitution: must be in (0, 1], got {e}"));
            }
            Damping::Restitution { restitution: e }
        }
        other => {
            return Err(format!(
                "contact.damping: {other:?} is not allowed: \"none\", \"critical_fraction\" or \"restitution\""
            ))
        }
    })
}

/// The tangential slot: `tangential` (history by default when `frics` is given), with
/// `sheark` (whose default and `"mindlin"` depend on the `normal` law), `frics`, `fricd`
/// and `dc`.
fn tangential_slot(t: &toml::Table, normal: Normal) -> Result<Tangential, String> {
    let f = |k: &str| get_f64(t, k);
    let frics = f("frics")?;
    Ok(
        match get_str(t, "tangential")?.unwrap_or(if frics.is_some() { "history" } else { "none" })
        {
            "none" => Tangential::None,
            "history" => {
                let stiffness = match t.get("sheark") {
                    None => match normal {
                        Normal::Hertz => TangentialStiffness::Mindlin,
                        Normal::Linear(_) => TangentialStiffness::Ratio(2.0 / 7.0),
                    },
                    Some(toml::Value::String(s)) if s == "mindlin" => {
                        if !matches!(normal, Normal::Hertz) {
                            return Err(
                                "contact.sheark: \"mindlin\" needs normal = \"hertz\"".into()
                            );
                        }
                        TangentialStiffness::Mindlin
                    }
                    Some(_) => TangentialStiffness::Ratio(nonneg(
                        "sheark",
                        f("sheark")?.ok_or("contact.sheark: a number or \"mindlin\"")?,
                    )?),
                };
                let fs = nonneg("frics", frics.unwrap_or(0.0))?;
                Tangential::History {
                    stiffness,
                    friction_static: fs,
                    friction_dynamic: nonneg("fricd", f("fricd")?.unwrap_or(fs))?,
                    decay: nonneg("dc", f("dc")?.unwrap_or(0.0))?,
                }
            }
            other => {
                return Err(format!(
                    "contact.tangential: {other:?} is not allowed: \"none\" or \"history\""
                ))
            }
        },
    )
}

/// The rolling slot: `rolling` (a constant torque by default when `fricr > 0`), with
/// `fricr`.
fn rolling_slot(t: &toml::Table) -> Result<Rolling, String> {
    let fricr = get_f64(t, "fricr")?;
    Ok(
        match get_str(t, "rolling")?.unwrap_or(if fricr.is_some_and(|r| r > 0.0) {
            "constant_torque"
        } else {
            "none"
        }) {
            "none" => Rolling::None,
            "constant_torque" => Rolling::ConstantTorque {
                coefficient: nonneg("fricr", fricr.ok_or("contact.fricr: missing")?)?,
            },
            other => {
                return Err(format!(
                    "contact.rolling: {other:?} is not allowed: \"none\" or \"constant_torque\""
                ))
            }
        },
    )
}

/// The cohesion slot: `cohesion` (capillary by default when `gamma` is given), with
/// `gamma`, `ang`, `vol` and `gap`.
fn cohesion_slot(t: &toml::Table) -> Result<Cohesion, String> {
    let f = |k: &str| get_f64(t, k);
    let gamma = f("gamma")?;
    Ok(
        match get_str(t, "cohesion")?.unwrap_or(if gamma.is_some() { "capillary" } else { "none" })
        {
            "none" => Cohesion::None,
            "capillary" => Cohesion::Capillary {
                surface_tension: nonneg("gamma", gamma.ok_or("contact.gamma: missing")?)?,
                contact_angle: nonneg("ang", f("ang")?.unwrap_or(0.0))?,
                volume_fraction: nonneg("vol", f("vol")?.ok_or("contact.vol: missing")?)?,
                max_gap: match f("gap")? {
                    Some(g) => nonneg("gap", g)?,
                    None => f64::INFINITY,
                },
            },
            other => {
                return Err(format!(
                    "contact.cohesion: {other:?} is not allowed: \"none\" or \"capillary\""
                ))
            }
        },
    )
}

impl ContactModel {
    /// The law a keyword table describes (see [`KEYWORDS`]); unknown keys and values out of
    /// range are errors that name the key.
    pub fn from_keywords(t: &toml::Table) -> Result<ContactModel, String> {
        known_keys(t)?;
        let sfp = nonneg("sfp", get_f64(t, "sfp")?.unwrap_or(1.0))?;
        let normal = normal_slot(t)?;
        let damping = damping_slot(t)?;
        let tangential = tangential_slot(t, normal)?;
        let rolling = rolling_slot(t)?;
        let cohesion = cohesion_slot(t)?;
        let tension = match t.get("tension") {
            None => false,
            Some(toml::Value::Boolean(b)) => *b,
            Some(v) => return Err(format!("contact.tension: expected true or false, got {v}")),
        };
        Ok(ContactModel {
            normal,
            damping,
            tangential,
            rolling,
            cohesion,
            tension,
            stiffness_scale: sfp,
        })
    }

    /// The law as a keyword table with every value spelt out (what a run prints at start).
    pub fn keywords(&self) -> toml::Table {
        let mut t = toml::Table::new();
        let mut put = |k: &str, v: toml::Value| {
            t.insert(k.to_string(), v);
        };
        match self.normal {
            Normal::Linear(s) => {
                put("normal", "linear".into());
                match s {
                    LinearStiffness::Bulk { normk } => put("normk", normk.into()),
                    LinearStiffness::Direct { stiffness } => put("stiffness", stiffness.into()),
                }
            }
            Normal::Hertz => put("normal", "hertz".into()),
        }
        put("sfp", self.stiffness_scale.into());
        put("tension", self.tension.into());
        match self.damping {
            Damping::None => put("damping", "none".into()),
            Damping::CriticalFraction { normal, tangential } => {
                put("damping", "critical_fraction".into());
                put("ndamp", normal.into());
                put("tdamp", tangential.into());
            }
            Damping::Restitution { restitution } => {
                put("damping", "restitution".into());
                put("restitution", restitution.into());
            }
        }
        match self.tangential {
            Tangential::None => put("tangential", "none".into()),
            Tangential::History {
                stiffness,
                friction_static,
                friction_dynamic,
                decay,
            } => {
                put("tangential", "history".into());
                match stiffness {
                    TangentialStiffness::Ratio(r) => put("sheark", r.into()),
                    TangentialStiffness::Mindlin => put("sheark", "mindlin".into()),
                }
                put("frics", friction_static.into());
                put("fricd", friction_dynamic.into());
                put("dc", decay.into());
            }
        }
        match self.rolling {
            Rolling::None => put("rolling", "none".into()),
            Rolling::ConstantTorque { coefficient } => {
                put("rolling", "constant_torque".into());
                put("fricr", coefficient.into());
            }
        }
        match self.cohesion {
            Cohesion::None => put("cohesion", "none".into()),
            Cohesion::Capillary {
                surface_tension,
                contact_angle,
                volume_fraction,
                max_gap,
            } => {
                put("cohesion", "capillary".into());
                put("gamma", surface_tension.into());
                put("ang", contact_angle.into());
                put("vol", volume_fraction.into());
                if max_gap.is_finite() {
                    put("gap", max_gap.into());
                }
            }
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> toml::Table {
        s.parse().unwrap()
    }

    #[test]
    fn keywords_round_trip_and_errors() {
        let m = ContactModel::from_keywords(&table(
            "normk = 0.01\nndamp = 0.5\nfrics = 0.5\nfricr = 0.1\n",
        ))
        .unwrap();
        assert_eq!(
            m.damping,
            Damping::CriticalFraction {
                normal: 0.5,
                tangential: 0.5
            }
        );
        assert_eq!(m.rolling, Rolling::ConstantTorque { coefficient: 0.1 });
        assert!(matches!(
            m.tangential,
            Tangential::History { stiffness: TangentialStiffness::Ratio(r), friction_dynamic, .. }
                if (r - 2.0 / 7.0).abs() < 1e-15 && friction_dynamic == 0.5
        ));
        assert_eq!(ContactModel::from_keywords(&m.keywords()).unwrap(), m);
        let h = ContactModel::from_keywords(&table(
            "normal = \"hertz\"\nrestitution = 0.5\nfrics = 0.3\ngamma = 0.072\nvol = 0.01\ngap = 1e-4",
        ))
        .unwrap();
        assert_eq!(ContactModel::from_keywords(&h.keywords()).unwrap(), h);
        for bad in [
            "normk = -1",
            "normal = \"hooke\"",
            "frcs = 0.5",
            "restitution = 1.5",
            "normal = \"hertz\"\nnormk = 0.01",
            "sheark = \"mindlin\"\nfrics = 0.5",
        ] {
            assert!(ContactModel::from_keywords(&table(bad)).is_err(), "{bad}");
        }
    }
}

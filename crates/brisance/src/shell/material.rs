//! Shell materials: isotropic elasticity and the modified Johnson-Cook law (LS-DYNA
//! *MAT_107 form), with the plane-stress J2 return mapping used at every
//! through-thickness integration point.
//!
//! Return mapping: the plane-stress projected return of Simo & Taylor (1986), as set out in
//! Simo & Hughes, *Computational Inelasticity* (1998), section 3.4. The trial stress is
//! written in the common eigenbasis of the plane-stress elastic matrix and the projection
//! matrix P, so that the returned stress is an explicit function of the consistency parameter
//! and only one scalar equation remains. It is solved by Newton's method on the equivalent
//! plastic strain increment (the plastic multiplier of the equivalent-strain form), kept
//! inside a bisection bracket because the hardening term B eps_p^n has an infinite slope at
//! eps_p = 0 when n < 1. The strain-rate term uses deps_p/dt; the temperature is the one at
//! the start of the step and is updated afterwards (staggered).

use serde::{Deserialize, Serialize};

/// A shell material.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub enum Material {
    /// Isotropic linear elasticity (hypoelastic in the corotational frame).
    Elastic {
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
    },
    /// LS-DYNA *MAT_107 form: sigma_y = (A + B eps_p^n)(1 + epsdot_p/epsdot0)^C (1 - T*^m),
    /// T* = (T - T_room)/(T_melt - T_room) clamped to `[0, 1]`; dT = chi sigma_y deps_p /(rho Cp)
    /// when `adiabatic`.
    ModifiedJohnsonCook {
        density: f64,
        youngs_modulus: f64,
        poisson_ratio: f64,
        /// A, Pa.
        yield_stress: f64,
        /// B, Pa.
        hardening_modulus: f64,
        /// n.
        hardening_exponent: f64,
        /// C.
        rate_coefficient: f64,
        /// epsdot0, 1/s.
        reference_strain_rate: f64,
        /// m.
        thermal_exponent: f64,
        /// T_room, K (also the initial temperature).
        room_temperature: f64,
        /// T_melt, K.
        melting_temperature: f64,
        /// chi, fraction of plastic work converted to heat.
        taylor_quinney: f64,
        /// Cp, J/(kg K).
        heat_capacity: f64,
        adiabatic: bool,
    },
}

/// Named material presets with their sources.
pub fn preset(name: &str) -> Option<(Material, &'static str)> {
    match name {
        "AL-6XN" => Some((
            Material::ModifiedJohnsonCook {
                density: 8060.0,
                youngs_modulus: 195e9,
                poisson_ratio: 0.3,
                yield_stress: 410e6,
                hardening_modulus: 1902e6,
                hardening_exponent: 0.82,
                rate_coefficient: 0.024,
                reference_strain_rate: 1e-3,
                thermal_exponent: 1.03,
                room_temperature: 296.0,
                melting_temperature: 1700.0,
                taylor_quinney: 0.9,
                heat_capacity: 500.0,
                adiabatic: true,
            },
            "Borvik, Olovsson, Hanssen, Dharmasena, Hansson & Wadley (2011), J. Mech. Phys. \
             Solids 59, 940-958, as tabulated in Teng (2016), Table 1",
        )),
        "Weldox-700E" => Some((
            Material::ModifiedJohnsonCook {
                density: 7850.0,
                youngs_modulus: 210e9,
                poisson_ratio: 0.33,
                yield_stress: 819e6,
                hardening_modulus: 308e6,
                hardening_exponent: 0.64,
                rate_coefficient: 0.0098,
                reference_strain_rate: 5e-4,
                thermal_exponent: 1.0,
                room_temperature: 293.0,
                melting_temperature: 1800.0,
                taylor_quinney: 0.9,
                heat_capacity: 452.0,
                adiabatic: true,
            },
            "Dey, Borvik, Hopperstad, Leinum & Langseth (2004), Int. J. Impact Eng. 30, \
             1005-1038 (modified Johnson-Cook constants); density, elastic and thermal \
             constants are typical values for structural steel, to be confirmed",
        )),
        _ => None,
    }
}

/// Names accepted by [`preset`].
pub const PRESETS: [&str; 2] = ["AL-6XN", "Weldox-700E"];

/// State of one through-thickness integration point. Stress components are in the element's
/// corotational frame: [sigma_xx, sigma_yy, sigma_xy].
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct PointState {
    pub stress: [f64; 3],
    pub plastic_strain: f64,
    pub temperature: f64,
    /// Equivalent plastic strain rate of the last step, 1/s.
    pub plastic_strain_rate: f64,
}

/// What one stress update reports back to the element.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateResult {
    /// Thickness strain increment (elastic plane-stress part plus plastic incompressibility).
    pub deps_zz: f64,
    /// Plastic work per unit volume done in the step (midpoint rule), J/m^3.
    pub plastic_work: f64,
}

impl Material {
    pub fn density(&self) -> f64 {
        match *self {
            Material::Elastic { density, .. } | Material::ModifiedJohnsonCook { density, .. } => {
                density
            }
        }
    }
    pub fn youngs_modulus(&self) -> f64 {
        match *self {
            Material::Elastic { youngs_modulus, .. }
            | Material::ModifiedJohnsonCook { youngs_modulus, .. } => youngs_modulus,
        }
    }
    pub fn poisson_ratio(&self) -> f64 {
        match *self {
            Material::Elastic { poisson_ratio, .. }
            | Material::ModifiedJohnsonCook { poisson_ratio, .. } => poisson_ratio,
        }
    }
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus() / (2.0 * (1.0 + self.poisson_ratio()))
    }
    /// Plate (plane-stress longitudinal) wave speed sqrt(E / (rho (1 - nu^2))).
    pub fn plate_wave_speed(&self) -> f64 {
        let nu = self.poisson_ratio();
        (self.youngs_modulus() / (self.density() * (1.0 - nu * nu))).sqrt()
    }
    /// Initial temperature of the integration points (room temperature, or 293 K).
    pub fn initial_temperature(&self) -> f64 {
        match *self {
            Material::Elastic { .. } => 293.0,
            Material::ModifiedJohnsonCook {
                room_temperature, ..
            } => room_temperature,
        }
    }

    /// Checks the constants; the message names the offending one.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |v: f64, n: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "material: {n} must be positive and finite, got {v}"
                ))
            }
        };
        let nonneg = |v: f64, n: &str| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("material: {n} must be >= 0 and finite, got {v}"))
            }
        };
        pos(self.density(), "density")?;
        pos(self.youngs_modulus(), "youngs_modulus")?;
        let nu = self.poisson_ratio();
        if !(0.0..0.5).contains(&nu) {
            return Err(format!(
                "material: poisson_ratio must be in [0, 0.5), got {nu}"
            ));
        }
        if let Material::ModifiedJohnsonCook {
            yield_stress,
            hardening_modulus,
            hardening_exponent,
            rate_coefficient,
            reference_strain_rate,
            thermal_exponent,
            room_temperature,
            melting_temperature,
            taylor_quinney,
            heat_capacity,
            ..
        } = *self
        {
            pos(yield_stress, "yield_stress")?;
            nonneg(hardening_modulus, "hardening_modulus")?;
            pos(hardening_exponent, "hardening_exponent")?;
            nonneg(rate_coefficient, "rate_coefficient")?;
            pos(reference_strain_rate, "reference_strain_rate")?;
            pos(thermal_exponent, "thermal_exponent")?;
            pos(room_temperature, "room_temperature")?;
            if melting_temperature.is_nan() || melting_temperature <= room_temperature {
                return Err("material: melting_temperature must exceed room_temperature".into());
            }
            nonneg(taylor_quinney, "taylor_quinney")?;
            pos(heat_capacity, "heat_capacity")?;
        }
        Ok(())
    }

    /// Flow stress of the modified Johnson-Cook law, with its derivative with respect to the
    /// plastic strain increment `dep` (plastic rate dep/dt), at start-of-step temperature.
    /// Returns (sigma_y, dsigma_y/d dep). Elastic materials have no flow stress (infinite).
    pub fn flow_stress(&self, eps_p: f64, dep: f64, dt: f64, temperature: f64) -> (f64, f64) {
        match *self {
            Material::Elastic { .. } => (f64::INFINITY, 0.0),
            Material::ModifiedJohnsonCook {
                yield_stress: a,
                hardening_modulus: b,
                hardening_exponent: n,
                rate_coefficient: c,
                reference_strain_rate: r0,
                thermal_exponent: m,
                room_temperature: tr,
                melting_temperature: tm,
                ..
            } => {
                let ts = ((temperature - tr) / (tm - tr)).clamp(0.0, 1.0);
                let therm = if ts >= 1.0 { 0.0 } else { 1.0 - ts.powf(m) };
                let e = (eps_p + dep).max(0.0);
                let en = e.powf(n);
                let hard = a + b * en;
                let dhard = if e > 0.0 {
                    b * n * en / e
                } else {
                    f64::INFINITY
                };
                let rate = (dep / dt).max(0.0) / r0;
                let rf = (1.0 + rate).powf(c);
                let drf = c * rf / (1.0 + rate) / (r0 * dt);
                (hard * rf * therm, (dhard * rf + hard * drf) * therm)
            }
        }
    }

    /// Updates one integration point for the in-plane strain increment
    /// `de` = [de_xx, de_yy, dgamma_xy] (engineering shear) over a step `dt`: the elastic
    /// trial stress, the yield check at the start-of-step flow stress, and where it yields
    /// either the melted point (no strength) or the return mapping and its bookkeeping
    /// (plastic strain, rate, temperature, thickness strain, plastic work).
    pub fn update(&self, p: &mut PointState, de: [f64; 3], dt: f64) -> UpdateResult {
        let el = PlaneStress::of(self);
        let s0 = p.stress;
        let tr = el.trial(s0, de);
        let Some(jc) = self.johnson_cook() else {
            if dt > 0.0 {
                p.plastic_strain_rate = 0.0;
            }
            return el.elastic(p, s0, tr);
        };
        if dt.is_nan() || dt <= 0.0 {
            return el.elastic(p, s0, tr);
        }
        let rate_prev = p.plastic_strain_rate;
        p.plastic_strain_rate = 0.0;
        let eig = Eigen::of(tr);
        let seq_tr = eig.seq_trial();
        let flow = Flow::new(&jc, p, dt);
        if seq_tr <= flow.sy0 {
            return el.elastic(p, s0, tr);
        }
        if flow.sy0 <= 0.0 {
            return el.melted(p, s0, tr, de, dt);
        }
        let ret = Return {
            eig: &eig,
            k1: el.e / (3.0 * (1.0 - el.nu)),
            k2: 2.0 * el.g,
        };
        // First guess: the previous step's plastic rate, else an elastic-predictor estimate.
        let guess = if rate_prev > 0.0 {
            rate_prev * dt
        } else {
            (seq_tr - flow.sy0) / (3.0 * el.g)
        };
        let inc = ret.solve(&flow, guess);
        p.plastic_strain_rate = inc.x / dt;
        el.plastic(&jc, p, s0, ret.stress(inc.dg), &inc)
    }

    /// The modified Johnson-Cook constants, None for an elastic material.
    fn johnson_cook(&self) -> Option<JohnsonCook> {
        match *self {
            Material::Elastic { .. } => None,
            Material::ModifiedJohnsonCook {
                density,
                yield_stress,
                hardening_modulus,
                hardening_exponent,
                rate_coefficient,
                reference_strain_rate,
                thermal_exponent,
                room_temperature,
                melting_temperature,
                taylor_quinney,
                heat_capacity,
                adiabatic,
                ..
            } => Some(JohnsonCook {
                density,
                ca: yield_stress,
                cb: hardening_modulus,
                cn: hardening_exponent,
                cc: rate_coefficient,
                r0: reference_strain_rate,
                cm: thermal_exponent,
                t_room: room_temperature,
                t_melt: melting_temperature,
                taylor_quinney,
                heat_capacity,
                adiabatic,
            }),
        }
    }
}

/// The constants of [`Material::ModifiedJohnsonCook`] under the names of the law.
struct JohnsonCook {
    density: f64,
    ca: f64,
    cb: f64,
    cn: f64,
    cc: f64,
    r0: f64,
    cm: f64,
    t_room: f64,
    t_melt: f64,
    taylor_quinney: f64,
    heat_capacity: f64,
    adiabatic: bool,
}

/// Plane-stress elasticity: E, nu, G and the plane-stress modulus E / (1 - nu^2).
struct PlaneStress {
    e: f64,
    nu: f64,
    g: f64,
    ep: f64,
}

impl PlaneStress {
    fn of(m: &Material) -> Self {
        let e = m.youngs_modulus();
        let nu = m.poisson_ratio();
        PlaneStress {
            e,
            nu,
            g: e / (2.0 * (1.0 + nu)),
            ep: e / (1.0 - nu * nu),
        }
    }

    /// The elastic trial stress from the start stress `s0`.
    fn trial(&self, s0: [f64; 3], de: [f64; 3]) -> [f64; 3] {
        let (nu, ep, g) = (self.nu, self.ep, self.g);
        [
            s0[0] + ep * (de[0] + nu * de[1]),
            s0[1] + ep * (nu * de[0] + de[1]),
            s0[2] + g * de[2],
        ]
    }

    /// An elastic step to the stress `s`.
    fn elastic(&self, p: &mut PointState, s0: [f64; 3], s: [f64; 3]) -> UpdateResult {
        let (e, nu) = (self.e, self.nu);
        p.stress = s;
        UpdateResult {
            deps_zz: -nu / e * (s[0] + s[1] - s0[0] - s0[1]),
            plastic_work: 0.0,
        }
    }

    /// Melted: no strength. The in-plane stress vanishes; the plastic strain takes up the
    /// trial elastic strain, and the thickness follows volume conservation.
    fn melted(
        &self,
        p: &mut PointState,
        s0: [f64; 3],
        tr: [f64; 3],
        de: [f64; 3],
        dt: f64,
    ) -> UpdateResult {
        let (e, nu, g) = (self.e, self.nu, self.g);
        let ee = [
            (tr[0] - nu * tr[1]) / e,
            (tr[1] - nu * tr[0]) / e,
            tr[2] / g,
        ];
        let ezz = -(ee[0] + ee[1]);
        let dep =
            (2.0 / 3.0 * (ee[0] * ee[0] + ee[1] * ee[1] + ezz * ezz + 0.5 * ee[2] * ee[2])).sqrt();
        // The work of the start stress over the step's plastic strain (midpoint rule with
        // zero end stress), consistent with the element's stress work.
        let w = 0.5 * (s0[0] * ee[0] + s0[1] * ee[1] + s0[2] * ee[2]);
        p.stress = [0.0; 3];
        p.plastic_strain += dep;
        p.plastic_strain_rate = dep / dt;
        UpdateResult {
            deps_zz: -(de[0] + de[1]),
            plastic_work: w,
        }
    }

    /// The end of a plastic step: the returned stress `s` after the increment `inc`;
    /// heating, thickness strain and plastic work.
    fn plastic(
        &self,
        jc: &JohnsonCook,
        p: &mut PointState,
        s0: [f64; 3],
        s: [f64; 3],
        inc: &Increment,
    ) -> UpdateResult {
        let (e, nu) = (self.e, self.nu);
        let (x, dg, sy) = (inc.x, inc.dg, inc.sy);
        // Plastic flow dg * P s: its in-plane trace is dg (s_xx + s_yy) / 3.
        let dzz_p = -dg * (s[0] + s[1]) / 3.0;
        let dzz_e = -nu / e * (s[0] + s[1] - s0[0] - s0[1]);
        p.stress = s;
        p.plastic_strain += x;
        if jc.adiabatic {
            p.temperature += jc.taylor_quinney * sy * x / (jc.density * jc.heat_capacity);
        }
        // Plastic work by the midpoint rule, like the element's stress work, so that stress
        // work minus plastic work is exactly the stored elastic energy. The plastic strain
        // increment is dg P s (engineering shear).
        let dp = [
            dg * (2.0 * s[0] - s[1]) / 3.0,
            dg * (2.0 * s[1] - s[0]) / 3.0,
            2.0 * dg * s[2],
        ];
        let w = 0.5 * ((s0[0] + s[0]) * dp[0] + (s0[1] + s[1]) * dp[1] + (s0[2] + s[2]) * dp[2]);
        UpdateResult {
            deps_zz: dzz_e + dzz_p,
            plastic_work: w,
        }
    }
}

/// The trial stress in the eigen-coordinates shared by the plane-stress elastic matrix and
/// P, with the two parts of its squared equivalent stress.
struct Eigen {
    a1: f64,
    a2: f64,
    a3: f64,
    q1: f64,
    q2: f64,
}

impl Eigen {
    fn of(tr: [f64; 3]) -> Self {
        let r2 = std::f64::consts::FRAC_1_SQRT_2;
        let a1 = (tr[0] + tr[1]) * r2;
        let a2 = (tr[0] - tr[1]) * r2;
        let a3 = tr[2];
        Eigen {
            a1,
            a2,
            a3,
            q1: a1 * a1 / 3.0,
            q2: a2 * a2 + 2.0 * a3 * a3,
        }
    }

    /// Von Mises equivalent of the trial stress.
    fn seq_trial(&self) -> f64 {
        (1.5 * (self.q1 + self.q2)).sqrt()
    }
}

/// Flow stress and slope in the plastic strain increment x, at the start temperature (the
/// law of `flow_stress`, with the temperature factor taken out of the loop and no power
/// evaluated at zero plastic strain or room temperature).
struct Flow {
    ca: f64,
    cb: f64,
    cn: f64,
    cc: f64,
    /// 1 / (epsdot0 dt)
    ia: f64,
    ep0: f64,
    therm: f64,
    /// Flow stress at the start of the step.
    sy0: f64,
}

impl Flow {
    fn new(jc: &JohnsonCook, p: &PointState, dt: f64) -> Self {
        let ts = ((p.temperature - jc.t_room) / (jc.t_melt - jc.t_room)).clamp(0.0, 1.0);
        let therm = if ts >= 1.0 {
            0.0
        } else if ts > 0.0 {
            1.0 - ts.powf(jc.cm)
        } else {
            1.0
        };
        let ep0 = p.plastic_strain;
        let sy0 = if ep0 > 0.0 {
            (jc.ca + jc.cb * ep0.powf(jc.cn)) * therm
        } else {
            jc.ca * therm
        };
        Flow {
            ca: jc.ca,
            cb: jc.cb,
            cn: jc.cn,
            cc: jc.cc,
            ia: 1.0 / (jc.r0 * dt),
            ep0,
            therm,
            sy0,
        }
    }

    fn at(&self, x: f64) -> (f64, f64) {
        let (ca, cb, cn, cc, ia, therm) = (self.ca, self.cb, self.cn, self.cc, self.ia, self.therm);
        let e = self.ep0 + x;
        let en = (cn * e.ln()).exp();
        let hard = ca + cb * en;
        let dhard = cb * cn * en / e;
        let rf = (cc * (x * ia).ln_1p()).exp();
        let drf = cc * rf * ia / (1.0 + x * ia);
        (hard * rf * therm, (dhard * rf + hard * drf) * therm)
    }
}

/// The return from the trial stress as a function of the consistency parameter dg, with the
/// eigenvalues k1 = E / (3 (1 - nu)) and k2 = 2 G of the plane-stress elastic matrix times P.
struct Return<'a> {
    eig: &'a Eigen,
    k1: f64,
    k2: f64,
}

impl Return<'_> {
    /// sigma_eq after return, and its slope in dg.
    fn seq_of(&self, dg: f64) -> (f64, f64) {
        let (q1, q2, k1, k2) = (self.eig.q1, self.eig.q2, self.k1, self.k2);
        let f1 = 1.0 / (1.0 + k1 * dg);
        let f2 = 1.0 / (1.0 + k2 * dg);
        let phi2 = q1 * f1 * f1 + q2 * f2 * f2;
        let s = (1.5 * phi2).sqrt();
        let dphi2 = -2.0 * q1 * k1 * f1 * f1 * f1 - 2.0 * q2 * k2 * f2 * f2 * f2;
        let ds = if s > 0.0 { 0.75 * dphi2 / s } else { 0.0 };
        (s, ds)
    }

    /// The returned stress at dg.
    fn stress(&self, dg: f64) -> [f64; 3] {
        let r2 = std::f64::consts::FRAC_1_SQRT_2;
        let f1 = 1.0 / (1.0 + self.k1 * dg);
        let f2 = 1.0 / (1.0 + self.k2 * dg);
        let b1 = self.eig.a1 * f1;
        let b2 = self.eig.a2 * f2;
        [(b1 + b2) * r2, (b1 - b2) * r2, self.eig.a3 * f2]
    }

    /// Residual in the equivalent plastic strain increment x, in logarithms:
    /// g = ln seq(dg(x)) - ln sy(x), dg = 3 x / (2 sy(x)). g decreases with x from
    /// g(0+) > 0. Newton runs on u = ln x: the rate term (1 + x / (epsdot0 dt))^C is
    /// then nearly linear and every term has a bounded slope, which x itself lacks.
    /// Returns (g, dg/du, dg, sy).
    fn resid(&self, flow: &Flow, x: f64) -> (f64, f64, f64, f64) {
        let (sy, dsy) = flow.at(x);
        let dg = 1.5 * x / sy;
        let (s, ds) = self.seq_of(dg);
        let ddg = 1.5 / sy - 1.5 * x * dsy / (sy * sy);
        let gx = ds * ddg / s - dsy / sy;
        ((s / sy).ln(), x * gx, dg, sy)
    }

    /// The plastic strain increment from the first guess.
    /// Safeguarded Newton: steps capped at 2 in u (a factor 7 in x; below x ~ epsdot0 dt the
    /// rate term flattens out and an uncapped step would shoot across), bisection when a
    /// step leaves the bracket. Stops when seq and sy agree to 1e-12 relative.
    fn solve(&self, flow: &Flow, guess: f64) -> Increment {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut u = guess.ln();
        let (mut dg, mut sy);
        let mut it = 0;
        loop {
            let (r, ru, dgi, syi) = self.resid(flow, u.exp());
            (dg, sy) = (dgi, syi);
            it += 1;
            if r > 0.0 {
                lo = u;
            } else {
                hi = u;
            }
            if r.abs() < 1e-12 || it >= 60 {
                break;
            }
            let step = if ru < 0.0 && (r / ru).is_finite() {
                (-r / ru).clamp(-2.0, 2.0)
            } else if r > 0.0 {
                2.0
            } else {
                -2.0
            };
            let mut un = u + step;
            if un <= lo || un >= hi {
                // (A step points towards the root, so it can only cross a finite end.)
                un = if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    u + 0.5 * step
                };
            }
            if (un - u).abs() < 1e-13 {
                break;
            }
            u = un;
        }
        Increment { x: u.exp(), dg, sy }
    }
}

/// The result of the return mapping: the equivalent plastic strain increment x, with the
/// consistency parameter dg and the flow stress sy at it.
struct Increment {
    x: f64,
    dg: f64,
    sy: f64,
}

/// Von Mises equivalent of a plane stress [sxx, syy, sxy].
pub fn von_mises(s: [f64; 3]) -> f64 {
    (s[0] * s[0] + s[1] * s[1] - s[0] * s[1] + 3.0 * s[2] * s[2]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        for n in PRESETS {
            let (m, src) = preset(n).unwrap();
            m.validate().unwrap();
            assert!(!src.is_empty());
        }
        assert!(preset("nope").is_none());
    }

    /// Return lands on the yield surface (1e-9 relative: Newton tolerance is 1e-12) for a
    /// biaxial, sheared, strongly plastic increment.
    #[test]
    fn return_on_yield_surface() {
        let (m, _) = preset("Weldox-700E").unwrap();
        let mut p = PointState {
            temperature: m.initial_temperature(),
            ..Default::default()
        };
        let dt = 1e-6;
        for k in 0..50 {
            let de = [2e-3, -0.7e-3 + 1e-5 * k as f64, 1.5e-3];
            let eps0 = p.plastic_strain;
            let t0 = p.temperature;
            let r = m.update(&mut p, de, dt);
            let dep = p.plastic_strain - eps0;
            if dep > 0.0 {
                let (sy, _) = m.flow_stress(eps0, dep, dt, t0);
                let se = von_mises(p.stress);
                assert!((se - sy).abs() < 1e-9 * sy, "{se} vs {sy}");
                assert!(r.plastic_work > 0.0);
            }
        }
        assert!(p.plastic_strain > 0.05);
        assert!(p.temperature > m.initial_temperature());
    }

    /// At the melting temperature the flow stress is zero and the stress returns to zero.
    #[test]
    fn melted_has_no_strength() {
        let (m, _) = preset("AL-6XN").unwrap();
        let mut p = PointState {
            temperature: 1800.0,
            ..Default::default()
        };
        m.update(&mut p, [1e-3, 0.0, 0.0], 1e-6);
        assert_eq!(p.stress, [0.0; 3]);
        assert!(p.plastic_strain > 0.0);
    }
}

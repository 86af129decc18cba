//! The one contact law of the DEM spheres, made of independent slots (normal, damping,
//! tangential, rolling, cohesion), each an enum chosen from the keyword table of
//! `keywords.rs` ([`KEYWORDS`](super::keywords::KEYWORDS)).
//! The same [`evaluate`] serves sphere-sphere, sphere-plane, sphere-box and sphere-triangle
//! contacts: the geometry routine of the contact (see `walls.rs` and the sphere pair in
//! `pass.rs`) gives the normal, the overlap and the relative velocity at the contact point,
//! and [`Pair`] the effective radius, mass and elastic constants of the two sides, a rigid
//! or flat side having infinite ones. See docs/dem-model.md for the formulas and sources.
//!
//! Sign convention: the normal points from sphere `i` (the sphere the contact is evaluated
//! for) towards the other body; the overlap is positive when the bodies interpenetrate and
//! its negative is the gap; the relative velocity is that of `i`'s surface minus the other
//! surface's, at the contact point, so its normal component is the rate of overlap.
//!
//! Evaluated from either side of a sphere pair (normal, velocities and spring all negated),
//! the law gives exactly negated forces: every operation it does is odd in those inputs and
//! symmetric in the two bodies, in IEEE arithmetic as well (`a - b == -(b - a)`). The part
//! relies on that to evaluate each pair once and give the partner the negated result: the
//! sums are those each side's own evaluation would give, and Newton's third law holds bit
//! for bit.

pub use super::pair::{series, Body, Grain, Pair};
use crate::geometry::{add, cross, dot, norm, scale, sub, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Normal elastic force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Normal {
    /// Linear spring `k delta` (Cundall & Strack 1979).
    Linear(LinearStiffness),
    /// Hertz: `4/3 E* sqrt(R*) delta^(3/2)` (Hertz 1882; Johnson 1985, ch. 4).
    Hertz,
}

/// Stiffness of the linear normal spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearStiffness {
    /// LS-DYNA's form: `NORMK K_i R_i K_j R_j / (K_i R_i + K_j R_j)`, `K` the bulk modulus of
    /// each side (a rigid or flat side drops out: `NORMK K_i R_i`).
    Bulk { normk: f64 },
    /// A given stiffness, N/m, the same for every pair.
    Direct { stiffness: f64 },
}

/// Viscous damping of the normal and tangential springs, as fractions of critical damping
/// `zeta`: `c = 2 zeta sqrt(m* k)`, with `k` the tangent stiffness of the spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Damping {
    None,
    /// LS-DYNA NDAMP and TDAMP.
    CriticalFraction {
        normal: f64,
        tangential: f64,
    },
    /// A coefficient of restitution, converted to `zeta` (both springs): for a linear spring
    /// exactly, `zeta = -ln e / sqrt(pi^2 + ln^2 e)`; for Hertz by the relation LIGGGHTS uses
    /// (`zeta = sqrt(5/6) (-ln e) / sqrt(pi^2 + ln^2 e)` on the tangent stiffness
    /// `2 E* sqrt(R* delta)`, after Tsuji, Tanaka & Ishida 1992), which gives a restitution
    /// that does not depend on the impact speed but only approximates `e`
    /// (docs/dem-model.md reports the measured one).
    Restitution {
        restitution: f64,
    },
}

/// Stiffness of the tangential spring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentialStiffness {
    /// A fraction of the normal tangent stiffness (LS-DYNA SHEARK).
    Ratio(f64),
    /// Mindlin (1949): `8 G* sqrt(R* delta)`.
    Mindlin,
}

/// Tangential force: an incremental spring with Coulomb's limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tangential {
    None,
    /// `mu = friction_dynamic + (friction_static - friction_dynamic) exp(-decay |v_t|)`
    /// (LS-DYNA FRICS, FRICD, DC).
    History {
        stiffness: TangentialStiffness,
        friction_static: f64,
        friction_dynamic: f64,
        decay: f64,
    },
}

/// Rolling resistance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rolling {
    None,
    /// A torque `FRICR |F_n| R*` against the relative spin, capped so that it cannot reverse
    /// the relative spin within a step (Ai, Chen, Rotter & Ooi 2011, model A).
    ConstantTorque {
        coefficient: f64,
    },
}

/// Attraction between the surfaces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cohesion {
    None,
    /// Liquid bridge (Rabinovich, Esayanur & Moudgil 2005) with the rupture distance of
    /// Lian, Thornton & Adams (1993). The bridge volume is `volume_fraction` times the
    /// volume of the smaller sphere [reconstructed: how LS-DYNA maps VOL is not known]; the
    /// bridge acts while the gap is at most `min(max_gap, rupture distance)`.
    Capillary {
        surface_tension: f64,
        /// Contact angle, rad.
        contact_angle: f64,
        volume_fraction: f64,
        max_gap: f64,
    },
}

/// One contact law: a choice for each slot, the tension switch and the stiffness scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactModel {
    pub normal: Normal,
    pub damping: Damping,
    pub tangential: Tangential,
    pub rolling: Rolling,
    pub cohesion: Cohesion,
    /// Whether the spring-dashpot normal force may pull (false: clipped at zero, the default).
    pub tension: bool,
    /// Scale factor of the normal stiffness (LS-DYNA SFP; 1 for sphere-sphere contacts).
    pub stiffness_scale: f64,
}

impl Default for ContactModel {
    /// A frictionless, undamped linear spring with LS-DYNA's default NORMK.
    fn default() -> ContactModel {
        ContactModel {
            normal: Normal::Linear(LinearStiffness::Bulk { normk: 0.01 }),
            damping: Damping::None,
            tangential: Tangential::None,
            rolling: Rolling::None,
            cohesion: Cohesion::None,
            tension: false,
            stiffness_scale: 1.0,
        }
    }
}

impl ContactModel {
    /// Whether the spheres turn (6 DOF): LS-DYNA's FRICS = 0 means 3 DOF.
    pub fn rotations(&self) -> bool {
        matches!(self.tangential, Tangential::History { friction_static, .. } if friction_static != 0.0)
    }

    /// Damping ratios (normal, tangential) this law uses.
    pub fn damping_ratios(&self) -> (f64, f64) {
        match self.damping {
            Damping::None => (0.0, 0.0),
            Damping::CriticalFraction { normal, tangential } => (normal, tangential),
            Damping::Restitution { restitution } => {
                let l = -restitution.ln();
                let z = l / (PI * PI + l * l).sqrt();
                let z = match self.normal {
                    Normal::Linear(_) => z,
                    Normal::Hertz => (5.0f64 / 6.0).sqrt() * z,
                };
                (z, z)
            }
        }
    }

    /// Largest gap at which a contact between `a` and `b` still acts (0 without cohesion).
    pub fn range(&self, a: &Body, b: &Body) -> f64 {
        match self.cohesion {
            Cohesion::None => 0.0,
            Cohesion::Capillary {
                contact_angle,
                volume_fraction,
                max_gap,
                ..
            } => {
                let vb = volume_fraction * a.volume().min(b.volume());
                max_gap.min((1.0 + 0.5 * contact_angle) * vb.cbrt())
            }
        }
    }
}

/// Relative motion at the contact point, `i`'s surface minus the other's.
#[derive(Debug, Clone, Copy, Default)]
pub struct Kinematics {
    /// From the mid-step velocities: its product with the step is the relative displacement
    /// over the step (what the springs are incremented by).
    pub velocity_half: Vec3,
    /// At the end of the step, predicted (what the dashpots and the friction decay see).
    pub velocity: Vec3,
    /// Relative angular velocity `omega_i - omega_j`, mid-step and predicted.
    pub spin_half: Vec3,
    pub spin: Vec3,
}

/// What a contact keeps from step to step (see `history.rs`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Spring {
    /// Tangential spring displacement, m (in the tangent plane).
    pub displacement: Vec3,
    /// Energy stored in the tangential spring, J.
    pub energy_tangential: f64,
    /// Energy stored in the normal spring, J.
    pub energy_normal: f64,
}

/// Energies of one contact over one step, J: what it stores now, and first-order estimates
/// of what its friction, rolling resistance and liquid bridge took during the step (the part
/// books the exact total from the work of the forces; the dashpots get the rest).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactEnergy {
    pub stored: f64,
    /// Coulomb limit times the sliding distance of a slipping step.
    pub friction: f64,
    pub rolling: f64,
    /// Energy given to the liquid bridge (minus the bridge force's work on the bodies).
    pub cohesion: f64,
    /// Change of the stored tangential energy caused by a change of the tangential stiffness
    /// (Mindlin's stiffness follows the overlap); not the work of any force.
    pub stiffness_change: f64,
}

/// Forces of one contact.
#[derive(Debug, Clone, Copy, Default)]
pub struct Outcome {
    /// On `i`; the other body gets its negative at the contact point.
    pub force: Vec3,
    /// On `i`, about its centre.
    pub torque: Vec3,
    /// On the other body about its centre (only meaningful when it is a sphere).
    pub torque_other: Vec3,
    /// Magnitude of the repulsive normal force (the clipped spring-dashpot force).
    pub normal_force: f64,
    /// Whether the bodies touch (the tangential spring lives on).
    pub touching: bool,
    /// Whether the contact exerts a force (touching, or a liquid bridge across a gap): a
    /// surface contact keeps its history entry while it does (a sphere pair keeps its
    /// spring in its slot, the zero spring across a gap).
    pub acting: bool,
    pub energy: ContactEnergy,
}

/// Elastic normal force, stored energy and tangent stiffness at overlap `delta > 0`.
#[inline]
fn elastic(m: &ContactModel, p: &Pair, delta: f64) -> (f64, f64, f64) {
    match m.normal {
        Normal::Linear(s) => {
            let k = m.stiffness_scale
                * match s {
                    LinearStiffness::Bulk { normk } => normk * p.bulk_radius,
                    LinearStiffness::Direct { stiffness } => stiffness,
                };
            (k * delta, 0.5 * k * delta * delta, k)
        }
        Normal::Hertz => {
            let kh = m.stiffness_scale * 4.0 / 3.0 * p.youngs * p.radius.sqrt();
            let sq = delta.sqrt();
            let f = kh * delta * sq;
            (f, 0.4 * f * delta, 1.5 * kh * sq)
        }
    }
}

/// Capillary attraction at overlap `delta` (negative: a gap), N (0 outside the bridge's reach).
#[inline]
fn capillary(m: &ContactModel, p: &Pair, delta: f64) -> f64 {
    let Cohesion::Capillary {
        surface_tension,
        contact_angle,
        volume_fraction,
        max_gap,
    } = m.cohesion
    else {
        return 0.0;
    };
    let vb = volume_fraction * p.volume;
    let reach = max_gap.min((1.0 + 0.5 * contact_angle) * vb.cbrt());
    let s = -delta;
    if s > reach || vb <= 0.0 {
        return 0.0;
    }
    let r = 2.0 * p.radius;
    let f0 = 2.0 * PI * r * surface_tension * contact_angle.cos();
    if s <= 0.0 {
        return f0;
    }
    let q = (1.0 + 2.0 * vb / (PI * r * s * s)).sqrt() - 1.0;
    f0 / (1.0 + 1.0 / q)
}

/// The contact law: forces and torques of one contact over a step of length `h` (0 for the
/// forces of the initial state: no spring increment, no dissipation). `normal` is the unit
/// normal from `i` towards the other body, `overlap` its overlap (negative: gap), `spring`
/// the contact's history (zero for a new contact), updated in place when the bodies touch.
pub fn evaluate(
    m: &ContactModel,
    p: &Pair,
    normal: Vec3,
    overlap: f64,
    k: &Kinematics,
    spring: &mut Spring,
    h: f64,
) -> Outcome {
    evaluate_with(m, m.damping_ratios(), p, normal, overlap, k, spring, h)
}

/// [`evaluate`] with the law's damping ratios given (`m.damping_ratios()`, computed once).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn evaluate_with(
    m: &ContactModel,
    (z_n, z_t): (f64, f64),
    p: &Pair,
    normal: Vec3,
    overlap: f64,
    k: &Kinematics,
    spring: &mut Spring,
    h: f64,
) -> Outcome {
    let n = normal;
    let mut out = Outcome::default();
    let rate_half = dot(k.velocity_half, n);
    let rate = dot(k.velocity, n);
    let d_overlap = rate_half * h;
    let f_cap = capillary(m, p, overlap);
    out.energy.cohesion = -f_cap * d_overlap;
    if overlap <= 0.0 {
        // apart, perhaps held by a liquid bridge: no spring
        out.force = scale(n, f_cap);
        out.acting = f_cap > 0.0;
        // the springs' energy is released (booked by the part with the dashpots)
        *spring = Spring::default();
        return out;
    }
    out.touching = true;
    out.acting = true;
    let (f_el, u_n, k_n) = elastic(m, p, overlap);
    let c_n = 2.0 * z_n * (p.mass * k_n).sqrt();
    let mut f_n = f_el + c_n * rate;
    if !m.tension {
        f_n = f_n.max(0.0);
    }
    out.normal_force = f_n.max(0.0);
    out.energy.stored = u_n;
    spring.energy_normal = u_n;
    let mut force = scale(n, f_cap - f_n);

    if let Tangential::History {
        stiffness,
        friction_static,
        friction_dynamic,
        decay,
    } = m.tangential
    {
        let k_t = match stiffness {
            TangentialStiffness::Ratio(r) => r * k_n,
            TangentialStiffness::Mindlin => {
                m.stiffness_scale * 8.0 * p.shear * (p.radius * overlap).sqrt()
            }
        };
        let vt_half = sub(k.velocity_half, scale(n, rate_half));
        let vt = sub(k.velocity, scale(n, rate));
        // the spring, turned into the current tangent plane at constant length
        let s0 = spring.displacement;
        let mut s = sub(s0, scale(n, dot(s0, n)));
        let l1 = dot(s, s);
        if l1 > 0.0 {
            s = scale(s, (dot(s0, s0) / l1).sqrt());
        }
        let u_turned = 0.5 * k_t * dot(s, s);
        out.energy.stiffness_change = u_turned - spring.energy_tangential;
        s = add(s, scale(vt_half, h));
        let c_t = 2.0 * z_t * (p.mass * k_t).sqrt();
        let f_damp = scale(vt, -c_t);
        let mut f_t = sub(f_damp, scale(s, k_t));
        let mu = if decay == 0.0 || friction_static == friction_dynamic {
            friction_static
        } else {
            friction_dynamic + (friction_static - friction_dynamic) * (-decay * norm(vt)).exp()
        };
        let limit = mu * out.normal_force;
        let ft = norm(f_t);
        if ft > limit && k_t > 0.0 {
            // slip: the force on Coulomb's limit, the spring to what gives that force with the
            // dashpot (which alone may exceed the limit: the spring then pulls back); the
            // slider dissipates the limit force over the step's sliding
            f_t = scale(f_t, limit / ft);
            s = scale(sub(f_damp, f_t), 1.0 / k_t);
            out.energy.friction = limit * norm(vt_half) * h;
        }
        let u_t = 0.5 * k_t * dot(s, s);
        out.energy.stored += u_t;
        spring.displacement = s;
        spring.energy_tangential = u_t;
        force = add(force, f_t);
        out.torque = scale(cross(n, f_t), p.radius_i);
        if p.radius_j.is_finite() {
            out.torque_other = scale(cross(n, f_t), p.radius_j);
        }
    }

    if let Rolling::ConstantTorque { coefficient } = m.rolling {
        let w = norm(k.spin);
        if w > 0.0 {
            // at most what stops the relative spin within the step
            let cap = w / (h * p.inverse_inertia);
            let mr = (coefficient * out.normal_force * p.radius).min(cap);
            let t = scale(k.spin, -mr / w);
            out.torque = add(out.torque, t);
            out.torque_other = sub(out.torque_other, t);
            out.energy.rolling = -dot(t, k.spin_half) * h;
        }
    }
    out.force = force;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grain() -> Body {
        Body {
            radius: 1e-3,
            mass: 2700.0 * 4.0 / 3.0 * PI * 1e-9,
            inertia: 0.4 * 2700.0 * 4.0 / 3.0 * PI * 1e-9 * 1e-6,
            youngs_modulus: 70e9,
            poisson_ratio: 0.2,
        }
    }

    /// Golden values: a linear and a Hertz contact of two sand grains at a fixed state,
    /// pinned to 1e-13 relative (the formulas of docs/dem-model.md section 3, evaluated by
    /// hand in the comments).
    #[test]
    fn golden_contact_forces() {
        let g = grain();
        let p = Pair::new(&g, &g);
        let k = Kinematics {
            velocity_half: [0.1, 0.02, 0.0],
            velocity: [0.1, 0.02, 0.0],
            spin_half: [0.0; 3],
            spin: [0.0; 3],
        };
        let n = [1.0, 0.0, 0.0];
        // linear: K = E / (3 (1 - 2 nu)) = 70e9 / 1.8 = 3.889e10; k_n = 0.01 K R / 2 = 1.944e5 N/m
        let lin = ContactModel {
            damping: Damping::CriticalFraction {
                normal: 0.5,
                tangential: 0.5,
            },
            tangential: Tangential::History {
                stiffness: TangentialStiffness::Ratio(2.0 / 7.0),
                friction_static: 0.5,
                friction_dynamic: 0.5,
                decay: 0.0,
            },
            ..Default::default()
        };
        let mut s = Spring::default();
        let o = evaluate(&lin, &p, n, 1e-6, &k, &mut s, 1e-6);
        let kn = 0.01 * 70e9 / 1.8 * 1e-3 / 2.0;
        let m = g.mass / 2.0;
        let fn_ = kn * 1e-6 + 0.5 * 2.0 * (m * kn).sqrt() * 0.1;
        assert!(
            (o.force[0] + fn_).abs() < 1e-13 * fn_,
            "{} {}",
            o.force[0],
            fn_
        );
        let kt = kn * 2.0 / 7.0;
        let ft = kt * 0.02e-6 + 0.5 * 2.0 * (m * kt).sqrt() * 0.02;
        assert!(
            (o.force[1] + ft).abs() < 1e-13 * ft,
            "{} {}",
            o.force[1],
            ft
        );
        // torque R n x F_t = 1e-3 * (x cross -ft y) = -1e-3 ft z
        assert!((o.torque[2] + 1e-3 * ft).abs() < 1e-13 * 1e-3 * ft);
        // Hertz, elastic: F = 4/3 E* sqrt(R*) delta^1.5, E* = 70e9 / 0.96 / 2, R* = 0.5 mm
        let hz = ContactModel {
            normal: Normal::Hertz,
            ..Default::default()
        };
        let mut s = Spring::default();
        let o = evaluate(&hz, &p, n, 1e-6, &k, &mut s, 1e-6);
        let f = 4.0 / 3.0 * (70e9 / 0.96 / 2.0) * 0.5e-3f64.sqrt() * 1e-9;
        assert!((o.force[0] + f).abs() < 1e-13 * f, "{} {}", o.force[0], f);
        assert!((o.energy.stored - 0.4 * f * 1e-6).abs() < 1e-13 * f * 1e-6);
    }

    /// Evaluated from the two sides of a pair, the law gives exactly opposite forces.
    #[test]
    fn antisymmetric_bit_for_bit() {
        let a = grain();
        let mut b = grain();
        b.radius = 1.13e-3;
        b.mass *= 1.13f64.powi(3);
        b.inertia *= 1.13f64.powi(5);
        let m = ContactModel {
            normal: Normal::Hertz,
            damping: Damping::Restitution { restitution: 0.3 },
            tangential: Tangential::History {
                stiffness: TangentialStiffness::Mindlin,
                friction_static: 0.5,
                friction_dynamic: 0.3,
                decay: 2.0,
            },
            rolling: Rolling::ConstantTorque { coefficient: 0.1 },
            ..Default::default()
        };
        let n = crate::geometry::normalized([0.3, -0.7, 0.2]);
        let kin = Kinematics {
            velocity_half: [0.31, -0.2, 0.77],
            velocity: [0.3, -0.21, 0.78],
            spin_half: [10.0, 3.0, -4.0],
            spin: [10.5, 2.0, -4.1],
        };
        let neg = |v: Vec3| scale(v, -1.0);
        let kin_b = Kinematics {
            velocity_half: neg(kin.velocity_half),
            velocity: neg(kin.velocity),
            spin_half: neg(kin.spin_half),
            spin: neg(kin.spin),
        };
        let mut sa = Spring {
            displacement: [1e-7, 2e-7, -3e-7],
            ..Default::default()
        };
        let mut sb = Spring {
            displacement: neg(sa.displacement),
            ..Default::default()
        };
        for h in [1e-7, 2e-7] {
            let oa = evaluate(&m, &Pair::new(&a, &b), n, 3e-6, &kin, &mut sa, h);
            let ob = evaluate(&m, &Pair::new(&b, &a), neg(n), 3e-6, &kin_b, &mut sb, h);
            assert_eq!(oa.force, neg(ob.force));
            assert_eq!(oa.torque, ob.torque_other);
            assert_eq!(oa.torque_other, ob.torque);
            assert_eq!(sa.displacement, neg(sb.displacement));
            assert_eq!(oa.energy, ob.energy);
        }
    }
}

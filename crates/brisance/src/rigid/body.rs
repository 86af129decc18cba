//! The motion of one rigid body: its centre of mass, orientation, momenta, the impulses
//! received over a step, the degrees of freedom held fixed, and the energy account.
//!
//! State and scheme (docs/rigid-bodies.md section 3):
//! - the translation is carried by the velocity `v` of the centre of mass `x`, the rotation
//!   by the world angular momentum `L` about it and the orientation `q` (a unit
//!   quaternion from the body frame to the world); `omega = I(q)^-1 L` with the world
//!   inertia `I(q) = R(q) I_body R(q)^T`. Carrying `L` rather than `omega` builds the
//!   gyroscopic term `omega x I omega` into the scheme: without torque `L` is constant
//!   exactly;
//! - the impulses gathered during a step are applied at its start, as a kick, masked by the
//!   free degrees of freedom; gravity (on the free translations) then acts over the step
//!   with the exact update of a constant acceleration;
//! - the orientation advances by the explicit midpoint rule on the rotation group: a half
//!   step with `omega(q_n)` gives `q_{n+1/2}`, then `q_{n+1} = exp(dt omega(q_{n+1/2})) q_n`,
//!   second order, and of unit length to round-off (renormalised each step all the same).
//!
//! Locked degrees of freedom are in world axes and held at zero velocity by reactions that
//! act on them only, at the centre of mass (as LS-DYNA's *MAT_RIGID constraints of the
//! centre of mass): a locked translation takes no impulse; with locked rotations only the
//! free components `F` of the angular momentum evolve, and `omega_F = I_FF^-1 L_F` with the
//! free block of the world inertia (the reduced inertia), `omega` zero on the locked axes.

use super::mass::MassProperties;
use super::math::{
    quat_exp, quat_mul, quat_normalized, quat_rotate, quat_to_mat, rotate_tensor, solve_free, Mat3,
    Quat, QUAT_IDENTITY,
};
use crate::geometry::{add, cross, dot, scale, sub, Vec3};
use serde::{Deserialize, Serialize};

/// The six degrees of freedom of a body, in world axes: translations x, y, z, then
/// rotations about x, y, z; `true` where the motion is held (a fixed DOF).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dofs {
    pub fixed: [bool; 6],
}

impl Dofs {
    pub const FREE: Dofs = Dofs { fixed: [false; 6] };

    /// Which translations are free.
    pub fn translations(&self) -> [bool; 3] {
        [!self.fixed[0], !self.fixed[1], !self.fixed[2]]
    }

    /// Which rotations are free.
    pub fn rotations(&self) -> [bool; 3] {
        [!self.fixed[3], !self.fixed[4], !self.fixed[5]]
    }
}

/// `v` with the components where `keep` is false set to zero.
fn masked(v: Vec3, keep: [bool; 3]) -> Vec3 {
    [0, 1, 2].map(|k| if keep[k] { v[k] } else { 0.0 })
}

/// One rigid body's state (serialisable for checkpoints; no scratch).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RigidBody {
    /// Centre of mass, m.
    x: Vec3,
    /// Orientation: the rotation from the body frame to the world.
    q: Quat,
    /// Velocity of the centre of mass, m/s.
    v: Vec3,
    /// Angular velocity, world, rad/s: `I_FF^-1 L_F` on the free axes, 0 on locked ones.
    omega: Vec3,
    /// Angular momentum about the centre of mass, world, kg m^2/s; on locked axes the
    /// value the reaction gives it, `(I omega)_locked`, kept for output.
    l: Vec3,
    mass: f64,
    /// Inertia about the centre of mass in the body frame (the world axes at t = 0).
    inertia_body: Mat3,
    dofs: Dofs,
    /// Impulse and its moment about `x`, gathered since the last step (N s, N m s).
    pending_impulse: Vec3,
    pending_angular: Vec3,
    /// Everything received through `apply_*`, before the masking by the DOFs.
    impulse_total: Vec3,
    angular_impulse_total: Vec3,
    /// Of the last step: `(v_{n+1} - v_n) / dt`, `(omega_{n+1} - omega_n) / dt`.
    acceleration: Vec3,
    angular_acceleration: Vec3,
    /// Work of the applied impulses and of gravity since the start, J.
    work_impulses: f64,
    work_gravity: f64,
    initial_kinetic: f64,
}

impl RigidBody {
    /// A body at rest in its initial orientation (the identity: the body frame is the world
    /// frame at t = 0) with centre of mass `props.center`, moving with `velocity` and
    /// `angular_velocity` (world, rad/s). Refused: mass properties that are not a body's,
    /// and a velocity on a fixed DOF (it would be lost at once, uncounted).
    pub fn new(
        props: &MassProperties,
        dofs: Dofs,
        velocity: Vec3,
        angular_velocity: Vec3,
    ) -> Result<RigidBody, String> {
        props.check()?;
        const NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
        for k in 0..6 {
            let value = if k < 3 {
                velocity[k]
            } else {
                angular_velocity[k - 3]
            };
            if !value.is_finite() {
                return Err(format!(
                    "the initial velocity on {} must be finite",
                    NAMES[k]
                ));
            }
            if dofs.fixed[k] && value != 0.0 {
                return Err(format!(
                    "{} is fixed but has an initial velocity of {value} {}",
                    NAMES[k],
                    if k < 3 { "m/s" } else { "rad/s" }
                ));
            }
        }
        let mut b = RigidBody {
            x: props.center,
            q: QUAT_IDENTITY,
            v: velocity,
            omega: angular_velocity,
            l: [0.0; 3],
            mass: props.mass,
            inertia_body: props.inertia,
            dofs,
            pending_impulse: [0.0; 3],
            pending_angular: [0.0; 3],
            impulse_total: [0.0; 3],
            angular_impulse_total: [0.0; 3],
            acceleration: [0.0; 3],
            angular_acceleration: [0.0; 3],
            work_impulses: 0.0,
            work_gravity: 0.0,
            initial_kinetic: 0.0,
        };
        b.l = super::math::mat_vec(&b.inertia_world(), angular_velocity);
        b.initial_kinetic = b.kinetic_energy();
        Ok(b)
    }

    /// Books the impulse `j` (N s) of a hit at `point` (world): `j` and its moment
    /// `(point - x) x j`, applied at the start of the next [`RigidBody::advance`].
    pub fn apply_impulse(&mut self, point: Vec3, j: Vec3) {
        self.pending_impulse = add(self.pending_impulse, j);
        self.pending_angular = add(self.pending_angular, cross(sub(point, self.x), j));
    }

    /// Books an angular impulse `h` (N m s) about the centre of mass.
    pub fn apply_angular_impulse(&mut self, h: Vec3) {
        self.pending_angular = add(self.pending_angular, h);
    }

    /// Advances the body by `dt` (> 0) under `gravity` (m/s^2): the pending impulses
    /// applied, then gravity and the rotation over the step (see the module notes).
    pub fn advance(&mut self, dt: f64, gravity: Vec3) {
        debug_assert!(dt > 0.0, "a rigid body step of {dt} s");
        let (v0, w0) = (self.v, self.omega);
        self.apply_pending();
        let g = masked(gravity, self.dofs.translations());
        let dx = add(scale(self.v, dt), scale(g, 0.5 * dt * dt));
        self.x = add(self.x, dx);
        self.v = add(self.v, scale(g, dt));
        // m g . dx is both the work of gravity and the kinetic energy it adds, since dx is
        // the step times the mean of the velocities at its ends
        self.work_gravity += self.mass * dot(g, dx);
        self.rotate(dt);
        self.acceleration = scale(sub(self.v, v0), 1.0 / dt);
        self.angular_acceleration = scale(sub(self.omega, w0), 1.0 / dt);
    }

    /// The pending impulses as a kick, with the exact work of each part: a change of
    /// momentum `j` at velocities `v0 -> v1` changes `m v^2 / 2` by `j . (v0 + v1) / 2`,
    /// and a change `h` of the free angular momentum changes `omega . L / 2` by
    /// `h . (omega0 + omega1) / 2` (the free block of the inertia being symmetric).
    fn apply_pending(&mut self) {
        let j = masked(self.pending_impulse, self.dofs.translations());
        let v0 = self.v;
        self.v = add(v0, scale(j, 1.0 / self.mass));
        self.work_impulses += 0.5 * dot(j, add(v0, self.v));
        let h = masked(self.pending_angular, self.dofs.rotations());
        if h != [0.0; 3] {
            let w0 = self.omega;
            self.l = add(self.l, h);
            self.omega = self.omega_at(self.q);
            self.work_impulses += 0.5 * dot(h, add(w0, self.omega));
        }
        self.impulse_total = add(self.impulse_total, self.pending_impulse);
        self.angular_impulse_total = add(self.angular_impulse_total, self.pending_angular);
        self.pending_impulse = [0.0; 3];
        self.pending_angular = [0.0; 3];
    }

    /// The orientation over a step at constant free angular momentum: the explicit
    /// midpoint rule on the rotation group, renormalised against round-off.
    fn rotate(&mut self, dt: f64) {
        if !self.dofs.rotations().contains(&true) {
            return;
        }
        let w_n = self.omega_at(self.q);
        let q_half = quat_normalized(quat_mul(quat_exp(scale(w_n, 0.5 * dt)), self.q));
        let w_half = self.omega_at(q_half);
        self.q = quat_normalized(quat_mul(quat_exp(scale(w_half, dt)), self.q));
        self.omega = self.omega_at(self.q);
        // the locked components of L: what the reaction holds them at, for output
        let il = super::math::mat_vec(&self.world_inertia_at(self.q), self.omega);
        let free = self.dofs.rotations();
        self.l = [0, 1, 2].map(|k| if free[k] { self.l[k] } else { il[k] });
    }

    /// `omega` at orientation `q` from the free components of `L` (zero on locked axes).
    fn omega_at(&self, q: Quat) -> Vec3 {
        let free = self.dofs.rotations();
        // the inertia was checked positive definite, and so is every block of it
        solve_free(&self.world_inertia_at(q), free, self.l).unwrap_or([0.0; 3])
    }

    fn world_inertia_at(&self, q: Quat) -> Mat3 {
        rotate_tensor(&quat_to_mat(q), &self.inertia_body)
    }

    /// The inertia about the centre of mass in world axes now, kg m^2.
    pub fn inertia_world(&self) -> Mat3 {
        self.world_inertia_at(self.q)
    }

    /// Velocity of the body's material at the world point `p`: `v + omega x (p - x)`.
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        add(self.v, cross(self.omega, sub(p, self.x)))
    }

    /// A point of the body frame (relative to the centre of mass) in the world.
    pub fn to_world(&self, p_body: Vec3) -> Vec3 {
        add(self.x, quat_rotate(self.q, p_body))
    }

    pub fn position(&self) -> Vec3 {
        self.x
    }
    pub fn orientation(&self) -> Quat {
        self.q
    }
    pub fn velocity(&self) -> Vec3 {
        self.v
    }
    pub fn angular_velocity(&self) -> Vec3 {
        self.omega
    }
    pub fn angular_momentum(&self) -> Vec3 {
        self.l
    }
    pub fn momentum(&self) -> Vec3 {
        scale(self.v, self.mass)
    }
    pub fn mass(&self) -> f64 {
        self.mass
    }
    pub fn inertia_body(&self) -> Mat3 {
        self.inertia_body
    }
    pub fn dofs(&self) -> Dofs {
        self.dofs
    }
    /// Of the last step, m/s^2 and rad/s^2 (the impulses included).
    pub fn acceleration(&self) -> Vec3 {
        self.acceleration
    }
    pub fn angular_acceleration(&self) -> Vec3 {
        self.angular_acceleration
    }
    /// Impulse (N s) and angular impulse about the centre of mass (N m s) received since the
    /// start, before the fixed DOFs took their share.
    pub fn impulse_received(&self) -> Vec3 {
        self.impulse_total
    }
    pub fn angular_impulse_received(&self) -> Vec3 {
        self.angular_impulse_total
    }
    /// What is booked for the next step.
    pub fn pending_impulse(&self) -> (Vec3, Vec3) {
        (self.pending_impulse, self.pending_angular)
    }
    pub fn translational_energy(&self) -> f64 {
        0.5 * self.mass * dot(self.v, self.v)
    }
    /// `omega . L / 2`: on the free axes only, since `omega` is zero on the locked ones.
    pub fn rotational_energy(&self) -> f64 {
        0.5 * dot(self.omega, self.l)
    }
    pub fn kinetic_energy(&self) -> f64 {
        self.translational_energy() + self.rotational_energy()
    }
    pub fn initial_kinetic_energy(&self) -> f64 {
        self.initial_kinetic
    }
    /// Work of the impulses applied so far (after masking), J.
    pub fn work_of_impulses(&self) -> f64 {
        self.work_impulses
    }
    /// Work of gravity so far (the potential energy given up), J.
    pub fn work_of_gravity(&self) -> f64 {
        self.work_gravity
    }
    /// `kinetic - initial kinetic - work of impulses - work of gravity`: zero but for the
    /// rotation scheme's error and round-off.
    pub fn energy_residual(&self) -> f64 {
        self.kinetic_energy() - self.initial_kinetic - self.work_impulses - self.work_gravity
    }
}

//! The "rigid-body" plant: a full 6-DOF quadrotor with quaternion attitude, rotor lag and rotor saturation
//! (SPEC §1.2, beyond the paper).
//!
//! State (17 entries): position `p` \[m\] and velocity `v` [m/s] in the world frame (z up), the unit quaternion
//! `q = (w, x, y, z)` rotating body vectors into the world frame, the body angular rate `ω` [rad/s] (FLU body
//! axes, see [`crate::mixer`]) and the rotor speeds `ω1…ω4` [rad/s]:
//!
//! ```text
//! ṗ = v
//! m v̇ = R(q) [0, 0, T]ᵀ − m g e3 − Kft ∘ v + f_dist
//! q̇ = ½ q ⊗ [0, ω]
//! J ω̇ = M − ω × Jω − Jr Ω_r ω × e3 − (Kfa ∘ |ω| + k) ∘ ω + M_dist
//! ω̇_i = (ω_i,cmd − ω_i) / τ_m
//! ```
//!
//! - `T` and `M = (τφ, τθ, τψ)` come from the *current* rotor speeds through [`Mixer::forward`], and
//!   `Ω_r = ω1 − ω2 + ω3 − ω4` ([`Mixer::residual_speed`]); [`RigidBodyPlant::with_gyroscopic`] turns the
//!   gyroscopic term off.
//! - The controller's `(U, τ)` becomes rotor commands through [`Mixer::allocate`], the allocation with
//!   priorities a flight stack runs (roll/pitch first, the collective thrust shifted to make room, yaw last;
//!   SPEC §2.7), or with [`RigidBodyPlant::with_priority_allocation`]`(false)` through the plain inverse
//!   [`Mixer::inverse`] (each rotor clipped to its limits); a command the rotors do not realise exactly is
//!   reported as [`StepInfo::saturated`]. The frame (plus or X) is the parameters'. [`RigidBodyPlant::with_motor_lag`]`(false)` makes the rotors jump to
//!   the clipped command at the start of each step.
//! - Friction is the Euler plant's, on body rates.
//! - [`RigidBodyPlant::with_uncertainty`] adds drag, ground effect, rotor loss and payload
//!   ([`crate::uncertainty`]): drag and ground effect at every RK4 stage from the stage's state; a lost
//!   rotor's speed enters the forward map scaled by `√(1 − fraction)` (its thrust and reaction torque by
//!   `1 − fraction`) from the step's start time on, its true speed the gyroscopic term; the payload's mass
//!   from the step's start time on.
//! - Disturbance: [`DisturbanceKind::Force`] is a world-frame force \[N\] and a body-frame moment [N m];
//!   [`DisturbanceKind::Acceleration`] is multiplied by the true `m` and `J` (per axis) first.
//!
//! Integration is classical RK4 on all 17 entries with the rotor command held over the step; the quaternion
//! is renormalised after each step (and `R(q)` divides by `|q|²` inside the stages). The motor lag is the
//! stiffest mode: RK4 is stable for `dt < 2.78 τ_m` and accurate for `dt ≪ τ_m` (`τ_m = 0.02 s` for Set A).
//!
//! The measured [`State`] has ZYX Euler angles read from `q` and Euler-angle *rates* `η̇ = W(η)⁻¹ ω`
//! ([`euler_rate_from_body_rate`]), which is singular at `θ = ±90°` (gimbal lock: `1/cos θ` grows without bound,
//! and the rates become huge or non-finite there; the simulation's tilt envelope stops a run long before).

use crate::error::Result;
use crate::mixer::Mixer;
use crate::params::QuadrotorParams;
use crate::plant::{FromParams, Plant, StepInfo, Truth};
use crate::rk4::rk4_step;
use crate::state::{Command, Disturbance, DisturbanceKind, State};
use crate::uncertainty::Uncertainty;
use crate::{math, Real, Vec3};
use nalgebra::{Quaternion, SVector, UnitQuaternion};

/// The 17-entry state vector `[p, v, q (w, x, y, z), ω, ω1…ω4]`.
type Vector17 = SVector<Real, 17>;

const POSITION: usize = 0;
const VELOCITY: usize = 3;
const QUATERNION: usize = 6;
const BODY_RATE: usize = 10;
const ROTORS: usize = 13;

/// Coefficients of the right-hand side, computed once from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coefficients {
    mass: Real,
    inv_mass: Real,
    /// `Kft / m` per axis [1/s].
    translational_drag: Vec3,
    gravity: Real,
    inertia: Vec3,
    inv_inertia: Vec3,
    /// `Kfa` per axis [N m s²].
    quadratic_friction: Vec3,
    /// `k` per axis [N m s].
    linear_friction: Vec3,
    /// `Jr` [kg m²].
    rotor_inertia: Real,
    /// `1 / τ_m` [1/s].
    inv_motor_time_constant: Real,
}

impl FromParams for Coefficients {
    fn from_params(p: &QuadrotorParams) -> Self {
        Self {
            mass: p.mass,
            inv_mass: 1.0 / p.mass,
            translational_drag: p.translational_drag / p.mass,
            gravity: p.gravity,
            inertia: p.inertia,
            inv_inertia: p.inertia.map(|v| 1.0 / v),
            quadratic_friction: p.angular_drag_quadratic,
            linear_friction: p.angular_drag_linear,
            rotor_inertia: p.rotor_inertia,
            inv_motor_time_constant: 1.0 / p.motor_time_constant,
        }
    }
}

/// What is held over one step.
#[derive(Debug, Clone, Copy)]
struct Held {
    /// Clipped rotor speed commands [rad/s].
    rotor_command: [Real; 4],
    /// The lost rotor and the factor `√(1 − fraction)` on its speed in the forward map, when lost.
    lost_rotor: Option<(usize, Real)>,
    /// `f_dist / m`, world frame [m/s²].
    linear_acceleration: Vec3,
    /// `M_dist`, body frame [N m].
    moment: Vec3,
}

/// Full 6-DOF quadrotor with quaternion attitude, first-order rotor lag and rotor limits (SPEC §1.2).
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyPlant {
    params: QuadrotorParams,
    mixer: Mixer,
    truth: Truth<Coefficients>,
    gyroscopic: bool,
    motor_lag: bool,
    priority_allocation: bool,
    x: Vector17,
    time: Real,
}

impl RigidBodyPlant {
    /// A plant with the true parameters `params`, level at the origin with rotors at hover speed, time 0,
    /// motor lag and gyroscopic term on.
    ///
    /// # Errors
    /// [`crate::Error`] from [`QuadrotorParams::validate`], naming the offending field.
    pub fn new(params: QuadrotorParams) -> Result<Self> {
        let mixer = Mixer::new(&params)?;
        let mut plant = Self {
            params,
            mixer,
            truth: Truth::new(&params),
            gyroscopic: true,
            motor_lag: true,
            priority_allocation: true,
            x: Vector17::zeros(),
            time: 0.0,
        };
        plant.reset(&State::default());
        Ok(plant)
    }

    /// With `false`, rotor speeds jump to the clipped command at the start of each step (no first-order lag).
    pub fn with_motor_lag(mut self, on: bool) -> Self {
        self.motor_lag = on;
        self
    }

    /// With `false`, commands go through the plain inverse (each rotor clipped) instead of the allocation with
    /// priorities.
    pub fn with_priority_allocation(mut self, on: bool) -> Self {
        self.priority_allocation = on;
        self
    }

    /// Whether commands go through the allocation with priorities ([`Mixer::allocate`]).
    pub fn priority_allocation(&self) -> bool {
        self.priority_allocation
    }

    /// Turns the gyroscopic term `Jr Ω_r ω × e3` on or off.
    pub fn with_gyroscopic(mut self, on: bool) -> Self {
        self.gyroscopic = on;
        self
    }

    /// Flies `uncertainty` inside the dynamics (module docs, [`crate::uncertainty`]).
    ///
    /// # Errors
    /// [`crate::Error`] from [`Uncertainty::validate`], naming the field.
    pub fn with_uncertainty(mut self, uncertainty: Uncertainty) -> Result<Self> {
        self.truth.fly(&self.params, uncertainty)?;
        Ok(self)
    }

    /// The uncertainty the plant flies.
    pub fn uncertainty(&self) -> &Uncertainty {
        &self.truth.uncertainty
    }

    /// Whether the rotors follow their command with the first-order lag `τ_m`.
    pub fn motor_lag(&self) -> bool {
        self.motor_lag
    }

    /// Whether the gyroscopic term is on.
    pub fn gyroscopic(&self) -> bool {
        self.gyroscopic
    }

    /// Attitude: the unit quaternion rotating body vectors into the world frame.
    pub fn quaternion(&self) -> UnitQuaternion<Real> {
        let q = self.x.fixed_rows::<4>(QUATERNION);
        UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
    }

    /// Body angular rate `ω = (p, q, r)` [rad/s], FLU body axes.
    pub fn body_rate(&self) -> Vec3 {
        self.x.fixed_rows::<3>(BODY_RATE).into_owned()
    }

    /// Rotor speeds `(ω1, ω2, ω3, ω4)` [rad/s] (numbering in [`crate::mixer`]).
    pub fn rotor_speeds(&self) -> [Real; 4] {
        let r = self.x.fixed_rows::<4>(ROTORS);
        [r[0], r[1], r[2], r[3]]
    }

    /// The right-hand side of SPEC §1.2 with `held` and the step's coefficients `c` fixed.
    #[inline]
    fn derivative(&self, c: &Coefficients, held: &Held, x: &Vector17) -> Vector17 {
        let u = &self.truth.uncertainty;
        let rotors = [x[ROTORS], x[ROTORS + 1], x[ROTORS + 2], x[ROTORS + 3]];
        let mut wrench = match held.lost_rotor {
            Some((rotor, speed_factor)) => {
                let mut effective = rotors;
                effective[rotor] *= speed_factor;
                self.mixer.forward(&effective)
            }
            None => self.mixer.forward(&rotors),
        };
        if u.has_ground_effect() {
            wrench.thrust *= u.ground_effect.thrust_gain(x[POSITION + 2]);
        }
        let (qw, qx, qy, qz) = (
            x[QUATERNION],
            x[QUATERNION + 1],
            x[QUATERNION + 2],
            x[QUATERNION + 3],
        );
        let w = Vec3::new(x[BODY_RATE], x[BODY_RATE + 1], x[BODY_RATE + 2]);
        let v = Vec3::new(x[VELOCITY], x[VELOCITY + 1], x[VELOCITY + 2]);

        // Math note: R(q) e3 is the third column of the rotation matrix; dividing by |q|² makes it the
        // rotation of q/|q| while the stages drift off the unit sphere.
        let thrust_per_mass = wrench.thrust * c.inv_mass / (qw * qw + qx * qx + qy * qy + qz * qz);
        let body_z = Vec3::new(
            2.0 * (qx * qz + qw * qy),
            2.0 * (qy * qz - qw * qx),
            qw * qw - qx * qx - qy * qy + qz * qz,
        );
        let mut acceleration = body_z * thrust_per_mass - c.translational_drag.component_mul(&v)
            + held.linear_acceleration;
        acceleration.z -= c.gravity;
        if u.has_drag() {
            let body_to_world = || {
                *UnitQuaternion::new_normalize(Quaternion::new(qw, qx, qy, qz))
                    .to_rotation_matrix()
                    .matrix()
            };
            acceleration += u.drag_force(&v, body_to_world) * c.inv_mass;
        }

        // q̇ = ½ q ⊗ [0, ω] = ½ (−q_v·ω, q_w ω + q_v × ω).
        let qv = Vec3::new(qx, qy, qz);
        let dqw = -0.5 * qv.dot(&w);
        let dqv = (w * qw + qv.cross(&w)) * 0.5;

        let residual = if self.gyroscopic {
            self.mixer.rotor_momentum_speed(&rotors)
        } else {
            0.0
        };
        let friction =
            (c.quadratic_friction.component_mul(&w.abs()) + c.linear_friction).component_mul(&w);
        // ω × e3 = (ω_y, −ω_x, 0).
        let gyro = Vec3::new(w.y, -w.x, 0.0) * (c.rotor_inertia * residual);
        let moment =
            wrench.torque - w.cross(&c.inertia.component_mul(&w)) - gyro - friction + held.moment;
        let dw = moment.component_mul(&c.inv_inertia);

        let lag = if self.motor_lag {
            c.inv_motor_time_constant
        } else {
            0.0
        };
        Vector17::from([
            v.x,
            v.y,
            v.z,
            acceleration.x,
            acceleration.y,
            acceleration.z,
            dqw,
            dqv.x,
            dqv.y,
            dqv.z,
            dw.x,
            dw.y,
            dw.z,
            (held.rotor_command[0] - rotors[0]) * lag,
            (held.rotor_command[1] - rotors[1]) * lag,
            (held.rotor_command[2] - rotors[2]) * lag,
            (held.rotor_command[3] - rotors[3]) * lag,
        ])
    }
}

impl Plant for RigidBodyPlant {
    fn params(&self) -> &QuadrotorParams {
        &self.params
    }

    fn time(&self) -> Real {
        self.time
    }

    fn state(&self) -> State {
        let q = self.quaternion();
        let attitude = euler_from_quaternion(&q);
        State {
            position: self.x.fixed_rows::<3>(POSITION).into_owned(),
            velocity: self.x.fixed_rows::<3>(VELOCITY).into_owned(),
            attitude,
            attitude_rate: euler_rate_from_body_rate(&attitude, &self.body_rate()),
        }
    }

    /// Puts the plant at `initial`: quaternion from the Euler angles, `ω = W(η) η̇`, rotors at the speeds that
    /// realise the hover thrust `m g` with zero torque (clipped to the rotor limits).
    fn reset(&mut self, initial: &State) {
        let q = quaternion_from_euler(&initial.attitude);
        let w = body_rate_from_euler_rate(&initial.attitude, &initial.attitude_rate);
        let hover = self.mixer.inverse(&Command {
            thrust: self.params.hover_thrust(),
            torque: Vec3::zeros(),
        });
        self.x
            .fixed_rows_mut::<3>(POSITION)
            .copy_from(&initial.position);
        self.x
            .fixed_rows_mut::<3>(VELOCITY)
            .copy_from(&initial.velocity);
        for (i, v) in [q.w, q.i, q.j, q.k].into_iter().enumerate() {
            self.x[QUATERNION + i] = v;
        }
        self.x.fixed_rows_mut::<3>(BODY_RATE).copy_from(&w);
        for (i, s) in hover.speeds.iter().enumerate() {
            self.x[ROTORS + i] = *s;
        }
        self.time = 0.0;
    }

    fn step(&mut self, command: &Command, disturbance: &Disturbance, dt: Real) -> StepInfo {
        debug_assert!(dt > 0.0 && dt.is_finite(), "dt = {dt}");
        let allocation = if self.priority_allocation {
            self.mixer.allocate(command)
        } else {
            self.mixer.inverse(command)
        };
        let c = self.truth.at(self.time);
        let lost_rotor = self
            .truth
            .uncertainty
            .lost_rotor(self.time)
            .map(|(rotor, kept)| (rotor, math::sqrt(kept)));
        let held = match disturbance.kind {
            DisturbanceKind::Force => Held {
                rotor_command: allocation.speeds,
                lost_rotor,
                linear_acceleration: disturbance.linear * c.inv_mass,
                moment: disturbance.angular,
            },
            DisturbanceKind::Acceleration => Held {
                rotor_command: allocation.speeds,
                lost_rotor,
                linear_acceleration: disturbance.linear,
                moment: disturbance.angular.component_mul(&c.inertia),
            },
        };
        if !self.motor_lag {
            for (i, s) in allocation.speeds.iter().enumerate() {
                self.x[ROTORS + i] = *s;
            }
        }
        let next = rk4_step(&self.x, dt, |x| self.derivative(c, &held, x));
        self.x = next;
        let mut q = self.x.fixed_rows_mut::<4>(QUATERNION);
        let n = math::sqrt(q.norm_squared());
        q /= n;
        self.time += dt;
        StepInfo {
            saturated: allocation.saturated,
        }
    }
}

/// The unit quaternion of ZYX Euler angles `η = (φ, θ, ψ)`: `q = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ)`, so that
/// `R(q) = R_z(ψ) R_y(θ) R_x(φ)` (body to world).
pub fn quaternion_from_euler(attitude: &Vec3) -> UnitQuaternion<Real> {
    let (sf, cf) = (math::sin(0.5 * attitude.x), math::cos(0.5 * attitude.x));
    let (st, ct) = (math::sin(0.5 * attitude.y), math::cos(0.5 * attitude.y));
    let (sp, cp) = (math::sin(0.5 * attitude.z), math::cos(0.5 * attitude.z));
    UnitQuaternion::new_unchecked(Quaternion::new(
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    ))
}

/// ZYX Euler angles `(φ, θ, ψ)` \[rad\] of a unit quaternion: `φ, ψ ∈ (−π, π]`, `θ ∈ [−π/2, π/2]`.
pub fn euler_from_quaternion(q: &UnitQuaternion<Real>) -> Vec3 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vec3::new(
        math::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
        math::asin(2.0 * (w * y - x * z)),
        math::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
    )
}

/// Body rate from Euler-angle rates, `ω = W(η) η̇` with
/// `W = [[1, 0, −sθ], [0, cφ, sφ cθ], [0, −sφ, cφ cθ]]` (ZYX).
pub fn body_rate_from_euler_rate(attitude: &Vec3, rate: &Vec3) -> Vec3 {
    let (sf, cf) = (math::sin(attitude.x), math::cos(attitude.x));
    let (st, ct) = (math::sin(attitude.y), math::cos(attitude.y));
    Vec3::new(
        rate.x - st * rate.z,
        cf * rate.y + sf * ct * rate.z,
        -sf * rate.y + cf * ct * rate.z,
    )
}

/// Euler-angle rates from the body rate, `η̇ = W(η)⁻¹ ω`:
///
/// ```text
/// φ̇ = ω_x + (sφ ω_y + cφ ω_z) tan θ,   θ̇ = cφ ω_y − sφ ω_z,   ψ̇ = (sφ ω_y + cφ ω_z) / cos θ
/// ```
///
/// Singular at `cos θ = 0` (gimbal lock): the result is then huge or non-finite, never a panic.
pub fn euler_rate_from_body_rate(attitude: &Vec3, body_rate: &Vec3) -> Vec3 {
    let (sf, cf) = (math::sin(attitude.x), math::cos(attitude.x));
    let (st, ct) = (math::sin(attitude.y), math::cos(attitude.y));
    let yaw_part = (sf * body_rate.y + cf * body_rate.z) / ct;
    Vec3::new(
        body_rate.x + yaw_part * st,
        cf * body_rate.y - sf * body_rate.z,
        yaw_part,
    )
}

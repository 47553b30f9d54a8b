//! The "paper" plant: the seed's Euler-angle quadrotor model (its eq. 4/6, written out in SPEC §1.1).
//!
//! State `x = [ξ, ξ̇, η, η̇]` (12 entries): position `ξ = (x, y, z)` \[m\] and velocity [m/s] in the world frame
//! (z up), ZYX Euler angles `η = (φ, θ, ψ)` \[rad\] and their rates `η̇` [rad/s]. With the command `(U, τ)` held
//! over the step,
//!
//! ```text
//! φ̈ = [(Iy−Iz) θ̇ψ̇ − Kfax φ̇|φ̇| − kx φ̇ − Jr Ω_r θ̇ + τφ] / Ix + dφ
//! θ̈ = [(Iz−Ix) φ̇ψ̇ − Kfay θ̇|θ̇| − ky θ̇ + Jr Ω_r φ̇ + τθ] / Iy + dθ
//! ψ̈ = [(Ix−Iy) φ̇θ̇ − Kfaz ψ̇|ψ̇| − kz ψ̇ + τψ] / Iz + dψ
//! ẍ = (cφ sθ cψ + sφ sψ) U/m − Kftx ẋ/m + dx
//! ÿ = (cφ sθ sψ − sφ cψ) U/m − Kfty ẏ/m + dy
//! z̈ = (cφ cθ) U/m − g − Kftz ż/m + dz
//! ```
//!
//! - Quadratic friction is `Kfa η̇|η̇|`, against the motion in both directions (the literature's `η̇²` brakes in
//!   one direction only: a recorded choice). The linear term `k = angular_drag_linear` is zero for Sets A/B.
//! - `Ω_r = ω1 − ω2 + ω3 − ω4` from the rotor speeds that realise the held command through the mixer
//!   ([`Mixer::unlimited_speeds`]: negative squares clipped to 0, no speed limits — the paper's rotors are
//!   ideal). [`EulerPlant::with_gyroscopic`] turns the term off.
//! - Disturbance `d`: [`DisturbanceKind::Force`] is divided by the true `m` (linear) and `I` (angular),
//!   [`DisturbanceKind::Acceleration`] is added as is.
//! - The command is applied exactly: [`StepInfo::saturated`] is always false.
//! - [`EulerPlant::with_uncertainty`] adds drag, ground effect, rotor loss and payload inside the right-hand
//!   side ([`crate::uncertainty`]): drag and ground effect at every RK4 stage from the stage's state, rotor
//!   loss and payload from the step's start time on.
//!
//! Integration is classical RK4 ([`crate::rk4`]); every stage re-evaluates the attitude's three sine–cosine
//! pairs ([`math::sin_cos`], one argument reduction each), which is all the trigonometry the model needs.

use crate::error::Result;
use crate::mixer::Mixer;
use crate::params::QuadrotorParams;
use crate::plant::rigid_body::quaternion_from_euler;
use crate::plant::{FromParams, Plant, StepInfo, Truth};
use crate::rk4::rk4_step;
use crate::state::{Command, Disturbance, DisturbanceKind, State};
use crate::uncertainty::Uncertainty;
use crate::{math, Real, Vec3};
use nalgebra::SVector;

/// The 12-entry state vector `[ξ, ξ̇, η, η̇]`.
type Vector12 = SVector<Real, 12>;

/// Coefficients of the right-hand side, computed once from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coefficients {
    /// `1/m` [1/kg].
    inv_mass: Real,
    /// `Kft / m` per axis [1/s].
    translational_drag: Vec3,
    /// `g` [m/s²].
    gravity: Real,
    /// `1 / (Ix, Iy, Iz)`.
    inv_inertia: Vec3,
    /// `((Iy−Iz)/Ix, (Iz−Ix)/Iy, (Ix−Iy)/Iz)`.
    coupling: Vec3,
    /// `Kfa / I` per axis.
    quadratic_friction: Vec3,
    /// `k / I` per axis.
    linear_friction: Vec3,
    /// `(Jr/Ix, Jr/Iy)`.
    gyro_roll: Real,
    gyro_pitch: Real,
}

impl FromParams for Coefficients {
    fn from_params(p: &QuadrotorParams) -> Self {
        let i = p.inertia;
        let inv_inertia = i.map(|v| 1.0 / v);
        Self {
            inv_mass: 1.0 / p.mass,
            translational_drag: p.translational_drag / p.mass,
            gravity: p.gravity,
            inv_inertia,
            coupling: Vec3::new((i.y - i.z) / i.x, (i.z - i.x) / i.y, (i.x - i.y) / i.z),
            quadratic_friction: p.angular_drag_quadratic.component_mul(&inv_inertia),
            linear_friction: p.angular_drag_linear.component_mul(&inv_inertia),
            gyro_roll: p.rotor_inertia / i.x,
            gyro_pitch: p.rotor_inertia / i.y,
        }
    }
}

/// What is held over one step: the command and disturbance, reduced to accelerations.
#[derive(Debug, Clone, Copy)]
struct Held {
    /// `U / m` [m/s²].
    thrust_acceleration: Real,
    /// `τ / I + d_η` [rad/s²].
    angular_acceleration: Vec3,
    /// `d_ξ` [m/s²].
    linear_acceleration: Vec3,
    /// `Ω_r` [rad/s] (0 with the gyroscopic term off).
    residual_speed: Real,
}

/// The seed's Euler-angle quadrotor (SPEC §1.1), integrated with RK4 under a zero-order hold.
#[derive(Debug, Clone, PartialEq)]
pub struct EulerPlant {
    params: QuadrotorParams,
    mixer: Mixer,
    truth: Truth<Coefficients>,
    gyroscopic: bool,
    x: Vector12,
    time: Real,
}

impl EulerPlant {
    /// A plant with the true parameters `params`, at rest at the origin, time 0, gyroscopic term on.
    ///
    /// # Errors
    /// [`crate::Error`] from [`QuadrotorParams::validate`], naming the offending field.
    pub fn new(params: QuadrotorParams) -> Result<Self> {
        let mixer = Mixer::new(&params)?;
        Ok(Self {
            params,
            mixer,
            truth: Truth::new(&params),
            gyroscopic: true,
            x: Vector12::zeros(),
            time: 0.0,
        })
    }

    /// Turns the gyroscopic term `Jr Ω_r` on or off (off when a scenario has no rotor model).
    pub fn with_gyroscopic(mut self, on: bool) -> Self {
        self.gyroscopic = on;
        self
    }

    /// Whether the gyroscopic term is on.
    pub fn gyroscopic(&self) -> bool {
        self.gyroscopic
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

    /// Reduces the held command and disturbance to the accelerations the right-hand side adds, with the
    /// coefficients `c` of the step and the rotor loss of a step starting at `t`.
    fn held(
        &self,
        c: &Coefficients,
        t: Real,
        command: &Command,
        disturbance: &Disturbance,
    ) -> Held {
        // The rotors realise the command; a lost rotor's share is scaled on the way (module docs of
        // `crate::uncertainty`): exact inverse, scale, forward map.
        let realised = match self.truth.uncertainty.lost_rotor(t) {
            Some((rotor, kept)) => {
                let mut squares = self.mixer.unclipped_speed_squares(command);
                squares[rotor] *= kept;
                self.mixer.forward_squares(&squares)
            }
            None => *command,
        };
        let (linear, angular) = match disturbance.kind {
            DisturbanceKind::Force => (
                disturbance.linear * c.inv_mass,
                disturbance.angular.component_mul(&c.inv_inertia),
            ),
            DisturbanceKind::Acceleration => (disturbance.linear, disturbance.angular),
        };
        Held {
            thrust_acceleration: realised.thrust * c.inv_mass,
            angular_acceleration: realised.torque.component_mul(&c.inv_inertia) + angular,
            linear_acceleration: linear,
            residual_speed: if self.gyroscopic {
                self.mixer
                    .rotor_momentum_speed(&self.mixer.unlimited_speeds(command))
            } else {
                0.0
            },
        }
    }

    /// The right-hand side `ẋ = f(x)` of SPEC §1.1 with `held` fixed, and the state-dependent part of `u`.
    #[inline]
    fn derivative(c: &Coefficients, held: &Held, u: &Uncertainty, x: &Vector12) -> Vector12 {
        let (sf, cf) = math::sin_cos(x[6]);
        let (st, ct) = math::sin_cos(x[7]);
        let (sp, cp) = math::sin_cos(x[8]);
        let (dphi, dtheta, dpsi) = (x[9], x[10], x[11]);
        let mut a = held.thrust_acceleration;
        if u.has_ground_effect() {
            a *= u.ground_effect.thrust_gain(x[2]);
        }
        let d = &held.linear_acceleration;
        let e = &held.angular_acceleration;
        let kt = &c.translational_drag;
        let kq = &c.quadratic_friction;
        let kl = &c.linear_friction;
        let gyro = held.residual_speed;
        let mut acceleration = Vec3::new(
            (cf * st * cp + sf * sp) * a - kt.x * x[3] + d.x,
            (cf * st * sp - sf * cp) * a - kt.y * x[4] + d.y,
            cf * ct * a - c.gravity - kt.z * x[5] + d.z,
        );
        if u.has_drag() {
            let v = Vec3::new(x[3], x[4], x[5]);
            let body_to_world = || {
                *quaternion_from_euler(&Vec3::new(x[6], x[7], x[8]))
                    .to_rotation_matrix()
                    .matrix()
            };
            acceleration += u.drag_force(&v, body_to_world) * c.inv_mass;
        }
        Vector12::from([
            x[3],
            x[4],
            x[5],
            acceleration.x,
            acceleration.y,
            acceleration.z,
            dphi,
            dtheta,
            dpsi,
            c.coupling.x * dtheta * dpsi
                - (kq.x * math::abs(dphi) + kl.x) * dphi
                - c.gyro_roll * gyro * dtheta
                + e.x,
            c.coupling.y * dphi * dpsi - (kq.y * math::abs(dtheta) + kl.y) * dtheta
                + c.gyro_pitch * gyro * dphi
                + e.y,
            c.coupling.z * dphi * dtheta - (kq.z * math::abs(dpsi) + kl.z) * dpsi + e.z,
        ])
    }
}

impl Plant for EulerPlant {
    fn params(&self) -> &QuadrotorParams {
        &self.params
    }

    fn time(&self) -> Real {
        self.time
    }

    fn state(&self) -> State {
        let x = &self.x;
        State {
            position: x.fixed_rows::<3>(0).into_owned(),
            velocity: x.fixed_rows::<3>(3).into_owned(),
            attitude: x.fixed_rows::<3>(6).into_owned(),
            attitude_rate: x.fixed_rows::<3>(9).into_owned(),
        }
    }

    fn reset(&mut self, initial: &State) {
        self.x.fixed_rows_mut::<3>(0).copy_from(&initial.position);
        self.x.fixed_rows_mut::<3>(3).copy_from(&initial.velocity);
        self.x.fixed_rows_mut::<3>(6).copy_from(&initial.attitude);
        self.x
            .fixed_rows_mut::<3>(9)
            .copy_from(&initial.attitude_rate);
        self.time = 0.0;
    }

    fn step(&mut self, command: &Command, disturbance: &Disturbance, dt: Real) -> StepInfo {
        debug_assert!(dt > 0.0 && dt.is_finite(), "dt = {dt}");
        let c = self.truth.at(self.time);
        let held = self.held(c, self.time, command, disturbance);
        let u = &self.truth.uncertainty;
        self.x = rk4_step(&self.x, dt, |x| Self::derivative(c, &held, u, x));
        self.time += dt;
        StepInfo { saturated: false }
    }
}

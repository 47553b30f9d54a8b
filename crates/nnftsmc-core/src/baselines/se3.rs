//! Geometric tracking control on SE(3) after T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control
//! of a quadrotor UAV on SE(3)", IEEE CDC 2010, with z up and optional integral terms (Goodarzi, Lee, Lee,
//! "Geometric nonlinear PID control of a quadrotor UAV on SE(3)", ECC 2013) — SPEC §4.
//!
//! With `e_x = p − p_d`, `e_v = v − v_d` and gains normalised by the nominal mass and inertia
//! (`k_x = m0 kx`, `k_R = J0 kr`, …):
//!
//! ```text
//! a_des = −kx e_x − kv e_v + I_x + ẍ_d + g e3,   I_x = −ki_x ∫ e_x dt           (Lee eq. 15, / m0)   [m/s²]
//! f     = limit(a_des)   (vertical first, tilt, total — the only departure: Lee has no limits)
//! U     = m0 f · R e3                                                          (eq. 15)             [N]
//! b3d   = f / ‖f‖,  R_d = [b1d b2d b3d] with ZYX yaw ψ_d                         (eq. 19–20)
//! e_R   = ½ (R_dᵀ R − Rᵀ R_d)^∨,  e_Ω = Ω − Rᵀ R_d Ω_d                          (eq. 10–11)
//! M     = J0 (−kr e_R − kw e_Ω + I_R − Ω̂ Rᵀ R_d Ω_d + Rᵀ R_d Ω̇_d) + Ω × J0 Ω,  I_R = −ki_R ∫ e_R dt (eq. 16)
//! ```
//!
//! - **Body rates**: [`crate::state::State`] gives ZYX Euler angles `η` and Euler-angle rates `η̇`; the law
//!   uses `R = R(η)` and `Ω = W(η) η̇`
//!   ([`body_rate_from_euler_rate`]).
//! - **Output**: `τ = M`, the body moment. On the seed's Euler-angle plant (SPEC §1.1) the torques
//!   `(τφ, τθ, τψ)` drive `η̈` directly, `η̈ = J⁻¹(τ + …)`: that model is the small-angle one in which
//!   `Ω ≈ η̇` and body moments and Euler-axis torques coincide, so `M` is passed as `(τφ, τθ, τψ)`
//!   unchanged; on the rigid-body plant it is exact.
//! - **Heading**: `b1d ∝ y_c × b3d` with `y_c = (−sψ_d, cψ_d, 0)` instead of Lee's projection of
//!   `b1c = (cψ_d, sψ_d, 0)`: the same construction up to the choice of the free heading vector, chosen
//!   so that the ZYX yaw of `R_d` is exactly `ψ_d` (Mellinger & Kumar 2011).
//! - **`Ω_d`, `Ω̇_d`**: Lee derives them analytically from the jerk and snap of the reference, which
//!   [`Reference`] does not carry. Here `Ω̂_d ≈ R_d,prevᵀ (R_d − R_d,prev) / dt` (so
//!   `Ω_d ≈ (R_d,prevᵀ R_d)^∨ / dt`), smoothed by the tanh tracking differentiator (SPEC §2.4), whose
//!   derivative output is `Ω̇_d`. Off (`angular_feedforward = 0`, the default: see [`Se3Gains::default`])
//!   sets both to zero.
//! - **Integral terms**: with `position.ki = attitude.ki = 0` the law is exactly Lee 2010. They are on by
//!   default because the seed's scenarios have constant force and torque disturbances (0.1 N m on
//!   `Ix = 3.8e-3 kg m²` is 26 rad/s²) that a PD law leaves as a steady error; each is clamped to
//!   `±integral_limit` and frozen while the actuators saturate. Drag is left to the integrals.

use crate::controller::{ControlOutput, Controller, Diagnostics, LoopDiagnostics};
use crate::error::{self, Result};
use crate::gains;
use crate::observer::{TanhGains, TrackingDifferentiator};
use crate::params::QuadrotorParams;
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};

use crate::plant::rigid_body::body_rate_from_euler_rate;

use super::geometry::{self, Mat3, ThrustLimits};
use super::pid::integrate_clamped;

/// Gains of [`Se3`], normalised by the nominal mass and inertia. Keys for [`Tunable`](crate::Tunable): `position.{kx,
/// kv, ki, integral_limit}`, `attitude.{kr, kw, ki, integral_limit}`, `max_tilt`, `thrust.min`, `thrust.max`,
/// `angular_feedforward`, `angular_feedforward.{r, a1, a2, b1, b2}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3Gains {
    /// Position gain `k_x / m0` per axis [1/s²].
    pub kx: Vec3,
    /// Velocity gain `k_v / m0` per axis [1/s].
    pub kv: Vec3,
    /// Position integral gain per axis [1/s³] (0: Lee 2010).
    pub position_ki: Vec3,
    /// Bound on the position integral term [m/s²].
    pub position_integral_limit: Vec3,
    /// Attitude gain `J0⁻¹ k_R` per axis [1/s²].
    pub kr: Vec3,
    /// Angular-rate gain `J0⁻¹ k_Ω` per axis [1/s].
    pub kw: Vec3,
    /// Attitude integral gain per axis [1/s³] (0: Lee 2010).
    pub attitude_ki: Vec3,
    /// Bound on the attitude integral term [rad/s²].
    pub attitude_integral_limit: Vec3,
    /// Largest commanded tilt \[rad\], in `(0, π/2)`.
    pub max_tilt: Real,
    /// Least vertical thrust, a multiple of `m0 g` (`0 < thrust.min < 1`).
    pub thrust_min: Real,
    /// Largest total thrust, a multiple of `m0 g` (`> 1`).
    pub thrust_max: Real,
    /// Use the `Ω_d`, `Ω̇_d` terms of eq. 11 and 16.
    pub angular_feedforward: bool,
    /// The tracking differentiator that smooths `Ω_d` and gives `Ω̇_d`.
    pub angular_feedforward_filter: TanhGains,
}

impl Default for Se3Gains {
    /// Tuned on the seed's Euler-angle plant with Set A on `scenario::paper(1|2|3)` via `sim::run`, to the
    /// same linearised closed loop as [`super::PidGains::default`] so that the two flight-stack references
    /// differ in structure, not in bandwidth: translation `s³ + kv s² + kx s + ki` with the poles of
    /// `s³ + 6s² + 24s + 18` (x, y) and `s³ + 10s² + 52s + 48` (z), rotation `s³ + kw s² + kr s + ki_R`
    /// with those of `s³ + 30s² + 440s + 1600` (roll, pitch) and `s³ + 15s² + 120s + 240` (yaw).
    /// This is also where the tuning rule used for every baseline puts it: the translational bandwidth raised
    /// on a ×1.25 grid (rotation fixed) until the mean torque chattering over sims 1–3 doubles or a scenario's
    /// steady-state error grows (here at ×1.56: sim 1's steady error rises from 1e-7 to 2e-2 m), then one
    /// step below the last improving point.
    ///
    /// The angular feed-forward is off: with `Ω_d` differentiated numerically from `R_d` ([`Reference`] has
    /// no jerk or snap for Lee's analytic `Ω_d`), it made sim 1's take-off diverge at t = 0.1 s with the
    /// position gains at 0.6× these, and where it is stable it changes the errors by under 1 %.
    fn default() -> Self {
        Self {
            kx: Vec3::new(24.0, 24.0, 52.0),
            kv: Vec3::new(6.0, 6.0, 10.0),
            position_ki: Vec3::new(18.0, 18.0, 48.0),
            position_integral_limit: Vec3::new(3.0, 3.0, 5.0),
            kr: Vec3::new(440.0, 440.0, 120.0),
            kw: Vec3::new(30.0, 30.0, 15.0),
            attitude_ki: Vec3::new(1600.0, 1600.0, 240.0),
            attitude_integral_limit: Vec3::new(50.0, 50.0, 30.0),
            max_tilt: 0.6,
            thrust_min: 0.1,
            thrust_max: 3.0,
            angular_feedforward: false,
            angular_feedforward_filter: TanhGains {
                r: 10.0,
                ..TanhGains::default()
            },
        }
    }
}

impl Se3Gains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`Error`](crate::Error) naming the key: `position.kx`, `position.kv`, `attitude.kr`, `attitude.kw`
    /// positive, integral gains and limits non-negative, `0 < max_tilt < π/2`,
    /// `0 < thrust.min < 1 < thrust.max`, the filter gains positive (`angular_feedforward.r`, …).
    pub fn validate(&self) -> Result<()> {
        error::positive3("position.kx", &self.kx)?;
        error::positive3("position.kv", &self.kv)?;
        error::non_negative3("position.ki", &self.position_ki)?;
        error::non_negative3("position.integral_limit", &self.position_integral_limit)?;
        error::positive3("attitude.kr", &self.kr)?;
        error::positive3("attitude.kw", &self.kw)?;
        error::non_negative3("attitude.ki", &self.attitude_ki)?;
        error::non_negative3("attitude.integral_limit", &self.attitude_integral_limit)?;
        geometry::validate_flight_limits(self.max_tilt, self.thrust_min, self.thrust_max)?;
        let f = &self.angular_feedforward_filter;
        error::positive("angular_feedforward.r", f.r)?;
        error::positive("angular_feedforward.a1", f.a1)?;
        error::positive("angular_feedforward.a2", f.a2)?;
        error::positive("angular_feedforward.b1", f.b1)?;
        error::positive("angular_feedforward.b2", f.b2)?;
        Ok(())
    }
}

gains::tunable! {
    Se3Gains {
        "position.kx" => kx,
        "position.kv" => kv,
        "position.ki" => position_ki,
        "position.integral_limit" => position_integral_limit,
        "attitude.kr" => kr,
        "attitude.kw" => kw,
        "attitude.ki" => attitude_ki,
        "attitude.integral_limit" => attitude_integral_limit,
        "max_tilt" => max_tilt,
        "thrust.min" => thrust_min,
        "thrust.max" => thrust_max,
        "angular_feedforward" => angular_feedforward,
        "angular_feedforward." => angular_feedforward_filter: TanhGains,
    }
}

/// The geometric SE(3) baseline (`"se3"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3 {
    gains: Se3Gains,
    mass: Real,
    inertia: Vec3,
    gravity: Real,
    limits: ThrustLimits,
    position_integral: Vec3,
    attitude_integral: Vec3,
    omega_d_filter: TrackingDifferentiator,
    last_rd: Option<Mat3>,
    last_t: Option<Real>,
    saturated: bool,
}

impl Se3 {
    /// A geometric SE(3) controller for a quadrotor with the `nominal` parameters.
    ///
    /// # Errors
    /// [`Error`](crate::Error) naming the first invalid nominal parameter ([`QuadrotorParams::validate`])
    /// or gain ([`Se3Gains::validate`]).
    pub fn new(nominal: &QuadrotorParams, gains: &Se3Gains) -> Result<Self> {
        nominal.validate()?;
        gains.validate()?;
        Ok(Self {
            gains: *gains,
            mass: nominal.mass,
            inertia: nominal.inertia,
            gravity: nominal.gravity,
            limits: ThrustLimits::of_weight(
                gains.thrust_min,
                gains.thrust_max,
                gains.max_tilt,
                nominal.gravity,
            ),
            position_integral: Vec3::zeros(),
            attitude_integral: Vec3::zeros(),
            omega_d_filter: TrackingDifferentiator::from_validated(
                gains.angular_feedforward_filter,
            ),
            last_rd: None,
            last_t: None,
            saturated: false,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &Se3Gains {
        &self.gains
    }

    /// `(Ω_d, Ω̇_d)` from the finite difference of `R_d`, smoothed (zero on the first call).
    fn desired_rates(&mut self, rd: &Mat3, dt: Real) -> (Vec3, Vec3) {
        let previous = self.last_rd.replace(*rd);
        if !self.gains.angular_feedforward {
            return (Vec3::zeros(), Vec3::zeros());
        }
        match previous {
            Some(prev) if dt > 0.0 => {
                let raw = geometry::vee_skew(&(prev.transpose() * rd)) / dt;
                let (omega_d, omega_d_dot, _) = self.omega_d_filter.step(&raw, dt);
                (omega_d, omega_d_dot)
            }
            _ => {
                let (omega_d, omega_d_dot, _) = self.omega_d_filter.output();
                (omega_d, omega_d_dot)
            }
        }
    }
}

impl Controller for Se3 {
    fn name(&self) -> &'static str {
        "se3"
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let dt = match self.last_t {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        self.last_t = Some(t);
        let g = self.gains;

        // Translational loop (eq. 15): desired specific force, limited.
        let e_x = state.position - reference.position;
        let e_v = state.velocity - reference.velocity;
        let e3 = Vec3::new(0.0, 0.0, self.gravity);
        let a_unlimited = -g.kx.component_mul(&e_x) - g.kv.component_mul(&e_v)
            + self.position_integral
            + reference.acceleration;
        let f = self.limits.apply(&(a_unlimited + e3));
        let a_applied = f - e3;
        integrate_clamped(
            &mut self.position_integral,
            &g.position_ki,
            &g.position_integral_limit,
            &-e_x,
            &a_unlimited,
            &a_applied,
            dt,
            self.saturated,
        );

        // Desired attitude (eq. 19–20) and thrust along the current body z axis.
        let r = geometry::rotation(&state.attitude);
        let b3d = f / math::norm3(&f);
        let rd = geometry::attitude_from_body_z(&b3d, reference.yaw);
        let thrust = (self.mass * f.dot(&r.column(2))).max(0.0);

        // Attitude loop (eq. 10, 11, 16).
        let (omega_d, omega_d_dot) = self.desired_rates(&rd, dt);
        let omega = body_rate_from_euler_rate(&state.attitude, &state.attitude_rate);
        let rt_rd = r.transpose() * rd;
        let e_r = geometry::vee_skew(&(rd.transpose() * r));
        let omega_d_body = rt_rd * omega_d;
        let e_w = omega - omega_d_body;
        let alpha = -g.kr.component_mul(&e_r) - g.kw.component_mul(&e_w) + self.attitude_integral
            - omega.cross(&omega_d_body)
            + rt_rd * omega_d_dot;
        integrate_clamped(
            &mut self.attitude_integral,
            &g.attitude_ki,
            &g.attitude_integral_limit,
            &-e_r,
            &alpha,
            &alpha,
            dt,
            self.saturated,
        );
        let torque =
            self.inertia.component_mul(&alpha) + omega.cross(&self.inertia.component_mul(&omega));

        ControlOutput {
            command: Command { thrust, torque },
            diagnostics: Diagnostics {
                position: LoopDiagnostics {
                    error: e_x,
                    output: a_applied,
                    ..LoopDiagnostics::default()
                },
                attitude: LoopDiagnostics {
                    error: e_r,
                    output: alpha,
                    ..LoopDiagnostics::default()
                },
                attitude_command: geometry::euler(&rd),
                virtual_control: a_applied,
            },
        }
    }

    fn reset(&mut self) {
        self.position_integral = Vec3::zeros();
        self.attitude_integral = Vec3::zeros();
        self.omega_d_filter.reset();
        self.last_rd = None;
        self.last_t = None;
        self.saturated = false;
    }

    fn set_saturated(&mut self, saturated: bool) {
        self.saturated = saturated;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::test_support::assert_holds_hover;

    #[test]
    fn hover_needs_hover_thrust_and_no_torque() {
        let p = QuadrotorParams::default();
        let mut c = Se3::new(&p, &Se3Gains::default()).unwrap();
        assert_holds_hover(&mut c, &p, 3, 1e-6);
    }

    #[test]
    fn attitude_error_is_the_rotation_error() {
        // Small roll error: e_R ≈ (δφ, 0, 0) and the moment opposes it.
        let p = QuadrotorParams::default();
        let mut c = Se3::new(&p, &Se3Gains::default()).unwrap();
        let hold = Reference::hold(Vec3::zeros(), 0.0);
        let s = State {
            attitude: Vec3::new(0.01, 0.0, 0.0),
            ..State::default()
        };
        let out = c.update(0.0, &s, &hold);
        let e_r = out.diagnostics.attitude.error;
        assert!((e_r.x - 0.01).abs() < 1e-4 && e_r.y.abs() < 1e-6 && e_r.z.abs() < 1e-6);
        assert!(out.command.torque.x < 0.0);
    }
}

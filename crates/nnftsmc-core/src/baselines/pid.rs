//! Cascaded PID as flight stacks fly it (PX4 `mc_pos_control` / `mc_att_control` / `mc_rate_control`,
//! Crazyflie `controller_pid`): position P → velocity PID → attitude P → rate PID, with derivative on
//! measurement, integrator anti-windup and output limits (SPEC §4).
//!
//! ```text
//! v_sp = v_d + Kp_pos (p_d − p)                                  clamped per axis to velocity_limit   [m/s]
//! a_sp = a_d + Kp_v (v_sp − v) + I_v − Kd_v v̇_f                   clamped per axis to output_limit     [m/s²]
//! f    = limit(a_sp + g e3)    vertical first, then tilt, then total (PX4 priority)                    [m/s²]
//! U    = m0 ‖f‖,   φ_d = asin((f_x sψ_d − f_y cψ_d)/‖f‖),   θ_d = atan2(f_x cψ_d + f_y sψ_d, f_z)      (eq. 10)
//! η̇_sp = Kp_att (η_d − η) + (0, 0, ψ̇_d)                         clamped per axis to rate_limit        [rad/s]
//! ω_sp = W(η) η̇_sp,   ω = W(η) η̇                                 (body rates, `plant::rigid_body`)
//! α    = Kp_r (ω_sp − ω) + I_r − Kd_r ω̇_f                          clamped per axis to output_limit     [rad/s²]
//! τ    = J0 α                                                                                          [N m]
//! ```
//!
//! - **Derivative on measurement**: the D terms act on the filtered derivative of the measured velocity
//!   (`v̇_f`) and body rate (`ω̇_f`), not of the error, so set-point steps cause no derivative kick. The
//!   filter is first order with cut-off `derivative_cutoff` \[Hz\] (PX4's `MC_DTERM_CUTOFF`, `MPC` velocity
//!   derivative filter).
//! - **Anti-windup**: each integrator term `I = ki ∫e` is clamped to `±integral_limit` (in output units), is
//!   not integrated on an axis whose output is limited while its error pushes further into the limit
//!   (conditional integration; for the velocity loop the limit includes the tilt and thrust limits), and is
//!   frozen while the plant reports actuator saturation ([`Controller::set_saturated`], as PX4 feeds back the
//!   mixer's saturation flags).
//! - **Units**: the rate loop commands an angular acceleration that is scaled by the nominal inertia `J0`,
//!   so the gains are in physical units (`1/s`, `1/s²`) and carry across airframes — PX4 instead normalises
//!   by actuator effectiveness. Likewise the velocity loop commands an acceleration scaled by `m0`.
//! - The attitude P acts on ZYX Euler-angle errors (Crazyflie), the rate loop on body rates (PX4); on the
//!   seed's Euler-angle plant the commanded torques act on `η̈` directly, which agrees with body moments in
//!   its small-angle model.
//! - The controller knows only the nominal `m0`, `J0`, `g`; drag is left to the integrators, as in a flight
//!   stack.

use crate::controller::{ControlOutput, Controller, Diagnostics, LoopDiagnostics};
use crate::error::{self, Result};
use crate::gains::{self, GainTable};
use crate::params::QuadrotorParams;
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};

use crate::plant::rigid_body::body_rate_from_euler_rate;

use super::geometry::{self, ThrustLimits};

/// Gains of one three-channel PID loop (velocity or body rate), per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidLoopGains {
    /// Proportional gain [1/s].
    pub kp: Vec3,
    /// Integral gain [1/s²].
    pub ki: Vec3,
    /// Derivative gain on the measured signal's filtered derivative [–].
    pub kd: Vec3,
    /// Bound on the integral term `ki ∫e`, in output units (m/s² or rad/s²).
    pub integral_limit: Vec3,
    /// Bound on the loop's output (m/s² or rad/s²).
    pub output_limit: Vec3,
    /// Cut-off of the first-order filter on the measured derivative \[Hz\].
    pub derivative_cutoff: Real,
}

/// Gains of [`Pid`]. Keys for [`Tunable`](crate::Tunable): `position.kp`, `position.velocity_limit`, `velocity.{kp, ki,
/// kd, integral_limit, output_limit, derivative_cutoff}`, `attitude.kp`, `attitude.rate_limit`, `rate.{kp, ki, kd,
/// integral_limit, output_limit, derivative_cutoff}`, `max_tilt`, `thrust.min`, `thrust.max`, `feedforward`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Position P gain, `(x, y, z)` [1/s].
    pub position_kp: Vec3,
    /// Velocity set-point limit per axis [m/s].
    pub velocity_limit: Vec3,
    /// Velocity PID, output an acceleration [m/s²].
    pub velocity: PidLoopGains,
    /// Attitude P gain, `(φ, θ, ψ)` [1/s].
    pub attitude_kp: Vec3,
    /// Euler-rate set-point limit per axis [rad/s].
    pub rate_limit: Vec3,
    /// Body-rate PID, output an angular acceleration [rad/s²].
    pub rate: PidLoopGains,
    /// Largest commanded tilt \[rad\], in `(0, π/2)`.
    pub max_tilt: Real,
    /// Least vertical thrust, a multiple of the nominal hover thrust `m0 g` (`> 0`).
    pub thrust_min: Real,
    /// Largest total thrust, a multiple of `m0 g` (`> thrust_min`).
    pub thrust_max: Real,
    /// Feed the reference velocity and acceleration forward (PX4 does for trajectories).
    pub feedforward: bool,
}

impl Default for PidGains {
    /// Tuned on the seed's Euler-angle plant with Set A (`QuadrotorParams::default()`) on
    /// `scenario::paper(1|2|3)` via `sim::run` at 1 kHz.
    ///
    /// Linearised about hover each half is a third-order loop: translation
    /// `s³ + kv s² + (kv kp + ki) s + kp ki` (`kp` position, `kv`, `ki` velocity PID), rotation
    /// `s³ + kr s² + (kr ka + ki_r) s + ka ki_r` (`ka` attitude P, `kr`, `ki_r` rate PID). Each was scaled as
    /// a whole (`kp, kv, kr, ka ∝ λ`, `ki ∝ λ²`, which scales its poles by `λ`) from a PX4-like start, and `λ`
    /// raised on a ×1.25 grid — the rule used for every baseline: the translational (outer or surface)
    /// bandwidth is raised, the rotation held at ≈ 17–20 rad/s (2.5× below the 50 rad/s of a 20 ms motor),
    /// until the mean torque chattering over sims 1–3 doubles or a scenario's steady-state error grows
    /// (here at ×1.56 of these gains: chattering ×2.0; at ×1.95 the loop oscillates), and the default is one
    /// step below the last improving point. Translation: poles of `s³ + 6s² + 24s + 18` (x, y),
    /// `s³ + 10s² + 52s + 48` (z); rotation `s³ + 30s² + 440s + 1600` (roll, pitch), `s³ + 15s² + 120s +
    /// 240` (yaw). Integral limits cover the seed's disturbances (0.1 N m on `Ix = 3.8e-3 kg m²` is
    /// 26 rad/s²). `kd` on the velocity loop is small: it changes the errors by under 1 %.
    fn default() -> Self {
        Self {
            position_kp: Vec3::new(3.0, 3.0, 4.0),
            velocity_limit: Vec3::new(3.0, 3.0, 2.0),
            velocity: PidLoopGains {
                kp: Vec3::new(6.0, 6.0, 10.0),
                ki: Vec3::new(6.0, 6.0, 12.0),
                kd: Vec3::new(0.1, 0.1, 0.0),
                integral_limit: Vec3::new(3.0, 3.0, 5.0),
                output_limit: Vec3::new(10.0, 10.0, 10.0),
                derivative_cutoff: 20.0,
            },
            attitude_kp: Vec3::new(8.0, 8.0, 4.0),
            rate_limit: Vec3::new(5.0, 5.0, 3.0),
            rate: PidLoopGains {
                kp: Vec3::new(30.0, 30.0, 15.0),
                ki: Vec3::new(200.0, 200.0, 60.0),
                kd: Vec3::new(0.0, 0.0, 0.0),
                integral_limit: Vec3::new(50.0, 50.0, 30.0),
                output_limit: Vec3::new(300.0, 300.0, 150.0),
                derivative_cutoff: 30.0,
            },
            max_tilt: 0.6,
            thrust_min: 0.1,
            thrust_max: 3.0,
            feedforward: true,
        }
    }
}

impl PidLoopGains {
    /// Checks the loop's gains, naming errors by their per-loop keys (`kp`, …).
    fn validate(&self) -> Result<()> {
        error::positive3("kp", &self.kp)?;
        error::non_negative3("ki", &self.ki)?;
        error::non_negative3("kd", &self.kd)?;
        error::non_negative3("integral_limit", &self.integral_limit)?;
        error::positive3("output_limit", &self.output_limit)?;
        error::positive("derivative_cutoff", self.derivative_cutoff)?;
        Ok(())
    }
}

gains::tunable! {
    PidLoopGains {
        "kp" => kp,
        "ki" => ki,
        "kd" => kd,
        "integral_limit" => integral_limit,
        "output_limit" => output_limit,
        "derivative_cutoff" => derivative_cutoff,
    }
}

impl PidGains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`Error`](crate::Error) naming the key (e.g. `"velocity.kp"`): proportional gains, limits and
    /// cut-offs must be positive, integral and derivative gains and integral limits non-negative,
    /// `0 < max_tilt < π/2`, `0 < thrust.min < 1 < thrust.max` (hover must be reachable).
    pub fn validate(&self) -> Result<()> {
        error::positive3("position.kp", &self.position_kp)?;
        error::positive3("position.velocity_limit", &self.velocity_limit)?;
        (self.velocity.validate()).map_err(|e| e.within("velocity.", KEYS))?;
        error::positive3("attitude.kp", &self.attitude_kp)?;
        error::positive3("attitude.rate_limit", &self.rate_limit)?;
        (self.rate.validate()).map_err(|e| e.within("rate.", KEYS))?;
        geometry::validate_flight_limits(self.max_tilt, self.thrust_min, self.thrust_max)?;
        Ok(())
    }
}

gains::tunable! {
    PidGains {
        "position.kp" => position_kp,
        "position.velocity_limit" => velocity_limit,
        "velocity." => velocity: PidLoopGains,
        "attitude.kp" => attitude_kp,
        "attitude.rate_limit" => rate_limit,
        "rate." => rate: PidLoopGains,
        "max_tilt" => max_tilt,
        "thrust.min" => thrust_min,
        "thrust.max" => thrust_max,
        "feedforward" => feedforward,
    }
}

const KEYS: &[&str] = <PidGains as GainTable>::KEYS;

/// The state of one three-channel PID loop: the integral term and the filtered measured derivative.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct PidLoop {
    integral: Vec3,
    derivative: Vec3,
    last_measurement: Option<Vec3>,
}

impl PidLoop {
    /// Returns the limited output and the unlimited one:
    /// `kp e + I − kd ṁ_f + feedforward`, `ṁ_f` the filtered derivative of `measurement`.
    fn output(
        &mut self,
        g: &PidLoopGains,
        error: &Vec3,
        measurement: &Vec3,
        feedforward: &Vec3,
        dt: Real,
    ) -> (Vec3, Vec3) {
        if let Some(last) = self.last_measurement.filter(|_| dt > 0.0) {
            let raw = (measurement - last) / dt;
            let tau = 1.0 / (2.0 * math::PI * g.derivative_cutoff);
            self.derivative += (raw - self.derivative) * (dt / (tau + dt));
        }
        self.last_measurement = Some(*measurement);
        let unlimited = g.kp.component_mul(error) + self.integral
            - g.kd.component_mul(&self.derivative)
            + feedforward;
        let limited = unlimited.zip_map(&g.output_limit, |u, l| u.clamp(-l, l));
        (limited, unlimited)
    }

    /// See [`integrate_clamped`].
    fn integrate(
        &mut self,
        g: &PidLoopGains,
        error: &Vec3,
        unlimited: &Vec3,
        applied: &Vec3,
        dt: Real,
        frozen: bool,
    ) {
        integrate_clamped(
            &mut self.integral,
            &g.ki,
            &g.integral_limit,
            error,
            unlimited,
            applied,
            dt,
            frozen,
        );
    }
}

/// The anti-windup integrator of the flight-stack baselines: adds `ki e dt` to the integral term on each
/// channel unless `frozen` (actuators saturated) or the output was limited (`applied ≠ unlimited`) while
/// the error pushes further into the limit (conditional integration); then clamps it to `±limit`.
#[allow(clippy::too_many_arguments)]
pub(super) fn integrate_clamped(
    integral: &mut Vec3,
    ki: &Vec3,
    limit: &Vec3,
    error: &Vec3,
    unlimited: &Vec3,
    applied: &Vec3,
    dt: Real,
    frozen: bool,
) {
    if frozen || dt <= 0.0 {
        return;
    }
    for i in 0..3 {
        if (unlimited[i] - applied[i]) * error[i] > 0.0 {
            continue;
        }
        integral[i] = (integral[i] + ki[i] * error[i] * dt).clamp(-limit[i], limit[i]);
    }
}

/// The cascaded PID baseline (`"pid"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    gains: PidGains,
    mass: Real,
    inertia: Vec3,
    gravity: Real,
    limits: ThrustLimits,
    velocity: PidLoop,
    rate: PidLoop,
    last_t: Option<Real>,
    saturated: bool,
}

impl Pid {
    /// A cascaded PID for a quadrotor with the `nominal` parameters.
    ///
    /// # Errors
    /// [`Error`](crate::Error) naming the first invalid nominal parameter ([`QuadrotorParams::validate`])
    /// or gain ([`PidGains::validate`]).
    pub fn new(nominal: &QuadrotorParams, gains: &PidGains) -> Result<Self> {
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
            velocity: PidLoop::default(),
            rate: PidLoop::default(),
            last_t: None,
            saturated: false,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }
}

impl Controller for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let dt = match self.last_t {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        self.last_t = Some(t);
        let g = &self.gains;
        let ff = if g.feedforward { 1.0 } else { 0.0 };

        // Position P → velocity set-point.
        let position_error = reference.position - state.position;
        let velocity_sp = (g.position_kp.component_mul(&position_error) + reference.velocity * ff)
            .zip_map(&g.velocity_limit, |v, l| v.clamp(-l, l));

        // Velocity PID → acceleration set-point → limited specific thrust.
        let velocity_error = velocity_sp - state.velocity;
        let (a_sp, a_unlimited) = self.velocity.output(
            &g.velocity,
            &velocity_error,
            &state.velocity,
            &(reference.acceleration * ff),
            dt,
        );
        let e3 = Vec3::new(0.0, 0.0, self.gravity);
        let f = self.limits.apply(&(a_sp + e3));
        let a_applied = f - e3;
        self.velocity.integrate(
            &g.velocity,
            &velocity_error,
            &a_unlimited,
            &a_applied,
            dt,
            self.saturated,
        );

        // Thrust and attitude set-point (eq. 10 geometry on the limited thrust vector).
        let (phi_sp, theta_sp) = geometry::roll_pitch_from_thrust(&f, reference.yaw);
        let attitude_sp = Vec3::new(phi_sp, theta_sp, reference.yaw);

        // Attitude P → Euler-rate set-point → body-rate set-point.
        let attitude_error = Vec3::new(
            attitude_sp.x - state.attitude.x,
            attitude_sp.y - state.attitude.y,
            math::wrap_angle(attitude_sp.z - state.attitude.z),
        );
        let euler_rate_sp = (g.attitude_kp.component_mul(&attitude_error)
            + Vec3::new(0.0, 0.0, reference.yaw_rate * ff))
        .zip_map(&g.rate_limit, |v, l| v.clamp(-l, l));
        let rate_sp = body_rate_from_euler_rate(&state.attitude, &euler_rate_sp);
        let rate = body_rate_from_euler_rate(&state.attitude, &state.attitude_rate);

        // Rate PID → angular acceleration → torque.
        let rate_error = rate_sp - rate;
        let (alpha, alpha_unlimited) =
            self.rate
                .output(&g.rate, &rate_error, &rate, &Vec3::zeros(), dt);
        self.rate.integrate(
            &g.rate,
            &rate_error,
            &alpha_unlimited,
            &alpha,
            dt,
            self.saturated,
        );
        let torque = self.inertia.component_mul(&alpha);

        ControlOutput {
            command: Command {
                thrust: self.mass * math::norm3(&f),
                torque,
            },
            diagnostics: Diagnostics {
                position: LoopDiagnostics {
                    error: -position_error,
                    output: a_applied,
                    ..LoopDiagnostics::default()
                },
                attitude: LoopDiagnostics {
                    error: -attitude_error,
                    output: alpha,
                    ..LoopDiagnostics::default()
                },
                attitude_command: attitude_sp,
                virtual_control: a_applied,
            },
        }
    }

    fn reset(&mut self) {
        self.velocity = PidLoop::default();
        self.rate = PidLoop::default();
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
        let mut c = Pid::new(&p, &PidGains::default()).unwrap();
        assert_holds_hover(&mut c, &p, 1, 1e-9);
    }

    #[test]
    fn integrator_stops_at_its_limit_and_when_saturated() {
        let g = PidLoopGains {
            kp: Vec3::repeat(1.0),
            ki: Vec3::repeat(10.0),
            kd: Vec3::zeros(),
            integral_limit: Vec3::repeat(2.0),
            output_limit: Vec3::repeat(100.0),
            derivative_cutoff: 10.0,
        };
        let mut l = PidLoop::default();
        let e = Vec3::new(1.0, -1.0, 0.0);
        for _ in 0..1000 {
            let (a, u) = l.output(&g, &e, &Vec3::zeros(), &Vec3::zeros(), 0.01);
            l.integrate(&g, &e, &u, &a, 0.01, false);
        }
        assert_eq!(l.integral, Vec3::new(2.0, -2.0, 0.0));
        let before = l.integral;
        l.integrate(&g, &-e, &Vec3::zeros(), &Vec3::zeros(), 0.01, true);
        assert_eq!(l.integral, before, "frozen while saturated");
        // limited output with the error pushing further: no integration
        l.integrate(&g, &-e, &-e, &Vec3::zeros(), 0.01, false);
        assert_eq!(l.integral, before);
    }
}

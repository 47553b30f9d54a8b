//! Second-order (super-twisting) sliding mode control (SOSMC) after E.-H. Zheng, J.-J. Xiong, J.-L. Luo,
//! "Second order sliding mode control for a quadrotor UAV", ISA Transactions 53 (2014) 1350–1356 — the
//! seed's Ref. \[32\] and its baseline in sims 2 and 3, as SPEC §4 reconstructs it (the seed gives neither its
//! equations nor its gains).
//!
//! The quadrotor splits into a fully actuated part (`z` through `U`, `ψ` through `τψ`) and two
//! underactuated pairs (`x` with `θ`, `y` with `φ`), each with one sliding variable driven by the
//! super-twisting reaching law
//!
//! ```text
//! ṡ = −k1 |s|^(1/2) sign(s) + w,   ẇ = −k2 sign(s)                 (w integrated, one per surface)
//! ```
//!
//! With `e = x − x_d` throughout (SPEC writes the underactuated surfaces with `x̃ = x_d − x`, `θ_d − θ`: the
//! negative of the ones here, which the odd reaching law does not mind):
//!
//! ```text
//! altitude  s_z = ė_z + λ_z e_z          U  = m0 (g + Kft_z ż/m0 + z̈_d − λ_z ė_z + ST(s_z)) / (cφ cθ)
//! yaw       s_ψ = ė_ψ + λ_ψ e_ψ          ψ̈* = ψ̈_d − λ_ψ ė_ψ + ST(s_ψ)
//! x with θ  s_θ = λ1 ė_f + λ2 e_f + λ3 (θ̇ − θ̇_d) + λ4 (θ − θ_d)
//!                                        θ̈* = θ̈_d + (ST(s_θ) − λ1 ë_f − λ2 ė_f − λ4 (θ̇ − θ̇_d)) / λ3
//! y with φ  s_φ = λ1 ė_l + λ2 e_l + λ3 (φ̇ − φ̇_d) + λ4 (φ − φ_d)      (likewise for φ̈*)
//! torque    τ = J0 (η̈* − F(η̇)),   F = J0⁻¹ (−η̇ × J0 η̇ − Kfa ∘ η̇|η̇| − K_lin ∘ η̇)   (SPEC §2.5)
//! ```
//!
//! with the cascade's nominal model for `F` and the drag (one model for every law).
//!
//! Reconstruction choices (recorded):
//!
//! - **Heading frame.** The pairs are formed in the frame of the measured yaw ψ:
//!   `e_f = cψ e_x + sψ e_y` (forward, moved by pitch) and `e_l = sψ e_x − cψ e_y` (lateral, moved by roll),
//!   likewise for the error rates, so that exactly `ẍ_f = (U/m) cφ sθ` and `ẍ_l = (U/m) sφ` whatever the yaw
//!   (Zheng et al. pair `x` with `θ` and `y` with `φ` at ψ ≈ 0; the seed flies ψ = 0.5 rad in sim 1). The
//!   terms in ψ̇ from rotating the errors are left to the reaching law.
//! - **Model acceleration.** `ë_f, ë_l` in the equivalent control are the nominal model's, at the measured
//!   attitude with the thrust `U` just computed, minus the rotated reference acceleration.
//! - **`θ_d`, `φ_d`** are the attitude that realises the reference acceleration (eq. 10 with `v = ẍ_d` at the
//!   measured yaw, tilt limited): the feed-forward about which the surfaces regulate the errors (with
//!   `θ_d = φ_d = 0` a moving reference would leave a tracking error). Their derivatives come from the tanh
//!   tracking differentiator (SPEC §2.4), as in the cascade.
//! - **Hurwitz conditions.** On `s_θ = 0`, linearised about hover (`ë_f ≈ g (θ − θ_d)`), the forward error
//!   obeys `(λ3/g) e⃛ + (λ4/g) ë + λ1 ė + λ2 e = 0`: stable iff every `λ > 0` and `λ1 λ4 > λ2 λ3` (SPEC:
//!   `λ4/λ3 > 0`, `λ2/λ3 > 0`, `λ1 λ4 > λ2 λ3`). Both pairs share `λ1…λ4`, `k1`, `k2` (`Ix = Iy`).
//! - The lift `g + …` is floored at `min_lift g` and `cφ cθ` at `cos(max_tilt)` (so `U` stays finite); `w`
//!   is not integrated while the actuators saturate (anti-windup).
//!
//! Surfaces in the diagnostics: position `s = (s_θ, s_φ, s_z)` (the pairs in the order of `x`, `y`), attitude
//! `s = (s_φ, s_θ, s_ψ)`; `switching` holds the super-twisting terms `−k1 sig^(1/2)(s) + w`.

use crate::cascade::{CascadeGains, NominalModel};
use crate::controller::{ControlOutput, Controller, Diagnostics, LoopDiagnostics};
use crate::error::{self, Error, Result};
use crate::gains;
use crate::observer::{TanhGains, TrackingDifferentiator};
use crate::params::QuadrotorParams;
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};

use super::geometry::{self, ThrustLimits};

/// Gains of one super-twisting reaching law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuperTwistingGains {
    /// `k1 > 0` [unit(s)^(1/2) / s]: the `|s|^(1/2)` gain.
    pub k1: Real,
    /// `k2 > 0` [unit(s) / s]: the rate of `w`.
    pub k2: Real,
}

/// Gains of [`Sosmc`]. Keys for [`Tunable`](crate::Tunable): `altitude.{lambda, k1, k2}`, `yaw.{lambda, k1, k2}`,
/// `horizontal.{lambda1, lambda2, lambda3, lambda4, k1, k2}`, `max_tilt`, `min_lift`, `attitude_filter.{r, a1, a2, b1,
/// b2}` — all scalars.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SosmcGains {
    /// `λ_z > 0` [1/s].
    pub altitude_lambda: Real,
    /// Altitude reaching law (`s_z` in m/s).
    pub altitude: SuperTwistingGains,
    /// `λ_ψ > 0` [1/s].
    pub yaw_lambda: Real,
    /// Yaw reaching law (`s_ψ` in rad/s).
    pub yaw: SuperTwistingGains,
    /// `(λ1, λ2, λ3, λ4)` of both underactuated surfaces: [rad s/m²·s], [rad/(m s)], [–], [1/s] with `λ3`
    /// dimensionless, so that `s_θ`, `s_φ` are in rad/s.
    pub horizontal_lambda: [Real; 4],
    /// Reaching law of both underactuated surfaces.
    pub horizontal: SuperTwistingGains,
    /// Largest feed-forward tilt \[rad\], in `(0, π/2)`; also the floor `cos(max_tilt)` on `cφ cθ`.
    pub max_tilt: Real,
    /// Floor on the commanded lift as a fraction of `g`, in `(0, 1]`.
    pub min_lift: Real,
    /// Tracking differentiator giving `φ̇_d, φ̈_d, θ̇_d, θ̈_d` from the feed-forward angles.
    pub attitude_filter: TanhGains,
}

impl Default for SosmcGains {
    /// Tuned on the seed's Euler-angle plant with Set A on `scenario::paper(1|2|3)` via `sim::run` (see
    /// `docs/REPRODUCTION.md`), by the rule used for every baseline:
    ///
    /// - underactuated surfaces: `λ3 = 1` and the reduced dynamics `s³ + λ4 s² + g λ1 s + g λ2` given a
    ///   triple pole `−p` (`λ4 = 3p`, `λ1 = 3p²/g`, `λ2 = p³/g`); `p` raised on a ×1.25 grid from 4.5 rad/s
    ///   (the magnitude of the PID reference's dominant translational poles) until a scenario's
    ///   steady-state error grew (sim 3: 1.6e-3 → 3.0e-2 m at p = 42; the torque chattering grows by only
    ///   40 % up to there), then one step below the last improving point: `p = 27` rad/s. With the PID's
    ///   bandwidth (`p ≈ 4.5`) the steady-state RMS of sims 2 and 3 is 0.07 m: the coupled surface has no
    ///   integral action against the (unmatched) horizontal disturbance, whose steady error is
    ///   `λ4 d / (g λ2) = 3d/p²`;
    /// - altitude `λ_z = 4`, yaw `λ_ψ = 5` rad/s, between the slow and fast poles of the PID reference (z: 1.2
    ///   and 6.5 rad/s, yaw: 2.8 and 9.3 rad/s);
    /// - super-twisting gains from the usual `k1 = 1.5 √L`, `k2 = 1.1 L` with `L` a bound on the
    ///   derivative of the perturbation of `ṡ`: 5 m/s³ (altitude), 50 rad/s³ (yaw), 100 rad/s³ (pairs);
    /// - the feed-forward tilt limit, lift floor and attitude differentiator are the cascade's defaults.
    fn default() -> Self {
        let g = crate::params::GRAVITY;
        let p: Real = 27.0;
        Self {
            altitude_lambda: 4.0,
            altitude: SuperTwistingGains { k1: 3.4, k2: 5.5 },
            yaw_lambda: 5.0,
            yaw: SuperTwistingGains { k1: 10.6, k2: 55.0 },
            horizontal_lambda: [3.0 * p * p / g, p * p * p / g, 1.0, 3.0 * p],
            horizontal: SuperTwistingGains {
                k1: 15.0,
                k2: 110.0,
            },
            max_tilt: 35.0 * math::PI / 180.0,
            min_lift: 0.2,
            attitude_filter: TanhGains {
                r: 60.0,
                ..TanhGains::default()
            },
        }
    }
}

const LAMBDA_NAMES: [&str; 4] = [
    "horizontal.lambda1",
    "horizontal.lambda2",
    "horizontal.lambda3",
    "horizontal.lambda4",
];

impl SosmcGains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`Error`] naming the key: every `lambda`, `k1`, `k2` positive; `horizontal.lambda4` when
    /// `λ1 λ4 ≤ λ2 λ3` (the Hurwitz condition fails); `max_tilt` outside `(0, π/2)`; `min_lift` outside
    /// `(0, 1]`; the filter's gains (`attitude_filter.r`, …) positive.
    pub fn validate(&self) -> Result<()> {
        error::positive("altitude.lambda", self.altitude_lambda)?;
        error::positive("altitude.k1", self.altitude.k1)?;
        error::positive("altitude.k2", self.altitude.k2)?;
        error::positive("yaw.lambda", self.yaw_lambda)?;
        error::positive("yaw.k1", self.yaw.k1)?;
        error::positive("yaw.k2", self.yaw.k2)?;
        for (&name, &l) in LAMBDA_NAMES.iter().zip(&self.horizontal_lambda) {
            error::positive(name, l)?;
        }
        let [l1, l2, l3, l4] = self.horizontal_lambda;
        if l1 * l4 <= l2 * l3 {
            return Err(Error::Inconsistent {
                name: "horizontal.lambda4",
                rule: "lambda1 lambda4 > lambda2 lambda3 (Hurwitz)",
            });
        }
        error::positive("horizontal.k1", self.horizontal.k1)?;
        error::positive("horizontal.k2", self.horizontal.k2)?;
        // The cascade's checks of the three limits SOSMC shares with it (it has no actuator awareness).
        CascadeGains {
            max_tilt: self.max_tilt,
            min_lift: self.min_lift,
            attitude_filter: self.attitude_filter,
            ..CascadeGains::default()
        }
        .validate()
    }
}

gains::tunable! {
    SosmcGains {
        "altitude.lambda" => altitude_lambda,
        "altitude.k1" => (altitude.k1),
        "altitude.k2" => (altitude.k2),
        "yaw.lambda" => yaw_lambda,
        "yaw.k1" => (yaw.k1),
        "yaw.k2" => (yaw.k2),
        "horizontal.lambda1" => (horizontal_lambda[0]),
        "horizontal.lambda2" => (horizontal_lambda[1]),
        "horizontal.lambda3" => (horizontal_lambda[2]),
        "horizontal.lambda4" => (horizontal_lambda[3]),
        "horizontal.k1" => (horizontal.k1),
        "horizontal.k2" => (horizontal.k2),
        "max_tilt" => max_tilt,
        "min_lift" => min_lift,
        "attitude_filter." => attitude_filter: TanhGains,
    }
}

/// The state `w` of one super-twisting law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct SuperTwisting {
    w: Real,
}

impl SuperTwisting {
    /// Returns `−k1 sig^(1/2)(s) + w`, then advances `w` by `−k2 sign(s) dt` (explicit Euler) unless `frozen`.
    fn step(&mut self, g: &SuperTwistingGains, s: Real, dt: Real, frozen: bool) -> Real {
        let v = -g.k1 * math::sig(s, 0.5) + self.w;
        if !frozen {
            self.w -= g.k2 * math::sign(s) * dt;
        }
        v
    }
}

/// The SOSMC baseline (`"sosmc"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sosmc {
    gains: SosmcGains,
    model: NominalModel,
    feedforward_limits: ThrustLimits,
    min_tilt_cosine: Real,
    filter: TrackingDifferentiator,
    /// Super-twisting states of `(s_θ, s_φ, s_z, s_ψ)`.
    forward: SuperTwisting,
    lateral: SuperTwisting,
    altitude: SuperTwisting,
    yaw: SuperTwisting,
    last_t: Option<Real>,
    saturated: bool,
}

impl Sosmc {
    /// An SOSMC for a quadrotor with the `nominal` parameters.
    ///
    /// # Errors
    /// [`Error`] naming the first invalid nominal parameter ([`QuadrotorParams::validate`]) or gain
    /// ([`SosmcGains::validate`]).
    pub fn new(nominal: &QuadrotorParams, gains: &SosmcGains) -> Result<Self> {
        nominal.validate()?;
        gains.validate()?;
        let model = NominalModel::new(nominal);
        Ok(Self {
            gains: *gains,
            model,
            feedforward_limits: ThrustLimits {
                min: gains.min_lift * nominal.gravity,
                max: Real::INFINITY,
                max_tilt: gains.max_tilt,
            },
            min_tilt_cosine: math::cos(gains.max_tilt),
            filter: TrackingDifferentiator::from_validated(gains.attitude_filter),
            forward: SuperTwisting::default(),
            lateral: SuperTwisting::default(),
            altitude: SuperTwisting::default(),
            yaw: SuperTwisting::default(),
            last_t: None,
            saturated: false,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &SosmcGains {
        &self.gains
    }

    /// The super-twisting states `w` of `(s_θ, s_φ, s_z, s_ψ)`.
    pub fn twisting_states(&self) -> [Real; 4] {
        [self.forward.w, self.lateral.w, self.altitude.w, self.yaw.w]
    }
}

impl Controller for Sosmc {
    fn name(&self) -> &'static str {
        "sosmc"
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let dt = match self.last_t {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        self.last_t = Some(t);
        let g = self.gains;
        let frozen = self.saturated;
        let (eta, eta_dot) = (state.attitude, state.attitude_rate);
        let e = state.position - reference.position;
        let de = state.velocity - reference.velocity;

        // Feed-forward attitude realising the reference acceleration, and its derivatives.
        let f_ff = self
            .feedforward_limits
            .apply(&(reference.acceleration + Vec3::new(0.0, 0.0, self.model.gravity)));
        let (phi_ff, theta_ff) = geometry::roll_pitch_from_thrust(&f_ff, eta.z);
        let (angle_d, rate_d, acceleration_d) =
            self.filter.step(&Vec3::new(phi_ff, theta_ff, 0.0), dt);

        // Altitude: s_z = ė_z + λ_z e_z.
        let s_z = de.z + g.altitude_lambda * e.z;
        let st_z = self.altitude.step(&g.altitude, s_z, dt, frozen);
        let drift = self.model.position_drift(&state.velocity);
        let lift = (self.model.gravity - drift.z + reference.acceleration.z
            - g.altitude_lambda * de.z
            + st_z)
            .max(g.min_lift * self.model.gravity);
        let (sf, cf) = math::sin_cos(eta.x);
        let (st, ct) = math::sin_cos(eta.y);
        let thrust_per_mass = lift / (cf * ct).max(self.min_tilt_cosine);

        // Heading frame of the measured yaw: forward (pitch) and lateral (roll) errors.
        let (sy, cy) = math::sin_cos(eta.z);
        let heading = |v: &Vec3| (cy * v.x + sy * v.y, sy * v.x - cy * v.y);
        let (e_f, e_l) = heading(&e);
        let (de_f, de_l) = heading(&de);
        let (drift_f, drift_l) = heading(&drift);
        let (ref_f, ref_l) = heading(&reference.acceleration);
        let dde_f = thrust_per_mass * cf * st + drift_f - ref_f;
        let dde_l = thrust_per_mass * sf + drift_l - ref_l;

        // Underactuated surfaces and the angular accelerations that make them twist.
        let [l1, l2, l3, l4] = g.horizontal_lambda;
        let e_eta = eta - Vec3::new(angle_d.x, angle_d.y, reference.yaw);
        let de_eta = eta_dot - Vec3::new(rate_d.x, rate_d.y, reference.yaw_rate);
        let e_yaw = math::wrap_angle(e_eta.z);
        let s_theta = l1 * de_f + l2 * e_f + l3 * de_eta.y + l4 * e_eta.y;
        let s_phi = l1 * de_l + l2 * e_l + l3 * de_eta.x + l4 * e_eta.x;
        let st_theta = self.forward.step(&g.horizontal, s_theta, dt, frozen);
        let st_phi = self.lateral.step(&g.horizontal, s_phi, dt, frozen);
        let theta_dd = acceleration_d.y + (st_theta - l1 * dde_f - l2 * de_f - l4 * de_eta.y) / l3;
        let phi_dd = acceleration_d.x + (st_phi - l1 * dde_l - l2 * de_l - l4 * de_eta.x) / l3;

        // Yaw: s_ψ = ė_ψ + λ_ψ e_ψ.
        let s_psi = de_eta.z + g.yaw_lambda * e_yaw;
        let st_psi = self.yaw.step(&g.yaw, s_psi, dt, frozen);
        let psi_dd = reference.yaw_acceleration - g.yaw_lambda * de_eta.z + st_psi;

        let eta_dd = Vec3::new(phi_dd, theta_dd, psi_dd);
        let input = eta_dd - self.model.attitude_drift(&eta_dot);
        let thrust = self.model.mass * thrust_per_mass;
        let virtual_control = Vec3::new(
            (cf * st * cy + sf * sy) * thrust_per_mass,
            (cf * st * sy - sf * cy) * thrust_per_mass,
            cf * ct * thrust_per_mass - self.model.gravity,
        );

        let position_switching = Vec3::new(st_theta, st_phi, st_z);
        let attitude_switching = Vec3::new(st_phi, st_theta, st_psi);
        ControlOutput {
            command: Command {
                thrust,
                torque: self.model.inertia.component_mul(&input),
            },
            diagnostics: Diagnostics {
                position: LoopDiagnostics {
                    error: e,
                    s: Vec3::new(s_theta, s_phi, s_z),
                    switching: position_switching,
                    equivalent: virtual_control - position_switching,
                    output: virtual_control,
                    ..LoopDiagnostics::default()
                },
                attitude: LoopDiagnostics {
                    error: Vec3::new(e_eta.x, e_eta.y, e_yaw),
                    s: Vec3::new(s_phi, s_theta, s_psi),
                    switching: attitude_switching,
                    equivalent: input - attitude_switching,
                    output: input,
                    ..LoopDiagnostics::default()
                },
                attitude_command: Vec3::new(angle_d.x, angle_d.y, reference.yaw),
                virtual_control,
            },
        }
    }

    fn reset(&mut self) {
        self.filter.reset();
        self.forward = SuperTwisting::default();
        self.lateral = SuperTwisting::default();
        self.altitude = SuperTwisting::default();
        self.yaw = SuperTwisting::default();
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
        let mut c = Sosmc::new(&p, &SosmcGains::default()).unwrap();
        assert_holds_hover(&mut c, &p, 3, 1e-6);
        assert_eq!(c.twisting_states(), [0.0; 4]);
    }

    #[test]
    fn surfaces_twist_at_the_commanded_rate() {
        // Off hover, the commanded η̈ makes ṡ equal the reaching law for the nominal model: check s_θ by a
        // finite difference of the surface along one exact step of the nominal dynamics.
        let p = QuadrotorParams::default();
        let gains = SosmcGains::default();
        let mut c = Sosmc::new(&p, &gains).unwrap();
        let reference = Reference::hold(Vec3::zeros(), 0.0);
        let s0 = State {
            position: Vec3::new(0.05, 0.0, 0.0),
            velocity: Vec3::new(-0.02, 0.0, 0.0),
            attitude: Vec3::new(0.0, 0.01, 0.0),
            attitude_rate: Vec3::new(0.0, 0.03, 0.0),
        };
        let out = c.update(0.0, &s0, &reference);
        let s_theta = out.diagnostics.position.s.x;
        let rate = s0.attitude_rate.y;
        let theta_dd =
            (out.command.torque.y - p.angular_drag_quadratic.y * rate * rate.abs()) / p.inertia.y;
        let x_dd =
            out.diagnostics.virtual_control.x - p.translational_drag.x * s0.velocity.x / p.mass;
        let [l1, l2, l3, l4] = gains.horizontal_lambda;
        // ṡ_θ = λ1 ẍ + λ2 ẋ + λ3 θ̈ + λ4 θ̇ (the feed-forward angles are zero for a hold)
        let s_dot = l1 * x_dd + l2 * s0.velocity.x + l3 * theta_dd + l4 * s0.attitude_rate.y;
        let reaching = -gains.horizontal.k1 * math::sig(s_theta, 0.5);
        let tol: Real = if cfg!(feature = "f32") { 1e-3 } else { 1e-5 };
        assert!(
            (s_dot - reaching).abs() < tol * (1.0 + reaching.abs()),
            "{s_dot} vs {reaching}"
        );
    }
}

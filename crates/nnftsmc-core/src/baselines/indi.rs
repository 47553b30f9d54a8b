//! Differential-flatness feedforward with incremental nonlinear dynamic inversion (`"indi"`), after E. Tal,
//! S. Karaman, "Accurate tracking of aggressive quadrotor trajectories using incremental nonlinear dynamic
//! inversion and differential flatness", IEEE TCST 29(3), 2021 (the attitude loop after Smeur, Chu, de Croon,
//! JGCD 2016) — SPEC §2.8.
//!
//! ```text
//! a_c  = a_d + Kp ∘ (p_d − p) + Kv ∘ (v_d − v)                                  PD + feedforward [m/s²]
//! f_c  = f_f + (a_c − a_f)        linear increment: f_f = F{R e3 U_r / m0}, a_f = d/dt F{v}
//!        (a_c + g e3 with linear_increment off)
//! f    = limit(f_c)   vertical first, then tilt, then total (geometry::ThrustLimits)
//! R_d  = [b1d b2d b3d], b3d = f/‖f‖, yaw ψ_d;   U = m0 f · R e3                                       [N]
//! h    = (j_d − (b3d · j_d) b3d)/‖f‖,  Ω_d = R_d (−h·b2d, h·b1d, 0) + ψ̇_d e3 (world) → body Rᵀ Ω_d    (flatness)
//! α_c  = Kq' ∘ e_q + Kω ∘ (Ω_d − Ω)     e_q: roll/pitch ahead of yaw (as PX4's, yaw weight w), Kq' z / w
//! τ    = τ_f + J0 ∘ (α_c − Ω̇_f)         angular increment: τ_f = F{τ_r}, Ω̇_f = d/dt F{Ω}               [N m]
//! ```
//!
//! - **Filters** `F` are the critically damped second-order low-pass [`super::lowpass::LowPass2`]: one at
//!   `filter.angular_cutoff` on the gyro `Ω` (its derivative output is `Ω̇_f`) and on the realised torque,
//!   one at `filter.linear_cutoff` on the velocity (derivative `a_f`) and on the realised specific thrust, so
//!   that each increment compares a measurement and a command delayed alike (Smeur et al.). The
//!   increments absorb what the model does not know — drag, disturbances, mass and inertia errors, the
//!   gyroscopic torque — without an integrator.
//! - **Realised command** `(U_r, τ_r)`: the controller's own command after the nominal vehicle's allocation
//!   with priorities ([`crate::mixer::Mixer::realise`], `actuator_limits`) passed through the rotors'
//!   first-order lag ([`crate::motor_lag::MotorLag`], the cascade's model, `τ_m` nominal, `motor_lag`): the
//!   interface gives no rotor speeds. A saturated command is thus never mistaken for a disturbance (no
//!   wind-up). Both are on in the flight rule, off in `Default` (the paper's plant).
//! - **Jerk** `j_d`: [`Reference`] carries no jerk or snap; `j_d` is the derivative output of a filter at
//!   `filter.angular_cutoff` fed the reference acceleration. The angular-acceleration feedforward (from snap)
//!   is left out: the increment's `α_c` has the rate error term instead. `feedforward = 0` drops `Ω_d`'s jerk
//!   part.
//! - The first call (no history) inverts the nominal model (`τ = J0 α_c + Ω × J0 Ω`, `f_c = a_c + g e3`) and
//!   starts the filters at what it sent.
//!
//! `Default` is the flight rule's gains for Set A at 1 kHz ([`IndiGains::for_vehicle`]) with the allocation and the
//! motor-lag model off (the paper's plant).

use crate::controller::{ControlOutput, Controller, Diagnostics, LoopDiagnostics};
use crate::error::{self, Error, Result};
use crate::flight::FlightRule;
use crate::gains;
use crate::mixer::{Authority, Mixer};
use crate::motor_lag::MotorLag;
use crate::noise::SensorNoise;
use crate::params::QuadrotorParams;
use crate::plant::rigid_body::{body_rate_from_euler_rate, quaternion_from_euler};
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};
use nalgebra::{Rotation3, UnitQuaternion};

use super::geometry::{self, ThrustLimits};
use super::lowpass::LowPass2;

/// Gains of [`Indi`]. Keys for [`Tunable`](crate::Tunable): `position.{kp, kv}`, `attitude.{kp, kd, yaw_weight}`,
/// `filter.{angular_cutoff, linear_cutoff}`, `linear_increment`, `feedforward`, `max_tilt`, `thrust.{min, max}`,
/// `actuator_limits`, `motor_lag`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IndiGains {
    /// Position gain [1/s²].
    pub position_kp: Vec3,
    /// Velocity gain [1/s].
    pub position_kv: Vec3,
    /// Attitude-error gain [1/s²] (small-error gain about each body axis).
    pub attitude_kp: Vec3,
    /// Body-rate gain [1/s].
    pub attitude_kd: Vec3,
    /// Share of the yaw error asked for at once, in `(0, 1]` (roll and pitch first).
    pub yaw_weight: Real,
    /// Cut-off of the gyro and torque filters and of the jerk \[Hz\].
    pub angular_cutoff: Real,
    /// Cut-off of the velocity and specific-thrust filters \[Hz\].
    pub linear_cutoff: Real,
    /// Use the linear-acceleration increment in the outer loop.
    pub linear_increment: bool,
    /// Use the body-rate feedforward from the reference jerk.
    pub feedforward: bool,
    /// Largest tilt of the thrust vector \[rad\], in `(0, π/2)`.
    pub max_tilt: Real,
    /// Least vertical specific thrust, a multiple of `g` (`0 < thrust.min < 1`).
    pub thrust_min: Real,
    /// Largest specific thrust, a multiple of `g` (`> 1`).
    pub thrust_max: Real,
    /// Send the command through the nominal vehicle's allocation and build the increments on what it
    /// realises; off (the default, as every law's paper gains) assumes any torque.
    pub actuator_limits: bool,
    /// Take the realised command through the nominal rotors' lag `τ_m`; off: realised at once.
    pub motor_lag: bool,
}

/// The attitude bandwidth's crossover-delay product `ω_a (τ_m + 1.5 dt)`, from the tuning search
/// ([`IndiGains::for_vehicle`]).
const DELAY_PRODUCT: Real = 0.33 * 1.5625;
/// Tilt change [rad] the attitude bandwidth must be able to make with the torque authority (20°).
const AUTHORITY_TILT: Real = 0.35;
/// Share of the full collective thrust the outer loop may ask for (the rest is left for torque).
const THRUST_SHARE: Real = 0.8;
/// Largest tilt the rule allows [rad] (70°; the state's Euler angles are singular at 90°).
const TILT_CAP: Real = 70.0 * math::PI / 180.0;

impl Default for IndiGains {
    /// [`IndiGains::for_vehicle`] for Set A at 1 kHz, to four digits, with the allocation and the motor-lag
    /// model off (the paper's plant takes any torque at once; sim 1's 0.1 N m yaw disturbance is twice Set A's
    /// yaw authority).
    fn default() -> Self {
        Self {
            position_kp: Vec3::repeat(27.80),
            position_kv: Vec3::repeat(10.55),
            attitude_kp: Vec3::new(444.8, 444.8, 19.27),
            attitude_kd: Vec3::new(42.18, 42.18, 8.779),
            yaw_weight: 0.4,
            angular_cutoff: 30.0,
            linear_cutoff: 3.357,
            linear_increment: true,
            feedforward: true,
            max_tilt: 1.141,
            thrust_min: 0.2,
            thrust_max: 2.4,
            actuator_limits: false,
            motor_lag: false,
        }
    }
}

impl IndiGains {
    /// Gains for the vehicle `params` flown at `rate_hz`:
    ///
    /// - **attitude bandwidth** `ω_a = min(c/(τ_m + 1.5 dt), √(α_max / 0.35 rad))`: INDI leaves the rotors'
    ///   lag `τ_m` and the loop's delay (one step and the hold, `1.5 dt`) between the commanded and the
    ///   realised angular acceleration, so the delay sets the bandwidth; and no faster than the torque
    ///   authority `α_max = τ_max / J` (roll/pitch, [`Authority`]) swings a 20° tilt change. PD `Kq = ω²`,
    ///   `Kω = 2ω` (critically damped). Yaw: `ω_ψ = min(ω_a, √(α_ψ / 0.35))`; yaw weight 0.4 (PX4's).
    ///   `c = 0.516`: the phase-margin estimate `c = 0.33` (crossover ≈ 2.2 ω with 77° of lead, ≈ 35° left
    ///   after `2.2 ω (τ_m + 1.5 dt)`), then raised on the ×1.25 grid of the seed's baselines' tuning rule
    ///   (`crate::baselines`: until the torque chattering doubles; one grid step below the last improving
    ///   point) on sim 1 with its yaw torque at half the yaw authority, Set A on the rigid body at 100 and
    ///   500 Hz: ×1.25 → ×2.44 improve the RMSE (105 → 89 mm at 100 Hz), ×2.44 doubles the chattering,
    ///   ×3.05 (500 Hz) and ×3.8 (100 Hz) diverge; ×1.5625 adopted;
    /// - **position bandwidth** `ω_p = ω_a / 4` (`Kp = ω_p²`, `Kv = 2 ω_p`);
    /// - **filters**: angular cut-off `min(30 Hz, rate/4)`, linear at the attitude bandwidth `ω_a / 2π`
    ///   (the thrust direction follows no faster, and velocity noise is differentiated through it);
    /// - **limits**: specific thrust up to 80 % of the full collective thrust over `m0` (the rest left for
    ///   torque), vertical at least 0.2 g, tilt up to where that thrust still holds the weight,
    ///   `acos(m0 g / (0.8 T_full))`, at most 70°; the allocation and the motor-lag model on.
    ///
    /// # Errors
    /// [`Error`] naming `rate` (not positive and finite), a parameter of [`QuadrotorParams::validate`], or
    /// `rotor_speed_max` / `rotor_speed_min` when the rotors give no authority at hover or cannot hold the
    /// weight within 80 % of their thrust.
    pub fn for_vehicle(params: &QuadrotorParams, rate_hz: Real) -> Result<Self> {
        error::positive("rate", rate_hz)?;
        let authority = Authority::new(params)?;
        let alpha = authority.torque.component_div(&params.inertia);
        let delay = params.motor_time_constant + 1.5 / rate_hz;
        let w = (DELAY_PRODUCT / delay).min(math::sqrt(alpha.x.min(alpha.y) / AUTHORITY_TILT));
        let w_yaw = w.min(math::sqrt(alpha.z / AUTHORITY_TILT));
        let wp = w / 4.0;
        let thrust_max = THRUST_SHARE * authority.thrust_max / params.hover_thrust();
        if thrust_max <= 1.0 {
            return Err(Error::OutOfRange {
                name: "rotor_speed_max",
                value: params.rotor_speed_max,
                rule: "the rotors must lift the weight within 80 % of their thrust: 0.8 * 4 b rotor_speed_max^2 > m g",
            });
        }
        let gains = Self {
            position_kp: Vec3::repeat(wp * wp),
            position_kv: Vec3::repeat(2.0 * wp),
            attitude_kp: Vec3::new(w * w, w * w, w_yaw * w_yaw),
            attitude_kd: Vec3::new(2.0 * w, 2.0 * w, 2.0 * w_yaw),
            yaw_weight: 0.4,
            angular_cutoff: (0.25 * rate_hz).min(30.0),
            linear_cutoff: w / (2.0 * math::PI),
            linear_increment: true,
            feedforward: true,
            max_tilt: math::acos(1.0 / thrust_max).min(TILT_CAP),
            thrust_min: 0.2,
            thrust_max,
            actuator_limits: true,
            motor_lag: true,
        };
        gains.validate()?;
        Ok(gains)
    }

    /// Checks every gain once.
    ///
    /// # Errors
    /// [`Error`] naming the key: gains and cut-offs positive, `0 < attitude.yaw_weight ≤ 1`,
    /// `0 < max_tilt < π/2`, `0 < thrust.min < 1 < thrust.max`.
    pub fn validate(&self) -> Result<()> {
        error::positive3("position.kp", &self.position_kp)?;
        error::positive3("position.kv", &self.position_kv)?;
        error::positive3("attitude.kp", &self.attitude_kp)?;
        error::positive3("attitude.kd", &self.attitude_kd)?;
        geometry::validate_yaw_weight(self.yaw_weight)?;
        error::positive("filter.angular_cutoff", self.angular_cutoff)?;
        error::positive("filter.linear_cutoff", self.linear_cutoff)?;
        geometry::validate_flight_limits(self.max_tilt, self.thrust_min, self.thrust_max)
    }
}

gains::tunable! {
    IndiGains {
        "position.kp" => position_kp,
        "position.kv" => position_kv,
        "attitude.kp" => attitude_kp,
        "attitude.kd" => attitude_kd,
        "attitude.yaw_weight" => yaw_weight,
        "filter.angular_cutoff" => angular_cutoff,
        "filter.linear_cutoff" => linear_cutoff,
        "linear_increment" => linear_increment,
        "feedforward" => feedforward,
        "max_tilt" => max_tilt,
        "thrust.min" => thrust_min,
        "thrust.max" => thrust_max,
        "actuator_limits" => actuator_limits,
        "motor_lag" => motor_lag,
    }
}

impl FlightRule for IndiGains {
    /// INDI's rule designs without the expected sensing: `sensing` is checked, then the law's own rule (the
    /// inherent [`IndiGains::for_vehicle`]).
    ///
    /// # Errors
    /// A noise parameter of [`SensorNoise::validate`], or as [`IndiGains::for_vehicle`].
    fn for_vehicle_sensing(
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        sensing.validate()?;
        IndiGains::for_vehicle(params, rate_hz)
    }
}

/// The INDI baseline (`"indi"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indi {
    gains: IndiGains,
    mass: Real,
    inertia: Vec3,
    gravity: Real,
    limits: ThrustLimits,
    /// `attitude.kp` with the yaw gain divided by the yaw weight.
    attitude_kp: Vec3,
    mixer: Mixer,
    rotors: MotorLag,
    gyro: LowPass2,
    torque: LowPass2,
    velocity: LowPass2,
    specific_thrust: LowPass2,
    jerk: LowPass2,
    last_t: Option<Real>,
}

impl Indi {
    /// INDI for a vehicle with the `nominal` parameters.
    ///
    /// # Errors
    /// [`Error`] naming the first invalid nominal parameter, the rotors (`rotor_speed_max`,
    /// `rotor_speed_min`) when they give no authority at hover, or a gain ([`IndiGains::validate`]).
    pub fn new(nominal: &QuadrotorParams, gains: &IndiGains) -> Result<Self> {
        nominal.validate()?;
        gains.validate()?;
        let mixer = Mixer::from_validated(nominal);
        mixer.authority(nominal.hover_thrust())?;
        let mut attitude_kp = gains.attitude_kp;
        attitude_kp.z /= gains.yaw_weight;
        let angular = || LowPass2::from_validated(gains.angular_cutoff);
        let linear = || LowPass2::from_validated(gains.linear_cutoff);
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
            attitude_kp,
            mixer,
            rotors: MotorLag::new(gains.motor_lag.then_some(nominal.motor_time_constant)),
            gyro: angular(),
            torque: angular(),
            velocity: linear(),
            specific_thrust: linear(),
            jerk: angular(),
            last_t: None,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &IndiGains {
        &self.gains
    }

    /// `R e3 U / m0`: the specific thrust of `thrust` [N] along the body z axis `b3`.
    fn specific(&self, b3: &Vec3, thrust: Real) -> Vec3 {
        b3 * (thrust / self.mass)
    }
}

impl Controller for Indi {
    fn name(&self) -> &'static str {
        "indi"
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let dt = match self.last_t {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        let first = self.last_t.is_none();
        self.last_t = Some(t);
        let g = self.gains;
        let e3 = Vec3::z();

        let r = geometry::rotation(&state.attitude);
        let b3 = r.column(2).into_owned();
        let omega = body_rate_from_euler_rate(&state.attitude, &state.attitude_rate);
        // What the rotors delivered over the step just ended, and the measurements, through the filters.
        let delivered = if dt > 0.0 {
            self.rotors.delivered(dt)
        } else {
            self.rotors.state()
        };
        let (_, omega_dot) = self.gyro.step(&omega, dt);
        let (torque_f, _) = self.torque.step(&delivered.torque, dt);
        let (_, acceleration_f) = self.velocity.step(&state.velocity, dt);
        let (thrust_f, _) = self
            .specific_thrust
            .step(&self.specific(&b3, delivered.thrust), dt);
        let (_, jerk) = self.jerk.step(&reference.acceleration, dt);

        // Outer loop: PD with feedforward, and the linear-acceleration increment.
        let a_c = reference.acceleration
            + g.position_kp
                .component_mul(&(reference.position - state.position))
            + g.position_kv
                .component_mul(&(reference.velocity - state.velocity));
        let f_c = if g.linear_increment && !first {
            thrust_f + (a_c - acceleration_f)
        } else {
            a_c + e3 * self.gravity
        };
        let f = self.limits.apply(&f_c);
        let f_norm = math::norm3(&f);
        let b3d = f / f_norm;
        let rd = geometry::attitude_from_body_z(&b3d, reference.yaw);
        let thrust = (self.mass * f.dot(&b3)).max(0.0);

        // Differential flatness: body rates from the jerk (and the yaw rate), in the body frame.
        let tilt_rate = if g.feedforward {
            let h = (jerk - b3d * b3d.dot(&jerk)) / f_norm;
            rd * Vec3::new(-h.dot(&rd.column(1)), h.dot(&rd.column(0)), 0.0)
        } else {
            Vec3::zeros()
        };
        let omega_ref = r.transpose() * (tilt_rate + e3 * reference.yaw_rate);

        // Attitude: roll/pitch ahead of yaw, then the angular-acceleration increment.
        let q = quaternion_from_euler(&state.attitude);
        let qd = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rd));
        let eq = geometry::prioritised_attitude_error(&q, &qd, g.yaw_weight);
        let alpha_c =
            self.attitude_kp.component_mul(&eq) + g.attitude_kd.component_mul(&(omega_ref - omega));
        let torque = if first {
            self.inertia.component_mul(&alpha_c) + omega.cross(&self.inertia.component_mul(&omega))
        } else {
            torque_f + self.inertia.component_mul(&(alpha_c - omega_dot))
        };
        let wanted = Command { thrust, torque };
        let command = if g.actuator_limits {
            self.mixer.realise(&wanted).0
        } else {
            wanted
        };
        self.rotors.send(command, first);
        if first {
            // The rotors are taken to be delivering the first command already (as the lag model does).
            self.torque.reset_to(&command.torque);
            self.specific_thrust
                .reset_to(&self.specific(&b3, command.thrust));
        }

        let gravity = e3 * self.gravity;
        ControlOutput {
            command,
            diagnostics: Diagnostics {
                position: LoopDiagnostics {
                    error: state.position - reference.position,
                    equivalent: a_c,
                    observer_estimate: acceleration_f - (thrust_f - gravity),
                    output: f - gravity,
                    ..LoopDiagnostics::default()
                },
                attitude: LoopDiagnostics {
                    error: -eq,
                    equivalent: alpha_c,
                    observer_estimate: omega_dot - torque_f.component_div(&self.inertia),
                    output: command.torque.component_div(&self.inertia),
                    ..LoopDiagnostics::default()
                },
                attitude_command: geometry::euler(&rd),
                virtual_control: f - gravity,
            },
        }
    }

    fn reset(&mut self) {
        self.rotors.reset();
        self.gyro.reset();
        self.torque.reset();
        self.velocity.reset();
        self.specific_thrust.reset();
        self.jerk.reset();
        self.last_t = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gains::Tunable;

    #[test]
    fn the_default_is_the_rule_for_set_a_at_1_khz() {
        let rule = IndiGains::for_vehicle(&QuadrotorParams::default(), 1000.0).unwrap();
        let d = IndiGains::default();
        let close = |a: Real, b: Real| (a / b - 1.0).abs() < 1e-3;
        assert!(close(d.position_kp.x, rule.position_kp.x), "{rule:?}");
        assert!(close(d.position_kv.x, rule.position_kv.x), "{rule:?}");
        assert!(
            close(d.attitude_kp.x, rule.attitude_kp.x)
                && close(d.attitude_kp.z, rule.attitude_kp.z),
            "{rule:?}"
        );
        assert!(
            close(d.attitude_kd.x, rule.attitude_kd.x)
                && close(d.attitude_kd.z, rule.attitude_kd.z),
            "{rule:?}"
        );
        assert!(
            close(d.linear_cutoff, rule.linear_cutoff) && close(d.max_tilt, rule.max_tilt),
            "{rule:?}"
        );
        assert!(close(d.thrust_max, rule.thrust_max));
    }

    #[test]
    fn the_increment_cancels_an_unknown_constant_torque() {
        // A body on a pivot (attitude only) with a constant roll disturbance the model does not know: the
        // increment learns it through the filtered gyro derivative and the realised torque. (The linear
        // increment is off: on a pivot no tilt accelerates the body, which it would take as the right tilt.)
        let p = QuadrotorParams::default();
        let gains = IndiGains {
            linear_increment: false,
            actuator_limits: true,
            motor_lag: true,
            ..IndiGains::default()
        };
        let mut c = Indi::new(&p, &gains).unwrap();
        let hold = Reference::hold(Vec3::zeros(), 0.0);
        let disturbance = 0.05; // N m about x
        let dt = 1e-3;
        let (mut rate, mut angle) = (0.0, 0.0);
        let mut lag = MotorLag::new(Some(p.motor_time_constant));
        for k in 0..4000 {
            let s = State {
                attitude: Vec3::new(angle, 0.0, 0.0),
                attitude_rate: Vec3::new(rate, 0.0, 0.0),
                ..State::default()
            };
            let out = c.update(k as Real * dt, &s, &hold);
            lag.send(out.command, k == 0);
            let realised = lag.delivered(dt);
            let alpha = (realised.torque.x + disturbance) / p.inertia.x;
            rate += alpha * dt;
            angle += rate * dt;
        }
        // (f32: 4000 steps of the test's own Euler integration leave round-off of 2e-4 rad)
        let tol: Real = if cfg!(feature = "f32") { 1e-3 } else { 1e-4 };
        assert!(angle.abs() < tol, "{angle}");
        // the torque sent cancels the disturbance
        let out = c.update(
            4.0,
            &State {
                attitude: Vec3::new(angle, 0.0, 0.0),
                attitude_rate: Vec3::new(rate, 0.0, 0.0),
                ..State::default()
            },
            &hold,
        );
        assert!(
            (out.command.torque.x + disturbance).abs() < 2e-3,
            "{:?}",
            out.command.torque
        );
    }

    #[test]
    fn bad_gains_are_named() {
        let p = QuadrotorParams::default();
        for (key, v) in [
            ("position.kp", 0.0),
            ("attitude.kd", -1.0),
            ("attitude.yaw_weight", 1.5),
            ("filter.linear_cutoff", 0.0),
            ("thrust.max", 0.9),
            ("max_tilt", 1.6),
        ] {
            let mut g = IndiGains::default();
            g.set(key, &[v]).unwrap();
            assert_eq!(Indi::new(&p, &g).unwrap_err().parameter(), key);
        }
        let mut g = IndiGains::default();
        assert_eq!(
            g.set("filter.angular_cutoff", &[Real::NAN])
                .unwrap_err()
                .parameter(),
            "filter.angular_cutoff"
        );
        assert_eq!(
            g.set("nope", &[1.0]).unwrap_err(),
            Error::Unknown { name: "gain" }
        );
        assert_eq!(
            IndiGains::for_vehicle(&p, -1.0).unwrap_err().parameter(),
            "rate"
        );
        let mut weak = p;
        weak.rotor_speed_max = 1.1 * p.hover_rotor_speed();
        assert_eq!(
            IndiGains::for_vehicle(&weak, 100.0)
                .unwrap_err()
                .parameter(),
            "rotor_speed_max"
        );
        let mut out = [0.0; 3];
        for k in g.keys() {
            assert!(g.get(k, &mut out).is_some(), "{k}");
        }
    }
}

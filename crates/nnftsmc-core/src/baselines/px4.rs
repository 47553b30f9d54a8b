//! PX4's multicopter cascade (`"px4"`), as `mc_pos_control` (`PositionControl`, `ControlMath`),
//! `mc_att_control` (`AttitudeControl`) and `mc_rate_control` (`RateControl`) fly it, in one controller at
//! one rate (SPEC §2.8). Read against PX4-Autopilot's sources; z is up here (PX4: NED), so signs of z flip.
//!
//! ```text
//! v_sp  = v_d + Kp ∘ (p_d − p)   xy: ControlMath::constrainXY (the P part first, then the feedforward) to
//!                                 velocity.limit[0]; z: to [−limit[2], limit[1]]                      [m/s]
//! a_sp  = a_d + Kv ∘ (v_sp − v) + I_v − Kd ∘ v̇_f                                                      [m/s²]
//! b3    = limitTilt((a_sp,x, a_sp,y, g)/‖·‖, max_tilt)           (horizontal and vertical decoupled)
//! T_z   = (a_sp,z + g) h/g,   T = b3 max(T_z / b3,z, thrust.min)  normalised thrust, h the hover thrust
//! vertical first: T_z ≤ √(T_max² − min(‖T_xy‖, margin)²), then ‖T_xy‖ ≤ √(T_max² − T_z²)
//! I_v  += Ki ∘ e_v dt,  e_v,z = 0 while T_z sits on a limit and e_v,z pushes into it;
//!         e_v,xy −= (2/Kv,x)(a_sp,xy − a_produced,xy) while the produced is smaller (Rundqwist 1990);
//!         |I_v,z| ≤ g
//! R_d   = bodyzToAttitude(T/‖T‖, ψ_d),   U = ‖T‖ T_full                                               [N]
//! ω_sp  = Kq' ∘ e_q + ψ̇_d Rᵀe3, each clamped to attitude.rate_limit;   e_q: roll/pitch ahead of yaw
//!         (geometry::prioritised_attitude_error, yaw weight w), Kq' = (Kq,x, Kq,y, Kq,z / w)        [rad/s]
//! u     = Kr ∘ (ω_sp − ω) + I_r − Kd,r ∘ ω̇_f + Kff ∘ ω_sp,   τ = u ∘ τ_full                           [N m]
//! I_r  += i ∘ Ki,r ∘ e_ω dt, i = max(0, 1 − (e_ω / 400°/s)²); e_ω,i ≤ 0 while the allocation saturated
//!         axis i positively (≥ 0 negatively); |I_r| ≤ rate.integral_limit
//! ```
//!
//! - **Units as PX4's**: thrust normalised by the vehicle's full collective thrust `T_full = 4 b ω_max²`
//!   (`thrust.min`, `thrust.max`, `thrust.xy_margin` are `MPC_THR_MIN`, `MPC_THR_MAX`, `MPC_THR_XY_MARG`;
//!   the hover thrust `h = m0 g / T_full` is the nominal one, where PX4 estimates it); the rate loop's
//!   output is a normalised torque, `u = 1` being the vehicle's torque authority about that axis at hover
//!   (`τ_full` = [`crate::mixer::Authority::torque`]: PX4 maps it through the allocator's effectiveness);
//!   every other gain is in PX4's physical units (`MPC_XY_VEL_P_ACC` [1/s], …).
//! - **Saturation** (`actuator_limits`, on in the flight rule): the command goes through the nominal
//!   vehicle's allocation with priorities
//!   ([`crate::mixer::Mixer::realise`]) and the rate integral is frozen per axis and direction from what it
//!   could not realise, as `mc_rate_control` does with the allocator's saturation flags (here this step's
//!   allocation, PX4 the last one's). The plant's own saturation report is not used (PX4 has none).
//! - **Derivatives**: `v̇_f` and `ω̇_f` are the derivative outputs of the critically damped filter
//!   [`super::lowpass::LowPass2`] at `velocity.derivative_cutoff` (`MPC_VELD_LP`) and `rate.derivative_cutoff`
//!   (`IMU_DGYRO_CUTOFF`) — PX4 differentiates and filters in its estimator and sensor modules.
//! - Body rates `ω = W(η) η̇` and the attitude quaternion from the measured ZYX angles.
//!
//! `Default` is PX4's parameter defaults (v1.14, quadrotor) without the allocation (the paper's plant);
//! [`Px4Gains::for_vehicle`] scales them to a vehicle and a loop rate and turns the allocation on (its docs).

use crate::controller::{ControlOutput, Controller, Diagnostics, LoopDiagnostics};
use crate::error::{self, Error, Result};
use crate::flight::FlightRule;
use crate::gains;
use crate::mixer::{Authority, Mixer};
use crate::noise::SensorNoise;
use crate::params::QuadrotorParams;
use crate::plant::rigid_body::{body_rate_from_euler_rate, quaternion_from_euler};
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};
use nalgebra::{Rotation3, UnitQuaternion, Vector2};

use super::geometry;
use super::lowpass::LowPass2;

/// Gains of [`Px4`]. Keys for [`Tunable`](crate::Tunable): `position.kp`, `velocity.{kp, ki, kd, derivative_cutoff,
/// limit}`, `max_tilt`, `thrust.{min, max, xy_margin}`, `attitude.{kp, yaw_weight, rate_limit}`, `rate.{kp, ki, kd, ff,
/// integral_limit, derivative_cutoff}`, `actuator_limits`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Px4Gains {
    /// `MPC_XY_P, MPC_XY_P, MPC_Z_P` [1/s].
    pub position_kp: Vec3,
    /// `MPC_XY_VEL_P_ACC`, `MPC_Z_VEL_P_ACC` [1/s].
    pub velocity_kp: Vec3,
    /// `MPC_XY_VEL_I_ACC`, `MPC_Z_VEL_I_ACC` [1/s²].
    pub velocity_ki: Vec3,
    /// `MPC_XY_VEL_D_ACC`, `MPC_Z_VEL_D_ACC` [–].
    pub velocity_kd: Vec3,
    /// `MPC_VELD_LP` \[Hz\].
    pub velocity_derivative_cutoff: Real,
    /// `(MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN)` [m/s].
    pub velocity_limit: Vec3,
    /// `MPC_TILTMAX_AIR` \[rad\], in `(0, π/2)`.
    pub max_tilt: Real,
    /// `MPC_THR_MIN`, of the full collective thrust, in `(0, 1)`.
    pub thrust_min: Real,
    /// `MPC_THR_MAX`, of the full collective thrust, in `(thrust.min, 1]`.
    pub thrust_max: Real,
    /// `MPC_THR_XY_MARG`, of the full collective thrust, in `[0, 1)`.
    pub thrust_xy_margin: Real,
    /// `MC_ROLL_P, MC_PITCH_P, MC_YAW_P` [1/s].
    pub attitude_kp: Vec3,
    /// `MC_YAW_WEIGHT`, in `(0, 1]`.
    pub yaw_weight: Real,
    /// `MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX` [rad/s].
    pub rate_limit: Vec3,
    /// `MC_*RATE_P` [normalised torque per rad/s].
    pub rate_kp: Vec3,
    /// `MC_*RATE_I` [normalised torque per rad].
    pub rate_ki: Vec3,
    /// `MC_*RATE_D` [normalised torque per rad/s²].
    pub rate_kd: Vec3,
    /// `MC_*RATE_FF` [normalised torque per rad/s].
    pub rate_ff: Vec3,
    /// `MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM` [normalised torque].
    pub rate_integral_limit: Vec3,
    /// `IMU_DGYRO_CUTOFF` \[Hz\].
    pub rate_derivative_cutoff: Real,
    /// Send the command through the nominal vehicle's allocation (PX4's control allocator) and freeze the
    /// rate integral on its saturation; off (the default, as every law's paper gains) assumes any torque.
    pub actuator_limits: bool,
}

impl Default for Px4Gains {
    /// PX4 v1.14's defaults for a quadrotor (`mc_pos_control_params.c`, `mc_att_control_params.c`,
    /// `mc_rate_control_params.c`, `imu_gyro_parameters.c`), without the allocation (`actuator_limits` off:
    /// the paper's plant takes any torque, and sim 1's 0.1 N m yaw disturbance is twice Set A's yaw
    /// authority, which no allocated command can reject).
    fn default() -> Self {
        let deg = math::PI / 180.0;
        Self {
            position_kp: Vec3::new(0.95, 0.95, 1.0),
            velocity_kp: Vec3::new(1.8, 1.8, 4.0),
            velocity_ki: Vec3::new(0.4, 0.4, 2.0),
            velocity_kd: Vec3::new(0.2, 0.2, 0.0),
            velocity_derivative_cutoff: 5.0,
            velocity_limit: Vec3::new(12.0, 3.0, 1.5),
            max_tilt: 45.0 * deg,
            thrust_min: 0.12,
            thrust_max: 1.0,
            thrust_xy_margin: 0.3,
            attitude_kp: Vec3::new(6.5, 6.5, 2.8),
            yaw_weight: 0.4,
            rate_limit: Vec3::new(220.0 * deg, 220.0 * deg, 200.0 * deg),
            rate_kp: Vec3::new(0.15, 0.15, 0.2),
            rate_ki: Vec3::new(0.2, 0.2, 0.1),
            rate_kd: Vec3::new(0.003, 0.003, 0.0),
            rate_ff: Vec3::zeros(),
            rate_integral_limit: Vec3::repeat(0.3),
            rate_derivative_cutoff: 30.0,
            actuator_limits: false,
        }
    }
}

/// PX4's separation of its attitude and velocity loops, `MC_ROLL_P / MPC_XY_VEL_P_ACC` = 6.5 / 1.8, also
/// kept between the rate loop's crossover and the attitude P ([`Px4Gains::for_vehicle`]).
const SEPARATION: Real = 6.5 / 1.8;
/// The outer loops' factor from the tuning search ([`Px4Gains::for_vehicle`]).
const OUTER_TUNING: Real = 1.25;

impl Px4Gains {
    /// PX4's defaults scaled to the vehicle `params` flown at `rate_hz` (SPEC §2.7, §2.8):
    ///
    /// - the **rate loop's crossover** (`Kr τ_full / J` for roll and pitch, the P gain in rad/s² per rad/s)
    ///   is set to `ω_r = min(rate/4, 0.5/τ_m)`: `ω_r dt ≤ 0.25` and `ω_r τ_m ≤ 0.5` keep ≈ 40° of phase
    ///   margin against the one-step delay and the motor lag. All rate gains (P, I, D, FF, roll, pitch and
    ///   yaw alike) are scaled by the one factor `ω_r / (MC_ROLLRATE_P τ_full / J)`, which keeps PX4's
    ///   `I/P`, `D/P` and yaw-to-roll ratios in normalised units;
    /// - the **outer loops** are time-scaled by `s = ω_r / (SEPARATION · MC_ROLL_P)`: every gain in `1/sⁿ`
    ///   (attitude P, position P, velocity P, I) is multiplied by `sⁿ`, the dimensionless velocity D and the
    ///   limits are kept, so that PX4's own ratios between its loops (`MC_ROLL_P : MPC_XY_VEL_P_ACC :
    ///   MPC_XY_P` and `I/P`) hold; then all of them by 1.25 from the tuning search: the seed's baselines'
    ///   rule (`crate::baselines`: raised on a ×1.25 grid until the torque chattering doubles, one grid step
    ///   below the last improving point) on sim 1 with its yaw torque at half the yaw authority, Set A on the
    ///   rigid body at 100 and 500 Hz (×1 → ×1.95: steady RMS 0.47 → 0.02 mm, RMSE 131 → 96 mm, chattering
    ///   doubled at ×1.95; ×3.8 limit-cycles, ×4.8 leaves the trajectory). On Set A (`τ_m` = 20 ms) `ω_r` =
    ///   25 rad/s at every rate from 100 Hz and `s` = 1.33: PX4's outer defaults × 1.33;
    /// - the **tilt limit** is `MPC_TILTMAX_AIR` = 45° or less where the thrust cannot hold the weight
    ///   there: `acos(h / thrust.max)`, `h` the hover thrust; `MPC_THR_MIN` = 0.12 or half the hover
    ///   thrust where that is less (a vehicle with a thrust-to-weight ratio above 4: RotorPy's Hummingbird);
    /// - the **allocation** on (`actuator_limits`).
    ///
    /// # Errors
    /// [`Error`] naming `rate` (not positive and finite), a parameter of [`QuadrotorParams::validate`], or
    /// `rotor_speed_max` / `rotor_speed_min` when the rotors give no authority at hover.
    pub fn for_vehicle(params: &QuadrotorParams, rate_hz: Real) -> Result<Self> {
        error::positive("rate", rate_hz)?;
        let authority = Authority::new(params)?;
        let d = Self::default();
        let full = authority.torque.component_div(&params.inertia);
        let crossover = (0.25 * rate_hz).min(0.5 / params.motor_time_constant);
        let rate_scale = crossover / (d.rate_kp.x * full.x.min(full.y));
        let s = OUTER_TUNING * crossover / (SEPARATION * d.attitude_kp.x);
        let hover = params.hover_thrust() / authority.thrust_max;
        let gains = Self {
            position_kp: d.position_kp * s,
            velocity_kp: d.velocity_kp * s,
            velocity_ki: d.velocity_ki * (s * s),
            attitude_kp: d.attitude_kp * s,
            rate_kp: d.rate_kp * rate_scale,
            rate_ki: d.rate_ki * rate_scale,
            rate_kd: d.rate_kd * rate_scale,
            rate_ff: d.rate_ff * rate_scale,
            max_tilt: d.max_tilt.min(math::acos(hover / d.thrust_max)),
            thrust_min: d.thrust_min.min(0.5 * hover),
            actuator_limits: true,
            ..d
        };
        gains.validate()?;
        Ok(gains)
    }

    /// Checks every gain once.
    ///
    /// # Errors
    /// [`Error`] naming the key: P gains, cut-offs, velocity and rate limits positive; I, D, FF gains and
    /// the integral limits non-negative; `0 < max_tilt < π/2`; `0 < thrust.min < thrust.max ≤ 1`;
    /// `0 ≤ thrust.xy_margin < 1`; `0 < attitude.yaw_weight ≤ 1`.
    pub fn validate(&self) -> Result<()> {
        error::positive3("position.kp", &self.position_kp)?;
        error::positive3("velocity.kp", &self.velocity_kp)?;
        error::non_negative3("velocity.ki", &self.velocity_ki)?;
        error::non_negative3("velocity.kd", &self.velocity_kd)?;
        error::positive(
            "velocity.derivative_cutoff",
            self.velocity_derivative_cutoff,
        )?;
        error::positive3("velocity.limit", &self.velocity_limit)?;
        error::positive("max_tilt", self.max_tilt)?;
        if self.max_tilt >= math::PI / 2.0 {
            return Err(Error::OutOfRange {
                name: "max_tilt",
                value: self.max_tilt,
                rule: "0 < max_tilt < pi/2",
            });
        }
        error::positive("thrust.min", self.thrust_min)?;
        error::finite("thrust.max", self.thrust_max)?;
        if !(self.thrust_max > self.thrust_min && self.thrust_max <= 1.0) {
            return Err(Error::OutOfRange {
                name: "thrust.max",
                value: self.thrust_max,
                rule: "thrust.min < thrust.max <= 1 (of the full collective thrust)",
            });
        }
        error::finite("thrust.xy_margin", self.thrust_xy_margin)?;
        if !(0.0..1.0).contains(&self.thrust_xy_margin) {
            return Err(Error::OutOfRange {
                name: "thrust.xy_margin",
                value: self.thrust_xy_margin,
                rule: "0 <= thrust.xy_margin < 1",
            });
        }
        error::positive3("attitude.kp", &self.attitude_kp)?;
        geometry::validate_yaw_weight(self.yaw_weight)?;
        error::positive3("attitude.rate_limit", &self.rate_limit)?;
        error::positive3("rate.kp", &self.rate_kp)?;
        error::non_negative3("rate.ki", &self.rate_ki)?;
        error::non_negative3("rate.kd", &self.rate_kd)?;
        error::non_negative3("rate.ff", &self.rate_ff)?;
        error::non_negative3("rate.integral_limit", &self.rate_integral_limit)?;
        error::positive("rate.derivative_cutoff", self.rate_derivative_cutoff)?;
        Ok(())
    }
}

gains::tunable! {
    Px4Gains {
        "position.kp" => position_kp,
        "velocity.kp" => velocity_kp,
        "velocity.ki" => velocity_ki,
        "velocity.kd" => velocity_kd,
        "velocity.derivative_cutoff" => velocity_derivative_cutoff,
        "velocity.limit" => velocity_limit,
        "max_tilt" => max_tilt,
        "thrust.min" => thrust_min,
        "thrust.max" => thrust_max,
        "thrust.xy_margin" => thrust_xy_margin,
        "attitude.kp" => attitude_kp,
        "attitude.yaw_weight" => yaw_weight,
        "attitude.rate_limit" => rate_limit,
        "rate.kp" => rate_kp,
        "rate.ki" => rate_ki,
        "rate.kd" => rate_kd,
        "rate.ff" => rate_ff,
        "rate.integral_limit" => rate_integral_limit,
        "rate.derivative_cutoff" => rate_derivative_cutoff,
        "actuator_limits" => actuator_limits,
    }
}

impl FlightRule for Px4Gains {
    /// PX4's rule designs without the expected sensing: `sensing` is checked, then the law's own rule (the
    /// inherent [`Px4Gains::for_vehicle`]).
    ///
    /// # Errors
    /// A noise parameter of [`SensorNoise::validate`], or as [`Px4Gains::for_vehicle`].
    fn for_vehicle_sensing(
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        sensing.validate()?;
        Px4Gains::for_vehicle(params, rate_hz)
    }
}

/// PX4's `ControlMath::constrainXY`: `v0 + v1` if within `max`, else `v0` first (scaled to `max` if it is
/// already longer) and as much of `v1` as fits.
fn constrain_xy(v0: &Vector2<Real>, v1: &Vector2<Real>, max: Real) -> Vector2<Real> {
    let sum = v0 + v1;
    let (n0, n1) = (math::sqrt(v0.dot(v0)), math::sqrt(v1.dot(v1)));
    if math::sqrt(sum.dot(&sum)) <= max {
        sum
    } else if n0 >= max {
        v0 * (max / n0)
    } else if n1 < 1e-3 {
        // PX4: v0 scaled to max; v0 is shorter than max here and not zero unless v1 is also zero
        if n0 < 1e-3 {
            sum
        } else {
            v0 * (max / n0)
        }
    } else if n0 < 1e-3 {
        v1 * (max / n1)
    } else {
        // |v0 + s u1| = max with u1 = v1/|v1|
        let u1 = v1 / n1;
        let m = u1.dot(v0);
        let c = v0.dot(v0) - max * max;
        v0 + u1 * (-m + math::sqrt(m * m - c))
    }
}

/// PX4's `ControlMath::limitTilt` about the world z axis: `b` (unit) tilted at most `max_tilt` from it.
fn limit_tilt(b: &Vec3, max_tilt: Real) -> Vec3 {
    let dot = b.z.clamp(-1.0, 1.0);
    let angle = math::acos(dot).min(max_tilt);
    let mut rejection = Vec3::new(b.x, b.y, 0.0);
    if rejection.norm_squared() < Real::EPSILON {
        rejection.x = 1.0;
    }
    Vec3::z() * math::cos(angle) + rejection.normalize() * math::sin(angle)
}

/// The PX4 cascade baseline (`"px4"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Px4 {
    gains: Px4Gains,
    gravity: Real,
    /// Hover thrust over the full collective thrust.
    hover: Real,
    /// `T_full` [N].
    thrust_full: Real,
    /// `τ_full` [N m].
    torque_full: Vec3,
    inertia: Vec3,
    /// `attitude.kp` with the yaw gain divided by the yaw weight.
    attitude_kp: Vec3,
    mixer: Mixer,
    velocity_integral: Vec3,
    velocity_filter: LowPass2,
    rate_integral: Vec3,
    gyro_filter: LowPass2,
    last_t: Option<Real>,
}

impl Px4 {
    /// PX4's cascade for a vehicle with the `nominal` parameters.
    ///
    /// # Errors
    /// [`Error`] naming the first invalid nominal parameter, the rotors without authority at hover
    /// (`rotor_speed_max`, `rotor_speed_min`), a gain ([`Px4Gains::validate`]), or `thrust.max` /
    /// `thrust.min` when the hover thrust is not strictly between them.
    pub fn new(nominal: &QuadrotorParams, gains: &Px4Gains) -> Result<Self> {
        nominal.validate()?;
        gains.validate()?;
        let mixer = Mixer::from_validated(nominal);
        let authority = mixer.authority(nominal.hover_thrust())?;
        let hover = nominal.hover_thrust() / authority.thrust_max;
        if hover >= gains.thrust_max {
            return Err(Error::OutOfRange {
                name: "thrust.max",
                value: gains.thrust_max,
                rule: "thrust.max must exceed the hover thrust m g / (4 b rotor_speed_max^2)",
            });
        }
        if hover <= gains.thrust_min {
            return Err(Error::OutOfRange {
                name: "thrust.min",
                value: gains.thrust_min,
                rule: "thrust.min must be below the hover thrust m g / (4 b rotor_speed_max^2)",
            });
        }
        let mut attitude_kp = gains.attitude_kp;
        attitude_kp.z /= gains.yaw_weight;
        Ok(Self {
            gains: *gains,
            gravity: nominal.gravity,
            hover,
            thrust_full: authority.thrust_max,
            torque_full: authority.torque,
            inertia: nominal.inertia,
            attitude_kp,
            mixer,
            velocity_integral: Vec3::zeros(),
            velocity_filter: LowPass2::from_validated(gains.velocity_derivative_cutoff),
            rate_integral: Vec3::zeros(),
            gyro_filter: LowPass2::from_validated(gains.rate_derivative_cutoff),
            last_t: None,
        })
    }

    /// The gains in use.
    pub fn gains(&self) -> &Px4Gains {
        &self.gains
    }

    /// `PositionControl`: the velocity set-point, the acceleration set-point and the normalised thrust
    /// vector, integrating the velocity integral over `dt`.
    fn position_control(&mut self, state: &State, reference: &Reference, dt: Real) -> (Vec3, Vec3) {
        let g = &self.gains;
        let gravity = self.gravity;
        // _positionControl
        let from_position = g
            .position_kp
            .component_mul(&(reference.position - state.position));
        let xy = constrain_xy(
            &from_position.xy(),
            &reference.velocity.xy(),
            g.velocity_limit.x,
        );
        let vz =
            (from_position.z + reference.velocity.z).clamp(-g.velocity_limit.z, g.velocity_limit.y);
        let velocity_sp = Vec3::new(xy.x, xy.y, vz);
        // _velocityControl
        let (_, velocity_dot) = self.velocity_filter.step(&state.velocity, dt);
        let mut velocity_error = velocity_sp - state.velocity;
        let acc_sp = reference.acceleration
            + g.velocity_kp.component_mul(&velocity_error)
            + self.velocity_integral
            - g.velocity_kd.component_mul(&velocity_dot);
        // _accelerationControl (horizontal and vertical decoupled, MPC_ACC_DECOUPLE)
        let body_z = limit_tilt(
            &Vec3::new(acc_sp.x, acc_sp.y, gravity).normalize(),
            g.max_tilt,
        );
        let thrust_z = (acc_sp.z + gravity) * (self.hover / gravity);
        let mut thrust = body_z * (thrust_z / body_z.z).max(g.thrust_min);
        // vertical anti-windup
        if (thrust.z <= g.thrust_min && velocity_error.z <= 0.0)
            || (thrust.z >= g.thrust_max && velocity_error.z >= 0.0)
        {
            velocity_error.z = 0.0;
        }
        // vertical first, keeping the horizontal margin
        let xy_norm = math::sqrt(thrust.x * thrust.x + thrust.y * thrust.y);
        let allocated = xy_norm.min(g.thrust_xy_margin);
        let max2 = g.thrust_max * g.thrust_max;
        thrust.z = thrust.z.min(math::sqrt(max2 - allocated * allocated));
        let xy_max = math::sqrt((max2 - thrust.z * thrust.z).max(0.0));
        if xy_norm > xy_max {
            let k = xy_max / xy_norm;
            thrust.x *= k;
            thrust.y *= k;
        }
        // tracking anti-windup horizontally (Rundqwist 1990)
        let produced = thrust.xy() * (gravity / self.hover);
        let wanted = acc_sp.xy();
        let limited = if wanted.norm_squared() > produced.norm_squared() {
            produced
        } else {
            wanted
        };
        let arw = 2.0 / g.velocity_kp.x;
        velocity_error.x -= arw * (wanted.x - limited.x);
        velocity_error.y -= arw * (wanted.y - limited.y);
        if dt > 0.0 {
            self.velocity_integral += velocity_error.component_mul(&g.velocity_ki) * dt;
            self.velocity_integral.z = self.velocity_integral.z.clamp(-gravity, gravity);
        }
        (acc_sp, thrust)
    }

    /// `AttitudeControl`: the body-rate set-point toward `rd` with roll/pitch ahead of yaw; the error.
    fn attitude_control(
        &self,
        q: &UnitQuaternion<Real>,
        rd: &geometry::Mat3,
        yaw_rate: Real,
    ) -> (Vec3, Vec3) {
        let qd = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rd));
        let eq = geometry::prioritised_attitude_error(q, &qd, self.gains.yaw_weight);
        let rate_sp = self.attitude_kp.component_mul(&eq) + (q.inverse() * Vec3::z()) * yaw_rate;
        let l = &self.gains.rate_limit;
        (rate_sp.zip_map(l, |r, l| r.clamp(-l, l)), eq)
    }

    /// `RateControl::updateIntegral`: per axis, no further into a saturation the allocation reported, the
    /// gain reduced for large errors.
    fn integrate_rate(&mut self, error: &Vec3, positive: [bool; 3], negative: [bool; 3], dt: Real) {
        let g = &self.gains;
        let big = 400.0 * math::PI / 180.0;
        for i in 0..3 {
            let mut e = error[i];
            if positive[i] {
                e = e.min(0.0);
            }
            if negative[i] {
                e = e.max(0.0);
            }
            let f = e / big;
            let factor = (1.0 - f * f).max(0.0);
            let next = self.rate_integral[i] + factor * g.rate_ki[i] * e * dt;
            if next.is_finite() {
                self.rate_integral[i] =
                    next.clamp(-g.rate_integral_limit[i], g.rate_integral_limit[i]);
            }
        }
    }
}

impl Controller for Px4 {
    fn name(&self) -> &'static str {
        "px4"
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let dt = match self.last_t {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        self.last_t = Some(t);

        let (acc_sp, thrust) = self.position_control(state, reference, dt);
        let norm = math::norm3(&thrust);
        let rd = geometry::attitude_from_body_z(&(thrust / norm), reference.yaw);
        let q = quaternion_from_euler(&state.attitude);
        let (rate_sp, eq) = self.attitude_control(&q, &rd, reference.yaw_rate);

        // RateControl::update
        let omega = body_rate_from_euler_rate(&state.attitude, &state.attitude_rate);
        let (_, omega_dot) = self.gyro_filter.step(&omega, dt);
        let g = &self.gains;
        let rate_error = rate_sp - omega;
        let u = g.rate_kp.component_mul(&rate_error) + self.rate_integral
            - g.rate_kd.component_mul(&omega_dot)
            + g.rate_ff.component_mul(&rate_sp);
        let wanted = Command {
            thrust: norm * self.thrust_full,
            torque: u.component_mul(&self.torque_full),
        };
        let command = if g.actuator_limits {
            self.mixer.realise(&wanted).0
        } else {
            wanted
        };
        // the allocator's saturation flags, per axis and direction
        let tol = 1e-9 * self.torque_full.amax();
        let positive = core::array::from_fn(|i| command.torque[i] < wanted.torque[i] - tol);
        let negative = core::array::from_fn(|i| command.torque[i] > wanted.torque[i] + tol);
        if dt > 0.0 {
            self.integrate_rate(&rate_error, positive, negative, dt);
        }

        let produced = thrust * (self.gravity / self.hover) - Vec3::z() * self.gravity;
        ControlOutput {
            command,
            diagnostics: Diagnostics {
                position: LoopDiagnostics {
                    error: state.position - reference.position,
                    output: produced,
                    equivalent: acc_sp,
                    ..LoopDiagnostics::default()
                },
                attitude: LoopDiagnostics {
                    error: -eq,
                    output: command.torque.component_div(&self.inertia),
                    ..LoopDiagnostics::default()
                },
                attitude_command: geometry::euler(&rd),
                virtual_control: produced,
            },
        }
    }

    fn reset(&mut self) {
        self.velocity_integral = Vec3::zeros();
        self.velocity_filter.reset();
        self.rate_integral = Vec3::zeros();
        self.gyro_filter.reset();
        self.last_t = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gains::Tunable;

    fn hover_state(p: Vec3) -> State {
        State {
            position: p,
            ..State::default()
        }
    }

    #[test]
    fn the_thrust_vector_is_tilt_limited_and_vertical_thrust_comes_first() {
        let p = QuadrotorParams::default();
        let mut c = Px4::new(&p, &Px4Gains::default()).unwrap();
        // a huge horizontal demand: the thrust vector tilts exactly max_tilt, and the vertical thrust holds
        // the weight (hover thrust) because it is allocated first
        let r = Reference {
            acceleration: Vec3::new(200.0, 0.0, 0.0),
            ..Reference::hold(Vec3::zeros(), 0.0)
        };
        let (_, thrust) = c.position_control(&hover_state(Vec3::zeros()), &r, 0.0);
        let tilt = math::atan2(
            math::sqrt(thrust.x * thrust.x + thrust.y * thrust.y),
            thrust.z,
        );
        let tol: Real = if cfg!(feature = "f32") { 1e-5 } else { 1e-9 };
        assert!((tilt - c.gains.max_tilt).abs() < tol, "{tilt}");
        assert!((thrust.z - c.hover).abs() < tol, "{thrust:?}");
        // and a huge climb demand: vertical capped so that the horizontal margin is left
        let climb = Reference {
            acceleration: Vec3::new(2.0, 0.0, 200.0),
            ..Reference::hold(Vec3::zeros(), 0.0)
        };
        let (_, thrust) = c.position_control(&hover_state(Vec3::zeros()), &climb, 0.0);
        assert!(thrust.norm() <= c.gains.thrust_max + 1e-9);
        assert!(
            thrust.x > 0.0 && thrust.x >= c.gains.thrust_xy_margin.min(0.1) - 1e-9,
            "{thrust:?}"
        );
    }

    #[test]
    fn the_rate_integral_freezes_in_the_direction_the_allocation_saturated() {
        let p = QuadrotorParams::default();
        let mut c = Px4::new(&p, &Px4Gains::default()).unwrap();
        // positive roll saturation: a positive error does not integrate, a negative one does
        c.integrate_rate(
            &Vec3::new(1.0, 1.0, 0.0),
            [true, false, false],
            [false; 3],
            0.01,
        );
        assert_eq!(c.rate_integral.x, 0.0);
        assert!(c.rate_integral.y > 0.0);
        c.integrate_rate(
            &Vec3::new(-1.0, 0.0, 0.0),
            [true, false, false],
            [false; 3],
            0.01,
        );
        assert!(c.rate_integral.x < 0.0);
        // and the whole loop: a roll-rate demand far beyond the authority saturates the allocation, after which
        // the roll integral no longer grows
        let limited = Px4Gains {
            actuator_limits: true,
            ..Px4Gains::default()
        };
        let mut c = Px4::new(&p, &limited).unwrap();
        let s = State {
            attitude_rate: Vec3::new(-8.0, 0.0, 0.0),
            ..hover_state(Vec3::zeros())
        };
        let r = Reference::hold(Vec3::zeros(), 0.0);
        for k in 0..50 {
            c.update(k as Real * 0.01, &s, &r);
        }
        let held = c.rate_integral.x;
        for k in 50..100 {
            c.update(k as Real * 0.01, &s, &r);
        }
        assert_eq!(c.rate_integral.x, held, "wound up while saturated");
    }

    #[test]
    fn the_horizontal_integral_tracks_back_when_the_thrust_is_cut() {
        // Rundqwist's anti-reset windup: with the output cut to the tilt limit the horizontal integral grows
        // much less than it would unsaturated
        let p = QuadrotorParams::default();
        let r = Reference::hold(Vec3::new(50.0, 0.0, 0.0), 0.0);
        let mut cut = Px4::new(&p, &Px4Gains::default()).unwrap();
        let mut free = Px4::new(
            &p,
            &Px4Gains {
                max_tilt: 1.5,
                thrust_xy_margin: 0.0,
                ..Px4Gains::default()
            },
        )
        .unwrap();
        let s = hover_state(Vec3::zeros());
        for k in 0..100 {
            let dt = if k == 0 { 0.0 } else { 0.01 };
            cut.position_control(&s, &r, dt);
            free.position_control(&s, &r, dt);
        }
        // unsaturated it integrates the whole 12 m/s error; cut, it settles where the integral unwinds the
        // cut (I = a_produced − Kv e / 2 ≈ −1 m/s² here)
        assert!(
            free.velocity_integral.x > 4.0,
            "{}",
            free.velocity_integral.x
        );
        assert!(
            cut.velocity_integral.x.abs() < 0.5 * free.velocity_integral.x,
            "{} {}",
            cut.velocity_integral.x,
            free.velocity_integral.x
        );
    }

    #[test]
    fn constrain_xy_puts_the_position_part_first() {
        let v0 = Vector2::new(3.0, 0.0);
        let v1 = Vector2::new(0.0, 10.0);
        let v = constrain_xy(&v0, &v1, 5.0);
        assert!((v.norm() - 5.0).abs() < 1e-9 && (v.x - 3.0).abs() < 1e-9);
        assert_eq!(
            constrain_xy(&Vector2::new(10.0, 0.0), &v1, 5.0),
            Vector2::new(5.0, 0.0)
        );
        assert_eq!(
            constrain_xy(&v0, &Vector2::new(1.0, 0.0), 5.0),
            Vector2::new(4.0, 0.0)
        );
    }

    #[test]
    fn bad_gains_are_named_and_the_rule_scales_to_the_vehicle() {
        let p = QuadrotorParams::default();
        for (key, v) in [
            ("rate.kp", -1.0),
            ("thrust.max", 1.5),
            ("thrust.xy_margin", 1.0),
            ("attitude.yaw_weight", 0.0),
            ("max_tilt", 2.0),
            ("velocity.derivative_cutoff", 0.0),
        ] {
            let mut g = Px4Gains::default();
            g.set(key, &[v]).unwrap();
            assert_eq!(Px4::new(&p, &g).unwrap_err().parameter(), key);
        }
        let mut g = Px4Gains {
            thrust_max: 0.3, // below the hover thrust 1/3
            ..Px4Gains::default()
        };
        assert_eq!(Px4::new(&p, &g).unwrap_err().parameter(), "thrust.max");
        assert_eq!(
            g.set("velocity.kp", &[1.0, 2.0]).unwrap_err().parameter(),
            "velocity.kp"
        );
        assert_eq!(
            Px4Gains::for_vehicle(&p, 0.0).unwrap_err().parameter(),
            "rate"
        );
        // Set A: the rate loop's crossover is the motor's 25 rad/s, PX4's outer defaults × 1.25 × 25/23.5
        let tol: Real = if cfg!(feature = "f32") { 1e-5 } else { 1e-9 };
        let f = Px4Gains::for_vehicle(&p, 500.0).unwrap();
        let a = Authority::new(&p).unwrap();
        assert!((f.rate_kp.x * a.torque.x / p.inertia.x / 25.0 - 1.0).abs() < tol);
        assert!((f.attitude_kp.x / 6.5 - 1.25 * 25.0 / (6.5 * SEPARATION)).abs() < tol);
        // a vehicle with thrust to spare (T/W 12): the thrust floor stays below its hover thrust
        let mut strong = p;
        strong.rotor_speed_max = 2.0 * p.rotor_speed_max;
        let g = Px4Gains::for_vehicle(&strong, 100.0).unwrap();
        assert!((g.thrust_min * 24.0 - 1.0).abs() < tol, "{}", g.thrust_min);
        Px4::new(&strong, &g).unwrap();
        // a slow motor slows the whole cascade by the same factor
        let mut slow = p;
        slow.motor_time_constant = 0.08;
        let s = Px4Gains::for_vehicle(&slow, 500.0).unwrap();
        assert!((s.attitude_kp.x / f.attitude_kp.x - 0.25).abs() < tol);
        assert!((s.velocity_ki.x / f.velocity_ki.x - 0.0625).abs() < tol);
        let mut out = [0.0; 3];
        for k in f.keys() {
            assert!(f.get(k, &mut out).is_some(), "{k}");
        }
    }
}

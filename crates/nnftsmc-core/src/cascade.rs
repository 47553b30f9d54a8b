//! The position → attitude cascade (seed eq. 7–10, with eq. 10's `φ_d` corrected as in SPEC §2.5), generic
//! over the law that runs in each loop, so that NN-NFTSMC, its known-bound ablation and every baseline share
//! one geometry.
//!
//! Each loop is written in the seed's form (eq. 8) `ẍ = F + G u + D + d`, per channel:
//!
//! - **position** `ξ = (x, y, z)`: `G = I`, `F = −Kft ∘ ξ̇ / m0` (drag with nominal values), and the input is
//!   the virtual control `v = R(η) e3 U/m − g e3` (eq. 7);
//! - **attitude** `η = (φ, θ, ψ)`: `G = J0⁻¹`, `F = J0⁻¹ (−η̇ × J0 η̇ − τ_c − τ_a)` with nominal `J0` and
//!   `τ_a = Kfa ∘ η̇ ∘ |η̇| + K_lin ∘ η̇` (friction against motion, as the plant). The gyroscopic torque `τ_c`
//!   is dropped (recorded): it needs the rotor speeds, which the controller does not measure; it is
//!   `O(Jr Ω_r η̇)`, small near hover, and part of what the observer estimates.
//!
//! A [`LoopLaw`] returns the input acceleration `G u` it asks for. From the position loop's `v` the cascade
//! computes (eq. 9–10, corrected)
//!
//! ```text
//! U   = m0 √(vx² + vy² + (vz + g)²)
//! θ_d = atan( (vx cψ_d + vy sψ_d) / (vz + g) )
//! φ_d = asin( (vx sψ_d − vy cψ_d) / √(vx² + vy² + (vz + g)²) )
//! ```
//!
//! after keeping `vz + g ≥ min_lift · g` and limiting the tilt of the thrust vector to `max_tilt` (the
//! horizontal part of `v` is scaled down). `φ_d, θ_d` pass through the tanh tracking differentiator
//! ([`TrackingDifferentiator`], its own gains), whose outputs `(z1, z2, ż2)` are the attitude loop's
//! reference, rate and acceleration (with [`CascadeGains::attitude_reference_lead`] `c > 0` the reference is
//! `z1 + c T z2`, part of the filter's lag behind a ramp taken out, except while the demand is cut); `ψ_d, ψ̇_d, ψ̈_d` come from the reference. The yaw error is wrapped to
//! `(−π, π]`. The attitude loop's `G u` gives the torque `τ = J0 ∘ (G u)`.
//!
//! Observers inside the laws are told the input actually realised over the step just ended
//! ([`LoopInput::applied_input`]): for the position loop that is eq. 7 evaluated at the *measured* attitude
//! with the thrust sent, `R(η) e3 U/m0 − g e3` (so that the attitude loop's lag and the limits above are not
//! mistaken for a disturbance); for the attitude loop, the last `G u`. (Recorded choice: feeding the
//! commanded `v` instead makes the position observer also compensate attitude tracking errors, which rescues
//! a poorly tuned attitude loop, but with the default gains gave 5–13× larger steady-state errors in sims 1–3.)
//!
//! **Actuator limits** (SPEC §2.7, off in the paper's gains, on in the flight gains of
//! [`crate::flight`]): with [`CascadeGains::actuator_limits`] the cascade knows what the nominal vehicle can
//! realise ([`crate::mixer::Authority`]) and never asks for more:
//!
//! - the position loop's demand is bounded before eq. 9–10: the lift `vz + g` is capped at what the thrust
//!   range leaves after [`CascadeGains::thrust_headroom`] (kept for attitude control), and the horizontal part
//!   at both the tilt limit and what that thrust can still give sideways (`√(a_max² − lift²)`), vertical
//!   first — so the attitude loop is never asked to tilt further than the thrust allows;
//! - the command `(U, τ)` goes through the allocation with priorities ([`Mixer::allocate`], the nominal
//!   vehicle's frame and rotor limits) and what it realises is what leaves the law;
//! - anti-windup: both loops' observers are told the *realised* command (never the requested one), and both
//!   laws are told they saturated ([`LoopLaw::set_saturated`]: adaptation frozen where the gains say so)
//!   whenever the demand was cut, the allocation could not realise it, or the plant reported saturation.
//!
//! With [`CascadeGains::motor_lag`] the observers are told the command as the rotors deliver it: through a
//! first-order lag `τ_m` (the nominal motor time constant; thrust and torque follow the squared speeds, taken
//! as first order with the same `τ_m`, recorded), averaged over the step just ended. Without it, the command
//! is taken as realised at once. With it, [`CascadeGains::motor_lead`] `g ≥ 1` also compensates the lag: the
//! cascade sends `c = x + g (d − x)` for the command `d` it wants, `x` the rotors' modelled state, so that the
//! modelled response `ẋ = (c − x)/τ_m = (d − x)/(τ_m/g)` is `g` times faster (before the allocation bounds
//! `c`; `g = 1` sends `d`).
//!
//! Diagnostics: `position.output` is the `v` the position law asked for, `virtual_control` the `v` after the
//! limits; `attitude.output` is `J0⁻¹ τ`; `attitude_command` is eq. 10's `(φ_d, θ_d)` before the
//! differentiator, with `ψ_d`.
//!
//! Time: `dt` is the difference of successive [`Controller::update`] times; the first call after
//! construction or reset integrates nothing.

use crate::controller::{ControlOutput, Controller, Diagnostics, LoopDiagnostics};
use crate::error::{self, Error, Result};
use crate::gains::{self, Tunable};
use crate::mixer::Mixer;
use crate::motor_lag::MotorLag;
use crate::observer::{ReferenceSmoother, TanhGains, TrackingDifferentiator};
use crate::params::QuadrotorParams;
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};

/// What a loop law sees at one instant, per channel (in the loop's axis order).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopInput {
    /// Tracking error `e = x − x_d`.
    pub error: Vec3,
    /// Error rate `ė = ẋ − ẋ_d`.
    pub error_rate: Vec3,
    /// Measured rate `ẋ`.
    pub rate: Vec3,
    /// Reference acceleration `ẍ_d`.
    pub reference_acceleration: Vec3,
    /// The nominal model's drift `F` (eq. 9).
    pub model_acceleration: Vec3,
    /// The input acceleration `G u` realised over the step just ended (zero on the first call).
    pub applied_input: Vec3,
}

/// A three-channel law for one loop of the cascade (position or attitude), in the form `ẍ = F + G u + …`.
///
/// `step` returns the loop's [`LoopDiagnostics`], whose `output` is the input acceleration `G u` the law asks
/// for (so the commanded total acceleration is `F + G u`); the cascade turns it into thrust and attitude or
/// into torque. Laws that have no such term leave a diagnostic field zero.
pub trait LoopLaw {
    /// One step; `dt` [s] is the time since the previous step (0 on the first call).
    fn step(&mut self, input: &LoopInput, dt: Real) -> LoopDiagnostics;
    /// Forgets every internal state.
    fn reset(&mut self);
    /// Told whether the actuators saturated on the last plant step.
    fn set_saturated(&mut self, _saturated: bool) {}
}

/// The cascade's own gains: the geometry's limits, the attitude-command differentiator and the actuator
/// awareness of SPEC §2.7. Every cascade controller's gains hold one (`NnNftsmcGains::cascade`, …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeGains {
    /// Largest tilt of the commanded thrust vector [rad], in `(0, π/2)`.
    pub max_tilt: Real,
    /// Floor on `vz + g` as a fraction of `g`, in `(0, 1]` (keeps the thrust up and eq. 10 defined).
    pub min_lift: Real,
    /// Tanh tracking differentiator giving `φ̇_d, φ̈_d, θ̇_d, θ̈_d` from the commanded angles.
    pub attitude_filter: TanhGains,
    /// Bound every command by the nominal vehicle's authority and tell the observers what was realised (module
    /// docs; off = the paper's law, which assumes any thrust and torque can be applied).
    pub actuator_limits: bool,
    /// With `actuator_limits`: the share of the highest collective thrust kept free for attitude control when
    /// the position loop's demand is bounded, in `[0, 1)`.
    pub thrust_headroom: Real,
    /// Tell the observers the command through the rotors' lag `τ_m` (module docs; off = realised at once).
    pub motor_lag: bool,
    /// With `motor_lag`: the lead `g ≥ 1` that makes the modelled rotor response `g` times faster (module
    /// docs; 1 = none).
    pub motor_lead: Real,
    /// The share `c ∈ [0, 1]` of the commanded-angle differentiator's ramp lag taken out of the attitude
    /// reference: the loop tracks `z1 + c T z2` with `T = a2 b2 / (a1 b1 R)`, the lag of the linearised filter
    /// behind a ramp (0 = its filtered angles, the paper's cascade; 1 = no lag behind a ramp, an overshoot
    /// after a step). The lead is off while the position demand is cut (lift, tilt or, with the actuator
    /// limits, thrust and allocation) and comes back over 0.5 s.
    pub attitude_reference_lead: Real,
    /// The pole `p` [1/s] of the [`ReferenceSmoother`] the position and yaw reference pass through before
    /// the loops see them (0 = the raw reference, the paper's cascade): each segment change of the reference
    /// (a jump of the position or of the rate) becomes a continuous transition with continuous acceleration,
    /// decaying with the triple pole `−p`, while a smooth reference passes unchanged.
    pub reference_smoothing: Real,
    /// The largest tilt [rad] the reference's own horizontal acceleration may add to (0 = none, the paper's
    /// cascade, `[0, π/2)`): with it, the horizontal demand is capped at `lift tan(max_tilt) + |a_d,xy|`
    /// (the error-driven part keeps the `max_tilt` cone, the trajectory's feedforward comes on top), and at
    /// `lift tan(reference_tilt)` — so an agile trajectory gets the vehicle's authority while a large error
    /// from hover is still corrected within `max_tilt`.
    pub reference_tilt: Real,
    /// Tilt in the measured heading (off = the reference's, the paper's eq. 10): `(φ_d, θ_d)` of eq. 10 are
    /// computed with the measured yaw `ψ` instead of `ψ_d`, so the commanded thrust vector `v + g e3` is
    /// realised whatever the heading error — when the yaw cannot follow its reference (a heading that turns
    /// faster than the yaw torque allows, or yaw torque given up to roll and pitch by the allocation) the
    /// heading lags while the position holds ("yaw last").
    pub measured_heading: bool,
}

impl Default for CascadeGains {
    /// Tilt 35°, lift floor 0.2 g, differentiator `R = 60, a1 = a2 = 1, b1 = 2, b2 = 2` (bandwidth ≈ 85
    /// rad/s, damping ≈ 0.7); no actuator limits and no motor lag (the paper's law), headroom 0.2 for when
    /// the limits are switched on.
    fn default() -> Self {
        Self {
            max_tilt: 35.0 * math::PI / 180.0,
            min_lift: 0.2,
            attitude_filter: TanhGains {
                r: 60.0,
                ..TanhGains::default()
            },
            actuator_limits: false,
            thrust_headroom: 0.2,
            motor_lag: false,
            motor_lead: 1.0,
            attitude_reference_lead: 0.0,
            reference_smoothing: 0.0,
            reference_tilt: 0.0,
            measured_heading: false,
        }
    }
}

impl CascadeGains {
    /// Checks the limits and the filter.
    ///
    /// # Errors
    /// [`Error`] naming `max_tilt` (outside `(0, π/2)`), `min_lift` (outside `(0, 1]`), `thrust_headroom`
    /// (outside `[0, 1)`), or a filter gain (`attitude_filter.r`, `.a1`, `.a2`, `.b1`, `.b2`).
    pub fn validate(&self) -> Result<()> {
        error::finite("max_tilt", self.max_tilt)?;
        if !(self.max_tilt > 0.0 && self.max_tilt < math::PI / 2.0) {
            return Err(Error::OutOfRange {
                name: "max_tilt",
                value: self.max_tilt,
                rule: "0 < max_tilt < pi/2",
            });
        }
        error::finite("min_lift", self.min_lift)?;
        if !(self.min_lift > 0.0 && self.min_lift <= 1.0) {
            return Err(Error::OutOfRange {
                name: "min_lift",
                value: self.min_lift,
                rule: "0 < min_lift <= 1",
            });
        }
        error::finite("attitude_reference_lead", self.attitude_reference_lead)?;
        if !(0.0..=1.0).contains(&self.attitude_reference_lead) {
            return Err(Error::OutOfRange {
                name: "attitude_reference_lead",
                value: self.attitude_reference_lead,
                rule: "0 <= attitude_reference_lead <= 1",
            });
        }
        error::non_negative("reference_smoothing", self.reference_smoothing)?;
        error::finite("reference_tilt", self.reference_tilt)?;
        if !(self.reference_tilt >= 0.0 && self.reference_tilt < math::PI / 2.0) {
            return Err(Error::OutOfRange {
                name: "reference_tilt",
                value: self.reference_tilt,
                rule: "0 <= reference_tilt < pi/2",
            });
        }
        error::finite("motor_lead", self.motor_lead)?;
        if self.motor_lead < 1.0 {
            return Err(Error::OutOfRange {
                name: "motor_lead",
                value: self.motor_lead,
                rule: "motor_lead >= 1",
            });
        }
        error::finite("thrust_headroom", self.thrust_headroom)?;
        if !(self.thrust_headroom >= 0.0 && self.thrust_headroom < 1.0) {
            return Err(Error::OutOfRange {
                name: "thrust_headroom",
                value: self.thrust_headroom,
                rule: "0 <= thrust_headroom < 1",
            });
        }
        (self.attitude_filter.validate()).map_err(|e| e.within("attitude_filter.", &CASCADE_KEYS))
    }
}

impl Tunable for CascadeGains {
    fn keys(&self) -> &'static [&'static str] {
        &CASCADE_KEYS
    }

    fn set(&mut self, key: &str, value: &[Real]) -> Result<()> {
        match key {
            "max_tilt" => gains::set_scalar(&mut self.max_tilt, "max_tilt", value),
            "min_lift" => gains::set_scalar(&mut self.min_lift, "min_lift", value),
            "actuator_limits" => {
                gains::set_flag(&mut self.actuator_limits, "actuator_limits", value)
            }
            "thrust_headroom" => {
                gains::set_scalar(&mut self.thrust_headroom, "thrust_headroom", value)
            }
            "motor_lag" => gains::set_flag(&mut self.motor_lag, "motor_lag", value),
            "motor_lead" => gains::set_scalar(&mut self.motor_lead, "motor_lead", value),
            "attitude_reference_lead" => gains::set_scalar(
                &mut self.attitude_reference_lead,
                "attitude_reference_lead",
                value,
            ),
            "reference_smoothing" => {
                gains::set_scalar(&mut self.reference_smoothing, "reference_smoothing", value)
            }
            "reference_tilt" => {
                gains::set_scalar(&mut self.reference_tilt, "reference_tilt", value)
            }
            "measured_heading" => {
                gains::set_flag(&mut self.measured_heading, "measured_heading", value)
            }
            _ => match key.strip_prefix("attitude_filter.") {
                Some(k) => (self.attitude_filter.set(k, value))
                    .map_err(|e| e.within("attitude_filter.", &CASCADE_KEYS)),
                None => Err(gains::unknown()),
            },
        }
    }

    fn get(&self, key: &str, out: &mut [Real; 3]) -> Option<usize> {
        let flag = |on: bool| Real::from(u8::from(on));
        match key {
            "max_tilt" => gains::get_scalar(self.max_tilt, out),
            "min_lift" => gains::get_scalar(self.min_lift, out),
            "actuator_limits" => gains::get_scalar(flag(self.actuator_limits), out),
            "thrust_headroom" => gains::get_scalar(self.thrust_headroom, out),
            "motor_lag" => gains::get_scalar(flag(self.motor_lag), out),
            "motor_lead" => gains::get_scalar(self.motor_lead, out),
            "attitude_reference_lead" => gains::get_scalar(self.attitude_reference_lead, out),
            "reference_smoothing" => gains::get_scalar(self.reference_smoothing, out),
            "reference_tilt" => gains::get_scalar(self.reference_tilt, out),
            "measured_heading" => gains::get_scalar(flag(self.measured_heading), out),
            _ => self
                .attitude_filter
                .get(key.strip_prefix("attitude_filter.")?, out),
        }
    }
}

/// The keys of [`CascadeGains`].
pub const CASCADE_KEYS: [&str; 15] = [
    "max_tilt",
    "min_lift",
    "attitude_filter.r",
    "attitude_filter.a1",
    "attitude_filter.a2",
    "attitude_filter.b1",
    "attitude_filter.b2",
    "actuator_limits",
    "thrust_headroom",
    "motor_lag",
    "motor_lead",
    "attitude_reference_lead",
    "reference_smoothing",
    "reference_tilt",
    "measured_heading",
];

/// Builds the key tables of a cascade's gains from one list of per-loop keys: `$loop` (the per-loop keys)
/// and `$all` (`position.` and `attitude.` before each per-loop key, then [`CASCADE_KEYS`]).
macro_rules! gain_keys {
    ($loop:ident, $all:ident, [$($k:literal),* $(,)?]) => {
        /// The per-loop gain keys.
        pub const $loop: &[&str] = &[$($k),*];
        /// Every gain key: `position.` or `attitude.` and a per-loop key, then the cascade's keys.
        pub const $all: &[&str] = &[
            $(concat!("position.", $k),)*
            $(concat!("attitude.", $k),)*
            $crate::cascade::CASCADE_KEYS[0],
            $crate::cascade::CASCADE_KEYS[1],
            $crate::cascade::CASCADE_KEYS[2],
            $crate::cascade::CASCADE_KEYS[3],
            $crate::cascade::CASCADE_KEYS[4],
            $crate::cascade::CASCADE_KEYS[5],
            $crate::cascade::CASCADE_KEYS[6],
            $crate::cascade::CASCADE_KEYS[7],
            $crate::cascade::CASCADE_KEYS[8],
            $crate::cascade::CASCADE_KEYS[9],
            $crate::cascade::CASCADE_KEYS[10],
            $crate::cascade::CASCADE_KEYS[11],
            $crate::cascade::CASCADE_KEYS[12],
            $crate::cascade::CASCADE_KEYS[13],
            $crate::cascade::CASCADE_KEYS[14],
        ];
    };
}
pub(crate) use gain_keys;

/// Sets `key` in a cascade's gains: `position.…` and `attitude.…` go to the loops, the rest to `cascade`;
/// `keys` is the cascade's key table, which names the errors of the loops (`position.k1`, not `k1`).
///
/// # Errors
/// As [`Tunable::set`].
pub(crate) fn set_cascade_key(
    keys: &'static [&'static str],
    key: &str,
    value: &[Real],
    position: &mut impl Tunable,
    attitude: &mut impl Tunable,
    cascade: &mut CascadeGains,
) -> Result<()> {
    if let Some(k) = key.strip_prefix("position.") {
        (position.set(k, value)).map_err(|e| e.within("position.", keys))
    } else if let Some(k) = key.strip_prefix("attitude.") {
        (attitude.set(k, value)).map_err(|e| e.within("attitude.", keys))
    } else {
        cascade.set(key, value)
    }
}

/// Checks a cascade's gains from its loops' checks, naming their errors as `keys` spells them.
///
/// # Errors
/// The position loop's, then the attitude loop's, then [`CascadeGains::validate`]'s.
pub(crate) fn validate_cascade(
    keys: &'static [&'static str],
    position: Result<()>,
    attitude: Result<()>,
    cascade: &CascadeGains,
) -> Result<()> {
    position.map_err(|e| e.within("position.", keys))?;
    attitude.map_err(|e| e.within("attitude.", keys))?;
    cascade.validate()
}

/// Reads `key` of a cascade's gains (see [`set_cascade_key`]).
pub(crate) fn get_cascade_key(
    key: &str,
    out: &mut [Real; 3],
    position: &impl Tunable,
    attitude: &impl Tunable,
    cascade: &CascadeGains,
) -> Option<usize> {
    if let Some(k) = key.strip_prefix("position.") {
        position.get(k, out)
    } else if let Some(k) = key.strip_prefix("attitude.") {
        attitude.get(k, out)
    } else {
        cascade.get(key, out)
    }
}

/// The tanh law's gains by key (`r`, `a1`, `a2`, `b1`, `b2`), for observers and differentiators alike.
impl Tunable for TanhGains {
    fn keys(&self) -> &'static [&'static str] {
        &["r", "a1", "a2", "b1", "b2"]
    }

    fn set(&mut self, key: &str, value: &[Real]) -> Result<()> {
        match key {
            "r" => gains::set_scalar(&mut self.r, "r", value),
            "a1" => gains::set_scalar(&mut self.a1, "a1", value),
            "a2" => gains::set_scalar(&mut self.a2, "a2", value),
            "b1" => gains::set_scalar(&mut self.b1, "b1", value),
            "b2" => gains::set_scalar(&mut self.b2, "b2", value),
            _ => Err(gains::unknown()),
        }
    }

    fn get(&self, key: &str, out: &mut [Real; 3]) -> Option<usize> {
        let v = match key {
            "r" => self.r,
            "a1" => self.a1,
            "a2" => self.a2,
            "b1" => self.b1,
            "b2" => self.b2,
            _ => return None,
        };
        gains::get_scalar(v, out)
    }
}

/// The nominal model the cascade inverts (eq. 9 with `m0, J0`); the SOSMC baseline uses it too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NominalModel {
    pub(crate) mass: Real,
    pub(crate) inertia: Vec3,
    /// `Kft / m0` [1/s].
    drag_per_mass: Vec3,
    angular_drag_quadratic: Vec3,
    angular_drag_linear: Vec3,
    pub(crate) inv_inertia: Vec3,
    pub(crate) gravity: Real,
}

impl NominalModel {
    pub(crate) fn new(p: &QuadrotorParams) -> Result<Self> {
        p.validate()?;
        Ok(Self {
            mass: p.mass,
            inertia: p.inertia,
            drag_per_mass: p.translational_drag / p.mass,
            angular_drag_quadratic: p.angular_drag_quadratic,
            angular_drag_linear: p.angular_drag_linear,
            inv_inertia: p.inertia.map(|v| 1.0 / v),
            gravity: p.gravity,
        })
    }

    /// Position loop's `F = −Kft ∘ ξ̇ / m0`.
    #[inline]
    pub(crate) fn position_drift(&self, velocity: &Vec3) -> Vec3 {
        -self.drag_per_mass.component_mul(velocity)
    }

    /// Attitude loop's `F = J0⁻¹ (−η̇ × J0 η̇ − τ_a)`.
    #[inline]
    pub(crate) fn attitude_drift(&self, rate: &Vec3) -> Vec3 {
        let gyro = -rate.cross(&self.inertia.component_mul(rate));
        let friction = self
            .angular_drag_quadratic
            .component_mul(&rate.component_mul(&rate.abs()))
            + self.angular_drag_linear.component_mul(rate);
        (gyro - friction).component_mul(&self.inv_inertia)
    }
}

/// What the cascade knows of the nominal vehicle's actuators when [`CascadeGains::actuator_limits`] is on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Actuators {
    mixer: Mixer,
    /// Cap on the specific thrust `‖v + g e3‖` [m/s²]: the thrust range less the headroom, over `m0`.
    max_acceleration: Real,
    /// Floor on it from the lowest rotor speed [m/s²].
    min_acceleration: Real,
}

/// A position → attitude cascade with law `P` in the position loop and `A` in the attitude loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Cascade<P, A> {
    name: &'static str,
    position: P,
    attitude: A,
    gains: CascadeGains,
    model: NominalModel,
    tan_max_tilt: Real,
    /// `tan(reference_tilt)` (0 = off).
    tan_reference_tilt: Real,
    filter: TrackingDifferentiator,
    /// [`CascadeGains::reference_smoothing`]'s smoother, when on.
    smoother: Option<ReferenceSmoother>,
    /// `c T` of [`CascadeGains::attitude_reference_lead`] [s].
    reference_lead_time: Real,
    actuators: Option<Actuators>,
    /// The commands sent (after the allocation when the limits are on) and, when the observers see the motor
    /// lag, the rotors' modelled response to them.
    rotors: MotorLag,
    last_time: Option<Real>,
    /// The sine and cosine of the heading the commanded tilt was last computed in (with
    /// [`CascadeGains::measured_heading`]).
    last_heading: Option<(Real, Real)>,
    /// The attitude loop's `G u` sent on the last call.
    applied_attitude: Vec3,
    /// The plant said the actuators saturated on its last step.
    plant_saturated: bool,
    /// The cascade cut the demand or the allocation could not realise it on the last call.
    limited: bool,
    /// How much of the reference lead is in force: 0 while the demand is cut, back to 1 over
    /// [`LEAD_RECOVERY`].
    lead_weight: Real,
}

/// Time [s] over which the attitude reference lead comes back after the demand was cut.
const LEAD_RECOVERY: Real = 0.5;

impl<P: LoopLaw, A: LoopLaw> Cascade<P, A> {
    /// A cascade called `name` flying the `nominal` model with the given loop laws.
    ///
    /// # Errors
    /// [`Error`] from [`QuadrotorParams::validate`] or [`CascadeGains::validate`]; with the actuator limits
    /// on, from [`Mixer::authority`] (rotors that cannot carry the nominal weight, named `rotor_speed_max`).
    pub fn from_laws(
        name: &'static str,
        nominal: &QuadrotorParams,
        gains: &CascadeGains,
        position: P,
        attitude: A,
    ) -> Result<Self> {
        gains.validate()?;
        let model = NominalModel::new(nominal)?;
        let actuators = if gains.actuator_limits {
            let mixer = Mixer::new(nominal)?;
            let authority = mixer.authority(nominal.hover_thrust())?;
            Some(Actuators {
                mixer,
                max_acceleration: authority.thrust_max * (1.0 - gains.thrust_headroom)
                    / nominal.mass,
                min_acceleration: authority.thrust_min / nominal.mass,
            })
        } else {
            None
        };
        Ok(Self {
            name,
            position,
            attitude,
            gains: *gains,
            model,
            tan_max_tilt: math::tan(gains.max_tilt),
            tan_reference_tilt: math::tan(gains.reference_tilt),
            filter: TrackingDifferentiator::new(gains.attitude_filter)?,
            smoother: if gains.reference_smoothing > 0.0 {
                Some(ReferenceSmoother::new(gains.reference_smoothing)?)
            } else {
                None
            },
            reference_lead_time: {
                let f = &gains.attitude_filter;
                gains.attitude_reference_lead * f.a2 * f.b2 / (f.a1 * f.b1 * f.r)
            },
            actuators,
            rotors: MotorLag::new(gains.motor_lag.then_some(nominal.motor_time_constant)),
            last_time: None,
            applied_attitude: Vec3::zeros(),
            plant_saturated: false,
            limited: false,
            lead_weight: 1.0,
            last_heading: None,
        })
    }

    /// The position loop's law.
    pub fn position_law(&self) -> &P {
        &self.position
    }

    /// The attitude loop's law.
    pub fn attitude_law(&self) -> &A {
        &self.attitude
    }

    /// The cascade's own gains.
    pub fn cascade_gains(&self) -> &CascadeGains {
        &self.gains
    }

    /// Whether the last command was cut to the actuators' authority (demand bounded or allocation saturated).
    pub fn limited(&self) -> bool {
        self.limited
    }

    /// Limits `v` (floor on `vz + g`, tilt; with the actuator limits also the thrust cap, vertical first) and
    /// returns it with the thrust, `(φ_d, θ_d)` of eq. 9–10 and whether it had to be cut.
    #[inline]
    fn thrust_and_attitude(
        &self,
        v: &Vec3,
        reference_acceleration: &Vec3,
        sin_yaw: Real,
        cos_yaw: Real,
    ) -> (Vec3, Real, Real, Real, bool) {
        let g = self.model.gravity;
        let mut lift = (v.z + g).max(self.gains.min_lift * g);
        let (mut vx, mut vy) = (v.x, v.y);
        let horizontal = math::sqrt(vx * vx + vy * vy);
        let mut max_horizontal = lift * self.tan_max_tilt;
        if self.tan_reference_tilt > self.tan_max_tilt {
            // the trajectory's own horizontal acceleration on top of the error-driven cone
            let a = reference_acceleration;
            let feedforward = math::sqrt(a.x * a.x + a.y * a.y);
            max_horizontal = (max_horizontal + feedforward).min(lift * self.tan_reference_tilt);
        }
        let mut cut = false;
        if let Some(a) = &self.actuators {
            let wanted = v.z + g;
            lift = lift.max(a.min_acceleration).min(a.max_acceleration);
            cut = lift != wanted;
            max_horizontal = max_horizontal.min(math::sqrt(
                (a.max_acceleration * a.max_acceleration - lift * lift).max(0.0),
            ));
        }
        if horizontal > max_horizontal {
            let scale = max_horizontal / horizontal;
            vx *= scale;
            vy *= scale;
            cut = true;
        }
        let norm = math::sqrt(vx * vx + vy * vy + lift * lift);
        let theta = math::atan((vx * cos_yaw + vy * sin_yaw) / lift);
        let phi = math::asin((vx * sin_yaw - vy * cos_yaw) / norm);
        (
            Vec3::new(vx, vy, lift - g),
            self.model.mass * norm,
            phi,
            theta,
            cut,
        )
    }

    /// Eq. 7 at the measured attitude with thrust `thrust` and nominal mass: `R(η) e3 U/m0 − g e3`.
    #[inline]
    fn realised_virtual_control(&self, attitude: &Vec3, thrust: Real) -> Vec3 {
        let (sf, cf) = math::sin_cos(attitude.x);
        let (st, ct) = math::sin_cos(attitude.y);
        let (sp, cp) = math::sin_cos(attitude.z);
        let a = thrust / self.model.mass;
        Vec3::new(
            (cf * st * cp + sf * sp) * a,
            (cf * st * sp - sf * cp) * a,
            cf * ct * a - self.model.gravity,
        )
    }
}

impl<P: LoopLaw, A: LoopLaw> Controller for Cascade<P, A> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let dt = match self.last_time {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        let first = self.last_time.is_none();
        self.last_time = Some(t);
        let smoothed;
        let reference = match &mut self.smoother {
            Some(smoother) => {
                smoothed = smoother.step(reference, dt);
                &smoothed
            }
            None => reference,
        };
        if self.actuators.is_some() {
            let saturated = self.plant_saturated || self.limited;
            self.position.set_saturated(saturated);
            self.attitude.set_saturated(saturated);
        }

        // What the rotors delivered over the step just ended, for the observers.
        let (applied_position, applied_attitude) = if dt > 0.0 {
            let delivered = self.rotors.delivered(dt);
            let attitude = if self.actuators.is_some() || self.rotors.modelled() {
                delivered.torque.component_mul(&self.model.inv_inertia)
            } else {
                self.applied_attitude
            };
            (
                self.realised_virtual_control(&state.attitude, delivered.thrust),
                attitude,
            )
        } else {
            (Vec3::zeros(), self.applied_attitude)
        };

        // Position loop (G = I): its input is the virtual control v of eq. 7.
        let position_input = LoopInput {
            error: state.position - reference.position,
            error_rate: state.velocity - reference.velocity,
            rate: state.velocity,
            reference_acceleration: reference.acceleration,
            model_acceleration: self.model.position_drift(&state.velocity),
            applied_input: applied_position,
        };
        let position = self.position.step(&position_input, dt);
        let heading = if self.gains.measured_heading {
            state.attitude.z
        } else {
            reference.yaw
        };
        let (sin_yaw, cos_yaw) = math::sin_cos(heading);
        let (v, thrust, phi_d, theta_d, cut) =
            self.thrust_and_attitude(&position.output, &reference.acceleration, sin_yaw, cos_yaw);

        // In the measured heading the commanded tilt is read in a frame that turns with the vehicle: the
        // filter's state is turned with it, so a turning heading is no tilt change for it to lag behind.
        if self.gains.measured_heading {
            if let Some((s0, c0)) = self.last_heading {
                // the turn since, from the two headings' sines and cosines (no trigonometry)
                let (c, s) = (cos_yaw * c0 + sin_yaw * s0, sin_yaw * c0 - cos_yaw * s0);
                if s != 0.0 {
                    self.filter.turn_xy(c, s);
                }
            }
            self.last_heading = Some((sin_yaw, cos_yaw));
        }
        // Attitude loop (G = J0⁻¹) on the filtered commanded angles and the reference yaw.
        let (angle, rate, acceleration) = self.filter.step(&Vec3::new(phi_d, theta_d, 0.0), dt);
        let desired = if self.reference_lead_time > 0.0 {
            // Off while the demand is cut (a saturated command is no ramp to lead), back in over LEAD_RECOVERY.
            if cut || self.limited {
                self.lead_weight = 0.0;
            } else if dt > 0.0 {
                self.lead_weight = (self.lead_weight + dt / LEAD_RECOVERY).min(1.0);
            }
            let t = self.reference_lead_time * self.lead_weight;
            Vec3::new(angle.x + t * rate.x, angle.y + t * rate.y, reference.yaw)
        } else {
            Vec3::new(angle.x, angle.y, reference.yaw)
        };
        let mut desired_rate = Vec3::new(rate.x, rate.y, reference.yaw_rate);
        if self.gains.measured_heading {
            // ... and the turn's own share of the tilt's rate, `d(φ, θ)/dt = ψ̇ (θ, −φ)`.
            let turn_rate = state.attitude_rate.z;
            desired_rate.x += turn_rate * angle.y;
            desired_rate.y -= turn_rate * angle.x;
        }
        let desired_acceleration =
            Vec3::new(acceleration.x, acceleration.y, reference.yaw_acceleration);
        let mut error = state.attitude - desired;
        error.z = math::shortest_angle(error.z);
        let attitude_input = LoopInput {
            error,
            error_rate: state.attitude_rate - desired_rate,
            rate: state.attitude_rate,
            reference_acceleration: desired_acceleration,
            model_acceleration: self.model.attitude_drift(&state.attitude_rate),
            applied_input: applied_attitude,
        };
        let attitude = self.attitude.step(&attitude_input, dt);
        self.applied_attitude = attitude.output;

        let mut command = Command {
            thrust,
            torque: self.model.inertia.component_mul(&attitude.output),
        };
        if self.rotors.modelled() && self.gains.motor_lead > 1.0 && !first {
            // Lead: c = x + g (d − x) on the rotors' modelled state x.
            let (g, x) = (self.gains.motor_lead, self.rotors.state());
            command = Command {
                thrust: x.thrust + g * (command.thrust - x.thrust),
                torque: x.torque + (command.torque - x.torque) * g,
            };
        }
        if let Some(a) = &self.actuators {
            let (realised, saturated) = a.mixer.realise(&command);
            command = realised;
            self.limited = cut || saturated;
        }
        // The rotors are taken to be delivering the first command already.
        self.rotors.send(command, first);

        ControlOutput {
            command,
            diagnostics: Diagnostics {
                position,
                attitude,
                attitude_command: Vec3::new(phi_d, theta_d, reference.yaw),
                virtual_control: v,
            },
        }
    }

    fn reset(&mut self) {
        self.position.reset();
        self.attitude.reset();
        self.filter.reset();
        if let Some(smoother) = &mut self.smoother {
            smoother.reset();
        }
        self.last_time = None;
        self.rotors.reset();
        self.applied_attitude = Vec3::zeros();
        self.plant_saturated = false;
        self.limited = false;
        self.lead_weight = 1.0;
        self.last_heading = None;
    }

    fn set_saturated(&mut self, saturated: bool) {
        if self.actuators.is_some() {
            self.plant_saturated = saturated;
        } else {
            self.position.set_saturated(saturated);
            self.attitude.set_saturated(saturated);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A law that asks for a fixed input acceleration and records what it was given.
    struct Fixed {
        output: Vec3,
        last: LoopInput,
        steps: usize,
    }

    impl Fixed {
        fn new(output: Vec3) -> Self {
            Self {
                output,
                last: LoopInput::default(),
                steps: 0,
            }
        }
    }

    impl LoopLaw for Fixed {
        fn step(&mut self, input: &LoopInput, _dt: Real) -> LoopDiagnostics {
            self.last = *input;
            self.steps += 1;
            LoopDiagnostics {
                output: self.output,
                ..LoopDiagnostics::default()
            }
        }
        fn reset(&mut self) {
            self.steps = 0;
        }
    }

    fn tol() -> Real {
        if cfg!(feature = "f32") {
            1e-4
        } else {
            1e-10
        }
    }

    fn cascade(v: Vec3, tau_acc: Vec3) -> Cascade<Fixed, Fixed> {
        Cascade::from_laws(
            "test",
            &QuadrotorParams::default(),
            &CascadeGains::default(),
            Fixed::new(v),
            Fixed::new(tau_acc),
        )
        .unwrap()
    }

    #[test]
    fn thrust_and_angles_realise_the_virtual_control() {
        let v = Vec3::new(0.8, -1.1, 0.4);
        let mut c = cascade(v, Vec3::new(1.0, 2.0, 3.0));
        let p = QuadrotorParams::default();
        let reference = Reference::hold(Vec3::zeros(), 0.7);
        let out = c.update(0.0, &State::default(), &reference);
        let att = out.diagnostics.attitude_command;
        // eq. 7 at the commanded attitude gives v back: eq. 10 (corrected) inverts it exactly
        let realised = c.realised_virtual_control(&att, out.command.thrust);
        assert!((realised - v).amax() < tol(), "{realised:?} vs {v:?}");
        assert!((out.diagnostics.virtual_control - v).amax() < tol());
        assert!((att.z - 0.7).abs() < tol());
        // attitude loop: τ = J0 ∘ (G u)
        let tau = p.inertia.component_mul(&Vec3::new(1.0, 2.0, 3.0));
        assert!((out.command.torque - tau).amax() < tol());
    }

    #[test]
    fn tilt_and_lift_are_limited() {
        let g = QuadrotorParams::default().gravity;
        let mut c = cascade(Vec3::new(30.0, 0.0, -2.0 * g), Vec3::zeros());
        let out = c.update(0.0, &State::default(), &Reference::default());
        let v = out.diagnostics.virtual_control;
        let lift = v.z + g;
        assert!((lift - 0.2 * g).abs() < tol());
        let tilt = math::atan(math::sqrt(v.x * v.x + v.y * v.y) / lift);
        assert!((tilt - c.cascade_gains().max_tilt).abs() < tol());
        assert!((out.diagnostics.attitude_command.y - c.cascade_gains().max_tilt).abs() < tol());
    }

    #[test]
    fn loops_see_errors_models_and_elapsed_time() {
        let mut c = cascade(Vec3::zeros(), Vec3::zeros());
        let state = State {
            position: Vec3::new(1.0, 2.0, 3.0),
            velocity: Vec3::new(0.5, 0.0, -0.5),
            attitude: Vec3::new(0.0, 0.0, 3.0),
            attitude_rate: Vec3::new(1.0, -2.0, 0.5),
        };
        let reference = Reference {
            position: Vec3::new(1.0, 1.0, 1.0),
            yaw: -3.0,
            ..Reference::default()
        };
        c.update(0.0, &state, &reference);
        let pos = c.position_law().last;
        assert_eq!(pos.error, Vec3::new(0.0, 1.0, 2.0));
        assert_eq!(pos.applied_input, Vec3::zeros());
        let p = QuadrotorParams::default();
        assert!((pos.model_acceleration.x + p.translational_drag.x * 0.5 / p.mass).abs() < tol());
        // yaw error 3 − (−3) = 6 rad wraps to 6 − 2π
        let att = c.attitude_law().last;
        assert!((att.error.z - (6.0 - 2.0 * math::PI)).abs() < tol());
        // attitude drift: (Iy − Iz) θ̇ψ̇ / Ix − Kfa φ̇|φ̇| / Ix on roll
        let roll =
            ((p.inertia.y - p.inertia.z) * (-2.0) * 0.5 - p.angular_drag_quadratic.x) / p.inertia.x;
        assert!((att.model_acceleration.x - roll).abs() < tol() * 1e3);
        // the second call sees the thrust sent by the first, realised at the measured attitude
        c.update(0.01, &state, &reference);
        assert!(c.position_law().last.applied_input.z.abs() < tol() * 1e3);
        assert_eq!(c.position_law().steps, 2);
        c.reset();
        assert_eq!(c.position_law().steps, 0);
    }

    #[test]
    fn the_motor_lead_speeds_up_the_modelled_rotors_and_the_observers_see_the_lag() {
        let p = QuadrotorParams::default();
        let gains = CascadeGains {
            motor_lag: true,
            motor_lead: 2.0,
            ..CascadeGains::default()
        };
        let tau_acc = Vec3::new(10.0, 0.0, 0.0);
        let mut c = Cascade::from_laws(
            "test",
            &p,
            &gains,
            Fixed::new(Vec3::zeros()),
            Fixed::new(tau_acc),
        )
        .unwrap();
        let s = State::default();
        let r = Reference::default();
        // the first command is taken as delivered already: sent as it is
        let first = c.update(0.0, &s, &r);
        let want = p.inertia.x * 10.0;
        assert!((first.command.torque.x - want).abs() < tol());
        // the law now wants twice as much: the lead sends x + g (d − x) from the modelled state x = want
        c.attitude.output = Vec3::new(20.0, 0.0, 0.0);
        let dt = 0.005;
        let second = c.update(dt, &s, &r);
        assert!((second.command.torque.x - (want + 2.0 * (2.0 * want - want))).abs() < tol());
        // the observer was told the first command through the lag (held, so the mean is the command itself)
        assert!((c.attitude_law().last.applied_input.x - 10.0).abs() < tol() * 1e3);
        let third = c.update(2.0 * dt, &s, &r);
        // after one step of the lag from `want` toward the lead command, the observer sees less than sent
        let seen = c.attitude_law().last.applied_input.x * p.inertia.x;
        assert!(seen > want && seen < second.command.torque.x, "{seen}");
        assert!(third.command.torque.x < second.command.torque.x);
        let mut g = gains;
        g.motor_lead = 0.5;
        assert_eq!(g.validate().unwrap_err().parameter(), "motor_lead");
        g.motor_lead = 1.0;
        g.set("attitude_reference_lead", &[1.5]).unwrap();
        assert_eq!(
            g.validate().unwrap_err().parameter(),
            "attitude_reference_lead"
        );
    }

    #[test]
    fn the_reference_lead_takes_the_filter_lag_out_of_a_ramp() {
        // a slowly tilting command: v_y ramps, so φ_d ramps; the attitude loop's error is −(its reference)
        let lag_behind = |lead: Real| {
            let gains = CascadeGains {
                attitude_reference_lead: lead,
                ..CascadeGains::default()
            };
            let mut c = Cascade::from_laws(
                "test",
                &QuadrotorParams::default(),
                &gains,
                Fixed::new(Vec3::zeros()),
                Fixed::new(Vec3::zeros()),
            )
            .unwrap();
            let dt = 1e-3;
            let mut last = (0.0, 0.0);
            for k in 0..2000 {
                c.position.output = Vec3::new(0.0, -0.5 * k as Real * dt, 0.0);
                let out = c.update(k as Real * dt, &State::default(), &Reference::default());
                last = (
                    out.diagnostics.attitude_command.x,
                    -c.attitude_law().last.error.x,
                );
            }
            last.0 - last.1
        };
        let (plain, half, full) = (lag_behind(0.0), lag_behind(0.5), lag_behind(1.0));
        assert!(plain > 1e-4, "the filter lags the ramp: {plain}");
        assert!(
            (half - 0.5 * plain).abs() < 0.05 * plain,
            "{half} vs {plain}"
        );
        // the linearised lag, on the discrete tanh filter: at least 90 % of it is gone
        assert!(full.abs() < 0.1 * plain, "{full} vs {plain}");
    }

    #[test]
    fn bad_cascade_gains_are_named() {
        let mk = |g: CascadeGains| {
            Cascade::from_laws(
                "test",
                &QuadrotorParams::default(),
                &g,
                Fixed::new(Vec3::zeros()),
                Fixed::new(Vec3::zeros()),
            )
            .map(|_| ())
            .unwrap_err()
            .parameter()
        };
        let d = CascadeGains::default();
        assert_eq!(mk(CascadeGains { max_tilt: 2.0, ..d }), "max_tilt");
        assert_eq!(mk(CascadeGains { min_lift: 0.0, ..d }), "min_lift");
        let mut f = d;
        f.attitude_filter.b1 = -1.0;
        assert_eq!(mk(f), "attitude_filter.b1");
        let mut g = d;
        g.set("attitude_filter.r", &[80.0]).unwrap();
        let mut out = [0.0; 3];
        assert_eq!(g.get("attitude_filter.r", &mut out), Some(1));
        assert_eq!(out[0], 80.0);
        assert_eq!(g.set("attitude_filter.q", &[1.0]), Err(gains::unknown()));
        for k in g.keys() {
            assert!(g.get(k, &mut out).is_some(), "{k}");
        }
    }
}

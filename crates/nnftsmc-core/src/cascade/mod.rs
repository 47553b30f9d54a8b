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
//! Saturation takes effect at one time, limits on or off: [`Controller::set_saturated`] (the plant's report on
//! the step it just took) is kept, and each [`Controller::update`] tells both laws, before they step, whether
//! the last report since the last [`Controller::reset`] was saturation or, with the limits, the last command
//! was cut.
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

//!
//! The module holds one concern a file: the loop laws' interface ([`LoopLaw`]), the cascade's gains
//! ([`CascadeGains`] and their keys), the nominal model (eq. 7–10 as pure functions), the actuation (bounds,
//! motor lead, allocation, what the rotors delivered) and, here, the cascade that joins them.
//!
//! [`Mixer::allocate`]: crate::mixer::Mixer::allocate

mod actuation;
mod gains;
mod law;
mod nominal;
#[cfg(test)]
mod tests;

pub(crate) use gains::cascade_gains;
pub use gains::{CascadeGains, CASCADE_KEYS};
pub use law::{LoopInput, LoopLaw};
pub(crate) use nominal::NominalModel;

use crate::controller::{ControlOutput, Controller, Diagnostics};
use crate::error::Result;
use crate::observer::{ReferenceSmoother, TanhGains, TrackingDifferentiator};
use crate::params::QuadrotorParams;
use crate::state::{Command, Reference, State};
use crate::{math, Real, Vec3};
use actuation::Actuation;
use nominal::ThrustAndTilt;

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
    /// [`CascadeGains::feedforward_filter`]'s differentiator, when on.
    feedforward: Option<TrackingDifferentiator>,
    /// [`CascadeGains::reference_smoothing`]'s smoother, when on.
    smoother: Option<ReferenceSmoother>,
    /// `c T` of [`CascadeGains::attitude_reference_lead`] [s].
    reference_lead_time: Real,
    /// The actuators' bounds, the motor lead and the rotors' modelled response.
    actuation: Actuation,
    last_time: Option<Real>,
    /// The sine and cosine of the heading the commanded tilt was last computed in (with
    /// [`CascadeGains::measured_heading`]).
    last_heading: Option<(Real, Real)>,
    /// The attitude loop's `G u` sent on the last call.
    applied_attitude: Vec3,
    /// The plant said the actuators saturated on its last step ([`Controller::set_saturated`]; the laws are
    /// told at the next update).
    plant_saturated: bool,
    /// The cascade cut the demand or the allocation could not realise it on the last call (limits on only).
    limited: bool,
    /// How much of the reference lead is in force: 0 while the demand is cut, back to 1 over
    /// [`LEAD_RECOVERY`].
    lead_weight: Real,
}

/// Time [s] over which the attitude reference lead comes back after the demand was cut.
const LEAD_RECOVERY: Real = 0.5;

/// The position loop's demand within the limits (lift floor, tilt, actuators' bounds).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Demand {
    /// `v + g e3` as eq. 9–10 invert it: the horizontal part scaled down, the lift `vz + g` bounded.
    specific_thrust: Vec3,
    /// The virtual control `v` after the limits (`specific_thrust` less `g e3`).
    virtual_control: Vec3,
    /// The limits changed the demand.
    cut: bool,
}

/// The attitude loop's reference: angle, rate and acceleration, `(φ, θ, ψ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AttitudeReference {
    angle: Vec3,
    rate: Vec3,
    acceleration: Vec3,
}

impl<P: LoopLaw, A: LoopLaw> Cascade<P, A> {
    /// A cascade called `name` flying the `nominal` model with the given loop laws.
    ///
    /// # Errors
    /// [`Error`](crate::Error) from [`QuadrotorParams::validate`] or [`CascadeGains::validate`]; with the
    /// actuator limits on, from [`Mixer::authority`](crate::mixer::Mixer::authority) (rotors that cannot
    /// carry the nominal weight, named `rotor_speed_max`).
    pub fn from_laws(
        name: &'static str,
        nominal: &QuadrotorParams,
        gains: &CascadeGains,
        position: P,
        attitude: A,
    ) -> Result<Self> {
        gains.validate()?;
        nominal.validate()?;
        Self::from_validated_laws(name, nominal, gains, position, attitude)
    }

    /// [`Cascade::from_laws`] for a `nominal` model and `gains` the caller has validated (each cascade
    /// controller's constructor checks its whole gains once, then builds its laws and this unchecked).
    ///
    /// # Errors
    /// With the actuator limits on, from [`Mixer::authority`](crate::mixer::Mixer::authority).
    pub(crate) fn from_validated_laws(
        name: &'static str,
        nominal: &QuadrotorParams,
        gains: &CascadeGains,
        position: P,
        attitude: A,
    ) -> Result<Self> {
        let actuation = Actuation::new(nominal, gains)?;
        Ok(Self {
            name,
            position,
            attitude,
            gains: *gains,
            model: NominalModel::new(nominal),
            tan_max_tilt: math::tan(gains.max_tilt),
            tan_reference_tilt: math::tan(gains.reference_tilt),
            filter: TrackingDifferentiator::from_validated(gains.attitude_filter),
            feedforward: (gains.feedforward_filter > 0.0).then(|| {
                TrackingDifferentiator::from_validated(TanhGains {
                    r: gains.feedforward_filter,
                    ..gains.attitude_filter
                })
            }),
            smoother: (gains.reference_smoothing > 0.0)
                .then(|| ReferenceSmoother::from_validated(gains.reference_smoothing)),
            reference_lead_time: {
                let f = &gains.attitude_filter;
                gains.attitude_reference_lead * f.a2 * f.b2 / (f.a1 * f.b1 * f.r)
            },
            actuation,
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

    /// Advances the clock to `t`: the time since the last call (0 on the first and when time stands still)
    /// and whether this is the first call.
    #[inline]
    fn tick(&mut self, t: Real) -> (Real, bool) {
        let dt = match self.last_time {
            Some(t0) if t > t0 => t - t0,
            _ => 0.0,
        };
        let first = self.last_time.is_none();
        self.last_time = Some(t);
        (dt, first)
    }

    /// What was realised over the `dt` just ended as the loops' input accelerations `G u`: eq. 7 at the
    /// measured attitude with the thrust the rotors delivered (position), and `J0⁻¹ τ` of the torque they
    /// delivered or, with neither limits nor lag, the law's last `G u` (attitude).
    #[inline]
    fn applied_inputs(&mut self, dt: Real, state: &State) -> (Vec3, Vec3) {
        if dt > 0.0 {
            let delivered = self.actuation.delivered(dt);
            let attitude = if self.actuation.delivers_torque() {
                delivered.torque.component_mul(&self.model.inv_inertia)
            } else {
                self.applied_attitude
            };
            (
                self.model
                    .virtual_control(&state.attitude, delivered.thrust),
                attitude,
            )
        } else {
            (Vec3::zeros(), self.applied_attitude)
        }
    }

    /// `vz + g` with the floor `min_lift g` under it (keeps the thrust up and eq. 10 defined).
    #[inline]
    fn floored_lift(&self, vz: Real) -> Real {
        let g = self.model.gravity;
        (vz + g).max(self.gains.min_lift * g)
    }

    /// Limits the position loop's `v` before eq. 9–10: the floor on `vz + g`, the tilt (with
    /// [`CascadeGains::reference_tilt`] the reference's own horizontal acceleration on top) and, with the
    /// actuator limits, the thrust range (vertical first); the horizontal part is scaled down.
    #[inline]
    fn bounded_demand(&self, v: &Vec3, reference_acceleration: &Vec3) -> Demand {
        let g = self.model.gravity;
        let lift = self.floored_lift(v.z);
        let horizontal = math::sqrt(v.x * v.x + v.y * v.y);
        let mut max_horizontal = lift * self.tan_max_tilt;
        if self.tan_reference_tilt > self.tan_max_tilt {
            // the trajectory's own horizontal acceleration on top of the error-driven cone
            let a = reference_acceleration;
            let feedforward = math::sqrt(a.x * a.x + a.y * a.y);
            max_horizontal = (max_horizontal + feedforward).min(lift * self.tan_reference_tilt);
        }
        let bounded = self.actuation.bound_lift(v.z + g, lift, max_horizontal);
        let (vx, vy, scaled) = scaled_within(v.x, v.y, horizontal, bounded.max_horizontal);
        let (lift, cut) = (bounded.lift, bounded.cut || scaled);
        Demand {
            specific_thrust: Vec3::new(vx, vy, lift),
            virtual_control: Vec3::new(vx, vy, lift - g),
            cut,
        }
    }

    /// In the measured heading the commanded tilt is read in a frame that turns with the vehicle: the
    /// filter's state is turned with it, so a turning heading is no tilt change for it to lag behind.
    #[inline]
    fn follow_heading(&mut self, sin_yaw: Real, cos_yaw: Real) {
        if let Some((s0, c0)) = self.last_heading {
            // the turn since, from the two headings' sines and cosines (no trigonometry)
            let (c, s) = (cos_yaw * c0 + sin_yaw * s0, sin_yaw * c0 - cos_yaw * s0);
            if s != 0.0 {
                self.filter.turn_xy(c, s);
                if let Some(f) = &mut self.feedforward {
                    f.turn_xy(c, s);
                }
            }
        }
        self.last_heading = Some((sin_yaw, cos_yaw));
    }

    /// The tilt the reference's own acceleration asks (eq. 9–10 with `v = ẍ_d`, the lift floor, the horizontal
    /// part within the larger of the two tilt limits), for [`CascadeGains::feedforward_filter`].
    #[inline]
    fn feedforward_tilt(&self, a: &Vec3, sin_yaw: Real, cos_yaw: Real) -> Vec3 {
        let lift = self.floored_lift(a.z);
        let most = lift * self.tan_reference_tilt.max(self.tan_max_tilt);
        let (ax, ay, _) = scaled_within(a.x, a.y, math::sqrt(a.x * a.x + a.y * a.y), most);
        let t = self
            .model
            .thrust_and_tilt(&Vec3::new(ax, ay, lift), sin_yaw, cos_yaw);
        Vec3::new(t.roll, t.pitch, 0.0)
    }

    /// The attitude loop's reference: the commanded tilt through the differentiator (with the reference
    /// lead, off while the demand is `cut`; with [`CascadeGains::feedforward_filter`] the feedback's share
    /// only, the trajectory's share added as it is and differentiated by its own), and the reference's yaw.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn attitude_reference(
        &mut self,
        tilt: &ThrustAndTilt,
        cut: bool,
        reference: &Reference,
        state: &State,
        (sin_yaw, cos_yaw): (Real, Real),
        dt: Real,
    ) -> AttitudeReference {
        let commanded = Vec3::new(tilt.roll, tilt.pitch, 0.0);
        if self.reference_lead_time > 0.0 {
            // Off while the demand is cut (a saturated command is no ramp to lead), back in over LEAD_RECOVERY.
            if cut || self.limited {
                self.lead_weight = 0.0;
            } else if dt > 0.0 {
                self.lead_weight = (self.lead_weight + dt / LEAD_RECOVERY).min(1.0);
            }
        }
        let share = match self.feedforward {
            Some(_) => self.feedforward_tilt(&reference.acceleration, sin_yaw, cos_yaw),
            None => Vec3::zeros(),
        };
        let w = self.lead_weight;
        let (angle, rate, acceleration, mut desired) = match &mut self.feedforward {
            // the feedback's share filtered as its noise asks, the trajectory's as fast as the rate allows
            Some(f) => {
                let (a1, r1, c1) = self.filter.step_xy(&(commanded - share), dt);
                // The trajectory's share is clean (the reference's own acceleration): its angle goes in as it
                // is, and its differentiator gives only its rate and acceleration (there is no jerk or snap in
                // a `Reference`). Filtered, its angle lagged the trajectory by the filter's ramp lag (half of
                // it with the lead): on a fast circle a thrust direction late in phase, which the position loop
                // could only answer with a steady radial offset (module docs of `flight`).
                let (_, r2, c2) = f.step_xy(&share, dt);
                let angle = a1 + share;
                let desired = angle + r1 * (self.reference_lead_time * w);
                (angle, r1 + r2, c1 + c2, desired)
            }
            None => {
                let (angle, rate, acceleration) = self.filter.step_xy(&commanded, dt);
                let desired = if self.reference_lead_time > 0.0 {
                    let t = self.reference_lead_time * w;
                    Vec3::new(angle.x + t * rate.x, angle.y + t * rate.y, 0.0)
                } else {
                    angle
                };
                (angle, rate, acceleration, desired)
            }
        };
        desired.z = reference.yaw;
        let mut desired_rate = Vec3::new(rate.x, rate.y, reference.yaw_rate);
        if self.gains.measured_heading {
            // ... and the turn's own share of the tilt's rate, `d(φ, θ)/dt = ψ̇ (θ, −φ)`.
            let turn_rate = state.attitude_rate.z;
            desired_rate.x += turn_rate * angle.y;
            desired_rate.y -= turn_rate * angle.x;
        }
        AttitudeReference {
            angle: desired,
            rate: desired_rate,
            acceleration: Vec3::new(acceleration.x, acceleration.y, reference.yaw_acceleration),
        }
    }
}

/// `(x, y)` of length `length` scaled down to the length `most` when it is longer, and whether it was.
#[inline]
fn scaled_within(x: Real, y: Real, length: Real, most: Real) -> (Real, Real, bool) {
    if length > most {
        let scale = most / length;
        (x * scale, y * scale, true)
    } else {
        (x, y, false)
    }
}

impl<P: LoopLaw, A: LoopLaw> Controller for Cascade<P, A> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let (dt, first) = self.tick(t);
        let smoothed;
        let reference = match &mut self.smoother {
            Some(smoother) => {
                smoothed = smoother.step(reference, dt);
                &smoothed
            }
            None => reference,
        };
        // Anti-windup, told before the laws step: the plant's last step or the last command saturated.
        let saturated = self.plant_saturated || self.limited;
        self.position.set_saturated(saturated);
        self.attitude.set_saturated(saturated);
        let (applied_position, applied_attitude) = self.applied_inputs(dt, state);

        // Position loop (eq. 8, G = I): its input is the virtual control v of eq. 7.
        let position = self.position.step(
            &LoopInput {
                error: state.position - reference.position,
                error_rate: state.velocity - reference.velocity,
                rate: state.velocity,
                reference_acceleration: reference.acceleration,
                model_acceleration: self.model.position_drift(&state.velocity),
                applied_input: applied_position,
            },
            dt,
        );

        // Eq. 9–10: the thrust and the commanded tilt that realise v within the limits.
        let heading = if self.gains.measured_heading {
            state.attitude.z
        } else {
            reference.yaw
        };
        let (sin_yaw, cos_yaw) = math::sin_cos(heading);
        let demand = self.bounded_demand(&position.output, &reference.acceleration);
        let tilt = self
            .model
            .thrust_and_tilt(&demand.specific_thrust, sin_yaw, cos_yaw);
        if self.gains.measured_heading {
            self.follow_heading(sin_yaw, cos_yaw);
        }

        // Attitude loop (eq. 8, G = J0⁻¹) on the filtered commanded tilt and the reference yaw.
        let desired =
            self.attitude_reference(&tilt, demand.cut, reference, state, (sin_yaw, cos_yaw), dt);
        let mut error = state.attitude - desired.angle;
        error.z = math::shortest_angle(error.z);
        let attitude = self.attitude.step(
            &LoopInput {
                error,
                error_rate: state.attitude_rate - desired.rate,
                rate: state.attitude_rate,
                reference_acceleration: desired.acceleration,
                model_acceleration: self.model.attitude_drift(&state.attitude_rate),
                applied_input: applied_attitude,
            },
            dt,
        );
        self.applied_attitude = attitude.output;

        // (U, τ = J0 ∘ G u) through the motor lead and, with the limits, the allocation.
        let sent = self.actuation.send(
            Command {
                thrust: tilt.thrust,
                torque: self.model.inertia.component_mul(&attitude.output),
            },
            first,
        );
        if let Some(saturated) = sent.saturated {
            self.limited = demand.cut || saturated;
        }

        ControlOutput {
            command: sent.command,
            diagnostics: Diagnostics {
                position,
                attitude,
                attitude_command: Vec3::new(tilt.roll, tilt.pitch, reference.yaw),
                virtual_control: demand.virtual_control,
            },
        }
    }

    fn reset(&mut self) {
        self.position.reset();
        self.attitude.reset();
        self.filter.reset();
        if let Some(f) = &mut self.feedforward {
            f.reset();
        }
        if let Some(smoother) = &mut self.smoother {
            smoother.reset();
        }
        self.last_time = None;
        self.actuation.reset();
        self.applied_attitude = Vec3::zeros();
        self.plant_saturated = false;
        self.limited = false;
        self.lead_weight = 1.0;
        self.last_heading = None;
    }

    fn set_saturated(&mut self, saturated: bool) {
        self.plant_saturated = saturated;
    }
}

//! The closed loop: plant, controller and scenario stepped together at a fixed period, with the flight
//! envelope watched so that a diverging run stops with a status that says what and when.
//!
//! Each sample `k` holds the state at `t_k = k dt`, the reference, and the command applied over
//! `[t_k, t_k + dt)`. The loop allocates nothing: samples go to a caller's closure.
//!
//! **Measurement.** The controller sees the state through a [`Sensor`] with the configuration's
//! [`SensorNoise`] (zero by default: the true state, bit for bit). The plant, the envelope and the metrics
//! use the true state.
//!
//! **Divergence.** After every plant step the new true state is checked against the [`Envelope`]; a command
//! that is not finite is caught before it reaches the plant. Either stops the run with
//! [`Status::Diverged`] saying what and when; the samples and metrics up to that point are kept, and no
//! non-finite number ever reaches the caller's closure or the metrics.
//!
//! **Cancellation.** [`run_cancellable`] polls a [`Cancel`] flag before every step; once another thread sets
//! it the run stops with [`Status::Cancelled`], keeping what it produced so far ([`run`] never stops so).

use crate::cancel::Cancel;
use crate::controller::{ControlOutput, Controller, LoopDiagnostics};
use crate::error::{self, Error, Result};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::noise::{Sensor, SensorNoise};
use crate::observer::{TanhGains, TrackingDifferentiator};
use crate::plant::Plant;
use crate::scenario::Scenario;
use crate::state::{Disturbance, Reference, State};
use crate::{math, Real, Vec3};

/// Limits beyond which a run counts as diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Envelope {
    /// Largest tilt `acos(cos φ cos θ)` \[rad\].
    pub max_tilt: Real,
    /// Largest speed [m/s].
    pub max_speed: Real,
    /// Largest distance from the reference \[m\].
    pub max_tracking_error: Real,
    /// Longest uninterrupted actuator saturation \[s\].
    pub max_saturation_time: Real,
}

impl Default for Envelope {
    /// Tilt 80°, speed 50 m/s, tracking error 50 m, saturation 2 s.
    fn default() -> Self {
        Self {
            max_tilt: 80.0 * math::PI / 180.0,
            max_speed: 50.0,
            max_tracking_error: 50.0,
            max_saturation_time: 2.0,
        }
    }
}

impl Envelope {
    fn validate(&self) -> Result<()> {
        error::positive("max_tilt", self.max_tilt)?;
        error::positive("max_speed", self.max_speed)?;
        error::positive("max_tracking_error", self.max_tracking_error)?;
        error::positive("max_saturation_time", self.max_saturation_time)?;
        Ok(())
    }
}

/// How to run a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Control and integration period \[s\].
    pub dt: Real,
    /// Overrides the scenario's duration when set \[s\].
    pub duration: Option<Real>,
    /// Divergence limits.
    pub envelope: Envelope,
    /// Gains of the set-point smoother (used when the scenario is a set-point sequence).
    pub setpoint_filter: TanhGains,
    /// Settling band for the settling-time metric \[m\].
    pub settling_band: Real,
    /// Measurement noise the controller sees (zero: exact measurements).
    pub noise: SensorNoise,
}

impl Default for SimConfig {
    /// 1 kHz, the scenario's duration, default envelope, a gentle set-point smoother (`R = 3`: rise time
    /// ≈ 1.5 s), 2 cm settling band, no measurement noise.
    fn default() -> Self {
        Self {
            dt: 1e-3,
            duration: None,
            envelope: Envelope::default(),
            setpoint_filter: TanhGains {
                r: 3.0,
                a1: 1.0,
                a2: 1.0,
                b1: 2.0,
                b2: 2.0,
            },
            settling_band: 0.02,
            noise: SensorNoise::none(),
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Divergence {
    /// The state, the reference, the disturbance or the controller's output (command or diagnostics) stopped
    /// being finite (caught before the plant is stepped with it).
    NonFinite,
    /// Tilt beyond [`Envelope::max_tilt`].
    Tilt,
    /// Speed beyond [`Envelope::max_speed`].
    Speed,
    /// Distance from the reference beyond [`Envelope::max_tracking_error`].
    TrackingError,
    /// Saturated for longer than [`Envelope::max_saturation_time`].
    Saturation,
}

impl Divergence {
    /// Every reason, in documentation order.
    pub const ALL: [Divergence; 5] = [
        Divergence::NonFinite,
        Divergence::Tilt,
        Divergence::Speed,
        Divergence::TrackingError,
        Divergence::Saturation,
    ];

    /// A short name (`"non-finite"`, `"tilt"`, `"speed"`, `"tracking-error"`, `"saturation"`).
    pub fn name(&self) -> &'static str {
        match self {
            Divergence::NonFinite => "non-finite",
            Divergence::Tilt => "tilt",
            Divergence::Speed => "speed",
            Divergence::TrackingError => "tracking-error",
            Divergence::Saturation => "saturation",
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    /// Ran the whole duration.
    Completed,
    /// Left the envelope at time `t` \[s\].
    Diverged {
        /// When.
        t: Real,
        /// What.
        reason: Divergence,
    },
    /// Stopped before the step at time `t` \[s\] because its [`Cancel`] flag was set
    /// ([`run_cancellable`]): the run is incomplete, not finished.
    Cancelled {
        /// The time of the first step not run.
        t: Real,
    },
}

/// One step of the closed loop, handed to the caller's closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time \[s\].
    pub t: Real,
    /// True state at `t`.
    pub state: State,
    /// What the controller measured at `t` (`state` plus the sensor noise; `state` itself without noise).
    pub measured: State,
    /// The scenario's reference at `t` (raw set-points for set-point scenarios).
    pub reference: Reference,
    /// What the controller was given (the smoothed set-points, or `reference` itself).
    pub controller_reference: Reference,
    /// The controller's output, applied over `[t, t + dt)`.
    pub output: ControlOutput,
    /// The disturbance applied over the step.
    pub disturbance: Disturbance,
    /// Whether the actuators saturated during the step.
    pub saturated: bool,
}

/// What a run returns besides its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// How it ended.
    pub status: Status,
    /// Samples produced.
    pub steps: usize,
    /// Metrics over the samples produced.
    pub metrics: Metrics,
}

/// Most steps one run may take: `2^(M−1)` for a mantissa of `M` bits (4.5e15 in `f64`, 8 388 608 in `f32`, a
/// little over 2 h 19 min at 1 kHz). Beyond it the step times `t_k = k dt` are no longer strictly increasing
/// in [`Real`], so the controllers would see zero time steps. Where `usize` is narrower than that (`f64` on a
/// 32-bit microcontroller) it is `usize::MAX − 1`, so that a count [`step_count`] saturated at `usize::MAX`
/// is still rejected.
pub const MAX_STEPS: usize = {
    let bits = Real::MANTISSA_DIGITS - 1;
    if bits < usize::BITS {
        1 << bits
    } else {
        usize::MAX - 1
    }
};

/// Number of samples a run of `duration` at `dt` produces (at least 1; saturates at `usize::MAX` for a
/// ratio that does not fit, which [`steps`] and [`run`] reject).
pub fn step_count(duration: Real, dt: Real) -> usize {
    // math note: the small slack keeps 80 / 1e-3 at 80 000 despite round-off.
    let n = duration / dt - 1e-6;
    let mut k = n as usize;
    if (k as Real) < n {
        k = k.saturating_add(1);
    }
    k.max(1)
}

/// The validated number of samples of a run of `duration` at `dt` (see [`step_count`]).
///
/// # Errors
/// [`Error`] naming `dt` or `duration` when either is not positive and finite, `dt` when it exceeds the
/// duration or when the run would take more than [`MAX_STEPS`] steps.
pub fn steps(duration: Real, dt: Real) -> Result<usize> {
    let dt = error::positive("dt", dt)?;
    let duration = error::positive("duration", duration)?;
    if dt > duration {
        return Err(Error::Inconsistent {
            name: "dt",
            rule: "dt must not exceed the duration",
        });
    }
    let n = step_count(duration, dt);
    if n > MAX_STEPS {
        return Err(Error::OutOfRange {
            name: "dt",
            value: dt,
            rule: "duration / dt must not exceed sim::MAX_STEPS (2^52 steps in f64, 2^23 in f32)",
        });
    }
    Ok(n)
}

/// Runs `scenario` with `controller` on `plant`, calling `on_sample` once per step.
///
/// The plant is reset to the scenario's initial state and the controller reset; the plant must already
/// carry the scenario's true parameters (see [`Scenario::plant_params`]).
///
/// # Errors
/// [`Error`] for a non-positive or non-finite `dt` or duration, more than [`MAX_STEPS`] steps (see [`steps`]),
/// a bad envelope (`max_tilt`, `max_speed`,
/// `max_tracking_error`, `max_saturation_time`), `settling_band`, a set-point filter gain, a noise standard
/// deviation (`noise.position`, …), or an invalid scenario. Once running, the loop cannot fail: divergence is
/// a [`Status`].
pub fn run<P, C, F>(
    plant: &mut P,
    controller: &mut C,
    scenario: &Scenario,
    config: &SimConfig,
    on_sample: F,
) -> Result<Summary>
where
    P: Plant + ?Sized,
    C: Controller + ?Sized,
    F: FnMut(&Sample),
{
    run_cancellable(
        plant,
        controller,
        scenario,
        config,
        &Cancel::new(),
        on_sample,
    )
}

/// [`run`], stopping with [`Status::Cancelled`] before the first step that finds `cancel` set (checked
/// before every step, step 0 included: a flag set beforehand runs no step). The samples and metrics up to
/// that point are kept, as for a divergence; the loop stays infallible and allocation-free.
///
/// # Errors
/// As [`run`].
pub fn run_cancellable<P, C, F>(
    plant: &mut P,
    controller: &mut C,
    scenario: &Scenario,
    config: &SimConfig,
    cancel: &Cancel,
    mut on_sample: F,
) -> Result<Summary>
where
    P: Plant + ?Sized,
    C: Controller + ?Sized,
    F: FnMut(&Sample),
{
    scenario.validate()?;
    let dt = config.dt;
    let duration = config.duration.unwrap_or(scenario.duration);
    let n = steps(duration, dt)?;
    config.envelope.validate()?;
    error::positive("settling_band", config.settling_band)?;
    let mut smoother = SetpointSmoother::new(config.setpoint_filter)?;
    let mut sensor = Sensor::new(config.noise)?;
    // The smoothed reference starts where the vehicle is, so a take-off is a smooth climb, not a step.
    smoother.start(&scenario.initial);

    plant.reset(&scenario.initial);
    controller.reset();
    let mut metrics = MetricsAccumulator::new(
        (duration - scenario.steady_state_window).max(0.0),
        config.settling_band,
    );
    let envelope = config.envelope;
    let mut saturated_since: Option<Real> = None;
    let mut status = Status::Completed;
    let mut steps = 0;
    let mut reference = scenario.trajectory.reference(0.0);

    for k in 0..n {
        let t = k as Real * dt;
        if cancel.is_cancelled() {
            status = Status::Cancelled { t };
            break;
        }
        let diverged = |reason| Status::Diverged { t, reason };
        // step 0's reference is checked here; every later one by the envelope check of the step before
        if k == 0 && !reference_is_finite(&reference) {
            status = diverged(Divergence::NonFinite);
            break;
        }
        let state = plant.state();
        let controller_reference = if scenario.setpoint {
            smoother.step(&reference, dt)
        } else {
            reference
        };
        if !reference_is_finite(&controller_reference) {
            status = diverged(Divergence::NonFinite);
            break;
        }
        let measured = sensor.measure(&state, dt);
        let output = controller.update(t, &measured, &controller_reference);
        let disturbance = scenario.disturbance.at(t);
        // nothing non-finite ever reaches the plant
        if !output_is_finite(&output) || !disturbance_is_finite(&disturbance) {
            status = diverged(Divergence::NonFinite);
            break;
        }
        let info = plant.step(&output.command, &disturbance, dt);
        controller.set_saturated(info.saturated);

        let error = state.position - reference.position;
        let mut attitude_error = state.attitude - output.diagnostics.attitude_command;
        attitude_error.z = math::shortest_angle(attitude_error.z);
        let u = [
            output.command.thrust,
            output.command.torque.x,
            output.command.torque.y,
            output.command.torque.z,
        ];
        metrics.push(t, dt, &error, &attitude_error, &u, info.saturated);
        let sample = Sample {
            t,
            state,
            measured,
            reference,
            controller_reference,
            output,
            disturbance,
            saturated: info.saturated,
        };
        on_sample(&sample);
        steps += 1;

        saturated_since = if info.saturated {
            saturated_since.or(Some(t))
        } else {
            None
        };
        let t_next = (k + 1) as Real * dt;
        reference = scenario.trajectory.reference(t_next);
        if let Some(reason) = check_envelope(
            &envelope,
            &plant.state(),
            &reference,
            saturated_since,
            t_next,
        ) {
            status = Status::Diverged { t: t_next, reason };
            break;
        }
    }
    Ok(Summary {
        status,
        steps,
        metrics: metrics.finish(),
    })
}

/// Set-points smoothed by the tanh tracking differentiator, position and yaw, giving the derivatives a
/// tracking law needs.
struct SetpointSmoother {
    position: TrackingDifferentiator,
    yaw: TrackingDifferentiator,
}

impl SetpointSmoother {
    fn new(gains: TanhGains) -> Result<Self> {
        Ok(Self {
            position: TrackingDifferentiator::new(gains)?,
            yaw: TrackingDifferentiator::new(gains)?,
        })
    }

    fn start(&mut self, initial: &State) {
        self.position.reset_to(initial.position);
        self.yaw.reset_to(Vec3::new(initial.attitude.z, 0.0, 0.0));
    }

    fn step(&mut self, raw: &Reference, dt: Real) -> Reference {
        let (position, velocity, acceleration) = self.position.step(&raw.position, dt);
        // A yaw set-point wraps at ±π (SPEC §2.7): the filter turns to the nearest equivalent angle, not the
        // long way round through 2π; its output may leave (−π, π], which the controllers' wrapped yaw error
        // does not mind.
        let current = self.yaw.output().0.x;
        // (the set-point itself unless it is more than π away: `current + (raw − current)` would round it)
        let mut target = raw.yaw;
        if math::abs(target - current) > math::PI {
            target = current + math::wrap_angle(target - current);
        }
        let (yaw, yaw_rate, yaw_acceleration) = self.yaw.step(&Vec3::new(target, 0.0, 0.0), dt);
        Reference {
            position,
            velocity,
            acceleration,
            yaw: yaw.x,
            yaw_rate: yaw_rate.x,
            yaw_acceleration: yaw_acceleration.x,
        }
    }
}

fn vectors_finite(vs: &[&Vec3]) -> bool {
    vs.iter().all(|v| v.iter().all(|x| x.is_finite()))
}

fn reference_is_finite(r: &Reference) -> bool {
    vectors_finite(&[&r.position, &r.velocity, &r.acceleration])
        && r.yaw.is_finite()
        && r.yaw_rate.is_finite()
        && r.yaw_acceleration.is_finite()
}

fn disturbance_is_finite(d: &Disturbance) -> bool {
    vectors_finite(&[&d.linear, &d.angular])
}

/// The command and every diagnostic: a controller whose internal terms overflow while its command stays
/// finite (clamped, say) is caught too.
fn output_is_finite(o: &ControlOutput) -> bool {
    let d = &o.diagnostics;
    let loop_finite = |l: &LoopDiagnostics| {
        vectors_finite(&[
            &l.error,
            &l.s,
            &l.equivalent,
            &l.switching,
            &l.nn_estimate,
            &l.observer_estimate,
            &l.eta_hat,
            &l.output,
        ])
    };
    o.command.is_finite()
        && loop_finite(&d.position)
        && loop_finite(&d.attitude)
        && vectors_finite(&[&d.attitude_command, &d.virtual_control])
}

fn check_envelope(
    envelope: &Envelope,
    state: &State,
    reference: &Reference,
    saturated_since: Option<Real>,
    t: Real,
) -> Option<Divergence> {
    if !state.is_finite() || !reference_is_finite(reference) {
        return Some(Divergence::NonFinite);
    }
    let cos_tilt = math::cos(state.attitude.x) * math::cos(state.attitude.y);
    if cos_tilt < math::cos(envelope.max_tilt) {
        return Some(Divergence::Tilt);
    }
    if math::norm3(&state.velocity) > envelope.max_speed {
        return Some(Divergence::Speed);
    }
    if math::norm3(&(state.position - reference.position)) > envelope.max_tracking_error {
        return Some(Divergence::TrackingError);
    }
    match saturated_since {
        Some(t0) if t - t0 > envelope.max_saturation_time => Some(Divergence::Saturation),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_is_robust_to_round_off() {
        assert_eq!(step_count(80.0, 1e-3), 80_000);
        assert_eq!(step_count(1.0, 0.3), 4);
        assert_eq!(step_count(0.9, 0.3), 3);
    }

    #[test]
    fn absurd_step_counts_saturate_and_are_rejected() {
        assert_eq!(step_count(1.0, Real::MIN_POSITIVE), usize::MAX);
        assert_eq!(
            steps(1.0, Real::MIN_POSITIVE).unwrap_err().parameter(),
            "dt"
        );
        // the last run length that keeps t_k strictly increasing is allowed, one step more is not
        let dt = 1.0 / MAX_STEPS as Real;
        assert_eq!(steps(1.0, dt).unwrap(), MAX_STEPS);
        assert!(steps(1.0 + 4.0 * dt, dt).is_err());
        assert_eq!(steps(0.0, 1e-3).unwrap_err().parameter(), "duration");
        assert_eq!(steps(1.0, -1e-3).unwrap_err().parameter(), "dt");
    }
}

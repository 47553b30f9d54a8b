//! Divergence is loud and exact: every [`Divergence`] reason stops a run with the right time, the samples
//! up to that point are all finite and inside the envelope, and the state the run stopped at breaks the
//! stated limit. Never a silent NaN.
//!
//! The precise cases use a test-double controller that sends a fixed command, so the time of each limit
//! crossing is known in closed form; the realistic cases fly NN-NFTSMC with absurd gains.

use nnftsmc_core::controller::{ControlOutput, Controller};
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::plant::{EulerPlant, RigidBodyPlant};
use nnftsmc_core::scenario::{self, DisturbanceProfile, Scenario};
use nnftsmc_core::sim::{self, Divergence, Envelope, Sample, SimConfig, Status, Summary};
use nnftsmc_core::trajectory::{Segment, Signal, Trajectory};
use nnftsmc_core::{
    math, Command, DisturbanceKind, Plant, QuadrotorParams, Real, Reference, State, Tunable, Vec3,
};

/// Sends `command` whatever it is told (and NaN torque from `nan_from` on, when set).
struct Fixed {
    command: Command,
    nan_from: Option<Real>,
}

impl Controller for Fixed {
    fn name(&self) -> &'static str {
        "fixed"
    }
    fn update(&mut self, t: Real, _state: &State, _reference: &Reference) -> ControlOutput {
        let mut command = self.command;
        if self.nan_from.is_some_and(|t0| t >= t0) {
            command.torque.x = Real::NAN;
        }
        ControlOutput {
            command,
            ..ControlOutput::default()
        }
    }
    fn reset(&mut self) {}
}

fn hover(params: &QuadrotorParams) -> Fixed {
    Fixed {
        command: Command {
            thrust: params.hover_thrust(),
            torque: Vec3::zeros(),
        },
        nan_from: None,
    }
}

/// Hover at the origin for 10 s, no disturbance, the true plant exact.
fn still(disturbance: DisturbanceProfile) -> Scenario {
    let mut s = scenario::paper(1).unwrap();
    s.duration = 10.0;
    s.mass_error = 0.0;
    s.inertia_error = Vec3::zeros();
    s.initial = State::default();
    s.trajectory = Trajectory::hold(Vec3::zeros(), 0.0);
    s.setpoint = false;
    s.steady_state_window = 1.0;
    s.disturbance = disturbance;
    s
}

fn acceleration(linear: [Real; 3], angular: [Real; 3]) -> DisturbanceProfile {
    DisturbanceProfile {
        kind: DisturbanceKind::Acceleration,
        linear: linear.map(Signal::constant),
        angular: angular.map(Signal::constant),
    }
}

fn tilt(s: &State) -> Real {
    let c = math::cos(s.attitude.x) * math::cos(s.attitude.y);
    math::atan2(math::sqrt((1.0 - c * c).max(0.0)), c)
}

struct Flight {
    summary: Summary,
    samples: Vec<Sample>,
    end: State,
}

fn fly(
    plant: &mut impl Plant,
    controller: &mut impl Controller,
    scenario: &Scenario,
    config: &SimConfig,
) -> Flight {
    let mut samples = Vec::new();
    let summary = sim::run(plant, controller, scenario, config, |s| samples.push(*s)).unwrap();
    Flight {
        summary,
        samples,
        end: plant.state(),
    }
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The invariants every diverged run keeps; returns the time and reason.
fn check(f: &Flight, scenario: &Scenario, config: &SimConfig) -> (Real, Divergence) {
    let Status::Diverged { t, reason } = f.summary.status else {
        panic!("expected a divergence, got {:?}", f.summary.status);
    };
    let dt = config.dt;
    let e = &config.envelope;
    assert_eq!(f.samples.len(), f.summary.steps);
    // the run stops at the first time it finds a problem: t = (number of samples) · dt
    assert!(
        (t - f.summary.steps as Real * dt).abs() < 1e-3 * dt + 1e-6 * t,
        "t = {t}, steps = {}",
        f.summary.steps
    );
    // the data up to that point is all there, finite, and (after the initial state) inside the envelope
    for (k, s) in f.samples.iter().enumerate() {
        assert!((s.t - k as Real * dt).abs() <= 1e-6 * (1.0 + s.t));
        assert!(s.state.is_finite() && s.output.command.is_finite());
        assert!(
            finite(&s.output.diagnostics.position.s) && finite(&s.output.diagnostics.attitude.s)
        );
        if k > 0 {
            assert!(tilt(&s.state) <= e.max_tilt + 1e-4, "sample {k}");
            assert!(math::norm3(&s.state.velocity) <= e.max_speed);
            assert!(
                math::norm3(&(s.state.position - s.reference.position)) <= e.max_tracking_error
            );
        }
    }
    let m = &f.summary.metrics;
    assert!(m.rmse_norm.is_finite() && m.max_error.iter().all(|x| x.is_finite()));
    assert!(m.effort.iter().chain(&m.chattering).all(|x| x.is_finite()));
    // and the state it stopped at breaks the limit the reason names
    let reference = scenario.trajectory.reference(t);
    match reason {
        Divergence::Tilt => assert!(tilt(&f.end) > e.max_tilt),
        Divergence::Speed => assert!(math::norm3(&f.end.velocity) > e.max_speed),
        Divergence::TrackingError => {
            assert!(math::norm3(&(f.end.position - reference.position)) > e.max_tracking_error)
        }
        Divergence::Saturation => {
            let run = (e.max_saturation_time / dt) as usize;
            assert!(f.samples.len() > run);
            assert!(f.samples[f.samples.len() - run..]
                .iter()
                .all(|s| s.saturated));
        }
        Divergence::NonFinite => {}
    }
    (t, reason)
}

#[test]
fn tilt_fires_when_the_tilt_passes_the_limit() {
    // roll acceleration 1 rad/s² with no torque against the friction c φ̇² (c = Kfa/Ix):
    // φ = ln(cosh(√c t))/c, which reaches the limit φ_max at t = acosh(exp(c φ_max))/√c ≈ 1.73 s
    let params = QuadrotorParams::default();
    let scenario = still(acceleration([0.0; 3], [1.0, 0.0, 0.0]));
    let config = SimConfig::default();
    let f = fly(
        &mut EulerPlant::new(params).unwrap(),
        &mut hover(&params),
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::Tilt);
    let c = params.angular_drag_quadratic.x / params.inertia.x;
    let x = math::exp(c * config.envelope.max_tilt);
    let closed_form = math::ln(x + math::sqrt(x * x - 1.0)) / math::sqrt(c);
    assert!(
        (t - closed_form).abs() < 2.0 * config.dt,
        "t = {t}, closed form {closed_form}"
    );
}

#[test]
fn speed_fires_when_the_speed_passes_the_limit() {
    // 10 m/s² along x (the hover thrust cancels gravity): 5 m/s at t = 0.5 s
    let params = QuadrotorParams::default();
    let scenario = still(acceleration([10.0, 0.0, 0.0], [0.0; 3]));
    let config = SimConfig {
        envelope: Envelope {
            max_speed: 5.0,
            ..Envelope::default()
        },
        ..SimConfig::default()
    };
    let f = fly(
        &mut EulerPlant::new(params).unwrap(),
        &mut hover(&params),
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::Speed);
    assert!((t - 0.5).abs() < 0.01, "t = {t}");
}

#[test]
fn tracking_error_fires_when_the_error_passes_the_limit() {
    // 1 m/s² along y: 0.5 m off at t = 1 s
    let params = QuadrotorParams::default();
    let scenario = still(acceleration([0.0, 1.0, 0.0], [0.0; 3]));
    let config = SimConfig {
        envelope: Envelope {
            max_tracking_error: 0.5,
            ..Envelope::default()
        },
        ..SimConfig::default()
    };
    let f = fly(
        &mut EulerPlant::new(params).unwrap(),
        &mut hover(&params),
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::TrackingError);
    assert!((t - 1.0).abs() < 0.01, "t = {t}");
}

#[test]
fn saturation_fires_after_the_allowed_time() {
    // ten times the hover thrust is beyond the rotors (three times): saturated from the first step, so the
    // run stops one step after 0.5 s of saturation
    let params = QuadrotorParams::default();
    let scenario = still(DisturbanceProfile::default());
    let config = SimConfig {
        envelope: Envelope {
            max_saturation_time: 0.5,
            ..Envelope::default()
        },
        ..SimConfig::default()
    };
    let mut c = Fixed {
        command: Command {
            thrust: 10.0 * params.hover_thrust(),
            torque: Vec3::zeros(),
        },
        nan_from: None,
    };
    let f = fly(
        &mut RigidBodyPlant::new(params).unwrap(),
        &mut c,
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::Saturation);
    assert!((t - (0.5 + config.dt)).abs() < 1e-2 * config.dt, "t = {t}");
    assert!(f.samples.iter().all(|s| s.saturated));
}

#[test]
fn a_non_finite_command_never_reaches_the_plant() {
    let params = QuadrotorParams::default();
    let scenario = still(DisturbanceProfile::default());
    let config = SimConfig::default();
    let mut c = Fixed {
        nan_from: Some(0.25),
        ..hover(&params)
    };
    let f = fly(
        &mut EulerPlant::new(params).unwrap(),
        &mut c,
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::NonFinite);
    assert!((t - 0.25).abs() < 1e-2 * config.dt, "t = {t}");
    assert!(
        f.end.is_finite(),
        "the plant was stepped with NaN: {:?}",
        f.end
    );
}

/// 0 until 0.5 s, then `exp(10⁶ (t − 0.5))`: 1 at 0.5 s, infinite from the next millisecond on.
fn blow_up() -> Signal {
    Signal::new(&[
        Segment::constant(0.0, 0.0),
        Segment::exponential(0.5, 1.0, 1e6, -0.5e6),
    ])
    .unwrap()
}

/// The first `k dt` at which `f` is not finite.
fn first_non_finite(dt: Real, f: impl Fn(Real) -> bool) -> Real {
    (0..).map(|k| k as Real * dt).find(|&t| !f(t)).unwrap()
}

#[test]
fn an_overflowing_disturbance_stops_the_run_before_it_reaches_the_plant() {
    let params = QuadrotorParams::default();
    let mut d = acceleration([0.0; 3], [0.0; 3]);
    d.linear[0] = blow_up();
    let scenario = still(d);
    let config = SimConfig::default();
    let f = fly(
        &mut EulerPlant::new(params).unwrap(),
        &mut hover(&params),
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::NonFinite);
    let first = first_non_finite(config.dt, |t| {
        scenario.disturbance.at(t).linear.x.is_finite()
    });
    assert!(first > 0.5 && first < 0.51);
    assert!(
        (t - first).abs() < 1e-2 * config.dt,
        "t = {t}, first = {first}"
    );
    assert!(
        f.end.is_finite(),
        "the plant was stepped with it: {:?}",
        f.end
    );
}

#[test]
fn an_overflowing_reference_stops_the_run_before_the_controller_sees_it() {
    let params = QuadrotorParams::default();
    let mut scenario = still(DisturbanceProfile::default());
    scenario.trajectory.z = blow_up();
    let config = SimConfig::default();
    let f = fly(
        &mut EulerPlant::new(params).unwrap(),
        &mut hover(&params),
        &scenario,
        &config,
    );
    let (t, reason) = check(&f, &scenario, &config);
    assert_eq!(reason, Divergence::NonFinite);
    let first = first_non_finite(config.dt, |t| {
        let r = scenario.trajectory.reference(t);
        r.position.z.is_finite() && r.velocity.z.is_finite() && r.acceleration.z.is_finite()
    });
    assert!(
        (t - first).abs() < 1e-2 * config.dt,
        "t = {t}, first = {first}"
    );
    assert!(f
        .samples
        .iter()
        .all(|s| s.controller_reference.position.z.is_finite()));
}

fn absurd(key: &str, value: Real) -> NnNftsmc {
    let mut g = NnNftsmcGains::default();
    g.set(key, &[value]).unwrap();
    NnNftsmc::new(&QuadrotorParams::default(), &g).unwrap()
}

#[test]
fn nn_nftsmc_with_absurd_gains_diverges_loudly() {
    // K1 dt = 1000 makes the discrete attitude loop unstable; R dt = 5 the position observer; both are
    // accepted by validation (they are positive) and must end as a reported divergence, not as NaN.
    let scenario = scenario::paper(3).unwrap();
    let nominal = QuadrotorParams::default();
    let config = SimConfig::default();
    for (key, value) in [("attitude.k1", 1e6), ("position.observer.r", 5000.0)] {
        let mut plant = EulerPlant::new(scenario.plant_params(&nominal).unwrap()).unwrap();
        let f = fly(&mut plant, &mut absurd(key, value), &scenario, &config);
        let (t, reason) = check(&f, &scenario, &config);
        eprintln!("{key} = {value}: {} at {t} s", reason.name());
        assert!(t < 20.0, "{key}: diverged only at {t}");
    }
}

//! Shared checks of the baseline tests (`tests/baseline_*.rs`): the hover-and-step flight and the seed's
//! three scenarios on the Euler-angle plant with Set A nominal parameters, and the gains' validation and
//! keys.
#![allow(dead_code)]

use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::scenario::{self, DisturbanceProfile, Scenario};
use nnftsmc_core::sim::{self, SimConfig, Status, Summary};
use nnftsmc_core::trajectory::{Segment, Signal, Trajectory};
use nnftsmc_core::{Controller, Error, QuadrotorParams, Real, State, Tunable, Uncertainty, Vec3};

/// Where the quadrotor hovers before the step [m].
pub const START: [Real; 3] = [1.0, -1.0, 2.0];
/// The set-point step on x, y, z [m] and on yaw [rad].
pub const STEP: Real = 0.5;
pub const YAW_STEP: Real = 0.3;
/// When the step happens and how long the flight lasts [s].
pub const STEP_TIME: Real = 2.0;
pub const DURATION: Real = 12.0;

/// What the hover-and-step flight measured.
#[derive(Debug, Clone, Copy)]
pub struct StepFlight {
    pub summary: Summary,
    /// Largest position error norm while hovering, before the step [m].
    pub hover_error: Real,
    /// Largest position error norm over the last 2 s [m].
    pub final_error: Real,
    /// Largest |yaw error| over the last 2 s [rad].
    pub final_yaw_error: Real,
    /// Last time after the step at which the position error norm exceeded 2 cm [s after the step].
    pub settling_time: Real,
    /// Largest tilt `acos(cos φ cos θ)` [rad].
    pub max_tilt: Real,
}

fn step_signal(before: Real, after: Real) -> Signal {
    Signal::new(&[
        Segment::constant(0.0, before),
        Segment::constant(STEP_TIME, after),
    ])
    .unwrap()
}

/// Hovering at [`START`] (the true plant is the nominal one, no disturbance), the set-point steps by
/// [`STEP`] on x, y, z and [`YAW_STEP`] on yaw at [`STEP_TIME`]; the runner smooths the step with its
/// set-point filter (the same for every controller; rise time ≈ 1.5 s).
pub fn hover_and_step(controller: &mut dyn Controller) -> StepFlight {
    let start = Vec3::from(START);
    let scenario = Scenario {
        duration: DURATION,
        mass_error: 0.0,
        inertia_error: Vec3::zeros(),
        initial: State {
            position: start,
            ..State::default()
        },
        trajectory: Trajectory {
            x: step_signal(start.x, start.x + STEP),
            y: step_signal(start.y, start.y + STEP),
            z: step_signal(start.z, start.z + STEP),
            yaw: step_signal(0.0, YAW_STEP),
        },
        disturbance: DisturbanceProfile::default(),
        setpoint: true,
        steady_state_window: 2.0,
        uncertainty: Uncertainty::default(),
    };
    let mut plant = EulerPlant::new(QuadrotorParams::default()).unwrap();
    let (mut hover_error, mut final_error, mut final_yaw_error): (Real, Real, Real) =
        (0.0, 0.0, 0.0);
    let (mut settled_after, mut max_tilt): (Real, Real) = (0.0, 0.0);
    let summary = sim::run(
        &mut plant,
        controller,
        &scenario,
        &SimConfig::default(),
        |s| {
            let e = (s.state.position - s.reference.position).norm();
            if s.t < STEP_TIME {
                hover_error = hover_error.max(e);
            } else if e > 0.02 {
                settled_after = s.t - STEP_TIME;
            }
            if s.t >= DURATION - 2.0 {
                final_error = final_error.max(e);
                final_yaw_error = final_yaw_error.max((s.state.attitude.z - s.reference.yaw).abs());
            }
            max_tilt = max_tilt.max((s.state.attitude.x.cos() * s.state.attitude.y.cos()).acos());
        },
    )
    .unwrap();
    StepFlight {
        summary,
        hover_error,
        final_error,
        final_yaw_error,
        settling_time: settled_after,
        max_tilt,
    }
}

/// The hover-and-step requirements every baseline must meet, flown by `controller` (whose name is `name`):
/// the run completes, hover is held to 1 mm before the step, the error norm stays inside a 2 cm band from
/// 6 s after the step on, and ends (last 2 s) within 1 cm and 0.01 rad of yaw, never tilting past 50°.
pub fn assert_hover_and_step(controller: &mut dyn Controller, name: &str) {
    assert_eq!(controller.name(), name);
    let f = hover_and_step(controller);
    println!("{name} hover-and-step: {f:?}");
    assert_eq!(f.summary.status, Status::Completed, "{name}: {f:?}");
    assert!(
        f.hover_error < 1e-3,
        "{name}: hover error {}",
        f.hover_error
    );
    assert!(
        f.settling_time < 6.0,
        "{name}: settles {} s after the step",
        f.settling_time
    );
    assert!(
        f.final_error < 0.01,
        "{name}: final error {}",
        f.final_error
    );
    assert!(
        f.final_yaw_error < 0.01,
        "{name}: final yaw error {}",
        f.final_yaw_error
    );
    assert!(
        f.max_tilt < 50.0 * nnftsmc_core::math::PI / 180.0,
        "{name}: tilt {}",
        f.max_tilt
    );
}

/// Runs `controller` on the seed's simulation `n` (Euler plant, true parameters per the scenario).
pub fn paper(controller: &mut dyn Controller, n: u8) -> Summary {
    let nominal = QuadrotorParams::default();
    let sc = scenario::paper(n).unwrap();
    let mut plant = EulerPlant::new(sc.plant_params(&nominal).unwrap()).unwrap();
    sim::run(&mut plant, controller, &sc, &SimConfig::default(), |_| {}).unwrap()
}

/// Runs the three scenarios, prints their figures, asserts each completes with finite metrics.
pub fn assert_paper_scenarios_complete(controller: &mut dyn Controller) -> [Summary; 3] {
    [1, 2, 3].map(|n| {
        let s = paper(controller, n);
        let m = s.metrics;
        println!(
            "{} sim {n}: {:?}, RMSE {:?} (norm {:.4}) m, steady-state RMS {:?} (norm {:.2e}) m",
            controller.name(),
            s.status,
            m.rmse.as_slice(),
            m.rmse_norm,
            m.steady_state_rms.as_slice(),
            m.steady_state_rms_norm
        );
        assert_eq!(s.status, Status::Completed, "{} sim {n}", controller.name());
        assert!(m.rmse_norm.is_finite() && m.steady_state_rms_norm.is_finite());
        s
    })
}

/// Each `(key, value)` set on the default gains `G` breaks a rule that both `validate` and the
/// constructor `build` (Set A nominal parameters) name by that key.
pub fn assert_invalid_gains_name_the_key<G: Tunable + Default, C>(
    cases: &[(&str, &[Real])],
    validate: impl Fn(&G) -> Result<(), Error>,
    build: impl Fn(&QuadrotorParams, &G) -> Result<C, Error>,
) {
    for &(key, value) in cases {
        let mut g = G::default();
        g.set(key, value).unwrap();
        assert_eq!(validate(&g).unwrap_err().parameter(), key, "{key}");
        let e = build(&QuadrotorParams::default(), &g).err().expect(key);
        assert_eq!(e.parameter(), key, "{key}");
    }
}

/// The constructor `build` refuses a vehicle of negative mass, naming `"mass"`.
pub fn assert_bad_vehicle_is_named<C>(build: impl Fn(&QuadrotorParams) -> Result<C, Error>) {
    let p = QuadrotorParams {
        mass: -1.0,
        ..QuadrotorParams::default()
    };
    assert_eq!(build(&p).err().expect("mass").parameter(), "mass");
}

/// Reading every key of the default gains `G` and setting it back leaves them the default.
pub fn assert_keys_round_trip<G: Tunable + Default + PartialEq + core::fmt::Debug>() {
    let mut g = G::default();
    let mut out = [0.0; 3];
    for &key in g.keys() {
        let n = g.get(key, &mut out).expect(key);
        let value = out;
        g.set(key, &value[..n]).unwrap();
    }
    assert_eq!(g, G::default());
}

/// The per-channel gain `key` of `G` takes three values and reads them back.
pub fn assert_per_channel_key<G: Tunable + Default>(key: &str) {
    let mut g = G::default();
    let mut out = [0.0; 3];
    g.set(key, &[10.0, 20.0, 5.0]).unwrap();
    assert_eq!(g.get(key, &mut out), Some(3), "{key}");
    assert_eq!(out, [10.0, 20.0, 5.0], "{key}");
}

/// `G` has none of `keys`: setting one is `Error::Unknown` (a gain), reading one finds nothing.
pub fn assert_unknown_keys<G: Tunable + Default>(keys: &[&str]) {
    let mut g = G::default();
    let mut out = [0.0; 3];
    for &key in keys {
        assert_eq!(
            g.set(key, &[1.0]),
            Err(Error::Unknown { name: "gain" }),
            "{key}"
        );
        assert_eq!(g.get(key, &mut out), None, "{key}");
    }
}

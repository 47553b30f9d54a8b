//! Sensor noise in the closed loop: zero noise is the noise-free loop bit for bit, a seed fixes a noisy run
//! bit for bit, the controller sees the noise while the metrics see the true state, and NN-NFTSMC keeps the
//! true error of sim 3 below the position noise itself.

use nnftsmc_core::montecarlo::Perturbation;
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::noise::SensorNoise;
use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{self, Sample, SimConfig, Status, Summary};
use nnftsmc_core::{math, Command, Controller, Plant, QuadrotorParams, Real, State};

fn controller() -> NnNftsmc {
    NnNftsmc::new(&QuadrotorParams::default(), &NnNftsmcGains::default()).unwrap()
}

fn plant(scenario: &Scenario) -> EulerPlant {
    EulerPlant::new(scenario.plant_params(&QuadrotorParams::default()).unwrap()).unwrap()
}

fn fly(scenario: &Scenario, config: &SimConfig) -> (Summary, Vec<Sample>) {
    let mut samples = Vec::new();
    let summary = sim::run(
        &mut plant(scenario),
        &mut controller(),
        scenario,
        config,
        |s| samples.push(*s),
    )
    .unwrap();
    (summary, samples)
}

fn noise(seed: u64) -> SensorNoise {
    Perturbation::default().noise.with_seed(seed)
}

fn short_sim3() -> (Scenario, SimConfig) {
    let scenario = scenario::paper(3).unwrap();
    let config = SimConfig {
        duration: Some(3.0),
        ..SimConfig::default()
    };
    (scenario, config)
}

#[test]
fn zero_noise_is_the_noise_free_loop_bit_for_bit() {
    let (scenario, config) = short_sim3();
    let config = SimConfig {
        noise: SensorNoise::none().with_seed(12_345),
        ..config
    };
    let (_, samples) = fly(&scenario, &config);
    // the loop written out by hand, the controller fed the true state
    let (mut p, mut c) = (plant(&scenario), controller());
    p.reset(&scenario.initial);
    c.reset();
    let mut states: Vec<State> = Vec::new();
    let mut commands: Vec<Command> = Vec::new();
    for k in 0..samples.len() {
        let t = k as Real * config.dt;
        let state = p.state();
        let out = c.update(t, &state, &scenario.trajectory.reference(t));
        p.step(&out.command, &scenario.disturbance.at(t), config.dt);
        states.push(state);
        commands.push(out.command);
    }
    assert_eq!(samples.len(), 3000);
    for (k, s) in samples.iter().enumerate() {
        assert_eq!(s.measured, s.state, "step {k}");
        assert_eq!(s.state, states[k], "step {k}");
        assert_eq!(s.output.command, commands[k], "step {k}");
    }
}

#[test]
fn a_seed_fixes_a_noisy_run_bit_for_bit() {
    let (scenario, config) = short_sim3();
    let run = |seed| {
        fly(
            &scenario,
            &SimConfig {
                noise: noise(seed),
                ..config
            },
        )
    };
    let (sa, a) = run(1);
    let (sb, b) = run(1);
    let (_, c) = run(2);
    assert_eq!(sa, sb);
    assert!(a == b, "same seed, different samples");
    let differ = a
        .iter()
        .zip(&c)
        .filter(|(x, y)| x.measured != y.measured)
        .count();
    // every step after the first draws new noise
    assert_eq!(differ, a.len());
}

#[test]
fn the_controller_sees_the_noise_and_the_metrics_the_true_state() {
    let (scenario, config) = short_sim3();
    let n = noise(3);
    let (summary, samples) = fly(&scenario, &SimConfig { noise: n, ..config });
    // the measurement error has the configured standard deviation on every channel
    let std = |f: fn(&Sample) -> [Real; 3]| {
        let sq: Real = samples.iter().flat_map(f).map(|x| x * x).sum();
        math::sqrt(sq / (3 * samples.len()) as Real)
    };
    let measured = [
        (
            std(|s| (s.measured.position - s.state.position).into()),
            n.position,
        ),
        (
            std(|s| (s.measured.velocity - s.state.velocity).into()),
            n.velocity,
        ),
        (
            std(|s| (s.measured.attitude - s.state.attitude).into()),
            n.attitude,
        ),
        (
            std(|s| (s.measured.attitude_rate - s.state.attitude_rate).into()),
            n.attitude_rate,
        ),
    ];
    // 9000 samples per quantity: the standard error of a standard deviation is σ/√(2n) ≈ 0.75 %
    for (got, want) in measured {
        assert!((got - want).abs() < 0.04 * want, "std {got} vs {want}");
    }
    // the metrics are computed from the true state
    let sq: Real = samples
        .iter()
        .map(|s| (s.state.position - s.reference.position).norm_squared())
        .sum();
    let rmse = math::sqrt(sq / samples.len() as Real);
    assert!((summary.metrics.rmse_norm - rmse).abs() < 1e-4 * rmse);
}

#[test]
fn nn_nftsmc_keeps_the_true_error_of_sim3_below_the_position_noise() {
    let scenario = scenario::paper(3).unwrap();
    let n = noise(4);
    let (summary, _) = fly(
        &scenario,
        &SimConfig {
            noise: n,
            ..SimConfig::default()
        },
    );
    eprintln!(
        "sim 3 with noise {n:?}: {:?}, steady-state RMS {:.3e} m, max error {:?}",
        summary.status, summary.metrics.steady_state_rms_norm, summary.metrics.max_error
    );
    assert_eq!(summary.status, Status::Completed);
    assert!(summary.metrics.steady_state_rms_norm < n.position);
}

#[test]
fn bad_noise_is_a_named_error() {
    let (scenario, config) = short_sim3();
    let mut n = noise(0);
    n.attitude = -1e-3;
    let err = sim::run(
        &mut plant(&scenario),
        &mut controller(),
        &scenario,
        &SimConfig { noise: n, ..config },
        |_| {},
    )
    .unwrap_err();
    assert_eq!(err.parameter(), "noise.attitude");
}

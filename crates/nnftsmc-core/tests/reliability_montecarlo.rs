//! The Monte Carlo study in small: a study is reproducible bit for bit from its seed, every controller flies
//! the same draws, and NN-NFTSMC converges on every one of a few draws of perturbed sim 3 (±30 % mass and
//! inertia, disturbance amplitudes and phases, sensor noise). The full study (1000 runs per controller) is
//! `examples/monte_carlo.rs`; its results are in `docs/RELIABILITY.md`.

use nnftsmc_core::montecarlo::{self, Perturbation, RunResult, CONVERGENCE_THRESHOLD};
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{AnyGains, ControllerKind};
use nnftsmc_core::scenario;
use nnftsmc_core::sim::{SimConfig, Status, Summary};
use nnftsmc_core::{QuadrotorParams, Real};

const RUNS: usize = 4;

fn study(kind: ControllerKind, seed: u64) -> [RunResult; RUNS] {
    let mut results = [RunResult {
        seed: 0,
        status: Status::Completed,
        steps: 0,
        metrics: Default::default(),
    }; RUNS];
    montecarlo::run_study(
        &QuadrotorParams::default(),
        PlantModel::Paper,
        &AnyGains::default_for(kind),
        &scenario::paper(3).unwrap(),
        &Perturbation::default(),
        &SimConfig::default(),
        seed,
        &mut results,
    )
    .unwrap();
    results
}

/// Equal bit for bit (not just `==`, which also calls `0.0 == -0.0` equal).
fn same_bits(x: &RunResult, y: &RunResult) -> bool {
    let (m, n) = (&x.metrics, &y.metrics);
    m.rmse_norm.to_bits() == n.rmse_norm.to_bits()
        && m.steady_state_rms_norm.to_bits() == n.steady_state_rms_norm.to_bits()
        && m.effort
            .iter()
            .zip(&n.effort)
            .all(|(a, b)| a.to_bits() == b.to_bits())
        && m.max_error
            .iter()
            .zip(&n.max_error)
            .all(|(a, b)| a.to_bits() == b.to_bits())
}

#[test]
fn a_study_is_reproducible_bit_for_bit_and_nn_nftsmc_converges_on_every_draw() {
    let a = study(ControllerKind::NnNftsmc, 99);
    let b = study(ControllerKind::NnNftsmc, 99);
    assert_eq!(a, b);
    assert!(a.iter().zip(&b).all(|(x, y)| same_bits(x, y)));
    for (i, r) in a.iter().enumerate() {
        eprintln!(
            "run {i} (seed {}): {:?}, steady-state RMS {:.3e} m",
            r.seed, r.status, r.metrics.steady_state_rms_norm
        );
        assert_eq!(r.seed, montecarlo::run_seed(99, i));
        assert!(r.converged(CONVERGENCE_THRESHOLD), "run {i}: {r:?}");
    }
    let mut scratch = [0.0; RUNS];
    let s = montecarlo::summarize(&a, CONVERGENCE_THRESHOLD, &mut scratch).unwrap();
    assert_eq!((s.runs, s.completed, s.converged), (RUNS, RUNS, RUNS));
    assert!(s.steady_state_rms.unwrap().max < CONVERGENCE_THRESHOLD);
}

#[test]
fn another_seed_gives_other_draws_and_other_results() {
    let a = study(ControllerKind::NnNftsmc, 99);
    let c = study(ControllerKind::NnNftsmc, 1_000);
    for (x, y) in a.iter().zip(&c) {
        assert_ne!(x.metrics.rmse_norm, y.metrics.rmse_norm);
    }
}

#[test]
fn every_controller_flies_the_same_draws() {
    // the draw depends only on the base scenario, the perturbation and the seed, never on the controller
    let base = scenario::paper(3).unwrap();
    let p = Perturbation::default();
    let d = p.draw(&base, 5).unwrap();
    let nominal = QuadrotorParams::default();
    let config = SimConfig {
        duration: Some(2.0),
        ..SimConfig::default()
    };
    for &kind in ControllerKind::ALL {
        assert_eq!(p.draw(&base, 5).unwrap(), d);
        let gains = AnyGains::default_for(kind);
        let r1 = montecarlo::run_draw(&nominal, PlantModel::Paper, &gains, &d, &config).unwrap();
        let r2 = montecarlo::run_draw(&nominal, PlantModel::Paper, &gains, &d, &config).unwrap();
        assert_eq!(r1, r2, "{}", kind.name());
        assert_eq!(r1.steps, 2000, "{}: {:?}", kind.name(), r1.status);
    }
    let m: Real = d.scenario.mass_error;
    assert!(m.abs() <= 0.3 && m != base.mass_error);
}

/// A study through the batch runner — its draws cut into two consecutive batches under one watch, as the
/// Python binding runs it — gives `run_study`'s results bit for bit, whatever the thread count, and the
/// watch counts the runs of both batches.
#[test]
fn a_study_in_batches_under_one_watch_is_run_study() {
    use nnftsmc_core::batch::{self, Watch};
    let (nominal, kind) = (QuadrotorParams::default(), ControllerKind::NnNftsmc);
    let gains = AnyGains::default_for(kind);
    let base = scenario::paper(3).unwrap();
    let p = Perturbation::default();
    let config = SimConfig {
        duration: Some(1.0),
        ..SimConfig::default()
    };
    let mut expected = [RunResult {
        seed: 0,
        status: Status::Completed,
        steps: 0,
        metrics: Default::default(),
    }; RUNS];
    montecarlo::run_study(
        &nominal,
        PlantModel::Paper,
        &gains,
        &base,
        &p,
        &config,
        7,
        &mut expected,
    )
    .unwrap();
    let draws: Vec<_> = (0..RUNS)
        .map(|i| p.draw(&base, montecarlo::run_seed(7, i)).unwrap())
        .collect();
    let configs: Vec<_> = draws.iter().map(|d| d.config(&config)).collect();
    let jobs: Vec<_> = draws
        .iter()
        .zip(&configs)
        .map(|(d, c)| d.job(&nominal, PlantModel::Paper, &gains, c))
        .collect();
    let blank = Summary {
        status: Status::Completed,
        steps: 0,
        metrics: Default::default(),
    };
    let watch = Watch::new();
    let mut summaries = vec![blank; RUNS];
    let (first, second) = summaries.split_at_mut(RUNS / 2);
    batch::run_watched(&jobs[..RUNS / 2], first, None, &watch).unwrap();
    assert_eq!(watch.done(), RUNS / 2);
    batch::run_watched(&jobs[RUNS / 2..], second, None, &watch).unwrap();
    assert_eq!(watch.done(), RUNS);
    let got: Vec<_> = summaries
        .iter()
        .zip(&draws)
        .map(|(s, d)| RunResult::new(d.seed, s))
        .collect();
    assert!(got.iter().zip(&expected).all(|(x, y)| same_bits(x, y)));
    assert_eq!(got[..], expected[..]);
    #[cfg(feature = "parallel")]
    for threads in [1, 2] {
        let watch = Watch::new();
        let mut summaries = vec![blank; RUNS];
        let (first, second) = summaries.split_at_mut(1);
        batch::run_parallel_watched(&jobs[..1], first, None, threads, &watch).unwrap();
        batch::run_parallel_watched(&jobs[1..], second, None, threads, &watch).unwrap();
        assert_eq!(watch.done(), RUNS);
        for ((s, d), e) in summaries.iter().zip(&draws).zip(&expected) {
            assert!(same_bits(&RunResult::new(d.seed, s), e));
        }
    }
}

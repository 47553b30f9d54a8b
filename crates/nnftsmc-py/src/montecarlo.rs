//! `montecarlo`: the core's Monte Carlo study ([`nnftsmc_core::montecarlo`]) from Python. Run `i` flies the
//! draw [`Perturbation::draw`]`(base, run_seed(seed, i))` — the draws of the Rust example
//! `examples/monte_carlo.rs` for the same seed — with every controller (common random numbers: a paired
//! comparison), as [`Draw::job`]s through the batch runner across threads with the GIL released,
//! interruptible and with progress ([`watch`]). Each run depends only on its seed, so the results do not
//! depend on the thread count.
//!
//! The draws are made [`CHUNK`] runs at a time on the worker (a draw is a whole scenario, about 13 kB), so a
//! study holds the small per-run results of every run but the draws of one chunk only; all chunks share one
//! [`Watch`] (one count, one cancel flag).

use crate::batch::{outcomes_into, RUN_BYTES};
use crate::controller;
use crate::convert::{self, dict};
use crate::errors::{invalid, value_error, IntoPyResult};
use crate::memory::{self, max_memory_arg, memory_error};
use crate::params::{nominal, PyQuadrotorParams};
use crate::plant::model;
use crate::scenario;
use crate::simulate::{self, config, positive_integer};
use crate::watch;
use nnftsmc_core::batch::{self, BatchError, Job, Watch};
use nnftsmc_core::error;
use nnftsmc_core::montecarlo::{
    self as mc, Draw, Percentiles, Perturbation, RunResult, CONVERGENCE_THRESHOLD,
};
use nnftsmc_core::params::QuadrotorParams;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::AnyGains;
use nnftsmc_core::scenario::Scenario;
use nnftsmc_core::sim::{Divergence, SimConfig, Status, Summary};
use nnftsmc_core::{Error, Real, Vec3};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Runs drawn (and held) at once: 1024 draws are about 13 MB, and a batch of `1024 × controllers` jobs
/// keeps every core busy but for its last few runs.
const CHUNK: usize = 1024;

/// The keys of the `perturbation` dict.
const KEYS: [&str; 5] = [
    "mass_error",
    "inertia_error",
    "amplitude_spread",
    "random_phase",
    "noise",
];

/// The core's [`Perturbation::default`] with the entries of `obj` (`{mass_error, inertia_error,
/// amplitude_spread, random_phase, noise}`; `noise` in `simulate`'s spelling, without `seed`, `None` for no
/// noise), validated.
fn perturbation(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Perturbation> {
    let mut p = Perturbation::default();
    if let Some(obj) = obj {
        for (key, value) in dict(obj, "perturbation", &KEYS)?.iter() {
            let key: String = key.extract()?;
            let name = format!("perturbation.{key}");
            match key.as_str() {
                "random_phase" => {
                    p.random_phase = value.extract::<bool>().map_err(|_| {
                        invalid(
                            &name,
                            format_args!("{name}: expected True or False, got {value}"),
                        )
                    })?
                }
                "noise" => {
                    if value
                        .cast::<PyDict>()
                        .is_ok_and(|d| d.contains("seed").unwrap_or(false))
                    {
                        return Err(invalid(
                            "noise.seed",
                            "noise.seed: each run draws its noise seed from the study's seed (pass seed=)",
                        ));
                    }
                    p.noise = simulate::noise(Some(&value).filter(|v| !v.is_none()))?;
                }
                _ => {
                    let v = convert::real(&value, &name)?;
                    match key.as_str() {
                        "mass_error" => p.mass_error = v,
                        "inertia_error" => p.inertia_error = v,
                        _ => p.amplitude_spread = v,
                    }
                }
            }
        }
    }
    p.validate().map_err(|e| {
        let name = e.parameter();
        if name.starts_with("noise.") {
            value_error(e, None)
        } else {
            value_error(e, Some(&format!("perturbation.{name}")))
        }
    })?;
    Ok(p)
}

/// The perturbation as the dict [`perturbation`] reads.
fn perturbation_dict<'py>(py: Python<'py>, p: &Perturbation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass_error", p.mass_error)?;
    d.set_item("inertia_error", p.inertia_error)?;
    d.set_item("amplitude_spread", p.amplitude_spread)?;
    d.set_item("random_phase", p.random_phase)?;
    d.set_item("noise", simulate::noise_dict(py, &p.noise)?)?;
    Ok(d)
}

/// What the worker flies: every controller on every draw of `runs`.
struct Study<'a> {
    base: &'a Scenario,
    perturbation: &'a Perturbation,
    nominal: &'a QuadrotorParams,
    plant: PlantModel,
    gains: &'a [AnyGains],
    config: &'a SimConfig,
    seed: u64,
    runs: usize,
    threads: usize,
}

/// What a drawn run keeps of its draw: the mass and inertia errors and the noise seed.
#[derive(Clone, Copy)]
struct Drawn {
    mass_error: Real,
    inertia_error: Vec3,
    noise_seed: u64,
}

/// Why a study stopped.
enum Failure {
    Draw {
        run: usize,
        error: Error,
    },
    Run {
        label: usize,
        run: usize,
        error: Error,
    },
    Batch(BatchError),
}

impl Study<'_> {
    /// Flies the study [`CHUNK`] runs at a time into `summaries` (label-major: label `c`, run `i` at
    /// `c · runs + i`) and `drawn` (per run), counting finished runs in `watch`.
    fn run(
        &self,
        summaries: &mut [Summary],
        drawn: &mut Vec<Drawn>,
        watch: &Watch,
    ) -> Result<(), Failure> {
        let labels = self.gains.len();
        let mut draws: Vec<Draw> = Vec::with_capacity(CHUNK.min(self.runs));
        let mut chunk = Vec::with_capacity(labels * CHUNK.min(self.runs));
        for start in (0..self.runs).step_by(CHUNK) {
            let end = (start + CHUNK).min(self.runs);
            draws.clear();
            for run in start..end {
                let d = self
                    .perturbation
                    .draw(self.base, mc::run_seed(self.seed, run))
                    .map_err(|error| Failure::Draw { run, error })?;
                drawn.push(Drawn {
                    mass_error: d.scenario.mass_error,
                    inertia_error: d.scenario.inertia_error,
                    noise_seed: d.noise.seed,
                });
                draws.push(d);
            }
            let configs: Vec<SimConfig> = draws.iter().map(|d| d.config(self.config)).collect();
            let jobs: Vec<Job<'_>> = self
                .gains
                .iter()
                .flat_map(|g| {
                    draws
                        .iter()
                        .zip(&configs)
                        .map(move |(d, c)| d.job(self.nominal, self.plant, g, c))
                })
                .collect();
            chunk.clear();
            chunk.resize(jobs.len(), placeholder());
            batch::run_parallel_watched(&jobs, &mut chunk, None, self.threads, watch).map_err(
                |e| match e {
                    BatchError::Job { index, error } => Failure::Run {
                        label: index / draws.len(),
                        run: start + index % draws.len(),
                        error,
                    },
                    other => Failure::Batch(other),
                },
            )?;
            for (c, results) in chunk.chunks_exact(draws.len()).enumerate() {
                summaries[c * self.runs + start..][..results.len()].copy_from_slice(results);
            }
        }
        Ok(())
    }
}

/// A placeholder every slot overwrites: a job either runs (and writes its slot) or the study raises.
fn placeholder() -> Summary {
    Summary {
        status: Status::Completed,
        steps: 0,
        metrics: Default::default(),
    }
}

fn percentiles_dict<'py>(py: Python<'py>, p: &Option<Percentiles>) -> PyResult<Bound<'py, PyAny>> {
    Ok(match p {
        None => py.None().into_bound(py),
        Some(p) => {
            let d = PyDict::new(py);
            d.set_item("p50", p.p50)?;
            d.set_item("p90", p.p90)?;
            d.set_item("p99", p.p99)?;
            d.set_item("max", p.max)?;
            d.into_any()
        }
    })
}

/// The core's [`mc::summarize`] of one controller's runs, as a dict.
fn summary_dict<'py>(
    py: Python<'py>,
    results: &[RunResult],
    threshold: Real,
) -> PyResult<Bound<'py, PyDict>> {
    let mut scratch = vec![0.0; results.len()];
    let s = mc::summarize(results, threshold, &mut scratch).py()?;
    let d = PyDict::new(py);
    d.set_item("runs", s.runs)?;
    d.set_item("completed", s.completed)?;
    d.set_item("converged", s.converged)?;
    d.set_item("threshold", s.threshold)?;
    let diverged = PyDict::new(py);
    for (reason, n) in Divergence::ALL.iter().zip(s.diverged) {
        diverged.set_item(reason.name(), n)?;
    }
    d.set_item("diverged", diverged)?;
    d.set_item("rmse", percentiles_dict(py, &s.rmse)?)?;
    d.set_item(
        "steady_state_rms",
        percentiles_dict(py, &s.steady_state_rms)?,
    )?;
    Ok(d)
}

fn seed_arg(obj: &Bound<'_, PyAny>) -> PyResult<u64> {
    obj.extract::<u64>().map_err(|_| {
        invalid(
            "seed",
            format_args!("seed: expected an integer in [0, 2**64), got {obj}"),
        )
    })
}

fn runs_arg(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    positive_integer(obj, "runs")
}

/// A Monte Carlo study of `scenario` (a dict, the layout of `check_scenario`) flown by each of `controllers`
/// (`(name, gains or None)` pairs, one per label) on `runs` draws of `perturbation` from `seed` (see the
/// module docs). `perturbation` is a dict over the core's default (`mass_error`, `inertia_error`,
/// `amplitude_spread`, `random_phase`, `noise`: `simulate`'s noise dict without `seed`). `gain_set` (the core's
/// `GainSet`): `"auto"` starts each controller's gains as `simulate` does (`run_gains`), `"default"` from the
/// paper defaults on any plant, `"flight"` from the flight rule on any plant (an error for a controller
/// without one); the pairs' gains go over them. The other keyword options are `simulate`'s; `threshold` [m]
/// (default the core's `CONVERGENCE_THRESHOLD`) is the convergence threshold on the steady-state RMS;
/// `threads` 0 uses every core. Memory, Ctrl-C and `on_progress(done, total)` (`total = runs ×
/// controllers`) are as for `simulate_batch`.
///
/// Returns a dict: `status` and `metrics` as `simulate_batch`'s over the `controllers × runs` runs
/// (controller-major), `converged` (bool per run), `seed`, `mass_error`, `inertia_error` `(runs, 3)` and
/// `noise_seed` per draw, `gains` and `gain_set` per controller, `summaries` (the core's summary per
/// controller: counts, divergences by reason, percentiles of `rmse` and `steady_state_rms` or `None`) and
/// `perturbation` (the one flown).
#[pyfunction]
#[pyo3(signature = (scenario, controllers, runs, seed = 0, plant = "paper", dt = 1e-3, *, params = None,
    perturbation = None, gain_set = "auto", duration = None, envelope = None, settling_band = None,
    setpoint_filter = None, threshold = None, threads = 0, max_memory = None,
    on_progress = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn montecarlo<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    controllers: Vec<(String, Option<Bound<'py, PyDict>>)>,
    #[pyo3(from_py_with = runs_arg)] runs: usize,
    #[pyo3(from_py_with = seed_arg)] seed: u64,
    plant: &str,
    dt: Real,
    params: Option<PyRef<'py, PyQuadrotorParams>>,
    perturbation: Option<&Bound<'py, PyAny>>,
    gain_set: &str,
    duration: Option<Real>,
    envelope: Option<&Bound<'py, PyAny>>,
    settling_band: Option<Real>,
    setpoint_filter: Option<&Bound<'py, PyAny>>,
    threshold: Option<Real>,
    threads: i64,
    #[pyo3(from_py_with = max_memory_arg)] max_memory: Option<u64>,
    on_progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = scenario::from_py(scenario)?;
    let config = config(dt, duration, envelope, settling_band, setpoint_filter, None)?;
    let perturbation = self::perturbation(perturbation)?;
    let threshold =
        error::positive("threshold", threshold.unwrap_or(CONVERGENCE_THRESHOLD)).py()?;
    let threads = usize::try_from(threads).map_err(|_| {
        invalid(
            "threads",
            "threads must be 0 (all cores) or a positive count",
        )
    })?;
    if controllers.is_empty() {
        return Err(invalid(
            "controllers",
            "controllers: expected at least one controller",
        ));
    }
    let plant = model(plant)?;
    let nominal = nominal(params);
    let set = controller::gain_set(gain_set)?;
    let mut gains = Vec::with_capacity(controllers.len());
    let mut gain_sets = Vec::with_capacity(controllers.len());
    for (name, overrides) in &controllers {
        let kind = controller::kind(name)?;
        let (g, set) = controller::run_gains(
            set,
            kind,
            overrides.as_ref(),
            plant,
            &nominal,
            1.0 / config.dt,
            &perturbation.noise,
        )?;
        gains.push(g);
        gain_sets.push(set);
    }
    convert::callable(on_progress, "on_progress")?;

    let labels = gains.len();
    let total = labels
        .checked_mul(runs)
        .ok_or_else(|| invalid("runs", "runs: too many runs"))?;
    let held = (CHUNK.min(runs) * size_of::<Draw>()) as u128;
    memory::limit(max_memory)?.check(
        RUN_BYTES as u128 * total as u128 + held,
        "runs",
        format_args!("keeping the status and metrics of {labels} x {runs} runs"),
        "split the study: run i of seed S is run 0 of seed S + i",
    )?;
    let mut summaries = Vec::new();
    summaries
        .try_reserve_exact(total)
        .map_err(|e| memory_error(format_args!("the summaries of {total} runs"), e))?;
    summaries.resize(total, placeholder());
    let mut drawn = Vec::new();
    drawn
        .try_reserve_exact(runs)
        .map_err(|e| memory_error(format_args!("the draws of {runs} runs"), e))?;

    let study = Study {
        base: &base,
        perturbation: &perturbation,
        nominal: &nominal,
        plant,
        gains: &gains,
        config: &config,
        seed,
        runs,
        threads,
    };
    let watched = Watch::new();
    let mut reported = None;
    watch::run(
        py,
        &watched.cancel,
        |_| study.run(&mut summaries, &mut drawn, &watched),
        |_| match on_progress {
            Some(callback) if reported != Some(watched.done()) => {
                let done = watched.done();
                reported = Some(done);
                callback.call1((done, total)).map(drop)
            }
            _ => Ok(()),
        },
    )?
    .map_err(|failure| match failure {
        Failure::Draw { run, error } => value_error(error, Some(&format!("run {run}"))),
        Failure::Run { label, run, error } => value_error(
            error,
            Some(&format!(
                "controllers[{label}] ({}), run {run}",
                controllers[label].0
            )),
        ),
        Failure::Batch(BatchError::Outputs(error)) => value_error(error, None),
        // only `watch::run` cancels, and it raised before this
        Failure::Batch(e) => PyRuntimeError::new_err(format!("montecarlo: the study stopped: {e}")),
    })?;

    let out = PyDict::new(py);
    outcomes_into(&out, &summaries)?;
    let results: Vec<RunResult> = summaries
        .iter()
        .enumerate()
        .map(|(k, s)| RunResult::new(mc::run_seed(seed, k % runs), s))
        .collect();
    let converged: Vec<bool> = results.iter().map(|r| r.converged(threshold)).collect();
    out.set_item("converged", PyArray1::from_vec(py, converged))?;
    let seeds: Vec<u64> = (0..runs).map(|i| mc::run_seed(seed, i)).collect();
    out.set_item("seed", PyArray1::from_vec(py, seeds))?;
    let masses: Vec<Real> = drawn.iter().map(|d| d.mass_error).collect();
    out.set_item("mass_error", PyArray1::from_vec(py, masses))?;
    let inertias: Vec<Real> = drawn
        .iter()
        .flat_map(|d| [d.inertia_error.x, d.inertia_error.y, d.inertia_error.z])
        .collect();
    out.set_item(
        "inertia_error",
        PyArray1::from_vec(py, inertias).reshape([runs, 3])?,
    )?;
    let noise_seeds: Vec<u64> = drawn.iter().map(|d| d.noise_seed).collect();
    out.set_item("noise_seed", PyArray1::from_vec(py, noise_seeds))?;
    let gain_dicts = gains
        .iter()
        .map(|g| controller::gains_dict(py, g))
        .collect::<PyResult<Vec<_>>>()?;
    out.set_item("gains", PyList::new(py, gain_dicts)?)?;
    out.set_item("gain_set", PyList::new(py, gain_sets)?)?;
    let per_label = results
        .chunks_exact(runs)
        .map(|r| summary_dict(py, r, threshold))
        .collect::<PyResult<Vec<_>>>()?;
    out.set_item("summaries", PyList::new(py, per_label)?)?;
    out.set_item("perturbation", perturbation_dict(py, &perturbation)?)?;
    Ok(out)
}

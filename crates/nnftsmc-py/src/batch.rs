//! `simulate_batch`: many closed-loop runs in the core's batch runner, across threads with the GIL released
//! (interruptible, with an optional progress callback: [`watch`]), into buffers allocated before the run
//! (within the [`memory`] guard) that become numpy arrays without a copy.

use crate::controller;
use crate::convert;
use crate::errors::{invalid, value_error};
use crate::memory::{self, max_memory_arg, memory_error, Bytes};
use crate::params::PyQuadrotorParams;
use crate::plant::model;
use crate::scenario;
use crate::simulate::{config, positive_count};
use crate::watch;
use nnftsmc_core::batch::{self, BatchError, Job, Trajectories, Watch, WIDTH};
use nnftsmc_core::params::QuadrotorParams;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{AnyGains, GainSet};
use nnftsmc_core::scenario::Scenario;
use nnftsmc_core::sim::{SimConfig, Status, Summary};
use nnftsmc_core::Real;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The `(n, 3)` metrics, then the `(n, 4)` ones, then the `(n,)` ones, as `summary` arrays.
const VEC3: [&str; 7] = [
    "rmse",
    "iae",
    "ise",
    "itae",
    "max_error",
    "steady_state_rms",
    "attitude_rmse",
];
const CHANNELS: [&str; 3] = ["effort", "chattering", "peak_input"];
const SCALARS: [&str; 7] = [
    "duration",
    "rmse_norm",
    "steady_state_rms_norm",
    "steady_state_start",
    "settling_time",
    "settling_band",
    "saturation_fraction",
];

/// About the bytes a run costs besides its trajectory: its summary, configuration and job, and its share of the
/// result arrays (twice: they are gathered before they become numpy arrays).
pub(crate) const RUN_BYTES: usize = size_of::<Summary>()
    + size_of::<SimConfig>()
    + size_of::<Job<'_>>()
    + 2 * (3 * VEC3.len() + 4 * CHANNELS.len() + SCALARS.len() + 3) * size_of::<Real>();

/// The memory guard of [`simulate_batch`]: `n` runs, each keeping `rows_per_run` rows of every `every`-th
/// sample.
fn check_memory(
    limit: &memory::Limit,
    n: usize,
    rows_per_run: usize,
    every: usize,
    keep_trajectories: bool,
) -> PyResult<()> {
    let runs = RUN_BYTES as u128 * n as u128;
    if !keep_trajectories {
        return limit.check(
            runs,
            "jobs",
            format_args!("keeping the status and metrics of {n} runs"),
            "split the runs over several calls",
        );
    }
    let row = (WIDTH * size_of::<Real>()) as u128;
    limit.check(
        runs + row * rows_per_run as u128 * n as u128,
        "keep",
        format_args!(
            "keeping the trajectories of {n} runs ({rows_per_run} rows of {WIDTH} values each, {})",
            memory::cadence(every)
        ),
        format_args!(
            "keep='metrics' keeps the status and metrics only ({}), or record fewer rows (a larger \
             sample_every) or split the runs over several calls",
            Bytes(runs)
        ),
    )
}

fn vec3_metrics(s: &Summary) -> [[Real; 3]; 7] {
    let m = &s.metrics;
    [
        m.rmse,
        m.iae,
        m.ise,
        m.itae,
        m.max_error,
        m.steady_state_rms,
        m.attitude_rmse,
    ]
    .map(|v| [v.x, v.y, v.z])
}

fn scalar_metrics(s: &Summary) -> [Real; 7] {
    let m = &s.metrics;
    [
        m.duration,
        m.rmse_norm,
        m.steady_state_rms_norm,
        m.steady_state_start,
        m.settling_time,
        m.settling_band,
        m.saturation_fraction,
    ]
}

/// Runs `n` jobs, each a row of `jobs` (`(n, 4)` integers): indices into `scenarios` (dicts, the layout of
/// `check_scenario`), `controllers` (`(name, gains or None)` pairs), `params` (nominal `QuadrotorParams`,
/// `None` for Set A) and `plants` (names). The keyword options are `simulate`'s, shared by every job (but run
/// `i` draws its sensor noise from `noise["seed"] + i`);
/// `keep_trajectories` keeps every `sample_every`-th sample of each run as a row of `columns`; `threads` is
/// the number of threads (0: all cores).
///
/// Before anything is allocated, what the batch will keep is checked against the memory limit (`max_memory`
/// [bytes], see [`memory`]): a `ParameterError` naming `keep` (or `jobs`, without trajectories) when it does
/// not fit, a `MemoryError` if the reservation still fails. The batch runs on worker threads: Ctrl-C stops
/// every run within [`watch::POLL`] and raises `KeyboardInterrupt` (no partial result is returned);
/// `on_progress(done, total)`, when given, is called with the GIL whenever the count of finished runs changed,
/// checked every [`watch::POLL`] (the first call may be `(0, total)`), and once at the end with `done ==
/// total`; an exception it raises stops the batch too.
///
/// Returns a dict: `status` (`completed` `(n,)` bool, `diverged_at` `(n,)` [s] (NaN when completed),
/// `reason` (`n` strings, `""` when completed), `steps` `(n,)`), `metrics` (`(n, 3)`, `(n, 4)` and `(n,)`
/// arrays, the keys of `simulate`'s core metrics), `gain_set` (`n` strings: `"flight"` or `"default"`, where
/// each run's gains started, as in `simulate`), and, when kept, `trajectories` `(n, rows, len(columns))`
/// (rows after a run's end are NaN) and `columns`.
#[pyfunction]
#[pyo3(signature = (scenarios, controllers, params, plants, jobs, dt = 1e-3, *, duration = None,
    envelope = None, settling_band = None, setpoint_filter = None, noise = None, keep_trajectories = false,
    sample_every = 1, threads = 0, max_memory = None, on_progress = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_batch<'py>(
    py: Python<'py>,
    scenarios: Vec<Bound<'py, PyAny>>,
    controllers: Vec<(String, Option<Bound<'py, PyDict>>)>,
    params: Vec<Option<PyRef<'py, PyQuadrotorParams>>>,
    plants: Vec<String>,
    jobs: PyReadonlyArray2<'py, i64>,
    dt: Real,
    duration: Option<Real>,
    envelope: Option<&Bound<'py, PyAny>>,
    settling_band: Option<Real>,
    setpoint_filter: Option<&Bound<'py, PyAny>>,
    noise: Option<&Bound<'py, PyAny>>,
    keep_trajectories: bool,
    #[pyo3(from_py_with = positive_count)] sample_every: usize,
    threads: i64,
    #[pyo3(from_py_with = max_memory_arg)] max_memory: Option<u64>,
    on_progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = config(
        dt,
        duration,
        envelope,
        settling_band,
        setpoint_filter,
        noise,
    )?;
    let every = sample_every;
    let threads = usize::try_from(threads).map_err(|_| {
        invalid(
            "threads",
            "threads must be 0 (all cores) or a positive count",
        )
    })?;
    let scenarios: Vec<Scenario> = scenarios
        .iter()
        .map(scenario::from_py)
        .collect::<PyResult<_>>()?;
    let kinds: Vec<_> = controllers
        .iter()
        .map(|(name, _)| controller::kind(name))
        .collect::<PyResult<_>>()?;
    let params: Vec<QuadrotorParams> = params
        .into_iter()
        .map(|p| p.map(|p| p.inner).unwrap_or_default())
        .collect();
    let plants: Vec<PlantModel> = plants.iter().map(|p| model(p)).collect::<PyResult<_>>()?;

    let table = jobs.as_array();
    if table.ncols() != 4 {
        return Err(invalid(
            "jobs",
            format_args!(
                "jobs: expected an (n, 4) array, got {} columns",
                table.ncols()
            ),
        ));
    }
    let index = |row: usize, col: usize, len: usize, what: &str| -> PyResult<usize> {
        usize::try_from(table[(row, col)])
            .ok()
            .filter(|&i| i < len)
            .ok_or_else(|| {
                invalid(
                    "jobs",
                    format_args!(
                        "jobs[{row}]: {what} index {} out of range",
                        table[(row, col)]
                    ),
                )
            })
    };
    // run i draws its noise from the core's rule (`batch::run_config`)
    let configs: Vec<SimConfig> = (0..table.nrows())
        .map(|r| batch::run_config(&config, r))
        .collect();
    // The gains a job flies depend on its controller, and through the flight rule on its nominal vehicle and
    // plant (`controller::run_gains`): one set per distinct (controller, params, plant) triple.
    let mut triples: Vec<(usize, usize, usize)> = Vec::new();
    let mut gains: Vec<AnyGains> = Vec::new();
    let mut gain_sets: Vec<&'static str> = Vec::new();
    let mut which = Vec::with_capacity(table.nrows());
    for r in 0..table.nrows() {
        let triple = (
            index(r, 1, controllers.len(), "controller")?,
            index(r, 2, params.len(), "params")?,
            index(r, 3, plants.len(), "plant")?,
        );
        let k = match triples.iter().position(|t| *t == triple) {
            Some(k) => k,
            None => {
                let (c, p, m) = triple;
                let (g, set) = controller::run_gains(
                    GainSet::Auto,
                    kinds[c],
                    controllers[c].1.as_ref(),
                    plants[m],
                    &params[p],
                    1.0 / config.dt,
                    &config.noise,
                )?;
                triples.push(triple);
                gains.push(g);
                gain_sets.push(set);
                triples.len() - 1
            }
        };
        which.push(k);
    }
    let jobs: Vec<Job<'_>> = (0..table.nrows())
        .map(|r| {
            Ok(Job {
                scenario: &scenarios[index(r, 0, scenarios.len(), "scenario")?],
                gains: &gains[which[r]],
                nominal: &params[triples[which[r]].1],
                plant: plants[triples[which[r]].2],
                config: &configs[r],
            })
        })
        .collect::<PyResult<_>>()?;

    let n = jobs.len();
    let rows_per_run = if keep_trajectories {
        jobs.iter().map(|j| j.rows(every)).max().unwrap_or(0)
    } else {
        0
    };
    convert::callable(on_progress, "on_progress")?;
    check_memory(
        &memory::limit(max_memory)?,
        n,
        rows_per_run,
        every,
        keep_trajectories,
    )?;
    let what = format!("the trajectories ({n} x {rows_per_run} x {WIDTH} values)");
    let size = n
        .checked_mul(rows_per_run)
        .and_then(|v| v.checked_mul(WIDTH))
        .ok_or_else(|| PyMemoryError::new_err(format!("{what} exceed the address space")))?;
    let mut data: Vec<Real> = Vec::new();
    data.try_reserve_exact(size)
        .map_err(|e| memory_error(what, e))?;
    data.resize(size, Real::NAN);
    // A placeholder every slot overwrites: a job either runs (and writes its slot) or raises below.
    let placeholder = Summary {
        status: Status::Completed,
        steps: 0,
        metrics: Default::default(),
    };
    let mut summaries = Vec::new();
    summaries
        .try_reserve_exact(n)
        .map_err(|e| memory_error(format_args!("the summaries of {n} runs"), e))?;
    summaries.resize(n, placeholder);

    let trajectories = keep_trajectories.then(|| Trajectories {
        data: &mut data,
        rows_per_run,
        every,
    });
    let watched = Watch::new();
    let mut reported = None;
    watch::run(
        py,
        &watched.cancel,
        |_| batch::run_parallel_watched(&jobs, &mut summaries, trajectories, threads, &watched),
        |_| match on_progress {
            Some(callback) if reported != Some(watched.done()) => {
                let done = watched.done();
                reported = Some(done);
                callback.call1((done, n)).map(drop)
            }
            _ => Ok(()),
        },
    )?
    .map_err(|e| match e {
        BatchError::Job { index, error } => value_error(error, Some(&format!("jobs[{index}]"))),
        BatchError::Outputs(error) => value_error(error, None),
        // only `watch::run` cancels, and it raised before this
        BatchError::Cancelled { finished } => PyRuntimeError::new_err(format!(
            "simulate_batch: the batch stopped after {finished} of {n} runs"
        )),
    })?;

    let out = PyDict::new(py);
    outcomes_into(&out, &summaries)?;
    let sets: Vec<&str> = which.iter().map(|&k| gain_sets[k]).collect();
    out.set_item("gain_set", PyList::new(py, sets)?)?;

    if keep_trajectories {
        out.set_item(
            "trajectories",
            PyArray1::from_vec(py, data).reshape([n, rows_per_run, WIDTH])?,
        )?;
    }
    Ok(out)
}

/// Sets `out["status"]` (`completed` `(n,)` bool, `diverged_at` `(n,)` [s] (NaN unless diverged), `reason`
/// (`n` strings, `""` unless diverged), `steps` `(n,)`) and `out["metrics"]` (`(n, 3)`, `(n, 4)` and `(n,)`
/// arrays under the keys of `simulate`'s core metrics) from the summaries of `n` runs.
pub(crate) fn outcomes_into(out: &Bound<'_, PyDict>, summaries: &[Summary]) -> PyResult<()> {
    let py = out.py();
    let n = summaries.len();
    let status = PyDict::new(py);
    let completed: Vec<bool> = summaries
        .iter()
        .map(|s| s.status == Status::Completed)
        .collect();
    let diverged_at: Vec<Real> = summaries
        .iter()
        .map(|s| match s.status {
            Status::Completed | Status::Cancelled { .. } => Real::NAN,
            Status::Diverged { t, .. } => t,
        })
        .collect();
    let reasons: Vec<&str> = summaries
        .iter()
        .map(|s| match s.status {
            Status::Completed | Status::Cancelled { .. } => "",
            Status::Diverged { reason, .. } => reason.name(),
        })
        .collect();
    let steps: Vec<u64> = summaries.iter().map(|s| s.steps as u64).collect();
    status.set_item("completed", PyArray1::from_vec(py, completed))?;
    status.set_item("diverged_at", PyArray1::from_vec(py, diverged_at))?;
    status.set_item("reason", PyList::new(py, reasons)?)?;
    status.set_item("steps", PyArray1::from_vec(py, steps))?;
    out.set_item("status", status)?;

    let metrics = PyDict::new(py);
    let per_job_vec3: Vec<[[Real; 3]; 7]> = summaries.iter().map(vec3_metrics).collect();
    for (k, name) in VEC3.iter().enumerate() {
        let flat: Vec<Real> = per_job_vec3.iter().flat_map(|m| m[k]).collect();
        metrics.set_item(*name, PyArray1::from_vec(py, flat).reshape([n, 3])?)?;
    }
    for (k, name) in CHANNELS.iter().enumerate() {
        let flat: Vec<Real> = summaries
            .iter()
            .flat_map(|s| match k {
                0 => s.metrics.effort,
                1 => s.metrics.chattering,
                _ => s.metrics.peak_input,
            })
            .collect();
        metrics.set_item(*name, PyArray1::from_vec(py, flat).reshape([n, 4])?)?;
    }
    let per_job_scalars: Vec<[Real; 7]> = summaries.iter().map(scalar_metrics).collect();
    for (k, name) in SCALARS.iter().enumerate() {
        let v: Vec<Real> = per_job_scalars.iter().map(|m| m[k]).collect();
        metrics.set_item(*name, PyArray1::from_vec(py, v))?;
    }
    out.set_item("metrics", metrics)?;

    Ok(())
}

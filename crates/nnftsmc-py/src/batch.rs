//! `simulate_batch`: many closed-loop runs in the core's batch runner, across threads with the GIL released,
//! into buffers allocated before the run that become numpy arrays without a copy.

use crate::controller;
use crate::errors::{invalid, value_error};
use crate::params::PyQuadrotorParams;
use crate::plant::model;
use crate::scenario;
use crate::simulate::{config, positive_count};
use nnftsmc_core::batch::{self, BatchError, Job, Trajectories, WIDTH};
use nnftsmc_core::params::QuadrotorParams;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::AnyGains;
use nnftsmc_core::scenario::Scenario;
use nnftsmc_core::sim::{SimConfig, Status, Summary};
use nnftsmc_core::Real;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2};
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
/// Returns a dict: `status` (`completed` `(n,)` bool, `diverged_at` `(n,)` [s] (NaN when completed),
/// `reason` (`n` strings, `""` when completed), `steps` `(n,)`), `metrics` (`(n, 3)`, `(n, 4)` and `(n,)`
/// arrays, the keys of `simulate`'s core metrics), and, when kept, `trajectories` `(n, rows, len(columns))`
/// (rows after a run's end are NaN) and `columns`.
#[pyfunction]
#[pyo3(signature = (scenarios, controllers, params, plants, jobs, dt = 1e-3, *, duration = None,
    envelope = None, settling_band = None, setpoint_filter = None, noise = None, keep_trajectories = false,
    sample_every = 1, threads = 0))]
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
    let gains: Vec<AnyGains> = controllers
        .iter()
        .map(|(name, g)| controller::gains(controller::kind(name)?, g.as_ref()))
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
    // run i draws its noise from seed + i: independent, reproducible draws across the batch
    let configs: Vec<SimConfig> = (0..table.nrows())
        .map(|r| {
            let mut c = config;
            c.noise.seed = config.noise.seed.wrapping_add(r as u64);
            c
        })
        .collect();
    let jobs: Vec<Job<'_>> = (0..table.nrows())
        .map(|r| {
            Ok(Job {
                scenario: &scenarios[index(r, 0, scenarios.len(), "scenario")?],
                gains: &gains[index(r, 1, gains.len(), "controller")?],
                nominal: &params[index(r, 2, params.len(), "params")?],
                plant: plants[index(r, 3, plants.len(), "plant")?],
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
    let size = n
        .checked_mul(rows_per_run)
        .and_then(|v| v.checked_mul(WIDTH))
        .ok_or_else(|| {
            invalid(
                "keep_trajectories",
                "the trajectories would not fit in memory",
            )
        })?;
    let mut data: Vec<Real> = Vec::new();
    data.try_reserve_exact(size).map_err(|_| {
        invalid(
            "keep_trajectories",
            format_args!(
                "keep_trajectories: cannot allocate {n} x {rows_per_run} x {WIDTH} values"
            ),
        )
    })?;
    data.resize(size, Real::NAN);
    // A placeholder every slot overwrites: a job either runs (and writes its slot) or raises below.
    let mut summaries = vec![
        Summary {
            status: Status::Completed,
            steps: 0,
            metrics: Default::default(),
        };
        n
    ];

    let trajectories = keep_trajectories.then(|| Trajectories {
        data: &mut data,
        rows_per_run,
        every,
    });
    py.detach(|| batch::run_parallel(&jobs, &mut summaries, trajectories, threads))
        .map_err(|e| match e {
            BatchError::Job { index, error } => value_error(error, Some(&format!("jobs[{index}]"))),
            BatchError::Outputs(error) => value_error(error, None),
            // `run_parallel` has no watch to cancel it
            BatchError::Cancelled { .. } => unreachable!("an unwatched batch is never cancelled"),
        })?;

    let out = PyDict::new(py);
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

    if keep_trajectories {
        out.set_item(
            "trajectories",
            PyArray1::from_vec(py, data).reshape([n, rows_per_run, WIDTH])?,
        )?;
    }
    Ok(out)
}

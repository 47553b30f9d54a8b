//! Many closed-loop runs at once — Monte Carlo studies, gain sweeps, controller comparisons — into outputs the
//! caller allocated, on one thread ([`run`], always there, `no_std` included) or on many (`run_parallel`,
//! feature `parallel`: `rayon` across jobs).
//!
//! A [`Job`] is what [`sim::run`] needs: the nominal parameters (the controller's model), the plant model,
//! the controller's gains ([`AnyGains`], which also say which controller), the scenario (whose errors and
//! uncertainty make the true plant, [`Scenario::plant`]) and the configuration. Jobs borrow them, so a thousand draws of one
//! scenario cost a thousand small jobs, not a thousand scenarios.
//!
//! Outputs: one [`Summary`] per job (status, step count, metrics), and optionally [`Trajectories`], a slice
//! of `jobs × rows_per_run × WIDTH` reals where run `i` writes every `every`-th sample as one row of
//! [`COLUMNS`] (run-major, row-major: a `(jobs, rows_per_run, WIDTH)` array). Memory is what the caller keeps:
//! summaries alone cost a few hundred bytes a run.
//!
//! Each job runs exactly as it would alone — the same construction and the same [`sim::run`] — so its results
//! are bit-identical whatever the order, the thread or the number of threads.
//!
//! A job that fails validation leaves its slots untouched; every other job still runs, and the call returns
//! the failure with the lowest index ([`BatchError::Job`]).
//!
//! **Watching a long batch.** [`run_watched`] and `run_parallel_watched` take a [`Watch`] another thread
//! holds too: it reads [`Watch::done`] for a progress bar and sets [`Watch::cancel`] to stop the batch.
//! Workers poll the flag before every step of every run (through [`sim::run_cancellable`]) and before each
//! job, so a batch stops within one step of any run; the call then returns [`BatchError::Cancelled`] — a
//! partial batch never passes for a complete one. The loops stay allocation-free.

use crate::cancel::Cancel;
use crate::error::{Error, Result};
use crate::params::QuadrotorParams;
use crate::plant::PlantModel;
use crate::record::{self, EachSeries, BATCH};
use crate::registry::{AnyController, AnyGains};
use crate::scenario::Scenario;
use crate::sim::{self, Sample, SimConfig, Status, Summary};
use crate::Real;
use core::fmt;
use core::sync::atomic::{AtomicUsize, Ordering};

/// The seed of run `index` of a batch, a study or a vector of environments seeded `seed`: `seed + index`,
/// wrapping — the one rule by which every run of many draws its own noise and perturbation, reproducibly and
/// whatever the thread count ([`run_config`], [`crate::montecarlo`], `crate::vec_env::VecEnv::reset`).
pub fn run_seed(seed: u64, index: usize) -> u64 {
    seed.wrapping_add(index as u64)
}

/// The configuration run `index` of a batch flies: `config` with its sensor noise seeded
/// [`run_seed`]`(config.noise.seed, index)`.
pub fn run_config(config: &SimConfig, index: usize) -> SimConfig {
    let mut c = *config;
    c.noise.seed = run_seed(config.noise.seed, index);
    c
}

/// One run of a batch (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    /// Nominal parameters: the controller's model, and the plant's before the scenario's errors.
    pub nominal: &'a QuadrotorParams,
    /// Which plant flies.
    pub plant: PlantModel,
    /// The controller, by its gains.
    pub gains: &'a AnyGains,
    /// What to fly.
    pub scenario: &'a Scenario,
    /// How.
    pub config: &'a SimConfig,
}

impl Job<'_> {
    /// Samples a complete run produces (0 if `dt` or the duration is not positive and finite: the job would
    /// fail validation).
    pub fn steps(&self) -> usize {
        let dt = self.config.dt;
        let duration = self.config.duration.unwrap_or(self.scenario.duration);
        if dt > 0.0 && dt.is_finite() && duration > 0.0 && duration.is_finite() {
            sim::step_count(duration, dt)
        } else {
            0
        }
    }

    /// Rows a complete run writes when every `every`-th sample is kept (`every ≥ 1`).
    pub fn rows(&self, every: usize) -> usize {
        self.steps().div_ceil(every.max(1))
    }

    /// Builds the plant ([`Scenario::plant`]: `nominal` with the scenario's errors and uncertainty) and the controller (from `nominal` and the
    /// gains) and runs [`sim::run`]: what each job of a batch does.
    ///
    /// # Errors
    /// [`Error`] from the true parameters, the controller's gains, or [`sim::run`]'s validation.
    pub fn run<F: FnMut(&Sample)>(&self, on_sample: F) -> Result<Summary> {
        self.run_cancellable(&Cancel::new(), on_sample)
    }

    /// [`Job::run`] with [`sim::run_cancellable`]: stops with [`Status::Cancelled`] once `cancel` is set.
    ///
    /// # Errors
    /// As [`Job::run`].
    pub fn run_cancellable<F: FnMut(&Sample)>(
        &self,
        cancel: &Cancel,
        on_sample: F,
    ) -> Result<Summary> {
        let mut plant = self.scenario.plant(self.plant, self.nominal)?;
        let mut controller = AnyController::new(self.nominal, self.gains)?;
        sim::run_cancellable(
            &mut plant,
            &mut controller,
            self.scenario,
            self.config,
            cancel,
            on_sample,
        )
    }
}

/// The columns of a kept sample, in order (`WIDTH` of them): each series of [`record::BATCH`] in turn —
/// time \[s\], state (position \[m\], velocity [m/s], Euler angles \[rad\], their rates [rad/s]), the scenario's
/// reference (position \[m\], yaw \[rad\]), the command (thrust \[N\], torques [N m]), the commanded attitude
/// (eq. 10, \[rad\]) and 1 where the actuators saturated (else 0).
pub const COLUMNS: [&str; WIDTH] = record::columns(&BATCH);

/// Values per kept sample.
pub const WIDTH: usize = record::width(&BATCH);

/// `sample` as one row of [`COLUMNS`].
pub fn row(sample: &Sample) -> [Real; WIDTH] {
    let mut row = Row {
        sample,
        out: [0.0; WIDTH],
    };
    record::each::<{ BATCH.len() }>(&mut row);
    row.out
}

/// [`row`] being written.
struct Row<'a> {
    sample: &'a Sample,
    out: [Real; WIDTH],
}

impl EachSeries for Row<'_> {
    #[inline(always)]
    fn visit<const I: usize>(&mut self) {
        let (series, at) = const { (record::nth(&BATCH, I), record::start(&BATCH, I)) };
        let w = series.width();
        self.out[at..at + w].copy_from_slice(&series.values(self.sample)[..w]);
    }
}

/// Where kept samples go: run `i` owns `data[i · rows_per_run · WIDTH ..][.. rows_per_run · WIDTH]` and writes
/// samples `0, every, 2 every, …` as consecutive rows from its start; rows after a run's end (a run that
/// diverged) are left as they were.
#[derive(Debug)]
pub struct Trajectories<'a> {
    /// `jobs × rows_per_run × WIDTH` values.
    pub data: &'a mut [Real],
    /// Rows reserved per run: at least [`Job::rows`]`(every)` for every job.
    pub rows_per_run: usize,
    /// Keep every `every`-th sample (≥ 1).
    pub every: usize,
}

/// Why a batch did not fill every output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BatchError {
    /// The outputs do not match the jobs (nothing ran).
    Outputs(Error),
    /// Job `index` (the lowest that failed) could not run; every other job ran.
    Job {
        /// Which job.
        index: usize,
        /// Why.
        error: Error,
    },
    /// The batch was stopped by its [`Watch`] before every job finished; `finished` did.
    Cancelled {
        /// Jobs that ran to their end (or failed validation) before the batch stopped.
        finished: usize,
    },
}

impl fmt::Display for BatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BatchError::Outputs(e) => write!(f, "batch outputs: {e}"),
            BatchError::Job { index, error } => write!(f, "job {index}: {error}"),
            BatchError::Cancelled { finished } => {
                write!(f, "cancelled after {finished} finished jobs")
            }
        }
    }
}

impl core::error::Error for BatchError {}

/// Checks the outputs against the jobs.
fn check(
    jobs: &[Job<'_>],
    summaries: &[Summary],
    trajectories: &Option<Trajectories<'_>>,
) -> core::result::Result<(), BatchError> {
    if summaries.len() != jobs.len() {
        return Err(BatchError::Outputs(Error::Inconsistent {
            name: "summaries",
            rule: "one summary per job",
        }));
    }
    if let Some(t) = trajectories {
        if t.every == 0 {
            return Err(BatchError::Outputs(Error::NotPositive {
                name: "every",
                value: 0.0,
            }));
        }
        let expected = jobs
            .len()
            .checked_mul(t.rows_per_run)
            .and_then(|n| n.checked_mul(WIDTH));
        if expected != Some(t.data.len()) {
            return Err(BatchError::Outputs(Error::Inconsistent {
                name: "trajectories",
                rule: "jobs x rows_per_run x WIDTH values",
            }));
        }
    }
    Ok(())
}

/// Runs one job into its outputs, stopping when `cancel` is set (a job that finds it set before it starts
/// leaves its slots untouched). `Ok(false)` when the job did not run to its end because of `cancel`.
fn run_one(
    job: &Job<'_>,
    summary: &mut Summary,
    rows: Option<(&mut [Real], usize)>,
    cancel: &Cancel,
) -> Result<bool> {
    if cancel.is_cancelled() {
        return Ok(false);
    }
    *summary = match rows {
        None => job.run_cancellable(cancel, |_| {})?,
        Some((rows, every)) => {
            let capacity = rows.len() / WIDTH;
            if job.rows(every) > capacity {
                return Err(Error::Capacity {
                    name: "rows_per_run",
                    max: capacity,
                });
            }
            let mut rows = rows.chunks_exact_mut(WIDTH);
            let mut k = 0usize;
            job.run_cancellable(cancel, |sample| {
                if k % every == 0 {
                    if let Some(dst) = rows.next() {
                        for (d, v) in dst.iter_mut().zip(row(sample)) {
                            *d = v;
                        }
                    }
                }
                k += 1;
            })?
        }
    };
    Ok(!matches!(summary.status, Status::Cancelled { .. }))
}

/// What jobs left behind: the failure with the lowest index, and how many jobs ran to their end (or failed
/// validation) rather than being cancelled.
#[derive(Clone, Copy)]
struct Outcome {
    failure: Option<(usize, Error)>,
    finished: usize,
}

impl Outcome {
    const NONE: Outcome = Outcome {
        failure: None,
        finished: 0,
    };

    /// Job `index`'s outcome from [`run_one`].
    fn of(index: usize, result: Result<bool>) -> Self {
        match result {
            Ok(finished) => Outcome {
                failure: None,
                finished: usize::from(finished),
            },
            Err(e) => Outcome {
                failure: Some((index, e)),
                finished: 1,
            },
        }
    }

    /// Both outcomes: the failure with the lower index, the finished jobs of both.
    fn and(self, other: Self) -> Self {
        let failure = match (self.failure, other.failure) {
            (Some(a), Some(b)) => Some(if a.0 <= b.0 { a } else { b }),
            (a, None) => a,
            (None, b) => b,
        };
        Outcome {
            failure,
            finished: self.finished + other.finished,
        }
    }

    /// The batch's result: cancelled unless every job finished, else the lowest failure.
    fn result(self, jobs: usize) -> core::result::Result<(), BatchError> {
        if self.finished < jobs {
            return Err(BatchError::Cancelled {
                finished: self.finished,
            });
        }
        match self.failure {
            None => Ok(()),
            Some((index, error)) => Err(BatchError::Job { index, error }),
        }
    }
}

/// Shared by a batch's workers and a thread that watches them: the flag that stops the batch and the count
/// of jobs finished so far (for a progress bar). Atomics only: share it by reference. The count runs on over
/// every batch the watch is given, so a study cut into consecutive batches (to bound what it holds at once)
/// keeps one watch and one count; once cancelled, every later batch stops before its first job.
#[derive(Debug, Default)]
pub struct Watch {
    /// Set it ([`Cancel::cancel`]) to stop the batch: running jobs stop within one step, the others do not
    /// start.
    pub cancel: Cancel,
    done: AtomicUsize,
}

impl Watch {
    /// Not cancelled, nothing done.
    pub const fn new() -> Self {
        Self {
            cancel: Cancel::new(),
            done: AtomicUsize::new(0),
        }
    }

    /// Jobs finished so far, over every batch run with this watch (run to their end, diverged or failed
    /// validation; cancelled ones are not counted).
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
}

/// Runs every job in order on the calling thread.
///
/// # Errors
/// [`BatchError::Outputs`] if `summaries` does not hold one slot per job or `trajectories` is not
/// `jobs × rows_per_run × WIDTH` long (or `every = 0`); [`BatchError::Job`] for the lowest-indexed job that
/// failed validation, or whose rows do not fit ([`Error::Capacity`] naming `rows_per_run`).
pub fn run(
    jobs: &[Job<'_>],
    summaries: &mut [Summary],
    trajectories: Option<Trajectories<'_>>,
) -> core::result::Result<(), BatchError> {
    run_watched(jobs, summaries, trajectories, &Watch::new())
}

/// [`run`], counting finished jobs in `watch` and stopping when its flag is set.
///
/// # Errors
/// As [`run`]; [`BatchError::Cancelled`] (before any job's failure) when `watch` stopped the batch before
/// every job finished: the jobs that did not finish have a [`Status::Cancelled`] summary or untouched slots.
pub fn run_watched(
    jobs: &[Job<'_>],
    summaries: &mut [Summary],
    trajectories: Option<Trajectories<'_>>,
    watch: &Watch,
) -> core::result::Result<(), BatchError> {
    check(jobs, summaries, &trajectories)?;
    let mut outcome = Outcome::NONE;
    let before = watch.done();
    // one writer: a store, not a read-modify-write (which some no_std targets lack)
    let mut finish = |i: usize, result: Result<bool>| {
        let o = Outcome::of(i, result);
        outcome = outcome.and(o);
        watch
            .done
            .store(before + outcome.finished, Ordering::Relaxed);
    };
    match trajectories {
        None => {
            for (i, (job, summary)) in jobs.iter().zip(summaries.iter_mut()).enumerate() {
                finish(i, run_one(job, summary, None, &watch.cancel));
            }
        }
        Some(t) => {
            let stride = t.rows_per_run * WIDTH;
            // `check` made `data` exactly `jobs × stride` long; a zero stride (no rows kept) has no chunks.
            let mut chunks = t.data.chunks_exact_mut(stride.max(1));
            for (i, (job, summary)) in jobs.iter().zip(summaries.iter_mut()).enumerate() {
                let rows = if stride == 0 {
                    &mut [][..]
                } else {
                    chunks.next().unwrap_or(&mut [])
                };
                finish(
                    i,
                    run_one(job, summary, Some((rows, t.every)), &watch.cancel),
                );
            }
        }
    }
    outcome.result(jobs.len())
}

/// Runs the jobs across threads with `rayon` (work stealing over jobs: runs that stop early free their
/// thread): on the global pool (all cores) for `threads = 0`, else on a pool of `threads` threads built for
/// the call. Results are bit-identical to [`run`]'s.
///
/// # Errors
/// As [`run`]; also [`BatchError::Outputs`] with [`Error::Inconsistent`] naming `threads` if the pool could
/// not be started.
#[cfg(feature = "parallel")]
pub fn run_parallel(
    jobs: &[Job<'_>],
    summaries: &mut [Summary],
    trajectories: Option<Trajectories<'_>>,
    threads: usize,
) -> core::result::Result<(), BatchError> {
    run_parallel_watched(jobs, summaries, trajectories, threads, &Watch::new())
}

/// [`run_parallel`], counting finished jobs in `watch` and stopping when its flag is set: every worker
/// polls it before each step and before each job.
///
/// # Errors
/// As [`run_parallel`]; [`BatchError::Cancelled`] as for [`run_watched`].
#[cfg(feature = "parallel")]
pub fn run_parallel_watched(
    jobs: &[Job<'_>],
    summaries: &mut [Summary],
    trajectories: Option<Trajectories<'_>>,
    threads: usize,
    watch: &Watch,
) -> core::result::Result<(), BatchError> {
    use rayon::prelude::*;

    check(jobs, summaries, &trajectories)?;
    let cancel = &watch.cancel;
    let finish = |i: usize, result: Result<bool>| {
        let o = Outcome::of(i, result);
        watch.done.fetch_add(o.finished, Ordering::Relaxed);
        o
    };
    let work = move || -> Outcome {
        match trajectories {
            None => jobs
                .par_iter()
                .zip(summaries.par_iter_mut())
                .enumerate()
                .map(|(i, (job, summary))| finish(i, run_one(job, summary, None, cancel)))
                .reduce(|| Outcome::NONE, Outcome::and),
            Some(t) if t.rows_per_run == 0 => jobs
                .par_iter()
                .zip(summaries.par_iter_mut())
                .enumerate()
                .map(|(i, (job, summary))| {
                    finish(i, run_one(job, summary, Some((&mut [], t.every)), cancel))
                })
                .reduce(|| Outcome::NONE, Outcome::and),
            Some(t) => jobs
                .par_iter()
                .zip(summaries.par_iter_mut())
                .zip(t.data.par_chunks_exact_mut(t.rows_per_run * WIDTH))
                .enumerate()
                .map(|(i, ((job, summary), rows))| {
                    finish(i, run_one(job, summary, Some((rows, t.every)), cancel))
                })
                .reduce(|| Outcome::NONE, Outcome::and),
        }
    };
    let outcome = if threads == 0 {
        work()
    } else {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|_| {
                BatchError::Outputs(Error::Inconsistent {
                    name: "threads",
                    rule: "the thread pool could not be started",
                })
            })?
            .install(work)
    };
    outcome.result(jobs.len())
}

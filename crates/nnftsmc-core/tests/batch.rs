//! The batch runner gives what each job gives alone with `sim::run`, bit for bit, sequentially and on any
//! number of threads; kept samples are the samples; failures are reported by index without stopping the rest;
//! a cancelled run or batch stops early and says so.

use nnftsmc_core::batch::{self, BatchError, Job, Trajectories, Watch, WIDTH};
use nnftsmc_core::cancel::Cancel;
use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind};
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{self, SimConfig, Status, Summary};
use nnftsmc_core::{Error, QuadrotorParams, Real};

/// Every controller on both plants in sims 1–3 (2 s of each), and a few draws of the mass error.
struct Study {
    nominal: QuadrotorParams,
    gains: Vec<AnyGains>,
    scenarios: Vec<Scenario>,
    config: SimConfig,
}

impl Study {
    fn new() -> Self {
        let mut scenarios: Vec<Scenario> = (1..=3).map(|n| scenario::paper(n).unwrap()).collect();
        for draw in [-0.2, 0.1, 0.25] {
            let mut s = scenario::paper(3).unwrap();
            s.mass_error = draw;
            scenarios.push(s);
        }
        Self {
            nominal: QuadrotorParams::default(),
            gains: ControllerKind::ALL
                .iter()
                .map(|&k| AnyGains::default_for(k))
                .collect(),
            scenarios,
            config: SimConfig {
                duration: Some(2.0),
                ..SimConfig::default()
            },
        }
    }

    fn jobs(&self) -> Vec<Job<'_>> {
        let mut jobs = Vec::new();
        for plant in PlantModel::ALL {
            for gains in &self.gains {
                for scenario in &self.scenarios {
                    jobs.push(Job {
                        nominal: &self.nominal,
                        plant,
                        gains,
                        scenario,
                        config: &self.config,
                    });
                }
            }
        }
        jobs
    }
}

/// The job run alone, built by hand as any caller of `sim::run` would, with its samples as rows.
fn alone(job: &Job<'_>, every: usize) -> (Summary, Vec<[Real; WIDTH]>) {
    let params = job.scenario.plant_params(job.nominal).unwrap();
    let mut plant = AnyPlant::new(job.plant, params).unwrap();
    let mut controller = AnyController::new(job.nominal, job.gains).unwrap();
    let mut rows = Vec::new();
    let mut k = 0;
    let summary = sim::run(&mut plant, &mut controller, job.scenario, job.config, |s| {
        if k % every == 0 {
            rows.push(batch::row(s));
        }
        k += 1;
    })
    .unwrap();
    (summary, rows)
}

/// Exact comparison (`{:?}` prints every float in full, NaN included).
fn same(a: &Summary, b: &Summary) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn blank(n: usize) -> Vec<Summary> {
    let (s, _) = alone(&Study::new().jobs()[0], 1);
    vec![s; n]
        .into_iter()
        .map(|mut s| {
            s.steps = usize::MAX;
            s
        })
        .collect()
}

#[test]
fn sequential_batch_is_bit_identical_to_each_run_alone() {
    let study = Study::new();
    let jobs = study.jobs();
    let mut summaries = blank(jobs.len());
    batch::run(&jobs, &mut summaries, None).unwrap();
    let mut diverged = 0;
    for (job, got) in jobs.iter().zip(&summaries) {
        let (want, _) = alone(job, 1);
        assert!(same(got, &want), "{got:?}\n{want:?}");
        diverged += usize::from(matches!(got.status, Status::Diverged { .. }));
    }
    // the study holds runs of both kinds (the rigid body stops some of them early)
    assert!(diverged > 0 && diverged < jobs.len(), "{diverged}");
}

#[test]
fn kept_rows_are_the_samples_and_rows_after_a_run_stay_untouched() {
    let study = Study::new();
    let jobs = study.jobs();
    let every = 7;
    let rows_per_run = jobs.iter().map(|j| j.rows(every)).max().unwrap();
    let mut data = vec![Real::NAN; jobs.len() * rows_per_run * WIDTH];
    let mut summaries = blank(jobs.len());
    batch::run(
        &jobs,
        &mut summaries,
        Some(Trajectories {
            data: &mut data,
            rows_per_run,
            every,
        }),
    )
    .unwrap();
    for (i, job) in jobs.iter().enumerate() {
        let (want, rows) = alone(job, every);
        assert!(same(&summaries[i], &want));
        assert_eq!(rows.len(), want.steps.div_ceil(every));
        let run = &data[i * rows_per_run * WIDTH..(i + 1) * rows_per_run * WIDTH];
        for (r, row) in run.chunks_exact(WIDTH).enumerate() {
            match rows.get(r) {
                Some(w) => assert_eq!(
                    row.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    w.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "job {i} row {r}"
                ),
                None => assert!(row.iter().all(|x| x.is_nan()), "job {i} row {r}"),
            }
        }
    }
}

#[test]
fn failures_are_reported_by_lowest_index_and_the_rest_still_run() {
    let study = Study::new();
    let mut jobs = study.jobs();
    let bad_config = SimConfig {
        dt: -1e-3,
        ..study.config
    };
    let mut bad_gains = AnyGains::default_for(ControllerKind::Pid);
    if let AnyGains::Pid(g) = &mut bad_gains {
        g.max_tilt = 3.0;
    }
    jobs[5].config = &bad_config;
    jobs[9].gains = &bad_gains;
    let mut summaries = blank(jobs.len());
    let err = batch::run(&jobs, &mut summaries, None).unwrap_err();
    assert_eq!(
        err,
        BatchError::Job {
            index: 5,
            error: Error::NotPositive {
                name: "dt",
                value: -1e-3
            }
        }
    );
    for (i, (job, got)) in jobs.iter().zip(&summaries).enumerate() {
        if i == 5 || i == 9 {
            assert_eq!(got.steps, usize::MAX, "job {i} left untouched");
        } else {
            assert!(same(got, &alone(job, 1).0), "job {i}");
        }
    }

    // outputs that do not fit: nothing runs
    let jobs = study.jobs();
    let mut short = blank(jobs.len() - 1);
    assert!(matches!(
        batch::run(&jobs, &mut short, None),
        Err(BatchError::Outputs(Error::Inconsistent {
            name: "summaries",
            ..
        }))
    ));
    assert_eq!(short[0].steps, usize::MAX);
    let mut summaries = blank(jobs.len());
    let mut data = vec![0.0; jobs.len() * 10 * WIDTH + 1];
    let t = Trajectories {
        data: &mut data,
        rows_per_run: 10,
        every: 1,
    };
    assert!(matches!(
        batch::run(&jobs, &mut summaries, Some(t)),
        Err(BatchError::Outputs(Error::Inconsistent {
            name: "trajectories",
            ..
        }))
    ));
    // too few rows per run: every job reports it, the first by index is returned
    let mut data = vec![0.0; jobs.len() * 10 * WIDTH];
    let t = Trajectories {
        data: &mut data,
        rows_per_run: 10,
        every: 1,
    };
    assert_eq!(
        batch::run(&jobs, &mut summaries, Some(t)),
        Err(BatchError::Job {
            index: 0,
            error: Error::Capacity {
                name: "rows_per_run",
                max: 10
            }
        })
    );
}

#[cfg(feature = "parallel")]
#[test]
fn parallel_batch_is_bit_identical_on_any_number_of_threads() {
    let study = Study::new();
    let jobs = study.jobs();
    let mut reference = blank(jobs.len());
    batch::run(&jobs, &mut reference, None).unwrap();
    let every = 5;
    let rows_per_run = jobs.iter().map(|j| j.rows(every)).max().unwrap();
    let mut reference_rows = vec![Real::NAN; jobs.len() * rows_per_run * WIDTH];
    batch::run(
        &jobs,
        &mut blank(jobs.len()),
        Some(Trajectories {
            data: &mut reference_rows,
            rows_per_run,
            every,
        }),
    )
    .unwrap();
    for threads in [0, 1, 2, 3] {
        let mut summaries = blank(jobs.len());
        batch::run_parallel(&jobs, &mut summaries, None, threads).unwrap();
        for (i, (a, b)) in summaries.iter().zip(&reference).enumerate() {
            assert!(same(a, b), "{threads} threads, job {i}");
        }
        let mut rows = vec![Real::NAN; reference_rows.len()];
        let mut summaries = blank(jobs.len());
        batch::run_parallel(
            &jobs,
            &mut summaries,
            Some(Trajectories {
                data: &mut rows,
                rows_per_run,
                every,
            }),
            threads,
        )
        .unwrap();
        assert!(summaries.iter().zip(&reference).all(|(a, b)| same(a, b)));
        assert!(
            rows.iter()
                .zip(&reference_rows)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{threads} threads: rows differ"
        );
    }
    // failures by lowest index in parallel too
    let mut jobs = jobs;
    let bad = SimConfig {
        dt: 0.0,
        ..study.config
    };
    jobs[30].config = &bad;
    jobs[7].config = &bad;
    let mut summaries = blank(jobs.len());
    assert!(matches!(
        batch::run_parallel(&jobs, &mut summaries, None, 2),
        Err(BatchError::Job { index: 7, .. })
    ));
    assert!(same(&summaries[8], &reference[8]));
}

/// A run cancelled from its own closure at sample 500 stops before the next step, with the samples and
/// summary of those 501 steps exactly as the uncancelled run has them.
#[test]
fn a_cancelled_run_stops_within_one_step_and_keeps_what_it_ran() {
    let study = Study::new();
    let job = study.jobs()[2];
    let (full, all_rows) = alone(&job, 1);
    let cancel = Cancel::new();
    let mut rows = Vec::new();
    let summary = job
        .run_cancellable(&cancel, |s| {
            rows.push(batch::row(s));
            if rows.len() == 501 {
                cancel.cancel();
            }
        })
        .unwrap();
    assert_eq!(summary.steps, 501);
    assert_eq!(summary.status, Status::Cancelled { t: 501.0 * 1e-3 });
    assert_eq!(rows[..], all_rows[..501]);
    assert_eq!(full.status, Status::Completed);
    // a flag set beforehand runs no step
    let summary = job
        .run_cancellable(&cancel, |_| panic!("no sample"))
        .unwrap();
    assert_eq!(
        (summary.steps, summary.status),
        (0, Status::Cancelled { t: 0.0 })
    );
}

/// Long runs (80 s each); another thread cancels once two have finished: the batch stops early, says so, and
/// the watch counted the finished jobs.
fn cancel_after_two(
    run: impl FnOnce(&[Job<'_>], &mut [Summary], &Watch) -> Result<(), BatchError>,
) {
    let study = Study {
        config: SimConfig::default(),
        ..Study::new()
    };
    let jobs: Vec<Job<'_>> = study
        .jobs()
        .into_iter()
        .filter(|j| j.plant == PlantModel::Paper)
        .collect();
    let mut summaries = blank(jobs.len());
    let watch = Watch::new();
    let result = std::thread::scope(|s| {
        s.spawn(|| {
            while watch.done() < 2 {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            watch.cancel.cancel();
        });
        run(&jobs, &mut summaries, &watch)
    });
    let Err(BatchError::Cancelled { finished }) = result else {
        panic!("{result:?}");
    };
    assert!(
        (2..jobs.len()).contains(&finished),
        "{finished} of {}",
        jobs.len()
    );
    assert_eq!(watch.done(), finished);
    let cancelled = summaries
        .iter()
        .filter(|s| matches!(s.status, Status::Cancelled { .. }))
        .count();
    let untouched = summaries.iter().filter(|s| s.steps == usize::MAX).count();
    assert_eq!(finished + cancelled + untouched, jobs.len());
}

#[test]
fn a_watched_batch_stops_when_cancelled_and_counts_what_finished() {
    cancel_after_two(|jobs, summaries, watch| batch::run_watched(jobs, summaries, None, watch));
    // not cancelled: every job counted, results as `run`'s
    let study = Study::new();
    let jobs = study.jobs();
    let (mut a, mut b) = (blank(jobs.len()), blank(jobs.len()));
    let watch = Watch::new();
    batch::run_watched(&jobs, &mut a, None, &watch).unwrap();
    batch::run(&jobs, &mut b, None).unwrap();
    assert_eq!(watch.done(), jobs.len());
    assert!(a.iter().zip(&b).all(|(a, b)| same(a, b)));
}

#[cfg(feature = "parallel")]
#[test]
fn a_watched_parallel_batch_stops_when_cancelled_and_counts_what_finished() {
    cancel_after_two(|jobs, summaries, watch| {
        batch::run_parallel_watched(jobs, summaries, None, 2, watch)
    });
    let study = Study::new();
    let jobs = study.jobs();
    let watch = Watch::new();
    batch::run_parallel_watched(&jobs, &mut blank(jobs.len()), None, 2, &watch).unwrap();
    assert_eq!(watch.done(), jobs.len());
}

#[test]
fn run_i_of_a_batch_draws_its_noise_from_seed_plus_i_wrapping() {
    let config = SimConfig::default();
    for (seed, i, want) in [(7u64, 0usize, 7u64), (7, 5, 12), (u64::MAX, 2, 1)] {
        let mut c = config;
        c.noise.seed = seed;
        let run = batch::run_config(&c, i);
        assert_eq!(run.noise.seed, want, "seed {seed}, run {i}");
        assert_eq!(batch::run_seed(seed, i), want);
        // nothing else of the configuration changes
        assert_eq!(
            SimConfig {
                noise: c.noise,
                ..run
            },
            c
        );
    }
    // the Monte Carlo study's rule is the same one
    assert_eq!(nnftsmc_core::montecarlo::run_seed(u64::MAX, 2), 1);
}

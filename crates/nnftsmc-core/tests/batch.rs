//! The batch runner gives what each job gives alone with `sim::run`, bit for bit, sequentially and on any
//! number of threads; kept samples are the samples; failures are reported by index without stopping the rest.

use nnftsmc_core::batch::{self, BatchError, Job, Trajectories, WIDTH};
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

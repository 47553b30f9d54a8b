//! The batch runner on 16 runs of sim 3 (80 s at 1 kHz each, NN-NFTSMC on the paper plant, mass errors
//! spread over ±25 %), summaries only: one thread, two threads, and the ratio of their medians printed at the
//! end (the target: ≥ 1.8× on 2 cores).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nnftsmc_core::batch::{self, Job};
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{AnyGains, ControllerKind};
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{SimConfig, Summary};
use nnftsmc_core::{QuadrotorParams, Real};
use std::hint::black_box;
use std::time::{Duration, Instant};

const RUNS: usize = 16;

struct Study {
    nominal: QuadrotorParams,
    gains: AnyGains,
    scenarios: Vec<Scenario>,
    config: SimConfig,
}

impl Study {
    fn new() -> Self {
        let scenarios = (0..RUNS)
            .map(|i| {
                let mut s = scenario::paper(3).unwrap();
                s.mass_error = -0.25 + 0.5 * i as Real / (RUNS - 1) as Real;
                s
            })
            .collect();
        Self {
            nominal: QuadrotorParams::default(),
            gains: AnyGains::default_for(ControllerKind::NnNftsmc),
            scenarios,
            config: SimConfig::default(),
        }
    }

    fn jobs(&self) -> Vec<Job<'_>> {
        self.scenarios
            .iter()
            .map(|scenario| Job {
                nominal: &self.nominal,
                plant: PlantModel::Paper,
                gains: &self.gains,
                scenario,
                config: &self.config,
            })
            .collect()
    }
}

fn run(jobs: &[Job<'_>], out: &mut [Summary], threads: usize) {
    batch::run_parallel(black_box(jobs), out, None, threads).unwrap();
}

fn batch_runs(c: &mut Criterion) {
    let study = Study::new();
    let jobs = study.jobs();
    let mut out = vec![jobs[0].run(|_| {}).unwrap(); RUNS];
    let mut g = c.benchmark_group("batch");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8))
        .throughput(Throughput::Elements(RUNS as u64));
    for threads in [1, 2] {
        g.bench_function(format!("16 sim-3 runs/{threads} thread(s)"), |b| {
            b.iter(|| run(&jobs, &mut out, threads))
        });
    }
    g.finish();

    // The ratio of medians over alternating repetitions (so that load from elsewhere hits both alike).
    let mut times = [Vec::new(), Vec::new()];
    for _ in 0..7 {
        for (k, threads) in [1, 2].into_iter().enumerate() {
            let t = Instant::now();
            run(&jobs, &mut out, threads);
            times[k].push(t.elapsed().as_secs_f64());
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (one, two) = (median(&mut times[0]), median(&mut times[1]));
    println!(
        "batch of {RUNS} sim-3 runs: 1 thread {:.3} s, 2 threads {:.3} s, speed-up {:.2}x \
         (median of 7 alternating repetitions; {} cores available)",
        one,
        two,
        one / two,
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
}

criterion_group!(benches, batch_runs);
criterion_main!(benches);

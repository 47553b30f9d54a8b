//! Monte Carlo robustness study of every controller on a perturbed seed simulation (default: sim 3).
//!
//! ```text
//! cargo run --release -p nnftsmc-core --example monte_carlo -- \
//!     [--runs 1000] [--seed 2022] [--sim 3] [--plant paper|rigid-body] [--threshold 0.02] \
//!     [--controllers nn-nftsmc,nftsmc,...] [--noise PRESET] [--noise-scale 1] [--dt 0.001] [--threads N] [--out docs/figures/monte_carlo.csv]
//! ```
//!
//! On the rigid-body plant NN-NFTSMC, NFTSMC and GFTSMC fly their flight gains for the nominal vehicle at the
//! control rate (`nnftsmc_core::flight`), as `simulate` does; every other controller, and every controller on
//! the paper plant, its defaults. Every controller flies the same draws ([`Perturbation::default`]: ±30 % mass and inertia, disturbance
//! amplitudes ±50 % with random phases, sensor noise with a fresh seed per run; `--noise` replaces that noise by a
//! state-estimate preset of `nnftsmc_core::noise` (e.g. `ekf-mocap`), `--noise-scale` multiplies the noise's
//! standard deviations; `--dt` is the control and plant period). The flight gains are designed for the
//! study's sensing (`AnyGains::for_vehicle_sensing` with the noise the draws fly). Writes one CSV row per run and prints a Markdown table per controller:
//! success rate (completed and steady-state RMS below `--threshold` metres), divergences by reason, and
//! percentiles of the RMSE and of the steady-state RMS over the completed runs. Runs are split over threads
//! by index; each run depends only on its seed, so the results do not depend on the thread count.

use nnftsmc_core::montecarlo::{self, Perturbation, RunResult, StudySummary};
use nnftsmc_core::noise::SensorNoise;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{AnyGains, ControllerKind, GainSet};
use nnftsmc_core::scenario;
use nnftsmc_core::sim::{Divergence, SimConfig, Status};
use nnftsmc_core::{QuadrotorParams, Real};
use std::io::Write;
use std::time::Instant;

struct Options {
    runs: usize,
    seed: u64,
    sim: u8,
    plant: PlantModel,
    threshold: Real,
    controllers: Vec<ControllerKind>,
    noise_scale: Real,
    noise: Option<String>,
    dt: Real,
    threads: usize,
    out: Option<String>,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        runs: 1000,
        seed: 2022,
        sim: 3,
        plant: PlantModel::Paper,
        threshold: montecarlo::CONVERGENCE_THRESHOLD,
        controllers: ControllerKind::ALL.to_vec(),
        noise_scale: 1.0,
        noise: None,
        dt: SimConfig::default().dt,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        out: None,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        let bad = |e: &dyn std::fmt::Display| format!("{flag}: {e}");
        match flag.as_str() {
            "--runs" => o.runs = value()?.parse().map_err(|e| bad(&e))?,
            "--seed" => o.seed = value()?.parse().map_err(|e| bad(&e))?,
            "--sim" => o.sim = value()?.parse().map_err(|e| bad(&e))?,
            "--plant" => o.plant = PlantModel::from_name(&value()?).map_err(|e| bad(&e))?,
            "--threshold" => o.threshold = value()?.parse().map_err(|e| bad(&e))?,
            "--noise-scale" => o.noise_scale = value()?.parse().map_err(|e| bad(&e))?,
            "--noise" => o.noise = Some(value()?),
            "--dt" => o.dt = value()?.parse().map_err(|e| bad(&e))?,
            "--threads" => o.threads = value()?.parse().map_err(|e| bad(&e))?,
            "--out" => o.out = Some(value()?),
            "--controllers" => {
                o.controllers = value()?
                    .split(',')
                    .map(|n| ControllerKind::from_name(n).map_err(|e| bad(&e)))
                    .collect::<Result<_, _>>()?
            }
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    Ok(o)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let o = parse()?;
    let base = scenario::paper(o.sim).ok_or("--sim must be 1, 2 or 3")?;
    let mut perturbation = Perturbation::default();
    if let Some(name) = &o.noise {
        perturbation.noise = SensorNoise::preset(name).map_err(|e| format!("--noise: {e}"))?;
    }
    perturbation.noise = perturbation.noise.scaled(o.noise_scale);
    perturbation.validate()?;
    let nominal = QuadrotorParams::default();
    let config = SimConfig {
        dt: o.dt,
        ..SimConfig::default()
    };
    let draws: Vec<_> = (0..o.runs)
        .map(|i| perturbation.draw(&base, montecarlo::run_seed(o.seed, i)))
        .collect::<Result<_, _>>()?;

    let mut csv = o
        .out
        .as_ref()
        .map(std::fs::File::create)
        .transpose()?
        .map(std::io::BufWriter::new);
    if let Some(w) = csv.as_mut() {
        writeln!(
            w,
            "controller,run,seed,mass_error,inertia_error_x,inertia_error_y,inertia_error_z,status,\
             diverged_at,rmse,steady_state_rms,max_error,saturation_fraction"
        )?;
    }
    eprintln!(
        "sim {}, plant {}, {} runs per controller, seed {}, {} threads, noise {:?}",
        o.sim,
        o.plant.name(),
        o.runs,
        o.seed,
        o.threads,
        perturbation.noise
    );
    let mut summaries = Vec::new();
    for &kind in &o.controllers {
        // As `simulate` does: on the rigid body, the flight gains for the nominal vehicle at the control rate
        // and the study's sensing (for the laws the rule covers); the defaults everywhere else.
        let (gains, _) = AnyGains::for_run(
            kind,
            GainSet::Auto,
            o.plant,
            &nominal,
            1.0 / config.dt,
            &perturbation.noise,
        )?;
        let start = Instant::now();
        let results = run_parallel(&draws, o.threads, |d| {
            montecarlo::run_draw(&nominal, o.plant, &gains, d, &config)
        })?;
        let elapsed = start.elapsed().as_secs_f64();
        if let Some(w) = csv.as_mut() {
            for (i, (r, d)) in results.iter().zip(&draws).enumerate() {
                let (status, at) = match r.status {
                    Status::Completed => ("completed", String::new()),
                    Status::Diverged { t, reason } => (reason.name(), format!("{t}")),
                    Status::Cancelled { t } => ("cancelled", format!("{t}")),
                };
                let e = d.scenario.inertia_error;
                writeln!(
                    w,
                    "{},{i},{},{},{},{},{},{status},{at},{:e},{:e},{:e},{}",
                    kind.name(),
                    r.seed,
                    d.scenario.mass_error,
                    e.x,
                    e.y,
                    e.z,
                    r.metrics.rmse_norm,
                    r.metrics.steady_state_rms_norm,
                    r.metrics.max_error.amax(),
                    r.metrics.saturation_fraction
                )?;
            }
        }
        let mut scratch = vec![0.0; results.len()];
        let s = montecarlo::summarize(&results, o.threshold, &mut scratch)?;
        eprintln!(
            "{}: {}/{} converged in {elapsed:.1} s",
            kind.name(),
            s.converged,
            s.runs
        );
        summaries.push((kind, s));
    }
    if let Some(mut w) = csv {
        w.flush()?;
    }
    print_table(&summaries, o.threshold);
    Ok(())
}

/// Runs `f` on every draw, `threads` workers taking indices in stripes; results in draw order.
fn run_parallel<D: Sync, F>(
    draws: &[D],
    threads: usize,
    f: F,
) -> Result<Vec<RunResult>, nnftsmc_core::Error>
where
    F: Fn(&D) -> Result<RunResult, nnftsmc_core::Error> + Sync,
{
    let threads = threads.max(1);
    let mut slots: Vec<Option<Result<RunResult, nnftsmc_core::Error>>> = vec![None; draws.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let f = &f;
                scope.spawn(move || {
                    (w..draws.len())
                        .step_by(threads)
                        .map(|i| (i, f(&draws[i])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (i, r) in h.join().expect("worker panicked") {
                slots[i] = Some(r);
            }
        }
    });
    slots
        .into_iter()
        .map(|r| r.expect("every index is run"))
        .collect()
}

fn print_table(summaries: &[(ControllerKind, StudySummary)], threshold: Real) {
    println!(
        "| controller | converged | diverged ({}) | RMSE p50 / p90 / p99 / max [m] | steady-state RMS p50 / p90 / p99 / max [m] |",
        Divergence::ALL.map(|d| d.name()).join(", ")
    );
    println!("|---|---|---|---|---|");
    for (kind, s) in summaries {
        let p = |q: &Option<montecarlo::Percentiles>| match q {
            Some(q) => format!(
                "{:.2e} / {:.2e} / {:.2e} / {:.2e}",
                q.p50, q.p90, q.p99, q.max
            ),
            None => "—".into(),
        };
        println!(
            "| {} | {}/{} ({:.1} %) | {} | {} | {} |",
            kind.name(),
            s.converged,
            s.runs,
            100.0 * s.success_rate(),
            s.diverged
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" / "),
            p(&s.rmse),
            p(&s.steady_state_rms)
        );
    }
    println!("\nConverged: completed and steady-state RMS of ‖e‖ over the final window below {threshold} m.");
}

//! Records (or checks) the results every performance change must keep: sims 1–3 for every controller on both
//! plants, all metrics, the step count, the status and the final state, printed exactly (shortest round-trip).
//!
//! ```text
//! cargo run --release -p nnftsmc-benches --example golden > golden.txt           # record
//! cargo run --release -p nnftsmc-benches --example golden -- --check golden.txt  # compare
//! ```
//!
//! `--check` prints the largest relative change of each quantity that moved, then the largest overall, and
//! exits non-zero if a status or a step count changed. (Relative change: `|new − old| / max(|old|, tiny)`.)
//!
//! `--perturb` (before the other arguments) moves the true plant's mass by one ulp: recording that and
//! checking it against an unperturbed record measures how far round-off alone moves each result (the
//! closed loops amplify it where the laws switch, saturate or clamp), the yardstick for "round-off" drift.

use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::registry::{AnyController, ControllerKind};
use nnftsmc_core::scenario;
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::{QuadrotorParams, Real, State};
use std::collections::BTreeMap;
use std::fmt::Write as _;

fn record(perturb: bool) -> Vec<(String, String)> {
    let nominal = QuadrotorParams::default();
    let mut out = Vec::new();
    for model in PlantModel::ALL {
        for &kind in ControllerKind::ALL {
            for n in 1..=3u8 {
                let sc = scenario::paper(n).unwrap();
                let mut params = sc.plant_params(&nominal).unwrap();
                if perturb {
                    params.mass = Real::from_bits(params.mass.to_bits() + 1);
                }
                let mut plant = AnyPlant::new(model, params).unwrap();
                let mut c = AnyController::with_defaults(&nominal, kind).unwrap();
                let mut last = State::default();
                let s = sim::run(&mut plant, &mut c, &sc, &SimConfig::default(), |x| {
                    last = x.state
                })
                .unwrap();
                let key = format!("{} {} sim{}", model.name(), kind.name(), n);
                let m = &s.metrics;
                let status = match s.status {
                    Status::Completed => "completed".to_string(),
                    Status::Diverged { t, reason } => format!("diverged:{}@{t:?}", reason.name()),
                    Status::Cancelled { t } => format!("cancelled@{t:?}"),
                };
                out.push((format!("{key} status"), status));
                out.push((format!("{key} steps"), s.steps.to_string()));
                let mut push = |name: &str, v: &[Real]| {
                    let mut line = String::new();
                    for x in v {
                        write!(line, "{x:?} ").unwrap();
                    }
                    out.push((format!("{key} {name}"), line.trim_end().to_string()));
                };
                push("rmse", m.rmse.as_slice());
                push("rmse_norm", &[m.rmse_norm]);
                push("iae", m.iae.as_slice());
                push("ise", m.ise.as_slice());
                push("itae", m.itae.as_slice());
                push("max_error", m.max_error.as_slice());
                push("steady_state_rms", m.steady_state_rms.as_slice());
                push("steady_state_rms_norm", &[m.steady_state_rms_norm]);
                push("attitude_rmse", m.attitude_rmse.as_slice());
                push("settling_time", &[m.settling_time]);
                push("effort", &m.effort);
                push("chattering", &m.chattering);
                push("saturation_fraction", &[m.saturation_fraction]);
                push("final_position", last.position.as_slice());
                push("final_velocity", last.velocity.as_slice());
                push("final_attitude", last.attitude.as_slice());
            }
        }
    }
    out
}

fn load(path: &str) -> BTreeMap<String, String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{path}: {e}"))
        .lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn numbers(v: &str) -> Vec<f64> {
    v.split(' ').map(|x| x.parse().unwrap()).collect()
}

fn main() {
    let mut args: Vec<String> = std::env::args().collect();
    let perturb = args.get(1).is_some_and(|a| a == "--perturb");
    if perturb {
        args.remove(1);
    }
    let rows = record(perturb);
    if args.len() < 3 || args[1] != "--check" {
        for (k, v) in &rows {
            println!("{k} = {v}");
        }
        return;
    }
    let old = load(&args[2]);
    // `--yardstick FILE`: a `--perturb` record of the same code as `old`
    let yard = (args.len() >= 5 && args[3] == "--yardstick").then(|| load(&args[4]));
    let (mut identical, mut broken) = (0, false);
    // per field name (the last word of the key): the worst relative change, where, and the yardstick's there
    let mut per_field: BTreeMap<String, (f64, String, f64)> = BTreeMap::new();
    let mut yard_worst: BTreeMap<String, f64> = BTreeMap::new();
    let (mut beyond, mut components) = (0, 0);
    // per run, the worst relative change of the headline metrics, and the yardstick's
    const HEADLINE: [&str; 5] = [
        "rmse_norm",
        "max_error",
        "iae",
        "settling_time",
        "steady_state_rms_norm",
    ];
    let mut per_run: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    for (k, v) in &rows {
        let Some(o) = old.get(k) else {
            println!("new key {k}");
            continue;
        };
        if k.ends_with(" status") || k.ends_with(" steps") {
            if o != v {
                println!("CHANGED {k}: {o} -> {v}");
                broken = true;
            } else {
                identical += 1;
            }
            continue;
        }
        let field = k.rsplit(' ').next().unwrap().to_string();
        let y = yard.as_ref().and_then(|y| y.get(k)).map(|y| numbers(y));
        for (i, (a, b)) in numbers(o).into_iter().zip(numbers(v)).enumerate() {
            components += 1;
            let rel = |b: f64| (b - a).abs() / a.abs().max(1e-300);
            let r = rel(b);
            let ry = y.as_ref().map_or(0.0, |y| rel(y[i]));
            let w = yard_worst.entry(field.clone()).or_insert(0.0);
            *w = w.max(ry);
            if y.is_some() && r > 10.0 * ry {
                beyond += 1;
            }
            if HEADLINE.contains(&field.as_str()) {
                let run = k.rsplit_once(' ').unwrap().0.to_string();
                let e = per_run.entry(run).or_insert((0.0, 0.0));
                *e = (e.0.max(r), e.1.max(ry));
            }
            let e = per_field
                .entry(field.clone())
                .or_insert((0.0, String::new(), 0.0));
            if r > e.0 {
                *e = (r, k.clone(), ry);
            }
        }
        if o == v {
            identical += 1;
        }
    }
    println!("largest relative change per quantity (with one-ulp-of-mass yardstick, worst over all runs):");
    for (f, (r, k, ry)) in &per_field {
        let yw = yard_worst[f];
        if yard.is_some() {
            println!(
                "{f:>22}: {r:.2e} ({k}; yardstick there {ry:.2e}); yardstick's largest {yw:.2e}"
            );
        } else {
            println!("{f:>22}: {r:.2e} ({k})");
        }
    }
    println!("per run, largest relative change of {HEADLINE:?} (yardstick):");
    for (run, (r, ry)) in &per_run {
        println!("{run:>28}: {r:.2e} ({ry:.2e})");
    }
    let worst = per_field.values().map(|e| e.0).fold(0.0, f64::max);
    println!(
        "{identical} of {} rows bit-identical; largest relative change {worst:.3e}",
        rows.len()
    );
    if yard.is_some() {
        println!(
            "{beyond} of {components} numbers moved more than 10x what one ulp of mass moves them"
        );
    }
    if broken {
        std::process::exit(1);
    }
}

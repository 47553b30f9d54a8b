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

use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::registry::{AnyController, ControllerKind};
use nnftsmc_core::scenario;
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::{QuadrotorParams, Real, State};
use std::collections::BTreeMap;
use std::fmt::Write as _;

fn record() -> Vec<(String, String)> {
    let nominal = QuadrotorParams::default();
    let mut out = Vec::new();
    for model in PlantModel::ALL {
        for &kind in ControllerKind::ALL {
            for n in 1..=3u8 {
                let sc = scenario::paper(n).unwrap();
                let mut plant = AnyPlant::new(model, sc.plant_params(&nominal).unwrap()).unwrap();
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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let rows = record();
    if args.len() < 3 || args[1] != "--check" {
        for (k, v) in &rows {
            println!("{k} = {v}");
        }
        return;
    }
    let old: BTreeMap<String, String> = std::fs::read_to_string(&args[2])
        .expect("readable golden file")
        .lines()
        .filter_map(|l| l.split_once(" = "))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let (mut worst, mut worst_key, mut identical, mut broken) = (0.0f64, String::new(), 0, false);
    // per field name (the last word of the key), the worst change and where
    let mut per_field: BTreeMap<String, (f64, String)> = BTreeMap::new();
    for (k, v) in &rows {
        let Some(o) = old.get(k) else {
            println!("new key {k}");
            continue;
        };
        if o == v {
            identical += 1;
            continue;
        }
        if k.ends_with(" status") || k.ends_with(" steps") {
            println!("CHANGED {k}: {o} -> {v}");
            broken = true;
            continue;
        }
        for (a, b) in o.split(' ').zip(v.split(' ')) {
            let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
            let rel = (b - a).abs() / a.abs().max(1e-300);
            let field = k.rsplit(' ').next().unwrap().to_string();
            let e = per_field.entry(field).or_insert((0.0, String::new()));
            if rel > e.0 {
                *e = (rel, k.clone());
            }
            if rel > worst {
                worst = rel;
                worst_key = k.clone();
            }
        }
    }
    for (f, (rel, k)) in &per_field {
        println!("{f:>22}: largest relative change {rel:.3e} ({k})");
    }
    println!(
        "{identical} of {} rows bit-identical; largest relative change {worst:.3e} ({worst_key})",
        rows.len()
    );
    if broken {
        std::process::exit(1);
    }
}

//! NN-NFTSMC (or any controller) on the rigid-body Monte Carlo draws of sim 3 under a state-estimate model,
//! with the flight gains designed for a chosen sensing: the study behind the *Sensing* part of
//! `nnftsmc_core::flight` and `docs/RELIABILITY.md` §4 (RMS against noise level).
//!
//! ```text
//! cargo run --release -p nnftsmc-core --example sensing_study -- CONTROLLER RUNS DT \
//!     [--noise PRESET] [--velocity SIGMA] [--scale K] [--design run|perfect|PRESET] [--seed S] \
//!     [--default-study] [--trace I] [--only I,J,...] [key=value ...]
//! ```
//!
//! The draws are `Perturbation::default()` with `mass_error` 0.3 and the given noise (`--noise PRESET`
//! scaled by `--scale`, or white velocity noise `--velocity`; `--default-study` keeps the default
//! perturbation's noise); run `i` is seed `run_seed(S, i)` (default `S = 11`). The flight gains are
//! designed for `--design` (default `ekf-mocap`; `run` = the draws' own noise), and `key=value` entries go
//! over them. Prints the converged count, the median and the largest steady-state RMS, and each draw that
//! did not converge. `--only I,J,...` flies those draws
//! alone; `--trace I` prints draw `I`'s every step as CSV instead (error, attitude, command,
//! observer estimates, saturation).

use nnftsmc_core::gains::Tunable;
use nnftsmc_core::montecarlo::{self, Perturbation};
use nnftsmc_core::noise::{SensorNoise, DEFAULT_PRESET};
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{AnyGains, ControllerKind, GainSet};
use nnftsmc_core::scenario;
use nnftsmc_core::sim::SimConfig;
use nnftsmc_core::{QuadrotorParams, Real};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err("usage: sensing_study CONTROLLER RUNS DT [options] [key=value ...]".into());
    }
    let kind = ControllerKind::from_name(&args[0])?;
    let runs: usize = args[1].parse()?;
    let dt: Real = args[2].parse()?;
    let mut p = Perturbation {
        mass_error: 0.3,
        noise: SensorNoise::none(),
        ..Perturbation::default()
    };
    let (mut scale, mut seed, mut design) = (1.0, 11u64, DEFAULT_PRESET.to_string());
    let mut trace: Option<usize> = None;
    let mut only: Option<Vec<usize>> = None;
    let mut overrides = Vec::new();
    let mut it = args[3..].iter();
    while let Some(a) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{a} needs a value"))
        };
        match a.as_str() {
            "--noise" => p.noise = SensorNoise::preset(&value()?)?,
            "--velocity" => p.noise.velocity = value()?.parse()?,
            "--scale" => scale = value()?.parse()?,
            "--design" => design = value()?,
            "--seed" => seed = value()?.parse()?,
            "--default-study" => p = Perturbation::default(),
            "--trace" => trace = Some(value()?.parse()?),
            "--only" => {
                only = Some(
                    value()?
                        .split(',')
                        .map(str::parse)
                        .collect::<Result<Vec<usize>, _>>()?,
                )
            }
            kv => overrides.push(kv.to_string()),
        }
    }
    p.noise = p.noise.scaled(scale);
    p.validate()?;
    let sensing = match design.as_str() {
        "run" => p.noise,
        name => SensorNoise::preset(name)?,
    };
    let nominal = QuadrotorParams::default();
    let base = scenario::paper(3).ok_or("sim 3")?;
    let config = SimConfig {
        dt,
        ..SimConfig::default()
    };
    let (mut gains, _) = AnyGains::for_run(
        kind,
        GainSet::Auto,
        PlantModel::RigidBody,
        &nominal,
        1.0 / dt,
        &sensing,
    )?;
    for kv in &overrides {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("{kv}: expected key=value"))?;
        let values = v
            .split(',')
            .map(str::parse)
            .collect::<Result<Vec<Real>, _>>()?;
        gains.set(k, &values)?;
    }
    if let Some(i) = trace {
        let d = p.draw(&base, montecarlo::run_seed(seed, i))?;
        let c = d.config(&config);
        println!("t,ex,ey,ez,roll,pitch,yaw,roll_d,pitch_d,thrust,tx,ty,tz,obs_px,obs_py,obs_pz,nn_pz,obs_ax,obs_ay,sat");
        d.job(&nominal, PlantModel::RigidBody, &gains, &c).run(|s| {
            let e = s.state.position - s.reference.position;
            let g = &s.output.diagnostics;
            println!(
                "{:.3},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{}",
                s.t, e.x, e.y, e.z, s.state.attitude.x, s.state.attitude.y, s.state.attitude.z,
                g.attitude_command.x, g.attitude_command.y, s.output.command.thrust,
                s.output.command.torque.x, s.output.command.torque.y, s.output.command.torque.z,
                g.position.observer_estimate.x, g.position.observer_estimate.y,
                g.position.observer_estimate.z, g.position.nn_estimate.z,
                g.attitude.observer_estimate.x, g.attitude.observer_estimate.y, s.saturated as u8
            );
        })?;
        return Ok(());
    }
    let indices: Vec<usize> = only.unwrap_or_else(|| (0..runs).collect());
    let runs = indices.len();
    let mut results = Vec::with_capacity(runs);
    for &i in &indices {
        let d = p.draw(&base, montecarlo::run_seed(seed, i))?;
        let r = montecarlo::run_draw(&nominal, PlantModel::RigidBody, &gains, &d, &config)?;
        if !r.converged(montecarlo::CONVERGENCE_THRESHOLD) {
            println!(
                "draw {i}: mass error {:.3}, inertia error {:?}: {:?}, steady RMS {:.4} m",
                d.scenario.mass_error,
                d.scenario.inertia_error.as_slice(),
                r.status,
                r.metrics.steady_state_rms_norm
            );
        }
        results.push(r);
    }
    let mut scratch = vec![0.0; runs];
    let s = montecarlo::summarize(&results, montecarlo::CONVERGENCE_THRESHOLD, &mut scratch)?;
    let mut steady: Vec<Real> = results
        .iter()
        .map(|r| r.metrics.steady_state_rms_norm)
        .collect();
    steady.sort_by(Real::total_cmp);
    println!(
        "{}: converged {}/{}, steady RMS median {:.4} m, max {:.4} m",
        kind.name(),
        s.converged,
        s.runs,
        steady[runs / 2],
        steady[runs - 1]
    );
    Ok(())
}

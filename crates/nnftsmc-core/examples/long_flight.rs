//! One hour at 1 kHz (3.6 M steps) with sensor noise: drift of the NN-NFTSMC's adapted weights `Ŵ` and
//! switching gain `η̂` without leakage, and their bounds with σ-modification or projection.
//!
//! ```text
//! cargo run --release -p nnftsmc-core --example long_flight -- \
//!     [--hours 1] [--seed 7] [--noise-scale 1] [--every 1000] [--out docs/figures/long_flight.csv]
//! ```
//!
//! The flight: sim 3's circle (`x_d = 0.5 cos(t/2)`, `y_d = 0.5 sin(t/2)`) held at `z_d = 1.5 m` for the
//! whole hour, with sim 3's acceleration disturbances, its +15 % mass and inertia errors and its initial
//! state, on the "paper" plant; sensor noise as in the Monte Carlo study (1 mm, 5 mm/s, 1 mrad, 5 mrad/s per
//! 1 kHz sample, times `--noise-scale`). Three configurations of the same default gains:
//!
//! - `none`: the paper's laws (no leakage, no bound);
//! - `sigma`: σ-modification, `σ = 0.001 /s` on `Ŵ` (a 1000 s time constant: slower than what the network
//!   learns) and `σ_η = 0.01 /s` on `η̂`, in both loops;
//! - `projection`: each loop's `‖Ŵ_i‖` and `η̂` bounded by twice the largest value the laws reach in a
//!   noise-free minute of the same flight (a rehearsal run first: the bound a designer could set from a
//!   clean test flight).
//!
//! Every `--every` steps one CSV row per configuration: time, RMS and maximum of the true `‖e‖` over the
//! rows' window, the column norms `‖Ŵ_i‖` of each loop, and `η̂` of each loop. A summary per configuration
//! goes to standard output.

use nnftsmc_core::controller::{ControlOutput, Controller};
use nnftsmc_core::montecarlo::Perturbation;
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{self, SimConfig};
use nnftsmc_core::trajectory::{Segment, Signal, Trajectory};
use nnftsmc_core::{math, QuadrotorParams, Real, Reference, State, Tunable};
use std::io::Write;

/// The NN-NFTSMC, recording its weights every `every` updates.
struct Probe {
    inner: NnNftsmc,
    every: usize,
    k: usize,
    /// `[‖Ŵ_x‖, ‖Ŵ_y‖, ‖Ŵ_z‖, ‖Ŵ_φ‖, ‖Ŵ_θ‖, ‖Ŵ_ψ‖]` at each recorded update.
    weights: Vec<[Real; 6]>,
}

impl Controller for Probe {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
        let out = self.inner.update(t, state, reference);
        if self.k % self.every == self.every - 1 {
            let p = self.inner.position_law().weights();
            let a = self.inner.attitude_law().weights();
            self.weights.push(core::array::from_fn(|i| {
                if i < 3 {
                    p.column(i).norm()
                } else {
                    a.column(i - 3).norm()
                }
            }));
        }
        self.k += 1;
        out
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.k = 0;
        self.weights.clear();
    }
    fn set_saturated(&mut self, saturated: bool) {
        self.inner.set_saturated(saturated);
    }
}

/// One CSV window: statistics of the true error and the adaptive gains at its end.
struct Window {
    t: Real,
    err_rms: Real,
    err_max: Real,
    eta_position: Real,
    eta_attitude: Real,
}

fn flight(hours: Real) -> Scenario {
    let sim3 = scenario::paper(3).expect("sim 3 exists");
    let circle = |phase| {
        Signal::new(&[Segment::sinusoid(0.0, 0.0, 0.5, 0.5, phase)]).expect("valid segment")
    };
    Scenario {
        duration: 3600.0 * hours,
        trajectory: Trajectory {
            x: circle(math::PI / 2.0),
            y: circle(0.0),
            z: Signal::constant(1.5),
            yaw: Signal::constant(0.0),
        },
        steady_state_window: 600.0,
        ..sim3
    }
}

/// The largest `‖Ŵ_i‖` and `η̂` of each loop after a noise-free minute of the same flight with the default
/// gains: `[position, attitude]` each.
fn rehearsal(
    scenario: &Scenario,
    nominal: &QuadrotorParams,
) -> nnftsmc_core::Result<[[Real; 2]; 2]> {
    let mut c = NnNftsmc::new(nominal, &NnNftsmcGains::default())?;
    let mut plant = EulerPlant::new(scenario.plant_params(nominal)?)?;
    let config = SimConfig {
        duration: Some(60.0),
        ..SimConfig::default()
    };
    sim::run(&mut plant, &mut c, scenario, &config, |_| {})?;
    let w =
        |m: &nalgebra::SMatrix<Real, 5, 3>| (0..3).map(|i| m.column(i).norm()).fold(0.0, Real::max);
    Ok([
        [
            w(c.position_law().weights()),
            c.position_law().eta_hat().amax(),
        ],
        [
            w(c.attitude_law().weights()),
            c.attitude_law().eta_hat().amax(),
        ],
    ])
}

fn configurations(rehearsed: &[[Real; 2]; 2]) -> Vec<(&'static str, NnNftsmcGains)> {
    let base = NnNftsmcGains::default();
    let with = |pairs: &[(&str, Real)]| {
        let mut g = base;
        for &(k, v) in pairs {
            g.set(k, &[v]).expect("known gain");
        }
        g
    };
    vec![
        ("none", base),
        (
            "sigma",
            with(&[
                ("position.rbf.leakage", 0.001),
                ("attitude.rbf.leakage", 0.001),
                ("position.eta.leakage", 0.01),
                ("attitude.eta.leakage", 0.01),
            ]),
        ),
        (
            "projection",
            with(&[
                ("position.rbf.weight_bound", 2.0 * rehearsed[0][0]),
                ("attitude.rbf.weight_bound", 2.0 * rehearsed[1][0]),
                ("position.eta.bound", 2.0 * rehearsed[0][1]),
                ("attitude.eta.bound", 2.0 * rehearsed[1][1]),
            ]),
        ),
    ]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut hours, mut seed, mut scale, mut every, mut out) = (1.0, 7u64, 1.0, 1000usize, None);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let v = it.next().ok_or(format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--hours" => hours = v.parse()?,
            "--seed" => seed = v.parse()?,
            "--noise-scale" => scale = v.parse()?,
            "--every" => every = v.parse()?,
            "--out" => out = Some(v.clone()),
            _ => return Err(format!("unknown option {flag}").into()),
        }
    }
    let scenario = flight(hours);
    let nominal = QuadrotorParams::default();
    let mut noise = Perturbation::default().noise.with_seed(seed);
    noise.position *= scale;
    noise.velocity *= scale;
    noise.attitude *= scale;
    noise.attitude_rate *= scale;
    let config = SimConfig {
        noise,
        ..SimConfig::default()
    };
    eprintln!(
        "{} s at {} Hz, noise {:?}",
        scenario.duration,
        1.0 / config.dt,
        noise
    );
    let mut csv = out
        .as_ref()
        .map(std::fs::File::create)
        .transpose()?
        .map(std::io::BufWriter::new);
    if let Some(w) = csv.as_mut() {
        writeln!(
            w,
            "config,t,err_rms,err_max,w_x,w_y,w_z,w_phi,w_theta,w_psi,eta_position,eta_attitude"
        )?;
    }
    let rehearsed = rehearsal(&scenario, &nominal)?;
    eprintln!(
        "noise-free rehearsal, 60 s: [max ‖Ŵ_i‖, η̂] position {:?}, attitude {:?}",
        rehearsed[0], rehearsed[1]
    );
    println!(
        "| configuration | status | ‖e‖ RMS, last 10 min [m] | max ‖e‖ after 60 s [m] | max ‖Ŵ_i‖ position at 1 min / 1 h | \
         max ‖Ŵ_i‖ attitude at 1 min / 1 h | η̂ position at 1 min / 1 h [m/s²] | η̂ attitude at 1 min / 1 h [rad/s²] | \
         torque chattering [N m/s] |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (name, gains) in configurations(&rehearsed) {
        let mut probe = Probe {
            inner: NnNftsmc::new(&nominal, &gains)?,
            every,
            k: 0,
            weights: Vec::new(),
        };
        let mut plant = EulerPlant::new(scenario.plant_params(&nominal)?)?;
        let mut windows = Vec::new();
        let (mut sum_sq, mut max, mut n, mut max_after_transient) = (0.0, 0.0 as Real, 0usize, 0.0);
        let start = std::time::Instant::now();
        let summary = sim::run(&mut plant, &mut probe, &scenario, &config, |s| {
            let e = math::norm3(&(s.state.position - s.reference.position));
            sum_sq += e * e;
            max = max.max(e);
            if s.t >= 60.0 {
                max_after_transient = Real::max(max_after_transient, e);
            }
            n += 1;
            if n == every {
                windows.push(Window {
                    t: s.t,
                    err_rms: math::sqrt(sum_sq / n as Real),
                    err_max: max,
                    eta_position: s.output.diagnostics.position.eta_hat.amax(),
                    eta_attitude: s.output.diagnostics.attitude.eta_hat.amax(),
                });
                (sum_sq, max, n) = (0.0, 0.0, 0);
            }
        })?;
        eprintln!(
            "{name}: {:?} after {} steps in {:.1} s",
            summary.status,
            summary.steps,
            start.elapsed().as_secs_f64()
        );
        if let Some(w) = csv.as_mut() {
            for (win, wt) in windows.iter().zip(&probe.weights) {
                writeln!(
                    w,
                    "{name},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                    win.t,
                    win.err_rms,
                    win.err_max,
                    wt[0],
                    wt[1],
                    wt[2],
                    wt[3],
                    wt[4],
                    wt[5],
                    win.eta_position,
                    win.eta_attitude
                )?;
            }
        }
        let at = |i: usize| (windows.get(i), probe.weights.get(i));
        let minute = (60_000 / every).saturating_sub(1);
        let (first, last) = (at(minute), at(windows.len().saturating_sub(1)));
        let fmt_pair = |f: &dyn Fn(&Window, &[Real; 6]) -> Real| match (first, last) {
            ((Some(w1), Some(x1)), (Some(w2), Some(x2))) => {
                format!("{:.3} / {:.3}", f(w1, x1), f(w2, x2))
            }
            _ => "—".into(),
        };
        println!(
            "| {name} | {:?} | {:.2e} | {:.2e} | {} | {} | {} | {} | {:.3} |",
            summary.status,
            summary.metrics.steady_state_rms_norm,
            max_after_transient,
            fmt_pair(&|_, x| x[0].max(x[1]).max(x[2])),
            fmt_pair(&|_, x| x[3].max(x[4]).max(x[5])),
            fmt_pair(&|w, _| w.eta_position),
            fmt_pair(&|w, _| w.eta_attitude),
            summary.metrics.chattering[1..]
                .iter()
                .fold(0.0, |a: Real, &b| a.max(b)),
        );
    }
    if let Some(mut w) = csv {
        w.flush()?;
    }
    Ok(())
}

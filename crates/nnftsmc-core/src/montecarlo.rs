//! Monte Carlo robustness study: random but reproducible variations of a base scenario, flown by any
//! controller, summarised as a success rate and error percentiles.
//!
//! **A draw** ([`Perturbation::draw`]) is a pure function of the base scenario, the perturbation and a seed:
//! the same three give the same scenario bit for bit. From [`Rng`] seeded with `seed` it takes, in this
//! order:
//!
//! 1. the relative mass error `Δm/m0 ~ U[−m, m]` and the inertia errors `ΔJ_i/J0_i ~ U[−j, j]`, `i = x, y, z`
//!    (they *replace* the base scenario's errors);
//! 2. for each disturbance channel, `x, y, z` then `φ, θ, ψ`: an amplitude factor `k ~ U[1 − a, 1 + a]` that
//!    scales the whole channel signal (every coefficient of every segment), then a phase `φ ~ U[0, 2π)` that
//!    replaces the phase of every sinusoidal segment of the channel (when [`Perturbation::random_phase`]);
//! 3. the seed of the sensor noise, a fresh `u64` (the standard deviations are the perturbation's).
//!
//! Every number is drawn whatever the options, so the layout of the stream never changes. Run `i` of a
//! study with seed `S` uses the seed `S + i` (wrapping); the generator's SplitMix64 seeding makes
//! neighbouring seeds unrelated. Every controller of a study flies the same draws (common random numbers),
//! so the comparison between controllers is paired.
//!
//! **A run** ([`run_draw`]) flies one draw with one controller on one plant model and keeps its status and
//! metrics ([`RunResult`]). It is the batch job of the draw ([`Draw::job`], run by [`Job::run`]), so a study
//! run through [`crate::batch`]'s runners — on any number of threads — gives the same results bit for bit. **Converged** means: the run completed (never left the envelope) and its
//! steady-state RMS position error `√(mean ‖e‖²)` over the scenario's final window is below a stated
//! threshold ([`RunResult::converged`]). [`summarize`] gives the success rate, the count of each divergence
//! reason and percentiles of the RMSE and of the steady-state RMS over the completed runs.
//!
//! Everything here is allocation-free: a study writes into a caller's slice ([`run_study`]), percentiles
//! sort a caller's scratch slice.

use crate::batch::Job;
use crate::error::{self, Error, Result};
use crate::math::PI;
use crate::metrics::Metrics;
use crate::noise::{Rng, SensorNoise};
use crate::params::QuadrotorParams;
use crate::plant::PlantModel;
use crate::registry::AnyGains;
use crate::scenario::Scenario;
use crate::sim::{Divergence, SimConfig, Status, Summary};
use crate::trajectory::{Segment, Signal, MAX_SEGMENTS};
use crate::{Real, Vec3};

/// The convergence threshold of the project's study: a steady-state RMS of `‖e‖` below 2 cm, the default
/// settling band of [`SimConfig`] (chosen as a plain engineering band before any study was run, not from
/// the results).
pub const CONVERGENCE_THRESHOLD: Real = 0.02;

/// How a draw varies the base scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbation {
    /// Half-width `m` of the uniform relative mass error (`0.3` = ±30 %), in `[0, 1)`.
    pub mass_error: Real,
    /// Half-width `j` of the uniform relative inertia error, per axis, in `[0, 1)`.
    pub inertia_error: Real,
    /// Relative spread `a` of each disturbance channel's amplitude, in `[0, 1]`.
    pub amplitude_spread: Real,
    /// Replace the phase of every sinusoidal disturbance segment by a uniform draw on `[0, 2π)`.
    pub random_phase: bool,
    /// Standard deviations of the sensor noise (its seed is drawn; the one here is ignored).
    pub noise: SensorNoise,
}

impl Default for Perturbation {
    /// The study of the project's reliability report: ±30 % mass and inertia errors, disturbance amplitudes
    /// ±50 % around the base's with random phases, and sensor noise of 1 mm, 5 mm/s, 1 mrad and 5 mrad/s
    /// (standard deviations per 1 kHz sample; see `docs/RELIABILITY.md`).
    fn default() -> Self {
        Self {
            mass_error: 0.3,
            inertia_error: 0.3,
            amplitude_spread: 0.5,
            random_phase: true,
            noise: SensorNoise {
                position: 1e-3,
                velocity: 5e-3,
                attitude: 1e-3,
                attitude_rate: 5e-3,
                ..SensorNoise::default()
            },
        }
    }
}

/// One draw: the scenario to fly and the sensor noise to fly it with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Draw {
    /// The seed it was drawn from.
    pub seed: u64,
    /// The perturbed scenario.
    pub scenario: Scenario,
    /// The sensor noise, with its drawn seed.
    pub noise: SensorNoise,
}

impl Draw {
    /// `base` with this draw's noise.
    pub fn config(&self, base: &SimConfig) -> SimConfig {
        SimConfig {
            noise: self.noise,
            ..*base
        }
    }

    /// The batch job that flies this draw with the controller `gains` are for, built from `nominal`, on a
    /// `model` plant; `config` must be [`Draw::config`] of the study's configuration (the job borrows it).
    pub fn job<'a>(
        &'a self,
        nominal: &'a QuadrotorParams,
        model: PlantModel,
        gains: &'a AnyGains,
        config: &'a SimConfig,
    ) -> Job<'a> {
        Job {
            nominal,
            plant: model,
            gains,
            scenario: &self.scenario,
            config,
        }
    }
}

fn fraction(name: &'static str, v: Real, rule: &'static str, closed: bool) -> Result<()> {
    error::non_negative(name, v)?;
    if v > 1.0 || (!closed && v == 1.0) {
        return Err(Error::OutOfRange {
            name,
            value: v,
            rule,
        });
    }
    Ok(())
}

impl Perturbation {
    /// Checks the perturbation once.
    ///
    /// # Errors
    /// [`Error`] naming `mass_error` or `inertia_error` (outside `[0, 1)`: a −100 % mass is no plant),
    /// `amplitude_spread` (outside `[0, 1]`), or a noise standard deviation (see [`SensorNoise::validate`]).
    pub fn validate(&self) -> Result<()> {
        fraction("mass_error", self.mass_error, "0 <= mass_error < 1", false)?;
        fraction(
            "inertia_error",
            self.inertia_error,
            "0 <= inertia_error < 1",
            false,
        )?;
        fraction(
            "amplitude_spread",
            self.amplitude_spread,
            "0 <= amplitude_spread <= 1",
            true,
        )?;
        self.noise.validate()
    }

    /// The draw of `seed` from `base` (see the module's docs for what is drawn, in which order).
    ///
    /// # Errors
    /// See [`Perturbation::validate`] and [`Scenario::validate`].
    pub fn draw(&self, base: &Scenario, seed: u64) -> Result<Draw> {
        self.validate()?;
        base.validate()?;
        let mut rng = Rng::new(seed);
        let mut scenario = *base;
        scenario.mass_error = rng.uniform_in(-self.mass_error, self.mass_error);
        let (j, mut inertia) = (self.inertia_error, Vec3::zeros());
        for e in inertia.iter_mut() {
            *e = rng.uniform_in(-j, j);
        }
        scenario.inertia_error = inertia;
        let a = self.amplitude_spread;
        let d = &mut scenario.disturbance;
        for signal in d.linear.iter_mut().chain(d.angular.iter_mut()) {
            let factor = rng.uniform_in(1.0 - a, 1.0 + a);
            let phase = rng.uniform_in(0.0, 2.0 * PI);
            *signal = perturb_signal(signal, factor, self.random_phase.then_some(phase))?;
        }
        let noise = self.noise.with_seed(rng.next_u64());
        Ok(Draw {
            seed,
            scenario,
            noise,
        })
    }
}

/// `signal` scaled by `factor`, with the phase of its sinusoidal segments replaced by `phase` when given.
fn perturb_signal(signal: &Signal, factor: Real, phase: Option<Real>) -> Result<Signal> {
    let segments = signal.segments();
    let mut out = [Segment::default(); MAX_SEGMENTS];
    for (o, s) in out.iter_mut().zip(segments) {
        *o = *s;
        o.poly = s.poly.map(|c| c * factor);
        o.sin_amplitude *= factor;
        o.exp_amplitude *= factor;
        if let (Some(p), true) = (phase, s.sin_amplitude != 0.0) {
            o.sin_phase = p;
        }
    }
    Signal::new(&out[..segments.len()])
}

/// The seed of run `index` of a study seeded `study_seed` (the batches' one rule, [`crate::batch::run_seed`]).
pub use crate::batch::run_seed;

/// What one run of a study keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunResult {
    /// The draw's seed.
    pub seed: u64,
    /// How the run ended.
    pub status: Status,
    /// Steps flown.
    pub steps: usize,
    /// Metrics over the steps flown (true state).
    pub metrics: Metrics,
}

impl RunResult {
    /// What a study keeps of the run of the draw seeded `seed`.
    pub fn new(seed: u64, summary: &Summary) -> Self {
        Self {
            seed,
            status: summary.status,
            steps: summary.steps,
            metrics: summary.metrics,
        }
    }

    /// Completed, and the steady-state RMS of `‖e‖` below `threshold` \[m\].
    pub fn converged(&self, threshold: Real) -> bool {
        self.status == Status::Completed && self.metrics.steady_state_rms_norm < threshold
    }
}

/// Flies `draw` with the controller `gains` are for, built from `nominal`, on a `model` plant that carries
/// the draw's true parameters, with `config` and the draw's noise.
///
/// # Errors
/// [`Error`] from the plant's or the controller's construction or from [`crate::sim::run`] (never a divergence:
/// that is the result's status).
pub fn run_draw(
    nominal: &QuadrotorParams,
    model: PlantModel,
    gains: &AnyGains,
    draw: &Draw,
    config: &SimConfig,
) -> Result<RunResult> {
    let config = draw.config(config);
    let summary = draw.job(nominal, model, gains, &config).run(|_| {})?;
    Ok(RunResult::new(draw.seed, &summary))
}

/// Runs `results.len()` draws of a study sequentially, run `i` from the seed [`run_seed`]`(study_seed, i)`,
/// writing each result into `results[i]`.
///
/// # Errors
/// As [`Perturbation::draw`] and [`run_draw`]; the first error stops the study.
#[allow(clippy::too_many_arguments)]
pub fn run_study(
    nominal: &QuadrotorParams,
    model: PlantModel,
    gains: &AnyGains,
    base: &Scenario,
    perturbation: &Perturbation,
    config: &SimConfig,
    study_seed: u64,
    results: &mut [RunResult],
) -> Result<()> {
    for (i, r) in results.iter_mut().enumerate() {
        let draw = perturbation.draw(base, run_seed(study_seed, i))?;
        *r = run_draw(nominal, model, gains, &draw, config)?;
    }
    Ok(())
}

/// Percentiles of a sample (nearest rank: the `p`-th percentile of `n` sorted values is the value of rank
/// `⌈p n / 100⌉`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    /// Median.
    pub p50: Real,
    /// 90th percentile.
    pub p90: Real,
    /// 99th percentile.
    pub p99: Real,
    /// Largest value.
    pub max: Real,
}

impl Percentiles {
    /// The percentiles of `values`, which are sorted in place; `None` when empty.
    pub fn of(values: &mut [Real]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        values.sort_unstable_by(|a, b| a.total_cmp(b));
        let n = values.len();
        let rank = |p: usize| values[(p * n).div_ceil(100).clamp(1, n) - 1];
        Some(Self {
            p50: rank(50),
            p90: rank(90),
            p99: rank(99),
            max: values[n - 1],
        })
    }
}

/// The summary of a study of one controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudySummary {
    /// Runs.
    pub runs: usize,
    /// Runs that completed.
    pub completed: usize,
    /// Runs that converged (see [`RunResult::converged`]).
    pub converged: usize,
    /// The convergence threshold on the steady-state RMS \[m\].
    pub threshold: Real,
    /// Diverged runs per reason, in the order of [`Divergence::ALL`].
    pub diverged: [usize; Divergence::ALL.len()],
    /// Percentiles of the RMSE of `‖e‖` over the completed runs \[m\].
    pub rmse: Option<Percentiles>,
    /// Percentiles of the steady-state RMS of `‖e‖` over the completed runs \[m\].
    pub steady_state_rms: Option<Percentiles>,
}

impl StudySummary {
    /// `converged / runs` (0 for no runs).
    pub fn success_rate(&self) -> Real {
        if self.runs == 0 {
            0.0
        } else {
            self.converged as Real / self.runs as Real
        }
    }
}

/// Summarises `results` against the convergence `threshold` \[m\], using `scratch` (at least
/// `results.len()` long) to sort.
///
/// # Errors
/// [`Error::Capacity`] naming `scratch` when it is too short; [`Error`] naming `threshold` when it is not
/// positive.
pub fn summarize(
    results: &[RunResult],
    threshold: Real,
    scratch: &mut [Real],
) -> Result<StudySummary> {
    error::positive("threshold", threshold)?;
    if scratch.len() < results.len() {
        return Err(Error::Capacity {
            name: "scratch",
            max: scratch.len(),
        });
    }
    let mut diverged = [0; Divergence::ALL.len()];
    let mut completed = 0;
    for r in results {
        match r.status {
            Status::Diverged { reason, .. } => {
                let i = Divergence::ALL
                    .iter()
                    .position(|&d| d == reason)
                    .unwrap_or(0);
                diverged[i] += 1;
            }
            Status::Completed => completed += 1,
            // an incomplete run is neither: it counts in `runs` only
            Status::Cancelled { .. } => {}
        }
    }
    let mut percentiles = |f: fn(&Metrics) -> Real| {
        let mut n = 0;
        for r in results.iter().filter(|r| r.status == Status::Completed) {
            scratch[n] = f(&r.metrics);
            n += 1;
        }
        Percentiles::of(&mut scratch[..n])
    };
    let rmse = percentiles(|m| m.rmse_norm);
    let steady_state_rms = percentiles(|m| m.steady_state_rms_norm);
    Ok(StudySummary {
        runs: results.len(),
        completed,
        converged: results.iter().filter(|r| r.converged(threshold)).count(),
        threshold,
        diverged,
        rmse,
        steady_state_rms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario;

    #[test]
    fn draws_are_pure_and_within_their_ranges() {
        let base = scenario::paper(3).unwrap();
        let p = Perturbation::default();
        let a = p.draw(&base, 11).unwrap();
        assert_eq!(a, p.draw(&base, 11).unwrap());
        assert_ne!(a, p.draw(&base, 12).unwrap());
        for seed in 0..200 {
            let d = p.draw(&base, seed).unwrap();
            assert!(d.scenario.mass_error.abs() <= 0.3);
            assert!(d.scenario.inertia_error.amax() <= 0.3);
            // sim 3's channels are 0.5 sin(ωt + φ): amplitude within ±50 %, phase in [0, 2π)
            let drawn = d.scenario.disturbance;
            let channels = drawn.linear.iter().chain(&drawn.angular);
            let base_channels = base
                .disturbance
                .linear
                .iter()
                .chain(&base.disturbance.angular);
            for (s, b) in channels.zip(base_channels) {
                let (seg, base_seg) = (s.segments()[0], b.segments()[0]);
                assert!((0.25..=0.75).contains(&seg.sin_amplitude), "{seg:?}");
                assert!((0.0..=2.0 * PI).contains(&seg.sin_phase));
                assert_eq!(seg.sin_frequency, base_seg.sin_frequency);
            }
            assert_eq!(d.noise.position, p.noise.position);
            assert_eq!(d.scenario.trajectory, base.trajectory);
        }
    }

    #[test]
    fn zero_perturbation_keeps_the_disturbance() {
        let base = scenario::paper(3).unwrap();
        let p = Perturbation {
            mass_error: 0.0,
            inertia_error: 0.0,
            amplitude_spread: 0.0,
            random_phase: false,
            noise: SensorNoise::none(),
        };
        let d = p.draw(&base, 5).unwrap();
        assert_eq!(d.scenario.disturbance, base.disturbance);
        assert_eq!(d.scenario.mass_error, 0.0);
        assert!(d.noise.is_zero());
    }

    #[test]
    fn bad_perturbations_are_named() {
        let base = scenario::paper(3).unwrap();
        let name = |p: Perturbation| p.draw(&base, 0).unwrap_err().parameter();
        let d = Perturbation::default();
        assert_eq!(
            name(Perturbation {
                mass_error: 1.0,
                ..d
            }),
            "mass_error"
        );
        assert_eq!(
            name(Perturbation {
                inertia_error: -0.1,
                ..d
            }),
            "inertia_error"
        );
        assert_eq!(
            name(Perturbation {
                amplitude_spread: Real::NAN,
                ..d
            }),
            "amplitude_spread"
        );
    }

    #[test]
    fn percentiles_use_nearest_rank() {
        let mut v: [Real; 10] = [10.0, 1.0, 9.0, 2.0, 8.0, 3.0, 7.0, 4.0, 6.0, 5.0];
        let p = Percentiles::of(&mut v).unwrap();
        assert_eq!((p.p50, p.p90, p.p99, p.max), (5.0, 9.0, 10.0, 10.0));
        assert!(Percentiles::of(&mut []).is_none());
        let mut one = [3.0];
        assert_eq!(Percentiles::of(&mut one).unwrap().p50, 3.0);
    }

    #[test]
    fn summary_counts_statuses() {
        let ok = |rms: Real| RunResult {
            seed: 0,
            status: Status::Completed,
            steps: 10,
            metrics: Metrics {
                steady_state_rms_norm: rms,
                rmse_norm: 2.0 * rms,
                ..Metrics::default()
            },
        };
        let bad = RunResult {
            status: Status::Diverged {
                t: 1.0,
                reason: Divergence::Tilt,
            },
            ..ok(0.0)
        };
        // a cancelled run (a stopped study) is neither completed nor diverged, and never converged
        let cancelled = RunResult {
            status: Status::Cancelled { t: 0.5 },
            ..ok(0.001)
        };
        let results = [ok(0.001), ok(0.5), bad, ok(0.002), cancelled];
        let mut scratch = [0.0; 5];
        let s = summarize(&results, 0.01, &mut scratch).unwrap();
        assert_eq!((s.runs, s.completed, s.converged), (5, 3, 2));
        assert_eq!(s.diverged[1], 1);
        assert_eq!(s.diverged.iter().sum::<usize>(), 1);
        assert_eq!(s.steady_state_rms.unwrap().max, 0.5);
        assert_eq!(s.rmse.unwrap().p50, 0.004);
        assert!((s.success_rate() - 0.4).abs() < 1e-6);
        assert_eq!(
            summarize(&results, 0.01, &mut scratch[..2])
                .unwrap_err()
                .parameter(),
            "scratch"
        );
    }
}

//! Finite-time convergence on a double integrator `ẍ = u + d(t)` (three channels, `G = I`, `F = 0`) with a
//! bounded, time-varying disturbance and a moving reference:
//!
//! - the known-bound NFTSMC law (eq. 21, `K2` above the bound) reaches `s = 0`, then `e = 0`;
//! - the NN-NFTSMC law (eq. 35) does the same without being told the bound (observer, network and `η̂`).
//!
//! In discrete time (1 kHz, `sign(s)`) "zero" means a small band: the test asserts that `|s|` and `|e|` enter
//! their bands within a few seconds and never leave them again over the rest of a 20 s run, and that `s`
//! gets there first (the error then slides to zero along `s = 0`).

use nnftsmc_core::cascade::{LoopInput, LoopLaw};
use nnftsmc_core::math;
use nnftsmc_core::nftsmc::{NftsmcGains, NftsmcLaw};
use nnftsmc_core::nn_nftsmc::{NnLoopGains, NnNftsmcGains, NnNftsmcLaw};
use nnftsmc_core::{Real, Vec3};

const DT: Real = 1e-3;
const DURATION: Real = 20.0;

/// Bounded by 0.6 on every channel.
fn disturbance(t: Real) -> Vec3 {
    Vec3::new(
        0.5 * math::sin(0.7 * t),
        0.4 * math::cos(1.1 * t) + 0.2,
        -0.6 * math::sin(0.5 * t + 1.0),
    )
}

/// `(x_d, ẋ_d, ẍ_d)`.
fn reference(t: Real) -> (Vec3, Vec3, Vec3) {
    (
        Vec3::new(0.3 * math::sin(0.8 * t), 0.2 * math::cos(0.5 * t), 0.1 * t),
        Vec3::new(0.24 * math::cos(0.8 * t), -0.1 * math::sin(0.5 * t), 0.1),
        Vec3::new(-0.192 * math::sin(0.8 * t), -0.05 * math::cos(0.5 * t), 0.0),
    )
}

/// What the law sees at `t` with the integrator at `(x, v)`: the model is exact (`G = I`, `F = 0`).
fn loop_input(t: Real, x: Vec3, v: Vec3, applied: Vec3) -> LoopInput {
    let (xd, vd, ad) = reference(t);
    LoopInput {
        error: x - xd,
        error_rate: v - vd,
        rate: v,
        reference_acceleration: ad,
        model_acceleration: Vec3::zeros(),
        applied_input: applied,
    }
}

/// The double integrator, kept in `f64` whatever `Real` is: in `f32` the step `x += v dt` (1e-4 m at 0.1 m/s)
/// on positions of 2 m rounds by the same amount every step, a drift of ~1e-4 m/s that is the harness's,
/// not the law's. The law sees the state rounded to `Real`, as from a sensor.
struct Integrator {
    x: nalgebra::Vector3<f64>,
    v: nalgebra::Vector3<f64>,
}

impl Integrator {
    fn at(x: Vec3) -> Self {
        Self {
            x: x.cast(),
            v: nalgebra::Vector3::zeros(),
        }
    }

    fn state(&self) -> (Vec3, Vec3) {
        (self.x.cast(), self.v.cast())
    }

    /// Exact for the acceleration `a` held over the step `h`.
    fn step(&mut self, a: Vec3, h: Real) {
        let (a, h): (nalgebra::Vector3<f64>, f64) = (a.cast(), nalgebra::convert(h));
        self.x += self.v * h + a * (0.5 * h * h);
        self.v += a * h;
    }
}

struct Convergence {
    /// Last time `‖s‖∞` was outside its band [s].
    s_time: Real,
    /// Last time `‖e‖∞` was outside its band [s].
    e_time: Real,
    /// Largest `‖e‖∞` over the final 5 s.
    final_error: Real,
}

fn fly(law: &mut impl LoopLaw, s_band: Real, e_band: Real) -> Convergence {
    let mut plant = Integrator::at(Vec3::new(1.0, -0.5, 0.3));
    let mut applied = Vec3::zeros();
    let (mut s_time, mut e_time, mut final_error): (Real, Real, Real) = (0.0, 0.0, 0.0);
    let n = (DURATION / DT) as usize;
    for k in 0..n {
        let t = k as Real * DT;
        let (x, v) = plant.state();
        let input = loop_input(t, x, v, applied);
        let out = law.step(&input, if k == 0 { 0.0 } else { DT });
        assert!(
            out.output.iter().all(|u| u.is_finite()),
            "non-finite at {t}"
        );
        if out.s.amax() > s_band {
            s_time = t;
        }
        let e = input.error.amax();
        if e > e_band {
            e_time = t;
        }
        if t > DURATION - 5.0 {
            final_error = final_error.max(e);
        }
        // the disturbance taken at mid-step
        plant.step(out.output + disturbance(t + 0.5 * DT), DT);
        applied = out.output;
    }
    Convergence {
        s_time,
        e_time,
        final_error,
    }
}

fn check(name: &str, c: &Convergence, e_band: Real) {
    eprintln!(
        "{name}: |s| in band from {:.3} s, |e| < {e_band:e} from {:.3} s, final max |e| {:e}",
        c.s_time, c.e_time, c.final_error
    );
    assert!(c.s_time < 5.0, "{name}: s left its band at {}", c.s_time);
    assert!(c.e_time < 8.0, "{name}: e left its band at {}", c.e_time);
    assert!(c.s_time <= c.e_time, "{name}: e converged before s");
    assert!(c.final_error < e_band);
}

/// `(s band, e band)`: the same for f32 and f64 (the floors are set by the 1 kHz switching, not round-off).
fn bands() -> (Real, Real) {
    (1e-3, 1e-4)
}

#[test]
fn known_bound_nftsmc_reaches_the_surface_then_the_origin() {
    let mut gains = NftsmcGains::default().position;
    gains.k2 = Vec3::repeat(0.8); // the disturbance bound 0.6 plus a margin δ = 0.2
    let mut law = NftsmcLaw::new(&gains).unwrap();
    let (s_band, e_band) = bands();
    check("nftsmc", &fly(&mut law, s_band, e_band), e_band);
}

#[test]
fn nn_nftsmc_converges_without_the_bound() {
    let gains: NnLoopGains = NnNftsmcGains::default().position;
    let mut law = NnNftsmcLaw::<5>::new(&gains).unwrap();
    let (s_band, e_band) = bands();
    let c = fly(&mut law, s_band, e_band);
    check("nn-nftsmc", &c, e_band);
    // observer and network together carry the disturbance: d̂ + D̂ ≈ d at the end of the run
    let lumped = law.observer_estimate() + law.network().estimate();
    let d = disturbance(DURATION - DT);
    eprintln!(
        "final d̂ + D̂ = {lumped:?}, d = {d:?}, η̂ = {:?}",
        law.eta_hat()
    );
    assert!((lumped - d).amax() < 0.05 * 0.6);
}

#[test]
fn known_bound_nftsmc_without_a_large_enough_bound_does_not_converge_as_well() {
    // the contrapositive, so the test above can fail: K2 far below the disturbance bound leaves a
    // visible error (the linear K1 s term alone only attenuates the disturbance)
    let mut gains = NftsmcGains::default().position;
    gains.k2 = Vec3::zeros();
    let mut law = NftsmcLaw::new(&gains).unwrap();
    let (s_band, e_band) = bands();
    let c = fly(&mut law, s_band, e_band);
    eprintln!("nftsmc, K2 = 0: final max |e| {:e}", c.final_error);
    assert!(c.final_error > 10.0 * e_band);
}

/// SPEC §2.6 in the ideal case the seed's argument covers: the position law of the defaults flies a double
/// integrator that is exactly its model (no disturbance), its input applied as computed. The law acts channel
/// by channel, so does the argument: each channel's `½ s_i²` must not increase on any step until `|s_i|` first
/// reaches 3e-3, and `‖s‖` must then stay in the quasi-sliding band. The argument is in continuous time, so
/// the test steps at 0.1 ms; at the paper's 1 ms the discrete steps can overshoot `s = 0` when the surface is
/// stiff (`ṡ` carries `2α|e| ė`) and widen the band (printed, not asserted). In the cascade
/// the position loop's input is realised through the attitude loop, with its lag, which the argument does not
/// cover either (see `controller_closed_loop.rs`).
#[test]
fn half_s_squared_decreases_when_the_law_is_applied_exactly() {
    let (all_in, rises, band) = descend(1e-3);
    eprintln!("1 ms: every channel reached by {all_in:.4} s, rises before {rises:?}; then ‖s‖ ≤ {band:.2e}");
    let (all_in, rises, band) = descend(1e-4);
    eprintln!("0.1 ms: every channel reached by {all_in:.4} s, rises before {rises:?}; then ‖s‖ ≤ {band:.2e}");
    assert!(all_in < 1.0, "reached only at {all_in} s");
    assert_eq!(rises, [0; 3]);
    assert!(band < 1e-2, "left the band: ‖s‖ = {band}");
}

/// Flies the double integrator for 2 s at step `h` [s]: when every channel has reached `|s_i| ≤ 3e-3` [s],
/// how often each `|s_i|` rose before it did, and the largest `‖s‖` after.
fn descend(h: Real) -> (Real, [usize; 3], Real) {
    let gains: NnLoopGains = NnNftsmcGains::default().position;
    let mut law = NnNftsmcLaw::<5>::new(&gains).unwrap();
    let mut plant = Integrator::at(Vec3::new(1.0, -0.5, 0.3));
    let mut applied = Vec3::zeros();
    let mut previous = Vec3::repeat(Real::INFINITY);
    let mut reached: [Option<usize>; 3] = [None; 3];
    let (mut rises, mut band, mut all_in) = ([0usize; 3], 0.0 as Real, None);
    for k in 0..(2.0 / h) as usize {
        let t = k as Real * h;
        let (x, v) = plant.state();
        let input = loop_input(t, x, v, applied);
        let out = law.step(&input, if k == 0 { 0.0 } else { h });
        for i in 0..3 {
            let s = out.s[i].abs();
            match reached[i] {
                None if s <= 3e-3 => reached[i] = Some(k),
                None => rises[i] += usize::from(s > previous[i]),
                Some(_) => {}
            }
            previous[i] = s;
        }
        if reached.iter().all(Option::is_some) {
            all_in.get_or_insert(k);
            band = band.max(out.s.norm());
        }
        plant.step(out.output, h);
        applied = out.output;
    }
    let all_in = all_in.expect("a channel never reached |s| = 3e-3") as Real * h;
    (all_in, rises, band)
}

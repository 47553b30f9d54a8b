//! The NN-NFTSMC law's adaptive parts evaluated by hand: one and two steps of the weight law and the
//! switching-gain law (eq. 36), the network output (eq. 33), the observer's wiring (eq. 28 fed with
//! `F + G u + D̂`), the control law (eq. 35), and the anti-windup freeze.
// Index loops mirror the math: `i` is the channel, `j` the neuron.
#![allow(clippy::needless_range_loop)]

use nnftsmc_core::cascade::{LoopInput, LoopLaw};
use nnftsmc_core::math;
use nnftsmc_core::nn_nftsmc::{NnLoopGains, NnNftsmcGains, NnNftsmcLaw};
use nnftsmc_core::observer::DisturbanceObserver;
use nnftsmc_core::{Real, Vec3};

const N: usize = 4;

fn gains() -> NnLoopGains {
    let mut g = NnNftsmcGains::default().position;
    g.surface.alpha = Vec3::new(0.7, 1.2, 0.4);
    g.surface.beta = Vec3::new(0.5, 0.3, 0.9);
    g.rbf.learning_rate = 2.5;
    g.rbf.width = 0.8;
    g.rbf.error_span = 0.4;
    g.rbf.rate_span = 1.5;
    g.eta.rate = 0.7;
    g.eta.initial = 0.1;
    g
}

fn tol() -> Real {
    if cfg!(feature = "f32") {
        1e-5
    } else {
        1e-12
    }
}

/// `ξ_j` on `[−1, 1]`, `N` evenly spaced.
fn xi(j: usize) -> Real {
    -1.0 + 2.0 * j as Real / (N - 1) as Real
}

/// The basis of eq. 29 by hand, for channel input `(e, ė)`.
fn basis(g: &NnLoopGains, e: Real, ed: Real) -> [Real; N] {
    core::array::from_fn(|j| {
        let du = e / g.rbf.error_span - xi(j);
        let dw = ed / g.rbf.rate_span - xi(j);
        math::exp(-(du * du + dw * dw) / (g.rbf.width * g.rbf.width))
    })
}

/// `s`, `|ė|^(γ2−1)` by hand (eq. 15).
fn surface(g: &NnLoopGains, i: usize, e: Real, ed: Real) -> (Real, Real) {
    let sg = &g.surface;
    let s = e + sg.alpha[i] * math::sig(e, sg.gamma1) + sg.beta[i] * math::sig(ed, sg.gamma2);
    (s, math::abs_pow(ed, sg.gamma2 - 1.0))
}

fn input(e: Vec3, ed: Vec3, applied: Vec3) -> LoopInput {
    LoopInput {
        error: e,
        error_rate: ed,
        rate: ed + Vec3::new(0.1, 0.0, -0.2),
        reference_acceleration: Vec3::new(0.3, -0.1, 0.05),
        model_acceleration: Vec3::new(-0.02, 0.01, 0.0),
        applied_input: applied,
    }
}

#[test]
fn weight_and_gain_laws_match_hand_evaluation() {
    let g = gains();
    let mut law = NnNftsmcLaw::<N>::new(&g).unwrap();
    let mut observer = DisturbanceObserver::new(g.observer).unwrap();
    let dt: Real = 0.01;
    let steps = [
        (Vec3::new(0.2, -0.1, 0.05), Vec3::new(-0.3, 0.4, 0.0)),
        (Vec3::new(0.18, -0.08, 0.05), Vec3::new(-0.25, 0.35, 0.1)),
        (Vec3::new(0.15, -0.05, 0.06), Vec3::new(-0.2, 0.3, 0.12)),
    ];
    // by hand: weights, η̂ and the previous step's F + D̂ and G u
    let mut w = [[0.0 as Real; N]; 3];
    let mut eta = g.eta.initial;
    let mut last_model = Vec3::zeros();
    let mut applied = Vec3::zeros();
    for (k, &(e, ed)) in steps.iter().enumerate() {
        let step_dt = if k == 0 { 0.0 } else { dt };
        let inp = input(e, ed, applied);
        let out = law.step(&inp, step_dt);

        let d_hat = observer.step(&inp.rate, &(last_model + applied), step_dt);
        let mut d_nn = Vec3::zeros();
        let mut eta_growth = 0.0;
        let mut s = Vec3::zeros();
        for i in 0..3 {
            let (si, pd) = surface(&g, i, e[i], ed[i]);
            s[i] = si;
            let h = basis(&g, e[i], ed[i]);
            // dŴ_i/dt = Γ h γ2 β_i |ė_i|^(γ2−1) s_i
            let drive = g.surface.gamma2 * g.surface.beta[i] * pd * si;
            for j in 0..N {
                w[i][j] += step_dt * g.rbf.learning_rate * h[j] * drive;
                d_nn[i] += w[i][j] * h[j];
            }
            // dη̂/dt = λ Σ_i β_i |s_i| |ė_i|^(γ2−1), one η̂ for the loop
            eta_growth += g.eta.rate * g.surface.beta[i] * math::abs(si) * pd;
        }
        eta += step_dt * eta_growth;

        for i in 0..3 {
            for j in 0..N {
                let got = law.weights()[(j, i)];
                assert!(
                    (got - w[i][j]).abs() < tol(),
                    "step {k}: W[{j},{i}] {got} vs {}",
                    w[i][j]
                );
            }
        }
        assert!((out.nn_estimate - d_nn).amax() < tol(), "step {k}: D̂");
        assert!(
            (out.eta_hat - Vec3::repeat(eta)).amax() < tol(),
            "step {k}: η̂"
        );
        assert!(
            (out.observer_estimate - d_hat).amax() < tol(),
            "step {k}: d̂"
        );
        assert!((out.s - s).amax() < tol(), "step {k}: s");

        // eq. 35 with G = I
        let sg = &g.surface;
        for i in 0..3 {
            let eq = (1.0 + sg.alpha[i] * sg.gamma1 * math::abs_pow(e[i], sg.gamma1 - 1.0))
                * math::sig(ed[i], 2.0 - sg.gamma2)
                / (sg.beta[i] * sg.gamma2);
            let u = -(inp.model_acceleration[i] + d_nn[i] + d_hat[i]
                - inp.reference_acceleration[i]
                + eq
                + g.k1[i] * s[i]
                + eta * math::sign(s[i]));
            assert!((out.output[i] - u).abs() < tol() * 10.0, "step {k}: u[{i}]");
            assert!((out.equivalent[i] + out.switching[i] - out.output[i]).abs() < tol());
        }
        last_model = inp.model_acceleration + d_nn;
        applied = out.output;
    }
    assert!(law.weights().iter().any(|&w| w != 0.0), "the weights moved");
}

#[test]
fn adaptation_freezes_while_saturated_only_when_asked() {
    let (e, ed) = (Vec3::new(0.2, -0.1, 0.05), Vec3::new(-0.3, 0.4, 0.2));
    for freeze in [false, true] {
        let mut g = gains();
        g.freeze_when_saturated = freeze;
        let mut law = NnNftsmcLaw::<N>::new(&g).unwrap();
        law.step(&input(e, ed, Vec3::zeros()), 0.0);
        law.set_saturated(true);
        law.step(&input(e, ed, Vec3::zeros()), 0.01);
        let moved = law.weights().iter().any(|&w| w != 0.0);
        assert_eq!(moved, !freeze, "freeze = {freeze}");
        assert_eq!(law.eta_hat().x > g.eta.initial, !freeze);
        // back out of saturation, learning resumes
        law.set_saturated(false);
        law.step(&input(e, ed, Vec3::zeros()), 0.01);
        assert!(law.weights().iter().any(|&w| w != 0.0));
        law.reset();
        assert!(law.weights().iter().all(|&w| w == 0.0));
        assert_eq!(law.eta_hat(), Vec3::repeat(g.eta.initial));
    }
}

#[test]
fn the_network_input_options_evaluate_the_basis_where_they_say() {
    use nnftsmc_core::gains::Tunable;
    use nnftsmc_core::nn_nftsmc::NetworkInput;
    let (e, ed) = (Vec3::new(0.2, -0.1, 0.05), Vec3::new(-0.3, 0.4, 0.0));
    let x = input(e, ed, Vec3::zeros());
    for (mode, u, w) in [
        (NetworkInput::Error, e, ed),
        (NetworkInput::Rate, x.rate, x.rate),
        (NetworkInput::ReferenceRate, x.rate - ed, x.rate - ed),
    ] {
        let mut g = gains();
        g.network_input = mode;
        let mut law = NnNftsmcLaw::<N>::new(&g).unwrap();
        law.step(&x, 0.0);
        for i in 0..3 {
            // the rate modes put ẋ / Ė on both coordinates: (ẋ E/Ė) / E = ẋ / Ė
            let (ui, wi) = if mode == NetworkInput::Error {
                (u[i], w[i])
            } else {
                (u[i] * g.rbf.error_span / g.rbf.rate_span, w[i])
            };
            let h = basis(&g, ui, wi);
            for j in 0..N {
                let got = law.network().basis()[(j, i)];
                assert!(
                    (got - h[j]).abs() < tol(),
                    "{mode:?} {i} {j}: {got} vs {}",
                    h[j]
                );
            }
        }
    }
    let mut g = NnNftsmcGains::default();
    g.set("position.network_input", &[1.0]).unwrap();
    assert_eq!(g.position.network_input, NetworkInput::Rate);
    let mut out = [0.0; 3];
    assert_eq!(g.get("position.network_input", &mut out), Some(1));
    assert_eq!(out[0], 1.0);
    for bad in [0.5, 3.0, -1.0, Real::NAN] {
        assert_eq!(
            g.set("attitude.network_input", &[bad])
                .unwrap_err()
                .parameter(),
            "attitude.network_input"
        );
    }
}

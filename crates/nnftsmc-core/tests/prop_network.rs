//! Property: the RBF network (eq. 29–33) and the adaptive laws (eq. 36) stay finite over any sequence of
//! finite inputs within the documented ranges, and the projection keeps its bounds:
//!
//! - network gains `Γ ∈ [0, 100]`, width `σ ∈ [0.01, 10]`, spans `E, Ė ∈ [10⁻³, 10³]`, leakage
//!   `σ_W ∈ [0, 10] /s`, weight bound `0` (none) or `[10⁻³, 10³]`;
//! - switching-gain gains `λ ∈ [0, 100]`, `η̂0 ∈ [0, 10]`, leakage `[0, 10] /s`, bound `0` (none) or
//!   `η̂0 + [10⁻³, 10³]`, per loop or per channel;
//! - periods `dt ∈ [10⁻⁵, 10⁻²] s` (so `σ dt ≤ 0.1`: explicit Euler of the leakage is contractive);
//! - errors, error rates and drives `|·| ≤ 10⁶` (drives `≥ 0` for `η̂`, as eq. 36 makes them), 32 steps;
//! - 1, 5 and 9 neurons per channel.

mod prop_support;

use nnftsmc_core::rbf::{AdaptiveGain, EtaGains, RbfGains, RbfNetwork};
use nnftsmc_core::{Real, Vec3};
use prop_support::{finite, gain, value, vec3};
use proptest::prelude::*;

fn bound() -> impl Strategy<Value = Real> {
    prop_oneof![Just(0.0 as Real), gain(1e-3, 1e3)]
}

fn rbf_gains() -> impl Strategy<Value = RbfGains> {
    (
        prop_oneof![Just(0.0 as Real), gain(1e-3, 100.0)],
        gain(0.01, 10.0),
        gain(1e-3, 1e3),
        gain(1e-3, 1e3),
        prop_oneof![Just(0.0 as Real), gain(1e-3, 10.0)],
        bound(),
    )
        .prop_map(
            |(learning_rate, width, error_span, rate_span, leakage, weight_bound)| RbfGains {
                learning_rate,
                width,
                error_span,
                rate_span,
                leakage,
                weight_bound,
            },
        )
}

fn eta_gains() -> impl Strategy<Value = EtaGains> {
    (
        prop_oneof![Just(0.0 as Real), gain(1e-3, 100.0)],
        prop_oneof![Just(0.0 as Real), gain(1e-3, 10.0)],
        prop_oneof![Just(0.0 as Real), gain(1e-3, 10.0)],
        bound(),
        any::<bool>(),
    )
        .prop_map(|(rate, initial, leakage, extra, per_channel)| EtaGains {
            rate,
            initial,
            leakage,
            bound: if extra > 0.0 { initial + extra } else { 0.0 },
            per_channel,
        })
}

type Steps = Vec<(Vec3, Vec3, Vec3)>;

fn steps() -> impl Strategy<Value = Steps> {
    proptest::collection::vec((vec3(1e6), vec3(1e6), vec3(1e6)), 32)
}

fn check<const N: usize>(g: RbfGains, dt: Real, seq: &Steps) -> Result<(), TestCaseError> {
    let mut net = RbfNetwork::<N>::new(g).unwrap();
    for (e, ed, drive) in seq {
        net.set_input(e, ed);
        prop_assert!(
            net.basis().iter().all(|&h| (0.0..=1.0).contains(&h)),
            "basis {:?} at e = {:?}, ė = {:?}",
            net.basis(),
            e,
            ed
        );
        net.adapt(drive, dt);
        prop_assert!(
            net.weights().iter().all(|w| w.is_finite()),
            "Ŵ = {:?}",
            net.weights()
        );
        if g.weight_bound > 0.0 {
            for i in 0..3 {
                prop_assert!(net.weights().column(i).norm() <= g.weight_bound * (1.0 + 1e-4));
            }
        }
        let d = net.estimate();
        prop_assert!(finite(&d), "D̂ = {:?}", d);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn network_outputs_are_finite(g in rbf_gains(), dt in gain(1e-5, 1e-2), seq in steps()) {
        check::<1>(g, dt, &seq)?;
        check::<5>(g, dt, &seq)?;
        check::<9>(g, dt, &seq)?;
    }

    #[test]
    fn switching_gain_is_finite_and_within_its_bounds(
        g in eta_gains(),
        dt in gain(1e-5, 1e-2),
        drives in proptest::collection::vec((value(1e6), value(1e6), value(1e6)), 32),
    ) {
        let mut eta = AdaptiveGain::new(g).unwrap();
        for (a, b, c) in drives {
            eta.adapt(&Vec3::new(a, b, c).abs(), dt);
            let v = eta.value();
            prop_assert!(finite(&v) && v.iter().all(|&x| x >= 0.0), "η̂ = {:?}", v);
            if g.bound > 0.0 {
                prop_assert!(v.amax() <= g.bound);
            }
        }
    }
}

//! Property: the NFTSM surface (eq. 15) gives finite `s`, rate power, rate gain, equivalent term and `ṡ`
//! for every finite input within the documented ranges:
//!
//! - gains `α, β ∈ [10⁻³, 10³]` per channel, `γ2 ∈ [1.01, 1.99]`, `γ1 ∈ [γ2 + 0.01, 4]`;
//! - errors and error rates `|e|, |ė| ≤ 10⁶` (loop units), including exact zeros and magnitudes down to
//!   `10⁻³⁰`; error accelerations `|ë| ≤ 10⁶`.
//!
//! (Beyond them the terms overflow in `f32` first: `α |e|^γ1` with `|e| = 10⁶, γ1 = 4` is `10²⁷`.)

mod prop_support;

use nnftsmc_core::surface::{Surface, SurfaceGains};
use nnftsmc_core::Real;
use prop_support::{finite, gain3, vec3};
use proptest::prelude::*;

fn gains() -> impl Strategy<Value = SurfaceGains> {
    (
        gain3(1e-3, 1e3),
        gain3(1e-3, 1e3),
        1.01..=1.99 as Real,
        0.01..=1.0 as Real,
    )
        .prop_map(|(alpha, beta, gamma2, frac)| SurfaceGains {
            alpha,
            beta,
            gamma2,
            // γ1 ∈ [γ2 + 0.01, 4]
            gamma1: gamma2 + 0.01 + frac * (3.99 - gamma2 - 0.01),
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn surface_terms_are_finite(g in gains(), e in vec3(1e6), ed in vec3(1e6), edd in vec3(1e6)) {
        let surface = Surface::new(g).unwrap();
        let t = surface.evaluate(&e, &ed);
        prop_assert!(finite(&t.s), "s = {:?}", t.s);
        prop_assert!(finite(&t.rate_power) && t.rate_power.iter().all(|&p| p >= 0.0));
        prop_assert!(finite(&t.rate_gain), "rate gain = {:?}", t.rate_gain);
        prop_assert!(finite(&t.equivalent), "equivalent = {:?}", t.equivalent);
        prop_assert!(finite(&t.derivative(&edd)), "ṡ = {:?}", t.derivative(&edd));
        // no singular branch: at ė = 0 the equivalent term and the rate power vanish
        for i in 0..3 {
            if ed[i] == 0.0 {
                prop_assert_eq!(t.equivalent[i], 0.0);
                prop_assert_eq!(t.rate_power[i], 0.0);
            }
        }
    }
}

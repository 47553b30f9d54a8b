//! Property: the TANH-NTD disturbance observer (eq. 28) and the tanh tracking differentiator stay finite
//! over any sequence of finite inputs within the documented ranges:
//!
//! - gains `R ∈ [0.1, 200] /s`, `a1, a2, b1, b2 ∈ [0.1, 10]`;
//! - periods `dt ∈ [10⁻⁵, 10⁻²] s` (also where `R √(a1 b1) dt ≥ 2`, outside the stable range: the tanh law
//!   bounds every increment by `R² (a1 + a2) dt`, so the states grow at most linearly);
//! - measured rates, model accelerations and tracked signals `|·| ≤ 10⁶`, 64 steps.

mod prop_support;

use nnftsmc_core::observer::{DisturbanceObserver, TanhGains, TrackingDifferentiator};
use nnftsmc_core::{Real, Vec3};
use prop_support::{finite, gain, vec3};
use proptest::prelude::*;

fn gains() -> impl Strategy<Value = TanhGains> {
    (
        gain(0.1, 200.0),
        gain(0.1, 10.0),
        gain(0.1, 10.0),
        gain(0.1, 10.0),
        gain(0.1, 10.0),
    )
        .prop_map(|(r, a1, a2, b1, b2)| TanhGains { r, a1, a2, b1, b2 })
}

fn inputs() -> impl Strategy<Value = Vec<(Vec3, Vec3)>> {
    proptest::collection::vec((vec3(1e6), vec3(1e6)), 64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn observer_estimate_is_finite(g in gains(), dt in gain(1e-5, 1e-2), seq in inputs()) {
        let mut obs = DisturbanceObserver::new(g).unwrap();
        let bound = g.r * g.r * (g.a1 + g.a2) * dt;
        let mut last = Vec3::zeros();
        for (rate, model) in &seq {
            let d = obs.step(rate, model, dt);
            prop_assert!(finite(&d), "d̂ = {:?}", d);
            prop_assert!(((d - last).amax() as Real) <= bound * (1.0 + 1e-5) + 1e-30);
            last = d;
        }
        prop_assert_eq!(obs.estimate(), last);
    }

    #[test]
    fn differentiator_outputs_are_finite(g in gains(), dt in gain(1e-5, 1e-2), seq in inputs()) {
        let mut td = TrackingDifferentiator::new(g).unwrap();
        for (v, _) in &seq {
            let (z1, z2, z2_dot) = td.step(v, dt);
            prop_assert!(finite(&z1) && finite(&z2) && finite(&z2_dot), "{:?}", (z1, z2, z2_dot));
            prop_assert!(z2_dot.amax() <= g.r * g.r * (g.a1 + g.a2) * (1.0 + 1e-5));
        }
    }
}

//! Strategies shared by the `prop_*` tests: finite values spread over many orders of magnitude.

#![allow(dead_code)] // each test binary uses its own subset

use nnftsmc_core::{Real, Vec3};
use proptest::prelude::*;

/// A finite value with `|x| ≤ max`: exact zero, a uniform draw on `[−max, max]`, or `±10^u` with
/// `u ∈ [−30, log10 max]` (tiny and huge magnitudes as often as ordinary ones).
pub fn value(max: Real) -> impl Strategy<Value = Real> {
    let hi = max.log10();
    prop_oneof![
        1 => Just(0.0 as Real),
        3 => -max..=max,
        3 => (-30.0..=hi, any::<bool>()).prop_map(|(u, neg): (Real, bool)| {
            let m = (10.0 as Real).powf(u);
            if neg { -m } else { m }
        }),
    ]
}

/// A vector of three [`value`]s.
pub fn vec3(max: Real) -> impl Strategy<Value = Vec3> {
    (value(max), value(max), value(max)).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A positive gain `10^u`, `u ∈ [log10 lo, log10 hi]`.
pub fn gain(lo: Real, hi: Real) -> impl Strategy<Value = Real> {
    (lo.log10()..=hi.log10()).prop_map(|u: Real| (10.0 as Real).powf(u))
}

/// Three positive gains (see [`gain`]).
pub fn gain3(lo: Real, hi: Real) -> impl Strategy<Value = Vec3> {
    (gain(lo, hi), gain(lo, hi), gain(lo, hi)).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// True when every component is finite.
pub fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

//! The GFTSMC baseline: hover-and-step, the singularity guard, gain validation, keys, the seed's scenarios.

mod baseline_common;

use baseline_common::*;
use nnftsmc_core::baselines::{Gftsmc, GftsmcGains, GuardCounts};
use nnftsmc_core::{Controller, Error, QuadrotorParams, Real};

fn gftsmc(gains: &GftsmcGains) -> Result<Gftsmc, Error> {
    Gftsmc::new(&QuadrotorParams::default(), gains)
}

#[test]
fn hover_and_step_settles() {
    let mut c = gftsmc(&GftsmcGains::default()).unwrap();
    assert_hover_and_step(&mut c, "gftsmc");
    println!("guard: {:?}", c.singularity_guard());
}

#[test]
fn singularity_guard_is_counted_and_reset() {
    let mut c = gftsmc(&GftsmcGains::default()).unwrap();
    assert_eq!(c.singularity_guard(), GuardCounts::default());
    hover_and_step(&mut c);
    let g = c.singularity_guard();
    // once converged the errors stay below ε = 1e-3 while ė ≠ 0: the guard acts on every stepped channel
    assert!(g.position.iter().all(|&n| n > 0), "{g:?}");
    assert!(g.attitude[2] > 0, "{g:?}");
    c.reset();
    assert_eq!(c.singularity_guard(), GuardCounts::default());
}

#[test]
fn invalid_gains_name_the_key() {
    let cases: [(&str, &[Real]); 9] = [
        ("position.a", &[0.0]),
        ("position.q", &[2.0]),
        ("position.p", &[4.5]),
        ("position.q", &[7.0]),
        ("attitude.gamma", &[-1.0]),
        ("attitude.q0", &[5.0]),
        ("attitude.singularity_threshold", &[1.0, 0.0, 1.0]),
        ("max_tilt", &[2.0]),
        ("attitude_filter.r", &[0.0]),
    ];
    assert_invalid_gains_name_the_key(&cases, GftsmcGains::validate, Gftsmc::new);
}

#[test]
fn keys_round_trip_and_unknown_keys_are_rejected() {
    assert_keys_round_trip::<GftsmcGains>();
    assert_per_channel_key::<GftsmcGains>("attitude.phi");
    assert_unknown_keys::<GftsmcGains>(&["position.k1", "phi", "velocity.kp"]);
}

#[test]
fn paper_scenarios_complete() {
    let mut c = gftsmc(&GftsmcGains::default()).unwrap();
    assert_paper_scenarios_complete(&mut c);
    println!("guard after sim 3: {:?}", c.singularity_guard());
}

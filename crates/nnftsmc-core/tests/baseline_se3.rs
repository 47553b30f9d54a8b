//! The geometric SE(3) baseline: hover-and-step, gain validation, keys, the seed's scenarios.

mod baseline_common;

use baseline_common::*;
use nnftsmc_core::baselines::{Se3, Se3Gains};
use nnftsmc_core::{Error, QuadrotorParams, Real, Tunable};

fn se3(gains: &Se3Gains) -> Result<Se3, Error> {
    Se3::new(&QuadrotorParams::default(), gains)
}

#[test]
fn hover_and_step_settles() {
    let mut c = se3(&Se3Gains::default()).unwrap();
    assert_hover_and_step(&mut c, "se3");
}

#[test]
fn invalid_gains_name_the_key() {
    let cases: [(&str, &[Real]); 8] = [
        ("position.kx", &[0.0]),
        ("position.ki", &[-1.0]),
        ("attitude.kw", &[1.0, 0.0, 1.0]),
        ("attitude.integral_limit", &[-2.0]),
        ("max_tilt", &[2.0]),
        ("thrust.min", &[1.5]),
        ("thrust.max", &[0.9]),
        ("angular_feedforward.r", &[0.0]),
    ];
    assert_invalid_gains_name_the_key(&cases, Se3Gains::validate, Se3::new);
    assert_bad_vehicle_is_named(|p| Se3::new(p, &Se3Gains::default()));
}

#[test]
fn keys_round_trip_and_unknown_keys_are_rejected() {
    assert_keys_round_trip::<Se3Gains>();
    assert_per_channel_key::<Se3Gains>("attitude.kr");
    assert_unknown_keys::<Se3Gains>(&["attitude.kq", "gamma", "position.k1"]);
    assert!(Se3Gains::default().set("max_tilt", &[Real::NAN]).is_err());
}

#[test]
fn paper_scenarios_complete() {
    let mut c = se3(&Se3Gains::default()).unwrap();
    assert_paper_scenarios_complete(&mut c);
}

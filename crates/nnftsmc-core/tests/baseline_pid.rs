//! The cascaded PID baseline: hover-and-step, gain validation, keys, the seed's scenarios.

mod baseline_common;

use baseline_common::*;
use nnftsmc_core::baselines::{Pid, PidGains};
use nnftsmc_core::{Error, QuadrotorParams, Real, Tunable};

fn pid(gains: &PidGains) -> Result<Pid, Error> {
    Pid::new(&QuadrotorParams::default(), gains)
}

#[test]
fn hover_and_step_settles() {
    let mut c = pid(&PidGains::default()).unwrap();
    assert_hover_and_step(&mut c, "pid");
}

#[test]
fn invalid_gains_name_the_key() {
    let cases: [(&str, &[Real]); 8] = [
        ("position.kp", &[0.0]),
        ("velocity.ki", &[-1.0]),
        ("velocity.derivative_cutoff", &[0.0]),
        ("rate.output_limit", &[1.0, 0.0, 1.0]),
        ("attitude.rate_limit", &[-2.0]),
        ("max_tilt", &[2.0]),
        ("thrust.min", &[1.5]),
        ("thrust.max", &[0.9]),
    ];
    assert_invalid_gains_name_the_key(&cases, PidGains::validate, Pid::new);
    assert_bad_vehicle_is_named(|p| Pid::new(p, &PidGains::default()));
}

#[test]
fn keys_round_trip_and_unknown_keys_are_rejected() {
    assert_keys_round_trip::<PidGains>();
    assert_per_channel_key::<PidGains>("rate.kp");
    assert_unknown_keys::<PidGains>(&["rate.kq", "gamma", "position.k1"]);
    assert!(PidGains::default().set("max_tilt", &[Real::NAN]).is_err());
}

#[test]
fn paper_scenarios_complete() {
    let mut c = pid(&PidGains::default()).unwrap();
    assert_paper_scenarios_complete(&mut c);
}

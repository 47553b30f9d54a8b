//! The cascaded PID baseline: hover-and-step, gain validation, keys, the seed's scenarios.

mod baseline_common;

use baseline_common::*;
use nnftsmc_core::baselines::{Pid, PidGains};
use nnftsmc_core::{Controller, Error, QuadrotorParams, Real, Tunable};

fn pid(gains: &PidGains) -> Result<Pid, Error> {
    Pid::new(&QuadrotorParams::default(), gains)
}

#[test]
fn hover_and_step_settles() {
    let mut c = pid(&PidGains::default()).unwrap();
    assert_eq!(c.name(), "pid");
    let f = hover_and_step(&mut c);
    println!("pid hover-and-step: {f:?}");
    assert_hover_and_step("pid", &f);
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
    let mut g = PidGains::default();
    let mut out = [0.0; 3];
    g.set("rate.kp", &[10.0, 20.0, 5.0]).unwrap();
    assert_eq!(g.get("rate.kp", &mut out), Some(3));
    assert_eq!(out, [10.0, 20.0, 5.0]);
    assert_eq!(
        g.set("rate.kq", &[1.0]),
        Err(Error::Unknown { name: "gain" })
    );
    assert_eq!(g.set("gamma", &[1.0]), Err(Error::Unknown { name: "gain" }));
    assert_eq!(g.get("position.k1", &mut out), None);
    assert!(g.set("max_tilt", &[Real::NAN]).is_err());
}

#[test]
fn paper_scenarios_complete() {
    let mut c = pid(&PidGains::default()).unwrap();
    assert_paper_scenarios_complete(&mut c);
}

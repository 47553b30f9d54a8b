//! The geometric SE(3) baseline: hover-and-step, gain validation, keys, the seed's scenarios.

mod baseline_common;

use baseline_common::*;
use nnftsmc_core::baselines::{Se3, Se3Gains};
use nnftsmc_core::{Controller, Error, QuadrotorParams, Real, Tunable};

fn se3(gains: &Se3Gains) -> Result<Se3, Error> {
    Se3::new(&QuadrotorParams::default(), gains)
}

#[test]
fn hover_and_step_settles() {
    let mut c = se3(&Se3Gains::default()).unwrap();
    assert_eq!(c.name(), "se3");
    let f = hover_and_step(&mut c);
    println!("se3 hover-and-step: {f:?}");
    assert_hover_and_step("se3", &f);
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
    let mut g = Se3Gains::default();
    let mut out = [0.0; 3];
    g.set("attitude.kr", &[10.0, 20.0, 5.0]).unwrap();
    assert_eq!(g.get("attitude.kr", &mut out), Some(3));
    assert_eq!(out, [10.0, 20.0, 5.0]);
    assert_eq!(
        g.set("attitude.kq", &[1.0]),
        Err(Error::Unknown { name: "gain" })
    );
    assert_eq!(g.set("gamma", &[1.0]), Err(Error::Unknown { name: "gain" }));
    assert_eq!(g.get("position.k1", &mut out), None);
    assert!(g.set("max_tilt", &[Real::NAN]).is_err());
}

#[test]
fn paper_scenarios_complete() {
    let mut c = se3(&Se3Gains::default()).unwrap();
    assert_paper_scenarios_complete(&mut c);
}

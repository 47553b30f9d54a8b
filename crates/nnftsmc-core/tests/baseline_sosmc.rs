//! The SOSMC baseline: hover-and-step, gain validation, keys, the seed's scenarios.

mod baseline_common;

use baseline_common::*;
use nnftsmc_core::baselines::{Sosmc, SosmcGains};
use nnftsmc_core::{Controller, Error, QuadrotorParams, Real, Tunable};

fn sosmc(gains: &SosmcGains) -> Result<Sosmc, Error> {
    Sosmc::new(&QuadrotorParams::default(), gains)
}

#[test]
fn hover_and_step_settles() {
    let mut c = sosmc(&SosmcGains::default()).unwrap();
    assert_hover_and_step(&mut c, "sosmc");
}

#[test]
fn invalid_gains_name_the_key() {
    let cases: [(&str, &[Real]); 8] = [
        ("altitude.lambda", &[0.0]),
        ("altitude.k2", &[-1.0]),
        ("yaw.k1", &[0.0]),
        ("horizontal.lambda3", &[-1.0]),
        // λ1 λ4 ≤ λ2 λ3 breaks the Hurwitz condition: named on λ4
        ("horizontal.lambda4", &[1e-3]),
        ("max_tilt", &[2.0]),
        ("min_lift", &[1.5]),
        ("attitude_filter.b2", &[0.0]),
    ];
    assert_invalid_gains_name_the_key(&cases, SosmcGains::validate, Sosmc::new);
    assert_bad_vehicle_is_named(|p| Sosmc::new(p, &SosmcGains::default()));
}

#[test]
fn keys_round_trip_and_unknown_keys_are_rejected() {
    assert_keys_round_trip::<SosmcGains>();
    let mut g = SosmcGains::default();
    let mut out = [0.0; 3];
    g.set("horizontal.lambda2", &[3.0]).unwrap();
    assert_eq!(g.get("horizontal.lambda2", &mut out), Some(1));
    assert_eq!(out[0], 3.0);
    assert_eq!(g.horizontal_lambda[1], 3.0);
    // the gains are scalars: three values are refused
    assert!(g.set("yaw.lambda", &[1.0, 2.0, 3.0]).is_err());
    assert_unknown_keys::<SosmcGains>(&["horizontal.lambda5", "gamma", "position.k1"]);
    assert!(g.set("max_tilt", &[Real::NAN]).is_err());
}

#[test]
fn twisting_states_integrate_and_reset() {
    let mut c = sosmc(&SosmcGains::default()).unwrap();
    hover_and_step(&mut c);
    assert!(c.twisting_states().iter().any(|w| *w != 0.0));
    c.reset();
    assert_eq!(c.twisting_states(), [0.0; 4]);
}

#[test]
fn paper_scenarios_complete() {
    let mut c = sosmc(&SosmcGains::default()).unwrap();
    assert_paper_scenarios_complete(&mut c);
}

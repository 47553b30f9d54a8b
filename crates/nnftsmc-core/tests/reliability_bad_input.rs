//! Every class of bad input is a typed [`Error`] naming the parameter, checked before anything runs:
//! non-finite state, reference or disturbance; NFTSM gain rules (`1 < γ2 < 2`, `γ1 > γ2`, positive gains);
//! non-positive mass, inertia, `dt` or duration; unknown controller, plant and gain names; and the simulation's
//! own settings (envelope, settling band, set-point filter, noise). Gains and parameters field by field are
//! covered in `controller_gains.rs` and `plant_errors.rs`; this file walks the classes once, through the
//! entry points a binding calls (`sim::run`, the registry, `Scenario::plant_params`).

use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind};
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{self, Envelope, SimConfig};
use nnftsmc_core::trajectory::{Segment, Signal};
use nnftsmc_core::{Disturbance, Error, QuadrotorParams, Real, Reference, Tunable, Vec3};

/// Puts a bad value into one field of a scenario.
type Setter = fn(&mut Scenario, Real);

fn sim_error(scenario: &Scenario, config: &SimConfig) -> Error {
    let nominal = QuadrotorParams::default();
    let mut plant = AnyPlant::new(PlantModel::Paper, nominal).unwrap();
    let mut c = AnyController::with_defaults(&nominal, ControllerKind::NnNftsmc).unwrap();
    let mut called = false;
    let err = sim::run(&mut plant, &mut c, scenario, config, |_| called = true).unwrap_err();
    assert!(!called, "a sample was produced before the error");
    err
}

#[test]
fn non_finite_initial_state_is_named() {
    let nan = Real::NAN;
    let cases: [(&str, Setter); 4] = [
        ("position", |s, v| s.initial.position.y = v),
        ("velocity", |s, v| s.initial.velocity.z = v),
        ("attitude", |s, v| s.initial.attitude.x = v),
        ("attitude_rate", |s, v| s.initial.attitude_rate.z = v),
    ];
    for (name, set) in cases {
        for v in [nan, Real::INFINITY, Real::NEG_INFINITY] {
            let mut s = scenario::paper(3).unwrap();
            set(&mut s, v);
            assert_eq!(
                sim_error(&s, &SimConfig::default()),
                Error::NotFinite { name }
            );
        }
    }
}

#[test]
fn non_finite_references_disturbances_and_signals_are_named() {
    let r = Reference {
        acceleration: Vec3::new(0.0, Real::NAN, 0.0),
        ..Reference::default()
    };
    assert_eq!(
        r.validate().unwrap_err().parameter(),
        "reference.acceleration"
    );
    let r = Reference {
        yaw: Real::INFINITY,
        ..Reference::default()
    };
    assert_eq!(r.validate().unwrap_err().parameter(), "reference.yaw");
    let d = Disturbance {
        angular: Vec3::new(Real::NAN, 0.0, 0.0),
        ..Disturbance::default()
    };
    assert_eq!(d.validate().unwrap_err().parameter(), "disturbance");
    // a reference or disturbance signal cannot even be built with a non-finite coefficient
    for bad in [
        Segment::constant(0.0, Real::NAN),
        Segment::sinusoid(0.0, 0.0, 1.0, Real::INFINITY, 0.0),
        Segment::exponential(Real::NAN, 1.0, 1.0, 0.0),
    ] {
        assert_eq!(
            Signal::new(&[bad]).unwrap_err(),
            Error::NotFinite { name: "segment" }
        );
    }
    // a finite signal that overflows later is a divergence, not an error: see reliability_divergence.rs
}

#[test]
fn nftsm_gain_rules_are_enforced_by_name_for_every_nftsm_controller() {
    let nominal = QuadrotorParams::default();
    let cases: [(&str, Real); 9] = [
        ("position.gamma2", 1.0),
        ("attitude.gamma2", 2.0),
        ("position.gamma2", 0.5),
        ("attitude.gamma1", 5.0 / 3.0),
        ("position.gamma1", 1.2),
        ("position.alpha", 0.0),
        ("attitude.beta", -1.0),
        ("position.k1", 0.0),
        ("attitude.k1", -3.0),
    ];
    for kind in [ControllerKind::NnNftsmc, ControllerKind::Nftsmc] {
        for (key, value) in cases {
            let mut g = AnyGains::default_for(kind);
            g.set(key, &[value]).unwrap();
            let err = AnyController::new(&nominal, &g).map(|_| ()).unwrap_err();
            assert_eq!(err.parameter(), key, "{} {key} = {value}", kind.name());
        }
        // non-finite values are refused when set, naming the gain
        let mut g = AnyGains::default_for(kind);
        assert_eq!(
            g.set("position.gamma2", &[Real::NAN]).unwrap_err(),
            Error::NotFinite {
                name: "position.gamma2"
            }
        );
        assert_eq!(
            g.set("attitude.k1", &[1.0, 2.0]).unwrap_err().parameter(),
            "attitude.k1"
        );
    }
}

#[test]
fn non_positive_mass_inertia_dt_and_duration_are_named() {
    let nominal = QuadrotorParams::default();
    for (mass, inertia, name) in [
        (0.0, nominal.inertia, "mass"),
        (-1.0, nominal.inertia, "mass"),
        (Real::NAN, nominal.inertia, "mass"),
        (nominal.mass, Vec3::new(1e-3, 0.0, 1e-3), "inertia"),
        (nominal.mass, Vec3::new(1e-3, 1e-3, -1e-3), "inertia"),
    ] {
        let p = QuadrotorParams {
            mass,
            inertia,
            ..nominal
        };
        for model in PlantModel::ALL {
            assert_eq!(AnyPlant::new(model, p).unwrap_err().parameter(), name);
        }
        for &kind in ControllerKind::ALL {
            let err = AnyController::with_defaults(&p, kind)
                .map(|_| ())
                .unwrap_err();
            assert_eq!(err.parameter(), name, "{}", kind.name());
        }
    }
    // a scenario's uncertainty may not make the true plant massless
    let mut s = scenario::paper(3).unwrap();
    s.mass_error = -1.0;
    assert_eq!(
        s.plant_params(&nominal).unwrap_err().parameter(),
        "mass_error"
    );
    s.mass_error = 0.0;
    s.inertia_error = Vec3::new(0.0, -1.5, 0.0);
    assert_eq!(
        s.plant_params(&nominal).unwrap_err().parameter(),
        "inertia_error"
    );

    let s = scenario::paper(3).unwrap();
    let d = SimConfig::default();
    for dt in [0.0, -1e-3, Real::NAN, Real::INFINITY] {
        assert_eq!(sim_error(&s, &SimConfig { dt, ..d }).parameter(), "dt");
    }
    for duration in [0.0, -5.0, Real::NAN] {
        let config = SimConfig {
            duration: Some(duration),
            ..d
        };
        assert_eq!(sim_error(&s, &config).parameter(), "duration");
    }
    let mut bad = s;
    bad.duration = -1.0;
    assert_eq!(sim_error(&bad, &d).parameter(), "duration");
    let config = SimConfig {
        dt: 1.0,
        duration: Some(0.5),
        ..d
    };
    assert!(matches!(
        sim_error(&s, &config),
        Error::Inconsistent { name: "dt", .. }
    ));
}

#[test]
fn bad_simulation_settings_are_named() {
    let s = scenario::paper(3).unwrap();
    let d = SimConfig::default();
    let env = |f: fn(&mut Envelope)| {
        let mut c = d;
        f(&mut c.envelope);
        c
    };
    let cases = [
        (env(|e| e.max_tilt = 0.0), "max_tilt"),
        (env(|e| e.max_speed = Real::NAN), "max_speed"),
        (env(|e| e.max_tracking_error = -1.0), "max_tracking_error"),
        (env(|e| e.max_saturation_time = 0.0), "max_saturation_time"),
        (
            SimConfig {
                settling_band: 0.0,
                ..d
            },
            "settling_band",
        ),
    ];
    for (config, name) in cases {
        assert_eq!(sim_error(&s, &config).parameter(), name);
    }
    let mut c = d;
    c.setpoint_filter.r = -1.0;
    assert_eq!(sim_error(&s, &c).parameter(), "r");
    let mut c = d;
    c.noise.position = Real::INFINITY;
    assert_eq!(sim_error(&s, &c).parameter(), "noise.position");
    let mut bad = s;
    bad.steady_state_window = -1.0;
    assert_eq!(sim_error(&bad, &d).parameter(), "steady_state_window");
}

#[test]
fn unknown_names_are_typed_errors() {
    assert_eq!(
        ControllerKind::from_name("lqr").unwrap_err(),
        Error::Unknown { name: "controller" }
    );
    assert_eq!(
        ControllerKind::from_name("NN-NFTSMC").unwrap_err(),
        Error::Unknown { name: "controller" }
    );
    assert_eq!(
        PlantModel::from_name("quaternion").unwrap_err(),
        Error::Unknown { name: "plant" }
    );
    assert_eq!(scenario::paper(4), None);
    for &kind in ControllerKind::ALL {
        let mut g = AnyGains::default_for(kind);
        assert_eq!(
            g.set("position.no_such_gain", &[1.0]).unwrap_err(),
            Error::Unknown { name: "gain" },
            "{}",
            kind.name()
        );
    }
}

/// Every gain of every controller: a bad value is refused naming the key the user set — a non-finite value
/// when it is set, a non-positive one when the controller is built (where the rule says the gain is
/// positive) — never a nested field's bare name (`r` for `position.observer.r`).
#[test]
fn every_gain_error_names_the_full_key() {
    let nominal = QuadrotorParams::default();
    for &kind in ControllerKind::ALL {
        let keys = AnyGains::default_for(kind).keys();
        let mut refused = 0;
        for &key in keys {
            let mut g = AnyGains::default_for(kind);
            assert_eq!(
                g.set(key, &[Real::NAN]).unwrap_err().parameter(),
                key,
                "{} {key} = NaN",
                kind.name()
            );
            for bad in [-1.0, 0.0] {
                let mut g = AnyGains::default_for(kind);
                if let Err(e) = g.set(key, &[bad]) {
                    // an enumerated gain (network_input) refuses a value outside its codes when set
                    assert_eq!(e.parameter(), key, "{} {key} = {bad}", kind.name());
                    refused += 1;
                    continue;
                }
                if let Err(e) = AnyController::new(&nominal, &g) {
                    refused += 1;
                    assert!(
                        keys.contains(&e.parameter()),
                        "{} {key} = {bad}: {e} names no key",
                        kind.name()
                    );
                    // a rule between gains may name the other one (q < p names q); a range rule names this one
                    if !matches!(e, Error::Inconsistent { .. }) {
                        assert_eq!(e.parameter(), key, "{} {key} = {bad}", kind.name());
                    }
                }
            }
        }
        assert!(refused > keys.len(), "{}: {refused} refusals", kind.name());
    }
}

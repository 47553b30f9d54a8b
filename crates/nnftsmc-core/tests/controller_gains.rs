//! Bad gains are typed errors naming the parameter, never panics; gains are read and written by key.

use nnftsmc_core::nftsmc::{Nftsmc, NftsmcGains};
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains, NN_LOOP_KEYS};
use nnftsmc_core::{Controller, Error, QuadrotorParams, Real, Tunable};

fn nn(f: impl FnOnce(&mut NnNftsmcGains)) -> Result<NnNftsmc, Error> {
    let mut g = NnNftsmcGains::default();
    f(&mut g);
    NnNftsmc::new(&QuadrotorParams::default(), &g)
}

fn kb(f: impl FnOnce(&mut NftsmcGains)) -> Result<Nftsmc, Error> {
    let mut g = NftsmcGains::default();
    f(&mut g);
    Nftsmc::new(&QuadrotorParams::default(), &g)
}

fn name<T>(r: Result<T, Error>) -> &'static str {
    match r {
        Ok(_) => panic!("accepted bad gains"),
        Err(e) => e.parameter(),
    }
}

#[test]
fn defaults_build_and_name_themselves() {
    assert_eq!(nn(|_| ()).unwrap().name(), "nn-nftsmc");
    assert_eq!(kb(|_| ()).unwrap().name(), "nftsmc");
    NnNftsmcGains::default().validate().unwrap();
    NftsmcGains::default().validate().unwrap();
}

#[test]
fn bad_surface_exponents_are_named() {
    type Edit<G> = fn(&mut G);
    let nn_cases: [(Edit<NnNftsmcGains>, &str); 5] = [
        (|g| g.position.surface.gamma2 = 1.0, "position.gamma2"),
        (|g| g.attitude.surface.gamma2 = 2.0, "attitude.gamma2"),
        (|g| g.position.surface.gamma2 = 0.5, "position.gamma2"),
        (|g| g.position.surface.gamma1 = 1.5, "position.gamma1"),
        (|g| g.attitude.surface.gamma1 = 5.0 / 3.0, "attitude.gamma1"),
    ];
    for (edit, key) in nn_cases {
        assert_eq!(name(nn(edit)), key);
    }
    let kb_cases: [(Edit<NftsmcGains>, &str); 2] = [
        (|g| g.position.surface.gamma2 = 2.5, "position.gamma2"),
        (|g| g.attitude.surface.gamma1 = 1.2, "attitude.gamma1"),
    ];
    for (edit, key) in kb_cases {
        assert_eq!(name(kb(edit)), key);
    }
    assert!(matches!(
        nn(|g| g.position.surface.gamma2 = 1.0),
        Err(Error::OutOfRange {
            name: "position.gamma2",
            ..
        })
    ));
}

#[test]
fn bad_gains_and_nan_are_named() {
    assert_eq!(name(nn(|g| g.position.k1.y = -1.0)), "position.k1");
    assert_eq!(name(kb(|g| g.attitude.k1.x = -2.0)), "attitude.k1");
    assert_eq!(name(kb(|g| g.position.k2.z = -0.1)), "position.k2");
    assert_eq!(
        name(nn(|g| g.position.surface.alpha.x = 0.0)),
        "position.alpha"
    );
    assert!(matches!(
        nn(|g| g.attitude.surface.beta.z = Real::NAN),
        Err(Error::NotFinite {
            name: "attitude.beta"
        })
    ));
    assert!(matches!(
        nn(|g| g.position.surface.gamma2 = Real::NAN),
        Err(Error::NotFinite {
            name: "position.gamma2"
        })
    ));
    assert!(matches!(
        kb(|g| g.position.k1.x = Real::NAN),
        Err(Error::NotFinite {
            name: "position.k1"
        })
    ));
    assert_eq!(
        name(nn(|g| g.attitude.observer.r = 0.0)),
        "attitude.observer.r"
    );
    assert_eq!(
        name(nn(|g| g.position.rbf.width = -1.0)),
        "position.rbf.width"
    );
    assert_eq!(
        name(nn(|g| g.position.eta.rate = Real::NAN)),
        "position.eta.rate"
    );
    assert_eq!(
        name(nn(|g| g.position.boundary_layer.x = -1.0)),
        "position.boundary_layer"
    );
    assert_eq!(name(nn(|g| g.cascade.max_tilt = 2.0)), "max_tilt");
    assert_eq!(name(kb(|g| g.cascade.min_lift = 1.5)), "min_lift");
    assert_eq!(
        name(nn(|g| g.cascade.attitude_filter.a2 = -1.0)),
        "attitude_filter.a2"
    );
    let bad = QuadrotorParams {
        mass: -1.0,
        ..QuadrotorParams::default()
    };
    assert_eq!(name(NnNftsmc::new(&bad, &NnNftsmcGains::default())), "mass");
}

#[test]
fn tunable_sets_gets_and_rejects_unknown_keys() {
    let mut g = NnNftsmcGains::default();
    g.set("position.k1", &[2.0]).unwrap();
    assert_eq!(g.position.k1, nnftsmc_core::Vec3::repeat(2.0));
    g.set("attitude.observer.r", &[40.0]).unwrap();
    assert_eq!(g.attitude.observer.r, 40.0);
    g.set("position.gamma2", &[1.5]).unwrap();
    assert_eq!(g.position.surface.gamma2, 1.5);
    g.set("attitude.beta", &[0.1, 0.2, 0.3]).unwrap();
    assert_eq!(g.attitude.surface.beta.z, 0.3);
    g.set("max_tilt", &[0.5]).unwrap();
    g.set("attitude_filter.b1", &[3.0]).unwrap();
    g.set("position.eta.per_channel", &[1.0]).unwrap();
    assert!(g.position.eta.per_channel);
    g.set("attitude.freeze_when_saturated", &[1.0]).unwrap();
    assert!(g.attitude.freeze_when_saturated);
    assert_eq!(
        (g.cascade.max_tilt, g.cascade.attitude_filter.b1),
        (0.5, 3.0)
    );

    for bad in [
        "position.k3",
        "k1",
        "position.",
        "velocity.k1",
        "position.rbf.k1",
        "attitude_filter.r2",
    ] {
        assert_eq!(
            g.set(bad, &[1.0]),
            Err(Error::Unknown { name: "gain" }),
            "{bad}"
        );
        assert_eq!(g.get(bad, &mut [0.0; 3]), None, "{bad}");
    }
    assert_eq!(
        NftsmcGains::default().set("position.rbf.width", &[1.0]),
        Err(Error::Unknown { name: "gain" })
    );
    assert!(matches!(
        g.set("position.k1", &[Real::NAN]),
        Err(Error::NotFinite {
            name: "position.k1"
        })
    ));
    assert!(matches!(
        g.set("position.gamma2", &[1.0, 2.0]),
        Err(Error::Capacity {
            name: "position.gamma2",
            ..
        })
    ));
    // a range error is the constructor's
    g.set("position.gamma2", &[2.5]).unwrap();
    assert_eq!(
        name(NnNftsmc::new(&QuadrotorParams::default(), &g)),
        "position.gamma2"
    );
}

fn round_trip(g: &mut impl Tunable) {
    let keys = g.keys();
    for key in keys {
        let mut out = [0.0; 3];
        let n = g
            .get(key, &mut out)
            .unwrap_or_else(|| panic!("{key} unreadable"));
        g.set(key, &out[..n])
            .unwrap_or_else(|e| panic!("{key}: {e}"));
        let mut again = [0.0; 3];
        assert_eq!(g.get(key, &mut again), Some(n));
        assert_eq!(out, again, "{key}");
        // a fresh value lands where get reads it
        // (an enumerated gain takes one of its codes)
        let probe: [Real; 3] = if key.ends_with("network_input") {
            [2.0; 3]
        } else {
            [1.25, 1.5, 1.75]
        };
        g.set(key, &probe[..n]).unwrap();
        g.get(key, &mut again).unwrap();
        let flag = [
            "per_channel",
            "freeze_when_saturated",
            "actuator_limits",
            "motor_lag",
            "measured_heading",
        ];
        let expected = if flag.iter().any(|f| key.ends_with(f)) {
            [1.0; 3]
        } else {
            probe
        };
        assert_eq!(again[..n], expected[..n], "{key}");
        g.set(key, &out[..n]).unwrap();
    }
}

#[test]
fn every_key_round_trips() {
    let mut nn = NnNftsmcGains::default();
    round_trip(&mut nn);
    assert_eq!(nn, NnNftsmcGains::default());
    let mut kb = NftsmcGains::default();
    round_trip(&mut kb);
    assert_eq!(kb, NftsmcGains::default());
    // both loops expose every per-loop key
    for prefix in ["position.", "attitude."] {
        let n = nn
            .keys()
            .iter()
            .filter(|k| {
                k.strip_prefix(prefix)
                    .is_some_and(|k| NN_LOOP_KEYS.contains(&k))
            })
            .count();
        assert_eq!(n, NN_LOOP_KEYS.len());
    }
}

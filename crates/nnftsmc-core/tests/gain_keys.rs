//! Every controller's key table against its `set` and `get`: the keys are unique, each one reads, writes back
//! what it read, and a value written to it lands there and nowhere else.

use nnftsmc_core::registry::{AnyGains, ControllerKind};
use nnftsmc_core::{Real, Tunable};

/// The values of every key of `g`, in key order.
fn values(g: &AnyGains) -> Vec<(usize, [Real; 3])> {
    let read = |key: &&str| {
        let mut out = [0.0; 3];
        let n = g
            .get(key, &mut out)
            .unwrap_or_else(|| panic!("{key} unreadable"));
        (n, out)
    };
    g.keys().iter().map(read).collect()
}

#[test]
fn every_key_of_every_controller_round_trips_alone() {
    for &kind in ControllerKind::ALL {
        let mut g = AnyGains::default_for(kind);
        let keys = g.keys();
        let name = kind.name();
        for (i, key) in keys.iter().enumerate() {
            assert!(!keys[..i].contains(key), "{name}: {key} twice");
        }
        let defaults = values(&g);
        for (i, key) in keys.iter().enumerate() {
            let (n, value) = defaults[i];
            assert!(n == 1 || n == 3, "{name}: {key} has {n} values");
            g.set(key, &value[..n])
                .unwrap_or_else(|e| panic!("{name}: {key}: {e}"));
            assert_eq!(values(&g), defaults, "{name}: {key} written back");
            // 0 and 1 are values of every kind (switches and enumerated gains too)
            for probe in [[1.0, 0.0, 1.0], [0.0, 1.0, 0.0]] {
                g.set(key, &probe[..n])
                    .unwrap_or_else(|e| panic!("{name}: {key}: {e}"));
                let mut expected = defaults.clone();
                expected[i].1[..n].copy_from_slice(&probe[..n]);
                assert_eq!(values(&g), expected, "{name}: {key} = {probe:?}");
            }
            g.set(key, &value[..n]).unwrap();
        }
        assert_eq!(g, AnyGains::default_for(kind), "{name}");
    }
}

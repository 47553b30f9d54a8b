//! Set-point scenarios: the smoothed reference starts at the vehicle and climbs to the set-point.

use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::scenario::paper;
use nnftsmc_core::sim::{run, SimConfig};
use nnftsmc_core::{QuadrotorParams, Real};

#[test]
fn take_off_reference_starts_at_the_initial_state_and_rises_smoothly() {
    let nominal = QuadrotorParams::default();
    let scenario = paper(1).unwrap();
    let mut plant = EulerPlant::new(scenario.plant_params(&nominal).unwrap()).unwrap();
    let mut controller = NnNftsmc::new(&nominal, &NnNftsmcGains::default()).unwrap();
    let config = SimConfig {
        duration: Some(5.0),
        ..SimConfig::default()
    };
    let mut first = None;
    let mut largest_step: Real = 0.0;
    let mut previous: Option<Real> = None;
    let mut last = 0.0;
    run(&mut plant, &mut controller, &scenario, &config, |s| {
        first.get_or_insert(*s);
        let z = s.controller_reference.position.z;
        if let Some(p) = previous {
            largest_step = largest_step.max((z - p).abs());
        }
        previous = Some(z);
        last = z;
    })
    .unwrap();
    let first = first.unwrap();
    // the first sample is the smoother one step after starting at the initial state
    assert!((first.controller_reference.position - scenario.initial.position).amax() < 1e-4);
    assert!((first.controller_reference.yaw - scenario.initial.attitude.z).abs() < 1e-4);
    assert!(
        (first.reference.position.z - 0.6).abs() < 1e-6,
        "raw set-point kept for metrics"
    );
    // smooth: no jump larger than a few mm per millisecond, and most of the way there after 5 s
    assert!(largest_step < 5e-3, "largest step {largest_step}");
    assert!((last - 0.6).abs() < 0.05, "reference at 5 s: {last}");
}

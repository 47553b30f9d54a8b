//! Set-point scenarios: the smoothed reference starts at the vehicle and climbs to the set-point.

use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::scenario::paper;
use nnftsmc_core::sim::{run, SimConfig};
use nnftsmc_core::trajectory::Trajectory;
use nnftsmc_core::{QuadrotorParams, Real, Vec3};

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

/// A yaw set-point across the ±π cut is approached the short way: from 3.0 rad to −3.0 rad is a turn of
/// 2π − 6 ≈ 0.28 rad through π, not 6 rad back through 0 (SPEC §2.7).
#[test]
fn a_yaw_set_point_across_the_cut_is_smoothed_the_short_way_round() {
    let nominal = QuadrotorParams::default();
    let mut scenario = paper(1).unwrap();
    scenario.trajectory = Trajectory::hold(Vec3::new(0.0, 0.0, 1.0), -3.0);
    scenario.initial.position = Vec3::new(0.0, 0.0, 1.0);
    scenario.initial.attitude.z = 3.0;
    scenario.disturbance = Default::default();
    let mut plant = EulerPlant::new(nominal).unwrap();
    let mut controller = NnNftsmc::new(&nominal, &NnNftsmcGains::default()).unwrap();
    let config = SimConfig {
        duration: Some(3.0),
        ..SimConfig::default()
    };
    let (mut lowest, mut highest): (Real, Real) = (Real::INFINITY, Real::NEG_INFINITY);
    let mut last_yaw = 0.0;
    run(&mut plant, &mut controller, &scenario, &config, |s| {
        lowest = lowest.min(s.controller_reference.yaw);
        highest = highest.max(s.controller_reference.yaw);
        last_yaw = s.state.attitude.z;
    })
    .unwrap();
    // the smoothed yaw rises from 3.0 towards 2π − 3.0 ≈ 3.28 and never swings down through 0
    assert!(lowest > 2.9, "lowest {lowest}");
    assert!(highest < 3.35, "highest {highest}");
    let error = nnftsmc_core::math::wrap_angle(last_yaw + 3.0);
    assert!(error.abs() < 0.02, "yaw {last_yaw}");
}

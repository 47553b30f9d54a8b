//! The flight design rule (`nnftsmc_core::flight`): what it derives from the vehicle and the rate, its bad
//! input, and that its gains fly the rigid-body plant at real loop rates within the rotors' authority.

use nnftsmc_core::baselines::GftsmcGains;
use nnftsmc_core::flight::FlightDesign;
use nnftsmc_core::mixer::{Authority, Mixer};
use nnftsmc_core::nftsmc::NftsmcGains;
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::noise::{SensorNoise, DEFAULT_PRESET};
use nnftsmc_core::plant::{PlantModel, RigidBodyPlant};
use nnftsmc_core::registry::{AnyGains, ControllerKind};
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::{
    scenario, Controller, FlightRule, Frame, Plant, QuadrotorParams, Real, Reference, State, Vec3,
};

#[test]
fn bandwidths_follow_the_rate_the_motor_lag_and_the_authority() {
    let p = QuadrotorParams::default();
    let slow = FlightDesign::new(&p, 100.0).unwrap();
    let fast = FlightDesign::new(&p, 1000.0).unwrap();
    // ω_a dt ≤ 0.25 and ≤ 0.3 g/τ_m with the lead g ∈ [1, 3], never faster than 3 periods; the position loop
    // four times slower
    assert_eq!(slow.motor_lead, 1.0); // τ_m = 20 ms is two periods at 100 Hz: no lead
    assert_eq!(fast.motor_lead, 3.0);
    for d in [slow, fast] {
        assert!(d.attitude_bandwidth / d.rate <= 0.25 + 1e-12);
        assert!(d.attitude_bandwidth * p.motor_time_constant <= 0.3 * d.motor_lead + 1e-12);
        assert!(
            p.motor_time_constant / d.motor_lead >= 3.0 / d.rate - 1e-12 || d.motor_lead == 1.0
        );
        assert!((d.position_bandwidth * 4.0 - d.attitude_bandwidth).abs() < 1e-9);
        assert!(d.max_tilt > 0.0 && d.max_tilt <= 70.0 * nnftsmc_core::math::PI / 180.0 + 1e-12);
    }
    // a slower motor slows the attitude loop, even with the largest lead: 0.3 · 3 / 0.1 s
    let mut laggy = p;
    laggy.motor_time_constant = 0.1;
    let d = FlightDesign::new(&laggy, 1000.0).unwrap();
    assert!((d.attitude_bandwidth - 9.0).abs() < 1e-9, "{d:?}");
    assert_eq!(
        NnNftsmcGains::for_vehicle(&laggy, 1000.0)
            .unwrap()
            .cascade
            .motor_lead,
        3.0
    );
    // gains: observers within R dt ≤ 0.3, boundary layers on, limits and anti-windup on
    for rate in [50.0, 100.0, 500.0] {
        let g = NnNftsmcGains::for_vehicle(&p, rate).unwrap();
        for l in [&g.position, &g.attitude] {
            assert!(l.observer.r / rate <= 0.3 + 1e-12);
            assert!(l.boundary_layer.min() > 0.0);
            assert!(l.freeze_when_saturated);
            assert!(l.eta.bound > 0.0 && l.rbf.weight_bound > 0.0);
        }
        assert!(g.cascade.actuator_limits && g.cascade.motor_lag);
        assert!(g.cascade.attitude_filter.r / rate <= 0.3);
        // the attitude loop is the faster one
        assert!(g.attitude.surface.beta.x < g.position.surface.beta.x);
        NftsmcGains::for_vehicle(&p, rate).unwrap();
        GftsmcGains::for_vehicle(&p, rate).unwrap();
    }
}

#[test]
fn bad_rates_and_vehicles_without_authority_are_named() {
    let p = QuadrotorParams::default();
    for rate in [0.0, -100.0, Real::NAN, Real::INFINITY] {
        let e = NnNftsmcGains::for_vehicle(&p, rate).unwrap_err();
        assert_eq!(e.parameter(), "rate", "{rate}");
    }
    // rotors that cannot carry the weight, with or without the headroom
    let mut weak = p;
    weak.rotor_speed_max = 0.95 * p.hover_rotor_speed();
    assert_eq!(
        NnNftsmcGains::for_vehicle(&weak, 100.0)
            .unwrap_err()
            .parameter(),
        "rotor_speed_max"
    );
    let mut marginal = p;
    marginal.rotor_speed_max = 1.05 * p.hover_rotor_speed();
    assert_eq!(
        GftsmcGains::for_vehicle(&marginal, 100.0)
            .unwrap_err()
            .parameter(),
        "rotor_speed_max"
    );
    // no speed range at all is the parameters' own error
    let mut none = p;
    none.rotor_speed_min = none.rotor_speed_max;
    assert_eq!(
        NftsmcGains::for_vehicle(&none, 100.0)
            .unwrap_err()
            .parameter(),
        "rotor_speed_min"
    );
    assert_eq!(
        AnyGains::for_vehicle(ControllerKind::Pid, &p, 100.0)
            .unwrap_err()
            .parameter(),
        "controller"
    );
}

/// A raw 1 m set-point step, yawing through ±π: the bounded law never asks the rotors for more than they
/// have, and the vehicle settles.
#[test]
fn the_bounded_law_flies_a_raw_step_through_the_yaw_wrap_within_the_authority() {
    for frame in [Frame::Plus, Frame::X] {
        let p = QuadrotorParams {
            frame,
            ..QuadrotorParams::default()
        };
        let rate = 100.0;
        let dt = 1.0 / rate;
        let gains = NnNftsmcGains::for_vehicle(&p, rate).unwrap();
        let mut c = NnNftsmc::new(&p, &gains).unwrap();
        let mixer = Mixer::new(&p).unwrap();
        let authority = Authority::new(&p).unwrap();
        let mut plant = RigidBodyPlant::new(p).unwrap();
        let start = State {
            position: Vec3::new(0.0, 0.0, 1.0),
            attitude: Vec3::new(0.0, 0.0, 3.0),
            ..State::default()
        };
        plant.reset(&start);
        // the target's yaw is across the ±π cut from the start's: 3.0 → −3.0 is a 0.28 rad turn
        let target = Reference::hold(Vec3::new(1.0, 0.0, 1.0), -3.0);
        let mut worst_torque: Real = 0.0;
        for k in 0..600 {
            let t = k as Real * dt;
            let out = c.update(t, &plant.state(), &target);
            // what leaves the law is what the rotors realise: the allocation changes nothing
            let again = mixer.allocate(&out.command);
            let round_off = 4e3 * Real::EPSILON * authority.torque.x;
            assert!(
                (again.realised.torque - out.command.torque).amax() <= round_off,
                "{frame:?} t={t}"
            );
            assert!(out.command.thrust <= authority.thrust_max + 1e-9);
            worst_torque = worst_torque.max(out.command.torque.xy().amax());
            let info = plant.step(&out.command, &Default::default(), dt);
            c.set_saturated(info.saturated);
        }
        let s = plant.state();
        assert!(
            (s.position - target.position).norm() < 0.02,
            "{frame:?}: {s:?}"
        );
        let yaw_error = nnftsmc_core::math::wrap_angle(s.attitude.z - target.yaw);
        assert!(yaw_error.abs() < 0.02, "{frame:?}: yaw {}", s.attitude.z);
        assert!(worst_torque <= 2.0 * authority.torque.x, "{worst_torque}");
    }
}

/// Sims 2 and 3 on the rigid body at 100 Hz and 1 kHz with the flight gains for a perfect state: completed,
/// steady-state RMS below 1 mm.
#[test]
fn flight_gains_fly_the_paper_trajectories_on_the_rigid_body() {
    let nominal = QuadrotorParams::default();
    for sim in [2, 3] {
        let sc = scenario::paper(sim).unwrap();
        for rate in [100.0, 1000.0] {
            let gains = AnyGains::for_vehicle_sensing(
                ControllerKind::NnNftsmc,
                &nominal,
                rate,
                &SensorNoise::none(),
            )
            .unwrap();
            let config = SimConfig {
                dt: 1.0 / rate,
                ..SimConfig::default()
            };
            let job = nnftsmc_core::batch::Job {
                nominal: &nominal,
                plant: PlantModel::RigidBody,
                gains: &gains,
                scenario: &sc,
                config: &config,
            };
            let s = job.run(|_| {}).unwrap();
            assert_eq!(s.status, Status::Completed, "sim {sim} at {rate} Hz");
            assert!(
                s.metrics.steady_state_rms_norm < 1e-3,
                "sim {sim} at {rate} Hz: {}",
                s.metrics.steady_state_rms_norm
            );
        }
    }
    // the plain run helper agrees with the job (one code path)
    let sc = scenario::paper(3).unwrap();
    let mut plant = RigidBodyPlant::new(sc.plant_params(&nominal).unwrap()).unwrap();
    let mut c = NnNftsmc::new(
        &nominal,
        &NnNftsmcGains::for_vehicle(&nominal, 200.0).unwrap(),
    )
    .unwrap();
    let config = SimConfig {
        dt: 5e-3,
        duration: Some(20.0),
        ..SimConfig::default()
    };
    let s = sim::run(&mut plant, &mut c, &sc, &config, |_| {}).unwrap();
    assert_eq!(s.status, Status::Completed);
    assert_eq!(c.name(), "nn-nftsmc");
}

/// Steady-state RMS [m] of sim `sim` on the rigid body at `rate` with `gains`, sensing `noise`.
fn steady_rms(sim: u8, rate: Real, gains: &AnyGains, noise: SensorNoise) -> Real {
    let nominal = QuadrotorParams::default();
    let sc = scenario::paper(sim).unwrap();
    let config = SimConfig {
        dt: 1.0 / rate,
        noise,
        ..SimConfig::default()
    };
    let job = nnftsmc_core::batch::Job {
        nominal: &nominal,
        plant: PlantModel::RigidBody,
        gains,
        scenario: &sc,
        config: &config,
    };
    let s = job.run(|_| {}).unwrap();
    assert_eq!(
        s.status,
        Status::Completed,
        "sim {sim} at {rate} Hz, {noise:?}"
    );
    if std::env::var_os("NNFTSMC_PRINT").is_some() {
        println!(
            "sim {sim} {rate} Hz noise {:.4}: {:.5}",
            noise.velocity, s.metrics.steady_state_rms_norm
        );
    }
    s.metrics.steady_state_rms_norm
}

/// The rule designed for the default estimator (`for_vehicle`) flies sims 2 and 3 at 100 and 500 Hz under
/// that estimate's noise scaled from 0 to 4x: always completed, the error growing without a cliff (from 1x on
/// each step of the scale at most doubles it) and below 25 mm at 4x; at 1x no worse than the design for a
/// perfect state flown under the same noise (the failure the sensing term fixes).
#[test]
fn the_sensing_design_keeps_the_noise_driven_error_small_and_smooth() {
    let nominal = QuadrotorParams::default();
    let preset = SensorNoise::preset(DEFAULT_PRESET).unwrap().with_seed(7);
    for rate in [100.0, 500.0] {
        let designed = AnyGains::for_vehicle(ControllerKind::NnNftsmc, &nominal, rate).unwrap();
        let blind = AnyGains::for_vehicle_sensing(
            ControllerKind::NnNftsmc,
            &nominal,
            rate,
            &SensorNoise::none(),
        )
        .unwrap();
        for sim in [2, 3] {
            let rms: Vec<Real> = (0..=4)
                .map(|k| steady_rms(sim, rate, &designed, preset.scaled(k as Real)))
                .collect();
            // no cliff: from 1x on, each step of the scale at most doubles the error (plus 0.5 mm; growth in
            // proportion to the noise would multiply it by (k + 1)/k ≤ 2)
            assert!(rms[1] < rms[0] + 0.01, "sim {sim} at {rate} Hz: {rms:?}");
            for k in 1..4 {
                assert!(
                    rms[k + 1] <= 2.0 * rms[k] + 5e-4,
                    "sim {sim} at {rate} Hz: {rms:?}"
                );
            }
            assert!(rms[4] < 0.025, "sim {sim} at {rate} Hz: {rms:?}");
            let blind_rms = steady_rms(sim, rate, &blind, preset);
            assert!(
                rms[1] <= blind_rms,
                "sim {sim} at {rate} Hz: {} vs {blind_rms}",
                rms[1]
            );
        }
    }
}

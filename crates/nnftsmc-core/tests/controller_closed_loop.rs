//! Closed loop on the "paper" plant ([`EulerPlant`], SPEC §1.1) with the seed's scenarios (SPEC §3), 1 kHz:
//!
//! - NN-NFTSMC with its default gains flies sims 1, 2 and 3 to the end, and the position error settles: sim 3's
//!   steady-state RMS (final 20 s) is far inside the seed's claim of 1e-3 m;
//! - the known-bound ablation (NFTSMC) flies sim 3 to the end as well;
//! - Lyapunov evidence (SPEC §2.6): in the ideal case (no disturbance, the controller's model exact) `½ sᵀs`
//!   of each loop decreases along the trajectory once adapted.

use nnftsmc_core::controller::Diagnostics;
use nnftsmc_core::nftsmc::{Nftsmc, NftsmcGains};
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{self, SimConfig, Status, Summary};
use nnftsmc_core::{Controller, QuadrotorParams, Real};

fn fly(controller: &mut impl Controller, scenario: &Scenario) -> Summary {
    let nominal = QuadrotorParams::default();
    let mut plant = EulerPlant::new(scenario.plant_params(&nominal).unwrap()).unwrap();
    sim::run(
        &mut plant,
        controller,
        scenario,
        &SimConfig::default(),
        |_| {},
    )
    .unwrap()
}

fn nn_nftsmc() -> NnNftsmc {
    NnNftsmc::new(&QuadrotorParams::default(), &NnNftsmcGains::default()).unwrap()
}

fn report(name: &str, s: &Summary) {
    let m = &s.metrics;
    eprintln!(
        "{name}: {:?}, RMSE {:.4e} m (x {:.3e}, y {:.3e}, z {:.3e}), steady-state RMS {:.3e} m from {} s, \
         chattering [U, τ] {:.3?}",
        s.status,
        m.rmse_norm,
        m.rmse.x,
        m.rmse.y,
        m.rmse.z,
        m.steady_state_rms_norm,
        m.steady_state_start,
        m.chattering
    );
}

#[test]
fn nn_nftsmc_flies_sim3_and_the_error_settles() {
    let scenario = scenario::paper(3).unwrap();
    let s = fly(&mut nn_nftsmc(), &scenario);
    report("nn-nftsmc sim 3", &s);
    assert_eq!(s.status, Status::Completed);
    assert_eq!(s.steps, 80_000);
    // the seed's claim is "of order 1e-3 m"; with the default gains the figure is about 1e-5 m
    assert!(s.metrics.steady_state_rms_norm < 1e-4);
    assert!(s.metrics.max_error.amax() < 1.0);
}

#[test]
fn nn_nftsmc_flies_sims_1_and_2() {
    for n in [1, 2] {
        let scenario = scenario::paper(n).unwrap();
        let s = fly(&mut nn_nftsmc(), &scenario);
        report(&format!("nn-nftsmc sim {n}"), &s);
        assert_eq!(s.status, Status::Completed, "sim {n}");
        assert!(s.metrics.steady_state_rms_norm < 1e-3, "sim {n}");
    }
}

#[test]
fn known_bound_nftsmc_flies_sim3() {
    let scenario = scenario::paper(3).unwrap();
    let mut c = Nftsmc::new(&QuadrotorParams::default(), &NftsmcGains::default()).unwrap();
    let s = fly(&mut c, &scenario);
    report("nftsmc sim 3", &s);
    assert_eq!(s.status, Status::Completed);
    // about 8e-4 m: the fixed K2 that covers the bound chatters (see the chattering figures)
    assert!(s.metrics.steady_state_rms_norm < 2e-3);
}

/// `½ sᵀs` of the position and attitude loops.
fn lyapunov(d: &Diagnostics) -> [Real; 2] {
    [
        0.5 * d.position.s.dot(&d.position.s),
        0.5 * d.attitude.s.dot(&d.attitude.s),
    ]
}

/// What `½ sᵀs` of one loop did along a run sampled every `dt`: the reaching phase lasts until `‖s‖` first
/// falls to `reach`; the quasi-sliding phase after it.
struct Descent {
    /// End of the reaching phase [s] (the run's end if `‖s‖` never got to `reach`).
    reached: Real,
    /// Fraction of the reaching phase's steps on which `V` did not increase.
    decreasing: Real,
    /// From when on `‖s‖` stays at or below `reach` [s] (∞ if it ends above).
    settled: Real,
}

fn descent(v: &[Real], reach: Real, dt: Real) -> Descent {
    let inside = |x: Real| x <= 0.5 * reach * reach;
    let first = v.iter().position(|&x| inside(x)).unwrap_or(v.len() - 1);
    let reaching = &v[..=first];
    let down = reaching.windows(2).filter(|p| p[1] <= p[0]).count();
    let settled = match v.iter().rposition(|&x| !inside(x)) {
        None => 0.0,
        Some(k) if k + 1 < v.len() => (k + 1) as Real * dt,
        Some(_) => Real::INFINITY,
    };
    Descent {
        reached: first as Real * dt,
        decreasing: down as Real / reaching.len().saturating_sub(1).max(1) as Real,
        settled,
    }
}

#[test]
fn half_s_squared_decreases_in_the_ideal_case() {
    // ideal case (SPEC §2.6): no disturbance, no model error, no gyroscopic torque (the one term the
    // cascade's model drops), no actuator limits (the Euler plant has none); sim 3's reference on its first,
    // smooth segment [0, 4π) from sim 3's initial offset (0.5 m in y and z, 0.5 rad in yaw)
    let mut scenario = scenario::paper(3).unwrap();
    scenario.mass_error = 0.0;
    scenario.inertia_error = nnftsmc_core::Vec3::zeros();
    scenario.disturbance = Default::default();
    let config = SimConfig {
        duration: Some(12.0),
        ..SimConfig::default()
    };
    let mut plant = EulerPlant::new(QuadrotorParams::default())
        .unwrap()
        .with_gyroscopic(false);
    let mut c = nn_nftsmc();
    let mut v: Vec<[Real; 2]> = Vec::with_capacity(12_000);
    let s = sim::run(&mut plant, &mut c, &scenario, &config, |smp| {
        v.push(lyapunov(&smp.output.diagnostics));
    })
    .unwrap();
    assert_eq!(s.status, Status::Completed);
    // In discrete time (1 kHz, sign(s)) `s` cannot stay at 0: it enters a quasi-sliding band and chatters
    // there. Checked: each loop is inside ‖s‖ ≤ 3e-3 (m or rad) for good within 1 s, and `V` in the band
    // (the second half of the first segment, 6.3–12 s) is at least five orders of magnitude below `V(0)`.
    // Not asserted: that `V` never rises before, which the seed's argument says in continuous time for a loop
    // whose input is applied as computed. In the cascade at 1 ms it may (printed): the discrete steps can
    // overshoot, and the position loop's input, the commanded tilt, is realised through the attitude loop
    // with a lag. The law alone, in the continuous-time limit, never lets it rise:
    // `controller_double_integrator.rs`.
    let reach = 3e-3;
    for (k, name) in [(0, "position"), (1, "attitude")] {
        let series: Vec<Real> = v.iter().map(|p| p[k]).collect();
        let d = descent(&series, reach, config.dt);
        // V in the band: the second half of the first segment
        let band = series[6_300..].iter().cloned().fold(0.0, Real::max);
        eprintln!(
            "{name}: ½sᵀs from {:.2e} down to ‖s‖ = {reach:e} at {:.3} s, not increasing on {:.2} % of \
             those steps; inside for good from {:.3} s; in the band up to {:.2e}",
            series[0],
            d.reached,
            100.0 * d.decreasing,
            d.settled,
            band
        );
        assert!(d.settled < 1.0, "{name}: settled only at {} s", d.settled);
        assert!(
            series[0] > 1e5 * band,
            "{name}: V0 = {}, in the band up to {band}",
            series[0]
        );
    }
}

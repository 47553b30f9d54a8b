//! RK4 on the plants converges at fourth order: halving the step cuts the step-to-step difference of the final
//! state by about 16 (Richardson: `‖x_h − x_{h/2}‖ / ‖x_{h/2} − x_{h/4}‖ → 2⁴`).
//!
//! Math notes on the regime:
//! - The quadratic friction `Kfa η̇|η̇|` is only C¹ at `η̇ = 0`; a trajectory whose rates cross zero drops RK4 to
//!   third order at the crossing (measured: ratios → 8). The flight below keeps every rate positive (asserted),
//!   so the check is on the integrator, not on that kink of the model.
//! - Steps are coarse (h = 0.2, 0.1, 0.05 s, and in f64 also 0.025 s) so truncation error (≥ 3e-5 at h = 0.05)
//!   stands above f32 round-off (≈ 1e-6 for the paper plant).
//! - The rigid body's motor lag is taken at τ_m = 0.2 s so that h/τ_m ≤ 1 (with τ_m = 0.02 s the same check
//!   holds at ten times smaller steps). In f32 its lagged rotor speeds (≈ 200 rad/s) stall short of their command
//!   by up to ulp·τ_m/(2h) ≈ 1e-5 rad/s, a step-size-dependent offset that floors the difference at ≈ 1e-5; the
//!   f32 run therefore checks the rigid body without lag only (the lagged one runs in f64).
// `as f64` widens in the f32 build and is a no-op in the f64 build: the references are always f64.
#![allow(clippy::unnecessary_cast)]
#![allow(clippy::field_reassign_with_default)]

mod plant_support;

use nnftsmc_core::plant::{EulerPlant, RigidBodyPlant};
use nnftsmc_core::{
    Command, Disturbance, DisturbanceKind, Plant, QuadrotorParams, Real, State, Vec3,
};
use plant_support::*;

fn params() -> QuadrotorParams {
    let mut p = QuadrotorParams::default();
    p.motor_time_constant = 0.2;
    p
}

fn initial() -> State {
    State {
        position: Vec3::zeros(),
        velocity: Vec3::new(0.5, -0.3, 0.2),
        attitude: Vec3::new(0.1, -0.1, 0.0),
        attitude_rate: Vec3::new(0.8, 0.6, 0.5),
    }
}

/// Positive torques on all axes (the yaw one makes `Ω_r ≈ −40 rad/s`, so the gyroscopic term is exercised),
/// hover thrust, a constant disturbance.
fn command(p: &QuadrotorParams) -> Command {
    Command {
        thrust: p.hover_thrust(),
        torque: Vec3::repeat(5e-3),
    }
}

fn disturbance() -> Disturbance {
    Disturbance {
        kind: DisturbanceKind::Acceleration,
        linear: Vec3::new(0.1, 0.0, -0.1),
        angular: Vec3::new(0.2, 0.1, 0.1),
    }
}

const DURATION: Real = 1.0;

/// The coarsest steps whose ratios are checked: both types check `h = 0.2` (steps 0.2, 0.1, 0.05); f64 also
/// `h = 0.1` and `0.05`, where f32 round-off would dominate.
#[cfg(not(feature = "f32"))]
const BASES: &[Real] = &[0.2, 0.1, 0.05];
#[cfg(feature = "f32")]
const BASES: &[Real] = &[0.2];

/// Flies `plant` for [`DURATION`] with step `dt` and returns the final state as a vector (`read` picks it).
fn fly<P: Plant>(plant: &mut P, dt: Real, read: impl Fn(&P) -> Vec<f64>) -> Vec<f64> {
    let p = *plant.params();
    let steps = (DURATION / dt).round() as usize;
    assert!(
        (steps as Real * dt - DURATION).abs() < 1e-4,
        "dt must divide the duration"
    );
    run_constant(plant, &initial(), &command(&p), &disturbance(), dt, steps);
    read(plant)
}

/// Distance between two final states; entries listed in `angles` are compared modulo 2π.
fn distance(a: &[f64], b: &[f64], angles: core::ops::Range<usize>) -> f64 {
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| {
            let e = x - y;
            let e = if angles.contains(&i) {
                e.sin().atan2(e.cos())
            } else {
                e
            };
            e * e
        })
        .sum::<f64>()
        .sqrt()
}

/// Richardson ratios for each base step.
fn ratios<P: Plant>(
    plant: &mut P,
    read: impl Fn(&P) -> Vec<f64> + Copy,
    angles: core::ops::Range<usize>,
) -> Vec<f64> {
    BASES
        .iter()
        .map(|&h| {
            let x: Vec<Vec<f64>> = [h, h / 2.0, h / 4.0]
                .iter()
                .map(|&dt| fly(plant, dt, read))
                .collect();
            distance(&x[0], &x[1], angles.clone()) / distance(&x[1], &x[2], angles.clone())
        })
        .collect()
}

fn measured(plant: &impl Plant) -> Vec<f64> {
    let s = plant.state();
    [s.position, s.velocity, s.attitude, s.attitude_rate]
        .iter()
        .flat_map(f64s)
        .collect()
}

/// Position, velocity, quaternion, body rate and rotor speeds (scaled by the hover speed): the internal state,
/// free of the Euler-angle read-out's conditioning.
fn internal(plant: &RigidBodyPlant) -> Vec<f64> {
    let q = plant.quaternion();
    let hover = plant.params().hover_rotor_speed();
    let mut v: Vec<f64> = [plant.state().position, plant.state().velocity]
        .iter()
        .flat_map(f64s)
        .collect();
    v.extend([q.w, q.i, q.j, q.k].map(|c| c as f64));
    v.extend(f64s(&plant.body_rate()));
    v.extend(plant.rotor_speeds().map(|w| (w / hover) as f64));
    v
}

fn assert_fourth_order(label: &str, r: &[f64]) {
    assert_eq!(r.len(), BASES.len());
    eprintln!("{label}: steps {BASES:?} → error ratios {r:.3?}");
    for (h, ratio) in BASES.iter().zip(r) {
        assert!(
            (14.0..18.0).contains(ratio),
            "{label}, h = {h}: error ratio {ratio}"
        );
    }
}

#[test]
fn paper_plant_converges_at_fourth_order() {
    let mut plant = EulerPlant::new(params()).unwrap();
    // Precondition: no rate crosses zero (see the module notes).
    plant.reset(&initial());
    for _ in 0..1000 {
        plant.step(&command(plant.params()), &disturbance(), 1e-3);
        assert!(
            plant.state().attitude_rate.min() > 0.1,
            "{:?}",
            plant.state()
        );
    }
    assert_fourth_order("paper", &ratios(&mut plant, measured, 6..9));
}

#[test]
fn rigid_body_converges_at_fourth_order() {
    let mut variants = vec![(
        "rigid-body without lag",
        RigidBodyPlant::new(params()).unwrap().with_motor_lag(false),
    )];
    if cfg!(not(feature = "f32")) {
        variants.push((
            "rigid-body with lag",
            RigidBodyPlant::new(params()).unwrap(),
        ));
    }
    for (label, mut plant) in variants {
        plant.reset(&initial());
        for _ in 0..1000 {
            plant.step(&command(plant.params()), &disturbance(), 1e-3);
            assert!(
                plant.body_rate().min() > 0.1,
                "{label}: {:?}",
                plant.body_rate()
            );
        }
        assert_fourth_order(label, &ratios(&mut plant, internal, 0..0));
    }
}

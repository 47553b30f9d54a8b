//! For small roll and pitch and rotors without lag, the paper plant and the rigid body fly the same: the Euler
//! model treats `η̇` as the body rate, which is exact at `φ = θ = 0` and wrong only to first order in the tilt
//! times the rates.
// `as f64` widens in the f32 build and is a no-op in the f64 build: the references are always f64.
#![allow(clippy::unnecessary_cast)]

mod plant_support;

use nnftsmc_core::plant::{EulerPlant, RigidBodyPlant};
use nnftsmc_core::{
    math, Command, Disturbance, DisturbanceKind, Plant, QuadrotorParams, Real, State, Vec3,
};
use plant_support::*;

/// A small, smooth command sequence around hover, `scale` times thrust ±2 % and torques of a few 1e-4 N m.
fn command(params: &QuadrotorParams, t: Real, scale: Real) -> Command {
    Command {
        thrust: params.hover_thrust() * (1.0 + scale * 0.02 * math::sin(1.3 * t)),
        torque: Vec3::new(
            2e-4 * math::sin(2.0 * t),
            -1.5e-4 * math::sin(1.7 * t + 0.3),
            3e-4 * math::cos(0.9 * t),
        ) * scale,
    }
}

/// How far the two plants drift apart over 4 s, relative to how far they fly.
#[derive(Debug)]
struct Agreement {
    /// Largest |φ|, |θ| [rad].
    max_tilt: f64,
    /// Largest distance from the start [m].
    excursion: f64,
    /// Largest position gap / excursion.
    position: f64,
    /// Largest roll/pitch gap / largest tilt.
    tilt: f64,
    /// Largest yaw gap / largest yaw excursion.
    yaw: f64,
}

fn fly_both(scale: Real) -> Agreement {
    let params = QuadrotorParams::default();
    let initial = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        attitude: Vec3::new(0.0, 0.0, 0.7),
        ..State::default()
    };
    let mut paper = EulerPlant::new(params).unwrap();
    let mut rigid = RigidBodyPlant::new(params).unwrap().with_motor_lag(false);
    paper.reset(&initial);
    rigid.reset(&initial);
    let (dt, steps) = (1e-3, 4000);
    let (mut max_tilt, mut excursion, mut yaw_excursion) = (0.0f64, 0.0f64, 0.0f64);
    let (mut position_gap, mut tilt_gap, mut yaw_gap) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..steps {
        let c = command(&params, k as Real * dt, scale);
        paper.step(&c, &Disturbance::none(), dt);
        assert!(!rigid.step(&c, &Disturbance::none(), dt).saturated);
        let (a, b) = (paper.state(), rigid.state());
        max_tilt = max_tilt.max(a.attitude.x.abs().max(a.attitude.y.abs()) as f64);
        excursion = excursion.max(((a.position - initial.position).norm()) as f64);
        yaw_excursion = yaw_excursion.max((a.attitude.z - initial.attitude.z).abs() as f64);
        position_gap = position_gap.max((a.position - b.position).norm() as f64);
        let tilt = (a.attitude.x - b.attitude.x)
            .abs()
            .max((a.attitude.y - b.attitude.y).abs());
        tilt_gap = tilt_gap.max(tilt as f64);
        yaw_gap = yaw_gap.max((a.attitude.z - b.attitude.z).abs() as f64);
    }
    Agreement {
        max_tilt,
        excursion,
        position: position_gap / excursion,
        tilt: tilt_gap / max_tilt,
        yaw: yaw_gap / yaw_excursion,
    }
}

#[test]
fn small_angle_trajectories_agree_to_first_order_in_the_tilt() {
    let full = fly_both(1.0);
    let half = fly_both(0.5);
    eprintln!("scale 1: {full:?}\nscale 0.5: {half:?}");
    // The flight is small-angle but not trivial (about 0.1 rad of tilt, metres of travel).
    assert!(full.max_tilt < 0.12 && full.max_tilt > 0.05, "{full:?}");
    assert!(full.excursion > 1.0, "{full:?}");
    for a in [&full, &half] {
        // The neglected kinematics (W(η) − I) are O(tilt): each relative gap stays below the tilt itself.
        for gap in [a.position, a.tilt, a.yaw] {
            assert!(gap <= a.max_tilt, "{a:?}");
        }
    }
    // ... and shrinks in proportion to it: half the commands, half the tilt, half the relative gap.
    for (f, h) in [
        (full.position, half.position),
        (full.tilt, half.tilt),
        (full.yaw, half.yaw),
    ] {
        assert!((1.7..2.3).contains(&(f / h)), "relative gaps {f} vs {h}");
    }
}

#[test]
fn gyroscopic_terms_agree_in_sign_and_size() {
    // A roll (then a pitch) rate with unequal rotors (a yaw torque command, cancelled on the body by an equal and
    // opposite disturbance so that yaw stays at rest): Ω_r ≈ −158 rad/s drives pitch through +Jr Ω_r φ̇ / Iy
    // and roll through −Jr Ω_r θ̇ / Ix in both models. The rigid body's sign is fixed by momentum
    // conservation (tests/plant_rigid_body.rs).
    let params = QuadrotorParams::default();
    let yaw = 0.02;
    let c = Command {
        thrust: params.hover_thrust(),
        torque: Vec3::new(0.0, 0.0, yaw),
    };
    let cancel = Disturbance {
        kind: DisturbanceKind::Force,
        linear: Vec3::zeros(),
        angular: Vec3::new(0.0, 0.0, -yaw),
    };
    let (dt, steps) = (1e-3, 100);
    // (initial rate axis, affected axis, expected effect Jr Ω_r (±rate) / I · t after 0.1 s)
    let jr_omega = params.rotor_inertia as f64 * -158.0;
    let cases = [
        (0, 1, jr_omega / params.inertia.y as f64 * 0.1),
        (1, 0, -jr_omega / params.inertia.x as f64 * 0.1),
    ];
    for (from, to, expected) in cases {
        let mut rate = Vec3::zeros();
        rate[from] = 1.0;
        let initial = State {
            attitude_rate: rate,
            ..State::default()
        };
        let affected = |plant: &mut dyn Plant| {
            run_constant(plant, &initial, &c, &cancel, dt, steps).attitude_rate[to] as f64
        };
        let paper = affected(&mut EulerPlant::new(params).unwrap());
        let paper_off = affected(&mut EulerPlant::new(params).unwrap().with_gyroscopic(false));
        let rigid = affected(&mut RigidBodyPlant::new(params).unwrap().with_motor_lag(false));
        let rigid_off = affected(
            &mut RigidBodyPlant::new(params)
                .unwrap()
                .with_motor_lag(false)
                .with_gyroscopic(false),
        );
        eprintln!(
            "axis {from} → {to}, after 0.1 s: paper {paper:e} (off {paper_off:e}), rigid {rigid:e} (off {rigid_off:e}), expected {expected:e}"
        );
        let effect = rigid - rigid_off;
        assert!(
            (effect - expected).abs() < 0.1 * expected.abs(),
            "gyroscopic effect {effect} vs {expected}"
        );
        assert!(
            (paper - rigid).abs() <= 0.05 * effect.abs(),
            "paper {paper} vs rigid {rigid}"
        );
        assert!((paper_off - rigid_off).abs() <= 0.05 * effect.abs());
    }
}

//! Rigid-body plant invariants: torque-free motion conserves angular momentum and kinetic energy with a unit
//! quaternion; the gyroscopic term conserves the total (body + rotor) momentum; the Euler read-out inverts the
//! reset; rotor saturation is reported.
// `as f64` widens in the f32 build and is a no-op in the f64 build: the references are always f64.
#![allow(clippy::unnecessary_cast)]
#![allow(clippy::field_reassign_with_default)]

mod plant_support;

use nnftsmc_core::mixer::Mixer;
use nnftsmc_core::plant::rigid_body::{
    body_rate_from_euler_rate, euler_from_quaternion, euler_rate_from_body_rate,
    quaternion_from_euler,
};
use nnftsmc_core::plant::{EulerPlant, RigidBodyPlant};
use nnftsmc_core::{
    math, Command, Disturbance, DisturbanceKind, Plant, QuadrotorParams, State, Vec3,
};
use plant_support::*;

/// Asymmetric inertia (so the free motion tumbles), no friction.
fn frictionless_asymmetric() -> QuadrotorParams {
    let mut p = QuadrotorParams::default();
    p.inertia = Vec3::new(3.8e-3, 5.2e-3, 7.7e-3);
    p.angular_drag_quadratic = Vec3::zeros();
    p.angular_drag_linear = Vec3::zeros();
    p
}

fn tumbling_start() -> State {
    State {
        attitude: Vec3::new(0.3, -0.2, 1.0),
        attitude_rate: Vec3::new(2.0, 3.0, -1.0),
        ..State::default()
    }
}

/// World-frame angular momentum `R(q) (J ω + h_body)` and kinetic energy `½ ωᵀ J ω`, in f64.
fn momentum_and_energy(plant: &RigidBodyPlant, rotor_momentum: Vec3) -> ([f64; 3], f64) {
    let j = plant.params().inertia;
    let w = plant.body_rate();
    let l_body = j.component_mul(&w) + rotor_momentum;
    let l_world = plant.quaternion() * l_body;
    (f64s(&l_world), 0.5 * (w.dot(&j.component_mul(&w))) as f64)
}

fn largest_difference(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Relative drift tolerance over the runs below (10⁴ steps of 1 ms): truncation is ≈ 5e-13 in f64; round-off,
/// measured ≈ 50 ε in f32, is allowed 1000 ε (an order of magnitude of margin, far below the 0.1 that wrong
/// physics gives).
fn drift_tolerance() -> f64 {
    1e-9 + 1000.0 * EPS
}

#[test]
fn torque_free_body_conserves_angular_momentum_and_energy() {
    let params = frictionless_asymmetric();
    let mut plant = RigidBodyPlant::new(params)
        .unwrap()
        .with_gyroscopic(false)
        .with_motor_lag(false);
    plant.reset(&tumbling_start());
    let (l0, e0) = momentum_and_energy(&plant, Vec3::zeros());
    let w0 = plant.body_rate();
    let l0_norm = l0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (dt, steps) = (1e-3, 10_000);
    let (mut worst_l, mut worst_e, mut worst_q, mut rate_change) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        let info = plant.step(&hover_command(&params), &Disturbance::none(), dt);
        assert!(!info.saturated);
        let (l, e) = momentum_and_energy(&plant, Vec3::zeros());
        worst_l = worst_l.max(
            l.iter()
                .zip(l0)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / l0_norm,
        );
        worst_e = worst_e.max((e - e0).abs() / e0);
        worst_q = worst_q.max((plant.quaternion().as_ref().norm() as f64 - 1.0).abs());
        rate_change = rate_change.max(((plant.body_rate() - w0).norm() / w0.norm()) as f64);
    }
    let tol = drift_tolerance();
    eprintln!("momentum {worst_l:e}, energy {worst_e:e}, |q|−1 {worst_q:e}, tol {tol:e}, rate change {rate_change}");
    assert!(
        worst_l <= tol,
        "angular momentum drift {worst_l:e} > {tol:e}"
    );
    assert!(worst_e <= tol, "energy drift {worst_e:e} > {tol:e}");
    assert!(worst_q <= 4.0 * EPS, "|q| − 1 = {worst_q:e}");
    // The test is not trivial: the body rate itself changes by order one (it tumbles).
    assert!(rate_change > 0.5, "body rate changed by only {rate_change}");
}

#[test]
fn gyroscopic_term_conserves_body_plus_rotor_momentum() {
    // A yaw torque command makes the rotors unequal (Ω_r ≈ −158 rad/s); an equal and opposite disturbance moment
    // cancels its effect on the body, so the only moment left is the gyroscopic one, which exchanges momentum
    // between body and rotors: R(q) (J ω + Jr Ω_r e3) is conserved, R(q) J ω alone is not.
    let params = frictionless_asymmetric();
    let yaw = 0.02;
    let command = Command {
        thrust: params.hover_thrust(),
        torque: Vec3::new(0.0, 0.0, yaw),
    };
    let cancel = Disturbance {
        kind: DisturbanceKind::Force,
        linear: Vec3::zeros(),
        angular: Vec3::new(0.0, 0.0, -yaw),
    };
    let mut plant = RigidBodyPlant::new(params).unwrap().with_motor_lag(false);
    plant.reset(&tumbling_start());
    plant.step(&command, &cancel, 1e-3); // rotors now at the command
    let residual = Mixer::residual_speed(&plant.rotor_speeds());
    assert!((residual + 158.0).abs() < 2.0, "Ω_r = {residual}");
    let rotor = Vec3::new(0.0, 0.0, params.rotor_inertia * residual);
    let (l0, _) = momentum_and_energy(&plant, rotor);
    let (b0, _) = momentum_and_energy(&plant, Vec3::zeros());
    let l0_norm = l0.iter().map(|x| x * x).sum::<f64>().sqrt();
    let steps = 5000;
    for _ in 0..steps {
        plant.step(&command, &cancel, 1e-3);
    }
    let (l, _) = momentum_and_energy(&plant, rotor);
    let (b, _) = momentum_and_energy(&plant, Vec3::zeros());
    let total_drift = largest_difference(l, l0) / l0_norm;
    let body_drift = largest_difference(b, b0) / l0_norm;
    let tol = drift_tolerance();
    eprintln!(
        "total momentum drift {total_drift:e} (tol {tol:e}), body-only change {body_drift:e}"
    );
    assert!(
        total_drift <= tol,
        "total momentum drift {total_drift:e} > {tol:e}"
    );
    assert!(
        body_drift > 0.05 && body_drift > 10.0 * tol,
        "body momentum alone changed by only {body_drift:e}"
    );
}

#[test]
fn euler_read_out_inverts_the_reset() {
    let cases = [
        (Vec3::new(0.3, -0.4, 2.5), Vec3::new(0.7, -0.2, 1.1)),
        (Vec3::new(-1.2, 0.9, -3.0), Vec3::new(-2.0, 0.5, 0.3)),
        (Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 3.0)),
        (Vec3::new(0.1, 1.5, 0.2), Vec3::new(0.3, 0.1, -0.2)), // 4° from gimbal lock
    ];
    let params = QuadrotorParams::default();
    let mut plant = RigidBodyPlant::new(params).unwrap();
    for (attitude, rate) in cases {
        plant.reset(&State {
            position: Vec3::new(1.0, 2.0, 3.0),
            velocity: Vec3::new(-1.0, 0.5, 0.0),
            attitude,
            attitude_rate: rate,
        });
        let s = plant.state();
        // asin near θ = ±90° and W⁻¹'s 1/cos θ amplify round-off by up to 1/cos θ.
        let amplification = 1.0 / (attitude.y as f64).cos().abs();
        let tol = 16.0 * EPS * amplification * amplification;
        assert!(
            max_diff(&s.attitude, f64s(&attitude)) <= tol,
            "{attitude:?}: {:?}",
            s.attitude
        );
        let scale = rate.norm() as f64;
        assert!(
            max_diff(&s.attitude_rate, f64s(&rate)) <= tol * scale,
            "{rate:?}: {:?}",
            s.attitude_rate
        );
        assert_eq!(s.position, Vec3::new(1.0, 2.0, 3.0));
        // The free functions agree with the plant and with each other.
        let q = quaternion_from_euler(&attitude);
        assert!((plant.quaternion().as_ref() - q.as_ref()).norm() == 0.0);
        assert!(max_diff(&euler_from_quaternion(&q), f64s(&attitude)) <= tol);
        let w = body_rate_from_euler_rate(&attitude, &rate);
        assert_eq!(plant.body_rate(), w);
        assert!(max_diff(&euler_rate_from_body_rate(&attitude, &w), f64s(&rate)) <= tol * scale);
    }
}

#[test]
fn body_rate_is_not_the_euler_rate_off_level() {
    // ω = W(η) η̇ differs from η̇ once tilted: a pure yaw rate at 30° roll has a body y component.
    let attitude = Vec3::new(math::PI / 6.0, 0.0, 0.0);
    let w = body_rate_from_euler_rate(&attitude, &Vec3::new(0.0, 0.0, 1.0));
    let tol = 4.0 * EPS;
    assert!((w.x as f64).abs() <= tol, "{w:?}");
    assert!((w.y as f64 - 0.5).abs() <= tol, "{w:?}");
    assert!((w.z as f64 - 0.75f64.sqrt()).abs() <= tol, "{w:?}");
}

#[test]
fn rotor_saturation_is_reported_and_applied() {
    let params = QuadrotorParams::default();
    let too_much = Command {
        thrust: 4.0 * params.hover_thrust(),
        torque: Vec3::zeros(),
    };
    let mut plant = RigidBodyPlant::new(params).unwrap();
    let mut paper = EulerPlant::new(params).unwrap();
    for _ in 0..200 {
        assert!(plant.step(&too_much, &Disturbance::none(), 1e-3).saturated);
        assert!(!paper.step(&too_much, &Disturbance::none(), 1e-3).saturated);
    }
    // After 10 τ_m the rotors sit at the limit: thrust 3 m g, not the 4 m g asked for.
    for w in plant.rotor_speeds() {
        assert!(
            ((w - params.rotor_speed_max) / params.rotor_speed_max).abs() < 1e-4,
            "{w}"
        );
    }
    let realised = Mixer::new(&params)
        .unwrap()
        .forward(&plant.rotor_speeds())
        .thrust;
    assert!(((realised / params.hover_thrust()) as f64 - 3.0).abs() < 1e-3);
    // A modest command is realised without saturation.
    let modest = Command {
        thrust: 1.2 * params.hover_thrust(),
        torque: Vec3::new(1e-3, -1e-3, 1e-4),
    };
    assert!(!plant.step(&modest, &Disturbance::none(), 1e-3).saturated);
}

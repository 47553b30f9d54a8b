//! Helpers shared by the `plant_*` integration tests: type-aware tolerances, both plants built the same way,
//! closed-form references in `f64`.
#![allow(dead_code)] // each test binary uses a different subset

use nnftsmc_core::plant::{AnyPlant, EulerPlant, Plant, PlantModel, RigidBodyPlant};
use nnftsmc_core::{Command, Disturbance, QuadrotorParams, Real, State, Vec3};

/// Machine epsilon of the crate's scalar type, in `f64` (references are computed in `f64`).
pub const EPS: f64 = Real::EPSILON as f64;

/// `v` as `f64` components.
pub fn f64s(v: &Vec3) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

/// Largest absolute component difference between `v` and `reference`.
pub fn max_diff(v: &Vec3, reference: [f64; 3]) -> f64 {
    f64s(v)
        .iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Both plants built from `params`: the paper plant, and the rigid body without motor lag (rotors jump to
/// the command, so both realise the command exactly when it is inside the rotor limits).
pub fn both_ideal(params: QuadrotorParams) -> [AnyPlant; 2] {
    [
        EulerPlant::new(params).unwrap().into(),
        RigidBodyPlant::new(params)
            .unwrap()
            .with_motor_lag(false)
            .into(),
    ]
}

/// The plant's model name, for assertion messages.
pub fn name(plant: &AnyPlant) -> &'static str {
    plant.model().name()
}

/// Resets `plant` to `initial` and steps it `steps` times with a constant command and disturbance.
pub fn run_constant(
    plant: &mut (impl Plant + ?Sized),
    initial: &State,
    command: &Command,
    disturbance: &Disturbance,
    dt: Real,
    steps: usize,
) -> State {
    plant.reset(initial);
    for _ in 0..steps {
        plant.step(command, disturbance, dt);
    }
    plant.state()
}

/// `U = m g`, zero torque.
pub fn hover_command(params: &QuadrotorParams) -> Command {
    Command {
        thrust: params.hover_thrust(),
        torque: Vec3::zeros(),
    }
}

/// Position and velocity along one axis under `ẍ = a − k ẋ` (constant `a`, linear drag `k ≥ 0`) from
/// `(x0, v0)` after `t`: `v = v0 e^{−kt} + a (1 − e^{−kt})/k`, `x = x0 + v0 (1 − e^{−kt})/k + a (t − (1 − e^{−kt})/k)/k`
/// (the `k → 0` limit `x0 + v0 t + a t²/2` taken when `k t` is tiny).
pub fn linear_drag_motion(x0: f64, v0: f64, a: f64, k: f64, t: f64) -> (f64, f64) {
    let kt = k * t;
    if kt < 1e-6 {
        return (x0 + v0 * t + 0.5 * a * t * t, v0 + a * t);
    }
    let one_minus = -(-kt).exp_m1(); // 1 − e^{−kt} without cancellation
    let v = v0 * (1.0 - one_minus) + a * one_minus / k;
    // t − (1 − e^{−kt})/k = (kt − (1 − e^{−kt}))/k, evaluated by series when kt is small.
    let rest = if kt < 1e-2 {
        t * t * (0.5 - kt / 6.0 + kt * kt / 24.0 - kt * kt * kt / 120.0)
    } else {
        (kt - one_minus) / (k * k)
    };
    (x0 + v0 * one_minus / k + a * rest, v)
}

/// Angle and rate about one principal axis under `I ẅ = τ − K ẇ|ẇ|` from rest (`K > 0`, `τ ≠ 0` of either
/// sign): `ẇ = v∞ tanh(t/T)`, `w = w0 + v∞ T ln cosh(t/T)` with `v∞ = sign(τ) √(|τ|/K)`, `T = I/√(|τ|K)`.
pub fn quadratic_friction_spin_up(
    w0: f64,
    inertia: f64,
    torque: f64,
    k: f64,
    t: f64,
) -> (f64, f64) {
    let v_inf = torque.signum() * (torque.abs() / k).sqrt();
    let tc = inertia / (torque.abs() * k).sqrt();
    (
        w0 + v_inf * tc * (t / tc).cosh().ln(),
        v_inf * (t / tc).tanh(),
    )
}

/// Every plant model, for tests that loop over them.
pub fn models() -> [PlantModel; 2] {
    PlantModel::ALL
}

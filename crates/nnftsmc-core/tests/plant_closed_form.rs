//! Both plants against closed-form solutions: hover, free fall with drag, constant tilted thrust, constant
//! disturbance, spin-up against quadratic friction, and the rigid body's first-order motor lag.
// `as f64` widens in the f32 build and is a no-op in the f64 build: the references are always f64.
#![allow(clippy::unnecessary_cast)]
#![allow(clippy::field_reassign_with_default)]

mod plant_support;

use nnftsmc_core::plant::{AnyPlant, EulerPlant, Plant, RigidBodyPlant};
use nnftsmc_core::{Command, Disturbance, DisturbanceKind, QuadrotorParams, Real, State, Vec3};
use plant_support::*;

#[test]
fn hover_holds_position_and_attitude_for_ten_seconds() {
    let params = QuadrotorParams::default();
    let initial = State {
        position: Vec3::new(1.0, -2.0, 3.0),
        attitude: Vec3::new(0.0, 0.0, 0.5),
        ..State::default()
    };
    let (dt, steps) = (1e-3, 10_000);
    // Round-off bound: U/m − g is off by a few ε g; over T = 10 s that moves the body by ½ (8 ε g) T².
    let t = 10.0;
    let position_tol = 4.0 * EPS * params.gravity as f64 * t * t;
    let angle_tol = 16.0 * EPS;
    // Default (lagged) rigid body too: its rotors start at hover speed and are commanded to it.
    let mut plants = both_ideal(params).to_vec();
    plants.push(RigidBodyPlant::new(params).unwrap().into());
    for mut plant in plants {
        let end = run_constant(
            &mut plant,
            &initial,
            &hover_command(&params),
            &Disturbance::none(),
            dt,
            steps,
        );
        let drift = max_diff(&end.position, f64s(&initial.position));
        assert!(
            drift <= position_tol,
            "{}: position drift {drift:e} > {position_tol:e}",
            name(&plant)
        );
        let tilt = max_diff(&end.attitude, f64s(&initial.attitude));
        assert!(
            tilt <= angle_tol,
            "{}: attitude drift {tilt:e}",
            name(&plant)
        );
        assert!(
            max_diff(&end.attitude_rate, [0.0; 3]) <= angle_tol,
            "{}",
            name(&plant)
        );
        assert!(
            (plant.time() as f64 - t).abs() <= steps as f64 * EPS * t,
            "{}",
            name(&plant)
        );
        if let AnyPlant::RigidBody(rb) = &plant {
            for w in rb.rotor_speeds() {
                assert!(((w - params.hover_rotor_speed()) as f64).abs() <= 4.0 * EPS * w as f64);
            }
        }
    }
}

#[test]
fn free_fall_with_linear_drag_matches_closed_form() {
    let params = QuadrotorParams::default();
    let initial = State {
        position: Vec3::new(0.5, 0.0, 20.0),
        velocity: Vec3::new(2.0, -1.0, 0.5),
        ..State::default()
    };
    let (dt, steps) = (1e-2, 200);
    let t = dt as f64 * steps as f64;
    let g = params.gravity as f64;
    let reference: [(f64, f64); 3] = core::array::from_fn(|i| {
        let k = (params.translational_drag[i] / params.mass) as f64;
        let a = if i == 2 { -g } else { 0.0 };
        linear_drag_motion(
            initial.position[i] as f64,
            initial.velocity[i] as f64,
            a,
            k,
            t,
        )
    });
    // Round-off accumulates at most linearly over the steps, on the scale of the 20 m drop.
    let tol = 1e-9 + 4.0 * EPS * steps as f64 * 20.0;
    for mut plant in both_ideal(params) {
        let end = run_constant(
            &mut plant,
            &initial,
            &Command::default(),
            &Disturbance::none(),
            dt,
            steps,
        );
        let ep = max_diff(&end.position, reference.map(|r| r.0));
        let ev = max_diff(&end.velocity, reference.map(|r| r.1));
        assert!(
            ep <= tol && ev <= tol,
            "{}: position {ep:e}, velocity {ev:e}, tol {tol:e}",
            name(&plant)
        );
        // The fall really happened (about 19.6 m down).
        assert!(end.position.z < 2.0, "{}", name(&plant));
    }
}

/// `R(η) e3` as SPEC §1.1 writes it, in `f64`.
fn thrust_direction(attitude: &Vec3) -> [f64; 3] {
    let [phi, theta, psi] = f64s(attitude);
    let (sf, cf, st, ct, sp, cp) = (
        phi.sin(),
        phi.cos(),
        theta.sin(),
        theta.cos(),
        psi.sin(),
        psi.cos(),
    );
    [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct]
}

#[test]
fn tilted_constant_thrust_gives_the_closed_form_acceleration() {
    let params = QuadrotorParams::default();
    let attitude = Vec3::new(0.1, -0.2, 0.7);
    let initial = State {
        attitude,
        ..State::default()
    };
    let command = Command {
        thrust: 1.3 * params.hover_thrust(),
        torque: Vec3::zeros(),
    };
    let (dt, steps) = (1e-2, 300);
    let t = dt as f64 * steps as f64;
    let n = thrust_direction(&attitude);
    let u_over_m = (command.thrust / params.mass) as f64;
    let reference: [(f64, f64); 3] = core::array::from_fn(|i| {
        let k = (params.translational_drag[i] / params.mass) as f64;
        let g = if i == 2 { params.gravity as f64 } else { 0.0 };
        linear_drag_motion(0.0, 0.0, n[i] * u_over_m - g, k, t)
    });
    // Expected lateral acceleration for this attitude: ẍ ≈ −1.17, ÿ ≈ −1.44 m/s² (about 5 m in 3 s).
    assert!(reference[0].0 < -4.0 && reference[1].0 < -5.0);
    let tol = 1e-9 + 8.0 * EPS * steps as f64 * 10.0;
    for mut plant in both_ideal(params) {
        let end = run_constant(
            &mut plant,
            &initial,
            &command,
            &Disturbance::none(),
            dt,
            steps,
        );
        let ep = max_diff(&end.position, reference.map(|r| r.0));
        let ev = max_diff(&end.velocity, reference.map(|r| r.1));
        assert!(
            ep <= tol && ev <= tol,
            "{}: position {ep:e}, velocity {ev:e}, tol {tol:e}",
            name(&plant)
        );
        // Zero torque at zero rate: the attitude stays put.
        assert!(
            max_diff(&end.attitude, f64s(&attitude)) <= 64.0 * EPS,
            "{}",
            name(&plant)
        );
    }
}

#[test]
fn constant_disturbance_of_either_kind_accelerates_the_true_mass_and_inertia() {
    // True parameters differ from nominal: a force must be divided by the true mass, not the nominal one.
    let params = QuadrotorParams::default()
        .with_uncertainty(0.15, Vec3::new(0.1, -0.1, 0.05))
        .unwrap();
    let both_kinds = |linear: Vec3, angular: Vec3| {
        [
            Disturbance {
                kind: DisturbanceKind::Acceleration,
                linear,
                angular,
            },
            Disturbance {
                kind: DisturbanceKind::Force,
                linear: linear * params.mass,
                angular: angular.component_mul(&params.inertia),
            },
        ]
    };
    let dt = 1e-2;

    // Linear: ẍ = d − Kft ẋ / m from hover, attitude untouched.
    let acceleration = Vec3::new(0.1, -0.2, 0.05);
    let steps = 100;
    let t = dt as f64 * steps as f64;
    let reference: [(f64, f64); 3] = core::array::from_fn(|i| {
        let k = (params.translational_drag[i] / params.mass) as f64;
        linear_drag_motion(0.0, 0.0, acceleration[i] as f64, k, t)
    });
    for disturbance in both_kinds(acceleration, Vec3::zeros()) {
        for mut plant in both_ideal(params) {
            let end = run_constant(
                &mut plant,
                &State::default(),
                &hover_command(&params),
                &disturbance,
                dt,
                steps,
            );
            let ep = max_diff(&end.position, reference.map(|r| r.0));
            let ev = max_diff(&end.velocity, reference.map(|r| r.1));
            let tol = 1e-9 + 64.0 * EPS;
            assert!(
                ep <= tol && ev <= tol,
                "{} {:?}: position {ep:e}, velocity {ev:e}",
                name(&plant),
                disturbance.kind
            );
        }
    }

    // Angular, one axis at a time (so no cross-coupling), friction off: η = α t²/2.
    let mut no_friction = params;
    no_friction.angular_drag_quadratic = Vec3::zeros();
    let steps = 50;
    let t = dt as f64 * steps as f64;
    for axis in 0..3 {
        let mut angular = Vec3::zeros();
        angular[axis] = 0.4;
        for disturbance in both_kinds(Vec3::zeros(), angular) {
            for mut plant in both_ideal(no_friction) {
                let end = run_constant(
                    &mut plant,
                    &State::default(),
                    &hover_command(&no_friction),
                    &disturbance,
                    dt,
                    steps,
                );
                let want = f64s(&angular).map(|a| 0.5 * a * t * t);
                let e = max_diff(&end.attitude, want);
                assert!(
                    e <= 1e-9 + 64.0 * EPS,
                    "{} {:?} axis {axis}: attitude {e:e}",
                    name(&plant),
                    disturbance.kind
                );
            }
        }
    }
}

#[test]
fn pure_torque_spins_up_against_quadratic_friction() {
    // Roll (gyroscopic term off: a roll rate with unequal rotors would otherwise couple into pitch) and yaw
    // (gyroscopic term on: it acts only on roll and pitch, which stay at rest).
    let params = QuadrotorParams::default();
    // Math note: friction matters once t ≳ T = I/√(τK); the angle reached then is of order I/K (6.9 rad in
    // roll, 12 rad in yaw), so the torques are chosen to make t/T ≈ 0.6 at t = 1 s (ω̇ 10 % below τ t / I).
    // The yaw torque takes rotors 1 and 3 down to 95 rad/s and 2 and 4 up to 266 rad/s: Ω_r ≈ −340 rad/s,
    // a large gyroscopic term that must still leave roll and pitch at rest.
    let (dt, steps) = (1e-3, 1000);
    let t = dt as f64 * steps as f64;
    // Both signs: the friction must brake either way (`Kfa η̇|η̇|`, not `Kfa η̇²`).
    let cases = [
        (0, 1e-2, false),
        (0, -1e-2, false),
        (1, -1e-2, false),
        (2, 4e-2, true),
        (2, -4e-2, true),
    ];
    for (axis, torque, gyro) in cases {
        let mut tau = Vec3::zeros();
        tau[axis] = torque;
        let command = Command {
            thrust: params.hover_thrust(),
            torque: tau,
        };
        let (angle, rate) = quadratic_friction_spin_up(
            0.0,
            params.inertia[axis] as f64,
            torque as f64,
            params.angular_drag_quadratic[axis] as f64,
            t,
        );
        // Friction must matter in this regime: frictionless spin-up would reach τ t / I.
        let frictionless = torque as f64 * t / params.inertia[axis] as f64;
        assert!(
            rate.abs() < 0.92 * frictionless.abs(),
            "{rate} vs {frictionless}"
        );
        let plants: [AnyPlant; 2] = [
            EulerPlant::new(params)
                .unwrap()
                .with_gyroscopic(gyro)
                .into(),
            RigidBodyPlant::new(params)
                .unwrap()
                .with_motor_lag(false)
                .with_gyroscopic(gyro)
                .into(),
        ];
        for mut plant in plants {
            let end = run_constant(
                &mut plant,
                &State::default(),
                &command,
                &Disturbance::none(),
                dt,
                steps,
            );
            let tol = 1e-9 + 4.0 * EPS * steps as f64;
            let ea = (end.attitude[axis] as f64 - angle).abs();
            let er = (end.attitude_rate[axis] as f64 - rate).abs();
            assert!(
                ea <= tol && er <= tol,
                "{} axis {axis}: angle {ea:e}, rate {er:e}",
                name(&plant)
            );
            for other in (0..3).filter(|&o| o != axis) {
                assert!(
                    (end.attitude[other] as f64).abs() <= tol,
                    "{} axis {other}",
                    name(&plant)
                );
            }
        }
    }
}

#[test]
fn rotors_follow_their_command_with_first_order_lag() {
    let mut params = QuadrotorParams::default();
    params.translational_drag = Vec3::zeros();
    let mut plant = RigidBodyPlant::new(params).unwrap();
    assert!(plant.motor_lag());
    let command = Command {
        thrust: 1.5 * params.hover_thrust(),
        torque: Vec3::zeros(),
    };
    let (dt, steps) = (1e-3, 50);
    let end = run_constant(
        &mut plant,
        &State::default(),
        &command,
        &Disturbance::none(),
        dt,
        steps,
    );
    let t = dt as f64 * steps as f64;
    let tau = params.motor_time_constant as f64;
    let hover = params.hover_rotor_speed() as f64;
    let target = 1.5f64.sqrt() * hover;
    let delta = hover - target;
    let decay = (-t / tau).exp();
    let want = target + delta * decay;
    for w in plant.rotor_speeds() {
        assert!(
            (w as f64 - want).abs() <= 1e-7 * hover + 64.0 * EPS * hover,
            "rotor {w} vs {want}"
        );
    }
    // The thrust follows the *current* rotor speeds: ż = ∫ (4b/m) ω(s)² − g ds, with
    // ω(s) = c + Δ e^{−s/τ}. A plant using the commanded speeds would climb faster.
    let b4m = 4.0 * (params.thrust_coefficient / params.mass) as f64;
    let integral = target * target * t
        + 2.0 * target * delta * tau * (1.0 - decay)
        + delta * delta * tau / 2.0 * (1.0 - decay * decay);
    let vz = b4m * integral - params.gravity as f64 * t;
    let vz_commanded = 0.5 * params.gravity as f64 * t;
    assert!((vz - vz_commanded).abs() > 0.05 * vz_commanded);
    assert!(
        (end.velocity.z as f64 - vz).abs() <= 1e-7 + 64.0 * EPS,
        "vz {} vs {vz}",
        end.velocity.z
    );
    // Half-way there after τ ln 2 is the rule of a first-order lag; here 2.5 τ: 92 % of the step.
    assert!((1.0 - decay - 0.918).abs() < 1e-3);
    let _ = Real::EPSILON;
}

//! Each effect of `nnftsmc_core::uncertainty` does what its formula says, on both plants: the difference
//! between a plant with the effect and the same plant without it, over one short step from the same state,
//! is the effect's acceleration (drag at a known velocity, ground-effect thrust at the ground and high up, a
//! lost rotor's thrust and torque deficit, a payload's slower climb). Time-triggered effects switch at the
//! first step whose time is `≥` their `time`, and nothing changes before. Validation names the field.
#![allow(clippy::field_reassign_with_default)]

use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::uncertainty::{GroundEffect, Payload, RotorLoss, Uncertainty};
use nnftsmc_core::{Command, Disturbance, Frame, Plant, QuadrotorParams, Real, State, Vec3};

/// The step over which accelerations are read as `Δv / dt`.
const DT: Real = 1e-4;

/// Relative tolerance of a one-step acceleration: `O(dt)` from the state moving over the step, and the
/// velocity's round-off over `dt` in f32.
fn tolerance() -> Real {
    (1e5 * Real::EPSILON).max(2e-3)
}

fn params(frame: Frame) -> QuadrotorParams {
    let mut p = QuadrotorParams::default();
    p.frame = frame;
    p
}

fn hover(p: &QuadrotorParams) -> Command {
    Command {
        thrust: p.hover_thrust(),
        torque: Vec3::zeros(),
    }
}

/// Linear and angular accelerations of one step of `dt` from `initial` with `command`: `(Δv, Δη̇) / dt`.
fn accelerations(
    plant: &mut AnyPlant,
    initial: &State,
    command: &Command,
    dt: Real,
) -> (Vec3, Vec3) {
    plant.reset(initial);
    plant.step(command, &Disturbance::default(), dt);
    let s = plant.state();
    (
        (s.velocity - initial.velocity) / dt,
        (s.attitude_rate - initial.attitude_rate) / dt,
    )
}

/// What `uncertainty` adds to the accelerations of one step, on a `model` plant of `p`.
fn added(
    model: PlantModel,
    p: &QuadrotorParams,
    uncertainty: Uncertainty,
    initial: &State,
) -> (Vec3, Vec3) {
    let mut plain = AnyPlant::new(model, *p).unwrap();
    let mut uncertain = AnyPlant::new(model, *p)
        .unwrap()
        .with_uncertainty(uncertainty)
        .unwrap();
    let (a0, w0) = accelerations(&mut plain, initial, &hover(p), DT);
    let (a1, w1) = accelerations(&mut uncertain, initial, &hover(p), DT);
    (a1 - a0, w1 - w0)
}

fn assert_close(got: &Vec3, expected: &Vec3, what: &str) {
    let scale = expected.amax().max(1e-3);
    assert!(
        (got - expected).amax() <= tolerance() * scale,
        "{what}: got {got:?}, expected {expected:?}"
    );
}

#[test]
fn quadratic_drag_is_minus_c_abs_v_v_in_the_world_frame() {
    let p = QuadrotorParams::default();
    let c = Vec3::new(0.05, 0.1, 0.2);
    let v = Vec3::new(1.0, -2.0, 0.5);
    let initial = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        velocity: v,
        attitude: Vec3::new(0.1, -0.2, 0.7),
        ..State::default()
    };
    let u = Uncertainty {
        quadratic_drag: c,
        ..Uncertainty::default()
    };
    let expected = -c.component_mul(&v.abs()).component_mul(&v) / p.mass;
    for model in PlantModel::ALL {
        let (a, w) = added(model, &p, u, &initial);
        assert_close(&a, &expected, model.name());
        assert!(w.amax() < 1e-9, "{}: drag turned the vehicle", model.name());
    }
}

#[test]
fn parasitic_drag_is_rotorpys_body_frame_drag_rotated_to_the_world() {
    let p = QuadrotorParams::default();
    let c = Vec3::new(0.05, 0.1, 0.3);
    let v = Vec3::new(1.5, -0.5, 0.8);
    let attitude = Vec3::new(0.2, -0.3, 1.1);
    let initial = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        velocity: v,
        attitude,
        ..State::default()
    };
    let u = Uncertainty {
        parasitic_drag: c,
        ..Uncertainty::default()
    };
    // RotorPy: D = −‖v_b‖ c ∘ v_b with v_b = Rᵀ v; ZYX Euler angles, R = R_z(ψ) R_y(θ) R_x(φ).
    let r = nalgebra::Rotation3::from_euler_angles(attitude.x, attitude.y, attitude.z);
    let body = r.inverse() * v;
    let expected = r * (-c.component_mul(&body) * body.norm()) / p.mass;
    for model in PlantModel::ALL {
        let (a, _) = added(model, &p, u, &initial);
        assert_close(&a, &expected, model.name());
    }
}

#[test]
fn ground_effect_gains_thrust_at_the_ground_and_vanishes_high_up() {
    let p = QuadrotorParams::default();
    let (k, h) = (0.2, 0.1);
    let u = Uncertainty {
        ground_effect: GroundEffect { gain: k, height: h },
        ..Uncertainty::default()
    };
    let at = |z: Real| State {
        position: Vec3::new(0.0, 0.0, z),
        ..State::default()
    };
    for model in PlantModel::ALL {
        // hover thrust m g times (1 + k e^(−z/h)): k g e^(−z/h) upwards
        for (z, factor) in [(0.0, 1.0), (h, (-1.0 as Real).exp()), (-0.05, 1.0)] {
            let (a, _) = added(model, &p, u, &at(z));
            let expected = Vec3::new(0.0, 0.0, k * p.gravity * factor);
            assert_close(&a, &expected, &format!("{} at z = {z}", model.name()));
        }
        let (a, _) = added(model, &p, u, &at(5.0));
        assert!(
            a.amax() < 1e-9,
            "{}: ground effect 5 m up: {a:?}",
            model.name()
        );
    }
}

/// Flies a plain and an uncertain `model` plant side by side with the hover command; returns the step
/// index (and time) at which they first differ.
fn first_difference(model: PlantModel, p: &QuadrotorParams, u: Uncertainty) -> (usize, Real) {
    let mut plain = AnyPlant::new(model, *p).unwrap();
    let mut uncertain = AnyPlant::new(model, *p)
        .unwrap()
        .with_uncertainty(u)
        .unwrap();
    let initial = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        ..State::default()
    };
    plain.reset(&initial);
    uncertain.reset(&initial);
    let dt = 0.01;
    for k in 0..100 {
        let t = uncertain.time();
        plain.step(&hover(p), &Disturbance::default(), dt);
        uncertain.step(&hover(p), &Disturbance::default(), dt);
        if plain.state() != uncertain.state() {
            return (k, t);
        }
    }
    panic!("{}: the effect never switched on", model.name());
}

#[test]
fn time_triggered_effects_switch_at_the_first_step_at_or_after_their_time() {
    let p = QuadrotorParams::default();
    let time = 0.3;
    let loss = Uncertainty {
        rotor_loss: RotorLoss {
            time,
            rotor: 2,
            fraction: 0.3,
        },
        ..Uncertainty::default()
    };
    let payload = Uncertainty {
        payload: Payload {
            time,
            mass_fraction: 0.2,
        },
        ..Uncertainty::default()
    };
    for model in PlantModel::ALL {
        for u in [loss, payload] {
            let (k, t) = first_difference(model, &p, u);
            // identical (bit for bit) on every step starting before `time`, different on the first at or after
            assert!(t >= time, "{}: switched at {t}", model.name());
            assert!(
                t - 0.01 < time && k >= 29,
                "{}: switched late, at {t}",
                model.name()
            );
        }
    }
}

#[test]
fn a_lost_rotor_loses_its_share_of_thrust_and_yaw_torque() {
    let fraction = 0.4;
    let initial = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        ..State::default()
    };
    for frame in [Frame::Plus, Frame::X] {
        let p = params(frame);
        // rotor 1 (index 0): the plus frame's front rotor, spinning counter-clockwise (reaction torque
        // −d ω1² about z), the X frame's front-left, clockwise (+d ω1², RotorPy's and PX4's spins); at hover
        // each rotor carries T1 = m g / 4
        let t1 = p.hover_thrust() / 4.0;
        let lost = fraction * t1;
        let (lever, reaction) = match frame {
            Frame::Plus => (Vec3::new(p.arm_length, 0.0, 0.0), -1.0),
            Frame::X => (
                Vec3::new(1.0, 1.0, 0.0) * (p.arm_length / (2.0 as Real).sqrt()),
                1.0,
            ),
        };
        // losing a force `lost` at `lever` along +z and its reaction torque ±(d/b) lost about z
        let torque = -lever.cross(&Vec3::new(0.0, 0.0, lost))
            - Vec3::new(
                0.0,
                0.0,
                reaction * p.drag_coefficient / p.thrust_coefficient * lost,
            );
        let u = Uncertainty {
            rotor_loss: RotorLoss {
                time: 0.0,
                rotor: 0,
                fraction,
            },
            ..Uncertainty::default()
        };
        for model in PlantModel::ALL {
            let what = format!("{} {}", model.name(), frame.name());
            let (a, w) = added(model, &p, u, &initial);
            assert_close(&a, &Vec3::new(0.0, 0.0, -lost / p.mass), &what);
            assert_close(&w, &torque.component_div(&p.inertia), &what);
        }
    }
}

#[test]
fn a_payload_slows_the_hover_to_g_over_one_plus_f_minus_g() {
    let p = QuadrotorParams::default();
    let f = 0.25;
    let u = Uncertainty {
        payload: Payload {
            time: 0.0,
            mass_fraction: f,
        },
        ..Uncertainty::default()
    };
    let initial = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        ..State::default()
    };
    for model in PlantModel::ALL {
        let (a, w) = added(model, &p, u, &initial);
        let expected = Vec3::new(0.0, 0.0, p.gravity * (1.0 / (1.0 + f) - 1.0));
        assert_close(&a, &expected, model.name());
        assert_eq!(
            w,
            Vec3::zeros(),
            "{}: the inertia is unchanged",
            model.name()
        );
        // the plant still reports the parameters it started with
        let plant = AnyPlant::new(model, p)
            .unwrap()
            .with_uncertainty(u)
            .unwrap();
        assert_eq!(plant.params(), &p);
    }
}

#[test]
fn no_uncertainty_is_the_plain_plant_bit_for_bit() {
    let p = QuadrotorParams::default();
    let initial = State {
        position: Vec3::new(0.1, 0.2, 0.5),
        velocity: Vec3::new(0.5, -0.3, 0.2),
        attitude: Vec3::new(0.1, -0.05, 0.4),
        attitude_rate: Vec3::new(0.2, 0.1, -0.3),
    };
    let command = Command {
        thrust: 1.1 * p.hover_thrust(),
        torque: Vec3::new(1e-3, -2e-3, 5e-4),
    };
    for model in PlantModel::ALL {
        let mut plain = AnyPlant::new(model, p).unwrap();
        let mut none = plain
            .clone()
            .with_uncertainty(Uncertainty::default())
            .unwrap();
        plain.reset(&initial);
        none.reset(&initial);
        for _ in 0..200 {
            plain.step(&command, &Disturbance::default(), 1e-3);
            none.step(&command, &Disturbance::default(), 1e-3);
        }
        assert_eq!(plain, none, "{}", model.name());
    }
}

/// Makes one field of an uncertainty invalid.
type Breaks = fn(&mut Uncertainty);

#[test]
fn validation_names_the_field() {
    let cases: [(&str, Breaks); 12] = [
        ("uncertainty.quadratic_drag", |u| {
            u.quadratic_drag.y = Real::NAN
        }),
        ("uncertainty.quadratic_drag", |u| u.quadratic_drag.x = -0.1),
        ("uncertainty.parasitic_drag", |u| u.parasitic_drag.z = -1.0),
        ("uncertainty.ground_effect.gain", |u| {
            u.ground_effect.gain = -0.1
        }),
        ("uncertainty.ground_effect.height", |u| {
            u.ground_effect.height = -0.1
        }),
        ("uncertainty.ground_effect.height", |u| {
            u.ground_effect.height = 0.0
        }),
        ("uncertainty.rotor_loss.rotor", |u| u.rotor_loss.rotor = 4),
        ("uncertainty.rotor_loss.fraction", |u| {
            u.rotor_loss.fraction = -0.1
        }),
        ("uncertainty.rotor_loss.fraction", |u| {
            u.rotor_loss.fraction = 1.5
        }),
        ("uncertainty.rotor_loss.time", |u| {
            u.rotor_loss.time = Real::INFINITY
        }),
        ("uncertainty.payload.mass_fraction", |u| {
            u.payload.mass_fraction = -1.0
        }),
        ("uncertainty.payload.time", |u| u.payload.time = -1.0),
    ];
    for (name, breaks) in cases {
        let mut u = Uncertainty::default();
        breaks(&mut u);
        assert_eq!(u.validate().unwrap_err().parameter(), name);
        // the plants and the scenario refuse it the same way
        let plant = AnyPlant::new(PlantModel::RigidBody, QuadrotorParams::default()).unwrap();
        assert_eq!(plant.with_uncertainty(u).unwrap_err().parameter(), name);
        let mut s = nnftsmc_core::scenario::paper(1).unwrap();
        s.uncertainty = u;
        assert_eq!(s.validate().unwrap_err().parameter(), name);
    }
    let mut full = Uncertainty::default();
    full.rotor_loss.fraction = 1.0; // a rotor that gives nothing is valid
    full.payload.mass_fraction = -0.5; // so is a payload dropped
    full.validate().unwrap();
}

#[test]
fn every_path_flies_the_scenarios_uncertainty() {
    use nnftsmc_core::batch::Job;
    use nnftsmc_core::montecarlo::{self, Perturbation};
    use nnftsmc_core::registry::{AnyGains, ControllerKind};
    use nnftsmc_core::sim::SimConfig;

    let nominal = QuadrotorParams::default();
    let mut base = nnftsmc_core::scenario::paper(3).unwrap();
    base.duration = 2.0;
    let mut loaded = base;
    loaded.uncertainty.payload = Payload {
        time: 0.5,
        mass_fraction: 0.3,
    };
    let gains = AnyGains::default_for(ControllerKind::NnNftsmc);
    let config = SimConfig::default();
    for model in PlantModel::ALL {
        let job = |scenario| Job {
            nominal: &nominal,
            plant: model,
            gains: &gains,
            scenario,
            config: &config,
        };
        let (plain, heavy) = (
            job(&base).run(|_| {}).unwrap(),
            job(&loaded).run(|_| {}).unwrap(),
        );
        assert_ne!(plain.metrics, heavy.metrics, "{}: batch job", model.name());

        // a Monte Carlo draw keeps the base scenario's uncertainty and flies it; the draw stream is the same
        let perturbation = Perturbation::default();
        let (d0, d1) = (
            perturbation.draw(&base, 7).unwrap(),
            perturbation.draw(&loaded, 7).unwrap(),
        );
        assert_eq!(d1.scenario.uncertainty, loaded.uncertainty);
        assert_eq!(d1.scenario.mass_error, d0.scenario.mass_error);
        assert_eq!(d1.scenario.disturbance, d0.scenario.disturbance);
        let r0 = montecarlo::run_draw(&nominal, model, &gains, &d0, &config).unwrap();
        let r1 = montecarlo::run_draw(&nominal, model, &gains, &d1, &config).unwrap();
        assert_ne!(r0.metrics, r1.metrics, "{}: Monte Carlo draw", model.name());
    }
}

//! Construction errors name the offending field (never a panic), plant names round-trip, and `AnyPlant`
//! delegates to the plant it holds.
// `as f64` widens in the f32 build and is a no-op in the f64 build: the references are always f64.
#![allow(clippy::unnecessary_cast)]
#![allow(clippy::field_reassign_with_default)]

use nnftsmc_core::mixer::Mixer;
use nnftsmc_core::plant::{AnyPlant, EulerPlant, PlantModel, RigidBodyPlant};
use nnftsmc_core::{Command, Disturbance, Error, Plant, QuadrotorParams, Real, State, Vec3};

fn broken(field: &str) -> QuadrotorParams {
    let mut p = QuadrotorParams::default();
    match field {
        "mass" => p.mass = -1.0,
        "inertia" => p.inertia.z = 0.0,
        "arm_length" => p.arm_length = Real::NAN,
        "rotor_inertia" => p.rotor_inertia = -1e-6,
        "thrust_coefficient" => p.thrust_coefficient = 0.0,
        "drag_coefficient" => p.drag_coefficient = Real::INFINITY,
        "angular_drag_quadratic" => p.angular_drag_quadratic.y = -1.0,
        "translational_drag" => p.translational_drag.x = Real::NAN,
        "gravity" => p.gravity = 0.0,
        "motor_time_constant" => p.motor_time_constant = -0.02,
        "rotor_speed_max" => p.rotor_speed_max = 0.0,
        "rotor_speed_min" => p.rotor_speed_min = p.rotor_speed_max,
        _ => unreachable!(),
    }
    p
}

const FIELDS: [&str; 12] = [
    "mass",
    "inertia",
    "arm_length",
    "rotor_inertia",
    "thrust_coefficient",
    "drag_coefficient",
    "angular_drag_quadratic",
    "translational_drag",
    "gravity",
    "motor_time_constant",
    "rotor_speed_max",
    "rotor_speed_min",
];

#[test]
fn invalid_parameters_give_the_typed_error_naming_the_field() {
    for field in FIELDS {
        let p = broken(field);
        assert_eq!(EulerPlant::new(p).unwrap_err().parameter(), field);
        assert_eq!(RigidBodyPlant::new(p).unwrap_err().parameter(), field);
        assert_eq!(Mixer::new(&p).unwrap_err().parameter(), field);
        for model in PlantModel::ALL {
            assert_eq!(AnyPlant::new(model, p).unwrap_err().parameter(), field);
        }
    }
    assert_eq!(
        EulerPlant::new(broken("mass")).unwrap_err(),
        Error::NotPositive {
            name: "mass",
            value: -1.0
        }
    );
}

#[test]
fn plant_names_round_trip_and_unknown_names_are_typed_errors() {
    for model in PlantModel::ALL {
        assert_eq!(PlantModel::from_name(model.name()), Ok(model));
    }
    assert_eq!(PlantModel::from_name("paper"), Ok(PlantModel::Paper));
    assert_eq!(
        PlantModel::from_name("rigid-body"),
        Ok(PlantModel::RigidBody)
    );
    for bad in ["", "Paper", "rigid_body", "rigidbody", " paper"] {
        assert_eq!(
            PlantModel::from_name(bad),
            Err(Error::Unknown { name: "plant" }),
            "{bad:?}"
        );
    }
    assert_eq!(PlantModel::default(), PlantModel::Paper);
}

#[test]
fn any_plant_delegates_to_the_plant_it_holds() {
    let params = QuadrotorParams::default()
        .with_uncertainty(0.1, Vec3::zeros())
        .unwrap();
    let initial = State {
        attitude: Vec3::new(0.05, -0.02, 0.3),
        attitude_rate: Vec3::new(0.1, 0.0, -0.1),
        ..State::default()
    };
    let command = Command {
        thrust: 1.1 * params.hover_thrust(),
        torque: Vec3::new(1e-4, 0.0, -1e-4),
    };
    let mut direct_paper = EulerPlant::new(params).unwrap();
    let mut direct_rigid = RigidBodyPlant::new(params).unwrap();
    let mut any = [
        AnyPlant::new(PlantModel::Paper, params).unwrap(),
        AnyPlant::new(PlantModel::RigidBody, params).unwrap(),
    ];
    assert_eq!(any[0].model(), PlantModel::Paper);
    assert_eq!(any[1].model(), PlantModel::RigidBody);
    direct_paper.reset(&initial);
    direct_rigid.reset(&initial);
    for p in any.iter_mut() {
        p.reset(&initial);
        assert_eq!(p.params(), &params);
    }
    for _ in 0..100 {
        let a = direct_paper.step(&command, &Disturbance::none(), 1e-3);
        let b = direct_rigid.step(&command, &Disturbance::none(), 1e-3);
        assert_eq!(any[0].step(&command, &Disturbance::none(), 1e-3), a);
        assert_eq!(any[1].step(&command, &Disturbance::none(), 1e-3), b);
    }
    assert_eq!(any[0].state(), direct_paper.state());
    assert_eq!(any[1].state(), direct_rigid.state());
    assert_eq!(any[0].time(), direct_paper.time());
    assert!(any[1].time() > 0.099);
    // The two models really are different plants.
    assert_ne!(any[0].state(), any[1].state());
}

//! The mixer's unit tests: the rotor geometry of both frames, the inverse and the allocation with priorities,
//! the thrust shift's bounds, the authority, and the properties that tie them together.

use super::*;
use proptest::prelude::*;

/// Relative tolerance for a handful of operations in either scalar type.
const REL: Real = 64.0 * Real::EPSILON;

fn mixer() -> (QuadrotorParams, Mixer) {
    let p = QuadrotorParams::default();
    (p, Mixer::new(&p).unwrap())
}

#[test]
fn forward_matches_rotor_geometry() {
    // Sum thrusts, moments r_i × F_i and reaction torques from the table in the module docs, independently
    // of the closed-form mixer.
    let (p, m) = mixer();
    let l = p.arm_length;
    let speeds = [300.0, 250.0, 280.0, 310.0];
    let positions = [
        Vec3::new(l, 0.0, 0.0),
        Vec3::new(0.0, -l, 0.0),
        Vec3::new(-l, 0.0, 0.0),
        Vec3::new(0.0, l, 0.0),
    ];
    let spin = [1.0, -1.0, 1.0, -1.0];
    let mut thrust = 0.0;
    let mut torque = Vec3::zeros();
    for i in 0..4 {
        let f = p.thrust_coefficient * speeds[i] * speeds[i];
        thrust += f;
        torque += positions[i].cross(&Vec3::new(0.0, 0.0, f));
        torque.z -= spin[i] * p.drag_coefficient * speeds[i] * speeds[i];
    }
    let c = m.forward(&speeds);
    assert!((c.thrust - thrust).abs() <= REL * thrust);
    assert!((c.torque - torque).norm() <= REL * torque.norm());
    assert_eq!(
        Mixer::residual_speed(&speeds),
        300.0 - 250.0 + 280.0 - 310.0
    );
}

#[test]
fn hover_allocates_equal_speeds() {
    let (p, m) = mixer();
    let a = m.inverse(&Command {
        thrust: p.hover_thrust(),
        torque: Vec3::zeros(),
    });
    assert!(!a.saturated);
    for w in a.speeds {
        assert!((w - p.hover_rotor_speed()).abs() <= REL * w);
    }
}

#[test]
fn saturation_is_flagged() {
    let (p, m) = mixer();
    // Four times the hover thrust needs 2 ω_hover > ω_max = √3 ω_hover.
    let a = m.inverse(&Command {
        thrust: 4.0 * p.hover_thrust(),
        torque: Vec3::zeros(),
    });
    assert!(a.saturated);
    assert_eq!(a.speeds, [p.rotor_speed_max; 4]);
    // A yaw torque larger than the hover thrust can balance: rotors 1 and 3 would need negative squares.
    let c = Command {
        thrust: p.hover_thrust(),
        torque: Vec3::new(
            0.0,
            0.0,
            2.0 * p.hover_thrust() * p.drag_coefficient / p.thrust_coefficient,
        ),
    };
    let sq = m.unclipped_speed_squares(&c);
    assert!(sq[0] < 0.0 && sq[2] < 0.0);
    let a = m.inverse(&c);
    assert!(a.saturated);
    assert_eq!((a.speeds[0], a.speeds[2]), (0.0, 0.0));
    assert_eq!(m.unlimited_speeds(&c)[0], 0.0);
    // Zero thrust is exactly at the lower limit ω_min = 0: nothing is clipped.
    assert!(!m.inverse(&Command::default()).saturated);
    // A lower limit above zero clips an idle command.
    let mut q = p;
    q.rotor_speed_min = 50.0;
    let a = Mixer::new(&q).unwrap().inverse(&Command::default());
    assert!(a.saturated);
    assert_eq!(a.speeds, [50.0; 4]);
}

fn x_mixer() -> (QuadrotorParams, Mixer) {
    let mut p = QuadrotorParams::default();
    p.frame = Frame::X;
    (p, Mixer::new(&p).unwrap())
}

#[test]
fn x_frame_forward_matches_rotor_geometry() {
    let (p, m) = x_mixer();
    let a = p.arm_length * math::FRAC_1_SQRT_2;
    let speeds = [300.0, 250.0, 280.0, 310.0];
    let positions = [
        Vec3::new(a, a, 0.0),
        Vec3::new(a, -a, 0.0),
        Vec3::new(-a, -a, 0.0),
        Vec3::new(-a, a, 0.0),
    ];
    // counter-clockwise +1: rotors 2 and 4 on the X frame
    let spin = [-1.0, 1.0, -1.0, 1.0];
    let mut torque = Vec3::zeros();
    for i in 0..4 {
        let f = p.thrust_coefficient * speeds[i] * speeds[i];
        torque += positions[i].cross(&Vec3::new(0.0, 0.0, f));
        torque.z -= spin[i] * p.drag_coefficient * speeds[i] * speeds[i];
    }
    let c = m.forward(&speeds);
    assert!((c.torque - torque).norm() <= REL * torque.norm());
    let back = m.unclipped_speed_squares(&c);
    for (s2, w) in back.iter().zip(speeds) {
        assert!((s2 - w * w).abs() <= 16.0 * REL * w * w);
    }
}

#[test]
fn allocation_inside_limits_is_the_inverse() {
    for (_, m) in [mixer(), x_mixer()] {
        let c = Command {
            thrust: 5.0,
            torque: Vec3::new(0.05, -0.03, 1e-3),
        };
        let a = m.allocate(&c);
        let plain = m.inverse(&c);
        assert!(!a.saturated && !plain.saturated);
        for (x, y) in a.speeds.iter().zip(plain.speeds) {
            assert!((x - y).abs() <= 1e3 * REL * y);
        }
        assert!((a.realised.torque - c.torque).amax() <= 1e3 * REL);
    }
}

#[test]
fn the_thrust_shift_is_bounded_by_the_range_and_by_the_weight() {
    // the default vehicle (T/W 3): a tenth of the range, as before the weight's bound
    let (p, m) = mixer();
    assert_eq!(
        m.thrust_shift,
        THRUST_SHIFT
            * (p.rotor_speed_max * p.rotor_speed_max - p.rotor_speed_min * p.rotor_speed_min)
    );
    // a vehicle with ten times its weight in thrust: the shift is at most 0.3 m g, and a roll demand beyond
    // the hover thrust's room lifts the collective by exactly that
    let mut strong = p;
    strong.rotor_speed_max = math::sqrt(10.0) * p.hover_rotor_speed();
    let m = Mixer::new(&strong).unwrap();
    let weight_share = THRUST_SHIFT_WEIGHT * strong.hover_thrust();
    let c = Command {
        thrust: 0.2 * strong.hover_thrust(),
        torque: Vec3::new(0.5, 0.0, 0.0),
    };
    let a = m.allocate(&c);
    assert!(a.saturated);
    assert!(
        (a.realised.thrust - c.thrust - weight_share).abs()
            <= 1e4 * Real::EPSILON * strong.hover_thrust(),
        "{a:?}"
    );
}

#[test]
fn allocation_keeps_roll_and_pitch_before_thrust_and_yaw() {
    let (p, m) = mixer();
    let authority = m.authority(p.hover_thrust()).unwrap();
    // A roll torque the hover thrust cannot carry: the plain inverse clips rotor 2 and so changes the
    // torque; the allocation realises it exactly by raising the collective thrust (within its bound).
    let roll = 1.2 * authority.torque.x;
    let c = Command {
        thrust: p.hover_thrust(),
        torque: Vec3::new(roll, 0.0, 0.0),
    };
    let plain = m.inverse(&c);
    assert!(plain.saturated && (plain.realised.torque.x - roll).abs() > 0.05 * roll);
    let a = m.allocate(&c);
    assert!(a.saturated, "the thrust had to move");
    assert!((a.realised.torque.x - roll).abs() <= 1e-6 * roll, "{a:?}");
    assert!(a.realised.thrust > p.hover_thrust());
    // More roll than the bounded thrust shift can make room for: scaled to what the hover thrust plus the
    // shift allows, sign kept, rotors within limits, the thrust moved by exactly the bound.
    let huge = Command {
        thrust: p.hover_thrust(),
        torque: Vec3::new(-10.0, 0.0, 0.5),
    };
    let a = m.allocate(&huge);
    let shift = shift_bound(&p);
    let most = authority.torque.x + 2.0 * p.arm_length * p.thrust_coefficient * shift;
    assert!((a.realised.torque.x + most).abs() <= 1e-6 * most, "{a:?}");
    let thrust_shift = 4.0 * p.thrust_coefficient * shift;
    assert!((a.realised.thrust - p.hover_thrust() - thrust_shift).abs() <= 1e-6 * thrust_shift);
    let yaw_scale = p.drag_coefficient * p.rotor_speed_max * p.rotor_speed_max;
    let yaw = a.realised.torque.z;
    assert!(
        yaw >= -64.0 * REL * yaw_scale && yaw <= 0.5,
        "yaw only into the room left: {yaw}"
    );
    for w in a.speeds {
        assert!((0.0..=p.rotor_speed_max).contains(&w));
    }
    // Yaw beyond the room at hover is clamped, thrust and roll/pitch untouched.
    let c = Command {
        thrust: p.hover_thrust(),
        torque: Vec3::new(0.0, 0.0, 10.0 * authority.torque.z),
    };
    let a = m.allocate(&c);
    assert!(a.saturated);
    assert!((a.realised.thrust - p.hover_thrust()).abs() <= 64.0 * REL * p.hover_thrust());
    assert!((a.realised.torque.z - authority.torque.z).abs() <= 1e-6 * authority.torque.z);
    // Non-finite commands stay visible.
    let bad = m.allocate(&Command {
        thrust: Real::NAN,
        torque: Vec3::zeros(),
    });
    assert!(bad.saturated && bad.speeds[0].is_nan());
}

proptest! {
    #[test]
    fn realise_is_what_allocate_realises(
        thrust in 0.0..20.0 as Real,
        torque in proptest::array::uniform3(-1.5..1.5 as Real),
        x_frame in proptest::bool::ANY,
    ) {
        let (p, m) = if x_frame { x_mixer() } else { mixer() };
        let c = Command { thrust, torque: Vec3::new(torque[0], torque[1], torque[2] * 0.05) };
        let a = m.allocate(&c);
        let (r, saturated) = m.realise(&c);
        prop_assert_eq!(saturated, a.saturated);
        let scale = p.thrust_coefficient * p.rotor_speed_max * p.rotor_speed_max;
        prop_assert!((r.thrust - a.realised.thrust).abs() <= 64.0 * REL * scale);
        prop_assert!((r.torque - a.realised.torque).amax() <= 64.0 * REL * scale);
    }
}

#[test]
fn authority_follows_the_parameters_and_refuses_vehicles_that_cannot_hover() {
    let (p, m) = mixer();
    let a = m.authority(p.hover_thrust()).unwrap();
    let w2 = p.hover_rotor_speed() * p.hover_rotor_speed();
    // Set A: ω_max² = 3 ω_h², ω_min = 0: every rotor moves by Δ = ω_h².
    assert!(
        (a.torque.x - 2.0 * p.arm_length * p.thrust_coefficient * w2).abs()
            <= 16.0 * REL * a.torque.x
    );
    assert!((a.torque.z - 4.0 * p.drag_coefficient * w2).abs() <= 16.0 * REL * a.torque.z);
    assert!((a.thrust_max - 3.0 * p.hover_thrust()).abs() <= 16.0 * REL * a.thrust_max);
    let (_, x) = x_mixer();
    let ax = x.authority(p.hover_thrust()).unwrap();
    assert!((ax.torque.x - math::sqrt(2.0) * a.torque.x).abs() <= 16.0 * REL * ax.torque.x);
    let mut weak = p;
    weak.rotor_speed_max = 0.9 * p.hover_rotor_speed();
    assert_eq!(
        Authority::new(&weak).unwrap_err().parameter(),
        "rotor_speed_max"
    );
    let mut idle = p;
    idle.rotor_speed_min = 1.1 * p.hover_rotor_speed();
    idle.rotor_speed_max = 2.0 * p.hover_rotor_speed();
    assert_eq!(
        Authority::new(&idle).unwrap_err().parameter(),
        "rotor_speed_min"
    );
}

#[test]
fn invalid_parameters_are_named() {
    let mut p = QuadrotorParams::default();
    p.arm_length = -0.1;
    assert_eq!(Mixer::new(&p).unwrap_err().parameter(), "arm_length");
}

proptest! {
    #[test]
    fn inverse_of_forward_is_identity_inside_limits(
        fraction in proptest::array::uniform4(0.0..0.999 as Real)
    ) {
        let (p, m) = mixer();
        let w = fraction.map(|f| f * p.rotor_speed_max);
        let a = m.inverse(&m.forward(&w));
        prop_assert!(!a.saturated);
        // Squares lose relative precision when a small speed sits beside large ones: compare squares on
        // the scale of the largest.
        let scale = p.rotor_speed_max * p.rotor_speed_max;
        for (got, want) in a.speeds.iter().zip(w) {
            prop_assert!((got * got - want * want).abs() <= 16.0 * REL * scale, "{} vs {}", got, want);
        }
    }

    #[test]
    fn forward_of_inverse_is_identity_when_unsaturated(
        thrust in 0.5..12.0 as Real,
        torque in proptest::array::uniform3(-0.05..0.05 as Real),
        yaw in -2e-3..2e-3 as Real,
    ) {
        let (p, m) = mixer();
        let c = Command { thrust, torque: Vec3::new(torque[0], torque[1], yaw) };
        let a = m.inverse(&c);
        prop_assume!(!a.saturated);
        let back = m.forward(&a.speeds);
        prop_assert!((back.thrust - thrust).abs() <= 16.0 * REL * thrust);
        // Torques are differences of squares of size U/(4b): their round-off is on the scale l U, d U / b.
        let scale = thrust * (p.arm_length + p.drag_coefficient / p.thrust_coefficient);
        prop_assert!((back.torque - c.torque).abs().max() <= 16.0 * REL * scale);
    }
}

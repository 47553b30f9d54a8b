//! The cascade's unit tests: the geometry of eq. 7–10, the limits, what the loops see, the motor lead, the
//! reference lead and the gains' checks and keys.

use super::*;
use crate::controller::LoopDiagnostics;
use crate::gains::{self, Tunable};

/// A law that asks for a fixed input acceleration and records what it was given.
struct Fixed {
    output: Vec3,
    last: LoopInput,
    steps: usize,
    /// The last [`LoopLaw::set_saturated`], and what it was when the law last stepped.
    saturated: bool,
    saturated_at_step: bool,
}

impl Fixed {
    fn new(output: Vec3) -> Self {
        Self {
            output,
            last: LoopInput::default(),
            steps: 0,
            saturated: false,
            saturated_at_step: false,
        }
    }
}

impl LoopLaw for Fixed {
    fn step(&mut self, input: &LoopInput, _dt: Real) -> LoopDiagnostics {
        self.last = *input;
        self.steps += 1;
        self.saturated_at_step = self.saturated;
        LoopDiagnostics {
            output: self.output,
            ..LoopDiagnostics::default()
        }
    }
    fn reset(&mut self) {
        self.steps = 0;
    }
    fn set_saturated(&mut self, saturated: bool) {
        self.saturated = saturated;
    }
}

fn tol() -> Real {
    if cfg!(feature = "f32") {
        1e-4
    } else {
        1e-10
    }
}

fn cascade(v: Vec3, tau_acc: Vec3) -> Cascade<Fixed, Fixed> {
    Cascade::from_laws(
        "test",
        &QuadrotorParams::default(),
        &CascadeGains::default(),
        Fixed::new(v),
        Fixed::new(tau_acc),
    )
    .unwrap()
}

/// A cascade with `gains` on the default vehicle whose laws ask for nothing.
fn idle(gains: &CascadeGains) -> Result<Cascade<Fixed, Fixed>> {
    Cascade::from_laws(
        "test",
        &QuadrotorParams::default(),
        gains,
        Fixed::new(Vec3::zeros()),
        Fixed::new(Vec3::zeros()),
    )
}

#[test]
fn thrust_and_angles_realise_the_virtual_control() {
    let v = Vec3::new(0.8, -1.1, 0.4);
    let mut c = cascade(v, Vec3::new(1.0, 2.0, 3.0));
    let p = QuadrotorParams::default();
    let reference = Reference::hold(Vec3::zeros(), 0.7);
    let out = c.update(0.0, &State::default(), &reference);
    let att = out.diagnostics.attitude_command;
    // eq. 7 at the commanded attitude gives v back: eq. 10 (corrected) inverts it exactly
    let realised = c.model.virtual_control(&att, out.command.thrust);
    assert!((realised - v).amax() < tol(), "{realised:?} vs {v:?}");
    assert!((out.diagnostics.virtual_control - v).amax() < tol());
    assert!((att.z - 0.7).abs() < tol());
    // attitude loop: τ = J0 ∘ (G u)
    let tau = p.inertia.component_mul(&Vec3::new(1.0, 2.0, 3.0));
    assert!((out.command.torque - tau).amax() < tol());
}

#[test]
fn tilt_and_lift_are_limited() {
    let g = QuadrotorParams::default().gravity;
    let mut c = cascade(Vec3::new(30.0, 0.0, -2.0 * g), Vec3::zeros());
    let out = c.update(0.0, &State::default(), &Reference::default());
    let v = out.diagnostics.virtual_control;
    let lift = v.z + g;
    assert!((lift - 0.2 * g).abs() < tol());
    let tilt = math::atan(math::sqrt(v.x * v.x + v.y * v.y) / lift);
    assert!((tilt - c.cascade_gains().max_tilt).abs() < tol());
    assert!((out.diagnostics.attitude_command.y - c.cascade_gains().max_tilt).abs() < tol());
}

#[test]
fn loops_see_errors_models_and_elapsed_time() {
    let mut c = cascade(Vec3::zeros(), Vec3::zeros());
    let state = State {
        position: Vec3::new(1.0, 2.0, 3.0),
        velocity: Vec3::new(0.5, 0.0, -0.5),
        attitude: Vec3::new(0.0, 0.0, 3.0),
        attitude_rate: Vec3::new(1.0, -2.0, 0.5),
    };
    let reference = Reference {
        position: Vec3::new(1.0, 1.0, 1.0),
        yaw: -3.0,
        ..Reference::default()
    };
    c.update(0.0, &state, &reference);
    let pos = c.position_law().last;
    assert_eq!(pos.error, Vec3::new(0.0, 1.0, 2.0));
    assert_eq!(pos.applied_input, Vec3::zeros());
    let p = QuadrotorParams::default();
    assert!((pos.model_acceleration.x + p.translational_drag.x * 0.5 / p.mass).abs() < tol());
    // yaw error 3 − (−3) = 6 rad wraps to 6 − 2π
    let att = c.attitude_law().last;
    assert!((att.error.z - (6.0 - 2.0 * math::PI)).abs() < tol());
    // attitude drift: (Iy − Iz) θ̇ψ̇ / Ix − Kfa φ̇|φ̇| / Ix on roll
    let roll =
        ((p.inertia.y - p.inertia.z) * (-2.0) * 0.5 - p.angular_drag_quadratic.x) / p.inertia.x;
    assert!((att.model_acceleration.x - roll).abs() < tol() * 1e3);
    // the second call sees the thrust sent by the first, realised at the measured attitude
    c.update(0.01, &state, &reference);
    assert!(c.position_law().last.applied_input.z.abs() < tol() * 1e3);
    assert_eq!(c.position_law().steps, 2);
    c.reset();
    assert_eq!(c.position_law().steps, 0);
}

#[test]
fn the_motor_lead_speeds_up_the_modelled_rotors_and_the_observers_see_the_lag() {
    let p = QuadrotorParams::default();
    let gains = CascadeGains {
        motor_lag: true,
        motor_lead: 2.0,
        ..CascadeGains::default()
    };
    let tau_acc = Vec3::new(10.0, 0.0, 0.0);
    let mut c = Cascade::from_laws(
        "test",
        &p,
        &gains,
        Fixed::new(Vec3::zeros()),
        Fixed::new(tau_acc),
    )
    .unwrap();
    let s = State::default();
    let r = Reference::default();
    // the first command is taken as delivered already: sent as it is
    let first = c.update(0.0, &s, &r);
    let want = p.inertia.x * 10.0;
    assert!((first.command.torque.x - want).abs() < tol());
    // the law now wants twice as much: the lead sends x + g (d − x) from the modelled state x = want
    c.attitude.output = Vec3::new(20.0, 0.0, 0.0);
    let dt = 0.005;
    let second = c.update(dt, &s, &r);
    assert!((second.command.torque.x - (want + 2.0 * (2.0 * want - want))).abs() < tol());
    // the observer was told the first command through the lag (held, so the mean is the command itself)
    assert!((c.attitude_law().last.applied_input.x - 10.0).abs() < tol() * 1e3);
    let third = c.update(2.0 * dt, &s, &r);
    // after one step of the lag from `want` toward the lead command, the observer sees less than sent
    let seen = c.attitude_law().last.applied_input.x * p.inertia.x;
    assert!(seen > want && seen < second.command.torque.x, "{seen}");
    assert!(third.command.torque.x < second.command.torque.x);
    let mut g = gains;
    g.motor_lead = 0.5;
    assert_eq!(g.validate().unwrap_err().parameter(), "motor_lead");
    g.motor_lead = 1.0;
    g.set("attitude_reference_lead", &[1.5]).unwrap();
    assert_eq!(
        g.validate().unwrap_err().parameter(),
        "attitude_reference_lead"
    );
}

#[test]
fn the_reference_lead_takes_the_filter_lag_out_of_a_ramp() {
    // a slowly tilting command: v_y ramps, so φ_d ramps; the attitude loop's error is −(its reference)
    let lag_behind = |lead: Real| {
        let gains = CascadeGains {
            attitude_reference_lead: lead,
            ..CascadeGains::default()
        };
        let mut c = idle(&gains).unwrap();
        let dt = 1e-3;
        let mut last = (0.0, 0.0);
        for k in 0..2000 {
            c.position.output = Vec3::new(0.0, -0.5 * k as Real * dt, 0.0);
            let out = c.update(k as Real * dt, &State::default(), &Reference::default());
            last = (
                out.diagnostics.attitude_command.x,
                -c.attitude_law().last.error.x,
            );
        }
        last.0 - last.1
    };
    let (plain, half, full) = (lag_behind(0.0), lag_behind(0.5), lag_behind(1.0));
    assert!(plain > 1e-4, "the filter lags the ramp: {plain}");
    assert!(
        (half - 0.5 * plain).abs() < 0.05 * plain,
        "{half} vs {plain}"
    );
    // the linearised lag, on the discrete tanh filter: at least 90 % of it is gone
    assert!(full.abs() < 0.1 * plain, "{full} vs {plain}");
}

#[test]
fn bad_cascade_gains_are_named() {
    let mk = |g: CascadeGains| idle(&g).map(|_| ()).unwrap_err().parameter();
    let d = CascadeGains::default();
    assert_eq!(mk(CascadeGains { max_tilt: 2.0, ..d }), "max_tilt");
    assert_eq!(mk(CascadeGains { min_lift: 0.0, ..d }), "min_lift");
    let mut f = d;
    f.attitude_filter.b1 = -1.0;
    assert_eq!(mk(f), "attitude_filter.b1");
    for bad in [-1.0, Real::NAN, Real::INFINITY] {
        let g = CascadeGains {
            feedforward_filter: bad,
            ..d
        };
        assert_eq!(mk(g), "feedforward_filter");
    }
    let mut g = d;
    g.set("attitude_filter.r", &[80.0]).unwrap();
    let mut out = [0.0; 3];
    assert_eq!(g.get("attitude_filter.r", &mut out), Some(1));
    assert_eq!(out[0], 80.0);
    assert_eq!(g.set("attitude_filter.q", &[1.0]), Err(gains::unknown()));
    for k in g.keys() {
        assert!(g.get(k, &mut out).is_some(), "{k}");
    }
}

#[test]
fn the_plants_saturation_reaches_both_laws_before_their_next_step_limits_on_or_off() {
    for actuator_limits in [false, true] {
        let gains = CascadeGains {
            actuator_limits,
            ..CascadeGains::default()
        };
        let mut c = idle(&gains).unwrap();
        let (s, r) = (State::default(), Reference::default());
        let seen = |c: &Cascade<Fixed, Fixed>| {
            let (p, a) = (c.position_law(), c.attitude_law());
            assert_eq!(p.saturated_at_step, a.saturated_at_step);
            p.saturated_at_step
        };
        c.update(0.0, &s, &r);
        assert!(!seen(&c) && !c.limited());
        // the report is kept until the next update, which tells both laws before they step; the last one wins
        c.set_saturated(true);
        assert!(!c.position_law().saturated);
        c.update(0.01, &s, &r);
        assert!(seen(&c), "limits {actuator_limits}");
        c.set_saturated(false);
        c.set_saturated(true);
        c.set_saturated(false);
        c.update(0.02, &s, &r);
        assert!(!seen(&c));
        // a reset forgets the report, whatever the laws' own reset does
        c.set_saturated(true);
        c.reset();
        c.update(0.0, &s, &r);
        assert!(!seen(&c));
    }
}

#[test]
fn the_trajectorys_tilt_share_reaches_the_attitude_loop_without_lag() {
    // The position law asks exactly for the reference's acceleration, turning as on a fast circle: the
    // commanded tilt is then all the trajectory's share, and with `feedforward_filter` the attitude loop's
    // reference is that tilt itself at every step; one differentiator for both lags it.
    let largest_lag = |feedforward_filter: Real| {
        let gains = CascadeGains {
            attitude_filter: TanhGains {
                r: 15.0,
                ..CascadeGains::default().attitude_filter
            },
            attitude_reference_lead: 0.5,
            feedforward_filter,
            ..CascadeGains::default()
        };
        let mut c = idle(&gains).unwrap();
        let dt = 1e-2;
        let mut worst: Real = 0.0;
        for k in 0..400 {
            let t = k as Real * dt;
            let (s, co) = math::sin_cos(3.8 * t);
            let reference = Reference {
                acceleration: Vec3::new(-5.0 * co, -5.0 * s, 0.0),
                ..Reference::default()
            };
            c.position.output = reference.acceleration;
            let out = c.update(t, &State::default(), &reference);
            let desired = -c.attitude_law().last.error;
            let commanded = out.diagnostics.attitude_command;
            worst = worst
                .max((desired.x - commanded.x).abs())
                .max((desired.y - commanded.y).abs());
        }
        worst
    };
    let (apart, together) = (largest_lag(30.0), largest_lag(0.0));
    assert!(apart < tol(), "{apart}");
    assert!(
        together > 1e-2,
        "one differentiator lags the turning tilt: {together}"
    );
}

//! Agile flight at and beyond the vehicle's authority (issue 18, item 3) on the rigid-body plant with the
//! flight gains: a heading that turns faster than the yaw torque allows keeps the position ("yaw last"), and a
//! demand beyond the authority leaves an error bounded by the lag that recovers without wind-up.

use nnftsmc_core::cascade::CascadeGains;
use nnftsmc_core::mixer::Authority;
use nnftsmc_core::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use nnftsmc_core::noise::SensorNoise;
use nnftsmc_core::plant::RigidBodyPlant;
use nnftsmc_core::trajectory::{Segment, Signal, Trajectory};
use nnftsmc_core::{
    math, Controller, FlightRule, Frame, Plant, QuadrotorParams, Real, Reference, State, Vec3,
};

const RATE: Real = 100.0;

/// The X-frame default vehicle (the frame RotorPy's and PX4's quadrotors have).
fn vehicle() -> QuadrotorParams {
    QuadrotorParams {
        frame: Frame::X,
        ..QuadrotorParams::default()
    }
}

fn flight_gains(p: &QuadrotorParams) -> NnNftsmcGains {
    NnNftsmcGains::for_vehicle_sensing(p, RATE, &SensorNoise::none()).unwrap()
}

/// What a flight recorded: position error norms and heading errors per step, η̂ and the observers' estimates.
struct Flight {
    error: Vec<Real>,
    yaw_error: Vec<Real>,
    eta: Vec<Real>,
    observer: Vec<Real>,
    limited: usize,
}

/// Flies `reference` from `start` for `duration` s on the rigid body (motor lag on, priority allocation).
fn fly(
    p: &QuadrotorParams,
    gains: &NnNftsmcGains,
    start: State,
    reference: impl Fn(Real) -> Reference,
    duration: Real,
) -> Flight {
    let dt = 1.0 / RATE;
    let mut c = NnNftsmc::new(p, gains).unwrap();
    let mut plant = RigidBodyPlant::new(*p)
        .unwrap()
        .with_motor_lag(true)
        .with_priority_allocation(true);
    plant.reset(&start);
    let mut f = Flight {
        error: vec![],
        yaw_error: vec![],
        eta: vec![],
        observer: vec![],
        limited: 0,
    };
    let steps = (duration * RATE) as usize;
    for k in 0..steps {
        let t = k as Real * dt;
        let r = reference(t);
        let s = plant.state();
        let out = c.update(t, &s, &r);
        let d = out.diagnostics;
        assert!(out.command.thrust.is_finite() && out.command.torque.iter().all(|v| v.is_finite()));
        f.error.push((s.position - r.position).norm());
        f.yaw_error
            .push(math::wrap_angle(s.attitude.z - r.yaw).abs());
        f.eta
            .push(d.position.eta_hat.amax().max(d.attitude.eta_hat.amax()));
        f.observer.push(d.position.observer_estimate.norm());
        if c.limited() {
            f.limited += 1;
        }
        let info = plant.step(&out.command, &Default::default(), dt);
        c.set_saturated(info.saturated);
    }
    f
}

/// Prints a measured figure when `NNFTSMC_PRINT` is set (the bounds' margins, for the docs).
fn show(what: &str, value: Real) {
    if std::env::var_os("NNFTSMC_PRINT").is_some() {
        println!("{what}: {value:.5}");
    }
}

fn rms(v: &[Real]) -> Real {
    math::sqrt(v.iter().map(|e| e * e).sum::<Real>() / v.len() as Real)
}

fn max(v: &[Real]) -> Real {
    v.iter().cloned().fold(0.0, Real::max)
}

/// A 1 m circle at `omega` [rad/s] at 1 m altitude with the heading `yaw`.
fn circle(omega: Real, yaw: Signal) -> Trajectory {
    Trajectory {
        x: Signal::new(&[Segment::sinusoid(0.0, 0.0, 1.0, omega, math::PI / 2.0)]).unwrap(),
        y: Signal::new(&[Segment::sinusoid(0.0, 0.0, 1.0, omega, 0.0)]).unwrap(),
        z: Signal::constant(1.0),
        yaw,
    }
}

fn on_circle(t: &Trajectory) -> State {
    let r = t.reference(0.0);
    State {
        position: r.position,
        velocity: r.velocity,
        attitude: Vec3::new(0.0, 0.0, r.yaw),
        ..State::default()
    }
}

/// A heading oscillation whose angular acceleration is five times what the yaw torque gives at hover, on a
/// circle that needs a 20° tilt: the heading lags by tens of degrees, the position holds. The bound: the
/// same circle with a constant heading is flown to `e0`; the heading demand may add the tilt loop's own lag
/// (at most 3 `e0` + 1 cm here) but must not throw the thrust vector off (the Euler-heading variant, tilt
/// computed in the reference heading, is flown too and must do much worse, so the bound discriminates).
#[test]
fn a_heading_beyond_the_yaw_authority_lags_while_the_position_holds() {
    let p = vehicle();
    let gains = flight_gains(&p);
    let authority = Authority::new(&p).unwrap();
    let yaw_alpha = authority.torque.z / p.inertia.z;
    // ψ_d = A sin(Ω t), A Ω² = 5 α_ψ with Ω = 2π rad/s
    let big_omega = 2.0 * math::PI;
    let amplitude = (5.0 * yaw_alpha / (big_omega * big_omega)).min(1.2);
    assert!(
        amplitude * big_omega * big_omega > 2.0 * yaw_alpha,
        "the demand exceeds the authority"
    );
    // 20° tilt: a = g tan 20° on a 1 m circle
    let omega = math::sqrt(p.gravity * math::tan(20.0 * math::PI / 180.0));
    let calm = circle(omega, Signal::constant(0.0));
    let turning = circle(
        omega,
        Signal::new(&[Segment::sinusoid(0.0, 0.0, amplitude, big_omega, 0.0)]).unwrap(),
    );
    let duration = 8.0;
    let after = (2.0 * RATE) as usize;
    let base = fly(
        &p,
        &gains,
        on_circle(&calm),
        |t| calm.reference(t),
        duration,
    );
    let e0 = rms(&base.error[after..]);
    let f = fly(
        &p,
        &gains,
        on_circle(&turning),
        |t| turning.reference(t),
        duration,
    );
    let e = rms(&f.error[after..]);
    let lag = max(&f.yaw_error[after..]);
    assert!(
        lag > 0.1,
        "the heading must lag behind a demand beyond the authority: {lag}"
    );
    assert!(
        e < 3.0 * e0 + 0.01,
        "position lost while the heading lags: {e} (calm {e0})"
    );
    // the same law with the tilt in the reference heading: the lagging heading turns the thrust vector
    let mut euler = gains;
    euler.cascade = CascadeGains {
        measured_heading: false,
        ..gains.cascade
    };
    let g = fly(
        &p,
        &euler,
        on_circle(&turning),
        |t| turning.reference(t),
        duration,
    );
    let e_euler = rms(&g.error[after..]);
    show("calm circle RMS [m]", e0);
    show("turning heading RMS [m]", e);
    show("largest heading lag [rad]", lag);
    show("reference-heading variant RMS [m]", e_euler);
    assert!(
        e_euler > 3.0 * e,
        "reference heading {e_euler} vs measured {e}"
    );
}

/// A raw set-point far away: the demand is cut to the authority for seconds (tilt and thrust limits); the
/// error shrinks no slower than the vehicle's largest acceleration allows, and once within reach it settles
/// with a small overshoot — no integral-like state (η̂, the observers, the network) wound up while cut. The
/// bounds: η̂ never leaves its projection bound; the overshoot past the target at most 5 % of the distance
/// (a wound-up integral of a 6 m error over seconds would throw the vehicle metres past it); settled within
/// 1 cm 4 s after the first arrival; the observer's estimate back within 10 % of the weight's acceleration.
#[test]
fn a_demand_beyond_the_authority_recovers_without_wind_up() {
    let p = vehicle();
    let gains = flight_gains(&p);
    let start = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        ..State::default()
    };
    let distance = 6.0;
    let target = Reference::hold(Vec3::new(distance, 0.0, 1.0), 0.0);
    let duration = 14.0;
    let f = fly(&p, &gains, start, |_| target, duration);
    assert!(
        f.limited > (0.5 * RATE) as usize,
        "the demand must be cut for a while: {} steps",
        f.limited
    );
    let eta_bound = gains.position.eta.bound.max(gains.attitude.eta.bound);
    assert!(max(&f.eta) <= eta_bound * (1.0 + 1e-9));
    // first arrival within 10 cm; the largest excursion past the target after it
    let arrival = f
        .error
        .iter()
        .position(|e| *e < 0.1)
        .expect("the vehicle reaches the target");
    let overshoot = max(&f.error[arrival..]);
    show("steps cut", f.limited as Real);
    show("overshoot [m]", overshoot);
    show(
        "settled error [m]",
        max(&f.error[arrival + (4.0 * RATE) as usize..]),
    );
    show(
        "final observer estimate [m/s2]",
        f.observer[f.observer.len() - 1],
    );
    assert!(
        overshoot < 0.05 * distance,
        "overshoot {overshoot} m after a {distance} m cut demand"
    );
    let settled = arrival + (4.0 * RATE) as usize;
    assert!(settled < f.error.len());
    assert!(
        max(&f.error[settled..]) < 0.01,
        "{}",
        max(&f.error[settled..])
    );
    assert!(
        f.observer[f.observer.len() - 1] < 0.1 * p.gravity,
        "observer estimate {}",
        f.observer[f.observer.len() - 1]
    );
}

/// A circle whose centripetal acceleration is beyond what the thrust can hold at the reference tilt limit
/// (1.3 times that), flown for 4 s, then the same circle at a reachable speed: during the excess the error is
/// bounded by what the missing acceleration drifts the vehicle (the deficit over the loop's response), after
/// it the error returns within 1.5 times the reachable circle's own error plus 5 mm within 3 s.
#[test]
fn a_circle_beyond_the_authority_stays_bounded_and_recovers() {
    let p = vehicle();
    let gains = flight_gains(&p);
    let reachable = 0.5 * p.gravity * math::tan(gains.cascade.reference_tilt);
    let excess = 1.3 * p.gravity * math::tan(gains.cascade.reference_tilt);
    // one radius, two speeds, joined where the phase is continuous: the reference's position is continuous,
    // its velocity jumps (a raw change of speed)
    let (w_fast, w_slow) = (math::sqrt(excess), math::sqrt(reachable));
    let switch = 4.0;
    let phase = w_fast * switch;
    let seg = |start: Real, w: Real, ph: Real| Segment::sinusoid(start, 0.0, 1.0, w, ph);
    let traj = Trajectory {
        x: Signal::new(&[
            seg(0.0, w_fast, math::PI / 2.0),
            seg(switch, w_slow, phase - w_slow * switch + math::PI / 2.0),
        ])
        .unwrap(),
        y: Signal::new(&[
            seg(0.0, w_fast, 0.0),
            seg(switch, w_slow, phase - w_slow * switch),
        ])
        .unwrap(),
        z: Signal::constant(1.0),
        yaw: Signal::constant(0.0),
    };
    let slow = circle(w_slow, Signal::constant(0.0));
    let duration = 14.0;
    let f = fly(
        &p,
        &gains,
        on_circle(&traj),
        |t| traj.reference(t),
        duration,
    );
    let reference = fly(
        &p,
        &gains,
        on_circle(&slow),
        |t| slow.reference(t),
        duration,
    );
    let during = max(&f.error[..(switch * RATE) as usize]);
    assert!(
        during.is_finite() && during < 2.0,
        "bounded while beyond reach: {during} m"
    );
    assert!(
        f.error[(switch * RATE) as usize - 1] > 0.05,
        "the demand was beyond reach"
    );
    let back = ((switch + 3.0) * RATE) as usize;
    let e = rms(&f.error[back..]);
    let e_ref = rms(&reference.error[back..]);
    show("largest error while beyond reach [m]", during);
    show(
        "error at the switch [m]",
        f.error[(switch * RATE) as usize - 1],
    );
    show("recovered RMS [m]", e);
    show("reachable circle RMS [m]", e_ref);
    assert!(e < 1.5 * e_ref + 0.005, "recovered {e} vs {e_ref}");
}

/// The trajectory's share of the commanded tilt is differentiated apart from the feedback's
/// (`CascadeGains::feedforward_filter`): the rule's gains for a noisy estimate keep the commanded-angle
/// differentiator slow, and on a circle at 1 g its lag (the thrust vector turning late) is most of the error.
/// The rule's feedforward differentiator is the rate's fastest; switched off, the same gains track the circle
/// at least twice as badly.
#[test]
fn the_trajectory_s_own_tilt_is_differentiated_apart_from_the_noisy_feedback() {
    let p = vehicle();
    let gains = NnNftsmcGains::for_vehicle(&p, RATE).unwrap(); // the default sensing: a slow differentiator
    assert_eq!(gains.cascade.feedforward_filter, (0.3 * RATE).min(30.0));
    assert!(gains.cascade.attitude_filter.r < 0.75 * gains.cascade.feedforward_filter);
    let traj = circle(math::sqrt(p.gravity), Signal::constant(0.0)); // a 1 m circle at 1 g
    let split = fly(&p, &gains, on_circle(&traj), |t| traj.reference(t), 8.0);
    let mut whole = gains;
    whole.cascade.feedforward_filter = 0.0;
    let unsplit = fly(&p, &whole, on_circle(&traj), |t| traj.reference(t), 8.0);
    let after = (2.0 * RATE) as usize;
    let (e_split, e_whole) = (rms(&split.error[after..]), rms(&unsplit.error[after..]));
    show("1 g circle RMS, split [m]", e_split);
    show("1 g circle RMS, one differentiator [m]", e_whole);
    assert!(
        e_split.is_finite() && 2.0 * e_split < e_whole,
        "split {e_split} vs {e_whole}"
    );
}

/// A raw 1 m step within the authority, the adapter's default design (for `ekf-mocap`) flown with a perfect
/// state: once the error is flown out the last millimetre must close at the loop's bandwidth, not crawl. With
/// the position surface's `γ2 = 5/4` every term of `ṡ` carries `|ė|^(1/4)`, which at millimetres per second
/// left a slow mode (τ ≈ 1 s: on RotorPy's Hummingbird 0.47 mm at 3 s, 0.11 mm at 5 s); the flight rule's
/// `γ2 = 1.1` (`nnftsmc_core::flight`, *the exponents*) closes it. Both are flown, so the bound discriminates:
/// the error after 3 s at most a tenth of what the `5/4` surface (same bandwidth) leaves.
#[test]
fn a_large_steps_last_millimetre_closes_at_the_loops_bandwidth() {
    let p = vehicle();
    let gains = NnNftsmcGains::for_vehicle(&p, RATE).unwrap();
    let target = Vec3::new(2.0, 2.0, 2.0) / 3.0 + Vec3::new(0.0, 0.0, 1.0);
    let start = State {
        position: Vec3::new(0.0, 0.0, 1.0),
        ..State::default()
    };
    let hold = |_t: Real| Reference {
        position: target,
        ..Reference::default()
    };
    let duration = 6.0;
    let from = (3.0 * RATE) as usize;
    let f = fly(&p, &gains, start, hold, duration);
    let tail = rms(&f.error[from..]);
    // the same design with the surface of before: γ2 = 5/4, K1 = ω²/γ2 for the same bandwidth ω = 1/β
    let mut before = gains;
    let omega = 1.0 / before.position.surface.beta.x;
    before.position.surface.gamma2 = 1.25;
    before.position.k1 = Vec3::repeat(omega * omega / 1.25);
    let g = fly(&p, &before, start, hold, duration);
    let tail_before = rms(&g.error[from..]);
    show("step tail RMS after 3 s [m]", tail);
    show("step tail RMS after 3 s, gamma2 = 5/4 [m]", tail_before);
    assert!(
        max(&f.error[from..]) < 1e-3,
        "the step has not arrived by 3 s: {}",
        max(&f.error[from..])
    );
    assert!(
        tail < 0.1 * tail_before,
        "the step's tail crawls: {tail} m after 3 s ({tail_before} m with γ2 = 5/4)"
    );
}

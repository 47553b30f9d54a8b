//! Scenarios: what to fly, against what, from where — and the seed's three simulations (SPEC §3).
//!
//! The paper's order for its six coordinates is `[φ, θ, ψ, x, y, z]`; here the position and attitude halves
//! are separate fields, so no order has to be remembered.
//!
//! A scenario's layout as plain data — the keys of its tables and the shape of each value — is defined once,
//! here: [`Scenario::layout`] (and a segment's in [`Segment::layout`]; see [`crate::layout`]). The binding's
//! codec (the dict layout) and the Python package's dataclasses and TOML reader walk it; adding a field is its
//! line there.
// The seed's rounded constants (3.14, 8.94, 8.944) are its data, not approximations of π to fix.
#![allow(clippy::approx_constant)]

use crate::error::{self, Result};
use crate::layout::{Field, Slot};
use crate::math::PI;
use crate::params::QuadrotorParams;
use crate::plant::{AnyPlant, PlantModel};
use crate::state::{Disturbance, DisturbanceKind, State};
use crate::trajectory::{Segment, Signal, Trajectory};
use crate::uncertainty::Uncertainty;
use crate::{Real, Vec3};

/// A disturbance as time signals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DisturbanceProfile {
    /// Forces/torques or accelerations.
    pub kind: DisturbanceKind,
    /// On `(x, y, z)`.
    pub linear: [Signal; 3],
    /// On `(φ, θ, ψ)`.
    pub angular: [Signal; 3],
}

impl DisturbanceProfile {
    /// The disturbance at `t`.
    pub fn at(&self, t: Real) -> Disturbance {
        let f = |s: &[Signal; 3]| Vec3::new(s[0].value(t), s[1].value(t), s[2].value(t));
        Disturbance {
            kind: self.kind,
            linear: f(&self.linear),
            angular: f(&self.angular),
        }
    }
}

/// One simulation case. `Default` is a blank to fill from a [`Scenario::layout`]: zero duration (which does not
/// validate), at rest at the origin, a zero reference, no disturbance, error or uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Scenario {
    /// Simulated time \[s\].
    pub duration: Real,
    /// Relative mass error `Δm / m0` of the true plant.
    pub mass_error: Real,
    /// Relative inertia error `ΔJ / J0` per axis.
    pub inertia_error: Vec3,
    /// Initial state of the plant.
    pub initial: State,
    /// Reference trajectory.
    pub trajectory: Trajectory,
    /// External disturbance.
    pub disturbance: DisturbanceProfile,
    /// Uncertainty inside the plant's dynamics: drag, ground effect, rotor loss, payload
    /// ([`crate::uncertainty`]; default none).
    pub uncertainty: Uncertainty,
    /// The reference is a sequence of set-points: the simulation smooths it with the tanh tracking
    /// differentiator before the controller sees it (the same for every controller); metrics are taken
    /// against the raw set-points.
    pub setpoint: bool,
    /// Length of the final window over which steady-state errors are measured \[s\].
    pub steady_state_window: Real,
}

impl Scenario {
    /// Checks the scenario once.
    ///
    /// # Errors
    /// [`crate::Error`] naming `duration`, `steady_state_window`, `mass_error`, `inertia_error` (non-finite or
    /// `≤ −1`, which would make the true mass or inertia non-positive), a field of the initial state or of
    /// the uncertainty (`uncertainty.rotor_loss.rotor`, …, see [`Uncertainty::validate`]).
    pub fn validate(&self) -> Result<()> {
        error::positive("duration", self.duration)?;
        error::non_negative("steady_state_window", self.steady_state_window)?;
        // the same rules as `QuadrotorParams::with_uncertainty`, checked on any valid parameter set
        QuadrotorParams::default().with_uncertainty(self.mass_error, self.inertia_error)?;
        self.initial.validate()?;
        self.uncertainty.validate()
    }

    /// The true plant's parameters: `nominal` with this scenario's mass and inertia errors.
    ///
    /// # Errors
    /// See [`QuadrotorParams::with_uncertainty`].
    pub fn plant_params(&self, nominal: &QuadrotorParams) -> Result<QuadrotorParams> {
        nominal.with_uncertainty(self.mass_error, self.inertia_error)
    }

    /// The true plant this scenario flies: a `model` plant with [`Scenario::plant_params`] and the scenario's
    /// [`Uncertainty`] inside its dynamics. Every run of a scenario (a simulation, a batch job, a Monte Carlo
    /// draw) builds its plant here.
    ///
    /// # Errors
    /// See [`Scenario::plant_params`] and [`Uncertainty::validate`].
    pub fn plant(&self, model: PlantModel, nominal: &QuadrotorParams) -> Result<AnyPlant> {
        AnyPlant::new(model, self.plant_params(nominal)?)?.with_uncertainty(self.uncertainty)
    }
}

/// The number of values in a [`Scenario::layout`].
pub const LAYOUT_LEN: usize = 25;

impl Scenario {
    /// The scenario's layout, in its order: top-level values first, then the tables `initial` (the
    /// [`State`]), `reference` (the [`Trajectory`]), `disturbance` and `uncertainty`, each value with its key
    /// path, whether it may be left out and where it lives in `self`.
    pub fn layout(&mut self) -> [Field<'_>; LAYOUT_LEN] {
        let Scenario {
            duration,
            mass_error,
            inertia_error,
            initial,
            trajectory,
            disturbance,
            uncertainty,
            setpoint,
            steady_state_window,
        } = self;
        let [position, velocity, attitude, attitude_rate] = initial.vectors_mut();
        let (ground, loss, payload) = (
            &mut uncertainty.ground_effect,
            &mut uncertainty.rotor_loss,
            &mut uncertainty.payload,
        );
        let required = |path, slot| Field {
            path,
            optional: false,
            slot,
        };
        let optional = |path, slot| Field {
            path,
            optional: true,
            slot,
        };
        [
            required(&["duration"], Slot::Number(duration)),
            required(&["mass_error"], Slot::Number(mass_error)),
            required(&["inertia_error"], Slot::Broadcast(inertia_error)),
            required(&["setpoint"], Slot::Flag(setpoint)),
            required(&["steady_state_window"], Slot::Number(steady_state_window)),
            required(&["initial", State::KEYS[0]], Slot::Vector(position)),
            required(&["initial", State::KEYS[1]], Slot::Vector(velocity)),
            required(&["initial", State::KEYS[2]], Slot::Vector(attitude)),
            required(&["initial", State::KEYS[3]], Slot::Vector(attitude_rate)),
            required(&["reference", "x"], Slot::Signal(&mut trajectory.x)),
            required(&["reference", "y"], Slot::Signal(&mut trajectory.y)),
            required(&["reference", "z"], Slot::Signal(&mut trajectory.z)),
            required(&["reference", "yaw"], Slot::Signal(&mut trajectory.yaw)),
            required(
                &["disturbance", Disturbance::KEYS[0]],
                Slot::Kind(&mut disturbance.kind),
            ),
            required(
                &["disturbance", Disturbance::KEYS[1]],
                Slot::Signals(&mut disturbance.linear),
            ),
            required(
                &["disturbance", Disturbance::KEYS[2]],
                Slot::Signals(&mut disturbance.angular),
            ),
            optional(
                &["uncertainty", "quadratic_drag"],
                Slot::Broadcast(&mut uncertainty.quadratic_drag),
            ),
            optional(
                &["uncertainty", "parasitic_drag"],
                Slot::Broadcast(&mut uncertainty.parasitic_drag),
            ),
            optional(
                &["uncertainty", "ground_effect", "gain"],
                Slot::Number(&mut ground.gain),
            ),
            optional(
                &["uncertainty", "ground_effect", "height"],
                Slot::Number(&mut ground.height),
            ),
            optional(
                &["uncertainty", "rotor_loss", "time"],
                Slot::Number(&mut loss.time),
            ),
            optional(
                &["uncertainty", "rotor_loss", "rotor"],
                Slot::Rotor(&mut loss.rotor),
            ),
            optional(
                &["uncertainty", "rotor_loss", "fraction"],
                Slot::Number(&mut loss.fraction),
            ),
            optional(
                &["uncertainty", "payload", "time"],
                Slot::Number(&mut payload.time),
            ),
            optional(
                &["uncertainty", "payload", "mass_fraction"],
                Slot::Number(&mut payload.mass_fraction),
            ),
        ]
    }
}

/// The seed's simulation `n` (1, 2 or 3) as SPEC §3 restores it; `None` for any other `n`.
pub fn paper(n: u8) -> Option<Scenario> {
    match n {
        1 => Some(sim1()),
        2 => Some(sim2(1.0)),
        3 => Some(sim3()),
        _ => None,
    }
}

fn steps(points: &[(Real, Real)]) -> Signal {
    let mut segs = [Segment::default(); crate::trajectory::MAX_SEGMENTS];
    for (s, &(start, c)) in segs.iter_mut().zip(points) {
        *s = Segment::constant(start, c);
    }
    Signal::new(&segs[..points.len()]).expect("built-in set-points are valid")
}

fn sines(amplitude: Real, w: [Real; 3], phase: [Real; 3]) -> [Signal; 3] {
    [0, 1, 2].map(|i| {
        Signal::new(&[Segment::sinusoid(0.0, 0.0, amplitude, w[i], phase[i])]).expect("valid")
    })
}

/// Sim 1 — take-off, hover, landing (seed Table 2): forces 0.1 N and torques 0.1 N m on every axis,
/// `ΔJ = +5 %`, `Δm = +5 %`, from rest at the origin, 70 s.
fn sim1() -> Scenario {
    let c = |v: Real| Signal::constant(v);
    Scenario {
        duration: 70.0,
        mass_error: 0.05,
        inertia_error: Vec3::repeat(0.05),
        initial: State::default(),
        trajectory: Trajectory {
            x: steps(&[(0.0, 0.6), (10.0, 0.3), (30.0, 0.6)]),
            y: steps(&[(0.0, 0.6), (20.0, 0.3), (40.0, 0.6)]),
            z: steps(&[(0.0, 0.6), (50.0, 0.0)]),
            yaw: steps(&[(0.0, 0.5), (50.0, 0.0)]),
        },
        disturbance: DisturbanceProfile {
            kind: DisturbanceKind::Force,
            linear: [c(0.1), c(0.1), c(0.1)],
            angular: [c(0.1), c(0.1), c(0.1)],
        },
        setpoint: true,
        steady_state_window: 10.0,
        uncertainty: Uncertainty::default(),
    }
}

/// The acceleration disturbance of sims 2 and 3: `0.5 [sin 0.7t, sin 0.5t, cos 0.7t]` on `(φ, θ, ψ)` and
/// `0.5 [sin 0.7t, sin 0.4t, sin 0.7t]` on `(x, y, z)`.
fn sim23_disturbance() -> DisturbanceProfile {
    DisturbanceProfile {
        kind: DisturbanceKind::Acceleration,
        angular: sines(0.5, [0.7, 0.5, 0.7], [0.0, 0.0, PI / 2.0]),
        linear: sines(0.5, [0.7, 0.4, 0.7], [0.0, 0.0, 0.0]),
    }
}

/// `φ = θ = 0`, `ψ = 0.5 rad`, `x = y = z = 0.5 m` (the seed's `x0 = [0, 0, 0.5, 0.5, 0.5, 0.5]`).
fn sim23_initial() -> State {
    State {
        position: Vec3::repeat(0.5),
        attitude: Vec3::new(0.0, 0.0, 0.5),
        ..State::default()
    }
}

/// Sim 2 — hover then circle, `ΔJ = Δm = −15 %`, 120 s. `first_altitude` is `z_d` on `[0, 42)`: the seed
/// prints 1 m, the source it cites 0.5 m.
pub fn sim2(first_altitude: Real) -> Scenario {
    let w = PI / 6.0;
    let circle = |phase: Real| {
        Signal::new(&[
            Segment::constant(0.0, 0.0),
            Segment::sinusoid(55.0, 0.0, 0.3, w, phase),
        ])
        .expect("valid")
    };
    Scenario {
        duration: 120.0,
        mass_error: -0.15,
        inertia_error: Vec3::repeat(-0.15),
        initial: sim23_initial(),
        trajectory: Trajectory {
            x: circle(PI / 2.0),
            y: circle(0.0),
            z: steps(&[(0.0, first_altitude), (42.0, 0.7), (87.0, 0.8)]),
            yaw: Signal::constant(0.0),
        },
        disturbance: sim23_disturbance(),
        setpoint: false,
        steady_state_window: 20.0,
        uncertainty: Uncertainty::default(),
    }
}

/// Sim 3 — spiral climb, ramps and exponential descent, `ΔJ = Δm = +15 %`, 80 s (SPEC §3 restores the lost
/// first row of `z_d`).
fn sim3() -> Scenario {
    let four_pi = 4.0 * PI;
    let x = Signal::new(&[
        Segment::sinusoid(0.0, 0.0, 0.5, 0.5, PI / 2.0),
        Segment::constant(four_pi, 0.5),
        Segment::polynomial(20.0, [-4.5, 0.25, 0.0]),
        Segment::constant(30.0, 3.0),
    ])
    .expect("valid");
    let y = Signal::new(&[
        Segment::sinusoid(0.0, 0.0, 0.5, 0.5, 0.0),
        Segment::polynomial(four_pi, [-3.14, 0.25, 0.0]),
        Segment::constant(20.0, 5.0 - PI),
        Segment::polynomial(30.0, [8.94, -0.2358, 0.0]),
        Segment::constant(40.0, -0.5),
    ])
    .expect("valid");
    let z = Signal::new(&[
        Segment::polynomial(0.0, [1.0, 0.125, 0.0]),
        Segment::constant(four_pi, PI / 2.0 + 1.0),
        Segment::exponential(40.0, 1.0, -0.2, 8.944),
    ])
    .expect("valid");
    Scenario {
        duration: 80.0,
        mass_error: 0.15,
        inertia_error: Vec3::repeat(0.15),
        initial: sim23_initial(),
        trajectory: Trajectory {
            x,
            y,
            z,
            yaw: Signal::constant(0.0),
        },
        disturbance: sim23_disturbance(),
        setpoint: false,
        steady_state_window: 20.0,
        uncertainty: Uncertainty::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_scenarios_exist_and_validate() {
        for n in 1..=3 {
            paper(n).unwrap().validate().unwrap();
        }
        assert!(paper(0).is_none() && paper(4).is_none());
        let mut s = paper(3).unwrap();
        s.mass_error = -1.0;
        assert_eq!(s.validate().unwrap_err().parameter(), "mass_error");
    }

    #[test]
    fn sim3_reference_is_continuous_at_its_joints() {
        let s = paper(3).unwrap();
        let joints = [4.0 * PI, 20.0, 30.0, 40.0];
        for &tj in &joints {
            let a = s.trajectory.reference(tj - 1e-6).position;
            let b = s.trajectory.reference(tj).position;
            // the seed's rounded constants (3.14, 8.94, 0.2358, 8.944) leave jumps below 1e-2 m
            assert!((a - b).amax() < 1e-2, "jump at {tj}: {a:?} -> {b:?}");
        }
        let r = s.trajectory.reference(50.0);
        assert!((r.position.z - crate::math::exp(-0.2 * 50.0 + 8.944)).abs() < 1e-9);
        assert!((r.position.x - 3.0).abs() < 1e-12 && (r.position.y + 0.5).abs() < 1e-12);
    }

    #[test]
    fn sim2_disturbance_follows_the_seed() {
        let s = paper(2).unwrap();
        let t: Real = 3.0;
        let d = s.disturbance.at(t);
        assert_eq!(d.kind, DisturbanceKind::Acceleration);
        assert!((d.angular.z - 0.5 * crate::math::cos(0.7 * t)).abs() < 1e-6);
        assert!((d.linear.y - 0.5 * crate::math::sin(0.4 * t)).abs() < 1e-6);
        assert_eq!(sim2(0.5).trajectory.z.value(1.0), 0.5);
    }
}

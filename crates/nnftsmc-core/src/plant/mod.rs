//! Plant models behind one trait, so controllers and the simulation loop do not care which plant they fly.
//!
//! - [`euler::EulerPlant`] — the seed's Euler-angle model (SPEC §1.1), "paper".
//! - [`rigid_body::RigidBodyPlant`] — full 6-DOF model with quaternion attitude, rotor lag and saturation
//!   (SPEC §1.2), "rigid-body".
//!
//! Both hold the command over the step (zero-order hold) and integrate with classical RK4 ([`crate::rk4`]).

pub mod euler;
pub mod rigid_body;

use crate::params::QuadrotorParams;
use crate::state::{Command, Disturbance, State};
use crate::Real;

// pub use euler::EulerPlant; (issue 2)
// pub use rigid_body::RigidBodyPlant; (issue 2)

/// What one plant step reports besides the new state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// True when the command could not be realised within the rotor limits during this step.
    pub saturated: bool,
}

/// A simulated quadrotor.
pub trait Plant {
    /// The true parameters the plant flies with (nominal × uncertainty).
    fn params(&self) -> &QuadrotorParams;
    /// Simulated time [s].
    fn time(&self) -> Real;
    /// The measured state (Euler angles and Euler-angle rates, whatever the plant's internal representation).
    fn state(&self) -> State;
    /// Puts the plant at `initial` with time 0 (rotors, where modelled, at hover speed).
    fn reset(&mut self, initial: &State);
    /// Advances by `dt` [s] with `command` and `disturbance` held over the step.
    ///
    /// `dt` must be positive and finite (checked in debug builds; the simulation loop validates it once).
    fn step(&mut self, command: &Command, disturbance: &Disturbance, dt: Real) -> StepInfo;
}

//! The one trait every control law implements — NN-NFTSMC and every baseline — so a comparison is data, not code.

use crate::state::{Command, Reference, State};
use crate::{Real, Vec3};

/// Each term of one loop (position or attitude), per channel, in the order of the loop's axes
/// (`x, y, z` or `φ, θ, ψ`). Laws that have no such term leave it zero.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopDiagnostics {
    /// Tracking error `e = x − x_d`.
    pub error: Vec3,
    /// Sliding variable `s` (eq. 15) or the law's own surface.
    pub s: Vec3,
    /// Equivalent-control part of the commanded acceleration.
    pub equivalent: Vec3,
    /// Switching / reaching part of the commanded acceleration (`−K1 s − η̂ sign(s)`).
    pub switching: Vec3,
    /// Neural-network estimate `D̂ = Ŵᵀh` (eq. 33).
    pub nn_estimate: Vec3,
    /// Disturbance-observer estimate `d̂` (eq. 28).
    pub observer_estimate: Vec3,
    /// Adaptive switching gain `η̂` (eq. 36) or the fixed gain.
    pub eta_hat: Vec3,
    /// The loop's total commanded acceleration (virtual control for position, angular acceleration for attitude).
    pub output: Vec3,
}

/// Everything a controller reports besides the command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    /// Position loop.
    pub position: LoopDiagnostics,
    /// Attitude loop.
    pub attitude: LoopDiagnostics,
    /// Commanded attitude `(φ_d, θ_d, ψ_d)` \[rad\] (eq. 10).
    pub attitude_command: Vec3,
    /// Virtual control `v = (vx, vy, vz)` [m/s²] (eq. 7).
    pub virtual_control: Vec3,
}

/// A command and the terms that produced it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControlOutput {
    /// What goes to the plant (or the mixer).
    pub command: Command,
    /// Each term, for logs and plots.
    pub diagnostics: Diagnostics,
}

/// A quadrotor trajectory-tracking law.
///
/// `update` is infallible: the controller was validated when it was built. It integrates its internal
/// states (observers, adaptive laws, filters) over the time elapsed since the previous call, so `t` must
/// increase; the first call after construction or [`Controller::reset`] integrates nothing.
pub trait Controller {
    /// A short stable name (`"nn-nftsmc"`, `"pid"`, …).
    fn name(&self) -> &'static str;
    /// One control step at time `t` \[s\] from the measured `state` and the `reference`.
    fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput;
    /// Forgets every internal state (adapted weights, observer states, integrators).
    fn reset(&mut self);
    /// Told after each plant step whether the actuators saturated; laws with adaptation may freeze it.
    fn set_saturated(&mut self, _saturated: bool) {}
}

//! The interface every loop law of the cascade implements (seed eq. 8 per loop): what a law sees at one
//! instant and what it returns.

use crate::controller::LoopDiagnostics;
use crate::{Real, Vec3};

/// What a loop law sees at one instant, per channel (in the loop's axis order).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopInput {
    /// Tracking error `e = x − x_d`.
    pub error: Vec3,
    /// Error rate `ė = ẋ − ẋ_d`.
    pub error_rate: Vec3,
    /// Measured rate `ẋ`.
    pub rate: Vec3,
    /// Reference acceleration `ẍ_d`.
    pub reference_acceleration: Vec3,
    /// The nominal model's drift `F` (eq. 9).
    pub model_acceleration: Vec3,
    /// The input acceleration `G u` realised over the step just ended (zero on the first call).
    pub applied_input: Vec3,
}

/// A three-channel law for one loop of the cascade (position or attitude), in the form `ẍ = F + G u + …`.
///
/// `step` returns the loop's [`LoopDiagnostics`], whose `output` is the input acceleration `G u` the law asks
/// for (so the commanded total acceleration is `F + G u`); the cascade turns it into thrust and attitude or
/// into torque. Laws that have no such term leave a diagnostic field zero.
pub trait LoopLaw {
    /// One step; `dt` \[s\] is the time since the previous step (0 on the first call).
    fn step(&mut self, input: &LoopInput, dt: Real) -> LoopDiagnostics;
    /// Forgets every internal state.
    fn reset(&mut self);
    /// Told whether the actuators saturated on the last plant step (by the cascade, on every update before
    /// [`LoopLaw::step`]).
    fn set_saturated(&mut self, _saturated: bool) {}
}

//! The rotors' response as a controller models it (SPEC §2.7): what the vehicle delivered over the step just
//! ended, from the command it was sent, through a first-order lag `τ_m` (the nominal motor time constant).
//! Thrust and torque follow the squared rotor speeds; they are taken as first order with the same `τ_m`
//! (recorded: the plant lags the speeds themselves).
//!
//! ```text
//! ẋ = (c − x) / τ_m                       c = the command sent, x = what the rotors give
//! x(dt) = c − (c − x0) e^(−dt/τ_m)         exact over a step with the command held
//! x̄     = c − (c − x0) (τ_m/dt)(1 − e^(−dt/τ_m))   its mean over the step: what was delivered
//! ```
//!
//! The cascade tells its observers [`MotorLag::delivered`] (`CascadeGains::motor_lag`); INDI builds its
//! torque and thrust increments on it. Without a time constant the command is taken as realised at once.

use crate::state::Command;
use crate::{math, Real};

/// A model of the rotors' lagged response to the commands a controller sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLag {
    /// `τ_m` [s]; `None`: realised at once.
    time_constant: Option<Real>,
    /// The command sent on the last call.
    sent: Command,
    /// The rotors' modelled response to `sent`.
    lagged: Command,
    /// `(dt, e^(−dt/τ), (τ/dt)(1 − e^(−dt/τ)))` for the last `dt` (a fixed loop rate computes them once).
    weights: (Real, Real, Real),
}

impl MotorLag {
    /// Rotors with the time constant `time_constant` \[s\] (`None`: no lag). The caller validated it (> 0).
    pub fn new(time_constant: Option<Real>) -> Self {
        Self {
            time_constant,
            sent: Command::default(),
            lagged: Command::default(),
            weights: (0.0, 1.0, 1.0),
        }
    }

    /// Whether the lag is modelled.
    #[inline]
    pub fn modelled(&self) -> bool {
        self.time_constant.is_some()
    }

    /// The rotors' modelled state `x` (what they give now).
    #[inline]
    pub fn state(&self) -> Command {
        self.lagged
    }

    /// The command the rotors delivered over the `dt` \[s\] just ended (the mean of `x` over the step), whose
    /// state it advances; without the lag, the command sent.
    #[inline]
    pub fn delivered(&mut self, dt: Real) -> Command {
        let Some(tau) = self.time_constant else {
            return self.sent;
        };
        if dt != self.weights.0 {
            let decay = math::exp(-dt / tau);
            self.weights = (dt, decay, tau / dt * (1.0 - decay));
        }
        let (_, decay, mean_weight) = self.weights;
        // c − (c − x0) k: what is left of the gap after a share k of it remains.
        let (c, x0) = (self.sent, self.lagged);
        let short_of = |k: Real| Command {
            thrust: c.thrust - (c.thrust - x0.thrust) * k,
            torque: c.torque - (c.torque - x0.torque) * k,
        };
        self.lagged = short_of(decay);
        short_of(mean_weight)
    }

    /// Records the command sent now; on the first call (`first`) the rotors are taken to be delivering it
    /// already.
    #[inline]
    pub fn send(&mut self, command: Command, first: bool) {
        if first {
            self.lagged = command;
        }
        self.sent = command;
    }

    /// Forgets the commands (nothing sent, rotors at rest).
    pub fn reset(&mut self) {
        self.sent = Command::default();
        self.lagged = Command::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn the_lag_approaches_a_held_command_exponentially_and_without_it_nothing_lags() {
        let tau = 0.02;
        let mut m = MotorLag::new(Some(tau));
        m.send(Command::default(), true);
        let c = Command {
            thrust: 1.0,
            torque: Vec3::new(0.1, -0.2, 0.0),
        };
        m.send(c, false);
        let dt = 0.01;
        let mean = m.delivered(dt);
        let decay = (-dt / tau as Real).exp();
        assert!((m.state().thrust - (1.0 - decay)).abs() < 1e-6);
        // the mean over the step lies between the start (0) and the end
        assert!(mean.thrust > 0.0 && mean.thrust < m.state().thrust);
        assert!((mean.torque.y / mean.thrust + 0.2).abs() < 1e-6);
        let mut none = MotorLag::new(None);
        none.send(c, false);
        assert_eq!(none.delivered(dt), c);
        assert!(!none.modelled() && m.modelled());
    }
}

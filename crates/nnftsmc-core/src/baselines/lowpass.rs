//! A critically damped second-order low-pass filter with its derivative, per channel: the measurement
//! filter of the INDI baseline (filtered gyro and its derivative, the realised torque and thrust through the
//! same filter so that the increments compare like with like; the velocity and its derivative) and the
//! D-term filter of the PX4 baseline's rate and velocity loops.
//!
//! ```text
//! ÿ = ω² (u − y) − 2ω ẏ        (poles −ω, −ω; cut-off ω [rad/s], unit DC gain)
//! ```
//!
//! Discretised exactly for the input held over each step (the sample just received is taken as the input
//! over the step just ended): with `e = y − u` and `B = ẏ + ω e`,
//! `e(dt) = (e + B dt) e^(−ω dt)`, `ẏ(dt) = (ẏ − ω B dt) e^(−ω dt)` — stable and free of overshoot at any
//! `ω dt`, which a fixed-step Euler update is not. `y` is the filtered signal, `ẏ` its filtered derivative
//! (the derivative of the signal through the same filter).

use crate::error::{self, Result};
use crate::{math, Real, Vec3};

/// The filter's state over three channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass2 {
    /// Cut-off `ω` [rad/s].
    omega: Real,
    value: Vec3,
    rate: Vec3,
    /// `(dt, e^(−ω dt))` for the last `dt`.
    weights: (Real, Real),
    primed: bool,
}

impl LowPass2 {
    /// A filter with cut-off `cutoff_hz` \[Hz\], named `name` in errors.
    ///
    /// # Errors
    /// [`crate::Error`] naming `name` unless `cutoff_hz` is positive and finite.
    pub fn new(name: &'static str, cutoff_hz: Real) -> Result<Self> {
        error::positive(name, cutoff_hz)?;
        Ok(Self::from_validated(cutoff_hz))
    }

    /// [`LowPass2::new`] for a cut-off the caller has checked (positive and finite).
    pub(crate) fn from_validated(cutoff_hz: Real) -> Self {
        Self {
            omega: 2.0 * math::PI * cutoff_hz,
            value: Vec3::zeros(),
            rate: Vec3::zeros(),
            weights: (0.0, 1.0),
            primed: false,
        }
    }

    /// Feeds the sample `u` taken `dt` \[s\] after the previous one and returns `(y, ẏ)`. The first sample
    /// after construction or [`LowPass2::reset`] sets `y = u, ẏ = 0`; `dt ≤ 0` changes nothing.
    #[inline]
    pub fn step(&mut self, u: &Vec3, dt: Real) -> (Vec3, Vec3) {
        if !self.primed {
            self.reset_to(u);
        } else if dt > 0.0 {
            if dt != self.weights.0 {
                self.weights = (dt, math::exp(-self.omega * dt));
            }
            let k = self.weights.1;
            let e = self.value - u;
            let b = self.rate + e * self.omega;
            self.value = u + (e + b * dt) * k;
            self.rate = (self.rate - b * (self.omega * dt)) * k;
        }
        (self.value, self.rate)
    }

    /// `(y, ẏ)` now.
    #[inline]
    pub fn output(&self) -> (Vec3, Vec3) {
        (self.value, self.rate)
    }

    /// Starts at rest at `u`.
    #[inline]
    pub fn reset_to(&mut self, u: &Vec3) {
        self.value = *u;
        self.rate = Vec3::zeros();
        self.primed = true;
    }

    /// Forgets the state: the next sample starts it.
    pub fn reset(&mut self) {
        self.primed = false;
        self.value = Vec3::zeros();
        self.rate = Vec3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_follows_a_ramp_with_its_slope_and_settles_on_a_step_without_overshoot() {
        let dt = 1e-3;
        let mut f = LowPass2::new("cutoff", 5.0).unwrap();
        f.step(&Vec3::zeros(), dt);
        for k in 1..=2000 {
            let t = k as Real * dt;
            f.step(&Vec3::new(2.0 * t, 1.0, 0.0), dt);
        }
        let (y, rate) = f.output();
        // ramp: the derivative converges to the slope, the value lags by 2/ω (f32: 2000 steps of round-off)
        let tol: Real = if cfg!(feature = "f32") { 1e-2 } else { 1e-3 };
        assert!((rate.x - 2.0).abs() < tol, "{rate:?}");
        let omega = 2.0 * math::PI * 5.0;
        assert!((2.0 * 2.0 - y.x - 2.0 * 2.0 / omega).abs() < tol, "{y:?}");
        // step: settled, and never above it (critically damped)
        let mut g = LowPass2::new("cutoff", 5.0).unwrap();
        g.step(&Vec3::zeros(), 0.05);
        let mut peak: Real = 0.0;
        for _ in 0..200 {
            // a coarse step: exact discretisation stays stable at ω dt = 1.6
            peak = peak.max(g.step(&Vec3::repeat(1.0), 0.05).0.x);
        }
        let eps: Real = if cfg!(feature = "f32") { 1e-5 } else { 1e-9 };
        assert!(peak <= 1.0 + eps && (g.output().0.x - 1.0).abs() < 100.0 * eps);
        assert_eq!(
            LowPass2::new("filter.cutoff", -1.0)
                .unwrap_err()
                .parameter(),
            "filter.cutoff"
        );
        assert!(LowPass2::new("c", Real::NAN).is_err());
    }
}

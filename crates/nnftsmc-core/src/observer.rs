//! The TANH-NTD disturbance observer (seed eq. 28) and the tanh tracking differentiator it is built on.
//!
//! Both share the tanh law `−R² [a1 tanh(b1 ε) + a2 tanh(b2 z / R)]`. Linearised it is
//! `s² + R a2 b2 s + R² a1 b1` (always stable): bandwidth ≈ `R √(a1 b1)`, damping `a2 b2 / (2 √(a1 b1))`.
//! States advance with semi-implicit Euler over each control period, which is stable for `R √(a1 b1) dt < 2`.

use crate::error::{self, Result};
use crate::{math, Real, Vec3};

/// Gains of the tanh law (per loop, the same on its three channels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhGains {
    /// `R` [1/s]: the speed factor.
    pub r: Real,
    /// `a1`.
    pub a1: Real,
    /// `a2`.
    pub a2: Real,
    /// `b1`.
    pub b1: Real,
    /// `b2`.
    pub b2: Real,
}

impl TanhGains {
    /// Checks every gain is positive and finite; `name` prefixes the parameter names in errors.
    ///
    /// # Errors
    /// [`crate::Error`] naming `r`, `a1`, `a2`, `b1` or `b2`.
    pub fn validate(&self) -> Result<()> {
        error::positive("r", self.r)?;
        error::positive("a1", self.a1)?;
        error::positive("a2", self.a2)?;
        error::positive("b1", self.b1)?;
        error::positive("b2", self.b2)?;
        Ok(())
    }

    /// `−R² [a1 tanh(b1 ε) + a2 tanh(b2 z / R)]` element-wise.
    #[inline]
    fn law(&self, eps: &Vec3, z: &Vec3) -> Vec3 {
        let r2 = self.r * self.r;
        eps.zip_map(z, |e, z| {
            -r2 * (self.a1 * math::tanh(self.b1 * e) + self.a2 * math::tanh(self.b2 * z / self.r))
        })
    }
}

impl Default for TanhGains {
    /// `R = 20, a1 = a2 = 1, b1 = 2, b2 = 2`: bandwidth ≈ 28 rad/s, damping ≈ 0.7.
    fn default() -> Self {
        Self {
            r: 20.0,
            a1: 1.0,
            a2: 1.0,
            b1: 2.0,
            b2: 2.0,
        }
    }
}

/// The tanh tracking differentiator: `ż1 = z2`, `ż2 = −R²[a1 tanh(b1(z1 − v)) + a2 tanh(b2 z2/R)]`.
///
/// Tracks a signal `v` with `z1` and gives its derivative `z2` and second derivative `ż2`, three channels at
/// once. Used for `φ̇_d, φ̈_d, θ̇_d, θ̈_d` from commanded angles and for smoothing step set-points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingDifferentiator {
    gains: TanhGains,
    z1: Vec3,
    z2: Vec3,
    z2_dot: Vec3,
    started: bool,
}

impl TrackingDifferentiator {
    /// A differentiator with validated gains.
    ///
    /// # Errors
    /// See [`TanhGains::validate`].
    pub fn new(gains: TanhGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self {
            gains,
            z1: Vec3::zeros(),
            z2: Vec3::zeros(),
            z2_dot: Vec3::zeros(),
            started: false,
        })
    }

    /// Forgets the state; the next [`step`](Self::step) starts at its input with zero derivatives.
    pub fn reset(&mut self) {
        self.started = false;
        self.z2 = Vec3::zeros();
        self.z2_dot = Vec3::zeros();
    }

    /// Starts at `value` with zero derivatives.
    pub fn reset_to(&mut self, value: Vec3) {
        self.z1 = value;
        self.z2 = Vec3::zeros();
        self.z2_dot = Vec3::zeros();
        self.started = true;
    }

    /// Advances by `dt` towards input `v`; returns `(z1, z2, ż2)`: the tracked signal and its first two
    /// derivatives. The first call after a reset starts at `v`.
    pub fn step(&mut self, v: &Vec3, dt: Real) -> (Vec3, Vec3, Vec3) {
        if !self.started {
            self.reset_to(*v);
            return (self.z1, self.z2, self.z2_dot);
        }
        let eps = self.z1 - v;
        self.z2_dot = self.gains.law(&eps, &self.z2);
        self.z2 += self.z2_dot * dt;
        self.z1 += self.z2 * dt;
        (self.z1, self.z2, self.z2_dot)
    }

    /// The last `(z1, z2, ż2)`.
    pub fn output(&self) -> (Vec3, Vec3, Vec3) {
        (self.z1, self.z2, self.z2_dot)
    }
}

/// The TANH-NTD disturbance observer (seed eq. 28), three channels:
///
/// ```text
/// d/dt ẋ̂ = F + G u + D̂ + d̂          (the model's acceleration plus the current estimates)
/// d/dt d̂ = −R² [a1 tanh(b1 (ẋ̂ − ẋ)) + a2 tanh(b2 d̂ / R)]
/// ```
///
/// For a constant disturbance it converges to `d̂ = d` exactly (math note: at equilibrium `ẋ̂ − ẋ` is constant,
/// so `d̂ − d = d/dt (ẋ̂ − ẋ) = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceObserver {
    gains: TanhGains,
    velocity_hat: Vec3,
    d_hat: Vec3,
    started: bool,
}

impl DisturbanceObserver {
    /// An observer with validated gains.
    ///
    /// # Errors
    /// See [`TanhGains::validate`].
    pub fn new(gains: TanhGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self {
            gains,
            velocity_hat: Vec3::zeros(),
            d_hat: Vec3::zeros(),
            started: false,
        })
    }

    /// Forgets the estimate.
    pub fn reset(&mut self) {
        self.started = false;
        self.d_hat = Vec3::zeros();
    }

    /// The current estimate `d̂`.
    pub fn estimate(&self) -> Vec3 {
        self.d_hat
    }

    /// Advances by `dt` given the measured rate `rate` (`ẋ`) and `model_acceleration = F + G u + D̂` applied
    /// over the step just ended. Returns the new `d̂`. The first call after a reset only latches `ẋ̂ = ẋ`.
    pub fn step(&mut self, rate: &Vec3, model_acceleration: &Vec3, dt: Real) -> Vec3 {
        if !self.started {
            self.velocity_hat = *rate;
            self.started = true;
            return self.d_hat;
        }
        let eps = self.velocity_hat - rate;
        let d_dot = self.gains.law(&eps, &self.d_hat);
        self.velocity_hat += (model_acceleration + self.d_hat) * dt;
        self.d_hat += d_dot * dt;
        self.d_hat
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observer_converges_to_constant_disturbance() {
        let mut obs = DisturbanceObserver::new(TanhGains::default()).unwrap();
        let d = Vec3::new(0.3, -0.7, 1.2);
        let dt = 1e-3;
        let (mut v, a_model) = (Vec3::zeros(), Vec3::new(0.1, 0.0, -0.2));
        for _ in 0..10_000 {
            obs.step(&v, &a_model, dt);
            v += (a_model + d) * dt;
        }
        let err = obs.estimate() - d;
        assert!(err.amax() < 0.01 * d.amax(), "d̂ = {:?}", obs.estimate());
    }

    #[test]
    fn observer_tracks_a_sine_with_small_lag() {
        let mut obs = DisturbanceObserver::new(TanhGains::default()).unwrap();
        let dt = 1e-3;
        let mut v = Vec3::zeros();
        let mut worst: Real = 0.0;
        for k in 0..20_000 {
            let t = k as Real * dt;
            let d = Vec3::repeat(0.5 * math::sin(0.7 * t));
            obs.step(&v, &Vec3::zeros(), dt);
            v += d * dt;
            if t > 5.0 {
                worst = worst.max((obs.estimate() - d).amax());
            }
        }
        // lag of a ~28 rad/s second-order filter on a 0.7 rad/s sine: a few percent of the amplitude
        assert!(worst < 0.05 * 0.5, "worst error {worst}");
    }

    #[test]
    fn differentiator_recovers_derivative_of_a_sine() {
        let gains = TanhGains {
            r: 50.0,
            ..TanhGains::default()
        };
        let mut td = TrackingDifferentiator::new(gains).unwrap();
        let dt = 1e-3;
        let mut worst: Real = 0.0;
        for k in 0..10_000 {
            let t = k as Real * dt;
            let (_, z2, _) = td.step(&Vec3::repeat(math::sin(t)), dt);
            if t > 2.0 {
                worst = worst.max(abs_diff(z2.x, math::cos(t)));
            }
        }
        assert!(worst < 0.05, "worst derivative error {worst}");
    }

    fn abs_diff(a: Real, b: Real) -> Real {
        (a - b).abs()
    }

    #[test]
    fn bad_gains_are_named() {
        let g = TanhGains {
            b2: 0.0,
            ..TanhGains::default()
        };
        assert_eq!(DisturbanceObserver::new(g).unwrap_err().parameter(), "b2");
        let g = TanhGains {
            r: Real::NAN,
            ..TanhGains::default()
        };
        assert_eq!(TrackingDifferentiator::new(g).unwrap_err().parameter(), "r");
    }
}

//! The TANH-NTD disturbance observer (seed eq. 28) and the tanh tracking differentiator it is built on.
//!
//! Both share the tanh law `−R² [a1 tanh(b1 ε) + a2 tanh(b2 z / R)]`. Linearised it is
//! `s² + R a2 b2 s + R² a1 b1` (always stable): bandwidth ≈ `R √(a1 b1)`, damping `a2 b2 / (2 √(a1 b1))`.
//! States advance with semi-implicit Euler over each control period, which is stable for `R √(a1 b1) dt < 2`.

use crate::error::{self, Result};
use crate::gains;
use crate::state::Reference;
use crate::{math, Real, Vec3};
use nalgebra::Vector4;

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
        eps.zip_map(z, |e, z| self.law_one(e, z))
    }

    /// [`law`](Self::law) on one channel.
    #[inline]
    fn law_one(&self, e: Real, z: Real) -> Real {
        let r2 = self.r * self.r;
        -r2 * (self.a1 * math::tanh(self.b1 * e) + self.a2 * math::tanh(self.b2 * z / self.r))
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

// The tanh law's gains by key, for observers and differentiators alike.
gains::tunable! {
    TanhGains {
        "r" => r,
        "a1" => a1,
        "a2" => a2,
        "b1" => b1,
        "b2" => b2,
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
        Ok(Self::from_validated(gains))
    }

    /// [`TrackingDifferentiator::new`] for gains the caller has validated ([`TanhGains::validate`]).
    pub(crate) fn from_validated(gains: TanhGains) -> Self {
        Self {
            gains,
            z1: Vec3::zeros(),
            z2: Vec3::zeros(),
            z2_dot: Vec3::zeros(),
            started: false,
        }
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

    /// [`step`](Self::step) on the first two channels only, for an input whose third channel is always
    /// zero (the commanded roll and pitch): from a reset to such an input the third channel's state is zero
    /// and stays so, so this returns what `step` does there, bit for bit, without its two `tanh`.
    pub(crate) fn step_xy(&mut self, v: &Vec3, dt: Real) -> (Vec3, Vec3, Vec3) {
        debug_assert!(v.z == 0.0, "step_xy: the third channel must be zero");
        if !self.started {
            self.reset_to(*v);
            return (self.z1, self.z2, self.z2_dot);
        }
        for i in 0..2 {
            let eps = self.z1[i] - v[i];
            self.z2_dot[i] = self.gains.law_one(eps, self.z2[i]);
            self.z2[i] += self.z2_dot[i] * dt;
            self.z1[i] += self.z2[i] * dt;
        }
        (self.z1, self.z2, self.z2_dot)
    }

    /// Turns the first two channels of the state (`z1`, `z2`, `ż2`) by the angle whose cosine and sine are `c`
    /// and `s`: `x' = c x + s y`, `y' = c y − s x` — how roll and pitch angles commanded in a heading frame
    /// read in a frame turned by that angle about the vertical (small tilts).
    pub fn turn_xy(&mut self, c: Real, s: Real) {
        for v in [&mut self.z1, &mut self.z2, &mut self.z2_dot] {
            let (x, y) = (v.x, v.y);
            v.x = c * x + s * y;
            v.y = c * y - s * x;
        }
    }

    /// The last `(z1, z2, ż2)`.
    pub fn output(&self) -> (Vec3, Vec3, Vec3) {
        (self.z1, self.z2, self.z2_dot)
    }
}

/// Takes the jumps out of a reference, keeping it exact wherever it is smooth: the output is the raw reference
/// plus an offset `δ` that absorbs each discontinuity of the position or yaw or of their rates (so the output
/// and its rate are continuous) and then decays as a critically damped third-order system (triple pole `−p`),
///
/// ```text
/// r = x_d + δ,   ṙ = ẋ_d + δ̇,   r̈ = ẍ_d + δ̈,   d³δ/dt³ = −p³ δ − 3p² δ̇ − 3p δ̈
/// ```
///
/// (four channels: `x, y, z, ψ`). `δ̈` never jumps, so the output's acceleration jumps only where the raw
/// acceleration does: a position step `Δ` reaches the loop as a transition of acceleration at most
/// `0.23 p² |Δ|`. A jump is what the raw reference does beyond its own trapezoidal prediction from the previous
/// step, `x⁻ + dt (ẋ⁻ + ẋ)/2` and `ẋ⁻ + dt (ẍ⁻ + ẍ)/2`; on a smooth reference that residual is `O(dt³)` per
/// step and the offset it leaves is far below a micrometre at 1 kHz (in `f32`, the round-off of the jump test
/// leaves tens of micrometres), so a smooth reference is tracked as it is. The yaw's jump is taken the short way round. A sliding surface built on `r` does not jump at a
/// segment change of the reference.
///
/// Semi-implicit Euler (stable for `p dt` well below 1); the first step after a reset passes the reference
/// through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSmoother {
    pole: Real,
    offset: Vector4<Real>,
    offset_rate: Vector4<Real>,
    offset_acceleration: Vector4<Real>,
    last: Option<(Vector4<Real>, Vector4<Real>, Vector4<Real>)>,
}

/// `(x, y, z, ψ)` of a reference's position, rate and acceleration.
fn channels(r: &Reference) -> (Vector4<Real>, Vector4<Real>, Vector4<Real>) {
    let four = |v: &Vec3, yaw: Real| Vector4::new(v.x, v.y, v.z, yaw);
    (
        four(&r.position, r.yaw),
        four(&r.velocity, r.yaw_rate),
        four(&r.acceleration, r.yaw_acceleration),
    )
}

impl ReferenceSmoother {
    /// A smoother with the triple pole at `−pole` [1/s].
    ///
    /// # Errors
    /// [`crate::Error`] naming `reference_smoothing` when `pole` is not positive and finite.
    pub fn new(pole: Real) -> Result<Self> {
        error::positive("reference_smoothing", pole)?;
        Ok(Self::from_validated(pole))
    }

    /// [`ReferenceSmoother::new`] for a pole the caller has checked (positive and finite).
    pub(crate) fn from_validated(pole: Real) -> Self {
        Self {
            pole,
            offset: Vector4::zeros(),
            offset_rate: Vector4::zeros(),
            offset_acceleration: Vector4::zeros(),
            last: None,
        }
    }

    /// Forgets the offset and the last reference.
    pub fn reset(&mut self) {
        self.offset = Vector4::zeros();
        self.offset_rate = Vector4::zeros();
        self.offset_acceleration = Vector4::zeros();
        self.last = None;
    }

    /// The offset `(δ, δ̇, δ̈)` now, channels `(x, y, z, ψ)`.
    pub fn offset(&self) -> (Vector4<Real>, Vector4<Real>, Vector4<Real>) {
        (self.offset, self.offset_rate, self.offset_acceleration)
    }

    /// Advances by `dt` and returns the smoothed reference for the raw `reference`.
    pub fn step(&mut self, reference: &Reference, dt: Real) -> Reference {
        let (x, v, a) = channels(reference);
        if let Some((x0, v0, a0)) = self.last.filter(|_| dt > 0.0) {
            let p = self.pole;
            // advance the offset over the step, then absorb what the raw reference jumped by
            let jerk = -(self.offset * (p * p * p)
                + self.offset_rate * (3.0 * p * p)
                + self.offset_acceleration * (3.0 * p));
            self.offset_acceleration += jerk * dt;
            self.offset_rate += self.offset_acceleration * dt;
            self.offset += self.offset_rate * dt;
            let mut jump = x - (x0 + (v0 + v) * (0.5 * dt));
            jump[3] = math::shortest_angle(jump[3]);
            self.offset -= jump;
            self.offset_rate -= v - (v0 + (a0 + a) * (0.5 * dt));
        }
        self.last = Some((x, v, a));
        let (d, dv, da) = (self.offset, self.offset_rate, self.offset_acceleration);
        Reference {
            position: reference.position + d.xyz(),
            velocity: reference.velocity + dv.xyz(),
            acceleration: reference.acceleration + da.xyz(),
            yaw: reference.yaw + d[3],
            yaw_rate: reference.yaw_rate + dv[3],
            yaw_acceleration: reference.yaw_acceleration + da[3],
        }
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
        Ok(Self::from_validated(gains))
    }

    /// [`DisturbanceObserver::new`] for gains the caller has validated ([`TanhGains::validate`]).
    pub(crate) fn from_validated(gains: TanhGains) -> Self {
        Self {
            gains,
            velocity_hat: Vec3::zeros(),
            d_hat: Vec3::zeros(),
            started: false,
        }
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
    fn the_two_channel_step_is_the_three_channel_step_on_a_flat_input() {
        let gains = TanhGains {
            r: 17.0,
            a1: 1.3,
            a2: 0.8,
            b1: 2.5,
            b2: 1.7,
        };
        let (mut full, mut xy) = (
            TrackingDifferentiator::new(gains).unwrap(),
            TrackingDifferentiator::new(gains).unwrap(),
        );
        for k in 0..2000 {
            let t = k as Real * 1e-3;
            // roll and pitch with steps and ramps, the third channel zero; a turn now and then
            let v = Vec3::new(
                0.3 * math::sin(3.0 * t) + (k / 500) as Real * 0.1,
                -0.2 * t,
                0.0,
            );
            if k % 97 == 0 {
                full.turn_xy(math::cos(0.1), math::sin(0.1));
                xy.turn_xy(math::cos(0.1), math::sin(0.1));
            }
            assert_eq!(full.step(&v, 1e-3), xy.step_xy(&v, 1e-3), "step {k}");
        }
        full.reset();
        xy.reset();
        let v = Vec3::new(0.1, 0.2, 0.0);
        assert_eq!(full.step(&v, 1e-3), xy.step_xy(&v, 1e-3));
    }

    #[test]
    fn a_turned_differentiator_reads_the_tilt_in_the_turned_frame() {
        let mut td = TrackingDifferentiator::new(TanhGains::default()).unwrap();
        td.reset_to(Vec3::new(0.0, 0.2, 0.5));
        let turn: Real = 0.3;
        let tol = 1e3 * Real::EPSILON;
        td.turn_xy(math::cos(turn), math::sin(turn));
        let (z1, _, _) = td.output();
        // a pure pitch seen from a heading turned by `turn`: pitch cos, roll sin; the third channel untouched
        assert!((z1.x - 0.2 * math::sin(turn)).abs() < tol);
        assert!((z1.y - 0.2 * math::cos(turn)).abs() < tol);
        assert_eq!(z1.z, 0.5);
        td.turn_xy(math::cos(-turn), math::sin(-turn));
        let (back, _, _) = td.output();
        assert!((back - Vec3::new(0.0, 0.2, 0.5)).norm() < tol);
    }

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

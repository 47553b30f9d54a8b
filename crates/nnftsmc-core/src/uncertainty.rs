//! Model uncertainty inside the plant's dynamics: state-dependent drag and ground effect, and abrupt rotor
//! loss and payload pick-up — the kinds of uncertainty a scenario's disturbance profiles (constant or slowly
//! varying signals of time) cannot express.
//!
//! Both plants ([`crate::plant::EulerPlant`], [`crate::plant::RigidBodyPlant`]) apply an [`Uncertainty`]
//! with `with_uncertainty`; a [`crate::scenario::Scenario`] carries one and
//! [`crate::scenario::Scenario::plant`] builds the plant with it, so every run of a scenario (a simulation, a
//! batch job, a Monte Carlo draw) flies it. The [`Default`] is no uncertainty, and with it both plants are
//! bit for bit the plants without this module.
//!
//! # The effects
//!
//! World frame `z` up with the ground at `z = 0`; `v` the world-frame velocity [m/s], `R` the body-to-world
//! rotation, `m` the true mass, `T` the collective thrust \[N\].
//!
//! ```text
//! quadratic drag   f_q = −c_q ∘ |v| ∘ v                                  world frame [N], c_q [N/(m/s)²]
//! parasitic drag   f_p = R (−c_p ∘ (‖v_b‖ v_b)),  v_b = Rᵀ v               body-frame drag, rotated [N]
//! ground effect    T ← T (1 + k exp(−max(z, 0) / h))                      k ≥ 0, h > 0 [m]
//! rotor loss       T_i ← (1 − f) T_i,  Q_i ← (1 − f) Q_i   for t ≥ t_loss  rotor i's thrust and yaw torque
//! payload          m ← m (1 + f_m)                          for t ≥ t_load
//! ```
//!
//! - Both drags add `(f_q + f_p) / m` to the translational acceleration, evaluated at every RK4 stage (they
//!   depend on the state). The parasitic drag is RotorPy's (`multirotor.py`: `D = −‖v_b‖ c_D ∘ v_b` in the
//!   body frame, with no wind); `‖v_b‖ = ‖v‖`.
//! - The ground effect scales only the collective thrust (not the torques), at every stage from the stage's
//!   altitude; `k = 0` is off. Below the ground (`z < 0`) the gain stays at its ground value `1 + k`.
//! - Rotor loss scales rotor `i`'s squared speed as the forward map sees it (thrust `b ωi²` and reaction
//!   torque `d ωi²` alike), never its speed: the gyroscopic term keeps the rotor's true speed (a damaged
//!   propeller, not a slower motor). On the rigid body the four rotors are modelled, so that is literal. The
//!   Euler plant receives `(U, τ)` and has ideal rotors: the held command goes through the mixer's exact
//!   inverse ([`crate::mixer::Mixer::unclipped_speed_squares`], the vehicle's frame), rotor `i`'s square is
//!   scaled, and [`crate::mixer::Mixer::forward_squares`] maps back to `(U, τ)`. `f = 0` is off, `f = 1` a
//!   rotor that gives nothing.
//! - Payload: from `t_load` on the true mass is `m (1 + f_m)` everywhere the mass enters (thrust, drag and
//!   force disturbances divided by it); the inertia is unchanged (a recorded simplification: a payload at
//!   the centre of mass), and [`crate::Plant::params`] keeps reporting the mass at the start. `f_m = 0` is
//!   off; a negative `f_m > −1` is a payload dropped.
//!
//! # Time
//!
//! The abrupt effects are held over a step like the command (zero-order hold): a step that starts at plant
//! time `t_k` ([`crate::Plant::time`]) flies with rotor loss when `t_k ≥ t_loss` and with the payload when
//! `t_k ≥ t_load`. So each switches exactly at the first step whose time is `≥` its `time`, and from then on.

use crate::error::{self, Error, Result};
use crate::{math, Real, Vec3};
use nalgebra::Matrix3;

/// A ground-effect-like thrust gain near the ground: `T (1 + k exp(−max(z, 0) / h))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundEffect {
    /// `k`, the relative thrust gain at the ground (`0` = off).
    pub gain: Real,
    /// `h` \[m\], the height over which the gain decays by `e`.
    pub height: Real,
}

impl Default for GroundEffect {
    /// Off (`k = 0`), with `h = 0.1 m` (about a rotor radius of Set A's vehicle) should `k` be set alone.
    fn default() -> Self {
        Self {
            gain: 0.0,
            height: 0.1,
        }
    }
}

impl GroundEffect {
    /// The thrust factor `1 + k exp(−max(z, 0) / h)` at altitude `z` \[m\].
    #[inline]
    pub fn thrust_gain(&self, z: Real) -> Real {
        1.0 + self.gain * math::exp(-z.max(0.0) / self.height)
    }
}

/// From `time` on, rotor `rotor` delivers `1 − fraction` of its thrust and of its reaction torque.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotorLoss {
    /// When the loss starts \[s\] (plant time).
    pub time: Real,
    /// Which rotor, `0..4` (rotor 1…4 of [`crate::mixer`]'s numbering).
    pub rotor: usize,
    /// The part of thrust and reaction torque lost, in `[0, 1]` (`0` = off).
    pub fraction: Real,
}

/// From `time` on, the true mass is `m (1 + mass_fraction)` (inertia unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Payload {
    /// When the payload is picked up \[s\] (plant time).
    pub time: Real,
    /// The payload's mass relative to the vehicle's, `> −1` (`0` = off, negative = dropped).
    pub mass_fraction: Real,
}

/// Uncertainty inside the plant's dynamics (module docs). `Default` is none.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Uncertainty {
    /// `c_q` per world axis [N/(m/s)²]: force `−c_q,i |v_i| v_i`.
    pub quadratic_drag: Vec3,
    /// `c_p` per body axis [N/(m/s)²]: body-frame force `−c_p ∘ (‖v_b‖ v_b)` (RotorPy's parasitic drag).
    pub parasitic_drag: Vec3,
    /// Thrust gain near the ground.
    pub ground_effect: GroundEffect,
    /// One rotor losing thrust from a given time on.
    pub rotor_loss: RotorLoss,
    /// A payload picked up (or dropped) at a given time.
    pub payload: Payload,
}

impl Uncertainty {
    /// Checks every field once.
    ///
    /// # Errors
    /// [`Error`] naming the field as the scenario's `uncertainty` table spells it
    /// (`uncertainty.rotor_loss.rotor`, …): non-finite values; negative drag coefficients, ground-effect gain or
    /// times; a non-positive `ground_effect.height`; `rotor_loss.rotor ≥ 4`; `rotor_loss.fraction` outside
    /// `[0, 1]`; `payload.mass_fraction ≤ −1`.
    pub fn validate(&self) -> Result<()> {
        error::non_negative3("uncertainty.quadratic_drag", &self.quadratic_drag)?;
        error::non_negative3("uncertainty.parasitic_drag", &self.parasitic_drag)?;
        error::non_negative("uncertainty.ground_effect.gain", self.ground_effect.gain)?;
        error::positive(
            "uncertainty.ground_effect.height",
            self.ground_effect.height,
        )?;
        let loss = &self.rotor_loss;
        error::non_negative("uncertainty.rotor_loss.time", loss.time)?;
        if loss.rotor >= 4 {
            return Err(Error::OutOfRange {
                name: "uncertainty.rotor_loss.rotor",
                value: loss.rotor as Real,
                rule: "0 <= rotor < 4",
            });
        }
        error::non_negative("uncertainty.rotor_loss.fraction", loss.fraction)?;
        if loss.fraction > 1.0 {
            return Err(Error::OutOfRange {
                name: "uncertainty.rotor_loss.fraction",
                value: loss.fraction,
                rule: "0 <= fraction <= 1",
            });
        }
        error::non_negative("uncertainty.payload.time", self.payload.time)?;
        let f = error::finite(
            "uncertainty.payload.mass_fraction",
            self.payload.mass_fraction,
        )?;
        if f <= -1.0 {
            return Err(Error::OutOfRange {
                name: "uncertainty.payload.mass_fraction",
                value: f,
                rule: "mass_fraction > -1",
            });
        }
        Ok(())
    }

    /// Whether either drag is on.
    #[inline]
    pub fn has_drag(&self) -> bool {
        self.quadratic_drag != Vec3::zeros() || self.parasitic_drag != Vec3::zeros()
    }

    /// The world-frame drag force `f_q + f_p` \[N\] at world velocity `v` [m/s]; `body_to_world` gives `R`,
    /// called only when the parasitic drag is on.
    #[inline]
    pub fn drag_force(&self, v: &Vec3, body_to_world: impl FnOnce() -> Matrix3<Real>) -> Vec3 {
        let mut f = -self.quadratic_drag.component_mul(&v.abs()).component_mul(v);
        if self.parasitic_drag != Vec3::zeros() {
            let r = body_to_world();
            let body = r.transpose() * v;
            // ‖v_b‖ = ‖v‖: a rotation keeps the norm.
            f -= r * self.parasitic_drag.component_mul(&body) * math::norm3(v);
        }
        f
    }

    /// Whether the ground effect is on.
    #[inline]
    pub fn has_ground_effect(&self) -> bool {
        self.ground_effect.gain != 0.0
    }

    /// The lost rotor and the part of its thrust it keeps, `(i, 1 − fraction)`, for a step starting at `t`
    /// \[s\]; `None` before the loss or with `fraction = 0`.
    #[inline]
    pub fn lost_rotor(&self, t: Real) -> Option<(usize, Real)> {
        let loss = &self.rotor_loss;
        (loss.fraction != 0.0 && t >= loss.time).then_some((loss.rotor, 1.0 - loss.fraction))
    }

    /// Whether a step starting at `t` \[s\] flies with the payload.
    #[inline]
    pub fn loaded(&self, t: Real) -> bool {
        self.payload.mass_fraction != 0.0 && t >= self.payload.time
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_validates_and_does_nothing() {
        let u = Uncertainty::default();
        u.validate().unwrap();
        assert!(!u.has_drag() && !u.has_ground_effect());
        assert_eq!(u.lost_rotor(1e9), None);
        assert!(!u.loaded(1e9));
    }

    #[test]
    fn parasitic_drag_is_isotropic_drag_when_the_coefficients_agree() {
        let u = Uncertainty {
            parasitic_drag: Vec3::repeat(0.3),
            ..Uncertainty::default()
        };
        let v = Vec3::new(1.0, -2.0, 0.5);
        let r = *nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.0).matrix();
        let f = u.drag_force(&v, || r);
        let expected = -v * (0.3 * v.norm());
        assert!(
            (f - expected).amax() < 1e3 * Real::EPSILON,
            "{f:?} vs {expected:?}"
        );
    }
}

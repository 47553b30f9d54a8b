//! Rotor mixer of a plus-configuration quadrotor, Bouabdallah convention (SPEC §1.3): rotor speeds ↔ total
//! thrust and body torques.
//!
//! # Conventions
//!
//! Body frame FLU: `x` forward, `y` left, `z` up (thrust along `+z`). Rotors are numbered and placed
//!
//! | rotor | position | spin (seen from above) | reaction torque on the body |
//! |---|---|---|---|
//! | 1 | front, `(+l, 0, 0)` | counter-clockwise (`+z`) | `−d ω1²` about `z` |
//! | 2 | right, `(0, −l, 0)` | clockwise (`−z`) | `+d ω2²` |
//! | 3 | rear, `(−l, 0, 0)` | counter-clockwise | `−d ω3²` |
//! | 4 | left, `(0, +l, 0)` | clockwise | `+d ω4²` |
//!
//! Each rotor's thrust is `b ωi²` along body `+z`; summing thrusts, their moments `r_i × (0, 0, b ωi²)` and the
//! reaction torques gives
//!
//! ```text
//! U  = b (ω1² + ω2² + ω3² + ω4²)
//! τφ = l b (ω4² − ω2²)
//! τθ = l b (ω3² − ω1²)
//! τψ = d (−ω1² + ω2² − ω3² + ω4²)
//! ```
//!
//! and the rotors' net angular momentum along body `z` is `Jr Ω_r` with `Ω_r = ω1 − ω2 + ω3 − ω4`
//! ([`Mixer::residual_speed`]), the gyroscopic term of both plants. Speeds are in rad/s, always `≥ 0`.

use crate::error::Result;
use crate::params::QuadrotorParams;
use crate::state::Command;
use crate::{math, Real, Vec3};

/// Maps rotor speeds to `(U, τ)` and back (SPEC §1.3). Built once from validated parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer {
    /// `b` [N s²].
    thrust_coefficient: Real,
    /// `l b` [N m s²].
    arm_thrust: Real,
    /// `d` [N m s²].
    drag_coefficient: Real,
    /// `1 / (4b)`, `1 / (2lb)`, `1 / (4d)` for the inverse.
    inv_4b: Real,
    inv_2lb: Real,
    inv_4d: Real,
    speed_min: Real,
    speed_max: Real,
}

/// The rotor speeds that realise a command, after the rotor limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Allocation {
    /// Rotor speeds `(ω1, ω2, ω3, ω4)` [rad/s], inside `[rotor_speed_min, rotor_speed_max]`.
    pub speeds: [Real; 4],
    /// True when any speed had to be clipped (a negative square, or a speed outside the limits): the rotors
    /// then do not realise the command exactly.
    pub saturated: bool,
}

impl Mixer {
    /// A mixer for `params` (`b`, `d`, `l` and the rotor speed limits).
    ///
    /// # Errors
    /// [`crate::Error`] from [`QuadrotorParams::validate`], naming the offending field.
    pub fn new(params: &QuadrotorParams) -> Result<Self> {
        params.validate()?;
        let b = params.thrust_coefficient;
        let d = params.drag_coefficient;
        let lb = params.arm_length * b;
        Ok(Self {
            thrust_coefficient: b,
            arm_thrust: lb,
            drag_coefficient: d,
            inv_4b: 1.0 / (4.0 * b),
            inv_2lb: 1.0 / (2.0 * lb),
            inv_4d: 1.0 / (4.0 * d),
            speed_min: params.rotor_speed_min,
            speed_max: params.rotor_speed_max,
        })
    }

    /// Total thrust `U` [N] and torques `(τφ, τθ, τψ)` [N m] produced by rotor speeds `(ω1, ω2, ω3, ω4)`
    /// [rad/s] (SPEC §1.3, forward map).
    #[inline]
    pub fn forward(&self, speeds: &[Real; 4]) -> Command {
        let [w1, w2, w3, w4] = *speeds;
        // Math note: near hover the torques are small differences of large squares; `a² − b² = (a − b)(a + b)`
        // keeps their relative precision at a few ε instead of ε ω²/|a² − b²| (it matters in f32).
        let diff_sq = |a: Real, b: Real| (a - b) * (a + b);
        Command {
            thrust: self.thrust_coefficient * (w1 * w1 + w2 * w2 + w3 * w3 + w4 * w4),
            torque: Vec3::new(
                self.arm_thrust * diff_sq(w4, w2),
                self.arm_thrust * diff_sq(w3, w1),
                self.drag_coefficient * (diff_sq(w2, w1) + diff_sq(w4, w3)),
            ),
        }
    }

    /// The exact inverse of [`Mixer::forward`] on squared speeds, `(ω1², ω2², ω3², ω4²)` [rad²/s²], before any
    /// clipping (entries may be negative: the command is then not realisable):
    ///
    /// ```text
    /// ω1² = U/(4b) − τθ/(2lb) − τψ/(4d)      ω2² = U/(4b) − τφ/(2lb) + τψ/(4d)
    /// ω3² = U/(4b) + τθ/(2lb) − τψ/(4d)      ω4² = U/(4b) + τφ/(2lb) + τψ/(4d)
    /// ```
    #[inline]
    pub fn unclipped_speed_squares(&self, command: &Command) -> [Real; 4] {
        let u = command.thrust * self.inv_4b;
        let roll = command.torque.x * self.inv_2lb;
        let pitch = command.torque.y * self.inv_2lb;
        let yaw = command.torque.z * self.inv_4d;
        [
            u - pitch - yaw,
            u - roll + yaw,
            u + pitch - yaw,
            u + roll + yaw,
        ]
    }

    /// Rotor speeds [rad/s] for `command` with negative squares clipped to 0 but no speed limits: the ideal
    /// rotors of the paper plant, used only for its gyroscopic term.
    #[inline]
    pub fn unlimited_speeds(&self, command: &Command) -> [Real; 4] {
        self.unclipped_speed_squares(command)
            .map(|s2| math::sqrt(s2.max(0.0)))
    }

    /// Plain inverse (SPEC §1.3): negative squares clipped to 0, then speeds clipped to
    /// `[rotor_speed_min, rotor_speed_max]`; [`Allocation::saturated`] says whether anything was clipped.
    #[inline]
    pub fn inverse(&self, command: &Command) -> Allocation {
        let mut saturated = false;
        // A rotor commanded to stop comes back as a square a few ulps below zero: round-off, not saturation.
        let round_off = 64.0 * Real::EPSILON * self.speed_max * self.speed_max;
        let speeds = self.unclipped_speed_squares(command).map(|s2| {
            // NaN squares (a non-finite command) fall through both tests and stay NaN, for the caller's
            // finiteness check to see.
            let w = if s2 < -round_off {
                saturated = true;
                0.0
            } else if s2 < 0.0 {
                0.0
            } else {
                math::sqrt(s2)
            };
            if w < self.speed_min {
                saturated = true;
                self.speed_min
            } else if w > self.speed_max {
                saturated = true;
                self.speed_max
            } else {
                w
            }
        });
        Allocation { speeds, saturated }
    }

    /// `Ω_r = ω1 − ω2 + ω3 − ω4` [rad/s]: the rotors' net speed about body `z` (counter-clockwise rotors
    /// positive), which times `Jr` is their angular momentum (the gyroscopic term).
    #[inline]
    pub fn residual_speed(speeds: &[Real; 4]) -> Real {
        speeds[0] - speeds[1] + speeds[2] - speeds[3]
    }

    /// Lowest rotor speed [rad/s].
    pub fn speed_min(&self) -> Real {
        self.speed_min
    }

    /// Highest rotor speed [rad/s].
    pub fn speed_max(&self) -> Real {
        self.speed_max
    }
}

#[cfg(test)]
#[allow(clippy::field_reassign_with_default)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Relative tolerance for a handful of operations in either scalar type.
    const REL: Real = 64.0 * Real::EPSILON;

    fn mixer() -> (QuadrotorParams, Mixer) {
        let p = QuadrotorParams::default();
        (p, Mixer::new(&p).unwrap())
    }

    #[test]
    fn forward_matches_rotor_geometry() {
        // Sum thrusts, moments r_i × F_i and reaction torques from the table in the module docs, independently
        // of the closed-form mixer.
        let (p, m) = mixer();
        let l = p.arm_length;
        let speeds = [300.0, 250.0, 280.0, 310.0];
        let positions = [
            Vec3::new(l, 0.0, 0.0),
            Vec3::new(0.0, -l, 0.0),
            Vec3::new(-l, 0.0, 0.0),
            Vec3::new(0.0, l, 0.0),
        ];
        let spin = [1.0, -1.0, 1.0, -1.0];
        let mut thrust = 0.0;
        let mut torque = Vec3::zeros();
        for i in 0..4 {
            let f = p.thrust_coefficient * speeds[i] * speeds[i];
            thrust += f;
            torque += positions[i].cross(&Vec3::new(0.0, 0.0, f));
            torque.z -= spin[i] * p.drag_coefficient * speeds[i] * speeds[i];
        }
        let c = m.forward(&speeds);
        assert!((c.thrust - thrust).abs() <= REL * thrust);
        assert!((c.torque - torque).norm() <= REL * torque.norm());
        assert_eq!(
            Mixer::residual_speed(&speeds),
            300.0 - 250.0 + 280.0 - 310.0
        );
    }

    #[test]
    fn hover_allocates_equal_speeds() {
        let (p, m) = mixer();
        let a = m.inverse(&Command {
            thrust: p.hover_thrust(),
            torque: Vec3::zeros(),
        });
        assert!(!a.saturated);
        for w in a.speeds {
            assert!((w - p.hover_rotor_speed()).abs() <= REL * w);
        }
    }

    #[test]
    fn saturation_is_flagged() {
        let (p, m) = mixer();
        // Four times the hover thrust needs 2 ω_hover > ω_max = √3 ω_hover.
        let a = m.inverse(&Command {
            thrust: 4.0 * p.hover_thrust(),
            torque: Vec3::zeros(),
        });
        assert!(a.saturated);
        assert_eq!(a.speeds, [p.rotor_speed_max; 4]);
        // A yaw torque larger than the hover thrust can balance: rotors 1 and 3 would need negative squares.
        let c = Command {
            thrust: p.hover_thrust(),
            torque: Vec3::new(
                0.0,
                0.0,
                2.0 * p.hover_thrust() * p.drag_coefficient / p.thrust_coefficient,
            ),
        };
        let sq = m.unclipped_speed_squares(&c);
        assert!(sq[0] < 0.0 && sq[2] < 0.0);
        let a = m.inverse(&c);
        assert!(a.saturated);
        assert_eq!((a.speeds[0], a.speeds[2]), (0.0, 0.0));
        assert_eq!(m.unlimited_speeds(&c)[0], 0.0);
        // Zero thrust is exactly at the lower limit ω_min = 0: nothing is clipped.
        assert!(!m.inverse(&Command::default()).saturated);
        // A lower limit above zero clips an idle command.
        let mut q = p;
        q.rotor_speed_min = 50.0;
        let a = Mixer::new(&q).unwrap().inverse(&Command::default());
        assert!(a.saturated);
        assert_eq!(a.speeds, [50.0; 4]);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let mut p = QuadrotorParams::default();
        p.arm_length = -0.1;
        assert_eq!(Mixer::new(&p).unwrap_err().parameter(), "arm_length");
    }

    proptest! {
        #[test]
        fn inverse_of_forward_is_identity_inside_limits(
            fraction in proptest::array::uniform4(0.0..0.999 as Real)
        ) {
            let (p, m) = mixer();
            let w = fraction.map(|f| f * p.rotor_speed_max);
            let a = m.inverse(&m.forward(&w));
            prop_assert!(!a.saturated);
            // Squares lose relative precision when a small speed sits beside large ones: compare squares on
            // the scale of the largest.
            let scale = p.rotor_speed_max * p.rotor_speed_max;
            for (got, want) in a.speeds.iter().zip(w) {
                prop_assert!((got * got - want * want).abs() <= 16.0 * REL * scale, "{} vs {}", got, want);
            }
        }

        #[test]
        fn forward_of_inverse_is_identity_when_unsaturated(
            thrust in 0.5..12.0 as Real,
            torque in proptest::array::uniform3(-0.05..0.05 as Real),
            yaw in -2e-3..2e-3 as Real,
        ) {
            let (p, m) = mixer();
            let c = Command { thrust, torque: Vec3::new(torque[0], torque[1], yaw) };
            let a = m.inverse(&c);
            prop_assume!(!a.saturated);
            let back = m.forward(&a.speeds);
            prop_assert!((back.thrust - thrust).abs() <= 16.0 * REL * thrust);
            // Torques are differences of squares of size U/(4b): their round-off is on the scale l U, d U / b.
            let scale = thrust * (p.arm_length + p.drag_coefficient / p.thrust_coefficient);
            prop_assert!((back.torque - c.torque).abs().max() <= 16.0 * REL * scale);
        }
    }
}

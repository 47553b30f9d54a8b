//! Rotor mixer of a four-rotor vehicle, plus or X frame (SPEC §1.3, §2.7): rotor speeds ↔ total thrust and
//! body torques, the plain inverse, and the saturation-aware allocation a flight stack uses.
//!
//! # Conventions
//!
//! Body frame FLU: `x` forward, `y` left, `z` up (thrust along `+z`). Rotors sit at the distance `l`
//! ([`QuadrotorParams::arm_length`]) from the centre, numbered counter-clockwise seen from above, with
//! alternating spin; the X frame has its rotors on the diagonals with the spins of RotorPy's and PX4's X
//! quadrotors (front-left and rear-right clockwise):
//!
//! | rotor | plus frame | spin | reaction torque | X frame | spin | reaction torque |
//! |---|---|---|---|---|---|---|
//! | 1 | front, `(+l, 0, 0)` | counter-clockwise (`+z`) | `−d ω1²` about `z` | front-left, `(+a, +a, 0)` | clockwise (`−z`) | `+d ω1²` |
//! | 2 | right, `(0, −l, 0)` | clockwise (`−z`) | `+d ω2²` | front-right, `(+a, −a, 0)` | counter-clockwise | `−d ω2²` |
//! | 3 | rear, `(−l, 0, 0)` | counter-clockwise | `−d ω3²` | rear-right, `(−a, −a, 0)` | clockwise | `+d ω3²` |
//! | 4 | left, `(0, +l, 0)` | clockwise | `+d ω4²` | rear-left, `(−a, +a, 0)` | counter-clockwise | `−d ω4²` |
//!
//! with `a = l/√2`. Each rotor's thrust is `b ωi²` along body `+z`; summing thrusts, their moments
//! `r_i × (0, 0, b ωi²)` and the reaction torques gives, for the plus frame (the Bouabdallah convention),
//!
//! ```text
//! U  = b (ω1² + ω2² + ω3² + ω4²)
//! τφ = l b (ω4² − ω2²)
//! τθ = l b (ω3² − ω1²)
//! τψ = d (−ω1² + ω2² − ω3² + ω4²)
//! ```
//!
//! and for the X frame `τφ = a b (ω1² − ω2² − ω3² + ω4²)`, `τθ = a b (−ω1² − ω2² + ω3² + ω4²)`,
//! `τψ = d (ω1² − ω2² + ω3² − ω4²)` (same `U`). (Until issue 18 the X frame had the plus frame's spins, rotor
//! 1 counter-clockwise: the yaw mirror image of RotorPy's vehicles, whose rotors the allocation then bounded
//! into the wrong envelope — commands it took as realisable asked RotorPy's rotors for negative thrust at the
//! authority's edge.)
//! The rotors' net angular momentum along body `z` is `Jr Ω_r` with `Ω_r` the counter-clockwise rotors'
//! speeds less the clockwise ones' ([`Mixer::rotor_momentum_speed`]; `ω1 − ω2 + ω3 − ω4` on the plus frame,
//! [`Mixer::residual_speed`]), the gyroscopic term of both plants. Speeds are in rad/s, always `≥ 0`.
//!
//! # Allocation with priorities (SPEC §2.7)
//!
//! [`Mixer::inverse`] is the plain inverse with each rotor clipped to its range: a torque that asks one rotor
//! for more than it has is realised as some other torque *and* a thrust change. [`Mixer::allocate`] is what
//! flight stacks do instead (PX4's sequential desaturation, "air mode"), on squared speeds `σ_i = ωi²` within
//! `[ω_min², ω_max²]`:
//!
//! 1. roll and pitch with the requested thrust; the collective thrust is shifted, up or down, just enough to
//!    bring every rotor back into its range, by at most [`THRUST_SHIFT`] of the thrust range and
//!    [`THRUST_SHIFT_WEIGHT`] of the weight;
//! 2. if that is not enough, roll and pitch are scaled down together (the direction of the torque is kept)
//!    until they fit;
//! 3. yaw last, clamped into the room the rotors have left (no collective shift for yaw).
//!
//! [`Allocation::realised`] is the `(U, τ)` the rotor speeds produce, and [`Allocation::saturated`] says
//! whether it differs from the request. [`Authority`] is the envelope behind it, from the parameters.

use crate::error::{Error, Result};
use crate::params::{Frame, QuadrotorParams};
use crate::state::Command;
use crate::{math, Real, Vec3};

/// Per-rotor signs of each torque in the squared speeds: `σ_i = U/(4b) + Σ_k sign_k,i τ_k / gain_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Signs {
    roll: [Real; 4],
    pitch: [Real; 4],
    yaw: [Real; 4],
}

const PLUS: Signs = Signs {
    roll: [0.0, -1.0, 0.0, 1.0],
    pitch: [-1.0, 0.0, 1.0, 0.0],
    yaw: [-1.0, 1.0, -1.0, 1.0],
};

const X: Signs = Signs {
    roll: [1.0, -1.0, -1.0, 1.0],
    pitch: [-1.0, -1.0, 1.0, 1.0],
    yaw: [1.0, -1.0, 1.0, -1.0],
};

/// Maps rotor speeds to `(U, τ)` and back (SPEC §1.3, §2.7). Built once from validated parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer {
    frame: Frame,
    signs: Signs,
    /// `b` [N s²].
    thrust_coefficient: Real,
    /// Roll and pitch torque per unit of `Σ sign_i σ_i`: `l b` (plus) or `l b / √2` (X) [N m s²].
    arm_thrust: Real,
    /// `d` [N m s²].
    drag_coefficient: Real,
    /// Squared speed per unit of `U`, of roll/pitch torque and of yaw torque on each rotor it moves:
    /// `1/(4b)`; `1/(2lb)` (plus) or `1/(4ab)` (X); `1/(4d)`.
    per_thrust: Real,
    per_tilt_torque: Real,
    per_yaw_torque: Real,
    speed_min: Real,
    speed_max: Real,
    /// The largest collective shift of the allocation with priorities, in squared speed [rad²/s²]:
    /// [`THRUST_SHIFT`] of the thrust range, at most [`THRUST_SHIFT_WEIGHT`] of the weight.
    thrust_shift: Real,
}

/// The rotor speeds that realise a command, after the rotor limits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Allocation {
    /// Rotor speeds `(ω1, ω2, ω3, ω4)` [rad/s], inside `[rotor_speed_min, rotor_speed_max]`.
    pub speeds: [Real; 4],
    /// The `(U, τ)` these speeds produce ([`Mixer::forward`]).
    pub realised: Command,
    /// True when the rotors do not realise the command exactly: a square clipped (plain inverse), or roll and
    /// pitch scaled, the thrust shifted or yaw clamped (allocation with priorities).
    pub saturated: bool,
}

/// What the rotors can give (SPEC §2.7), from the parameters: the collective thrust range, and the torque
/// about each axis alone at the hover thrust (each at the cost of the others and of the thrust range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Authority {
    /// Lowest collective thrust `4 b ω_min²` \[N\].
    pub thrust_min: Real,
    /// Highest collective thrust `4 b ω_max²` \[N\].
    pub thrust_max: Real,
    /// Largest `(τφ, τθ, τψ)` [N m] about each axis alone with the collective thrust at the hover thrust `m g`:
    /// every rotor's square can move by `Δ = min(ω_h² − ω_min², ω_max² − ω_h²)`, giving `2 l b Δ` (plus) or
    /// `2√2 l b Δ` (X) in roll and pitch, and `4 d Δ` in yaw.
    pub torque: Vec3,
}

impl Authority {
    /// The authority of the vehicle `params` describe.
    ///
    /// # Errors
    /// [`Error`] from [`QuadrotorParams::validate`], or naming `rotor_speed_max` when the rotors cannot lift
    /// the vehicle (`4 b ω_max² ≤ m g`) and `rotor_speed_min` when they cannot let it descend (`4 b ω_min² ≥
    /// m g`): no torque is left at hover either way.
    pub fn new(params: &QuadrotorParams) -> Result<Self> {
        Mixer::new(params)?.authority(params.hover_thrust())
    }
}

impl Mixer {
    /// A mixer for `params` (frame, `b`, `d`, `l` and the rotor speed limits).
    ///
    /// # Errors
    /// [`crate::Error`] from [`QuadrotorParams::validate`], naming the offending field.
    pub fn new(params: &QuadrotorParams) -> Result<Self> {
        params.validate()?;
        Ok(Self::from_validated(params))
    }

    /// [`Mixer::new`] for parameters the caller has validated ([`QuadrotorParams::validate`]).
    pub(crate) fn from_validated(params: &QuadrotorParams) -> Self {
        let b = params.thrust_coefficient;
        let d = params.drag_coefficient;
        let l = params.arm_length;
        let (signs, arm_thrust, per_tilt_torque) = match params.frame {
            Frame::Plus => (PLUS, l * b, 1.0 / (2.0 * l * b)),
            // a = l/√2 on each of four rotors: 1/(4 a b) = 1/(2√2 l b).
            Frame::X => {
                let a = l * math::FRAC_1_SQRT_2;
                (X, a * b, 1.0 / (4.0 * a * b))
            }
        };
        Self {
            frame: params.frame,
            signs,
            thrust_coefficient: b,
            arm_thrust,
            drag_coefficient: d,
            per_thrust: 1.0 / (4.0 * b),
            per_tilt_torque,
            per_yaw_torque: 1.0 / (4.0 * d),
            speed_min: params.rotor_speed_min,
            speed_max: params.rotor_speed_max,
            thrust_shift: shift_bound(params),
        }
    }

    /// The rotor layout.
    pub fn frame(&self) -> Frame {
        self.frame
    }

    /// Total thrust `U` \[N\] and torques `(τφ, τθ, τψ)` [N m] produced by rotor speeds `(ω1, ω2, ω3, ω4)`
    /// [rad/s] (forward map, module docs).
    #[inline]
    pub fn forward(&self, speeds: &[Real; 4]) -> Command {
        let [w1, w2, w3, w4] = *speeds;
        // Math note: near hover the torques are small differences of large squares; `a² − b² = (a − b)(a + b)`
        // keeps their relative precision at a few ε instead of ε ω²/|a² − b²| (it matters in f32).
        let diff_sq = |a: Real, b: Real| (a - b) * (a + b);
        let (roll, pitch, yaw) = match self.frame {
            Frame::Plus => (
                diff_sq(w4, w2),
                diff_sq(w3, w1),
                diff_sq(w2, w1) + diff_sq(w4, w3),
            ),
            Frame::X => (
                diff_sq(w1, w2) + diff_sq(w4, w3),
                diff_sq(w3, w2) + diff_sq(w4, w1),
                diff_sq(w1, w2) + diff_sq(w3, w4),
            ),
        };
        Command {
            thrust: self.thrust_coefficient * (w1 * w1 + w2 * w2 + w3 * w3 + w4 * w4),
            torque: Vec3::new(
                self.arm_thrust * roll,
                self.arm_thrust * pitch,
                self.drag_coefficient * yaw,
            ),
        }
    }

    /// The exact inverse of [`Mixer::forward`] on squared speeds, `(ω1², ω2², ω3², ω4²)` [rad²/s²], before any
    /// clipping (entries may be negative: the command is then not realisable). Plus frame:
    ///
    /// ```text
    /// ω1² = U/(4b) − τθ/(2lb) − τψ/(4d)      ω2² = U/(4b) − τφ/(2lb) + τψ/(4d)
    /// ω3² = U/(4b) + τθ/(2lb) − τψ/(4d)      ω4² = U/(4b) + τφ/(2lb) + τψ/(4d)
    /// ```
    ///
    /// X frame: `ωi² = U/(4b) + (±τφ ± τθ)/(4ab) ± τψ/(4d)` with the signs of the module's table.
    #[inline]
    pub fn unclipped_speed_squares(&self, command: &Command) -> [Real; 4] {
        let u = command.thrust * self.per_thrust;
        let tilt = self.tilt_squares(&command.torque);
        let yaw = command.torque.z * self.per_yaw_torque;
        core::array::from_fn(|i| u + tilt[i] + self.signs.yaw[i] * yaw)
    }

    /// The roll and pitch part of each rotor's squared speed.
    #[inline]
    fn tilt_squares(&self, torque: &Vec3) -> [Real; 4] {
        let roll = torque.x * self.per_tilt_torque;
        let pitch = torque.y * self.per_tilt_torque;
        core::array::from_fn(|i| self.signs.roll[i] * roll + self.signs.pitch[i] * pitch)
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
        let round_off = self.round_off();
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
        Allocation {
            speeds,
            realised: self.forward(&speeds),
            saturated,
        }
    }

    /// Squared speeds this close to a limit are at it: round-off, not saturation.
    #[inline]
    fn round_off(&self) -> Real {
        64.0 * Real::EPSILON * self.speed_max * self.speed_max
    }

    /// Allocation with priorities (module docs, SPEC §2.7): roll/pitch first, the collective thrust shifted
    /// (by at most [`THRUST_SHIFT`] of its range and [`THRUST_SHIFT_WEIGHT`] of the weight) to bring every
    /// rotor into its range, roll and pitch scaled down together if that is not enough; yaw last, into the
    /// room left. Never fails; a non-finite command
    /// gives NaN speeds (for the caller's finiteness check) and `saturated`.
    #[inline]
    pub fn allocate(&self, command: &Command) -> Allocation {
        let (squares, saturated) = self.allocated_squares(command);
        let speeds = squares.map(math::sqrt);
        Allocation {
            speeds,
            realised: self.forward(&speeds),
            saturated,
        }
    }

    /// What [`Mixer::allocate`] realises, `(U, τ)`, and whether it differs from `command`, without the rotor
    /// speeds (no square roots): for a controller that bounds its own command by the rotors.
    #[inline]
    pub fn realise(&self, command: &Command) -> (Command, bool) {
        let (squares, saturated) = self.allocated_squares(command);
        (self.forward_squares(&squares), saturated)
    }

    /// The forward map on squared speeds `(ω1², ω2², ω3², ω4²)` [rad²/s²]: `(U, τ)` as [`Mixer::forward`]
    /// gives it, for callers that hold squares (entries may be negative, as from
    /// [`Mixer::unclipped_speed_squares`], whose exact inverse it is).
    #[inline]
    pub fn forward_squares(&self, sq: &[Real; 4]) -> Command {
        let (roll, pitch) = match self.frame {
            Frame::Plus => (sq[3] - sq[1], sq[2] - sq[0]),
            Frame::X => (sq[0] - sq[1] - sq[2] + sq[3], sq[2] + sq[3] - sq[0] - sq[1]),
        };
        Command {
            thrust: self.thrust_coefficient * (sq[0] + sq[1] + sq[2] + sq[3]),
            torque: Vec3::new(
                self.arm_thrust * roll,
                self.arm_thrust * pitch,
                self.drag_coefficient
                    * (self.signs.yaw[0] * sq[0]
                        + self.signs.yaw[1] * sq[1]
                        + self.signs.yaw[2] * sq[2]
                        + self.signs.yaw[3] * sq[3]),
            ),
        }
    }

    /// The squared rotor speeds of the allocation with priorities, inside `[ω_min², ω_max²]`, and whether the
    /// command had to be cut.
    #[inline]
    fn allocated_squares(&self, command: &Command) -> ([Real; 4], bool) {
        let (lo, hi) = (
            self.speed_min * self.speed_min,
            self.speed_max * self.speed_max,
        );
        let finite = command.thrust.is_finite() && command.torque.iter().all(|v| v.is_finite());
        if !finite {
            return ([Real::NAN; 4], true);
        }
        let tol = self.round_off();
        let mut saturated = false;
        // 1–2. roll and pitch, scaled by the largest k ≤ 1 for which a collective within SHIFT of the request
        // fits every rotor: lo ≤ u' + k t_i ≤ hi with |u' − u| ≤ δ.
        let tilt = self.tilt_squares(&command.torque);
        let (tmin, tmax) = min_max(&tilt);
        let wanted = command.thrust * self.per_thrust;
        let delta = self.thrust_shift;
        // Each bound divides only when it binds (the common, unsaturated case divides nothing).
        let mut k: Real = 1.0;
        if tmax - tmin > hi - lo {
            k = k.min((hi - lo) / (tmax - tmin));
        }
        if -tmin > wanted + delta - lo {
            k = k.min((wanted + delta - lo) / -tmin);
        }
        if tmax > hi - wanted + delta {
            k = k.min((hi - wanted + delta) / tmax);
        }
        let k = k.max(0.0);
        if k < 1.0 - 1e-12 {
            saturated = true;
        }
        let tilt = tilt.map(|t| t * k);
        let (tmin, tmax) = (k * tmin, k * tmax);
        // the collective: the request, shifted by at most δ (and never outside the rotors' range)
        let lower = (wanted - delta).max(lo - tmin);
        let upper = (wanted + delta).min(hi - tmax);
        let collective = wanted.max(lower).min(upper);
        saturated |= math::abs(collective - wanted) > tol;
        // 3. yaw, clamped into the room each rotor has left.
        let base: [Real; 4] = core::array::from_fn(|i| collective + tilt[i]);
        let wanted_yaw = command.torque.z * self.per_yaw_torque;
        let (mut up, mut down) = (Real::INFINITY, Real::INFINITY);
        for (b, sign) in base.iter().zip(self.signs.yaw) {
            // sign · y must stay within [lo − b, hi − b].
            let (room_up, room_down) = if sign > 0.0 {
                (hi - b, b - lo)
            } else {
                (b - lo, hi - b)
            };
            up = up.min(room_up.max(0.0));
            down = down.min(room_down.max(0.0));
        }
        let yaw = wanted_yaw.max(-down).min(up);
        saturated |= math::abs(yaw - wanted_yaw) > tol;
        let squares: [Real; 4] =
            core::array::from_fn(|i| (base[i] + self.signs.yaw[i] * yaw).max(lo).min(hi));
        (squares, saturated)
    }

    /// What these rotors give at the collective thrust `thrust` \[N\] (see [`Authority`]).
    ///
    /// # Errors
    /// Naming `rotor_speed_max` (or `rotor_speed_min`) when `thrust` is not strictly inside the thrust range.
    pub fn authority(&self, thrust: Real) -> Result<Authority> {
        let (lo, hi) = (
            self.speed_min * self.speed_min,
            self.speed_max * self.speed_max,
        );
        let b4 = 4.0 * self.thrust_coefficient;
        let (thrust_min, thrust_max) = (b4 * lo, b4 * hi);
        if thrust_max <= thrust {
            return Err(Error::OutOfRange {
                name: "rotor_speed_max",
                value: self.speed_max,
                rule: "the rotors must lift more than the weight: 4 b rotor_speed_max^2 > m g",
            });
        }
        if thrust_min >= thrust {
            return Err(Error::OutOfRange {
                name: "rotor_speed_min",
                value: self.speed_min,
                rule: "the rotors must be able to lift less than the weight: 4 b rotor_speed_min^2 < m g",
            });
        }
        let hover = thrust * self.per_thrust;
        let delta = (hover - lo).min(hi - hover);
        let tilt = delta / self.per_tilt_torque;
        Ok(Authority {
            thrust_min,
            thrust_max,
            torque: Vec3::new(tilt, tilt, delta / self.per_yaw_torque),
        })
    }

    /// `Ω_r = ω1 − ω2 + ω3 − ω4` [rad/s]: the rotors' net speed about body `z` (counter-clockwise rotors
    /// positive), which times `Jr` is their angular momentum (the gyroscopic term).
    #[inline]
    pub fn residual_speed(speeds: &[Real; 4]) -> Real {
        speeds[0] - speeds[1] + speeds[2] - speeds[3]
    }

    /// The rotors' net speed about body `z`, counter-clockwise rotors positive, for this mixer's frame:
    /// [`Mixer::residual_speed`] on the plus frame (rotors 1 and 3 counter-clockwise), its negative on the X
    /// frame (rotors 1 and 3 clockwise, module docs).
    #[inline]
    pub fn rotor_momentum_speed(&self, speeds: &[Real; 4]) -> Real {
        match self.frame {
            Frame::Plus => Self::residual_speed(speeds),
            Frame::X => -Self::residual_speed(speeds),
        }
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

/// How far [`Mixer::allocate`] may shift the collective thrust to make room for roll and pitch, as a share of
/// the rotors' thrust range: an unbounded shift (the pure "air mode") turns a large torque demand into a climb
/// the position loop cannot stop (measured on the rigid body with a 30 % lighter vehicle: the collective sat at
/// half the range, twice the weight, for seconds). At most [`THRUST_SHIFT_WEIGHT`] of the weight as well.
pub const THRUST_SHIFT: Real = 0.1;

/// The largest collective shift of [`Mixer::allocate`] as a share of the weight `m g`. The shift is a vertical
/// acceleration the position loop did not ask for; [`THRUST_SHIFT`] of the range alone grows with the
/// thrust-to-weight ratio: a whole `g` on RotorPy's Hummingbird (T/W 10), where a raw 1 m step at 100 Hz with
/// the perfect-state gains then flew a ±25° attitude limit cycle for two seconds, each torque demand lifting
/// the collective to 1.2 `m g` while the position loop asked for 0.2 `m g` (0.8 m of climb, RMS after 2 s
/// 177 mm; bounded by the weight: 0.13 mm). 0.3 is the share the default vehicle (T/W 3) had, where the
/// bound of the range was measured (its results are unchanged); vehicles up to T/W ≈ 3 keep the range's.
pub const THRUST_SHIFT_WEIGHT: Real = 0.3;

/// The largest collective shift for `params` in squared rotor speed [rad²/s²] (see [`THRUST_SHIFT_WEIGHT`]).
fn shift_bound(params: &QuadrotorParams) -> Real {
    let range = params.rotor_speed_max * params.rotor_speed_max
        - params.rotor_speed_min * params.rotor_speed_min;
    let of_range = THRUST_SHIFT * range;
    let of_weight = THRUST_SHIFT_WEIGHT * params.hover_thrust() / (4.0 * params.thrust_coefficient);
    // ties (the default vehicle's T/W 3 exactly, up to round-off) keep the range's
    if of_weight < of_range * (1.0 - 1e-9) {
        of_weight
    } else {
        of_range
    }
}

fn min_max(v: &[Real; 4]) -> (Real, Real) {
    v.iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

#[cfg(test)]
#[allow(clippy::field_reassign_with_default)]
mod tests;

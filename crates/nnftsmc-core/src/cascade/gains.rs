//! The cascade's own gains ([`CascadeGains`]: the geometry's limits, the attitude-command differentiator, the
//! actuator awareness of SPEC §2.7), their keys, and `cascade_gains!`, which declares every cascade controller's
//! gains from its loops' (keys, `set`, `get` and `validate`).

use crate::error::{self, Error, Result};
use crate::gains::{self, GainTable};
use crate::observer::TanhGains;
use crate::{math, Real};

/// The cascade's own gains: the geometry's limits, the attitude-command differentiator and the actuator
/// awareness of SPEC §2.7. Every cascade controller's gains hold one (`NnNftsmcGains::cascade`, …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CascadeGains {
    /// Largest tilt of the commanded thrust vector \[rad\], in `(0, π/2)`.
    pub max_tilt: Real,
    /// Floor on `vz + g` as a fraction of `g`, in `(0, 1]` (keeps the thrust up and eq. 10 defined).
    pub min_lift: Real,
    /// Tanh tracking differentiator giving `φ̇_d, φ̈_d, θ̇_d, θ̈_d` from the commanded angles.
    pub attitude_filter: TanhGains,
    /// Bound every command by the nominal vehicle's authority and tell the observers what was realised
    /// ([`crate::cascade`]; off = the paper's law, which assumes any thrust and torque can be applied).
    pub actuator_limits: bool,
    /// With `actuator_limits`: the share of the highest collective thrust kept free for attitude control when
    /// the position loop's demand is bounded, in `[0, 1)`.
    pub thrust_headroom: Real,
    /// Tell the observers the command through the rotors' lag `τ_m` ([`crate::cascade`]; off = realised at
    /// once).
    pub motor_lag: bool,
    /// With `motor_lag`: the lead `g ≥ 1` that makes the modelled rotor response `g` times faster
    /// ([`crate::cascade`]; 1 = none).
    pub motor_lead: Real,
    /// The share `c ∈ [0, 1]` of the commanded-angle differentiator's ramp lag taken out of the attitude
    /// reference: the loop tracks `z1 + c T z2` with `T = a2 b2 / (a1 b1 R)`, the lag of the linearised filter
    /// behind a ramp (0 = its filtered angles, the paper's cascade; 1 = no lag behind a ramp, an overshoot
    /// after a step). The lead is off while the position demand is cut (lift, tilt or, with the actuator
    /// limits, thrust and allocation) and comes back over 0.5 s.
    pub attitude_reference_lead: Real,
    /// The pole `p` [1/s] of the [`ReferenceSmoother`](crate::observer::ReferenceSmoother) the position and
    /// yaw reference pass through before the loops see them (0 = the raw reference, the paper's cascade): each
    /// segment change of the reference (a jump of the position or of the rate) becomes a continuous
    /// transition with continuous acceleration, decaying with the triple pole `−p`, while a smooth reference
    /// passes unchanged.
    pub reference_smoothing: Real,
    /// The largest tilt \[rad\] the reference's own horizontal acceleration may add to (0 = none, the paper's
    /// cascade, `[0, π/2)`): with it, the horizontal demand is capped at `lift tan(max_tilt) + |a_d,xy|`
    /// (the error-driven part keeps the `max_tilt` cone, the trajectory's feedforward comes on top), and at
    /// `lift tan(reference_tilt)` — so an agile trajectory gets the vehicle's authority while a large error
    /// from hover is still corrected within `max_tilt`.
    pub reference_tilt: Real,
    /// Tilt in the measured heading (off = the reference's, the paper's eq. 10): `(φ_d, θ_d)` of eq. 10 are
    /// computed with the measured yaw `ψ` instead of `ψ_d`, so the commanded thrust vector `v + g e3` is
    /// realised whatever the heading error — when the yaw cannot follow its reference (a heading that turns
    /// faster than the yaw torque allows, or yaw torque given up to roll and pitch by the allocation) the
    /// heading lags while the position holds ("yaw last").
    pub measured_heading: bool,
    /// `R` [1/s] of a second differentiator, for the tilt the reference's own acceleration asks (eq. 9–10 with
    /// `v = ẍ_d`; 0 = none, the paper's cascade). With it [`CascadeGains::attitude_filter`] filters only the
    /// rest of the commanded tilt — the feedback's share, which carries the estimate's noise and may have to be
    /// slow — and this one the trajectory's share, which carries none and can be differentiated as fast as the
    /// rate allows. The attitude reference is the feedback share's filtered angle (with its reference lead)
    /// plus the trajectory's share as it is — unfiltered, since filtering it only delayed it —, its rate and
    /// its acceleration the two differentiators' sums.
    pub feedforward_filter: Real,
}

impl Default for CascadeGains {
    /// Tilt 35°, lift floor 0.2 g, differentiator `R = 60, a1 = a2 = 1, b1 = 2, b2 = 2` (bandwidth ≈ 85
    /// rad/s, damping ≈ 0.7); no actuator limits and no motor lag (the paper's law), headroom 0.2 for when
    /// the limits are switched on.
    fn default() -> Self {
        Self {
            max_tilt: 35.0 * math::PI / 180.0,
            min_lift: 0.2,
            attitude_filter: TanhGains {
                r: 60.0,
                ..TanhGains::default()
            },
            actuator_limits: false,
            thrust_headroom: 0.2,
            motor_lag: false,
            motor_lead: 1.0,
            attitude_reference_lead: 0.0,
            reference_smoothing: 0.0,
            reference_tilt: 0.0,
            measured_heading: false,
            feedforward_filter: 0.0,
        }
    }
}

impl CascadeGains {
    /// Checks the limits and the filter.
    ///
    /// # Errors
    /// [`Error`] naming `max_tilt` (outside `(0, π/2)`), `min_lift` (outside `(0, 1]`), `thrust_headroom`
    /// (outside `[0, 1)`), or a filter gain (`attitude_filter.r`, `.a1`, `.a2`, `.b1`, `.b2`).
    pub fn validate(&self) -> Result<()> {
        error::finite("max_tilt", self.max_tilt)?;
        if !(self.max_tilt > 0.0 && self.max_tilt < math::PI / 2.0) {
            return Err(Error::OutOfRange {
                name: "max_tilt",
                value: self.max_tilt,
                rule: "0 < max_tilt < pi/2",
            });
        }
        error::finite("min_lift", self.min_lift)?;
        if !(self.min_lift > 0.0 && self.min_lift <= 1.0) {
            return Err(Error::OutOfRange {
                name: "min_lift",
                value: self.min_lift,
                rule: "0 < min_lift <= 1",
            });
        }
        error::finite("attitude_reference_lead", self.attitude_reference_lead)?;
        if !(0.0..=1.0).contains(&self.attitude_reference_lead) {
            return Err(Error::OutOfRange {
                name: "attitude_reference_lead",
                value: self.attitude_reference_lead,
                rule: "0 <= attitude_reference_lead <= 1",
            });
        }
        error::non_negative("reference_smoothing", self.reference_smoothing)?;
        error::finite("reference_tilt", self.reference_tilt)?;
        if !(self.reference_tilt >= 0.0 && self.reference_tilt < math::PI / 2.0) {
            return Err(Error::OutOfRange {
                name: "reference_tilt",
                value: self.reference_tilt,
                rule: "0 <= reference_tilt < pi/2",
            });
        }
        error::non_negative("feedforward_filter", self.feedforward_filter)?;
        error::finite("motor_lead", self.motor_lead)?;
        if self.motor_lead < 1.0 {
            return Err(Error::OutOfRange {
                name: "motor_lead",
                value: self.motor_lead,
                rule: "motor_lead >= 1",
            });
        }
        error::finite("thrust_headroom", self.thrust_headroom)?;
        if !(self.thrust_headroom >= 0.0 && self.thrust_headroom < 1.0) {
            return Err(Error::OutOfRange {
                name: "thrust_headroom",
                value: self.thrust_headroom,
                rule: "0 <= thrust_headroom < 1",
            });
        }
        (self.attitude_filter.validate()).map_err(|e| e.within("attitude_filter.", CASCADE_KEYS))
    }
}

gains::tunable! {
    CascadeGains {
        "max_tilt" => max_tilt,
        "min_lift" => min_lift,
        "attitude_filter." => attitude_filter: TanhGains,
        "actuator_limits" => actuator_limits,
        "thrust_headroom" => thrust_headroom,
        "motor_lag" => motor_lag,
        "motor_lead" => motor_lead,
        "attitude_reference_lead" => attitude_reference_lead,
        "reference_smoothing" => reference_smoothing,
        "reference_tilt" => reference_tilt,
        "measured_heading" => measured_heading,
        "feedforward_filter" => feedforward_filter,
    }
}

/// The keys of [`CascadeGains`]; a cascade controller's gains hold them after its loops' keys (their tables
/// are built from this one by `gains::tunable!`, so they cannot drift).
pub const CASCADE_KEYS: &[&str] = <CascadeGains as GainTable>::KEYS;

/// Declares a cascade controller's gains `$gains`, a struct of `position` and `attitude` (the loops' `$loop`,
/// each with its own `validate`) and `cascade` ([`CascadeGains`]): its keys (`position.` and `attitude.` before
/// each of `$loop`'s keys, then [`CASCADE_KEYS`]) as the constant `$keys`, `set` and `get` (`gains::tunable!`),
/// and `validate` (documented by the attributes before `$gains`): the position loop's check, then the attitude
/// loop's, their errors named by the full key (`position.k1`, not `k1`), then [`CascadeGains::validate`].
macro_rules! cascade_gains {
    ($(#[$doc:meta])* $gains:ident, $loop:ty, $keys:ident) => {
        impl $gains {
            $(#[$doc])*
            pub fn validate(&self) -> $crate::error::Result<()> {
                (self.position.validate()).map_err(|e| e.within("position.", $keys))?;
                (self.attitude.validate()).map_err(|e| e.within("attitude.", $keys))?;
                self.cascade.validate()
            }
        }

        $crate::gains::tunable! {
            $gains {
                "position." => position: $loop,
                "attitude." => attitude: $loop,
                "" => cascade: $crate::cascade::CascadeGains,
            }
        }

        /// Every gain key: `position.` or `attitude.` and a per-loop key, then the cascade's keys.
        pub const $keys: &[&str] = <$gains as $crate::gains::GainTable>::KEYS;
    };
}
pub(crate) use cascade_gains;

//! The run record's layout, defined once: every [`Series`] a run can record from a [`Sample`] — its name,
//! width, unit, and the batch columns that hold its components — and the two selections that use them:
//! [`RECORD`], what one recorded run keeps (the arrays of Python's `SimulationResult`, in its order), and
//! [`BATCH`], whose components, flattened, are the rows of [`batch::COLUMNS`](crate::batch::COLUMNS).
//!
//! The binding only converts these (the arrays `simulate` returns, the compiled module's `RECORD` and
//! `TRAJECTORY_COLUMNS`); Python derives its lists from them. Adding a series is one variant here and its
//! line in each `match`.

use crate::sim::Sample;
use crate::{Real, State};

/// One quantity of a [`Sample`]: a scalar or a 3-vector, in the order of its axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Series {
    /// Time.
    Time,
    /// True position `(x, y, z)`.
    Position,
    /// True velocity.
    Velocity,
    /// True Euler angles `(φ, θ, ψ)`.
    Attitude,
    /// Their rates.
    AttitudeRate,
    /// The scenario's reference position (raw set-points for set-point scenarios).
    PositionRef,
    /// The controller's commanded `φ_d, θ_d` (eq. 10) and the reference's `ψ_d`.
    AttitudeRef,
    /// The reference's yaw `ψ_d`.
    YawRef,
    /// The position the controller was given (the smoothed set-points, or the reference itself).
    ControllerPositionRef,
    /// Collective thrust `U`.
    Thrust,
    /// Torques `(τφ, τθ, τψ)`.
    Torque,
    /// The commanded attitude `(φ_d, θ_d, ψ_d)` (eq. 10).
    AttitudeCommand,
    /// Whether the actuators saturated during the step (a flag: 1 or 0 as a real).
    Saturated,
    /// Virtual control `v` (eq. 7).
    VirtualControl,
    /// The disturbance on `(x, y, z)` applied over the step.
    DisturbanceLinear,
    /// The disturbance on `(φ, θ, ψ)` applied over the step.
    DisturbanceAngular,
    /// A term of the controller's position or attitude loop.
    Diagnostic(Loop, Term),
}

/// The loop a [`Series::Diagnostic`] comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Loop {
    /// The outer loop: position.
    Position,
    /// The inner loop: attitude.
    Attitude,
}

/// The recorded terms of a loop ([`LoopDiagnostics`](crate::controller::LoopDiagnostics)); zero for a term a
/// law does not have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Term {
    /// Sliding variable `s` (eq. 15) or the law's own surface.
    S,
    /// Neural-network estimate `D̂` (eq. 33).
    NnEstimate,
    /// Disturbance-observer estimate `d̂` (eq. 28).
    ObserverEstimate,
    /// Adaptive switching gain `η̂` (eq. 36) or the fixed gain.
    EtaHat,
}

/// What one recorded run keeps, in the order of Python's `SimulationResult` arrays, then its diagnostics.
pub const RECORD: [Series; 22] = {
    use Loop::{Attitude as A, Position as P};
    use Term::{EtaHat, NnEstimate, ObserverEstimate, S};
    [
        Series::Time,
        Series::Position,
        Series::Velocity,
        Series::Attitude,
        Series::AttitudeRate,
        Series::PositionRef,
        Series::AttitudeRef,
        Series::ControllerPositionRef,
        Series::Thrust,
        Series::Torque,
        Series::Saturated,
        Series::VirtualControl,
        Series::DisturbanceLinear,
        Series::DisturbanceAngular,
        Series::Diagnostic(P, S),
        Series::Diagnostic(P, NnEstimate),
        Series::Diagnostic(P, ObserverEstimate),
        Series::Diagnostic(P, EtaHat),
        Series::Diagnostic(A, S),
        Series::Diagnostic(A, NnEstimate),
        Series::Diagnostic(A, ObserverEstimate),
        Series::Diagnostic(A, EtaHat),
    ]
};

/// What a batch keeps of a sample, one row of [`batch::COLUMNS`](crate::batch::COLUMNS) (each series'
/// [`Series::columns`] in turn).
pub const BATCH: [Series; 11] = [
    Series::Time,
    Series::Position,
    Series::Velocity,
    Series::Attitude,
    Series::AttitudeRate,
    Series::PositionRef,
    Series::YawRef,
    Series::Thrust,
    Series::Torque,
    Series::AttitudeCommand,
    Series::Saturated,
];

impl Series {
    /// The series' name: the key of its array in `simulate`'s record.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Time => "t",
            Self::Position => State::KEYS[0],
            Self::Velocity => State::KEYS[1],
            Self::Attitude => State::KEYS[2],
            Self::AttitudeRate => State::KEYS[3],
            Self::PositionRef => "position_ref",
            Self::AttitudeRef => "attitude_ref",
            Self::YawRef => "yaw_ref",
            Self::ControllerPositionRef => "controller_position_ref",
            Self::Thrust => "thrust",
            Self::Torque => "torque",
            Self::AttitudeCommand => "attitude_command",
            Self::Saturated => "saturated",
            Self::VirtualControl => "virtual_control",
            Self::DisturbanceLinear => "disturbance_linear",
            Self::DisturbanceAngular => "disturbance_angular",
            Self::Diagnostic(Loop::Position, term) => match term {
                Term::S => "position.s",
                Term::NnEstimate => "position.nn_estimate",
                Term::ObserverEstimate => "position.observer_estimate",
                Term::EtaHat => "position.eta_hat",
            },
            Self::Diagnostic(Loop::Attitude, term) => match term {
                Term::S => "attitude.s",
                Term::NnEstimate => "attitude.nn_estimate",
                Term::ObserverEstimate => "attitude.observer_estimate",
                Term::EtaHat => "attitude.eta_hat",
            },
        }
    }

    /// Values per sample: 1 (a scalar, a `(n,)` array) or 3 (a vector, `(n, 3)`).
    pub const fn width(self) -> usize {
        match self {
            Self::Time | Self::YawRef | Self::Thrust | Self::Saturated => 1,
            _ => 3,
        }
    }

    /// Whether the series is a flag (recorded as a bool; 1 or 0 as a real).
    pub const fn is_flag(self) -> bool {
        matches!(self, Self::Saturated)
    }

    /// The unit of its values (`""` for a flag; a diagnostic's is its loop's: the position loop's in m and
    /// s, the attitude loop's in rad and s, `s` the law's own surface).
    pub const fn unit(self) -> &'static str {
        match self {
            Self::Time => "s",
            Self::Position | Self::PositionRef | Self::ControllerPositionRef => "m",
            Self::Velocity => "m/s",
            Self::Attitude | Self::AttitudeRef | Self::YawRef | Self::AttitudeCommand => "rad",
            Self::AttitudeRate => "rad/s",
            Self::Thrust => "N",
            Self::Torque => "N m",
            Self::Saturated => "",
            Self::VirtualControl => "m/s²",
            Self::DisturbanceLinear => "N or m/s² (the disturbance's kind)",
            Self::DisturbanceAngular => "N m or rad/s² (the disturbance's kind)",
            Self::Diagnostic(Loop::Position, Term::S) => "the position law's surface",
            Self::Diagnostic(Loop::Attitude, Term::S) => "the attitude law's surface",
            Self::Diagnostic(Loop::Position, _) => "m/s²",
            Self::Diagnostic(Loop::Attitude, _) => "rad/s²",
        }
    }

    /// The columns of [`batch::COLUMNS`](crate::batch::COLUMNS) that hold its components, one a component;
    /// empty when a batch does not keep it.
    pub const fn columns(self) -> &'static [&'static str] {
        match self {
            Self::Time => &["t"],
            Self::Position => &["x", "y", "z"],
            Self::Velocity => &["vx", "vy", "vz"],
            Self::Attitude => &["roll", "pitch", "yaw"],
            Self::AttitudeRate => &["roll_rate", "pitch_rate", "yaw_rate"],
            Self::PositionRef => &["x_ref", "y_ref", "z_ref"],
            Self::AttitudeRef => &["roll_cmd", "pitch_cmd", "yaw_ref"],
            Self::YawRef => &["yaw_ref"],
            Self::Thrust => &["thrust"],
            Self::Torque => &["torque_roll", "torque_pitch", "torque_yaw"],
            Self::AttitudeCommand => &["roll_cmd", "pitch_cmd", "yaw_cmd"],
            Self::Saturated => &["saturated"],
            Self::ControllerPositionRef
            | Self::VirtualControl
            | Self::DisturbanceLinear
            | Self::DisturbanceAngular
            | Self::Diagnostic(..) => &[],
        }
    }

    /// Its values in `sample`: the first [`Series::width`] of the three (the rest zero).
    #[inline(always)]
    pub fn values(self, sample: &Sample) -> [Real; 3] {
        let d = &sample.output.diagnostics;
        let scalar = |x: Real| [x, 0.0, 0.0];
        let v = match self {
            Self::Time => return scalar(sample.t),
            Self::YawRef => return scalar(sample.reference.yaw),
            Self::Thrust => return scalar(sample.output.command.thrust),
            Self::Saturated => return scalar(Real::from(u8::from(sample.saturated))),
            // φ_d, θ_d as the controller commanded them, ψ_d from the scenario's reference
            Self::AttitudeRef => {
                return [
                    d.attitude_command.x,
                    d.attitude_command.y,
                    sample.reference.yaw,
                ]
            }
            Self::Position => &sample.state.position,
            Self::Velocity => &sample.state.velocity,
            Self::Attitude => &sample.state.attitude,
            Self::AttitudeRate => &sample.state.attitude_rate,
            Self::PositionRef => &sample.reference.position,
            Self::ControllerPositionRef => &sample.controller_reference.position,
            Self::Torque => &sample.output.command.torque,
            Self::AttitudeCommand => &d.attitude_command,
            Self::VirtualControl => &d.virtual_control,
            Self::DisturbanceLinear => &sample.disturbance.linear,
            Self::DisturbanceAngular => &sample.disturbance.angular,
            Self::Diagnostic(l, term) => {
                let l = match l {
                    Loop::Position => &d.position,
                    Loop::Attitude => &d.attitude,
                };
                match term {
                    Term::S => &l.s,
                    Term::NnEstimate => &l.nn_estimate,
                    Term::ObserverEstimate => &l.observer_estimate,
                    Term::EtaHat => &l.eta_hat,
                }
            }
        };
        [v.x, v.y, v.z]
    }
}

/// Values in a row of `series`: the sum of their widths.
pub const fn width(series: &[Series]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < series.len() {
        n += series[i].width();
        i += 1;
    }
    n
}

/// Where series `i` of `series` starts in a row of them all, in values (`0` past the end).
pub const fn start<const N: usize>(series: &[Series; N], i: usize) -> usize {
    let mut at = 0;
    let mut j = 0;
    while j < i && i < N {
        at += series[j].width();
        j += 1;
    }
    at
}

/// `series[i]`, or `series[0]` past the end — for a `const` block in [`EachSeries::visit`], which must
/// evaluate for every index [`each`] instantiates, called or not.
pub const fn nth<const N: usize>(series: &[Series; N], i: usize) -> Series {
    if i < N {
        series[i]
    } else {
        series[0]
    }
}

/// Work done for each series of a constant list ([`RECORD`], [`BATCH`]) by [`each`], one index at a time:
/// in `visit::<I>` the series (`const { nth(&RECORD, I) }`) is a constant, so [`Series::values`] compiles to
/// a few loads. A plain loop over the list dispatches on each series at run time instead: recording a sample
/// took 72 ns that way against 26 ns this way (the hand-written code before: 25–33 ns), a batch row 76 ns
/// (measured on this VM, release build, medians under load).
pub trait EachSeries {
    /// The work for series `I`.
    fn visit<const I: usize>(&mut self);
}

/// `v.visit::<0>()`, …, `v.visit::<N − 1>()`, in order (`N ≤ 32`).
#[inline(always)]
pub fn each<const N: usize>(v: &mut impl EachSeries) {
    const { assert!(N <= 32) };
    macro_rules! visits {
        ($($i:literal)*) => { $( if $i < N { v.visit::<$i>(); } )* };
    }
    visits!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31);
}

/// The columns of `series` in turn: `N` must be [`width`]`(series)` and every series must have its
/// [`Series::columns`] (checked when the constant is built).
pub const fn columns<const N: usize>(series: &[Series]) -> [&'static str; N] {
    let mut out = [""; N];
    let mut k = 0;
    let mut i = 0;
    while i < series.len() {
        let c = series[i].columns();
        assert!(c.len() == series[i].width(), "a series without its columns");
        let mut j = 0;
        while j < c.len() {
            out[k] = c[j];
            k += 1;
            j += 1;
        }
        i += 1;
    }
    assert!(k == N, "N is not the series' width");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_widths_match_columns() {
        for (i, a) in RECORD.iter().enumerate() {
            assert!(RECORD[..i].iter().all(|b| b.name() != a.name()), "{a:?}");
            let c = a.columns();
            assert!(c.is_empty() || c.len() == a.width(), "{a:?}");
        }
        assert_eq!(width(&RECORD), 2 + 1 + 3 * 19);
    }
}

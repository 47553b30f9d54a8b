//! How the cascade drives the nominal vehicle's actuators (SPEC §2.7, the [`crate::cascade`] docs): the
//! bounds of what they can realise, the motor lead against the rotors' modelled lag, the allocation that
//! realises a command, and what the rotors delivered over the step just ended.

use super::CascadeGains;
use crate::error::Result;
use crate::mixer::Mixer;
use crate::motor_lag::MotorLag;
use crate::params::QuadrotorParams;
use crate::state::Command;
use crate::{math, Real};

/// The cascade's actuators: their bounds (with [`CascadeGains::actuator_limits`]) and the rotors' modelled
/// response (with [`CascadeGains::motor_lag`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Actuation {
    /// What the nominal vehicle can realise, when the limits are on.
    bounds: Option<Bounds>,
    /// The commands sent (after the allocation when the limits are on) and, when the observers see the motor
    /// lag, the rotors' modelled response to them.
    rotors: MotorLag,
    /// [`CascadeGains::motor_lead`] `g`.
    motor_lead: Real,
}

/// What the cascade knows of the nominal vehicle's actuators when [`CascadeGains::actuator_limits`] is on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    mixer: Mixer,
    /// Cap on the specific thrust `‖v + g e3‖` [m/s²]: the thrust range less the headroom, over `m0`.
    max_acceleration: Real,
    /// Floor on it from the lowest rotor speed [m/s²].
    min_acceleration: Real,
}

/// The lift `vz + g` of the position loop's demand and the cap on its horizontal part, after the actuators'
/// bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BoundedLift {
    /// `vz + g` within the thrust range [m/s²].
    pub(super) lift: Real,
    /// The cap on `‖(vx, vy)‖` [m/s²].
    pub(super) max_horizontal: Real,
    /// The lift is not the one asked for.
    pub(super) cut: bool,
}

/// The command as it leaves the cascade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sent {
    /// After the motor lead and, with the limits, the allocation.
    pub(super) command: Command,
    /// With the limits: whether the allocation could not realise the command (`None`: limits off).
    pub(super) saturated: Option<bool>,
}

impl Actuation {
    /// The actuation `gains` ask for on the `nominal` vehicle.
    ///
    /// # Errors
    /// With the actuator limits on, [`Mixer::authority`]'s (rotors that cannot carry the nominal weight,
    /// named `rotor_speed_max`). The caller validated `nominal` and `gains`.
    pub(super) fn new(nominal: &QuadrotorParams, gains: &CascadeGains) -> Result<Self> {
        let bounds = if gains.actuator_limits {
            let mixer = Mixer::from_validated(nominal);
            let authority = mixer.authority(nominal.hover_thrust())?;
            Some(Bounds {
                mixer,
                max_acceleration: authority.thrust_max * (1.0 - gains.thrust_headroom)
                    / nominal.mass,
                min_acceleration: authority.thrust_min / nominal.mass,
            })
        } else {
            None
        };
        Ok(Self {
            bounds,
            rotors: MotorLag::new(gains.motor_lag.then_some(nominal.motor_time_constant)),
            motor_lead: gains.motor_lead,
        })
    }

    /// Whether the attitude loop's observer is told the torque the rotors delivered (limits or lag on) rather
    /// than the law's last `G u`.
    #[inline]
    pub(super) fn delivers_torque(&self) -> bool {
        self.bounds.is_some() || self.rotors.modelled()
    }

    /// The command the rotors delivered over the `dt` [s] just ended (see [`MotorLag::delivered`]).
    #[inline]
    pub(super) fn delivered(&mut self, dt: Real) -> Command {
        self.rotors.delivered(dt)
    }

    /// With the limits, bounds the demand's lift `wanted = vz + g` (already at least `lift`, its floor) to
    /// the thrust range, and the horizontal cap `max_horizontal` to what that lift leaves sideways,
    /// `√(a_max² − lift²)` (vertical first). Without them, passes both through.
    #[inline]
    pub(super) fn bound_lift(&self, wanted: Real, lift: Real, max_horizontal: Real) -> BoundedLift {
        let Some(b) = &self.bounds else {
            return BoundedLift {
                lift,
                max_horizontal,
                cut: false,
            };
        };
        let lift = lift.max(b.min_acceleration).min(b.max_acceleration);
        BoundedLift {
            lift,
            max_horizontal: max_horizontal.min(math::sqrt(
                (b.max_acceleration * b.max_acceleration - lift * lift).max(0.0),
            )),
            cut: lift != wanted,
        }
    }

    /// Sends `command`: with the lag modelled and a lead `g > 1`, `c = x + g (d − x)` on the rotors' modelled
    /// state `x`; with the limits, what the allocation realises of it. On the first call (`first`) the rotors
    /// are taken to be delivering it already.
    #[inline]
    pub(super) fn send(&mut self, command: Command, first: bool) -> Sent {
        let mut command = command;
        if self.rotors.modelled() && self.motor_lead > 1.0 && !first {
            let (g, x) = (self.motor_lead, self.rotors.state());
            command = Command {
                thrust: x.thrust + g * (command.thrust - x.thrust),
                torque: x.torque + (command.torque - x.torque) * g,
            };
        }
        let mut saturated = None;
        if let Some(b) = &self.bounds {
            let (realised, cut) = b.mixer.realise(&command);
            command = realised;
            saturated = Some(cut);
        }
        self.rotors.send(command, first);
        Sent { command, saturated }
    }

    /// Forgets the commands sent.
    pub(super) fn reset(&mut self) {
        self.rotors.reset();
    }
}

//! Plant models behind one trait, so controllers and the simulation loop do not care which plant they fly.
//!
//! - [`euler::EulerPlant`] — the seed's Euler-angle model (SPEC §1.1), "paper".
//! - [`rigid_body::RigidBodyPlant`] — full 6-DOF model with quaternion attitude, rotor lag and saturation
//!   (SPEC §1.2), "rigid-body".
//!
//! Both hold the command over the step (zero-order hold) and integrate with classical RK4 ([`crate::rk4`]).
//! [`PlantModel`] names them (`"paper"`, `"rigid-body"`) and [`AnyPlant`] holds either behind [`Plant`] with
//! static dispatch, for callers (the binding, the CLI) that choose at run time.

pub mod euler;
pub mod rigid_body;

use crate::error::{Error, Result};
use crate::params::QuadrotorParams;
use crate::state::{Command, Disturbance, State};
use crate::uncertainty::Uncertainty;
use crate::Real;

pub use euler::EulerPlant;
pub use rigid_body::RigidBodyPlant;

/// A plant's right-hand-side coefficients, computed from its true parameters.
trait FromParams {
    fn from_params(p: &QuadrotorParams) -> Self;
}

/// What a plant flies besides its parameters: the uncertainty ([`crate::uncertainty`]) and the
/// right-hand-side coefficients `C` without and with the payload on board, with the rule for which set a
/// step uses.
#[derive(Debug, Clone, PartialEq)]
struct Truth<C> {
    uncertainty: Uncertainty,
    empty: C,
    loaded: C,
}

impl<C: FromParams + Copy> Truth<C> {
    /// No uncertainty: both sets are `params`' own.
    fn new(params: &QuadrotorParams) -> Self {
        let c = C::from_params(params);
        Self {
            uncertainty: Uncertainty::default(),
            empty: c,
            loaded: c,
        }
    }

    /// Flies `uncertainty` on `params`: the loaded set has the payload's mass fraction added (inertia
    /// unchanged).
    ///
    /// # Errors
    /// [`Error`] from [`Uncertainty::validate`], naming the field.
    fn fly(&mut self, params: &QuadrotorParams, uncertainty: Uncertainty) -> Result<()> {
        uncertainty.validate()?;
        self.loaded = C::from_params(
            &params.with_uncertainty(uncertainty.payload.mass_fraction, crate::Vec3::zeros())?,
        );
        self.uncertainty = uncertainty;
        Ok(())
    }

    /// The coefficients of a step starting at `t`.
    fn at(&self, t: Real) -> &C {
        if self.uncertainty.loaded(t) {
            &self.loaded
        } else {
            &self.empty
        }
    }
}

/// What one plant step reports besides the new state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInfo {
    /// True when the command could not be realised within the rotor limits during this step.
    pub saturated: bool,
}

/// A simulated quadrotor.
pub trait Plant {
    /// The true parameters the plant flies with (nominal × uncertainty).
    fn params(&self) -> &QuadrotorParams;
    /// Simulated time \[s\].
    fn time(&self) -> Real;
    /// The measured state (Euler angles and Euler-angle rates, whatever the plant's internal representation).
    fn state(&self) -> State;
    /// Puts the plant at `initial` with time 0 (rotors, where modelled, at hover speed).
    fn reset(&mut self, initial: &State);
    /// Advances by `dt` \[s\] with `command` and `disturbance` held over the step.
    ///
    /// `dt` must be positive and finite (checked in debug builds; the simulation loop validates it once).
    fn step(&mut self, command: &Command, disturbance: &Disturbance, dt: Real) -> StepInfo;
}

/// Which plant model to fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlantModel {
    /// [`EulerPlant`], the seed's Euler-angle model (SPEC §1.1), `"paper"`.
    #[default]
    Paper,
    /// [`RigidBodyPlant`], the 6-DOF quaternion model with rotor lag and saturation (SPEC §1.2),
    /// `"rigid-body"`.
    RigidBody,
}

impl PlantModel {
    /// Every model, in documentation order.
    pub const ALL: [PlantModel; 2] = [PlantModel::Paper, PlantModel::RigidBody];

    /// The model called `name` (`"paper"` or `"rigid-body"`, exactly).
    ///
    /// # Errors
    /// [`Error::Unknown`] with `name: "plant"` for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or(Error::Unknown { name: "plant" })
    }

    /// The model's name, as [`PlantModel::from_name`] accepts it.
    pub fn name(&self) -> &'static str {
        match self {
            PlantModel::Paper => "paper",
            PlantModel::RigidBody => "rigid-body",
        }
    }
}

/// Either plant, chosen at run time, behind [`Plant`] by static dispatch (no allocation).
#[derive(Debug, Clone, PartialEq)]
pub enum AnyPlant {
    /// The seed's Euler-angle model.
    Paper(EulerPlant),
    /// The 6-DOF rigid body.
    RigidBody(RigidBodyPlant),
}

impl AnyPlant {
    /// A `model` plant with the true parameters `params`, each model's defaults otherwise (gyroscopic term on,
    /// motor lag on).
    ///
    /// # Errors
    /// [`Error`] from [`QuadrotorParams::validate`], naming the offending field.
    pub fn new(model: PlantModel, params: QuadrotorParams) -> Result<Self> {
        Ok(match model {
            PlantModel::Paper => AnyPlant::Paper(EulerPlant::new(params)?),
            PlantModel::RigidBody => AnyPlant::RigidBody(RigidBodyPlant::new(params)?),
        })
    }

    /// The plant flying `uncertainty` inside its dynamics ([`crate::uncertainty`]).
    ///
    /// # Errors
    /// [`Error`] from [`Uncertainty::validate`], naming the field.
    pub fn with_uncertainty(self, uncertainty: Uncertainty) -> Result<Self> {
        Ok(match self {
            AnyPlant::Paper(p) => AnyPlant::Paper(p.with_uncertainty(uncertainty)?),
            AnyPlant::RigidBody(p) => AnyPlant::RigidBody(p.with_uncertainty(uncertainty)?),
        })
    }

    /// The uncertainty the plant flies.
    pub fn uncertainty(&self) -> &Uncertainty {
        match self {
            AnyPlant::Paper(p) => p.uncertainty(),
            AnyPlant::RigidBody(p) => p.uncertainty(),
        }
    }

    /// Which model this is.
    pub fn model(&self) -> PlantModel {
        match self {
            AnyPlant::Paper(_) => PlantModel::Paper,
            AnyPlant::RigidBody(_) => PlantModel::RigidBody,
        }
    }
}

impl From<EulerPlant> for AnyPlant {
    fn from(p: EulerPlant) -> Self {
        AnyPlant::Paper(p)
    }
}

impl From<RigidBodyPlant> for AnyPlant {
    fn from(p: RigidBodyPlant) -> Self {
        AnyPlant::RigidBody(p)
    }
}

impl Plant for AnyPlant {
    fn params(&self) -> &QuadrotorParams {
        match self {
            AnyPlant::Paper(p) => p.params(),
            AnyPlant::RigidBody(p) => p.params(),
        }
    }

    fn time(&self) -> Real {
        match self {
            AnyPlant::Paper(p) => p.time(),
            AnyPlant::RigidBody(p) => p.time(),
        }
    }

    fn state(&self) -> State {
        match self {
            AnyPlant::Paper(p) => p.state(),
            AnyPlant::RigidBody(p) => p.state(),
        }
    }

    fn reset(&mut self, initial: &State) {
        match self {
            AnyPlant::Paper(p) => p.reset(initial),
            AnyPlant::RigidBody(p) => p.reset(initial),
        }
    }

    #[inline]
    fn step(&mut self, command: &Command, disturbance: &Disturbance, dt: Real) -> StepInfo {
        match self {
            AnyPlant::Paper(p) => p.step(command, disturbance, dt),
            AnyPlant::RigidBody(p) => p.step(command, disturbance, dt),
        }
    }
}

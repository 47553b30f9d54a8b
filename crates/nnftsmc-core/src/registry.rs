//! Controllers by name: one enum over every law, so a comparison, a batch or a binding picks a controller
//! from data without boxing (the core never allocates).

use crate::controller::{ControlOutput, Controller};
use crate::error::{Error, Result};
use crate::flight::{self, FlightRule};
use crate::gains::Tunable;
use crate::noise::SensorNoise;
use crate::params::QuadrotorParams;
use crate::plant::PlantModel;
use crate::state::{Reference, State};
use crate::Real;

/// The table of laws: a row a kind, `Variant => "name", controller, gains`, then `defaults: fn` for a preset
/// whose defaults are not its gains' `Default` (`fn() -> gains`), and `flight: rule` for a kind with a flight
/// rule (`rule(params, rate_hz, sensing) -> Result<gains>`, a [`FlightRule`] or a preset's). Everything the
/// registry knows of a kind (its name, also the name its controller reports here) is generated from its row;
/// the `@` rules read the optional columns.
macro_rules! registry {
    (@has_rule) => { false };
    (@has_rule $rule:path) => { true };
    (@flight $variant:ident; $params:ident, $rate_hz:ident, $sensing:ident) => { None };
    (@flight $variant:ident $rule:path; $params:ident, $rate_hz:ident, $sensing:ident) => {
        Some($rule($params, $rate_hz, $sensing).map(AnyGains::$variant))
    };
    (@defaults $gains:ty) => { <$gains>::default() };
    (@defaults $gains:ty, $defaults:path) => { $defaults() };
    (@kinds $($variant:ident [$rule:path])*) => { &[$(ControllerKind::$variant),*] };
    (@names $first:literal [$first_rule:path] $($name:literal [$rule:path])*) => {
        concat!($first $(, ", ", $name)*)
    };
    ($(
        $variant:ident => $name:literal, $ctrl:ty, $gains:ty
        $(, defaults: $defaults:path)? $(, flight: $rule:path)?;
    )+) => {
        /// Every controller the crate has.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum ControllerKind {
            $(
                #[doc = concat!("`", $name, "`")]
                $variant,
            )+
        }

        impl ControllerKind {
            /// All kinds, in the order reports list them.
            pub const ALL: &'static [ControllerKind] = &[$(ControllerKind::$variant),+];

            /// The stable name.
            pub fn name(&self) -> &'static str {
                match self { $(ControllerKind::$variant => $name),+ }
            }

            /// The kind called `name`.
            ///
            /// # Errors
            /// [`Error::Unknown`] with `name: "controller"`.
            pub fn from_name(name: &str) -> Result<Self> {
                match name {
                    $($name => Ok(ControllerKind::$variant),)+
                    _ => Err(Error::Unknown { name: "controller" }),
                }
            }
        }

        /// The gains of any controller.
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum AnyGains {
            $(
                #[doc = concat!("Gains of `", $name, "`.")]
                $variant($gains),
            )+
        }

        impl AnyGains {
            /// The documented defaults of `kind`.
            pub fn default_for(kind: ControllerKind) -> Self {
                match kind {
                    $(ControllerKind::$variant => AnyGains::$variant(registry!(@defaults $gains $(, $defaults)?))),+
                }
            }

            /// Which controller these gains are for.
            pub fn kind(&self) -> ControllerKind {
                match self { $(AnyGains::$variant(_) => ControllerKind::$variant),+ }
            }

            /// Whether `kind` has a flight rule (a `flight` column in its row; it is in [`FLIGHT_RULED`]).
            pub const fn has_flight_rule(kind: ControllerKind) -> bool {
                match kind { $(ControllerKind::$variant => registry!(@has_rule $($rule)?)),+ }
            }

            /// `kind`'s flight rule for `params` at `rate_hz` with `sensing`; `None` for a kind without one.
            fn flight_rule(
                kind: ControllerKind,
                params: &QuadrotorParams,
                rate_hz: Real,
                sensing: &SensorNoise,
            ) -> Option<Result<Self>> {
                match kind {
                    $(ControllerKind::$variant => registry!(@flight $variant $($rule)?; params, rate_hz, sensing)),+
                }
            }
        }

        /// The kinds with a flight rule ([`AnyGains::for_vehicle_sensing`]), in the table's order: the one list
        /// the dispatch, its error, the bindings and the C ABI read.
        pub const FLIGHT_RULED: &[ControllerKind] = registry!(@kinds $($( $variant [$rule] )?)+);

        /// [`FLIGHT_RULED`]'s names, comma-separated (for messages).
        pub const FLIGHT_RULED_NAMES: &str = registry!(@names $($( $name [$rule] )?)+);

        /// The rule of the error for a kind without a flight rule.
        const NO_FLIGHT_RULE: &str = concat!("flight gains exist for ", registry!(@names $($( $name [$rule] )?)+));

        impl Tunable for AnyGains {
            fn keys(&self) -> &'static [&'static str] {
                match self { $(AnyGains::$variant(g) => g.keys()),+ }
            }
            fn set(&mut self, key: &str, value: &[Real]) -> Result<()> {
                match self { $(AnyGains::$variant(g) => g.set(key, value)),+ }
            }
            fn get(&self, key: &str, out: &mut [Real; 3]) -> Option<usize> {
                match self { $(AnyGains::$variant(g) => g.get(key, out)),+ }
            }
        }

        /// Any controller, dispatched statically.
        // The core never allocates, so the large variants cannot be boxed; a run holds one controller.
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone)]
        pub enum AnyController {
            $(
                #[doc = concat!("`", $name, "`")]
                $variant($ctrl),
            )+
        }

        impl AnyController {
            /// Builds the controller `gains` are for, from the nominal parameters.
            ///
            /// # Errors
            /// The controller's own validation error.
            pub fn new(nominal: &QuadrotorParams, gains: &AnyGains) -> Result<Self> {
                Ok(match gains { $(AnyGains::$variant(g) => AnyController::$variant(<$ctrl>::new(nominal, g)?)),+ })
            }

            /// Builds `kind` with its default gains.
            ///
            /// # Errors
            /// As [`AnyController::new`].
            pub fn with_defaults(nominal: &QuadrotorParams, kind: ControllerKind) -> Result<Self> {
                Self::new(nominal, &AnyGains::default_for(kind))
            }
        }

        impl Controller for AnyController {
            fn name(&self) -> &'static str {
                match self { $(AnyController::$variant(_) => $name),+ }
            }
            fn update(&mut self, t: Real, state: &State, reference: &Reference) -> ControlOutput {
                match self { $(AnyController::$variant(c) => c.update(t, state, reference)),+ }
            }
            fn reset(&mut self) {
                match self { $(AnyController::$variant(c) => c.reset()),+ }
            }
            fn set_saturated(&mut self, saturated: bool) {
                match self { $(AnyController::$variant(c) => c.set_saturated(saturated)),+ }
            }
        }
    };
}

registry! {
    NnNftsmc => "nn-nftsmc", crate::nn_nftsmc::NnNftsmc, crate::nn_nftsmc::NnNftsmcGains,
        flight: crate::nn_nftsmc::NnNftsmcGains::for_vehicle_sensing;
    NnNftsmcSt => "nn-nftsmc-st", crate::nn_nftsmc::NnNftsmc, crate::nn_nftsmc::NnNftsmcGains,
        defaults: crate::nn_nftsmc_st::defaults, flight: crate::nn_nftsmc_st::for_vehicle_sensing;
    Nftsmc => "nftsmc", crate::nftsmc::Nftsmc, crate::nftsmc::NftsmcGains,
        flight: crate::nftsmc::NftsmcGains::for_vehicle_sensing;
    Gftsmc => "gftsmc", crate::baselines::Gftsmc, crate::baselines::GftsmcGains,
        flight: crate::baselines::GftsmcGains::for_vehicle_sensing;
    Sosmc => "sosmc", crate::baselines::Sosmc, crate::baselines::SosmcGains;
    Pid => "pid", crate::baselines::Pid, crate::baselines::PidGains;
    Se3 => "se3", crate::baselines::Se3, crate::baselines::Se3Gains;
    Px4 => "px4", crate::baselines::Px4, crate::baselines::Px4Gains,
        flight: crate::baselines::Px4Gains::for_vehicle_sensing;
    Indi => "indi", crate::baselines::Indi, crate::baselines::IndiGains,
        flight: crate::baselines::IndiGains::for_vehicle_sensing;
}

impl AnyGains {
    /// Flight gains of `kind` for the vehicle `params` at `rate_hz` \[Hz\] with the expected state estimate
    /// `sensing`: the rule its row names ([`FlightRule`], the module docs of [`crate::flight`]); a rule that
    /// does not take the sensing (PX4's, INDI's) still checks it.
    ///
    /// # Errors
    /// [`Error`] naming `controller` for a kind without a flight rule (SOSMC, PID, SE(3): their defaults are
    /// their gains), a noise parameter of [`SensorNoise::validate`], or as the kind's [`FlightRule`].
    pub fn for_vehicle_sensing(
        kind: ControllerKind,
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        Self::flight_rule(kind, params, rate_hz, sensing).unwrap_or_else(|| {
            sensing.validate()?;
            Err(Error::Inconsistent {
                name: "controller",
                rule: NO_FLIGHT_RULE,
            })
        })
    }

    /// [`AnyGains::for_vehicle_sensing`] for the rule's default expected sensing
    /// ([`crate::noise::DEFAULT_PRESET`]).
    ///
    /// # Errors
    /// As [`AnyGains::for_vehicle_sensing`].
    pub fn for_vehicle(
        kind: ControllerKind,
        params: &QuadrotorParams,
        rate_hz: Real,
    ) -> Result<Self> {
        Self::for_vehicle_sensing(kind, params, rate_hz, &flight::default_sensing())
    }
}

/// Which gains a run starts from, before a user's own entries: the one rule `simulate`, `simulate_batch`,
/// `montecarlo`, the gym environment and the RotorPy adapter share (through the bindings, which only convert).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainSet {
    /// [`GainSet::Flight`] on the rigid-body plant for a kind with a flight rule, [`GainSet::Paper`]
    /// everywhere else ([`GainSet::resolve`]).
    Auto,
    /// The paper's tuned defaults ([`AnyGains::default_for`]), named `"default"`.
    Paper,
    /// The flight rule for the nominal vehicle, the control rate and the expected sensing
    /// ([`AnyGains::for_vehicle_sensing`]).
    Flight,
}

impl GainSet {
    /// Every set, as [`GainSet::from_name`] accepts them.
    pub const ALL: [GainSet; 3] = [GainSet::Auto, GainSet::Paper, GainSet::Flight];

    /// The stable name: `"auto"`, `"default"` (the paper's), `"flight"`.
    pub fn name(self) -> &'static str {
        match self {
            GainSet::Auto => "auto",
            GainSet::Paper => "default",
            GainSet::Flight => "flight",
        }
    }

    /// The set called `name`.
    ///
    /// # Errors
    /// [`Error::Unknown`] with `name: "gain_set"`.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .iter()
            .copied()
            .find(|s| s.name() == name)
            .ok_or(Error::Unknown { name: "gain_set" })
    }

    /// The set a run of `kind` on `plant` flies: [`GainSet::Auto`] decided, the others as they are.
    pub fn resolve(self, kind: ControllerKind, plant: PlantModel) -> GainSet {
        match self {
            GainSet::Auto if plant == PlantModel::RigidBody && AnyGains::has_flight_rule(kind) => {
                GainSet::Flight
            }
            GainSet::Auto => GainSet::Paper,
            other => other,
        }
    }
}

impl AnyGains {
    /// The gains a run of `kind` on `plant` starts from under `set` ([`GainSet`]), for the nominal vehicle
    /// `nominal` at the control rate `rate_hz` \[Hz\] with the expected state estimate `sensing`, and the
    /// set that decided them (never [`GainSet::Auto`]).
    ///
    /// # Errors
    /// As [`AnyGains::for_vehicle_sensing`] for [`GainSet::Flight`] (naming `controller` for a kind
    /// without a flight rule, `rate`, a vehicle or noise parameter); none for the paper's set.
    pub fn for_run(
        kind: ControllerKind,
        set: GainSet,
        plant: PlantModel,
        nominal: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<(Self, GainSet)> {
        let set = set.resolve(kind, plant);
        let gains = match set {
            GainSet::Flight => Self::for_vehicle_sensing(kind, nominal, rate_hz, sensing)?,
            _ => Self::default_for(kind),
        };
        Ok((gains, set))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::EulerPlant;
    use crate::sim::{run, SimConfig};

    #[test]
    fn names_round_trip_and_unknown_names_are_errors() {
        for &k in ControllerKind::ALL {
            assert_eq!(ControllerKind::from_name(k.name()).unwrap(), k);
            assert_eq!(AnyGains::default_for(k).kind(), k);
        }
        assert_eq!(
            ControllerKind::from_name("lqr").unwrap_err(),
            Error::Unknown { name: "controller" }
        );
    }

    #[test]
    fn every_controller_holds_hover_through_the_enum() {
        let params = QuadrotorParams::default();
        let mut scenario = crate::scenario::paper(1).unwrap();
        scenario.mass_error = 0.0;
        scenario.inertia_error = crate::Vec3::zeros();
        scenario.disturbance = Default::default();
        scenario.setpoint = false;
        scenario.initial.position = crate::Vec3::repeat(0.6);
        scenario.initial.attitude.z = 0.5;
        let config = SimConfig {
            duration: Some(2.0),
            ..SimConfig::default()
        };
        for &k in ControllerKind::ALL {
            let mut c = AnyController::with_defaults(&params, k).unwrap();
            assert_eq!(c.name(), k.name());
            let mut plant = EulerPlant::new(params).unwrap();
            let summary = run(&mut plant, &mut c, &scenario, &config, |_| {}).unwrap();
            assert_eq!(
                summary.status,
                crate::sim::Status::Completed,
                "{}",
                k.name()
            );
            assert!(
                summary.metrics.max_error.amax() < 1e-2,
                "{}: {:?}",
                k.name(),
                summary.metrics.max_error
            );
        }
    }

    #[test]
    fn every_controller_commands_hover_thrust_and_no_torque_at_rest_on_its_reference() {
        let p = QuadrotorParams::default();
        let hold = Reference::hold(crate::Vec3::new(1.0, 2.0, 3.0), 0.4);
        let s = State {
            position: hold.position,
            attitude: crate::Vec3::new(0.0, 0.0, 0.4),
            ..State::default()
        };
        for &k in ControllerKind::ALL {
            let mut c = AnyController::with_defaults(&p, k).unwrap();
            for step in 0..3 {
                let out = c.update(step as Real * 1e-3, &s, &hold);
                assert!(
                    (out.command.thrust - p.hover_thrust()).abs() < 1e-4,
                    "{}: {:?}",
                    k.name(),
                    out.command
                );
                assert!(
                    out.command.torque.amax() < 1e-6,
                    "{}: {:?}",
                    k.name(),
                    out.command.torque
                );
            }
        }
    }

    #[test]
    fn gains_are_tunable_through_the_enum() {
        let mut g = AnyGains::default_for(ControllerKind::NnNftsmc);
        g.set("position.k1", &[3.0]).unwrap();
        let mut out = [0.0; 3];
        assert_eq!(g.get("position.k1", &mut out), Some(3));
        assert_eq!(out, [3.0; 3]);
        assert_eq!(
            g.set("nope", &[1.0]).unwrap_err(),
            Error::Unknown { name: "gain" }
        );
    }

    #[test]
    fn gain_sets_name_round_trip_and_resolve_as_the_rule_says() {
        for s in GainSet::ALL {
            assert_eq!(GainSet::from_name(s.name()).unwrap(), s);
        }
        assert_eq!(
            GainSet::from_name("paper").unwrap_err(),
            Error::Unknown { name: "gain_set" }
        );
        for &k in ControllerKind::ALL {
            let ruled = AnyGains::has_flight_rule(k);
            let rigid = GainSet::Auto.resolve(k, PlantModel::RigidBody);
            assert_eq!(rigid == GainSet::Flight, ruled, "{}", k.name());
            assert_eq!(GainSet::Auto.resolve(k, PlantModel::Paper), GainSet::Paper);
            assert_eq!(
                GainSet::Flight.resolve(k, PlantModel::Paper),
                GainSet::Flight
            );
        }
    }

    #[test]
    fn for_run_builds_the_sets_and_refuses_flight_gains_without_a_rule() {
        let p = QuadrotorParams::default();
        let sensing = SensorNoise::none();
        for &k in ControllerKind::ALL {
            let (g, set) = AnyGains::for_run(
                k,
                GainSet::Paper,
                PlantModel::RigidBody,
                &p,
                100.0,
                &sensing,
            )
            .unwrap();
            assert_eq!((g, set), (AnyGains::default_for(k), GainSet::Paper));
            let flight =
                AnyGains::for_run(k, GainSet::Flight, PlantModel::Paper, &p, 100.0, &sensing);
            if AnyGains::has_flight_rule(k) {
                let expected = AnyGains::for_vehicle_sensing(k, &p, 100.0, &sensing).unwrap();
                assert_eq!(flight.unwrap(), (expected, GainSet::Flight));
            } else {
                assert_eq!(
                    flight.unwrap_err().parameter(),
                    "controller",
                    "{}",
                    k.name()
                );
            }
        }
        let bad = AnyGains::for_run(
            ControllerKind::NnNftsmc,
            GainSet::Auto,
            PlantModel::RigidBody,
            &p,
            -1.0,
            &sensing,
        );
        assert_eq!(bad.unwrap_err().parameter(), "rate");
    }

    #[test]
    fn the_flight_rules_error_names_exactly_the_ruled_kinds() {
        let p = QuadrotorParams::default();
        let Err(Error::Inconsistent { rule, .. }) =
            AnyGains::for_vehicle(ControllerKind::Pid, &p, 100.0)
        else {
            panic!("pid has no flight rule");
        };
        for &k in ControllerKind::ALL {
            let named = |text: &str| text.split([',', ' ']).any(|w| w == k.name());
            assert_eq!(
                named(rule),
                AnyGains::has_flight_rule(k),
                "{}: {rule}",
                k.name()
            );
            assert_eq!(named(FLIGHT_RULED_NAMES), AnyGains::has_flight_rule(k));
            assert_eq!(FLIGHT_RULED.contains(&k), AnyGains::has_flight_rule(k));
        }
    }
}

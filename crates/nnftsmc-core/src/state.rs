//! The quantities that cross between plant, controller and simulation: measured state, command, reference,
//! disturbance. Public arrays are in the orders given here: position `(x, y, z)` \[m\] in the world frame
//! (z up), attitude `(φ, θ, ψ)` \[rad\] (ZYX Euler angles: roll, pitch, yaw).

use crate::{Real, Vec3};

/// What a controller measures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Position `(x, y, z)` \[m\], world frame, z up.
    pub position: Vec3,
    /// Velocity `(ẋ, ẏ, ż)` [m/s], world frame.
    pub velocity: Vec3,
    /// Attitude `(φ, θ, ψ)` \[rad\], ZYX Euler angles.
    pub attitude: Vec3,
    /// Euler-angle rates `(φ̇, θ̇, ψ̇)` [rad/s] (not body rates: the seed's model is written in `η̇`).
    pub attitude_rate: Vec3,
}

impl State {
    /// The four vectors' names, in the struct's order: the keys of a state in the binding's dicts, of a
    /// scenario's `initial` table, of `simulate`'s record and of the sensor-noise channels, and the names
    /// [`validate`](Self::validate) gives.
    pub const KEYS: [&'static str; 4] = ["position", "velocity", "attitude", "attitude_rate"];

    /// The state from its four vectors, in the order of [`KEYS`](Self::KEYS).
    pub const fn from_vectors([position, velocity, attitude, attitude_rate]: [Vec3; 4]) -> Self {
        Self {
            position,
            velocity,
            attitude,
            attitude_rate,
        }
    }

    /// The four vectors, in the order of [`KEYS`](Self::KEYS).
    pub const fn vectors(&self) -> [&Vec3; 4] {
        [
            &self.position,
            &self.velocity,
            &self.attitude,
            &self.attitude_rate,
        ]
    }

    /// The four vectors, mutable, in the order of [`KEYS`](Self::KEYS).
    pub fn vectors_mut(&mut self) -> [&mut Vec3; 4] {
        [
            &mut self.position,
            &mut self.velocity,
            &mut self.attitude,
            &mut self.attitude_rate,
        ]
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.vectors()
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }

    /// Checks every component is finite.
    ///
    /// # Errors
    /// [`crate::Error::NotFinite`] naming the vector (one of [`KEYS`](Self::KEYS)).
    pub fn validate(&self) -> crate::Result<()> {
        Self::KEYS
            .iter()
            .zip(self.vectors())
            .try_for_each(|(&name, v)| crate::error::finite3(name, v))
    }
}

/// The command every controller sends: total thrust and body torques (the seed's `u, τφ, τθ, τψ`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Total thrust `U` \[N\] along the body z axis.
    pub thrust: Real,
    /// Torques `(τφ, τθ, τψ)` [N m].
    pub torque: Vec3,
}

impl Command {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.thrust.is_finite() && self.torque.iter().all(|x| x.is_finite())
    }
}

/// The desired trajectory at one instant, with the derivatives a tracking law needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// Desired position `(x_d, y_d, z_d)` \[m\].
    pub position: Vec3,
    /// Its first derivative [m/s].
    pub velocity: Vec3,
    /// Its second derivative [m/s²].
    pub acceleration: Vec3,
    /// Desired yaw `ψ_d` \[rad\].
    pub yaw: Real,
    /// `ψ̇_d` [rad/s].
    pub yaw_rate: Real,
    /// `ψ̈_d` [rad/s²].
    pub yaw_acceleration: Real,
}

impl Reference {
    /// The fields' names, in the struct's order: the keys of a reference in the binding's dicts.
    pub const KEYS: [&'static str; 6] = [
        "position",
        "velocity",
        "acceleration",
        "yaw",
        "yaw_rate",
        "yaw_acceleration",
    ];

    /// A set-point: position and yaw with zero derivatives.
    pub fn hold(position: Vec3, yaw: Real) -> Self {
        Self {
            position,
            yaw,
            ..Self::default()
        }
    }

    /// Checks every component is finite.
    ///
    /// # Errors
    /// [`crate::Error::NotFinite`] naming the field.
    pub fn validate(&self) -> crate::Result<()> {
        crate::error::finite3("reference.position", &self.position)?;
        crate::error::finite3("reference.velocity", &self.velocity)?;
        crate::error::finite3("reference.acceleration", &self.acceleration)?;
        crate::error::finite("reference.yaw", self.yaw)?;
        crate::error::finite("reference.yaw_rate", self.yaw_rate)?;
        crate::error::finite("reference.yaw_acceleration", self.yaw_acceleration)?;
        Ok(())
    }
}

/// How a [`Disturbance`] enters the plant (SPEC §3: sim 1 uses forces and torques, sims 2 and 3 accelerations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DisturbanceKind {
    /// `linear` in N (world frame), `angular` in N m (about the body axes): the plant divides by its true
    /// mass and inertia.
    #[default]
    Force,
    /// `linear` in m/s², `angular` in rad/s², added to the accelerations directly.
    Acceleration,
}

impl DisturbanceKind {
    /// Every kind, in order.
    pub const ALL: [Self; 2] = [Self::Force, Self::Acceleration];

    /// The kind's name in a scenario's layout and the binding: `"force"` or `"acceleration"`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Force => "force",
            Self::Acceleration => "acceleration",
        }
    }

    /// The kind of a [`name`](Self::name); `None` for any other string.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// An external disturbance at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance {
    /// Force or acceleration units, see [`DisturbanceKind`].
    pub kind: DisturbanceKind,
    /// On `(x, y, z)`.
    pub linear: Vec3,
    /// On `(φ, θ, ψ)`.
    pub angular: Vec3,
}

impl Disturbance {
    /// The fields' names, in the struct's order: the keys of a disturbance in the binding's dicts and of a
    /// scenario's `disturbance` table.
    pub const KEYS: [&'static str; 3] = ["kind", "linear", "angular"];

    /// No disturbance.
    pub fn none() -> Self {
        Self::default()
    }

    /// Checks every component is finite.
    ///
    /// # Errors
    /// [`crate::Error::NotFinite`] naming `disturbance`.
    pub fn validate(&self) -> crate::Result<()> {
        crate::error::finite3("disturbance", &self.linear)?;
        crate::error::finite3("disturbance", &self.angular)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disturbance_kinds_round_trip_through_their_names() {
        for kind in DisturbanceKind::ALL {
            assert_eq!(DisturbanceKind::from_name(kind.name()), Some(kind));
        }
        assert_eq!(DisturbanceKind::from_name("wind"), None);
    }

    #[test]
    fn a_states_vectors_are_its_keys_in_order() {
        let v = |k: Real| Vec3::new(k, k + 0.5, k + 0.25);
        let s = State::from_vectors([v(1.0), v(2.0), v(3.0), v(4.0)]);
        assert_eq!(s.position, v(1.0));
        assert_eq!(s.attitude_rate, v(4.0));
        assert_eq!(s.vectors().map(|x| *x), [v(1.0), v(2.0), v(3.0), v(4.0)]);
        for (i, name) in State::KEYS.into_iter().enumerate() {
            let mut bad = s;
            bad.vectors_mut()[i].y = Real::NAN;
            assert!(!bad.is_finite());
            assert_eq!(bad.validate().unwrap_err().parameter(), name);
        }
    }
}

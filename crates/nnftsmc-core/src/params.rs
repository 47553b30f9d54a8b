//! Quadrotor physical parameters (SPEC §1.4) and the uncertainty that turns nominal parameters into the true plant.
//!
//! Units: SI throughout — kg, m, kg m², N s², N m s², rad/s, s.

use crate::error::{self, Error, Result};
use crate::{math, Real, Vec3};

/// Standard gravity [m/s²].
pub const GRAVITY: Real = 9.81;

/// The named parameter sets of SPEC §1.4.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// Derafa/Bouabdallah set (the default; the seed's own Ref. \[24\] values could not be obtained).
    A,
    /// Labbadi 2020.
    B,
    /// Xiong/Zheng family (heavy frame, linear rotational drag, no rotor inertia).
    C,
}

/// Where the four rotors sit (see [`crate::mixer`] for the numbering).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frame {
    /// Rotors on the body axes, front/right/rear/left (the seed's and Bouabdallah's layout).
    #[default]
    Plus,
    /// Rotors on the diagonals, front-left/front-right/rear-right/rear-left (RotorPy's, most flight stacks').
    X,
}

impl Frame {
    /// `"plus"` or `"x"`.
    pub fn name(&self) -> &'static str {
        match self {
            Frame::Plus => "plus",
            Frame::X => "x",
        }
    }

    /// The frame called `name` (`"plus"` or `"x"`).
    ///
    /// # Errors
    /// [`Error::Unknown`] with `name: "frame"`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "plus" | "+" => Ok(Frame::Plus),
            "x" | "X" => Ok(Frame::X),
            _ => Err(Error::Unknown { name: "frame" }),
        }
    }
}

/// Physical parameters of a four-rotor vehicle (plus or X frame).
///
/// Plain data: construct it with [`QuadrotorParams::preset`] and change fields as needed; everything that
/// consumes parameters (plants, controllers) calls [`QuadrotorParams::validate`] once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadrotorParams {
    /// Mass `m` \[kg\].
    pub mass: Real,
    /// Principal moments of inertia `(Ix, Iy, Iz)` [kg m²].
    pub inertia: Vec3,
    /// Arm length `l` (rotor to centre) \[m\].
    pub arm_length: Real,
    /// Rotor layout (plus by default; the mixer and the allocation follow it).
    pub frame: Frame,
    /// Rotor inertia `Jr` [kg m²] (gyroscopic term).
    pub rotor_inertia: Real,
    /// Thrust coefficient `b`: rotor thrust `b ω²` [N s²].
    pub thrust_coefficient: Real,
    /// Drag (yaw moment) coefficient `d`: rotor reaction torque `d ω²` [N m s²].
    pub drag_coefficient: Real,
    /// Quadratic rotational friction `Kfa` per axis [N m s²]: torque `−Kfa η̇|η̇|`.
    pub angular_drag_quadratic: Vec3,
    /// Linear rotational friction per axis [N m s]: torque `−k η̇` (Set C; zero for A and B).
    pub angular_drag_linear: Vec3,
    /// Translational drag `Kft` per axis [N s/m]: force `−Kft ẋ`.
    pub translational_drag: Vec3,
    /// Gravity `g` [m/s²].
    pub gravity: Real,
    /// Motor time constant `τ_m` \[s\] (rigid-body plant only).
    pub motor_time_constant: Real,
    /// Lowest rotor speed [rad/s] (rigid-body plant only).
    pub rotor_speed_min: Real,
    /// Highest rotor speed [rad/s] (rigid-body plant only).
    pub rotor_speed_max: Real,
}

impl Default for QuadrotorParams {
    fn default() -> Self {
        Self::preset(Preset::A)
    }
}

impl QuadrotorParams {
    /// One of the named sets of SPEC §1.4. Rotor limits: `ω_min = 0`, `ω_max = √3 ω_hover` (total thrust
    /// three times the hover thrust), `τ_m = 0.02 s`. Set C gives no `b`, `d`: Set A's are used (recorded).
    pub fn preset(preset: Preset) -> Self {
        let (mass, ixy, iz, l, jr, kfa, kfa_lin, kft) = match preset {
            Preset::A => (
                0.486,
                3.8278e-3,
                7.6566e-3,
                0.25,
                2.8385e-5,
                Vec3::new(5.567e-4, 5.567e-4, 6.354e-4),
                Vec3::zeros(),
                Vec3::new(5.567e-4, 5.567e-4, 6.354e-4),
            ),
            Preset::B => (
                0.74,
                4.0e-3,
                8.4e-3,
                0.2,
                2.8385e-5,
                Vec3::repeat(5.567e-4),
                Vec3::zeros(),
                Vec3::repeat(5.567e-4),
            ),
            Preset::C => (
                2.0,
                1.25,
                2.5,
                0.2,
                0.0,
                Vec3::zeros(),
                Vec3::repeat(0.012),
                Vec3::repeat(0.01),
            ),
        };
        let b = 2.9842e-5;
        let mut p = Self {
            mass,
            inertia: Vec3::new(ixy, ixy, iz),
            arm_length: l,
            frame: Frame::Plus,
            rotor_inertia: jr,
            thrust_coefficient: b,
            drag_coefficient: 3.2320e-7,
            angular_drag_quadratic: kfa,
            angular_drag_linear: kfa_lin,
            translational_drag: kft,
            gravity: GRAVITY,
            motor_time_constant: 0.02,
            rotor_speed_min: 0.0,
            rotor_speed_max: 0.0,
        };
        p.rotor_speed_max = math::sqrt(3.0) * p.hover_rotor_speed();
        p
    }

    /// Rotor speed at which the four rotors carry the weight [rad/s]: `√(m g / 4b)`.
    pub fn hover_rotor_speed(&self) -> Real {
        math::sqrt(self.mass * self.gravity / (4.0 * self.thrust_coefficient))
    }

    /// Hover thrust `m g` \[N\].
    pub fn hover_thrust(&self) -> Real {
        self.mass * self.gravity
    }

    /// Checks every field once.
    ///
    /// # Errors
    /// [`Error`] naming the first field that is non-finite, non-positive where it must be positive
    /// (`mass`, `inertia`, `arm_length`, `thrust_coefficient`, `drag_coefficient`, `gravity`,
    /// `motor_time_constant`, `rotor_speed_max`), negative where it must be non-negative (`rotor_inertia`, drag
    /// coefficients, `rotor_speed_min`), or rotor limits in the wrong order.
    pub fn validate(&self) -> Result<()> {
        error::positive("mass", self.mass)?;
        error::positive3("inertia", &self.inertia)?;
        error::positive("arm_length", self.arm_length)?;
        error::non_negative("rotor_inertia", self.rotor_inertia)?;
        error::positive("thrust_coefficient", self.thrust_coefficient)?;
        error::positive("drag_coefficient", self.drag_coefficient)?;
        error::non_negative3("angular_drag_quadratic", &self.angular_drag_quadratic)?;
        error::non_negative3("angular_drag_linear", &self.angular_drag_linear)?;
        error::non_negative3("translational_drag", &self.translational_drag)?;
        error::positive("gravity", self.gravity)?;
        error::positive("motor_time_constant", self.motor_time_constant)?;
        error::non_negative("rotor_speed_min", self.rotor_speed_min)?;
        error::positive("rotor_speed_max", self.rotor_speed_max)?;
        if self.rotor_speed_min >= self.rotor_speed_max {
            return Err(Error::Inconsistent {
                name: "rotor_speed_min",
                rule: "rotor_speed_min must be below rotor_speed_max",
            });
        }
        Ok(())
    }

    /// The true plant's parameters from nominal ones: `m = m0 (1 + mass_error)`, `J = J0 (1 + inertia_error)`
    /// (the seed's `Δm = mass_error · m0`, `ΔJ = inertia_error · J0`, element-wise for the three axes).
    ///
    /// # Errors
    /// [`Error`] for non-finite errors, errors `≤ −1` (non-positive true mass or inertia), or invalid `self`.
    pub fn with_uncertainty(&self, mass_error: Real, inertia_error: Vec3) -> Result<Self> {
        self.validate()?;
        error::finite("mass_error", mass_error)?;
        error::finite3("inertia_error", &inertia_error)?;
        if mass_error <= -1.0 {
            return Err(Error::OutOfRange {
                name: "mass_error",
                value: mass_error,
                rule: "mass_error > -1",
            });
        }
        if let Some(&v) = inertia_error.iter().find(|&&v| v <= -1.0) {
            return Err(Error::OutOfRange {
                name: "inertia_error",
                value: v,
                rule: "inertia_error > -1",
            });
        }
        let mut p = *self;
        p.mass *= 1.0 + mass_error;
        p.inertia = self.inertia.component_mul(&inertia_error.add_scalar(1.0));
        Ok(p)
    }
}

#[cfg(test)]
#[allow(clippy::field_reassign_with_default)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_set_a_is_default() {
        for p in [Preset::A, Preset::B, Preset::C] {
            QuadrotorParams::preset(p).validate().unwrap();
        }
        assert_eq!(
            QuadrotorParams::default(),
            QuadrotorParams::preset(Preset::A)
        );
        let a = QuadrotorParams::default();
        // SPEC §1.4: ω_max = √3 ω_hover ≈ 346 rad/s for Set A.
        assert!(
            (a.rotor_speed_max - 346.0).abs() < 1.0,
            "{}",
            a.rotor_speed_max
        );
    }

    #[test]
    fn invalid_fields_are_named() {
        let mut p = QuadrotorParams::default();
        p.mass = 0.0;
        assert_eq!(p.validate().unwrap_err().parameter(), "mass");
        let mut p = QuadrotorParams::default();
        p.inertia.y = Real::NAN;
        assert_eq!(
            p.validate().unwrap_err(),
            Error::NotFinite { name: "inertia" }
        );
        let mut p = QuadrotorParams::default();
        p.rotor_speed_min = p.rotor_speed_max + 1.0;
        assert_eq!(p.validate().unwrap_err().parameter(), "rotor_speed_min");
        let mut p = QuadrotorParams::default();
        p.translational_drag.x = -1.0;
        assert_eq!(p.validate().unwrap_err().parameter(), "translational_drag");
    }

    #[test]
    fn uncertainty_scales_mass_and_inertia() {
        let p = QuadrotorParams::default();
        let t = p.with_uncertainty(0.15, Vec3::repeat(-0.15)).unwrap();
        assert!((t.mass - 0.486 * 1.15).abs() < 1e-6);
        assert!((t.inertia.z - 7.6566e-3 * 0.85).abs() < 1e-8);
        assert_eq!(
            p.with_uncertainty(-1.0, Vec3::zeros())
                .unwrap_err()
                .parameter(),
            "mass_error"
        );
        assert_eq!(
            p.with_uncertainty(0.0, Vec3::new(0.0, Real::INFINITY, 0.0))
                .unwrap_err()
                .parameter(),
            "inertia_error"
        );
    }
}

//! The nominal model the cascade inverts (seed eq. 7–10 with `m0, J0`), as pure functions: the loops' drifts
//! `F` (eq. 8–9), eq. 7 forward (the virtual control a thrust realises at an attitude) and eq. 9–10 inverted
//! (the thrust and tilt that realise a virtual control). The SOSMC baseline uses it too.

use crate::params::QuadrotorParams;
use crate::{math, Real, Vec3};

/// The nominal model: `m0, J0`, the drag and friction the loops' drifts `F` carry, and `g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NominalModel {
    pub(crate) mass: Real,
    pub(crate) inertia: Vec3,
    /// `Kft / m0` [1/s].
    drag_per_mass: Vec3,
    angular_drag_quadratic: Vec3,
    angular_drag_linear: Vec3,
    pub(crate) inv_inertia: Vec3,
    pub(crate) gravity: Real,
}

/// Eq. 9–10 (corrected, SPEC §2.5): what realises the specific thrust `v + g e3` in a heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ThrustAndTilt {
    /// `U = m0 ‖v + g e3‖` [N].
    pub(crate) thrust: Real,
    /// `φ_d = asin((vx sψ − vy cψ) / ‖v + g e3‖)` [rad].
    pub(crate) roll: Real,
    /// `θ_d = atan((vx cψ + vy sψ) / (vz + g))` [rad].
    pub(crate) pitch: Real,
}

impl NominalModel {
    /// The model of parameters the caller has validated ([`QuadrotorParams::validate`]).
    pub(crate) fn new(p: &QuadrotorParams) -> Self {
        Self {
            mass: p.mass,
            inertia: p.inertia,
            drag_per_mass: p.translational_drag / p.mass,
            angular_drag_quadratic: p.angular_drag_quadratic,
            angular_drag_linear: p.angular_drag_linear,
            inv_inertia: p.inertia.map(|v| 1.0 / v),
            gravity: p.gravity,
        }
    }

    /// Position loop's `F = −Kft ∘ ξ̇ / m0`.
    #[inline]
    pub(crate) fn position_drift(&self, velocity: &Vec3) -> Vec3 {
        -self.drag_per_mass.component_mul(velocity)
    }

    /// Attitude loop's `F = J0⁻¹ (−η̇ × J0 η̇ − τ_a)`.
    #[inline]
    pub(crate) fn attitude_drift(&self, rate: &Vec3) -> Vec3 {
        let gyro = -rate.cross(&self.inertia.component_mul(rate));
        let friction = self
            .angular_drag_quadratic
            .component_mul(&rate.component_mul(&rate.abs()))
            + self.angular_drag_linear.component_mul(rate);
        (gyro - friction).component_mul(&self.inv_inertia)
    }

    /// Eq. 9–10 for the specific thrust `a = v + g e3` (its lift `a.z = vz + g > 0`) in the heading whose sine
    /// and cosine are `sin_yaw`, `cos_yaw`.
    #[inline]
    pub(crate) fn thrust_and_tilt(&self, a: &Vec3, sin_yaw: Real, cos_yaw: Real) -> ThrustAndTilt {
        let norm = math::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
        ThrustAndTilt {
            thrust: self.mass * norm,
            roll: math::asin((a.x * sin_yaw - a.y * cos_yaw) / norm),
            pitch: math::atan((a.x * cos_yaw + a.y * sin_yaw) / a.z),
        }
    }

    /// Eq. 7 at the attitude `attitude` with thrust `thrust` and nominal mass: `R(η) e3 U/m0 − g e3`.
    #[inline]
    pub(crate) fn virtual_control(&self, attitude: &Vec3, thrust: Real) -> Vec3 {
        let (sf, cf) = math::sin_cos(attitude.x);
        let (st, ct) = math::sin_cos(attitude.y);
        let (sp, cp) = math::sin_cos(attitude.z);
        let a = thrust / self.mass;
        Vec3::new(
            (cf * st * cp + sf * sp) * a,
            (cf * st * sp - sf * cp) * a,
            cf * ct * a - self.gravity,
        )
    }
}

//! Geometry shared by the flight-stack baselines ([`super::Pid`], [`super::Se3`]): ZYX Euler-angle kinematics
//! (they work in body rates and rotation matrices while [`crate::state::State`] carries Euler angles
//! `η = (φ, θ, ψ)` and Euler-angle rates `η̇`) and the flight-stack limits on a commanded thrust vector.
//!
//! - `R(η) = Rz(ψ) Ry(θ) Rx(φ)` maps body to world coordinates; its third column
//!   `(cφ sθ cψ + sφ sψ, cφ sθ sψ − sφ cψ, cφ cθ)` is the thrust direction of the seed's eq. 4.
//! - Body rates from Euler-angle rates, `ω = W(η) η̇`, are the plant's
//!   [`body_rate_from_euler_rate`](crate::plant::rigid_body::body_rate_from_euler_rate).
//! - A desired body z axis `b3` and yaw `ψ_d` give the rotation `[b1 b2 b3]` with `b1 ∝ y_c × b3`,
//!   `y_c = (−sψ_d, cψ_d, 0)`, whose ZYX yaw is exactly `ψ_d` (Mellinger & Kumar 2011; PX4's
//!   `bodyzToAttitude`).

use crate::error::{self, Error};
use crate::{math, Real, Vec3};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion};

/// A 3×3 matrix of [`Real`].
pub type Mat3 = Matrix3<Real>;

/// `R(η) = Rz(ψ) Ry(θ) Rx(φ)` (body → world).
pub fn rotation(eta: &Vec3) -> Mat3 {
    let (sf, cf) = math::sin_cos(eta.x);
    let (st, ct) = math::sin_cos(eta.y);
    let (sp, cp) = math::sin_cos(eta.z);
    Mat3::new(
        cp * ct,
        cp * st * sf - sp * cf,
        cp * st * cf + sp * sf,
        sp * ct,
        sp * st * sf + cp * cf,
        sp * st * cf - cp * sf,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// The ZYX Euler angles `(φ, θ, ψ)` of a rotation matrix (`θ` in `[−π/2, π/2]`).
pub fn euler(r: &Mat3) -> Vec3 {
    Vec3::new(
        math::atan2(r[(2, 1)], r[(2, 2)]),
        math::asin(-r[(2, 0)]),
        math::atan2(r[(1, 0)], r[(0, 0)]),
    )
}

/// The rotation `[b1 b2 b3]` with body z axis `b3` (unit) and ZYX yaw `yaw`: `b1 = (y_c × b3)/‖y_c × b3‖`,
/// `b2 = b3 × b1`, `y_c = (−sψ, cψ, 0)`. Regular while `b3` is not horizontal (the tilt limit keeps it so).
pub fn attitude_from_body_z(b3: &Vec3, yaw: Real) -> Mat3 {
    let (sy, cy) = math::sin_cos(yaw);
    let y_c = Vec3::new(-sy, cy, 0.0);
    let x = y_c.cross(b3);
    let b1 = x / math::norm3(&x);
    let b2 = b3.cross(&b1);
    Mat3::from_columns(&[b1, b2, *b3])
}

/// The ZYX roll and pitch `(φ, θ)` that point the body z axis along the specific thrust `f` (`f_z > 0`) at
/// yaw `ψ` — eq. 10 (corrected, SPEC §2.5) with `v + g e3 = f`:
/// `φ = asin((f_x sψ − f_y cψ)/‖f‖)`, `θ = atan2(f_x cψ + f_y sψ, f_z)`.
pub fn roll_pitch_from_thrust(f: &Vec3, yaw: Real) -> (Real, Real) {
    let (sy, cy) = math::sin_cos(yaw);
    (
        math::asin((f.x * sy - f.y * cy) / math::norm3(f)),
        math::atan2(f.x * cy + f.y * sy, f.z),
    )
}

/// Limits on a commanded specific thrust `f = a + g e3` [m/s²] (thrust per unit nominal mass), as flight
/// stacks apply them: vertical component first, then the tilt, then the total.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustLimits {
    /// Least vertical specific thrust [m/s²] (> 0: keeps the body z axis up).
    pub min: Real,
    /// Largest total specific thrust [m/s²].
    pub max: Real,
    /// Largest tilt of `f` from the vertical [rad] (< π/2).
    pub max_tilt: Real,
}

impl ThrustLimits {
    /// The limits from gains that give `min` and `max` as multiples of the nominal weight `m0 g`
    /// (`thrust.min`, `thrust.max`): `min g` and `max g` in specific thrust, with `gravity` `g` [m/s²].
    pub fn of_weight(min: Real, max: Real, max_tilt: Real, gravity: Real) -> Self {
        Self {
            min: min * gravity,
            max: max * gravity,
            max_tilt,
        }
    }

    /// Clamps `f_z` to `[min, max]`, then shortens the horizontal part (direction kept) to within the tilt
    /// limit `|f_xy| ≤ f_z tan(max_tilt)` and the total limit `|f| ≤ max` (priority to altitude, as PX4).
    pub fn apply(&self, f: &Vec3) -> Vec3 {
        let fz = f.z.clamp(self.min, self.max);
        let xy = math::sqrt(f.x * f.x + f.y * f.y);
        let xy_max = (fz * math::tan(self.max_tilt))
            .min(math::sqrt((self.max * self.max - fz * fz).max(0.0)));
        let scale = if xy > xy_max { xy_max / xy } else { 1.0 };
        Vec3::new(f.x * scale, f.y * scale, fz)
    }
}

/// PX4's quaternion attitude error with roll and pitch ahead of yaw (`AttitudeControl::update`): the
/// reduced desired attitude `q_red` turns the current body z axis onto the desired one by the shortest
/// rotation (no yaw), the desired attitude is `q_red ⊗ q_yaw^w` with only the share `yaw_weight` of the
/// remaining rotation about z, and the error is `2 Im(q⁻¹ ⊗ q_d)` (canonical, `w ≥ 0`) in the body frame:
/// `2 sin(angle/2)` about the rotation axis. With `yaw_weight = 0` the error has no yaw part; with 1 it is
/// the full attitude error. PX4 divides the yaw gain by `yaw_weight`, so a small yaw error sees the full
/// gain while a large one cannot take torque from the tilt.
pub fn prioritised_attitude_error(
    q: &UnitQuaternion<Real>,
    qd: &UnitQuaternion<Real>,
    yaw_weight: Real,
) -> Vec3 {
    let e_z = q * Vec3::z();
    let e_z_d = qd * Vec3::z();
    // PX4 falls back to the full attitude when the two axes are opposite (no shortest rotation).
    let qd_red = match UnitQuaternion::rotation_between(&e_z, &e_z_d) {
        Some(r) if math::abs(r.i) <= 1.0 - 1e-5 && math::abs(r.j) <= 1.0 - 1e-5 => r * q,
        _ => *qd,
    };
    let mix = canonical(&(qd_red.inverse() * qd));
    let (w, z) = (mix.w.clamp(-1.0, 1.0), mix.k.clamp(-1.0, 1.0));
    let (s, c) = (
        math::sin(yaw_weight * math::asin(z)),
        math::cos(yaw_weight * math::acos(w)),
    );
    let yaw = UnitQuaternion::new_normalize(Quaternion::new(c, 0.0, 0.0, s));
    let qe = canonical(&(q.inverse() * (qd_red * yaw)));
    Vec3::new(qe.i, qe.j, qe.k) * 2.0
}

/// `q` or `−q`, whichever has `w ≥ 0` (the same rotation).
fn canonical(q: &UnitQuaternion<Real>) -> Quaternion<Real> {
    let q = q.into_inner();
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

/// The skew matrix `v̂` with `v̂ w = v × w` (the laws use `cross`; this checks [`vee_skew`]).
/// Checks the flight-stack limits shared by the PID and SE(3) baselines: `0 < max_tilt < π/2` and
/// `0 < thrust.min < 1 < thrust.max` (multiples of the hover thrust).
///
/// # Errors
/// [`crate::Error`] naming `max_tilt`, `thrust.min` or `thrust.max`.
pub fn validate_flight_limits(
    max_tilt: Real,
    thrust_min: Real,
    thrust_max: Real,
) -> crate::Result<()> {
    error::positive("max_tilt", max_tilt)?;
    if max_tilt >= math::PI / 2.0 {
        return Err(Error::OutOfRange {
            name: "max_tilt",
            value: max_tilt,
            rule: "0 < max_tilt < pi/2",
        });
    }
    error::positive("thrust.min", thrust_min)?;
    if thrust_min >= 1.0 {
        return Err(Error::OutOfRange {
            name: "thrust.min",
            value: thrust_min,
            rule: "thrust.min < 1 (a multiple of the hover thrust)",
        });
    }
    error::finite("thrust.max", thrust_max)?;
    if thrust_max <= 1.0 {
        return Err(Error::OutOfRange {
            name: "thrust.max",
            value: thrust_max,
            rule: "thrust.max > 1 (a multiple of the hover thrust)",
        });
    }
    Ok(())
}

/// Checks the yaw weight of [`prioritised_attitude_error`] as the PX4 and INDI baselines take it:
/// `0 < attitude.yaw_weight ≤ 1` (they divide the yaw gain by it).
///
/// # Errors
/// [`crate::Error`] naming `attitude.yaw_weight`.
pub fn validate_yaw_weight(yaw_weight: Real) -> crate::Result<()> {
    error::positive("attitude.yaw_weight", yaw_weight)?;
    if yaw_weight > 1.0 {
        return Err(Error::OutOfRange {
            name: "attitude.yaw_weight",
            value: yaw_weight,
            rule: "0 < attitude.yaw_weight <= 1",
        });
    }
    Ok(())
}

#[cfg(test)]
pub fn hat(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The inverse of [`hat`] on the skew part of `m`: `vee(m) = ½ (m − mᵀ)^∨`.
pub fn vee_skew(m: &Mat3) -> Vec3 {
    0.5 * Vec3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_round_trips_and_is_orthonormal() {
        let eta = Vec3::new(0.3, -0.4, 2.0);
        let r = rotation(&eta);
        assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-5);
        assert!((euler(&r) - eta).amax() < 1e-5);
    }

    #[test]
    fn plant_body_rates_match_the_rotation_derivative() {
        // math note: R^T Ṙ = ω̂, checked by a central difference along η(t) = η0 + t η̇.
        let eta = Vec3::new(0.2, 0.3, -0.5);
        let eta_dot = Vec3::new(0.7, -0.4, 1.1);
        let h: Real = if cfg!(feature = "f32") { 1e-3 } else { 1e-6 };
        let r_dot = (rotation(&(eta + eta_dot * h)) - rotation(&(eta - eta_dot * h))) / (2.0 * h);
        let omega = vee_skew(&(rotation(&eta).transpose() * r_dot));
        let tol: Real = if cfg!(feature = "f32") { 1e-2 } else { 1e-6 };
        let w = crate::plant::rigid_body::body_rate_from_euler_rate(&eta, &eta_dot);
        assert!((omega - w).amax() < tol);
    }

    #[test]
    fn attitude_from_body_z_keeps_axis_and_yaw() {
        let b3 = Vec3::new(0.2, -0.3, 0.9).normalize();
        let r = attitude_from_body_z(&b3, 0.7);
        assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-5);
        assert!((r.column(2) - b3).amax() < 1e-6);
        assert!((r.determinant() - 1.0).abs() < 1e-5);
        assert!((euler(&r).z - 0.7).abs() < 1e-5);
    }

    #[test]
    fn roll_pitch_realise_the_thrust_direction() {
        let f = Vec3::new(1.5, -2.0, 9.0);
        let yaw = 0.8;
        let (phi, theta) = roll_pitch_from_thrust(&f, yaw);
        let b3 = rotation(&Vec3::new(phi, theta, yaw)).column(2).into_owned();
        assert!((b3 - f / f.norm()).amax() < 1e-5);
    }

    #[test]
    fn thrust_limits_prioritise_altitude_then_tilt() {
        let lim = ThrustLimits {
            min: 1.0,
            max: 20.0,
            max_tilt: 0.5,
        };
        let inside = Vec3::new(1.0, -1.0, 10.0);
        assert_eq!(lim.apply(&inside), inside);
        let tilted = lim.apply(&Vec3::new(30.0, 40.0, 10.0));
        assert!((tilted.z - 10.0).abs() < 1e-6);
        let xy = (tilted.x * tilted.x + tilted.y * tilted.y).sqrt();
        assert!((xy - 10.0 * math::tan(0.5)).abs() < 1e-4);
        assert!((tilted.x / tilted.y - 0.75).abs() < 1e-5, "direction kept");
        let down = lim.apply(&Vec3::new(0.0, 0.0, -5.0));
        assert_eq!(down.z, 1.0);
        let total = lim.apply(&Vec3::new(100.0, 0.0, 19.0));
        assert!(total.norm() <= 20.0 + 1e-4);
    }

    #[test]
    fn roll_and_pitch_come_before_yaw() {
        use crate::plant::rigid_body::quaternion_from_euler;
        let q = quaternion_from_euler(&Vec3::zeros());
        // a large yaw error and a small roll error
        let qd = quaternion_from_euler(&Vec3::new(0.1, 0.0, 1.2));
        let tilt_only = prioritised_attitude_error(&q, &qd, 0.0);
        assert!(tilt_only.z.abs() < 1e-6, "{tilt_only:?}");
        // it turns the body z axis straight onto the desired one: 2 sin(0.05) about the axis e_z × e_z_d
        let axis = Vec3::z().cross(&(qd * Vec3::z())).normalize();
        assert!(
            (tilt_only - axis * 2.0 * math::sin(0.05)).amax() < 1e-5,
            "{tilt_only:?}"
        );
        // the full error with weight 1
        let full = prioritised_attitude_error(&q, &qd, 1.0);
        let qe = q.inverse() * qd;
        assert!((full - Vec3::new(qe.i, qe.j, qe.k) * 2.0).amax() < 1e-5);
        // a pure yaw error: only the weighted share of the yaw is asked for
        let yaw_only = quaternion_from_euler(&Vec3::new(0.0, 0.0, 1.2));
        let e = prioritised_attitude_error(&q, &yaw_only, 0.4);
        assert!(
            e.xy().amax() < 1e-6 && (e.z - 2.0 * math::sin(0.4 * 0.6)).abs() < 1e-5,
            "{e:?}"
        );
        // with the yaw weighted in, the tilt asked for is as large as without it (yaw takes none of it)
        let weighted = prioritised_attitude_error(&q, &qd, 0.4);
        assert!(
            (weighted.xy().norm() - tilt_only.xy().norm()).abs() < 1e-5,
            "{weighted:?}"
        );
        assert!(weighted.z > 0.0 && weighted.z < full.z);
    }

    #[test]
    fn hat_is_the_cross_product() {
        let (a, b) = (Vec3::new(1.0, -2.0, 0.5), Vec3::new(0.3, 0.1, -4.0));
        assert!((hat(&a) * b - a.cross(&b)).amax() < 1e-6);
        assert!((vee_skew(&hat(&a)) - a).amax() < 1e-6);
    }
}

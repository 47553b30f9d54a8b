//! Scalar functions for [`Real`], through `libm` so that `std` and `no_std` builds give identical bits.
//!
//! `sig^a(q) = |q|^a · sign(q)` is the seed's eq. 1; its derivative is `a |q|^(a−1) q̇` (eq. 2).

use crate::{Real, Vec3};

type M = libm::Libm<Real>;

/// π for [`Real`].
#[cfg(not(feature = "f32"))]
pub const PI: Real = core::f64::consts::PI;
/// π for [`Real`].
#[cfg(feature = "f32")]
pub const PI: Real = core::f32::consts::PI;

/// Square root.
#[inline]
pub fn sqrt(x: Real) -> Real {
    M::sqrt(x)
}
/// Sine.
#[inline]
pub fn sin(x: Real) -> Real {
    M::sin(x)
}
/// Cosine.
#[inline]
pub fn cos(x: Real) -> Real {
    M::cos(x)
}
/// `(sin x, cos x)` in one call (cheaper than the two apart).
#[inline]
pub fn sin_cos(x: Real) -> (Real, Real) {
    M::sincos(x)
}
/// Tangent.
#[inline]
pub fn tan(x: Real) -> Real {
    M::tan(x)
}
/// Hyperbolic tangent.
#[inline]
pub fn tanh(x: Real) -> Real {
    M::tanh(x)
}
/// Exponential.
#[inline]
pub fn exp(x: Real) -> Real {
    M::exp(x)
}
/// `x^y`.
#[inline]
pub fn powf(x: Real, y: Real) -> Real {
    M::pow(x, y)
}
/// Natural logarithm (`exp(a ln x)` is about twice as fast as `powf` for `x > 0`).
#[inline]
pub fn ln(x: Real) -> Real {
    M::log(x)
}
/// Four-quadrant arc tangent of `y / x`.
#[inline]
pub fn atan2(y: Real, x: Real) -> Real {
    M::atan2(y, x)
}
/// Arc tangent.
#[inline]
pub fn atan(x: Real) -> Real {
    M::atan(x)
}
/// Arc sine (the argument is clamped to `[−1, 1]` so round-off never yields NaN).
#[inline]
pub fn asin(x: Real) -> Real {
    M::asin(x.clamp(-1.0, 1.0))
}
/// Absolute value.
#[inline]
pub fn abs(x: Real) -> Real {
    M::fabs(x)
}

/// `sign(q)` with `sign(0) = 0` (the convention of sliding-mode control, unlike `f64::signum`).
#[inline]
pub fn sign(q: Real) -> Real {
    if q > 0.0 {
        1.0
    } else if q < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `sig^a(q) = |q|^a sign(q)` (seed eq. 1).
#[inline]
pub fn sig(q: Real, a: Real) -> Real {
    powf(abs(q), a) * sign(q)
}

/// `|q|^a` for `a` that may be negative, with `0^a` for `a < 0` taken as 0 (the singular branch is never used
/// by the nonsingular surface; callers that need a guard say so).
#[inline]
pub fn abs_pow(q: Real, a: Real) -> Real {
    let m = abs(q);
    if m == 0.0 {
        if a == 0.0 {
            1.0
        } else {
            0.0
        }
    } else {
        powf(m, a)
    }
}

/// Element-wise `sig^a`.
#[inline]
pub fn sig3(q: &Vec3, a: Real) -> Vec3 {
    q.map(|x| sig(x, a))
}

/// Element-wise `sign`.
#[inline]
pub fn sign3(q: &Vec3) -> Vec3 {
    q.map(sign)
}

/// Element-wise `|q|^a` (see [`abs_pow`]).
#[inline]
pub fn abs_pow3(q: &Vec3, a: Real) -> Vec3 {
    q.map(|x| abs_pow(x, a))
}

/// Euclidean norm of a 3-vector.
#[inline]
pub fn norm3(q: &Vec3) -> Real {
    sqrt(q.dot(q))
}

/// Wraps an angle to `(−π, π]`.
#[inline]
pub fn wrap_angle(a: Real) -> Real {
    atan2(sin(a), cos(a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_is_odd_and_matches_power() {
        assert_eq!(sig(0.0, 1.5), 0.0);
        assert!((sig(4.0, 0.5) - 2.0).abs() < 1e-6);
        assert!((sig(-4.0, 0.5) + 2.0).abs() < 1e-6);
        assert_eq!(sign(-0.0), 0.0);
    }

    #[test]
    fn sin_cos_matches_the_pair() {
        for &x in &[-3.0, -0.2, 0.0, 0.7, 2.5] {
            let (s, c) = sin_cos(x);
            assert!((s - sin(x)).abs() < 1e-6 && (c - cos(x)).abs() < 1e-6);
        }
    }

    #[test]
    fn asin_clamps_round_off() {
        assert!((asin(1.0 + 1e-7) - PI / 2.0).abs() < 1e-6);
    }

    #[test]
    fn abs_pow_handles_zero() {
        assert_eq!(abs_pow(0.0, -0.5), 0.0);
        assert_eq!(abs_pow(0.0, 0.0), 1.0);
        assert!((abs_pow(-8.0, 1.0 / 3.0) - 2.0).abs() < 1e-5);
    }
}

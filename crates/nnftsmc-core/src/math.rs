//! Scalar functions for [`Real`], written in plain Rust so that `std` and `no_std` builds give identical bits.
//!
//! `sig^a(q) = |q|^a · sign(q)` is the seed's eq. 1; its derivative is `a |q|^(a−1) q̇` (eq. 2).
//!
//! **Policy.** Nothing here calls the platform's maths library (`std`'s `f64::exp` and friends call the C
//! library, whose bits vary between systems and versions): every function is either the `libm` crate's
//! (a Rust port of musl/FreeBSD, the same everywhere) or, for the two the controllers call most in `f64`,
//! [`exp`] and [`tanh`], our own table-and-polynomial kernel below (no FMA, no reassociation, so the
//! same bits on every platform, with `std` or without). The kernels are several times faster than `libm`'s
//! (which divides, and is never inlined) and at least as accurate: [`exp`] is within 0.52 ulp of the exact
//! value (`libm`'s: < 1 ulp), [`tanh`] within 2 ulp (as `libm`'s); arguments outside the kernels' ranges (and
//! NaN, ±∞) go to `libm`. With the `f32` feature every function is `libm`'s.

use crate::{Real, Vec3};

type M = libm::Libm<Real>;

/// π for [`Real`].
#[cfg(not(feature = "f32"))]
pub const PI: Real = core::f64::consts::PI;
/// π for [`Real`].
#[cfg(feature = "f32")]
pub const PI: Real = core::f32::consts::PI;
/// `1/√2` for [`Real`].
#[cfg(not(feature = "f32"))]
pub const FRAC_1_SQRT_2: Real = core::f64::consts::FRAC_1_SQRT_2;
/// `1/√2` for [`Real`].
#[cfg(feature = "f32")]
pub const FRAC_1_SQRT_2: Real = core::f32::consts::FRAC_1_SQRT_2;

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
/// Arc cosine.
#[inline]
pub fn acos(x: Real) -> Real {
    M::acos(x)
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
/// Hyperbolic tangent (in `f64`, the kernel of the module's policy: < 2 ulp).
#[inline]
pub fn tanh(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        kernel::tanh(x)
    }
    #[cfg(feature = "f32")]
    {
        M::tanh(x)
    }
}
/// Exponential (in `f64`, the kernel of the module's policy: ≤ 0.52 ulp).
#[inline]
pub fn exp(x: Real) -> Real {
    #[cfg(not(feature = "f32"))]
    {
        kernel::exp(x)
    }
    #[cfg(feature = "f32")]
    {
        M::exp(x)
    }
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

/// An angle difference the short way round: `a` itself within `[−π, π]` (to the last bit: [`wrap_angle`]'s
/// `atan2(sin, cos)` would round it), [`wrap_angle`]`(a)` beyond.
#[inline]
pub fn shortest_angle(a: Real) -> Real {
    if abs(a) > PI {
        wrap_angle(a)
    } else {
        a
    }
}

/// `f64` kernels of [`exp`] and [`tanh`] (see the module's policy).
///
/// Math note — exp: `x = (64k' + j) ln2/64 + r` with `k = 64k' + j = round(64x/ln2)` and `|r| ≤ ln2/128`,
/// so `e^x = 2^k' · 2^(j/64) · e^r`. `2^(j/64)` comes from a table as a head and a tail (`T_hi + T_lo`, 106
/// bits, computed with 60-digit decimals), `e^r − 1 = p(r)` is Taylor to degree 6 (truncation
/// `r^7/7! < 2^-60`), and the sum `T_hi + (T_lo + T_hi p)` rounds once at the end: error ≤ 0.5 ulp + a few
/// hundredths. `ln2/64` is split Cody–Waite style (`LN2_HI` has 16 trailing zero bits, so `k LN2_HI` is exact
/// for `|k| < 2^17`, i.e. `|x| < 1400`), and the scaling by `2^k'` is exact in the range kept here
/// (`|x| ≤ 707`: the result stays a normal number).
///
/// tanh (odd, computed on `a = |x|`): for `a < 1/8`, Taylor to degree 15 (the next term is `< 2^-58 a`); for
/// `1/8 ≤ a < 22`, from `E = e^(2a) − 1` by the same reduction — `2^k' T_hi − 1` is exact for `k' ≥ 0` (the
/// difference of a 53-bit number and 1 that fits 53 bits), so `E` loses nothing to cancellation — as
/// `E/(E + 2)` up to `ln(3)/2` and `1 − 2/(E + 2)` above; beyond 22, `tanh = ±1` to the last bit and `libm`
/// answers (as for NaN).
#[cfg(not(feature = "f32"))]
mod kernel {
    use super::M;

    /// `2^(j/64)` for `j = 0 … 63` as `[head, tail]` bit patterns.
    static EXP2_64: [[u64; 2]; 64] = [
        [0x3ff0000000000000, 0x0000000000000000],
        [0x3ff02c9a3e778061, 0xbc719083535b085d],
        [0x3ff059b0d3158574, 0x3c8d73e2a475b465],
        [0x3ff0874518759bc8, 0x3c6186be4bb284ff],
        [0x3ff0b5586cf9890f, 0x3c98a62e4adc610b],
        [0x3ff0e3ec32d3d1a2, 0x3c403a1727c57b53],
        [0x3ff11301d0125b51, 0xbc96c51039449b3a],
        [0x3ff1429aaea92de0, 0xbc932fbf9af1369e],
        [0x3ff172b83c7d517b, 0xbc819041b9d78a76],
        [0x3ff1a35beb6fcb75, 0x3c8e5b4c7b4968e4],
        [0x3ff1d4873168b9aa, 0x3c9e016e00a2643c],
        [0x3ff2063b88628cd6, 0x3c8dc775814a8495],
        [0x3ff2387a6e756238, 0x3c99b07eb6c70573],
        [0x3ff26b4565e27cdd, 0x3c82bd339940e9d9],
        [0x3ff29e9df51fdee1, 0x3c8612e8afad1255],
        [0x3ff2d285a6e4030b, 0x3c90024754db41d5],
        [0x3ff306fe0a31b715, 0x3c86f46ad23182e4],
        [0x3ff33c08b26416ff, 0x3c932721843659a6],
        [0x3ff371a7373aa9cb, 0xbc963aeabf42eae2],
        [0x3ff3a7db34e59ff7, 0xbc75e436d661f5e3],
        [0x3ff3dea64c123422, 0x3c8ada0911f09ebc],
        [0x3ff4160a21f72e2a, 0xbc5ef3691c309278],
        [0x3ff44e086061892d, 0x3c489b7a04ef80d0],
        [0x3ff486a2b5c13cd0, 0x3c73c1a3b69062f0],
        [0x3ff4bfdad5362a27, 0x3c7d4397afec42e2],
        [0x3ff4f9b2769d2ca7, 0xbc94b309d25957e3],
        [0x3ff5342b569d4f82, 0xbc807abe1db13cad],
        [0x3ff56f4736b527da, 0x3c99bb2c011d93ad],
        [0x3ff5ab07dd485429, 0x3c96324c054647ad],
        [0x3ff5e76f15ad2148, 0x3c9ba6f93080e65e],
        [0x3ff6247eb03a5585, 0xbc9383c17e40b497],
        [0x3ff6623882552225, 0xbc9bb60987591c34],
        [0x3ff6a09e667f3bcd, 0xbc9bdd3413b26456],
        [0x3ff6dfb23c651a2f, 0xbc6bbe3a683c88ab],
        [0x3ff71f75e8ec5f74, 0xbc816e4786887a99],
        [0x3ff75feb564267c9, 0xbc90245957316dd3],
        [0x3ff7a11473eb0187, 0xbc841577ee04992f],
        [0x3ff7e2f336cf4e62, 0x3c705d02ba15797e],
        [0x3ff82589994cce13, 0xbc9d4c1dd41532d8],
        [0x3ff868d99b4492ed, 0xbc9fc6f89bd4f6ba],
        [0x3ff8ace5422aa0db, 0x3c96e9f156864b27],
        [0x3ff8f1ae99157736, 0x3c85cc13a2e3976c],
        [0x3ff93737b0cdc5e5, 0xbc675fc781b57ebc],
        [0x3ff97d829fde4e50, 0xbc9d185b7c1b85d1],
        [0x3ff9c49182a3f090, 0x3c7c7c46b071f2be],
        [0x3ffa0c667b5de565, 0xbc9359495d1cd533],
        [0x3ffa5503b23e255d, 0xbc9d2f6edb8d41e1],
        [0x3ffa9e6b5579fdbf, 0x3c90fac90ef7fd31],
        [0x3ffae89f995ad3ad, 0x3c97a1cd345dcc81],
        [0x3ffb33a2b84f15fb, 0xbc62805e3084d708],
        [0x3ffb7f76f2fb5e47, 0xbc75584f7e54ac3b],
        [0x3ffbcc1e904bc1d2, 0x3c823dd07a2d9e84],
        [0x3ffc199bdd85529c, 0x3c811065895048dd],
        [0x3ffc67f12e57d14b, 0x3c92884dff483cad],
        [0x3ffcb720dcef9069, 0x3c7503cbd1e949db],
        [0x3ffd072d4a07897c, 0xbc9cbc3743797a9c],
        [0x3ffd5818dcfba487, 0x3c82ed02d75b3707],
        [0x3ffda9e603db3285, 0x3c9c2300696db532],
        [0x3ffdfc97337b9b5f, 0xbc91a5cd4f184b5c],
        [0x3ffe502ee78b3ff6, 0x3c839e8980a9cc8f],
        [0x3ffea4afa2a490da, 0xbc9e9c23179c2893],
        [0x3ffefa1bee615a27, 0x3c9dc7f486a4b6b0],
        [0x3fff50765b6e4540, 0x3c99d3e12dd8a18b],
        [0x3fffa7c1819e90d8, 0x3c874853f3a5931e],
    ];
    /// `64 / ln 2`.
    const INV_LN2_64: f64 = 92.33248261689366;
    /// `ln 2 / 64`, head (`0x1.62e42fefa0000p-7`) and tail.
    const LN2_64_HI: f64 = f64::from_bits(0x3f862e42fefa0000);
    const LN2_64_LO: f64 = f64::from_bits(0x3d1cf79abc9e3b3a);
    /// `1.5 · 2^52`: adding and subtracting it rounds to the nearest integer.
    const SHIFT: f64 = 6_755_399_441_055_744.0;

    /// `(k', T_hi, T_lo, p)` with `x = k ln2/64 + r`, `k = 64k' + j`, `2^(j/64) ≈ T_hi + T_lo`,
    /// `p = e^r − 1`.
    #[inline(always)]
    fn reduce(x: f64) -> (i64, f64, f64, f64) {
        let kd = (x * INV_LN2_64 + SHIFT) - SHIFT;
        let k = kd as i64;
        let r = (x - kd * LN2_64_HI) - kd * LN2_64_LO;
        let [hi, lo] = EXP2_64[(k & 63) as usize];
        let r2 = r * r;
        let p = r + r2
            * ((0.5 + r * 0.16666666666666666)
                + r2 * ((0.041666666666666664 + r * 0.008333333333333333)
                    + r2 * 0.001388888888888889));
        (k >> 6, f64::from_bits(hi), f64::from_bits(lo), p)
    }

    /// `2^e` for a normal exponent (`−1022 ≤ e ≤ 1023`).
    #[inline(always)]
    fn pow2(e: i64) -> f64 {
        f64::from_bits(((e + 1023) as u64) << 52)
    }

    #[inline]
    pub(super) fn exp(x: f64) -> f64 {
        if super::abs(x) <= 707.0 {
            let (e, hi, lo, p) = reduce(x);
            (hi + (lo + hi * p)) * pow2(e)
        } else {
            // overflow, underflow, subnormal results, ±∞, NaN
            M::exp(x)
        }
    }

    #[inline]
    pub(super) fn tanh(x: f64) -> f64 {
        let a = super::abs(x);
        if a < 3.7e-9 {
            // below 2^-28, tanh x = x to the last bit (x³/3 < 2^-56 x); also keeps the sign of ±0
            return x;
        }
        if a < 0.125 {
            let z = x * x;
            let z2 = z * z;
            let q = (-0.3333333333333333 + z * 0.13333333333333333)
                + z2 * ((-0.05396825396825397 + z * 0.021869488536155203)
                    + z2 * ((-0.008863235529902197 + z * 0.003592128036572481)
                        + z2 * -0.0014558343870513183));
            return x + x * (z * q);
        }
        if a < 22.0 {
            let (e, hi, lo, p) = reduce(2.0 * a);
            let scale = pow2(e);
            let em1 = (hi * scale - 1.0) + (lo + hi * p) * scale;
            // above ln(3)/2 the form with one rounding near 1 is the more accurate (libm's choice too)
            let t = if a > 0.5493 {
                1.0 - 2.0 / (em1 + 2.0)
            } else {
                em1 / (em1 + 2.0)
            };
            if x < 0.0 {
                -t
            } else {
                t
            }
        } else {
            // ±1 to the last bit, ±∞, NaN
            M::tanh(x)
        }
    }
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

    /// Distance in units in the last place between two finite `f64` of the same sign.
    #[cfg(not(feature = "f32"))]
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// A deterministic sweep of `count` points over `[lo, hi]` (an LCG, so that the points are not a grid).
    #[cfg(not(feature = "f32"))]
    fn sweep(lo: f64, hi: f64, count: usize) -> impl Iterator<Item = f64> {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        (0..count).map(move |_| {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            lo + (hi - lo) * ((s >> 11) as f64 / (1u64 << 53) as f64)
        })
    }

    #[test]
    #[cfg(not(feature = "f32"))]
    fn exp_kernel_agrees_with_libm_to_an_ulp() {
        // libm is within 1 ulp of the exact value and the kernel within 0.52 (0.512 measured against 50-digit
        // decimals on 240 000 points, libm 0.85): they differ by at most 1 ulp.
        let mut worst = 0;
        for (lo, hi) in [(-707.0, 707.0), (-1.0, 1.0), (-1e-3, 1e-3), (-40.0, 0.0)] {
            for x in sweep(lo, hi, 200_000) {
                worst = worst.max(ulps(exp(x), libm::exp(x)));
            }
        }
        assert!(worst <= 1, "worst {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert_eq!(exp(1.0), core::f64::consts::E);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert!(exp(f64::NAN).is_nan());
        // the edges of the kernel's range agree with libm's side of them
        for x in [707.0, -707.0, 706.99, -706.99, 707.01, -707.01] {
            assert!(ulps(exp(x), libm::exp(x)) <= 1, "{x}");
        }
    }

    #[test]
    #[cfg(not(feature = "f32"))]
    fn tanh_kernel_agrees_with_libm_to_two_ulps() {
        // against 50-digit decimals on 520 000 points the kernel is within 1.93 ulp of the exact value and
        // libm within 2.12 (docs/PERFORMANCE.md): they may differ by 3 ulp, not more
        let mut worst = 0;
        for (lo, hi) in [(-25.0, 25.0), (-1.0, 1.0), (-0.13, 0.13), (-1e-6, 1e-6)] {
            for x in sweep(lo, hi, 200_000) {
                let (a, b) = (tanh(x), libm::tanh(x));
                assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{x}");
                worst = worst.max(ulps(a, b));
            }
        }
        assert!(worst <= 3, "worst {worst} ulp");
        for x in [
            0.125,
            -0.125,
            0.12499999999999999,
            22.0,
            21.99,
            -30.0,
            1e-300,
        ] {
            assert!(ulps(tanh(x), libm::tanh(x)) <= 3, "{x}");
        }
        assert_eq!(tanh(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert!(tanh(f64::NAN).is_nan());
    }

    #[test]
    fn abs_pow_handles_zero() {
        assert_eq!(abs_pow(0.0, -0.5), 0.0);
        assert_eq!(abs_pow(0.0, 0.0), 1.0);
        assert!((abs_pow(-8.0, 1.0 / 3.0) - 2.0).abs() < 1e-5);
    }
}

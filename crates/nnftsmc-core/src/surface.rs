//! The nonsingular fast terminal sliding (NFTSM) surface, seed eq. 15 as corrected in SPEC §2.1:
//!
//! ```text
//! s = e + α sig^γ1(e) + β sig^γ2(ė),   α, β > 0,   1 < γ2 < 2,   γ1 > γ2
//! ```
//!
//! per channel, with `e = x − x_d` and `ė = ẋ − ẋ_d`. (The seed prints `sig^γ2(e)` and `1 < γ1 < 2`: both are
//! extraction errors; this is the surface of Yang & Yang 2011.)
//!
//! Math note — its time derivative factors as
//!
//! ```text
//! ṡ = ė + αγ1|e|^(γ1−1) ė + βγ2|ė|^(γ2−1) ë
//!   = βγ2|ė|^(γ2−1) · [ ë + (βγ2)⁻¹ (1 + αγ1|e|^(γ1−1)) sig^(2−γ2)(ė) ]
//! ```
//!
//! because `ė |ė|^(1−γ2) = sig^(2−γ2)(ė)`. The bracket's second term is the *equivalent term* of the control
//! laws (eq. 21, 35); the factor in front, the *rate gain* `βγ2|ė|^(γ2−1)`, multiplies every term of the
//! reaching law and drives the adaptive laws (eq. 36). Since `2 − γ2 > 0`, no negative power of `ė` ever
//! appears: the surface is nonsingular.

use crate::error::{self, Error, Result};
use crate::gains;
use crate::{math, Real, Vec3};

/// Gains of the NFTSM surface (eq. 15), per loop: `α, β` per channel, the exponents shared by the three.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceGains {
    /// `α > 0` per channel [1/unit^(γ1−1)]: weight of the fast term `sig^γ1(e)`.
    pub alpha: Vec3,
    /// `β > 0` per channel [s^γ2 / unit^(γ2−1)]: weight of the terminal term `sig^γ2(ė)`.
    pub beta: Vec3,
    /// `γ1 > γ2` (default 2).
    pub gamma1: Real,
    /// `1 < γ2 < 2` (default 5/3).
    pub gamma2: Real,
}

impl Default for SurfaceGains {
    /// `α = β = 1`, `γ1 = 2`, `γ2 = 5/3` (the exponents of the literature family the seed belongs to).
    fn default() -> Self {
        Self {
            alpha: Vec3::repeat(1.0),
            beta: Vec3::repeat(1.0),
            gamma1: 2.0,
            gamma2: 5.0 / 3.0,
        }
    }
}

impl SurfaceGains {
    /// Checks the rules of SPEC §2.1.
    ///
    /// # Errors
    /// [`Error`] naming `gamma2` (not finite, or outside `1 < γ2 < 2`), `gamma1` (not finite, or `γ1 ≤ γ2`),
    /// `alpha` or `beta` (an element not finite or not positive).
    pub fn validate(&self) -> Result<()> {
        error::finite("gamma2", self.gamma2)?;
        if !(self.gamma2 > 1.0 && self.gamma2 < 2.0) {
            return Err(Error::OutOfRange {
                name: "gamma2",
                value: self.gamma2,
                rule: "1 < gamma2 < 2",
            });
        }
        error::finite("gamma1", self.gamma1)?;
        if self.gamma1 <= self.gamma2 {
            return Err(Error::OutOfRange {
                name: "gamma1",
                value: self.gamma1,
                rule: "gamma1 > gamma2",
            });
        }
        error::positive3("alpha", &self.alpha)?;
        error::positive3("beta", &self.beta)?;
        Ok(())
    }
}

gains::tunable! {
    SurfaceGains {
        "alpha" => alpha,
        "beta" => beta,
        "gamma1" => gamma1,
        "gamma2" => gamma2,
    }
}

/// The surface and the quantities the laws need from it, per channel, at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceTerms {
    /// `s = e + α sig^γ1(e) + β sig^γ2(ė)` (eq. 15).
    pub s: Vec3,
    /// `|ė|^(γ2−1)`, the factor of the adaptive laws (eq. 36).
    pub rate_power: Vec3,
    /// `βγ2|ė|^(γ2−1)`: `ṡ = rate_gain ∘ (ë + equivalent)`.
    pub rate_gain: Vec3,
    /// `(βγ2)⁻¹ (1 + αγ1|e|^(γ1−1)) sig^(2−γ2)(ė)`: the equivalent term of eq. 21 and 35.
    pub equivalent: Vec3,
}

impl SurfaceTerms {
    /// `ṡ` for the error acceleration `ë` (see the module's math note).
    pub fn derivative(&self, error_acceleration: &Vec3) -> Vec3 {
        self.rate_gain
            .component_mul(&(error_acceleration + self.equivalent))
    }
}

/// The NFTSM surface with validated gains; evaluating it costs one or two `powf` per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    gains: SurfaceGains,
    beta_gamma2: Vec3,
    inv_beta_gamma2: Vec3,
    alpha_gamma1: Vec3,
}

impl Surface {
    /// A surface with validated gains.
    ///
    /// # Errors
    /// See [`SurfaceGains::validate`].
    pub fn new(gains: SurfaceGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self::from_validated(gains))
    }

    /// [`Surface::new`] for gains the caller has validated ([`SurfaceGains::validate`]).
    pub(crate) fn from_validated(gains: SurfaceGains) -> Self {
        let beta_gamma2 = gains.beta * gains.gamma2;
        Self {
            gains,
            beta_gamma2,
            inv_beta_gamma2: beta_gamma2.map(|v| 1.0 / v),
            alpha_gamma1: gains.alpha * gains.gamma1,
        }
    }

    /// The gains.
    pub fn gains(&self) -> &SurfaceGains {
        &self.gains
    }

    /// `s` and its companions for error `e` and error rate `ė`.
    ///
    /// (The powers of the three channels are taken first, side by side, so that the processor overlaps
    /// their independent `ln`/`exp` chains; the arithmetic is the same as channel by channel.)
    #[inline]
    pub fn evaluate(&self, error: &Vec3, error_rate: &Vec3) -> SurfaceTerms {
        let g = &self.gains;
        // |e|^(γ1−1) and |ė|^(γ2−1): every other power below is built from these two.
        let pe = error.map(|e| pow_positive(math::abs(e), g.gamma1 - 1.0));
        let pd = error_rate.map(|ed| pow_positive(math::abs(ed), g.gamma2 - 1.0));
        let mut t = SurfaceTerms::default();
        for i in 0..3 {
            let (e, ed, pe, pd) = (error[i], error_rate[i], pe[i], pd[i]);
            // math note: sig^(2−γ2)(ė) = ė |ė|^(1−γ2) = ė / |ė|^(γ2−1), and 0 at ė = 0.
            let sig_2mg2 = if pd > 0.0 { ed / pd } else { 0.0 };
            t.s[i] = e + g.alpha[i] * pe * e + g.beta[i] * pd * ed;
            t.rate_power[i] = pd;
            t.rate_gain[i] = self.beta_gamma2[i] * pd;
            t.equivalent[i] =
                self.inv_beta_gamma2[i] * (1.0 + self.alpha_gamma1[i] * pe) * sig_2mg2;
        }
        t
    }
}

/// `m^a` for `m ≥ 0` and `a > 0`: `m` itself for the common `a = 1` (γ1 = 2), else `exp(a ln m)`, which
/// costs half of `powf` and loses only `|a ln m|` ulps (this runs six times per control step).
#[inline]
fn pow_positive(m: Real, a: Real) -> Real {
    if a == 1.0 {
        m
    } else if m > 0.0 {
        math::exp(a * math::ln(m))
    } else {
        0.0
    }
}

/// The switching function of the reaching law, per channel: `sign(s)` (the paper's), or the boundary layer
/// `tanh(s/ε)` where `ε > 0` (SPEC §2.3, an option for real flight).
#[inline]
pub fn switching(s: &Vec3, boundary_layer: &Vec3) -> Vec3 {
    s.zip_map(boundary_layer, switching_channel)
}

/// [`switching`] of one channel.
#[inline]
pub fn switching_channel(s: Real, boundary_layer: Real) -> Real {
    if boundary_layer > 0.0 {
        math::tanh(s / boundary_layer)
    } else {
        math::sign(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tol() -> Real {
        if cfg!(feature = "f32") {
            1e-5
        } else {
            1e-12
        }
    }

    #[test]
    fn surface_matches_its_definition() {
        let g = SurfaceGains {
            alpha: Vec3::new(0.5, 1.0, 2.0),
            beta: Vec3::new(0.3, 0.7, 1.1),
            gamma1: 2.5,
            gamma2: 1.4,
        };
        let surf = Surface::new(g).unwrap();
        let e = Vec3::new(0.3, -0.2, 0.0);
        let ed = Vec3::new(-0.5, 0.0, 0.8);
        let t = surf.evaluate(&e, &ed);
        for i in 0..3 {
            let s = e[i]
                + g.alpha[i] * math::sig(e[i], g.gamma1)
                + g.beta[i] * math::sig(ed[i], g.gamma2);
            assert!((t.s[i] - s).abs() < tol(), "s[{i}]");
            let eq = (1.0 + g.alpha[i] * g.gamma1 * math::abs_pow(e[i], g.gamma1 - 1.0))
                * math::sig(ed[i], 2.0 - g.gamma2)
                / (g.beta[i] * g.gamma2);
            assert!((t.equivalent[i] - eq).abs() < tol(), "equivalent[{i}]");
            let rg = g.beta[i] * g.gamma2 * math::abs_pow(ed[i], g.gamma2 - 1.0);
            assert!((t.rate_gain[i] - rg).abs() < tol(), "rate_gain[{i}]");
        }
        assert_eq!(t.equivalent.y, 0.0);
    }

    #[test]
    fn bad_gains_name_the_parameter() {
        let bad = |f: fn(&mut SurfaceGains)| {
            let mut g = SurfaceGains::default();
            f(&mut g);
            Surface::new(g).unwrap_err()
        };
        assert_eq!(bad(|g| g.gamma2 = 1.0).parameter(), "gamma2");
        assert_eq!(bad(|g| g.gamma2 = 2.0).parameter(), "gamma2");
        assert_eq!(
            bad(|g| g.gamma2 = Real::NAN),
            Error::NotFinite { name: "gamma2" }
        );
        assert_eq!(bad(|g| g.gamma1 = 1.5).parameter(), "gamma1");
        assert_eq!(bad(|g| g.gamma1 = g.gamma2).parameter(), "gamma1");
        assert_eq!(bad(|g| g.alpha.y = -1.0).parameter(), "alpha");
        assert_eq!(bad(|g| g.beta.z = 0.0).parameter(), "beta");
        assert_eq!(bad(|g| g.beta.x = Real::INFINITY).parameter(), "beta");
    }

    #[test]
    fn switching_is_sign_or_boundary_layer() {
        let s = Vec3::new(0.01, -2.0, 0.0);
        assert_eq!(switching(&s, &Vec3::zeros()), Vec3::new(1.0, -1.0, 0.0));
        let w = switching(&s, &Vec3::repeat(0.1));
        assert!((w.x - math::tanh(0.1)).abs() < tol() && w.y < -0.99 && w.z == 0.0);
    }
}

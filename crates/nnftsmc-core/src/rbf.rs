//! The RBF network that estimates the model uncertainty `D` (seed eq. 29–33) and the adaptive laws of its
//! weights and of the switching gain (eq. 36, restored as in SPEC §2.3).
//!
//! **Basis (eq. 29, minus sign restored).** `h_j(r) = exp(−‖r − c_j‖² / σ²)`, `j = 1 … N`, and the estimate
//! (eq. 33) `D̂ = Ŵᵀ h`. The number of neurons `N` is a compile-time constant (default
//! [`DEFAULT_NEURONS`]), so the weights are a fixed-size `N × 3` matrix and nothing allocates.
//!
//! **Input (our choice, recorded).** The seed's input `r = [x, ẋ, ẍ]` (eq. 32) needs the unmeasured `ẍ`. Here
//! each channel `i` has its own network over the measured `r_i = [e_i, ė_i]` (error and error rate of that
//! channel), normalised by the spans `E`, `Ė` of [`RbfGains`]: `r_i = [e_i / E, ė_i / Ė]`. Column `i` of `Ŵ`
//! multiplies the basis `h(r_i)`. The centres lie on the diagonal, `c_j = (ξ_j, ξ_j)` with `ξ_j` evenly
//! spaced on `[−1, 1]` (in loop units: `(E ξ_j, Ė ξ_j)`); all widths `σ_j = σ` are equal.
//!
//! **Weight law (eq. 36, restored).** `dŴ_i/dt = Γ h(r_i) · γ2 β_i |ė_i|^(γ2−1) s_i`, with `Γ = learning_rate · I`.
//! The factor `γ2 β_i |ė_i|^(γ2−1) s_i` is the *drive* the control law passes in.
//!
//! **Switching-gain law (eq. 36, restored).** `dη̂/dt = λ Σ_i β_i |s_i| |ė_i|^(γ2−1)`: one `η̂` per loop as in
//! the seed (default), or per channel, `dη̂_i/dt = λ β_i |s_i| |ė_i|^(γ2−1)` ([`EtaGains::per_channel`]).
//!
//! **Robustness options (beyond the paper, all off by default).** The restored laws have no leakage: under
//! noise `Ŵ` and `η̂` drift. σ-modification adds `−σ Ŵ` and `−σ_η (η̂ − η̂0)`; projection keeps each column
//! of `Ŵ` inside the ball `‖Ŵ_i‖ ≤ bound` and `η̂ ≤ bound`; the control law can freeze both while the
//! actuators saturate (anti-windup, see [`crate::nn_nftsmc`]).
//!
//! Integration: explicit Euler over the control period, with the values at the end of the period.

use crate::error::{self, Result};
use crate::gains;
use crate::{math, Real, Vec3};
use nalgebra::SMatrix;

/// Default number of neurons per channel: 5, centres at `ξ = −1, −½, 0, ½, 1` of the spans. A handful is
/// enough because the observer (eq. 28) carries the fast part of the lumped uncertainty; the network only
/// has to learn its slowly varying part near the surface.
pub const DEFAULT_NEURONS: usize = 5;

/// Shape of the network and gains of its weight law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfGains {
    /// `Γ = learning_rate · I` (≥ 0; 0 switches learning off).
    pub learning_rate: Real,
    /// Width `σ` of every Gaussian, in the normalised input `(e / E, ė / Ė)` (> 0).
    pub width: Real,
    /// Span `E` of the centres along the error axis [loop unit] (> 0).
    pub error_span: Real,
    /// Span `Ė` of the centres along the error-rate axis [loop unit / s] (> 0).
    pub rate_span: Real,
    /// σ-modification rate `σ` [1/s] (≥ 0; 0 = off, the paper's law).
    pub leakage: Real,
    /// Projection bound on each column norm `‖Ŵ_i‖` (≥ 0; 0 = no bound, the paper's law).
    pub weight_bound: Real,
}

impl Default for RbfGains {
    /// `Γ = 1`, `σ = 1`, spans 1, no leakage, no bound (the loops override the spans and rates).
    fn default() -> Self {
        Self {
            learning_rate: 1.0,
            width: 1.0,
            error_span: 1.0,
            rate_span: 1.0,
            leakage: 0.0,
            weight_bound: 0.0,
        }
    }
}

impl RbfGains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`crate::Error`] naming `learning_rate`, `leakage` or `weight_bound` (not finite or negative),
    /// `width`, `error_span` or `rate_span` (not finite or not positive).
    pub fn validate(&self) -> Result<()> {
        error::non_negative("learning_rate", self.learning_rate)?;
        error::positive("width", self.width)?;
        error::positive("error_span", self.error_span)?;
        error::positive("rate_span", self.rate_span)?;
        error::non_negative("leakage", self.leakage)?;
        error::non_negative("weight_bound", self.weight_bound)?;
        Ok(())
    }
}

gains::tunable! {
    RbfGains {
        "learning_rate" => learning_rate,
        "width" => width,
        "error_span" => error_span,
        "rate_span" => rate_span,
        "leakage" => leakage,
        "weight_bound" => weight_bound,
    }
}

/// The network of one loop: `N` Gaussians per channel, weights `Ŵ` (`N × 3`), and the basis at the last input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfNetwork<const N: usize = DEFAULT_NEURONS> {
    gains: RbfGains,
    /// `ξ_j`, the centres' positions on `[−1, 1]` (the same for both inputs, scaled by the spans).
    xi: [Real; N],
    inv_error_span: Real,
    inv_rate_span: Real,
    inv_width_sq: Real,
    /// `Δ = ξ_{j+1} − ξ_j` (0 for one neuron).
    step: Real,
    /// `p = exp(−4Δ²/σ²)`, the factor between successive ratios `h_{j+1}/h_j`.
    ratio_step: Real,
    weights: SMatrix<Real, N, 3>,
    basis: SMatrix<Real, N, 3>,
}

impl<const N: usize> RbfNetwork<N> {
    /// A network with zero weights.
    ///
    /// # Errors
    /// See [`RbfGains::validate`]. (`N = 0` does not compile.)
    pub fn new(gains: RbfGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self::from_validated(gains))
    }

    /// [`RbfNetwork::new`] for gains the caller has validated ([`RbfGains::validate`]).
    pub(crate) fn from_validated(gains: RbfGains) -> Self {
        const { assert!(N > 0, "an RBF network needs at least one neuron") };
        let mut xi = [0.0; N];
        let step = if N > 1 { 2.0 / (N - 1) as Real } else { 0.0 };
        for (j, x) in xi.iter_mut().enumerate() {
            *x = if N > 1 { -1.0 + step * j as Real } else { 0.0 };
        }
        let inv_width_sq = 1.0 / (gains.width * gains.width);
        Self {
            gains,
            xi,
            inv_error_span: 1.0 / gains.error_span,
            inv_rate_span: 1.0 / gains.rate_span,
            inv_width_sq,
            step,
            ratio_step: math::exp(-4.0 * step * step * inv_width_sq),
            weights: SMatrix::zeros(),
            basis: SMatrix::zeros(),
        }
    }

    /// The gains.
    pub fn gains(&self) -> &RbfGains {
        &self.gains
    }

    /// Sets the weights to zero.
    pub fn reset(&mut self) {
        self.weights = SMatrix::zeros();
        self.basis = SMatrix::zeros();
    }

    /// The weights `Ŵ` (column `i` for channel `i`).
    pub fn weights(&self) -> &SMatrix<Real, N, 3> {
        &self.weights
    }

    /// The basis `h(r_i)` at the last input (column `i` for channel `i`).
    pub fn basis(&self) -> &SMatrix<Real, N, 3> {
        &self.basis
    }

    /// Centre `j` as `(e, ė)` (the same for the three channels).
    pub fn center(&self, j: usize) -> (Real, Real) {
        (
            self.gains.error_span * self.xi[j],
            self.gains.rate_span * self.xi[j],
        )
    }

    /// Evaluates the basis `h_j(r_i) = exp(−‖r_i − c_j‖²/σ²)` (eq. 29) at `r_i = [e_i, ė_i]` and keeps it.
    ///
    /// Math note — two `exp` per channel instead of `N`: with `c_j = (ξ_j, ξ_j)`, `ξ_{j+1} = ξ_j + Δ`, the
    /// exponent `E_j = ‖r − c_j‖²/σ²` is a parabola in `j`, so `h_{j+1}/h_j = exp(−(E_{j+1} − E_j))` and the
    /// differences `E_{j+1} − E_j` grow by `4Δ²/σ²` per neuron: the ratios form a geometric sequence of factor
    /// `p = exp(−4Δ²/σ²)`. Starting at the centre nearest the input (the largest `h`) and walking outwards,
    /// every ratio is at most 1, so nothing overflows however far the input is (far `h` underflow to 0).
    ///
    /// (The channels' nearest centres and exponents are found first and their `exp` taken side by side, so
    /// that the processor overlaps the independent chains; the arithmetic is the same as channel by channel.)
    pub fn set_input(&mut self, error: &Vec3, error_rate: &Vec3) {
        let iw = self.inv_width_sq;
        let u = error * self.inv_error_span;
        let w = error_rate * self.inv_rate_span;
        if N == 1 {
            for i in 0..3 {
                self.basis[(0, i)] = math::exp(-(u[i] * u[i] + w[i] * w[i]) * iw);
            }
            return;
        }
        let d = self.step;
        let mut near = [0usize; 3];
        let mut diff_up = [0.0; 3];
        let mut args = [0.0; 6];
        for i in 0..3 {
            // nearest centre to the input's projection on the diagonal, m = (u + w)/2
            let m = 0.5 * (u[i] + w[i]);
            let jf = ((m + 1.0) / d).clamp(0.0, (N - 1) as Real);
            near[i] = ((jf + 0.5) as usize).min(N - 1);
            let xi = self.xi[near[i]];
            let (du, dw) = (u[i] - xi, w[i] - xi);
            args[i] = -(du * du + dw * dw) * iw;
            // E_{j+1} − E_j = (2Δ² − 2Δ(u + w − 2ξ_j)) / σ², at j = near
            diff_up[i] = (2.0 * d * d - 2.0 * d * (u[i] + w[i] - 2.0 * xi)) * iw;
            // the first ratio up, or at the upper end the first ratio down (see below)
            args[3 + i] = if near[i] + 1 < N {
                -diff_up[i]
            } else {
                diff_up[i] - 4.0 * d * d * iw
            };
        }
        let e = args.map(math::exp);
        for i in 0..3 {
            let (near, h_near) = (near[i], e[i]);
            self.basis[(near, i)] = h_near;
            let mut up = 0.0;
            if near + 1 < N {
                up = e[3 + i];
                let (mut h, mut ratio) = (h_near, up);
                for j in near + 1..N {
                    h *= ratio;
                    self.basis[(j, i)] = h;
                    ratio *= self.ratio_step;
                }
            }
            if near > 0 {
                // E_{j−1} − E_j = 4Δ²/σ² − (E_{j+1} − E_j): the first ratio down is p / (first ratio up).
                // Inside the range `up ≥ p` (the input is within Δ/2 of the centre along the diagonal), so
                // the division is safe; at the upper end there is no ratio up and `exp` gave it directly,
                // and where `up` underflowed (a width so small that `p` does) `exp` is called for it.
                let mut ratio = if up > 0.0 {
                    self.ratio_step / up
                } else if near + 1 < N {
                    math::exp(diff_up[i] - 4.0 * d * d * iw)
                } else {
                    e[3 + i]
                };
                let mut h = h_near;
                for j in (0..near).rev() {
                    h *= ratio;
                    self.basis[(j, i)] = h;
                    ratio *= self.ratio_step;
                }
            }
        }
    }

    /// Integrates the weight law (eq. 36) over `dt` \[s\] with `drive_i = γ2 β_i |ė_i|^(γ2−1) s_i`, using the
    /// basis of the last [`set_input`](Self::set_input): `Ŵ_i += dt (Γ h(r_i) drive_i − σ Ŵ_i)`, then the
    /// projection if a bound is set.
    pub fn adapt(&mut self, drive: &Vec3, dt: Real) {
        let g = &self.gains;
        for i in 0..3 {
            let rate = g.learning_rate * drive[i];
            let mut norm_sq = 0.0;
            for j in 0..N {
                let w = self.weights[(j, i)];
                let w = w + dt * (rate * self.basis[(j, i)] - g.leakage * w);
                self.weights[(j, i)] = w;
                norm_sq += w * w;
            }
            if g.weight_bound > 0.0 && norm_sq > g.weight_bound * g.weight_bound {
                let scale = g.weight_bound / math::sqrt(norm_sq);
                for j in 0..N {
                    self.weights[(j, i)] *= scale;
                }
            }
        }
    }

    /// `D̂_i = Ŵ_iᵀ h(r_i)` (eq. 33) with the current weights and the last basis.
    pub fn estimate(&self) -> Vec3 {
        Vec3::from_fn(|i, _| self.weights.column(i).dot(&self.basis.column(i)))
    }
}

/// Gains of the switching-gain law (eq. 36).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EtaGains {
    /// `λ` (≥ 0; 0 keeps `η̂ = η̂0`).
    pub rate: Real,
    /// Initial value `η̂0` [loop unit / s²] (≥ 0); also the σ-modification's target.
    pub initial: Real,
    /// σ-modification rate `σ_η` [1/s] (≥ 0; 0 = off, the paper's law).
    pub leakage: Real,
    /// Upper bound on `η̂` (≥ 0; 0 = none, the paper's law).
    pub bound: Real,
    /// One `η̂` per channel instead of the seed's one per loop.
    pub per_channel: bool,
}

impl Default for EtaGains {
    /// `λ = 1`, `η̂0 = 0`, no leakage, no bound, one `η̂` per loop (the seed's).
    fn default() -> Self {
        Self {
            rate: 1.0,
            initial: 0.0,
            leakage: 0.0,
            bound: 0.0,
            per_channel: false,
        }
    }
}

impl EtaGains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`crate::Error`] naming `rate`, `initial`, `leakage` or `bound` (not finite or negative), or `bound`
    /// below `initial`.
    pub fn validate(&self) -> Result<()> {
        error::non_negative("rate", self.rate)?;
        error::non_negative("initial", self.initial)?;
        error::non_negative("leakage", self.leakage)?;
        error::non_negative("bound", self.bound)?;
        if self.bound > 0.0 && self.bound < self.initial {
            return Err(crate::Error::Inconsistent {
                name: "bound",
                rule: "the bound on eta must not be below its initial value",
            });
        }
        Ok(())
    }
}

gains::tunable! {
    EtaGains {
        "rate" => rate,
        "initial" => initial,
        "leakage" => leakage,
        "bound" => bound,
        "per_channel" => per_channel,
    }
}

/// The adaptive switching gain `η̂` of one loop (eq. 36), kept per channel (three equal values when the law
/// is per loop).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGain {
    gains: EtaGains,
    eta: Vec3,
}

impl AdaptiveGain {
    /// Starts at `η̂0`.
    ///
    /// # Errors
    /// See [`EtaGains::validate`].
    pub fn new(gains: EtaGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self::from_validated(gains))
    }

    /// [`AdaptiveGain::new`] for gains the caller has validated ([`EtaGains::validate`]).
    pub(crate) fn from_validated(gains: EtaGains) -> Self {
        Self {
            gains,
            eta: Vec3::repeat(gains.initial),
        }
    }

    /// The gains.
    pub fn gains(&self) -> &EtaGains {
        &self.gains
    }

    /// Back to `η̂0`.
    pub fn reset(&mut self) {
        self.eta = Vec3::repeat(self.gains.initial);
    }

    /// `η̂` per channel.
    pub fn value(&self) -> Vec3 {
        self.eta
    }

    /// Integrates the law over `dt` \[s\] with `drive_i = β_i |s_i| |ė_i|^(γ2−1)`, keeping `0 ≤ η̂ ≤ bound`.
    pub fn adapt(&mut self, drive: &Vec3, dt: Real) {
        let g = &self.gains;
        let growth = if g.per_channel {
            drive * g.rate
        } else {
            Vec3::repeat(g.rate * drive.sum())
        };
        let leak = self.eta.add_scalar(-g.initial) * g.leakage;
        self.eta += (growth - leak) * dt;
        let upper = if g.bound > 0.0 {
            g.bound
        } else {
            Real::INFINITY
        };
        self.eta = self.eta.map(|e| e.clamp(0.0, upper));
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
    fn basis_is_a_gaussian_peaking_at_the_centres() {
        let g = RbfGains {
            width: 0.8,
            error_span: 0.5,
            rate_span: 2.0,
            ..RbfGains::default()
        };
        let mut net = RbfNetwork::<5>::new(g).unwrap();
        let (ce, cr) = net.center(3);
        assert!((ce - 0.25).abs() < tol() && (cr - 1.0).abs() < tol());
        net.set_input(&Vec3::new(ce, 0.1, -0.3), &Vec3::new(cr, -0.4, 0.2));
        assert!((net.basis()[(3, 0)] - 1.0).abs() < tol());
        // by hand, channel 1, neuron 0: centre (−0.5, −2)
        let (du, dw): (Real, Real) = ((0.1 + 0.5) / 0.5, (-0.4 + 2.0) / 2.0);
        let d2 = du * du + dw * dw;
        let h = math::exp(-d2 / 0.64);
        assert!((net.basis()[(0, 1)] - h).abs() < tol());
        assert!(net.basis().iter().all(|&h| h > 0.0 && h <= 1.0));
    }

    #[test]
    fn recurrence_matches_the_direct_gaussians_everywhere() {
        fn check<const N: usize>(width: Real) {
            let g = RbfGains {
                width,
                error_span: 0.5,
                rate_span: 2.0,
                ..RbfGains::default()
            };
            let mut net = RbfNetwork::<N>::new(g).unwrap();
            let mut worst: Real = 0.0;
            for a in -40..=40 {
                for b in -40..=40 {
                    let e = Vec3::new(a as Real * 0.05, -(a as Real) * 1e3, a as Real * 0.01);
                    let ed = Vec3::new(b as Real * 0.2, b as Real * 0.05, -1e6);
                    net.set_input(&e, &ed);
                    for i in 0..3 {
                        for j in 0..N {
                            let (ce, cr) = net.center(j);
                            let (du, dw) = ((e[i] - ce) / 0.5, (ed[i] - cr) / 2.0);
                            let h = math::exp(-(du * du + dw * dw) / (width * width));
                            let got = net.basis()[(j, i)];
                            assert!(got.is_finite() && got >= 0.0);
                            // relative error where h ≥ 1e-3, absolute (scaled by 1e3) below
                            worst = worst.max((got - h).abs() / h.max(1e-3));
                        }
                    }
                }
            }
            assert!(worst < tol() * 100.0, "N = {N}, width {width}: {worst}");
        }
        check::<1>(1.0);
        check::<2>(0.7);
        check::<5>(1.0);
        check::<5>(0.2);
        check::<5>(0.02);
        check::<9>(0.5);
    }

    #[test]
    #[cfg(not(feature = "f32"))]
    fn narrow_gaussians_keep_their_relative_precision_below_the_nearest_centre() {
        // width 0.02: p = exp(−2500) underflows, and so does the first ratio up at this input (e^−2250),
        // so the first ratio down, e^−250, must come from its own exp rather than from p / up
        let g = RbfGains {
            width: 0.02,
            ..RbfGains::default()
        };
        let mut net = RbfNetwork::<5>::new(g).unwrap();
        net.set_input(&Vec3::repeat(-0.2), &Vec3::repeat(-0.2));
        let direct = |xi: Real| math::exp(-2.0 * (-0.2 - xi) * (-0.2 - xi) / 0.0004);
        for (j, xi) in [(2, 0.0), (1, -0.5)] {
            let h = net.basis()[(j, 0)];
            assert!(
                h > 0.0 && (h - direct(xi)).abs() <= 1e-12 * direct(xi),
                "h_{j} = {h:e}"
            );
        }
    }

    #[test]
    fn projection_and_leakage_bound_the_weights() {
        let g = RbfGains {
            learning_rate: 10.0,
            weight_bound: 0.5,
            ..RbfGains::default()
        };
        let mut net = RbfNetwork::<3>::new(g).unwrap();
        net.set_input(&Vec3::zeros(), &Vec3::zeros());
        for _ in 0..1000 {
            net.adapt(&Vec3::new(1.0, -1.0, 0.0), 0.01);
        }
        for i in 0..2 {
            assert!((net.weights().column(i).norm() - 0.5).abs() < tol() * 10.0);
        }
        assert_eq!(net.weights().column(2).norm(), 0.0);

        let g = RbfGains {
            learning_rate: 1.0,
            leakage: 2.0,
            ..RbfGains::default()
        };
        let mut net = RbfNetwork::<1>::new(g).unwrap();
        net.set_input(&Vec3::zeros(), &Vec3::zeros());
        for _ in 0..10_000 {
            net.adapt(&Vec3::repeat(1.0), 0.001);
        }
        // equilibrium of dW/dt = Γ h drive − σ W with h = 1: W = Γ drive / σ
        assert!((net.weights()[(0, 0)] - 0.5).abs() < 1e-3);
    }

    #[test]
    fn eta_is_per_loop_or_per_channel_and_bounded() {
        let drive = Vec3::new(1.0, 2.0, 3.0);
        let mut per_loop = AdaptiveGain::new(EtaGains {
            rate: 0.5,
            initial: 0.1,
            ..EtaGains::default()
        })
        .unwrap();
        per_loop.adapt(&drive, 0.1);
        assert!((per_loop.value() - Vec3::repeat(0.1 + 0.5 * 6.0 * 0.1)).amax() < tol());
        let mut per_channel = AdaptiveGain::new(EtaGains {
            rate: 0.5,
            per_channel: true,
            bound: 0.12,
            ..EtaGains::default()
        })
        .unwrap();
        per_channel.adapt(&drive, 0.1);
        assert!((per_channel.value() - Vec3::new(0.05, 0.1, 0.12)).amax() < tol());
        per_channel.reset();
        assert_eq!(per_channel.value(), Vec3::zeros());
    }

    #[test]
    fn bad_gains_are_named() {
        let g = RbfGains {
            width: 0.0,
            ..RbfGains::default()
        };
        assert_eq!(RbfNetwork::<5>::new(g).unwrap_err().parameter(), "width");
        let g = RbfGains {
            learning_rate: -1.0,
            ..RbfGains::default()
        };
        assert_eq!(
            RbfNetwork::<5>::new(g).unwrap_err().parameter(),
            "learning_rate"
        );
        let g = EtaGains {
            initial: 2.0,
            bound: 1.0,
            ..EtaGains::default()
        };
        assert_eq!(AdaptiveGain::new(g).unwrap_err().parameter(), "bound");
        let g = EtaGains {
            rate: Real::NAN,
            ..EtaGains::default()
        };
        assert_eq!(AdaptiveGain::new(g).unwrap_err().parameter(), "rate");
    }
}

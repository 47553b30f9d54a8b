//! NN-NFTSMC (seed eq. 35, SPEC §2.3): the NFTSMC law of eq. 21 with the lumped uncertainty estimated by an
//! RBF network (eq. 29–33) and the TANH-NTD observer (eq. 28), and the switching gain `K2` replaced by the
//! adaptive `η̂` (eq. 36), as the seed's Remark 3 and eq. 44 require:
//!
//! ```text
//! u = −G⁻¹ [ F + D̂ + d̂ − ẍ_d + (βγ2)⁻¹ (1 + αγ1|e|^(γ1−1)) sig^(2−γ2)(ė) + K1 s + η̂ sign(s) ]
//! ⇒ ṡ = βγ2 |ė|^(γ2−1) ( D − D̂ + d − d̂ − K1 s − η̂ sign(s) )                       (eq. 44)
//! ```
//!
//! Per step the law: evaluates the surface; advances the observer with the measured rate and the model
//! acceleration realised over the step just ended, `F + G u + D̂` (so `d̂` estimates what the model and the
//! network miss); evaluates the network's basis at `[e, ė]` and integrates the weight and gain laws
//! (`dŴ_i/dt = Γ h γ2 β_i |ė_i|^(γ2−1) s_i`, `dη̂/dt = λ Σ_i β_i |s_i| |ė_i|^(γ2−1)`) over the step; then forms
//! the law above. Options (off by default, the paper's law): boundary layer `tanh(s/ε)` in place of
//! `sign(s)`, σ-modification and projection of the adaptive laws (see [`crate::rbf`]), adaptation frozen while
//! the actuators saturate.
//!
//! [`NnNftsmcLaw`] is the [`LoopLaw`]; [`NnNftsmc`] is the cascade with it in both loops (controller name
//! `"nn-nftsmc"`).

use crate::cascade::{cascade_gains, Cascade, CascadeGains, LoopInput, LoopLaw};
use crate::controller::LoopDiagnostics;
use crate::error::{self, Result};
use crate::flight::{FlightDesign, FlightRule, LoopDesign, ETA_START};
use crate::gains::{self, Gain, GainTable};
use crate::noise::SensorNoise;
use crate::observer::{DisturbanceObserver, TanhGains};
use crate::params::QuadrotorParams;
use crate::rbf::{AdaptiveGain, EtaGains, RbfGains, RbfNetwork, DEFAULT_NEURONS};
use crate::surface::{self, Surface, SurfaceGains};
use crate::{math, Real, Vec3};
use nalgebra::SMatrix;

/// Gains of one NN-NFTSMC loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NnLoopGains {
    /// The surface (eq. 15).
    pub surface: SurfaceGains,
    /// `K1 > 0` per channel [1/s²].
    pub k1: Vec3,
    /// Boundary layer `ε` per channel (`tanh(s/ε)` in place of `sign(s)`; 0 = `sign`, the paper's).
    pub boundary_layer: Vec3,
    /// TANH-NTD disturbance observer (eq. 28).
    pub observer: TanhGains,
    /// RBF network and its weight law (eq. 29, 36).
    pub rbf: RbfGains,
    /// Adaptive switching gain (eq. 36).
    pub eta: EtaGains,
    /// Freeze `Ŵ` and `η̂` while the actuators saturate (anti-windup; off = the paper's law).
    pub freeze_when_saturated: bool,
    /// Super-twisting rate `ω` [1/s] per channel (0 = off, the paper's switching term): where `ω > 0` the
    /// term `η̂ sign(s)` becomes the continuous super-twisting pair `η̂ sig^½(s/ε) + w`, `ẇ = ω η̂ sign(s)`
    /// (`ε` the channel's `boundary_layer`, which must then be positive); see [`NnNftsmcLaw`].
    pub twisting_rate: Vec3,
    /// What the network sees (see [`NetworkInput`]; the default is the error and its rate).
    pub network_input: NetworkInput,
}

/// The input of each channel's RBF network (our choice among the options the seed's `r = [x, ẋ, ẍ]` leaves
/// open, compared by measurement in `docs/REPRODUCTION.md`, *What the network adds*). Gain key
/// `network_input`: 0, 1 or 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NetworkInput {
    /// 0: `[e_i / E, ė_i / Ė]`, the channel's error and error rate (the default since the reproduction).
    #[default]
    Error,
    /// 1: the measured rate `ẋ_i / Ė` alone (both coordinates of the basis), so the network is a function of
    /// the velocity — the form of a drag.
    Rate,
    /// 2: the reference's rate `ẋ_d,i / Ė` alone: a function of where the trajectory goes, not of the error.
    ReferenceRate,
}

impl NetworkInput {
    fn code(self) -> Real {
        match self {
            NetworkInput::Error => 0.0,
            NetworkInput::Rate => 1.0,
            NetworkInput::ReferenceRate => 2.0,
        }
    }
}

impl Gain for NetworkInput {
    fn set_from(&mut self, name: &'static str, value: &[Real]) -> Result<()> {
        let mut v = 0.0;
        gains::set_scalar(&mut v, name, value)?;
        *self = if v == 0.0 {
            NetworkInput::Error
        } else if v == 1.0 {
            NetworkInput::Rate
        } else if v == 2.0 {
            NetworkInput::ReferenceRate
        } else {
            return Err(crate::Error::OutOfRange {
                name,
                value: v,
                rule: "network_input is 0 (error), 1 (rate) or 2 (reference rate)",
            });
        };
        Ok(())
    }

    fn get_into(&self, out: &mut [Real; 3]) -> Option<usize> {
        gains::get_scalar(self.code(), out)
    }
}

impl NnLoopGains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`crate::Error`] naming `gamma2`, `gamma1`, `alpha`, `beta` (see [`SurfaceGains::validate`]), `k1` (not
    /// positive), `boundary_layer` (negative), an observer gain (`r`, `a1`, `a2`, `b1`, `b2`), a network gain
    /// (see [`RbfGains::validate`]) or a switching-gain gain (see [`EtaGains::validate`]); NaN and infinities
    /// are errors everywhere.
    pub fn validate(&self) -> Result<()> {
        self.surface.validate()?;
        error::positive3("k1", &self.k1)?;
        error::non_negative3("boundary_layer", &self.boundary_layer)?;
        error::non_negative3("twisting_rate", &self.twisting_rate)?;
        for i in 0..3 {
            if self.twisting_rate[i] > 0.0 && self.boundary_layer[i] <= 0.0 {
                return Err(crate::Error::Inconsistent {
                    name: "boundary_layer",
                    rule: "boundary_layer > 0 where twisting_rate > 0 (the super-twisting term's scale)",
                });
            }
        }
        let keys = NN_LOOP_KEYS;
        (self.observer.validate()).map_err(|e| e.within("observer.", keys))?;
        (self.rbf.validate()).map_err(|e| e.within("rbf.", keys))?;
        (self.eta.validate()).map_err(|e| e.within("eta.", keys))
    }
}

gains::tunable! {
    NnLoopGains {
        "" => surface: SurfaceGains,
        "k1" => k1,
        "boundary_layer" => boundary_layer,
        "observer." => observer: TanhGains,
        "rbf." => rbf: RbfGains,
        "eta." => eta: EtaGains,
        "freeze_when_saturated" => freeze_when_saturated,
        "twisting_rate" => twisting_rate,
        "network_input" => network_input,
    }
}

/// The per-loop gain keys.
pub const NN_LOOP_KEYS: &[&str] = <NnLoopGains as GainTable>::KEYS;

/// The NN-NFTSMC law of one loop (eq. 35) with `N` neurons per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NnNftsmcLaw<const N: usize = DEFAULT_NEURONS> {
    surface: Surface,
    k1: Vec3,
    boundary_layer: Vec3,
    freeze_when_saturated: bool,
    observer: DisturbanceObserver,
    network: RbfNetwork<N>,
    eta: AdaptiveGain,
    twisting_rate: Vec3,
    network_input: NetworkInput,
    /// `E / Ė` of the network's spans (a rate input enters as `(ẋ E/Ė, ẋ)`, both coordinates `ẋ / Ė`).
    span_ratio: Real,
    /// The super-twisting integral `w` per channel (zero where it is off).
    twist: Vec3,
    saturated: bool,
    /// `F + D̂` of the last step: with the realised `G u` it is the observer's model acceleration.
    last_model: Vec3,
}

impl<const N: usize> NnNftsmcLaw<N> {
    /// A law with validated gains, zero weights, `η̂ = η̂0` and `d̂ = 0`.
    ///
    /// # Errors
    /// See [`NnLoopGains::validate`].
    pub fn new(gains: &NnLoopGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self::from_validated(gains))
    }

    /// [`NnNftsmcLaw::new`] for gains the caller has validated ([`NnLoopGains::validate`]).
    pub(crate) fn from_validated(gains: &NnLoopGains) -> Self {
        Self {
            surface: Surface::from_validated(gains.surface),
            k1: gains.k1,
            boundary_layer: gains.boundary_layer,
            freeze_when_saturated: gains.freeze_when_saturated,
            observer: DisturbanceObserver::from_validated(gains.observer),
            network: RbfNetwork::from_validated(gains.rbf),
            eta: AdaptiveGain::from_validated(gains.eta),
            twisting_rate: gains.twisting_rate,
            network_input: gains.network_input,
            span_ratio: gains.rbf.error_span / gains.rbf.rate_span,
            twist: Vec3::zeros(),
            saturated: false,
            last_model: Vec3::zeros(),
        }
    }

    /// The surface.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }

    /// The network (weights `Ŵ`, last basis `h`).
    pub fn network(&self) -> &RbfNetwork<N> {
        &self.network
    }

    /// The weights `Ŵ` (`N × 3`, column `i` for channel `i`).
    pub fn weights(&self) -> &SMatrix<Real, N, 3> {
        self.network.weights()
    }

    /// The adaptive switching gain `η̂` per channel.
    pub fn eta_hat(&self) -> Vec3 {
        self.eta.value()
    }

    /// The super-twisting integral `w` per channel (zero where the term is off).
    pub fn twist(&self) -> Vec3 {
        self.twist
    }

    /// What multiplies `η̂` in the reaching law: `sig^½(s/ε)` where the super-twisting term is on, else
    /// [`surface::switching`] (`sign(s)` or `tanh(s/ε)`).
    #[inline]
    fn switching_function(&self, s: &Vec3) -> Vec3 {
        Vec3::from_fn(|i, _| {
            let eps = self.boundary_layer[i];
            if self.twisting_rate[i] > 0.0 {
                math::sig(s[i] / eps, 0.5)
            } else {
                surface::switching_channel(s[i], eps)
            }
        })
    }

    /// The observer's estimate `d̂`.
    pub fn observer_estimate(&self) -> Vec3 {
        self.observer.estimate()
    }
}

impl<const N: usize> LoopLaw for NnNftsmcLaw<N> {
    fn step(&mut self, input: &LoopInput, dt: Real) -> LoopDiagnostics {
        let terms = self.surface.evaluate(&input.error, &input.error_rate);
        let eta_before = self.eta.value();
        let d_hat = self
            .observer
            .step(&input.rate, &(self.last_model + input.applied_input), dt);
        match self.network_input {
            NetworkInput::Error => self.network.set_input(&input.error, &input.error_rate),
            NetworkInput::Rate => self
                .network
                .set_input(&(input.rate * self.span_ratio), &input.rate),
            NetworkInput::ReferenceRate => {
                let r = input.rate - input.error_rate;
                self.network.set_input(&(r * self.span_ratio), &r)
            }
        }
        if dt > 0.0 && !(self.freeze_when_saturated && self.saturated) {
            // eq. 36: the weight law is driven by γ2 β|ė|^(γ2−1) s, the gain law by β|s||ė|^(γ2−1).
            self.network
                .adapt(&terms.rate_gain.component_mul(&terms.s), dt);
            let beta = &self.surface.gains().beta;
            self.eta.adapt(
                &beta.component_mul(&terms.s.abs().component_mul(&terms.rate_power)),
                dt,
            );
            // ẇ = ω η̂ sign(s), with the η̂ the step started from
            self.twist += self
                .twisting_rate
                .component_mul(&eta_before)
                .component_mul(&math::sign3(&terms.s))
                * dt;
        }
        let d_nn = self.network.estimate();
        let eta = self.eta.value();
        let equivalent = -(input.model_acceleration + d_nn + d_hat - input.reference_acceleration
            + terms.equivalent);
        let switching = -(self.k1.component_mul(&terms.s)
            + eta.component_mul(&self.switching_function(&terms.s))
            + self.twist);
        self.last_model = input.model_acceleration + d_nn;
        LoopDiagnostics {
            error: input.error,
            s: terms.s,
            equivalent,
            switching,
            nn_estimate: d_nn,
            observer_estimate: d_hat,
            eta_hat: eta,
            output: equivalent + switching,
        }
    }

    fn reset(&mut self) {
        self.observer.reset();
        self.network.reset();
        self.eta.reset();
        self.twist = Vec3::zeros();
        self.saturated = false;
        self.last_model = Vec3::zeros();
    }

    fn set_saturated(&mut self, saturated: bool) {
        self.saturated = saturated;
    }
}

/// Gains of the NN-NFTSMC cascade.
///
/// The seed's Table 1 (its gains) is lost in the source; the defaults are the result of our tuning procedure
/// on the seed's sims 1–3 on the "paper" plant (see [`NnNftsmcGains::default`] and `docs/REPRODUCTION.md`).
/// The weights and the observer start from zero,
/// `η̂` from a small `η̂0` (the seed gives no initial value: with `η̂0 = 0` and nothing to adapt to, the
/// reaching phase crawls where `ė ≈ 0`, because every term of `ṡ` carries the factor `|ė|^(γ2−1)`); the
/// robustness options are off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NnNftsmcGains {
    /// Position loop, channels `(x, y, z)`, units m.
    pub position: NnLoopGains,
    /// Attitude loop, channels `(φ, θ, ψ)`, units rad.
    pub attitude: NnLoopGains,
    /// The cascade's part: tilt and lift limits, the commanded-angle differentiator, actuator awareness.
    pub cascade: CascadeGains,
}

impl Default for NnNftsmcGains {
    /// The result of the documented tuning procedure (`nnftsmc tune`, Python module `nnftsmc.tuning`: a
    /// fixed objective over sims 1–3 on the paper plant at 1 kHz and 200 Hz, within the rotors' thrust, a
    /// deterministic coordinate search on a multiplicative grid from a neutral start; the record is in
    /// `docs/REPRODUCTION.md`, *Tuning*), written to the last digit so that they are the search's values bit
    /// for bit. Position: `α = √2, β = √2, K1 = 16`, observer `R = 40√2` (bandwidth ≈ 80 rad/s),
    /// `λ = 0.003125, η̂0 = 0.0125 m/s²`. Attitude: `α = 16, β = 0.5, K1 = 40`, observer `R = 40`
    /// (≈ 57 rad/s), `λ = 0.1, η̂0 = 0.1 rad/s²`. Both: `Γ = 4`. Not searched: `γ1 = 2, γ2 = 5/3`,
    /// `a1 = a2 = 1, b1 = b2 = 2`, 5 neurons per channel, width 1, spans `(0.5 m, 1 m/s)` and
    /// `(0.2 rad, 2 rad/s)`; `sign(s)`.
    /// Cascade: see [`CascadeGains::default`].
    // The grid's values to the last digit of f64 (in f32 they round to the nearest f32). `√2` is written
    // out: the search reached `β` along its path of products as one ulp below `SQRT_2`.
    #[allow(clippy::excessive_precision, clippy::approx_constant)]
    fn default() -> Self {
        let observer = |r| TanhGains {
            r,
            ..TanhGains::default()
        };
        let rbf = |error_span, rate_span| RbfGains {
            learning_rate: 4.0,
            width: 1.0,
            error_span,
            rate_span,
            ..RbfGains::default()
        };
        let eta = |rate, initial| EtaGains {
            rate,
            initial,
            ..EtaGains::default()
        };
        Self {
            position: NnLoopGains {
                surface: SurfaceGains {
                    alpha: Vec3::repeat(1.4142135623730951),
                    beta: Vec3::repeat(1.414213562373095),
                    ..SurfaceGains::default()
                },
                k1: Vec3::repeat(16.0),
                boundary_layer: Vec3::zeros(),
                observer: observer(56.568542494923804),
                rbf: rbf(0.5, 1.0),
                eta: eta(0.003125, 0.0125),
                freeze_when_saturated: false,
                twisting_rate: Vec3::zeros(),
                network_input: NetworkInput::Error,
            },
            attitude: NnLoopGains {
                surface: SurfaceGains {
                    alpha: Vec3::repeat(16.0),
                    beta: Vec3::repeat(0.5),
                    ..SurfaceGains::default()
                },
                k1: Vec3::repeat(40.0),
                boundary_layer: Vec3::zeros(),
                observer: observer(40.0),
                rbf: rbf(0.2, 2.0),
                eta: eta(0.1, 0.1),
                freeze_when_saturated: false,
                twisting_rate: Vec3::zeros(),
                network_input: NetworkInput::Error,
            },
            cascade: CascadeGains::default(),
        }
    }
}

cascade_gains! {
    /// Checks every gain once.
    ///
    /// # Errors
    /// See [`NnLoopGains::validate`] and [`CascadeGains::validate`].
    NnNftsmcGains,
    NnLoopGains,
    NN_NFTSMC_KEYS
}

impl FlightRule for NnNftsmcGains {
    /// Flight gains for the vehicle `params` at `rate_hz` with the expected state estimate `sensing`
    /// ([`FlightDesign::with_sensing`], the module docs of [`crate::flight`]).
    ///
    /// # Errors
    /// See [`FlightDesign::with_sensing`].
    fn for_vehicle_sensing(
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        let design = FlightDesign::with_sensing(params, rate_hz, sensing)?;
        let defaults = NnNftsmcGains::default();
        let build = |l: &LoopDesign, spans: &RbfGains| {
            let (surface, k1, layer) = design.surface(l);
            NnLoopGains {
                surface,
                k1: Vec3::repeat(k1),
                boundary_layer: Vec3::repeat(layer),
                observer: l.observer,
                rbf: RbfGains {
                    learning_rate: 1.0,
                    leakage: 0.1,
                    weight_bound: l.weight_bound,
                    ..*spans
                },
                eta: EtaGains {
                    rate: 0.01,
                    initial: ETA_START * l.eta_max,
                    leakage: 0.1,
                    bound: l.eta_max,
                    per_channel: true,
                },
                freeze_when_saturated: true,
                twisting_rate: Vec3::zeros(),
                network_input: NetworkInput::Error,
            }
        };
        let [position, attitude] = design.loops(params.gravity);
        let gains = Self {
            position: build(&position, &defaults.position.rbf),
            attitude: build(&attitude, &defaults.attitude.rbf),
            cascade: design.cascade(),
        };
        gains.validate()?;
        Ok(gains)
    }
}

/// The NN-NFTSMC cascade with `N` neurons per channel.
pub type NnNftsmcWith<const N: usize> = Cascade<NnNftsmcLaw<N>, NnNftsmcLaw<N>>;

/// The NN-NFTSMC cascade (controller name `"nn-nftsmc"`), [`DEFAULT_NEURONS`] neurons per channel.
pub type NnNftsmc = NnNftsmcWith<DEFAULT_NEURONS>;

impl<const N: usize> Cascade<NnNftsmcLaw<N>, NnNftsmcLaw<N>> {
    /// The NN-NFTSMC cascade for the `nominal` model.
    ///
    /// # Errors
    /// [`crate::Error`] naming the first invalid gain (see [`NnNftsmcGains::validate`]) or nominal parameter.
    pub fn new(nominal: &QuadrotorParams, gains: &NnNftsmcGains) -> Result<Self> {
        gains.validate()?;
        nominal.validate()?;
        Cascade::from_validated_laws(
            "nn-nftsmc",
            nominal,
            &gains.cascade,
            NnNftsmcLaw::from_validated(&gains.position),
            NnNftsmcLaw::from_validated(&gains.attitude),
        )
    }
}

//! Known-bound NFTSMC (seed eq. 21, SPEC §2.2): the paper's ablation, with a fixed switching gain `K2` that
//! must exceed the bound of the lumped uncertainty.
//!
//! Per loop, in the form `ẍ = F + G u + D + d` (eq. 8), on the surface of [`crate::surface`] (eq. 15):
//!
//! ```text
//! u = −G⁻¹ [ F − ẍ_d + (βγ2)⁻¹ (1 + αγ1|e|^(γ1−1)) sig^(2−γ2)(ė) + K1 s + K2 sign(s) ]
//! ⇒ ṡ = βγ2 |ė|^(γ2−1) ( D + d − K1 s − K2 sign(s) ),   K2 ≥ bound(D + d) + δ
//! ```
//!
//! The sign of `ẍ_d` is eq. 21's (eq. 18's is a typo). [`NftsmcLaw`] is the [`LoopLaw`]; [`Nftsmc`] is the
//! cascade with it in both loops (controller name `"nftsmc"`).

use crate::cascade::{cascade_gains, Cascade, CascadeGains, LoopInput, LoopLaw};
use crate::controller::LoopDiagnostics;
use crate::error::{self, Result};
use crate::flight::FlightRule;
use crate::gains::{self, GainTable};
use crate::nn_nftsmc::{NnLoopGains, NnNftsmcGains};
use crate::noise::SensorNoise;
use crate::params::QuadrotorParams;
use crate::surface::{self, Surface, SurfaceGains};
use crate::{Real, Vec3};

/// Gains of one known-bound NFTSMC loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NftsmcLoopGains {
    /// The surface (eq. 15).
    pub surface: SurfaceGains,
    /// `K1 > 0` per channel [1/s²]: acceleration per unit of `s` (which has the loop's unit).
    pub k1: Vec3,
    /// `K2 ≥ 0` per channel [loop unit / s²]: the assumed bound of the lumped uncertainty `D + d`.
    pub k2: Vec3,
    /// Boundary layer `ε` per channel (`tanh(s/ε)` in place of `sign(s)`; 0 = `sign`, the paper's).
    pub boundary_layer: Vec3,
}

impl NftsmcLoopGains {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`crate::Error`] naming `gamma2`, `gamma1`, `alpha`, `beta` (see [`SurfaceGains::validate`]), `k1`
    /// (not positive), `k2` or `boundary_layer` (negative), or any of them not finite.
    pub fn validate(&self) -> Result<()> {
        self.surface.validate()?;
        error::positive3("k1", &self.k1)?;
        error::non_negative3("k2", &self.k2)?;
        error::non_negative3("boundary_layer", &self.boundary_layer)
    }
}

gains::tunable! {
    NftsmcLoopGains {
        "" => surface: SurfaceGains,
        "k1" => k1,
        "k2" => k2,
        "boundary_layer" => boundary_layer,
    }
}

/// The per-loop gain keys.
pub const NFTSMC_LOOP_KEYS: &[&str] = <NftsmcLoopGains as GainTable>::KEYS;

/// The known-bound NFTSMC law of one loop (eq. 21). Stateless apart from its gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NftsmcLaw {
    surface: Surface,
    k1: Vec3,
    k2: Vec3,
    boundary_layer: Vec3,
}

impl NftsmcLaw {
    /// A law with validated gains.
    ///
    /// # Errors
    /// See [`NftsmcLoopGains::validate`].
    pub fn new(gains: &NftsmcLoopGains) -> Result<Self> {
        gains.validate()?;
        Ok(Self::from_validated(gains))
    }

    /// [`NftsmcLaw::new`] for gains the caller has validated ([`NftsmcLoopGains::validate`]).
    pub(crate) fn from_validated(gains: &NftsmcLoopGains) -> Self {
        Self {
            surface: Surface::from_validated(gains.surface),
            k1: gains.k1,
            k2: gains.k2,
            boundary_layer: gains.boundary_layer,
        }
    }

    /// The surface.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }
}

impl LoopLaw for NftsmcLaw {
    fn step(&mut self, input: &LoopInput, _dt: Real) -> LoopDiagnostics {
        let terms = self.surface.evaluate(&input.error, &input.error_rate);
        let equivalent =
            -(input.model_acceleration - input.reference_acceleration + terms.equivalent);
        let switching = -(self.k1.component_mul(&terms.s)
            + self
                .k2
                .component_mul(&surface::switching(&terms.s, &self.boundary_layer)));
        LoopDiagnostics {
            error: input.error,
            s: terms.s,
            equivalent,
            switching,
            nn_estimate: Vec3::zeros(),
            observer_estimate: Vec3::zeros(),
            eta_hat: self.k2,
            output: equivalent + switching,
        }
    }

    fn reset(&mut self) {}
}

/// Gains of the known-bound NFTSMC cascade.
///
/// The seed's Table 1 (its gains) is lost in the source. The surfaces and `K1` are those of
/// [`NnNftsmcGains::default`] (so the ablation differs only in the switching term); `K2` is
/// not tuned but set from the bounds of sims 1–3, as the law requires: position `K2 = 2 m/s²` (0.5 m/s²
/// disturbance plus the 15 % mass error on `g`, ≈ 1.3 m/s²), attitude `K2 = 30 rad/s²` (sim 1's 0.1 N m
/// torque over `J0` ≈ 26 rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NftsmcGains {
    /// Position loop, channels `(x, y, z)`, units m.
    pub position: NftsmcLoopGains,
    /// Attitude loop, channels `(φ, θ, ψ)`, units rad.
    pub attitude: NftsmcLoopGains,
    /// The cascade's part (see [`CascadeGains`]).
    pub cascade: CascadeGains,
}

impl Default for NftsmcGains {
    /// The surfaces, `K1` and cascade limits of [`NnNftsmcGains::default`] (read from it, so the ablation
    /// follows the tuned set); `K2` from the scenarios' bounds (see the type's docs).
    fn default() -> Self {
        let nn = NnNftsmcGains::default();
        let with_k2 = |l: &NnLoopGains, k2| NftsmcLoopGains {
            surface: l.surface,
            k1: l.k1,
            k2: Vec3::repeat(k2),
            boundary_layer: l.boundary_layer,
        };
        Self {
            position: with_k2(&nn.position, 2.0),
            attitude: with_k2(&nn.attitude, 30.0),
            cascade: nn.cascade,
        }
    }
}

cascade_gains! {
    /// Checks every gain once.
    ///
    /// # Errors
    /// See [`NftsmcLoopGains::validate`] and [`CascadeGains::validate`].
    NftsmcGains,
    NftsmcLoopGains,
    NFTSMC_KEYS
}

impl FlightRule for NftsmcGains {
    /// Flight gains for the known-bound ablation: NN-NFTSMC's flight surfaces, `K1`, boundary layers and
    /// cascade, with `K2` at NN-NFTSMC's `η̂` bound (the module docs of [`crate::flight`]).
    ///
    /// # Errors
    /// See [`FlightDesign::with_sensing`](crate::flight::FlightDesign::with_sensing).
    fn for_vehicle_sensing(
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        let nn = NnNftsmcGains::for_vehicle_sensing(params, rate_hz, sensing)?;
        let with_k2 = |l: &NnLoopGains| NftsmcLoopGains {
            surface: l.surface,
            k1: l.k1,
            k2: Vec3::repeat(l.eta.bound),
            boundary_layer: l.boundary_layer,
        };
        let gains = Self {
            position: with_k2(&nn.position),
            attitude: with_k2(&nn.attitude),
            cascade: nn.cascade,
        };
        gains.validate()?;
        Ok(gains)
    }
}

/// The known-bound NFTSMC cascade (controller name `"nftsmc"`).
pub type Nftsmc = Cascade<NftsmcLaw, NftsmcLaw>;

impl Cascade<NftsmcLaw, NftsmcLaw> {
    /// The known-bound NFTSMC cascade for the `nominal` model.
    ///
    /// # Errors
    /// [`crate::Error`] naming the first invalid gain (see [`NftsmcGains::validate`]) or nominal parameter.
    pub fn new(nominal: &QuadrotorParams, gains: &NftsmcGains) -> Result<Self> {
        gains.validate()?;
        nominal.validate()?;
        Cascade::from_validated_laws(
            "nftsmc",
            nominal,
            &gains.cascade,
            NftsmcLaw::from_validated(&gains.position),
            NftsmcLaw::from_validated(&gains.attitude),
        )
    }
}

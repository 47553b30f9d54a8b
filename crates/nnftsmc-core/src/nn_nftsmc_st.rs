//! `nn-nftsmc-st`: a continuous NN-NFTSMC — the paper's law (see [`crate::nn_nftsmc`]) with its
//! discontinuities taken out, for the chattering the reproduction measured (torque total variation 32 and
//! 12.8 N m/s in sims 2–3 against SOSMC's 1.2 and 1.4; spikes to ±10 N m at the reference's segment changes).
//!
//! Three changes, everything else (surface, TANH-NTD observer, RBF network and its law, adaptive `η̂`,
//! cascade) as in `nn-nftsmc`:
//!
//! 1. **Super-twisting reaching term** in place of `η̂ sign(s)` (Levant, "Sliding order and sliding accuracy
//!    in sliding mode control", *Int. J. Control* 58(6), 1993; Lyapunov analysis: Moreno & Osorio, "Strict
//!    Lyapunov functions for the super-twisting algorithm", *IEEE TAC* 57(4), 2012), per channel
//!
//!    ```text
//!    η̂ sig^½(s/ε) + w,   ẇ = ω η̂ sign(s)
//!    ```
//!
//!    continuous in time (the discontinuity is integrated), and, through its integral `w`, exact for a slowly
//!    varying residual that the observer and the network leave — where a boundary layer `tanh(s/ε)` alone
//!    leaves a steady error. The gains scale with the paper's adaptive `η̂` (eq. 36), which grows while the
//!    state is off the surface, as in the adaptive super-twisting of Shtessel, Taleb & Plestan ("A novel
//!    adaptive-gain supertwisting sliding mode controller", *Automatica* 48(5), 2012). `w` is frozen with
//!    the adaptation while the actuators saturate (anti-windup). Recorded: in the NFTSM's `ṡ` the input
//!    enters through `β γ2 |ė|^(γ2−1)`, which vanishes at `ė = 0`, so the super-twisting's finite-time proof
//!    does not carry over as it stands; the variant's claims here are measured, not proven.
//! 2. **`γ2 = 1.2`** in both loops (the paper's 5/3): the equivalent control's `sig^(2−γ2)(ė)` has the
//!    unbounded slope `(2 − γ2)|ė|^(1−γ2)` at `ė = 0`; at 1 kHz with `2 − γ2 = 1/3` it sustains a period-two
//!    oscillation of the command whatever the switching term (measured in sim 2 with a boundary layer:
//!    roll and pitch torque TV 8.8 and 8.6 N m/s from the position loop, yaw alternating between two values
//!    every step). With `2 − γ2 = 0.8` it is gone (sim 2: 18 → 0.45 N m/s). The surface is still the
//!    nonsingular fast terminal one (`1 < γ2 < 2`, `γ1 > γ2`).
//! 3. **Reference smoothing** ([`crate::cascade::CascadeGains::reference_smoothing`]): every jump of the
//!    position or yaw reference or of their rates reaches the loops as a continuous transition, so the
//!    surface does not jump at a segment change (sim 2's circle starts with a 0.3 m position step); a
//!    smooth reference passes unchanged. Pole `p = ω_p/2`, half the position loop's linearised
//!    bandwidth `ω_p = √(K1 γ2)`.
//!
//! The variant is a preset of NN-NFTSMC: its gains ([`NnNftsmcGains`], the same keys) and its controller
//! (the NN-NFTSMC cascade, [`NnNftsmcSt`] = [`NnNftsmc`]) are NN-NFTSMC's; what makes it the variant is the
//! values, which the registry's row `nn-nftsmc-st` takes from here. Defaults ([`defaults`]): the paper's
//! tuned gains with `γ2 = 1.2`, `ε = 0.01` (m, rad), `ω = 2 /s`, the smoothing above and
//! `freeze_when_saturated`. Flight gains ([`for_vehicle_sensing`]): NN-NFTSMC's (their `γ2` of 1.1 and 1.25
//! and boundary layer are continuous already) with the reference smoothing; the super-twisting term is off
//! there, measured: with the flight rule's larger `η̂` its `sig^½` (unbounded slope at `s = 0`) raised the
//! rigid-body torque TV of sims 2–3 from 0.35–0.7 to 3.6–6.8 N m/s at 1 kHz and 100 Hz for a 1.5–2× smaller
//! steady error.

use crate::error::Result;
use crate::flight::FlightRule;
use crate::math;
use crate::nn_nftsmc::{NnNftsmc, NnNftsmcGains};
use crate::noise::SensorNoise;
use crate::params::QuadrotorParams;
use crate::{Real, Vec3};

/// `γ2` of the variant's surfaces (module docs, 2).
pub const GAMMA2: Real = 1.2;
/// The super-twisting rate `ω` [1/s] of the defaults.
pub const TWISTING_RATE: Real = 2.0;
/// The super-twisting scale `ε` of the defaults (m in the position loop, rad in the attitude loop).
pub const TWISTING_SCALE: Real = 0.01;

/// The `nn-nftsmc-st` controller: the NN-NFTSMC cascade flying the variant's gains ([`defaults`],
/// [`for_vehicle_sensing`]). Through the registry it is named `nn-nftsmc-st`; built alone it is an
/// [`NnNftsmc`] and names itself `nn-nftsmc`.
pub type NnNftsmcSt = NnNftsmc;

/// Gains of `nn-nftsmc-st`: NN-NFTSMC's gains type (the variant is its values, [`defaults`]).
#[deprecated(
    note = "the variant's gains are `NnNftsmcGains`: `NnNftsmcGains::default()` is the paper's law, the \
            variant's defaults are `nn_nftsmc_st::defaults()` and its flight gains \
            `nn_nftsmc_st::for_vehicle_sensing`"
)]
pub type NnNftsmcStGains = NnNftsmcGains;

/// `g` with the reference smoothing's pole `p = ω_p / 2` for its position loop's `K1` and `γ2` (module
/// docs, 3).
fn with_smoothing(mut g: NnNftsmcGains) -> NnNftsmcGains {
    g.cascade.reference_smoothing = 0.5 * math::sqrt(g.position.k1.x * g.position.surface.gamma2);
    g
}

/// The variant's defaults: the paper's tuned NN-NFTSMC gains ([`NnNftsmcGains::default`]) with `γ2 = 1.2`,
/// the super-twisting term (`ω = 2 /s`, `ε = 0.01`), anti-windup, and the reference smoothing `p = ω_p/2`
/// (module docs).
pub fn defaults() -> NnNftsmcGains {
    let mut g = NnNftsmcGains::default();
    for l in [&mut g.position, &mut g.attitude] {
        l.surface.gamma2 = GAMMA2;
        l.boundary_layer = Vec3::repeat(TWISTING_SCALE);
        l.twisting_rate = Vec3::repeat(TWISTING_RATE);
        l.freeze_when_saturated = true;
    }
    with_smoothing(g)
}

/// The variant's flight gains for the vehicle `params` at `rate_hz` with the expected state estimate
/// `sensing`: NN-NFTSMC's ([`NnNftsmcGains::for_vehicle_sensing`]) with the reference smoothing (module
/// docs).
///
/// # Errors
/// As [`NnNftsmcGains::for_vehicle_sensing`].
pub fn for_vehicle_sensing(
    params: &QuadrotorParams,
    rate_hz: Real,
    sensing: &SensorNoise,
) -> Result<NnNftsmcGains> {
    let g = with_smoothing(NnNftsmcGains::for_vehicle_sensing(
        params, rate_hz, sensing,
    )?);
    g.validate()?;
    Ok(g)
}

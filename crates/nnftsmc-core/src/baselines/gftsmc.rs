//! Global fast terminal sliding mode control (GFTSMC) after J.-J. Xiong, G.-B. Zhang, "Global fast dynamic
//! terminal sliding mode control for a quadrotor UAV", ISA Transactions 66 (2017) 233–240 — the seed's
//! Ref. \[31\] and its baseline in sim 1, as SPEC §4 reconstructs it (the seed gives neither its equations nor
//! its gains).
//!
//! Per channel of each loop of the [`Cascade`] (position `x, y, z` and attitude `φ, θ, ψ`), in the loop's
//! form `ë = F + G u − ẍ_d + (D + d)` with `e = x − x_d`:
//!
//! ```text
//! s  = ė + a e + b sig^(q/p)(e),                     a, b > 0,   q < p positive odd integers
//! ṡ  = ë + a ė + b (q/p) |e|^(q/p − 1) ė
//! ṡ  = −φ s − γ sig^(q0/p0)(s)                       (fast terminal reaching law; φ, γ > 0, q0 < p0 odd)
//! G u = −F + ẍ_d − a ė − b (q/p) |e|^(q/p − 1) ė − φ s − γ sig^(q0/p0)(s)
//! ```
//!
//! The first four terms of `G u` are the equivalent control ([`LoopDiagnostics::equivalent`]), the last two
//! the reaching part ([`LoopDiagnostics::switching`]). The cascade turns the position loop's `G u` into
//! thrust and commanded angles (eq. 7–10) and the attitude loop's into `τ = J0 (G u)`.
//!
//! **The singularity.** `q/p − 1 < 0`, so `|e|^(q/p − 1) ė` is unbounded as `e → 0` with `ė ≠ 0` — the
//! singularity the NFTSM surface (SPEC §2.1) avoids. Guard (recorded): `|e|` is clamped from below to the
//! per-channel `singularity_threshold` ε in that term only, which bounds it by `b (q/p) ε^(q/p − 1) |ė|`;
//! [`Gftsmc::singularity_guard`] counts, per channel, the steps on which the clamp changed the term
//! (`|e| < ε` and `ė ≠ 0`).
//!
//! Reconstruction choices (recorded): the same law in both loops with per-loop gains; the reaching law's
//! `sig^(q0/p0)` is continuous (no `sign`), so there is no boundary layer to choose; the geometry, tilt limit,
//! lift floor and the commanded-angle differentiator are the cascade's, shared with NN-NFTSMC.

use crate::cascade::{cascade_gains, Cascade, CascadeGains, LoopInput, LoopLaw};
use crate::controller::LoopDiagnostics;
use crate::error::{self, Error, Result};
use crate::flight::{FlightDesign, FlightRule};
use crate::gains::{self, GainTable};
use crate::noise::SensorNoise;
use crate::params::QuadrotorParams;
use crate::{math, Real, Vec3};

/// Gains of one GFTSMC loop: `a, b, φ, γ, ε` per channel, the exponents shared by the three.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GftsmcLoopGains {
    /// `a > 0` [1/s]: linear term of the surface.
    pub a: Vec3,
    /// `b > 0` [unit^(1 − q/p) / s]: terminal term of the surface.
    pub b: Vec3,
    /// Numerator `q` of the surface exponent (positive odd integer, `q < p`).
    pub q: Real,
    /// Denominator `p` of the surface exponent (positive odd integer).
    pub p: Real,
    /// `φ > 0` [1/s]: linear reaching gain.
    pub phi: Vec3,
    /// `γ ≥ 0` [unit^(1 − q0/p0) / s^(2 − q0/p0)]: terminal reaching gain.
    pub gamma: Vec3,
    /// Numerator `q0` of the reaching exponent (positive odd integer, `q0 < p0`).
    pub q0: Real,
    /// Denominator `p0` of the reaching exponent (positive odd integer).
    pub p0: Real,
    /// `ε > 0` [loop unit]: `|e|` is clamped to at least `ε` in the singular term.
    pub singularity_threshold: Vec3,
}

/// Checks that `v` is a positive odd integer (below 10⁶, so that the integer test is exact).
fn odd(name: &'static str, v: Real) -> Result<()> {
    error::positive(name, v)?;
    let k = v as i64;
    if v > 1.0e6 || k as Real != v || k % 2 != 1 {
        return Err(Error::OutOfRange {
            name,
            value: v,
            rule: "a positive odd integer",
        });
    }
    Ok(())
}

impl GftsmcLoopGains {
    /// Checks the loop's gains, naming errors by their per-loop keys (`a`, `q`, …).
    fn validate(&self) -> Result<()> {
        error::positive3("a", &self.a)?;
        error::positive3("b", &self.b)?;
        odd("q", self.q)?;
        odd("p", self.p)?;
        if self.q >= self.p {
            return Err(Error::Inconsistent {
                name: "q",
                rule: "q < p (surface exponent q/p below 1)",
            });
        }
        error::positive3("phi", &self.phi)?;
        error::non_negative3("gamma", &self.gamma)?;
        odd("q0", self.q0)?;
        odd("p0", self.p0)?;
        if self.q0 >= self.p0 {
            return Err(Error::Inconsistent {
                name: "q0",
                rule: "q0 < p0 (reaching exponent q0/p0 below 1)",
            });
        }
        error::positive3("singularity_threshold", &self.singularity_threshold)?;
        Ok(())
    }
}

gains::tunable! {
    GftsmcLoopGains {
        "a" => a,
        "b" => b,
        "q" => q,
        "p" => p,
        "phi" => phi,
        "gamma" => gamma,
        "q0" => q0,
        "p0" => p0,
        "singularity_threshold" => singularity_threshold,
    }
}

/// The per-loop gain keys.
pub const GFTSMC_LOOP_KEYS: &[&str] = <GftsmcLoopGains as GainTable>::KEYS;

/// Gains of the GFTSMC cascade. Keys for [`Tunable`](crate::Tunable): `position.…` and `attitude.…` followed by one of
/// [`GFTSMC_LOOP_KEYS`], then the cascade's `max_tilt`, `min_lift`, `attitude_filter.{r, a1, a2, b1, b2}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GftsmcGains {
    /// Position loop, channels `(x, y, z)`, unit m.
    pub position: GftsmcLoopGains,
    /// Attitude loop, channels `(φ, θ, ψ)`, unit rad.
    pub attitude: GftsmcLoopGains,
    /// The cascade's part (see [`CascadeGains`]).
    pub cascade: CascadeGains,
}

impl Default for GftsmcGains {
    /// Tuned on the seed's Euler-angle plant with Set A on `scenario::paper(1|2|3)` via `sim::run` (see
    /// `docs/REPRODUCTION.md`), by the rules used for every baseline:
    ///
    /// - linear parts: surface slope `a` and reaching rate `φ` (the poles `−a`, `−φ` of the linear part) in
    ///   attitude at the rotation budget of the PID/SE(3) references (10 and 20 rad/s); in position raised
    ///   on a ×1.25 grid from (2, 4) rad/s, `b` with them, until the mean torque chattering over sims 1–3
    ///   doubled (×2.4 at (2.5, 5)) — one step below the last improving point gives (1.6, 3.2);
    /// - reaching gain `γ` above the scenarios' uncertainty bound, as for NFTSMC's `K2`: position 3 m/s²
    ///   (0.5 m/s² disturbance plus 15 % mass error ≈ 1.7 m/s² on z), attitude 30 rad/s² (sim 1's 0.1 N m on
    ///   `Ix = 3.8e-3 kg m²` is 26 rad/s²); doubling the attitude `γ` doubles the torque chattering and
    ///   changes the errors by under 1 %;
    /// - terminal weight `b` with `b sig^(q/p)(e)` equal to `a e` at `|e| = 1 m` in position (`b = a`);
    ///   in attitude `b = a/2`, where `b = a` raised the chattering by 60 % for no gain in accuracy;
    /// - exponents `q/p = q0/p0 = 3/5`; guard `ε = 10⁻³` (m, rad): with `ε = 10⁻⁷` the errors are the same
    ///   and the torque chattering is ten times larger.
    fn default() -> Self {
        Self {
            position: GftsmcLoopGains {
                a: Vec3::repeat(1.6),
                b: Vec3::repeat(1.6),
                q: 3.0,
                p: 5.0,
                phi: Vec3::repeat(3.2),
                gamma: Vec3::repeat(3.0),
                q0: 3.0,
                p0: 5.0,
                singularity_threshold: Vec3::repeat(1e-3),
            },
            attitude: GftsmcLoopGains {
                a: Vec3::repeat(10.0),
                b: Vec3::repeat(5.0),
                q: 3.0,
                p: 5.0,
                phi: Vec3::repeat(20.0),
                gamma: Vec3::repeat(30.0),
                q0: 3.0,
                p0: 5.0,
                singularity_threshold: Vec3::repeat(1e-3),
            },
            cascade: CascadeGains::default(),
        }
    }
}

cascade_gains! {
    /// Checks every gain once.
    ///
    /// # Errors
    /// [`Error`] naming the key, e.g. `"position.a"`: `a`, `b`, `phi`, `singularity_threshold` positive,
    /// `gamma` non-negative, `q, p, q0, p0` positive odd integers with `q < p`, `q0 < p0`; then the cascade's
    /// (see [`CascadeGains::validate`]).
    GftsmcGains,
    GftsmcLoopGains,
    GFTSMC_KEYS
}

impl FlightRule for GftsmcGains {
    /// Flight gains for GFTSMC: the linear surface slope `a` and reaching rate `φ` at the loop's bandwidth
    /// (poles `−a`, `−φ`), the terminal weight `b = a/4`, the terminal reaching gain `γ` at NN-NFTSMC's `η̂`
    /// bound, the singularity guard at 1 cm (10 mrad), the flight cascade (the module docs of
    /// [`crate::flight`]).
    ///
    /// # Errors
    /// See [`FlightDesign::with_sensing`].
    fn for_vehicle_sensing(
        params: &QuadrotorParams,
        rate_hz: Real,
        sensing: &SensorNoise,
    ) -> Result<Self> {
        let design = FlightDesign::with_sensing(params, rate_hz, sensing)?;
        let defaults = GftsmcGains::default();
        let [position, attitude] = design.loops(params.gravity).map(|l| GftsmcLoopGains {
            a: Vec3::repeat(l.bandwidth),
            b: Vec3::repeat(0.25 * l.bandwidth),
            phi: Vec3::repeat(l.bandwidth),
            gamma: Vec3::repeat(l.eta_max),
            singularity_threshold: Vec3::repeat(1e-2),
            ..defaults.position
        });
        let gains = Self {
            position,
            attitude,
            cascade: design.cascade(),
        };
        gains.validate()?;
        Ok(gains)
    }
}

/// The GFTSMC law of one loop: stateless apart from the singularity-guard counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GftsmcLaw {
    gains: GftsmcLoopGains,
    guarded: [u64; 3],
}

impl GftsmcLaw {
    fn new(gains: &GftsmcLoopGains) -> Self {
        Self {
            gains: *gains,
            guarded: [0; 3],
        }
    }

    /// Per channel, the steps on which the singularity guard changed the equivalent control.
    pub fn guarded_steps(&self) -> [u64; 3] {
        self.guarded
    }
}

impl LoopLaw for GftsmcLaw {
    fn step(&mut self, input: &LoopInput, _dt: Real) -> LoopDiagnostics {
        let g = &self.gains;
        let (e, de) = (&input.error, &input.error_rate);
        let ratio = g.q / g.p;
        let mut terminal_rate = Vec3::zeros();
        let mut s = Vec3::zeros();
        for i in 0..3 {
            let magnitude = math::abs(e[i]);
            if magnitude < g.singularity_threshold[i] && de[i] != 0.0 {
                self.guarded[i] += 1;
            }
            let clamped = magnitude.max(g.singularity_threshold[i]);
            terminal_rate[i] = g.b[i] * ratio * math::powf(clamped, ratio - 1.0) * de[i];
            s[i] = de[i] + g.a[i] * e[i] + g.b[i] * math::sig(e[i], ratio);
        }
        let equivalent = -input.model_acceleration + input.reference_acceleration
            - g.a.component_mul(de)
            - terminal_rate;
        let switching =
            -(g.phi.component_mul(&s) + g.gamma.component_mul(&math::sig3(&s, g.q0 / g.p0)));
        LoopDiagnostics {
            error: *e,
            s,
            equivalent,
            switching,
            eta_hat: g.gamma,
            output: equivalent + switching,
            ..LoopDiagnostics::default()
        }
    }

    fn reset(&mut self) {
        self.guarded = [0; 3];
    }
}

/// How often the singularity guard was active since construction or the last reset: per channel, the
/// number of steps on which `|e| < ε` with `ė ≠ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GuardCounts {
    /// Position loop, `(x, y, z)`.
    pub position: [u64; 3],
    /// Attitude loop, `(φ, θ, ψ)`.
    pub attitude: [u64; 3],
}

/// The GFTSMC cascade (controller name `"gftsmc"`).
pub type Gftsmc = Cascade<GftsmcLaw, GftsmcLaw>;

impl Cascade<GftsmcLaw, GftsmcLaw> {
    /// The GFTSMC cascade for the `nominal` model.
    ///
    /// # Errors
    /// [`Error`] naming the first invalid gain (see [`GftsmcGains::validate`]) or nominal parameter.
    pub fn new(nominal: &QuadrotorParams, gains: &GftsmcGains) -> Result<Self> {
        gains.validate()?;
        nominal.validate()?;
        Cascade::from_validated_laws(
            "gftsmc",
            nominal,
            &gains.cascade,
            GftsmcLaw::new(&gains.position),
            GftsmcLaw::new(&gains.attitude),
        )
    }

    /// How often the singularity guard was active (see [`GuardCounts`]).
    pub fn singularity_guard(&self) -> GuardCounts {
        GuardCounts {
            position: self.position_law().guarded_steps(),
            attitude: self.attitude_law().guarded_steps(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> GftsmcLaw {
        GftsmcLaw::new(&GftsmcGains::default().position)
    }

    #[test]
    fn reaching_law_holds_for_the_nominal_model() {
        // ë = F + G u − ẍ_d; with G u from the law, ṡ = ë + a ė + b (q/p)|e|^(q/p−1) ė equals the reaching law.
        let mut l = law();
        let input = LoopInput {
            error: Vec3::new(0.3, -0.2, 0.05),
            error_rate: Vec3::new(-0.1, 0.4, 0.0),
            model_acceleration: Vec3::new(0.02, -0.01, 0.0),
            reference_acceleration: Vec3::new(0.5, 0.0, -0.3),
            ..LoopInput::default()
        };
        let d = l.step(&input, 0.0);
        let g = GftsmcGains::default().position;
        let ratio = g.q / g.p;
        for i in 0..3 {
            let (e, de) = (input.error[i], input.error_rate[i]);
            let dde = input.model_acceleration[i] + d.output[i] - input.reference_acceleration[i];
            let s_dot = dde + g.a[i] * de + g.b[i] * ratio * math::abs_pow(e, ratio - 1.0) * de;
            let reaching = -g.phi[i] * d.s[i] - g.gamma[i] * math::sig(d.s[i], g.q0 / g.p0);
            assert!((s_dot - reaching).abs() < 1e-4, "channel {i}");
        }
        assert_eq!(l.guarded_steps(), [0; 3]);
    }

    #[test]
    fn guard_bounds_the_singular_term_and_counts() {
        let mut l = law();
        let input = LoopInput {
            error: Vec3::new(0.0, 1e-9, 0.5),
            error_rate: Vec3::new(1.0, 1.0, 1.0),
            ..LoopInput::default()
        };
        let d = l.step(&input, 0.0);
        assert!(d.output.iter().all(|v| v.is_finite()));
        let g = GftsmcGains::default().position;
        let bound = g.b.x * g.q / g.p * math::powf(g.singularity_threshold.x, g.q / g.p - 1.0);
        assert!((d.equivalent.x + g.a.x + bound).abs() < 1e-3 * bound);
        assert_eq!(l.guarded_steps(), [1, 1, 0]);
        l.reset();
        assert_eq!(l.guarded_steps(), [0; 3]);
    }
}

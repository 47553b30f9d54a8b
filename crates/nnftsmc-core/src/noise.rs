//! Sensor noise: a small deterministic pseudo-random generator and Gaussian measurement noise on the state.
//!
//! **Generator.** [`Rng`] is xoshiro256** (Blackman & Vigna 2018) seeded through SplitMix64, so any `u64`
//! seed, 0 included, gives a well-mixed state, and consecutive seeds give unrelated streams. It uses only
//! integer arithmetic, so a seed gives the same bits on every platform, in `std` and `no_std` builds alike.
//! Uniform samples take the top `MANTISSA_DIGITS` bits (53 for `f64`, 24 for `f32`); Gaussian samples come
//! from the Box–Muller transform through [`crate::math`]:
//!
//! ```text
//! u1 ∈ (0, 1], u2 ∈ [0, 1):   n1 = √(−2 ln u1) cos(2π u2),   n2 = √(−2 ln u1) sin(2π u2)
//! ```
//!
//! (`n2` is kept for the next call). The samples are bounded, `|n| ≤ √(2 · 53 ln 2) ≈ 8.6` (`≈ 5.8` in
//! `f32`), so noise never makes a measurement non-finite.
//!
//! **Noise model.** [`SensorNoise`] gives one standard deviation per measured quantity, in SI units, per
//! sample: every control step, each of the twelve state components gets an independent `N(0, σ²)` added.
//! This is discrete white noise; a sensor specified by a noise density `σ_d` [unit/√Hz] sampled at `1/dt`
//! with its Nyquist bandwidth has `σ = σ_d / √(2 dt)`. The controller sees the noisy state; the plant and
//! the metrics keep the true one (see [`crate::sim`]).

use crate::error::{self, Result};
use crate::state::State;
use crate::{math, Real, Vec3};

/// One step of SplitMix64: advances `state` and returns the next output (used to seed [`Rng`] and to derive
/// independent seeds from one).
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256**, seeded by SplitMix64: deterministic, `no_std`, 32 bytes of state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    /// The second Box–Muller sample, returned by the next [`Rng::gaussian`].
    spare: Option<Real>,
}

impl Rng {
    /// The generator for `seed`.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        // SplitMix64 is a bijection of its counter, so the four words are never all zero.
        Self { s, spare: None }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform on `[0, 1)`, with the resolution of [`Real`]'s mantissa.
    pub fn uniform(&mut self) -> Real {
        let bits = Real::MANTISSA_DIGITS;
        let scale = 1.0 / (1u64 << bits) as Real;
        (self.next_u64() >> (64 - bits)) as Real * scale
    }

    /// Uniform on `[lo, hi)` (`lo` when `hi <= lo`).
    pub fn uniform_in(&mut self, lo: Real, hi: Real) -> Real {
        let u = self.uniform();
        if hi > lo {
            (lo + (hi - lo) * u).min(hi)
        } else {
            lo
        }
    }

    /// A standard normal sample (Box–Muller, see the module's docs).
    pub fn gaussian(&mut self) -> Real {
        if let Some(n) = self.spare.take() {
            return n;
        }
        // math note: 1 − u ∈ (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = math::sqrt(-2.0 * math::ln(u1));
        let (s, c) = math::sin_cos(2.0 * math::PI * u2);
        self.spare = Some(r * s);
        r * c
    }

    /// Three independent standard normal samples.
    pub fn gaussian3(&mut self) -> Vec3 {
        let x = self.gaussian();
        let y = self.gaussian();
        let z = self.gaussian();
        Vec3::new(x, y, z)
    }
}

/// Standard deviations of the measurement noise, per sample, and the seed of its generator. Zero (the
/// default) means exact measurements.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorNoise {
    /// On each position component [m].
    pub position: Real,
    /// On each velocity component [m/s].
    pub velocity: Real,
    /// On each Euler angle [rad].
    pub attitude: Real,
    /// On each Euler-angle rate [rad/s].
    pub attitude_rate: Real,
    /// Seed of the generator.
    pub seed: u64,
}

impl SensorNoise {
    /// No noise.
    pub fn none() -> Self {
        Self::default()
    }

    /// True when every standard deviation is zero.
    pub fn is_zero(&self) -> bool {
        self.position == 0.0
            && self.velocity == 0.0
            && self.attitude == 0.0
            && self.attitude_rate == 0.0
    }

    /// The same standard deviations with another seed.
    pub fn with_seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }

    /// Checks every standard deviation once.
    ///
    /// # Errors
    /// [`crate::Error`] naming `noise.position`, `noise.velocity`, `noise.attitude` or `noise.attitude_rate`
    /// when it is negative or not finite.
    pub fn validate(&self) -> Result<()> {
        error::non_negative("noise.position", self.position)?;
        error::non_negative("noise.velocity", self.velocity)?;
        error::non_negative("noise.attitude", self.attitude)?;
        error::non_negative("noise.attitude_rate", self.attitude_rate)?;
        Ok(())
    }
}

/// A noisy sensor: the true state plus [`SensorNoise`], one draw per call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    noise: SensorNoise,
    rng: Rng,
}

impl Sensor {
    /// A sensor with validated noise, its generator at the start of the seed's stream.
    ///
    /// # Errors
    /// See [`SensorNoise::validate`].
    pub fn new(noise: SensorNoise) -> Result<Self> {
        noise.validate()?;
        Ok(Self {
            noise,
            rng: Rng::new(noise.seed),
        })
    }

    /// The noise it adds.
    pub fn noise(&self) -> &SensorNoise {
        &self.noise
    }

    /// Restarts the generator at the start of the seed's stream.
    pub fn reset(&mut self) {
        self.rng = Rng::new(self.noise.seed);
    }

    /// The measurement of `state`: `state` itself, bit for bit, when the noise is zero (no sample is drawn);
    /// otherwise each component plus its own `N(0, σ²)` sample, always twelve samples in the order position,
    /// velocity, attitude, attitude rate (so that changing one standard deviation leaves the others'
    /// samples unchanged).
    pub fn measure(&mut self, state: &State) -> State {
        if self.noise.is_zero() {
            return *state;
        }
        let n = &self.noise;
        let position = state.position + self.rng.gaussian3() * n.position;
        let velocity = state.velocity + self.rng.gaussian3() * n.velocity;
        let attitude = state.attitude + self.rng.gaussian3() * n.attitude;
        let attitude_rate = state.attitude_rate + self.rng.gaussian3() * n.attitude_rate;
        State {
            position,
            velocity,
            attitude,
            attitude_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_outputs() {
        // The published first outputs of SplitMix64 for seed 1234567.
        let mut s = 1_234_567u64;
        assert_eq!(splitmix64(&mut s), 6_457_827_717_110_365_317);
        assert_eq!(splitmix64(&mut s), 3_203_168_211_198_807_973);
        assert_eq!(splitmix64(&mut s), 9_817_491_932_198_370_423);
    }

    #[test]
    fn xoshiro_matches_the_reference_outputs() {
        // xoshiro256** from the state [1, 2, 3, 4]: the published test vector (as in rand_xoshiro).
        let mut r = Rng {
            s: [1, 2, 3, 4],
            spare: None,
        };
        let expected: [u64; 6] = [
            11_520,
            0,
            1_509_978_240,
            1_215_971_899_390_074_240,
            1_216_172_134_540_287_360,
            607_988_272_756_665_600,
        ];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn same_seed_same_stream_other_seed_other_stream() {
        let (mut a, mut b, mut c) = (Rng::new(7), Rng::new(7), Rng::new(8));
        let mut differ = 0;
        for _ in 0..100 {
            let x = a.next_u64();
            assert_eq!(x, b.next_u64());
            differ += usize::from(x != c.next_u64());
        }
        assert_eq!(differ, 100);
    }

    #[test]
    fn uniform_stays_in_range() {
        let mut r = Rng::new(0);
        for _ in 0..10_000 {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            let v = r.uniform_in(-0.3, 0.3);
            assert!((-0.3..=0.3).contains(&v));
        }
        assert_eq!(r.uniform_in(2.0, 1.0), 2.0);
    }

    #[test]
    fn gaussian_has_unit_moments() {
        let mut r = Rng::new(42);
        let n = 200_000;
        let (mut sum, mut sum_sq, mut sum_4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            // accumulate in f64 in both builds (a no-op conversion in the f64 one)
            #[allow(clippy::useless_conversion)]
            let g = f64::from(r.gaussian());
            sum += g;
            sum_sq += g * g;
            sum_4 += g * g * g * g;
        }
        let n = n as f64;
        let mean = sum / n;
        let var = sum_sq / n - mean * mean;
        // standard errors: mean 1/√n ≈ 2.2e-3, variance √(2/n) ≈ 3.2e-3, fourth moment √(96/n) ≈ 0.022
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        assert!((sum_4 / n - 3.0).abs() < 0.1, "fourth moment {}", sum_4 / n);
    }

    #[test]
    fn zero_noise_measures_exactly() {
        let state = State {
            position: Vec3::new(1.0, 2.0, 3.0),
            velocity: Vec3::new(-0.1, 0.2, 0.0),
            ..State::default()
        };
        let mut s = Sensor::new(SensorNoise::none().with_seed(9)).unwrap();
        assert_eq!(s.measure(&state), state);
    }

    #[test]
    fn noise_is_per_quantity_and_reproducible() {
        let noise = SensorNoise {
            position: 0.01,
            seed: 3,
            ..SensorNoise::default()
        };
        let mut a = Sensor::new(noise).unwrap();
        let state = State::default();
        let m1 = a.measure(&state);
        assert!(m1.position.amax() > 0.0 && m1.position.amax() < 0.1);
        assert_eq!(m1.velocity, Vec3::zeros());
        assert_eq!(m1.attitude_rate, Vec3::zeros());
        let m2 = a.measure(&state);
        assert_ne!(m1, m2);
        a.reset();
        assert_eq!(a.measure(&state), m1);
    }

    #[test]
    fn bad_noise_is_named() {
        let bad = SensorNoise {
            attitude_rate: -1.0,
            ..SensorNoise::default()
        };
        assert_eq!(
            Sensor::new(bad).unwrap_err().parameter(),
            "noise.attitude_rate"
        );
        let bad = SensorNoise {
            velocity: Real::NAN,
            ..SensorNoise::default()
        };
        assert_eq!(bad.validate().unwrap_err().parameter(), "noise.velocity");
    }
}

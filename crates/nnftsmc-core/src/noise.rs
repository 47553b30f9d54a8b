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
//!
//! **State-estimate model.** A flight controller is given an *estimate* (an EKF's, or a motion-capture
//! system's), whose error is not only white: each channel (position, velocity, attitude, attitude rate) of
//! [`SensorNoise`] can add, per component, a [`Correlated`] error
//!
//! ```text
//! m_{k+1} = φ m_k + σ_m √(1 − φ²) w_k,   φ = e^(−dt/τ),   m_0 ~ N(0, σ_m²)     (first-order Gauss–Markov)
//! b ~ N(0, σ_b²), drawn once per run                                          (a run-constant bias)
//! measured = true + σ_w n_k + m_k + b
//! ```
//!
//! with `σ_w` the white part above, `σ_m` the Markov part's stationary standard deviation, `τ` its
//! correlation time and `σ_b` the bias's. The correlated parts come from a second generator seeded from the
//! same seed (so the white samples of a seed are the same with or without them) and are drawn only when
//! some correlated part is non-zero (always 24 samples at the start and 12 per step then, in the channel
//! order above, so that changing one channel leaves the others' samples unchanged). Nothing allocates.
//!
//! **Presets** ([`SensorNoise::preset`], [`PRESETS`]); figures per component, the sources and how they were
//! turned into the model (the attitude-rate channel is the Euler-angle rate, equal to the body rate near
//! level flight):
//!
//! | preset | position | velocity | attitude | attitude rate |
//! |---|---|---|---|---|
//! | `perfect` | 0 | 0 | 0 | 0 |
//! | `mocap` | white 0.1 mm, Markov 0.5 mm / 1 s, bias 0.15 mm | white 15 mm/s | white 0.1°, bias 0.1° | white 5 mrad/s, bias 2 mrad/s |
//! | `ekf-mocap` (the default of the flight rule) | white 2 mm, Markov 1 mm / 1 s | white 20 mm/s, Markov 5 mm/s / 0.5 s | white 0.3°, bias 0.2° | white 20 mrad/s, bias 2 mrad/s |
//! | `ekf-gnss` | white 20 mm, Markov 0.5 m / 60 s | white 50 mm/s, Markov 20 mm/s / 5 s | white 0.3°, bias 0.5° | white 20 mrad/s, bias 5 mrad/s |
//!
//! - `mocap`: marker motion capture (Vicon/OptiTrack class) with the velocity a finite difference of the
//!   positions at 100 Hz and the attitude rate from the vehicle's gyro. Merriaux et al., "A Study of Vicon
//!   System Positioning Performance", Sensors 17(7):1591, 2017, measured a static mean absolute error of
//!   0.15 mm (the bias) with a variability below 0.025 mm, and an error below 2 mm in motion (the Markov part,
//!   2 mm ≈ 4σ); 0.1 mm white is an upper bound of that variability over a flying volume. The difference of
//!   two 0.1 mm samples 10 ms apart has `√2 · 0.1 mm / 10 ms ≈ 14 mm/s` (15 mm/s); the attitude from a marker
//!   constellation a few tenths of a degree across (0.1°); the gyro: a MEMS rate sensor's noise density
//!   (≈ 0.01 °/s/√Hz, BMI088 / ICM-42688 class) over its filter band plus vibration, 5 mrad/s, and a residual
//!   bias after calibration, 2 mrad/s.
//! - `ekf-mocap`: an onboard EKF (PX4 EKF2 class) fusing that motion capture with the IMU — the figures of the
//!   issue that introduced this model ("velocity σ = 2 cm/s, position 2 mm, attitude 0.3°, body rate 0.02
//!   rad/s, what an EKF or differentiated motion capture delivers"), with the EKF's slow errors on top: a
//!   position wander of 1 mm over 1 s and a velocity wander of 5 mm/s over 0.5 s (the filter's own
//!   correlation), a tilt bias of 0.2° (what an uncompensated accelerometer bias of 0.035 m/s² tilts the
//!   estimate by) and the gyro's residual bias. PX4's EKF2 assumes measurement noise floors of its own
//!   (`EKF2_GYR_NOISE` 0.015 rad/s); the estimate the controller gets is of that order.
//! - `ekf-gnss`: the same EKF outdoors, fusing single-frequency GNSS (u-blox M8 class: horizontal position
//!   CEP ≈ 2.5 m, speed accuracy ≈ 0.05 m/s in its data sheet; PX4's `EKF2_GPS_P_NOISE` 0.5 m and
//!   `EKF2_GPS_V_NOISE` 0.3 m/s are the floors it assumes): a position error that wanders by 0.5 m over a
//!   minute (the controller cannot see it: the true error it leaves is that wander), 50 mm/s of velocity noise
//!   with 20 mm/s wandering over 5 s, a 0.5° tilt bias.
//!
//! These are models of a class of estimators, not of one unit: real errors also carry latency and
//! non-Gaussian outliers, which this model does not.

use crate::error::{self, Result};
use crate::state::State;
use crate::{math, Real, Vec3};

pub use crate::rng::{splitmix64, Rng};

/// The correlated part of one channel's error, per component (module docs): a first-order Gauss–Markov
/// process and a run-constant bias. Zero (the default) means none.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Correlated {
    /// Stationary standard deviation `σ_m` of the Gauss–Markov part [channel unit].
    pub sigma: Real,
    /// Its correlation time `τ` \[s\] (must be positive where `sigma > 0`).
    pub correlation_time: Real,
    /// Standard deviation `σ_b` of the bias, drawn once per run [channel unit].
    pub bias: Real,
}

impl Correlated {
    /// The keys of one channel written out in full (the binding's noise dict: `{white, markov,
    /// correlation_time, bias}`): its white standard deviation, then [`sigma`](Self::sigma),
    /// [`correlation_time`](Self::correlation_time) and [`bias`](Self::bias).
    pub const CHANNEL_KEYS: [&'static str; 4] = ["white", "markov", "correlation_time", "bias"];

    /// A channel's values in the order of [`CHANNEL_KEYS`](Self::CHANNEL_KEYS), with `white` its white part.
    pub const fn channel(&self, white: Real) -> [Real; 4] {
        [white, self.sigma, self.correlation_time, self.bias]
    }

    /// Those values, mutable: `white` and this part's.
    pub fn channel_mut<'a>(&'a mut self, white: &'a mut Real) -> [&'a mut Real; 4] {
        [
            white,
            &mut self.sigma,
            &mut self.correlation_time,
            &mut self.bias,
        ]
    }

    /// A Gauss–Markov part of `sigma` over `correlation_time` and a bias of `bias`.
    pub const fn new(sigma: Real, correlation_time: Real, bias: Real) -> Self {
        Self {
            sigma,
            correlation_time,
            bias,
        }
    }

    /// True when it adds nothing.
    pub fn is_zero(&self) -> bool {
        self.sigma == 0.0 && self.bias == 0.0
    }

    fn validate(&self, names: &[&'static str; 3]) -> Result<()> {
        error::non_negative(names[0], self.sigma)?;
        error::non_negative(names[1], self.correlation_time)?;
        error::non_negative(names[2], self.bias)?;
        if self.sigma > 0.0 && self.correlation_time <= 0.0 {
            return Err(error::Error::NotPositive {
                name: names[1],
                value: self.correlation_time,
            });
        }
        Ok(())
    }
}

/// The correlated parts of the four channels.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CorrelatedNoise {
    /// On each position component \[m\].
    pub position: Correlated,
    /// On each velocity component [m/s].
    pub velocity: Correlated,
    /// On each Euler angle \[rad\].
    pub attitude: Correlated,
    /// On each Euler-angle rate [rad/s].
    pub attitude_rate: Correlated,
}

impl CorrelatedNoise {
    /// The four channels, in the order of [`State::KEYS`](crate::State::KEYS).
    pub fn channels(&self) -> [Correlated; 4] {
        [
            self.position,
            self.velocity,
            self.attitude,
            self.attitude_rate,
        ]
    }

    /// True when no channel adds anything.
    pub fn is_zero(&self) -> bool {
        self.channels().iter().all(Correlated::is_zero)
    }
}

/// The names of the presets of [`SensorNoise::preset`] (module docs).
pub const PRESETS: [&str; 4] = ["perfect", "mocap", "ekf-mocap", "ekf-gnss"];

/// The preset the flight rule designs for when not told otherwise (module docs).
pub const DEFAULT_PRESET: &str = "ekf-mocap";

/// Error names of the correlated parts, per channel: `sigma`, `correlation_time`, `bias`.
const CORRELATED_NAMES: [[&str; 3]; 4] = [
    [
        "noise.position.markov",
        "noise.position.correlation_time",
        "noise.position.bias",
    ],
    [
        "noise.velocity.markov",
        "noise.velocity.correlation_time",
        "noise.velocity.bias",
    ],
    [
        "noise.attitude.markov",
        "noise.attitude.correlation_time",
        "noise.attitude.bias",
    ],
    [
        "noise.attitude_rate.markov",
        "noise.attitude_rate.correlation_time",
        "noise.attitude_rate.bias",
    ],
];

/// Degrees to radians.
const DEG: Real = math::PI / 180.0;

/// Standard deviations of the measurement noise, per sample, and the seed of its generator. Zero (the
/// default) means exact measurements. The four scalars are the white parts; [`SensorNoise::correlated`]
/// adds the correlated ones (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorNoise {
    /// On each position component \[m\].
    pub position: Real,
    /// On each velocity component [m/s].
    pub velocity: Real,
    /// On each Euler angle \[rad\].
    pub attitude: Real,
    /// On each Euler-angle rate [rad/s].
    pub attitude_rate: Real,
    /// Seed of the generator.
    pub seed: u64,
    /// Gauss–Markov parts and biases (zero: white noise only).
    pub correlated: CorrelatedNoise,
}

impl SensorNoise {
    /// No noise.
    pub fn none() -> Self {
        Self::default()
    }

    /// The white standard deviations of the four channels, in the order of [`State::KEYS`](crate::State::KEYS).
    pub const fn white(&self) -> [Real; 4] {
        [
            self.position,
            self.velocity,
            self.attitude,
            self.attitude_rate,
        ]
    }

    /// Each channel's white standard deviation and correlated part, mutable, in the order of
    /// [`State::KEYS`](crate::State::KEYS).
    pub fn channels_mut(&mut self) -> [(&mut Real, &mut Correlated); 4] {
        let c = &mut self.correlated;
        [
            (&mut self.position, &mut c.position),
            (&mut self.velocity, &mut c.velocity),
            (&mut self.attitude, &mut c.attitude),
            (&mut self.attitude_rate, &mut c.attitude_rate),
        ]
    }

    /// The preset `name` of [`PRESETS`] (module docs), seed 0.
    ///
    /// # Errors
    /// [`crate::Error`] naming `noise.preset` for a name not in [`PRESETS`] (the message lists them).
    pub fn preset(name: &str) -> Result<Self> {
        let white = |p: Real, v: Real, a: Real, r: Real, correlated| Self {
            position: p,
            velocity: v,
            attitude: a,
            attitude_rate: r,
            seed: 0,
            correlated,
        };
        Ok(match name {
            "perfect" => Self::none(),
            "mocap" => white(
                1e-4,
                0.015,
                0.1 * DEG,
                5e-3,
                CorrelatedNoise {
                    position: Correlated::new(5e-4, 1.0, 1.5e-4),
                    velocity: Correlated::default(),
                    attitude: Correlated::new(0.0, 0.0, 0.1 * DEG),
                    attitude_rate: Correlated::new(0.0, 0.0, 2e-3),
                },
            ),
            "ekf-mocap" => white(
                2e-3,
                0.02,
                0.3 * DEG,
                0.02,
                CorrelatedNoise {
                    position: Correlated::new(1e-3, 1.0, 0.0),
                    velocity: Correlated::new(5e-3, 0.5, 0.0),
                    attitude: Correlated::new(0.0, 0.0, 0.2 * DEG),
                    attitude_rate: Correlated::new(0.0, 0.0, 2e-3),
                },
            ),
            "ekf-gnss" => white(
                0.02,
                0.05,
                0.3 * DEG,
                0.02,
                CorrelatedNoise {
                    position: Correlated::new(0.5, 60.0, 0.0),
                    velocity: Correlated::new(0.02, 5.0, 0.0),
                    attitude: Correlated::new(0.0, 0.0, 0.5 * DEG),
                    attitude_rate: Correlated::new(0.0, 0.0, 5e-3),
                },
            ),
            _ => {
                return Err(error::Error::Inconsistent {
                    name: "noise.preset",
                    rule: "unknown preset; the presets are perfect, mocap, ekf-mocap, ekf-gnss",
                })
            }
        })
    }

    /// Every standard deviation (white, Markov, bias) times `factor`, correlation times and seed kept: the
    /// noise level `factor` of a study of RMS against noise.
    pub fn scaled(self, factor: Real) -> Self {
        let c = |c: Correlated| Correlated {
            sigma: c.sigma * factor,
            bias: c.bias * factor,
            ..c
        };
        let k = self.correlated;
        Self {
            position: self.position * factor,
            velocity: self.velocity * factor,
            attitude: self.attitude * factor,
            attitude_rate: self.attitude_rate * factor,
            seed: self.seed,
            correlated: CorrelatedNoise {
                position: c(k.position),
                velocity: c(k.velocity),
                attitude: c(k.attitude),
                attitude_rate: c(k.attitude_rate),
            },
        }
    }

    /// The total standard deviation per channel, `√(σ_w² + σ_m² + σ_b²)`, in the order position, velocity,
    /// attitude, attitude rate (what a design that sizes for the noise needs).
    pub fn total(&self) -> [Real; 4] {
        let white = [
            self.position,
            self.velocity,
            self.attitude,
            self.attitude_rate,
        ];
        let c = self.correlated.channels();
        core::array::from_fn(|i| {
            math::sqrt(white[i] * white[i] + c[i].sigma * c[i].sigma + c[i].bias * c[i].bias)
        })
    }

    /// True when every standard deviation is zero.
    pub fn is_zero(&self) -> bool {
        self.is_white_zero() && self.correlated.is_zero()
    }

    /// True when every white standard deviation is zero.
    fn is_white_zero(&self) -> bool {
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
    /// when it is negative or not finite, or a correlated part's `noise.<channel>.markov`,
    /// `.correlation_time` (also when not positive where the Markov part is on) or `.bias`.
    pub fn validate(&self) -> Result<()> {
        error::non_negative("noise.position", self.position)?;
        error::non_negative("noise.velocity", self.velocity)?;
        error::non_negative("noise.attitude", self.attitude)?;
        error::non_negative("noise.attitude_rate", self.attitude_rate)?;
        for (c, names) in self.correlated.channels().iter().zip(&CORRELATED_NAMES) {
            c.validate(names)?;
        }
        Ok(())
    }
}

/// Seed offset of the generator of the correlated parts (the white one keeps the seed's own stream).
const CORRELATED_STREAM: u64 = 0x5EED_C0AA_E1A7_ED00;

/// A noisy sensor: the true state plus [`SensorNoise`], one draw per call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    noise: SensorNoise,
    rng: Rng,
    /// The correlated parts' generator.
    correlated_rng: Rng,
    /// The Gauss–Markov states per channel.
    markov: [Vec3; 4],
    /// The run's biases per channel.
    bias: [Vec3; 4],
    /// `(dt, φ, √(1 − φ²))` per channel for the last `dt`.
    decay: (Real, [Real; 4], [Real; 4]),
}

impl Sensor {
    /// A sensor with validated noise, its generators at the start of the seed's streams.
    ///
    /// # Errors
    /// See [`SensorNoise::validate`].
    pub fn new(noise: SensorNoise) -> Result<Self> {
        noise.validate()?;
        let mut sensor = Self {
            noise,
            rng: Rng::new(noise.seed),
            correlated_rng: Rng::new(noise.seed ^ CORRELATED_STREAM),
            markov: [Vec3::zeros(); 4],
            bias: [Vec3::zeros(); 4],
            decay: (0.0, [0.0; 4], [0.0; 4]),
        };
        sensor.reset();
        Ok(sensor)
    }

    /// The noise it adds.
    pub fn noise(&self) -> &SensorNoise {
        &self.noise
    }

    /// Restarts the generators at the start of the seed's streams, draws the run's biases and starts the
    /// Gauss–Markov parts from their stationary distribution.
    pub fn reset(&mut self) {
        self.rng = Rng::new(self.noise.seed);
        self.correlated_rng = Rng::new(self.noise.seed ^ CORRELATED_STREAM);
        self.decay = (0.0, [0.0; 4], [0.0; 4]);
        if self.noise.correlated.is_zero() {
            return;
        }
        let channels = self.noise.correlated.channels();
        for (i, c) in channels.iter().enumerate() {
            self.bias[i] = self.correlated_rng.gaussian3() * c.bias;
        }
        for (i, c) in channels.iter().enumerate() {
            self.markov[i] = self.correlated_rng.gaussian3() * c.sigma;
        }
    }

    /// The measurement of `state` at the sample period `dt` \[s\]: `state` itself, bit for bit, when the
    /// noise is zero (no sample is drawn); otherwise each component plus its own white `N(0, σ²)` sample,
    /// always twelve samples in the order position, velocity, attitude, attitude rate (so that changing one
    /// standard deviation leaves the others' samples unchanged), plus the correlated parts when any is
    /// non-zero (their Gauss–Markov states advanced by `dt` first; `dt = 0` holds them).
    pub fn measure(&mut self, state: &State, dt: Real) -> State {
        if self.noise.is_zero() {
            return *state;
        }
        let n = &self.noise;
        // the twelve samples of four `gaussian3` calls, drawn side by side (bit for bit the same)
        let g: [Real; 12] = self.rng.gaussians();
        let v = |k: usize| Vec3::new(g[3 * k], g[3 * k + 1], g[3 * k + 2]);
        let mut out = State {
            position: state.position + v(0) * n.position,
            velocity: state.velocity + v(1) * n.velocity,
            attitude: state.attitude + v(2) * n.attitude,
            attitude_rate: state.attitude_rate + v(3) * n.attitude_rate,
        };
        if !n.correlated.is_zero() {
            let channels = n.correlated.channels();
            if dt != self.decay.0 {
                let mut phi = [1.0; 4];
                let mut drive = [0.0; 4];
                for (i, c) in channels.iter().enumerate() {
                    if c.sigma > 0.0 {
                        phi[i] = math::exp(-dt / c.correlation_time);
                        drive[i] = c.sigma * math::sqrt((1.0 - phi[i] * phi[i]).max(0.0));
                    }
                }
                self.decay = (dt, phi, drive);
            }
            let (_, phi, drive) = self.decay;
            for i in 0..4 {
                let w = self.correlated_rng.gaussian3();
                self.markov[i] = self.markov[i] * phi[i] + w * drive[i];
            }
            let e = |i: usize| self.markov[i] + self.bias[i];
            out.position += e(0);
            out.velocity += e(1);
            out.attitude += e(2);
            out.attitude_rate += e(3);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_noise_measures_exactly() {
        let state = State {
            position: Vec3::new(1.0, 2.0, 3.0),
            velocity: Vec3::new(-0.1, 0.2, 0.0),
            ..State::default()
        };
        let mut s = Sensor::new(SensorNoise::none().with_seed(9)).unwrap();
        assert_eq!(s.measure(&state, 1e-3), state);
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
        let m1 = a.measure(&state, 1e-3);
        assert!(m1.position.amax() > 0.0 && m1.position.amax() < 0.1);
        assert_eq!(m1.velocity, Vec3::zeros());
        assert_eq!(m1.attitude_rate, Vec3::zeros());
        let m2 = a.measure(&state, 1e-3);
        assert_ne!(m1, m2);
        a.reset();
        assert_eq!(a.measure(&state, 1e-3), m1);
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

    #[test]
    fn correlated_part_has_its_moments_and_leaves_the_white_stream() {
        let dt = 0.01;
        let white = SensorNoise {
            velocity: 0.02,
            seed: 5,
            ..SensorNoise::default()
        };
        let mut both = white;
        both.correlated.velocity = Correlated::new(0.01, 0.5, 0.0);
        let (mut a, mut b) = (Sensor::new(white).unwrap(), Sensor::new(both).unwrap());
        let state = State::default();
        let n = 200_000;
        let (mut sum_sq, mut lag1) = (0.0, 0.0);
        let mut last = 0.0;
        for k in 0..n {
            let (wa, wb) = (a.measure(&state, dt), b.measure(&state, dt));
            // the correlated part is what b adds over a (same white samples)
            #[allow(clippy::useless_conversion)]
            let m = f64::from(wb.velocity.x - wa.velocity.x);
            sum_sq += m * m;
            if k > 0 {
                lag1 += m * last;
            }
            last = m;
        }
        let var = sum_sq / n as f64;
        // stationary variance 1e-4; one-step correlation e^(−dt/τ) = e^(−0.02) ≈ 0.980
        assert!((var.sqrt() - 0.01).abs() < 0.001, "sigma {}", var.sqrt());
        let rho = lag1 / (n as f64 - 1.0) / var;
        assert!((rho - (-0.02f64).exp()).abs() < 0.005, "rho {rho}");
    }

    #[test]
    fn bias_is_constant_over_a_run_and_drawn_per_seed() {
        let mut noise = SensorNoise::none().with_seed(1);
        noise.correlated.attitude = Correlated::new(0.0, 0.0, 0.01);
        let state = State::default();
        let mut s = Sensor::new(noise).unwrap();
        let first = s.measure(&state, 1e-3).attitude;
        assert!(first.amax() > 0.0 && first.amax() < 0.1);
        for _ in 0..100 {
            assert_eq!(s.measure(&state, 1e-3).attitude, first);
        }
        let mut other = Sensor::new(noise.with_seed(2)).unwrap();
        assert_ne!(other.measure(&state, 1e-3).attitude, first);
        s.reset();
        assert_eq!(s.measure(&state, 1e-3).attitude, first);
    }

    #[test]
    fn presets_are_valid_and_unknown_ones_named() {
        for name in PRESETS {
            let p = SensorNoise::preset(name).unwrap();
            p.validate().unwrap();
            assert_eq!(p.is_zero(), name == "perfect", "{name}");
        }
        assert!(PRESETS.contains(&DEFAULT_PRESET));
        let e = SensorNoise::preset("vicon").unwrap_err();
        assert_eq!(e.parameter(), "noise.preset");
        assert!(format!("{e}").contains("ekf-mocap"));
        let d = SensorNoise::preset(DEFAULT_PRESET).unwrap();
        let double = d.scaled(2.0);
        assert_eq!(double.velocity, 2.0 * d.velocity);
        assert_eq!(
            double.correlated.velocity.sigma,
            2.0 * d.correlated.velocity.sigma
        );
        assert_eq!(
            double.correlated.velocity.correlation_time,
            d.correlated.velocity.correlation_time
        );
        assert!(d.scaled(0.0).is_zero());
        let t = d.total();
        assert!(t[1] > d.velocity && t[1] < d.velocity + d.correlated.velocity.sigma);
    }

    #[test]
    fn bad_correlated_parts_are_named() {
        let mut n = SensorNoise::none();
        n.correlated.velocity = Correlated::new(0.01, 0.0, 0.0);
        assert_eq!(
            n.validate().unwrap_err().parameter(),
            "noise.velocity.correlation_time"
        );
        n.correlated.velocity = Correlated::new(Real::INFINITY, 1.0, 0.0);
        assert_eq!(
            n.validate().unwrap_err().parameter(),
            "noise.velocity.markov"
        );
        n.correlated.velocity = Correlated::default();
        n.correlated.attitude_rate = Correlated::new(0.0, 0.0, -1.0);
        assert_eq!(
            Sensor::new(n).unwrap_err().parameter(),
            "noise.attitude_rate.bias"
        );
        n.correlated.attitude_rate = Correlated::new(0.0, Real::NAN, 0.0);
        assert_eq!(
            n.validate().unwrap_err().parameter(),
            "noise.attitude_rate.correlation_time"
        );
    }
}

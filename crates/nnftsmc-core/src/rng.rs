//! The project's random generator: xoshiro256** seeded by SplitMix64, with uniform and Box–Muller normal
//! samples. Deterministic and `no_std`; the sensor model ([`crate::noise`], which re-exports it), the Monte
//! Carlo draws and the vector environment's randomisation draw from it.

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

    /// `K` standard normal samples, the same bits as `K` calls of [`Rng::gaussian`] (and the generator left
    /// where they leave it), for an even `K`.
    ///
    /// Performance note: the Box–Muller pairs are independent once their uniforms are drawn, so their
    /// logarithms, square roots and `sin_cos` are taken pass by pass over the pairs rather than pair by pair,
    /// letting the processor overlap the chains; the arithmetic of each sample is that of
    /// [`Rng::gaussian`]. With a spare sample pending (an odd number drawn before) it falls back to
    /// [`Rng::gaussian`] one by one.
    pub fn gaussians<const K: usize>(&mut self) -> [Real; K] {
        let mut out = [0.0; K];
        if K % 2 != 0 || self.spare.is_some() {
            for o in out.iter_mut() {
                *o = self.gaussian();
            }
            return out;
        }
        // the uniforms in the order the calls draw them: u1, u2 of the first pair, then of the second, …
        for pair in out.chunks_exact_mut(2) {
            pair[0] = 1.0 - self.uniform();
            pair[1] = self.uniform();
        }
        for pair in out.chunks_exact_mut(2) {
            pair[0] = math::sqrt(-2.0 * math::ln(pair[0]));
        }
        for pair in out.chunks_exact_mut(2) {
            let (s, c) = math::sin_cos(2.0 * math::PI * pair[1]);
            let r = pair[0];
            pair[0] = r * c;
            pair[1] = r * s;
        }
        out
    }

    /// Three independent standard normal samples.
    pub fn gaussian3(&mut self) -> Vec3 {
        let x = self.gaussian();
        let y = self.gaussian();
        let z = self.gaussian();
        Vec3::new(x, y, z)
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
    fn gaussians_side_by_side_are_the_calls_bit_for_bit() {
        for seed in [0, 1, 42, u64::MAX] {
            let (mut a, mut b) = (Rng::new(seed), Rng::new(seed));
            for round in 0..1000 {
                let batch: [Real; 12] = a.gaussians();
                for (k, x) in batch.iter().enumerate() {
                    assert_eq!(
                        x.to_bits(),
                        b.gaussian().to_bits(),
                        "seed {seed}, round {round}, sample {k}"
                    );
                }
                assert_eq!(a, b, "the generators end in the same state");
            }
            // a spare pending (an odd count drawn before), and an odd batch: the calls one by one
            let _ = (a.gaussian(), b.gaussian());
            let batch: [Real; 4] = a.gaussians();
            let odd: [Real; 3] = a.gaussians();
            for x in batch.iter().chain(odd.iter()) {
                assert_eq!(x.to_bits(), b.gaussian().to_bits());
            }
            assert_eq!(a, b);
        }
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
}

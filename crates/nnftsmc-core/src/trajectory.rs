//! Time signals for references and disturbances: piecewise functions of a fixed, small number of segments.
//!
//! Every segment is one closed form, `f(t) = c0 + c1 t + c2 t² + A sin(ω t + φ) + B exp(k t + c)`, which
//! covers everything in the seed's three simulations (constants, ramps, circles, the exponential descent of
//! sim 3) and has exact first and second derivatives.

use crate::error::{self, Error, Result};
use crate::layout::{Field, Slot};
use crate::state::Reference;
use crate::{math, Real, Vec3};

/// Most segments one [`Signal`] holds (the core never allocates).
pub const MAX_SEGMENTS: usize = 16;

/// `f(t) = c0 + c1 t + c2 t² + A sin(ω t + φ) + B exp(k t + c)` from `start` on.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Segment {
    /// Time \[s\] from which this segment applies (until the next segment's start).
    pub start: Real,
    /// Polynomial coefficients `[c0, c1, c2]`.
    pub poly: [Real; 3],
    /// Sine amplitude `A`.
    pub sin_amplitude: Real,
    /// Sine angular frequency `ω` [rad/s].
    pub sin_frequency: Real,
    /// Sine phase `φ` \[rad\] (a cosine is `φ = π/2`).
    pub sin_phase: Real,
    /// Exponential amplitude `B`.
    pub exp_amplitude: Real,
    /// Exponential rate `k` [1/s].
    pub exp_rate: Real,
    /// Exponential shift `c` (so `exp(−0.2 t + 8.944)` is `B = 1, k = −0.2, c = 8.944`).
    pub exp_shift: Real,
}

impl Segment {
    /// `c` from `start` on.
    pub const fn constant(start: Real, c: Real) -> Self {
        Self::polynomial(start, [c, 0.0, 0.0])
    }

    /// `c0 + c1 t + c2 t²` from `start` on.
    pub const fn polynomial(start: Real, poly: [Real; 3]) -> Self {
        Self {
            start,
            poly,
            sin_amplitude: 0.0,
            sin_frequency: 0.0,
            sin_phase: 0.0,
            exp_amplitude: 0.0,
            exp_rate: 0.0,
            exp_shift: 0.0,
        }
    }

    /// `offset + amplitude sin(frequency t + phase)` from `start` on.
    pub const fn sinusoid(
        start: Real,
        offset: Real,
        amplitude: Real,
        frequency: Real,
        phase: Real,
    ) -> Self {
        let mut s = Self::constant(start, offset);
        s.sin_amplitude = amplitude;
        s.sin_frequency = frequency;
        s.sin_phase = phase;
        s
    }

    /// `amplitude exp(rate t + shift)` from `start` on.
    pub const fn exponential(start: Real, amplitude: Real, rate: Real, shift: Real) -> Self {
        let mut s = Self::constant(start, 0.0);
        s.exp_amplitude = amplitude;
        s.exp_rate = rate;
        s.exp_shift = shift;
        s
    }

    /// The segment's layout ([`crate::layout`]), in its order: `start` \[s\] (required), then the coefficient
    /// triples `poly` `[c0, c1, c2]`, `sin` `[A, ω, φ]` and `exp` `[B, k, c]` (each optional: absent is 0).
    pub fn layout(&mut self) -> [Field<'_>; 4] {
        let [c0, c1, c2] = &mut self.poly;
        let triple = |path, slot| Field {
            path,
            optional: true,
            slot: Slot::Triple(slot),
        };
        [
            Field {
                path: &["start"],
                optional: false,
                slot: Slot::Number(&mut self.start),
            },
            triple(&["poly"], [c0, c1, c2]),
            triple(
                &["sin"],
                [
                    &mut self.sin_amplitude,
                    &mut self.sin_frequency,
                    &mut self.sin_phase,
                ],
            ),
            triple(
                &["exp"],
                [
                    &mut self.exp_amplitude,
                    &mut self.exp_rate,
                    &mut self.exp_shift,
                ],
            ),
        ]
    }

    /// `(f, ḟ, f̈)` at `t`.
    pub fn eval(&self, t: Real) -> (Real, Real, Real) {
        let [c0, c1, c2] = self.poly;
        let mut f = c0 + c1 * t + c2 * t * t;
        let mut df = c1 + 2.0 * c2 * t;
        let mut ddf = 2.0 * c2;
        if self.sin_amplitude != 0.0 {
            let w = self.sin_frequency;
            let arg = w * t + self.sin_phase;
            let (s, c) = math::sin_cos(arg);
            f += self.sin_amplitude * s;
            df += self.sin_amplitude * w * c;
            ddf -= self.sin_amplitude * w * w * s;
        }
        if self.exp_amplitude != 0.0 {
            let k = self.exp_rate;
            let e = self.exp_amplitude * math::exp(k * t + self.exp_shift);
            f += e;
            df += k * e;
            ddf += k * k * e;
        }
        (f, df, ddf)
    }

    fn validate(&self) -> Result<()> {
        let name = "segment";
        error::finite(name, self.start)?;
        self.poly
            .iter()
            .try_for_each(|&c| error::finite(name, c).map(|_| ()))?;
        for v in [
            self.sin_amplitude,
            self.sin_frequency,
            self.sin_phase,
            self.exp_amplitude,
            self.exp_rate,
            self.exp_shift,
        ] {
            error::finite(name, v)?;
        }
        Ok(())
    }
}

/// A piecewise signal: segment `i` applies on `[start_i, start_{i+1})`; the first also before its start and
/// the last forever after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signal {
    segments: [Segment; MAX_SEGMENTS],
    len: usize,
}

impl Default for Signal {
    fn default() -> Self {
        Self::constant(0.0)
    }
}

impl Signal {
    /// A constant signal.
    pub const fn constant(c: Real) -> Self {
        let mut segments = [Segment::constant(0.0, 0.0); MAX_SEGMENTS];
        segments[0] = Segment::constant(0.0, c);
        Self { segments, len: 1 }
    }

    /// A signal from segments in increasing order of `start`.
    ///
    /// # Errors
    /// [`Error::Capacity`] for none or more than [`MAX_SEGMENTS`] segments, [`Error::NotFinite`] for a
    /// non-finite coefficient, [`Error::Inconsistent`] for starts out of order. All name `segment`.
    pub fn new(segments: &[Segment]) -> Result<Self> {
        if segments.is_empty() || segments.len() > MAX_SEGMENTS {
            return Err(Error::Capacity {
                name: "segment",
                max: MAX_SEGMENTS,
            });
        }
        for s in segments {
            s.validate()?;
        }
        if segments.windows(2).any(|w| w[1].start <= w[0].start) {
            return Err(Error::Inconsistent {
                name: "segment",
                rule: "segment starts must increase",
            });
        }
        let mut out = Self::constant(0.0);
        out.segments[..segments.len()].copy_from_slice(segments);
        out.len = segments.len();
        Ok(out)
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments[..self.len]
    }

    /// `(f, ḟ, f̈)` at `t`.
    pub fn eval(&self, t: Real) -> (Real, Real, Real) {
        let segs = self.segments();
        let i = segs.iter().rposition(|s| t >= s.start).unwrap_or(0);
        segs[i].eval(t)
    }

    /// `f(t)`.
    pub fn value(&self, t: Real) -> Real {
        self.eval(t).0
    }
}

/// A reference trajectory: position and yaw signals.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Trajectory {
    /// `x_d(t)` \[m\].
    pub x: Signal,
    /// `y_d(t)` \[m\].
    pub y: Signal,
    /// `z_d(t)` \[m\].
    pub z: Signal,
    /// `ψ_d(t)` \[rad\].
    pub yaw: Signal,
}

impl Trajectory {
    /// Holds one point and yaw.
    pub fn hold(position: Vec3, yaw: Real) -> Self {
        Self {
            x: Signal::constant(position.x),
            y: Signal::constant(position.y),
            z: Signal::constant(position.z),
            yaw: Signal::constant(yaw),
        }
    }

    /// The reference at `t`, with exact derivatives.
    pub fn reference(&self, t: Real) -> Reference {
        let (x, dx, ddx) = self.x.eval(t);
        let (y, dy, ddy) = self.y.eval(t);
        let (z, dz, ddz) = self.z.eval(t);
        let (yaw, yaw_rate, yaw_acceleration) = self.yaw.eval(t);
        Reference {
            position: Vec3::new(x, y, z),
            velocity: Vec3::new(dx, dy, dz),
            acceleration: Vec3::new(ddx, ddy, ddz),
            yaw,
            yaw_rate,
            yaw_acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_derivatives_match_finite_differences() {
        let mut s = Segment::sinusoid(0.0, 0.1, 0.5, 0.7, 0.3);
        s.poly = [0.1, 0.25, -0.01];
        s.exp_amplitude = 0.2;
        s.exp_rate = -0.2;
        s.exp_shift = 0.5;
        let h: Real = 1e-3;
        for &t in &[0.5, 3.0, 11.0] {
            let (_, d, dd) = s.eval(t);
            let fd = (s.eval(t + h).0 - s.eval(t - h).0) / (2.0 * h);
            let fdd = (s.eval(t + h).1 - s.eval(t - h).1) / (2.0 * h);
            assert!((d - fd).abs() < 1e-3, "{d} vs {fd}");
            assert!((dd - fdd).abs() < 1e-3, "{dd} vs {fdd}");
        }
    }

    #[test]
    fn signal_picks_the_active_segment() {
        let sig = Signal::new(&[
            Segment::constant(0.0, 1.0),
            Segment::constant(10.0, 2.0),
            Segment::constant(20.0, 3.0),
        ])
        .unwrap();
        assert_eq!(sig.value(-1.0), 1.0);
        assert_eq!(sig.value(9.999), 1.0);
        assert_eq!(sig.value(10.0), 2.0);
        assert_eq!(sig.value(100.0), 3.0);
    }

    #[test]
    fn bad_segments_are_rejected() {
        assert!(Signal::new(&[]).is_err());
        let e =
            Signal::new(&[Segment::constant(1.0, 0.0), Segment::constant(1.0, 1.0)]).unwrap_err();
        assert_eq!(e.parameter(), "segment");
        assert!(Signal::new(&[Segment::constant(0.0, Real::NAN)]).is_err());
        assert!(Signal::new(&[Segment::constant(0.0, 0.0); MAX_SEGMENTS + 1]).is_err());
    }
}

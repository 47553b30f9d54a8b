//! Streaming run metrics (SPEC §5), accumulated step by step so that a batch can keep only these numbers.
//!
//! Integrals use the rectangle rule over the control period `dt`, which is what the samples represent
//! (the command is held over each step).

use crate::{math, Real, Vec3};

/// Command channels in the order `[U, τφ, τθ, τψ]`.
pub type Channels = [Real; 4];

/// The finished metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// Time covered \[s\].
    pub duration: Real,
    /// Position RMSE per axis \[m\].
    pub rmse: Vec3,
    /// Position RMSE of the error norm, `√(mean ‖e‖²)` \[m\].
    pub rmse_norm: Real,
    /// `∫|e| dt` per axis [m s].
    pub iae: Vec3,
    /// `∫e² dt` per axis [m² s].
    pub ise: Vec3,
    /// `∫t |e| dt` per axis [m s²].
    pub itae: Vec3,
    /// Largest `|e|` per axis \[m\].
    pub max_error: Vec3,
    /// RMS position error per axis over the final window \[m\].
    pub steady_state_rms: Vec3,
    /// RMS of `‖e‖` over the final window \[m\].
    pub steady_state_rms_norm: Real,
    /// Start of the final window \[s\].
    pub steady_state_start: Real,
    /// Attitude RMSE per axis against the commanded attitude \[rad\].
    pub attitude_rmse: Vec3,
    /// Last time `‖e‖` was outside the settling band \[s\] (0 if never; the run's end if it never settled).
    pub settling_time: Real,
    /// The settling band \[m\].
    pub settling_band: Real,
    /// Control effort `∫u_i² dt` per channel `[U, τφ, τθ, τψ]`.
    pub effort: Channels,
    /// Chattering: total variation `Σ|u_k − u_{k−1}|` per second, per channel.
    pub chattering: Channels,
    /// Largest `|u_i|` per channel (the command, before any actuator limit).
    pub peak_input: Channels,
    /// Fraction of steps on which the actuators saturated.
    pub saturation_fraction: Real,
}

/// Accumulates [`Metrics`] sample by sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsAccumulator {
    steady_state_start: Real,
    settling_band: Real,
    n: usize,
    n_steady: usize,
    n_saturated: usize,
    time: Real,
    sum_sq: Vec3,
    sum_sq_att: Vec3,
    iae: Vec3,
    ise: Vec3,
    itae: Vec3,
    max_error: Vec3,
    steady_sum_sq: Vec3,
    last_outside: Real,
    effort: Channels,
    variation: Channels,
    peak: Channels,
    last_u: Option<Channels>,
}

impl MetricsAccumulator {
    /// Steady-state statistics from `steady_state_start` \[s\] on; settling against `settling_band` \[m\].
    pub fn new(steady_state_start: Real, settling_band: Real) -> Self {
        Self {
            steady_state_start,
            settling_band,
            n: 0,
            n_steady: 0,
            n_saturated: 0,
            time: 0.0,
            sum_sq: Vec3::zeros(),
            sum_sq_att: Vec3::zeros(),
            iae: Vec3::zeros(),
            ise: Vec3::zeros(),
            itae: Vec3::zeros(),
            max_error: Vec3::zeros(),
            steady_sum_sq: Vec3::zeros(),
            last_outside: 0.0,
            effort: [0.0; 4],
            variation: [0.0; 4],
            peak: [0.0; 4],
            last_u: None,
        }
    }

    /// Adds the sample at time `t` held for `dt`: position error, attitude error, command, saturation.
    pub fn push(
        &mut self,
        t: Real,
        dt: Real,
        error: &Vec3,
        attitude_error: &Vec3,
        u: &Channels,
        saturated: bool,
    ) {
        let abs = error.abs();
        let sq = error.component_mul(error);
        self.n += 1;
        self.time += dt;
        self.sum_sq += sq;
        self.sum_sq_att += attitude_error.component_mul(attitude_error);
        self.iae += abs * dt;
        self.ise += sq * dt;
        self.itae += abs * (t * dt);
        self.max_error = self.max_error.sup(&abs);
        if t >= self.steady_state_start {
            self.n_steady += 1;
            self.steady_sum_sq += sq;
        }
        if math::norm3(error) > self.settling_band {
            self.last_outside = t + dt;
        }
        if saturated {
            self.n_saturated += 1;
        }
        for ((effort, peak), &ui) in self.effort.iter_mut().zip(&mut self.peak).zip(u) {
            *effort += ui * ui * dt;
            *peak = peak.max(math::abs(ui));
        }
        if let Some(prev) = self.last_u {
            for ((variation, &ui), &pi) in self.variation.iter_mut().zip(u).zip(&prev) {
                *variation += math::abs(ui - pi);
            }
        }
        self.last_u = Some(*u);
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        let n = self.n.max(1) as Real;
        let ns = self.n_steady.max(1) as Real;
        let mean_sq = self.sum_sq / n;
        let steady = self.steady_sum_sq / ns;
        let per_second = if self.time > 0.0 {
            1.0 / self.time
        } else {
            0.0
        };
        Metrics {
            duration: self.time,
            rmse: mean_sq.map(math::sqrt),
            rmse_norm: math::sqrt(mean_sq.sum()),
            iae: self.iae,
            ise: self.ise,
            itae: self.itae,
            max_error: self.max_error,
            steady_state_rms: steady.map(math::sqrt),
            steady_state_rms_norm: math::sqrt(steady.sum()),
            steady_state_start: self.steady_state_start,
            attitude_rmse: (self.sum_sq_att / n).map(math::sqrt),
            settling_time: self.last_outside,
            settling_band: self.settling_band,
            effort: self.effort,
            chattering: self.variation.map(|v| v * per_second),
            peak_input: self.peak,
            saturation_fraction: self.n_saturated as Real / n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_error_gives_closed_form_metrics() {
        let mut m = MetricsAccumulator::new(5.0, 0.02);
        let dt = 0.01;
        let e = Vec3::new(0.1, -0.2, 0.0);
        for k in 0..1000 {
            let t = k as Real * dt;
            let u = if k % 2 == 0 {
                [1.0, 0.0, -0.5, 0.0]
            } else {
                [2.0, 0.0, 0.25, 0.0]
            };
            m.push(t, dt, &e, &Vec3::zeros(), &u, k < 100);
        }
        let r = m.finish();
        // f32 accumulates 1000 steps of round-off
        let tol: Real = if cfg!(feature = "f32") { 1e-3 } else { 1e-6 };
        assert!((r.duration - 10.0).abs() < tol);
        assert!((r.rmse.y - 0.2).abs() < tol && r.rmse.z == 0.0);
        assert!((r.rmse_norm - (0.05 as Real).sqrt()).abs() < tol);
        assert!((r.iae.x - 1.0).abs() < tol);
        assert!((r.ise.y - 0.4).abs() < tol);
        assert!((r.itae.x - 0.1 * 0.5 * 10.0 * 10.0).abs() < 0.01 + tol);
        assert!((r.steady_state_rms.x - 0.1).abs() < tol);
        assert!(
            (r.settling_time - 10.0).abs() < tol,
            "never settles: the run's end"
        );
        assert!((r.saturation_fraction - 0.1).abs() < tol);
        assert!((r.chattering[0] - 999.0 / 10.0).abs() < 100.0 * tol);
        assert!((r.effort[0] - (500.0 * 1.0 + 500.0 * 4.0) * dt).abs() < tol);
        // the largest magnitude, whatever its sign
        assert_eq!(r.peak_input, [2.0, 0.0, 0.5, 0.0]);
    }

    #[test]
    fn settling_time_is_last_exit_from_band() {
        let mut m = MetricsAccumulator::new(0.0, 0.05);
        let dt = 0.1;
        for k in 0..100 {
            let t = k as Real * dt;
            let e = Vec3::new(if t < 3.0 { 1.0 } else { 0.01 }, 0.0, 0.0);
            m.push(t, dt, &e, &Vec3::zeros(), &[0.0; 4], false);
        }
        assert!((m.finish().settling_time - 3.0).abs() < 1e-6);
    }
}

//! Fixed-step classical Runge–Kutta integration (RK4), the integrator of both plants (SPEC §1).
//!
//! The control input is held constant over the step (zero-order hold), so within one step the plant's
//! right-hand side is autonomous, `ẋ = f(x)`, and one step is
//!
//! ```text
//! k1 = f(x),  k2 = f(x + h/2 k1),  k3 = f(x + h/2 k2),  k4 = f(x + h k3)
//! x(t + h) ≈ x + h/6 (k1 + 2 k2 + 2 k3 + k4)
//! ```
//!
//! with local error `O(h⁵)` and global error `O(h⁴)`. For the linear test equation `ẋ = λx` the step is stable
//! for `h|λ| ≲ 2.785` (real `λ < 0`); the rigid-body plant's motor lag (`λ = −1/τ_m`) is the stiffest mode
//! and bounds its step that way.

use crate::Real;
use nalgebra::SVector;

/// One classical RK4 step of `ẋ = f(x)` from `x` over `dt` \[s\]. Allocation-free: `N` is a compile-time size.
#[inline]
pub fn rk4_step<const N: usize, F: Fn(&SVector<Real, N>) -> SVector<Real, N>>(
    x: &SVector<Real, N>,
    dt: Real,
    f: F,
) -> SVector<Real, N> {
    let half = 0.5 * dt;
    let k1 = f(x);
    let k2 = f(&(x + k1 * half));
    let k3 = f(&(x + k2 * half));
    let k4 = f(&(x + k3 * dt));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector1, Vector2};

    /// Integrates `f` from `x0` over `[0, t_end]` in `n` equal steps.
    fn integrate<const N: usize>(
        x0: SVector<Real, N>,
        t_end: Real,
        n: usize,
        f: impl Fn(&SVector<Real, N>) -> SVector<Real, N> + Copy,
    ) -> SVector<Real, N> {
        let dt = t_end / n as Real;
        (0..n).fold(x0, |x, _| rk4_step(&x, dt, f))
    }

    /// Error ratios `e(h) / e(h/2)` for step counts `n, 2n, 4n` against the exact final value.
    fn ratios<const N: usize>(
        x0: SVector<Real, N>,
        t_end: Real,
        n: usize,
        exact: SVector<Real, N>,
        f: impl Fn(&SVector<Real, N>) -> SVector<Real, N> + Copy,
    ) -> [Real; 2] {
        let e = [n, 2 * n, 4 * n].map(|k| (integrate(x0, t_end, k, f) - exact).norm());
        [e[0] / e[1], e[1] / e[2]]
    }

    // Math note: the step sizes are coarse (the finest error is ≥ 4e-6) so that truncation error stands well
    // above f32 round-off (≈ 1e-7 per step) and the same check runs unchanged in both scalar types. Measured
    // ratios (f64 / f32): oscillator 15.74, 15.96 / 15.74, 15.97; blow-up 14.36, 15.47 / 14.28, 16.0.

    #[test]
    fn harmonic_oscillator_converges_at_fourth_order() {
        // ẍ = −x, x(0) = 1, ẋ(0) = 0 ⇒ x = cos t, ẋ = −sin t.
        let t = 4.0;
        let exact = Vector2::new(crate::math::cos(t), -crate::math::sin(t));
        let r = ratios(Vector2::new(1.0, 0.0), t, 4, exact, |x| {
            Vector2::new(x[1], -x[0])
        });
        for ratio in r {
            assert!((15.0..17.0).contains(&ratio), "error ratio {ratio}");
        }
    }

    #[test]
    fn nonlinear_blow_up_converges_at_fourth_order() {
        // ẋ = x², x(0) = 1 ⇒ x = 1 / (1 − t); at t = 0.75, x = 4.
        let r = ratios(Vector1::new(1.0), 0.75, 8, Vector1::new(4.0), |x| {
            Vector1::new(x[0] * x[0])
        });
        for ratio in r {
            assert!((13.5..17.0).contains(&ratio), "error ratio {ratio}");
        }
    }

    #[test]
    fn constant_field_is_integrated_exactly() {
        let x = rk4_step(&Vector2::new(1.0, 2.0), 0.5, |_| Vector2::new(2.0, -4.0));
        assert_eq!(x, Vector2::new(2.0, 0.0));
    }
}

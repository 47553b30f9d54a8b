//! The NFTSM surface's time derivative (the factorisation `ṡ = βγ2|ė|^(γ2−1) (ë + equivalent)` the control
//! laws rest on) against a central finite difference of `s` along a smooth error trajectory.

use nnftsmc_core::math;
use nnftsmc_core::surface::{Surface, SurfaceGains};
use nnftsmc_core::{Real, Vec3};

/// An error trajectory with every channel crossing zero in value and in rate: `(e, ė, ë)` at `t`.
fn trajectory(t: Real) -> (Vec3, Vec3, Vec3) {
    let w = Vec3::new(1.3, 0.7, 2.1);
    let a = Vec3::new(0.8, -0.3, 0.05);
    let phase = Vec3::new(0.2, 1.0, -0.4);
    let mut e = Vec3::zeros();
    let mut ed = Vec3::zeros();
    let mut edd = Vec3::zeros();
    for i in 0..3 {
        let arg = w[i] * t + phase[i];
        // a decaying offset keeps the three signals from being pure sines
        e[i] = a[i] * math::sin(arg) + 0.1 * math::exp(-t);
        ed[i] = a[i] * w[i] * math::cos(arg) - 0.1 * math::exp(-t);
        edd[i] = -a[i] * w[i] * w[i] * math::sin(arg) + 0.1 * math::exp(-t);
    }
    (e, ed, edd)
}

#[test]
fn surface_derivative_matches_finite_difference() {
    // f32: a larger step keeps round-off (ε/h) small against the truncation error (h²)
    let (h, tol): (Real, Real) = if cfg!(feature = "f32") {
        (2e-3, 1e-3)
    } else {
        (1e-5, 1e-8)
    };
    for gains in [
        SurfaceGains::default(),
        SurfaceGains {
            alpha: Vec3::new(0.5, 2.0, 1.0),
            beta: Vec3::new(0.3, 1.5, 0.05),
            gamma1: 2.7,
            gamma2: 1.3,
        },
    ] {
        let surface = Surface::new(gains).unwrap();
        let mut worst: Real = 0.0;
        let mut checked = 0;
        for k in 0..400 {
            let t = 0.05 + k as Real * 0.025;
            let (e, ed, edd) = trajectory(t);
            let analytic = surface.evaluate(&e, &ed).derivative(&edd);
            let (ep, edp, _) = trajectory(t + h);
            let (em, edm, _) = trajectory(t - h);
            let fd = (surface.evaluate(&ep, &edp).s - surface.evaluate(&em, &edm).s) / (2.0 * h);
            for i in 0..3 {
                // |ė|^(γ2−1) has an unbounded derivative at ė = 0: the difference quotient is only
                // inaccurate close to a rate zero crossing (|ė| < 0.02), so skip those points
                if math::abs(ed[i]) < 0.02 {
                    continue;
                }
                let err = math::abs(analytic[i] - fd[i]) / (1.0 + math::abs(analytic[i]));
                worst = worst.max(err);
                checked += 1;
            }
        }
        assert!(checked > 1000, "only {checked} points checked");
        eprintln!("worst relative error {worst} over {checked} points");
        assert!(worst < tol, "worst relative error {worst} for {gains:?}");
    }
}

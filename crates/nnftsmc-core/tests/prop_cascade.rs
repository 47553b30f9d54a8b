//! Property: the position → attitude cascade (eq. 7–10) returns a finite command and finite diagnostics
//! for any sequence of finite measurements and references within the documented ranges:
//!
//! - positions and reference positions `|·| ≤ 10³ m`, velocities and reference velocities `≤ 10² m/s`,
//!   reference accelerations `≤ 10² m/s²`;
//! - roll and pitch `|φ|, |θ| ≤ 1.4 rad` (inside the default 80° envelope), yaw and reference yaw
//!   `|ψ| ≤ 10 rad`, Euler-angle rates `≤ 10² rad/s`, reference yaw rate and acceleration `≤ 10²`;
//! - control periods `dt ∈ [10⁻⁴, 10⁻²] s`, 24 updates per case;
//! - NN-NFTSMC with random gains (`α, β ∈ [10⁻², 10²]`, `γ2 ∈ [1.05, 1.95]`, `γ1 ∈ (γ2, 3]`,
//!   `K1 ∈ [10⁻², 10³]`, boundary layer `0` or `[10⁻³, 1]`, `Γ, λ ∈ [0, 10]`, leakage `[0, 1]`), and every
//!   controller of the registry with its default gains.

mod prop_support;

use nnftsmc_core::controller::{ControlOutput, LoopDiagnostics};
use nnftsmc_core::nn_nftsmc::{NnLoopGains, NnNftsmc, NnNftsmcGains};
use nnftsmc_core::registry::{AnyController, ControllerKind};
use nnftsmc_core::{Controller, QuadrotorParams, Real, Reference, State, Vec3};
use prop_support::{finite, gain, gain3, value, vec3};
use proptest::prelude::*;

fn state() -> impl Strategy<Value = State> {
    (
        vec3(1e3),
        vec3(1e2),
        (-1.4..=1.4 as Real, -1.4..=1.4 as Real, -10.0..=10.0 as Real),
        vec3(1e2),
    )
        .prop_map(
            |(position, velocity, (phi, theta, psi), attitude_rate)| State {
                position,
                velocity,
                attitude: Vec3::new(phi, theta, psi),
                attitude_rate,
            },
        )
}

fn reference() -> impl Strategy<Value = Reference> {
    (
        vec3(1e3),
        vec3(1e2),
        vec3(1e2),
        -10.0..=10.0 as Real,
        value(1e2),
        value(1e2),
    )
        .prop_map(
            |(position, velocity, acceleration, yaw, yaw_rate, yaw_acceleration)| Reference {
                position,
                velocity,
                acceleration,
                yaw,
                yaw_rate,
                yaw_acceleration,
            },
        )
}

type Steps = Vec<(Real, State, Reference)>;

fn steps() -> impl Strategy<Value = Steps> {
    proptest::collection::vec((gain(1e-4, 1e-2), state(), reference()), 24)
}

fn loop_gains(base: NnLoopGains) -> impl Strategy<Value = NnLoopGains> {
    (
        gain3(1e-2, 1e2),
        gain3(1e-2, 1e2),
        1.05..=1.95 as Real,
        0.01..=1.0 as Real,
        gain3(1e-2, 1e3),
        prop_oneof![Just(0.0 as Real), gain(1e-3, 1.0)],
        (0.0..=10.0 as Real, 0.0..=10.0 as Real, 0.0..=1.0 as Real),
    )
        .prop_map(
            move |(alpha, beta, gamma2, frac, k1, layer, (lr, rate, leak))| {
                let mut g = base;
                g.surface.alpha = alpha;
                g.surface.beta = beta;
                g.surface.gamma2 = gamma2;
                g.surface.gamma1 = gamma2 + frac * (3.0 - gamma2);
                g.k1 = k1;
                g.boundary_layer = Vec3::repeat(layer);
                g.rbf.learning_rate = lr;
                g.rbf.leakage = leak;
                g.eta.rate = rate;
                g.eta.leakage = leak;
                g
            },
        )
}

fn nn_gains() -> impl Strategy<Value = NnNftsmcGains> {
    let d = NnNftsmcGains::default();
    (loop_gains(d.position), loop_gains(d.attitude)).prop_map(move |(position, attitude)| {
        NnNftsmcGains {
            position,
            attitude,
            ..d
        }
    })
}

fn loop_finite(l: &LoopDiagnostics) -> bool {
    [
        &l.error,
        &l.s,
        &l.equivalent,
        &l.switching,
        &l.nn_estimate,
        &l.observer_estimate,
        &l.eta_hat,
        &l.output,
    ]
    .iter()
    .all(|v| finite(v))
}

fn output_finite(o: &ControlOutput) -> bool {
    let d = &o.diagnostics;
    o.command.is_finite()
        && loop_finite(&d.position)
        && loop_finite(&d.attitude)
        && finite(&d.attitude_command)
        && finite(&d.virtual_control)
}

fn fly(c: &mut impl Controller, seq: &Steps) -> Result<(), TestCaseError> {
    let mut t = 0.0;
    for (k, (dt, state, reference)) in seq.iter().enumerate() {
        let out = c.update(t, state, reference);
        prop_assert!(
            output_finite(&out),
            "{}: step {k}, t = {t}, state {:?}, reference {:?}: {:?}",
            c.name(),
            state,
            reference,
            out
        );
        c.set_saturated(k % 5 == 0);
        t += dt;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn nn_nftsmc_outputs_are_finite(g in nn_gains(), seq in steps()) {
        let mut c = NnNftsmc::new(&QuadrotorParams::default(), &g).unwrap();
        fly(&mut c, &seq)?;
    }

    #[test]
    fn every_controller_outputs_are_finite(seq in steps()) {
        let nominal = QuadrotorParams::default();
        for &kind in ControllerKind::ALL {
            let mut c = AnyController::with_defaults(&nominal, kind).unwrap();
            fly(&mut c, &seq)?;
        }
    }
}

//! `nn-nftsmc-st` (the continuous NN-NFTSMC) and its two parts: the reference smoother that takes the
//! segment changes out of a reference, and the super-twisting reaching term.

use nnftsmc_core::cascade::{LoopInput, LoopLaw};
use nnftsmc_core::nn_nftsmc::{NnLoopGains, NnNftsmcGains, NnNftsmcLaw};
use nnftsmc_core::nn_nftsmc_st::{self, NnNftsmcSt};
use nnftsmc_core::observer::ReferenceSmoother;
use nnftsmc_core::plant::EulerPlant;
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind};
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::{scenario, Controller, Error, QuadrotorParams, Real, Reference, Tunable, Vec3};

fn circle(t: Real) -> Reference {
    let w: Real = 0.5;
    let (s, c) = (w * t).sin_cos();
    Reference {
        position: Vec3::new(0.3 * c, 0.3 * s, 1.0),
        velocity: Vec3::new(-0.3 * w * s, 0.3 * w * c, 0.0),
        acceleration: Vec3::new(-0.3 * w * w * c, -0.3 * w * w * s, 0.0),
        yaw: 0.1 * t,
        yaw_rate: 0.1,
        yaw_acceleration: 0.0,
    }
}

#[test]
fn a_smooth_reference_passes_the_smoother_unchanged() {
    let mut f = ReferenceSmoother::new(2.0).unwrap();
    let dt = 1e-3;
    let mut worst: Real = 0.0;
    for k in 0..20_000 {
        let t = k as Real * dt;
        let raw = circle(t);
        let out = f.step(&raw, dt);
        worst = worst
            .max((out.position - raw.position).amax())
            .max((out.velocity - raw.velocity).amax())
            .max((out.yaw - raw.yaw).abs());
    }
    // trapezoid residuals of O(dt³) per step leave far less than a micrometre (in f32, the round-off of the
    // jump test itself leaves tens of micrometres)
    assert!(
        worst < if cfg!(feature = "f32") { 1e-4 } else { 1e-7 },
        "{worst}"
    );
}

#[test]
fn a_step_and_a_kink_become_continuous_transitions_that_decay() {
    let p = 2.0;
    let mut f = ReferenceSmoother::new(p).unwrap();
    let dt = 1e-3;
    let mut last: Option<Reference> = None;
    let (mut max_jump, mut max_rate_jump, mut max_acc): (Real, Real, Real) = (0.0, 0.0, 0.0);
    for k in 0..15_000 {
        let t = k as Real * dt;
        // hold at 0 until 1 s, then a 0.3 m step in x and a 0.2 m/s ramp in y, and yaw jumping across ±π
        let raw = if t < 1.0 {
            Reference::hold(Vec3::zeros(), 3.1)
        } else {
            Reference {
                position: Vec3::new(0.3, 0.2 * (t - 1.0), 0.0),
                velocity: Vec3::new(0.0, 0.2, 0.0),
                yaw: -3.1,
                ..Reference::default()
            }
        };
        let out = f.step(&raw, dt);
        if let Some(l) = last {
            max_jump = max_jump.max((out.position - l.position).amax());
            max_rate_jump = max_rate_jump.max((out.velocity - l.velocity).amax());
            let mut dyaw = out.yaw - l.yaw;
            dyaw = (dyaw + std::f64::consts::PI as Real)
                .rem_euclid(2.0 * std::f64::consts::PI as Real)
                - std::f64::consts::PI as Real;
            max_jump = max_jump.max(dyaw.abs());
        }
        max_acc = max_acc.max(out.acceleration.amax());
        last = Some(out);
    }
    // the output moves by rate × dt per step, never by the step; its acceleration stays near 0.23 p² Δ
    assert!(max_jump < 1e-3, "{max_jump}");
    assert!(max_rate_jump < 5e-3, "{max_rate_jump}");
    assert!(max_acc < 0.3 * p * p * 0.3, "{max_acc}");
    // 14 s after the step (28 time constants) the offset is gone
    let (d, dv, _) = f.offset();
    let gone = if cfg!(feature = "f32") { 2e-4 } else { 1e-6 };
    assert!(d.amax() < gone && dv.amax() < gone, "{d:?} {dv:?}");
    assert_eq!(
        ReferenceSmoother::new(0.0).unwrap_err().parameter(),
        "reference_smoothing"
    );
}

fn st_gains() -> NnLoopGains {
    let mut g = nn_nftsmc_st::defaults().position;
    g.rbf.learning_rate = 0.0;
    g
}

#[test]
fn the_super_twisting_term_integrates_while_adapting_and_freezes_when_saturated() {
    let mut law: NnNftsmcLaw = NnNftsmcLaw::new(&st_gains()).unwrap();
    let input = LoopInput {
        error: Vec3::new(0.01, -0.01, 0.0),
        ..LoopInput::default()
    };
    law.step(&input, 0.0);
    for _ in 0..100 {
        law.step(&input, 1e-3);
    }
    let w = law.twist();
    // ẇ = ω η̂ sign(s): w grows against the error's sign, the channel at s = 0 stays put
    assert!(w.x > 0.0 && w.y < 0.0 && w.z == 0.0, "{w:?}");
    law.set_saturated(true);
    law.step(&input, 1e-3);
    assert_eq!(law.twist(), w);
    law.reset();
    assert_eq!(law.twist(), Vec3::zeros());
}

#[test]
fn the_super_twisting_term_needs_its_scale() {
    let mut g = NnNftsmcGains::default();
    g.set("position.twisting_rate", &[1.0]).unwrap();
    // the paper's boundary layer is 0: sig^½(s/ε) is undefined
    assert_eq!(
        g.validate().unwrap_err().parameter(),
        "position.boundary_layer"
    );
    let mut g = NnNftsmcGains::default();
    g.set("attitude.twisting_rate", &[-1.0]).unwrap();
    assert_eq!(
        g.validate().unwrap_err().parameter(),
        "attitude.twisting_rate"
    );
    // a NaN never gets in
    let mut g = NnNftsmcGains::default();
    assert_eq!(
        g.set("attitude.twisting_rate", &[Real::NAN])
            .unwrap_err()
            .parameter(),
        "attitude.twisting_rate"
    );
    let mut g = NnNftsmcGains::default();
    g.set("reference_smoothing", &[-1.0]).unwrap();
    assert_eq!(g.validate().unwrap_err().parameter(), "reference_smoothing");
}

#[test]
fn the_variant_is_registered_and_has_flight_gains() {
    let kind = ControllerKind::from_name("nn-nftsmc-st").unwrap();
    let p = QuadrotorParams::default();
    let c = AnyController::with_defaults(&p, kind).unwrap();
    assert_eq!(c.name(), "nn-nftsmc-st");
    assert!(AnyGains::has_flight_rule(kind));
    let AnyGains::NnNftsmcSt(flight) = AnyGains::for_vehicle(kind, &p, 100.0).unwrap() else {
        panic!("wrong kind")
    };
    let AnyGains::NnNftsmc(base) =
        AnyGains::for_vehicle(ControllerKind::NnNftsmc, &p, 100.0).unwrap()
    else {
        panic!("wrong kind")
    };
    // NN-NFTSMC's flight gains with the reference smoothing at half the position bandwidth
    let wp = (base.position.k1.x * base.position.surface.gamma2).sqrt();
    assert!((flight.cascade.reference_smoothing - wp / 2.0).abs() < 1e-9);
    let mut same = flight;
    same.cascade.reference_smoothing = 0.0;
    assert_eq!(same, base);
    let d = nn_nftsmc_st::defaults();
    assert_eq!(d.position.twisting_rate, Vec3::repeat(2.0));
    assert!(NnNftsmcSt::new(&p, &d).is_ok());
    assert_eq!(AnyGains::default_for(kind), AnyGains::NnNftsmcSt(d));
    assert_eq!(
        AnyGains::for_vehicle(ControllerKind::Sosmc, &p, 100.0).unwrap_err(),
        Error::Inconsistent {
            name: "controller",
            rule: "flight gains exist for nn-nftsmc, nn-nftsmc-st, nftsmc, gftsmc, px4, indi"
        }
    );
}

fn fly(n: u8, kind: ControllerKind) -> sim::Summary {
    let p = QuadrotorParams::default();
    let sc = scenario::paper(n).unwrap();
    let mut plant = EulerPlant::new(sc.plant_params(&p).unwrap()).unwrap();
    let mut c = AnyController::with_defaults(&p, kind).unwrap();
    sim::run(&mut plant, &mut c, &sc, &SimConfig::default(), |_| {}).unwrap()
}

/// Issue 12's target on the paper plant: in sims 2 and 3 the torque total variation at or below SOSMC's and
/// the steady-state error at least ten times below SOSMC's.
#[test]
fn the_variant_chatters_less_than_sosmc_and_tracks_ten_times_better_in_sims_2_and_3() {
    for n in [2, 3] {
        let st = fly(n, ControllerKind::NnNftsmcSt);
        let so = fly(n, ControllerKind::Sosmc);
        assert_eq!(st.status, Status::Completed);
        let tv = |m: &nnftsmc_core::metrics::Metrics| m.chattering[1..].iter().sum::<Real>();
        assert!(
            tv(&st.metrics) <= tv(&so.metrics),
            "sim {n}: {} > {}",
            tv(&st.metrics),
            tv(&so.metrics)
        );
        assert!(
            st.metrics.steady_state_rms_norm * 10.0 <= so.metrics.steady_state_rms_norm,
            "sim {n}: {} vs {}",
            st.metrics.steady_state_rms_norm,
            so.metrics.steady_state_rms_norm
        );
    }
}

//! The closed loop allocates nothing: a counting global allocator watches 10 000 steps of each controller
//! (NN-NFTSMC, known-bound NFTSMC, and the peers PX4 and INDI with their flight rules) flying sim 3 on the Euler-angle plant (and the rigid-body plant, with the
//! paper's gains and with the flight gains: bounded law, allocation with priorities), plus a whole `sim::run`,
//! a cancelled `sim::run_cancellable` and a watched sequential batch (`batch::run_watched`), also with every
//! kind of `Uncertainty` on.
//!
//! The count is per thread (a const-initialised thread local, which itself never allocates), so the test
//! harness's own threads cannot disturb it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nnftsmc_core::batch::{self, Job, Watch};
use nnftsmc_core::cancel::Cancel;
use nnftsmc_core::nftsmc::{Nftsmc, NftsmcGains};
use nnftsmc_core::nn_nftsmc::{NetworkInput, NnNftsmc, NnNftsmcGains};
use nnftsmc_core::nn_nftsmc_st::{self, NnNftsmcSt};
use nnftsmc_core::plant::{EulerPlant, PlantModel, RigidBodyPlant};
use nnftsmc_core::registry::{AnyGains, ControllerKind};
use nnftsmc_core::scenario::Scenario;
use nnftsmc_core::sim::{self, SimConfig, Status};
use nnftsmc_core::uncertainty::{GroundEffect, Payload, RotorLoss, Uncertainty};
use nnftsmc_core::{scenario, Controller, FlightRule, Plant, QuadrotorParams, Real, Vec3};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: forwards every call to the system allocator unchanged; only counts on the calling thread.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Runs `steps` closed-loop steps by hand and returns how many allocations they made.
fn count_steps(controller: &mut impl Controller, plant: &mut impl Plant, steps: usize) -> usize {
    let scenario = scenario::paper(3).unwrap();
    let dt: Real = 1e-3;
    plant.reset(&scenario.initial);
    controller.reset();
    let before = allocations();
    let mut finite = true;
    for k in 0..steps {
        let t = k as Real * dt;
        let state = plant.state();
        let reference = scenario.trajectory.reference(t);
        let out = controller.update(t, &state, &reference);
        let info = plant.step(&out.command, &scenario.disturbance.at(t), dt);
        controller.set_saturated(info.saturated);
        finite &= out.command.is_finite();
    }
    let made = allocations() - before;
    assert!(finite && plant.state().is_finite(), "the loop diverged");
    made
}

#[test]
fn ten_thousand_closed_loop_steps_allocate_nothing() {
    let nominal = QuadrotorParams::default();
    let truth = scenario::paper(3).unwrap().plant_params(&nominal).unwrap();
    // sanity: the counter sees allocations on this thread
    let before = allocations();
    let v: Vec<u8> = Vec::with_capacity(16);
    assert!(allocations() > before);
    drop(v);

    let mut nn = NnNftsmc::new(&nominal, &NnNftsmcGains::default()).unwrap();
    let mut kb = Nftsmc::new(&nominal, &NftsmcGains::default()).unwrap();
    let mut euler = EulerPlant::new(truth).unwrap();
    assert_eq!(
        count_steps(&mut nn, &mut euler, 10_000),
        0,
        "nn-nftsmc + euler"
    );
    assert_eq!(
        count_steps(&mut kb, &mut euler, 10_000),
        0,
        "nftsmc + euler"
    );
    let mut rigid = RigidBodyPlant::new(truth).unwrap();
    assert_eq!(
        count_steps(&mut nn, &mut rigid, 10_000),
        0,
        "nn-nftsmc + rigid body"
    );

    // the flight gains: the law bounded by the authority, the allocation with priorities in the cascade and in
    // the plant, the motor-lag model
    let flight = NnNftsmcGains::for_vehicle(&nominal, 1000.0).unwrap();
    let mut bounded = NnNftsmc::new(&nominal, &flight).unwrap();
    assert_eq!(
        count_steps(&mut bounded, &mut rigid, 10_000),
        0,
        "nn-nftsmc (flight gains) + rigid body"
    );

    // the strongest peers with their flight rules: PX4's cascade (quaternion attitude, allocation flags) and
    // INDI (its filters, the motor-lag model, the allocation)
    for kind in [ControllerKind::Px4, ControllerKind::Indi] {
        let gains = AnyGains::for_vehicle(kind, &nominal, 1000.0).unwrap();
        let mut peer = nnftsmc_core::registry::AnyController::new(&nominal, &gains).unwrap();
        assert_eq!(
            count_steps(&mut peer, &mut rigid, 10_000),
            0,
            "{} (flight gains) + rigid body",
            kind.name()
        );
    }

    // the continuous variant: super-twisting term, reference smoother, a rate-input network
    let mut st_gains = nn_nftsmc_st::defaults();
    st_gains.position.network_input = NetworkInput::Rate;
    let mut st = NnNftsmcSt::new(&nominal, &st_gains).unwrap();
    assert_eq!(
        count_steps(&mut st, &mut euler, 10_000),
        0,
        "nn-nftsmc-st + euler"
    );

    // the simulation loop with its metrics, around the same controller and plant
    let config = SimConfig {
        duration: Some(10.0),
        ..SimConfig::default()
    };
    let scenario = scenario::paper(3).unwrap();
    let mut samples = 0;
    let before = allocations();
    let summary = sim::run(&mut euler, &mut nn, &scenario, &config, |_| samples += 1).unwrap();
    assert_eq!(allocations() - before, 0, "sim::run");
    assert_eq!((summary.steps, samples), (10_000, 10_000));

    // cancelled from its closure half-way: the poll and the early stop allocate nothing either
    let cancel = Cancel::new();
    let before = allocations();
    let summary = sim::run_cancellable(&mut euler, &mut nn, &scenario, &config, &cancel, |s| {
        if s.t >= 5.0 {
            cancel.cancel();
        }
    })
    .unwrap();
    assert_eq!(allocations() - before, 0, "sim::run_cancellable");
    assert!(matches!(summary.status, Status::Cancelled { .. }));

    // the batch runner on this thread, watched: construction of every job's plant and controller included
    let (nn_gains, se3_gains) = (
        AnyGains::default_for(ControllerKind::NnNftsmc),
        AnyGains::default_for(ControllerKind::Se3),
    );
    let job = |plant, gains| Job {
        nominal: &nominal,
        plant,
        gains,
        scenario: &scenario,
        config: &config,
    };
    let jobs = [
        job(PlantModel::Paper, &nn_gains),
        job(PlantModel::RigidBody, &se3_gains),
    ];
    let mut summaries = [summary; 2];
    let watch = Watch::new();
    let before = allocations();
    batch::run_watched(&jobs, &mut summaries, None, &watch).unwrap();
    assert_eq!(allocations() - before, 0, "batch::run_watched");
    assert_eq!(watch.done(), 2);
    assert!(summaries.iter().all(|s| s.steps > 0));

    // every uncertainty on (drag and ground effect in each RK4 stage, a rotor lost and a payload picked up
    // mid-flight), both plants built from the scenario inside the batch
    let uncertain = Scenario {
        uncertainty: Uncertainty {
            quadratic_drag: Vec3::repeat(0.02),
            parasitic_drag: Vec3::new(0.01, 0.01, 0.03),
            ground_effect: GroundEffect {
                gain: 0.1,
                height: 0.1,
            },
            rotor_loss: RotorLoss {
                time: 3.0,
                rotor: 1,
                fraction: 0.1,
            },
            payload: Payload {
                time: 5.0,
                mass_fraction: 0.1,
            },
        },
        ..scenario
    };
    let jobs = [PlantModel::Paper, PlantModel::RigidBody].map(|plant| Job {
        scenario: &uncertain,
        ..job(plant, &nn_gains)
    });
    let before = allocations();
    batch::run_watched(&jobs, &mut summaries, None, &Watch::new()).unwrap();
    assert_eq!(
        allocations() - before,
        0,
        "batch::run_watched, every uncertainty on"
    );
    assert!(summaries.iter().all(|s| s.steps == 10_000), "{summaries:?}");
}

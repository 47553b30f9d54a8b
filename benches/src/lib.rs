//! Helpers shared by the criterion benchmarks in `benches/benches/` and the `golden` example: a recorded
//! window of a real closed-loop flight, so that every benchmark times the exact inputs the loop sees.

use nnftsmc_core::plant::{AnyPlant, PlantModel};
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind};
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::state::{Command, Disturbance, Reference, State};
use nnftsmc_core::{Controller, Plant, QuadrotorParams, Real};

pub mod ffi;

/// Control period of every benchmark \[s\] (the simulations' 1 kHz).
pub const DT: Real = 1e-3;

/// One step of a recorded closed loop: what the controller was given and what the plant was given.
#[derive(Debug, Clone, Copy)]
pub struct Step {
    /// Time \[s\].
    pub t: Real,
    /// Measured state at `t`.
    pub state: State,
    /// Reference at `t`.
    pub reference: Reference,
    /// Command the controller returned.
    pub command: Command,
    /// Disturbance over the step.
    pub disturbance: Disturbance,
}

/// A controller and a plant snapshotted at `steps[0].t` of a flight, and the `steps` that followed.
#[derive(Debug, Clone)]
pub struct Window {
    /// The scenario flown.
    pub scenario: Scenario,
    /// The controller just before `steps[0]`.
    pub controller: AnyController,
    /// The plant just before `steps[0]`.
    pub plant: AnyPlant,
    /// The recorded steps.
    pub steps: Vec<Step>,
}

/// Flies the seed's sim `sim` (a trajectory scenario: 2 or 3) with `kind` on `model` from 0 to `start` \[s\]
/// and records the next `len` steps (the loop of `sim::run` without metrics and envelope).
///
/// # Panics
/// On a set-point scenario (sim 1), or when the built-in scenario or defaults fail to build.
pub fn window(model: PlantModel, kind: ControllerKind, sim: u8, start: Real, len: usize) -> Window {
    window_with(model, &AnyGains::default_for(kind), sim, start, len)
}

/// [`window`] for the controller `gains` are for (e.g. flight gains, `AnyGains::for_vehicle`).
pub fn window_with(
    model: PlantModel,
    gains: &AnyGains,
    sim: u8,
    start: Real,
    len: usize,
) -> Window {
    let scenario = scenario::paper(sim).expect("sim 1, 2 or 3");
    assert!(!scenario.setpoint, "windows need a trajectory scenario");
    let nominal = QuadrotorParams::default();
    let mut plant = AnyPlant::new(model, scenario.plant_params(&nominal).unwrap()).unwrap();
    let mut controller = AnyController::new(&nominal, gains).unwrap();
    plant.reset(&scenario.initial);
    controller.reset();
    let first = (start / DT).round() as usize;
    let mut snapshot = None;
    let mut steps = Vec::with_capacity(len);
    for k in 0..first + len {
        if k == first {
            snapshot = Some((controller.clone(), plant.clone()));
        }
        let step = closed_loop_step(&mut controller, &mut plant, &scenario, k as Real * DT);
        if k >= first {
            steps.push(step);
        }
    }
    let (controller, plant) = snapshot.expect("len > 0");
    Window {
        scenario,
        controller,
        plant,
        steps,
    }
}

/// One closed-loop step at time `t`: measure, reference, control, disturb, integrate.
#[inline]
pub fn closed_loop_step(
    controller: &mut impl Controller,
    plant: &mut impl Plant,
    scenario: &Scenario,
    t: Real,
) -> Step {
    let state = plant.state();
    let reference = scenario.trajectory.reference(t);
    let command = controller.update(t, &state, &reference).command;
    let disturbance = scenario.disturbance.at(t);
    let info = plant.step(&command, &disturbance, DT);
    controller.set_saturated(info.saturated);
    Step {
        t,
        state,
        reference,
        command,
        disturbance,
    }
}

//! The learning task (`vec_env`): with a zero residual action each environment flies `sim::run`'s run bit for
//! bit (plants, controllers, sensing, scenario uncertainty); the vector's results do not depend on the number
//! of threads; a step allocates nothing; a set cancel flag stops a step before its first plant step; bad
//! settings are errors naming the field.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nnftsmc_core::cancel::Cancel;
use nnftsmc_core::noise::SensorNoise;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{AnyController, AnyGains, ControllerKind};
use nnftsmc_core::scenario::{self, Scenario};
use nnftsmc_core::sim::{self, SimConfig};
use nnftsmc_core::uncertainty::{Payload, Uncertainty};
use nnftsmc_core::vec_env::{Mode, TaskConfig, Tracking, ACTION_SIZE, OBSERVATION_SIZE};
use nnftsmc_core::{QuadrotorParams, Real, State};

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
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn residual(repeat: usize) -> TaskConfig {
    TaskConfig {
        mode: Mode::Residual,
        action_repeat: repeat,
        initial_position_noise: 0.0,
        duration: Some(2.0),
        // wide: the envelope is not what these runs test
        max_rate: 1e3,
        max_position_error: 10.0,
        ..TaskConfig::default()
    }
}

fn with_payload(mut s: Scenario) -> Scenario {
    s.uncertainty = Uncertainty {
        payload: Payload {
            time: 0.5,
            mass_fraction: 0.1,
        },
        ..Uncertainty::default()
    };
    s
}

/// Every plant state the environment reaches with a zero action equals `sim::run`'s at the same step.
fn check_identity(
    scenario: &Scenario,
    model: PlantModel,
    kind: ControllerKind,
    noise: SensorNoise,
    repeat: usize,
) {
    let nominal = QuadrotorParams::default();
    let gains = AnyGains::default_for(kind);
    let config = residual(repeat);
    let mut env = Tracking::new(scenario, model, &nominal, &gains, noise, &config, 7).unwrap();
    let sim_config = SimConfig {
        dt: config.dt,
        duration: config.duration,
        noise: noise.with_seed(env.noise_seed()),
        ..SimConfig::default()
    };
    let mut plant = scenario.plant(model, &nominal).unwrap();
    let mut law = AnyController::new(&nominal, &gains).unwrap();
    let mut states: Vec<State> = Vec::new();
    let summary = sim::run(&mut plant, &mut law, scenario, &sim_config, |s| {
        states.push(s.state)
    })
    .unwrap();
    assert!(
        summary.steps > 100,
        "{kind:?} {model:?}: {:?}",
        summary.status
    );
    let cancel = Cancel::new();
    let mut j = 0;
    loop {
        let o = env.step(&[0.0; ACTION_SIZE], &cancel);
        j += repeat;
        assert_eq!(o.terminated, None, "{kind:?} on {model:?} at step {j}");
        if j >= states.len() || o.truncated {
            break;
        }
        assert_eq!(
            env.state(),
            states[j],
            "{kind:?} on {model:?}, step {j}: the environment left sim::run's run"
        );
    }
    assert!(j >= states.len(), "compared only {j} steps");
}

#[test]
fn a_zero_residual_flies_sim_run_bit_for_bit() {
    let sim3 = scenario::paper(3).unwrap();
    let sim2 = with_payload(scenario::paper(2).unwrap());
    for kind in [
        ControllerKind::NnNftsmc,
        ControllerKind::from_name("nftsmc").unwrap(),
        ControllerKind::from_name("px4").unwrap(),
    ] {
        for model in [PlantModel::Paper, PlantModel::RigidBody] {
            check_identity(&sim3, model, kind, SensorNoise::none(), 10);
            check_identity(&sim2, model, kind, SensorNoise::none(), 1);
        }
    }
    let noisy = SensorNoise::preset("ekf-mocap").unwrap();
    check_identity(
        &sim3,
        PlantModel::RigidBody,
        ControllerKind::NnNftsmc,
        noisy,
        7,
    );
}

#[test]
fn a_step_allocates_nothing() {
    let sim3 = scenario::paper(3).unwrap();
    let nominal = QuadrotorParams::default();
    for kind in [
        ControllerKind::NnNftsmc,
        ControllerKind::from_name("px4").unwrap(),
    ] {
        for noise in [
            SensorNoise::none(),
            SensorNoise::preset("ekf-gnss").unwrap(),
        ] {
            let config = TaskConfig {
                mode: Mode::Residual,
                duration: Some(0.3),
                ..TaskConfig::default()
            };
            let gains = AnyGains::default_for(kind);
            let mut env = Tracking::new(
                &sim3,
                PlantModel::RigidBody,
                &nominal,
                &gains,
                noise,
                &config,
                3,
            )
            .unwrap();
            let cancel = Cancel::new();
            let mut obs = [0.0f32; OBSERVATION_SIZE];
            let before = allocations();
            for _ in 0..40 {
                let o = env.step(&[0.1, -0.2, 0.3, 0.0], &cancel);
                env.observe(&mut obs);
                if o.truncated || o.terminated.is_some() {
                    env.reset();
                }
            }
            assert_eq!(allocations(), before, "{kind:?}");
        }
    }
}

#[test]
fn bad_settings_name_the_field() {
    let sim3 = scenario::paper(3).unwrap();
    let sim1 = scenario::paper(1).unwrap();
    let nominal = QuadrotorParams::default();
    let gains = AnyGains::default_for(ControllerKind::NnNftsmc);
    let make = |s: &Scenario, c: TaskConfig| {
        Tracking::new(
            s,
            PlantModel::Paper,
            &nominal,
            &gains,
            SensorNoise::none(),
            &c,
            0,
        )
        .unwrap_err()
        .parameter()
    };
    let d = TaskConfig::default();
    assert_eq!(make(&sim3, TaskConfig { dt: 0.0, ..d }), "dt");
    assert_eq!(
        make(
            &sim3,
            TaskConfig {
                action_repeat: 0,
                ..d
            }
        ),
        "action_repeat"
    );
    assert_eq!(
        make(
            &sim3,
            TaskConfig {
                max_tilt: Real::NAN,
                ..d
            }
        ),
        "max_tilt"
    );
    assert_eq!(
        make(
            &sim3,
            TaskConfig {
                duration: Some(0.005),
                ..d
            }
        ),
        "duration"
    );
    assert_eq!(make(&sim1, d), "scenario");
}

/// The vector of environments (the `parallel` feature).
#[cfg(feature = "parallel")]
mod parallel {
    use super::*;
    use nnftsmc_core::vec_env::{Outputs, VecEnv, STATE_SIZE};

    struct Buffers {
        obs: Vec<f32>,
        rewards: Vec<Real>,
        terminated: Vec<bool>,
        truncated: Vec<bool>,
        final_obs: Vec<f32>,
        reasons: Vec<u8>,
        saturated: Vec<bool>,
        errors: Vec<Real>,
        states: Vec<Real>,
        times: Vec<Real>,
    }

    impl Buffers {
        fn new(n: usize) -> Self {
            Self {
                obs: vec![0.0; n * OBSERVATION_SIZE],
                rewards: vec![0.0; n],
                terminated: vec![false; n],
                truncated: vec![false; n],
                final_obs: vec![0.0; n * OBSERVATION_SIZE],
                reasons: vec![0; n],
                saturated: vec![false; n],
                errors: vec![0.0; n],
                states: vec![0.0; n * STATE_SIZE],
                times: vec![0.0; n],
            }
        }

        fn outputs(&mut self) -> Outputs<'_> {
            Outputs {
                observations: &mut self.obs,
                rewards: &mut self.rewards,
                terminated: &mut self.terminated,
                truncated: &mut self.truncated,
                final_observations: &mut self.final_obs,
                reasons: &mut self.reasons,
                saturated: &mut self.saturated,
                position_errors: &mut self.errors,
                states: &mut self.states,
                times: &mut self.times,
            }
        }
    }

    fn vector(n: usize, threads: usize, mode: Mode, duration: Real) -> VecEnv {
        let sim3 = scenario::paper(3).unwrap();
        let nominal = QuadrotorParams::default();
        let gains = AnyGains::default_for(ControllerKind::NnNftsmc);
        let config = TaskConfig {
            mode,
            duration: Some(duration),
            ..TaskConfig::default()
        };
        let noise = SensorNoise::preset("mocap").unwrap();
        let envs = (0..n)
            .map(|i| {
                let model = if i % 2 == 0 {
                    PlantModel::Paper
                } else {
                    PlantModel::RigidBody
                };
                Tracking::new(&sim3, model, &nominal, &gains, noise, &config, 0).unwrap()
            })
            .collect();
        VecEnv::new(envs, threads).unwrap()
    }

    /// One step's outputs: observations, rewards, terminations, and the rest the test compares.
    type Step = (Vec<f32>, Vec<Real>, Vec<bool>, Vec<Real>);

    /// 120 steps (two and a half episodes, so automatic resets happen) of pseudo-random actions.
    fn history(threads: usize, mode: Mode) -> Vec<Step> {
        let n = 9;
        let mut v = vector(n, threads, mode, 0.5);
        let mut b = Buffers::new(n);
        v.reset(Some(42), b.outputs());
        let cancel = Cancel::new();
        let mut out = Vec::new();
        let mut actions = vec![0.0; n * ACTION_SIZE];
        for step in 0..120 {
            for (i, a) in actions.iter_mut().enumerate() {
                *a = (((i * 7 + step * 13) % 17) as Real / 8.0 - 1.0) * 0.3;
            }
            assert!(!v.step(&actions, &cancel, b.outputs()));
            out.push((
                b.obs.clone(),
                b.rewards.clone(),
                b.truncated.clone(),
                b.states.clone(),
            ));
        }
        // the episodes are 50 steps: every environment was truncated at steps 50 and 100
        assert!(out[49].2.iter().all(|&t| t) && out[99].2.iter().all(|&t| t));
        out
    }

    #[test]
    fn results_do_not_depend_on_the_number_of_threads() {
        for mode in [Mode::Direct, Mode::Residual] {
            let one = history(1, mode);
            assert_eq!(one, history(2, mode), "{mode:?}: 1 vs 2 threads");
            assert_eq!(one, history(3, mode), "{mode:?}: 1 vs 3 threads");
        }
    }

    #[test]
    fn seeds_change_the_episodes_and_fix_them() {
        let n = 3;
        let mut v = vector(n, 1, Mode::Residual, 0.5);
        let mut b = Buffers::new(n);
        v.reset(Some(1), b.outputs());
        let first = b.states.clone();
        v.reset(Some(1), b.outputs());
        assert_eq!(first, b.states);
        v.reset(Some(2), b.outputs());
        assert_ne!(first, b.states);
        // the environments of one vector start apart (different seeds)
        assert_ne!(first[0..3], first[STATE_SIZE..STATE_SIZE + 3]);
    }

    #[test]
    fn a_set_cancel_flag_stops_the_step() {
        let mut v = vector(4, 2, Mode::Residual, 0.5);
        let mut b = Buffers::new(4);
        v.reset(Some(0), b.outputs());
        let before = b.states.clone();
        let cancel = Cancel::new();
        cancel.cancel();
        assert!(v.step(&[0.0; 16], &cancel, b.outputs()));
        assert_eq!(before, b.states, "a cancelled step moved a vehicle");
    }

    #[test]
    fn direct_mode_falls_without_thrust_and_terminates() {
        let mut v = vector(2, 1, Mode::Direct, 2.0);
        let mut b = Buffers::new(2);
        v.reset(Some(0), b.outputs());
        let cancel = Cancel::new();
        let mut ended = false;
        for _ in 0..100 {
            // a_U = −1: no thrust at all
            v.step(
                &[-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0],
                &cancel,
                b.outputs(),
            );
            if b.terminated[0] {
                assert_eq!(b.reasons[0], 2, "tracking-error");
                ended = true;
                break;
            }
        }
        assert!(ended, "free fall never left the 2 m envelope in 1 s");
    }

    #[test]
    fn an_empty_vector_is_refused() {
        assert_eq!(
            VecEnv::new(Vec::new(), 0).err().unwrap().parameter(),
            "num_envs"
        );
    }
}

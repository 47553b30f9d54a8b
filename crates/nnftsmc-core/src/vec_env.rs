//! A tracking task for learning, one vehicle per [`Tracking`], and many of them stepped at once across
//! threads (`VecEnv`, with the `parallel` feature): the core of the Python vector environment
//! (`nnftsmc.integrations.gym.TrackingVectorEnv`).
//!
//! One environment flies a scenario's plant ([`Scenario::plant`], exactly as [`sim::run`] builds it) along the
//! scenario's reference in its disturbance; an agent's action `a ∈ [−1, 1]⁴` is held over
//! [`TaskConfig::action_repeat`] plant steps of `dt`:
//!
//! - [`Mode::Direct`]: `U = U_hover (1 + a_U)`, `τ = a_τ ∘ τ_scale`;
//! - [`Mode::Residual`]: `U = U_law + s · U_hover · a_U`, `τ = τ_law + s · a_τ ∘ τ_scale` with `s` the
//!   residual scale and the law one of ours updated at every plant step as [`sim::run`] does — with a zero
//!   action each plant step is [`sim::run`]'s step, bit for bit (the law sees the same measurement, the same
//!   reference at `t_k = k dt`, the same disturbance; `x + 0.0` is `x`).
//!
//! `U_hover = m0 g` and `τ_scale = (l b ω_h², l b ω_h², 2 d ω_h²)` from the nominal parameters. The
//! observation ([`OBSERVATION_SIZE`] numbers, `f32`), the reward and the termination rules are those of the
//! single Python `TrackingEnv` (its module documentation is the reference): position, velocity error,
//! reference acceleration, roll, pitch, yaw error, Euler rates (yaw's relative to the reference), each clipped
//! to its bound (NaN as 0); reward `exp(−‖e_p‖/σ) − w_u ‖a‖²/4`; terminated when the position error leaves
//! `max_position_error` (∞-norm), the tilt `max(|φ|, |θ|)` exceeds `max_tilt`, an Euler rate exceeds
//! `max_rate` or the state or command stops being finite; truncated at the end of the scenario.
//!
//! Sensing: the law and the observation see the state through a [`Sensor`], one draw per plant step at `dt`
//! (as [`sim::run`]); the reward and the envelope keep the true state.
//!
//! Randomisation: each environment has its own generator ([`Rng`], seeded by [`Tracking::seed`]); every
//! reset offsets the initial position by a uniform draw in `±initial_position_noise` per axis and draws the
//! sensor's seed from it. A seed fixes an environment's whole history, whichever thread steps it.
//!
//! Allocation: none after construction ([`Tracking`] is plain data; `VecEnv::step` writes into the
//! caller's slices).

use crate::cancel::Cancel;
use crate::controller::{ControlOutput, Controller};
use crate::error::{self, Error, Result};
use crate::noise::{Rng, Sensor, SensorNoise};
use crate::plant::{AnyPlant, Plant, PlantModel};
use crate::registry::{AnyController, AnyGains};
use crate::scenario::Scenario;
use crate::sim;
use crate::state::{Command, Reference, State};
use crate::{math, QuadrotorParams, Real, Vec3};

/// Numbers in one observation.
pub const OBSERVATION_SIZE: usize = 15;
/// Numbers in one action.
pub const ACTION_SIZE: usize = 4;

/// How the action commands the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The action is the command.
    Direct,
    /// The action is added to the command of the base law.
    Residual,
}

impl Mode {
    /// `"direct"` or `"residual"`.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Direct => "direct",
            Mode::Residual => "residual",
        }
    }

    /// The mode called `name`.
    ///
    /// # Errors
    /// [`Error::Unknown`] naming `mode`.
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "direct" => Ok(Mode::Direct),
            "residual" => Ok(Mode::Residual),
            _ => Err(Error::Unknown { name: "mode" }),
        }
    }
}

/// The task's settings (the defaults are the Python `TrackingEnv`'s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskConfig {
    /// Direct or residual.
    pub mode: Mode,
    /// Plant (and base law) period \[s\].
    pub dt: Real,
    /// Plant steps per environment step.
    pub action_repeat: usize,
    /// Overrides the scenario's duration when set \[s\].
    pub duration: Option<Real>,
    /// Scale of the residual action.
    pub residual_scale: Real,
    /// Half-width of the uniform initial position offset per axis \[m\].
    pub initial_position_noise: Real,
    /// `σ` of the reward \[m\].
    pub reward_position_scale: Real,
    /// `w_u` of the reward.
    pub reward_action_weight: Real,
    /// Envelope and observation bound of the position error \[m\].
    pub max_position_error: Real,
    /// Observation bound of the velocity error [m/s].
    pub max_velocity_error: Real,
    /// Observation bound of the reference acceleration [m/s²].
    pub max_acceleration: Real,
    /// Envelope of roll and pitch \[rad\].
    pub max_tilt: Real,
    /// Envelope and observation bound of the Euler rates [rad/s].
    pub max_rate: Real,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            mode: Mode::Direct,
            dt: 1e-3,
            action_repeat: 10,
            duration: None,
            residual_scale: 0.1,
            initial_position_noise: 0.05,
            reward_position_scale: 0.2,
            reward_action_weight: 0.01,
            max_position_error: 2.0,
            max_velocity_error: 10.0,
            max_acceleration: 20.0,
            max_tilt: 1.2,
            max_rate: 20.0,
        }
    }
}

impl TaskConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// [`Error`] naming the field: every scale and bound positive and finite, the noise and the action weight
    /// non-negative, `action_repeat ≥ 1`.
    pub fn validate(&self) -> Result<()> {
        error::positive("dt", self.dt)?;
        error::positive("residual_scale", self.residual_scale)?;
        error::positive("reward_position_scale", self.reward_position_scale)?;
        error::positive("max_position_error", self.max_position_error)?;
        error::positive("max_velocity_error", self.max_velocity_error)?;
        error::positive("max_acceleration", self.max_acceleration)?;
        error::positive("max_tilt", self.max_tilt)?;
        error::positive("max_rate", self.max_rate)?;
        error::non_negative("initial_position_noise", self.initial_position_noise)?;
        error::non_negative("reward_action_weight", self.reward_action_weight)?;
        if self.action_repeat == 0 {
            return Err(Error::OutOfRange {
                name: "action_repeat",
                value: 0.0,
                rule: "action_repeat must be a positive integer",
            });
        }
        if let Some(d) = self.duration {
            error::positive("duration", d)?;
        }
        Ok(())
    }

    /// The observation's bounds (the `f32` values the Python spaces hold).
    #[allow(clippy::unnecessary_cast)] // `Real` is `f32` in the `f32` build
    pub fn observation_high(&self) -> [f32; OBSERVATION_SIZE] {
        let (p, v, a) = (
            self.max_position_error as f32,
            self.max_velocity_error as f32,
            self.max_acceleration as f32,
        );
        let (pi, r) = (math::PI as f32, self.max_rate as f32);
        [p, p, p, v, v, v, a, a, a, pi, pi, pi, r, r, r]
    }
}

/// Why an episode ended early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The state or the command stopped being finite.
    NonFinite,
    /// Position error beyond `max_position_error` (∞-norm).
    TrackingError,
    /// Roll or pitch beyond `max_tilt`.
    Tilt,
    /// An Euler rate beyond `max_rate`.
    Rate,
}

impl Termination {
    /// Every reason; a reason's code (as [`Termination::code`] gives it) is its index plus one.
    pub const ALL: [Termination; 4] = [
        Termination::NonFinite,
        Termination::TrackingError,
        Termination::Tilt,
        Termination::Rate,
    ];

    /// `"non-finite"`, `"tracking-error"`, `"tilt"`, `"rate"` (the Python `TrackingEnv`'s `reason`).
    pub fn name(&self) -> &'static str {
        match self {
            Termination::NonFinite => "non-finite",
            Termination::TrackingError => "tracking-error",
            Termination::Tilt => "tilt",
            Termination::Rate => "rate",
        }
    }

    /// 1 to 4 (0 is kept for "not terminated").
    pub fn code(&self) -> u8 {
        match self {
            Termination::NonFinite => 1,
            Termination::TrackingError => 2,
            Termination::Tilt => 3,
            Termination::Rate => 4,
        }
    }
}

/// What one environment step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The step's reward.
    pub reward: Real,
    /// Why the episode ended, if it did.
    pub terminated: Option<Termination>,
    /// The episode reached its end (and was not terminated).
    pub truncated: bool,
    /// The actuators saturated during the step.
    pub saturated: bool,
    /// The true position error's norm at the end of the step \[m\] (∞ when not finite).
    pub position_error: Real,
    /// The [`Cancel`] flag stopped the step before its end.
    pub cancelled: bool,
}

/// One vehicle's tracking task. Plain data: no allocation, [`Tracking::step`] infallible.
#[derive(Debug, Clone)]
pub struct Tracking {
    scenario: Scenario,
    config: TaskConfig,
    plant: AnyPlant,
    law: AnyController,
    noise: SensorNoise,
    sensor: Sensor,
    rng: Rng,
    seed: u64,
    steps: usize,
    k: usize,
    measured: State,
    /// The reference at `t_k` (computed once per plant step: the envelope check of step `k − 1` and the law
    /// at step `k` share it).
    reference: Reference,
    command: Command,
    hover_thrust: Real,
    torque_scale: Vec3,
    high: [f32; OBSERVATION_SIZE],
}

impl Tracking {
    /// The task on `scenario` with a `model` plant, the nominal parameters `nominal` (the law knows them,
    /// the plant flies them with the scenario's errors), the base law of `gains`, the state estimate `noise`
    /// (its seed is replaced at every reset), `config`, and the generator seed `seed`; reset.
    ///
    /// # Errors
    /// [`Error`] naming the offending parameter: the scenario's, the parameters', the gains', the noise's,
    /// `config`'s; `scenario` for a set-point scenario (its smoothing is inside [`sim::run`]); `duration`
    /// shorter than one environment step or longer than [`sim::MAX_STEPS`].
    pub fn new(
        scenario: &Scenario,
        model: PlantModel,
        nominal: &QuadrotorParams,
        gains: &AnyGains,
        noise: SensorNoise,
        config: &TaskConfig,
        seed: u64,
    ) -> Result<Self> {
        config.validate()?;
        scenario.validate()?;
        if scenario.setpoint {
            return Err(Error::Inconsistent {
                name: "scenario",
                rule: "set-point scenarios are smoothed inside sim::run; use a trajectory scenario",
            });
        }
        noise.validate()?;
        let duration = config.duration.unwrap_or(scenario.duration);
        let steps = sim::steps(duration, config.dt)?;
        if steps < config.action_repeat {
            return Err(Error::Inconsistent {
                name: "duration",
                rule: "the episode must cover at least one environment step (action_repeat * dt)",
            });
        }
        let plant = scenario.plant(model, nominal)?;
        let law = AnyController::new(nominal, gains)?;
        let hover_speed_sq = nominal.hover_rotor_speed() * nominal.hover_rotor_speed();
        let arm = nominal.arm_length * nominal.thrust_coefficient * hover_speed_sq;
        let mut task = Self {
            scenario: *scenario,
            config: *config,
            plant,
            law,
            noise,
            sensor: Sensor::new(noise)?,
            rng: Rng::new(seed),
            seed,
            steps,
            k: 0,
            measured: State::default(),
            reference: Reference::default(),
            command: Command::default(),
            hover_thrust: nominal.hover_thrust(),
            torque_scale: Vec3::new(arm, arm, 2.0 * nominal.drag_coefficient * hover_speed_sq),
            high: config.observation_high(),
        };
        task.reset();
        Ok(task)
    }

    /// Restarts the generator at `seed` (the next [`Tracking::reset`] is the seed's first episode).
    pub fn seed(&mut self, seed: u64) {
        self.seed = seed;
        self.rng = Rng::new(seed);
    }

    /// The generator's seed.
    pub fn current_seed(&self) -> u64 {
        self.seed
    }

    /// A new episode: the scenario's initial state with the position offset drawn from the generator, the
    /// law reset, the sensor re-seeded from the generator (when it has noise).
    pub fn reset(&mut self) {
        let mut initial = self.scenario.initial;
        let h = self.config.initial_position_noise;
        for i in 0..3 {
            initial.position[i] += self.rng.uniform_in(-h, h);
        }
        self.plant.reset(&initial);
        self.law.reset();
        if !self.noise.is_zero() {
            let seed = self.rng.next_u64();
            // validated in `new`; `with_seed` changes nothing else
            if let Ok(sensor) = Sensor::new(self.noise.with_seed(seed)) {
                self.sensor = sensor;
            }
        } else {
            self.sensor.reset();
        }
        self.k = 0;
        self.reference = self.reference(0);
        self.command = Command::default();
        self.measured = self.sensor.measure(&self.plant.state(), self.config.dt);
    }

    /// The sensor's current seed (what `simulate`'s `noise["seed"]` would be to fly this episode).
    pub fn noise_seed(&self) -> u64 {
        self.sensor.noise().seed
    }

    fn reference(&self, k: usize) -> Reference {
        self.scenario
            .trajectory
            .reference(k as Real * self.config.dt)
    }

    /// One environment step with `action` (clipped to `[−1, 1]`; the caller checks it is finite): up to
    /// `action_repeat` plant steps, stopping early at a termination, at the episode's end, or when `cancel`
    /// is set (checked before every plant step).
    pub fn step(&mut self, action: &[Real; ACTION_SIZE], cancel: &Cancel) -> StepOutcome {
        let a = action.map(|x| x.clamp(-1.0, 1.0));
        let dt = self.config.dt;
        let scale = self.config.residual_scale;
        let mut saturated = false;
        let mut terminated = None;
        let mut cancelled = false;
        for _ in 0..self.config.action_repeat {
            if self.k >= self.steps {
                break;
            }
            if cancel.is_cancelled() {
                cancelled = true;
                break;
            }
            let k = self.k;
            let t = k as Real * dt;
            let command = match self.config.mode {
                Mode::Residual => {
                    let out: ControlOutput = self.law.update(t, &self.measured, &self.reference(k));
                    let law = out.command;
                    Command {
                        thrust: law.thrust + scale * (self.hover_thrust * a[0]),
                        torque: Vec3::new(
                            law.torque.x + scale * (a[1] * self.torque_scale.x),
                            law.torque.y + scale * (a[2] * self.torque_scale.y),
                            law.torque.z + scale * (a[3] * self.torque_scale.z),
                        ),
                    }
                }
                Mode::Direct => Command {
                    thrust: self.hover_thrust * (1.0 + a[0]),
                    torque: Vec3::new(
                        a[1] * self.torque_scale.x,
                        a[2] * self.torque_scale.y,
                        a[3] * self.torque_scale.z,
                    ),
                },
            };
            if !command.is_finite() {
                terminated = Some(Termination::NonFinite);
                break;
            }
            let disturbance = self.scenario.disturbance.at(t);
            let info = self.plant.step(&command, &disturbance, dt);
            self.law.set_saturated(info.saturated);
            saturated |= info.saturated;
            self.command = command;
            self.k += 1;
            let state = self.plant.state();
            self.measured = self.sensor.measure(&state, dt);
            self.reference = self.reference(self.k);
            terminated = self.left_envelope(&state);
            if terminated.is_some() {
                break;
            }
        }
        let error = self.position_error();
        let a2: Real = a.iter().map(|x| x * x).sum();
        let reward = math::exp(-error / self.config.reward_position_scale)
            - self.config.reward_action_weight * a2 / 4.0;
        StepOutcome {
            reward,
            terminated,
            truncated: terminated.is_none() && !cancelled && self.k >= self.steps,
            saturated,
            position_error: error,
            cancelled,
        }
    }

    fn left_envelope(&self, s: &State) -> Option<Termination> {
        if !s.is_finite() {
            return Some(Termination::NonFinite);
        }
        let e = s.position - self.reference.position;
        if e.amax() > self.config.max_position_error {
            return Some(Termination::TrackingError);
        }
        if math::abs(s.attitude.x).max(math::abs(s.attitude.y)) > self.config.max_tilt {
            return Some(Termination::Tilt);
        }
        if s.attitude_rate.amax() > self.config.max_rate {
            return Some(Termination::Rate);
        }
        None
    }

    /// The true position error's norm now \[m\] (∞ when not finite).
    pub fn position_error(&self) -> Real {
        let e = math::norm3(&(self.plant.state().position - self.reference.position));
        if e.is_finite() {
            e
        } else {
            Real::INFINITY
        }
    }

    /// The observation of the current (measured) state, clipped to its bounds, NaN as 0.
    pub fn observe(&self, out: &mut [f32; OBSERVATION_SIZE]) {
        let s = &self.measured;
        let r = &self.reference;
        let ep = s.position - r.position;
        let ev = s.velocity - r.velocity;
        let raw: [Real; OBSERVATION_SIZE] = [
            ep.x,
            ep.y,
            ep.z,
            ev.x,
            ev.y,
            ev.z,
            r.acceleration.x,
            r.acceleration.y,
            r.acceleration.z,
            s.attitude.x,
            s.attitude.y,
            math::wrap_angle(s.attitude.z - r.yaw),
            s.attitude_rate.x,
            s.attitude_rate.y,
            s.attitude_rate.z - r.yaw_rate,
        ];
        #[allow(clippy::unnecessary_cast)] // `Real` is `f32` in the `f32` build
        for ((o, x), h) in out.iter_mut().zip(raw).zip(self.high) {
            let h = h as Real;
            *o = if x.is_nan() { 0.0 } else { x.clamp(-h, h) } as f32;
        }
    }

    /// The true state.
    pub fn state(&self) -> State {
        self.plant.state()
    }

    /// Simulated time \[s\].
    pub fn time(&self) -> Real {
        self.k as Real * self.config.dt
    }

    /// The last command applied `(U, τφ, τθ, τψ)`.
    pub fn command(&self) -> Command {
        self.command
    }

    /// Plant steps in one episode.
    pub fn episode_steps(&self) -> usize {
        self.steps
    }

    /// The settings.
    pub fn config(&self) -> &TaskConfig {
        &self.config
    }
}

/// The per-environment outputs of `VecEnv::step` and `VecEnv::reset`, each slice `N` (or `N ×` width)
/// long, row-major.
#[derive(Debug)]
pub struct Outputs<'a> {
    /// `N × 15` observations (after an automatic reset: the new episode's first).
    pub observations: &'a mut [f32],
    /// `N` rewards.
    pub rewards: &'a mut [Real],
    /// `N` terminated flags.
    pub terminated: &'a mut [bool],
    /// `N` truncated flags.
    pub truncated: &'a mut [bool],
    /// `N × 15` last observations of the episodes that ended in this step (others untouched).
    pub final_observations: &'a mut [f32],
    /// `N` reasons ([`Termination::code`], 0 when not terminated).
    pub reasons: &'a mut [u8],
    /// `N` saturated flags.
    pub saturated: &'a mut [bool],
    /// `N` position errors at the end of the step \[m\].
    pub position_errors: &'a mut [Real],
    /// `N × 12` true states at the end of the step (before an automatic reset): position, velocity,
    /// attitude, attitude rate.
    pub states: &'a mut [Real],
    /// `N` simulated times at the end of the step (before an automatic reset) \[s\].
    pub times: &'a mut [Real],
}

/// Numbers in one row of [`Outputs::states`].
pub const STATE_SIZE: usize = 12;

#[cfg(feature = "parallel")]
fn write_state(s: &State, out: &mut [Real]) {
    for (o, v) in
        out.chunks_exact_mut(3)
            .zip([&s.position, &s.velocity, &s.attitude, &s.attitude_rate])
    {
        o.copy_from_slice(v.as_slice());
    }
}

#[cfg(feature = "parallel")]
/// A row of outputs for one environment.
struct Row<'a> {
    obs: &'a mut [f32],
    reward: &'a mut Real,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
    final_obs: &'a mut [f32],
    reason: &'a mut u8,
    saturated: &'a mut bool,
    error: &'a mut Real,
    state: &'a mut [Real],
    time: &'a mut Real,
}

#[cfg(feature = "parallel")]
fn obs_row(out: &mut [f32]) -> &mut [f32; OBSERVATION_SIZE] {
    // rows are cut OBSERVATION_SIZE long by `chunks_exact_mut`
    out.try_into().unwrap_or_else(|_| unreachable!())
}

#[cfg(feature = "parallel")]
impl Tracking {
    /// One step into `row`, resetting (same step) when the episode ends. Returns whether it was cancelled.
    fn step_into(&mut self, action: &[Real], cancel: &Cancel, row: Row<'_>) -> bool {
        let mut a = [0.0; ACTION_SIZE];
        a.copy_from_slice(action);
        let o = self.step(&a, cancel);
        *row.reward = o.reward;
        *row.terminated = o.terminated.is_some();
        *row.truncated = o.truncated;
        *row.reason = o.terminated.map_or(0, |t| t.code());
        *row.saturated = o.saturated;
        *row.error = o.position_error;
        write_state(&self.state(), row.state);
        *row.time = self.time();
        self.observe(obs_row(row.obs));
        if o.terminated.is_some() || o.truncated {
            row.final_obs.copy_from_slice(row.obs);
            self.reset();
            self.observe(obs_row(row.obs));
        }
        o.cancelled
    }
}

/// Many [`Tracking`] tasks stepped together across threads (rayon, work stealing over environments) —
/// results bit-identical whatever the number of threads, since each environment carries its own generator.
#[cfg(feature = "parallel")]
pub struct VecEnv {
    envs: std::vec::Vec<Tracking>,
    pool: Option<rayon::ThreadPool>,
}

#[cfg(feature = "parallel")]
impl VecEnv {
    /// The environments `envs` stepped on the global pool (`threads = 0`) or on a pool of `threads` threads.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming `num_envs` when `envs` is empty, [`Error::Inconsistent`] naming `threads`
    /// when the pool cannot start.
    pub fn new(envs: std::vec::Vec<Tracking>, threads: usize) -> Result<Self> {
        if envs.is_empty() {
            return Err(Error::OutOfRange {
                name: "num_envs",
                value: 0.0,
                rule: "num_envs must be at least 1",
            });
        }
        let pool = if threads == 0 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|_| Error::Inconsistent {
                        name: "threads",
                        rule: "the thread pool could not be started",
                    })?,
            )
        };
        Ok(Self { envs, pool })
    }

    /// How many environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Never: [`VecEnv::new`] refuses no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments.
    pub fn envs(&self) -> &[Tracking] {
        &self.envs
    }

    /// Seeds environment `i` with `seed + i` (wrapping) when `seed` is given, then resets every environment
    /// and writes the first observations, the states and the times (rewards, flags zero).
    pub fn reset(&mut self, seed: Option<u64>, out: Outputs<'_>) {
        for (i, env) in self.envs.iter_mut().enumerate() {
            if let Some(s) = seed {
                env.seed(crate::batch::run_seed(s, i));
            }
            env.reset();
        }
        out.rewards.fill(0.0);
        out.terminated.fill(false);
        out.truncated.fill(false);
        out.reasons.fill(0);
        out.saturated.fill(false);
        for (i, env) in self.envs.iter().enumerate() {
            let o = &mut out.observations[i * OBSERVATION_SIZE..(i + 1) * OBSERVATION_SIZE];
            env.observe(obs_row(o));
            write_state(
                &env.state(),
                &mut out.states[i * STATE_SIZE..(i + 1) * STATE_SIZE],
            );
            out.position_errors[i] = env.position_error();
            out.times[i] = env.time();
        }
    }

    /// Steps every environment with its row of `actions` (`N × 4`, finite: the caller checks), writing `out`;
    /// an environment whose episode ends is reset in the same step (its last observation in
    /// `final_observations`). Returns whether `cancel` stopped it (the outputs are then partial).
    ///
    /// # Panics
    /// When a slice's length is not `N` times its width (the binding allocates them so).
    pub fn step(&mut self, actions: &[Real], cancel: &Cancel, out: Outputs<'_>) -> bool {
        use rayon::prelude::*;
        let n = self.envs.len();
        assert!(
            actions.len() == n * ACTION_SIZE
                && out.observations.len() == n * OBSERVATION_SIZE
                && out.final_observations.len() == n * OBSERVATION_SIZE
                && out.states.len() == n * STATE_SIZE
                && [
                    out.rewards.len(),
                    out.position_errors.len(),
                    out.times.len()
                ]
                .iter()
                .all(|&l| l == n)
                && [
                    out.terminated.len(),
                    out.truncated.len(),
                    out.saturated.len()
                ]
                .iter()
                .all(|&l| l == n)
                && out.reasons.len() == n,
            "vec_env::VecEnv::step: output slices of the wrong length"
        );
        let envs = &mut self.envs;
        let mut work = move || {
            envs.par_iter_mut()
                .zip(actions.par_chunks_exact(ACTION_SIZE))
                .zip(out.observations.par_chunks_exact_mut(OBSERVATION_SIZE))
                .zip(
                    out.final_observations
                        .par_chunks_exact_mut(OBSERVATION_SIZE),
                )
                .zip(out.states.par_chunks_exact_mut(STATE_SIZE))
                .zip(out.rewards.par_iter_mut())
                .zip(out.position_errors.par_iter_mut())
                .zip(out.times.par_iter_mut())
                .zip(out.terminated.par_iter_mut())
                .zip(out.truncated.par_iter_mut())
                .zip(out.saturated.par_iter_mut())
                .zip(out.reasons.par_iter_mut())
                .map(
                    |(
                        (
                            (
                                (
                                    (
                                        (
                                            (((((env, action), obs), final_obs), state), reward),
                                            error,
                                        ),
                                        time,
                                    ),
                                    terminated,
                                ),
                                truncated,
                            ),
                            saturated,
                        ),
                        reason,
                    )| {
                        let row = Row {
                            obs,
                            reward,
                            terminated,
                            truncated,
                            final_obs,
                            reason,
                            saturated,
                            error,
                            state,
                            time,
                        };
                        env.step_into(action, cancel, row)
                    },
                )
                .reduce(|| false, |a, b| a || b)
        };
        match &self.pool {
            Some(pool) => pool.install(work),
            None => work(),
        }
    }
}

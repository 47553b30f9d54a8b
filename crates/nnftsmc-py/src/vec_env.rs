//! `VecEnv`: many tracking tasks (`nnftsmc_core::vec_env`) stepped in one call across cores with the GIL
//! released, writing into NumPy arrays allocated once at construction (the Python
//! `nnftsmc.integrations.gym.TrackingVectorEnv` builds the gymnasium API on it).
//!
//! A step whose work is small (fewer than [`INLINE_PLANT_STEPS`] plant steps in all, a few milliseconds)
//! runs on the calling thread with the GIL released and checks for signals after it; a larger one runs on a
//! worker thread through [`watch::run`], so that Ctrl-C stops it within [`watch::POLL`] plus one plant step.

use crate::controller;
use crate::errors::{invalid, IntoPyResult};
use crate::params::PyQuadrotorParams;
use crate::plant::model;
use crate::scenario;
use crate::simulate;
use crate::watch;
use nnftsmc_core::cancel::Cancel;
use nnftsmc_core::registry::{AnyGains, GainSet};
use nnftsmc_core::vec_env::{
    Mode, Outputs, TaskConfig, Termination, Tracking, VecEnv, ACTION_SIZE, OBSERVATION_SIZE,
    STATE_SIZE,
};
use nnftsmc_core::{QuadrotorParams, Real};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Steps at most this many plant steps (over all environments) on the calling thread; more go to a worker
/// thread that Ctrl-C can stop mid-step.
const INLINE_PLANT_STEPS: usize = 16_384;

/// The environments and the arrays every step writes (module docs).
#[pyclass(name = "VecEnv", module = "nnftsmc._nnftsmc")]
pub(crate) struct PyVecEnv {
    inner: VecEnv,
    /// The actions of the step being taken, checked and converted before anything is stepped.
    actions: Vec<Real>,
    buffers: Buffers,
    gains: Py<PyDict>,
    gain_set: &'static str,
}

/// The arrays a step writes.
struct Buffers {
    observations: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<Real>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    final_observations: Py<PyArray2<f32>>,
    reasons: Py<PyArray1<u8>>,
    saturated: Py<PyArray1<bool>>,
    position_errors: Py<PyArray1<Real>>,
    states: Py<PyArray2<Real>>,
    times: Py<PyArray1<Real>>,
}

/// Runs `f` with the output arrays as the core's [`Outputs`].
fn with_outputs<R>(env: &Buffers, py: Python<'_>, f: impl FnOnce(Outputs<'_>) -> R) -> PyResult<R> {
    let mut observations = env.observations.bind(py).try_readwrite()?;
    let mut rewards = env.rewards.bind(py).try_readwrite()?;
    let mut terminated = env.terminated.bind(py).try_readwrite()?;
    let mut truncated = env.truncated.bind(py).try_readwrite()?;
    let mut final_observations = env.final_observations.bind(py).try_readwrite()?;
    let mut reasons = env.reasons.bind(py).try_readwrite()?;
    let mut saturated = env.saturated.bind(py).try_readwrite()?;
    let mut position_errors = env.position_errors.bind(py).try_readwrite()?;
    let mut states = env.states.bind(py).try_readwrite()?;
    let mut times = env.times.bind(py).try_readwrite()?;
    Ok(f(Outputs {
        observations: observations.as_slice_mut()?,
        rewards: rewards.as_slice_mut()?,
        terminated: terminated.as_slice_mut()?,
        truncated: truncated.as_slice_mut()?,
        final_observations: final_observations.as_slice_mut()?,
        reasons: reasons.as_slice_mut()?,
        saturated: saturated.as_slice_mut()?,
        position_errors: position_errors.as_slice_mut()?,
        states: states.as_slice_mut()?,
        times: times.as_slice_mut()?,
    }))
}

/// `actions` as `(N, 4)` numbers into `out`, or a `ParameterError` naming `actions` (nothing written that
/// matters: the caller steps nothing then).
fn read_actions(obj: &Bound<'_, PyAny>, n: usize, out: &mut [Real]) -> PyResult<()> {
    let shape_error = |shape: &[usize], dtype: String| {
        invalid(
            "actions",
            format_args!(
                "actions: expected a float32 or float64 array of shape ({n}, {ACTION_SIZE}), got shape \
                 {shape:?} of dtype {dtype}"
            ),
        )
    };
    // (no allocation: the rows are copied straight from the array, whatever its strides)
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if a.shape() != [n, ACTION_SIZE] {
            return Err(shape_error(a.shape(), "float64".into()));
        }
        let r = a.try_readonly()?;
        for (o, x) in out.iter_mut().zip(r.as_array().iter()) {
            *o = *x as Real;
        }
    } else if let Ok(a) = obj.cast::<PyArray2<f32>>() {
        if a.shape() != [n, ACTION_SIZE] {
            return Err(shape_error(a.shape(), "float32".into()));
        }
        let r = a.try_readonly()?;
        for (o, x) in out.iter_mut().zip(r.as_array().iter()) {
            *o = *x as Real;
        }
    } else if let Ok(a) = obj.cast::<numpy::PyUntypedArray>() {
        return Err(shape_error(a.shape(), a.dtype().to_string()));
    } else {
        return Err(invalid(
            "actions",
            format_args!(
                "actions: expected a NumPy array of shape ({n}, {ACTION_SIZE}), got {}",
                obj.get_type().name()?
            ),
        ));
    }
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        return Err(invalid(
            "actions",
            format_args!(
                "actions: must be finite, got {} for environment {} (entry {})",
                out[i],
                i / ACTION_SIZE,
                i % ACTION_SIZE
            ),
        ));
    }
    Ok(())
}

#[pymethods]
impl PyVecEnv {
    /// One environment per entry of `scenarios` (dicts of `check_scenario`'s layout) with the nominal
    /// parameters `params` (one per environment, `None` for Set A), the `plant` model, the base law
    /// `controller` and `gains` (over its flight or default gains as `simulate` chooses them), the `noise`
    /// model (as `simulate`'s; its seed is drawn at every reset), `mode`, the task's settings, the generator
    /// `seed` (environment `i` gets `seed + i`) and `threads` (0: every core).
    #[new]
    #[pyo3(signature = (scenarios, params, *, mode, plant, controller, gains, noise, dt, action_repeat,
        duration, residual_scale, initial_position_noise, reward_position_scale, reward_action_weight,
        max_position_error, max_velocity_error, max_acceleration, max_tilt, max_rate, seed, threads))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenarios: &Bound<'_, PyList>,
        params: &Bound<'_, PyList>,
        mode: &str,
        plant: &str,
        controller: &str,
        gains: Option<&Bound<'_, PyDict>>,
        noise: Option<&Bound<'_, PyAny>>,
        dt: Real,
        action_repeat: usize,
        duration: Option<Real>,
        residual_scale: Real,
        initial_position_noise: Real,
        reward_position_scale: Real,
        reward_action_weight: Real,
        max_position_error: Real,
        max_velocity_error: Real,
        max_acceleration: Real,
        max_tilt: Real,
        max_rate: Real,
        seed: u64,
        threads: usize,
    ) -> PyResult<Self> {
        let n = scenarios.len();
        if params.len() != n {
            return Err(invalid(
                "params",
                format_args!(
                    "params: expected {n} entries (one per environment), got {}",
                    params.len()
                ),
            ));
        }
        let mode = Mode::from_name(mode).map_err(|_| {
            invalid(
                "mode",
                format_args!("mode: expected 'direct' or 'residual', got {mode:?}"),
            )
        })?;
        let config = TaskConfig {
            mode,
            dt,
            action_repeat,
            duration,
            residual_scale,
            initial_position_noise,
            reward_position_scale,
            reward_action_weight,
            max_position_error,
            max_velocity_error,
            max_acceleration,
            max_tilt,
            max_rate,
        };
        config.validate().py()?;
        let kind = controller::kind(controller)?;
        let model = model(plant)?;
        let noise = simulate::noise(noise.filter(|v| !v.is_none()))?;
        let mut envs = Vec::with_capacity(n);
        let mut first_gains = None;
        let mut parsed: Option<(Bound<'_, PyAny>, nnftsmc_core::scenario::Scenario)> = None;
        let mut designed: Vec<(QuadrotorParams, (AnyGains, &'static str))> = Vec::new();
        for (i, (sc, p)) in scenarios.iter().zip(params.iter()).enumerate() {
            // the same dict object for many environments is parsed once
            let sc = match &parsed {
                Some((obj, s)) if obj.is(&sc) => *s,
                _ => {
                    let s = scenario::from_py(&sc)?;
                    parsed = Some((sc.clone(), s));
                    s
                }
            };
            let nominal = if p.is_none() {
                Default::default()
            } else {
                p.extract::<PyRef<'_, PyQuadrotorParams>>()?.inner
            };
            // the flight rule designs gains for a vehicle (milliseconds): once per distinct nominal vehicle
            let (g, set) = match designed.iter().find(|(p, _)| *p == nominal) {
                Some((_, gs)) => *gs,
                None => {
                    let gs = controller::run_gains(
                        GainSet::Auto,
                        kind,
                        gains,
                        model,
                        &nominal,
                        1.0 / dt,
                        &noise,
                    )?;
                    designed.push((nominal, gs));
                    gs
                }
            };
            if first_gains.is_none() {
                first_gains = Some((g, set));
            }
            let env = Tracking::new(
                &sc,
                model,
                &nominal,
                &g,
                noise,
                &config,
                nnftsmc_core::batch::run_seed(seed, i),
            )
            .py()?;
            envs.push(env);
        }
        let inner = VecEnv::new(envs, threads).py()?;
        let (g, gain_set) =
            first_gains.unwrap_or_else(|| unreachable!("VecEnv::new refused n = 0"));
        let buffers = Buffers {
            observations: PyArray2::zeros(py, [n, OBSERVATION_SIZE], false).unbind(),
            rewards: PyArray1::zeros(py, n, false).unbind(),
            terminated: PyArray1::zeros(py, n, false).unbind(),
            truncated: PyArray1::zeros(py, n, false).unbind(),
            final_observations: PyArray2::zeros(py, [n, OBSERVATION_SIZE], false).unbind(),
            reasons: PyArray1::zeros(py, n, false).unbind(),
            saturated: PyArray1::zeros(py, n, false).unbind(),
            position_errors: PyArray1::zeros(py, n, false).unbind(),
            states: PyArray2::zeros(py, [n, STATE_SIZE], false).unbind(),
            times: PyArray1::zeros(py, n, false).unbind(),
        };
        Ok(Self {
            inner,
            actions: vec![0.0; n * ACTION_SIZE],
            buffers,
            gains: controller::gains_dict(py, &g)?.unbind(),
            gain_set,
        })
    }

    /// Resets every environment (re-seeding environment `i` with `seed + i` when `seed` is given) and writes
    /// the first observations (rewards and flags zero).
    #[pyo3(signature = (seed = None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let seed = seed
            .filter(|s| !s.is_none())
            .map(|s| {
                s.extract::<u64>().map_err(|_| {
                    invalid(
                        "seed",
                        format_args!("seed: expected an integer in [0, 2**64), got {s}"),
                    )
                })
            })
            .transpose()?;
        let inner = &mut self.inner;
        with_outputs(&self.buffers, py, |out| inner.reset(seed, out))
    }

    /// Steps every environment with its row of `actions` (`(N, 4)`, float32 or float64, finite; clipped to
    /// `[−1, 1]`), resetting those whose episode ends in the same step. A bad `actions` is a
    /// `ParameterError` naming it and steps nothing. Ctrl-C raises `KeyboardInterrupt` (module docs).
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.inner.len();
        read_actions(actions, n, &mut self.actions)?;
        let plant_steps = n.saturating_mul(self.inner.envs()[0].config().action_repeat);
        let (inner, actions) = (&mut self.inner, &self.actions);
        with_outputs(&self.buffers, py, |out| {
            let cancel = Cancel::new();
            if plant_steps <= INLINE_PLANT_STEPS {
                py.detach(|| inner.step(actions, &cancel, out));
                py.check_signals()
            } else {
                let cancel_ref = &cancel;
                watch::run(
                    py,
                    &cancel,
                    move |_| inner.step(actions, cancel_ref, out),
                    |_| Ok(()),
                )
                .map(|_| ())
            }
        })?
    }

    /// The number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }
    /// `(N, 15)` float32 observations (the same array every step).
    #[getter]
    fn observations(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.buffers.observations.clone_ref(py)
    }
    /// `(N,)` rewards of the last step.
    #[getter]
    fn rewards(&self, py: Python<'_>) -> Py<PyArray1<Real>> {
        self.buffers.rewards.clone_ref(py)
    }
    /// `(N,)` terminated flags of the last step.
    #[getter]
    fn terminated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.buffers.terminated.clone_ref(py)
    }
    /// `(N,)` truncated flags of the last step.
    #[getter]
    fn truncated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.buffers.truncated.clone_ref(py)
    }
    /// `(N, 15)` last observations of the episodes that ended in the last step (rows of the others stale).
    #[getter]
    fn final_observations(&self, py: Python<'_>) -> Py<PyArray2<f32>> {
        self.buffers.final_observations.clone_ref(py)
    }
    /// `(N,)` termination codes of the last step: 0 none, else an index into `termination_reasons` plus one.
    #[getter]
    fn reasons(&self, py: Python<'_>) -> Py<PyArray1<u8>> {
        self.buffers.reasons.clone_ref(py)
    }
    /// `(N,)` whether the actuators saturated during the last step.
    #[getter]
    fn saturated(&self, py: Python<'_>) -> Py<PyArray1<bool>> {
        self.buffers.saturated.clone_ref(py)
    }
    /// `(N,)` true position errors at the end of the last step [m].
    #[getter]
    fn position_errors(&self, py: Python<'_>) -> Py<PyArray1<Real>> {
        self.buffers.position_errors.clone_ref(py)
    }
    /// `(N, 12)` true states at the end of the last step, before an automatic reset: position, velocity,
    /// attitude, attitude rate.
    #[getter]
    fn states(&self, py: Python<'_>) -> Py<PyArray2<Real>> {
        self.buffers.states.clone_ref(py)
    }
    /// `(N,)` simulated times at the end of the last step, before an automatic reset [s].
    #[getter]
    fn times(&self, py: Python<'_>) -> Py<PyArray1<Real>> {
        self.buffers.times.clone_ref(py)
    }
    /// The names of the termination codes 1, 2, …
    #[staticmethod]
    fn termination_reasons() -> Vec<&'static str> {
        Termination::ALL.iter().map(Termination::name).collect()
    }
    /// The observation's bounds (15 float32 values as floats).
    #[getter]
    fn observation_high(&self) -> Vec<f32> {
        self.inner.envs()[0].config().observation_high().to_vec()
    }
    /// The sensor seed of each environment's current episode (`simulate`'s `noise["seed"]` for the same
    /// run).
    #[getter]
    fn noise_seeds(&self) -> Vec<u64> {
        self.inner.envs().iter().map(Tracking::noise_seed).collect()
    }
    /// Plant steps in one episode.
    #[getter]
    fn episode_steps(&self) -> usize {
        self.inner.envs()[0].episode_steps()
    }
    /// The first environment's base-law gains (every gain that flies) and where they started.
    #[getter]
    fn gains(&self, py: Python<'_>) -> (Py<PyDict>, &'static str) {
        (self.gains.clone_ref(py), self.gain_set)
    }
}

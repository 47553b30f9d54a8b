//! `Controller`: any registered control law, one step at a time, for users who fly their own simulator; and
//! the gains dicts that `simulate` takes.

use crate::convert::{self, array3};
use crate::errors::{invalid, value_error, IntoPyResult};
use crate::params::{nominal, PyQuadrotorParams};
use crate::simulate;
use nnftsmc_core::controller::{ControlOutput, Controller, LoopDiagnostics};
use nnftsmc_core::error;
use nnftsmc_core::noise::{SensorNoise, DEFAULT_PRESET};
use nnftsmc_core::params::QuadrotorParams;
use nnftsmc_core::plant::PlantModel;
use nnftsmc_core::registry::{
    AnyController, AnyGains, ControllerKind, GainSet, FLIGHT_RULED, FLIGHT_RULED_NAMES,
};
use nnftsmc_core::{Error, Real, Tunable};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The controller kind called `name`.
pub(crate) fn kind(name: &str) -> PyResult<ControllerKind> {
    ControllerKind::from_name(name).map_err(|_| {
        invalid(
            "controller",
            format_args!(
                "unknown controller {name:?} (known: {})",
                names().join(", ")
            ),
        )
    })
}

fn names() -> Vec<&'static str> {
    ControllerKind::ALL
        .iter()
        .map(ControllerKind::name)
        .collect()
}

/// `kind`'s default gains with the entries of `gains` (`{key: number | [3 numbers]}`) applied.
pub(crate) fn gains(kind: ControllerKind, gains: Option<&Bound<'_, PyDict>>) -> PyResult<AnyGains> {
    gains_over(AnyGains::default_for(kind), gains)
}

/// The gains a run starts from under the gain set `set` for the control rate `rate` [Hz] (callers pass `1/dt`
/// unless told otherwise), with the user's entries over them, and the set that decided them: the core's rule,
/// [`AnyGains::for_run`] — the binding holds none of its own.
pub(crate) fn run_gains(
    set: GainSet,
    kind: ControllerKind,
    gains: Option<&Bound<'_, PyDict>>,
    plant: PlantModel,
    nominal: &QuadrotorParams,
    rate: Real,
    sensing: &SensorNoise,
) -> PyResult<(AnyGains, &'static str)> {
    let (base, set) = AnyGains::for_run(kind, set, plant, nominal, rate, sensing).py()?;
    Ok((gains_over(base, gains)?, set.name()))
}

/// The gain set called `name` (`"auto"`, `"default"`, `"flight"`).
pub(crate) fn gain_set(name: &str) -> PyResult<GainSet> {
    GainSet::from_name(name).map_err(|_| {
        let names: Vec<&str> = GainSet::ALL.iter().map(|s| s.name()).collect();
        invalid(
            "gain_set",
            format_args!(
                "gain_set: expected one of {}, got {name:?}",
                names.join(", ")
            ),
        )
    })
}

/// `base` with the entries of `gains` (`{key: number | [3 numbers]}`) applied.
fn gains_over(base: AnyGains, gains: Option<&Bound<'_, PyDict>>) -> PyResult<AnyGains> {
    let kind = base.kind();
    let mut g = base;
    if let Some(gains) = gains {
        for (key, value) in gains.iter() {
            let key: String = key
                .extract()
                .map_err(|_| invalid("gains", "gains: keys must be strings"))?;
            let context = format!("gains[{key:?}]");
            let values = convert::numbers(&value, &context)?;
            g.set(&key, &values).map_err(|e| match e {
                Error::Unknown { .. } => invalid(
                    &key,
                    format_args!(
                        "unknown gain {key:?} for {} (known: {})",
                        kind.name(),
                        g.keys().join(", ")
                    ),
                ),
                other => value_error(other, Some(&context)),
            })?;
        }
    }
    Ok(g)
}

/// The gains as `{key: float | [3 floats]}`.
pub(crate) fn gains_dict<'py>(py: Python<'py>, g: &AnyGains) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut buf = [0.0; 3];
    for key in g.keys() {
        match g.get(key, &mut buf) {
            Some(1) => d.set_item(*key, buf[0])?,
            Some(n) => d.set_item(*key, buf[..n].to_vec())?,
            None => {}
        }
    }
    Ok(d)
}

/// The names `simulate` and `Controller` accept, NN-NFTSMC first.
#[pyfunction]
pub(crate) fn controllers() -> Vec<&'static str> {
    names()
}

/// The default gains of the controller called `name`, as `{key: float | [3 floats]}`.
#[pyfunction]
pub(crate) fn default_gains<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    gains_dict(py, &AnyGains::default_for(kind(name)?))
}

/// Flight gains of the controller called `name` (`nn-nftsmc`, `nftsmc`, `gftsmc`) for the vehicle `params`
/// at the control rate `rate` [Hz] and the expected state estimate `sensing` (a preset name or a noise dict
/// as `simulate`'s `noise`; default the rule's default estimator, `"ekf-mocap"`), as
/// `{key: float | [3 floats]}` (the design rule of `nnftsmc_core::flight`: bandwidths from the rate, the
/// motor lag and the torque authority, observers and differentiator within the sensing's noise budgets;
/// actuator limits, anti-windup and a boundary layer on).
#[pyfunction]
#[pyo3(signature = (name, params, rate, *, sensing = None))]
pub(crate) fn flight_gains<'py>(
    py: Python<'py>,
    name: &str,
    params: PyRef<'py, PyQuadrotorParams>,
    rate: &Bound<'py, PyAny>,
    sensing: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = kind(name)?;
    let rate = convert::real(rate, "rate")?;
    if !AnyGains::has_flight_rule(kind) {
        return Err(invalid(
            "name",
            format_args!(
                "no flight rule for {name:?}: flight gains exist for {FLIGHT_RULED_NAMES} (the other controllers' defaults are their gains)",
            ),
        ));
    }
    let sensing = match sensing {
        Some(s) => simulate::noise(Some(s))?,
        None => simulate::preset(DEFAULT_PRESET)?,
    };
    let g = AnyGains::for_vehicle_sensing(kind, &params.inner, rate, &sensing).py()?;
    gains_dict(py, &g)
}

/// The gains a run of `name` on `plant` at period `dt` [s] flies with `gains` over them, and where they started
/// (`"flight"` or `"default"`): the rule of `simulate` (`gain_set`, `rate` as there: the flight rule's rate is
/// `rate` [Hz] when given, else `1/dt`; one of the two is needed), for other loops that fly our plants (the gym
/// environment, the RotorPy adapter); `noise` is the sensing the flight gains are designed for (`simulate`'s
/// noise: a perfect state when `None`).
#[pyfunction]
#[pyo3(name = "run_gains", signature = (name, plant, dt = None, params = None, gains = None, noise = None, *,
    rate = None, gain_set = "auto"))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_gains_dict<'py>(
    py: Python<'py>,
    name: &str,
    plant: &str,
    dt: Option<Real>,
    params: Option<PyRef<'py, PyQuadrotorParams>>,
    gains: Option<&Bound<'py, PyDict>>,
    noise: Option<&Bound<'py, PyAny>>,
    rate: Option<Real>,
    gain_set: &str,
) -> PyResult<(Bound<'py, PyDict>, &'static str)> {
    let rate = match (rate, dt) {
        (Some(r), _) => error::positive("rate", r).py()?,
        (None, Some(dt)) => 1.0 / error::positive("dt", dt).py()?,
        (None, None) => return Err(invalid("dt", "dt: give the period dt [s] or the rate [Hz]")),
    };
    let (g, set) = run_gains(
        self::gain_set(gain_set)?,
        kind(name)?,
        gains,
        crate::plant::model(plant)?,
        &nominal(params),
        rate,
        &simulate::noise(noise)?,
    )?;
    Ok((gains_dict(py, &g)?, set))
}

/// The controllers `flight_gains` has a rule for.
#[pyfunction]
pub(crate) fn flight_controllers() -> Vec<&'static str> {
    FLIGHT_RULED.iter().map(ControllerKind::name).collect()
}

/// A control law by name, built from the nominal parameters (the controller's model of the vehicle; Set A
/// when omitted) and gains (`{key: number | [3 numbers]}` over the law's defaults). `update` is one control
/// step; `t` must not decrease between calls (`reset()` starts over).
#[pyclass(name = "Controller", module = "nnftsmc._nnftsmc")]
pub(crate) struct PyController {
    inner: AnyController,
    kind: ControllerKind,
    gains: AnyGains,
    params: QuadrotorParams,
    last_t: Option<Real>,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (name = "nn-nftsmc", params = None, gains = None))]
    fn new(
        name: &str,
        params: Option<PyRef<'_, PyQuadrotorParams>>,
        gains: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let kind = kind(name)?;
        let params = nominal(params);
        let gains = self::gains(kind, gains)?;
        Ok(Self {
            inner: AnyController::new(&params, &gains).py()?,
            kind,
            gains,
            params,
            last_t: None,
        })
    }

    /// One control step at time `t` [s] from the measured `state` (a dict or object with `position`,
    /// `velocity`, `attitude`, `attitude_rate`, e.g. a `Plant`) and the `reference` (a dict with `position`
    /// and optionally `velocity`, `acceleration`, `yaw`, `yaw_rate`, `yaw_acceleration`; zero when absent).
    fn update(
        &mut self,
        t: Real,
        state: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
    ) -> PyResult<PyControlOutput> {
        error::finite("t", t).py()?;
        if let Some(last) = self.last_t {
            if t < last {
                return Err(invalid(
                    "t",
                    format_args!(
                        "t must not decrease: {t} after {last} (call reset() to start over)"
                    ),
                ));
            }
        }
        let state = convert::state(state)?;
        state.validate().py()?;
        let reference = convert::reference(reference)?;
        reference.validate().py()?;
        self.last_t = Some(t);
        Ok(PyControlOutput {
            inner: self.inner.update(t, &state, &reference),
        })
    }

    /// Forgets every internal state (adapted weights, observer states, integrators).
    fn reset(&mut self) {
        self.inner.reset();
        self.last_t = None;
    }

    /// Tells the law whether the actuators saturated on the last step (laws with adaptation may freeze it).
    fn set_saturated(&mut self, saturated: bool) {
        self.inner.set_saturated(saturated);
    }

    /// The law's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.kind.name()
    }
    /// The gains in force, `{key: float | [3 floats]}`.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        gains_dict(py, &self.gains)
    }
    /// The nominal parameters the law was built with.
    #[getter]
    fn params(&self) -> PyQuadrotorParams {
        PyQuadrotorParams { inner: self.params }
    }

    fn __repr__(&self) -> String {
        format!("Controller({:?})", self.kind.name())
    }
}

/// What `Controller.update` returns: the command and the terms that produced it.
#[pyclass(name = "ControlOutput", module = "nnftsmc._nnftsmc", frozen)]
pub(crate) struct PyControlOutput {
    inner: ControlOutput,
}

fn loop_dict<'py>(py: Python<'py>, l: &LoopDiagnostics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("error", array3(py, &l.error))?;
    d.set_item("s", array3(py, &l.s))?;
    d.set_item("equivalent", array3(py, &l.equivalent))?;
    d.set_item("switching", array3(py, &l.switching))?;
    d.set_item("nn_estimate", array3(py, &l.nn_estimate))?;
    d.set_item("observer_estimate", array3(py, &l.observer_estimate))?;
    d.set_item("eta_hat", array3(py, &l.eta_hat))?;
    d.set_item("output", array3(py, &l.output))?;
    Ok(d)
}

#[pymethods]
impl PyControlOutput {
    /// Total thrust `U` [N].
    #[getter]
    fn thrust(&self) -> Real {
        self.inner.command.thrust
    }
    /// Torques `(τφ, τθ, τψ)` [N m].
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.command.torque)
    }
    /// Commanded attitude `(φ_d, θ_d, ψ_d)` [rad] (eq. 10).
    #[getter]
    fn attitude_command<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.diagnostics.attitude_command)
    }
    /// Virtual control `(vx, vy, vz)` [m/s²] (eq. 7).
    #[getter]
    fn virtual_control<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.diagnostics.virtual_control)
    }
    /// Per-loop terms: `{"position": {...}, "attitude": {...}}`, each with `error`, `s`, `equivalent`,
    /// `switching`, `nn_estimate`, `observer_estimate`, `eta_hat`, `output` (`(3,)` arrays, in the loop's
    /// axis order; zero for terms a law does not have).
    #[getter]
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("position", loop_dict(py, &self.inner.diagnostics.position)?)?;
        d.set_item("attitude", loop_dict(py, &self.inner.diagnostics.attitude)?)?;
        Ok(d)
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        // `thrust, torque = controller.update(...)` unpacks the command.
        let items: [Bound<'py, PyAny>; 2] = [
            self.thrust().into_pyobject(py)?.into_any(),
            self.torque(py).into_any(),
        ];
        PyList::new(py, items)?
            .into_any()
            .try_iter()
            .map(Bound::into_any)
    }

    fn __repr__(&self) -> String {
        let c = &self.inner.command;
        format!(
            "ControlOutput(thrust={:?}, torque=({:?}, {:?}, {:?}))",
            c.thrust, c.torque.x, c.torque.y, c.torque.z
        )
    }
}

//! `Plant`: either core plant model, stepped from Python.

use crate::convert::{self, array3, vec3};
use crate::errors::IntoPyResult;
use crate::params::PyQuadrotorParams;
use nnftsmc_core::error;
use nnftsmc_core::plant::{AnyPlant, Plant, PlantModel};
use nnftsmc_core::state::{Command, Disturbance, State};
use nnftsmc_core::{Real, Vec3};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A simulated quadrotor with the given true parameters: `model="paper"` (the seed's Euler-angle model,
/// SPEC §1.1) or `"rigid-body"` (6-DOF, quaternion attitude, rotor lag and saturation, SPEC §1.2). Starts at
/// rest at the origin at `t = 0`.
#[pyclass(name = "Plant", module = "nnftsmc._nnftsmc")]
pub(crate) struct PyPlant {
    inner: AnyPlant,
}

fn optional_vec3(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Vec3> {
    obj.map(|v| vec3(v, name))
        .transpose()
        .map(|v| v.unwrap_or_else(Vec3::zeros))
}

/// The plant model called `name`.
pub(crate) fn model(name: &str) -> PyResult<PlantModel> {
    PlantModel::from_name(name).map_err(|_| {
        let known: Vec<&str> = PlantModel::ALL.iter().map(PlantModel::name).collect();
        crate::errors::invalid(
            "plant",
            format_args!("unknown plant {name:?} (known: {})", known.join(", ")),
        )
    })
}

#[pymethods]
impl PyPlant {
    #[new]
    #[pyo3(signature = (params, model = "paper"))]
    fn new(params: PyRef<'_, PyQuadrotorParams>, model: &str) -> PyResult<Self> {
        Ok(Self {
            inner: AnyPlant::new(self::model(model)?, params.inner).py()?,
        })
    }

    /// Puts the plant at the given state (each three numbers, default zero) with `t = 0`.
    #[pyo3(signature = (*, position = None, attitude = None, velocity = None, attitude_rate = None))]
    fn reset(
        &mut self,
        position: Option<&Bound<'_, PyAny>>,
        attitude: Option<&Bound<'_, PyAny>>,
        velocity: Option<&Bound<'_, PyAny>>,
        attitude_rate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let state = State {
            position: optional_vec3(position, "position")?,
            velocity: optional_vec3(velocity, "velocity")?,
            attitude: optional_vec3(attitude, "attitude")?,
            attitude_rate: optional_vec3(attitude_rate, "attitude_rate")?,
        };
        state.validate().py()?;
        self.inner.reset(&state);
        Ok(())
    }

    /// Advances by `dt` [s] with thrust `U` [N] and torques `(τφ, τθ, τψ)` [N m] held over the step, and an
    /// optional disturbance `{"kind": "force" | "acceleration", "linear": (3,), "angular": (3,)}`. Returns
    /// whether the actuators saturated during the step (never for the "paper" plant).
    #[pyo3(signature = (thrust, torque, dt, disturbance = None))]
    fn step(
        &mut self,
        thrust: Real,
        torque: &Bound<'_, PyAny>,
        dt: Real,
        disturbance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        let command = Command {
            thrust: error::finite("thrust", thrust).py()?,
            torque: vec3(torque, "torque")?,
        };
        error::finite3("torque", &command.torque).py()?;
        error::positive("dt", dt).py()?;
        let disturbance = match disturbance {
            Some(d) => convert::disturbance(d)?,
            None => Disturbance::none(),
        };
        disturbance.validate().py()?;
        Ok(self.inner.step(&command, &disturbance, dt).saturated)
    }

    /// Position `(x, y, z)` [m], world frame, z up.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.state().position)
    }
    /// Velocity [m/s], world frame.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.state().velocity)
    }
    /// Attitude `(φ, θ, ψ)` [rad], ZYX Euler angles.
    #[getter]
    fn attitude<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.state().attitude)
    }
    /// Euler-angle rates `(φ̇, θ̇, ψ̇)` [rad/s].
    #[getter]
    fn attitude_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        array3(py, &self.inner.state().attitude_rate)
    }
    /// Simulated time [s].
    #[getter]
    fn t(&self) -> Real {
        self.inner.time()
    }
    /// `"paper"` or `"rigid-body"`.
    #[getter]
    fn model(&self) -> &'static str {
        self.inner.model().name()
    }
    /// The true parameters the plant flies with.
    #[getter]
    fn params(&self) -> PyQuadrotorParams {
        PyQuadrotorParams {
            inner: *self.inner.params(),
        }
    }
    /// The state as a dict of `(3,)` arrays: `position`, `velocity`, `attitude`, `attitude_rate`.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(py, &self.inner.state())
    }

    fn __repr__(&self) -> String {
        format!(
            "Plant(model={:?}, t={:?})",
            self.inner.model().name(),
            self.inner.time()
        )
    }
}

/// A state as a dict of `(3,)` arrays, keyed by [`State::KEYS`].
pub(crate) fn state_dict<'py>(py: Python<'py>, s: &State) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (key, v) in State::KEYS.into_iter().zip(s.vectors()) {
        d.set_item(key, array3(py, v))?;
    }
    Ok(d)
}

/// The names `Plant` and `simulate` accept.
#[pyfunction]
pub(crate) fn plants() -> Vec<&'static str> {
    PlantModel::ALL.iter().map(PlantModel::name).collect()
}

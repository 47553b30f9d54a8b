//! `Sensor`: the core's state-estimate model (`nnftsmc_core::noise`) for loops that run outside `simulate`
//! (the gym environment, the RotorPy adapter, a user's own simulator).

use crate::convert;
use crate::errors::invalid;
use crate::simulate;
use nnftsmc_core::noise::Sensor;
use nnftsmc_core::{error, Real};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A seeded state-estimate model: `Sensor(noise)` with `noise` as `simulate`'s (a preset name or a dict,
/// `seed` included). `measure(state, dt)` returns what a controller would be given for the true `state`
/// (a dict or object with `position`, `velocity`, `attitude`, `attitude_rate`) one sample period `dt` [s]
/// after the previous call, as a dict of four arrays; `reset()` restarts the seed's streams (and redraws the
/// run's biases identically).
#[pyclass(name = "Sensor", module = "nnftsmc")]
pub(crate) struct PySensor {
    inner: Sensor,
}

#[pymethods]
impl PySensor {
    #[new]
    #[pyo3(signature = (noise = None))]
    fn new(noise: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let n = simulate::noise(noise.filter(|v| !v.is_none()))?;
        // validated by `simulate::noise`
        let inner = Sensor::new(n).map_err(|e| invalid(e.parameter(), e))?;
        Ok(Self { inner })
    }

    /// The measured state for the true `state`, `dt` [s] after the previous sample.
    fn measure<'py>(
        &mut self,
        py: Python<'py>,
        state: &Bound<'py, PyAny>,
        dt: Real,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dt = error::non_negative("dt", dt).map_err(|e| invalid("dt", e))?;
        let state = convert::state(state)?;
        let m = self.inner.measure(&state, dt);
        crate::plant::state_dict(py, &m)
    }

    /// Restarts the generators at the start of the seed's streams.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The noise model, as `simulate`'s noise dict (with `seed`).
    #[getter]
    fn noise<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.noise();
        let d = simulate::noise_dict(py, n)?;
        d.set_item("seed", n.seed)?;
        Ok(d)
    }

    /// Whether it adds nothing (the true state comes back bit for bit).
    #[getter]
    fn is_perfect(&self) -> bool {
        self.inner.noise().is_zero()
    }
}

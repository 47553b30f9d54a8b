//! Python binding of `nnftsmc-core`: the private module `nnftsmc._nnftsmc`.
//!
//! A shell: it converts Python values to core types (checking shapes and keys), turns every core
//! [`nnftsmc_core::Error`] into `ParameterError` (a `ValueError`) in `errors`, runs long loops on a worker
//! thread with the GIL released and Ctrl-C honoured (`watch`), and checks what a run will record against a
//! memory limit before allocating it (`memory`). No control logic lives here; the Python package `nnftsmc`
//! builds scenarios, plots and the CLI on it.

mod batch;
mod controller;
mod convert;
mod errors;
mod memory;
mod montecarlo;
mod params;
mod plant;
mod scenario;
mod sensor;
mod simulate;
mod vec_env;
mod watch;

use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// The compiled core of the `nnftsmc` package.
#[pymodule]
fn _nnftsmc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "ParameterError",
        m.py().get_type::<errors::ParameterError>(),
    )?;
    m.add("MAX_SEGMENTS", nnftsmc_core::trajectory::MAX_SEGMENTS)?;
    m.add(
        "TRAJECTORY_COLUMNS",
        PyTuple::new(m.py(), nnftsmc_core::batch::COLUMNS)?,
    )?;
    m.add(
        "STATE_KEYS",
        PyTuple::new(m.py(), nnftsmc_core::State::KEYS)?,
    )?;
    m.add("RECORD", simulate::record_layout(m.py())?)?;
    m.add("SCENARIO_LAYOUT", scenario::scenario_layout(m.py())?)?;
    m.add("SEGMENT_LAYOUT", scenario::segment_layout(m.py())?)?;
    m.add_class::<params::PyQuadrotorParams>()?;
    m.add_class::<plant::PyPlant>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<controller::PyControlOutput>()?;
    m.add_class::<sensor::PySensor>()?;
    m.add_class::<vec_env::PyVecEnv>()?;
    m.add_function(wrap_pyfunction!(simulate::noise_presets, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::noise_model, m)?)?;
    m.add_function(wrap_pyfunction!(plant::plants, m)?)?;
    m.add_function(wrap_pyfunction!(controller::controllers, m)?)?;
    m.add_function(wrap_pyfunction!(controller::default_gains, m)?)?;
    m.add_function(wrap_pyfunction!(controller::flight_gains, m)?)?;
    m.add_function(wrap_pyfunction!(controller::flight_controllers, m)?)?;
    m.add_function(wrap_pyfunction!(controller::run_gains_dict, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo::montecarlo, m)?)?;
    m.add(
        "CONVERGENCE_THRESHOLD",
        nnftsmc_core::montecarlo::CONVERGENCE_THRESHOLD,
    )?;
    m.add_function(wrap_pyfunction!(memory::memory_limit, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::paper_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::reference, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::disturbance, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::check_scenario, m)?)?;
    Ok(())
}

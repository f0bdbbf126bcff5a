//! The native part of the `mobile_manipulators` Python package (built by maturin from
//! `mm-python/`): loading descriptions into models, batched evaluation of the reduced model
//! (Gbar, Q*, C*, D*, B*, C_k, Y_k) and of its product forms, and scenario simulation.
//!
//! The Python layer (`python/mobile_manipulators/__init__.py`) documents the API, converts
//! inputs to contiguous float64 arrays (refusing what is not numeric) and writes scenario
//! dictionaries as TOML; shapes, values, descriptions and scenarios are validated here. Every
//! error is a `ValueError` with the one-line message the `mm` command line prints.
#![warn(missing_docs)]

mod batch;
mod controller;
mod model;
mod simulate;

use pyo3::prelude::*;

/// The module `mobile_manipulators._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::NativeModel>()?;
    m.add_class::<controller::NativeController>()?;
    m.add(
        "ControllerFault",
        m.py().get_type::<controller::ControllerFault>(),
    )?;
    m.add_function(wrap_pyfunction!(model::load, m)?)?;
    m.add_function(wrap_pyfunction!(controller::write_outputs, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_file, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_toml, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// A `ValueError` with the tool's one-line message.
pub(crate) fn value_error(message: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(message.to_string())
}

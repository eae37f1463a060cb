//! The Python bindings of `ris` (the `ris-reservoir` library): exact
//! weighted sampling with replacement from NumPy arrays in one pass,
//! streaming reservoirs that merge and pickle, keyed streams, and RIS
//! estimates over vectorised Python callables. The Python package `ris`
//! (`python/ris/`) re-exports this module and adds the Dask functions.

#![forbid(unsafe_code)]

mod covered;
mod errors;
mod estimate;
mod reservoir;
mod stream;
mod weights;

use pyo3::prelude::*;

/// The compiled core of the `ris` package.
#[pymodule]
fn _ris(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<reservoir::PyReservoir>()?;
    m.add_class::<estimate::PySummary>()?;
    m.add_function(wrap_pyfunction!(reservoir::sample, m)?)?;
    m.add_function(wrap_pyfunction!(reservoir::_reservoir_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::_summary_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(stream::uniforms, m)?)?;
    m.add("RisError", py.get_type::<errors::RisError>())?;
    m.add("ParamError", py.get_type::<errors::ParamError>())?;
    m.add("WeightError", py.get_type::<errors::WeightError>())?;
    m.add("EmptyError", py.get_type::<errors::EmptyError>())?;
    m.add("OverlapError", py.get_type::<errors::OverlapError>())?;
    m.add("MergeError", py.get_type::<errors::MergeError>())?;
    m.add("StateError", py.get_type::<errors::StateError>())?;
    m.add("ShapeError", py.get_type::<errors::ShapeError>())?;
    Ok(())
}

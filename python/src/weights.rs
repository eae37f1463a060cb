//! Reading weights from Python: a 1-D NumPy array of `float64` or
//! `float32` is read in place, anything else converted once.

use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyAnyMethods;

use crate::errors::ShapeError;

/// A 1-D array of weights borrowed from NumPy, read-only, without a copy.
pub enum Weights<'py> {
    F64(PyReadonlyArray1<'py, f64>),
    F32(PyReadonlyArray1<'py, f32>),
}

/// The weights as a slice, of either precision.
pub enum Slice<'a> {
    F64(&'a [f64]),
    F32(&'a [f32]),
}

impl<'py> Weights<'py> {
    /// Reads `obj`: a C-contiguous 1-D `float64` or `float32` array is
    /// borrowed as it is; anything else (another dtype, a strided view, a
    /// list) goes through `numpy.ascontiguousarray(obj, dtype=float64)`,
    /// one copy.
    ///
    /// # Errors
    ///
    /// `ShapeError` when the array is not one-dimensional; NumPy's own
    /// error when `obj` is not convertible to `float64`.
    pub fn read(obj: &Bound<'py, PyAny>) -> PyResult<Weights<'py>> {
        if let Ok(a) = obj.extract::<PyReadonlyArray1<'py, f64>>() {
            if a.is_c_contiguous() {
                return Ok(Weights::F64(a));
            }
        } else if let Ok(a) = obj.extract::<PyReadonlyArray1<'py, f32>>()
            && a.is_c_contiguous()
        {
            return Ok(Weights::F32(a));
        }
        let py = obj.py();
        let numpy = py.import("numpy")?;
        let converted =
            numpy.call_method1("ascontiguousarray", (obj, numpy.getattr("float64")?))?;
        let ndim: usize = converted.getattr("ndim")?.extract()?;
        if ndim != 1 {
            return Err(ShapeError::new_err(format!(
                "weights must be one-dimensional, got {ndim} dimensions"
            )));
        }
        Ok(Weights::F64(converted.extract()?))
    }

    /// The weights in place.
    pub fn slice(&self) -> Slice<'_> {
        match self {
            Weights::F64(a) => Slice::F64(a.as_slice().expect("contiguous")),
            Weights::F32(a) => Slice::F32(a.as_slice().expect("contiguous")),
        }
    }

    /// How many weights.
    pub fn len(&self) -> usize {
        match self {
            Weights::F64(a) => a.len(),
            Weights::F32(a) => a.len(),
        }
    }
}

impl Slice<'_> {
    /// The first invalid weight (NaN, negative or infinite): its index and
    /// value.
    pub fn first_invalid(&self) -> Option<(usize, f64)> {
        fn find<W: Copy + Into<f64>>(ws: &[W]) -> Option<(usize, f64)> {
            ws.iter()
                .map(|&w| w.into())
                .enumerate()
                .find(|&(_, w)| ris::WeightError::check(w).is_err())
        }
        match self {
            Slice::F64(ws) => find(ws),
            Slice::F32(ws) => find(ws),
        }
    }
}

impl Slice<'_> {
    /// The values widened to `f64` (exactly, as the library widens them).
    pub fn to_f64(&self) -> Vec<f64> {
        match self {
            Slice::F64(ws) => ws.to_vec(),
            Slice::F32(ws) => ws.iter().map(|&w| f64::from(w)).collect(),
        }
    }
}

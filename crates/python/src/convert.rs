//! Arguments in, arrays out: every float vector argument is checked here
//! (dtype, shape, length, finiteness) and errors name the argument.

use nalgebra::DMatrix;
use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};

use crate::errors::bad_input;

/// A checked float vector argument: the values copied out of a `float64`
/// numpy array, or converted from any other sequence.
pub(crate) struct Floats(Vec<f64>);

impl Floats {
    /// The values.
    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.0
    }
}

/// Reads argument `name` as `n` finite floats: a 1-D numpy array (any real
/// dtype; `float64` copied straight out of its memory) or a sequence of
/// numbers.
pub(crate) fn floats(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Floats> {
    let values = read(obj, name)?;
    let x = values.as_slice();
    if x.len() != n {
        return Err(bad_input(format!(
            "argument `{name}`: expected {n} values, got {}",
            x.len()
        )));
    }
    finite(name, x)?;
    Ok(values)
}

/// Errors unless every entry of `x` is finite, naming `name` and the index.
pub(crate) fn finite(name: &str, x: &[f64]) -> PyResult<()> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(bad_input(format!(
            "argument `{name}`: non-finite value at index {i}: {}",
            x[i]
        ))),
        None => Ok(()),
    }
}

/// Errors unless the scalar `x` is finite.
pub(crate) fn finite_scalar(name: &str, x: f64) -> PyResult<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(bad_input(format!(
            "argument `{name}`: non-finite value {x}"
        )))
    }
}

fn read(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Floats> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        // A contiguous array is copied straight out (a few values): cheaper
        // than a tracked borrow (`try_readonly`), which costs a lookup in
        // numpy's shared borrow table per argument.
        if let Ok(v) = a.to_vec() {
            return Ok(Floats(v));
        }
        let view = a
            .try_readonly()
            .map_err(|e| bad_input(format!("argument `{name}`: cannot read the array: {e}")))?;
        return Ok(Floats(view.as_array().to_vec()));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>()
        && a.ndim() != 1
    {
        let dims: Vec<String> = a.shape().iter().map(ToString::to_string).collect();
        let comma = if dims.len() == 1 { "," } else { "" };
        return Err(bad_input(format!(
            "argument `{name}`: expected a 1-D array, got shape ({}{comma})",
            dims.join(", ")
        )));
    }
    let type_name = || {
        obj.get_type()
            .name()
            .map_or_else(|_| "?".to_owned(), |n| n.to_string())
    };
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return Err(bad_input(format!(
            "argument `{name}`: expected a sequence of floats, got {}",
            type_name()
        )));
    }
    obj.extract::<Vec<f64>>().map(Floats).map_err(|e| {
        bad_input(format!(
            "argument `{name}`: expected a sequence of floats, got {} ({e})",
            type_name()
        ))
    })
}

/// A vector as a new 1-D `float64` array (the vector's memory, no copy).
pub(crate) fn vector(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// A matrix as a new 2-D `float64` array, row-major (`a[i, j] = m[(i, j)]`).
pub(crate) fn matrix<'py>(py: Python<'py>, m: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A sample-major signal (`k * dof + j`) as a `(samples, dof)` array (the
/// vector's memory, no copy).
pub(crate) fn signal(
    py: Python<'_>,
    v: Vec<f64>,
    dof: usize,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let rows = v.len().checked_div(dof).unwrap_or(0);
    Array2::from_shape_vec((rows, dof), v)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| crate::errors::InternalError::new_err(format!("trace layout: {e}")))
}

//! numpy arrays in and out, and JSON documents as Python objects.

use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayMethods, PyReadonlyArray1,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::ops::Deref;

/// A 1-d input of numbers as a slice: a contiguous `float64` numpy array is read where it is
/// (no copy: the common case of a call in a loop), anything else (a list, a tuple, another
/// dtype, a strided view) is converted once.
pub enum Vector<'py> {
    InPlace(PyReadonlyArray1<'py, f64>),
    Converted(Vec<f64>),
}

impl Deref for Vector<'_> {
    type Target = [f64];

    fn deref(&self) -> &[f64] {
        match self {
            // Contiguity was checked when the array was taken in place.
            Vector::InPlace(a) => a.as_slice().unwrap_or(&[]),
            Vector::Converted(v) => v,
        }
    }
}

/// A 1-d array-like of `len` numbers (a list, a tuple or a numpy array of any real dtype);
/// a wrong length is a `ValueError` naming the argument.
pub fn vector<'py>(name: &str, x: &Bound<'py, PyAny>, len: usize) -> PyResult<Vector<'py>> {
    let in_place = x
        .cast::<PyArray1<f64>>()
        .ok()
        .filter(|a| a.is_contiguous())
        .and_then(|a| a.try_readonly().ok());
    let v = match in_place {
        Some(a) => Vector::InPlace(a),
        None => {
            let arr: PyArrayLike1<'_, f64, AllowTypeChange> = x.extract().map_err(|_| {
                PyValueError::new_err(format!("{name} must be a 1-d array of {len} numbers"))
            })?;
            Vector::Converted(arr.as_array().to_vec())
        }
    };
    if v.len() != len {
        return Err(PyValueError::new_err(format!(
            "{name} has {} entries; the system has {len}",
            v.len()
        )));
    }
    Ok(v)
}

/// The index of the first entry that is not finite.
pub fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// [`vector`], refusing entries that are not finite (`ValueError`).
pub fn finite_vector<'py>(name: &str, x: &Bound<'py, PyAny>, len: usize) -> PyResult<Vector<'py>> {
    let v = vector(name, x, len)?;
    if let Some(i) = first_non_finite(&v) {
        return Err(PyValueError::new_err(format!(
            "{name}[{i}] = {}: every entry must be finite",
            v[i]
        )));
    }
    Ok(v)
}

/// Two NumPy vectors a method returns together (the closed loop's `(v̇, ż)`, the controller's
/// `(γ, u)`).
pub type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A numpy vector of `len` zeros, for a result to be written into (the array Python receives:
/// no second buffer, no copy).
pub fn zeros(py: Python<'_>, len: usize) -> Bound<'_, PyArray1<f64>> {
    PyArray1::zeros(py, len, false)
}

/// A numpy vector (a copy of `v`).
pub fn array1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A numpy matrix of `rows` rows from its row-major entries.
pub fn array2<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    flat: Vec<f64>,
) -> Bound<'py, PyArray2<f64>> {
    let a = Array2::from_shape_vec((rows, cols), flat).expect("rows × cols entries");
    PyArray2::from_owned_array(py, a)
}

/// A JSON document as Python objects (`json.loads`: dicts, lists, floats, strings).
pub fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A serialisable value as Python objects.
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyValueError::new_err(format!("cannot serialise: {e}")))?;
    from_json(py, &text)
}

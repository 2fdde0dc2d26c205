//! Errors: every [`CoreError`] becomes the pure-Python `sdaas_fast.errors.InputError` (a
//! `ValueError`), built as `InputError(message, arg=..., index=...)`. The class is imported from
//! Python on first use and cached; no exception class is defined in Rust.

use numpy::{Element, PyReadonlyArray1};
use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

use crate::error::{CoreError, IntArg};

static INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `sdaas_fast.errors.InputError(str(e), arg=e.arg(), index=e.index())`. When that class cannot
/// be imported or built, the error of the import (or of the call) is raised instead.
pub(crate) fn to_py(py: Python<'_>, e: CoreError) -> PyErr {
    if e == CoreError::Cancelled {
        // only reached when a token was set without a signal (the signal's own exception is
        // raised otherwise)
        return pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled");
    }
    let build = || -> PyResult<PyErr> {
        let cls = INPUT_ERROR.import(py, "sdaas_fast.errors", "InputError")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("arg", e.arg())?;
        kwargs.set_item("index", e.index())?;
        let err = cls.call((e.to_string(),), Some(&kwargs))?;
        Ok(PyErr::from_value(err))
    };
    build().unwrap_or_else(|err| err)
}

/// `.or_raise(py)`: a core result as a Python result.
pub(crate) trait OrRaise<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> OrRaise<T> for Result<T, CoreError> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}

/// The data of a 1-D array the core reads in place (it must be C-contiguous).
pub(crate) fn slice<'a, T: Element>(
    py: Python<'_>,
    arg: &'static str,
    a: &'a PyReadonlyArray1<'_, T>,
) -> PyResult<&'a [T]> {
    a.as_slice()
        .map_err(|_| to_py(py, CoreError::NotContiguous { arg }))
}

/// A Python int argument of any size, for the checked conversions of [`IntArg`] (an int beyond
/// `i128` is `Huge`, with its sign): a huge `threads`, `pads` or `max_labels` is an InputError
/// naming the argument, not a bare OverflowError. Non-integers are a TypeError, as before.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Int(pub(crate) IntArg);

impl From<usize> for Int {
    fn from(v: usize) -> Int {
        Int(IntArg::from(v))
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Int {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        match obj.extract::<i128>() {
            Ok(v) => Ok(Int(IntArg::Int(v))),
            Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => Ok(Int(IntArg::Huge {
                negative: obj.lt(0i32)?,
            })),
            Err(e) => Err(e),
        }
    }
}

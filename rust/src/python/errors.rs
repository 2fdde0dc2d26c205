//! Errors: every [`CoreError`] becomes the pure-Python `sdaas_fast.errors.InputError` (a
//! `ValueError`), built as `InputError(message, arg=..., index=...)`. The class is imported from
//! Python on first use and cached; no exception class is defined in Rust.

use numpy::{Element, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyType};

use crate::error::CoreError;

static INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// `sdaas_fast.errors.InputError(str(e), arg=e.arg(), index=e.index())`. When that class cannot
/// be imported or built, the error of the import (or of the call) is raised instead.
pub(crate) fn to_py(py: Python<'_>, e: CoreError) -> PyErr {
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

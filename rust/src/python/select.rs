//! `EnergyModel.select`: converts the arrays, runs the core selection with the GIL released (on
//! a pool of `threads` when asked), and returns the result as a dict of numpy arrays.

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::{slice, OrRaise};
use super::thread_pool;
use crate::energy::EnergyModel;
use crate::error::check_threads;
use crate::select::{self, Mode, Objective, Options, Services};

type Arrays<'a, 'py> = (
    &'a PyReadonlyArray1<'py, f64>,
    &'a PyReadonlyArray1<'py, f64>,
    &'a PyReadonlyArray1<'py, i64>,
);

pub(super) fn select<'py>(
    py: Python<'py>,
    model: &EnergyModel,
    (length_m, wind_speed, wind_dir): Arrays<'_, 'py>,
    (mode, objective): (&str, &str),
    drone_energy: bool,
    parallel_threshold: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let mode = Mode::parse(mode).or_raise(py)?;
    let objective = Objective::parse(objective).or_raise(py)?;
    let dirs = slice(py, "wind_dir", wind_dir)?;
    let services = Services {
        length_m: slice(py, "length_m", length_m)?,
        wind_mps: slice(py, "wind_speed", wind_speed)?,
        wind_dir: dirs,
    };
    let opts = Options {
        mode,
        objective,
        drone_energy,
        parallel_threshold,
    };
    let pool = match check_threads(threads).or_raise(py)? {
        // Below the threshold the run is sequential and needs no pool.
        Some(k) if services.length_m.len() >= parallel_threshold => Some(thread_pool(py, k)?),
        _ => None,
    };
    let result = py.detach(|| match &pool {
        Some(p) => p.install(|| select::select(model, &services, &opts)),
        None => select::select(model, &services, &opts),
    });
    let sel = result.or_raise(py)?;
    let n = sel.selected.len();
    let out = PyDict::new(py);
    out.set_item("selected", sel.selected.into_pyarray(py))?;
    out.set_item("formation", sel.formation.into_pyarray(py))?;
    out.set_item("energy_j", sel.energy_j.into_pyarray(py))?;
    out.set_item("reason", sel.reason.into_pyarray(py))?;
    out.set_item("worst_fraction", sel.worst_fraction.into_pyarray(py))?;
    out.set_item("min_reserve_j", sel.min_reserve_j.into_pyarray(py))?;
    if let Some(de) = sel.drone_energy_j {
        out.set_item(
            "drone_energy_j",
            de.into_pyarray(py).reshape([n, model.n_drones()])?,
        )?;
    }
    if let Some(fc) = sel.fixed {
        out.set_item("fixed_formation", fc.formation)?;
        out.set_item("fixed_wind_speed", fc.wind_mps)?;
        out.set_item("fixed_wind_dir", fc.wind_dir)?;
        out.set_item("fixed_length_m", fc.length_m)?;
    }
    Ok(out)
}

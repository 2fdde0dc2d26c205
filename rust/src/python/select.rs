//! `EnergyModel.select`: converts the arrays, runs the core selection with the GIL released (on
//! a pool of `threads` when asked), and returns the result as a dict of numpy arrays.

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::{slice, Int, OrRaise};
use super::{run_cancellable, thread_pool};
use crate::assign::Assignment;
use crate::energy::EnergyModel;
use crate::error::{threads_arg, Cancel};
use crate::select::assigned::select_assigned;
use crate::select::{Mode, Objective, Options, Services};

/// From this many values computed (services, or services x drones with `drone_energy`), a
/// selection runs cancellable (Ctrl-C stops it); below, it runs in place (no thread hop).
const CANCELLABLE_FROM: usize = 1 << 18;

type Arrays<'a, 'py> = (
    &'a PyReadonlyArray1<'py, f64>,
    &'a PyReadonlyArray1<'py, f64>,
    &'a PyReadonlyArray1<'py, i64>,
);

pub(super) fn select<'py>(
    py: Python<'py>,
    model: &EnergyModel,
    (length_m, wind_speed, wind_dir): Arrays<'_, 'py>,
    (mode, objective, assignment): (&str, &str, &str),
    drone_energy: bool,
    parallel_threshold: Int,
    threads: Option<Int>,
) -> PyResult<Bound<'py, PyDict>> {
    let parallel_threshold = parallel_threshold
        .0
        .to_count("parallel_threshold", 0, usize::MAX, false)
        .or_raise(py)?;
    let threads = threads_arg(threads.map(|t| t.0)).or_raise(py)?;
    let mode = Mode::parse(mode).or_raise(py)?;
    let objective = Objective::parse(objective).or_raise(py)?;
    let assignment = Assignment::parse(assignment).or_raise(py)?;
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
    let n = services.length_m.len();
    let pool = match threads {
        // Below the threshold the run is sequential and needs no pool.
        Some(k) if n >= parallel_threshold => Some(thread_pool(py, k)?),
        _ => None,
    };
    let values = if drone_energy || assignment == Assignment::Best {
        n.saturating_mul(model.n_drones())
    } else {
        n
    };
    let result = if values >= CANCELLABLE_FROM {
        run_cancellable(py, pool.as_deref(), |cancel| {
            select_assigned(model, &services, &opts, assignment, cancel)
        })?
    } else {
        let run = || select_assigned(model, &services, &opts, assignment, &Cancel::new());
        py.detach(|| match &pool {
            Some(p) => p.install(run),
            None => run(),
        })
    };
    let assigned = result.or_raise(py)?;
    let sel = assigned.selection;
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
    if let Some(a) = assigned.assignment {
        out.set_item(
            "assignment",
            a.into_pyarray(py).reshape([n, model.n_drones()])?,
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

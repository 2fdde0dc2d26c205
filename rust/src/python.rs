//! Thin pyo3 bindings: `sdaas_fast._core`. All checks and numbers live in the pure modules; this
//! file converts arrays, releases the GIL around the parallel loops, and maps errors.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::DVector;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::energy::{EnergyModel, Swarm};
use crate::error::CoreError;
use crate::formation::FormationTable;
use crate::select::{self, Mode, Objective, Options, Services};
use crate::wind::{self, Scaling};

pyo3::create_exception!(
    _core,
    InputError,
    PyValueError,
    "Bad input to sdaas_fast: the message names the argument and the first offending index."
);

pub(crate) fn to_py(e: CoreError) -> PyErr {
    InputError::new_err(e.to_string())
}

pub(crate) fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| InputError::new_err(format!("{name}: array must be C-contiguous")))
}

/// A rayon pool of `k` threads, built once per `k` and kept for the life of the process.
pub(crate) fn thread_pool(k: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let mut pools = POOLS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(p) = pools.get(&k) {
        return Ok(Arc::clone(p));
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(k)
        .build()
        .map_err(|e| PyValueError::new_err(format!("threads: cannot start {k} threads: {e}")))?;
    let p = Arc::new(p);
    pools.insert(k, Arc::clone(&p));
    Ok(p)
}

/// Checks and builds the formation table, the swarm and the energy model from the arrays and
/// numbers the Python layer passes (shared by `EnergyModel` and `Composer`).
#[allow(clippy::type_complexity)]
pub(crate) fn build_model(
    drag: &PyReadonlyArray1<'_, f64>,
    upwash: &PyReadonlyArray1<'_, f64>,
    (n_formations, n_directions, n_drones): (usize, usize, usize),
    (ref_wind_mps, ref_drone_speed_mps): (f64, f64),
    (speed_mps, battery_mah, voltage_v, drone_mass_kg, base_power_w): (f64, f64, f64, f64, f64),
    (payload_kg, battery_level, reserve): (
        &PyReadonlyArray1<'_, f64>,
        &PyReadonlyArray1<'_, f64>,
        &PyReadonlyArray1<'_, f64>,
    ),
    scaling: &str,
) -> PyResult<(EnergyModel, Swarm)> {
    let scaling = Scaling::parse(scaling).ok_or_else(|| {
        InputError::new_err(format!(
            "wind_scaling: expected 'paper' or 'quadratic', got {scaling:?}"
        ))
    })?;
    let table = FormationTable::from_flat(
        n_formations,
        n_directions,
        n_drones,
        slice("table.drag", drag)?,
        slice("table.upwash", upwash)?,
        ref_wind_mps,
        ref_drone_speed_mps,
    )
    .map_err(to_py)?;
    let swarm = Swarm {
        speed_mps,
        battery_mah,
        voltage_v,
        drone_mass_kg,
        base_power_w,
        payload_kg: DVector::from_column_slice(slice("swarm.payload_kg", payload_kg)?),
        battery_level: DVector::from_column_slice(slice("swarm.battery_level", battery_level)?),
        reserve: DVector::from_column_slice(slice("swarm.reserve", reserve)?),
    };
    let model = EnergyModel::new(&table, &swarm, scaling).map_err(to_py)?;
    Ok((model, swarm))
}

/// The energy model for one formation table, swarm and wind scaling, checked once.
#[pyclass(frozen, name = "EnergyModel", module = "sdaas_fast._core")]
pub struct PyEnergyModel {
    inner: EnergyModel,
}

#[pymethods]
impl PyEnergyModel {
    #[new]
    #[pyo3(signature = (drag, upwash, n_formations, n_directions, n_drones, ref_wind_mps, ref_drone_speed_mps,
                        speed_mps, battery_mah, voltage_v, drone_mass_kg, base_power_w,
                        payload_kg, battery_level, reserve, scaling))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        drag: PyReadonlyArray1<'_, f64>,
        upwash: PyReadonlyArray1<'_, f64>,
        n_formations: usize,
        n_directions: usize,
        n_drones: usize,
        ref_wind_mps: f64,
        ref_drone_speed_mps: f64,
        speed_mps: f64,
        battery_mah: f64,
        voltage_v: f64,
        drone_mass_kg: f64,
        base_power_w: f64,
        payload_kg: PyReadonlyArray1<'_, f64>,
        battery_level: PyReadonlyArray1<'_, f64>,
        reserve: PyReadonlyArray1<'_, f64>,
        scaling: &str,
    ) -> PyResult<Self> {
        let (inner, _) = build_model(
            &drag,
            &upwash,
            (n_formations, n_directions, n_drones),
            (ref_wind_mps, ref_drone_speed_mps),
            (
                speed_mps,
                battery_mah,
                voltage_v,
                drone_mass_kg,
                base_power_w,
            ),
            (&payload_kg, &battery_level, &reserve),
            scaling,
        )?;
        Ok(PyEnergyModel { inner })
    }

    /// Battery capacity of one drone (J).
    #[getter]
    fn capacity_j(&self) -> f64 {
        self.inner.capacity_j
    }

    /// Energy each drone may spend before its reserve (J).
    #[getter]
    fn available_j<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.available_j.clone().into_pyarray(py)
    }

    /// Base flight power per drone, with its payload (W).
    #[getter]
    fn base_power_w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.base_w.clone().into_pyarray(py)
    }

    /// The wind factor s(w) for a wind speed (m/s).
    fn wind_factor(&self, wind_mps: f64) -> f64 {
        self.inner.wind_factor(wind_mps)
    }

    /// Runs Fixed or Adaptive selection; returns a dict of numpy arrays.
    #[pyo3(signature = (length_m, wind_speed, wind_dir, mode, objective, drone_energy=false,
                        parallel_threshold=select::DEFAULT_PARALLEL_THRESHOLD, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn select<'py>(
        &self,
        py: Python<'py>,
        length_m: PyReadonlyArray1<'py, f64>,
        wind_speed: PyReadonlyArray1<'py, f64>,
        wind_dir: PyReadonlyArray1<'py, i64>,
        mode: &str,
        objective: &str,
        drone_energy: bool,
        parallel_threshold: usize,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mode = match mode {
            "fixed" => Mode::Fixed,
            "adaptive" => Mode::Adaptive,
            other => {
                return Err(InputError::new_err(format!(
                    "mode: expected 'fixed' or 'adaptive', got {other:?}"
                )))
            }
        };
        let objective = match objective {
            "energy" => Objective::Energy,
            "reserve" => Objective::Reserve,
            other => {
                return Err(InputError::new_err(format!(
                    "objective: expected 'energy' or 'reserve', got {other:?}"
                )))
            }
        };
        let dirs = wind_dir
            .as_slice()
            .map_err(|_| InputError::new_err("wind_dir: array must be C-contiguous"))?;
        let services = Services {
            length_m: slice("length_m", &length_m)?,
            wind_mps: slice("wind_speed", &wind_speed)?,
            wind_dir: dirs,
        };
        let opts = Options {
            mode,
            objective,
            drone_energy,
            parallel_threshold,
        };
        let pool = match threads {
            Some(0) => return Err(InputError::new_err("threads: must be >= 1 or None")),
            // Below the threshold the run is sequential and needs no pool.
            Some(k) if services.length_m.len() >= parallel_threshold => Some(thread_pool(k)?),
            _ => None,
        };
        let model = &self.inner;
        let result = py.detach(|| match &pool {
            Some(p) => p.install(|| select::select(model, &services, &opts)),
            None => select::select(model, &services, &opts),
        });
        let sel = result.map_err(to_py)?;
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
                de.into_pyarray(py).reshape([n, model.n_drones])?,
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
}

/// Beaufort number (0..=6) of a wind speed (m/s); >= 10.8 m/s is 6.
#[pyfunction]
fn beaufort(wind_mps: f64) -> i32 {
    wind::beaufort(wind_mps)
}

#[pymodule]
mod _core {
    use super::*;

    #[pymodule_export]
    use super::beaufort;
    #[pymodule_export]
    use super::PyEnergyModel;
    #[pymodule_export]
    use crate::python_compose::charge_schedule;
    #[pymodule_export]
    use crate::python_compose::PyComposer;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("InputError", m.py().get_type::<InputError>())?;
        m.add("UNSAFE_WIND_MPS", wind::UNSAFE_WIND_MPS)?;
        m.add("BEAUFORT_LOWER_MPS", wind::BEAUFORT_LOWER_MPS.to_vec())?;
        m.add(
            "DEFAULT_PARALLEL_THRESHOLD",
            select::DEFAULT_PARALLEL_THRESHOLD,
        )?;
        Ok(())
    }
}

//! `FormationTable`, `Swarm` and `EnergyModel`: frozen handles of the checked core values. ONE
//! `EnergyModel` serves selection (`EnergyModel.select`) and routing (`Composer(model, ...)`).

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::{slice, Int, OrRaise};
use crate::energy::{EnergyModel, Swarm};
use crate::formation::FormationTable;
use crate::select;
use crate::wind::Scaling;

/// A formation table: drag (N) per formation, wind direction and drone at a reference wind
/// speed, and upwash/downwash power (W) per formation and drone; checked in Rust.
#[pyclass(frozen, name = "FormationTable", module = "sdaas_fast._core")]
pub struct PyFormationTable {
    pub(crate) inner: FormationTable,
}

#[pymethods]
impl PyFormationTable {
    #[new]
    #[pyo3(signature = (drag, upwash, n_formations, n_directions, n_drones, ref_wind_mps, ref_drone_speed_mps))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        drag: PyReadonlyArray1<'_, f64>,
        upwash: PyReadonlyArray1<'_, f64>,
        n_formations: Int,
        n_directions: Int,
        n_drones: Int,
        ref_wind_mps: f64,
        ref_drone_speed_mps: f64,
    ) -> PyResult<Self> {
        let count = |a: Int, arg| a.0.to_count(arg, 0, usize::MAX, false).or_raise(py);
        let n_formations = count(n_formations, "n_formations")?;
        let n_directions = count(n_directions, "n_directions")?;
        let n_drones = count(n_drones, "n_drones")?;
        let inner = FormationTable::from_flat(
            n_formations,
            n_directions,
            n_drones,
            slice(py, "table.drag", &drag)?,
            slice(py, "table.upwash", &upwash)?,
            ref_wind_mps,
            ref_drone_speed_mps,
        )
        .or_raise(py)?;
        Ok(PyFormationTable { inner })
    }

    /// The paper's Tables 3/4 (Alkouz & Bouguettaya 2020), from the Rust constants.
    #[staticmethod]
    fn paper() -> Self {
        PyFormationTable {
            inner: FormationTable::paper(),
        }
    }

    #[getter]
    fn n_formations(&self) -> usize {
        self.inner.n_formations()
    }
    #[getter]
    fn n_directions(&self) -> usize {
        self.inner.n_directions()
    }
    #[getter]
    fn n_drones(&self) -> usize {
        self.inner.n_drones()
    }
    /// Drag (N), flat `[formation][direction][drone]`.
    #[getter]
    fn drag<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.drag_flat().into_pyarray(py)
    }
    /// Upwash/downwash power (W), flat `[formation][drone]`.
    #[getter]
    fn upwash<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.upwash_flat().into_pyarray(py)
    }
    #[getter]
    fn ref_wind_mps(&self) -> f64 {
        self.inner.ref_wind_mps
    }
    #[getter]
    fn ref_drone_speed_mps(&self) -> f64 {
        self.inner.ref_drone_speed_mps
    }
}

/// The swarm: one drone type, per-drone payload, battery level and reserve; checked in Rust.
#[pyclass(frozen, name = "Swarm", module = "sdaas_fast._core")]
pub struct PySwarm {
    pub(crate) inner: Swarm,
}

#[pymethods]
impl PySwarm {
    #[new]
    #[pyo3(signature = (speed_mps, battery_mah, voltage_v, drone_mass_kg, base_power_w, payload_kg, battery_level, reserve))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        speed_mps: f64,
        battery_mah: f64,
        voltage_v: f64,
        drone_mass_kg: f64,
        base_power_w: f64,
        payload_kg: PyReadonlyArray1<'_, f64>,
        battery_level: PyReadonlyArray1<'_, f64>,
        reserve: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Self> {
        let inner = Swarm::new(
            speed_mps,
            battery_mah,
            voltage_v,
            drone_mass_kg,
            base_power_w,
            slice(py, "swarm.payload_kg", &payload_kg)?,
            slice(py, "swarm.battery_level", &battery_level)?,
            slice(py, "swarm.reserve", &reserve)?,
        )
        .or_raise(py)?;
        Ok(PySwarm { inner })
    }

    /// The paper's swarm of `n_drones` DJI Phantom 3 drones (full, no payload, no reserve).
    #[staticmethod]
    #[pyo3(signature = (n_drones=Int::from(5)), text_signature = "(n_drones=5)")]
    fn phantom3(py: Python<'_>, n_drones: Int) -> PyResult<Self> {
        let n_drones = n_drones
            .0
            .to_count("n_drones", 1, crate::formation::MAX_DRONES, false)
            .or_raise(py)?;
        let s = Swarm::phantom3(n_drones);
        let inner = Swarm::new(
            s.speed_mps,
            s.battery_mah,
            s.voltage_v,
            s.drone_mass_kg,
            s.base_power_w,
            s.payload_kg.as_slice(),
            s.battery_level.as_slice(),
            s.reserve.as_slice(),
        )
        .or_raise(py)?;
        Ok(PySwarm { inner })
    }

    #[getter]
    fn n_drones(&self) -> usize {
        self.inner.n_drones()
    }
    #[getter]
    fn speed_mps(&self) -> f64 {
        self.inner.speed_mps
    }
    #[getter]
    fn battery_mah(&self) -> f64 {
        self.inner.battery_mah
    }
    #[getter]
    fn voltage_v(&self) -> f64 {
        self.inner.voltage_v
    }
    #[getter]
    fn drone_mass_kg(&self) -> f64 {
        self.inner.drone_mass_kg
    }
    #[getter]
    fn base_power_w(&self) -> f64 {
        self.inner.base_power_w
    }
    #[getter]
    fn payload_kg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.payload_kg.as_slice().to_vec().into_pyarray(py)
    }
    #[getter]
    fn battery_level<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner
            .battery_level
            .as_slice()
            .to_vec()
            .into_pyarray(py)
    }
    #[getter]
    fn reserve<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.reserve.as_slice().to_vec().into_pyarray(py)
    }
}

/// The energy model for one formation table, swarm and wind scaling, checked once; used by
/// `select` and by `Composer`.
#[pyclass(frozen, name = "EnergyModel", module = "sdaas_fast._core")]
pub struct PyEnergyModel {
    pub(crate) inner: Arc<EnergyModel>,
}

#[pymethods]
impl PyEnergyModel {
    #[new]
    #[pyo3(signature = (table, swarm, scaling))]
    fn new(
        py: Python<'_>,
        table: &Bound<'_, PyFormationTable>,
        swarm: &Bound<'_, PySwarm>,
        scaling: &str,
    ) -> PyResult<Self> {
        let scaling = Scaling::parse(scaling).or_raise(py)?;
        let inner =
            EnergyModel::new(&table.get().inner, &swarm.get().inner, scaling).or_raise(py)?;
        Ok(PyEnergyModel {
            inner: Arc::new(inner),
        })
    }

    /// Battery capacity of one drone (J).
    #[getter]
    fn capacity_j(&self) -> f64 {
        self.inner.capacity_j()
    }

    /// Energy each drone may spend before its reserve (J).
    #[getter]
    fn available_j<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.available_j().to_vec().into_pyarray(py)
    }

    /// Base flight power per drone, with its payload (W).
    #[getter]
    fn base_power_w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.base_power_w().to_vec().into_pyarray(py)
    }

    #[getter]
    fn n_drones(&self) -> usize {
        self.inner.n_drones()
    }
    #[getter]
    fn n_formations(&self) -> usize {
        self.inner.n_formations()
    }
    #[getter]
    fn n_directions(&self) -> usize {
        self.inner.n_directions()
    }

    /// The wind factor s(w) for a wind speed (m/s); NaN, infinite or negative speeds raise
    /// InputError.
    fn wind_factor(&self, py: Python<'_>, wind_mps: f64) -> PyResult<f64> {
        let w = crate::wind::check_wind("wind_mps", wind_mps).or_raise(py)?;
        Ok(self.inner.wind_factor(w))
    }

    /// Runs Fixed or Adaptive selection, drones on positions by `assignment` ("fixed": drone i
    /// flies position i; "best": the bottleneck assignment); returns a dict of numpy arrays.
    #[pyo3(signature = (length_m, wind_speed, wind_dir, mode, objective, drone_energy=false,
                        parallel_threshold=Int::from(select::DEFAULT_PARALLEL_THRESHOLD), threads=None,
                        assignment="fixed"))]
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
        parallel_threshold: Int,
        threads: Option<Int>,
        assignment: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        super::select::select(
            py,
            &self.inner,
            (&length_m, &wind_speed, &wind_dir),
            (mode, objective, assignment),
            drone_energy,
            parallel_threshold,
            threads,
        )
    }

    /// Runs the selection into the numpy arrays of `out` (a dict of output name -> writable,
    /// C-contiguous array of the output's dtype, one entry per service; `drone_energy_j` and
    /// `assignment` services x drones): only those outputs are computed and written. Returns
    /// the `fixed_*` items (Fixed only).
    #[pyo3(signature = (length_m, wind_speed, wind_dir, mode, objective, out,
                        parallel_threshold=Int::from(select::DEFAULT_PARALLEL_THRESHOLD), threads=None,
                        assignment="fixed"))]
    #[allow(clippy::too_many_arguments)]
    fn select_into<'py>(
        &self,
        py: Python<'py>,
        length_m: PyReadonlyArray1<'py, f64>,
        wind_speed: PyReadonlyArray1<'py, f64>,
        wind_dir: PyReadonlyArray1<'py, i64>,
        mode: &str,
        objective: &str,
        out: &Bound<'py, PyDict>,
        parallel_threshold: Int,
        threads: Option<Int>,
        assignment: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        super::select::select_into(
            py,
            &self.inner,
            (&length_m, &wind_speed, &wind_dir),
            (mode, objective, assignment),
            out,
            parallel_threshold,
            threads,
        )
    }

    /// Per-scenario counts by reason and formation, selected energy totals and Fixed's choice
    /// over `[S, n]` winds, with no per-service arrays; a dict of numpy arrays.
    #[pyo3(signature = (length_m, wind_speed, wind_dir, mode, objective,
                        parallel_threshold=Int::from(select::DEFAULT_PARALLEL_THRESHOLD), threads=None,
                        extremes=false))]
    #[allow(clippy::too_many_arguments)]
    fn select_aggregate<'py>(
        &self,
        py: Python<'py>,
        length_m: PyReadonlyArray1<'py, f64>,
        wind_speed: PyReadonlyArray2<'py, f64>,
        wind_dir: PyReadonlyArray2<'py, i64>,
        mode: &str,
        objective: &str,
        parallel_threshold: Int,
        threads: Option<Int>,
        extremes: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        super::select::select_aggregate(
            py,
            &self.inner,
            &length_m,
            &wind_speed,
            &wind_dir,
            (mode, objective, extremes),
            parallel_threshold,
            threads,
        )
    }
}

//! Thin pyo3 bindings of `compose`: `sdaas_fast._core.Composer` and `charge_makespan`. All
//! checks and numbers live in `compose/`; this file converts arrays, releases the GIL around the
//! searches and maps errors to `InputError` (a `ValueError`).

use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::compose::{
    self, Composer, FormationRule, Method, Network, Route, RouteObjective, Stations,
};
use crate::python::{build_model, slice as f64s, thread_pool, to_py, InputError};
use crate::select::{Mode, Objective};

fn input_error(msg: String) -> PyErr {
    InputError::new_err(msg)
}

fn i64s<'a>(name: &str, a: &'a PyReadonlyArray1<'_, i64>) -> PyResult<&'a [i64]> {
    a.as_slice()
        .map_err(|_| input_error(format!("{name}: array must be C-contiguous")))
}

fn objective(s: &str) -> PyResult<RouteObjective> {
    RouteObjective::parse(s)
        .ok_or_else(|| input_error(format!("objective: expected 'time' or 'energy', got {s:?}")))
}

fn method(s: &str) -> PyResult<Method> {
    Method::parse(s).ok_or_else(|| {
        input_error(format!(
            "method: expected 'exact', 'dijkstra_check' or 'dijkstra_node_time', got {s:?}"
        ))
    })
}

fn route_dict<'py>(py: Python<'py>, r: Route, n_drones: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", r.status as u8)?;
    d.set_item("optimal", r.optimal)?;
    let hops = r.services.len();
    d.set_item(
        "nodes",
        r.nodes
            .into_iter()
            .map(|x| x as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "services",
        r.services
            .into_iter()
            .map(|x| x as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("formation", r.formation.into_pyarray(py))?;
    d.set_item("energy_j", r.energy_j.into_pyarray(py))?;
    d.set_item("travel_s", r.travel_s.into_pyarray(py))?;
    d.set_item(
        "battery_j",
        r.battery_j.into_pyarray(py).reshape([hops, n_drones])?,
    )?;
    d.set_item("start_battery_j", r.start_battery_j.into_pyarray(py))?;
    let stops = PyList::empty(py);
    for s in r.stops {
        let sd = PyDict::new(py);
        sd.set_item("position", s.position)?;
        sd.set_item("charge_s", s.charge_s)?;
        sd.set_item("wait_s", s.wait_s)?;
        sd.set_item("pad", s.pad.into_pyarray(py))?;
        sd.set_item("start_s", s.start_s.into_pyarray(py))?;
        sd.set_item("job_s", s.job_s.into_pyarray(py))?;
        sd.set_item("exact", s.exact)?;
        stops.append(sd)?;
    }
    d.set_item("stops", stops)?;
    d.set_item("total_time_s", r.total_time_s)?;
    d.set_item("total_energy_j", r.total_energy_j)?;
    d.set_item("travel_time_s", r.travel_time_s)?;
    d.set_item("node_time_s", r.node_time_s)?;
    d.set_item("labels", r.labels)?;
    Ok(d)
}

/// A skyway, its wind, charging stations, a swarm and a formation rule, prepared once for many
/// route queries.
#[pyclass(frozen, name = "Composer", module = "sdaas_fast._core")]
pub struct PyComposer {
    inner: Composer,
}

#[pymethods]
impl PyComposer {
    #[new]
    #[pyo3(signature = (drag, upwash, n_formations, n_directions, n_drones, ref_wind_mps, ref_drone_speed_mps,
                        speed_mps, battery_mah, voltage_v, drone_mass_kg, base_power_w,
                        payload_kg, battery_level, reserve, scaling,
                        n_nodes, u, v, length_m, wind_speed, wind_dir, pads, charge_power_w,
                        mode, formation_objective, fixed_formation=None, max_labels=compose::DEFAULT_MAX_LABELS,
                        station_graph_max_entries=compose::DEFAULT_STATION_GRAPH_MAX_ENTRIES))]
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
        n_nodes: usize,
        u: PyReadonlyArray1<'_, i64>,
        v: PyReadonlyArray1<'_, i64>,
        length_m: PyReadonlyArray1<'_, f64>,
        wind_speed: PyReadonlyArray1<'_, f64>,
        wind_dir: PyReadonlyArray1<'_, i64>,
        pads: PyReadonlyArray1<'_, i64>,
        charge_power_w: PyReadonlyArray1<'_, f64>,
        mode: &str,
        formation_objective: &str,
        fixed_formation: Option<usize>,
        max_labels: usize,
        station_graph_max_entries: usize,
    ) -> PyResult<Self> {
        let mode = match mode {
            "fixed" => Mode::Fixed,
            "adaptive" => Mode::Adaptive,
            other => {
                return Err(input_error(format!(
                    "mode: expected 'fixed' or 'adaptive', got {other:?}"
                )))
            }
        };
        let fobj = match formation_objective {
            "energy" => Objective::Energy,
            "reserve" => Objective::Reserve,
            other => {
                return Err(input_error(format!(
                    "formation_objective: expected 'energy' or 'reserve', got {other:?}"
                )))
            }
        };
        let (model, swarm) = build_model(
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
        let net = Network {
            n_nodes,
            u: i64s("u", &u)?,
            v: i64s("v", &v)?,
            length_m: f64s("length_m", &length_m)?,
            wind_mps: f64s("wind_speed", &wind_speed)?,
            wind_dir: i64s("wind_dir", &wind_dir)?,
        };
        let st = Stations {
            pads: i64s("stations.pads", &pads)?,
            power_w: f64s("stations.charge_power_w", &charge_power_w)?,
        };
        let rule = FormationRule {
            mode,
            objective: fobj,
            fixed_formation,
        };
        let mut inner = Composer::new(&model, &swarm, &net, &st, rule).map_err(to_py)?;
        if max_labels == 0 {
            return Err(input_error("max_labels: must be >= 1".into()));
        }
        inner.max_labels = max_labels;
        inner.station_graph_max_entries = station_graph_max_entries;
        Ok(PyComposer { inner })
    }

    #[getter]
    fn n_nodes(&self) -> usize {
        self.inner.n_nodes
    }

    #[getter]
    fn n_drones(&self) -> usize {
        self.inner.n_drones
    }

    /// The formation Fixed chose for the whole trip (-1: Adaptive, or no service with safe wind).
    #[getter]
    fn fixed_formation(&self) -> i64 {
        self.inner.fixed_formation
    }

    /// Per-service arrays: formation, energy_j, travel_s, safe, flyable, drone_energy_j.
    fn services<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner;
        let d = PyDict::new(py);
        d.set_item("formation", c.formation.clone().into_pyarray(py))?;
        d.set_item("energy_j", c.energy_j.clone().into_pyarray(py))?;
        d.set_item("travel_s", c.time_s.clone().into_pyarray(py))?;
        d.set_item("safe", c.safe.clone().into_pyarray(py))?;
        d.set_item("flyable", c.flyable.clone().into_pyarray(py))?;
        d.set_item(
            "drone_energy_j",
            c.drone_j
                .clone()
                .into_pyarray(py)
                .reshape([c.n_services, c.n_drones])?,
        )?;
        Ok(d)
    }

    /// Builds (on first use; later calls are free) the station graph of lower-bound legs that
    /// the exact search's bounds use, and returns its number of station-to-station legs.
    fn station_graph_legs(&self, py: Python<'_>) -> usize {
        let c = &self.inner;
        py.detach(|| c.station_graph_legs())
    }

    /// One route (node indices); returns a dict (see `sdaas_fast.compose.Route`).
    #[pyo3(signature = (source, target, objective="time", method="exact"))]
    fn route<'py>(
        &self,
        py: Python<'py>,
        source: usize,
        target: usize,
        objective: &str,
        method: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (o, m) = (self::objective(objective)?, self::method(method)?);
        let c = &self.inner;
        let r = py.detach(|| c.route(source, target, o, m)).map_err(to_py)?;
        route_dict(py, r, c.n_drones)
    }

    /// Many routes in parallel (rayon, GIL released). Returns a dict of per-request arrays
    /// (status, total_time_s, total_energy_j, travel_time_s, node_time_s, n_stops, n_hops,
    /// labels) and, when `full`, `routes`: a list of route dicts.
    #[pyo3(signature = (sources, targets, objective="time", method="exact", full=true, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn route_many<'py>(
        &self,
        py: Python<'py>,
        sources: PyReadonlyArray1<'py, i64>,
        targets: PyReadonlyArray1<'py, i64>,
        objective: &str,
        method: &str,
        full: bool,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (o, m) = (self::objective(objective)?, self::method(method)?);
        let s = i64s("sources", &sources)?;
        let t = i64s("targets", &targets)?;
        if s.len() != t.len() {
            return Err(input_error(format!(
                "targets has length {} but sources has length {}; they must match",
                t.len(),
                s.len()
            )));
        }
        let mut pairs = Vec::with_capacity(s.len());
        for (k, (&a, &b)) in s.iter().zip(t).enumerate() {
            if a < 0 || b < 0 {
                return Err(input_error(format!(
                    "pairs[{k}]: ({a}, {b}): node indices must be in 0..{}",
                    self.inner.n_nodes
                )));
            }
            pairs.push((a as usize, b as usize));
        }
        let pool = match threads {
            Some(0) => return Err(input_error("threads: must be >= 1 or None".into())),
            Some(k) => Some(thread_pool(k)?),
            None => None,
        };
        let c = &self.inner;
        let res = py
            .detach(|| match &pool {
                Some(p) => p.install(|| c.route_many(&pairs, o, m)),
                None => c.route_many(&pairs, o, m),
            })
            .map_err(to_py)?;
        let out = PyDict::new(py);
        out.set_item(
            "status",
            res.iter()
                .map(|r| r.status as u8)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "total_time_s",
            res.iter()
                .map(|r| r.total_time_s)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "total_energy_j",
            res.iter()
                .map(|r| r.total_energy_j)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "travel_time_s",
            res.iter()
                .map(|r| r.travel_time_s)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "node_time_s",
            res.iter()
                .map(|r| r.node_time_s)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "n_stops",
            res.iter()
                .map(|r| r.stops.len() as i64)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "n_hops",
            res.iter()
                .map(|r| r.services.len() as i64)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "labels",
            res.iter()
                .map(|r| r.labels as i64)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        out.set_item(
            "optimal",
            res.iter()
                .map(|r| r.optimal)
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
        if full {
            let routes = PyList::empty(py);
            for r in res {
                routes.append(route_dict(py, r, c.n_drones)?)?;
            }
            out.set_item("routes", routes)?;
        }
        Ok(out)
    }
}

/// Node time (s) of charge jobs (s) on `pads` identical pads: the optimal makespan (exact up to
/// 8 non-empty jobs, LPT beyond). Returns (makespan, pad per job or -1, start per job, exact).
#[pyfunction]
pub fn charge_schedule<'py>(
    py: Python<'py>,
    jobs: PyReadonlyArray1<'py, f64>,
    pads: usize,
) -> PyResult<(
    f64,
    Bound<'py, numpy::PyArray1<i32>>,
    Bound<'py, numpy::PyArray1<f64>>,
    bool,
)> {
    let j = f64s("jobs", &jobs)?;
    if let Some(i) = j.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(input_error(format!(
            "jobs[{i}] = {}: charge times must be finite and >= 0 (s)",
            j[i]
        )));
    }
    if pads == 0 {
        return Err(input_error("pads: must be >= 1".into()));
    }
    let (span, pad, start, exact) = compose::schedule(j, pads);
    Ok((span, pad.into_pyarray(py), start.into_pyarray(py), exact))
}

//! `ComposeOptions`, `Composer` and `charge_schedule`. All checks live in `compose/` (options at
//! construction, network and stations in `Composer::new`, queries in `route`/`pairs`); this file
//! converts arrays, releases the GIL around construction and searches, and builds the dicts.

use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};

use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::errors::{slice, Int, OrRaise};
use super::model::PyEnergyModel;
use super::{run_cancellable, run_watched, thread_pool};
use crate::compose::{
    self, Composer, Limits, Method, Network, Options, Route, RouteObjective, Stations,
};
use crate::error::threads_arg;

/// `rotating`: the planner reassigns positions (`assignment="best"`): the route then carries
/// its assignment (hops x drones, possibly 0 hops), else `assignment` is None.
fn route_dict<'py>(
    py: Python<'py>,
    r: Route,
    n_drones: usize,
    rotating: bool,
) -> PyResult<Bound<'py, PyDict>> {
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
    if !rotating {
        d.set_item("assignment", py.None())?;
    } else {
        let a: Vec<i8> = r.assignment.iter().map(|&p| p as i8).collect();
        d.set_item("assignment", a.into_pyarray(py).reshape([hops, n_drones])?)?;
    }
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
        sd.set_item("lower_bound_s", s.lower_bound_s)?;
        stops.append(sd)?;
    }
    d.set_item("stops", stops)?;
    d.set_item("total_time_s", r.total_time_s)?;
    d.set_item("total_energy_j", r.total_energy_j)?;
    d.set_item("travel_time_s", r.travel_time_s)?;
    d.set_item("node_time_s", r.node_time_s)?;
    d.set_item("rotation_time_s", r.rotation_time_s)?;
    d.set_item("labels", r.labels)?;
    d.set_item("lower_bound", r.lower_bound)?;
    d.set_item("elapsed_s", r.elapsed_s)?;
    Ok(d)
}

/// One array per request: `f` of each route.
fn column<'py, T: numpy::Element>(
    py: Python<'py>,
    res: &[Route],
    f: impl Fn(&Route) -> T,
) -> Bound<'py, PyArray1<T>> {
    res.iter().map(f).collect::<Vec<_>>().into_pyarray(py)
}

/// The options of composition: formation rule and search budgets, all checked here.
#[pyclass(frozen, name = "ComposeOptions", module = "sdaas_fast._core")]
pub struct PyComposeOptions {
    inner: Options,
}

#[pymethods]
impl PyComposeOptions {
    #[new]
    #[pyo3(signature = (mode="adaptive", formation_objective="energy", fixed_formation=None,
                        max_labels=Int::from(compose::DEFAULT_MAX_LABELS),
                        station_graph_max_entries=Int::from(compose::DEFAULT_STATION_GRAPH_MAX_ENTRIES),
                        assignment="fixed",
                        rotation_max_labels=Int::from(compose::DEFAULT_ROTATION_MAX_LABELS),
                        rotation_s=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        mode: &str,
        formation_objective: &str,
        fixed_formation: Option<Int>,
        max_labels: Int,
        station_graph_max_entries: Int,
        assignment: &str,
        rotation_max_labels: Int,
        rotation_s: f64,
    ) -> PyResult<Self> {
        let assign = crate::assign::Assignment::parse(assignment).or_raise(py)?;
        let rotation_max_labels = rotation_max_labels
            .0
            .to_count("rotation_max_labels", 0, usize::MAX, false)
            .or_raise(py)?;
        let fixed_formation = fixed_formation
            .map(|f| f.0.to_count("fixed_formation", 0, usize::MAX, true))
            .transpose()
            .or_raise(py)?;
        let max_labels = max_labels
            .0
            .to_count("max_labels", 1, usize::MAX, false)
            .or_raise(py)?;
        let station_graph_max_entries = station_graph_max_entries
            .0
            .to_count("station_graph_max_entries", 0, usize::MAX, false)
            .or_raise(py)?;
        let inner = Options::parse(
            mode,
            formation_objective,
            fixed_formation,
            max_labels,
            station_graph_max_entries,
        )
        .or_raise(py)?
        .with_assignment(assign, rotation_max_labels)
        .with_rotation_s(rotation_s)
        .or_raise(py)?;
        Ok(PyComposeOptions { inner })
    }

    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.mode().name()
    }
    #[getter]
    fn formation_objective(&self) -> &'static str {
        self.inner.formation_objective().name()
    }
    #[getter]
    fn fixed_formation(&self) -> Option<usize> {
        self.inner.fixed_formation()
    }
    #[getter]
    fn max_labels(&self) -> usize {
        self.inner.max_labels()
    }
    #[getter]
    fn station_graph_max_entries(&self) -> usize {
        self.inner.station_graph_max_entries()
    }
    #[getter]
    fn assignment(&self) -> &'static str {
        self.inner.assignment().name()
    }
    #[getter]
    fn rotation_max_labels(&self) -> usize {
        self.inner.rotation_max_labels()
    }
    #[getter]
    fn rotation_s(&self) -> f64 {
        self.inner.rotation_s()
    }
}

/// A skyway, its wind, charging stations, an energy model and the options, prepared once for
/// many route queries.
#[pyclass(frozen, name = "Composer", module = "sdaas_fast._core")]
pub struct PyComposer {
    inner: Composer,
}

#[pymethods]
impl PyComposer {
    #[new]
    #[pyo3(signature = (model, n_nodes, u, v, length_m, wind_speed, wind_dir, pads, charge_power_w, options, node_order=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &Bound<'_, PyEnergyModel>,
        n_nodes: Int,
        u: PyReadonlyArray1<'_, i64>,
        v: PyReadonlyArray1<'_, i64>,
        length_m: PyReadonlyArray1<'_, f64>,
        wind_speed: PyReadonlyArray1<'_, f64>,
        wind_dir: PyReadonlyArray1<'_, i64>,
        pads: PyReadonlyArray1<'_, i64>,
        charge_power_w: PyReadonlyArray1<'_, f64>,
        options: &Bound<'_, PyComposeOptions>,
        node_order: Option<PyReadonlyArray1<'_, i64>>,
    ) -> PyResult<Self> {
        let n_nodes = n_nodes
            .0
            .to_count("n_nodes", 0, usize::MAX, false)
            .or_raise(py)?;
        let net = Network {
            n_nodes,
            u: slice(py, "u", &u)?,
            v: slice(py, "v", &v)?,
            length_m: slice(py, "length_m", &length_m)?,
            wind_mps: slice(py, "wind_speed", &wind_speed)?,
            wind_dir: slice(py, "wind_dir", &wind_dir)?,
        };
        let st = Stations {
            pads: slice(py, "stations.pads", &pads)?,
            power_w: slice(py, "stations.charge_power_w", &charge_power_w)?,
        };
        let model = &*model.get().inner;
        let opts = options.get().inner;
        let order = match &node_order {
            Some(o) => Some(slice(py, "node_order", o)?),
            None => None,
        };
        let inner = run_cancellable(py, None, |cancel| {
            Composer::new_ordered(model, &net, &st, opts, order, cancel)
        })?
        .or_raise(py)?;
        Ok(PyComposer { inner })
    }

    #[getter]
    fn n_nodes(&self) -> usize {
        self.inner.n_nodes()
    }

    #[getter]
    fn n_drones(&self) -> usize {
        self.inner.n_drones()
    }

    /// The formation Fixed chose for the whole trip (-1: Adaptive, or no service with safe wind).
    #[getter]
    fn fixed_formation(&self) -> i64 {
        self.inner.fixed_formation()
    }

    /// Per-service arrays: formation, energy_j, travel_s, safe, flyable, drone_energy_j.
    fn services<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner;
        let s = c.services();
        let d = PyDict::new(py);
        d.set_item("formation", s.formation.to_vec().into_pyarray(py))?;
        d.set_item("energy_j", s.energy_j.to_vec().into_pyarray(py))?;
        d.set_item("travel_s", s.travel_s.to_vec().into_pyarray(py))?;
        d.set_item("safe", s.safe.to_vec().into_pyarray(py))?;
        d.set_item("flyable", s.flyable.to_vec().into_pyarray(py))?;
        d.set_item(
            "drone_energy_j",
            s.drone_energy_j
                .to_vec()
                .into_pyarray(py)
                .reshape([c.n_services(), c.n_drones()])?,
        )?;
        Ok(d)
    }

    /// Builds (on first use; later calls are free) the station graph of lower-bound legs that
    /// the exact search's bounds use, and returns its number of station-to-station legs. Ctrl-C
    /// stops the build (KeyboardInterrupt); the graph is then not kept and built on next use.
    fn station_graph_legs(&self, py: Python<'_>) -> PyResult<usize> {
        let c = &self.inner;
        run_cancellable(py, None, |cancel| c.station_graph_legs_cancellable(cancel))?.or_raise(py)
    }

    /// One route (node indices); returns a dict (see `sdaas_fast.compose.Route`). `epsilon`
    /// (>= 0) and `time_limit_s` (> 0 or None): the per-request limits of the exact search.
    #[pyo3(signature = (source, target, objective="time", method="exact", epsilon=0.0, time_limit_s=None))]
    #[allow(clippy::too_many_arguments)]
    fn route<'py>(
        &self,
        py: Python<'py>,
        source: Int,
        target: Int,
        objective: &str,
        method: &str,
        epsilon: f64,
        time_limit_s: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner;
        let source = source.0.to_node("source", c.n_nodes()).or_raise(py)?;
        let target = target.0.to_node("target", c.n_nodes()).or_raise(py)?;
        let o = RouteObjective::parse(objective).or_raise(py)?;
        let m = Method::parse(method).or_raise(py)?;
        let limits = Limits::new(epsilon, time_limit_s).or_raise(py)?;
        let r = if source == target {
            // the empty route: nothing to wait for
            c.route_limited(source, target, o, m, &limits, &Default::default())
        } else {
            run_cancellable(py, None, |cancel| {
                c.route_limited(source, target, o, m, &limits, cancel)
            })?
        }
        .or_raise(py)?;
        let rotating = c.options().assignment() == crate::assign::Assignment::Best;
        route_dict(py, r, c.n_drones(), rotating)
    }

    /// Many routes in parallel (rayon, GIL released). Returns a dict of per-request arrays
    /// (status, total_time_s, total_energy_j, travel_time_s, node_time_s, n_stops, n_hops,
    /// labels, optimal) and, when `full`, `routes`: a list of route dicts.
    ///
    /// `progress`: a callable given the number of requests answered since its last call, about
    /// every 50 ms while the batch runs and once at its end (the counts sum to the batch size);
    /// an exception it raises stops the batch and is raised here.
    #[pyo3(signature = (sources, targets, objective="time", method="exact", full=true, threads=None, epsilon=0.0, time_limit_s=None, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn route_many<'py>(
        &self,
        py: Python<'py>,
        sources: PyReadonlyArray1<'py, i64>,
        targets: PyReadonlyArray1<'py, i64>,
        objective: &str,
        method: &str,
        full: bool,
        threads: Option<Int>,
        epsilon: f64,
        time_limit_s: Option<f64>,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let threads = threads_arg(threads.map(|t| t.0)).or_raise(py)?;
        let limits = Limits::new(epsilon, time_limit_s).or_raise(py)?;
        let o = RouteObjective::parse(objective).or_raise(py)?;
        let m = Method::parse(method).or_raise(py)?;
        let c = &self.inner;
        let pairs = c
            .pairs(
                slice(py, "sources", &sources)?,
                slice(py, "targets", &targets)?,
            )
            .or_raise(py)?;
        let pool = match threads {
            Some(k) => Some(thread_pool(py, k)?),
            None => None,
        };
        let done = AtomicUsize::new(0);
        let mut told = 0;
        let mut tell = |_: Python<'_>| -> PyResult<()> {
            let now = done.load(AtomicOrdering::Relaxed);
            if let Some(f) = &progress {
                if now > told {
                    f.call1((now - told,))?;
                    told = now;
                }
            }
            Ok(())
        };
        let res = run_watched(
            py,
            pool.as_deref(),
            |cancel| c.route_many_counted(&pairs, o, m, &limits, cancel, &done),
            &mut tell,
        )?
        .or_raise(py)?;
        tell(py)?;
        let out = PyDict::new(py);
        out.set_item("status", column(py, &res, |r| r.status as u8))?;
        out.set_item("total_time_s", column(py, &res, |r| r.total_time_s))?;
        out.set_item("rotation_time_s", column(py, &res, |r| r.rotation_time_s))?;
        out.set_item("total_energy_j", column(py, &res, |r| r.total_energy_j))?;
        out.set_item("travel_time_s", column(py, &res, |r| r.travel_time_s))?;
        out.set_item("node_time_s", column(py, &res, |r| r.node_time_s))?;
        out.set_item("n_stops", column(py, &res, |r| r.stops.len() as i64))?;
        out.set_item("n_hops", column(py, &res, |r| r.services.len() as i64))?;
        out.set_item("labels", column(py, &res, |r| r.labels as i64))?;
        out.set_item("optimal", column(py, &res, |r| r.optimal))?;
        out.set_item("lower_bound", column(py, &res, |r| r.lower_bound))?;
        out.set_item("elapsed_s", column(py, &res, |r| r.elapsed_s))?;
        if full {
            let routes = PyList::empty(py);
            for r in res {
                let rotating = c.options().assignment() == crate::assign::Assignment::Best;
                routes.append(route_dict(py, r, c.n_drones(), rotating)?)?;
            }
            out.set_item("routes", routes)?;
        }
        Ok(out)
    }
}

/// `(makespan, pad per job, start per job, exact)`.
type ScheduleTuple<'py> = (
    f64,
    Bound<'py, PyArray1<i32>>,
    Bound<'py, PyArray1<f64>>,
    bool,
);

/// Node time (s) of charge jobs (s) on `pads` identical pads: the optimal makespan (always
/// proven up to 8 non-empty jobs; beyond, a branch and bound within MAKESPAN_NODE_LIMIT nodes).
/// Returns (makespan, pad per job or -1, start per job, exact). Any pad count >= 1 is fine.
#[pyfunction]
pub fn charge_schedule<'py>(
    py: Python<'py>,
    jobs: PyReadonlyArray1<'py, f64>,
    pads: Int,
) -> PyResult<ScheduleTuple<'py>> {
    let pads = pads.0.to_count("pads", 1, usize::MAX, false).or_raise(py)?;
    let s = compose::charge_schedule(slice(py, "jobs", &jobs)?, pads).or_raise(py)?;
    Ok((
        s.makespan_s,
        s.pad.into_pyarray(py),
        s.start_s.into_pyarray(py),
        s.exact,
    ))
}

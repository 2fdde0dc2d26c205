//! Thin pyo3 bindings: `sdaas_fast._core`. All checks and numbers live in the pure modules; these
//! files convert arrays, release the GIL around the long and parallel calls, and map every
//! [`CoreError`](crate::CoreError) to `sdaas_fast.errors.InputError`.
//!
//! * `errors.rs`: the error mapping, array access and integer arguments;
//! * `model.rs`: `FormationTable`, `Swarm`, `EnergyModel` (with `select`);
//! * `select.rs`: the selection call and its result dict;
//! * `compose.rs`: `ComposeOptions`, `Composer`, `charge_schedule`.
//!
//! Long calls are cancellable ([`run_cancellable`]): the work runs on the rayon pool while the
//! calling thread waits in slices of [`SIGNAL_SLICE`], taking the GIL between them to run
//! `Python::check_signals`; on Ctrl-C (any pending signal handler that raises) it sets the
//! call's [`Cancel`] token, waits for the workers to stop (they check it between chunks, rows or
//! requests) and raises the handler's exception (`KeyboardInterrupt`). Nothing of the call is
//! kept.

use std::any::Any;
use std::panic::AssertUnwindSafe;
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;

use pyo3::prelude::*;

use crate::error::{Cancel, CoreError};
use crate::wind;

mod compose;
mod errors;
mod model;
mod select;

/// At most this many distinct thread pools are kept (least recently used dropped first; a
/// dropped pool's threads exit once its running calls are done).
pub(crate) const MAX_POOLS: usize = 4;

/// How long the calling thread waits between two looks at pending signals.
pub(crate) const SIGNAL_SLICE: Duration = Duration::from_millis(50);

/// A rayon pool of `k` threads (`1..=MAX_THREADS`, checked by the caller), from a cache of at
/// most [`MAX_POOLS`] pools.
pub(crate) fn thread_pool(py: Python<'_>, k: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    /// (threads, pool), least recently used first.
    type Cache = Vec<(usize, Arc<rayon::ThreadPool>)>;
    static POOLS: OnceLock<Mutex<Cache>> = OnceLock::new();
    let mut pools = POOLS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(i) = pools.iter().position(|(n, _)| *n == k) {
        let hit = pools.remove(i);
        let p = Arc::clone(&hit.1);
        pools.push(hit); // most recently used last
        return Ok(p);
    }
    let p = rayon::ThreadPoolBuilder::new()
        .num_threads(k)
        .build()
        .map_err(|e| {
            errors::to_py(
                py,
                CoreError::BadParameter {
                    arg: "threads",
                    index: None,
                    message: format!("cannot start {k} threads: {e}"),
                },
            )
        })?;
    let p = Arc::new(p);
    if pools.len() >= MAX_POOLS {
        pools.remove(0);
    }
    pools.push((k, Arc::clone(&p)));
    Ok(p)
}

type Outcome<T> = std::thread::Result<Result<T, CoreError>>;

/// Runs `work` on `pool` (rayon's global pool when None) with the GIL released, while this
/// thread watches for signals (see the module docs). Returns the work's result, or the
/// exception of a signal handler (`KeyboardInterrupt`) once the work has stopped. A panic in the
/// work is resumed here (pyo3 turns it into a `PanicException`).
pub(crate) fn run_cancellable<T, F>(
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    work: F,
) -> PyResult<Result<T, CoreError>>
where
    T: Send,
    F: FnOnce(&Cancel) -> Result<T, CoreError> + Send,
{
    run_watched(py, pool, work, |_| Ok(()))
}

/// [`run_cancellable`] that also calls `tick` (with the GIL) after each look at the signals,
/// about every [`SIGNAL_SLICE`] while the work runs: a progress bar's update. An error from
/// `tick` stops the work as a signal does, and is returned once the work has stopped.
pub(crate) fn run_watched<T, F>(
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    work: F,
    tick: impl FnMut(Python<'_>) -> PyResult<()>,
) -> PyResult<Result<T, CoreError>>
where
    T: Send,
    F: FnOnce(&Cancel) -> Result<T, CoreError> + Send,
{
    let cancel = Cancel::new();
    let slot: Mutex<Option<Outcome<T>>> = Mutex::new(None);
    let ready = Condvar::new();
    let w = (&cancel, &slot, &ready);
    let interrupt = match pool {
        Some(p) => p.in_place_scope(|s| watch(py, s, work, w, tick)),
        None => rayon::in_place_scope(|s| watch(py, s, work, w, tick)),
    };
    let outcome = slot
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .expect("the work has finished");
    let result = match outcome {
        Ok(r) => r,
        Err(panic) => std::panic::resume_unwind(panic as Box<dyn Any + Send>),
    };
    match interrupt {
        Some(e) => Err(e),
        None => Ok(result),
    }
}

/// Spawns `work` into the scope and waits for it in slices, checking signals between them (the
/// first signal error cancels the work and is returned once the work has stopped).
#[allow(clippy::type_complexity)]
fn watch<'scope, T, F>(
    py: Python<'_>,
    s: &rayon::Scope<'scope>,
    work: F,
    (cancel, slot, ready): (
        &'scope Cancel,
        &'scope Mutex<Option<Outcome<T>>>,
        &'scope Condvar,
    ),
    mut tick: impl FnMut(Python<'_>) -> PyResult<()>,
) -> Option<PyErr>
where
    T: Send + 'scope,
    F: FnOnce(&Cancel) -> Result<T, CoreError> + Send + 'scope,
{
    s.spawn(move |_| {
        let r = std::panic::catch_unwind(AssertUnwindSafe(|| work(cancel)));
        *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
        ready.notify_all();
    });
    let mut interrupt = None;
    loop {
        let done = py.detach(|| {
            let g = slot.lock().unwrap_or_else(|e| e.into_inner());
            let (g, _) = ready
                .wait_timeout_while(g, SIGNAL_SLICE, |r| r.is_none())
                .unwrap_or_else(|e| e.into_inner());
            g.is_some()
        });
        if done {
            return interrupt;
        }
        if interrupt.is_none() {
            if let Err(e) = py.check_signals().and_then(|_| tick(py)) {
                cancel.cancel();
                interrupt = Some(e);
            }
        }
    }
}

/// Beaufort number (0..=6) of a wind speed (m/s); >= 10.8 m/s is 6. NaN, infinite or negative
/// speeds raise InputError.
#[pyfunction]
fn beaufort(py: Python<'_>, wind_mps: f64) -> PyResult<i32> {
    use errors::OrRaise;
    wind::beaufort_checked(wind_mps).or_raise(py)
}

#[pymodule]
mod _core {
    use pyo3::prelude::*;

    #[pymodule_export]
    use super::beaufort;
    #[pymodule_export]
    use super::compose::charge_schedule;
    #[pymodule_export]
    use super::compose::PyComposeOptions;
    #[pymodule_export]
    use super::compose::PyComposer;
    #[pymodule_export]
    use super::model::PyEnergyModel;
    #[pymodule_export]
    use super::model::PyFormationTable;
    #[pymodule_export]
    use super::model::PySwarm;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        use crate::{compose, error, formation, select, wind};
        m.add("UNSAFE_WIND_MPS", wind::UNSAFE_WIND_MPS)?;
        m.add("BEAUFORT_LOWER_MPS", wind::BEAUFORT_LOWER_MPS.to_vec())?;
        m.add("AGGREGATE_CHUNK", crate::aggregate::AGGREGATE_CHUNK)?;
        m.add(
            "DEFAULT_PARALLEL_THRESHOLD",
            select::DEFAULT_PARALLEL_THRESHOLD,
        )?;
        m.add("DEFAULT_MAX_LABELS", compose::DEFAULT_MAX_LABELS)?;
        m.add(
            "DEFAULT_ROTATION_MAX_LABELS",
            compose::DEFAULT_ROTATION_MAX_LABELS,
        )?;
        m.add("ROTATION_ALL_MAX_DRONES", compose::ROTATION_ALL_MAX_DRONES)?;
        m.add(
            "DEFAULT_STATION_GRAPH_MAX_ENTRIES",
            compose::DEFAULT_STATION_GRAPH_MAX_ENTRIES,
        )?;
        m.add("MAX_THREADS", error::MAX_THREADS)?;
        m.add("MAX_POOLS", super::MAX_POOLS)?;
        m.add("MAX_DRONES", formation::MAX_DRONES)?;
        m.add("EXACT_MAKESPAN_MAX_JOBS", compose::EXACT_MAKESPAN_MAX_JOBS)?;
        m.add("MAKESPAN_NODE_LIMIT", compose::MAKESPAN_NODE_LIMIT)?;
        Ok(())
    }
}

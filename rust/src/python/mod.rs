//! Thin pyo3 bindings: `sdaas_fast._core`. All checks and numbers live in the pure modules; these
//! files convert arrays, release the GIL around the long and parallel calls, and map every
//! [`CoreError`](crate::CoreError) to `sdaas_fast.errors.InputError`.
//!
//! * `errors.rs`: the error mapping and array access;
//! * `model.rs`: `FormationTable`, `Swarm`, `EnergyModel` (with `select`);
//! * `select.rs`: the selection call and its result dict;
//! * `compose.rs`: `ComposeOptions`, `Composer`, `charge_schedule`.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use pyo3::prelude::*;

use crate::error::CoreError;
use crate::wind;

mod compose;
mod errors;
mod model;
mod select;

/// A rayon pool of `k` threads, built once per `k` and kept for the life of the process.
pub(crate) fn thread_pool(py: Python<'_>, k: usize) -> PyResult<Arc<rayon::ThreadPool>> {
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
    pools.insert(k, Arc::clone(&p));
    Ok(p)
}

/// Beaufort number (0..=6) of a wind speed (m/s); >= 10.8 m/s is 6.
#[pyfunction]
fn beaufort(wind_mps: f64) -> i32 {
    wind::beaufort(wind_mps)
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
        use crate::{compose, select, wind};
        m.add("UNSAFE_WIND_MPS", wind::UNSAFE_WIND_MPS)?;
        m.add("BEAUFORT_LOWER_MPS", wind::BEAUFORT_LOWER_MPS.to_vec())?;
        m.add(
            "DEFAULT_PARALLEL_THRESHOLD",
            select::DEFAULT_PARALLEL_THRESHOLD,
        )?;
        m.add("DEFAULT_MAX_LABELS", compose::DEFAULT_MAX_LABELS)?;
        m.add(
            "DEFAULT_STATION_GRAPH_MAX_ENTRIES",
            compose::DEFAULT_STATION_GRAPH_MAX_ENTRIES,
        )?;
        Ok(())
    }
}

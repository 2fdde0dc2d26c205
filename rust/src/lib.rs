//! sdaas_fast core: formation-aware energy model, the Fixed/Adaptive selection of swarm-based
//! drone delivery services (Alkouz & Bouguettaya, MobiQuitous 2020), and the composition of
//! delivery routes with charging stops.
//!
//! The modules here know nothing of Python; `python` (feature `python`) holds the thin pyo3
//! bindings that maturin builds into `sdaas_fast._core`.
//!
//! ```
//! use sdaas_fast::{select, EnergyModel, FormationTable, Mode, Objective, Scaling, Selection,
//!                  SelectOptions, Services, Swarm};
//! let model = EnergyModel::new(&FormationTable::paper(), &Swarm::phantom3(5), Scaling::Paper)?;
//! let s = Services { length_m: &[1000.0], wind_mps: &[9.35], wind_dir: &[0] };
//! let opts = SelectOptions { mode: Mode::Adaptive, objective: Objective::Energy,
//!                            drone_energy: false, parallel_threshold: usize::MAX };
//! let r: Selection = select(&model, &s, &opts)?;
//! assert_eq!(r.formation, vec![3]); // vee against a front wind
//! # Ok::<(), sdaas_fast::CoreError>(())
//! ```

pub mod aggregate;
pub mod assign;
mod classes;
pub mod compose;
pub mod energy;
pub mod error;
pub mod formation;
pub mod select;
mod shared;
#[cfg(test)]
mod testutil;
pub mod wind;

#[cfg(feature = "python")]
mod python;

pub use aggregate::{
    aggregate, aggregate_cancellable, Aggregate, AggregateOptions, Scenarios, AGGREGATE_CHUNK,
};
pub use assign::{bottleneck, Assignment};
pub use compose::{
    charge_schedule, makespan, schedule, Composer, Limits, Method, Network,
    Options as ComposeOptions, Route, RouteObjective, Schedule, ServiceArrays, Stations, Status,
    Stop,
};
pub use energy::{EnergyModel, Swarm};
pub use error::{check_threads, threads_arg, Cancel, CoreError, IntArg, MAX_THREADS};
pub use formation::FormationTable;
pub use select::assigned::{select_assigned, AssignedSelection};
pub use select::{
    select, select_cancellable, select_into, select_into_assigned, FixedChoice, Mode, Objective,
    Options as SelectOptions, OutBuffers, Selection, Services,
};
pub use wind::{beaufort, beaufort_checked, Scaling};

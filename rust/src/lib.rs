//! sdaas_fast core: formation-aware energy model and the Fixed/Adaptive selection of swarm-based
//! drone delivery services (Alkouz & Bouguettaya, MobiQuitous 2020).
//!
//! The modules here know nothing of Python; `python` (feature `python`) holds the thin pyo3
//! bindings that maturin builds into `sdaas_fast._core`.

pub mod compose;
pub mod energy;
pub mod error;
pub mod formation;
pub mod select;
pub mod wind;

#[cfg(feature = "python")]
mod python;
#[cfg(feature = "python")]
mod python_compose;

pub use energy::{EnergyModel, Swarm};
pub use error::CoreError;
pub use formation::FormationTable;
pub use select::{select, Mode, Objective, Options, Selection, Services};
pub use wind::Scaling;

//! Composition: the best delivery route of a swarm through directed services, with charging
//! stations that have a limited number of pads (MODEL.md section 8; `docs/compose.md`).
//!
//! The swarm starts at a source node with per-drone battery levels and must reach a target node.
//! It stays together; on each directed service it flies in the formation the selection gives that
//! service (Adaptive: the best formation for the service's own wind; Fixed: one formation for the
//! whole trip) and each drone spends the energy of the core model. No drone may go below its
//! reserve. At a station (a node with pads > 0) the swarm may stop and every drone charges to
//! full; drone `i` needs `(full_i - battery_i) / P` seconds on a pad of power `P`, and with `k`
//! pads the node time is the optimal makespan of those jobs on `k` identical pads (always proven
//! for up to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs; beyond, a branch and bound within
//! [`MAKESPAN_NODE_LIMIT`] nodes, and a route through a stop it did not prove is not `optimal`).
//!
//! **Algorithm** (exact): multi-criteria label setting (A* order) over the states
//! (node, per-drone battery vector). A label carries the time and energy so far, the battery
//! vector and its predecessor. A label is discarded when another label at the same node is at
//! least as good in the objective's criteria and has at least as much battery in every drone
//! (componentwise). Charging is an action at a station that resets the battery to full. Walks are
//! allowed (a detour to a charger and back revisits nodes). Keys:
//!
//! * objective `Time`: key `t + h_t(node)`, dominance `t <=` and battery `>=`. The first label
//!   popped at the target has the least delivery time.
//! * objective `Energy`: key `(e + h_e(node), t + h_t(node))` lexicographic, dominance `e <=`,
//!   `t <=` and battery `>=`. The first target label has the least energy and, among routes of
//!   that energy, the least time (so it never charges for nothing).
//!
//! `h_t` and `h_e` are exact shortest travel time and swarm energy to the target over the
//! services the swarm can fly at all (reverse Dijkstra, battery and charging ignored): consistent
//! lower bounds, so the A* order keeps the result exact.
//!
//! Files, by responsibility:
//!
//! * `options.rs`: [`Options`] (validated once), [`RouteObjective`], [`Method`];
//! * `network.rs`: [`Network`], [`Stations`], [`Composer`] construction (per-service formation,
//!   energy and time; CSR adjacency; per-drone energy to the nearest station);
//! * `schedule.rs`: charge schedules on identical pads ([`schedule`], [`makespan`], the checked
//!   [`charge_schedule`]);
//! * `labels.rs`: the label arena, dominance lists and heap keys;
//! * `search.rs`: the exact label-setting search and its per-label lower bound;
//! * `baselines.rs`: the two Dijkstra baselines;
//! * `bounds.rs`: the station graph and its stop-aware bounds, [`makespan_lb`];
//! * `legs.rs`: per request, the exact costs of the legs between stations (and to the target)
//!   that the source's stop-aware bound leans on, and `h_S` over them;
//! * `contract.rs`: the station graph's network with its chains contracted;
//! * `pendant.rs`: the pendant trees without a station, which the search enters only on the
//!   way out of its source or into its target;
//! * `route.rs`: [`Route`], [`Stop`], [`Status`] and the reconstruction of a label chain;
//! * `query.rs`: the public queries [`Composer::route`] and [`Composer::route_many`].

mod baselines;
mod bounds;
mod contract;
mod key;
mod labels;
mod lagrange;
#[cfg(test)]
mod lagrange_tests;
mod legs;
#[cfg(test)]
mod legs_tests;
mod network;
mod options;
mod pendant;
#[cfg(test)]
mod pendant_tests;
mod query;
mod radix;
mod region;
#[cfg(test)]
mod region_tests;
#[cfg(test)]
mod reliability_tests;
mod rotation;
#[cfg(test)]
mod rotation_tests;
mod route;
mod schedule;
mod search;
#[cfg(test)]
mod tests;

pub use bounds::makespan_lb;
pub use network::{Composer, Network, ServiceArrays, Stations};
pub use options::{Limits, Method, Options, RouteObjective};
pub use route::{Route, Status, Stop};
pub use schedule::{
    charge_schedule, makespan, schedule, Schedule, EXACT_MAKESPAN_MAX_JOBS, MAKESPAN_NODE_LIMIT,
};

/// Default cap on the labels one query may create (the search then stops, `LabelLimit`).
pub const DEFAULT_MAX_LABELS: usize = 4_000_000;
/// Default label budget of the search over every assignment (routing with rotation in flight).
pub const DEFAULT_ROTATION_MAX_LABELS: usize = 2_000;
/// Most drones for which the search over every assignment runs (it branches on up to `n!`
/// assignments per service); larger swarms get the fixed and bottleneck phases only.
pub const ROTATION_ALL_MAX_DRONES: usize = 6;
/// Default number of exact leg searches per request (`legs.rs`; `Options::with_exact_legs`).
pub const DEFAULT_EXACT_LEGS: usize = 1024;
/// Default memory budget of the station graph: 100 million entries (about 2 GB).
pub const DEFAULT_STATION_GRAPH_MAX_ENTRIES: usize = 100_000_000;

/// Primary values within this relative distance of the optimum count as ties, broken by the
/// secondary criterion.
pub const TIE_REL: f64 = 1e-12;

//! The options of composition: what a route minimises, how it is found, and [`Options`], the
//! formation rule and search budgets, checked once at construction.

use crate::assign::Assignment;
use crate::error::CoreError;
use crate::select::{Mode, Objective};

use super::{
    DEFAULT_EXACT_LEGS, DEFAULT_MAX_LABELS, DEFAULT_ROTATION_MAX_LABELS,
    DEFAULT_STATION_GRAPH_MAX_ENTRIES,
};

/// What the route minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteObjective {
    /// Least delivery time: travel + charging + waiting for a pad.
    Time,
    /// Least total flight energy of the swarm; ties go to the least time.
    Energy,
}

impl RouteObjective {
    /// `"time"` or `"energy"` (the argument `objective`).
    pub fn parse(s: &str) -> Result<Self, CoreError> {
        match s {
            "time" => Ok(Self::Time),
            "energy" => Ok(Self::Energy),
            _ => Err(CoreError::BadOption {
                arg: "objective",
                expected: "'time' or 'energy'",
                got: s.to_string(),
            }),
        }
    }

    /// The option's name, as [`RouteObjective::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Time => "time",
            Self::Energy => "energy",
        }
    }
}

/// The route-finding method: the exact label setting, or one of the two baselines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Exact multi-criteria label setting.
    Exact,
    /// Baseline: Dijkstra on travel time (battery ignored); then the path is flown, charging to
    /// full at a station on the path only when the drones could not otherwise reach the next
    /// station on the path (or the target). Fails when a drone would go below its reserve.
    DijkstraThenCheck,
    /// Baseline: Dijkstra on travel time plus node time, one label (the earliest) per node,
    /// carrying the battery; a service that cannot be flown with the current battery is flown
    /// after charging to full at its start node when that node is a station.
    DijkstraNodeTime,
}

impl Method {
    /// `"exact"`, `"dijkstra_check"` or `"dijkstra_node_time"` (the argument `method`).
    pub fn parse(s: &str) -> Result<Self, CoreError> {
        match s {
            "exact" => Ok(Self::Exact),
            "dijkstra_check" => Ok(Self::DijkstraThenCheck),
            "dijkstra_node_time" => Ok(Self::DijkstraNodeTime),
            _ => Err(CoreError::BadOption {
                arg: "method",
                expected: "'exact', 'dijkstra_check' or 'dijkstra_node_time'",
                got: s.to_string(),
            }),
        }
    }

    /// The option's name, as [`Method::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::DijkstraThenCheck => "dijkstra_check",
            Self::DijkstraNodeTime => "dijkstra_node_time",
        }
    }
}

/// How the formation of each service is chosen, and the search budgets: everything a
/// [`Composer`](super::Composer) is built with besides the model, network and stations. Checked
/// once by [`Options::new`] (the fixed formation's range against the table by `Composer::new`);
/// read-only afterwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    mode: Mode,
    formation_objective: Objective,
    fixed_formation: Option<usize>,
    max_labels: usize,
    station_graph_max_entries: usize,
    warm_start: bool,
    exact_legs: usize,
    assignment: Assignment,
    rotation_max_labels: usize,
    /// Time charged per reassignment in flight (s, >= 0; `Best` only).
    rotation_s: f64,
}

// rotation_s is finite and >= 0 (checked by `with_rotation_s`), so `==` is an equivalence
impl Eq for Options {}

impl Default for Options {
    /// Adaptive, energy objective, the default budgets.
    fn default() -> Self {
        Options {
            mode: Mode::Adaptive,
            formation_objective: Objective::Energy,
            fixed_formation: None,
            max_labels: DEFAULT_MAX_LABELS,
            station_graph_max_entries: DEFAULT_STATION_GRAPH_MAX_ENTRIES,
            warm_start: true,
            exact_legs: DEFAULT_EXACT_LEGS,
            assignment: Assignment::Fixed,
            rotation_max_labels: DEFAULT_ROTATION_MAX_LABELS,
            rotation_s: 0.0,
        }
    }
}

impl Options {
    /// * `mode`: Adaptive (per service, the best formation for its own wind) or Fixed (one
    ///   formation for the whole trip);
    /// * `formation_objective`: the selection objective that picks formations (the core's
    ///   `best_formation`);
    /// * `fixed_formation`: Fixed only, use this formation instead of the core's `fixed_choice`;
    /// * `max_labels` (>= 1): cap on the labels one query may create (then `LabelLimit`, or the
    ///   best baseline route, not proven optimal);
    /// * `station_graph_max_entries`: memory budget of the station graph in (station, node in
    ///   reach) entries, about 20 bytes each; over it the graph is not kept and the search runs
    ///   with the other bounds (still exact, slower on multi-stop trips).
    pub fn new(
        mode: Mode,
        formation_objective: Objective,
        fixed_formation: Option<usize>,
        max_labels: usize,
        station_graph_max_entries: usize,
    ) -> Result<Options, CoreError> {
        if max_labels == 0 {
            return Err(CoreError::TooSmall {
                arg: "max_labels",
                min: 1,
                or_none: false,
            });
        }
        if fixed_formation.is_some() && mode != Mode::Fixed {
            return Err(CoreError::BadParameter {
                arg: "fixed_formation",
                index: None,
                message: "only with mode='fixed' (Adaptive chooses per service)".into(),
            });
        }
        Ok(Options {
            mode,
            formation_objective,
            fixed_formation,
            max_labels,
            station_graph_max_entries,
            warm_start: true,
            exact_legs: DEFAULT_EXACT_LEGS,
            assignment: Assignment::Fixed,
            rotation_max_labels: DEFAULT_ROTATION_MAX_LABELS,
            rotation_s: 0.0,
        })
    }

    /// The same options with drones assigned to positions by `assignment`: `Fixed` (drone `i`
    /// flies position `i`, the paper) or `Best`, rotation in flight: before each service the
    /// swarm may reassign positions (docs/compose.md, "Rotation in flight").
    /// `rotation_max_labels` is the label budget of the search over every assignment (`Best`
    /// only; 0 skips it: the route is then the better of the fixed assignment's optimum and the
    /// bottleneck rotation's, with a proven lower bound but not proven optimal).
    pub fn with_assignment(
        mut self,
        assignment: Assignment,
        rotation_max_labels: usize,
    ) -> Options {
        self.assignment = assignment;
        self.rotation_max_labels = rotation_max_labels;
        self
    }

    /// The same options with a rotation cost: `rotation_s` (s, finite and >= 0; default 0) is
    /// added to the route's time whenever the assignment changes between two consecutive
    /// services flown without landing. A charging stop lands the swarm: it takes off again in any
    /// assignment at no cost, as it does at the source (docs/compose.md, "Rotation in flight").
    /// Only `Assignment::Best` ever reassigns.
    pub fn with_rotation_s(mut self, rotation_s: f64) -> Result<Options, CoreError> {
        if !rotation_s.is_finite() || rotation_s < 0.0 {
            return Err(CoreError::BadParameter {
                arg: "rotation_s",
                index: None,
                message: format!("must be a finite number of seconds >= 0, got {rotation_s}"),
            });
        }
        self.rotation_s = rotation_s + 0.0; // -0.0 -> +0.0
        Ok(self)
    }

    /// The same options with the exact search's warm start on (the default) or off: on the
    /// requests that must charge, a weighted search (epsilon 0.02) first finds a near-optimal
    /// incumbent that prunes the exact search. The answers are the same either way.
    pub fn with_warm_start(mut self, on: bool) -> Options {
        self.warm_start = on;
        self
    }

    /// The same options with at most `legs` exact leg searches per request (`legs.rs`;
    /// default [`DEFAULT_EXACT_LEGS`]; 0 turns them off): on the requests that must charge, the
    /// legs between stations on the paths the source's stop-aware bound leans on are searched
    /// exactly, which tightens the bound. The answers are the same either way.
    pub fn with_exact_legs(mut self, legs: usize) -> Options {
        self.exact_legs = legs;
        self
    }

    /// [`Options::new`] from the option names (`mode`: `"adaptive"` / `"fixed"`,
    /// `formation_objective`: `"energy"` / `"reserve"`).
    pub fn parse(
        mode: &str,
        formation_objective: &str,
        fixed_formation: Option<usize>,
        max_labels: usize,
        station_graph_max_entries: usize,
    ) -> Result<Options, CoreError> {
        Options::new(
            Mode::parse(mode)?,
            Objective::parse_as("formation_objective", formation_objective)?,
            fixed_formation,
            max_labels,
            station_graph_max_entries,
        )
    }

    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn formation_objective(&self) -> Objective {
        self.formation_objective
    }
    pub fn fixed_formation(&self) -> Option<usize> {
        self.fixed_formation
    }
    pub fn max_labels(&self) -> usize {
        self.max_labels
    }
    pub fn station_graph_max_entries(&self) -> usize {
        self.station_graph_max_entries
    }
    pub fn warm_start(&self) -> bool {
        self.warm_start
    }
    pub fn exact_legs(&self) -> usize {
        self.exact_legs
    }
    pub fn assignment(&self) -> Assignment {
        self.assignment
    }
    pub fn rotation_max_labels(&self) -> usize {
        self.rotation_max_labels
    }
    /// Time charged per reassignment in flight (s).
    pub fn rotation_s(&self) -> f64 {
        self.rotation_s
    }
}

/// Per-request limits of the exact search (the default is the exact search without a budget):
///
/// * `epsilon >= 0`: a bounded approximation. The search orders labels by `cost + (1 + epsilon)
///   * bound` (weighted A*), and the route it returns is proven within `(1 + epsilon)` of the
///   optimum (`Route::lower_bound` says how close). `0` is the exact search.
/// * `time_limit_s > 0`: the search stops after this long (s, wall clock, checked every 1,024
///   labels) and returns the best route it knows (a baseline's), not proven optimal, with its
///   proven lower bound; `TimeLimit` when it knows none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    epsilon: f64,
    time_limit_s: Option<f64>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            epsilon: 0.0,
            time_limit_s: None,
        }
    }
}

impl Limits {
    pub fn new(epsilon: f64, time_limit_s: Option<f64>) -> Result<Limits, CoreError> {
        if !(epsilon.is_finite() && epsilon >= 0.0) {
            return Err(CoreError::BadParameter {
                arg: "epsilon",
                index: None,
                message: format!("expected a finite number >= 0, got {epsilon}"),
            });
        }
        if let Some(t) = time_limit_s {
            if t.is_nan() || t <= 0.0 {
                return Err(CoreError::BadParameter {
                    arg: "time_limit_s",
                    index: None,
                    message: format!("expected a number of seconds > 0 (or None), got {t}"),
                });
            }
        }
        Ok(Limits {
            epsilon,
            time_limit_s,
        })
    }

    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    pub fn time_limit_s(&self) -> Option<f64> {
        self.time_limit_s
    }
}

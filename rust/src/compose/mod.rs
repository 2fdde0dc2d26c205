//! Composition: the best delivery route of a swarm through directed services, with charging
//! stations that have a limited number of pads (MODEL.md section 8; `docs/compose.md`).
//!
//! The swarm starts at a source node with per-drone battery levels and must reach a target node.
//! It stays together; on each directed service it flies in the formation the selection gives that
//! service (Adaptive: the best formation for the service's own wind; Fixed: one formation for the
//! whole trip) and each drone spends the energy of the core model. No drone may go below its
//! reserve. At a station (a node with pads > 0) the swarm may stop and every drone charges to
//! full; drone `i` needs `(full_i - battery_i) / P` seconds on a pad of power `P`, and with `k`
//! pads the node time is the optimal makespan of those jobs on `k` identical pads (exact for up
//! to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs, LPT beyond).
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

use std::cell::RefCell;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use crate::energy::{EnergyModel, Swarm};
use crate::error::{bad_param, CoreError};
use crate::select::{best_formation, fixed_choice, Mode, Objective, Services};
use crate::wind::UNSAFE_WIND_MPS;

mod bounds;
pub use bounds::makespan_lb;

/// Node time is the exact optimal makespan up to this many non-empty charge jobs; LPT beyond.
pub const EXACT_MAKESPAN_MAX_JOBS: usize = 8;
/// Default cap on the labels one query may create (the search then stops, `LabelLimit`).
pub const DEFAULT_MAX_LABELS: usize = 4_000_000;
/// Default memory budget of the station graph: 100 million entries (about 2 GB).
pub const DEFAULT_STATION_GRAPH_MAX_ENTRIES: usize = 100_000_000;

/// Primary values within this relative distance of the optimum count as ties, broken by the
/// secondary criterion.
pub const TIE_REL: f64 = 1e-12;

const NONE: u32 = u32::MAX;
const CHARGE: u32 = u32::MAX - 1;

/// What the route minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RouteObjective {
    /// Least delivery time: travel + charging + waiting for a pad.
    Time,
    /// Least total flight energy of the swarm; ties go to the least time.
    Energy,
}

impl RouteObjective {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "time" => Some(Self::Time),
            "energy" => Some(Self::Energy),
            _ => None,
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
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "exact" => Some(Self::Exact),
            "dijkstra_check" => Some(Self::DijkstraThenCheck),
            "dijkstra_node_time" => Some(Self::DijkstraNodeTime),
            _ => None,
        }
    }
}

/// Outcome of one query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Status {
    Ok = 0,
    /// No path from source to target over services with safe wind.
    Unreachable = 1,
    /// Paths exist, but on none of them can the swarm keep every drone above its reserve, even
    /// charging at every station it passes.
    Battery = 2,
    /// The search created more labels than allowed (`max_labels`) and stopped; no answer.
    LabelLimit = 3,
}

/// The network and its wind, as arrays of directed services (node indices `0..n_nodes`).
#[derive(Debug, Clone, Copy)]
pub struct Network<'a> {
    pub n_nodes: usize,
    pub u: &'a [i64],
    pub v: &'a [i64],
    pub length_m: &'a [f64],
    /// Wind speed that drives the aerodynamic term (m/s); >= 13.8 m/s is unsafe.
    pub wind_mps: &'a [f64],
    pub wind_dir: &'a [i64],
}

/// Charging stations per node: number of pads (0 = none) and charge power per pad (W).
#[derive(Debug, Clone, Copy)]
pub struct Stations<'a> {
    pub pads: &'a [i64],
    pub power_w: &'a [f64],
}

/// How the formation of each service is chosen.
#[derive(Debug, Clone, Copy)]
pub struct FormationRule {
    pub mode: Mode,
    /// The selection objective that picks formations (the core's `best_formation`).
    pub objective: Objective,
    /// Fixed mode only: use this formation instead of the core's `fixed_choice`.
    pub fixed_formation: Option<usize>,
}

/// A stop at a node of the route.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    /// Position in `Route::nodes`.
    pub position: usize,
    /// The longest single charge, `max_i c_i` (s).
    pub charge_s: f64,
    /// Node time minus the longest charge: time spent waiting for a free pad (s).
    pub wait_s: f64,
    /// Pad index per drone (-1: the drone was full and did not charge).
    pub pad: Vec<i32>,
    /// Start of each drone's charge, from the arrival at the node (s); NaN when it did not charge.
    pub start_s: Vec<f64>,
    /// Charge time of each drone, `(full_i - battery_i) / P` (s).
    pub job_s: Vec<f64>,
    /// Whether the node time is the proven optimal makespan (false: LPT, more than 8 jobs).
    pub exact: bool,
}

/// The answer to one query.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub status: Status,
    /// Node indices, source first, target last (empty unless `Ok`).
    pub nodes: Vec<usize>,
    /// Service index of each hop (`nodes.len() - 1` of them).
    pub services: Vec<usize>,
    /// Formation of each hop.
    pub formation: Vec<i8>,
    /// Swarm energy of each hop (J).
    pub energy_j: Vec<f64>,
    /// Travel time of each hop (s).
    pub travel_s: Vec<f64>,
    /// Each drone's battery (J, absolute) on arrival after each hop: hops x drones, row-major.
    pub battery_j: Vec<f64>,
    /// Each drone's battery at the source before departure (J).
    pub start_battery_j: Vec<f64>,
    pub stops: Vec<Stop>,
    pub total_time_s: f64,
    pub total_energy_j: f64,
    pub travel_time_s: f64,
    /// Sum of node times (charge + wait) over the stops (s).
    pub node_time_s: f64,
    /// Labels created by the search (a measure of its work).
    pub labels: usize,
    /// The exact search proved this route optimal. False for the baselines, and for the exact
    /// search when it reached its label cap and returned the best route it knew (a baseline's).
    pub optimal: bool,
}

impl Route {
    fn failed(status: Status, labels: usize) -> Route {
        Route {
            status,
            nodes: vec![],
            services: vec![],
            formation: vec![],
            energy_j: vec![],
            travel_s: vec![],
            battery_j: vec![],
            start_battery_j: vec![],
            stops: vec![],
            total_time_s: f64::NAN,
            total_energy_j: f64::NAN,
            travel_time_s: f64::NAN,
            node_time_s: f64::NAN,
            labels,
            optimal: false,
        }
    }
}

// ----------------------------------------------------------------------------------- makespan

/// Longest-processing-time-first: jobs in descending order, each to the least-loaded pad (lowest
/// index on ties). Returns (makespan, pad per sorted job).
fn lpt(sorted: &[f64], pads: usize) -> (f64, Vec<usize>) {
    let mut loads = vec![0.0f64; pads];
    let mut assign = Vec::with_capacity(sorted.len());
    for &j in sorted {
        let mut p = 0;
        for q in 1..pads {
            if loads[q] < loads[p] {
                p = q;
            }
        }
        loads[p] += j;
        assign.push(p);
    }
    (loads.iter().fold(0.0f64, |a, &b| a.max(b)), assign)
}

struct Bb<'a> {
    jobs: &'a [f64],
    loads: Vec<f64>,
    assign: Vec<usize>,
    best: f64,
    best_assign: Vec<usize>,
    lower: f64,
}

impl Bb<'_> {
    fn dfs(&mut self, i: usize, cur_max: f64) {
        if self.best <= self.lower {
            return;
        }
        if i == self.jobs.len() {
            if cur_max < self.best {
                self.best = cur_max;
                self.best_assign.clone_from(&self.assign);
            }
            return;
        }
        let k = self.loads.len();
        for p in 0..k {
            // pads with equal load are interchangeable: try only the first of them
            if (0..p).any(|q| self.loads[q] == self.loads[p]) {
                continue;
            }
            let old = self.loads[p];
            let nl = old + self.jobs[i];
            if nl >= self.best {
                continue;
            }
            self.loads[p] = nl;
            self.assign[i] = p;
            self.dfs(i + 1, cur_max.max(nl));
            self.loads[p] = old;
        }
    }
}

/// The schedule of charge jobs `jobs` (s, one per drone, 0 = no charge) on `pads` identical pads:
/// (makespan, pad per job or -1, start per job or NaN, exact). Exact (branch and bound from the
/// LPT schedule) for up to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs; LPT beyond.
/// Each pad charges its drones in descending order of charge time.
pub fn schedule(jobs: &[f64], pads: usize) -> (f64, Vec<i32>, Vec<f64>, bool) {
    let mut order: Vec<usize> = (0..jobs.len()).filter(|&i| jobs[i] > 0.0).collect();
    // descending charge time, ties by drone index (stable)
    order.sort_by(|&a, &b| jobs[b].total_cmp(&jobs[a]));
    let sorted: Vec<f64> = order.iter().map(|&i| jobs[i]).collect();
    let mut pad = vec![-1i32; jobs.len()];
    let mut start = vec![f64::NAN; jobs.len()];
    let m = sorted.len();
    if m == 0 {
        return (0.0, pad, start, true);
    }
    let k = pads.max(1);
    let (span, assign, exact) = if k >= m {
        (sorted[0], (0..m).collect(), true)
    } else if k == 1 {
        let total = sorted.iter().fold(0.0, |a, &b| a + b);
        (total, vec![0; m], true)
    } else {
        let (l, a) = lpt(&sorted, k);
        if m > EXACT_MAKESPAN_MAX_JOBS {
            (l, a, false)
        } else {
            let total = sorted.iter().fold(0.0, |a, &b| a + b);
            let mut bb = Bb {
                jobs: &sorted,
                loads: vec![0.0; k],
                assign: vec![0; m],
                best: l,
                best_assign: a,
                lower: sorted[0].max(total / k as f64),
            };
            bb.dfs(0, 0.0);
            (bb.best, bb.best_assign, true)
        }
    };
    let mut loads = vec![0.0f64; k];
    for (j, &i) in order.iter().enumerate() {
        let p = assign[j];
        pad[i] = p as i32;
        start[i] = loads[p];
        loads[p] += sorted[j];
    }
    (span, pad, start, exact)
}

/// The node time only (s): the makespan of [`schedule`].
pub fn makespan(jobs: &[f64], pads: usize) -> f64 {
    schedule(jobs, pads).0
}

// ----------------------------------------------------------------------------------- composer

/// A network, its wind, stations, a swarm and a formation rule, prepared once for many queries.
#[derive(Debug, Clone)]
pub struct Composer {
    pub n_nodes: usize,
    pub n_drones: usize,
    pub n_services: usize,
    u: Vec<u32>,
    v: Vec<u32>,
    /// Forward CSR: services leaving each node, in service order.
    indptr: Vec<usize>,
    adj: Vec<u32>,
    /// Reverse CSR: services entering each node.
    rindptr: Vec<usize>,
    radj: Vec<u32>,
    /// Travel time per service (s).
    pub time_s: Vec<f64>,
    /// Per-drone energy per service (J), services x drones; NaN for unsafe wind.
    pub drone_j: Vec<f64>,
    /// Swarm energy per service (J); NaN for unsafe wind.
    pub energy_j: Vec<f64>,
    /// Formation per service; -1 for unsafe wind.
    pub formation: Vec<i8>,
    /// Safe wind.
    pub safe: Vec<bool>,
    /// Safe and flyable by every drone from a full battery (the only services the search uses).
    pub flyable: Vec<bool>,
    pads: Vec<u32>,
    power_w: Vec<f64>,
    /// Energy above the reserve at the start, `(b_i - r_i) C` (J).
    start_j: Vec<f64>,
    /// Energy above the reserve when full, `(1 - r_i) C` (J).
    full_j: Vec<f64>,
    /// Reserve `r_i C` (J), to report absolute battery levels.
    reserve_j: Vec<f64>,
    /// The formation Fixed chose (-1 when none / Adaptive).
    pub fixed_formation: i64,
    pub max_labels: usize,
    /// Use the stop-aware bounds of the station graph (`bounds.rs`; default true). Off, the
    /// search is the same exact search with the weaker bounds only (for cross-checks).
    pub stop_bounds: bool,
    /// Memory budget of the station graph in (station, node in reach) entries, about 20 bytes
    /// each (default [`DEFAULT_STATION_GRAPH_MAX_ENTRIES`]); over it the graph is not kept and
    /// the search runs with the other bounds (still exact, slower on multi-stop trips).
    pub station_graph_max_entries: usize,
    /// Per node and drone, the least energy that drone needs to reach any station (J).
    station_j: Vec<f64>,
    /// Largest charge power and pad count over the stations (for the lower bounds).
    max_power_w: f64,
    max_pads: usize,
    /// Lower-bound legs between stations, built on first use (see `bounds.rs`).
    station_graph: bounds::StationGraphCell,
}

fn check_len(
    arg: &'static str,
    len: usize,
    expected: usize,
    other: &'static str,
) -> Result<(), CoreError> {
    if len != expected {
        return Err(CoreError::LengthMismatch {
            arg,
            len,
            expected,
            other,
        });
    }
    Ok(())
}

fn csr(n_nodes: usize, keys: &[u32]) -> (Vec<usize>, Vec<u32>) {
    let mut indptr = vec![0usize; n_nodes + 1];
    for &k in keys {
        indptr[k as usize + 1] += 1;
    }
    for i in 0..n_nodes {
        indptr[i + 1] += indptr[i];
    }
    let mut fill = indptr.clone();
    let mut adj = vec![0u32; keys.len()];
    for (s, &k) in keys.iter().enumerate() {
        adj[fill[k as usize]] = s as u32;
        fill[k as usize] += 1;
    }
    (indptr, adj)
}

impl Composer {
    pub fn new(
        model: &EnergyModel,
        swarm: &Swarm,
        net: &Network,
        stations: &Stations,
        rule: FormationRule,
    ) -> Result<Composer, CoreError> {
        let ns = net.u.len();
        let nn = net.n_nodes;
        let n = model.n_drones;
        if nn >= NONE as usize || ns >= CHARGE as usize {
            return Err(bad_param(
                "skyway",
                "too many nodes or services (limit 2^32 - 2)",
            ));
        }
        check_len("v", net.v.len(), ns, "u")?;
        check_len("length_m", net.length_m.len(), ns, "u")?;
        check_len("wind_speed", net.wind_mps.len(), ns, "u")?;
        check_len("wind_dir", net.wind_dir.len(), ns, "u")?;
        check_len("stations.pads", stations.pads.len(), nn, "node_ids")?;
        check_len(
            "stations.charge_power_w",
            stations.power_w.len(),
            nn,
            "node_ids",
        )?;
        for (arg, a) in [("u", net.u), ("v", net.v)] {
            if let Some(i) = a.iter().position(|&x| x < 0 || x as usize >= nn) {
                return Err(bad_param(
                    format!("{arg}[{i}]"),
                    format!("= {}: node indices must be in 0..{nn}", a[i]),
                ));
            }
        }
        for (arg, a, rule) in [
            (
                "length_m",
                net.length_m,
                "lengths must be finite and >= 0 (m)",
            ),
            (
                "wind_speed",
                net.wind_mps,
                "wind speeds must be finite and >= 0 (m/s)",
            ),
        ] {
            if let Some(i) = a.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(CoreError::BadValue {
                    arg,
                    index: i,
                    value: a[i],
                    rule,
                });
            }
        }
        let nd = model.n_directions as i64;
        if let Some(i) = net.wind_dir.iter().position(|&c| c < 0 || c >= nd) {
            return Err(CoreError::BadCode {
                arg: "wind_dir",
                index: i,
                code: net.wind_dir[i],
                n: model.n_directions,
            });
        }
        for i in 0..nn {
            let k = stations.pads[i];
            if !(0..=1_000_000).contains(&k) {
                return Err(bad_param(
                    format!("stations.pads[{i}]"),
                    format!("= {k}: pads must be in 0..=1000000"),
                ));
            }
            let p = stations.power_w[i];
            if k > 0 && !(p.is_finite() && p > 0.0) {
                return Err(bad_param(
                    format!("stations.charge_power_w[{i}]"),
                    format!("= {p}: a station (pads > 0) needs a finite charge power > 0 (W)"),
                ));
            }
        }
        if let Some(f) = rule.fixed_formation {
            if f >= model.n_formations {
                return Err(bad_param(
                    "formation",
                    format!("index {f} out of range 0..{}", model.n_formations),
                ));
            }
        }
        let fixed = match rule.mode {
            Mode::Adaptive => None,
            Mode::Fixed => match rule.fixed_formation {
                Some(f) => Some(f as i64),
                None => {
                    let s = Services {
                        length_m: net.length_m,
                        wind_mps: net.wind_mps,
                        wind_dir: net.wind_dir,
                    };
                    Some(fixed_choice(model, &s, rule.objective).formation)
                }
            },
        };
        let cap = swarm.capacity_j();
        let full_j: Vec<f64> = (0..n).map(|i| (1.0 - swarm.reserve[i]) * cap).collect();
        let reserve_j: Vec<f64> = (0..n).map(|i| swarm.reserve[i] * cap).collect();
        let mut time_s = vec![0.0; ns];
        let mut drone_j = vec![f64::NAN; ns * n];
        let mut energy_j = vec![f64::NAN; ns];
        let mut formation = vec![-1i8; ns];
        let mut safe = vec![false; ns];
        let mut flyable = vec![false; ns];
        for k in 0..ns {
            let t = net.length_m[k] / model.speed_mps;
            time_s[k] = t;
            let w = net.wind_mps[k];
            if w >= UNSAFE_WIND_MPS {
                continue;
            }
            let f = match fixed {
                Some(f) if f < 0 => continue,
                Some(f) => f as usize,
                None => {
                    let d = net.wind_dir[k] as usize;
                    best_formation(model, rule.objective, d, t, model.wind_factor(w))
                }
            };
            let d = net.wind_dir[k] as usize;
            let s = model.wind_factor(w);
            safe[k] = true;
            formation[k] = f as i8;
            energy_j[k] = model.swarm_energy(f, d, t, s);
            let mut ok = true;
            for i in 0..n {
                let e = model.drone_energy(f, d, i, t, s);
                drone_j[k * n + i] = e;
                ok &= e <= full_j[i];
            }
            flyable[k] = ok;
        }
        let u: Vec<u32> = net.u.iter().map(|&x| x as u32).collect();
        let v: Vec<u32> = net.v.iter().map(|&x| x as u32).collect();
        let (indptr, adj) = csr(nn, &u);
        let (rindptr, radj) = csr(nn, &v);
        let mut c = Composer {
            n_nodes: nn,
            n_drones: n,
            n_services: ns,
            u,
            v,
            indptr,
            adj,
            rindptr,
            radj,
            time_s,
            drone_j,
            energy_j,
            formation,
            safe,
            flyable,
            pads: stations.pads.iter().map(|&k| k as u32).collect(),
            power_w: stations.power_w.to_vec(),
            start_j: model.available_j.clone(),
            full_j,
            reserve_j,
            fixed_formation: fixed.unwrap_or(-1),
            max_labels: DEFAULT_MAX_LABELS,
            stop_bounds: true,
            station_graph_max_entries: DEFAULT_STATION_GRAPH_MAX_ENTRIES,
            station_j: vec![],
            max_power_w: 0.0,
            max_pads: 0,
            station_graph: Default::default(),
        };
        // per drone, the least energy to reach any station (0 at a station)
        let zero: Vec<(usize, f64)> = (0..nn)
            .filter(|&x| c.is_station(x))
            .map(|x| (x, 0.0))
            .collect();
        let mut station_j = vec![f64::INFINITY; nn * n];
        for i in 0..n {
            let d = c.reverse_multi(&zero, |s| c.drone_j[s * n + i]);
            for x in 0..nn {
                station_j[x * n + i] = d[x];
            }
        }
        c.station_j = station_j;
        for x in 0..nn {
            if c.is_station(x) {
                c.max_power_w = c.max_power_w.max(c.power_w[x]);
                c.max_pads = c.max_pads.max(c.pads[x] as usize);
            }
        }
        Ok(c)
    }

    #[inline]
    fn e(&self, s: usize) -> &[f64] {
        &self.drone_j[s * self.n_drones..(s + 1) * self.n_drones]
    }

    #[inline]
    fn is_station(&self, node: usize) -> bool {
        self.pads[node] > 0
    }

    /// Charge jobs (s) of a battery vector at a station.
    fn jobs(&self, node: usize, battery: &[f64], out: &mut Vec<f64>) {
        out.clear();
        let p = self.power_w[node];
        out.extend(
            battery
                .iter()
                .zip(&self.full_j)
                .map(|(&b, &f)| if b < f { (f - b) / p } else { 0.0 }),
        );
    }

    fn node_time(&self, node: usize, battery: &[f64], buf: &mut Vec<f64>) -> f64 {
        self.jobs(node, battery, buf);
        makespan(buf, self.pads[node] as usize)
    }

    fn check_node(&self, arg: &str, node: usize) -> Result<(), CoreError> {
        if node >= self.n_nodes {
            return Err(bad_param(
                arg,
                format!("node index {node} out of range 0..{}", self.n_nodes),
            ));
        }
        Ok(())
    }

    /// Reverse Dijkstra over flyable services: `dist[x] = min over sources z (init[z] + path
    /// weight x -> z)`, the weight of service `s` being `w(s)`. `init` holds (node, start value).
    fn reverse_multi(&self, init: &[(usize, f64)], w: impl Fn(usize) -> f64) -> Vec<f64> {
        let mut sc = bounds::Scratch::new(self.n_nodes);
        self.reverse_limited(&mut sc, init, f64::INFINITY, w, |_| true);
        sc.dist
    }

    fn station_init(&self, value: &[f64]) -> Vec<(usize, f64)> {
        (0..self.n_nodes)
            .filter(|&x| self.is_station(x) && value[x].is_finite())
            .map(|x| (x, value[x]))
            .collect()
    }

    /// Whether `target` can be reached from `source` over services with safe wind.
    fn reachable(&self, source: usize, target: usize) -> bool {
        let mut seen = vec![false; self.n_nodes];
        let mut stack = vec![source];
        seen[source] = true;
        while let Some(x) = stack.pop() {
            if x == target {
                return true;
            }
            for &s in &self.adj[self.indptr[x]..self.indptr[x + 1]] {
                let s = s as usize;
                let y = self.v[s] as usize;
                if self.safe[s] && !seen[y] {
                    seen[y] = true;
                    stack.push(y);
                }
            }
        }
        false
    }

    fn failure(&self, source: usize, target: usize, labels: usize) -> Route {
        let st = if self.reachable(source, target) {
            Status::Battery
        } else {
            Status::Unreachable
        };
        Route::failed(st, labels)
    }

    /// One query with the given method.
    pub fn route(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        method: Method,
    ) -> Result<Route, CoreError> {
        self.check_node("source", source)?;
        self.check_node("target", target)?;
        Ok(self.run(source, target, objective, method))
    }

    fn run(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        method: Method,
    ) -> Route {
        let mut r = match method {
            Method::Exact => return self.exact(source, target, objective),
            Method::DijkstraThenCheck => self.dijkstra_then_check(source, target),
            Method::DijkstraNodeTime => self.dijkstra_node_time(source, target),
        };
        r.optimal = false;
        r
    }

    /// Many queries in parallel (rayon); each result is independent of the thread count.
    pub fn route_many(
        &self,
        pairs: &[(usize, usize)],
        objective: RouteObjective,
        method: Method,
    ) -> Result<Vec<Route>, CoreError> {
        for (k, &(s, t)) in pairs.iter().enumerate() {
            if s >= self.n_nodes || t >= self.n_nodes {
                return Err(bad_param(
                    format!("pairs[{k}]"),
                    format!("({s}, {t}): node indices must be in 0..{}", self.n_nodes),
                ));
            }
        }
        Ok(pairs
            .par_iter()
            .with_min_len(1)
            .map(|&(s, t)| self.run(s, t, objective, method))
            .collect())
    }

    // ------------------------------------------------------------------------------- exact

    fn exact(&self, source: usize, target: usize, objective: RouteObjective) -> Route {
        let n = self.n_drones;
        let tgt0 = [(target, 0.0)];
        let h_t = self.reverse_multi(&tgt0, |s| self.time_s[s]);
        if !h_t[source].is_finite() {
            return self.failure(source, target, 0);
        }
        // An incumbent: the better feasible baseline route bounds the optimum from above, so a
        // label whose lower bound exceeds it is pruned (sound), the search ends as soon as every
        // remaining key exceeds it (the incumbent is then optimal), and at the label cap the
        // incumbent is returned, marked not proven optimal.
        let primary = |r: &Route| match objective {
            RouteObjective::Time => r.total_time_s,
            RouteObjective::Energy => r.total_energy_j,
        };
        let mut incumbent = [
            self.dijkstra_then_check(source, target),
            self.dijkstra_node_time(source, target),
        ]
        .into_iter()
        .filter(|r| r.status == Status::Ok)
        .min_by(|a, b| primary(a).total_cmp(&primary(b)));
        // loose enough that a summation-order difference never prunes a route as good
        let ub = incumbent
            .as_ref()
            .map_or(f64::INFINITY, |r| primary(r) * (1.0 + 1e-9) + 1e-9);
        let h = Bounds {
            g_t: self.reverse_multi(&self.station_init(&h_t), |s| self.time_s[s]),
            h_e: match objective {
                RouteObjective::Time => vec![],
                RouteObjective::Energy => self.reverse_multi(&tgt0, |s| self.energy_j[s]),
            },
            g_e: vec![],
            target_j: {
                let mut d = vec![0.0; self.n_nodes * n];
                for i in 0..n {
                    let di = self.reverse_multi(&tgt0, |s| self.drone_j[s * n + i]);
                    for x in 0..self.n_nodes {
                        d[x * n + i] = di[x];
                    }
                }
                d
            },
            hs: vec![],
            stop: RefCell::new(vec![]),
            h_t,
        };
        // the stop-aware bounds of the station graph (time objective; bounds.rs and
        // docs/compose.md, "Bounds"); not used when the start battery could fly every drone's own
        // least-energy path to the target: the route rarely charges then, and the other bounds
        // stay admissible
        let must_charge =
            (0..n).any(|i| self.start_j[i] + 1e-9 * self.full_j[i] < h.target_j[source * n + i]);
        let h = match objective {
            RouteObjective::Time
                if self.stop_bounds
                    && self.max_pads > 0
                    && must_charge
                    && self.station_graph().enabled =>
            {
                let hs = self.station_bounds(&h.h_t, &h.target_j);
                let stop = RefCell::new(vec![[f64::NAN; 4]; self.n_nodes]);
                Bounds { hs, stop, ..h }
            }
            _ => h,
        };
        let h = match objective {
            RouteObjective::Time => h,
            RouteObjective::Energy => {
                let g_e = self.reverse_multi(&self.station_init(&h.h_e), |s| self.energy_j[s]);
                Bounds { g_e, ..h }
            }
        };
        let mut ar = Arena::new(n);
        let mut lists: Vec<Vec<Entry>> = vec![Vec::new(); self.n_nodes];
        let mut heap: BinaryHeap<Key2> = BinaryHeap::new();
        let key = |ar: &Arena, l: u32| -> Option<Key2> {
            let lab = &ar.labels[l as usize];
            self.lower_bound(
                &h,
                objective,
                lab.node as usize,
                lab.t,
                lab.e,
                ar.battery(l),
            )
            .map(|(a, b)| Key2(a, b, l))
        };
        let l0 = ar.push(source as u32, NONE, NONE, 0.0, 0.0, &self.start_j);
        lists[source].push(Entry::new(&ar, l0));
        match key(&ar, l0) {
            Some(k) => heap.push(k),
            None => return self.failure(source, target, 1),
        }
        let mut buf = Vec::with_capacity(n);
        let mut nb = vec![0.0; n];
        // The first target label popped is optimal in the primary criterion. Labels whose
        // primary key is within TIE_REL of it are still popped, and the target label with the
        // least secondary criterion among them wins: floating-point sums in a different order
        // must not decide a tie (an energy tie is typical: charging costs no energy).
        let mut found: Option<(u32, f64)> = None;
        while let Some(Key2(k0, _, l)) = heap.pop() {
            if let Some((f, bound)) = found {
                if k0 > bound {
                    return self.reconstruct(&ar, f);
                }
            } else if k0 > ub {
                if let Some(mut r) = incumbent.take() {
                    r.optimal = true; // every other completion costs more
                    r.labels = ar.labels.len();
                    return r;
                }
            }
            let lab = ar.labels[l as usize];
            if !lab.alive {
                continue;
            }
            let node = lab.node as usize;
            if node == target {
                let (p, q) = match objective {
                    RouteObjective::Time => (lab.t, lab.e),
                    RouteObjective::Energy => (lab.e, lab.t),
                };
                match found {
                    None => found = Some((l, p + TIE_REL * p.abs())),
                    Some((f, bound)) => {
                        let o = &ar.labels[f as usize];
                        let oq = match objective {
                            RouteObjective::Time => o.e,
                            RouteObjective::Energy => o.t,
                        };
                        if q < oq {
                            found = Some((l, bound));
                        }
                    }
                }
                continue;
            }
            if ar.labels.len() > self.max_labels {
                let labels = ar.labels.len();
                return match incumbent.take() {
                    Some(mut r) => {
                        r.optimal = false;
                        r.labels = labels;
                        r
                    }
                    None => Route::failed(Status::LabelLimit, labels),
                };
            }
            // charge to full at a station (never twice in a row)
            if self.is_station(node) && lab.via != CHARGE {
                let bat = ar.battery(l);
                if bat.iter().zip(&self.full_j).any(|(b, f)| b < f) {
                    let ct = self.node_time(node, bat, &mut buf);
                    let full = self.full_j.clone();
                    if self
                        .lower_bound(&h, objective, node, lab.t + ct, lab.e, &full)
                        .is_some_and(|(a, _)| a <= ub)
                    {
                        if let Some(c) = self.insert(
                            &mut ar,
                            &mut lists,
                            objective,
                            node,
                            l,
                            CHARGE,
                            lab.t + ct,
                            lab.e,
                            &full,
                        ) {
                            heap.extend(key(&ar, c));
                        }
                    }
                }
            }
            for &s in &self.adj[self.indptr[node]..self.indptr[node + 1]] {
                let su = s as usize;
                let y = self.v[su] as usize;
                if !self.flyable[su] || !h.h_t[y].is_finite() {
                    continue;
                }
                let e = self.e(su);
                let bat = ar.battery(l);
                let mut ok = true;
                for i in 0..n {
                    ok &= e[i] <= bat[i];
                    nb[i] = bat[i] - e[i];
                }
                if !ok {
                    continue;
                }
                let t = lab.t + self.time_s[su];
                let en = lab.e + self.energy_j[su];
                if !self
                    .lower_bound(&h, objective, y, t, en, &nb)
                    .is_some_and(|(a, _)| a <= ub)
                {
                    continue;
                }
                if let Some(c) = self.insert(&mut ar, &mut lists, objective, y, l, s, t, en, &nb) {
                    heap.extend(key(&ar, c));
                }
            }
        }
        if let Some((f, _)) = found {
            return self.reconstruct(&ar, f);
        }
        self.failure(source, target, ar.labels.len())
    }

    /// The A* key of a label: a lower bound on the (primary, secondary) cost of any completion
    /// to the target, or None when no completion exists (see docs/compose.md, "Bounds").
    ///
    /// If some drone cannot reach the target even on its own least-energy path
    /// (`battery_i < target_j[x][i]`), every completion charges: it must first reach a station
    /// (None if some drone cannot: `battery_i < station_j[x][i]`), arrives there with at most
    /// `battery_i - station_j[x][i]`, so each charge job is at least
    /// `J_i = (full_i - battery_i + station_j[x][i]) / P_max` and the node time at least
    /// `max(max_i J_i, sum_i J_i / k_max)`; and the travel is at least `g_t(x)`, the least travel
    /// time to the target through some station. Otherwise the bound is the least travel time
    /// `h_t(x)`. Energy: `g_e` / `h_e` likewise (charging costs no energy).
    #[inline]
    fn lower_bound(
        &self,
        h: &Bounds,
        objective: RouteObjective,
        x: usize,
        t: f64,
        e: f64,
        bat: &[f64],
    ) -> Option<(f64, f64)> {
        let n = self.n_drones;
        let tj = &h.target_j[x * n..(x + 1) * n];
        let eps = |i: usize| 1e-9 * self.full_j[i];
        let needs = (0..n).any(|i| bat[i] + eps(i) < tj[i]);
        let (bt, be) = if needs {
            let sj = &self.station_j[x * n..(x + 1) * n];
            if (0..n).any(|i| bat[i] + eps(i) < sj[i]) || !h.g_t[x].is_finite() {
                return None;
            }
            // (1) the first charge: each job at least J_i (see above)
            let mut jobs = [0.0f64; 16];
            let mut jvec: Vec<f64>;
            let jb: &mut [f64] = if n <= 16 {
                &mut jobs[..n]
            } else {
                jvec = vec![0.0; n];
                &mut jvec[..]
            };
            // (2) all charges together: drone i must take in at least its deficit
            //     d_i = target_j - battery_i over the stops, at most P_max per pad, so the node
            //     times sum to at least max(max_i d_i, sum_i d_i / k_max) / P_max (each stop's
            //     makespan is >= its largest job and >= the sum of its jobs / its pads)
            let mut dmax = 0.0f64;
            let mut dsum = 0.0;
            for i in 0..n {
                jb[i] = ((self.full_j[i] - bat[i] + sj[i] - eps(i)).max(0.0)) / self.max_power_w;
                let d = ((tj[i] - bat[i] - eps(i)).max(0.0)) / self.max_power_w;
                dmax = dmax.max(d);
                dsum += d;
            }
            let k = self.max_pads as f64;
            let first = makespan_lb(jb, self.max_pads);
            let mut bt = h.g_t[x] + first.max(dmax.max(dsum / k));
            // (3) the stop-aware bounds: a first stop S' in reach, then at least h_S(S'); at a
            //     station, at least h_S of a full departure there (bounds.rs)
            if !h.hs.is_empty() {
                let [hn, hr, hc, hc2] = {
                    let mut cache = h.stop.borrow_mut();
                    if cache[x][0].is_nan() {
                        cache[x] = self.node_stop_bounds(&h.hs, x);
                    }
                    cache[x]
                };
                if !hn.is_finite() {
                    return None;
                }
                // the label's own deficits (jb is free again: reuse it)
                for i in 0..n {
                    jb[i] = (self.full_j[i] - bat[i]).max(0.0);
                }
                let deficit: f64 = jb.iter().sum();
                let kp = self.max_pads as f64 * self.max_power_w;
                bt = bt
                    .max(hn)
                    .max(hr + first)
                    .max(hc + deficit / kp * (1.0 - 1e-10));
                if hc2.is_finite() {
                    // the ceil(n / k_max) smallest deficits
                    jb.sort_unstable_by(f64::total_cmp);
                    let c = n.div_ceil(self.max_pads.max(1));
                    let small: f64 = jb[..c].iter().sum();
                    bt = bt.max(hc2 + small / self.max_power_w * (1.0 - 1e-10));
                }
                if self.is_station(x) {
                    bt = bt.max(self.station_hs(&h.hs, x));
                }
            }
            let ge = if h.g_e.is_empty() { 0.0 } else { h.g_e[x] };
            (bt, ge)
        } else {
            (h.h_t[x], if h.h_e.is_empty() { 0.0 } else { h.h_e[x] })
        };
        Some(match objective {
            RouteObjective::Time => (t + bt, e),
            RouteObjective::Energy => (e + be, t + bt),
        })
    }

    /// Adds a label at `node` unless one there dominates it; removes those it dominates.
    #[allow(clippy::too_many_arguments)]
    fn insert(
        &self,
        ar: &mut Arena,
        lists: &mut [Vec<Entry>],
        objective: RouteObjective,
        node: usize,
        pred: u32,
        via: u32,
        t: f64,
        e: f64,
        bat: &[f64],
    ) -> Option<u32> {
        let list = &mut lists[node];
        let geq = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x >= y);
        let cost_le = |at: f64, ae: f64, bt: f64, be: f64| match objective {
            RouteObjective::Time => at <= bt,
            RouteObjective::Energy => ae <= be && at <= bt,
        };
        // the battery sum is a necessary condition for componentwise >= (rounding is monotone,
        // and every sum is taken in the same order), so it filters before the vector compare
        let sum: f64 = bat.iter().sum();
        for o in list.iter() {
            if o.sum >= sum && cost_le(o.t, o.e, t, e) && geq(ar.battery(o.id), bat) {
                return None;
            }
        }
        let mut k = 0;
        while k < list.len() {
            let o = list[k];
            if sum >= o.sum && cost_le(t, e, o.t, o.e) && geq(bat, ar.battery(o.id)) {
                ar.labels[o.id as usize].alive = false;
                list.swap_remove(k);
            } else {
                k += 1;
            }
        }
        let id = ar.push(node as u32, pred, via, t, e, bat);
        lists[node].push(Entry { t, e, sum, id });
        Some(id)
    }

    /// The route of the label chain ending in `last`.
    fn reconstruct(&self, ar: &Arena, last: u32) -> Route {
        let n = self.n_drones;
        let mut chain = vec![last];
        let mut l = last;
        while ar.labels[l as usize].pred != NONE {
            l = ar.labels[l as usize].pred;
            chain.push(l);
        }
        chain.reverse();
        let first = chain[0];
        let mut r = Route {
            status: Status::Ok,
            nodes: vec![ar.labels[first as usize].node as usize],
            services: vec![],
            formation: vec![],
            energy_j: vec![],
            travel_s: vec![],
            battery_j: vec![],
            start_battery_j: ar
                .battery(first)
                .iter()
                .zip(&self.reserve_j)
                .map(|(a, r)| a + r)
                .collect(),
            stops: vec![],
            total_time_s: ar.labels[last as usize].t,
            total_energy_j: ar.labels[last as usize].e,
            travel_time_s: 0.0,
            node_time_s: 0.0,
            labels: ar.labels.len(),
            optimal: true,
        };
        let mut buf = Vec::with_capacity(n);
        for w in chain.windows(2) {
            let (p, c) = (w[0], w[1]);
            let lab = &ar.labels[c as usize];
            if lab.via == CHARGE {
                let node = lab.node as usize;
                self.jobs(node, ar.battery(p), &mut buf);
                let (span, pad, start, exact) = schedule(&buf, self.pads[node] as usize);
                let longest = buf.iter().fold(0.0f64, |a, &b| a.max(b));
                r.stops.push(Stop {
                    position: r.nodes.len() - 1,
                    charge_s: longest,
                    wait_s: span - longest,
                    pad,
                    start_s: start,
                    job_s: buf.clone(),
                    exact,
                });
                r.node_time_s += span;
            } else {
                let s = lab.via as usize;
                r.nodes.push(lab.node as usize);
                r.services.push(s);
                r.formation.push(self.formation[s]);
                r.energy_j.push(self.energy_j[s]);
                r.travel_s.push(self.time_s[s]);
                r.travel_time_s += self.time_s[s];
                r.battery_j.extend(
                    ar.battery(c)
                        .iter()
                        .zip(&self.reserve_j)
                        .map(|(a, r)| a + r),
                );
            }
        }
        r
    }

    // ------------------------------------------------------------------------------- baselines

    /// Dijkstra on travel time over the services with safe wind (battery ignored), then the path
    /// is flown with charging only where needed (see [`Method::DijkstraThenCheck`]).
    fn dijkstra_then_check(&self, source: usize, target: usize) -> Route {
        let n = self.n_drones;
        // forward Dijkstra with predecessors; ties keep the first found
        let mut dist = vec![f64::INFINITY; self.n_nodes];
        let mut pred = vec![NONE; self.n_nodes];
        let mut heap = BinaryHeap::new();
        dist[source] = 0.0;
        heap.push(Key1(0.0, source as u32));
        while let Some(Key1(d, x)) = heap.pop() {
            let x = x as usize;
            if d > dist[x] {
                continue;
            }
            if x == target {
                break;
            }
            for &s in &self.adj[self.indptr[x]..self.indptr[x + 1]] {
                let s = s as usize;
                if !self.safe[s] {
                    continue;
                }
                let y = self.v[s] as usize;
                let nd = d + self.time_s[s];
                if nd < dist[y] {
                    dist[y] = nd;
                    pred[y] = s as u32;
                    heap.push(Key1(nd, y as u32));
                }
            }
        }
        if !dist[target].is_finite() {
            return Route::failed(Status::Unreachable, 0);
        }
        let mut path = vec![];
        let mut x = target;
        while x != source {
            let s = pred[x] as usize;
            path.push(s);
            x = self.u[s] as usize;
        }
        path.reverse();
        // fly it: at a station, charge when the energy to the next station (or the target) on
        // the path exceeds some drone's battery
        let mut ar = Arena::new(n);
        let mut l = ar.push(source as u32, NONE, NONE, 0.0, 0.0, &self.start_j);
        let mut buf = Vec::with_capacity(n);
        let mut need = vec![0.0; n];
        let mut nb = vec![0.0; n];
        for (k, &s) in path.iter().enumerate() {
            let node = self.u[s] as usize;
            if self.is_station(node) {
                need.iter_mut().for_each(|x| *x = 0.0);
                for &s2 in &path[k..] {
                    if !self.flyable[s2] {
                        break;
                    }
                    for (i, x) in need.iter_mut().enumerate() {
                        *x += self.e(s2)[i];
                    }
                    if self.is_station(self.v[s2] as usize) {
                        break;
                    }
                }
                let bat = ar.battery(l);
                if need.iter().zip(bat).any(|(x, b)| x > b)
                    && bat.iter().zip(&self.full_j).any(|(b, f)| b < f)
                {
                    let lab = ar.labels[l as usize];
                    let ct = self.node_time(node, bat, &mut buf);
                    let full = self.full_j.clone();
                    l = ar.push(node as u32, l, CHARGE, lab.t + ct, lab.e, &full);
                }
            }
            let lab = ar.labels[l as usize];
            if !self.flyable[s] {
                return Route::failed(Status::Battery, ar.labels.len());
            }
            let bat = ar.battery(l);
            let e = self.e(s);
            let mut ok = true;
            for i in 0..n {
                ok &= e[i] <= bat[i];
                nb[i] = bat[i] - e[i];
            }
            if !ok {
                return Route::failed(Status::Battery, ar.labels.len());
            }
            l = ar.push(
                self.v[s],
                l,
                s as u32,
                lab.t + self.time_s[s],
                lab.e + self.energy_j[s],
                &nb,
            );
        }
        self.reconstruct(&ar, l)
    }

    /// Dijkstra on travel time plus node time with one label per node (see
    /// [`Method::DijkstraNodeTime`]).
    fn dijkstra_node_time(&self, source: usize, target: usize) -> Route {
        let n = self.n_drones;
        let mut ar = Arena::new(n);
        let mut best = vec![NONE; self.n_nodes];
        let mut done = vec![false; self.n_nodes];
        let mut heap = BinaryHeap::new();
        let l0 = ar.push(source as u32, NONE, NONE, 0.0, 0.0, &self.start_j);
        best[source] = l0;
        heap.push(Key2(0.0, 0.0, l0));
        let mut buf = Vec::with_capacity(n);
        let mut nb = vec![0.0; n];
        while let Some(Key2(_, _, l)) = heap.pop() {
            let lab = ar.labels[l as usize];
            let x = lab.node as usize;
            if done[x] || best[x] != l {
                continue;
            }
            done[x] = true;
            if x == target {
                return self.reconstruct(&ar, l);
            }
            // the charged label at x, made when first needed
            let mut charged: Option<u32> = None;
            for &s in &self.adj[self.indptr[x]..self.indptr[x + 1]] {
                let su = s as usize;
                let y = self.v[su] as usize;
                if !self.flyable[su] || done[y] {
                    continue;
                }
                let e = self.e(su);
                let fits = |b: &[f64]| e.iter().zip(b).all(|(e, b)| e <= b);
                let from = if fits(ar.battery(l)) {
                    l
                } else if self.is_station(x) {
                    match charged {
                        Some(c) => c,
                        None => {
                            let ct = self.node_time(x, ar.battery(l), &mut buf);
                            let full = self.full_j.clone();
                            let c = ar.push(x as u32, l, CHARGE, lab.t + ct, lab.e, &full);
                            charged = Some(c);
                            c
                        }
                    }
                } else {
                    continue;
                };
                let fl = ar.labels[from as usize];
                let t = fl.t + self.time_s[su];
                let better = match best[y] {
                    NONE => true,
                    j => t < ar.labels[j as usize].t,
                };
                if better {
                    let bat = ar.battery(from);
                    for i in 0..n {
                        nb[i] = bat[i] - e[i];
                    }
                    let c = ar.push(y as u32, from, s, t, fl.e + self.energy_j[su], &nb);
                    best[y] = c;
                    heap.push(Key2(t, 0.0, c));
                }
            }
        }
        self.failure(source, target, ar.labels.len())
    }
}

// ----------------------------------------------------------------------------------- internals

/// Per-query lower bounds (see `Composer::lower_bound`).
struct Bounds {
    /// Least travel time to the target (s).
    h_t: Vec<f64>,
    /// Least travel time to the target through some station (s).
    g_t: Vec<f64>,
    /// Least swarm energy to the target, and through some station (J); empty for `Time`.
    h_e: Vec<f64>,
    g_e: Vec<f64>,
    /// Per node and drone: the least energy that drone needs to reach the target (J).
    target_j: Vec<f64>,
    /// The stop-aware bounds of `bounds.rs` (s): `h_S` per station index, and per node the four
    /// of `Composer::node_stop_bounds`, computed when first needed (NaN: not yet); both empty
    /// when not used (energy objective, no stations, or no charge needed from the start).
    hs: Vec<f64>,
    stop: RefCell<Vec<[f64; 4]>>,
}

/// A label in a node's dominance list, with what the dominance test reads first.
#[derive(Debug, Clone, Copy)]
struct Entry {
    t: f64,
    e: f64,
    /// Sum of the battery vector (J).
    sum: f64,
    id: u32,
}

impl Entry {
    fn new(ar: &Arena, id: u32) -> Entry {
        let l = &ar.labels[id as usize];
        Entry {
            t: l.t,
            e: l.e,
            sum: ar.battery(id).iter().sum(),
            id,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Label {
    node: u32,
    pred: u32,
    /// Service flown to get here, or CHARGE, or NONE for the start.
    via: u32,
    t: f64,
    e: f64,
    alive: bool,
}

struct Arena {
    n: usize,
    labels: Vec<Label>,
    battery: Vec<f64>,
}

impl Arena {
    fn new(n: usize) -> Arena {
        Arena {
            n,
            labels: Vec::new(),
            battery: Vec::new(),
        }
    }

    fn push(&mut self, node: u32, pred: u32, via: u32, t: f64, e: f64, bat: &[f64]) -> u32 {
        let id = self.labels.len() as u32;
        self.labels.push(Label {
            node,
            pred,
            via,
            t,
            e,
            alive: true,
        });
        self.battery.extend_from_slice(bat);
        id
    }

    #[inline]
    fn battery(&self, l: u32) -> &[f64] {
        let k = l as usize * self.n;
        &self.battery[k..k + self.n]
    }
}

/// Min-heap entry on one float key.
#[derive(Debug, Clone, Copy)]
struct Key1(f64, u32);

impl PartialEq for Key1 {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key1 {}
impl PartialOrd for Key1 {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key1 {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// Min-heap entry on two float keys (lexicographic), then the label id (older first).
#[derive(Debug, Clone, Copy)]
struct Key2(f64, f64, u32);

impl PartialEq for Key2 {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key2 {}
impl PartialOrd for Key2 {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key2 {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
            .then_with(|| o.1.total_cmp(&self.1))
            .then_with(|| o.2.cmp(&self.2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::tests::phantom3;
    use crate::formation::tests::paper_table;
    use crate::wind::Scaling;

    #[test]
    fn makespan_model_md_example() {
        let m = [60.0, 50.0, 40.0, 30.0, 20.0].map(|x| x * 60.0);
        assert_eq!(makespan(&m, 1), 200.0 * 60.0);
        assert_eq!(makespan(&m, 3), 70.0 * 60.0);
        assert_eq!(makespan(&m, 5), 60.0 * 60.0);
        assert_eq!(makespan(&m, 9), 60.0 * 60.0);
        // 2 pads: 100 / 100
        assert_eq!(makespan(&m, 2), 100.0 * 60.0);
    }

    #[test]
    fn makespan_beats_lpt_where_lpt_is_not_optimal() {
        // LPT gives 7+? classic: jobs 3,3,2,2,2 on 2 pads: LPT 7, optimum 6
        let jobs = [3.0, 3.0, 2.0, 2.0, 2.0];
        assert_eq!(lpt(&jobs, 2).0, 7.0);
        let (span, pad, start, exact) = schedule(&jobs, 2);
        assert_eq!(span, 6.0);
        assert!(exact);
        // every drone has a pad and no pad is over the makespan
        for p in 0..2 {
            let load: f64 = (0..5).filter(|&i| pad[i] == p).map(|i| jobs[i]).sum();
            assert!(load <= 6.0);
        }
        assert!(start.iter().all(|s| s.is_finite()));
    }

    /// Brute-force makespan: every assignment of jobs to pads.
    fn brute_makespan(jobs: &[f64], k: usize) -> f64 {
        let m = jobs.len();
        let mut best = f64::INFINITY;
        let total = k.pow(m as u32);
        for code in 0..total {
            let mut loads = vec![0.0; k];
            let mut c = code;
            for &j in jobs {
                loads[c % k] += j;
                c /= k;
            }
            best = best.min(loads.iter().cloned().fold(0.0, f64::max));
        }
        best
    }

    #[test]
    fn makespan_lower_bound_is_below_the_makespan() {
        let mut seed = 7u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut tight = 0;
        for _ in 0..2000 {
            let n = 1 + (rnd() % 8) as usize;
            let k = 1 + (rnd() % 4) as usize;
            let jobs: Vec<f64> = (0..n)
                .map(|_| {
                    if rnd() % 5 == 0 {
                        0.0
                    } else {
                        (rnd() % 1000) as f64 / 7.0
                    }
                })
                .collect();
            let lb = makespan_lb(&jobs, k);
            let m = brute_makespan(&jobs, k);
            assert!(
                lb <= m * (1.0 + 1e-12) + 1e-12,
                "{jobs:?} k={k}: {lb} > {m}"
            );
            tight += (lb >= m * (1.0 - 1e-12)) as usize;
        }
        // equal jobs: the pad with ceil(n/k) of them
        assert_eq!(makespan_lb(&[10.0; 5], 2), 30.0);
        assert_eq!(makespan_lb(&[10.0, 0.0, 10.0], 2), 10.0);
        assert!(tight > 1000, "{tight}");
    }

    #[test]
    fn makespan_is_exact_on_random_jobs() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..400 {
            let m = 1 + (rnd() % 7) as usize;
            let k = 1 + (rnd() % 5) as usize;
            let jobs: Vec<f64> = (0..m).map(|_| (rnd() % 50) as f64 + 1.0).collect();
            assert_eq!(
                makespan(&jobs, k),
                brute_makespan(&jobs, k),
                "{jobs:?} on {k}"
            );
        }
    }

    fn model() -> (EnergyModel, Swarm) {
        let s = phantom3();
        (
            EnergyModel::new(&paper_table(), &s, Scaling::Paper).unwrap(),
            s,
        )
    }

    struct Net {
        n: usize,
        u: Vec<i64>,
        v: Vec<i64>,
        l: Vec<f64>,
        w: Vec<f64>,
        d: Vec<i64>,
        pads: Vec<i64>,
        pw: Vec<f64>,
    }

    impl Net {
        fn composer(&self, mode: Mode) -> Composer {
            let (m, s) = model();
            Composer::new(
                &m,
                &s,
                &Network {
                    n_nodes: self.n,
                    u: &self.u,
                    v: &self.v,
                    length_m: &self.l,
                    wind_mps: &self.w,
                    wind_dir: &self.d,
                },
                &Stations {
                    pads: &self.pads,
                    power_w: &self.pw,
                },
                FormationRule {
                    mode,
                    objective: Objective::Energy,
                    fixed_formation: None,
                },
            )
            .unwrap()
        }
    }

    /// The stop-aware bounds change the search order, never the optimum: on random grids where
    /// trips need several stops, the exact search with them equals the one without them.
    #[test]
    fn stop_bounds_keep_the_optimum_on_multi_stop_grids() {
        let mut seed = 4242u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut compared = 0;
        let mut multi = 0;
        for case in 0..6 {
            let side = 8 + 2 * (case % 3);
            let n = side * side;
            let mut net = Net {
                n,
                u: vec![],
                v: vec![],
                l: vec![],
                w: vec![],
                d: vec![],
                pads: vec![0; n],
                pw: vec![f64::NAN; n],
            };
            for r in 0..side {
                for c in 0..side {
                    let a = r * side + c;
                    for b in [a + 1, a + side] {
                        if (b == a + 1 && c + 1 == side) || b >= n || rnd() % 10 == 0 {
                            continue;
                        }
                        let len = 600.0 + (rnd() % 900) as f64;
                        net.u.extend([a as i64, b as i64]);
                        net.v.extend([b as i64, a as i64]);
                        net.l.extend([len, len]);
                        for _ in 0..2 {
                            net.w.push((rnd() % 120) as f64 / 10.0);
                            net.d.push((rnd() % 3) as i64);
                        }
                    }
                }
            }
            for x in 0..n {
                if rnd() % 100 < 30 {
                    net.pads[x] = 1 + (rnd() % 3) as i64;
                    net.pw[x] = 60.0 + (rnd() % 100) as f64;
                }
            }
            let mode = if case % 2 == 0 {
                Mode::Adaptive
            } else {
                Mode::Fixed
            };
            let with = net.composer(mode);
            let mut without = with.clone();
            without.stop_bounds = false;
            for _ in 0..20 {
                let (a, b) = ((rnd() % n as u64) as usize, (rnd() % n as u64) as usize);
                let r1 = with
                    .route(a, b, RouteObjective::Time, Method::Exact)
                    .unwrap();
                let r2 = without
                    .route(a, b, RouteObjective::Time, Method::Exact)
                    .unwrap();
                assert_eq!(r1.status, r2.status, "case {case} {a}->{b}");
                if r1.status == Status::Ok {
                    assert!(r1.optimal && r2.optimal);
                    let (p, q) = (r1.total_time_s, r2.total_time_s);
                    assert!(
                        (p - q).abs() <= 1e-9 * q,
                        "case {case} {a}->{b}: {p} vs {q}"
                    );
                    compared += 1;
                    multi += (r1.stops.len() >= 2) as usize;
                }
            }
        }
        assert!(compared >= 80, "{compared}");
        assert!(multi >= 20, "{multi}");
    }

    /// A line 0 - 1 - 2 - 3 with both directions; 3 km per segment in calm air.
    fn line() -> Net {
        let mut u = vec![];
        let mut v = vec![];
        for k in 0..3 {
            u.extend([k, k + 1]);
            v.extend([k + 1, k]);
        }
        Net {
            n: 4,
            u,
            v,
            l: vec![3000.0; 6],
            w: vec![0.0; 6],
            d: vec![0; 6],
            pads: vec![0, 0, 2, 0],
            pw: vec![f64::NAN, f64::NAN, 100.0, f64::NAN],
        }
    }

    #[test]
    fn trivial_and_direct_routes() {
        let c = line().composer(Mode::Adaptive);
        let r = c.route(1, 1, RouteObjective::Time, Method::Exact).unwrap();
        assert_eq!(r.status, Status::Ok);
        assert_eq!(r.nodes, vec![1]);
        assert_eq!(r.total_time_s, 0.0);
        let r = c.route(0, 1, RouteObjective::Time, Method::Exact).unwrap();
        assert_eq!(r.nodes, vec![0, 1]);
        assert!((r.total_time_s - 3000.0 / 15.6).abs() < 1e-9);
        assert!(r.stops.is_empty());
    }

    #[test]
    fn charges_when_needed_and_reports_the_node_time() {
        let mut net = line();
        net.w = vec![9.35; 6]; // Beaufort 5: ~1400 W per drone, one battery ~ 170 s
        net.l = vec![800.0; 6]; // 51 s per segment: two segments fit, three do not
        let c = net.composer(Mode::Adaptive);
        let r = c.route(0, 3, RouteObjective::Time, Method::Exact).unwrap();
        assert_eq!(r.status, Status::Ok, "{r:?}");
        assert_eq!(r.nodes, vec![0, 1, 2, 3]);
        assert_eq!(r.stops.len(), 1);
        assert_eq!(r.stops[0].position, 2);
        // 5 drones on 2 pads: node time = optimal makespan of their charge jobs
        let s = &r.stops[0];
        let span = makespan(&s.job_s, 2);
        assert!((s.charge_s + s.wait_s - span).abs() < 1e-9);
        assert!((r.total_time_s - (r.travel_time_s + span)).abs() < 1e-6);
        // without the station: battery
        net.pads = vec![0; 4];
        let c = net.composer(Mode::Adaptive);
        let r = c.route(0, 3, RouteObjective::Time, Method::Exact).unwrap();
        assert_eq!(r.status, Status::Battery);
        // unsafe wind on the middle segment: unreachable
        let mut net = line();
        net.w[2] = 13.8;
        net.w[3] = 14.0;
        let c = net.composer(Mode::Adaptive);
        let r = c.route(0, 3, RouteObjective::Time, Method::Exact).unwrap();
        assert_eq!(r.status, Status::Unreachable);
    }

    #[test]
    fn detour_to_a_charger_and_back() {
        // star: 0 - 1 - 2 on the way, a charger at 3 hanging off 1
        let edges = [(0, 1, 1200.0), (1, 2, 1200.0), (1, 3, 300.0)];
        let mut u = vec![];
        let mut v = vec![];
        let mut l = vec![];
        for (a, b, len) in edges {
            u.extend([a, b]);
            v.extend([b, a]);
            l.extend([len, len]);
        }
        let mut net = Net {
            n: 4,
            u,
            v,
            l,
            w: vec![9.35; 6],
            d: vec![0; 6],
            pads: vec![0, 0, 0, 5],
            pw: vec![f64::NAN, f64::NAN, f64::NAN, 100.0],
        };
        let c = net.composer(Mode::Adaptive);
        let r = c.route(0, 2, RouteObjective::Time, Method::Exact).unwrap();
        assert_eq!(r.status, Status::Ok, "{r:?}");
        assert_eq!(r.nodes, vec![0, 1, 3, 1, 2]);
        // the energy objective needs the same detour (it is the only way)
        let r2 = c
            .route(0, 2, RouteObjective::Energy, Method::Exact)
            .unwrap();
        assert_eq!(r2.nodes, vec![0, 1, 3, 1, 2]);
        // the baselines fail: Dijkstra's path 0-1-2 has no station
        let b = c
            .route(0, 2, RouteObjective::Time, Method::DijkstraThenCheck)
            .unwrap();
        assert_eq!(b.status, Status::Battery);
        net.pads[3] = 0;
        let c = net.composer(Mode::Adaptive);
        assert_eq!(
            c.route(0, 2, RouteObjective::Time, Method::Exact)
                .unwrap()
                .status,
            Status::Battery
        );
    }

    #[test]
    fn batch_equals_single_and_rejects_bad_nodes() {
        let c = line().composer(Mode::Fixed);
        let pairs: Vec<(usize, usize)> = (0..4).flat_map(|a| (0..4).map(move |b| (a, b))).collect();
        let many = c
            .route_many(&pairs, RouteObjective::Time, Method::Exact)
            .unwrap();
        for (k, &(a, b)) in pairs.iter().enumerate() {
            assert_eq!(
                many[k],
                c.route(a, b, RouteObjective::Time, Method::Exact).unwrap()
            );
        }
        let e = c
            .route(0, 9, RouteObjective::Time, Method::Exact)
            .unwrap_err();
        assert!(e.to_string().starts_with("target"), "{e}");
        let e = c
            .route_many(&[(0, 1), (7, 0)], RouteObjective::Time, Method::Exact)
            .unwrap_err();
        assert!(e.to_string().starts_with("pairs[1]"), "{e}");
    }

    #[test]
    fn rejects_station_without_power() {
        let mut net = line();
        net.pw[2] = f64::NAN;
        let (m, s) = model();
        let e = Composer::new(
            &m,
            &s,
            &Network {
                n_nodes: net.n,
                u: &net.u,
                v: &net.v,
                length_m: &net.l,
                wind_mps: &net.w,
                wind_dir: &net.d,
            },
            &Stations {
                pads: &net.pads,
                power_w: &net.pw,
            },
            FormationRule {
                mode: Mode::Adaptive,
                objective: Objective::Energy,
                fixed_formation: None,
            },
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("stations.charge_power_w[2]"),
            "{e}"
        );
    }

    // ------------------------------------------------------------------ brute force in Rust

    /// All walks made of simple paths between distinct stops (stations where the swarm charges),
    /// as docs/compose.md argues suffices; returns the best (primary, secondary).
    fn brute(c: &Composer, src: usize, tgt: usize, obj: RouteObjective) -> Option<(f64, f64)> {
        let stations: Vec<usize> = (0..c.n_nodes).filter(|&x| c.is_station(x)).collect();
        let mut best: Option<(f64, f64)> = None;
        let better = |t: f64, e: f64, best: &mut Option<(f64, f64)>| {
            let key = match obj {
                RouteObjective::Time => (t, e),
                RouteObjective::Energy => (e, t),
            };
            if best.is_none_or(|b| key.0 < b.0 || (key.0 == b.0 && key.1 < b.1)) {
                *best = Some(key);
            }
        };
        // dfs over (node, battery, t, e, visited-in-segment, used stations)
        #[allow(clippy::too_many_arguments)]
        fn dfs(
            c: &Composer,
            x: usize,
            tgt: usize,
            bat: Vec<f64>,
            t: f64,
            e: f64,
            seg: &mut Vec<bool>,
            used: &mut Vec<bool>,
            stations: &[usize],
            found: &mut dyn FnMut(f64, f64),
        ) {
            if x == tgt {
                found(t, e);
                return;
            }
            // stop here and charge
            if c.is_station(x) && !used[x] {
                let mut buf = vec![];
                let ct = c.node_time(x, &bat, &mut buf);
                used[x] = true;
                let mut seg2 = vec![false; c.n_nodes];
                seg2[x] = true;
                dfs(
                    c,
                    x,
                    tgt,
                    c.full_j.clone(),
                    t + ct,
                    e,
                    &mut seg2,
                    used,
                    stations,
                    &mut *found,
                );
                used[x] = false;
            }
            for &s in &c.adj[c.indptr[x]..c.indptr[x + 1]] {
                let s = s as usize;
                let y = c.v[s] as usize;
                if !c.safe[s] || seg[y] {
                    continue;
                }
                let en = c.e(s);
                if en.iter().zip(&bat).any(|(a, b)| a > b) {
                    continue;
                }
                let nb: Vec<f64> = bat.iter().zip(en).map(|(b, a)| b - a).collect();
                seg[y] = true;
                dfs(
                    c,
                    y,
                    tgt,
                    nb,
                    t + c.time_s[s],
                    e + c.energy_j[s],
                    seg,
                    used,
                    stations,
                    found,
                );
                seg[y] = false;
            }
        }
        let mut seg = vec![false; c.n_nodes];
        seg[src] = true;
        let mut used = vec![false; c.n_nodes];
        let mut found = |t: f64, e: f64| better(t, e, &mut best);
        dfs(
            c,
            src,
            tgt,
            c.start_j.clone(),
            0.0,
            0.0,
            &mut seg,
            &mut used,
            &stations,
            &mut found,
        );
        best
    }

    #[test]
    fn exact_equals_brute_force_on_random_graphs() {
        let mut seed = 99u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut checked = 0;
        let mut with_stops = 0;
        for case in 0..300 {
            let n = 3 + (rnd() % 4) as usize;
            let mut u = vec![];
            let mut v = vec![];
            let mut l = vec![];
            let mut w = vec![];
            let mut d = vec![];
            for a in 0..n {
                for b in a + 1..n {
                    if rnd() % 100 < 55 {
                        let len = 200.0 + (rnd() % 1500) as f64;
                        u.extend([a as i64, b as i64]);
                        v.extend([b as i64, a as i64]);
                        l.extend([len, len]);
                        for _ in 0..2 {
                            w.push((rnd() % 140) as f64 / 10.0);
                            d.push((rnd() % 3) as i64);
                        }
                    }
                }
            }
            let pads: Vec<i64> = (0..n)
                .map(|_| {
                    if rnd() % 100 < 40 {
                        1 + (rnd() % 5) as i64
                    } else {
                        0
                    }
                })
                .collect();
            let pw: Vec<f64> = pads
                .iter()
                .map(|&k| {
                    if k > 0 {
                        50.0 + (rnd() % 200) as f64
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            let mut s = phantom3();
            for i in 0..5 {
                s.battery_level[i] = 0.3 + (rnd() % 70) as f64 / 100.0;
                s.reserve[i] = if rnd() % 2 == 0 {
                    0.0
                } else {
                    0.1 * s.battery_level[i]
                };
            }
            let m = EnergyModel::new(&paper_table(), &s, Scaling::Paper).unwrap();
            let mode = if case % 2 == 0 {
                Mode::Adaptive
            } else {
                Mode::Fixed
            };
            let c = Composer::new(
                &m,
                &s,
                &Network {
                    n_nodes: n,
                    u: &u,
                    v: &v,
                    length_m: &l,
                    wind_mps: &w,
                    wind_dir: &d,
                },
                &Stations {
                    pads: &pads,
                    power_w: &pw,
                },
                FormationRule {
                    mode,
                    objective: Objective::Energy,
                    fixed_formation: None,
                },
            )
            .unwrap();
            let src = (rnd() % n as u64) as usize;
            let tgt = (rnd() % n as u64) as usize;
            for obj in [RouteObjective::Time, RouteObjective::Energy] {
                let r = c.route(src, tgt, obj, Method::Exact).unwrap();
                let b = brute(&c, src, tgt, obj);
                match b {
                    None => assert_ne!(r.status, Status::Ok, "case {case}: {r:?}"),
                    Some((p, q)) => {
                        assert_eq!(r.status, Status::Ok, "case {case} {obj:?}: brute {p} {q}");
                        let (rp, rq) = match obj {
                            RouteObjective::Time => (r.total_time_s, r.total_energy_j),
                            RouteObjective::Energy => (r.total_energy_j, r.total_time_s),
                        };
                        assert!(
                            (rp - p).abs() <= 1e-9 * p.abs().max(1.0),
                            "case {case} {obj:?}: {rp} vs {p}"
                        );
                        if obj == RouteObjective::Energy {
                            assert!(
                                rq <= q + 1e-9 * q.abs().max(1.0),
                                "case {case}: time {rq} vs {q}"
                            );
                        }
                        checked += 1;
                        with_stops += (!r.stops.is_empty()) as usize;
                    }
                }
            }
        }
        assert!(checked > 200, "{checked}");
        assert!(with_stops > 20, "{with_stops}");
    }
}

//! The answer to a query ([`Route`], [`Stop`], [`Status`]) and its reconstruction from a label
//! chain.

use super::labels::{Arena, CHARGE, NONE};
use super::network::Composer;
use super::schedule::schedule_with_limit;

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
    /// The search ran out of its time limit (`Limits::time_limit_s`) before it knew a route.
    TimeLimit = 4,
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
    /// Whether the node time is the proven optimal makespan (false only beyond 8 charging
    /// drones, when the branch and bound ran out of its node budget).
    pub exact: bool,
    /// A lower bound of the optimal makespan of these jobs (s): the node time itself when
    /// `exact`; the gap bounds how much node time the stop may waste.
    pub lower_bound_s: f64,
}

/// The answer to one query. Two routes are equal when their answers are: every field but the
/// wall-clock `elapsed_s`, with NaN lower bounds equal.
#[derive(Debug, Clone)]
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
    /// With rotation in flight (`Assignment::Best`): the position each drone flies on each hop,
    /// hops x drones, row-major (`assignment[k * n + i] = sigma_k(i)`); empty for `Fixed`.
    pub assignment: Vec<u8>,
    pub stops: Vec<Stop>,
    pub total_time_s: f64,
    pub total_energy_j: f64,
    pub travel_time_s: f64,
    /// Sum of node times (charge + wait) over the stops (s).
    pub node_time_s: f64,
    /// Time spent reassigning positions in flight (s): the rotation cost times the number of
    /// hops flown with another assignment than the hop before, without a stop between them
    /// (`Options::with_rotation_s`); 0 without.
    pub rotation_time_s: f64,
    /// Labels created by the search (a measure of its work).
    pub labels: usize,
    /// The exact search proved this route optimal. False for the baselines, for the exact
    /// search when it reached its label cap and returned the best route it knew (a baseline's),
    /// and whenever a stop's node time is not proven optimal (`Stop::exact` false).
    pub optimal: bool,
    /// A proven lower bound of the optimum in the query's objective (s for time, J for energy):
    /// the route's own value when it is proven optimal, lower when the search stopped at its
    /// label cap or time limit or ran with `epsilon > 0`. NaN for the baselines and without a
    /// route. (Node times beyond 8 charging drones are LPT schedules; the bound is relative to
    /// them.)
    pub lower_bound: f64,
    /// Wall-clock time of the query (s), from [`Composer::route`] on: the per-request latency.
    pub elapsed_s: f64,
}

impl PartialEq for Route {
    fn eq(&self, o: &Self) -> bool {
        let same = |a: f64, b: f64| a == b || (a.is_nan() && b.is_nan());
        self.status == o.status
            && self.nodes == o.nodes
            && self.services == o.services
            && self.formation == o.formation
            && self.energy_j == o.energy_j
            && self.travel_s == o.travel_s
            && self.battery_j == o.battery_j
            && self.start_battery_j == o.start_battery_j
            && self.assignment == o.assignment
            && self.stops == o.stops
            && same(self.total_time_s, o.total_time_s)
            && same(self.total_energy_j, o.total_energy_j)
            && same(self.travel_time_s, o.travel_time_s)
            && same(self.node_time_s, o.node_time_s)
            && same(self.rotation_time_s, o.rotation_time_s)
            && self.labels == o.labels
            && self.optimal == o.optimal
            && same(self.lower_bound, o.lower_bound)
    }
}

impl Route {
    pub(super) fn failed(status: Status, labels: usize) -> Route {
        Route {
            status,
            nodes: vec![],
            services: vec![],
            formation: vec![],
            energy_j: vec![],
            travel_s: vec![],
            battery_j: vec![],
            start_battery_j: vec![],
            assignment: vec![],
            stops: vec![],
            total_time_s: f64::NAN,
            total_energy_j: f64::NAN,
            travel_time_s: f64::NAN,
            node_time_s: f64::NAN,
            rotation_time_s: f64::NAN,
            labels,
            optimal: false,
            lower_bound: f64::NAN,
            elapsed_s: 0.0,
        }
    }

    /// The route's value in `objective`: its total time (s) or total energy (J).
    pub fn value(&self, objective: super::RouteObjective) -> f64 {
        match objective {
            super::RouteObjective::Time => self.total_time_s,
            super::RouteObjective::Energy => self.total_energy_j,
        }
    }

    /// The relative gap `(value - lower_bound) / value` in the objective (0: proven optimal;
    /// NaN without a bound).
    pub fn gap(&self, value: f64) -> f64 {
        if value > 0.0 {
            ((value - self.lower_bound) / value).max(0.0)
        } else if value == self.lower_bound {
            0.0
        } else {
            f64::NAN
        }
    }
}

impl Composer {
    /// The route of the label chain ending in `last`.
    pub(super) fn reconstruct(&self, ar: &Arena, last: u32) -> Route {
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
            assignment: vec![],
            stops: vec![],
            total_time_s: ar.labels[last as usize].t,
            total_energy_j: ar.labels[last as usize].e,
            travel_time_s: 0.0,
            node_time_s: 0.0,
            rotation_time_s: 0.0,
            labels: ar.labels.len(),
            optimal: true,
            lower_bound: f64::NAN,
            elapsed_s: 0.0,
        };
        let mut buf = Vec::with_capacity(n);
        // the assignment of the hop before (None: the start, or just after a stop)
        let mut before: Option<&[u8]> = None;
        let rot_s = self.options.rotation_s();
        for w in chain.windows(2) {
            let (p, c) = (w[0], w[1]);
            let lab = &ar.labels[c as usize];
            if lab.via == CHARGE {
                let node = lab.node as usize;
                self.jobs(node, ar.battery(p), &mut buf);
                let sc = schedule_with_limit(&buf, self.pads[node] as usize, self.makespan_limit);
                let span = sc.makespan_s;
                let longest = buf.iter().fold(0.0f64, |a, &b| a.max(b));
                r.stops.push(Stop {
                    position: r.nodes.len() - 1,
                    charge_s: longest,
                    wait_s: span - longest,
                    pad: sc.pad,
                    start_s: sc.start_s,
                    job_s: buf.clone(),
                    exact: sc.exact,
                    lower_bound_s: sc.lower_bound_s,
                });
                r.optimal &= sc.exact;
                r.node_time_s += span;
                before = None;
            } else {
                // a flight through a chain (`pendant.rs`) stored one label at its end: its
                // services before the last, with the batteries after each (the same sums)
                let mut s = lab.via as usize;
                if self.v[s] != lab.node {
                    buf.clear();
                    buf.extend_from_slice(ar.battery(p));
                    while self.v[s] != lab.node {
                        for (b, e) in buf.iter_mut().zip(self.e(s)) {
                            *b -= e;
                        }
                        self.push_hop(&mut r, s);
                        if self.rot.is_some() {
                            r.assignment.extend(0..n as u8);
                        }
                        r.battery_j
                            .extend(buf.iter().zip(&self.reserve_j).map(|(a, r)| a + r));
                        s = self.chain[s] as usize;
                    }
                }
                self.push_hop(&mut r, s);
                if self.rot.is_some() {
                    match ar.sigma(c) {
                        Some(sg) => {
                            if before.is_some_and(|b| b != sg) && rot_s > 0.0 {
                                r.rotation_time_s += rot_s;
                            }
                            before = Some(sg);
                            r.assignment.extend_from_slice(sg)
                        }
                        None => r.assignment.extend(0..n as u8),
                    }
                }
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
}

impl Composer {
    /// Appends the flight of service `s` to `r` (node, service, formation, energy, time).
    fn push_hop(&self, r: &mut Route, s: usize) {
        r.nodes.push(self.v[s] as usize);
        r.services.push(s);
        r.formation.push(self.formation[s]);
        r.energy_j.push(self.energy_j[s]);
        r.travel_s.push(self.time_s[s]);
        r.travel_time_s += self.time_s[s];
    }
}

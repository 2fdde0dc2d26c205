//! The exact search: multi-criteria label setting in A* order over (node, battery vector), with
//! an incumbent from the baselines, and the per-label lower bound (`docs/compose.md`, "Bounds").

use std::cell::{OnceCell, RefCell};
use std::time::Instant;

use super::bounds::TargetLanes;
use super::labels::{Arena, Key2, Lists, QuadHeap, Step, CHARGE, FREE, FREE_CODE, NONE};
use super::network::Composer;
use super::options::{Limits, RouteObjective};
use super::rotation::Actions;
use super::route::{Route, Status};
use super::TIE_REL;
use crate::error::Cancel;

/// Pops of the exact search between two looks at its cancel token.
const CANCEL_EVERY: usize = 1024;

/// The epsilons of the warm start's weighted searches, in turn (see `exact_search_limited`).
const WARM_EPSILON: &[f64] = &[0.02];

/// Per-query lower bounds (see `Composer::lower_bound`), borrowed from the [`TargetBounds`] of
/// the query's target.
#[derive(Clone, Copy)]
pub(super) struct Bounds<'a> {
    /// Least travel time to the target (s).
    pub(super) h_t: &'a [f64],
    /// The least `h_t` of a station (s): a walk through a station from `x` takes at least
    /// `g_t(x) = max(h_t(x), station_t(x) + g_min)` (`Composer::g_t`).
    pub(super) g_min: f64,
    /// Least swarm energy to the target, and through some station (J); empty for `Time`.
    pub(super) h_e: &'a [f64],
    pub(super) g_e: &'a [f64],
    /// Per node and drone: the least energy that drone needs to reach the target (J), up to a
    /// full battery (INF beyond: more than a full battery).
    pub(super) target_j: &'a [f64],
    /// The stop-aware bounds of `bounds.rs` (s): `h_S` per station index, and per node the four
    /// of `Composer::node_stop_bounds`, computed when first needed (NaN: not yet); `hs` is empty
    /// when not used (energy objective, no stations, or no charge needed from the start).
    pub(super) hs: &'a [f64],
    pub(super) stop: &'a RefCell<Vec<[f64; 4]>>,
    /// The weight of the bound in the key (`1 + epsilon`; 1 for the exact search).
    pub(super) weight: f64,
    /// The Lagrangian lanes of the target (`lagrange.rs`, `L` per node); empty when not used
    /// (the energy objective, rotation).
    pub(super) lag: &'a [f64],
    /// With rotation: per node and `k = 1..=n`, a lower bound of the energy any `k` drones
    /// together spend to reach the target (J), `subset_j[x * n + k - 1]`: on each service at least
    /// `t (the k least base powers + s(w) the k cheapest positions)`, whatever the assignment
    /// (`Rotation::subset_weight`). The `k` drones with the least battery must cover it, which
    /// the per-drone bounds miss when each assumes its cheapest position (`k = n` is the
    /// swarm's energy, the same under every assignment); empty without rotation.
    pub(super) subset_j: &'a [f64],
}

/// `h_S` per station, and the per-node cache of `Composer::node_stop_bounds` over it.
type StopBounds = (Vec<f64>, RefCell<Vec<[f64; 4]>>);

/// The bounds of the exact search that depend on the target (and the objective) alone,
/// computed when a query first needs them and shared by every query to the same target: the
/// requests of a batch are grouped by target (`Composer::route_many_limited`), so a target's
/// reverse Dijkstras run once per batch, not once per request. The answers are the same as
/// with bounds of its own per request: the values are the same.
pub(super) struct TargetBounds {
    pub(super) target: usize,
    pub(super) objective: RouteObjective,
    /// `h_t` and `target_j`, always computed first (`Composer::target_lanes`;
    /// `h_t` decides whether the target is reachable at all).
    pub(super) h_t: Vec<f64>,
    pub(super) target_j: Vec<f64>,
    /// `h_e`, `g_e`, `subset_j`: on the first query that can reach the target.
    pub(super) rest: OnceCell<[Vec<f64>; 3]>,
    /// The least `h_t` of a station (s; INF when none reaches the target).
    pub(super) g_min: f64,
    /// The Lagrangian lanes (`TargetLanes::lag`; empty unless the objective is time).
    pub(super) lag: Vec<f64>,
    /// `h_S` per station and the per-node cache of the stop-aware bounds: on the first query
    /// that uses them (one that must charge, objective `time`, with the station graph).
    pub(super) stops: OnceCell<StopBounds>,
    /// Shared by the queries that do not use the stop-aware bounds (never read then).
    pub(super) no_stops: RefCell<Vec<[f64; 4]>>,
}

impl TargetBounds {
    /// The bounds of `target` for the requests from `sources` (the target's searches derive the
    /// values inside the pendant trees only on their chains: `Composer::target_lanes`).
    pub(super) fn new(
        c: &Composer,
        target: usize,
        objective: RouteObjective,
        sources: &[usize],
    ) -> TargetBounds {
        let lag = objective == RouteObjective::Time && !c.lag_lanes.is_empty();
        let TargetLanes { h_t, target_j, lag } = c.target_lanes(target, lag, sources);
        let g_min = (0..c.n_nodes)
            .filter(|&x| c.is_station(x))
            .fold(f64::INFINITY, |a, x| a.min(h_t[x]));
        TargetBounds {
            target,
            objective,
            h_t,
            target_j,
            rest: OnceCell::new(),
            g_min,
            lag,
            stops: OnceCell::new(),
            no_stops: RefCell::new(vec![]),
        }
    }

    pub(super) fn rest(&self, c: &Composer) -> &[Vec<f64>; 3] {
        self.rest
            .get_or_init(|| c.target_rest(self.target, self.objective))
    }
}

impl Composer {
    /// The exact search; a trivial request (`source == target`) is the empty route at once
    /// (the same route the search gives: one label, optimal), with no Dijkstra run. When
    /// `cancel` is set meanwhile the result is meaningless (the caller discards it).
    pub(super) fn exact(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        limits: &Limits,
        cancel: &Cancel,
    ) -> Route {
        if source == target {
            let mut ar = Arena::new(self.n_drones);
            let l0 = ar.push(source as u32, NONE, NONE, 0.0, 0.0, &self.start_j);
            let mut r = self.reconstruct(&ar, l0);
            r.lower_bound = 0.0;
            return r;
        }
        let tb = TargetBounds::new(self, target, objective, &[source]);
        self.exact_search_limited(source, &tb, limits, cancel)
    }

    /// The full exact search (no shortcut for trivial requests).
    #[cfg(test)]
    pub(super) fn exact_search(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        cancel: &Cancel,
    ) -> Route {
        let tb = TargetBounds::new(self, target, objective, &[source]);
        self.exact_search_limited(source, &tb, &Limits::default(), cancel)
    }

    /// The search with its [`Limits`]: labels in order of `cost + w * bound` (`w = 1 +
    /// epsilon`), stopped at the label cap, the time limit or `cancel`. Every route it returns
    /// carries a proven lower bound of the optimum (`Route::lower_bound`): no completion of an
    /// open label costs less than its key divided by `w`, a pruned label's none less than the
    /// incumbent's value divided by `w`, and a dominated label's are matched by its dominator's.
    pub(super) fn exact_search_limited(
        &self,
        source: usize,
        tb: &TargetBounds,
        limits: &Limits,
        cancel: &Cancel,
    ) -> Route {
        let started = Instant::now();
        let (target, objective) = (tb.target, tb.objective);
        let weight = 1.0 + limits.epsilon();
        let n = self.n_drones;
        let h_t = &tb.h_t[..];
        if !h_t[source].is_finite() {
            return self.failure(source, target, 0);
        }
        // An incumbent: the better feasible baseline route bounds the optimum from above, so a
        // label whose lower bound exceeds it is pruned (sound), the search ends as soon as every
        // remaining key exceeds it (the incumbent is then optimal), and at the label cap the
        // incumbent is returned, marked not proven optimal.
        let primary = |r: &Route| r.value(objective);
        let [h_e, g_e, subset_j] = tb.rest(self);
        let target_j = &tb.target_j;
        let h = Bounds {
            lag: &tb.lag,
            h_t,
            g_min: tb.g_min,
            h_e,
            g_e,
            target_j,
            hs: &[],
            stop: &tb.no_stops,
            weight,
            subset_j,
        };
        let must_charge = (0..n)
            .any(|i| self.start_j[i] + 1e-9 * self.full_j[i] < h.target_j[source * n + i])
            || self.subset_deficit(&h, source, &self.start_j).0;
        let use_stops = objective == RouteObjective::Time
            && self.stop_bounds
            && self.max_pads > 0
            && must_charge
            && match self.station_graph_with(cancel) {
                Ok(g) => g.enabled,
                Err(_) => return Route::failed(Status::LabelLimit, 0),
            };
        // exact legs on the paths the source's stop-aware bound leans on (legs.rs), with their
        // own h_S; else the target's h_S, shared by its requests
        let refined: Option<StopBounds> =
            if use_stops && self.rot.is_none() && self.options.exact_legs() > 0 {
                // (at most a quarter of a time limit)
                let until = limits
                    .time_limit_s()
                    .map(|s| started + std::time::Duration::from_secs_f64(s / 4.0));
                self.refined_station_bounds(
                    (source, target),
                    (h.h_t, h.target_j, h.lag),
                    (cancel, until),
                )
                .map(|(hs, _)| (hs, RefCell::new(vec![[f64::NAN; 4]; self.n_nodes])))
            } else {
                None
            };
        let mut h = h;
        if let Some((hs, stop)) = &refined {
            h.hs = hs;
            h.stop = stop;
        } else if use_stops {
            let (hs, stop) = tb.stops.get_or_init(|| {
                let hs = self.station_bounds(h.h_t, h.target_j);
                (hs, RefCell::new(vec![[f64::NAN; 4]; self.n_nodes]))
            });
            h.hs = hs;
            h.stop = stop;
        }
        // The baselines' incumbent is computed up front for the requests that must charge (the
        // hard ones, where its pruning pays) without exact legs, and for the rotating searches;
        // for the others only when the search stops early (label cap, time limit), to return it
        // then: their search rarely creates a label it would prune, and the baselines' two
        // Dijkstras were a fifth of such a request's time (Copenhagen). With exact legs the warm
        // start's incumbent prunes as much (Porto: 0.6 % more labels, 8-19 % less time).
        let lazy = (!must_charge || refined.is_some()) && self.rot.is_none();
        let mut incumbent = if lazy {
            None
        } else {
            self.baseline_incumbent(source, target, objective)
        };
        // A warm start for the hard requests (those that must charge, with the stop-aware
        // bounds): a weighted search first finds a route within (1 + WARM_EPSILON) of the
        // optimum, in a fraction of the labels; as the incumbent it prunes every label of the
        // exact search whose key exceeds it, where the baselines' routes (often several times
        // the optimum) prune little. The answer is the exact search's, so it is unchanged.
        let mut warm_labels = 0;
        if weight == 1.0 && !h.hs.is_empty() && self.options.warm_start() {
            for &eps in WARM_EPSILON {
                h.weight = 1.0 + eps;
                let cap = (self.options.max_labels() / 4).max(1);
                let r = self.search_loop(
                    source,
                    target,
                    objective,
                    &h,
                    incumbent.clone(),
                    (Actions::Identity, cap, false),
                    limits,
                    started,
                    cancel,
                );
                warm_labels += r.labels;
                if r.status == Status::Ok
                    && incumbent.as_ref().is_none_or(|i| primary(&r) < primary(i))
                {
                    incumbent = Some(r);
                }
            }
            h.weight = 1.0;
        }
        let cap = self.options.max_labels();
        let mut r = self.search_loop(
            source,
            target,
            objective,
            &h,
            incumbent,
            (Actions::Identity, cap, lazy),
            limits,
            started,
            cancel,
        );
        r.labels += warm_labels;
        if self.rot.is_some() {
            return self.rotate(source, target, objective, &h, r, limits, started, cancel);
        }
        r
    }
}

impl Composer {
    /// The target's bounds after `h_t` and `target_j` (see [`Bounds`]): `[h_e, g_e, subset_j]`
    /// (the first two empty for `Time`, the last without rotation).
    pub(super) fn target_rest(&self, target: usize, objective: RouteObjective) -> [Vec<f64>; 3] {
        let n = self.n_drones;
        let tgt0 = [(target, 0.0)];
        let (h_e, g_e) = match objective {
            RouteObjective::Time => (vec![], vec![]),
            RouteObjective::Energy => {
                let h_e = self.reverse_multi(&tgt0, |r| self.rev.energy[r]);
                let g_e = self.reverse_multi(&self.station_init(&h_e), |r| self.rev.energy[r]);
                (h_e, g_e)
            }
        };
        let subset_j = match &self.rot {
            None => vec![],
            Some(rot) => {
                let mut d = vec![f64::INFINITY; self.n_nodes * n];
                for k in 1..=n {
                    let w = |r: usize| {
                        rot.subset_weight(
                            self.rev.svc[r] as usize,
                            k,
                            &self.time_s,
                            &self.formation,
                        )
                    };
                    for (x, v) in self.reverse_multi(&tgt0, w).into_iter().enumerate() {
                        d[x * n + k - 1] = v;
                    }
                }
                d
            }
        };
        [h_e, g_e, subset_j]
    }
}

impl Composer {
    /// The better feasible route of the two baselines (by the objective), if any.
    fn baseline_incumbent(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
    ) -> Option<Route> {
        [
            self.dijkstra_then_check(source, target),
            self.dijkstra_node_time(source, target),
        ]
        .into_iter()
        .filter(|r| r.status == Status::Ok)
        .min_by(|a, b| a.value(objective).total_cmp(&b.value(objective)))
    }
}

/// The label-setting loop itself.
impl Composer {
    /// The label-setting loop of [`Composer::exact_search_limited`] over the bounds `h` (whose
    /// `weight` orders the keys), with `incumbent` the best route known and `cap` the label cap.
    #[allow(clippy::too_many_arguments)]
    fn search_loop(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        h: &Bounds,
        mut incumbent: Option<Route>,
        (actions, cap, lazy): (Actions, usize, bool),
        limits: &Limits,
        started: Instant,
        cancel: &Cancel,
    ) -> Route {
        let n = self.n_drones;
        let weight = h.weight;
        // a rotating search (rotation.rs): labels carry their assignment, alike drones are one
        // state, and the search ends at the first target label or as soon as the incumbent is
        // within the tie tolerance of the least open key (every assignment variant of an
        // optimal route has the same key: settling those ties would enumerate them)
        let rotating = actions != Actions::Identity;
        // the rotation cost (s), charged when the assignment changes between two services flown
        // without landing (docs/compose.md); the labels the swarm takes off from in any
        // assignment at no cost (the start, a charge) carry FREE
        let rot_s = if rotating {
            self.options.rotation_s()
        } else {
            0.0
        };
        let costly = rot_s > 0.0;
        let free = vec![FREE; n];
        let mut prev: Vec<u8> = Vec::with_capacity(n);
        // assignments packed in a code, when equal codes are equal assignments of the same
        // drones (no relabelling of alike drones in the dominance test); else one code per label
        let packed = costly && n <= 8 && !self.rot.as_ref().is_some_and(|r| r.has_alike());
        // the dominance code of a label flown with `sigma` (labels.rs, `Step::code`); only the
        // search over every assignment needs the exact test: the bottleneck phases' dominance
        // is a heuristic over their action sets anyway (their routes are incumbents)
        let exact_codes = costly && actions == Actions::All;
        let code_of = |sigma: &[u8], id: usize| -> u64 {
            if !exact_codes {
                0
            } else if sigma[0] == FREE {
                FREE_CODE
            } else if packed {
                sigma.iter().fold(0u64, |c, &p| c << 8 | p as u64)
            } else {
                1 << 62 | id as u64
            }
        };
        // the stripped nodes of the pendant trees this request may enter, and where its flights
        // through chains stop (pendant.rs); the fixed assignment's search flies no U-turn and
        // flies chains in one step (the rotating phases neither; an empty `pendant` turns all
        // three off, for cross-checks)
        let reach = self.reach(source, target);
        let plain = actions == Actions::Identity && !self.pendant.is_empty();
        let chains = plain && !self.chain.is_empty();
        let mut canon_buf: Vec<f64> = Vec::with_capacity(n);
        let mut sigmas: Vec<u8> = Vec::new();
        let mut outs: Vec<f64> = Vec::new();
        let mut margin: Vec<f64> = Vec::with_capacity(n);
        let primary = |r: &Route| r.value(objective);
        // loose enough that a summation-order difference never prunes a route as good
        let ub = incumbent
            .as_ref()
            .map_or(f64::INFINITY, |r| primary(r) * (1.0 + 1e-9) + 1e-9);
        let mut ar = Arena::new(n);
        let mut lists = Lists::new(
            self.n_nodes,
            self.full_j.iter().fold(0.0, |a: f64, &b| a.max(b)),
        );
        let mut heap: QuadHeap<Key2> = QuadHeap::new();
        let key = |ar: &Arena, l: u32| -> Option<Key2> {
            let lab = &ar.labels[l as usize];
            self.lower_bound(h, objective, lab.node as usize, lab.t, lab.e, ar.battery(l))
                .map(|(a, b)| Key2(a, b, l))
        };
        let l0 = ar.push(source as u32, NONE, NONE, 0.0, 0.0, &self.start_j);
        match (&self.rot, rotating) {
            (Some(rot), true) => {
                ar.sigma.extend_from_slice(&free);
                let dom = rot.canon(&self.start_j, &mut canon_buf).to_vec();
                lists.push_start(&ar, l0, Some(&dom), code_of(&free, 0));
            }
            _ => lists.push_start(&ar, l0, None, 0),
        }
        match key(&ar, l0) {
            Some(k) => heap.push(k),
            None => return self.failure(source, target, 1),
        }
        let mut buf = Vec::with_capacity(n);
        let mut nb = vec![0.0; n];
        let mut cur: Vec<f64> = Vec::with_capacity(n);
        // The first target label popped is optimal in the primary criterion. Labels whose
        // primary key is within TIE_REL of it are still popped, and the target label with the
        // least secondary criterion among them wins: floating-point sums in a different order
        // must not decide a tie (an energy tie is typical: charging costs no energy).
        let mut found: Option<(u32, f64)> = None;
        let mut pops = 0usize;
        // The proven lower bound when the search stops with `k0` the least open key: no open
        // label's completion costs less than k0 / w, and a pruned label (weighted key above the
        // incumbent's value) none less than that value / w. Exact (w = 1): min(k0, incumbent).
        let proven = |k0: f64, r: &Route| k0.min(primary(r)) / weight;
        // A found target label: the best route (within (1 + epsilon) of the optimum: its key is
        // its cost, and an open label on an optimal route has a key of at most w times that).
        let finish = |ar: &Arena, f: u32| {
            let mut r = self.reconstruct(ar, f);
            let v = primary(&r);
            r.lower_bound = if weight == 1.0 { v } else { v / weight };
            r.optimal &= weight == 1.0;
            r
        };
        // Stopped early (label cap, time limit): the incumbent with its proven bound, or no route.
        // (`lazy`: no incumbent was given, the baselines' is computed now)
        let stopped =
            |ar: &Arena, k0: f64, inc: Option<Route>, status: Status| match inc.or_else(|| {
                lazy.then(|| self.baseline_incumbent(source, target, objective))
                    .flatten()
            }) {
                Some(mut r) => {
                    r.lower_bound = proven(k0, &r);
                    r.optimal = false;
                    r.labels = ar.labels.len();
                    r
                }
                None => Route::failed(status, ar.labels.len()),
            };
        while let Some(Key2(k0, _, l)) = heap.pop() {
            pops += 1;
            // the next label to pop is in cache by the time this one is expanded
            if let Some(&Key2(_, _, next)) = heap.peek() {
                ar.prefetch(next);
            }
            if pops.is_multiple_of(CANCEL_EVERY) {
                if cancel.is_cancelled() {
                    return Route::failed(Status::LabelLimit, ar.labels.len());
                }
                if limits
                    .time_limit_s()
                    .is_some_and(|lim| started.elapsed().as_secs_f64() >= lim)
                {
                    if let Some((f, _)) = found {
                        return finish(&ar, f);
                    }
                    return stopped(&ar, k0, incumbent.take(), Status::TimeLimit);
                }
            }
            if let Some((f, bound)) = found {
                if k0 > bound {
                    return finish(&ar, f);
                }
            } else if k0 > ub
                || (rotating
                    && incumbent
                        .as_ref()
                        .is_some_and(|r| k0 * (1.0 + TIE_REL) >= primary(r)))
            {
                if let Some(mut r) = incumbent.take() {
                    // every other completion costs more (proven when its stops' node times are);
                    // a rotating search's stop within the tie tolerance proves the value itself
                    // (ties count as equal)
                    r.lower_bound = if rotating && weight == 1.0 && k0 <= primary(&r) {
                        primary(&r)
                    } else {
                        proven(k0, &r)
                    };
                    r.optimal = weight == 1.0 && r.stops.iter().all(|s| s.exact);
                    r.labels = ar.labels.len();
                    return r;
                }
            }
            let lab = ar.labels[l as usize];
            if !lab.alive {
                continue;
            }
            let node = lab.node as usize;
            if node == target && rotating {
                return finish(&ar, l);
            }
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
            if ar.labels.len() > cap {
                if let Some((f, _)) = found {
                    return finish(&ar, f);
                }
                return stopped(&ar, k0, incumbent.take(), Status::LabelLimit);
            }
            // charge to full at a station (never twice in a row)
            if self.is_station(node) && lab.via != CHARGE {
                let bat = ar.battery(l);
                if bat.iter().zip(&self.full_j).any(|(b, f)| b < f) {
                    let ct = self.node_time(node, bat, &mut buf);
                    let full = &self.full_j[..];
                    if self
                        .lower_bound(h, objective, node, lab.t + ct, lab.e, full)
                        .is_some_and(|(a, _)| a <= ub)
                    {
                        let step = match (&self.rot, rotating) {
                            (Some(rot), true) => Step {
                                dom: Some(rot.canon(full, &mut canon_buf)),
                                sigma: Some(&free),
                                code: code_of(&free, 0),
                            },
                            _ => Step::default(),
                        };
                        if let Some(c) = self.insert(
                            &mut ar,
                            &mut lists,
                            objective,
                            node,
                            l,
                            CHARGE,
                            lab.t + ct,
                            lab.e,
                            full,
                            step,
                        ) {
                            heap.extend(key(&ar, c));
                        }
                    }
                }
            }
            // the popped label's battery, copied into a buffer kept across pops (the arena grows
            // as its successors are inserted)
            cur.clear();
            cur.extend_from_slice(ar.battery(l));
            // the assignment the swarm flies on arrival (FREE: any, at no cost)
            prev.clear();
            if costly {
                prev.extend_from_slice(ar.sigma(l).unwrap_or(&free));
            }
            let rotates = |sigma: &[u8]| costly && prev[0] != FREE && sigma != &prev[..];
            // no U-turn right after a flight (pendant.rs): flying straight back to the node it
            // came from is a closed excursion with no charge, never needed
            let back = match lab.via {
                NONE | CHARGE => NONE,
                _ if !plain => NONE,
                s => self.u[self.last_service(s, node) as usize],
            };
            for &s in &self.adj[self.indptr[node]..self.indptr[node + 1]] {
                let su = s as usize;
                let mut y = self.v[su] as usize;
                if !h.h_t[y].is_finite() || self.pruned(y, &reach.keep) || y as u32 == back {
                    continue;
                }
                let mut t0 = lab.t + self.time_s[su];
                let mut en = lab.e + self.energy_j[su];
                // the successors' batteries (and assignments) in `outs` (`sigmas`), n each
                sigmas.clear();
                outs.clear();
                match (actions, &self.rot) {
                    (Actions::Identity, _) | (_, None) => {
                        if !self.flyable[su] {
                            continue;
                        }
                        let e = self.e(su);
                        let mut ok = true;
                        for i in 0..n {
                            ok &= e[i] <= cur[i];
                            nb[i] = cur[i] - e[i];
                        }
                        // on through a chain to its end (pendant.rs): service by service, in
                        // the order of the labels it stands for, so the sums are theirs
                        let mut next = if chains { self.chain[su] } else { NONE };
                        // (a ring of chain nodes holds the source or the target, a stop; the
                        // count only guards against looping)
                        let mut steps = 0;
                        while ok && next != NONE && !reach.stops.contains(&(y as u32)) {
                            steps += 1;
                            if steps > self.n_nodes {
                                ok = false;
                                break;
                            }
                            let sn = next as usize;
                            if !self.flyable[sn] {
                                ok = false;
                                break;
                            }
                            let e = self.e(sn);
                            for i in 0..n {
                                ok &= e[i] <= nb[i];
                                nb[i] -= e[i];
                            }
                            t0 += self.time_s[sn];
                            en += self.energy_j[sn];
                            y = self.v[sn] as usize;
                            next = self.chain[sn];
                        }
                        if !ok || !h.h_t[y].is_finite() {
                            continue;
                        }
                        outs.extend_from_slice(&nb);
                    }
                    (Actions::Bottleneck | Actions::Lookahead | Actions::Sticky, Some(rot)) => {
                        if !rot.flyable[su] {
                            continue;
                        }
                        sigmas.resize(n, 0);
                        let (t_s, fm) = (&self.time_s[..], &self.formation[..]);
                        // sticky: keep the assignment when it fits
                        let kept = actions == Actions::Sticky
                            && prev.first().is_some_and(|&p| p != FREE)
                            && rot.fly(su, (t_s, fm), &prev, &cur, &mut nb);
                        if kept {
                            sigmas.copy_from_slice(&prev);
                        } else {
                            // look-ahead: each drone's margin towards the target first
                            let ahead = actions != Actions::Bottleneck && {
                                margin.clear();
                                margin.extend((0..n).map(|i| {
                                    cur[i]
                                        - h.target_j[y * n + i].min(self.full_j[i] * (1.0 + 1e-9))
                                }));
                                rot.bottleneck_by(su, t_s, fm, &margin, &cur, &mut sigmas, &mut nb)
                            };
                            if !ahead && !rot.bottleneck(su, t_s, fm, &cur, &mut sigmas, &mut nb) {
                                continue;
                            }
                        }
                        outs.extend_from_slice(&nb);
                    }
                    (Actions::All, Some(rot)) => {
                        if !rot.flyable[su] {
                            continue;
                        }
                        rot.all(
                            su,
                            &self.time_s,
                            &self.formation,
                            &cur,
                            !costly,
                            &mut sigmas,
                            &mut outs,
                        );
                    }
                }
                for (j, nb) in outs.chunks_exact(n).enumerate() {
                    let sg = sigmas.get(j * n..(j + 1) * n);
                    let t = if sg.is_some_and(rotates) {
                        t0 + rot_s
                    } else {
                        t0
                    };
                    if !self
                        .lower_bound(h, objective, y, t, en, nb)
                        .is_some_and(|(a, _)| a <= ub)
                    {
                        continue;
                    }
                    let step = match (&self.rot, rotating) {
                        (Some(rot), true) => Step {
                            dom: Some(rot.canon(nb, &mut canon_buf)),
                            sigma: sg,
                            code: sg.map_or(0, |sg| code_of(sg, ar.labels.len())),
                        },
                        _ => Step::default(),
                    };
                    if let Some(c) =
                        self.insert(&mut ar, &mut lists, objective, y, l, s, t, en, nb, step)
                    {
                        heap.extend(key(&ar, c));
                    }
                }
            }
        }
        if let Some((f, _)) = found {
            return finish(&ar, f);
        }
        if let Some(mut r) = incumbent.take() {
            // only with epsilon > 0: every label left was pruned by its weighted key, so no
            // completion costs less than the incumbent's value over w
            r.lower_bound = primary(&r) / weight;
            r.optimal = false;
            r.labels = ar.labels.len();
            return r;
        }
        self.failure(source, target, ar.labels.len())
    }
}

/// Rotation in flight: the phases after the fixed assignment's search.
impl Composer {
    /// With `Assignment::Best` (docs/compose.md, "Rotation in flight"): `fixed` is the fixed
    /// assignment's route from the search over `h` (or its failure). Then the searches under the
    /// look-ahead and the plain bottleneck rotations, each with the best route so far as its
    /// incumbent; then, unless the source's lower bound (valid under every assignment) already
    /// proves the best route, the search over every assignment within `rotation_max_labels`,
    /// which proves the optimum (within `1 + epsilon` with a weight) or returns the incumbent
    /// with its proven bound. The answer is never worse than `fixed`.
    #[allow(clippy::too_many_arguments)]
    fn rotate(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        h: &Bounds,
        fixed: Route,
        limits: &Limits,
        started: Instant,
        cancel: &Cancel,
    ) -> Route {
        let primary = |r: &Route| r.value(objective);
        // the source's key (over the weight, with epsilon): a lower bound of every route under
        // every assignment
        let lb0 = self
            .lower_bound(h, objective, source, 0.0, 0.0, &self.start_j)
            .map_or(f64::INFINITY, |k| k.0 / h.weight);
        let mut labels = fixed.labels;
        let mut best = (fixed.status == Status::Ok).then(|| fixed.clone());
        let proven = |r: &Route| primary(r) <= lb0 * (1.0 + TIE_REL);
        let done = |mut r: Route, labels: usize| {
            r.labels = labels;
            if proven(&r) {
                // within the tie tolerance of the source's bound: the value is the optimum
                r.lower_bound = primary(&r);
                r.optimal = r.stops.iter().all(|s| s.exact);
            }
            r
        };
        if best.as_ref().is_some_and(proven) || cancel.is_cancelled() {
            return done(best.unwrap_or(fixed), labels);
        }
        let mut g = fixed.clone();
        // with a rotation cost, first the phase that reassigns only when it must
        let sticky = (self.options.rotation_s() > 0.0).then_some(Actions::Sticky);
        for actions in sticky
            .into_iter()
            .chain([Actions::Lookahead, Actions::Bottleneck])
        {
            g = self.search_loop(
                source,
                target,
                objective,
                h,
                best.clone(),
                (actions, self.options.max_labels(), false),
                limits,
                started,
                cancel,
            );
            labels += g.labels;
            if g.status == Status::Ok && best.as_ref().is_none_or(|b| primary(&g) < primary(b)) {
                best = Some(g.clone());
            }
            if best.as_ref().is_some_and(proven) {
                break;
            }
        }
        // the phases' own claims hold only over their action sets: not proven yet
        if let Some(b) = best.as_mut() {
            b.optimal = false;
            b.lower_bound = lb0.min(primary(b));
        }
        if best.as_ref().is_some_and(proven) {
            return done(best.unwrap(), labels);
        }
        let budget = self.options.rotation_max_labels();
        if self.n_drones > super::ROTATION_ALL_MAX_DRONES || budget == 0 {
            return match best {
                Some(b) => done(b, labels),
                None => Route::failed(g.status, labels),
            };
        }
        let mut a = self.search_loop(
            source,
            target,
            objective,
            h,
            best,
            (Actions::All, budget, false),
            limits,
            started,
            cancel,
        );
        a.labels += labels;
        a
    }
}

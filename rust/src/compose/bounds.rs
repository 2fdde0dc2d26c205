//! Lower bounds that count the stops: a graph of the stations with lower-bound leg costs
//! (`docs/compose.md`, "Bounds").
//!
//! Charging resets the swarm to full batteries, so the cost of any route after a stop at station
//! `S` is a chain of legs `S -> S' -> ... -> target`, each a walk from full batteries without
//! charging. For every station `S'` and every node `x` from which a leg could reach it, the
//! **station graph** holds a lower bound of that leg's cost (arrival at `S'` and the charge
//! there), computed once per composer by reverse searches from each station:
//!
//! * drone `i` spends at least `E_i(x, S')`, its own least energy from `x` to `S'` (Dijkstra on
//!   that drone's energy); a leg is only possible when `E_i(x, S') <= full_i` for every drone;
//! * the travel time is at least `tau(x, S')`, the least travel time over the nodes from which
//!   every drone could reach `S'` on a full battery (every node of a feasible leg is one);
//! * the node time at `S'` is at least [`makespan_lb`] of the jobs `E_i(x, S') / P_S'` on the
//!   pads of `S'` (the makespan is monotone in the jobs);
//! * travel plus node time is at least the least `sum_s (t_s + e_s / (k P))` over a path
//!   (`comb`), and the least `sum_s (t_s + S_c(e_s) / P)` (`comb2`, `S_c`: the `ceil(n / k)`
//!   smallest drone energies), both linear along a path (see `region`).
//!
//! Per query, a reverse Dijkstra over the station-to-station entries from the target (a station
//! can end the trip when every drone could reach the target on its own least-energy path) gives
//! `h_S(S)`: a lower bound of the rest of the trip from a full departure at `S` that knows how
//! many stops the trip needs. A label at node `x` that must still charge then costs at least
//! `min_S' (leg bound (x, S') + h_S(S'))` over the stations in reach of `x`.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering as AtomicOrdering};
use std::sync::{Mutex, OnceLock};

use rayon::prelude::*;

use super::contract::Contracted;
use super::labels::NONE;
use super::legs::{Forward, StationOut};
use super::network::Composer;
use super::network::Reverse;
use super::radix::{node_key, relax_lanes, BinaryNodeHeap, NodeQueue, RadixHeap};
use super::region::{LocalGraph, Region};
use crate::error::{Cancel, CoreError};

/// The travel time shares the Lagrangian lanes' search when at least this fraction
/// (`NUM / DENOM`) of the nodes the target's searches enter are in range of every drone
/// ([`Composer::target_lanes`]). Measured: on Copenhagen 95 % of them are in range on average
/// (every target at least half), where sharing is 0-7 % faster; on Porto 4.7 % (none half),
/// where sharing made the batch about 18 % slower.
const SHARED_SEARCH_NUM: usize = 1;
const SHARED_SEARCH_DENOM: usize = 2;

/// A lower bound on the optimal makespan of `jobs` (s) on `pads` identical pads, cheap enough to
/// evaluate per label: the largest job; the total over the pads; the `k`-th plus `(k+1)`-th
/// largest (two of the `k+1` largest share a pad); and the sum of the `ceil(m / k)` smallest of
/// the `m` non-zero jobs (some pad takes at least that many). Never above [`makespan`](super::makespan).
pub fn makespan_lb(jobs: &[f64], pads: usize) -> f64 {
    let k = pads.max(1);
    let mut buf = [0.0f64; 16];
    let mut v: Vec<f64>;
    let nz: &mut [f64] = if jobs.len() <= buf.len() {
        let mut m = 0;
        for &j in jobs {
            if j > 0.0 {
                buf[m] = j;
                m += 1;
            }
        }
        &mut buf[..m]
    } else {
        v = jobs.iter().copied().filter(|&j| j > 0.0).collect();
        &mut v[..]
    };
    let m = nz.len();
    if m == 0 {
        return 0.0;
    }
    nz.sort_unstable_by(|a, b| b.total_cmp(a)); // descending
    let sum: f64 = nz.iter().sum();
    let mut lb = nz[0].max(sum / k as f64);
    if m > k {
        lb = lb.max(nz[k - 1] + nz[k]);
        let c = m.div_ceil(k);
        let smallest: f64 = nz[m - c..].iter().sum();
        lb = lb.max(smallest);
    }
    lb
}

/// Per station `S'`, its reverse region: the nodes `x` from which every drone could reach `S'`
/// on a full battery, with lower bounds of a leg `x -> S'`: its travel time `tau(x, S')` and that
/// plus the node time at `S'` (s). Stored as f32 rounded down (still lower bounds), stations of
/// each region first.
#[derive(Debug, Clone)]
pub(crate) struct StationGraph {
    /// Node of each station index.
    pub(super) station: Vec<u32>,
    /// Station index of each node (NONE off the stations).
    pub(super) index: Vec<u32>,
    /// Station-to-station bounds by end station index `k`: `st_start[k]..st_start[k + 1]` hold
    /// (start station index, leg bound).
    pub(super) st_start: Vec<usize>,
    pub(super) st_from: Vec<u32>,
    pub(super) st_cost: Vec<f32>,
    /// Per node `x`, `x_start[x]..x_start[x + 1]`: the stations `S'` whose reach holds `x`
    /// (station index) with the bounds of a leg `x -> S'`: travel time `tau`, `cost` (the
    /// largest bound including the node time), `comb` and `comb2` (see `region`).
    pub(super) x_start: Vec<usize>,
    pub(super) x_st: Vec<u32>,
    x_tau: Vec<f32>,
    pub(super) x_cost: Vec<f32>,
    pub(super) x_comb: Vec<f32>,
    pub(super) x_comb2: Vec<f32>,
    /// Station-to-station entries (lower-bound legs between stations).
    pub(crate) n_legs: usize,
    /// Whether `comb2` holds bounds (every drone spends energy on every service of length > 0).
    pub(crate) smallest_ok: bool,
    /// False when the graph went over `Options::station_graph_max_entries` (then it is empty
    /// and the search uses the other bounds only).
    pub(crate) enabled: bool,
    /// Per node: a vertex of the contracted network (`contract.rs`); the others take their
    /// bounds from the vertices their flights reach.
    vertex: Vec<bool>,
    /// The contracted network the regions searched (`legs.rs` searches it again), when the
    /// graph is enabled and the swarm flies one assignment.
    pub(super) net: Option<Contracted>,
    /// Its forward adjacency, built on first use (`legs.rs`).
    pub(super) forward: OnceLock<Forward>,
    /// The station graph by start station, built on first use (`legs.rs`).
    pub(super) out: OnceLock<StationOut>,
    /// Per station-to-station entry, the leg's exact bound once a request searched it
    /// (`legs.rs`; the f32's bits, [`LEG_UNSEARCHED`] before), shared by every request: a leg
    /// leaves and reaches a station on full batteries, so its cost depends on its two stations
    /// alone.
    pub(super) leg_cache: LegCache,
}

/// [`StationGraph::leg_cache`]: allocated by the first request that searches a leg.
#[derive(Debug, Default)]
pub(super) struct LegCache(pub(super) OnceLock<Vec<AtomicU32>>);

impl Clone for LegCache {
    fn clone(&self) -> Self {
        let c = LegCache::default();
        if let Some(v) = self.0.get() {
            let copy = v
                .iter()
                .map(|a| AtomicU32::new(a.load(AtomicOrdering::Relaxed)));
            let _ = c.0.set(copy.collect());
        }
        c
    }
}

/// A [`StationGraph::leg_cache`] entry no request has searched yet (a NaN's bits, which no
/// bound is).
pub(super) const LEG_UNSEARCHED: u32 = u32::MAX;

impl StationGraph {
    /// Whether node `x` has entries of its own (a vertex of the contracted network).
    #[inline]
    pub(crate) fn is_vertex(&self, x: usize) -> bool {
        self.vertex[x]
    }
}

/// `x` as f32, rounded down.
#[inline]
pub(super) fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        // f > x >= 0 here: the next f32 below a positive finite f
        f32::from_bits(f.to_bits() - 1)
    } else {
        f
    }
}

/// Dense scratch arrays for the Dijkstras, reset through the touched list.
pub(super) struct Scratch {
    pub(super) dist: Vec<f64>,
    touched: Vec<u32>,
    heap: BinaryNodeHeap,
    /// Per node: its number in a region's local graph (`region.rs`), NONE outside; allocated
    /// on first use and reset by its user.
    pub(super) local: Vec<u32>,
}

impl Scratch {
    pub(super) fn new(n: usize) -> Scratch {
        Scratch {
            dist: vec![f64::INFINITY; n],
            touched: vec![],
            heap: BinaryNodeHeap::default(),
            local: vec![],
        }
    }

    /// The nodes the last search reached (finite `dist`), in the order reached.
    pub(super) fn touched(&self) -> &[u32] {
        &self.touched
    }

    fn clear(&mut self) {
        for &x in &self.touched {
            self.dist[x as usize] = f64::INFINITY;
        }
        self.touched.clear();
        self.heap.clear();
    }
}

/// The bounds of one target from [`Composer::target_lanes`].
pub(super) struct TargetLanes {
    /// Least travel time to the target (s).
    pub(super) h_t: Vec<f64>,
    /// Per node and drone, the least energy that drone needs to reach the target (J,
    /// `target_j[x * n + i]`, INF beyond a full battery).
    pub(super) target_j: Vec<f64>,
    /// Per node and Lagrangian lane `(i, lambda)` of `Composer::lag_lanes`, the least
    /// `T + lambda E_i` of a path to the target (`lag[x * L + l]`; empty without `lag`).
    pub(super) lag: Vec<f64>,
}

impl Composer {
    /// The target's bounds from every node: in one search over their lanes of `rev.side` per
    /// drone the least energy (cut at a full battery); the least travel time (`h_t`); and with
    /// `lag` the Lagrangian lanes (`lagrange.rs`), taken only at the nodes from which every
    /// drone reaches the target on a full battery (the only ones whose labels read them:
    /// elsewhere every completion charges). When most of the nodes entered are in range
    /// (`SHARED_SEARCH_NUM`), the travel time is lane 0 of the Lagrangian search, which saves
    /// its Dijkstra's queue (each node's value is the same as that Dijkstra's, bit for bit);
    /// otherwise it is a Dijkstra of its own, beside the Lagrangian search. A search over lanes is label
    /// correcting over the lane vectors in the order of the least lane's key
    /// ([`BinaryNodeHeap`], on packed 32-bit keys), as `region.rs` does. Each value is the least sum over paths (through the allowed nodes), as
    /// each lane's own Dijkstra gives (`region_tests.rs` holds them equal, bit for bit); one queue
    /// serves all the lanes, where the Dijkstras took each node once per lane.
    ///
    /// The searches leave out the pendant trees (`pendant.rs`) but for the target's chain of
    /// parents: no least path from another node to the target enters one. Their nodes keep INF,
    /// except the chains of parents of `sources` (the requests that will read them, whose
    /// labels stand there), whose values are then derived down from the first node searched,
    /// each the least over its services to its parent, as the search over every node gives.
    /// Not with rotation, whose searches enter the trees.
    pub(super) fn target_lanes(&self, target: usize, lag: bool, sources: &[usize]) -> TargetLanes {
        self.target_lanes_with(target, lag, sources, None)
    }

    /// [`Composer::target_lanes`] with the travel time's search `shared` with the Lagrangian
    /// lanes or not (None: by the share of the nodes in range, `SHARED_SEARCH_NUM`); the values
    /// are the same either way, bit for bit.
    pub(super) fn target_lanes_with(
        &self,
        target: usize,
        lag: bool,
        sources: &[usize],
        shared: Option<bool>,
    ) -> TargetLanes {
        let n = self.n_drones;
        let enter = self.target_nodes(target);
        let limit: Vec<f64> = self.full_j.iter().map(|f| f * (1.0 + 1e-9)).collect();
        let target_j = self.lanes_from(
            target,
            (&limit, &vec![1.0; n]),
            (&self.rev.side, n + 2, 1),
            (enter.as_deref(), None),
        );
        let lanes = &self.lag_lanes;
        let in_range: Option<Vec<bool>> = (lag && !lanes.is_empty()).then(|| {
            target_j
                .chunks_exact(n)
                .map(|v| v.iter().all(|v| v.is_finite()))
                .collect()
        });
        // share one search when the Lagrangian lanes cover most of the nodes it enters (a
        // small city: every node); on a large one (Porto: a few per cent) the travel time's own
        // Dijkstra is cheaper than carrying the other lanes over every node
        let shared = match (&in_range, shared) {
            (None, _) => false,
            (Some(_), Some(s)) => s,
            (Some(r), None) => {
                let inside = r.iter().filter(|&&b| b).count();
                let entered = enter
                    .as_ref()
                    .map_or(self.n_nodes, |e| e.iter().filter(|&&b| b).count());
                inside * SHARED_SEARCH_DENOM >= entered * SHARED_SEARCH_NUM
            }
        };
        let su = self.energy_unit;
        // a lane's values over its own scale: T + lambda E is about (1 + lambda / su) T
        let lag_unit = lanes.iter().map(|&(_, l)| 1.0 / (1.0 + l / su));
        let nl = lanes.len();
        let (h_t, lag) = match &in_range {
            Some(in_range) if shared => {
                // one search: the travel time (lane 0) over the nodes entered, and the
                // Lagrangian lanes only over those in range
                let unit: Vec<f64> = std::iter::once(1.0).chain(lag_unit).collect();
                let both = self.lanes_from(
                    target,
                    (&vec![f64::INFINITY; nl + 1], &unit),
                    (
                        self.lag_tw.get_or_init(|| self.lag_weights(lanes, true)),
                        nl + 1,
                        0,
                    ),
                    (enter.as_deref(), Some(in_range)),
                );
                let mut h_t = Vec::with_capacity(self.n_nodes);
                let mut lag = Vec::with_capacity(self.n_nodes * nl);
                for v in both.chunks_exact(nl + 1) {
                    h_t.push(v[0]);
                    lag.extend_from_slice(&v[1..]);
                }
                (h_t, lag)
            }
            _ => {
                let h_t = self.target_time(target, enter.as_deref());
                let lag = match &in_range {
                    Some(in_range) => {
                        let unit: Vec<f64> = lag_unit.collect();
                        self.lanes_from(
                            target,
                            (&vec![f64::INFINITY; nl], &unit),
                            (&self.lag_w, nl, 0),
                            (Some(in_range), None),
                        )
                    }
                    None => vec![],
                };
                (h_t, lag)
            }
        };
        let mut out = TargetLanes { h_t, target_j, lag };
        if let Some(mut e) = enter {
            self.derive_pendant(&mut out, &mut e, sources, &limit);
        }
        out
    }

    /// Least travel time from every node to `target` (s) over the nodes `enter` (None: all): one
    /// Dijkstra.
    fn target_time(&self, target: usize, enter: Option<&[bool]>) -> Vec<f64> {
        match enter {
            None => self.reverse_multi(&[(target, 0.0)], |r| self.rev.time[r]),
            Some(e) => {
                let mut sc = Scratch::new(self.n_nodes);
                let w = |r: usize| self.rev.time[r];
                self.reverse_limited(&mut sc, &[(target, 0.0)], f64::INFINITY, w, |y| e[y]);
                sc.dist
            }
        }
    }

    /// The nodes the target's searches enter (None: all): every node but those of the pendant
    /// trees off the target's chain of parents; None with rotation or without pruning.
    fn target_nodes(&self, target: usize) -> Option<Vec<bool>> {
        if self.pendant.is_empty() || self.rot.is_some() {
            return None;
        }
        let mut e: Vec<bool> = self.pendant.iter().map(|&p| p == NONE).collect();
        let mut x = target;
        loop {
            e[x] = true;
            match self.pendant[x] {
                NONE => break,
                p => x = p as usize,
            }
        }
        Some(e)
    }

    /// The values of [`Composer::target_lanes`] on the chains of parents of `sources` inside
    /// pendant trees the searches left out (`enter`): down from the first node searched, each
    /// node's from its parent's over the services between (the least, lane by lane, within each
    /// lane's limit; the Lagrangian lanes only where every drone's energy is finite), as the
    /// search over every node sets them (its other services lead into its own subtree, which
    /// holds no node of the target's chain). A node derived is marked in `enter` (its values are
    /// then final), so each is derived once however many sources share its chain.
    fn derive_pendant(
        &self,
        lanes: &mut TargetLanes,
        enter: &mut [bool],
        sources: &[usize],
        limit: &[f64],
    ) {
        let n = self.n_drones;
        let nl = self.lag_lanes.len();
        let with_lag = !lanes.lag.is_empty();
        let stride = n + 2;
        let rev = &self.rev;
        let mut chain = vec![];
        for &s in sources {
            chain.clear();
            let mut x = s;
            while !enter[x] {
                chain.push(x);
                x = self.pendant[x] as usize;
            }
            // from the top: each node's parent holds its final values
            for &x in chain.iter().rev() {
                let p = self.pendant[x] as usize;
                for r in rev.indptr[p]..rev.indptr[p + 1] {
                    if rev.from[r] as usize != x {
                        continue;
                    }
                    let v = lanes.h_t[p] + rev.time[r];
                    if v < lanes.h_t[x] {
                        lanes.h_t[x] = v;
                    }
                    let side = &rev.side[r * stride + 1..r * stride + 1 + n];
                    let (dp, dx) = (p * n, x * n);
                    for i in 0..n {
                        let v = lanes.target_j[dp + i] + side[i];
                        if v <= limit[i] && v < lanes.target_j[dx + i] {
                            lanes.target_j[dx + i] = v;
                        }
                    }
                }
                if with_lag
                    && lanes.target_j[x * n..(x + 1) * n]
                        .iter()
                        .all(|v| v.is_finite())
                {
                    for r in rev.indptr[p]..rev.indptr[p + 1] {
                        if rev.from[r] as usize != x {
                            continue;
                        }
                        for l in 0..nl {
                            let v = lanes.lag[p * nl + l] + self.lag_w[r * nl + l];
                            if v < lanes.lag[x * nl + l] {
                                lanes.lag[x * nl + l] = v;
                            }
                        }
                    }
                }
                enter[x] = true;
            }
        }
    }

    /// Per reverse edge, the weights `T + lambda E_i` of the Lagrangian lanes
    /// (`w[r * L + l]`, `L = lanes.len()`), from its `rev.side` row: the target's Lagrangian
    /// search; with `time`, each edge's travel time first (`w[r * (L + 1)]`, the lanes after
    /// it), for the search that shares the travel time's.
    pub(super) fn lag_weights(&self, lanes: &[(usize, f64)], time: bool) -> Vec<f64> {
        let stride = self.n_drones + 2; // time, drones 0..n, energy
        self.rev
            .side
            .chunks_exact(stride)
            .flat_map(|side| {
                let t = time.then_some(side[0]);
                t.into_iter()
                    .chain(lanes.iter().map(|&(i, lam)| side[0] + lam * side[1 + i]))
            })
            .collect()
    }

    /// One reverse search from `target` over `L = limit.len()` lanes (`d[x * L + l]`, INF where
    /// none): lane `l` of reverse edge `r` weighs `w[r * stride + off + l]` and is cut at
    /// `limit[l]`, the queue's key is the least of the lanes times their `unit`, and only the
    /// nodes `allowed` (None: all) are entered; at a node off `inner` (None: none) only lane 0
    /// takes a value. Compiled apart for 5, 8 and 9 lanes (the paper's swarm, its Lagrangian
    /// lanes, and those with the travel time), where the loops over the lanes unroll.
    fn lanes_from(
        &self,
        target: usize,
        (limit, unit): (&[f64], &[f64]),
        w: (&[f64], usize, usize),
        (allowed, inner): (Option<&[bool]>, Option<&[bool]>),
    ) -> Vec<f64> {
        match limit.len() {
            5 => self.lanes_n::<5>(target, (limit, unit), w, (allowed, inner)),
            8 => self.lanes_n::<8>(target, (limit, unit), w, (allowed, inner)),
            9 => self.lanes_n::<9>(target, (limit, unit), w, (allowed, inner)),
            _ => self.lanes_n::<0>(target, (limit, unit), w, (allowed, inner)),
        }
    }

    /// [`Composer::lanes_from`] with `N` lanes (0: `limit.len()`, known at run time only).
    fn lanes_n<const N: usize>(
        &self,
        target: usize,
        (limit, unit): (&[f64], &[f64]),
        (w, stride, off): (&[f64], usize, usize),
        (allowed, inner): (Option<&[bool]>, Option<&[bool]>),
    ) -> Vec<f64> {
        let nn = self.n_nodes;
        let nl = if N > 0 { N } else { limit.len() };
        let (limit, unit) = (&limit[..nl], &unit[..nl]);
        // off the `inner` nodes only lane 0 takes a value (the others' limit is below zero)
        let outer: Vec<f64> = (0..nl)
            .map(|l| if l == 0 { limit[0] } else { -1.0 })
            .collect();
        let rev = &self.rev;
        let key = |v: &[f64]| {
            node_key(
                v.iter()
                    .zip(unit)
                    .fold(f64::INFINITY, |a, (&b, &u)| a.min(b * u)),
            )
        };
        let mut dv = vec![f64::INFINITY; nn * nl];
        let mut qkey = vec![u32::MAX; nn];
        let mut heap = BinaryNodeHeap::default();
        dv[target * nl..(target + 1) * nl].fill(0.0);
        qkey[target] = node_key(0.0);
        heap.push(qkey[target], target as u32);
        let mut d = vec![0.0; nl];
        while let Some((k, x)) = heap.pop() {
            let x = x as usize;
            if qkey[x] != k {
                continue; // superseded by an entry of lower key
            }
            qkey[x] = u32::MAX;
            d.copy_from_slice(&dv[x * nl..(x + 1) * nl]);
            for r in rev.indptr[x]..rev.indptr[x + 1] {
                let y = rev.from[r] as usize;
                if allowed.is_some_and(|a| !a[y]) {
                    continue;
                }
                let wr = &w[r * stride + off..r * stride + off + nl];
                let dy = &mut dv[y * nl..(y + 1) * nl];
                let lim = match inner {
                    Some(i) if !i[y] => &outer[..],
                    _ => limit,
                };
                if relax_lanes(&d, wr, lim, dy) {
                    heap.requeue(&mut qkey[y], key(dy), k, y as u32);
                }
            }
        }
        dv
    }
}

impl Composer {
    /// Reverse Dijkstra over flyable services with weight `w(r)` of reverse edge `r`
    /// ([`Reverse`](super::network::Reverse)): `dist[x] = min over (z, d0)
    /// in init (d0 + path weight x -> z)`, only over nodes `allowed` and up to `limit`; the
    /// result is in `sc.dist` for the nodes in `sc.touched` (INF elsewhere).
    pub(super) fn reverse_limited(
        &self,
        sc: &mut Scratch,
        init: &[(usize, f64)],
        limit: f64,
        w: impl Fn(usize) -> f64,
        allowed: impl Fn(usize) -> bool,
    ) {
        self.reverse_on(&self.rev, sc, init, limit, w, allowed)
    }

    /// [`Composer::reverse_limited`] over the reverse adjacency `rev`.
    pub(super) fn reverse_on(
        &self,
        rev: &Reverse,
        sc: &mut Scratch,
        init: &[(usize, f64)],
        limit: f64,
        w: impl Fn(usize) -> f64,
        allowed: impl Fn(usize) -> bool,
    ) {
        sc.clear();
        for &(z, d0) in init {
            if d0 < sc.dist[z] {
                if !sc.dist[z].is_finite() {
                    sc.touched.push(z as u32);
                }
                sc.dist[z] = d0;
                sc.heap.push(node_key(d0), z as u32);
            }
        }
        // label correcting in near-Dijkstra order (see `BinaryNodeHeap`): relax from the current
        // distance, skip the entries a drop superseded
        while let Some((k, x)) = sc.heap.pop() {
            let x = x as usize;
            let d = sc.dist[x];
            if node_key(d) < k {
                continue;
            }
            for r in rev.indptr[x]..rev.indptr[x + 1] {
                let y = rev.from[r] as usize;
                let nd = d + w(r);
                if nd <= limit && nd < sc.dist[y] && allowed(y) {
                    if !sc.dist[y].is_finite() {
                        sc.touched.push(y as u32);
                    }
                    sc.dist[y] = nd;
                    sc.heap.push(node_key(nd), y as u32);
                }
            }
        }
    }
}

/// The station graph: its build, its cache, and the bounds read from it.
impl Composer {
    /// The station graph, built on first use (rayon over the stations) and kept.
    pub(crate) fn station_graph(&self) -> &StationGraph {
        self.station_graph_with(&Cancel::new())
            .expect("a build without a cancel token completes")
    }

    /// [`Composer::station_graph`], or `Err(Cancelled)` when `cancel` is set before the build
    /// is done: then nothing is kept and a later call builds it. One thread builds at a time
    /// (the others wait); a thread that re-enters while it builds (rayon work stealing inside
    /// the build's parallel loop can run another query on it) builds a copy of its own instead
    /// of waiting for itself, and the first finished build is kept. The graph does not depend
    /// on who built it.
    pub(crate) fn station_graph_with(&self, cancel: &Cancel) -> Result<&StationGraph, CoreError> {
        thread_local! {
            static BUILDING: RefCell<Vec<usize>> = const { RefCell::new(Vec::new()) };
        }
        if let Some(g) = self.station_graph.cell.get() {
            return Ok(g);
        }
        let me = self as *const Composer as usize;
        let nested = BUILDING.with(|b| b.borrow().contains(&me));
        let _guard = if nested {
            None
        } else {
            Some(
                self.station_graph
                    .lock
                    .lock()
                    .unwrap_or_else(|e| e.into_inner()),
            )
        };
        if let Some(g) = self.station_graph.cell.get() {
            return Ok(g);
        }
        BUILDING.with(|b| b.borrow_mut().push(me));
        let built = self.build_station_graph(cancel);
        BUILDING.with(|b| {
            let mut b = b.borrow_mut();
            if let Some(k) = b.iter().rposition(|&x| x == me) {
                b.remove(k);
            }
        });
        let g = built?;
        let _ = self.station_graph.cell.set(g);
        Ok(self.station_graph.cell.get().expect("just set"))
    }

    fn build_station_graph(&self, cancel: &Cancel) -> Result<StationGraph, CoreError> {
        {
            let nn = self.n_nodes;
            let stations: Vec<u32> = (0..nn)
                .filter(|&x| self.is_station(x))
                .map(|x| x as u32)
                .collect();
            // the network the regions search: its vertices joined by the flights through the
            // chains (contract.rs), with per edge the prefix sums of its drone energies in
            // ascending order, summed over its services (usable when no drone flies a service
            // of positive length for nothing: every job is then > 0)
            let bound_fly = match &self.rot {
                None => &self.flyable,
                Some(r) => &r.flyable,
            };
            let net = self.contracted(bound_fly);
            let (rev, smallest, vertex) = (&net.rev, &net.smallest, net.vertex.clone());
            let usable = !smallest.is_empty() || rev.svc.is_empty();
            // a memory budget: past it the graph is dropped and the bounds are not used
            let used = AtomicUsize::new(0);
            let budget = self.options.station_graph_max_entries();
            let per: Vec<Region> = stations
                .par_iter()
                .map_init(
                    || (Scratch::new(nn), LocalGraph::default()),
                    |(sc, lg), &s| {
                        if used.load(AtomicOrdering::Relaxed) > budget || cancel.is_cancelled() {
                            return (vec![], 0);
                        }
                        let r = self.region(rev, s as usize, sc, lg, smallest);
                        used.fetch_add(r.0.len(), AtomicOrdering::Relaxed);
                        r
                    },
                )
                .collect();
            cancel.check()?;
            let per = if used.load(AtomicOrdering::Relaxed) > budget {
                vec![(vec![], 0); stations.len()]
            } else {
                per
            };
            let enabled = per.iter().any(|r| !r.0.is_empty()) || stations.is_empty();
            let mut index = vec![NONE; nn];
            for (k, &x) in stations.iter().enumerate() {
                index[x as usize] = k as u32;
            }
            let mut st_start = Vec::with_capacity(per.len() + 1);
            st_start.push(0);
            let mut st_from = vec![];
            let mut st_cost = vec![];
            let mut x_start = vec![0usize; nn + 1];
            for (entries, n_st) in &per {
                for (x, _, c, _, _) in &entries[..*n_st as usize] {
                    st_from.push(index[*x as usize]);
                    st_cost.push(*c);
                }
                st_start.push(st_from.len());
                for e in entries {
                    x_start[e.0 as usize + 1] += 1;
                }
            }
            for i in 0..nn {
                x_start[i + 1] += x_start[i];
            }
            let total = x_start[nn];
            let mut fill = x_start.clone();
            let mut x_st = vec![0u32; total];
            let (mut x_tau, mut x_cost) = (vec![0f32; total], vec![0f32; total]);
            let (mut x_comb, mut x_comb2) = (vec![0f32; total], vec![0f32; total]);
            for (k, (entries, _)) in per.into_iter().enumerate() {
                for (x, t, c, m, m2) in entries {
                    let j = fill[x as usize];
                    fill[x as usize] += 1;
                    x_st[j] = k as u32;
                    x_tau[j] = t;
                    x_cost[j] = c;
                    x_comb[j] = m;
                    x_comb2[j] = m2;
                }
            }
            let mut g = StationGraph {
                n_legs: st_from.len(),
                station: stations,
                index,
                st_start,
                st_from,
                st_cost,
                x_start,
                x_st,
                x_tau,
                x_cost,
                x_comb,
                x_comb2,
                smallest_ok: false,
                enabled,
                vertex,
                // kept for the exact legs of `legs.rs` (the fixed assignment only)
                net: (enabled && self.rot.is_none()).then_some(net),
                forward: OnceLock::new(),
                out: OnceLock::new(),
                leg_cache: LegCache::default(),
            };
            g.smallest_ok = usable;
            Ok(g)
        }
    }

    /// `h_S` per station index: a lower bound of the rest of the trip from a full departure at
    /// the station (INF when no completion exists): a reverse Dijkstra over the
    /// station-to-station bounds from the stations that could end the trip (every drone could
    /// reach the target on its own least-energy path from a full battery; cost `h_t`). `h_t`,
    /// `target_j`: the query's least travel time and per-drone least energy to the target.
    pub(crate) fn station_bounds(&self, h_t: &[f64], target_j: &[f64]) -> Vec<f64> {
        let end = self.station_ends(h_t, target_j);
        let g = self.station_graph();
        self.station_bounds_on(|j| g.st_cost[j], &end, f64::INFINITY)
    }

    /// Per station index, the cost of the rest of the trip when it ends there (`h_t`: every
    /// drone could reach the target on its own least-energy path from a full battery), INF for
    /// the stations that cannot end it.
    pub(crate) fn station_ends(&self, h_t: &[f64], target_j: &[f64]) -> Vec<f64> {
        let g = self.station_graph();
        let n = self.n_drones;
        g.station
            .iter()
            .map(|&s| {
                let x = s as usize;
                if h_t[x].is_finite()
                    && (0..n).all(|i| target_j[x * n + i] <= self.full_j[i] * (1.0 + 1e-9))
                {
                    h_t[x]
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// [`Composer::station_bounds`] with the leg costs `cost(j)` (of station-to-station entry
    /// `j`) and the ends `end` (see [`Composer::station_ends`]), stopped at the first station
    /// above `limit`: the values above it are then not final.
    pub(crate) fn station_bounds_on(
        &self,
        cost: impl Fn(usize) -> f32,
        end: &[f64],
        limit: f64,
    ) -> Vec<f64> {
        let g = self.station_graph();
        let mut hs = end.to_vec();
        let mut heap = RadixHeap::default();
        for (k, &d) in end.iter().enumerate() {
            if d.is_finite() {
                heap.push(d, k as u32);
            }
        }
        while let Some((d, k)) = heap.pop() {
            let k = k as usize;
            if d > limit {
                break;
            }
            if d > hs[k] {
                continue;
            }
            for j in g.st_start[k]..g.st_start[k + 1] {
                let x = g.st_from[j] as usize;
                let nd = d + cost(j) as f64;
                if nd < hs[x] {
                    hs[x] = nd;
                    heap.push(nd, x as u32);
                }
            }
        }
        hs
    }

    /// `h_S` of node `x` when it is a station (INF otherwise).
    #[inline]
    pub(crate) fn station_hs(&self, hs: &[f64], x: usize) -> f64 {
        let g = self.station_graph();
        match g.index[x] {
            NONE => f64::INFINITY,
            k => hs[k as usize],
        }
    }

    /// The stop-aware bounds of node `x` from `h_S` (all INF when no station in reach has a
    /// finite `h_S`), over the stations `S'` whose reach holds `x`:
    ///
    /// * `hn`: `min_S' (cost(x, S') + h_S(S'))`, a completion that charges first at `S'`;
    /// * `hr`: `min_S' (tau(x, S') + h_S(S'))`, to add the label's own first-charge bound;
    /// * `hc`: `min_S' (comb(x, S') + h_S(S'))`, to which a label adds its own deficit
    ///   `sum_i (full_i - b_i) / (k_max P_max)` (the first stop's node time is at least the sum
    ///   of its jobs over the pads, and that sum is linear in the deficit);
    /// * `hc2`: the same with `comb2`, to which a label adds the sum of the `ceil(n / k_max)`
    ///   smallest of its deficits over `P_max` (INF when `comb2` is not usable).
    pub(crate) fn node_stop_bounds(&self, hs: &[f64], x: usize) -> [f64; 4] {
        let g = self.station_graph();
        if !g.is_vertex(x) {
            return self.derived_stop_bounds(hs, x);
        }
        let mut out = [f64::INFINITY; 4];
        for j in g.x_start[x]..g.x_start[x + 1] {
            let d = hs[g.x_st[j] as usize];
            if !d.is_finite() {
                continue;
            }
            out[0] = out[0].min(d + g.x_cost[j] as f64);
            out[1] = out[1].min(d + g.x_tau[j] as f64);
            out[2] = out[2].min(d + g.x_comb[j] as f64);
            out[3] = out[3].min(d + g.x_comb2[j] as f64);
        }
        if !g.smallest_ok {
            out[3] = f64::INFINITY;
        }
        out
    }

    /// Station-to-station lower-bound legs of the station graph (builds it on first use).
    pub fn station_graph_legs(&self) -> usize {
        self.station_graph().n_legs
    }

    /// [`Composer::station_graph_legs`], stopped by `cancel` (checked before each station's
    /// region): `Err(Cancelled)`, and the graph is not kept (a later call builds it).
    pub fn station_graph_legs_cancellable(&self, cancel: &Cancel) -> Result<usize, CoreError> {
        Ok(self.station_graph_with(cancel)?.n_legs)
    }
}

/// The cache slot of [`Composer`]: the station graph once built, and the lock of its build.
#[derive(Debug, Default)]
pub(crate) struct StationGraphCell {
    pub(crate) cell: OnceLock<StationGraph>,
    lock: Mutex<()>,
}

impl StationGraphCell {
    /// The graph, when built.
    #[cfg(test)]
    pub(crate) fn get(&self) -> Option<&StationGraph> {
        self.cell.get()
    }
}

impl Clone for StationGraphCell {
    fn clone(&self) -> Self {
        StationGraphCell {
            cell: self.cell.clone(),
            lock: Mutex::new(()),
        }
    }
}

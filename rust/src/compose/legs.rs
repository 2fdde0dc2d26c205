//! Exact legs between stations, per request (`docs/compose.md`, "Exact legs").
//!
//! A charge resets every drone to full, so a leg from a full departure at station `S` to a charge
//! at station `S'` has one exact cost, the same for every request:
//! `c(S, S') = min over walks of (travel time + node time at S')`, over the walks on which no
//! drone goes below its reserve. The station graph (`bounds.rs`) holds a lower bound of it per
//! pair, the largest of three bounds, each of which may take its energies and its times from
//! different paths. On trips of 9-17 stops those bounds add up to a key at the source about 1 %
//! below the optimum, and the search pops every label under the optimum.
//!
//! The last leg, from a full departure at the last station to the target, was counted as the
//! least travel time `h_t`, which need not be flyable on one battery.
//!
//! Per request, [`Composer::refined_station_bounds`] replaces the legs of the station chain that
//! the source's bound leans on (and its last leg) by their exact costs, finds the chain again,
//! and repeats until the chain is exact (lazy edge evaluation: an exact leg is never below its
//! bound, so `h_S` only grows and stays a lower bound). A leg's exact cost comes from a label
//! search ([`Composer::leg_cost`]) from `S` with full batteries over the contracted network, in
//! A* order on the station graph's own entries for `(x, S')` (the nodes from which every drone
//! reaches `S'` on a full battery), with dominance on (time, battery); a last leg's from
//! [`Composer::last_leg_cost`], over the whole network on `h_t`. Stopped at its label budget a
//! search returns its least open key, which is still a lower bound of the leg.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::sync::atomic::{AtomicU32, Ordering as AtomicOrdering};
use std::time::Instant;

use super::bounds::f32_down;
use super::bounds::{StationGraph, LEG_UNSEARCHED};
use super::contract::Contracted;
use super::labels::NONE;
use super::network::{csr, Composer};
use super::radix::RadixHeap;
use crate::error::Cancel;

/// Labels one leg search may create; past it the leg keeps its least open key as its bound.
pub(super) const LEG_MAX_LABELS: usize = 20_000;
/// How far past the source's value (a factor) the target's `h_S` over the station graph's
/// bounds is computed, and `h_S` over the exact legs after the last path; beyond, each is the
/// value it stopped at (a lower bound of every station left).
const BASE_REACH: f64 = 1.05;
const FINAL_REACH: f64 = 1.03;

/// A heap entry of the leg search: key (s) and label, least key first.
#[derive(Clone, Copy, PartialEq)]
struct Entry(f64, u32);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// The labels of one leg search: node, time (s), alive, battery (J above the reserves, `n`
/// each), per node its labels, and the heap.
#[derive(Default)]
struct Labels {
    node: Vec<u32>,
    time: Vec<f64>,
    alive: Vec<bool>,
    bat: Vec<f64>,
    lists: Vec<Vec<u32>>,
    touched: Vec<u32>,
    heap: BinaryHeap<Entry>,
}

/// The edges a leg search flies: out of node `x` the edges `out(x)`, each to `head(e)`, taking
/// `time(e)` s and `energy(e, i)` J of drone `i`.
struct Edges<O, H, T, E> {
    out: O,
    head: H,
    time: T,
    energy: E,
}

impl Labels {
    /// A label search from `src` with the batteries `start` over `edges`, in the order of
    /// `key` (None: the label has no completion), to `end`, where `arrive` gives a label's cost:
    /// the least cost of a walk to `end` (INF: none), or, past `cap` labels, the least open key.
    /// Dominance at a node: time no later and every battery no lower. `slack[i]`: how far a
    /// battery may go below zero (the search's own test is looser by it, never stricter).
    #[allow(clippy::too_many_arguments)]
    fn search<O, H, T, E, R>(
        &mut self,
        n_nodes: usize,
        (src, start): (usize, &[f64]),
        end: usize,
        edges: &Edges<O, H, T, E>,
        mut key: impl FnMut(usize, f64, &[f64]) -> Option<f64>,
        mut arrive: impl FnMut(f64, &[f64]) -> f64,
        slack: &[f64],
        cap: usize,
    ) -> f64
    where
        O: Fn(usize) -> R,
        R: Iterator<Item = usize>,
        H: Fn(usize) -> usize,
        T: Fn(usize) -> f64,
        E: Fn(usize, usize) -> f64,
    {
        let n = start.len();
        for &x in &self.touched {
            self.lists[x as usize].clear();
        }
        self.touched.clear();
        if self.lists.len() < n_nodes {
            self.lists.resize_with(n_nodes, Vec::new);
        }
        self.node.clear();
        self.time.clear();
        self.alive.clear();
        self.bat.clear();
        self.heap.clear();
        let Some(k0) = key(src, 0.0, start) else {
            return f64::INFINITY;
        };
        self.node.push(src as u32);
        self.time.push(0.0);
        self.alive.push(true);
        self.bat.extend_from_slice(start);
        self.lists[src].push(0);
        self.touched.push(src as u32);
        self.heap.push(Entry(k0, 0));
        let mut nb = vec![0.0; n];
        while let Some(Entry(k, l)) = self.heap.pop() {
            let l = l as usize;
            if !self.alive[l] {
                continue;
            }
            let x = self.node[l] as usize;
            if x == end || self.node.len() > cap {
                // an arrival (its key is its cost), or the least open key at the budget
                return k;
            }
            let t = self.time[l];
            for e in (edges.out)(x) {
                let y = (edges.head)(e);
                let mut ok = true;
                for i in 0..n {
                    let ei = (edges.energy)(e, i);
                    ok &= ei <= self.bat[l * n + i] + slack[i];
                    nb[i] = self.bat[l * n + i] - ei;
                }
                if !ok {
                    continue;
                }
                let ty = t + (edges.time)(e);
                let ky = if y == end {
                    arrive(ty, &nb)
                } else {
                    let Some(ky) = key(y, ty, &nb) else {
                        continue;
                    };
                    let (time, bat, alive) = (&self.time, &self.bat, &mut self.alive);
                    let list = &mut self.lists[y];
                    let dominated = list.iter().any(|&m| {
                        let m = m as usize;
                        time[m] <= ty && (0..n).all(|i| bat[m * n + i] >= nb[i])
                    });
                    if dominated {
                        continue;
                    }
                    list.retain(|&m| {
                        let m = m as usize;
                        let worse = ty <= time[m] && (0..n).all(|i| nb[i] >= bat[m * n + i]);
                        if worse {
                            alive[m] = false;
                        }
                        !worse
                    });
                    if list.is_empty() {
                        self.touched.push(y as u32);
                    }
                    ky
                };
                let id = self.node.len() as u32;
                self.node.push(y as u32);
                self.time.push(ty);
                self.alive.push(true);
                self.bat.extend_from_slice(&nb);
                if y != end {
                    self.lists[y].push(id);
                }
                self.heap.push(Entry(ky, id));
            }
        }
        f64::INFINITY
    }
}

/// The scratch of the leg searches of one request: the labels of the searches.
pub(super) struct LegWork {
    labels: Labels,
    buf: Vec<f64>,
    /// Leg searches run so far.
    pub(super) legs: usize,
}

impl LegWork {
    pub(super) fn new() -> LegWork {
        LegWork {
            labels: Labels::default(),
            buf: vec![],
            legs: 0,
        }
    }
}

/// The forward adjacency of the contracted network: the edges out of vertex `x` are
/// `ptr[x]..ptr[x + 1]`, each reverse edge `edge[e]` of [`Contracted::rev`], to vertex `to[e]`.
#[derive(Debug, Clone)]
pub(super) struct Forward {
    ptr: Vec<usize>,
    edge: Vec<u32>,
    to: Vec<u32>,
}

impl Forward {
    pub(super) fn new(net: &Contracted, n_nodes: usize) -> Forward {
        let rev = &net.rev;
        // the reverse edges by start vertex, and the vertex each ends at
        let (ptr, edge) = csr(n_nodes, &rev.from);
        let mut head = vec![0u32; rev.from.len()];
        for x in 0..n_nodes {
            head[rev.indptr[x]..rev.indptr[x + 1]].fill(x as u32);
        }
        let to = edge.iter().map(|&r| head[r as usize]).collect();
        Forward { ptr, edge, to }
    }
}

impl Composer {
    /// A lower bound of the leg `s -> dst` (s): a full departure at station `s`, a walk with no
    /// charge over the contracted network, and the charge at station `dst` as the exact search
    /// charges it ([`Composer::node_time`]), in A* order on the station graph's own bounds of
    /// the legs to `dst` (a label with less than full batteries adds its deficits, as in the
    /// search). It is the leg's exact cost when the search ends within [`LEG_MAX_LABELS`];
    /// otherwise its least open key. INF when no walk exists on which every drone keeps its
    /// reserve.
    pub(super) fn leg_cost(
        &self,
        (net, fwd): (&Contracted, &Forward),
        s: usize,
        dst: usize,
        w: &mut LegWork,
    ) -> f64 {
        w.legs += 1;
        let g = self.station_graph();
        let n = self.n_drones;
        let rev = &net.rev;
        let kd = g.index[dst];
        let full = &self.full_j[..];
        let p = self.power_w[dst];
        let k = self.pads[dst] as usize;
        let kp = k.max(1) as f64 * p;
        let c = n.div_ceil(k.max(1));
        let mut def = vec![0.0; n];
        // the station graph's entry of (x, dst): x is in the reach of dst
        let entry = |x: usize| -> Option<usize> {
            let (a, b) = (g.x_start[x], g.x_start[x + 1]);
            let j = a + g.x_st[a..b].partition_point(|&q| q < kd);
            (j < b && g.x_st[j] == kd).then_some(j)
        };
        let key = |x: usize, t: f64, b: &[f64]| -> Option<f64> {
            let j = entry(x)?;
            for i in 0..n {
                def[i] = (full[i] - b[i]).max(0.0);
            }
            let mut lb = (g.x_cost[j] as f64)
                .max(g.x_comb[j] as f64 + def.iter().sum::<f64>() / kp * (1.0 - 1e-10));
            if g.smallest_ok {
                def.sort_unstable_by(f64::total_cmp);
                lb = lb.max(g.x_comb2[j] as f64 + def[..c].iter().sum::<f64>() / p * (1.0 - 1e-10));
            }
            Some(t + lb)
        };
        let buf = &mut w.buf;
        let arrive = |t: f64, b: &[f64]| t + self.node_time(dst, b, buf);
        let edges = Edges {
            out: |x: usize| fwd.ptr[x]..fwd.ptr[x + 1],
            head: |e: usize| fwd.to[e] as usize,
            time: |e: usize| rev.time[fwd.edge[e] as usize],
            energy: |e: usize, i: usize| rev.drone(i)[fwd.edge[e] as usize],
        };
        // a little looser than the search's test: a contracted edge sums its chain's energies,
        // the search subtracts them one by one
        let slack: Vec<f64> = full.iter().map(|f| 1e-9 * f).collect();
        w.labels.search(
            self.n_nodes,
            (s, full),
            dst,
            &edges,
            key,
            arrive,
            &slack,
            LEG_MAX_LABELS,
        )
    }

    /// A lower bound of the last leg `s -> target` (s): a full departure at station `s` and the
    /// least travel time of a walk with no charge on which no drone goes below its reserve,
    /// over the whole network, in A* order on `h_t` with the drones' least energies to the
    /// target (`target_j`) as the test of a completion, and the target's Lagrangian lanes
    /// `lag` (`lagrange.rs`; empty: none) beside `h_t`. Exact within [`LEG_MAX_LABELS`].
    pub(super) fn last_leg_cost(
        &self,
        s: usize,
        target: usize,
        (h_t, target_j, lag): (&[f64], &[f64], &[f64]),
        w: &mut LegWork,
    ) -> f64 {
        w.legs += 1;
        let n = self.n_drones;
        let full = &self.full_j[..];
        let key = |x: usize, t: f64, b: &[f64]| -> Option<f64> {
            let tj = &target_j[x * n..(x + 1) * n];
            if !h_t[x].is_finite() || (0..n).any(|i| b[i] + 1e-9 * full[i] < tj[i]) {
                return None;
            }
            if lag.is_empty() {
                return Some(t + h_t[x]);
            }
            // the leg does not charge: no faster than the Lagrangian bound
            Some(t + h_t[x].max(self.lagrange_bound(lag, x, b)))
        };
        let edges = Edges {
            out: |x: usize| {
                self.adj[self.indptr[x]..self.indptr[x + 1]]
                    .iter()
                    .map(|&s| s as usize)
                    .filter(|&s| self.flyable[s])
            },
            head: |e: usize| self.v[e] as usize,
            time: |e: usize| self.time_s[e],
            energy: |e: usize, i: usize| self.e(e)[i],
        };
        let slack = vec![0.0; n];
        w.labels.search(
            self.n_nodes,
            (s, full),
            target,
            &edges,
            key,
            |t, _| t,
            &slack,
            LEG_MAX_LABELS,
        )
    }

    /// `h_S` per station index with exact legs on the paths the source's bound leans on (see
    /// the module), and the leg searches run (at most `Options::exact_legs`; none after
    /// `cancel` is set or past `until`); None when there is nothing to refine (no contracted
    /// network kept).
    pub(super) fn refined_station_bounds(
        &self,
        (source, target): (usize, usize),
        (h_t, target_j, lag): (&[f64], &[f64], &[f64]),
        (cancel, until): (&Cancel, Option<Instant>),
    ) -> Option<(Vec<f64>, usize)> {
        let g = self.station_graph();
        let net = g.net.as_ref()?;
        let fwd = g.forward.get_or_init(|| Forward::new(net, self.n_nodes));
        let out = g.out.get_or_init(|| StationOut::new(g));
        let cache = g.leg_cache.0.get_or_init(|| {
            (0..g.n_legs)
                .map(|_| AtomicU32::new(LEG_UNSEARCHED))
                .collect()
        });
        // where the source's bounds come from: the first legs of its vertices (itself, or
        // those its flights reach), and the stations among them
        let mut starts: Vec<(f64, u32)> = vec![];
        for v in self.first_vertices(source) {
            for j in g.x_start[v]..g.x_start[v + 1] {
                starts.push((g.x_cost[j] as f64, g.x_st[j]));
            }
            if g.index[v] != NONE {
                starts.push((0.0, g.index[v]));
            }
        }
        let mut end = self.station_ends(h_t, target_j);
        let mut first_cost = vec![f64::INFINITY; end.len()];
        for &(c, k) in &starts {
            first_cost[k as usize] = first_cost[k as usize].min(c);
        }
        // h_S over the station graph's bounds, as far as the source needs it
        let hs = &self.station_bounds_near(&end, &first_cost, BASE_REACH)[..];
        let mut cost = LegCosts::new(&g.st_cost);
        let mut end_done = vec![false; end.len()];
        let mut w = LegWork::new();
        let mut value = f64::INFINITY;
        let max_legs = self.options.exact_legs();
        let stop = || cancel.is_cancelled() || until.is_some_and(|u| Instant::now() >= u);
        while w.legs < max_legs && !stop() {
            let Some(path) = out.best_path(&starts, &cost, &end, hs) else {
                break;
            };
            value = path.0;
            // the legs of the path that are still bounds, and its last leg: search them
            let mut searched = false;
            for &(k, j) in &path.1[1..] {
                if w.legs >= max_legs {
                    break;
                }
                if j == NONE {
                    let k = k as usize;
                    if !end_done[k] {
                        end_done[k] = true;
                        searched = true;
                        let c = self.last_leg_cost(
                            g.station[k] as usize,
                            target,
                            (h_t, target_j, lag),
                            &mut w,
                        );
                        end[k] = end[k].max(c * (1.0 - 1e-9));
                    }
                    continue;
                }
                if !cost.searched(j) {
                    searched = true;
                    let j = j as usize;
                    // a leg another request searched has the cost this search would find (it
                    // depends on its two stations alone): it is read, and counted as searched,
                    // so that every route, label and bound is the same as without the cache
                    let c = match cache[j].load(AtomicOrdering::Relaxed) {
                        LEG_UNSEARCHED => {
                            let from = g.station[g.st_from[j] as usize] as usize;
                            let to = g.station[k as usize] as usize;
                            let c = self.leg_cost((net, fwd), from, to, &mut w);
                            let c = if c.is_finite() {
                                f32_down(c * (1.0 - 1e-9))
                            } else {
                                f32::INFINITY
                            };
                            cache[j].store(c.to_bits(), AtomicOrdering::Relaxed);
                            c
                        }
                        bits => {
                            w.legs += 1;
                            f32::from_bits(bits)
                        }
                    };
                    cost.set(j, c);
                }
            }
            if !searched {
                break;
            }
        }
        // h_S over the exact legs up to a little above the path's value (no label of an
        // optimal route needs more); beyond, the larger of that limit and the target's h_S
        let limit = value * FINAL_REACH;
        let mut hs_new = self.station_bounds_on(|j| cost.get(j), &end, limit);
        for (h, &b) in hs_new.iter_mut().zip(hs) {
            if *h > limit {
                *h = b.max(limit);
            }
        }
        let hs = hs_new;
        Some((hs, w.legs))
    }

    /// `h_S` over the station graph's bounds (ends `end`) up to `reach` times the least
    /// `first_cost + h_S` over the stations (the source's value); every station left then gets
    /// the value the search stopped at, a lower bound of its own.
    fn station_bounds_near(&self, end: &[f64], first_cost: &[f64], reach: f64) -> Vec<f64> {
        let g = self.station_graph();
        let ns = end.len();
        let mut hs = end.to_vec();
        let mut settled = vec![false; ns];
        let mut heap = RadixHeap::default();
        for (k, &d) in end.iter().enumerate() {
            if d.is_finite() {
                heap.push(d, k as u32);
            }
        }
        let mut best = f64::INFINITY;
        let mut stop = f64::INFINITY;
        while let Some((d, k)) = heap.pop() {
            if d > reach * best {
                stop = d;
                break;
            }
            let k = k as usize;
            if settled[k] || d > hs[k] {
                continue;
            }
            settled[k] = true;
            best = best.min(first_cost[k] + d);
            for j in g.st_start[k]..g.st_start[k + 1] {
                let x = g.st_from[j] as usize;
                let nd = d + g.st_cost[j] as f64;
                if nd < hs[x] {
                    hs[x] = nd;
                    heap.push(nd, x as u32);
                }
            }
        }
        for (h, &s) in hs.iter_mut().zip(&settled) {
            if !s {
                *h = stop;
            }
        }
        hs
    }

    /// The vertices of the contracted network whose bounds a label at `x` takes (itself when it
    /// is one, else the first vertices its walks reach: a breadth-first search that stops at
    /// vertices).
    fn first_vertices(&self, x: usize) -> Vec<usize> {
        let g = self.station_graph();
        if g.is_vertex(x) {
            return vec![x];
        }
        let mut seen = std::collections::HashSet::from([x]);
        let mut queue = std::collections::VecDeque::from([x]);
        let mut out = vec![];
        while let Some(y) = queue.pop_front() {
            for &s in &self.adj[self.indptr[y]..self.indptr[y + 1]] {
                let z = self.v[s as usize] as usize;
                if self.flyable[s as usize] && seen.insert(z) {
                    if g.is_vertex(z) {
                        out.push(z);
                    } else if seen.len() < 10_000 {
                        queue.push_back(z);
                    }
                }
            }
        }
        out
    }
}

/// The station graph's leg costs with the exact costs of the searched legs laid over them
/// (a few hundred of millions: a bit per leg says which, a map holds their costs).
struct LegCosts<'a> {
    base: &'a [f32],
    searched: Vec<u64>,
    exact: HashMap<u32, f32>,
}

impl<'a> LegCosts<'a> {
    fn new(base: &'a [f32]) -> LegCosts<'a> {
        LegCosts {
            base,
            searched: vec![0; base.len().div_ceil(64)],
            exact: HashMap::new(),
        }
    }

    #[inline]
    fn searched(&self, j: u32) -> bool {
        self.searched[j as usize >> 6] >> (j & 63) & 1 != 0
    }

    #[inline]
    fn get(&self, j: usize) -> f32 {
        if self.searched(j as u32) {
            self.exact[&(j as u32)]
        } else {
            self.base[j]
        }
    }

    /// Leg `j` searched, with the lower bound `c` (kept when above the graph's bound).
    fn set(&mut self, j: usize, c: f32) {
        self.searched[j >> 6] |= 1 << (j & 63);
        self.exact.insert(j as u32, self.base[j].max(c));
    }
}

/// The station graph by start station: the legs out of station index `k` are
/// `ptr[k]..ptr[k + 1]`, each entry `leg[e]` of the station graph, to station index `to[e]`.
#[derive(Debug, Clone)]
pub(super) struct StationOut {
    ptr: Vec<usize>,
    leg: Vec<u32>,
    to: Vec<u32>,
    /// The station graph's bound of each, in this order (read in turn, not at random).
    cost: Vec<f32>,
}

impl StationOut {
    pub(super) fn new(g: &StationGraph) -> StationOut {
        let ns = g.station.len();
        // the legs by start station, and the station each ends at
        let (ptr, leg) = csr(ns, &g.st_from);
        let mut end = vec![0u32; g.st_from.len()];
        for k in 0..ns {
            end[g.st_start[k]..g.st_start[k + 1]].fill(k as u32);
        }
        let to = leg.iter().map(|&j| end[j as usize]).collect();
        let cost = leg.iter().map(|&j| g.st_cost[j as usize]).collect();
        StationOut { ptr, leg, to, cost }
    }

    /// The least `first leg + legs + end` over the station graph with the leg costs `cost` and
    /// the ends `end`, from the first legs `starts` ((cost, station index)), in A* order on
    /// `hs` (a consistent bound: `h_S` over costs no larger): its value and its stations in
    /// order, each with the entry of the leg that reaches it (NONE for the first), then the
    /// last one again with NONE (its end). None when no station can end the trip.
    #[allow(clippy::type_complexity)]
    fn best_path(
        &self,
        starts: &[(f64, u32)],
        cost: &LegCosts,
        end: &[f64],
        hs: &[f64],
    ) -> Option<(f64, Vec<(u32, u32)>)> {
        let ns = end.len();
        let goal = ns as u32;
        let mut dist = vec![f64::INFINITY; ns + 1];
        let mut parent = vec![(NONE, NONE); ns + 1];
        let mut heap = BinaryHeap::new();
        for &(c, k) in starts {
            if c < dist[k as usize] && hs[k as usize].is_finite() {
                dist[k as usize] = c;
                heap.push(Entry(c + hs[k as usize], k));
            }
        }
        let mut settled = vec![false; ns + 1];
        while let Some(Entry(_, k)) = heap.pop() {
            if k == goal {
                break;
            }
            let ku = k as usize;
            if settled[ku] {
                continue;
            }
            settled[ku] = true;
            let d = dist[ku];
            if end[ku].is_finite() && d + end[ku] < dist[ns] {
                dist[ns] = d + end[ku];
                parent[ns] = (k, NONE);
                heap.push(Entry(dist[ns], goal));
            }
            for e in self.ptr[ku]..self.ptr[ku + 1] {
                let to = self.to[e] as usize;
                let c = if cost.searched(self.leg[e]) {
                    cost.exact[&self.leg[e]]
                } else {
                    self.cost[e]
                };
                let nd = d + c as f64;
                if nd < dist[to] && hs[to].is_finite() {
                    dist[to] = nd;
                    parent[to] = (k, self.leg[e]);
                    heap.push(Entry(nd + hs[to], to as u32));
                }
            }
        }
        if !dist[ns].is_finite() {
            return None;
        }
        // back from the end: (station, entry reaching it)
        let last = parent[ns].0;
        let mut path = vec![(last, NONE)];
        let mut k = last;
        loop {
            let (p, j) = parent[k as usize];
            path.push((k, j));
            if p == NONE {
                break;
            }
            k = p;
        }
        path.reverse();
        Some((dist[ns], path))
    }
}

//! One station's region of the station graph (`bounds.rs`): the reverse searches from station
//! `S'` that give, for every node `x` from which every drone could reach `S'` on a full battery,
//! the leg bounds `tau`, `tau + makespan_lb`, `comb` and `comb2`.
//!
//! The first search (drone 0's least energy, cut at a full battery) runs over the whole network
//! and finds the nodes any leg to `S'` can use. The others run over those nodes only, so they
//! run on a **local copy** of that part of the network: its nodes numbered in the order of their
//! global numbers, its reverse services in their global order, and the weights of each copied
//! into one array (`LocalGraph`). The per-node arrays of the searches then hold a few thousand
//! entries, which stay in the core's caches, instead of one entry per node of the city.
//!
//! **One search for all the lanes.** Drone `i`'s least energy (`i >= 1`, cut at its full
//! battery) is searched over the nodes where drones `0..i` all have a finite one, and `comb`,
//! `comb2` and `tau` (unlimited) over the nodes where every drone has one (the reach). Those
//! lanes (`n - 1 + 2` or `+ 3` of them) run together as one label-correcting search over
//! distance vectors ([`LocalGraph::search_lanes`]), which relaxes every lane of a service at
//! once and takes each node from one queue, where separate Dijkstras took it once per lane
//! (they were three quarters of the build).
//!
//! The copy and the joint search change no number. Each weight is the same expression of the
//! same values, every lane relaxes the same services over the same nodes, and each distance is
//! the least of the same sums as a Dijkstra's over the whole network (`region_tests.rs` holds
//! the two equal, entry for entry, against plain Dijkstras).

use super::bounds::{f32_down, makespan_lb, Scratch};
use super::labels::NONE;
use super::network::{Composer, Reverse};
use super::radix::{node_key, relax_lanes, BinaryNodeHeap, NodeQueue};

/// One region: (node, tau, cost, comb, comb2) per node in reach, the stations first, and how
/// many stations lead.
pub(super) type Region = (Vec<(u32, f32, f32, f32, f32)>, u32);

/// The part of the reverse network that drone 0 reaches, numbered locally (see the module).
#[derive(Default)]
pub(super) struct LocalGraph {
    /// Local node -> global node, ascending.
    nodes: Vec<u32>,
    /// Reverse CSR over the local nodes: the services into local node `x` are
    /// `indptr[x]..indptr[x + 1]`, each from local node `from[r]`.
    indptr: Vec<u32>,
    from: Vec<u32>,
    /// The transpose: the local services `r` whose `from[r]` is local node `y` are
    /// `pull[pull_ptr[y]..pull_ptr[y + 1]]`, as `(x, r)` (`r` into `x`).
    pull_ptr: Vec<u32>,
    pull: Vec<(u32, u32)>,
    /// The lanes' weights per local service, `w[r * nl + l]` (`nl` lanes): drones `1..n` (J),
    /// then `comb`, `comb2` (when used) and the travel time (s).
    w: Vec<f64>,
    /// Per lane: the limit (a full battery for a drone, INF for the others).
    limit: Vec<f64>,
    /// The lanes' distances, `dv[x * nl + l]`, and per node the key of its live queue entry
    /// (`u32::MAX`: none).
    dv: Vec<f64>,
    qkey: Vec<u32>,
    /// Per node: a relaxation into it left out a lane it did not allow yet, in which its
    /// source had a value.
    blocked: Vec<bool>,
    /// The nodes in reach (finite `tau`), in the order reached.
    touched: Vec<u32>,
    heap: BinaryNodeHeap,
}

impl LocalGraph {
    /// How many drone lanes (`0..nd`) lead at local node `y` with finite values: lane `l < nd`
    /// may be set at `y` when it is at least `l`, the other lanes when it is `nd`.
    #[inline]
    fn finite_drones(dv: &[f64], y: usize, nl: usize, nd: usize) -> usize {
        let v = &dv[y * nl..y * nl + nd];
        v.iter().position(|d| !d.is_finite()).unwrap_or(nd)
    }

    /// Lane `l` at `y` from every service out of `y` in the search's direction (`pull`): the
    /// least of `dv[x][l] + w[r][l]` within the lane's limit; true when it lowered the value.
    #[inline]
    fn pull_lane(&mut self, y: usize, l: usize, nl: usize) -> bool {
        let mut best = self.dv[y * nl + l];
        for &(x, r) in &self.pull[self.pull_ptr[y] as usize..self.pull_ptr[y + 1] as usize] {
            let nd = self.dv[x as usize * nl + l] + self.w[r as usize * nl + l];
            if nd <= self.limit[l] && nd < best {
                best = nd;
            }
        }
        let lower = best < self.dv[y * nl + l];
        self.dv[y * nl + l] = best;
        lower
    }

    /// Lanes newly allowed at `y` (its leading finite drone lanes went from `was` up): each
    /// takes its value from all of `y`'s services at once (a relaxation from one service set
    /// it, or it was not set at all), which may allow more. True when a value was lowered.
    fn unlock(&mut self, y: usize, was: usize, nl: usize, nd: usize) -> bool {
        let mut lower = false;
        let mut l = was + 1;
        while l < nd && l <= Self::finite_drones(&self.dv, y, nl, nd) {
            lower |= self.pull_lane(y, l, nl);
            l += 1;
        }
        if was < nd && Self::finite_drones(&self.dv, y, nl, nd) == nd {
            for l in nd..nl {
                lower |= self.pull_lane(y, l, nl);
            }
        }
        lower
    }

    /// The `nl` lanes from local node `src` in one search (see the module), `nd` of them the
    /// drones after the first: label correcting over distance vectors, in the order of the
    /// first lane's key ([`BinaryNodeHeap`]; a node whose lanes drop after it was taken is queued
    /// again, at no less than the last key taken). Lane `l < nd` is set only at nodes where
    /// lanes `0..l` are finite, and the others only where all `nd` are; a node's first finite
    /// value in a lane may allow the next, which then takes its value from all the node's
    /// services (`unlock`) if a relaxation left it out before (`blocked`). When the queue is
    /// empty every lane holds, at every node it may be set at, the least sum over paths
    /// through such nodes within its limit, as its own Dijkstra would: a value is only ever
    /// lowered, each lowering is relaxed from after it, a node's services are read again when
    /// a lane is allowed there after one was left out, and the sum along a path is formed in
    /// the same order.
    fn search_lanes(&mut self, src: u32, nl: usize, nd: usize) {
        let nn = self.nodes.len();
        self.dv.clear();
        self.dv.resize(nn * nl, f64::INFINITY);
        self.qkey.clear();
        self.qkey.resize(nn, u32::MAX);
        self.blocked.clear();
        self.blocked.resize(nn, false);
        self.touched.clear();
        self.heap.clear();
        let s = src as usize;
        self.dv[s * nl..(s + 1) * nl].fill(0.0);
        self.touched.push(src);
        self.qkey[s] = node_key(0.0);
        self.heap.push(self.qkey[s], src);
        let mut d = vec![0.0; nl];
        while let Some((k, x)) = self.heap.pop() {
            let x = x as usize;
            if self.qkey[x] != k {
                continue; // superseded by an entry of lower key
            }
            self.qkey[x] = u32::MAX;
            d.copy_from_slice(&self.dv[x * nl..(x + 1) * nl]);
            for r in self.indptr[x] as usize..self.indptr[x + 1] as usize {
                let y = self.from[r] as usize;
                if self.dv[y * nl + nl - 1].is_finite() {
                    // in reach (a finite `tau` needs every drone's): every lane may be set
                    let (wr, dy) = (
                        &self.w[r * nl..(r + 1) * nl],
                        &mut self.dv[y * nl..(y + 1) * nl],
                    );
                    if relax_lanes(&d, wr, &self.limit, dy) {
                        let ky = node_key(dy[0]);
                        self.heap.requeue(&mut self.qkey[y], ky, k, y as u32);
                    }
                    continue;
                }
                let was = Self::finite_drones(&self.dv, y, nl, nd);
                let (wr, dy) = (
                    &self.w[r * nl..(r + 1) * nl],
                    &mut self.dv[y * nl..(y + 1) * nl],
                );
                // the drone lanes in order, each while the ones before it are finite at y
                let mut lower = false;
                let mut fin = was;
                for l in 0..nd {
                    if l > fin {
                        break;
                    }
                    let nd_ = d[l] + wr[l];
                    if nd_ <= self.limit[l] && nd_ < dy[l] {
                        dy[l] = nd_;
                        lower = true;
                    }
                    if l == fin && dy[l].is_finite() {
                        fin += 1;
                    }
                }
                if fin == nd {
                    for l in nd..nl {
                        let nd_ = d[l] + wr[l];
                        if nd_ < dy[l] {
                            dy[l] = nd_;
                            lower = true;
                        }
                    }
                }
                // a lane allowed only now at y takes its value from y's other services when
                // one of them was relaxed while it was not allowed (the flag); else this
                // relaxation gave it the least of the services taken so far
                if fin > was && self.blocked[y] {
                    lower |= self.unlock(y, was, nl, nd);
                }
                if fin < nd {
                    // lanes left out here that x has a value in
                    let next = if fin + 1 < nd { fin + 1 } else { nl - 1 };
                    if d[next].is_finite() {
                        self.blocked[y] = true;
                    }
                }
                if lower {
                    if self.dv[y * nl + nl - 1].is_finite() {
                        self.touched.push(y as u32); // (it was not before)
                    }
                    let ky = node_key(self.dv[y * nl]);
                    self.heap.requeue(&mut self.qkey[y], ky, k, y as u32);
                }
            }
        }
    }
}

impl Composer {
    /// The reverse region of station `dst` (see [`StationGraph`](super::bounds::StationGraph)
    /// and the module): `sc` is the whole network's scratch (for drone 0), `lg` the local
    /// graph's, reused from station to station.
    pub(super) fn region(
        &self,
        rev: &Reverse,
        dst: usize,
        sc: &mut Scratch,
        lg: &mut LocalGraph,
        smallest: &[f64],
    ) -> Region {
        let n = self.n_drones;
        // drone 0's least energy from each node to dst, cut at a full battery, over the whole
        // network: the nodes it reaches are the only ones a leg to dst can use
        let lim0 = self.full_j[0] * (1.0 + 1e-9);
        self.reverse_on(rev, sc, &[(dst, 0.0)], lim0, |r| rev.drone(0)[r], |_| true);
        let p = self.power_w[dst];
        let k = self.pads[dst] as usize;
        let kp = k.max(1) as f64 * p;
        let c = n.div_ceil(k.max(1));
        let with_comb2 = !smallest.is_empty();
        // the lanes: drones 1.. (their energies), then travel plus node time along one path:
        // the node time is at least the sum of the jobs over the pads, so a leg costs at least
        // the least sum of t_s + e_s / (k P) over a path (`comb`: it sees the trade of a slower
        // path for less charging); the node time is also at least the sum of the ceil(n / k)
        // smallest jobs (some pad takes that many), a superadditive function: over a path at
        // least the sum over the services of the ceil(n / k) smallest drone energies (`comb2`,
        // with `smallest`, when usable); and the travel time (`tau`)
        let nd = n - 1;
        let nl = nd + 2 + usize::from(with_comb2);
        self.copy_local(rev, sc, lg, (kp, p, c, nl), smallest);
        // local number of dst: the nodes are ascending
        let src = lg.nodes.partition_point(|&g| (g as usize) < dst) as u32;
        lg.limit.clear();
        lg.limit
            .extend((1..n).map(|i| self.full_j[i] * (1.0 + 1e-9)));
        lg.limit.resize(nl, f64::INFINITY);
        lg.search_lanes(src, nl, nd);
        let mut jobs = vec![0.0; n];
        // the stations first, then the other nodes
        let mut out = Vec::with_capacity(lg.touched.len());
        let is_st = |x: usize| self.is_station(x) && x != dst;
        let mut n_st = 0;
        for stations in [true, false] {
            if !stations {
                n_st = out.len() as u32;
            }
            for &j in &lg.touched {
                let j = j as usize;
                let x = lg.nodes[j];
                let xu = x as usize;
                if is_st(xu) != stations {
                    continue;
                }
                let v = &lg.dv[j * nl..(j + 1) * nl];
                jobs[0] = sc.dist[xu] / p;
                for (i, job) in jobs.iter_mut().enumerate().skip(1) {
                    *job = v[i - 1] / p;
                }
                let tau = v[nl - 1];
                let m2 = if with_comb2 { v[nd + 1] } else { 0.0 };
                let cm = v[nd];
                let cost = (tau + makespan_lb(&jobs, k)).max(cm).max(m2) * (1.0 - 1e-10);
                let e = (
                    x,
                    f32_down(tau),
                    f32_down(cost),
                    f32_down(cm * (1.0 - 1e-10)),
                    f32_down(m2 * (1.0 - 1e-10)),
                );
                out.push(e);
            }
        }
        (out, n_st)
    }

    /// Copies the nodes drone 0 reached (`sc.touched`) and the reverse services between them
    /// into `lg`, with their `nl` weights: drones 1.., then `t + e / kp`, `t + smallest_c / p`
    /// (when `smallest` is not empty) and `t`, each the expression the search over the whole
    /// network used (read from `rev.side`); and the transpose of the local services.
    fn copy_local(
        &self,
        rev: &Reverse,
        sc: &mut Scratch,
        lg: &mut LocalGraph,
        (kp, p, c, nl): (f64, f64, usize, usize),
        smallest: &[f64],
    ) {
        let n = self.n_drones;
        let with_comb2 = !smallest.is_empty();
        if sc.local.len() < self.n_nodes {
            sc.local.resize(self.n_nodes, NONE);
        }
        lg.nodes.clear();
        lg.nodes.extend_from_slice(sc.touched());
        lg.nodes.sort_unstable();
        let local = &mut sc.local;
        for (j, &g) in lg.nodes.iter().enumerate() {
            local[g as usize] = j as u32;
        }
        lg.indptr.clear();
        lg.indptr.push(0);
        lg.from.clear();
        lg.w.clear();
        let nn = lg.nodes.len();
        lg.pull_ptr.clear();
        lg.pull_ptr.resize(nn + 2, 0);
        for &g in &lg.nodes {
            let g = g as usize;
            for r in rev.indptr[g]..rev.indptr[g + 1] {
                let y = local[rev.from[r] as usize];
                if y != NONE {
                    lg.from.push(y);
                    lg.pull_ptr[y as usize + 2] += 1;
                    let g = &rev.side[r * (n + 2)..(r + 1) * (n + 2)];
                    let (time, energy) = (g[0], g[n + 1]);
                    lg.w.extend_from_slice(&g[2..n + 1]);
                    lg.w.push(time + energy / kp);
                    if with_comb2 {
                        lg.w.push(time + smallest[r * (n + 1) + c] / p);
                    }
                    lg.w.push(time);
                }
            }
            lg.indptr.push(lg.from.len() as u32);
        }
        debug_assert_eq!(lg.w.len(), lg.from.len() * nl);
        for &g in &lg.nodes {
            local[g as usize] = NONE;
        }
        // the transpose, by counting: pull_ptr[y + 1] is where y's entries start
        for y in 0..nn {
            lg.pull_ptr[y + 2] += lg.pull_ptr[y + 1];
        }
        lg.pull.clear();
        lg.pull.resize(lg.from.len(), (0, 0));
        for x in 0..nn {
            for r in lg.indptr[x] as usize..lg.indptr[x + 1] as usize {
                let y = lg.from[r] as usize;
                let at = &mut lg.pull_ptr[y + 1];
                lg.pull[*at as usize] = (x as u32, r as u32);
                *at += 1;
            }
        }
        lg.pull_ptr.pop();
    }
}

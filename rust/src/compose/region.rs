//! One station's region of the station graph (`bounds.rs`): the reverse searches from station
//! `S'` that give, for every node `x` from which every drone could reach `S'` on a full battery,
//! the leg bounds `tau`, `tau + makespan_lb`, `comb` and `comb2`.
//!
//! The first search (drone 0's least energy, cut at a full battery) runs over the whole network
//! and finds the nodes any leg to `S'` can use. The other seven (drones 1.., `comb`, `comb2`,
//! `tau`) run over those nodes only, so they run on a **local copy** of that part of the
//! network: its nodes numbered in the order of their global numbers, its reverse services in
//! their global order, and the seven weights of each copied into arrays of their own
//! (`LocalGraph`). The per-node arrays of the searches then hold a few thousand entries, which
//! stay in the core's caches, instead of one entry per node of the city.
//!
//! The copy changes no number. Each weight is the same expression of the same values, and every
//! search relaxes the same services, so each distance is the least of the same sums as over the
//! whole network (`region_tests.rs` holds the two equal, entry for entry).

use super::bounds::{f32_down, makespan_lb, Scratch};
use super::labels::NONE;
use super::network::{Composer, Reverse};
use super::radix::RadixHeap;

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
    /// The weights of local service `r`, one array per weight: `w[k * m + r]` (`m` services):
    /// `k < n - 1`: drone `k + 1`'s energy (J); then the `comb` weight, the `comb2` weight (when
    /// used) and the travel time (s).
    w: Vec<f64>,
    m: usize,
    /// The searches' scratch, over the local nodes.
    dist: Vec<f64>,
    touched: Vec<u32>,
    heap: RadixHeap,
    reach: Vec<bool>,
    energy: Vec<f64>,
    comb: Vec<f64>,
    comb2: Vec<f64>,
}

impl LocalGraph {
    /// A reverse Dijkstra from local node `src` with the weights `k`, up to `limit`, over the
    /// local nodes in `reach` (all when `use_reach` is false); the result is in `dist` for the
    /// nodes in `touched` (INF elsewhere). The loop of [`Composer::reverse_limited`], on the
    /// local arrays.
    fn search(&mut self, src: u32, k: usize, limit: f64, use_reach: bool) {
        for &x in &self.touched {
            self.dist[x as usize] = f64::INFINITY;
        }
        self.touched.clear();
        self.heap.clear();
        let m = self.m;
        let (w, from, indptr) = (&self.w[k * m..(k + 1) * m], &self.from, &self.indptr);
        let (dist, touched, heap, reach) = (
            &mut self.dist,
            &mut self.touched,
            &mut self.heap,
            &self.reach,
        );
        dist[src as usize] = 0.0;
        touched.push(src);
        heap.push(0.0, src);
        while let Some((d, x)) = heap.pop() {
            let x = x as usize;
            if d > dist[x] {
                continue;
            }
            for r in indptr[x] as usize..indptr[x + 1] as usize {
                let y = from[r] as usize;
                let nd = d + w[r];
                if nd <= limit && nd < dist[y] && (!use_reach || reach[y]) {
                    if !dist[y].is_finite() {
                        touched.push(y as u32);
                    }
                    dist[y] = nd;
                    heap.push(nd, y as u32);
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
        self.copy_local(rev, sc, lg, (kp, p, c), smallest);
        let nl = lg.nodes.len();
        // local number of dst: the nodes are ascending
        let src = lg.nodes.partition_point(|&g| (g as usize) < dst) as u32;
        // drone 0's energies, then the reach: the nodes every drone before reaches
        lg.energy.clear();
        lg.energy.resize(nl * n, f64::INFINITY);
        lg.reach.clear();
        lg.reach.resize(nl, true);
        for (j, &g) in lg.nodes.iter().enumerate() {
            lg.energy[j * n] = sc.dist[g as usize];
        }
        for i in 1..n {
            let lim = self.full_j[i] * (1.0 + 1e-9);
            lg.search(src, i - 1, lim, true);
            for j in 0..nl {
                let d = lg.dist[j];
                lg.energy[j * n + i] = d;
                lg.reach[j] = lg.reach[j] && d.is_finite();
            }
        }
        // travel plus node time along one path: the node time is at least the sum of the jobs
        // over the pads, so a leg costs at least the least sum of t_s + e_s / (k P) over a path
        // (this one sees the trade of a slower path for less charging)
        lg.search(src, n - 1, f64::INFINITY, true);
        lg.comb.clear();
        lg.comb.extend_from_slice(&lg.dist[..nl]);
        // the node time is also at least the sum of the ceil(n / k) smallest jobs (some pad
        // takes that many), a superadditive function: over a path it is at least the sum over
        // the services of the ceil(n / k) smallest drone energies (`smallest`, when usable)
        lg.comb2.clear();
        if with_comb2 {
            lg.search(src, n, f64::INFINITY, true);
            lg.comb2.extend_from_slice(&lg.dist[..nl]);
        }
        let tau_w = if with_comb2 { n + 1 } else { n };
        lg.search(src, tau_w, f64::INFINITY, true);
        let mut jobs = vec![0.0; n];
        let mut st = vec![];
        let mut other = vec![];
        for &j in &lg.touched {
            let j = j as usize;
            let x = lg.nodes[j];
            let xu = x as usize;
            for (i, job) in jobs.iter_mut().enumerate() {
                *job = lg.energy[j * n + i] / p;
            }
            let tau = lg.dist[j];
            let m2 = if with_comb2 { lg.comb2[j] } else { 0.0 };
            let cm = lg.comb[j];
            let cost = (tau + makespan_lb(&jobs, k)).max(cm).max(m2) * (1.0 - 1e-10);
            let e = (
                x,
                f32_down(tau),
                f32_down(cost),
                f32_down(cm * (1.0 - 1e-10)),
                f32_down(m2 * (1.0 - 1e-10)),
            );
            if self.is_station(xu) && xu != dst {
                st.push(e);
            } else {
                other.push(e);
            }
        }
        let n_st = st.len() as u32;
        st.extend(other);
        (st, n_st)
    }

    /// Copies the nodes drone 0 reached (`sc.touched`) and the reverse services between them
    /// into `lg`, with their weights: drones 1.., then `t + e / kp`, `t + smallest_c / p` (when
    /// `smallest` is not empty) and `t`, each the expression the search over the whole network
    /// used.
    fn copy_local(
        &self,
        rev: &Reverse,
        sc: &mut Scratch,
        lg: &mut LocalGraph,
        (kp, p, c): (f64, f64, usize),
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
        let mut svc: Vec<usize> = Vec::new();
        for &g in &lg.nodes {
            let g = g as usize;
            for r in rev.indptr[g]..rev.indptr[g + 1] {
                let y = local[rev.from[r] as usize];
                if y != NONE {
                    lg.from.push(y);
                    svc.push(r);
                }
            }
            lg.indptr.push(lg.from.len() as u32);
        }
        let m = svc.len();
        lg.m = m;
        let nw = n + 1 + usize::from(with_comb2);
        lg.w.clear();
        lg.w.resize(nw * m, 0.0);
        for i in 1..n {
            let d = rev.drone(i);
            let out = &mut lg.w[(i - 1) * m..i * m];
            for (o, &r) in out.iter_mut().zip(&svc) {
                *o = d[r];
            }
        }
        let mut k = n - 1;
        {
            let out = &mut lg.w[k * m..(k + 1) * m];
            for (o, &r) in out.iter_mut().zip(&svc) {
                *o = rev.time[r] + rev.energy[r] / kp;
            }
        }
        k += 1;
        if with_comb2 {
            let out = &mut lg.w[k * m..(k + 1) * m];
            for (o, &r) in out.iter_mut().zip(&svc) {
                *o = rev.time[r] + smallest[r * (n + 1) + c] / p;
            }
            k += 1;
        }
        let out = &mut lg.w[k * m..(k + 1) * m];
        for (o, &r) in out.iter_mut().zip(&svc) {
            *o = rev.time[r];
        }
        for &g in &lg.nodes {
            local[g as usize] = NONE;
        }
        let nl = lg.nodes.len();
        lg.dist.clear();
        lg.dist.resize(nl, f64::INFINITY);
        lg.touched.clear();
    }
}

//! The station graph's network with its chains contracted (`bounds.rs`).
//!
//! The search stores labels only where a flight through a chain ends (`pendant.rs`): at the
//! *vertices*, the stations and the nodes that stay after the pendant trees are stripped and
//! that some service reaches without a chain to fly on. The station graph's bounds are needed there, so its
//! region searches run over the vertices alone, joined by one edge per flight from a vertex
//! through a chain to the next vertex (weights summed along it). No leg to a station needs a
//! U-turn, a pendant tree or a chain node to end on, so the least weights between vertices are
//! those of the whole network.
//!
//! A label off the vertices (a source or a target inside a chain or a pendant tree, or the
//! chain of parents between) takes its bounds from the vertices its flights reach first
//! ([`Composer::derived_stop_bounds`]).

use super::labels::NONE;
use super::network::{csr, Composer, Reverse};

/// The contracted network of [`Composer::contracted`].
#[derive(Debug, Clone)]
pub(super) struct Contracted {
    /// Reverse adjacency over the vertices (`Reverse::svc`: the flight's index).
    pub(super) rev: Reverse,
    /// Per reverse edge, prefix sums of its services' drone energies in ascending order,
    /// summed over its services (`n + 1` per edge); empty when some drone flies a service of
    /// positive length for nothing (see `build_station_graph`).
    pub(super) smallest: Vec<f64>,
    /// Per node: a vertex.
    pub(super) vertex: Vec<bool>,
}

impl Composer {
    /// Whether node `x` is a vertex of the contracted network (see the module).
    pub(super) fn vertex_flags(&self) -> Vec<bool> {
        // every station (a completion may charge where it stands)
        let mut vertex: Vec<bool> = (0..self.n_nodes).map(|x| self.is_station(x)).collect();
        let core = |x: usize| self.pendant.is_empty() || self.pendant[x] == NONE;
        for s in 0..self.n_services {
            let y = self.v[s] as usize;
            if core(y) && (self.chain.is_empty() || self.chain[s] == NONE) {
                vertex[y] = true;
            }
        }
        vertex
    }

    /// The flight from a vertex that starts with service `s`: its services (through the
    /// chain), or None when one of them is not flyable for the bounds or it loops.
    fn flight(&self, s: usize, fly: &[bool], out: &mut Vec<u32>) -> bool {
        out.clear();
        let mut s = s;
        loop {
            if !fly[s] || out.len() > self.n_nodes {
                return false;
            }
            out.push(s as u32);
            if self.chain.is_empty() || self.chain[s] == NONE {
                return true;
            }
            s = self.chain[s] as usize;
        }
    }

    /// The contracted network (see the module), with `bound_fly` the services the bounds use.
    pub(super) fn contracted(&self, bound_fly: &[bool]) -> Contracted {
        let n = self.n_drones;
        let vertex = self.vertex_flags();
        let core = |x: usize| self.pendant.is_empty() || self.pendant[x] == NONE;
        let (mut mu, mut mv, mut mt, mut me) = (vec![], vec![], vec![], vec![]);
        let (mut md, mut ms) = (vec![], vec![]);
        let mut usable = true;
        let mut path = vec![];
        let mut e = vec![0.0; n];
        let mut pre = vec![0.0; n + 1];
        for (a, _) in vertex.iter().enumerate().filter(|(_, &v)| v) {
            for &s in &self.adj[self.indptr[a]..self.indptr[a + 1]] {
                let s = s as usize;
                let y = self.v[s] as usize;
                if y == a || !core(y) || !self.flight(s, bound_fly, &mut path) {
                    continue;
                }
                let (mut t, mut en) = (0.0, 0.0);
                let mut dj = vec![0.0; n];
                let mut sm = vec![0.0; n + 1];
                for &p in &path {
                    let p = p as usize;
                    t += self.time_s[p];
                    en += self.energy_j[p];
                    e.copy_from_slice(self.e_bound(p));
                    for i in 0..n {
                        dj[i] += e[i];
                    }
                    e.sort_unstable_by(f64::total_cmp);
                    usable &= self.time_s[p] == 0.0 || e[0] > 0.0;
                    for i in 0..n {
                        pre[i + 1] = pre[i] + e[i];
                    }
                    for c in 0..=n {
                        sm[c] += pre[c];
                    }
                }
                mu.push(a as u32);
                mv.push(self.v[*path.last().expect("a flight") as usize]);
                mt.push(t);
                me.push(en);
                md.extend_from_slice(&dj);
                ms.push(sm);
            }
        }
        let (rindptr, radj) = csr(self.n_nodes, &mv);
        let fly = vec![true; mu.len()];
        let rev = Reverse::new(self.n_nodes, n, &rindptr, &radj, &mu, &fly, &mt, &me, &md);
        let smallest = if usable {
            rev.svc
                .iter()
                .flat_map(|&m| ms[m as usize].iter().copied())
                .collect()
        } else {
            vec![]
        };
        Contracted {
            rev,
            smallest,
            vertex,
        }
    }

    /// The stop-aware bounds of a node `x` off the vertices ([`Composer::node_stop_bounds`]):
    /// every completion from `x` leaves by one of its flights to a vertex `j` (a pendant node
    /// first climbs its chain of parents), with no station on the way, so it costs at least
    /// the flight plus `j`'s bounds: `tau` and `cost` grow by at least the flight's time, `comb`
    /// by its time plus its swarm energy over `k_max P_max`, `comb2` by its time plus the
    /// `ceil(n / k_max)` smallest drone energies of each service over `P_max`.
    pub(super) fn derived_stop_bounds(&self, hs: &[f64], x: usize) -> [f64; 4] {
        let n = self.n_drones;
        let kp = self.max_pads.max(1) as f64 * self.max_power_w;
        let c = n.div_ceil(self.max_pads.max(1));
        let fly = match &self.rot {
            None => &self.flyable,
            Some(r) => &r.flyable,
        };
        let mut e = vec![0.0; n];
        // the lower-bound weights of service s: (time, comb, comb2)
        let mut weights = |s: usize| -> [f64; 3] {
            e.copy_from_slice(self.e_bound(s));
            e.sort_unstable_by(f64::total_cmp);
            let t = self.time_s[s];
            let small: f64 = e[..c].iter().sum();
            [t, t + self.energy_j[s] / kp, t + small / self.max_power_w]
        };
        // a pendant node: up its chain of parents (the least weight over parallel services)
        let mut acc = [0.0f64; 3];
        let mut x = x;
        while !self.pendant.is_empty() && self.pendant[x] != NONE {
            let p = self.pendant[x];
            let mut best = [f64::INFINITY; 3];
            for &s in &self.adj[self.indptr[x]..self.indptr[x + 1]] {
                let s = s as usize;
                if self.v[s] == p && fly[s] {
                    let w = weights(s);
                    for k in 0..3 {
                        best[k] = best[k].min(w[k]);
                    }
                }
            }
            for k in 0..3 {
                acc[k] += best[k];
            }
            x = p as usize;
        }
        let g = self.station_graph();
        if g.is_vertex(x) {
            return add(self.node_stop_bounds(hs, x), acc);
        }
        // its flights to the vertices
        let mut out = [f64::INFINITY; 4];
        let mut path = vec![];
        for &s in &self.adj[self.indptr[x]..self.indptr[x + 1]] {
            let s = s as usize;
            let y = self.v[s] as usize;
            let core = self.pendant.is_empty() || self.pendant[y] == NONE;
            if y == x || !core || !self.flight(s, fly, &mut path) {
                continue;
            }
            let mut w = acc;
            for &p in &path {
                let ws = weights(p as usize);
                for k in 0..3 {
                    w[k] += ws[k];
                }
            }
            let j = self.v[*path.last().expect("a flight") as usize] as usize;
            let b = add(self.node_stop_bounds(hs, j), w);
            for k in 0..4 {
                out[k] = out[k].min(b[k]);
            }
        }
        out
    }
}

/// `b` plus the flight's weights `(time, comb, comb2)`: `[cost, tau] + time`, `comb + comb`,
/// `comb2 + comb2`, each weight lowered by a relative 1e-10 (as the stored bounds are) so that
/// rounding in its sum never lifts a bound above a leg's cost.
fn add(b: [f64; 4], w: [f64; 3]) -> [f64; 4] {
    let w = w.map(|x| x * (1.0 - 1e-10));
    [b[0] + w[0], b[1] + w[0], b[2] + w[1], b[3] + w[2]]
}

//! The two baselines of the exact search (also its incumbents): Dijkstra on travel time then a
//! battery check, and Dijkstra on travel plus node time with one label per node.

use std::collections::BinaryHeap;

use super::labels::{Arena, Key1, Key2, CHARGE, NONE};
use super::network::Composer;
use super::route::{Route, Status};

impl Composer {
    /// Dijkstra on travel time over the services with safe wind (battery ignored), then the path
    /// is flown with charging only where needed (see [`Method::DijkstraThenCheck`](super::Method::DijkstraThenCheck)).
    pub(super) fn dijkstra_then_check(&self, source: usize, target: usize) -> Route {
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
    /// [`Method::DijkstraNodeTime`](super::Method::DijkstraNodeTime)).
    pub(super) fn dijkstra_node_time(&self, source: usize, target: usize) -> Route {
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

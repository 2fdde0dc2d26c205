//! The searches over several lanes at once against the same searches one by one, written out
//! plainly: the regions on the local graph (`region.rs`), the same entries bit for bit, the
//! stations first; and the target's lanes (`Composer::target_lanes`).

use super::bounds::{f32_down, makespan_lb, Scratch};
use super::contract::Contracted;
use super::labels::NONE;
use super::network::{Composer, Reverse};
use super::region::{LocalGraph, Region};
use super::tests::{multi_stop_grid, xorshift};
use crate::select::Mode;

/// A reverse Dijkstra over `rev` from `dst`, written out plainly: a binary heap of exact keys,
/// each node settled once, up to `limit`, over the nodes `allowed`.
fn plain_dijkstra(
    nn: usize,
    rev: &Reverse,
    dst: usize,
    limit: f64,
    w: &dyn Fn(usize) -> f64,
    allowed: &dyn Fn(usize) -> bool,
) -> Vec<f64> {
    use std::cmp::Reverse as Min;
    let mut dist = vec![f64::INFINITY; nn];
    let mut done = vec![false; nn];
    let mut heap = std::collections::BinaryHeap::new();
    dist[dst] = 0.0;
    heap.push(Min((0.0f64.to_bits(), dst)));
    while let Some(Min((b, x))) = heap.pop() {
        if done[x] {
            continue;
        }
        done[x] = true;
        let d = f64::from_bits(b);
        for r in rev.indptr[x]..rev.indptr[x + 1] {
            let y = rev.from[r] as usize;
            let nd = d + w(r);
            if nd <= limit && nd < dist[y] && allowed(y) {
                dist[y] = nd;
                heap.push(Min((nd.to_bits(), y)));
            }
        }
    }
    dist
}

/// Station `dst`'s region by reverse Dijkstras over the whole (contracted) network, with
/// per-node arrays over every node: the build before the local graphs.
fn region_reference(c: &Composer, rev: &Reverse, dst: usize, smallest: &[f64]) -> Region {
    let (nn, n) = (c.n_nodes, c.n_drones);
    let mut energy = vec![f64::INFINITY; nn * n];
    let mut reach = vec![false; nn];
    for i in 0..n {
        let lim = c.full_j[i] * (1.0 + 1e-9);
        let before = reach.clone();
        let allowed = |y: usize| i == 0 || before[y];
        let d = plain_dijkstra(nn, rev, dst, lim, &|r| rev.drone(i)[r], &allowed);
        for x in 0..nn {
            energy[x * n + i] = if i == 0 || before[x] {
                d[x]
            } else {
                f64::INFINITY
            };
            reach[x] = (i == 0 || before[x]) && d[x].is_finite();
        }
    }
    let ok = |x: usize| reach[x];
    let (p, k) = (c.power_w[dst], c.pads[dst] as usize);
    let kp = k.max(1) as f64 * p;
    let run = |w: &dyn Fn(usize) -> f64| plain_dijkstra(nn, rev, dst, f64::INFINITY, w, &ok);
    let comb = run(&|r| rev.time[r] + rev.energy[r] / kp);
    let cc = n.div_ceil(k.max(1));
    let comb2 = if smallest.is_empty() {
        vec![0.0; nn]
    } else {
        run(&|r| rev.time[r] + smallest[r * (n + 1) + cc] / p)
    };
    let tau_all = run(&|r| rev.time[r]);
    let (mut st, mut other) = (vec![], vec![]);
    for xu in (0..nn).filter(|&x| tau_all[x].is_finite()) {
        let x = xu as u32;
        let jobs: Vec<f64> = (0..n).map(|i| energy[xu * n + i] / p).collect();
        let tau = tau_all[xu];
        let cost = (tau + makespan_lb(&jobs, k)).max(comb[xu]).max(comb2[xu]) * (1.0 - 1e-10);
        let e = (
            x,
            f32_down(tau),
            f32_down(cost),
            f32_down(comb[xu] * (1.0 - 1e-10)),
            f32_down(comb2[xu] * (1.0 - 1e-10)),
        );
        if c.is_station(xu) && xu != dst {
            st.push(e);
        } else {
            other.push(e);
        }
    }
    let n_st = st.len() as u32;
    st.extend(other);
    (st, n_st)
}

/// Every station's region on random multi-stop grids, both modes, the nodes numbered as given
/// and at random: the local graph's entries are the reference's, bit for bit (each part sorted
/// by node: the order in which a search reaches nodes of equal distance is not fixed). One
/// scratch and one local graph serve all the stations of a network, as in the build.
#[test]
fn local_regions_equal_the_whole_network_searches() {
    let mut rnd = xorshift(2718u64);
    let (mut regions, mut entries, mut with_comb2) = (0, 0, 0);
    for case in 0..12 {
        let net = multi_stop_grid(case, &mut rnd);
        let mode = [Mode::Adaptive, Mode::Fixed][case % 2];
        let order: Option<Vec<i64>> = (case % 3 == 2).then(|| {
            let mut o: Vec<i64> = (0..net.n as i64).collect();
            for i in (1..o.len()).rev() {
                o.swap(i, (rnd() % (i as u64 + 1)) as usize);
            }
            o
        });
        let c = net
            .ordered(super::tests::rule(mode), order.as_deref())
            .unwrap();
        let Contracted { rev, smallest, .. } = c.contracted(&c.flyable);
        with_comb2 += usize::from(!smallest.is_empty());
        let mut sc = Scratch::new(c.n_nodes);
        let mut lg = LocalGraph::default();
        for dst in (0..c.n_nodes).filter(|&x| c.is_station(x)) {
            let sorted = |(mut e, k): Region| {
                e[..k as usize].sort_by_key(|x| x.0);
                e[k as usize..].sort_by_key(|x| x.0);
                (e, k)
            };
            let got = sorted(c.region(&rev, dst, &mut sc, &mut lg, &smallest));
            let want = sorted(region_reference(&c, &rev, dst, &smallest));
            assert_eq!(
                got.1, want.1,
                "case {case}, station {dst}: stations leading"
            );
            assert_eq!(got.0.len(), want.0.len(), "case {case}, station {dst}");
            for (g, w) in got.0.iter().zip(&want.0) {
                let bits = |e: &(u32, f32, f32, f32, f32)| {
                    (
                        e.0,
                        e.1.to_bits(),
                        e.2.to_bits(),
                        e.3.to_bits(),
                        e.4.to_bits(),
                    )
                };
                assert_eq!(bits(g), bits(w), "case {case}, station {dst}");
            }
            regions += 1;
            entries += want.0.len();
        }
    }
    assert!(
        regions > 200 && entries > 5_000,
        "{regions} regions, {entries} entries"
    );
    assert!(with_comb2 >= 6, "comb2 used in {with_comb2} of 12 networks");
}

/// The target's travel times and per-drone energies from one search over their lanes equal, bit
/// for bit, a plain Dijkstra per lane (the drones' cut at a full battery), on random multi-stop
/// grids, both modes, at random targets; with every node a source, so the values derived inside
/// the pendant trees too.
#[test]
fn target_lanes_equal_one_dijkstra_per_lane() {
    let mut rnd = xorshift(1414u64);
    let (mut cut, mut derived) = (0, 0);
    for case in 0..12 {
        let net = multi_stop_grid(case, &mut rnd);
        let mode = [Mode::Adaptive, Mode::Fixed][case % 2];
        let c = net.ordered(super::tests::rule(mode), None).unwrap();
        let (nn, n) = (c.n_nodes, c.n_drones);
        for _ in 0..8 {
            let t = (rnd() % nn as u64) as usize;
            // every node a source: the values in the pendant trees are derived everywhere
            let all_nodes: Vec<usize> = (0..nn).collect();
            derived += c.pendant.iter().filter(|&&p| p != NONE).count();
            // the travel time in the Lagrangian lanes' search, in its own, and as chosen
            for shared in [Some(true), Some(false), None] {
                let lanes = c.target_lanes_with(t, true, &all_nodes, shared);
                let (h_t, target_j) = (&lanes.h_t, &lanes.target_j);
                let nl = c.lag_lanes.len();
                assert!(nl > 0, "case {case}: the Lagrangian lanes are on");
                assert_eq!(lanes.lag.len(), nn * nl);
                let all = |_: usize| true;
                let want_t = plain_dijkstra(nn, &c.rev, t, f64::INFINITY, &|r| c.rev.time[r], &all);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(h_t),
                    bits(&want_t),
                    "case {case}, target {t}, {shared:?}: h_t"
                );
                // the Lagrangian lanes: over the nodes from which every drone reaches the target
                let in_range = |y: usize| (0..n).all(|i| target_j[y * n + i].is_finite());
                for (l, &(i, lam)) in c.lag_lanes.iter().enumerate() {
                    let w = |r: usize| c.rev.time[r] + lam * c.rev.drone(i)[r];
                    let want = plain_dijkstra(nn, &c.rev, t, f64::INFINITY, &w, &in_range);
                    let got: Vec<f64> = (0..nn).map(|x| lanes.lag[x * nl + l]).collect();
                    assert_eq!(
                        bits(&got),
                        bits(&want),
                        "case {case}, target {t}, {shared:?}, lane {l}"
                    );
                }
                for i in 0..n {
                    let lim = c.full_j[i] * (1.0 + 1e-9);
                    let want = plain_dijkstra(nn, &c.rev, t, lim, &|r| c.rev.drone(i)[r], &all);
                    let got: Vec<f64> = (0..nn).map(|x| target_j[x * n + i]).collect();
                    assert_eq!(
                        bits(&got),
                        bits(&want),
                        "case {case}, target {t}, drone {i}"
                    );
                    cut += (0..nn)
                        .filter(|&x| want_t[x].is_finite() && !want[x].is_finite())
                        .count();
                }
            }
        }
    }
    assert!(
        cut > 0,
        "no node beyond a battery: the cut is not exercised"
    );
    assert!(
        derived > 0,
        "no pendant tree: the derived values are not exercised"
    );
}

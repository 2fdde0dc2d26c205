//! The exact legs (`legs.rs`) against exhaustive searches written out plainly, and the search
//! with them against the search without them.

use super::legs::{Forward, LegWork};
use super::network::Composer;
use super::options::{Method, RouteObjective};
use super::route::Status;
use super::tests::{multi_stop_grid, rule, xorshift};
use crate::select::Mode;

/// Every walk from `s` with full batteries over the flyable services, with no charge, on which
/// no drone goes below its reserve, kept as Pareto sets (time, battery) per node and expanded
/// to exhaustion in FIFO order (no bound, no order): the least `cost(t, battery)` on arrival
/// at `end`, whose arrivals are not expanded. INF when no walk arrives.
fn exhaustive(c: &Composer, s: usize, end: usize, cost: &dyn Fn(f64, &[f64]) -> f64) -> f64 {
    let n = c.n_drones;
    let mut sets: Vec<Vec<(f64, Vec<f64>)>> = vec![vec![]; c.n_nodes];
    let mut queue = std::collections::VecDeque::new();
    sets[s].push((0.0, c.full_j.clone()));
    queue.push_back((s, 0.0, c.full_j.clone()));
    let mut best = f64::INFINITY;
    while let Some((x, t, b)) = queue.pop_front() {
        // skip a label removed since it was queued
        if !sets[x].iter().any(|(u, a)| *u == t && *a == b) {
            continue;
        }
        for &sv in &c.adj[c.indptr[x]..c.indptr[x + 1]] {
            let sv = sv as usize;
            if !c.flyable[sv] {
                continue;
            }
            let e = c.e(sv);
            if (0..n).any(|i| e[i] > b[i]) {
                continue;
            }
            let nb: Vec<f64> = (0..n).map(|i| b[i] - e[i]).collect();
            let nt = t + c.time_s[sv];
            let y = c.v[sv] as usize;
            if y == end {
                best = best.min(cost(nt, &nb));
                continue;
            }
            let dominated =
                |u: f64, a: &[f64], t2: f64, b2: &[f64]| u <= t2 && (0..n).all(|i| a[i] >= b2[i]);
            if sets[y].iter().any(|(u, a)| dominated(*u, a, nt, &nb)) {
                continue;
            }
            sets[y].retain(|(u, a)| !dominated(nt, &nb, *u, a));
            sets[y].push((nt, nb.clone()));
            queue.push_back((y, nt, nb));
        }
    }
    best
}

fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

/// On random multi-stop grids, both modes: every searched leg between two stations of the
/// station graph costs what the exhaustive search gives (arrival plus the charge, as the search
/// charges it), and never less than the station graph's bound of it; every last leg from a
/// station to a target is the exhaustive least arrival time.
#[test]
fn legs_are_the_exhaustive_legs() {
    let mut rnd = xorshift(1618u64);
    let (mut legs, mut last, mut tighter) = (0, 0, 0);
    for case in 0..8 {
        let net = multi_stop_grid(case, &mut rnd);
        let mode = if case % 2 == 0 {
            Mode::Adaptive
        } else {
            Mode::Fixed
        };
        let c = net.ordered(rule(mode), None).unwrap();
        let g = c.station_graph();
        let net_c = g.net.as_ref().expect("kept for the fixed assignment");
        let fwd = Forward::new(net_c, c.n_nodes);
        let mut w = LegWork::new();
        for k in 0..g.station.len() {
            let dst = g.station[k] as usize;
            for j in (g.st_start[k]..g.st_start[k + 1]).step_by(3) {
                let s = g.station[g.st_from[j] as usize] as usize;
                let got = c.leg_cost((net_c, &fwd), s, dst, &mut w);
                let want = exhaustive(&c, s, dst, &|t, b| t + c.node_time(dst, b, &mut vec![]));
                assert!(
                    close(got, want),
                    "case {case} leg {s}->{dst}: {got} vs {want}"
                );
                assert!(
                    got >= g.st_cost[j] as f64,
                    "case {case} leg {s}->{dst}: {got} below its bound {}",
                    g.st_cost[j]
                );
                tighter += usize::from(got > g.st_cost[j] as f64 * (1.0 + 1e-6));
                legs += 1;
            }
        }
        for _ in 0..6 {
            let target = (rnd() % c.n_nodes as u64) as usize;
            let super::bounds::TargetLanes { h_t, target_j, lag } =
                c.target_lanes(target, true, &[]);
            assert!(!lag.is_empty());
            for k in (0..g.station.len()).step_by(2) {
                let s = g.station[k] as usize;
                if s == target {
                    continue;
                }
                let got = c.last_leg_cost(s, target, (&h_t, &target_j, &lag), &mut w);
                let plain = c.last_leg_cost(s, target, (&h_t, &target_j, &[]), &mut w);
                assert_eq!(
                    got.to_bits(),
                    plain.to_bits(),
                    "case {case} last leg {s}->{target}"
                );
                let want = exhaustive(&c, s, target, &|t, _| t);
                assert!(
                    close(got, want),
                    "case {case} last leg {s}->{target}: {got} vs {want}"
                );
                last += usize::from(want.is_finite());
            }
        }
    }
    assert!(legs > 300 && last > 100, "{legs} legs, {last} last legs");
    assert!(
        tighter * 2 > legs,
        "only {tighter} of {legs} legs above their bounds"
    );
}

/// The exact legs change the bounds, never the answer: on random multi-stop grids, both modes,
/// the search with them (the default), without them (`with_exact_legs(0)`) and with one leg
/// give the same status and delivery time, all proven optimal; the legs are searched on the
/// requests that must charge, and a budget of one leg is honoured.
#[test]
fn exact_legs_keep_the_optimum() {
    let mut rnd = xorshift(31415u64);
    let (mut compared, mut multi, mut refined) = (0, 0, 0);
    for case in 0..6 {
        let net = multi_stop_grid(case, &mut rnd);
        let n = net.n;
        let mode = if case % 2 == 0 {
            Mode::Adaptive
        } else {
            Mode::Fixed
        };
        let with = net.composer(mode);
        let mut without = with.clone();
        without.options = without.options.with_exact_legs(0);
        let mut one = with.clone();
        one.options = one.options.with_exact_legs(1);
        for _ in 0..25 {
            let (a, b) = ((rnd() % n as u64) as usize, (rnd() % n as u64) as usize);
            let r1 = with
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let r2 = without
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let r3 = one
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            assert_eq!(r1.status, r2.status, "case {case} {a}->{b}");
            assert_eq!(r1.status, r3.status, "case {case} {a}->{b}");
            if r1.status == Status::Ok {
                assert!(r1.optimal && r2.optimal && r3.optimal);
                for r in [&r1, &r3] {
                    let (p, q) = (r.total_time_s, r2.total_time_s);
                    assert!(
                        (p - q).abs() <= 1e-9 * q,
                        "case {case} {a}->{b}: {p} vs {q}"
                    );
                }
                compared += 1;
                multi += usize::from(r1.stops.len() >= 2);
            }
            if let Some((h_t, target_j, lag)) = must_charge(&with, a, b) {
                let cancel = crate::error::Cancel::new();
                if let Some((_, legs)) =
                    with.refined_station_bounds((a, b), (&h_t, &target_j, &lag), (&cancel, None))
                {
                    refined += usize::from(legs > 0);
                    let (_, one_leg) = one
                        .refined_station_bounds((a, b), (&h_t, &target_j, &lag), (&cancel, None))
                        .unwrap();
                    assert!(one_leg <= 1, "case {case} {a}->{b}: {one_leg} legs");
                }
            }
        }
    }
    assert!(compared >= 80, "{compared}");
    assert!(multi >= 20, "{multi}");
    assert!(refined >= 20, "{refined}");
}

/// The target's `h_t`, per-drone least energies and Lagrangian lanes when request `a -> b` must
/// charge (some drone's start battery is below its least energy to the target), else None.
type Lanes = (Vec<f64>, Vec<f64>, Vec<f64>);
fn must_charge(c: &Composer, a: usize, b: usize) -> Option<Lanes> {
    if a == b {
        return None;
    }
    let super::bounds::TargetLanes { h_t, target_j, lag } = c.target_lanes(b, true, &[a]);
    let n = c.n_drones;
    (h_t[a].is_finite() && (0..n).any(|i| c.start_j[i] < target_j[a * n + i]))
        .then_some((h_t, target_j, lag))
}

/// The shared cache of searched legs (`StationGraph::leg_cache`) changes nothing: on random
/// multi-stop grids, each request answered by a composer that answered every request before it
/// (its cache warm) gives the same route, labels, lower bound, leg count and `h_S`, bit for bit,
/// as on a fresh composer (its cache cold). And the cache is read: with its stored legs set to
/// 0 s (still lower bounds), the same requests' `h_S` change.
#[test]
fn the_leg_cache_changes_no_route() {
    use std::sync::atomic::Ordering::Relaxed;
    let mut rnd = xorshift(2718u64);
    let (mut compared, mut refined, mut changed) = (0, 0, 0);
    let bits = |h: &[f64]| h.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let cancel = crate::error::Cancel::new();
    for case in 0..4 {
        let net = multi_stop_grid(case, &mut rnd);
        let n = net.n;
        let base = net.composer(Mode::Adaptive);
        let warm = base.clone();
        let mut charging = vec![];
        for _ in 0..40 {
            let (a, b) = ((rnd() % n as u64) as usize, (rnd() % n as u64) as usize);
            let cold = base.clone();
            let rw = warm
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let rc = cold
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            assert_eq!(rw.status, rc.status, "case {case} {a}->{b}");
            assert_eq!(rw.services, rc.services, "case {case} {a}->{b}");
            assert_eq!(rw.labels, rc.labels, "case {case} {a}->{b}");
            assert_eq!(rw.total_time_s.to_bits(), rc.total_time_s.to_bits());
            assert_eq!(rw.lower_bound.to_bits(), rc.lower_bound.to_bits());
            compared += usize::from(rw.status == Status::Ok);
            if let Some(l) = must_charge(&base, a, b) {
                let lanes = (&l.0[..], &l.1[..], &l.2[..]);
                let w = warm.refined_station_bounds((a, b), lanes, (&cancel, None));
                let c = base
                    .clone()
                    .refined_station_bounds((a, b), lanes, (&cancel, None));
                if let (Some((hw, lw)), Some((hc, lc))) = (w, c) {
                    assert_eq!(lw, lc, "case {case} {a}->{b}: legs");
                    assert_eq!(bits(&hw), bits(&hc), "case {case} {a}->{b}: h_S");
                    refined += usize::from(lc > 0);
                    charging.push((a, b, l, hc));
                }
            }
        }
        let Some(cache) = warm.station_graph().leg_cache.0.get() else {
            continue;
        };
        for c in cache {
            if c.load(Relaxed) != super::bounds::LEG_UNSEARCHED {
                c.store(0f32.to_bits(), Relaxed);
            }
        }
        for (a, b, l, hc) in &charging {
            let lanes = (&l.0[..], &l.1[..], &l.2[..]);
            let (hw, _) = warm
                .refined_station_bounds((*a, *b), lanes, (&cancel, None))
                .unwrap();
            changed += usize::from(bits(&hw) != bits(hc));
        }
    }
    assert!(compared >= 60, "{compared}");
    assert!(
        refined >= 10 && changed >= 5,
        "{refined} refined, {changed} changed"
    );
}

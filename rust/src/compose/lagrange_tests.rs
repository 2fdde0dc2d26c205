//! The Lagrangian bounds (`lagrange.rs`) change the search order, never the answer.

use super::options::{Method, RouteObjective};
use super::route::Status;
use super::search::TargetBounds;
use super::tests::{multi_stop_grid, xorshift};
use crate::select::Mode;

/// On random grids with shorter segments (most trips fit the batteries, many only by a detour:
/// the fastest path drains a drone) and on the multi-stop grids, the exact search with the
/// Lagrangian lanes equals the search without them (`lag_lanes` cleared): the same status, the
/// same delivery time, both proven optimal. The lanes are on, and they cut labels on some
/// requests. Fast pads on some grids make charging beat a detour, where the key must be the
/// least of the two bounds.
#[test]
fn lagrangian_lanes_keep_the_optimum() {
    let mut rnd = xorshift(2718u64);
    let (mut compared, mut fewer, mut direct) = (0, 0, 0);
    for case in 0..32 {
        let mut net = multi_stop_grid(case, &mut rnd);
        let scale = [0.25, 0.4, 1.0][case % 3];
        for l in &mut net.l {
            *l *= scale;
        }
        // fast pads on some grids: a charge can then beat a detour that fits the batteries
        if case % 2 == 1 {
            for p in &mut net.pw {
                *p *= 10_000.0;
            }
        }
        let mode = [Mode::Adaptive, Mode::Fixed][(case / 3) % 2];
        let with = net.composer(mode);
        assert!(!with.lag_lanes.is_empty(), "case {case}: lanes on");
        let mut without = with.clone();
        without.lag_lanes.clear();
        let n = net.n;
        for _ in 0..25 {
            let (a, b) = ((rnd() % n as u64) as usize, (rnd() % n as u64) as usize);
            let r1 = with
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let r2 = without
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            assert_eq!(r1.status, r2.status, "case {case} {a}->{b}");
            if r1.status != Status::Ok {
                continue;
            }
            assert!(r1.optimal && r2.optimal, "case {case} {a}->{b}");
            let (p, q) = (r1.total_time_s, r2.total_time_s);
            assert!(
                (p - q).abs() <= 1e-9 * q,
                "case {case} {a}->{b}: {p} vs {q}"
            );
            assert!(r1.lower_bound <= p * (1.0 + 1e-12), "case {case} {a}->{b}");
            compared += 1;
            fewer += usize::from(r1.labels < r2.labels);
            direct += usize::from(r1.stops.is_empty() && r1.labels < r2.labels);
        }
    }
    assert!(compared >= 150, "{compared} compared");
    assert!(
        fewer >= 10 && direct >= 5,
        "fewer labels on {fewer} requests ({direct} direct)"
    );
}

/// Every key is at most the optimum of its label: at random nodes with random batteries (from a
/// fifth of a full battery to full, so that many labels can fly on without a charge and many
/// cannot), the key from the target's bounds (`Composer::key_at`, the Lagrangian lanes
/// included) is at most the exact search's delivery time from that node with that battery
/// (a composer started there, without the lanes), and None only when no route exists. Fast pads
/// on half the grids make a charge beat a detour, where the key must take the lesser bound.
#[test]
fn keys_with_the_lanes_are_admissible() {
    let mut rnd = xorshift(31337u64);
    let (mut checked, mut above_h_t, mut charged) = (0, 0, 0);
    for case in 0..16 {
        let mut net = multi_stop_grid(case, &mut rnd);
        for l in &mut net.l {
            *l *= [0.25, 0.4][case % 2];
        }
        if (case / 2) % 2 == 1 {
            for p in &mut net.pw {
                *p *= 10_000.0;
            }
        }
        let c = net.composer([Mode::Adaptive, Mode::Fixed][(case / 4) % 2]);
        let nd = c.n_drones;
        for _ in 0..6 {
            let t = (rnd() % net.n as u64) as usize;
            let all: Vec<usize> = (0..net.n).collect();
            let tb = TargetBounds::new(&c, t, RouteObjective::Time, &all);
            for _ in 0..8 {
                let x = (rnd() % net.n as u64) as usize;
                if x == t {
                    continue;
                }
                let bat: Vec<f64> = (0..nd)
                    .map(|i| c.full_j[i] * (0.5 + 0.5 * (rnd() % 1000) as f64 / 1000.0))
                    .collect();
                let mut from = c.clone();
                from.lag_lanes.clear();
                from.start_j = bat.clone();
                let r = from
                    .route(x, t, RouteObjective::Time, Method::Exact)
                    .unwrap();
                let key = c.key_at(&tb, x, &bat);
                match (r.status, key) {
                    (Status::Ok, Some(k)) => {
                        assert!(r.optimal);
                        let opt = r.total_time_s;
                        assert!(
                            k <= opt * (1.0 + 1e-9),
                            "case {case} {x}->{t}: key {k} above the optimum {opt}"
                        );
                        checked += 1;
                        let (h_t, need) = tb.least(x, nd);
                        // the labels the lanes bound: no drone short of the target
                        if (0..nd).all(|i| bat[i] >= need[i]) {
                            above_h_t += usize::from(k > h_t * (1.0 + 1e-6));
                            charged += usize::from(!r.stops.is_empty());
                        }
                    }
                    (Status::Ok, None) => panic!("case {case} {x}->{t}: no key, a route exists"),
                    _ => {}
                }
            }
        }
    }
    assert!(
        checked >= 300 && above_h_t >= 30 && charged >= 30,
        "{checked} {above_h_t} {charged}"
    );
}

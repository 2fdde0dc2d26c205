//! Tests of the pendant-tree pruning and the chains (`pendant.rs`, `contract.rs`): which nodes
//! are stripped, and that the search with them gives the same optimum as the search without.

use super::labels::NONE;
use super::pendant::pendant_parents;
use super::tests::{multi_stop_grid, rule, xorshift, Net};
use super::{Method, RouteObjective, Status};
use crate::select::Mode;

/// A hand-made network: a cycle 0-1-2-3, a tree hanging from 0 (4, 5 under 4, 6 under 5), a
/// station 8 at the end of a path 0-7-8, a one-way road 2 -> 9, a loop at 5 and a road doubled
/// (3-10 twice), and an isolated path 11-12 with no station.
#[test]
fn the_stripped_nodes_are_the_station_free_trees() {
    let mut u = vec![];
    let mut v = vec![];
    let mut road = |a: u32, b: u32, both: bool| {
        u.push(a);
        v.push(b);
        if both {
            u.push(b);
            v.push(a);
        }
    };
    for (a, b) in [
        (0, 1),
        (1, 2),
        (2, 3),
        (3, 0),
        (0, 4),
        (4, 5),
        (5, 6),
        (0, 7),
        (7, 8),
    ] {
        road(a, b, true);
    }
    road(2, 9, false);
    road(5, 5, false);
    road(3, 10, true);
    road(3, 10, true);
    road(11, 12, true);
    let mut station = vec![false; 13];
    station[8] = true;
    let p = pendant_parents(13, &u, &v, &station);
    let expect = [
        NONE, NONE, NONE, NONE, 0, 4, 5, NONE, NONE, 2, 3, NONE, NONE,
    ];
    // 11 and 12: one of them is stripped and hangs from the other
    for x in 0..11 {
        assert_eq!(p[x], expect[x], "node {x}");
    }
    assert!(
        (p[11] == 12 && p[12] == NONE) || (p[12] == 11 && p[11] == NONE),
        "{:?}",
        &p[11..]
    );
}

/// A road `a - b` of `len` m: its two services, each with a random wind (up to 12 m/s) and
/// direction code.
fn road(net: &mut Net, a: i64, b: i64, len: f64, rnd: &mut impl FnMut() -> u64) {
    net.u.extend([a, b]);
    net.v.extend([b, a]);
    net.l.extend([len, len]);
    for _ in 0..2 {
        net.w.push((rnd() % 120) as f64 / 10.0);
        net.d.push((rnd() % 3) as i64);
    }
}

/// Random multi-stop grids with random trees hung from them (some with a station inside, whose
/// paths are then kept) and paths of new nodes between random nodes (chains): the search with the pruning gives every request's optimum, status and
/// proof as the search without it, for sources and targets inside the trees too, both
/// objectives, with and without rotation in flight; and it creates fewer labels.
#[test]
fn pruning_pendant_trees_changes_no_optimum() {
    let mut rnd = xorshift(31337u64);
    let (mut compared, mut inside, mut through, mut derived) = (0, 0, 0, 0);
    let (mut labels_with, mut labels_without) = (0, 0);
    for case in 0..4 {
        let mut net: Net = multi_stop_grid(case, &mut rnd);
        let grid = net.n;
        // trees: each new node hangs from a random earlier node (grid or tree)
        for _ in 0..grid / 2 {
            let a = (rnd() % net.n as u64) as i64;
            let b = net.n as i64;
            net.n += 1;
            let len = 300.0 + (rnd() % 900) as f64;
            road(&mut net, a, b, len, &mut rnd);
            let st = rnd() % 100 < 8;
            net.pads.push(if st { 1 + (rnd() % 2) as i64 } else { 0 });
            net.pw.push(if st { 80.0 } else { f64::NAN });
        }
        // chains: paths of 1-3 new nodes between two random nodes
        for _ in 0..grid / 6 {
            let (a, b) = (rnd() % net.n as u64, rnd() % net.n as u64);
            let k = 1 + rnd() % 3;
            let mut prev = a as i64;
            for j in 0..=k {
                let next = if j == k { b as i64 } else { net.n as i64 };
                if j < k {
                    net.n += 1;
                    net.pads.push(0);
                    net.pw.push(f64::NAN);
                }
                let len = 200.0 + (rnd() % 500) as f64;
                road(&mut net, prev, next, len, &mut rnd);
                prev = next;
            }
        }
        let n = net.n;
        let mode = [Mode::Adaptive, Mode::Fixed][case % 2];
        let opts = match case {
            3 => rule(mode).with_assignment(crate::assign::Assignment::Best, 200),
            _ => rule(mode),
        };
        let with = net.ordered(opts, None).unwrap();
        let mut without = with.clone();
        without.pendant.clear();
        without.chain.clear();
        // and the pruning without the chains
        let mut unchained = with.clone();
        unchained.chain.clear();
        let stripped = with.pendant_nodes();
        let mut chain_nodes = vec![false; n];
        for (sv, &c) in with.chain.iter().enumerate() {
            if c != NONE {
                chain_nodes[with.v[sv] as usize] = true;
            }
        }
        assert!(stripped >= grid / 5, "case {case}: {stripped} stripped");
        assert_eq!(without.pendant_nodes(), 0);
        for _ in 0..24 {
            // half the ends inside the trees
            let mut pick = || match rnd() % 2 {
                0 => (rnd() % grid as u64) as usize,
                _ => grid + (rnd() % (n - grid) as u64) as usize,
            };
            let (a, b) = (pick(), pick());
            for obj in [RouteObjective::Time, RouteObjective::Energy] {
                let r1 = with.route(a, b, obj, Method::Exact).unwrap();
                let r2 = without.route(a, b, obj, Method::Exact).unwrap();
                let r3 = unchained.route(a, b, obj, Method::Exact).unwrap();
                assert_eq!(r1.status, r3.status, "case {case} {a}->{b} {obj:?}");
                assert_eq!(r1.optimal, r3.optimal, "case {case} {a}->{b} {obj:?}");
                assert_eq!(r1.status, r2.status, "case {case} {a}->{b} {obj:?}");
                assert_eq!(r1.optimal, r2.optimal, "case {case} {a}->{b} {obj:?}");
                labels_with += r1.labels;
                labels_without += r2.labels;
                if r1.status != Status::Ok {
                    continue;
                }
                // the primary criterion is the optimum either way; under time the energy is
                // only a tie-break, under energy the time is the least among equal energies
                let checks = if obj == RouteObjective::Time { 1 } else { 2 };
                for (p, q) in [
                    (r1.total_time_s, r2.total_time_s),
                    (r1.total_energy_j, r2.total_energy_j),
                    (r3.total_time_s, r2.total_time_s),
                    (r3.total_energy_j, r2.total_energy_j),
                ]
                .into_iter()
                .enumerate()
                .filter(|(k, _)| k % 2 < checks)
                .map(|(_, pq)| pq)
                {
                    assert!(
                        (p - q).abs() <= 1e-9 * q.abs().max(1.0),
                        "case {case} {a}->{b} {obj:?}: {p} vs {q}"
                    );
                }
                if r1
                    .nodes
                    .iter()
                    .any(|&x| with.pendant[with.inside(x)] != NONE)
                {
                    inside += 1;
                }
                // a source off the vertices that must charge takes its stop-aware bounds from
                // the vertices its flights reach (contract.rs)
                if !with.station_graph().is_vertex(with.inside(a)) && !r1.stops.is_empty() {
                    derived += 1;
                }
                // the route flown through chains is a walk of services, hop by hop, with the
                // batteries of its hops
                assert_eq!(r1.nodes.len(), r1.services.len() + 1);
                assert_eq!(r1.battery_j.len(), r1.services.len() * with.n_drones);
                let mut travel = 0.0;
                for (k, &sv) in r1.services.iter().enumerate() {
                    assert_eq!(with.u[sv] as usize, r1.nodes[k], "case {case} {a}->{b}");
                    assert_eq!(with.v[sv] as usize, r1.nodes[k + 1], "case {case} {a}->{b}");
                    assert_eq!(r1.travel_s[k], with.time_s[sv]);
                    travel += with.time_s[sv];
                    if chain_nodes[r1.nodes[k + 1]] && k + 1 < r1.services.len() {
                        through += 1;
                    }
                }
                assert!((travel - r1.travel_time_s).abs() <= 1e-9 * travel.max(1.0));
                if r1.services.len() == r2.services.len() && r1.nodes == r2.nodes {
                    assert_eq!(r1.battery_j, r2.battery_j, "case {case} {a}->{b}");
                }
                compared += 1;
            }
        }
    }
    assert!(compared >= 100, "{compared}");
    assert!(inside >= 30, "{inside} routes through stripped nodes");
    assert!(through >= 30, "{through} hops through chain nodes");
    assert!(
        derived >= 10,
        "{derived} charging routes from sources off the vertices"
    );
    assert!(
        labels_with < labels_without,
        "{labels_with} labels against {labels_without}"
    );
}

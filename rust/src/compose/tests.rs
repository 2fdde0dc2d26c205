//! Unit tests of composition: schedules, bounds, the exact search against a brute force, the
//! baselines and the errors.

use super::schedule::lpt;
use super::{
    makespan, makespan_lb, schedule, Composer, Method, Network, Options, RouteObjective, Stations,
    Status,
};
use crate::energy::{EnergyModel, Swarm};
use crate::error::Cancel;
use crate::formation::FormationTable;
use crate::select::{Mode, Objective};
use crate::wind::Scaling;

/// A xorshift64 generator from `seed` (nonzero): the tests' seeded random numbers.
pub(super) fn xorshift(mut seed: u64) -> impl FnMut() -> u64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    }
}

fn phantom3() -> Swarm {
    Swarm::phantom3(5)
}

fn paper_table() -> FormationTable {
    FormationTable::paper()
}

pub(super) fn rule(mode: Mode) -> Options {
    Options::new(
        mode,
        Objective::Energy,
        None,
        super::DEFAULT_MAX_LABELS,
        super::DEFAULT_STATION_GRAPH_MAX_ENTRIES,
    )
    .unwrap()
}

#[test]
fn makespan_model_md_example() {
    let m = [60.0, 50.0, 40.0, 30.0, 20.0].map(|x| x * 60.0);
    assert_eq!(makespan(&m, 1), 200.0 * 60.0);
    assert_eq!(makespan(&m, 3), 70.0 * 60.0);
    assert_eq!(makespan(&m, 5), 60.0 * 60.0);
    assert_eq!(makespan(&m, 9), 60.0 * 60.0);
    // 2 pads: 100 / 100
    assert_eq!(makespan(&m, 2), 100.0 * 60.0);
}

#[test]
fn makespan_beats_lpt_where_lpt_is_not_optimal() {
    // LPT gives 7+? classic: jobs 3,3,2,2,2 on 2 pads: LPT 7, optimum 6
    let jobs = [3.0, 3.0, 2.0, 2.0, 2.0];
    assert_eq!(lpt(&jobs, 2).0, 7.0);
    let (span, pad, start, exact) = schedule(&jobs, 2);
    assert_eq!(span, 6.0);
    assert!(exact);
    // every drone has a pad and no pad is over the makespan
    for p in 0..2 {
        let load: f64 = (0..5).filter(|&i| pad[i] == p).map(|i| jobs[i]).sum();
        assert!(load <= 6.0);
    }
    assert!(start.iter().all(|s| s.is_finite()));
}

/// Brute-force makespan: every assignment of jobs to pads.
fn brute_makespan(jobs: &[f64], k: usize) -> f64 {
    let m = jobs.len();
    let mut best = f64::INFINITY;
    let total = k.pow(m as u32);
    for code in 0..total {
        let mut loads = vec![0.0; k];
        let mut c = code;
        for &j in jobs {
            loads[c % k] += j;
            c /= k;
        }
        best = best.min(loads.iter().cloned().fold(0.0, f64::max));
    }
    best
}

#[test]
fn makespan_lower_bound_is_below_the_makespan() {
    let mut rnd = xorshift(7u64);
    let mut tight = 0;
    for _ in 0..2000 {
        let n = 1 + (rnd() % 8) as usize;
        let k = 1 + (rnd() % 4) as usize;
        let jobs: Vec<f64> = (0..n)
            .map(|_| {
                if rnd().is_multiple_of(5) {
                    0.0
                } else {
                    (rnd() % 1000) as f64 / 7.0
                }
            })
            .collect();
        let lb = makespan_lb(&jobs, k);
        let m = brute_makespan(&jobs, k);
        assert!(
            lb <= m * (1.0 + 1e-12) + 1e-12,
            "{jobs:?} k={k}: {lb} > {m}"
        );
        tight += (lb >= m * (1.0 - 1e-12)) as usize;
    }
    // equal jobs: the pad with ceil(n/k) of them
    assert_eq!(makespan_lb(&[10.0; 5], 2), 30.0);
    assert_eq!(makespan_lb(&[10.0, 0.0, 10.0], 2), 10.0);
    assert!(tight > 1000, "{tight}");
}

#[test]
fn makespan_is_exact_on_random_jobs() {
    let mut rnd = xorshift(12345u64);
    for _ in 0..400 {
        let m = 1 + (rnd() % 7) as usize;
        let k = 1 + (rnd() % 5) as usize;
        let jobs: Vec<f64> = (0..m).map(|_| (rnd() % 50) as f64 + 1.0).collect();
        assert_eq!(
            makespan(&jobs, k),
            brute_makespan(&jobs, k),
            "{jobs:?} on {k}"
        );
    }
}

fn model() -> EnergyModel {
    EnergyModel::new(&paper_table(), &phantom3(), Scaling::Paper).unwrap()
}

pub(super) struct Net {
    pub(super) n: usize,
    pub(super) u: Vec<i64>,
    pub(super) v: Vec<i64>,
    pub(super) l: Vec<f64>,
    pub(super) w: Vec<f64>,
    pub(super) d: Vec<i64>,
    pub(super) pads: Vec<i64>,
    pub(super) pw: Vec<f64>,
}

impl Net {
    pub(super) fn composer(&self, mode: Mode) -> Composer {
        self.ordered(rule(mode), None).unwrap()
    }

    /// The composer of these arrays with `opts`, its nodes numbered in `order`
    /// (`Composer::new_ordered`; None: as given).
    pub(super) fn ordered(
        &self,
        opts: Options,
        order: Option<&[i64]>,
    ) -> Result<Composer, crate::error::CoreError> {
        let network = Network {
            n_nodes: self.n,
            u: &self.u,
            v: &self.v,
            length_m: &self.l,
            wind_mps: &self.w,
            wind_dir: &self.d,
        };
        let st = Stations {
            pads: &self.pads,
            power_w: &self.pw,
        };
        Composer::new_ordered(&model(), &network, &st, opts, order, &Cancel::new())
    }
}

/// A random grid of `8 + 2 (case % 3)` nodes a side (segments of 600-1,500 m, 10 % missing,
/// winds up to 12 m/s, 30 % of the nodes stations of 1-3 pads at 60-160 W): trips that need
/// several stops.
pub(super) fn multi_stop_grid(case: usize, rnd: &mut impl FnMut() -> u64) -> Net {
    let side = 8 + 2 * (case % 3);
    let n = side * side;
    let mut net = Net {
        n,
        u: vec![],
        v: vec![],
        l: vec![],
        w: vec![],
        d: vec![],
        pads: vec![0; n],
        pw: vec![f64::NAN; n],
    };
    for r in 0..side {
        for c in 0..side {
            let a = r * side + c;
            for b in [a + 1, a + side] {
                if (b == a + 1 && c + 1 == side) || b >= n || rnd().is_multiple_of(10) {
                    continue;
                }
                let len = 600.0 + (rnd() % 900) as f64;
                net.u.extend([a as i64, b as i64]);
                net.v.extend([b as i64, a as i64]);
                net.l.extend([len, len]);
                for _ in 0..2 {
                    net.w.push((rnd() % 120) as f64 / 10.0);
                    net.d.push((rnd() % 3) as i64);
                }
            }
        }
    }
    for x in 0..n {
        if rnd() % 100 < 30 {
            net.pads[x] = 1 + (rnd() % 3) as i64;
            net.pw[x] = 60.0 + (rnd() % 100) as f64;
        }
    }
    net
}

/// The stop-aware bounds change the search order, never the optimum: on random grids where
/// trips need several stops, the exact search with them equals the one without them. And a
/// batch with shared targets equals its requests one at a time.
#[test]
fn stop_bounds_keep_the_optimum_on_multi_stop_grids() {
    let mut rnd = xorshift(4242u64);
    let mut compared = 0;
    let mut multi = 0;
    let mut batched = 0;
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
        without.stop_bounds = false;
        // and without the warm start (whose weighted searches run with the stop-aware bounds)
        let mut cold = with.clone();
        cold.options = cold.options.with_warm_start(false);
        for _ in 0..20 {
            let (a, b) = ((rnd() % n as u64) as usize, (rnd() % n as u64) as usize);
            let r1 = with
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let r2 = without
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let r3 = cold
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            assert_eq!(r1.status, r2.status, "case {case} {a}->{b}");
            assert_eq!(r1.status, r3.status, "case {case} {a}->{b}");
            if r1.status == Status::Ok {
                assert!(r1.optimal && r2.optimal && r3.optimal);
                let (p, q) = (r1.total_time_s, r2.total_time_s);
                assert!(
                    (p - q).abs() <= 1e-9 * q,
                    "case {case} {a}->{b}: {p} vs {q}"
                );
                let c = r3.total_time_s;
                assert!(
                    (p - c).abs() <= 1e-9 * c,
                    "case {case} {a}->{b}: {p} vs {c}"
                );
                assert_eq!(r1.lower_bound, p);
                compared += 1;
                multi += (r1.stops.len() >= 2) as usize;
            }
        }
        // a batch whose requests share targets (their bounds are computed once per target and
        // shared, `TargetBounds`), in mixed order and with a trivial request, equals one
        // request at a time, field for field, with 1 and 2 threads
        let targets: Vec<usize> = (0..3).map(|_| (rnd() % n as u64) as usize).collect();
        let mut pairs: Vec<(usize, usize)> = (0..24)
            .map(|k| ((rnd() % n as u64) as usize, targets[k % 3]))
            .collect();
        pairs.push((targets[1], targets[1]));
        // and one target for 40 requests: its group is cut into pieces (one per few requests
        // on 2 threads), each with bounds of its own
        pairs.extend((0..40).map(|_| ((rnd() % n as u64) as usize, targets[0])));
        for obj in [RouteObjective::Time, RouteObjective::Energy] {
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let many = pool
                    .install(|| with.route_many(&pairs, obj, Method::Exact))
                    .unwrap();
                for (k, &(a, b)) in pairs.iter().enumerate() {
                    let one = with.route(a, b, obj, Method::Exact).unwrap();
                    assert_eq!(many[k], one, "case {case} {a}->{b} {obj:?}");
                    batched += (one.stops.len() >= 2) as usize;
                }
            }
        }
    }
    assert!(batched >= 20, "{batched}");
    assert!(compared >= 80, "{compared}");
    assert!(multi >= 20, "{multi}");
}

/// The composer's own numbering of the nodes (`Composer::new_ordered`) changes no answer: on
/// random multi-stop grids, a random permutation gives the same routes, field for field (in the
/// caller's numbering), as the given one, for every method, both objectives, one request at a
/// time and in a batch, with the fixed assignment and with rotation in flight. A bad order is an
/// error naming `node_order`.
#[test]
fn a_node_numbering_changes_no_answer() {
    let mut rnd = xorshift(977u64);
    let mut served = 0;
    for case in 0..4 {
        let net = multi_stop_grid(case, &mut rnd);
        let n = net.n;
        let mode = [Mode::Adaptive, Mode::Fixed][case % 2];
        let opts = match case {
            3 => rule(mode).with_assignment(crate::assign::Assignment::Best, 200),
            _ => rule(mode),
        };
        // a random permutation (Fisher-Yates)
        let mut order: Vec<i64> = (0..n as i64).collect();
        for k in (1..n).rev() {
            order.swap(k, (rnd() % (k as u64 + 1)) as usize);
        }
        let given = net.ordered(opts, None).unwrap();
        let mixed = net.ordered(opts, Some(&order)).unwrap();
        assert!(mixed.node_in.len() == n && given.node_in.is_empty());
        let pairs: Vec<(usize, usize)> = (0..12)
            .map(|_| ((rnd() % n as u64) as usize, (rnd() % n as u64) as usize))
            .collect();
        for obj in [RouteObjective::Time, RouteObjective::Energy] {
            for method in [
                Method::Exact,
                Method::DijkstraThenCheck,
                Method::DijkstraNodeTime,
            ] {
                let many = mixed.route_many(&pairs, obj, method).unwrap();
                for (k, &(a, b)) in pairs.iter().enumerate() {
                    let one = given.route(a, b, obj, method).unwrap();
                    assert_eq!(mixed.route(a, b, obj, method).unwrap(), one, "case {case}");
                    assert_eq!(many[k], one, "case {case} {a}->{b} {obj:?} {method:?}");
                    if one.status == Status::Ok && !one.nodes.is_empty() {
                        assert_eq!((one.nodes[0], *one.nodes.last().unwrap()), (a, b));
                        served += 1;
                    }
                }
            }
        }
    }
    assert!(served >= 60, "{served}");
    // bad orders
    let net = multi_stop_grid(0, &mut rnd);
    let n = net.n as i64;
    let mut twice: Vec<i64> = (0..n).collect();
    twice[5] = 4;
    let mut past: Vec<i64> = (0..n).collect();
    past[0] = n;
    let short: Vec<i64> = (0..n - 1).collect();
    for bad in [twice, past, short] {
        let e = net.ordered(rule(Mode::Adaptive), Some(&bad)).unwrap_err();
        assert!(e.to_string().contains("node_order"), "{e}");
    }
}

/// At the label cap the search returns the better baseline route, not proven optimal, with a
/// proven bound: both for the requests that must charge (the baselines' incumbent computed up
/// front) and for the others (computed only when the search stops early).
#[test]
fn a_capped_search_returns_the_better_baseline() {
    let mut rnd = xorshift(99u64);
    let (mut direct, mut charging) = (0, 0);
    for case in 0..3 {
        let net = multi_stop_grid(case, &mut rnd);
        let exact = net.composer(Mode::Adaptive);
        let mut capped = exact.clone();
        capped.options = Options::new(
            Mode::Adaptive,
            Objective::Energy,
            None,
            3,
            super::DEFAULT_STATION_GRAPH_MAX_ENTRIES,
        )
        .unwrap();
        for _ in 0..40 {
            let (a, b) = (
                (rnd() % net.n as u64) as usize,
                (rnd() % net.n as u64) as usize,
            );
            let opt = exact
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            let r = capped
                .route(a, b, RouteObjective::Time, Method::Exact)
                .unwrap();
            if opt.status != Status::Ok || opt.labels <= 3 {
                continue;
            }
            let best = [Method::DijkstraThenCheck, Method::DijkstraNodeTime]
                .into_iter()
                .map(|m| exact.route(a, b, RouteObjective::Time, m).unwrap())
                .filter(|x| x.status == Status::Ok)
                .map(|x| x.total_time_s)
                .fold(f64::INFINITY, f64::min);
            if r.optimal {
                // done within the cap (the labels of `opt` count its warm start's too)
                assert_eq!(r.total_time_s, opt.total_time_s);
                continue;
            }
            if best.is_finite() {
                assert_eq!(r.status, Status::Ok, "case {case} {a}->{b}");
                assert_eq!(r.total_time_s, best, "case {case} {a}->{b}");
                assert!(r.lower_bound <= opt.total_time_s * (1.0 + 1e-12));
            } else {
                assert_eq!(r.status, Status::LabelLimit, "case {case} {a}->{b}");
            }
            if opt.stops.is_empty() {
                direct += 1;
            } else {
                charging += 1;
            }
        }
    }
    assert!(
        direct >= 10 && charging >= 10,
        "{direct} direct, {charging} charging"
    );
}

/// A line 0 - 1 - 2 - 3 with both directions; 3 km per segment in calm air.
fn line() -> Net {
    let mut u = vec![];
    let mut v = vec![];
    for k in 0..3 {
        u.extend([k, k + 1]);
        v.extend([k + 1, k]);
    }
    Net {
        n: 4,
        u,
        v,
        l: vec![3000.0; 6],
        w: vec![0.0; 6],
        d: vec![0; 6],
        pads: vec![0, 0, 2, 0],
        pw: vec![f64::NAN, f64::NAN, 100.0, f64::NAN],
    }
}

#[test]
fn trivial_and_direct_routes() {
    let c = line().composer(Mode::Adaptive);
    let r = c.route(1, 1, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Ok);
    assert_eq!(r.nodes, vec![1]);
    assert_eq!(r.total_time_s, 0.0);
    let r = c.route(0, 1, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.nodes, vec![0, 1]);
    assert!((r.total_time_s - 3000.0 / 15.6).abs() < 1e-9);
    assert!(r.stops.is_empty());
}

#[test]
fn charges_when_needed_and_reports_the_node_time() {
    let mut net = line();
    net.w = vec![9.35; 6]; // Beaufort 5: ~1400 W per drone, one battery ~ 170 s
    net.l = vec![800.0; 6]; // 51 s per segment: two segments fit, three do not
    let c = net.composer(Mode::Adaptive);
    let r = c.route(0, 3, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Ok, "{r:?}");
    assert_eq!(r.nodes, vec![0, 1, 2, 3]);
    assert_eq!(r.stops.len(), 1);
    assert_eq!(r.stops[0].position, 2);
    // 5 drones on 2 pads: node time = optimal makespan of their charge jobs
    let s = &r.stops[0];
    let span = makespan(&s.job_s, 2);
    assert!((s.charge_s + s.wait_s - span).abs() < 1e-9);
    assert!((r.total_time_s - (r.travel_time_s + span)).abs() < 1e-6);
    // without the station: battery
    net.pads = vec![0; 4];
    let c = net.composer(Mode::Adaptive);
    let r = c.route(0, 3, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Battery);
    // unsafe wind on the middle segment: unreachable
    let mut net = line();
    net.w[2] = 13.8;
    net.w[3] = 14.0;
    let c = net.composer(Mode::Adaptive);
    let r = c.route(0, 3, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Unreachable);
}

#[test]
fn detour_to_a_charger_and_back() {
    // star: 0 - 1 - 2 on the way, a charger at 3 hanging off 1
    let edges = [(0, 1, 1200.0), (1, 2, 1200.0), (1, 3, 300.0)];
    let mut u = vec![];
    let mut v = vec![];
    let mut l = vec![];
    for (a, b, len) in edges {
        u.extend([a, b]);
        v.extend([b, a]);
        l.extend([len, len]);
    }
    let mut net = Net {
        n: 4,
        u,
        v,
        l,
        w: vec![9.35; 6],
        d: vec![0; 6],
        pads: vec![0, 0, 0, 5],
        pw: vec![f64::NAN, f64::NAN, f64::NAN, 100.0],
    };
    let c = net.composer(Mode::Adaptive);
    let r = c.route(0, 2, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Ok, "{r:?}");
    assert_eq!(r.nodes, vec![0, 1, 3, 1, 2]);
    // the energy objective needs the same detour (it is the only way)
    let r2 = c
        .route(0, 2, RouteObjective::Energy, Method::Exact)
        .unwrap();
    assert_eq!(r2.nodes, vec![0, 1, 3, 1, 2]);
    // the baselines fail: Dijkstra's path 0-1-2 has no station
    let b = c
        .route(0, 2, RouteObjective::Time, Method::DijkstraThenCheck)
        .unwrap();
    assert_eq!(b.status, Status::Battery);
    net.pads[3] = 0;
    let c = net.composer(Mode::Adaptive);
    assert_eq!(
        c.route(0, 2, RouteObjective::Time, Method::Exact)
            .unwrap()
            .status,
        Status::Battery
    );
}

#[test]
fn batch_equals_single_and_rejects_bad_nodes() {
    let c = line().composer(Mode::Fixed);
    let pairs: Vec<(usize, usize)> = (0..4).flat_map(|a| (0..4).map(move |b| (a, b))).collect();
    let many = c
        .route_many(&pairs, RouteObjective::Time, Method::Exact)
        .unwrap();
    for (k, &(a, b)) in pairs.iter().enumerate() {
        assert_eq!(
            many[k],
            c.route(a, b, RouteObjective::Time, Method::Exact).unwrap()
        );
    }
    let e = c
        .route(0, 9, RouteObjective::Time, Method::Exact)
        .unwrap_err();
    assert!(e.to_string().starts_with("target"), "{e}");
    let e = c
        .route_many(&[(0, 1), (7, 0)], RouteObjective::Time, Method::Exact)
        .unwrap_err();
    assert!(e.to_string().starts_with("pairs[1]"), "{e}");
}

#[test]
fn rejects_station_without_power() {
    let mut net = line();
    net.pw[2] = f64::NAN;
    let m = model();
    let e = Composer::new(
        &m,
        &Network {
            n_nodes: net.n,
            u: &net.u,
            v: &net.v,
            length_m: &net.l,
            wind_mps: &net.w,
            wind_dir: &net.d,
        },
        &Stations {
            pads: &net.pads,
            power_w: &net.pw,
        },
        rule(Mode::Adaptive),
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with("stations.charge_power_w[2]"),
        "{e}"
    );
}

// ------------------------------------------------------------------ brute force in Rust

/// All walks made of simple paths between distinct stops (stations where the swarm charges),
/// as docs/compose.md argues suffices; returns the best (primary, secondary).
fn brute(c: &Composer, src: usize, tgt: usize, obj: RouteObjective) -> Option<(f64, f64)> {
    let stations: Vec<usize> = (0..c.n_nodes).filter(|&x| c.is_station(x)).collect();
    let mut best: Option<(f64, f64)> = None;
    let better = |t: f64, e: f64, best: &mut Option<(f64, f64)>| {
        let key = match obj {
            RouteObjective::Time => (t, e),
            RouteObjective::Energy => (e, t),
        };
        if best.is_none_or(|b| key.0 < b.0 || (key.0 == b.0 && key.1 < b.1)) {
            *best = Some(key);
        }
    };
    // dfs over (node, battery, t, e, visited-in-segment, used stations)
    #[allow(clippy::too_many_arguments)]
    fn dfs(
        c: &Composer,
        x: usize,
        tgt: usize,
        bat: Vec<f64>,
        t: f64,
        e: f64,
        seg: &mut Vec<bool>,
        used: &mut Vec<bool>,
        _stations: &[usize],
        found: &mut dyn FnMut(f64, f64),
    ) {
        if x == tgt {
            found(t, e);
            return;
        }
        // stop here and charge
        if c.is_station(x) && !used[x] {
            let mut buf = vec![];
            let ct = c.node_time(x, &bat, &mut buf);
            used[x] = true;
            let mut seg2 = vec![false; c.n_nodes];
            seg2[x] = true;
            dfs(
                c,
                x,
                tgt,
                c.full_j.clone(),
                t + ct,
                e,
                &mut seg2,
                used,
                _stations,
                &mut *found,
            );
            used[x] = false;
        }
        for &s in &c.adj[c.indptr[x]..c.indptr[x + 1]] {
            let s = s as usize;
            let y = c.v[s] as usize;
            if !c.safe[s] || seg[y] {
                continue;
            }
            let en = c.e(s);
            if en.iter().zip(&bat).any(|(a, b)| a > b) {
                continue;
            }
            let nb: Vec<f64> = bat.iter().zip(en).map(|(b, a)| b - a).collect();
            seg[y] = true;
            dfs(
                c,
                y,
                tgt,
                nb,
                t + c.time_s[s],
                e + c.energy_j[s],
                seg,
                used,
                _stations,
                found,
            );
            seg[y] = false;
        }
    }
    let mut seg = vec![false; c.n_nodes];
    seg[src] = true;
    let mut used = vec![false; c.n_nodes];
    let mut found = |t: f64, e: f64| better(t, e, &mut best);
    dfs(
        c,
        src,
        tgt,
        c.start_j.clone(),
        0.0,
        0.0,
        &mut seg,
        &mut used,
        &stations,
        &mut found,
    );
    best
}

#[test]
fn exact_equals_brute_force_on_random_graphs() {
    let mut rnd = xorshift(99u64);
    let mut checked = 0;
    let mut with_stops = 0;
    for case in 0..300 {
        let n = 3 + (rnd() % 4) as usize;
        let mut u = vec![];
        let mut v = vec![];
        let mut l = vec![];
        let mut w = vec![];
        let mut d = vec![];
        for a in 0..n {
            for b in a + 1..n {
                if rnd() % 100 < 55 {
                    let len = 200.0 + (rnd() % 1500) as f64;
                    u.extend([a as i64, b as i64]);
                    v.extend([b as i64, a as i64]);
                    l.extend([len, len]);
                    for _ in 0..2 {
                        w.push((rnd() % 140) as f64 / 10.0);
                        d.push((rnd() % 3) as i64);
                    }
                }
            }
        }
        let pads: Vec<i64> = (0..n)
            .map(|_| {
                if rnd() % 100 < 40 {
                    1 + (rnd() % 5) as i64
                } else {
                    0
                }
            })
            .collect();
        let pw: Vec<f64> = pads
            .iter()
            .map(|&k| {
                if k > 0 {
                    50.0 + (rnd() % 200) as f64
                } else {
                    f64::NAN
                }
            })
            .collect();
        let mut s = phantom3();
        for i in 0..5 {
            s.battery_level[i] = 0.3 + (rnd() % 70) as f64 / 100.0;
            s.reserve[i] = if rnd().is_multiple_of(2) {
                0.0
            } else {
                0.1 * s.battery_level[i]
            };
        }
        let m = EnergyModel::new(&paper_table(), &s, Scaling::Paper).unwrap();
        let mode = if case % 2 == 0 {
            Mode::Adaptive
        } else {
            Mode::Fixed
        };
        let c = Composer::new(
            &m,
            &Network {
                n_nodes: n,
                u: &u,
                v: &v,
                length_m: &l,
                wind_mps: &w,
                wind_dir: &d,
            },
            &Stations {
                pads: &pads,
                power_w: &pw,
            },
            rule(mode),
        )
        .unwrap();
        let src = (rnd() % n as u64) as usize;
        let tgt = (rnd() % n as u64) as usize;
        for obj in [RouteObjective::Time, RouteObjective::Energy] {
            let r = c.route(src, tgt, obj, Method::Exact).unwrap();
            let b = brute(&c, src, tgt, obj);
            match b {
                None => assert_ne!(r.status, Status::Ok, "case {case}: {r:?}"),
                Some((p, q)) => {
                    assert_eq!(r.status, Status::Ok, "case {case} {obj:?}: brute {p} {q}");
                    let (rp, rq) = match obj {
                        RouteObjective::Time => (r.total_time_s, r.total_energy_j),
                        RouteObjective::Energy => (r.total_energy_j, r.total_time_s),
                    };
                    assert!(
                        (rp - p).abs() <= 1e-9 * p.abs().max(1.0),
                        "case {case} {obj:?}: {rp} vs {p}"
                    );
                    if obj == RouteObjective::Energy {
                        assert!(
                            rq <= q + 1e-9 * q.abs().max(1.0),
                            "case {case}: time {rq} vs {q}"
                        );
                    }
                    checked += 1;
                    with_stops += (!r.stops.is_empty()) as usize;
                }
            }
        }
    }
    assert!(checked > 200, "{checked}");
    assert!(with_stops > 20, "{with_stops}");
}

// ------------------------------------------------------------------ options and checked inputs

#[test]
fn options_are_checked_at_construction() {
    let e = Options::new(Mode::Adaptive, Objective::Energy, None, 0, 10).unwrap_err();
    assert_eq!(e.to_string(), "max_labels: must be >= 1");
    assert_eq!((e.arg(), e.index()), ("max_labels", None));
    let e = Options::new(Mode::Adaptive, Objective::Energy, Some(1), 10, 10).unwrap_err();
    assert_eq!(e.arg(), "fixed_formation");
    let e = Options::parse("greedy", "energy", None, 10, 10).unwrap_err();
    assert_eq!(
        e.to_string(),
        "mode: expected 'fixed' or 'adaptive', got \"greedy\""
    );
    let e = Options::parse("fixed", "time", None, 10, 10).unwrap_err();
    assert_eq!(
        e.to_string(),
        "formation_objective: expected 'energy' or 'reserve', got \"time\""
    );
    let o = Options::parse("fixed", "reserve", Some(2), 7, 9).unwrap();
    assert_eq!(
        (
            o.mode(),
            o.formation_objective(),
            o.fixed_formation(),
            o.max_labels(),
            o.station_graph_max_entries()
        ),
        (Mode::Fixed, Objective::Reserve, Some(2), 7, 9)
    );
    // the fixed formation's range is checked against the table
    let net = line();
    let bad = Options::new(Mode::Fixed, Objective::Energy, Some(5), 10, 10).unwrap();
    let e = Composer::new(
        &model(),
        &Network {
            n_nodes: net.n,
            u: &net.u,
            v: &net.v,
            length_m: &net.l,
            wind_mps: &net.w,
            wind_dir: &net.d,
        },
        &Stations {
            pads: &net.pads,
            power_w: &net.pw,
        },
        bad,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "formation: index 5 out of range 0..5");
    assert_eq!(
        RouteObjective::parse("fast").unwrap_err().to_string(),
        "objective: expected 'time' or 'energy', got \"fast\""
    );
    assert_eq!(
        Method::parse("astar").unwrap_err().to_string(),
        "method: expected 'exact', 'dijkstra_check' or 'dijkstra_node_time', got \"astar\""
    );
}

/// The station graph's budget is an option of construction, so it holds from the first query
/// on (it used to be set after `new`, too late once the graph existed).
#[test]
fn station_graph_budget_is_honoured() {
    let mut net = line();
    net.w = vec![9.35; 6];
    net.l = vec![800.0; 6];
    let build = |budget: usize| {
        Composer::new(
            &model(),
            &Network {
                n_nodes: net.n,
                u: &net.u,
                v: &net.v,
                length_m: &net.l,
                wind_mps: &net.w,
                wind_dir: &net.d,
            },
            &Stations {
                pads: &net.pads,
                power_w: &net.pw,
            },
            Options::new(Mode::Adaptive, Objective::Energy, None, 1000, budget).unwrap(),
        )
        .unwrap()
    };
    let (small, big) = (build(0), build(1_000_000));
    assert!(!small.station_graph().enabled);
    assert!(big.station_graph().enabled);
    assert_eq!(small.station_graph_legs(), 0);
    let a = small
        .route(0, 3, RouteObjective::Time, Method::Exact)
        .unwrap();
    let b = big
        .route(0, 3, RouteObjective::Time, Method::Exact)
        .unwrap();
    assert_eq!(a.status, Status::Ok);
    assert!((a.total_time_s - b.total_time_s).abs() <= 1e-9 * b.total_time_s);
}

#[test]
fn checked_schedule_and_pairs() {
    let e = super::charge_schedule(&[1.0, -1.0], 2).unwrap_err();
    assert_eq!(
        e.to_string(),
        "jobs[1] = -1: charge times must be finite and >= 0 (s)"
    );
    assert_eq!((e.arg(), e.index()), ("jobs", Some(1)));
    let e = super::charge_schedule(&[1.0], 0).unwrap_err();
    assert_eq!(e.to_string(), "pads: must be >= 1");
    let s = super::charge_schedule(&[3.0, 3.0, 2.0, 2.0, 2.0], 2).unwrap();
    assert_eq!((s.makespan_s, s.exact), (6.0, true));
    let c = line().composer(Mode::Adaptive);
    assert_eq!(c.pairs(&[0, 1], &[3, 2]).unwrap(), vec![(0, 3), (1, 2)]);
    let e = c.pairs(&[0, 1], &[3]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "targets has length 1 but sources has length 2; they must match"
    );
    let e = c.pairs(&[0, -1], &[3, 2]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "pairs[1]: (-1, 2): node indices must be in 0..4"
    );
    assert_eq!((e.arg(), e.index()), ("pairs", Some(1)));
    let e = c
        .route(7, 0, RouteObjective::Time, Method::Exact)
        .unwrap_err();
    assert_eq!(e.to_string(), "source: node index 7 out of range 0..4");
    assert_eq!((e.arg(), e.index()), ("source", None));
}

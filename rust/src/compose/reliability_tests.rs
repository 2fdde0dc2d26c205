//! Unit tests of the reliability fixes in composition: huge pad counts, proven (or honestly
//! unproven) makespans beyond 8 jobs, trivial requests, cancellation and racing inputs.

use super::schedule::{lpt, schedule_with_limit};
use super::{
    charge_schedule, makespan, makespan_lb, schedule, Composer, Method, Network, Options,
    RouteObjective, Stations, Status, EXACT_MAKESPAN_MAX_JOBS, MAKESPAN_NODE_LIMIT,
};
use crate::energy::{EnergyModel, Swarm};
use crate::error::{Cancel, CoreError};
use crate::formation::FormationTable;
use crate::select::{Mode, Objective};
use crate::wind::Scaling;

fn brute_makespan(jobs: &[f64], k: usize) -> f64 {
    let mut best = f64::INFINITY;
    for code in 0..k.pow(jobs.len() as u32) {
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
fn huge_pad_counts_change_nothing_and_allocate_nothing() {
    // 10^12 pads: one slot per pad would abort the process
    let s = charge_schedule(&[1.0, 2.0], 1_000_000_000_000).unwrap();
    assert_eq!((s.makespan_s, s.exact), (2.0, true));
    assert_eq!(s.pad, vec![1, 0]);
    assert_eq!(s.start_s, vec![0.0, 0.0]);
    let s = charge_schedule(&[1.0, 0.0, 2.0], usize::MAX).unwrap();
    assert_eq!(s.pad, vec![1, -1, 0]);
    assert_eq!(makespan(&[3.0, 3.0, 2.0, 2.0, 2.0], usize::MAX), 3.0);
    assert_eq!(makespan_lb(&[3.0, 3.0, 2.0], usize::MAX), 3.0);
    // as many pads as jobs, or more: the same schedule
    let jobs = [5.0, 1.0, 4.0, 2.0];
    assert_eq!(schedule(&jobs, 4), schedule(&jobs, 1 << 40));
}

#[test]
fn the_issue_example_is_now_proven_optimal() {
    // 9 drones on 2 pads: LPT gives 33, the optimum is 31 (= ceil of 61 / 2)
    let jobs: [f64; 9] = [8.0, 6.0, 9.0, 5.0, 6.0, 9.0, 7.0, 6.0, 5.0];
    let mut sorted = jobs.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    assert_eq!(lpt(&sorted, 2).0, 33.0);
    let s = charge_schedule(&jobs, 2).unwrap();
    assert_eq!((s.makespan_s, s.exact, s.lower_bound_s), (31.0, true, 31.0));
    for p in 0..2 {
        let load: f64 = (0..9).filter(|&i| s.pad[i] == p).map(|i| jobs[i]).sum();
        assert!(load <= 31.0);
    }
    // with no budget beyond 8 jobs it stays LPT's, marked not proven, with a lower bound
    let s = schedule_with_limit(&jobs, 2, 1);
    assert!(!s.exact);
    assert_eq!(s.makespan_s, 33.0);
    assert_eq!(s.lower_bound_s, 30.5);
}

#[test]
fn makespan_beyond_eight_jobs_equals_brute_force() {
    let mut seed = 99u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for _ in 0..60 {
        let m = EXACT_MAKESPAN_MAX_JOBS + 1 + (rnd() % 3) as usize;
        let k = 2 + (rnd() % 2) as usize;
        let jobs: Vec<f64> = (0..m).map(|_| (rnd() % 1000) as f64 * 0.37 + 1.0).collect();
        let s = charge_schedule(&jobs, k).unwrap();
        assert!(s.exact, "{jobs:?} on {k}");
        // the same loads (summed in another order: equal up to rounding)
        let b = brute_makespan(&jobs, k);
        assert!(
            (s.makespan_s - b).abs() <= 1e-12 * b,
            "{jobs:?} on {k}: {} vs {b}",
            s.makespan_s
        );
    }
}

#[test]
fn up_to_64_jobs_is_bounded_in_time_and_honest() {
    let mut seed = 4242u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let t0 = std::time::Instant::now();
    let (mut proven, mut total) = (0, 0);
    for _ in 0..40 {
        let m = 9 + (rnd() % 56) as usize; // 9..=64
        let k = 2 + (rnd() % 6) as usize;
        let jobs: Vec<f64> = (0..m)
            .map(|_| (rnd() % 100_000) as f64 * 0.01 + 1.0)
            .collect();
        let s = charge_schedule(&jobs, k).unwrap();
        let mut sorted = jobs.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        assert!(s.makespan_s <= lpt(&sorted, k).0);
        assert!(s.lower_bound_s <= s.makespan_s);
        assert!(s.lower_bound_s >= makespan_lb(&jobs, k) * (1.0 - 1e-12));
        if s.exact {
            assert_eq!(s.lower_bound_s, s.makespan_s);
        }
        proven += s.exact as usize;
        total += 1;
        // the loads are the makespan
        let mut loads = vec![0.0; k];
        for (i, &p) in s.pad.iter().enumerate() {
            loads[p as usize] += jobs[i];
        }
        let span = loads.iter().cloned().fold(0.0, f64::max);
        assert!((span - s.makespan_s).abs() <= 1e-9 * span);
    }
    // 40 schedules within the node budget each (20k nodes): well under a few seconds
    let dt = t0.elapsed().as_secs_f64();
    assert!(dt < 20.0, "{dt}");
    eprintln!("64-job schedules: {proven}/{total} proven in {dt:.2} s (limit {MAKESPAN_NODE_LIMIT} nodes)");
}

/// A 9-drone swarm (no drag, no upwash): only the base power, 177.6 W per drone. A source that
/// is a station with 2 pads of 1 kW, start batteries that leave charge jobs of
/// `[8,6,9,5,6,9,7,6,5]` s, and one service that needs 240 kJ per drone: the swarm must charge at
/// the source.
fn nine_drones() -> (EnergyModel, Vec<f64>) {
    let t = FormationTable::from_flat(1, 1, 9, &[0.0; 9], &[0.0; 9], 9.35, 15.6).unwrap();
    let p3 = Swarm::phantom3(9);
    let cap = p3.capacity_j();
    let jobs = [8.0, 6.0, 9.0, 5.0, 6.0, 9.0, 7.0, 6.0, 5.0];
    let level: Vec<f64> = jobs.iter().map(|j| 1.0 - j * 1000.0 / cap).collect();
    let s = Swarm::new(
        p3.speed_mps,
        p3.battery_mah,
        p3.voltage_v,
        p3.drone_mass_kg,
        p3.base_power_w,
        &[0.0; 9],
        &level,
        &[0.0; 9],
    )
    .unwrap();
    let m = EnergyModel::new(&t, &s, Scaling::Paper).unwrap();
    let length = 240_000.0 / p3.base_power_w * p3.speed_mps;
    (m, vec![length])
}

fn nine_drone_composer() -> Composer {
    let (m, l) = nine_drones();
    Composer::new(
        &m,
        &Network {
            n_nodes: 2,
            u: &[0],
            v: &[1],
            length_m: &l,
            wind_mps: &[9.35],
            wind_dir: &[0],
        },
        &Stations {
            pads: &[2, 0],
            power_w: &[1000.0, f64::NAN],
        },
        Options::default(),
    )
    .unwrap()
}

#[test]
fn a_route_is_optimal_only_when_its_stops_are_proven() {
    let c = nine_drone_composer();
    let r = c.route(0, 1, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Ok, "{r:?}");
    assert_eq!(r.stops.len(), 1);
    let s = &r.stops[0];
    assert!(s.exact);
    assert!((s.charge_s + s.wait_s - 31.0).abs() < 1e-6, "{s:?}");
    assert!(r.optimal);
    // the same stop, its schedule not proven (no node budget): the route is not optimal
    let mut c = nine_drone_composer();
    c.makespan_limit = 1;
    for method in [
        Method::Exact,
        Method::DijkstraThenCheck,
        Method::DijkstraNodeTime,
    ] {
        let r = c.route(0, 1, RouteObjective::Time, method).unwrap();
        assert_eq!(r.status, Status::Ok);
        assert!(!r.stops[0].exact);
        assert!((r.stops[0].charge_s + r.stops[0].wait_s - 33.0).abs() < 1e-6);
        assert!((r.stops[0].lower_bound_s - 30.5).abs() < 1e-6);
        assert!(!r.optimal, "{method:?}");
    }
    let r = c
        .route_many(&[(0, 1), (1, 1)], RouteObjective::Energy, Method::Exact)
        .unwrap();
    assert!(!r[0].optimal);
    assert!(r[1].optimal);
}

/// (u, v, length_m, wind_speed, wind_dir, pads, charge_power_w) of an `n` x `n` grid.
type Grid = (
    Vec<i64>,
    Vec<i64>,
    Vec<f64>,
    Vec<f64>,
    Vec<i64>,
    Vec<i64>,
    Vec<f64>,
);

fn grid(n: usize) -> Grid {
    let (mut u, mut v) = (vec![], vec![]);
    let id = |r: usize, c: usize| (r * n + c) as i64;
    for r in 0..n {
        for c in 0..n {
            if c + 1 < n {
                u.extend([id(r, c), id(r, c + 1)]);
                v.extend([id(r, c + 1), id(r, c)]);
            }
            if r + 1 < n {
                u.extend([id(r, c), id(r + 1, c)]);
                v.extend([id(r + 1, c), id(r, c)]);
            }
        }
    }
    let ns = u.len();
    let l = (0..ns).map(|k| 300.0 + (k % 7) as f64 * 50.0).collect();
    let w = (0..ns).map(|k| (k % 11) as f64).collect();
    let d = (0..ns).map(|k| (k % 3) as i64).collect();
    let pads = (0..n * n).map(|x| if x % 5 == 0 { 2 } else { 0 }).collect();
    let pw = (0..n * n)
        .map(|x| if x % 5 == 0 { 150.0 } else { f64::NAN })
        .collect();
    (u, v, l, w, d, pads, pw)
}

fn grid_composer(n: usize) -> Composer {
    let (u, v, l, w, d, pads, pw) = grid(n);
    let m = EnergyModel::new(
        &FormationTable::paper(),
        &Swarm::phantom3(5),
        Scaling::Paper,
    )
    .unwrap();
    Composer::new(
        &m,
        &Network {
            n_nodes: n * n,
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
        Options::new(
            Mode::Adaptive,
            Objective::Energy,
            None,
            1_000_000,
            100_000_000,
        )
        .unwrap(),
    )
    .unwrap()
}

#[test]
fn trivial_requests_are_the_empty_route() {
    let c = grid_composer(6);
    for method in [
        Method::Exact,
        Method::DijkstraThenCheck,
        Method::DijkstraNodeTime,
    ] {
        for obj in [RouteObjective::Time, RouteObjective::Energy] {
            let r = c.route(7, 7, obj, method).unwrap();
            assert_eq!(r.status, Status::Ok);
            assert_eq!(r.nodes, vec![7]);
            assert!(r.services.is_empty() && r.stops.is_empty() && r.battery_j.is_empty());
            assert_eq!((r.total_time_s, r.total_energy_j), (0.0, 0.0));
            assert_eq!((r.travel_time_s, r.node_time_s), (0.0, 0.0));
            assert_eq!(r.labels, 1);
            assert_eq!(r.optimal, method == Method::Exact);
            assert_eq!(r.start_battery_j.len(), 5);
        }
    }
    // the same as the full search gives
    let full = c.exact_search(7, 7, RouteObjective::Time, &Cancel::new());
    assert_eq!(
        c.route(7, 7, RouteObjective::Time, Method::Exact).unwrap(),
        full
    );
}

#[test]
fn cancelled_calls_return_cancelled_and_keep_nothing() {
    let c = grid_composer(8);
    let cancel = Cancel::new();
    cancel.cancel();
    let pairs: Vec<(usize, usize)> = (0..64).map(|k| (k, 63 - k)).collect();
    let e = c
        .route_many_cancellable(&pairs, RouteObjective::Time, Method::Exact, &cancel)
        .unwrap_err();
    assert_eq!(e, CoreError::Cancelled);
    // an interrupted station graph build is not kept: the composer builds it later
    assert_eq!(
        c.station_graph_legs_cancellable(&cancel),
        Err(CoreError::Cancelled)
    );
    assert!(c.station_graph.get().is_none());
    let legs = c.station_graph_legs();
    assert!(legs > 0);
    assert_eq!(c.station_graph_legs_cancellable(&cancel), Ok(legs)); // built: nothing to cancel
                                                                     // not cancelled: the same as route_many
    let a = c
        .route_many_cancellable(&pairs, RouteObjective::Time, Method::Exact, &Cancel::new())
        .unwrap();
    let b = c
        .route_many(&pairs, RouteObjective::Time, Method::Exact)
        .unwrap();
    assert_eq!(a, b);
    // a cancel set from another thread while the batch runs stops it
    let c = grid_composer(10);
    let pairs: Vec<(usize, usize)> = (0..20_000)
        .map(|k| (k % 100, (k * 37 + 11) % 100))
        .collect();
    let cancel = Cancel::new();
    let t0 = std::time::Instant::now();
    let r = std::thread::scope(|s| {
        let h = s.spawn(|| {
            c.route_many_cancellable(&pairs, RouteObjective::Time, Method::Exact, &cancel)
        });
        std::thread::sleep(std::time::Duration::from_millis(30));
        cancel.cancel();
        h.join().unwrap()
    });
    assert_eq!(r.unwrap_err(), CoreError::Cancelled);
    assert!(t0.elapsed().as_secs_f64() < 2.0);
    // construction with a cancelled token
    let (u, v, l, w, d, pads, pw) = grid(4);
    let m = EnergyModel::new(
        &FormationTable::paper(),
        &Swarm::phantom3(5),
        Scaling::Paper,
    )
    .unwrap();
    let net = Network {
        n_nodes: 16,
        u: &u,
        v: &v,
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    let st = Stations {
        pads: &pads,
        power_w: &pw,
    };
    let e = Composer::new_cancellable(&m, &net, &st, Options::default(), &cancel).unwrap_err();
    assert_eq!(e, CoreError::Cancelled);
}

#[test]
fn bad_pairs_show_the_values_given() {
    let c = grid_composer(3);
    let e = c
        .route_many(
            &[(0, 1), (usize::MAX, 2)],
            RouteObjective::Time,
            Method::Exact,
        )
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "pairs[1]: ({}, 2): node indices must be in 0..9",
            usize::MAX
        )
    );
    let e = c.pairs(&[0, i64::MIN], &[1, 2]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "pairs[1]: (-9223372036854775808, 2): node indices must be in 0..9"
    );
}

/// A timing probe, not a test: `cargo test --profile dev-opt --lib time_trivial -- --ignored
/// --nocapture`. Per-request time of trivial requests (source == target) through the shortcut
/// and through the full search, on a 50 x 50 grid (2,500 nodes, like the Copenhagen network).
#[test]
#[ignore]
fn time_trivial_requests() {
    let c = grid_composer(50);
    let n = 2_000;
    let pairs: Vec<(usize, usize)> = (0..n).map(|k| (k % 2500, k % 2500)).collect();
    let t = std::time::Instant::now();
    for &(s, g) in &pairs {
        std::hint::black_box(c.exact_search(s, g, RouteObjective::Time, &Cancel::new()));
    }
    let full = t.elapsed().as_secs_f64() / n as f64;
    let pairs: Vec<(usize, usize)> = (0..100_000).map(|k| (k % 2500, k % 2500)).collect();
    let t = std::time::Instant::now();
    let r = c
        .route_many(&pairs, RouteObjective::Time, Method::Exact)
        .unwrap();
    let fast = t.elapsed().as_secs_f64() / pairs.len() as f64;
    assert!(r.iter().all(|r| r.status == Status::Ok && r.optimal));
    println!(
        "trivial request: full search {:.1} us, shortcut {:.2} us (route_many of 100k), ratio {:.0}x",
        full * 1e6,
        fast * 1e6,
        full / fast
    );
}

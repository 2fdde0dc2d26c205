//! The public Rust API end to end: the paper's table and the Phantom 3 swarm, a selection, and a
//! composed route with a charging stop checked against a brute force over all stop choices.

use sdaas_fast::{
    beaufort, charge_schedule, select, ComposeOptions, Composer, CoreError, EnergyModel,
    FormationTable, Method, Mode, Network, Objective, RouteObjective, Scaling, SelectOptions,
    Services, Stations, Status, Swarm,
};

fn model() -> EnergyModel {
    EnergyModel::new(
        &FormationTable::paper(),
        &Swarm::phantom3(5),
        Scaling::Paper,
    )
    .unwrap()
}

#[test]
fn paper_table_4_and_a_selection() {
    let m = model();
    // Table 4: vee (3) with a front wind (0), 1337.69 W per drone
    assert!((m.mean_aero_power_w(3, 0) - 1337.69).abs() < 0.05);
    assert!((m.capacity_j() - 245_145.6).abs() < 1e-6);
    assert_eq!(beaufort(9.35), 5);
    let (l, w, d) = (
        [1000.0, 1000.0, 1000.0, 90_000.0],
        [9.35, 9.35, 14.0, 9.35],
        [0i64, 1, 0, 0],
    );
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    let opts = SelectOptions {
        mode: Mode::Adaptive,
        objective: Objective::Energy,
        drone_energy: false,
        parallel_threshold: usize::MAX,
    };
    let r = select(&m, &s, &opts).unwrap();
    // front -> vee, right -> diamond; unsafe wind; too long for the battery
    assert_eq!(r.formation, vec![3, 4, -1, 3]);
    assert_eq!(r.selected, vec![true, true, false, false]);
    let e = select(
        &m,
        &Services {
            length_m: &[1.0, f64::NAN],
            wind_mps: &[1.0, 1.0],
            wind_dir: &[0, 0],
        },
        &opts,
    )
    .unwrap_err();
    assert_eq!((e.arg(), e.index()), ("length_m", Some(1)));
}

/// A line 0 - 1 - 2 - 3 - 4 (both directions), 800 m per segment at Beaufort 5 with a front
/// wind: two segments fit in one battery, more do not. Stations at 1, 2 and 3.
struct Line {
    u: Vec<i64>,
    v: Vec<i64>,
    l: Vec<f64>,
    w: Vec<f64>,
    d: Vec<i64>,
    pads: Vec<i64>,
    pw: Vec<f64>,
}

fn line() -> Line {
    let (mut u, mut v) = (vec![], vec![]);
    for k in 0..4 {
        u.extend([k, k + 1]);
        v.extend([k + 1, k]);
    }
    Line {
        u,
        v,
        l: vec![800.0; 8],
        w: vec![9.35; 8],
        d: vec![0; 8],
        pads: vec![0, 1, 2, 3, 0],
        pw: vec![f64::NAN, 80.0, 100.0, 120.0, f64::NAN],
    }
}

#[test]
fn route_with_a_charging_stop_equals_brute_force() {
    let m = model();
    let g = line();
    let net = Network {
        n_nodes: 5,
        u: &g.u,
        v: &g.v,
        length_m: &g.l,
        wind_mps: &g.w,
        wind_dir: &g.d,
    };
    let st = Stations {
        pads: &g.pads,
        power_w: &g.pw,
    };
    let opts = ComposeOptions::parse("adaptive", "energy", None, 100_000, 1_000_000).unwrap();
    let c = Composer::new(&m, &net, &st, opts).unwrap();
    let r = c.route(0, 4, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r.status, Status::Ok);
    assert!(r.optimal);
    assert_eq!(r.nodes, vec![0, 1, 2, 3, 4]);
    assert!(!r.stops.is_empty());

    // brute force on the straight path: every subset of the stations 1, 2, 3 to charge at
    let svc = c.services();
    let n = c.n_drones();
    let full: Vec<f64> = (0..n).map(|_| m.capacity_j()).collect();
    let hop = |k: usize| 2 * k; // service k -> k+1
    let mut best = f64::INFINITY;
    for mask in 0u32..8 {
        let mut bat = m.available_j().to_vec();
        let mut t = 0.0;
        let mut ok = true;
        for k in 0..4 {
            if k >= 1 && mask & (1 << (k - 1)) != 0 {
                let jobs: Vec<f64> = bat
                    .iter()
                    .zip(&full)
                    .map(|(b, f)| (f - b) / g.pw[k])
                    .collect();
                t += charge_schedule(&jobs, g.pads[k] as usize)
                    .unwrap()
                    .makespan_s;
                bat.clone_from(&full);
            }
            let s = hop(k);
            for (i, b) in bat.iter_mut().enumerate() {
                *b -= svc.drone_energy_j[s * n + i];
                ok &= *b >= 0.0;
            }
            t += svc.travel_s[s];
        }
        if ok {
            best = best.min(t);
        }
    }
    assert!(best.is_finite());
    assert!(
        (r.total_time_s - best).abs() <= 1e-9 * best,
        "{} vs {best}",
        r.total_time_s
    );
    // the batch gives the same; bad requests name the argument and index
    let pairs = c.pairs(&[0, 4], &[4, 0]).unwrap();
    let many = c
        .route_many(&pairs, RouteObjective::Time, Method::Exact)
        .unwrap();
    assert_eq!(many[0], r);
    let e: CoreError = c.pairs(&[0, 9], &[4, 0]).unwrap_err();
    assert_eq!((e.arg(), e.index()), ("pairs", Some(1)));
    // without stations the trip is impossible
    let st0 = Stations {
        pads: &[0; 5],
        power_w: &g.pw,
    };
    let c0 = Composer::new(&m, &net, &st0, ComposeOptions::default()).unwrap();
    let r0 = c0.route(0, 4, RouteObjective::Time, Method::Exact).unwrap();
    assert_eq!(r0.status, Status::Battery);
}

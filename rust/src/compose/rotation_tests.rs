//! Rotation in flight against a literal brute force: every walk of the form docs/compose.md
//! argues suffices, times every assignment on every hop (no deduplication, no dominance).

use super::{Composer, Method, Network, Options, Route, RouteObjective, Stations, Status};
use crate::assign::Assignment;
use crate::energy::{EnergyModel, Swarm};
use crate::formation::FormationTable;
use crate::select::{Mode, Objective};
use crate::wind::Scaling;

use crate::testutil::Rng;

/// A random table of `n` drones (some positions of equal power), and a swarm whose drones are
/// alike (same payload and reserve) when `alike`.
fn random_model(rng: &mut Rng, n: usize, alike: bool) -> EnergyModel {
    let (nf, nd) = (1 + rng.below(2), 1 + rng.below(3));
    let drag: Vec<f64> = (0..nf * nd * n)
        .map(|_| 40.0 + rng.below(4) as f64 * 40.0)
        .collect();
    let upwash: Vec<f64> = (0..nf * n)
        .map(|_| rng.below(3) as f64 * 50.0 - 50.0)
        .collect();
    let table = FormationTable::from_flat(nf, nd, n, &drag, &upwash, 9.35, 15.6).unwrap();
    let payload: Vec<f64> = (0..n)
        .map(|_| {
            if alike {
                0.5
            } else {
                rng.below(3) as f64 * 0.4
            }
        })
        .collect();
    let level: Vec<f64> = (0..n).map(|_| 0.3 + 0.7 * rng.unit()).collect();
    let reserve: Vec<f64> = (0..n)
        .map(|i| {
            if alike {
                0.05
            } else {
                0.2 * level[i] * rng.unit()
            }
        })
        .collect();
    let swarm = Swarm::new(15.6, 4480.0, 15.2, 1.28, 177.64, &payload, &level, &reserve).unwrap();
    EnergyModel::new(&table, &swarm, Scaling::Paper).unwrap()
}

struct Case {
    n: usize,
    u: Vec<i64>,
    v: Vec<i64>,
    l: Vec<f64>,
    w: Vec<f64>,
    d: Vec<i64>,
    pads: Vec<i64>,
    pw: Vec<f64>,
}

impl Case {
    fn random(rng: &mut Rng, nd: usize) -> Case {
        let n = 3 + rng.below(3);
        let mut c = Case {
            n,
            u: vec![],
            v: vec![],
            l: vec![],
            w: vec![],
            d: vec![],
            pads: vec![],
            pw: vec![],
        };
        for a in 0..n {
            for b in a + 1..n {
                if rng.below(100) < 60 {
                    let len = 200.0 + rng.below(1500) as f64;
                    c.u.extend([a as i64, b as i64]);
                    c.v.extend([b as i64, a as i64]);
                    c.l.extend([len, len]);
                    for _ in 0..2 {
                        c.w.push(if rng.below(10) == 0 {
                            14.0
                        } else {
                            7.0 + rng.below(68) as f64 / 10.0
                        });
                        c.d.push(rng.below(nd) as i64);
                    }
                }
            }
        }
        for _ in 0..n {
            let k = if rng.below(100) < 40 {
                1 + rng.below(3) as i64
            } else {
                0
            };
            c.pads.push(k);
            c.pw.push(if k > 0 {
                50.0 + rng.below(200) as f64
            } else {
                f64::NAN
            });
        }
        c
    }

    fn composer(&self, m: &EnergyModel, mode: Mode, a: Assignment, budget: usize) -> Composer {
        self.composer_rotating(m, mode, (a, budget), 0.0)
    }

    /// [`Case::composer`] with a rotation cost of `rot_s` seconds.
    fn composer_rotating(
        &self,
        m: &EnergyModel,
        mode: Mode,
        (a, budget): (Assignment, usize),
        rot_s: f64,
    ) -> Composer {
        let o = Options::new(mode, Objective::Energy, None, 1_000_000, 100_000_000)
            .unwrap()
            .with_assignment(a, budget)
            .with_rotation_s(rot_s)
            .unwrap();
        Composer::new(
            m,
            &Network {
                n_nodes: self.n,
                u: &self.u,
                v: &self.v,
                length_m: &self.l,
                wind_mps: &self.w,
                wind_dir: &self.d,
            },
            &Stations {
                pads: &self.pads,
                power_w: &self.pw,
            },
            o,
        )
        .unwrap()
    }
}

/// Drone `i`'s energy in position `p` on service `s` of `c` (J), literally.
fn energy(m: &EnergyModel, c: &Composer, case: &Case, s: usize, i: usize, p: usize) -> f64 {
    let f = c.formation[s] as usize;
    let d = case.d[s] as usize;
    let t = case.l[s] / m.speed_mps;
    let k = (f * m.n_directions + d) * m.n_drones;
    t * (m.base_w[i] + m.wind_factor(case.w[s]) * m.aero_w[k + p])
}

fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![vec![]];
    }
    let mut out = vec![];
    for p in permutations(n - 1) {
        for k in 0..n {
            let mut q = p.clone();
            q.insert(k, n - 1);
            out.push(q);
        }
    }
    out
}

/// The best (primary, secondary) over every walk of simple paths between distinct stops and
/// every assignment on every hop.
fn brute(
    m: &EnergyModel,
    c: &Composer,
    case: &Case,
    src: usize,
    tgt: usize,
    obj: RouteObjective,
) -> Option<(f64, f64)> {
    brute_rotating(m, c, case, (src, tgt), obj, 0.0)
}

/// [`brute`] with `rot_s` seconds added for every hop flown with another assignment than the
/// hop before it, when no charge lies between them (cutting a cycle of a walk still never costs
/// more: if the assignments before and after the cycle differ, the cycle changed it at least
/// once).
fn brute_rotating(
    m: &EnergyModel,
    c: &Composer,
    case: &Case,
    (src, tgt): (usize, usize),
    obj: RouteObjective,
    rot_s: f64,
) -> Option<(f64, f64)> {
    let perms = permutations(c.n_drones);
    let mut best: Option<(f64, f64)> = None;
    #[allow(clippy::too_many_arguments)]
    fn dfs(
        m: &EnergyModel,
        c: &Composer,
        case: &Case,
        perms: &[Vec<usize>],
        (x, tgt): (usize, usize),
        (bat, last, rot_s): (Vec<f64>, Option<&[usize]>, f64),
        (t, e): (f64, f64),
        seg: &mut Vec<bool>,
        used: &mut Vec<bool>,
        found: &mut dyn FnMut(f64, f64),
    ) {
        if x == tgt {
            found(t, e);
            return;
        }
        if c.is_station(x) && !used[x] {
            let ct = c.node_time(x, &bat, &mut vec![]);
            used[x] = true;
            let mut seg2 = vec![false; c.n_nodes];
            seg2[x] = true;
            let full = c.full_j.clone();
            dfs(
                m,
                c,
                case,
                perms,
                (x, tgt),
                (full, None, rot_s),
                (t + ct, e),
                &mut seg2,
                used,
                found,
            );
            used[x] = false;
        }
        for s in 0..case.u.len() {
            if case.u[s] as usize != x || !c.safe[s] {
                continue;
            }
            let y = case.v[s] as usize;
            if seg[y] {
                continue;
            }
            for sigma in perms {
                let nb: Vec<f64> = (0..bat.len())
                    .map(|i| bat[i] - energy(m, c, case, s, i, sigma[i]))
                    .collect();
                if nb.iter().any(|&b| b < 0.0) {
                    continue;
                }
                seg[y] = true;
                let turn = if last.is_some_and(|l| l != &sigma[..]) {
                    rot_s
                } else {
                    0.0
                };
                let te = (t + c.time_s[s] + turn, e + c.energy_j[s]);
                let next = (nb, Some(&sigma[..]), rot_s);
                dfs(m, c, case, perms, (y, tgt), next, te, seg, used, found);
                seg[y] = false;
            }
        }
    }
    let mut seg = vec![false; c.n_nodes];
    seg[src] = true;
    let mut used = vec![false; c.n_nodes];
    let mut found = |t: f64, e: f64| {
        let key = match obj {
            RouteObjective::Time => (t, e),
            RouteObjective::Energy => (e, t),
        };
        if best.is_none_or(|b| key.0 < b.0) {
            best = Some(key);
        }
    };
    let start = c.start_j.clone();
    dfs(
        m,
        c,
        case,
        &perms,
        (src, tgt),
        (start, None, rot_s),
        (0.0, 0.0),
        &mut seg,
        &mut used,
        &mut found,
    );
    best
}

fn primary(r: &Route, obj: RouteObjective) -> f64 {
    match obj {
        RouteObjective::Time => r.total_time_s,
        RouteObjective::Energy => r.total_energy_j,
    }
}

/// The route flown literally: each hop's assignment is a permutation, the batteries after it are
/// the ones before minus each drone's energy in its position (bit for bit), above the reserves.
fn replay(m: &EnergyModel, c: &Composer, case: &Case, r: &Route) {
    let n = c.n_drones;
    assert_eq!(r.assignment.len(), r.services.len() * n);
    let mut bat = c.start_j.clone();
    let mut stops = r.stops.iter().peekable();
    let (mut last, mut turns): (Option<&[u8]>, usize) = (None, 0);
    for (k, &s) in r.services.iter().enumerate() {
        if stops.peek().is_some_and(|st| st.position == k) {
            stops.next();
            bat = c.full_j.clone();
            last = None;
        }
        let sigma = &r.assignment[k * n..(k + 1) * n];
        turns += last.is_some_and(|l| l != sigma) as usize;
        last = Some(sigma);
        let mut seen = vec![false; n];
        for &p in sigma {
            assert!(!seen[p as usize], "not a permutation: {sigma:?}");
            seen[p as usize] = true;
        }
        for i in 0..n {
            bat[i] -= energy(m, c, case, s, i, sigma[i] as usize);
            assert!(bat[i] >= 0.0, "drone {i} below its reserve on hop {k}");
            assert_eq!(
                bat[i] + c.reserve_j[i],
                r.battery_j[k * n + i],
                "hop {k} drone {i}"
            );
        }
    }
    // the rotation time is the cost times the reassignments without a stop between
    let rot_s = c.options.rotation_s();
    assert_eq!(
        r.rotation_time_s,
        turns as f64 * rot_s,
        "{turns} reassignments"
    );
    let total = r.travel_time_s + r.node_time_s + r.rotation_time_s;
    assert!((r.total_time_s - total).abs() <= 1e-9 * total.max(1.0));
}

/// A random 2- or 3-drone model (alike drones when `alike`), a random graph for it, and the
/// mode of case `case_no` (Adaptive for even cases).
fn random_instance(rng: &mut Rng, case_no: usize, alike: bool) -> (EnergyModel, Case, Mode) {
    let n = 2 + rng.below(2);
    let m = random_model(rng, n, alike);
    let case = Case::random(rng, m.n_directions);
    let mode = if case_no.is_multiple_of(2) {
        Mode::Adaptive
    } else {
        Mode::Fixed
    };
    (m, case, mode)
}

/// Route `r` against the brute force's optimum `b`: no route when it has none; else a route of
/// the same value, proven optimal (unless a stop's node time is not), that replays. Returns
/// the value when there is one.
fn agrees(
    m: &EnergyModel,
    (c, case): (&Composer, &Case),
    r: &Route,
    (b, obj): (Option<(f64, f64)>, RouteObjective),
    what: &str,
) -> Option<f64> {
    let Some((p, _)) = b else {
        assert_ne!(r.status, Status::Ok, "{what}: {r:?}");
        return None;
    };
    assert_eq!(r.status, Status::Ok, "{what}: brute {p}");
    let v = primary(r, obj);
    assert!(
        (v - p).abs() <= 1e-9 * p.abs().max(1.0),
        "{what}: {v} vs brute {p}"
    );
    assert!(r.optimal || r.stops.iter().any(|s| !s.exact), "{what}");
    replay(m, c, case, r);
    Some(v)
}

/// The rotating search equals the brute force over every assignment (proven optimal, with a
/// zero gap), is never worse than the fixed assignment, and its routes replay.
#[test]
fn rotation_equals_brute_force_over_every_assignment() {
    let mut rng = Rng(0x5eed_2026);
    let (mut checked, mut gained, mut alike_cases) = (0, 0, 0);
    for case_no in 0..160 {
        let alike = case_no % 3 == 0;
        let (m, case, mode) = random_instance(&mut rng, case_no, alike);
        let best = case.composer(&m, mode, Assignment::Best, 1_000_000);
        let fixed = case.composer(&m, mode, Assignment::Fixed, 0);
        let (src, tgt) = (rng.below(case.n), rng.below(case.n));
        for obj in [RouteObjective::Time, RouteObjective::Energy] {
            let r = best.route(src, tgt, obj, Method::Exact).unwrap();
            let f = fixed.route(src, tgt, obj, Method::Exact).unwrap();
            let b = brute(&m, &best, &case, src, tgt, obj);
            let what = format!("case {case_no} {obj:?}");
            if let Some(v) = agrees(&m, (&best, &case), &r, (b, obj), &what) {
                assert!(r.lower_bound <= v && r.lower_bound >= v * (1.0 - 1e-9));
                checked += 1;
                alike_cases += alike as usize;
            }
            if f.status == Status::Ok {
                assert_eq!(
                    r.status,
                    Status::Ok,
                    "case {case_no}: fixed flies, best not"
                );
                let (v, fv) = (primary(&r, obj), primary(&f, obj));
                assert!(v <= fv * (1.0 + 1e-12), "case {case_no}: {v} > fixed {fv}");
                gained += (v < fv * (1.0 - 1e-9)) as usize;
            } else if r.status == Status::Ok {
                gained += 1;
            }
        }
    }
    assert!(checked >= 100, "only {checked} routes checked");
    assert!(alike_cases >= 20, "only {alike_cases} with alike drones");
    eprintln!("checked {checked}, alike {alike_cases}, gained {gained}");
    assert!(gained >= 5, "rotation gained on only {gained} requests");
}

/// Without the search over every assignment (`rotation_max_labels = 0`) the route is the better
/// of the fixed assignment's and the bottleneck rotation's: never worse than fixed, never better
/// than the brute force, and its lower bound is below the optimum.
#[test]
fn rotation_without_the_exhaustive_phase_is_bounded_both_ways() {
    let mut rng = Rng(0xb07713);
    let mut checked = 0;
    for case_no in 0..160 {
        let n = 2 + rng.below(2);
        let m = random_model(&mut rng, n, case_no % 2 == 0);
        let case = Case::random(&mut rng, m.n_directions);
        let best = case.composer(&m, Mode::Adaptive, Assignment::Best, 0);
        let fixed = case.composer(&m, Mode::Adaptive, Assignment::Fixed, 0);
        let (src, tgt) = (rng.below(case.n), rng.below(case.n));
        let obj = RouteObjective::Time;
        let r = best.route(src, tgt, obj, Method::Exact).unwrap();
        let f = fixed.route(src, tgt, obj, Method::Exact).unwrap();
        if f.status == Status::Ok {
            assert_eq!(r.status, Status::Ok);
            assert!(r.total_time_s <= f.total_time_s * (1.0 + 1e-12));
        }
        if let (Some((p, _)), Status::Ok) = (brute(&m, &best, &case, src, tgt, obj), r.status) {
            assert!(r.total_time_s >= p * (1.0 - 1e-9), "case {case_no}");
            assert!(r.lower_bound <= p * (1.0 + 1e-9), "case {case_no}");
            replay(&m, &best, &case, &r);
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked}");
}

/// With `epsilon`, every bound the rotating planner reports holds for the optimum over every
/// assignment (the brute force), and a route the search over every assignment finished is within
/// `1 + epsilon` of it; half the cases with a rotation cost of 5 s (and its brute force).
#[test]
fn rotation_with_epsilon_keeps_its_promise() {
    let mut rng = Rng(0xe951);
    let mut checked = 0;
    for case_no in 0..240 {
        let n = 2 + rng.below(2);
        let m = random_model(&mut rng, n, case_no % 3 == 0);
        let case = Case::random(&mut rng, m.n_directions);
        // every other case with a rotation cost (the bound ignores it: still a lower bound)
        let rot_s = if case_no % 2 == 1 { 5.0 } else { 0.0 };
        let a = (Assignment::Best, 1_000_000);
        let best = case.composer_rotating(&m, Mode::Adaptive, a, rot_s);
        let (src, tgt) = (rng.below(case.n), rng.below(case.n));
        let obj = RouteObjective::Time;
        let eps = 0.05;
        let lim = super::Limits::new(eps, None).unwrap();
        let r = best
            .route_limited(
                src,
                tgt,
                obj,
                Method::Exact,
                &lim,
                &crate::error::Cancel::new(),
            )
            .unwrap();
        match brute_rotating(&m, &best, &case, (src, tgt), obj, rot_s) {
            None => assert_ne!(r.status, Status::Ok, "case {case_no}"),
            Some((p, _)) => {
                assert_eq!(r.status, Status::Ok, "case {case_no}");
                assert!(
                    r.lower_bound <= p * (1.0 + 1e-9),
                    "case {case_no}: bound {} > {p}",
                    r.lower_bound
                );
                assert!(r.total_time_s >= p * (1.0 - 1e-9), "case {case_no}");
                assert!(
                    r.total_time_s <= p * (1.0 + eps) * (1.0 + 1e-9),
                    "case {case_no}"
                );
                replay(&m, &best, &case, &r);
                checked += 1;
            }
        }
    }
    assert!(checked >= 100, "only {checked}");
}

/// With a rotation cost (`rotation_s` > 0) the rotating search equals the brute force that
/// charges it on every reassignment without a stop between: proven optimal, never worse than the
/// fixed assignment (which never reassigns), and its routes replay with their rotation time.
/// The cost changes the answer on some requests (fewer reassignments, or a later arrival).
#[test]
fn rotation_cost_equals_brute_force() {
    let mut rng = Rng(0x0707_2026);
    let (mut checked, mut changed, mut turned, mut alike_cases) = (0, 0, 0, 0);
    for case_no in 0..480 {
        let alike = case_no % 4 == 0;
        let (m, case, mode) = random_instance(&mut rng, case_no, alike);
        let rot_s = [0.5, 5.0, 60.0, 1e6][case_no % 8 / 2];
        let best = case.composer_rotating(&m, mode, (Assignment::Best, 1_000_000), rot_s);
        let free = case.composer(&m, mode, Assignment::Best, 1_000_000);
        let fixed = case.composer(&m, mode, Assignment::Fixed, 0);
        let (src, tgt) = (rng.below(case.n), rng.below(case.n));
        for obj in [RouteObjective::Time, RouteObjective::Energy] {
            let r = best.route(src, tgt, obj, Method::Exact).unwrap();
            let b = brute_rotating(&m, &best, &case, (src, tgt), obj, rot_s);
            let what = format!("case {case_no} {obj:?} rotation {rot_s} s");
            if let Some(v) = agrees(&m, (&best, &case), &r, (b, obj), &what) {
                checked += 1;
                alike_cases += alike as usize;
                turned += (r.rotation_time_s > 0.0) as usize;
                if obj == RouteObjective::Time {
                    let z = free.route(src, tgt, obj, Method::Exact).unwrap();
                    assert!(z.total_time_s <= v * (1.0 + 1e-12), "case {case_no}");
                    changed += (v > z.total_time_s * (1.0 + 1e-9)) as usize;
                }
            }
            let f = fixed.route(src, tgt, obj, Method::Exact).unwrap();
            if f.status == Status::Ok {
                assert_eq!(r.status, Status::Ok, "case {case_no}: fixed flies");
                let (v, fv) = (primary(&r, obj), primary(&f, obj));
                assert!(v <= fv * (1.0 + 1e-12), "case {case_no}: {v} > fixed {fv}");
            }
        }
    }
    eprintln!("checked {checked}, changed {changed}, turned {turned}, alike {alike_cases}");
    assert!(checked >= 300, "only {checked} routes checked");
    assert!(alike_cases >= 50, "only {alike_cases} with alike drones");
    assert!(changed >= 8, "the cost changed only {changed} answers");
    assert!(turned >= 8, "only {turned} routes reassign");
}

/// `rotation_s` must be a finite number of seconds >= 0.
#[test]
fn rotation_cost_is_checked() {
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let e = Options::default().with_rotation_s(bad).unwrap_err();
        assert!(e.to_string().contains("rotation_s"), "{e}");
    }
    assert_eq!(
        Options::default()
            .with_rotation_s(-0.0)
            .unwrap()
            .rotation_s()
            .to_bits(),
        0
    );
}

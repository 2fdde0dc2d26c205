use super::*;
use crate::energy::Swarm;
use crate::formation::FormationTable;
use crate::wind::Scaling;

use crate::testutil::Rng;

pub(crate) fn random_model(rng: &mut Rng, n: usize) -> EnergyModel {
    let (nf, nd) = (1 + rng.below(3), 1 + rng.below(3));
    // coarse values give exact ties too
    let coarse = rng.below(2) == 0;
    let val = |rng: &mut Rng, scale: f64| {
        if coarse {
            rng.below(4) as f64 * scale / 4.0
        } else {
            rng.unit() * scale
        }
    };
    let drag: Vec<f64> = (0..nf * nd * n).map(|_| val(rng, 2.0)).collect();
    let upwash: Vec<f64> = (0..nf * n).map(|_| val(rng, 10.0) - 5.0).collect();
    let table = FormationTable::from_flat(nf, nd, n, &drag, &upwash, 9.35, 15.6).unwrap();
    let payload: Vec<f64> = (0..n).map(|_| val(rng, 1.0)).collect();
    let level: Vec<f64> = (0..n).map(|_| 0.5 + 0.5 * rng.unit()).collect();
    let reserve: Vec<f64> = level.iter().map(|b| b * 0.3 * rng.unit()).collect();
    let swarm = Swarm::new(15.6, 4480.0, 15.2, 1.28, 177.64, &payload, &level, &reserve).unwrap();
    EnergyModel::new(&table, &swarm, Scaling::Paper).unwrap()
}

fn r(m: &EnergyModel, f: usize, d: usize, t: f64, s: f64, i: usize, p: usize) -> f64 {
    let k = (f * m.n_directions + d) * m.n_drones;
    m.available_j[i] - t * (m.base_w[i] + s * m.aero_w[k + p])
}

/// Every permutation in lexicographic order; the first one with the largest minimum.
fn enumerate(m: &EnergyModel, f: usize, d: usize, t: f64, s: f64) -> (Vec<u8>, f64) {
    let n = m.n_drones;
    let mut perm: Vec<usize> = (0..n).collect();
    let mut best: Option<(Vec<u8>, f64)> = None;
    loop {
        let v = (0..n)
            .map(|i| r(m, f, d, t, s, i, perm[i]))
            .fold(f64::INFINITY, f64::min);
        if best.as_ref().is_none_or(|b| v > b.1) {
            best = Some((perm.iter().map(|&p| p as u8).collect(), v));
        }
        // next permutation (lexicographic)
        let Some(i) = (0..n.saturating_sub(1))
            .rev()
            .find(|&i| perm[i] < perm[i + 1])
        else {
            break;
        };
        let j = (i + 1..n).rev().find(|&j| perm[j] > perm[i]).unwrap();
        perm.swap(i, j);
        perm[i + 1..].reverse();
    }
    best.unwrap()
}

/// Kuhn's augmenting paths on the graph `R >= v`, with drones `0..first` fixed to `fixed` and
/// their positions taken: can the rest be matched?
fn matchable(m: &EnergyModel, q: (usize, usize, f64, f64), v: f64, fixed: &[usize]) -> bool {
    let n = m.n_drones;
    let (f, d, t, s) = q;
    let mut owner: Vec<Option<usize>> = vec![None; n];
    for (i, &p) in fixed.iter().enumerate() {
        owner[p] = Some(i);
    }
    fn augment(
        i: usize,
        ok: &dyn Fn(usize, usize) -> bool,
        owner: &mut [Option<usize>],
        seen: &mut [bool],
        locked: &[bool],
    ) -> bool {
        for p in 0..owner.len() {
            if seen[p] || locked[p] || !ok(i, p) {
                continue;
            }
            seen[p] = true;
            if owner[p].is_none() || augment(owner[p].unwrap(), ok, owner, seen, locked) {
                owner[p] = Some(i);
                return true;
            }
        }
        false
    }
    let locked: Vec<bool> = (0..n).map(|p| fixed.contains(&p)).collect();
    let ok = |i: usize, p: usize| r(m, f, d, t, s, i, p) >= v;
    (fixed.len()..n).all(|i| {
        let mut seen = vec![false; n];
        augment(i, &ok, &mut owner, &mut seen, &locked)
    })
}

/// The textbook bottleneck assignment: thresholds sorted, binary search, augmenting paths; then
/// the lexicographically smallest assignment drone by drone.
fn general(m: &EnergyModel, f: usize, d: usize, t: f64, s: f64) -> (Vec<u8>, f64) {
    let n = m.n_drones;
    let q = (f, d, t, s);
    let mut c: Vec<f64> = (0..n * n).map(|k| r(m, f, d, t, s, k / n, k % n)).collect();
    c.sort_by(f64::total_cmp);
    c.dedup();
    let (mut lo, mut hi) = (0, c.len());
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if matchable(m, q, c[mid], &[]) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v = c[lo];
    let mut fixed = vec![];
    for i in 0..n {
        let p = (0..n)
            .find(|&p| {
                !fixed.contains(&p) && r(m, f, d, t, s, i, p) >= v && {
                    let mut g = fixed.clone();
                    g.push(p);
                    matchable(m, q, v, &g)
                }
            })
            .unwrap();
        fixed.push(p);
    }
    (fixed.iter().map(|&p| p as u8).collect(), v)
}

pub(crate) fn random_service(rng: &mut Rng, m: &EnergyModel) -> (usize, usize, f64, f64) {
    let f = rng.below(m.n_formations);
    let d = rng.below(m.n_directions);
    let t = match rng.below(4) {
        0 => 0.0,
        _ => rng.unit() * 1500.0,
    };
    let s = [0.0, 0.25, 0.5, 1.0, 2.0][rng.below(5)];
    (f, d, t, s)
}

#[test]
fn equals_enumeration_small_swarms() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for n in 1..=7 {
        for _ in 0..60 {
            let m = random_model(&mut rng, n);
            for _ in 0..10 {
                let (f, d, t, s) = random_service(&mut rng, &m);
                let got = bottleneck(&m, f, d, t, s);
                let want = enumerate(&m, f, d, t, s);
                assert_eq!(got.1.to_bits(), want.1.to_bits(), "n={n} value");
                assert_eq!(got.0, want.0, "n={n} sigma");
            }
        }
    }
}

#[test]
fn equals_general_matching_large_swarms() {
    let mut rng = Rng(12345);
    for &n in &[8usize, 9, 13, 24, 64] {
        for _ in 0..6 {
            let m = random_model(&mut rng, n);
            for _ in 0..4 {
                let (f, d, t, s) = random_service(&mut rng, &m);
                let got = bottleneck(&m, f, d, t, s);
                let want = general(&m, f, d, t, s);
                assert_eq!(got.1.to_bits(), want.1.to_bits(), "n={n} value");
                assert_eq!(got.0, want.0, "n={n} sigma");
            }
        }
    }
}

#[test]
fn identity_when_drones_are_alike() {
    let m = EnergyModel::new(
        &FormationTable::paper(),
        &Swarm::phantom3(5),
        Scaling::Paper,
    )
    .unwrap();
    for f in 0..m.n_formations {
        for d in 0..m.n_directions {
            let (sigma, v) = bottleneck(&m, f, d, 100.0, 1.0);
            assert_eq!(sigma, vec![0, 1, 2, 3, 4]);
            assert_eq!(v.to_bits(), m.min_reserve(f, d, 100.0, 1.0).to_bits());
        }
    }
}

#[test]
fn weak_drone_leaves_the_lead() {
    // vee (3) against a front wind (0): the leader carries the most drag
    let mut s = Swarm::phantom3(5);
    s.battery_level[0] = 0.5;
    let m = EnergyModel::new(&FormationTable::paper(), &s, Scaling::Paper).unwrap();
    let t = 900.0;
    let (sigma, v) = bottleneck(&m, 3, 0, t, 1.0);
    assert_ne!(sigma[0], 0, "{sigma:?}");
    assert!(v > m.min_reserve(3, 0, t, 1.0));
}

#[test]
fn parse_names() {
    assert_eq!(Assignment::parse("best").unwrap(), Assignment::Best);
    assert_eq!(Assignment::parse("fixed").unwrap().name(), "fixed");
    let e = Assignment::parse("any").unwrap_err();
    assert_eq!(e.arg(), "assignment");
}

#[test]
fn selection_best_never_worse_than_fixed() {
    use crate::error::Cancel;
    use crate::select::assigned::select_assigned;
    use crate::select::{Mode, Objective, Options, Services};
    let mut rng = Rng(777);
    for n in [3usize, 5, 9] {
        let m = random_model(&mut rng, n);
        let k = 500;
        let length: Vec<f64> = (0..k).map(|_| rng.unit() * 30_000.0).collect();
        let wind: Vec<f64> = (0..k).map(|_| rng.unit() * 15.0).collect();
        let dir: Vec<i64> = (0..k).map(|_| rng.below(m.n_directions) as i64).collect();
        let s = Services {
            length_m: &length,
            wind_mps: &wind,
            wind_dir: &dir,
        };
        for mode in [Mode::Fixed, Mode::Adaptive] {
            for objective in [Objective::Energy, Objective::Reserve] {
                for parallel_threshold in [0, usize::MAX] {
                    let opts = Options {
                        mode,
                        objective,
                        drone_energy: true,
                        parallel_threshold,
                    };
                    let c = Cancel::new();
                    let fx = select_assigned(&m, &s, &opts, Assignment::Fixed, &c).unwrap();
                    let plain = crate::select::select(&m, &s, &opts).unwrap();
                    assert_eq!(fx.selection.min_reserve_j.len(), plain.min_reserve_j.len());
                    assert!(fx.assignment.is_none());
                    let b = select_assigned(&m, &s, &opts, Assignment::Best, &c).unwrap();
                    let a = b.assignment.as_ref().unwrap();
                    for j in 0..k {
                        let (x, y) = (&fx.selection, &b.selection);
                        assert!(!x.selected[j] || y.selected[j], "superset at {j}");
                        if x.formation[j] < 0 {
                            assert!(a[j * n..(j + 1) * n].iter().all(|&p| p == -1));
                            continue;
                        }
                        assert!(y.min_reserve_j[j] >= x.min_reserve_j[j], "reserve at {j}");
                        if objective == Objective::Energy || mode == Mode::Fixed {
                            assert_eq!(x.formation[j], y.formation[j]);
                            assert_eq!(x.energy_j[j].to_bits(), y.energy_j[j].to_bits());
                        }
                        let mut row: Vec<i8> = a[j * n..(j + 1) * n].to_vec();
                        row.sort();
                        assert_eq!(row, (0..n as i8).collect::<Vec<_>>(), "a permutation");
                    }
                }
            }
        }
    }
}

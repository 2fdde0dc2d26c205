//! Selection with drones assigned to positions per service (`assignment="best"`, issue 14).
//!
//! A child module of [`crate::select`] (it shares the kernel's private checks). With
//! [`Assignment::Fixed`] it is exactly [`super::select_cancellable`] (the paper's identity, the
//! same code path). With [`Assignment::Best`]:
//!
//! * `Fixed` mode: the one formation is chosen as today (identity at the averaged wind), then per
//!   service the best assignment in it;
//! * `Adaptive` + `Energy`: the formation as today (swarm energy does not depend on the
//!   assignment), then the best assignment;
//! * `Adaptive` + `Reserve`: formation and assignment together, the formation with the largest
//!   best-assignment reserve (ties: lowest formation index).
//!
//! So every service `fixed` keeps is kept and its worst-drone reserve is never lower.

use rayon::prelude::*;

use super::{
    best_formation, check_lengths, fixed_choice_checked, read_service, valid, validate, Bad, Mode,
    Objective, Options, Selection, Services, REASON_BATTERY, REASON_OK, REASON_UNSAFE_WIND,
};
use crate::assign::classes::{AssignClasses, Solved};
use crate::assign::fast::{Fast, Swarm};
use crate::assign::{self, Assignment, PositionOrder};
use crate::energy::EnergyModel;
use crate::error::{Cancel, CoreError};
use crate::wind::UNSAFE_WIND_MPS;

/// A selection and, with [`Assignment::Best`], the position each drone flies per service.
#[derive(Debug, Clone, Default)]
pub struct AssignedSelection {
    pub selection: Selection,
    /// Row-major services x drones: the position drone `i` flies on the service; rows of -1 for
    /// services not evaluated (unsafe wind). `None` with [`Assignment::Fixed`] (the identity).
    pub assignment: Option<Vec<i8>>,
}

/// [`super::select`] with an assignment rule.
pub fn select_assigned(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    assignment: Assignment,
    cancel: &Cancel,
) -> Result<AssignedSelection, CoreError> {
    match assignment {
        Assignment::Fixed => Ok(AssignedSelection {
            selection: super::select_cancellable(model, s, opts, cancel)?,
            assignment: None,
        }),
        Assignment::Best if alike(model) => {
            // every drone the same (battery above the reserve, base power): every assignment
            // gives the same reserves, so the identity (the lexicographically smallest) is the
            // best one, and the selection is the fixed kernel's, bit for bit (tested against the
            // general path)
            let selection = super::select_cancellable(model, s, opts, cancel)?;
            let n = model.n_drones;
            let mut a = vec![0i8; selection.formation.len() * n];
            for (row, &f) in a.chunks_mut(n).zip(&selection.formation) {
                for (i, x) in row.iter_mut().enumerate() {
                    *x = if f < 0 { -1 } else { i as i8 };
                }
            }
            Ok(AssignedSelection {
                selection,
                assignment: Some(a),
            })
        }
        Assignment::Best => select_best(model, s, opts, cancel),
    }
}

/// Whether all drones are alike for the assignment: the same energy above the reserve and the
/// same base power (so the same reserve in every position).
fn alike(model: &EnergyModel) -> bool {
    let (a, b) = (&model.available_j, &model.base_w);
    a.iter().all(|&x| x == a[0]) && b.iter().all(|&x| x == b[0])
}

/// Output slices for one contiguous run of services.
struct Out<'a> {
    selected: &'a mut [bool],
    formation: &'a mut [i8],
    energy_j: &'a mut [f64],
    reason: &'a mut [u8],
    worst_fraction: &'a mut [f64],
    min_reserve_j: &'a mut [f64],
    assignment: &'a mut [i8],
    drone_energy_j: Option<&'a mut [f64]>,
}

impl Out<'_> {
    /// Service `j`'s outputs: formation `f`, swarm energy (J), and `(all drones fit, worst
    /// fraction, worst reserve (J))`.
    #[inline(always)]
    fn put(&mut self, j: usize, f: usize, energy_j: f64, (ok, worst, res): (bool, f64, f64)) {
        self.selected[j] = ok;
        self.formation[j] = f as i8;
        self.energy_j[j] = energy_j;
        self.reason[j] = if ok { REASON_OK } else { REASON_BATTERY };
        self.worst_fraction[j] = worst;
        self.min_reserve_j[j] = res;
    }
}

/// The formation under `Reserve` with the best assignment: first argmax of the best-assignment
/// reserve, skipping formations whose bound cannot beat the best so far. Returns it and its value.
#[inline]
fn best_formation_assigned(
    model: &EnergyModel,
    orders: &PositionOrder,
    d: usize,
    t: f64,
    s: f64,
) -> (usize, f64) {
    let drones = assign::SlackOrder::new(&model.available_j, &model.base_w, t);
    let drones = &drones;
    let mut best = 0;
    let mut best_v = assign::best_value(model, orders, (0, d, t, s), drones);
    for f in 1..model.n_formations {
        if assign::value_bound(model, orders, f, d, t, s) <= best_v {
            continue;
        }
        let v = assign::best_value(model, orders, (f, d, t, s), drones);
        if v > best_v {
            best = f;
            best_v = v;
        }
    }
    (best, best_v)
}

/// [`best_formation_assigned`] on the `K`-drone fast path (the same answer, bit for bit).
#[inline(always)]
fn best_formation_fast<const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    sw: &Swarm<K>,
    (d, t, s): (usize, f64, f64),
) -> (usize, f64) {
    let o = sw.slack_order(t);
    let nd = model.n_directions;
    let mut best = 0;
    let mut best_v = sw.value(model, orders, (t, s), &sw.reserves(d, t, s), o);
    for f in 1..model.n_formations {
        let m = sw.reserves(f * nd + d, t, s);
        if sw.value_bound(&m) <= best_v {
            continue;
        }
        let v = sw.value(model, orders, (t, s), &m, o);
        if v > best_v {
            best = f;
            best_v = v;
        }
    }
    (best, best_v)
}

/// [`run_chunk_k`] compiled for AVX2 too (chosen at run time, as the fixed kernel does). No FMA
/// is enabled, so every result is bit for bit the baseline one.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_chunk_avx2<const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    fast: Option<&Swarm<K>>,
    s: &Services,
    start: usize,
    choice: (Option<usize>, Objective),
    out: Out,
) -> Option<Bad> {
    run_chunk_k(model, orders, fast, s, start, choice, out)
}

/// [`best_formation_assigned`] from the class answers: `None` unless every formation's `t` is
/// in a proven range.
#[inline(always)]
fn best_formation_classes<'c, const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    sw: &Swarm<K>,
    ct: &'c AssignClasses<K>,
    (b, d, t): (usize, usize, f64),
) -> Option<(usize, &'c Solved<K>)> {
    let mut best = ct.answer(model, orders, sw, (b, d, 0, t))?;
    let (mut best_f, mut best_v) = (0, best.value(model, t));
    for f in 1..model.n_formations {
        let a = ct.answer(model, orders, sw, (b, d, f, t))?;
        let v = a.value(model, t);
        if v > best_v {
            (best, best_f, best_v) = (a, f, v);
        }
    }
    Some((best_f, best))
}

/// [`run_chunk_k`] on the model's fast path.
fn run_chunk(
    model: &EnergyModel,
    orders: &PositionOrder,
    fast: &Fast,
    s: &Services,
    start: usize,
    choice: (Option<usize>, Objective),
    out: Out,
) -> Option<Bad> {
    let (m, o) = (model, orders);
    macro_rules! by_size {
        ($run:ident) => {
            match fast {
                Fast::K2(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K3(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K4(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K5(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K6(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K7(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K8(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::General => $run::<0>(m, o, None, s, start, choice, out),
            }
        };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { by_size!(run_chunk_avx2) };
    }
    by_size!(run_chunk_k)
}

/// The per-service loop with the best assignment; the inputs are read once and checked, as in
/// the fixed kernel. `fast` is the `K`-drone path (`None`: the general one).
#[inline(always)]
fn run_chunk_k<const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    fast: Option<&Swarm<K>>,
    s: &Services,
    start: usize,
    (fixed, objective): (Option<usize>, Objective),
    mut out: Out,
) -> Option<Bad> {
    let n_drones = model.n_drones;
    let nd = model.n_directions as i64;
    let mut drone = out.drone_energy_j.take();
    let mut bad = None;
    let mut sigma = [0u8; crate::formation::MAX_DRONES];
    let sigma = &mut sigma[..n_drones];
    let mut cache = assign::LexCache::new();
    for j in 0..out.selected.len() {
        let k = start + j;
        let (l, w, dc) = read_service(s, k);
        let ok = valid(l, w, dc, nd);
        if !ok && bad.is_none() {
            bad = Some(Bad {
                index: k,
                length_m: l,
                wind_mps: w,
                wind_dir: dc,
            });
        }
        let (l, w, dc) = if ok { (l, w, dc) } else { (0.0, 0.0, 0) };
        let row = drone
            .as_deref_mut()
            .map(|d| &mut d[j * n_drones..(j + 1) * n_drones]);
        let arow = &mut out.assignment[j * n_drones..(j + 1) * n_drones];
        if w >= UNSAFE_WIND_MPS {
            out.selected[j] = false;
            out.formation[j] = -1;
            out.energy_j[j] = f64::NAN;
            out.reason[j] = REASON_UNSAFE_WIND;
            out.worst_fraction[j] = f64::NAN;
            out.min_reserve_j[j] = f64::NAN;
            arow.fill(-1);
            if let Some(r) = row {
                r.fill(f64::NAN);
            }
            continue;
        }
        let d = dc as usize;
        let t = l / model.speed_mps;
        let sf = model.wind_factor(w);
        // the per-class answer, when the service's t is in a proven range
        if let Some((sw, ct)) = fast.and_then(|sw| sw.classes().map(|ct| (sw, ct))) {
            let b = crate::wind::beaufort(w) as usize;
            let hit = match (fixed, objective) {
                (Some(f), _) => ct.answer(model, orders, sw, (b, d, f, t)).map(|a| (f, a)),
                (None, Objective::Energy) => {
                    // the fixed kernel's formation: its class table's, when proven for t
                    let tab = model.class_table();
                    let k = tab.map_or(0, |tab| tab.class_of(b, d));
                    let f =
                        crate::select::formation_for(model, tab, None, objective, (k, d), t, sf);
                    ct.answer(model, orders, sw, (b, d, f, t)).map(|a| (f, a))
                }
                (None, Objective::Reserve) => {
                    best_formation_classes(model, orders, sw, ct, (b, d, t))
                }
            };
            if let Some((f, a)) = hit {
                let (ok, worst, res) = a.check(model, t, row);
                for (x, &p) in arow.iter_mut().zip(a.sigma.iter()) {
                    *x = p as i8;
                }
                out.put(j, f, model.swarm_energy(f, d, t, sf), (ok, worst, res));
                continue;
            }
        }
        let (f, value) = match (fixed, objective) {
            (Some(f), _) => (f, None),
            (None, Objective::Energy) => (best_formation(model, Objective::Energy, d, t, sf), None),
            (None, Objective::Reserve) => {
                let (f, v) = match fast {
                    Some(sw) => best_formation_fast(model, orders, sw, (d, t, sf)),
                    None => best_formation_assigned(model, orders, d, t, sf),
                };
                (f, Some(v))
            }
        };
        let (ok, worst, res) = match fast {
            Some(sw) => {
                let m = sw.reserves(f * model.n_directions + d, t, sf);
                let v = value
                    .unwrap_or_else(|| sw.value(model, orders, (t, sf), &m, sw.slack_order(t)));
                sw.lex_smallest(&m, v, sigma, &mut cache);
                sw.check(&m, (t, sf), sigma, row)
            }
            None => {
                assign::best_assignment(
                    model,
                    orders,
                    (f, d, t, sf),
                    value,
                    sigma,
                    Some(&mut cache),
                );
                assign::check_assigned(model, (f, d, t, sf), sigma, row)
            }
        };
        for (a, &p) in arow.iter_mut().zip(sigma.iter()) {
            *a = p as i8;
        }
        out.put(j, f, model.swarm_energy(f, d, t, sf), (ok, worst, res));
    }
    bad
}

/// Services per block of the sequential run between two looks at the cancel token.
const SEQ_BLOCK: usize = 1 << 14;

fn select_best(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    cancel: &Cancel,
) -> Result<AssignedSelection, CoreError> {
    select_best_with(model, s, opts, cancel, true)
}

/// [`select_best`]; `fast: false` keeps to the general per-service path (the tests' oracle for
/// the fast paths).
fn select_best_with(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    cancel: &Cancel,
    fast: bool,
) -> Result<AssignedSelection, CoreError> {
    let n = s.length_m.len();
    let parallel = n > 0 && n >= opts.parallel_threshold;
    let chunk = (n / 64).clamp(256, 16_384);
    check_lengths(s)?;
    let report = |bad: Bad| -> CoreError {
        match validate(model, s, parallel) {
            Err(e) => e,
            Ok(()) => bad.error(model.n_directions),
        }
    };
    // Fixed mode: the formation as today (identity at the averaged wind), see the module docs
    let fixed = match opts.mode {
        Mode::Fixed => Some(fixed_choice_checked(model, s, opts.objective).map_err(report)?),
        Mode::Adaptive => None,
    };
    cancel.check()?;
    let fixed_arg = match opts.mode {
        Mode::Fixed => Some(
            fixed
                .and_then(|c| (c.formation >= 0).then_some(c.formation as usize))
                .unwrap_or(0),
        ),
        Mode::Adaptive => None,
    };
    let orders = PositionOrder::new(model);
    let fast = if fast {
        Fast::new(model, &orders)
    } else {
        Fast::General
    };
    let nd = model.n_drones;
    let mut sel = Selection {
        selected: vec![false; n],
        formation: vec![0; n],
        energy_j: vec![0.0; n],
        reason: vec![0; n],
        worst_fraction: vec![0.0; n],
        min_reserve_j: vec![0.0; n],
        drone_energy_j: opts.drone_energy.then(|| vec![0.0; n * nd]),
        fixed,
    };
    let mut assignment = vec![0i8; n * nd];
    let step = if parallel { chunk } else { SEQ_BLOCK };
    let drone_chunks: Vec<Option<&mut [f64]>> = match sel.drone_energy_j.as_mut() {
        Some(v) => v.chunks_mut(step * nd).map(Some).collect(),
        None => (0..n.div_ceil(step)).map(|_| None).collect(),
    };
    let choice = (fixed_arg, opts.objective);
    let run = |c: usize, (a, b, e, r, w, m, (asg, de))| -> Option<Bad> {
        if cancel.is_cancelled() {
            return None;
        }
        let out = Out {
            selected: a,
            formation: b,
            energy_j: e,
            reason: r,
            worst_fraction: w,
            min_reserve_j: m,
            assignment: asg,
            drone_energy_j: de,
        };
        run_chunk(model, &orders, &fast, s, c * step, choice, out)
    };
    let extra: Vec<(&mut [i8], Option<&mut [f64]>)> =
        assignment.chunks_mut(step * nd).zip(drone_chunks).collect();
    let bad = if parallel {
        (
            sel.selected.par_chunks_mut(step),
            sel.formation.par_chunks_mut(step),
            sel.energy_j.par_chunks_mut(step),
            sel.reason.par_chunks_mut(step),
            sel.worst_fraction.par_chunks_mut(step),
            sel.min_reserve_j.par_chunks_mut(step),
            extra.into_par_iter(),
        )
            .into_par_iter()
            .enumerate()
            .filter_map(|(c, outs)| run(c, outs))
            .min_by_key(|b| b.index)
    } else {
        sel.selected
            .chunks_mut(step)
            .zip(sel.formation.chunks_mut(step))
            .zip(sel.energy_j.chunks_mut(step))
            .zip(sel.reason.chunks_mut(step))
            .zip(sel.worst_fraction.chunks_mut(step))
            .zip(sel.min_reserve_j.chunks_mut(step))
            .zip(extra)
            .enumerate()
            .find_map(|(c, ((((((a, b), e), r), w), m), x))| run(c, (a, b, e, r, w, m, x)))
    };
    cancel.check()?;
    if let Some(b) = bad {
        return Err(report(b));
    }
    Ok(AssignedSelection {
        selection: sel,
        assignment: Some(assignment),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::Swarm;
    use crate::formation::FormationTable;
    use crate::wind::Scaling;

    /// Every mode, objective, thread setting and with or without the per-drone energies:
    /// `run(options, fast)` with `fast` true and false give the same outputs, bit for bit.
    pub(super) fn assert_paths_agree(
        run: impl Fn(&Options, bool) -> AssignedSelection,
        label: &str,
    ) {
        for mode in [Mode::Adaptive, Mode::Fixed] {
            for objective in [Objective::Energy, Objective::Reserve] {
                for (threshold, drone_energy) in [
                    (1, true),
                    (usize::MAX, true),
                    (1, false),
                    (usize::MAX, false),
                ] {
                    let o = Options {
                        mode,
                        objective,
                        drone_energy,
                        parallel_threshold: threshold,
                    };
                    let (fast, general) = (run(&o, true), run(&o, false));
                    let (a, b) = (&fast.selection, &general.selection);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(a.selected, b.selected, "{label}");
                    assert_eq!(a.formation, b.formation, "{label}");
                    assert_eq!(a.reason, b.reason, "{label}");
                    assert_eq!(bits(&a.energy_j), bits(&b.energy_j), "{label}");
                    assert_eq!(bits(&a.worst_fraction), bits(&b.worst_fraction), "{label}");
                    assert_eq!(bits(&a.min_reserve_j), bits(&b.min_reserve_j), "{label}");
                    let per_drone = |x: &Selection| x.drone_energy_j.as_deref().map(bits);
                    assert_eq!(per_drone(a), per_drone(b), "{label}");
                    assert_eq!(a.drone_energy_j.is_some(), drone_energy, "{label}");
                    assert_eq!(fast.assignment, general.assignment, "{label}");
                    assert_eq!(a.fixed, b.fixed, "{label}");
                }
            }
        }
    }

    /// Alike drones take the fixed kernel with identity rows: bit for bit the general path.
    #[test]
    fn alike_drones_equal_the_general_path() {
        let mut rng = crate::testutil::Rng(7);
        let n = 3000;
        let l: Vec<f64> = (0..n).map(|_| rng.below(9000) as f64).collect();
        let w: Vec<f64> = (0..n).map(|_| rng.below(150) as f64 / 10.0).collect();
        let d: Vec<i64> = (0..n).map(|_| rng.below(3) as i64).collect();
        let s = Services {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
        };
        for (level, reserve, payload) in [(1.0, 0.0, 0.0), (0.7, 0.1, 0.3), (0.45, 0.05, 0.5)] {
            let sw = Swarm::new(
                15.6,
                4480.0,
                15.2,
                1.28,
                177.64,
                &[payload; 5],
                &[level; 5],
                &[reserve; 5],
            )
            .unwrap();
            let m = EnergyModel::new(&FormationTable::paper(), &sw, Scaling::Paper).unwrap();
            assert!(alike(&m));
            let c = Cancel::new();
            assert_paths_agree(
                |o, fast| match fast {
                    true => select_assigned(&m, &s, o, Assignment::Best, &c).unwrap(),
                    false => select_best(&m, &s, o, &c).unwrap(),
                },
                "alike",
            );
            let o = Options {
                mode: Mode::Adaptive,
                objective: Objective::Energy,
                drone_energy: true,
                parallel_threshold: usize::MAX,
            };
            let r = select_assigned(&m, &s, &o, Assignment::Best, &c)
                .unwrap()
                .selection;
            assert!(r.selected.iter().any(|&x| x) && r.selected.iter().any(|&x| !x));
        }
        // one drone different: the general path
        let sw = Swarm::new(
            15.6,
            4480.0,
            15.2,
            1.28,
            177.64,
            &[0.0; 5],
            &[1.0, 1.0, 0.9, 1.0, 1.0],
            &[0.0; 5],
        )
        .unwrap();
        let m = EnergyModel::new(&FormationTable::paper(), &sw, Scaling::Paper).unwrap();
        assert!(!alike(&m));
    }
}

#[cfg(test)]
mod fast_tests {
    use super::*;
    use crate::assign::classes::tests::range_ends;
    use crate::assign::tests::random_model;
    use crate::testutil::Rng;

    /// A wind speed (m/s) in Beaufort class `b` (0..=6).
    fn wind_in(b: usize) -> f64 {
        let w = [0.2, 1.0, 2.5, 4.4, 6.7, 9.4, 12.3][b];
        assert_eq!(crate::wind::beaufort(w) as usize, b);
        w
    }

    /// The fast paths (the `K`-drone kernel and the per-class ranges) give every output of the
    /// general path bit for bit: random swarms of 2 to 8 drones, random services, and services
    /// placed on, just inside and just outside the ends of the proven ranges (where the class
    /// path must hand over to the per-service one).
    #[test]
    fn fast_paths_equal_the_general_path() {
        let mut rng = Rng(0x5EED_0014);
        let mut at_ends = 0;
        for n in 2..=8 {
            for _ in 0..5 {
                let m = random_model(&mut rng, n);
                let (mut l, mut w, mut d) = (vec![], vec![], vec![]);
                for _ in 0..400 {
                    l.push(rng.unit() * 12_000.0);
                    w.push(rng.unit() * 15.0);
                    d.push(rng.below(m.n_directions) as i64);
                }
                let ends = range_ends(&m, 5_000.0);
                for (q, &(b, dd, _, t)) in ends.iter().enumerate() {
                    if q % 3 != 0 {
                        continue; // a third of them keeps the test quick
                    }
                    for x in [t, t * (1.0 + 1e-15), t * (1.0 - 1e-15), t * (1.0 + 1e-9)] {
                        l.push(x * m.speed_mps);
                        w.push(wind_in(b));
                        d.push(dd as i64);
                        at_ends += 1;
                    }
                }
                let s = Services {
                    length_m: &l,
                    wind_mps: &w,
                    wind_dir: &d,
                };
                let c = Cancel::new();
                super::tests::assert_paths_agree(
                    |o, fast| select_best_with(&m, &s, o, &c, fast).unwrap(),
                    &format!("n={n}"),
                );
            }
        }
        assert!(at_ends > 1000, "only {at_ends} services at range ends");
        // the class path answered most services (the counter is shared with other tests, which
        // only add to it)
        let hits = crate::assign::classes::tests::HITS.load(std::sync::atomic::Ordering::Relaxed);
        assert!(
            hits > 50_000,
            "the class path answered only {hits} services"
        );
    }
}

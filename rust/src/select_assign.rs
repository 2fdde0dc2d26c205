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

use std::mem::MaybeUninit;

use rayon::prelude::*;

use super::{
    check_lengths, fixed_for_run, validate, Bad, FixedChoice, Options, Selection, Services,
};
use crate::assign::fast::Fast;
use crate::assign::{Assignment, PositionOrder};
use crate::energy::EnergyModel;
use crate::error::{Cancel, CoreError};

#[path = "select_assign_kernel.rs"]
mod kernel;
use kernel::{run_chunk, Out};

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
    select_vecs(model, s, opts, assignment, cancel, Paths::ALL)
}

/// Which paths a run may take: the alike-drones shortcut, and the fast paths (the `K`-drone
/// one and the per-class ranges). The tests switch them off to compare with the general one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Paths {
    alike: bool,
    fast: bool,
}

impl Paths {
    pub(crate) const ALL: Paths = Paths {
        alike: true,
        fast: true,
    };
}

/// [`select_assigned`] into fresh vectors, uninitialised until the kernel writes them (no
/// zero-fill: the kernel writes every entry, in parallel, so the pages are first touched by the
/// thread that owns the chunk). Madvising transparent huge pages was measured and dropped: with
/// `defrag=madvise` the faults compact memory and got slower and erratic on the 2-core VM.
fn select_vecs(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    assignment: Assignment,
    cancel: &Cancel,
    paths: Paths,
) -> Result<AssignedSelection, CoreError> {
    check_lengths(s)?;
    let n = s.length_m.len();
    let nd = model.n_drones;
    let best = assignment == Assignment::Best;
    let mut sel = Selection {
        selected: Vec::with_capacity(n),
        formation: Vec::with_capacity(n),
        energy_j: Vec::with_capacity(n),
        reason: Vec::with_capacity(n),
        worst_fraction: Vec::with_capacity(n),
        min_reserve_j: Vec::with_capacity(n),
        drone_energy_j: opts.drone_energy.then(|| Vec::with_capacity(n * nd)),
        fixed: None,
    };
    let mut asg: Vec<i8> = Vec::with_capacity(if best { n * nd } else { 0 });
    let out = super::Out {
        len: n,
        selected: Some(&mut sel.selected.spare_capacity_mut()[..n]),
        formation: Some(&mut sel.formation.spare_capacity_mut()[..n]),
        energy_j: Some(&mut sel.energy_j.spare_capacity_mut()[..n]),
        reason: Some(&mut sel.reason.spare_capacity_mut()[..n]),
        worst_fraction: Some(&mut sel.worst_fraction.spare_capacity_mut()[..n]),
        min_reserve_j: Some(&mut sel.min_reserve_j.spare_capacity_mut()[..n]),
        drone_energy_j: sel
            .drone_energy_j
            .as_mut()
            .map(|v| &mut v.spare_capacity_mut()[..n * nd]),
        identity: None,
    };
    let rows = best.then(|| &mut asg.spare_capacity_mut()[..n * nd]);
    sel.fixed = select_assigned_out(model, s, opts, (assignment, paths), out, rows, cancel)?;
    // SAFETY: the run returned Ok, so it wrote every entry of every slice it was given: the
    // whole n (or n x drones) of each buffer.
    unsafe {
        sel.selected.set_len(n);
        sel.formation.set_len(n);
        sel.energy_j.set_len(n);
        sel.reason.set_len(n);
        sel.worst_fraction.set_len(n);
        sel.min_reserve_j.set_len(n);
        if let Some(d) = sel.drone_energy_j.as_mut() {
            d.set_len(n * nd);
        }
        if best {
            asg.set_len(n * nd);
        }
    }
    Ok(AssignedSelection {
        selection: sel,
        assignment: best.then_some(asg),
    })
}

/// The selection with an assignment rule into the caller's slots (as [`super::select_out`]):
/// `rows` (services x drones), when given, takes the assignment (with [`Assignment::Best`]
/// only; without it the assignment is not written). On `Ok`, every entry of every slice given
/// was written. Returns Fixed's choice (None for Adaptive).
pub(crate) fn select_assigned_out<'a>(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    (assignment, paths): (Assignment, Paths),
    mut out: super::Out<'a>,
    rows: Option<&'a mut [MaybeUninit<i8>]>,
    cancel: &Cancel,
) -> Result<Option<FixedChoice>, CoreError> {
    check_lengths(s)?;
    let (n, nd) = (s.length_m.len(), model.n_drones);
    if let Some(r) = &rows {
        if assignment != Assignment::Best || r.len() != n * nd {
            return Err(CoreError::BadParameter {
                arg: "out",
                index: None,
                message: format!(
                    "assignment rows are written with assignment='best' only, {n} x {nd} \
                     entries; got {} entries with assignment='{}'",
                    r.len(),
                    assignment.name()
                ),
            });
        }
    }
    match assignment {
        Assignment::Fixed => super::select_out(model, s, opts, out, cancel),
        Assignment::Best if paths.alike && alike(model) => {
            // every drone the same (battery above the reserve, base power): every assignment
            // gives the same reserves, so the identity (the lexicographically smallest) is the
            // best one, and the selection is the fixed kernel's, bit for bit (tested against
            // the general path); the kernel writes the identity rows
            out.identity = rows;
            super::select_out(model, s, opts, out, cancel)
        }
        Assignment::Best => select_best_out(model, s, opts, out, rows, cancel, paths.fast),
    }
}

/// Whether all drones are alike for the assignment: the same energy above the reserve and the
/// same base power (so the same reserve in every position).
fn alike(model: &EnergyModel) -> bool {
    let (a, b) = (&model.available_j, &model.base_w);
    a.iter().all(|&x| x == a[0]) && b.iter().all(|&x| x == b[0])
}

/// Services per block of the sequential run between two looks at the cancel token.
const SEQ_BLOCK: usize = 1 << 14;

/// [`select_assigned`] with [`Assignment::Best`], no alike shortcut; `fast: false` keeps to
/// the general per-service path (the tests' oracle for the fast paths).
#[cfg(test)]
fn select_best_with(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    cancel: &Cancel,
    fast: bool,
) -> Result<AssignedSelection, CoreError> {
    let paths = Paths { alike: false, fast };
    select_vecs(model, s, opts, Assignment::Best, cancel, paths)
}

/// [`select_best_with`] on the fast paths.
#[cfg(test)]
fn select_best(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    cancel: &Cancel,
) -> Result<AssignedSelection, CoreError> {
    select_best_with(model, s, opts, cancel, true)
}

/// The best assignment's run over the slots of `out` and `rows` (each output None or of one
/// entry per service, `rows` and the drone energies services x drones; checked by the caller).
fn select_best_out(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    out: super::Out,
    rows: Option<&mut [MaybeUninit<i8>]>,
    cancel: &Cancel,
    fast: bool,
) -> Result<Option<FixedChoice>, CoreError> {
    let n = s.length_m.len();
    let parallel = n > 0 && n >= opts.parallel_threshold;
    let chunk = (n / 64).clamp(256, 16_384);
    let report = |bad: Bad| -> CoreError {
        match validate(model, s, parallel) {
            Err(e) => e,
            Ok(()) => bad.error(model.n_directions),
        }
    };
    // Fixed mode: the formation as today (identity at the averaged wind), see the module docs
    let (fixed, fixed_arg) = fixed_for_run(model, s, opts, parallel, report)?;
    cancel.check()?;
    let orders = PositionOrder::new(model);
    let fast = if fast {
        Fast::new(model, &orders)
    } else {
        Fast::General
    };
    let nd = model.n_drones;
    let step = if parallel { chunk } else { SEQ_BLOCK };
    let mut rows = rows.map(|r| r.chunks_mut(step * nd));
    let chunks: Vec<Out> = out
        .chunks(step, nd)
        .into_iter()
        .map(|base| Out {
            base,
            assignment: rows.as_mut().and_then(|r| r.next()),
        })
        .collect();
    let choice = (fixed_arg, opts.objective);
    let run = |(c, out): (usize, Out)| -> Option<Bad> {
        if cancel.is_cancelled() {
            return None;
        }
        run_chunk(model, &orders, &fast, s, c * step, choice, out)
    };
    let bad = if parallel {
        chunks
            .into_par_iter()
            .enumerate()
            .filter_map(run)
            .min_by_key(|b| b.index)
    } else {
        chunks.into_iter().enumerate().find_map(run)
    };
    cancel.check()?;
    if let Some(b) = bad {
        return Err(report(b));
    }
    Ok(fixed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::Swarm;
    use crate::formation::FormationTable;
    use crate::select::{Mode, Objective};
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

    /// A bad value anywhere (first, last, inside a block, in a later chunk) is an error naming
    /// its argument and the first bad index, and a cancelled token stops the call: on every path
    /// (alike drones, the `K`-drone one, the general one), sequential and parallel. The outputs
    /// are uninitialised until written, so no partial result may escape.
    #[test]
    fn bad_values_and_cancel_on_every_path() {
        let n = 40_000;
        let l: Vec<f64> = (0..n).map(|k| (k % 997) as f64 * 9.0).collect();
        let w: Vec<f64> = (0..n).map(|k| (k % 139) as f64 / 10.0).collect();
        let d: Vec<i64> = (0..n).map(|k| (k % 3) as i64).collect();
        let level = |x: f64| {
            Swarm::new(
                15.6, 4480.0, 15.2, 1.28, 177.64, &[0.0; 5], &[x; 5], &[0.0; 5],
            )
        };
        let hetero = Swarm::new(
            15.6,
            4480.0,
            15.2,
            1.28,
            177.64,
            &[0.0, 0.5, 0.2, 0.0, 0.5],
            &[0.5, 1.0, 0.8, 0.65, 0.9],
            &[0.0; 5],
        )
        .unwrap();
        let swarms = [level(1.0).unwrap(), hetero];
        for sw in &swarms {
            let m = EnergyModel::new(&FormationTable::paper(), sw, Scaling::Paper).unwrap();
            for (fast, threshold) in [(true, 1), (true, usize::MAX), (false, 1)] {
                let o = Options {
                    mode: Mode::Adaptive,
                    objective: Objective::Energy,
                    drone_energy: true,
                    parallel_threshold: threshold,
                };
                let run = |s: &Services, c: &Cancel| match fast {
                    true => select_assigned(&m, s, &o, Assignment::Best, c),
                    false => select_best_with(&m, s, &o, c, false),
                };
                for at in [0, 63, 64, 1000, 20_000, n - 1] {
                    for (arg, bad) in [("length_m", 0), ("wind_speed", 1), ("wind_dir", 2)] {
                        let (mut l2, mut w2, mut d2) = (l.clone(), w.clone(), d.clone());
                        // and a second bad value of the same array later: the first is reported
                        for (k, x) in [(n - 1, 1), (at, 0)] {
                            match bad {
                                0 => l2[k] = [f64::NAN, f64::INFINITY][x],
                                1 => w2[k] = [-1.0, f64::NAN][x],
                                _ => d2[k] = [7, -1][x],
                            }
                        }
                        let s = Services {
                            length_m: &l2,
                            wind_mps: &w2,
                            wind_dir: &d2,
                        };
                        let e = run(&s, &Cancel::new()).unwrap_err();
                        assert!(matches!(
                            e,
                            CoreError::BadValue { .. } | CoreError::BadCode { .. }
                        ));
                        let text = e.to_string();
                        assert!(
                            text.starts_with(&format!("{arg}[{at}]")),
                            "{text} (at {at})"
                        );
                    }
                }
                let s = Services {
                    length_m: &l,
                    wind_mps: &w,
                    wind_dir: &d,
                };
                let c = Cancel::new();
                c.cancel();
                assert!(matches!(run(&s, &c), Err(CoreError::Cancelled)));
                let ok = run(&s, &Cancel::new()).unwrap();
                assert_eq!(ok.assignment.as_ref().map(Vec::len), Some(n * 5));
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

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
    let mut best = 0;
    let mut best_v = assign::best_value(model, orders, 0, d, t, s);
    for f in 1..model.n_formations {
        if assign::value_bound(model, orders, f, d, t, s) <= best_v {
            continue;
        }
        let v = assign::best_value(model, orders, f, d, t, s);
        if v > best_v {
            best = f;
            best_v = v;
        }
    }
    (best, best_v)
}

/// The per-service loop with the best assignment; the inputs are read once and checked, as in
/// the fixed kernel.
fn run_chunk(
    model: &EnergyModel,
    orders: &PositionOrder,
    s: &Services,
    start: usize,
    (fixed, objective): (Option<usize>, Objective),
    out: Out,
) -> Option<Bad> {
    let n_drones = model.n_drones;
    let nd = model.n_directions as i64;
    let mut drone = out.drone_energy_j;
    let mut bad = None;
    let mut sigma = [0u8; crate::formation::MAX_DRONES];
    let sigma = &mut sigma[..n_drones];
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
        let (f, value) = match (fixed, objective) {
            (Some(f), _) => (f, None),
            (None, Objective::Energy) => (best_formation(model, Objective::Energy, d, t, sf), None),
            (None, Objective::Reserve) => {
                let (f, v) = best_formation_assigned(model, orders, d, t, sf);
                (f, Some(v))
            }
        };
        assign::best_assignment(model, orders, (f, d, t, sf), value, sigma);
        let (ok, worst, res) = assign::check_assigned(model, (f, d, t, sf), sigma, row);
        for (a, &p) in arow.iter_mut().zip(sigma.iter()) {
            *a = p as i8;
        }
        out.selected[j] = ok;
        out.formation[j] = f as i8;
        out.energy_j[j] = model.swarm_energy(f, d, t, sf);
        out.reason[j] = if ok { REASON_OK } else { REASON_BATTERY };
        out.worst_fraction[j] = worst;
        out.min_reserve_j[j] = res;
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
        run_chunk(model, &orders, s, c * step, choice, out)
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
            for mode in [Mode::Adaptive, Mode::Fixed] {
                for objective in [Objective::Energy, Objective::Reserve] {
                    for threshold in [1, usize::MAX] {
                        let o = Options {
                            mode,
                            objective,
                            drone_energy: true,
                            parallel_threshold: threshold,
                        };
                        let c = Cancel::new();
                        let fast = select_assigned(&m, &s, &o, Assignment::Best, &c).unwrap();
                        let general = select_best(&m, &s, &o, &c).unwrap();
                        let (a, b) = (&fast.selection, &general.selection);
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(a.selected, b.selected);
                        assert_eq!(a.formation, b.formation);
                        assert_eq!(a.reason, b.reason);
                        assert_eq!(bits(&a.energy_j), bits(&b.energy_j));
                        assert_eq!(bits(&a.worst_fraction), bits(&b.worst_fraction));
                        assert_eq!(bits(&a.min_reserve_j), bits(&b.min_reserve_j));
                        assert_eq!(
                            bits(a.drone_energy_j.as_ref().unwrap()),
                            bits(b.drone_energy_j.as_ref().unwrap())
                        );
                        assert_eq!(fast.assignment, general.assignment);
                        assert_eq!(a.fixed, b.fixed);
                        assert!(a.selected.iter().any(|&x| x) && a.selected.iter().any(|&x| !x));
                    }
                }
            }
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

//! Aggregate-only selection: for S wind scenarios over one set of services (one skyway), the
//! counts by reason and by formation, the selected services' energy total and Fixed's choice,
//! per scenario, in one call and without any per-service array.
//!
//! Every number equals aggregating the per-service result of [`crate::select`] for that
//! scenario's wind: the same kernel arithmetic (bit for bit), the same checks (each input value
//! read once and checked where it is used, see [`crate::shared`]).
//!
//! **Summation order of the energy total** (so that it does not depend on the thread count):
//! the services of a scenario are cut into chunks of [`AGGREGATE_CHUNK`]; each chunk's selected
//! energies are summed left to right from `0.0`, and the chunk sums are then added left to
//! right from `0.0`. numpy reproduces it exactly (a zero added for an unselected service changes
//! nothing: energies are >= 0): `np.where(sel, e, 0.0)` padded to whole chunks,
//! `np.cumsum(.., axis=1)[:, -1]`, then `np.cumsum` of the chunk sums. It differs from numpy's
//! pairwise `energy_j[selected].sum()` by rounding only (relative 1e-12 on real inputs).

use rayon::prelude::*;

use crate::classes::{ClassTable, N_CLASSES};
use crate::energy::EnergyModel;
use crate::error::{Cancel, CoreError};
use crate::select::{
    fixed_choice_parallel, formation_for, valid, validate, Bad, FixedChoice, Mode, Objective,
    Services,
};
use crate::shared::{read_into, read_once};
use crate::wind::UNSAFE_WIND_MPS;

#[path = "aggregate_kernel.rs"]
mod kernel;
use kernel::{KeySet, Lane, GROUP};

/// Services per chunk of the aggregate: the unit of parallel work and of the energy summation
/// order (see the module docs). Fixed, so the totals do not depend on the input size either.
pub const AGGREGATE_CHUNK: usize = 16_384;

/// S wind scenarios over one set of services: `wind_mps` and `wind_dir` are row-major
/// `[scenario][service]`, `n_scenarios x length_m.len()` entries each.
#[derive(Debug, Clone, Copy)]
pub struct Scenarios<'a> {
    pub length_m: &'a [f64],
    pub wind_mps: &'a [f64],
    pub wind_dir: &'a [i64],
    pub n_scenarios: usize,
}

impl<'a> Scenarios<'a> {
    /// Scenario `s`'s services.
    fn services(&self, s: usize) -> Services<'a> {
        let n = self.length_m.len();
        Services {
            length_m: self.length_m,
            wind_mps: &self.wind_mps[s * n..(s + 1) * n],
            wind_dir: &self.wind_dir[s * n..(s + 1) * n],
        }
    }
}

/// Per scenario (row-major `[scenario][..]`): what [`aggregate`] returns.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Aggregate {
    pub n_scenarios: usize,
    pub n_services: usize,
    pub n_formations: usize,
    /// `[S][3]`: services by reason (ok, battery, unsafe wind).
    pub reason_count: Vec<u64>,
    /// `[S][F]`: services with safe wind by the formation chosen for them.
    pub formation_count: Vec<u64>,
    /// `[S][F]`: selected services by formation.
    pub selected_formation_count: Vec<u64>,
    /// `[S]`: energy of the selected services (J), in the documented summation order.
    pub selected_energy_j: Vec<f64>,
    /// `[S]`: the largest worst-drone fraction `max_i E_i / available_i` over the selected
    /// services; NaN when none is selected. Empty unless [`AggregateOptions::extremes`].
    pub worst_fraction_max: Vec<f64>,
    /// `[S]`: the least worst-drone reserve `min_i (available_i - E_i)` (J) over the selected
    /// services; NaN when none is selected. Empty unless [`AggregateOptions::extremes`].
    pub min_reserve_min_j: Vec<f64>,
    /// `[S]`: Fixed's choice per scenario; None for Adaptive.
    pub fixed: Option<Vec<FixedChoice>>,
}

/// One chunk of one scenario.
#[derive(Debug, Clone)]
struct Partial {
    reason: [u64; 3],
    formation: Vec<u64>,
    selected_formation: Vec<u64>,
    energy_j: f64,
    /// Over the selected services: the largest worst fraction, the least reserve (J).
    worst_fraction: f64,
    min_reserve_j: f64,
    bad: Option<Bad>,
}

impl Partial {
    fn new(nf: usize) -> Partial {
        Partial {
            reason: [0; 3],
            formation: vec![0; nf],
            selected_formation: vec![0; nf],
            energy_j: 0.0,
            worst_fraction: f64::NEG_INFINITY,
            min_reserve_j: f64::INFINITY,
            bad: None,
        }
    }

    /// A selected service's worst fraction and reserve (J), into the extremes.
    #[inline(always)]
    fn extremes(&mut self, frac: f64, res: f64) {
        self.worst_fraction = self.worst_fraction.max(frac);
        self.min_reserve_j = self.min_reserve_j.min(res);
    }
}

/// `(flies, worst fraction, least reserve (J))` of a service of class `k` in formation `f`
/// with travel time `t` (s), as [`crate::select`] computes them: from the two worst drones when
/// the class's proofs cover `t`, else from every drone.
///
/// Within a class and formation both are monotone in `t` (rounding is monotone and the powers
/// are >= 0 where the class has its shortcuts), so over the selected services of a class the
/// largest fraction and the least reserve are those of its largest selected `t`.
#[inline(always)]
fn worst_tab(
    model: &EnergyModel,
    tab: &ClassTable,
    k: usize,
    f: usize,
    t: f64,
) -> (bool, f64, f64) {
    match tab.check(k, f, t) {
        Some(c) => c,
        None => {
            let y = tab.drone_power(k, f);
            model.check_powers(|i| y[i], t, None)
        }
    }
}

/// A service with safe wind of Beaufort class `b` and direction `d`, travel time `t` (s), with
/// the class table (paper scaling): `(flies, energy (J), formation, worst fraction, least
/// reserve (J))`. The formation, the
/// feasibility and the power of the service's class are proven once per class (see
/// `crate::classes`); outside a proof's range the per-drone check decides.
#[inline(always)]
fn full_tab(
    model: &EnergyModel,
    tab: &ClassTable,
    fixed: Option<usize>,
    objective: Objective,
    (b, d): (usize, usize),
    t: f64,
) -> (bool, f64, usize, f64, f64) {
    let k = tab.class_of(b, d);
    let sf = model.paper_factor[b];
    let f = formation_for(model, Some(tab), fixed, objective, (k, d), t, sf);
    let (fly, frac, res) = worst_tab(model, tab, k, f, t);
    (fly, t * tab.power(k, f), f, frac, res)
}

/// Options of one aggregate run.
#[derive(Debug, Clone, Copy)]
pub struct AggregateOptions {
    pub mode: Mode,
    pub objective: Objective,
    /// Run in parallel from this many values (scenarios x services) on.
    pub parallel_threshold: usize,
    /// Also the selected services' largest worst fraction and least reserve per scenario
    /// ([`Aggregate::worst_fraction_max`], [`Aggregate::min_reserve_min_j`]); they cost about
    /// 15 % of the fast path's time, so they are asked for.
    pub extremes: bool,
}

/// `e` with its index moved by `by` (wind arrays: from the scenario's row to the flat array).
fn shift(e: CoreError, by: usize) -> CoreError {
    match e {
        CoreError::BadValue {
            arg,
            index,
            value,
            rule,
        } if arg != "length_m" => CoreError::BadValue {
            arg,
            index: index + by,
            value,
            rule,
        },
        CoreError::BadCode {
            arg,
            index,
            code,
            n,
        } => CoreError::BadCode {
            arg,
            index: index + by,
            code,
            n,
        },
        other => other,
    }
}

/// The arrays' shapes: winds of `n_scenarios x n` entries.
fn check_shapes(sc: &Scenarios) -> Result<(), CoreError> {
    let want = sc.n_scenarios.checked_mul(sc.length_m.len());
    for (arg, len) in [
        ("wind_speed", sc.wind_mps.len()),
        ("wind_dir", sc.wind_dir.len()),
    ] {
        if want != Some(len) {
            return Err(CoreError::BadParameter {
                arg,
                index: None,
                message: format!(
                    "has {len} entries, expected {} scenarios x {} services",
                    sc.n_scenarios,
                    sc.length_m.len()
                ),
            });
        }
    }
    Ok(())
}

/// The travel time (s) of every service, each length read once and checked; at a bad length,
/// the first one as it was read (the caller then reports it as [`crate::select`] would).
fn travel_times(model: &EnergyModel, length_m: &[f64], parallel: bool) -> Result<Vec<f64>, Bad> {
    const B: usize = 1 << 14;
    let speed = model.speed_mps;
    let block = |(c, out): (usize, &mut [f64])| -> Option<Bad> {
        let mut first = None;
        for (q, t) in out.iter_mut().enumerate() {
            let l = read_once(length_m, c * B + q);
            if !(0.0..f64::INFINITY).contains(&l) && first.is_none() {
                first = Some(Bad {
                    index: c * B + q,
                    length_m: l,
                    wind_mps: 0.0,
                    wind_dir: 0,
                });
            }
            *t = l / speed;
        }
        first
    };
    let mut t = vec![0.0; length_m.len()];
    let bad = if parallel {
        t.par_chunks_mut(B)
            .enumerate()
            .filter_map(block)
            .min_by_key(|b| b.index)
    } else {
        t.chunks_mut(B).enumerate().find_map(block)
    };
    match bad {
        None => Ok(t),
        Some(b) => Err(b),
    }
}

/// As in the selection kernel: the first bad value of a block (winds `w`, codes `dc` of services
/// `k0..`) is recorded in `bad` unless one is already, and every bad value is replaced by a
/// harmless one (the result is then discarded).
pub(super) fn replace_bad(
    bad: &mut Option<Bad>,
    (w, dc): (&mut [f64], &mut [i64]),
    k0: usize,
    nd: i64,
    length_m: &[f64],
) {
    for (q, (w, dc)) in w.iter_mut().zip(dc.iter_mut()).enumerate() {
        if !valid(0.0, *w, *dc, nd) {
            if bad.is_none() {
                *bad = Some(Bad {
                    index: k0 + q,
                    length_m: read_once(length_m, k0 + q),
                    wind_mps: *w,
                    wind_dir: *dc,
                });
            }
            (*w, *dc) = (0.0, 0);
        }
    }
}

/// The aggregate of one chunk: services `start..start + len` of `sv`, whose travel times (s)
/// are `times` (computed once for every scenario). Blocks of 64 services: the winds are read
/// (each value once) and checked, and their classes computed, in vectorised loops; the counts
/// and the energy sum (left to right, the documented order) follow per service.
#[inline(always)]
fn chunk_generic(
    model: &EnergyModel,
    sv: &Services,
    times: &[f64],
    (start, len): (usize, usize),
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
) -> Partial {
    const B: usize = 64;
    // with the class table and the energy objective (or Fixed): one entry per class, and the
    // services it covers are counted per (class, flies) and summed into the formations at the end
    let packed = tab
        .filter(|_| fixed.is_some() || objective == Objective::Energy)
        .map(|tab| tab.packed(fixed));
    let mut hist = vec![[[0u64; 2]; 4]; packed.as_ref().map_or(0, |p| p.len())];
    // per class, the largest travel time (s) of a selected service
    let mut t_max = vec![f64::NEG_INFINITY; hist.len()];
    let nd = model.n_directions as i64;
    let mut p = Partial::new(model.n_formations);
    let (mut w, mut dc) = ([0.0f64; B], [0i64; B]);
    let (mut beau, mut class) = ([0usize; B], [0usize; B]);
    // each service's contribution to the energy sum (0.0 when not selected), summed in a
    // separate loop so that the one add chain is all that loop does
    let mut add = [0.0f64; B];
    let mut energy = 0.0f64;
    let mut k0 = start;
    while k0 < start + len {
        let m = B.min(start + len - k0);
        read_into(sv.wind_mps, k0, &mut w[..m]);
        read_into(sv.wind_dir, k0, &mut dc[..m]);
        let mut all_ok = true;
        for q in 0..m {
            all_ok &= (w[q] >= 0.0) & (w[q] < f64::INFINITY) & (dc[q] >= 0) & (dc[q] < nd);
        }
        if !all_ok {
            replace_bad(&mut p.bad, (&mut w[..m], &mut dc[..m]), k0, nd, sv.length_m);
        }
        if let Some(tab) = tab {
            for q in 0..B {
                beau[q] = crate::wind::beaufort(w[q]) as usize;
                class[q] = tab.class_of(beau[q], dc[q] as usize);
            }
        }
        for q in 0..m {
            let wq = w[q];
            add[q] = 0.0;
            if wq >= UNSAFE_WIND_MPS {
                p.reason[2] += 1;
                continue;
            }
            let (d, t) = (dc[q] as usize, times[k0 + q]);
            if let Some(pk) = packed.as_ref() {
                let c = &pk[class[q]];
                if (t >= c.lo) & (t <= c.hi) {
                    let fly = t <= c.t_fly;
                    hist[class[q]][q & 3][usize::from(fly)] += 1;
                    add[q] = if fly { t * c.power } else { 0.0 };
                    if fly {
                        t_max[class[q]] = t_max[class[q]].max(t);
                    }
                    continue;
                }
            }
            let (fly, e, f, frac, res) = match tab {
                Some(tab) => full_tab(model, tab, fixed, objective, (beau[q], d), t),
                None => {
                    let sf = model.wind_factor(wq);
                    let f = formation_for(model, None, fixed, objective, (0, d), t, sf);
                    let (fly, frac, res) = model.check(f, d, t, sf, None);
                    (fly, model.swarm_energy(f, d, t, sf), f, frac, res)
                }
            };
            p.formation[f] += 1;
            p.selected_formation[f] += u64::from(fly);
            p.reason[usize::from(!fly)] += 1;
            add[q] = if fly { e } else { 0.0 };
            if fly {
                p.extremes(frac, res);
            }
        }
        // + 0.0 for an unselected service leaves the sum as it is (it is >= +0.0)
        for &x in &add[..m] {
            energy += x;
        }
        k0 += m;
    }
    p.energy_j = energy;
    if let (Some(pk), Some(tab)) = (packed.as_ref(), tab) {
        for (k, (c, h)) in pk.iter().zip(&hist).enumerate() {
            let stay: u64 = h.iter().map(|x| x[0]).sum();
            let fly: u64 = h.iter().map(|x| x[1]).sum();
            p.formation[c.formation] += stay + fly;
            p.selected_formation[c.formation] += fly;
            p.reason[0] += fly;
            p.reason[1] += stay;
            if fly > 0 {
                let (_, frac, res) = worst_tab(model, tab, k, c.formation, t_max[k]);
                p.extremes(frac, res);
            }
        }
    }
    p
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn chunk_avx2(
    model: &EnergyModel,
    sv: &Services,
    times: &[f64],
    range: (usize, usize),
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
) -> Partial {
    chunk_generic(model, sv, times, range, fixed, objective, tab)
}

/// [`chunk_generic`], compiled for AVX2 too (no FMA: bit for bit the baseline results).
fn chunk(
    model: &EnergyModel,
    sv: &Services,
    times: &[f64],
    range: (usize, usize),
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
) -> Partial {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { chunk_avx2(model, sv, times, range, fixed, objective, tab) };
    }
    chunk_generic(model, sv, times, range, fixed, objective, tab)
}

/// The aggregates of every scenario (see the module docs); the result does not depend on the
/// number of threads.
pub fn aggregate(
    model: &EnergyModel,
    sc: &Scenarios,
    opts: &AggregateOptions,
) -> Result<Aggregate, CoreError> {
    aggregate_cancellable(model, sc, opts, &Cancel::new())
}

/// [`aggregate`], stopped by `cancel` (checked between chunks): `Err(Cancelled)`, no result.
/// A bad value is reported as [`crate::select`] would for the first scenario that has one, its
/// index into the flat (row-major) wind arrays (`scenario * n + service`; lengths: `service`).
pub fn aggregate_cancellable(
    model: &EnergyModel,
    sc: &Scenarios,
    opts: &AggregateOptions,
    cancel: &Cancel,
) -> Result<Aggregate, CoreError> {
    check_shapes(sc)?;
    let n = sc.length_m.len();
    let ns = sc.n_scenarios;
    let total = ns.saturating_mul(n);
    let parallel = total > 0 && total >= opts.parallel_threshold;
    let report = |s: usize, bad: Bad| -> CoreError {
        let sv = sc.services(s);
        match validate(model, &sv, parallel) {
            Err(e) => shift(e, s * n),
            Ok(()) => shift(bad.error(model.n_directions), s * n),
        }
    };
    let tab = model.class_table();
    // the travel times, shared by every scenario (no scenario: nothing is read)
    let times = if ns == 0 {
        Vec::new()
    } else {
        match travel_times(model, sc.length_m, parallel) {
            Ok(t) => t,
            Err(bad) => return Err(report(0, bad)),
        }
    };
    // Fixed on the fast path with a group of scenarios per thread or more: a work item a group
    let threads = if parallel {
        rayon::current_num_threads()
    } else {
        1
    };
    if let (Mode::Fixed, Some(tab)) = (opts.mode, tab) {
        if ns >= GROUP * threads && N_CLASSES * model.n_directions < 32 {
            return kernel::fixed_grouped(model, tab, sc, opts, cancel, parallel, &times, &report);
        }
    }
    let fixed: Option<Vec<FixedChoice>> = match opts.mode {
        Mode::Adaptive => None,
        Mode::Fixed => {
            // fewer scenarios than threads: each choice on two threads itself; otherwise the
            // scenarios in groups, their sums side by side (see `kernel`)
            let one_each = parallel && ns < rayon::current_num_threads();
            let group = |i: usize| -> Option<Result<Vec<FixedChoice>, (usize, Bad)>> {
                if cancel.is_cancelled() {
                    return None;
                }
                Some(if one_each {
                    fixed_choice_parallel(model, &sc.services(i), opts.objective)
                        .map(|c| vec![c])
                        .map_err(|b| (i, b))
                } else {
                    let s0 = i * GROUP;
                    kernel::fixed_choices(model, sc, opts.objective, (s0, GROUP.min(ns - s0)), None)
                        .map(|(c, _)| c)
                })
            };
            let items = if one_each { ns } else { ns.div_ceil(GROUP) };
            let all: Vec<_> = if parallel {
                (0..items).into_par_iter().map(group).collect()
            } else {
                (0..items).map(group).collect()
            };
            cancel.check()?;
            let mut out = Vec::with_capacity(ns);
            for r in all {
                match r.expect("not cancelled") {
                    Ok(c) => out.extend(c),
                    Err((s, bad)) => return Err(report(s, bad)),
                }
            }
            Some(out)
        }
    };
    // Fixed with no safe service: every service is unsafe and formation 0 is never read (a
    // racing write that makes one safe is evaluated in formation 0, not out of range)
    let choice = |s: usize| {
        fixed
            .as_ref()
            .map(|v| usize::try_from(v[s].formation).unwrap_or(0))
    };
    // the fast path (see `kernel`): with the class table and a formation per class (Fixed's,
    // or Adaptive + energy), one key set per formation choice
    // (fewer scenarios than a group: the words would cost more than they save)
    let fast = tab.filter(|_| fixed.is_some() || opts.objective == Objective::Energy);
    let fast = fast.filter(|_| ns >= GROUP);
    let keysets: Option<Vec<KeySet>> = fast.and_then(|tab| {
        let mut wanted: Vec<Option<usize>> = (0..ns).map(choice).collect();
        wanted.sort_unstable();
        wanted.dedup();
        wanted
            .into_iter()
            .map(|f| KeySet::new(tab, f, &times, parallel))
            .collect()
    });
    let per = n.div_ceil(AGGREGATE_CHUNK);
    let range = |c: usize| {
        (
            c * AGGREGATE_CHUNK,
            AGGREGATE_CHUNK.min(n - c * AGGREGATE_CHUNK),
        )
    };
    let parts: Vec<Option<Partial>> = match (fast, keysets.as_ref()) {
        (Some(tab), Some(ks)) => {
            let keys_of = |s: usize| {
                ks.iter()
                    .find(|k| k.fixed == choice(s))
                    .expect("a key set per choice")
            };
            let item = |i: usize| -> Option<Vec<Partial>> {
                if cancel.is_cancelled() {
                    return None;
                }
                let (g, c) = (i / per, i % per);
                let lanes: Vec<Lane> = (g * GROUP..(g * GROUP + GROUP).min(ns))
                    .map(|s| {
                        let sv = sc.services(s);
                        Lane {
                            wind_mps: sv.wind_mps,
                            wind_dir: sv.wind_dir,
                            keys: keys_of(s),
                            classes: None,
                        }
                    })
                    .collect();
                let work = kernel::Work::new(model, tab, opts, sc, &lanes, &times);
                Some(kernel::group_chunk(&work, range(c)))
            };
            let n_items = ns.div_ceil(GROUP) * per;
            let items: Vec<Option<Vec<Partial>>> = if parallel {
                (0..n_items).into_par_iter().map(item).collect()
            } else {
                (0..n_items).map(item).collect()
            };
            // back into (scenario, chunk) order
            let mut parts = vec![None; ns * per];
            for (i, it) in items.into_iter().enumerate() {
                let (g, c) = (i / per, i % per);
                for (j, p) in it.into_iter().flatten().enumerate() {
                    parts[(g * GROUP + j) * per + c] = Some(p);
                }
            }
            parts
        }
        _ => {
            let item = |i: usize| -> Option<Partial> {
                if cancel.is_cancelled() {
                    return None;
                }
                let (s, c) = (i / per, i % per);
                let (sv, o) = (sc.services(s), opts.objective);
                Some(chunk(model, &sv, &times, range(c), choice(s), o, tab))
            };
            if parallel {
                (0..ns * per).into_par_iter().map(item).collect()
            } else {
                (0..ns * per).map(item).collect()
            }
        }
    };
    cancel.check()?;
    finish(model, (ns, n, opts.extremes), fixed, parts, &report)
}

/// The aggregate from the partials in (scenario, chunk) order: the first bad value, and the
/// sums in the documented order.
fn finish(
    model: &EnergyModel,
    (ns, n, extremes): (usize, usize, bool),
    fixed: Option<Vec<FixedChoice>>,
    parts: Vec<Option<Partial>>,
    report: &dyn Fn(usize, Bad) -> CoreError,
) -> Result<Aggregate, CoreError> {
    let nf = model.n_formations;
    let per = n.div_ceil(AGGREGATE_CHUNK);
    let mut agg = Aggregate {
        n_scenarios: ns,
        n_services: n,
        n_formations: nf,
        reason_count: vec![0; ns * 3],
        formation_count: vec![0; ns * nf],
        selected_formation_count: vec![0; ns * nf],
        selected_energy_j: vec![0.0; ns],
        worst_fraction_max: vec![f64::NEG_INFINITY; ns],
        min_reserve_min_j: vec![f64::INFINITY; ns],
        fixed,
    };
    for (i, p) in parts.into_iter().enumerate() {
        let p = p.expect("not cancelled");
        let s = i / per;
        if let Some(bad) = p.bad {
            return Err(report(s, bad));
        }
        for r in 0..3 {
            agg.reason_count[s * 3 + r] += p.reason[r];
        }
        for f in 0..nf {
            agg.formation_count[s * nf + f] += p.formation[f];
            agg.selected_formation_count[s * nf + f] += p.selected_formation[f];
        }
        agg.selected_energy_j[s] += p.energy_j;
        agg.worst_fraction_max[s] = agg.worst_fraction_max[s].max(p.worst_fraction);
        agg.min_reserve_min_j[s] = agg.min_reserve_min_j[s].min(p.min_reserve_j);
    }
    for s in 0..ns {
        if agg.reason_count[s * 3] == 0 {
            (agg.worst_fraction_max[s], agg.min_reserve_min_j[s]) = (f64::NAN, f64::NAN);
        }
    }
    if !extremes {
        (agg.worst_fraction_max, agg.min_reserve_min_j) = (Vec::new(), Vec::new());
    }
    Ok(agg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::select::{select, Options};

    use crate::energy::paper_model as model;

    fn scenarios<'a>(l: &'a [f64], w: &'a [f64], d: &'a [i64], ns: usize) -> Scenarios<'a> {
        Scenarios {
            length_m: l,
            wind_mps: w,
            wind_dir: d,
            n_scenarios: ns,
        }
    }

    /// Deterministic pseudo-random services (an LCG; no dependency).
    fn winds(n: usize, ns: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<i64>) {
        let mut x = seed;
        let mut next = move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let l = (0..n).map(|_| 5.0 + 4000.0 * next()).collect();
        let w = (0..n * ns).map(|_| 15.0 * next()).collect();
        let d = (0..n * ns).map(|_| (3.0 * next()) as i64).collect();
        (l, w, d)
    }

    #[test]
    fn equals_aggregating_select() {
        let m = model();
        // 9 scenarios: groups of 4, 4 and 1 side by side (Fixed: a work item a group, from
        // 4 scenarios a thread on); a partial last block
        let (n, ns) = (40_003, 9);
        let (mut l, mut w, _) = winds(n, ns, 7);
        // a scenario whose 3 directions are all the same code (Fixed's modal direction differs)
        let d: Vec<i64> = (0..n * ns)
            .map(|k| ((k / n) % 3 + k % 3 * (k / n / 6)) as i64 % 3)
            .collect();
        // travel times outside the class proofs' ranges (the full computation decides there)
        for (k, x) in [0.0, -0.0, 5e-324, 1e-310, 1e300, f64::MAX]
            .into_iter()
            .enumerate()
        {
            l[100 * k + 1] = x;
        }
        // winds on the Beaufort bounds, just below them, and on the unsafe bound
        let edges = [0.5, 1.6, 3.4, 5.5, 8.0, 10.8, UNSAFE_WIND_MPS];
        for s in 0..ns {
            for (k, &x) in edges.iter().enumerate() {
                w[s * n + 7 * k] = x;
                w[s * n + 7 * k + 1] = f64::from_bits(x.to_bits() - 1);
            }
        }
        for mode in [Mode::Fixed, Mode::Adaptive] {
            for objective in [Objective::Energy, Objective::Reserve] {
                for threshold in [0, usize::MAX] {
                    let sc = Scenarios {
                        length_m: &l,
                        wind_mps: &w,
                        wind_dir: &d,
                        n_scenarios: ns,
                    };
                    let opts = AggregateOptions {
                        mode,
                        objective,
                        parallel_threshold: threshold,
                        extremes: true,
                    };
                    let a = aggregate(&m, &sc, &opts).unwrap();
                    // without the extremes: the same counts and totals, no extremes
                    let opts_b = AggregateOptions {
                        extremes: false,
                        ..opts
                    };
                    let b = aggregate(&m, &sc, &opts_b).unwrap();
                    assert!(b.worst_fraction_max.is_empty() && b.min_reserve_min_j.is_empty());
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&b.selected_energy_j), bits(&a.selected_energy_j));
                    assert_eq!(
                        (&b.reason_count, &b.formation_count, &b.fixed),
                        (&a.reason_count, &a.formation_count, &a.fixed)
                    );
                    for s in 0..ns {
                        let sv = sc.services(s);
                        let o = Options {
                            mode,
                            objective,
                            drone_energy: false,
                            parallel_threshold: threshold,
                        };
                        let r = select(&m, &sv, &o).unwrap();
                        let mut reason = [0u64; 3];
                        let mut form = vec![0u64; m.n_formations];
                        let mut sel_form = vec![0u64; m.n_formations];
                        let mut total = 0.0;
                        let (mut wf, mut mr) = (f64::NEG_INFINITY, f64::INFINITY);
                        for part in 0..n.div_ceil(AGGREGATE_CHUNK) {
                            let mut p = 0.0;
                            let hi = ((part + 1) * AGGREGATE_CHUNK).min(n);
                            for k in part * AGGREGATE_CHUNK..hi {
                                reason[r.reason[k] as usize] += 1;
                                if r.formation[k] >= 0 {
                                    form[r.formation[k] as usize] += 1;
                                }
                                if r.selected[k] {
                                    sel_form[r.formation[k] as usize] += 1;
                                    p += r.energy_j[k];
                                    wf = wf.max(r.worst_fraction[k]);
                                    mr = mr.min(r.min_reserve_j[k]);
                                }
                            }
                            total += p;
                        }
                        assert_eq!(&a.reason_count[s * 3..s * 3 + 3], &reason);
                        let nf = m.n_formations;
                        assert_eq!(&a.formation_count[s * nf..(s + 1) * nf], &form[..]);
                        assert_eq!(
                            &a.selected_formation_count[s * nf..(s + 1) * nf],
                            &sel_form[..]
                        );
                        assert_eq!(a.selected_energy_j[s].to_bits(), total.to_bits());
                        assert!(reason[0] > 0);
                        assert_eq!(a.worst_fraction_max[s].to_bits(), wf.to_bits());
                        assert_eq!(a.min_reserve_min_j[s].to_bits(), mr.to_bits());
                        assert_eq!(a.fixed.as_ref().map(|f| f[s]), r.fixed);
                    }
                }
            }
        }
    }

    #[test]
    fn bad_values_name_the_flat_index() {
        let m = model();
        // 4 scenarios: one group; 9 on 1 thread: Fixed takes a work item a group
        for (ns, threshold) in [(4, 0), (9, usize::MAX), (9, 0)] {
            let n = 1000;
            let (l, mut w, mut d) = winds(n, ns, 3);
            w[2 * n + 17] = f64::NAN;
            d[3 * n + 5] = 9;
            let sc = scenarios(&l, &w, &d, ns);
            for mode in [Mode::Fixed, Mode::Adaptive] {
                let opts = AggregateOptions {
                    mode,
                    objective: Objective::Energy,
                    parallel_threshold: threshold,
                    extremes: true,
                };
                let e = aggregate(&m, &sc, &opts).unwrap_err();
                assert_eq!((e.arg(), e.index()), ("wind_speed", Some(2 * n + 17)));
            }
            let sc = Scenarios {
                wind_mps: &w[..3 * n],
                ..sc
            };
            let opts = AggregateOptions {
                mode: Mode::Adaptive,
                objective: Objective::Energy,
                parallel_threshold: 0,
                extremes: true,
            };
            assert_eq!(aggregate(&m, &sc, &opts).unwrap_err().arg(), "wind_speed");
        }
    }

    #[test]
    fn empty_and_cancelled() {
        let m = model();
        // 9 scenarios: Fixed takes a work item a group (with 1 or 2 threads)
        for (ns, threshold) in [(2, 0), (9, 0), (9, usize::MAX)] {
            let (w, d) = (vec![0.0; 0], vec![0; 0]);
            let sc = Scenarios {
                length_m: &[],
                wind_mps: &w,
                wind_dir: &d,
                n_scenarios: ns,
            };
            let opts = AggregateOptions {
                mode: Mode::Fixed,
                objective: Objective::Energy,
                parallel_threshold: threshold,
                extremes: true,
            };
            let a = aggregate(&m, &sc, &opts).unwrap();
            assert_eq!(a.reason_count, vec![0; 3 * ns]);
            assert_eq!(a.selected_energy_j, vec![0.0; ns]);
            assert_eq!(a.fixed.unwrap()[ns - 1].formation, -1);
            let (l, w, d) = winds(100, ns, 1);
            let sc = scenarios(&l, &w, &d, ns);
            for mode in [Mode::Fixed, Mode::Adaptive] {
                let c = Cancel::new();
                c.cancel();
                let opts = AggregateOptions { mode, ..opts };
                let e = aggregate_cancellable(&m, &sc, &opts, &c).unwrap_err();
                assert_eq!(e, CoreError::Cancelled);
            }
        }
    }

    /// Timing probe (not a test): `SDAAS_TIME_PAR=0 cargo test --release --lib time_aggregate
    /// -- --ignored --nocapture` (164,754 services x 100 scenarios; PAR: parallel threshold;
    /// `SDAAS_TIME_EXTREMES=0`: without the extremes, as `aggregate` runs by default).
    #[test]
    #[ignore]
    fn time_aggregate() {
        let m = model();
        let par: usize = std::env::var("SDAAS_TIME_PAR")
            .ok()
            .and_then(|x| x.parse().ok())
            .unwrap_or(usize::MAX);
        let (n, ns) = (164_754, 100);
        let (l, w, d) = winds(n, ns, 11);
        let sc = Scenarios {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
            n_scenarios: ns,
        };
        let modes = match std::env::var("SDAAS_TIME_MODE").as_deref() {
            Ok("fixed") => vec![Mode::Fixed],
            Ok("adaptive") => vec![Mode::Adaptive],
            _ => vec![Mode::Adaptive, Mode::Fixed],
        };
        for mode in modes {
            let opts = AggregateOptions {
                mode,
                objective: Objective::Energy,
                parallel_threshold: par,
                extremes: std::env::var("SDAAS_TIME_EXTREMES").as_deref() != Ok("0"),
            };
            let mut best = f64::INFINITY;
            for _ in 0..7 {
                let t0 = std::time::Instant::now();
                let a = aggregate(&m, &sc, &opts).unwrap();
                best = best.min(t0.elapsed().as_secs_f64());
                assert_eq!(a.n_scenarios, ns);
            }
            let per = best / (n * ns) as f64 * 1e9;
            println!(
                "{mode:?}: best {:.1} ms, {per:.2} ns/scenario-service",
                best * 1e3
            );
        }
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let t0 = std::time::Instant::now();
            for g in 0..ns / GROUP {
                let c = kernel::fixed_choices(&m, &sc, Objective::Energy, (g * GROUP, GROUP), None);
                assert!(c.is_ok());
            }
            best = best.min(t0.elapsed().as_secs_f64());
        }
        println!("fixed choices alone: best {:.1} ms", best * 1e3);
        let tab = m.class_table().unwrap();
        let times: Vec<f64> = l.iter().map(|x| x / m.speed_mps).collect();
        let mut best = f64::INFINITY;
        for _ in 0..7 {
            let t0 = std::time::Instant::now();
            let k = KeySet::new(tab, Some(0), &times, false);
            best = best.min(t0.elapsed().as_secs_f64());
            assert!(k.is_some());
        }
        println!("one key set: best {:.2} ms", best * 1e3);
    }
}

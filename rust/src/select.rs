//! The paper's selection algorithms over arrays of directed services.
//!
//! * **Fixed** (Algorithm 1): one formation for all services, chosen at the averaged wind (mean
//!   speed, modal direction) of the services with safe wind; every service is then evaluated at
//!   its own wind in that formation.
//! * **Adaptive** (Algorithm 2): per service, the best formation for its own wind; the service is
//!   kept when every drone is feasible in that formation.
//!
//! Objectives: `Energy` (least swarm energy, the paper's) or `Reserve` (largest worst-drone
//! reserve `min_i (available_i - E_i)`). Ties go to the lowest formation index.

use std::mem::MaybeUninit;

use rayon::prelude::*;

use crate::energy::EnergyModel;
use crate::error::{Cancel, CoreError};
use crate::shared::{read_into, read_once};
use crate::wind::UNSAFE_WIND_MPS;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Fixed,
    Adaptive,
}

impl Mode {
    /// `"fixed"` or `"adaptive"` (the argument `mode`).
    pub fn parse(s: &str) -> Result<Mode, CoreError> {
        match s {
            "fixed" => Ok(Mode::Fixed),
            "adaptive" => Ok(Mode::Adaptive),
            other => Err(CoreError::BadOption {
                arg: "mode",
                expected: "'fixed' or 'adaptive'",
                got: other.to_string(),
            }),
        }
    }

    /// The option's name, as [`Mode::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Fixed => "fixed",
            Mode::Adaptive => "adaptive",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    Energy,
    Reserve,
}

impl Objective {
    /// `"energy"` or `"reserve"` (the argument `objective`).
    pub fn parse(s: &str) -> Result<Objective, CoreError> {
        Objective::parse_as("objective", s)
    }

    /// [`Objective::parse`] for an argument of another name (`formation_objective`).
    pub fn parse_as(arg: &'static str, s: &str) -> Result<Objective, CoreError> {
        match s {
            "energy" => Ok(Objective::Energy),
            "reserve" => Ok(Objective::Reserve),
            other => Err(CoreError::BadOption {
                arg: "objective",
                expected: "'energy' or 'reserve'",
                got: other.to_string(),
            }
            .for_arg(arg)),
        }
    }

    /// The option's name, as [`Objective::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Energy => "energy",
            Objective::Reserve => "reserve",
        }
    }
}

/// Why a service was or was not selected.
pub const REASON_OK: u8 = 0;
pub const REASON_BATTERY: u8 = 1;
pub const REASON_UNSAFE_WIND: u8 = 2;

/// Default number of services from which the loops run in parallel.
pub const DEFAULT_PARALLEL_THRESHOLD: usize = 65_536;

/// The per-service input arrays.
#[derive(Debug, Clone, Copy)]
pub struct Services<'a> {
    pub length_m: &'a [f64],
    pub wind_mps: &'a [f64],
    pub wind_dir: &'a [i64],
}

/// What Fixed chose, from the averaged wind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedChoice {
    /// Formation index, or -1 when no service has safe wind.
    pub formation: i64,
    /// Mean wind speed over the services with safe wind (m/s); NaN when there are none.
    pub wind_mps: f64,
    /// Modal direction code over those services (ties: lowest code); -1 when none.
    pub wind_dir: i64,
    /// Mean length (m) of those services; the "average service" for the reserve objective.
    pub length_m: f64,
}

/// Struct of arrays, one entry per service.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    pub selected: Vec<bool>,
    /// Formation index; -1 for unsafe wind.
    pub formation: Vec<i8>,
    /// Swarm energy (J); NaN for unsafe wind.
    pub energy_j: Vec<f64>,
    pub reason: Vec<u8>,
    /// `max_i E_i / available_i`; the service is feasible iff this is <= 1. NaN for unsafe wind.
    pub worst_fraction: Vec<f64>,
    /// `min_i (available_i - E_i)` (J). NaN for unsafe wind.
    pub min_reserve_j: Vec<f64>,
    /// Row-major services x drones (J), when asked for.
    pub drone_energy_j: Option<Vec<f64>>,
    pub fixed: Option<FixedChoice>,
}

/// Options of one selection run.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    pub mode: Mode,
    pub objective: Objective,
    pub drone_energy: bool,
    /// Run in parallel from this many services on.
    pub parallel_threshold: usize,
}

/// The three arrays have one length.
pub(crate) fn check_lengths(s: &Services) -> Result<(), CoreError> {
    let n = s.length_m.len();
    if s.wind_mps.len() != n {
        return Err(CoreError::LengthMismatch {
            arg: "wind_speed",
            len: s.wind_mps.len(),
            expected: n,
            other: "length_m",
        });
    }
    if s.wind_dir.len() != n {
        return Err(CoreError::LengthMismatch {
            arg: "wind_dir",
            len: s.wind_dir.len(),
            expected: n,
            other: "length_m",
        });
    }
    Ok(())
}

/// The first bad value in the arrays, in the order length, wind speed, direction (the error a
/// separate check before the run would give). Only called once the kernel met a bad value.
pub(crate) fn validate(model: &EnergyModel, s: &Services, parallel: bool) -> Result<(), CoreError> {
    check_lengths(s)?;
    // finite and >= 0, written with `&` so that it vectorises (NaN fails both comparisons)
    let bad_f64 = |x: &f64| !((*x >= 0.0) & (*x < f64::INFINITY));
    let nd = model.n_directions as i64;
    let bad_dir = |c: &i64| (*c < 0) | (*c >= nd);
    let l = first_bad(s.length_m, bad_f64, parallel);
    let w = first_bad(s.wind_mps, bad_f64, parallel);
    let d = first_bad(s.wind_dir, bad_dir, parallel);
    if let Some(i) = l {
        return Err(CoreError::BadValue {
            arg: "length_m",
            index: i,
            value: s.length_m[i],
            rule: "lengths must be finite and >= 0 (m)",
        });
    }
    if let Some(i) = w {
        return Err(CoreError::BadValue {
            arg: "wind_speed",
            index: i,
            value: s.wind_mps[i],
            rule: "wind speeds must be finite and >= 0 (m/s)",
        });
    }
    if let Some(i) = d {
        return Err(CoreError::BadCode {
            arg: "wind_dir",
            index: i,
            code: s.wind_dir[i],
            n: model.n_directions,
        });
    }
    Ok(())
}

/// Whether any element of `xs` is bad: a branch-free fold the compiler vectorises.
#[inline(always)]
fn any_bad_generic<T>(xs: &[T], bad: &impl Fn(&T) -> bool) -> bool {
    xs.iter().fold(false, |acc, x| acc | bad(x))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn any_bad_avx2<T>(xs: &[T], bad: &impl Fn(&T) -> bool) -> bool {
    any_bad_generic(xs, bad)
}

/// [`any_bad_generic`], compiled for AVX2 too and chosen at run time: the baseline x86-64 (SSE2)
/// code of this scan was measured 3.5x slower than the AVX2 one.
#[inline]
fn any_bad<T>(xs: &[T], bad: &impl Fn(&T) -> bool) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { any_bad_avx2(xs, bad) };
    }
    any_bad_generic(xs, bad)
}

/// Index of the first element for which `bad` holds. Each block is first tested branch-free and
/// only a block with a bad element is searched; blocks run in parallel when `parallel`.
/// (rayon's per-item `position_first` was measured 30x slower.)
fn first_bad<T: Sync>(xs: &[T], bad: impl Fn(&T) -> bool + Sync, parallel: bool) -> Option<usize> {
    const BLOCK: usize = 4096;
    let in_block = |(b, block): (usize, &[T])| {
        if any_bad(block, &bad) {
            block.iter().position(&bad).map(|i| b * BLOCK + i)
        } else {
            None
        }
    };
    if parallel {
        xs.par_chunks(BLOCK).enumerate().filter_map(in_block).min()
    } else {
        xs.chunks(BLOCK).enumerate().find_map(in_block)
    }
}

/// The best formation for one wind condition under `objective`: first argmin of swarm energy, or
/// first argmax of the worst drone's reserve.
#[inline]
pub fn best_formation(
    model: &EnergyModel,
    objective: Objective,
    d: usize,
    t: f64,
    s: f64,
) -> usize {
    // Branch-free running argmin/argmax: which formation wins depends on the service's wind, so
    // a branch here would be mispredicted on real data.
    let mut best = 0;
    match objective {
        Objective::Energy => {
            let mut best_e = model.swarm_energy(0, d, t, s);
            for f in 1..model.n_formations {
                let e = model.swarm_energy(f, d, t, s);
                let better = e < best_e;
                best = if better { f } else { best };
                best_e = if better { e } else { best_e };
            }
        }
        Objective::Reserve => {
            let mut best_r = model.min_reserve(0, d, t, s);
            for f in 1..model.n_formations {
                let r = model.min_reserve(f, d, t, s);
                let better = r > best_r;
                best = if better { f } else { best };
                best_r = if better { r } else { best_r };
            }
        }
    }
    best
}

/// The formation a service flies: Fixed's `fixed`, else the best one for its wind, looked up
/// in the class table when its proof covers the travel time `t` (Adaptive + `energy`), else
/// computed ([`best_formation`]). `k` is the service's class (read only with a table).
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the service's values, as the kernels hold them
pub(crate) fn formation_for(
    model: &EnergyModel,
    tab: Option<&crate::classes::ClassTable>,
    fixed: Option<usize>,
    objective: Objective,
    (k, d): (usize, usize),
    t: f64,
    s: f64,
) -> usize {
    match (fixed, tab, objective) {
        (Some(f), _, _) => f,
        (None, Some(tab), Objective::Energy) => match tab.best(k, t) {
            Some(f) => f,
            None => best_formation(model, objective, d, t, s),
        },
        (None, _, _) => best_formation(model, objective, d, t, s),
    }
}

/// Algorithm 1's first loop and `SelectFormation(AvgWindS, MaxWindDir)`, in service order.
/// Sequential on purpose: the floating-point sums then do not depend on the thread count.
///
/// # Panics
/// On invalid services (the checked [`select`] reports them as errors instead).
pub fn fixed_choice(model: &EnergyModel, s: &Services, objective: Objective) -> FixedChoice {
    match fixed_choice_checked(model, s, objective) {
        Ok(c) => c,
        Err(bad) => panic!("invalid service {}", bad.index),
    }
}

/// [`fixed_choice`], each value read once and checked where it is used: the first service with
/// a bad value is returned as it was read.
pub(crate) fn fixed_choice_checked(
    model: &EnergyModel,
    s: &Services,
    objective: Objective,
) -> Result<FixedChoice, Bad> {
    let mut total_w = 0.0;
    let mut total_l = 0.0;
    let mut count = 0usize;
    let mut per_dir = vec![0usize; model.n_directions];
    let nd = model.n_directions as i64;
    for k in 0..s.length_m.len() {
        let (l, w, d) = read_service(s, k);
        if !valid(l, w, d, nd) {
            return Err(Bad {
                index: k,
                length_m: l,
                wind_mps: w,
                wind_dir: d,
            });
        }
        if w < UNSAFE_WIND_MPS {
            total_w += w;
            total_l += l;
            count += 1;
            per_dir[d as usize] += 1;
        }
    }
    Ok(fixed_from_sums(
        model, objective, total_w, total_l, count, &per_dir,
    ))
}

/// Fixed's choice from the sums over the services with safe wind: `SelectFormation(AvgWindS,
/// MaxWindDir)` at the mean length.
pub(crate) fn fixed_from_sums(
    model: &EnergyModel,
    objective: Objective,
    total_w: f64,
    total_l: f64,
    count: usize,
    per_dir: &[usize],
) -> FixedChoice {
    if count == 0 {
        return FixedChoice {
            formation: -1,
            wind_mps: f64::NAN,
            wind_dir: -1,
            length_m: f64::NAN,
        };
    }
    let avg_w = total_w / count as f64;
    let avg_l = total_l / count as f64;
    let mut modal = 0;
    for d in 1..model.n_directions {
        if per_dir[d] > per_dir[modal] {
            modal = d;
        }
    }
    let t = avg_l / model.speed_mps;
    let f = best_formation(model, objective, modal, t, model.wind_factor(avg_w));
    FixedChoice {
        formation: f as i64,
        wind_mps: avg_w,
        wind_dir: modal as i64,
        length_m: avg_l,
    }
}

/// The sums of [`fixed_choice_parallel`]: `(sum of w, sum of l, count)` over the services with
/// safe wind, in service order, and whether every length and wind speed read was valid. Blocks
/// of 64 services are read (each value once) and masked in vectorised loops; only the two sums
/// run one add after the other.
#[inline(always)]
fn safe_sums_generic(s: &Services) -> (f64, f64, usize, bool) {
    const B: usize = 64;
    let n = s.length_m.len();
    let (mut total_w, mut total_l) = (0.0f64, 0.0f64);
    // per lane: NaN or infinity makes `x * 0` NaN, a negative value makes the minimum < 0
    let (mut nan, mut least, mut safe_n) = ([0.0f64; B], [0.0f64; B], [0usize; B]);
    let (mut l, mut w) = ([0.0f64; B], [0.0f64; B]);
    let mut k0 = 0;
    while k0 < n {
        let m = B.min(n - k0);
        read_into(s.length_m, k0, &mut l[..m]);
        read_into(s.wind_mps, k0, &mut w[..m]);
        for q in m..B {
            (l[q], w[q]) = (0.0, UNSAFE_WIND_MPS);
        }
        for q in 0..B {
            nan[q] += l[q] * 0.0 + w[q] * 0.0;
            least[q] = least[q].min(l[q]).min(w[q]);
            let safe = w[q] < UNSAFE_WIND_MPS;
            safe_n[q] += usize::from(safe);
            // an unsafe service adds +0.0, which changes no sum of values >= 0
            (w[q], l[q]) = if safe { (w[q], l[q]) } else { (0.0, 0.0) };
        }
        for q in 0..m {
            total_w += w[q];
            total_l += l[q];
        }
        k0 += m;
    }
    let ok = nan.iter().all(|&x| x == 0.0) && least.iter().all(|&x| x >= 0.0);
    (total_w, total_l, safe_n.iter().sum(), ok)
}

fn safe_sums(s: &Services) -> (f64, f64, usize, bool) {
    safe_sums_generic(s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn safe_sums_avx2(s: &Services) -> (f64, f64, usize, bool) {
    safe_sums_generic(s)
}

/// [`fixed_choice_checked`] in one sequential pass of blocks, the same bits: the reads, checks,
/// masks and per-direction counts of 64 services run in vectorised loops, and only the two sums
/// add one value after the other (service order). A bad value (or more than 8 directions)
/// leaves the decision, and the report, to [`fixed_choice_checked`].
pub(crate) fn fixed_choice_blocks(
    model: &EnergyModel,
    s: &Services,
    objective: Objective,
) -> Result<FixedChoice, Bad> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { fixed_choice_blocks_avx2(model, s, objective) };
    }
    fixed_choice_blocks_generic(model, s, objective)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fixed_choice_blocks_avx2(
    model: &EnergyModel,
    s: &Services,
    objective: Objective,
) -> Result<FixedChoice, Bad> {
    fixed_choice_blocks_generic(model, s, objective)
}

#[inline(always)]
fn fixed_choice_blocks_generic(
    model: &EnergyModel,
    s: &Services,
    objective: Objective,
) -> Result<FixedChoice, Bad> {
    const B: usize = 64;
    let nd = model.n_directions;
    if nd > 8 {
        return fixed_choice_checked(model, s, objective);
    }
    let n = s.length_m.len();
    let (mut total_w, mut total_l) = (0.0f64, 0.0f64);
    let mut ok = true;
    let mut per_dir = [[0u32; B]; 8];
    let mut per_dir_total = [0usize; 8];
    let (mut l, mut w, mut d) = ([0.0f64; B], [0.0f64; B], [0i64; B]);
    let mut k0 = 0;
    let mut blocks = 0u32;
    while k0 < n {
        let m = B.min(n - k0);
        for q in 0..m {
            (l[q], w[q], d[q]) = read_service(s, k0 + q);
        }
        for q in m..B {
            (l[q], w[q], d[q]) = (0.0, UNSAFE_WIND_MPS, 0);
        }
        let mut block_ok = true;
        for q in 0..B {
            block_ok &= valid(l[q], w[q], d[q], nd as i64);
        }
        ok &= block_ok;
        if !ok {
            break;
        }
        for (dd, counts) in per_dir.iter_mut().enumerate().take(nd) {
            for q in 0..B {
                counts[q] += u32::from((w[q] < UNSAFE_WIND_MPS) & (d[q] == dd as i64));
            }
        }
        for q in 0..B {
            // an unsafe service adds +0.0, which changes no sum of values >= 0
            let safe = w[q] < UNSAFE_WIND_MPS;
            (w[q], l[q]) = if safe { (w[q], l[q]) } else { (0.0, 0.0) };
        }
        for q in 0..m {
            total_w += w[q];
            total_l += l[q];
        }
        k0 += m;
        blocks += 1;
        // the u32 lanes are emptied into the totals before they could overflow
        if blocks == 1 << 24 || k0 >= n {
            for (dd, counts) in per_dir.iter_mut().enumerate().take(nd) {
                per_dir_total[dd] += counts.iter().map(|&c| c as usize).sum::<usize>();
                *counts = [0; B];
            }
            blocks = 0;
        }
    }
    if !ok {
        return fixed_choice_checked(model, s, objective);
    }
    let count = per_dir_total.iter().sum();
    Ok(fixed_from_sums(
        model,
        objective,
        total_w,
        total_l,
        count,
        &per_dir_total[..nd],
    ))
}

/// [`fixed_choice_checked`] on two threads, the same bits: one thread adds the safe services'
/// wind speeds and lengths in service order (the sums stay sequential, so they do not depend on
/// the thread count; an unsafe service adds +0.0, which changes no sum of values >= 0), while
/// the other threads count the safe services per direction. Each thread checks what it reads;
/// on a bad value, or counts that disagree (another thread wrote into the arrays meanwhile), the
/// one-pass [`fixed_choice_checked`] decides (and reports the bad value as it reads it).
pub(crate) fn fixed_choice_parallel(
    model: &EnergyModel,
    s: &Services,
    objective: Objective,
) -> Result<FixedChoice, Bad> {
    const BLOCK: usize = 1 << 16;
    let nd = model.n_directions;
    let n = s.length_m.len();
    let sums = || {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { safe_sums_avx2(s) };
        }
        safe_sums(s)
    };
    let counts = || {
        let block = |b: usize| {
            let range = b * BLOCK..((b + 1) * BLOCK).min(n);
            if nd <= 8 {
                return safe_dir_counts(s, range, nd);
            }
            let mut per_dir = vec![0usize; nd];
            let mut ok = true;
            for k in range {
                let (w, d) = (read_once(s.wind_mps, k), read_once(s.wind_dir, k));
                let valid_d = (d >= 0) & (d < nd as i64);
                ok &= valid_d;
                // a bad code is not counted (the result is then discarded)
                per_dir[if valid_d { d as usize } else { 0 }] +=
                    usize::from((w < UNSAFE_WIND_MPS) & valid_d);
            }
            (per_dir, ok)
        };
        (0..n.div_ceil(BLOCK)).into_par_iter().map(block).reduce(
            || (vec![0usize; nd], true),
            |(mut a, oka), (b, okb)| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                (a, oka & okb)
            },
        )
    };
    let ((total_w, total_l, count, ok_sums), (per_dir, ok_counts)) = rayon::join(sums, counts);
    if !ok_sums || !ok_counts || per_dir.iter().sum::<usize>() != count {
        return fixed_choice_checked(model, s, objective);
    }
    Ok(fixed_from_sums(
        model, objective, total_w, total_l, count, &per_dir,
    ))
}

/// The safe services of `range` per direction (`nd <= 8`), and whether every code read was in
/// `0..nd` (a bad code is not counted: the result is then discarded). Blocks of 64 services,
/// each value read once, counted in vectorised lanes.
fn safe_dir_counts(s: &Services, range: std::ops::Range<usize>, nd: usize) -> (Vec<usize>, bool) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { safe_dir_counts_avx2(s, range, nd) };
    }
    safe_dir_counts_generic(s, range, nd)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn safe_dir_counts_avx2(
    s: &Services,
    range: std::ops::Range<usize>,
    nd: usize,
) -> (Vec<usize>, bool) {
    safe_dir_counts_generic(s, range, nd)
}

#[inline(always)]
fn safe_dir_counts_generic(
    s: &Services,
    range: std::ops::Range<usize>,
    nd: usize,
) -> (Vec<usize>, bool) {
    const B: usize = 64;
    debug_assert!(nd <= 8);
    // a lane counts at most one service a block; the lanes are summed every 2^24 blocks
    let mut lanes = [[0u32; B]; 8];
    let mut total = vec![0usize; nd];
    let (mut w, mut d) = ([0.0f64; B], [0i64; B]);
    let mut ok = true;
    let (mut k0, mut blocks) = (range.start, 0u32);
    while k0 < range.end {
        let m = B.min(range.end - k0);
        read_into(s.wind_mps, k0, &mut w[..m]);
        read_into(s.wind_dir, k0, &mut d[..m]);
        for q in m..B {
            (w[q], d[q]) = (UNSAFE_WIND_MPS, 0);
        }
        for &d in &d {
            ok &= (d >= 0) & (d < nd as i64);
        }
        for (dd, counts) in lanes.iter_mut().enumerate().take(nd) {
            for q in 0..B {
                counts[q] += u32::from((w[q] < UNSAFE_WIND_MPS) & (d[q] == dd as i64));
            }
        }
        k0 += m;
        blocks += 1;
        if blocks == 1 << 24 || k0 >= range.end {
            for (t, counts) in total.iter_mut().zip(lanes.iter_mut()) {
                *t += counts.iter().map(|&c| c as usize).sum::<usize>();
                *counts = [0; B];
            }
            blocks = 0;
        }
    }
    (total, ok)
}

/// A service with a bad value, as the kernel read it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bad {
    pub(crate) index: usize,
    pub(crate) length_m: f64,
    pub(crate) wind_mps: f64,
    pub(crate) wind_dir: i64,
}

impl Bad {
    /// The error about what was read (length first, then wind speed, then direction, as
    /// [`validate`] orders them).
    pub(crate) fn error(self, n_directions: usize) -> CoreError {
        let ok_f64 = |x: f64| (0.0..f64::INFINITY).contains(&x);
        if !ok_f64(self.length_m) {
            CoreError::BadValue {
                arg: "length_m",
                index: self.index,
                value: self.length_m,
                rule: "lengths must be finite and >= 0 (m)",
            }
        } else if !ok_f64(self.wind_mps) {
            CoreError::BadValue {
                arg: "wind_speed",
                index: self.index,
                value: self.wind_mps,
                rule: "wind speeds must be finite and >= 0 (m/s)",
            }
        } else {
            CoreError::BadCode {
                arg: "wind_dir",
                index: self.index,
                code: self.wind_dir,
                n: n_directions,
            }
        }
    }
}

/// Service `k`'s length, wind speed and direction, each read once.
#[inline(always)]
pub(crate) fn read_service(s: &Services, k: usize) -> (f64, f64, i64) {
    (
        read_once(s.length_m, k),
        read_once(s.wind_mps, k),
        read_once(s.wind_dir, k),
    )
}

/// The rules of [`validate`] for one service: finite lengths and speeds >= 0, direction codes
/// in `0..nd` (written with `&` to stay branch-free; NaN fails both comparisons).
#[inline(always)]
#[allow(clippy::manual_range_contains)] // the branch-free form, on purpose
pub(crate) fn valid(l: f64, w: f64, d: i64, nd: i64) -> bool {
    (l >= 0.0) & (l < f64::INFINITY) & (w >= 0.0) & (w < f64::INFINITY) & (d >= 0) & (d < nd)
}

/// Output slices for one contiguous run of `len` services. An output not asked for is None: it
/// is not written, and not computed when no other output needs it. The slices may be
/// uninitialised: the kernel only writes them (never reads), every entry of each present slice.
pub(crate) struct Out<'a> {
    pub(crate) len: usize,
    pub(crate) selected: Option<&'a mut [MaybeUninit<bool>]>,
    pub(crate) formation: Option<&'a mut [MaybeUninit<i8>]>,
    pub(crate) energy_j: Option<&'a mut [MaybeUninit<f64>]>,
    pub(crate) reason: Option<&'a mut [MaybeUninit<u8>]>,
    pub(crate) worst_fraction: Option<&'a mut [MaybeUninit<f64>]>,
    pub(crate) min_reserve_j: Option<&'a mut [MaybeUninit<f64>]>,
    pub(crate) drone_energy_j: Option<&'a mut [MaybeUninit<f64>]>,
    /// Services x drones: the identity assignment's rows (-1 rows for unsafe services), for
    /// `assignment="best"` with alike drones (where the identity is the best assignment).
    pub(crate) identity: Option<&'a mut [MaybeUninit<i8>]>,
}

/// Runs Fixed or Adaptive selection. The result does not depend on the number of threads.
pub fn select(model: &EnergyModel, s: &Services, opts: &Options) -> Result<Selection, CoreError> {
    select_cancellable(model, s, opts, &Cancel::new())
}

/// Services per block of the sequential run between two looks at the cancel token.
const SEQ_BLOCK: usize = 1 << 16;

/// [`select`], stopped by `cancel` (checked between chunks): `Err(Cancelled)`, no result.
///
/// The inputs are checked in the same pass that reads them (see [`crate::shared`]): each value
/// is read once and checked where it is used. When a chunk meets a bad value, the arrays are
/// scanned by [`validate`] for the first bad index, as a separate check would report it; if
/// that scan finds nothing (the value was changed back meanwhile), the value the kernel read is
/// reported.
pub fn select_cancellable(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    cancel: &Cancel,
) -> Result<Selection, CoreError> {
    // the vectors are allocated uninitialised and written by the kernel (assigned::select_vecs)
    assigned::select_assigned(model, s, opts, crate::assign::Assignment::Fixed, cancel)
        .map(|a| a.selection)
}

/// Splits an optional output into `count` chunks of `step` entries (None: `count` Nones).
fn split<T>(o: Option<&mut [T]>, step: usize, count: usize) -> Vec<Option<&mut [T]>> {
    match o {
        Some(v) => v.chunks_mut(step.max(1)).map(Some).collect(),
        None => (0..count).map(|_| None).collect(),
    }
}

impl<'a> Out<'a> {
    /// The outputs in runs of `step` services (the last one shorter), for a swarm of `nd`
    /// drones (the per-drone outputs: `step * nd` entries a run).
    pub(crate) fn chunks(self, step: usize, nd: usize) -> Vec<Out<'a>> {
        let (n, step) = (self.len, step.max(1));
        let count = n.div_ceil(step);
        let mut sel = split(self.selected, step, count).into_iter();
        let mut frm = split(self.formation, step, count).into_iter();
        let mut en = split(self.energy_j, step, count).into_iter();
        let mut rsn = split(self.reason, step, count).into_iter();
        let mut wf = split(self.worst_fraction, step, count).into_iter();
        let mut mr = split(self.min_reserve_j, step, count).into_iter();
        let mut de = split(self.drone_energy_j, step * nd, count).into_iter();
        let mut id = split(self.identity, step * nd, count).into_iter();
        (0..count)
            .map(|c| Out {
                len: step.min(n - c * step),
                selected: sel.next().flatten(),
                formation: frm.next().flatten(),
                energy_j: en.next().flatten(),
                reason: rsn.next().flatten(),
                worst_fraction: wf.next().flatten(),
                min_reserve_j: mr.next().flatten(),
                drone_energy_j: de.next().flatten(),
                identity: id.next().flatten(),
            })
            .collect()
    }
}

/// Fixed's choice for a run (None for Adaptive), and the formation the kernels fly under Fixed
/// (None for Adaptive). A bad service is reported through `report`.
pub(crate) fn fixed_for_run(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    parallel: bool,
    report: impl Fn(Bad) -> CoreError,
) -> Result<(Option<FixedChoice>, Option<usize>), CoreError> {
    let fixed = match opts.mode {
        Mode::Fixed => Some(
            if parallel {
                fixed_choice_parallel(model, s, opts.objective)
            } else {
                fixed_choice_blocks(model, s, opts.objective)
            }
            .map_err(report)?,
        ),
        Mode::Adaptive => None,
    };
    let fixed_f = fixed.and_then(|c| (c.formation >= 0).then_some(c.formation as usize));
    // With Fixed and no safe service, every service is unsafe and the kernels never read the
    // formation (a racing write that makes one safe is evaluated in formation 0, not out of
    // range).
    let fixed_arg = match opts.mode {
        Mode::Fixed => Some(fixed_f.unwrap_or(0)),
        Mode::Adaptive => None,
    };
    Ok((fixed, fixed_arg))
}

/// The selection into the slices of `out` (each of `out.len` entries, or services x drones for
/// the drone energies, checked by the caller; `out.len` is the number of services). On `Ok`,
/// every entry of every slice given was written; on `Err` their contents are unspecified.
/// Returns Fixed's choice (None for Adaptive).
pub(crate) fn select_out(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    out: Out,
    cancel: &Cancel,
) -> Result<Option<FixedChoice>, CoreError> {
    check_lengths(s)?;
    let n = s.length_m.len();
    debug_assert_eq!(out.len, n);
    let parallel = n > 0 && n >= opts.parallel_threshold;
    // Any chunking gives the same result (services are independent); this one keeps chunks
    // large enough to amortise scheduling and small enough to balance two to many cores.
    let chunk = (n / 64).clamp(256, 16_384);
    let report = |bad: Bad| -> CoreError {
        match validate(model, s, parallel) {
            Err(e) => e,
            Ok(()) => bad.error(model.n_directions),
        }
    };
    let (fixed, fixed_arg) = fixed_for_run(model, s, opts, parallel, report)?;
    cancel.check()?;
    let tab = model.class_table();
    let step = if parallel { chunk } else { SEQ_BLOCK };
    let chunks = out.chunks(step, model.n_drones);
    let run = |(c, o): (usize, Out)| -> Option<Bad> {
        if cancel.is_cancelled() {
            return None;
        }
        run_chunk(model, s, c * step, fixed_arg, opts.objective, tab, o)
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

/// Output buffers for [`select_into`], each None (not asked for: not written, and not computed
/// unless another output needs it) or one entry per service (`drone_energy_j` and `assignment`:
/// services x drones, row-major). Every entry of each buffer given is overwritten.
/// `assignment` (the position each drone flies) is for [`select_into_assigned`] with
/// [`Assignment::Best`](crate::assign::Assignment::Best) only.
#[derive(Debug, Default)]
pub struct OutBuffers<'a> {
    pub selected: Option<&'a mut [bool]>,
    pub formation: Option<&'a mut [i8]>,
    pub energy_j: Option<&'a mut [f64]>,
    pub reason: Option<&'a mut [u8]>,
    pub worst_fraction: Option<&'a mut [f64]>,
    pub min_reserve_j: Option<&'a mut [f64]>,
    pub drone_energy_j: Option<&'a mut [f64]>,
    pub assignment: Option<&'a mut [i8]>,
}

/// `xs` as slots the kernel writes. Crate-private: sound because the kernel only ever writes
/// initialised values into them.
fn as_slots<T: Copy>(xs: &mut [T]) -> &mut [MaybeUninit<T>] {
    // SAFETY: MaybeUninit<T> has T's layout; the kernel writes only initialised values, so `xs`
    // stays initialised.
    unsafe { &mut *(xs as *mut [T] as *mut [MaybeUninit<T>]) }
}

/// The length rule of one output buffer: `arg` must have `expected` entries.
fn check_out<T>(o: &Option<&mut [T]>, arg: &'static str, expected: usize) -> Result<(), CoreError> {
    match o {
        Some(v) if v.len() != expected => Err(CoreError::BadParameter {
            arg: "out",
            index: None,
            message: format!("{arg} has {} entries, expected {expected}", v.len()),
        }),
        _ => Ok(()),
    }
}

/// [`select_cancellable`] into caller-owned buffers: only the outputs given are written (see
/// [`OutBuffers`]); `opts.drone_energy` is ignored (the drone energies are written when
/// `out.drone_energy_j` is given). Returns Fixed's choice (None for Adaptive). The values
/// written are bit for bit those of [`select`]. On `Err` the buffers' contents are unspecified.
pub fn select_into(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    out: OutBuffers,
    cancel: &Cancel,
) -> Result<Option<FixedChoice>, CoreError> {
    select_into_assigned(
        model,
        s,
        opts,
        crate::assign::Assignment::Fixed,
        out,
        cancel,
    )
}

/// [`select_into`] with an assignment rule: the values written are bit for bit those of
/// [`assigned::select_assigned`]; `out.assignment`, when given, takes the assignment (with
/// [`Assignment::Best`](crate::assign::Assignment::Best) only).
pub fn select_into_assigned(
    model: &EnergyModel,
    s: &Services,
    opts: &Options,
    assignment: crate::assign::Assignment,
    out: OutBuffers,
    cancel: &Cancel,
) -> Result<Option<FixedChoice>, CoreError> {
    check_lengths(s)?;
    let n = s.length_m.len();
    let nd = n.saturating_mul(model.n_drones);
    check_out(&out.selected, "selected", n)?;
    check_out(&out.formation, "formation", n)?;
    check_out(&out.energy_j, "energy_j", n)?;
    check_out(&out.reason, "reason", n)?;
    check_out(&out.worst_fraction, "worst_fraction", n)?;
    check_out(&out.min_reserve_j, "min_reserve_j", n)?;
    check_out(&out.drone_energy_j, "drone_energy_j", nd)?;
    check_out(&out.assignment, "assignment", nd)?;
    let o = Out {
        len: n,
        selected: out.selected.map(as_slots),
        formation: out.formation.map(as_slots),
        energy_j: out.energy_j.map(as_slots),
        reason: out.reason.map(as_slots),
        worst_fraction: out.worst_fraction.map(as_slots),
        min_reserve_j: out.min_reserve_j.map(as_slots),
        drone_energy_j: out.drone_energy_j.map(as_slots),
        identity: None,
    };
    let paths = (assignment, assigned::Paths::ALL);
    let rows = out.assignment.map(as_slots);
    assigned::select_assigned_out(model, s, opts, paths, o, rows, cancel)
}

/// The per-service loop, in its own file.
#[path = "select_kernel.rs"]
mod kernel;
use kernel::run_chunk;
#[cfg(test)]
use kernel::{run_chunk_read, READ_ONCE, READ_PLAIN, READ_UNCHECKED};

/// Selection with drones assigned to positions (`assignment="best"`), in its own file.
#[path = "select_assign.rs"]
pub mod assigned;

#[cfg(test)]
#[path = "select_tests.rs"]
mod tests;

//! The best assignment per wind class, proven on ranges of the travel time: the selection's
//! `assignment="best"` at the fixed kernel's speed (issue 14, "Speed"), under the paper's
//! scaling, where the wind factor `s` takes only the 7 values of the Beaufort classes 0..=6.
//!
//! **Why the answer is constant on a range of `t`.** In one class `(b, d)` and formation `f`,
//! every reserve the kernel compares is `R[i][p](t) = fl(available_i - fl(t * y_ip))`, with the
//! power `y_ip = fl(P_fr,i + fl(s_b * P_a[f, d, p]))` (W) fixed by the class: `n^2` lines in `t`
//! (`A_i - t y_ip`, exact coefficients). The assignment code ([`super::Service`] and the
//! `K`-drone path) only *compares* these values with one another (the candidate's minimum, its
//! proof, the staircase counts `k_i`, the Hall checks), and its answer (the assignment, and which
//! drone has the worst reserve) is a function of those comparisons' outcomes. Between two
//! crossings of the lines their exact order is constant; where the computed values compare as the
//! exact ones do, the answer is therefore the same for every such `t`.
//!
//! **When the computed values compare as the exact ones.** Each computed `R` is within
//! `2^-52 (A + t |y|)(1 + 2^-53)` of its line (two roundings), so two values compare as their lines
//! do when the lines are more than `2^-51 (A_max + t Y_max)` apart. For each pair of distinct lines
//! the set of `t >= 0` where they are within `beta + gamma t` (`beta = 2^-48 A_max`,
//! `gamma = 2^-48 Y_max`, 8 times the rounding bound) is an interval around their crossing (or a
//! ray, or empty; parallel lines that close give a ray from 0), found in closed form and widened
//! by a relative `2^-40`. Identical lines give identical values (the same operations on the same
//! numbers), so they tie exactly as the lines do. The complement of those intervals is a set of
//! *safe ranges*; on each, every comparison is exact and the answer is constant.
//!
//! **Use.** The table holds each class and formation's safe ranges, built on first use (one
//! interval per pair of the `n^2` lines). A service looks its `t` up (a logarithmic grid, then a
//! step or two); in a safe range it takes the range's answer, computed on the range's first
//! service by the `K`-drone path and kept (once per range, `OnceLock`); outside (near a crossing, `t` above [`T_MAX_S`]) it runs the `K`-drone path
//! itself. The kernel then computes the service's energies with the chosen assignment, with the
//! operations of [`super::check_assigned`], so every output is bit for bit the general path's
//! (tested, with services placed on and next to the crossings).
//!
//! **The hot path.** Once a service has met its range's answer, the answer's address is kept in a
//! flat table per class, formation and coarse cell of `t` (relative width `2^-4`), when the whole
//! cell lies inside the range: later services of the cell take it with one load (acquire; the
//! address is published with release after the answer is built), without the grid or ranges.

// fixed-length indexed loops over drones and positions: the unrolled hot path
#![allow(clippy::needless_range_loop)]

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use super::fast::Swarm;
use super::PositionOrder;
use crate::classes::N_CLASSES;
use crate::energy::EnergyModel;

/// Travel times above this (s) take the per-service path: no overflow in the bounds.
const T_MAX_S: f64 = 1e9;

/// The rounding margin, relative to `A_max + t Y_max`: 8 times the bound of two computed values.
const MARGIN: f64 = 1.0 / (1u64 << 48) as f64;

/// How far each unsafe interval is widened (relative), for the rounding of its end points.
const WIDEN: f64 = 1.0 / (1u64 << 40) as f64;

/// One range's answer: the assignment, each drone's power in its position (W), and the values of
/// a drone with the worst reserve and of the worst fraction's.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Solved<const K: usize> {
    pub(crate) sigma: [u8; K],
    /// The drone of the largest fraction `E_i / available_i` on the whole range, when proven
    /// (else [`NO_DRONE`]).
    fraction: u8,
    power: [f64; K],
    /// The worst reserve's drone: its energy above the reserve (J) and power (W); the worst
    /// fraction's drone (when proven): its power (W) and `1 / available` (1/J). Copies, so that
    /// the hot path reads them without indexing by the drone.
    worst_avail: f64,
    worst_power: f64,
    fraction_power: f64,
    fraction_inv: f64,
}

/// No proven drone.
const NO_DRONE: u8 = u8::MAX;

/// How far (relative) the largest `y_i / available_i` must lead every other drone that is not
/// identical to it, for its drone to give the largest fraction at every `t` (two roundings are
/// `2^-52`).
const FRACTION_MARGIN: f64 = 1.0 / (1u64 << 40) as f64;

/// One class and formation: the safe ranges of `t` (s) and their answers.
struct Ranges<const K: usize> {
    /// Safe range `j` is `lo[j] < t < hi[j]`; ascending and disjoint.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Per range: its answer, computed on first use.
    answer: Vec<OnceLock<Solved<K>>>,
    /// The powers `y_ip` (W), `[i][p]`.
    y: Vec<f64>,
    /// A logarithmic grid over `t`: cell `g` holds the times whose bit patterns share their top
    /// `12 + GRID_BITS` bits with [`cell_start`]`(g)` (a relative width of `2^-GRID_BITS`), and
    /// `grid[g]` is the first range that does not end at or below that start: where the scan
    /// for a `t` of the cell begins (a step or two, instead of a binary search whose branches
    /// the data would mispredict).
    grid: Vec<u32>,
}

/// Mantissa bits of a grid cell.
const GRID_BITS: u32 = 6;
/// The grid spans `2^-10 s <= t < 2^20 s`; times below start at range 0, above bisect.
const GRID_LOW_BITS: u64 = 0x3F50_0000_0000_0000; // 2^-10
const GRID_CELLS: usize = 30 << GRID_BITS;

/// Flag of a grid entry whose whole cell lies inside its range (no comparison needed).
const INSIDE: u32 = 1 << 31;

/// The grid cell of `t >= 0` (may be past the grid).
#[inline(always)]
fn cell(t: f64) -> usize {
    (t.to_bits().saturating_sub(GRID_LOW_BITS) >> (52 - GRID_BITS)) as usize
}

/// The smallest time (s) of grid cell `g`.
fn cell_start(g: usize) -> f64 {
    if g == 0 {
        return 0.0;
    }
    f64::from_bits(GRID_LOW_BITS + ((g as u64) << (52 - GRID_BITS)))
}

/// The per class and formation tables of one selection run (`K`-drone swarms, paper scaling).
pub(crate) struct AssignClasses<const K: usize> {
    nf: usize,
    nd: usize,
    factor: [f64; N_CLASSES],
    ranges: Vec<OnceLock<Ranges<K>>>,
    /// Per class, formation and flat cell (`table * FLAT_CELLS + cell`, [`flat_cell`]): the
    /// address of the cell's answer once known (0 before), for the cells that lie inside one
    /// safe range. The hot path is then one load here and one in the answer. Empty for tables
    /// of more than [`MAX_FLAT`] cells (the per-range path only).
    flat: Vec<AtomicUsize>,
}

/// Mantissa bits of a cell of [`AssignClasses::flat`] (relative width `2^-4`, over the grid's
/// span): coarser than the grid, so that the cells services hit stay in the level-1 cache.
const FLAT_BITS: u32 = 4;
const FLAT_CELLS: usize = 30 << FLAT_BITS;

/// The flat cell of `t >= 0` (may be past the cells).
#[inline(always)]
fn flat_cell(t: f64) -> usize {
    (t.to_bits().saturating_sub(GRID_LOW_BITS) >> (52 - FLAT_BITS)) as usize
}

/// The smallest time (s) of flat cell `g` (0 for the first; the ends of the cells past the
/// span are times above the span, or infinity).
fn flat_cell_start(g: usize) -> f64 {
    if g == 0 {
        return 0.0;
    }
    f64::from_bits((GRID_LOW_BITS + ((g as u64) << (52 - FLAT_BITS))).min(f64::INFINITY.to_bits()))
}

/// Most cells of [`AssignClasses::flat`] (8 bytes each, zero pages until touched).
const MAX_FLAT: usize = 1 << 22;

/// `n` atomics, all 0, in zeroed memory (no page touched before use).
fn zeroed_atomics(n: usize) -> Vec<AtomicUsize> {
    let mut v = std::mem::ManuallyDrop::new(vec![0usize; n]);
    let (ptr, len, cap) = (v.as_mut_ptr(), v.len(), v.capacity());
    // SAFETY: AtomicUsize has the size, alignment and bit validity of usize, and the buffer
    // came from a Vec<usize> of this length and capacity (the same allocator layout).
    unsafe { Vec::from_raw_parts(ptr.cast::<AtomicUsize>(), len, cap) }
}

impl<const K: usize> Solved<K> {
    /// [`check_assigned`](super::check_assigned) under this assignment, bit for bit: `(all
    /// drones fit, max_i E_i / available_i, min_i (available_i - E_i))`, with `E_i = t y_i`; the
    /// per-drone energies (J) go to `row` when given.
    #[inline(always)]
    pub(crate) fn check(
        &self,
        model: &EnergyModel,
        t: f64,
        row: Option<&mut [f64]>,
    ) -> (bool, f64, f64) {
        let (av, inv) = (&model.available_j[..K], &model.inv_available[..K]);
        if row.is_none() && self.fraction != NO_DRONE {
            // the two drones that give the worst reserve and the worst fraction (proven for
            // the range), with the loop's operations: the same values bit for bit. Every drone
            // fits iff the worst reserve is >= 0 (the sign of a difference is exact).
            let min_res = self.worst_avail - t * self.worst_power;
            return (
                min_res >= 0.0,
                (t * self.fraction_power) * self.fraction_inv,
                min_res,
            );
        }
        let mut e = [0f64; K];
        let mut ok = true;
        let mut worst = f64::NEG_INFINITY;
        let mut min_res = f64::INFINITY;
        for i in 0..K {
            e[i] = t * self.power[i];
            ok &= e[i] <= av[i];
            worst = worst.max(e[i] * inv[i]);
            min_res = min_res.min(av[i] - e[i]);
        }
        if let Some(row) = row {
            row.copy_from_slice(&e);
        }
        (ok, worst, min_res)
    }

    /// The worst reserve (J): the formation's best value, `available_w - t y_w`.
    #[inline(always)]
    pub(crate) fn value(&self, t: f64) -> f64 {
        self.worst_avail - t * self.worst_power
    }
}

impl<const K: usize> AssignClasses<K> {
    /// `None` unless the model uses the paper's scaling.
    pub(crate) fn new(model: &EnergyModel) -> Option<AssignClasses<K>> {
        if model.scaling != crate::wind::Scaling::Paper || model.n_drones != K {
            return None;
        }
        let (nf, nd) = (model.n_formations, model.n_directions);
        Some(AssignClasses {
            nf,
            nd,
            factor: model.paper_factor,
            ranges: (0..N_CLASSES * nd * nf).map(|_| OnceLock::new()).collect(),
            flat: match N_CLASSES * nd * nf * FLAT_CELLS {
                cells if cells <= MAX_FLAT => zeroed_atomics(cells),
                _ => vec![],
            },
        })
    }

    /// The assignment of formation `f` for a service of class `(b, d)` and travel time `t` (s),
    /// when `t` is in a safe range; computes and keeps the range's answer on first use.
    #[inline(always)]
    pub(crate) fn answer(
        &self,
        model: &EnergyModel,
        orders: &PositionOrder,
        sw: &Swarm<K>,
        (b, d, f, t): (usize, usize, usize, f64),
    ) -> Option<&Solved<K>> {
        let table = (b * self.nd + d) * self.nf + f;
        // (t is finite and >= 0: the kernel checked it)
        let c = flat_cell(t);
        if let Some(p) = self
            .flat
            .get(table * FLAT_CELLS + c)
            .filter(|_| c < FLAT_CELLS)
        {
            let p = p.load(Ordering::Acquire);
            if p != 0 {
                #[cfg(test)]
                tests::HITS.fetch_add(1, Ordering::Relaxed);
                // SAFETY: a non-zero entry is the address of an answer in `self.ranges` (set
                // below, published with Release): initialised, and never moved or dropped
                // before `self`.
                return Some(unsafe { &*(p as *const Solved<K>) });
            }
        }
        self.answer_ranges(model, orders, sw, (b, d, f, t), (table, c))
    }

    /// [`Self::answer`] through the safe ranges (builds the table and the range's answer on
    /// first use); keeps the answer's address for `t`'s grid cell when the cell lies inside
    /// the range.
    fn answer_ranges(
        &self,
        model: &EnergyModel,
        orders: &PositionOrder,
        sw: &Swarm<K>,
        (b, d, f, t): (usize, usize, usize, f64),
        (table, c): (usize, usize),
    ) -> Option<&Solved<K>> {
        let r = self.ranges[table].get_or_init(|| self.build(model, (b, d, f)));
        if t > T_MAX_S {
            return None;
        }
        // the range holding t: from its grid cell on (t >= 0), else by bisection
        let j = match r.grid.get(cell(t)) {
            // the whole cell lies inside one safe range
            Some(&e) if e & INSIDE != 0 => (e & !INSIDE) as usize,
            Some(&j0) => {
                let mut j = j0 as usize;
                while j < r.hi.len() && t >= r.hi[j] {
                    j += 1;
                }
                if j >= r.lo.len() || !(t > r.lo[j] && t < r.hi[j]) {
                    return None;
                }
                j
            }
            None => {
                let j = r.lo.partition_point(|&lo| lo < t).checked_sub(1)?;
                if t >= r.hi[j] {
                    return None;
                }
                j
            }
        };
        #[cfg(test)]
        tests::HITS.fetch_add(1, Ordering::Relaxed);
        // computed on the range's first service (every t of the range has this answer)
        let a = r.answer[j].get_or_init(|| self.solve(model, orders, sw, (b, d, f, t), &r.y));
        // every t of the flat cell (start <= t < end) inside range j: keep the answer's address
        if c < FLAT_CELLS && r.lo[j] < flat_cell_start(c) && r.hi[j] >= flat_cell_start(c + 1) {
            if let Some(slot) = self.flat.get(table * FLAT_CELLS + c) {
                slot.store(a as *const Solved<K> as usize, Ordering::Release);
            }
        }
        Some(a)
    }

    /// The `K`-drone path's answer at `t`.
    fn solve(
        &self,
        model: &EnergyModel,
        orders: &PositionOrder,
        sw: &Swarm<K>,
        (b, d, f, t): (usize, usize, usize, f64),
        y: &[f64],
    ) -> Solved<K> {
        let s = self.factor[b];
        let m = sw.reserves(f * self.nd + d, t, s);
        let v = sw.value(model, orders, (t, s), &m, sw.slack_order(t));
        let mut sigma = [0u8; K];
        sw.lex_smallest_uncached(&m, v, &mut sigma);
        let worst = (0..K)
            .find(|&i| m.at(i, sigma[i] as usize).to_bits() == v.to_bits())
            .expect("the best value is one drone's reserve");
        let power: [f64; K] = std::array::from_fn(|i| y[i * K + sigma[i] as usize]);
        let fraction = fraction_drone(&power, &model.inv_available[..K]);
        let m = if fraction == NO_DRONE {
            0
        } else {
            fraction as usize
        };
        Solved {
            sigma,
            fraction,
            power,
            worst_avail: model.available_j[worst],
            worst_power: power[worst],
            fraction_power: power[m],
            fraction_inv: model.inv_available[m],
        }
    }

    /// The safe ranges of class `(b, d)` and formation `f` (module docs).
    fn build(&self, model: &EnergyModel, (b, d, f): (usize, usize, usize)) -> Ranges<K> {
        let s = self.factor[b];
        let k = (f * self.nd + d) * K;
        let aero = &model.aero_w[k..k + K];
        let avail = &model.available_j;
        let mut y = vec![0f64; K * K];
        for i in 0..K {
            for p in 0..K {
                y[i * K + p] = model.base_w[i] + s * aero[p];
            }
        }
        let a_max = avail.iter().fold(0f64, |m, &a| m.max(a.abs()));
        let y_max = y.iter().fold(0f64, |m, &x| m.max(x.abs()));
        let (beta, gamma) = (MARGIN * a_max, MARGIN * y_max);
        let lines: Vec<(f64, f64)> = (0..K * K).map(|q| (avail[q / K], y[q])).collect();
        let mut unsafe_: Vec<(f64, f64)> = vec![];
        let finite = a_max.is_finite() && y_max.is_finite();
        for (u, &(a1, y1)) in lines.iter().enumerate() {
            for &(a2, y2) in &lines[..u] {
                if !finite {
                    break;
                }
                if a1 == a2 && y1 == y2 {
                    continue; // identical lines: identical values
                }
                if let Some(iv) = near(a1 - a2, y1 - y2, beta, gamma) {
                    unsafe_.push(iv);
                }
            }
        }
        if !finite {
            unsafe_.push((0.0, f64::INFINITY));
        }
        unsafe_.sort_by(|x, y| x.0.total_cmp(&y.0));
        // the gaps between the merged unsafe intervals
        let (mut lo, mut hi) = (vec![], vec![]);
        let mut start = f64::NEG_INFINITY; // a safe range starts above this
        for (l, h) in unsafe_ {
            if l > start {
                lo.push(start);
                hi.push(l);
            }
            start = start.max(h);
        }
        if start < f64::INFINITY {
            lo.push(start);
            hi.push(f64::INFINITY);
        }
        let answer = lo.iter().map(|_| OnceLock::new()).collect();
        let grid = (0..GRID_CELLS)
            .map(|g| {
                let (start, end) = (cell_start(g), cell_start(g + 1));
                let j = hi.partition_point(|&h| h <= start);
                // every t of the cell (start <= t < end) is then inside range j
                let inside = j < lo.len() && lo[j] < start && hi[j] >= end;
                j as u32 | if inside { INSIDE } else { 0 }
            })
            .collect();
        Ranges {
            lo,
            hi,
            answer,
            y,
            grid,
        }
    }
}

/// The drone whose fraction `t y_i / available_i` is the largest at every `t >= 0`, bit for bit
/// the loop's maximum: no power negative or `-0` (no signed zeros or sign changes), and its
/// `y_i / available_i` ahead of every drone that is not identical to it by [`FRACTION_MARGIN`];
/// else [`NO_DRONE`].
fn fraction_drone(power: &[f64], inv: &[f64]) -> u8 {
    if power.iter().any(|y| y.is_sign_negative()) {
        return NO_DRONE;
    }
    let p: Vec<f64> = power.iter().zip(inv).map(|(&y, &v)| y * v).collect();
    let m = (0..p.len()).fold(0, |m, i| if p[i] > p[m] { i } else { m });
    let clear = (0..p.len()).all(|i| {
        (power[i] == power[m] && inv[i] == inv[m]) || p[m] - p[i] > FRACTION_MARGIN * (p[m] + p[i])
    });
    if clear {
        m as u8
    } else {
        NO_DRONE
    }
}

/// The `t >= 0` where two lines, `a - t b` apart (J, with `a = A_1 - A_2`, `b = y_1 - y_2`), are
/// within `beta + gamma t`: an interval `[lo, hi]` (maybe unbounded), widened; `None` if empty.
fn near(a: f64, b: f64, beta: f64, gamma: f64) -> Option<(f64, f64)> {
    // |a - t b| is symmetric in (a, b) -> (-a, -b)
    let (a, b) = if b < 0.0 { (-a, -b) } else { (a, b) };
    let (lo, hi) = if b == 0.0 {
        // parallel: near from (|a| - beta) / gamma on
        if a.abs() <= beta {
            (0.0, f64::INFINITY)
        } else if gamma > 0.0 {
            ((a.abs() - beta) / gamma, f64::INFINITY)
        } else {
            return None;
        }
    } else {
        // b > 0: a - t b falls through 0 at a / b
        let lo = (a - beta) / (b + gamma);
        let hi = if b > gamma {
            (a + beta) / (b - gamma)
        } else {
            f64::INFINITY
        };
        (lo, hi)
    };
    if hi < 0.0 {
        return None;
    }
    let lo = (lo - lo.abs() * WIDEN).max(0.0);
    let hi = hi + hi.abs() * WIDEN;
    Some((lo, hi))
}

#[cfg(test)]
#[path = "assign_classes_tests.rs"]
pub(crate) mod tests;

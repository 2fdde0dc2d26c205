//! Per wind class: the selection's arithmetic done once per (Beaufort class, direction) instead
//! of once per service, under the paper's scaling (where the wind factor `s` takes only the 7
//! values of the Beaufort classes 0..=6).
//!
//! For each class `k = (b, d)` and formation `f` the table holds the powers the kernel would
//! compute for every service of that class, with the same operations in the same order:
//! `y = P_fr,sum + s * P_a,sum[f, d]` (W) and, per drone, `y_i = P_fr,i + s * P_a[f, d, i]` (W),
//! so that a service's energies `t * y` and `t * y_i` are bit for bit those of
//! [`EnergyModel::swarm_energy`] and [`EnergyModel::check`]. It also holds two facts proven once
//! per class, each with the range of travel times `t` (s) where the proof holds; outside it the
//! kernel falls back to the per-service computation, so results never change:
//!
//! * **Adaptive + `energy`: the formation.** Rounding is monotone and `s, t >= 0`, so
//!   `fl(t * y_f)` is non-decreasing in `y_f`. Let `f0` be the first argmin of `y_f`. The first
//!   argmin of the service energies `e_f = fl(t * y_f)` is `f0` unless some `g < f0` rounds to
//!   the same energy. When every such `y_g` exceeds `y_f0` by a relative `2^-44` (far above the
//!   two roundings, `2^-52`) and `t * y_f0` is a normal, finite number, `e_g > e_f0`: the class
//!   stores `f0` with that `t` range, else no range (always the per-service argmin).
//! * **Feasibility.** For `y_i >= 0`, `fl(t * y_i) <= available_i` is monotone in `t`; the
//!   largest `t` (a double, found by bisection on the bit patterns) for which every drone fits
//!   is stored, and a service flies iff its `t` is at most that.
//! * **The worst drone's fraction and reserve** (`max_i E_i / available_i`,
//!   `min_i (available_i - E_i)`): the drone that attains each is found once per class, with
//!   the `t` range where rounding cannot change it: the fraction's drone has the largest
//!   `y_i / available_i` by a relative `2^-40` over every drone that is not identical to it
//!   (identical drones give identical values); the reserve's drone is the lowest line
//!   `available_i - t y_i` on an interval of `t` where it is below every other line by more
//!   than a bound of the rounding error (`2^-46` relative, 64 times the error of the two
//!   operations). The kernel then computes only those two drones' values, with the same
//!   operations, so the values are bit for bit the loop's.

// `!(x > 0.0)` is true for NaN too: the negated comparisons refuse NaN on purpose
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::energy::EnergyModel;
#[cfg(test)]
use crate::wind;
use crate::wind::Scaling;

/// Number of Beaufort classes below the unsafe wind (0..=6).
pub(crate) const N_CLASSES: usize = 7;

/// The per-class table of one model (paper scaling only).
#[derive(Debug, Clone)]
pub(crate) struct ClassTable {
    nf: usize,
    nd: usize,
    n: usize,
    /// `[b][d]`: the Adaptive + energy formation, valid for `t_lo <= t <= t_hi`.
    best: Vec<(usize, f64, f64)>,
    /// `[b][d][f]`: the swarm's power `y` (W).
    y: Vec<f64>,
    /// `[b][d][f][i]`: drone `i`'s power `y_i` (W).
    y_drone: Vec<f64>,
    /// `[b][d][f]`: the largest finite travel time (s) at which every drone fits; -inf when
    /// none does, NaN when the class has a negative drone power (no shortcut).
    t_fly: Vec<f64>,
    /// `[b][d][f]`: the drones of the worst fraction and reserve, by `t` range.
    worst: Vec<Worst>,
    available: Vec<f64>,
    inv_available: Vec<f64>,
}

/// One class's formation, feasibility and power together, for the aggregate: a service of the
/// class with `lo <= t <= hi` flies formation `formation` (the proven one) iff `t <= t_fly`,
/// with energy `t * power` (J).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Packed {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) t_fly: f64,
    pub(crate) power: f64,
    pub(crate) formation: usize,
}

/// The drones that give the worst fraction and the worst reserve of one class and formation.
#[derive(Debug, Clone, Default)]
struct Worst {
    /// `t` range (s) where `fraction` is the drone of the largest fraction (empty: none).
    lo: f64,
    hi: f64,
    fraction: usize,
    /// `(lo, hi, drone)`: on `lo < t < hi` (within `lo..=hi` above), `drone` has the least
    /// reserve.
    reserve: Vec<(f64, f64, usize)>,
}

/// A relative margin far above the rounding error of a few operations (2^-52 each).
const MARGIN: f64 = 1.0 / (1u64 << 40) as f64;
/// The relative bound used for the reserve lines (64 times the error of two operations).
const RESERVE_MARGIN: f64 = 1.0 / (1u64 << 46) as f64;
/// Products at least this large are normal doubles, with a factor 4 to spare.
const NORMAL: f64 = 4.0 * f64::MIN_POSITIVE;

/// `worst` for drones of powers `y` (W, all >= 0) and energies `available` (J, all > 0 and
/// finite), with `inv[i] = 1 / available[i]` as the model stores it.
fn worst_drones(y: &[f64], available: &[f64], inv: &[f64]) -> Worst {
    let none = Worst {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
        ..Worst::default()
    };
    let n = y.len();
    if n == 0 || !y.iter().all(|&v| v >= 0.0 && v.is_finite()) || y.iter().all(|&v| v == 0.0) {
        return none;
    }
    if !available.iter().all(|&a| a > 0.0 && a.is_finite()) {
        return none;
    }
    let same = |i: usize, j: usize| {
        y[i].to_bits() == y[j].to_bits() && available[i].to_bits() == available[j].to_bits()
    };
    // the normal, finite range of every product t*y_i and t*y_i/available_i (y_i > 0)
    let mut lo = 0.0f64;
    let mut hi = f64::MAX;
    for i in 0..n {
        if y[i] > 0.0 {
            let (small, big) = (y[i].min(y[i] * inv[i]), y[i].max(y[i] * inv[i]));
            if !(small > 0.0) || !big.is_finite() {
                return none;
            }
            lo = lo.max(NORMAL / small);
            hi = hi.min(f64::MAX / 4.0 / big);
        }
    }
    let ratio: Vec<f64> = (0..n).map(|i| y[i] * inv[i]).collect();
    let mut a = 0;
    for i in 1..n {
        if ratio[i] > ratio[a] {
            a = i;
        }
    }
    let separated = (0..n).all(|i| i == a || same(i, a) || ratio[a] > ratio[i] * (1.0 + MARGIN));
    if !separated || !(ratio[a] > 0.0) || !(lo < hi) {
        return none;
    }
    // the reserve: drone b's line is below line i when alpha + beta t > 0 (with the margin)
    let mut reserve = Vec::new();
    for b in 0..n {
        let (mut from, mut to) = (lo, hi);
        for i in 0..n {
            if i == b || same(i, b) {
                continue;
            }
            let alpha = (available[i] - available[b])
                - RESERVE_MARGIN * (available[i] + available[b])
                - 1e-300;
            let beta = (y[b] - y[i]) - 3.0 * RESERVE_MARGIN * (y[i] + y[b]);
            if beta > 0.0 {
                let x = -alpha / beta;
                from = from.max(x + x.abs() * MARGIN);
            } else if beta < 0.0 {
                let x = -alpha / beta;
                to = to.min(x - x.abs() * MARGIN);
            } else if !(alpha > 0.0) {
                to = f64::NEG_INFINITY;
            }
        }
        if from < to {
            reserve.push((from, to, b));
        }
    }
    reserve.sort_by(|p, q| p.0.total_cmp(&q.0));
    Worst {
        lo,
        hi,
        fraction: a,
        reserve,
    }
}

/// The largest `t` in `[0, f64::MAX]` with `fl(t * y) <= avail`, for `y >= 0` (`f64::MAX` when
/// every finite `t` fits, -inf when `t = 0` does not).
fn largest_fitting(y: f64, avail: f64) -> f64 {
    let fits = |t: f64| t * y <= avail;
    if !fits(0.0) {
        return f64::NEG_INFINITY;
    }
    if fits(f64::MAX) {
        return f64::MAX;
    }
    // non-negative doubles are ordered as their bit patterns: bisection on the bits
    let (mut lo, mut hi) = (0u64, f64::MAX.to_bits());
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if fits(f64::from_bits(mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    f64::from_bits(lo)
}

impl ClassTable {
    /// The number of formations.
    pub(crate) fn n_formations(&self) -> usize {
        self.nf
    }

    /// The table of `model`, or None when the model's scaling is not the paper's.
    pub(crate) fn new(model: &EnergyModel) -> Option<ClassTable> {
        if model.scaling != Scaling::Paper {
            return None;
        }
        let (nf, nd, n) = (model.n_formations, model.n_directions, model.n_drones);
        let mut t = ClassTable {
            nf,
            nd,
            n,
            best: Vec::with_capacity(N_CLASSES * nd),
            y: Vec::with_capacity(N_CLASSES * nd * nf),
            y_drone: Vec::with_capacity(N_CLASSES * nd * nf * n),
            t_fly: Vec::with_capacity(N_CLASSES * nd * nf),
            worst: Vec::with_capacity(N_CLASSES * nd * nf),
            available: model.available_j.clone(),
            inv_available: model.inv_available.clone(),
        };
        for b in 0..N_CLASSES {
            let s = model.paper_factor[b];
            for d in 0..nd {
                let ys: Vec<f64> = (0..nf)
                    .map(|f| model.base_sum_w + s * model.aero_sum_w[f * nd + d])
                    .collect();
                t.best.push(Self::best_range(&ys));
                for (f, &y) in ys.iter().enumerate() {
                    t.y.push(y);
                    let a = &model.aero_w[(f * nd + d) * n..(f * nd + d + 1) * n];
                    let o = t.y_drone.len();
                    t.y_drone.extend((0..n).map(|i| model.base_w[i] + s * a[i]));
                    let y = &t.y_drone[o..];
                    // a negative power: no feasibility shortcut for this class (NaN)
                    let fly = if y.iter().all(|&yi| yi >= 0.0) {
                        y.iter()
                            .zip(&model.available_j)
                            .map(|(&yi, &av)| largest_fitting(yi, av))
                            .fold(f64::MAX, f64::min)
                    } else {
                        f64::NAN
                    };
                    t.t_fly.push(fly);
                    let o = t.y_drone.len() - n;
                    t.worst.push(worst_drones(
                        &t.y_drone[o..],
                        &model.available_j,
                        &model.inv_available,
                    ));
                }
            }
        }
        Some(t)
    }

    /// The first argmin `f0` of `ys` and the `t` range where it is the service's formation.
    fn best_range(ys: &[f64]) -> (usize, f64, f64) {
        let mut f0 = 0;
        for (f, &y) in ys.iter().enumerate() {
            if y < ys[f0] {
                f0 = f;
            }
        }
        let y0 = ys[f0];
        let separated = ys[..f0].iter().all(|&y| y > y0 * (1.0 + 2f64.powi(-44)));
        if !(y0 > 0.0) || !y0.is_finite() || !separated {
            return (f0, f64::INFINITY, f64::NEG_INFINITY); // an empty range
        }
        // t * y0 normal (>= 2^-1022, with a factor 4 of margin) and finite (with a factor 4)
        let t_lo = 2f64.powi(-1020) / y0;
        let t_hi = f64::MAX / 4.0 / y0;
        (f0, t_lo, t_hi)
    }

    /// The class index of a service with safe wind `w` (m/s) and direction `d`.
    #[cfg(test)]
    pub(crate) fn class(&self, w: f64, d: usize) -> usize {
        self.class_of(wind::beaufort(w) as usize, d)
    }

    /// The class index of Beaufort class `b` (< 7) and direction `d`.
    #[inline(always)]
    pub(crate) fn class_of(&self, b: usize, d: usize) -> usize {
        b * self.nd + d
    }

    /// The Adaptive + energy formation of a service of class `k` with travel time `t`, when the
    /// class's proof covers `t`.
    #[inline(always)]
    pub(crate) fn best(&self, k: usize, t: f64) -> Option<usize> {
        let (f, lo, hi) = self.best[k];
        ((t >= lo) & (t <= hi)).then_some(f)
    }

    /// The swarm's power (W) in formation `f` for class `k`: the energy is `t * y`.
    #[inline(always)]
    pub(crate) fn power(&self, k: usize, f: usize) -> f64 {
        self.y[k * self.nf + f]
    }

    /// The drones' powers (W) in formation `f` for class `k`.
    #[inline(always)]
    pub(crate) fn drone_power(&self, k: usize, f: usize) -> &[f64] {
        let o = (k * self.nf + f) * self.n;
        &self.y_drone[o..o + self.n]
    }

    /// [`EnergyModel::check_powers`] of class `k` in formation `f` for travel time `t`, from the
    /// two drones that give the worst fraction and reserve, when the class's proofs cover `t`.
    #[inline(always)]
    pub(crate) fn check(&self, k: usize, f: usize, t: f64) -> Option<(bool, f64, f64)> {
        let kf = k * self.nf + f;
        let w = &self.worst[kf];
        if !((t >= w.lo) & (t <= w.hi)) {
            return None;
        }
        let b = w.reserve.iter().find(|r| (t > r.0) & (t < r.1))?.2;
        let y = &self.y_drone[kf * self.n..(kf + 1) * self.n];
        let a = w.fraction;
        let frac = (t * y[a]) * self.inv_available[a];
        let res = self.available[b] - t * y[b];
        Some((t <= self.t_fly[kf], frac, res))
    }

    /// Per class, what a service needs to be counted (see [`Packed`]): the formation is `fixed`,
    /// or the Adaptive + energy formation when None.
    pub(crate) fn packed(&self, fixed: Option<usize>) -> Vec<Packed> {
        (0..self.best.len())
            .map(|k| {
                let (f, lo, hi) = match fixed {
                    Some(f) => (f, f64::NEG_INFINITY, f64::MAX),
                    None => self.best[k],
                };
                let kf = k * self.nf + f;
                let t_fly = self.t_fly[kf];
                // no feasibility shortcut (NaN): an empty range, every service takes the long way
                let (lo, hi) = if t_fly.is_nan() {
                    (f64::INFINITY, f64::NEG_INFINITY)
                } else {
                    (lo, hi.min(f64::MAX))
                };
                Packed {
                    lo,
                    hi,
                    t_fly,
                    power: self.y[kf],
                    formation: f,
                }
            })
            .collect()
    }

    /// Whether every drone fits, for a finite `t`, when the class has the shortcut (the tests
    /// hold it to the full check; the kernels use [`ClassTable::check`], which also gives the
    /// worst drones' values).
    #[cfg(test)]
    pub(crate) fn flies(&self, k: usize, f: usize, t: f64) -> Option<bool> {
        let tf = self.t_fly[k * self.nf + f];
        (!tf.is_nan() & (t <= f64::MAX)).then_some(t <= tf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::energy::Swarm;
    use crate::formation::FormationTable;
    use crate::select::{best_formation, Objective};

    use crate::energy::paper_model as model;

    #[test]
    fn largest_fitting_is_the_boundary() {
        for (y, a) in [(3.7, 1000.0), (1e-3, 5.5), (123.0, 0.0), (0.1, 1e300)] {
            let t = largest_fitting(y, a);
            assert!(t * y <= a);
            let next = f64::from_bits(t.to_bits() + 1);
            assert!(t == f64::MAX || next * y > a, "{y} {a} {t}");
        }
        assert_eq!(largest_fitting(0.0, 1.0), f64::MAX);
        assert_eq!(largest_fitting(1.0, -1.0), f64::NEG_INFINITY);
    }

    /// The table's values and shortcuts agree with the per-service computation on travel
    /// times around every boundary.
    #[test]
    fn table_agrees_with_the_kernel() {
        let m = model();
        let tab = ClassTable::new(&m).unwrap();
        let mut ts = vec![0.0, 5e-324, 1e-300, 1e-3, 1.0, 37.5, 1e4, 1e300, f64::MAX];
        for k in 0..tab.t_fly.len() {
            let tf = tab.t_fly[k];
            if tf.is_finite() {
                let b = tf.to_bits();
                ts.extend([b - 1, b, b + 1].map(f64::from_bits));
            }
        }
        for b in 0..N_CLASSES {
            let w = if b == 0 {
                0.0
            } else {
                wind::BEAUFORT_LOWER_MPS[b - 1]
            };
            let s = m.wind_factor(w);
            for d in 0..m.n_directions {
                let k = tab.class(w, d);
                assert_eq!(k, b * m.n_directions + d);
                // on the paper's table the shortcut covers every class for any realistic time
                assert!(tab.best(k, 1e-6).is_some() && tab.best(k, 1e9).is_some());
                for &t in &ts {
                    if let Some(f) = tab.best(k, t) {
                        assert_eq!(f, best_formation(&m, Objective::Energy, d, t, s));
                    }
                    for f in 0..m.n_formations {
                        let e = t * tab.power(k, f);
                        assert_eq!(e.to_bits(), m.swarm_energy(f, d, t, s).to_bits());
                        let full = m.check(f, d, t, s, None);
                        if let Some(fly) = tab.flies(k, f, t) {
                            assert_eq!(fly, full.0, "b {b} d {d} f {f} t {t}");
                        }
                        if let Some(fast) = tab.check(k, f, t) {
                            assert_eq!(fast.0, full.0);
                            assert_eq!(fast.1.to_bits(), full.1.to_bits());
                            assert_eq!(fast.2.to_bits(), full.2.to_bits());
                        }
                        for (i, &yi) in tab.drone_power(k, f).iter().enumerate() {
                            assert_eq!((t * yi).to_bits(), m.drone_energy(f, d, i, t, s).to_bits());
                        }
                    }
                }
            }
        }
    }

    /// Heterogeneous swarms (levels, reserves, payloads, with ties and extreme base powers) and
    /// travel times from subnormal to huge, around every boundary the table stores: every
    /// shortcut gives the per-service computation's bits.
    #[test]
    fn shortcuts_agree_on_random_swarms() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut covered = 0usize;
        for case in 0..300 {
            let tie = case % 3 == 0;
            let pick = |r: f64, k: usize, tie: bool| if tie && k % 2 == 1 { 0.0 } else { r };
            let mut level = [0.0; 5];
            let mut reserve = [0.0; 5];
            let mut payload = [0.0; 5];
            for i in 0..5 {
                level[i] = if tie { 0.8 } else { 0.05 + 0.95 * next() };
                reserve[i] = if case % 5 == 0 {
                    0.0
                } else {
                    0.9 * next() * level[i]
                };
                payload[i] = pick(2.0 * next(), i, tie);
            }
            let base = match case % 7 {
                0 => 0.0,
                1 => 5e-324,
                2 => 1e-9,
                _ => 1000.0 * next(),
            };
            let sw = Swarm::new(15.6, 4480.0, 15.2, 1.28, base, &payload, &level, &reserve);
            let Ok(sw) = sw else { continue };
            let m = EnergyModel::new(&FormationTable::paper(), &sw, Scaling::Paper).unwrap();
            let tab = ClassTable::new(&m).unwrap();
            let mut ts: Vec<f64> = (0..400)
                .map(|_| 10f64.powf(-320.0 + 620.0 * next()))
                .collect();
            ts.extend((0..400).map(|_| 2000.0 * next()));
            ts.extend([0.0, -0.0, 5e-324, f64::MAX, f64::INFINITY]);
            for w in &tab.worst {
                for r in &w.reserve {
                    for v in [r.0, r.1, w.lo, w.hi] {
                        if v.is_finite() && v > 0.0 {
                            let b = v.to_bits();
                            ts.extend([b - 1, b, b + 1].map(f64::from_bits));
                        }
                    }
                }
            }
            for b in 0..N_CLASSES {
                let s = m.paper_factor[b];
                for d in 0..m.n_directions {
                    let k = tab.class_of(b, d);
                    for &t in &ts {
                        if let Some(f) = tab.best(k, t) {
                            assert_eq!(f, best_formation(&m, Objective::Energy, d, t, s));
                        }
                        for f in 0..m.n_formations {
                            let full = m.check(f, d, t, s, None);
                            if let Some(fly) = tab.flies(k, f, t) {
                                assert_eq!(fly, full.0, "case {case} t {t}");
                            }
                            if let Some(fast) = tab.check(k, f, t) {
                                covered += 1;
                                assert_eq!(fast.0, full.0, "case {case} t {t}");
                                assert_eq!(fast.1.to_bits(), full.1.to_bits(), "case {case} t {t}");
                                assert_eq!(fast.2.to_bits(), full.2.to_bits(), "case {case} t {t}");
                            }
                        }
                    }
                }
            }
        }
        // the shortcuts are taken on most of these inputs, not skipped
        assert!(covered > 1_000_000, "{covered}");
    }
}

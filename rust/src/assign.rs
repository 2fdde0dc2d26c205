//! Who flies where: the bottleneck assignment of drones to formation positions (issue 14).
//!
//! An assignment is a permutation `sigma`: drone `i` flies position `sigma(i)`. On a service of
//! travel time `t` with wind factor `s`, in formation `f` with the wind from `d`, drone `i`'s
//! reserve after the flight is
//!
//! ```text
//! R[i][p] = available_i - t * (P_fr_i + s * P_a[f][d][p])      (p = sigma(i))
//! ```
//!
//! computed with exactly these operations (no FMA), as the Python reference does. The best
//! assignment maximises `min_i R[i][sigma(i)]`; among the optimal ones it is the
//! lexicographically smallest `(sigma(0), ..., sigma(n-1))` (so the identity whenever the
//! identity is optimal).
//!
//! **Why no general matching is needed.** `t >= 0` and `s >= 0`, and IEEE rounding is monotone,
//! so for every drone `R[i][p]` is (weakly) decreasing in the position's power `P_a[p]`, exactly
//! in floating point. Sort the positions by power, cheapest first (ties by index): at any
//! threshold `v`, the positions drone `i` may take (`R[i][p] >= v`) are the first `k_i(v)` of that
//! order. The bipartite graph is a staircase, and Hall's condition reduces to: with the `k_i`
//! sorted ascending, the `m`-th drone (1-based) has `k >= m`. That is an exact perfect-matching
//! test in `O(n log n)`, for every swarm size up to 64, and the search is:
//!
//! 1. a candidate: the weakest drone (least `available_i - t P_fr_i`) takes the cheapest
//!    position, the next weakest the next (optimal in exact arithmetic by an exchange argument);
//!    its value `v0`;
//! 2. the exact check that no assignment has every `R > v0` (staircase test); if one has (a
//!    rounding corner), binary search over the distinct `R` values above `v0`;
//! 3. the lexicographically smallest assignment with every `R >= v*`: the identity if it
//!    qualifies, else drone by drone the lowest position that leaves a perfect matching for the
//!    rest (staircase test again).
//!
//! The tests hold it equal to a literal enumeration (`n <= 7`) and to a general augmenting-path
//! bottleneck matching that does not use the staircase (`n` up to 64).

use crate::energy::EnergyModel;
use crate::error::CoreError;

/// How drones are assigned to formation positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Assignment {
    /// Drone `i` flies position `i` (the paper).
    #[default]
    Fixed,
    /// Per service, the bottleneck assignment (largest worst-drone reserve).
    Best,
}

impl Assignment {
    /// `"fixed"` or `"best"` (the argument `assignment`).
    pub fn parse(s: &str) -> Result<Assignment, CoreError> {
        match s {
            "fixed" => Ok(Assignment::Fixed),
            "best" => Ok(Assignment::Best),
            other => Err(CoreError::BadOption {
                arg: "assignment",
                expected: "'fixed' or 'best'",
                got: other.to_string(),
            }),
        }
    }

    /// The option's name, as [`Assignment::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Assignment::Fixed => "fixed",
            Assignment::Best => "best",
        }
    }
}

/// Most drones a swarm has (the table's limit).
const N: usize = crate::formation::MAX_DRONES;

/// Per (formation, direction), the positions ordered by aerodynamic power, cheapest first (ties
/// by index). Built once per selection run.
#[derive(Debug, Clone)]
pub(crate) struct PositionOrder {
    n: usize,
    nd: usize,
    /// `order[(f * nd + d) * n + q]`: the `q`-th cheapest position.
    order: Vec<u8>,
}

impl PositionOrder {
    pub(crate) fn new(model: &EnergyModel) -> PositionOrder {
        let (nf, nd, n) = (model.n_formations, model.n_directions, model.n_drones);
        let mut order = Vec::with_capacity(nf * nd * n);
        for k in 0..nf * nd {
            let a = &model.aero_w[k * n..(k + 1) * n];
            let mut o: Vec<u8> = (0..n as u8).collect();
            // stable: ties keep index order; total order (the powers are finite)
            o.sort_by(|&x, &y| a[x as usize].total_cmp(&a[y as usize]));
            order.extend(o);
        }
        PositionOrder { n, nd, order }
    }

    #[inline]
    pub(crate) fn get(&self, f: usize, d: usize) -> &[u8] {
        let k = (f * self.nd + d) * self.n;
        &self.order[k..k + self.n]
    }
}

/// One service in one formation: the reserves `R[i][p]`, computed on demand.
struct Service<'a> {
    model: &'a EnergyModel,
    /// Each drone's energy above its reserve before the flight (J): the model's start battery
    /// in selection, the current battery in routing.
    avail: &'a [f64],
    aero: &'a [f64],
    order: &'a [u8],
    t: f64,
    s: f64,
}

impl Service<'_> {
    /// `R[i][p] = available_i - t * (P_fr_i + s * P_a[p])`.
    #[inline(always)]
    fn r(&self, i: usize, p: usize) -> f64 {
        self.avail[i] - self.t * (self.model.base_w[i] + self.s * self.aero[p])
    }

    /// How many of the cheapest positions drone `i` may take at threshold `v` (`R >= v`, or
    /// `R > v` when `strict`): a prefix of `order`, by monotonicity.
    #[inline]
    fn k(&self, i: usize, v: f64, strict: bool) -> usize {
        let mut q = 0;
        while q < self.order.len() {
            let r = self.r(i, self.order[q] as usize);
            let ok = if strict { r > v } else { r >= v };
            if !ok {
                break;
            }
            q += 1;
        }
        q
    }

    /// Whether every drone can get a position with `R >= v` (`> v` when `strict`).
    fn feasible(&self, v: f64, strict: bool) -> bool {
        let n = self.order.len();
        let mut ks = [0u8; N];
        for (i, k) in ks.iter_mut().enumerate().take(n) {
            let ki = self.k(i, v, strict);
            if ki == 0 {
                return false;
            }
            *k = ki as u8;
        }
        let ks = &mut ks[..n];
        ks.sort_unstable();
        ks.iter().enumerate().all(|(m, &k)| k as usize > m)
    }

    /// The best worst-drone reserve `v*` (exact on the computed values).
    fn value(&self) -> f64 {
        let n = self.order.len();
        // 1. weakest drone to the cheapest position
        let mut drones = [0u8; N];
        let mut slack = [0f64; N];
        for i in 0..n {
            drones[i] = i as u8;
            slack[i] = self.avail[i] - self.t * self.model.base_w[i];
        }
        let drones = &mut drones[..n];
        drones.sort_by(|&x, &y| slack[x as usize].total_cmp(&slack[y as usize]));
        let mut v0 = f64::INFINITY;
        for (q, &i) in drones.iter().enumerate() {
            let r = self.r(i as usize, self.order[q] as usize);
            v0 = if r < v0 { r } else { v0 };
        }
        // 2. nothing strictly better: v0 is optimal
        if !self.feasible(v0, true) {
            return v0;
        }
        // a rounding corner: binary search over the distinct values above v0
        let mut cands: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |p| (i, p)))
            .map(|(i, p)| self.r(i, p))
            .filter(|&r| r > v0)
            .collect();
        cands.sort_by(f64::total_cmp);
        cands.dedup();
        // invariant: feasible(cands[lo]) (cands[0] is: feasible(> v0)), infeasible beyond hi
        let (mut lo, mut hi) = (0usize, cands.len());
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.feasible(cands[mid], false) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        cands[lo]
    }

    /// The lexicographically smallest assignment with every `R >= v`, written to `sigma`
    /// (`v` must be feasible).
    fn lex_smallest(&self, v: f64, sigma: &mut [u8]) {
        let n = self.order.len();
        if (0..n).all(|i| self.r(i, i) >= v) {
            for (i, p) in sigma.iter_mut().enumerate() {
                *p = i as u8;
            }
            return;
        }
        let mut rank = [0u8; N];
        for (q, &p) in self.order.iter().enumerate() {
            rank[p as usize] = q as u8;
        }
        let mut ks = [0u8; N];
        for (i, k) in ks.iter_mut().enumerate().take(n) {
            *k = self.k(i, v, false) as u8;
        }
        // drones by k ascending: the Hall check's order
        let mut by_k = [0u8; N];
        for (i, b) in by_k.iter_mut().enumerate().take(n) {
            *b = i as u8;
        }
        let by_k = &mut by_k[..n];
        by_k.sort_by_key(|&i| ks[i as usize]);
        let mut used: u64 = 0;
        for i in 0..n {
            let mut chosen = None;
            for p in 0..n {
                if used >> p & 1 == 1 || rank[p] >= ks[i] {
                    continue;
                }
                if rest_feasible(n, &rank, &ks, by_k, i + 1, used | 1 << p) {
                    chosen = Some(p);
                    break;
                }
            }
            // v is feasible, so some position always leaves a matching for the rest
            let p = chosen.expect("a feasible threshold has a matching");
            sigma[i] = p as u8;
            used |= 1 << p;
        }
    }
}

/// Hall's condition on the staircase for drones `first..n` and the positions not in `used`.
fn rest_feasible(n: usize, rank: &[u8], ks: &[u8], by_k: &[u8], first: usize, used: u64) -> bool {
    // free[r]: free positions among the r cheapest
    let mut free_at = [0u8; N];
    for (p, &r) in rank.iter().enumerate().take(n) {
        if used >> p & 1 == 0 {
            free_at[r as usize] = 1;
        }
    }
    let mut prefix = [0u8; N + 1];
    for r in 0..n {
        prefix[r + 1] = prefix[r] + free_at[r];
    }
    let mut m = 0usize;
    for &i in by_k {
        if (i as usize) < first {
            continue;
        }
        m += 1;
        if (prefix[ks[i as usize] as usize] as usize) < m {
            return false;
        }
    }
    true
}

/// The best worst-drone reserve of formation `f` for one service, without the assignment.
#[inline]
pub(crate) fn best_value(
    model: &EnergyModel,
    orders: &PositionOrder,
    f: usize,
    d: usize,
    t: f64,
    s: f64,
) -> f64 {
    service(model, orders, f, d, t, s).value()
}

/// An upper bound of [`best_value`]: every drone in the cheapest position.
#[inline]
pub(crate) fn value_bound(
    model: &EnergyModel,
    orders: &PositionOrder,
    f: usize,
    d: usize,
    t: f64,
    s: f64,
) -> f64 {
    let sv = service(model, orders, f, d, t, s);
    let p = sv.order[0] as usize;
    (0..model.n_drones).fold(f64::INFINITY, |m, i| {
        let r = sv.r(i, p);
        if r < m {
            r
        } else {
            m
        }
    })
}

fn service<'a>(
    model: &'a EnergyModel,
    orders: &'a PositionOrder,
    f: usize,
    d: usize,
    t: f64,
    s: f64,
) -> Service<'a> {
    let n = model.n_drones;
    let k = (f * model.n_directions + d) * n;
    Service {
        model,
        avail: &model.available_j,
        aero: &model.aero_w[k..k + n],
        order: orders.get(f, d),
        t,
        s,
    }
}

/// The best assignment of formation `f` for one service, written to `sigma` (one entry per
/// drone); returns its worst-drone reserve. `value` is [`best_value`] when already known.
pub(crate) fn best_assignment(
    model: &EnergyModel,
    orders: &PositionOrder,
    (f, d, t, s): (usize, usize, f64, f64),
    value: Option<f64>,
    sigma: &mut [u8],
) -> f64 {
    let sv = service(model, orders, f, d, t, s);
    let v = value.unwrap_or_else(|| sv.value());
    sv.lex_smallest(v, sigma);
    v
}

/// [`best_assignment`] from the battery `avail` (J above each drone's reserve) instead of the
/// model's start battery: the bottleneck assignment before a service in flight (routing with
/// rotation). Returns the worst drone's reserve after the service (< 0: no assignment fits).
pub(crate) fn best_assignment_at(
    model: &EnergyModel,
    orders: &PositionOrder,
    (f, d, t, s): (usize, usize, f64, f64),
    avail: &[f64],
    sigma: &mut [u8],
) -> f64 {
    let mut sv = service(model, orders, f, d, t, s);
    sv.avail = avail;
    let v = sv.value();
    sv.lex_smallest(v, sigma);
    v
}

/// [`EnergyModel::check`] under assignment `sigma`: `(all drones fit, max_i E_i / available_i,
/// min_i (available_i - E_i))`, with `E_i = t (P_fr_i + s P_a[sigma(i)])`; the per-drone energies
/// go to `drone_out` when given.
#[inline]
pub(crate) fn check_assigned(
    model: &EnergyModel,
    (f, d, t, s): (usize, usize, f64, f64),
    sigma: &[u8],
    mut drone_out: Option<&mut [f64]>,
) -> (bool, f64, f64) {
    let n = model.n_drones;
    let k = (f * model.n_directions + d) * n;
    let a = &model.aero_w[k..k + n];
    let mut ok = true;
    let mut worst_frac = f64::NEG_INFINITY;
    let mut min_res = f64::INFINITY;
    for i in 0..n {
        let e = t * (model.base_w[i] + s * a[sigma[i] as usize]);
        if let Some(out) = drone_out.as_deref_mut() {
            out[i] = e;
        }
        let avail = model.available_j[i];
        ok &= e <= avail;
        let frac = e * model.inv_available[i];
        worst_frac = if frac > worst_frac { frac } else { worst_frac };
        let r = avail - e;
        min_res = if r < min_res { r } else { min_res };
    }
    (ok, worst_frac, min_res)
}

/// The best assignment of formation `f` for one service (travel time `t`, wind factor `s`): the
/// position each drone flies, and the worst drone's reserve (J). Public for tests and tools; the
/// selection kernel uses a precomputed position order.
pub fn bottleneck(model: &EnergyModel, f: usize, d: usize, t: f64, s: f64) -> (Vec<u8>, f64) {
    let orders = PositionOrder::new(model);
    let mut sigma = vec![0u8; model.n_drones];
    let v = best_assignment(model, &orders, (f, d, t, s), None, &mut sigma);
    (sigma, v)
}

#[cfg(test)]
#[path = "assign_tests.rs"]
mod tests;

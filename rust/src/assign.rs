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
    /// `rank[(f * nd + d) * n + p]`: position `p`'s place in `order`.
    rank: Vec<u8>,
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
        let mut rank = vec![0u8; order.len()];
        for (k, o) in order.chunks(n.max(1)).enumerate() {
            for (q, &p) in o.iter().enumerate() {
                rank[k * n + p as usize] = q as u8;
            }
        }
        PositionOrder { n, nd, order, rank }
    }

    #[inline]
    pub(crate) fn get(&self, f: usize, d: usize) -> &[u8] {
        let k = (f * self.nd + d) * self.n;
        &self.order[k..k + self.n]
    }

    #[inline]
    fn rank(&self, f: usize, d: usize) -> &[u8] {
        let k = (f * self.nd + d) * self.n;
        &self.rank[k..k + self.n]
    }
}

/// The drones ordered by slack `available_i - t P_fr_i`, ascending (ties by index): the
/// candidate's order in [`Service::value_from`]. It does not depend on the formation, so one
/// order serves every formation of a service. Any order would give a correct value (the proof
/// there does not use it); this one makes the proof succeed outside rounding corners.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SlackOrder {
    /// `drones[q]`: the `q`-th weakest drone.
    drones: [u8; N],
    /// `place[i]`: drone `i`'s place in `drones`.
    place: [u8; N],
}

impl SlackOrder {
    /// Branch-free counting sort (`n^2` comparisons): which drone is weakest changes from one
    /// service to the next, so a comparison sort's branches would be mispredicted.
    #[inline]
    pub(crate) fn new(avail: &[f64], base: &[f64], t: f64) -> SlackOrder {
        let n = avail.len();
        let mut slack = [0f64; N];
        for i in 0..n {
            slack[i] = avail[i] - t * base[i];
        }
        let mut o = SlackOrder {
            drones: [0; N],
            place: [0; N],
        };
        for i in 0..n {
            let x = slack[i];
            let mut r = 0u8;
            for (j, &y) in slack[..n].iter().enumerate() {
                r += ((y < x) | ((y == x) & (j < i))) as u8;
            }
            o.place[i] = r;
            o.drones[r as usize] = i as u8;
        }
        o
    }
}

/// Slots of a [`LexCache`] (a power of two).
const LEX_SLOTS: usize = 1 << 12;

/// Most drones whose threshold counts pack into a [`LexCache`] key (4 bits each).
const LEX_MAX_DRONES: usize = 8;

/// Remembers [`Service::lex_smallest`]'s answers. That answer depends only on the (formation,
/// direction) and on how many of the cheapest positions each drone may take (`k_i`), and few
/// such vectors occur in a run, so a direct-mapped cache of them replaces the Hall-condition
/// search on most services. One per chunk of services (no sharing between threads).
pub(crate) struct LexCache {
    keys: Vec<u64>,
    sigmas: Vec<[u8; LEX_MAX_DRONES]>,
}

impl LexCache {
    pub(crate) fn new() -> LexCache {
        LexCache {
            keys: vec![u64::MAX; LEX_SLOTS],
            sigmas: vec![[0; LEX_MAX_DRONES]; LEX_SLOTS],
        }
    }

    #[inline]
    fn slot(key: u64) -> usize {
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - LEX_SLOTS.trailing_zeros())) as usize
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
    /// `rank[p]`: position `p`'s place in `order`.
    rank: &'a [u8],
    /// `f * n_directions + d` (the [`LexCache`] key's first part).
    fd: usize,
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

    /// The best worst-drone reserve `v*` (exact on the computed values), from the candidate
    /// that gives the `q`-th weakest drone of `o` the `q`-th cheapest position.
    ///
    /// **The quick proof.** Let the candidate's minimum `v0` be at place `q*`. The `q* + 1`
    /// drones `o.drones[..=q*]` cannot all take one of the `q*` cheapest positions, so under
    /// every assignment one of them, `j`, flies a position at least as dear as `order[q*]`, and
    /// `R[j][sigma(j)] <= R[j][order[q*]]` (monotonicity, exact in floating point). So if
    /// `R[j][order[q*]] <= v0` for each of them, no assignment has every `R > v0` and `v0` is
    /// optimal. This holds for any order of the drones; when it fails (a rounding corner) the
    /// exact staircase test decides ([`Self::value_exact`]).
    #[inline]
    fn value_from(&self, o: &SlackOrder) -> f64 {
        let n = self.order.len();
        let mut v0 = f64::INFINITY;
        let mut q_star = 0;
        for q in 0..n {
            let r = self.r(o.drones[q] as usize, self.order[q] as usize);
            let lower = r < v0;
            q_star = if lower { q } else { q_star };
            v0 = if lower { r } else { v0 };
        }
        let p_star = self.order[q_star] as usize;
        let mut proven = true;
        for j in 0..n {
            proven &= (o.place[j] as usize > q_star) | (self.r(j, p_star) <= v0);
        }
        if proven {
            v0
        } else {
            self.value_exact(v0)
        }
    }

    /// [`Self::value_from`] with the service's own slack order.
    fn value(&self) -> f64 {
        self.value_from(&SlackOrder::new(self.avail, &self.model.base_w, self.t))
    }

    /// The best worst-drone reserve from a candidate's value `v0`: `v0` unless some assignment
    /// has every `R > v0` (the staircase test), else a binary search over the distinct values
    /// above `v0`.
    fn value_exact(&self, v0: f64) -> f64 {
        let n = self.order.len();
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
    /// (`v` must be feasible). It depends only on `(f, d)` and the threshold counts `k_i`, so
    /// `cache` (when given, and `n <= 8`) remembers it by them.
    fn lex_smallest(&self, v: f64, sigma: &mut [u8], cache: Option<&mut LexCache>) {
        let n = self.order.len();
        // k_i = #{p : R[i][p] >= v}, which is the length of the prefix of `order` drone i may
        // take (monotonicity); counted without branches
        let mut ks = [0u8; N];
        for (i, k) in ks.iter_mut().enumerate().take(n) {
            let mut c = 0u8;
            for &a in self.aero {
                c += (self.avail[i] - self.t * (self.model.base_w[i] + self.s * a) >= v) as u8;
            }
            *k = c;
        }
        // the identity qualifies iff each drone's own position is among its k_i cheapest
        if (0..n).all(|i| self.rank[i] < ks[i]) {
            for (i, p) in sigma.iter_mut().enumerate() {
                *p = i as u8;
            }
            return;
        }
        let Some(cache) = cache.filter(|_| n <= LEX_MAX_DRONES) else {
            return staircase_lex(n, self.rank, &ks[..n], sigma);
        };
        let packed = ks[..n].iter().fold(0u64, |acc, &k| acc << 4 | u64::from(k));
        let key = (self.fd as u64) << 32 | packed;
        let slot = LexCache::slot(key);
        if cache.keys[slot] == key {
            sigma.copy_from_slice(&cache.sigmas[slot][..n]);
            return;
        }
        staircase_lex(n, self.rank, &ks[..n], sigma);
        cache.keys[slot] = key;
        cache.sigmas[slot][..n].copy_from_slice(sigma);
    }
}

/// The lexicographically smallest perfect matching of the staircase: drone `i` may take the
/// positions of rank below `ks[i]`; drone by drone, the lowest position that leaves a perfect
/// matching for the rest (Hall's condition on the staircase).
fn staircase_lex(n: usize, rank: &[u8], ks: &[u8], sigma: &mut [u8]) {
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
            if rest_feasible(n, rank, ks, by_k, i + 1, used | 1 << p) {
                chosen = Some(p);
                break;
            }
        }
        // the threshold is feasible, so some position always leaves a matching for the rest
        let p = chosen.expect("a feasible threshold has a matching");
        sigma[i] = p as u8;
        used |= 1 << p;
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

/// The best worst-drone reserve of formation `f` for one service, without the assignment;
/// `o` is the service's [`SlackOrder`] (shared by its formations).
#[inline]
pub(crate) fn best_value(
    model: &EnergyModel,
    orders: &PositionOrder,
    (f, d, t, s): (usize, usize, f64, f64),
    o: &SlackOrder,
) -> f64 {
    service(model, orders, f, d, t, s).value_from(o)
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
        rank: orders.rank(f, d),
        fd: f * model.n_directions + d,
        t,
        s,
    }
}

/// The best assignment of formation `f` for one service, written to `sigma` (one entry per
/// drone); returns its worst-drone reserve. `value` is [`best_value`] when already known;
/// `cache` remembers assignments across the services of one thread.
pub(crate) fn best_assignment(
    model: &EnergyModel,
    orders: &PositionOrder,
    (f, d, t, s): (usize, usize, f64, f64),
    value: Option<f64>,
    sigma: &mut [u8],
    cache: Option<&mut LexCache>,
) -> f64 {
    let sv = service(model, orders, f, d, t, s);
    let v = value.unwrap_or_else(|| sv.value());
    sv.lex_smallest(v, sigma, cache);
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
    sv.lex_smallest(v, sigma, None);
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
    let v = best_assignment(model, &orders, (f, d, t, s), None, &mut sigma, None);
    (sigma, v)
}

#[path = "assign_fast.rs"]
pub(crate) mod fast;

#[path = "assign_classes.rs"]
pub(crate) mod classes;

#[cfg(test)]
#[path = "assign_tests.rs"]
pub(crate) mod tests;

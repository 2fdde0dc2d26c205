//! The key of a label of the exact search: its lower bound on the cost of any completion
//! (`docs/compose.md`, "Bounds"), apart from the search that orders by it.

use super::bounds::makespan_lb;
use super::network::Composer;
use super::options::RouteObjective;
use super::search::Bounds;
#[cfg(test)]
use super::search::TargetBounds;

/// The key of a label (its lower bound), apart from the search that orders by it.
impl Composer {
    /// A lower bound of the travel time from `x` to the target through some station (s): at
    /// least the least travel time `h_t(x)`, and at least the way to the nearest station plus
    /// the least `h_t` of a station. (The exact least, one more reverse Dijkstra per target,
    /// changed no search's labels on Copenhagen: the charge itself dominates these bounds.)
    #[inline]
    pub(super) fn g_t(&self, h: &Bounds, x: usize) -> f64 {
        h.h_t[x].max(self.station_t[x] + h.g_min)
    }

    /// With rotation (`Bounds::subset_j`): whether some `k` drones (those with the least
    /// battery) lack energy to reach the target from `x` with `bat` (J above the reserves), so
    /// that every completion charges; and a lower bound of the node time over all the stops
    /// (s): those drones must take in their deficit on at most `min(k, k_max)` pads of at most
    /// `P_max`. `(false, 0)` without rotation.
    #[inline]
    pub(super) fn subset_deficit(&self, h: &Bounds, x: usize, bat: &[f64]) -> (bool, f64) {
        if h.subset_j.is_empty() {
            return (false, 0.0);
        }
        let n = self.n_drones;
        let mut b = [0.0f64; 16];
        let mut bv: Vec<f64>;
        let b: &mut [f64] = if n <= 16 {
            b[..n].copy_from_slice(bat);
            &mut b[..n]
        } else {
            bv = bat.to_vec();
            &mut bv[..]
        };
        b.sort_unstable_by(f64::total_cmp);
        // loose enough that the sums' rounding never cuts a feasible label
        let slack = 1e-9 * self.full_j.iter().sum::<f64>();
        let (mut short, mut lb, mut have) = (false, 0.0f64, 0.0);
        for k in 1..=n {
            have += b[k - 1];
            let need = h.subset_j[x * n + k - 1];
            if have + slack < need {
                short = true;
                if self.max_pads > 0 && need.is_finite() {
                    let pads = k.min(self.max_pads) as f64;
                    lb = lb.max((need - have - slack) / (pads * self.max_power_w));
                }
            }
        }
        (short, lb)
    }

    /// The A* key of a label: a lower bound on the (primary, secondary) cost of any completion
    /// to the target, or None when no completion exists (see docs/compose.md, "Bounds").
    ///
    /// If some drone cannot reach the target even on its own least-energy path
    /// (`battery_i < target_j[x][i]`), every completion charges: it must first reach a station
    /// (None if some drone cannot: `battery_i < station_j[x][i]`), arrives there with at most
    /// `battery_i - station_j[x][i]`, so each charge job is at least
    /// `J_i = (full_i - battery_i + station_j[x][i]) / P_max` and the node time at least
    /// `max(max_i J_i, sum_i J_i / k_max)`; and the travel is at least `g_t(x)`, the least travel
    /// time to the target through some station. Otherwise the bound is the least travel time
    /// `h_t(x)`. Energy: `g_e` / `h_e` likewise (charging costs no energy).
    #[inline]
    pub(super) fn lower_bound(
        &self,
        h: &Bounds,
        objective: RouteObjective,
        x: usize,
        t: f64,
        e: f64,
        bat: &[f64],
    ) -> Option<(f64, f64)> {
        let n = self.n_drones;
        let tj = &h.target_j[x * n..(x + 1) * n];
        let eps = |i: usize| 1e-9 * self.full_j[i];
        let (short, subset_lb) = self.subset_deficit(h, x, bat);
        let needs = short || (0..n).any(|i| bat[i] + eps(i) < tj[i]);
        let (bt, be) = if needs {
            let sj = &self.station_j[x * n..(x + 1) * n];
            let g_t = self.g_t(h, x);
            if (0..n).any(|i| bat[i] + eps(i) < sj[i]) || !g_t.is_finite() {
                return None;
            }
            // (1) the first charge: each job at least J_i (see above)
            let mut jobs = [0.0f64; 16];
            let mut jvec: Vec<f64>;
            let jb: &mut [f64] = if n <= 16 {
                &mut jobs[..n]
            } else {
                jvec = vec![0.0; n];
                &mut jvec[..]
            };
            // (2) all charges together: drone i must take in at least its deficit
            //     d_i = target_j - battery_i over the stops, at most P_max per pad, so the node
            //     times sum to at least max(max_i d_i, sum_i d_i / k_max) / P_max (each stop's
            //     makespan is >= its largest job and >= the sum of its jobs / its pads)
            let mut dmax = 0.0f64;
            let mut dsum = 0.0;
            for i in 0..n {
                jb[i] = ((self.full_j[i] - bat[i] + sj[i] - eps(i)).max(0.0)) / self.max_power_w;
                // target_j is cut at a full battery (INF beyond): then at least that
                let ti = tj[i].min(self.full_j[i] * (1.0 + 1e-9));
                let d = ((ti - bat[i] - eps(i)).max(0.0)) / self.max_power_w;
                dmax = dmax.max(d);
                dsum += d;
            }
            let k = self.max_pads as f64;
            let first = makespan_lb(jb, self.max_pads);
            let mut bt = g_t + first.max(dmax.max(dsum / k)).max(subset_lb);
            // (3) the stop-aware bounds: a first stop S' in reach, then at least h_S(S'); at a
            //     station, at least h_S of a full departure there (bounds.rs)
            if !h.hs.is_empty() {
                let [hn, hr, hc, hc2] = {
                    let mut cache = h.stop.borrow_mut();
                    if cache[x][0].is_nan() {
                        cache[x] = self.node_stop_bounds(h.hs, x);
                    }
                    cache[x]
                };
                if !hn.is_finite() {
                    return None;
                }
                // the label's own deficits (jb is free again: reuse it)
                for i in 0..n {
                    jb[i] = (self.full_j[i] - bat[i]).max(0.0);
                }
                let deficit: f64 = jb.iter().sum();
                let kp = self.max_pads as f64 * self.max_power_w;
                bt = bt
                    .max(hn)
                    .max(hr + first)
                    .max(hc + deficit / kp * (1.0 - 1e-10));
                if hc2.is_finite() {
                    // the ceil(n / k_max) smallest deficits
                    jb.sort_unstable_by(f64::total_cmp);
                    let c = n.div_ceil(self.max_pads.max(1));
                    let small: f64 = jb[..c].iter().sum();
                    bt = bt.max(hc2 + small / self.max_power_w * (1.0 - 1e-10));
                }
                if self.is_station(x) {
                    bt = bt.max(self.station_hs(h.hs, x));
                }
            }
            let ge = if h.g_e.is_empty() { 0.0 } else { h.g_e[x] };
            (bt, ge)
        } else {
            let mut bt = h.h_t[x];
            if !h.lag.is_empty() {
                // no completion that does not charge is faster than the Lagrangian bound, and
                // none that charges is faster than its travel through a station and first charge
                let direct = self.lagrange_bound(h.lag, x, bat);
                if direct > bt {
                    bt = direct
                        .min(self.charging_bound(self.g_t(h, x), x, bat))
                        .max(bt);
                }
            }
            (bt, if h.h_e.is_empty() { 0.0 } else { h.h_e[x] })
        };
        let w = h.weight;
        Some(match objective {
            RouteObjective::Time => (t + w * bt, e),
            RouteObjective::Energy => (e + w * be, t + bt),
        })
    }
}

/// The key of one label, for the admissibility tests (`lagrange_tests.rs`).
#[cfg(test)]
impl Composer {
    /// The key (objective time) of a label at `x` with battery `bat` (J above the reserves) at
    /// time 0, from the target's bounds `tb` without the station graph's; None: no completion.
    pub(super) fn key_at(&self, tb: &TargetBounds, x: usize, bat: &[f64]) -> Option<f64> {
        let [h_e, g_e, subset_j] = tb.rest(self);
        let h = Bounds {
            lag: &tb.lag,
            h_t: &tb.h_t,
            g_min: tb.g_min,
            h_e,
            g_e,
            target_j: &tb.target_j,
            hs: &[],
            stop: &tb.no_stops,
            weight: 1.0,
            subset_j,
        };
        self.lower_bound(&h, RouteObjective::Time, x, 0.0, 0.0, bat)
            .map(|k| k.0)
    }
}

#[cfg(test)]
impl TargetBounds {
    /// `h_t(x)`, the least travel time from `x` to the target (s), and per drone the least
    /// energy it needs to reach the target from `x` (J).
    pub(super) fn least(&self, x: usize, n: usize) -> (f64, &[f64]) {
        (self.h_t[x], &self.target_j[x * n..(x + 1) * n])
    }
}

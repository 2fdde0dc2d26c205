//! Lagrangian bounds for the trips whose fastest path does not fit the batteries
//! (`docs/compose.md`, "Lagrangian bounds").
//!
//! A completion `Q` from node `x` that does not charge must fit drone `i`'s battery:
//! `E_i(Q) <= b_i`. For any `lambda >= 0` its travel time is then
//! `T(Q) >= T(Q) + lambda (E_i(Q) - b_i) >= d(x) - lambda b_i`, with `d(x)` the least
//! `T + lambda E_i` over the paths from `x` to the target: one reverse Dijkstra per
//! `(i, lambda)`, a *lane*. The bound of a label is the best lane's. A completion that charges is
//! bounded as the search bounds those anyway (the travel through some station, `g_t`, plus its
//! first charge), so the label's key is `max(h_t, min(lagrangian, charging))`: at most each
//! completion's cost, the search stays exact.
//!
//! `h_t` alone is the fastest path's time: when that path drains a drone, every label whose
//! time plus `h_t` is below the optimum is opened, thousands on a Copenhagen trip that must
//! detour. The lanes cut most of that gap (a trip's own gap at its source: half to 95 %).

use super::bounds::makespan_lb;
use super::network::Composer;

/// The multipliers of each lane's drone, times the network's own scale (its travel time over its
/// mean drone energy, s/J): no single one is best for every trip, the best of these four closes
/// about two thirds of the gap a source sees on Copenhagen's detours.
const LAMBDA_FACTORS: [f64; 4] = [0.1, 0.2, 0.5, 1.0];

/// The drones that get lanes: those whose total energy over the flyable services is at least
/// this share of the most loaded drone's, at most `MAX_LANE_DRONES` of them (the others rarely
/// bind first).
const LANE_DRONE_SHARE: f64 = 0.9;
const MAX_LANE_DRONES: usize = 3;

impl Composer {
    /// The network's own scale (its travel time over its mean drone energy on the flyable
    /// services, s/J; 1 when it has none), and the lanes `(drone, lambda)` of the Lagrangian
    /// bounds (empty with rotation, whose drones change positions, or with no flyable service).
    pub(super) fn lagrange_lanes(&self) -> (f64, Vec<(usize, f64)>) {
        let n = self.n_drones;
        let mut total = vec![0.0f64; n];
        let mut time = 0.0f64;
        for s in (0..self.n_services).filter(|&s| self.flyable[s]) {
            time += self.time_s[s];
            for (i, t) in total.iter_mut().enumerate() {
                *t += self.drone_j[s * n + i];
            }
        }
        let mean: f64 = total.iter().sum::<f64>() / n as f64;
        if !(time > 0.0 && mean > 0.0 && mean.is_finite()) {
            return (1.0, vec![]);
        }
        let scale = time / mean;
        if self.rot.is_some() {
            return (scale, vec![]);
        }
        let most = total.iter().fold(0.0f64, |a, &b| a.max(b));
        let mut drones: Vec<usize> = (0..n)
            .filter(|&i| total[i] >= LANE_DRONE_SHARE * most)
            .collect();
        drones.sort_by(|&a, &b| total[b].total_cmp(&total[a]).then(a.cmp(&b)));
        drones.truncate(MAX_LANE_DRONES);
        drones.sort_unstable();
        let lanes = drones
            .iter()
            .flat_map(|&i| LAMBDA_FACTORS.iter().map(move |&f| (i, f * scale)))
            .collect();
        (scale, lanes)
    }

    /// The Lagrangian bound at `x` with battery `bat` (J above the reserves): the least travel
    /// time of a completion that does not charge, from the lanes `lag` of the target
    /// ([`Composer::target_lanes`]); lowered by a relative 1e-9 so that no summation order
    /// cuts a route that fits exactly. 0 where every lane is below zero, INF where none reaches.
    #[inline]
    pub(super) fn lagrange_bound(&self, lag: &[f64], x: usize, bat: &[f64]) -> f64 {
        let nl = self.lag_lanes.len();
        let mut best = 0.0f64;
        for (&dl, &(i, lam)) in lag[x * nl..(x + 1) * nl].iter().zip(&self.lag_lanes) {
            let slack = lam * bat[i];
            best = best.max((dl - slack) - 1e-9 * (dl + slack));
        }
        best
    }

    /// A lower bound of the travel and node time of a completion from `x` with battery `bat`
    /// that charges (s): it reaches a station, `g_t(x)` at least in all, and its first charge
    /// takes each drone from at most `bat_i - station_j[x][i]` to full, at most `P_max` a pad on
    /// `k_max` pads. INF when some drone cannot reach a station or no station reaches the target.
    #[inline]
    pub(super) fn charging_bound(&self, g_t: f64, x: usize, bat: &[f64]) -> f64 {
        let n = self.n_drones;
        if self.max_pads == 0 || !g_t.is_finite() {
            return f64::INFINITY;
        }
        if n > 16 {
            return g_t; // (no buffer for the jobs: the travel alone)
        }
        let sj = &self.station_j[x * n..(x + 1) * n];
        let mut jobs = [0.0f64; 16];
        for i in 0..n {
            let eps = 1e-9 * self.full_j[i];
            if bat[i] + eps < sj[i] {
                return f64::INFINITY;
            }
            jobs[i] = ((self.full_j[i] - bat[i] + sj[i] - eps).max(0.0)) / self.max_power_w;
        }
        g_t + makespan_lb(&jobs[..n], self.max_pads)
    }
}

//! Rotation in flight (issue 14): with `Assignment::Best` the swarm may reassign its drones to
//! the formation's positions before every service. This module holds what the search needs for
//! it: each service's per-position energies, the bottleneck assignment from the current battery,
//! the enumeration of every assignment, the bounds' weights (each drone's cheapest position), and
//! the canonical form of a battery vector under interchangeable drones (docs/compose.md,
//! "Rotation in flight").

use crate::assign::{best_assignment_at, PositionOrder};
use crate::energy::EnergyModel;

/// What a search may do on a service (`search.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Actions {
    /// Drone `i` flies position `i` (the paper; every search of a `Fixed` planner).
    Identity,
    /// The bottleneck assignment from the current battery (the selection's `best`, in flight).
    Bottleneck,
    /// The bottleneck assignment of each drone's margin towards the target: its battery after
    /// the service less the least energy it needs from there (`Bounds::target_j`, its cheapest
    /// position on every service), so the drone with the least margin takes the cheapest
    /// position; the plain bottleneck when that assignment does not fit.
    Lookahead,
    /// With a rotation cost: the assignment flown on arrival when it keeps every drone above
    /// its reserve (no reassignment), else the look-ahead bottleneck: reassign only when needed.
    Sticky,
    /// Every assignment (exact; branches on up to `n!` per service).
    All,
}

/// The rotation data of a [`Composer`](super::Composer) built with `Assignment::Best`.
#[derive(Debug, Clone)]
pub(super) struct Rotation {
    model: EnergyModel,
    orders: PositionOrder,
    /// Per service: its wind's direction code and wind factor `s(w)`.
    dir: Vec<u32>,
    wind_s: Vec<f64>,
    /// Safe and flyable from full batteries under some assignment (a superset of the fixed
    /// assignment's `flyable`): the services the rotating searches use.
    pub(super) flyable: Vec<bool>,
    /// Per service and drone, its energy in its cheapest position (J), services x drones: a
    /// lower bound of what it spends there under any assignment (the bounds' weights).
    pub(super) bound_j: Vec<f64>,
    /// The drones grouped by class of interchangeable drones (same base power, capacity above
    /// the reserve and reserve: same energy in every position): `perm[a..b]` for `(a, b)` in
    /// `groups`. Empty when no two drones are interchangeable.
    perm: Vec<usize>,
    groups: Vec<(usize, usize)>,
    /// `base_prefix[k]`: the sum of the `k` least base powers (W).
    base_prefix: Vec<f64>,
}

impl Rotation {
    /// `formation`, `time_s`, `safe`: the composer's per-service arrays; `wind_mps`, `wind_dir`:
    /// the network's; `full_j`, `reserve_j`: per drone (J).
    pub(super) fn new(
        model: &EnergyModel,
        formation: &[i8],
        time_s: &[f64],
        wind_mps: &[f64],
        wind_dir: &[i64],
        full_j: &[f64],
        reserve_j: &[f64],
    ) -> Rotation {
        let n = model.n_drones;
        let ns = formation.len();
        let orders = PositionOrder::new(model);
        let mut rot = Rotation {
            model: model.clone(),
            dir: wind_dir.iter().map(|&d| d as u32).collect(),
            wind_s: wind_mps.iter().map(|&w| model.wind_factor(w)).collect(),
            flyable: vec![false; ns],
            bound_j: vec![f64::NAN; ns * n],
            perm: vec![],
            groups: vec![],
            base_prefix: {
                let mut b = model.base_w.clone();
                b.sort_unstable_by(f64::total_cmp);
                let mut p = vec![0.0];
                for x in b {
                    p.push(p.last().unwrap() + x);
                }
                p
            },
            orders,
        };
        let mut sigma = vec![0u8; n];
        for (k, &f) in formation.iter().enumerate() {
            if f < 0 {
                continue;
            }
            let (f, d, t, s) = rot.service(k, time_s, f);
            let cheapest = rot.orders.get(f, d)[0] as usize;
            for i in 0..n {
                rot.bound_j[k * n + i] = rot.energy(i, cheapest, (f, d, t, s));
            }
            rot.flyable[k] =
                best_assignment_at(&rot.model, &rot.orders, (f, d, t, s), full_j, &mut sigma)
                    >= 0.0;
        }
        // classes of interchangeable drones, in order of first drone
        let mut class = vec![usize::MAX; n];
        let same = |i: usize, j: usize| {
            model.base_w[i] == model.base_w[j]
                && full_j[i] == full_j[j]
                && reserve_j[i] == reserve_j[j]
        };
        for i in 0..n {
            if class[i] != usize::MAX {
                continue;
            }
            let a = rot.perm.len();
            for (j, c) in class.iter_mut().enumerate().skip(i) {
                if *c == usize::MAX && same(i, j) {
                    *c = i;
                    rot.perm.push(j);
                }
            }
            rot.groups.push((a, rot.perm.len()));
        }
        if rot.groups.len() == n {
            rot.perm.clear();
            rot.groups.clear();
        }
        rot
    }

    /// `(formation, direction, travel time, wind factor)` of service `k` flown in `f`.
    #[inline]
    fn service(&self, k: usize, time_s: &[f64], f: i8) -> (usize, usize, f64, f64) {
        (f as usize, self.dir[k] as usize, time_s[k], self.wind_s[k])
    }

    /// Drone `i`'s energy in position `p` (J): `t (P_fr_i + s P_a[f, d, p])`, the selection's
    /// formula and operation order.
    #[inline]
    fn energy(&self, i: usize, p: usize, (f, d, t, s): (usize, usize, f64, f64)) -> f64 {
        t * (self.model.base_w[i] + s * self.model.aero(f, d)[p])
    }

    /// A lower bound of the energy any `k` drones together spend on service `s` (J), whatever the
    /// assignment: `t (the k least base powers + s(w) the k cheapest positions' powers)`. Rounded
    /// differently from the drones' own energies; the bounds that use it leave a slack.
    pub(super) fn subset_weight(
        &self,
        s: usize,
        k: usize,
        time_s: &[f64],
        formation: &[i8],
    ) -> f64 {
        let (f, d, t, w) = self.service(s, time_s, formation[s]);
        let aero = self.model.aero(f, d);
        let cheap: f64 = self.orders.get(f, d)[..k]
            .iter()
            .map(|&p| aero[p as usize])
            .sum();
        t * (self.base_prefix[k] + w * cheap)
    }

    /// The bottleneck assignment of service `k` from battery `bat` (J above the reserves):
    /// writes it to `sigma` and the battery after the service to `nb`; false when no assignment
    /// keeps every drone above its reserve.
    pub(super) fn bottleneck(
        &self,
        k: usize,
        time_s: &[f64],
        formation: &[i8],
        bat: &[f64],
        sigma: &mut [u8],
        nb: &mut [f64],
    ) -> bool {
        let sv = self.service(k, time_s, formation[k]);
        if best_assignment_at(&self.model, &self.orders, sv, bat, sigma) < 0.0 {
            return false;
        }
        self.fly(k, (time_s, formation), sigma, bat, nb);
        true
    }

    /// The bottleneck assignment of service `k` for the margins `avail` (J; any values), written
    /// to `sigma`; then the battery after the service from `bat` in `nb`. False when it does
    /// not keep every drone above its reserve.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn bottleneck_by(
        &self,
        k: usize,
        time_s: &[f64],
        formation: &[i8],
        avail: &[f64],
        bat: &[f64],
        sigma: &mut [u8],
        nb: &mut [f64],
    ) -> bool {
        let sv = self.service(k, time_s, formation[k]);
        best_assignment_at(&self.model, &self.orders, sv, avail, sigma);
        self.fly(k, (time_s, formation), sigma, bat, nb)
    }

    /// The battery after service `k` flown with `sigma` from `bat`, in `nb`; false when a drone
    /// falls below its reserve.
    pub(super) fn fly(
        &self,
        k: usize,
        (time_s, formation): (&[f64], &[i8]),
        sigma: &[u8],
        bat: &[f64],
        nb: &mut [f64],
    ) -> bool {
        let sv = self.service(k, time_s, formation[k]);
        let mut ok = true;
        for i in 0..bat.len() {
            let e = self.energy(i, sigma[i] as usize, sv);
            ok &= e <= bat[i];
            nb[i] = bat[i] - e;
        }
        ok
    }

    /// Whether some drones are interchangeable (the dominance test then compares canonical
    /// battery vectors, see [`Rotation::canon`]).
    pub(super) fn has_alike(&self) -> bool {
        !self.groups.is_empty()
    }

    /// Every assignment of service `k` that keeps each drone above its reserve from `bat`; with
    /// `distinct`, once per distinct outcome of positions of equal power (positions with the same
    /// aerodynamic power are the same to every drone on this service; not with a rotation cost,
    /// where which one a drone flies decides whether the next service needs a reassignment):
    /// `out` gets `(sigma, battery after)` pairs, flat (`n` entries each).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn all(
        &self,
        k: usize,
        time_s: &[f64],
        formation: &[i8],
        bat: &[f64],
        distinct: bool,
        sigmas: &mut Vec<u8>,
        out: &mut Vec<f64>,
    ) {
        sigmas.clear();
        out.clear();
        let n = bat.len();
        let sv = self.service(k, time_s, formation[k]);
        let aero = self.model.aero(sv.0, sv.1);
        // e[i * n + p]
        let e: Vec<f64> = (0..n * n).map(|x| self.energy(x / n, x % n, sv)).collect();
        let mut sigma = vec![0u8; n];
        #[allow(clippy::too_many_arguments)]
        fn dfs(
            i: usize,
            n: usize,
            e: &[f64],
            aero: &[f64],
            (bat, distinct): (&[f64], bool),
            used: u64,
            sigma: &mut [u8],
            sigmas: &mut Vec<u8>,
            out: &mut Vec<f64>,
        ) {
            if i == n {
                sigmas.extend_from_slice(sigma);
                out.extend((0..n).map(|j| bat[j] - e[j * n + sigma[j] as usize]));
                return;
            }
            for p in 0..n {
                if used >> p & 1 == 1 || e[i * n + p] > bat[i] {
                    continue;
                }
                // only the first free position of each power (equal columns give equal outcomes)
                if distinct && (0..p).any(|q| used >> q & 1 == 0 && aero[q] == aero[p]) {
                    continue;
                }
                sigma[i] = p as u8;
                dfs(
                    i + 1,
                    n,
                    e,
                    aero,
                    (bat, distinct),
                    used | 1 << p,
                    sigma,
                    sigmas,
                    out,
                );
            }
        }
        dfs(0, n, &e, aero, (bat, distinct), 0, &mut sigma, sigmas, out);
    }

    /// The battery vector in canonical form for the dominance test: within each class of
    /// interchangeable drones the batteries sorted ascending (so two states that differ by a
    /// relabelling of alike drones are the same state, and componentwise `>=` of canonical
    /// forms is exactly "some relabelling is `>=`"); `bat` itself when no two drones are alike.
    pub(super) fn canon<'a>(&self, bat: &'a [f64], out: &'a mut Vec<f64>) -> &'a [f64] {
        if self.groups.is_empty() {
            return bat;
        }
        out.clear();
        out.extend(self.perm.iter().map(|&i| bat[i]));
        for &(a, b) in &self.groups {
            out[a..b].sort_unstable_by(f64::total_cmp);
        }
        out
    }
}

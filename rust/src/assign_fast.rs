//! The bottleneck assignment for a swarm of exactly `K` drones (`K <= 8`), the selection's hot
//! path (issue 14, "Speed"). The same answers as [`super::Service`], bit for bit (tested): the
//! same candidate, the same quick proof and the same lexicographically smallest assignment, with
//! every loop of fixed length so that the compiler unrolls it and nothing branches on the data
//! except the rare fallbacks (a rounding corner, a cache miss).

// fixed-length indexed loops over drones and positions: the unrolled hot path
#![allow(clippy::needless_range_loop)]

use super::classes::AssignClasses;
use super::{staircase_lex, LexCache, PositionOrder, LEX_MAX_DRONES};
use crate::energy::EnergyModel;

/// One (formation, direction) of a `K`-drone swarm: the positions' aerodynamic powers (W), their
/// order by power (cheapest first) and each position's place in that order.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Positions<const K: usize> {
    aero: [f64; K],
    order: [u8; K],
    rank: [u8; K],
}

/// A `K`-drone swarm's arrays, copied out of the model once per run of services.
pub(crate) struct Swarm<const K: usize> {
    /// Energy above the reserve (J) and base power `P_fr` (W), per drone.
    avail: [f64; K],
    base: [f64; K],
    /// `1 / available_i` (1/J), as the model holds it.
    inv_avail: [f64; K],
    /// Per `f * n_directions + d`.
    positions: Vec<Positions<K>>,
    /// The slack order as a function of the travel time: `slack_i(t) = available_i - t P_fr_i`
    /// are lines, so their order changes only where two cross. `breaks` holds those times
    /// ascending (padded with infinity), `orders[j]` the order after the `j`-th one.
    breaks: [f64; MAX_BREAKS],
    orders: Vec<([u8; K], [u8; K])>,
    /// The per wind class answers (paper scaling only).
    classes: Option<AssignClasses<K>>,
}

/// Most crossing times of 8 lines.
const MAX_BREAKS: usize = LEX_MAX_DRONES * (LEX_MAX_DRONES - 1) / 2;

impl<const K: usize> Swarm<K> {
    /// `None` unless the model has exactly `K` drones.
    pub(crate) fn new(model: &EnergyModel, orders: &PositionOrder) -> Option<Swarm<K>> {
        if model.n_drones != K || K > LEX_MAX_DRONES {
            return None;
        }
        let arr = |v: &[f64]| -> [f64; K] { v.try_into().expect("K drones") };
        let bytes = |v: &[u8]| -> [u8; K] { v.try_into().expect("K drones") };
        let nd = model.n_directions;
        let positions = (0..model.n_formations * nd)
            .map(|k| Positions {
                aero: arr(&model.aero_w[k * K..(k + 1) * K]),
                order: bytes(orders.get(k / nd, k % nd)),
                rank: bytes(orders.rank(k / nd, k % nd)),
            })
            .collect();
        let (avail, base) = (arr(&model.available_j), arr(&model.base_w));
        let mut cross: Vec<f64> = vec![];
        for i in 0..K {
            for j in 0..i {
                let t = (avail[i] - avail[j]) / (base[i] - base[j]);
                if t.is_finite() && t > 0.0 {
                    cross.push(t);
                }
            }
        }
        cross.sort_by(f64::total_cmp);
        cross.dedup();
        let mut breaks = [f64::INFINITY; MAX_BREAKS];
        breaks[..cross.len()].copy_from_slice(&cross);
        // each interval's order, computed inside it (any order gives the same answers, see
        // `value`; the right one saves the fallback)
        let inside = |j: usize| -> f64 {
            match (j.checked_sub(1).map(|k| cross[k]), cross.get(j)) {
                (None, Some(&b)) => b / 2.0,
                (None, None) => 1.0,
                (Some(a), Some(&b)) => a + (b - a) / 2.0,
                (Some(a), None) => a * 2.0 + 1.0,
            }
        };
        let mut sw = Swarm {
            avail,
            base,
            inv_avail: arr(&model.inv_available),
            positions,
            breaks,
            orders: vec![],
            classes: AssignClasses::new(model),
        };
        sw.orders = (0..=cross.len())
            .map(|j| sw.slack_order_at(inside(j)))
            .collect();
        Some(sw)
    }

    /// The per wind class answers, under the paper's scaling.
    #[inline(always)]
    pub(crate) fn classes(&self) -> Option<&AssignClasses<K>> {
        self.classes.as_ref()
    }

    /// The drones by slack ascending and each drone's place ([`super::SlackOrder`]), looked up
    /// by the travel time `t` (s). Near a crossing it may differ from the order of the computed
    /// slacks; the answers do not depend on it. Services' times rarely pass a crossing, so the
    /// scan's branch is predicted.
    #[inline(always)]
    pub(crate) fn slack_order(&self, t: f64) -> &([u8; K], [u8; K]) {
        let mut j = 0usize;
        while t > self.breaks[j] {
            j += 1;
        }
        &self.orders[j]
    }

    /// The drones by slack at `t`, computed (ties by index): [`super::SlackOrder`].
    fn slack_order_at(&self, t: f64) -> ([u8; K], [u8; K]) {
        let o = super::SlackOrder::new(&self.avail, &self.base, t);
        let k = |v: &[u8]| -> [u8; K] { v[..K].try_into().expect("K drones") };
        (k(&o.drones), k(&o.place))
    }

    /// Every reserve `R[i][p] = available_i - t * (P_fr_i + s * P_a[p])` (J) of formation and
    /// direction `fd`, with the operations of [`Service::r`](super::Service::r). Padded to 8
    /// positions so that the loops run on whole vectors: a padded position has an infinite power,
    /// so its `R` is `-inf` (or NaN when `t = 0`) and it never passes a `>=` test.
    #[inline(always)]
    pub(crate) fn reserves(&self, fd: usize, t: f64, s: f64) -> Reserves<K> {
        let pos = &self.positions[fd];
        let mut sa = [f64::INFINITY; LEX_MAX_DRONES];
        for p in 0..K {
            sa[p] = s * pos.aero[p];
        }
        let mut r = [[0f64; LEX_MAX_DRONES]; K];
        for i in 0..K {
            for p in 0..LEX_MAX_DRONES {
                r[i][p] = self.avail[i] - t * (self.base[i] + sa[p]);
            }
        }
        Reserves { fd, r }
    }

    /// An upper bound of the best value: every drone in the cheapest position.
    #[inline(always)]
    pub(crate) fn value_bound(&self, m: &Reserves<K>) -> f64 {
        let p = self.positions[m.fd].order[0] as usize;
        let mut b = f64::INFINITY;
        for row in &m.r {
            b = b.min(row[p]);
        }
        b
    }

    /// The best worst-drone reserve ([`Service::value_from`](super::Service::value_from)): the
    /// candidate's minimum, its quick proof, and the exact fallback.
    #[inline(always)]
    pub(crate) fn value(
        &self,
        model: &EnergyModel,
        orders: &PositionOrder,
        (t, s): (f64, f64),
        m: &Reserves<K>,
        (drones, place): &([u8; K], [u8; K]),
    ) -> f64 {
        let pos = &self.positions[m.fd];
        let mut v0 = f64::INFINITY;
        let mut q_star = 0;
        for q in 0..K {
            let r = m.r[drones[q] as usize][pos.order[q] as usize];
            // branch-free: which place is the minimum changes from service to service
            let mask = ((r < v0) as usize).wrapping_neg();
            q_star = (q & mask) | (q_star & !mask);
            v0 = v0.min(r);
        }
        let p_star = pos.order[q_star] as usize;
        let mut proven = true;
        for j in 0..K {
            proven &= (place[j] as usize > q_star) | (m.r[j][p_star] <= v0);
        }
        if proven {
            v0
        } else {
            let nd = model.n_directions;
            super::service(model, orders, m.fd / nd, m.fd % nd, t, s).value_exact(v0)
        }
    }

    /// The lexicographically smallest assignment with every `R >= v` into `sigma`
    /// ([`Service::lex_smallest`](super::Service::lex_smallest), with its cache).
    #[inline(always)]
    pub(crate) fn lex_smallest(
        &self,
        m: &Reserves<K>,
        v: f64,
        sigma: &mut [u8],
        cache: &mut LexCache,
    ) {
        let pos = &self.positions[m.fd];
        let Some(ks) = self.counts(m, v, sigma) else {
            return;
        };
        let packed = ks.iter().fold(0u64, |acc, &k| acc << 4 | u64::from(k));
        let key = (m.fd as u64) << 32 | packed;
        let slot = LexCache::slot(key);
        if cache.keys[slot] == key {
            sigma.copy_from_slice(&cache.sigmas[slot][..K]);
            return;
        }
        staircase_lex(K, &pos.rank, &ks, sigma);
        cache.keys[slot] = key;
        cache.sigmas[slot][..K].copy_from_slice(sigma);
    }
}

impl<const K: usize> Swarm<K> {
    /// [`check_assigned`](super::check_assigned) under `sigma`, bit for bit: `(all drones fit,
    /// max_i E_i / available_i, min_i (available_i - E_i))`; the per-drone energies (J) go to
    /// `row` when given.
    #[inline(always)]
    pub(crate) fn check(
        &self,
        m: &Reserves<K>,
        (t, s): (f64, f64),
        sigma: &[u8],
        row: Option<&mut [f64]>,
    ) -> (bool, f64, f64) {
        let pos = &self.positions[m.fd];
        let mut e = [0f64; K];
        let mut ok = true;
        let mut worst = f64::NEG_INFINITY;
        let mut min_res = f64::INFINITY;
        for i in 0..K {
            let p = sigma[i] as usize;
            e[i] = t * (self.base[i] + s * pos.aero[p]);
            ok &= e[i] <= self.avail[i];
            worst = worst.max(e[i] * self.inv_avail[i]);
            // the matrix holds `available_i - E_i`, computed the same way
            min_res = min_res.min(m.r[i][p]);
        }
        if let Some(row) = row {
            row.copy_from_slice(&e);
        }
        (ok, worst, min_res)
    }
}

impl<const K: usize> Reserves<K> {
    /// Drone `i`'s reserve in position `p` (J).
    #[inline(always)]
    pub(crate) fn at(&self, i: usize, p: usize) -> f64 {
        self.r[i][p]
    }
}

impl<const K: usize> Swarm<K> {
    /// The staircase counts `k_i = #{p : R[i][p] >= v}`; `None` (with the identity written to
    /// `sigma`) when the identity qualifies.
    #[inline(always)]
    fn counts(&self, m: &Reserves<K>, v: f64, sigma: &mut [u8]) -> Option<[u8; K]> {
        let pos = &self.positions[m.fd];
        let mut ks = [0u8; K];
        let mut identity = true;
        for i in 0..K {
            let mut c = 0u8;
            for &x in &m.r[i] {
                c += (x >= v) as u8;
            }
            ks[i] = c;
            identity &= pos.rank[i] < c;
        }
        if identity {
            for (i, p) in sigma.iter_mut().enumerate() {
                *p = i as u8;
            }
            return None;
        }
        Some(ks)
    }

    /// [`Self::lex_smallest`] without a cache.
    pub(crate) fn lex_smallest_uncached(&self, m: &Reserves<K>, v: f64, sigma: &mut [u8]) {
        if let Some(ks) = self.counts(m, v, sigma) {
            staircase_lex(K, &self.positions[m.fd].rank, &ks, sigma);
        }
    }
}

/// One service's reserves in one formation ([`Swarm::reserves`]).
pub(crate) struct Reserves<const K: usize> {
    fd: usize,
    /// `r[i][p]`: drone `i`'s reserve in position `p` (J); positions `K..8` are padding.
    r: [[f64; LEX_MAX_DRONES]; K],
}

/// The fast path for the model's swarm size, when there is one.
pub(crate) enum Fast {
    K2(Swarm<2>),
    K3(Swarm<3>),
    K4(Swarm<4>),
    K5(Swarm<5>),
    K6(Swarm<6>),
    K7(Swarm<7>),
    K8(Swarm<8>),
    /// One drone, or more than 8: the general [`Service`](super::Service) path.
    General,
}

impl Fast {
    pub(crate) fn new(model: &EnergyModel, orders: &PositionOrder) -> Fast {
        let (m, o) = (model, orders);
        match model.n_drones {
            2 => Swarm::new(m, o).map(Fast::K2),
            3 => Swarm::new(m, o).map(Fast::K3),
            4 => Swarm::new(m, o).map(Fast::K4),
            5 => Swarm::new(m, o).map(Fast::K5),
            6 => Swarm::new(m, o).map(Fast::K6),
            7 => Swarm::new(m, o).map(Fast::K7),
            8 => Swarm::new(m, o).map(Fast::K8),
            _ => None,
        }
        .unwrap_or(Fast::General)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{random_model, random_service};
    use super::*;
    use crate::testutil::Rng;

    /// Bit for bit the general [`Service`](super::Service) path, on random swarms of every size it covers.
    #[test]
    fn equals_the_general_path() {
        fn check<const K: usize>(rng: &mut Rng) -> usize {
            let mut non_identity = 0;
            for _ in 0..40 {
                let m = random_model(rng, K);
                let orders = PositionOrder::new(&m);
                let sw = Swarm::<K>::new(&m, &orders).unwrap();
                let mut cache = LexCache::new();
                for _ in 0..50 {
                    let (f, d, t, s) = random_service(rng, &m);
                    let fd = f * m.n_directions + d;
                    let sv = super::super::service(&m, &orders, f, d, t, s);
                    let want_v = sv.value();
                    let res = sw.reserves(fd, t, s);
                    let v = sw.value(&m, &orders, (t, s), &res, sw.slack_order(t));
                    let exact = sw.slack_order_at(t);
                    let v2 = sw.value(&m, &orders, (t, s), &res, &exact);
                    assert_eq!(v.to_bits(), v2.to_bits(), "K={K} value by either order");
                    // and by the reverse order (the proof fails; the exact fallback answers)
                    let mut rev = exact;
                    rev.0.reverse();
                    for (q, &i) in rev.0.iter().enumerate() {
                        rev.1[i as usize] = q as u8;
                    }
                    let v3 = sw.value(&m, &orders, (t, s), &res, &rev);
                    assert_eq!(
                        v.to_bits(),
                        v3.to_bits(),
                        "K={K} value by the reverse order"
                    );
                    assert_eq!(v.to_bits(), want_v.to_bits(), "K={K} value");
                    let bound = sw.value_bound(&res);
                    assert!(v <= bound, "K={K} bound");
                    let mut want = [0u8; K];
                    sv.lex_smallest(v, &mut want, None);
                    // twice: the second answer comes from the cache
                    for _ in 0..2 {
                        let mut got = [0u8; K];
                        sw.lex_smallest(&res, v, &mut got, &mut cache);
                        assert_eq!(got, want, "K={K} sigma");
                    }
                    non_identity += want.iter().enumerate().any(|(i, &p)| p as usize != i) as usize;
                }
            }
            non_identity
        }
        let mut rng = Rng(0xA55A_1234);
        let moved = check::<2>(&mut rng)
            + check::<3>(&mut rng)
            + check::<4>(&mut rng)
            + check::<5>(&mut rng)
            + check::<6>(&mut rng)
            + check::<7>(&mut rng)
            + check::<8>(&mut rng);
        // the comparison covers assignments that are not the identity
        assert!(moved > 100, "only {moved} services moved a drone");
        let m = random_model(&mut rng, 5);
        assert!(Swarm::<4>::new(&m, &PositionOrder::new(&m)).is_none());
        assert!(matches!(
            Fast::new(&m, &PositionOrder::new(&m)),
            Fast::K5(_)
        ));
        let m = random_model(&mut rng, 9);
        assert!(matches!(
            Fast::new(&m, &PositionOrder::new(&m)),
            Fast::General
        ));
    }
}

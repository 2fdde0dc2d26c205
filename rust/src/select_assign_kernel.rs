//! The per-service loop of the selection with `assignment="best"` (a submodule of
//! `select::assigned`), block-wise as the fixed kernel ([`crate::select`]'s `kernel`): the
//! inputs of a block of [`BLOCK`] services are read once and checked into local arrays, the
//! travel times and Beaufort classes are computed in loops the compiler vectorises, each service
//! is evaluated into local arrays, and each output is written with one loop.
//!
//! Per service, under the paper's scaling with a `K`-drone swarm (`K <= 8`), the answer is
//! looked up in the per-class proven ranges ([`AssignClasses`]); outside a proven range, or on
//! another swarm or scaling, the `K`-drone path or the general one computes it. Every path gives
//! the general one's outputs bit for bit (tested: `fast_paths_equal_the_general_path`).

use std::mem::MaybeUninit;

use super::super::kernel::{put, read_block, Block, BLOCK, READ_ONCE};
use super::super::{best_formation, formation_for, Bad, Objective, Services};
use crate::assign::classes::{AssignClasses, Solved};
use crate::assign::fast::{Fast, Swarm};
use crate::assign::{self, LexCache, PositionOrder};
use crate::classes::ClassTable;
use crate::energy::EnergyModel;
use crate::formation::MAX_DRONES;
use crate::wind::{self, UNSAFE_WIND_MPS};

/// Output slices for one contiguous run of services: the selection's (`base`, each None when
/// not asked for; its `identity` is not used here) and the assignment rows (services x drones).
/// The slices may be uninitialised: the kernel only writes them, every entry of each.
pub(super) struct Out<'a> {
    pub(super) base: super::super::Out<'a>,
    pub(super) assignment: Option<&'a mut [MaybeUninit<i8>]>,
}

/// The formation under `Reserve` with the best assignment: first argmax of the best-assignment
/// reserve, skipping formations whose bound cannot beat the best so far. Returns it and its value.
#[inline]
fn best_formation_assigned(
    model: &EnergyModel,
    orders: &PositionOrder,
    d: usize,
    t: f64,
    s: f64,
) -> (usize, f64) {
    let drones = assign::SlackOrder::new(&model.available_j, &model.base_w, t);
    let drones = &drones;
    let mut best = 0;
    let mut best_v = assign::best_value(model, orders, (0, d, t, s), drones);
    for f in 1..model.n_formations {
        if assign::value_bound(model, orders, f, d, t, s) <= best_v {
            continue;
        }
        let v = assign::best_value(model, orders, (f, d, t, s), drones);
        if v > best_v {
            best = f;
            best_v = v;
        }
    }
    (best, best_v)
}

/// [`best_formation_assigned`] on the `K`-drone fast path (the same answer, bit for bit).
#[inline(always)]
fn best_formation_fast<const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    sw: &Swarm<K>,
    (d, t, s): (usize, f64, f64),
) -> (usize, f64) {
    let o = sw.slack_order(t);
    let nd = model.n_directions;
    let mut best = 0;
    let mut best_v = sw.value(model, orders, (t, s), &sw.reserves(d, t, s), o);
    for f in 1..model.n_formations {
        let m = sw.reserves(f * nd + d, t, s);
        if sw.value_bound(&m) <= best_v {
            continue;
        }
        let v = sw.value(model, orders, (t, s), &m, o);
        if v > best_v {
            best = f;
            best_v = v;
        }
    }
    (best, best_v)
}

/// [`best_formation_assigned`] from the class answers: `None` unless every formation's `t` is
/// in a proven range.
#[inline(always)]
fn best_formation_classes<'c, const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    sw: &Swarm<K>,
    ct: &'c AssignClasses<K>,
    (b, d, t): (usize, usize, f64),
) -> Option<(usize, &'c Solved<K>)> {
    let mut best = ct.answer(model, orders, sw, (b, d, 0, t))?;
    let (mut best_f, mut best_v) = (0, best.value(t));
    for f in 1..model.n_formations {
        let a = ct.answer(model, orders, sw, (b, d, f, t))?;
        let v = a.value(t);
        if v > best_v {
            (best, best_f, best_v) = (a, f, v);
        }
    }
    Some((best_f, best))
}

/// [`run_chunk_k`] compiled for AVX2 too (chosen at run time, as the fixed kernel does). No FMA
/// is enabled, so every result is bit for bit the baseline one.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_chunk_avx2<const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    fast: Option<&Swarm<K>>,
    s: &Services,
    start: usize,
    choice: (Option<usize>, Objective),
    out: Out,
) -> Option<Bad> {
    run_chunk_k(model, orders, fast, s, start, choice, out)
}

/// [`run_chunk_k`] on the model's fast path.
pub(super) fn run_chunk(
    model: &EnergyModel,
    orders: &PositionOrder,
    fast: &Fast,
    s: &Services,
    start: usize,
    choice: (Option<usize>, Objective),
    out: Out,
) -> Option<Bad> {
    let (m, o) = (model, orders);
    macro_rules! by_size {
        ($run:ident) => {
            match fast {
                Fast::K2(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K3(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K4(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K5(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K6(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K7(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::K8(sw) => $run(m, o, Some(sw), s, start, choice, out),
                Fast::General => $run::<0>(m, o, None, s, start, choice, out),
            }
        };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { by_size!(run_chunk_avx2) };
    }
    by_size!(run_chunk_k)
}

/// What one run of services shares: the model, its position orders, the `K`-drone path and
/// the class tables (paper scaling), and Fixed's formation with the objective.
struct Ctx<'a, const K: usize> {
    model: &'a EnergyModel,
    orders: &'a PositionOrder,
    fast: Option<&'a Swarm<K>>,
    classes: Option<(&'a Swarm<K>, &'a AssignClasses<K>)>,
    tab: Option<&'a ClassTable>,
    fixed: Option<usize>,
    objective: Objective,
}

impl<const K: usize> Ctx<'_, K> {
    /// A safe service of Beaufort class `b`, direction `d`, travel time `t` (s) and wind
    /// factor `sf`: its formation, and `(all drones fit, worst fraction, worst reserve (J))`;
    /// the assignment goes to `sigma`, the per-drone energies (J) to `row` when given.
    #[inline(always)]
    fn evaluate(
        &self,
        (b, d, t, sf): (usize, usize, f64, f64),
        sigma: &mut [u8],
        cache: &mut LexCache,
        row: Option<&mut [f64]>,
    ) -> (usize, (bool, f64, f64)) {
        let (model, orders) = (self.model, self.orders);
        // the per-class answer, when the service's t is in a proven range
        if let Some((sw, ct)) = self.classes {
            let hit = match (self.fixed, self.objective) {
                (Some(f), _) => ct.answer(model, orders, sw, (b, d, f, t)).map(|a| (f, a)),
                (None, Objective::Energy) => {
                    // the fixed kernel's formation: its class table's, when proven for t
                    let k = self.tab.map_or(0, |tab| tab.class_of(b, d));
                    let f = formation_for(model, self.tab, None, self.objective, (k, d), t, sf);
                    ct.answer(model, orders, sw, (b, d, f, t)).map(|a| (f, a))
                }
                (None, Objective::Reserve) => {
                    best_formation_classes(model, orders, sw, ct, (b, d, t))
                }
            };
            if let Some((f, a)) = hit {
                sigma[..K].copy_from_slice(&a.sigma);
                return (f, a.check(model, t, row));
            }
        }
        let (f, value) = match (self.fixed, self.objective) {
            (Some(f), _) => (f, None),
            (None, Objective::Energy) => (best_formation(model, Objective::Energy, d, t, sf), None),
            (None, Objective::Reserve) => {
                let (f, v) = match self.fast {
                    Some(sw) => best_formation_fast(model, orders, sw, (d, t, sf)),
                    None => best_formation_assigned(model, orders, d, t, sf),
                };
                (f, Some(v))
            }
        };
        let checked = match self.fast {
            Some(sw) => {
                let m = sw.reserves(f * model.n_directions + d, t, sf);
                let v = value
                    .unwrap_or_else(|| sw.value(model, orders, (t, sf), &m, sw.slack_order(t)));
                sw.lex_smallest(&m, v, sigma, cache);
                sw.check(&m, (t, sf), sigma, row)
            }
            None => {
                assign::best_assignment(model, orders, (f, d, t, sf), value, sigma, Some(cache));
                assign::check_assigned(model, (f, d, t, sf), sigma, row)
            }
        };
        (f, checked)
    }
}

/// The per-service loop with the best assignment; the inputs are read once and checked, as in
/// the fixed kernel. `fast` is the `K`-drone path (`None`: the general one).
#[inline(always)]
fn run_chunk_k<const K: usize>(
    model: &EnergyModel,
    orders: &PositionOrder,
    fast: Option<&Swarm<K>>,
    s: &Services,
    start: usize,
    (fixed, objective): (Option<usize>, Objective),
    mut out: Out,
) -> Option<Bad> {
    let n = model.n_drones;
    let nd = model.n_directions as i64;
    let speed = model.speed_mps;
    let tab = model.class_table();
    let cx = Ctx {
        model,
        orders,
        fast,
        classes: fast.and_then(|sw| sw.classes().map(|ct| (sw, ct))),
        tab,
        fixed,
        objective,
    };
    let mut drone = out.base.drone_energy_j.take();
    let mut bad = None;
    let mut cache = LexCache::new();
    let mut row_e = [0f64; MAX_DRONES];
    let (mut l, mut w, mut dc) = ([0.0f64; BLOCK], [0.0f64; BLOCK], [0i64; BLOCK]);
    let (mut t, mut beau) = ([0.0f64; BLOCK], [0usize; BLOCK]);
    let mut o = Block::new();
    let mut asg = [0u8; BLOCK * MAX_DRONES];
    let mut j0 = 0;
    while j0 < out.base.len {
        let m = BLOCK.min(out.base.len - j0);
        read_block::<READ_ONCE>(s, start + j0, m, nd, (&mut l, &mut w, &mut dc), &mut bad);
        // vectorised: the travel times (s) and the Beaufort classes
        for q in 0..BLOCK {
            t[q] = l[q] / speed;
            beau[q] = wind::beaufort(w[q]) as usize;
        }
        for q in 0..m {
            let (wq, tq) = (w[q], t[q]);
            let sigma = &mut asg[q * n..(q + 1) * n];
            if wq >= UNSAFE_WIND_MPS {
                o.set_unsafe(q);
                sigma.fill(u8::MAX); // -1 as i8
                if drone.is_some() {
                    row_e[..n].fill(f64::NAN);
                    put(&mut drone, (j0 + q) * n, &row_e[..n]);
                }
                continue;
            }
            let (b, d) = (beau[q], dc[q] as usize);
            // with the class table (paper scaling), the service's class factor and powers are
            // looked up: the same values, computed once per class (see crate::classes)
            let sf = match tab {
                Some(_) => model.paper_factor[b],
                None => model.wind_factor(wq),
            };
            let row = drone.is_some().then_some(&mut row_e[..n]);
            let (f, checked) = cx.evaluate((b, d, tq, sf), sigma, &mut cache, row);
            if drone.is_some() {
                put(&mut drone, (j0 + q) * n, &row_e[..n]);
            }
            o.set_check(q, checked);
            o.formation[q] = f as i8;
            o.energy_j[q] = match tab {
                Some(tab) => tq * tab.power(tab.class_of(b, d), f),
                None => model.swarm_energy(f, d, tq, sf),
            };
        }
        o.write(&mut out.base, j0, m);
        if let Some(rows) = out.assignment.as_deref_mut() {
            for (slot, &p) in rows[j0 * n..(j0 + m) * n].iter_mut().zip(&asg[..m * n]) {
                slot.write(p as i8);
            }
        }
        j0 += m;
    }
    bad
}

//! The per-service loop of the selection (a submodule of `select`).
//!
//! Services are processed in blocks of [`BLOCK`]: the inputs of a block are read (each value
//! once) and checked into local arrays, the travel times and Beaufort classes are computed in
//! loops the compiler vectorises, each service is then evaluated into local arrays, and every
//! output asked for is written with one loop per output. The arithmetic of each service is the
//! same operations in the same order as [`EnergyModel::swarm_energy`] and
//! [`EnergyModel::check`], so the values are bit for bit those of the plain loop and of the
//! Python reference.

use std::mem::MaybeUninit;

use super::{formation_for, valid, Bad, Objective, Out, Services};
use super::{REASON_BATTERY, REASON_OK, REASON_UNSAFE_WIND};
use crate::classes::ClassTable;
use crate::energy::EnergyModel;
use crate::shared::read_into;
use crate::wind::{self, UNSAFE_WIND_MPS};

/// Services per block.
pub(super) const BLOCK: usize = 64;

/// Inputs read once (volatile) and checked: the production kernel.
pub(super) const READ_ONCE: u8 = 0;
/// Checked, plain loads (timing probe only).
#[cfg(test)]
pub(super) const READ_PLAIN: u8 = 1;
/// Unchecked plain loads, the former kernel (timing probe only: it trusts a prior validation).
pub(super) const READ_UNCHECKED: u8 = 2;

/// One block's outputs, held locally until each is written with one loop ([`Block::write`]).
pub(super) struct Block {
    pub(super) selected: [bool; BLOCK],
    pub(super) formation: [i8; BLOCK],
    pub(super) reason: [u8; BLOCK],
    pub(super) energy_j: [f64; BLOCK],
    pub(super) worst_fraction: [f64; BLOCK],
    pub(super) min_reserve_j: [f64; BLOCK],
}

impl Block {
    pub(super) fn new() -> Block {
        Block {
            selected: [false; BLOCK],
            formation: [0; BLOCK],
            reason: [0; BLOCK],
            energy_j: [0.0; BLOCK],
            worst_fraction: [0.0; BLOCK],
            min_reserve_j: [0.0; BLOCK],
        }
    }

    /// Service `q` has unsafe wind: not selected, no formation, NaN values.
    #[inline(always)]
    pub(super) fn set_unsafe(&mut self, q: usize) {
        (self.selected[q], self.formation[q], self.energy_j[q]) = (false, -1, f64::NAN);
        self.reason[q] = REASON_UNSAFE_WIND;
        (self.worst_fraction[q], self.min_reserve_j[q]) = (f64::NAN, f64::NAN);
    }

    /// Service `q`'s battery check: `(all drones fit, worst fraction, worst reserve (J))`.
    #[inline(always)]
    pub(super) fn set_check(&mut self, q: usize, (ok, worst, res): (bool, f64, f64)) {
        self.selected[q] = ok;
        self.reason[q] = if ok { REASON_OK } else { REASON_BATTERY };
        (self.worst_fraction[q], self.min_reserve_j[q]) = (worst, res);
    }

    /// The first `m` services' outputs asked for in `out`, from its entry `j0` on.
    #[inline(always)]
    pub(super) fn write(&self, out: &mut Out, j0: usize, m: usize) {
        put(&mut out.selected, j0, &self.selected[..m]);
        put(&mut out.formation, j0, &self.formation[..m]);
        put(&mut out.energy_j, j0, &self.energy_j[..m]);
        put(&mut out.reason, j0, &self.reason[..m]);
        put(&mut out.worst_fraction, j0, &self.worst_fraction[..m]);
        put(&mut out.min_reserve_j, j0, &self.min_reserve_j[..m]);
    }
}

/// `o[from..from + v.len()] = v` when the output is asked for.
#[inline(always)]
pub(super) fn put<T: Copy>(o: &mut Option<&mut [MaybeUninit<T>]>, from: usize, v: &[T]) {
    if let Some(o) = o {
        for (slot, &x) in o[from..from + v.len()].iter_mut().zip(v) {
            slot.write(x);
        }
    }
}

/// Reads services `from..from + m` (`m <= BLOCK`) into the block's arrays, each value once
/// (`READ`), and checks them: the first bad service is recorded in `bad` (when none is yet) and
/// replaced by a harmless one, so that no loop indexes with an unchecked code (the output is
/// discarded when `bad` is set).
#[inline(always)]
pub(super) fn read_block<const READ: u8>(
    s: &Services,
    from: usize,
    m: usize,
    nd: i64,
    (l, w, dc): (&mut [f64; BLOCK], &mut [f64; BLOCK], &mut [i64; BLOCK]),
    bad: &mut Option<Bad>,
) {
    if READ == READ_ONCE {
        read_into(s.length_m, from, &mut l[..m]);
        read_into(s.wind_mps, from, &mut w[..m]);
        read_into(s.wind_dir, from, &mut dc[..m]);
    } else {
        for q in 0..m {
            let k = from + q;
            (l[q], w[q], dc[q]) = (s.length_m[k], s.wind_mps[k], s.wind_dir[k]);
        }
    }
    if READ == READ_UNCHECKED {
        return;
    }
    let mut all_ok = true;
    for q in 0..m {
        all_ok &= valid(l[q], w[q], dc[q], nd);
    }
    if !all_ok {
        for q in 0..m {
            if !valid(l[q], w[q], dc[q], nd) {
                if bad.is_none() {
                    *bad = Some(Bad {
                        index: from + q,
                        length_m: l[q],
                        wind_mps: w[q],
                        wind_dir: dc[q],
                    });
                }
                (l[q], w[q], dc[q]) = (0.0, 0.0, 0);
            }
        }
    }
}

/// The per-service loop over `out`'s services from `start`. Each input value is read once,
/// checked, and only that value is used: the first bad service is returned (the output is then
/// discarded).
///
/// `READ` is how the inputs are read: [`READ_ONCE`] in production; the timing probe also runs
/// [`READ_PLAIN`] (checked, plain loads) and [`READ_UNCHECKED`] (the former kernel, which relied
/// on a separate validation pass) to measure what the check costs.
///
/// `N` is the number of drones when known at compile time (the check is then unrolled), 0 when
/// not (any swarm size).
#[inline(always)]
fn run_chunk_generic<const READ: u8, const N: usize>(
    model: &EnergyModel,
    s: &Services,
    start: usize,
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
    mut out: Out,
) -> Option<Bad> {
    let n_drones = model.n_drones;
    let nd = model.n_directions as i64;
    let speed = model.speed_mps;
    let mut drone = out.drone_energy_j.take();
    // the battery check is needed by every output but formation and energy
    let need_check = out.selected.is_some()
        | out.reason.is_some()
        | out.worst_fraction.is_some()
        | out.min_reserve_j.is_some()
        | drone.is_some();
    let mut bad = None;
    // the model's per-drone arrays as [f64; N] (N > 0 only)
    let arrays = (N > 0).then(|| {
        (
            model.available_j.first_chunk::<N>().expect("N drones"),
            model.inv_available.first_chunk::<N>().expect("N drones"),
            model.base_w.first_chunk::<N>().expect("N drones"),
        )
    });
    let (mut l, mut w, mut dc) = ([0.0f64; BLOCK], [0.0f64; BLOCK], [0i64; BLOCK]);
    let (mut t, mut class, mut beau) = ([0.0f64; BLOCK], [0usize; BLOCK], [0usize; BLOCK]);
    let mut o = Block::new();
    let mut j0 = 0;
    while j0 < out.len {
        let m = BLOCK.min(out.len - j0);
        read_block::<READ>(s, start + j0, m, nd, (&mut l, &mut w, &mut dc), &mut bad);
        // vectorised: the travel times (s) and, with the class table, the classes
        for q in 0..BLOCK {
            t[q] = l[q] / speed;
        }
        if let Some(tab) = tab {
            for q in 0..BLOCK {
                // a direction code is < nd here (checked, or replaced), and unused for the
                // services beyond m
                beau[q] = wind::beaufort(w[q]) as usize;
                class[q] = tab.class_of(beau[q], dc[q] as usize);
            }
        }
        for q in 0..m {
            let j = j0 + q;
            let row = drone
                .as_deref_mut()
                .map(|d| &mut d[j * n_drones..(j + 1) * n_drones]);
            let (wq, tq) = (w[q], t[q]);
            if wq >= UNSAFE_WIND_MPS {
                o.set_unsafe(q);
                if let Some(r) = row {
                    r.fill(MaybeUninit::new(f64::NAN));
                }
                continue;
            }
            let d = dc[q] as usize;
            let k = class[q];
            // with the class table (paper scaling), the powers of the service's class are
            // looked up: the same values, computed once per class (see crate::classes)
            let sf = match tab {
                Some(_) => model.paper_factor[beau[q]],
                None => model.wind_factor(wq),
            };
            let f = formation_for(model, tab, fixed, objective, (k, d), tq, sf);
            if need_check {
                let checked = match (tab, arrays) {
                    (Some(tab), Some((av, inv, _))) => {
                        // the two worst drones only, when the class's proof covers t (and the
                        // per-drone energies are not asked for)
                        match tab.check(k, f, tq).filter(|_| row.is_none()) {
                            Some(c) => c,
                            None => {
                                let y = tab.drone_power(k, f).first_chunk::<N>().expect("N");
                                crate::energy::check_drones(av, inv, |i| y[i], tq, row)
                            }
                        }
                    }
                    (None, Some((av, inv, base))) => {
                        let a = model.aero(f, d).first_chunk::<N>().expect("N drones");
                        crate::energy::check_drones(av, inv, |i| base[i] + sf * a[i], tq, row)
                    }
                    (Some(tab), None) => {
                        let y = tab.drone_power(k, f);
                        model.check_powers(|i| y[i], tq, row)
                    }
                    (None, None) => model.check(f, d, tq, sf, row),
                };
                o.set_check(q, checked);
            }
            o.formation[q] = f as i8;
            o.energy_j[q] = match tab {
                Some(tab) => tq * tab.power(k, f),
                None => model.swarm_energy(f, d, tq, sf),
            };
        }
        o.write(&mut out, j0, m);
        if let Some(rows) = out.identity.as_deref_mut() {
            let rows = rows[j0 * n_drones..(j0 + m) * n_drones].chunks_exact_mut(n_drones);
            for (row, &f) in rows.zip(&o.formation[..m]) {
                for (i, x) in row.iter_mut().enumerate() {
                    x.write(if f < 0 { -1 } else { i as i8 });
                }
            }
        }
        j0 += m;
    }
    bad
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_chunk_avx2<const READ: u8, const N: usize>(
    model: &EnergyModel,
    s: &Services,
    start: usize,
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
    out: Out,
) -> Option<Bad> {
    run_chunk_generic::<READ, N>(model, s, start, fixed, objective, tab, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn run_chunk_avx512<const READ: u8, const N: usize>(
    model: &EnergyModel,
    s: &Services,
    start: usize,
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
    out: Out,
) -> Option<Bad> {
    run_chunk_generic::<READ, N>(model, s, start, fixed, objective, tab, out)
}

/// The per-service loop, compiled for AVX2 and AVX-512 too and chosen at run time. No FMA is
/// enabled, so every result is bit for bit the baseline one (and the Python reference's).
pub(super) fn run_chunk(
    model: &EnergyModel,
    s: &Services,
    start: usize,
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
    out: Out,
) -> Option<Bad> {
    run_chunk_read::<READ_ONCE>(model, s, start, fixed, objective, tab, out)
}

#[inline(always)]
pub(super) fn run_chunk_read<const READ: u8>(
    model: &EnergyModel,
    s: &Services,
    start: usize,
    fixed: Option<usize>,
    objective: Objective,
    tab: Option<&ClassTable>,
    out: Out,
) -> Option<Bad> {
    // one instance per swarm size up to 8 (unrolled checks), and one for any size
    macro_rules! by_size {
        ($run:ident) => {
            match model.n_drones {
                1 => $run::<READ, 1>(model, s, start, fixed, objective, tab, out),
                2 => $run::<READ, 2>(model, s, start, fixed, objective, tab, out),
                3 => $run::<READ, 3>(model, s, start, fixed, objective, tab, out),
                4 => $run::<READ, 4>(model, s, start, fixed, objective, tab, out),
                5 => $run::<READ, 5>(model, s, start, fixed, objective, tab, out),
                6 => $run::<READ, 6>(model, s, start, fixed, objective, tab, out),
                7 => $run::<READ, 7>(model, s, start, fixed, objective, tab, out),
                8 => $run::<READ, 8>(model, s, start, fixed, objective, tab, out),
                _ => $run::<READ, 0>(model, s, start, fixed, objective, tab, out),
            }
        };
    }
    #[cfg(target_arch = "x86_64")]
    if crate::shared::avx512() {
        // SAFETY: the CPU has these AVX-512 extensions, checked just above.
        return unsafe { by_size!(run_chunk_avx512) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { by_size!(run_chunk_avx2) };
    }
    by_size!(run_chunk_generic)
}

#[cfg(test)]
#[path = "select_isa_tests.rs"]
mod isa_tests;

//! The aggregate's fast path (a submodule of `aggregate`): scenarios in groups of [`GROUP`], and
//! per service a word of precomputed class facts.
//!
//! With the class table (paper scaling) and a formation known per class (Fixed's, or the
//! Adaptive + energy one), what decides a service is its class `k` (Beaufort class and
//! direction, from the scenario's wind) and its travel time `t` (the same in every scenario).
//! So the two facts of [`Packed`] that need `t` (whether the class's proof covers `t`, and
//! whether the swarm flies) are computed once per service and class, into one `u64` per
//! service ([`KeySet`]): bit `k` is "covered and flies", bit `32 + k` is "not covered" (the
//! service then takes the full computation, as in [`super::chunk`]). A scenario-service is then
//! a class, two shifts, one count and one product.
//!
//! **Same bits, same order.** Every count and every energy is the one of the per-service
//! kernel. The energy total keeps the documented order of the module above (each chunk left to
//! right): the [`GROUP`] scenarios of a work item run side by side, each with its own add chain,
//! so that the chains overlap instead of one waiting for the other. Fixed's averaged wind is
//! summed the same way ([`fixed_choices`]): each scenario's two sums in service order, as
//! [`crate::select`] adds them, the sums of [`GROUP`] scenarios side by side.

use rayon::prelude::*;

use super::{
    finish, full_tab, worst_tab, Aggregate, AggregateOptions, Partial, Scenarios, AGGREGATE_CHUNK,
};
use crate::classes::{ClassTable, Packed, N_CLASSES};
use crate::energy::EnergyModel;
use crate::error::{Cancel, CoreError};
use crate::select::{fixed_choice_checked, fixed_from_sums, valid, Bad, FixedChoice, Objective};
#[cfg(target_arch = "x86_64")]
use crate::shared::avx512;
use crate::shared::read_into;
use crate::wind::{BEAUFORT_LOWER_MPS, UNSAFE_WIND_MPS};

/// Scenarios evaluated side by side in one work item.
pub(super) const GROUP: usize = 4;

/// Services per block: read and checked in vectorised loops.
const B: usize = 64;

/// The classes of one formation choice and, per service, its word of class facts (see the
/// module docs). Class `nk` (one past the table's) is the unsafe wind: never flies, never
/// takes the full computation.
pub(super) struct KeySet {
    packed: Vec<Packed>,
    /// Per class, the swarm's power (W); 0 for the unsafe class and past it.
    power: [f64; 32],
    bits: Vec<u64>,
    /// Fixed's formation, or None for Adaptive + energy.
    pub(super) fixed: Option<usize>,
    /// Per class, `2 f` for its formation `f`, and `2 nf` for the unsafe class and past it: a
    /// service's formation slot is this plus 1 when it flies (see [`count_slots_avx512`]).
    form_slot: [u64; 32],
    /// The formation slots a service can take (Fixed: 3), or empty when they do not fit in 64.
    live: Vec<u8>,
}

impl KeySet {
    /// The key set of formation `fixed` (None: Adaptive + energy) over services of travel times
    /// `times` (s); None when the classes do not fit in a word (more than 4 directions).
    pub(super) fn new(
        tab: &ClassTable,
        fixed: Option<usize>,
        times: &[f64],
        parallel: bool,
    ) -> Option<KeySet> {
        let packed = tab.packed(fixed);
        if packed.len() >= 32 {
            return None;
        }
        let mut power = [0.0; 32];
        for (p, c) in power.iter_mut().zip(&packed) {
            *p = c.power;
        }
        let mut bits = vec![0u64; times.len()];
        let fill = |(b, t): (&mut [u64], &[f64])| fill_bits(&packed, b, t);
        const C: usize = 1 << 14;
        if parallel {
            bits.par_chunks_mut(C)
                .zip(times.par_chunks(C))
                .for_each(fill);
        } else {
            bits.chunks_mut(C).zip(times.chunks(C)).for_each(fill);
        }
        let nf = tab.n_formations();
        let mut form_slot = [2 * nf as u64; 32];
        for (s, c) in form_slot.iter_mut().zip(&packed) {
            *s = 2 * c.formation as u64;
        }
        let live = if 2 * nf < 64 {
            let mut l: Vec<u8> = packed
                .iter()
                .flat_map(|c| [2 * c.formation as u8, 2 * c.formation as u8 + 1])
                .collect();
            l.push(2 * nf as u8);
            l.sort_unstable();
            l.dedup();
            l
        } else {
            Vec::new()
        };
        Some(KeySet {
            packed,
            power,
            bits,
            fixed,
            form_slot,
            live,
        })
    }
}

/// The words of [`KeySet`] of services of travel times `t` (s) into `b`: class by class over
/// runs of services that stay in the first-level cache (a vectorised loop per class).
fn fill_bits(packed: &[Packed], b: &mut [u64], t: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if avx512() {
        // SAFETY: the CPU has these AVX-512 extensions, checked just above.
        return unsafe { fill_bits_avx512(packed, b, t) };
    }
    fill_bits_generic(packed, b, t)
}

/// [`fill_bits_generic`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn fill_bits_avx512(packed: &[Packed], b: &mut [u64], t: &[f64]) {
    fill_bits_generic(packed, b, t)
}

#[inline(always)]
fn fill_bits_generic(packed: &[Packed], b: &mut [u64], t: &[f64]) {
    const RUN: usize = 512;
    for (b, t) in b.chunks_mut(RUN).zip(t.chunks(RUN)) {
        for (k, c) in packed.iter().enumerate() {
            for (b, &t) in b.iter_mut().zip(t) {
                let covered = (t >= c.lo) & (t <= c.hi);
                *b |= u64::from(covered & (t <= c.t_fly)) << k;
                *b |= u64::from(!covered) << (32 + k);
            }
        }
    }
}

/// One scenario of a work item: its winds and the key set of its formation choice.
pub(super) struct Lane<'a> {
    pub(super) wind_mps: &'a [f64],
    pub(super) wind_dir: &'a [i64],
    pub(super) keys: &'a KeySet,
    /// Per service its class (see [`Classes`]), when Fixed's averaging pass has read the winds
    /// and stored it: the winds are then not read again.
    pub(super) classes: Option<&'a [u8]>,
}

/// What a work item of [`group_chunk`] reads: the model and its class table, the objective, the
/// lengths (m, for a bad value's report), the scenarios (at most [`GROUP`], same class count)
/// and the travel times (s).
#[derive(Clone, Copy)]
pub(super) struct Work<'a> {
    pub(super) model: &'a EnergyModel,
    pub(super) tab: &'a ClassTable,
    pub(super) objective: Objective,
    /// Keep the selected services' extremes (see [`super::AggregateOptions::extremes`]).
    pub(super) extremes: bool,
    pub(super) length_m: &'a [f64],
    pub(super) lanes: &'a [Lane<'a>],
    pub(super) times: &'a [f64],
}

impl<'a> Work<'a> {
    pub(super) fn new(
        model: &'a EnergyModel,
        tab: &'a ClassTable,
        opts: &super::AggregateOptions,
        sc: &Scenarios<'a>,
        lanes: &'a [Lane<'a>],
        times: &'a [f64],
    ) -> Work<'a> {
        Work {
            model,
            tab,
            objective: opts.objective,
            extremes: opts.extremes,
            length_m: sc.length_m,
            lanes,
            times,
        }
    }
}

/// The partials of the scenarios of `w` over services `start..start + len`.
pub(super) fn group_chunk(w: &Work, range: (usize, usize)) -> Vec<Partial> {
    macro_rules! by_size {
        ($($g:literal)*) => {
            match w.lanes.len() {
                $($g => group_dispatch::<$g>(w, range).to_vec(),)*
                _ => unreachable!("a group has 1 to GROUP scenarios"),
            }
        };
    }
    by_size!(1 2 3 4)
}

fn group_dispatch<const G: usize>(w: &Work, range: (usize, usize)) -> [Partial; G] {
    #[cfg(target_arch = "x86_64")]
    if avx512() {
        // SAFETY: the CPU has these AVX-512 extensions, checked just above.
        return unsafe {
            match w.extremes {
                true => group_avx512::<G, true>(w, range),
                false => group_avx512::<G, false>(w, range),
            }
        };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe {
            match w.extremes {
                true => group_avx2::<G, true>(w, range),
                false => group_avx2::<G, false>(w, range),
            }
        };
    }
    match w.extremes {
        true => group_generic::<G, ISA_BASE, true>(w, range),
        false => group_generic::<G, ISA_BASE, false>(w, range),
    }
}

/// The instruction sets [`group_generic`] is compiled for.
const ISA_BASE: u8 = 0;
const ISA_AVX2: u8 = 1;
const ISA_AVX512: u8 = 2;

/// [`group_generic`] compiled for AVX-512 (no FMA: bit for bit the baseline results).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn group_avx512<const G: usize, const EXT: bool>(
    w: &Work,
    range: (usize, usize),
) -> [Partial; G] {
    group_generic::<G, ISA_AVX512, EXT>(w, range)
}

/// [`group_generic`] compiled for AVX2 (no FMA: bit for bit the baseline results).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn group_avx2<const G: usize, const EXT: bool>(
    w: &Work,
    range: (usize, usize),
) -> [Partial; G] {
    group_generic::<G, ISA_AVX2, EXT>(w, range)
}

#[inline(always)]
fn group_generic<const G: usize, const ISA: u8, const EXT: bool>(
    work: &Work,
    (start, len): (usize, usize),
) -> [Partial; G] {
    let Work {
        model,
        tab,
        objective,
        lanes,
        times,
        ..
    } = *work;
    let nd = model.n_directions;
    let nk = lanes[0].keys.packed.len();
    // per scenario, 4 copies (by service index) of the counts per (class, flies); a slot is
    // < 2 * 32, so `slot & 63` never changes it (and the index needs no bounds check)
    let mut hist = [[[0u32; 64]; 4]; G];
    // and per slot, the largest travel time (s) counted in it
    let mut t_max = [[[f64::NEG_INFINITY; 64]; 4]; G];
    let mut parts: [Partial; G] = std::array::from_fn(|_| Partial::new(model.n_formations));
    let mut add = [[0.0f64; B]; G];
    let mut energy = [0.0f64; G];
    let (mut w, mut dc) = ([0.0f64; B], [0i64; B]);
    let (mut key, mut slot) = ([0u32; B], [0u32; B]);
    let mut bits = [0u64; B];
    // AVX-512 with no extremes (those need each class's largest t): the counts per formation
    // slot (see `KeySet::form_slot`), in vector compares, not per class in the scalar loop
    let vector_counts = ISA == ISA_AVX512 && !EXT && lanes.iter().all(|l| !l.keys.live.is_empty());
    let mut fslot = [0u8; B];
    let mut fcount = [[0u32; 64]; G];
    let mut k0 = start;
    while k0 < start + len {
        let m = B.min(start + len - k0);
        let bt = k0..k0 + m;
        let tt = &times[bt.clone()];
        for (g, ln) in lanes.iter().enumerate().take(G) {
            if g == 0 || !std::ptr::eq(ln.keys, lanes[g - 1].keys) {
                bits[..m].copy_from_slice(&ln.keys.bits[bt.clone()]);
            }
            let mut slow = 0u64;
            if let Some(cls) = ln.classes {
                // read and checked by the averaging pass, which stored the classes
                let cls = &cls[bt.clone()];
                for q in 0..m {
                    key[q] = key_of_byte(cls[q], nd, nk);
                }
                for q in 0..m {
                    slow |= bits[q] >> (32 + key[q]);
                }
            } else {
                slow = block_keys(
                    ln,
                    (k0, m),
                    (&mut w, &mut dc),
                    &mut parts[g],
                    work,
                    &bits,
                    &mut key,
                );
            }
            let power = &ln.keys.power;
            let fin = FlyIn {
                bits: &bits,
                key: &key,
                tt,
                power,
            };
            #[cfg(target_arch = "x86_64")]
            if ISA == ISA_AVX512 {
                // SAFETY: set only by `group_avx512`, which runs on CPUs that have AVX-512.
                unsafe {
                    fly_energy_avx512(&fin, &ln.keys.form_slot, &mut slot, &mut fslot, &mut add[g])
                };
            } else if ISA == ISA_AVX2 {
                // SAFETY: set only by `group_avx2`, which runs on CPUs that have AVX2.
                unsafe { fly_energy_avx2(&fin, &mut slot, &mut add[g]) };
            } else {
                fly_energy(&fin, &mut slot, &mut add[g], 0);
            }
            #[cfg(not(target_arch = "x86_64"))]
            fly_energy(&fin, &mut slot, &mut add[g], 0);
            let (h, tm) = (&mut hist[g], &mut t_max[g]);
            #[cfg(target_arch = "x86_64")]
            if vector_counts {
                // SAFETY: set only with ISA_AVX512, by `group_avx512` on CPUs that have it.
                unsafe { count_slots_avx512(&fslot, m, &ln.keys.live, &mut fcount[g]) };
            }
            if !vector_counts {
                for q in 0..m {
                    let j = slot[q] as usize & 63;
                    h[q & 3][j] += 1;
                    if EXT {
                        let x = &mut tm[q & 3][j];
                        *x = if tt[q] > *x { tt[q] } else { *x };
                    }
                }
            }
            if slow & 1 != 0 {
                for q in 0..m {
                    let k = key[q] as usize;
                    if (bits[q] >> (32 + k)) & 1 == 0 {
                        continue;
                    }
                    // not covered: counted again here, with the full computation
                    if vector_counts {
                        fcount[g][fslot[q] as usize & 63] -= 1;
                    } else {
                        h[q & 3][slot[q] as usize & 63] -= 1;
                    }
                    let (d, b) = (k % nd, k / nd);
                    let (fly, e, f, frac, res) =
                        full_tab(model, tab, ln.keys.fixed, objective, (b, d), tt[q]);
                    let p = &mut parts[g];
                    p.formation[f] += 1;
                    p.selected_formation[f] += u64::from(fly);
                    p.reason[usize::from(!fly)] += 1;
                    add[g][q] = if fly { e } else { 0.0 };
                    if fly {
                        p.extremes(frac, res);
                    }
                }
            }
        }
        // the G add chains side by side, each in service order (+ 0.0 for an unselected
        // service leaves a sum as it is: it is >= +0.0)
        add_columns(&mut energy, &add, m);
        k0 += m;
    }
    for (g, p) in parts.iter_mut().enumerate() {
        p.energy_j = energy[g];
        if vector_counts {
            let (c, nf) = (&fcount[g], model.n_formations);
            for f in 0..nf {
                let (stay, fly) = (u64::from(c[2 * f]), u64::from(c[2 * f + 1]));
                p.formation[f] += stay + fly;
                p.selected_formation[f] += fly;
                p.reason[0] += fly;
                p.reason[1] += stay;
            }
            p.reason[2] += u64::from(c[2 * nf]);
            continue;
        }
        let h = &hist[g];
        let count = |slot: usize| -> u64 { h.iter().map(|c| u64::from(c[slot])).sum() };
        for (k, c) in lanes[g].keys.packed.iter().enumerate() {
            let (stay, fly) = (count(2 * k), count(2 * k + 1));
            p.formation[c.formation] += stay + fly;
            p.selected_formation[c.formation] += fly;
            p.reason[0] += fly;
            p.reason[1] += stay;
            if EXT && fly > 0 {
                // the slot's largest t counts only services that fly and are covered (those
                // not covered are counted again, with their own values, above)
                let t = (0..4)
                    .map(|c| t_max[g][c][2 * k + 1])
                    .fold(f64::NEG_INFINITY, f64::max);
                let (_, frac, res) = worst_tab(model, tab, k, c.formation, t);
                p.extremes(frac, res);
            }
        }
        p.reason[2] += count(2 * nk);
    }
    parts
}

/// The classes of services `k0..k0 + m` of lane `ln` from its winds, read once each, into
/// `key` (`nk` for unsafe wind), with the word of "not covered" bits of those classes (bit 0
/// set: some service takes the full computation). As in the selection kernel, the first bad
/// value is recorded in `part` and replaced by a harmless one (the result is then discarded).
#[inline(always)]
fn block_keys(
    ln: &Lane,
    (k0, m): (usize, usize),
    (w, dc): (&mut [f64; B], &mut [i64; B]),
    part: &mut Partial,
    work: &Work,
    bits: &[u64; B],
    key: &mut [u32; B],
) -> u64 {
    let (nd, nk) = (work.model.n_directions, ln.keys.packed.len());
    let bt = k0..k0 + m;
    let (ws, ds) = (&ln.wind_mps[bt.clone()], &ln.wind_dir[bt]);
    prefetch(ln.wind_mps, k0 + AHEAD);
    prefetch(ln.wind_dir, k0 + AHEAD);
    read_into(ws, 0, &mut w[..m]);
    read_into(ds, 0, &mut dc[..m]);
    let mut all_ok = true;
    for q in 0..m {
        all_ok &= (w[q] >= 0.0) & (w[q] < f64::INFINITY) & (dc[q] >= 0);
        all_ok &= dc[q] < nd as i64;
    }
    if !all_ok {
        let (w, dc) = (&mut w[..m], &mut dc[..m]);
        super::replace_bad(&mut part.bad, (w, dc), k0, nd as i64, work.length_m);
    }
    // classes (`nk` for unsafe wind): a vectorised loop
    let mut kb = [0u8; B];
    for q in 0..B {
        kb[q] = class_byte(w[q], dc[q]);
    }
    for q in 0..B {
        key[q] = key_of_byte(kb[q], nd, nk);
    }
    let mut slow = 0u64;
    for q in 0..m {
        slow |= bits[q] >> (32 + key[q]);
    }
    slow
}

/// A service's class in one byte, `8 B + d` for Beaufort class `B` (7: unsafe wind) and
/// direction code `d` (`0..8`), of checked values, as Fixed's averaging pass stores it
/// ([`Classes`]). Computed in 64-bit lanes, as wide as the speeds, with no multiply (which
/// AVX2 lacks for 64-bit lanes); [`key_of_byte`] completes it in 32-bit lanes.
#[inline(always)]
fn class_byte(w: f64, d: i64) -> u8 {
    let mut b = 0i64;
    for lo in BEAUFORT_LOWER_MPS {
        b += i64::from(w >= lo);
    }
    let b = if w >= UNSAFE_WIND_MPS { 7 } else { b };
    ((b << 3) | (d & 7)) as u8
}

/// The key of a class byte ([`class_byte`]): `B * nd + d`, or `nk` for unsafe wind (the
/// numbering of [`KeySet`]), masked to `0..32`.
#[inline(always)]
fn key_of_byte(c: u8, nd: usize, nk: usize) -> u32 {
    let (b, d) = (u32::from(c) >> 3, u32::from(c) & 7);
    (if b == 7 { nk as u32 } else { b * nd as u32 + d }) & 31
}

/// `acc[g] += cols[g][q]` for `q` in `0..m`: each `g`'s adds in `q` order, the `G` add chains
/// side by side (a function of its own, so that the sums stay in registers).
#[inline(never)]
#[allow(clippy::needless_range_loop)] // q outer, g inner: the chains side by side
fn add_columns<const G: usize>(acc: &mut [f64; G], cols: &[[f64; B]; G], m: usize) {
    let mut a = *acc;
    for q in 0..m.min(B) {
        for g in 0..G {
            a[g] += cols[g][q];
        }
    }
    *acc = a;
}

/// [`add_columns`] of two sets of chains at once (`a` from `ca`, `b` from `cb`), each chain's
/// adds in `q` order: the `2 G` chains side by side.
#[inline(never)]
#[allow(clippy::needless_range_loop)] // q outer, g inner: the chains side by side
fn add_columns_2<const G: usize>(
    a: &mut [f64; G],
    ca: &[[f64; B]; G],
    b: &mut [f64; G],
    cb: &[[f64; B]; G],
    m: usize,
) {
    let (mut x, mut y) = (*a, *b);
    for q in 0..m.min(B) {
        for g in 0..G {
            x[g] += ca[g][q];
            y[g] += cb[g][q];
        }
    }
    (*a, *b) = (x, y);
}

/// Fixed's choice for each scenario `s0..s0 + ng` (`ng <= GROUP`), the same bits as
/// [`crate::select`]'s: each scenario's sums in service order, the sums of the group side by
/// side. A bad value (or more than 8 directions) leaves the decision, and the report, to the
/// one-pass [`fixed_choice_checked`]: the first scenario with a bad value is returned with it.
///
/// With `classes` (`ng * n` bytes), the pass also stores each scenario-service's class there
/// (see [`Classes`]), from the values it read and checked; the flag returned says whether it
/// did (not with more than 8 directions).
pub(super) fn fixed_choices(
    model: &EnergyModel,
    sc: &Scenarios,
    objective: Objective,
    (s0, ng): (usize, usize),
    classes: Option<&mut [u8]>,
) -> Result<(Vec<FixedChoice>, bool), (usize, Bad)> {
    if let Some(c) = &classes {
        assert_eq!(
            c.len(),
            ng * sc.length_m.len(),
            "a class per scenario-service"
        );
    }
    macro_rules! by_size {
        ($($g:literal)*) => {
            match ng {
                $($g => fixed_dispatch::<$g>(model, sc, s0, classes),)*
                _ => unreachable!("a group has 1 to GROUP scenarios"),
            }
        };
    }
    let sums = if model.n_directions <= 8 {
        by_size!(1 2 3 4)
    } else {
        None
    };
    match sums {
        Some((sums, stored)) => Ok((
            sums.iter()
                .map(|(tw, tl, count, per_dir)| {
                    let per_dir = &per_dir[..model.n_directions];
                    fixed_from_sums(model, objective, *tw, *tl, *count, per_dir)
                })
                .collect(),
            stored,
        )),
        None => (s0..s0 + ng)
            .map(|s| fixed_choice_checked(model, &sc.services(s), objective).map_err(|b| (s, b)))
            .collect::<Result<Vec<_>, _>>()
            .map(|c| (c, false)),
    }
}

/// Services ahead of the block being read whose winds are prefetched.
const AHEAD: usize = 4 * B;

/// A hint to bring the cache lines of `xs[k..k + B]` (8-byte values) into cache: no effect on
/// any value, nothing past the end.
#[inline(always)]
fn prefetch<T>(xs: &[T], k: usize) {
    const {
        assert!(
            std::mem::size_of::<T>() == 8,
            "8-byte values: 8 to a cache line"
        )
    };
    #[cfg(target_arch = "x86_64")]
    if k < xs.len() {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let end = (k + B).min(xs.len());
        let mut j = k;
        while j < end {
            // SAFETY: a prefetch reads no memory architecturally; the address is in `xs`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(xs.as_ptr().add(j).cast()) };
            j += 8;
        }
    }
}

/// Per scenario-service its class as Fixed's averaging pass stores it ([`class_byte`]: Beaufort
/// class and direction code in one byte).
pub(super) type Classes = Vec<u8>;

type Sums = (f64, f64, usize, [usize; 8]);

fn fixed_dispatch<const G: usize>(
    model: &EnergyModel,
    sc: &Scenarios,
    s0: usize,
    classes: Option<&mut [u8]>,
) -> Option<(Vec<Sums>, bool)> {
    #[cfg(target_arch = "x86_64")]
    if avx512() {
        // SAFETY: the CPU has these AVX-512 extensions, checked just above.
        return unsafe { fixed_avx512::<G>(model, sc, s0, classes) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { fixed_avx2::<G>(model, sc, s0, classes) };
    }
    fixed_generic::<G>(model, sc, s0, classes)
}

/// [`fixed_generic`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn fixed_avx512<const G: usize>(
    model: &EnergyModel,
    sc: &Scenarios,
    s0: usize,
    classes: Option<&mut [u8]>,
) -> Option<(Vec<Sums>, bool)> {
    fixed_generic::<G>(model, sc, s0, classes)
}

/// [`fixed_generic`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fixed_avx2<const G: usize>(
    model: &EnergyModel,
    sc: &Scenarios,
    s0: usize,
    classes: Option<&mut [u8]>,
) -> Option<(Vec<Sums>, bool)> {
    fixed_generic::<G>(model, sc, s0, classes)
}

/// The sums of scenarios `s0..s0 + G`: `(sum of w, sum of l, count, count per direction)` over
/// the services with safe wind, and the classes stored into `classes` when given (with fewer
/// than 32 classes; the flag says whether they were); None at a bad value.
#[inline(always)]
fn fixed_generic<const G: usize>(
    model: &EnergyModel,
    sc: &Scenarios,
    s0: usize,
    mut classes: Option<&mut [u8]>,
) -> Option<(Vec<Sums>, bool)> {
    let nd = model.n_directions;
    let n = sc.length_m.len();
    if N_CLASSES * nd >= 32 {
        classes = None;
    }
    let stored = classes.is_some();
    let lanes: [_; G] = std::array::from_fn(|g| sc.services(s0 + g));
    let (mut tw, mut tl) = ([0.0f64; G], [0.0f64; G]);
    // per scenario and direction, the safe services counted in byte lanes (emptied into the
    // totals every 255 blocks, before a lane could overflow)
    let mut per_dir = [[[0u8; B]; 8]; G];
    let mut total = [[0usize; 8]; G];
    let (mut l, mut w, mut d) = ([0.0f64; B], [0.0f64; B], [0i64; B]);
    let mut kb = [0u8; B];
    let (mut ws, mut ls) = ([[0.0f64; B]; G], [[0.0f64; B]; G]);
    let mut blocks = 0u32;
    let mut k0 = 0;
    while k0 < n {
        let m = B.min(n - k0);
        let ls_ = &sc.length_m[k0..k0 + m];
        read_into(ls_, 0, &mut l[..m]);
        for g in 0..G {
            let (ws_, ds_) = (
                &lanes[g].wind_mps[k0..k0 + m],
                &lanes[g].wind_dir[k0..k0 + m],
            );
            prefetch(lanes[g].wind_mps, k0 + AHEAD);
            prefetch(lanes[g].wind_dir, k0 + AHEAD);
            read_into(ws_, 0, &mut w[..m]);
            read_into(ds_, 0, &mut d[..m]);
            for q in m..B {
                (l[q], w[q], d[q]) = (0.0, UNSAFE_WIND_MPS, 0);
            }
            let mut ok = true;
            for q in 0..B {
                ok &= valid(l[q], w[q], d[q], nd as i64);
            }
            if !ok {
                return None;
            }
            for q in 0..B {
                kb[q] = class_byte(w[q], d[q]);
            }
            if let Some(c) = classes.as_deref_mut() {
                let at = g * n + k0;
                if m == B {
                    c[at..at + B].copy_from_slice(&kb); // a fixed-size copy, inlined
                } else {
                    c[at..at + m].copy_from_slice(&kb[..m]);
                }
            }
            // the direction counts from the bytes (32 lanes to a vector, not 4): a byte below
            // `7 << 3` is safe wind, and its low 3 bits are the direction code
            for (dd, counts) in per_dir[g].iter_mut().enumerate().take(nd) {
                for q in 0..B {
                    counts[q] += u8::from((kb[q] < 7 << 3) & (kb[q] & 7 == dd as u8));
                }
            }
            for q in 0..B {
                // an unsafe service adds +0.0, which changes no sum of values >= 0
                let safe = w[q] < UNSAFE_WIND_MPS;
                (ws[g][q], ls[g][q]) = if safe { (w[q], l[q]) } else { (0.0, 0.0) };
            }
        }
        add_columns_2(&mut tw, &ws, &mut tl, &ls, m);
        k0 += m;
        blocks += 1;
        // the byte lanes are emptied into the totals before they could overflow
        if blocks == u32::from(u8::MAX) || k0 >= n {
            for g in 0..G {
                for (dd, counts) in per_dir[g].iter_mut().enumerate().take(nd) {
                    total[g][dd] += counts.iter().map(|&c| c as usize).sum::<usize>();
                    *counts = [0; B];
                }
            }
            blocks = 0;
        }
    }
    Some((
        (0..G)
            .map(|g| (tw[g], tl[g], total[g].iter().sum(), total[g]))
            .collect(),
        stored,
    ))
}

/// Fixed on the fast path, a group of scenarios per work item: its choices (the sums side by
/// side), then its chunks, while the group's winds are still in cache (the words of each
/// formation are built once, by the first group that needs them).
#[allow(clippy::too_many_arguments)]
pub(super) fn fixed_grouped(
    model: &EnergyModel,
    tab: &ClassTable,
    sc: &Scenarios,
    opts: &AggregateOptions,
    cancel: &Cancel,
    parallel: bool,
    times: &[f64],
    report: &dyn Fn(usize, Bad) -> CoreError,
) -> Result<Aggregate, CoreError> {
    let (n, ns) = (sc.length_m.len(), sc.n_scenarios);
    let per = n.div_ceil(AGGREGATE_CHUNK);
    let sets: Vec<std::sync::OnceLock<KeySet>> = (0..model.n_formations)
        .map(|_| std::sync::OnceLock::new())
        .collect();
    type Item = Result<(Vec<FixedChoice>, Vec<Vec<Partial>>), (usize, Bad)>;
    let group = |g: usize| -> Option<Item> {
        let (s0, ng) = (g * GROUP, GROUP.min(ns - g * GROUP));
        if cancel.is_cancelled() {
            return None;
        }
        let mut classes: Classes = vec![0; ng * n];
        let (choices, stored) =
            match fixed_choices(model, sc, opts.objective, (s0, ng), Some(&mut classes)) {
                Ok(c) => c,
                Err(e) => return Some(Err(e)),
            };
        let lanes: Vec<Lane> = choices
            .iter()
            .enumerate()
            .map(|(j, c)| {
                // no safe service: every service is unsafe, formation 0 is never read
                let f = usize::try_from(c.formation).unwrap_or(0);
                let sv = sc.services(s0 + j);
                let keys = sets[f].get_or_init(|| {
                    KeySet::new(tab, Some(f), times, false).expect("the classes fit a word")
                });
                // the stored classes use the key set's numbering (unsafe: one past the table's)
                assert_eq!(keys.packed.len(), N_CLASSES * model.n_directions);
                Lane {
                    wind_mps: sv.wind_mps,
                    wind_dir: sv.wind_dir,
                    keys,
                    classes: stored.then(|| &classes[j * n..(j + 1) * n]),
                }
            })
            .collect();
        let mut parts = Vec::with_capacity(per);
        for c in 0..per {
            if cancel.is_cancelled() {
                return None;
            }
            let range = (
                c * AGGREGATE_CHUNK,
                AGGREGATE_CHUNK.min(n - c * AGGREGATE_CHUNK),
            );
            let work = Work::new(model, tab, opts, sc, &lanes, times);
            parts.push(group_chunk(&work, range));
        }
        Some(Ok((choices, parts)))
    };
    let items: Vec<Option<Item>> = if parallel {
        (0..ns.div_ceil(GROUP)).into_par_iter().map(group).collect()
    } else {
        (0..ns.div_ceil(GROUP)).map(group).collect()
    };
    cancel.check()?;
    let mut fixed = Vec::with_capacity(ns);
    let mut parts = vec![None; ns * per];
    for (g, it) in items.into_iter().enumerate() {
        let (choices, ps) = it.expect("not cancelled").map_err(|(s, b)| report(s, b))?;
        fixed.extend(choices);
        for (c, p) in ps.into_iter().enumerate() {
            for (j, q) in p.into_iter().enumerate() {
                parts[(g * GROUP + j) * per + c] = Some(q);
            }
        }
    }
    finish(model, (ns, n, opts.extremes), Some(fixed), parts, report)
}

#[path = "aggregate_fly.rs"]
mod fly;
#[cfg(target_arch = "x86_64")]
use fly::{count_slots_avx512, fly_energy_avx2, fly_energy_avx512};
use fly::{fly_energy, FlyIn};

#[cfg(test)]
#[path = "aggregate_isa_tests.rs"]
mod isa_tests;

//! Labels of the searches and their dominance: the label arena (battery vectors stored flat),
//! the per-node dominance lists, and the heap keys.

use std::cmp::Ordering;

use super::network::Composer;
use super::options::RouteObjective;

/// No predecessor / no service (the start label; a node without a best label).
pub(super) const NONE: u32 = u32::MAX;
/// The `via` of a label made by charging.
pub(super) const CHARGE: u32 = u32::MAX - 1;
/// The assignment entry of a label from which the swarm takes off in any assignment at no
/// rotation cost (the start, a charging stop): every entry of its `sigma` is this.
pub(super) const FREE: u8 = u8::MAX;
/// The dominance code of such a label ([`Step::code`]).
pub(super) const FREE_CODE: u64 = u64::MAX;

impl Composer {
    /// Adds a label at `node` unless one there dominates it; removes those it dominates.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn insert(
        &self,
        ar: &mut Arena,
        lists: &mut Lists,
        objective: RouteObjective,
        node: usize,
        pred: u32,
        via: u32,
        t: f64,
        e: f64,
        bat: &[f64],
        step: Step<'_>,
    ) -> Option<u32> {
        let n = self.n_drones;
        // the arena keeps the drones' own batteries; the dominance lists the canonical form
        // (rotation: alike drones sorted, `rotation.rs`), which is `bat` itself otherwise
        let full = bat;
        let bat = step.dom.unwrap_or(bat);
        // the battery sum is a necessary condition for componentwise >= (rounding is monotone,
        // and every sum is taken in the same order), so it filters before the vector compare
        let sum: f64 = bat.iter().sum();
        let energy = objective == RouteObjective::Energy;
        // the rotation cost (s): a label whose assignment differs from another's may need one
        // more reassignment than it (docs/compose.md, "Rotation in flight"); 0 without
        let rot = (self.options.rotation_s(), step.code);
        let plain = !energy && rot.0 == 0.0 && n <= MAX_Q_DRONES;
        let slot = lists.slot_of(node);
        let Lists {
            lists: all,
            doomed,
            scale,
            ..
        } = lists;
        let scale = *scale;
        let list = &all[slot];
        let geq = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x >= y);
        // one pass over the node's labels (the list is an antichain of the weak dominance, so no
        // label both dominates the new one and is dominated by it: the removals found on the way
        // are applied only when the new label is kept). The cheap tests (battery sum, time,
        // energy) run branch-free over blocks of 8 labels (vectorised), and only the labels
        // that pass them have their battery vectors compared.
        // Newest block first: a label is most often dominated by one made shortly before it
        // (from the same expansions), and a dominated label ends the scan.
        doomed.clear();
        let len = list.sum.len();
        // the objective time with no rotation cost: an f32 filter on every component
        // ([`scan_plain`]); the other cases below, on f64 blocks of 8
        let blocks = if plain { 0 } else { len.div_ceil(8) };
        if plain && !scan_plain(list, n, t, bat, scale, doomed) {
            return None;
        }
        for blk in (0..blocks).rev() {
            let k0 = blk * 8;
            let m = (len - k0).min(8);
            let (os, ot) = (&list.sum[k0..k0 + m], &list.t[k0..k0 + m]);
            let (oe, oc) = (&list.e[k0..k0 + m], &list.code[k0..k0 + m]);
            // a constant trip count for full blocks, so the compiler vectorises them
            let (mut dom, mut rem) = if m == 8 {
                block_masks(
                    &os[..8],
                    &ot[..8],
                    &oe[..8],
                    &oc[..8],
                    (sum, t, e),
                    energy,
                    rot,
                )
            } else {
                block_masks(os, ot, oe, oc, (sum, t, e), energy, rot)
            };
            while dom != 0 {
                let k = k0 + dom.trailing_zeros() as usize;
                dom &= dom - 1;
                if geq(&list.bat[k * n..(k + 1) * n], bat) {
                    return None;
                }
            }
            while rem != 0 {
                let k = k0 + rem.trailing_zeros() as usize;
                rem &= rem - 1;
                if geq(bat, &list.bat[k * n..(k + 1) * n]) {
                    doomed.push(k as u32);
                }
            }
        }
        let list = &mut all[slot];
        // remove from the back so that each swap_remove moves a label that stays
        doomed.sort_unstable();
        for &k in doomed.iter().rev() {
            let k = k as usize;
            ar.labels[list.id[k] as usize].alive = false;
            list.swap_remove(k, n);
        }
        let id = ar.push(node as u32, pred, via, t, e, full);
        if let Some(sg) = step.sigma {
            ar.sigma.extend_from_slice(sg);
        }
        list.push(sum, t, e, step.code, bat, id, scale);
        Some(id)
    }
}

/// The scan of the objective time with no rotation cost (see `insert`): false when a label of
/// `list` dominates the new one (`t`, `bat`); else the positions of those the new one dominates
/// are pushed to `doomed`. `scale`: the lists' battery quantisation ([`quantise`]). Compiled
/// three times (baseline, AVX2, AVX-512; chosen at run time): it only compares, so every build
/// gives the same answer.
fn scan_plain(
    list: &NodeList,
    n: usize,
    t: f64,
    bat: &[f64],
    scale: f64,
    doomed: &mut Vec<u32>,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::atomic::{AtomicU8, Ordering as O};
        static ISA: AtomicU8 = AtomicU8::new(0);
        let mut isa = ISA.load(O::Relaxed);
        if isa == 0 {
            isa = if crate::shared::avx512() {
                3
            } else if std::arch::is_x86_feature_detected!("avx2") {
                2
            } else {
                1
            };
            ISA.store(isa, O::Relaxed);
        }
        // SAFETY: the CPU has the features of the build, checked above.
        match isa {
            3 => return unsafe { scan_plain_avx512(list, n, t, bat, scale, doomed) },
            2 => return unsafe { scan_plain_avx2(list, n, t, bat, scale, doomed) },
            _ => {}
        }
    }
    scan_plain_generic::<false>(list, n, t, bat, scale, doomed)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn scan_plain_avx512(
    list: &NodeList,
    n: usize,
    t: f64,
    bat: &[f64],
    scale: f64,
    doomed: &mut Vec<u32>,
) -> bool {
    scan_plain_generic::<true>(list, n, t, bat, scale, doomed)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scan_plain_avx2(
    list: &NodeList,
    n: usize,
    t: f64,
    bat: &[f64],
    scale: f64,
    doomed: &mut Vec<u32>,
) -> bool {
    scan_plain_generic::<false>(list, n, t, bat, scale, doomed)
}

/// [`block_masks_q`] in AVX-512 (F for the times, BW for the batteries): one compare a
/// component for the 32 lanes, straight into a mask (ordered compares on the times: NaN passes
/// none, as in the scalar code).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw")]
#[inline]
unsafe fn block_masks_q_avx512(ts: &[f32], qs: &[u16], t: f32, q: &[u16]) -> (u32, u32) {
    use std::arch::x86_64::{
        _mm512_cmp_epu16_mask, _mm512_cmp_ps_mask, _mm512_loadu_epi16, _mm512_loadu_ps,
        _mm512_set1_epi16, _mm512_set1_ps, _CMP_LE_OQ, _MM_CMPINT_NLT,
    };
    assert!(BLOCK == 32 && ts.len() >= BLOCK && qs.len() >= BLOCK * q.len());
    // SAFETY: the slices hold the lanes read, checked above; the CPU has AVX-512F and BW
    unsafe {
        let tv = _mm512_set1_ps(t);
        let (lo, hi) = (
            _mm512_loadu_ps(ts.as_ptr()),
            _mm512_loadu_ps(ts.as_ptr().add(16)),
        );
        let le = |a, b| _mm512_cmp_ps_mask::<_CMP_LE_OQ>(a, b) as u32;
        let mut dom = le(lo, tv) | (le(hi, tv) << 16);
        let mut rem = le(tv, lo) | (le(tv, hi) << 16);
        for (i, &b) in q.iter().enumerate() {
            if dom | rem == 0 {
                break;
            }
            let ob = _mm512_loadu_epi16(qs.as_ptr().add(i * BLOCK).cast::<i16>());
            let bv = _mm512_set1_epi16(b as i16);
            dom &= _mm512_cmp_epu16_mask::<_MM_CMPINT_NLT>(ob, bv);
            rem &= _mm512_cmp_epu16_mask::<_MM_CMPINT_NLT>(bv, ob);
        }
        (dom, rem)
    }
}

/// [`scan_plain`]'s body: the times as f32 (rounded to nearest) and the batteries quantised
/// ([`quantise`]), both monotone, so a label that dominates another passes every compare of
/// the block filter and no dominance is missed; [`BLOCK`] labels a block, component by
/// component ([`NodeList::t32`], [`NodeList::q16`]), newest block first; only a label that
/// passes them all is tested exactly (time, then the batteries). `AVX512`: the masks by
/// [`block_masks_q_avx512`] (only in the AVX-512 build).
#[inline(always)]
fn scan_plain_generic<const AVX512: bool>(
    list: &NodeList,
    n: usize,
    t: f64,
    bat: &[f64],
    scale: f64,
    doomed: &mut Vec<u32>,
) -> bool {
    let geq = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x >= y);
    let t32 = t as f32;
    let mut q = [0u16; MAX_Q_DRONES];
    for (o, &b) in q.iter_mut().zip(bat) {
        *o = quantise(b, scale);
    }
    let q = &q[..n];
    for blk in (0..list.sum.len().div_ceil(BLOCK)).rev() {
        let k0 = blk * BLOCK;
        let ts = &list.t32[k0..k0 + BLOCK];
        let qs = &list.q16[k0 * n..(k0 + BLOCK) * n];
        #[cfg(target_arch = "x86_64")]
        let (mut dom, mut rem) = if AVX512 {
            // SAFETY: AVX512 is true only in the AVX-512 build, which runs on CPUs that have it
            unsafe { block_masks_q_avx512(ts, qs, t32, q) }
        } else {
            block_masks_q(ts, qs, t32, q)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (mut dom, mut rem) = block_masks_q(ts, qs, t32, q);
        while dom != 0 {
            let k = k0 + dom.trailing_zeros() as usize;
            dom &= dom - 1;
            if list.t[k] <= t && geq(&list.bat[k * n..(k + 1) * n], bat) {
                return false;
            }
        }
        while rem != 0 {
            let k = k0 + rem.trailing_zeros() as usize;
            rem &= rem - 1;
            if t <= list.t[k] && geq(bat, &list.bat[k * n..(k + 1) * n]) {
                doomed.push(k as u32);
            }
        }
    }
    true
}

/// A battery (J) as 16 bits, `floor(b * scale)` clamped to 0..=65535 (NaN: 0): monotone, so
/// `a >= b` implies `quantise(a) >= quantise(b)`. `scale` is `65535 / the largest capacity`
/// ([`Lists::new`]): steps of 1/65535 of a battery.
#[inline(always)]
fn quantise(b: f64, scale: f64) -> u16 {
    (b * scale) as u16 // `as` floors toward zero and saturates: 0 below, 65535 above, NaN 0
}

/// How a new label came to be, beyond its battery: the canonical battery vector its dominance
/// test reads (None: the battery itself) and, in a rotating search, the assignment flown on its
/// service (stored in the arena; `None` in the fixed assignment's searches).
///
/// `code` says which labels' assignments are the same for the rotation cost: two labels of
/// equal codes need no reassignment between them, [`FREE_CODE`] (the start, a charge) needs none
/// to any, and any other pair may need one. 0 for every label when no rotation is charged.
#[derive(Clone, Copy, Default)]
pub(super) struct Step<'a> {
    pub(super) dom: Option<&'a [f64]>,
    pub(super) sigma: Option<&'a [u8]>,
    pub(super) code: u64,
}

/// Bit `j` set in the first mask: label `j` of the block may dominate the new label (battery
/// sum, time and, for the energy objective, energy); in the second: the new label may dominate
/// it. The battery vectors decide.
///
/// With a rotation cost `r` (`rot = (r, new label's code)`), a label dominates another in time
/// only if it is ahead by `r` too, unless it needs no reassignment to fly on as the other does
/// (equal codes, or it is [`FREE_CODE`]): it can always reassign once, to the other's
/// assignment, and then follow the other's continuation, whose later reassignments it shares.
/// `r = 0` adds `+0.0` (the same comparisons).
#[inline(always)]
fn block_masks(
    os: &[f64],
    ot: &[f64],
    oe: &[f64],
    oc: &[u64],
    (sum, t, e): (f64, f64, f64),
    energy: bool,
    (r, code): (f64, u64),
) -> (u32, u32) {
    let (mut dom, mut rem) = (0u32, 0u32);
    for j in 0..os.len() {
        let (a, b) = if energy {
            (oe[j] <= e, e <= oe[j])
        } else {
            (true, true)
        };
        let same = oc[j] == code;
        let pen_old = if same | (oc[j] == FREE_CODE) { 0.0 } else { r };
        let pen_new = if same | (code == FREE_CODE) { 0.0 } else { r };
        dom |= (((os[j] >= sum) & (ot[j] + pen_old <= t) & a) as u32) << j;
        rem |= (((sum >= os[j]) & (t + pen_new <= ot[j]) & b) as u32) << j;
    }
    (dom, rem)
}

/// Labels per block of [`NodeList::t32`] and [`NodeList::q16`].
const BLOCK: usize = 32;
/// The quantised filter serves swarms of up to this many drones (larger ones take the f64
/// blocks).
const MAX_Q_DRONES: usize = 16;

/// [`block_masks`] for the objective time with no rotation cost (energy plays no part, and
/// every penalty is 0), on one block: `ts` its times as f32, `qs` its quantised batteries,
/// drone by drone. Bit `j` of the first mask: label `j` may dominate the new label (`t`, `q`:
/// time `<=` and every battery `>=`); of the second: the new label may dominate it. Empty lanes
/// hold a NaN time, which passes no comparison.
#[inline(always)]
fn block_masks_q(ts: &[f32], qs: &[u16], t: f32, q: &[u16]) -> (u32, u32) {
    let ts: &[f32; BLOCK] = ts[..BLOCK].try_into().expect("BLOCK times");
    let (mut dom, mut rem) = (0u32, 0u32);
    for (j, &x) in ts.iter().enumerate() {
        dom |= ((x <= t) as u32) << j;
        rem |= ((t <= x) as u32) << j;
    }
    for (i, &b) in q.iter().enumerate() {
        if dom | rem == 0 {
            break;
        }
        let ob: &[u16; BLOCK] = qs[i * BLOCK..(i + 1) * BLOCK]
            .try_into()
            .expect("BLOCK lanes");
        let (mut d, mut r) = (0u32, 0u32);
        for (j, &x) in ob.iter().enumerate() {
            d |= ((x >= b) as u32) << j;
            r |= ((b >= x) as u32) << j;
        }
        dom &= d;
        rem &= r;
    }
    (dom, rem)
}

/// The dominance lists of one search: per node its labels that no other label there dominates,
/// with what the dominance test reads stored inline and contiguous (battery sum, time, energy,
/// and the battery vector), so a test never reaches into the arena.
pub(super) struct Lists {
    /// Per node: its list's index in `lists` (NONE: no list yet).
    slot: Vec<u32>,
    /// The lists in use are `lists[..used]`, of the nodes `nodes`; the rest are empty ones kept
    /// from an earlier search (see [`Lists::new`]).
    lists: Vec<NodeList>,
    used: usize,
    nodes: Vec<u32>,
    /// Scratch: the positions a new label dominates.
    doomed: Vec<u32>,
    /// The batteries' quantisation for the filter ([`quantise`]).
    scale: f64,
}

#[derive(Default)]
struct NodeList {
    /// Battery sum, time and energy per label (separate arrays: the tests run on blocks).
    sum: Vec<f64>,
    t: Vec<f64>,
    e: Vec<f64>,
    /// The filter of the objective time, in blocks of [`BLOCK`] labels: the times as f32
    /// (rounded to nearest; NaN in the lanes past the last label), and the batteries quantised
    /// ([`quantise`]), block `b`'s at `b * BLOCK * n`, drone 0's lanes first.
    t32: Vec<f32>,
    q16: Vec<u16>,
    /// The rotation code per label ([`Step::code`]).
    code: Vec<u64>,
    /// The battery vectors, `n` per label.
    bat: Vec<f64>,
    id: Vec<u32>,
}

impl NodeList {
    /// Empties the list, keeping its allocations.
    fn clear(&mut self) {
        self.sum.clear();
        self.t.clear();
        self.e.clear();
        self.t32.clear();
        self.q16.clear();
        self.code.clear();
        self.bat.clear();
        self.id.clear();
    }

    #[allow(clippy::too_many_arguments)]
    fn push(&mut self, sum: f64, t: f64, e: f64, code: u64, bat: &[f64], id: u32, scale: f64) {
        let k = self.sum.len();
        let n = bat.len();
        let (blk, lane) = (k / BLOCK, k % BLOCK);
        if lane == 0 {
            self.t32.resize((blk + 1) * BLOCK, f32::NAN);
            self.q16.resize((blk + 1) * BLOCK * n, 0);
        }
        self.t32[k] = t as f32;
        for (i, &b) in bat.iter().enumerate() {
            self.q16[blk * BLOCK * n + i * BLOCK + lane] = quantise(b, scale);
        }
        self.sum.push(sum);
        self.t.push(t);
        self.e.push(e);
        self.code.push(code);
        self.bat.extend_from_slice(bat);
        self.id.push(id);
    }

    fn swap_remove(&mut self, k: usize, n: usize) {
        let last = self.sum.len() - 1;
        if k != last {
            self.bat.copy_within(last * n..(last + 1) * n, k * n);
        }
        self.bat.truncate(last * n);
        let at = |k: usize| (k / BLOCK) * BLOCK * n + k % BLOCK;
        let (to, from) = (at(k), at(last));
        self.t32[k] = self.t32[last];
        self.t32[last] = f32::NAN;
        for i in 0..n {
            self.q16[to + i * BLOCK] = self.q16[from + i * BLOCK];
        }
        if last.is_multiple_of(BLOCK) {
            self.t32.truncate(last);
            self.q16.truncate(last * n);
        }
        self.sum.swap_remove(k);
        self.t.swap_remove(k);
        self.e.swap_remove(k);
        self.code.swap_remove(k);
        self.id.swap_remove(k);
    }
}

/// Searches whose lists are kept for the thread's next search, at most: larger ones are freed.
const POOL_MAX_NODES: usize = 1 << 16;
const POOL_MAX_LABELS: usize = 1 << 18;

thread_local! {
    /// The emptied lists of this thread's last search (see [`Lists::new`]).
    static POOL: std::cell::RefCell<Option<Lists>> = const { std::cell::RefCell::new(None) };
}

impl Lists {
    /// The lists of a search over `n_nodes` nodes of drones whose largest capacity is
    /// `max_full` (J): the filter's batteries step by 1/65535 of it. Empty lists come from the
    /// thread's last search when it was small enough (`POOL_MAX_*`), allocations and all: a
    /// search of a few hundred labels spent a sixth of its time allocating and freeing its
    /// lists' arrays (Copenhagen). The lists hold nothing of it: each was emptied.
    pub(super) fn new(n_nodes: usize, max_full: f64) -> Lists {
        let scale = if max_full > 0.0 && max_full.is_finite() {
            65535.0 / max_full
        } else {
            0.0 // every battery 0: the filter passes every label to the exact test
        };
        let mut l = POOL.with(|p| p.borrow_mut().take()).unwrap_or(Lists {
            slot: vec![],
            lists: Vec::new(),
            used: 0,
            nodes: vec![],
            doomed: Vec::new(),
            scale,
        });
        if l.slot.len() != n_nodes {
            l.slot = vec![NONE; n_nodes];
        }
        l.scale = scale;
        l
    }

    /// The index of `node`'s list in `lists` (made empty on first use).
    fn slot_of(&mut self, node: usize) -> usize {
        if self.slot[node] == NONE {
            self.slot[node] = self.used as u32;
            if self.used == self.lists.len() {
                self.lists.push(NodeList::default());
            }
            self.used += 1;
            self.nodes.push(node as u32);
        }
        self.slot[node] as usize
    }
}

impl Drop for Lists {
    /// Empties the lists and keeps them for the thread's next search, unless they are large.
    fn drop(&mut self) {
        let labels: usize = self.lists[..self.used].iter().map(|l| l.id.len()).sum();
        if self.used > POOL_MAX_NODES || labels > POOL_MAX_LABELS || self.slot.is_empty() {
            return;
        }
        // (the pool holds one: the later of two searches alive at once frees its own)
        let free = POOL
            .try_with(|p| p.try_borrow().is_ok_and(|b| b.is_none()))
            .unwrap_or(false);
        if !free {
            return;
        }
        for l in &mut self.lists[..self.used] {
            l.clear();
        }
        for &x in &self.nodes {
            self.slot[x as usize] = NONE;
        }
        self.nodes.clear();
        self.used = 0;
        self.doomed.clear();
        let kept = Lists {
            slot: std::mem::take(&mut self.slot),
            lists: std::mem::take(&mut self.lists),
            used: 0,
            nodes: std::mem::take(&mut self.nodes),
            doomed: std::mem::take(&mut self.doomed),
            scale: self.scale,
        };
        // (a thread being torn down has no pool left: the lists are freed then, after the
        // borrow ends)
        let mut kept = Some(kept);
        let _ = POOL.try_with(|p| {
            if let Ok(mut b) = p.try_borrow_mut() {
                if b.is_none() {
                    *b = kept.take();
                }
            }
        });
        drop(kept);
    }
}

impl Lists {
    /// Puts the start label in (no dominance test: the lists are empty); `dom`: its battery's
    /// canonical form when it is not the battery itself, `code` its rotation code (see [`Step`]).
    pub(super) fn push_start(&mut self, ar: &Arena, id: u32, dom: Option<&[f64]>, code: u64) {
        let l = &ar.labels[id as usize];
        let bat = dom.unwrap_or(ar.battery(id));
        let node = l.node as usize;
        let sum: f64 = bat.iter().sum();
        let (t, e) = (l.t, l.e);
        let slot = self.slot_of(node);
        self.lists[slot].push(sum, t, e, code, bat, id, self.scale);
    }
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Label {
    pub(super) node: u32,
    pub(super) pred: u32,
    /// Service flown to get here, or CHARGE, or NONE for the start.
    pub(super) via: u32,
    pub(super) t: f64,
    pub(super) e: f64,
    pub(super) alive: bool,
}

pub(super) struct Arena {
    pub(super) n: usize,
    pub(super) labels: Vec<Label>,
    pub(super) battery: Vec<f64>,
    /// Rotating searches: the assignment of each label's service, `n` per label (the start's
    /// and charges' entries are [`FREE`]); empty otherwise.
    pub(super) sigma: Vec<u8>,
}

impl Arena {
    pub(super) fn new(n: usize) -> Arena {
        Arena {
            n,
            labels: Vec::new(),
            battery: Vec::new(),
            sigma: Vec::new(),
        }
    }

    pub(super) fn push(
        &mut self,
        node: u32,
        pred: u32,
        via: u32,
        t: f64,
        e: f64,
        bat: &[f64],
    ) -> u32 {
        let id = self.labels.len() as u32;
        self.labels.push(Label {
            node,
            pred,
            via,
            t,
            e,
            alive: true,
        });
        self.battery.extend_from_slice(bat);
        id
    }

    /// The assignment flown on label `l`'s service (rotating searches only).
    #[inline]
    pub(super) fn sigma(&self, l: u32) -> Option<&[u8]> {
        let k = l as usize * self.n;
        self.sigma.get(k..k + self.n)
    }

    #[inline]
    pub(super) fn battery(&self, l: u32) -> &[f64] {
        let k = l as usize * self.n;
        &self.battery[k..k + self.n]
    }

    /// Asks the CPU to bring label `l` and its battery into cache (a hint: no effect on any
    /// value, and none at all off x86-64). The search calls it for the label it pops next.
    #[inline]
    pub(super) fn prefetch(&self, l: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let (k, b) = (l as usize, l as usize * self.n);
            if k < self.labels.len() && b < self.battery.len() {
                // SAFETY: a prefetch reads nothing and never faults; both pointers are in bounds
                unsafe {
                    _mm_prefetch::<_MM_HINT_T0>(self.labels.as_ptr().add(k).cast::<i8>());
                    _mm_prefetch::<_MM_HINT_T0>(self.battery.as_ptr().add(b).cast::<i8>());
                }
            }
        }
    }
}

/// Min-heap entry on one float key.
#[derive(Debug, Clone, Copy)]
pub(super) struct Key1(pub(super) f64, pub(super) u32);

impl PartialEq for Key1 {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key1 {}
impl PartialOrd for Key1 {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key1 {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}

/// Min-heap entry on two float keys (lexicographic), then the label id (older first).
#[derive(Debug, Clone, Copy)]
pub(super) struct Key2(pub(super) f64, pub(super) f64, pub(super) u32);

impl PartialEq for Key2 {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Key2 {}
impl PartialOrd for Key2 {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Key2 {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0)
            .then_with(|| o.1.total_cmp(&self.1))
            .then_with(|| o.2.cmp(&self.2))
    }
}

/// A 4-ary max-heap (the greatest by `Ord` first, as [`std::collections::BinaryHeap`]; the
/// keys above order the least key greatest). The label search's heap holds up to millions of
/// entries: four children a level halve the levels, and so the cache misses, of a pop. Any
/// correct heap pops a strict total order (the label id breaks every tie) in the same sequence,
/// so the search is the same.
pub(super) struct QuadHeap<T> {
    data: Vec<T>,
}

impl<T: Ord + Copy> QuadHeap<T> {
    pub(super) fn new() -> Self {
        QuadHeap { data: Vec::new() }
    }

    pub(super) fn push(&mut self, x: T) {
        let mut i = self.data.len();
        self.data.push(x);
        while i > 0 {
            let p = (i - 1) / 4;
            if self.data[p] >= x {
                break;
            }
            self.data[i] = self.data[p];
            i = p;
        }
        self.data[i] = x;
    }

    /// The least entry, without taking it.
    pub(super) fn peek(&self) -> Option<&T> {
        self.data.first()
    }

    pub(super) fn pop(&mut self) -> Option<T> {
        let last = self.data.pop()?;
        if self.data.is_empty() {
            return Some(last);
        }
        let top = self.data[0];
        let len = self.data.len();
        let mut i = 0;
        loop {
            let c = 4 * i + 1;
            if c >= len {
                break;
            }
            let mut m = c;
            for k in c + 1..(c + 4).min(len) {
                if self.data[k] > self.data[m] {
                    m = k;
                }
            }
            if self.data[m] <= last {
                break;
            }
            self.data[i] = self.data[m];
            i = m;
        }
        self.data[i] = last;
        Some(top)
    }

    pub(super) fn extend(&mut self, xs: impl IntoIterator<Item = T>) {
        for x in xs {
            self.push(x);
        }
    }
}

#[cfg(test)]
mod heap_tests {
    use super::{Key2, QuadHeap};
    use std::collections::BinaryHeap;

    /// The 4-ary heap pops what `BinaryHeap` pops, in the same order, with pushes and pops
    /// interleaved and equal keys broken by the id.
    #[test]
    fn quad_heap_pops_as_the_binary_heap() {
        let mut rnd = crate::testutil::Rng(0x9E37_79B9_7F4A_7C15);
        let (mut a, mut b) = (QuadHeap::new(), BinaryHeap::new());
        let mut id = 0u32;
        for round in 0..20_000 {
            if rnd.below(3) > 0 || round < 50 {
                let k = Key2(rnd.below(40) as f64, rnd.below(3) as f64, id);
                id += 1;
                a.push(k);
                b.push(k);
            } else {
                let (x, y) = (a.pop(), b.pop());
                assert_eq!(x.map(|k| k.2), y.map(|k| k.2));
            }
        }
        while let Some(y) = b.pop() {
            assert_eq!(a.pop().map(|k| k.2), Some(y.2));
        }
        assert!(a.pop().is_none());
    }
}

#[cfg(test)]
mod scan_tests {
    use super::{scan_plain, scan_plain_generic, NodeList};
    use crate::compose::tests::xorshift;

    /// The plain dominance scan against the definition, on random lists (pushes and removals,
    /// values that tie or differ below f32's resolution, 1-7 drones), in every build the CPU
    /// has: the same verdict and, when the new label is kept, the same labels it dominates.
    #[test]
    fn every_build_scans_as_the_definition() {
        let mut rnd = xorshift(4242);
        let mut checked = (0, 0, 0);
        for case in 0..400 {
            let n = 1 + case % 7;
            // batteries up to 1,500 J: a scale that makes steps of about 0.02 J, and some
            // cases with none (every battery 0 to the filter)
            let scale = if case % 9 == 0 { 0.0 } else { 65535.0 / 1500.0 };
            let mut list = NodeList::default();
            let len = (rnd() % 90) as usize;
            let val = |rnd: &mut dyn FnMut() -> u64| -> f64 {
                let base = (rnd() % 8) as f64 * 100.0;
                match rnd() % 4 {
                    0 => base,
                    1 => base + 1e-9, // the same f32 and 16 bits, another f64
                    _ => base + (rnd() % 1000) as f64 * 0.1,
                }
            };
            for id in 0..len as u32 {
                let bat: Vec<f64> = (0..n).map(|_| val(&mut rnd)).collect();
                let t = val(&mut rnd);
                list.push(bat.iter().sum(), t, 0.0, 0, &bat, id, scale);
                if rnd().is_multiple_of(5) {
                    let k = (rnd() % list.sum.len() as u64) as usize;
                    list.swap_remove(k, n);
                }
            }
            for _ in 0..20 {
                let bat: Vec<f64> = (0..n).map(|_| val(&mut rnd)).collect();
                let t = val(&mut rnd);
                let m = list.sum.len();
                let geq = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x >= y);
                let dominated =
                    (0..m).any(|k| list.t[k] <= t && geq(&list.bat[k * n..(k + 1) * n], &bat));
                let mut want: Vec<u32> = (0..m as u32)
                    .filter(|&k| {
                        let k = k as usize;
                        t <= list.t[k] && geq(&bat, &list.bat[k * n..(k + 1) * n])
                    })
                    .collect();
                want.sort_unstable();
                let mut runs: Vec<(&str, bool, Vec<u32>)> = vec![];
                let mut d = vec![];
                let kept = scan_plain_generic::<false>(&list, n, t, &bat, scale, &mut d);
                runs.push(("generic", kept, d));
                let mut d = vec![];
                runs.push(("dispatch", scan_plain(&list, n, t, &bat, scale, &mut d), d));
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx2") {
                        let mut d = vec![];
                        // SAFETY: the CPU has AVX2
                        let kept =
                            unsafe { super::scan_plain_avx2(&list, n, t, &bat, scale, &mut d) };
                        runs.push(("avx2", kept, d));
                    }
                    if crate::shared::avx512() {
                        let mut d = vec![];
                        // SAFETY: the CPU has the AVX-512 of the build
                        let kept =
                            unsafe { super::scan_plain_avx512(&list, n, t, &bat, scale, &mut d) };
                        runs.push(("avx512", kept, d));
                        checked.2 += 1;
                    }
                }
                for (name, kept, mut d) in runs {
                    assert_eq!(kept, !dominated, "{name}, case {case}");
                    if kept {
                        d.sort_unstable();
                        assert_eq!(d, want, "{name}, case {case}");
                    }
                }
                checked.0 += usize::from(dominated);
                checked.1 += usize::from(!dominated && !want.is_empty());
            }
        }
        // both outcomes are exercised, often
        assert!(checked.0 > 500 && checked.1 > 300, "{checked:?}");
    }
}

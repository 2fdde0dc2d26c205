//! The priority queues of the Dijkstras: a radix heap over the station graph (`RadixHeap`), and
//! a binary heap of packed 32-bit keys over the network's nodes (`BinaryNodeHeap`: `bounds.rs`,
//! `region.rs`).
//!
//! A Dijkstra pops its keys in order and pushes no key below the last one popped, so a
//! *monotone* queue is enough (Ahuja, Mehlhorn, Orlin and Tarjan, *Faster algorithms for the
//! shortest path problem*, J. ACM 1990). The keys are distances `>= 0` as f64, whose bit patterns
//! order as the numbers do. An entry sits in the bucket of the highest bit in which its key
//! differs from the last key popped; a pop takes bucket 0 (keys equal to the last), and when it
//! is empty it moves the entries of the lowest non-empty bucket down around their least key.
//! Each entry moves at most 64 times and mostly once or twice: cheaper than a binary heap's
//! sift down to the bottom and back on every pop, which took half of the station graph's build.
//!
//! Entries of equal keys pop in no fixed order. The distances a Dijkstra computes do not depend
//! on it (each is the least of the same sums), only the order in which it reaches the nodes.

/// A monotone min-queue of `(key, node)`: see the module. Keys must be `>= 0` (not NaN) and no
/// key pushed may be below the last key popped (checked in debug builds).
pub(super) struct RadixHeap {
    last: u64,
    /// Bit `i` set: `buckets[i]` is not empty.
    mask: u128,
    buckets: [Vec<(u64, u32)>; 65],
}

impl Default for RadixHeap {
    fn default() -> Self {
        RadixHeap {
            last: 0,
            mask: 0,
            buckets: std::array::from_fn(|_| Vec::new()),
        }
    }
}

impl RadixHeap {
    #[inline]
    fn bucket(k: u64, last: u64) -> usize {
        (64 - (k ^ last).leading_zeros()) as usize
    }

    /// Adds `node` with key `d` (`>= 0`, at least the last key popped).
    #[inline]
    pub(super) fn push(&mut self, d: f64, node: u32) {
        let k = (d + 0.0).to_bits(); // -0.0 -> +0.0
        debug_assert!(
            d >= 0.0 && k >= self.last,
            "radix heap: {d} after {}",
            f64::from_bits(self.last)
        );
        let b = Self::bucket(k, self.last);
        self.buckets[b].push((k, node));
        self.mask |= 1 << b;
    }

    /// The entry of least key (ties in no fixed order), or None when empty.
    #[inline]
    pub(super) fn pop(&mut self) -> Option<(f64, u32)> {
        if self.mask & 1 == 0 {
            if self.mask == 0 {
                return None;
            }
            let i = self.mask.trailing_zeros() as usize;
            let moved = std::mem::take(&mut self.buckets[i]);
            self.mask &= !(1 << i);
            let least = moved
                .iter()
                .map(|e| e.0)
                .min()
                .expect("a set bit: not empty");
            self.last = least;
            for &e in &moved {
                let b = Self::bucket(e.0, least);
                self.buckets[b].push(e);
                self.mask |= 1 << b;
            }
            let mut moved = moved;
            moved.clear();
            self.buckets[i] = moved; // keep its allocation
        }
        let b0 = &mut self.buckets[0];
        let (k, node) = b0.pop().expect("bit 0 set: not empty");
        if b0.is_empty() {
            self.mask &= !1;
        }
        Some((f64::from_bits(k), node))
    }
}

/// The key of distance `d` (`>= 0`, not NaN) in a [`BinaryNodeHeap`]: `d` rounded to the nearest
/// f32, whose bit pattern orders as the numbers do. Rounding is monotone, so `a <= b` gives
/// `key(a) <= key(b)`.
#[inline]
pub(super) fn node_key(d: f64) -> u32 {
    ((d + 0.0) as f32).to_bits() // -0.0 -> +0.0
}

/// One service's relaxation in a search over lanes (`region.rs`, `Composer::target_lanes`):
/// `dy[l] = d[l] + w[l]` where that is below `dy[l]` and within `limit[l]`; true when a lane
/// dropped.
#[inline]
pub(super) fn relax_lanes(d: &[f64], w: &[f64], limit: &[f64], dy: &mut [f64]) -> bool {
    let mut lower = false;
    for (((&dl, &wl), &lim), dyl) in d.iter().zip(w).zip(limit).zip(dy.iter_mut()) {
        let v = dl + wl;
        // branch free: which lanes drop is not predictable
        let take = (v <= lim) & (v < *dyl);
        *dyl = if take { v } else { *dyl };
        lower |= take;
    }
    lower
}

/// A queue of nodes by 32-bit key, as the label-correcting searches over lanes use it
/// ([`BinaryNodeHeap`]).
pub(super) trait NodeQueue {
    /// Adds `node` with key `k`.
    fn push(&mut self, k: u32, node: u32);

    /// Queues `node` again at `key` (raised to `last`, the key just popped) unless its live
    /// entry, of key `*live` (`u32::MAX`: none), is already as low; `*live` is then the new key.
    #[inline]
    fn requeue(&mut self, live: &mut u32, key: u32, last: u32, node: u32) {
        let k = key.max(last);
        if k < *live {
            *live = k;
            self.push(k, node);
        }
    }
}

impl NodeQueue for BinaryNodeHeap {
    #[inline]
    fn push(&mut self, k: u32, node: u32) {
        BinaryNodeHeap::push(self, k, node)
    }
}

/// The queue of the node searches (`bounds.rs`: a target's bounds and the first search of a
/// station's region; `region.rs`: the region's lanes): a binary heap of entries packing a
/// 32-bit key (the distance rounded to an f32, [`node_key`]) with the node into one u64.
///
/// Keys of nearby distances may be equal, so the distances pop only *nearly* in order: the
/// search that uses it reads each popped node's distance from its own array, skips an entry
/// whose key is above that distance's (a later push superseded it), and relaxes from the
/// current distance, pushing again every node whose distance drops. That is label correcting,
/// and when the queue is empty every distance is the least sum over paths, the value a Dijkstra
/// gives: every drop is relaxed from after it happened.
///
/// On the few thousand nodes of such a search it pops faster than the 32-bit radix heap it
/// replaced, whose buckets were redistributed at every new least key: Copenhagen's 10,000
/// requests on one thread 5.9-6.2 s against 6.2-7.6 s, Porto's preparation on one thread
/// 7.9-9.4 s against 8.3-11.1 s (three alternating runs each, the machine in a slow spell; the
/// region's lanes alone, earlier: 7.12 s against 7.37 s).
#[derive(Default)]
pub(super) struct BinaryNodeHeap {
    heap: std::collections::BinaryHeap<std::cmp::Reverse<u64>>,
}

impl BinaryNodeHeap {
    /// Adds `node` with key `k`.
    #[inline]
    pub(super) fn push(&mut self, k: u32, node: u32) {
        self.heap
            .push(std::cmp::Reverse(((k as u64) << 32) | node as u64));
    }

    /// Empties the heap (keeps its memory).
    pub(super) fn clear(&mut self) {
        self.heap.clear();
    }

    /// An entry of least key as `(key, node)`, or None when empty.
    #[inline]
    pub(super) fn pop(&mut self) -> Option<(u32, u32)> {
        let e = self.heap.pop()?.0;
        Some(((e >> 32) as u32, e as u32))
    }
}

#[cfg(test)]
mod tests {
    use super::{node_key, BinaryNodeHeap, RadixHeap};
    use crate::compose::tests::xorshift;

    /// A Dijkstra-like run (each push at least the last pop, many equal keys, zeros and -0.0)
    /// pops the keys a sorted list gives, and every pushed node once.
    #[test]
    fn pops_keys_in_order() {
        let mut rnd = xorshift(99);
        for round in 0..20 {
            let mut h = RadixHeap::default();
            let (mut last, mut pushed, mut popped) = (0.0f64, vec![], vec![]);
            let mut id = 0u32;
            for _ in 0..2_000 {
                let r = rnd();
                if !r.is_multiple_of(3) || popped.len() == pushed.len() {
                    let w = match r % 7 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => (r % 5) as f64,
                        _ => (r % 1_000_003) as f64 * 1e-3 * (1 + round) as f64,
                    };
                    h.push(last + w, id);
                    pushed.push((last + w, id));
                    id += 1;
                } else {
                    let (d, x) = h.pop().expect("not empty");
                    assert!(d >= last, "{d} after {last}");
                    last = d;
                    popped.push((d, x));
                }
            }
            while let Some(e) = h.pop() {
                assert!(e.0 >= last);
                last = e.0;
                popped.push(e);
            }
            let key = |e: &(f64, u32)| (e.0.to_bits(), e.1);
            let (mut a, mut b) = (pushed.clone(), popped.clone());
            a.sort_by_key(key);
            b.sort_by_key(key);
            assert_eq!(
                a.iter().map(key).collect::<Vec<_>>(),
                b.iter().map(key).collect::<Vec<_>>()
            );
            assert!(h.pop().is_none());
        }
    }

    /// The node heap pops its keys in order, every pushed node once, under the same Dijkstra-like
    /// run (pushes at least the last pop, many equal keys, zeros and -0.0), and again after a
    /// `clear`.
    #[test]
    fn node_heap_pops_keys_in_order() {
        let mut rnd = xorshift(7);
        let mut h = BinaryNodeHeap::default();
        for round in 0..20 {
            h.clear();
            let (mut last, mut pushed, mut popped) = (0u32, vec![], vec![]);
            let mut id = 0u32;
            for _ in 0..2_000 {
                let r = rnd();
                if !r.is_multiple_of(3) || popped.len() == pushed.len() {
                    let w = match r % 7 {
                        0 => 0.0,
                        1 => -0.0,
                        2 => (r % 5) as f64,
                        _ => (r % 1_000_003) as f64 * 1e-3 * (1 + round) as f64,
                    };
                    let k = node_key(f32::from_bits(last) as f64 + w);
                    h.push(k, id);
                    pushed.push((k, id));
                    id += 1;
                } else {
                    let (k, x) = h.pop().expect("not empty");
                    assert!(k >= last, "{k} after {last}");
                    last = k;
                    popped.push((k, x));
                }
            }
            while let Some(e) = h.pop() {
                assert!(e.0 >= last);
                last = e.0;
                popped.push(e);
            }
            let (mut a, mut b) = (pushed.clone(), popped.clone());
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b);
            assert!(h.pop().is_none());
        }
    }

    /// Keys order as the distances do.
    #[test]
    fn node_keys_are_monotone() {
        let mut rnd = xorshift(11);
        for _ in 0..10_000 {
            let a = (rnd() % 10_000_000) as f64 * 1e-3;
            let b = a + (rnd() % 1000) as f64 * 1e-9;
            assert!(node_key(a) <= node_key(b), "{a} {b}");
        }
        assert_eq!(node_key(-0.0), node_key(0.0));
    }
}

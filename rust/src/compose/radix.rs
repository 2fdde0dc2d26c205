//! A radix heap: the priority queue of the reverse Dijkstras (`bounds.rs`, `region.rs`).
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

    /// Empties the queue (keeping its allocations), ready for a new search from key 0.
    pub(super) fn clear(&mut self) {
        let mut m = self.mask;
        while m != 0 {
            let i = m.trailing_zeros() as usize;
            self.buckets[i].clear();
            m &= m - 1;
        }
        self.mask = 0;
        self.last = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::RadixHeap;
    use crate::compose::tests::xorshift;

    /// A Dijkstra-like run (each push at least the last pop, many equal keys, zeros and -0.0)
    /// pops the keys a sorted list gives, and every pushed node once.
    #[test]
    fn pops_keys_in_order() {
        let mut rnd = xorshift(99);
        let mut h = RadixHeap::default();
        for round in 0..20 {
            h.clear();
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
}

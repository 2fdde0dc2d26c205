//! Reading arrays that another thread may write meanwhile.
//!
//! The bindings hand the core numpy buffers with the GIL released, so a second Python thread can
//! write into them during a call. The core never trusts a value it has not checked: each value
//! of such an array is read exactly once into a local ([`read_once`]), checked, and only that
//! local is used (a volatile read, so the compiler cannot read the buffer a second time in place
//! of the local). Small inputs (a network, a table, charge jobs) are copied instead, and the
//! copies are checked and used.

/// `xs[k]`, read once (bounds-checked).
#[inline(always)]
pub(crate) fn read_once<T: Copy>(xs: &[T], k: usize) -> T {
    let p: *const T = &xs[k];
    // SAFETY: `p` points into `xs` (the index was checked above) and is aligned and initialised.
    unsafe { std::ptr::read_volatile(p) }
}

/// `out[q] = xs[k0 + q]` for every `q < out.len()`, each value read once (bounds-checked), as
/// [`read_once`] reads it, but four 8-byte values to a volatile load (one vector load on
/// x86-64), the rest one by one.
#[inline(always)]
pub(crate) fn read_into<T: Copy>(xs: &[T], k0: usize, out: &mut [T]) {
    const { assert!(std::mem::size_of::<T>() == 8, "8-byte values") };
    let src = &xs[k0..k0 + out.len()];
    let mut q = 0;
    while q + 4 <= out.len() {
        // SAFETY: q + 4 <= src.len(), so the 32 bytes read are in `src` (initialised values),
        // and the 32 written in `out`; `Chunk` has alignment 1. Any 32 bytes are a valid
        // `Chunk`, and four valid T's bytes are four valid T (T: Copy, 8 bytes each).
        unsafe {
            let v = std::ptr::read_volatile(src.as_ptr().add(q).cast::<Chunk>());
            std::ptr::write_unaligned(out.as_mut_ptr().add(q).cast::<Chunk>(), v);
        }
        q += 4;
    }
    for (r, x) in out.iter_mut().enumerate().skip(q) {
        *x = read_once(src, r);
    }
}

/// Whether the CPU has the AVX-512 extensions the kernels' widest builds are compiled for (F,
/// BW, DQ and VL, with POPCNT; the kernels choose their build at run time).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx512() -> bool {
    std::arch::is_x86_feature_detected!("popcnt")
        && std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512bw")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("avx512vl")
}

/// 32 bytes with alignment 1: a vector register's worth (an unaligned vector load and store).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
#[repr(C, packed)]
struct Chunk(std::arch::x86_64::__m256i);
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy)]
#[repr(C, packed)]
struct Chunk([u64; 4]);

#[cfg(test)]
mod tests {
    use super::read_into;

    #[test]
    fn read_into_copies_every_value_at_every_offset_and_length() {
        let xs: Vec<f64> = (0..23).map(|k| k as f64 * 1.5 - 3.0).collect();
        let ds: Vec<i64> = (0..23).map(|k| i64::MIN + 7 * k).collect();
        for k0 in 0..xs.len() {
            for m in 0..=xs.len() - k0 {
                let mut out = vec![f64::NAN; m];
                read_into(&xs, k0, &mut out);
                assert_eq!(out, xs[k0..k0 + m], "f64 at {k0}, {m} values");
                let mut out = vec![0i64; m];
                read_into(&ds, k0, &mut out);
                assert_eq!(out, ds[k0..k0 + m], "i64 at {k0}, {m} values");
            }
        }
    }

    #[test]
    #[should_panic]
    fn read_into_checks_its_bounds() {
        let xs = [1.0f64; 8];
        let mut out = [0.0; 5];
        read_into(&xs, 4, &mut out);
    }
}

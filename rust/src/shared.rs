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

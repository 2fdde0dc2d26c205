//! A block's per-service facts of the aggregate's fast path (a submodule of
//! `aggregate::kernel`): whether each service flies, its slot and its energy, in a baseline
//! build and in AVX2 and AVX-512 lanes (the same bits), and the AVX-512 counts per slot.

use super::B;

/// A block's inputs of [`fly_energy`]: per service its word and class, its travel time (s), and
/// the swarm's power (W) per class.
pub(super) struct FlyIn<'a> {
    pub(super) bits: &'a [u64; B],
    pub(super) key: &'a [u32; B],
    pub(super) tt: &'a [f64],
    pub(super) power: &'a [f64; 32],
}

/// Per service `q` in `from..tt.len()` of a block: `slot[q] = 2 key + flies` (bit `key` of
/// `bits[q]`), and `add[q]` its energy `tt[q] * power[key]` (J) when it flies, else +0.0.
#[inline(always)]
pub(super) fn fly_energy(i: &FlyIn, slot: &mut [u32; B], add: &mut [f64; B], from: usize) {
    for q in from..i.tt.len() {
        let k = i.key[q] & 31;
        let fly = (i.bits[q] >> k) & 1;
        slot[q] = 2 * k + fly as u32;
        let e = i.tt[q] * i.power[k as usize];
        add[q] = f64::from_bits(e.to_bits() & fly.wrapping_neg());
    }
}

/// [`fly_energy`] in AVX2 lanes of 4, the same bits: the energy is computed for every service
/// and masked (a branch on the random flag would be mispredicted half the time).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn fly_energy_avx2(i: &FlyIn, slot: &mut [u32; B], add: &mut [f64; B]) {
    let FlyIn {
        bits,
        key,
        tt,
        power,
    } = *i;
    use std::arch::x86_64::*;
    let m = tt.len().min(B);
    let (one, k31) = (_mm256_set1_epi64x(1), _mm_set1_epi32(31));
    let low = _mm256_setr_epi32(0, 2, 4, 6, 0, 0, 0, 0);
    let mut q = 0;
    while q + 4 <= m {
        // SAFETY: q + 4 <= m <= B and <= tt.len(): every load and store is in bounds; the
        // gather's indices are masked to 0..32, the length of `power`.
        unsafe {
            let k32 = _mm_and_si128(_mm_loadu_si128(key.as_ptr().add(q).cast()), k31);
            let k = _mm256_cvtepu32_epi64(k32);
            let b = _mm256_loadu_si256(bits.as_ptr().add(q).cast());
            let fly = _mm256_and_si256(_mm256_srlv_epi64(b, k), one);
            let s = _mm256_add_epi64(_mm256_add_epi64(k, k), fly);
            let s = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(s, low));
            _mm_storeu_si128(slot.as_mut_ptr().add(q).cast(), s);
            let pw = _mm256_i32gather_pd::<8>(power.as_ptr(), k32);
            let e = _mm256_mul_pd(_mm256_loadu_pd(tt.as_ptr().add(q)), pw);
            let mask = _mm256_castsi256_pd(_mm256_sub_epi64(_mm256_setzero_si256(), fly));
            _mm256_storeu_pd(add.as_mut_ptr().add(q), _mm256_and_pd(e, mask));
        }
        q += 4;
    }
    fly_energy(i, slot, add, q);
}

/// [`fly_energy`] in AVX-512 lanes of 8, the same bits. The power of a class is picked from the
/// 32 entries of `power` by two two-table permutes and a blend, not a gather (a gather of 4
/// lanes cost more than the rest of the block's work together in a profile).
///
/// # Safety
/// The CPU must have AVX-512 F, BW, DQ and VL.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
pub(super) unsafe fn fly_energy_avx512(
    i: &FlyIn,
    form_slot: &[u64; 32],
    slot: &mut [u32; B],
    fslot: &mut [u8; B],
    add: &mut [f64; B],
) {
    let FlyIn {
        bits,
        key,
        tt,
        power,
    } = *i;
    use std::arch::x86_64::*;
    let m = tt.len().min(B);
    let (one, k31, k16) = (
        _mm512_set1_epi64(1),
        _mm256_set1_epi32(31),
        _mm512_set1_epi64(16),
    );
    // SAFETY: `power` has 32 values: four loads of 8 are in bounds.
    let (p0, p1, p2, p3) = unsafe {
        (
            _mm512_loadu_pd(power.as_ptr()),
            _mm512_loadu_pd(power.as_ptr().add(8)),
            _mm512_loadu_pd(power.as_ptr().add(16)),
            _mm512_loadu_pd(power.as_ptr().add(24)),
        )
    };
    // SAFETY: as above, `form_slot` has 32 values.
    let (f0, f1, f2, f3) = unsafe {
        (
            _mm512_loadu_si512(form_slot.as_ptr().cast()),
            _mm512_loadu_si512(form_slot.as_ptr().add(8).cast()),
            _mm512_loadu_si512(form_slot.as_ptr().add(16).cast()),
            _mm512_loadu_si512(form_slot.as_ptr().add(24).cast()),
        )
    };
    let mut q = 0;
    while q + 8 <= m {
        // SAFETY: q + 8 <= m <= B and <= tt.len(): every load and store is in bounds.
        unsafe {
            let k32 = _mm256_and_si256(_mm256_loadu_si256(key.as_ptr().add(q).cast()), k31);
            let k = _mm512_cvtepu32_epi64(k32);
            let b = _mm512_loadu_si512(bits.as_ptr().add(q).cast());
            let fly = _mm512_and_si512(_mm512_srlv_epi64(b, k), one);
            let s = _mm512_add_epi64(_mm512_add_epi64(k, k), fly);
            _mm256_storeu_si256(slot.as_mut_ptr().add(q).cast(), _mm512_cvtepi64_epi32(s));
            // entries 0..16 and 16..32 by the low 4 bits of k, then bit 4 picks one
            let lo = _mm512_permutex2var_pd(p0, k, p1);
            let hi = _mm512_permutex2var_pd(p2, k, p3);
            let high = _mm512_test_epi64_mask(k, k16);
            let pw = _mm512_mask_blend_pd(high, lo, hi);
            let fs = _mm512_mask_blend_epi64(
                high,
                _mm512_permutex2var_epi64(f0, k, f1),
                _mm512_permutex2var_epi64(f2, k, f3),
            );
            let fs = _mm512_add_epi64(fs, fly);
            _mm_storel_epi64(fslot.as_mut_ptr().add(q).cast(), _mm512_cvtepi64_epi8(fs));
            let e = _mm512_mul_pd(_mm512_loadu_pd(tt.as_ptr().add(q)), pw);
            let flies = _mm512_test_epi64_mask(fly, one);
            _mm512_storeu_pd(add.as_mut_ptr().add(q), _mm512_maskz_mov_pd(flies, e));
        }
        q += 8;
    }
    fly_energy(i, slot, add, q);
    for q in q..m {
        let k = i.key[q] as usize & 31;
        fslot[q] = (form_slot[k] + u64::from(slot[q] & 1)) as u8;
    }
}

/// `count[j] += ` the number of `q < m` with `fslot[q] == j`, for each `j` of `live`: per slot
/// a compare of the block's 64 bytes and a population count.
///
/// # Safety
/// The CPU must have AVX-512 F and BW.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt,avx512f,avx512bw,avx512dq,avx512vl")]
pub(super) unsafe fn count_slots_avx512(
    fslot: &[u8; B],
    m: usize,
    live: &[u8],
    count: &mut [u32; 64],
) {
    use std::arch::x86_64::*;
    let valid: u64 = if m >= 64 { u64::MAX } else { (1u64 << m) - 1 };
    // SAFETY: `fslot` has 64 bytes: one 64-byte load.
    let v = unsafe { _mm512_loadu_si512(fslot.as_ptr().cast()) };
    for &j in live {
        let hit = _mm512_cmpeq_epi8_mask(v, _mm512_set1_epi8(j as i8)) & valid;
        count[j as usize & 63] += hit.count_ones();
    }
}

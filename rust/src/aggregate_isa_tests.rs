//! The aggregate kernels compiled for each instruction set give the same bits (a submodule of
//! `aggregate::kernel`). The dispatchers pick the widest the CPU has, so without these tests
//! the narrower builds would run on no machine that has the wider ones.

use super::*;
use crate::energy::paper_model;

/// Deterministic pseudo-random numbers in [0, 1) (an LCG; no dependency).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed;
    move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` services and `ns` scenarios: lengths (m), winds (m/s, some unsafe) and direction codes.
fn inputs(n: usize, ns: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<i64>) {
    let mut r = uniform(seed);
    let l = (0..n).map(|_| 5.0 + 4000.0 * r()).collect();
    let w = (0..n * ns).map(|_| 16.0 * r()).collect();
    let d = (0..n * ns).map(|_| (3.0 * r()) as i64).collect();
    (l, w, d)
}

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

#[test]
fn fly_energy_is_the_same_in_every_instruction_set() {
    let mut r = uniform(3);
    for m in [B, B - 3, 7, 1] {
        let bits: [u64; B] = std::array::from_fn(|_| (r() * u64::MAX as f64) as u64);
        let key: [u32; B] = std::array::from_fn(|_| (r() * 32.0) as u32);
        let power: [f64; 32] =
            std::array::from_fn(|k| if k < 22 { 50.0 + 900.0 * r() } else { 0.0 });
        let tt: Vec<f64> = (0..m).map(|_| 300.0 * r()).collect();
        let fin = FlyIn {
            bits: &bits,
            key: &key,
            tt: &tt,
            power: &power,
        };
        let (mut slot0, mut add0) = ([0u32; B], [0.0f64; B]);
        fly_energy(&fin, &mut slot0, &mut add0, 0);
        // every class occurs, and both outcomes
        assert!(slot0[..m].iter().any(|s| s & 1 == 1) || m < 8);
        let bits_of = |a: &[f64; B]| a[..m].iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        #[cfg(target_arch = "x86_64")]
        {
            if has_avx2() {
                let (mut slot, mut add) = ([0u32; B], [0.0f64; B]);
                // SAFETY: the CPU has AVX2, checked just above.
                unsafe { fly_energy_avx2(&fin, &mut slot, &mut add) };
                assert_eq!(slot[..m], slot0[..m], "AVX2 slots, m = {m}");
                assert_eq!(bits_of(&add), bits_of(&add0), "AVX2 energies, m = {m}");
            }
            if avx512() {
                let (mut slot, mut fslot, mut add) = ([0u32; B], [0u8; B], [0.0f64; B]);
                let form_slot: [u64; 32] = std::array::from_fn(|k| 2 * (k as u64 % 5));
                // SAFETY: the CPU has AVX-512, checked just above.
                unsafe { fly_energy_avx512(&fin, &form_slot, &mut slot, &mut fslot, &mut add) };
                assert_eq!(slot[..m], slot0[..m], "AVX-512 slots, m = {m}");
                let want: Vec<u8> = (0..m)
                    .map(|q| (form_slot[key[q] as usize & 31] + u64::from(slot0[q] & 1)) as u8)
                    .collect();
                assert_eq!(fslot[..m], want[..], "AVX-512 formation slots, m = {m}");
                assert_eq!(bits_of(&add), bits_of(&add0), "AVX-512 energies, m = {m}");
            }
        }
    }
}

#[test]
fn fixed_sums_and_classes_are_the_same_in_every_instruction_set() {
    let model = paper_model();
    // a partial last block, more than 255 blocks (the byte counters are emptied)
    let (n, ns) = (64 * 300 + 17, 4);
    let (l, w, d) = inputs(n, ns, 5);
    let sc = Scenarios {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
        n_scenarios: ns,
    };
    let mut c0 = vec![0u8; ns * n];
    let base = fixed_generic::<4>(&model, &sc, 0, Some(&mut c0)).expect("valid inputs");
    assert!(base.1, "the classes were stored");
    let show = |s: &[Sums]| format!("{s:?}");
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2() {
            let mut c = vec![0u8; ns * n];
            // SAFETY: the CPU has AVX2, checked just above.
            let r = unsafe { fixed_avx2::<4>(&model, &sc, 0, Some(&mut c)) }.expect("valid");
            assert_eq!(show(&r.0), show(&base.0));
            assert_eq!(c, c0);
        }
        if avx512() {
            let mut c = vec![0u8; ns * n];
            // SAFETY: the CPU has AVX-512, checked just above.
            let r = unsafe { fixed_avx512::<4>(&model, &sc, 0, Some(&mut c)) }.expect("valid");
            assert_eq!(show(&r.0), show(&base.0));
            assert_eq!(c, c0);
        }
    }
    // a bad value is found by every build
    let mut wb = w.clone();
    wb[2 * n + 1000] = f64::NAN;
    let sc = Scenarios {
        wind_mps: &wb,
        ..sc
    };
    assert!(fixed_generic::<4>(&model, &sc, 0, None).is_none());
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            assert!(unsafe { fixed_avx2::<4>(&model, &sc, 0, None) }.is_none());
        }
        if avx512() {
            // SAFETY: the CPU has AVX-512, checked just above.
            assert!(unsafe { fixed_avx512::<4>(&model, &sc, 0, None) }.is_none());
        }
    }
}

#[test]
fn group_chunks_and_key_words_are_the_same_in_every_instruction_set() {
    let model = paper_model();
    let tab = model.class_table().expect("the paper's table has classes");
    let (n, ns) = (64 * 40 + 29, 4);
    let (mut l, mut w, d) = inputs(n, ns, 9);
    // travel times outside the class proofs' ranges: the full computation decides there
    for (k, x) in [0.0, 5e-324, 1e-310, 1e300, f64::MAX]
        .into_iter()
        .enumerate()
    {
        l[97 * k + 3] = x;
        l[97 * k + 1500] = x;
    }
    // a bad value in scenario 1: recorded in its partial, the same by every build
    w[n + 100] = -1.0;
    let times: Vec<f64> = l.iter().map(|x| x / model.speed_mps).collect();
    let sc = Scenarios {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
        n_scenarios: ns,
    };
    // the key words: the generic build against the widest
    for f in [None, Some(0), Some(3)] {
        let packed = tab.packed(f);
        let mut b0 = vec![0u64; n];
        fill_bits_generic(&packed, &mut b0, &times);
        let mut b = vec![0u64; n];
        fill_bits(&packed, &mut b, &times);
        assert_eq!(b, b0, "key words of formation {f:?}");
    }
    let sets: Vec<KeySet> = [None, Some(3), Some(4)]
        .into_iter()
        .map(|f| KeySet::new(tab, f, &times, false).expect("3 directions fit a word"))
        .collect();
    // so some services take the full computation in Adaptive (its class's shortcut does not
    // cover them; Fixed's classes here cover every time)
    let slow = |k: &KeySet| k.bits.iter().filter(|&&b| b >> 32 != 0).count();
    assert!(slow(&sets[0]) > 0, "{}", slow(&sets[0]));
    // classes as the averaging pass stores them (valid scenarios only)
    let sc_ok = Scenarios {
        wind_mps: &w[2 * n..],
        wind_dir: &d[2 * n..],
        n_scenarios: 2,
        ..sc
    };
    let mut classes = vec![0u8; 2 * n];
    let _ = fixed_generic::<2>(&model, &sc_ok, 0, Some(&mut classes)).expect("valid inputs");
    for extremes in [false, true] {
        for with_classes in [false, true] {
            let lanes: Vec<Lane> = (0..ns)
                .map(|s| Lane {
                    wind_mps: &w[s * n..(s + 1) * n],
                    wind_dir: &d[s * n..(s + 1) * n],
                    keys: &sets[s % 3],
                    classes: (with_classes && s >= 2).then(|| &classes[(s - 2) * n..(s - 1) * n]),
                })
                .collect();
            let opts = AggregateOptions {
                mode: crate::select::Mode::Fixed,
                objective: Objective::Energy,
                parallel_threshold: usize::MAX,
                extremes,
            };
            let work = Work::new(&model, tab, &opts, &sc, &lanes, &times);
            for range in [(0, n), (64, 64 * 7 + 5)] {
                let run = |isa: u8| -> String {
                    let parts = match (isa, extremes) {
                        (ISA_BASE, false) => group_generic::<4, ISA_BASE, false>(&work, range),
                        (ISA_BASE, true) => group_generic::<4, ISA_BASE, true>(&work, range),
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: called only when the CPU has AVX2 (below).
                        (ISA_AVX2, false) => unsafe { group_avx2::<4, false>(&work, range) },
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: as above.
                        (ISA_AVX2, true) => unsafe { group_avx2::<4, true>(&work, range) },
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: called only when the CPU has AVX-512 (below).
                        (_, false) => unsafe { group_avx512::<4, false>(&work, range) },
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: as above.
                        (_, true) => unsafe { group_avx512::<4, true>(&work, range) },
                        #[cfg(not(target_arch = "x86_64"))]
                        _ => unreachable!(),
                    };
                    format!("{parts:?}")
                };
                let base = run(ISA_BASE);
                assert!(base.contains("bad: Some"), "the bad value is recorded");
                #[cfg(target_arch = "x86_64")]
                {
                    if has_avx2() {
                        assert_eq!(run(ISA_AVX2), base, "AVX2, {range:?}");
                    }
                    if avx512() {
                        assert_eq!(run(ISA_AVX512), base, "AVX-512, {range:?}");
                    }
                }
            }
        }
    }
}

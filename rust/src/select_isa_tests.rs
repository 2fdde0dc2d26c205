//! The selection kernel compiled for each instruction set gives the same bits (a submodule of
//! `select::kernel`). [`run_chunk_read`] picks the widest build the CPU has, so without this
//! test the narrower builds would run on no machine that has a wider one.

use super::*;
use crate::energy::paper_model;

/// Every output of a run of the kernel build `isa` (0: baseline, 1: AVX2, 2: AVX-512), as bits.
type Outputs = (
    Vec<bool>,
    Vec<i8>,
    Vec<u8>,
    Vec<u64>,
    Vec<u64>,
    Vec<u64>,
    Vec<u64>,
);

fn run(
    isa: u8,
    model: &EnergyModel,
    s: &Services,
    (fixed, objective, tab): (Option<usize>, Objective, Option<&ClassTable>),
) -> (Outputs, String) {
    let n = s.length_m.len();
    let nd = model.n_drones;
    let (mut sel, mut f, mut r) = (vec![false; n], vec![0i8; n], vec![0u8; n]);
    let (mut e, mut w, mut m, mut de) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n * nd]);
    let slots = |x: &mut Vec<f64>| -> &mut [MaybeUninit<f64>] {
        // SAFETY: MaybeUninit<f64> has f64's layout; the kernel writes only initialised values.
        unsafe { &mut *(x.as_mut_slice() as *mut [f64] as *mut [MaybeUninit<f64>]) }
    };
    // SAFETY (the three below): as above, for bool, i8 and u8.
    let out = Out {
        len: n,
        selected: Some(unsafe { &mut *(sel.as_mut_slice() as *mut [bool] as *mut _) }),
        formation: Some(unsafe { &mut *(f.as_mut_slice() as *mut [i8] as *mut _) }),
        reason: Some(unsafe { &mut *(r.as_mut_slice() as *mut [u8] as *mut _) }),
        energy_j: Some(slots(&mut e)),
        worst_fraction: Some(slots(&mut w)),
        min_reserve_j: Some(slots(&mut m)),
        drone_energy_j: Some(slots(&mut de)),
        identity: None,
    };
    let bad = match isa {
        0 => run_chunk_generic::<READ_ONCE, 5>(model, s, 0, fixed, objective, tab, out),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: called only when the CPU has AVX2 (see the test).
        1 => unsafe { run_chunk_avx2::<READ_ONCE, 5>(model, s, 0, fixed, objective, tab, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: called only when the CPU has AVX-512 (see the test).
        2 => unsafe { run_chunk_avx512::<READ_ONCE, 5>(model, s, 0, fixed, objective, tab, out) },
        _ => unreachable!("no such build"),
    };
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    (
        (sel, f, r, bits(&e), bits(&w), bits(&m), bits(&de)),
        format!("{bad:?}"),
    )
}

#[test]
fn the_kernel_is_the_same_in_every_instruction_set() {
    let model = paper_model();
    assert_eq!(model.n_drones, 5, "the instance tested is the swarm of 5");
    let table = ClassTable::new(&model);
    let n = 64 * 5 + 13; // a partial last block
    let mut x = 99u64;
    let mut r = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let l: Vec<f64> = (0..n).map(|_| 5.0 + 6000.0 * r()).collect();
    let w: Vec<f64> = (0..n).map(|_| 16.0 * r()).collect();
    let d: Vec<i64> = (0..n).map(|_| (3.0 * r()) as i64).collect();
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    let mut cases = 0;
    for fixed in [None, Some(3), Some(0)] {
        for objective in [Objective::Energy, Objective::Reserve] {
            for tab in [table.as_ref(), None] {
                let c = (fixed, objective, tab);
                let base = run(0, &model, &s, c);
                assert_eq!(base.1, "None");
                // both outcomes occur
                assert!(base.0 .0.iter().any(|&b| b) && base.0 .0.iter().any(|&b| !b));
                #[cfg(target_arch = "x86_64")]
                {
                    if std::arch::is_x86_feature_detected!("avx2") {
                        assert_eq!(run(1, &model, &s, c), base, "AVX2, {fixed:?} {objective:?}");
                    }
                    if crate::shared::avx512() {
                        assert_eq!(
                            run(2, &model, &s, c),
                            base,
                            "AVX-512, {fixed:?} {objective:?}"
                        );
                    }
                }
                cases += 1;
            }
        }
    }
    assert_eq!(cases, 12);
    // a bad value: reported the same way by every build
    let mut wb = w.clone();
    wb[200] = f64::NAN;
    let s = Services {
        length_m: &l,
        wind_mps: &wb,
        wind_dir: &d,
    };
    let c = (None, Objective::Energy, table.as_ref());
    let base = run(0, &model, &s, c);
    assert!(base.1.starts_with("Some"), "{}", base.1);
    #[cfg(target_arch = "x86_64")]
    if crate::shared::avx512() {
        assert_eq!(run(2, &model, &s, c).1, base.1);
    }
}

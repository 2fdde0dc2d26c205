//! Unit tests of the selection (and its timing probe).

use super::*;

use crate::energy::paper_model as model;

fn opts(mode: Mode, objective: Objective) -> Options {
    Options {
        mode,
        objective,
        drone_energy: true,
        parallel_threshold: usize::MAX,
    }
}

#[test]
fn best_formation_per_direction_matches_model_md() {
    let m = model();
    // minimum energy: front -> vee (3), right -> diamond (4), left -> diamond (4)
    let e: Vec<usize> = (0..3)
        .map(|d| best_formation(&m, Objective::Energy, d, 10.0, 1.0))
        .collect();
    assert_eq!(e, vec![3, 4, 4]);
    // largest reserve: front -> vee, right -> echelon (2), left -> echelon
    let r: Vec<usize> = (0..3)
        .map(|d| best_formation(&m, Objective::Reserve, d, 10.0, 1.0))
        .collect();
    assert_eq!(r, vec![3, 2, 2]);
}

#[test]
fn unsafe_wind_is_never_selected() {
    let m = model();
    let (l, w, d) = ([10.0, 10.0], [13.8, 13.79], [0i64, 0]);
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    let r = select(&m, &s, &opts(Mode::Adaptive, Objective::Energy)).unwrap();
    assert_eq!(r.selected, vec![false, true]);
    assert_eq!(r.reason, vec![REASON_UNSAFE_WIND, REASON_OK]);
    assert_eq!(r.formation[0], -1);
}

#[test]
fn long_service_fails_on_battery() {
    let m = model();
    let (l, w, d) = ([50_000.0], [9.35], [0i64]);
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    let r = select(&m, &s, &opts(Mode::Adaptive, Objective::Energy)).unwrap();
    assert_eq!(r.reason, vec![REASON_BATTERY]);
    assert!(r.worst_fraction[0] > 1.0);
}

#[test]
fn parallel_equals_sequential() {
    let m = model();
    let n = 50_000;
    let l: Vec<f64> = (0..n).map(|k| (k % 997) as f64 * 3.1).collect();
    let w: Vec<f64> = (0..n).map(|k| (k % 139) as f64 * 0.1).collect();
    let d: Vec<i64> = (0..n).map(|k| (k % 3) as i64).collect();
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    for mode in [Mode::Fixed, Mode::Adaptive] {
        for obj in [Objective::Energy, Objective::Reserve] {
            let a = select(&m, &s, &opts(mode, obj)).unwrap();
            let b = select(
                &m,
                &s,
                &Options {
                    parallel_threshold: 0,
                    ..opts(mode, obj)
                },
            )
            .unwrap();
            assert_eq!(a.selected, b.selected);
            assert_eq!(a.formation, b.formation);
            assert_eq!(
                a.energy_j.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                b.energy_j.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(
                a.drone_energy_j.as_ref().map(|v| v.len()),
                b.drone_energy_j.as_ref().map(|v| v.len())
            );
        }
    }
}

#[test]
fn errors_name_argument_and_index() {
    let m = model();
    let (l, w, d) = ([1.0, f64::NAN], [1.0, 1.0], [0i64, 0]);
    let e = select(
        &m,
        &Services {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
        },
        &opts(Mode::Fixed, Objective::Energy),
    )
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "length_m[1] = NaN: lengths must be finite and >= 0 (m)"
    );
    let (l, w, d) = ([1.0, 1.0], [1.0, 1.0], [0i64, 3]);
    let e = select(
        &m,
        &Services {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
        },
        &opts(Mode::Fixed, Objective::Energy),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("wind_dir[1] = 3"));
    let (l, w, d) = ([1.0], [1.0, 1.0], [0i64]);
    let e = select(
        &m,
        &Services {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
        },
        &opts(Mode::Fixed, Objective::Energy),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        CoreError::LengthMismatch {
            arg: "wind_speed",
            ..
        }
    ));
}

#[test]
fn options_parse_with_todays_messages() {
    assert_eq!(Mode::parse("fixed").unwrap(), Mode::Fixed);
    assert_eq!(
        Mode::parse("x").unwrap_err().to_string(),
        "mode: expected 'fixed' or 'adaptive', got \"x\""
    );
    let e = Objective::parse_as("formation_objective", "time").unwrap_err();
    assert_eq!(e.arg(), "formation_objective");
    assert_eq!(
        e.to_string(),
        "formation_objective: expected 'energy' or 'reserve', got \"time\""
    );
    assert_eq!(Objective::parse("reserve").unwrap().name(), "reserve");
}

#[test]
fn checked_in_the_pass_that_reads_parallel_or_not() {
    let m = model();
    let n = 100_000;
    let mut l: Vec<f64> = (0..n).map(|k| (k % 997) as f64 * 3.1).collect();
    let mut w: Vec<f64> = (0..n).map(|k| (k % 139) as f64 * 0.1).collect();
    let mut d: Vec<i64> = (0..n).map(|k| (k % 3) as i64).collect();
    l[70_001] = f64::NAN;
    w[50_000] = -1.0;
    d[20_000] = 1_000_000_000;
    d[90_000] = -1;
    for par in [0, usize::MAX] {
        for mode in [Mode::Fixed, Mode::Adaptive] {
            let s = Services {
                length_m: &l,
                wind_mps: &w,
                wind_dir: &d,
            };
            let o = Options {
                parallel_threshold: par,
                ..opts(mode, Objective::Energy)
            };
            // the first bad length wins over earlier bad directions and speeds, as before
            let e = select(&m, &s, &o).unwrap_err();
            assert_eq!(
                e.to_string(),
                "length_m[70001] = NaN: lengths must be finite and >= 0 (m)"
            );
            let l2: Vec<f64> = l
                .iter()
                .map(|x| if x.is_nan() { 1.0 } else { *x })
                .collect();
            let s = Services { length_m: &l2, ..s };
            let e = select(&m, &s, &o).unwrap_err();
            assert_eq!((e.arg(), e.index()), ("wind_speed", Some(50_000)));
            let w2: Vec<f64> = w.iter().map(|x| x.abs()).collect();
            let s = Services { wind_mps: &w2, ..s };
            let e = select(&m, &s, &o).unwrap_err();
            assert!(
                e.to_string().starts_with("wind_dir[20000] = 1000000000"),
                "{e}"
            );
        }
    }
    // the kernel's own report of what it read
    let b = Bad {
        index: 4,
        length_m: 1.0,
        wind_mps: f64::NAN,
        wind_dir: 0,
    };
    assert_eq!(
        b.error(3).to_string(),
        "wind_speed[4] = NaN: wind speeds must be finite and >= 0 (m/s)"
    );
    let b = Bad {
        index: 4,
        length_m: 1.0,
        wind_mps: 1.0,
        wind_dir: 7,
    };
    assert_eq!(
        (b.error(3).arg(), b.error(3).index()),
        ("wind_dir", Some(4))
    );
}

#[test]
fn cancelled_selection_returns_cancelled() {
    let m = model();
    let n = 200_000;
    let l = vec![100.0; n];
    let w = vec![5.0; n];
    let d = vec![0i64; n];
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    let c = Cancel::new();
    c.cancel();
    for par in [0, usize::MAX] {
        let o = Options {
            parallel_threshold: par,
            ..opts(Mode::Adaptive, Objective::Energy)
        };
        assert_eq!(
            select_cancellable(&m, &s, &o, &c).unwrap_err(),
            CoreError::Cancelled
        );
        let a = select_cancellable(&m, &s, &o, &Cancel::new()).unwrap();
        assert_eq!(a.energy_j.len(), n);
    }
}

#[test]
fn empty_input_gives_empty_result() {
    let m = model();
    let s = Services {
        length_m: &[],
        wind_mps: &[],
        wind_dir: &[],
    };
    let r = select(&m, &s, &opts(Mode::Fixed, Objective::Energy)).unwrap();
    assert!(r.selected.is_empty());
    assert_eq!(r.fixed.unwrap().formation, -1);
}

mod timing {
    use super::super::*;
    use crate::energy::Swarm;
    use crate::formation::FormationTable;
    use crate::wind::Scaling;

    /// A timing probe, not a test: `SDAAS_TIME_N=10000000 SDAAS_TIME_PAR=0 cargo test --release
    /// time_kernel -- --ignored --nocapture` (PAR is the parallel threshold; default sequential).
    #[test]
    #[ignore]
    fn time_kernel() {
        let m = EnergyModel::new(
            &FormationTable::paper(),
            &Swarm::phantom3(5),
            Scaling::Paper,
        )
        .unwrap();
        let n: usize = std::env::var("SDAAS_TIME_N")
            .ok()
            .and_then(|x| x.parse().ok())
            .unwrap_or(1_000_000);
        let par: usize = std::env::var("SDAAS_TIME_PAR")
            .ok()
            .and_then(|x| x.parse().ok())
            .unwrap_or(usize::MAX);
        let l: Vec<f64> = (0..n).map(|k| (k % 997) as f64 * 0.31).collect();
        let w: Vec<f64> = (0..n).map(|k| (k % 139) as f64 * 0.1).collect();
        let d: Vec<i64> = (0..n).map(|k| (k % 3) as i64).collect();
        let s = Services {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
        };
        for mode in [Mode::Fixed, Mode::Adaptive] {
            let o = Options {
                mode,
                objective: Objective::Energy,
                drone_energy: false,
                parallel_threshold: par,
            };
            let _ = select(&m, &s, &o).unwrap();
            let t = std::time::Instant::now();
            for _ in 0..5 {
                let _ = select(&m, &s, &o).unwrap();
            }
            println!(
                "{mode:?}: {:.1} ns/service",
                t.elapsed().as_nanos() as f64 / 5.0 / n as f64
            );
            let t = std::time::Instant::now();
            for _ in 0..5 {
                validate(&m, &s, par == 0).unwrap();
            }
            println!(
                "validate only: {:.1} ns/service",
                t.elapsed().as_nanos() as f64 / 5.0 / n as f64
            );
            let t = std::time::Instant::now();
            for _ in 0..5 {
                let c = (
                    s.length_m.to_vec(),
                    s.wind_mps.to_vec(),
                    s.wind_dir.to_vec(),
                );
                std::hint::black_box(&c);
            }
            println!(
                "copy inputs only (the alternative to the one-pass check): {:.1} ns/service",
                t.elapsed().as_nanos() as f64 / 5.0 / n as f64
            );
            let mut sel = select(&m, &s, &o).unwrap();
            let fixed = (mode == Mode::Fixed).then_some(3);
            let table = crate::classes::ClassTable::new(&m);
            let tab = if std::env::var("SDAAS_TIME_TABLE").as_deref() == Ok("0") {
                None
            } else {
                table.as_ref()
            };
            let mut kernel = |read: u8| {
                let t = std::time::Instant::now();
                for _ in 0..5 {
                    let out = Out {
                        len: n,
                        selected: Some(as_slots(&mut sel.selected)),
                        formation: Some(as_slots(&mut sel.formation)),
                        energy_j: Some(as_slots(&mut sel.energy_j)),
                        reason: Some(as_slots(&mut sel.reason)),
                        worst_fraction: Some(as_slots(&mut sel.worst_fraction)),
                        min_reserve_j: Some(as_slots(&mut sel.min_reserve_j)),
                        drone_energy_j: None,
                        identity: None,
                    };
                    let r = match read {
                        READ_ONCE => run_chunk_read::<READ_ONCE>(
                            &m,
                            &s,
                            0,
                            fixed,
                            Objective::Energy,
                            tab,
                            out,
                        ),
                        READ_PLAIN => run_chunk_read::<READ_PLAIN>(
                            &m,
                            &s,
                            0,
                            fixed,
                            Objective::Energy,
                            tab,
                            out,
                        ),
                        _ => run_chunk_read::<READ_UNCHECKED>(
                            &m,
                            &s,
                            0,
                            fixed,
                            Objective::Energy,
                            tab,
                            out,
                        ),
                    };
                    assert!(r.is_none());
                }
                t.elapsed().as_nanos() as f64 / 5.0 / n as f64
            };
            // interleaved twice, so that drift in the machine's speed shows
            for round in 0..2 {
                let (a, b, c) = (
                    kernel(READ_UNCHECKED),
                    kernel(READ_PLAIN),
                    kernel(READ_ONCE),
                );
                println!(
                    "{mode:?} compute only, round {round}: unchecked {a:.1}, checked plain {b:.1}, \
                     checked read-once {c:.1} ns/service (read-once / unchecked = {:.3})",
                    c / a
                );
            }
        }
    }
}

/// `select_into` writes, for each output given, exactly the bits `select` returns; outputs not
/// given are left alone; bad buffer lengths name `out`.
#[test]
fn select_into_equals_select_bit_for_bit() {
    let m = model();
    let n = 70_000;
    let mut x = 12345u64;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let l: Vec<f64> = (0..n).map(|_| 4000.0 * next()).collect();
    let w: Vec<f64> = (0..n).map(|_| 15.0 * next()).collect();
    let d: Vec<i64> = (0..n).map(|_| (3.0 * next()) as i64).collect();
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    for mode in [Mode::Fixed, Mode::Adaptive] {
        for threshold in [0, usize::MAX] {
            let o = Options {
                parallel_threshold: threshold,
                ..opts(mode, Objective::Reserve)
            };
            let r = select(&m, &s, &o).unwrap();
            let mut f = vec![7i8; n];
            let mut e = vec![1.5f64; n];
            let mut de = vec![0.0f64; n * m.n_drones()];
            let fixed = select_into(
                &m,
                &s,
                &o,
                OutBuffers {
                    formation: Some(&mut f),
                    energy_j: Some(&mut e),
                    drone_energy_j: Some(&mut de),
                    ..Default::default()
                },
                &Cancel::new(),
            )
            .unwrap();
            assert_eq!(fixed, r.fixed);
            assert_eq!(f, r.formation);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&e), bits(&r.energy_j));
            assert_eq!(bits(&de), bits(r.drone_energy_j.as_deref().unwrap()));
            let mut all = (
                vec![true; n],
                vec![0i8; n],
                vec![0.0; n],
                vec![9u8; n],
                vec![0.0; n],
                vec![0.0; n],
            );
            select_into(
                &m,
                &s,
                &o,
                OutBuffers {
                    selected: Some(&mut all.0),
                    formation: Some(&mut all.1),
                    energy_j: Some(&mut all.2),
                    reason: Some(&mut all.3),
                    worst_fraction: Some(&mut all.4),
                    min_reserve_j: Some(&mut all.5),
                    drone_energy_j: None,
                    assignment: None,
                },
                &Cancel::new(),
            )
            .unwrap();
            assert_eq!(all.0, r.selected);
            assert_eq!(all.3, r.reason);
            assert_eq!(bits(&all.4), bits(&r.worst_fraction));
            assert_eq!(bits(&all.5), bits(&r.min_reserve_j));
        }
    }
    let mut short = vec![0.0; n - 1];
    let err = select_into(
        &m,
        &s,
        &opts(Mode::Adaptive, Objective::Energy),
        OutBuffers {
            energy_j: Some(&mut short),
            ..Default::default()
        },
        &Cancel::new(),
    )
    .unwrap_err();
    assert_eq!(err.arg(), "out");
}

/// The two-thread and the block-wise Fixed choices give the one-pass choice's bits (sums in service order), on
/// random services with unsafe winds and signed zeros, and defers to it on a bad value.
#[test]
fn parallel_fixed_choice_equals_the_sequential_one() {
    let m = model();
    let mut x = 77u64;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for n in [0usize, 1, 5, 65_535, 65_537, 300_000] {
        let l: Vec<f64> = (0..n)
            .map(|k| if k % 11 == 0 { -0.0 } else { 5000.0 * next() })
            .collect();
        let w: Vec<f64> = (0..n).map(|_| 16.0 * next()).collect();
        let d: Vec<i64> = (0..n).map(|_| (3.0 * next()) as i64).collect();
        let s = Services {
            length_m: &l,
            wind_mps: &w,
            wind_dir: &d,
        };
        for objective in [Objective::Energy, Objective::Reserve] {
            let a = fixed_choice_checked(&m, &s, objective).unwrap();
            for b in [
                fixed_choice_parallel(&m, &s, objective).unwrap(),
                fixed_choice_blocks(&m, &s, objective).unwrap(),
            ] {
                assert_eq!(a.formation, b.formation);
                assert_eq!(a.wind_dir, b.wind_dir);
                assert_eq!(a.wind_mps.to_bits(), b.wind_mps.to_bits());
                assert_eq!(a.length_m.to_bits(), b.length_m.to_bits());
            }
        }
        // a code past the directions, and a negative one, each in the last block
        for code in [3, -1, i64::MIN] {
            if n <= 5 {
                break;
            }
            let mut bad = d.clone();
            bad[n - 2] = code;
            let s = Services {
                wind_dir: &bad,
                ..s
            };
            let e = fixed_choice_parallel(&m, &s, Objective::Energy).unwrap_err();
            assert_eq!((e.index, e.wind_dir), (n - 2, code));
            let e = fixed_choice_blocks(&m, &s, Objective::Energy).unwrap_err();
            assert_eq!((e.index, e.wind_dir), (n - 2, code));
        }
    }
}

/// A timing probe, not a test: `cargo test --release time_fixed_choice -- --ignored --nocapture`.
#[test]
#[ignore]
fn time_fixed_choice() {
    let m = model();
    let n = 10_000_000;
    let l: Vec<f64> = (0..n).map(|k| (k % 997) as f64 * 0.31).collect();
    let w: Vec<f64> = (0..n).map(|k| (k % 139) as f64 * 0.1).collect();
    let d: Vec<i64> = (0..n).map(|k| (k % 3) as i64).collect();
    let s = Services {
        length_m: &l,
        wind_mps: &w,
        wind_dir: &d,
    };
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let a = fixed_choice_checked(&m, &s, Objective::Energy).unwrap();
        let t1 = t.elapsed();
        let t = std::time::Instant::now();
        let b = fixed_choice_parallel(&m, &s, Objective::Energy).unwrap();
        let t2 = t.elapsed();
        assert_eq!(a, b);
        let t = std::time::Instant::now();
        let r = safe_sums(&s);
        let t3 = t.elapsed();
        std::hint::black_box(r);
        println!("one pass {t1:?}, two threads {t2:?}, sums alone {t3:?}");
    }
}

use super::*;

/// Services the class path answered (all tests together).
pub(crate) static HITS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

impl<const K: usize> AssignClasses<K> {
    /// Every finite end of a safe range below `t_max` (s), per class and formation.
    fn ends(&self, model: &EnergyModel, t_max: f64) -> Vec<(usize, usize, usize, f64)> {
        let mut out = vec![];
        for b in 0..N_CLASSES {
            for d in 0..self.nd {
                for f in 0..self.nf {
                    let r = self.build(model, (b, d, f));
                    for &t in r.lo.iter().chain(&r.hi) {
                        if t.is_finite() && t > 0.0 && t < t_max {
                            out.push((b, d, f, t));
                        }
                    }
                }
            }
        }
        out
    }
}

/// The ends of the safe ranges of a model of 2 to 8 drones (paper scaling): `(b, d, f, t)`.
pub(crate) fn range_ends(model: &EnergyModel, t_max: f64) -> Vec<(usize, usize, usize, f64)> {
    macro_rules! by_size {
        ($($k:literal)*) => {
            match model.n_drones {
                $($k => AssignClasses::<$k>::new(model).map(|c| c.ends(model, t_max)),)*
                _ => None,
            }
        };
    }
    by_size!(2 3 4 5 6 7 8).unwrap_or_default()
}

#[test]
fn near_gives_the_unsafe_interval() {
    let (beta, gamma) = (1e-3, 1e-4);
    // lines 10 J apart at t = 0, closing at 2 J/s: they cross at 5 s
    let (lo, hi) = near(10.0, 2.0, beta, gamma).unwrap();
    assert!(lo < 5.0 && hi > 5.0 && lo > 4.99 && hi < 5.01, "{lo} {hi}");
    // at the ends, the lines are beta + gamma t apart (up to the widening)
    let gap = |t: f64| (10.0 - 2.0 * t).abs() - (beta + gamma * t);
    assert!(gap(lo).abs() < 1e-9 && gap(hi).abs() < 1e-9);
    // the same pair seen from the other line
    assert_eq!(near(-10.0, -2.0, beta, gamma), Some((lo, hi)));
    // parallel lines: near from where the margin reaches their distance
    let (lo, hi) = near(1.0, 0.0, beta, gamma).unwrap();
    assert!((lo - (1.0 - beta) / gamma).abs() < 1e-6 && hi == f64::INFINITY);
    assert_eq!(near(1e-4, 0.0, beta, gamma), Some((0.0, f64::INFINITY)));
    assert_eq!(near(1.0, 0.0, beta, 0.0), None);
    // crossing before t = 0 and moving apart: never near
    assert_eq!(near(-10.0, 2.0, beta, gamma), None);
    // slopes closer than the margin grows: near for ever after
    assert_eq!(near(10.0, 1e-5, beta, gamma).unwrap().1, f64::INFINITY);
}

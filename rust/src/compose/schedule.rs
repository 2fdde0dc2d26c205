//! Charge schedules: jobs (s, one per drone) on identical pads. The node time of a stop is the
//! optimal makespan (exact up to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs, LPT beyond).

use crate::error::CoreError;

/// Node time is the exact optimal makespan up to this many non-empty charge jobs; LPT beyond.
pub const EXACT_MAKESPAN_MAX_JOBS: usize = 8;

/// Longest-processing-time-first: jobs in descending order, each to the least-loaded pad (lowest
/// index on ties). Returns (makespan, pad per sorted job).
pub(super) fn lpt(sorted: &[f64], pads: usize) -> (f64, Vec<usize>) {
    let mut loads = vec![0.0f64; pads];
    let mut assign = Vec::with_capacity(sorted.len());
    for &j in sorted {
        let mut p = 0;
        for q in 1..pads {
            if loads[q] < loads[p] {
                p = q;
            }
        }
        loads[p] += j;
        assign.push(p);
    }
    (loads.iter().fold(0.0f64, |a, &b| a.max(b)), assign)
}

struct Bb<'a> {
    jobs: &'a [f64],
    loads: Vec<f64>,
    assign: Vec<usize>,
    best: f64,
    best_assign: Vec<usize>,
    lower: f64,
}

impl Bb<'_> {
    fn dfs(&mut self, i: usize, cur_max: f64) {
        if self.best <= self.lower {
            return;
        }
        if i == self.jobs.len() {
            if cur_max < self.best {
                self.best = cur_max;
                self.best_assign.clone_from(&self.assign);
            }
            return;
        }
        let k = self.loads.len();
        for p in 0..k {
            // pads with equal load are interchangeable: try only the first of them
            if (0..p).any(|q| self.loads[q] == self.loads[p]) {
                continue;
            }
            let old = self.loads[p];
            let nl = old + self.jobs[i];
            if nl >= self.best {
                continue;
            }
            self.loads[p] = nl;
            self.assign[i] = p;
            self.dfs(i + 1, cur_max.max(nl));
            self.loads[p] = old;
        }
    }
}

/// The schedule of charge jobs `jobs` (s, one per drone, 0 = no charge) on `pads` identical pads:
/// (makespan, pad per job or -1, start per job or NaN, exact). Exact (branch and bound from the
/// LPT schedule) for up to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs; LPT beyond.
/// Each pad charges its drones in descending order of charge time.
pub fn schedule(jobs: &[f64], pads: usize) -> (f64, Vec<i32>, Vec<f64>, bool) {
    let mut order: Vec<usize> = (0..jobs.len()).filter(|&i| jobs[i] > 0.0).collect();
    // descending charge time, ties by drone index (stable)
    order.sort_by(|&a, &b| jobs[b].total_cmp(&jobs[a]));
    let sorted: Vec<f64> = order.iter().map(|&i| jobs[i]).collect();
    let mut pad = vec![-1i32; jobs.len()];
    let mut start = vec![f64::NAN; jobs.len()];
    let m = sorted.len();
    if m == 0 {
        return (0.0, pad, start, true);
    }
    let k = pads.max(1);
    let (span, assign, exact) = if k >= m {
        (sorted[0], (0..m).collect(), true)
    } else if k == 1 {
        let total = sorted.iter().fold(0.0, |a, &b| a + b);
        (total, vec![0; m], true)
    } else {
        let (l, a) = lpt(&sorted, k);
        if m > EXACT_MAKESPAN_MAX_JOBS {
            (l, a, false)
        } else {
            let total = sorted.iter().fold(0.0, |a, &b| a + b);
            let mut bb = Bb {
                jobs: &sorted,
                loads: vec![0.0; k],
                assign: vec![0; m],
                best: l,
                best_assign: a,
                lower: sorted[0].max(total / k as f64),
            };
            bb.dfs(0, 0.0);
            (bb.best, bb.best_assign, true)
        }
    };
    let mut loads = vec![0.0f64; k];
    for (j, &i) in order.iter().enumerate() {
        let p = assign[j];
        pad[i] = p as i32;
        start[i] = loads[p];
        loads[p] += sorted[j];
    }
    (span, pad, start, exact)
}

/// The node time only (s): the makespan of [`schedule`].
pub fn makespan(jobs: &[f64], pads: usize) -> f64 {
    schedule(jobs, pads).0
}

/// A checked schedule of charge jobs: see [`charge_schedule`].
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// The node time (s).
    pub makespan_s: f64,
    /// Pad per job, -1 for an empty job.
    pub pad: Vec<i32>,
    /// Start of each job from the arrival (s), NaN for an empty job.
    pub start_s: Vec<f64>,
    /// Whether the makespan is proven optimal (false: LPT, more than 8 jobs).
    pub exact: bool,
}

/// [`schedule`] with its input checked: every job finite and >= 0 (s), `pads >= 1`.
pub fn charge_schedule(jobs: &[f64], pads: usize) -> Result<Schedule, CoreError> {
    if let Some(i) = jobs.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(CoreError::BadValue {
            arg: "jobs",
            index: i,
            value: jobs[i],
            rule: "charge times must be finite and >= 0 (s)",
        });
    }
    if pads == 0 {
        return Err(CoreError::TooSmall {
            arg: "pads",
            min: 1,
            or_none: false,
        });
    }
    let (makespan_s, pad, start_s, exact) = schedule(jobs, pads);
    Ok(Schedule {
        makespan_s,
        pad,
        start_s,
        exact,
    })
}

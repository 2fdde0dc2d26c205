//! Charge schedules: jobs (s, one per drone) on identical pads. The node time of a stop is the
//! optimal makespan: always proven up to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs; beyond, a
//! branch and bound within [`MAKESPAN_NODE_LIMIT`] nodes that says whether it proved it.

use crate::error::CoreError;

/// Up to this many non-empty charge jobs the makespan is always proven optimal (the branch and
/// bound runs without a node budget).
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

/// Node budget of the branch and bound beyond [`EXACT_MAKESPAN_MAX_JOBS`] jobs: when it runs
/// out before the search is complete, the best schedule found is returned, marked not exact.
/// Up to [`EXACT_MAKESPAN_MAX_JOBS`] jobs the search always completes (no budget).
pub const MAKESPAN_NODE_LIMIT: usize = 20_000;

struct Bb<'a> {
    /// Jobs in descending order.
    jobs: &'a [f64],
    /// `rest[i]`: sum of `jobs[i..]`.
    rest: Vec<f64>,
    loads: Vec<f64>,
    assign: Vec<usize>,
    best: f64,
    best_assign: Vec<usize>,
    lower: f64,
    /// Nodes left (`usize::MAX`: no limit); the search is incomplete when it reaches 0.
    budget: usize,
    complete: bool,
}

impl Bb<'_> {
    fn dfs(&mut self, i: usize, cur_max: f64) {
        if self.best <= self.lower {
            return;
        }
        if self.budget == 0 {
            self.complete = false;
            return;
        }
        self.budget -= 1;
        if i == self.jobs.len() {
            if cur_max < self.best {
                self.best = cur_max;
                self.best_assign.clone_from(&self.assign);
            }
            return;
        }
        // the remaining jobs must fit below the incumbent: when the room left on all pads is
        // less than their sum, no completion beats it (a margin keeps rounding from pruning a
        // completion that does)
        let room: f64 = self.loads.iter().map(|&l| (self.best - l).max(0.0)).sum();
        if room < self.rest[i] * (1.0 - 1e-12) {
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
            if self.best <= self.lower || !self.complete {
                return;
            }
        }
    }
}

/// The schedule of charge jobs `jobs` (s, one per drone, 0 = no charge) on `pads` identical pads:
/// (makespan, pad per job or -1, start per job or NaN, exact). Branch and bound from the LPT
/// schedule with [`makespan_lb`](super::makespan_lb) as the lower bound: always complete for up
/// to [`EXACT_MAKESPAN_MAX_JOBS`] non-empty jobs; beyond, within [`MAKESPAN_NODE_LIMIT`] nodes
/// (exact = false when the budget ran out before the schedule was proven optimal). Pads beyond
/// the number of non-empty jobs change nothing and cost nothing (any `pads` is fine). Each pad
/// charges its drones in descending order of charge time.
pub fn schedule(jobs: &[f64], pads: usize) -> (f64, Vec<i32>, Vec<f64>, bool) {
    let s = schedule_with_limit(jobs, pads, MAKESPAN_NODE_LIMIT);
    (s.makespan_s, s.pad, s.start_s, s.exact)
}

/// [`schedule`] with a node budget for more than [`EXACT_MAKESPAN_MAX_JOBS`] jobs; also returns
/// the best lower bound of the optimum it knows (the makespan itself when exact).
pub(crate) fn schedule_with_limit(jobs: &[f64], pads: usize, node_limit: usize) -> Schedule {
    let mut order: Vec<usize> = (0..jobs.len()).filter(|&i| jobs[i] > 0.0).collect();
    // descending charge time, ties by drone index (stable)
    order.sort_by(|&a, &b| jobs[b].total_cmp(&jobs[a]));
    let sorted: Vec<f64> = order.iter().map(|&i| jobs[i]).collect();
    let mut pad = vec![-1i32; jobs.len()];
    let mut start = vec![f64::NAN; jobs.len()];
    let m = sorted.len();
    if m == 0 {
        return Schedule {
            makespan_s: 0.0,
            pad,
            start_s: start,
            exact: true,
            lower_bound_s: 0.0,
        };
    }
    // never more pads than jobs: the rest would stay empty (and a huge count is not allocated)
    let k = pads.clamp(1, m);
    let (span, assign, exact, lower) = if k == m {
        (sorted[0], (0..m).collect(), true, sorted[0])
    } else if k == 1 {
        let total = sorted.iter().fold(0.0, |a, &b| a + b);
        (total, vec![0; m], true, total)
    } else {
        let (l, a) = lpt(&sorted, k);
        let total = sorted.iter().fold(0.0, |a, &b| a + b);
        let lower = sorted[0]
            .max(total / k as f64)
            .max(super::makespan_lb(&sorted, k));
        let mut rest = vec![0.0; m + 1];
        for i in (0..m).rev() {
            rest[i] = rest[i + 1] + sorted[i];
        }
        let mut bb = Bb {
            jobs: &sorted,
            rest,
            loads: vec![0.0; k],
            assign: vec![0; m],
            best: l,
            best_assign: a,
            lower,
            budget: if m <= EXACT_MAKESPAN_MAX_JOBS {
                usize::MAX
            } else {
                node_limit
            },
            complete: true,
        };
        bb.dfs(0, 0.0);
        let exact = bb.complete || bb.best <= bb.lower;
        let lb = if exact {
            bb.best
        } else {
            bb.lower.min(bb.best)
        };
        (bb.best, bb.best_assign, exact, lb)
    };
    let mut loads = vec![0.0f64; k];
    for (j, &i) in order.iter().enumerate() {
        let p = assign[j];
        pad[i] = p as i32;
        start[i] = loads[p];
        loads[p] += sorted[j];
    }
    Schedule {
        makespan_s: span,
        pad,
        start_s: start,
        exact,
        lower_bound_s: lower,
    }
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
    /// Whether the makespan is proven optimal (false only beyond 8 non-empty jobs, when the
    /// branch and bound ran out of its [`MAKESPAN_NODE_LIMIT`]).
    pub exact: bool,
    /// A lower bound of the optimal makespan (s): the makespan itself when `exact`; else the gap
    /// `makespan_s - lower_bound_s` bounds how far the schedule may be from the optimum.
    pub lower_bound_s: f64,
}

/// [`schedule`] with its input checked: every job finite and >= 0 (s), `pads >= 1` (any larger
/// count is fine: pads beyond the jobs change nothing). The jobs are copied first, so the
/// schedule is of the values checked even if the caller's buffer changes meanwhile.
pub fn charge_schedule(jobs: &[f64], pads: usize) -> Result<Schedule, CoreError> {
    let jobs = jobs.to_vec();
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
    Ok(schedule_with_limit(&jobs, pads, MAKESPAN_NODE_LIMIT))
}

//! The public queries of a [`Composer`]: one route, or many in parallel.

use std::cell::OnceCell;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};

use rayon::prelude::*;

use crate::error::{Cancel, CoreError};
use crate::shared::read_once;

use super::network::Composer;
use super::options::{Limits, Method, RouteObjective};
use super::route::{Route, Status};
use super::search::TargetBounds;

impl Composer {
    pub(super) fn check_node(&self, arg: &'static str, node: usize) -> Result<(), CoreError> {
        if node >= self.n_nodes {
            return Err(CoreError::BadNode {
                arg,
                index: None,
                node: node as i64,
                n_nodes: self.n_nodes,
            });
        }
        Ok(())
    }

    /// The (source, target) pairs of a batch from two arrays of node indices, checked: equal
    /// lengths, every index in `0..n_nodes`.
    pub fn pairs(
        &self,
        sources: &[i64],
        targets: &[i64],
    ) -> Result<Vec<(usize, usize)>, CoreError> {
        if sources.len() != targets.len() {
            return Err(CoreError::LengthMismatch {
                arg: "targets",
                len: targets.len(),
                expected: sources.len(),
                other: "sources",
            });
        }
        let nn = self.n_nodes as i64;
        let ok = |x: i64| (0..nn).contains(&x);
        // each index read once, checked, and only that value used (the arrays may be written by
        // another thread meanwhile)
        (0..sources.len())
            .map(|k| (k, (read_once(sources, k), read_once(targets, k))))
            .map(|(k, (s, t))| {
                if ok(s) && ok(t) {
                    Ok((s as usize, t as usize))
                } else {
                    Err(CoreError::BadPair {
                        index: k,
                        source: s as i128,
                        target: t as i128,
                        n_nodes: self.n_nodes,
                    })
                }
            })
            .collect()
    }

    /// Whether `target` can be reached from `source` over services with safe wind.
    pub(super) fn reachable(&self, source: usize, target: usize) -> bool {
        let mut seen = vec![false; self.n_nodes];
        let mut stack = vec![source];
        seen[source] = true;
        while let Some(x) = stack.pop() {
            if x == target {
                return true;
            }
            for &s in &self.adj[self.indptr[x]..self.indptr[x + 1]] {
                let s = s as usize;
                let y = self.v[s] as usize;
                if self.safe[s] && !seen[y] {
                    seen[y] = true;
                    stack.push(y);
                }
            }
        }
        false
    }

    pub(super) fn failure(&self, source: usize, target: usize, labels: usize) -> Route {
        let st = if self.reachable(source, target) {
            Status::Battery
        } else {
            Status::Unreachable
        };
        Route::failed(st, labels)
    }

    /// One query with the given method.
    pub fn route(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        method: Method,
    ) -> Result<Route, CoreError> {
        self.route_cancellable(source, target, objective, method, &Cancel::new())
    }

    /// [`Composer::route`], stopped by `cancel` (`Err(Cancelled)`; checked every 1024 labels).
    pub fn route_cancellable(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        method: Method,
        cancel: &Cancel,
    ) -> Result<Route, CoreError> {
        self.route_limited(
            source,
            target,
            objective,
            method,
            &Limits::default(),
            cancel,
        )
    }

    /// [`Composer::route_cancellable`] with per-request [`Limits`] of the exact search (a
    /// bounded approximation, a time limit); the baselines ignore them.
    pub fn route_limited(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        method: Method,
        limits: &Limits,
        cancel: &Cancel,
    ) -> Result<Route, CoreError> {
        self.check_node("source", source)?;
        self.check_node("target", target)?;
        let (s, t) = (self.inside(source), self.inside(target));
        let r = self.run(s, t, objective, method, limits, cancel);
        cancel.check()?;
        Ok(self.outside(r))
    }

    /// The internal index of the caller's node `x` (see `Composer::new_ordered`).
    #[inline]
    pub(super) fn inside(&self, x: usize) -> usize {
        match self.node_in.is_empty() {
            true => x,
            false => self.node_in[x] as usize,
        }
    }

    /// `r` with its nodes in the caller's numbering.
    fn outside(&self, mut r: Route) -> Route {
        if !self.node_of.is_empty() {
            for x in &mut r.nodes {
                *x = self.node_of[*x] as usize;
            }
        }
        r
    }

    pub(super) fn run(
        &self,
        source: usize,
        target: usize,
        objective: RouteObjective,
        method: Method,
        limits: &Limits,
        cancel: &Cancel,
    ) -> Route {
        let started = std::time::Instant::now();
        let mut r = match method {
            Method::Exact => self.exact(source, target, objective, limits, cancel),
            Method::DijkstraThenCheck => self.dijkstra_then_check(source, target),
            Method::DijkstraNodeTime => self.dijkstra_node_time(source, target),
        };
        if method != Method::Exact {
            r.optimal = false;
            r.lower_bound = f64::NAN;
        }
        r.elapsed_s = started.elapsed().as_secs_f64();
        r
    }

    /// Many queries in parallel (rayon); each result is independent of the thread count.
    pub fn route_many(
        &self,
        pairs: &[(usize, usize)],
        objective: RouteObjective,
        method: Method,
    ) -> Result<Vec<Route>, CoreError> {
        self.route_many_cancellable(pairs, objective, method, &Cancel::new())
    }

    /// [`Composer::route_many`], stopped by `cancel`: checked before each request (and inside
    /// each exact search); once set, the batch returns `Err(Cancelled)` and no route of it.
    pub fn route_many_cancellable(
        &self,
        pairs: &[(usize, usize)],
        objective: RouteObjective,
        method: Method,
        cancel: &Cancel,
    ) -> Result<Vec<Route>, CoreError> {
        self.route_many_limited(pairs, objective, method, &Limits::default(), cancel)
    }

    /// [`Composer::route_many_cancellable`] with the same [`Limits`] for every request.
    pub fn route_many_limited(
        &self,
        pairs: &[(usize, usize)],
        objective: RouteObjective,
        method: Method,
        limits: &Limits,
        cancel: &Cancel,
    ) -> Result<Vec<Route>, CoreError> {
        self.route_many_counted(
            pairs,
            objective,
            method,
            limits,
            cancel,
            &AtomicUsize::new(0),
        )
    }

    /// [`Composer::route_many_limited`], adding 1 to `done` as each request is answered (a
    /// caller's progress bar reads it meanwhile, from another thread).
    pub fn route_many_counted(
        &self,
        pairs: &[(usize, usize)],
        objective: RouteObjective,
        method: Method,
        limits: &Limits,
        cancel: &Cancel,
        done: &AtomicUsize,
    ) -> Result<Vec<Route>, CoreError> {
        for (k, &(s, t)) in pairs.iter().enumerate() {
            if s >= self.n_nodes || t >= self.n_nodes {
                return Err(CoreError::BadPair {
                    index: k,
                    source: s as i128,
                    target: t as i128,
                    n_nodes: self.n_nodes,
                });
            }
        }
        let inner: Vec<(usize, usize)>;
        let pairs = match self.node_in.is_empty() {
            true => pairs,
            false => {
                inner = pairs
                    .iter()
                    .map(|&(s, t)| (self.inside(s), self.inside(t)))
                    .collect();
                &inner[..]
            }
        };
        if method != Method::Exact {
            let routes: Vec<Route> = pairs
                .par_iter()
                .with_min_len(1)
                .map(|&(s, t)| {
                    if cancel.is_cancelled() {
                        Route::failed(Status::LabelLimit, 0)
                    } else {
                        let r = self.outside(self.run(s, t, objective, method, limits, cancel));
                        done.fetch_add(1, AtomicOrdering::Relaxed);
                        r
                    }
                })
                .collect();
            cancel.check()?;
            return Ok(routes);
        }
        // the exact method: the requests grouped by target, so that the bounds that depend on
        // the target alone (its reverse Dijkstras, `TargetBounds`) are computed once per target
        // and shared by its requests, in request order within a group; the routes are the same
        // as one request at a time. A group runs on one thread, so a large one (a batch that
        // mostly goes to one depot) is cut into pieces that keep every thread busy, each with
        // bounds of its own
        let mut order: Vec<usize> = (0..pairs.len()).collect();
        order.sort_by_key(|&k| (pairs[k].1, k));
        let piece = pairs
            .len()
            .div_ceil(4 * rayon::current_num_threads())
            .max(1);
        let groups: Vec<&[usize]> = order
            .chunk_by(|&a, &b| pairs[a].1 == pairs[b].1)
            .flat_map(|g| g.chunks(piece))
            .collect();
        let done: Vec<Vec<Route>> = groups
            .par_iter()
            .with_min_len(1)
            .map(|g| {
                let shared = OnceCell::new();
                g.iter()
                    .map(|&k| {
                        let (s, t) = pairs[k];
                        if cancel.is_cancelled() {
                            return Route::failed(Status::LabelLimit, 0);
                        }
                        let started = std::time::Instant::now();
                        let mut r = if s == t {
                            self.exact(s, t, objective, limits, cancel)
                        } else {
                            let tb = shared.get_or_init(|| {
                                let sources: Vec<usize> = g.iter().map(|&k| pairs[k].0).collect();
                                TargetBounds::new(self, t, objective, &sources)
                            });
                            self.exact_search_limited(s, tb, limits, cancel)
                        };
                        r.elapsed_s = started.elapsed().as_secs_f64();
                        done.fetch_add(1, AtomicOrdering::Relaxed);
                        self.outside(r)
                    })
                    .collect()
            })
            .collect();
        cancel.check()?;
        let mut routes: Vec<Option<Route>> = vec![None; pairs.len()];
        for (g, rs) in groups.iter().zip(done) {
            for (&k, r) in g.iter().zip(rs) {
                routes[k] = Some(r);
            }
        }
        Ok(routes
            .into_iter()
            .map(|r| r.expect("every request is answered"))
            .collect())
    }
}

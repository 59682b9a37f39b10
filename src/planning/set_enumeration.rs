//! Step 2: every n-set of valid points the hand can reach.

use super::plan::SetEnumerationOutput;
use super::point_filter::within_budget;
use super::{Planner, binomial};
use crate::geometry::Surface;
use std::time::Instant;

impl Planner<'_> {
    /// Step 2: every n-set of `valid` points (ascending indices) within the hand's span that
    /// the hand can reach, depth first, at most `max_sets` sets tested.
    pub fn set_enumeration(
        &self,
        surface: &Surface,
        valid: &[usize],
        max_sets: u64,
    ) -> SetEnumerationOutput {
        self.set_enumeration_until(surface, valid, max_sets, None)
    }

    /// Step 2 with a deadline. Sets are grouped by their first point; large enumerations run
    /// the groups in parallel (rayon) and join them in order, so a complete enumeration gives
    /// the same sets in the same order as a sequential one. When `max_sets` or the deadline
    /// cuts it short, which sets were tested depends on the threads' timing.
    pub fn set_enumeration_until(
        &self,
        surface: &Surface,
        valid: &[usize],
        max_sets: u64,
        deadline: Option<Instant>,
    ) -> SetEnumerationOutput {
        use rayon::prelude::*;
        use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
        let n = self.hand.fingers();
        let span = self.hand.span();
        let len = valid.len();
        let total = binomial(len, n);
        let tested = AtomicU64::new(0);
        let (truncated, timed_out) = (AtomicBool::new(false), AtomicBool::new(false));
        let stop = || truncated.load(Relaxed) || timed_out.load(Relaxed);
        // The sets whose first point is valid[k]: (reachable sets, candidates, complete).
        let group = |k: usize| -> (Vec<usize>, u64, bool) {
            let (mut sets, mut candidates, mut complete) = (Vec::new(), 0u64, true);
            if len - k < n || n == 0 {
                return (sets, candidates, complete);
            }
            let mut chosen = Vec::with_capacity(n);
            chosen.push(valid[k]);
            enumerate(surface, valid, k + 1, n, span, &mut chosen, &mut |set| {
                if stop() {
                    complete = false;
                    return false;
                }
                let c = tested.fetch_add(1, Relaxed);
                if c >= max_sets {
                    truncated.store(true, Relaxed);
                    complete = false;
                    return false;
                }
                if c.is_multiple_of(256) && deadline.is_some_and(|d| Instant::now() >= d) {
                    timed_out.store(true, Relaxed);
                    complete = false;
                    return false;
                }
                candidates += 1;
                if self.hand.reachable(surface, set) {
                    sets.extend_from_slice(set);
                }
                true
            });
            (sets, candidates, complete)
        };
        let groups: Vec<(Vec<usize>, u64, bool)> = if total > PARALLEL_SETS {
            (0..len).into_par_iter().map(group).collect()
        } else {
            (0..len).map(group).collect()
        };
        let mut out = SetEnumerationOutput {
            sets: Vec::new(),
            candidates: 0,
            truncated: truncated.load(Relaxed),
            timed_out: timed_out.load(Relaxed),
            coverage: 0.0,
        };
        let mut covered = 0.0;
        let mut all = true;
        for (k, (sets, candidates, complete)) in groups.into_iter().enumerate() {
            out.sets.extend(sets);
            out.candidates += candidates;
            if complete {
                covered += binomial(len - k - 1, n.saturating_sub(1));
            }
            all &= complete;
        }
        out.coverage = if all || total == 0.0 {
            1.0
        } else {
            (covered / total).min(1.0)
        };
        out
    }

    /// As many of `wanted` points as leave at most `budget` candidate sets, at least n and
    /// at most `z`.
    pub(super) fn within_sets(&self, wanted: usize, z: usize, budget: f64) -> usize {
        let n = self.hand.fingers();
        within_budget(wanted, n, budget).max(n).min(z)
    }
}

/// Above this many sets C(z′, n), step 2 runs in parallel.
pub(super) const PARALLEL_SETS: f64 = 20_000.0;

/// Depth-first n-subsets of `valid` in ascending order whose points are pairwise within `span`;
/// `visit` returns false to stop.
pub(super) fn enumerate(
    surface: &Surface,
    valid: &[usize],
    start: usize,
    n: usize,
    span: f64,
    chosen: &mut Vec<usize>,
    visit: &mut dyn FnMut(&[usize]) -> bool,
) -> bool {
    if chosen.len() == n {
        return visit(chosen);
    }
    for k in start..valid.len() {
        if valid.len() - k < n - chosen.len() {
            break;
        }
        let p = valid[k];
        if chosen
            .iter()
            .any(|&q| surface.distance_squared(p, q) > span * span)
        {
            continue;
        }
        chosen.push(p);
        let go_on = enumerate(surface, valid, k + 1, n, span, chosen, visit);
        chosen.pop();
        if !go_on {
            return false;
        }
    }
    true
}

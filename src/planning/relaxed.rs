//! The relaxed pass: when the strict pass finds nothing, or nothing of the best tier, the
//! most probable points (spread over the object) without the set tree, and its last resort.

use super::plan::{Plan, PointFilterOutput};
use super::settings::PlannerSettings;
use super::{Planner, micros};
use crate::geometry::Surface;
use std::time::Instant;

/// Which pass of the planner a run of the four steps is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Pass {
    /// Step 1 as the point tree says.
    Strict,
    /// The relaxed step 1 ([`Planner::relaxed_point_filter`]), step 3 without the set tree.
    Relaxed,
    /// The relaxed pass's last resort ([`Planner::spread_point_filter`]).
    Spread,
}

/// Most milliseconds the relaxed pass's last resort may take (within the plan's deadline).
pub const LAST_RESORT_MS: u64 = 1000;

impl Planner<'_> {
    /// The best tier ([`Planner::tier`]) among a plan's grasps (`u8::MAX` for none).
    pub(super) fn best_tier(
        &self,
        surface: &Surface,
        plan: &Plan,
        settings: &PlannerSettings,
    ) -> u8 {
        plan.grasps
            .iter()
            .map(|g| {
                let set: Vec<usize> = g.contacts.iter().map(|c| c.index).collect();
                self.tier(surface, &set, settings)
            })
            .min()
            .unwrap_or(u8::MAX)
    }

    /// With `prefer_force_closure` and `relax`, and time left: the relaxed pass when the
    /// strict pass's best grasps are robust force closure but none within `max_lever` (kept
    /// when it gives one within it), or, for a hand that holds only in force closure
    /// ([`Hand::needs_force_closure`]), when none of them is force closure (kept when it
    /// gives one that is). Step 1's filter learns where the operators' grasps were; a center
    /// of mass asked closer than the examples went may lie where it admits no point at or
    /// above `point_threshold`, and on an object unlike theirs (a paddle, a frying pan) the
    /// points it admits may hold no three fingertips in force closure.
    pub(super) fn relaxed_for_tier(
        &self,
        surface: &Surface,
        settings: &PlannerSettings,
        deadline: Option<Instant>,
        strict: Plan,
        t_all: Instant,
    ) -> Plan {
        let searching = settings.prefer_force_closure && !settings.require_force_closure;
        if strict.grasps.is_empty()
            || !searching
            || !settings.relax
            || !settings.point_filter
            || deadline.is_some_and(|d| Instant::now() >= d)
        {
            return strict;
        }
        // For a parallel jaw only gravity's lever: going past the filter for force closure
        // itself finds grasps on features the operators never chose, which hold in theory and
        // drop in practice (every point tried on the real-mesh eval: more force closure,
        // fewer lifts, ten times the time; the relaxed pass: 2 fewer lifts of 150).
        // Tier 1 needs a grasp beyond the lever: without one (and for a hand that does not
        // need closure), no force-closure test is run.
        let far = strict
            .grasps
            .iter()
            .any(|g| g.quality.lever.is_some_and(|l| l > settings.max_lever));
        let needs_closure = self.hand.needs_force_closure();
        if !needs_closure && !far {
            return strict;
        }
        let strict_tier = self.best_tier(surface, &strict, settings);
        // A hand that holds only in force closure, with none among the strict pass's grasps
        // (tiers 4 and 5): the relaxed pass, kept when it gives one.
        let for_closure = strict_tier >= 4 && needs_closure;
        if !for_closure && (!far || strict_tier != 1) {
            return strict;
        }
        let mut wide = self.stages(surface, settings, Pass::Relaxed, deadline);
        let wide_tier = self.best_tier(surface, &wide, settings);
        if (for_closure && wide_tier >= 4) || (!for_closure && wide_tier != 0) {
            let mut strict = strict;
            strict.timings_us.total = micros(t_all);
            return strict;
        }
        wide.stages.relaxed_for_lever = !for_closure;
        wide.stages.relaxed_for_closure = for_closure;
        wide.strict_stages = Some(strict.stages);
        wide.timings_us.total = micros(t_all);
        wide
    }

    /// How many points the relaxed step 1 keeps of `z`: `relaxed_fraction` of them, and no
    /// more than leave a quarter of [`Hand::candidate_budget`] sets (for three fingers
    /// C(z′, 3) grows fast: a quarter of 2,048 cloud points would be 22 million sets); at
    /// least n.
    pub fn relaxed_count(&self, z: usize, settings: &PlannerSettings) -> usize {
        self.within_relaxed_budget(self.relaxed_wanted(z, settings), z)
    }

    /// At most `wanted` of `z` points, no more than leave a quarter of
    /// [`Hand::candidate_budget`] sets, at least n.
    pub(super) fn within_relaxed_budget(&self, wanted: usize, z: usize) -> usize {
        self.within_sets(wanted, z, self.hand.candidate_budget() / 4.0)
    }

    /// `count` points spread over the whole object (the most probable of each cell of a
    /// grid), whatever the point tree says of them.
    pub(super) fn spread_over_all(&self, surface: &Surface, count: usize) -> PointFilterOutput {
        let all = PointFilterOutput {
            features: surface.local_features(),
            valid: (0..surface.len()).collect(),
        };
        let valid = self.spread(surface, &all, count);
        PointFilterOutput { valid, ..all }
    }

    /// Step 1 of the relaxed pass: [`Planner::relaxed_count`] points, the most probable
    /// ones, or when the hand's budget cuts `relaxed_fraction` of them, that many spread over
    /// the object (see [`PlannerSettings::relax`]).
    pub fn relaxed_point_filter(
        &self,
        surface: &Surface,
        settings: &PlannerSettings,
    ) -> PointFilterOutput {
        let z = surface.len();
        let count = self.relaxed_count(z, settings);
        if count < self.relaxed_wanted(z, settings) {
            self.spread_over_all(surface, count)
        } else {
            self.most_probable_points(surface, count)
        }
    }

    /// How many points the relaxed pass's last resort spreads over the object: as many of
    /// `z` as leave [`Hand::last_resort_budget`] sets (at least n).
    pub(super) fn spread_count(&self, z: usize) -> usize {
        self.within_sets(z, z, self.hand.last_resort_budget())
    }

    /// The relaxed pass's last resort when its most probable points reach nothing:
    /// [`Planner::spread_count`] points spread over the whole object (the most probable of
    /// each cell of a grid), whatever the point tree says of them.
    pub(super) fn spread_point_filter(&self, surface: &Surface) -> PointFilterOutput {
        self.spread_over_all(surface, self.spread_count(surface.len()))
    }

    /// `relaxed_fraction` of `z` points, before the hand's budget.
    pub(super) fn relaxed_wanted(&self, z: usize, settings: &PlannerSettings) -> usize {
        ((settings.relaxed_fraction * z as f64).ceil() as usize).min(z)
    }
}

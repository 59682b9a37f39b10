//! The four steps and the [`Planner`] that runs them. Pure and synchronous.
//!
//! 1. [`Planner::point_filter`]: the point tree keeps the z′ valid points of the z;
//! 2. [`Planner::set_enumeration`]: every n-set of valid points the hand can reach;
//! 3. [`Planner::set_selection`]: the set tree admits sets, the nearest good example ranks them;
//! 4. [`Planner::hand_configuration`]: the plugin's IK solutions, chosen by weighted nearest
//!    neighbour to the nearest example's joint values.

mod hand_configuration;
mod plan;
mod point_filter;
mod relaxed;
mod set_enumeration;
mod set_selection;
mod settings;

pub use hand_configuration::Tiers;
pub use plan::{
    Contact, EmptyReason, Explanation, Grasp, Plan, PointFilterOutput, RankedSet,
    SetEnumerationOutput, SetSelectionOutput, Stage, StageCounts, StageTimings,
};
pub use relaxed::LAST_RESORT_MS;
pub use settings::PlannerSettings;

use crate::geometry::{GeometryError, ObjectRef, Surface};
use crate::hands::Hand;
use crate::learning::kernel::CosineTree;
use crate::model::{BUNDLE_FORMAT, ModelBundle};
use hand_configuration::Found;
use point_filter::within_budget;
use relaxed::Pass;
use set_selection::{CANDIDATES_PER_GRASP, set_tree_kernel};
use std::time::Instant;

/// Why a plan could not be made at all (as opposed to a plan with no grasp, which is a
/// [`Plan`] with an [`EmptyReason`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The object is invalid.
    #[error("object.{}", .0)]
    Object(#[from] GeometryError),
    /// A setting is out of range.
    #[error("{field}: {reason}")]
    Settings {
        /// Which.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The stored model does not fit what this planner expects (its trees test other
    /// features, it holds no good set, its format is another): the server's fault, not the
    /// request's.
    #[error("the stored model is unusable: {0}")]
    Model(String),
    /// The model was trained for another hand.
    #[error(
        "the model is for a {model} hand with {model_fingers} fingers, the hand is {hand} with {hand_fingers}"
    )]
    HandMismatch {
        /// Plugin of the model.
        model: String,
        /// Fingers of the model.
        model_fingers: usize,
        /// Plugin of the hand.
        hand: String,
        /// Fingers of the hand.
        hand_fingers: usize,
    },
}

/// Runs the four steps with one model and one hand.
#[derive(Debug, Clone)]
pub struct Planner<'a> {
    model: &'a ModelBundle,
    hand: &'a dyn Hand,
    set_tree: Option<CosineTree>,
}

/// C(z, n) as a float (exact up to 2^53, then approximate).
pub fn binomial(z: usize, n: usize) -> f64 {
    if n > z {
        return 0.0;
    }
    let n = n.min(z - n);
    (0..n)
        .fold(1.0, |acc, i| acc * (z - i) as f64 / (i + 1) as f64)
        .round()
}

fn micros(t: Instant) -> u64 {
    t.elapsed().as_micros() as u64
}

impl<'a> Planner<'a> {
    /// A planner for `hand` with `model`.
    ///
    /// # Errors
    /// [`PlanError::HandMismatch`] when the model was trained for another kind of hand.
    pub fn new(model: &'a ModelBundle, hand: &'a dyn Hand) -> Result<Self, PlanError> {
        if model.plugin != hand.plugin() || model.fingers != hand.fingers() {
            return Err(PlanError::HandMismatch {
                model: model.plugin.clone(),
                model_fingers: model.fingers,
                hand: hand.plugin().to_string(),
                hand_fingers: hand.fingers(),
            });
        }
        let n = hand.fingers();
        let local = model.features.local_names().len();
        let global = model.features.global_names(n).len();
        let invalid = |reason: String| Err(PlanError::Model(reason));
        if model.format != BUNDLE_FORMAT {
            return invalid(format!(
                "bundle format {} (this server reads {})",
                model.format, BUNDLE_FORMAT
            ));
        }
        if model.features.check().is_err() || model.sampling.check().is_err() {
            return invalid("the model's feature or sampling settings are out of range".into());
        }
        if model.point_tree.attributes().len() != local {
            return invalid(format!(
                "the point tree tests {} attributes, the feature settings give {local}",
                model.point_tree.attributes().len()
            ));
        }
        if model.set_tree.attributes().len() != global || model.good_sets.dim() != global {
            return invalid(format!(
                "the set tree ({} attributes) and the good sets ({} values) do not match the {global} global features of {n} contacts",
                model.set_tree.attributes().len(),
                model.good_sets.dim()
            ));
        }
        if model.good_sets.is_empty() {
            return invalid("the model stores no good example".into());
        }
        Ok(Self {
            model,
            hand,
            set_tree: set_tree_kernel(&model.set_tree),
        })
    }

    /// Builds the surface of `object` with the model's sampling and feature settings.
    ///
    /// # Errors
    /// [`PlanError::Object`] for an invalid object, or one of the other dimension than the
    /// hand's (named `contour` or `points`, whichever was sent).
    pub fn surface<'o>(&self, object: impl Into<ObjectRef<'o>>) -> Result<Surface, PlanError> {
        self.surface_with(object, PlannerSettings::default().mirror_hidden_side)
    }

    /// [`Planner::surface`], mirroring a one-sided cloud's hidden side or not
    /// ([`PlannerSettings::mirror_hidden_side`]).
    ///
    /// # Errors
    /// As [`Planner::surface`].
    pub fn surface_with<'o>(
        &self,
        object: impl Into<ObjectRef<'o>>,
        mirror_hidden_side: bool,
    ) -> Result<Surface, PlanError> {
        let object = object.into();
        if let Some(e) = crate::hands::dims_mismatch(self.hand, object) {
            return Err(PlanError::Object(e));
        }
        Ok(Surface::from_input_completed(
            object,
            &self.model.sampling,
            &self.model.features,
            mirror_hidden_side,
        )?)
    }

    /// Plans grasps on `object`.
    ///
    /// # Errors
    /// [`PlanError`] for an invalid object or settings; a plan that finds nothing is `Ok` with
    /// a reason.
    pub fn plan<'o>(
        &self,
        object: impl Into<ObjectRef<'o>>,
        settings: &PlannerSettings,
    ) -> Result<Plan, PlanError> {
        // Checked here too so that invalid settings cost no surface.
        settings.check()?;
        let t0 = Instant::now();
        let surface = self.surface_with(object, settings.mirror_hidden_side)?;
        let surface_us = micros(t0);
        let mut plan = self.plan_surface_from(&surface, settings, t0)?;
        plan.timings_us.surface = surface_us;
        plan.timings_us.total = micros(t0);
        Ok(plan)
    }

    /// The four steps on a surface already built ([`Planner::surface`]), the deadline counted
    /// from `start`.
    fn plan_surface_from(
        &self,
        surface: &Surface,
        settings: &PlannerSettings,
        start: Instant,
    ) -> Result<Plan, PlanError> {
        settings.check()?;
        if surface.feature_settings() != &self.model.features {
            return Err(PlanError::Settings {
                field: "surface",
                reason: "the surface was built with other feature settings than the model's; use Planner::surface".into(),
            });
        }
        let t_all = Instant::now();
        let deadline = settings
            .deadline_ms
            .map(|ms| start + std::time::Duration::from_millis(ms));
        let strict = self.stages(surface, settings, Pass::Strict, deadline);
        // Unless the hand's budget cuts it, the relaxed step 1 keeps the most probable
        // points, a subset of the strict one's when the strict one kept more: if none of
        // those sets was reachable (and max_sets did not cut step 2 short), none of the
        // relaxed ones is. Cut by the budget, it spreads its points over the whole object
        // instead, and may reach what the strict points did not. Past the deadline a
        // relaxed pass cannot help.
        let relaxed_points = self.relaxed_count(surface.len(), settings);
        let relaxed_spreads = relaxed_points < self.relaxed_wanted(surface.len(), settings);
        // Whether the relaxed points hold some the strict pass did not search.
        let new_points = strict.stages.truncated
            || relaxed_spreads
            || strict.stages.valid_points < relaxed_points;
        let relaxable = strict.grasps.is_empty()
            && settings.relax
            && settings.point_filter
            && strict.reason.as_ref().is_some_and(|r| match r.stage {
                Stage::PointFilter => true,
                Stage::SetEnumeration => new_points,
                Stage::SetSelection => strict.stages.admitted_sets == 0,
                // Every ranked set rejected by the hand's final test (the 3D jaw's body
                // against the caller's points): other points may still hold a grasp.
                Stage::HandConfiguration => new_points,
            });
        if !relaxable {
            if !new_points {
                // The strict pass already searched every reachable set of those points.
                return Ok(strict);
            }
            return Ok(self.relaxed_for_tier(surface, settings, deadline, strict, t_all));
        }
        let mut plan = self.stages(surface, settings, Pass::Relaxed, deadline);
        // The most probable points gave no grasp: points spread over the whole object, as
        // many as the hand's last-resort budget allows, when they are more than the relaxed
        // pass searched (also when it spread its own, fewer: the 3D jaw's last resort takes
        // every point of a cloud of up to 3,162). (Not tried when the strict pass's points already held the
        // relaxed ones and none was reachable: the early return above.)
        if plan.grasps.is_empty()
            && self.spread_count(surface.len()) > relaxed_points
            && deadline.is_none_or(|d| Instant::now() < d)
        {
            // Up to LAST_RESORT_MS more, within the deadline: millions of sets on an object
            // where most pairs are reachable would take seconds.
            let cap = Instant::now() + std::time::Duration::from_millis(LAST_RESORT_MS);
            let bound = Some(deadline.map_or(cap, |d| d.min(cap)));
            let spread = self.stages(surface, settings, Pass::Spread, bound);
            if !spread.grasps.is_empty() {
                plan = spread;
            }
        }
        if plan.grasps.is_empty() {
            // Nothing either way: the strict pass's reason is the one to give, with the
            // time of both passes.
            let mut strict = strict;
            strict.timings_us.total = micros(t_all);
            return Ok(strict);
        }
        plan.relaxed = strict.reason;
        plan.strict_stages = Some(strict.stages);
        plan.timings_us.total = micros(t_all);
        Ok(plan)
    }

    /// The four steps once: strict, or relaxed (step 1 keeps the most probable points, spread
    /// over the object when the hand's budget cuts them; step 3 skips the tree).
    fn stages(
        &self,
        surface: &Surface,
        settings: &PlannerSettings,
        pass: Pass,
        deadline: Option<Instant>,
    ) -> Plan {
        let relaxed = pass != Pass::Strict;
        let t_all = Instant::now();
        let n = self.hand.fingers();
        let z = surface.len();
        let mut timings = StageTimings::default();
        let mut stages = StageCounts::before_step_1(z, n, surface.mirrored_len());
        let finish = |stages: StageCounts,
                      mut timings: StageTimings,
                      grasps: Vec<Grasp>,
                      reason: Option<EmptyReason>| {
            timings.total = micros(t_all);
            Plan {
                grasps,
                stages,
                timings_us: timings,
                reason,
                relaxed: None,
                strict_stages: None,
            }
        };

        let t = Instant::now();
        let mut filtered = if pass == Pass::Spread {
            self.spread_point_filter(surface)
        } else if relaxed {
            self.relaxed_point_filter(surface, settings)
        } else {
            self.point_filter(surface, settings.point_filter, settings.point_threshold)
        };
        if !relaxed
            && settings.point_filter
            && binomial(filtered.valid.len(), n) > self.hand.candidate_budget()
        {
            let count = within_budget(filtered.valid.len(), n, self.hand.candidate_budget());
            filtered.valid = self.spread(surface, &filtered, count);
            stages.capped = true;
        }
        timings.point_filter = micros(t);
        stages.valid_points = filtered.valid.len();
        stages.filtered_sets = binomial(filtered.valid.len(), n);
        if stages.filtered_sets > 0.0 {
            stages.reduction = Some(stages.brute_force_sets / stages.filtered_sets);
        }
        if filtered.valid.len() < n {
            let reason = EmptyReason {
                stage: Stage::PointFilter,
                reason: format!(
                    "the point tree admitted {} of {z} points; a {n}-finger grasp needs at least {n}",
                    filtered.valid.len()
                ),
            };
            return finish(stages, timings, Vec::new(), Some(reason));
        }

        let t = Instant::now();
        let sets =
            self.set_enumeration_until(surface, &filtered.valid, settings.max_sets, deadline);
        timings.set_enumeration = micros(t);
        stages.candidate_sets = sets.candidates;
        stages.reachable_sets = sets.sets.len() / n;
        stages.truncated = sets.truncated;
        stages.timed_out = sets.timed_out;
        stages.coverage = sets.coverage;
        if sets.sets.is_empty() {
            let reason = self.nothing_reachable(&sets, settings);
            return finish(stages, timings, Vec::new(), Some(reason));
        }

        let t = Instant::now();
        // Rank only the sets that can be among the top k (with room for the diversity rule to
        // skip near-duplicates); rank them all if that room runs out.
        let keep = CANDIDATES_PER_GRASP * settings.top_k;
        let use_tree = !relaxed;
        let selection = self.select(surface, &sets.sets, settings, Some(keep), use_tree);
        timings.set_selection = micros(t);
        stages.admitted_sets = selection.admitted;
        if selection.ranked.is_empty() {
            let reason = nothing_ranked(&selection, stages.reachable_sets, settings.mu);
            return finish(stages, timings, Vec::new(), Some(reason));
        }

        let t = Instant::now();
        // Each set's tier, computed once for the passes below.
        let tiers = Tiers::new(sets.sets.len() / n.max(1));
        let (grasps, first_tier) = self.hand_configuration(
            surface, &filtered, &sets.sets, &selection, settings, deadline, &tiers,
        );
        let found = Found {
            surface,
            filtered: &filtered,
            sets: &sets.sets,
            settings,
            deadline,
            tiers: &tiers,
            use_tree,
        };
        let (grasps, beyond_tree) = self.search_further(&found, selection, grasps, first_tier);
        stages.beyond_tree = beyond_tree;
        timings.hand_configuration = micros(t);
        let reason = grasps.is_empty().then(|| EmptyReason {
            stage: Stage::HandConfiguration,
            reason: "the hand found no configuration for any admitted set".into(),
        });
        finish(stages, timings, grasps, reason)
    }
}

impl Planner<'_> {
    /// Why step 2 found no reachable set.
    fn nothing_reachable(
        &self,
        sets: &SetEnumerationOutput,
        settings: &PlannerSettings,
    ) -> EmptyReason {
        EmptyReason {
            stage: Stage::SetEnumeration,
            reason: format!(
                "none of the {} sets of valid points within the hand's span of {:.3} m is reachable by the {} hand{}",
                sets.candidates,
                self.hand.span(),
                self.hand.plugin(),
                if sets.truncated {
                    format!(" (enumeration stopped at max_sets = {})", settings.max_sets)
                } else if sets.timed_out {
                    format!(
                        " (enumeration stopped at the deadline, {:.1} % covered)",
                        100.0 * sets.coverage
                    )
                } else {
                    String::new()
                }
            ),
        }
    }
}

/// Why step 3 ranked none of the `reachable` sets.
fn nothing_ranked(selection: &SetSelectionOutput, reachable: usize, mu: f64) -> EmptyReason {
    let why = if selection.admitted == 0 {
        "the set tree admitted none of them".to_string()
    } else if selection.rankable == 0 {
        format!(
            "none of the {} the set tree admitted is force closure at μ = {mu}",
            selection.admitted
        )
    } else {
        format!(
            "no nearest good example could be found for the {} sets the tree admitted",
            selection.rankable
        )
    };
    EmptyReason {
        stage: Stage::SetSelection,
        reason: format!("{reachable} sets are reachable but {why}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomials_and_reduction() {
        assert_eq!(binomial(5, 2), 10.0);
        assert_eq!(binomial(1000, 2), 499_500.0);
        assert_eq!(binomial(1, 2), 0.0);
        assert_eq!(binomial(10, 0), 1.0);
        assert!((binomial(100, 3) - 161_700.0).abs() < 1e-6);
    }
}

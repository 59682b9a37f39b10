//! Per-request planning options and their checks.

use super::PlanError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Per-request planning options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlannerSettings {
    /// How many grasps to return.
    pub top_k: usize,
    /// Friction coefficient for the quality figures (and the optional filter).
    pub mu: f64,
    /// Run step 1; when false every point is valid (the brute-force baseline).
    pub point_filter: bool,
    /// Step 1 keeps a point when the point tree gives it at least this probability of being
    /// valid (the leaf's training distribution); 0.5 is the tree's own verdict.
    pub point_threshold: f64,
    /// Drop sets that are not force closure before ranking.
    pub require_force_closure: bool,
    /// Step 4 takes the ranked sets that are force closure (by the surface's normals) before
    /// those that are not, among the nearest it ranks (16 per grasp asked): beyond the paper,
    /// which ranks by the nearest good example alone. First of all go the sets that stay
    /// force closure with each friction cone narrowed by the spread of the normals around its
    /// contact (`CloudSurface::robust_force_closure`; in 2D the same as force closure), so
    /// that a grasp on faces beats one resting on an edge. Cheaper than
    /// `require_force_closure`, which tests every admitted set, and it still answers when
    /// none is.
    pub prefer_force_closure: bool,
    /// With `prefer_force_closure`, a two-finger grasp on a cloud whose gravity lever
    /// (`quality.lever`: how far the center of mass lies off its closing line, across
    /// gravity) exceeds this many metres ranks after those within it in its force-closure
    /// tier: the pads' torsional friction must hold the weight times the lever, and a grasp
    /// far from the center lets the object pivot out. The default, 2 cm, is about what two
    /// rubber pads pressed with 70 N hold for a 0.5 kg object on a few millimetres of contact
    /// (2 · ⅔ · μ · F · a at μ 0.5, a 3 mm: 0.14 N·m ≈ 4.9 N × 2.9 cm).
    pub max_lever: f64,
    /// A one-sided cloud (a single view) with a given `center_of_mass` gets its hidden side
    /// by symmetry about that center before planning; contacts on it say `observed: false`
    /// and `stages.mirrored_points` counts the points added. See `CloudSurface::new`.
    pub mirror_hidden_side: bool,
    /// Most sets step 2 may enumerate; past it the plan stops enumerating and says so.
    pub max_sets: u64,
    /// Two returned grasps must differ by more than this many contact-patch radii on some
    /// contact, so that top-k are alternatives rather than neighbours of one grasp.
    pub diversity: f64,
    /// When the strict pass finds no grasp because step 1 kept too few points, no set of
    /// valid points is reachable, or the set tree admitted no reachable set: plan again with
    /// step 1 keeping its `relaxed_fraction` most probable points (when the hand's candidate
    /// budget allows fewer, that many spread over the object: the most probable of each
    /// cell of a grid) and step 3 ranking every reachable set by its nearest good example
    /// (the tree's admission skipped); when those points give no grasp, once more with as
    /// many points as the budget allows spread over the whole object, whatever the point
    /// tree says of them (on a small object, all of them). The plan says so in `relaxed`. With
    /// `prefer_force_closure`, also when the strict pass's best grasps are robust force
    /// closure but none within `max_lever` (`stages.relaxed_for_lever`), and for a hand that
    /// holds only in force closure when none of them is (`stages.relaxed_for_closure`).
    pub relax: bool,
    /// Share of the points the relaxed step 1 keeps (at least n).
    pub relaxed_fraction: f64,
    /// Milliseconds from the start of the plan (surface building included) after which step 2
    /// stops enumerating and the plan goes on with the sets found so far (it says so, with
    /// the share it covered). Only step 2, the one that grows as C(z′, n), is cut short.
    pub deadline_ms: Option<u64>,
    /// Step 4: a factor on the weight of each named joint (others keep 1), on top of the
    /// default weighting that favours joints nearer the fingertip.
    pub joint_weights: BTreeMap<String, f64>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            top_k: 1,
            mu: 0.5,
            point_filter: true,
            point_threshold: 0.3,
            require_force_closure: false,
            prefer_force_closure: true,
            max_lever: 0.02,
            mirror_hidden_side: true,
            max_sets: 5_000_000,
            diversity: 2.0,
            relax: true,
            relaxed_fraction: 0.25,
            deadline_ms: None,
            joint_weights: BTreeMap::new(),
        }
    }
}

impl PlannerSettings {
    /// Checks ranges.
    ///
    /// # Errors
    /// [`PlanError::Settings`] naming the field.
    pub fn check(&self) -> Result<(), PlanError> {
        let bad = |field: &'static str, reason: String| PlanError::Settings { field, reason };
        if self.top_k == 0 || self.top_k > 100 {
            return Err(bad(
                "top_k",
                format!("must be in 1..=100, got {}", self.top_k),
            ));
        }
        if !(self.mu.is_finite() && self.mu >= 0.0 && self.mu <= 10.0) {
            return Err(bad("mu", format!("must be in [0, 10], got {}", self.mu)));
        }
        if !(self.point_threshold.is_finite()
            && self.point_threshold > 0.0
            && self.point_threshold <= 1.0)
        {
            return Err(bad(
                "point_threshold",
                format!("must be in (0, 1], got {}", self.point_threshold),
            ));
        }
        if !(self.max_lever.is_finite() && self.max_lever > 0.0 && self.max_lever <= 10.0) {
            return Err(bad(
                "max_lever",
                format!("must be in (0, 10] metres, got {}", self.max_lever),
            ));
        }
        if self.max_sets == 0 {
            return Err(bad("max_sets", "must be at least 1".into()));
        }
        if !(self.diversity.is_finite() && self.diversity >= 0.0) {
            return Err(bad(
                "diversity",
                format!("must be a finite number ≥ 0, got {}", self.diversity),
            ));
        }
        if let Some((name, w)) = self
            .joint_weights
            .iter()
            .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(bad(
                "joint_weights",
                format!("{name}: must be a finite number ≥ 0, got {w}"),
            ));
        }
        if self.deadline_ms.is_some_and(|d| d == 0 || d > 600_000) {
            return Err(bad(
                "deadline_ms",
                format!(
                    "must be in 1..=600000, got {}",
                    self.deadline_ms.unwrap_or_default()
                ),
            ));
        }
        if !(self.relaxed_fraction.is_finite()
            && self.relaxed_fraction > 0.0
            && self.relaxed_fraction <= 1.0)
        {
            return Err(bad(
                "relaxed_fraction",
                format!("must be in (0, 1], got {}", self.relaxed_fraction),
            ));
        }
        Ok(())
    }
}

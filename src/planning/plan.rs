//! What a plan gives: its grasps and contacts, the stages' counts and times, and the
//! outputs of each step on its own.

use crate::geometry::Quality;
use crate::hands::Configuration;
use crate::learning::DecisionPath;
use serde::{Deserialize, Serialize};

/// The four stages, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Step 1.
    PointFilter,
    /// Step 2.
    SetEnumeration,
    /// Step 3.
    SetSelection,
    /// Step 4.
    HandConfiguration,
}

/// A contact of a planned grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Index of the point on the resampled surface the planner worked on.
    pub index: usize,
    /// Index of the nearest point of the object as given; for a contact on a mirrored
    /// hidden side (`observed: false`), of the seen point it mirrors, on the other side.
    pub input_index: usize,
    /// Coordinates.
    pub point: Vec<f64>,
    /// Outward unit normal.
    pub normal: Vec<f64>,
    /// False for a contact on a one-sided cloud's mirrored hidden side: a point the sensor
    /// did not see, assumed by symmetry (`mirror_hidden_side`); `input_index` is then the
    /// seen point it mirrors.
    #[serde(default = "yes")]
    pub observed: bool,
}

fn yes() -> bool {
    true
}

/// Why a grasp was chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Explanation {
    /// For each contact, the point-tree rule that classified it (in a relaxed plan the
    /// point may have been kept for its rank despite a "not valid" leaf).
    pub point_rules: Vec<DecisionPath>,
    /// For each contact, the probability of "valid" the point tree gave it (the strict step
    /// 1 keeps points at or above `point_threshold`; the relaxed one its most probable
    /// `relaxed_fraction` of the points, whatever their probability, or as many as the
    /// hand's budget allows, spread over the object).
    pub point_probabilities: Vec<f64>,
    /// The set-tree rule that classified the set (in a relaxed plan the tree is not
    /// consulted, nor when `stages.beyond_tree`, and this path may end in a "bad" leaf).
    pub set_rule: DecisionPath,
    /// Id of the nearest good example.
    pub nearest_example: i64,
    /// Its distance in standardised global-feature units.
    pub distance: f64,
    /// Global features of the set (canonical order).
    pub features: Vec<f64>,
    /// Configurations the hand offered, and which one step 4 took.
    pub configurations_considered: usize,
}

/// One planned grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// The contacts, in the hand's finger order.
    pub contacts: Vec<Contact>,
    /// Pose and joint values.
    pub configuration: Configuration,
    /// Distance to the nearest good example (standardised).
    pub distance: f64,
    /// Force closure and ε at the plan's μ.
    pub quality: Quality,
    /// Why.
    pub explanation: Explanation,
}

/// What each stage counted, as measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageCounts {
    /// z: points on the surface.
    pub points: usize,
    /// z′: points step 1 kept.
    pub valid_points: usize,
    /// Sets step 2 tested with the hand (after the span prune).
    pub candidate_sets: u64,
    /// Sets the hand can reach.
    pub reachable_sets: usize,
    /// Reachable sets the set tree admitted.
    pub admitted_sets: usize,
    /// Of the z points, those mirrored onto a one-sided cloud's hidden side
    /// (`mirror_hidden_side`).
    #[serde(default)]
    pub mirrored_points: usize,
    /// C(z, n).
    pub brute_force_sets: f64,
    /// C(z′, n).
    pub filtered_sets: f64,
    /// r = C(z, n) / C(z′, n); absent when z′ < n.
    pub reduction: Option<f64>,
    /// Whether step 1 admitted more points than leave the hand's candidate budget
    /// (`Hand::candidate_budget`) of sets, so that only that many of them were kept, spread
    /// over the object (the most probable of each cell of a grid; `valid_points` counts
    /// those).
    #[serde(default)]
    pub capped: bool,
    /// Whether step 2 stopped at `max_sets`.
    pub truncated: bool,
    /// Whether step 2 stopped at the request's deadline.
    #[serde(default)]
    pub timed_out: bool,
    /// Whether the grasps come from reachable sets ranked without the set tree's admission:
    /// with `prefer_force_closure`, when none of the admitted sets gave a grasp that is
    /// robust force closure within `max_lever` and some reachable set did, or, for a hand
    /// that holds only in force closure, when the admitted sets' best grasp is not force
    /// closure by the estimated normals and the reachable sets' is (the explanations'
    /// `set_rule` may then end in a "bad" leaf).
    #[serde(default)]
    pub beyond_tree: bool,
    /// Whether the grasps come from the relaxed pass although the strict one found grasps:
    /// with `prefer_force_closure` and `relax`, when the strict pass's best were robust force
    /// closure but none within `max_lever`, and the relaxed pass (step 1's most probable
    /// `relaxed_fraction` of the points, whatever their probability; the set tree skipped)
    /// gave one within it. `strict_stages` then holds the strict pass's counts, these the
    /// relaxed pass's.
    #[serde(default)]
    pub relaxed_for_lever: bool,
    /// Whether the grasps come from the relaxed pass although the strict one found grasps:
    /// with `prefer_force_closure` and `relax`, for a hand that holds only in force closure
    /// (fingertips, not a parallel jaw's flat pads), when none of the strict pass's grasps
    /// was force closure and the relaxed pass gave one that is. `strict_stages` then holds
    /// the strict pass's counts, these the relaxed pass's.
    #[serde(default)]
    pub relaxed_for_closure: bool,
    /// Share of the C(z′, n) sets (in enumeration order, before the span prune) that step 2
    /// went through: 1 unless it was cut short (then a lower bound).
    #[serde(default = "one")]
    pub coverage: f64,
}

impl StageCounts {
    /// The counts of a plan on `points` points (`mirrored` of them mirrored) for an
    /// `n`-finger hand, before step 1.
    pub(super) fn before_step_1(points: usize, n: usize, mirrored: usize) -> Self {
        Self {
            points,
            valid_points: 0,
            candidate_sets: 0,
            reachable_sets: 0,
            admitted_sets: 0,
            mirrored_points: mirrored,
            brute_force_sets: super::binomial(points, n),
            filtered_sets: 0.0,
            reduction: None,
            capped: false,
            truncated: false,
            timed_out: false,
            beyond_tree: false,
            relaxed_for_lever: false,
            relaxed_for_closure: false,
            coverage: 1.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// Microseconds per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    /// Surface building and local features.
    pub surface: u64,
    /// Step 1.
    pub point_filter: u64,
    /// Step 2.
    pub set_enumeration: u64,
    /// Step 3.
    pub set_selection: u64,
    /// Step 4 and quality.
    pub hand_configuration: u64,
    /// All.
    pub total: u64,
}

/// Which stage left nothing, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmptyReason {
    /// The stage.
    pub stage: Stage,
    /// A sentence for people.
    pub reason: String,
}

/// The result of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Best first; empty only with a `reason`.
    pub grasps: Vec<Grasp>,
    /// Counts per stage.
    pub stages: StageCounts,
    /// Time per stage.
    pub timings_us: StageTimings,
    /// Set when `grasps` is empty.
    pub reason: Option<EmptyReason>,
    /// Set when the strict pass found nothing and these grasps come from the relaxed pass
    /// (see `PlannerSettings::relax`): why the strict pass found nothing. The stage counts
    /// are the relaxed pass's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relaxed: Option<EmptyReason>,
    /// With `relaxed`, `stages.relaxed_for_lever` or `stages.relaxed_for_closure`: the strict
    /// pass's stage counts (what the paper's method alone did).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strict_stages: Option<StageCounts>,
}

impl Plan {
    /// Whether the grasps come from a relaxed pass rather than the strict one (the paper's
    /// four steps alone): `relaxed`, `stages.relaxed_for_lever` or
    /// `stages.relaxed_for_closure`.
    pub fn from_relaxed_pass(&self) -> bool {
        self.relaxed.is_some() || self.stages.relaxed_for_lever || self.stages.relaxed_for_closure
    }
}

/// Output of step 1.
#[derive(Debug, Clone)]
pub struct PointFilterOutput {
    /// Local features, row-major.
    pub features: Vec<f64>,
    /// Indices of the valid points, ascending.
    pub valid: Vec<usize>,
}

/// Output of step 2.
#[derive(Debug, Clone)]
pub struct SetEnumerationOutput {
    /// Reachable sets, `n` indices each, flattened.
    pub sets: Vec<usize>,
    /// Sets handed to `reachable`.
    pub candidates: u64,
    /// Whether `max_sets` stopped it.
    pub truncated: bool,
    /// Whether the deadline stopped it.
    pub timed_out: bool,
    /// Share of the C(z′, n) sets it went through (a lower bound when cut short).
    pub coverage: f64,
}

/// A set step 3 ranked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankedSet {
    /// Which reachable set: contacts `sets[set * n .. (set + 1) * n]` of step 2's output.
    pub set: usize,
    /// Nearest good example.
    pub nearest_example: i64,
    /// Its distance.
    pub distance: f64,
}

/// Output of step 3.
#[derive(Debug, Clone, Default)]
pub struct SetSelectionOutput {
    /// How many reachable sets the tree admitted.
    pub admitted: usize,
    /// How many of those passed the force-closure filter (all of them without it).
    pub rankable: usize,
    /// The admitted sets nearest to a good example (all of them when `complete`), nearest
    /// first.
    pub ranked: Vec<RankedSet>,
    /// Whether `ranked` holds every admitted set.
    pub complete: bool,
}

//! The four steps and the [`Planner`] that runs them. Pure and synchronous.
//!
//! 1. [`Planner::point_filter`]: the point tree keeps the z′ valid points of the z;
//! 2. [`Planner::set_enumeration`]: every n-set of valid points the hand can reach;
//! 3. [`Planner::set_selection`]: the set tree admits sets, the nearest good example ranks them;
//! 4. [`Planner::hand_configuration`]: the plugin's IK solutions, chosen by weighted nearest
//!    neighbour to the nearest example's joint values.

use crate::geometry::{FeatureScratch, GeometryError, ObjectRef, Quality, Surface};
use crate::hands::{Configuration, Hand, JointKind};
use crate::learning::DecisionPath;
use crate::learning::c45::Split;
use crate::training::ModelBundle;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BinaryHeap};
use std::time::Instant;

/// The four stages, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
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

/// A contact of a planned grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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

fn one() -> f64 {
    1.0
}

/// Microseconds per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct EmptyReason {
    /// The stage.
    pub stage: Stage,
    /// A sentence for people.
    pub reason: String,
}

/// The result of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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

/// A ranked set ordered by (distance, set index), for the bounded heap of step 3.
#[derive(Debug, Clone, Copy)]
struct Ranked(RankedSet);

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0
            .distance
            .total_cmp(&other.0.distance)
            .then(self.0.set.cmp(&other.0.set))
    }
}

/// Runs the four steps with one model and one hand.
#[derive(Debug, Clone)]
pub struct Planner<'a> {
    model: &'a ModelBundle,
    hand: &'a dyn Hand,
    set_tree: Option<SetTreeKernel>,
}

/// The set tree with the cosine of each angle threshold, so that most of its tests are a dot
/// product instead of an angle: `α ≤ θ` exactly when `cos α ≥ cos θ` (α, θ in [0, π]).
#[derive(Debug, Clone)]
struct SetTreeKernel {
    root: usize,
    nodes: Vec<KernelNode>,
}

#[derive(Debug, Clone)]
enum KernelNode {
    Leaf(usize),
    Test {
        attribute: usize,
        threshold: f64,
        cos_threshold: f64,
        children: [usize; 2],
    },
}

impl SetTreeKernel {
    /// None when the tree has a test this kernel does not handle (a discrete attribute).
    fn new(tree: &crate::learning::DecisionTree) -> Option<Self> {
        let nodes = tree
            .nodes()
            .iter()
            .map(|node| match node.split {
                Split::Leaf => Some(KernelNode::Leaf(node.class)),
                Split::Threshold {
                    attribute,
                    threshold,
                    children,
                } => Some(KernelNode::Test {
                    attribute,
                    threshold,
                    cos_threshold: threshold.cos(),
                    children,
                }),
                Split::Discrete { .. } => None,
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            root: tree.root(),
            nodes,
        })
    }

    /// The class of the set begun in `scratch`. Feature 0 is `d_ref`, every other an angle;
    /// where a cosine is within 1e-9 of the threshold's the angle itself decides, so the
    /// answer is the tree's own on the full feature vector.
    fn classify(&self, surface: &Surface, set: &[usize], scratch: &mut FeatureScratch) -> usize {
        let mut n = self.root;
        loop {
            match &self.nodes[n] {
                KernelNode::Leaf(class) => return *class,
                KernelNode::Test {
                    attribute,
                    threshold,
                    cos_threshold,
                    children,
                } => {
                    let above = if *attribute == 0 {
                        surface.global_value(set, scratch, 0) > *threshold
                    } else {
                        let c = surface.global_cos(set, scratch, *attribute);
                        if (c - cos_threshold).abs() > 1e-9 {
                            c < *cos_threshold
                        } else {
                            surface.global_value(set, scratch, *attribute) > *threshold
                        }
                    };
                    n = children[usize::from(above)];
                }
            }
        }
    }
}

/// Admitted sets ranked per requested grasp before step 4 (the rest are only counted).
const CANDIDATES_PER_GRASP: usize = 16;

/// Sets whose tiers step 4 computes at once, in parallel, past its window: a deadline is
/// checked between chunks.
const TIER_CHUNK: usize = 256;

/// Step 4's tier of each reachable set ([`Planner::tier`]), computed at most once per plan.
#[derive(Debug)]
pub struct Tiers(Vec<std::sync::OnceLock<u8>>);

impl Tiers {
    /// Room for `sets` sets' tiers, none computed.
    pub fn new(sets: usize) -> Self {
        Self((0..sets).map(|_| std::sync::OnceLock::new()).collect())
    }
}

/// Which pass of the planner a run of the four steps is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Step 1 as the point tree says.
    Strict,
    /// The relaxed step 1 ([`Planner::relaxed_point_filter`]), step 3 without the set tree.
    Relaxed,
    /// The relaxed pass's last resort ([`Planner::spread_point_filter`]).
    Spread,
}

/// The largest k ≤ `count` with C(k, n) ≤ `budget` (at least n when count ≥ n).
fn within_budget(count: usize, n: usize, budget: f64) -> usize {
    let mut k = count;
    while k > n && binomial(k, n) > budget {
        k -= 1;
    }
    k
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

/// Most milliseconds the relaxed pass's last resort may take (within the plan's deadline).
pub const LAST_RESORT_MS: u64 = 1000;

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
        if model.format != crate::training::BUNDLE_FORMAT {
            return invalid(format!(
                "bundle format {} (this server reads {})",
                model.format,
                crate::training::BUNDLE_FORMAT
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
            set_tree: SetTreeKernel::new(&model.set_tree),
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

    /// Plans grasps on a surface already built with [`Planner::surface`].
    ///
    /// # Errors
    /// [`PlanError::Settings`] for settings out of range.
    pub fn plan_surface(
        &self,
        surface: &Surface,
        settings: &PlannerSettings,
    ) -> Result<Plan, PlanError> {
        self.plan_surface_from(surface, settings, Instant::now())
    }

    /// [`Planner::plan_surface`] with the deadline counted from `start`.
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

    /// The best tier ([`Planner::tier`]) among a plan's grasps (`u8::MAX` for none).
    fn best_tier(&self, surface: &Surface, plan: &Plan, settings: &PlannerSettings) -> u8 {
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
    fn relaxed_for_tier(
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
        let mut stages = StageCounts {
            points: z,
            valid_points: 0,
            candidate_sets: 0,
            reachable_sets: 0,
            admitted_sets: 0,
            mirrored_points: surface.mirrored_len(),
            brute_force_sets: binomial(z, n),
            filtered_sets: 0.0,
            reduction: None,
            capped: false,
            truncated: false,
            timed_out: false,
            beyond_tree: false,
            relaxed_for_lever: false,
            relaxed_for_closure: false,
            coverage: 1.0,
        };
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
            let reason = EmptyReason {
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
            };
            return finish(stages, timings, Vec::new(), Some(reason));
        }

        let t = Instant::now();
        // Rank only the sets that can be among the top k (with room for the diversity rule to
        // skip near-duplicates); rank them all if that room runs out.
        let keep = CANDIDATES_PER_GRASP * settings.top_k;
        let use_tree = !relaxed;
        let mut selection = self.select(surface, &sets.sets, settings, Some(keep), use_tree);
        timings.set_selection = micros(t);
        stages.admitted_sets = selection.admitted;
        if selection.ranked.is_empty() {
            let why = if selection.admitted == 0 {
                "the set tree admitted none of them".to_string()
            } else if selection.rankable == 0 {
                format!(
                    "none of the {} the set tree admitted is force closure at μ = {}",
                    selection.admitted, settings.mu
                )
            } else {
                format!(
                    "no nearest good example could be found for the {} sets the tree admitted",
                    selection.rankable
                )
            };
            let reason = EmptyReason {
                stage: Stage::SetSelection,
                reason: format!("{} sets are reachable but {why}", stages.reachable_sets),
            };
            return finish(stages, timings, Vec::new(), Some(reason));
        }

        let t = Instant::now();
        // Each set's tier, computed once for the passes below.
        let tiers = Tiers::new(sets.sets.len() / n.max(1));
        let (mut grasps, mut first_tier) = self.hand_configuration(
            surface, &filtered, &sets.sets, &selection, settings, deadline, &tiers,
        );
        // Fewer grasps than asked, or (with `prefer_force_closure`, before the deadline) none
        // of the best tier among those ranked: rank every admitted set and look again, then
        // every reachable one.
        let searching = settings.prefer_force_closure && !settings.require_force_closure;
        let in_time = || deadline.is_none_or(|d| Instant::now() < d);
        if !selection.complete
            && (grasps.len() < settings.top_k || (searching && in_time() && first_tier == 0))
        {
            selection = self.select(surface, &sets.sets, settings, None, use_tree);
            (grasps, first_tier) = self.hand_configuration(
                surface, &filtered, &sets.sets, &selection, settings, deadline, &tiers,
            );
        }
        if use_tree
            && searching
            && selection.admitted < stages.reachable_sets
            && in_time()
            && first_tier == 0
        {
            let all = self.select(surface, &sets.sets, settings, None, false);
            let (wider, wider_first) = self.hand_configuration(
                surface, &filtered, &sets.sets, &all, settings, deadline, &tiers,
            );
            // Kept with grasps of the first tier, or (a hand that holds only in force
            // closure) when its best is force closure by the estimated normals and the
            // admitted sets' best is not.
            let closes = |g: &[Grasp]| {
                g.first().is_some_and(|g| {
                    let set: Vec<usize> = g.contacts.iter().map(|c| c.index).collect();
                    surface.force_closure(&set, settings.mu)
                })
            };
            if wider_first > 0
                || (self.hand.needs_force_closure() && closes(&wider) && !closes(&grasps))
            {
                grasps = wider;
                stages.beyond_tree = true;
            }
        }
        timings.hand_configuration = micros(t);
        let reason = grasps.is_empty().then(|| EmptyReason {
            stage: Stage::HandConfiguration,
            reason: "the hand found no configuration for any admitted set".into(),
        });
        finish(stages, timings, grasps, reason)
    }

    /// Step 1: local features of every point, and the points the tree calls valid with at
    /// least `threshold` probability (all of them when `enabled` is false).
    pub fn point_filter(
        &self,
        surface: &Surface,
        enabled: bool,
        threshold: f64,
    ) -> PointFilterOutput {
        let features = surface.local_features();
        let width = self.model.features.local_names().len();
        let tree = &self.model.point_tree;
        let valid = if enabled {
            features
                .chunks_exact(width)
                .enumerate()
                .filter(|(_, row)| tree.class_probability(row, 1) >= threshold)
                .map(|(i, _)| i)
                .collect()
        } else {
            (0..surface.len()).collect()
        };
        PointFilterOutput { features, valid }
    }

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

    /// Step 3: the set tree admits sets; admitted sets are ranked by the distance of their
    /// global features to the nearest good example. With `keep`, only the `keep` nearest are
    /// ranked, and a set that cannot be among them stops computing features early.
    pub fn set_selection(
        &self,
        surface: &Surface,
        sets: &[usize],
        settings: &PlannerSettings,
        keep: Option<usize>,
    ) -> SetSelectionOutput {
        self.select(surface, sets, settings, keep, true)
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
    fn within_relaxed_budget(&self, wanted: usize, z: usize) -> usize {
        self.within_sets(wanted, z, self.hand.candidate_budget() / 4.0)
    }

    /// As many of `wanted` points as leave at most `budget` candidate sets, at least n and
    /// at most `z`.
    fn within_sets(&self, wanted: usize, z: usize, budget: f64) -> usize {
        let n = self.hand.fingers();
        within_budget(wanted, n, budget).max(n).min(z)
    }

    /// `count` points spread over the whole object (the most probable of each cell of a
    /// grid), whatever the point tree says of them.
    fn spread_over_all(&self, surface: &Surface, count: usize) -> PointFilterOutput {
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
    fn spread_count(&self, z: usize) -> usize {
        self.within_sets(z, z, self.hand.last_resort_budget())
    }

    /// The relaxed pass's last resort when its most probable points reach nothing:
    /// [`Planner::spread_count`] points spread over the whole object (the most probable of
    /// each cell of a grid), whatever the point tree says of them.
    fn spread_point_filter(&self, surface: &Surface) -> PointFilterOutput {
        self.spread_over_all(surface, self.spread_count(surface.len()))
    }

    /// `relaxed_fraction` of `z` points, before the hand's budget.
    fn relaxed_wanted(&self, z: usize, settings: &PlannerSettings) -> usize {
        ((settings.relaxed_fraction * z as f64).ceil() as usize).min(z)
    }

    /// Step 1 of the relaxed pass: the `count` points of highest "valid" probability,
    /// ascending. Points tied at the cut-off probability (a tree has few leaves, so ties are
    /// common) are thinned evenly along the surface rather than taken from its start.
    pub fn most_probable_points(&self, surface: &Surface, count: usize) -> PointFilterOutput {
        self.most_probable(surface.local_features(), count)
    }

    /// [`Planner::most_probable_points`] from local features already computed.
    fn most_probable(&self, features: Vec<f64>, count: usize) -> PointFilterOutput {
        let width = self.model.features.local_names().len();
        let tree = &self.model.point_tree;
        let probability: Vec<f64> = features
            .chunks_exact(width)
            .map(|row| tree.class_probability(row, 1))
            .collect();
        let count = count.min(probability.len());
        let mut sorted = probability.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let valid = match count.checked_sub(1).map(|k| sorted[k]) {
            None => Vec::new(),
            Some(cutoff) => {
                let mut valid: Vec<usize> = (0..probability.len())
                    .filter(|&i| probability[i] > cutoff)
                    .collect();
                let tied: Vec<usize> = (0..probability.len())
                    .filter(|&i| probability[i] == cutoff)
                    .collect();
                let wanted = count - valid.len();
                // Every (tied / wanted)-th of the tied points, `wanted` of them in all.
                valid.extend((0..wanted).map(|k| tied[k * tied.len() / wanted]));
                valid.sort_unstable();
                valid
            }
        };
        PointFilterOutput { features, valid }
    }

    /// `count` of step 1's admitted points, spread over the object, for when all of them
    /// would make more sets than the hand's budget: the admitted points are binned in cubic
    /// cells (squares in 2D), the largest cells that still leave `count` occupied, each
    /// cell keeps its most probable point, and the `count` most probable of those are kept,
    /// ascending. Keeping the most probable points regardless of place can leave them all in
    /// one patch of the object (one leaf of the point tree), where no set is reachable.
    fn spread(&self, surface: &Surface, filtered: &PointFilterOutput, count: usize) -> Vec<usize> {
        let width = self.model.features.local_names().len();
        let tree = &self.model.point_tree;
        let mut order: Vec<(f64, usize, [f64; 3])> = filtered
            .valid
            .iter()
            .map(|&i| {
                let row = &filtered.features[i * width..(i + 1) * width];
                let p = surface.point(i);
                (
                    tree.class_probability(row, 1),
                    i,
                    [p[0], p[1], p.get(2).copied().unwrap_or(0.0)],
                )
            })
            .collect();
        if count >= order.len() {
            return filtered.valid.clone();
        }
        // Most probable first; ties by index, so the choice is deterministic.
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (_, _, p) in &order {
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let diagonal = (0..3).map(|d| (hi[d] - lo[d]).powi(2)).sum::<f64>().sqrt();
        // The representatives (most probable point per cell) at cell size h, in `order`'s order.
        let representatives = |h: f64| -> Vec<usize> {
            let mut seen = std::collections::HashSet::new();
            order
                .iter()
                .filter(|(_, _, p)| {
                    let cell = [0, 1, 2].map(|d| ((p[d] - lo[d]) / h).floor() as i64);
                    seen.insert(cell)
                })
                .map(|&(_, i, _)| i)
                .collect()
        };
        // Bisect for the largest cells that leave at least `count` occupied; at size 0 every
        // point is its own cell.
        let (mut small, mut large) = (0.0, diagonal.max(f64::MIN_POSITIVE));
        let mut best: Option<Vec<usize>> = None;
        for _ in 0..24 {
            let h = 0.5 * (small + large);
            let reps = representatives(h);
            if reps.len() >= count {
                small = h;
                best = Some(reps);
            } else {
                large = h;
            }
        }
        let mut kept = best.unwrap_or_else(|| order.iter().map(|&(_, i, _)| i).collect());
        kept.truncate(count);
        kept.sort_unstable();
        kept
    }

    /// Step 3 with or without the set tree's admission (without: every set is admitted).
    fn select(
        &self,
        surface: &Surface,
        sets: &[usize],
        settings: &PlannerSettings,
        keep: Option<usize>,
        use_tree: bool,
    ) -> SetSelectionOutput {
        let n = self.hand.fingers();
        let tree = &self.model.set_tree;
        let mut scratch = FeatureScratch::default();
        let mut values = Vec::new();
        let mut partial = Vec::new();
        // Max-heap of the best `keep` by (distance, set): its top is the bound to beat.
        let mut best: BinaryHeap<Ranked> = BinaryHeap::new();
        // The nearest-example distance reads d_ref, then the middle-scale α (the scale that
        // orders the contacts), then the rest: a far set usually stops after the first few.
        let scales = self.model.features.scales.len();
        let mid = self.model.features.middle_scale();
        let width = 1 + n * scales;
        let first: Vec<usize> = std::iter::once(0)
            .chain((0..n).map(|k| 1 + k * scales + mid))
            .collect();
        let dims: Vec<usize> = first
            .iter()
            .copied()
            .chain((0..width).filter(|f| !first.contains(f)))
            .collect();
        let (mut admitted, mut rankable) = (0, 0);
        let mut dropped = false;
        for (k, set) in sets.chunks_exact(n).enumerate() {
            // Only the features the tree's path tests are computed for a rejected set.
            surface.global_begin(set, &mut scratch);
            let class = match &self.set_tree {
                _ if !use_tree => 1,
                Some(kernel) => kernel.classify(surface, set, &mut scratch),
                None => {
                    surface.global_finish(set, &mut scratch, &mut values);
                    tree.predict_class(&values)
                }
            };
            if class != 1 {
                continue;
            }
            admitted += 1;
            if settings.require_force_closure && !surface.force_closure(set, settings.mu) {
                continue;
            }
            let bound = match keep {
                Some(m) if best.len() >= m => best.peek().map_or(f64::INFINITY, |r| r.0.distance),
                _ => f64::INFINITY,
            };
            // A later set at the bound's distance ranks after it (ties go by set index), so
            // "strictly nearer than the bound" is exactly "belongs in the heap".
            rankable += 1;
            let Some(nb) = self.model.good_sets.nearest_within_ordered(
                |f| surface.global_value(set, &mut scratch, f),
                bound,
                &mut partial,
                &dims,
            ) else {
                // Beyond the bound: not among the best `keep`.
                dropped = true;
                continue;
            };
            best.push(Ranked(RankedSet {
                set: k,
                nearest_example: nb.id,
                distance: nb.distance,
            }));
            if keep.is_some_and(|m| best.len() > m) {
                best.pop();
                dropped = true;
            }
        }
        let mut ranked: Vec<RankedSet> = best.into_iter().map(|r| r.0).collect();
        ranked.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.set.cmp(&b.set)));
        let complete = !dropped;
        SetSelectionOutput {
            admitted,
            rankable,
            ranked,
            complete,
        }
    }

    /// Step 4: for the best distinct sets, the hand's configurations, the one nearest (joint
    /// weighted) to the nearest example's joint values, its quality and explanation; and,
    /// with `prefer_force_closure`, how many of the grasps are of the first tier
    /// ([`Planner::tier`] 0). `tiers` keeps each set's tier across passes over the same
    /// sets (one [`Tiers`] per plan). Past the window, tiers are computed in parallel chunks
    /// of [`TIER_CHUNK`] sets, then read in rank order, so the grasps are those of a
    /// sequential search (before the deadline); there the first tier is looked for, and a
    /// set whose robust force closure cannot hold ([`Surface::robust_possible`]) is not
    /// tiered — but for a hand that holds only in force closure
    /// ([`Hand::needs_force_closure`]) every set is until `top_k` sets force closure by the
    /// estimated normals are known, and those go before the window's open ones.
    #[allow(clippy::too_many_arguments)]
    pub fn hand_configuration(
        &self,
        surface: &Surface,
        filtered: &PointFilterOutput,
        sets: &[usize],
        selection: &SetSelectionOutput,
        settings: &PlannerSettings,
        deadline: Option<Instant>,
        tiers: &Tiers,
    ) -> (Vec<Grasp>, usize) {
        use rayon::prelude::*;
        let n = self.hand.fingers();
        let width = self.model.features.local_names().len();
        let min_separation = settings.diversity * self.hand.contact_patch_radius();
        let mut grasps: Vec<Grasp> = Vec::new();
        let mut taken: Vec<&[usize]> = Vec::new();
        // With `prefer_force_closure`, the force-closure sets among the first ones ranked go
        // first, each part in rank order (`require_force_closure` kept only those already);
        // past that window the search goes on, in rank order, for sets of the best tier
        // until `top_k` of them are found or the deadline passes. Each set goes with its tier
        // where it was computed (`None` where the search did not look).
        let searching = settings.prefer_force_closure && !settings.require_force_closure;
        let tier = |c: &RankedSet| {
            *tiers.0[c.set]
                .get_or_init(|| self.tier(surface, &sets[c.set * n..(c.set + 1) * n], settings))
        };
        let mut order: Vec<(Option<u8>, &RankedSet)> =
            selection.ranked.iter().map(|c| (None, c)).collect();
        if searching {
            let window = (CANDIDATES_PER_GRASP * settings.top_k).min(order.len());
            let (head, tail) = order.split_at_mut(window);
            head.par_iter_mut()
                .with_min_len(TIER_CHUNK / 8)
                .for_each(|slot| slot.0 = Some(tier(slot.1)));
            let mut found = head.iter().filter(|h| h.0 == Some(0)).count();
            // Past the window the first tier is looked for: a set whose robust force closure
            // cannot hold (a contact's cone narrowed to nothing) is not tiered. For a hand
            // that holds only in force closure, until `top_k` sets force closure by the
            // estimated normals (tiers 1–3) are known, window and past it, every set is, and
            // those keep their tier, so that they go before the window's open ones (the
            // three-finger hand on a noisy can found none robust, and answered with one the
            // planner itself judged open).
            let closure_hand = self.hand.needs_force_closure();
            let closes = |t: u8| t < 4;
            let mut closed = head.iter().filter(|h| h.0.is_some_and(closes)).count();
            let robust = |c: &RankedSet| {
                surface.robust_possible(&sets[c.set * n..(c.set + 1) * n], settings.mu)
            };
            'search: for chunk in tail.chunks_mut(TIER_CHUNK) {
                if found >= settings.top_k || deadline.is_some_and(|d| Instant::now() >= d) {
                    break;
                }
                let wide = closure_hand && closed < settings.top_k;
                chunk
                    .par_iter()
                    .with_min_len(TIER_CHUNK / 8)
                    .filter(|slot| wide || robust(slot.1))
                    .for_each(|slot| {
                        tier(slot.1);
                    });
                for slot in chunk {
                    if found >= settings.top_k {
                        break 'search;
                    }
                    let wide = closure_hand && closed < settings.top_k;
                    if wide || robust(slot.1) {
                        let t = tier(slot.1);
                        found += usize::from(t == 0);
                        if t == 0 || (wide && closes(t)) {
                            slot.0 = Some(t);
                            closed += usize::from(closes(t));
                        }
                    }
                }
            }
            // By tier in rank order: the first tier (window and past it), then the others
            // (the window's, and past it a closure hand's force-closure ones), then the
            // rest in rank order (stable).
            order.sort_by_key(|slot| slot.0.unwrap_or(u8::MAX));
        }
        let mut first_tier = 0;
        for (tried, (known, cand)) in order.into_iter().enumerate() {
            let contacts = &sets[cand.set * n..(cand.set + 1) * n];
            if grasps.len() >= settings.top_k {
                break;
            }
            // A hand may reject many ranked sets here (the 3D jaw tests its body against the
            // caller's points, step 2 against the thinned ones): past the deadline, answer with
            // what was found.
            if tried % 16 == 15 && deadline.is_some_and(|d| Instant::now() >= d) {
                break;
            }
            if taken
                .iter()
                .any(|t| crate::training::near_set(surface, contacts, t, min_separation))
            {
                continue;
            }
            let configurations = self.hand.configurations(surface, contacts);
            let Some(configuration) = self.choose_configuration(
                &configurations,
                cand.nearest_example,
                &settings.joint_weights,
            ) else {
                continue;
            };
            let features = surface.global_features(contacts).values;
            let row = |i: usize| &filtered.features[i * width..(i + 1) * width];
            let point_rules = contacts
                .iter()
                .map(|&i| self.model.point_tree.decision_path(row(i)))
                .collect();
            let point_probabilities = contacts
                .iter()
                .map(|&i| self.model.point_tree.class_probability(row(i), 1))
                .collect();
            let grasp_contacts = contacts
                .iter()
                .map(|&i| Contact {
                    index: i,
                    input_index: surface.source_index(i),
                    point: surface.point(i),
                    normal: surface.normal(i),
                    observed: surface.is_observed(i),
                })
                .collect();
            grasps.push(Grasp {
                contacts: grasp_contacts,
                configuration,
                distance: cand.distance,
                quality: surface.vouched_quality(contacts, settings.mu),
                explanation: Explanation {
                    point_rules,
                    point_probabilities,
                    set_rule: self.model.set_tree.decision_path(&features),
                    nearest_example: cand.nearest_example,
                    distance: cand.distance,
                    features,
                    configurations_considered: configurations.len(),
                },
            });
            taken.push(contacts);
            if searching && known.unwrap_or_else(|| tier(cand)) == 0 {
                first_tier += 1;
            }
        }
        // A grasp the planner vouches for as force closure never ranks below one it does
        // not (stable: each part keeps the rank order).
        grasps.sort_by_key(|g| !g.quality.force_closure);
        (grasps, first_tier)
    }

    /// Where step 4 ranks a set with `prefer_force_closure`, best first: 0 force closure
    /// even with each cone narrowed by the normals' spread around its contact
    /// ([`Surface::robust_force_closure`]), 2 force closure, 4 neither; one more when a
    /// two-contact set's gravity lever exceeds `max_lever`.
    fn tier(&self, surface: &Surface, set: &[usize], settings: &PlannerSettings) -> u8 {
        let base = if !surface.force_closure(set, settings.mu) {
            4
        } else if matches!(surface, Surface::Contour(_))
            || surface.robust_force_closure(set, settings.mu)
        {
            // A contour's normals are its own: force closure is robust there.
            0
        } else {
            2
        };
        let far = surface
            .gravity_lever(set)
            .is_some_and(|l| l > settings.max_lever);
        base + u8::from(far)
    }

    /// Weighted nearest neighbour over joint values: weight `1 / (1 + d / span)` for a joint at
    /// distance d from the fingertip, revolute joints compared modulo 2π. Without joint values
    /// for the example, the plugin's first solution.
    fn choose_configuration(
        &self,
        configurations: &[Configuration],
        example: i64,
        factors: &BTreeMap<String, f64>,
    ) -> Option<Configuration> {
        if self.model.example_joints.is_empty() {
            return configurations.first().cloned();
        }
        let joints = self.hand.joints();
        let span = self.hand.span().max(1e-9);
        let distance = |c: &Configuration, reference: &BTreeMap<String, f64>| -> f64 {
            joints
                .iter()
                .filter_map(|j| {
                    let (a, b) = (c.joints.get(&j.name)?, reference.get(&j.name)?);
                    let mut d = (a - b).abs();
                    if j.kind == JointKind::Revolute {
                        d = d.rem_euclid(std::f64::consts::TAU);
                        d = d.min(std::f64::consts::TAU - d);
                    }
                    let factor = factors.get(&j.name).copied().unwrap_or(1.0)
                        * self.hand.joint_weight(&j.name);
                    Some(factor * d * d / (1.0 + j.distance_to_fingertip / span))
                })
                .sum()
        };
        // Nearest neighbour over every example configuration; the set's own nearest example
        // breaks ties.
        let own = self.model.example_joints.get(&example);
        let cost = |c: &Configuration| -> (f64, f64) {
            let nearest = self
                .model
                .example_joints
                .values()
                .map(|r| distance(c, r))
                .fold(f64::INFINITY, f64::min);
            (nearest, own.map_or(0.0, |r| distance(c, r)))
        };
        configurations
            .iter()
            .map(|c| (cost(c), c))
            .min_by(|a, b| a.0.0.total_cmp(&b.0.0).then(a.0.1.total_cmp(&b.0.1)))
            .map(|(_, c)| c.clone())
    }
}

/// Above this many sets C(z′, n), step 2 runs in parallel.
const PARALLEL_SETS: f64 = 20_000.0;

/// Depth-first n-subsets of `valid` in ascending order whose points are pairwise within `span`;
/// `visit` returns false to stop.
fn enumerate(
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

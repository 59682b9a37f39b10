//! The public JSON of plans, models and examples, defined here and converted from the domain
//! types: renaming a field inside the planner does not change the contract (the OpenAPI
//! drift test and the API tests would say so). Each DTO keeps its domain type's schema name
//! (`#[schema(as = …)]`), its fields and their serde attributes; each conversion takes the
//! domain value apart without `..`, so that a field added to a domain type does not compile
//! until it is added here (or left out on purpose). Plugin parameters (`HandDto.params`) are
//! the plugins' own JSON, not defined here.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

fn yes() -> bool {
    true
}

fn one() -> f64 {
    1.0
}

/// The four stages, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Stage)]
#[serde(rename_all = "snake_case")]
pub enum StageDto {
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Contact)]
pub struct ContactDto {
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

/// Why a grasp was chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Explanation)]
pub struct ExplanationDto {
    /// For each contact, the point-tree rule that classified it (in a relaxed plan the
    /// point may have been kept for its rank despite a "not valid" leaf).
    pub point_rules: Vec<DecisionPathDto>,
    /// For each contact, the probability of "valid" the point tree gave it (the strict step
    /// 1 keeps points at or above `point_threshold`; the relaxed one its most probable
    /// `relaxed_fraction` of the points, whatever their probability, or as many as the
    /// hand's budget allows, spread over the object).
    pub point_probabilities: Vec<f64>,
    /// The set-tree rule that classified the set (in a relaxed plan the tree is not
    /// consulted, nor when `stages.beyond_tree`, and this path may end in a "bad" leaf).
    pub set_rule: DecisionPathDto,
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
#[schema(as = Grasp)]
pub struct GraspDto {
    /// The contacts, in the hand's finger order.
    pub contacts: Vec<ContactDto>,
    /// Pose and joint values.
    pub configuration: ConfigurationDto,
    /// Distance to the nearest good example (standardised).
    pub distance: f64,
    /// Force closure and ε at the plan's μ.
    pub quality: QualityDto,
    /// Why.
    pub explanation: ExplanationDto,
}

/// What each stage counted, as measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = StageCounts)]
pub struct StageCountsDto {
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

/// Microseconds per stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = StageTimings)]
pub struct StageTimingsDto {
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
#[schema(as = EmptyReason)]
pub struct EmptyReasonDto {
    /// The stage.
    pub stage: StageDto,
    /// A sentence for people.
    pub reason: String,
}

/// The result of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Plan)]
pub struct PlanDto {
    /// Best first; empty only with a `reason`.
    pub grasps: Vec<GraspDto>,
    /// Counts per stage.
    pub stages: StageCountsDto,
    /// Time per stage.
    pub timings_us: StageTimingsDto,
    /// Set when `grasps` is empty.
    pub reason: Option<EmptyReasonDto>,
    /// Set when the strict pass found nothing and these grasps come from the relaxed pass
    /// (see `PlannerSettings::relax`): why the strict pass found nothing. The stage counts
    /// are the relaxed pass's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relaxed: Option<EmptyReasonDto>,
    /// With `relaxed`, `stages.relaxed_for_lever` or `stages.relaxed_for_closure`: the strict
    /// pass's stage counts (what the paper's method alone did).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strict_stages: Option<StageCountsDto>,
}

/// Quality of a contact set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Quality)]
pub struct QualityDto {
    /// Whether the contacts can resist any external wrench. In a plan, only when the planner
    /// can vouch for it: in 3D every contact on a seen point (not a mirrored hidden side)
    /// and force closure still with each friction cone narrowed by the spread of the normals
    /// around its contact.
    pub force_closure: bool,
    /// Ferrari–Canny ε (L1): radius of the largest wrench-space ball around the origin inside
    /// the hull of the primitive wrenches; 0 when the origin is not strictly inside.
    pub epsilon: f64,
    /// How far the force closure is to be trusted, 0 to 1 (0 when the set is not force
    /// closure on the estimated normals): the friction margin (1 − the least share of μ that
    /// still closes) times the geometric mean, over the contacts, of how well each normal is
    /// known (1 − its neighbourhood's normal spread over the cone's half-angle; halved on a
    /// mirrored, unseen point). A contour's normals are its own: only the margin counts.
    #[serde(default)]
    pub confidence: f64,
    /// A two-contact grasp on a cloud: gravity's lever about the line through its contacts,
    /// metres — how far the center of mass lies from that line across the direction of
    /// gravity (against the `support` plane's normal; without a support, any direction may
    /// be gravity's and this is the center's distance from the line, the most it can be).
    /// The pads' torsional friction must hold the object's weight times it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lever: Option<f64>,
}

/// Dimensions a plugin works in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Dims)]
pub enum DimsDto {
    /// 2D contours.
    #[serde(rename = "2d")]
    Two,
    /// 3D point clouds.
    #[serde(rename = "3d")]
    Three,
}

/// Where the hand (palm / grasp frame) is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Pose)]
pub struct PoseDto {
    /// 2D: `[x, y]`; 3D (and a 2D `urdf` hand, whose palm is above the plane): `[x, y, z]`,
    /// metres.
    pub position: Vec<f64>,
    /// 2D: `[θ]`, the closing direction in radians; 3D (and a 2D `urdf` hand): a unit
    /// quaternion `[w, x, y, z]`.
    pub rotation: Vec<f64>,
}

/// One way the hand can reach a contact set: a pose and joint values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Configuration)]
pub struct ConfigurationDto {
    /// Pose of the grasp frame.
    pub pose: PoseDto,
    /// Joint values by name.
    pub joints: BTreeMap<String, f64>,
}

/// The surface a 3D object stands on: `{"plane": [nx, ny, nz, d]}` or `"detect"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Support)]
#[serde(rename_all = "snake_case")]
pub enum SupportDto {
    /// The plane `n · p + d = 0`, `[nx, ny, nz, d]`; its normal points to the free side,
    /// where the object is.
    Plane([f64; 4]),
    /// The dominant plane under the object in the cloud, found by RANSAC; its points are
    /// removed before planning.
    Detect,
}

/// Whether an example shows a grasp to imitate or one to avoid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Label)]
#[serde(rename_all = "snake_case")]
pub enum LabelDto {
    /// A grasp to imitate.
    #[default]
    Good,
    /// A grasp to avoid.
    Bad,
}

/// One condition met on the way from the root to a leaf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = PathStep)]
pub struct PathStepDto {
    /// Name of the attribute tested.
    pub attribute: String,
    /// The branch taken, e.g. `"<= 0.42"`, `"> 0.42"`, `"= sunny"`.
    pub condition: String,
    /// The case's value, `None` if it was unknown (the heaviest branch was followed).
    pub value: Option<f64>,
}

/// The root-to-leaf path a case follows, with the leaf that decides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = DecisionPath)]
pub struct DecisionPathDto {
    /// Conditions from the root down.
    pub steps: Vec<PathStepDto>,
    /// Class name of the leaf reached.
    pub class: String,
    /// Training weight at that leaf.
    pub cases: f64,
    /// Training errors at that leaf.
    pub errors: f64,
}

/// Size and training accuracy of one tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = TreeStats)]
pub struct TreeStatsDto {
    /// Rows it was grown on (positive, negative).
    pub rows_positive: usize,
    /// Negative rows.
    pub rows_negative: usize,
    /// Nodes.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Depth.
    pub depth: usize,
    /// Weighted accuracy on its own training rows.
    pub training_accuracy: f64,
}

impl From<crate::planning::Stage> for StageDto {
    fn from(v: crate::planning::Stage) -> Self {
        match v {
            crate::planning::Stage::PointFilter => Self::PointFilter,
            crate::planning::Stage::SetEnumeration => Self::SetEnumeration,
            crate::planning::Stage::SetSelection => Self::SetSelection,
            crate::planning::Stage::HandConfiguration => Self::HandConfiguration,
        }
    }
}

impl From<crate::planning::Contact> for ContactDto {
    fn from(v: crate::planning::Contact) -> Self {
        let crate::planning::Contact {
            index,
            input_index,
            point,
            normal,
            observed,
        } = v;
        Self {
            index,
            input_index,
            point,
            normal,
            observed,
        }
    }
}

impl From<crate::planning::Explanation> for ExplanationDto {
    fn from(v: crate::planning::Explanation) -> Self {
        let crate::planning::Explanation {
            point_rules,
            point_probabilities,
            set_rule,
            nearest_example,
            distance,
            features,
            configurations_considered,
        } = v;
        Self {
            point_rules: point_rules.into_iter().map(Into::into).collect(),
            point_probabilities,
            set_rule: set_rule.into(),
            nearest_example,
            distance,
            features,
            configurations_considered,
        }
    }
}

impl From<crate::planning::Grasp> for GraspDto {
    fn from(v: crate::planning::Grasp) -> Self {
        let crate::planning::Grasp {
            contacts,
            configuration,
            distance,
            quality,
            explanation,
        } = v;
        Self {
            contacts: contacts.into_iter().map(Into::into).collect(),
            configuration: configuration.into(),
            distance,
            quality: quality.into(),
            explanation: explanation.into(),
        }
    }
}

impl From<crate::planning::StageCounts> for StageCountsDto {
    fn from(v: crate::planning::StageCounts) -> Self {
        let crate::planning::StageCounts {
            points,
            valid_points,
            candidate_sets,
            reachable_sets,
            admitted_sets,
            mirrored_points,
            brute_force_sets,
            filtered_sets,
            reduction,
            capped,
            truncated,
            timed_out,
            beyond_tree,
            relaxed_for_lever,
            relaxed_for_closure,
            coverage,
        } = v;
        Self {
            points,
            valid_points,
            candidate_sets,
            reachable_sets,
            admitted_sets,
            mirrored_points,
            brute_force_sets,
            filtered_sets,
            reduction,
            capped,
            truncated,
            timed_out,
            beyond_tree,
            relaxed_for_lever,
            relaxed_for_closure,
            coverage,
        }
    }
}

impl From<crate::planning::StageTimings> for StageTimingsDto {
    fn from(v: crate::planning::StageTimings) -> Self {
        let crate::planning::StageTimings {
            surface,
            point_filter,
            set_enumeration,
            set_selection,
            hand_configuration,
            total,
        } = v;
        Self {
            surface,
            point_filter,
            set_enumeration,
            set_selection,
            hand_configuration,
            total,
        }
    }
}

impl From<crate::planning::EmptyReason> for EmptyReasonDto {
    fn from(v: crate::planning::EmptyReason) -> Self {
        let crate::planning::EmptyReason { stage, reason } = v;
        Self {
            stage: stage.into(),
            reason,
        }
    }
}

impl From<crate::planning::Plan> for PlanDto {
    fn from(v: crate::planning::Plan) -> Self {
        let crate::planning::Plan {
            grasps,
            stages,
            timings_us,
            reason,
            relaxed,
            strict_stages,
        } = v;
        Self {
            grasps: grasps.into_iter().map(Into::into).collect(),
            stages: stages.into(),
            timings_us: timings_us.into(),
            reason: reason.map(Into::into),
            relaxed: relaxed.map(Into::into),
            strict_stages: strict_stages.map(Into::into),
        }
    }
}

impl From<crate::geometry::Quality> for QualityDto {
    fn from(v: crate::geometry::Quality) -> Self {
        let crate::geometry::Quality {
            force_closure,
            epsilon,
            confidence,
            lever,
        } = v;
        Self {
            force_closure,
            epsilon,
            confidence,
            lever,
        }
    }
}

impl From<crate::hands::Dims> for DimsDto {
    fn from(v: crate::hands::Dims) -> Self {
        match v {
            crate::hands::Dims::Two => Self::Two,
            crate::hands::Dims::Three => Self::Three,
        }
    }
}

impl From<crate::hands::Pose> for PoseDto {
    fn from(v: crate::hands::Pose) -> Self {
        let crate::hands::Pose { position, rotation } = v;
        Self { position, rotation }
    }
}

impl From<crate::hands::Configuration> for ConfigurationDto {
    fn from(v: crate::hands::Configuration) -> Self {
        let crate::hands::Configuration { pose, joints } = v;
        Self {
            pose: pose.into(),
            joints,
        }
    }
}

impl From<crate::geometry::Support> for SupportDto {
    fn from(v: crate::geometry::Support) -> Self {
        match v {
            crate::geometry::Support::Plane(x) => Self::Plane(x),
            crate::geometry::Support::Detect => Self::Detect,
        }
    }
}

impl From<SupportDto> for crate::geometry::Support {
    fn from(v: SupportDto) -> Self {
        match v {
            SupportDto::Plane(x) => Self::Plane(x),
            SupportDto::Detect => Self::Detect,
        }
    }
}

impl From<crate::training::Label> for LabelDto {
    fn from(v: crate::training::Label) -> Self {
        match v {
            crate::training::Label::Good => Self::Good,
            crate::training::Label::Bad => Self::Bad,
        }
    }
}

impl From<LabelDto> for crate::training::Label {
    fn from(v: LabelDto) -> Self {
        match v {
            LabelDto::Good => Self::Good,
            LabelDto::Bad => Self::Bad,
        }
    }
}

impl From<crate::learning::PathStep> for PathStepDto {
    fn from(v: crate::learning::PathStep) -> Self {
        let crate::learning::PathStep {
            attribute,
            condition,
            value,
        } = v;
        Self {
            attribute,
            condition,
            value,
        }
    }
}

impl From<crate::learning::DecisionPath> for DecisionPathDto {
    fn from(v: crate::learning::DecisionPath) -> Self {
        let crate::learning::DecisionPath {
            steps,
            class,
            cases,
            errors,
        } = v;
        Self {
            steps: steps.into_iter().map(Into::into).collect(),
            class,
            cases,
            errors,
        }
    }
}

impl From<crate::model::TreeStats> for TreeStatsDto {
    fn from(v: crate::model::TreeStats) -> Self {
        let crate::model::TreeStats {
            rows_positive,
            rows_negative,
            nodes,
            leaves,
            depth,
            training_accuracy,
        } = v;
        Self {
            rows_positive,
            rows_negative,
            nodes,
            leaves,
            depth,
            training_accuracy,
        }
    }
}

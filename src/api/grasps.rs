//! `POST /v1/hands/{name}/grasps`: plan with the active model of a task.

use super::AppState;
use super::dto::PlanDto;
use super::error::{ApiError, Problem};
use super::extract::{Json, Path};
use super::hands::HandPath;
use super::object::{ObjectDto, check_points, check_task, load_hand, object_of};
use crate::planning::{PlanError, Planner, PlannerSettings};
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The routes of this module, with their OpenAPI description.
pub fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(plan_grasps))
}

fn default_task() -> String {
    "default".into()
}

fn default_top_k() -> usize {
    1
}

/// `POST …/grasps` body.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct GraspRequest {
    /// The object.
    pub object: ObjectDto,
    /// Task whose model plans (default `default`).
    #[serde(default = "default_task")]
    #[schema(default = "default")]
    pub task: String,
    /// How many grasps (default 1, at most 100).
    #[serde(default = "default_top_k")]
    #[schema(default = 1, minimum = 1, maximum = 100)]
    pub top_k: usize,
    /// Friction coefficient for the quality figures (default 0.5).
    #[serde(default)]
    pub mu: Option<f64>,
    /// Drop sets that are not force closure (default false).
    #[serde(default)]
    pub require_force_closure: bool,
    /// Step 4 returns the force-closure sets among the nearest ranked before the others,
    /// those that stay force closure when each friction cone is narrowed by the spread of
    /// the normals around its contact first of all (default true; false ranks by the nearest
    /// good example alone, as the paper does).
    #[serde(default = "default_true")]
    #[schema(default = true)]
    pub prefer_force_closure: bool,
    /// With `prefer_force_closure`, a two-finger grasp on a cloud whose `quality.lever` (how
    /// far the center of mass lies off its closing line, across gravity) exceeds this many
    /// metres ranks after those within it: a grasp far from the center lets the object pivot
    /// out of the pads. Heavier objects or weaker grips want less (default 0.02, in (0, 10]).
    #[serde(default)]
    pub max_lever: Option<f64>,
    /// A one-sided cloud (a single view) with a `center_of_mass` gets its hidden side by
    /// symmetry about that center; contacts there say `observed: false` (default true).
    #[serde(default = "default_true")]
    #[schema(default = true)]
    pub mirror_hidden_side: bool,
    /// When the strict pass finds nothing, plan again with a relaxed point filter and no
    /// set-tree admission; the answer then says why in `relaxed`. Also when the strict
    /// pass's best grasps are robust force closure but beyond `max_lever` and the relaxed
    /// pass finds one within it (`stages.relaxed_for_lever`), and for a hand that holds only
    /// in force closure (fingertips: not a parallel jaw nor a two-finger URDF gripper) when
    /// none of the strict pass's grasps is force
    /// closure and the relaxed pass finds one (`stages.relaxed_for_closure`). Default true.
    #[serde(default = "default_true")]
    #[schema(default = true)]
    pub relax: bool,
    /// Milliseconds (1–600000) from the start of the plan after which step 2 stops
    /// enumerating contact sets and the plan goes on with those found; `stages.timed_out`
    /// and `stages.coverage` then say so. The other steps are not cut short.
    #[serde(default)]
    pub deadline_ms: Option<u64>,
    /// Step 4: a factor (≥ 0) on the weight of each named joint when choosing among the
    /// hand's solutions by the nearest example configuration; others keep 1.
    #[serde(default)]
    pub joint_weights: std::collections::BTreeMap<String, f64>,
}

fn default_true() -> bool {
    true
}

/// The plan, with the model that made it.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct GraspResponse {
    /// Version of the model.
    pub model_version: i64,
    /// Grasps, stage counts, timings, and a reason when there is no grasp.
    #[serde(flatten)]
    pub plan: PlanDto,
}

/// Plans grasps on an object with the active model of a task.
#[utoipa::path(post, path = "/v1/hands/{name}/grasps", tag = "grasps",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw")), request_body = GraspRequest,
    responses(
        (status = 200, description = "The plan: grasps best first, or none and a `reason` naming the stage that left nothing", body = GraspResponse),
        (status = 400, description = "The body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The hand has no trained model for the task (`code` = `no_model`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A field is invalid (named in `errors`)", body = Problem, content_type = "application/problem+json"),
    ))]
async fn plan_grasps(
    State(state): State<AppState>,
    arrived: Option<axum::Extension<super::Arrived>>,
    Path(HandPath { name }): Path<HandPath>,
    Json(body): Json<GraspRequest>,
) -> Result<axum::Json<GraspResponse>, ApiError> {
    let started = arrived.map_or_else(std::time::Instant::now, |a| a.0.0);
    check_task("task", &body.task)?;
    check_points(&state, "object", &body.object)?;
    let object = object_of(&body.object, "object")?;
    let settings = PlannerSettings {
        top_k: body.top_k,
        mu: body.mu.unwrap_or(PlannerSettings::default().mu),
        require_force_closure: body.require_force_closure,
        prefer_force_closure: body.prefer_force_closure,
        max_lever: body
            .max_lever
            .unwrap_or(PlannerSettings::default().max_lever),
        mirror_hidden_side: body.mirror_hidden_side,
        relax: body.relax,
        deadline_ms: body.deadline_ms,
        joint_weights: body.joint_weights.clone(),
        ..PlannerSettings::default()
    };
    // The whole body is checked before any lookup: a bad request is 422 whatever the state.
    settings.check().map_err(plan_error)?;
    let (hand_row, hand) = load_hand(&state, &name).await?;
    let model = state.model(hand_row.id, &body.task).ok_or_else(|| {
        ApiError::no_model(format!(
            "hand '{name}' has no trained model for task '{}'",
            body.task
        ))
    })?;
    let span = tracing::Span::current();
    let version = model.version;
    // Step 2 stops by the request's timeout at the latest: past it the client has its 503
    // and nobody reads the plan.
    let timeout = state.settings.timeout();
    let plan = tokio::task::spawn_blocking(move || {
        let _enter = span.enter();
        let mut settings = settings;
        let left = timeout.saturating_sub(started.elapsed()).as_millis();
        let left = u64::try_from(left).unwrap_or(u64::MAX).clamp(1, 600_000);
        settings.deadline_ms = Some(settings.deadline_ms.map_or(left, |d| d.min(left)));
        let planner = Planner::new(&model.bundle, hand.as_ref())?;
        planner.plan(&object, &settings)
    })
    .await
    .map_err(ApiError::internal)?
    .map_err(plan_error)?;
    Ok(axum::Json(GraspResponse {
        model_version: version,
        plan: plan.into(),
    }))
}

fn plan_error(e: PlanError) -> ApiError {
    match e {
        PlanError::Object(g) => {
            ApiError::validation(format!("object.{}", g.field()), g.to_string())
        }
        PlanError::Settings { field, reason } => ApiError::validation(field, reason),
        other => ApiError::internal(other),
    }
}

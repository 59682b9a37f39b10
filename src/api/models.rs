//! `/v1/hands/{name}/train` and `/v1/hands/{name}/models`.

use super::dto::TreeStatsDto;
use super::error::{ApiError, Problem};
use super::extract::{Json, Path};
use super::hands::HandPath;
use super::object::{check_task, hand_gone, load_hand};
use super::{ActiveModel, AppState};
use crate::storage;
use crate::training::{ModelBundle, TrainingError, TrainingSettings, train_until};
use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The routes of this module, with their OpenAPI description.
pub fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(train_model))
        .routes(routes!(list_models))
        .routes(routes!(get_model))
}

fn default_task() -> String {
    "default".into()
}

/// `POST …/train` body.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrainRequest {
    /// Task to train (default `default`).
    #[serde(default = "default_task")]
    #[schema(default = "default")]
    pub task: String,
    /// How the model computes its features; stored with it, so that its plans compute the
    /// same.
    #[serde(default)]
    pub features: TrainFeatures,
}

/// Feature options asked of `POST …/train`.
#[derive(Debug, Clone, Copy, Default, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrainFeatures {
    /// 3D clouds without a `viewpoint`: find parallel sheets in each neighbourhood (both
    /// faces of a thin wall, two parts across a narrow gap), keep them apart when thinning
    /// and orient each sheet's normals to its own side, so that a wall a few millimetres thick
    /// does not get one face's normals turned inside out. Default: true for a 3D hand (false
    /// gives surfaces faster, and thin-walled objects such as bowls and mugs few grasps or
    /// none); a 2D hand refuses true. See `docs/3d.md`, "Thin walls".
    #[serde(default)]
    pub sheets: Option<bool>,
}

/// Feature options of a model.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ModelFeatures {
    /// Whether thin walls and facing sheets keep their own sides on 3D clouds without a
    /// `viewpoint` (`POST …/train`'s `features.sheets`; false for models trained before it
    /// existed and for 2D hands).
    #[serde(default)]
    pub sheets: bool,
}

/// A trained model.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ModelDto {
    /// Version (increasing per hand).
    pub version: i64,
    /// Task.
    pub task: String,
    /// Whether plans for the task use it.
    pub active: bool,
    /// Examples it was trained on.
    pub examples: usize,
    /// Good ones.
    pub good_examples: usize,
    /// Bad ones.
    pub bad_examples: usize,
    /// Step 1 tree.
    pub point_tree: TreeStatsDto,
    /// Step 3 tree.
    pub set_tree: TreeStatsDto,
    /// The feature options it was trained with (`POST …/train`'s `features`).
    pub features: ModelFeatures,
    /// Training time, ms (only in the answer to `train`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_ms: Option<u64>,
    /// When it was trained (UTC).
    pub created_at: String,
}

/// A model with its trees as text.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ModelDetailDto {
    /// The summary.
    #[serde(flatten)]
    pub model: ModelDto,
    /// The point tree as C4.5 prints it.
    pub point_tree_text: String,
    /// The set tree as C4.5 prints it.
    pub set_tree_text: String,
    /// The point tree as rules.
    pub point_rules: String,
    /// The set tree as rules.
    pub set_rules: String,
}

fn dto(row: &storage::models::ModelRow, duration_ms: Option<u64>) -> Result<ModelDto, ApiError> {
    let stats: crate::training::TrainingStats =
        serde_json::from_value(row.stats.clone()).map_err(ApiError::internal)?;
    Ok(ModelDto {
        version: row.version,
        task: row.task.clone(),
        active: row.active,
        examples: stats.examples,
        good_examples: stats.good_examples,
        bad_examples: stats.bad_examples,
        point_tree: stats.point_tree.into(),
        set_tree: stats.set_tree.into(),
        features: ModelFeatures {
            sheets: stats.sheets,
        },
        duration_ms,
        created_at: row.created_at.clone(),
    })
}

/// Trains a model on the task's examples; it becomes the active one atomically.
#[utoipa::path(post, path = "/v1/hands/{name}/train", tag = "models",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw")), request_body = TrainRequest,
    responses(
        (status = 201, description = "The new, active model", body = ModelDto),
        (status = 400, description = "The body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such hand, or it was deleted during the training (nothing is stored)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Too few examples (`code` = `too_few_examples`, `needed` in the body), a bad task name, an unknown field, or `features.sheets` for a 2D hand", body = Problem, content_type = "application/problem+json"),
    ))]
async fn train_model(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
    Json(body): Json<TrainRequest>,
) -> Result<(StatusCode, axum::Json<ModelDto>), ApiError> {
    check_task("task", &body.task)?;
    let (hand_row, hand) = load_hand(&state, &name).await?;
    let three_d = hand.dims() == crate::hands::Dims::Three;
    if body.features.sheets == Some(true) && !three_d {
        return Err(ApiError::validation(
            "features.sheets",
            "thin walls are found in 3D clouds: this hand plans on 2D contours",
        ));
    }
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    let examples = storage::examples::for_training(&mut conn, hand_row.id, &body.task).await?;
    // Deleted since it was loaded: its examples went with it, and "too few examples" would
    // name the wrong reason.
    if !storage::hands::exists(&mut conn, hand_row.id).await? {
        return Err(hand_gone());
    }
    drop(conn);
    let task = body.task.clone();
    let mut settings = TrainingSettings::default();
    settings.features.sheets = body.features.sheets.unwrap_or(three_d);
    let started = Instant::now();
    // CPU work off the async threads, inside the request's span; it stops when the request
    // is dropped (the timeout answered, the client left).
    let span = tracing::Span::current();
    let cancel = crate::cancel::Cancel::default();
    let guard = cancel.on_drop();
    let trained = tokio::task::spawn_blocking(move || {
        let _enter = span.enter();
        let trained = train_until(hand.as_ref(), &task, &examples, &settings, &cancel);
        if matches!(trained, Err(TrainingError::Cancelled)) {
            tracing::info!(task = %task, "training stopped: its request is gone");
        }
        trained
    })
    .await
    .map_err(ApiError::internal)?;
    guard.disarm();
    let bundle = trained.map_err(|e| match e {
        TrainingError::TooFewExamples {
            needed,
            found,
            task,
        } => ApiError::too_few_examples(needed, found, &task),
        TrainingError::Example {
            index,
            id,
            field,
            reason,
        } => ApiError::validation(format!("examples[{index}] (id {id}).{field}"), reason),
        TrainingError::Cancelled => ApiError::unavailable("the training was cancelled"),
        other => ApiError::internal(other),
    })?;
    let duration_ms = started.elapsed().as_millis() as u64;
    let json = serde_json::to_string(&bundle).map_err(ApiError::internal)?;
    let stats = serde_json::to_value(&bundle.stats).map_err(ApiError::internal)?;
    let mut tx = storage::begin_write(&state.pool).await?;
    // Deleted while it trained: store nothing (the write lock keeps it so until commit).
    if !storage::hands::exists(&mut tx, hand_row.id).await? {
        return Err(hand_gone());
    }
    let row =
        storage::models::insert_active(&mut tx, hand_row.id, &body.task, &json, &stats).await?;
    tx.commit().await.map_err(ApiError::internal)?;
    state.activate(
        hand_row.id,
        &body.task,
        ActiveModel {
            version: row.version,
            bundle,
        },
    );
    // A delete that committed after ours forgets the hand's models after its commit; one
    // that committed before we activated did so already: look again, and forget ourselves.
    // The model is stored: a failure to look is logged, not answered.
    match state.pool.acquire().await {
        Ok(mut conn) => match storage::hands::exists(&mut conn, hand_row.id).await {
            Ok(true) => {}
            Ok(false) => state.forget_hand(hand_row.id),
            Err(e) => tracing::warn!(error = %e, "could not check the hand after training"),
        },
        Err(e) => tracing::warn!(error = %e, "could not check the hand after training"),
    }
    Ok((
        StatusCode::CREATED,
        axum::Json(dto(&row, Some(duration_ms))?),
    ))
}

/// A hand's models, newest first.
#[utoipa::path(get, path = "/v1/hands/{name}/models", tag = "models",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw")),
    responses(
        (status = 200, description = "The models", body = [ModelDto]),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
    ))]
async fn list_models(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
) -> Result<axum::Json<Vec<ModelDto>>, ApiError> {
    let (hand_row, _) = load_hand(&state, &name).await?;
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    let rows = storage::models::list(&mut conn, hand_row.id).await?;
    Ok(axum::Json(
        rows.iter()
            .map(|r| dto(r, None))
            .collect::<Result<_, _>>()?,
    ))
}

/// The path of one model.
#[derive(Debug, Deserialize)]
struct ModelPath {
    name: String,
    version: i64,
}

/// One model, with both trees as text and as rules.
#[utoipa::path(get, path = "/v1/hands/{name}/models/{version}", tag = "models",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw"), ("version" = i64, Path, description = "Model version")),
    responses(
        (status = 200, description = "The model", body = ModelDetailDto),
        (status = 404, description = "No such hand or version", body = Problem, content_type = "application/problem+json"),
    ))]
async fn get_model(
    State(state): State<AppState>,
    Path(ModelPath { name, version }): Path<ModelPath>,
) -> Result<axum::Json<ModelDetailDto>, ApiError> {
    let (hand_row, _) = load_hand(&state, &name).await?;
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    let row = storage::models::get(&mut conn, hand_row.id, version)
        .await?
        .ok_or_else(|| {
            ApiError::not_found(format!("hand '{name}' has no model version {version}"))
        })?;
    let bundle = ModelBundle::from_stored(row.bundle.as_deref().unwrap_or_default())
        .map_err(|e| ApiError::internal(format!("hand '{name}' model {version}: {e}")))?;
    Ok(axum::Json(ModelDetailDto {
        model: dto(&row, None)?,
        point_tree_text: bundle.point_tree.to_text(),
        set_tree_text: bundle.set_tree.to_text(),
        point_rules: bundle.point_tree.rules_text(),
        set_rules: bundle.set_tree.rules_text(),
    }))
}

//! `/v1/hands/{name}/examples`: the grasps operators show, one at a time or in batches.

use super::AppState;
use super::dto::LabelDto;
use super::error::{ApiError, Problem};
use super::extract::{Json, Path, Query};
use super::hands::HandPath;
use super::object::{ObjectDto, check_points, check_task, hand_gone, load_hand, object_of};
use crate::geometry::{FeatureSettings, Sampling};
use crate::hands::Hand;
use crate::storage::{self, examples::ExampleRow, examples::NewExample};
use crate::training::{TrainingError, TrainingExample, prepare_example};
use axum::body::Bytes;
use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The routes of this module, with their OpenAPI description.
pub fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list_examples, create_example))
        .routes(routes!(create_batch))
        .routes(routes!(get_example, delete_example))
}

fn default_task() -> String {
    "default".into()
}

/// `POST …/examples` body.
#[derive(Debug, Clone, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewExampleDto {
    /// The object.
    pub object: ObjectDto,
    /// Indices into `object.contour` or `object.points`, one per finger.
    pub contacts: Vec<usize>,
    /// Joint values the operator used.
    #[serde(default)]
    pub joints: Option<BTreeMap<String, f64>>,
    /// `good` (default) or `bad`.
    #[serde(default)]
    pub label: LabelDto,
    /// Task (default `default`).
    #[serde(default = "default_task")]
    #[schema(default = "default")]
    pub task: String,
    /// Who gave it.
    #[serde(default)]
    pub operator: Option<String>,
}

/// A stored example.
#[derive(Debug, Clone, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ExampleDto {
    /// Id.
    pub id: i64,
    /// The object as posted.
    #[schema(value_type = ObjectDto)]
    pub object: Box<serde_json::value::RawValue>,
    /// Contacts.
    pub contacts: Vec<usize>,
    /// Joints.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<BTreeMap<String, f64>>,
    /// Label.
    pub label: LabelDto,
    /// Task.
    pub task: String,
    /// Operator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub operator: Option<String>,
    /// When it was stored (UTC).
    pub created_at: String,
}

impl From<ExampleRow> for ExampleDto {
    fn from(r: ExampleRow) -> Self {
        Self {
            id: r.id,
            object: r.object,
            contacts: r.contacts,
            joints: r.joints,
            label: r.label.into(),
            task: r.task,
            operator: r.operator,
            created_at: r.created_at,
        }
    }
}

/// Validates examples against the hand, off the async threads (a cloud's normals are
/// estimated); the field names of the `i`-th get `prefix(i)`.
async fn validate_all(
    state: &AppState,
    hand: Arc<dyn Hand>,
    dtos: Arc<Vec<NewExampleDto>>,
    prefix: fn(usize) -> String,
) -> Result<(), ApiError> {
    let state = state.clone();
    let cancel = crate::cancel::Cancel::default();
    let guard = cancel.on_drop();
    let done = tokio::task::spawn_blocking(move || {
        for (i, dto) in dtos.iter().enumerate() {
            if cancel.is_cancelled() {
                return Err(ApiError::unavailable("the request was cancelled"));
            }
            validate(&state, hand.as_ref(), &prefix(i), dto)?;
        }
        Ok(())
    })
    .await
    .map_err(ApiError::internal)?;
    guard.disarm();
    done
}

/// Validates one example against the hand; field names get `prefix`.
fn validate(
    state: &AppState,
    hand: &dyn Hand,
    prefix: &str,
    dto: &NewExampleDto,
) -> Result<(), ApiError> {
    check_points(state, &format!("{prefix}object"), &dto.object)?;
    check_task(&format!("{prefix}task"), &dto.task)?;
    let example = TrainingExample {
        id: 0,
        object: object_of(&dto.object, &format!("{prefix}object"))?,
        contacts: dto.contacts.clone(),
        joints: dto.joints.clone(),
        label: dto.label.into(),
        task: dto.task.clone(),
    };
    match prepare_example(
        hand,
        0,
        &example,
        &Sampling::default(),
        &FeatureSettings::default(),
    ) {
        Ok(_) => Ok(()),
        Err(TrainingError::Example { field, reason, .. }) => {
            Err(ApiError::validation(format!("{prefix}{field}"), reason))
        }
        Err(other) => Err(ApiError::validation(
            format!("{prefix}object"),
            other.to_string(),
        )),
    }
}

async fn store(
    state: &AppState,
    hand_id: i64,
    dtos: &[NewExampleDto],
) -> Result<Vec<ExampleRow>, ApiError> {
    let mut tx = storage::begin_write(&state.pool).await?;
    // The hand was read before this transaction: a delete may have come in between.
    if !storage::hands::exists(&mut tx, hand_id).await? {
        return Err(hand_gone());
    }
    let mut rows = Vec::with_capacity(dtos.len());
    for dto in dtos {
        let object = serde_json::to_string(&dto.object).map_err(ApiError::internal)?;
        let new = NewExample {
            object: &object,
            contacts: &dto.contacts,
            joints: dto.joints.as_ref(),
            label: dto.label.into(),
            task: &dto.task,
            operator: dto.operator.as_deref(),
        };
        rows.push(storage::examples::insert(&mut tx, hand_id, &new).await?);
    }
    tx.commit().await.map_err(ApiError::internal)?;
    Ok(rows)
}

/// Stores one example: an object, the contacts the operator chose, and a label.
#[utoipa::path(post, path = "/v1/hands/{name}/examples", tag = "examples",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw")), request_body = NewExampleDto,
    responses(
        (status = 201, description = "The stored example", body = ExampleDto),
        (status = 400, description = "The body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A field is invalid (named in `errors`)", body = Problem, content_type = "application/problem+json"),
    ))]
async fn create_example(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
    Json(dto): Json<NewExampleDto>,
) -> Result<(StatusCode, axum::Json<ExampleDto>), ApiError> {
    let (row, hand) = load_hand(&state, &name).await?;
    let dtos = Arc::new(vec![dto]);
    validate_all(&state, hand, dtos.clone(), |_| String::new()).await?;
    let mut rows = store(&state, row.id, &dtos).await?;
    let stored = rows
        .pop()
        .ok_or_else(|| ApiError::internal("insert returned no row"))?;
    Ok((StatusCode::CREATED, axum::Json(stored.into())))
}

/// `POST …/examples:batch` answer.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct BatchDto {
    /// How many were stored.
    pub count: usize,
    /// Their ids, in the order given.
    pub ids: Vec<i64>,
}

/// Parses a JSON array or NDJSON (one object per line) of examples; errors name `[i]`.
fn parse_batch(body: &[u8]) -> Result<Vec<NewExampleDto>, ApiError> {
    let text = std::str::from_utf8(body)
        .map_err(|e| ApiError::malformed(format!("the body is not UTF-8: {e}")))?;
    if text.trim_start().starts_with('[') {
        // serde's path starts at the array: `[1].contacts[0]`.
        return super::extract::parse_json(body);
    }
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, line)| {
            super::extract::parse_json::<NewExampleDto>(line.as_bytes())
                .map_err(|e| e.within(&format!("[{i}]")))
        })
        .collect()
}

/// Stores many examples, all or none: a JSON array, or NDJSON (one example per line).
#[utoipa::path(post, path = "/v1/hands/{name}/examples:batch", tag = "examples",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw")),
    request_body(description = "A JSON array of examples, or one example per line (NDJSON)",
        content(([NewExampleDto] = "application/json"), (NewExampleDto = "application/x-ndjson"))),
    responses(
        (status = 201, description = "How many were stored, and their ids", body = BatchDto),
        (status = 400, description = "The body is not JSON or NDJSON", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "An example is invalid (its index is in the field name); none was stored", body = Problem, content_type = "application/problem+json"),
    ))]
async fn create_batch(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
    body: Bytes,
) -> Result<(StatusCode, axum::Json<BatchDto>), ApiError> {
    // The body is read first, as the JSON extractor of a single example does.
    let dtos = parse_batch(&body)?;
    if dtos.is_empty() {
        return Err(ApiError::validation("body", "the batch holds no example"));
    }
    let (row, hand) = load_hand(&state, &name).await?;
    let dtos = Arc::new(dtos);
    validate_all(&state, hand, dtos.clone(), |i| format!("[{i}].")).await?;
    let rows = store(&state, row.id, &dtos).await?;
    Ok((
        StatusCode::CREATED,
        axum::Json(BatchDto {
            count: rows.len(),
            ids: rows.iter().map(|r| r.id).collect(),
        }),
    ))
}

/// Paging and filter of `GET …/examples`.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// At most this many (1–1000, default 100).
    pub limit: Option<i64>,
    /// Ids greater than this.
    pub after: Option<i64>,
    /// Only this task.
    pub task: Option<String>,
}

/// A page of examples.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct ExamplePage {
    /// The examples, by id: at most `limit`, and fewer when their stored size would pass
    /// the server's page budget (`--page-bytes`, 8 MiB by default; a page holds at least
    /// one): `next_after` then says where the rest begin.
    pub examples: Vec<ExampleDto>,
    /// Pass as `after` for the next page; absent on the last.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub next_after: Option<i64>,
}

/// A page of a hand's examples, by id.
#[utoipa::path(get, path = "/v1/hands/{name}/examples", tag = "examples",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw"), ListQuery),
    responses(
        (status = 200, description = "A page of examples", body = ExamplePage),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "`limit` out of range", body = Problem, content_type = "application/problem+json"),
    ))]
async fn list_examples(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
    Query(q): Query<ListQuery>,
) -> Result<axum::Json<ExamplePage>, ApiError> {
    let limit = q.limit.unwrap_or(100);
    if !(1..=1000).contains(&limit) {
        return Err(ApiError::validation("limit", "must be in 1..=1000"));
    }
    let (row, _) = load_hand(&state, &name).await?;
    // One read transaction: the sizes and the rows come from the same snapshot.
    let mut tx = state.pool.begin().await.map_err(ApiError::internal)?;
    let (rows, more) = storage::examples::page(
        &mut tx,
        row.id,
        q.task.as_deref(),
        q.after.unwrap_or(0),
        limit,
        state.settings.page_bytes,
    )
    .await?;
    tx.commit().await.map_err(ApiError::internal)?;
    let examples: Vec<ExampleDto> = rows.into_iter().map(Into::into).collect();
    let next_after = if more {
        examples.last().map(|e| e.id)
    } else {
        None
    };
    Ok(axum::Json(ExamplePage {
        examples,
        next_after,
    }))
}

/// The path of one example.
#[derive(Debug, Deserialize)]
struct ExamplePath {
    name: String,
    id: i64,
}

/// One example.
#[utoipa::path(get, path = "/v1/hands/{name}/examples/{id}", tag = "examples",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw"), ("id" = i64, Path, description = "Example id")),
    responses(
        (status = 200, description = "The example", body = ExampleDto),
        (status = 404, description = "No such hand or example", body = Problem, content_type = "application/problem+json"),
    ))]
async fn get_example(
    State(state): State<AppState>,
    Path(ExamplePath { name, id }): Path<ExamplePath>,
) -> Result<axum::Json<ExampleDto>, ApiError> {
    let (row, _) = load_hand(&state, &name).await?;
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    storage::examples::get(&mut conn, row.id, id)
        .await?
        .map(|e| axum::Json(e.into()))
        .ok_or_else(|| ApiError::not_found(format!("hand '{name}' has no example {id}")))
}

/// Deletes one example.
#[utoipa::path(delete, path = "/v1/hands/{name}/examples/{id}", tag = "examples",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw"), ("id" = i64, Path, description = "Example id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 404, description = "No such hand or example", body = Problem, content_type = "application/problem+json"),
    ))]
async fn delete_example(
    State(state): State<AppState>,
    Path(ExamplePath { name, id }): Path<ExamplePath>,
) -> Result<StatusCode, ApiError> {
    let (row, _) = load_hand(&state, &name).await?;
    let mut tx = storage::begin_write(&state.pool).await?;
    let existed = storage::examples::delete(&mut tx, row.id, id).await?;
    tx.commit().await.map_err(ApiError::internal)?;
    if existed {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(ApiError::not_found(format!(
            "hand '{name}' has no example {id}"
        )))
    }
}

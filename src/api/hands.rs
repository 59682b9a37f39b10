//! `/v1/plugins` and `/v1/hands`: the kinematics plugins and the hands registered with them.

use super::AppState;
use super::dto::DimsDto;
use super::error::{ApiError, Problem};
use super::extract::{Json, Path};
use crate::hands::HandError;
use crate::storage::{self, HandRow};
use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The routes of this module, with their OpenAPI description.
pub fn routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list_plugins))
        .routes(routes!(list_hands, create_hand))
        .routes(routes!(get_hand, delete_hand))
}

/// The path of a hand's routes.
#[derive(Debug, Deserialize)]
pub(crate) struct HandPath {
    pub name: String,
}

/// A kinematics plugin.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PluginDto {
    /// Registry name.
    pub name: String,
    /// What it models.
    pub description: String,
    /// Dimensions it works in.
    pub dims: Vec<DimsDto>,
    /// Fingers of a hand built with the default parameters.
    pub fingers: usize,
    /// Fewest and most fingers its hands can have (`planar_fingers`: 3 to 5).
    pub finger_range: [usize; 2],
    /// JSON Schema of its parameters.
    pub params: serde_json::Value,
}

/// `POST /v1/hands` body.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[schema(example = json!({"name": "scara-jaw", "plugin": "parallel_jaw", "params": {"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}}))]
#[serde(deny_unknown_fields)]
pub struct CreateHand {
    /// Unique name: 1 to 64 of `A–Z a–z 0–9 . _ -`.
    pub name: String,
    /// Plugin name, see `/v1/plugins`.
    pub plugin: String,
    /// Plugin parameters.
    #[serde(default = "empty_object")]
    pub params: serde_json::Value,
}

fn empty_object() -> serde_json::Value {
    serde_json::Value::Object(serde_json::Map::new())
}

/// A stored hand.
#[derive(Debug, Serialize, Deserialize, utoipa::ToSchema)]
pub struct HandDto {
    /// Name.
    pub name: String,
    /// Plugin.
    pub plugin: String,
    /// Dimension it works in.
    pub dims: DimsDto,
    /// Fingers.
    pub fingers: usize,
    /// Validated parameters, defaults filled in.
    pub params: serde_json::Value,
    /// What the plugin made of the parameters, when they do not say it all: for a `urdf`
    /// hand its robot name, palm link, fingers (tip link and the movable joints from the
    /// palm), every joint (motion, limits — `null` for none —, the joint it mimics, its
    /// distance to the fingertip), the independent joints, the opening range and span in
    /// metres, the IK tolerance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parsed: Option<serde_json::Value>,
    /// When it was registered (UTC).
    pub created_at: String,
}

/// Checks a name (of a hand, a task): 1 to 64 of `A–Z a–z 0–9 . _ -`, not dots alone (`.`
/// and `..` are path segments that clients and proxies rewrite: `/v1/hands/..` is not that
/// hand's URL); the error names `field`.
pub(crate) fn check_identifier(field: &str, value: &str) -> Result<(), ApiError> {
    if !value.is_empty() && value.chars().all(|c| c == '.') {
        return Err(ApiError::validation(
            field,
            "must not be made of dots alone ('.' and '..' are path segments)",
        ));
    }
    let ok = !value.is_empty()
        && value.len() <= 64
        && value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'));
    if ok {
        Ok(())
    } else {
        Err(ApiError::validation(
            field,
            "must be 1 to 64 characters of A–Z, a–z, 0–9, '.', '_', '-'",
        ))
    }
}

fn hand_error(e: HandError) -> ApiError {
    match e {
        HandError::UnknownPlugin { name, known } => ApiError::validation(
            "plugin",
            format!("unknown plugin '{name}' (known: {known})"),
        ),
        HandError::InvalidParam { field, reason } => {
            let field = if field.is_empty() {
                "params".to_string()
            } else {
                format!("params.{field}")
            };
            ApiError::validation(field, reason)
        }
    }
}

async fn to_dto(state: &AppState, row: HandRow) -> Result<HandDto, ApiError> {
    let hand = state.hand_of_blocking(&row).await.map_err(|e| {
        ApiError::internal(format!("stored hand '{}' no longer builds: {e}", row.name))
    })?;
    Ok(HandDto {
        name: row.name,
        plugin: row.plugin,
        dims: hand.dims().into(),
        fingers: hand.fingers(),
        params: hand.params(),
        parsed: hand.describe(),
        created_at: row.created_at,
    })
}

/// The kinematics plugins hands can be registered with.
#[utoipa::path(get, path = "/v1/plugins", tag = "hands",
    responses((status = 200, description = "Every registered plugin with a JSON Schema of its params", body = [PluginDto])))]
async fn list_plugins(State(state): State<AppState>) -> axum::Json<Vec<PluginDto>> {
    axum::Json(
        state
            .registry
            .plugins()
            .iter()
            .map(|p| PluginDto {
                name: p.name().to_string(),
                description: p.description().to_string(),
                dims: p.dims().into_iter().map(Into::into).collect(),
                fingers: p.fingers(),
                finger_range: p.finger_range(),
                params: p.params_schema(),
            })
            .collect(),
    )
}

/// Registers a hand: a plugin and its parameters.
#[utoipa::path(post, path = "/v1/hands", tag = "hands", request_body = CreateHand,
    responses(
        (status = 201, description = "The stored hand, defaults filled in", body = HandDto),
        (status = 400, description = "The body is not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The name is taken", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "A bad name, an unknown plugin, or params the plugin rejects", body = Problem, content_type = "application/problem+json"),
    ))]
async fn create_hand(
    State(state): State<AppState>,
    Json(body): Json<CreateHand>,
) -> Result<(StatusCode, axum::Json<HandDto>), ApiError> {
    check_identifier("name", &body.name)?;
    // Building parses and checks the parameters (a URDF description): CPU work, off the
    // async threads.
    let registry = state.registry.clone();
    let (plugin, params) = (body.plugin.clone(), body.params);
    let hand = tokio::task::spawn_blocking(move || registry.build(&plugin, &params))
        .await
        .map_err(ApiError::internal)?
        .map_err(hand_error)?;
    let mut tx = storage::begin_write(&state.pool).await?;
    let row = storage::hands::insert(&mut tx, &body.name, &body.plugin, &hand.params()).await?;
    tx.commit().await.map_err(ApiError::internal)?;
    state.remember_hand(&row, hand);
    Ok((StatusCode::CREATED, axum::Json(to_dto(&state, row).await?)))
}

/// Every registered hand, by name.
#[utoipa::path(get, path = "/v1/hands", tag = "hands",
    responses((status = 200, description = "The hands", body = [HandDto])))]
async fn list_hands(State(state): State<AppState>) -> Result<axum::Json<Vec<HandDto>>, ApiError> {
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    let rows = storage::hands::list(&mut conn).await?;
    let mut dtos = Vec::with_capacity(rows.len());
    for row in rows {
        dtos.push(to_dto(&state, row).await?);
    }
    Ok(axum::Json(dtos))
}

/// One hand.
#[utoipa::path(get, path = "/v1/hands/{name}", tag = "hands",
    params(("name" = String, Path, description = "Hand name", example = "demo-jaw")),
    responses(
        (status = 200, description = "The hand", body = HandDto),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
    ))]
async fn get_hand(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
) -> Result<axum::Json<HandDto>, ApiError> {
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    match storage::hands::get(&mut conn, &name).await? {
        Some(row) => Ok(axum::Json(to_dto(&state, row).await?)),
        None => Err(ApiError::not_found(format!("no hand named '{name}'"))),
    }
}

/// Deletes a hand with its examples and models, in one transaction.
#[utoipa::path(delete, path = "/v1/hands/{name}", tag = "hands",
    params(("name" = String, Path, description = "Hand name")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 404, description = "No such hand", body = Problem, content_type = "application/problem+json"),
    ))]
async fn delete_hand(
    State(state): State<AppState>,
    Path(HandPath { name }): Path<HandPath>,
) -> Result<StatusCode, ApiError> {
    let mut tx = storage::begin_write(&state.pool).await?;
    let hand_id = storage::hands::get(&mut tx, &name).await?.map(|h| h.id);
    let existed = storage::hands::delete(&mut tx, &name).await?;
    tx.commit().await.map_err(ApiError::internal)?;
    if let Some(id) = hand_id {
        state.forget_hand(id);
    }
    if existed {
        Ok(StatusCode::NO_CONTENT)
    } else {
        Err(ApiError::not_found(format!("no hand named '{name}'")))
    }
}

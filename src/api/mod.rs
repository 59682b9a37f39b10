//! The HTTP API (axum): routes, DTOs, problem+json errors. Converts DTOs to domain types and
//! back; the domain modules know nothing of HTTP.

pub mod error;
pub mod examples;
pub mod extract;
pub mod grasps;
pub mod hands;
pub mod models;

use crate::config::Settings;
use crate::hands::Registry;
use axum::Router;
use axum::extract::{DefaultBodyLimit, State};
use axum::http::{HeaderName, Request, StatusCode};
use axum::routing::get;
use sqlx::SqlitePool;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, RwLock};
use tower_http::request_id::{
    MakeRequestId, PropagateRequestIdLayer, RequestId, SetRequestIdLayer,
};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

pub use error::ApiError;

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The database.
    pub pool: SqlitePool,
    /// Hand plugins by name.
    pub registry: Arc<Registry>,
    /// The settings the service runs with.
    pub settings: Arc<Settings>,
    /// The active model of each (hand id, task). A new model replaces the `Arc` in one write:
    /// plans in flight keep the one they took, none sees a half-loaded model.
    pub models: Arc<ModelCache>,
    /// Built hands by id, with the parameters they were built from: a URDF hand parses its
    /// description once per process, not once per request.
    pub hands: Arc<HandCache>,
}

/// Built hands by id: `(plugin, params, hand)`.
pub type HandCache = RwLock<HashMap<i64, (String, serde_json::Value, Arc<dyn crate::hands::Hand>)>>;

/// Active models by (hand id, task).
pub type ModelCache = RwLock<HashMap<(i64, String), Arc<ActiveModel>>>;

/// A loaded active model.
#[derive(Debug)]
pub struct ActiveModel {
    /// Its version.
    pub version: i64,
    /// The bundle.
    pub bundle: crate::training::ModelBundle,
}

impl AppState {
    /// The hand of a stored row, built once and kept while its plugin and parameters stay
    /// the same (a hand deleted and registered again under a reused id is rebuilt).
    ///
    /// # Errors
    /// The plugin's error when the stored parameters no longer build.
    pub fn hand_of(
        &self,
        row: &crate::storage::hands::HandRow,
    ) -> Result<Arc<dyn crate::hands::Hand>, crate::hands::HandError> {
        if let Ok(cache) = self.hands.read()
            && let Some((plugin, params, hand)) = cache.get(&row.id)
            && *plugin == row.plugin
            && *params == row.params
        {
            return Ok(hand.clone());
        }
        let hand = self.registry.build(&row.plugin, &row.params)?;
        if let Ok(mut cache) = self.hands.write() {
            cache.insert(
                row.id,
                (row.plugin.clone(), row.params.clone(), hand.clone()),
            );
        }
        Ok(hand)
    }

    /// The active model of (hand, task), if any.
    pub fn model(&self, hand_id: i64, task: &str) -> Option<Arc<ActiveModel>> {
        self.models
            .read()
            .ok()?
            .get(&(hand_id, task.to_string()))
            .cloned()
    }

    /// Keeps a hand just built from `row` (at registration), so that the next request does
    /// not build it again.
    pub fn remember_hand(
        &self,
        row: &crate::storage::hands::HandRow,
        hand: Arc<dyn crate::hands::Hand>,
    ) {
        if let Ok(mut cache) = self.hands.write() {
            cache.insert(row.id, (row.plugin.clone(), row.params.clone(), hand));
        }
    }

    /// Makes `model` the active one of (hand, task).
    pub fn activate(&self, hand_id: i64, task: &str, model: ActiveModel) {
        if let Ok(mut m) = self.models.write() {
            m.insert((hand_id, task.to_string()), Arc::new(model));
        }
    }

    /// Forgets every model of a hand.
    pub fn forget_hand(&self, hand_id: i64) {
        if let Ok(mut m) = self.models.write() {
            m.retain(|(h, _), _| *h != hand_id);
        }
        if let Ok(mut h) = self.hands.write() {
            h.remove(&hand_id);
        }
    }
}

/// Request ids `grasp-<n>`, unless the client sent one.
#[derive(Clone, Default)]
struct Counter(Arc<AtomicU64>);

impl MakeRequestId for Counter {
    fn make_request_id<B>(&mut self, _: &Request<B>) -> Option<RequestId> {
        let n = self.0.fetch_add(1, Ordering::Relaxed);
        format!("grasp-{n}").parse().ok().map(RequestId::new)
    }
}

/// The document's header: title, version, description, tags.
#[derive(utoipa::OpenApi)]
#[openapi(
    info(
        title = "grasp-synth",
        description = "Learning-based grasp synthesis: operators show grasps, grasp-synth learns per hand and task, \
                       and plans grasps on objects it has not seen. Errors are RFC 9457 \
                       `application/problem+json` bodies with a stable `code`.",
        license(name = "Apache-2.0", identifier = "Apache-2.0"),
    ),
    tags(
        (name = "service", description = "Health and readiness"),
        (name = "hands", description = "Kinematics plugins and the hands registered with them"),
        (name = "examples", description = "Grasps shown by operators"),
        (name = "models", description = "Training and trained models"),
        (name = "grasps", description = "Planning"),
    )
)]
struct ApiDoc;

/// Every documented route, and the OpenAPI document they make.
fn documented_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(<ApiDoc as utoipa::OpenApi>::openapi())
        .routes(routes!(healthz))
        .routes(routes!(readyz))
        .merge(hands::routes())
        .merge(examples::routes())
        .merge(models::routes())
        .merge(grasps::routes())
}

/// The OpenAPI 3.1 document of the API, generated from the handlers.
pub fn openapi() -> utoipa::openapi::OpenApi {
    documented_routes().split_for_parts().1
}

/// [`openapi`] as pretty JSON with a final newline: what `GET /openapi.json` serves and what
/// `openapi/openapi.json` holds.
pub fn openapi_json() -> String {
    let mut text = openapi()
        .to_pretty_json()
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    text.push('\n');
    text
}

/// The router with every route and layer.
pub fn router(state: AppState) -> Router {
    let request_id = HeaderName::from_static("x-request-id");
    let limit = state.settings.body_limit;
    let timeout = state.settings.timeout();
    let (routes, _) = documented_routes().split_for_parts();
    let document = axum::body::Bytes::from(openapi_json());
    routes
        .route(
            "/openapi.json",
            get(move || async move {
                (
                    [(axum::http::header::CONTENT_TYPE, "application/json")],
                    document,
                )
            }),
        )
        .fallback(|| async { ApiError::not_found("no such route") })
        .with_state(state)
        // axum's own extractor limit and tower-http's limit must both allow the body.
        .layer(DefaultBodyLimit::max(limit))
        .layer(tower_http::limit::RequestBodyLimitLayer::new(limit))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            timeout,
        ))
        .layer(axum::middleware::map_response(problem_for_layer_errors))
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request<axum::body::Body>| {
                    let id = req
                        .headers()
                        .get("x-request-id")
                        .and_then(|v| v.to_str().ok())
                        .unwrap_or("-");
                    tracing::info_span!("request", method = %req.method(), path = %req.uri().path(), request_id = %id)
                })
                .on_response(tower_http::trace::DefaultOnResponse::new().level(tracing::Level::INFO)),
        )
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(SetRequestIdLayer::new(request_id, Counter::default()))
}

/// The body-limit and timeout layers answer with plain text; give those answers our format.
async fn problem_for_layer_errors(response: axum::response::Response) -> axum::response::Response {
    use axum::response::IntoResponse;
    let is_problem = response
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if is_problem {
        return response;
    }
    match response.status() {
        StatusCode::PAYLOAD_TOO_LARGE => {
            ApiError::too_large("the request body is larger than the configured limit")
                .into_response()
        }
        StatusCode::SERVICE_UNAVAILABLE => {
            ApiError::unavailable("the request took longer than the configured timeout")
                .into_response()
        }
        _ => response,
    }
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "service",
    responses((status = 200, description = "Alive")))]
async fn healthz() -> StatusCode {
    StatusCode::OK
}

/// Readiness: the database answers.
#[utoipa::path(get, path = "/readyz", tag = "service",
    responses(
        (status = 200, description = "Ready"),
        (status = 503, description = "The database does not answer", body = error::Problem, content_type = "application/problem+json"),
    ))]
async fn readyz(State(state): State<AppState>) -> Result<StatusCode, ApiError> {
    crate::storage::probe(&state.pool, &state.settings.database)
        .await
        .map(|()| StatusCode::OK)
        .map_err(|e| ApiError::unavailable(format!("the database does not answer: {e}")))
}

/// Seed of the demo's operator draws.
const DEMO_SEED: u64 = 2026;

/// A bound, migrated service, ready to run (`port()` tells where it listens).
pub struct Application {
    listener: tokio::net::TcpListener,
    router: Router,
}

impl Application {
    /// Opens and migrates the database and binds the listener.
    ///
    /// # Errors
    /// When the database cannot be opened or migrated, or the address cannot be bound.
    pub async fn build(settings: Settings) -> anyhow::Result<Self> {
        let pool = crate::storage::connect(&settings.database).await?;
        crate::storage::migrate(&pool).await?;
        if settings.demo {
            match crate::demo::seed(&pool, DEMO_SEED).await? {
                Some(d) => {
                    tracing::info!(hand = %d.hand, examples = d.examples, model_version = d.model_version, "demo hand stored and trained")
                }
                None => tracing::info!(
                    hand = crate::demo::DEMO_HAND,
                    "demo hand exists; left as it is"
                ),
            }
        }
        let listener = tokio::net::TcpListener::bind(settings.bind).await?;
        let state = AppState {
            pool,
            registry: Arc::new(Registry::default()),
            settings: Arc::new(settings),
            models: Arc::default(),
            hands: Arc::default(),
        };
        // A restarted server answers with the models it had.
        let mut conn = state.pool.acquire().await?;
        for (hand_id, row) in crate::storage::models::all_active(&mut conn).await? {
            let parsed = row
                .bundle
                .as_deref()
                .map(serde_json::from_str::<crate::training::ModelBundle>);
            match parsed {
                Some(Ok(bundle)) => state.activate(
                    hand_id,
                    &row.task,
                    ActiveModel {
                        version: row.version,
                        bundle,
                    },
                ),
                Some(Err(e)) => {
                    tracing::warn!(hand_id, version = row.version, error = %e, "stored model unreadable; skipped")
                }
                None => {}
            }
        }
        drop(conn);
        Ok(Self {
            listener,
            router: router(state),
        })
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.listener.local_addr().map(|a| a.port()).unwrap_or(0)
    }

    /// Serves until ctrl-c (or SIGTERM).
    ///
    /// # Errors
    /// When the server fails.
    pub async fn run_until_stopped(self) -> std::io::Result<()> {
        axum::serve(self.listener, self.router)
            .with_graceful_shutdown(shutdown())
            .await
    }
}

async fn shutdown() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        if let Ok(mut s) = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        {
            s.recv().await;
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! { _ = ctrl_c => {}, _ = term => {} }
}

//! The HTTP API (axum): routes, DTOs, problem+json errors. Converts DTOs to domain types and
//! back; the domain modules know nothing of HTTP.

pub mod demo;
pub mod dto;
pub mod error;
pub mod examples;
pub mod extract;
pub mod grasps;
pub mod hands;
pub mod models;
pub mod object;
pub mod server;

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
    /// the same (ids are never reused; the check is a second guard).
    ///
    /// # Errors
    /// The plugin's error when the stored parameters no longer build.
    pub fn hand_of(
        &self,
        row: &crate::storage::hands::HandRow,
    ) -> Result<Arc<dyn crate::hands::Hand>, crate::hands::HandError> {
        if let Some(hand) = self.cached_hand(row) {
            return Ok(hand);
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

    /// The cached hand of `row`, if it was built from the same plugin and parameters.
    fn cached_hand(
        &self,
        row: &crate::storage::hands::HandRow,
    ) -> Option<Arc<dyn crate::hands::Hand>> {
        let cache = self.hands.read().ok()?;
        let (plugin, params, hand) = cache.get(&row.id)?;
        (*plugin == row.plugin && *params == row.params).then(|| hand.clone())
    }

    /// [`AppState::hand_of`] that builds off the async threads (a URDF hand parses its
    /// description) when the hand is not cached yet.
    ///
    /// # Errors
    /// As [`AppState::hand_of`].
    pub async fn hand_of_blocking(
        &self,
        row: &crate::storage::hands::HandRow,
    ) -> Result<Arc<dyn crate::hands::Hand>, crate::hands::HandError> {
        if let Some(hand) = self.cached_hand(row) {
            return Ok(hand);
        }
        let (state, owned) = (self.clone(), row.clone());
        tokio::task::spawn_blocking(move || state.hand_of(&owned))
            .await
            .unwrap_or_else(|e| {
                Err(crate::hands::HandError::InvalidParam {
                    field: String::new(),
                    reason: format!("building the hand failed: {e}"),
                })
            })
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

    /// Makes `model` the active one of (hand, task), unless a newer version is active
    /// already: two trainings commit in order but may get here in the other.
    pub fn activate(&self, hand_id: i64, task: &str, model: ActiveModel) {
        if let Ok(mut m) = self.models.write() {
            let key = (hand_id, task.to_string());
            if m.get(&key).is_none_or(|old| old.version < model.version) {
                m.insert(key, Arc::new(model));
            }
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
    let mut document = documented_routes().split_for_parts().1;
    document_rejections(&mut document);
    document
}

/// Adds to every operation the answers that come from the layers and extractors rather than
/// its handler: 400 (a path or query parameter that does not parse; a body that is not
/// JSON), 413 and 415 (a body too large, not JSON), 414 (a URI over 8 KiB), 500 (the
/// database failed), 503 (the request timeout).
fn document_rejections(document: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::{ContentBuilder, Ref, RefOr, ResponseBuilder};
    let problem = |description: &str| {
        RefOr::T(
            ResponseBuilder::new()
                .description(description)
                .content(
                    "application/problem+json",
                    ContentBuilder::new()
                        .schema(Some(Ref::from_schema_name("Problem")))
                        .build(),
                )
                .build(),
        )
    };
    for item in document.paths.paths.values_mut() {
        let operations = [
            &mut item.get,
            &mut item.put,
            &mut item.post,
            &mut item.delete,
            &mut item.patch,
        ];
        for operation in operations.into_iter().flatten() {
            let params = operation.parameters.as_ref().is_some_and(|p| !p.is_empty());
            let body = operation.request_body.is_some();
            let database = operation.operation_id.as_deref() != Some("healthz");
            let json_body = operation.request_body.as_ref().is_some_and(|b| match b {
                RefOr::T(b) => b.content.len() == 1 && b.content.contains_key("application/json"),
                RefOr::Ref(_) => false,
            });
            let answers = &mut operation.responses.responses;
            let parameter = "a path or query parameter does not parse (`code` = `invalid_parameter`, the parameter named in `errors`)";
            match answers.get_mut("400") {
                Some(RefOr::T(r)) if params => {
                    r.description = format!("{}, or {parameter}", r.description);
                }
                Some(_) => {}
                None if params => {
                    let mut text = parameter.to_string();
                    text[..1].make_ascii_uppercase();
                    answers.insert("400".into(), problem(&text));
                }
                None if body => {
                    answers.insert("400".into(), problem("The body is not JSON"));
                }
                None => {}
            }
            if body {
                answers
                    .entry("413".into())
                    .or_insert_with(|| problem("The body is larger than the configured limit"));
            }
            if json_body {
                answers.entry("415".into()).or_insert_with(|| {
                    problem("The body is not declared `application/json` (`content-type`)")
                });
            }
            answers
                .entry("414".into())
                .or_insert_with(|| problem("The path and query are longer than 8 KiB"));
            if database {
                answers
                    .entry("500".into())
                    .or_insert_with(|| problem("The server failed (the database); see its log"));
            }
            answers.entry("503".into()).or_insert_with(|| {
                problem("The request took longer than the configured timeout, or the database does not answer")
            });
        }
    }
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
        .layer(axum::middleware::from_fn(stamp_arrival))
        .layer(axum::middleware::from_fn(limit_uri))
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

/// When a request arrived, stamped before the timeout layer starts its clock: blocking work
/// counts its deadline from here.
#[derive(Debug, Clone, Copy)]
pub struct Arrived(pub std::time::Instant);

async fn stamp_arrival(
    mut request: Request<axum::body::Body>,
    next: axum::middleware::Next,
) -> axum::response::Response {
    request
        .extensions_mut()
        .insert(Arrived(std::time::Instant::now()));
    next.run(request).await
}

/// Longest path and query a request may have, bytes; a longer one is answered 414.
pub const MAX_URI_BYTES: usize = 8 * 1024;

/// Answers 414 to a request whose path and query are longer than [`MAX_URI_BYTES`].
async fn limit_uri(
    request: Request<axum::body::Body>,
    next: axum::middleware::Next,
) -> axum::response::Response {
    use axum::response::IntoResponse;
    let len = request
        .uri()
        .path_and_query()
        .map_or(0, |p| p.as_str().len());
    if len > MAX_URI_BYTES {
        let mut e = ApiError::for_status(StatusCode::URI_TOO_LONG);
        e = e.with_detail(format!(
            "the path and query are {len} bytes, more than the limit of {MAX_URI_BYTES}"
        ));
        return e.into_response();
    }
    next.run(request).await
}

/// Error answers that our handlers did not make — a layer's (body limit, timeout), axum's
/// (405 with its `Allow` header), an extractor's — come with an empty or plain-text body:
/// give each the problem+json format, keeping the status and headers.
async fn problem_for_layer_errors(response: axum::response::Response) -> axum::response::Response {
    use axum::response::IntoResponse;
    let status = response.status();
    let is_problem = response
        .headers()
        .get(axum::http::header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(b"application/problem+json"));
    if is_problem || !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let (mut parts, _) = response.into_parts();
    let replacement = ApiError::for_status(status).into_response();
    parts.headers.remove(axum::http::header::CONTENT_LENGTH);
    for (name, value) in replacement.headers() {
        parts.headers.insert(name.clone(), value.clone());
    }
    let (_, body) = replacement.into_parts();
    axum::response::Response::from_parts(parts, body)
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
    header_timeout: std::time::Duration,
}

impl Application {
    /// Opens and migrates the database and binds the listener, with the built-in plugins.
    ///
    /// # Errors
    /// When the database cannot be opened or migrated, or the address cannot be bound.
    pub async fn build(settings: Settings) -> anyhow::Result<Self> {
        Self::build_with(settings, Registry::default()).await
    }

    /// [`Application::build`] with these plugins (the built-ins and one's own, say: see
    /// `docs/plugins.md`).
    ///
    /// # Errors
    /// When the database cannot be opened or migrated, or the address cannot be bound.
    pub async fn build_with(settings: Settings, registry: Registry) -> anyhow::Result<Self> {
        let pool = crate::storage::connect(&settings.database).await?;
        crate::storage::migrate(&pool).await?;
        if settings.demo {
            match demo::seed(&pool, DEMO_SEED).await? {
                Some(d) => {
                    tracing::info!(hand = %d.hand, examples = d.examples, model_version = d.model_version, "demo hand stored and trained")
                }
                None => tracing::info!(hand = demo::DEMO_HAND, "demo hand exists; left as it is"),
            }
        }
        let listener = tokio::net::TcpListener::bind(settings.bind).await?;
        let header_timeout = settings.header_timeout();
        let state = AppState {
            pool,
            registry: Arc::new(registry),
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
                .map(crate::training::ModelBundle::from_stored);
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
            header_timeout,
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
        server::serve(self.listener, self.router, self.header_timeout, shutdown()).await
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

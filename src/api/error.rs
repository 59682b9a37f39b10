//! One error type for the API, rendered as RFC 9457 `application/problem+json` with a stable
//! `code`. `IntoResponse` does no logging: the trace layer logs inside the request's span,
//! and 5xx bodies stay generic.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

/// A field that failed validation.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FieldError {
    /// JSON path, e.g. `object.contour[17][0]`.
    pub field: String,
    /// Why, e.g. `not a finite number`.
    pub reason: String,
}

/// An error response.
#[derive(Debug, Clone)]
pub struct ApiError {
    status: StatusCode,
    code: &'static str,
    title: &'static str,
    detail: String,
    errors: Vec<FieldError>,
    needed: Option<usize>,
}

/// The body of every error response (RFC 9457 `application/problem+json`).
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct Problem {
    /// A URI reference naming the problem type, `/problems/<code>`.
    #[serde(rename = "type")]
    pub kind: String,
    /// A short summary of the problem type.
    pub title: String,
    /// The HTTP status.
    pub status: u16,
    /// What went wrong in this request.
    pub detail: String,
    /// A stable machine-readable code: `validation_failed`, `malformed_json`,
    /// `invalid_parameter`, `unsupported_media_type`, `body_too_large`, `uri_too_long`,
    /// `headers_too_large`, `bad_request`, `not_found`, `method_not_allowed`, `timeout`,
    /// `conflict`, `too_few_examples`, `no_model`, `unavailable`, `internal`.
    pub code: String,
    /// For validation errors: each field that failed, and why.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldError>,
    /// For `too_few_examples`: how many good examples training needs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub needed: Option<usize>,
}

impl ApiError {
    fn new(
        status: StatusCode,
        code: &'static str,
        title: &'static str,
        detail: impl Into<String>,
    ) -> Self {
        Self {
            status,
            code,
            title,
            detail: detail.into(),
            errors: Vec::new(),
            needed: None,
        }
    }

    /// 422 `validation_failed`: a field of the body is out of range or inconsistent.
    pub fn validation(field: impl Into<String>, reason: impl Into<String>) -> Self {
        let (field, reason) = (field.into(), reason.into());
        let mut e = Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "validation_failed",
            "The request is invalid",
            format!("{field}: {reason}"),
        );
        e.errors.push(FieldError { field, reason });
        e
    }

    /// 400 `malformed_json`: the body is not JSON.
    pub fn malformed(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::BAD_REQUEST,
            "malformed_json",
            "The body is not valid JSON",
            detail,
        )
    }

    /// 400 `malformed_json` at a known place of the body: `errors` names it.
    pub fn malformed_at(field: impl Into<String>, reason: impl Into<String>) -> Self {
        let (field, reason) = (field.into(), reason.into());
        let mut e = Self::malformed(format!("{field}: {reason}"));
        e.errors.push(FieldError { field, reason });
        e
    }

    /// The same error about an item of a list: `prefix` (e.g. `[3]`) goes before each field
    /// name, and before the detail. An error that named no field now names the item.
    pub fn within(mut self, prefix: &str) -> Self {
        if self.errors.is_empty() {
            self.errors.push(FieldError {
                field: prefix.to_string(),
                reason: self.detail.clone(),
            });
            self.detail = format!("{prefix}: {}", self.detail);
            return self;
        }
        for e in &mut self.errors {
            e.field = if e.field.is_empty() || e.field == "body" {
                prefix.to_string()
            } else if e.field.starts_with('[') {
                format!("{prefix}{}", e.field)
            } else {
                format!("{prefix}.{}", e.field)
            };
        }
        self.detail = format!("{prefix}: {}", self.detail);
        self
    }

    /// 400 `invalid_parameter`: a path or query parameter does not parse; `errors` names it.
    pub fn bad_parameter(field: impl Into<String>, reason: impl Into<String>) -> Self {
        let (field, reason) = (field.into(), reason.into());
        let mut e = Self::new(
            StatusCode::BAD_REQUEST,
            "invalid_parameter",
            "A parameter is invalid",
            format!("{field}: {reason}"),
        );
        e.errors.push(FieldError { field, reason });
        e
    }

    /// An error response of `status` that our code did not make (a layer's or the HTTP
    /// codec's rejection, with an empty or plain-text body), in our format.
    pub fn for_status(status: StatusCode) -> Self {
        let (code, title, detail): (&'static str, &'static str, &str) = match status.as_u16() {
            400 => (
                "bad_request",
                "Bad request",
                "the request could not be read",
            ),
            404 => ("not_found", "Not found", "no such route"),
            405 => (
                "method_not_allowed",
                "Method not allowed",
                "the route does not take this method (see the Allow header)",
            ),
            408 => (
                "timeout",
                "Request timeout",
                "the request took too long to arrive",
            ),
            413 => (
                "body_too_large",
                "The body is too large",
                "the request body is larger than the configured limit",
            ),
            414 => (
                "uri_too_long",
                "URI too long",
                "the request's path and query are longer than the limit",
            ),
            431 => (
                "headers_too_large",
                "Request headers too large",
                "the request's headers are larger than the limit",
            ),
            503 => (
                "unavailable",
                "Service unavailable",
                "the request took longer than the configured timeout",
            ),
            s if s >= 500 => (
                "internal",
                "Internal error",
                "the server failed; see its log",
            ),
            _ => ("bad_request", "Bad request", "the request was refused"),
        };
        Self::new(status, code, title, detail)
    }

    /// The same error with another `detail`.
    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = detail.into();
        self
    }

    /// 415 `unsupported_media_type`.
    pub fn media_type(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            "Unsupported media type",
            detail,
        )
    }

    /// 413 `body_too_large`.
    pub fn too_large(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "body_too_large",
            "The body is too large",
            detail,
        )
    }

    /// 404 `not_found`.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not_found", "Not found", detail)
    }

    /// 409 `conflict`.
    pub fn conflict(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, "conflict", "Conflict", detail)
    }

    /// 422 `too_few_examples`: training needs more good examples; `needed` is in the body.
    pub fn too_few_examples(needed: usize, found: usize, task: &str) -> Self {
        let mut e = Self::validation(
            "task",
            format!(
                "training needs at least {needed} good examples for task '{task}', found {found}"
            ),
        );
        e.code = "too_few_examples";
        e.needed = Some(needed);
        e
    }

    /// 409 `no_model`: nothing trained for that hand and task.
    pub fn no_model(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, "no_model", "No trained model", detail)
    }

    /// 503 `unavailable`.
    pub fn unavailable(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "unavailable",
            "Service unavailable",
            detail,
        )
    }

    /// 500 `internal`: the cause goes to the log, not to the client.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        tracing::error!(%cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal error",
            "the server failed; see its log",
        )
    }

    /// The status.
    pub fn status(&self) -> StatusCode {
        self.status
    }
}

impl ApiError {
    /// The problem+json body.
    pub(crate) fn body(self) -> Vec<u8> {
        let body = Problem {
            kind: format!("/problems/{}", self.code),
            title: self.title.to_string(),
            status: self.status.as_u16(),
            detail: self.detail,
            code: self.code.to_string(),
            errors: self.errors,
            needed: self.needed,
        };
        serde_json::to_vec(&body).unwrap_or_default()
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status;
        let mut response = (status, self.body()).into_response();
        response.headers_mut().insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        response
    }
}

impl From<crate::storage::StorageError> for ApiError {
    fn from(e: crate::storage::StorageError) -> Self {
        match e {
            crate::storage::StorageError::Conflict { .. } => Self::conflict(e.to_string()),
            other => Self::internal(other),
        }
    }
}

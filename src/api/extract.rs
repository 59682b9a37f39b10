//! A JSON extractor whose rejections are [`ApiError`]s, so malformed bodies and wrong types
//! get the problem+json format and name the field.

use super::error::ApiError;
use axum::extract::rejection::PathRejection;
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::request::Parts;
use serde::de::DeserializeOwned;

/// `axum::Json` with problem+json rejections.
#[derive(Debug, Clone, Copy, Default)]
pub struct Json<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequest<S> for Json<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        if !json_content_type(req.headers()) {
            return Err(ApiError::media_type(
                "Expected request with `Content-Type: application/json`",
            ));
        }
        let bytes = axum::body::Bytes::from_request(req, state)
            .await
            .map_err(|r| {
                if r.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::too_large(r.body_text())
                } else {
                    ApiError::malformed(r.body_text())
                }
            })?;
        parse_json(&bytes).map(Self)
    }
}

/// Whether the request says its body is JSON: `application/json` or `application/…+json`,
/// parameters (`; charset=utf-8`) aside.
fn json_content_type(headers: &axum::http::HeaderMap) -> bool {
    let Some(value) = headers
        .get(axum::http::header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    let essence = value
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// Parses a JSON document as `T`, its errors naming serde's path (`object.contour[17][0]`,
/// tracked by `serde_path_to_error`): wrong types and missing fields 422, syntax errors 400
/// with the field where parsing stopped (none at the top level, nor for trailing
/// characters).
pub(crate) fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        // A path of unknown segments only (the root, or where serde_json looked for the next
        // key of the top-level object) names no field, as serde_path_to_error's own message.
        let known = e
            .path()
            .iter()
            .any(|s| !matches!(s, serde_path_to_error::Segment::Unknown));
        let path = known.then(|| e.path().to_string());
        let inner = e.into_inner();
        let reason = inner.to_string();
        match (inner.classify(), path) {
            (serde_json::error::Category::Data, Some(path)) => ApiError::validation(path, reason),
            (serde_json::error::Category::Data, None) => ApiError::validation("body", reason),
            (_, Some(path)) => ApiError::malformed_at(path, syntax_reason(&reason)),
            (_, None) => ApiError::malformed(syntax_reason(&reason)),
        }
    })?;
    de.end()
        .map_err(|e| ApiError::malformed(syntax_reason(&e.to_string())))?;
    Ok(value)
}

/// `axum::extract::Path` with problem+json rejections (400 `invalid_parameter` naming the
/// parameter). Deserialize path parameters into a struct, not a tuple, so that a value that
/// does not parse is named by its key.
#[derive(Debug, Clone, Copy, Default)]
pub struct Path<T>(pub T);

impl<T: DeserializeOwned + Send, S: Send + Sync> FromRequestParts<S> for Path<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, Self::Rejection> {
        match axum::extract::Path::<T>::from_request_parts(parts, state).await {
            Ok(axum::extract::Path(v)) => Ok(Self(v)),
            Err(rejection) => Err(path_rejection(&rejection)),
        }
    }
}

/// `axum::extract::Query` with problem+json rejections (400 `invalid_parameter` naming the
/// parameter).
#[derive(Debug, Clone, Copy, Default)]
pub struct Query<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequestParts<S> for Query<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, _state: &S) -> Result<Self, Self::Rejection> {
        let query = parts.uri.query().unwrap_or_default();
        let de = serde_urlencoded::Deserializer::new(form_urlencoded::parse(query.as_bytes()));
        serde_path_to_error::deserialize(de).map(Self).map_err(|e| {
            let field = match e.path().to_string() {
                p if p == "." => "query".to_string(),
                p => p,
            };
            ApiError::bad_parameter(field, e.into_inner().to_string())
        })
    }
}

fn path_rejection(rejection: &PathRejection) -> ApiError {
    use axum::extract::path::ErrorKind;
    let PathRejection::FailedToDeserializePathParams(e) = rejection else {
        // A route without the parameters its handler reads: the server's fault.
        return ApiError::internal(rejection.body_text());
    };
    let (field, reason) = match e.kind() {
        ErrorKind::ParseErrorAtKey {
            key,
            value,
            expected_type,
        } => (key.clone(), not_a(value, expected_type)),
        ErrorKind::ParseErrorAtIndex {
            index,
            value,
            expected_type,
        } => (format!("path[{index}]"), not_a(value, expected_type)),
        ErrorKind::ParseError {
            value,
            expected_type,
        } => ("path".into(), not_a(value, expected_type)),
        ErrorKind::InvalidUtf8InPathParam { key } => (key.clone(), "is not UTF-8".into()),
        ErrorKind::DeserializeError { key, message, .. } => (key.clone(), message.clone()),
        other => ("path".into(), other.to_string()),
    };
    ApiError::bad_parameter(field, reason)
}

/// What a value that did not parse as `expected` was, in words (`i64` → an integer).
fn not_a(value: &str, expected: &str) -> String {
    let kind = match expected {
        "i64" | "i32" | "u64" | "u32" | "usize" => "an integer in range",
        "f64" | "f32" => "a number",
        "bool" => "true or false",
        other => other,
    };
    let shown: String = value.chars().take(40).collect();
    format!("'{shown}' is not {kind}")
}

/// serde_json's syntax messages, with what they mean for a number.
fn syntax_reason(reason: &str) -> String {
    if reason.starts_with("expected value") {
        format!(
            "{reason} (a value is missing or is not JSON; NaN and Infinity are not JSON numbers)"
        )
    } else if reason.starts_with("number out of range") {
        format!("not a finite number: {reason}")
    } else {
        reason.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::parse_json;

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Body {
        task: String,
        inner: Option<std::collections::BTreeMap<String, u32>>,
    }

    #[test]
    fn a_syntax_error_at_the_top_level_names_no_field_and_one_inside_names_its_place() {
        // serde_path_to_error records an unknown segment while serde_json looks for the next
        // key of the top-level object: a trailing comma, a missing comma, a cut-off body.
        for body in [
            &br#"{"task": "x",}"#[..],
            br#"{"task": "x""#,
            br#"{"task": "x" "inner": {}}"#,
        ] {
            let e = parse_json::<Body>(body).unwrap_err();
            assert_eq!(e.status(), axum::http::StatusCode::BAD_REQUEST);
            assert!(format!("{e:?}").contains("errors: []"), "{e:?}");
        }
        let e = parse_json::<Body>(br#"{"task": "x", "inner": {"a": 1,}}"#).unwrap_err();
        assert!(format!("{e:?}").contains("field: \"inner"), "{e:?}");
        let e = parse_json::<Body>(br#"{"task": 3}"#).unwrap_err();
        assert_eq!(e.status(), axum::http::StatusCode::UNPROCESSABLE_ENTITY);
        assert!(format!("{e:?}").contains("field: \"task\""), "{e:?}");
    }
}

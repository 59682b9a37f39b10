//! A JSON extractor whose rejections are [`ApiError`]s, so malformed bodies and wrong types
//! get the problem+json format and name the field.

use super::error::ApiError;
use axum::extract::rejection::JsonRejection;
use axum::extract::{FromRequest, Request};
use serde::de::DeserializeOwned;

/// `axum::Json` with problem+json rejections.
#[derive(Debug, Clone, Copy, Default)]
pub struct Json<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> FromRequest<S> for Json<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        match axum::Json::<T>::from_request(req, state).await {
            Ok(axum::Json(v)) => Ok(Self(v)),
            Err(rejection) => Err(rejection_to_error(&rejection)),
        }
    }
}

/// serde's own messages, which contain ": " themselves (`invalid type: string "x", …`).
const SERDE_REASONS: [&str; 7] = [
    "invalid type",
    "invalid value",
    "invalid length",
    "unknown variant",
    "unknown field",
    "missing field",
    "duplicate field",
];

/// Splits axum's rejection text `"<prefix>: <path>: <reason>"` into the path (serde's, e.g.
/// `object.contour[17][0]`) and the reason; the path is `None` when serde had none. A path
/// may hold a space (a map key such as `joints.left finger`), a serde reason may not be
/// taken for a path.
fn path_and_reason<'t>(text: &'t str, after: &str) -> (Option<&'t str>, &'t str) {
    let detail = text.split_once(after).map_or(text, |(_, d)| d);
    match detail.split_once(": ") {
        Some((path, reason))
            if !path.is_empty()
                && (!path.contains(' ')
                    || ((path.contains('.') || path.contains('['))
                        && !SERDE_REASONS.iter().any(|r| path.starts_with(r)))) =>
        {
            (Some(path), reason)
        }
        _ => (None, detail),
    }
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

/// Maps axum's JSON rejections: wrong types and missing fields are 422 with the field named
/// (axum reports serde's path), syntax errors 400 (with the field where parsing stopped),
/// a wrong content type 415, an oversized body 413.
pub(crate) fn rejection_to_error(rejection: &JsonRejection) -> ApiError {
    let text = rejection.body_text();
    match rejection {
        JsonRejection::JsonDataError(_) => match path_and_reason(&text, "target type: ") {
            (Some(path), reason) => ApiError::validation(path, reason),
            (None, reason) => ApiError::validation("body", reason),
        },
        JsonRejection::JsonSyntaxError(_) => match path_and_reason(&text, "as JSON: ") {
            (Some(path), reason) => ApiError::malformed_at(path, syntax_reason(reason)),
            (None, reason) => ApiError::malformed(syntax_reason(reason)),
        },
        JsonRejection::MissingJsonContentType(_) => ApiError::media_type(text),
        JsonRejection::BytesRejection(_)
            if rejection.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE =>
        {
            ApiError::too_large(text)
        }
        _ => ApiError::malformed(text),
    }
}

#[cfg(test)]
mod tests {
    use super::path_and_reason;

    const AFTER: &str = "target type: ";

    #[test]
    fn serde_paths_are_split_from_their_reasons() {
        let at = |path: &str| {
            format!(
                "Failed to deserialize the JSON body into the target type: {path}invalid type: string \"x\", expected f64 at line 1 column 9"
            )
        };
        let text = at("object.contour[17][0]: ");
        assert_eq!(
            path_and_reason(&text, AFTER).0,
            Some("object.contour[17][0]")
        );
        let text = at("joints.left finger: ");
        assert_eq!(path_and_reason(&text, AFTER).0, Some("joints.left finger"));
        let text = at("");
        let (path, reason) = path_and_reason(&text, AFTER);
        assert_eq!(path, None);
        assert!(reason.starts_with("invalid type: string"), "{reason}");
    }
}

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

/// Maps axum's JSON rejections: wrong types and missing fields are 422 with the field named
/// (axum reports serde's path), syntax errors 400, a wrong content type 415, an oversized
/// body 413.
pub(crate) fn rejection_to_error(rejection: &JsonRejection) -> ApiError {
    let text = rejection.body_text();
    match rejection {
        JsonRejection::JsonDataError(_) => {
            let detail = text
                .split_once("target type: ")
                .map_or(text.as_str(), |(_, d)| d);
            match detail.split_once(": ") {
                Some((path, reason)) if !path.contains(' ') => ApiError::validation(path, reason),
                _ => ApiError::validation("body", detail),
            }
        }
        JsonRejection::JsonSyntaxError(_) => ApiError::malformed(text),
        JsonRejection::MissingJsonContentType(_) => ApiError::media_type(text),
        JsonRejection::BytesRejection(_)
            if rejection.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE =>
        {
            ApiError::too_large(text)
        }
        _ => ApiError::malformed(text),
    }
}

//! What several routes take: the object of a request (`ObjectDto`, a contour or a cloud)
//! and its checks, the task name's check, and the stored hand a route works on.

use super::AppState;
use super::error::ApiError;
use crate::geometry::CloudInput;
use crate::geometry::Object;
use crate::geometry::ObjectInput;
use crate::hands::Hand;
use crate::storage;
use crate::storage::HandRow;
use serde::Deserialize;
use serde::Serialize;
use std::sync::Arc;

/// An object as posted: a 2D contour, or a 3D point cloud (`points`, optional `normals`),
/// with an optional center of mass and name.
#[derive(Debug, Clone, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectDto {
    /// 2D: closed polygon `[[x, y], …]`, metres: at least 3 points, not self-intersecting.
    /// Give this or `points`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_items = 3)]
    pub contour: Option<Vec<[f64; 2]>>,
    /// 3D: points `[[x, y, z], …]` on the object's surface, metres (at least 10 distinct).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 3]>>,
    /// 3D: outward normals, one per point; when absent, estimated by PCA of the nearest
    /// neighbours and oriented consistently along the surface from its point farthest from
    /// the center of mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normals: Option<Vec<[f64; 3]>>,
    /// Center of mass (2 or 3 numbers, as the object); the area centroid of a contour or the
    /// centroid of a cloud when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass: Option<Vec<f64>>,
    /// 3D, a single view: where the camera was `[x, y, z]`, in the points' frame. Estimated
    /// normals then face it, as every point a camera sees does (a thin wall or two faces
    /// across a narrow gap cannot turn them inside out).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viewpoint: Option<[f64; 3]>,
    /// 3D: what the object stands on; no part of the hand may cross it.
    /// `{"plane": [nx, ny, nz, d]}` is the plane n · p + d = 0 with n towards the object;
    /// `"detect"` finds the dominant plane under the object in the points (RANSAC, points
    /// within 3 mm of it are the plane's) and removes its points. A support also bounds the
    /// hidden side mirrored from a single view.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<super::dto::SupportDto>,
    /// 3D: boxes no part of the hand may enter, each `[[min x, min y, min z], [max x, max y,
    /// max z]]` in the points' frame (at most 64).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(max_items = 64)]
    pub keep_out: Vec<[[f64; 3]; 2]>,
    /// A name for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
}

impl ObjectDto {
    /// The domain object, or the field (relative to the object) that makes it none.
    ///
    /// # Errors
    /// `(field, reason)` when both or neither of `contour` and `points` are given, `normals`
    /// come with a contour, or `center_of_mass` has the wrong length.
    pub fn object(&self) -> Result<Object, (String, String)> {
        let com = |dims: usize| -> Result<Option<Vec<f64>>, (String, String)> {
            match &self.center_of_mass {
                Some(c) if c.len() != dims => Err((
                    "center_of_mass".into(),
                    format!("{} numbers for a {dims}D object", c.len()),
                )),
                other => Ok(other.clone()),
            }
        };
        match (&self.contour, &self.points) {
            (Some(contour), None) => {
                if self.normals.is_some() {
                    return Err((
                        "normals".into(),
                        "normals go with points (a 3D cloud); a contour's are computed".into(),
                    ));
                }
                if self.viewpoint.is_some() {
                    return Err((
                        "viewpoint".into(),
                        "a viewpoint goes with points (a 3D single view)".into(),
                    ));
                }
                if self.support.is_some() {
                    return Err((
                        "support".into(),
                        "a support goes with points (a 3D object)".into(),
                    ));
                }
                if !self.keep_out.is_empty() {
                    return Err((
                        "keep_out".into(),
                        "keep-out boxes go with points (a 3D object)".into(),
                    ));
                }
                Ok(Object::Contour(ObjectInput {
                    contour: contour.clone(),
                    center_of_mass: com(2)?.map(|c| [c[0], c[1]]),
                }))
            }
            (None, Some(points)) => Ok(Object::Cloud(CloudInput {
                points: points.clone(),
                normals: self.normals.clone(),
                center_of_mass: com(3)?.map(|c| [c[0], c[1], c[2]]),
                viewpoint: self.viewpoint,
                support: self.support.map(Into::into),
                keep_out: self.keep_out.clone(),
            })),
            (Some(_), Some(_)) => Err((
                "points".into(),
                "give contour (2D) or points (3D), not both".into(),
            )),
            (None, None) => Err((
                "contour".into(),
                "an object needs contour (2D) or points (3D)".into(),
            )),
        }
    }

    /// Points given, of either kind.
    fn point_count(&self) -> (usize, &'static str) {
        match (&self.contour, &self.points) {
            (Some(c), _) => (c.len(), "contour"),
            (None, Some(p)) => (p.len(), "points"),
            (None, None) => (0, "contour"),
        }
    }
}

/// The object of a request, or a 422 naming its field under `prefix` (e.g. `object`).
pub(crate) fn object_of(dto: &ObjectDto, prefix: &str) -> Result<Object, ApiError> {
    dto.object()
        .map_err(|(field, reason)| ApiError::validation(format!("{prefix}.{field}"), reason))
}

/// Checks a task name (1 to 64 of `A–Z a–z 0–9 . _ -`).
pub(crate) fn check_task(field: &str, task: &str) -> Result<(), ApiError> {
    super::hands::check_identifier(field, task)
}

/// Checks an object's size against the configured limit.
pub(crate) fn check_points(
    state: &AppState,
    field: &str,
    object: &ObjectDto,
) -> Result<(), ApiError> {
    let limit = state.settings.max_points;
    let (count, kind) = object.point_count();
    if count > limit {
        return Err(ApiError::validation(
            format!("{field}.{kind}"),
            format!("{count} points is more than the limit of {limit}"),
        ));
    }
    Ok(())
}

/// The stored hand called `name` and the hand it builds, or 404.
pub(crate) async fn load_hand(
    state: &AppState,
    name: &str,
) -> Result<(HandRow, Arc<dyn Hand>), ApiError> {
    let mut conn = state.pool.acquire().await.map_err(ApiError::internal)?;
    let row = storage::hands::get(&mut conn, name)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no hand named '{name}'")))?;
    let hand = state
        .hand_of_blocking(&row)
        .await
        .map_err(|e| ApiError::internal(format!("stored hand '{name}' no longer builds: {e}")))?;
    Ok((row, hand))
}

/// 404 for a request whose hand was deleted while it was being served.
pub(crate) fn hand_gone() -> ApiError {
    ApiError::not_found("the hand was deleted while the request was being served")
}

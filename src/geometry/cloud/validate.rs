//! A cloud as the caller gives it, and its checks: coordinates, normals, the support
//! surface (given or detected by RANSAC) and keep-out boxes.

use super::MIN_CLOUD_POINTS;
use super::normals::plane_fit;
use crate::geometry::{GeometryError, Vec3};
use serde::{Deserialize, Serialize};

/// A 3D object as a caller gives it: points in metres, optional outward normals and center of
/// mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CloudInput {
    /// Points `[[x, y, z], …]` on the object's surface.
    pub points: Vec<[f64; 3]>,
    /// Outward normals, one per point; estimated when absent (PCA, oriented consistently
    /// along the surface from its point farthest from the center of mass).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normals: Option<Vec<[f64; 3]>>,
    /// Center of mass; the centroid of the points when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass: Option<[f64; 3]>,
    /// Where the camera was, for a single view: estimated normals turn towards it (every
    /// point a camera sees faces it), which a thin wall or two faces across a narrow gap
    /// cannot confuse.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viewpoint: Option<[f64; 3]>,
    /// What the object stands on: no part of the hand may cross it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub support: Option<Support>,
    /// Boxes no part of the hand may enter, each `[[min x, min y, min z], [max x, max y,
    /// max z]]` in the points' frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keep_out: Vec<[[f64; 3]; 2]>,
}

/// The surface a 3D object stands on: `{"plane": [nx, ny, nz, d]}` or `"detect"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Support {
    /// The plane `n · p + d = 0`, `[nx, ny, nz, d]`; its normal points to the free side,
    /// where the object is.
    Plane([f64; 4]),
    /// The dominant plane under the object in the cloud, found by RANSAC; its points are
    /// removed before planning.
    Detect,
}

/// A half-space the hand must stay in: `normal · p + offset ≥ 0` (unit normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal, towards the free side.
    pub normal: Vec3,
    /// Offset d.
    pub offset: f64,
}

impl Plane {
    /// Signed distance of `p` (positive on the free side).
    pub fn distance(&self, p: Vec3) -> f64 {
        self.normal.dot(p) + self.offset
    }

    /// Lowest signed distance over a box with center `c` and half extents `h` along the
    /// unit axes `axes`.
    pub fn box_distance(&self, c: Vec3, axes: [Vec3; 3], h: [f64; 3]) -> f64 {
        self.distance(c)
            - axes
                .iter()
                .zip(h)
                .map(|(a, h)| h * self.normal.dot(*a).abs())
                .sum::<f64>()
    }
}

/// Where the hand may not go: below the support plane, inside a keep-out box.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Obstacles {
    /// The support plane, when given or detected.
    pub support: Option<Plane>,
    /// Axis-aligned boxes, `(min, max)`.
    pub keep_out: Vec<(Vec3, Vec3)>,
}

impl Obstacles {
    /// Whether there is nothing to avoid.
    pub fn is_empty(&self) -> bool {
        self.support.is_none() && self.keep_out.is_empty()
    }

    /// Whether a point lies beyond the support plane or inside a keep-out box.
    pub fn hit_by_point(&self, p: Vec3) -> bool {
        self.hit_by_box(p, [Vec3::X, Vec3::Y, Vec3::Z], [0.0; 3])
    }

    /// Whether a box (center `c`, half extents `h` along the unit axes `axes`) crosses the
    /// support plane or overlaps a keep-out box (separating axes).
    pub fn hit_by_box(&self, c: Vec3, axes: [Vec3; 3], h: [f64; 3]) -> bool {
        if let Some(plane) = &self.support
            && plane.box_distance(c, axes, h) < 0.0
        {
            return true;
        }
        self.keep_out
            .iter()
            .any(|&(lo, hi)| boxes_overlap(c, axes, h, (lo + hi) * 0.5, (hi - lo) * 0.5))
    }
}

/// Separating-axis test of an oriented box against an axis-aligned one.
pub(super) fn boxes_overlap(c: Vec3, axes: [Vec3; 3], h: [f64; 3], c2: Vec3, h2: Vec3) -> bool {
    let world = [Vec3::X, Vec3::Y, Vec3::Z];
    let t = c2 - c;
    // No separating axis among the 15: the box's 3, the world's 3 and their 9 cross
    // products (a degenerate cross product separates nothing and is skipped).
    let separates = |l: Vec3| {
        let r1: f64 = axes.iter().zip(h).map(|(a, h)| h * a.dot(l).abs()).sum();
        let r2 = h2.x * l.x.abs() + h2.y * l.y.abs() + h2.z * l.z.abs();
        t.dot(l).abs() > r1 + r2
    };
    let crossed = axes.iter().flat_map(|&a| world.map(|w| a.cross(w)));
    !(axes.into_iter().chain(world).any(separates)
        || crossed
            .filter(|x| x.length_squared() > 1e-18)
            .any(|x| separates(x.normalize())))
}

pub(super) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> GeometryError {
    GeometryError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Most keep-out boxes a request may carry.
pub const MAX_KEEP_OUT: usize = 64;

/// The support plane (when given as one) and keep-out boxes of a request, validated.
pub(super) fn obstacles_of(object: &CloudInput) -> Result<Obstacles, GeometryError> {
    let support = match object.support {
        None | Some(Support::Detect) => None,
        Some(Support::Plane(p)) => {
            for (k, v) in p.iter().enumerate() {
                if !v.is_finite() || v.abs() > MAX_COORDINATE {
                    return Err(invalid(
                        format!("support.plane[{k}]"),
                        format!("must be a finite number within ±{MAX_COORDINATE}"),
                    ));
                }
            }
            let n = Vec3::new(p[0], p[1], p[2]);
            let len = n.length();
            if len.is_nan() || len <= 1e-9 {
                return Err(invalid(
                    "support.plane",
                    "[nx, ny, nz] is the plane's normal: it cannot be zero",
                ));
            }
            let plane = Plane {
                normal: n / len,
                offset: p[3] / len,
            };
            let c = object.points.iter().map(vec3).sum::<Vec3>() / object.points.len() as f64;
            if plane.distance(c) < 0.0 {
                return Err(invalid(
                    "support.plane",
                    "the points' centroid is below the plane: its normal [nx, ny, nz] must \
                     point towards the object",
                ));
            }
            Some(plane)
        }
    };
    if object.keep_out.len() > MAX_KEEP_OUT {
        return Err(invalid(
            "keep_out",
            format!("{} boxes; at most {MAX_KEEP_OUT}", object.keep_out.len()),
        ));
    }
    let mut keep_out = Vec::with_capacity(object.keep_out.len());
    for (i, [lo, hi]) in object.keep_out.iter().enumerate() {
        finite(&format!("keep_out[{i}]"), Some(0), lo, true)?;
        finite(&format!("keep_out[{i}]"), Some(1), hi, true)?;
        if lo.iter().zip(hi).any(|(a, b)| a > b) {
            return Err(invalid(
                format!("keep_out[{i}]"),
                "the first corner must be the lowest: [[min x, min y, min z], [max x, max y, max z]]",
            ));
        }
        keep_out.push((vec3(lo), vec3(hi)));
    }
    Ok(Obstacles { support, keep_out })
}

/// Points within this distance of a detected support plane are the plane's, metres.
pub const SUPPORT_INLIER: f64 = 0.003;

/// Random point triples RANSAC tries: a plane holding a fifth of the points is drawn with
/// probability 1 − (1 − 0.2³)^1000 > 0.9997 (a tenth: 0.63).
pub(super) const SUPPORT_TRIES: usize = 1000;

/// RANSAC: the plane that holds the most points while the rest (the object) lie on one
/// side of it, the camera's side when the viewpoint is known. Returns the plane, its normal
/// towards the object, and the indices of the points above it.
pub(super) fn detect_support(
    points: &[Vec3],
    viewpoint: Option<Vec3>,
) -> Result<(Plane, Vec<usize>), GeometryError> {
    let n = points.len();
    let mut rng = crate::rng::SplitMix64::new(0x5eed ^ n as u64);
    let mut best: Option<(usize, Plane)> = None;
    for _ in 0..SUPPORT_TRIES {
        let pick = |rng: &mut crate::rng::SplitMix64| points[rng.below(n)];
        let (a, b, c) = (pick(&mut rng), pick(&mut rng), pick(&mut rng));
        let normal = (b - a).cross(c - a);
        if normal.length() < 1e-12 {
            continue;
        }
        let normal = normal.normalize();
        let mut plane = Plane {
            normal,
            offset: -normal.dot(a),
        };
        let (mut on, mut above, mut below) = (0usize, 0usize, 0usize);
        for &p in points {
            let d = plane.distance(p);
            if d.abs() <= SUPPORT_INLIER {
                on += 1;
            } else if d > 0.0 {
                above += 1;
            } else {
                below += 1;
            }
        }
        if below > above {
            plane = Plane {
                normal: -plane.normal,
                offset: -plane.offset,
            };
            std::mem::swap(&mut above, &mut below);
        }
        // The object is on one side of what it stands on (a few strays aside), and so is
        // the camera that saw the table's top.
        let one_sided = above >= MIN_CLOUD_POINTS && below * 20 <= above;
        let camera_above = viewpoint.is_none_or(|v| plane.distance(v) > 0.0);
        if one_sided && camera_above && best.as_ref().is_none_or(|(k, _)| on > *k) {
            best = Some((on, plane));
        }
    }
    match best {
        Some((on, plane)) if on * 10 >= n => {
            let plane = refit_plane(points, plane);
            let keep = (0..n)
                .filter(|&i| plane.distance(points[i]) > SUPPORT_INLIER)
                .collect();
            Ok((plane, keep))
        }
        _ => Err(invalid(
            "support",
            "\"detect\" found no plane under the object: none holds 10 % of the points with \
             the rest on one side of it (give the plane as {\"plane\": [nx, ny, nz, d]})",
        )),
    }
}

/// The least-squares plane (PCA) of the points within [`SUPPORT_INLIER`] of `plane`, its
/// normal on the same side.
pub(super) fn refit_plane(points: &[Vec3], plane: Plane) -> Plane {
    let inliers: Vec<Vec3> = points
        .iter()
        .copied()
        .filter(|&p| plane.distance(p).abs() <= SUPPORT_INLIER)
        .collect();
    if inliers.len() < 3 {
        return plane;
    }
    let fit = plane_fit(inliers.into_iter());
    let (c, mut normal) = (fit.mean, fit.normal);
    if normal.dot(plane.normal) < 0.0 {
        normal = -normal;
    }
    // Inliers along a line leave the normal undetermined: keep RANSAC's then.
    if normal.dot(plane.normal) < 5f64.to_radians().cos() {
        return plane;
    }
    Plane {
        normal,
        offset: -normal.dot(c),
    }
}

pub(super) fn vec3(p: &[f64; 3]) -> Vec3 {
    Vec3::new(p[0], p[1], p[2])
}

/// Largest |coordinate| accepted, metres: far beyond any robot's reach, and small enough that
/// squared distances cannot overflow.
pub const MAX_COORDINATE: f64 = 1e6;

pub(super) fn finite(
    field: &str,
    i: Option<usize>,
    p: &[f64; 3],
    bound: bool,
) -> Result<(), GeometryError> {
    for (axis, v) in p.iter().enumerate() {
        let at = || match i {
            Some(i) => format!("{field}[{i}][{axis}]"),
            None => format!("{field}[{axis}]"),
        };
        if !v.is_finite() {
            return Err(invalid(at(), "not a finite number"));
        }
        if bound && v.abs() > MAX_COORDINATE {
            return Err(invalid(at(), format!("{v} is beyond ±{MAX_COORDINATE} m")));
        }
    }
    Ok(())
}

/// The caller's normals, checked (one per point, finite, not zero) and made unit length.
pub(super) fn given_normals(object: &CloudInput) -> Result<Option<Vec<Vec3>>, GeometryError> {
    Ok(match &object.normals {
        None => None,
        Some(ns) => {
            if ns.len() != object.points.len() {
                return Err(invalid(
                    "normals",
                    format!(
                        "{} normals for {} points: give one per point",
                        ns.len(),
                        object.points.len()
                    ),
                ));
            }
            let mut out = Vec::with_capacity(ns.len());
            for (i, n) in ns.iter().enumerate() {
                finite("normals", Some(i), n, false)?;
                // Scaled first, so that neither 1e200 nor 1e-200 over- or underflows.
                let v = vec3(n);
                let m = v.abs().max_element();
                if m == 0.0 {
                    return Err(invalid(
                        format!("normals[{i}]"),
                        "a zero vector has no direction",
                    ));
                }
                out.push((v / m).normalize());
            }
            Some(out)
        }
    })
}

//! 3D objects as point clouds: validation, voxel downsampling, normals by PCA of the k
//! nearest neighbours (kiddo), and the local and global features of DESIGN §1.1–1.2 in 3D.
//!
//! Conventions of the 3D features, beside the 2D ones:
//! - L, the length the convexity radii are fractions of, is 2R (the diameter of the ball
//!   around the center of mass that holds the cloud).
//! - The neighbourhood of scale s is the ball of radius `h_s = f_s · L`; its mean μ_s gives
//!   `conv_s = n_s · (p − μ_s) / h_s`, where `n_s` is the mean of the unit normals in the same
//!   ball (renormalised): the normal smoothed at that scale, also used by `α_{i,s}`.
//! - The reference point of a contact set is the mean of its contacts (the centroid of their
//!   hull for 2, 3 and 4 contacts in general position).

use super::features::{FeatureScratch, FeatureSettings, GlobalFeatures};
use super::quality::Quality;
use super::surface::Sampling;
use super::{GeometryError, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use serde::{Deserialize, Serialize};
use std::num::NonZeroUsize;
use std::sync::{Arc, OnceLock};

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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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
fn boxes_overlap(c: Vec3, axes: [Vec3; 3], h: [f64; 3], c2: Vec3, h2: Vec3) -> bool {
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

/// The least and greatest of `points` along `axis`.
fn extent(points: &[Vec3], axis: Vec3) -> (f64, f64) {
    points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p.dot(axis)), hi.max(p.dot(axis)))
        })
}

/// A single view's flat top ([`CloudSurface::symmetry_axis`]): seen points whose normal is
/// within this cosine of the support's (18°) near the highest one.
const TOP_COS: f64 = 0.95;

/// A flat top must hold at least this many seen points to place the axis.
const TOP_POINTS: usize = 20;

/// A flat top places the axis when it reaches across at least this share of the seen width
/// (a bottle's cap does not).
const TOP_SHARE: f64 = 0.6;

/// Fewer seen points than this keep the two candidates' choice rather than search the axis
/// ([`CloudSurface::symmetry_axis`]): too sparse a view says too little about where its
/// turned points fit.
const SEARCH_POINTS: usize = 100;

/// The normal lines of a single view's sides place a round object's axis
/// ([`normal_lines_axis`]) when they cross from directions spread at least this much: the
/// smaller eigenvalue of their 2 × 2 normal matrix over the larger (1 for directions all
/// round, 0.22 for a quarter turn of them, 0 for one face's).
const LINES_COND: f64 = 0.3;

/// A view's sides are round about an axis when, in the slices of [`ROUND_SLICE`] of height,
/// their distances from it deviate from each slice's median by at most this share of it (each
/// slice's median deviation, averaged over the slices weighted by their points).
const ROUND_SPREAD: f64 = 0.04;

/// On a view with a flat top (or of fewer than [`SEARCH_POINTS`] points, or from straight
/// above) whose sides do not place the axis ([`normal_lines_axis`]), the half-width guess of
/// the axis (behind the near flank) replaces the middle of the extents only when its turned
/// points' cost is under this share of theirs ([`CloudSurface::symmetry_axis`]).
const ROUND_MARGIN: f64 = 0.9;

/// The height of the slices [`ROUND_SPREAD`] is measured in, metres.
const ROUND_SLICE: f64 = 0.005;

/// Where the horizontal lines along a view's side normals cross, in the least-squares sense
/// with Tukey's biweight (six rounds, the cut at four median residuals): on a surface of
/// revolution about a vertical axis every such line passes through the axis, so a seen
/// half-turn of a bowl or a bottle places it where the middle of the extents and the search
/// along the line of sight miss it by 2–3 mm (the far flank is a grazing silhouette). Only
/// points whose normal is within 25° of horizontal and, with a `viewpoint`, faces the camera
/// (cosine ≥ 0.2: a grazing point's normal leans); `None` unless the lines' directions spread
/// ([`LINES_COND`]) and the sides are round about the crossing ([`ROUND_SPREAD`]) — a box's,
/// an oval twice as long as wide or a lemon lying are not (a less oval section may pass).
/// Returns the crossing at `c`'s height.
fn normal_lines_axis(
    points: &[Vec3],
    normals: &[Vec3],
    up: Vec3,
    c: Vec3,
    viewpoint: Option<Vec3>,
) -> Option<Vec3> {
    let e1 = up.any_orthonormal_vector();
    let e2 = up.cross(e1);
    // (the point across the support, its height, the normal's horizontal direction)
    let lines: Vec<([f64; 2], f64, [f64; 2])> = points
        .iter()
        .zip(normals)
        .filter_map(|(&p, &n)| {
            let d = [n.dot(e1), n.dot(e2)];
            let h = d[0].hypot(d[1]);
            let facing = viewpoint.is_none_or(|v| n.dot((v - p).normalize_or_zero()) >= 0.2);
            (h >= 25f64.to_radians().cos() && facing)
                .then(|| ([p.dot(e1), p.dot(e2)], p.dot(up), [d[0] / h, d[1] / h]))
        })
        .collect();
    if lines.len() < 20 {
        return None;
    }
    let distance = |a: [f64; 2], (p, _, d): &([f64; 2], f64, [f64; 2])| {
        let v = [a[0] - p[0], a[1] - p[1]];
        (v[0] * d[1] - v[1] * d[0]).abs()
    };
    let mut weights = vec![1.0; lines.len()];
    let mut out = None;
    for round in 0..6 {
        let (mut m, mut b) = ([[0.0f64; 2]; 2], [0.0f64; 2]);
        for ((p, _, d), &w) in lines.iter().zip(&weights) {
            // Distance to the line: the projection across its direction.
            let across = [
                [1.0 - d[0] * d[0], -d[0] * d[1]],
                [-d[0] * d[1], 1.0 - d[1] * d[1]],
            ];
            for r in 0..2 {
                m[r][0] += w * across[r][0];
                m[r][1] += w * across[r][1];
                b[r] += w * (across[r][0] * p[0] + across[r][1] * p[1]);
            }
        }
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let trace = m[0][0] + m[1][1];
        if det <= 1e-12 * trace * trace {
            return None;
        }
        let root = ((m[0][0] - m[1][1]).powi(2) + 4.0 * m[0][1] * m[0][1]).sqrt();
        let a = [
            (b[0] * m[1][1] - b[1] * m[0][1]) / det,
            (m[0][0] * b[1] - m[1][0] * b[0]) / det,
        ];
        out = Some((a, (trace - root) / (trace + root)));
        if round == 5 {
            break;
        }
        let r: Vec<f64> = lines.iter().map(|l| distance(a, l)).collect();
        let mut sorted = r.clone();
        sorted.sort_by(f64::total_cmp);
        let cut = 4.0 * sorted[sorted.len() / 2].max(1e-6);
        for (w, r) in weights.iter_mut().zip(&r) {
            let u = r / cut;
            *w = if u < 1.0 { (1.0 - u * u).powi(2) } else { 0.0 };
        }
    }
    let (a, cond) = out?;
    if cond < LINES_COND {
        return None;
    }
    let slice_of = |h: f64| (h / ROUND_SLICE).floor() as i64;
    let mut slices: std::collections::BTreeMap<i64, Vec<f64>> = Default::default();
    for (p, h, _) in &lines {
        let r = (p[0] - a[0]).hypot(p[1] - a[1]);
        slices.entry(slice_of(*h)).or_default().push(r);
    }
    let (mut spread, mut counted) = (0.0, 0usize);
    for mut r in slices.into_values().filter(|r| r.len() >= 8) {
        r.sort_by(f64::total_cmp);
        let median = r[r.len() / 2];
        let mut off: Vec<f64> = r
            .iter()
            .map(|x| (x - median).abs() / median.max(1e-9))
            .collect();
        off.sort_by(f64::total_cmp);
        spread += off[off.len() / 2] * r.len() as f64;
        counted += r.len();
    }
    (counted > 0 && spread <= ROUND_SPREAD * counted as f64)
        .then(|| e1 * a[0] + e2 * a[1] + up * c.dot(up))
}

/// A cloud whose outward unit normals average to at least this length is one-sided (a
/// single view; see [`CloudSurface::is_one_sided`]).
pub const ONE_SIDED_MEAN_NORMAL: f64 = 0.3;

/// Fewest distinct points a cloud must have.
pub const MIN_CLOUD_POINTS: usize = 10;
/// The most cells a wall hung under a view's rim reaches down (`CloudSurface::hanging_sides`):
/// 256 cells of two spacings, half a metre at 1 mm.
const MAX_WALL_CELLS: usize = 256;
/// Neighbours of the PCA normal estimate (the point itself included).
const NORMAL_NEIGHBOURS: usize = 16;
/// Under [`Sampling::Auto`], a cloud keeps at most this many times `max` points.
const AUTO_CLOUD_FACTOR: usize = 4;

/// A point cloud ready for features and queries.
#[derive(Debug, Clone)]
pub struct CloudSurface {
    pub(crate) points: Vec<Vec3>,
    pub(crate) center_of_mass: Vec3,
    pub(crate) radius: f64,
    pub(crate) settings: FeatureSettings,
    /// `normals[0]`: per point (given or PCA); `normals[1 + s]`: smoothed at scale s.
    pub(crate) normals: Vec<Vec<Vec3>>,
    /// Mean of the ball of scale s around each point.
    means: Vec<Vec<Vec3>>,
    /// For each surface point, the caller's point nearest to it.
    source: Vec<usize>,
    /// Where the hand may not go.
    obstacles: Obstacles,
    /// Whether the center of mass was estimated from a single view on its support (see
    /// [`CloudSurface::estimated_center`]) rather than given or the centroid.
    center_estimated: bool,
    /// For each caller's point, the surface point it went into.
    of_source: Vec<usize>,
    /// Points `0..observed` are the caller's (thinned); the rest are the hidden side,
    /// mirrored (see [`CloudSurface::new`]).
    observed: usize,
    tree: Arc<ImmutableKdTree<f64, 3>>,
    /// Every point's neighbours within the first radius [`CloudSurface::near_point`] was
    /// asked for, built on that first call.
    near: OnceLock<Option<Neighbourhoods>>,
    /// Each point's [`CloudSurface::normal_spread`], computed on first use (step 4 asks for
    /// the same few dozen points' spreads for thousands of sets).
    spreads: OnceLock<Vec<OnceLock<f64>>>,
    /// The points by cell of a coarse grid ([`CloudSurface::cells`]), built on first use.
    cells: OnceLock<Cells>,
    /// The same of the caller's points ([`CloudSurface::body_cells`]).
    body_cells: OnceLock<Cells>,
    /// The caller's points before thinning (a detected support's removed), each with the
    /// surface point it went into: what the hand's body is tested against.
    unthinned: Option<(Vec<Vec3>, Vec<u32>)>,
}

/// The points of a cloud grouped by the cells of a grid [`CELLS_PER_RADIUS`] cells to its
/// radius, each cell with a ball holding its points: a test over a region (the hand's body
/// for one grasp) first asks which balls may meet it, then tests only their points.
#[derive(Debug, Clone)]
pub struct Cells {
    /// Each cell's ball: its center and radius.
    pub balls: Vec<(Vec3, f64)>,
    /// Cell c's points are `items[offsets[c]..offsets[c + 1]]`.
    offsets: Vec<usize>,
    items: Vec<u32>,
    /// The points.
    points: Vec<Vec3>,
    /// For each point, the surface point whose normal it takes (`None`: the points are the
    /// surface's own, in order).
    surface: Option<Vec<u32>>,
}

/// Cells of [`Cells`] per cloud radius.
pub const CELLS_PER_RADIUS: f64 = 5.0;

impl Cells {
    fn new(points: Vec<Vec3>, surface: Option<Vec<u32>>, radius: f64) -> Self {
        let edge = (radius / CELLS_PER_RADIUS).max(1e-6);
        let key = |p: Vec3| (p / edge).floor().as_i64vec3().to_array();
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        order.sort_by_cached_key(|&k| key(points[k as usize]));
        let (mut balls, mut offsets) = (Vec::new(), vec![0]);
        let mut start = 0;
        while start < order.len() {
            let cell = key(points[order[start] as usize]);
            let end = start
                + order[start..]
                    .iter()
                    .take_while(|&&k| key(points[k as usize]) == cell)
                    .count();
            let center = (Vec3::new(cell[0] as f64, cell[1] as f64, cell[2] as f64)
                + Vec3::splat(0.5))
                * edge;
            let reach = order[start..end]
                .iter()
                .map(|&k| (points[k as usize] - center).length())
                .fold(0.0, f64::max);
            // A hair wider than its points, so that a test of the ball errs only outwards.
            balls.push((center, reach * (1.0 + 1e-9) + 1e-12));
            offsets.push(end);
            start = end;
        }
        Self {
            balls,
            offsets,
            items: order,
            points,
            surface,
        }
    }

    /// The points of cell `c`: each with the surface point whose normal it takes.
    pub fn points(&self, c: usize) -> impl Iterator<Item = (Vec3, usize)> + '_ {
        self.items[self.offsets[c]..self.offsets[c + 1]]
            .iter()
            .map(|&k| {
                let k = k as usize;
                (
                    self.points[k],
                    self.surface.as_ref().map_or(k, |s| s[k] as usize),
                )
            })
    }
}

/// Most points a surface tables the neighbours of (see [`CloudSurface::near_point`]).
pub const NEAR_TABLE_POINTS: usize = 20_000;

/// The points within `radius` of each point, in one flat table.
#[derive(Debug, Clone)]
struct Neighbourhoods {
    radius: f64,
    /// Point i's neighbours are `items[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<usize>,
    items: Vec<u32>,
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> GeometryError {
    GeometryError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Most keep-out boxes a request may carry.
pub const MAX_KEEP_OUT: usize = 64;

/// The support plane (when given as one) and keep-out boxes of a request, validated.
fn obstacles_of(object: &CloudInput) -> Result<Obstacles, GeometryError> {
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
const SUPPORT_TRIES: usize = 1000;

/// RANSAC: the plane that holds the most points while the rest (the object) lie on one
/// side of it, the camera's side when the viewpoint is known. Returns the plane, its normal
/// towards the object, and the indices of the points above it.
fn detect_support(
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
fn refit_plane(points: &[Vec3], plane: Plane) -> Plane {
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

fn vec3(p: &[f64; 3]) -> Vec3 {
    Vec3::new(p[0], p[1], p[2])
}

/// Largest |coordinate| accepted, metres: far beyond any robot's reach, and small enough that
/// squared distances cannot overflow.
pub const MAX_COORDINATE: f64 = 1e6;

fn finite(field: &str, i: Option<usize>, p: &[f64; 3], bound: bool) -> Result<(), GeometryError> {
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

impl CloudSurface {
    /// Validates `object` and builds its surface.
    ///
    /// With `complete`, a one-sided cloud (a single view: the mean of its outward unit
    /// normals is at least [`ONE_SIDED_MEAN_NORMAL`] long) whose caller gave the center of
    /// mass gets its hidden side by symmetry, as in Bohg et al., "Mind the gap" (ICRA 2011):
    /// on a support, by half a turn about the vertical through the center (each point keeps
    /// its height: a bowl, a bottle or a pan, not symmetric top to bottom, mirrors onto
    /// itself); without one, by the point reflection through the center (p with normal n
    /// adds 2c − p with normal −n) — unless a seen point lies within two point spacings of
    /// it or the camera would have seen it (outside the silhouette or in front of the seen
    /// points, see `CloudSurface::camera_test`). On a support, in a view from a `viewpoint`,
    /// what is still missing then hangs from the rim of the seen footprint down to it
    /// (`CloudSurface::hanging_sides`).
    /// The box, cylinder, sphere, ellipsoid and torus are exactly symmetric so; for others
    /// the hidden side is a guess, and the plan marks the contacts it puts there
    /// (`observed: false`). Without the center the
    /// points' centroid would lie in front of the hidden side, so nothing is mirrored —
    /// unless the cloud has a `viewpoint` and a support (given or detected): then the
    /// center is estimated from the view on its support ([`CloudSurface::estimated_center`])
    /// and the hidden side mirrored through it.
    ///
    /// # Errors
    /// [`GeometryError`] naming the field (`points[3][1]`, `normals[7]`, `center_of_mass[0]`).
    pub fn new(
        object: &CloudInput,
        sampling: &Sampling,
        settings: &FeatureSettings,
        complete: bool,
    ) -> Result<Self, GeometryError> {
        settings
            .check()
            .map_err(|reason| invalid("features", reason))?;
        sampling
            .check()
            .map_err(|reason| invalid("sampling", reason))?;
        for (i, p) in object.points.iter().enumerate() {
            finite("points", Some(i), p, true)?;
        }
        let mut distinct = distinct_count(object.points.iter().copied());
        if distinct < MIN_CLOUD_POINTS {
            return Err(invalid(
                "points",
                format!(
                    "a cloud needs at least {MIN_CLOUD_POINTS} distinct points, got {distinct}"
                ),
            ));
        }
        let given_normals = match &object.normals {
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
        };
        if let Some(c) = &object.center_of_mass {
            finite("center_of_mass", None, c, true)?;
        }
        if let Some(v) = &object.viewpoint {
            finite("viewpoint", None, v, true)?;
        }
        let mut input: Vec<Vec3> = object.points.iter().map(vec3).collect();
        let mut given_normals = given_normals;
        let mut obstacles = obstacles_of(object)?;
        // The caller's index of each point kept (all but a detected support's).
        let mut kept: Option<Vec<usize>> = None;
        if object.support == Some(Support::Detect) {
            let (plane, keep) = detect_support(&input, object.viewpoint.as_ref().map(vec3))?;
            obstacles.support = Some(plane);
            input = keep.iter().map(|&i| input[i]).collect();
            distinct = distinct_count(input.iter().map(|p| p.to_array()));
            if distinct < MIN_CLOUD_POINTS {
                return Err(invalid(
                    "support",
                    format!(
                        "{distinct} distinct points are left above the detected support; a \
                         cloud needs at least {MIN_CLOUD_POINTS}"
                    ),
                ));
            }
            given_normals = given_normals.map(|n| keep.iter().map(|&i| n[i]).collect());
            kept = Some(keep);
        }
        let voxel = match *sampling {
            Sampling::Spacing(s) => Some(s),
            Sampling::Count(n) => (input.len() > n).then(|| voxel_for(&input, n)),
            Sampling::Auto { max, .. } => {
                let cap = max.saturating_mul(AUTO_CLOUD_FACTOR);
                (input.len() > cap).then(|| voxel_for(&input, cap))
            }
        };
        let (points, normals0, source, of_source) = match voxel {
            Some(v) => {
                let lo = bounds(&input).0;
                if settings.sheets && object.viewpoint.is_none() {
                    let keys = layered_voxel_keys(&input, lo, v);
                    group(&input, given_normals.as_deref(), &keys)
                } else {
                    let keys: Vec<[i64; 3]> = input.iter().map(|&p| voxel_key(p - lo, v)).collect();
                    group(&input, given_normals.as_deref(), &keys)
                }
            }
            // Exact duplicates become one point (PCA cannot tell a direction from copies).
            None if distinct < input.len() => {
                let keys: Vec<[u64; 3]> = input.iter().map(|p| exact_key(p.to_array())).collect();
                group(&input, given_normals.as_deref(), &keys)
            }
            None => (
                input.clone(),
                given_normals,
                (0..input.len()).collect(),
                (0..input.len()).collect(),
            ),
        };
        // Thinned, the voxels' means lie up to half a voxel from the points they stand for:
        // the hand's body is tested against the caller's points.
        let unthinned = voxel
            .is_some()
            .then(|| (input, of_source.iter().map(|&k| k as u32).collect()));
        let (source, of_source) = match kept {
            None => (source, of_source),
            Some(keep) => {
                let mut all = vec![usize::MAX; object.points.len()];
                for (k, &i) in keep.iter().enumerate() {
                    all[i] = of_source[k];
                }
                (source.iter().map(|&k| keep[k]).collect(), all)
            }
        };
        if points.len() < MIN_CLOUD_POINTS {
            return Err(invalid(
                "points",
                format!(
                    "thinning on a voxel grid left {} points (a cloud needs at least \
                     {MIN_CLOUD_POINTS}): are a few stray points far from the object?",
                    points.len()
                ),
            ));
        }
        let center_of_mass = match &object.center_of_mass {
            Some(c) => vec3(c),
            None => points.iter().copied().sum::<Vec3>() / points.len() as f64,
        };
        let radius = points
            .iter()
            .map(|p| (*p - center_of_mass).length())
            .fold(0.0, f64::max);
        let coords: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let tree = Arc::new(
            ImmutableKdTree::new_from_slice(&coords)
                .map_err(|e| invalid("points", format!("cannot index the cloud: {e:?}")))?,
        );
        let mut surface = Self {
            points,
            center_of_mass,
            radius,
            settings: settings.clone(),
            normals: Vec::new(),
            means: Vec::new(),
            source,
            of_source,
            observed: 0,
            tree,
            near: OnceLock::new(),
            spreads: OnceLock::new(),
            cells: OnceLock::new(),
            body_cells: OnceLock::new(),
            obstacles,
            center_estimated: false,
            unthinned,
        };
        surface.observed = surface.points.len();
        let base = match normals0 {
            Some(n) => n,
            None => {
                // One camera sees one face of a wall: sheets are looked for in clouds
                // without a viewpoint (merged views, scans).
                let mut n = surface.pca_normals(settings.sheets && object.viewpoint.is_none());
                if let Some(v) = &object.viewpoint {
                    let v = vec3(v);
                    for (n, &p) in n.iter_mut().zip(&surface.points) {
                        if n.dot(v - p) < 0.0 {
                            *n = -*n;
                        }
                    }
                }
                n
            }
        };
        surface.normals.push(base);
        if complete && object.center_of_mass.is_none() && surface.is_one_sided() {
            let viewpoint = object.viewpoint.as_ref().map(vec3);
            if let (Some(plane), Some(v)) = (surface.obstacles.support, viewpoint)
                && let Some(c) = surface.estimated_center(plane, v)
            {
                surface.center_of_mass = c;
                surface.center_estimated = true;
                surface.radius = surface
                    .points
                    .iter()
                    .map(|p| (*p - c).length())
                    .fold(0.0, f64::max);
            }
        }
        if complete && (object.center_of_mass.is_some() || surface.center_estimated) {
            surface.mirror_hidden_side(object.viewpoint.as_ref().map(vec3))?;
        }
        let l = surface.length_scale();
        let radii: Vec<f64> = settings.scales.iter().map(|f| f * l).collect();
        for (means, smoothed) in surface.ball_means(&radii) {
            surface.means.push(means);
            surface.normals.push(smoothed);
        }
        Ok(surface)
    }

    /// Number of points z.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points (never true for a valid surface).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Points the caller's cloud gave (after thinning): `0..observed_len()`; the others
    /// were mirrored onto the hidden side.
    pub fn observed_len(&self) -> usize {
        self.observed
    }

    /// Whether the center of mass was estimated from a single view standing on its support.
    pub fn is_center_estimated(&self) -> bool {
        self.center_estimated
    }

    /// For a single view of an object standing on `plane`, seen from `viewpoint`, where its
    /// center probably is: halfway up from the plane to the highest seen point, and across
    /// the plane at the middle of the seen points' extents along and across the camera's
    /// horizontal line of sight. A camera above the table sees the
    /// object's top and both its flanks, so those extents reach nearly across the object;
    /// the points' centroid, which lies on the seen side, would put the mirrored hidden side
    /// inside the seen one. `None` when no point is above the plane.
    fn estimated_center(&self, plane: Plane, viewpoint: Vec3) -> Option<Vec3> {
        let seen = &self.points[..self.observed];
        let up = plane.normal;
        let top = seen
            .iter()
            .map(|&p| plane.distance(p))
            .fold(f64::NEG_INFINITY, f64::max);
        if top.is_nan() || top <= 0.0 {
            return None;
        }
        let flat = |p: Vec3| p - up * plane.distance(p);
        let centroid = seen.iter().copied().sum::<Vec3>() / seen.len() as f64;
        let sight = flat(centroid) - flat(viewpoint);
        // Looking straight down: any horizontal pair of axes.
        let along = if sight.length() > 1e-9 {
            sight.normalize()
        } else {
            up.any_orthonormal_vector()
        };
        let across = up.cross(along);
        // The extremes, not percentiles: a box seen across a corner reaches its far corner
        // with a few points only.
        let middle = |axis: Vec3| {
            let (lo, hi) = extent(seen, axis);
            (lo + hi) / 2.0
        };
        let base = flat(centroid);
        let horizontal = along * (middle(along) - base.dot(along))
            + across * (middle(across) - base.dot(across));
        Some(base + horizontal + up * (top / 2.0))
    }

    /// Whether point `i` was seen rather than mirrored.
    pub fn is_observed(&self, i: usize) -> bool {
        i < self.observed
    }

    /// Whether the seen points lie on one side: the mean of their outward unit normals is
    /// at least [`ONE_SIDED_MEAN_NORMAL`] long (a closed surface sampled evenly gives 0, a
    /// hemisphere 0.5, a box seen across a corner about 0.58).
    pub fn is_one_sided(&self) -> bool {
        let seen = &self.normals[0][..self.observed];
        let mean = seen.iter().copied().sum::<Vec3>() / seen.len().max(1) as f64;
        mean.length() >= ONE_SIDED_MEAN_NORMAL
    }

    /// Adds the hidden side of a one-sided cloud by symmetry (see [`CloudSurface::new`]), and
    /// for a view from a `viewpoint` on a support the walls [`CloudSurface::hanging_sides`]
    /// finds; a cloud that is not
    /// one-sided is left alone. `viewpoint`: the camera, for the free-space test.
    fn mirror_hidden_side(&mut self, viewpoint: Option<Vec3>) -> Result<(), GeometryError> {
        if !self.is_one_sided() {
            return Ok(());
        }
        let c = self.center_of_mass;
        let z = self.points.len();
        // The median distance to the nearest other point, over at most 512 points.
        let step = (z / 512).max(1);
        let mut gaps: Vec<f64> = (0..z)
            .step_by(step)
            .filter_map(|i| {
                let near = self.nearest(self.points[i], 2);
                near.into_iter()
                    .find(|&j| j != i)
                    .map(|j| (self.points[j] - self.points[i]).length())
            })
            .collect();
        gaps.sort_by(f64::total_cmp);
        let spacing = gaps.get(gaps.len() / 2).copied().unwrap_or(0.0);
        let clear = 2.0 * spacing;
        let seen_by_camera = self.camera_test(clear, viewpoint);
        // On a support, half a turn about a vertical axis (heights kept) found near the
        // center; without one, the point reflection through the center.
        let up = self.obstacles.support.map(|plane| plane.normal);
        let turn = |d: Vec3| match up {
            Some(u) => 2.0 * d.dot(u) * u - d,
            None => -d,
        };
        let axis = match up {
            Some(u) if self.center_estimated => {
                self.symmetry_axis(c, u, viewpoint, clear, &seen_by_camera)
            }
            _ => c,
        };
        let hidden: Vec<(usize, Vec3)> = (0..z)
            .filter_map(|i| {
                // (The half turn keeps heights: nothing goes through the support.)
                let q = axis + turn(self.points[i] - axis);
                let free = self.nearest_distance(q) > clear;
                (free && !seen_by_camera(q)).then_some((i, q))
            })
            .collect();
        let mut added: Vec<(usize, Vec3, Vec3)> = hidden
            .into_iter()
            .map(|(i, q)| (i, q, turn(self.normals[0][i])))
            .collect();
        // Walls only for a camera's view: a scan lying on its support (all but its bottom
        // seen) is one-sided too, and its sides were seen.
        if let (Some(plane), Some(_)) = (self.obstacles.support, viewpoint) {
            let mirrored: Vec<Vec3> = added.iter().map(|&(_, q, _)| q).collect();
            added.extend(self.hanging_sides(plane, spacing, clear, &mirrored, &seen_by_camera));
        }
        drop(seen_by_camera);
        // An estimated center lies on the axis found.
        if self.center_estimated {
            self.center_of_mass = axis;
        }
        let c = self.center_of_mass;
        let count = added.len();
        for (i, q, n) in added {
            self.points.push(q);
            self.normals[0].push(n);
            self.source.push(self.source[i]);
        }
        // From the center as it now is (an estimated one moved to the axis), points added
        // or not.
        self.radius = self
            .points
            .iter()
            .map(|p| (*p - c).length())
            .fold(0.0, f64::max);
        if count == 0 {
            return Ok(());
        }
        let coords: Vec<[f64; 3]> = self.points.iter().map(|p| [p.x, p.y, p.z]).collect();
        self.tree = Arc::new(
            ImmutableKdTree::new_from_slice(&coords)
                .map_err(|e| invalid("points", format!("cannot index the cloud: {e:?}")))?,
        );
        // Tables of the points before the mirror are stale now (none is built before it
        // today: the jaw asks for neighbours at plan time).
        self.near = OnceLock::new();
        self.spreads = OnceLock::new();
        self.cells = OnceLock::new();
        self.body_cells = OnceLock::new();
        Ok(())
    }

    /// The table as a bound, for the hidden sides a single view on its support keeps after
    /// the mirror: under each seen point on the rim of the seen points' footprint on the
    /// support (looked at from above, a point whose neighbours within three spacings leave
    /// more than 120° of directions empty), a vertical wall down to the support (not below
    /// the lowest seen point, at most [`MAX_WALL_CELLS`] cells), facing out
    /// of the footprint, one point per cell two spacings wide (each cell tried once, from the
    /// first rim point whose wall reaches it) — unless a `mirrored` point
    /// lies within five spacings of that rim point looked at from above (the mirror gave
    /// that side: a wall would stand outside a bowl narrowing downwards), and where no seen
    /// point lies within `clear` and the camera would not have seen it. Where neither the
    /// view nor the mirror reaches (a bucket's flanks beside the silhouette) the wall stands
    /// vertical under the rim: off by the flank's slope. A pan's handle seen from above and one side, which the mirror turns to the
    /// far side of the pan, gets its other side so; a box or a can, whose far sides the
    /// mirror gave, gets nothing. Returns (the seen point hung from, the point, its normal).
    fn hanging_sides(
        &self,
        plane: Plane,
        spacing: f64,
        clear: f64,
        mirrored: &[Vec3],
        seen_by_camera: &impl Fn(Vec3) -> bool,
    ) -> Vec<(usize, Vec3, Vec3)> {
        let mut out = Vec::new();
        if spacing <= 0.0 {
            return out;
        }
        let z = self.observed;
        let up = plane.normal;
        let e1 = up.any_orthonormal_vector();
        let e2 = up.cross(e1);
        let flat: Vec<[f64; 2]> = self.points[..z]
            .iter()
            .map(|p| [p.dot(e1), p.dot(e2)])
            .collect();
        let Ok(footprint) = ImmutableKdTree::<f64, 2>::new_from_slice(&flat) else {
            return out;
        };
        let others = ImmutableKdTree::<f64, 2>::new_from_slice(
            &mirrored
                .iter()
                .map(|q| [q.dot(e1), q.dot(e2)])
                .collect::<Vec<_>>(),
        )
        .ok()
        .filter(|_| !mirrored.is_empty());
        let reach = 3.0 * spacing;
        let covered = 5.0 * spacing;
        let cell = 2.0 * spacing;
        let lowest = self.points[..z]
            .iter()
            .map(|&p| plane.distance(p))
            .fold(f64::INFINITY, f64::min);
        let mut tried = std::collections::HashSet::new();
        let free = |q: Vec3| self.nearest_distance(q) > clear;
        // Whether the mirror put something above or below this spot of the footprint.
        let mirrored_near = |at: &[f64; 2]| {
            others.as_ref().is_some_and(|others| {
                others
                    .query(at)
                    .nearest_n::<SquaredEuclidean<f64>>(NonZeroUsize::MIN)
                    .execute()
                    .first()
                    .is_some_and(|r| r.distance <= covered * covered)
            })
        };
        for (i, &at) in flat.iter().enumerate() {
            let mut angles: Vec<f64> = footprint
                .query(&at)
                .within::<SquaredEuclidean<f64>>(reach * reach)
                .unsorted()
                .execute()
                .into_iter()
                .filter(|hit| hit.item as usize != i)
                .filter_map(|hit| {
                    let o = flat[hit.item as usize];
                    let (dx, dy) = (o[0] - at[0], o[1] - at[1]);
                    (dx * dx + dy * dy > 1e-18).then(|| dy.atan2(dx))
                })
                .collect();
            if angles.len() < 3 {
                continue;
            }
            angles.sort_by(f64::total_cmp);
            let (mut gap, mut middle) = (0.0f64, 0.0f64);
            for k in 0..angles.len() {
                let a = angles[k];
                let b = if k + 1 < angles.len() {
                    angles[k + 1]
                } else {
                    angles[0] + std::f64::consts::TAU
                };
                if b - a > gap {
                    (gap, middle) = (b - a, 0.5 * (a + b));
                }
            }
            if gap < 120f64.to_radians() || mirrored_near(&at) {
                continue;
            }
            let out_normal = e1 * middle.cos() + e2 * middle.sin();
            let p = self.points[i];
            // One point per cell two spacings wide: a guess needs no finer sampling, and the
            // rim is a band some points wide.
            let mut q = p - up * cell;
            // Down to the support, but not below the lowest seen point (a support given far
            // below the object) and at most MAX_WALL_CELLS cells.
            for _ in 0..MAX_WALL_CELLS {
                let height = plane.distance(q);
                if height <= 0.5 * spacing || height < lowest - cell {
                    break;
                }
                // Each cell is tried once, from the first rim point whose wall reaches it.
                if tried.insert(voxel_key(q, cell)) && free(q) && !seen_by_camera(q) {
                    out.push((i, q, out_normal));
                }
                q -= up * cell;
            }
        }
        out
    }

    /// For a single view whose center was estimated on its support: where the vertical axis
    /// (along `up`, the support's normal) of the half turn that mirrors it passes. The
    /// estimate `c` takes the middle of the seen extents along the camera's horizontal line
    /// of sight, right when the camera sees the far edge of a flat top (a box, a can); a
    /// round object narrowing upwards hides its far flank's widest part, and its axis lies
    /// half its seen width behind its near flank. With a flat top across most of the view
    /// ([`TOP_COS`], [`TOP_POINTS`], [`TOP_SHARE`]; and on a view of fewer than
    /// [`SEARCH_POINTS`] points or from straight above): where the side normals' lines cross when
    /// the sides are round ([`normal_lines_axis`]), or else the estimate, unless the
    /// half-width guess agrees clearly better with the view ([`ROUND_MARGIN`]) — their
    /// agreement measured by a truncated chamfer distance of every (z / 256)-th seen
    /// point (at most 511 of them) turned about it (each turned point's distance to the
    /// nearest seen one when within `clear`; `clear` where nothing was seen, no evidence
    /// either way; four times that where the camera would have seen it, the free-space test
    /// of Bohg et al.). Without one (a lemon, a bottle, a bowl), the far extreme is where the
    /// camera's rays graze the object and the middle of the extents lies too near the
    /// camera (a sphere seen from 45° above: by 0.15 of its radius): where the lines along
    /// the side normals cross when the sides are round about it ([`normal_lines_axis`];
    /// between the seen extremes), or else the least cost along
    /// the line of sight, from the estimate moved a quarter ray step back, within three
    /// `clear` of it in half-`clear` steps (on past an end while the cost falls, between the
    /// seen extremes) and then quarter steps, the round candidate among them; a view of
    /// fewer than [`SEARCH_POINTS`] points or from straight above keeps the two candidates (on the real-mesh eval's views the
    /// lemon's center 5.0 / 2.5 → 1.3 / 0.0 mm off, the mustard bottle's 9.0 / 3.4 → 2.2 /
    /// 1.3 mm; `CENTER=1 cargo run --release --example mirror_real`). Also moves the
    /// estimate a quarter ray step away from the camera first (see the code).
    fn symmetry_axis(
        &self,
        c: Vec3,
        up: Vec3,
        viewpoint: Option<Vec3>,
        clear: f64,
        seen_by_camera: &impl Fn(Vec3) -> bool,
    ) -> Vec3 {
        let z = self.observed;
        let seen = &self.points[..z];
        let toward = match viewpoint {
            Some(v) => v - c,
            None => self.normals[0][..z].iter().copied().sum(),
        };
        let flat = toward - up * toward.dot(up);
        let along = if flat.length() > 1e-6 * toward.length() {
            flat.normalize()
        } else {
            up.any_orthonormal_vector()
        };
        let across = up.cross(along);
        // `along` points at the camera: the near flank reaches furthest along it.
        let (far, near) = extent(seen, along);
        // A line of sight with a horizontal part (not a camera straight above).
        let sideways = flat.length() > 0.05 * toward.length();
        let (left, right) = extent(seen, across);
        let round = c + along * (near - 0.5 * (right - left) - c.dot(along));
        // The far extreme lies on the silhouette, met at a grazing angle: the last ray falls
        // on average half a ray step short of it, a step of `clear` / 2 / sin(elevation).
        let elevation = toward.normalize_or_zero().dot(up).clamp(0.3, 1.0);
        let c = c - along * (0.125 * clear / elevation);
        // Round sides place the axis where their normal lines cross, within the seen extents
        // (on a bottle's, a bowl's or a ball's view the search below stops 1–3 mm off it).
        if let Some(a) = normal_lines_axis(seen, &self.normals[0][..z], up, c, viewpoint)
            && (far..=near).contains(&a.dot(along))
            && (left..=right).contains(&a.dot(across))
        {
            return a;
        }
        let sample: Vec<Vec3> = seen.iter().step_by((z / 256).max(1)).copied().collect();
        let cost = |a: Vec3| {
            sample
                .iter()
                .map(|&p| {
                    let d = p - a;
                    let q = a + 2.0 * d.dot(up) * up - d;
                    let near = self.nearest_distance(q);
                    if near <= clear {
                        near
                    } else if seen_by_camera(q) {
                        4.0 * clear
                    } else {
                        clear
                    }
                })
                .sum::<f64>()
        };
        // A flat top reaching across most of the seen width (a box's, a can's, a mug's or a
        // pan's rim; its points: facing up within TOP_COS, within `clear` of the highest
        // seen point): the camera sees its far edge, and the middle of the extents (or, for
        // a round object narrowing upwards, the round candidate) is on the axis.
        let height = |p: &Vec3| p.dot(up);
        let highest = seen.iter().map(height).fold(f64::NEG_INFINITY, f64::max);
        let (mut top, mut top_lo, mut top_hi) = (0, f64::INFINITY, f64::NEG_INFINITY);
        for (p, n) in seen.iter().zip(&self.normals[0][..z]) {
            if height(p) >= highest - clear && n.dot(up) >= TOP_COS {
                top += 1;
                top_lo = top_lo.min(p.dot(across));
                top_hi = top_hi.max(p.dot(across));
            }
        }
        if (top >= TOP_POINTS && top_hi - top_lo >= TOP_SHARE * (right - left))
            || z < SEARCH_POINTS
            || !sideways
        {
            // The half-width guess must agree clearly better with the view than the middle of
            // the extents (its cost under ROUND_MARGIN of theirs: on a box's view the two
            // differ by under 1 % and the guess lies 4–7 mm off, a box's extents being
            // central).
            return if cost(round) < ROUND_MARGIN * cost(c) {
                round
            } else {
                c
            };
        }
        // Otherwise the far extreme is a silhouette met at a grazing angle (a lemon, a
        // bottle's shoulder) and the middle of the extents lies too near the camera: the
        // least cost along the line of sight, in steps of half `clear` within three `clear`
        // of the shifted estimate (and on past an end while the cost falls), then quarter
        // steps around the best, the round candidate among them, all between the seen
        // extremes along the line of sight; ties keep the estimate.
        let within = |a: Vec3| (far..=near).contains(&a.dot(along));
        // Whether `a` is a candidate cheaper than the best so far (which it then becomes).
        let better = |best: &mut (f64, Vec3), a: Vec3| {
            if !within(a) {
                return false;
            }
            let e = cost(a);
            let lower = e < best.0;
            if lower {
                *best = (e, a);
            }
            lower
        };
        let step = 0.5 * clear;
        let at = |k: i32| c + along * (k as f64 * step);
        let mut best = (cost(c), c);
        better(&mut best, round);
        // Which step of the range holds the best (0: the estimate or the round candidate).
        let mut best_k = 0;
        for k in (-6..=6).filter(|&k| k != 0) {
            if better(&mut best, at(k)) {
                best_k = k;
            }
        }
        // Least at an end of that range: on outwards while the cost falls, for at most as far
        // again (a view whose near flank reaches far towards the camera, or seen from low).
        if best_k.abs() == 6 {
            for k in 1..=12 {
                if !better(&mut best, at(best_k + best_k.signum() * k)) {
                    break;
                }
            }
        }
        let centre = best.1;
        for d in [-0.5, 0.5] {
            better(&mut best, centre + along * (d * step));
        }
        best.1
    }

    /// For a one-sided cloud: whether the camera would have seen a point, had the object
    /// had one there: when no seen point lies within `clear` of it across the view (outside
    /// the silhouette), or when it lies nearer the camera than the seen points there by more
    /// than `clear` — the free-space test Bohg et al. score a symmetry with. With the
    /// `viewpoint`, through a pinhole there (across the view: the directions from it);
    /// without, looking along −v (v: the mean of the seen normals).
    fn camera_test(&self, clear: f64, viewpoint: Option<Vec3>) -> impl Fn(Vec3) -> bool + '_ {
        let z = self.observed;
        let seen = &self.points[..z];
        // The camera's axis, and how a point is seen: its image coordinates (metres at unit
        // depth with a pinhole, at any depth without), the scale from metres at the point to
        // image units, and its distance to the camera along the ray.
        let view = match viewpoint {
            Some(v) => {
                (v - seen.iter().copied().sum::<Vec3>() / z.max(1) as f64).normalize_or_zero()
            }
            None => (self.normals[0][..z].iter().copied().sum::<Vec3>()).normalize_or_zero(),
        };
        let helper = if view.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
        let a = view.cross(helper).normalize_or_zero();
        let b = view.cross(a);
        let image = move |q: Vec3| -> Option<([f64; 2], f64, f64)> {
            match viewpoint {
                Some(v) => {
                    let w = q - v;
                    let depth = -w.dot(view);
                    (depth > 1e-9).then(|| {
                        (
                            [w.dot(a) / depth, w.dot(b) / depth],
                            1.0 / depth,
                            w.length(),
                        )
                    })
                }
                None => Some(([q.dot(a), q.dot(b)], 1.0, -q.dot(view))),
            }
        };
        let projected: Vec<([f64; 2], f64)> = seen
            .iter()
            .map(|&p| image(p).map_or(([f64::NAN; 2], f64::INFINITY), |(at, _, d)| (at, d)))
            .collect();
        let flat: Vec<[f64; 2]> = projected
            .iter()
            .map(|&(at, _)| if at[0].is_nan() { [1e300, 1e300] } else { at })
            .collect();
        let tree = ImmutableKdTree::<f64, 2>::new_from_slice(&flat).ok();
        move |q: Vec3| {
            // Without a spacing there is no silhouette to test against: keep everything.
            let Some(tree) = tree.as_ref().filter(|_| clear > 0.0) else {
                return false;
            };
            // Behind the camera: not seen.
            let Some((at, scale, range)) = image(q) else {
                return false;
            };
            let r = clear * scale;
            let front = tree
                .query(&at)
                .within::<SquaredEuclidean<f64>>(r * r)
                .unsorted()
                .execute()
                .into_iter()
                .map(|hit| projected[hit.item as usize].1)
                .fold(f64::INFINITY, f64::min);
            // No seen point there (+∞): outside the silhouette.
            range < front - clear
        }
    }

    /// The points.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// Outward unit normal of point `i`.
    pub fn normal(&self, i: usize) -> Vec3 {
        self.normals[0][i]
    }

    /// The center of mass.
    pub fn center_of_mass(&self) -> Vec3 {
        self.center_of_mass
    }

    /// R.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// L = 2R.
    pub fn length_scale(&self) -> f64 {
        2.0 * self.radius
    }

    /// The caller's point nearest to surface point `i`.
    pub fn source_index(&self, i: usize) -> usize {
        self.source[i]
    }

    /// The surface point the caller's point `index` went into.
    pub fn index_of_source(&self, index: usize) -> Option<usize> {
        self.of_source
            .get(index)
            .copied()
            .filter(|&i| i != usize::MAX)
    }

    /// Where the hand may not go: the support plane (given or detected) and keep-out boxes.
    pub fn obstacles(&self) -> &Obstacles {
        &self.obstacles
    }

    /// Number of points the caller gave.
    pub fn source_len(&self) -> usize {
        self.of_source.len()
    }

    /// Indices of the points within `radius` of `p` (unsorted).
    pub fn within(&self, p: Vec3, radius: f64) -> Vec<usize> {
        self.tree
            .query(&[p.x, p.y, p.z])
            .within::<SquaredEuclidean<f64>>(radius * radius)
            .unsorted()
            .execute()
            .into_iter()
            .map(|r| r.item as usize)
            .collect()
    }

    /// Every point within `radius` of `p`, and perhaps others (the caller tests what it
    /// needs). A ball holding the whole cloud is a plain scan of the points, with no query and
    /// no allocation. An iterator, so that the caller's loop body is inlined (a closure called
    /// from two loops was not: it reloaded its captures on every point).
    pub fn points_within(&self, p: Vec3, radius: f64) -> PointsWithin {
        if (p - self.center_of_mass).length() + self.radius <= radius {
            PointsWithin::All(0..self.points.len())
        } else {
            PointsWithin::Some(self.within(p, radius).into_iter())
        }
    }

    /// The surface's points by cell of a coarse grid, built on the first call.
    pub fn cells(&self) -> &Cells {
        self.cells
            .get_or_init(|| Cells::new(self.points.clone(), None, self.radius))
    }

    /// [`CloudSurface::cells`] of the points a hand's body is finally tested against: the
    /// caller's before thinning (each moved onto the tangent plane of the surface point it
    /// went into) and the mirrored hidden side's, each with the surface point whose normal it
    /// takes. The same as `cells` when the cloud was not thinned on a voxel grid.
    pub fn body_cells(&self) -> &Cells {
        let Some((unthinned, surface)) = &self.unthinned else {
            return self.cells();
        };
        self.body_cells.get_or_init(|| {
            // Each on its surface point's tangent plane: where a voxel's points reach along
            // the surface, without their noise across it (which the means had averaged out,
            // and which would otherwise stand behind a pad's contact).
            let mut points: Vec<Vec3> = unthinned
                .iter()
                .zip(surface)
                .map(|(&p, &k)| {
                    let (m, n) = (self.points[k as usize], self.normals[0][k as usize]);
                    p - n * (p - m).dot(n)
                })
                .collect();
            let mut surface = surface.clone();
            points.extend_from_slice(&self.points[self.observed..]);
            surface.extend(self.observed as u32..self.points.len() as u32);
            Cells::new(points, Some(surface), self.radius)
        })
    }

    /// Indices of the points within `radius` of surface point `i` (itself included), unsorted.
    /// A hand asks the same radius around every contact of every candidate set, so the first
    /// radius asked of a surface is answered from a table of all points built on that call
    /// (sequentially: the call may come from inside step 2's parallel loop, and a nested
    /// parallel build there could re-enter the lock), when the table stays small: a radius
    /// of at most a quarter of R on at most [`NEAR_TABLE_POINTS`] points. Any other radius
    /// is a fresh query.
    pub fn near_point(&self, i: usize, radius: f64) -> std::borrow::Cow<'_, [u32]> {
        let table = self.near.get_or_init(|| {
            if self.points.len() > NEAR_TABLE_POINTS || radius > 0.25 * self.radius {
                return None;
            }
            let mut offsets = Vec::with_capacity(self.points.len() + 1);
            let mut items = Vec::new();
            offsets.push(0);
            for &p in &self.points {
                items.extend(self.within(p, radius).into_iter().map(|k| k as u32));
                offsets.push(items.len());
            }
            Some(Neighbourhoods {
                radius,
                offsets,
                items,
            })
        });
        match table {
            Some(t) if t.radius == radius => {
                std::borrow::Cow::Borrowed(&t.items[t.offsets[i]..t.offsets[i + 1]])
            }
            _ => std::borrow::Cow::Owned(
                self.within(self.points[i], radius)
                    .into_iter()
                    .map(|k| k as u32)
                    .collect(),
            ),
        }
    }

    /// Indices of the `k` points nearest to `p`.
    /// Distance from `q` to the nearest point (+∞ without points).
    fn nearest_distance(&self, q: Vec3) -> f64 {
        self.nearest(q, 1)
            .first()
            .map_or(f64::INFINITY, |&j| (self.points[j] - q).length())
    }

    fn nearest(&self, p: Vec3, k: usize) -> Vec<usize> {
        let k = NonZeroUsize::new(k.min(self.points.len()).max(1)).unwrap_or(NonZeroUsize::MIN);
        self.tree
            .query(&[p.x, p.y, p.z])
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .execute()
            .into_iter()
            .map(|r| r.item as usize)
            .collect()
    }

    /// Normals by PCA of the nearest neighbours (the eigenvector of the smallest eigenvalue of
    /// their covariance), oriented consistently along the surface (see [`orient_along_tree`]).
    ///
    /// Near an edge a point's own neighbourhood spans two faces and its PCA normal averages
    /// them (45° off on a box's edge). A point whose surface variation is above
    /// [`SHIFT_VARIATION`] takes instead the normal of a shifted neighbourhood, as
    /// sharp-feature normal estimators do: among its neighbours and theirs, the one whose own
    /// neighbourhood is flattest, if at most half as curved as its own and its plane passes
    /// through the point (within 3 × that plane's RMS residual). Beside an edge that is the
    /// normal of the face the point lies on. On a 5,000-point box ×1.8 (seed 3 of
    /// `examples/normals.rs`) it leaves 57 of 2,037 normals more than 20° off.
    ///
    /// With `look_for_sheets`, a point whose neighbours lie on two parallel sheets or more
    /// (both faces of a thin wall, two parts across a narrow gap: see [`two_sheets`]) takes
    /// the sheets' normal, refit, and [`orient`] keeps each sheet on its own side.
    fn pca_normals(&self, look_for_sheets: bool) -> Vec<Vec3> {
        use rayon::prelude::*;
        let (fits, near): (Vec<PlaneFit>, Vec<Vec<u32>>) = self
            .points
            .par_iter()
            .map(|&p| {
                let near = self.nearest(p, NORMAL_NEIGHBOURS);
                let fit = plane_fit(near.iter().map(|&j| self.points[j]));
                (fit, near.into_iter().map(|j| j as u32).collect())
            })
            .unzip();
        // Oriented on the smooth PCA field: across a sharp edge the shifted normals turn by
        // 90°, and a sign carried over 90° is a coin flip (a pan's 1.2 cm handle lost a
        // tenth of its normals so).
        let mut normals: Vec<Vec3> = fits
            .iter()
            .zip(&self.points)
            .map(|(f, &p)| {
                if f.normal.dot(p - self.center_of_mass) < 0.0 {
                    -f.normal
                } else {
                    f.normal
                }
            })
            .collect();
        if !look_for_sheets {
            orient_along_tree(&self.points, &mut normals, &near, self.center_of_mass);
            return self.shifted_normals(normals, &fits, &near, &[]);
        }
        let floor = SHIFT_RMS_FLOOR * self.radius;
        let sheets: Vec<Option<Sheets>> = (0..self.points.len())
            .into_par_iter()
            .map(|i| {
                // One sheet, flat or gently curved, fits a plane closely.
                if fits[i].variation < SHEET_VARIATION {
                    return None;
                }
                let at: Vec<Vec3> = near[i].iter().map(|&j| self.points[j as usize]).collect();
                two_sheets(self.points[i], &at, normals[i], floor)
            })
            .collect();
        // Again from the sheets' normal of the first neighbours that saw sheets, where the
        // point's own fit was tilted too far to start from.
        let sheets: Vec<Option<Sheets>> = (0..self.points.len())
            .into_par_iter()
            .map(|i| {
                if sheets[i].is_some() || fits[i].variation < SHEET_VARIATION {
                    return sheets[i];
                }
                let at: Vec<Vec3> = near[i].iter().map(|&j| self.points[j as usize]).collect();
                near[i]
                    .iter()
                    .filter_map(|&j| sheets[j as usize])
                    .take(3)
                    .find_map(|sh| two_sheets(self.points[i], &at, sh.normal, floor))
            })
            .collect();
        // On two sheets the refit normal is the sheets': the fit through both tilts. Its
        // sign is `orient`'s to set.
        for (n, sh) in normals.iter_mut().zip(&sheets) {
            if let Some(sh) = sh {
                *n = sh.normal;
            }
        }
        // Flat around, or on sheets once refit: where a patch of `orient` may grow.
        let clean: Vec<bool> = fits
            .iter()
            .zip(&sheets)
            .map(|(f, sh)| f.variation <= SHIFT_VARIATION || sh.is_some())
            .collect();
        orient(
            &self.points,
            &mut normals,
            &near,
            &sheets,
            &clean,
            self.center_of_mass,
        );
        self.shifted_normals(normals, &fits, &near, &sheets)
    }

    /// The oriented normals, with a point beside an edge (surface variation above
    /// [`SHIFT_VARIATION`]) given the normal of a shifted neighbourhood (see
    /// [`CloudSurface::pca_normals`]), its sign kept. `sheets`: each point's, or empty when
    /// none were looked for.
    fn shifted_normals(
        &self,
        normals: Vec<Vec3>,
        fits: &[PlaneFit],
        near: &[Vec<u32>],
        sheets: &[Option<Sheets>],
    ) -> Vec<Vec3> {
        use rayon::prelude::*;
        normals
            .par_iter()
            .enumerate()
            .map(|(i, &smooth)| {
                let p = self.points[i];
                let own = &fits[i];
                let on_sheets = |k: usize| sheets.get(k).is_some_and(Option::is_some);
                if own.variation <= SHIFT_VARIATION || on_sheets(i) {
                    // Smooth here, or on two sheets (their normal, refit): the point's own
                    // neighbourhood is the best.
                    return smooth;
                }
                let mut best = own;
                for &j in &near[i] {
                    for &k in &near[j as usize] {
                        let f = &fits[k as usize];
                        // A neighbourhood on two sheets is flat only once refit.
                        if !on_sheets(k as usize)
                            && f.variation < best.variation
                            && f.variation <= 0.5 * own.variation
                            && f.normal.dot(p - f.mean).abs()
                                <= 3.0 * f.rms.max(SHIFT_RMS_FLOOR * self.radius)
                        {
                            best = f;
                        }
                    }
                }
                if best.normal.dot(smooth) < 0.0 {
                    -best.normal
                } else {
                    best.normal
                }
            })
            .collect()
    }

    /// Per radius `h` of `radii`, per point, the mean of the ball of radius `h` and its mean
    /// normal (renormalised; the point's own normal when they cancel). One query per point,
    /// of the largest ball: a smaller ball's points are those of it within its radius (the
    /// distance squared as the tree measures it, so the same points).
    fn ball_means(&self, radii: &[f64]) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
        use rayon::prelude::*;
        let largest = radii.iter().copied().fold(0.0, f64::max);
        let squared: Vec<f64> = radii.iter().map(|h| h * h).collect();
        let per_point: Vec<Vec<(Vec3, Vec3)>> = self
            .points
            .par_iter()
            .enumerate()
            .map(|(i, &p)| {
                let ball = self.within(p, largest);
                let mut sums = vec![(Vec3::ZERO, Vec3::ZERO, 0usize); radii.len()];
                for &j in &ball {
                    let q = self.points[j];
                    let d2 = (p.x - q.x) * (p.x - q.x)
                        + (p.y - q.y) * (p.y - q.y)
                        + (p.z - q.z) * (p.z - q.z);
                    for (sum, &h2) in sums.iter_mut().zip(&squared) {
                        if d2 <= h2 {
                            sum.0 += q;
                            sum.1 += self.normals[0][j];
                            sum.2 += 1;
                        }
                    }
                }
                sums.into_iter()
                    .map(|(sp, sn, count)| {
                        let mean = if count == 0 { p } else { sp / count as f64 };
                        let n = sn.normalize_or_zero();
                        (
                            mean,
                            if n == Vec3::ZERO {
                                self.normals[0][i]
                            } else {
                                n
                            },
                        )
                    })
                    .collect()
            })
            .collect();
        (0..radii.len())
            .map(|s| per_point.iter().map(|row| row[s]).unzip())
            .collect()
    }

    /// Local features, row-major: `d_com`, `conv_1..S` (and with `extended`, `d_rel`,
    /// `align_1..S`), as in 2D.
    pub fn local_features(&self) -> Vec<f64> {
        let z = self.points.len();
        let scales = self.settings.scales.len();
        let width = self.settings.local_names().len();
        let mut out = vec![0.0; z * width];
        let c = self.center_of_mass;
        let r = if self.radius > 0.0 { self.radius } else { 1.0 };
        let l = self.length_scale();
        for i in 0..z {
            out[i * width] = (self.points[i] - c).length() / r;
            for (s, f) in self.settings.scales.iter().enumerate() {
                let h = f * l;
                let n = self.normals[1 + s][i];
                out[i * width + 1 + s] = n.dot(self.points[i] - self.means[s][i]) / h;
            }
        }
        if self.settings.extended {
            super::features::fill_extended(&mut out, width, scales, |i, s| {
                angle3(-self.normals[1 + s][i], c - self.points[i])
            });
        }
        out
    }

    /// Global features of a contact set, contacts in canonical order.
    pub fn global_features(&self, contacts: &[usize]) -> GlobalFeatures {
        let mut scratch = FeatureScratch::default();
        let mut values = Vec::new();
        self.global_begin(contacts, &mut scratch);
        self.global_finish(contacts, &mut scratch, &mut values);
        GlobalFeatures {
            values,
            order: scratch.order().to_vec(),
        }
    }

    /// Computes every global feature of the set into `scratch` (3D computes them eagerly).
    pub fn global_begin(&self, contacts: &[usize], scratch: &mut FeatureScratch) {
        let scales = self.settings.scales.len();
        let n = contacts.len();
        let radius = if self.radius > 0.0 { self.radius } else { 1.0 };
        let reference = contacts.iter().map(|&i| self.points[i]).sum::<Vec3>() / n.max(1) as f64;
        let d_ref = (self.center_of_mass - reference).length() / radius;
        let mut alphas = vec![0.0; n * scales];
        let mut cosines = vec![0.0; n * scales];
        for (k, &i) in contacts.iter().enumerate() {
            let v = reference - self.points[i];
            let dir = if v.length() <= 1e-9 * radius {
                Vec3::ZERO
            } else {
                v.normalize()
            };
            for s in 0..scales {
                let inward = -self.normals[1 + s][i];
                let slot = k * scales + s;
                if dir == Vec3::ZERO {
                    alphas[slot] = std::f64::consts::FRAC_PI_2;
                    cosines[slot] = 0.0;
                } else {
                    alphas[slot] = angle3(inward, dir);
                    cosines[slot] = inward.dot(dir);
                }
            }
        }
        let mid = self.settings.middle_scale();
        let key = |k: usize, s: usize| (alphas[k * scales + s] * 1e9).round() as i64;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            key(a, mid).cmp(&key(b, mid)).then_with(|| {
                (0..scales)
                    .map(|s| key(a, s).cmp(&key(b, s)))
                    .fold(std::cmp::Ordering::Equal, |o, c| o.then(c))
                    .then(a.cmp(&b))
            })
        });
        scratch.set_eager(d_ref, alphas, cosines, order);
    }

    /// Global feature `f` of the set passed to [`CloudSurface::global_begin`].
    pub fn global_value(&self, scratch: &FeatureScratch, f: usize) -> f64 {
        scratch.eager_value(self.settings.scales.len(), f, false)
    }

    /// cos of global feature `f` when it is an angle (NaN for `d_ref`).
    pub fn global_cos(&self, scratch: &FeatureScratch, f: usize) -> f64 {
        scratch.eager_value(self.settings.scales.len(), f, true)
    }

    /// All global features of the set passed to [`CloudSurface::global_begin`].
    pub fn global_finish(
        &self,
        contacts: &[usize],
        scratch: &mut FeatureScratch,
        values: &mut Vec<f64>,
    ) {
        let width = 1 + contacts.len() * self.settings.scales.len();
        values.clear();
        values.extend((0..width).map(|f| self.global_value(scratch, f)));
    }

    /// The contacts as (point, inward normal).
    fn contacts(&self, contacts: &[usize]) -> Vec<(Vec3, Vec3)> {
        contacts
            .iter()
            .map(|&i| (self.points[i], -self.normals[0][i]))
            .collect()
    }

    /// Force closure and ε of a contact set (soft fingers, see [`super::quality`]).
    pub fn quality(&self, contacts: &[usize], mu: f64) -> Quality {
        super::quality::quality_3d(
            &self.contacts(contacts),
            self.center_of_mass,
            self.radius,
            mu,
        )
    }

    /// Force closure of a contact set, without ε.
    pub fn force_closure(&self, contacts: &[usize], mu: f64) -> bool {
        let w = super::quality::wrenches_3d(
            &self.contacts(contacts),
            self.center_of_mass,
            self.radius,
            mu,
        );
        super::wrench::force_closure(&w)
    }

    /// Radians the normals of point `i`'s [`NORMAL_NEIGHBOURS`] nearest points turn away from
    /// its own, at most, leaving out those on another sheet (see `spread_of`): how far its
    /// normal is to be trusted. A few degrees on a face or a
    /// smooth surface; near a sharp edge up to the angle between the faces (90° on a box),
    /// whose true normal there is either face's. Within one neighbourhood of such an edge a
    /// contact's cone in [`CloudSurface::robust_force_closure`] narrows to nothing, and the
    /// set fails.
    pub fn normal_spread(&self, i: usize) -> f64 {
        let spreads = self
            .spreads
            .get_or_init(|| (0..self.points.len()).map(|_| OnceLock::new()).collect());
        match spreads.get(i) {
            Some(cell) => *cell.get_or_init(|| self.spread_of(i)),
            None => self.spread_of(i),
        }
    }

    /// [`CloudSurface::normal_spread`], computed. A neighbour whose normal is turned more
    /// than 150° from the point's and the step to which runs more than 30° off the tangent
    /// plane lies on another sheet — the far face of a thin wall, the other side of a
    /// narrow gap — whose normal says nothing of this one's. A neighbour turned over beside
    /// the point on its own sheet (or at the point itself) counts, and so does the other
    /// face at an edge, however sharp, up to 150°.
    fn spread_of(&self, i: usize) -> f64 {
        let (p, n) = (self.points[i], self.normals[0][i]);
        let opposed = 150f64.to_radians().cos();
        self.nearest(p, NORMAL_NEIGHBOURS)
            .into_iter()
            .filter_map(|j| {
                let (step, cos) = (self.points[j] - p, n.dot(self.normals[0][j]));
                (cos >= opposed || step.dot(n).abs() <= 0.5 * step.length())
                    .then(|| cos.clamp(-1.0, 1.0).acos())
            })
            .fold(0.0, f64::max)
    }

    /// [`Quality`] as a plan reports it: `force_closure` only when every contact was seen
    /// and [`CloudSurface::robust_force_closure`] holds, and the confidence (see
    /// [`Quality::confidence`]).
    pub fn vouched_quality(&self, contacts: &[usize], mu: f64) -> Quality {
        let mut q = self.quality(contacts, mu);
        q.lever = self.gravity_lever(contacts);
        if !q.force_closure {
            q.confidence = 0.0;
            return q;
        }
        let alpha = mu.atan();
        let known: f64 = contacts
            .iter()
            .map(|&i| {
                let trust = (1.0 - self.normal_spread(i) / alpha).max(0.0);
                if self.is_observed(i) {
                    trust
                } else {
                    0.5 * trust
                }
            })
            .product();
        let known = known.powf(1.0 / contacts.len().max(1) as f64);
        let margin = super::quality::friction_margin(mu, |m| self.force_closure(contacts, m));
        q.confidence = (known * margin).clamp(0.0, 1.0);
        q.force_closure = contacts.iter().all(|&i| self.is_observed(i))
            && self.robust_force_closure(contacts, mu);
        q
    }

    /// For two contacts, gravity's lever about the line through them (see
    /// [`Quality::lever`]): the center of mass's offset from that line along the direction
    /// perpendicular to both the line and gravity (against the support plane's normal), or
    /// without a support plane its whole distance from the line. `None` for other than two
    /// contacts or two contacts at one point.
    pub fn gravity_lever(&self, contacts: &[usize]) -> Option<f64> {
        let &[a, b] = contacts else {
            return None;
        };
        let (pa, pb) = (self.points[a], self.points[b]);
        let axis = (pb - pa).try_normalize()?;
        let offset = self.center_of_mass - 0.5 * (pa + pb);
        Some(match self.obstacles.support {
            Some(plane) => offset.cross(plane.normal).dot(axis).abs(),
            None => offset.cross(axis).length(),
        })
    }

    /// Whether every contact's friction cone, narrowed by its normal spread, keeps some
    /// width: else [`CloudSurface::robust_force_closure`] is false without a wrench.
    pub fn robust_possible(&self, contacts: &[usize], mu: f64) -> bool {
        contacts
            .iter()
            .all(|&i| mu.atan() - self.normal_spread(i) > 0.0)
    }

    /// Whether a contact set stays force closure when each contact's friction cone is
    /// narrowed by its [`CloudSurface::normal_spread`]: half-angle `atan μ − spread`. A
    /// contact whose spread reaches `atan μ` fails the set: its true normal may lie anywhere
    /// within that spread, so neither a frictionless push along the estimated normal nor any
    /// friction can be counted on there. A set on faces passes as
    /// [`CloudSurface::force_closure`] does; a set relying on an edge's averaged normal fails.
    pub fn robust_force_closure(&self, contacts: &[usize], mu: f64) -> bool {
        if !self.robust_possible(contacts, mu) {
            return false;
        }
        let mut narrowed = Vec::with_capacity(contacts.len());
        for &i in contacts {
            narrowed.push((mu.atan() - self.normal_spread(i)).tan());
        }
        let w = super::quality::wrenches_3d_each(
            &self.contacts(contacts),
            self.center_of_mass,
            self.radius,
            |k| narrowed[k],
        );
        super::wrench::force_closure(&w)
    }
}

/// Orients unoriented normals consistently along the surface (the default; with
/// [`FeatureSettings::sheets`], [`orient`] does), as Hoppe et al. do ("Surface
/// reconstruction from unorganized points", SIGGRAPH 1992): from the point farthest
/// from the center of mass (whose outward normal points away from it on any shape), the
/// orientation spreads to neighbours along a maximum spanning tree of |nᵢ · nⱼ|, so through
/// smooth regions first. "Away from the center of mass" alone fails where the surface faces
/// the center: a torus's inner ring, a mug's inside. Two neighbours are joined only on the
/// same sheet, where the step between them lies within 30° of the tangent plane: across a
/// thin wall (a pan's two faces a few millimetres apart) the step runs along the normal and
/// would flip one side. A part the tree does not reach starts again from its own farthest
/// point; every point keeps "away from the center" until reached.
fn orient_along_tree(points: &[Vec3], normals: &mut [Vec3], near: &[Vec<u32>], com: Vec3) {
    use std::collections::BinaryHeap;
    #[derive(PartialEq)]
    struct Edge(f64, u32, u32);
    impl Eq for Edge {}
    impl PartialOrd for Edge {
        fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Edge {
        fn cmp(&self, other: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&other.0).then(other.2.cmp(&self.2))
        }
    }
    let z = points.len();
    let mut order: Vec<usize> = (0..z).collect();
    order.sort_by(|&a, &b| {
        (points[b] - com)
            .length_squared()
            .total_cmp(&(points[a] - com).length_squared())
    });
    let mut reached = vec![false; z];
    let mut heap = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<Edge>, reached: &[bool], normals: &[Vec3], i: usize| {
        for &j in &near[i] {
            let j = j as usize;
            if reached[j] || j == i {
                continue;
            }
            let step = points[j] - points[i];
            let len = step.length();
            // Off the tangent plane by more than 30°: across a wall, not along the surface.
            if len == 0.0 || step.dot(normals[i]).abs() > 0.5 * len {
                continue;
            }
            heap.push(Edge(normals[i].dot(normals[j]).abs(), i as u32, j as u32));
        }
    };
    for &seed in &order {
        if reached[seed] {
            continue;
        }
        reached[seed] = true;
        push(&mut heap, &reached, normals, seed);
        while let Some(Edge(_, from, to)) = heap.pop() {
            let (from, to) = (from as usize, to as usize);
            if reached[to] {
                continue;
            }
            reached[to] = true;
            if normals[to].dot(normals[from]) < 0.0 {
                normals[to] = -normals[to];
            }
            push(&mut heap, &reached, normals, to);
        }
    }
}

/// Orients unoriented normals consistently along the surface, with a union-find that keeps
/// each member's sign relative to its root (so that a later, weaker edge that disagrees with
/// the forest is dropped), as Hoppe et al. orient along a spanning tree ("Surface
/// reconstruction from unorganized points", SIGGRAPH 1992):
/// 1. **patches**, a maximum spanning forest (Kruskal) of the neighbours joined where the
///    surface is smooth between them, weighted |nᵢ · nⱼ|: both points flat around or on
///    sheets (see [`two_sheets`]), normals within 18°, the step within 8.6° of both tangent
///    planes (across a wall a few millimetres thick the step runs along the normal), and
///    neither point seeing the other off its own sheet (on a 1 mm wall both faces, and a rim
///    between them, lie within one neighbourhood);
/// 2. **between patches**, every other pair of neighbours votes, and the votes are summed
///    per pair of groups; in rounds as in Borůvka's method each group joins the one its
///    summed votes tie it to most, so that a strip of points beside an edge joins a face by
///    all its votes and a few wrong ones (at a corner where no sheets are seen) are outvoted:
///    - across two sheets (both faces of a thin wall, two parts across a narrow gap), weight
///      1, for opposed normals: along any line a closed surface is entered and left in turn,
///      so the next sheet faces the other way, across a wall (both face out) as across a
///      gap (both face in);
///    - along a sheet (normals within 37°, the step within 30° of the tangent plane),
///      weight |nᵢ · nⱼ|, for normals on the same side;
///    - across a fold (normals turned further), weight half its sharpness: each point lies
///      below the other's tangent plane where the fold is convex, above where it is concave,
///      so the two heights agree in sign once both normals face out.
///
/// Each tree then takes the sign that makes Σ n · (p − c) positive: on a closed surface
/// sampled evenly that is 3 × its volume over the area per point (the divergence theorem),
/// whatever the shape; on one point, "away from the center".
fn orient(
    points: &[Vec3],
    normals: &mut [Vec3],
    near: &[Vec<u32>],
    sheets: &[Option<Sheets>],
    clean: &[bool],
    com: Vec3,
) {
    use std::collections::HashMap;
    let z = points.len();
    // Seen from a point on two sheets (i's view first): j on the same sheet, the other, or
    // between them.
    let across = |i: usize, j: usize| {
        let step = points[j] - points[i];
        match (sheets[i], sheets[j]) {
            (Some(sh), _) => sh.side(step.dot(sh.normal)),
            (None, Some(sh)) => sh.side(-step.dot(sh.normal)),
            (None, None) => Some(false),
        }
    };
    let pairs = || {
        (0..z).flat_map(move |i| {
            near[i]
                .iter()
                .map(move |&j| (i, j as usize))
                .filter(|&(i, j)| i != j)
        })
    };
    // 1. Patches.
    let mut edges: Vec<(f64, usize, usize, bool)> = Vec::new();
    for (i, j) in pairs() {
        let step = points[j] - points[i];
        let (len, dot) = (step.length(), normals[i].dot(normals[j]));
        if len > 0.0
            && clean[i]
            && clean[j]
            && dot.abs() >= PATCH_TURN
            && step.dot(normals[i]).abs() <= PATCH_STEP * len
            && step.dot(normals[j]).abs() <= PATCH_STEP * len
            && across(i, j) == Some(false)
            && across(j, i) == Some(false)
        {
            edges.push((dot.abs(), i, j, dot < 0.0));
        }
    }
    let mut patches = SignedForest::new(z);
    patches.join_all(&mut edges);
    let mut patch_of = vec![0usize; z];
    for i in 0..z {
        let (root, flip) = patches.find(i);
        if flip {
            normals[i] = -normals[i];
        }
        patch_of[i] = root;
    }
    // 2. Votes between patches: positive for the same sign as the normals now are.
    let vote = |normals: &[Vec3], i: usize, j: usize| -> Option<f64> {
        let step = points[j] - points[i];
        let (len, dot) = (step.length(), normals[i].dot(normals[j]));
        if len == 0.0 {
            return None;
        }
        let sheet = (across(i, j), across(j, i));
        if dot.abs() < SHEET_TURN {
            let (h_i, h_j) = (step.dot(normals[i]), -step.dot(normals[j]));
            let sharp = h_i.abs().min(h_j.abs()) / len;
            (sharp >= FOLD_SHARPNESS).then(|| 0.5 * sharp * (h_i * h_j).signum())
        } else if dot.abs() >= SHEET_COS && matches!(sheet, (Some(true), _) | (_, Some(true))) {
            Some(-dot.signum())
        } else if sheet == (Some(false), Some(false)) && step.dot(normals[i]).abs() <= 0.5 * len {
            Some(dot)
        } else {
            None
        }
    };
    // Rounds as in Borůvka's method: each group joins the one its votes tie it to most, then
    // the votes are summed again between the larger groups, so that a strip of points beside
    // an edge joins a face by all its votes, not by its strongest single point's.
    // Each pair's vote on the normals as they are now; a flip of either end turns it.
    let ballots: Vec<(u32, u32, f64)> = pairs()
        .filter(|&(i, j)| patch_of[i] != patch_of[j])
        .filter_map(|(i, j)| vote(normals, i, j).map(|v| (i as u32, j as u32, v)))
        .collect();
    let mut flipped = vec![false; z];
    let mut group = patch_of;
    loop {
        let mut votes: HashMap<(usize, usize), f64> = HashMap::new();
        for &(i, j, v) in &ballots {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (group[i], group[j]);
            if a == b {
                continue;
            }
            let v = if flipped[i] != flipped[j] { -v } else { v };
            *votes.entry((a.min(b), a.max(b))).or_insert(0.0) += v;
        }
        let mut best: HashMap<usize, (f64, usize, usize, bool)> = HashMap::new();
        // Votes that cancel say nothing: no join on them.
        for (&(a, b), &v) in votes.iter().filter(|(_, v)| v.abs() > 1e-9) {
            let edge = (v.abs(), a, b, v < 0.0);
            for g in [a, b] {
                let e = best.entry(g).or_insert(edge);
                if edge.0 > e.0 || (edge.0 == e.0 && (a, b) < (e.1, e.2)) {
                    *e = edge;
                }
            }
        }
        let mut edges: Vec<(f64, usize, usize, bool)> = best.into_values().collect();
        edges.sort_by(|x, y| x.1.cmp(&y.1).then(x.2.cmp(&y.2)));
        edges.dedup_by(|x, y| (x.1, x.2) == (y.1, y.2));
        if edges.is_empty() {
            break;
        }
        let mut joined = SignedForest::new(z);
        joined.join_all(&mut edges);
        for i in 0..z {
            let (root, flip) = joined.find(group[i]);
            if flip {
                normals[i] = -normals[i];
                flipped[i] = !flipped[i];
            }
            group[i] = root;
        }
    }
    let mut outward = vec![0.0; z];
    for i in 0..z {
        outward[group[i]] += normals[i].dot(points[i] - com);
    }
    for i in 0..z {
        if outward[group[i]] < 0.0 {
            normals[i] = -normals[i];
        }
    }
}

/// A union-find whose members each know whether their sign differs from their root's.
struct SignedForest {
    parent: Vec<usize>,
    /// Whether a member's sign differs from its parent's.
    differs: Vec<bool>,
}

impl SignedForest {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
            differs: vec![false; n],
        }
    }

    /// The root of `i`'s tree and whether `i`'s sign differs from it (paths compressed).
    fn find(&mut self, i: usize) -> (usize, bool) {
        let mut path = Vec::new();
        let mut at = i;
        while self.parent[at] != at {
            path.push(at);
            at = self.parent[at];
        }
        let root = at;
        let mut flip = false;
        for &k in path.iter().rev() {
            flip ^= self.differs[k];
            self.differs[k] = flip;
            self.parent[k] = root;
        }
        (root, i != root && self.differs[i])
    }

    /// Joins along `edges` (weight, a, b, whether a's and b's signs differ), the heaviest
    /// first; an edge within one tree is dropped.
    fn join_all(&mut self, edges: &mut [(f64, usize, usize, bool)]) {
        edges.sort_by(|x, y| y.0.total_cmp(&x.0));
        for &(_, a, b, differ) in edges.iter() {
            let (ra, fa) = self.find(a);
            let (rb, fb) = self.find(b);
            if ra != rb {
                self.parent[rb] = ra;
                self.differs[rb] = fa ^ fb ^ differ;
            }
        }
    }
}

/// Angle in [0, π] between two non-zero vectors (atan2: accurate near 0 and π).
pub(crate) fn angle3(a: Vec3, b: Vec3) -> f64 {
    if a == Vec3::ZERO || b == Vec3::ZERO {
        return 0.0;
    }
    a.cross(b).length().atan2(a.dot(b))
}

/// Whether `points` near `center` lie on parallel sheets, two or more (both faces of a thin
/// wall, two parts across a narrow gap, a plate's far face beyond), and if so their common
/// normal and the sheets' offsets along it from `center`. From `normal`, three rounds of:
/// split the offsets into sheets ([`levels`]) or else in two, refit the normal to the points
/// each taken from its sheet's mean, as if the sheets were one (a plane fit through two
/// sheets tilts by up to 25° where their points lie apart along them). The sheets must hold
/// [`SHEET_SHARE`] of the points (a rim between them may hold the rest).
fn two_sheets(center: Vec3, points: &[Vec3], normal: Vec3, floor: f64) -> Option<Sheets> {
    if points.len() < 2 * SHEET_POINTS {
        return None;
    }
    let reach = points
        .iter()
        .map(|&q| (q - center).length())
        .fold(0.0, f64::max);
    let offsets = |n: Vec3| -> (Vec<usize>, Vec<f64>) {
        let d: Vec<f64> = points.iter().map(|&q| (q - center).dot(n)).collect();
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| d[a].total_cmp(&d[b]));
        let sorted = order.iter().map(|&k| d[k]).collect();
        (order, sorted)
    };
    let mut n = normal;
    for round in 0..3 {
        let (order, d) = offsets(n);
        let mut parts = levels(&d, floor, reach);
        if parts.len() < 2 {
            let k = two_means_least(&d, SHEET_POINTS)?;
            // No hint of two sheets along the first normal (parts less than twice their
            // spread apart): one sheet, without the refits (most points of most clouds).
            let (lo, hi) = d.split_at(k);
            let spread = robust_spread(lo).max(robust_spread(hi)).max(floor);
            if round == 0 && hi[hi.len() / 2] - lo[lo.len() / 2] < 2.0 * spread {
                return None;
            }
            parts = vec![0..k, k..d.len()];
        }
        let mut cov = nalgebra::Matrix3::<f64>::zeros();
        for part in parts {
            let ids = &order[part];
            let m = ids.iter().map(|&j| points[j]).sum::<Vec3>() / ids.len() as f64;
            for &j in ids {
                let e = points[j] - m;
                let v = nalgebra::Vector3::new(e.x, e.y, e.z);
                cov += v * v.transpose();
            }
        }
        let eig = nalgebra::SymmetricEigen::new(cov);
        let c = eig.eigenvectors.column(eig.eigenvalues.imin());
        let refit = Vec3::new(c[0], c[1], c[2]).normalize_or_zero();
        if refit == Vec3::ZERO {
            return None;
        }
        n = if refit.dot(n) < 0.0 { -refit } else { refit };
    }
    let (_, d) = offsets(n);
    let parts = levels(&d, floor, reach);
    if parts.len() < 2 {
        return None;
    }
    let all: Vec<f64> = parts.iter().map(|r| d[(r.start + r.end) / 2]).collect();
    // The point's own sheet and up to two on either side.
    let own = (0..all.len())
        .min_by(|&a, &b| all[a].abs().total_cmp(&all[b].abs()))
        .unwrap_or(0);
    // The own sheet must be one: two smeared together (a normal still tilted) spread wider.
    if robust_spread(&d[parts[own].clone()]) > SHEET_SMEAR * reach {
        return None;
    }
    let lo = own.saturating_sub(2);
    let hi = (own + 3).min(all.len());
    let mut sheets = Sheets {
        normal: n,
        offsets: [f64::NAN; 5],
        count: hi - lo,
        own: own - lo,
    };
    sheets.offsets[..hi - lo].copy_from_slice(&all[lo..hi]);
    let beside = d.iter().filter(|&&x| sheets.level(x).is_some()).count();
    (beside as f64 >= SHEET_SHARE * d.len() as f64).then_some(sheets)
}

/// Sorted offsets split into sheets: split in two (least squares) while the two parts lie
/// more than [`LAYER_RATIO`] times their larger spread apart (σ, robustly: 1.4826 × the
/// median absolute deviation, so that a rim's few points between them do not widen it; at
/// least `floor`, as a noise-free plane has none) and their medians more than
/// [`SHEET_LEAST`] of `reach`, each with [`SHEET_POINTS`] or more. The index ranges of the
/// sheets, in order.
fn levels(d: &[f64], floor: f64, reach: f64) -> Vec<std::ops::Range<usize>> {
    fn split(d: &[f64], at: usize, floor: f64, reach: f64, out: &mut Vec<std::ops::Range<usize>>) {
        let whole = at..at + d.len();
        let Some(k) = two_means_least(d, SHEET_POINTS) else {
            out.push(whole);
            return;
        };
        let (lo, hi) = d.split_at(k);
        let gap = hi[hi.len() / 2] - lo[lo.len() / 2];
        let spread = robust_spread(lo).max(robust_spread(hi));
        if gap > LAYER_RATIO * spread.max(floor) && gap > SHEET_LEAST * reach {
            split(lo, at, floor, reach, out);
            split(hi, at + k, floor, reach, out);
        } else {
            out.push(whole);
        }
    }
    let mut out = Vec::new();
    split(d, 0, floor, reach, &mut out);
    out
}

/// The spread of sorted values, robustly: 1.4826 × their median absolute deviation (σ of a
/// normal law).
fn robust_spread(sorted: &[f64]) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let median = sorted[sorted.len() / 2];
    let mut dev: Vec<f64> = sorted.iter().map(|x| (x - median).abs()).collect();
    dev.sort_by(f64::total_cmp);
    1.4826 * dev[dev.len() / 2]
}

/// Parallel sheets found by [`two_sheets`]: the center's own and up to two on either side,
/// as offsets along `normal` from the center given (a point, or a voxel block's mean).
#[derive(Debug, Clone, Copy)]
struct Sheets {
    normal: Vec3,
    /// The sheets' median offsets, in order; the first `count` are set.
    offsets: [f64; 5],
    count: usize,
    /// Which of them is the point's own.
    own: usize,
}

impl Sheets {
    /// The sheet an offset lies on: within a quarter of the distance to the next sheet of
    /// its nearest sheet's median; `None` between sheets.
    fn level(&self, d: f64) -> Option<usize> {
        let o = &self.offsets[..self.count];
        let l = (0..o.len()).min_by(|&a, &b| (d - o[a]).abs().total_cmp(&(d - o[b]).abs()))?;
        let next = [l.checked_sub(1), (l + 1 < o.len()).then_some(l + 1)]
            .into_iter()
            .flatten()
            .map(|m| (o[m] - o[l]).abs())
            .fold(f64::INFINITY, f64::min);
        ((d - o[l]).abs() <= 0.25 * next).then_some(l)
    }

    /// Where a neighbour at offset `d` lies, seen from the point: on its sheet
    /// (`Some(false)`), on the next sheet on either side (`Some(true)`), or elsewhere,
    /// between sheets or farther (`None`).
    fn side(&self, d: f64) -> Option<bool> {
        match self.level(d)? {
            l if l == self.own => Some(false),
            l if l.abs_diff(self.own) == 1 => Some(true),
            _ => None,
        }
    }
}

/// Where sorted values split in two with the least sum of squares about the two means: the
/// index of the first value of the upper part (`None` for fewer than two values).
fn two_means(sorted: &[f64]) -> Option<usize> {
    two_means_least(sorted, 1)
}

/// [`two_means`] with at least `least` values in each part (`None` when there are fewer
/// than twice as many).
fn two_means_least(sorted: &[f64], least: usize) -> Option<usize> {
    let n = sorted.len();
    let least = least.max(1);
    if n < 2 * least {
        return None;
    }
    let (mut s1, mut s2) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for k in 0..n {
        s1[k + 1] = s1[k] + sorted[k];
        s2[k + 1] = s2[k] + sorted[k] * sorted[k];
    }
    let ss = |a: usize, b: usize| {
        let m = (b - a) as f64;
        (s2[b] - s2[a]) - (s1[b] - s1[a]).powi(2) / m
    };
    (least..=n - least).min_by(|&a, &b| (ss(0, a) + ss(a, n)).total_cmp(&(ss(0, b) + ss(b, n))))
}

/// Surface variation (see [`PlaneFit`]) below which a point's neighbourhood is taken for one
/// sheet without looking for more: 0.2 mm of noise on a plane sampled 1.5 mm apart stays
/// near 0.01; two sheets 1 mm apart in a neighbourhood 3 mm across are above 0.04.
const SHEET_VARIATION: f64 = 0.02;

/// The least share of a neighbourhood's offsets on its sheets (within a quarter of the
/// distance to the next of a sheet's median) for [`two_sheets`] to see sheets: a rim between
/// them may hold the rest.
const SHEET_SHARE: f64 = 0.75;

/// The fewest points on each sheet for [`levels`] to part them.
const SHEET_POINTS: usize = 3;

/// The least distance between two sheets, as a share of the neighbourhood's reach, for
/// [`levels`] to part them (0.45 mm in a neighbourhood reaching 3 mm). At a tenth, a sphere of
/// 5 cm sampled 3 mm apart with 0.2 mm of noise showed two sheets here and there.
const SHEET_LEAST: f64 = 0.15;

/// The largest spread of a point's own sheet, as a share of the neighbourhood's reach, for
/// [`two_sheets`] to see sheets: two sheets smeared into one by a normal still tilted
/// spread wider.
const SHEET_SMEAR: f64 = 0.05;

/// |cos| of the largest turn between neighbours' normals within one patch of [`orient`]
/// (18°).
const PATCH_TURN: f64 = 0.95;

/// Largest |sin| of the angle between a step within one patch of [`orient`] and either
/// tangent plane (8.6°).
const PATCH_STEP: f64 = 0.15;

/// |cos| of the largest turn between two neighbours' normals that [`orient`] counts as along
/// a sheet (37°); beyond, as a fold.
const SHEET_TURN: f64 = 0.8;

/// The least height of each of two neighbours over the other's tangent plane, per unit of
/// their distance, for [`orient`] to read a fold between them.
const FOLD_SHARPNESS: f64 = 0.25;

/// |cos| of the largest angle between the normals of two points that [`orient`] counts as on
/// facing sheets (25°).
const SHEET_COS: f64 = 0.906;

/// How far apart along the normal, as a share of the voxel, a voxel's points must lie for
/// thinning to look for sheets among them (and at least [`LAYER_RATIO`] times the noise).
const VOXEL_PART: f64 = 0.3;

/// How many times wider than the spread on either side a gap between two sheets must be
/// (see [`levels`]).
const LAYER_RATIO: f64 = 5.0;

/// Voxel keys for thinning, a voxel's points on two sheets (both faces of a wall thinner than
/// the voxel, two parts across a narrow gap) told apart by their sheet: the points of the
/// voxel and its six face neighbours lie on two sheets or more (see [`two_sheets`]). Averaged
/// together they would make one point in the wall's middle, with no side of its own.
fn layered_voxel_keys(points: &[Vec3], lo: Vec3, v: f64) -> Vec<([i64; 3], u8)> {
    use rayon::prelude::*;
    use std::collections::HashMap;
    let voxels: Vec<[i64; 3]> = points.iter().map(|&p| voxel_key(p - lo, v)).collect();
    let mut members: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, key) in voxels.iter().enumerate() {
        members.entry(*key).or_default().push(i as u32);
    }
    let floor = SHIFT_RMS_FLOOR * v;
    // Each voxel of two points or more with the plane through it and its six face
    // neighbours.
    let blocks: Vec<(&Vec<u32>, Vec<Vec3>, PlaneFit)> = members
        .par_iter()
        .filter(|(_, own)| own.len() >= 2)
        .map(|(key, own)| {
            let mut block: Vec<Vec3> = Vec::new();
            for (axis, step) in [(0, 0), (0, -1), (0, 1), (1, -1), (1, 1), (2, -1), (2, 1)] {
                let mut k = *key;
                k[axis] = k[axis].wrapping_add(step);
                if let Some(m) = members.get(&k) {
                    block.extend(m.iter().map(|&i| points[i as usize]));
                }
            }
            let fit = plane_fit(block.iter().copied());
            (own, block, fit)
        })
        .collect();
    // The sensor's noise: the median residual of the blocks that lie flat on one sheet.
    let mut flat: Vec<f64> = blocks
        .iter()
        .filter(|(_, _, f)| f.variation <= SHIFT_VARIATION)
        .map(|(_, _, f)| f.rms)
        .collect();
    flat.sort_by(f64::total_cmp);
    let noise = flat.get(flat.len() / 2).copied().unwrap_or(0.0);
    let apart = (VOXEL_PART * v).max(LAYER_RATIO * noise);
    let layers: Vec<(u32, u8)> = blocks
        .par_iter()
        .flat_map_iter(|(own, block, fit)| {
            let offset = |i: u32, n: Vec3| (points[i as usize] - fit.mean).dot(n);
            let d: Vec<f64> = own.iter().map(|&i| offset(i, fit.normal)).collect();
            let (lo, hi) = d
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                });
            // The voxel's points close along the block's normal, or the block flat: one
            // sheet, averaged.
            if hi - lo <= apart || fit.variation <= SHIFT_VARIATION {
                return Vec::new();
            }
            match two_sheets(fit.mean, block, fit.normal, floor) {
                // Between sheets: a rim's point, kept apart from both.
                Some(sh) => own
                    .iter()
                    .map(|&i| {
                        (
                            i,
                            sh.level(offset(i, sh.normal)).map_or(u8::MAX, |l| l as u8),
                        )
                    })
                    .collect(),
                // Beside an edge the block holds more than the sheets (a 1 mm wall's side):
                // the voxel's own points still part when they lie farther apart along the
                // block's normal than noise would put them.
                None => {
                    let mut sorted = d.clone();
                    sorted.sort_by(f64::total_cmp);
                    let Some(k) = two_means(&sorted) else {
                        return Vec::new();
                    };
                    let cut = 0.5 * (sorted[k - 1] + sorted[k]);
                    if sorted[k] - sorted[k - 1] <= apart {
                        return Vec::new();
                    }
                    own.iter()
                        .zip(&d)
                        .map(|(&i, &x)| (i, u8::from(x > cut)))
                        .collect()
                }
            }
        })
        .collect();
    let mut keys: Vec<([i64; 3], u8)> = voxels.into_iter().map(|k| (k, 0)).collect();
    for (i, layer) in layers {
        keys[i as usize].1 = layer;
    }
    keys
}

/// Surface variation above which a point's normal is taken from a shifted neighbourhood
/// (see `pca_normals`): at 0.5 mm noise and 16 neighbours a sphere of radius 3 cm stays
/// below it, points within a neighbourhood of a box's edge are above.
const SHIFT_VARIATION: f64 = 0.04;
/// The least plane residual the shifted-neighbourhood test allows, as a share of R: a
/// noise-free face fits with an RMS of 0, and a point on it would fail by rounding.
const SHIFT_RMS_FLOOR: f64 = 1e-4;

/// A least-squares plane through points.
struct PlaneFit {
    /// Unit normal (unoriented): the eigenvector of the covariance's smallest eigenvalue.
    normal: Vec3,
    /// The points' mean, on the plane.
    mean: Vec3,
    /// Surface variation λ_min / (λ₁ + λ₂ + λ₃): 0 on a plane, up to 1/3.
    variation: f64,
    /// RMS distance of the points from the plane, √(λ_min / count).
    rms: f64,
}

fn plane_fit(points: impl Iterator<Item = Vec3>) -> PlaneFit {
    let pts: Vec<Vec3> = points.collect();
    let mean = pts.iter().copied().sum::<Vec3>() / pts.len().max(1) as f64;
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in &pts {
        let d = *p - mean;
        let v = nalgebra::Vector3::new(d.x, d.y, d.z);
        cov += v * v.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let k = eig.eigenvalues.imin();
    let v = eig.eigenvectors.column(k);
    let smallest = eig.eigenvalues[k].max(0.0);
    let total = eig.eigenvalues.iter().map(|l| l.max(0.0)).sum::<f64>();
    PlaneFit {
        normal: Vec3::new(v[0], v[1], v[2]).normalize_or_zero(),
        mean,
        variation: if total > 0.0 { smallest / total } else { 0.0 },
        rms: (smallest / pts.len().max(1) as f64).sqrt(),
    }
}

/// The finest voxel size (to within 1 %) whose grid leaves at most `cap` occupied voxels:
/// bracketed by 1.5× steps from an estimate, then bisected on a log scale.
fn voxel_for(points: &[Vec3], cap: usize) -> f64 {
    let (lo, hi) = bounds(points);
    let extent = (hi - lo).max_element().max(1e-9);
    // A closed surface of extent e at voxel v occupies about 6 (e / v)² voxels.
    let v = extent * (6.0 / cap.max(1) as f64).sqrt();
    let fits = |v: f64| occupied(points, lo, extent, v) <= cap;
    let (mut fine, mut coarse) = if fits(v) { (v / 1.5, v) } else { (v, v * 1.5) };
    while fits(fine) && fine > extent * 1e-6 {
        coarse = fine;
        fine /= 1.5;
    }
    while !fits(coarse) {
        fine = coarse;
        coarse *= 1.5;
    }
    for _ in 0..6 {
        let mid = (fine * coarse).sqrt();
        if fits(mid) {
            coarse = mid;
        } else {
            fine = mid;
        }
    }
    coarse
}

/// The low and high corners of the points' bounding box. Voxels are counted from the low
/// corner, so that thinning does not depend on where the cloud is.
fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// A point's exact coordinates as a sortable key (−0 and +0 alike).
/// How many of the points differ (bit for bit, −0 and 0 alike).
fn distinct_count(points: impl Iterator<Item = [f64; 3]>) -> usize {
    let mut keys: Vec<[u64; 3]> = points.map(exact_key).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

fn exact_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|v| (v + 0.0).to_bits())
}

fn voxel_key(p: Vec3, v: f64) -> [i64; 3] {
    [
        (p.x / v).floor() as i64,
        (p.y / v).floor() as i64,
        (p.z / v).floor() as i64,
    ]
}

/// Occupied voxels of size `v`. Called a dozen times per thinning: the three cell indices,
/// counted from the cloud's low corner, are packed in one `u64` (21 bits each) when they fit,
/// which sorts several times faster than the triples.
fn occupied(points: &[Vec3], lo: Vec3, extent: f64, v: f64) -> usize {
    const BITS: u32 = 21;
    if extent / v < f64::from(1u32 << BITS) - 2.0 {
        let cell = |x: f64, l: f64| ((x - l) / v).floor().max(0.0) as u64;
        let mut keys: Vec<u64> = points
            .iter()
            .map(|p| (cell(p.x, lo.x) << (2 * BITS)) | (cell(p.y, lo.y) << BITS) | cell(p.z, lo.z))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        return keys.len();
    }
    let mut keys: Vec<[i64; 3]> = points.iter().map(|p| voxel_key(*p - lo, v)).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.len()
}

type Downsampled = (Vec<Vec3>, Option<Vec<Vec3>>, Vec<usize>, Vec<usize>);

/// One point per group of points with the same key (a voxel, a voxel's sheet, or the exact
/// coordinates): the mean of its points (and of their normals), with maps to and from the
/// caller's points.
fn group<K: Ord + Copy>(points: &[Vec3], normals: Option<&[Vec3]>, keys: &[K]) -> Downsampled {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by_key(|&i| keys[i]);
    let mut out = Vec::new();
    let mut out_normals = normals.map(|_| Vec::new());
    let mut source = Vec::new();
    let mut of_source = vec![0; points.len()];
    for group in order.chunk_by(|&a, &b| keys[a] == keys[b]) {
        let mean = group.iter().map(|&i| points[i]).sum::<Vec3>() / group.len() as f64;
        let nearest = group
            .iter()
            .copied()
            .min_by(|&a, &b| {
                (points[a] - mean)
                    .length_squared()
                    .total_cmp(&(points[b] - mean).length_squared())
            })
            .unwrap_or(group[0]);
        for &i in group {
            of_source[i] = out.len();
        }
        if let (Some(on), Some(ns)) = (out_normals.as_mut(), normals) {
            let n = group
                .iter()
                .map(|&i| ns[i])
                .sum::<Vec3>()
                .normalize_or_zero();
            on.push(if n == Vec3::ZERO { ns[nearest] } else { n });
        }
        out.push(mean);
        source.push(nearest);
    }
    (out, out_normals, source, of_source)
}

/// The indices [`CloudSurface::points_within`] gives.
#[derive(Debug)]
pub enum PointsWithin {
    /// Every point.
    All(std::ops::Range<usize>),
    /// Those a radius query found.
    Some(std::vec::IntoIter<usize>),
}

impl Iterator for PointsWithin {
    type Item = usize;

    #[inline]
    fn next(&mut self) -> Option<usize> {
        match self {
            Self::All(r) => r.next(),
            Self::Some(v) => v.next(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Points spread evenly over a sphere (a Fibonacci lattice), with optional noise.
    fn sphere(n: usize, r: f64, c: [f64; 3], noise: f64, rng: &mut SplitMix64) -> Vec<[f64; 3]> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let rho = (1.0 - y * y).sqrt();
                let t = golden * i as f64;
                let rr = r + noise * rng.normal();
                [
                    c[0] + rr * rho * t.cos(),
                    c[1] + rr * y,
                    c[2] + rr * rho * t.sin(),
                ]
            })
            .collect()
    }

    fn cloud(points: Vec<[f64; 3]>) -> CloudSurface {
        CloudSurface::new(
            &CloudInput {
                points,
                normals: None,
                center_of_mass: None,
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::default(),
            &FeatureSettings::default(),
            false,
        )
        .unwrap()
    }

    /// A sampled cloud's surface with estimated normals, not completed.
    fn estimated(cloud: &crate::sim::SampledCloud) -> CloudSurface {
        CloudSurface::new(
            &cloud.input,
            &Sampling::default(),
            &FeatureSettings::default(),
            false,
        )
        .unwrap()
    }

    /// A box ×1.8 as the three-finger hand sees it, 5,000 points, 0.5 mm noise.
    fn sampled_box(seed: u64) -> (crate::sim::SampledCloud, CloudSurface) {
        let mut rng = SplitMix64::new(seed);
        let solid = crate::sim::Solid::Cuboid {
            size: [0.09, 0.072, 0.108],
        };
        let cloud = crate::sim::sample_cloud(solid, 5000, 0.0005, None, &mut rng);
        let s = estimated(&cloud);
        (cloud, s)
    }

    #[test]
    fn normals_beside_a_box_edge_are_the_face_normals() {
        // Plain PCA over 16 neighbours leaves about 18 % of these normals more than 20° off
        // (a band along every edge, 45° off on it); the shifted neighbourhoods under 3 % on
        // these draws (the test allows 6 %).
        for seed in [3, 4] {
            let (cloud, s) = sampled_box(seed);
            let off = (0..s.len())
                .filter(|&i| {
                    let truth = vec3(&cloud.normals[s.source_index(i)]);
                    angle3(s.normal(i), truth) > 20f64.to_radians()
                })
                .count();
            assert!(
                off * 100 < s.len() * 6,
                "{off} of {} normals more than 20° off",
                s.len()
            );
        }
    }

    #[test]
    fn normals_spread_little_on_faces_and_much_at_edges() {
        let (cloud, s) = sampled_box(5);
        let place = |v: [f64; 3]| {
            let r = cloud.rotation * nalgebra::Vector3::new(v[0], v[1], v[2]);
            Vec3::new(r.x, r.y, r.z) + cloud.offset
        };
        let nearest = |v: [f64; 3]| {
            let q = place(v);
            (0..s.len())
                .min_by(|&a, &b| {
                    (s.points[a] - q)
                        .length_squared()
                        .total_cmp(&(s.points[b] - q).length_squared())
                })
                .unwrap()
        };
        // A thumb on the middle of the +x face, two fingers on the −x face.
        let faces = [
            nearest([0.045, 0.0, 0.0]),
            nearest([-0.045, 0.02, 0.0]),
            nearest([-0.045, -0.02, 0.0]),
        ];
        assert!(s.force_closure(&faces, 0.5));
        assert!(s.robust_force_closure(&faces, 0.5));
        for &i in &faces {
            assert!(s.normal_spread(i) < 0.2, "{}", s.normal_spread(i));
        }
        // The same hand on three edges: the +x face's edge with +y, the −x face's edges
        // with +z and −z.
        let edges = [
            nearest([0.045, 0.036, 0.0]),
            nearest([-0.045, 0.0, 0.054]),
            nearest([-0.045, 0.0, -0.054]),
        ];
        // Their cones narrow to nothing (atan 0.5 ≈ 0.46 rad), so no set of them is robust.
        for &i in &edges {
            assert!(s.normal_spread(i) > 0.6, "{}", s.normal_spread(i));
        }
    }

    #[test]
    fn normals_of_a_sampled_sphere_point_outward_within_five_degrees() {
        let mut rng = SplitMix64::new(3);
        let c = [0.1, -0.2, 0.3];
        let s = cloud(sphere(3000, 0.05, c, 0.0002, &mut rng));
        let centre = vec3(&c);
        let mut worst: f64 = 0.0;
        for i in 0..s.len() {
            let radial = (s.points[i] - centre).normalize();
            worst = worst.max(angle3(s.normal(i), radial).to_degrees());
        }
        assert!(
            worst < 5.0,
            "worst normal is {worst:.2}° off the radial direction"
        );
    }

    #[test]
    fn invalid_clouds_name_the_field() {
        let mut rng = SplitMix64::new(1);
        let good = sphere(50, 0.05, [0.0; 3], 0.0, &mut rng);
        let build = |input: CloudInput| {
            CloudSurface::new(
                &input,
                &Sampling::default(),
                &FeatureSettings::default(),
                false,
            )
            .map(|_| ())
            .map_err(|e| e.field().to_string())
        };
        let mut nan = good.clone();
        nan[7][2] = f64::NAN;
        let input = |points: Vec<[f64; 3]>| CloudInput {
            points,
            normals: None,
            center_of_mass: None,
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        };
        assert_eq!(build(input(nan)), Err("points[7][2]".into()));
        assert_eq!(build(input(vec![[0.0; 3]; 40])), Err("points".into()));
        let mut short = input(good.clone());
        short.normals = Some(vec![[0.0, 0.0, 1.0]; 3]);
        assert_eq!(build(short), Err("normals".into()));
        let mut zero = input(good.clone());
        let mut ns = vec![[0.0, 0.0, 1.0]; good.len()];
        ns[4] = [0.0; 3];
        zero.normals = Some(ns);
        assert_eq!(build(zero), Err("normals[4]".into()));
        let mut com = input(good.clone());
        com.center_of_mass = Some([0.0, f64::INFINITY, 0.0]);
        assert_eq!(build(com), Err("center_of_mass[1]".into()));
        assert_eq!(build(input(good)), Ok(()));
    }

    #[test]
    fn normals_point_outward_where_the_surface_faces_the_center_of_mass() {
        use crate::sim::{COMPOUNDS, sample_cloud};
        let mut rng = SplitMix64::new(12);
        // The torus's inner ring and the mug's inside face the center of mass; the pan is a
        // thin wall whose two faces are millimetres apart.
        for solid in [COMPOUNDS[0], COMPOUNDS[1], COMPOUNDS[2]] {
            let cloud = sample_cloud(solid, 5000, 0.0002, None, &mut rng);
            let s = estimated(&cloud);
            let agree = (0..s.len())
                .filter(|&i| {
                    let truth = vec3(&cloud.normals[s.source_index(i)]);
                    s.normal(i).dot(truth) > 0.0
                })
                .count();
            assert!(
                agree * 100 >= s.len() * 97,
                "{}: {agree} of {} normals outward",
                solid.name(),
                s.len()
            );
        }
    }

    #[test]
    fn a_grasp_on_a_mirrored_point_is_not_vouched_for_and_a_seen_one_is() {
        let mut rng = SplitMix64::new(8);
        let c = [0.0, 0.0, 0.0];
        let seen: Vec<[f64; 3]> = sphere(3000, 0.04, c, 0.0002, &mut rng)
            .into_iter()
            .filter(|p| p[1] > 0.0)
            .collect();
        let s = CloudSurface::new(
            &CloudInput {
                points: seen,
                normals: None,
                center_of_mass: Some(c),
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::default(),
            &FeatureSettings::default(),
            true,
        )
        .unwrap();
        let nearest = |p: Vec3, observed: bool| {
            (0..s.len())
                .filter(|&i| s.is_observed(i) == observed)
                .min_by(|&a, &b| {
                    (s.points[a] - p)
                        .length()
                        .total_cmp(&(s.points[b] - p).length())
                })
                .unwrap()
        };
        // Across the sphere along x, both seen (y > 0 side, just off the rim).
        let a = nearest(Vec3::new(0.04, 0.01, 0.0), true);
        let b = nearest(Vec3::new(-0.04, 0.01, 0.0), true);
        let seen_q = s.vouched_quality(&[a, b], 0.5);
        assert!(seen_q.force_closure, "{seen_q:?}");
        // 14° off antipodal (the rim of the view is 1 cm off the equator): half the friction
        // is needed, the margin is about a half.
        assert!(
            seen_q.confidence > 0.2 && seen_q.confidence < 0.7,
            "{seen_q:?}"
        );
        // Along y: the far contact is on the mirrored hidden side. The estimate closes; the
        // planner cannot vouch for it, and the unseen contact halves its factor (at most
        // √½ for two contacts).
        let front = nearest(Vec3::new(0.0, 0.04, 0.0), true);
        let back = nearest(Vec3::new(0.0, -0.04, 0.0), false);
        assert!(s.quality(&[front, back], 0.5).force_closure);
        let mirrored_q = s.vouched_quality(&[front, back], 0.5);
        assert!(!mirrored_q.force_closure, "{mirrored_q:?}");
        assert!(
            mirrored_q.confidence > 0.0 && mirrored_q.confidence <= 0.5f64.sqrt() + 1e-9,
            "{mirrored_q:?}"
        );
        // Two contacts on one side close nothing: no confidence.
        let side = nearest(Vec3::new(0.03, 0.03, 0.0), true);
        let q = s.vouched_quality(&[a, side], 0.5);
        assert!(!q.force_closure && q.confidence == 0.0, "{q:?}");
    }

    #[test]
    fn a_single_view_gets_its_hidden_side_mirrored_through_the_center() {
        let mut rng = SplitMix64::new(8);
        let c = [0.1, -0.2, 0.3];
        // The half of a sphere a camera on +y sees.
        let seen: Vec<[f64; 3]> = sphere(3000, 0.04, c, 0.0002, &mut rng)
            .into_iter()
            .filter(|p| p[1] > c[1])
            .collect();
        let build = |com: Option<[f64; 3]>, complete: bool| {
            CloudSurface::new(
                &CloudInput {
                    points: seen.clone(),
                    normals: None,
                    center_of_mass: com,
                    viewpoint: None,
                    support: None,
                    keep_out: Vec::new(),
                },
                &Sampling::default(),
                &FeatureSettings::default(),
                complete,
            )
            .unwrap()
        };
        let s = build(Some(c), true);
        assert!(s.is_one_sided());
        assert_eq!(s.observed_len(), seen.len());
        let added = s.len() - s.observed_len();
        // Near the rim of the view the mirror lands on seen points and is skipped.
        assert!(
            added > seen.len() * 8 / 10,
            "{added} of {} mirrored",
            seen.len()
        );
        let centre = vec3(&c);
        for i in s.observed_len()..s.len() {
            let p = s.points[i];
            assert!(!s.is_observed(i));
            assert!(p.y < centre.y + 0.002, "a mirrored point on the seen side");
            assert!(((p - centre).length() - 0.04).abs() < 0.002);
            let out = (p - centre).normalize();
            assert!(s.normal(i).dot(out) > 0.95, "mirrored normal not outward");
        }
        // Whole, the sphere is no longer one-sided; R is the sphere's.
        let mean = s.normals[0].iter().copied().sum::<Vec3>() / s.len() as f64;
        assert!(mean.length() < 0.1, "{mean}");
        assert!((s.radius() - 0.04).abs() < 0.002);
        // A center of mass 1 cm off the sphere's center across the view (x) would put a
        // strip of the mirror outside the silhouette the camera saw: that strip is dropped,
        // the rest kept (checked to fail when every mirrored point is kept).
        let off = build(Some([c[0] + 0.01, c[1], c[2]]), true);
        let kept = off.len() - off.observed_len();
        assert!(
            kept > added / 2 && kept < added * 9 / 10,
            "{kept} of {added}"
        );
        for i in off.observed_len()..off.len() {
            let p = off.points[i] - centre;
            let across = (p.x * p.x + p.z * p.z).sqrt();
            // Within two point spacings (about 5 mm here) of the silhouette.
            assert!(across < 0.047, "a mirrored point {across} m off the axis");
        }
        // Without the center, or without completion, nothing is added.
        assert_eq!(build(None, true).len(), seen.len());
        assert_eq!(build(Some(c), false).len(), seen.len());
        // A whole sphere is not one-sided and gets nothing.
        let whole = CloudSurface::new(
            &CloudInput {
                points: sphere(3000, 0.04, c, 0.0002, &mut rng),
                normals: None,
                center_of_mass: Some(c),
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::default(),
            &FeatureSettings::default(),
            true,
        )
        .unwrap();
        assert!(!whole.is_one_sided());
        assert_eq!(whole.len(), whole.observed_len());
    }

    #[test]
    fn a_dense_cloud_is_downsampled_with_maps_both_ways() {
        let mut rng = SplitMix64::new(2);
        let pts = sphere(20_000, 0.05, [0.0; 3], 0.0, &mut rng);
        let s = CloudSurface::new(
            &CloudInput {
                points: pts.clone(),
                normals: None,
                center_of_mass: None,
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::Count(2000),
            &FeatureSettings::default(),
            false,
        )
        .unwrap();
        assert!(s.len() <= 2000 && s.len() > 1000, "{} points", s.len());
        assert_eq!(s.source_len(), 20_000);
        for i in (0..s.len()).step_by(97) {
            let src = s.source_index(i);
            assert_eq!(s.index_of_source(src), Some(i));
            assert!((vec3(&pts[src]) - s.points[i]).length() < 0.01);
        }
    }

    #[test]
    fn thinning_moves_with_the_cloud() {
        let mut rng = SplitMix64::new(5);
        // On a grid of 2⁻²⁰ m and moved by multiples of it, every coordinate and every
        // difference is exact: the same points must fall into the same voxels.
        let grid = |v: f64| (v * 1048576.0).round() / 1048576.0;
        let pts: Vec<[f64; 3]> = sphere(20_000, 0.05, [0.0; 3], 0.0002, &mut rng)
            .into_iter()
            .map(|p| p.map(grid))
            .collect();
        let shift = [12.5, -6.75, 0.125];
        let moved: Vec<[f64; 3]> = pts
            .iter()
            .map(|p| [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]])
            .collect();
        let (a, b) = (cloud(pts), cloud(moved));
        assert_eq!(a.len(), b.len());
        assert!(a.len() <= AUTO_CLOUD_FACTOR * 512, "{} points", a.len());
        let d = vec3(&shift);
        for i in 0..a.len() {
            assert_eq!(a.source_index(i), b.source_index(i));
            assert!((a.points[i] + d - b.points[i]).length() < 1e-9);
        }
    }

    #[test]
    fn the_neighbour_table_answers_as_a_query_does() {
        let mut rng = SplitMix64::new(6);
        let s = cloud(sphere(1500, 0.05, [0.0; 3], 0.0002, &mut rng));
        let sorted = |mut v: Vec<usize>| {
            v.sort_unstable();
            v
        };
        for radius in [0.006, 0.011, 0.006] {
            // The first radius is tabled, the second queried.
            for i in (0..s.len()).step_by(37) {
                let got: Vec<usize> = s
                    .near_point(i, radius)
                    .iter()
                    .map(|&k| k as usize)
                    .collect();
                assert_eq!(
                    sorted(got),
                    sorted(s.within(s.points[i], radius)),
                    "point {i}"
                );
            }
        }
        assert!(
            s.near
                .get()
                .is_some_and(|t| t.as_ref().is_some_and(|t| t.radius == 0.006))
        );
        // A ball holding the whole cloud is scanned point by point.
        let all = s.points_within(s.center_of_mass(), 2.0 * s.radius());
        assert!(matches!(all, PointsWithin::All(_)));
        assert_eq!(all.count(), s.len());
        // A smaller one is a query: what it gives lies within the radius.
        let (at, r) = (s.points()[0], 0.5 * s.radius());
        let some = s.points_within(at, r);
        assert!(matches!(some, PointsWithin::Some(_)));
        let some: Vec<usize> = some.collect();
        assert!(some.contains(&0) && some.len() < s.len());
        assert!(some.iter().all(|&k| (s.points()[k] - at).length() <= r));
    }

    #[test]
    fn exact_duplicates_become_one_point_with_a_sound_normal() {
        let mut rng = SplitMix64::new(4);
        let mut pts = sphere(300, 0.05, [0.0; 3], 0.0, &mut rng);
        let first = pts[0];
        pts.extend(std::iter::repeat_n(first, 20));
        let s = cloud(pts.clone());
        assert_eq!(s.len(), 300);
        assert_eq!(s.source_len(), 320);
        let at = s.index_of_source(0).unwrap();
        for copy in 300..320 {
            assert_eq!(s.index_of_source(copy), Some(at));
        }
        let radial = vec3(&first).normalize();
        assert!(angle3(s.normal(at), radial).to_degrees() < 10.0);
        // Huge and tiny given normals keep their direction.
        let mut normals = vec![[0.0, 0.0, 1.0]; 300];
        normals[5] = [1e200, 0.0, 0.0];
        normals[6] = [0.0, 1e-200, 0.0];
        let given = CloudSurface::new(
            &CloudInput {
                points: pts[..300].to_vec(),
                normals: Some(normals),
                center_of_mass: None,
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::default(),
            &FeatureSettings::default(),
            false,
        )
        .unwrap();
        assert_eq!(given.normal(5), Vec3::X);
        assert_eq!(given.normal(6), Vec3::Y);
    }

    /// A 4 cm cube's upper five faces as a camera above sees them, on a 20 cm table sampled
    /// every 4 mm around it.
    fn cube_on_table(rng: &mut SplitMix64) -> Vec<[f64; 3]> {
        let mut points = Vec::new();
        let mut jitter = |p: [f64; 3]| p.map(|v| v + rng.range(-0.0003, 0.0003));
        for a in 0..=20 {
            for b in 0..=20 {
                let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                points.push(jitter([u, v, 0.04]));
                points.push(jitter([u, 0.0, v]));
                points.push(jitter([0.0, u, v]));
            }
        }
        for a in -25..=35 {
            for b in -25..=35 {
                let (x, y) = (a as f64 * 0.004, b as f64 * 0.004);
                if !(0.0..=0.04).contains(&x) || !(0.0..=0.04).contains(&y) {
                    points.push(jitter([x, y, 0.0]));
                }
            }
        }
        points
    }

    #[test]
    fn a_detected_support_is_the_table_and_its_points_are_gone() {
        let mut rng = SplitMix64::new(3);
        let points = cube_on_table(&mut rng);
        let table_points = points.iter().filter(|p| p[2].abs() < 0.001).count();
        let input = CloudInput {
            points: points.clone(),
            normals: None,
            center_of_mass: None,
            viewpoint: Some([-0.3, -0.3, 0.4]),
            support: Some(Support::Detect),
            keep_out: Vec::new(),
        };
        let s = CloudSurface::new(
            &input,
            &Sampling::Count(100_000),
            &FeatureSettings::default(),
            false,
        )
        .unwrap();
        let plane = s.obstacles().support.expect("a plane");
        assert!(plane.normal.z > 0.999, "{plane:?}");
        assert!(plane.offset.abs() < 0.001, "{plane:?}");
        assert!(
            s.len() <= points.len() - table_points,
            "{} of {}",
            s.len(),
            points.len()
        );
        assert!(
            s.points().iter().all(|p| p.z > SUPPORT_INLIER),
            "no table point is left"
        );
        // The removed points map to nothing; the cube's still map to themselves.
        let first_table = points
            .iter()
            .position(|p| p[2].abs() < 0.001 && p[0] < -0.01)
            .unwrap();
        assert_eq!(s.index_of_source(first_table), None);
        assert!(s.index_of_source(0).is_some());
        // With the camera below the table the table does not qualify (the camera must be on
        // the object's side); the cube's top, seen from below, holds too few points.
        let under = CloudInput {
            viewpoint: Some([0.02, 0.02, -0.5]),
            ..input.clone()
        };
        let err = CloudSurface::new(
            &under,
            &Sampling::Count(100_000),
            &FeatureSettings::default(),
            false,
        )
        .unwrap_err();
        assert_eq!(err.field(), "support");
    }

    #[test]
    fn a_given_support_must_have_the_object_on_its_free_side() {
        let mut rng = SplitMix64::new(4);
        let points = sphere(200, 0.03, [0.0, 0.0, 0.03], 0.0, &mut rng);
        let with = |support: Support, keep_out: Vec<[[f64; 3]; 2]>| {
            CloudSurface::new(
                &CloudInput {
                    points: points.clone(),
                    normals: None,
                    center_of_mass: None,
                    viewpoint: None,
                    support: Some(support),
                    keep_out,
                },
                &Sampling::default(),
                &FeatureSettings::default(),
                false,
            )
            .map(|s| s.obstacles().clone())
            .map_err(|e| e.field().to_string())
        };
        let up = with(Support::Plane([0.0, 0.0, 2.0, 0.0]), Vec::new()).unwrap();
        assert_eq!(up.support.unwrap().normal, Vec3::Z);
        assert_eq!(
            with(Support::Plane([0.0, 0.0, -1.0, 0.0]), Vec::new()).unwrap_err(),
            "support.plane"
        );
        assert_eq!(
            with(Support::Plane([0.0, 0.0, 0.0, 1.0]), Vec::new()).unwrap_err(),
            "support.plane"
        );
        assert_eq!(
            with(Support::Plane([0.0, 0.0, 1.0, f64::NAN]), Vec::new()).unwrap_err(),
            "support.plane[3]"
        );
        assert_eq!(
            with(
                Support::Plane([0.0, 0.0, 1.0, 0.0]),
                vec![
                    [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]],
                    [[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]
                ]
            )
            .unwrap_err(),
            "keep_out[1]"
        );
    }

    #[test]
    fn a_single_view_on_a_table_without_a_center_gets_one_and_its_hidden_side() {
        let mut rng = SplitMix64::new(5);
        // The cube's three faces a camera above and in front sees, no table points.
        let points: Vec<[f64; 3]> = cube_on_table(&mut rng)
            .into_iter()
            .filter(|p| p[2] > 0.001)
            .collect();
        let view = |support: Option<Support>| {
            CloudSurface::new(
                &CloudInput {
                    points: points.clone(),
                    normals: None,
                    center_of_mass: None,
                    viewpoint: Some([-0.3, -0.3, 0.4]),
                    support,
                    keep_out: Vec::new(),
                },
                &Sampling::Count(100_000),
                &FeatureSettings::default(),
                true,
            )
            .unwrap()
        };
        let s = view(Some(Support::Plane([0.0, 0.0, 1.0, 0.0])));
        assert!(s.is_center_estimated());
        let c = s.center_of_mass();
        assert!((c - Vec3::splat(0.02)).length() < 0.004, "{c:?}");
        assert!(
            s.len() > s.observed_len() + s.observed_len() / 2,
            "the hidden side is added"
        );
        // Every mirrored point is on the far faces, within 4 mm of the true cube.
        for p in &s.points()[s.observed_len()..] {
            let off = [p.x, p.y, p.z]
                .iter()
                .map(|&v| (v - 0.04).abs().min(v.abs()))
                .fold(f64::INFINITY, f64::min);
            assert!(off < 0.004 && p.z > -0.004, "{p:?}");
        }
        // Without the table it stays a view, centered on its points.
        let bare = view(None);
        assert!(!bare.is_center_estimated());
        assert_eq!(bare.len(), bare.observed_len());
    }

    /// OBJ text of a closed frustum standing on z = 0: radius `r0` at the bottom, `r1` at
    /// height `h`, `n` sides.
    fn frustum_obj(r0: f64, r1: f64, h: f64, n: usize) -> String {
        let ring = |r: f64, z: f64| {
            (0..n).map(move |k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                format!("v {} {} {z}\n", r * a.cos(), r * a.sin())
            })
        };
        let mut text: String = ring(r0, 0.0).chain(ring(r1, h)).collect();
        for k in 0..n {
            let (a, b) = (k + 1, (k + 1) % n + 1);
            text.push_str(&format!("f {a} {b} {} {}\n", b + n, a + n));
        }
        let bottom: Vec<String> = (1..=n).rev().map(|k| k.to_string()).collect();
        let top: Vec<String> = (n + 1..=2 * n).map(|k| k.to_string()).collect();
        text.push_str(&format!("f {}\nf {}\n", bottom.join(" "), top.join(" ")));
        text
    }

    /// A single view of an object on the table, as the camera at `camera` sees it, with the
    /// mesh's center of mass.
    fn view_on_table(mesh: &crate::sim::mesh::MeshObject, camera: Vec3, seed: u64) -> CloudSurface {
        view_on_support(mesh, camera, seed, true, [0.0, 0.0, 1.0, 0.0])
    }

    /// A single view of `mesh` from `camera` on the support `plane`, with its center of mass
    /// or without.
    fn view_on_support(
        mesh: &crate::sim::mesh::MeshObject,
        camera: Vec3,
        seed: u64,
        with_center: bool,
        plane: [f64; 4],
    ) -> CloudSurface {
        let mut rng = SplitMix64::new(seed);
        let mut cloud = mesh.view(camera, 0.002, 0.0002, 4000, with_center, &mut rng);
        cloud.input.support = Some(Support::Plane(plane));
        CloudSurface::new(
            &cloud.input,
            &Sampling::default(),
            &FeatureSettings::default(),
            true,
        )
        .unwrap()
    }

    #[test]
    fn a_can_seen_from_above_gets_its_axis_where_its_side_normals_cross() {
        use crate::sim::mesh::MeshObject;
        // A can 66 mm across and 100 mm tall: its flat top reaches across the view, and its
        // round sides place the axis (0.4–0.5 mm off; the extents' middle, which the sides
        // replace here, 0.25 mm: on the real cans' views the crossing was the closer one more
        // often, the master chef can's 1.4 → 0.2 mm).
        let mesh = MeshObject::from_obj("can", &frustum_obj(0.033, 0.033, 0.1, 64)).unwrap();
        for (seed, camera) in [
            (1, Vec3::new(0.3, 0.1, 0.35)),
            (2, Vec3::new(-0.1, -0.3, 0.3)),
        ] {
            let s = view_on_support(&mesh, camera, seed, false, [0.0, 0.0, 1.0, 0.0]);
            assert!(s.is_center_estimated());
            let c = s.center_of_mass();
            assert!(c.truncate().length() < 0.001, "{c:?} from {camera:?}");
        }
        // Sides round about a tilted up: the crossing in the support's frame, at the height
        // asked.
        let tilt = 10f64.to_radians();
        let up = Vec3::new(tilt.sin(), 0.0, tilt.cos());
        let e1 = up.any_orthonormal_vector();
        let e2 = up.cross(e1);
        let points: Vec<Vec3> = (0..240)
            .map(|i| {
                let f = -1.3 + 2.6 * (i % 40) as f64 / 39.0;
                (e1 * f.cos() + e2 * f.sin()) * 0.03 + up * (0.01 + 0.005 * (i / 40) as f64)
            })
            .collect();
        let normals: Vec<Vec3> = points
            .iter()
            .map(|p| (*p - up * p.dot(up)).normalize())
            .collect();
        let at = normal_lines_axis(&points, &normals, up, up * 0.05, None).expect("round");
        assert!((at - up * 0.05).length() < 1e-9, "{at:?}");
    }

    #[test]
    fn a_box_seen_from_above_gets_its_axis_at_the_middle_of_its_extents() {
        use crate::sim::mesh::MeshObject;
        // Boxes the sizes of the sugar and the pudding box, turned on the table, each seen
        // from 30° and 60° above at twelve azimuths: a box's extents are central, and the
        // guess half the seen width behind the near flank (for round objects narrowing
        // upwards) must not replace their middle on a margin of its cost.
        let mut worst: f64 = 0.0;
        for (k, size) in [[0.038, 0.089, 0.175], [0.11, 0.089, 0.035]]
            .iter()
            .enumerate()
        {
            let mesh = MeshObject::cuboid("box", *size);
            for a in 0..12 {
                for elevation in [30f64, 60f64] {
                    let (azimuth, e) =
                        ((a as f64 * 30.0 + 7.0).to_radians(), elevation.to_radians());
                    let camera =
                        Vec3::new(e.cos() * azimuth.cos(), e.cos() * azimuth.sin(), e.sin()) * 0.5
                            + Vec3::Z * (size[2] / 2.0);
                    let s = view_on_support(
                        &mesh,
                        camera,
                        10 * k as u64 + a,
                        false,
                        [0.0, 0.0, 1.0, 0.0],
                    );
                    worst = worst.max(s.center_of_mass().truncate().length());
                }
            }
        }
        // 1.8 mm at worst; 4.6 mm when the guess wins on any margin (checked).
        assert!(worst < 0.0025, "{:.1} mm off", worst * 1e3);
    }

    #[test]
    fn a_view_on_a_table_is_mirrored_about_the_vertical_keeping_heights() {
        use crate::sim::mesh::MeshObject;
        // A bucket: 20 mm across the bottom, 35 mm across the top, 40 mm tall. Turned
        // through its center its wide top would land at its narrow bottom.
        let mesh = MeshObject::from_obj("frustum", &frustum_obj(0.02, 0.035, 0.04, 48)).unwrap();
        assert!(mesh.is_closed());
        for (seed, camera) in [
            (1, Vec3::new(0.3, 0.1, 0.25)),
            (2, Vec3::new(-0.2, 0.25, 0.3)),
        ] {
            let s = view_on_table(&mesh, camera, seed);
            // The turned flank, its normals still tilted down (a point reflection turns
            // them up); the rest hangs from the rim where the view and the turn leave gaps.
            let (turned, hung): (Vec<usize>, Vec<usize>) =
                (s.observed_len()..s.len()).partition(|&i| s.normal(i).z < -0.2);
            assert!(turned.len() > s.observed_len() / 5, "{}", turned.len());
            let off = |i: usize| (mesh.nearest(s.points()[i]).0 - s.points()[i]).length();
            let on = turned.iter().filter(|&&i| off(i) < 0.003).count();
            assert!(
                on * 100 >= turned.len() * 95,
                "{on} of {} turned points within 3 mm of the bucket",
                turned.len()
            );
            // A wall is 7.5 mm out per 20 mm down the flank: the gaps are near the rim.
            assert!(
                !hung.is_empty(),
                "the flanks beside the silhouette get walls"
            );
            for i in hung {
                assert!(
                    off(i) < 0.012,
                    "{:?} {} mm off",
                    s.points()[i],
                    off(i) * 1e3
                );
            }
        }
    }

    /// A pan: a low body and a handle 24 mm wide, 15 to 30 mm above the table, reaching out
    /// along +x.
    fn pan_with_handle() -> crate::sim::mesh::MeshObject {
        let mm = 0.001;
        let quads = [
            box_quads(Vec3::new(-0.04, -0.04, 0.0), Vec3::new(0.04, 0.04, 0.03)),
            box_quads(
                Vec3::new(0.04, -12.0 * mm, 15.0 * mm),
                Vec3::new(0.14, 12.0 * mm, 30.0 * mm),
            ),
        ]
        .concat();
        crate::sim::mesh::MeshObject::from_obj("pan", &obj_of(&quads)).unwrap()
    }

    #[test]
    fn a_support_far_below_a_view_bounds_its_walls() {
        let mesh = pan_with_handle();
        // A support a kilometre below: walls would reach down to it.
        let s = view_on_support(
            &mesh,
            Vec3::new(0.09, -0.3, 0.3),
            3,
            true,
            [0.0, 0.0, 1.0, 1000.0],
        );
        // Nothing hangs below the lowest seen point by more than a cell.
        let lowest = s.points()[..s.observed_len()]
            .iter()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        assert!(s.points().iter().all(|p| p.z > lowest - 0.01), "{lowest}");
        assert!(
            s.len() < 4 * s.observed_len(),
            "{} of {}",
            s.len(),
            s.observed_len()
        );
    }

    #[test]
    fn a_round_object_narrowing_upwards_gets_its_axis_behind_its_near_flank() {
        use crate::sim::mesh::MeshObject;
        // 70 mm across at the table, 30 mm at the top, 60 mm tall: the camera above sees
        // the near flank and the top, the far flank's wide part is hidden.
        let mesh = MeshObject::from_obj("cone", &frustum_obj(0.035, 0.015, 0.06, 48)).unwrap();
        let cameras = [Vec3::new(0.3, 0.1, 0.25), Vec3::new(-0.2, 0.25, 0.3)];
        assert_estimated_axis_within(&mesh, &cameras, 0.003);
    }

    /// Each view of `mesh` (standing on z = 0 about the z axis) from the `cameras`, without
    /// its center of mass, gets an estimated center within `tolerance` (metres) of the axis.
    fn assert_estimated_axis_within(
        mesh: &crate::sim::mesh::MeshObject,
        cameras: &[Vec3],
        tolerance: f64,
    ) {
        for (seed, &camera) in (1..).zip(cameras) {
            let s = view_on_support(mesh, camera, seed, false, [0.0, 0.0, 1.0, 0.0]);
            assert!(s.is_center_estimated());
            let c = s.center_of_mass();
            assert!(c.truncate().length() < tolerance, "{c:?} from {camera:?}");
        }
    }

    /// OBJ text of an ellipsoid with semi-axes `a` (x), `b` (y), `c` (z) resting on z = 0,
    /// `n` segments around and `n / 2` from pole to pole.
    fn ellipsoid_obj(a: f64, b: f64, c: f64, n: usize) -> String {
        assert!(n >= 4);
        let rings = n / 2;
        let mut text = format!("v 0 0 {}\n", 2.0 * c);
        for i in 1..rings {
            let t = std::f64::consts::PI * i as f64 / rings as f64;
            for k in 0..n {
                let f = std::f64::consts::TAU * k as f64 / n as f64;
                let (x, y, z) = (a * t.sin() * f.cos(), b * t.sin() * f.sin(), c * t.cos());
                text.push_str(&format!("v {x} {y} {}\n", z + c));
            }
        }
        text.push_str("v 0 0 0\n");
        // Vertex numbers: the top pole 1, ring i (1-based) from 2 + (i - 1) n, the bottom last.
        let at = |i: usize, k: usize| 2 + (i - 1) * n + k % n;
        let bottom = 2 + (rings - 1) * n;
        for k in 0..n {
            text.push_str(&format!("f 1 {} {}\n", at(1, k), at(1, k + 1)));
            for i in 1..rings - 1 {
                let (p, q, r, t) = (at(i, k), at(i + 1, k), at(i + 1, k + 1), at(i, k + 1));
                text.push_str(&format!("f {p} {q} {r} {t}\n"));
            }
            text.push_str(&format!(
                "f {} {bottom} {}\n",
                at(rings - 1, k),
                at(rings - 1, k + 1)
            ));
        }
        text
    }

    #[test]
    fn a_round_object_without_a_flat_top_gets_its_axis_where_its_turn_fits_the_view() {
        use crate::sim::mesh::MeshObject;
        // A lemon lying on the table, 70 × 50 mm across and 50 mm tall, seen from 45° above:
        // the far extreme of the view is where the camera's rays graze it, about 18 mm behind
        // the center (its near flank 25 mm in front), so the middle of the extents lies 4 mm
        // too near the camera; half the seen width behind the near flank is 10 mm too far.
        let mesh = MeshObject::from_obj("lemon", &ellipsoid_obj(0.025, 0.035, 0.025, 48)).unwrap();
        assert!(mesh.is_closed());
        let cameras = [Vec3::new(0.3, 0.02, 0.3), Vec3::new(0.28, -0.03, 0.26)];
        assert_estimated_axis_within(&mesh, &cameras, 0.002);
    }

    #[test]
    fn a_round_object_without_a_flat_top_gets_its_axis_where_its_side_normals_cross() {
        use crate::sim::mesh::MeshObject;
        // A ball 60 mm across seen from 30° and 60° above: the search along the line of
        // sight stops 1.2–2.6 mm off its axis; the lines along the side normals cross on it.
        let mesh = MeshObject::from_obj("ball", &ellipsoid_obj(0.03, 0.03, 0.03, 64)).unwrap();
        let cameras = [
            Vec3::new(0.26, 0.15, 0.28),
            Vec3::new(-0.12, 0.2, 0.46),
            Vec3::new(0.05, -0.3, 0.2),
        ];
        assert_estimated_axis_within(&mesh, &cameras, 0.001);
    }

    #[test]
    fn the_side_normals_of_a_box_or_an_oval_place_no_axis() {
        // Two faces of a box seen across its corner, and the arc of an ellipse twice as long
        // as wide (40 points a slice over 6 slices, ±69° of it): their normal lines cross
        // (the ellipse's spread by 4.5 % of their distance, barely over ROUND_SPREAD: an
        // oval less long passes as round), but the sides are not round about the crossing.
        let up = Vec3::Z;
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for k in 0..6 {
            let z = 0.01 + 0.005 * k as f64;
            for i in 0..20 {
                let t = -0.02 + 0.04 * i as f64 / 19.0;
                points.push(Vec3::new(0.02, t, z));
                normals.push(Vec3::X);
                points.push(Vec3::new(t, 0.03, z));
                normals.push(Vec3::Y);
            }
        }
        let camera = Some(Vec3::new(0.3, 0.4, 0.3));
        assert_eq!(
            normal_lines_axis(&points, &normals, up, Vec3::ZERO, camera),
            None
        );
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for k in 0..6 {
            let z = 0.01 + 0.005 * k as f64;
            for i in 0..40 {
                let f = -1.2 + 2.4 * i as f64 / 39.0;
                let (a, b) = (0.04, 0.02);
                points.push(Vec3::new(a * f.cos(), b * f.sin(), z));
                normals.push(Vec3::new(b * f.cos(), a * f.sin(), 0.0).normalize());
            }
        }
        assert_eq!(
            normal_lines_axis(
                &points,
                &normals,
                up,
                Vec3::ZERO,
                Some(Vec3::new(0.5, 0.0, 0.3))
            ),
            None
        );
        // A circle's arc as wide gives its center.
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for k in 0..6 {
            for i in 0..40 {
                let f = -1.2 + 2.4 * i as f64 / 39.0;
                let n = Vec3::new(f.cos(), f.sin(), 0.0);
                points.push(n * 0.03 + Vec3::Z * (0.01 + 0.005 * k as f64));
                normals.push(n);
            }
        }
        let c = normal_lines_axis(
            &points,
            &normals,
            up,
            Vec3::ZERO,
            Some(Vec3::new(0.5, 0.0, 0.3)),
        )
        .expect("a circle's normals cross at its center");
        assert!(c.length() < 1e-9, "{c:?}");
        // A sixth of its turn only: the lines come from too narrow a spread of directions.
        let (p, n): (Vec<Vec3>, Vec<Vec3>) = points
            .iter()
            .zip(&normals)
            .filter(|(p, _)| p.y.atan2(p.x).abs() <= 0.53)
            .map(|(p, n)| (*p, *n))
            .unzip();
        assert!(p.len() >= 20);
        assert_eq!(
            normal_lines_axis(&p, &n, up, Vec3::ZERO, Some(Vec3::new(0.5, 0.0, 0.3))),
            None
        );
    }

    #[test]
    fn a_handle_seen_from_one_side_gets_its_other_side_hung_from_its_top() {
        let mm = 0.001;
        // The camera sees the handle's top and its -y side.
        let mesh = pan_with_handle();
        let s = view_on_table(&mesh, Vec3::new(0.09, -0.3, 0.3), 3);
        let far_side = (s.observed_len()..s.len())
            .filter(|&i| {
                let p = s.points()[i];
                (p.y - 12.0 * mm).abs() < 3.0 * mm
                    && (0.05..0.13).contains(&p.x)
                    && (16.0 * mm..29.0 * mm).contains(&p.z)
            })
            .collect::<Vec<_>>();
        assert!(
            far_side.len() >= 20,
            "{} points on the handle's far side",
            far_side.len()
        );
        for &i in &far_side {
            assert!(s.normal(i).dot(Vec3::Y) > 0.9, "{:?}", s.normal(i));
        }
        // Nothing seen is on that side.
        assert!((0..s.observed_len()).all(|i| {
            let p = s.points()[i];
            !((p.y - 12.0 * mm).abs() < 1.0 * mm && p.x > 0.05 && p.z < 29.0 * mm)
        }));
    }

    /// OBJ text of quads, each wound so that its normal points along its `out` direction.
    fn obj_of(quads: &[([Vec3; 4], Vec3)]) -> String {
        let mut vertices: Vec<Vec3> = Vec::new();
        let mut faces = String::new();
        for (q, out) in quads {
            let n = (q[1] - q[0]).cross(q[2] - q[0]);
            let order: [usize; 4] = if n.dot(*out) >= 0.0 {
                [0, 1, 2, 3]
            } else {
                [3, 2, 1, 0]
            };
            faces.push('f');
            for k in order {
                let id = match vertices.iter().position(|v| (*v - q[k]).length() < 1e-12) {
                    Some(id) => id,
                    None => {
                        vertices.push(q[k]);
                        vertices.len() - 1
                    }
                };
                faces.push_str(&format!(" {}", id + 1));
            }
            faces.push('\n');
        }
        let mut text: String = vertices
            .iter()
            .map(|v| format!("v {} {} {}\n", v.x, v.y, v.z))
            .collect();
        text.push_str(&faces);
        text
    }

    /// The six faces of the box `lo`–`hi`.
    fn box_quads(lo: Vec3, hi: Vec3) -> Vec<([Vec3; 4], Vec3)> {
        let at = |i: usize, j: usize, k: usize| {
            Vec3::new([lo.x, hi.x][i], [lo.y, hi.y][j], [lo.z, hi.z][k])
        };
        vec![
            (
                [at(0, 0, 0), at(0, 1, 0), at(0, 1, 1), at(0, 0, 1)],
                Vec3::NEG_X,
            ),
            (
                [at(1, 0, 0), at(1, 1, 0), at(1, 1, 1), at(1, 0, 1)],
                Vec3::X,
            ),
            (
                [at(0, 0, 0), at(1, 0, 0), at(1, 0, 1), at(0, 0, 1)],
                Vec3::NEG_Y,
            ),
            (
                [at(0, 1, 0), at(1, 1, 0), at(1, 1, 1), at(0, 1, 1)],
                Vec3::Y,
            ),
            (
                [at(0, 0, 0), at(1, 0, 0), at(1, 1, 0), at(0, 1, 0)],
                Vec3::NEG_Z,
            ),
            (
                [at(0, 0, 1), at(1, 0, 1), at(1, 1, 1), at(0, 1, 1)],
                Vec3::Z,
            ),
        ]
    }

    /// A hollow brick: a rectangular tube `outer` wide (x, y) and `height` tall, walls
    /// `wall` thick, open at both ends; its inner faces look into the hole, at the center of
    /// mass.
    fn tube_quads(outer: [f64; 2], height: f64, wall: f64) -> Vec<([Vec3; 4], Vec3)> {
        let ring = |half: [f64; 2], z: f64| {
            [
                Vec3::new(-half[0], -half[1], z),
                Vec3::new(half[0], -half[1], z),
                Vec3::new(half[0], half[1], z),
                Vec3::new(-half[0], half[1], z),
            ]
        };
        let (ho, hi) = (
            [outer[0] / 2.0, outer[1] / 2.0],
            [outer[0] / 2.0 - wall, outer[1] / 2.0 - wall],
        );
        let (o0, o1, i0, i1) = (
            ring(ho, 0.0),
            ring(ho, height),
            ring(hi, 0.0),
            ring(hi, height),
        );
        let sides = [Vec3::NEG_Y, Vec3::X, Vec3::Y, Vec3::NEG_X];
        let mut quads = Vec::new();
        for k in 0..4 {
            let m = (k + 1) % 4;
            quads.push(([o0[k], o0[m], o1[m], o1[k]], sides[k]));
            quads.push(([i0[k], i0[m], i1[m], i1[k]], -sides[k]));
            quads.push(([o1[k], o1[m], i1[m], i1[k]], Vec3::Z));
            quads.push(([o0[k], o0[m], i0[m], i0[k]], Vec3::NEG_Z));
        }
        quads
    }

    #[test]
    fn the_far_face_of_a_thin_wall_does_not_widen_a_normals_spread() {
        // A 3 mm wall sampled every 2 mm, each face with its own outward normal given: the
        // far face's points are among every point's 16 nearest, and say nothing of its
        // normal. A point on the top face beside one turned over on its own face keeps that
        // neighbour's 180°.
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for i in 0..21 {
            for j in 0..21 {
                let (x, y) = (i as f64 * 0.002, j as f64 * 0.002);
                for (z, nz) in [(0.0015, 1.0), (-0.0015, -1.0)] {
                    points.push([x, y, z]);
                    normals.push([0.0, 0.0, nz]);
                }
            }
        }
        let flipped = 2 * (21 * 5 + 5);
        normals[flipped] = [0.0, 0.0, -1.0];
        let s = CloudSurface::new(
            &CloudInput {
                points: points.clone(),
                normals: Some(normals),
                center_of_mass: Some([0.02, 0.02, 0.0]),
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::Count(100_000),
            &FeatureSettings::default(),
            false,
        )
        .unwrap();
        let at = |p: [f64; 3]| s.index_of_source(points.iter().position(|&q| q == p).unwrap());
        for p in [
            [0.02, 0.02, 0.0015],
            [0.02, 0.02, -0.0015],
            [0.03, 0.01, 0.0015],
        ] {
            let i = at(p).unwrap();
            assert!(s.normal_spread(i) < 1e-6, "{p:?}: {}", s.normal_spread(i));
        }
        let beside = at([0.012, 0.010, 0.0015]).unwrap();
        assert!(s.normal_spread(beside) > 3.1, "{}", s.normal_spread(beside));
    }

    #[test]
    fn thin_walls_and_facing_sheets_keep_their_own_sides() {
        use crate::sim::mesh::MeshObject;
        let mm = 0.001;
        let plates = [
            box_quads(
                Vec3::new(-0.03, -0.02, 0.0),
                Vec3::new(0.03, 0.02, 3.0 * mm),
            ),
            box_quads(
                Vec3::new(-0.03, -0.02, 4.0 * mm),
                Vec3::new(0.03, 0.02, 7.0 * mm),
            ),
        ]
        .concat();
        let objects = [
            (
                "hollow brick, 2 mm walls",
                tube_quads([0.06, 0.04], 0.03, 2.0 * mm),
            ),
            (
                "1 mm wall",
                box_quads(Vec3::new(-0.03, -0.02, 0.0), Vec3::new(0.03, 0.02, mm)),
            ),
            ("two plates 1 mm apart", plates),
        ];
        for (name, quads) in objects {
            let mesh = MeshObject::from_obj(name, &obj_of(&quads)).unwrap();
            assert!(mesh.is_closed(), "{name}");
            for seed in [1, 2] {
                let mut rng = SplitMix64::new(seed);
                // A good sensor: 0.1 mm per axis, a tenth of the thinnest gap.
                let cloud = mesh.full_cloud(4000, 0.0001, false, &mut rng);
                let sheets = FeatureSettings {
                    sheets: true,
                    ..FeatureSettings::default()
                };
                let s =
                    CloudSurface::new(&cloud.input, &Sampling::default(), &sheets, false).unwrap();
                let default = CloudSurface::new(
                    &cloud.input,
                    &Sampling::default(),
                    &FeatureSettings::default(),
                    false,
                )
                .unwrap();
                let outward = |s: &CloudSurface| {
                    let out = (0..s.len())
                        .filter(|&i| s.normal(i).dot(vec3(&cloud.normals[s.source_index(i)])) > 0.0)
                        .count();
                    100.0 * out as f64 / s.len() as f64
                };
                // The README's figures: `cargo test --lib thin_walls -- --nocapture`.
                eprintln!(
                    "{name}, seed {seed}: {:.1} % of normals outward with sheets, {:.1} % without",
                    outward(&s),
                    outward(&default)
                );
                // Per face (its outward normal, and whether it faces the center: a brick's
                // outer and inner faces): how many of its points' normals face out.
                let mut faces: std::collections::BTreeMap<([i32; 3], bool), (usize, usize)> =
                    std::collections::BTreeMap::new();
                for i in 0..s.len() {
                    let truth = vec3(&cloud.normals[s.source_index(i)]);
                    let inward = truth.dot(s.points()[i] - s.center_of_mass()) < 0.0;
                    let face = truth.to_array().map(|x| x.round() as i32);
                    let e = faces.entry((face, inward)).or_default();
                    e.1 += 1;
                    if s.normal(i).dot(truth) > 0.0 {
                        e.0 += 1;
                    }
                }
                let agree: usize = faces.values().map(|f| f.0).sum();
                assert!(
                    agree * 100 >= s.len() * 93,
                    "{name}, seed {seed}: {agree} of {} normals outward",
                    s.len()
                );
                // No face of a tenth of the points or more turned inside out.
                for (face, (out, all)) in faces.iter().filter(|(_, f)| f.1 * 10 >= s.len()) {
                    assert!(
                        out * 10 >= all * 9,
                        "{name}, seed {seed}: face {face:?} has {out} of {all} outward"
                    );
                }
            }
        }
    }
}

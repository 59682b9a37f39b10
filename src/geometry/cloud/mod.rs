//! 3D objects as point clouds: validation, voxel downsampling, normals by PCA of the k
//! nearest neighbours (kiddo), and the local and global features of `docs/method.md` (Features) in 3D.
//!
//! Conventions of the 3D features, beside the 2D ones:
//! - L, the length the convexity radii are fractions of, is 2R (the diameter of the ball
//!   around the center of mass that holds the cloud).
//! - The neighbourhood of scale s is the ball of radius `h_s = f_s · L`; its mean μ_s gives
//!   `conv_s = n_s · (p − μ_s) / h_s`, where `n_s` is the mean of the unit normals in the same
//!   ball (renormalised): the normal smoothed at that scale, also used by `α_{i,s}`.
//! - The reference point of a contact set is the mean of its contacts (the centroid of their
//!   hull for 2, 3 and 4 contacts in general position).

mod downsample;
mod features;
mod mirror;
mod neighbours;
mod normals;
#[cfg(test)]
mod tests;
mod validate;

pub(crate) use features::angle3;
pub use mirror::ONE_SIDED_MEAN_NORMAL;
pub use neighbours::{CELLS_PER_RADIUS, Cells, NEAR_TABLE_POINTS, PointsWithin};
pub use validate::{
    CloudInput, MAX_COORDINATE, MAX_KEEP_OUT, Obstacles, Plane, SUPPORT_INLIER, Support,
};

use crate::geometry::features::FeatureSettings;
use crate::geometry::surface::Sampling;
use crate::geometry::{GeometryError, Vec3};
use downsample::distinct_count;
use kiddo::ImmutableKdTree;
use neighbours::Neighbourhoods;
use std::sync::{Arc, OnceLock};
use validate::{detect_support, finite, given_normals, invalid, obstacles_of, vec3};

/// Fewest distinct points a cloud must have.
pub const MIN_CLOUD_POINTS: usize = 10;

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
        let given_normals = given_normals(object)?;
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
        let layered = settings.sheets && object.viewpoint.is_none();
        let (voxel, (points, normals0, source, of_source)) =
            downsample::downsample(&input, given_normals, sampling, layered, distinct);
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
        if complete {
            surface.complete_hidden_side(object)?;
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
    #[cfg(test)]
    pub fn is_center_estimated(&self) -> bool {
        self.center_estimated
    }

    /// Whether point `i` was seen rather than mirrored.
    pub fn is_observed(&self, i: usize) -> bool {
        i < self.observed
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
}

//! The object surface the planner works on: the contour resampled to equal arc length, with
//! its center of mass, R, L, outward normals at every smoothing scale and a BVH for queries.

use super::cloud::{CloudInput, CloudSurface};
use super::contour::{Contour, ContourError, MAX_SAMPLES};
use super::features::{self, FeatureScratch, FeatureSettings, GlobalFeatures};
use super::quality::{self, Quality};
use super::{GeometryError, Vec2};
use parry2d_f64::query::{Ray, RayCast};
use serde::{Deserialize, Serialize};

/// An object as a caller gives it: a 2D contour in metres and an optional center of mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectInput {
    /// Closed polygon `[[x, y], …]`, any orientation.
    pub contour: Vec<[f64; 2]>,
    /// Center of mass; the contour's area centroid when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass: Option<[f64; 2]>,
}

/// An object in either form the planner takes: a 2D contour or a 3D point cloud. In JSON,
/// the one with `contour` or the one with `points`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Object {
    /// A 2D contour.
    Contour(ObjectInput),
    /// A 3D point cloud.
    Cloud(CloudInput),
}

impl From<ObjectInput> for Object {
    fn from(o: ObjectInput) -> Self {
        Self::Contour(o)
    }
}

impl From<CloudInput> for Object {
    fn from(o: CloudInput) -> Self {
        Self::Cloud(o)
    }
}

/// A borrowed object of either form (what [`Surface::from_input`] takes).
#[derive(Debug, Clone, Copy)]
pub enum ObjectRef<'a> {
    /// A 2D contour.
    Contour(&'a ObjectInput),
    /// A 3D point cloud.
    Cloud(&'a CloudInput),
}

impl<'a> From<&'a ObjectInput> for ObjectRef<'a> {
    fn from(o: &'a ObjectInput) -> Self {
        Self::Contour(o)
    }
}

impl<'a> From<&'a CloudInput> for ObjectRef<'a> {
    fn from(o: &'a CloudInput) -> Self {
        Self::Cloud(o)
    }
}

impl<'a> From<&'a Object> for ObjectRef<'a> {
    fn from(o: &'a Object) -> Self {
        match o {
            Object::Contour(c) => Self::Contour(c),
            Object::Cloud(c) => Self::Cloud(c),
        }
    }
}

/// How a contour is resampled to equal arc length before features are computed, and how a
/// cloud is thinned on a voxel grid: `Spacing` is the voxel size, `Count(n)` the finest grid
/// that leaves at most n points, `Auto { max, .. }` the finest that leaves at most 4 · max.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// As many samples as the contour has vertices, clamped to `[min, max]`: a dense camera
    /// contour keeps its resolution, a 4-vertex CAD outline still gets `min` points.
    Auto {
        /// Fewest samples.
        min: usize,
        /// Most samples.
        max: usize,
    },
    /// Exactly this many samples.
    Count(usize),
    /// About this spacing in metres.
    Spacing(f64),
}

impl Sampling {
    /// Checks the ranges: 3 ≤ min ≤ max ≤ [`MAX_SAMPLES`], 3 ≤ count ≤ [`MAX_SAMPLES`],
    /// spacing positive and finite.
    ///
    /// # Errors
    /// A reason when the sampling is unusable.
    pub fn check(&self) -> Result<(), String> {
        let ok = match *self {
            Self::Auto { min, max } => min >= 3 && min <= max && max <= MAX_SAMPLES,
            Self::Count(n) => (3..=MAX_SAMPLES).contains(&n),
            Self::Spacing(s) => s.is_finite() && s > 0.0,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{self:?} is out of range (counts 3 to {MAX_SAMPLES}, min ≤ max, spacing > 0)"
            ))
        }
    }
}

impl Default for Sampling {
    fn default() -> Self {
        Self::Auto { min: 256, max: 512 }
    }
}

/// The surface S of an object in any dimension the planner supports.
#[derive(Debug, Clone)]
#[non_exhaustive]
#[allow(clippy::large_enum_variant)] // one per plan, never in a collection
pub enum Surface {
    /// A 2D contour.
    Contour(ContourSurface),
    /// A 3D point cloud.
    Cloud(CloudSurface),
}

impl Surface {
    /// Builds the surface of `object`.
    ///
    /// # Errors
    /// [`GeometryError`] naming the field.
    pub fn from_input<'a>(
        object: impl Into<ObjectRef<'a>>,
        sampling: &Sampling,
        features: &FeatureSettings,
    ) -> Result<Self, GeometryError> {
        Self::from_input_completed(object, sampling, features, false)
    }

    /// [`Surface::from_input`], and with `complete` a one-sided cloud gets its hidden side
    /// by symmetry about its center of mass (see [`CloudSurface::new`]). A contour is
    /// closed already.
    ///
    /// # Errors
    /// [`GeometryError`] naming the field.
    pub fn from_input_completed<'a>(
        object: impl Into<ObjectRef<'a>>,
        sampling: &Sampling,
        features: &FeatureSettings,
        complete: bool,
    ) -> Result<Self, GeometryError> {
        match object.into() {
            ObjectRef::Contour(o) => ContourSurface::new(o, sampling, features).map(Self::Contour),
            ObjectRef::Cloud(o) => {
                CloudSurface::new(o, sampling, features, complete).map(Self::Cloud)
            }
        }
    }

    /// Whether point `i` was seen rather than mirrored onto a cloud's hidden side.
    pub fn is_observed(&self, i: usize) -> bool {
        match self {
            Self::Contour(_) => true,
            Self::Cloud(c) => c.is_observed(i),
        }
    }

    /// Points mirrored onto a cloud's hidden side (0 for a contour).
    pub fn mirrored_len(&self) -> usize {
        match self {
            Self::Contour(_) => 0,
            Self::Cloud(c) => c.len() - c.observed_len(),
        }
    }

    /// Number of points z.
    pub fn len(&self) -> usize {
        match self {
            Self::Contour(c) => c.len(),
            Self::Cloud(c) => c.len(),
        }
    }

    /// Whether there are no points (never true for a valid surface).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// 2 or 3.
    pub fn dims(&self) -> usize {
        match self {
            Self::Contour(_) => 2,
            Self::Cloud(_) => 3,
        }
    }

    /// Coordinates of point `i`.
    pub fn point(&self, i: usize) -> Vec<f64> {
        match self {
            Self::Contour(c) => {
                let p = c.points[i];
                vec![p.x, p.y]
            }
            Self::Cloud(c) => {
                let p = c.points[i];
                vec![p.x, p.y, p.z]
            }
        }
    }

    /// Outward unit normal at point `i` (finest scale).
    pub fn normal(&self, i: usize) -> Vec<f64> {
        match self {
            Self::Contour(c) => {
                let n = c.normal(i);
                vec![n.x, n.y]
            }
            Self::Cloud(c) => {
                let n = c.normal(i);
                vec![n.x, n.y, n.z]
            }
        }
    }

    /// The caller's index of the input point nearest to surface point `i`.
    pub fn source_index(&self, i: usize) -> usize {
        match self {
            Self::Contour(c) => c.source_index(i),
            Self::Cloud(c) => c.source_index(i),
        }
    }

    /// The surface point nearest to the caller's input point `index`.
    pub fn index_of_source(&self, index: usize) -> Option<usize> {
        match self {
            Self::Contour(c) => c.index_of_source(index),
            Self::Cloud(c) => c.index_of_source(index),
        }
    }

    /// Number of points the caller gave.
    pub fn source_len(&self) -> usize {
        match self {
            Self::Contour(c) => c.contour.source_len(),
            Self::Cloud(c) => c.source_len(),
        }
    }

    /// The feature settings the surface computes features with.
    pub fn feature_settings(&self) -> &FeatureSettings {
        match self {
            Self::Contour(c) => &c.settings,
            Self::Cloud(c) => &c.settings,
        }
    }

    /// R: the largest distance from the center of mass to the surface.
    pub fn radius(&self) -> f64 {
        match self {
            Self::Contour(c) => c.radius,
            Self::Cloud(c) => c.radius,
        }
    }

    /// Local features of every point, row-major, `local_feature_names().len()` per point.
    pub fn local_features(&self) -> Vec<f64> {
        match self {
            Self::Contour(c) => features::local_features_2d(c),
            Self::Cloud(c) => c.local_features(),
        }
    }

    /// Global features of a contact set, in canonical contact order.
    pub fn global_features(&self, contacts: &[usize]) -> GlobalFeatures {
        match self {
            Self::Contour(c) => features::global_features_2d(c, contacts),
            Self::Cloud(c) => c.global_features(contacts),
        }
    }

    /// Starts computing a set's global features on demand (see [`Surface::global_value`]):
    /// a tree that tests two of them needs only those, and the α that order the contacts.
    pub fn global_begin(&self, contacts: &[usize], scratch: &mut FeatureScratch) {
        match self {
            Self::Contour(c) => features::global_begin_2d(c, contacts, scratch),
            Self::Cloud(c) => c.global_begin(contacts, scratch),
        }
    }

    /// Global feature `f` of the set passed to [`Surface::global_begin`], computed once.
    pub fn global_value(&self, contacts: &[usize], scratch: &mut FeatureScratch, f: usize) -> f64 {
        match self {
            Self::Contour(c) => features::global_value_2d(c, contacts, scratch, f),
            Self::Cloud(c) => c.global_value(scratch, f),
        }
    }

    /// cos of global feature `f` of the set passed to [`Surface::global_begin`] when it is
    /// an angle (NaN otherwise): a dot product, cheaper than the angle.
    pub fn global_cos(&self, contacts: &[usize], scratch: &mut FeatureScratch, f: usize) -> f64 {
        match self {
            Self::Contour(c) => features::global_cos_2d(c, contacts, scratch, f),
            Self::Cloud(c) => c.global_cos(scratch, f),
        }
    }

    /// All global features of the set passed to [`Surface::global_begin`], into `values`;
    /// equal to [`Surface::global_features`].
    pub fn global_finish(
        &self,
        contacts: &[usize],
        scratch: &mut FeatureScratch,
        values: &mut Vec<f64>,
    ) {
        match self {
            Self::Contour(c) => features::global_finish_2d(c, contacts, scratch, values),
            Self::Cloud(c) => c.global_finish(contacts, scratch, values),
        }
    }

    /// Force closure and Ferrari–Canny ε of a contact set with friction `mu`.
    pub fn quality(&self, contacts: &[usize], mu: f64) -> Quality {
        match self {
            Self::Contour(c) => c.quality(contacts, mu),
            Self::Cloud(c) => c.quality(contacts, mu),
        }
    }

    /// [`Quality`] as a plan reports it: in 3D [`CloudSurface::vouched_quality`]; on a
    /// contour, whose normals are exact, force closure as it is and the friction margin as
    /// the confidence.
    pub fn vouched_quality(&self, contacts: &[usize], mu: f64) -> Quality {
        match self {
            Self::Contour(c) => {
                let mut q = c.quality(contacts, mu);
                q.confidence =
                    quality::friction_margin(mu, |m| c.quality(contacts, m).force_closure);
                q
            }
            Self::Cloud(c) => c.vouched_quality(contacts, mu),
        }
    }

    /// Whether a contact set is force closure with friction `mu`: [`Surface::quality`]
    /// without ε (in 3D, one small LP instead of the ε search).
    pub fn force_closure(&self, contacts: &[usize], mu: f64) -> bool {
        match self {
            Self::Contour(c) => c.quality(contacts, mu).force_closure,
            Self::Cloud(c) => c.force_closure(contacts, mu),
        }
    }

    /// Force closure that does not rest on a doubtful normal: in 3D,
    /// [`CloudSurface::robust_force_closure`] (each friction cone narrowed by the spread of
    /// the normals around its contact); a contour's tangent normals are taken as they are.
    pub fn robust_force_closure(&self, contacts: &[usize], mu: f64) -> bool {
        match self {
            Self::Contour(c) => c.quality(contacts, mu).force_closure,
            Self::Cloud(c) => c.robust_force_closure(contacts, mu),
        }
    }

    /// Whether [`Surface::robust_force_closure`] may hold: false when some contact's cone
    /// narrows to nothing ([`CloudSurface::robust_possible`]), a test of cached spreads that
    /// computes no wrench.
    pub fn robust_possible(&self, contacts: &[usize], mu: f64) -> bool {
        match self {
            Self::Contour(_) => true,
            Self::Cloud(c) => c.robust_possible(contacts, mu),
        }
    }

    /// Gravity's lever about a two-contact grasp's closing line on a cloud
    /// ([`CloudSurface::gravity_lever`]); `None` on a contour and for other than two contacts.
    pub fn gravity_lever(&self, contacts: &[usize]) -> Option<f64> {
        match self {
            Self::Contour(_) => None,
            Self::Cloud(c) => c.gravity_lever(contacts),
        }
    }

    /// Points within `radius` metres (2D: along the contour; 3D: Euclidean) of point `i`, `i` included.
    pub fn neighbourhood(&self, i: usize, radius: f64) -> Vec<usize> {
        match self {
            Self::Contour(c) => c.arc_neighbourhood(i, radius),
            Self::Cloud(c) => c.within(c.points[i], radius),
        }
    }

    /// Whether every contact of `cand` is within `radius` (along the surface) of a distinct
    /// contact of `good` (greedy matching, exact for n = 2).
    pub(crate) fn near_set(&self, cand: &[usize], good: &[usize], radius: f64) -> bool {
        let mut used = vec![false; good.len()];
        cand.iter().all(|&c| {
            let best = good
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, &g)| (k, self.surface_distance(c, g)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((k, d)) if d <= radius => {
                    used[k] = true;
                    true
                }
                _ => false,
            }
        })
    }

    /// Distance along the surface between two points (2D: the shorter arc; 3D: Euclidean).
    pub fn surface_distance(&self, a: usize, b: usize) -> f64 {
        match self {
            Self::Contour(c) => c.arc_distance(a, b),
            Self::Cloud(c) => (c.points[a] - c.points[b]).length(),
        }
    }

    /// Squared Euclidean distance between two points (cheaper, for comparisons).
    pub fn distance_squared(&self, a: usize, b: usize) -> f64 {
        match self {
            Self::Contour(c) => (c.points[a] - c.points[b]).length_squared(),
            Self::Cloud(c) => (c.points[a] - c.points[b]).length_squared(),
        }
    }

    /// The center of mass c the features are measured from.
    pub fn center_of_mass(&self) -> Vec<f64> {
        match self {
            Self::Contour(c) => vec![c.center_of_mass.x, c.center_of_mass.y],
            Self::Cloud(c) => {
                let m = c.center_of_mass;
                vec![m.x, m.y, m.z]
            }
        }
    }

    /// L: the perimeter (2D) or 2R (3D), the length the convexity windows are fractions of.
    pub fn length_scale(&self) -> f64 {
        match self {
            Self::Contour(c) => c.perimeter(),
            Self::Cloud(c) => c.length_scale(),
        }
    }

    /// Euclidean distance between two points.
    pub fn distance(&self, a: usize, b: usize) -> f64 {
        match self {
            Self::Contour(c) => (c.points[a] - c.points[b]).length(),
            Self::Cloud(c) => (c.points[a] - c.points[b]).length(),
        }
    }
}

/// A contour resampled at equal arc length, ready for features and queries.
#[derive(Debug, Clone)]
pub struct ContourSurface {
    pub(crate) contour: Contour,
    pub(crate) points: Vec<Vec2>,
    pub(crate) spacing: f64,
    pub(crate) center_of_mass: Vec2,
    pub(crate) radius: f64,
    pub(crate) settings: FeatureSettings,
    /// Half-window in samples of each scale (`windows[s]`).
    pub(crate) windows: Vec<usize>,
    /// `normals[0]`: finest (±1 sample); `normals[1 + s]`: scale s.
    pub(crate) normals: Vec<Vec<Vec2>>,
    on_hull: Vec<bool>,
    convex: bool,
    /// Per sample, the polygon edges it lies on (edge e runs from vertex e to e + 1; twice the
    /// same edge when it is not on a vertex).
    edges: Vec<[usize; 2]>,
    /// Unit direction of each polygon edge.
    edge_dirs: Vec<Vec2>,
}

impl ContourSurface {
    /// Validates `object` and builds its surface.
    ///
    /// # Errors
    /// [`GeometryError`] naming the field (`contour[3][1]`, `center_of_mass[0]`, …).
    pub fn new(
        object: &ObjectInput,
        sampling: &Sampling,
        settings: &FeatureSettings,
    ) -> Result<Self, GeometryError> {
        let contour = Contour::new(&object.contour).map_err(|source| {
            let field = match &source {
                super::ContourError::NonFinite { index, axis } => {
                    format!("contour[{index}][{axis}]")
                }
                super::ContourError::SelfIntersection { first, .. } => format!("contour[{first}]"),
                _ => "contour".to_string(),
            };
            GeometryError::Contour { field, source }
        })?;
        let center_of_mass = match object.center_of_mass {
            Some(c) => {
                for (axis, v) in c.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(GeometryError::Invalid {
                            field: format!("center_of_mass[{axis}]"),
                            reason: "not a finite number".into(),
                        });
                    }
                }
                Vec2::new(c[0], c[1])
            }
            None => contour.centroid(),
        };
        let invalid = |source| GeometryError::Contour {
            field: "sampling".into(),
            source,
        };
        sampling
            .check()
            .map_err(|reason| invalid(ContourError::InvalidSampling { reason }))?;
        let count = match *sampling {
            Sampling::Auto { min, max } => contour.len().clamp(min, max),
            Sampling::Count(n) => n,
            Sampling::Spacing(s) => contour.count_for_spacing(s).map_err(invalid)?,
        };
        let samples = contour.resample_with_edges(count).map_err(invalid)?;
        Self::from_parts(contour, samples, center_of_mass, settings)
    }

    fn from_parts(
        contour: Contour,
        samples: Vec<(Vec2, usize)>,
        center_of_mass: Vec2,
        settings: &FeatureSettings,
    ) -> Result<Self, GeometryError> {
        settings.check().map_err(|reason| GeometryError::Invalid {
            field: "features".into(),
            reason,
        })?;
        let hull = contour.hull_membership();
        let nv = contour.len();
        let convex = contour.is_convex();
        // A sample is on the hull when its edge joins two hull vertices (adjacent in the
        // polygon, so adjacent on the hull), or when it sits on a hull vertex.
        let on_hull: Vec<bool> = samples
            .iter()
            .map(|&(p, e)| {
                let f = (e + 1) % nv;
                (hull[e] && (hull[f] || p == contour.points()[e]))
                    || (hull[f] && p == contour.points()[f])
            })
            .collect();
        // Per sample, the edges it lies on: its own, and both of a vertex it sits on (within
        // rounding: resampling lands a hair before a corner as often as on it).
        let snap = 1e-9 * contour.perimeter();
        let edges: Vec<[usize; 2]> = samples
            .iter()
            .map(|&(p, e)| {
                let f = (e + 1) % nv;
                if (p - contour.points()[e]).length() <= snap {
                    [(e + nv - 1) % nv, e]
                } else if (p - contour.points()[f]).length() <= snap {
                    [e, f]
                } else {
                    [e, e]
                }
            })
            .collect();
        let edge_dirs: Vec<Vec2> = (0..nv)
            .map(|e| (contour.points()[(e + 1) % nv] - contour.points()[e]).normalize_or_zero())
            .collect();
        let points: Vec<Vec2> = samples.into_iter().map(|(p, _)| p).collect();
        let z = points.len();
        let spacing = contour.perimeter() / z as f64;
        let radius = contour
            .points()
            .iter()
            .map(|p| (*p - center_of_mass).length())
            .fold(0.0, f64::max);
        let max_window = (z - 1) / 2;
        let windows: Vec<usize> = settings
            .scales
            .iter()
            // f·L / spacing = f·z: computed from z so that the window does not depend on the scale.
            .map(|f| ((f * z as f64).round() as usize).clamp(1, max_window.max(1)))
            .collect();
        let mut normals = Vec::with_capacity(1 + windows.len());
        normals.push(normals_at(&points, 1));
        for &k in &windows {
            normals.push(normals_at(&points, k));
        }
        Ok(Self {
            contour,
            points,
            spacing,
            center_of_mass,
            radius,
            settings: settings.clone(),
            windows,
            normals,
            on_hull,
            convex,
            edges,
            edge_dirs,
        })
    }

    /// Whether the chord from sample `i` to sample `j` runs along the boundary: `j` lies on the
    /// line of an edge through `i` (or the other way round). On a convex contour every other
    /// chord between two boundary points is strictly inside.
    pub fn chord_on_boundary(&self, i: usize, j: usize) -> bool {
        let tol = 1e-9 * self.contour.perimeter();
        let on_line = |from: usize, to: usize| {
            self.edges[from].iter().any(|&e| {
                self.edge_dirs[e]
                    .perp_dot(self.points[to] - self.points[from])
                    .abs()
                    <= tol
            })
        };
        on_line(i, j) || on_line(j, i)
    }

    /// Whether the contour is convex (every vertex on its convex hull).
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// Whether sample `i` lies on the boundary of the contour's convex hull: a line leaving
    /// it away from the object never meets the object again.
    pub fn on_hull(&self, i: usize) -> bool {
        self.on_hull[i]
    }

    /// Number of samples z.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Never true for a valid surface.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The samples, counter-clockwise at equal arc length.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// The validated contour the samples come from.
    pub fn contour(&self) -> &Contour {
        &self.contour
    }

    /// Arc length between consecutive samples.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Center of mass c.
    pub fn center_of_mass(&self) -> Vec2 {
        self.center_of_mass
    }

    /// R = max ‖p − c‖.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Perimeter L.
    pub fn perimeter(&self) -> f64 {
        self.contour.perimeter()
    }

    /// Outward unit normal at sample `i`, finest scale.
    pub fn normal(&self, i: usize) -> Vec2 {
        self.normals[0][i]
    }

    /// Outward unit normal at sample `i` smoothed at scale `s` (0-based index into the scales).
    #[cfg(test)]
    pub fn normal_at_scale(&self, i: usize, s: usize) -> Vec2 {
        self.normals[1 + s][i]
    }

    /// The caller's index of the input vertex nearest (along the contour) to sample `i`.
    pub fn source_index(&self, i: usize) -> usize {
        self.contour.source_near_arc(i as f64 * self.spacing)
    }

    /// The sample nearest to the caller's vertex `index`.
    pub fn index_of_source(&self, index: usize) -> Option<usize> {
        let s = self.contour.arc_of_source(index)?;
        Some(((s / self.spacing).round() as usize) % self.points.len())
    }

    /// Distance along the contour between samples a and b (the shorter way round).
    pub fn arc_distance(&self, a: usize, b: usize) -> f64 {
        let z = self.points.len();
        let d = a.abs_diff(b);
        d.min(z - d) as f64 * self.spacing
    }

    /// Samples within `radius` of arc length of sample `i`.
    pub fn arc_neighbourhood(&self, i: usize, radius: f64) -> Vec<usize> {
        let z = self.points.len();
        let k = ((radius / self.spacing).floor() as usize).min((z - 1) / 2);
        (0..=2 * k).map(|j| (i + z + j - k) % z).collect()
    }

    /// Distance from `p` to the contour (BVH point projection).
    #[cfg(test)]
    pub fn distance_to_boundary(&self, p: Vec2) -> f64 {
        use parry2d_f64::query::PointQuery;
        self.contour.polyline().distance_to_local_point(p, false)
    }

    /// Whether `p` lies strictly inside the polygon (BVH point projection).
    pub fn contains(&self, p: Vec2) -> bool {
        let (proj, _) = self
            .contour
            .polyline()
            .project_local_point_assuming_solid_interior_ccw(p);
        proj.is_inside && (proj.point - p).length() > 1e-12 * self.radius
    }

    /// Whether the open segment from `a` in unit direction `dir` of length `len` touches the
    /// contour (BVH ray cast).
    pub fn segment_hits(&self, a: Vec2, dir: Vec2, len: f64) -> bool {
        if len <= 0.0 {
            return false;
        }
        let ray = Ray::new(a, dir);
        self.contour
            .polyline()
            .cast_local_ray(&ray, len, false)
            .is_some()
    }

    fn quality(&self, contacts: &[usize], mu: f64) -> Quality {
        let pts: Vec<(Vec2, Vec2)> = contacts
            .iter()
            .map(|&i| (self.points[i], -self.normals[0][i]))
            .collect();
        quality::quality_2d(&pts, self.center_of_mass, self.radius, mu)
    }
}

/// Outward unit normals from the tangent `p[i+k] − p[i−k]` of a counter-clockwise contour.
fn normals_at(points: &[Vec2], k: usize) -> Vec<Vec2> {
    let z = points.len();
    (0..z)
        .map(|i| {
            let t = points[(i + k) % z] - points[(i + z - k) % z];
            let n = Vec2::new(t.y, -t.x);
            let l = n.length();
            if l > 0.0 { n / l } else { Vec2::new(1.0, 0.0) }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn circle(n: usize, r: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|i| {
                let a = i as f64 / n as f64 * std::f64::consts::TAU;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    }

    #[test]
    fn circle_normals_point_away_from_the_center() {
        let obj = ObjectInput {
            contour: circle(100, 0.05),
            center_of_mass: None,
        };
        let s =
            ContourSurface::new(&obj, &Sampling::Count(200), &FeatureSettings::default()).unwrap();
        assert_eq!(s.len(), 200);
        assert!((s.radius() - 0.05).abs() < 1e-9);
        for i in 0..s.len() {
            let radial = s.points()[i].normalize();
            assert!(s.normal(i).dot(radial) > 0.999, "normal {i}");
            for k in 0..4 {
                assert!(s.normal_at_scale(i, k).dot(radial) > 0.99);
            }
        }
    }

    #[test]
    fn inside_and_ray_queries_agree_with_the_square() {
        let obj = ObjectInput {
            contour: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            center_of_mass: None,
        };
        let s =
            ContourSurface::new(&obj, &Sampling::Count(40), &FeatureSettings::default()).unwrap();
        assert!(s.contains(Vec2::new(0.5, 0.5)));
        assert!(!s.contains(Vec2::new(1.5, 0.5)));
        assert!(s.segment_hits(Vec2::new(0.5, 0.5), Vec2::new(1.0, 0.0), 1.0));
        assert!(!s.segment_hits(Vec2::new(0.5, 0.5), Vec2::new(1.0, 0.0), 0.4));
        assert_eq!(s.index_of_source(1), Some(10));
        assert_eq!(s.source_index(10), 1);
        assert_eq!(s.arc_neighbourhood(0, 0.25), vec![38, 39, 0, 1, 2]);
    }

    #[test]
    fn a_non_finite_center_of_mass_is_named() {
        let obj = ObjectInput {
            contour: circle(10, 1.0),
            center_of_mass: Some([0.0, f64::NAN]),
        };
        let err = ContourSurface::new(&obj, &Sampling::default(), &FeatureSettings::default())
            .unwrap_err();
        assert_eq!(err.field(), "center_of_mass[1]");
    }
}

//! Closed 2D contours: validation, orientation, resampling to equal arc length.

use super::Vec2;
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::shape::Polyline;
use std::sync::OnceLock;

/// Most samples a contour may be resampled to.
pub const MAX_SAMPLES: usize = 10_000_000;

/// Why a list of points is not a usable contour. Indices are the caller's.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContourError {
    /// Fewer than three distinct points remain after dropping consecutive duplicates.
    #[error("a contour needs at least 3 distinct points, found {distinct}")]
    TooFewPoints {
        /// How many distinct points there were.
        distinct: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("contour[{index}][{axis}] is not a finite number")]
    NonFinite {
        /// Index of the point in the caller's list.
        index: usize,
        /// 0 for x, 1 for y.
        axis: usize,
    },
    /// All points are (nearly) collinear.
    #[error("the contour encloses no area (its points are collinear)")]
    ZeroArea,
    /// Two edges cross or overlap.
    #[error(
        "the contour intersects itself: the edge from point {first} crosses the edge from point {second}"
    )]
    SelfIntersection {
        /// Caller's index of the start point of the first edge.
        first: usize,
        /// Caller's index of the start point of the second edge.
        second: usize,
    },
    /// A resampling request that cannot be met.
    #[error("invalid resampling: {reason}")]
    InvalidSampling {
        /// What is wrong with it.
        reason: String,
    },
}

/// A validated simple polygon, counter-clockwise, in metres.
#[derive(Debug, Clone)]
pub struct Contour {
    points: Vec<Vec2>,
    /// Caller's index of each kept point.
    source: Vec<usize>,
    /// For each caller index, the kept point it maps to (duplicates map to the point they repeat).
    to_kept: Vec<usize>,
    /// Cumulative arc length at each kept point, from point 0 (`cumulative[0] = 0`).
    cumulative: Vec<f64>,
    perimeter: f64,
    area: f64,
    centroid: Vec2,
    /// Whether the caller's points were clockwise (what the tests check).
    #[cfg(test)]
    reversed: bool,
    convex: bool,
    polyline: OnceLock<Polyline>,
}

impl Contour {
    /// Validates `points` (a closed polygon; the last point need not repeat the first).
    ///
    /// # Errors
    /// [`ContourError`] naming the offending index: a non-finite coordinate, fewer than three
    /// distinct points, zero area, or a self-intersection.
    pub fn new(points: &[[f64; 2]]) -> Result<Self, ContourError> {
        for (index, p) in points.iter().enumerate() {
            for (axis, v) in p.iter().enumerate() {
                if !v.is_finite() {
                    return Err(ContourError::NonFinite { index, axis });
                }
            }
        }
        let mut kept: Vec<Vec2> = Vec::with_capacity(points.len());
        let mut source: Vec<usize> = Vec::with_capacity(points.len());
        let mut to_kept = vec![0usize; points.len()];
        for (i, p) in points.iter().enumerate() {
            let v = Vec2::new(p[0], p[1]);
            if kept.last().is_some_and(|l| *l == v) {
                to_kept[i] = kept.len() - 1;
                continue;
            }
            to_kept[i] = kept.len();
            kept.push(v);
            source.push(i);
        }
        // The closing point may repeat the first one.
        while kept.len() > 1 && kept.last() == kept.first() {
            kept.pop();
            source.pop();
            let last = kept.len();
            for t in to_kept.iter_mut() {
                if *t >= last {
                    *t = 0;
                }
            }
        }
        if kept.len() < 3 {
            return Err(ContourError::TooFewPoints {
                distinct: kept.len(),
            });
        }
        let n = kept.len();
        let mut twice_area = 0.0;
        let mut cx = 0.0;
        let mut cy = 0.0;
        let mut perimeter = 0.0;
        for i in 0..n {
            let a = kept[i];
            let b = kept[(i + 1) % n];
            let cross = a.x * b.y - b.x * a.y;
            twice_area += cross;
            cx += (a.x + b.x) * cross;
            cy += (a.y + b.y) * cross;
            perimeter += (b - a).length();
        }
        if twice_area.abs() <= 1e-12 * perimeter * perimeter {
            // No area: either every point is on one line, or the outline crosses itself so
            // that its lobes cancel (a symmetric bow tie).
            let far = kept
                .iter()
                .copied()
                .max_by(|a, b| (*a - kept[0]).length().total_cmp(&(*b - kept[0]).length()))
                .unwrap_or(kept[0]);
            let line = far - kept[0];
            let collinear = kept
                .iter()
                .all(|p| line.perp_dot(*p - kept[0]).abs() <= 1e-12 * line.length() * perimeter);
            if !collinear {
                check_simple(&closed_polyline(&kept), |i| caller_edge(&source, false, i))?;
            }
            return Err(ContourError::ZeroArea);
        }
        let centroid = Vec2::new(cx / (3.0 * twice_area), cy / (3.0 * twice_area));
        let area = 0.5 * twice_area.abs();
        let reversed = twice_area < 0.0;
        // Counter-clockwise order, starting at the vertex farthest from the centroid (the
        // first of those within rounding of the farthest): where the caller's list starts does
        // not change the samples, so plans do not depend on it.
        let ccw: Vec<usize> = if reversed {
            std::iter::once(0).chain((1..n).rev()).collect()
        } else {
            (0..n).collect()
        };
        let dist = |k: usize| (kept[ccw[k]] - centroid).length();
        let far = (0..n).map(dist).fold(0.0, f64::max);
        let start = (0..n).find(|&k| dist(k) >= far * (1.0 - 1e-9)).unwrap_or(0);
        let order: Vec<usize> = (0..n).map(|k| ccw[(start + k) % n]).collect();
        let mut position = vec![0usize; n];
        for (k, &old) in order.iter().enumerate() {
            position[old] = k;
        }
        let kept: Vec<Vec2> = order.iter().map(|&o| kept[o]).collect();
        let source: Vec<usize> = order.iter().map(|&o| source[o]).collect();
        for t in to_kept.iter_mut() {
            *t = position[*t];
        }
        // A counter-clockwise polygon that only turns left, once around, is convex and simple:
        // no intersection test (nor BVH) needed. Otherwise the BVH built for the test is kept
        // for the planner's ray casts.
        let convex = is_convex_ccw(&kept);
        let polyline = OnceLock::new();
        if !convex {
            let pl = closed_polyline(&kept);
            // Edges are named by the caller's index of their first point (in the caller's
            // order an edge runs backwards when the contour was reversed).
            check_simple(&pl, |i| caller_edge(&source, reversed, i))?;
            let _ = polyline.set(pl);
        }
        let mut cumulative = Vec::with_capacity(n);
        let mut acc = 0.0;
        for i in 0..n {
            cumulative.push(acc);
            acc += (kept[(i + 1) % n] - kept[i]).length();
        }
        Ok(Self {
            points: kept,
            source,
            to_kept,
            cumulative,
            perimeter: acc,
            area,
            centroid,
            #[cfg(test)]
            reversed,
            convex,
            polyline,
        })
    }

    /// Whether the polygon is convex.
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// The contour as a closed parry polyline with its BVH (built on first use for convex
    /// contours, which never need it for validation).
    pub fn polyline(&self) -> &Polyline {
        self.polyline.get_or_init(|| closed_polyline(&self.points))
    }

    /// The kept vertices, counter-clockwise.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Number of kept vertices.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: a valid contour has at least three vertices.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Enclosed area in m².
    pub fn area(&self) -> f64 {
        self.area
    }

    /// Area centroid of the polygon.
    pub fn centroid(&self) -> Vec2 {
        self.centroid
    }

    /// Perimeter L in metres.
    pub fn perimeter(&self) -> f64 {
        self.perimeter
    }

    /// Whether the caller's points were clockwise and had to be reversed.
    #[cfg(test)]
    pub fn was_reversed(&self) -> bool {
        self.reversed
    }

    /// Number of points the caller gave (before dropping duplicates).
    pub fn source_len(&self) -> usize {
        self.to_kept.len()
    }

    /// Arc-length position (from kept vertex 0, counter-clockwise) of the caller's point `index`.
    pub fn arc_of_source(&self, index: usize) -> Option<f64> {
        self.to_kept.get(index).map(|&k| self.cumulative[k])
    }

    /// The caller's index of the vertex nearest (along the contour) to arc position `s`.
    pub fn source_near_arc(&self, s: f64) -> usize {
        let s = s.rem_euclid(self.perimeter);
        let i = self
            .cumulative
            .partition_point(|&c| c <= s)
            .saturating_sub(1);
        let next = (i + 1) % self.points.len();
        let next_arc = if next == 0 {
            self.perimeter
        } else {
            self.cumulative[next]
        };
        let k = if s - self.cumulative[i] <= next_arc - s {
            i
        } else {
            next
        };
        self.source[k]
    }

    /// The point at arc position `s` (taken modulo the perimeter).
    #[cfg(test)]
    pub fn point_at_arc(&self, s: f64) -> Vec2 {
        let n = self.points.len();
        let s = s.rem_euclid(self.perimeter);
        let i = self
            .cumulative
            .partition_point(|&c| c <= s)
            .saturating_sub(1);
        let a = self.points[i];
        let b = self.points[(i + 1) % n];
        let len = (b - a).length();
        let t = if len > 0.0 {
            (s - self.cumulative[i]) / len
        } else {
            0.0
        };
        a + (b - a) * t.clamp(0.0, 1.0)
    }

    /// `count` points at equal arc length, starting at vertex 0, counter-clockwise.
    ///
    /// # Errors
    /// [`ContourError::InvalidSampling`] unless `3 ≤ count ≤ MAX_SAMPLES`.
    pub fn resample_count(&self, count: usize) -> Result<Vec<Vec2>, ContourError> {
        Ok(self
            .resample_with_edges(count)?
            .into_iter()
            .map(|(p, _)| p)
            .collect())
    }

    /// Like [`Contour::resample_count`], with each sample's edge: the kept vertex it lies at or
    /// after (the sample is on the edge from that vertex to the next).
    ///
    /// # Errors
    /// [`ContourError::InvalidSampling`] when `count < 3`.
    pub fn resample_with_edges(&self, count: usize) -> Result<Vec<(Vec2, usize)>, ContourError> {
        if !(3..=MAX_SAMPLES).contains(&count) {
            return Err(ContourError::InvalidSampling {
                reason: format!("3 to {MAX_SAMPLES} samples can be asked for, not {count}"),
            });
        }
        let step = self.perimeter / count as f64;
        let n = self.points.len();
        let mut out = Vec::with_capacity(count);
        let mut seg = 0usize;
        for k in 0..count {
            let s = k as f64 * step;
            while seg + 1 < n && self.cumulative[seg + 1] <= s {
                seg += 1;
            }
            let a = self.points[seg];
            let b = self.points[(seg + 1) % n];
            let len = (b - a).length();
            let t = if len > 0.0 {
                (s - self.cumulative[seg]) / len
            } else {
                0.0
            };
            out.push((a + (b - a) * t.clamp(0.0, 1.0), seg));
        }
        Ok(out)
    }

    /// For each kept vertex, whether it lies on the boundary of the convex hull (collinear
    /// points on a hull edge included).
    pub fn hull_membership(&self) -> Vec<bool> {
        let n = self.points.len();
        if self.convex {
            return vec![true; n];
        }
        // Keep collinear points: a point on a hull edge is on the hull's boundary.
        let tol = -1e-12 * self.perimeter * self.perimeter;
        let mut on = vec![false; n];
        for chain in super::monotone_chains(&self.points, tol) {
            for i in chain {
                on[i] = true;
            }
        }
        on
    }

    /// Points at (about) `spacing` metres of arc apart: the count is `round(L / spacing)`.
    ///
    /// # Errors
    /// [`ContourError::InvalidSampling`] when the spacing is not positive and finite, or gives
    /// fewer than three or more than [`MAX_SAMPLES`] points.
    #[cfg(test)]
    pub fn resample_spacing(&self, spacing: f64) -> Result<Vec<Vec2>, ContourError> {
        self.resample_count(self.count_for_spacing(spacing)?)
    }

    /// The sample count `round(L / spacing)`.
    ///
    /// # Errors
    /// As [`Contour::resample_spacing`].
    pub fn count_for_spacing(&self, spacing: f64) -> Result<usize, ContourError> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(ContourError::InvalidSampling {
                reason: format!("spacing must be a positive number of metres, got {spacing}"),
            });
        }
        let count = (self.perimeter / spacing).round();
        if count > MAX_SAMPLES as f64 {
            return Err(ContourError::InvalidSampling {
                reason: format!("spacing {spacing} m gives more than {MAX_SAMPLES} samples"),
            });
        }
        Ok(count as usize)
    }
}

/// Orientation of the triangle (a, b, c): > 0 counter-clockwise.
fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    (b - a).perp_dot(c - a)
}

fn on_segment(a: Vec2, b: Vec2, p: Vec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether the closed segments ab and cd share a point.
pub(crate) fn segments_intersect(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> bool {
    let d1 = orient(c, d, a);
    let d2 = orient(c, d, b);
    let d3 = orient(a, b, c);
    let d4 = orient(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// The caller's index of the first point of counter-clockwise edge `i` (the edge runs backwards
/// in the caller's order when the contour was reversed).
fn caller_edge(source: &[usize], reversed: bool, i: usize) -> usize {
    if reversed {
        source[(i + 1) % source.len()]
    } else {
        source[i]
    }
}

fn closed_polyline(points: &[Vec2]) -> Polyline {
    let n = points.len() as u32;
    let indices: Vec<[u32; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
    Polyline::new(points.to_vec(), Some(indices))
}

/// Whether a counter-clockwise polygon turns left (or goes straight) at every vertex and
/// winds once: then it is convex and simple.
fn is_convex_ccw(points: &[Vec2]) -> bool {
    let n = points.len();
    let mut turning = 0.0;
    for i in 0..n {
        let a = points[(i + n - 1) % n];
        let b = points[i];
        let c = points[(i + 1) % n];
        let (u, v) = (b - a, c - b);
        let cross = u.perp_dot(v);
        if cross < -1e-12 * u.length() * v.length() {
            return false;
        }
        turning += cross.atan2(u.dot(v));
    }
    (turning - std::f64::consts::TAU).abs() < 1e-6
}

/// Rejects self-intersecting polygons in O(n log n) expected time with the polyline's BVH
/// over its edges; `start(i)` names edge i by the caller's index of its first point.
fn check_simple(polyline: &Polyline, start: impl Fn(usize) -> usize) -> Result<(), ContourError> {
    let points = polyline.vertices();
    let n = points.len();
    let edge = |i: usize| (points[i], points[(i + 1) % n]);
    let pair = |i: usize, j: usize| {
        let (a, b) = (start(i), start(j));
        ContourError::SelfIntersection {
            first: a.min(b),
            second: a.max(b),
        }
    };
    let bvh = polyline.bvh();
    for i in 0..n {
        let (a, b) = edge(i);
        // Adjacent edges share a vertex; they only intersect if one folds back on the other.
        let (_, c) = edge((i + 1) % n);
        if (b - a).perp_dot(c - b) == 0.0 && (b - a).dot(c - b) < 0.0 {
            return Err(pair(i, (i + 1) % n));
        }
        let aabb = Aabb::new(a.min(b), a.max(b));
        for j in bvh.intersect_aabb(&aabb) {
            let j = j as usize;
            if j <= i || j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            let (c, d) = edge(j);
            if segments_intersect(a, b, c, d) {
                return Err(pair(i, j));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Vec<[f64; 2]> {
        vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
    }

    #[test]
    fn a_clockwise_square_is_reversed_and_keeps_area_and_centroid() {
        let mut pts = square();
        pts.reverse();
        let c = Contour::new(&pts).unwrap();
        assert!(c.was_reversed());
        assert!((c.area() - 1.0).abs() < 1e-12);
        assert!((c.centroid() - Vec2::new(0.5, 0.5)).length() < 1e-12);
        assert!((c.perimeter() - 4.0).abs() < 1e-12);
        let p = c.points();
        let mut twice = 0.0;
        for i in 0..p.len() {
            twice += p[i].perp_dot(p[(i + 1) % p.len()]);
        }
        assert!(twice > 0.0);
    }

    #[test]
    fn consecutive_duplicates_and_a_closing_point_are_dropped() {
        let pts = vec![
            [0.0, 0.0],
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.0, 0.0],
        ];
        let c = Contour::new(&pts).unwrap();
        assert_eq!(c.len(), 4);
        assert_eq!(c.arc_of_source(1), Some(0.0));
        assert_eq!(c.arc_of_source(5), Some(0.0));
        assert_eq!(c.arc_of_source(2), Some(1.0));
    }

    #[test]
    fn non_finite_coordinates_name_their_index_and_axis() {
        let mut pts = square();
        pts[2][1] = f64::NAN;
        assert_eq!(
            Contour::new(&pts).unwrap_err(),
            ContourError::NonFinite { index: 2, axis: 1 }
        );
        pts[2][1] = 1.0;
        pts[3][0] = f64::INFINITY;
        assert_eq!(
            Contour::new(&pts).unwrap_err(),
            ContourError::NonFinite { index: 3, axis: 0 }
        );
    }

    #[test]
    fn too_few_points_zero_area_and_bow_ties_are_rejected() {
        assert_eq!(
            Contour::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]).unwrap_err(),
            ContourError::TooFewPoints { distinct: 2 }
        );
        assert_eq!(
            Contour::new(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]).unwrap_err(),
            ContourError::ZeroArea
        );
        let bow = [[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [1.0, -1.0]];
        assert!(matches!(
            Contour::new(&bow).unwrap_err(),
            ContourError::SelfIntersection {
                first: 0,
                second: 2
            }
        ));
        // A symmetric bow tie has zero net area but is a self-intersection, not a line.
        let sym = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(matches!(
            Contour::new(&sym).unwrap_err(),
            ContourError::SelfIntersection {
                first: 0,
                second: 2
            }
        ));
        let spike = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        assert!(matches!(
            Contour::new(&spike).unwrap_err(),
            ContourError::SelfIntersection { .. }
        ));
    }

    #[test]
    fn resampling_a_four_vertex_outline_gives_equal_spacing() {
        let c = Contour::new(&square()).unwrap();
        let s = c.resample_count(40).unwrap();
        assert_eq!(s.len(), 40);
        for i in 0..40 {
            let d = (s[(i + 1) % 40] - s[i]).length();
            assert!((d - 0.1).abs() < 1e-9, "gap {i} is {d}");
        }
        let s = c.resample_spacing(0.25).unwrap();
        assert_eq!(s.len(), 16);
        assert!(c.resample_count(2).is_err());
        assert!(c.resample_spacing(0.0).is_err());
    }

    #[test]
    fn arc_positions_map_back_to_source_vertices() {
        let c = Contour::new(&square()).unwrap();
        assert_eq!(c.source_near_arc(0.1), 0);
        assert_eq!(c.source_near_arc(0.9), 1);
        assert_eq!(c.source_near_arc(3.9), 0);
        assert!((c.point_at_arc(1.5) - Vec2::new(1.0, 0.5)).length() < 1e-12);
    }
}

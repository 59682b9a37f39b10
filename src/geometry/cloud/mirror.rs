//! A single view's hidden side: the center of a view on its support, the symmetry axis
//! (Bohg et al.'s free-space test), the mirrored points and the walls hung from the seen rim.

use super::CloudSurface;
use super::downsample::voxel_key;
use super::validate::CloudInput;
use super::validate::vec3;
use super::validate::{Plane, invalid};
use crate::geometry::{GeometryError, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZeroUsize;
use std::sync::{Arc, OnceLock};

/// The least and greatest of `points` along `axis`.
pub(super) fn extent(points: &[Vec3], axis: Vec3) -> (f64, f64) {
    points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p.dot(axis)), hi.max(p.dot(axis)))
        })
}

/// A single view's flat top ([`CloudSurface::symmetry_axis`]): seen points whose normal is
/// within this cosine of the support's (18°) near the highest one.
pub(super) const TOP_COS: f64 = 0.95;

/// A flat top must hold at least this many seen points to place the axis.
pub(super) const TOP_POINTS: usize = 20;

/// A flat top places the axis when it reaches across at least this share of the seen width
/// (a bottle's cap does not).
pub(super) const TOP_SHARE: f64 = 0.6;

/// Fewer seen points than this keep the two candidates' choice rather than search the axis
/// ([`CloudSurface::symmetry_axis`]): too sparse a view says too little about where its
/// turned points fit.
pub(super) const SEARCH_POINTS: usize = 100;

/// The normal lines of a single view's sides place a round object's axis
/// ([`normal_lines_axis`]) when they cross from directions spread at least this much: the
/// smaller eigenvalue of their 2 × 2 normal matrix over the larger (1 for directions all
/// round, 0.22 for a quarter turn of them, 0 for one face's).
pub(super) const LINES_COND: f64 = 0.3;

/// A view's sides are round about an axis when, in the slices of [`ROUND_SLICE`] of height,
/// their distances from it deviate from each slice's median by at most this share of it (each
/// slice's median deviation, averaged over the slices weighted by their points).
pub(super) const ROUND_SPREAD: f64 = 0.04;

/// On a view with a flat top (or of fewer than [`SEARCH_POINTS`] points, or from straight
/// above) whose sides do not place the axis ([`normal_lines_axis`]), the half-width guess of
/// the axis (behind the near flank) replaces the middle of the extents only when its turned
/// points' cost is under this share of theirs ([`CloudSurface::symmetry_axis`]).
pub(super) const ROUND_MARGIN: f64 = 0.9;

/// The height of the slices [`ROUND_SPREAD`] is measured in, metres.
pub(super) const ROUND_SLICE: f64 = 0.005;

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
pub(super) fn normal_lines_axis(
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

/// The most cells a wall hung under a view's rim reaches down (`CloudSurface::hanging_sides`):
/// 256 cells of two spacings, half a metre at 1 mm.
pub(super) const MAX_WALL_CELLS: usize = 256;

impl CloudSurface {
    /// For a single view of an object standing on `plane`, seen from `viewpoint`, where its
    /// center probably is: halfway up from the plane to the highest seen point, and across
    /// the plane at the middle of the seen points' extents along and across the camera's
    /// horizontal line of sight. A camera above the table sees the
    /// object's top and both its flanks, so those extents reach nearly across the object;
    /// the points' centroid, which lies on the seen side, would put the mirrored hidden side
    /// inside the seen one. `None` when no point is above the plane.
    pub(super) fn estimated_center(&self, plane: Plane, viewpoint: Vec3) -> Option<Vec3> {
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
    pub(super) fn mirror_hidden_side(
        &mut self,
        viewpoint: Option<Vec3>,
    ) -> Result<(), GeometryError> {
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
    pub(super) fn hanging_sides(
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
    /// fewer than [`SEARCH_POINTS`] points or from straight above keeps the two candidates.
    /// Also moves the estimate a quarter ray step away from the camera first (see the code).
    pub(super) fn symmetry_axis(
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
    pub(super) fn camera_test(
        &self,
        clear: f64,
        viewpoint: Option<Vec3>,
    ) -> impl Fn(Vec3) -> bool + '_ {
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
}

impl CloudSurface {
    /// The hidden side of a one-sided cloud ([`CloudSurface::new`] with `complete`): the
    /// center estimated when the caller gave none (a view from a `viewpoint` on a support),
    /// then the mirror through it.
    pub(super) fn complete_hidden_side(
        &mut self,
        object: &CloudInput,
    ) -> Result<(), GeometryError> {
        if object.center_of_mass.is_none() && self.is_one_sided() {
            let viewpoint = object.viewpoint.as_ref().map(vec3);
            if let (Some(plane), Some(v)) = (self.obstacles.support, viewpoint)
                && let Some(c) = self.estimated_center(plane, v)
            {
                self.center_of_mass = c;
                self.center_estimated = true;
                self.radius = self
                    .points
                    .iter()
                    .map(|p| (*p - c).length())
                    .fold(0.0, f64::max);
            }
        }
        if object.center_of_mass.is_some() || self.center_estimated {
            self.mirror_hidden_side(object.viewpoint.as_ref().map(vec3))?;
        }
        Ok(())
    }
}

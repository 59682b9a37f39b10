//! The 3D jaw: where its pads close on a pair of points, and whether its body, coming from
//! one of its approaches, stays clear of the object, the hidden side and the obstacles.

use super::{
    APPROACHES, CLEARANCE, CONFORM, DEPTHS, HIDDEN_CLEARANCE, MIN_PAD_COS, OPPOSED_COS,
    PALM_MARGIN, ParallelJaw, SQUARE_COS, SQUARE_OFFSET, approach_dirs,
};
use crate::geometry::cloud::Cells;
use crate::geometry::{CloudSurface, Vec3};

/// A 3D grasp of the jaw: where the jaws close and from where the gripper comes.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grip3 {
    pub(super) a: Vec3,
    pub(super) d: Vec3,
    pub(super) width: f64,
    /// Whether the pad at a, and at b, may rest on a concave face ([`CONFORM`]).
    pub(super) square: [bool; 2],
    /// The reference the `approach` angle is measured from (unit, ⟂ d).
    pub(super) reference: Vec3,
    /// How far (metres) the pads' centres lie beyond the contacts along the approach: one of
    /// [`DEPTHS`] times half a pad.
    pub(super) depth: f64,
}

impl ParallelJaw {
    /// Aperture and the closing line entering the cloud at both contacts.
    ///
    /// The jaws close along the line between the contacts, or square to the faces
    /// ([`SQUARE_OFFSET`]) when the two normals oppose within 20° and the contacts lie within
    /// a quarter pad of each other across that direction: across a wall a few millimetres
    /// thick, the line between two sampled points is tilted by the noise and by how far
    /// apart they happen to be, while flat pads close square to the wall.
    pub(super) fn grip_3d(&self, s: &CloudSurface, i: usize, j: usize) -> Option<Grip3> {
        let (a, b) = (s.points()[i], s.points()[j]);
        let gap = (b - a).length();
        if gap == 0.0 {
            return None;
        }
        let line = (b - a) / gap;
        let (ni, nj) = (s.normal(i), s.normal(j));
        let d = match (nj - ni).try_normalize() {
            Some(square)
                if ni.dot(nj) <= -OPPOSED_COS
                    && square.dot(line) >= MIN_PAD_COS
                    && ((b - a) - square * (b - a).dot(square)).length()
                        <= SQUARE_OFFSET * self.params.finger_width =>
            {
                square
            }
            _ => line,
        };
        let width = (b - a).dot(d);
        // A contact on a single view's hidden side lies where the mirror put it, not where
        // the object is: the jaws open past it by HIDDEN_CLEARANCE more.
        let hidden = if s.is_observed(i) && s.is_observed(j) {
            0.0
        } else {
            HIDDEN_CLEARANCE
        };
        let widest = self.params.max_aperture - self.params.aperture_clearance - hidden;
        if !(width >= self.params.min_aperture && width <= widest) || width <= 0.0 {
            return None;
        }
        if !(ni.dot(d) < -MIN_PAD_COS && nj.dot(d) > MIN_PAD_COS) {
            return None;
        }
        // The closing segment runs through the contacts' midpoint.
        let mid = (a + b) * 0.5;
        let a = mid - d * (width / 2.0);
        let perp = |v: Vec3| v - d * v.dot(d);
        let towards = perp(s.center_of_mass() - mid);
        let reference = if towards.length() > 0.1 * s.radius() {
            towards.normalize()
        } else {
            let down = perp(-Vec3::Z);
            if down.length() > 0.1 {
                down.normalize()
            } else {
                perp(Vec3::X).normalize()
            }
        };
        Some(Grip3 {
            a,
            d,
            width,
            square: [ni.dot(d) <= -SQUARE_COS, nj.dot(d) >= SQUARE_COS],
            reference,
            depth: 0.0,
        })
    }

    /// Whether cloud point k, at `x` along the closing direction from the grip's start and
    /// `r2` (squared) from the closing line, is where a pad square on a concave face rests
    /// ([`CONFORM`]) rather than a collision: behind a square contact, on that contact's
    /// face, by at most `CONFORM` · `finger_width` · min(1, (r / half a pad)²) — as far
    /// behind as a face curving away from the pad's center can be, so that a lip or a step
    /// beside the contact stays a collision — and by less than the fully open pad, which must
    /// still clear them by half `aperture_clearance`.
    pub(super) fn pad_rests_on(
        &self,
        s: &CloudSurface,
        g: &Grip3,
        k: usize,
        x: f64,
        r2: f64,
    ) -> bool {
        // Only a pad centred on its contact: the allowance is how far a face curving away
        // from the pad's center can be behind it, and set back (`depth`) the pad is flat
        // on whatever is proud of the contact beside it.
        if g.square == [false, false] || g.depth != 0.0 {
            return false;
        }
        let p = &self.params;
        let hw = p.finger_width / 2.0;
        let curve = (r2 / (hw * hw)).min(1.0);
        let conform = (CONFORM * p.finger_width * curve)
            .min((p.max_aperture - g.width - p.aperture_clearance) / 2.0);
        let facing = s.normal(k).dot(g.d);
        (g.square[0] && x < 0.0 && x >= -conform && facing < -MIN_PAD_COS)
            || (g.square[1] && x > g.width && x <= g.width + conform && facing > MIN_PAD_COS)
    }

    /// Approach direction k of a grip.
    pub(super) fn approach(g: &Grip3, k: usize) -> Vec3 {
        let e = g.d.cross(g.reference);
        let (cs, sn) = approach_dirs()[k];
        g.reference * cs + e * sn
    }

    /// Which of the [`APPROACHES`] directions leave the hand's body free of cloud points and
    /// of the obstacles (bit k: direction k); with `first_only`, at most the first such
    /// direction. The body is three boxes:
    /// - each jaw, `finger_width` wide across the closing line, from `finger_length` behind
    ///   its pad's center to half a pad beyond it along the approach (the pad's center is
    ///   `g.depth` beyond the contact), and along the closing line over the whole sweep of
    ///   its finger: from fully open (`max_aperture`, centered on the grasp, plus
    ///   `finger_depth` for the finger's own thickness) in to the contact;
    /// - the palm, `palm_width` × `palm_depth` × `palm_height` grown by [`PALM_MARGIN`] on
    ///   its sides and face, centered between the pads, behind the fingers' roots.
    ///
    /// The cloud is taken by `cells` ([`CloudSurface::cells`] or
    /// [`CloudSurface::body_cells`]): a cell whose ball cannot
    /// meet a jaw or the palm for any direction is dropped once (most of an object lies
    /// within `finger_length` of the closing line and between the jaws), and for each
    /// direction only the points of the cells whose balls may meet that direction's boxes are
    /// tested, until one is inside.
    pub(super) fn free_approaches(
        &self,
        s: &CloudSurface,
        g: &Grip3,
        first_only: bool,
        cells: &Cells,
    ) -> u8 {
        let p = &self.params;
        let hw = p.finger_width / 2.0;
        let clear = CLEARANCE * p.finger_width;
        let fl = p.finger_length;
        let c = g.width / 2.0;
        let reach = p.max_aperture / 2.0 + p.finger_depth;
        let (jaw_lo, jaw_hi) = (c - reach, c + reach);
        // The palm grown by PALM_MARGIN on its sides and its face.
        let (palm_half_w, palm_half_d) = (
            p.palm_width / 2.0 + PALM_MARGIN,
            p.palm_depth / 2.0 + PALM_MARGIN,
        );
        let palm_front = fl - PALM_MARGIN;
        let (x_lo, x_hi) = (jaw_lo.min(c - palm_half_w), jaw_hi.max(c + palm_half_w));
        let back = fl + p.palm_height;
        let e0 = g.d.cross(g.reference);
        let dirs = approach_dirs();
        let blocked = self.blocked_by_obstacles(s, g, &dirs);
        if blocked == ((1u16 << APPROACHES) - 1) as u8 {
            return 0;
        }
        // Where a jaw may be along the closing line (x), with `rho` of slack.
        let jaw_x = |x: f64, rho: f64| {
            (x + rho >= jaw_lo && x - rho <= -clear)
                || (x + rho >= g.width + clear && x - rho <= jaw_hi)
        };
        let palm_x = |x: f64, rho: f64| (x - c).abs() - rho <= palm_half_w;
        // Along the approach and across the pad, from the components along `reference` and
        // e0 (u = reference·cos + e0·sin; the pad's width runs along d × u).
        let turn = |(ra, rb): (f64, f64), (cs, sn): (f64, f64)| {
            (ra * cs + rb * sn, (rb * cs - ra * sn).abs())
        };
        // The cells that may meet a jaw or the palm for some direction: their balls' x,
        // components and radius. From the contacts, a jaw lies from depth − fl to depth + hw
        // along and within hw across of the closing line, the palm (with its margin) from
        // depth − back to depth − palm_front along and within half its depth across.
        // The pads' centres lie `depth` beyond the contacts: along is measured from them.
        let depth = g.depth;
        let jaw_r = (fl - depth).abs().max((hw + depth).abs()).hypot(hw);
        let palm_r = (back - depth)
            .abs()
            .max((palm_front - depth).abs())
            .hypot(palm_half_d);
        let palm_lo = (palm_front - depth).max(0.0);
        let near: Vec<(usize, f64, (f64, f64), f64)> = cells
            .balls
            .iter()
            .enumerate()
            .filter_map(|(cell, &(center, rho))| {
                let q = center - g.a;
                let x = q.dot(g.d);
                if x + rho < x_lo || x - rho > x_hi {
                    return None;
                }
                let r = q - g.d * x;
                let len = r.length();
                let palm = palm_x(x, rho) && len + rho >= palm_lo && len - rho <= palm_r;
                let jaw = jaw_x(x, rho) && len - rho <= jaw_r;
                (palm || jaw).then(|| (cell, x, (r.dot(g.reference), r.dot(e0)), rho))
            })
            .collect();
        let mut free = 0u8;
        for (bit, &dir) in dirs.iter().enumerate() {
            if blocked & (1 << bit) != 0 {
                continue;
            }
            let inside = near
                .iter()
                .filter(|&&(_, x, components, rho)| {
                    let (along, lateral) = turn(components, dir);
                    let (along, lateral) = (along - depth, lateral - rho);
                    (palm_x(x, rho)
                        && lateral <= palm_half_d
                        && along + rho >= -back
                        && along - rho <= -palm_front)
                        || (jaw_x(x, rho)
                            && lateral <= hw
                            && along + rho >= -fl
                            && along - rho <= hw)
                })
                .flat_map(|&(cell, ..)| cells.points(cell))
                .any(|(point, k)| {
                    let q = point - g.a;
                    let x = q.dot(g.d);
                    let (in_palm, in_jaw) = (palm_x(x, 0.0), jaw_x(x, 0.0));
                    if !in_palm && !in_jaw {
                        return false;
                    }
                    let r = q - g.d * x;
                    let (along, lateral) = turn((r.dot(g.reference), r.dot(e0)), dir);
                    let along = along - depth;
                    (in_palm && lateral <= palm_half_d && along >= -back && along <= -palm_front)
                        || (in_jaw
                            && lateral <= hw
                            && along >= -fl
                            && along <= hw
                            && !self.pad_rests_on(s, g, k, x, r.length_squared()))
                });
            if !inside {
                free |= 1 << bit;
                if first_only {
                    break;
                }
            }
        }
        free
    }

    /// The approach directions (bit k) whose hand crosses the support plane or enters a
    /// keep-out box: the jaws over their whole sweep, and the palm.
    pub(super) fn blocked_by_obstacles(
        &self,
        s: &CloudSurface,
        g: &Grip3,
        dirs: &[(f64, f64)],
    ) -> u8 {
        let obstacles = s.obstacles();
        if obstacles.is_empty() {
            return 0;
        }
        let p = &self.params;
        let hw = p.finger_width / 2.0;
        let fl = p.finger_length;
        let e0 = g.d.cross(g.reference);
        // Along the closing line: a jaw sweeps from its contact out to the full opening and
        // its thickness.
        let sweep = (p.max_aperture - g.width) / 2.0 + p.finger_depth;
        let jaw_along = (hw - fl) / 2.0;
        let jaw_half = [sweep / 2.0, hw, (hw + fl) / 2.0];
        let palm_half = [p.palm_width / 2.0, p.palm_depth / 2.0, p.palm_height / 2.0];
        let mut blocked = 0u8;
        for (bit, &(cs, sn)) in dirs.iter().enumerate() {
            let u = g.reference * cs + e0 * sn;
            let axes = [g.d, g.d.cross(u), u];
            // Between the pads' centres.
            let mid = g.a + g.d * (g.width / 2.0) + u * g.depth;
            let jaws = [-1.0, 1.0]
                .map(|side| mid + g.d * (side * (g.width / 2.0 + sweep / 2.0)) + u * jaw_along);
            let palm = mid - u * (fl + p.palm_height / 2.0);
            if jaws
                .iter()
                .any(|&c| obstacles.hit_by_box(c, axes, jaw_half))
                || obstacles.hit_by_box(palm, axes, palm_half)
            {
                blocked |= 1 << bit;
            }
        }
        blocked
    }

    /// A cheap exact rejection before [`ParallelJaw::free_approaches`]: a cloud point just
    /// behind a contact (within two clearances of the jaw's face) and within half a pad of the
    /// closing line is inside that jaw whatever the approach. It finds the common case of a
    /// closing line that meets the surface at a slant, among the neighbours of each contact
    /// within one small radius (the same for every pair, so the surface keeps them).
    pub(super) fn blocked_near(&self, s: &CloudSurface, g: &Grip3, i: usize, j: usize) -> bool {
        let p = &self.params;
        // Within this distance of the closing line a point is in the jaw for every approach:
        // the jaw's cross-section holds the disc of radius min(half a pad, its reach).
        let hw = (p.finger_width / 2.0).min(p.finger_length);
        let clear = CLEARANCE * p.finger_width;
        let band = (2.0 * clear).min(p.finger_depth);
        let rho = (hw * hw + band * band).sqrt();
        // With the pads' centres `depth` beyond the contacts the jaw spans depth − fl to
        // depth + hw along any approach: the disc it holds is narrower. The neighbours are
        // those of the widest radius (a surface tables one), tested against this one.
        let depth = g.depth;
        let hw = hw
            .min(p.finger_length - depth)
            .min(p.finger_width / 2.0 + depth);
        [(i, true), (j, false)].into_iter().any(|(c, first)| {
            s.near_point(c, rho).iter().any(|&k| {
                let q = s.points()[k as usize] - g.a;
                let x = q.dot(g.d);
                let behind = if first {
                    x <= -clear && x >= -band
                } else {
                    x >= g.width + clear && x <= g.width + band
                };
                let r2 = (q - g.d * x).length_squared();
                behind && r2 <= hw * hw && !self.pad_rests_on(s, g, k as usize, x, r2)
            })
        })
    }

    /// The free approach directions of a contact pair (at most one with `first_only`), at
    /// the first of [`DEPTHS`] that has any.
    pub(super) fn approaches_3d(
        &self,
        s: &CloudSurface,
        i: usize,
        j: usize,
        first_only: bool,
    ) -> Vec<(Grip3, Vec3)> {
        let Some(grip) = self.grip_3d(s, i, j) else {
            return Vec::new();
        };
        // The first of DEPTHS at which some approach is free, and its free approaches.
        for depth in DEPTHS {
            let g = Grip3 {
                depth: depth * self.params.finger_width / 2.0,
                ..grip
            };
            if self.blocked_near(s, &g, i, j) {
                continue;
            }
            // Step 2 asks of every candidate pair whether one approach is free: the thinned
            // points answer, fast; the sets step 3 ranked get their approaches from the
            // caller's points, which thinning may have moved out of a jaw.
            let cells = if first_only {
                s.cells()
            } else {
                s.body_cells()
            };
            let free = self.free_approaches(s, &g, first_only, cells);
            if free != 0 {
                return (0..APPROACHES)
                    .filter(|k| free & (1 << k) != 0)
                    .take(if first_only { 1 } else { APPROACHES })
                    .map(|k| (g, Self::approach(&g, k)))
                    .collect();
            }
        }
        Vec::new()
    }
}

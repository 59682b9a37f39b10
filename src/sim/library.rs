//! The object library of the paper's experiments: 24 2D objects in metres, 16 geometric
//! ones that should be grasped for stability and 8 operational ones whose right grasp
//! depends on their use (a pan by its handle). Each draw varies size and proportion, turns
//! and moves the object, all seeded.

use super::shapes::{Shape, ShapeKind};
use crate::geometry::{Contour, Vec2};
use crate::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// Whether an object is grasped for stability or for its use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    /// Grasped for stability: force closure, near the centre.
    Geometric,
    /// Grasped on its handle.
    Operational,
}

/// An object of the library.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LibraryObject {
    /// A geometric shape.
    Geometric(ShapeKind),
    /// A frying pan: a disc and a long handle.
    Pan,
    /// A screwdriver: a thick handle, a thin shaft.
    Screwdriver,
    /// A T-handled corkscrew: the bar across the top of the screw.
    Corkscrew,
    /// A bottle: body, shoulder and neck (carried by the neck).
    Bottle,
    /// A hammer: a long handle and a head across its end.
    Hammer,
    /// A mug from above: a disc and a handle tab.
    Mug,
    /// A knife: a handle and a wider blade.
    Knife,
    /// An open-ended wrench: a shaft and a slotted head.
    Wrench,
}

/// The 16 geometric kinds of the library.
pub const GEOMETRIC_KINDS: [ShapeKind; 16] = [
    ShapeKind::Circle,
    ShapeKind::Ellipse,
    ShapeKind::Square,
    ShapeKind::Rectangle,
    ShapeKind::Triangle,
    ShapeKind::Pentagon,
    ShapeKind::Hexagon,
    ShapeKind::Star,
    ShapeKind::LShape,
    ShapeKind::TShape,
    ShapeKind::Cross,
    ShapeKind::Crescent,
    ShapeKind::RoundedRectangle,
    ShapeKind::Rhombus,
    ShapeKind::Trapezoid,
    ShapeKind::Egg,
];

/// The 8 operational objects.
pub const OPERATIONAL: [LibraryObject; 8] = [
    LibraryObject::Pan,
    LibraryObject::Screwdriver,
    LibraryObject::Corkscrew,
    LibraryObject::Bottle,
    LibraryObject::Hammer,
    LibraryObject::Mug,
    LibraryObject::Knife,
    LibraryObject::Wrench,
];

/// One drawn object: its contour and, for an operational object, which points are handle.
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryShape {
    /// Which object.
    pub object: LibraryObject,
    /// Closed polygon at equal arc length, counter-clockwise, metres.
    pub contour: Vec<[f64; 2]>,
    /// For operational objects, whether each contour point is on the handle region.
    pub handle: Option<Vec<bool>>,
}

impl LibraryShape {
    /// Whether contour point `i` is on the handle (false for geometric objects).
    pub fn on_handle(&self, i: usize) -> bool {
        self.handle
            .as_ref()
            .is_some_and(|h| h.get(i).copied().unwrap_or(false))
    }
}

impl LibraryObject {
    /// All 24: the 16 geometric kinds, then the 8 operational objects.
    pub fn all() -> Vec<LibraryObject> {
        GEOMETRIC_KINDS
            .iter()
            .map(|&k| Self::Geometric(k))
            .chain(OPERATIONAL)
            .collect()
    }

    /// Snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Geometric(k) => k.name(),
            Self::Pan => "pan",
            Self::Screwdriver => "screwdriver",
            Self::Corkscrew => "corkscrew",
            Self::Bottle => "bottle",
            Self::Hammer => "hammer",
            Self::Mug => "mug",
            Self::Knife => "knife",
            Self::Wrench => "wrench",
        }
    }

    /// Geometric or operational.
    pub fn category(self) -> Category {
        match self {
            Self::Geometric(_) => Category::Geometric,
            _ => Category::Operational,
        }
    }

    /// A seeded draw: size and proportion varied (geometric: 3–6 cm; operational: ±15 %
    /// around real sizes), turned by any angle, moved within 5 cm; `vertices` points.
    pub fn sample(self, rng: &mut SplitMix64, vertices: usize) -> LibraryShape {
        if let Self::Geometric(kind) = self {
            let shape = Shape::random(kind, rng, vertices);
            return LibraryShape {
                object: self,
                contour: shape.contour,
                handle: None,
            };
        }
        let mut v = |nominal: f64| nominal * rng.range(0.85, 1.15);
        let (outline, handle): (Vec<Vec2>, Box<dyn Fn(Vec2) -> bool>) = match self {
            Self::Pan => {
                let (r, len, w) = (v(0.1), v(0.14), v(0.013));
                (
                    disc_with_handle(r, len, w),
                    Box::new(move |p| p.x >= r + 0.1 * len),
                )
            }
            Self::Mug => {
                let (r, len, w) = (v(0.042), v(0.03), v(0.007));
                (
                    disc_with_handle(r, len, w),
                    Box::new(move |p| p.x >= r + 0.2 * len),
                )
            }
            Self::Bottle => {
                let (body, b, shoulder, neck, n) = (v(0.17), v(0.034), v(0.03), v(0.06), v(0.013));
                let x_neck = body + shoulder;
                let pts = corners(&[
                    [0.0, -b],
                    [body, -b],
                    [x_neck, -n],
                    [x_neck + neck, -n],
                    [x_neck + neck, n],
                    [x_neck, n],
                    [body, b],
                    [0.0, b],
                ]);
                (pts, Box::new(move |p| p.x >= x_neck + 0.1 * neck))
            }
            Self::Hammer => {
                let (len, w, t, head) = (v(0.22), v(0.014), v(0.028), v(0.11));
                let hy = head / 2.0;
                let pts = corners(&[
                    [0.0, -w],
                    [len, -w],
                    [len, -hy],
                    [len + t, -hy],
                    [len + t, hy],
                    [len, hy],
                    [len, w],
                    [0.0, w],
                ]);
                (pts, Box::new(move |p| p.x <= 0.75 * len))
            }
            Self::Screwdriver => {
                let (lh, wh, ls, ws, tip) = (v(0.1), v(0.016), v(0.1), v(0.0035), v(0.008));
                let pts = corners(&[
                    [0.0, -wh],
                    [lh, -wh],
                    [lh, -ws],
                    [lh + ls, -ws],
                    [lh + ls + tip, 0.0],
                    [lh + ls, ws],
                    [lh, ws],
                    [lh, wh],
                    [0.0, wh],
                ]);
                (pts, Box::new(move |p| p.x <= 0.95 * lh))
            }
            Self::Corkscrew => {
                let (bar, wb, screw, ws) = (v(0.11), v(0.022), v(0.07), v(0.004));
                let hb = bar / 2.0;
                let pts = corners(&[
                    [-ws, -screw],
                    [ws, -screw],
                    [ws, 0.0],
                    [hb, 0.0],
                    [hb, wb],
                    [-hb, wb],
                    [-hb, 0.0],
                    [-ws, 0.0],
                ]);
                (pts, Box::new(move |p| p.y >= -0.0005))
            }
            Self::Knife => {
                let (lh, wh, lb, wb) = (v(0.1), v(0.01), v(0.14), v(0.014));
                let pts = corners(&[
                    [0.0, -wh],
                    [lh, -wh],
                    [lh, -wb],
                    [lh + lb, wb],
                    [lh, wb],
                    [lh, wh],
                    [0.0, wh],
                ]);
                (pts, Box::new(move |p| p.x <= 0.95 * lh))
            }
            Self::Wrench => {
                let (ls, w, hd, hw, sd, sw) =
                    (v(0.14), v(0.009), v(0.035), v(0.024), v(0.02), v(0.01));
                let end = ls + hd;
                let pts = corners(&[
                    [0.0, -w],
                    [ls, -w],
                    [ls, -hw],
                    [end, -hw],
                    [end, -sw],
                    [end - sd, -sw],
                    [end - sd, sw],
                    [end, sw],
                    [end, hw],
                    [ls, hw],
                    [ls, w],
                    [0.0, w],
                ]);
                (pts, Box::new(move |p| p.x <= 0.9 * ls))
            }
            Self::Geometric(_) => unreachable!("handled above"),
        };
        // Resample in the object's own frame (where the handle is defined), then place it.
        let local: Vec<[f64; 2]> = outline.iter().map(|p| [p.x, p.y]).collect();
        let samples: Vec<Vec2> = Contour::new(&local)
            .and_then(|c| c.resample_count(vertices.max(3)))
            .unwrap_or(outline);
        let flags = samples.iter().map(|&p| handle(p)).collect();
        let rotation = rng.range(0.0, TAU);
        let offset = [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)];
        let (s, c) = rotation.sin_cos();
        let contour = samples
            .iter()
            .map(|p| [c * p.x - s * p.y + offset[0], s * p.x + c * p.y + offset[1]])
            .collect();
        LibraryShape {
            object: self,
            contour,
            handle: Some(flags),
        }
    }
}

fn corners(pts: &[[f64; 2]]) -> Vec<Vec2> {
    pts.iter().map(|p| Vec2::new(p[0], p[1])).collect()
}

/// A disc of radius `r` at the origin with a handle of length `len` (from the rim) and
/// half-width `w` along +x, counter-clockwise.
fn disc_with_handle(r: f64, len: f64, w: f64) -> Vec<Vec2> {
    let theta = (w / r).asin();
    let x0 = r * theta.cos();
    let mut pts: Vec<Vec2> = (0..=128)
        .map(|i| {
            let a = theta + i as f64 / 128.0 * (TAU - 2.0 * theta);
            Vec2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    debug_assert!(theta < PI / 2.0);
    pts.push(Vec2::new(r + len, -w));
    pts.push(Vec2::new(r + len, w));
    // The first point, (x0, w), closes the outline.
    debug_assert!((pts[0].x - x0).abs() < 1e-12);
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_library_has_16_geometric_and_8_operational_objects() {
        let all = LibraryObject::all();
        assert_eq!(all.len(), 24);
        let ops = all
            .iter()
            .filter(|o| o.category() == Category::Operational)
            .count();
        assert_eq!(ops, 8);
        let mut names: Vec<_> = all.iter().map(|o| o.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 24);
    }

    #[test]
    fn every_object_draws_a_valid_contour_and_operational_ones_a_handle() {
        let mut rng = SplitMix64::new(5);
        for object in LibraryObject::all() {
            for _ in 0..4 {
                let s = object.sample(&mut rng, 300);
                assert_eq!(s.contour.len(), 300, "{}", object.name());
                let c =
                    Contour::new(&s.contour).unwrap_or_else(|e| panic!("{}: {e}", object.name()));
                assert!(!c.was_reversed(), "{} is clockwise", object.name());
                match &s.handle {
                    None => assert_eq!(object.category(), Category::Geometric),
                    Some(h) => {
                        let on = h.iter().filter(|&&b| b).count();
                        // A handle is a real part of the outline, not all of it.
                        assert!(on > 20 && on < 280, "{}: {on} handle points", object.name());
                    }
                }
            }
        }
    }

    #[test]
    fn the_handle_is_found_in_the_placed_object() {
        // The pan's handle points are the ones farthest from the disc's centre.
        let mut rng = SplitMix64::new(9);
        let s = LibraryObject::Pan.sample(&mut rng, 400);
        let c = Contour::new(&s.contour).unwrap();
        let centroid = c.centroid();
        let far = (0..400)
            .max_by(|&a, &b| {
                let da = (Vec2::new(s.contour[a][0], s.contour[a][1]) - centroid).length();
                let db = (Vec2::new(s.contour[b][0], s.contour[b][1]) - centroid).length();
                da.total_cmp(&db)
            })
            .unwrap();
        assert!(s.on_handle(far));
    }
}

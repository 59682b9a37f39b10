//! Parametric 2D shapes in metres, outlined by dense polygons at equal arc length.

use crate::geometry::{Contour, Vec2};
use crate::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A kind of shape; sizes come from [`ShapeKind::outline`]'s `size` (the overall extent, m).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// Circle.
    Circle,
    /// Ellipse.
    Ellipse,
    /// Square.
    Square,
    /// Rectangle.
    Rectangle,
    /// Isosceles triangle.
    Triangle,
    /// Regular pentagon.
    Pentagon,
    /// Regular hexagon.
    Hexagon,
    /// Regular octagon.
    Octagon,
    /// Five-pointed star.
    Star,
    /// L shape.
    LShape,
    /// T shape.
    TShape,
    /// Plus-shaped cross.
    Cross,
    /// Rectangle with rounded corners.
    RoundedRectangle,
    /// Rhombus.
    Rhombus,
    /// Isosceles trapezoid.
    Trapezoid,
    /// Superellipse |x|^4 + |y|^4 = 1 (a squircle).
    Squircle,
    /// Egg-shaped oval.
    Egg,
    /// Semicircle.
    Semicircle,
    /// Crescent: a disc with an offset smaller disc cut away.
    Crescent,
}

impl ShapeKind {
    /// Every kind.
    pub const ALL: [ShapeKind; 19] = [
        Self::Circle,
        Self::Ellipse,
        Self::Square,
        Self::Rectangle,
        Self::Triangle,
        Self::Pentagon,
        Self::Hexagon,
        Self::Octagon,
        Self::Star,
        Self::LShape,
        Self::TShape,
        Self::Cross,
        Self::RoundedRectangle,
        Self::Rhombus,
        Self::Trapezoid,
        Self::Squircle,
        Self::Egg,
        Self::Semicircle,
        Self::Crescent,
    ];

    /// Ten kinds to train demos and benchmarks on (the rest stay unseen).
    pub const TRAINING: [ShapeKind; 10] = [
        Self::Circle,
        Self::Ellipse,
        Self::Rectangle,
        Self::Square,
        Self::Triangle,
        Self::Hexagon,
        Self::Star,
        Self::LShape,
        Self::TShape,
        Self::Cross,
    ];

    /// Snake-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Circle => "circle",
            Self::Ellipse => "ellipse",
            Self::Square => "square",
            Self::Rectangle => "rectangle",
            Self::Triangle => "triangle",
            Self::Pentagon => "pentagon",
            Self::Hexagon => "hexagon",
            Self::Octagon => "octagon",
            Self::Star => "star",
            Self::LShape => "l_shape",
            Self::TShape => "t_shape",
            Self::Cross => "cross",
            Self::RoundedRectangle => "rounded_rectangle",
            Self::Rhombus => "rhombus",
            Self::Trapezoid => "trapezoid",
            Self::Squircle => "squircle",
            Self::Egg => "egg",
            Self::Semicircle => "semicircle",
            Self::Crescent => "crescent",
        }
    }

    /// The corner points (or a fine parametric outline) of the shape, extent about `size`,
    /// `aspect` ≤ 1 squashing the second axis where the kind has one, centred near the origin.
    pub fn outline(self, size: f64, aspect: f64) -> Vec<Vec2> {
        let h = size / 2.0;
        let param = |f: &dyn Fn(f64) -> Vec2| {
            (0..256)
                .map(|i| f(i as f64 / 256.0 * TAU))
                .collect::<Vec<_>>()
        };
        let regular = |k: usize, r: f64| {
            (0..k)
                .map(|i| {
                    let a = PI / 2.0 + i as f64 / k as f64 * TAU;
                    Vec2::new(r * a.cos(), r * a.sin())
                })
                .collect::<Vec<_>>()
        };
        let poly = |pts: &[[f64; 2]]| {
            pts.iter()
                .map(|p| Vec2::new(p[0] * h, p[1] * h))
                .collect::<Vec<_>>()
        };
        match self {
            Self::Circle => param(&|a| Vec2::new(h * a.cos(), h * a.sin())),
            Self::Ellipse => param(&|a| Vec2::new(h * a.cos(), h * aspect.min(0.8) * a.sin())),
            Self::Square => poly(&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]),
            Self::Rectangle => {
                let b = aspect.min(0.7);
                poly(&[[-1.0, -b], [1.0, -b], [1.0, b], [-1.0, b]])
            }
            Self::Triangle => poly(&[[-1.0, -0.8], [1.0, -0.8], [0.0, 0.9]]),
            Self::Pentagon => regular(5, h),
            Self::Hexagon => regular(6, h),
            Self::Octagon => regular(8, h),
            Self::Star => (0..10)
                .map(|i| {
                    let r = if i % 2 == 0 { h } else { h * 0.45 };
                    let a = PI / 2.0 + i as f64 / 10.0 * TAU;
                    Vec2::new(r * a.cos(), r * a.sin())
                })
                .collect(),
            Self::LShape => poly(&[
                [-1.0, -1.0],
                [1.0, -1.0],
                [1.0, -0.3],
                [-0.3, -0.3],
                [-0.3, 1.0],
                [-1.0, 1.0],
            ]),
            Self::TShape => poly(&[
                [-1.0, 0.4],
                [-1.0, 1.0],
                [1.0, 1.0],
                [1.0, 0.4],
                [0.3, 0.4],
                [0.3, -1.0],
                [-0.3, -1.0],
                [-0.3, 0.4],
            ]),
            Self::Cross => poly(&[
                [-0.3, -1.0],
                [0.3, -1.0],
                [0.3, -0.3],
                [1.0, -0.3],
                [1.0, 0.3],
                [0.3, 0.3],
                [0.3, 1.0],
                [-0.3, 1.0],
                [-0.3, 0.3],
                [-1.0, 0.3],
                [-1.0, -0.3],
                [-0.3, -0.3],
            ]),
            Self::RoundedRectangle => {
                let b = aspect.min(0.7) * h;
                let r = 0.3 * b;
                let mut pts = Vec::new();
                for (cx, cy, a0) in [
                    (h - r, -b + r, -PI / 2.0),
                    (h - r, b - r, 0.0),
                    (-h + r, b - r, PI / 2.0),
                    (-h + r, -b + r, PI),
                ] {
                    for k in 0..=16 {
                        let a = a0 + k as f64 / 16.0 * PI / 2.0;
                        pts.push(Vec2::new(cx + r * a.cos(), cy + r * a.sin()));
                    }
                }
                pts
            }
            Self::Rhombus => poly(&[[0.0, -1.0], [0.7, 0.0], [0.0, 1.0], [-0.7, 0.0]]),
            Self::Trapezoid => poly(&[[-1.0, -0.6], [1.0, -0.6], [0.5, 0.6], [-0.5, 0.6]]),
            Self::Squircle => param(&|a| {
                let (s, c) = a.sin_cos();
                Vec2::new(
                    h * c.signum() * c.abs().sqrt(),
                    h * aspect.max(0.6) * s.signum() * s.abs().sqrt(),
                )
            }),
            Self::Egg => param(&|a| {
                let (s, c) = a.sin_cos();
                Vec2::new(h * c * (1.0 + 0.2 * s), h * 0.75 * s)
            }),
            Self::Semicircle => {
                let mut pts: Vec<Vec2> = (0..=128)
                    .map(|i| {
                        let a = i as f64 / 128.0 * PI;
                        Vec2::new(h * a.cos(), h * a.sin() - 0.4 * h)
                    })
                    .collect();
                pts.push(Vec2::new(0.0, -0.4 * h));
                pts
            }
            Self::Crescent => {
                // Outer circle r = h at the origin minus a circle of radius 0.8 h at (d, 0):
                // they cross at x = (h² − r² + d²) / 2d; the outer arc runs through the left,
                // the inner arc back.
                let (r, d) = (0.8 * h, 0.45 * h);
                let x = (h * h - r * r + d * d) / (2.0 * d);
                let y = (h * h - x * x).max(0.0).sqrt();
                let theta = y.atan2(x);
                let phi = y.atan2(x - d);
                let mut pts: Vec<Vec2> = (0..=96)
                    .map(|i| {
                        let a = theta + i as f64 / 96.0 * (TAU - 2.0 * theta);
                        Vec2::new(h * a.cos(), h * a.sin())
                    })
                    .collect();
                pts.extend((1..96).map(|i| {
                    let a = TAU - phi - i as f64 / 96.0 * (TAU - 2.0 * phi);
                    Vec2::new(d + r * a.cos(), r * a.sin())
                }));
                pts
            }
        }
    }
}

/// A named object contour, ready to post.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// E.g. `rectangle`.
    pub name: String,
    /// Kind.
    pub kind: ShapeKind,
    /// Dense polygon at equal arc length, counter-clockwise.
    pub contour: Vec<[f64; 2]>,
}

impl Shape {
    /// `kind` with extent `size` metres, `aspect`, turned by `rotation` radians, moved by
    /// `offset`, outlined by `vertices` points at equal arc length.
    pub fn new(
        kind: ShapeKind,
        size: f64,
        aspect: f64,
        rotation: f64,
        offset: [f64; 2],
        vertices: usize,
    ) -> Self {
        let (s, c) = rotation.sin_cos();
        let outline: Vec<[f64; 2]> = kind
            .outline(size, aspect)
            .into_iter()
            .map(|p| [c * p.x - s * p.y + offset[0], s * p.x + c * p.y + offset[1]])
            .collect();
        let contour = Contour::new(&outline)
            .and_then(|c| c.resample_count(vertices.max(3)))
            .map(|pts| pts.into_iter().map(|p| [p.x, p.y]).collect())
            .unwrap_or(outline);
        Self {
            name: kind.name().to_string(),
            kind,
            contour,
        }
    }

    /// A seeded variant: size 3–6 cm, aspect 0.45–0.9, any rotation and offset within 5 cm.
    pub fn random(kind: ShapeKind, rng: &mut SplitMix64, vertices: usize) -> Self {
        let size = rng.range(0.03, 0.06);
        let aspect = rng.range(0.45, 0.9);
        let rotation = rng.range(0.0, TAU);
        let offset = [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)];
        Self::new(kind, size, aspect, rotation, offset, vertices)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_makes_a_valid_contour() {
        let mut rng = SplitMix64::new(3);
        for kind in ShapeKind::ALL {
            for _ in 0..5 {
                let s = Shape::random(kind, &mut rng, 240);
                assert_eq!(s.contour.len(), 240, "{}", s.name);
                let c = Contour::new(&s.contour).unwrap_or_else(|e| panic!("{}: {e}", s.name));
                assert!(!c.was_reversed(), "{} should be counter-clockwise", s.name);
                assert!(c.area() > 1e-4, "{} area {}", s.name, c.area());
            }
        }
    }
}

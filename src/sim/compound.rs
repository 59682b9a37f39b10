//! Everyday 3D objects built from parts, for clouds: a torus, a mug with its handle, a pan,
//! a bottle and a hammer. The surface of a union of parts is sampled area-uniformly by
//! picking a part by its area and dropping the points that fall inside another part.

use crate::geometry::Vec3;
use crate::rng::SplitMix64;
use std::f64::consts::{PI, TAU};

/// A kind of compound object, at its nominal (real) size times a scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compound {
    /// A ring: 4 cm from its centre to the tube's, a 1.2 cm thick tube.
    Torus,
    /// A 7 cm wide, 9 cm tall mug with a ring handle on one side.
    Mug,
    /// A pan: a closed disc 16 cm wide and 4 cm tall (no hollow), with a 14 cm flat handle.
    Pan,
    /// A 6.4 cm wide bottle, 16 cm tall body, with a 2.6 cm neck.
    Bottle,
    /// A hammer: a 28 cm handle 2.8 cm thick, a 10 × 3 × 3 cm head.
    Hammer,
}

/// One part of a compound object, in the object's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Part {
    /// A closed cylinder along `axis` (0 = x, 1 = y, 2 = z).
    Cylinder {
        c: Vec3,
        axis: usize,
        r: f64,
        h: f64,
    },
    /// A box.
    Cuboid { c: Vec3, size: Vec3 },
    /// A torus whose ring lies across `axis`.
    Torus {
        c: Vec3,
        axis: usize,
        major: f64,
        minor: f64,
    },
}

/// The unit vectors of a frame whose third axis is `axis`.
fn frame(axis: usize) -> [Vec3; 3] {
    match axis {
        0 => [Vec3::Y, Vec3::Z, Vec3::X],
        1 => [Vec3::Z, Vec3::X, Vec3::Y],
        _ => [Vec3::X, Vec3::Y, Vec3::Z],
    }
}

impl Part {
    fn area(&self) -> f64 {
        match *self {
            Self::Cylinder { r, h, .. } => TAU * r * h + 2.0 * PI * r * r,
            Self::Cuboid { size, .. } => {
                2.0 * (size.x * size.y + size.y * size.z + size.x * size.z)
            }
            Self::Torus { major, minor, .. } => 4.0 * PI * PI * major * minor,
        }
    }

    fn volume(&self) -> f64 {
        match *self {
            Self::Cylinder { r, h, .. } => PI * r * r * h,
            Self::Cuboid { size, .. } => size.x * size.y * size.z,
            Self::Torus { major, minor, .. } => 2.0 * PI * PI * major * minor * minor,
        }
    }

    fn centre(&self) -> Vec3 {
        match *self {
            Self::Cylinder { c, .. } | Self::Cuboid { c, .. } | Self::Torus { c, .. } => c,
        }
    }

    /// Whether `p` is strictly inside, by more than `margin`.
    fn inside(&self, p: Vec3, margin: f64) -> bool {
        match *self {
            Self::Cylinder { c, axis, r, h } => {
                let [u, v, w] = frame(axis);
                let q = p - c;
                let radial = (q.dot(u).powi(2) + q.dot(v).powi(2)).sqrt();
                radial < r - margin && q.dot(w).abs() < h / 2.0 - margin
            }
            Self::Cuboid { c, size } => {
                let q = (p - c).abs();
                q.x < size.x / 2.0 - margin
                    && q.y < size.y / 2.0 - margin
                    && q.z < size.z / 2.0 - margin
            }
            Self::Torus {
                c,
                axis,
                major,
                minor,
            } => {
                let [u, v, w] = frame(axis);
                let q = p - c;
                let ring = (q.dot(u).powi(2) + q.dot(v).powi(2)).sqrt() - major;
                (ring * ring + q.dot(w).powi(2)).sqrt() < minor - margin
            }
        }
    }

    /// An area-uniform surface point and its outward normal.
    pub(crate) fn sample(&self, rng: &mut SplitMix64) -> (Vec3, Vec3) {
        match *self {
            Self::Cylinder { c, axis, r, h } => {
                let [u, v, w] = frame(axis);
                let side = TAU * r * h;
                let cap = PI * r * r;
                let pick = rng.next_f64() * (side + 2.0 * cap);
                let around = |t: f64| u * t.cos() + v * t.sin();
                if pick < side {
                    let radial = around(rng.range(0.0, TAU));
                    (c + radial * r + w * rng.range(-h / 2.0, h / 2.0), radial)
                } else {
                    let sign = if pick < side + cap { 1.0 } else { -1.0 };
                    let rr = r * rng.next_f64().sqrt();
                    let radial = around(rng.range(0.0, TAU));
                    (c + radial * rr + w * (sign * h / 2.0), w * sign)
                }
            }
            Self::Cuboid { c, size } => {
                let areas = [
                    size.y * size.z,
                    size.y * size.z,
                    size.x * size.z,
                    size.x * size.z,
                    size.x * size.y,
                    size.x * size.y,
                ];
                let mut pick = rng.next_f64() * areas.iter().sum::<f64>();
                let mut face = 5;
                for (k, a) in areas.iter().enumerate() {
                    if pick < *a {
                        face = k;
                        break;
                    }
                    pick -= a;
                }
                let (axis, sign) = (face / 2, if face % 2 == 0 { 1.0 } else { -1.0 });
                let half = size / 2.0;
                let mut p = Vec3::new(
                    rng.range(-half.x, half.x),
                    rng.range(-half.y, half.y),
                    rng.range(-half.z, half.z),
                );
                p[axis] = sign * half[axis];
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                (c + p, n)
            }
            Self::Torus {
                c,
                axis,
                major,
                minor,
            } => {
                let [u, v, w] = frame(axis);
                // The area element grows with the distance from the axis, major + minor·cos φ.
                let phi = loop {
                    let phi = rng.range(0.0, TAU);
                    if rng.next_f64() * (major + minor) <= major + minor * phi.cos() {
                        break phi;
                    }
                };
                let t = rng.range(0.0, TAU);
                let radial = u * t.cos() + v * t.sin();
                let n = radial * phi.cos() + w * phi.sin();
                (c + radial * major + n * minor, n)
            }
        }
    }
}

impl Compound {
    /// Every kind.
    pub const ALL: [Self; 5] = [
        Self::Torus,
        Self::Mug,
        Self::Pan,
        Self::Bottle,
        Self::Hammer,
    ];

    /// A name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Torus => "torus",
            Self::Mug => "mug",
            Self::Pan => "pan",
            Self::Bottle => "bottle",
            Self::Hammer => "hammer",
        }
    }

    /// The parts at `scale` times the nominal size.
    pub(crate) fn parts(&self, scale: f64) -> Vec<Part> {
        let s = scale;
        let v = |x: f64, y: f64, z: f64| Vec3::new(x, y, z) * s;
        match self {
            Self::Torus => vec![Part::Torus {
                c: Vec3::ZERO,
                axis: 2,
                major: 0.04 * s,
                minor: 0.012 * s,
            }],
            Self::Mug => vec![
                Part::Cylinder {
                    c: Vec3::ZERO,
                    axis: 2,
                    r: 0.035 * s,
                    h: 0.09 * s,
                },
                // A ring in the x–z plane; its hole reaches 3.6 cm out from the body's wall.
                Part::Torus {
                    c: v(0.052, 0.0, 0.0),
                    axis: 1,
                    major: 0.025 * s,
                    minor: 0.006 * s,
                },
            ],
            Self::Pan => vec![
                Part::Cylinder {
                    c: Vec3::ZERO,
                    axis: 2,
                    r: 0.08 * s,
                    h: 0.04 * s,
                },
                Part::Cuboid {
                    c: v(0.145, 0.0, 0.01),
                    size: v(0.14, 0.028, 0.012),
                },
            ],
            Self::Bottle => vec![
                Part::Cylinder {
                    c: v(0.0, 0.0, -0.03),
                    axis: 2,
                    r: 0.032 * s,
                    h: 0.16 * s,
                },
                // Sunk 1 cm into the body, so that no face of one lies on a face of the other.
                Part::Cylinder {
                    c: v(0.0, 0.0, 0.08),
                    axis: 2,
                    r: 0.013 * s,
                    h: 0.08 * s,
                },
            ],
            Self::Hammer => vec![
                Part::Cylinder {
                    c: Vec3::ZERO,
                    axis: 2,
                    r: 0.014 * s,
                    h: 0.28 * s,
                },
                Part::Cuboid {
                    c: v(0.0, 0.0, 0.15),
                    size: v(0.10, 0.03, 0.03),
                },
            ],
        }
    }
}

/// The volume-weighted centre of the parts (overlaps counted twice: a few per cent off at
/// most for these objects).
pub(crate) fn center_of_mass(parts: &[Part]) -> Vec3 {
    let total: f64 = parts.iter().map(Part::volume).sum();
    parts.iter().map(|p| p.centre() * p.volume()).sum::<Vec3>() / total.max(1e-300)
}

/// An area-uniform point of the union's surface, with its outward normal.
pub(crate) fn sample(parts: &[Part], rng: &mut SplitMix64) -> (Vec3, Vec3) {
    let areas: Vec<f64> = parts.iter().map(Part::area).collect();
    let total: f64 = areas.iter().sum();
    loop {
        let mut pick = rng.next_f64() * total;
        let mut k = parts.len() - 1;
        for (i, a) in areas.iter().enumerate() {
            if pick < *a {
                k = i;
                break;
            }
            pick -= a;
        }
        let (p, n) = parts[k].sample(rng);
        if !parts
            .iter()
            .enumerate()
            .any(|(j, q)| j != k && q.inside(p, 1e-9))
        {
            return (p, n);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_lie_on_the_union_s_surface_with_outward_normals() {
        let mut rng = SplitMix64::new(1);
        for kind in Compound::ALL {
            let parts = kind.parts(1.0);
            for _ in 0..2000 {
                let (p, n) = sample(&parts, &mut rng);
                assert!((n.length() - 1.0).abs() < 1e-9);
                // Just outside along the normal is outside every part, just inside is inside one.
                let out = p + n * 1e-4;
                assert!(
                    parts.iter().all(|q| !q.inside(out, 0.0)),
                    "{}: {p:?} + n is inside",
                    kind.name()
                );
                assert!(
                    parts.iter().any(|q| q.inside(p - n * 1e-4, 0.0)),
                    "{}",
                    kind.name()
                );
            }
        }
    }
}

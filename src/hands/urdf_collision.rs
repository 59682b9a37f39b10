//! The collision geometry of a URDF hand: every `<collision>` box, cylinder, capsule and
//! sphere of the palm link and of the links below it that hang from the fingers' chains,
//! each attached to the frame it moves with.
//!
//! A configuration collides when a cloud point lies inside one of these bodies (shrunk by
//! the IK tolerance and [`SHRINK`] for sensor noise), unless it is the surface a pad presses
//! (within [`PAD_CLEAR`] of the pad's contact and not that far behind the pad's plane), or when a body crosses the support plane or enters
//! a keep-out box (spheres, cylinders and capsules as their bounding boxes there). A
//! `<mesh>` is not checked: its file is not part of the description the service receives;
//! such links, and those below a movable joint on no finger's chain, are listed in the
//! hand's description (`unchecked_links`), and a hand with any of them (or with no body at
//! all) does not accept a support or keep-out boxes (422), as it cannot keep to them.
//! A point under a pad is excused only for the bodies of that pad's own finger.

use super::HandError;
use nalgebra::{Isometry3, Point3, Vector3};
use std::collections::HashMap;

/// A cloud point counts as inside a body only this far (metres) within its surface beyond
/// the IK tolerance (sensor noise).
pub const SHRINK: f64 = 0.001;

/// Cloud points within this distance (metres) of a pad's contact, and in front of its plane
/// or behind it by less than the shrink, are the surface under the pad, not a collision.
pub const PAD_CLEAR: f64 = 0.01;

/// Largest size (metres) of a collision shape accepted.
const MAX_SIZE: f64 = 10.0;

/// Most collision shapes a hand may have (each is tested against the cloud for every IK
/// solution).
pub const MAX_BODIES: usize = 256;

/// A collision shape in its own frame (URDF: cylinders and capsules along z, centred).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Half extents.
    Cuboid([f64; 3]),
    /// Radius.
    Ball(f64),
    /// Radius and half length.
    Cylinder(f64, f64),
    /// Radius and half length of its axis segment.
    Capsule(f64, f64),
}

impl Shape {
    /// Whether a point (in the shape's frame) lies more than `shrink` inside it.
    pub fn contains(&self, p: &Point3<f64>, shrink: f64) -> bool {
        match *self {
            Self::Cuboid(h) => (0..3).all(|k| p[k].abs() <= h[k] - shrink),
            Self::Ball(r) => p.coords.norm() <= r - shrink,
            Self::Cylinder(r, half) => p.z.abs() <= half - shrink && p.x.hypot(p.y) <= r - shrink,
            Self::Capsule(r, half) => {
                let z = p.z.clamp(-half, half);
                (p.coords - Vector3::new(0.0, 0.0, z)).norm() <= r - shrink
            }
        }
    }

    /// Half extents of its bounding box, in its frame.
    pub fn half_box(&self) -> [f64; 3] {
        match *self {
            Self::Cuboid(h) => h,
            Self::Ball(r) => [r; 3],
            Self::Cylinder(r, half) => [r, r, half],
            Self::Capsule(r, half) => [r, r, half + r],
        }
    }

    /// Its thinnest half extent (a shape no thicker than twice the shrink holds no point).
    pub fn thinnest(&self) -> f64 {
        self.half_box().into_iter().fold(f64::INFINITY, f64::min)
    }

    /// Radius of a ball about its origin that holds it.
    pub fn reach(&self) -> f64 {
        let [a, b, c] = self.half_box();
        match *self {
            Self::Ball(r) => r,
            Self::Capsule(r, half) => r + half,
            _ => (a * a + b * b + c * c).sqrt(),
        }
    }
}

/// One collision shape of the hand and the frame it moves with.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The link it belongs to.
    pub link: String,
    /// `None`: the palm's frame; `Some((f, s))`: finger f's frame after its movable joint
    /// `s` (its chain's `steps[s]`).
    pub at: Option<(usize, usize)>,
    /// From that frame to the shape's frame (fixed joints and the collision origin).
    pub offset: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// The hand's bodies, and the links whose collision geometry is not checked: a mesh, or
/// below a movable joint on no finger's chain.
///
/// `step_of` maps a movable joint (its index in `robot.joints`) to the chain and step whose
/// frame follows it; a movable joint off every chain (a mimic whose pose this module does
/// not follow, a finger not declared) leaves its subtree unchecked; links above the palm are
/// not part of the hand.
///
/// # Errors
/// [`HandError::InvalidParam`] on `urdf.links.<name>.collision` for a shape with a size
/// that is not finite, negative or over 10 m; on `urdf` for more than [`MAX_BODIES`].
pub fn bodies(
    robot: &urdf_rs::Robot,
    palm: &str,
    step_of: &HashMap<usize, (usize, usize)>,
) -> Result<(Vec<Body>, Vec<String>), HandError> {
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        children.entry(j.parent.link.as_str()).or_default().push(k);
    }
    let by_name: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let (mut out, mut meshes) = (Vec::new(), Vec::new());
    // (link, frame it moves with, from that frame to the link's frame)
    type Visit<'a> = (&'a str, Option<(usize, usize)>, Isometry3<f64>);
    let mut stack: Vec<Visit<'_>> = vec![(palm, None, Isometry3::identity())];
    let mut visited = 0;
    while let Some((name, at, offset)) = stack.pop() {
        visited += 1;
        if visited > robot.links.len() {
            break;
        }
        if let Some(link) = by_name.get(name) {
            for c in &link.collision {
                let field = || format!("urdf.links.{name}.collision");
                let size = |v: f64| -> Result<f64, HandError> {
                    if v.is_finite() && (0.0..=MAX_SIZE).contains(&v) {
                        Ok(v)
                    } else {
                        Err(HandError::InvalidParam {
                            field: field(),
                            reason: format!("a size must be within [0, {MAX_SIZE}] m, got {v}"),
                        })
                    }
                };
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Box { size: s } => {
                        let [x, y, z] = s.0;
                        Shape::Cuboid([size(x)? / 2.0, size(y)? / 2.0, size(z)? / 2.0])
                    }
                    urdf_rs::Geometry::Sphere { radius } => Shape::Ball(size(*radius)?),
                    urdf_rs::Geometry::Cylinder { radius, length } => {
                        Shape::Cylinder(size(*radius)?, size(*length)? / 2.0)
                    }
                    urdf_rs::Geometry::Capsule { radius, length } => {
                        Shape::Capsule(size(*radius)?, size(*length)? / 2.0)
                    }
                    urdf_rs::Geometry::Mesh { .. } => {
                        if !meshes.iter().any(|m| m == name) {
                            meshes.push(name.to_string());
                        }
                        continue;
                    }
                };
                let origin = pose(&c.origin).ok_or_else(|| HandError::InvalidParam {
                    field: field(),
                    reason: "its origin must be finite numbers within ±100".into(),
                })?;
                if out.len() == MAX_BODIES {
                    return Err(HandError::InvalidParam {
                        field: "urdf".into(),
                        reason: format!(
                            "more than {MAX_BODIES} collision shapes on the palm and the fingers"
                        ),
                    });
                }
                out.push(Body {
                    link: name.to_string(),
                    at,
                    offset: offset * origin,
                    shape,
                });
            }
        }
        for &k in children.get(name).map(Vec::as_slice).unwrap_or_default() {
            let j = &robot.joints[k];
            let Some(origin) = pose(&j.origin) else {
                continue;
            };
            let child = j.child.link.as_str();
            if j.joint_type == urdf_rs::JointType::Fixed {
                stack.push((child, at, offset * origin));
            } else if let Some(&step) = step_of.get(&k) {
                stack.push((child, Some(step), Isometry3::identity()));
            } else {
                // Its pose is not followed (a movable joint on no finger's chain): whatever
                // geometry hangs below it goes unchecked, and is listed as such.
                hidden_below(robot, &children, child, &mut meshes);
            }
        }
    }
    Ok((out, meshes))
}

/// Adds to `unchecked` every link from `link` down that has collision geometry.
fn hidden_below(
    robot: &urdf_rs::Robot,
    children: &HashMap<&str, Vec<usize>>,
    link: &str,
    unchecked: &mut Vec<String>,
) {
    let mut stack = vec![link.to_string()];
    let mut visited = 0;
    while let Some(name) = stack.pop() {
        visited += 1;
        if visited > robot.links.len() {
            break;
        }
        if robot
            .links
            .iter()
            .any(|l| l.name == name && !l.collision.is_empty())
            && !unchecked.contains(&name)
        {
            unchecked.push(name.clone());
        }
        for &k in children
            .get(name.as_str())
            .map(Vec::as_slice)
            .unwrap_or_default()
        {
            stack.push(robot.joints[k].child.link.clone());
        }
    }
}

/// A URDF origin as an isometry ([`super::urdf::pose`]), when its numbers are finite and
/// within ±100.
fn pose(o: &urdf_rs::Pose) -> Option<Isometry3<f64>> {
    o.xyz
        .0
        .iter()
        .chain(&o.rpy.0)
        .all(|v| v.is_finite() && v.abs() <= 100.0)
        .then(|| super::urdf::pose(o))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_contain_what_lies_inside_them_by_more_than_the_shrink() {
        let p = |x: f64, y: f64, z: f64| Point3::new(x, y, z);
        let b = Shape::Cuboid([0.01, 0.02, 0.03]);
        assert!(b.contains(&p(0.0089, 0.0, -0.0289), 0.001));
        assert!(!b.contains(&p(0.0095, 0.0, 0.0), 0.001));
        let c = Shape::Cylinder(0.01, 0.05);
        assert!(c.contains(&p(0.006, 0.006, 0.04), 0.001));
        assert!(!c.contains(&p(0.007, 0.007, 0.0), 0.001));
        assert!(!c.contains(&p(0.0, 0.0, 0.0495), 0.001));
        let s = Shape::Capsule(0.01, 0.05);
        assert!(s.contains(&p(0.0, 0.0, 0.0585), 0.001));
        assert!(!s.contains(&p(0.0, 0.0, 0.0595), 0.001));
        assert!(Shape::Ball(0.02).contains(&p(0.0, 0.0189, 0.0), 0.001));
        let expected = [0.01, 0.01, 0.06];
        assert!(
            s.half_box()
                .iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-12)
        );
        assert!((b.reach() - (0.0014f64).sqrt()).abs() < 1e-12);
    }
}

//! A two-jaw parallel gripper: in 2D the hand of the paper's experiments, in 3D a gripper
//! with a 6-DoF pose.
//!
//! In 3D, a contact pair (a, b) is reachable when the opening |b − a| is within the aperture
//! less its clearance (`aperture_clearance`: the jaws open past the object to come in;
//! [`HIDDEN_CLEARANCE`] more when a contact is on a single view's hidden side),
//! the closing line enters the cloud at both contacts within 45° of their normals, and for at least one of 8 approach
//! directions u ⟂ (b − a) the two jaws and the palm are free of cloud points. Each jaw is a
//! box behind its contact: `finger_depth` thick along the closing line, `finger_width` wide,
//! from half a pad beyond the pad's center along u to `finger_length` behind it along −u,
//! where the palm joins the jaws; the palm is grown by [`PALM_MARGIN`] on its sides and face.
//! The pads' centres are at the contacts, or when no approach is free there, set back towards
//! the palm ([`DEPTHS`]).
//! A point within [`CLEARANCE`] · `finger_width` of a jaw's inner face is taken for the surface
//! under the pad (sensor noise), not a collision. Across two opposed faces whose contacts lie
//! within a quarter pad of each other, the jaws close square to the faces rather than along
//! the line between the contacts ([`SQUARE_OFFSET`]), and a pad square to its contact may
//! rest on its own concave face a little behind it ([`CONFORM`]): that is how a thin wall is
//! pinched. Every free approach is one configuration;
//! its joints are the opening and `approach`, the angle between u and the direction from the
//! grasp's midpoint towards the center of mass (or straight down when they coincide), so
//! that step 4 learns from the operator's examples how to come in.

mod jaw3d;
#[cfg(test)]
mod tests;

use super::{Configuration, Dims, Hand, HandError, HandParams, JointInfo, JointKind, Pose};
use crate::geometry::{ContourSurface, Surface, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Parameters of a parallel-jaw gripper, metres. `max_aperture` is required; the 3D-only
/// sizes default to the Franka hand's palm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ParallelJawParams {
    /// Smallest opening between the jaws, m.
    #[schema(minimum = 0.0)]
    pub min_aperture: f64,
    /// Largest opening between the jaws, m (≤ 10).
    #[schema(required, default, minimum = 0.0)]
    pub max_aperture: f64,
    /// Width of a jaw's pad (its contact patch along the surface), m.
    #[schema(minimum = 0.0)]
    pub finger_width: f64,
    /// Free space a jaw needs behind its contact, away from the object, to come in, m.
    #[schema(minimum = 0.0)]
    pub finger_depth: f64,
    /// 3D: from the contacts (the pads' centres) back along the approach to the palm's face,
    /// where the fingers join it, m; an object reaching deeper between the jaws hits the
    /// palm. The pads reach half a finger_width beyond the contacts.
    #[schema(minimum = 0.0)]
    pub finger_length: f64,
    /// 3D: how much wider than the object the jaws must open to come in around it, m: a
    /// grasp is at most max_aperture − this wide (3 mm less with a contact on a mirrored
    /// hidden side).
    #[schema(minimum = 0.0)]
    pub aperture_clearance: f64,
    /// 3D: the palm's size along the closing line, centered between the pads, m (default:
    /// the Franka hand's).
    #[schema(minimum = 0.0)]
    pub palm_width: f64,
    /// 3D: the palm's size across the closing line and the approach, m (default: the Franka
    /// hand's).
    #[schema(minimum = 0.0)]
    pub palm_depth: f64,
    /// 3D: the palm's size along the approach, from where the fingers join it backwards, m
    /// (default: the Franka hand's).
    #[schema(minimum = 0.0)]
    pub palm_height: f64,
    /// Contours (2d) or point clouds (3d).
    #[schema(inline)]
    pub dims: Dims,
}

impl Default for ParallelJawParams {
    fn default() -> Self {
        Self::EXAMPLE
    }
}

impl ParallelJawParams {
    /// The gripper of the README and the benchmarks: opens 0–8 cm, 1 cm pads, 2 cm deep jaws;
    /// its sizes are the defaults of every parameter but `max_aperture`.
    pub const EXAMPLE: Self = Self {
        min_aperture: 0.0,
        max_aperture: 0.08,
        finger_width: 0.01,
        finger_depth: 0.02,
        finger_length: 0.04,
        aperture_clearance: DEFAULT_APERTURE_CLEARANCE,
        palm_width: FRANKA_PALM[0],
        palm_depth: FRANKA_PALM[1],
        palm_height: FRANKA_PALM[2],
        dims: Dims::Two,
    };

    /// The Franka hand (`franka_hand.urdf`, its meshes' bounding boxes): opens 0–8 cm,
    /// finger bodies 2.10 cm wide and 2.65 cm thick, the grasp point 3.9 cm in front of the
    /// palm, a 20.4 × 6.3 × 9.2 cm palm.
    pub const FRANKA: Self = Self {
        min_aperture: 0.0,
        max_aperture: 0.08,
        finger_width: 0.021,
        finger_depth: 0.0265,
        finger_length: 0.039,
        aperture_clearance: DEFAULT_APERTURE_CLEARANCE,
        palm_width: FRANKA_PALM[0],
        palm_depth: FRANKA_PALM[1],
        palm_height: FRANKA_PALM[2],
        dims: Dims::Three,
    };

    /// [`ParallelJawParams::EXAMPLE`] in 3D.
    pub const EXAMPLE_3D: Self = Self {
        dims: Dims::Three,
        ..Self::EXAMPLE
    };
}

/// 3D: the default [`ParallelJawParams::aperture_clearance`], metres.
pub const DEFAULT_APERTURE_CLEARANCE: f64 = 0.005;

/// 3D: the default palm (`palm_width`, `palm_depth`, `palm_height`), the Franka hand's:
/// the bounding box of its body in `franka_hand.urdf`, metres.
pub const FRANKA_PALM: [f64; 3] = [0.2044, 0.0633, 0.0919];

/// Below this |cos| between a contact normal and the closing line, the line runs along the
/// surface rather than into it.
const TANGENT: f64 = 1e-6;

/// 3D: a pad meets the surface at most 45° off its normal (|cos| ≥ this). A flat pad tilted
/// against a locally flat surface by more than atan(2 · [`CLEARANCE`]) ≈ 11° digs into it and
/// is rejected by the collision test anyway; this cut spares that test the many slanted
/// pairs of a cloud, and drops contacts on edges and corners, whose estimated normals
/// average two faces.
pub const MIN_PAD_COS: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// 3D: the jaws close square to two opposed faces, along the mean of their inward normals,
/// when the contacts lie within this fraction of `finger_width` of each other across it
/// (otherwise along the line between them).
pub const SQUARE_OFFSET: f64 = 0.25;

/// 3D: two contact normals oppose when their cosine is at most minus this (20°).
const OPPOSED_COS: f64 = 0.94;

/// 3D: a flat pad square on a concave face (the inside of a bowl's wall, a ring's hole)
/// touches it around its edges before its center. When a contact's normal is within
/// [`SQUARE_COS`] of the closing direction, points of the contact's own face (their normal
/// within 45° of its side) up to this fraction of `finger_width` behind it at the pad's edge
/// — (r / half a pad)² of that at r from the closing line, as a face curving away from the
/// pad's center would be — are where the pad rests, not a collision: the pad stops on them a
/// few millimetres short of the contact, on the same face, pressing the same way. A step
/// beside the contact stays a collision.
pub const CONFORM: f64 = 0.25;

/// 3D: |cos| between a contact's normal and the closing direction at or above which its pad
/// may rest on a concave face ([`CONFORM`]): 15°. A pad slanted against a flat face by more
/// digs in at its edge and stays refused.
pub const SQUARE_COS: f64 = 0.966;

/// 3D: approach directions tried around the closing line.
pub const APPROACHES: usize = 8;

/// 3D: cloud points within this fraction of `finger_width` of a jaw's inner face count as the
/// surface under the pad.
pub const CLEARANCE: f64 = 0.1;

/// Where the pads' centres may lie beyond the contacts along the approach, as fractions of
/// half a pad: at the contacts, and when no approach is free there, half a half pad back
/// towards the palm (the contact near the fingertip: the tips reach half as far past it,
/// the palm is that much farther off — for a rim over a shallow recess, or a contact low
/// above the table).
pub const DEPTHS: [f64; 2] = [0.0, -0.5];

/// How far (metres) beyond the palm's box, on its sides and its face towards the object, a
/// cloud point still blocks it (not the support plane or keep-out boxes): a cloud samples a
/// surface every few millimetres, and a palm face closer than that to the surface may cut it
/// between samples.
pub const PALM_MARGIN: f64 = 0.001;

/// How much narrower than `max_aperture − aperture_clearance` a 3D jaw's grasp must be when
/// a contact lies on a one-sided cloud's hidden side (mirrored or hung from the rim: a
/// single view, or a scan without a viewpoint), metres. The hidden side is a guess within a
/// few millimetres, and an open finger must clear the true surface, not the guess. The open
/// hand stays centred on the grasp: each finger clears by 1.5 mm more. A fixed amount: a gripper whose range is under 3 mm above its
/// `min_aperture` plus clearance reaches no pair with a hidden contact.
pub const HIDDEN_CLEARANCE: f64 = 0.003;

/// 3D: most candidate sets the relaxed pass's last resort leaves for step 2
/// ([`Hand::last_resort_budget`]): all pairs of a 3,162-point cloud.
pub const LAST_RESORT_SETS: f64 = 5_000_000.0;

/// The cosine and sine of each of the [`APPROACHES`] directions' angle about the closing
/// line, from a grip's reference.
fn approach_dirs() -> [(f64, f64); APPROACHES] {
    std::array::from_fn(|k| {
        let phi = std::f64::consts::TAU * k as f64 / APPROACHES as f64;
        (phi.cos(), phi.sin())
    })
}

/// The `parallel_jaw` plugin.
pub type ParallelJawPlugin = super::Plugin<ParallelJawParams>;

impl HandParams for ParallelJawParams {
    const NAME: &'static str = "parallel_jaw";
    const DESCRIPTION: &'static str =
        "two-jaw parallel gripper closing along the line between its two contacts";
    const DIMS: &'static [Dims] = &[Dims::Two, Dims::Three];
    const FINGERS: usize = 2;

    /// Checks ranges: `0 ≤ min_aperture < max_aperture ≤ 10 m`, positive finger sizes.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    fn check(&self) -> Result<(), HandError> {
        let bad = |field: &str, reason: String| HandError::InvalidParam {
            field: field.into(),
            reason,
        };
        for (name, v) in [
            ("min_aperture", self.min_aperture),
            ("max_aperture", self.max_aperture),
            ("finger_width", self.finger_width),
            ("finger_depth", self.finger_depth),
            ("finger_length", self.finger_length),
            ("aperture_clearance", self.aperture_clearance),
            ("palm_width", self.palm_width),
            ("palm_depth", self.palm_depth),
            ("palm_height", self.palm_height),
        ] {
            if !v.is_finite() {
                return Err(bad(name, "must be a finite number".into()));
            }
        }
        if self.min_aperture < 0.0 {
            return Err(bad(
                "min_aperture",
                format!("must be ≥ 0, got {}", self.min_aperture),
            ));
        }
        if !(self.max_aperture > 0.0 && self.max_aperture <= 10.0) {
            return Err(bad(
                "max_aperture",
                format!("must be in (0, 10] m, got {}", self.max_aperture),
            ));
        }
        if self.min_aperture >= self.max_aperture {
            return Err(bad(
                "min_aperture",
                format!(
                    "must be less than max_aperture ({}), got {}",
                    self.max_aperture, self.min_aperture
                ),
            ));
        }
        if !(self.finger_width > 0.0 && self.finger_width <= 1.0) {
            return Err(bad(
                "finger_width",
                format!("must be in (0, 1] m, got {}", self.finger_width),
            ));
        }
        if !(self.finger_depth > 0.0 && self.finger_depth <= 1.0) {
            return Err(bad(
                "finger_depth",
                format!("must be in (0, 1] m, got {}", self.finger_depth),
            ));
        }
        if !(self.finger_length > 0.0 && self.finger_length <= 1.0) {
            return Err(bad(
                "finger_length",
                format!("must be in (0, 1] m, got {}", self.finger_length),
            ));
        }
        for (name, v) in [
            ("palm_width", self.palm_width),
            ("palm_depth", self.palm_depth),
            ("palm_height", self.palm_height),
        ] {
            if !(v > 0.0 && v <= 2.0) {
                return Err(bad(name, format!("must be in (0, 2] m, got {v}")));
            }
        }
        // Only a 3D jaw uses it: a 2D one (and the SCARA arm's) keeps what it accepted.
        if !(self.aperture_clearance >= 0.0
            && (self.dims == Dims::Two
                || self.aperture_clearance < self.max_aperture - self.min_aperture))
        {
            return Err(bad(
                "aperture_clearance",
                format!(
                    "must be ≥ 0 and less than max_aperture − min_aperture ({}), got {}",
                    self.max_aperture - self.min_aperture,
                    self.aperture_clearance
                ),
            ));
        }
        Ok(())
    }

    fn build(self) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(ParallelJaw::new(self)?))
    }
}

/// A parallel-jaw gripper with validated parameters.
#[derive(Debug, Clone)]
pub struct ParallelJaw {
    params: ParallelJawParams,
}

impl ParallelJaw {
    /// A gripper with these parameters.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] when they are out of range.
    pub fn new(params: ParallelJawParams) -> Result<Self, HandError> {
        params.check()?;
        Ok(Self { params })
    }

    /// Its parameters.
    pub fn parameters(&self) -> &ParallelJawParams {
        &self.params
    }
}

impl ParallelJaw {
    /// The opening is within the aperture and the closing line enters the object at both
    /// contacts (not along a flat side): cheap necessary conditions.
    fn closing_line_enters(&self, s: &ContourSurface, i: usize, j: usize) -> bool {
        let (a, b) = (s.points()[i], s.points()[j]);
        let d = (b - a).length();
        if !(d >= self.params.min_aperture && d <= self.params.max_aperture) || d == 0.0 {
            return false;
        }
        let u = (b - a) / d;
        s.normal(i).dot(u) < -TANGENT && s.normal(j).dot(u) > TANGENT
    }

    /// The closing segment stays inside and each jaw's `finger_depth` segment behind its
    /// contact stays outside, by BVH ray casts. With `hull_shortcut`, a contact on the convex
    /// hull skips its jaw test (the line leaves the hull there and cannot re-enter it).
    fn free_by_rays(&self, s: &ContourSurface, i: usize, j: usize, hull_shortcut: bool) -> bool {
        let (a, b) = (s.points()[i], s.points()[j]);
        let d = (b - a).length();
        let u = (b - a) / d;
        let delta = 1e-7 * s.radius().max(d);
        // No boundary crossing between the contacts ...
        if s.segment_hits(a + u * delta, u, d - 2.0 * delta) {
            return false;
        }
        // ... and it is the inside, not the outside, that the segment runs through.
        if !s.contains((a + b) * 0.5) {
            return false;
        }
        let depth = self.params.finger_depth;
        ((hull_shortcut && s.on_hull(i)) || !s.segment_hits(a - u * delta, -u, depth))
            && ((hull_shortcut && s.on_hull(j)) || !s.segment_hits(b + u * delta, u, depth))
    }
}

impl Hand for ParallelJaw {
    fn plugin(&self) -> &'static str {
        "parallel_jaw"
    }

    fn fingers(&self) -> usize {
        2
    }

    fn dims(&self) -> Dims {
        self.params.dims
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(self.params).unwrap_or_default()
    }

    fn span(&self) -> f64 {
        self.params.max_aperture
    }

    fn avoids_obstacles(&self) -> bool {
        true
    }

    fn needs_force_closure(&self) -> bool {
        false
    }

    fn contact_patch_radius(&self) -> f64 {
        self.params.finger_width / 2.0
    }

    fn last_resort_budget(&self) -> f64 {
        match self.params.dims {
            // Most pairs fail on their normals or an early point in the jaw's body (0.03 to
            // 0.04 µs a candidate pair on the real meshes' clouds): every point of a cloud of
            // up to 3,162 (a 2,048-point one in about 60 ms) rather than no grasp.
            Dims::Three => LAST_RESORT_SETS,
            Dims::Two => self.candidate_budget() / 4.0,
        }
    }

    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool {
        let (s, [i, j]) = (surface, contacts) else {
            return false;
        };
        let s = match s {
            Surface::Contour(s) => s,
            Surface::Cloud(c) => return !self.approaches_3d(c, *i, *j, true).is_empty(),
        };
        // On a convex contour the chord between two boundary points is inside unless it runs
        // along a side, and a line leaving the hull never comes back: no ray needs casting.
        self.closing_line_enters(s, *i, *j)
            && if s.is_convex() {
                !s.chord_on_boundary(*i, *j)
            } else {
                self.free_by_rays(s, *i, *j, true)
            }
    }

    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration> {
        if let (Surface::Cloud(c), [i, j]) = (surface, contacts) {
            return self
                .approaches_3d(c, *i, *j, false)
                .into_iter()
                .map(|(g, u)| {
                    // Right-handed: x closes the jaws, z comes in, y = z × x.
                    let e = u.cross(g.d);
                    // Between the pads' centres.
                    let m = g.a + g.d * (g.width / 2.0) + u * g.depth;
                    let approach = crate::geometry::cloud::angle3(u, g.reference);
                    Configuration {
                        pose: Pose {
                            position: vec![m.x, m.y, m.z],
                            rotation: super::quaternion(g.d, e, u),
                        },
                        joints: BTreeMap::from([
                            ("approach".to_string(), approach),
                            ("opening".to_string(), g.width),
                        ]),
                    }
                })
                .collect();
        }
        if !self.reachable(surface, contacts) {
            return Vec::new();
        }
        let Surface::Contour(s) = surface else {
            return Vec::new();
        };
        let (a, b) = (s.points()[contacts[0]], s.points()[contacts[1]]);
        let c: Vec2 = (a + b) * 0.5;
        let d = b - a;
        // The jaws are symmetric: θ and θ + π are the same grasp, so θ is kept in [0, π).
        let theta = d.y.atan2(d.x).rem_euclid(std::f64::consts::PI);
        vec![Configuration {
            pose: Pose {
                position: vec![c.x, c.y],
                rotation: vec![theta],
            },
            joints: BTreeMap::from([("opening".to_string(), d.length())]),
        }]
    }

    fn joints(&self) -> Vec<JointInfo> {
        let opening = JointInfo {
            name: "opening".into(),
            kind: JointKind::Prismatic,
            distance_to_fingertip: 0.0,
        };
        match self.params.dims {
            Dims::Two => vec![opening],
            Dims::Three => vec![
                JointInfo {
                    name: "approach".into(),
                    kind: JointKind::Revolute,
                    distance_to_fingertip: self.params.finger_length,
                },
                opening,
            ],
        }
    }
}

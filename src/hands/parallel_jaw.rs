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

use super::{
    Configuration, Dims, Hand, HandError, HandPlugin, JointInfo, JointKind, ParamReader, Pose,
    schema_metres, schema_object,
};
use crate::geometry::cloud::Cells;
use crate::geometry::{CloudSurface, ContourSurface, Surface, Vec2, Vec3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Parameters of a parallel-jaw gripper, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParallelJawParams {
    /// Smallest opening between the jaws.
    pub min_aperture: f64,
    /// Largest opening between the jaws.
    pub max_aperture: f64,
    /// Width of a jaw's pad (its contact patch along the surface).
    pub finger_width: f64,
    /// How far a jaw reaches past the contact, away from the object: that much free space is
    /// needed behind each contact for the jaw to come in.
    pub finger_depth: f64,
    /// 3D: the distance along the approach from the contacts (the centres of the pads) back
    /// to the palm's face, where the fingers join it; an object reaching deeper between the
    /// jaws than that hits the palm. The pads reach half a `finger_width` beyond the
    /// contacts, towards the object.
    pub finger_length: f64,
    /// 3D: how much wider than the object the jaws must open to come in around it: a grasp
    /// is at most `max_aperture − aperture_clearance` wide (a jaw that reaches the object
    /// only at its full opening would close on it edge first, or not get past it), and
    /// [`HIDDEN_CLEARANCE`] narrower than that when a contact is on a mirrored hidden side.
    #[serde(default = "default_aperture_clearance")]
    pub aperture_clearance: f64,
    /// 3D: the palm's size along the closing line (the hand's body the fingers slide on),
    /// centered between the pads.
    #[serde(default = "default_palm_width")]
    pub palm_width: f64,
    /// 3D: the palm's size across the closing line and the approach (the pads' width
    /// direction).
    #[serde(default = "default_palm_depth")]
    pub palm_depth: f64,
    /// 3D: the palm's size along the approach, from where the fingers join it backwards.
    #[serde(default = "default_palm_height")]
    pub palm_height: f64,
    /// 2D (contours) or 3D (clouds).
    pub dims: Dims,
}

impl ParallelJawParams {
    /// The gripper of the README and the benchmarks: opens 0–8 cm, 1 cm pads, 2 cm deep jaws.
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

    /// Names of the parameters.
    pub const FIELDS: [&'static str; 10] = [
        "min_aperture",
        "max_aperture",
        "finger_width",
        "finger_depth",
        "finger_length",
        "aperture_clearance",
        "palm_width",
        "palm_depth",
        "palm_height",
        "dims",
    ];

    /// Reads and validates parameters from JSON (`min_aperture` defaults to 0, `finger_width`
    /// to 0.01 m, `finger_depth` to 0.02 m, `finger_length` to 0.04 m, `aperture_clearance`
    /// to 5 mm, `dims` to `2d`; `max_aperture` is required).
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    pub fn from_json(v: &serde_json::Value) -> Result<Self, HandError> {
        let r = ParamReader::new(v, &Self::FIELDS)?;
        let p = Self {
            finger_length: r.number("finger_length", Some(0.04))?,
            aperture_clearance: r.number("aperture_clearance", Some(DEFAULT_APERTURE_CLEARANCE))?,
            palm_width: r.number("palm_width", Some(FRANKA_PALM[0]))?,
            palm_depth: r.number("palm_depth", Some(FRANKA_PALM[1]))?,
            palm_height: r.number("palm_height", Some(FRANKA_PALM[2]))?,
            dims: r.dims("dims", Dims::Two)?,
            ..Self::read_gripper(&r)?
        };
        p.check()?;
        Ok(p)
    }

    /// The four gripper parameters every jaw-carrying plugin takes (`min_aperture`,
    /// `max_aperture` required, `finger_width`, `finger_depth`), the rest from
    /// [`ParallelJawParams::EXAMPLE`]; not checked yet.
    pub(crate) fn read_gripper(r: &ParamReader<'_>) -> Result<Self, HandError> {
        Ok(Self {
            min_aperture: r.number("min_aperture", Some(0.0))?,
            max_aperture: r.number("max_aperture", None)?,
            finger_width: r.number("finger_width", Some(0.01))?,
            finger_depth: r.number("finger_depth", Some(0.02))?,
            ..Self::EXAMPLE
        })
    }

    /// JSON Schema properties of those four parameters.
    pub(crate) fn gripper_schema() -> serde_json::Map<String, serde_json::Value> {
        [
            (
                "min_aperture",
                schema_metres("smallest opening between the jaws, m", Some(0.0)),
            ),
            (
                "max_aperture",
                schema_metres("largest opening between the jaws, m (≤ 10)", None),
            ),
            (
                "finger_width",
                schema_metres("width of a jaw's pad, m", Some(0.01)),
            ),
            (
                "finger_depth",
                schema_metres("free space a jaw needs behind its contact, m", Some(0.02)),
            ),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// Checks ranges: `0 ≤ min_aperture < max_aperture ≤ 10 m`, positive finger sizes.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    pub fn check(&self) -> Result<(), HandError> {
        let bad = |field: &str, reason: String| HandError::InvalidParam {
            field: field.into(),
            reason,
        };
        for (name, v) in Self::FIELDS.iter().zip([
            self.min_aperture,
            self.max_aperture,
            self.finger_width,
            self.finger_depth,
            self.finger_length,
            self.aperture_clearance,
            self.palm_width,
            self.palm_depth,
            self.palm_height,
        ]) {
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
}

/// 3D: the default [`ParallelJawParams::aperture_clearance`], metres.
pub const DEFAULT_APERTURE_CLEARANCE: f64 = 0.005;

fn default_aperture_clearance() -> f64 {
    DEFAULT_APERTURE_CLEARANCE
}

/// 3D: the default palm (`palm_width`, `palm_depth`, `palm_height`), the Franka hand's:
/// the bounding box of its body in `franka_hand.urdf`, metres.
pub const FRANKA_PALM: [f64; 3] = [0.2044, 0.0633, 0.0919];

fn default_palm_width() -> f64 {
    FRANKA_PALM[0]
}

fn default_palm_depth() -> f64 {
    FRANKA_PALM[1]
}

fn default_palm_height() -> f64 {
    FRANKA_PALM[2]
}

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
/// between samples (the real-mesh eval's physics judge found open palms 0–1 mm into the can
/// and the bottle with no cloud point inside).
pub const PALM_MARGIN: f64 = 0.001;

/// How much narrower than `max_aperture − aperture_clearance` a 3D jaw's grasp must be when
/// a contact lies on a one-sided cloud's hidden side (mirrored or hung from the rim: a
/// single view, or a scan without a viewpoint), metres. The hidden side is a guess within a
/// few millimetres (on the real-mesh eval's views its points' median distance to the true
/// mesh is 0.4–3 mm), and an open finger that cleared the guess by 2.5 mm hit the true tuna
/// can and mug (`eval --real`). The open hand stays centred on the grasp: each finger clears
/// by 1.5 mm more. A fixed amount: a gripper whose range is under 3 mm above its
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
#[derive(Debug, Clone, Copy, Default)]
pub struct ParallelJawPlugin;

impl HandPlugin for ParallelJawPlugin {
    fn name(&self) -> &'static str {
        "parallel_jaw"
    }

    fn description(&self) -> &'static str {
        "two-jaw parallel gripper closing along the line between its two contacts"
    }

    fn dims(&self) -> Vec<Dims> {
        vec![Dims::Two, Dims::Three]
    }

    fn fingers(&self) -> usize {
        2
    }

    fn params_schema(&self) -> serde_json::Value {
        let mut properties = ParallelJawParams::gripper_schema();
        properties.insert(
            "finger_length".into(),
            schema_metres(
                "3D: from the contacts (the pads' centres) back along the approach to the palm's face, m; the pads reach half a finger_width beyond the contacts",
                Some(0.04),
            ),
        );
        for (name, k, what) in [
            (
                "palm_width",
                0,
                "along the closing line, centered between the pads",
            ),
            ("palm_depth", 1, "across the closing line and the approach"),
            (
                "palm_height",
                2,
                "along the approach, from its face backwards",
            ),
        ] {
            properties.insert(
                name.into(),
                schema_metres(
                    &format!("3D: the palm's size {what}, m (default: the Franka hand's)"),
                    Some(FRANKA_PALM[k]),
                ),
            );
        }
        properties.insert(
            "aperture_clearance".into(),
            schema_metres(
                "3D: how much wider than the object the jaws must open (a grasp is at most max_aperture − this wide; 3 mm less with a contact on a mirrored hidden side), m",
                Some(DEFAULT_APERTURE_CLEARANCE),
            ),
        );
        properties.insert(
            "dims".into(),
            serde_json::json!({"type": "string", "enum": ["2d", "3d"], "default": "2d", "description": "contours (2d) or point clouds (3d)"}),
        );
        schema_object(properties, &["max_aperture"])
    }

    fn build(&self, params: &serde_json::Value) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(ParallelJaw::new(ParallelJawParams::from_json(
            params,
        )?)?))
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

/// A 3D grasp of the jaw: where the jaws close and from where the gripper comes.
#[derive(Debug, Clone, Copy)]
struct Grip3 {
    a: Vec3,
    d: Vec3,
    width: f64,
    /// Whether the pad at a, and at b, may rest on a concave face ([`CONFORM`]).
    square: [bool; 2],
    /// The reference the `approach` angle is measured from (unit, ⟂ d).
    reference: Vec3,
    /// How far (metres) the pads' centres lie beyond the contacts along the approach: one of
    /// [`DEPTHS`] times half a pad.
    depth: f64,
}

impl ParallelJaw {
    /// Aperture and the closing line entering the cloud at both contacts.
    ///
    /// The jaws close along the line between the contacts, or square to the faces
    /// ([`SQUARE_OFFSET`]) when the two normals oppose within 20° and the contacts lie within
    /// a quarter pad of each other across that direction: across a wall a few millimetres
    /// thick, the line between two sampled points is tilted by the noise and by how far
    /// apart they happen to be, while flat pads close square to the wall.
    fn grip_3d(&self, s: &CloudSurface, i: usize, j: usize) -> Option<Grip3> {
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
    fn pad_rests_on(&self, s: &CloudSurface, g: &Grip3, k: usize, x: f64, r2: f64) -> bool {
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
    fn approach(g: &Grip3, k: usize) -> Vec3 {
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
    fn free_approaches(&self, s: &CloudSurface, g: &Grip3, first_only: bool, cells: &Cells) -> u8 {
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
    fn blocked_by_obstacles(&self, s: &CloudSurface, g: &Grip3, dirs: &[(f64, f64)]) -> u8 {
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
    fn blocked_near(&self, s: &CloudSurface, g: &Grip3, i: usize, j: usize) -> bool {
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
    fn approaches_3d(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{FeatureSettings, ObjectInput, Sampling};
    use crate::sim::{Shape, ShapeKind};
    use serde_json::json;

    fn jaw() -> Arc<dyn Hand> {
        ParallelJawPlugin
            .build(&json!({"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}))
            .unwrap()
    }

    fn surface(contour: Vec<[f64; 2]>, z: usize) -> Surface {
        Surface::from_input(
            &ObjectInput {
                contour,
                center_of_mass: None,
            },
            &Sampling::Count(z),
            &FeatureSettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn params_are_validated_with_the_field_named() {
        let err = |v| match ParallelJawPlugin.build(&v).unwrap_err() {
            HandError::InvalidParam { field, .. } => field,
            e => panic!("{e}"),
        };
        assert_eq!(err(json!({"min_aperture": 0.0})), "max_aperture");
        assert_eq!(err(json!({"max_aperture": "wide"})), "max_aperture");
        assert_eq!(
            err(json!({"max_aperture": 0.05, "min_aperture": 0.06})),
            "min_aperture"
        );
        assert_eq!(
            err(json!({"max_aperture": 0.05, "finger_width": -1.0})),
            "finger_width"
        );
        assert_eq!(
            err(json!({"max_aperture": 0.05, "finger_depth": 0.0})),
            "finger_depth"
        );
        assert_eq!(err(json!({"max_aperture": 0.05, "colour": 3})), "colour");
        assert!(ParallelJawPlugin.build(&json!([1, 2])).is_err());
        let h = ParallelJawPlugin
            .build(&json!({"max_aperture": 0.05}))
            .unwrap();
        assert_eq!(h.params()["finger_depth"], json!(0.02));
    }

    #[test]
    fn a_square_is_reachable_across_but_not_along_a_side() {
        // 4 cm square, 40 samples: sample 5 is the middle of the bottom side, 25 of the top.
        let s = surface(vec![[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]], 40);
        let h = jaw();
        assert!(h.reachable(&s, &[5, 25]));
        assert!(!h.reachable(&s, &[3, 7]), "two points of one side");
        let big = surface(vec![[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]], 40);
        assert!(!h.reachable(&big, &[5, 25]), "wider than the aperture");
        let conf = h.configurations(&s, &[5, 25]);
        assert_eq!(conf.len(), 1);
        assert!((conf[0].joints["opening"] - 0.04).abs() < 1e-9);
        assert!((conf[0].pose.position[0] - 0.02).abs() < 1e-9);
        assert!((conf[0].pose.rotation[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn the_convex_and_hull_shortcuts_agree_with_plain_ray_casts() {
        let jaw = ParallelJaw::new(ParallelJawParams {
            min_aperture: 0.0,
            max_aperture: 0.08,
            ..ParallelJawParams::EXAMPLE
        })
        .unwrap();
        let mut rng = crate::rng::SplitMix64::new(5);
        let mut surfaces: Vec<(String, Surface, bool)> = [
            ShapeKind::Ellipse,
            ShapeKind::Egg,
            ShapeKind::Square,
            ShapeKind::Triangle,
            ShapeKind::Pentagon,
            ShapeKind::Rhombus,
            ShapeKind::Star,
            ShapeKind::Cross,
            ShapeKind::LShape,
        ]
        .into_iter()
        .map(|kind| {
            let shape = Shape::random(kind, &mut rng, 150);
            let convex = !matches!(kind, ShapeKind::Star | ShapeKind::Cross | ShapeKind::LShape);
            (format!("{kind:?}"), surface(shape.contour, 150), convex)
        })
        .collect();
        // A 4-vertex CAD outline, where samples land a hair before the corners.
        let cad = vec![[0.0, 0.0], [0.05, 0.0], [0.05, 0.05], [0.0, 0.05]];
        surfaces.push(("cad square".into(), surface(cad, 40), true));
        for (name, surface, convex) in &surfaces {
            let Surface::Contour(s) = surface else {
                unreachable!("a contour")
            };
            assert_eq!(s.is_convex(), *convex, "{name}");
            let (mut reachable, mut along) = (0, 0);
            for i in 0..s.len() {
                for j in i + 1..s.len() {
                    if !jaw.closing_line_enters(s, i, j) {
                        continue;
                    }
                    let gap = s.distance_to_boundary((s.points()[i] + s.points()[j]) * 0.5);
                    if gap < 1e-9 * s.radius() {
                        // The chord runs along a side: never a grasp.
                        assert!(
                            !jaw.reachable(surface, &[i, j]),
                            "{name} {i} {j} along a side"
                        );
                        along += 1;
                    } else if gap > 1e-6 * s.radius() {
                        // Clear of the boundary, where ray casts are well conditioned.
                        let plain = jaw.free_by_rays(s, i, j, false);
                        assert_eq!(jaw.reachable(surface, &[i, j]), plain, "{name} {i} {j}");
                        reachable += usize::from(plain);
                    }
                }
            }
            assert!(reachable > 100, "{name}: {reachable}");
            if name == "cad square" {
                assert!(along > 0, "the CAD square has chords along its sides");
            }
        }
    }

    #[test]
    fn a_segment_leaving_the_object_or_a_blocked_jaw_is_not_reachable() {
        // A U shape opening upward: the two arm tips cannot be closed on (segment crosses air),
        // and closing across the gap from inside the arms' inner walls is blocked.
        let u = vec![
            [0.0, 0.0],
            [0.06, 0.0],
            [0.06, 0.04],
            [0.045, 0.04],
            [0.045, 0.015],
            [0.015, 0.015],
            [0.015, 0.04],
            [0.0, 0.04],
        ];
        let s = surface(u, 400);
        let h = jaw();
        let Surface::Contour(c) = &s else {
            unreachable!("a contour")
        };
        let near = |x: f64, y: f64| {
            (0..c.len())
                .min_by(|&a, &b| {
                    let pa = c.points()[a] - Vec2::new(x, y);
                    let pb = c.points()[b] - Vec2::new(x, y);
                    pa.length().total_cmp(&pb.length())
                })
                .unwrap()
        };
        // Outer walls of the left arm, across: fine.
        assert!(h.reachable(&s, &[near(0.0, 0.03), near(0.015, 0.03)]));
        // Outer left wall to outer right wall at arm height: the segment crosses the gap.
        assert!(!h.reachable(&s, &[near(0.0, 0.03), near(0.06, 0.03)]));
        // Bottom to the gap's floor: the jaw at the floor must come from above, through the
        // gap, which is free, so this is reachable; bottom to the arm top is too, but the
        // inner floor to the outer bottom with a 3 cm jaw depth is still free.
        assert!(h.reachable(&s, &[near(0.03, 0.0), near(0.03, 0.015)]));
        let deep = ParallelJawPlugin
            .build(&json!({"max_aperture": 0.08, "finger_depth": 0.05}))
            .unwrap();
        // A 5 cm deep jaw on the inner wall of the left arm hits the right arm.
        assert!(!deep.reachable(&s, &[near(0.0, 0.03), near(0.015, 0.03)]));
        assert!(h.reachable(&s, &[near(0.0, 0.03), near(0.015, 0.03)]));
    }

    /// The surface of a box's face samples, every point kept.
    fn box_surface(points: Vec<[f64; 3]>, center_of_mass: [f64; 3]) -> Surface {
        let cloud = crate::geometry::CloudInput {
            center_of_mass: Some(center_of_mass),
            ..cloud_input(points, None)
        };
        sampled(&cloud, Sampling::Count(100_000))
    }

    /// A cloud of these points (and normals), nothing else given.
    fn cloud_input(
        points: Vec<[f64; 3]>,
        normals: Option<Vec<[f64; 3]>>,
    ) -> crate::geometry::CloudInput {
        crate::geometry::CloudInput {
            points,
            normals,
            center_of_mass: None,
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        }
    }

    /// The surface of `cloud` sampled so, with the default features.
    fn sampled(cloud: &crate::geometry::CloudInput, sampling: Sampling) -> Surface {
        Surface::from_input(cloud, &sampling, &FeatureSettings::default()).unwrap()
    }

    /// The samples nearest to `a` and `b`, as a sorted contact set.
    fn pair(s: &Surface, a: [f64; 3], b: [f64; 3]) -> [usize; 2] {
        let near = |p: [f64; 3]| {
            (0..s.len())
                .min_by(|&x, &y| {
                    let d = |k: usize| {
                        let q = s.point(k);
                        (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)
                    };
                    d(x).total_cmp(&d(y))
                })
                .unwrap()
        };
        let (i, j) = (near(a), near(b));
        if i < j { [i, j] } else { [j, i] }
    }

    #[test]
    fn a_3d_jaw_keeps_its_aperture_clearance() {
        // A 78 mm wide box, 4 cm deep and tall: an 80 mm jaw would close on it at 2 mm from
        // its limit; with the default 5 mm clearance it does not try, with none it does.
        let mut points = Vec::new();
        for a in 0..=39 {
            for b in 0..=20 {
                let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                points.push([u, v, 0.0]);
                points.push([u, v, 0.04]);
                points.push([u, 0.0, v]);
                points.push([u, 0.04, v]);
            }
        }
        for a in 0..=20 {
            for b in 0..=20 {
                let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                points.push([0.0, u, v]);
                points.push([0.078, u, v]);
            }
        }
        let s = box_surface(points, [0.039, 0.02, 0.02]);
        let set = pair(&s, [0.0, 0.02, 0.02], [0.078, 0.02, 0.02]);
        let with = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
        assert!(!with.reachable(&s, &set));
        assert!(with.configurations(&s, &set).is_empty());
        let without = ParallelJaw::new(ParallelJawParams {
            aperture_clearance: 0.0,
            ..ParallelJawParams::EXAMPLE_3D
        })
        .unwrap();
        assert!(without.reachable(&s, &set));
        let err = ParallelJawPlugin
            .build(&json!({"max_aperture": 0.08, "aperture_clearance": 0.09, "dims": "3d"}))
            .unwrap_err();
        assert!(
            matches!(err, HandError::InvalidParam { ref field, .. } if field == "aperture_clearance"),
            "{err}"
        );
        // A 2D jaw does not use it, and keeps accepting what it accepted.
        assert!(
            ParallelJawPlugin
                .build(&json!({"max_aperture": 0.004, "aperture_clearance": 0.005}))
                .is_ok()
        );
    }

    #[test]
    fn a_3d_jaw_opens_wider_past_a_contact_on_a_views_hidden_side() {
        // A box `w` wide along x, 4 cm deep and tall, on the table, seen from the -x side
        // and above (its top and its x = 0 face) with its center given: the x = w face is
        // mirrored. Across x, a 75 mm jaw (80 mm less the 5 mm clearance) reaches a 73.5 mm
        // box when it sees both faces, but not with one of them mirrored; a 71 mm one it
        // reaches either way.
        let faces = |w: f64, whole: bool| {
            let mut points = Vec::new();
            let n = (w / 0.002).round() as usize;
            for a in 0..=n {
                for b in 0..=20 {
                    points.push([w * a as f64 / n as f64, b as f64 * 0.002, 0.04]);
                }
            }
            for a in 1..20 {
                for b in 0..=20 {
                    let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                    points.push([0.0, u, v]);
                    if whole {
                        points.push([w, u, v]);
                    }
                }
            }
            points
        };
        let surface = |w: f64, whole: bool| {
            let cloud = crate::geometry::CloudInput {
                center_of_mass: Some([w / 2.0, 0.02, 0.02]),
                viewpoint: (!whole).then_some([-0.3, 0.02, 0.3]),
                support: Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
                ..cloud_input(faces(w, whole), None)
            };
            Surface::from_input_completed(
                &cloud,
                &Sampling::Count(100_000),
                &FeatureSettings::default(),
                !whole,
            )
            .unwrap()
        };
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
        for (w, whole, reached) in [
            (0.0735, true, true),
            (0.0735, false, false),
            (0.071, false, true),
        ] {
            let s = surface(w, whole);
            let set = pair(&s, [0.0, 0.02, 0.02], [w, 0.02, 0.02]);
            assert_eq!(
                s.is_observed(set[0]) && s.is_observed(set[1]),
                whole,
                "{w} {whole}"
            );
            assert_eq!(
                hand.reachable(&s, &set),
                reached,
                "{w} m, both faces seen {whole}"
            );
        }
    }

    #[test]
    fn a_3d_jaw_closes_across_a_box_with_a_proper_pose() {
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
        assert_eq!(hand.dims(), Dims::Three);
        let s = box_surface(cube_points(), [0.02, 0.02, 0.02]);
        let near = |p: [f64; 3]| {
            let p = Vec3::from_array(p);
            (0..s.len())
                .min_by(|&a, &b| {
                    let da = (Vec3::from_array([s.point(a)[0], s.point(a)[1], s.point(a)[2]]) - p)
                        .length();
                    let db = (Vec3::from_array([s.point(b)[0], s.point(b)[1], s.point(b)[2]]) - p)
                        .length();
                    da.total_cmp(&db)
                })
                .unwrap()
        };
        let (i, j) = (near([0.0, 0.02, 0.02]), near([0.04, 0.02, 0.02]));
        let set = if i < j { [i, j] } else { [j, i] };
        assert!(hand.reachable(&s, &set));
        let configurations = hand.configurations(&s, &set);
        assert!(!configurations.is_empty());
        for c in &configurations {
            assert!((c.joints["opening"] - 0.04).abs() < 1e-9);
            let q = &c.pose.rotation;
            let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            ));
            let x = q * nalgebra::Vector3::x();
            let y = q * nalgebra::Vector3::y();
            let z = q * nalgebra::Vector3::z();
            // Right-handed: y = z × x.
            assert!((z.cross(&x) - y).norm() < 1e-9, "{x:?} {y:?} {z:?}");
            // x is the closing line, z the approach, perpendicular to it.
            assert!((x.x.abs() - 1.0).abs() < 1e-9, "{x:?}");
            assert!(z.x.abs() < 1e-9, "{z:?}");
        }
        // Two points of one face: the closing line does not enter.
        let (k, l) = (near([0.0, 0.01, 0.01]), near([0.0, 0.03, 0.03]));
        assert!(!hand.reachable(&s, &[k.min(l), k.max(l)]));
        // Wider than the aperture.
        let narrow = ParallelJaw::new(ParallelJawParams {
            max_aperture: 0.03,
            ..ParallelJawParams::EXAMPLE_3D
        })
        .unwrap();
        assert!(!narrow.reachable(&s, &set), "wider than the aperture");
        // A plate 1 cm behind the face x = 0, larger than the jaw can reach around: the jaw
        // at that contact, 2 cm deep, has no room on any approach.
        let mut walled = cube_points();
        for a in -30..=50 {
            for b in -30..=50 {
                walled.push([-0.01, a as f64 * 0.002, b as f64 * 0.002]);
            }
        }
        let w = box_surface(walled, [0.02, 0.02, 0.02]);
        // The cube's points keep their indices: the plate was appended.
        assert!(!hand.reachable(&w, &set), "a jaw inside the plate");
    }

    /// A 4 cm cube standing on z = 0, sampled on a 2 mm grid over its faces.
    fn cube_points() -> Vec<[f64; 3]> {
        let mut points = Vec::new();
        for a in 0..=20 {
            for b in 0..=20 {
                let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                for w in [0.0, 0.04] {
                    points.push([u, v, w]);
                    points.push([u, w, v]);
                    points.push([w, u, v]);
                }
            }
        }
        points
    }

    /// The cube with obstacles, and its pair across x at mid-height.
    fn cube_scene(
        extra: Vec<[f64; 3]>,
        support: Option<crate::geometry::Support>,
        keep_out: Vec<[[f64; 3]; 2]>,
    ) -> (Surface, [usize; 2]) {
        let mut points = cube_points();
        points.extend(extra);
        let cloud = crate::geometry::CloudInput {
            points,
            normals: None,
            center_of_mass: Some([0.02, 0.02, 0.02]),
            viewpoint: None,
            support,
            keep_out,
        };
        let s = Surface::from_input(
            &cloud,
            &Sampling::Count(100_000),
            &FeatureSettings::default(),
        )
        .unwrap();
        let set = pair(&s, [0.0, 0.02, 0.02], [0.04, 0.02, 0.02]);
        (s, set)
    }

    /// The approach direction (the pose's z axis) of each configuration.
    fn approaches(hand: &ParallelJaw, s: &Surface, set: &[usize]) -> Vec<[f64; 3]> {
        hand.configurations(s, set)
            .iter()
            .map(|c| {
                let q = &c.pose.rotation;
                let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[0], q[1], q[2], q[3],
                ));
                let z = q * nalgebra::Vector3::z();
                [z.x, z.y, z.z]
            })
            .collect()
    }

    #[test]
    fn the_palm_is_the_hands_real_body() {
        // A post 5 cm beyond the cube's side x = 0.04, as tall as three cubes: the jaws'
        // sweep (to 2 cm past the full opening) misses it, the 20 cm wide palm of a hand
        // coming from above does not.
        let mut post = Vec::new();
        for a in 0..=5 {
            for b in 0..=75 {
                let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                post.push([0.09, 0.01 + 2.0 * u, v]);
                post.push([0.10, 0.01 + 2.0 * u, v]);
                post.push([0.09 + u, 0.01, v]);
                post.push([0.09 + u, 0.03, v]);
            }
        }
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
        let from_above = |dirs: &[[f64; 3]]| dirs.iter().any(|z| z[2] < -0.99);
        let (free, set) = cube_scene(Vec::new(), None, Vec::new());
        assert!(from_above(&approaches(&hand, &free, &set)), "free cube");
        let (s, set) = cube_scene(post, None, Vec::new());
        let dirs = approaches(&hand, &s, &set);
        assert!(!from_above(&dirs), "the palm over the post: {dirs:?}");
        assert!(!dirs.is_empty(), "other approaches stay free");
        // A palm only as wide as the jaws' reach comes in from above.
        let slim = ParallelJaw::new(ParallelJawParams {
            palm_width: 0.08,
            ..ParallelJawParams::EXAMPLE_3D
        })
        .unwrap();
        assert!(from_above(&approaches(&slim, &s, &set)));
    }

    #[test]
    fn no_part_of_the_hand_crosses_the_support_plane() {
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
        let (free, set) = cube_scene(Vec::new(), None, Vec::new());
        let dirs = approaches(&hand, &free, &set);
        assert!(dirs.iter().any(|z| z[2] > 0.5), "from below: {dirs:?}");
        let table = crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0]);
        let (s, set) = cube_scene(Vec::new(), Some(table), Vec::new());
        let dirs = approaches(&hand, &s, &set);
        assert!(!dirs.is_empty());
        // Coming in level, the 6.3 cm palm would reach below the table: only approaches
        // from above are left.
        for z in &dirs {
            assert!(z[2] < -0.5, "{dirs:?}");
        }
        // The plane as a multiple of itself is the same plane.
        let scaled = crate::geometry::Support::Plane([0.0, 0.0, 3.0, 0.0]);
        let (t, set2) = cube_scene(Vec::new(), Some(scaled), Vec::new());
        assert_eq!(approaches(&hand, &t, &set2), dirs);
    }

    #[test]
    fn keep_out_boxes_close_the_approaches_through_them() {
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
        // A shelf 2 cm above the cube.
        let shelf = vec![[[-0.2, -0.2, 0.06], [0.2, 0.2, 0.07]]];
        let (s, set) = cube_scene(Vec::new(), None, shelf);
        let dirs = approaches(&hand, &s, &set);
        assert!(!dirs.is_empty());
        for z in &dirs {
            assert!(
                z[2] > -0.5,
                "under a shelf nothing comes from above: {dirs:?}"
            );
        }
    }

    /// A cup's wall, as a scanner gives it: a cylindrical shell (outer radius 40 mm, wall
    /// `wall` thick, 40 mm high, open at the top) on a table, 4,000 points with 0.5 mm of
    /// noise and their true normals.
    fn cup(wall: f64) -> Surface {
        let mut rng = crate::rng::SplitMix64::new(11);
        let (ro, ri, h) = (0.04, 0.04 - wall, 0.04);
        let (outer, inner, rim) = (ro * h, ri * h, (ro * ro - ri * ri) / 2.0);
        let mut points = Vec::new();
        let mut normals = Vec::new();
        while points.len() < 4000 {
            let t = rng.range(0.0, std::f64::consts::TAU);
            let pick = rng.range(0.0, outer + inner + rim);
            let (r, z, n) = if pick < outer {
                (ro, rng.range(0.0, h), [t.cos(), t.sin(), 0.0])
            } else if pick < outer + inner {
                (ri, rng.range(0.0, h), [-t.cos(), -t.sin(), 0.0])
            } else {
                (rng.range(ri, ro), h, [0.0, 0.0, 1.0])
            };
            let mut jitter = || 0.0005 * rng.normal();
            let (dx, dy, dz) = (jitter(), jitter(), jitter());
            points.push([r * t.cos() + dx, r * t.sin() + dy, z + dz]);
            normals.push(n);
        }
        with_normals(
            points,
            normals,
            Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
        )
    }

    /// A cloud with its true normals, as the service builds it.
    fn with_normals(
        points: Vec<[f64; 3]>,
        normals: Vec<[f64; 3]>,
        support: Option<crate::geometry::Support>,
    ) -> Surface {
        let input = crate::geometry::CloudInput {
            support,
            ..cloud_input(points, Some(normals))
        };
        sampled(&input, Sampling::default())
    }

    /// Pairs across the cup's wall (within `wall` + 2 mm, facing opposite ways) the Franka
    /// jaw reaches, of those tried.
    fn wall_pinches(wall: f64) -> (usize, usize) {
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let s = cup(wall);
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        let (mut tried, mut reached) = (0, 0);
        for i in 0..c.points().len() {
            for j in i + 1..c.points().len() {
                let (a, b) = (c.points()[i], c.points()[j]);
                if (a - b).length() > wall + 0.002
                    || c.normal(i).dot(c.normal(j)) > -0.9
                    || a.z > 0.035
                {
                    continue;
                }
                tried += 1;
                reached += usize::from(hand.reachable(&s, &[i, j]));
            }
        }
        (tried, reached)
    }

    #[test]
    fn the_jaw_pinches_a_cups_wall_from_above() {
        // A flat 21 mm pad cannot lie on the inside of a 37 mm radius wall at its contact (the
        // wall comes 1.5 mm into it at its edges), and the line between two noisy points
        // 3 mm apart is rarely square to the wall: before the pads closed square to the
        // faces and rested on a concave one, 4 of 3,874 pairs across the 3 mm wall were
        // reachable (1,420 now).
        for wall in [0.003, 0.005] {
            let (tried, reached) = wall_pinches(wall);
            eprintln!(
                "wall {:.0} mm: {reached} of {tried} pairs across it reached",
                wall * 1e3
            );
            assert!(tried > 100, "{tried}");
            assert!(reached * 20 >= tried, "{reached} of {tried}");
        }
    }

    /// A vertical plate 3 mm thick (y from 0 to 3 mm, 60 × 40 mm), both faces on a 1 mm
    /// grid with their true normals; with `lip`, the face at y = 0 carries a step 3 mm high
    /// beside x = 9 mm: flat at y = −3 mm for x ≤ 2 mm, then a 30° slope back to the face at
    /// x = 7.2 mm. Returns the surface and the pair across the plate at x = 9, z = 20 mm.
    fn plate(lip: bool) -> (Surface, [usize; 2]) {
        let slope: f64 = 3.0 / 5.2;
        let tilt = (1.0 + slope * slope).sqrt();
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for a in 0..=60 {
            let x = (a as f64 - 30.0) * 1e-3;
            for b in 0..=40 {
                let z = b as f64 * 1e-3;
                let (y, n) = match x {
                    x if lip && x <= 0.002 => (-0.003, [0.0, -1.0, 0.0]),
                    x if lip && x < 0.0072 => (
                        -0.003 + (x - 0.002) * slope,
                        [slope / tilt, -1.0 / tilt, 0.0],
                    ),
                    _ => (0.0, [0.0, -1.0, 0.0]),
                };
                points.push([x, y, z]);
                normals.push(n);
                points.push([x, 0.003, z]);
                normals.push([0.0, 1.0, 0.0]);
            }
        }
        let s = with_normals(points, normals, None);
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        let nearest = |at: Vec3| {
            (0..c.points().len())
                .min_by(|&i, &j| {
                    (c.points()[i] - at)
                        .length()
                        .total_cmp(&(c.points()[j] - at).length())
                })
                .unwrap()
        };
        let pair = [
            nearest(Vec3::new(0.009, 0.0, 0.02)),
            nearest(Vec3::new(0.009, 0.003, 0.02)),
        ];
        (s, pair)
    }

    #[test]
    fn a_step_beside_a_square_pad_is_a_collision() {
        // A flat pad square to a face may rest a little behind its contact where the face
        // curves away from it (the inside of a bowl), not on a step 3 mm high a few
        // millimetres beside it: the pad stops on the step, not on the contact.
        // Set back half a half pad (DEPTHS), the pad's tip ends 5.25 mm past the contact,
        // before the step's part proud by more than the clearance: that grasp is free.
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let centred = |s: &Surface, [i, j]: [usize; 2]| {
            let Surface::Cloud(c) = s else { unreachable!() };
            let g = hand.grip_3d(c, i, j).unwrap();
            assert_eq!(g.depth, 0.0);
            hand.free_approaches(c, &g, false, c.cells())
        };
        let (flat, pair) = plate(false);
        assert!(hand.reachable(&flat, &pair), "the plain plate is pinched");
        assert_ne!(centred(&flat, pair), 0);
        let (stepped, pair) = plate(true);
        assert_eq!(centred(&stepped, pair), 0, "the pad would land on the step");
        let set_back = DEPTHS[1].abs() * ParallelJawParams::FRANKA.finger_width / 2.0;
        let Surface::Cloud(c) = &stepped else {
            unreachable!()
        };
        let contacts = (c.points()[pair[0]] + c.points()[pair[1]]) * 0.5;
        for conf in hand.configurations(&stepped, &pair) {
            let at = Vec3::new(
                conf.pose.position[0],
                conf.pose.position[1],
                conf.pose.position[2],
            );
            assert!(((at - contacts).length() - set_back).abs() < 1e-9);
        }
    }

    /// [`ParallelJaw::free_approaches`] as a plain scan: every point the body is tested
    /// against (the cells', taken all) against every direction's boxes, no culling.
    fn free_by_scan(hand: &ParallelJaw, s: &CloudSurface, g: &Grip3, cells: &Cells) -> u8 {
        let p = &hand.params;
        let (hw, fl, c) = (p.finger_width / 2.0, p.finger_length, g.width / 2.0);
        let clear = CLEARANCE * p.finger_width;
        let reach = p.max_aperture / 2.0 + p.finger_depth;
        let back = fl + p.palm_height;
        let e0 = g.d.cross(g.reference);
        let dirs = approach_dirs();
        let mut blocked = hand.blocked_by_obstacles(s, g, &dirs);
        for (point, k) in (0..cells.balls.len()).flat_map(|c| cells.points(c)) {
            let q = point - g.a;
            let x = q.dot(g.d);
            let r = q - g.d * x;
            let in_jaw =
                (x >= c - reach && x <= -clear) || (x >= g.width + clear && x <= c + reach);
            let in_palm = (x - c).abs() <= p.palm_width / 2.0 + PALM_MARGIN;
            for (bit, &(cs, sn)) in dirs.iter().enumerate() {
                let u = g.reference * cs + e0 * sn;
                let (along, lateral) = (r.dot(u) - g.depth, r.dot(g.d.cross(u)).abs());
                let palm = in_palm
                    && lateral <= p.palm_depth / 2.0 + PALM_MARGIN
                    && along >= -back
                    && along <= -(fl - PALM_MARGIN);
                let jaw = in_jaw
                    && lateral <= hw
                    && along >= -fl
                    && along <= hw
                    && !hand.pad_rests_on(s, g, k, x, r.length_squared());
                if palm || jaw {
                    blocked |= 1 << bit;
                }
            }
        }
        !blocked & (((1u16 << APPROACHES) - 1) as u8)
    }

    #[test]
    fn the_cells_free_the_approaches_a_plain_scan_frees() {
        // On the cup's thin wall (square pads resting on its faces) and on a box on a table,
        // pairs of every kind: the culled test gives the plain scan's directions, and with
        // `first_only` the first of them, on the thinned points and on the caller's.
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let boxed = crate::geometry::CloudInput {
            points: cube_points(),
            normals: None,
            center_of_mass: None,
            viewpoint: None,
            support: Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
            keep_out: Vec::new(),
        };
        let boxed =
            Surface::from_input(&boxed, &Sampling::default(), &FeatureSettings::default()).unwrap();
        let mut rng = crate::rng::SplitMix64::new(5);
        let (mut grips, mut some_free, mut some_blocked) = (0, 0, 0);
        for surface in [cup(0.003), boxed] {
            let Surface::Cloud(s) = &surface else {
                unreachable!()
            };
            for _ in 0..20_000 {
                let (i, j) = (rng.below(s.len()), rng.below(s.len()));
                let Some(g) = hand.grip_3d(s, i, j) else {
                    continue;
                };
                // At every depth the jaw tries.
                let g = Grip3 {
                    depth: DEPTHS[grips % DEPTHS.len()] * hand.params.finger_width / 2.0,
                    ..g
                };
                grips += 1;
                // The thinned points and the caller's (both clouds are thinned).
                assert!(!std::ptr::eq(s.cells(), s.body_cells()));
                for cells in [s.cells(), s.body_cells()] {
                    let plain = free_by_scan(&hand, s, &g, cells);
                    let all = hand.free_approaches(s, &g, false, cells);
                    assert_eq!(all, plain, "pair {i}, {j}");
                    let first = if plain == 0 {
                        0
                    } else {
                        1 << plain.trailing_zeros()
                    };
                    assert_eq!(
                        hand.free_approaches(s, &g, true, cells),
                        first,
                        "pair {i}, {j}"
                    );
                    some_free += usize::from(plain != 0);
                    some_blocked += usize::from(plain.count_ones() < APPROACHES as u32);
                }
            }
        }
        assert!(
            grips > 1000 && some_free > 100 && some_blocked > 100,
            "{grips} {some_free} {some_blocked}"
        );
    }

    #[test]
    fn a_palm_face_less_than_its_margin_above_a_surface_is_a_collision() {
        // Between samples 2 mm apart a surface may come closer than any sample: a palm face
        // 0.5 mm above a flat top is within PALM_MARGIN of it, 2 mm above is clear. The top
        // lies between the jaws (a 40 mm grip along x, approached from above), so only the
        // palm can meet it.
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let fl = ParallelJawParams::FRANKA.finger_length;
        const { assert!(PALM_MARGIN > 0.0005 && PALM_MARGIN < 0.002) };
        let g = Grip3 {
            a: Vec3::ZERO,
            d: Vec3::X,
            width: 0.04,
            square: [false, false],
            reference: -Vec3::Z,
            depth: 0.0,
        };
        let free_from_above = |gap: f64| {
            let mut points = Vec::new();
            for i in 0..=14 {
                for j in 0..=40 {
                    points.push([0.006 + 0.002 * i as f64, -0.04 + 0.002 * j as f64, fl - gap]);
                }
            }
            let normals = vec![[0.0, 0.0, 1.0]; points.len()];
            let s = with_normals(points, normals, None);
            let Surface::Cloud(c) = &s else {
                unreachable!()
            };
            hand.free_approaches(c, &g, false, c.cells()) & 1 != 0
        };
        assert!(!free_from_above(0.0005), "the palm grazes the top");
        assert!(free_from_above(0.002), "2 mm is clear of the top");
    }

    #[test]
    fn a_jaw_meets_the_callers_points_that_thinning_moved_out_of_it() {
        // Six points in a row across the -x jaw's side face (10.5 mm from the closing line),
        // 9.5 to 14.5 mm out: thinned on a 6 mm grid they are one point at 12 mm, outside the
        // jaw, but the first of them is inside it. A dozen far points make the cloud.
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let g = Grip3 {
            a: Vec3::ZERO,
            d: Vec3::X,
            width: 0.04,
            square: [false, false],
            reference: -Vec3::Z,
            depth: 0.0,
        };
        let free_with = |first: f64| {
            let mut points: Vec<[f64; 3]> = (0..6)
                .map(|k| [-0.03, first + 0.001 * k as f64, 0.0])
                .collect();
            points.extend((0..12).map(|k| [0.3 + 0.01 * k as f64, 0.3, 0.0]));
            let normals = vec![[0.0, 0.0, 1.0]; points.len()];
            let s = sampled(
                &cloud_input(points, Some(normals)),
                Sampling::Spacing(0.006),
            );
            let Surface::Cloud(c) = &s else {
                unreachable!()
            };
            assert_eq!(c.len(), 13, "the row is one point");
            assert_eq!(
                hand.free_approaches(c, &g, false, c.cells()) & 1,
                1,
                "the thinned points leave it free"
            );
            hand.free_approaches(c, &g, false, c.body_cells()) & 1 != 0
        };
        assert!(!free_with(0.0095), "a point 9.5 mm out is inside the jaw");
        assert!(free_with(0.011), "11 mm out the row is clear of it");
    }

    #[test]
    fn a_jaws_final_poses_meet_the_callers_points_its_step_2_does_not() {
        // Two contacts 40 mm apart across x, the center of mass below them (approach 0 comes
        // from above, along -z), and the row of the test above beside the -x jaw: 9.7 to
        // 14.7 mm out, thinned on a 6 mm grid (a far point sets the grid's origin) to one
        // mean 12.2 mm out. Step 2 asks the thinned points: approach 0 is free. The poses
        // step 4 returns come from the caller's points: none comes in along approach 0.
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let mut points = vec![[0.0, 0.0, 0.0], [0.04, 0.0, 0.0]];
        let mut normals = vec![[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        for k in 0..6 {
            points.push([-0.03, 0.0097 + 0.001 * k as f64, 0.0]);
            normals.push([0.0, 0.0, 1.0]);
        }
        points.push([0.3, -0.0025, 0.0]);
        normals.push([0.0, 0.0, 1.0]);
        for k in 0..11 {
            points.push([0.31 + 0.01 * k as f64, 0.3, 0.0]);
            normals.push([0.0, 0.0, 1.0]);
        }
        let cloud = crate::geometry::CloudInput {
            center_of_mass: Some([0.02, 0.0, -0.1]),
            ..cloud_input(points, Some(normals))
        };
        let s = sampled(&cloud, Sampling::Spacing(0.006));
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        assert_eq!(c.len(), 15, "the row is one point");
        let set = pair(&s, [0.0, 0.0, 0.0], [0.04, 0.0, 0.0]);
        assert!(hand.reachable(&s, &set));
        let first = hand.approaches_3d(c, set[0], set[1], true);
        assert!((first[0].1 + Vec3::Z).length() < 1e-9, "{:?}", first[0].1);
        let poses = hand.configurations(&s, &set);
        assert!(!poses.is_empty());
        assert!(
            poses.iter().all(|p| p.joints["approach"].abs() > 1e-6),
            "{:?}",
            poses
                .iter()
                .map(|p| p.joints["approach"])
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn a_contact_low_above_the_table_is_held_near_the_fingertips() {
        // A 20 mm wide block on a table, its sides pinched 8 mm up: with the pads' centres at
        // the contacts the fingertips (half a pad, 10.5 mm, beyond them) would reach under
        // the table whatever the approach; with the centres half a half pad back towards the
        // palm they stop 2.75 mm above it, coming from above.
        let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for a in 0..=20 {
            for b in 0..=15 {
                let (y, z) = (-0.02 + 0.002 * a as f64, 0.002 * b as f64);
                points.extend([[0.0, y, z], [0.02, y, z]]);
                normals.extend([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
            }
            for b in 1..10 {
                let (y, x) = (-0.02 + 0.002 * a as f64, 0.002 * b as f64);
                points.push([x, y, 0.03]);
                normals.push([0.0, 0.0, 1.0]);
            }
        }
        let s = with_normals(
            points,
            normals,
            Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
        );
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        let nearest = |q: Vec3| {
            (0..c.len())
                .min_by(|&a, &b| {
                    (c.points()[a] - q)
                        .length()
                        .total_cmp(&(c.points()[b] - q).length())
                })
                .unwrap()
        };
        let (i, j) = (
            nearest(Vec3::new(0.0, 0.0, 0.008)),
            nearest(Vec3::new(0.02, 0.0, 0.008)),
        );
        let contact_z = c.points()[i].z;
        assert!((contact_z - 0.008).abs() < 0.0015, "{contact_z}");
        let g = hand.grip_3d(c, i, j).unwrap();
        assert_eq!(g.depth, 0.0);
        assert_eq!(
            hand.free_approaches(c, &g, false, c.cells()),
            0,
            "no approach at the contacts"
        );
        let set = if i < j { [i, j] } else { [j, i] };
        assert!(hand.reachable(&s, &set));
        let configurations = hand.configurations(&s, &set);
        assert!(!configurations.is_empty());
        let back = DEPTHS[1].abs() * ParallelJawParams::FRANKA.finger_width / 2.0;
        for conf in &configurations {
            // Between the pads' centres: above the contacts by that much, from above.
            let z = conf.pose.position[2];
            assert!((z - (contact_z + back)).abs() < 1e-3, "{z} {contact_z}");
        }
    }
}

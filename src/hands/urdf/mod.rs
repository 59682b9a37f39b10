//! `urdf`: a hand registered at run time from its URDF description.
//!
//! The parameters name the palm link and, per finger, its fingertip link with the contact
//! point and the pad's outward normal in that link's frame. The kinematic chain of each
//! finger runs from the palm to its fingertip; fixed joints are folded into the next
//! movable joint's origin; a mimic joint follows its master (`value = multiplier · master +
//! offset`, a missing multiplier meaning 1 and a missing offset 0), so that only the
//! independent joints are unknowns.
//!
//! Inverse kinematics per contact set is numeric: damped least squares over the palm's pose
//! (6 DoF, the arm places it) and the independent joints, clamped to their limits, from
//! several seeds. A seed takes joint values (every independent joint at one share of its
//! range) and the palm pose that best fits the fingers' contact points to the contacts
//! (Kabsch, and for two fingers each of a few turns about the line between them). The
//! residual is each contact point's distance to its contact, with the pad's normal turned
//! to face the surface (within [`PAD_CONE`]); a solution counts when every distance is
//! within the IK tolerance (2 mm by default). Distinct solutions are the configurations.
//! `reachable` first prunes by the hand's span (the widest opening between two fingers,
//! computed once from the joint ranges) and stops at the first solution.
//!
//! Mimic joints' own limits are not enforced: they follow the master, and real files give
//! mimics ranges their master's motion leaves (the Robotiq 2F-85's inner fingers).

mod ik;
mod kinematics;
mod model;

use crate::geometry::Surface;
use crate::hands::{Configuration, Dims, Hand, HandError, HandParams, JointInfo, JointKind, Pose};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Largest angle between a pad's normal and the inward surface normal at its contact.
pub const PAD_CONE: f64 = 45.0 * std::f64::consts::PI / 180.0;
/// IK tolerance when the parameters give none, metres.
pub const DEFAULT_IK_TOLERANCE: f64 = 0.002;
/// Largest URDF text accepted, bytes.
pub const MAX_URDF_BYTES: usize = 1 << 20;
/// Most links (and joints) a description may have.
pub const MAX_LINKS: usize = 1000;
/// Deepest element nesting a description may have. URDF itself nests six deep
/// (`robot/link/collision/geometry/mesh`); the parser recurses once per level, so a bound
/// checked before it runs keeps a hostile document from overflowing the thread's stack.
pub const MAX_XML_DEPTH: usize = 32;
/// Most independent joints (the IK's unknowns besides the palm pose) a hand may have.
pub const MAX_INDEPENDENT_JOINTS: usize = 32;
/// Most movable joints on one finger's chain.
pub const MAX_CHAIN_JOINTS: usize = 16;
/// Largest |limit| of a revolute (radians) or prismatic (metres) joint on a chain, and
/// largest |multiplier| and |offset| of a mimic.
pub const MAX_LIMIT: f64 = 100.0;

/// One finger as the parameters give it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// The link the contact point is fixed to.
    pub tip_link: String,
    /// The contact point in that link's frame, m.
    #[schema(min_items = 3, max_items = 3)]
    pub contact: [f64; 3],
    /// The pad's outward normal at the contact, in that link's frame (any length but 0).
    #[schema(min_items = 3, max_items = 3)]
    pub normal: [f64; 3],
}

/// The plugin's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct UrdfParams {
    /// The URDF document (XML), at most 1 MiB.
    pub urdf: String,
    /// The link whose pose the arm sets (the configuration's pose is this link's).
    pub palm_link: String,
    /// Per finger, in the order of a grasp's contacts: its fingertip link, the contact point
    /// and the pad's outward normal in that link's frame.
    #[schema(inline, min_items = 1, max_items = 5)]
    pub fingers: Vec<FingerSpec>,
    /// Step 4: a factor ≥ 0 on each named joint's weight (others 1).
    #[serde(default)]
    #[schema(schema_with = joint_weights_schema)]
    pub joint_weights: BTreeMap<String, f64>,
    /// A contact counts as reached within this distance, m.
    #[serde(default = "default_tolerance")]
    #[schema(default = default_tolerance, exclusive_minimum = 0.0, maximum = 0.05)]
    pub ik_tolerance: f64,
    /// 3d: clouds (the default); 2d: contours in the plane z = 0 with the palm above it.
    #[serde(default = "default_dims")]
    #[schema(inline, default = default_dims)]
    pub dims: Dims,
}

/// `joint_weights`: numbers ≥ 0 by joint name.
fn joint_weights_schema() -> utoipa::openapi::Object {
    use utoipa::openapi::{ObjectBuilder, Type};
    ObjectBuilder::new()
        .schema_type(Type::Object)
        .additional_properties(Some(
            ObjectBuilder::new()
                .schema_type(Type::Number)
                .minimum(Some(0.0)),
        ))
        .description(Some(
            "Step 4: a factor ≥ 0 on each named joint's weight (others 1).",
        ))
        .build()
}

fn default_tolerance() -> f64 {
    DEFAULT_IK_TOLERANCE
}

fn default_dims() -> Dims {
    Dims::Three
}

/// How a movable joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// About its axis, within limits.
    Revolute,
    /// About its axis, without limits.
    Continuous,
    /// Along its axis.
    Prismatic,
}

/// Where a movable joint's value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Source {
    /// An unknown of the IK: independent joint `index`.
    Independent {
        /// Index among the independent joints.
        index: usize,
    },
    /// `multiplier · independent[index] + offset`.
    Mimic {
        /// Index among the independent joints of the (ultimate) master.
        index: usize,
        /// Multiplier.
        multiplier: f64,
        /// Offset.
        offset: f64,
    },
}

/// A movable joint on some finger's chain, as parsed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointModel {
    /// Its name in the URDF.
    pub name: String,
    /// How it moves.
    pub motion: Motion,
    /// `[lower, upper]` (±∞ for a continuous joint).
    #[serde(serialize_with = "limits_json")]
    pub limits: [f64; 2],
    /// The master it mimics, if any.
    pub mimics: Option<String>,
    /// Where its value comes from.
    pub source: Source,
    /// Unit axis in the joint's frame.
    #[serde(skip)]
    axis: Vector3<f64>,
    /// Distance to the nearest fingertip contact at the zero (mid-range) pose.
    pub distance_to_fingertip: f64,
}

fn limits_json<S: serde::Serializer>(l: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
    let v: Vec<Option<f64>> = l.iter().map(|x| x.is_finite().then_some(*x)).collect();
    v.serialize(s)
}

/// A finger's chain: fixed transforms folded between its movable joints.
#[derive(Debug, Clone)]
struct Chain {
    /// `(origin before the joint, joint index)` from the palm outwards.
    steps: Vec<(Isometry3<f64>, usize)>,
    /// From the last movable joint's frame to the tip link's frame.
    tail: Isometry3<f64>,
    contact: Point3<f64>,
    normal: Vector3<f64>,
}

/// A hand built from a URDF.
#[derive(Debug, Clone)]
pub struct UrdfHand {
    params: UrdfParams,
    robot_name: String,
    joints: Vec<JointModel>,
    /// Independent joints: index into `joints`.
    independent: Vec<usize>,
    chains: Vec<Chain>,
    /// Over the joint ranges, the least and the most of the widest distance between two
    /// fingers' contact points (for two fingers: the closed and the open gripper).
    opening: [f64; 2],
    span: f64,
    /// Collision shapes of the palm and of the links on the fingers' chains.
    bodies: Vec<crate::hands::urdf_collision::Body>,
    /// Links whose collision geometry is a mesh (not checked: its file is not here).
    unchecked: Vec<String>,
}

fn bad(field: impl Into<String>, reason: impl Into<String>) -> HandError {
    HandError::InvalidParam {
        field: field.into(),
        reason: reason.into(),
    }
}

pub(super) fn pose(o: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = o.xyz.0;
    let [r, p, yaw] = o.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

impl UrdfHand {
    /// The collision bodies (their links, poses in the palm frame and shapes) for the
    /// named joint values (independent joints not named at 0): what the planner keeps out
    /// of the cloud, for tests and clients that draw the hand.
    pub fn collision_bodies(
        &self,
        joints: &BTreeMap<String, f64>,
    ) -> Vec<(String, Isometry3<f64>, crate::hands::urdf_collision::Shape)> {
        let q = self.named(joints);
        let palm = Isometry3::identity();
        self.body_poses(&palm, &self.chain_frames(&palm, &q))
            .into_iter()
            .map(|(b, pose)| (b.link.clone(), pose, b.shape))
            .collect()
    }

    /// Every movable joint's value by name.
    pub fn joint_values(&self, q: &[f64]) -> BTreeMap<String, f64> {
        (0..self.joints.len())
            .map(|j| (self.joints[j].name.clone(), self.value(j, q)))
            .collect()
    }

    /// Finger `f`'s contact point in the palm frame for the named joint values (those not
    /// named at 0): forward kinematics, for tests and clients.
    pub fn contact_point(&self, f: usize, joints: &BTreeMap<String, f64>) -> [f64; 3] {
        let q = self.named(joints);
        let (p, _) = self.finger_frame(f, &q, &Isometry3::identity());
        [p.x, p.y, p.z]
    }

    /// Forward kinematics of finger `f`'s tip link in the palm frame for the named joint
    /// values (independent joints not named at 0): its origin and its rotation matrix, row
    /// by row.
    pub fn tip_pose(&self, f: usize, joints: &BTreeMap<String, f64>) -> ([f64; 3], [[f64; 3]; 3]) {
        let q = self.named(joints);
        let chain = &self.chains[f];
        let mut t = Isometry3::identity();
        for &(origin, j) in &chain.steps {
            t = t * origin * self.motion(j, &q);
        }
        t *= chain.tail;
        let m = t.rotation.to_rotation_matrix();
        let r = m.matrix();
        let o = t.translation.vector;
        (
            [o.x, o.y, o.z],
            [
                [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
            ],
        )
    }

    /// The parsed joints.
    pub fn joint_models(&self) -> &[JointModel] {
        &self.joints
    }

    /// Names of the independent joints (the IK's unknowns besides the palm pose).
    pub fn independent_joints(&self) -> Vec<&str> {
        self.independent
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// Over the joint ranges, the least and the most of the widest distance between two
    /// fingers' contact points, metres (for two fingers: closed and open).
    pub fn opening(&self) -> [f64; 2] {
        self.opening
    }
}

impl Hand for UrdfHand {
    fn plugin(&self) -> &'static str {
        "urdf"
    }

    fn fingers(&self) -> usize {
        self.chains.len()
    }

    /// A two-finger description is a gripper (the Franka hand's, a Robotiq's): its pads
    /// hold as a parallel jaw's do.
    fn needs_force_closure(&self) -> bool {
        self.chains.len() > 2
    }

    fn dims(&self) -> Dims {
        self.params.dims
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).unwrap_or_default()
    }

    fn span(&self) -> f64 {
        self.span
    }

    /// Only when every link with collision geometry is checked: a hand with a mesh (or
    /// geometry below a joint that is not followed), or with no geometry, refuses supports and
    /// keep-out boxes rather than cross them unseen.
    fn avoids_obstacles(&self) -> bool {
        !self.bodies.is_empty() && self.unchecked.is_empty()
    }

    fn contact_patch_radius(&self) -> f64 {
        0.005
    }

    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool {
        !self.solutions(surface, contacts, true).is_empty()
    }

    fn candidate_budget(&self) -> f64 {
        // A numeric IK with its collision test costs 0.3 to 3 ms a set (`cargo bench
        // --bench urdf`).
        2_000.0
    }

    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration> {
        self.solutions(surface, contacts, false)
            .into_iter()
            .map(|(palm, q)| {
                let t = palm.translation.vector;
                let r = palm.rotation;
                // In 2D too: the palm is above the plane, its pose is 3D.
                Configuration {
                    pose: Pose {
                        position: vec![t.x, t.y, t.z],
                        rotation: vec![r.w, r.i, r.j, r.k],
                    },
                    joints: self.joint_values(&q),
                }
            })
            .collect()
    }

    fn joints(&self) -> Vec<JointInfo> {
        self.joints
            .iter()
            .map(|j| JointInfo {
                name: j.name.clone(),
                kind: match j.motion {
                    Motion::Prismatic => JointKind::Prismatic,
                    _ => JointKind::Revolute,
                },
                distance_to_fingertip: j.distance_to_fingertip,
            })
            .collect()
    }

    fn joint_weight(&self, joint: &str) -> f64 {
        self.params.joint_weights.get(joint).copied().unwrap_or(1.0)
    }

    fn describe(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({
            "robot": self.robot_name,
            "palm_link": self.params.palm_link,
            "fingers": self.params.fingers.iter().zip(&self.chains).map(|(f, c)| serde_json::json!({
                "tip_link": f.tip_link,
                "joints": c.steps.iter().map(|&(_, j)| self.joints[j].name.clone()).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "joints": self.joints,
            "independent_joints": self.independent_joints(),
            "opening": {"min": self.opening[0], "max": self.opening[1]},
            "span": self.span,
            "ik_tolerance": self.params.ik_tolerance,
            "collision_bodies": self.bodies.len(),
            "unchecked_links": self.unchecked,
        }))
    }
}

/// The `urdf` plugin.
pub type UrdfPlugin = super::Plugin<UrdfParams>;

impl HandParams for UrdfParams {
    const NAME: &'static str = "urdf";
    const DESCRIPTION: &'static str = "Any hand described by a URDF: chains from a palm link to fingertip links, numeric IK over the palm pose and the joints (mimic joints followed)";
    const DIMS: &'static [Dims] = &[Dims::Three, Dims::Two];
    const FINGERS: usize = 2;
    const FINGER_RANGE: [usize; 2] = [1, 5];

    fn build(self) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(UrdfHand::new(self)?))
    }
}

//! Hand kinematics plugins: the trait, the registry, the built-ins.
//!
//! A [`HandPlugin`] is a kind of hand (`parallel_jaw`, `urdf`, …); [`HandPlugin::build`]
//! validates parameters and returns a [`Hand`], the hand model examples and models belong to.
//! Each built-in is a [`HandParams`] struct and a [`Hand`], made a plugin by [`Plugin`]
//! (`docs/plugins.md`).

pub mod parallel_jaw;
pub mod planar_fingers;
pub mod plugin;
pub mod scara;
pub mod three_finger;
pub mod urdf;
pub mod urdf_collision;

use crate::geometry::{GeometryError, ObjectRef, Surface};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

pub use parallel_jaw::{ParallelJaw, ParallelJawParams, ParallelJawPlugin};
pub use planar_fingers::{PlanarFingers, PlanarFingersParams, PlanarFingersPlugin};
pub use plugin::{HandParams, Plugin};
pub use scara::{Scara, ScaraParams, ScaraPlugin};
pub use three_finger::{ThreeFinger, ThreeFingerParams, ThreeFingerPlugin};
pub use urdf::{UrdfHand, UrdfParams, UrdfPlugin};

/// Dimensions a plugin works in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
pub enum Dims {
    /// 2D contours.
    #[serde(rename = "2d")]
    Two,
    /// 3D point clouds.
    #[serde(rename = "3d")]
    Three,
}

/// Why a hand cannot be built or used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HandError {
    /// No plugin of that name is registered.
    #[error("unknown plugin '{name}' (known: {known})")]
    UnknownPlugin {
        /// The name asked for.
        name: String,
        /// The registered names, comma-separated.
        known: String,
    },
    /// A parameter is missing, of the wrong type or out of range.
    #[error("params.{field}: {reason}")]
    InvalidParam {
        /// The parameter's name (or path inside the params object).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotates; values in radians, compared modulo 2π.
    Revolute,
    /// Slides; values in metres.
    Prismatic,
}

/// A joint of a hand (or of the arm it is on), for step 4's weighted nearest neighbour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointInfo {
    /// Name used in configurations and in example joint values.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Distance from the joint to the fingertip in metres: nearer joints weigh more.
    pub distance_to_fingertip: f64,
}

/// Where the hand (palm / grasp frame) is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// 2D: `[x, y]`; 3D (and a 2D `urdf` hand, whose palm is above the plane): `[x, y, z]`,
    /// metres.
    pub position: Vec<f64>,
    /// 2D: `[θ]`, the closing direction in radians; 3D (and a 2D `urdf` hand): a unit
    /// quaternion `[w, x, y, z]`.
    pub rotation: Vec<f64>,
}

/// One way the hand can reach a contact set: a pose and joint values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    /// Pose of the grasp frame.
    pub pose: Pose,
    /// Joint values by name.
    pub joints: BTreeMap<String, f64>,
}

/// A hand model: a plugin with validated parameters.
pub trait Hand: Send + Sync + std::fmt::Debug {
    /// Name of the plugin that built it.
    fn plugin(&self) -> &'static str;
    /// Number of fingers n (contacts per grasp).
    fn fingers(&self) -> usize;
    /// Dimensions it works in.
    fn dims(&self) -> Dims;
    /// The validated parameters, defaults filled in.
    fn params(&self) -> serde_json::Value;
    /// Largest distance between two contacts the hand can reach: a cheap prune before
    /// [`Hand::reachable`].
    fn span(&self) -> f64;
    /// Radius of a finger's contact patch along the surface (training labels points within it).
    fn contact_patch_radius(&self) -> f64;
    /// Whether the hand can put its fingers on these surface points. Called C(z′, n) times:
    /// must be fast.
    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool;
    /// Most candidate sets step 1 should leave for step 2, as the cost of
    /// [`Hand::reachable`] allows: beyond it the strict step 1 keeps only its most probable
    /// points, and the relaxed step 1 keeps at most as many as leave a quarter of it.
    fn candidate_budget(&self) -> f64 {
        200_000.0
    }
    /// Most candidate sets the relaxed pass's last resort (points spread over the whole
    /// object, when nothing else found a grasp) may leave for step 2: a quarter of
    /// [`Hand::candidate_budget`] unless the hand rejects most sets cheaply.
    fn last_resort_budget(&self) -> f64 {
        self.candidate_budget() / 4.0
    }
    /// Every configuration (IK solution) that reaches the contacts; empty if none.
    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration>;
    /// The joints configurations set, with their distance to the fingertip.
    fn joints(&self) -> Vec<JointInfo>;
    /// 3D: whether its grasps keep clear of a cloud's support plane and keep-out boxes; a
    /// hand that does not refuses clouds that carry them (422) rather than ignore them.
    fn avoids_obstacles(&self) -> bool {
        false
    }
    /// Whether a grasp of this hand holds only in force closure, so that when the strict
    /// pass's best grasps are not, the planner looks past the learned point filter (the
    /// relaxed pass, `stages.relaxed_for_closure`). True for fingertips, whose small patches
    /// hold by the contacts' friction cones (and URDF hands of three fingers or more); false
    /// for flat parallel jaws (and two-finger URDF grippers), whose pads hold by
    /// their patches' friction where point contacts would not, and whose operators' choices
    /// the filter keeps.
    fn needs_force_closure(&self) -> bool {
        true
    }
    /// The hand's own factor on a joint's weight in step 4 (its parameters' `joint_weights`;
    /// 1 by default), on top of a request's.
    fn joint_weight(&self, _joint: &str) -> f64 {
        1.0
    }
    /// What the plugin made of its parameters, for `GET /v1/hands/{name}` (a URDF hand:
    /// its fingers, joints with limits, opening range); `None` when the parameters say it all.
    fn describe(&self) -> Option<serde_json::Value> {
        None
    }
}

/// A kind of hand, registered by name.
pub trait HandPlugin: Send + Sync {
    /// Registry name, e.g. `parallel_jaw`.
    fn name(&self) -> &'static str;
    /// One line on what it models.
    fn description(&self) -> &'static str;
    /// Dimensions it supports.
    fn dims(&self) -> Vec<Dims>;
    /// Finger count of a hand built with the default parameters.
    fn fingers(&self) -> usize;
    /// Fewest and most fingers the hands it builds can have.
    fn finger_range(&self) -> [usize; 2] {
        [self.fingers(); 2]
    }
    /// JSON Schema of its parameters.
    fn params_schema(&self) -> serde_json::Value;
    /// Validates `params` and builds a hand.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    fn build(&self, params: &serde_json::Value) -> Result<Arc<dyn Hand>, HandError>;
}

/// Plugins by name; `Default` registers the built-ins.
#[derive(Clone)]
pub struct Registry {
    plugins: HashMap<&'static str, Arc<dyn HandPlugin>>,
}

impl Default for Registry {
    fn default() -> Self {
        let mut r = Self::empty();
        r.register(Arc::new(ParallelJawPlugin::new()));
        r.register(Arc::new(ScaraPlugin::new()));
        r.register(Arc::new(PlanarFingersPlugin::new()));
        r.register(Arc::new(ThreeFingerPlugin::new()));
        r.register(Arc::new(UrdfPlugin::new()));
        r
    }
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("plugins", &self.names())
            .finish()
    }
}

impl Registry {
    /// A registry with no plugins.
    pub fn empty() -> Self {
        Self {
            plugins: HashMap::new(),
        }
    }

    /// Adds (or replaces) a plugin under its name.
    pub fn register(&mut self, plugin: Arc<dyn HandPlugin>) {
        self.plugins.insert(plugin.name(), plugin);
    }

    /// The plugin called `name`.
    pub fn get(&self, name: &str) -> Option<Arc<dyn HandPlugin>> {
        self.plugins.get(name).cloned()
    }

    /// Registered names, sorted.
    pub fn names(&self) -> Vec<&'static str> {
        let mut v: Vec<_> = self.plugins.keys().copied().collect();
        v.sort_unstable();
        v
    }

    /// All plugins, sorted by name.
    pub fn plugins(&self) -> Vec<Arc<dyn HandPlugin>> {
        self.names()
            .into_iter()
            .filter_map(|n| self.get(n))
            .collect()
    }

    /// Builds a hand of plugin `name` from `params`.
    ///
    /// # Errors
    /// [`HandError::UnknownPlugin`], or the plugin's own validation error.
    pub fn build(
        &self,
        name: &str,
        params: &serde_json::Value,
    ) -> Result<Arc<dyn Hand>, HandError> {
        let plugin = self.get(name).ok_or_else(|| HandError::UnknownPlugin {
            name: name.to_string(),
            known: self.names().join(", "),
        })?;
        plugin.build(params)
    }
}

/// When `object` is not of the dimension `hand` plans in: an error on the field that was sent
/// (`contour` or `points`), saying what to send instead.
pub fn dims_mismatch(hand: &dyn Hand, object: ObjectRef<'_>) -> Option<GeometryError> {
    let (dims, field) = match object {
        ObjectRef::Contour(_) => (Dims::Two, "contour"),
        ObjectRef::Cloud(_) => (Dims::Three, "points"),
    };
    if let ObjectRef::Cloud(c) = object
        && dims == hand.dims()
        && !hand.avoids_obstacles()
    {
        let field = if c.support.is_some() {
            Some("support")
        } else if !c.keep_out.is_empty() {
            Some("keep_out")
        } else {
            None
        };
        if let Some(field) = field {
            return Some(GeometryError::Invalid {
                field: field.into(),
                reason: format!(
                    "the {} hand does not keep clear of supports and keep-out boxes yet: \
                     leave them out, or filter its grasps yourself",
                    hand.plugin()
                ),
            });
        }
    }
    (dims != hand.dims()).then(|| GeometryError::Invalid {
        field: field.into(),
        reason: match hand.dims() {
            Dims::Two => format!(
                "the {} hand plans on 2D contours: send object.contour",
                hand.plugin()
            ),
            Dims::Three => format!(
                "the {} hand plans on 3D point clouds: send object.points",
                hand.plugin()
            ),
        },
    })
}

/// `[w, x, y, z]` of the rotation whose columns are the given orthonormal axes.
pub(crate) fn quaternion(
    x: crate::geometry::Vec3,
    y: crate::geometry::Vec3,
    z: crate::geometry::Vec3,
) -> Vec<f64> {
    let m = nalgebra::Matrix3::new(x.x, y.x, z.x, x.y, y.y, z.y, x.z, y.z, z.z);
    let r = nalgebra::Rotation3::from_matrix_unchecked(m);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
    vec![q.w, q.i, q.j, q.k]
}

/// Whether joint value `a` is within `[lo, hi]` (to rounding).
pub(crate) fn within(a: f64, [lo, hi]: [f64; 2]) -> bool {
    a >= lo - 1e-12 && a <= hi + 1e-12
}

/// Checks joint limits `[lower, upper]`: ordered and within `±bound`.
pub(crate) fn check_limits(name: &str, [lo, hi]: [f64; 2], bound: f64) -> Result<(), HandError> {
    let bad = |reason: String| HandError::InvalidParam {
        field: name.into(),
        reason,
    };
    if lo > hi {
        return Err(bad(format!("lower {lo} is above upper {hi}")));
    }
    if lo < -bound || hi > bound {
        return Err(bad(format!(
            "[{lo}, {hi}] is outside [−{bound:.4}, {bound:.4}]"
        )));
    }
    Ok(())
}

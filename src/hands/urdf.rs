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

use super::{
    Configuration, Dims, Hand, HandError, HandPlugin, JointInfo, JointKind, Pose, schema_object,
};
use crate::geometry::Surface;
use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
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
/// Damped least-squares iterations per seed.
const IK_ITERATIONS: usize = 60;
/// Weight of a pad's normal error (radians) against a contact's distance (metres): one
/// radian counts as 2 cm.
const NORMAL_WEIGHT: f64 = 0.02;
/// Turns about the line between two fingers' contacts a two-finger seed tries.
const LINE_TURNS: usize = 4;

/// A contact the IK aims a finger at: the point and the surface's inward normal there.
type Target = (Point3<f64>, Vector3<f64>);

/// One finger as the parameters give it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    /// The link the contact point is fixed to.
    pub tip_link: String,
    /// The contact point in that link's frame, metres.
    pub contact: [f64; 3],
    /// The pad's outward normal at the contact, in that link's frame (any length but 0).
    pub normal: [f64; 3],
}

/// The plugin's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfParams {
    /// The URDF document.
    pub urdf: String,
    /// The link whose pose the arm sets (the configuration's pose is this link's).
    pub palm_link: String,
    /// The fingers, in the order of a grasp's contacts.
    pub fingers: Vec<FingerSpec>,
    /// Step 4: a factor on each named joint's weight (others 1).
    #[serde(default)]
    pub joint_weights: BTreeMap<String, f64>,
    /// A contact counts as reached within this distance, metres.
    #[serde(default = "default_tolerance")]
    pub ik_tolerance: f64,
    /// `"3d"` (clouds, default) or `"2d"` (contours in the plane z = 0, the palm above it).
    #[serde(default = "default_dims")]
    pub dims: Dims,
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
    bodies: Vec<super::urdf_collision::Body>,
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

/// Checks that `text` is well-formed XML whose root element is `<robot>`.
fn check_xml(text: &str) -> Result<(), HandError> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut root: Option<String> = None;
    let mut depth = 0usize;
    loop {
        match reader.read_event() {
            Err(e) => {
                return Err(bad(
                    "urdf",
                    format!("not XML: {e} (at byte {})", reader.error_position()),
                ));
            }
            Ok(Event::Eof) if depth > 0 => {
                return Err(bad(
                    "urdf",
                    format!("not XML: the document ends inside {depth} unclosed element(s)"),
                ));
            }
            Ok(Event::Eof) => break,
            Ok(Event::Start(e)) => {
                if depth == 0 && root.is_none() {
                    root = Some(String::from_utf8_lossy(e.name().as_ref()).into_owned());
                }
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(bad(
                        "urdf",
                        format!(
                            "elements nest more than {MAX_XML_DEPTH} deep (at byte {})",
                            reader.buffer_position()
                        ),
                    ));
                }
            }
            Ok(Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(Event::Empty(e)) => {
                if depth == 0 && root.is_none() {
                    root = Some(String::from_utf8_lossy(e.name().as_ref()).into_owned());
                }
            }
            Ok(Event::DocType(_)) => {
                // URDF needs no DTD, and the two parsers read one differently (quick-xml to
                // its closing `]>`, the one that builds urdf-rs's tree to its first `>`):
                // what hides inside would escape the depth count.
                return Err(bad(
                    "urdf",
                    format!(
                        "a <!DOCTYPE> is not accepted (at byte {})",
                        reader.buffer_position()
                    ),
                ));
            }
            Ok(Event::Text(t)) if depth == 0 => {
                if !t.iter().all(|b| b.is_ascii_whitespace()) {
                    return Err(bad("urdf", "not XML: text outside the root element"));
                }
            }
            Ok(_) => {}
        }
    }
    match root.as_deref() {
        None => Err(bad("urdf", "not XML: no element")),
        Some("robot") => Ok(()),
        Some(other) => Err(bad(
            "urdf",
            format!("not URDF: the root element is <{other}>, not <robot>"),
        )),
    }
}

/// Checks the depth of the tree urdf-rs builds, with the tokenizer that builds it
/// (RustyXML's, whose elements drop recursively): at most [`MAX_XML_DEPTH`].
fn check_tree_depth(text: &str) -> Result<(), HandError> {
    let mut parser = xml::Parser::new();
    parser.feed_str(text);
    let mut depth = 0usize;
    for event in parser {
        match event {
            Ok(xml::Event::ElementStart(_)) => {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(bad(
                        "urdf",
                        format!("elements nest more than {MAX_XML_DEPTH} deep"),
                    ));
                }
            }
            Ok(xml::Event::ElementEnd(_)) => depth = depth.saturating_sub(1),
            Ok(_) => {}
            Err(e) => return Err(bad("urdf", format!("not XML: {e}"))),
        }
    }
    Ok(())
}

impl UrdfHand {
    /// Parses and checks the description and builds the hand.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter, and inside the URDF the link or
    /// joint (`urdf.joints.finger_joint.limit`, `fingers[1].tip_link`).
    pub fn new(params: UrdfParams) -> Result<Self, HandError> {
        if params.urdf.len() > MAX_URDF_BYTES {
            return Err(bad(
                "urdf",
                format!(
                    "{} bytes is more than the {MAX_URDF_BYTES} accepted",
                    params.urdf.len()
                ),
            ));
        }
        if !(params.ik_tolerance.is_finite()
            && params.ik_tolerance > 0.0
            && params.ik_tolerance <= 0.05)
        {
            return Err(bad(
                "ik_tolerance",
                format!("must be in (0, 0.05] m, got {}", params.ik_tolerance),
            ));
        }
        if params.fingers.is_empty() || params.fingers.len() > 5 {
            return Err(bad(
                "fingers",
                format!("give 1 to 5 fingers, got {}", params.fingers.len()),
            ));
        }
        for (name, w) in &params.joint_weights {
            if !(w.is_finite() && *w >= 0.0) {
                return Err(bad(
                    format!("joint_weights.{name}"),
                    format!("must be a finite number ≥ 0, got {w}"),
                ));
            }
        }
        check_xml(&params.urdf)?;
        check_tree_depth(&params.urdf)?;
        let robot = urdf_rs::read_from_string(&params.urdf)
            .map_err(|e| bad("urdf", format!("not URDF: {e}")))?;
        if robot.links.len() > MAX_LINKS || robot.joints.len() > MAX_LINKS {
            return Err(bad(
                "urdf",
                format!(
                    "{} links and {} joints: at most {MAX_LINKS} of each",
                    robot.links.len(),
                    robot.joints.len()
                ),
            ));
        }
        let links: HashMap<&str, usize> = robot
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        if links.len() < robot.links.len() {
            let mut seen = std::collections::HashSet::new();
            let dup = robot
                .links
                .iter()
                .find(|l| !seen.insert(l.name.as_str()))
                .map(|l| l.name.clone())
                .unwrap_or_default();
            return Err(bad(format!("urdf.links.{dup}"), "two links have this name"));
        }
        // Each link's parent joint; joints name declared links.
        let mut parent_joint: HashMap<&str, usize> = HashMap::new();
        let mut joint_names = std::collections::HashSet::new();
        for (k, j) in robot.joints.iter().enumerate() {
            let field = format!("urdf.joints.{}", j.name);
            if !joint_names.insert(j.name.as_str()) {
                return Err(bad(field, "two joints have this name"));
            }
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains_key(link.as_str()) {
                    return Err(bad(
                        format!("{field}.{role}"),
                        format!("link '{link}' is not declared"),
                    ));
                }
            }
            if let Some(&other) = parent_joint.get(j.child.link.as_str()) {
                return Err(bad(
                    format!("{field}.child"),
                    format!(
                        "link '{}' is already the child of joint '{}': a URDF is a tree",
                        j.child.link, robot.joints[other].name
                    ),
                ));
            }
            parent_joint.insert(j.child.link.as_str(), k);
            if matches!(
                j.joint_type,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
            ) {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                if lo.is_nan() || hi.is_nan() {
                    return Err(bad(format!("{field}.limit"), "a limit is not a number"));
                }
                if lo > hi {
                    return Err(bad(
                        format!("{field}.limit"),
                        format!("lower {lo} is above upper {hi}"),
                    ));
                }
            }
        }
        // A cycle: following parents from some link never reaches a root.
        for l in &robot.links {
            let mut at = l.name.as_str();
            let mut steps = 0;
            while let Some(&k) = parent_joint.get(at) {
                at = robot.joints[k].parent.link.as_str();
                steps += 1;
                if steps > robot.joints.len() {
                    return Err(bad(
                        format!("urdf.links.{}", l.name),
                        "its chain of parents is a cycle",
                    ));
                }
            }
        }
        if !links.contains_key(params.palm_link.as_str()) {
            return Err(bad(
                "palm_link",
                format!("link '{}' is not in the URDF", params.palm_link),
            ));
        }
        // Movable joints on the chains, in first-seen order.
        let mut joints: Vec<JointModel> = Vec::new();
        let mut index_of: HashMap<usize, usize> = HashMap::new();
        let mut raw_chains: Vec<Vec<usize>> = Vec::new();
        for (f, finger) in params.fingers.iter().enumerate() {
            let field = format!("fingers[{f}]");
            if !links.contains_key(finger.tip_link.as_str()) {
                return Err(bad(
                    format!("{field}.tip_link"),
                    format!("link '{}' is not in the URDF", finger.tip_link),
                ));
            }
            for (name, v) in [("contact", finger.contact), ("normal", finger.normal)] {
                if !v.iter().all(|x| x.is_finite() && x.abs() <= 10.0) {
                    return Err(bad(
                        format!("{field}.{name}"),
                        "must be three finite numbers within ±10",
                    ));
                }
            }
            if Vector3::from(finger.normal).norm() < 1e-9 {
                return Err(bad(
                    format!("{field}.normal"),
                    "a zero vector has no direction",
                ));
            }
            // From the tip up to the palm.
            let mut path = Vec::new();
            let mut at = finger.tip_link.as_str();
            while at != params.palm_link {
                let Some(&k) = parent_joint.get(at) else {
                    return Err(bad(
                        format!("{field}.tip_link"),
                        format!(
                            "link '{}' does not hang from the palm link '{}' (its chain ends at \
                             '{at}')",
                            finger.tip_link, params.palm_link
                        ),
                    ));
                };
                path.push(k);
                at = robot.joints[k].parent.link.as_str();
            }
            path.reverse();
            for &k in &path {
                let j = &robot.joints[k];
                let jf = format!("urdf.joints.{}", j.name);
                if matches!(
                    j.joint_type,
                    urdf_rs::JointType::Floating
                        | urdf_rs::JointType::Planar
                        | urdf_rs::JointType::Spherical
                ) {
                    return Err(bad(
                        jf,
                        format!(
                            "{:?} joints are not supported on a finger's chain (revolute, \
                             continuous, prismatic, fixed)",
                            j.joint_type
                        ),
                    ));
                }
                for v in j.origin.xyz.0.iter().chain(j.origin.rpy.0.iter()) {
                    if !(v.is_finite() && v.abs() <= MAX_LIMIT) {
                        return Err(bad(
                            format!("{jf}.origin"),
                            format!("must be finite numbers within ±{MAX_LIMIT}"),
                        ));
                    }
                }
                if j.joint_type == urdf_rs::JointType::Fixed {
                    continue;
                }
                let a = Vector3::from(j.axis.xyz.0);
                if !(a.iter().all(|v| v.is_finite()) && a.norm() > 1e-9) {
                    return Err(bad(format!("{jf}.axis"), "the axis has no direction"));
                }
                if j.joint_type != urdf_rs::JointType::Continuous {
                    let (lo, hi) = (j.limit.lower, j.limit.upper);
                    if !(lo.is_finite()
                        && hi.is_finite()
                        && lo.abs() <= MAX_LIMIT
                        && hi.abs() <= MAX_LIMIT)
                    {
                        return Err(bad(
                            format!("{jf}.limit"),
                            format!(
                                "a revolute or prismatic joint needs finite limits within \
                                 ±{MAX_LIMIT}, got [{lo}, {hi}]"
                            ),
                        ));
                    }
                }
            }
            let movable = path
                .iter()
                .filter(|&&k| robot.joints[k].joint_type != urdf_rs::JointType::Fixed)
                .count();
            if movable > MAX_CHAIN_JOINTS {
                return Err(bad(
                    format!("{field}.tip_link"),
                    format!("{movable} movable joints on its chain: at most {MAX_CHAIN_JOINTS}"),
                ));
            }
            if !path
                .iter()
                .any(|&k| robot.joints[k].joint_type != urdf_rs::JointType::Fixed)
            {
                return Err(bad(
                    format!("{field}.tip_link"),
                    format!(
                        "no movable joint between the palm link '{}' and '{}'",
                        params.palm_link, finger.tip_link
                    ),
                ));
            }
            raw_chains.push(path);
        }
        // Joint models; mimic masters resolved to independent joints.
        let by_name: HashMap<&str, usize> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| (j.name.as_str(), k))
            .collect();
        let mut independent: Vec<usize> = Vec::new();
        let mut independent_of: HashMap<usize, usize> = HashMap::new();
        for path in &raw_chains {
            for &k in path {
                let j = &robot.joints[k];
                if j.joint_type == urdf_rs::JointType::Fixed || index_of.contains_key(&k) {
                    continue;
                }
                // Follow the mimic chain to its end.
                let (mut master, mut mult, mut off) = (k, 1.0, 0.0);
                let mut hops = 0;
                while let Some(m) = &robot.joints[master].mimic {
                    let at = master;
                    let field = || format!("urdf.joints.{}.mimic", robot.joints[at].name);
                    let Some(&next) = by_name.get(m.joint.as_str()) else {
                        return Err(bad(field(), format!("joint '{}' is not declared", m.joint)));
                    };
                    if robot.joints[next].joint_type == urdf_rs::JointType::Fixed {
                        return Err(bad(field(), format!("joint '{}' is fixed", m.joint)));
                    }
                    let (a, b) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                    if !(a.is_finite()
                        && b.is_finite()
                        && a.abs() <= MAX_LIMIT
                        && b.abs() <= MAX_LIMIT)
                    {
                        return Err(bad(
                            field(),
                            format!("multiplier and offset must be finite, within ±{MAX_LIMIT}"),
                        ));
                    }
                    // value(master) = a · value(next) + b
                    off += mult * b;
                    mult *= a;
                    master = next;
                    hops += 1;
                    if hops > robot.joints.len() {
                        return Err(bad(
                            field(),
                            "mimic joints that mimic each other in a cycle",
                        ));
                    }
                }
                let ind = *independent_of.entry(master).or_insert_with(|| {
                    independent.push(master);
                    independent.len() - 1
                });
                let source = if master == k {
                    Source::Independent { index: ind }
                } else {
                    Source::Mimic {
                        index: ind,
                        multiplier: mult,
                        offset: off,
                    }
                };
                index_of.insert(k, joints.len());
                joints.push(joint_model(
                    j,
                    source,
                    (master != k).then(|| robot.joints[master].name.clone()),
                ));
            }
        }
        if independent.len() > MAX_INDEPENDENT_JOINTS {
            return Err(bad(
                "fingers",
                format!(
                    "the fingers' chains have {} independent joints: at most {MAX_INDEPENDENT_JOINTS}",
                    independent.len()
                ),
            ));
        }
        for &k in &independent {
            let j = &robot.joints[k];
            let (lo, hi) = (j.limit.lower, j.limit.upper);
            if j.joint_type != urdf_rs::JointType::Continuous
                && !(lo.is_finite()
                    && hi.is_finite()
                    && lo.abs() <= MAX_LIMIT
                    && hi.abs() <= MAX_LIMIT)
            {
                return Err(bad(
                    format!("urdf.joints.{}.limit", j.name),
                    format!("a joint others mimic needs finite limits within ±{MAX_LIMIT}"),
                ));
            }
            if Vector3::from(j.axis.xyz.0).norm() <= 1e-9 {
                return Err(bad(
                    format!("urdf.joints.{}.axis", j.name),
                    "the axis has no direction",
                ));
            }
        }
        // An independent master off every chain (a mimic's master elsewhere in the tree)
        // still needs its limits: they bound the unknown.
        let mut independent_models: Vec<usize> = Vec::new();
        for (ind, &k) in independent.iter().enumerate() {
            let model = match index_of.get(&k) {
                Some(&m) => m,
                None => {
                    let j = &robot.joints[k];
                    index_of.insert(k, joints.len());
                    joints.push(joint_model(j, Source::Independent { index: ind }, None));
                    joints.len() - 1
                }
            };
            independent_models.push(model);
        }
        // Each movable joint on a chain: the chain and step whose frame follows it.
        let mut step_of: HashMap<usize, (usize, usize)> = HashMap::new();
        for (f, path) in raw_chains.iter().enumerate() {
            let movable = path
                .iter()
                .filter(|&&k| robot.joints[k].joint_type != urdf_rs::JointType::Fixed);
            for (s, &k) in movable.enumerate() {
                step_of.entry(k).or_insert((f, s));
            }
        }
        let (bodies, unchecked) =
            super::urdf_collision::bodies(&robot, &params.palm_link, &step_of)?;
        let chains = raw_chains
            .iter()
            .zip(&params.fingers)
            .map(|(path, finger)| {
                let mut steps = Vec::new();
                let mut pending = Isometry3::identity();
                for &k in path {
                    let j = &robot.joints[k];
                    pending *= pose(&j.origin);
                    if j.joint_type != urdf_rs::JointType::Fixed {
                        steps.push((pending, index_of[&k]));
                        pending = Isometry3::identity();
                    }
                }
                Chain {
                    steps,
                    tail: pending,
                    contact: Point3::from(finger.contact),
                    normal: Vector3::from(finger.normal).normalize(),
                }
            })
            .collect();
        let mut hand = Self {
            params,
            robot_name: robot.name.clone(),
            joints,
            independent: independent_models,
            chains,
            opening: [0.0, 0.0],
            span: 0.0,
            bodies,
            unchecked,
        };
        if let Some(name) = hand
            .params
            .joint_weights
            .keys()
            .find(|n| !hand.joints.iter().any(|j| &j.name == *n))
        {
            return Err(bad(
                format!("joint_weights.{name}"),
                "no movable joint of that name on a finger's chain",
            ));
        }
        hand.measure();
        if !(hand.opening[1].is_finite() && hand.opening[1] > 0.0) {
            return Err(bad(
                "fingers",
                format!(
                    "the fingers' contact points never move apart (widest {} m): check the \
                     tip links and contacts",
                    hand.opening[1]
                ),
            ));
        }
        Ok(hand)
    }

    /// The opening range, the span and each joint's distance to the fingertip, from the
    /// joint ranges: every independent joint at 9 shares of its range together, then 2,000
    /// seeded random joint vectors.
    fn measure(&mut self) {
        let dofs = self.independent.len();
        let mut rng = crate::rng::SplitMix64::new(0x6f70_656e);
        let mut samples: Vec<Vec<f64>> = (0..=8).map(|k| vec![k as f64 / 8.0; dofs]).collect();
        for _ in 0..2000 {
            samples.push((0..dofs).map(|_| rng.next_f64()).collect());
        }
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for shares in &samples {
            let q = self.at_shares(shares);
            let tips: Vec<Point3<f64>> = (0..self.chains.len())
                .map(|f| self.finger_frame(f, &q, &Isometry3::identity()).0)
                .collect();
            let mut widest = 0.0f64;
            for a in 0..tips.len() {
                for b in a + 1..tips.len() {
                    widest = widest.max((tips[a] - tips[b]).norm());
                }
            }
            lo = lo.min(widest);
            hi = hi.max(widest);
        }
        self.opening = [if lo.is_finite() { lo } else { 0.0 }, hi];
        self.span = hi + 2.0 * self.params.ik_tolerance;
        // Distance of each joint to its finger's contact at the mid pose.
        let q = self.at_shares(&vec![0.5; dofs]);
        let mut dist = vec![f64::INFINITY; self.joints.len()];
        for f in 0..self.chains.len() {
            let (tip, _) = self.finger_frame(f, &q, &Isometry3::identity());
            let mut t = Isometry3::identity();
            for &(origin, j) in &self.chains[f].steps {
                t *= origin;
                let at = t.translation.vector;
                dist[j] = dist[j].min((tip.coords - at).norm());
                t *= self.motion(j, &q);
            }
        }
        for (j, d) in self.joints.iter_mut().zip(dist) {
            j.distance_to_fingertip = if d.is_finite() { d } else { 0.0 };
        }
    }

    /// Independent joint values at `shares` (0 = lower, 1 = upper; a continuous joint
    /// spans [−π, π]).
    fn at_shares(&self, shares: &[f64]) -> Vec<f64> {
        self.independent
            .iter()
            .zip(shares)
            .map(|(&j, &s)| {
                let [lo, hi] = self.range(j);
                lo + s * (hi - lo)
            })
            .collect()
    }

    fn range(&self, j: usize) -> [f64; 2] {
        match self.joints[j].motion {
            Motion::Continuous => [-std::f64::consts::PI, std::f64::consts::PI],
            _ => self.joints[j].limits,
        }
    }

    /// The value of movable joint `j` given the independent values `q`.
    fn value(&self, j: usize, q: &[f64]) -> f64 {
        match self.joints[j].source {
            Source::Independent { index } => q[index],
            Source::Mimic {
                index,
                multiplier,
                offset,
            } => multiplier * q[index] + offset,
        }
    }

    fn motion(&self, j: usize, q: &[f64]) -> Isometry3<f64> {
        let v = self.value(j, q);
        let axis = self.joints[j].axis;
        match self.joints[j].motion {
            Motion::Prismatic => {
                Isometry3::from_parts(Translation3::from(axis * v), UnitQuaternion::identity())
            }
            _ => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_scaled_axis(axis * v),
            ),
        }
    }

    /// Finger `f`'s contact point and pad normal in the world, with the palm at `palm`.
    fn finger_frame(
        &self,
        f: usize,
        q: &[f64],
        palm: &Isometry3<f64>,
    ) -> (Point3<f64>, Vector3<f64>) {
        let chain = &self.chains[f];
        let mut t = *palm;
        for &(origin, j) in &chain.steps {
            t = t * origin * self.motion(j, q);
        }
        t *= chain.tail;
        (t * chain.contact, t * chain.normal)
    }

    /// The contact points the hand puts on `targets` (with inward normals `inward`) from
    /// `palm` and `q`: the stacked residual (distances, and weighted normal errors).
    fn residual(
        &self,
        palm: &Isometry3<f64>,
        q: &[f64],
        targets: &[Target],
        out: &mut DVector<f64>,
    ) {
        for (f, (c, inward)) in targets.iter().enumerate() {
            let (p, m) = self.finger_frame(f, q, palm);
            let d = p - c;
            // The pad's normal should point along the inward surface normal.
            let e = m.cross(inward) * NORMAL_WEIGHT;
            let e = if m.dot(inward) < 0.0 {
                // Facing away: push hard the other way round.
                (m - inward) * NORMAL_WEIGHT
            } else {
                e
            };
            for k in 0..3 {
                out[6 * f + k] = d[k];
                out[6 * f + 3 + k] = e[k];
            }
        }
    }

    /// Whether a solution meets the tolerance and the pad cone.
    fn accepts(&self, palm: &Isometry3<f64>, q: &[f64], targets: &[Target]) -> bool {
        let cone = PAD_CONE.cos();
        targets.iter().enumerate().all(|(f, (c, inward))| {
            let (p, m) = self.finger_frame(f, q, palm);
            (p - c).norm() <= self.params.ik_tolerance && m.dot(inward) >= cone
        })
    }

    /// Seeds: palm poses fitted to the contacts at a few joint vectors.
    fn seeds(
        &self,
        targets: &[Target],
        above: Option<Vector3<f64>>,
    ) -> Vec<(Isometry3<f64>, Vec<f64>)> {
        let dofs = self.independent.len();
        let mut out = Vec::new();
        for share in [0.5, 0.2, 0.8, 0.35, 0.65] {
            let q = self.at_shares(&vec![share; dofs]);
            let local: Vec<(Point3<f64>, Vector3<f64>)> = (0..self.chains.len())
                .map(|f| self.finger_frame(f, &q, &Isometry3::identity()))
                .collect();
            let base = fit(&local, targets);
            if targets.len() == 2 {
                let axis = targets[1].0 - targets[0].0;
                let mid = nalgebra::center(&targets[0].0, &targets[1].0);
                let mut turns: Vec<Isometry3<f64>> = (0..LINE_TURNS)
                    .filter_map(|k| {
                        let angle = std::f64::consts::TAU * k as f64 / LINE_TURNS as f64;
                        let r = UnitQuaternion::from_axis_angle(
                            &nalgebra::Unit::try_new(axis, 1e-12)?,
                            angle,
                        );
                        let about = Isometry3::from_parts(
                            Translation3::from(mid.coords),
                            UnitQuaternion::identity(),
                        );
                        Some(
                            about
                                * Isometry3::from_parts(Translation3::identity(), r)
                                * about.inverse()
                                * base,
                        )
                    })
                    .collect();
                if let Some(up) = above {
                    // The palm highest first (2D: above the plane).
                    turns.sort_by(|a, b| {
                        b.translation
                            .vector
                            .dot(&up)
                            .total_cmp(&a.translation.vector.dot(&up))
                    });
                }
                out.extend(turns.into_iter().map(|t| (t, q.clone())));
            } else {
                out.push((base, q));
            }
        }
        out
    }

    /// Damped least squares from one seed; the solution when it meets the tolerance.
    fn solve(
        &self,
        mut palm: Isometry3<f64>,
        mut q: Vec<f64>,
        targets: &[Target],
    ) -> Option<(Isometry3<f64>, Vec<f64>)> {
        let dofs = self.independent.len();
        let unknowns = 6 + dofs;
        let rows = 6 * targets.len();
        let mut r = DVector::zeros(rows);
        let mut r2 = DVector::zeros(rows);
        let mut jac = DMatrix::zeros(rows, unknowns);
        let mut lambda = 1e-3;
        self.residual(&palm, &q, targets, &mut r);
        let mut cost = r.norm_squared();
        let h = 1e-6;
        // A cost that stops falling above this is given up on: every contact 3 tolerances off.
        let hopeless = targets.len() as f64 * (3.0 * self.params.ik_tolerance).powi(2);
        for _ in 0..IK_ITERATIONS {
            if self.accepts(&palm, &q, targets) {
                return Some((palm, q));
            }
            // Numeric Jacobian: the palm moved in the world frame, then each joint.
            for u in 0..unknowns {
                let (p2, q2) = self.step(&palm, &q, u, h);
                self.residual(&p2, &q2, targets, &mut r2);
                for i in 0..rows {
                    jac[(i, u)] = (r2[i] - r[i]) / h;
                }
            }
            let jt = jac.transpose();
            let mut improved = false;
            for _ in 0..6 {
                let a = &jt * &jac + DMatrix::identity(unknowns, unknowns) * lambda;
                let Some(chol) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let dx = chol.solve(&(&jt * &r));
                let (p2, q2) = self.apply(&palm, &q, &(-dx));
                self.residual(&p2, &q2, targets, &mut r2);
                let c2 = r2.norm_squared();
                if c2 < cost {
                    // Stalled far from a solution: this seed leads nowhere.
                    let stalled = c2 > 0.99 * cost && c2 > hopeless;
                    palm = p2;
                    q = q2;
                    std::mem::swap(&mut r, &mut r2);
                    cost = c2;
                    lambda = (lambda * 0.3).max(1e-9);
                    improved = !stalled;
                    break;
                }
                lambda *= 10.0;
            }
            if !improved {
                break;
            }
        }
        self.accepts(&palm, &q, targets).then_some((palm, q))
    }

    /// The palm and joints moved along unknown `u` by `h`.
    fn step(
        &self,
        palm: &Isometry3<f64>,
        q: &[f64],
        u: usize,
        h: f64,
    ) -> (Isometry3<f64>, Vec<f64>) {
        let mut dx = DVector::zeros(6 + q.len());
        dx[u] = h;
        self.apply(palm, q, &dx)
    }

    /// Applies an update: translation, a world-frame rotation about the palm's origin, joint
    /// changes clamped to the limits.
    fn apply(
        &self,
        palm: &Isometry3<f64>,
        q: &[f64],
        dx: &DVector<f64>,
    ) -> (Isometry3<f64>, Vec<f64>) {
        let t = Vector3::new(dx[0], dx[1], dx[2]);
        let w = Vector3::new(dx[3], dx[4], dx[5]);
        let rot = UnitQuaternion::from_scaled_axis(w);
        let moved = Isometry3::from_parts(
            Translation3::from(palm.translation.vector + t),
            rot * palm.rotation,
        );
        let q2 = q
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let j = self.independent[k];
                let x = v + dx[6 + k];
                match self.joints[j].motion {
                    Motion::Continuous => x,
                    _ => x.clamp(self.joints[j].limits[0], self.joints[j].limits[1]),
                }
            })
            .collect();
        (moved, q2)
    }

    /// The targets of a contact set: each contact with its inward normal, in 3D (a contour's
    /// points at z = 0), and for a contour the direction the palm must be on.
    fn targets(
        &self,
        surface: &Surface,
        contacts: &[usize],
    ) -> Option<(Vec<Target>, Option<Vector3<f64>>)> {
        if contacts.len() != self.chains.len() {
            return None;
        }
        let lift = |v: Vec<f64>| match v.len() {
            2 => Vector3::new(v[0], v[1], 0.0),
            _ => Vector3::new(v[0], v[1], v[2]),
        };
        let targets: Vec<Target> = contacts
            .iter()
            .map(|&i| {
                (
                    Point3::from(lift(surface.point(i))),
                    -lift(surface.normal(i)),
                )
            })
            .collect();
        let above = (surface.dims() == 2).then(Vector3::z);
        Some((targets, above))
    }

    /// Whether a solution leaves the palm outside the object: for a contour above its plane;
    /// for a cloud at least as far from the center of mass as the nearest contact.
    fn palm_clear(&self, surface: &Surface, palm: &Isometry3<f64>, targets: &[Target]) -> bool {
        let o = palm.translation.vector;
        if surface.dims() == 2 {
            return o.z > 0.0;
        }
        let c = surface.center_of_mass();
        let com = Vector3::new(c[0], c[1], c[2]);
        let nearest = targets
            .iter()
            .map(|(p, _)| (p.coords - com).norm())
            .fold(f64::INFINITY, f64::min);
        (o - com).norm() >= nearest
    }

    /// Whether a solution puts a collision body into the cloud (a point more than
    /// `ik_tolerance` + [`SHRINK`](super::urdf_collision::SHRINK) inside it, unless the
    /// body is on a finger and the point lies within
    /// [`PAD_CLEAR`](super::urdf_collision::PAD_CLEAR) of that finger's contact and not that
    /// much behind its pad's plane: the surface the pad presses) or across the support plane
    /// or a keep-out box. Contours are not checked (the palm is above their
    /// plane).
    fn collides(&self, surface: &Surface, palm: &Isometry3<f64>, q: &[f64]) -> bool {
        use super::urdf_collision::{PAD_CLEAR, SHRINK};
        use crate::geometry::Vec3;
        let Surface::Cloud(s) = surface else {
            return false;
        };
        let obstacles = s.obstacles();
        let shrink = self.params.ik_tolerance + SHRINK;
        let v = |p: Vector3<f64>| Vec3::new(p.x, p.y, p.z);
        let frames = self.chain_frames(palm, q);
        // Each pad: where it touches and its outward normal, from the same frames.
        let pads: Vec<(Point3<f64>, Vector3<f64>)> = self
            .chains
            .iter()
            .zip(&frames)
            .map(|(c, f)| {
                let tip = f.last().copied().unwrap_or(*palm) * c.tail;
                (tip * c.contact, tip * c.normal)
            })
            .collect();
        self.body_poses(palm, &frames)
            .into_iter()
            .any(|(b, world)| {
                let centre = v(world.translation.vector);
                let r = world.rotation.to_rotation_matrix();
                let axes = [0, 1, 2].map(|k| v(r.matrix().column(k).into_owned()));
                if !obstacles.is_empty() && obstacles.hit_by_box(centre, axes, b.shape.half_box()) {
                    return true;
                }
                if b.shape.thinnest() <= shrink {
                    return false;
                }
                let inverse = world.inverse();
                // Only this finger's pad excuses the surface it presses; the palm's bodies none.
                let own_pad = b.at.map(|(f, _)| pads[f]);
                s.points_within(centre, b.shape.reach()).any(|k| {
                    let p = s.points()[k];
                    let p = Point3::new(p.x, p.y, p.z);
                    let under_a_pad = own_pad.is_some_and(|(c, m)| {
                        (p - c).norm() <= PAD_CLEAR && (p - c).dot(&m) >= -shrink
                    });
                    !under_a_pad && b.shape.contains(&(inverse * p), shrink)
                })
            })
    }

    /// Each finger's frame after each of its movable joints, the palm at `palm`.
    fn chain_frames(&self, palm: &Isometry3<f64>, q: &[f64]) -> Vec<Vec<Isometry3<f64>>> {
        self.chains
            .iter()
            .map(|c| {
                let mut t = *palm;
                c.steps
                    .iter()
                    .map(|&(origin, j)| {
                        t = t * origin * self.motion(j, q);
                        t
                    })
                    .collect()
            })
            .collect()
    }

    /// Every collision body with its pose, from the palm's pose and the chains' frames
    /// ([`UrdfHand::chain_frames`]).
    fn body_poses(
        &self,
        palm: &Isometry3<f64>,
        frames: &[Vec<Isometry3<f64>>],
    ) -> Vec<(&super::urdf_collision::Body, Isometry3<f64>)> {
        self.bodies
            .iter()
            .map(|b| {
                let base = match b.at {
                    None => *palm,
                    Some((f, step)) => frames[f][step],
                };
                (b, base * b.offset)
            })
            .collect()
    }

    /// The collision bodies (their links, poses in the palm frame and shapes) for the
    /// named joint values (independent joints not named at 0): what the planner keeps out
    /// of the cloud, for tests and clients that draw the hand.
    pub fn collision_bodies(
        &self,
        joints: &BTreeMap<String, f64>,
    ) -> Vec<(String, Isometry3<f64>, super::urdf_collision::Shape)> {
        let q = self.named(joints);
        let palm = Isometry3::identity();
        self.body_poses(&palm, &self.chain_frames(&palm, &q))
            .into_iter()
            .map(|(b, pose)| (b.link.clone(), pose, b.shape))
            .collect()
    }

    fn within_span(&self, targets: &[Target]) -> bool {
        targets.iter().enumerate().all(|(a, (pa, _))| {
            targets[a + 1..]
                .iter()
                .all(|(pb, _)| (pa - pb).norm() <= self.span)
        })
    }

    /// Solutions from every seed (stopping at the first with `first`).
    fn solutions(
        &self,
        surface: &Surface,
        contacts: &[usize],
        first: bool,
    ) -> Vec<(Isometry3<f64>, Vec<f64>)> {
        let Some((targets, above)) = self.targets(surface, contacts) else {
            return Vec::new();
        };
        if !self.within_span(&targets) {
            return Vec::new();
        }
        let mut out: Vec<(Isometry3<f64>, Vec<f64>)> = Vec::new();
        for (palm, q) in self.seeds(&targets, above) {
            let Some((palm, q)) = self.solve(palm, q, &targets) else {
                continue;
            };
            // A repeat of a solution already taken needs no collision test (the same
            // solutions either way: only taken ones are compared).
            let distinct = out.iter().all(|(p, v)| {
                (p.translation.vector - palm.translation.vector).norm() > 0.01
                    || p.rotation.angle_to(&palm.rotation) > 0.2
                    || v.iter().zip(&q).any(|(a, b)| (a - b).abs() > 0.05)
            });
            if !distinct
                || !self.palm_clear(surface, &palm, &targets)
                || self.collides(surface, &palm, &q)
            {
                continue;
            }
            out.push((palm, q));
            if first {
                break;
            }
        }
        out
    }

    /// The independent joints' values from named joint values (those not named at 0).
    fn named(&self, joints: &BTreeMap<String, f64>) -> Vec<f64> {
        self.independent
            .iter()
            .map(|&j| joints.get(&self.joints[j].name).copied().unwrap_or(0.0))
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

fn joint_model(j: &urdf_rs::Joint, source: Source, mimics: Option<String>) -> JointModel {
    let motion = match j.joint_type {
        urdf_rs::JointType::Prismatic => Motion::Prismatic,
        urdf_rs::JointType::Continuous => Motion::Continuous,
        _ => Motion::Revolute,
    };
    let limits = match motion {
        Motion::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
        _ => [j.limit.lower, j.limit.upper],
    };
    JointModel {
        name: j.name.clone(),
        motion,
        limits,
        mimics,
        source,
        axis: Vector3::from(j.axis.xyz.0).normalize(),
        distance_to_fingertip: 0.0,
    }
}

/// The rigid motion that best takes the `local` contact points (and, a little, their pad
/// normals) onto the targets (points and inward normals): Kabsch on the points and on
/// points a short way along the normals.
fn fit(local: &[(Point3<f64>, Vector3<f64>)], targets: &[Target]) -> Isometry3<f64> {
    let lever = 0.02;
    let src: Vec<Vector3<f64>> = local
        .iter()
        .flat_map(|(p, m)| [p.coords, p.coords - m * lever])
        .collect();
    let dst: Vec<Vector3<f64>> = targets
        .iter()
        .flat_map(|(c, inward)| [c.coords, c.coords - inward * lever])
        .collect();
    let n = src.len() as f64;
    let cs = src.iter().sum::<Vector3<f64>>() / n;
    let cd = dst.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (s, d) in src.iter().zip(&dst) {
        h += (s - cs) * (d - cd).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Isometry3::translation(cd.x - cs.x, cd.y - cs.y, cd.z - cs.z);
    };
    let mut r = vt.transpose() * u.transpose();
    if r.determinant() < 0.0 {
        let mut v = vt.transpose();
        v.column_mut(2).neg_mut();
        r = v * u.transpose();
    }
    if !r.iter().all(|v| v.is_finite()) {
        return Isometry3::translation(cd.x - cs.x, cd.y - cs.y, cd.z - cs.z);
    }
    // Orthonormal from the SVD already (`from_matrix` would iterate, and never stop on a
    // degenerate one).
    let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
    let t = cd - rot * cs;
    Isometry3::from_parts(Translation3::from(t), rot)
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
#[derive(Debug, Clone, Copy, Default)]
pub struct UrdfPlugin;

impl HandPlugin for UrdfPlugin {
    fn name(&self) -> &'static str {
        "urdf"
    }

    fn description(&self) -> &'static str {
        "Any hand described by a URDF: chains from a palm link to fingertip links, numeric IK over the palm pose and the joints (mimic joints followed)"
    }

    fn dims(&self) -> Vec<Dims> {
        vec![Dims::Three, Dims::Two]
    }

    fn fingers(&self) -> usize {
        2
    }

    fn finger_range(&self) -> [usize; 2] {
        [1, 5]
    }

    fn params_schema(&self) -> serde_json::Value {
        let mut p = serde_json::Map::new();
        p.insert("urdf".into(), serde_json::json!({"type": "string", "description": "The URDF document (XML), at most 1 MiB"}));
        p.insert("palm_link".into(), serde_json::json!({"type": "string", "description": "The link whose pose the arm sets"}));
        p.insert("fingers".into(), serde_json::json!({
            "type": "array", "minItems": 1, "maxItems": 5,
            "description": "Per finger, in contact order: its fingertip link, the contact point and the pad's outward normal in that link's frame",
            "items": {"type": "object", "additionalProperties": false, "required": ["tip_link", "contact", "normal"], "properties": {
                "tip_link": {"type": "string"},
                "contact": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                "normal": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
            }}
        }));
        p.insert("joint_weights".into(), serde_json::json!({"type": "object", "additionalProperties": {"type": "number", "minimum": 0}, "description": "Step 4: a factor on each named joint's weight (others 1)"}));
        p.insert("ik_tolerance".into(), serde_json::json!({"type": "number", "exclusiveMinimum": 0, "maximum": 0.05, "default": DEFAULT_IK_TOLERANCE, "description": "A contact counts as reached within this distance, metres"}));
        p.insert("dims".into(), serde_json::json!({"type": "string", "enum": ["3d", "2d"], "default": "3d", "description": "3d: clouds; 2d: contours in the plane z = 0 with the palm above it"}));
        schema_object(p, &["urdf", "palm_link", "fingers"])
    }

    fn build(&self, params: &serde_json::Value) -> Result<Arc<dyn Hand>, HandError> {
        let parsed: UrdfParams = serde_json::from_value(params.clone()).map_err(|e| {
            let msg = e.to_string();
            // serde names the field first: "unknown field `x`, expected …", "missing field
            // `urdf`", "invalid type … for `dims`" (a finger's own fields come inside).
            let field = msg
                .split('`')
                .nth(1)
                .filter(|f| !f.is_empty() && f.len() <= 64)
                .unwrap_or("")
                .to_string();
            bad(field, msg)
        })?;
        Ok(Arc::new(UrdfHand::new(parsed)?))
    }
}

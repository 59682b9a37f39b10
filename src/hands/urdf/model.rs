//! Building a hand from its description: the URDF parsed and checked, each finger's chain
//! from the palm to its tip, mimic joints resolved to the independent ones.

use super::{
    Chain, FingerSpec, JointModel, MAX_CHAIN_JOINTS, MAX_INDEPENDENT_JOINTS, MAX_LIMIT, MAX_LINKS,
    MAX_URDF_BYTES, MAX_XML_DEPTH, Motion, Source, UrdfHand, UrdfParams, bad, pose,
};
use crate::hands::HandError;
use nalgebra::{Isometry3, Point3, Vector3};
use std::collections::HashMap;

/// Checks that `text` is well-formed XML whose root element is `<robot>`.
pub(super) fn check_xml(text: &str) -> Result<(), HandError> {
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
pub(super) fn check_tree_depth(text: &str) -> Result<(), HandError> {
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
        check_params(&params)?;
        let robot = parse(&params.urdf)?;
        let tree = Tree::of(&robot)?;
        if !tree.links.contains_key(params.palm_link.as_str()) {
            return Err(bad(
                "palm_link",
                format!("link '{}' is not in the URDF", params.palm_link),
            ));
        }
        let raw_chains = params
            .fingers
            .iter()
            .enumerate()
            .map(|(f, finger)| finger_chain(&robot, &tree, &params.palm_link, f, finger))
            .collect::<Result<Vec<_>, _>>()?;
        let (mut joints, mut index_of, independent) = joint_models(&robot, &raw_chains)?;
        check_independent(&robot, &independent)?;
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
            crate::hands::urdf_collision::bodies(&robot, &params.palm_link, &step_of)?;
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
}

pub(super) fn joint_model(
    j: &urdf_rs::Joint,
    source: Source,
    mimics: Option<String>,
) -> JointModel {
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

/// The parameters beside the URDF checked: its size, the IK tolerance, the number of
/// fingers, the joint weights.
fn check_params(params: &UrdfParams) -> Result<(), HandError> {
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
    Ok(())
}

/// The URDF checked as XML (well-formed, a `<robot>` root, a bounded depth) and parsed, with
/// at most [`MAX_LINKS`] links and as many joints.
fn parse(urdf: &str) -> Result<urdf_rs::Robot, HandError> {
    check_xml(urdf)?;
    check_tree_depth(urdf)?;
    let robot =
        urdf_rs::read_from_string(urdf).map_err(|e| bad("urdf", format!("not URDF: {e}")))?;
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
    Ok(robot)
}

/// The links of a URDF and each one's parent joint, checked to form a tree.
struct Tree<'r> {
    /// Each link's index, by name.
    links: HashMap<&'r str, usize>,
    /// Each child link's parent joint.
    parent_joint: HashMap<&'r str, usize>,
}

impl<'r> Tree<'r> {
    /// The tree of `robot`: links and joints named once, joints between declared links,
    /// limits in order, no link the child of two joints, no cycle.
    fn of(robot: &'r urdf_rs::Robot) -> Result<Self, HandError> {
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
        Ok(Self {
            links,
            parent_joint,
        })
    }
}

/// Finger `f`'s chain: the joints from the palm link down to its tip link, checked (the tip
/// declared, contact and normal finite, joints of supported kinds with finite origins, axes
/// and limits, at most [`MAX_CHAIN_JOINTS`] movable ones and at least one).
fn finger_chain(
    robot: &urdf_rs::Robot,
    tree: &Tree<'_>,
    palm_link: &str,
    f: usize,
    finger: &FingerSpec,
) -> Result<Vec<usize>, HandError> {
    let field = format!("fingers[{f}]");
    if !tree.links.contains_key(finger.tip_link.as_str()) {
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
    while at != palm_link {
        let Some(&k) = tree.parent_joint.get(at) else {
            return Err(bad(
                format!("{field}.tip_link"),
                format!(
                    "link '{}' does not hang from the palm link '{}' (its chain ends at \
                     '{at}')",
                    finger.tip_link, palm_link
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
            if !(lo.is_finite() && hi.is_finite() && lo.abs() <= MAX_LIMIT && hi.abs() <= MAX_LIMIT)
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
                palm_link, finger.tip_link
            ),
        ));
    }
    Ok(path)
}

/// The models of the chains' movable joints, in first-seen order, each mimic joint's master
/// followed to an independent joint: (the models, each joint's model, the independent
/// joints).
#[allow(clippy::type_complexity)]
fn joint_models(
    robot: &urdf_rs::Robot,
    raw_chains: &[Vec<usize>],
) -> Result<(Vec<JointModel>, HashMap<usize, usize>, Vec<usize>), HandError> {
    let mut joints: Vec<JointModel> = Vec::new();
    let mut index_of: HashMap<usize, usize> = HashMap::new();
    // Joint models; mimic masters resolved to independent joints.
    let by_name: HashMap<&str, usize> = robot
        .joints
        .iter()
        .enumerate()
        .map(|(k, j)| (j.name.as_str(), k))
        .collect();
    let mut independent: Vec<usize> = Vec::new();
    let mut independent_of: HashMap<usize, usize> = HashMap::new();
    for path in raw_chains {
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
                if !(a.is_finite() && b.is_finite() && a.abs() <= MAX_LIMIT && b.abs() <= MAX_LIMIT)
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
    Ok((joints, index_of, independent))
}

/// At most [`MAX_INDEPENDENT_JOINTS`] independent joints, each with finite limits (unless
/// continuous) and an axis.
fn check_independent(robot: &urdf_rs::Robot, independent: &[usize]) -> Result<(), HandError> {
    if independent.len() > MAX_INDEPENDENT_JOINTS {
        return Err(bad(
            "fingers",
            format!(
                "the fingers' chains have {} independent joints: at most {MAX_INDEPENDENT_JOINTS}",
                independent.len()
            ),
        ));
    }
    for &k in independent {
        let j = &robot.joints[k];
        let (lo, hi) = (j.limit.lower, j.limit.upper);
        if j.joint_type != urdf_rs::JointType::Continuous
            && !(lo.is_finite() && hi.is_finite() && lo.abs() <= MAX_LIMIT && hi.abs() <= MAX_LIMIT)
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
    Ok(())
}

//! `scara_parallel_jaw`: the paper's simulator, a SCARA arm (shoulder and elbow in the plane,
//! then a wrist rotation) carrying the two-jaw gripper, in 2D.
//!
//! A contact pair is reachable when the gripper can close on it (the `parallel_jaw` test)
//! and the arm can put the gripper's centre on the pair's midpoint with its closing line
//! along the pair, within the joint limits. The arm has two solutions per grasp, elbow on
//! one side or the other (`elbow` > 0 or < 0); for each, the wrist takes whichever of the
//! two equivalent closing directions (the jaws are symmetric) is within its limits and
//! nearer to 0. Step 4 then picks among them the one nearest the operator's examples, the
//! wrist weighted most.

use super::{
    Configuration, Dims, Hand, HandError, HandParams, JointInfo, JointKind, ParallelJaw,
    ParallelJawParams, Pose, check_limits, within,
};
use crate::geometry::{Surface, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::Arc;

/// Parameters of a SCARA arm with a parallel-jaw gripper, metres and radians; `max_aperture`
/// is required.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ScaraParams {
    /// Shoulder to elbow, m.
    #[schema(minimum = 0.0)]
    pub link1: f64,
    /// Elbow to the gripper's centre, m.
    #[schema(minimum = 0.0)]
    pub link2: f64,
    /// The shoulder's position [x, y] in the object's frame, m.
    #[schema(min_items = 2, max_items = 2)]
    pub base: [f64; 2],
    /// [lower, upper] of the shoulder, rad.
    #[schema(min_items = 2, max_items = 2)]
    pub shoulder_limits: [f64; 2],
    /// [lower, upper] of the elbow, rad.
    #[schema(min_items = 2, max_items = 2)]
    pub elbow_limits: [f64; 2],
    /// [lower, upper] of the wrist, rad.
    #[schema(min_items = 2, max_items = 2)]
    pub wrist_limits: [f64; 2],
    /// The gripper's smallest opening between the jaws, m.
    #[schema(minimum = 0.0)]
    pub min_aperture: f64,
    /// The gripper's largest opening between the jaws, m (≤ 10).
    #[schema(required, default, minimum = 0.0)]
    pub max_aperture: f64,
    /// Width of a jaw's pad, m.
    #[schema(minimum = 0.0)]
    pub finger_width: f64,
    /// Free space a jaw needs behind its contact, m.
    #[schema(minimum = 0.0)]
    pub finger_depth: f64,
}

impl Default for ScaraParams {
    fn default() -> Self {
        Self::EXAMPLE
    }
}

impl ScaraParams {
    /// An arm of 30 and 25 cm at the origin carrying the example gripper: the defaults of
    /// every parameter but `max_aperture`.
    pub const EXAMPLE: Self = Self {
        link1: 0.3,
        link2: 0.25,
        base: [0.0, 0.0],
        shoulder_limits: [-2.9, 2.9],
        elbow_limits: [-2.6, 2.6],
        wrist_limits: [-PI, PI],
        min_aperture: ParallelJawParams::EXAMPLE.min_aperture,
        max_aperture: ParallelJawParams::EXAMPLE.max_aperture,
        finger_width: ParallelJawParams::EXAMPLE.finger_width,
        finger_depth: ParallelJawParams::EXAMPLE.finger_depth,
    };

    /// The gripper the arm carries: its four sizes on [`ParallelJawParams::EXAMPLE`] (in 2D).
    pub fn gripper(&self) -> ParallelJawParams {
        ParallelJawParams {
            min_aperture: self.min_aperture,
            max_aperture: self.max_aperture,
            finger_width: self.finger_width,
            finger_depth: self.finger_depth,
            ..ParallelJawParams::EXAMPLE
        }
    }
}

/// The `scara_parallel_jaw` plugin.
pub type ScaraPlugin = super::Plugin<ScaraParams>;

impl HandParams for ScaraParams {
    const NAME: &'static str = "scara_parallel_jaw";
    const DESCRIPTION: &'static str = "SCARA arm (shoulder, elbow, wrist) carrying a two-jaw gripper, in the plane: the paper's simulator";
    const DIMS: &'static [Dims] = &[Dims::Two];
    const FINGERS: usize = 2;

    /// Checks links in (0, 10] m, limits `lower ≤ upper` within [−2π, 2π], and the gripper.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    fn check(&self) -> Result<(), HandError> {
        let bad = |field: &str, reason: String| HandError::InvalidParam {
            field: field.into(),
            reason,
        };
        for (name, l) in [("link1", self.link1), ("link2", self.link2)] {
            if !(l > 0.0 && l <= 10.0) {
                return Err(bad(name, format!("must be in (0, 10] m, got {l}")));
            }
        }
        for (name, limits) in [
            ("shoulder_limits", self.shoulder_limits),
            ("elbow_limits", self.elbow_limits),
            ("wrist_limits", self.wrist_limits),
        ] {
            check_limits(name, limits, 2.0 * PI)?;
        }
        self.gripper().check()
    }

    fn build(self) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(Scara::new(self)?))
    }
}

/// A SCARA arm with its gripper.
#[derive(Debug, Clone)]
pub struct Scara {
    params: ScaraParams,
    jaw: ParallelJaw,
}

/// Wraps an angle to (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI { w + 2.0 * PI } else { w }
}

impl Scara {
    /// An arm with these parameters.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] when they are out of range.
    pub fn new(params: ScaraParams) -> Result<Self, HandError> {
        params.check()?;
        Ok(Self {
            jaw: ParallelJaw::new(params.gripper())?,
            params,
        })
    }

    /// Its parameters.
    pub fn parameters(&self) -> &ScaraParams {
        &self.params
    }

    /// Forward kinematics: the gripper's centre and closing direction for joint values.
    pub fn forward(&self, shoulder: f64, elbow: f64, wrist: f64) -> ([f64; 2], f64) {
        let p = &self.params;
        let x = p.base[0] + p.link1 * shoulder.cos() + p.link2 * (shoulder + elbow).cos();
        let y = p.base[1] + p.link1 * shoulder.sin() + p.link2 * (shoulder + elbow).sin();
        ([x, y], shoulder + elbow + wrist)
    }

    /// Every (shoulder, elbow, wrist) within the limits that puts the gripper's centre on
    /// `centre` with its closing line at `theta` (or θ + π: the jaws are symmetric).
    pub fn inverse(&self, centre: Vec2, theta: f64) -> Vec<[f64; 3]> {
        let p = &self.params;
        let d = centre - Vec2::new(p.base[0], p.base[1]);
        let r2 = d.length_squared();
        let c2 = (r2 - p.link1 * p.link1 - p.link2 * p.link2) / (2.0 * p.link1 * p.link2);
        if !(-1.0..=1.0).contains(&c2) {
            return Vec::new();
        }
        let mut out = Vec::new();
        let bend = c2.acos();
        for elbow in [bend, -bend] {
            let shoulder = wrap(
                d.y.atan2(d.x) - (p.link2 * elbow.sin()).atan2(p.link1 + p.link2 * elbow.cos()),
            );
            if !within(shoulder, p.shoulder_limits) || !within(elbow, p.elbow_limits) {
                continue;
            }
            // Of the two equivalent wrist angles, the one within limits nearer to 0.
            let wrist = [theta, theta + PI]
                .into_iter()
                .map(|t| wrap(t - shoulder - elbow))
                .filter(|&w| within(w, p.wrist_limits))
                .min_by(|a, b| a.abs().total_cmp(&b.abs()));
            if let Some(wrist) = wrist {
                out.push([shoulder, elbow, wrist]);
            }
            if bend == 0.0 {
                break; // One solution when the arm is stretched out.
            }
        }
        out
    }

    /// The grasp's centre and closing angle on a contour.
    fn grasp(surface: &Surface, contacts: &[usize]) -> Option<(Vec2, f64, f64)> {
        let (Surface::Contour(s), [i, j]) = (surface, contacts) else {
            return None;
        };
        let (a, b) = (s.points()[*i], s.points()[*j]);
        let d = b - a;
        Some(((a + b) * 0.5, d.y.atan2(d.x), d.length()))
    }
}

impl Hand for Scara {
    fn plugin(&self) -> &'static str {
        "scara_parallel_jaw"
    }

    fn fingers(&self) -> usize {
        2
    }

    fn dims(&self) -> Dims {
        Dims::Two
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(self.params).unwrap_or_default()
    }

    fn span(&self) -> f64 {
        self.params.max_aperture
    }

    fn contact_patch_radius(&self) -> f64 {
        self.params.finger_width / 2.0
    }

    fn needs_force_closure(&self) -> bool {
        false
    }

    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool {
        let Some((centre, theta, _)) = Self::grasp(surface, contacts) else {
            return false;
        };
        // The arm first: it is the cheaper test and rules out whole regions of the object.
        !self.inverse(centre, theta).is_empty() && self.jaw.reachable(surface, contacts)
    }

    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration> {
        let Some((centre, theta, width)) = Self::grasp(surface, contacts) else {
            return Vec::new();
        };
        if !self.jaw.reachable(surface, contacts) {
            return Vec::new();
        }
        self.inverse(centre, theta)
            .into_iter()
            .map(|[shoulder, elbow, wrist]| {
                let (position, closing) = self.forward(shoulder, elbow, wrist);
                Configuration {
                    pose: Pose {
                        position: position.to_vec(),
                        rotation: vec![closing],
                    },
                    joints: BTreeMap::from([
                        ("shoulder".to_string(), shoulder),
                        ("elbow".to_string(), elbow),
                        ("wrist".to_string(), wrist),
                        ("opening".to_string(), width),
                    ]),
                }
            })
            .collect()
    }

    fn joints(&self) -> Vec<JointInfo> {
        let p = &self.params;
        let revolute = |name: &str, distance: f64| JointInfo {
            name: name.into(),
            kind: JointKind::Revolute,
            distance_to_fingertip: distance,
        };
        vec![
            revolute("shoulder", p.link1 + p.link2),
            revolute("elbow", p.link2),
            revolute("wrist", 0.0),
            JointInfo {
                name: "opening".into(),
                kind: JointKind::Prismatic,
                distance_to_fingertip: 0.0,
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{FeatureSettings, ObjectInput, Sampling};
    use crate::hands::HandPlugin;
    use crate::rng::SplitMix64;
    use crate::sim::{Shape, ShapeKind};
    use serde_json::json;

    #[test]
    fn params_are_validated_with_the_field_named() {
        let err = |v| match ScaraPlugin::new().build(&v).unwrap_err() {
            HandError::InvalidParam { field, .. } => field,
            e => panic!("{e}"),
        };
        assert_eq!(err(json!({"link1": 0.3})), "max_aperture");
        assert_eq!(err(json!({"max_aperture": 0.08, "link2": -1.0})), "link2");
        assert_eq!(
            err(json!({"max_aperture": 0.08, "elbow_limits": [1.0, -1.0]})),
            "elbow_limits"
        );
        assert_eq!(err(json!({"max_aperture": 0.08, "base": [0.0]})), "base");
        assert_eq!(err(json!({"max_aperture": 0.08, "reach": 1})), "reach");
        let h = ScaraPlugin::new()
            .build(&json!({"max_aperture": 0.08}))
            .unwrap();
        assert_eq!(h.params()["link1"], json!(0.3));
    }

    #[test]
    fn both_elbow_solutions_reproduce_the_contacts_by_forward_kinematics() {
        let arm = Scara::new(ScaraParams::EXAMPLE).unwrap();
        let mut rng = SplitMix64::new(3);
        let mut checked = 0;
        for _ in 0..20 {
            let mut shape = Shape::random(ShapeKind::Ellipse, &mut rng, 200);
            let offset = [rng.range(0.2, 0.4), rng.range(-0.2, 0.2)];
            for p in &mut shape.contour {
                p[0] += offset[0];
                p[1] += offset[1];
            }
            let object = ObjectInput {
                contour: shape.contour,
                center_of_mass: None,
            };
            let s =
                Surface::from_input(&object, &Sampling::Count(200), &FeatureSettings::default())
                    .unwrap();
            for (i, j) in [(0, 100), (10, 110), (50, 150)] {
                let configurations = arm.configurations(&s, &[i, j]);
                if configurations.is_empty() {
                    continue;
                }
                assert_eq!(configurations.len(), 2, "elbow on either side");
                let elbows: Vec<f64> = configurations.iter().map(|c| c.joints["elbow"]).collect();
                assert!(elbows[0] * elbows[1] < 0.0, "{elbows:?}");
                let (a, b) = (s.point(i), s.point(j));
                for c in &configurations {
                    let j = &c.joints;
                    let (centre, closing) = arm.forward(j["shoulder"], j["elbow"], j["wrist"]);
                    let half = j["opening"] / 2.0;
                    let tips = [
                        [
                            centre[0] - half * closing.cos(),
                            centre[1] - half * closing.sin(),
                        ],
                        [
                            centre[0] + half * closing.cos(),
                            centre[1] + half * closing.sin(),
                        ],
                    ];
                    // The fingertips land on the contacts (in either order) within 0.1 mm.
                    let dist = |p: [f64; 2], q: &[f64]| {
                        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
                    };
                    let straight = dist(tips[0], &a).max(dist(tips[1], &b));
                    let crossed = dist(tips[0], &b).max(dist(tips[1], &a));
                    assert!(straight.min(crossed) < 1e-4, "{straight} {crossed}");
                    for (name, limits) in [
                        ("shoulder", arm.params.shoulder_limits),
                        ("elbow", arm.params.elbow_limits),
                        ("wrist", arm.params.wrist_limits),
                    ] {
                        assert!(within(j[name], limits), "{name} {}", j[name]);
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked >= 40, "{checked} solutions checked");
    }

    #[test]
    fn an_object_out_of_reach_is_not_reachable() {
        let arm = Scara::new(ScaraParams::EXAMPLE).unwrap();
        let square = |x: f64| ObjectInput {
            contour: vec![[x, 0.0], [x + 0.04, 0.0], [x + 0.04, 0.04], [x, 0.04]],
            center_of_mass: None,
        };
        let near = Surface::from_input(
            &square(0.3),
            &Sampling::Count(40),
            &FeatureSettings::default(),
        )
        .unwrap();
        let far = Surface::from_input(
            &square(0.8),
            &Sampling::Count(40),
            &FeatureSettings::default(),
        )
        .unwrap();
        assert!(arm.reachable(&near, &[5, 25]));
        assert!(!arm.reachable(&far, &[5, 25]), "beyond 55 cm");
    }
}

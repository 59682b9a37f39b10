//! `planar_fingers`: a planar hand of 3 to 5 fingers, each a two-link chain (base joint,
//! middle joint) from a palm, with the contact at the fingertip.
//!
//! The palm is a segment `palm_width` wide with the finger bases evenly spaced on it. For a
//! contact set, the palm is placed facing the contacts' centroid from each of
//! [`PALM_ANGLES`] directions, at `palm_distance` from it; the contacts go to the fingers in
//! their order along the palm (fingers do not cross), and each finger's inverse kinematics
//! has up to two solutions, of which those within the joint limits are kept. Every
//! placement where all fingers reach is one configuration (palm pose and joints), so a grasp
//! usually has several and step 4 chooses among them. The links are lines: their collision
//! with the object is not tested.

use super::{
    Configuration, Dims, Hand, HandError, HandParams, JointInfo, JointKind, Pose, check_limits,
    within,
};
use crate::geometry::{Surface, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Palm directions tried around the contacts.
pub const PALM_ANGLES: usize = 16;

/// Parameters of a planar multi-finger hand, metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlanarFingersParams {
    /// Number of fingers.
    #[schema(minimum = 3, maximum = 5)]
    pub fingers: usize,
    /// Distance between the outermost finger bases, m.
    #[schema(minimum = 0.0)]
    pub palm_width: f64,
    /// Distance from the palm to the contacts' centroid, m.
    #[schema(minimum = 0.0)]
    pub palm_distance: f64,
    /// Base-to-middle link, m.
    #[schema(minimum = 0.0)]
    pub link1: f64,
    /// Middle-to-tip link, m.
    #[schema(minimum = 0.0)]
    pub link2: f64,
    /// [lower, upper] of each base joint, rad (0 points the finger straight out of the palm).
    #[schema(min_items = 2, max_items = 2)]
    pub base_limits: [f64; 2],
    /// [lower, upper] of each middle joint, rad (positive curls towards the palm's centre
    /// line).
    #[schema(min_items = 2, max_items = 2)]
    pub middle_limits: [f64; 2],
    /// Radius of a fingertip's contact patch, m.
    #[schema(minimum = 0.0)]
    pub pad_radius: f64,
}

impl Default for PlanarFingersParams {
    fn default() -> Self {
        Self::EXAMPLE
    }
}

impl PlanarFingersParams {
    /// A three-finger hand: 6 cm palm, 5 cm links; the defaults.
    pub const EXAMPLE: Self = Self {
        fingers: 3,
        palm_width: 0.06,
        palm_distance: 0.07,
        link1: 0.05,
        link2: 0.05,
        base_limits: [-1.6, 1.6],
        middle_limits: [-2.0, 2.0],
        pad_radius: 0.005,
    };
}

/// The `planar_fingers` plugin.
pub type PlanarFingersPlugin = super::Plugin<PlanarFingersParams>;

impl HandParams for PlanarFingersParams {
    const NAME: &'static str = "planar_fingers";
    const DESCRIPTION: &'static str =
        "planar hand of 3 to 5 two-link fingers on a palm, in the plane";
    const DIMS: &'static [Dims] = &[Dims::Two];
    const FINGERS: usize = Self::EXAMPLE.fingers;
    const FINGER_RANGE: [usize; 2] = [3, 5];

    /// Checks sizes in (0, 1] m (the palm width ≥ 0), limits `lower ≤ upper` within [−π, π].
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    fn check(&self) -> Result<(), HandError> {
        let bad = |field: &str, reason: String| HandError::InvalidParam {
            field: field.into(),
            reason,
        };
        if !(3..=5).contains(&self.fingers) {
            return Err(bad(
                "fingers",
                format!("must be 3, 4 or 5, got {}", self.fingers),
            ));
        }
        if !(self.palm_width >= 0.0 && self.palm_width <= 1.0) {
            return Err(bad(
                "palm_width",
                format!("must be in [0, 1] m, got {}", self.palm_width),
            ));
        }
        for (name, v) in [
            ("palm_distance", self.palm_distance),
            ("link1", self.link1),
            ("link2", self.link2),
            ("pad_radius", self.pad_radius),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(bad(name, format!("must be in (0, 1] m, got {v}")));
            }
        }
        check_limits("base_limits", self.base_limits, std::f64::consts::PI)?;
        check_limits("middle_limits", self.middle_limits, std::f64::consts::PI)?;
        Ok(())
    }

    fn build(self) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(PlanarFingers::new(self)?))
    }
}

/// A planar multi-finger hand.
#[derive(Debug, Clone)]
pub struct PlanarFingers {
    params: PlanarFingersParams,
}

fn rotate(v: Vec2, a: f64) -> Vec2 {
    let (s, c) = a.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// One way the hand reaches a contact set.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarGrasp {
    /// Palm centre.
    pub palm: Vec2,
    /// Palm angle: the fingers point out of the palm along `(cos, sin)` of it.
    pub angle: f64,
    /// `[base, middle]` per finger, fingers in order along the palm.
    pub joints: Vec<[f64; 2]>,
    /// Which contact (position in the caller's list) each finger holds.
    pub assignment: Vec<usize>,
}

impl PlanarFingers {
    /// A hand with these parameters.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] when they are out of range.
    pub fn new(params: PlanarFingersParams) -> Result<Self, HandError> {
        params.check()?;
        Ok(Self { params })
    }

    /// Finger k's base in the palm frame (x out of the palm, y along it).
    fn base(&self, k: usize) -> Vec2 {
        let n = self.params.fingers;
        let t = if n == 1 {
            0.0
        } else {
            k as f64 / (n - 1) as f64 - 0.5
        };
        Vec2::new(0.0, t * self.params.palm_width)
    }

    /// Forward kinematics: finger k's fingertip in the world for the palm pose and joints.
    pub fn fingertip(&self, palm: Vec2, angle: f64, k: usize, [q1, q2]: [f64; 2]) -> Vec2 {
        let p = &self.params;
        let local = self.base(k)
            + Vec2::new(q1.cos(), q1.sin()) * p.link1
            + Vec2::new((q1 + q2).cos(), (q1 + q2).sin()) * p.link2;
        palm + rotate(local, angle)
    }

    /// The finger's joint values that put its tip on `target` (palm frame), within limits:
    /// of the two solutions, the one with the middle joint curling towards the palm's centre
    /// line first.
    fn finger_ik(&self, k: usize, target: Vec2) -> Option<[f64; 2]> {
        let p = &self.params;
        let d = target - self.base(k);
        let c2 = (d.length_squared() - p.link1 * p.link1 - p.link2 * p.link2)
            / (2.0 * p.link1 * p.link2);
        if !(-1.0..=1.0).contains(&c2) {
            return None;
        }
        let bend = c2.acos();
        // Curling towards the centre line: a finger above it (y > 0) bends clockwise.
        let side = if self.base(k).y > 0.0 { -1.0 } else { 1.0 };
        [side * bend, -side * bend].into_iter().find_map(|q2| {
            let q1 = d.y.atan2(d.x) - (p.link2 * q2.sin()).atan2(p.link1 + p.link2 * q2.cos());
            (within(q1, p.base_limits) && within(q2, p.middle_limits)).then_some([q1, q2])
        })
    }

    /// Every palm placement (of [`PALM_ANGLES`]) from which all fingers reach their contacts.
    pub fn solve(&self, points: &[Vec2], first_only: bool) -> Vec<PlanarGrasp> {
        let n = self.params.fingers;
        if points.len() != n {
            return Vec::new();
        }
        let centroid = points.iter().copied().sum::<Vec2>() / n as f64;
        let mut out = Vec::new();
        for a in 0..PALM_ANGLES {
            // The fingers point along `angle`; the palm sits behind the centroid.
            let angle = std::f64::consts::TAU * a as f64 / PALM_ANGLES as f64;
            let palm = centroid - Vec2::new(angle.cos(), angle.sin()) * self.params.palm_distance;
            let local: Vec<Vec2> = points.iter().map(|&q| rotate(q - palm, -angle)).collect();
            // Contacts in order along the palm (y), one per finger.
            let mut assignment: Vec<usize> = (0..n).collect();
            assignment.sort_by(|&i, &j| local[i].y.total_cmp(&local[j].y));
            let joints: Option<Vec<[f64; 2]>> = assignment
                .iter()
                .enumerate()
                .map(|(k, &c)| {
                    if local[c].x > 0.0 {
                        self.finger_ik(k, local[c])
                    } else {
                        None
                    }
                })
                .collect();
            if let Some(joints) = joints {
                out.push(PlanarGrasp {
                    palm,
                    angle,
                    joints,
                    assignment,
                });
                if first_only {
                    break;
                }
            }
        }
        out
    }

    fn contact_points(surface: &Surface, contacts: &[usize]) -> Option<Vec<Vec2>> {
        let Surface::Contour(s) = surface else {
            return None;
        };
        Some(contacts.iter().map(|&i| s.points()[i]).collect())
    }
}

impl Hand for PlanarFingers {
    fn plugin(&self) -> &'static str {
        "planar_fingers"
    }

    fn fingers(&self) -> usize {
        self.params.fingers
    }

    fn dims(&self) -> Dims {
        Dims::Two
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(self.params).unwrap_or_default()
    }

    fn span(&self) -> f64 {
        self.params.palm_width + 2.0 * (self.params.link1 + self.params.link2)
    }

    fn contact_patch_radius(&self) -> f64 {
        self.params.pad_radius
    }

    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool {
        Self::contact_points(surface, contacts)
            .is_some_and(|pts| !self.solve(&pts, true).is_empty())
    }

    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration> {
        let Some(pts) = Self::contact_points(surface, contacts) else {
            return Vec::new();
        };
        self.solve(&pts, false)
            .into_iter()
            .map(|g| {
                let mut joints = BTreeMap::new();
                for (k, [q1, q2]) in g.joints.iter().enumerate() {
                    joints.insert(format!("finger{}_base", k + 1), *q1);
                    joints.insert(format!("finger{}_middle", k + 1), *q2);
                }
                Configuration {
                    pose: Pose {
                        position: vec![g.palm.x, g.palm.y],
                        rotation: vec![g.angle],
                    },
                    joints,
                }
            })
            .collect()
    }

    fn joints(&self) -> Vec<JointInfo> {
        let p = &self.params;
        (1..=p.fingers)
            .flat_map(|k| {
                [
                    JointInfo {
                        name: format!("finger{k}_base"),
                        kind: JointKind::Revolute,
                        distance_to_fingertip: p.link1 + p.link2,
                    },
                    JointInfo {
                        name: format!("finger{k}_middle"),
                        kind: JointKind::Revolute,
                        distance_to_fingertip: p.link2,
                    },
                ]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{FeatureSettings, ObjectInput, Sampling};
    use crate::hands::HandPlugin;
    use serde_json::json;

    #[test]
    fn params_are_validated_with_the_field_named() {
        let err = |v| match PlanarFingersPlugin::new().build(&v).unwrap_err() {
            HandError::InvalidParam { field, .. } => field,
            e => panic!("{e}"),
        };
        assert_eq!(err(json!({"fingers": 2})), "fingers");
        assert_eq!(err(json!({"fingers": 3.5})), "fingers");
        assert_eq!(err(json!({"link1": 0.0})), "link1");
        assert_eq!(err(json!({"middle_limits": [1.0, 0.0]})), "middle_limits");
        let h = PlanarFingersPlugin::new()
            .build(&json!({"fingers": 4}))
            .unwrap();
        assert_eq!(h.fingers(), 4);
        assert_eq!(h.joints().len(), 8);
    }

    #[test]
    fn every_solution_puts_each_fingertip_on_its_contact_within_a_tenth_of_a_millimetre() {
        for fingers in [3, 4, 5] {
            let hand = PlanarFingers::new(PlanarFingersParams {
                fingers,
                ..PlanarFingersParams::EXAMPLE
            })
            .unwrap();
            // A 3 cm disc, contacts spread around it.
            let contour: Vec<[f64; 2]> = (0..200)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 200.0;
                    [0.015 * a.cos() + 0.1, 0.015 * a.sin() - 0.05]
                })
                .collect();
            let s = Surface::from_input(
                &ObjectInput {
                    contour,
                    center_of_mass: None,
                },
                &Sampling::Count(200),
                &FeatureSettings::default(),
            )
            .unwrap();
            let contacts: Vec<usize> = (0..fingers).map(|k| k * 200 / fingers).collect();
            let pts = PlanarFingers::contact_points(&s, &contacts).unwrap();
            let solutions = hand.solve(&pts, false);
            assert!(
                solutions.len() >= 2,
                "{fingers} fingers: {} solutions",
                solutions.len()
            );
            assert_eq!(hand.configurations(&s, &contacts).len(), solutions.len());
            for g in &solutions {
                for (k, (&c, &q)) in g.assignment.iter().zip(&g.joints).enumerate() {
                    let tip = hand.fingertip(g.palm, g.angle, k, q);
                    assert!(
                        (tip - pts[c]).length() < 1e-4,
                        "finger {k}: {:?} vs {:?}",
                        tip,
                        pts[c]
                    );
                    assert!(
                        within(q[0], hand.params.base_limits)
                            && within(q[1], hand.params.middle_limits)
                    );
                }
            }
            // Contacts farther apart than the fingers reach.
            let far = [
                Vec2::new(0.0, 0.0),
                Vec2::new(0.5, 0.0),
                Vec2::new(0.0, 0.5),
            ];
            if fingers == 3 {
                assert!(hand.solve(&far, true).is_empty());
            }
        }
    }
}

//! `three_finger`: a Barrett-like 3D hand. A thumb opposes two fingers that spread
//! symmetrically about the palm's axis; every finger is a two-link chain (proximal and distal
//! joints) in a plane through the palm normal, with the contact at its tip.
//!
//! Palm frame: `z` is the palm normal (towards the object), the thumb's base is at
//! `−finger_base · x`, the two fingers' bases at `finger_base · x ± finger_separation / 2 · y`.
//! The thumb's plane is spanned by `x` and `z`; finger 1 turns about its base by `+spread`
//! from `x` towards `y`, finger 2 by `−spread`. A joint angle of 0 points a link straight
//! along `z`; positive angles curl it towards the palm's centre.
//!
//! For a contact triple the palm faces the plane of the contacts from the side opposite the
//! center of mass. For each choice of thumb (the other two contacts go to the fingers in
//! the order that does not cross them), each of [`PALM_TURNS`] palm directions around the
//! thumb-to-fingers line and each of `SCAN_STEPS + 1` palm positions along it, the spread is
//! the mean of the two the fingers' contacts would need; each finger's contact must then lie within `pad_radius` of its
//! finger's plane (it touches the pad off its centre line). At each of [`PALM_HEIGHTS`]
//! above the contact plane, one of each finger's two elbow solutions must be within its
//! limits and put the pad against the surface (pushing within [`PUSH_CONE`] of the inward
//! normal), and no cloud point may lie inside the palm; the palm and each finger's base,
//! elbow and tip, and each pad's outside (its contact moved by `pad_radius` along the
//! outward normal: a pad cannot press on a box's underside where the box stands on a
//! table), must keep to the free side of a support plane and out of keep-out boxes.
//! Each solution is one configuration. Links are not collision-checked against the cloud.
//!
//! The contacts' normals must point away from their centroid (a hand closes on an object
//! from outside): a cheap test before any of the above.

mod reach;
#[cfg(test)]
mod tests;

use super::{
    Configuration, Dims, Hand, HandError, HandParams, JointInfo, JointKind, Pose, check_limits,
};
use crate::geometry::{Surface, Vec3};
use reach::Screens;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::Arc;

/// Palm directions tried, as turns (radians) from the thumb-to-fingers line.
pub const PALM_TURNS: [f64; 3] = [0.0, 0.35, -0.35];
/// Palm heights above the contact plane tried, as fractions of a finger's length.
pub const PALM_HEIGHTS: [f64; 2] = [0.6, 0.85];
/// A pad pushes at most this far (radians) off the surface's inward normal.
pub const PUSH_CONE: f64 = PI / 3.0;
/// Steps of the scan for the palm's position along the thumb-to-fingers line.
const SCAN_STEPS: usize = 8;

/// Parameters of the hand, metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ThreeFingerParams {
    /// Palm centre to the thumb's base and to the fingers' base line, m.
    #[schema(minimum = 0.0)]
    pub finger_base: f64,
    /// Distance between the two fingers' bases, m.
    #[schema(minimum = 0.0)]
    pub finger_separation: f64,
    /// Proximal link, m.
    #[schema(minimum = 0.0)]
    pub link1: f64,
    /// Distal link, m.
    #[schema(minimum = 0.0)]
    pub link2: f64,
    /// Radius of the palm disc, m.
    #[schema(minimum = 0.0)]
    pub palm_radius: f64,
    /// Thickness of the palm behind its face, m.
    #[schema(minimum = 0.0)]
    pub palm_thickness: f64,
    /// [lower, upper] of the spread joint, rad.
    #[schema(min_items = 2, max_items = 2)]
    pub spread_limits: [f64; 2],
    /// [lower, upper] of each proximal joint, rad.
    #[schema(min_items = 2, max_items = 2)]
    pub proximal_limits: [f64; 2],
    /// [lower, upper] of each distal joint, rad.
    #[schema(min_items = 2, max_items = 2)]
    pub distal_limits: [f64; 2],
    /// Radius of a fingertip's contact patch, m.
    #[schema(minimum = 0.0)]
    pub pad_radius: f64,
}

impl Default for ThreeFingerParams {
    fn default() -> Self {
        Self::EXAMPLE
    }
}

impl ThreeFingerParams {
    /// Proportions of a Barrett BH8: 7 cm proximal and 5.6 cm distal links, 2.5 cm from the
    /// palm's centre to the finger bases; the defaults.
    pub const EXAMPLE: Self = Self {
        finger_base: 0.025,
        finger_separation: 0.05,
        link1: 0.07,
        link2: 0.056,
        palm_radius: 0.045,
        palm_thickness: 0.02,
        spread_limits: [0.0, PI],
        proximal_limits: [-0.8, 2.44],
        distal_limits: [0.0, 1.6],
        pad_radius: 0.01,
    };
}

/// The `three_finger` plugin.
pub type ThreeFingerPlugin = super::Plugin<ThreeFingerParams>;

impl HandParams for ThreeFingerParams {
    const NAME: &'static str = "three_finger";
    const DESCRIPTION: &'static str =
        "Barrett-like 3D hand: a thumb opposing two symmetrically spreading fingers";
    const DIMS: &'static [Dims] = &[Dims::Three];
    const FINGERS: usize = 3;

    /// Checks lengths in (0, 1] m (`finger_base`, `finger_separation` in [0, 1]), limits
    /// ordered within [−π, π].
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    fn check(&self) -> Result<(), HandError> {
        let bad = |field: &str, reason: String| HandError::InvalidParam {
            field: field.into(),
            reason,
        };
        for (name, v) in [
            ("finger_base", self.finger_base),
            ("finger_separation", self.finger_separation),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(name, format!("must be in [0, 1] m, got {v}")));
            }
        }
        for (name, v) in [
            ("link1", self.link1),
            ("link2", self.link2),
            ("palm_radius", self.palm_radius),
            ("palm_thickness", self.palm_thickness),
            ("pad_radius", self.pad_radius),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(bad(name, format!("must be in (0, 1] m, got {v}")));
            }
        }
        check_limits("spread_limits", self.spread_limits, PI)?;
        if self.spread_limits[0] < 0.0 {
            return Err(bad(
                "spread_limits",
                format!(
                    "must be within [0, π]: a spread is the angle of a line, got lower {}",
                    self.spread_limits[0]
                ),
            ));
        }
        check_limits("proximal_limits", self.proximal_limits, PI)?;
        check_limits("distal_limits", self.distal_limits, PI)?;
        Ok(())
    }

    fn build(self) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(ThreeFinger::new(self)?))
    }
}

/// A Barrett-like three-finger hand.
#[derive(Debug, Clone)]
pub struct ThreeFinger {
    params: ThreeFingerParams,
    screens: Screens,
}

/// One way the hand holds a contact triple.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreeFingerGrasp {
    /// Palm centre.
    pub palm: Vec3,
    /// Palm frame: `x` from the thumb towards the fingers, `z` the palm normal.
    pub axes: [Vec3; 3],
    /// Spread of the two fingers.
    pub spread: f64,
    /// `[proximal, distal]` of the thumb, finger 1, finger 2.
    pub joints: [[f64; 2]; 3],
    /// Where on each pad the contact is: its distance from the finger's plane, along
    /// `z × u` (u: the plane's outward direction), at most `pad_radius`. The thumb's is 0.
    pub pad_offsets: [f64; 3],
    /// Which contact (position in the caller's list) the thumb, finger 1 and finger 2 hold.
    pub assignment: [usize; 3],
}

impl ThreeFingerGrasp {
    /// Where finger k touches: its tip by forward kinematics, moved across the pad by its
    /// offset.
    pub fn contact_point(&self, hand: &ThreeFinger, k: usize) -> Vec3 {
        let [x, y, z] = self.axes;
        let (_, [ux, uy]) = hand.base_and_direction(k, self.spread);
        let u = x * ux + y * uy;
        hand.fingertip(self.palm, self.axes, self.spread, k, self.joints[k])
            + z.cross(u) * self.pad_offsets[k]
    }
}

/// The joints' names, in [`ThreeFingerGrasp::joints`] order.
const FINGER_NAMES: [&str; 3] = ["thumb", "finger1", "finger2"];

impl ThreeFinger {
    /// A hand with these parameters.
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] when they are out of range.
    pub fn new(params: ThreeFingerParams) -> Result<Self, HandError> {
        params.check()?;
        Ok(Self {
            params,
            screens: Screens::new(&params),
        })
    }

    /// Finger k's base and the outward direction of its plane, in the palm frame
    /// (`x`, `y` components; the plane also holds `z`).
    fn base_and_direction(&self, k: usize, spread: f64) -> ([f64; 2], [f64; 2]) {
        let (s, c) = spread.sin_cos();
        self.base_and_direction_cs(k, c, s)
    }

    /// [`ThreeFinger::base_and_direction`] from the spread's cosine and sine.
    fn base_and_direction_cs(&self, k: usize, c: f64, s: f64) -> ([f64; 2], [f64; 2]) {
        let p = &self.params;
        let w = p.finger_separation / 2.0;
        match k {
            0 => ([-p.finger_base, 0.0], [-1.0, 0.0]),
            1 => ([p.finger_base, w], [c, s]),
            _ => ([p.finger_base, -w], [c, -s]),
        }
    }

    /// Forward kinematics: finger k's tip in the world, for a palm pose, spread and joints.
    pub fn fingertip(
        &self,
        palm: Vec3,
        axes: [Vec3; 3],
        spread: f64,
        k: usize,
        [q1, q2]: [f64; 2],
    ) -> Vec3 {
        let p = &self.params;
        let ([bx, by], [ux, uy]) = self.base_and_direction(k, spread);
        let [x, y, z] = axes;
        let base = palm + x * bx + y * by;
        let u = x * ux + y * uy;
        // In the finger's plane: along z, and inwards (−u) for positive angles.
        let along = p.link1 * q1.cos() + p.link2 * (q1 + q2).cos();
        let inward = p.link1 * q1.sin() + p.link2 * (q1 + q2).sin();
        base + z * along - u * inward
    }
}

impl Hand for ThreeFinger {
    fn plugin(&self) -> &'static str {
        "three_finger"
    }

    fn fingers(&self) -> usize {
        3
    }

    fn avoids_obstacles(&self) -> bool {
        true
    }

    fn dims(&self) -> Dims {
        Dims::Three
    }

    fn params(&self) -> serde_json::Value {
        serde_json::to_value(self.params).unwrap_or_default()
    }

    fn span(&self) -> f64 {
        let p = &self.params;
        2.0 * (p.link1 + p.link2) + 2.0 * p.finger_base + p.finger_separation
    }

    fn contact_patch_radius(&self) -> f64 {
        self.params.pad_radius
    }

    /// A triple costs ≈ 4 µs on one core (up to 3 × 3 × 9 palm placements, most refused by
    /// the screens before any trigonometry; ≈ 8 µs without them): 50,000 sets, 67 points,
    /// ≈ 0.1 s on two cores.
    fn candidate_budget(&self) -> f64 {
        50_000.0
    }

    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool {
        match surface {
            Surface::Cloud(s) => !self.solve(s, contacts, true).is_empty(),
            Surface::Contour(_) => false,
        }
    }

    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration> {
        let Surface::Cloud(s) = surface else {
            return Vec::new();
        };
        self.solve(s, contacts, false)
            .into_iter()
            .map(|g| {
                let [x, y, z] = g.axes;
                let mut joints = BTreeMap::from([("spread".to_string(), g.spread)]);
                for (name, [q1, q2]) in FINGER_NAMES.iter().zip(g.joints) {
                    joints.insert(format!("{name}_proximal"), q1);
                    joints.insert(format!("{name}_distal"), q2);
                }
                Configuration {
                    pose: Pose {
                        position: vec![g.palm.x, g.palm.y, g.palm.z],
                        rotation: super::quaternion(x, y, z),
                    },
                    joints,
                }
            })
            .collect()
    }

    fn joints(&self) -> Vec<JointInfo> {
        let p = &self.params;
        let mut out = vec![JointInfo {
            name: "spread".into(),
            kind: JointKind::Revolute,
            distance_to_fingertip: p.link1 + p.link2,
        }];
        for name in FINGER_NAMES {
            out.push(JointInfo {
                name: format!("{name}_proximal"),
                kind: JointKind::Revolute,
                distance_to_fingertip: p.link1 + p.link2,
            });
            out.push(JointInfo {
                name: format!("{name}_distal"),
                kind: JointKind::Revolute,
                distance_to_fingertip: p.link2,
            });
        }
        out
    }
}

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

use super::{
    Configuration, Dims, Hand, HandError, HandPlugin, JointInfo, JointKind, ParamReader, Pose,
    check_limits, schema_metres, schema_object, schema_pair, within,
};
use crate::geometry::{CloudSurface, Surface, Vec3};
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThreeFingerParams {
    /// Distance from the palm's centre to the thumb's base and to the line of the fingers'
    /// bases.
    pub finger_base: f64,
    /// Distance between the two fingers' bases.
    pub finger_separation: f64,
    /// Proximal link.
    pub link1: f64,
    /// Distal link.
    pub link2: f64,
    /// Radius of the palm disc.
    pub palm_radius: f64,
    /// Thickness of the palm behind its face.
    pub palm_thickness: f64,
    /// `[lower, upper]` of the spread joint.
    pub spread_limits: [f64; 2],
    /// `[lower, upper]` of each proximal joint.
    pub proximal_limits: [f64; 2],
    /// `[lower, upper]` of each distal joint.
    pub distal_limits: [f64; 2],
    /// Radius of a fingertip's contact patch.
    pub pad_radius: f64,
}

impl ThreeFingerParams {
    /// Names of the parameters.
    pub const FIELDS: [&'static str; 10] = [
        "finger_base",
        "finger_separation",
        "link1",
        "link2",
        "palm_radius",
        "palm_thickness",
        "spread_limits",
        "proximal_limits",
        "distal_limits",
        "pad_radius",
    ];

    /// Proportions of a Barrett BH8: 7 cm proximal and 5.6 cm distal links, 2.5 cm from the
    /// palm's centre to the finger bases.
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

    /// Reads and validates parameters (defaults: [`ThreeFingerParams::EXAMPLE`]).
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    pub fn from_json(v: &serde_json::Value) -> Result<Self, HandError> {
        let r = ParamReader::new(v, &Self::FIELDS)?;
        let e = Self::EXAMPLE;
        let p = Self {
            finger_base: r.number("finger_base", Some(e.finger_base))?,
            finger_separation: r.number("finger_separation", Some(e.finger_separation))?,
            link1: r.number("link1", Some(e.link1))?,
            link2: r.number("link2", Some(e.link2))?,
            palm_radius: r.number("palm_radius", Some(e.palm_radius))?,
            palm_thickness: r.number("palm_thickness", Some(e.palm_thickness))?,
            spread_limits: r.pair("spread_limits", e.spread_limits)?,
            proximal_limits: r.pair("proximal_limits", e.proximal_limits)?,
            distal_limits: r.pair("distal_limits", e.distal_limits)?,
            pad_radius: r.number("pad_radius", Some(e.pad_radius))?,
        };
        p.check()?;
        Ok(p)
    }

    /// Checks lengths in (0, 1] m (`finger_base`, `finger_separation` in [0, 1]), limits
    /// ordered within [−π, π].
    ///
    /// # Errors
    /// [`HandError::InvalidParam`] naming the parameter.
    pub fn check(&self) -> Result<(), HandError> {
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
}

/// The `three_finger` plugin.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThreeFingerPlugin;

impl HandPlugin for ThreeFingerPlugin {
    fn name(&self) -> &'static str {
        "three_finger"
    }

    fn description(&self) -> &'static str {
        "Barrett-like 3D hand: a thumb opposing two symmetrically spreading fingers"
    }

    fn dims(&self) -> Vec<Dims> {
        vec![Dims::Three]
    }

    fn fingers(&self) -> usize {
        3
    }

    fn params_schema(&self) -> serde_json::Value {
        let e = ThreeFingerParams::EXAMPLE;
        let properties = [
            (
                "finger_base",
                schema_metres(
                    "palm centre to the thumb's base and to the fingers' base line, m",
                    Some(e.finger_base),
                ),
            ),
            (
                "finger_separation",
                schema_metres(
                    "distance between the two fingers' bases, m",
                    Some(e.finger_separation),
                ),
            ),
            ("link1", schema_metres("proximal link, m", Some(e.link1))),
            ("link2", schema_metres("distal link, m", Some(e.link2))),
            (
                "palm_radius",
                schema_metres("radius of the palm disc, m", Some(e.palm_radius)),
            ),
            (
                "palm_thickness",
                schema_metres("thickness of the palm, m", Some(e.palm_thickness)),
            ),
            (
                "spread_limits",
                schema_pair("[lower, upper] of the spread joint, rad", e.spread_limits),
            ),
            (
                "proximal_limits",
                schema_pair(
                    "[lower, upper] of each proximal joint, rad",
                    e.proximal_limits,
                ),
            ),
            (
                "distal_limits",
                schema_pair("[lower, upper] of each distal joint, rad", e.distal_limits),
            ),
            (
                "pad_radius",
                schema_metres(
                    "radius of a fingertip's contact patch, m",
                    Some(e.pad_radius),
                ),
            ),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        schema_object(properties, &[])
    }

    fn build(&self, params: &serde_json::Value) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(ThreeFinger::new(ThreeFingerParams::from_json(
            params,
        )?)?))
    }
}

/// A Barrett-like three-finger hand.
#[derive(Debug, Clone)]
pub struct ThreeFinger {
    params: ThreeFingerParams,
    screens: Screens,
}

/// How far (in cosines) a screen stays on the safe side of the exact test it stands in
/// front of: far above the rounding of either, so a screen never refuses what the exact test
/// would take.
const SCREEN: f64 = 1e-7;

/// Trig-free necessary conditions of the joint and spread limits, computed once per hand,
/// that refuse most palm placements and finger solutions before any `atan2`, `acos` or
/// `sin_cos` ([`ThreeFinger::finger_may_reach`]). Each range is widened by [`SCREEN`], so a
/// screen only refuses what the exact test after it would refuse too: plans are unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Screens {
    /// The cosines of the bend (the elbow angle in [0, π]) for which the distal joint
    /// `+bend`, and `−bend`, may be within its limits; `None`: never.
    distal: [Option<[f64; 2]>; 2],
    /// The proximal limits as the direction of their middle and the cosine of their half
    /// width (a joint angle within them lies within that of the middle); `None` when they
    /// span a whole turn.
    proximal: Option<([f64; 2], f64)>,
    /// The cosines of a spread in [0, π] that may be within the spread limits.
    spread: Option<[f64; 2]>,
    /// At each of [`PALM_HEIGHTS`], the tip offsets ρ (outward along the finger's plane) at
    /// which the joints may put a fingertip at that height ([`tip_slice`]; computed once
    /// with trigonometry, widened by 1e-7 of the links' length); `None`: at none. A finger
    /// whose contact lies outside has no solution there, whatever its normal.
    slices: [Option<(f64, f64)>; 2],
}

impl Screens {
    fn new(p: &ThreeFingerParams) -> Self {
        // An angle in [0, π] within [lo, hi] (and `within`'s tolerance): its cosine's range.
        let cosines = |lo: f64, hi: f64| -> Option<[f64; 2]> {
            let (lo, hi) = ((lo - 1e-12).max(0.0), (hi + 1e-12).min(PI));
            (lo <= hi).then(|| [hi.cos() - SCREEN, lo.cos() + SCREEN])
        };
        let [dl, dh] = p.distal_limits;
        let [pl, ph] = p.proximal_limits;
        let half = (ph - pl) / 2.0 + 1e-12;
        let middle = (pl + ph) / 2.0;
        Self {
            distal: [cosines(dl, dh), cosines(-dh, -dl)],
            proximal: (half < PI - 1e-3).then(|| ([middle.cos(), middle.sin()], half.cos())),
            spread: cosines(p.spread_limits[0], p.spread_limits[1]),
            slices: PALM_HEIGHTS.map(|frac| tip_slice(p, frac * (p.link1 + p.link2))),
        }
    }

    /// Whether ρ may be a fingertip's at palm height `k` of [`PALM_HEIGHTS`].
    fn in_slice(&self, k: usize, rho: f64) -> bool {
        self.slices[k].is_some_and(|(lo, hi)| rho >= lo && rho <= hi)
    }
}

/// The least and the greatest tip offset ρ (outward along the finger's plane; the tip's
/// `inward` of [`ThreeFinger::fingertip`] is −ρ) at which some joint values within the
/// limits put a fingertip at height `h` along its plane's z, widened a hair; `None` when
/// none does. The tip's workspace is the image of the rectangle of joint limits; its slice at
/// height `h` is compact, so its ends lie on the workspace's boundary, which lies within the
/// images of the rectangle's edges and of its singular configurations (the distal joint at
/// 0 or ±π): circular arcs, whose crossings with the line `along = h` hold the ends. Angles
/// are taken modulo a turn, the limits widened by 1e-9 and the arcs and the interval by
/// 1e-7 (of a turn, of the links' length), so the interval holds every
/// solution [`ThreeFinger::finger_ik`] finds (the test
/// `every_solution_of_the_exact_ik_lies_in_its_heights_slice`).
fn tip_slice(p: &ThreeFingerParams, h: f64) -> Option<(f64, f64)> {
    use std::f64::consts::TAU;
    const WIDEN: f64 = 1e-9;
    let [pl, ph] = [p.proximal_limits[0] - WIDEN, p.proximal_limits[1] + WIDEN];
    let [dl, dh] = [p.distal_limits[0] - WIDEN, p.distal_limits[1] + WIDEN];
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    // The points at `along = h` of the arc of centre c (along, inward), radius r, angles
    // [from, to] (cosine along, sine inward).
    let mut arc = |c: (f64, f64), r: f64, from: f64, to: f64| {
        let mut take = |inward: f64| {
            lo = lo.min(-inward);
            hi = hi.max(-inward);
        };
        if r < 1e-15 {
            if (c.0 - h).abs() <= 1e-12 {
                take(c.1);
            }
            return;
        }
        let cos = (h - c.0) / r;
        if cos.abs() > 1.0 + 1e-12 {
            return;
        }
        // Near a tangent `acos` turns a rounding of its argument into ~1e-8 rad: the arc's
        // ends and the slice's are widened by more than that.
        let a = cos.clamp(-1.0, 1.0).acos();
        for theta in [a, -a] {
            let ahead = (theta + 1e-7 - from).rem_euclid(TAU);
            if to - from >= TAU - 1e-7 || ahead <= to - from + 2e-7 {
                take(c.1 + r * theta.sin());
            }
        }
    };
    // The distal joint held (at a limit or singular): the tip turns about the base with
    // the proximal joint, at the elbow's reach, shifted by its angle β.
    let mut distal = vec![dl, dh];
    distal.extend([0.0, PI, -PI].into_iter().filter(|q| (dl..=dh).contains(q)));
    for q2 in distal {
        let (ex, ey) = (p.link1 + p.link2 * q2.cos(), p.link2 * q2.sin());
        let beta = ey.atan2(ex);
        arc((0.0, 0.0), ex.hypot(ey), pl + beta, ph + beta);
    }
    // The proximal joint at a limit: the tip turns about the elbow with the distal joint.
    for q1 in [pl, ph] {
        let elbow = (p.link1 * q1.cos(), p.link1 * q1.sin());
        arc(elbow, p.link2, q1 + dl, q1 + dh);
    }
    let margin = 1e-7 * (p.link1 + p.link2) + 1e-12;
    (lo <= hi).then_some((lo - margin, hi + margin))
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

    /// Joint values putting finger k's tip at `rho` outward from its base and `h` along z,
    /// with its pad pushing within [`PUSH_CONE`] of `-normal`: of the two elbow solutions, the
    /// first (distal joint curled inwards, then outwards) within the limits that does.
    fn finger_ik(&self, rho: f64, h: f64, u: Vec3, z: Vec3, normal: Vec3) -> Option<[f64; 2]> {
        let p = &self.params;
        let (qa, qi) = (h, -rho);
        let c2 =
            (qa * qa + qi * qi - p.link1 * p.link1 - p.link2 * p.link2) / (2.0 * p.link1 * p.link2);
        if !(-1.0..=1.0).contains(&c2) {
            return None;
        }
        let bend = c2.acos();
        let towards = qi.atan2(qa);
        let (sb, cb) = bend.sin_cos();
        for (q2, s2) in [(bend, sb), (-bend, -sb)] {
            if !within(q2, p.distal_limits) {
                continue;
            }
            let q1 = towards - (p.link2 * s2).atan2(p.link1 + p.link2 * cb);
            if !within(q1, p.proximal_limits) {
                continue;
            }
            // The pad's inward normal: perpendicular to the distal link, towards −u.
            let phi = q1 + q2;
            let push = -z * phi.sin() - u * phi.cos();
            if -normal.dot(push) >= PUSH_CONE.cos() {
                return Some([q1, q2]);
            }
        }
        None
    }

    /// A necessary condition of [`ThreeFinger::finger_ik`] finding joints, without
    /// trigonometry: the elbow's cosine within the distal limits' ([`Screens`]), the proximal
    /// angle's direction (a rotation of the tip's direction, as complex numbers) within the
    /// proximal limits' cone, and the pad's push within [`PUSH_CONE`] of the inward normal,
    /// each with [`SCREEN`] to spare. Most solutions the scan tries fail here. `nz`, `nu`:
    /// the contact's normal along z and along the finger plane's outward direction u.
    fn finger_may_reach(&self, rho: f64, h: f64, nz: f64, nu: f64) -> bool {
        let p = &self.params;
        let (qa, qi) = (h, -rho);
        let r2 = qa * qa + qi * qi;
        let c2 = (r2 - p.link1 * p.link1 - p.link2 * p.link2) / (2.0 * p.link1 * p.link2);
        if !(-1.0..=1.0).contains(&c2) {
            return false;
        }
        // So close to the base that r² loses the precision |e| = r rests on: no screen.
        if r2 <= 1e-9 * p.link1 * p.link2 {
            return true;
        }
        let cone = PUSH_CONE.cos() - SCREEN;
        let mut sb = None;
        (0..2).any(|branch| {
            let Some([lo, hi]) = self.screens.distal[branch] else {
                return false;
            };
            if c2 < lo || c2 > hi {
                return false;
            }
            let sb = *sb.get_or_insert_with(|| ((1.0 - c2) * (1.0 + c2)).sqrt());
            let s2 = if branch == 0 { sb } else { -sb };
            // q1 = angle(qa, qi) − angle(e), e = (l1 + l2·cos q2, l2·sin q2): the first times
            // the conjugate of the second, over their lengths' product, which is r² (|e| = r
            // by the law of cosines that gave c2).
            let (ex, ey) = (p.link1 + p.link2 * c2, p.link2 * s2);
            let q1 = [(qa * ex + qi * ey) / r2, (qi * ex - qa * ey) / r2];
            if let Some(([mc, ms], half)) = self.screens.proximal
                && q1[0] * mc + q1[1] * ms < half - SCREEN
            {
                return false;
            }
            // φ = q1 + q2; the push −z·sin φ − u·cos φ against −normal.
            let (cphi, sphi) = (q1[0] * c2 - q1[1] * s2, q1[1] * c2 + q1[0] * s2);
            sphi * nz + cphi * nu >= cone
        })
    }

    /// The palm positions t (the palm at `pts[thumb] + x·t` in the contact plane) at which
    /// the thumb's and both fingers' contacts are each within `d2` (squared) of their bases —
    /// the thumb's at −`finger_base` along x, finger k's at +`finger_base` along x and its
    /// `side` along y — as an interval, a hair wider than exact; `None` when there is none.
    /// Each contact lies in the plane, so its distance from its base is that of its tip from
    /// the base in the finger's plane (at most `(l1 + l2)² − h²` for the joints to close, the
    /// c2 ≤ 1 of [`ThreeFinger::finger_ik`]) and off that plane (at most the pad's radius):
    /// a necessary condition of every later test at that height.
    fn reach_along(
        &self,
        pts: [Vec3; 3],
        thumb: usize,
        fingers: [(usize, f64); 2],
        x: Vec3,
        y: Vec3,
        d2: f64,
    ) -> Option<(f64, f64)> {
        let fb = self.params.finger_base;
        let d2 = d2 * (1.0 + 1e-9) + 1e-18;
        // The thumb: |t − fb|² ≤ d2.
        let (mut lo, mut hi) = (fb - d2.sqrt(), fb + d2.sqrt());
        for (k, side) in fingers {
            // |v − x·(t + fb)|² ≤ d2, v the contact from the thumb's contact less the base's
            // offset along y.
            let v = pts[k] - pts[thumb] - y * side;
            let along = v.dot(x);
            let disc = along * along - v.length_squared() + d2;
            if disc < 0.0 {
                return None;
            }
            let root = disc.sqrt();
            lo = lo.max(along - root - fb);
            hi = hi.min(along + root - fb);
        }
        let slack = 1e-9 * (hi.abs() + lo.abs() + fb);
        (lo <= hi + slack).then_some((lo - slack, hi + slack))
    }

    /// Whether any cloud point lies inside the palm disc centred at `palm` facing `z`.
    fn palm_blocked(&self, s: &CloudSurface, palm: Vec3, z: Vec3) -> bool {
        let p = &self.params;
        let centre = palm - z * (p.palm_thickness / 2.0);
        let radius = (p.palm_radius.powi(2) + (p.palm_thickness / 2.0).powi(2)).sqrt();
        s.points_within(centre, radius).any(|k| {
            let q = s.points()[k] - palm;
            let along = q.dot(z);
            along <= 0.0
                && along >= -p.palm_thickness
                && (q - z * along).length_squared() <= p.palm_radius * p.palm_radius
        })
    }

    /// Whether the hand crosses the support plane or enters a keep-out box: its palm (the
    /// box around the palm disc) and each finger's base, elbow and tip (the links between
    /// them are not swept).
    fn crosses_obstacles(
        &self,
        s: &CloudSurface,
        palm: Vec3,
        axes: [Vec3; 3],
        spread: f64,
        joints: &[[f64; 2]; 3],
    ) -> bool {
        let obstacles = s.obstacles();
        if obstacles.is_empty() {
            return false;
        }
        let p = &self.params;
        let [x, y, z] = axes;
        let half = [p.palm_radius, p.palm_radius, p.palm_thickness / 2.0];
        if obstacles.hit_by_box(palm - z * (p.palm_thickness / 2.0), axes, half) {
            return true;
        }
        (0..3).any(|k| {
            let ([bx, by], [ux, uy]) = self.base_and_direction(k, spread);
            let base = palm + x * bx + y * by;
            let u = x * ux + y * uy;
            let q1 = joints[k][0];
            let elbow = base + z * (p.link1 * q1.cos()) - u * (p.link1 * q1.sin());
            let tip = self.fingertip(palm, axes, spread, k, joints[k]);
            [base, elbow, tip]
                .iter()
                .any(|&q| obstacles.hit_by_point(q))
        })
    }

    /// Every grasp of the contact triple (at most one with `first_only`).
    pub fn solve(
        &self,
        s: &CloudSurface,
        contacts: &[usize],
        first_only: bool,
    ) -> Vec<ThreeFingerGrasp> {
        self.solve_screened(s, contacts, first_only, true)
    }

    /// [`ThreeFinger::solve`], with or without the trig-free screens ([`Screens`]) in front
    /// of the exact tests: the same grasps either way, found faster with them (the test
    /// `screens_refuse_nothing_the_exact_tests_take` and the bench `three_finger_real`
    /// compare the two).
    pub fn solve_screened(
        &self,
        s: &CloudSurface,
        contacts: &[usize],
        first_only: bool,
        screened: bool,
    ) -> Vec<ThreeFingerGrasp> {
        let mut out = Vec::new();
        let [a, b, c] = contacts else {
            return out;
        };
        let pts = [s.points()[*a], s.points()[*b], s.points()[*c]];
        let normals = [s.normal(*a), s.normal(*b), s.normal(*c)];
        let g = (pts[0] + pts[1] + pts[2]) / 3.0;
        let mut z = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
        if z.length() < 1e-12 {
            return out;
        }
        z = z.normalize();
        if z.dot(s.center_of_mass() - g) < 0.0 {
            z = -z;
        }
        // Normals away from the centroid, within the contact plane.
        if (0..3).any(|k| {
            let r = pts[k] - g;
            normals[k].dot(r - z * r.dot(z)) <= 0.0
        }) {
            return out;
        }
        let p = &self.params;
        // A pad presses from outside its contact: with its outside (the contact moved by
        // the pad's radius along the outward normal) beyond the support or in a keep-out
        // box, it cannot get there (under a box standing on a table, say).
        let obstacles = s.obstacles();
        if !obstacles.is_empty()
            && (0..3).any(|k| obstacles.hit_by_point(pts[k] + normals[k] * p.pad_radius))
        {
            return out;
        }
        let w = p.finger_separation / 2.0;
        let reach = p.link1 + p.link2;
        let turns = PALM_TURNS.map(f64::sin_cos);
        // At palm height h a tip reaches at most (l1 + l2)² − h² (squared) out from its base
        // in its plane, and a contact lies off that plane by at most the pad's radius.
        let reach_heights =
            PALM_HEIGHTS.map(|frac| reach * reach * (1.0 - frac * frac) + p.pad_radius.powi(2));
        for (thumb, f1, f2) in [
            (0, 1, 2),
            (0, 2, 1),
            (1, 0, 2),
            (1, 2, 0),
            (2, 0, 1),
            (2, 1, 0),
        ] {
            let mid = (pts[f1] + pts[f2]) * 0.5 - pts[thumb];
            let mid = mid - z * mid.dot(z);
            if mid.length() < 1e-9 {
                continue;
            }
            let x0 = mid.normalize();
            let y0 = z.cross(x0);
            for (st, ct) in turns {
                let x = x0 * ct + y0 * st;
                let y = z.cross(x);
                // Finger 1's base is on the +y side: its contact too, or the fingers cross.
                if (pts[f1] - pts[f2]).dot(y) < 0.0 {
                    continue;
                }
                // The thumb pushes along x·cos φ − z·sin φ for some φ: with no such direction
                // within the cone of its contact's inward normal, this palm turn cannot work.
                let nt = normals[thumb];
                let (thumb_nx, thumb_nz) = (nt.dot(x), nt.dot(z));
                if (thumb_nx.powi(2) + thumb_nz.powi(2)).sqrt() < PUSH_CONE.cos() {
                    continue;
                }
                // Palm centre m = thumb contact + t·x (in the contact plane). The spread each
                // finger's plane would need to hold its contact, as the angle of a line in
                // [0, π).
                // As a unit vector (cos, sin) with sin ≥ 0, so no angle is computed in the
                // scan; the bisector of two such vectors is their mean angle's.
                let need = |m: Vec3, k: usize, side: f64| -> [f64; 2] {
                    let r = pts[k] - (m + x * p.finger_base + y * (side * w));
                    let (lon, lat) = (r.dot(x), side * r.dot(y));
                    let l = (lon * lon + lat * lat).sqrt().max(1e-300);
                    if lat < 0.0 {
                        [-lon / l, -lat / l]
                    } else {
                        [lon / l, lat / l]
                    }
                };
                let t_max = mid.length() + reach;
                // The palm positions t at which every finger's contact may be within its reach
                // at each palm height ([`ThreeFinger::reach_along`]): none, and this turn is
                // done.
                // The thumb's tip is at ρ = t − finger_base for t in [0, t_max]: a height whose
                // slice ([`tip_slice`]) misses that range is none of this turn's.
                let rho_span = (-p.finger_base, t_max - p.finger_base);
                let margin = 1e-9 * (t_max + p.finger_base);
                let spans = if screened {
                    std::array::from_fn::<_, 2, _>(|hk| {
                        self.screens.slices[hk]
                            .filter(|&(lo, hi)| {
                                hi >= rho_span.0 - margin && lo <= rho_span.1 + margin
                            })
                            .and_then(|_| {
                                let d2 = reach_heights[hk];
                                self.reach_along(pts, thumb, [(f1, w), (f2, -w)], x, y, d2)
                            })
                    })
                } else {
                    [Some((f64::NEG_INFINITY, f64::INFINITY)); 2]
                };
                if spans.iter().all(Option::is_none) {
                    continue;
                }
                for step in 0..=SCAN_STEPS {
                    let t = t_max * step as f64 / SCAN_STEPS as f64;
                    let m = pts[thumb] + x * t;
                    // The thumb's plane is x–z whatever the spread, its contact t − finger_base
                    // out from its base: where it cannot reach at any palm height, nothing
                    // else needs computing.
                    let thumb_may = std::array::from_fn::<bool, 2, _>(|hk| {
                        !screened
                            || (spans[hk].is_some_and(|(lo, hi)| t >= lo && t <= hi)
                                && self.screens.in_slice(hk, t - p.finger_base)
                                && self.finger_may_reach(
                                    t - p.finger_base,
                                    PALM_HEIGHTS[hk] * reach,
                                    thumb_nz,
                                    -thumb_nx,
                                ))
                    });
                    if !thumb_may.contains(&true) {
                        continue;
                    }
                    // One spread for both: each finger's contact may then lie off its plane,
                    // across its pad, by at most the pad's radius.
                    let ([c1, s1], [mut c2, mut s2]) = (need(m, f1, 1.0), need(m, f2, -1.0));
                    // Lines, not directions: two lines near 0 and near π are alike.
                    if c1 * c2 + s1 * s2 < 0.0 {
                        (c2, s2) = (-c2, -s2);
                    }
                    let (mut cs, mut sn) = (c1 + c2, s1 + s2);
                    if sn < 0.0 {
                        (cs, sn) = (-cs, -sn);
                    }
                    let l = (cs * cs + sn * sn).sqrt();
                    if l < 1e-9 {
                        continue;
                    }
                    let (cs, sn) = (cs / l, sn / l);
                    let order = [thumb, f1, f2];
                    let mut rho = [0.0; 3];
                    let mut offsets = [0.0; 3];
                    let mut planes = [Vec3::ZERO; 3];
                    // The thumb's plane holds its contact by construction: fingers 1 and 2.
                    let ([bx, by], [ux, uy]) = self.base_and_direction_cs(0, cs, sn);
                    planes[0] = x * ux + y * uy;
                    rho[0] = (pts[thumb] - (m + x * bx + y * by)).dot(planes[0]);
                    let fits = (1..3).all(|k| {
                        let ([bx, by], [ux, uy]) = self.base_and_direction_cs(k, cs, sn);
                        let u = x * ux + y * uy;
                        let r = pts[order[k]] - (m + x * bx + y * by);
                        planes[k] = u;
                        rho[k] = r.dot(u);
                        offsets[k] = r.dot(z.cross(u));
                        offsets[k].abs() <= p.pad_radius
                    });
                    if !fits
                        || (screened
                            && self
                                .screens
                                .spread
                                .is_none_or(|[lo, hi]| cs < lo || cs > hi))
                    {
                        continue;
                    }
                    // The spread's angle, once some height passes the screens.
                    let mut spread = None;
                    for (hk, (frac, thumb_may)) in
                        PALM_HEIGHTS.into_iter().zip(thumb_may).enumerate()
                    {
                        let h = frac * reach;
                        let palm = m - z * h;
                        let mut joints = [[0.0; 2]; 3];
                        let may = thumb_may
                            && (!screened
                                || (1..3).all(|k| {
                                    let n = normals[order[k]];
                                    self.screens.in_slice(hk, rho[k])
                                        && self.finger_may_reach(
                                            rho[k],
                                            h,
                                            n.dot(z),
                                            n.dot(planes[k]),
                                        )
                                }));
                        if !may {
                            continue;
                        }
                        let spread = *spread.get_or_insert_with(|| sn.atan2(cs));
                        let ok = within(spread, p.spread_limits)
                            && (0..3).all(|k| {
                                match self.finger_ik(rho[k], h, planes[k], z, normals[order[k]]) {
                                    Some(q) => {
                                        joints[k] = q;
                                        true
                                    }
                                    None => false,
                                }
                            });
                        if !ok
                            || self.palm_blocked(s, palm, z)
                            || self.crosses_obstacles(s, palm, [x, y, z], spread, &joints)
                        {
                            continue;
                        }
                        out.push(ThreeFingerGrasp {
                            palm,
                            axes: [x, y, z],
                            spread,
                            joints,
                            pad_offsets: offsets,
                            assignment: order,
                        });
                        if first_only {
                            return out;
                        }
                    }
                }
            }
        }
        out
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{CloudInput, FeatureSettings, Sampling, Support};

    fn hand() -> ThreeFinger {
        ThreeFinger::new(ThreeFingerParams::EXAMPLE).unwrap()
    }

    /// A sphere of radius r on a Fibonacci lattice, exact normals.
    fn sphere(r: f64, n: usize) -> Surface {
        sphere_on(r, n, None)
    }

    /// [`sphere`] standing on `support`.
    fn sphere_on(r: f64, n: usize, support: Option<Support>) -> Surface {
        let golden = PI * (3.0 - 5f64.sqrt());
        let mut points = Vec::new();
        let mut normals = Vec::new();
        for i in 0..n {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let rho = (1.0 - z * z).sqrt();
            let t = golden * i as f64;
            let d = [rho * t.cos(), rho * t.sin(), z];
            points.push(d.map(|v| v * r));
            normals.push(d);
        }
        let input = CloudInput {
            points,
            normals: Some(normals),
            center_of_mass: Some([0.0; 3]),
            viewpoint: None,
            support,
            keep_out: Vec::new(),
        };
        Surface::from_input(&input, &Sampling::Count(n), &FeatureSettings::default()).unwrap()
    }

    #[test]
    fn a_pad_does_not_press_from_beneath_the_support_an_object_stands_on() {
        // A ball of 3 cm radius standing on the table z = -3 cm: a pad on its underside
        // would press from inside the table, though the contact itself lies above it.
        let (r, n) = (0.03, 400);
        let free = sphere(r, n);
        let standing = sphere_on(r, n, Some(Support::Plane([0.0, 0.0, 1.0, r])));
        let Surface::Cloud(c) = &standing else {
            unreachable!()
        };
        let h = hand();
        let radius = h.params.pad_radius;
        let beneath = |i: usize| c.points()[i].z + c.normal(i).z * radius < -r;
        let low: Vec<usize> = (0..c.len()).filter(|&i| beneath(i)).collect();
        // Sets with no pad beneath the table still reach (its top half, say).
        let high: Vec<usize> = (0..c.len()).filter(|&i| c.points()[i].z > 0.0).collect();
        let mut reached_standing = 0;
        for &a in high.iter().step_by(5) {
            for &b in high.iter().step_by(7) {
                for &k in high.iter().step_by(11) {
                    if a != b && b != k && a != k {
                        reached_standing += usize::from(h.reachable(&standing, &[a, b, k]));
                    }
                }
            }
        }
        assert!(reached_standing > 0, "nothing reached on the standing ball");
        let mut reached_free = 0;
        for &a in low.iter().step_by(4) {
            for b in (0..c.len()).step_by(7) {
                for k in (0..c.len()).step_by(11) {
                    if a == b || b == k || a == k {
                        continue;
                    }
                    let set = [a, b, k];
                    reached_free += usize::from(h.reachable(&free, &set));
                    assert!(!h.reachable(&standing, &set), "{set:?}");
                }
            }
        }
        assert!(
            reached_free > 0,
            "no set with a pad beneath the table is reached even free"
        );
    }

    fn nearest(s: &Surface, p: Vec3) -> usize {
        let Surface::Cloud(c) = s else { unreachable!() };
        (0..c.len())
            .min_by(|&a, &b| {
                (c.points()[a] - p)
                    .length()
                    .total_cmp(&(c.points()[b] - p).length())
            })
            .unwrap()
    }

    #[test]
    fn params_are_validated_with_the_field_named() {
        let err = |v: serde_json::Value| match ThreeFingerPlugin.build(&v) {
            Err(HandError::InvalidParam { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(err(serde_json::json!({"link1": 0})), "link1");
        assert_eq!(
            err(serde_json::json!({"spread_limits": [1, 0]})),
            "spread_limits"
        );
        assert_eq!(err(serde_json::json!({"palm": 1})), "palm");
        assert!(ThreeFingerPlugin.build(&serde_json::json!({})).is_ok());
    }

    #[test]
    fn three_contacts_around_a_sphere_are_held_and_fk_puts_every_tip_on_its_contact() {
        let h = hand();
        let s = sphere(0.05, 3000);
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        let set: Vec<usize> = (0..3)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / 3.0 + 0.2;
                nearest(&s, Vec3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.0))
            })
            .collect();
        let grasps = h.solve(c, &set, false);
        assert!(!grasps.is_empty(), "an equatorial triple must be reachable");
        assert!(h.reachable(&s, &set));
        let p = &h.params;
        for g in &grasps {
            assert!(within(g.spread, p.spread_limits));
            for k in 0..3 {
                let [q1, q2] = g.joints[k];
                assert!(within(q1, p.proximal_limits) && within(q2, p.distal_limits));
                assert!(g.pad_offsets[k].abs() <= p.pad_radius);
                let tip = g.contact_point(&h, k);
                let target = c.points()[set[g.assignment[k]]];
                assert!(
                    (tip - target).length() < 1e-4,
                    "finger {k}: tip {tip:?} is {:.2e} m from its contact",
                    (tip - target).length()
                );
            }
            // A right-handed palm frame facing the sphere's centre from outside.
            let [x, y, z] = g.axes;
            assert!((x.cross(y) - z).length() < 1e-9);
            assert!(z.dot(-g.palm) > 0.0);
        }
        let configs = h.configurations(&s, &set);
        assert_eq!(configs.len(), grasps.len());
        assert_eq!(configs[0].joints.len(), 7);
    }

    #[test]
    fn contacts_whose_normals_face_inwards_or_lie_on_one_side_are_not_reachable() {
        let h = hand();
        let s = sphere(0.03, 3000);
        // Three points close together on the top: the palm sits outside, but no pad can push
        // within the cone of such nearly parallel normals with these joint limits.
        let cap: Vec<usize> = [[0.0, 0.0, 1.0], [0.1, 0.0, 0.995], [0.0, 0.1, 0.995]]
            .iter()
            .map(|d| nearest(&s, Vec3::new(d[0], d[1], d[2]) * 0.03))
            .collect();
        assert!(!h.reachable(&s, &cap));
        // The equatorial triple that is held (the test above), with its normals turned
        // inwards: rejected before any search.
        let s = sphere(0.05, 3000);
        let set: Vec<usize> = (0..3)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / 3.0 + 0.2;
                nearest(&s, Vec3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.0))
            })
            .collect();
        assert!(h.reachable(&s, &set));
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        let mut flipped = c.clone();
        flipped.normals[0] = flipped.normals[0].iter().map(|&n| -n).collect();
        assert!(h.solve(&flipped, &set, true).is_empty());
        // A 2D contour is never reachable by a 3D hand.
        let contour = Surface::from_input(
            &crate::geometry::ObjectInput {
                contour: (0..40)
                    .map(|i| {
                        let a = i as f64 * 0.157;
                        [0.03 * a.cos(), 0.03 * a.sin()]
                    })
                    .collect(),
                center_of_mass: None,
            },
            &Sampling::default(),
            &FeatureSettings::default(),
        )
        .unwrap();
        assert!(!h.reachable(&contour, &[0, 13, 26]));
    }
    /// A random valid hand: links, bases, pads and limits drawn around the example's, the
    /// limits sometimes narrow, the joints' sometimes below 0.
    fn random_hand(rng: &mut crate::rng::SplitMix64) -> ThreeFinger {
        let mut limits = |lo: f64, hi: f64| {
            let a = rng.range(lo, hi);
            let b = rng.range(lo, hi);
            [a.min(b), a.max(b)]
        };
        let (spread, proximal, distal) = (limits(0.0, PI), limits(-PI, PI), limits(-PI, PI));
        let e = ThreeFingerParams::EXAMPLE;
        ThreeFinger::new(ThreeFingerParams {
            finger_base: e.finger_base * rng.range(0.5, 1.5),
            finger_separation: e.finger_separation * rng.range(0.5, 1.5),
            link1: e.link1 * rng.range(0.5, 1.5),
            link2: e.link2 * rng.range(0.5, 1.5),
            pad_radius: e.pad_radius * rng.range(0.5, 2.0),
            spread_limits: spread,
            proximal_limits: proximal,
            distal_limits: distal,
            ..e
        })
        .unwrap()
    }

    /// 200 random hands ([`random_hand`]) × 500 tips (ρ across the reach, heights from a
    /// fifth of it below the base to its whole above) with random normals, each given to `f`.
    fn for_random_tips(seed: u64, mut f: impl FnMut(&ThreeFinger, f64, f64, Vec3)) {
        let mut rng = crate::rng::SplitMix64::new(seed);
        for _ in 0..200 {
            let h = random_hand(&mut rng);
            let reach = h.params.link1 + h.params.link2;
            for _ in 0..500 {
                let (rho, height) = (rng.range(-reach, reach), rng.range(-0.2, 1.0) * reach);
                let normal =
                    Vec3::new(rng.normal(), rng.normal(), rng.normal()).normalize_or_zero();
                f(&h, rho, height, normal);
            }
        }
    }

    /// The tip of joints (q1, q2) in the finger's plane: along z and inward (towards −u).
    fn tip(p: &ThreeFingerParams, q1: f64, q2: f64) -> (f64, f64) {
        (
            p.link1 * q1.cos() + p.link2 * (q1 + q2).cos(),
            p.link1 * q1.sin() + p.link2 * (q1 + q2).sin(),
        )
    }

    #[test]
    fn the_finger_screen_takes_every_solution_the_exact_ik_finds() {
        let (mut found, mut refused) = (0, 0);
        for_random_tips(5, |h, rho, height, normal| {
            let (u, z) = (Vec3::X, Vec3::Z);
            let may = h.finger_may_reach(rho, height, normal.dot(z), normal.dot(u));
            if h.finger_ik(rho, height, u, z, normal).is_some() {
                found += 1;
                assert!(
                    may,
                    "rho {rho} h {height} normal {normal:?}: {:?}",
                    h.params
                );
            } else if !may {
                refused += 1;
            }
        });
        // Both kinds of case occur: the test sees solutions, and the screen does refuse.
        assert!(
            found > 1_000 && refused > 10_000,
            "{found} found, {refused} refused"
        );
    }

    #[test]
    fn every_solution_of_the_exact_ik_lies_in_its_heights_slice() {
        // Random hands, tips and normals: wherever the exact IK finds joints, the tip's ρ
        // lies within the slice of its height; and the slices are not the whole reach (they
        // refuse tips the IK would try).
        // `outside`: tips within the links' reach (the elbow's cosine in [−1, 1]) that the
        // slice refuses, so that it refuses more than the reach does.
        let (mut found, mut outside) = (0, 0);
        for_random_tips(11, |h, rho, height, normal| {
            let slice = tip_slice(&h.params, height);
            let inside = slice.is_some_and(|(lo, hi)| rho >= lo && rho <= hi);
            let p = &h.params;
            let c2 = (rho * rho + height * height - p.link1 * p.link1 - p.link2 * p.link2)
                / (2.0 * p.link1 * p.link2);
            if h.finger_ik(rho, height, Vec3::X, Vec3::Z, normal).is_some() {
                found += 1;
                assert!(inside, "rho {rho} h {height} {slice:?}: {:?}", h.params);
            } else if !inside && (-1.0..=1.0).contains(&c2) {
                outside += 1;
            }
        });
        assert!(
            found > 1_000 && outside > 10_000,
            "{found} found, {outside} outside"
        );
        // Tips put exactly at the limits by forward kinematics (0 and ±π among them): each
        // lies in its height's slice.
        for limits in [
            [0.0, 1.6],
            [0.0, PI],
            [-PI, 0.0],
            [-0.5, 0.5],
            [1.0, 1.0 + 1e-9],
        ] {
            for proximal in [limits, [-0.8, 2.44], [-PI, PI]] {
                let p = ThreeFingerParams {
                    distal_limits: limits,
                    proximal_limits: proximal,
                    ..ThreeFingerParams::EXAMPLE
                };
                for q1 in [proximal[0], proximal[1], 0.5 * (proximal[0] + proximal[1])] {
                    for q2 in [limits[0], limits[1], 0.5 * (limits[0] + limits[1])] {
                        let (along, inward) = tip(&p, q1, q2);
                        let slice = tip_slice(&p, along);
                        assert!(
                            slice.is_some_and(|(lo, hi)| -inward >= lo && -inward <= hi),
                            "limits {limits:?} {proximal:?} q {q1} {q2}: {slice:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_finger_screen_takes_solutions_at_the_limits_and_the_cone_edge() {
        // Joints exactly at their limits (0 and π included, where the screens' cosines are
        // flat), tips put there by forward kinematics, normals on the push cone's edge: the
        // exact IK may take or refuse them by a rounding, the screen must take every one it
        // takes.
        let (mut found, mut tried) = (0, 0);
        for limits in [
            [0.0, 1.6],
            [0.0, PI],
            [-PI, 0.0],
            [-0.5, 0.5],
            [1.0, 1.0 + 1e-9],
        ] {
            let h = ThreeFinger::new(ThreeFingerParams {
                distal_limits: limits,
                proximal_limits: limits,
                ..ThreeFingerParams::EXAMPLE
            })
            .unwrap();
            let p = h.params;
            for &q1 in &[limits[0], limits[1], 0.5 * (limits[0] + limits[1])] {
                for &q2 in &[limits[0], limits[1]] {
                    let (along, inward) = tip(&p, q1, q2);
                    let (u, z) = (Vec3::X, Vec3::Z);
                    let phi = q1 + q2;
                    let push = -z * phi.sin() - u * phi.cos();
                    // Normals whose inward direction is at the cone's half-angle from the push.
                    let side = push.cross(Vec3::Y).normalize_or_zero();
                    for turn in [-PUSH_CONE, 0.0, PUSH_CONE] {
                        let inward_n = push * turn.cos() + side * turn.sin();
                        let normal = -inward_n;
                        tried += 1;
                        // The tip lies `inward` towards −u: rho (outward along u) is its negative.
                        let rho = -inward;
                        if h.finger_ik(rho, along, u, z, normal).is_some() {
                            found += 1;
                            assert!(
                                h.finger_may_reach(rho, along, normal.dot(z), normal.dot(u)),
                                "limits {limits:?} q {q1} {q2} turn {turn}"
                            );
                        }
                    }
                }
            }
        }
        eprintln!("{found} of {tried} found by the exact IK");
        assert!(found > 10, "{found} of {tried} found by the exact IK");
    }

    #[test]
    fn screens_refuse_nothing_the_exact_tests_take() {
        // Random hands on spheres and boxes of random sizes: every grasp of every triple tried
        // is the same with and without the screens, and some triples are held.
        let mut rng = crate::rng::SplitMix64::new(9);
        let mut held = 0;
        for round in 0..12 {
            let h = random_hand(&mut rng);
            let r = rng.range(0.02, 0.08);
            let s = if round % 2 == 0 {
                sphere(r, 400)
            } else {
                let solid = crate::sim::SOLIDS[round % crate::sim::SOLIDS.len()];
                let cloud =
                    crate::sim::sample_cloud(solid.scaled(r / 0.04), 400, 0.0, None, &mut rng);
                let input = CloudInput {
                    normals: Some(cloud.normals),
                    ..cloud.input
                };
                Surface::from_input(&input, &Sampling::Count(400), &FeatureSettings::default())
                    .unwrap()
            };
            let Surface::Cloud(c) = &s else {
                unreachable!()
            };
            for _ in 0..300 {
                let set: Vec<usize> = (0..3).map(|_| rng.below(c.len())).collect();
                let screened = h.solve_screened(c, &set, false, true);
                assert_eq!(screened, h.solve_screened(c, &set, false, false), "{set:?}");
                held += usize::from(!screened.is_empty());
            }
        }
        assert!(held > 20, "{held} triples held");
    }
}

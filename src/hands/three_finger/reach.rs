//! Whether and how the three fingers reach a contact triple: the trig-free screens, each
//! finger's inverse kinematics, the palm's and the pads' clearance, the grasps of a triple.

use super::{
    PALM_HEIGHTS, PALM_TURNS, PUSH_CONE, SCAN_STEPS, ThreeFinger, ThreeFingerGrasp,
    ThreeFingerParams,
};
use crate::geometry::{CloudSurface, Vec3};
use crate::hands::within;
use std::f64::consts::PI;

/// How far (in cosines) a screen stays on the safe side of the exact test it stands in
/// front of: far above the rounding of either, so a screen never refuses what the exact test
/// would take.
pub(super) const SCREEN: f64 = 1e-7;

/// Trig-free necessary conditions of the joint and spread limits, computed once per hand,
/// that refuse most palm placements and finger solutions before any `atan2`, `acos` or
/// `sin_cos` ([`ThreeFinger::finger_may_reach`]). Each range is widened by [`SCREEN`], so a
/// screen only refuses what the exact test after it would refuse too: plans are unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Screens {
    /// The cosines of the bend (the elbow angle in [0, π]) for which the distal joint
    /// `+bend`, and `−bend`, may be within its limits; `None`: never.
    pub(super) distal: [Option<[f64; 2]>; 2],
    /// The proximal limits as the direction of their middle and the cosine of their half
    /// width (a joint angle within them lies within that of the middle); `None` when they
    /// span a whole turn.
    pub(super) proximal: Option<([f64; 2], f64)>,
    /// The cosines of a spread in [0, π] that may be within the spread limits.
    pub(super) spread: Option<[f64; 2]>,
    /// At each of [`PALM_HEIGHTS`], the tip offsets ρ (outward along the finger's plane) at
    /// which the joints may put a fingertip at that height ([`tip_slice`]; computed once
    /// with trigonometry, widened by 1e-7 of the links' length); `None`: at none. A finger
    /// whose contact lies outside has no solution there, whatever its normal.
    pub(super) slices: [Option<(f64, f64)>; 2],
    /// At each of [`PALM_HEIGHTS`] h, the most a contact may lie from its finger's base,
    /// squared: a tip reaches at most (l1 + l2)² − h² out from its base in its plane, and a
    /// contact lies off that plane by at most the pad's radius.
    pub(super) reach_squared: [f64; 2],
}

impl Screens {
    pub(super) fn new(p: &ThreeFingerParams) -> Self {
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
            reach_squared: PALM_HEIGHTS.map(|frac| {
                let reach = p.link1 + p.link2;
                reach * reach * (1.0 - frac * frac) + p.pad_radius.powi(2)
            }),
        }
    }

    /// Whether ρ may be a fingertip's at palm height `k` of [`PALM_HEIGHTS`].
    pub(super) fn in_slice(&self, k: usize, rho: f64) -> bool {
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
pub(super) fn tip_slice(p: &ThreeFingerParams, h: f64) -> Option<(f64, f64)> {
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

impl ThreeFinger {
    /// Joint values putting finger k's tip at `rho` outward from its base and `h` along z,
    /// with its pad pushing within [`PUSH_CONE`] of `-normal`: of the two elbow solutions, the
    /// first (distal joint curled inwards, then outwards) within the limits that does.
    pub(super) fn finger_ik(
        &self,
        rho: f64,
        h: f64,
        u: Vec3,
        z: Vec3,
        normal: Vec3,
    ) -> Option<[f64; 2]> {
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
    pub(super) fn finger_may_reach(&self, rho: f64, h: f64, nz: f64, nu: f64) -> bool {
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
    pub(super) fn reach_along(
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
    pub(super) fn palm_blocked(&self, s: &CloudSurface, palm: Vec3, z: Vec3) -> bool {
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
    pub(super) fn crosses_obstacles(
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
        let Some(triple) = self.triple(s, contacts) else {
            return out;
        };
        let turns = PALM_TURNS.map(f64::sin_cos);
        for order in [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ] {
            let [thumb, f1, f2] = order;
            let (pts, z) = (&triple.pts, triple.z);
            let mid = (pts[f1] + pts[f2]) * 0.5 - pts[thumb];
            let mid = mid - z * mid.dot(z);
            if mid.length() < 1e-9 {
                continue;
            }
            let x0 = mid.normalize();
            let y0 = z.cross(x0);
            for (st, ct) in turns {
                let x = x0 * ct + y0 * st;
                let turn = Turn {
                    order,
                    x,
                    y: z.cross(x),
                    t_max: mid.length() + self.params.link1 + self.params.link2,
                };
                if self.solve_turn(s, &triple, &turn, first_only, screened, &mut out) {
                    return out;
                }
            }
        }
        out
    }

    /// The contact triple's points, normals and the contact plane's normal (towards the
    /// center of mass); `None` when no grasp of it can work: the points in a line, a normal
    /// not away from the centroid within the plane, or a pad's outside (the contact moved
    /// by the pad's radius along the outward normal) beyond the support or in a keep-out box
    /// (under a box standing on a table, say: a pad presses from outside its contact).
    fn triple(&self, s: &CloudSurface, contacts: &[usize]) -> Option<Triple> {
        let [a, b, c] = contacts else {
            return None;
        };
        let pts = [s.points()[*a], s.points()[*b], s.points()[*c]];
        let normals = [s.normal(*a), s.normal(*b), s.normal(*c)];
        let g = (pts[0] + pts[1] + pts[2]) / 3.0;
        let mut z = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
        if z.length() < 1e-12 {
            return None;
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
            return None;
        }
        let obstacles = s.obstacles();
        let pad = self.params.pad_radius;
        if !obstacles.is_empty()
            && (0..3).any(|k| obstacles.hit_by_point(pts[k] + normals[k] * pad))
        {
            return None;
        }
        Some(Triple { pts, normals, z })
    }

    /// The grasps of one assignment of the fingers at one palm turn, pushed to `out`;
    /// whether to stop (`first_only` and one found).
    fn solve_turn(
        &self,
        s: &CloudSurface,
        triple: &Triple,
        turn: &Turn,
        first_only: bool,
        screened: bool,
        out: &mut Vec<ThreeFingerGrasp>,
    ) -> bool {
        let Triple { pts, normals, z } = *triple;
        let Turn { order, x, y, t_max } = *turn;
        let [thumb, f1, f2] = order;
        let p = &self.params;
        let w = p.finger_separation / 2.0;
        let reach = p.link1 + p.link2;
        // Finger 1's base is on the +y side: its contact too, or the fingers cross.
        if (pts[f1] - pts[f2]).dot(y) < 0.0 {
            return false;
        }
        // The thumb pushes along x·cos φ − z·sin φ for some φ: with no such direction
        // within the cone of its contact's inward normal, this palm turn cannot work.
        let nt = normals[thumb];
        let (thumb_nx, thumb_nz) = (nt.dot(x), nt.dot(z));
        if (thumb_nx.powi(2) + thumb_nz.powi(2)).sqrt() < PUSH_CONE.cos() {
            return false;
        }
        let spans = if screened {
            self.reach_spans(&pts, turn)
        } else {
            [Some((f64::NEG_INFINITY, f64::INFINITY)); 2]
        };
        if spans.iter().all(Option::is_none) {
            return false;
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
            // Palm centre m = thumb contact + t·x (in the contact plane). The spread each
            // finger's plane would need to hold its contact, as the angle of a line in
            // [0, π).
            // As a unit vector (cos, sin) with sin ≥ 0, so no angle is computed in the
            // scan; the bisector of two such vectors is their mean angle's.
            let need = |k: usize, side: f64| -> [f64; 2] {
                let r = pts[k] - (m + x * p.finger_base + y * (side * w));
                let (lon, lat) = (r.dot(x), side * r.dot(y));
                let l = (lon * lon + lat * lat).sqrt().max(1e-300);
                if lat < 0.0 {
                    [-lon / l, -lat / l]
                } else {
                    [lon / l, lat / l]
                }
            };
            // One spread for both: each finger's contact may then lie off its plane,
            // across its pad, by at most the pad's radius.
            let Some([cs, sn]) = bisector(need(f1, 1.0), need(f2, -1.0)) else {
                continue;
            };
            let Some(fit) = self.finger_planes(&pts, order, m, [x, y, z], [cs, sn]) else {
                continue;
            };
            if screened
                && self
                    .screens
                    .spread
                    .is_none_or(|[lo, hi]| cs < lo || cs > hi)
            {
                continue;
            }
            // The spread's angle, once some height passes the screens.
            let mut spread = None;
            for (hk, (frac, thumb_may)) in PALM_HEIGHTS.into_iter().zip(thumb_may).enumerate() {
                let h = frac * reach;
                let palm = m - z * h;
                let mut joints = [[0.0; 2]; 3];
                let may = thumb_may
                    && (!screened
                        || (1..3).all(|k| {
                            let n = normals[order[k]];
                            self.screens.in_slice(hk, fit.rho[k])
                                && self.finger_may_reach(
                                    fit.rho[k],
                                    h,
                                    n.dot(z),
                                    n.dot(fit.planes[k]),
                                )
                        }));
                if !may {
                    continue;
                }
                let spread = *spread.get_or_insert_with(|| sn.atan2(cs));
                let ok = within(spread, p.spread_limits)
                    && (0..3).all(|k| {
                        match self.finger_ik(fit.rho[k], h, fit.planes[k], z, normals[order[k]]) {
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
                    pad_offsets: fit.offsets,
                    assignment: order,
                });
                if first_only {
                    return true;
                }
            }
        }
        false
    }

    /// The palm positions t at which every finger's contact may be within its reach at each
    /// palm height ([`ThreeFinger::reach_along`]). The thumb's tip is at ρ = t − finger_base
    /// for t in [0, t_max]: a height whose slice ([`tip_slice`]) misses that range is none
    /// of this turn's.
    fn reach_spans(&self, pts: &[Vec3; 3], turn: &Turn) -> [Option<(f64, f64)>; 2] {
        let p = &self.params;
        let Turn { order, x, y, t_max } = *turn;
        let [thumb, f1, f2] = order;
        let w = p.finger_separation / 2.0;
        let rho_span = (-p.finger_base, t_max - p.finger_base);
        let margin = 1e-9 * (t_max + p.finger_base);
        std::array::from_fn::<_, 2, _>(|hk| {
            self.screens.slices[hk]
                .filter(|&(lo, hi)| hi >= rho_span.0 - margin && lo <= rho_span.1 + margin)
                .and_then(|_| {
                    let d2 = self.screens.reach_squared[hk];
                    self.reach_along(*pts, thumb, [(f1, w), (f2, -w)], x, y, d2)
                })
        })
    }

    /// With the palm centre at `m` and the fingers spread by the unit vector `spread`
    /// (cos, sin): each finger's plane, its contact's distance out along it and (fingers 1
    /// and 2) off it; `None` when a contact lies off its plane by more than the pad's radius
    /// (the thumb's plane holds its contact by construction).
    fn finger_planes(
        &self,
        pts: &[Vec3; 3],
        order: [usize; 3],
        m: Vec3,
        [x, y, z]: [Vec3; 3],
        [cs, sn]: [f64; 2],
    ) -> Option<Planes> {
        let mut fit = Planes {
            rho: [0.0; 3],
            offsets: [0.0; 3],
            planes: [Vec3::ZERO; 3],
        };
        let ([bx, by], [ux, uy]) = self.base_and_direction_cs(0, cs, sn);
        fit.planes[0] = x * ux + y * uy;
        fit.rho[0] = (pts[order[0]] - (m + x * bx + y * by)).dot(fit.planes[0]);
        for k in 1..3 {
            let ([bx, by], [ux, uy]) = self.base_and_direction_cs(k, cs, sn);
            let u = x * ux + y * uy;
            let r = pts[order[k]] - (m + x * bx + y * by);
            fit.planes[k] = u;
            fit.rho[k] = r.dot(u);
            fit.offsets[k] = r.dot(z.cross(u));
            if fit.offsets[k].abs() > self.params.pad_radius {
                return None;
            }
        }
        Some(fit)
    }
}

/// A contact triple ([`ThreeFinger::triple`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Triple {
    pub(super) pts: [Vec3; 3],
    pub(super) normals: [Vec3; 3],
    /// The contact plane's normal, towards the center of mass.
    pub(super) z: Vec3,
}

/// One palm turn of one assignment of the fingers to a triple ([`ThreeFinger::solve_turn`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Turn {
    /// Which contact the thumb, finger 1 and finger 2 take.
    pub(super) order: [usize; 3],
    /// The palm's axes in the contact plane: x from the thumb towards the fingers.
    pub(super) x: Vec3,
    pub(super) y: Vec3,
    /// The farthest palm position along x scanned.
    pub(super) t_max: f64,
}

/// Each finger's plane at one palm position ([`ThreeFinger::finger_planes`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Planes {
    pub(super) rho: [f64; 3],
    pub(super) offsets: [f64; 3],
    pub(super) planes: [Vec3; 3],
}

/// The bisector of two lines through the origin given as unit vectors with sin ≥ 0 (lines,
/// not directions: two lines near 0 and near π are alike), as such a vector; `None` when
/// they are perpendicular.
fn bisector([c1, s1]: [f64; 2], [c2, s2]: [f64; 2]) -> Option<[f64; 2]> {
    let (c2, s2) = if c1 * c2 + s1 * s2 < 0.0 {
        (-c2, -s2)
    } else {
        (c2, s2)
    };
    let (mut cs, mut sn) = (c1 + c2, s1 + s2);
    if sn < 0.0 {
        (cs, sn) = (-cs, -sn);
    }
    let l = (cs * cs + sn * sn).sqrt();
    if l < 1e-9 {
        None
    } else {
        Some([cs / l, sn / l])
    }
}

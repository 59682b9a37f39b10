//! Analytic grasp quality: force closure with Coulomb friction and the Ferrari–Canny ε.
//!
//! 2D: each hard-finger contact contributes the two edges of its friction cone, `n ± μ t`
//! (unit normal component, so the sum of normal forces is bounded: the L1 metric), as wrenches
//! `(fx, fy, τ / R)` about the center of mass, τ scaled by R so that ε is scale invariant.
//!
//! 3D: each contact is a soft finger. Its friction cone is approximated by 8 edges
//! `n + μ (cos θ_k t + sin θ_k b)`; each edge wrench `(f, ((p − c) × f + s_k γ n) / R)` also
//! carries a torsional moment about the normal of alternating sign `s_k = ±1`, with
//! `γ = (2/3) μ a` for a pad of radius `a =` [`PAD_RADIUS`] under uniform pressure. Two hard
//! point contacts can never resist a torque about the line between them; two soft pads can,
//! as a parallel jaw does. The 6-D hull is handled by [`super::wrench`].

use super::Vec2;
use parry3d_f64::math::Vector as Vec3;
use serde::{Deserialize, Serialize};

/// Quality of a contact set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// Whether the contacts can resist any external wrench. In a plan, only when the planner
    /// can vouch for it: in 3D every contact on a seen point (not a mirrored hidden side)
    /// and force closure still with each friction cone narrowed by the spread of the normals
    /// around its contact.
    pub force_closure: bool,
    /// Ferrari–Canny ε (L1): radius of the largest wrench-space ball around the origin inside
    /// the hull of the primitive wrenches; 0 when the origin is not strictly inside.
    pub epsilon: f64,
    /// How far the force closure is to be trusted, 0 to 1 (0 when the set is not force
    /// closure on the estimated normals): the friction margin (1 − the least share of μ that
    /// still closes) times the geometric mean, over the contacts, of how well each normal is
    /// known (1 − its neighbourhood's normal spread over the cone's half-angle; halved on a
    /// mirrored, unseen point). A contour's normals are its own: only the margin counts.
    #[serde(default)]
    pub confidence: f64,
    /// A two-contact grasp on a cloud: gravity's lever about the line through its contacts,
    /// metres — how far the center of mass lies from that line across the direction of
    /// gravity (against the `support` plane's normal; without a support, any direction may
    /// be gravity's and this is the center's distance from the line, the most it can be).
    /// The pads' torsional friction must hold the object's weight times it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lever: Option<f64>,
}

/// Radius of a finger pad for the torsional friction of 3D soft contacts, metres.
pub const PAD_RADIUS: f64 = 0.005;

/// Friction-cone edges per contact in 3D.
pub const CONE_EDGES: usize = 8;

/// Primitive 6-D wrenches of soft contacts given as (point, inward unit normal).
pub fn wrenches_3d(contacts: &[(Vec3, Vec3)], com: Vec3, radius: f64, mu: f64) -> Vec<[f64; 6]> {
    wrenches_3d_each(contacts, com, radius, |_| mu)
}

/// [`wrenches_3d`] with a friction coefficient per contact (`mu(k)` for contact `k`); a
/// contact of friction 0 pushes along its normal only.
pub fn wrenches_3d_each(
    contacts: &[(Vec3, Vec3)],
    com: Vec3,
    radius: f64,
    mu: impl Fn(usize) -> f64,
) -> Vec<[f64; 6]> {
    let r = if radius > 0.0 { radius } else { 1.0 };
    let mut out = Vec::with_capacity(CONE_EDGES * contacts.len());
    for (k, &(p, n)) in contacts.iter().enumerate() {
        let mu = mu(k);
        let gamma = 2.0 / 3.0 * mu * PAD_RADIUS;
        let n = n.normalize_or_zero();
        let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
        let t = n.cross(helper).normalize_or_zero();
        let b = n.cross(t);
        let arm = p - com;
        for k in 0..CONE_EDGES {
            let theta = std::f64::consts::TAU * k as f64 / CONE_EDGES as f64;
            let f = n + (t * theta.cos() + b * theta.sin()) * mu;
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let tau = (arm.cross(f) + n * (sign * gamma)) / r;
            out.push([f.x, f.y, f.z, tau.x, tau.y, tau.z]);
        }
    }
    out
}

/// Force closure and ε of 3D soft contacts given as (point, inward unit normal).
pub fn quality_3d(contacts: &[(Vec3, Vec3)], com: Vec3, radius: f64, mu: f64) -> Quality {
    let w = wrenches_3d(contacts, com, radius, mu);
    let epsilon = super::wrench::epsilon(&w);
    Quality {
        lever: None,
        force_closure: epsilon > 0.0,
        epsilon,
        confidence: if epsilon > 0.0 { 1.0 } else { 0.0 },
    }
}

/// The friction margin of a force-closure set: 1 − the least share t of μ at which
/// `closes(t · μ)` still holds (bisection, 1/64 resolution); 1 when it closes without
/// friction, 0 when it does not close at μ.
pub fn friction_margin(mu: f64, closes: impl Fn(f64) -> bool) -> f64 {
    if !closes(mu) {
        return 0.0;
    }
    if closes(0.0) {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..6 {
        let mid = 0.5 * (lo + hi);
        if closes(mid * mu) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    1.0 - hi
}

/// Primitive wrenches of contacts given as (point, inward unit normal).
pub fn wrenches_2d(contacts: &[(Vec2, Vec2)], com: Vec2, radius: f64, mu: f64) -> Vec<[f64; 3]> {
    let r = if radius > 0.0 { radius } else { 1.0 };
    let mut out = Vec::with_capacity(2 * contacts.len());
    for &(p, n) in contacts {
        let t = Vec2::new(-n.y, n.x);
        for sign in [1.0, -1.0] {
            let f = n + t * (sign * mu);
            let arm = p - com;
            out.push([f.x, f.y, arm.perp_dot(f) / r]);
        }
    }
    out
}

/// Nguyen's test for two contacts: the line between them lies strictly inside both friction
/// cones (half-angle atan μ).
pub fn force_closure_antipodal(a: (Vec2, Vec2), b: (Vec2, Vec2), mu: f64) -> bool {
    let d = b.0 - a.0;
    if d.length() == 0.0 || mu <= 0.0 {
        return false;
    }
    let half = mu.atan();
    super::angle_between(a.1, d) < half && super::angle_between(b.1, -d) < half
}

/// Ferrari–Canny ε of a set of wrenches: the smallest distance from the origin to a facet of
/// their convex hull (parry's 3D hull), or 0 when the origin is not strictly inside.
pub fn ferrari_canny_l1(wrenches: &[[f64; 3]]) -> f64 {
    let pts: Vec<Vec3> = wrenches
        .iter()
        .map(|w| Vec3::new(w[0], w[1], w[2]))
        .collect();
    let Ok((vertices, faces)) = parry3d_f64::transformation::try_convex_hull(&pts) else {
        return 0.0;
    };
    if faces.len() < 4 || vertices.len() < 4 {
        return 0.0;
    }
    let interior = vertices.iter().copied().sum::<Vec3>() / vertices.len() as f64;
    let mut eps = f64::INFINITY;
    for f in &faces {
        let a = vertices[f[0] as usize];
        let b = vertices[f[1] as usize];
        let c = vertices[f[2] as usize];
        let mut n = (b - a).cross(c - a);
        let len = n.length();
        if len < 1e-14 {
            continue;
        }
        n /= len;
        if n.dot(interior - a) > 0.0 {
            n = -n;
        }
        // Distance from the origin to the facet plane, positive when the origin is inside.
        eps = eps.min(n.dot(a));
    }
    if eps.is_finite() && eps > 1e-12 {
        eps
    } else {
        0.0
    }
}

/// Force closure and ε of contacts given as (point, inward unit normal).
pub fn quality_2d(contacts: &[(Vec2, Vec2)], com: Vec2, radius: f64, mu: f64) -> Quality {
    let w = wrenches_2d(contacts, com, radius, mu);
    let epsilon = ferrari_canny_l1(&w);
    let force_closure = if contacts.len() == 2 {
        force_closure_antipodal(contacts[0], contacts[1], mu)
    } else {
        epsilon > 0.0
    };
    Quality {
        lever: None,
        force_closure,
        epsilon,
        confidence: if force_closure { 1.0 } else { 0.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn on_circle(a: f64) -> (Vec2, Vec2) {
        let p = Vec2::new(a.cos(), a.sin()) * 0.05;
        (p, -p.normalize())
    }

    #[test]
    fn opposite_points_of_a_circle_are_force_closure() {
        let a = on_circle(0.3);
        let b = on_circle(0.3 + std::f64::consts::PI);
        let q = quality_2d(&[a, b], Vec2::ZERO, 0.05, 0.5);
        assert!(q.force_closure);
        assert!(q.epsilon > 0.0);
        // The hull criterion agrees with Nguyen's test.
        assert!(ferrari_canny_l1(&wrenches_2d(&[a, b], Vec2::ZERO, 0.05, 0.5)) > 0.0);
    }

    #[test]
    fn two_points_on_one_side_of_a_square_are_not() {
        let n = Vec2::new(0.0, 1.0);
        let a = (Vec2::new(-0.01, -0.02), n);
        let b = (Vec2::new(0.01, -0.02), n);
        let q = quality_2d(&[a, b], Vec2::ZERO, 0.03, 0.5);
        assert!(!q.force_closure);
        assert_eq!(q.epsilon, 0.0);
    }

    fn on_sphere(lat: f64, lon: f64) -> (Vec3, Vec3) {
        let d = Vec3::new(lat.cos() * lon.cos(), lat.sin(), lat.cos() * lon.sin());
        (d * 0.04, -d)
    }

    #[test]
    fn three_fingers_around_a_sphere_s_equator_are_force_closure_in_3d() {
        let tau = std::f64::consts::TAU;
        let grasp: Vec<_> = (0..3)
            .map(|k| on_sphere(0.0, tau * k as f64 / 3.0))
            .collect();
        let q = quality_3d(&grasp, Vec3::ZERO, 0.04, 0.5);
        assert!(q.force_closure && q.epsilon > 0.0, "{q:?}");
        // Frictionless, three equatorial contacts cannot hold the sphere up.
        assert!(!quality_3d(&grasp, Vec3::ZERO, 0.04, 0.0).force_closure);
    }

    #[test]
    fn three_contacts_on_one_face_of_a_box_are_not() {
        let n = Vec3::new(0.0, 0.0, -1.0);
        let grasp = [
            (Vec3::new(-0.01, -0.01, 0.02), n),
            (Vec3::new(0.01, -0.01, 0.02), n),
            (Vec3::new(0.0, 0.01, 0.02), n),
        ];
        let q = quality_3d(&grasp, Vec3::ZERO, 0.035, 0.5);
        assert!(!q.force_closure);
        assert_eq!(q.epsilon, 0.0);
    }

    #[test]
    fn two_soft_pads_across_a_box_are_force_closure_and_two_far_off_axis_are_not() {
        let across = [
            (Vec3::new(-0.02, 0.0, 0.0), Vec3::X),
            (Vec3::new(0.02, 0.0, 0.0), -Vec3::X),
        ];
        assert!(quality_3d(&across, Vec3::ZERO, 0.035, 0.5).force_closure);
        // The line between the contacts leaves both friction cones (half-angle 26.6°).
        let skewed = [
            (Vec3::new(-0.02, -0.02, 0.0), Vec3::X),
            (Vec3::new(0.02, 0.02, 0.0), -Vec3::X),
        ];
        assert!(!quality_3d(&skewed, Vec3::ZERO, 0.035, 0.5).force_closure);
    }

    #[test]
    fn friction_sets_the_antipodal_limit() {
        // Contacts whose line makes 20° with the normals: closure iff atan μ > 20°.
        let tilt = 20f64.to_radians();
        let n = Vec2::new(tilt.cos(), tilt.sin());
        let a = (Vec2::new(-0.02, 0.0), n);
        let b = (Vec2::new(0.02, 0.0), -n);
        assert!(force_closure_antipodal(a, b, 0.5));
        assert!(!force_closure_antipodal(a, b, 0.3));
        assert!(!force_closure_antipodal(a, b, 0.0));
    }

    #[test]
    fn three_fingers_around_a_circle_close_and_beat_a_crowded_set() {
        let spread: Vec<_> = (0..3).map(|k| on_circle(k as f64 * 2.094)).collect();
        let crowded: Vec<_> = [0.0, 0.3, 0.6].iter().map(|&a| on_circle(a)).collect();
        let q1 = quality_2d(&spread, Vec2::ZERO, 0.05, 0.5);
        let q2 = quality_2d(&crowded, Vec2::ZERO, 0.05, 0.5);
        assert!(q1.force_closure);
        assert!(!q2.force_closure);
        assert!(q1.epsilon > q2.epsilon);
    }
}

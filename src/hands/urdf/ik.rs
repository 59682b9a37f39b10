//! Inverse kinematics per contact set: damped least squares over the palm's pose and the
//! independent joints from several seeds, and the collision tests of a solution.

use super::{Motion, PAD_CONE, UrdfHand};
use crate::geometry::Surface;
use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3,
};

/// Damped least-squares iterations per seed.
pub(super) const IK_ITERATIONS: usize = 60;
/// Weight of a pad's normal error (radians) against a contact's distance (metres): one
/// radian counts as 2 cm.
pub(super) const NORMAL_WEIGHT: f64 = 0.02;
/// Turns about the line between two fingers' contacts a two-finger seed tries.
pub(super) const LINE_TURNS: usize = 4;

/// A contact the IK aims a finger at: the point and the surface's inward normal there.
pub(super) type Target = (Point3<f64>, Vector3<f64>);

impl UrdfHand {
    /// The contact points the hand puts on `targets` (with inward normals `inward`) from
    /// `palm` and `q`: the stacked residual (distances, and weighted normal errors).
    pub(super) fn residual(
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
    pub(super) fn accepts(&self, palm: &Isometry3<f64>, q: &[f64], targets: &[Target]) -> bool {
        let cone = PAD_CONE.cos();
        targets.iter().enumerate().all(|(f, (c, inward))| {
            let (p, m) = self.finger_frame(f, q, palm);
            (p - c).norm() <= self.params.ik_tolerance && m.dot(inward) >= cone
        })
    }

    /// Seeds: palm poses fitted to the contacts at a few joint vectors.
    pub(super) fn seeds(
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
    pub(super) fn solve(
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
    pub(super) fn step(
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
    pub(super) fn apply(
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
    pub(super) fn targets(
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
    pub(super) fn palm_clear(
        &self,
        surface: &Surface,
        palm: &Isometry3<f64>,
        targets: &[Target],
    ) -> bool {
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
    /// `ik_tolerance` + [`SHRINK`](crate::hands::urdf_collision::SHRINK) inside it, unless the
    /// body is on a finger and the point lies within
    /// [`PAD_CLEAR`](crate::hands::urdf_collision::PAD_CLEAR) of that finger's contact and not that
    /// much behind its pad's plane: the surface the pad presses) or across the support plane
    /// or a keep-out box. Contours are not checked (the palm is above their
    /// plane).
    pub(super) fn collides(&self, surface: &Surface, palm: &Isometry3<f64>, q: &[f64]) -> bool {
        use crate::geometry::Vec3;
        use crate::hands::urdf_collision::{PAD_CLEAR, SHRINK};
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

    pub(super) fn within_span(&self, targets: &[Target]) -> bool {
        targets.iter().enumerate().all(|(a, (pa, _))| {
            targets[a + 1..]
                .iter()
                .all(|(pb, _)| (pa - pb).norm() <= self.span)
        })
    }

    /// Solutions from every seed (stopping at the first with `first`).
    pub(super) fn solutions(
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
}

/// The rigid motion that best takes the `local` contact points (and, a little, their pad
/// normals) onto the targets (points and inward normals): Kabsch on the points and on
/// points a short way along the normals.
pub(super) fn fit(local: &[(Point3<f64>, Vector3<f64>)], targets: &[Target]) -> Isometry3<f64> {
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

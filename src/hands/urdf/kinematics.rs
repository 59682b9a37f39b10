//! Forward kinematics: joint values to each finger's frames and the collision bodies'
//! poses; the opening range and the span measured from the joint ranges.

use super::{Motion, Source, UrdfHand};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;

impl UrdfHand {
    /// The opening range, the span and each joint's distance to the fingertip, from the
    /// joint ranges: every independent joint at 9 shares of its range together, then 2,000
    /// seeded random joint vectors.
    pub(super) fn measure(&mut self) {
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
    pub(super) fn at_shares(&self, shares: &[f64]) -> Vec<f64> {
        self.independent
            .iter()
            .zip(shares)
            .map(|(&j, &s)| {
                let [lo, hi] = self.range(j);
                lo + s * (hi - lo)
            })
            .collect()
    }

    pub(super) fn range(&self, j: usize) -> [f64; 2] {
        match self.joints[j].motion {
            Motion::Continuous => [-std::f64::consts::PI, std::f64::consts::PI],
            _ => self.joints[j].limits,
        }
    }

    /// The value of movable joint `j` given the independent values `q`.
    pub(super) fn value(&self, j: usize, q: &[f64]) -> f64 {
        match self.joints[j].source {
            Source::Independent { index } => q[index],
            Source::Mimic {
                index,
                multiplier,
                offset,
            } => multiplier * q[index] + offset,
        }
    }

    pub(super) fn motion(&self, j: usize, q: &[f64]) -> Isometry3<f64> {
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
    pub(super) fn finger_frame(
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

    /// Each finger's frame after each of its movable joints, the palm at `palm`.
    pub(super) fn chain_frames(
        &self,
        palm: &Isometry3<f64>,
        q: &[f64],
    ) -> Vec<Vec<Isometry3<f64>>> {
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
    pub(super) fn body_poses(
        &self,
        palm: &Isometry3<f64>,
        frames: &[Vec<Isometry3<f64>>],
    ) -> Vec<(&crate::hands::urdf_collision::Body, Isometry3<f64>)> {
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

    /// The independent joints' values from named joint values (those not named at 0).
    pub(super) fn named(&self, joints: &BTreeMap<String, f64>) -> Vec<f64> {
        self.independent
            .iter()
            .map(|&j| joints.get(&self.joints[j].name).copied().unwrap_or(0.0))
            .collect()
    }
}

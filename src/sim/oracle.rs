//! Whether the Franka hand can lift an object at all: an antipodal search on the true mesh,
//! its candidates judged by physics ([`super::physics`]).
//!
//! The planner plays no part. Pairs of mesh points that face each other across less than
//! the hand's opening: a point drawn over the surface, the second where a ray from it along
//! its inward normal leaves the object, kept when that normal is within the friction cone
//! of the line between them. For each pair, hands turned about that line and pushed to a
//! few depths, kept when the open hand fits (no box in the object or below the table);
//! then simulated, the smallest gravity lever first, at most 4 poses per pair and near-repeats
//! (within 5 mm, approach and closing line within 20°) skipped, until one
//! lifts or the budget is spent. When none lifts, no grasp of this hand lifts the object as
//! far as the search can tell: that tells "no grasp exists" from "the planner found none".

use super::mesh::MeshObject;
use super::physics::{FrankaHand, JawGrasp, JudgeSettings, JudgedObject};
use crate::geometry::Vec3;
use crate::rng::SplitMix64;
use rapier3d_f64::glamx::DMat3;
use rapier3d_f64::prelude::Rotation;
use serde::{Deserialize, Serialize};

/// How hard the search looks.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    /// Surface points drawn as a pair's first point.
    pub draws: usize,
    /// Turns of the hand about a pair's line (evenly spaced, the first nearest to coming
    /// from above).
    pub turns: usize,
    /// How deep the pair sits between the pads: its distance from the grasp target towards
    /// the palm, metres (the pads reach 7 mm past the target and 47 mm behind it).
    pub depths: Vec<f64>,
    /// The pair's width must stay this far under the hand's opening, metres.
    pub clearance: f64,
    /// Friction coefficient of the cone the second normal must lie in.
    pub mu: f64,
    /// Most candidates simulated.
    pub simulations: usize,
    /// How each candidate is simulated.
    pub judge: JudgeSettings,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            draws: 600,
            turns: 8,
            depths: vec![0.02, 0.01, 0.03, 0.0],
            clearance: 0.005,
            mu: 0.5,
            simulations: 48,
            judge: JudgeSettings::default(),
        }
    }
}

/// What the search found.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Search {
    /// Antipodal pairs within the opening.
    pub pairs: usize,
    /// Hand poses on them that fit.
    pub fitting: usize,
    /// Poses simulated.
    pub simulated: usize,
    /// The first pose that lifted the object: `[x, y, z]` and `[w, x, y, z]`.
    pub lifted: Option<(Vec<f64>, Vec<f64>)>,
    /// Its pair of points on the mesh.
    pub contacts: Option<[[f64; 3]; 2]>,
}

impl Search {
    /// Whether a lifting grasp was found.
    pub fn graspable(&self) -> bool {
        self.lifted.is_some()
    }
}

/// A fitting pose and how promising it is.
struct Candidate {
    grasp: JawGrasp,
    /// Which pair it is on (0 for the first).
    pair_index: usize,
    pair: [Vec3; 2],
    approach: Vec3,
    lever: f64,
}

/// Searches `object` (decomposed as `judged`) for a grasp of `hand` that lifts it.
pub fn search(
    object: &MeshObject,
    judged: &JudgedObject,
    hand: &FrankaHand,
    settings: &SearchSettings,
    rng: &mut SplitMix64,
) -> Search {
    let widest = hand.max_opening - settings.clearance;
    let cone = 1.0 / (1.0 + settings.mu * settings.mu).sqrt();
    let com = object.center_of_mass();
    let mut pairs = 0;
    let mut candidates = Vec::new();
    let down = Vec3::new(0.0, 0.0, -1.0);
    for _ in 0..settings.draws {
        let (p, n) = object.sample(rng);
        let inward = -n;
        let Some((width, m)) = object.cast(p, inward, widest) else {
            continue;
        };
        // The second contact pushes back along the line: its outward normal points along it.
        if width < 1e-3 || m.dot(inward) < cone {
            continue;
        }
        let pair_index = pairs;
        pairs += 1;
        let center = p + inward * (width * 0.5);
        let x = inward;
        // Gravity's torque about the closing line, per unit weight.
        let lever = (com - center).cross(Vec3::Z).dot(x).abs();
        // Turns about x, starting from the approach nearest to straight down.
        let start = {
            let d = down - x * down.dot(x);
            if d.length() > 1e-6 {
                d.normalize()
            } else {
                x.any_orthonormal_vector()
            }
        };
        let side = x.cross(start);
        for t in 0..settings.turns {
            let angle = std::f64::consts::TAU * t as f64 / settings.turns as f64;
            let z = start * angle.cos() + side * angle.sin();
            let y = z.cross(x);
            let rotation = Rotation::from_mat3(&DMat3::from_cols(x, y, z));
            for &depth in &settings.depths {
                let grasp = JawGrasp {
                    position: center + z * depth,
                    rotation,
                };
                if judged.fit(hand, &grasp).is_ok() {
                    candidates.push(Candidate {
                        grasp,
                        pair_index,
                        pair: [p, p + inward * width],
                        approach: z,
                        lever,
                    });
                }
            }
        }
    }
    let fitting = candidates.len();
    candidates.sort_by(|a, b| a.lever.total_cmp(&b.lever));
    let mut tried: Vec<&Candidate> = Vec::new();
    let mut lifted = None;
    let mut contacts = None;
    // At most this many poses per pair, so that the budget spreads over several pairs.
    const PER_PAIR: usize = 4;
    let mut per_pair = vec![0usize; pairs];
    let closing = |c: &Candidate| c.grasp.rotation * Vec3::X;
    for c in &candidates {
        if tried.len() >= settings.simulations {
            break;
        }
        let repeat = per_pair[c.pair_index] >= PER_PAIR
            || tried.iter().any(|t| {
                (t.grasp.position - c.grasp.position).length() < 0.005
                    && t.approach.dot(c.approach) > 0.94
                    && closing(t).dot(closing(c)).abs() > 0.94
            });
        if repeat {
            continue;
        }
        per_pair[c.pair_index] += 1;
        tried.push(c);
        // Every candidate fits: only the simulation is left.
        if judged.lift(hand, &c.grasp, &settings.judge).lifted() {
            let r = c.grasp.rotation;
            lifted = Some((
                c.grasp.position.to_array().to_vec(),
                vec![r.w, r.x, r.y, r.z],
            ));
            contacts = Some(c.pair.map(|v| v.to_array()));
            break;
        }
    }
    Search {
        pairs,
        fitting,
        simulated: tried.len(),
        lifted,
        contacts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn search_box(x: f64, y: f64, z: f64) -> Search {
        let object = MeshObject::cuboid("box", [x, y, z]);
        let judged = JudgedObject::new(&object);
        search(
            &object,
            &judged,
            &FrankaHand::URDF,
            &SearchSettings::default(),
            &mut SplitMix64::new(3),
        )
    }

    #[test]
    fn a_brick_the_hand_spans_has_a_grasp_that_lifts() {
        let found = search_box(0.05, 0.05, 0.10);
        assert!(found.graspable(), "{found:?}");
        // The lifting pose really lifts.
        let (p, r) = found.lifted.expect("found");
        let grasp = JawGrasp::from_pose(&p, &r).expect("a pose");
        let object = MeshObject::cuboid("box", [0.05, 0.05, 0.10]);
        let outcome =
            JudgedObject::new(&object).judge(&FrankaHand::URDF, &grasp, &JudgeSettings::default());
        assert!(outcome.lifted(), "{outcome:?}");
    }

    #[test]
    fn a_box_wider_than_the_hand_every_way_has_none() {
        // 10 × 10 × 10 cm: no pair of faces within the 8 cm opening.
        let found = search_box(0.10, 0.10, 0.10);
        assert_eq!(found.pairs, 0, "{found:?}");
        assert!(!found.graspable());
    }

    #[test]
    fn a_flat_slab_only_its_edges_could_be_taken_by_and_the_table_is_in_the_way() {
        // 12 × 12 × 1 cm lying flat: across its thickness one pad would be under the table,
        // across its sides it is too wide.
        let found = search_box(0.12, 0.12, 0.01);
        assert!(found.pairs > 0, "{found:?}");
        assert!(!found.graspable(), "{found:?}");
    }
}

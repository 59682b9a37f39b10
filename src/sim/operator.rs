//! A scripted operator: on a shape it picks the reachable force-closure set with the best ε.

use super::shapes::{Shape, ShapeKind};
use crate::geometry::{FeatureSettings, ObjectInput, Quality, Sampling, Surface};
use crate::hands::Hand;
use crate::rng::SplitMix64;
use crate::training::{Label, TrainingExample};

/// Chooses, among every pair of the shape's vertices, the reachable force-closure pair with
/// the largest Ferrari–Canny ε at friction `mu`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptedOperator {
    /// Friction coefficient the operator judges closure with.
    pub mu: f64,
}

/// A grasp the operator chose.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Indices into the shape's contour.
    pub contacts: Vec<usize>,
    /// Its quality.
    pub quality: Quality,
}

impl Default for ScriptedOperator {
    fn default() -> Self {
        Self { mu: 0.5 }
    }
}

impl ScriptedOperator {
    /// The best grasp on `shape` for a two-finger `hand`, or None when no reachable pair is
    /// force closure (or the hand has other than two fingers).
    pub fn demonstrate(&self, hand: &dyn Hand, shape: &Shape) -> Option<Demonstration> {
        if hand.fingers() != 2 {
            return None;
        }
        let object = ObjectInput {
            contour: shape.contour.clone(),
            center_of_mass: None,
        };
        // One sample per vertex: the shapes are already at equal arc length.
        let surface = Surface::from_input(
            &object,
            &Sampling::Count(shape.contour.len()),
            &FeatureSettings::default(),
        )
        .ok()?;
        let z = surface.len();
        let span = hand.span();
        let mut best: Option<(Vec<usize>, Quality)> = None;
        for i in 0..z {
            for j in i + 1..z {
                if surface.distance(i, j) > span {
                    continue;
                }
                let set = [i, j];
                if !hand.reachable(&surface, &set) {
                    continue;
                }
                let q = surface.quality(&set, self.mu);
                if q.force_closure && best.as_ref().is_none_or(|(_, b)| q.epsilon > b.epsilon) {
                    best = Some((set.to_vec(), q));
                }
            }
        }
        let (set, quality) = best?;
        Some(Demonstration {
            contacts: set.iter().map(|&i| surface.source_index(i)).collect(),
            quality,
        })
    }

    /// `count` good examples on seeded random variants (`vertices` points each) of `kinds`,
    /// taken in turn; ids 1, 2, …. Fewer when the operator finds no grasp on most shapes (it
    /// gives up after `10 × count` shapes).
    pub fn examples(
        &self,
        hand: &dyn Hand,
        kinds: &[ShapeKind],
        count: usize,
        seed: u64,
        vertices: usize,
    ) -> Vec<TrainingExample> {
        let mut rng = SplitMix64::new(seed);
        let mut out = Vec::with_capacity(count);
        for k in 0..10 * count {
            if out.len() == count || kinds.is_empty() {
                break;
            }
            let shape = Shape::random(kinds[k % kinds.len()], &mut rng, vertices);
            if let Some(ex) = self.example(hand, &shape, out.len() as i64 + 1, "default") {
                out.push(ex);
            }
        }
        out
    }

    /// A good training example on `shape`, if the operator finds a grasp.
    pub fn example(
        &self,
        hand: &dyn Hand,
        shape: &Shape,
        id: i64,
        task: &str,
    ) -> Option<TrainingExample> {
        let d = self.demonstrate(hand, shape)?;
        Some(TrainingExample {
            id,
            object: ObjectInput {
                contour: shape.contour.clone(),
                center_of_mass: None,
            },
            contacts: d.contacts,
            joints: None,
            label: Label::Good,
            task: task.to_string(),
        })
    }
}

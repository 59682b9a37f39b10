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
            }
            .into(),
            contacts: d.contacts,
            joints: None,
            label: Label::Good,
            task: task.to_string(),
        })
    }
}

/// A simulated human operator on the library's objects: a stable grasp near the centre on
/// geometric objects, a grasp on the handle of operational ones, with human-like variation —
/// usually one of the better grasps, not always the best.
///
/// Each reachable force-closure pair (on an operational object: both contacts on the
/// handle) scores `ε / ε_max − centre_weight · ‖midpoint − target‖ / R`, the target being the
/// center of mass (geometric) or the centroid of the handle points (operational). The
/// operator takes the pair of rank `⌊|N(0, 1)| · spread · N⌋` among the N candidates, best
/// first: half of the draws fall within the best `0.67 · spread` of them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulatedOperator {
    /// Friction coefficient the operator judges closure with.
    pub mu: f64,
    /// Weight of the distance to the target against ε.
    pub centre_weight: f64,
    /// How far down the ranking the operator's choice strays (fraction of the candidates).
    pub spread: f64,
}

impl Default for SimulatedOperator {
    fn default() -> Self {
        Self {
            mu: 0.5,
            centre_weight: 1.0,
            spread: 0.05,
        }
    }
}

impl SimulatedOperator {
    /// A grasp on `shape` for a two-finger `hand`, or None when it has no reachable
    /// force-closure pair (on the handle, for operational objects).
    pub fn demonstrate(
        &self,
        hand: &dyn Hand,
        shape: &super::LibraryShape,
        rng: &mut SplitMix64,
    ) -> Option<Demonstration> {
        let surface = exact_surface(hand, &shape.contour)?;
        let z = surface.len();
        let points: Vec<[f64; 2]> = (0..z)
            .map(|i| {
                let p = surface.point(i);
                [p[0], p[1]]
            })
            .collect();
        let allowed = |i: usize| shape.handle.is_none() || shape.on_handle(surface.source_index(i));
        // Geometric: the center of mass. Operational: the mean of the handle points (they are
        // at equal arc length).
        let target = match &shape.handle {
            None => {
                let c = surface.center_of_mass();
                [c[0], c[1]]
            }
            Some(_) => {
                let on: Vec<[f64; 2]> = (0..z).filter(|&i| allowed(i)).map(|i| points[i]).collect();
                let k = on.len().max(1) as f64;
                [
                    on.iter().map(|p| p[0]).sum::<f64>() / k,
                    on.iter().map(|p| p[1]).sum::<f64>() / k,
                ]
            }
        };
        let span = hand.span();
        let radius = surface.radius();
        let mut candidates: Vec<(Vec<usize>, Quality, f64)> = Vec::new();
        for i in (0..z).filter(|&i| allowed(i)) {
            for j in (i + 1..z).filter(|&j| allowed(j)) {
                if surface.distance(i, j) > span {
                    continue;
                }
                let set = [i, j];
                if !hand.reachable(&surface, &set) {
                    continue;
                }
                let q = surface.quality(&set, self.mu);
                if q.force_closure {
                    let mid = [
                        (points[i][0] + points[j][0]) / 2.0,
                        (points[i][1] + points[j][1]) / 2.0,
                    ];
                    let d = (mid[0] - target[0]).hypot(mid[1] - target[1]) / radius;
                    candidates.push((set.to_vec(), q, d));
                }
            }
        }
        let eps_max = candidates
            .iter()
            .map(|c| c.1.epsilon)
            .fold(0.0_f64, f64::max);
        if candidates.is_empty() || eps_max <= 0.0 {
            return None;
        }
        let score =
            |c: &(Vec<usize>, Quality, f64)| c.1.epsilon / eps_max - self.centre_weight * c.2;
        candidates.sort_by(|a, b| score(b).total_cmp(&score(a)).then(a.0.cmp(&b.0)));
        let n = candidates.len();
        let rank = ((rng.normal().abs() * self.spread * n as f64) as usize).min(n - 1);
        let (set, quality, _) = candidates.swap_remove(rank);
        Some(Demonstration {
            contacts: set.iter().map(|&i| surface.source_index(i)).collect(),
            quality,
        })
    }

    /// A random bad example on `shape`, as the paper draws them: a random reachable pair of
    /// contour points, rejected when it is close to the good grasp `good` (both contacts
    /// within a tenth of the perimeter of the good ones, in either order). None after 500
    /// tries.
    pub fn bad_example(
        &self,
        hand: &dyn Hand,
        shape: &super::LibraryShape,
        good: &[usize],
        rng: &mut SplitMix64,
    ) -> Option<Vec<usize>> {
        let surface = exact_surface(hand, &shape.contour)?;
        let z = surface.len();
        let good: Vec<usize> = good
            .iter()
            .filter_map(|&c| surface.index_of_source(c))
            .collect();
        let near = surface.length_scale() / 10.0;
        let close = |a: usize, b: usize| surface.surface_distance(a, b) < near;
        for _ in 0..500 {
            let (i, j) = (rng.below(z), rng.below(z));
            if i == j || surface.distance(i, j) > hand.span() {
                continue;
            }
            let set = [i.min(j), i.max(j)];
            if !hand.reachable(&surface, &set) {
                continue;
            }
            let similar = good.len() == 2
                && ((close(set[0], good[0]) && close(set[1], good[1]))
                    || (close(set[0], good[1]) && close(set[1], good[0])));
            if !similar {
                return Some(set.iter().map(|&i| surface.source_index(i)).collect());
            }
        }
        None
    }
}

/// The surface of a contour with one sample per vertex (the library's contours are already
/// at equal arc length), or None for another than two fingers or an invalid contour.
fn exact_surface(hand: &dyn Hand, contour: &[[f64; 2]]) -> Option<Surface> {
    if hand.fingers() != 2 {
        return None;
    }
    let object = ObjectInput {
        contour: contour.to_vec(),
        center_of_mass: None,
    };
    Surface::from_input(
        &object,
        &Sampling::Count(contour.len()),
        &FeatureSettings::default(),
    )
    .ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hands::{ParallelJaw, ParallelJawParams};
    use crate::sim::{Category, LibraryObject};

    #[test]
    fn the_simulated_operator_grasps_every_library_object_as_its_category_asks() {
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE).unwrap();
        let operator = SimulatedOperator::default();
        let mut rng = SplitMix64::new(21);
        for object in LibraryObject::all() {
            for _ in 0..2 {
                let shape = object.sample(&mut rng, 240);
                let d = operator
                    .demonstrate(&hand, &shape, &mut rng)
                    .unwrap_or_else(|| panic!("no grasp on {}", object.name()));
                assert!(d.quality.force_closure, "{}", object.name());
                if object.category() == Category::Operational {
                    assert!(
                        d.contacts.iter().all(|&c| shape.on_handle(c)),
                        "{} not held by the handle",
                        object.name()
                    );
                }
                let bad = operator
                    .bad_example(&hand, &shape, &d.contacts, &mut rng)
                    .unwrap_or_else(|| panic!("no bad example on {}", object.name()));
                assert_ne!(bad, d.contacts);
            }
        }
    }

    #[test]
    fn the_simulated_operator_varies_but_stays_near_the_best() {
        let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE).unwrap();
        let operator = SimulatedOperator::default();
        let shape =
            LibraryObject::Geometric(ShapeKind::Rectangle).sample(&mut SplitMix64::new(4), 240);
        let mut rng = SplitMix64::new(8);
        let grasps: Vec<_> = (0..20)
            .map(|_| operator.demonstrate(&hand, &shape, &mut rng).unwrap())
            .collect();
        let mut distinct: Vec<_> = grasps.iter().map(|g| g.contacts.clone()).collect();
        distinct.sort();
        distinct.dedup();
        assert!(distinct.len() > 3, "always the same grasp: {distinct:?}");
        let best = grasps.iter().map(|g| g.quality.epsilon).fold(0.0, f64::max);
        for g in &grasps {
            assert!(
                g.quality.epsilon > 0.5 * best,
                "{} vs {best}",
                g.quality.epsilon
            );
        }
    }
}

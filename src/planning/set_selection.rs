//! Step 3: the set tree admits sets, the nearest good example ranks them.

use super::Planner;
use super::plan::{RankedSet, SetSelectionOutput};
use super::settings::PlannerSettings;
use crate::geometry::{FeatureScratch, Surface};
use crate::learning::DecisionTree;
use crate::learning::kernel::{CosineFeatures, CosineTree};
use std::collections::BinaryHeap;

/// Admitted sets ranked per requested grasp before step 4 (the rest are only counted).
pub(super) const CANDIDATES_PER_GRASP: usize = 16;

/// A ranked set ordered by (distance, set index), for the bounded heap of step 3.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ranked(RankedSet);

impl PartialEq for Ranked {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Ranked {}

impl PartialOrd for Ranked {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ranked {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0
            .distance
            .total_cmp(&other.0.distance)
            .then(self.0.set.cmp(&other.0.set))
    }
}

/// The set tree's view of one set begun in a [`FeatureScratch`]: feature 0 is `d_ref`, every
/// other an angle ([`CosineTree`]).
struct SetFeatures<'s> {
    surface: &'s Surface,
    set: &'s [usize],
    scratch: &'s mut FeatureScratch,
}

impl CosineFeatures for SetFeatures<'_> {
    fn value(&mut self, attribute: usize) -> f64 {
        self.surface.global_value(self.set, self.scratch, attribute)
    }

    fn cos(&mut self, attribute: usize) -> f64 {
        self.surface.global_cos(self.set, self.scratch, attribute)
    }
}

/// The set tree compiled: every feature but `d_ref` (feature 0) is an angle.
pub(super) fn set_tree_kernel(tree: &DecisionTree) -> Option<CosineTree> {
    CosineTree::new(tree, |attribute| attribute != 0)
}

impl Planner<'_> {
    /// Step 3: the set tree admits sets; admitted sets are ranked by the distance of their
    /// global features to the nearest good example. With `keep`, only the `keep` nearest are
    /// ranked, and a set that cannot be among them stops computing features early.
    pub fn set_selection(
        &self,
        surface: &Surface,
        sets: &[usize],
        settings: &PlannerSettings,
        keep: Option<usize>,
    ) -> SetSelectionOutput {
        self.select(surface, sets, settings, keep, true)
    }

    /// Step 3 with or without the set tree's admission (without: every set is admitted).
    pub(super) fn select(
        &self,
        surface: &Surface,
        sets: &[usize],
        settings: &PlannerSettings,
        keep: Option<usize>,
        use_tree: bool,
    ) -> SetSelectionOutput {
        let n = self.hand.fingers();
        let tree = &self.model.set_tree;
        let mut scratch = FeatureScratch::default();
        let mut values = Vec::new();
        let mut partial = Vec::new();
        // Max-heap of the best `keep` by (distance, set): its top is the bound to beat.
        let mut best: BinaryHeap<Ranked> = BinaryHeap::new();
        // The nearest-example distance reads d_ref, then the middle-scale α (the scale that
        // orders the contacts), then the rest: a far set usually stops after the first few.
        let scales = self.model.features.scales.len();
        let mid = self.model.features.middle_scale();
        let width = 1 + n * scales;
        let first: Vec<usize> = std::iter::once(0)
            .chain((0..n).map(|k| 1 + k * scales + mid))
            .collect();
        let dims: Vec<usize> = first
            .iter()
            .copied()
            .chain((0..width).filter(|f| !first.contains(f)))
            .collect();
        let (mut admitted, mut rankable) = (0, 0);
        let mut dropped = false;
        for (k, set) in sets.chunks_exact(n).enumerate() {
            // Only the features the tree's path tests are computed for a rejected set.
            surface.global_begin(set, &mut scratch);
            let class = match &self.set_tree {
                _ if !use_tree => 1,
                Some(kernel) => kernel.classify(&mut SetFeatures {
                    surface,
                    set,
                    scratch: &mut scratch,
                }),
                None => {
                    surface.global_finish(set, &mut scratch, &mut values);
                    tree.predict_class(&values)
                }
            };
            if class != 1 {
                continue;
            }
            admitted += 1;
            if settings.require_force_closure && !surface.force_closure(set, settings.mu) {
                continue;
            }
            let bound = match keep {
                Some(m) if best.len() >= m => best.peek().map_or(f64::INFINITY, |r| r.0.distance),
                _ => f64::INFINITY,
            };
            // A later set at the bound's distance ranks after it (ties go by set index), so
            // "strictly nearer than the bound" is exactly "belongs in the heap".
            rankable += 1;
            let Some(nb) = self.model.good_sets.nearest_within_ordered(
                |f| surface.global_value(set, &mut scratch, f),
                bound,
                &mut partial,
                &dims,
            ) else {
                // Beyond the bound: not among the best `keep`.
                dropped = true;
                continue;
            };
            best.push(Ranked(RankedSet {
                set: k,
                nearest_example: nb.id,
                distance: nb.distance,
            }));
            if keep.is_some_and(|m| best.len() > m) {
                best.pop();
                dropped = true;
            }
        }
        let mut ranked: Vec<RankedSet> = best.into_iter().map(|r| r.0).collect();
        ranked.sort_by(|a, b| a.distance.total_cmp(&b.distance).then(a.set.cmp(&b.set)));
        let complete = !dropped;
        SetSelectionOutput {
            admitted,
            rankable,
            ranked,
            complete,
        }
    }
}

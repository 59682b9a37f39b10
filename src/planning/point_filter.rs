//! Step 1: the point tree keeps the z′ valid points of the z; when C(z′, n) exceeds the
//! hand's budget, the most probable points spread over the object.

use super::plan::PointFilterOutput;
use super::{Planner, binomial};
use crate::geometry::Surface;

/// The largest k ≤ `count` with C(k, n) ≤ `budget` (at least n when count ≥ n).
pub(super) fn within_budget(count: usize, n: usize, budget: f64) -> usize {
    let mut k = count;
    while k > n && binomial(k, n) > budget {
        k -= 1;
    }
    k
}

impl Planner<'_> {
    /// Step 1: local features of every point, and the points the tree calls valid with at
    /// least `threshold` probability (all of them when `enabled` is false).
    pub fn point_filter(
        &self,
        surface: &Surface,
        enabled: bool,
        threshold: f64,
    ) -> PointFilterOutput {
        let features = surface.local_features();
        let width = self.model.features.local_names().len();
        let tree = &self.model.point_tree;
        let valid = if enabled {
            features
                .chunks_exact(width)
                .enumerate()
                .filter(|(_, row)| tree.class_probability(row, 1) >= threshold)
                .map(|(i, _)| i)
                .collect()
        } else {
            (0..surface.len()).collect()
        };
        PointFilterOutput { features, valid }
    }

    /// Step 1 of the relaxed pass: the `count` points of highest "valid" probability,
    /// ascending. Points tied at the cut-off probability (a tree has few leaves, so ties are
    /// common) are thinned evenly along the surface rather than taken from its start.
    pub fn most_probable_points(&self, surface: &Surface, count: usize) -> PointFilterOutput {
        self.most_probable(surface.local_features(), count)
    }

    /// [`Planner::most_probable_points`] from local features already computed.
    pub(super) fn most_probable(&self, features: Vec<f64>, count: usize) -> PointFilterOutput {
        let width = self.model.features.local_names().len();
        let tree = &self.model.point_tree;
        let probability: Vec<f64> = features
            .chunks_exact(width)
            .map(|row| tree.class_probability(row, 1))
            .collect();
        let count = count.min(probability.len());
        let mut sorted = probability.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let valid = match count.checked_sub(1).map(|k| sorted[k]) {
            None => Vec::new(),
            Some(cutoff) => {
                let mut valid: Vec<usize> = (0..probability.len())
                    .filter(|&i| probability[i] > cutoff)
                    .collect();
                let tied: Vec<usize> = (0..probability.len())
                    .filter(|&i| probability[i] == cutoff)
                    .collect();
                let wanted = count - valid.len();
                // Every (tied / wanted)-th of the tied points, `wanted` of them in all.
                valid.extend((0..wanted).map(|k| tied[k * tied.len() / wanted]));
                valid.sort_unstable();
                valid
            }
        };
        PointFilterOutput { features, valid }
    }

    /// `count` of step 1's admitted points, spread over the object, for when all of them
    /// would make more sets than the hand's budget: the admitted points are binned in cubic
    /// cells (squares in 2D), the largest cells that still leave `count` occupied, each
    /// cell keeps its most probable point, and the `count` most probable of those are kept,
    /// ascending. Keeping the most probable points regardless of place can leave them all in
    /// one patch of the object (one leaf of the point tree), where no set is reachable.
    pub(super) fn spread(
        &self,
        surface: &Surface,
        filtered: &PointFilterOutput,
        count: usize,
    ) -> Vec<usize> {
        let width = self.model.features.local_names().len();
        let tree = &self.model.point_tree;
        let mut order: Vec<(f64, usize, [f64; 3])> = filtered
            .valid
            .iter()
            .map(|&i| {
                let row = &filtered.features[i * width..(i + 1) * width];
                let p = surface.point(i);
                (
                    tree.class_probability(row, 1),
                    i,
                    [p[0], p[1], p.get(2).copied().unwrap_or(0.0)],
                )
            })
            .collect();
        if count >= order.len() {
            return filtered.valid.clone();
        }
        // Most probable first; ties by index, so the choice is deterministic.
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for (_, _, p) in &order {
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let diagonal = (0..3).map(|d| (hi[d] - lo[d]).powi(2)).sum::<f64>().sqrt();
        // The representatives (most probable point per cell) at cell size h, in `order`'s order.
        let representatives = |h: f64| -> Vec<usize> {
            let mut seen = std::collections::HashSet::new();
            order
                .iter()
                .filter(|(_, _, p)| {
                    let cell = [0, 1, 2].map(|d| ((p[d] - lo[d]) / h).floor() as i64);
                    seen.insert(cell)
                })
                .map(|&(_, i, _)| i)
                .collect()
        };
        // Bisect for the largest cells that leave at least `count` occupied; at size 0 every
        // point is its own cell.
        let (mut small, mut large) = (0.0, diagonal.max(f64::MIN_POSITIVE));
        let mut best: Option<Vec<usize>> = None;
        for _ in 0..24 {
            let h = 0.5 * (small + large);
            let reps = representatives(h);
            if reps.len() >= count {
                small = h;
                best = Some(reps);
            } else {
                large = h;
            }
        }
        let mut kept = best.unwrap_or_else(|| order.iter().map(|&(_, i, _)| i).collect());
        kept.truncate(count);
        kept.sort_unstable();
        kept
    }
}

//! Baseline classifiers for the paper's comparison (its Table 1): nearest neighbour, Gaussian
//! naive Bayes and a CART tree, beside C4.5; and stratified folds for cross-validation.
//! Rows are dense continuous vectors, labels are class indices.

use crate::rng::SplitMix64;

/// Per-feature mean and standard deviation, for distances in standard units.
#[derive(Debug, Clone, PartialEq)]
pub struct Standardizer {
    mean: Vec<f64>,
    scale: Vec<f64>,
}

impl Standardizer {
    /// Fits on `rows` (a zero deviation scales by 1).
    pub fn fit(rows: &[Vec<f64>]) -> Self {
        let d = rows.first().map_or(0, Vec::len);
        let n = rows.len().max(1) as f64;
        let mean: Vec<f64> = (0..d)
            .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n)
            .collect();
        let scale = (0..d)
            .map(|j| {
                let var = rows.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / n;
                if var > 1e-24 { var.sqrt() } else { 1.0 }
            })
            .collect();
        Self { mean, scale }
    }

    /// `x` in standard units.
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.mean.iter().zip(&self.scale))
            .map(|(v, (m, s))| (v - m) / s)
            .collect()
    }
}

/// 1-nearest neighbour, Euclidean in standard units (ties: the earlier row).
#[derive(Debug, Clone)]
pub struct NearestNeighbour {
    standardizer: Standardizer,
    rows: Vec<Vec<f64>>,
    labels: Vec<usize>,
}

impl NearestNeighbour {
    /// Stores the standardised rows.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize]) -> Self {
        let standardizer = Standardizer::fit(rows);
        Self {
            rows: rows.iter().map(|r| standardizer.apply(r)).collect(),
            labels: labels.to_vec(),
            standardizer,
        }
    }

    /// The label of the nearest stored row (0 when none is stored).
    pub fn predict(&self, x: &[f64]) -> usize {
        let q = self.standardizer.apply(x);
        let mut best = (f64::INFINITY, 0);
        for (r, &l) in self.rows.iter().zip(&self.labels) {
            let d: f64 = r.iter().zip(&q).map(|(a, b)| (a - b) * (a - b)).sum();
            if d < best.0 {
                best = (d, l);
            }
        }
        best.1
    }
}

/// Gaussian naive Bayes: per class a prior and per feature a normal density (variances
/// floored at 1e-9 of the largest feature variance, as scikit-learn does).
#[derive(Debug, Clone)]
pub struct GaussianNaiveBayes {
    log_prior: Vec<f64>,
    mean: Vec<Vec<f64>>,
    var: Vec<Vec<f64>>,
}

impl GaussianNaiveBayes {
    /// Fits `classes` classes.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], classes: usize) -> Self {
        let d = rows.first().map_or(0, Vec::len);
        let all = Standardizer::fit(rows);
        let floor = 1e-9
            * all
                .scale
                .iter()
                .map(|s| s * s)
                .fold(0.0_f64, f64::max)
                .max(1e-12);
        let mut log_prior = Vec::with_capacity(classes);
        let mut mean = Vec::with_capacity(classes);
        let mut var = Vec::with_capacity(classes);
        for c in 0..classes {
            let members: Vec<&Vec<f64>> = rows
                .iter()
                .zip(labels)
                .filter(|(_, l)| **l == c)
                .map(|(r, _)| r)
                .collect();
            let n = members.len() as f64;
            log_prior.push(if n > 0.0 {
                (n / rows.len() as f64).ln()
            } else {
                f64::NEG_INFINITY
            });
            let m: Vec<f64> = (0..d)
                .map(|j| members.iter().map(|r| r[j]).sum::<f64>() / n.max(1.0))
                .collect();
            let v: Vec<f64> = (0..d)
                .map(|j| {
                    members.iter().map(|r| (r[j] - m[j]).powi(2)).sum::<f64>() / n.max(1.0) + floor
                })
                .collect();
            mean.push(m);
            var.push(v);
        }
        Self {
            log_prior,
            mean,
            var,
        }
    }

    /// The class of largest posterior.
    pub fn predict(&self, x: &[f64]) -> usize {
        let mut best = (f64::NEG_INFINITY, 0);
        for c in 0..self.log_prior.len() {
            let mut lp = self.log_prior[c];
            for (j, &v) in x.iter().enumerate() {
                let var = self.var[c][j];
                lp -= 0.5
                    * ((v - self.mean[c][j]).powi(2) / var + (std::f64::consts::TAU * var).ln());
            }
            if lp > best.0 {
                best = (lp, c);
            }
        }
        best.1
    }
}

/// A CART classification tree (Breiman et al.): binary splits at midpoints that most reduce
/// Gini impurity, grown until a node is pure or has fewer than `min_split` rows; no pruning.
#[derive(Debug, Clone)]
pub struct Cart {
    nodes: Vec<CartNode>,
}

#[derive(Debug, Clone)]
enum CartNode {
    Leaf(usize),
    Split {
        feature: usize,
        threshold: f64,
        left: usize,
        right: usize,
    },
}

impl Cart {
    /// Grows the tree on `rows`.
    pub fn fit(rows: &[Vec<f64>], labels: &[usize], classes: usize, min_split: usize) -> Self {
        let mut tree = Self { nodes: Vec::new() };
        let idx: Vec<usize> = (0..rows.len()).collect();
        tree.grow(rows, labels, classes, min_split.max(2), idx);
        tree
    }

    fn grow(
        &mut self,
        rows: &[Vec<f64>],
        labels: &[usize],
        classes: usize,
        min_split: usize,
        idx: Vec<usize>,
    ) -> usize {
        let mut counts = vec![0usize; classes];
        for &i in &idx {
            counts[labels[i]] += 1;
        }
        let majority = (0..classes)
            .max_by_key(|&c| (counts[c], usize::MAX - c))
            .unwrap_or(0);
        let me = self.nodes.len();
        self.nodes.push(CartNode::Leaf(majority));
        if idx.len() < min_split || counts.iter().filter(|&&c| c > 0).count() <= 1 {
            return me;
        }
        let Some((feature, threshold)) = best_split(rows, labels, classes, &idx, &counts) else {
            return me;
        };
        let (l, r): (Vec<usize>, Vec<usize>) = idx
            .into_iter()
            .partition(|&i| rows[i][feature] <= threshold);
        let left = self.grow(rows, labels, classes, min_split, l);
        let right = self.grow(rows, labels, classes, min_split, r);
        self.nodes[me] = CartNode::Split {
            feature,
            threshold,
            left,
            right,
        };
        me
    }

    /// The class of the leaf `x` reaches.
    pub fn predict(&self, x: &[f64]) -> usize {
        let mut at = 0;
        loop {
            match self.nodes.get(at) {
                Some(CartNode::Leaf(c)) => return *c,
                Some(CartNode::Split {
                    feature,
                    threshold,
                    left,
                    right,
                }) => {
                    at = if x[*feature] <= *threshold {
                        *left
                    } else {
                        *right
                    }
                }
                None => return 0,
            }
        }
    }

    /// Number of nodes.
    pub fn size(&self) -> usize {
        self.nodes.len()
    }
}

fn gini(counts: &[usize], n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let n = n as f64;
    1.0 - counts.iter().map(|&c| (c as f64 / n).powi(2)).sum::<f64>()
}

/// The (feature, midpoint) of least weighted Gini impurity that separates at least one row;
/// None when every feature is constant on `idx`.
// `f` is a column index into every row, not an index over one slice.
#[allow(clippy::needless_range_loop)]
fn best_split(
    rows: &[Vec<f64>],
    labels: &[usize],
    classes: usize,
    idx: &[usize],
    counts: &[usize],
) -> Option<(usize, f64)> {
    let d = rows[idx[0]].len();
    let n = idx.len();
    let mut best: Option<(f64, usize, f64)> = None;
    let mut order = idx.to_vec();
    for f in 0..d {
        order.sort_by(|&a, &b| rows[a][f].total_cmp(&rows[b][f]));
        let mut left = vec![0usize; classes];
        for k in 0..n - 1 {
            left[labels[order[k]]] += 1;
            let (v, next) = (rows[order[k]][f], rows[order[k + 1]][f]);
            if v == next {
                continue;
            }
            let right: Vec<usize> = counts.iter().zip(&left).map(|(t, l)| t - l).collect();
            let nl = k + 1;
            let impurity =
                (nl as f64 * gini(&left, nl) + (n - nl) as f64 * gini(&right, n - nl)) / n as f64;
            if best.is_none_or(|b| impurity < b.0 - 1e-15) {
                best = Some((impurity, f, 0.5 * (v + next)));
            }
        }
    }
    best.map(|(_, f, t)| (f, t))
}

/// A fold number in `0..k` for each row, so that every fold holds about `1/k` of each class
/// (rows of a class are shuffled, then dealt round-robin).
pub fn stratified_folds(labels: &[usize], k: usize, rng: &mut SplitMix64) -> Vec<usize> {
    let k = k.max(1);
    let classes = labels.iter().copied().max().map_or(0, |m| m + 1);
    let mut fold = vec![0; labels.len()];
    let mut next = 0;
    for c in 0..classes {
        let mut members: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == c).collect();
        rng.shuffle(&mut members);
        for i in members {
            fold[i] = next % k;
            next += 1;
        }
    }
    fold
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two Gaussian blobs in 3-D, one per class, with some overlap.
    fn blobs(n: usize, gap: f64, seed: u64) -> (Vec<Vec<f64>>, Vec<usize>) {
        let mut rng = SplitMix64::new(seed);
        let mut rows = Vec::new();
        let mut labels = Vec::new();
        for i in 0..n {
            let c = i % 2;
            let shift = if c == 1 { gap } else { 0.0 };
            rows.push(vec![
                rng.normal() + shift,
                rng.normal() * 10.0,
                rng.normal() - shift,
            ]);
            labels.push(c);
        }
        (rows, labels)
    }

    fn accuracy(predict: impl Fn(&[f64]) -> usize, rows: &[Vec<f64>], labels: &[usize]) -> f64 {
        let right = rows
            .iter()
            .zip(labels)
            .filter(|(r, l)| predict(r) == **l)
            .count();
        right as f64 / rows.len() as f64
    }

    #[test]
    fn each_baseline_separates_separated_classes_and_guesses_on_noise() {
        let (train, ty) = blobs(400, 4.0, 1);
        let (test, sy) = blobs(400, 4.0, 2);
        let nn = NearestNeighbour::fit(&train, &ty);
        let nb = GaussianNaiveBayes::fit(&train, &ty, 2);
        let cart = Cart::fit(&train, &ty, 2, 2);
        for (name, acc) in [
            ("nn", accuracy(|x| nn.predict(x), &test, &sy)),
            ("nb", accuracy(|x| nb.predict(x), &test, &sy)),
            ("cart", accuracy(|x| cart.predict(x), &test, &sy)),
        ] {
            assert!(acc > 0.95, "{name}: {acc}");
        }
        // No signal: about half right.
        let (train, ty) = blobs(400, 0.0, 3);
        let (test, sy) = blobs(400, 0.0, 4);
        let nb = GaussianNaiveBayes::fit(&train, &ty, 2);
        let acc = accuracy(|x| nb.predict(x), &test, &sy);
        assert!((0.4..0.6).contains(&acc), "{acc}");
    }

    #[test]
    fn cart_fits_its_training_rows_exactly_when_they_are_distinct() {
        let (rows, labels) = blobs(200, 1.0, 5);
        let cart = Cart::fit(&rows, &labels, 2, 2);
        assert_eq!(accuracy(|x| cart.predict(x), &rows, &labels), 1.0);
        assert!(cart.size() > 3);
    }

    #[test]
    fn nearest_neighbour_reads_standard_units() {
        // Feature 1 is large but useless; standardising makes feature 0 decide.
        let rows = vec![
            vec![0.0, 1000.0],
            vec![1.0, -1000.0],
            vec![0.0, -900.0],
            vec![1.0, 900.0],
        ];
        let nn = NearestNeighbour::fit(&rows, &[0, 1, 0, 1]);
        // In raw units [0.1, 950] is nearest to [1, 900] (class 1); standardised, feature 0
        // decides.
        assert_eq!(nn.predict(&[0.1, 950.0]), 0);
        assert_eq!(nn.predict(&[0.9, -950.0]), 1);
    }

    #[test]
    fn folds_are_stratified() {
        let labels: Vec<usize> = (0..103).map(|i| usize::from(i % 3 == 0)).collect();
        let folds = stratified_folds(&labels, 10, &mut SplitMix64::new(1));
        for f in 0..10 {
            let ones = (0..103)
                .filter(|&i| folds[i] == f && labels[i] == 1)
                .count();
            let all = folds.iter().filter(|&&g| g == f).count();
            assert!((3..=4).contains(&ones), "fold {f}: {ones} of class 1");
            assert!((10..=11).contains(&all), "fold {f}: {all} rows");
        }
    }
}

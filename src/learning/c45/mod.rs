//! C4.5 Release 8 decision trees (Quinlan): gain ratio under the average-gain
//! restriction, MDL-penalised thresholds on continuous attributes, fractional
//! cases for unknown values, and error-based pruning with subtree raising.
//!
//! The behaviour is Release 8's: its formulas and check values are the tests in
//! `c45/tests.rs`; where they are silent the Release 8 sources decide (see the notes on
//! [`DecisionTree::fit`]).
//!
//! # Example
//! ```
//! use grasp_synth::learning::{Attribute, C45Params, Dataset, DecisionTree};
//!
//! let mut data = Dataset::new(
//!     vec![Attribute::continuous("x")],
//!     vec!["low".into(), "high".into()],
//! )?;
//! for i in 0..20 {
//!     data.push(&[i as f64], usize::from(i >= 10))?;
//! }
//! let tree = DecisionTree::fit(&C45Params::default(), &data)?;
//! assert_eq!(tree.predict_class(&[3.0]), 0);
//! assert_eq!(tree.to_text(), "x <= 9 : low (10.0)\nx > 9 : high (10.0)\n");
//! # Ok::<(), grasp_synth::learning::LearningError>(())
//! ```

mod grow;
mod prune;
#[cfg(test)]
mod tests;
mod text;

pub use text::{Rule, RuleCondition};

use crate::learning::dataset::{Attribute, AttributeKind, Dataset, LearningError};
use grow::{Columns, Grower};
use prune::Pruner;
use serde::{Deserialize, Serialize};

/// Release 8's `Epsilon`: the margin in gain comparisons and in the collapse test.
const EPSILON: f64 = 1e-3;
/// Consecutive values closer than this are not separated by a threshold.
const SAME_VALUE: f64 = 1e-5;
/// Route marker for a case whose tested value is unknown.
const UNKNOWN: u32 = u32::MAX;

/// Parameters of C4.5 (unchecked; [`C45Params::check`] validates them, `fit` calls it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct C45Params {
    /// MINOBJS: a test needs two branches with at least this much case weight (default 2).
    pub min_objs: f64,
    /// Confidence level CF of the pessimistic error estimate used in pruning (default 0.25).
    pub cf: f64,
    /// Whether to apply error-based pruning (default true).
    pub prune: bool,
    /// Whether pruning may replace a test by its largest branch (default true).
    pub subtree_raising: bool,
}

impl Default for C45Params {
    fn default() -> Self {
        Self {
            min_objs: 2.0,
            cf: 0.25,
            prune: true,
            subtree_raising: true,
        }
    }
}

impl C45Params {
    /// Checks that `cf` is in (0, 1) and `min_objs` is finite and ≥ 1.
    ///
    /// # Errors
    /// [`LearningError::InvalidParam`] naming the first bad parameter.
    pub fn check(&self) -> Result<(), LearningError> {
        if !(self.cf > 0.0 && self.cf < 1.0) {
            return Err(LearningError::InvalidParam {
                name: "cf",
                reason: format!("= {} is not in (0, 1)", self.cf),
            });
        }
        if !(self.min_objs.is_finite() && self.min_objs >= 1.0) {
            return Err(LearningError::InvalidParam {
                name: "min_objs",
                reason: format!("= {} is not finite and >= 1", self.min_objs),
            });
        }
        Ok(())
    }
}

/// The normal deviate z for confidence level `cf`, interpolated in Release 8's table
/// (`cf` = 0.25 gives 0.6925); `cf` is clamped to [0, 1].
pub fn confidence_z(cf: f64) -> f64 {
    const VAL: [f64; 9] = [0.0, 0.001, 0.005, 0.01, 0.05, 0.10, 0.20, 0.40, 1.00];
    const DEV: [f64; 9] = [4.0, 3.09, 2.58, 2.33, 1.65, 1.28, 0.84, 0.25, 0.00];
    if cf.is_nan() || cf <= VAL[0] {
        return DEV[0];
    }
    let cf = cf.min(1.0);
    let i = VAL.iter().position(|&v| cf <= v).unwrap_or(VAL.len() - 1);
    DEV[i - 1] + (DEV[i] - DEV[i - 1]) * (cf - VAL[i - 1]) / (VAL[i] - VAL[i - 1])
}

/// AddErrs(N, e): the errors to add to `e` observed errors among `n` cases to get
/// the upper limit of the binomial confidence interval at level `cf` (Release 8).
pub fn add_errs(n: f64, e: f64, cf: f64) -> f64 {
    if e < 1e-6 {
        n * (1.0 - (cf.ln() / n).exp())
    } else if e < 0.9999 {
        let val0 = n * (1.0 - (cf.ln() / n).exp());
        val0 + e * (add_errs(n, 1.0, cf) - val0)
    } else if e + 0.5 >= n {
        0.67 * (n - e)
    } else {
        let z = confidence_z(cf);
        let z2 = z * z;
        let pr =
            (e + 0.5 + z2 / 2.0 + (z2 * ((e + 0.5) * (1.0 - (e + 0.5) / n) + z2 / 4.0)).sqrt())
                / (n + z2);
        n * pr - e
    }
}

/// The test at a node, with the indices of the child nodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Split {
    /// No test: the node is a leaf.
    Leaf,
    /// `value <= threshold` goes to `children[0]`, a larger value to `children[1]`.
    Threshold {
        /// Index of the continuous attribute tested.
        attribute: usize,
        /// The cut, a value that occurs in the training data.
        threshold: f64,
        /// Child for `<= threshold`, child for `> threshold`.
        children: [usize; 2],
    },
    /// One branch per value of a discrete attribute, in value order.
    Discrete {
        /// Index of the discrete attribute tested.
        attribute: usize,
        /// Child for each value index.
        children: Vec<usize>,
    },
}

impl Split {
    /// The child node indices (empty for a leaf).
    pub fn children(&self) -> &[usize] {
        match self {
            Split::Leaf => &[],
            Split::Threshold { children, .. } => children,
            Split::Discrete { children, .. } => children,
        }
    }

    /// The attribute tested, if any.
    pub fn attribute(&self) -> Option<usize> {
        match self {
            Split::Leaf => None,
            Split::Threshold { attribute, .. } | Split::Discrete { attribute, .. } => {
                Some(*attribute)
            }
        }
    }

    fn children_mut(&mut self) -> &mut [usize] {
        match self {
            Split::Leaf => &mut [],
            Split::Threshold { children, .. } => children,
            Split::Discrete { children, .. } => children,
        }
    }

    /// The branch a value takes; `None` when it is unknown (NaN, or not a value index).
    fn branch(&self, value: f64) -> Option<usize> {
        match self {
            Split::Leaf => None,
            Split::Threshold { threshold, .. } => {
                if value.is_nan() {
                    None
                } else {
                    Some(usize::from(value > *threshold))
                }
            }
            Split::Discrete { children, .. } => {
                if value >= 0.0 && value.fract() == 0.0 && value < children.len() as f64 {
                    Some(value as usize)
                } else {
                    None
                }
            }
        }
    }
}

/// One node of the flat tree: what reached it in training and what it tests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Node {
    /// The node's class (the majority of the training weight that reached it).
    pub class: usize,
    /// Training weight that reached the node (Release 8's `Items`).
    pub cases: f64,
    /// Training errors: for a leaf `cases − distribution[class]`, for a test the sum over its children.
    pub errors: f64,
    /// Training weight of each class that reached the node (zeros for an empty branch).
    pub distribution: Vec<f64>,
    /// The test, or [`Split::Leaf`].
    pub split: Split,
}

impl Node {
    fn is_leaf(&self) -> bool {
        matches!(self.split, Split::Leaf)
    }

    fn leaf_errors(&self) -> f64 {
        (self.cases - self.distribution.get(self.class).copied().unwrap_or(0.0)).max(0.0)
    }
}

/// A classification: the class and the class distribution it was taken from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// Index of the predicted class.
    pub class: usize,
    /// Weight of each class, normalised to sum 1.
    pub distribution: Vec<f64>,
}

impl Prediction {
    /// The share of the predicted class, `distribution[class]`.
    pub fn confidence(&self) -> f64 {
        self.distribution.get(self.class).copied().unwrap_or(0.0)
    }
}

/// One condition met on the way from the root to a leaf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathStep {
    /// Name of the attribute tested.
    pub attribute: String,
    /// The branch taken, e.g. `"<= 0.42"`, `"> 0.42"`, `"= sunny"`.
    pub condition: String,
    /// The case's value, `None` if it was unknown (the heaviest branch was followed).
    pub value: Option<f64>,
}

/// The root-to-leaf path a case follows, with the leaf that decides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionPath {
    /// Conditions from the root down.
    pub steps: Vec<PathStep>,
    /// Class name of the leaf reached.
    pub class: String,
    /// Training weight at that leaf.
    pub cases: f64,
    /// Training errors at that leaf.
    pub errors: f64,
}

/// A fitted C4.5 tree: a flat `Vec<Node>` in pre-order, linked by indices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TreeRepr")]
pub struct DecisionTree {
    attributes: Vec<Attribute>,
    classes: Vec<String>,
    /// The CF the tree was pruned with, kept for the pessimistic estimates in rules.
    cf: f64,
    nodes: Vec<Node>,
    root: usize,
}

/// The serialised form, checked on the way in so a stored tree cannot make `predict` loop or panic.
#[derive(Deserialize)]
struct TreeRepr {
    attributes: Vec<Attribute>,
    classes: Vec<String>,
    cf: f64,
    nodes: Vec<Node>,
    root: usize,
}

impl TryFrom<TreeRepr> for DecisionTree {
    type Error = LearningError;

    fn try_from(r: TreeRepr) -> Result<Self, Self::Error> {
        let bad = |reason: String| Err(LearningError::InvalidModel { reason });
        if r.attributes.is_empty() || r.classes.is_empty() {
            return bad("a tree needs attributes and classes".into());
        }
        if !(r.cf > 0.0 && r.cf < 1.0) {
            return bad(format!("cf = {} is not in (0, 1)", r.cf));
        }
        if r.root >= r.nodes.len() {
            return bad(format!(
                "root {} is out of range 0..{}",
                r.root,
                r.nodes.len()
            ));
        }
        for (i, node) in r.nodes.iter().enumerate() {
            if node.class >= r.classes.len() {
                return bad(format!("node {i}: class {} is out of range", node.class));
            }
            if node.distribution.len() != r.classes.len() {
                return bad(format!("node {i}: distribution has the wrong length"));
            }
            let numbers_ok = std::iter::once(node.cases)
                .chain(node.distribution.iter().copied())
                .all(|v| v.is_finite() && v >= 0.0)
                && node.errors.is_finite();
            if !numbers_ok {
                return bad(format!("node {i}: counts must be finite and >= 0"));
            }
            if let Some(a) = node.split.attribute() {
                let Some(attribute) = r.attributes.get(a) else {
                    return bad(format!("node {i}: attribute {a} is out of range"));
                };
                match (&node.split, &attribute.kind) {
                    (Split::Threshold { threshold, .. }, AttributeKind::Continuous) => {
                        if !threshold.is_finite() {
                            return bad(format!("node {i}: threshold is not finite"));
                        }
                    }
                    (Split::Discrete { children, .. }, AttributeKind::Discrete(values)) => {
                        if children.len() != values.len() {
                            return bad(format!("node {i}: needs one branch per value"));
                        }
                    }
                    _ => return bad(format!("node {i}: test does not fit attribute {a}")),
                }
            }
            // Children after their parent rule out cycles, so every walk ends.
            for &c in node.split.children() {
                if c <= i || c >= r.nodes.len() {
                    return bad(format!(
                        "node {i}: child {c} does not come after its parent"
                    ));
                }
            }
        }
        Ok(DecisionTree {
            attributes: r.attributes,
            classes: r.classes,
            cf: r.cf,
            nodes: r.nodes,
            root: r.root,
        })
    }
}

impl DecisionTree {
    /// Grows a C4.5 tree on `data` and, if `params.prune`, prunes it.
    ///
    /// Release 8 details beyond the reference summary: a discrete attribute is
    /// not tested again below a test on it; discrete attributes with at least
    /// 0.3·(rows) values are left out of the average gain (unless all attributes
    /// are such); the threshold is the largest value of the attribute in the whole
    /// training set that does not exceed the chosen midpoint; ties go to the first
    /// attribute, gap and class, and pruning's "largest branch" to the last.
    ///
    /// # Errors
    /// [`LearningError::InvalidParam`] from [`C45Params::check`],
    /// [`LearningError::EmptyDataset`] if `data` has no rows.
    pub fn fit(params: &C45Params, data: &Dataset) -> Result<DecisionTree, LearningError> {
        Self::fit_until(params, data, &|| false)
    }

    /// [`DecisionTree::fit`] that gives up with [`LearningError::Stopped`] once `stop`
    /// says so; it asks before growing each node and before pruning.
    ///
    /// # Errors
    /// As [`DecisionTree::fit`], and [`LearningError::Stopped`].
    pub fn fit_until(
        params: &C45Params,
        data: &Dataset,
        stop: &dyn Fn() -> bool,
    ) -> Result<DecisionTree, LearningError> {
        params.check()?;
        if data.is_empty() {
            return Err(LearningError::EmptyDataset);
        }
        let columns = Columns::new(data);
        let grown = Grower::new(params, data, &columns)
            .grow(stop)
            .ok_or(LearningError::Stopped)?;
        if stop() {
            return Err(LearningError::Stopped);
        }
        let nodes = if params.prune {
            Pruner::new(params, data, &columns, grown).prune()
        } else {
            grown
        };
        let mut nodes = compact(&nodes, 0);
        recount_errors(&mut nodes);
        Ok(DecisionTree {
            attributes: data.attributes().to_vec(),
            classes: data.classes().to_vec(),
            cf: params.cf,
            nodes,
            root: 0,
        })
    }

    /// Classifies `x` (one value per attribute; NaN or a missing trailing value is
    /// unknown and descends every branch, weighted by the branch's training weight).
    pub fn predict(&self, x: &[f64]) -> Prediction {
        let mut sums = vec![0.0; self.classes.len()];
        let mut stack = vec![(self.root, 1.0)];
        let mut only_leaf = None;
        let mut mixed = false;
        while let Some((n, w)) = stack.pop() {
            let node = &self.nodes[n];
            match node.split {
                Split::Leaf => {
                    only_leaf = Some(n);
                    if node.cases > 0.0 {
                        for (s, d) in sums.iter_mut().zip(&node.distribution) {
                            *s += w * d / node.cases;
                        }
                    } else {
                        sums[node.class] += w;
                    }
                }
                ref split => {
                    let value = self.value(x, split);
                    match split.branch(value) {
                        Some(b) => stack.push((split.children()[b], w)),
                        None => {
                            mixed = true;
                            let children = split.children();
                            for &c in children.iter().rev() {
                                let share = if node.cases > 0.0 {
                                    self.nodes[c].cases / node.cases
                                } else {
                                    1.0 / children.len() as f64
                                };
                                if share > 0.0 {
                                    stack.push((c, w * share));
                                }
                            }
                        }
                    }
                }
            }
        }
        let total: f64 = sums.iter().sum();
        let class = match only_leaf {
            Some(leaf) if !mixed => self.nodes[leaf].class,
            _ => first_max(&sums),
        };
        if total > 0.0 {
            sums.iter_mut().for_each(|s| *s /= total);
        } else {
            sums.iter_mut().for_each(|s| *s = 0.0);
            sums[class] = 1.0;
        }
        Prediction {
            class,
            distribution: sums,
        }
    }

    /// Like [`DecisionTree::predict`] but refuses `x` of the wrong length.
    ///
    /// # Errors
    /// [`LearningError::DimensionMismatch`] unless `x.len()` equals the number of attributes.
    #[cfg(test)]
    pub fn try_predict(&self, x: &[f64]) -> Result<Prediction, LearningError> {
        if x.len() != self.attributes.len() {
            return Err(LearningError::DimensionMismatch {
                expected: self.attributes.len(),
                found: x.len(),
            });
        }
        Ok(self.predict(x))
    }

    /// The class of the leaf reached when attribute values are read on demand from `value`
    /// (so that costly features are computed only if a test on the path needs them); `None`
    /// when a value is unknown, for which [`DecisionTree::predict`] mixes branches instead.
    #[cfg(test)]
    pub fn predict_class_lazy(&self, mut value: impl FnMut(usize) -> f64) -> Option<usize> {
        let mut n = self.root;
        loop {
            let node = &self.nodes[n];
            let Some(attribute) = node.split.attribute() else {
                return Some(node.class);
            };
            let b = node.split.branch(value(attribute))?;
            n = node.split.children()[b];
        }
    }

    /// The probability [`DecisionTree::predict`] gives class `class` for `x`, without
    /// allocating when every tested value of `x` is known (one leaf decides).
    pub fn class_probability(&self, x: &[f64], class: usize) -> f64 {
        let mut n = self.root;
        loop {
            let node = &self.nodes[n];
            if let Split::Leaf = node.split {
                let total: f64 = node.distribution.iter().sum();
                return if node.cases > 0.0 && total > 0.0 {
                    node.distribution.get(class).copied().unwrap_or(0.0) / total
                } else {
                    f64::from(u8::from(node.class == class))
                };
            }
            match node.split.branch(self.value(x, &node.split)) {
                Some(b) => n = node.split.children()[b],
                None => {
                    return self
                        .predict(x)
                        .distribution
                        .get(class)
                        .copied()
                        .unwrap_or(0.0);
                }
            }
        }
    }

    /// The predicted class index of `x` (see [`DecisionTree::predict`]).
    pub fn predict_class(&self, x: &[f64]) -> usize {
        // Fast path without allocation: walk down while every tested value is known.
        let mut n = self.root;
        loop {
            let node = &self.nodes[n];
            if let Split::Leaf = node.split {
                return node.class;
            }
            match node.split.branch(self.value(x, &node.split)) {
                Some(b) => n = node.split.children()[b],
                None => return self.predict(x).class,
            }
        }
    }

    /// The conditions `x` meets from the root to its leaf; at an unknown value the
    /// heaviest branch is followed and the step's `value` is `None` (so with unknowns
    /// the leaf's class can differ from [`DecisionTree::predict`], which mixes branches).
    pub fn decision_path(&self, x: &[f64]) -> DecisionPath {
        let mut steps = Vec::new();
        let mut n = self.root;
        loop {
            let node = &self.nodes[n];
            if node.is_leaf() {
                return DecisionPath {
                    steps,
                    class: self.classes[node.class].clone(),
                    cases: node.cases,
                    errors: node.errors,
                };
            }
            let value = self.value(x, &node.split);
            let known = node.split.branch(value);
            let children = node.split.children();
            let b = known.unwrap_or_else(|| {
                let weights: Vec<f64> = children.iter().map(|&c| self.nodes[c].cases).collect();
                first_max(&weights)
            });
            steps.push(PathStep {
                attribute: self.attributes[node.split.attribute().unwrap_or(0)]
                    .name
                    .clone(),
                condition: self.condition(&node.split, b),
                value: known.map(|_| value),
            });
            n = children[b];
        }
    }

    /// Number of nodes (tests and leaves, empty branches included).
    pub fn size(&self) -> usize {
        self.nodes.len()
    }

    /// Number of leaves.
    pub fn leaves(&self) -> usize {
        self.nodes.iter().filter(|n| n.is_leaf()).count()
    }

    /// Number of tests on the longest root-to-leaf path (0 for a single leaf).
    pub fn depth(&self) -> usize {
        let mut deepest = 0;
        let mut stack = vec![(self.root, 0usize)];
        while let Some((n, d)) = stack.pop() {
            deepest = deepest.max(d);
            stack.extend(self.nodes[n].split.children().iter().map(|&c| (c, d + 1)));
        }
        deepest
    }

    /// The attribute declarations the tree was trained on.
    pub fn attributes(&self) -> &[Attribute] {
        &self.attributes
    }

    /// The class names, in index order.
    pub fn classes(&self) -> &[String] {
        &self.classes
    }

    /// The nodes in pre-order (children come after their parent).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Index of the root node.
    pub fn root(&self) -> usize {
        self.root
    }

    /// The pessimistic (upper-limit) number of errors of the whole tree at its CF.
    #[cfg(test)]
    pub fn estimated_errors(&self) -> f64 {
        self.nodes
            .iter()
            .filter(|n| n.is_leaf() && n.cases > 0.0)
            .map(|n| n.errors + add_errs(n.cases, n.errors, self.cf))
            .sum()
    }

    /// Weighted fraction of the rows of `data` classified correctly (0 for no rows).
    pub fn accuracy(&self, data: &Dataset) -> f64 {
        let (mut right, mut total) = (0.0, 0.0);
        for i in 0..data.len() {
            let w = data.weight(i);
            total += w;
            if self.predict_class(data.row(i)) == data.label(i) {
                right += w;
            }
        }
        if total > 0.0 { right / total } else { 0.0 }
    }

    fn value(&self, x: &[f64], split: &Split) -> f64 {
        split
            .attribute()
            .and_then(|a| x.get(a).copied())
            .unwrap_or(f64::NAN)
    }
}

/// Index of the first largest entry (0 for an empty slice).
fn first_max(v: &[f64]) -> usize {
    let mut best = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[best] {
            best = i;
        }
    }
    best
}

/// Keeps only the nodes reachable from `root`, renumbered in pre-order.
fn compact(nodes: &[Node], root: usize) -> Vec<Node> {
    let mut order = Vec::new();
    let mut stack = vec![root];
    while let Some(n) = stack.pop() {
        order.push(n);
        stack.extend(nodes[n].split.children().iter().rev());
    }
    let mut new_index = vec![usize::MAX; nodes.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old] = new;
    }
    order
        .iter()
        .map(|&old| {
            let mut node = nodes[old].clone();
            for c in node.split.children_mut() {
                *c = new_index[*c];
            }
            node
        })
        .collect()
}

/// Sets every node's training errors from the leaves up (nodes are in pre-order).
fn recount_errors(nodes: &mut [Node]) {
    for i in (0..nodes.len()).rev() {
        let errors = if nodes[i].is_leaf() {
            nodes[i].leaf_errors()
        } else {
            nodes[i]
                .split
                .children()
                .iter()
                .map(|&c| nodes[c].errors)
                .sum()
        };
        nodes[i].errors = errors;
    }
}

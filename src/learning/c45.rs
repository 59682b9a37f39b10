//! C4.5 Release 8 decision trees (Quinlan): gain ratio under the average-gain
//! restriction, MDL-penalised thresholds on continuous attributes, fractional
//! cases for unknown values, and error-based pruning with subtree raising.
//!
//! The behaviour follows `shared/reference/c45-release8.md`; where the summary is
//! silent the Release 8 sources decide (see the notes on [`DecisionTree::fit`]).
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

use std::rc::Rc;

use serde::{Deserialize, Serialize};

use super::dataset::{Attribute, AttributeKind, Dataset, LearningError};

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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct PathStep {
    /// Name of the attribute tested.
    pub attribute: String,
    /// The branch taken, e.g. `"<= 0.42"`, `"> 0.42"`, `"= sunny"`.
    pub condition: String,
    /// The case's value, `None` if it was unknown (the heaviest branch was followed).
    pub value: Option<f64>,
}

/// The root-to-leaf path a case follows, with the leaf that decides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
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

impl DecisionPath {
    /// The path as a rule, e.g. `"d_com <= 0.42 ∧ conv_2 > -0.01 → good"`; a step whose
    /// value was unknown is marked `(unknown)`.
    pub fn to_rule_string(&self) -> String {
        let conditions: Vec<String> = self
            .steps
            .iter()
            .map(|s| {
                let mark = if s.value.is_none() { " (unknown)" } else { "" };
                format!("{} {}{mark}", s.attribute, s.condition)
            })
            .collect();
        format!("{} → {}", join_conditions(&conditions), self.class)
    }
}

/// One condition of a [`Rule`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleCondition {
    /// Name of the attribute tested.
    pub attribute: String,
    /// The branch, e.g. `"<= 0.42"` or `"= sunny"`.
    pub condition: String,
}

/// A leaf read as a rule: the conditions on its path and its class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// Conditions from the root down.
    pub conditions: Vec<RuleCondition>,
    /// Class name of the leaf.
    pub class: String,
    /// Training weight at the leaf.
    pub cases: f64,
    /// Training errors at the leaf.
    pub errors: f64,
    /// 100·(1 − pessimistic error rate), the rate being `(errors + AddErrs(cases, errors)) / cases`.
    pub accuracy: f64,
}

impl Rule {
    /// The rule without its number, e.g. `"d_com <= 0.42 ∧ conv_2 > -0.01 → good [85.7%]"`.
    pub fn to_rule_string(&self) -> String {
        let conditions: Vec<String> = self
            .conditions
            .iter()
            .map(|c| format!("{} {}", c.attribute, c.condition))
            .collect();
        format!(
            "{} → {} [{:.1}%]",
            join_conditions(&conditions),
            self.class,
            self.accuracy
        )
    }
}

fn join_conditions(conditions: &[String]) -> String {
    if conditions.is_empty() {
        "true".to_string()
    } else {
        conditions.join(" ∧ ")
    }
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

    /// The tree printed as C4.5 does, one line per branch:
    /// `d_com <= 0.42 :` / `|   conv_2 <= -0.01 : bad (12.0/1.0)`, `outlook = sunny:`.
    ///
    /// Leaves show `class (cases/errors)` with the training errors (omitted when 0);
    /// thresholds print as C's `%g`. Branches come in branch order, as in the
    /// reference (Release 8 itself prints a test's leaf branches first).
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let root = &self.nodes[self.root];
        if root.is_leaf() {
            out.push_str(&self.leaf_text(root));
            out.push('\n');
            return out;
        }
        // (node, next branch, depth)
        let mut stack = vec![(self.root, 0usize, 0usize)];
        while let Some(top) = stack.last_mut() {
            let (n, b, depth) = *top;
            let node = &self.nodes[n];
            let children = node.split.children();
            if b == children.len() {
                stack.pop();
                continue;
            }
            top.1 += 1;
            let child = &self.nodes[children[b]];
            out.push_str(&"|   ".repeat(depth));
            out.push_str(&self.attribute_name(&node.split));
            out.push(' ');
            out.push_str(&self.condition(&node.split, b));
            if matches!(node.split, Split::Threshold { .. }) {
                out.push(' ');
            }
            out.push(':');
            if child.is_leaf() {
                out.push(' ');
                out.push_str(&self.leaf_text(child));
            } else {
                stack.push((children[b], 0, depth + 1));
            }
            out.push('\n');
        }
        out
    }

    /// One rule per leaf that training cases reached, in branch order.
    pub fn rules(&self) -> Vec<Rule> {
        let mut rules = Vec::new();
        let mut path: Vec<RuleCondition> = Vec::new();
        // (node, next branch)
        let mut stack = vec![(self.root, 0usize)];
        while let Some(top) = stack.last_mut() {
            let (n, b) = *top;
            let node = &self.nodes[n];
            if node.is_leaf() {
                if node.cases > 0.0 {
                    let rate =
                        (node.errors + add_errs(node.cases, node.errors, self.cf)) / node.cases;
                    rules.push(Rule {
                        conditions: path.clone(),
                        class: self.classes[node.class].clone(),
                        cases: node.cases,
                        errors: node.errors,
                        accuracy: 100.0 * (1.0 - rate),
                    });
                }
                stack.pop();
                path.pop();
                continue;
            }
            let children = node.split.children();
            if b == children.len() {
                stack.pop();
                path.pop();
                continue;
            }
            top.1 += 1;
            path.push(RuleCondition {
                attribute: self.attribute_name(&node.split),
                condition: self.condition(&node.split, b),
            });
            stack.push((children[b], 0));
        }
        rules
    }

    /// The rules printed one a line: `Rule 1: cond ∧ cond → class [accuracy%]`.
    pub fn rules_text(&self) -> String {
        self.rules()
            .iter()
            .enumerate()
            .map(|(i, r)| format!("Rule {}: {}\n", i + 1, r.to_rule_string()))
            .collect()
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

    fn attribute_name(&self, split: &Split) -> String {
        split
            .attribute()
            .map(|a| self.attributes[a].name.clone())
            .unwrap_or_default()
    }

    fn condition(&self, split: &Split, branch: usize) -> String {
        match split {
            Split::Leaf => String::new(),
            Split::Threshold { threshold, .. } => {
                let op = if branch == 0 { "<=" } else { ">" };
                format!("{op} {}", format_g(*threshold))
            }
            Split::Discrete { attribute, .. } => {
                let values = self.attributes[*attribute].values();
                match values.get(branch) {
                    Some(v) => format!("= {v}"),
                    None => format!("= #{branch}"),
                }
            }
        }
    }

    fn leaf_text(&self, node: &Node) -> String {
        let class = &self.classes[node.class];
        if node.errors > 0.0 {
            format!("{class} ({:.1}/{:.1})", node.cases, node.errors)
        } else {
            format!("{class} ({:.1})", node.cases)
        }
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

/// C's `%g`: 6 significant digits, trailing zeros dropped, exponent form outside 1e-4..1e6.
fn format_g(x: f64) -> String {
    if x == 0.0 {
        return if x.is_sign_negative() { "-0" } else { "0" }.to_string();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let strip = |s: &str| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s.to_string()
        }
    };
    let sci = format!("{x:.5e}");
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    if (-4..6).contains(&exponent) {
        strip(&format!("{:.*}", (5 - exponent) as usize, x))
    } else {
        let sign = if exponent < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", strip(mantissa), exponent.abs())
    }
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

/// Column-major copy of the data, for cache-friendly scans of one attribute.
struct Columns {
    values: Vec<Vec<f64>>,
    labels: Vec<usize>,
    weights: Vec<f64>,
}

impl Columns {
    fn new(data: &Dataset) -> Self {
        let m = data.attributes().len();
        let mut values = vec![Vec::with_capacity(data.len()); m];
        for i in 0..data.len() {
            for (column, &v) in values.iter_mut().zip(data.row(i)) {
                column.push(v);
            }
        }
        Self {
            values,
            labels: (0..data.len()).map(|i| data.label(i)).collect(),
            weights: (0..data.len()).map(|i| data.weight(i)).collect(),
        }
    }
}

#[derive(Clone, Copy)]
enum Kind {
    Continuous,
    Discrete(usize),
}

/// A case in a per-attribute sorted list, with its value and class inline so the
/// threshold sweep reads memory in order.
#[derive(Clone, Copy)]
struct Entry {
    value: f64,
    case: u32,
    class: u32,
}

/// A case at a node, with its class inline.
#[derive(Clone, Copy)]
struct Member {
    case: u32,
    class: u32,
}

/// The cases at a node: all of them, and per continuous attribute those with a
/// known value, sorted by it (kept sorted by stable partitioning down the tree).
struct NodeCases {
    members: Vec<Member>,
    sorted: Vec<Vec<Entry>>,
    /// Every case here still has weight 1 (no case weights, no unknown split above).
    unit: bool,
}

/// Cases with an unknown value of a node's test, with their weights before the split.
struct UnknownCases {
    saved: Vec<(u32, f64)>,
}

enum GrowTask {
    Grow {
        cases: NodeCases,
        parent: Option<(usize, usize)>,
    },
    EmptyLeaf {
        parent: usize,
        branch: usize,
    },
    ScaleUnknown {
        unknown: Rc<UnknownCases>,
        factor: f64,
    },
    RestoreUnknown {
        unknown: Rc<UnknownCases>,
    },
    Finish {
        node: usize,
        attribute: usize,
        leaf_errors: f64,
    },
}

/// Gain, split information and (continuous) the pair of values around the cut.
struct Evaluation {
    gain: f64,
    info: f64,
    cut: Option<(f64, f64)>,
}

const NO_TEST: Evaluation = Evaluation {
    gain: -EPSILON,
    info: 0.0,
    cut: None,
};

/// Release 8's FormTree, run with an explicit stack so deep trees cannot overflow.
struct Grower<'a> {
    min_objs: f64,
    n_classes: usize,
    kinds: Vec<Kind>,
    columns: &'a Columns,
    /// Current weight of each case (fractional below a test its value is unknown for).
    weight: Vec<f64>,
    tested: Vec<u32>,
    in_average: Vec<bool>,
    /// Sorted distinct known values of each continuous attribute over all rows.
    all_values: Vec<Vec<f64>>,
    /// k·log2(k) for integer k, used while every weight at a node is 1.
    xlogx: Vec<f64>,
    unit: bool,
    route: Vec<u32>,
    nodes: Vec<Node>,
    freq_low: Vec<f64>,
    freq_high: Vec<f64>,
    freq_values: Vec<f64>,
    candidates: Vec<(usize, f64, f64)>,
}

impl<'a> Grower<'a> {
    fn new(params: &C45Params, data: &Dataset, columns: &'a Columns) -> Self {
        let n = data.len();
        let kinds: Vec<Kind> = data
            .attributes()
            .iter()
            .map(|a| match &a.kind {
                AttributeKind::Continuous => Kind::Continuous,
                AttributeKind::Discrete(values) => Kind::Discrete(values.len()),
            })
            .collect();
        let many_values = |k: &Kind| matches!(k, Kind::Discrete(v) if *v as f64 >= 0.3 * n as f64);
        let multi_val = kinds.iter().all(many_values);
        let in_average = kinds.iter().map(|k| multi_val || !many_values(k)).collect();
        let n_classes = data.classes().len();
        Self {
            min_objs: params.min_objs,
            n_classes,
            kinds,
            columns,
            weight: columns.weights.clone(),
            tested: vec![0; data.attributes().len()],
            in_average,
            all_values: Vec::new(),
            xlogx: (0..=n).map(|k| xlogx(k as f64)).collect(),
            unit: false,
            route: vec![0; n],
            nodes: Vec::new(),
            freq_low: vec![0.0; n_classes],
            freq_high: vec![0.0; n_classes],
            freq_values: Vec::new(),
            candidates: Vec::new(),
        }
    }

    /// The grown nodes, or `None` when `stop` said so before a node was grown.
    fn grow(mut self, stop: &dyn Fn() -> bool) -> Option<Vec<Node>> {
        let columns = self.columns;
        let n = columns.labels.len();
        let mut sorted = Vec::with_capacity(self.kinds.len());
        for (a, kind) in self.kinds.iter().enumerate() {
            let mut known: Vec<Entry> = Vec::new();
            let mut distinct = Vec::new();
            if let Kind::Continuous = kind {
                known = columns.values[a]
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| !v.is_nan())
                    .map(|(i, &value)| Entry {
                        value,
                        case: i as u32,
                        class: columns.labels[i] as u32,
                    })
                    .collect();
                known
                    .sort_unstable_by(|x, y| x.value.total_cmp(&y.value).then(x.case.cmp(&y.case)));
                distinct = known.iter().map(|e| e.value).collect();
                distinct.dedup();
            }
            sorted.push(known);
            self.all_values.push(distinct);
        }
        let root = NodeCases {
            members: (0..n)
                .map(|i| Member {
                    case: i as u32,
                    class: columns.labels[i] as u32,
                })
                .collect(),
            sorted,
            unit: columns.weights.iter().all(|&w| w == 1.0),
        };
        let mut tasks = vec![GrowTask::Grow {
            cases: root,
            parent: None,
        }];
        while let Some(task) = tasks.pop() {
            match task {
                GrowTask::Grow { .. } if stop() => return None,
                GrowTask::Grow { cases, parent } => self.grow_node(cases, parent, &mut tasks),
                GrowTask::EmptyLeaf { parent, branch } => {
                    let index = self.nodes.len();
                    self.link(parent, branch, index);
                    self.nodes.push(Node {
                        class: self.nodes[parent].class,
                        cases: 0.0,
                        errors: 0.0,
                        distribution: vec![0.0; self.n_classes],
                        split: Split::Leaf,
                    });
                }
                GrowTask::ScaleUnknown { unknown, factor } => {
                    for &(i, w) in &unknown.saved {
                        self.weight[i as usize] = w * factor;
                    }
                }
                GrowTask::RestoreUnknown { unknown } => {
                    for &(i, w) in &unknown.saved {
                        self.weight[i as usize] = w;
                    }
                }
                GrowTask::Finish {
                    node,
                    attribute,
                    leaf_errors,
                } => {
                    self.tested[attribute] -= 1;
                    let subtree_errors: f64 = self.nodes[node]
                        .split
                        .children()
                        .iter()
                        .map(|&c| self.nodes[c].errors)
                        .sum();
                    if subtree_errors >= leaf_errors - EPSILON {
                        // No better than a leaf: drop the subtree (it is all after `node`).
                        self.nodes.truncate(node + 1);
                        self.nodes[node].split = Split::Leaf;
                        self.nodes[node].errors = leaf_errors;
                    } else {
                        self.nodes[node].errors = subtree_errors;
                    }
                }
            }
        }
        Some(self.nodes)
    }

    fn link(&mut self, parent: usize, branch: usize, child: usize) {
        if let Some(slot) = self.nodes[parent].split.children_mut().get_mut(branch) {
            *slot = child;
        }
    }

    fn xlx(&self, x: f64) -> f64 {
        if self.unit
            && let Some(&v) = self.xlogx.get(x as usize)
        {
            return v;
        }
        xlogx(x)
    }

    fn total_info(&self, counts: &[f64]) -> f64 {
        let mut sum = 0.0;
        let mut total = 0.0;
        for &c in counts {
            sum += self.xlx(c);
            total += c;
        }
        self.xlx(total) - sum
    }

    fn case_weight(&self, unit: bool, case: u32) -> f64 {
        if unit {
            1.0
        } else {
            self.weight[case as usize]
        }
    }

    fn grow_node(
        &mut self,
        cases: NodeCases,
        parent: Option<(usize, usize)>,
        tasks: &mut Vec<GrowTask>,
    ) {
        let index = self.nodes.len();
        if let Some((p, b)) = parent {
            self.link(p, b, index);
        }
        let unit = cases.unit;
        let mut distribution = vec![0.0; self.n_classes];
        let mut total = 0.0;
        for m in &cases.members {
            let w = self.case_weight(unit, m.case);
            distribution[m.class as usize] += w;
            total += w;
        }
        self.unit = unit;
        let best_class = first_max(&distribution);
        let best_weight = distribution[best_class];
        let leaf_errors = total - best_weight;
        self.nodes.push(Node {
            class: best_class,
            cases: total,
            errors: leaf_errors,
            distribution,
            split: Split::Leaf,
        });
        if best_weight == total || total < 2.0 * self.min_objs {
            return;
        }

        let m = self.kinds.len();
        let mut evaluations = Vec::with_capacity(m);
        let mut possible = 0usize;
        let mut average_gain = 0.0;
        for a in 0..m {
            let evaluation = match self.kinds[a] {
                Kind::Continuous if unit => {
                    self.evaluate_continuous::<true>(&cases.sorted[a], total)
                }
                Kind::Continuous => self.evaluate_continuous::<false>(&cases.sorted[a], total),
                Kind::Discrete(values) if self.tested[a] == 0 => {
                    self.evaluate_discrete(a, values, &cases, total)
                }
                Kind::Discrete(_) => NO_TEST,
            };
            if evaluation.gain > -EPSILON && self.in_average[a] {
                possible += 1;
                average_gain += evaluation.gain;
            }
            evaluations.push(evaluation);
        }
        let average_gain = if possible > 0 {
            average_gain / possible as f64
        } else {
            1e6
        };
        let mut best: Option<usize> = None;
        let mut best_worth = -EPSILON;
        for (a, e) in evaluations.iter().enumerate() {
            if e.gain > -EPSILON {
                let worth = if e.gain >= average_gain - EPSILON && e.info > EPSILON {
                    e.gain / e.info
                } else {
                    -EPSILON
                };
                if worth > best_worth {
                    best = Some(a);
                    best_worth = worth;
                }
            }
        }
        let Some(attribute) = best else {
            return;
        };

        let (split, branches) = match (self.kinds[attribute], evaluations[attribute].cut) {
            (Kind::Continuous, Some((low, high))) => {
                let threshold = self.threshold(attribute, low, high);
                (
                    Split::Threshold {
                        attribute,
                        threshold,
                        children: [0, 0],
                    },
                    2,
                )
            }
            (Kind::Discrete(values), _) => (
                Split::Discrete {
                    attribute,
                    children: vec![0; values],
                },
                values,
            ),
            (Kind::Continuous, None) => return,
        };
        // Route every case: known ones to their branch, the rest stay UNKNOWN.
        let mut known_weight = vec![0.0; branches];
        let mut known_count = vec![0usize; branches];
        for m in &cases.members {
            self.route[m.case as usize] = UNKNOWN;
        }
        if let Split::Threshold { threshold, .. } = split {
            for e in &cases.sorted[attribute] {
                let b = usize::from(e.value > threshold);
                self.route[e.case as usize] = b as u32;
                known_weight[b] += self.case_weight(unit, e.case);
                known_count[b] += 1;
            }
        } else {
            let column = &self.columns.values[attribute];
            for m in &cases.members {
                if let Some(b) = split.branch(column[m.case as usize]) {
                    self.route[m.case as usize] = b as u32;
                    known_weight[b] += self.case_weight(unit, m.case);
                    known_count[b] += 1;
                }
            }
        }
        let mut saved = Vec::new();
        let mut unknown_weight = 0.0;
        for m in &cases.members {
            if self.route[m.case as usize] == UNKNOWN {
                let w = self.case_weight(unit, m.case);
                saved.push((m.case, w));
                unknown_weight += w;
            }
        }
        let known_cases = total - unknown_weight;
        self.nodes[index].split = split;
        self.tested[attribute] += 1;

        let has_unknown = !saved.is_empty();
        let children = self.partition(cases, &known_count, saved.len(), unit && !has_unknown);
        let unknown = Rc::new(UnknownCases { saved });
        tasks.push(GrowTask::Finish {
            node: index,
            attribute,
            leaf_errors,
        });
        if has_unknown {
            tasks.push(GrowTask::RestoreUnknown {
                unknown: Rc::clone(&unknown),
            });
        }
        for (b, child) in children.into_iter().enumerate().rev() {
            match child {
                Some(cases) => {
                    tasks.push(GrowTask::Grow {
                        cases,
                        parent: Some((index, b)),
                    });
                    if has_unknown {
                        tasks.push(GrowTask::ScaleUnknown {
                            unknown: Rc::clone(&unknown),
                            factor: known_weight[b] / known_cases,
                        });
                    }
                }
                None => tasks.push(GrowTask::EmptyLeaf {
                    parent: index,
                    branch: b,
                }),
            }
        }
    }

    /// Distributes a node's cases to the branches given by `self.route`, keeping every
    /// list's order; unknown cases go to every branch that has known cases.
    fn partition(
        &self,
        cases: NodeCases,
        known_count: &[usize],
        unknown_count: usize,
        unit: bool,
    ) -> Vec<Option<NodeCases>> {
        fn distribute<T: Copy>(
            list: &[T],
            case: impl Fn(&T) -> u32,
            route: &[u32],
            known_count: &[usize],
            unknown_count: usize,
        ) -> Vec<Vec<T>> {
            let mut out: Vec<Vec<T>> = known_count
                .iter()
                .map(|&k| {
                    if k > 0 {
                        Vec::with_capacity(k + unknown_count)
                    } else {
                        Vec::new()
                    }
                })
                .collect();
            for item in list {
                match route[case(item) as usize] {
                    UNKNOWN => {
                        for (o, &k) in out.iter_mut().zip(known_count) {
                            if k > 0 {
                                o.push(*item);
                            }
                        }
                    }
                    b => out[b as usize].push(*item),
                }
            }
            out
        }
        let branches = known_count.len();
        let route = &self.route;
        let mut members = distribute(
            &cases.members,
            |m| m.case,
            route,
            known_count,
            unknown_count,
        )
        .into_iter();
        let mut sorted: Vec<std::vec::IntoIter<Vec<Entry>>> = cases
            .sorted
            .iter()
            .map(|list| {
                if list.is_empty() {
                    Vec::new().into_iter()
                } else {
                    distribute(list, |e| e.case, route, known_count, unknown_count).into_iter()
                }
            })
            .collect();
        drop(cases);
        (0..branches)
            .map(|b| {
                let members = members.next().unwrap_or_default();
                let sorted: Vec<Vec<Entry>> = sorted
                    .iter_mut()
                    .map(|lists| lists.next().unwrap_or_default())
                    .collect();
                (known_count[b] > 0).then_some(NodeCases {
                    members,
                    sorted,
                    unit,
                })
            })
            .collect()
    }

    /// The largest training value of `attribute` not above the midpoint of `low` and
    /// `high` (two consecutive values at the node), as Release 8's `GreatestValueBelow`.
    fn threshold(&self, attribute: usize, low: f64, high: f64) -> f64 {
        let middle = (low + high) / 2.0;
        let values = &self.all_values[attribute];
        let k = values.partition_point(|&v| v <= middle);
        let t = if k > 0 { values[k - 1] } else { low };
        // Guards against a midpoint rounded up to `high` for huge values.
        if t >= high { low } else { t.max(low) }
    }

    /// Release 8's `EvalContinuousAtt` over the node's known cases, sorted by value;
    /// `UNIT` says every weight is 1, so weights need not be read.
    fn evaluate_continuous<const UNIT: bool>(&mut self, known: &[Entry], total: f64) -> Evaluation {
        let mut low_freq = std::mem::take(&mut self.freq_low);
        let mut high_freq = std::mem::take(&mut self.freq_high);
        let mut candidates = std::mem::take(&mut self.candidates);
        low_freq.iter_mut().for_each(|f| *f = 0.0);
        high_freq.iter_mut().for_each(|f| *f = 0.0);
        candidates.clear();

        let mut known_items = 0.0;
        for e in known {
            let w = self.case_weight(UNIT, e.case);
            known_items += w;
            high_freq[e.class as usize] += w;
        }
        let mut result = NO_TEST;
        if known_items >= 2.0 * self.min_objs {
            let unknown_items = (total - known_items).max(0.0);
            let unknown_rate = 1.0 - known_items / total;
            let base_info = self.total_info(&high_freq) / known_items;
            let mut min_split = 0.10 * known_items / self.n_classes as f64;
            if min_split <= self.min_objs {
                min_split = self.min_objs;
            } else if min_split > 25.0 {
                min_split = 25.0;
            }
            let mut low_items = 0.0;
            for (p, pair) in known.windows(2).enumerate() {
                let (e, next) = (pair[0], pair[1]);
                let c = e.class as usize;
                let w = self.case_weight(UNIT, e.case);
                low_items += w;
                low_freq[c] += w;
                high_freq[c] -= w;
                if low_items < min_split {
                    continue;
                }
                if low_items > known_items - min_split {
                    break;
                }
                if e.value < next.value - SAME_VALUE {
                    let this_info = self.total_info(&low_freq) + self.total_info(&high_freq);
                    let gain = (1.0 - unknown_rate) * (base_info - this_info / known_items);
                    candidates.push((p, gain, low_items));
                }
            }
            let tries = candidates.len();
            let thresh_cost = if tries > 1 {
                (tries as f64).log2() / total
            } else {
                0.0
            };
            let mut best = None;
            let mut best_value = 0.0;
            for &(p, gain, low) in &candidates {
                let value = gain - thresh_cost;
                if value > best_value {
                    best = Some((p, low));
                    best_value = value;
                }
            }
            if let Some((p, low)) = best {
                let info = self.total_info(&[unknown_items, low, known_items - low]) / total;
                result = Evaluation {
                    gain: best_value,
                    info,
                    cut: Some((known[p].value, known[p + 1].value)),
                };
            }
        }
        self.freq_low = low_freq;
        self.freq_high = high_freq;
        self.candidates = candidates;
        result
    }

    /// Release 8's `EvalDiscreteAtt`.
    fn evaluate_discrete(
        &mut self,
        a: usize,
        values: usize,
        cases: &NodeCases,
        total: f64,
    ) -> Evaluation {
        let n_classes = self.n_classes;
        let column = &self.columns.values[a];
        // Row v of the table is value v − 1; row 0 holds the unknowns.
        let mut freq = std::mem::take(&mut self.freq_values);
        freq.clear();
        freq.resize((values + 1) * n_classes, 0.0);
        for m in &cases.members {
            let v = column[m.case as usize];
            let row = if v.is_nan() { 0 } else { v as usize + 1 };
            freq[row * n_classes + m.class as usize] += self.case_weight(cases.unit, m.case);
        }
        let value_freq: Vec<f64> = freq.chunks(n_classes).map(|r| r.iter().sum()).collect();
        let result = if total <= value_freq[0] {
            NO_TEST
        } else {
            let unknown_rate = value_freq[0] / total;
            let known_items = total - value_freq[0];
            let mut class_sum = 0.0;
            for c in 0..n_classes {
                let count: f64 = (1..=values).map(|v| freq[v * n_classes + c]).sum();
                class_sum += self.xlx(count);
            }
            let base_info = (self.xlx(known_items) - class_sum) / known_items;
            let reasonable = value_freq[1..]
                .iter()
                .filter(|&&f| f >= self.min_objs)
                .count();
            let gain = if known_items == 0.0 || reasonable < 2 {
                -EPSILON
            } else {
                let this_info: f64 = (1..=values)
                    .map(|v| self.total_info(&freq[v * n_classes..(v + 1) * n_classes]))
                    .sum();
                (1.0 - unknown_rate) * (base_info - this_info / known_items)
            };
            Evaluation {
                gain,
                info: self.total_info(&value_freq) / total,
                cut: None,
            }
        };
        self.freq_values = freq;
        result
    }
}

fn xlogx(x: f64) -> f64 {
    if x > 0.0 { x * x.log2() } else { 0.0 }
}

#[derive(Clone, Copy, PartialEq)]
enum Stage {
    Start,
    Branches,
    BranchEstimate,
    Raised,
}

/// One activation of Release 8's `EstimateErrors(T, cases lo..hi, update)`.
struct Frame {
    node: usize,
    lo: usize,
    hi: usize,
    update: bool,
    stage: Stage,
    leaf_estimate: f64,
    known_start: usize,
    branch_end: usize,
    branch: usize,
    awaiting_child: bool,
    known_cases: f64,
    unknown_saved: Vec<(u32, f64)>,
    tree_errors: f64,
    max_factor: f64,
    max_branch: Option<usize>,
}

impl Frame {
    fn new(node: usize, lo: usize, hi: usize, update: bool) -> Self {
        Self {
            node,
            lo,
            hi,
            update,
            stage: Stage::Start,
            leaf_estimate: 0.0,
            known_start: lo,
            branch_end: lo,
            branch: 0,
            awaiting_child: false,
            known_cases: 0.0,
            unknown_saved: Vec::new(),
            tree_errors: 0.0,
            max_factor: 0.0,
            max_branch: None,
        }
    }
}

/// Release 8's error-based pruning, on one permuted array of case indices like the
/// original (a node's cases are a range of it), with an explicit stack.
struct Pruner<'a> {
    nodes: Vec<Node>,
    columns: &'a Columns,
    n_classes: usize,
    cf: f64,
    raising: bool,
    items: Vec<u32>,
    weight: Vec<f64>,
}

impl<'a> Pruner<'a> {
    fn new(params: &C45Params, data: &Dataset, columns: &'a Columns, nodes: Vec<Node>) -> Self {
        Self {
            nodes,
            columns,
            n_classes: data.classes().len(),
            cf: params.cf,
            raising: params.subtree_raising,
            items: (0..data.len() as u32).collect(),
            weight: columns.weights.clone(),
        }
    }

    fn prune(mut self) -> Vec<Node> {
        let n = self.items.len();
        self.estimate(0, 0, n, true);
        self.nodes
    }

    /// Moves the cases in `lo..hi` that take `branch` (`None`: unknown) to the front
    /// and returns the end of that group.
    fn group(&mut self, node: usize, branch: Option<usize>, lo: usize, hi: usize) -> usize {
        let split = &self.nodes[node].split;
        let column = split.attribute().map(|a| &self.columns.values[a]);
        let mut k = lo;
        for i in lo..hi {
            let case = self.items[i] as usize;
            let value = column.map_or(f64::NAN, |c| c[case]);
            if split.branch(value) == branch {
                self.items.swap(k, i);
                k += 1;
            }
        }
        k
    }

    fn weight_of(&self, lo: usize, hi: usize) -> f64 {
        self.items[lo..hi]
            .iter()
            .map(|&i| self.weight[i as usize])
            .sum()
    }

    fn estimate(&mut self, node: usize, lo: usize, hi: usize, update: bool) -> f64 {
        let mut stack = vec![Frame::new(node, lo, hi, update)];
        let mut returned = 0.0;
        while let Some(frame) = stack.last_mut() {
            match frame.stage {
                Stage::Start => {
                    let is_leaf = self.nodes[frame.node].is_leaf();
                    if frame.update || is_leaf {
                        let mut distribution = vec![0.0; self.n_classes];
                        let mut cases = 0.0;
                        for &i in &self.items[frame.lo..frame.hi] {
                            let w = self.weight[i as usize];
                            distribution[self.columns.labels[i as usize]] += w;
                            cases += w;
                        }
                        let node = &mut self.nodes[frame.node];
                        let mut best = node.class;
                        for (c, &d) in distribution.iter().enumerate() {
                            if d > distribution[best] {
                                best = c;
                            }
                        }
                        let leaf_errors = cases - distribution[best];
                        frame.leaf_estimate = leaf_errors + add_errs(cases, leaf_errors, self.cf);
                        if frame.update {
                            node.cases = cases;
                            node.class = best;
                            node.distribution = distribution;
                        }
                        if is_leaf {
                            returned = frame.leaf_estimate;
                            stack.pop();
                            continue;
                        }
                    }
                    let known_start = self.group(frame.node, None, frame.lo, frame.hi);
                    frame.known_start = known_start;
                    frame.known_cases = self.weight_of(known_start, frame.hi);
                    frame.unknown_saved = self.items[frame.lo..known_start]
                        .iter()
                        .map(|&i| (i, self.weight[i as usize]))
                        .collect();
                    frame.stage = Stage::Branches;
                }
                Stage::Branches => {
                    if frame.awaiting_child {
                        frame.tree_errors += returned;
                        self.group(frame.node, None, frame.lo, frame.branch_end);
                        for &(i, w) in &frame.unknown_saved {
                            self.weight[i as usize] = w;
                        }
                        frame.awaiting_child = false;
                        frame.branch += 1;
                    }
                    let children = self.nodes[frame.node].split.children().len();
                    let mut next = None;
                    while frame.branch < children {
                        let end =
                            self.group(frame.node, Some(frame.branch), frame.known_start, frame.hi);
                        if end > frame.known_start {
                            let factor = self.weight_of(frame.known_start, end) / frame.known_cases;
                            if factor >= frame.max_factor {
                                frame.max_branch = Some(frame.branch);
                                frame.max_factor = factor;
                            }
                            for &(i, w) in &frame.unknown_saved {
                                self.weight[i as usize] = w * factor;
                            }
                            frame.branch_end = end;
                            frame.awaiting_child = true;
                            let child = self.nodes[frame.node].split.children()[frame.branch];
                            next = Some(Frame::new(child, frame.lo, end, frame.update));
                            break;
                        }
                        frame.branch += 1;
                    }
                    if let Some(child) = next {
                        stack.push(child);
                        continue;
                    }
                    if !frame.update {
                        returned = frame.tree_errors;
                        stack.pop();
                        continue;
                    }
                    let Some(largest) = frame.max_branch else {
                        // No case reached any branch; cannot happen for the training cases.
                        self.nodes[frame.node].split = Split::Leaf;
                        returned = frame.leaf_estimate;
                        stack.pop();
                        continue;
                    };
                    if self.raising {
                        let child = self.nodes[frame.node].split.children()[largest];
                        let (lo, hi) = (frame.lo, frame.hi);
                        frame.stage = Stage::BranchEstimate;
                        stack.push(Frame::new(child, lo, hi, false));
                    } else {
                        frame.stage = Stage::BranchEstimate;
                        returned = f64::INFINITY;
                    }
                }
                Stage::BranchEstimate => {
                    let branch_errors = returned;
                    let leaf = frame.leaf_estimate;
                    let tree = frame.tree_errors;
                    if leaf <= branch_errors + 0.1 && leaf <= tree + 0.1 {
                        self.nodes[frame.node].split = Split::Leaf;
                        returned = leaf;
                        stack.pop();
                    } else if branch_errors <= tree + 0.1 {
                        let largest = frame.max_branch.unwrap_or(0);
                        let child = self.nodes[frame.node].split.children()[largest];
                        let (lo, hi) = (frame.lo, frame.hi);
                        frame.stage = Stage::Raised;
                        stack.push(Frame::new(child, lo, hi, true));
                    } else {
                        returned = tree;
                        stack.pop();
                    }
                }
                Stage::Raised => {
                    let largest = frame.max_branch.unwrap_or(0);
                    let child = self.nodes[frame.node].split.children()[largest];
                    self.nodes[frame.node] = self.nodes[child].clone();
                    stack.pop();
                }
            }
        }
        returned
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn golf() -> Dataset {
        let mut d = Dataset::new(
            vec![
                Attribute::discrete("outlook", &["sunny", "overcast", "rain"]),
                Attribute::continuous("temperature"),
                Attribute::continuous("humidity"),
                Attribute::discrete("windy", &["true", "false"]),
            ],
            vec!["Play".into(), "Don't Play".into()],
        )
        .unwrap();
        let rows: [(f64, f64, f64, f64, usize); 14] = [
            (0., 75., 70., 0., 0),
            (0., 80., 90., 0., 1),
            (0., 85., 85., 1., 1),
            (0., 72., 95., 1., 1),
            (0., 69., 70., 1., 0),
            (1., 72., 90., 0., 0),
            (1., 83., 78., 1., 0),
            (1., 64., 65., 0., 0),
            (1., 81., 75., 1., 0),
            (2., 71., 80., 0., 1),
            (2., 65., 70., 0., 1),
            (2., 75., 80., 1., 0),
            (2., 68., 80., 1., 0),
            (2., 70., 96., 1., 0),
        ];
        for (o, t, h, w, c) in rows {
            d.push(&[o, t, h, w], c).unwrap();
        }
        d
    }

    const GOLF_TREE: &str = "\
outlook = sunny:
|   humidity <= 75 : Play (2.0)
|   humidity > 75 : Don't Play (3.0)
outlook = overcast: Play (4.0)
outlook = rain:
|   windy = true: Don't Play (2.0)
|   windy = false: Play (3.0)
";

    fn unpruned() -> C45Params {
        C45Params {
            prune: false,
            ..C45Params::default()
        }
    }

    /// Splits and classes only, to compare trees whose counts differ.
    fn shape(tree: &DecisionTree) -> Vec<(Split, usize)> {
        tree.nodes()
            .iter()
            .map(|n| (n.split.clone(), n.class))
            .collect()
    }

    /// Deterministic xorshift for test data.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn noisy(n: usize, seed: u64, unknown_rate: f64) -> Dataset {
        let mut rng = Rng(seed);
        let mut d = Dataset::new(
            vec![
                Attribute::continuous("a"),
                Attribute::continuous("b"),
                Attribute::discrete("c", &["x", "y", "z"]),
            ],
            vec!["no".into(), "yes".into()],
        )
        .unwrap();
        for _ in 0..n {
            let a = (rng.next() * 100.0).round() / 100.0;
            let b = (rng.next() * 100.0).round() / 100.0;
            let c = (rng.next() * 3.0).floor().min(2.0);
            let mut class = usize::from(a + 0.3 * c > b + 0.2);
            if rng.next() < 0.15 {
                class = 1 - class;
            }
            let mut row = [a, b, c];
            for v in &mut row {
                if rng.next() < unknown_rate {
                    *v = f64::NAN;
                }
            }
            d.push(&row, class).unwrap();
        }
        d
    }

    #[test]
    fn confidence_coefficient_for_cf_025_is_0_6925() {
        assert!((confidence_z(0.25) - 0.6925).abs() < 1e-12);
        assert!((confidence_z(0.25).powi(2) - 0.47956).abs() < 1e-5);
        assert_eq!(confidence_z(0.001), 3.09);
    }

    #[test]
    fn add_errs_matches_the_release_8_check_values() {
        let cases = [
            (2.0, 0.0, 0.500, 1e-3),
            (3.0, 0.0, 0.370, 1e-3),
            (4.0, 0.0, 0.2929, 1e-4),
            (6.0, 0.0, 0.2063, 1e-4),
            (9.0, 0.0, 0.1428, 1e-4),
            (16.0, 1.0, 0.1567, 1e-4),
            (14.0, 5.0, 0.4854, 1e-4),
        ];
        for (n, e, u, tolerance) in cases {
            let got = (e + add_errs(n, e, 0.25)) / n;
            assert!(
                (got - u).abs() <= tolerance / 2.0 + 1e-9,
                "U({n},{e}) = {got}, expected {u}"
            );
        }
        // The interpolated and the "almost all wrong" branches.
        let v0 = add_errs(10.0, 0.0, 0.25);
        let v1 = add_errs(10.0, 1.0, 0.25);
        assert!((add_errs(10.0, 0.5, 0.25) - (v0 + 0.5 * (v1 - v0))).abs() < 1e-12);
        assert!((add_errs(4.0, 3.6, 0.25) - 0.67 * 0.4).abs() < 1e-12);
    }

    #[test]
    fn fast_paths_agree_with_predict() {
        let data = golf();
        let tree = DecisionTree::fit(&C45Params::default(), &data).unwrap();
        let mut rows: Vec<Vec<f64>> = (0..data.len()).map(|i| data.row(i).to_vec()).collect();
        rows.push(vec![0.0, f64::NAN, f64::NAN, 1.0]);
        rows.push(vec![f64::NAN, 70.0, 90.0, f64::NAN]);
        for x in &rows {
            let p = tree.predict(x);
            assert_eq!(tree.predict_class(x), p.class);
            for c in 0..2 {
                assert!((tree.class_probability(x, c) - p.distribution[c]).abs() < 1e-12);
            }
            match tree.predict_class_lazy(|a| x[a]) {
                Some(c) => assert_eq!(c, p.class),
                None => assert!(x.iter().any(|v| v.is_nan())),
            }
        }
    }

    #[test]
    fn golf_tree_is_quinlans_tree() {
        let data = golf();
        for params in [C45Params::default(), unpruned()] {
            let tree = DecisionTree::fit(&params, &data).unwrap();
            assert_eq!(tree.to_text(), GOLF_TREE);
            assert_eq!(tree.accuracy(&data), 1.0);
            assert_eq!((tree.size(), tree.leaves(), tree.depth()), (8, 5, 2));
        }
    }

    #[test]
    fn a_fit_asked_to_stop_stops_and_one_never_asked_is_the_same_tree() {
        let data = golf();
        let asked = std::cell::Cell::new(0);
        let stopped = DecisionTree::fit_until(&C45Params::default(), &data, &|| {
            asked.set(asked.get() + 1);
            asked.get() > 2
        });
        assert_eq!(stopped.unwrap_err(), LearningError::Stopped);
        let tree = DecisionTree::fit_until(&C45Params::default(), &data, &|| false).unwrap();
        assert_eq!(tree.to_text(), GOLF_TREE);
    }

    #[test]
    fn golf_tree_predicts_and_explains() {
        let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
        let play = 0;
        let dont = 1;
        assert_eq!(tree.predict_class(&[0.0, 70.0, 75.0, 0.0]), play);
        assert_eq!(tree.predict_class(&[0.0, 70.0, 75.5, 0.0]), dont);
        assert_eq!(tree.predict_class(&[1.0, 99.0, 99.0, 0.0]), play);
        assert_eq!(tree.predict_class(&[2.0, 60.0, 60.0, 0.0]), dont);
        assert_eq!(tree.predict_class(&[2.0, 60.0, 60.0, 1.0]), play);
        let p = tree.predict(&[2.0, 60.0, 60.0, 1.0]);
        assert_eq!(p.distribution, vec![1.0, 0.0]);
        assert_eq!(p.confidence(), 1.0);

        let path = tree.decision_path(&[0.0, 70.0, 90.0, 0.0]);
        assert_eq!(
            path.to_rule_string(),
            "outlook = sunny ∧ humidity > 75 → Don't Play"
        );
        assert_eq!(path.steps[1].value, Some(90.0));
        assert_eq!((path.cases, path.errors), (3.0, 0.0));

        // Unknown humidity: the heavier branch (3 cases) is followed and marked.
        let path = tree.decision_path(&[0.0, 70.0, f64::NAN, 0.0]);
        assert_eq!(path.steps[1].condition, "> 75");
        assert_eq!(path.steps[1].value, None);
        assert_eq!(
            path.to_rule_string(),
            "outlook = sunny ∧ humidity > 75 (unknown) → Don't Play"
        );
        // ... while the prediction mixes both branches 2 : 3.
        let p = tree.predict(&[0.0, 70.0, f64::NAN, 0.0]);
        assert!((p.distribution[play] - 0.4).abs() < 1e-12);
        assert_eq!(p.class, dont);
        // Missing trailing values count as unknown rather than panicking.
        assert_eq!(tree.predict(&[]).distribution.len(), 2);
        assert_eq!(
            tree.try_predict(&[0.0]).unwrap_err(),
            LearningError::DimensionMismatch {
                expected: 4,
                found: 1
            }
        );
    }

    #[test]
    fn golf_rules_carry_pessimistic_accuracy() {
        let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
        assert_eq!(
            tree.rules_text(),
            "\
Rule 1: outlook = sunny ∧ humidity <= 75 → Play [50.0%]
Rule 2: outlook = sunny ∧ humidity > 75 → Don't Play [63.0%]
Rule 3: outlook = overcast → Play [70.7%]
Rule 4: outlook = rain ∧ windy = true → Don't Play [50.0%]
Rule 5: outlook = rain ∧ windy = false → Play [63.0%]
"
        );
        let rules = tree.rules();
        assert_eq!(rules.len(), 5);
        assert_eq!(rules[2].cases, 4.0);
        assert!((rules[2].accuracy - 100.0 * (1.0 - 0.2929)).abs() < 0.01);
        // Book figures for the pruned golf tree: 0 + 1.0 + 1.1 + 1.2 + 1.0 + 1.1 errors.
        assert!((tree.estimated_errors() - 5.39).abs() < 0.01);
    }

    #[test]
    fn a_single_class_gives_a_single_leaf() {
        let mut d = golf();
        d = d.subset(&[5, 6, 7, 8]);
        let tree = DecisionTree::fit(&C45Params::default(), &d).unwrap();
        assert_eq!(tree.to_text(), "Play (4.0)\n");
        assert_eq!(tree.depth(), 0);
        assert_eq!(tree.rules_text(), "Rule 1: true → Play [70.7%]\n");
    }

    #[test]
    fn format_g_prints_like_c() {
        for (x, s) in [
            (75.0, "75"),
            (0.42, "0.42"),
            (-0.01, "-0.01"),
            (1234567.0, "1.23457e+06"),
            (123456.0, "123456"),
            (0.0001, "0.0001"),
            (0.00001234, "1.234e-05"),
            (2.5e-10, "2.5e-10"),
            (0.0, "0"),
            (1.0 / 3.0, "0.333333"),
            (999999.5, "1e+06"),
        ] {
            assert_eq!(format_g(x), s, "{x}");
        }
    }

    #[test]
    fn unknown_values_fit_and_mix_branches() {
        let data = noisy(300, 7, 0.1);
        let tree = DecisionTree::fit(&C45Params::default(), &data).unwrap();
        assert!(tree.size() > 1);
        assert!(tree.accuracy(&data) > 0.7);
        // Fractional cases show up in the counts.
        assert!(tree.nodes().iter().any(|n| n.cases.fract() != 0.0));

        let root = &tree.nodes()[tree.root()];
        let attribute = root.split.attribute().unwrap();
        let mut x = vec![0.5, 0.5, 1.0];
        x[attribute] = f64::NAN;
        // Expected: the branches' predictions weighted by their training weight.
        let mut expected = vec![0.0; 2];
        for &c in root.split.children() {
            let sub = DecisionTree {
                nodes: compact(tree.nodes(), c),
                root: 0,
                ..tree.clone()
            };
            let share = tree.nodes()[c].cases / root.cases;
            for (e, p) in expected.iter_mut().zip(sub.predict(&x).distribution) {
                *e += share * p;
            }
        }
        let got = tree.predict(&x).distribution;
        for (g, e) in got.iter().zip(&expected) {
            assert!((g - e).abs() < 1e-9, "{got:?} vs {expected:?}");
        }
        let all_unknown = tree.predict(&[f64::NAN; 3]);
        assert!((all_unknown.distribution.iter().sum::<f64>() - 1.0).abs() < 1e-9);
        assert!(all_unknown.distribution.iter().all(|&p| p > 0.0 && p < 1.0));
    }

    #[test]
    fn an_unknown_root_value_gives_the_weighted_mix_of_leaves() {
        let mut d = Dataset::new(
            vec![Attribute::continuous("x"), Attribute::continuous("noise")],
            vec!["a".into(), "b".into()],
        )
        .unwrap();
        for i in 0..20 {
            d.push(&[i as f64, (i * 7 % 5) as f64], usize::from(i >= 12))
                .unwrap();
        }
        d.push(&[f64::NAN, 1.0], 0).unwrap();
        let tree = DecisionTree::fit(&C45Params::default(), &d).unwrap();
        assert_eq!(tree.leaves(), 2);
        // The unknown case went both ways: 13 of the 21 cases on the left.
        let left = &tree.nodes()[1];
        assert!((left.cases - (12.0 + 12.0 / 20.0)).abs() < 1e-12);
        let p = tree.predict(&[f64::NAN, 0.0]);
        assert!((p.distribution[0] - (12.0 + 12.0 / 20.0 + 8.0 / 20.0) / 21.0).abs() < 1e-12);
        assert_eq!(p.class, 0);
    }

    #[test]
    fn doubling_weights_keeps_the_tree_structure() {
        // C4.5's MINOBJS, MinSplit, MDL term and AddErrs are absolute weights, so this
        // holds for data whose splits are clear of those limits, like these.
        let mut rng = Rng(11);
        let mut single = Dataset::new(
            vec![Attribute::continuous("x"), Attribute::continuous("y")],
            vec!["a".into(), "b".into()],
        )
        .unwrap();
        let mut double = single.clone();
        for _ in 0..200 {
            let x = (rng.next() * 1000.0).round() / 1000.0;
            let y = (rng.next() * 1000.0).round() / 1000.0;
            let class = usize::from(x > 0.5 && y > 0.3);
            single.push(&[x, y], class).unwrap();
            double.push_weighted(&[x, y], class, 2.0).unwrap();
        }
        for params in [C45Params::default(), unpruned()] {
            let a = DecisionTree::fit(&params, &single).unwrap();
            let b = DecisionTree::fit(&params, &double).unwrap();
            assert_eq!(shape(&a), shape(&b));
            assert!(a.size() > 1);
            for (na, nb) in a.nodes().iter().zip(b.nodes()) {
                assert_eq!(2.0 * na.cases, nb.cases);
            }
        }
    }

    #[test]
    fn golf_with_doubled_weights_keeps_its_unpruned_tree() {
        let data = golf();
        let mut double = Dataset::new(data.attributes().to_vec(), data.classes().to_vec()).unwrap();
        for i in 0..data.len() {
            double
                .push_weighted(data.row(i), data.label(i), 2.0)
                .unwrap();
        }
        let a = DecisionTree::fit(&unpruned(), &data).unwrap();
        let b = DecisionTree::fit(&unpruned(), &double).unwrap();
        assert_eq!(shape(&a), shape(&b));
    }

    #[test]
    fn a_weight_of_three_is_three_copies() {
        let base = noisy(120, 3, 0.05);
        let mut weighted =
            Dataset::new(base.attributes().to_vec(), base.classes().to_vec()).unwrap();
        let mut copies = weighted.clone();
        for i in 0..base.len() {
            let w = if i % 4 == 0 { 3.0 } else { 1.0 };
            weighted
                .push_weighted(base.row(i), base.label(i), w)
                .unwrap();
            for _ in 0..w as usize {
                copies.push(base.row(i), base.label(i)).unwrap();
            }
        }
        for params in [C45Params::default(), unpruned()] {
            let a = DecisionTree::fit(&params, &weighted).unwrap();
            let b = DecisionTree::fit(&params, &copies).unwrap();
            assert_eq!(shape(&a), shape(&b));
            assert_eq!(a.to_text(), b.to_text());
            assert!(a.size() > 1);
        }
    }

    #[test]
    fn pruning_never_grows_the_tree() {
        for seed in 1..6 {
            let data = noisy(400, seed, 0.0);
            let full = DecisionTree::fit(&unpruned(), &data).unwrap();
            let pruned = DecisionTree::fit(&C45Params::default(), &data).unwrap();
            let no_raising = DecisionTree::fit(
                &C45Params {
                    subtree_raising: false,
                    ..C45Params::default()
                },
                &data,
            )
            .unwrap();
            assert!(pruned.size() <= full.size(), "seed {seed}");
            assert!(no_raising.size() <= full.size(), "seed {seed}");
            assert!(
                pruned.size() < full.size(),
                "noise is pruned away (seed {seed})"
            );
            // Without raising, pruning only turns tests into leaves: the pruned tree
            // is the top of the unpruned one.
            let mut stack = vec![(0usize, 0usize)];
            while let Some((p, f)) = stack.pop() {
                let (pn, fnode) = (&no_raising.nodes()[p], &full.nodes()[f]);
                if !pn.is_leaf() {
                    assert_eq!(pn.split.attribute(), fnode.split.attribute());
                    for (&pc, &fc) in pn.split.children().iter().zip(fnode.split.children()) {
                        stack.push((pc, fc));
                    }
                }
            }
            // Counts stay those of the training data routed through the final tree.
            for tree in [&pruned, &no_raising] {
                assert!((tree.nodes()[0].cases - 400.0).abs() < 1e-9);
                for node in tree.nodes() {
                    let children = node.split.children();
                    if !children.is_empty() {
                        let sum: f64 = children.iter().map(|&c| tree.nodes()[c].cases).sum();
                        assert!((sum - node.cases).abs() < 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn subtree_raising_changes_some_trees() {
        let differs = (1..30).any(|seed| {
            let data = noisy(300, seed, 0.0);
            let with = DecisionTree::fit(&C45Params::default(), &data).unwrap();
            let without = DecisionTree::fit(
                &C45Params {
                    subtree_raising: false,
                    ..C45Params::default()
                },
                &data,
            )
            .unwrap();
            shape(&with) != shape(&without)
        });
        assert!(differs);
    }

    #[test]
    fn bad_params_and_empty_data_are_refused() {
        let data = golf();
        for (params, name) in [
            (
                C45Params {
                    cf: 0.0,
                    ..C45Params::default()
                },
                "cf",
            ),
            (
                C45Params {
                    cf: 1.0,
                    ..C45Params::default()
                },
                "cf",
            ),
            (
                C45Params {
                    cf: f64::NAN,
                    ..C45Params::default()
                },
                "cf",
            ),
            (
                C45Params {
                    min_objs: 0.5,
                    ..C45Params::default()
                },
                "min_objs",
            ),
            (
                C45Params {
                    min_objs: f64::INFINITY,
                    ..C45Params::default()
                },
                "min_objs",
            ),
        ] {
            match DecisionTree::fit(&params, &data) {
                Err(LearningError::InvalidParam { name: got, .. }) => assert_eq!(got, name),
                other => panic!("expected InvalidParam for {name}, got {other:?}"),
            }
        }
        let empty = Dataset::new(data.attributes().to_vec(), data.classes().to_vec()).unwrap();
        assert_eq!(
            DecisionTree::fit(&C45Params::default(), &empty).unwrap_err(),
            LearningError::EmptyDataset
        );
    }

    #[test]
    fn json_is_readable_and_round_trips() {
        let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
        let value = serde_json::to_value(&tree).unwrap();
        assert_eq!(value["nodes"][0]["split"]["kind"], "discrete");
        assert_eq!(value["nodes"][1]["split"]["kind"], "threshold");
        assert_eq!(value["nodes"][1]["split"]["threshold"], 75.0);
        assert_eq!(value["nodes"][2]["split"]["kind"], "leaf");
        let back: DecisionTree = serde_json::from_value(value).unwrap();
        assert_eq!(back, tree);
        let text = serde_json::to_string(&tree).unwrap();
        let back: DecisionTree = serde_json::from_str(&text).unwrap();
        assert_eq!(back, tree);
    }

    #[test]
    fn inconsistent_json_is_refused() {
        let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
        let value = serde_json::to_value(&tree).unwrap();
        let mut cycle = value.clone();
        cycle["nodes"][1]["split"]["children"][0] = serde_json::json!(0);
        let mut out_of_range = value.clone();
        out_of_range["nodes"][0]["split"]["attribute"] = serde_json::json!(9);
        let mut wrong_kind = value.clone();
        wrong_kind["nodes"][0]["split"]["attribute"] = serde_json::json!(1);
        let mut bad_class = value;
        bad_class["nodes"][3]["class"] = serde_json::json!(2);
        for bad in [cycle, out_of_range, wrong_kind, bad_class] {
            assert!(serde_json::from_value::<DecisionTree>(bad).is_err());
        }
    }

    #[test]
    fn deep_chains_do_not_overflow_the_stack() {
        // Alternating pure blocks of 30 along x: each split peels one block off an end
        // (a middle cut gains almost nothing), so the tree is a chain.
        let chain = |rows: usize| {
            let mut d = Dataset::new(
                vec![Attribute::continuous("x")],
                vec!["a".into(), "b".into()],
            )
            .unwrap();
            for i in 0..rows {
                d.push(&[i as f64], (i / 30) % 2).unwrap();
            }
            d
        };
        let long = chain(30_000);
        let tree = DecisionTree::fit(&unpruned(), &long).unwrap();
        assert!(tree.depth() >= 500, "depth {}", tree.depth());
        assert_eq!(tree.accuracy(&long), 1.0);
        assert!(tree.to_text().lines().count() >= 1000);
        assert_eq!(tree.rules().len(), tree.leaves());
        // Subtree raising is quadratic in the depth of a chain, so prune a shorter one.
        let short = chain(3_000);
        let pruned = DecisionTree::fit(&C45Params::default(), &short).unwrap();
        assert_eq!(pruned.accuracy(&short), 1.0);
    }

    fn separable_1d() -> impl Strategy<Value = (Vec<i32>, Vec<i32>, i32)> {
        (
            prop::collection::vec(0i32..1000, 4..40),
            prop::collection::vec(0i32..1000, 4..40),
            -500i32..500,
        )
    }

    fn random_rows() -> impl Strategy<Value = Vec<(f64, f64, f64, usize, bool)>> {
        prop::collection::vec(
            (
                prop::option::weighted(0.9, -50i32..50)
                    .prop_map(|v| v.map_or(f64::NAN, |v| v as f64 / 10.0)),
                prop::option::weighted(0.9, 0i32..20).prop_map(|v| v.map_or(f64::NAN, f64::from)),
                prop::option::weighted(0.9, 0u8..3).prop_map(|v| v.map_or(f64::NAN, f64::from)),
                0usize..3,
                any::<bool>(),
            ),
            1..120,
        )
    }

    fn dataset_of(rows: &[(f64, f64, f64, usize, bool)]) -> Dataset {
        let mut d = Dataset::new(
            vec![
                Attribute::continuous("p"),
                Attribute::continuous("q"),
                Attribute::discrete("r", &["u", "v", "w"]),
            ],
            vec!["k0".into(), "k1".into(), "k2".into()],
        )
        .unwrap();
        for &(p, q, r, class, heavy) in rows {
            d.push_weighted(&[p, q, r], class, if heavy { 2.5 } else { 1.0 })
                .unwrap();
        }
        d
    }

    proptest! {
        #[test]
        fn an_unpruned_tree_fits_separable_1d_data((low, high, offset) in separable_1d()) {
            let mut d = Dataset::new(
                vec![Attribute::continuous("x")],
                vec!["low".into(), "high".into()],
            ).unwrap();
            // Class "low" below the gap, "high" above, in shuffled-ish order.
            for (k, v) in low.iter().enumerate() {
                d.push(&[f64::from(offset + v - 1000) / 100.0], 0).unwrap();
                if let Some(h) = high.get(k) {
                    d.push(&[f64::from(offset + h + 1) / 100.0], 1).unwrap();
                }
            }
            for h in high.iter().skip(low.len()) {
                d.push(&[f64::from(offset + h + 1) / 100.0], 1).unwrap();
            }
            let tree = DecisionTree::fit(&unpruned(), &d).unwrap();
            prop_assert_eq!(tree.accuracy(&d), 1.0);
        }

        #[test]
        fn an_unpruned_tree_fits_axis_aligned_data(
            points in prop::collection::vec((0i32..100, 0i32..100), 8..80),
            cut in 20i32..80,
        ) {
            let mut d = Dataset::new(
                vec![Attribute::continuous("noise"), Attribute::continuous("signal")],
                vec!["below".into(), "above".into()],
            ).unwrap();
            let below = points.iter().filter(|p| p.1 < cut).count();
            prop_assume!(below >= 4 && points.len() - below >= 4);
            for &(noise, signal) in &points {
                d.push(&[f64::from(noise), f64::from(signal)], usize::from(signal >= cut)).unwrap();
            }
            let tree = DecisionTree::fit(&unpruned(), &d).unwrap();
            prop_assert_eq!(tree.accuracy(&d), 1.0);
        }

        #[test]
        fn predictions_are_distributions(rows in random_rows(), probe in random_rows()) {
            let data = dataset_of(&rows);
            for params in [C45Params::default(), unpruned()] {
                let tree = DecisionTree::fit(&params, &data).unwrap();
                for &(p, q, r, _, _) in &probe {
                    let prediction = tree.predict(&[p, q, r]);
                    let sum: f64 = prediction.distribution.iter().sum();
                    prop_assert!((sum - 1.0).abs() < 1e-9);
                    prop_assert!(prediction.distribution.iter().all(|&v| v >= 0.0));
                    prop_assert!(prediction.class < 3);
                    let max = prediction.distribution.iter().cloned().fold(0.0, f64::max);
                    prop_assert!(prediction.confidence() >= max - 1e-9);
                }
                // Counts at the root are the data's class weights.
                let root = &tree.nodes()[tree.root()];
                for (a, b) in root.distribution.iter().zip(data.class_weights()) {
                    prop_assert!((a - b).abs() < 1e-9);
                }
            }
        }

        #[test]
        fn serde_round_trip_is_exact(rows in random_rows()) {
            let data = dataset_of(&rows);
            let tree = DecisionTree::fit(&C45Params::default(), &data).unwrap();
            let back: DecisionTree =
                serde_json::from_value(serde_json::to_value(&tree).unwrap()).unwrap();
            prop_assert_eq!(&back, &tree);
            let text: DecisionTree =
                serde_json::from_str(&serde_json::to_string(&tree).unwrap()).unwrap();
            // Exact through text too, given serde_json's `float_roundtrip` feature.
            prop_assert_eq!(&text, &tree);
            for &(p, q, r, _, _) in &rows {
                prop_assert_eq!(back.predict(&[p, q, r]), tree.predict(&[p, q, r]));
                prop_assert_eq!(text.predict_class(&[p, q, r]), tree.predict_class(&[p, q, r]));
            }
        }
    }
}

//! Error-based pruning with subtree raising (Release 8's `Prune`, `EstimateErrors`).

use super::grow::Columns;
use super::{C45Params, Node, Split, add_errs};
use crate::learning::dataset::Dataset;

#[derive(Clone, Copy, PartialEq)]
pub(super) enum Stage {
    Start,
    Branches,
    BranchEstimate,
    Raised,
}

/// One activation of Release 8's `EstimateErrors(T, cases lo..hi, update)`.
pub(super) struct Frame {
    pub(super) node: usize,
    pub(super) lo: usize,
    pub(super) hi: usize,
    pub(super) update: bool,
    pub(super) stage: Stage,
    pub(super) leaf_estimate: f64,
    pub(super) known_start: usize,
    pub(super) branch_end: usize,
    pub(super) branch: usize,
    pub(super) awaiting_child: bool,
    pub(super) known_cases: f64,
    pub(super) unknown_saved: Vec<(u32, f64)>,
    pub(super) tree_errors: f64,
    pub(super) max_factor: f64,
    pub(super) max_branch: Option<usize>,
}

impl Frame {
    pub(super) fn new(node: usize, lo: usize, hi: usize, update: bool) -> Self {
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
pub(super) struct Pruner<'a> {
    pub(super) nodes: Vec<Node>,
    pub(super) columns: &'a Columns,
    pub(super) n_classes: usize,
    pub(super) cf: f64,
    pub(super) raising: bool,
    pub(super) items: Vec<u32>,
    pub(super) weight: Vec<f64>,
}

impl<'a> Pruner<'a> {
    pub(super) fn new(
        params: &C45Params,
        data: &Dataset,
        columns: &'a Columns,
        nodes: Vec<Node>,
    ) -> Self {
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

    pub(super) fn prune(mut self) -> Vec<Node> {
        let n = self.items.len();
        self.estimate(0, 0, n, true);
        self.nodes
    }

    /// Moves the cases in `lo..hi` that take `branch` (`None`: unknown) to the front
    /// and returns the end of that group.
    pub(super) fn group(
        &mut self,
        node: usize,
        branch: Option<usize>,
        lo: usize,
        hi: usize,
    ) -> usize {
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

    pub(super) fn weight_of(&self, lo: usize, hi: usize) -> f64 {
        self.items[lo..hi]
            .iter()
            .map(|&i| self.weight[i as usize])
            .sum()
    }

    pub(super) fn estimate(&mut self, node: usize, lo: usize, hi: usize, update: bool) -> f64 {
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

//! Growing a tree: gain ratio under the average-gain restriction, MDL-penalised
//! thresholds on continuous attributes, fractional cases for unknown values.

use super::{C45Params, EPSILON, Node, SAME_VALUE, Split, UNKNOWN, first_max};
use crate::learning::dataset::{AttributeKind, Dataset};
use std::rc::Rc;

/// Column-major copy of the data, for cache-friendly scans of one attribute.
pub(super) struct Columns {
    pub(super) values: Vec<Vec<f64>>,
    pub(super) labels: Vec<usize>,
    pub(super) weights: Vec<f64>,
}

impl Columns {
    pub(super) fn new(data: &Dataset) -> Self {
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
pub(super) enum Kind {
    Continuous,
    Discrete(usize),
}

/// A case in a per-attribute sorted list, with its value and class inline so the
/// threshold sweep reads memory in order.
#[derive(Clone, Copy)]
pub(super) struct Entry {
    pub(super) value: f64,
    pub(super) case: u32,
    pub(super) class: u32,
}

/// A case at a node, with its class inline.
#[derive(Clone, Copy)]
pub(super) struct Member {
    pub(super) case: u32,
    pub(super) class: u32,
}

/// The cases at a node: all of them, and per continuous attribute those with a
/// known value, sorted by it (kept sorted by stable partitioning down the tree).
pub(super) struct NodeCases {
    pub(super) members: Vec<Member>,
    pub(super) sorted: Vec<Vec<Entry>>,
    /// Every case here still has weight 1 (no case weights, no unknown split above).
    pub(super) unit: bool,
}

/// Cases with an unknown value of a node's test, with their weights before the split.
pub(super) struct UnknownCases {
    pub(super) saved: Vec<(u32, f64)>,
}

pub(super) enum GrowTask {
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
pub(super) struct Evaluation {
    pub(super) gain: f64,
    pub(super) info: f64,
    pub(super) cut: Option<(f64, f64)>,
}

pub(super) const NO_TEST: Evaluation = Evaluation {
    gain: -EPSILON,
    info: 0.0,
    cut: None,
};

/// Release 8's FormTree, run with an explicit stack so deep trees cannot overflow.
pub(super) struct Grower<'a> {
    pub(super) min_objs: f64,
    pub(super) n_classes: usize,
    pub(super) kinds: Vec<Kind>,
    pub(super) columns: &'a Columns,
    /// Current weight of each case (fractional below a test its value is unknown for).
    pub(super) weight: Vec<f64>,
    pub(super) tested: Vec<u32>,
    pub(super) in_average: Vec<bool>,
    /// Sorted distinct known values of each continuous attribute over all rows.
    pub(super) all_values: Vec<Vec<f64>>,
    /// k·log2(k) for integer k, used while every weight at a node is 1.
    pub(super) xlogx: Vec<f64>,
    pub(super) unit: bool,
    pub(super) route: Vec<u32>,
    pub(super) nodes: Vec<Node>,
    pub(super) freq_low: Vec<f64>,
    pub(super) freq_high: Vec<f64>,
    pub(super) freq_values: Vec<f64>,
    pub(super) candidates: Vec<(usize, f64, f64)>,
}

impl<'a> Grower<'a> {
    pub(super) fn new(params: &C45Params, data: &Dataset, columns: &'a Columns) -> Self {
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
    pub(super) fn grow(mut self, stop: &dyn Fn() -> bool) -> Option<Vec<Node>> {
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

    pub(super) fn link(&mut self, parent: usize, branch: usize, child: usize) {
        if let Some(slot) = self.nodes[parent].split.children_mut().get_mut(branch) {
            *slot = child;
        }
    }

    pub(super) fn xlx(&self, x: f64) -> f64 {
        if self.unit
            && let Some(&v) = self.xlogx.get(x as usize)
        {
            return v;
        }
        xlogx(x)
    }

    pub(super) fn total_info(&self, counts: &[f64]) -> f64 {
        let mut sum = 0.0;
        let mut total = 0.0;
        for &c in counts {
            sum += self.xlx(c);
            total += c;
        }
        self.xlx(total) - sum
    }

    pub(super) fn case_weight(&self, unit: bool, case: u32) -> f64 {
        if unit {
            1.0
        } else {
            self.weight[case as usize]
        }
    }

    pub(super) fn grow_node(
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

        let Some((attribute, cut)) = self.best_test(&cases, total, unit) else {
            return;
        };

        let (split, branches) = match (self.kinds[attribute], cut) {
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

    /// Release 8's choice of test at a node of `total` weight: the attribute of the
    /// greatest gain ratio among those whose gain is at least the average (`None`: no test
    /// gains), with its cut for a continuous attribute.
    pub(super) fn best_test(
        &mut self,
        cases: &NodeCases,
        total: f64,
        unit: bool,
    ) -> Option<(usize, Option<(f64, f64)>)> {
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
                    self.evaluate_discrete(a, values, cases, total)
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
        best.map(|a| (a, evaluations[a].cut))
    }

    /// Distributes a node's cases to the branches given by `self.route`, keeping every
    /// list's order; unknown cases go to every branch that has known cases.
    pub(super) fn partition(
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
    pub(super) fn threshold(&self, attribute: usize, low: f64, high: f64) -> f64 {
        let middle = (low + high) / 2.0;
        let values = &self.all_values[attribute];
        let k = values.partition_point(|&v| v <= middle);
        let t = if k > 0 { values[k - 1] } else { low };
        // Guards against a midpoint rounded up to `high` for huge values.
        if t >= high { low } else { t.max(low) }
    }

    /// Release 8's `EvalContinuousAtt` over the node's known cases, sorted by value;
    /// `UNIT` says every weight is 1, so weights need not be read.
    pub(super) fn evaluate_continuous<const UNIT: bool>(
        &mut self,
        known: &[Entry],
        total: f64,
    ) -> Evaluation {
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
    pub(super) fn evaluate_discrete(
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

pub(super) fn xlogx(x: f64) -> f64 {
    if x > 0.0 { x * x.log2() } else { 0.0 }
}

//! A tree as text: Release 8's printout, its rules, and the decision path of one case.

use super::{DecisionPath, DecisionTree, Node, Split, add_errs};
use serde::{Deserialize, Serialize};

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

pub(super) fn join_conditions(conditions: &[String]) -> String {
    if conditions.is_empty() {
        "true".to_string()
    } else {
        conditions.join(" ∧ ")
    }
}

impl DecisionTree {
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

    pub(super) fn attribute_name(&self, split: &Split) -> String {
        split
            .attribute()
            .map(|a| self.attributes[a].name.clone())
            .unwrap_or_default()
    }

    pub(super) fn condition(&self, split: &Split, branch: usize) -> String {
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

    pub(super) fn leaf_text(&self, node: &Node) -> String {
        let class = &self.classes[node.class];
        if node.errors > 0.0 {
            format!("{class} ({:.1}/{:.1})", node.cases, node.errors)
        } else {
            format!("{class} ({:.1})", node.cases)
        }
    }
}

/// C's `%g`: 6 significant digits, trailing zeros dropped, exponent form outside 1e-4..1e6.
pub(super) fn format_g(x: f64) -> String {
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

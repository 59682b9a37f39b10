//! A decision tree compiled for fast classification of rows whose features are mostly
//! angles: each angle threshold is kept with its cosine, so that most tests are a dot
//! product instead of an angle (`α ≤ θ` exactly when `cos α ≥ cos θ`, α and θ in [0, π]).

use super::DecisionTree;
use super::c45::Split;

/// The features of one row, computed on demand: the tree asks only for those on its path.
pub trait CosineFeatures {
    /// The value of `attribute` (an angle in [0, π] for an angle attribute).
    fn value(&mut self, attribute: usize) -> f64;
    /// The cosine of an angle `attribute`, cheaper than its value.
    fn cos(&mut self, attribute: usize) -> f64;
}

/// A [`DecisionTree`] whose angle tests compare cosines.
#[derive(Debug, Clone)]
pub struct CosineTree {
    root: usize,
    nodes: Vec<Node>,
}

#[derive(Debug, Clone)]
enum Node {
    Leaf(usize),
    Test {
        attribute: usize,
        threshold: f64,
        /// The threshold's cosine, for an angle attribute.
        cos_threshold: Option<f64>,
        children: [usize; 2],
    },
}

impl CosineTree {
    /// `tree` compiled, `is_angle` telling which attributes are angles; `None` when the tree
    /// has a test this kernel does not handle (a discrete attribute).
    pub fn new(tree: &DecisionTree, is_angle: impl Fn(usize) -> bool) -> Option<Self> {
        let nodes = tree
            .nodes()
            .iter()
            .map(|node| match node.split {
                Split::Leaf => Some(Node::Leaf(node.class)),
                Split::Threshold {
                    attribute,
                    threshold,
                    children,
                } => Some(Node::Test {
                    attribute,
                    threshold,
                    cos_threshold: is_angle(attribute).then(|| threshold.cos()),
                    children,
                }),
                Split::Discrete { .. } => None,
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Self {
            root: tree.root(),
            nodes,
        })
    }

    /// The class of the row. Where an angle's cosine is within 1e-9 of the threshold's the
    /// angle itself decides, so the answer is the tree's own on the full feature vector.
    pub fn classify(&self, features: &mut impl CosineFeatures) -> usize {
        let mut n = self.root;
        loop {
            match &self.nodes[n] {
                Node::Leaf(class) => return *class,
                Node::Test {
                    attribute,
                    threshold,
                    cos_threshold,
                    children,
                } => {
                    let above = match cos_threshold {
                        None => features.value(*attribute) > *threshold,
                        Some(cos_threshold) => {
                            let c = features.cos(*attribute);
                            if (c - cos_threshold).abs() > 1e-9 {
                                c < *cos_threshold
                            } else {
                                features.value(*attribute) > *threshold
                            }
                        }
                    };
                    n = children[usize::from(above)];
                }
            }
        }
    }
}

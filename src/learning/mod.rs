//! Learning: C4.5 decision trees and a k-nearest-neighbour store.
//!
//! Nothing here knows about grasps: rows are feature vectors with a class.

pub mod baselines;
pub mod c45;
pub mod dataset;
pub mod kernel;
pub mod knn;

pub use c45::{C45Params, DecisionPath, DecisionTree, PathStep, Prediction};
pub use dataset::{Attribute, AttributeKind, Dataset, LearningError};
pub use knn::{KnnStore, Neighbour};

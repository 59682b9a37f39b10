//! The trained model as planning consumes it: both trees, the k-NN store of good sets and
//! what went into them. [`crate::training`] produces it; [`crate::planning`] reads it.

use crate::geometry::{FeatureSettings, Sampling};
use crate::learning::{DecisionTree, KnnStore};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Version of the [`ModelBundle`] layout.
pub const BUNDLE_FORMAT: u32 = 1;

/// Size and training accuracy of one tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeStats {
    /// Rows it was grown on (positive, negative).
    pub rows_positive: usize,
    /// Negative rows.
    pub rows_negative: usize,
    /// Nodes.
    pub nodes: usize,
    /// Leaves.
    pub leaves: usize,
    /// Depth.
    pub depth: usize,
    /// Weighted accuracy on its own training rows.
    pub training_accuracy: f64,
}

/// What went into a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingStats {
    /// Examples used (good + bad).
    pub examples: usize,
    /// Good examples.
    pub good_examples: usize,
    /// Bad examples.
    pub bad_examples: usize,
    /// Random reachable sets added as negatives.
    pub random_negative_sets: usize,
    /// The point tree (step 1).
    pub point_tree: TreeStats,
    /// The set tree (step 3).
    pub set_tree: TreeStats,
    /// Whether thin walls and facing sheets kept their own sides
    /// ([`FeatureSettings::sheets`]); absent (false) in models stored before it existed.
    #[serde(default)]
    pub sheets: bool,
}

/// Everything a plan needs, serialisable: both trees, the k-NN store of good sets, the
/// feature settings, the example joint values and the training stats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelBundle {
    /// [`BUNDLE_FORMAT`] at training time.
    pub format: u32,
    /// Plugin of the hand it was trained for.
    pub plugin: String,
    /// Fingers per grasp.
    pub fingers: usize,
    /// Task.
    pub task: String,
    /// Feature scales used (planning must use the same).
    pub features: FeatureSettings,
    /// Resampling used.
    pub sampling: Sampling,
    /// Step 1: local features → valid / invalid.
    pub point_tree: DecisionTree,
    /// Step 3: global features → good / bad.
    pub set_tree: DecisionTree,
    /// Global features of the good sets, with their example ids.
    pub good_sets: KnnStore,
    /// Joint values of the good examples that had them, by example id.
    pub example_joints: BTreeMap<i64, BTreeMap<String, f64>>,
    /// Rows, sizes, accuracies.
    pub stats: TrainingStats,
}

impl ModelBundle {
    /// A bundle as stored (JSON), if it parses and is of this server's [`BUNDLE_FORMAT`].
    ///
    /// # Errors
    /// Why it cannot be used: not JSON of a bundle, or another format version.
    pub fn from_stored(json: &str) -> Result<Self, String> {
        #[derive(Deserialize)]
        struct Format {
            format: u32,
        }
        let Format { format } =
            serde_json::from_str(json).map_err(|e| format!("no bundle format version: {e}"))?;
        if format != BUNDLE_FORMAT {
            return Err(format!(
                "bundle format {format}, this server reads {BUNDLE_FORMAT}"
            ));
        }
        serde_json::from_str(json).map_err(|e| format!("not a bundle of format {format}: {e}"))
    }
}

//! Examples → point rows and set rows (`docs/method.md`, Training rows) → a serialisable
//! model bundle.

use crate::cancel::Cancel;
use crate::geometry::{FeatureSettings, GeometryError, Object, Sampling, Surface};
use crate::hands::Hand;
use crate::learning::{Attribute, C45Params, Dataset, DecisionTree, KnnStore, LearningError};
use crate::rng::SplitMix64;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub use crate::model::{BUNDLE_FORMAT, ModelBundle, TrainingStats, TreeStats};

/// Classes of the point tree (step 1).
pub const POINT_CLASSES: [&str; 2] = ["invalid", "valid"];
/// Classes of the set tree (step 3).
pub const SET_CLASSES: [&str; 2] = ["bad", "good"];
/// Fewest good examples a model can be trained from.
pub const MIN_GOOD_EXAMPLES: usize = 2;

/// Whether an example shows a grasp to imitate or one to avoid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Label {
    /// A grasp to imitate.
    #[default]
    Good,
    /// A grasp to avoid.
    Bad,
}

/// One grasp an operator showed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingExample {
    /// The caller's id (the database row), reported by explanations.
    pub id: i64,
    /// The object: a contour or a cloud.
    pub object: Object,
    /// Indices into the object's points (`contour` or `points`), one per finger.
    pub contacts: Vec<usize>,
    /// Joint values the operator used, by name.
    #[serde(default)]
    pub joints: Option<BTreeMap<String, f64>>,
    /// Good or bad.
    #[serde(default)]
    pub label: Label,
    /// The task the grasp is for.
    pub task: String,
}

/// How rows are made and trees grown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingSettings {
    /// Seed of every random choice (sub-sampling, random negative sets).
    pub seed: u64,
    /// Negative point rows per positive point row, per example.
    pub point_negative_ratio: f64,
    /// Negative set rows (bad examples + random reachable sets) per good example.
    pub set_negative_ratio: f64,
    /// Negative points closer than this (raw local-feature distance) to a positive point of
    /// the same object are dropped as ambiguous: on a circle every point looks alike.
    pub point_ambiguity: f64,
    /// Positive set rows added per good example from sets within its contact patches.
    pub set_patch_positives: usize,
    /// Random sets closer than this (standardised global-feature distance) to a good set are
    /// not used as negatives.
    pub set_ambiguity: f64,
    /// Resampling of every object.
    pub sampling: Sampling,
    /// Feature scales.
    pub features: FeatureSettings,
    /// C4.5 settings of both trees.
    pub c45: C45Params,
}

impl Default for TrainingSettings {
    fn default() -> Self {
        Self {
            seed: 1,
            point_negative_ratio: 5.0,
            set_negative_ratio: 1.0,
            set_patch_positives: 8,
            point_ambiguity: 0.02,
            set_ambiguity: 0.5,
            sampling: Sampling::default(),
            features: FeatureSettings::default(),
            c45: C45Params::default(),
        }
    }
}

/// Why a model could not be trained.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrainingError {
    /// Not enough good examples for the task.
    #[error("training needs at least {needed} good examples for task '{task}', found {found}")]
    TooFewExamples {
        /// Needed.
        needed: usize,
        /// Found.
        found: usize,
        /// The task.
        task: String,
    },
    /// An example is unusable.
    #[error("examples[{index}] (id {id}): {field}: {reason}")]
    Example {
        /// Position in the list given.
        index: usize,
        /// Its id.
        id: i64,
        /// Field inside the example (`object.contour[3][0]`, `contacts[1]`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Settings out of range.
    #[error("settings.{field}: {reason}")]
    Settings {
        /// Which setting.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The learner refused the rows (should not happen with valid examples).
    #[error("learning failed: {0}")]
    Learning(#[from] LearningError),
    /// The request that asked for the training is gone (timed out, or the client left).
    #[error("training cancelled")]
    Cancelled,
}

/// Validates an example against `hand` and builds its surface and contact samples.
///
/// # Errors
/// [`TrainingError::Example`] naming the field.
pub fn prepare_example(
    hand: &dyn Hand,
    index: usize,
    ex: &TrainingExample,
    sampling: &Sampling,
    features: &FeatureSettings,
) -> Result<(Surface, Vec<usize>), TrainingError> {
    let fail = |field: String, reason: String| TrainingError::Example {
        index,
        id: ex.id,
        field,
        reason,
    };
    if let Some(e) = crate::hands::dims_mismatch(hand, (&ex.object).into()) {
        return Err(fail(format!("object.{}", e.field()), e.to_string()));
    }
    let surface = Surface::from_input(&ex.object, sampling, features)
        .map_err(|e: GeometryError| fail(format!("object.{}", e.field()), e.to_string()))?;
    if ex.contacts.len() != hand.fingers() {
        return Err(fail(
            "contacts".into(),
            format!(
                "the {} hand has {} fingers, got {} contacts",
                hand.plugin(),
                hand.fingers(),
                ex.contacts.len()
            ),
        ));
    }
    let mut samples = Vec::with_capacity(ex.contacts.len());
    for (k, &c) in ex.contacts.iter().enumerate() {
        let s = surface.index_of_source(c).ok_or_else(|| {
            fail(
                format!("contacts[{k}]"),
                if c < surface.source_len() {
                    format!("point {c} is on the detected support, whose points are removed")
                } else {
                    format!("{c} is out of range 0..{}", surface.source_len())
                },
            )
        })?;
        if samples.contains(&s) {
            return Err(fail(
                format!("contacts[{k}]"),
                format!("{c} is the same point as another contact"),
            ));
        }
        samples.push(s);
    }
    if let Some(joints) = &ex.joints
        && let Some((name, v)) = joints.iter().find(|(_, v)| !v.is_finite())
    {
        return Err(fail(
            format!("joints.{name}"),
            format!("{v} is not a finite number"),
        ));
    }
    Ok((surface, samples))
}

fn check_settings(s: &TrainingSettings) -> Result<(), TrainingError> {
    let positive = |field: &'static str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(TrainingError::Settings {
                field,
                reason: format!("must be a finite number ≥ 0, got {v}"),
            })
        }
    };
    positive("point_negative_ratio", s.point_negative_ratio)?;
    positive("set_negative_ratio", s.set_negative_ratio)?;
    positive("point_ambiguity", s.point_ambiguity)?;
    positive("set_ambiguity", s.set_ambiguity)?;
    s.sampling
        .check()
        .map_err(|reason| TrainingError::Settings {
            field: "sampling",
            reason,
        })?;
    s.features
        .check()
        .map_err(|reason| TrainingError::Settings {
            field: "features",
            reason,
        })?;
    s.c45.check()?;
    Ok(())
}

/// Trains a model for `task` from the examples of that task (others are ignored).
///
/// # Errors
/// [`TrainingError`]: too few good examples, an unusable example (named), bad settings.
pub fn train(
    hand: &dyn Hand,
    task: &str,
    examples: &[TrainingExample],
    settings: &TrainingSettings,
) -> Result<ModelBundle, TrainingError> {
    train_until(hand, task, examples, settings, &Cancel::never())
}

/// [`train`] that stops with [`TrainingError::Cancelled`] once `cancel` is raised: it looks
/// before each example it prepares, each example it draws rows from, and each node of the
/// trees it grows.
///
/// # Errors
/// As [`train`], and [`TrainingError::Cancelled`].
pub fn train_until(
    hand: &dyn Hand,
    task: &str,
    examples: &[TrainingExample],
    settings: &TrainingSettings,
    cancel: &Cancel,
) -> Result<ModelBundle, TrainingError> {
    check_settings(settings)?;
    let mut rng = SplitMix64::new(settings.seed);
    let n = hand.fingers();
    let mut prepared = Vec::new();
    for (index, ex) in examples.iter().enumerate() {
        if ex.task != task {
            continue;
        }
        go_on(cancel)?;
        let (surface, contacts) =
            prepare_example(hand, index, ex, &settings.sampling, &settings.features)?;
        prepared.push((ex, surface, contacts));
    }
    let good: Vec<usize> = (0..prepared.len())
        .filter(|&i| prepared[i].0.label == Label::Good)
        .collect();
    if good.len() < MIN_GOOD_EXAMPLES {
        return Err(TrainingError::TooFewExamples {
            needed: MIN_GOOD_EXAMPLES,
            found: good.len(),
            task: task.to_string(),
        });
    }
    let bad: Vec<usize> = (0..prepared.len())
        .filter(|&i| prepared[i].0.label == Label::Bad)
        .collect();
    let rows = Rows {
        hand,
        prepared: &prepared,
        good: &good,
        settings,
        patch: hand.contact_patch_radius(),
        cancel,
    };
    let (points, point_pos, point_neg) = rows.points(&mut rng)?;
    let SetRows {
        sets,
        good_sets,
        positives: set_pos,
        negatives: set_neg,
        random: random_sets,
    } = rows.sets(&bad, &mut rng)?;

    let stop = || cancel.is_cancelled();
    let fit = |data: &Dataset| match DecisionTree::fit_until(&settings.c45, data, &stop) {
        Err(LearningError::Stopped) => Err(TrainingError::Cancelled),
        other => other.map_err(TrainingError::from),
    };
    let point_tree = fit(&points)?;
    let set_tree = fit(&sets)?;
    go_on(cancel)?;
    let tree_stats = |t: &DecisionTree, d: &Dataset, pos: usize, neg: usize| TreeStats {
        rows_positive: pos,
        rows_negative: neg,
        nodes: t.size(),
        leaves: t.leaves(),
        depth: t.depth(),
        training_accuracy: t.accuracy(d),
    };
    let stats = TrainingStats {
        examples: prepared.len(),
        good_examples: good.len(),
        bad_examples: bad.len(),
        random_negative_sets: random_sets,
        point_tree: tree_stats(&point_tree, &points, point_pos, point_neg),
        set_tree: tree_stats(&set_tree, &sets, set_pos, set_neg),
        sheets: settings.features.sheets,
    };
    let example_joints = good
        .iter()
        .filter_map(|&g| prepared[g].0.joints.clone().map(|j| (prepared[g].0.id, j)))
        .collect();
    Ok(ModelBundle {
        format: BUNDLE_FORMAT,
        plugin: hand.plugin().to_string(),
        fingers: n,
        task: task.to_string(),
        features: settings.features.clone(),
        sampling: settings.sampling,
        point_tree,
        set_tree,
        good_sets,
        example_joints,
        stats,
    })
}

/// `Err(Cancelled)` once `cancel` is raised.
fn go_on(cancel: &Cancel) -> Result<(), TrainingError> {
    if cancel.is_cancelled() {
        Err(TrainingError::Cancelled)
    } else {
        Ok(())
    }
}

/// An example of the task, ready: the example, its surface, its contacts on it.
type Prepared<'e> = (&'e TrainingExample, Surface, Vec<usize>);

/// What the rows of both trees are drawn from.
struct Rows<'a> {
    hand: &'a dyn Hand,
    prepared: &'a [Prepared<'a>],
    /// The good examples among `prepared`.
    good: &'a [usize],
    settings: &'a TrainingSettings,
    /// The hand's contact patch radius.
    patch: f64,
    cancel: &'a Cancel,
}

/// The set tree's rows and the k-NN store of the good sets ([`Rows::sets`]).
struct SetRows {
    sets: Dataset,
    good_sets: KnnStore,
    positives: usize,
    negatives: usize,
    /// Random reachable sets among the negatives.
    random: usize,
}

impl Rows<'_> {
    /// Step 1's rows: around each good example's contacts, the points within the patch are
    /// positive; points outside twice the patch, not within `point_ambiguity` of a positive
    /// in feature space, drawn at `point_negative_ratio` per positive, negative. Returns the
    /// rows and their positive and negative counts.
    fn points(&self, rng: &mut SplitMix64) -> Result<(Dataset, usize, usize), TrainingError> {
        let local_names = self.settings.features.local_names();
        let width = local_names.len();
        let mut points = Dataset::new(
            local_names
                .iter()
                .map(|n| Attribute::continuous(n.as_str()))
                .collect(),
            POINT_CLASSES.iter().map(|s| s.to_string()).collect(),
        )?;
        let (mut point_pos, mut point_neg) = (0usize, 0usize);
        for &g in self.good {
            go_on(self.cancel)?;
            let (_, surface, contacts) = &self.prepared[g];
            let f = surface.local_features();
            let z = surface.len();
            let mut state = vec![0u8; z]; // 0 candidate negative, 1 positive, 2 buffer
            for &c in contacts {
                for i in surface.neighbourhood(c, 2.0 * self.patch) {
                    state[i] = state[i].max(2);
                }
            }
            for &c in contacts {
                for i in surface.neighbourhood(c, self.patch) {
                    state[i] = 1;
                }
            }
            let positives: Vec<usize> = (0..z).filter(|&i| state[i] == 1).collect();
            let row = |i: usize| &f[i * width..(i + 1) * width];
            for &i in &positives {
                points.push(row(i), 1)?;
            }
            point_pos += positives.len();
            let mut candidates: Vec<usize> = (0..z)
                .filter(|&i| state[i] == 0)
                .filter(|&i| {
                    positives.iter().all(|&p| {
                        let d2: f64 = row(i)
                            .iter()
                            .zip(row(p))
                            .map(|(a, b)| (a - b) * (a - b))
                            .sum();
                        d2.sqrt() >= self.settings.point_ambiguity
                    })
                })
                .collect();
            rng.shuffle(&mut candidates);
            let keep = ((positives.len() as f64 * self.settings.point_negative_ratio).round()
                as usize)
                .min(candidates.len());
            for &i in &candidates[..keep] {
                points.push(row(i), 0)?;
            }
            point_neg += keep;
        }
        Ok((points, point_pos, point_neg))
    }

    /// Step 3's rows: the good sets and their patch neighbours positive; the `bad` examples'
    /// sets and random reachable sets away from the good contacts (not within
    /// `set_ambiguity` of a good set) negative, up to `set_negative_ratio` per good set.
    fn sets(&self, bad: &[usize], rng: &mut SplitMix64) -> Result<SetRows, TrainingError> {
        let n = self.hand.fingers();
        let global_names = self.settings.features.global_names(n);
        let good_vectors: Vec<Vec<f64>> = self
            .good
            .iter()
            .map(|&g| {
                self.prepared[g]
                    .1
                    .global_features(&self.prepared[g].2)
                    .values
            })
            .collect();
        let good_ids: Vec<i64> = self.good.iter().map(|&g| self.prepared[g].0.id).collect();
        let mut sets = Dataset::new(
            global_names
                .iter()
                .map(|n| Attribute::continuous(n.as_str()))
                .collect(),
            SET_CLASSES.iter().map(|s| s.to_string()).collect(),
        )?;
        for v in &good_vectors {
            sets.push(v, 1)?;
        }
        // A set whose contacts all lie within the fingers' contact patches of a good set is the
        // same grasp (the pads cover both): such neighbours are positive rows too, as the points
        // of a patch are for step 1. They give the set tree the spread a single row cannot.
        let mut set_pos = good_vectors.len();
        for &g in self.good {
            go_on(self.cancel)?;
            let (_, surface, contacts) = &self.prepared[g];
            let patches: Vec<Vec<usize>> = contacts
                .iter()
                .map(|&c| surface.neighbourhood(c, self.patch))
                .collect();
            let mut got = 0;
            for _ in 0..20 * self.settings.set_patch_positives {
                if got >= self.settings.set_patch_positives {
                    break;
                }
                let mut cand: Vec<usize> = patches.iter().map(|p| p[rng.below(p.len())]).collect();
                cand.sort_unstable();
                cand.dedup();
                if cand.len() != n || !self.hand.reachable(surface, &cand) {
                    continue;
                }
                sets.push(&surface.global_features(&cand).values, 1)?;
                got += 1;
            }
            set_pos += got;
        }
        let mut set_neg = 0usize;
        let bad_vectors: Vec<Vec<f64>> = bad
            .iter()
            .map(|&b| {
                self.prepared[b]
                    .1
                    .global_features(&self.prepared[b].2)
                    .values
            })
            .collect();
        for v in &bad_vectors {
            sets.push(v, 0)?;
            set_neg += 1;
        }
        let wanted = (self.good.len() as f64 * self.settings.set_negative_ratio).round() as usize;
        let random_needed = wanted.saturating_sub(bad.len());
        // Random reachable sets away from the good contacts, twice as many as needed: some are
        // dropped below for looking like a good set.
        let mut candidates: Vec<Vec<f64>> = Vec::new();
        if random_needed > 0 {
            let per_example = (2 * random_needed).div_ceil(self.good.len());
            for &g in self.good {
                go_on(self.cancel)?;
                let (_, surface, contacts) = &self.prepared[g];
                let mut got = 0;
                let mut tries = 0;
                while got < per_example && tries < 400 * per_example {
                    tries += 1;
                    let mut cand: Vec<usize> = (0..n).map(|_| rng.below(surface.len())).collect();
                    cand.sort_unstable();
                    cand.dedup();
                    if cand.len() != n || !self.hand.reachable(surface, &cand) {
                        continue;
                    }
                    if surface.near_set(&cand, contacts, 3.0 * self.patch) {
                        continue;
                    }
                    candidates.push(surface.global_features(&cand).values);
                    got += 1;
                }
            }
        }
        // Standardise with every set row (`docs/method.md`, Features: the training rows' mean and deviation),
        // not only the good ones, whose α hardly vary.
        let scaling: Vec<Vec<f64>> = good_vectors
            .iter()
            .chain(&bad_vectors)
            .chain(&candidates)
            .cloned()
            .collect();
        let good_sets = KnnStore::fit_with_scaling(&good_vectors, &good_ids, &scaling)?;
        let mut random_sets = 0usize;
        for v in &candidates {
            if random_sets >= random_needed {
                break;
            }
            let nearest = good_sets.nearest(v, 1)?;
            if nearest
                .first()
                .is_some_and(|nb| nb.distance < self.settings.set_ambiguity)
            {
                continue;
            }
            sets.push(v, 0)?;
            random_sets += 1;
        }
        set_neg += random_sets;
        Ok(SetRows {
            sets,
            good_sets,
            positives: set_pos,
            negatives: set_neg,
            random: random_sets,
        })
    }
}

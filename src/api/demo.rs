//! `grasp-synth demo` and `serve --demo`: a demo hand with examples from the simulated
//! operator on the object library, trained, so that a new user's first server answers
//! grasp requests at once.

use crate::eval::eval_hand;
use crate::hands::Hand;
use crate::rng::SplitMix64;
use crate::sim::{LibraryObject, SimulatedOperator};
use crate::storage::{self, examples::NewExample};
use crate::training::{Label, TrainingExample, TrainingSettings, train};
use sqlx::SqlitePool;

/// Name of the demo hand.
pub const DEMO_HAND: &str = "demo-jaw";

/// What the demo stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DemoSummary {
    /// The hand's name.
    pub hand: String,
    /// Examples stored.
    pub examples: usize,
    /// Version of the trained model.
    pub model_version: i64,
}

/// Why the demo could not be stored.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DemoError {
    /// The database failed.
    #[error(transparent)]
    Storage(#[from] storage::StorageError),
    /// Training failed.
    #[error("training the demo model failed: {0}")]
    Training(#[from] crate::training::TrainingError),
    /// The blocking task failed.
    #[error("the demo task failed: {0}")]
    Task(String),
}

/// Examples per library object (two draws of each of the 24).
const PER_OBJECT: usize = 2;

/// Stores the demo hand `demo-jaw` (the paper's gripper: parallel jaw, 0–8 cm), operator
/// examples on two draws of each library object (task `default`), and a model trained on
/// them, in one transaction. Does nothing (None) when a hand of that name exists.
///
/// # Errors
/// [`DemoError`] when storage or training fails; then nothing is stored.
pub async fn seed(pool: &SqlitePool, seed: u64) -> Result<Option<DemoSummary>, DemoError> {
    {
        let mut conn = pool.acquire().await.map_err(storage::StorageError::from)?;
        if storage::hands::get(&mut conn, DEMO_HAND).await?.is_some() {
            return Ok(None);
        }
    }
    // The operator's work is CPU work: off the async threads, and before the write
    // transaction, which would otherwise hold the database's write lock meanwhile.
    let shown = tokio::task::spawn_blocking(move || demonstrations(seed))
        .await
        .map_err(|e| DemoError::Task(e.to_string()))?;
    let mut tx = storage::begin_write(pool).await?;
    // Checked again under the lock: another process may have seeded it meanwhile.
    if storage::hands::get(&mut tx, DEMO_HAND).await?.is_some() {
        return Ok(None);
    }
    let hand = eval_hand();
    let row = storage::hands::insert(&mut tx, DEMO_HAND, hand.plugin(), &hand.params()).await?;
    let mut examples = Vec::with_capacity(shown.len());
    for (name, contour, contacts) in shown {
        let object = serde_json::json!({"contour": contour, "name": name}).to_string();
        let new = NewExample {
            object: &object,
            contacts: &contacts,
            joints: None,
            label: Label::Good,
            task: "default",
            operator: Some("simulated"),
        };
        let stored = storage::examples::insert(&mut tx, row.id, &new).await?;
        examples.push(TrainingExample {
            id: stored.id,
            object: crate::geometry::ObjectInput {
                contour,
                center_of_mass: None,
            }
            .into(),
            contacts,
            joints: None,
            label: Label::Good,
            task: "default".into(),
        });
    }
    let count = examples.len();
    // Training needs the stored ids (a plan names its nearest example); it takes tens of
    // milliseconds on these 48 examples.
    let bundle = tokio::task::spawn_blocking(move || {
        train(
            &eval_hand(),
            "default",
            &examples,
            &TrainingSettings::default(),
        )
    })
    .await
    .map_err(|e| DemoError::Task(e.to_string()))??;
    let json = serde_json::to_string(&bundle).map_err(|e| DemoError::Task(e.to_string()))?;
    let stats = serde_json::to_value(&bundle.stats).map_err(|e| DemoError::Task(e.to_string()))?;
    let model = storage::models::insert_active(&mut tx, row.id, "default", &json, &stats).await?;
    tx.commit().await.map_err(storage::StorageError::from)?;
    Ok(Some(DemoSummary {
        hand: DEMO_HAND.into(),
        examples: count,
        model_version: model.version,
    }))
}

/// (object name, contour, contacts) of the operator's grasps on the library.
fn demonstrations(seed: u64) -> Vec<(String, Vec<[f64; 2]>, Vec<usize>)> {
    let hand = eval_hand();
    let operator = SimulatedOperator::default();
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::new();
    for object in LibraryObject::all() {
        let mut got = 0;
        for _ in 0..10 * PER_OBJECT {
            if got == PER_OBJECT {
                break;
            }
            let shape = object.sample(&mut rng, 240);
            if let Some(d) = operator.demonstrate(&hand, &shape, &mut rng) {
                out.push((object.name().to_string(), shape.contour, d.contacts));
                got += 1;
            }
        }
    }
    out
}

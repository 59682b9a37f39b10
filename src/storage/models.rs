//! Trained models: versions per hand, one active per (hand, task).

use super::StorageError;
use sqlx::{Row, SqliteConnection};

/// A stored model, without its bundle unless asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelRow {
    /// Version, increasing per hand.
    pub version: i64,
    /// Task.
    pub task: String,
    /// Training stats (JSON).
    pub stats: serde_json::Value,
    /// Whether plans for its task use it.
    pub active: bool,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// The serialised `ModelBundle`, when loaded.
    pub bundle: Option<String>,
}

fn from_row(row: &sqlx::sqlite::SqliteRow, with_bundle: bool) -> Result<ModelRow, StorageError> {
    let stats: String = row.try_get("stats")?;
    Ok(ModelRow {
        version: row.try_get("version")?,
        task: row.try_get("task")?,
        stats: serde_json::from_str(&stats).map_err(|e| StorageError::Corrupt {
            what: "model stats",
            reason: e.to_string(),
        })?,
        active: row.try_get::<i64, _>("active")? == 1,
        created_at: row.try_get("created_at")?,
        bundle: if with_bundle {
            Some(row.try_get("bundle")?)
        } else {
            None
        },
    })
}

/// Stores a new version for (hand, task) and makes it the active one, in the caller's
/// transaction: nobody sees two active models or none.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn insert_active(
    conn: &mut SqliteConnection,
    hand_id: i64,
    task: &str,
    bundle: &str,
    stats: &serde_json::Value,
) -> Result<ModelRow, StorageError> {
    let version: i64 =
        sqlx::query("SELECT COALESCE(MAX(version), 0) + 1 AS v FROM models WHERE hand_id = ?")
            .bind(hand_id)
            .fetch_one(&mut *conn)
            .await?
            .try_get("v")?;
    sqlx::query("UPDATE models SET active = 0 WHERE hand_id = ? AND task = ? AND active = 1")
        .bind(hand_id)
        .bind(task)
        .execute(&mut *conn)
        .await?;
    let row = sqlx::query(
        "INSERT INTO models (hand_id, task, version, bundle, stats, active) VALUES (?, ?, ?, ?, ?, 1) \
         RETURNING version, task, stats, active, created_at",
    )
    .bind(hand_id)
    .bind(task)
    .bind(version)
    .bind(bundle)
    .bind(stats.to_string())
    .fetch_one(&mut *conn)
    .await?;
    from_row(&row, false)
}

/// The models of a hand, newest first, without bundles.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn list(
    conn: &mut SqliteConnection,
    hand_id: i64,
) -> Result<Vec<ModelRow>, StorageError> {
    let rows = sqlx::query(
        "SELECT version, task, stats, active, created_at FROM models WHERE hand_id = ? ORDER BY version DESC",
    )
    .bind(hand_id)
    .fetch_all(&mut *conn)
    .await?;
    rows.iter().map(|r| from_row(r, false)).collect()
}

/// One version of a hand's models, with its bundle.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn get(
    conn: &mut SqliteConnection,
    hand_id: i64,
    version: i64,
) -> Result<Option<ModelRow>, StorageError> {
    let row = sqlx::query(
        "SELECT version, task, stats, active, created_at, bundle FROM models WHERE hand_id = ? AND version = ?",
    )
    .bind(hand_id)
    .bind(version)
    .fetch_optional(&mut *conn)
    .await?;
    row.as_ref().map(|r| from_row(r, true)).transpose()
}

/// Every active model, with its hand id and bundle (loaded at start).
///
/// # Errors
/// [`StorageError::Database`].
pub async fn all_active(conn: &mut SqliteConnection) -> Result<Vec<(i64, ModelRow)>, StorageError> {
    let rows = sqlx::query("SELECT hand_id, version, task, stats, active, created_at, bundle FROM models WHERE active = 1")
        .fetch_all(&mut *conn)
        .await?;
    rows.iter()
        .map(|r| Ok((r.try_get("hand_id")?, from_row(r, true)?)))
        .collect()
}

//! Hands: a name, a plugin and its validated parameters.

use super::{StorageError, conflict_or};
use sqlx::{Row, SqliteConnection};

/// A stored hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandRow {
    /// Row id; never handed out again after a delete.
    pub id: i64,
    /// Unique name.
    pub name: String,
    /// Plugin name.
    pub plugin: String,
    /// Validated parameters.
    pub params: serde_json::Value,
    /// RFC 3339 UTC.
    pub created_at: String,
}

fn from_row(row: &sqlx::sqlite::SqliteRow) -> Result<HandRow, StorageError> {
    let params: String = row.try_get("params")?;
    Ok(HandRow {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        plugin: row.try_get("plugin")?,
        params: serde_json::from_str(&params).map_err(|e| StorageError::Corrupt {
            what: "hand params",
            reason: e.to_string(),
        })?,
        created_at: row.try_get("created_at")?,
    })
}

/// Inserts a hand.
///
/// # Errors
/// [`StorageError::Conflict`] when the name is taken.
pub async fn insert(
    conn: &mut SqliteConnection,
    name: &str,
    plugin: &str,
    params: &serde_json::Value,
) -> Result<HandRow, StorageError> {
    let row = sqlx::query(
        "INSERT INTO hands (name, plugin, params) VALUES (?, ?, ?) \
         RETURNING id, name, plugin, params, created_at",
    )
    .bind(name)
    .bind(plugin)
    .bind(params.to_string())
    .fetch_one(&mut *conn)
    .await
    .map_err(|e| conflict_or(e, "hand", name))?;
    from_row(&row)
}

/// The hand called `name`.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn get(conn: &mut SqliteConnection, name: &str) -> Result<Option<HandRow>, StorageError> {
    let row = sqlx::query("SELECT id, name, plugin, params, created_at FROM hands WHERE name = ?")
        .bind(name)
        .fetch_optional(&mut *conn)
        .await?;
    row.as_ref().map(from_row).transpose()
}

/// Whether the hand with row id `id` still exists. Called inside a writing transaction
/// (`BEGIN IMMEDIATE` holds the write lock), it stays true until that transaction ends: a
/// request that read the hand earlier checks here that no delete came in between.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn exists(conn: &mut SqliteConnection, id: i64) -> Result<bool, StorageError> {
    let found: Option<i64> = sqlx::query_scalar("SELECT id FROM hands WHERE id = ?")
        .bind(id)
        .fetch_optional(&mut *conn)
        .await?;
    Ok(found.is_some())
}

/// All hands, by name.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn list(conn: &mut SqliteConnection) -> Result<Vec<HandRow>, StorageError> {
    let rows = sqlx::query("SELECT id, name, plugin, params, created_at FROM hands ORDER BY name")
        .fetch_all(&mut *conn)
        .await?;
    rows.iter().map(from_row).collect()
}

/// Deletes the hand called `name` with its examples and models (foreign-key cascade).
/// Returns whether it existed.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn delete(conn: &mut SqliteConnection, name: &str) -> Result<bool, StorageError> {
    let done = sqlx::query("DELETE FROM hands WHERE name = ?")
        .bind(name)
        .execute(&mut *conn)
        .await?;
    Ok(done.rows_affected() > 0)
}

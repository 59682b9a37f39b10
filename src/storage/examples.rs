//! Examples: the grasps operators showed, per hand.

use super::StorageError;
use crate::training::{Label, TrainingExample};
use sqlx::{Row, SqliteConnection};
use std::collections::BTreeMap;

/// A stored example.
#[derive(Debug, Clone)]
pub struct ExampleRow {
    /// Row id; never handed out again after a delete.
    pub id: i64,
    /// The object as posted: its JSON text, never parsed on the way out (a stored cloud may
    /// be megabytes; a tree of `serde_json::Value`s holds several times that).
    pub object: Box<serde_json::value::RawValue>,
    /// Contact indices into the object's points.
    pub contacts: Vec<usize>,
    /// Joint values.
    pub joints: Option<BTreeMap<String, f64>>,
    /// Good or bad.
    pub label: Label,
    /// Task.
    pub task: String,
    /// Who gave it.
    pub operator: Option<String>,
    /// RFC 3339 UTC.
    pub created_at: String,
}

/// What to insert.
#[derive(Debug, Clone)]
pub struct NewExample<'a> {
    /// The object as posted (JSON text).
    pub object: &'a str,
    /// Contacts.
    pub contacts: &'a [usize],
    /// Joints.
    pub joints: Option<&'a BTreeMap<String, f64>>,
    /// Label.
    pub label: Label,
    /// Task.
    pub task: &'a str,
    /// Operator.
    pub operator: Option<&'a str>,
}

const COLUMNS: &str = "id, object, contacts, joints, label, task, operator, created_at";

fn corrupt(what: &'static str) -> impl Fn(serde_json::Error) -> StorageError {
    move |e| StorageError::Corrupt {
        what,
        reason: e.to_string(),
    }
}

fn from_row(row: &sqlx::sqlite::SqliteRow) -> Result<ExampleRow, StorageError> {
    let object: String = row.try_get("object")?;
    let contacts: String = row.try_get("contacts")?;
    let joints: Option<String> = row.try_get("joints")?;
    let label: String = row.try_get("label")?;
    Ok(ExampleRow {
        id: row.try_get("id")?,
        object: serde_json::value::RawValue::from_string(object)
            .map_err(corrupt("example object"))?,
        contacts: serde_json::from_str(&contacts).map_err(corrupt("example contacts"))?,
        joints: joints
            .map(|j| serde_json::from_str(&j))
            .transpose()
            .map_err(corrupt("example joints"))?,
        label: if label == "bad" {
            Label::Bad
        } else {
            Label::Good
        },
        task: row.try_get("task")?,
        operator: row.try_get("operator")?,
        created_at: row.try_get("created_at")?,
    })
}

/// Inserts an example of hand `hand_id`.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn insert(
    conn: &mut SqliteConnection,
    hand_id: i64,
    ex: &NewExample<'_>,
) -> Result<ExampleRow, StorageError> {
    let sql = format!(
        "INSERT INTO examples (hand_id, object, contacts, joints, label, task, operator) \
         VALUES (?, ?, ?, ?, ?, ?, ?) RETURNING {COLUMNS}"
    );
    let row = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(hand_id)
        .bind(ex.object)
        .bind(serde_json::to_string(ex.contacts).unwrap_or_default())
        .bind(
            ex.joints
                .map(|j| serde_json::to_string(j).unwrap_or_default()),
        )
        .bind(if ex.label == Label::Bad {
            "bad"
        } else {
            "good"
        })
        .bind(ex.task)
        .bind(ex.operator)
        .fetch_one(&mut *conn)
        .await?;
    from_row(&row)
}

/// A page of a hand's examples (optionally of one task) after id `after`, by id: at most
/// `limit`, and no more of them than fit in `budget` bytes of stored objects (but always
/// one, if any). The flag says whether examples remain after the page.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn page(
    conn: &mut SqliteConnection,
    hand_id: i64,
    task: Option<&str>,
    after: i64,
    limit: i64,
    budget: usize,
) -> Result<(Vec<ExampleRow>, bool), StorageError> {
    let sizes: Vec<(i64, i64)> = sqlx::query_as(
        "SELECT id, length(CAST(object AS BLOB)) + length(CAST(contacts AS BLOB)) \
         + COALESCE(length(CAST(joints AS BLOB)), 0) \
         FROM examples WHERE hand_id = ? AND id > ? AND (? IS NULL OR task = ?) \
         ORDER BY id LIMIT ?",
    )
    .bind(hand_id)
    .bind(after)
    .bind(task)
    .bind(task)
    .bind(limit.saturating_add(1))
    .fetch_all(&mut *conn)
    .await?;
    let mut taken = 0usize;
    let mut bytes = 0usize;
    for &(_, size) in sizes.iter().take(usize::try_from(limit).unwrap_or(0)) {
        let size = usize::try_from(size).unwrap_or(0);
        if taken > 0 && bytes + size > budget {
            break;
        }
        bytes += size;
        taken += 1;
    }
    let more = sizes.len() > taken;
    let Some(&(last, _)) = taken.checked_sub(1).and_then(|i| sizes.get(i)) else {
        return Ok((Vec::new(), more));
    };
    let sql = format!(
        "SELECT {COLUMNS} FROM examples WHERE hand_id = ? AND id > ? AND id <= ? \
         AND (? IS NULL OR task = ?) ORDER BY id"
    );
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(hand_id)
        .bind(after)
        .bind(last)
        .bind(task)
        .bind(task)
        .fetch_all(&mut *conn)
        .await?;
    Ok((rows.iter().map(from_row).collect::<Result<_, _>>()?, more))
}

/// Examples of a hand after id `after`, at most `limit`, optionally of one task, by id.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn list(
    conn: &mut SqliteConnection,
    hand_id: i64,
    task: Option<&str>,
    after: i64,
    limit: i64,
) -> Result<Vec<ExampleRow>, StorageError> {
    let sql = format!(
        "SELECT {COLUMNS} FROM examples WHERE hand_id = ? AND id > ? AND (? IS NULL OR task = ?) \
         ORDER BY id LIMIT ?"
    );
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(hand_id)
        .bind(after)
        .bind(task)
        .bind(task)
        .bind(limit)
        .fetch_all(&mut *conn)
        .await?;
    rows.iter().map(from_row).collect()
}

/// One example of a hand.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn get(
    conn: &mut SqliteConnection,
    hand_id: i64,
    id: i64,
) -> Result<Option<ExampleRow>, StorageError> {
    let sql = format!("SELECT {COLUMNS} FROM examples WHERE hand_id = ? AND id = ?");
    let row = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(hand_id)
        .bind(id)
        .fetch_optional(&mut *conn)
        .await?;
    row.as_ref().map(from_row).transpose()
}

/// Deletes one example; whether it existed.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn delete(
    conn: &mut SqliteConnection,
    hand_id: i64,
    id: i64,
) -> Result<bool, StorageError> {
    let done = sqlx::query("DELETE FROM examples WHERE hand_id = ? AND id = ?")
        .bind(hand_id)
        .bind(id)
        .execute(&mut *conn)
        .await?;
    Ok(done.rows_affected() > 0)
}

/// Every example of a hand for `task`, as training input.
///
/// # Errors
/// [`StorageError`] when a stored object no longer parses.
pub async fn for_training(
    conn: &mut SqliteConnection,
    hand_id: i64,
    task: &str,
) -> Result<Vec<TrainingExample>, StorageError> {
    let rows = list(conn, hand_id, Some(task), 0, i64::MAX).await?;
    rows.into_iter()
        .map(|r| {
            Ok(TrainingExample {
                id: r.id,
                object: serde_json::from_str(r.object.get()).map_err(corrupt("example object"))?,
                contacts: r.contacts,
                joints: r.joints,
                label: r.label,
                task: r.task,
            })
        })
        .collect()
}

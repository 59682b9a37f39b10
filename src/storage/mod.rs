//! SQLite through sqlx: the pool (WAL, foreign keys), the embedded migrations, and the
//! repositories. Repository functions take a connection or a transaction: the caller owns
//! `begin`/`commit`, so a request writes all of its rows or none.

pub mod examples;
pub mod hands;
pub mod models;

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::path::Path;
use std::time::Duration;

pub use hands::HandRow;

/// The migrations in `migrations/`, embedded in the binary.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations");

/// Why storage failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StorageError {
    /// A row with this unique key exists.
    #[error("{what} '{key}' already exists")]
    Conflict {
        /// What kind of row.
        what: &'static str,
        /// Its key.
        key: String,
    },
    /// A stored JSON column could not be read back.
    #[error("stored {what} is unreadable: {reason}")]
    Corrupt {
        /// Which column.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// The database failed.
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    /// A migration failed.
    #[error("migration failed: {0}")]
    Migration(#[from] sqlx::migrate::MigrateError),
}

/// Opens (creating if missing) the database file with WAL and foreign keys on.
///
/// # Errors
/// [`StorageError::Database`] when the file cannot be opened.
pub async fn connect(path: &Path) -> Result<SqlitePool, StorageError> {
    let options = SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        .foreign_keys(true)
        .busy_timeout(Duration::from_secs(5));
    Ok(SqlitePoolOptions::new()
        .max_connections(8)
        .connect_with(options)
        .await?)
}

/// Applies the embedded migrations.
///
/// # Errors
/// [`StorageError::Migration`].
pub async fn migrate(pool: &SqlitePool) -> Result<(), StorageError> {
    MIGRATOR.run(pool).await?;
    Ok(())
}

/// Begins a writing transaction with `BEGIN IMMEDIATE`, so that concurrent writers queue on
/// the write lock instead of failing with "database is locked" on upgrade.
///
/// # Errors
/// [`StorageError::Database`].
pub async fn begin_write(
    pool: &SqlitePool,
) -> Result<sqlx::Transaction<'static, sqlx::Sqlite>, StorageError> {
    Ok(pool.begin_with("BEGIN IMMEDIATE").await?)
}

/// Maps a unique-constraint violation to [`StorageError::Conflict`].
pub(crate) fn conflict_or(e: sqlx::Error, what: &'static str, key: &str) -> StorageError {
    match &e {
        sqlx::Error::Database(d) if d.is_unique_violation() => StorageError::Conflict {
            what,
            key: key.to_string(),
        },
        _ => StorageError::Database(e),
    }
}

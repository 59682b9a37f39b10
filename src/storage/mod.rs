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

/// The migrations in `migrations/`, embedded in the binary, as `sqlx::migrate!` embeds them
/// (the same versions, descriptions and checksums) but without its proc macro, whose crate
/// builds a second sqlx and SQLite for the compiler.
pub static MIGRATOR: std::sync::LazyLock<sqlx::migrate::Migrator> =
    std::sync::LazyLock::new(|| {
        use sqlx::migrate::{Migration, MigrationType, Migrator};
        Migrator::with_migrations(
            MIGRATIONS
                .iter()
                .map(|&(version, description, sql)| {
                    Migration::new(
                        version,
                        description.into(),
                        MigrationType::Simple,
                        sqlx::SqlStr::from_static(sql),
                        false,
                    )
                })
                .collect(),
        )
    });

/// `(version, description, SQL)` of each file in `migrations/`, in order, named as sqlx names
/// them from the file's name (`0002_ids_never_reused.sql`: 2, "ids never reused"). A test
/// checks this list against the directory.
const MIGRATIONS: [(i64, &str, &str); 2] = [
    (1, "init", include_str!("../../migrations/0001_init.sql")),
    (
        2,
        "ids never reused",
        include_str!("../../migrations/0002_ids_never_reused.sql"),
    ),
];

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

/// Readiness: the pool answers a query on a table, and a new connection to the file (not
/// created if missing) reads its schema. Pooled connections answer from their page cache even
/// when the file underneath is gone or broken; a new one does not.
///
/// # Errors
/// [`StorageError::Database`] with what failed.
pub async fn probe(pool: &SqlitePool, path: &Path) -> Result<(), StorageError> {
    use sqlx::Connection;
    sqlx::query("SELECT 1 FROM hands LIMIT 1")
        .execute(pool)
        .await?;
    let options = SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(false)
        .read_only(true)
        .busy_timeout(Duration::from_secs(1));
    let mut conn = sqlx::SqliteConnection::connect_with(&options).await?;
    sqlx::query("SELECT COUNT(*) FROM sqlite_master")
        .execute(&mut conn)
        .await?;
    conn.close().await?;
    Ok(())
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

#[cfg(test)]
mod tests {
    /// The embedded list is what sqlx itself reads from `migrations/` (as `sqlx::migrate!`
    /// did): a file added there and not to the list, or a description that differs, fails;
    /// a checksum that differs would make databases migrated before refuse to open.
    #[tokio::test]
    async fn the_embedded_migrations_are_the_directorys() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("migrations");
        let read = sqlx::migrate::Migrator::new(dir.as_path())
            .await
            .expect("sqlx reads migrations/");
        let key = |m: &sqlx::migrate::Migration| {
            (
                m.version,
                m.description.to_string(),
                m.migration_type,
                m.checksum.to_vec(),
                m.no_tx,
            )
        };
        let theirs: Vec<_> = read.iter().map(key).collect();
        let ours: Vec<_> = super::MIGRATOR.iter().map(key).collect();
        assert_eq!(ours, theirs);
        assert_eq!(ours.len(), super::MIGRATIONS.len());
    }
}

//! `spawn_app`: a real server on port 0 with a fresh temporary SQLite file.

use grasp_synth::api::Application;
use grasp_synth::config::Settings;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

static NEXT: AtomicU32 = AtomicU32::new(0);

/// A running server and a client for it.
pub struct TestApp {
    pub address: String,
    pub client: reqwest::Client,
    pub database: PathBuf,
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.address)
    }

    pub async fn post_json(&self, path: &str, body: &serde_json::Value) -> reqwest::Response {
        self.client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .expect("request sent")
    }

    pub async fn post_raw(&self, path: &str, body: impl Into<String>) -> reqwest::Response {
        self.client
            .post(self.url(path))
            .header("content-type", "application/json")
            .body(body.into())
            .send()
            .await
            .expect("request sent")
    }

    /// Registers the parallel jaw `jaw` (0–8 cm), checking the 201.
    pub async fn register_jaw(&self) {
        let body = serde_json::json!({"name": "jaw", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08}});
        assert_eq!(
            self.post_json("/v1/hands", &body).await.status().as_u16(),
            201
        );
    }

    /// Rows in (hands, examples, models), read from the database file itself.
    pub async fn rows(&self) -> [i64; 3] {
        let pool = grasp_synth::storage::connect(&self.database)
            .await
            .expect("the test database opens");
        let mut counts = [0; 3];
        for (count, table) in counts.iter_mut().zip(["hands", "examples", "models"]) {
            let sql = match table {
                "hands" => "SELECT COUNT(*) FROM hands",
                "examples" => "SELECT COUNT(*) FROM examples",
                _ => "SELECT COUNT(*) FROM models",
            };
            *count = sqlx::query_scalar(sql)
                .fetch_one(&pool)
                .await
                .expect("a count");
        }
        pool.close().await;
        counts
    }

    pub async fn get(&self, path: &str) -> reqwest::Response {
        self.client
            .get(self.url(path))
            .send()
            .await
            .expect("request sent")
    }

    pub async fn delete(&self, path: &str) -> reqwest::Response {
        self.client
            .delete(self.url(path))
            .send()
            .await
            .expect("request sent")
    }
}

/// A fresh database file path under the system's temp dir.
pub fn temp_database() -> PathBuf {
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("grasp-synth-test-{}-{n}.db", std::process::id()));
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", path.display()));
    }
    path
}

/// Starts a server with default settings on a new database.
pub async fn spawn_app() -> TestApp {
    spawn_with(Settings::for_tests(temp_database())).await
}

/// Starts a server with these settings.
pub async fn spawn_with(settings: Settings) -> TestApp {
    let database = settings.database.clone();
    let app = Application::build(settings).await.expect("the app builds");
    let address = format!("http://127.0.0.1:{}", app.port());
    tokio::spawn(app.run_until_stopped());
    TestApp {
        address,
        client: reqwest::Client::new(),
        database,
    }
}

/// The problem+json body of a response, after checking its status and content type.
pub async fn problem(response: reqwest::Response, status: u16) -> serde_json::Value {
    assert_eq!(response.status().as_u16(), status);
    let content_type = response.headers()["content-type"]
        .to_str()
        .unwrap_or_default()
        .to_string();
    assert_eq!(content_type, "application/problem+json");
    let body: serde_json::Value = response.json().await.expect("a JSON body");
    assert_eq!(body["status"], status);
    for key in ["type", "title", "detail", "code"] {
        assert!(body[key].is_string(), "problem without {key}: {body}");
    }
    body
}

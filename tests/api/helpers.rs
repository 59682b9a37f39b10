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
    spawn_with_plugins(settings, grasp_synth::hands::Registry::default()).await
}

/// Starts a server with these settings and these plugins.
pub async fn spawn_with_plugins(
    settings: Settings,
    registry: grasp_synth::hands::Registry,
) -> TestApp {
    let database = settings.database.clone();
    let app = Application::build_with(settings, registry)
        .await
        .expect("the app builds");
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

/// The `grasp-synth` binary serving in a child process, with its log (JSON lines on
/// stdout and stderr) collected: for what an in-process server cannot show — that the
/// process survives a request, or what it logs.
pub struct ChildServer {
    pub address: String,
    pub client: reqwest::Client,
    child: tokio::process::Child,
    log: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl ChildServer {
    /// Starts `grasp-synth serve` on a new database with these extra flags, and waits until
    /// it says which port it listens on.
    pub async fn start(flags: &[&str]) -> Self {
        Self::start_on(&temp_database(), flags).await
    }

    /// [`ChildServer::start`] on this database file.
    pub async fn start_on(database: &std::path::Path, flags: &[&str]) -> Self {
        use tokio::io::AsyncBufReadExt;
        let mut child = tokio::process::Command::new(env!("CARGO_BIN_EXE_grasp-synth"))
            .args(["--log-format", "json", "serve", "--bind", "127.0.0.1:0"])
            .arg("--database")
            .arg(database)
            .args(flags)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .kill_on_drop(true)
            .spawn()
            .expect("the server binary starts");
        let log = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let (port_tx, mut port_rx) = tokio::sync::mpsc::unbounded_channel();
        let stdout = child.stdout.take().expect("stdout");
        let stderr = child.stderr.take().expect("stderr");
        for reader in [
            Box::new(stdout) as Box<dyn tokio::io::AsyncRead + Unpin + Send>,
            Box::new(stderr),
        ] {
            let (log, port_tx) = (log.clone(), port_tx.clone());
            tokio::spawn(async move {
                let mut lines = tokio::io::BufReader::new(reader).lines();
                while let Ok(Some(line)) = lines.next_line().await {
                    if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line)
                        && let Some(port) = v["fields"]["port"].as_u64()
                    {
                        let _ = port_tx.send(port);
                    }
                    log.lock().unwrap().push(line);
                }
            });
        }
        let port = tokio::time::timeout(std::time::Duration::from_secs(60), port_rx.recv())
            .await
            .expect("the server said its port within a minute")
            .expect("the server said its port");
        Self {
            address: format!("http://127.0.0.1:{port}"),
            client: reqwest::Client::new(),
            child,
            log,
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.address)
    }

    /// Whether the process is still running.
    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// The log lines so far.
    pub fn log(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }
}

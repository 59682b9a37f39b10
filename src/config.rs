//! Settings of the service, from flags with environment fallbacks.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// How the service runs.
#[derive(Debug, Clone, clap::Args)]
pub struct Settings {
    /// Address to listen on (port 0 picks a free one).
    #[arg(long, env = "GRASP_SYNTH_BIND", default_value = "127.0.0.1:8080")]
    pub bind: SocketAddr,
    /// SQLite database file, created if missing.
    #[arg(long, env = "GRASP_SYNTH_DATABASE", default_value = "./grasp-synth.db")]
    pub database: PathBuf,
    /// Largest request body, bytes.
    #[arg(long, env = "GRASP_SYNTH_BODY_LIMIT", default_value_t = 16 * 1024 * 1024)]
    pub body_limit: usize,
    /// Most points an object may have.
    #[arg(long, env = "GRASP_SYNTH_MAX_POINTS", default_value_t = 200_000)]
    pub max_points: usize,
    /// Most bytes of stored examples one page of `GET …/examples` holds (at least one
    /// example; `next_after` then points past the page's last).
    #[arg(long, env = "GRASP_SYNTH_PAGE_BYTES", default_value_t = 8 * 1024 * 1024)]
    pub page_bytes: usize,
    /// Time a request may take, seconds, before it is answered 503.
    #[arg(long, env = "GRASP_SYNTH_REQUEST_TIMEOUT", default_value_t = 30.0)]
    pub request_timeout: f64,
    /// Time a client has to send a request's line and headers, seconds; a connection that
    /// takes longer (or stays idle that long between requests) is closed.
    #[arg(long, env = "GRASP_SYNTH_HEADER_READ_TIMEOUT", default_value_t = 10.0)]
    pub header_read_timeout: f64,
    /// Before serving, store a demo hand (`demo-jaw`) with operator examples and a trained
    /// model, unless a hand of that name exists.
    #[arg(long, env = "GRASP_SYNTH_DEMO")]
    pub demo: bool,
}

impl Settings {
    /// Defaults with this database file and an ephemeral port (for tests).
    pub fn for_tests(database: PathBuf) -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            database,
            body_limit: 16 * 1024 * 1024,
            max_points: 200_000,
            page_bytes: 8 * 1024 * 1024,
            request_timeout: 30.0,
            header_read_timeout: 10.0,
            demo: false,
        }
    }

    /// The request timeout as a duration (at least 1 ms).
    pub fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.request_timeout.clamp(0.001, 86_400.0))
    }

    /// The header-read timeout as a duration (at least 1 ms).
    pub fn header_timeout(&self) -> Duration {
        Duration::from_secs_f64(self.header_read_timeout.clamp(0.001, 86_400.0))
    }
}

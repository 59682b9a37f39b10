//! schemathesis, an independent property-based client, against a real server with the demo
//! hand: every operation of `/openapi.json`, checked for server errors and for statuses,
//! content types and bodies the document does not describe.
//!
//! It runs from the Python venv that `.ci/run` creates (`.venv/`, or the `SCHEMATHESIS`
//! variable names the command); where there is none, this test creates it (pip from PyPI)
//! rather than skip.

use super::helpers::{spawn_with, temp_database};
use grasp_synth::config::Settings;
use std::path::PathBuf;

/// The pinned version, as `.ci/run` installs it.
const VERSION: &str = "4.32.5";

fn schemathesis() -> PathBuf {
    if let Some(command) = std::env::var_os("SCHEMATHESIS") {
        return command.into();
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".venv");
    let command = venv.join("bin/schemathesis");
    if !command.exists() {
        let made = std::process::Command::new("python3")
            .args(["-m", "venv"])
            .arg(&venv)
            .status()
            .expect("python3 runs");
        assert!(made.success(), "python3 -m venv failed");
        let installed = std::process::Command::new(venv.join("bin/pip"))
            .args(["install", "-q", &format!("schemathesis=={VERSION}")])
            .status()
            .expect("pip runs");
        assert!(installed.success(), "pip install schemathesis failed");
    }
    command
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn schemathesis_finds_no_failure_on_any_operation() {
    let command = schemathesis();
    let mut settings = Settings::for_tests(temp_database());
    settings.demo = true;
    let app = spawn_with(settings).await;
    let output = tokio::process::Command::new(&command)
        .arg("run")
        .arg(app.url("/openapi.json"))
        .args([
            "--checks",
            "not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance",
            "--phases",
            "examples,coverage,fuzzing",
            "--max-examples",
            "40",
            "--max-time",
            "90",
            "--seed",
            "1",
            "--workers",
            "2",
            "--request-timeout",
            "30",
        ])
        .env("NO_COLOR", "1")
        .output()
        .await
        .expect("schemathesis runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "schemathesis reported failures:\n{stdout}\n{stderr}"
    );
}

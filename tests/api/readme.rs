//! The README's walk-through, run as written (with the address of a test server).

use crate::helpers::spawn_app;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_walkthrough_works_as_written() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let block = readme
        .split("<!-- walkthrough -->")
        .nth(1)
        .and_then(|rest| rest.split("<!-- /walkthrough -->").next())
        .expect("the README has a walk-through block");
    let script = block.replace("```sh", "").replace("```", "");
    assert!(script.contains("curl"), "the block holds the commands");
    let app = spawn_app().await;
    let address = app.address.trim_start_matches("http://").to_string();
    let script = format!(
        "set -euo pipefail\n{}",
        script.replace("localhost:8080", &address)
    );
    let output = tokio::process::Command::new("bash")
        .arg("-c")
        .arg(&script)
        .output()
        .await
        .expect("bash runs (and curl is installed: .ci/run installs it)");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "the walk-through failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(stdout.contains("\"model_version\":1"), "{stdout}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_urdf_walkthrough_works_as_written() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let block = readme
        .split("<!-- urdf-walkthrough -->")
        .nth(1)
        .and_then(|rest| rest.split("<!-- /urdf-walkthrough -->").next())
        .expect("the README has a URDF walk-through block");
    let script = block.replace("```sh", "").replace("```", "");
    let app = spawn_app().await;
    let address = app.address.trim_start_matches("http://").to_string();
    let script = format!(
        "set -euo pipefail\n{}",
        script.replace("localhost:8080", &address)
    );
    let output = tokio::process::Command::new("bash")
        .arg("-c")
        .arg(&script)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .await
        .expect("bash runs (curl and jq are installed: .ci/run installs them)");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "the walk-through failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("\"independent_joints\":[\"panda_finger_joint1\"]"),
        "{stdout}"
    );
    assert!(stdout.contains("\"max\":0.08"), "{stdout}");
}

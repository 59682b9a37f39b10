//! The README's and the docs' walk-throughs, run as written (with the address of a test
//! server).

use super::helpers::spawn_app;

/// The text of the first of README.md and `docs/*.md` (in name order) that holds
/// `<!-- {marker} -->`.
fn document_with(marker: &str) -> String {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = vec![root.join("README.md")];
    let mut docs: Vec<_> = std::fs::read_dir(root.join("docs"))
        .expect("the docs/ directory can be read")
        .map(|entry| entry.expect("a docs/ entry can be read").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "md"))
        .collect();
    docs.sort();
    paths.extend(docs);
    let opening = format!("<!-- {marker} -->");
    paths
        .iter()
        .map(|path| {
            std::fs::read_to_string(path)
                .unwrap_or_else(|e| panic!("{} can be read: {e}", path.display()))
        })
        .find(|text| text.contains(&opening))
        .unwrap_or_else(|| {
            panic!("no `{opening}` block in README.md or docs/*.md (looked in {paths:?})")
        })
}

/// Runs the block between `<!-- {marker} -->` and `<!-- /{marker} -->` of the README or a
/// docs page against a fresh server, from the repository's root; its standard output.
async fn run_block(marker: &str) -> String {
    let document = document_with(marker);
    let block = document
        .split(&format!("<!-- {marker} -->"))
        .nth(1)
        .and_then(|rest| rest.split(&format!("<!-- /{marker} -->")).next())
        .unwrap_or_else(|| panic!("the {marker} block has its closing marker"));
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
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .await
        .expect("bash runs (curl and jq are installed: .ci/run installs them)");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    assert!(
        output.status.success(),
        "the {marker} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    stdout
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_walkthrough_works_as_written() {
    let stdout = run_block("walkthrough").await;
    assert!(stdout.contains("\"model_version\":1"), "{stdout}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_urdf_walkthrough_works_as_written() {
    let stdout = run_block("urdf-walkthrough").await;
    assert!(
        stdout.contains("\"independent_joints\":[\"panda_finger_joint1\"]"),
        "{stdout}"
    );
    assert!(stdout.contains("\"max\":0.08"), "{stdout}");
}

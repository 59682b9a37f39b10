//! `serve --demo`: a new database answers grasp requests at once.

use super::helpers::{spawn_with, temp_database};
use grasp_synth::config::Settings;
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::LibraryObject;
use serde_json::{Value, json};

#[tokio::test]
async fn a_demo_server_plans_at_once_and_a_restart_adds_nothing() {
    let mut settings = Settings::for_tests(temp_database());
    settings.demo = true;
    let app = spawn_with(settings.clone()).await;
    let hand: Value = app.get("/v1/hands/demo-jaw").await.json().await.unwrap();
    assert_eq!(hand["plugin"], "parallel_jaw");
    let models: Value = app
        .get("/v1/hands/demo-jaw/models")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(models[0]["version"], 1);
    assert_eq!(models[0]["examples"], 48);

    // A hammer it has not seen, and a plain box.
    let hammer = LibraryObject::Hammer.sample(&mut SplitMix64::new(77), 300);
    for contour in [
        json!(hammer.contour),
        json!([[0.0, 0.0], [0.05, 0.0], [0.05, 0.03], [0.0, 0.03]]),
    ] {
        let r = app
            .post_json(
                "/v1/hands/demo-jaw/grasps",
                &json!({"object": {"contour": contour}}),
            )
            .await;
        assert_eq!(r.status().as_u16(), 200);
        let plan: Value = r.json().await.unwrap();
        assert_eq!(plan["model_version"], 1);
        assert_eq!(plan["grasps"].as_array().unwrap().len(), 1, "{plan}");
    }

    // Same file, --demo again: the demo hand is left as it is.
    let again = spawn_with(settings).await;
    assert_eq!(again.rows().await, [1, 48, 1]);
}

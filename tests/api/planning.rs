//! Training and planning over HTTP, and a restart that answers the same.

use super::examples::with_hand;
use super::helpers::{problem, spawn_with};
use grasp_synth::config::Settings;
use grasp_synth::hands::{ParallelJaw, ParallelJawParams};
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use serde_json::json;

pub(crate) fn scripted_batch(count: usize) -> serde_json::Value {
    let hand = ParallelJaw::new(ParallelJawParams {
        max_aperture: 0.08,
        ..ParallelJawParams::EXAMPLE
    })
    .unwrap();
    let examples = ScriptedOperator::default().examples(&hand, &ShapeKind::TRAINING, count, 3, 240);
    json!(
        examples
            .iter()
            .map(|e| json!({"object": e.object, "contacts": e.contacts}))
            .collect::<Vec<_>>()
    )
}

pub(crate) fn unseen() -> serde_json::Value {
    let shape = Shape::new(ShapeKind::Octagon, 0.05, 1.0, 0.2, [0.1, 0.0], 300);
    json!({"object": {"contour": shape.contour}, "top_k": 2})
}

#[tokio::test]
async fn training_needs_examples_and_says_how_many() {
    let app = with_hand().await;
    let p = problem(app.post_json("/v1/hands/jaw/train", &json!({})).await, 422).await;
    assert_eq!(p["code"], "too_few_examples");
    assert_eq!(p["needed"], 2);
    let p = problem(app.post_json("/v1/hands/jaw/grasps", &unseen()).await, 409).await;
    assert_eq!(p["code"], "no_model");
}

#[tokio::test]
async fn a_trained_hand_plans_and_a_restart_plans_the_same() {
    let app = with_hand().await;
    let r = app
        .post_json("/v1/hands/jaw/examples:batch", &scripted_batch(30))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let r = app
        .post_json("/v1/hands/jaw/train", &json!({"task": "default"}))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let model: serde_json::Value = r.json().await.unwrap();
    assert_eq!(model["version"], 1);
    assert_eq!(model["examples"], 30);
    assert!(model["duration_ms"].is_u64());
    assert!(model["point_tree"]["nodes"].as_u64().unwrap() >= 1);

    let r = app.post_json("/v1/hands/jaw/grasps", &unseen()).await;
    assert_eq!(r.status().as_u16(), 200);
    let plan: serde_json::Value = r.json().await.unwrap();
    assert_eq!(plan["model_version"], 1);
    assert_eq!(plan["stages"]["points"], 300);
    let grasps = plan["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty(), "{plan}");
    assert_eq!(grasps[0]["contacts"].as_array().unwrap().len(), 2);
    assert!(grasps[0]["quality"]["force_closure"].is_boolean());
    assert!(grasps[0]["explanation"]["nearest_example"].is_i64());

    let models: serde_json::Value = app.get("/v1/hands/jaw/models").await.json().await.unwrap();
    assert_eq!(models[0]["active"], true);
    let detail: serde_json::Value = app
        .get("/v1/hands/jaw/models/1")
        .await
        .json()
        .await
        .unwrap();
    assert!(
        detail["point_tree_text"]
            .as_str()
            .unwrap()
            .contains("valid")
    );
    assert!(detail["set_rules"].as_str().unwrap().contains("Rule 1"));
    problem(app.get("/v1/hands/jaw/models/9").await, 404).await;

    // Retraining makes version 2 the active one.
    let r = app.post_json("/v1/hands/jaw/train", &json!({})).await;
    assert_eq!(r.status().as_u16(), 201);
    let models: serde_json::Value = app.get("/v1/hands/jaw/models").await.json().await.unwrap();
    assert_eq!(models[0]["version"], 2);
    assert_eq!(models[0]["active"], true);
    assert_eq!(models[1]["active"], false);
    let before: serde_json::Value = app
        .post_json("/v1/hands/jaw/grasps", &unseen())
        .await
        .json()
        .await
        .unwrap();

    // Same database file, new server: the same answer.
    let again = spawn_with(Settings::for_tests(app.database.clone())).await;
    let after: serde_json::Value = again
        .post_json("/v1/hands/jaw/grasps", &unseen())
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(after["model_version"], 2);
    assert_eq!(after["grasps"], before["grasps"]);
    assert_eq!(after["stages"], before["stages"]);
}

#[tokio::test]
async fn a_bad_object_to_plan_names_the_field() {
    let app = with_hand().await;
    app.post_json("/v1/hands/jaw/examples:batch", &scripted_batch(6))
        .await;
    assert_eq!(
        app.post_json("/v1/hands/jaw/train", &json!({}))
            .await
            .status()
            .as_u16(),
        201
    );
    let bow = json!({"object": {"contour": [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]}});
    let p = problem(app.post_json("/v1/hands/jaw/grasps", &bow).await, 422).await;
    assert_eq!(p["errors"][0]["field"], "object.contour[0]");
    let p = problem(
        app.post_json(
            "/v1/hands/jaw/grasps",
            &json!({"object": {"contour": [[0, 0], [1, 0], [0, 1]]}, "top_k": 0}),
        )
        .await,
        422,
    )
    .await;
    assert_eq!(p["errors"][0]["field"], "top_k");
    let p = problem(
        app.post_json(
            "/v1/hands/jaw/grasps",
            &json!({"object": {"contour": [[0, 0], [1, 0], [0, 1]]}, "task": "pour"}),
        )
        .await,
        409,
    )
    .await;
    assert_eq!(p["code"], "no_model");
}

#[tokio::test]
async fn a_request_over_the_timeout_is_503_and_stores_no_model() {
    let mut settings = Settings::for_tests(super::helpers::temp_database());
    settings.request_timeout = 0.001;
    let app = spawn_with(settings).await;
    // Registering and posting may or may not fit in 1 ms; training 30 examples does not.
    let writer = spawn_with(Settings::for_tests(app.database.clone())).await;
    writer.register_jaw().await;
    assert_eq!(
        writer
            .post_json("/v1/hands/jaw/examples:batch", &scripted_batch(30))
            .await
            .status()
            .as_u16(),
        201
    );
    let p = problem(app.post_json("/v1/hands/jaw/train", &json!({})).await, 503).await;
    assert_eq!(p["code"], "unavailable");
    let models: serde_json::Value = writer
        .get("/v1/hands/jaw/models")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(models, json!([]));
}

//! Examples: single, batch (JSON array and NDJSON), paging, and every rejection.

use super::helpers::{TestApp, problem, spawn_app};
use serde_json::json;

pub async fn with_hand() -> TestApp {
    let app = spawn_app().await;
    app.register_jaw().await;
    app
}

fn square() -> serde_json::Value {
    json!([[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]])
}

fn example() -> serde_json::Value {
    json!({"object": {"contour": square(), "name": "box"}, "contacts": [0, 2], "operator": "alice"})
}

async fn count(app: &TestApp) -> usize {
    let page: serde_json::Value = app
        .get("/v1/hands/jaw/examples?limit=1000")
        .await
        .json()
        .await
        .unwrap();
    page["examples"].as_array().unwrap().len()
}

#[tokio::test]
async fn an_example_is_stored_with_defaults_and_read_back() {
    let app = with_hand().await;
    let r = app.post_json("/v1/hands/jaw/examples", &example()).await;
    assert_eq!(r.status().as_u16(), 201);
    let ex: serde_json::Value = r.json().await.unwrap();
    assert_eq!(ex["label"], "good");
    assert_eq!(ex["task"], "default");
    assert_eq!(ex["object"]["name"], "box");
    let id = ex["id"].as_i64().unwrap();
    let got: serde_json::Value = app
        .get(&format!("/v1/hands/jaw/examples/{id}"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(got, ex);
    assert_eq!(
        app.delete(&format!("/v1/hands/jaw/examples/{id}"))
            .await
            .status()
            .as_u16(),
        204
    );
    problem(app.get(&format!("/v1/hands/jaw/examples/{id}")).await, 404).await;
}

#[tokio::test]
async fn bad_examples_name_the_field_and_store_nothing() {
    let app = with_hand().await;
    let cases = [
        (
            json!({"object": {"contour": square()}, "contacts": [0, 9]}),
            "contacts[1]",
        ),
        (
            json!({"object": {"contour": square()}, "contacts": [0]}),
            "contacts",
        ),
        (
            json!({"object": {"contour": [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]}, "contacts": [0, 2]}),
            "object.contour[0]",
        ),
        (
            json!({"object": {"contour": [[0.0, 0.0], [1.0, 0.0]]}, "contacts": [0, 1]}),
            "object.contour",
        ),
        (
            json!({"object": {"contour": square()}, "contacts": [0, 2], "label": "great"}),
            "label",
        ),
        (
            json!({"object": {"contour": square()}, "contacts": [0, 2], "task": "no spaces"}),
            "task",
        ),
        (
            json!({"object": {"contour": "square"}, "contacts": [0, 2]}),
            "object.contour",
        ),
        (
            json!({"object": {"contour": square()}, "contacts": [0, 2], "joints": {"j1": "x"}}),
            "joints.j1",
        ),
    ];
    for (body, field) in cases {
        let p = problem(app.post_json("/v1/hands/jaw/examples", &body).await, 422).await;
        assert_eq!(p["errors"][0]["field"], field, "{body}: {p}");
    }
    // Not JSON numbers: NaN, infinity.
    for raw in [
        r#"{"object": {"contour": [[NaN, 0], [1, 0], [1, 1]]}, "contacts": [0, 1]}"#,
        r#"{"object": {"contour": [[1e999, 0], [1, 0], [1, 1]]}, "contacts": [0, 1]}"#,
    ] {
        let p = problem(app.post_raw("/v1/hands/jaw/examples", raw).await, 400).await;
        assert_eq!(p["code"], "malformed_json");
    }
    problem(
        app.post_json("/v1/hands/ghost/examples", &example()).await,
        404,
    )
    .await;
    assert_eq!(count(&app).await, 0);
}

#[tokio::test]
async fn a_batch_stores_all_or_nothing_from_an_array_or_ndjson() {
    let app = with_hand().await;
    let bad = json!([example(), {"object": {"contour": square()}, "contacts": [7, 0]}, example()]);
    let p = problem(
        app.post_json("/v1/hands/jaw/examples:batch", &bad).await,
        422,
    )
    .await;
    assert_eq!(p["errors"][0]["field"], "[1].contacts[0]");
    assert_eq!(count(&app).await, 0);
    let good = json!([example(), example(), example()]);
    let r = app.post_json("/v1/hands/jaw/examples:batch", &good).await;
    assert_eq!(r.status().as_u16(), 201);
    let b: serde_json::Value = r.json().await.unwrap();
    assert_eq!(b["count"], 3);
    let ndjson = format!("{}\n{}\n", example(), example());
    let r = app.post_raw("/v1/hands/jaw/examples:batch", ndjson).await;
    assert_eq!(r.status().as_u16(), 201);
    assert_eq!(count(&app).await, 5);
}

#[tokio::test]
async fn examples_page_by_id_and_filter_by_task() {
    let app = with_hand().await;
    for task in ["pick", "pour", "pick"] {
        let mut e = example();
        e["task"] = json!(task);
        assert_eq!(
            app.post_json("/v1/hands/jaw/examples", &e)
                .await
                .status()
                .as_u16(),
            201
        );
    }
    let page: serde_json::Value = app
        .get("/v1/hands/jaw/examples?limit=2")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(page["examples"].as_array().unwrap().len(), 2);
    let after = page["next_after"].as_i64().unwrap();
    let rest: serde_json::Value = app
        .get(&format!("/v1/hands/jaw/examples?after={after}"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(rest["examples"].as_array().unwrap().len(), 1);
    assert!(rest.get("next_after").is_none());
    let picks: serde_json::Value = app
        .get("/v1/hands/jaw/examples?task=pick")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(picks["examples"].as_array().unwrap().len(), 2);
    problem(app.get("/v1/hands/jaw/examples?limit=0").await, 422).await;
}

#[tokio::test]
async fn deleting_a_hand_deletes_its_examples() {
    let app = with_hand().await;
    assert_eq!(
        app.post_json("/v1/hands/jaw/examples", &example())
            .await
            .status()
            .as_u16(),
        201
    );
    assert_eq!(app.delete("/v1/hands/jaw").await.status().as_u16(), 204);
    app.register_jaw().await;
    assert_eq!(count(&app).await, 0);
}

#[tokio::test]
async fn objects_over_the_point_limit_are_refused() {
    let mut settings = grasp_synth::config::Settings::for_tests(super::helpers::temp_database());
    settings.max_points = 6;
    let app = super::helpers::spawn_with(settings).await;
    app.register_jaw().await;
    let octagon: Vec<[f64; 2]> = (0..8)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            [0.02 * a.cos(), 0.02 * a.sin()]
        })
        .collect();
    let p = problem(
        app.post_json(
            "/v1/hands/jaw/examples",
            &json!({"object": {"contour": octagon}, "contacts": [0, 4]}),
        )
        .await,
        422,
    )
    .await;
    assert_eq!(p["errors"][0]["field"], "object.contour");
    assert_eq!(count(&app).await, 0);
}

//! Health, plugins and hands.

use super::helpers::{problem, spawn_app, spawn_with, temp_database};
use grasp_synth::config::Settings;
use serde_json::json;

fn jaw(name: &str) -> serde_json::Value {
    json!({"name": name, "plugin": "parallel_jaw",
           "params": {"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}})
}

#[tokio::test]
async fn health_and_readiness_answer_with_a_request_id() {
    let app = spawn_app().await;
    let r = app.get("/healthz").await;
    assert_eq!(r.status().as_u16(), 200);
    assert!(r.headers().contains_key("x-request-id"));
    assert_eq!(app.get("/readyz").await.status().as_u16(), 200);
}

#[tokio::test]
async fn readiness_fails_when_the_database_file_is_broken() {
    let app = spawn_app().await;
    app.register_jaw().await;
    assert_eq!(app.get("/readyz").await.status().as_u16(), 200);
    // Overwrite the file (and drop its WAL) under the running server.
    let size = std::fs::metadata(&app.database).unwrap().len() as usize;
    std::fs::write(&app.database, vec![0x5a; size.max(4096)]).unwrap();
    for suffix in ["-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", app.database.display()));
    }
    let p = problem(app.get("/readyz").await, 503).await;
    assert_eq!(p["code"], "unavailable");
    assert_eq!(app.get("/healthz").await.status().as_u16(), 200);
}

#[tokio::test]
async fn plugins_list_parallel_jaw_with_its_parameter_schema() {
    let app = spawn_app().await;
    let plugins: serde_json::Value = app.get("/v1/plugins").await.json().await.unwrap();
    let jaw = plugins
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "parallel_jaw")
        .expect("listed");
    assert_eq!(jaw["fingers"], 2);
    assert_eq!(jaw["finger_range"], json!([2, 2]));
    assert_eq!(jaw["dims"], json!(["2d", "3d"]));
    assert_eq!(jaw["params"]["required"], json!(["max_aperture"]));
    // Every built-in is listed; a planar hand has 3 to 5 fingers, the Barrett-like one 3, in 3D.
    let by_name = |name: &str| {
        plugins
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .unwrap_or_else(|| panic!("{name} is listed"))
            .clone()
    };
    assert_eq!(by_name("planar_fingers")["finger_range"], json!([3, 5]));
    let three = by_name("three_finger");
    assert_eq!(three["fingers"], 3);
    assert_eq!(three["dims"], json!(["3d"]));
    assert!(by_name("scara_parallel_jaw")["params"]["properties"].is_object());
}

#[tokio::test]
async fn a_hand_is_registered_read_listed_and_deleted() {
    let app = spawn_app().await;
    let r = app.post_json("/v1/hands", &jaw("scara-jaw")).await;
    assert_eq!(r.status().as_u16(), 201);
    let hand: serde_json::Value = r.json().await.unwrap();
    assert_eq!(hand["name"], "scara-jaw");
    assert_eq!(hand["fingers"], 2);
    assert_eq!(hand["params"]["max_aperture"], 0.08);
    let got: serde_json::Value = app.get("/v1/hands/scara-jaw").await.json().await.unwrap();
    assert_eq!(got, hand);
    let all: serde_json::Value = app.get("/v1/hands").await.json().await.unwrap();
    assert_eq!(all.as_array().unwrap().len(), 1);
    assert_eq!(
        app.delete("/v1/hands/scara-jaw").await.status().as_u16(),
        204
    );
    problem(app.get("/v1/hands/scara-jaw").await, 404).await;
    problem(app.delete("/v1/hands/scara-jaw").await, 404).await;
}

#[tokio::test]
async fn a_taken_name_is_a_conflict_and_stores_nothing_more() {
    let app = spawn_app().await;
    assert_eq!(
        app.post_json("/v1/hands", &jaw("a"))
            .await
            .status()
            .as_u16(),
        201
    );
    let body = problem(app.post_json("/v1/hands", &jaw("a")).await, 409).await;
    assert_eq!(body["code"], "conflict");
    let all: serde_json::Value = app.get("/v1/hands").await.json().await.unwrap();
    assert_eq!(all.as_array().unwrap().len(), 1);
}

#[tokio::test]
async fn bad_hands_get_problem_json_naming_the_field_and_nothing_is_stored() {
    let app = spawn_app().await;
    let cases = [
        (
            json!({"name": "h", "plugin": "vacuum", "params": {}}),
            "plugin",
        ),
        (
            json!({"name": "h", "plugin": "parallel_jaw", "params": {"max_aperture": -1.0}}),
            "params.max_aperture",
        ),
        (
            json!({"name": "h", "plugin": "parallel_jaw", "params": {"max_aperture": 0.05, "min_aperture": 0.06}}),
            "params.min_aperture",
        ),
        (
            json!({"name": "h", "plugin": "parallel_jaw", "params": {"max_aperture": "wide"}}),
            "params.max_aperture",
        ),
        (
            json!({"name": "no spaces", "plugin": "parallel_jaw", "params": {"max_aperture": 0.05}}),
            "name",
        ),
        (json!({"name": 7, "plugin": "parallel_jaw"}), "name"),
        (json!({"plugin": "parallel_jaw"}), "body"),
    ];
    for (body, field) in cases {
        let p = problem(app.post_json("/v1/hands", &body).await, 422).await;
        assert_eq!(p["code"], "validation_failed", "{body}");
        let named = p["errors"][0]["field"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(
            named == field || (field == "body" && p["detail"].as_str().unwrap().contains("name")),
            "{body}: {p}"
        );
    }
    let p = problem(app.post_raw("/v1/hands", "{\"name\": ").await, 400).await;
    assert_eq!(p["code"], "malformed_json");
    let p = problem(app.post_raw("/v1/hands", "{\"name\": NaN}").await, 400).await;
    assert_eq!(p["code"], "malformed_json");
    let r = app
        .client
        .post(app.url("/v1/hands"))
        .body("{}")
        .send()
        .await
        .unwrap();
    problem(r, 415).await;
    let all: serde_json::Value = app.get("/v1/hands").await.json().await.unwrap();
    assert_eq!(all, json!([]));
}

#[tokio::test]
async fn too_large_a_body_is_413() {
    let mut settings = Settings::for_tests(temp_database());
    settings.body_limit = 1024;
    let app = spawn_with(settings).await;
    let big = json!({"name": "x".repeat(4096), "plugin": "parallel_jaw"});
    let p = problem(app.post_json("/v1/hands", &big).await, 413).await;
    assert_eq!(p["code"], "body_too_large");
}

#[tokio::test]
async fn an_unknown_route_is_a_problem_too() {
    let app = spawn_app().await;
    let p = problem(app.get("/v2/nothing").await, 404).await;
    assert_eq!(p["code"], "not_found");
}

#[tokio::test]
async fn a_restarted_server_has_the_same_hands() {
    let database = temp_database();
    let first = spawn_with(Settings::for_tests(database.clone())).await;
    assert_eq!(
        first
            .post_json("/v1/hands", &jaw("kept"))
            .await
            .status()
            .as_u16(),
        201
    );
    let second = spawn_with(Settings::for_tests(database)).await;
    let got: serde_json::Value = second.get("/v1/hands/kept").await.json().await.unwrap();
    assert_eq!(got["plugin"], "parallel_jaw");
}

/// The Franka hand's registration, as in the curl example of `docs/hands.md`.
fn franka(urdf: &str) -> serde_json::Value {
    json!({"name": "panda", "plugin": "urdf", "params": {
        "urdf": urdf,
        "palm_link": "panda_hand",
        "fingers": [
            {"tip_link": "panda_leftfinger", "contact": [0.0, 0.0, 0.05], "normal": [0.0, -1.0, 0.0]},
            {"tip_link": "panda_rightfinger", "contact": [0.0, 0.0, 0.05], "normal": [0.0, 1.0, 0.0]}
        ]
    }})
}

fn franka_file() -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/hands/franka_hand.urdf"),
    )
    .unwrap()
}

#[tokio::test]
async fn a_urdf_hand_registers_and_shows_what_was_parsed() {
    let app = spawn_app().await;
    let r = app.post_json("/v1/hands", &franka(&franka_file())).await;
    assert_eq!(r.status().as_u16(), 201);
    let hand: serde_json::Value = app.get("/v1/hands/panda").await.json().await.unwrap();
    assert_eq!(hand["plugin"], "urdf");
    assert_eq!(hand["dims"], "3d");
    assert_eq!(hand["fingers"], 2);
    assert_eq!(hand["params"]["ik_tolerance"], 0.002);
    let parsed = &hand["parsed"];
    assert_eq!(parsed["palm_link"], "panda_hand");
    assert_eq!(parsed["independent_joints"], json!(["panda_finger_joint1"]));
    assert_eq!(
        parsed["fingers"][1]["joints"],
        json!(["panda_finger_joint2"])
    );
    let joint2 = parsed["joints"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"] == "panda_finger_joint2")
        .unwrap();
    assert_eq!(joint2["motion"], "prismatic");
    assert_eq!(joint2["limits"], json!([0.0, 0.04]));
    assert_eq!(joint2["mimics"], "panda_finger_joint1");
    let max = parsed["opening"]["max"].as_f64().unwrap();
    assert!((max - 0.08).abs() < 1e-3, "{max}");
    // /v1/plugins lists it with its schema.
    let plugins: serde_json::Value = app.get("/v1/plugins").await.json().await.unwrap();
    let urdf = plugins
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "urdf")
        .unwrap();
    assert_eq!(
        urdf["params"]["required"],
        json!(["urdf", "palm_link", "fingers"])
    );
}

#[tokio::test]
async fn a_malformed_urdf_is_a_422_naming_the_joint_and_writes_nothing() {
    let app = spawn_app().await;
    let text = franka_file().replacen(
        "lower=\"0.0\" upper=\"0.04\"",
        "lower=\"0.04\" upper=\"0.0\"",
        1,
    );
    let before = app.rows().await;
    let p = problem(app.post_json("/v1/hands", &franka(&text)).await, 422).await;
    assert_eq!(
        p["errors"][0]["field"],
        "params.urdf.joints.panda_finger_joint1.limit"
    );
    let p = problem(app.post_json("/v1/hands", &franka("<robot")).await, 422).await;
    assert_eq!(p["errors"][0]["field"], "params.urdf");
    let mut missing = franka(&franka_file());
    missing["params"]["fingers"][1]["tip_link"] = json!("panda_thumb");
    let p = problem(app.post_json("/v1/hands", &missing).await, 422).await;
    assert_eq!(p["errors"][0]["field"], "params.fingers[1].tip_link");
    assert_eq!(app.rows().await, before);
}

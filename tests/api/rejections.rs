//! Every rejection of every writing route: its status, its problem+json body, the field it
//! names, and not one row written (counted in the database file itself).

use super::helpers::{TestApp, problem, spawn_with, temp_database};
use super::planning::{scripted_batch, unseen};
use grasp_synth::config::Settings;
use serde_json::{Value, json};

/// A request body: JSON, or raw text with a content type.
enum Body {
    Json(Value),
    Raw(String, &'static str),
    None,
}

struct Case {
    method: &'static str,
    path: &'static str,
    body: Body,
    status: u16,
    code: &'static str,
    /// The field `errors[0]` must name, when the case has one.
    field: Option<&'static str>,
}

fn case(
    method: &'static str,
    path: &'static str,
    body: Body,
    status: u16,
    code: &'static str,
    field: Option<&'static str>,
) -> Case {
    Case {
        method,
        path,
        body,
        status,
        code,
        field,
    }
}

fn raw(text: &str) -> Body {
    Body::Raw(text.to_string(), "application/json")
}

fn circle(points: usize, radius: f64) -> Vec<[f64; 2]> {
    (0..points)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / points as f64;
            [radius * a.cos(), radius * a.sin()]
        })
        .collect()
}

const BODY_LIMIT: usize = 64 * 1024;
const MAX_POINTS: usize = 500;

/// The table: one row per rejection (kept one line each, hence no rustfmt).
#[rustfmt::skip]
fn cases() -> Vec<Case> {
    use Body::Json;
    let square = json!([[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]]);
    let example = json!({"object": {"contour": square}, "contacts": [0, 2]});
    // 6,000 points: over the body limit. 600 points rounded to 0.1 mm: under it, over the
    // point limit.
    let huge = json!({"object": {"contour": circle(6000, 0.03)}, "contacts": [0, 3000]});
    let many: Vec<[f64; 2]> = circle(MAX_POINTS + 100, 0.03)
        .iter()
        .map(|p| [(p[0] * 1e4).round() / 1e4, (p[1] * 1e4).round() / 1e4])
        .collect();
    let nan_example = r#"{"object": {"contour": [[NaN, 0], [1, 0], [1, 1]]}, "contacts": [0, 1]}"#;
    let inf_example = r#"{"object": {"contour": [[0, 0], [1, 1e999], [1, 1]]}, "contacts": [0, 1]}"#;
    // A 12-point cloud (a cube's corners and two face centres) for the 3D rejections.
    let cloud: Vec<[f64; 3]> = (0..8)
        .map(|k| [0.02 * f64::from(k & 1), 0.02 * f64::from((k >> 1) & 1), 0.02 * f64::from(k >> 2)])
        .chain([[0.01, 0.01, 0.0], [0.01, 0.01, 0.02], [0.0, 0.01, 0.01], [0.02, 0.01, 0.01]])
        .collect();
    let mut far_cloud = cloud.clone();
    far_cloud[3][1] = 2e6;
    let ex = "/v1/hands/jaw/examples";
    let batch = "/v1/hands/jaw/examples:batch";
    let train = "/v1/hands/jaw/train";
    let plan = "/v1/hands/jaw/grasps";
    let invalid = "validation_failed";
    let malformed = "malformed_json";
    vec![
        // Hands.
        case("POST", "/v1/hands", raw(r#"{"name": "#), 400, malformed, None),
        case("POST", "/v1/hands", Json(json!({"name": 7, "plugin": "parallel_jaw"})), 422, invalid, Some("name")),
        case("POST", "/v1/hands", Json(json!({"name": "h", "plugin": "vacuum"})), 422, invalid, Some("plugin")),
        case("POST", "/v1/hands", Json(json!({"name": "h", "plugin": "parallel_jaw", "params": {"max_aperture": -1.0}})), 422, invalid, Some("params.max_aperture")),
        case("POST", "/v1/hands", Json(json!({"name": "h", "plugin": "parallel_jaw", "params": {"max_aperture": 0.05, "grip": 1}})), 422, invalid, None),
        case("POST", "/v1/hands", Json(json!({"name": "jaw", "plugin": "parallel_jaw", "params": {"max_aperture": 0.05}})), 409, "conflict", None),
        case("POST", "/v1/hands", Body::Raw("{}".into(), "text/plain"), 415, "unsupported_media_type", None),
        case("POST", "/v1/hands", Json(json!({"name": "x".repeat(BODY_LIMIT), "plugin": "parallel_jaw"})), 413, "body_too_large", None),
        case("DELETE", "/v1/hands/ghost", Body::None, 404, "not_found", None),
        case("POST", "/v1/hands", Json(json!({"name": ".", "plugin": "parallel_jaw"})), 422, invalid, Some("name")),
        case("POST", "/v1/hands", Json(json!({"name": "..", "plugin": "parallel_jaw"})), 422, invalid, Some("name")),
        case("PUT", "/v1/hands", Json(json!({})), 405, "method_not_allowed", None),
        case("DELETE", "/v1/plugins", Body::None, 405, "method_not_allowed", None),
        // Path and query parameters that do not parse: 400, naming the parameter.
        case("GET", "/v1/hands/jaw/examples/9223372036854775808", Body::None, 400, "invalid_parameter", Some("id")),
        case("DELETE", "/v1/hands/jaw/examples/abc", Body::None, 400, "invalid_parameter", Some("id")),
        case("GET", "/v1/hands/jaw/models/abc", Body::None, 400, "invalid_parameter", Some("version")),
        case("GET", "/v1/hands/jaw/examples?limit=9223372036854775808", Body::None, 400, "invalid_parameter", Some("limit")),
        case("GET", "/v1/hands/jaw/examples?after=1.5", Body::None, 400, "invalid_parameter", Some("after")),
        case("GET", "/v1/hands/jaw/examples?limit=0", Body::None, 422, invalid, Some("limit")),
        case("GET", "/v1/hands/%FF", Body::None, 400, "invalid_parameter", Some("name")),
        // Examples.
        case("POST", ex, raw(r#"{"object": {"contour": [[0, 0], [1, 0]"#), 400, malformed, Some("object.contour")),
        case("POST", ex, raw(nan_example), 400, malformed, Some("object.contour[0][0]")),
        case("POST", ex, raw(inf_example), 400, malformed, Some("object.contour[1][1]")),
        case("POST", ex, Json(json!({"object": {"contour": "square"}, "contacts": [0, 2]})), 422, invalid, Some("object.contour")),
        case("POST", ex, Json(json!({"object": {"contour": square}, "contacts": ["a", 2]})), 422, invalid, Some("contacts[0]")),
        case("POST", ex, Json(json!({"object": {"contour": square}, "contacts": [0, 9]})), 422, invalid, Some("contacts[1]")),
        case("POST", ex, Json(json!({"object": {"contour": [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]}, "contacts": [0, 2]})), 422, invalid, Some("object.contour[0]")),
        case("POST", ex, Json(json!({"object": {"contour": many}, "contacts": [0, 300]})), 422, invalid, Some("object.contour")),
        case("POST", ex, Json(huge.clone()), 413, "body_too_large", None),
        case("POST", "/v1/hands/ghost/examples", Json(example.clone()), 404, "not_found", None),
        // Clouds: the jaw is a 2D hand; and what is wrong with a cloud whatever the hand.
        case("POST", ex, Json(json!({"object": {"points": cloud}, "contacts": [8, 9]})), 422, invalid, Some("object.points")),
        case("POST", ex, Json(json!({"object": {"contour": square, "points": cloud}, "contacts": [0, 2]})), 422, invalid, Some("object.points")),
        case("POST", ex, Json(json!({"object": {"name": "nothing"}, "contacts": [0, 2]})), 422, invalid, Some("object.contour")),
        case("POST", ex, Json(json!({"object": {"contour": square, "normals": [[0.0, 0.0, 1.0]]}, "contacts": [0, 2]})), 422, invalid, Some("object.normals")),
        case("POST", ex, Json(json!({"object": {"contour": square, "center_of_mass": [0.0, 0.0, 0.0]}, "contacts": [0, 2]})), 422, invalid, Some("object.center_of_mass")),
        case("POST", plan, Json(json!({"object": {"points": cloud}})), 422, invalid, Some("object.points")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": far_cloud}, "contacts": [8, 9]})), 422, invalid, Some("object.points[3][1]")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": cloud, "normals": [[0.0, 0.0, 1.0]]}, "contacts": [8, 9]})), 422, invalid, Some("object.normals")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": &cloud[..6]}, "contacts": [0, 1]})), 422, invalid, Some("object.points")),
        case("POST", "/v1/hands/jaw3d/examples", Json(example.clone()), 422, invalid, Some("object.contour")),
        // Supports and keep-out boxes: 3D only, and sound.
        case("POST", ex, Json(json!({"object": {"contour": square, "support": "detect"}, "contacts": [0, 2]})), 422, invalid, Some("object.support")),
        case("POST", ex, Json(json!({"object": {"contour": square, "keep_out": [[[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]]}, "contacts": [0, 2]})), 422, invalid, Some("object.keep_out")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": cloud, "support": {"plane": [0.0, 0.0, 0.0, 1.0]}}, "contacts": [8, 9]})), 422, invalid, Some("object.support.plane")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": cloud, "support": {"plane": [0.0, 0.0, 1.0, 2.0e6]}}, "contacts": [8, 9]})), 422, invalid, Some("object.support.plane[3]")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": cloud, "keep_out": [[[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]]}, "contacts": [8, 9]})), 422, invalid, Some("object.keep_out[0]")),
        case("POST", "/v1/hands/jaw3d/examples", Json(json!({"object": {"points": cloud, "support": "floor"}, "contacts": [8, 9]})), 422, invalid, Some("object.support")),
        case("DELETE", "/v1/hands/jaw/examples/999999", Body::None, 404, "not_found", None),
        // Batches: all or none.
        case("POST", batch, raw(r#"[{"object": "#), 400, malformed, None),
        case("POST", batch, Body::Raw(format!("{example}\n{nan_example}\n"), "application/x-ndjson"), 400, malformed, Some("[1].object.contour[0][0]")),
        case("POST", batch, Json(json!([example, {"object": {"contour": square}, "contacts": [7, 0]}])), 422, invalid, Some("[1].contacts[0]")),
        case("POST", batch, Json(json!([example, {"object": {"contour": square}, "contacts": "0,2"}])), 422, invalid, Some("[1].contacts")),
        case("POST", batch, Json(json!([])), 422, invalid, Some("body")),
        case("POST", batch, Json(json!([huge, huge])), 413, "body_too_large", None),
        case("POST", "/v1/hands/ghost/examples:batch", Json(json!([example])), 404, "not_found", None),
        // Training.
        case("POST", train, raw(r#"{"task": "#), 400, malformed, None),
        case("POST", train, Json(json!({"task": 5})), 422, invalid, Some("task")),
        case("POST", train, Json(json!({"task": "no spaces"})), 422, invalid, Some("task")),
        case("POST", train, Json(json!({"task": "pour"})), 422, "too_few_examples", Some("task")),
        case("POST", "/v1/hands/ghost/train", Json(json!({})), 404, "not_found", None),
        // Planning writes nothing, and its rejections do not either.
        case("POST", plan, raw(r#"{"object": {"contour": [[0, 0], [1, 0], [1, 1]]"#), 400, malformed, None),
        case("POST", plan, raw(r#"{"object": {"contour": [[NaN, 0], [1, 0], [1, 1]]}}"#), 400, malformed, Some("object.contour[0][0]")),
        case("POST", plan, Json(json!({"object": {"contour": square}, "top_k": 0})), 422, invalid, Some("top_k")),
        case("POST", plan, Json(json!({"object": {"contour": square}, "top_k": "one"})), 422, invalid, Some("top_k")),
        case("POST", plan, Json(json!({"object": {"contour": square}, "mu": -1.0})), 422, invalid, Some("mu")),
        case("POST", plan, Json(json!({"object": {"contour": square}, "deadline_ms": 0})), 422, invalid, Some("deadline_ms")),
        case("POST", plan, Json(json!({"object": {"contour": square}, "joint_weights": {"opening": -1.0}})), 422, invalid, Some("joint_weights")),
        case("POST", plan, Json(json!({"object": {"contour": many}})), 422, invalid, Some("object.contour")),
        case("POST", plan, Json(json!({"object": huge["object"]})), 413, "body_too_large", None),
        case("POST", plan, Json(json!({"object": {"contour": square}, "task": "pour"})), 409, "no_model", None),
        case("POST", "/v1/hands/ghost/grasps", Json(json!({"object": {"contour": square}})), 404, "not_found", None),
    ]
}

async fn send(app: &TestApp, c: &Case) -> reqwest::Response {
    let method = reqwest::Method::from_bytes(c.method.as_bytes()).unwrap();
    let request = app.client.request(method, app.url(c.path));
    let request = match &c.body {
        Body::Json(v) => request.json(v),
        Body::Raw(text, content_type) => request
            .header("content-type", *content_type)
            .body(text.clone()),
        Body::None => request,
    };
    request.send().await.expect("request sent")
}

#[tokio::test]
async fn every_rejection_names_its_field_and_writes_nothing() {
    // One database, two servers: `writer` sets the scene, then `strict` (small limits) starts
    // on the same file and loads the trained model.
    let database = temp_database();
    let writer = spawn_with(Settings::for_tests(database.clone())).await;
    writer.register_jaw().await;
    let r = writer
        .post_json(
            "/v1/hands",
            &json!({"name": "jaw3d", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08, "dims": "3d"}}),
        )
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let r = writer
        .post_json("/v1/hands/jaw/examples:batch", &scripted_batch(6))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let r = writer.post_json("/v1/hands/jaw/train", &json!({})).await;
    assert_eq!(r.status().as_u16(), 201);
    let mut settings = Settings::for_tests(database);
    settings.body_limit = BODY_LIMIT;
    settings.max_points = MAX_POINTS;
    let strict = spawn_with(settings).await;
    let before = strict.rows().await;
    assert_eq!(before, [2, 6, 1]);
    let planned: Value = writer
        .post_json("/v1/hands/jaw/grasps", &unseen())
        .await
        .json()
        .await
        .unwrap();

    for c in cases() {
        let label = format!("{} {} → {}", c.method, c.path, c.status);
        let r = send(&strict, &c).await;
        assert_eq!(r.status().as_u16(), c.status, "{label}");
        let p = problem(r, c.status).await;
        assert_eq!(p["code"], c.code, "{label}: {p}");
        if let Some(field) = c.field {
            assert_eq!(p["errors"][0]["field"], field, "{label}: {p}");
            assert!(
                p["errors"][0]["reason"]
                    .as_str()
                    .is_some_and(|r| !r.is_empty()),
                "{label}: {p}"
            );
        }
        assert_eq!(strict.rows().await, before, "{label} wrote rows");
    }

    // The model in use is untouched: the same plan as before the rejections.
    let again: Value = strict
        .post_json("/v1/hands/jaw/grasps", &unseen())
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(again["grasps"], planned["grasps"]);
    assert_eq!(again["model_version"], 1);
}

/// NaN and infinity cannot be written in JSON; the rejection says so and names the number.
#[tokio::test]
async fn a_non_finite_coordinate_is_explained() {
    let app = super::examples::with_hand().await;
    let r = app
        .post_raw(
            "/v1/hands/jaw/examples",
            r#"{"object": {"contour": [[0, 0], [Infinity, 0], [1, 1]]}, "contacts": [0, 1]}"#,
        )
        .await;
    let p = problem(r, 400).await;
    assert_eq!(p["errors"][0]["field"], "object.contour[1][0]");
    assert!(
        p["errors"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("not JSON numbers"),
        "{p}"
    );
    let r = app
        .post_raw(
            "/v1/hands/jaw/examples",
            r#"{"object": {"contour": [[0, 0], [1e400, 0], [1, 1]]}, "contacts": [0, 1]}"#,
        )
        .await;
    let p = problem(r, 400).await;
    assert!(
        p["errors"][0]["reason"]
            .as_str()
            .unwrap()
            .starts_with("not a finite number"),
        "{p}"
    );
}

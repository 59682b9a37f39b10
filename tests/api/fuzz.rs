//! Hostile input at the URDF and JSON entry points, as a fuzzer would send it: nesting
//! thousands deep, numbers past f64, long strings, bytes that are not UTF-8. The server never
//! answers 5xx, every refusal is problem+json, and it still answers afterwards.

use super::helpers::{TestApp, spawn_app};
use proptest::prelude::*;
use std::sync::OnceLock;

fn runtime() -> &'static tokio::runtime::Runtime {
    static RUNTIME: OnceLock<tokio::runtime::Runtime> = OnceLock::new();
    RUNTIME.get_or_init(|| {
        tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .expect("a runtime")
    })
}

/// One server for every case, with a 2D and a 3D jaw registered.
fn app() -> &'static TestApp {
    static APP: OnceLock<TestApp> = OnceLock::new();
    APP.get_or_init(|| {
        runtime().block_on(async {
            let app = spawn_app().await;
            app.register_jaw().await;
            let jaw3d = serde_json::json!({"name": "jaw3d", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08, "dims": "3d"}});
            assert_eq!(app.post_json("/v1/hands", &jaw3d).await.status().as_u16(), 201);
            app
        })
    })
}

/// Text a hostile client puts where a value goes (not always JSON).
fn hostile_value() -> impl Strategy<Value = String> {
    prop_oneof![
        (1usize..4000).prop_map(|d| format!("{}{}", "[".repeat(d), "]".repeat(d))),
        (1usize..4000).prop_map(|d| format!("{}0{}", "{\"a\":".repeat(d), "}".repeat(d))),
        (1usize..4000).prop_map(|d| "[".repeat(d)),
        "-?[0-9]{300,400}(\\.[0-9]{1,50})?(e[+-]?[0-9]{1,6})?",
        "[0-9]{1,3}e[0-9]{3,9}",
        (1usize..200_000).prop_map(|n| format!("\"{}\"", "x".repeat(n))),
        "\"(\\\\u[dD][89abAB][0-9a-fA-F]{2}){1,20}\"",
        "[\\[\\]{}:,\"0-9.eE+\\- ]{0,400}",
    ]
}

/// A URDF description a hostile client registers.
fn hostile_urdf() -> impl Strategy<Value = String> {
    prop_oneof![
        (1usize..20_000).prop_map(|d| format!(
            "<robot name=\"r\">{}{}</robot>",
            "<link>".repeat(d),
            "</link>".repeat(d)
        )),
        (1usize..40).prop_map(|d| format!(
            "<robot name=\"r\"><link name=\"palm\"/>{}{}</robot>",
            "<a>".repeat(d),
            "</a>".repeat(d)
        )),
        "[0-9]{300,400}".prop_map(|n| format!(
            "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"{n} 0 0\"/><limit lower=\"-{n}\" upper=\"1e400\" effort=\"1\" velocity=\"1\"/></joint></robot>"
        )),
        (1usize..100_000).prop_map(|n| format!("<robot name=\"{}\"/>", "r".repeat(n))),
        (1usize..2000).prop_map(|n| format!(
            "<!DOCTYPE r [<!ENTITY a \"{}\">]><robot name=\"r\">{}</robot>",
            "a".repeat(100),
            "&a;".repeat(n)
        )),
        "\\PC{0,2000}",
        proptest::collection::vec(any::<u8>(), 0..2000)
            .prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
    ]
}

/// Where a hostile value goes: a route, a body with `{}` standing for the value.
const SLOTS: [(&str, &str); 8] = [
    (
        "/v1/hands",
        "{\"name\": \"fuzz\", \"plugin\": \"parallel_jaw\", \"params\": {}}",
    ),
    ("/v1/hands", "{\"name\": {}, \"plugin\": \"parallel_jaw\"}"),
    (
        "/v1/hands/jaw/examples",
        "{\"object\": {\"contour\": {}}, \"contacts\": [0, 1]}",
    ),
    (
        "/v1/hands/jaw3d/examples",
        "{\"object\": {\"points\": {}}, \"contacts\": [0, 1]}",
    ),
    (
        "/v1/hands/jaw/examples",
        "{\"object\": {\"contour\": [[0,0],[1,0],[1,1]]}, \"contacts\": {}}",
    ),
    ("/v1/hands/jaw/examples:batch", "[{}]"),
    (
        "/v1/hands/jaw/grasps",
        "{\"object\": {\"contour\": [[0,0],[1,0],[1,1]]}, \"top_k\": {}}",
    ),
    (
        "/v1/hands/jaw3d/grasps",
        "{\"object\": {\"points\": {}, \"center_of_mass\": {}}}",
    ),
];

async fn check(app: &TestApp, path: &str, body: Vec<u8>) -> Result<(), TestCaseError> {
    let r = app
        .client
        .post(app.url(path))
        .header("content-type", "application/json")
        .body(body)
        .send()
        .await
        .map_err(|e| TestCaseError::fail(format!("{path}: no answer: {e}")))?;
    let status = r.status().as_u16();
    let content_type = r
        .headers()
        .get("content-type")
        .and_then(|v| v.to_str().ok())
        .unwrap_or_default()
        .to_string();
    prop_assert!(status < 500, "{path} → {status}");
    if status >= 400 {
        prop_assert_eq!(
            content_type,
            "application/problem+json",
            "{} → {}",
            path,
            status
        );
    }
    let alive = app.get("/healthz").await.status().as_u16();
    prop_assert_eq!(alive, 200);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn hostile_json_is_refused_never_fatal(slot in 0..SLOTS.len(), value in hostile_value()) {
        let (path, template) = SLOTS[slot];
        let body = template.replacen("{}", &value, 1).replace("{}", "0");
        runtime().block_on(check(app(), path, body.into_bytes()))?;
    }

    #[test]
    fn hostile_urdf_is_refused_never_fatal(urdf in hostile_urdf()) {
        let fingers = serde_json::json!([
            {"tip_link": "a", "contact": [0.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]},
            {"tip_link": "b", "contact": [0.0, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]},
        ]);
        let body = serde_json::json!({"name": "fuzz-urdf", "plugin": "urdf", "params": {"urdf": urdf, "palm_link": "palm", "fingers": fingers}});
        runtime().block_on(check(app(), "/v1/hands", serde_json::to_vec(&body).unwrap()))?;
    }

    #[test]
    fn bytes_that_are_not_utf8_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..4000), slot in 0..SLOTS.len()) {
        runtime().block_on(check(app(), SLOTS[slot].0, bytes))?;
    }
}

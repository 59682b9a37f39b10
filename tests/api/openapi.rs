//! The OpenAPI document: committed, served, and true to the routes and bodies.

use super::helpers::spawn_app;
use super::planning::{scripted_batch, unseen};
use serde_json::{Value, json};

const COMMITTED: &str = include_str!("../../openapi/openapi.json");

#[test]
fn the_committed_document_is_what_the_code_generates() {
    let generated = grasp_synth::api::openapi_json();
    assert!(
        generated == COMMITTED,
        "openapi/openapi.json is stale: run `cargo run -- openapi > openapi/openapi.json` and commit it"
    );
    let doc: Value = serde_json::from_str(&generated).unwrap();
    assert_eq!(doc["openapi"], "3.1.0");
}

#[tokio::test]
async fn the_server_serves_the_committed_document() {
    let app = spawn_app().await;
    let r = app.get("/openapi.json").await;
    assert_eq!(r.status().as_u16(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    assert_eq!(r.text().await.unwrap(), COMMITTED);
}

/// Every documented operation reaches a handler: none falls through to the "no such route"
/// fallback, and none is refused for its method.
#[tokio::test]
async fn every_documented_operation_is_routed() {
    let app = spawn_app().await;
    let doc: Value = serde_json::from_str(COMMITTED).unwrap();
    let paths = doc["paths"].as_object().unwrap();
    assert!(paths.len() >= 12, "{} paths", paths.len());
    for (path, item) in paths {
        let concrete = path
            .replace("{name}", "nobody")
            .replace("{id}", "1")
            .replace("{version}", "1");
        for method in item.as_object().unwrap().keys() {
            let m = reqwest::Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
            let r = app
                .client
                .request(m, app.url(&concrete))
                .header("content-type", "application/json")
                .body("{}")
                .send()
                .await
                .unwrap();
            let status = r.status().as_u16();
            assert_ne!(status, 405, "{method} {path}");
            let body = r.text().await.unwrap();
            assert!(
                !body.contains("no such route"),
                "{method} {path} is documented but not routed"
            );
        }
    }
}

/// Resolves `$ref`s to `#/components/schemas/…`.
fn resolve<'a>(doc: &'a Value, schema: &'a Value) -> &'a Value {
    match schema["$ref"].as_str() {
        Some(r) => {
            let name = r.trim_start_matches("#/components/schemas/");
            resolve(doc, &doc["components"]["schemas"][name])
        }
        None => schema,
    }
}

/// Checks `value` against `schema` as far as this API uses JSON Schema: types, required
/// properties, no undocumented properties, array items, `allOf`, `oneOf` / `anyOf`. Returns the paths that
/// disagree. `strict`: properties the schema does not name are errors (off only for the parts
/// of an `allOf`, which each name some of them).
fn conforms(
    doc: &Value,
    schema: &Value,
    value: &Value,
    at: &str,
    errors: &mut Vec<String>,
    strict: bool,
) {
    let schema = resolve(doc, schema);
    if let Some(parts) = schema["allOf"].as_array() {
        // Flattened structs: each part documents some of the properties.
        let mut known = Vec::new();
        for part in parts {
            let part = resolve(doc, part);
            known.extend(
                part["properties"]
                    .as_object()
                    .into_iter()
                    .flat_map(|p| p.keys().cloned()),
            );
            conforms(doc, part, value, at, errors, false);
        }
        if let Some(obj) = value.as_object() {
            for key in obj.keys().filter(|k| !known.contains(k)) {
                errors.push(format!("{at}.{key}: undocumented property"));
            }
        }
        return;
    }
    let alternatives = schema["oneOf"]
        .as_array()
        .or_else(|| schema["anyOf"].as_array());
    if let Some(alternatives) = alternatives {
        // `Option<T>` and enums with data: the value must conform to one alternative.
        let mut reasons = Vec::new();
        for alternative in alternatives {
            let mut errs = Vec::new();
            conforms(doc, alternative, value, at, &mut errs, strict);
            if errs.is_empty() {
                return;
            }
            reasons.extend(errs);
        }
        errors.push(format!(
            "{at}: conforms to none of the {} alternatives ({})",
            alternatives.len(),
            reasons.join("; ")
        ));
        return;
    }
    let types: Vec<&str> = match &schema["type"] {
        Value::String(t) => vec![t.as_str()],
        Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
        _ => return, // any value
    };
    let actual = match value {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_i64() || n.is_u64() => "integer",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    };
    let ok = types.contains(&actual) || (actual == "integer" && types.contains(&"number"));
    if !ok {
        errors.push(format!("{at}: {actual}, documented as {types:?}"));
        return;
    }
    match value {
        Value::Object(obj) => {
            if let Some(props) = schema["properties"].as_object() {
                if strict {
                    for key in obj.keys().filter(|k| !props.contains_key(*k)) {
                        errors.push(format!("{at}.{key}: undocumented property"));
                    }
                }
                for (key, sub) in props {
                    if let Some(v) = obj.get(key) {
                        conforms(doc, sub, v, &format!("{at}.{key}"), errors, true);
                    }
                }
            }
            for key in schema["required"].as_array().into_iter().flatten() {
                let key = key.as_str().unwrap_or_default();
                if !obj.contains_key(key) {
                    errors.push(format!("{at}.{key}: required but absent"));
                }
            }
        }
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                conforms(
                    doc,
                    &schema["items"],
                    item,
                    &format!("{at}[{i}]"),
                    errors,
                    true,
                );
            }
        }
        _ => {}
    }
}

fn response_schema<'a>(doc: &'a Value, path: &str, method: &str, status: u16) -> &'a Value {
    let response = &doc["paths"][path][method]["responses"][status.to_string()];
    let content = response["content"].as_object().expect("documented content");
    &content.values().next().unwrap()["schema"]
}

async fn check(doc: &Value, r: reqwest::Response, path: &str, method: &str, status: u16) -> Value {
    assert_eq!(r.status().as_u16(), status, "{method} {path}");
    let body: Value = r.json().await.unwrap();
    let mut errors = Vec::new();
    let schema = response_schema(doc, path, method, status);
    conforms(doc, schema, &body, "$", &mut errors, true);
    assert!(
        errors.is_empty(),
        "{method} {path} {status}: {errors:#?}\n{body}"
    );
    body
}

/// Real answers of every route with a body, and some errors, match their documented schemas.
#[tokio::test]
async fn real_bodies_match_the_documented_schemas() {
    let doc: Value = serde_json::from_str(COMMITTED).unwrap();
    let app = spawn_app().await;
    let hand = json!({"name": "jaw", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08}});
    let r = app.post_json("/v1/hands", &hand).await;
    check(&doc, r, "/v1/hands", "post", 201).await;
    check(
        &doc,
        app.get("/v1/plugins").await,
        "/v1/plugins",
        "get",
        200,
    )
    .await;
    check(&doc, app.get("/v1/hands").await, "/v1/hands", "get", 200).await;
    check(
        &doc,
        app.get("/v1/hands/jaw").await,
        "/v1/hands/{name}",
        "get",
        200,
    )
    .await;
    let r = app.post_json("/v1/hands", &hand).await;
    check(&doc, r, "/v1/hands", "post", 409).await;
    let bad = json!({"name": "j2", "plugin": "parallel_jaw", "params": {"max_aperture": -1.0}});
    check(
        &doc,
        app.post_json("/v1/hands", &bad).await,
        "/v1/hands",
        "post",
        422,
    )
    .await;

    let batch = scripted_batch(12);
    let r = app.post_json("/v1/hands/jaw/examples:batch", &batch).await;
    check(&doc, r, "/v1/hands/{name}/examples:batch", "post", 201).await;
    let one = json!({"object": batch[0]["object"], "contacts": batch[0]["contacts"],
                     "joints": {"aperture": 0.05}, "operator": "alice", "task": "default"});
    let r = app.post_json("/v1/hands/jaw/examples", &one).await;
    let stored = check(&doc, r, "/v1/hands/{name}/examples", "post", 201).await;
    let r = app.get("/v1/hands/jaw/examples?limit=5").await;
    check(&doc, r, "/v1/hands/{name}/examples", "get", 200).await;
    let r = app
        .get(&format!("/v1/hands/jaw/examples/{}", stored["id"]))
        .await;
    check(&doc, r, "/v1/hands/{name}/examples/{id}", "get", 200).await;

    let r = app.post_json("/v1/hands/jaw/grasps", &unseen()).await;
    check(&doc, r, "/v1/hands/{name}/grasps", "post", 409).await;
    let r = app.post_json("/v1/hands/jaw/train", &json!({})).await;
    check(&doc, r, "/v1/hands/{name}/train", "post", 201).await;
    check(
        &doc,
        app.get("/v1/hands/jaw/models").await,
        "/v1/hands/{name}/models",
        "get",
        200,
    )
    .await;
    let r = app.get("/v1/hands/jaw/models/1").await;
    check(&doc, r, "/v1/hands/{name}/models/{version}", "get", 200).await;
    let r = app.post_json("/v1/hands/jaw/grasps", &unseen()).await;
    let plan = check(&doc, r, "/v1/hands/{name}/grasps", "post", 200).await;
    assert!(!plan["grasps"].as_array().unwrap().is_empty(), "{plan}");
}

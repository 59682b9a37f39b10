//! Regressions of the defects found by trying the service from outside, as a client and an
//! attacker would: a request that killed the process, ids handed out twice (and a deleted
//! hand's model served to a new one), 500s on races, work that went on after a timeout,
//! pages of unbounded size, connections whose headers never end, a broken stored model
//! reported as the client's fault.

use super::helpers::{ChildServer, TestApp, problem, spawn_app, spawn_with, temp_database};
use super::planning::{scripted_batch, unseen};
use grasp_synth::config::Settings;
use serde_json::{Value, json};
use std::sync::Arc;
use std::time::Duration;

fn jaw() -> Value {
    json!({"name": "jaw", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08}})
}

/// The ids of a table's rows, read from the database file itself.
async fn ids(app: &TestApp, table: &str) -> Vec<i64> {
    let pool = grasp_synth::storage::connect(&app.database)
        .await
        .expect("the test database opens");
    let sql = match table {
        "hands" => "SELECT id FROM hands ORDER BY id",
        "examples" => "SELECT id FROM examples ORDER BY id",
        _ => "SELECT id FROM models ORDER BY id",
    };
    let ids = sqlx::query_scalar(sql).fetch_all(&pool).await.unwrap();
    pool.close().await;
    ids
}

/// Stores, through a server on `database`, the jaw with `examples` scripted examples, and
/// trains it if asked.
async fn stored_jaw(database: &std::path::Path, examples: usize, train: bool) {
    stored_jaw_times(database, examples, 1, train).await;
}

/// [`stored_jaw`] with the same batch stored `times` times over.
async fn stored_jaw_times(database: &std::path::Path, examples: usize, times: usize, train: bool) {
    let app = spawn_with(Settings::for_tests(database.to_path_buf())).await;
    app.register_jaw().await;
    let batch = scripted_batch(examples);
    for _ in 0..times {
        let r = app.post_json("/v1/hands/jaw/examples:batch", &batch).await;
        assert_eq!(r.status().as_u16(), 201);
    }
    if train {
        assert_eq!(
            status(app.post_json("/v1/hands/jaw/train", &json!({})).await).await,
            201
        );
    }
}

async fn status(r: reqwest::Response) -> u16 {
    r.status().as_u16()
}

#[tokio::test]
async fn a_urdf_nested_thousands_deep_is_refused_and_the_process_lives_on() {
    let mut server = ChildServer::start(&[]).await;
    let depth = 5_000;
    let urdf = format!(
        "<robot name=\"r\">{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    let body = json!({"name": "deep", "plugin": "urdf", "params": {"urdf": urdf, "palm_link": "palm", "fingers": [{"tip_link": "a", "contact": [0.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]}, {"tip_link": "b", "contact": [0.0, 0.0, 0.0], "normal": [-1.0, 0.0, 0.0]}]}});
    let r = server
        .client
        .post(server.url("/v1/hands"))
        .json(&body)
        .send()
        .await
        .expect("the server answers the request instead of dying");
    let p = problem(r, 422).await;
    assert_eq!(p["errors"][0]["field"], "params.urdf", "{p}");
    assert!(
        p["errors"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("nest more than"),
        "{p}"
    );
    let health = server
        .client
        .get(server.url("/healthz"))
        .send()
        .await
        .expect("the server still answers");
    assert_eq!(health.status().as_u16(), 200);
    assert!(server.alive());
}

#[tokio::test]
async fn ids_of_deleted_hands_and_examples_are_never_handed_out_again() {
    let app = spawn_app().await;
    app.register_jaw().await;
    let first = ids(&app, "hands").await;
    assert_eq!(status(app.delete("/v1/hands/jaw").await).await, 204);
    app.register_jaw().await;
    let second = ids(&app, "hands").await;
    assert!(
        second[0] > first[0],
        "hand id reused: {first:?} then {second:?}"
    );

    let example = json!({"object": {"contour": [[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]]}, "contacts": [0, 2]});
    let post = || async {
        let r: Value = app
            .post_json("/v1/hands/jaw/examples", &example)
            .await
            .json()
            .await
            .unwrap();
        r["id"].as_i64().unwrap()
    };
    let posted = [post().await, post().await];
    let newest = posted[1];
    assert_eq!(
        status(
            app.delete(&format!("/v1/hands/jaw/examples/{newest}"))
                .await
        )
        .await,
        204
    );
    let again = post().await;
    assert!(again > newest, "example id {newest} handed out again");
    // A cursor past the deleted example does not see the new one as the old.
    let page: Value = app
        .get(&format!("/v1/hands/jaw/examples?after={}", posted[0]))
        .await
        .json()
        .await
        .unwrap();
    let after: Vec<i64> = page["examples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_i64().unwrap())
        .collect();
    assert_eq!(after, vec![again]);
}

/// Rounds of: train a hand, delete it while the training runs, register a hand of the same
/// name. The new hand never has the old one's model, and no request gets a 5xx.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_hand_deleted_while_it_trains_leaves_nothing_to_its_successor() {
    let app = Arc::new(spawn_app().await);
    let batch = scripted_batch(24);
    for round in 0..10u64 {
        assert_eq!(status(app.post_json("/v1/hands", &jaw()).await).await, 201);
        let r = app.post_json("/v1/hands/jaw/examples:batch", &batch).await;
        assert_eq!(status(r).await, 201);
        let trainer = {
            let app = app.clone();
            tokio::spawn(async move {
                status(app.post_json("/v1/hands/jaw/train", &json!({})).await).await
            })
        };
        tokio::time::sleep(Duration::from_millis(10 * round)).await;
        assert_eq!(status(app.delete("/v1/hands/jaw").await).await, 204);
        assert_eq!(status(app.post_json("/v1/hands", &jaw()).await).await, 201);
        let trained = trainer.await.unwrap();
        // 201: trained the old hand before the delete; 404: deleted under it; 422: it came
        // late and found the new hand, which has no example.
        assert!(
            matches!(trained, 201 | 404 | 422),
            "round {round}: train → {trained}"
        );
        let models: Value = app.get("/v1/hands/jaw/models").await.json().await.unwrap();
        assert_eq!(
            models,
            json!([]),
            "round {round}: the new hand has the old one's models"
        );
        let p = problem(app.post_json("/v1/hands/jaw/grasps", &unseen()).await, 409).await;
        assert_eq!(p["code"], "no_model", "round {round}");
        assert_eq!(status(app.delete("/v1/hands/jaw").await).await, 204);
    }
    assert_eq!(app.rows().await, [0, 0, 0]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn writes_racing_a_delete_of_their_hand_get_404_and_leave_no_row() {
    let app = Arc::new(spawn_app().await);
    let example = json!({"object": {"contour": [[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]]}, "contacts": [0, 2]});
    let batch = scripted_batch(6);
    let mut statuses = Vec::new();
    for round in 0..5u64 {
        assert_eq!(status(app.post_json("/v1/hands", &jaw()).await).await, 201);
        let r = app.post_json("/v1/hands/jaw/examples:batch", &batch).await;
        assert_eq!(status(r).await, 201);
        let mut tasks = Vec::new();
        for writer in 0..8 {
            let (app, example) = (app.clone(), example.clone());
            tasks.push(tokio::spawn(async move {
                let mut got = Vec::new();
                for _ in 0..10 {
                    let path = if writer == 0 {
                        "/v1/hands/jaw/train"
                    } else {
                        "/v1/hands/jaw/examples"
                    };
                    let body = if writer == 0 {
                        json!({})
                    } else {
                        example.clone()
                    };
                    got.push(status(app.post_json(path, &body).await).await);
                }
                got
            }));
        }
        tokio::time::sleep(Duration::from_millis(5 + 10 * round)).await;
        assert_eq!(status(app.delete("/v1/hands/jaw").await).await, 204);
        for t in tasks {
            statuses.extend(t.await.unwrap());
        }
        assert_eq!(
            app.rows().await,
            [0, 0, 0],
            "round {round}: rows left behind"
        );
    }
    let wrong: Vec<u16> = statuses
        .iter()
        .copied()
        .filter(|s| !matches!(s, 201 | 404))
        .collect();
    assert!(
        wrong.is_empty(),
        "statuses other than 201 and 404: {wrong:?}"
    );
    assert!(statuses.contains(&404), "no request raced the delete");
}

#[tokio::test]
async fn a_training_past_the_request_timeout_stops() {
    // The examples are stored by a server with the default timeout; a second one on the same
    // file answers 503 to a training after 0.4 s, and the training must stop then. 960
    // examples (120 stored eight times) train in about 1 s in the test build (480 took
    // 0.48 s), so the timeout falls inside the training with margin on both sides: reading
    // the examples must take less than it, the training more, on a loaded machine too.
    let database = temp_database();
    stored_jaw_times(&database, 120, 8, false).await;
    let server = ChildServer::start_on(&database, &["--request-timeout", "0.4"]).await;
    let r = server
        .client
        .post(server.url("/v1/hands/jaw/train"))
        .json(&json!({}))
        .send()
        .await
        .unwrap();
    let p = problem(r, 503).await;
    assert_eq!(p["code"], "unavailable");
    let mut stopped = false;
    for _ in 0..200 {
        if server
            .log()
            .iter()
            .any(|l| l.contains("training stopped: its request is gone"))
        {
            stopped = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(stopped, "no training stopped; log: {:#?}", server.log());
}

#[tokio::test]
async fn a_page_of_examples_has_a_byte_budget_and_its_cursor_says_so() {
    let mut settings = Settings::for_tests(temp_database());
    // Each scripted example is about 10 KB: two fit, the third does not.
    settings.page_bytes = 25_000;
    let app = spawn_with(settings).await;
    app.register_jaw().await;
    let r: Value = app
        .post_json("/v1/hands/jaw/examples:batch", &scripted_batch(6))
        .await
        .json()
        .await
        .unwrap();
    let all: Vec<i64> = serde_json::from_value(r["ids"].clone()).unwrap();
    let mut seen = Vec::new();
    let mut after = 0;
    let mut pages = 0;
    loop {
        let page: Value = app
            .get(&format!("/v1/hands/jaw/examples?limit=1000&after={after}"))
            .await
            .json()
            .await
            .unwrap();
        let got = page["examples"].as_array().unwrap();
        assert!(!got.is_empty() && got.len() < 6, "page of {}", got.len());
        seen.extend(got.iter().map(|e| e["id"].as_i64().unwrap()));
        pages += 1;
        match page["next_after"].as_i64() {
            Some(next) => {
                assert_eq!(Some(next), seen.last().copied());
                after = next;
            }
            None => break,
        }
    }
    assert_eq!(seen, all);
    assert!(pages >= 3, "{pages} pages");
    // An example larger than the budget still comes, alone.
    let mut settings = Settings::for_tests(app.database.clone());
    settings.page_bytes = 1;
    let tiny = spawn_with(settings).await;
    let page: Value = tiny
        .get("/v1/hands/jaw/examples")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(page["examples"].as_array().unwrap().len(), 1);
    assert_eq!(page["next_after"], all[0]);
}

#[tokio::test]
async fn a_client_whose_headers_never_end_is_disconnected() {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut settings = Settings::for_tests(temp_database());
    settings.header_read_timeout = 0.5;
    let app = spawn_with(settings).await;
    let address = app.address.trim_start_matches("http://").to_string();
    let mut socket = tokio::net::TcpStream::connect(&address).await.unwrap();
    socket
        .write_all(b"GET /healthz HTTP/1.1\r\nhost: x\r\n")
        .await
        .unwrap();
    let closed = tokio::time::timeout(Duration::from_secs(10), async {
        let mut buf = [0u8; 1024];
        loop {
            // One more header line now and then, never the blank line that ends them.
            if socket.write_all(b"x-slow: 1\r\n").await.is_err() {
                return;
            }
            let read = tokio::time::timeout(Duration::from_millis(200), socket.read(&mut buf));
            if let Ok(Ok(0) | Err(_)) = read.await {
                return;
            }
        }
    })
    .await;
    assert!(closed.is_ok(), "the connection is still open after 10 s");
}

/// A stored model the planner cannot use is the server's fault (500, logged), not the
/// request's; one of another bundle format is not loaded at all.
#[tokio::test]
async fn a_stored_model_that_does_not_fit_is_a_500_and_another_format_is_not_loaded() {
    let database = temp_database();
    stored_jaw(&database, 6, true).await;
    let edit = |sql: &'static str| {
        let database = database.clone();
        async move {
            let pool = grasp_synth::storage::connect(&database).await.unwrap();
            sqlx::query(sql).execute(&pool).await.unwrap();
            pool.close().await;
        }
    };
    // One feature scale fewer than the trees test.
    edit("UPDATE models SET bundle = json_remove(bundle, '$.features.scales[#-1]')").await;
    let restarted = spawn_with(Settings::for_tests(database.clone())).await;
    let p = problem(
        restarted.post_json("/v1/hands/jaw/grasps", &unseen()).await,
        500,
    )
    .await;
    assert_eq!(p["code"], "internal");
    // A bundle of a format this server does not read.
    edit("UPDATE models SET bundle = json_set(bundle, '$.format', 99)").await;
    let restarted = spawn_with(Settings::for_tests(database)).await;
    let p = problem(
        restarted.post_json("/v1/hands/jaw/grasps", &unseen()).await,
        409,
    )
    .await;
    assert_eq!(p["code"], "no_model");
    let p = problem(restarted.get("/v1/hands/jaw/models/1").await, 500).await;
    assert_eq!(p["code"], "internal");
}

#[tokio::test]
async fn hypers_own_rejections_answer_problem_json() {
    let app = spawn_app().await;
    // Within hyper's limit, past ours.
    let long = format!("/v1/hands/{}", "a".repeat(9 * 1024));
    let p = problem(app.get(&long).await, 414).await;
    assert_eq!(p["code"], "uri_too_long");
    // What no HTTP client library sends, over a plain socket: a URI past hyper's 64 KiB
    // (hyper answers before any handler runs), a header line hyper cannot parse, too many
    // headers.
    let address = app.address.trim_start_matches("http://").to_string();
    let raw = |request: Vec<u8>| {
        let address = address.clone();
        async move {
            use tokio::io::{AsyncReadExt, AsyncWriteExt};
            let mut socket = tokio::net::TcpStream::connect(&address).await.unwrap();
            // hyper may answer (and close) before it has read all of a huge request.
            let _ = socket.write_all(&request).await;
            let mut answer = Vec::new();
            let _ = tokio::time::timeout(Duration::from_secs(10), socket.read_to_end(&mut answer))
                .await;
            String::from_utf8_lossy(&answer).into_owned()
        }
    };
    let cases = [
        (
            format!(
                "GET /v1/hands/{} HTTP/1.1\r\nhost: x\r\n\r\n",
                "a".repeat(100 * 1024)
            ),
            "414",
            "uri_too_long",
        ),
        (
            "GET /healthz HTTP/1.1\r\nbad header\r\n\r\n".to_string(),
            "400",
            "bad_request",
        ),
        // More headers than hyper's 100, all read at once: nothing is left unread to reset
        // the connection before the answer is read.
        (
            format!(
                "GET /healthz HTTP/1.1\r\nhost: x\r\n{}\r\n",
                (0..150)
                    .map(|i| format!("x-h{i}: 1\r\n"))
                    .collect::<String>()
            ),
            "431",
            "headers_too_large",
        ),
    ];
    for (request, status, code) in cases {
        let text = raw(request.into_bytes()).await;
        assert!(
            text.starts_with(&format!("HTTP/1.1 {status}")),
            "{status}: {text}"
        );
        assert!(
            text.contains("content-type: application/problem+json"),
            "{text}"
        );
        assert!(text.contains(&format!("\"code\":\"{code}\"")), "{text}");
    }
}

//! The service's own cost: a plan through HTTP (JSON in and out, the database lookup of the
//! hand, the blocking pool) beside the same plan called directly, in one run; and storing one
//! example (validation, one `BEGIN IMMEDIATE` transaction, WAL commit).

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_synth::api::Application;
use grasp_synth::config::Settings;
use grasp_synth::hands::Hand;
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::benchmark_scene;
use grasp_synth::training::{TrainingSettings, train};
use serde_json::json;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let (hand, examples, object) = benchmark_scene();
    let rt = tokio::runtime::Runtime::new().expect("a runtime");
    let database =
        std::env::temp_dir().join(format!("grasp-synth-bench-{}.db", std::process::id()));
    let client = reqwest::Client::new();
    let base = rt.block_on(async {
        let app = Application::build(Settings::for_tests(database.clone()))
            .await
            .expect("the app builds");
        let base = format!("http://127.0.0.1:{}", app.port());
        tokio::spawn(app.run_until_stopped());
        let hand_body = json!({"name": "jaw", "plugin": "parallel_jaw", "params": hand.params()});
        let r = client
            .post(format!("{base}/v1/hands"))
            .json(&hand_body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 201);
        let batch: Vec<_> = examples
            .iter()
            .map(|e| json!({"object": e.object, "contacts": e.contacts}))
            .collect();
        let r = client
            .post(format!("{base}/v1/hands/jaw/examples:batch"))
            .json(&batch)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 201);
        let r = client
            .post(format!("{base}/v1/hands/jaw/train"))
            .json(&json!({}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 201);
        base
    });
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).expect("trains");
    let planner = Planner::new(&model, &hand).expect("same hand");
    let settings = PlannerSettings::default();
    let request = serde_json::to_vec(&json!({"object": {"contour": object.contour}})).unwrap();
    let plan_url = format!("{base}/v1/hands/jaw/grasps");
    let http_plan = || async {
        let r = client
            .post(&plan_url)
            .header("content-type", "application/json")
            .body(request.clone())
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 200);
        r.bytes().await.unwrap()
    };
    let mut served = serde_json::Value::Null;
    let mut totals = Vec::new();
    for _ in 0..31 {
        served = serde_json::from_slice(&rt.block_on(http_plan())).unwrap();
        totals.push(served["timings_us"]["total"].as_u64().unwrap_or(0));
    }
    totals.sort_unstable();
    let direct = planner.plan(&object, &settings).expect("valid");
    // The server's model was trained from the same examples through the API: same plan.
    assert_eq!(
        serde_json::to_value(&direct.grasps).unwrap(),
        served["grasps"]
    );
    assert_eq!(
        serde_json::to_value(&direct.stages).unwrap(),
        served["stages"]
    );
    eprintln!(
        "z' over HTTP {} / direct {}; request {} bytes; planner time inside the server, median of 31: {} µs",
        served["stages"]["valid_points"],
        direct.stages.valid_points,
        request.len(),
        totals[15]
    );

    let mut g = c.benchmark_group("service");
    g.bench_function("plan_1000_vertices_http", |b| {
        b.iter(|| rt.block_on(http_plan()))
    });
    g.bench_function("plan_1000_vertices_direct", |b| {
        b.iter(|| planner.plan(black_box(&object), &settings))
    });
    let example = serde_json::to_vec(
        &json!({"object": examples[0].object, "contacts": examples[0].contacts}),
    )
    .unwrap();
    let example_url = format!("{base}/v1/hands/jaw/examples");
    g.bench_function("post_example_240_points", |b| {
        b.iter(|| {
            rt.block_on(async {
                let r = client
                    .post(&example_url)
                    .header("content-type", "application/json")
                    .body(example.clone())
                    .send()
                    .await
                    .unwrap();
                assert_eq!(r.status().as_u16(), 201);
            })
        })
    });
    g.finish();
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", database.display()));
    }
}

criterion_group!(service, benches);
criterion_main!(service);

//! 3D point clouds over HTTP: a 3D parallel jaw registered, cloud examples posted, trained,
//! and a plan on a cloud it never saw, with a 6-DoF pose.

use crate::helpers::spawn_app;
use grasp_synth::hands::{ParallelJaw, ParallelJawParams};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{SOLIDS, Solid, sample_cloud, scripted_examples_3d};
use serde_json::{Value, json};

#[tokio::test]
async fn a_3d_jaw_learns_from_clouds_and_plans_on_a_new_one() {
    let app = spawn_app().await;
    let r = app
        .post_json(
            "/v1/hands",
            &json!({"name": "jaw3d", "plugin": "parallel_jaw", "params": {"max_aperture": 0.08, "dims": "3d"}}),
        )
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let hand: Value = r.json().await.unwrap();
    assert_eq!(hand["dims"], "3d");

    let jaw = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    let examples = scripted_examples_3d(&jaw, &[SOLIDS[1], SOLIDS[2]], 4, 800, 3);
    assert!(examples.len() >= 6, "{} examples", examples.len());
    let batch: Vec<Value> = examples
        .iter()
        .map(|e| json!({"object": e.object, "contacts": e.contacts, "operator": "script"}))
        .collect();
    let r = app
        .post_json("/v1/hands/jaw3d/examples:batch", &json!(batch))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let stored: Value = r.json().await.unwrap();
    let first = stored["ids"][0].as_i64().unwrap();
    let example: Value = app
        .get(&format!("/v1/hands/jaw3d/examples/{first}"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(example["object"]["points"].as_array().unwrap().len(), 800);

    let r = app.post_json("/v1/hands/jaw3d/train", &json!({})).await;
    assert_eq!(r.status().as_u16(), 201);

    let mut rng = SplitMix64::new(8);
    let cloud = sample_cloud(Solid::Sphere { r: 0.028 }, 800, 0.0005, None, &mut rng);
    let r = app
        .post_json(
            "/v1/hands/jaw3d/grasps",
            &json!({"object": {"points": cloud.input.points}, "top_k": 2}),
        )
        .await;
    assert_eq!(r.status().as_u16(), 200);
    let plan: Value = r.json().await.unwrap();
    assert_eq!(plan["stages"]["points"], 800);
    let grasps = plan["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty(), "{plan}");
    for g in grasps {
        for c in g["contacts"].as_array().unwrap() {
            assert_eq!(c["point"].as_array().unwrap().len(), 3);
            assert_eq!(c["normal"].as_array().unwrap().len(), 3);
        }
        let pose = &g["configuration"]["pose"];
        assert_eq!(pose["position"].as_array().unwrap().len(), 3);
        let q: Vec<f64> = pose["rotation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-9, "quaternion {q:?}");
        let joints = &g["configuration"]["joints"];
        let opening = joints["opening"].as_f64().unwrap();
        assert!(opening > 0.0 && opening <= 0.08, "{joints}");
        assert!(joints["approach"].as_f64().is_some(), "{joints}");
    }
}

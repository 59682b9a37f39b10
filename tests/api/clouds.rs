//! 3D point clouds over HTTP: a 3D parallel jaw registered, cloud examples posted, trained,
//! and a plan on a cloud it never saw, with a 6-DoF pose.

use super::helpers::spawn_app;
use grasp_synth::hands::{ParallelJaw, ParallelJawParams};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{SOLIDS, Solid, sample_cloud, scripted_examples_3d};
use serde_json::{Value, json};

/// Registers the 3D jaw `jaw3d` and posts scripted examples on the cylinder and the
/// ellipsoid (`per_solid` each, clouds of `points`, at least `least` in all): the batch's
/// answer.
async fn jaw3d_taught(
    app: &super::helpers::TestApp,
    per_solid: usize,
    points: usize,
    least: usize,
) -> Value {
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
    let examples = scripted_examples_3d(&jaw, &[SOLIDS[1], SOLIDS[2]], per_solid, points, 3);
    assert!(examples.len() >= least, "{} examples", examples.len());
    let batch: Vec<Value> = examples
        .iter()
        .map(|e| json!({"object": e.object, "contacts": e.contacts, "operator": "script"}))
        .collect();
    let r = app
        .post_json("/v1/hands/jaw3d/examples:batch", &json!(batch))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    r.json().await.unwrap()
}

#[tokio::test]
async fn a_3d_jaw_learns_from_clouds_and_plans_on_a_new_one() {
    let app = spawn_app().await;
    let stored = jaw3d_taught(&app, 4, 800, 6).await;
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

    // The sphere on a table: no part of the hand is below it, and a shelf above the sphere
    // keeps the hand under the shelf. The hand's boxes as its parameters' docs describe them
    // (defaults: 1 cm pads, 2 cm thick fingers reaching 4 cm to the palm, the Franka palm
    // 20.44 × 6.33 × 9.19 cm), the fingers open to 8 cm.
    let hand_z_range = |g: &Value| -> (f64, f64) {
        let f = |v: &Value| v.as_f64().unwrap();
        let q: Vec<f64> = g["configuration"]["pose"]["rotation"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect();
        let m: Vec<f64> = g["configuration"]["pose"]["position"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect();
        let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
        // The z components of the rotation's columns (the hand's x, y and z axes).
        let axes_z = [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ];
        let (fw, fd, fl) = (0.01, 0.02, 0.04);
        let (pw, pd, ph) = (0.2044, 0.0633, 0.0919);
        // (center in the hand frame, half extents)
        let boxes = [
            ([0.0, 0.0, -(fl + ph / 2.0)], [pw / 2.0, pd / 2.0, ph / 2.0]),
            (
                [-(0.04 + fd / 2.0), 0.0, (fw / 2.0 - fl) / 2.0],
                [fd / 2.0, fw / 2.0, (fw / 2.0 + fl) / 2.0],
            ),
            (
                [0.04 + fd / 2.0, 0.0, (fw / 2.0 - fl) / 2.0],
                [fd / 2.0, fw / 2.0, (fw / 2.0 + fl) / 2.0],
            ),
        ];
        boxes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (c, h)| {
                let cz = m[2] + (0..3).map(|k| c[k] * axes_z[k]).sum::<f64>();
                let r: f64 = (0..3).map(|k| h[k] * axes_z[k].abs()).sum();
                (lo.min(cz - r), hi.max(cz + r))
            })
    };
    let plan_of = |object: Value| {
        let app = &app;
        async move {
            let r = app
                .post_json(
                    "/v1/hands/jaw3d/grasps",
                    &json!({"object": object, "top_k": 8}),
                )
                .await;
            assert_eq!(r.status().as_u16(), 200);
            let plan: Value = r.json().await.unwrap();
            let grasps = plan["grasps"].as_array().unwrap().clone();
            assert!(!grasps.is_empty(), "{object}: {plan}");
            grasps
        }
    };
    // The sphere was placed at random: the table is under its lowest point.
    let pts = &cloud.input.points;
    let bottom = pts.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
    let centre = pts
        .iter()
        .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]])
        .map(|v| v / pts.len() as f64);
    let table = json!({"plane": [0.0, 0.0, 1.0, -bottom]});
    let free = plan_of(json!({"points": cloud.input.points})).await;
    assert!(
        free.iter().any(|g| hand_z_range(g).0 < bottom - 1e-6),
        "without the table some grasp reaches below it: {:?}",
        free.iter().map(&hand_z_range).collect::<Vec<_>>()
    );
    for g in plan_of(json!({"points": cloud.input.points, "support": table})).await {
        let (lo, _) = hand_z_range(&g);
        assert!(
            lo >= bottom - 1e-9,
            "the hand reaches {lo}, below the table at {bottom}"
        );
    }
    let shelf_z = centre[2] + 0.04;
    let shelf = json!([[[-1.0, -1.0, shelf_z], [1.0, 1.0, shelf_z + 0.01]]]);
    assert!(free.iter().any(|g| hand_z_range(g).1 > shelf_z));
    for g in plan_of(json!({"points": cloud.input.points, "keep_out": shelf})).await {
        let (_, hi) = hand_z_range(&g);
        assert!(
            hi <= shelf_z + 1e-9,
            "the hand reaches {hi}, over the shelf at {shelf_z}"
        );
    }
    // The table in the cloud, found and removed.
    let mut with_table = cloud.input.points.clone();
    for a in -30..=30 {
        for b in -30..=30 {
            let (x, y) = (a as f64 * 0.004, b as f64 * 0.004);
            if x * x + y * y > 0.03 * 0.03 {
                with_table.push([centre[0] + x, centre[1] + y, bottom]);
            }
        }
    }
    for g in plan_of(json!({"points": with_table, "support": "detect"})).await {
        let (lo, _) = hand_z_range(&g);
        assert!(
            lo >= bottom - 0.003,
            "the hand reaches {lo}, below the detected table at {bottom}"
        );
    }
}

#[tokio::test]
async fn a_3d_model_keeps_sheets_apart_unless_told_not_to_and_plans() {
    let app = spawn_app().await;
    jaw3d_taught(&app, 3, 600, 1).await;

    // An option that does not exist is refused, naming it; nothing is trained.
    let r = app
        .post_json(
            "/v1/hands/jaw3d/train",
            &json!({"features": {"sheet": true}}),
        )
        .await;
    let problem = super::helpers::problem(r, 422).await;
    assert!(problem.to_string().contains("sheet"), "{problem}");
    let models: Value = app
        .get("/v1/hands/jaw3d/models")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(models.as_array().map(Vec::len), Some(0), "{models}");

    // A 2D hand has no thin walls to keep apart: refused, naming the field.
    app.register_jaw().await;
    let r = app
        .post_json(
            "/v1/hands/jaw/train",
            &json!({"features": {"sheets": true}}),
        )
        .await;
    let problem = super::helpers::problem(r, 422).await;
    assert_eq!(
        problem["errors"][0]["field"], "features.sheets",
        "{problem}"
    );

    // A 3D hand looks for sheets unless told not to.
    let r = app
        .post_json(
            "/v1/hands/jaw3d/train",
            &json!({"features": {"sheets": false}}),
        )
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let plain: Value = r.json().await.unwrap();
    assert_eq!(plain["features"]["sheets"], false, "{plain}");
    let r = app.post_json("/v1/hands/jaw3d/train", &json!({})).await;
    assert_eq!(r.status().as_u16(), 201);
    let sheets: Value = r.json().await.unwrap();
    assert_eq!(sheets["features"]["sheets"], true, "{sheets}");
    let version = sheets["version"].as_i64().unwrap();
    let stored: Value = app
        .get(&format!("/v1/hands/jaw3d/models/{version}"))
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(stored["features"]["sheets"], true, "{stored}");

    // The active (sheets) model plans a hollow box with 2 mm walls, open at the top.
    let mut rng = SplitMix64::new(3);
    let mut points = Vec::new();
    while points.len() < 3000 {
        let (x, y, z) = (
            rng.range(-0.025, 0.025),
            rng.range(-0.02, 0.02),
            rng.range(0.0, 0.05),
        );
        let wall = |v: f64, half: f64| {
            (v.abs() - half).abs() < 0.001 || (v.abs() - half + 0.002).abs() < 0.001
        };
        if wall(x, 0.025) || wall(y, 0.02) {
            points.push([x, y, z]);
        }
    }
    let r = app
        .post_json(
            "/v1/hands/jaw3d/grasps",
            &json!({"object": {"points": points, "support": {"plane": [0.0, 0.0, 1.0, 0.0]}}}),
        )
        .await;
    assert_eq!(r.status().as_u16(), 200);
    let plan: Value = r.json().await.unwrap();
    assert_eq!(plan["model_version"], version, "{plan}");
}

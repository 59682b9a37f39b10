//! A plugin of one's own, as `docs/plugins.md` writes it: a toy two-finger hand (tongs)
//! registered beside the built-ins, then described, refused, taught, trained and planned
//! with over HTTP like any other.

use super::helpers::{problem, spawn_with_plugins, temp_database};
use grasp_synth::config::Settings;
use grasp_synth::geometry::Surface;
use grasp_synth::hands::{
    Configuration, Dims, Hand, HandError, HandParams, JointInfo, JointKind, Plugin, Pose, Registry,
};
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::sync::Arc;

// The plugin: its parameters and its hand, up to its kinematics.

/// Tongs: two fingertips closing on each other.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
struct TongsParams {
    /// Widest opening between the tips, m.
    #[schema(minimum = 0.0)]
    reach: f64,
}

impl Default for TongsParams {
    fn default() -> Self {
        Self { reach: 0.1 }
    }
}

impl HandParams for TongsParams {
    const NAME: &'static str = "tongs";
    const DESCRIPTION: &'static str = "two fingertips closing on each other, in the plane";
    const DIMS: &'static [Dims] = &[Dims::Two];
    const FINGERS: usize = 2;

    fn check(&self) -> Result<(), HandError> {
        if self.reach > 0.0 && self.reach <= 1.0 {
            return Ok(());
        }
        let reason = format!("must be in (0, 1] m, got {}", self.reach);
        Err(HandError::InvalidParam {
            field: "reach".into(),
            reason,
        })
    }

    fn build(self) -> Result<Arc<dyn Hand>, HandError> {
        Ok(Arc::new(Tongs(self)))
    }
}

#[derive(Debug)]
struct Tongs(TongsParams);

impl Hand for Tongs {
    fn plugin(&self) -> &'static str {
        TongsParams::NAME
    }
    fn fingers(&self) -> usize {
        2
    }
    fn dims(&self) -> Dims {
        Dims::Two
    }
    fn params(&self) -> serde_json::Value {
        serde_json::to_value(self.0).unwrap_or_default()
    }
    fn span(&self) -> f64 {
        self.0.reach
    }
    fn contact_patch_radius(&self) -> f64 {
        0.003
    }

    // Its kinematics: which contacts the hand reaches, how, and with which joints.

    fn reachable(&self, surface: &Surface, contacts: &[usize]) -> bool {
        self.grip(surface, contacts).is_some()
    }
    fn configurations(&self, surface: &Surface, contacts: &[usize]) -> Vec<Configuration> {
        self.grip(surface, contacts).into_iter().collect()
    }
    fn joints(&self) -> Vec<JointInfo> {
        let opening = JointInfo {
            name: "opening".into(),
            kind: JointKind::Prismatic,
            distance_to_fingertip: 0.0,
        };
        vec![opening]
    }
}

impl Tongs {
    /// The tips on the two contacts, each pushing within 30° of the surface's inward normal,
    /// at most `reach` apart: the pose at their midpoint, closing along the line between them.
    fn grip(&self, surface: &Surface, contacts: &[usize]) -> Option<Configuration> {
        let &[i, j] = contacts else { return None };
        let (a, b) = (surface.point(i), surface.point(j));
        let (na, nb) = (surface.normal(i), surface.normal(j));
        let u = [b[0] - a[0], b[1] - a[1]];
        let d = u[0].hypot(u[1]);
        let cos = 30f64.to_radians().cos();
        let pushes = |n: &[f64], sign: f64| sign * (n[0] * u[0] + n[1] * u[1]) / d >= cos;
        if !(d > 0.0 && d <= self.0.reach && pushes(&na, -1.0) && pushes(&nb, 1.0)) {
            return None;
        }
        Some(Configuration {
            pose: Pose {
                position: vec![(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0],
                rotation: vec![u[1].atan2(u[0])],
            },
            joints: [("opening".to_string(), d)].into(),
        })
    }
}

#[tokio::test]
async fn a_plugin_of_ones_own_is_served_refused_taught_and_planned_with() {
    let mut registry = Registry::default();
    registry.register(Arc::new(Plugin::<TongsParams>::new()));
    let app = spawn_with_plugins(Settings::for_tests(temp_database()), registry).await;

    // Listed with the built-ins, its schema derived from its parameters.
    let plugins: serde_json::Value = app.get("/v1/plugins").await.json().await.unwrap();
    let tongs = plugins
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "tongs")
        .expect("the plugin is listed");
    assert_eq!(tongs["dims"], json!(["2d"]));
    assert_eq!(tongs["finger_range"], json!([2, 2]));
    let schema = &tongs["params"];
    assert_eq!(schema["additionalProperties"], false);
    assert_eq!(schema["properties"]["reach"]["default"], 0.1);
    assert_eq!(
        schema["properties"]["reach"]["description"],
        "Widest opening between the tips, m."
    );
    assert!(schema.get("required").is_none(), "{schema}");

    // Bad parameters are refused naming the field: by serde (a type, an unknown field) and
    // by the plugin's own check (a range).
    for (params, field, reason) in [
        (json!({"reach": "far"}), "params.reach", "expected a number"),
        (json!({"reach": 2.0}), "params.reach", "must be in (0, 1] m"),
        (json!({"grip": 1}), "params.grip", "unknown field `grip`"),
        (json!([0.1]), "params", "must be a JSON object"),
    ] {
        let body = json!({"name": "t", "plugin": "tongs", "params": params});
        let p = problem(app.post_json("/v1/hands", &body).await, 422).await;
        assert_eq!(p["errors"][0]["field"], field, "{p}");
        let got = p["errors"][0]["reason"].as_str().unwrap();
        assert!(got.contains(reason), "{params}: {got}");
    }

    // A hand with the defaults, taught by a scripted operator, trained, planned with.
    let body = json!({"name": "t", "plugin": "tongs"});
    let r = app.post_json("/v1/hands", &body).await;
    assert_eq!(r.status().as_u16(), 201);
    let hand: serde_json::Value = r.json().await.unwrap();
    assert_eq!(hand["params"], json!({"reach": 0.1}));
    let tongs = TongsParams::default().build().unwrap();
    let examples = ScriptedOperator::default().examples(&*tongs, &ShapeKind::TRAINING, 30, 3, 240);
    let batch: Vec<_> = examples
        .iter()
        .map(|e| json!({"object": e.object, "contacts": e.contacts}))
        .collect();
    let r = app
        .post_json("/v1/hands/t/examples:batch", &json!(batch))
        .await;
    assert_eq!(r.status().as_u16(), 201);
    let r = app.post_json("/v1/hands/t/train", &json!({})).await;
    assert_eq!(r.status().as_u16(), 201);
    let shape = Shape::new(ShapeKind::Octagon, 0.05, 1.0, 0.2, [0.1, 0.0], 300);
    let request = json!({"object": {"contour": shape.contour}, "top_k": 3});
    let r = app.post_json("/v1/hands/t/grasps", &request).await;
    assert_eq!(r.status().as_u16(), 200);
    let plan: serde_json::Value = r.json().await.unwrap();
    let grasps = plan["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty(), "{plan}");
    for g in grasps {
        let opening = g["configuration"]["joints"]["opening"].as_f64().unwrap();
        assert!(opening > 0.0 && opening <= 0.1, "{g}");
    }
}

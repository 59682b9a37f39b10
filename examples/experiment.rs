//! How often a plan on a shape the model never saw is force closure, and how much step 1
//! filters: 4 training seeds × 7 unseen kinds × 3 random variants (stretched along one axis
//! by 0.75–1.25) at z = 1,000, each model trained on 40 scripted examples from 11 other kinds.
//!
//! `cargo run --release --features dev-tools --example experiment` runs the defaults; optional positional
//! arguments override, in order: point_negative_ratio, point_ambiguity, extended features
//! (0 or 1), set_ambiguity, set_negative_ratio, set_patch_positives, point_threshold.
//! `VERBOSE=1` prints each miss.

use grasp_synth::geometry::{FeatureSettings, ObjectInput};
use grasp_synth::hands::Registry;
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingSettings, train};

fn main() {
    let verbose = std::env::var("VERBOSE").is_ok();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numeric arguments"))
        .collect();
    let arg = |i: usize, default: f64| args.get(i).copied().unwrap_or(default);
    let base = grasp_synth::sim::full_resolution_training();
    let plan_base = PlannerSettings::default();
    let settings = TrainingSettings {
        point_negative_ratio: arg(0, base.point_negative_ratio),
        point_ambiguity: arg(1, base.point_ambiguity),
        features: FeatureSettings {
            extended: arg(2, f64::from(u8::from(base.features.extended))) > 0.0,
            ..base.features.clone()
        },
        set_ambiguity: arg(3, base.set_ambiguity),
        set_negative_ratio: arg(4, base.set_negative_ratio),
        set_patch_positives: arg(5, base.set_patch_positives as f64) as usize,
        ..base
    };
    let plan_settings = PlannerSettings {
        point_threshold: arg(6, plan_base.point_threshold),
        ..plan_base
    };
    let hand = Registry::default()
        .build("parallel_jaw", &serde_json::json!({"max_aperture": 0.08}))
        .expect("valid parameters");
    // The ten demo kinds and the rounded rectangle, as in tests/generalization.rs.
    let kinds: Vec<ShapeKind> = ShapeKind::TRAINING
        .iter()
        .copied()
        .chain([ShapeKind::RoundedRectangle])
        .collect();
    let unseen = [
        ShapeKind::Pentagon,
        ShapeKind::Octagon,
        ShapeKind::Rhombus,
        ShapeKind::Trapezoid,
        ShapeKind::Egg,
        ShapeKind::Squircle,
        ShapeKind::Semicircle,
    ];
    let (mut ok, mut total, mut empty) = (0, 0, 0);
    let (mut valid, mut micros) = (Vec::new(), Vec::new());
    for seed in 0..4u64 {
        let mut rng = SplitMix64::new(seed + 1000);
        let examples =
            ScriptedOperator::default().examples(hand.as_ref(), &kinds, 40, seed + 100, 240);
        let model = train(hand.as_ref(), "default", &examples, &settings).expect("training works");
        let planner = Planner::new(&model, hand.as_ref()).expect("same hand");
        for kind in unseen {
            for _ in 0..3 {
                // Size, rotation and position change nothing (the features are invariant to
                // them), so each variant is also stretched along one axis by 0.75–1.25.
                let shape = Shape::random(kind, &mut rng, 1000);
                let stretch = rng.range(0.75, 1.25);
                let object = ObjectInput {
                    contour: shape
                        .contour
                        .iter()
                        .map(|p| [p[0] * stretch, p[1]])
                        .collect(),
                    center_of_mass: None,
                };
                let p = planner.plan(&object, &plan_settings).expect("valid object");
                total += 1;
                valid.push(p.stages.valid_points);
                micros.push(p.timings_us.total);
                if p.grasps.first().is_some_and(|g| g.quality.force_closure) {
                    ok += 1;
                } else {
                    if p.grasps.is_empty() {
                        empty += 1;
                    }
                    if verbose {
                        eprintln!("  miss {kind:?}: {:?}", p.reason);
                    }
                }
            }
        }
    }
    valid.sort_unstable();
    micros.sort_unstable();
    println!(
        "force closure on {ok}/{total} unseen shapes ({empty} empty plans); z' median {} (range {}–{}) of 1000; plan median {:.2} ms",
        valid[valid.len() / 2],
        valid[0],
        valid[valid.len() - 1],
        micros[micros.len() / 2] as f64 / 1000.0
    );
}

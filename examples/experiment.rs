use grasp_synth::geometry::ObjectInput;
use grasp_synth::hands::Registry;
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingSettings, train};
fn main() {
    let verbose = std::env::var("VERBOSE").is_ok();
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let hand = Registry::default()
        .build("parallel_jaw", &serde_json::json!({"max_aperture": 0.08}))
        .unwrap();
    let kinds = [
        ShapeKind::Circle,
        ShapeKind::Ellipse,
        ShapeKind::Rectangle,
        ShapeKind::Square,
        ShapeKind::Triangle,
        ShapeKind::Hexagon,
        ShapeKind::Star,
        ShapeKind::LShape,
        ShapeKind::TShape,
        ShapeKind::Cross,
        ShapeKind::RoundedRectangle,
    ];
    let unseen = [
        ShapeKind::Pentagon,
        ShapeKind::Octagon,
        ShapeKind::Rhombus,
        ShapeKind::Trapezoid,
        ShapeKind::Egg,
        ShapeKind::Squircle,
        ShapeKind::Semicircle,
    ];
    let settings = TrainingSettings {
        point_negative_ratio: args[0],
        point_ambiguity: args[1],
        set_ambiguity: args[3],
        set_negative_ratio: args[4],
        set_patch_positives: args[5] as usize,
        features: grasp_synth::geometry::FeatureSettings {
            extended: args[2] > 0.0,
            ..Default::default()
        },
        ..TrainingSettings::default()
    };
    let (mut ok, mut tot, mut zp, mut us, mut empty) = (0, 0, 0.0, 0.0, 0);
    for seed in 0..4u64 {
        let mut rng = SplitMix64::new(seed + 100);
        let op = ScriptedOperator::default();
        let mut ex = Vec::new();
        let mut k = 0;
        while ex.len() < 40 {
            let s = Shape::random(kinds[k % kinds.len()], &mut rng, 240);
            k += 1;
            if let Some(e) = op.example(hand.as_ref(), &s, ex.len() as i64 + 1, "default") {
                ex.push(e);
            }
        }
        let model = train(hand.as_ref(), "default", &ex, &settings).unwrap();
        let planner = Planner::new(&model, hand.as_ref()).unwrap();
        for kind in unseen {
            for _ in 0..3 {
                let shape = Shape::random(kind, &mut rng, 1000);
                let obj = ObjectInput {
                    contour: shape.contour,
                    center_of_mass: None,
                };
                let p = planner
                    .plan(
                        &obj,
                        &PlannerSettings {
                            point_threshold: args[6],
                            ..PlannerSettings::default()
                        },
                    )
                    .unwrap();
                tot += 1;
                zp += p.stages.valid_points as f64;
                us += p.timings_us.total as f64;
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
    println!(
        "{args:?}: success {ok}/{tot} (empty {empty}), mean z' {:.0}, mean plan {:.1} ms",
        zp / tot as f64,
        us / tot as f64 / 1000.0
    );
}

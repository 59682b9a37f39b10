//! Planning and training speed: a plan on a 1,000-point contour with and without the point
//! filter (the reduction shows as their ratio), and training on 40 examples.

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_synth::geometry::ObjectInput;
use grasp_synth::hands::{Hand, Registry};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingExample, TrainingSettings, train};
use std::hint::black_box;
use std::sync::Arc;

fn jaw() -> Arc<dyn Hand> {
    Registry::default()
        .build(
            "parallel_jaw",
            &serde_json::json!({"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}),
        )
        .expect("valid parameters")
}

fn examples(hand: &dyn Hand) -> Vec<TrainingExample> {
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
    ];
    let mut rng = SplitMix64::new(11);
    let operator = ScriptedOperator::default();
    let mut out = Vec::new();
    let mut k = 0;
    while out.len() < 40 {
        let shape = Shape::random(kinds[k % kinds.len()], &mut rng, 240);
        k += 1;
        if let Some(ex) = operator.example(hand, &shape, out.len() as i64 + 1, "default") {
            out.push(ex);
        }
    }
    out
}

fn benches(c: &mut Criterion) {
    let hand = jaw();
    let examples = examples(hand.as_ref());
    let settings = TrainingSettings::default();
    let model = train(hand.as_ref(), "default", &examples, &settings).expect("training works");
    let planner = Planner::new(&model, hand.as_ref()).expect("same hand");
    let shape = Shape::new(
        ShapeKind::RoundedRectangle,
        0.06,
        0.6,
        0.4,
        [0.0, 0.0],
        1000,
    );
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    let filtered = PlannerSettings::default();
    let brute = PlannerSettings {
        point_filter: false,
        ..PlannerSettings::default()
    };
    let p = planner.plan(&object, &filtered).expect("valid object");
    let b = planner.plan(&object, &brute).expect("valid object");
    eprintln!(
        "plan z = {}: z' = {}, candidate sets {} (brute force {}), reachable {} (brute force {}), r = {:.1}",
        p.stages.points,
        p.stages.valid_points,
        p.stages.candidate_sets,
        b.stages.candidate_sets,
        p.stages.reachable_sets,
        b.stages.reachable_sets,
        p.stages.reduction.unwrap_or(f64::NAN)
    );

    let mut g = c.benchmark_group("plan");
    g.bench_function("plan_z1000", |bch| {
        bch.iter(|| planner.plan(black_box(&object), &filtered))
    });
    g.sample_size(10);
    g.bench_function("plan_z1000_brute_force", |bch| {
        bch.iter(|| planner.plan(black_box(&object), &brute))
    });
    g.finish();

    let mut g = c.benchmark_group("train");
    g.sample_size(20);
    g.bench_function("train_40_examples", |bch| {
        bch.iter(|| train(hand.as_ref(), "default", black_box(&examples), &settings))
    });
    g.finish();
}

criterion_group!(planning, benches);
criterion_main!(planning);

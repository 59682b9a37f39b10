//! Plans the benchmark's shape many times (for profilers: `perf record`, callgrind).
//!
//! `cargo run --release --example loop_plan -- 500`
use grasp_synth::geometry::ObjectInput;
use grasp_synth::hands::Registry;
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingSettings, train};

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let hand = Registry::default()
        .build("parallel_jaw", &serde_json::json!({"max_aperture": 0.08}))
        .expect("valid parameters");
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
    let mut examples = Vec::new();
    let mut k = 0;
    while examples.len() < 40 {
        let shape = Shape::random(kinds[k % kinds.len()], &mut rng, 240);
        k += 1;
        if let Some(e) =
            operator.example(hand.as_ref(), &shape, examples.len() as i64 + 1, "default")
        {
            examples.push(e);
        }
    }
    let model = train(
        hand.as_ref(),
        "default",
        &examples,
        &TrainingSettings::default(),
    )
    .expect("training works");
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
    let t = std::time::Instant::now();
    for _ in 0..runs {
        std::hint::black_box(
            planner
                .plan(&object, &PlannerSettings::default())
                .expect("valid object"),
        );
    }
    println!("{runs} plans, {:?} each", t.elapsed() / runs as u32);
}

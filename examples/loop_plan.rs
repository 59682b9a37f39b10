//! Plans the benchmark's shape many times (for profilers: `perf record`, callgrind).
//!
//! `cargo run --release --example loop_plan -- 500`
use grasp_synth::geometry::ObjectInput;
use grasp_synth::hands::{ParallelJaw, ParallelJawParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingSettings, train};

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE).expect("valid parameters");
    let examples = ScriptedOperator::default().examples(&hand, &ShapeKind::TRAINING, 40, 11, 240);
    let model =
        train(&hand, "default", &examples, &TrainingSettings::default()).expect("training works");
    let planner = Planner::new(&model, &hand).expect("same hand");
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

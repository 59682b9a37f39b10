//! Plans the benchmark's shape many times (for profilers: `perf record`, callgrind).
//!
//! `cargo run --release --features dev-tools --example loop_plan -- 500`
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::{benchmark_scene, full_resolution_training};
use grasp_synth::training::train;

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    let (hand, examples, object) = benchmark_scene();
    let model =
        train(&hand, "default", &examples, &full_resolution_training()).expect("training works");
    let planner = Planner::new(&model, &hand).expect("same hand");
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

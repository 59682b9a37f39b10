//! Where a plan spends its time, and what each stage keeps, on a few shapes at z = 1,000.
//!
//! `cargo run --release --features dev-tools --example profile_plan`

use grasp_synth::geometry::ObjectInput;
use grasp_synth::hands::{ParallelJaw, ParallelJawParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind, full_resolution_training};
use grasp_synth::training::train;

fn main() {
    let verbose = std::env::args().any(|a| a == "-v");
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE).expect("valid parameters");
    let examples = ScriptedOperator::default().examples(&hand, &ShapeKind::TRAINING, 40, 11, 240);
    let model =
        train(&hand, "default", &examples, &full_resolution_training()).expect("training works");
    println!(
        "point tree {:?}\nset tree {:?}",
        model.stats.point_tree, model.stats.set_tree
    );
    if verbose {
        println!("{}", model.set_tree.to_text());
    }
    let planner = Planner::new(&model, &hand).expect("same hand");
    for kind in [
        ShapeKind::RoundedRectangle,
        ShapeKind::Pentagon,
        ShapeKind::Egg,
        ShapeKind::Trapezoid,
    ] {
        let shape = Shape::new(kind, 0.06, 0.6, 0.4, [0.0, 0.0], 1000);
        let object = ObjectInput {
            contour: shape.contour,
            center_of_mass: None,
        };
        // The median over 31 runs of each stage's time: a first run pays for cold caches.
        let runs: Vec<_> = (0..31)
            .map(|_| {
                planner
                    .plan(&object, &PlannerSettings::default())
                    .expect("valid object")
            })
            .collect();
        let median = |f: &dyn Fn(&grasp_synth::planning::StageTimings) -> u64| {
            let mut v: Vec<u64> = runs.iter().map(|p| f(&p.timings_us)).collect();
            v.sort_unstable();
            v[v.len() / 2]
        };
        let p = &runs[0];
        println!(
            "{kind:?}: {:?}\n  {:?}",
            p.stages,
            p.grasps.first().map(|g| g.quality)
        );
        println!(
            "  median µs: surface {} point_filter {} set_enumeration {} set_selection {} hand_configuration {} total {}",
            median(&|t| t.surface),
            median(&|t| t.point_filter),
            median(&|t| t.set_enumeration),
            median(&|t| t.set_selection),
            median(&|t| t.hand_configuration),
            median(&|t| t.total)
        );
        if verbose {
            let surface = planner.surface(&object).expect("valid object");
            let f = planner.point_filter(&surface, true, 0.5);
            let sets = planner.set_enumeration(&surface, &f.valid, 10_000_000);
            let mut best: Vec<(f64, Vec<f64>)> = sets
                .sets
                .chunks(2)
                .map(|c| {
                    let g = surface.global_features(c).values;
                    (g[1..].iter().sum::<f64>(), g)
                })
                .collect();
            best.sort_by(|a, b| a.0.total_cmp(&b.0));
            for b in best.iter().take(2) {
                println!(
                    "   lowest α set {:?}",
                    b.1.iter()
                        .map(|x| (x * 1000.0).round() / 1000.0)
                        .collect::<Vec<_>>()
                );
            }
        }
    }
}

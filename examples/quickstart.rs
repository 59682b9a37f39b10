//! Train on scripted operator examples and plan a grasp on a shape the model never saw.
//!
//! `cargo run --release --example quickstart`

use grasp_synth::geometry::ObjectInput;
use grasp_synth::hands::Registry;
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingSettings, train};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let hand = Registry::default().build(
        "parallel_jaw",
        &serde_json::json!({"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}),
    )?;
    // 40 examples from a scripted operator on ten kinds of shape.
    let examples =
        ScriptedOperator::default().examples(hand.as_ref(), &ShapeKind::TRAINING, 40, 7, 240);
    let model = train(
        hand.as_ref(),
        "default",
        &examples,
        &TrainingSettings::default(),
    )?;
    println!(
        "point tree ({} nodes):\n{}",
        model.point_tree.size(),
        model.point_tree.to_text()
    );
    println!(
        "set tree ({} nodes):\n{}",
        model.set_tree.size(),
        model.set_tree.to_text()
    );

    // A trapezoid: not among the training shapes.
    let shape = Shape::new(ShapeKind::Trapezoid, 0.05, 1.0, 0.3, [0.1, 0.2], 500);
    let planner = Planner::new(&model, hand.as_ref())?;
    let plan = planner.plan(
        &ObjectInput {
            contour: shape.contour,
            center_of_mass: None,
        },
        &PlannerSettings {
            top_k: 3,
            ..PlannerSettings::default()
        },
    )?;
    println!("{}", serde_json::to_string_pretty(&plan)?);
    Ok(())
}

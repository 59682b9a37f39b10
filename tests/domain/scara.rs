//! The SCARA arm of the paper's simulator: step 4 follows the operator's elbow side.

use grasp_synth::geometry::{FeatureSettings, Object, ObjectInput, Sampling, Surface};
use grasp_synth::hands::{Hand, Scara, ScaraParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{TrainingExample, TrainingSettings, train};

/// The arm with its shoulder 35 cm from the objects, which the simulation puts near the
/// origin.
fn arm() -> Scara {
    Scara::new(ScaraParams {
        base: [-0.35, 0.0],
        ..ScaraParams::EXAMPLE
    })
    .unwrap()
}

/// Scripted examples whose joint values are the arm's solution with the elbow on the side
/// `sign` says, as an operator who always works that way would give.
fn examples(arm: &Scara, sign: f64) -> Vec<TrainingExample> {
    let mut examples = ScriptedOperator::default().examples(arm, &ShapeKind::TRAINING, 30, 4, 240);
    for ex in &mut examples {
        let surface = Surface::from_input(
            &ex.object,
            &Sampling::default(),
            &FeatureSettings::default(),
        )
        .unwrap();
        let contacts: Vec<usize> = ex
            .contacts
            .iter()
            .map(|&c| surface.index_of_source(c).unwrap())
            .collect();
        let chosen = arm
            .configurations(&surface, &contacts)
            .into_iter()
            .find(|c| c.joints["elbow"] * sign > 0.0)
            .expect("both elbow sides reach the examples");
        ex.joints = Some(chosen.joints);
    }
    examples
}

#[test]
fn step_4_picks_the_elbow_side_the_operator_used() {
    let arm = arm();
    let unseen: Vec<Object> = [ShapeKind::Pentagon, ShapeKind::Egg, ShapeKind::Octagon]
        .into_iter()
        .map(|kind| {
            let shape = Shape::new(kind, 0.05, 0.8, 0.4, [0.01, 0.0], 300);
            Object::Contour(ObjectInput {
                contour: shape.contour,
                center_of_mass: None,
            })
        })
        .collect();
    for sign in [1.0, -1.0] {
        let examples = examples(&arm, sign);
        assert!(examples.len() >= 20, "{} examples", examples.len());
        let model = train(&arm, "default", &examples, &TrainingSettings::default()).unwrap();
        let planner = Planner::new(&model, &arm).unwrap();
        for object in &unseen {
            let plan = planner
                .plan(
                    object,
                    &PlannerSettings {
                        top_k: 2,
                        ..PlannerSettings::default()
                    },
                )
                .unwrap();
            assert!(!plan.grasps.is_empty(), "{:?}", plan.reason);
            for g in &plan.grasps {
                assert_eq!(g.explanation.configurations_considered, 2);
                let elbow = g.configuration.joints["elbow"];
                assert!(
                    elbow * sign > 0.0,
                    "elbow {elbow} against the operator's side {sign}"
                );
            }
        }
    }
}

//! The paper's claim at small scale: after ~40 operator examples on some shapes, the planner
//! grasps shapes it never saw.

use grasp_synth::geometry::{ObjectInput, Surface};
use grasp_synth::hands::{Hand, Registry};
use grasp_synth::planning::{Planner, PlannerSettings, Stage};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{ScriptedOperator, Shape, ShapeKind};
use grasp_synth::training::{ModelBundle, TrainingExample, TrainingSettings, train};
use std::sync::Arc;

const TRAIN_KINDS: [ShapeKind; 11] = [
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

const UNSEEN_KINDS: [ShapeKind; 5] = [
    ShapeKind::Pentagon,
    ShapeKind::Octagon,
    ShapeKind::Rhombus,
    ShapeKind::Trapezoid,
    ShapeKind::Egg,
];

fn jaw() -> Arc<dyn Hand> {
    Registry::default()
        .build(
            "parallel_jaw",
            &serde_json::json!({"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}),
        )
        .expect("valid parameters")
}

fn examples(hand: &dyn Hand, count: usize, seed: u64) -> Vec<TrainingExample> {
    let mut rng = SplitMix64::new(seed);
    let operator = ScriptedOperator::default();
    let mut out = Vec::new();
    let mut k = 0;
    while out.len() < count {
        let kind = TRAIN_KINDS[k % TRAIN_KINDS.len()];
        k += 1;
        let shape = Shape::random(kind, &mut rng, 240);
        if let Some(ex) = operator.example(hand, &shape, out.len() as i64 + 1, "default") {
            out.push(ex);
        }
        assert!(k < 10 * count, "the operator found too few grasps");
    }
    out
}

fn model(hand: &dyn Hand) -> ModelBundle {
    train(
        hand,
        "default",
        &examples(hand, 40, 11),
        &TrainingSettings::default(),
    )
    .expect("training works")
}

#[test]
fn a_model_trained_on_eleven_shapes_grasps_at_least_four_of_five_it_never_saw() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    let mut rng = SplitMix64::new(99);
    let mut successes = 0;
    for kind in UNSEEN_KINDS {
        let shape = Shape::random(kind, &mut rng, 300);
        let object = ObjectInput {
            contour: shape.contour.clone(),
            center_of_mass: None,
        };
        let plan = planner.plan(&object, &PlannerSettings::default()).unwrap();
        let Some(grasp) = plan.grasps.first() else {
            eprintln!("{}: no grasp ({:?})", shape.name, plan.reason);
            continue;
        };
        // Check the grasp independently of the plan's own figures.
        let surface: Surface = planner.surface(&object).unwrap();
        let contacts: Vec<usize> = grasp.contacts.iter().map(|c| c.index).collect();
        let reachable = hand.reachable(&surface, &contacts);
        let closure = surface.quality(&contacts, 0.5).force_closure;
        eprintln!(
            "{}: z {} z' {} reachable sets {} admitted {} r {:?}; grasp {:?} reachable {reachable} force closure {closure} ε {:.4}",
            shape.name,
            plan.stages.points,
            plan.stages.valid_points,
            plan.stages.reachable_sets,
            plan.stages.admitted_sets,
            plan.stages.reduction.map(|r| r.round()),
            contacts,
            grasp.quality.epsilon
        );
        if reachable && closure {
            successes += 1;
        }
    }
    assert!(
        successes >= 4,
        "only {successes} of 5 unseen shapes got a reachable force-closure grasp"
    );
}

#[test]
fn the_point_filter_cuts_the_sets_the_hand_must_check() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    let shape = Shape::new(ShapeKind::Ellipse, 0.06, 0.6, 0.3, [0.0, 0.0], 1000);
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    let filtered = planner.plan(&object, &PlannerSettings::default()).unwrap();
    let brute = planner
        .plan(
            &object,
            &PlannerSettings {
                point_filter: false,
                ..PlannerSettings::default()
            },
        )
        .unwrap();
    assert_eq!(filtered.stages.points, 1000);
    assert_eq!(brute.stages.valid_points, 1000);
    assert!(filtered.stages.valid_points < 1000);
    assert!(filtered.stages.candidate_sets < brute.stages.candidate_sets);
    assert!(filtered.stages.reachable_sets <= brute.stages.reachable_sets);
    let r = filtered.stages.reduction.unwrap();
    let expected = filtered.stages.brute_force_sets / filtered.stages.filtered_sets;
    assert!((r - expected).abs() < 1e-9 * expected && r > 1.0);
    assert_eq!(brute.stages.reduction, Some(1.0));
}

#[test]
fn top_k_grasps_are_distinct_and_ranked_by_distance() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    let shape = Shape::new(ShapeKind::Octagon, 0.05, 1.0, 0.0, [0.0, 0.0], 400);
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    let plan = planner
        .plan(
            &object,
            &PlannerSettings {
                top_k: 3,
                ..PlannerSettings::default()
            },
        )
        .unwrap();
    assert!(!plan.grasps.is_empty());
    for w in plan.grasps.windows(2) {
        assert!(w[0].distance <= w[1].distance);
        assert_ne!(w[0].contacts[0].index, w[1].contacts[0].index);
    }
    let g = &plan.grasps[0];
    assert_eq!(g.explanation.point_rules.len(), 2);
    assert_eq!(g.explanation.point_rules[0].class, "valid");
    assert_eq!(g.explanation.set_rule.class, "good");
    assert!(
        model
            .good_sets
            .ids()
            .contains(&g.explanation.nearest_example)
    );
    assert!(g.configuration.joints["opening"] <= 0.08);
}

#[test]
fn a_stage_that_leaves_nothing_says_which_and_why() {
    let hand = jaw();
    let model = model(hand.as_ref());
    // A gripper that opens 7 to 8 cm cannot close on a 5 cm disc.
    let tiny = Registry::default()
        .build(
            "parallel_jaw",
            &serde_json::json!({"min_aperture": 0.07, "max_aperture": 0.08}),
        )
        .unwrap();
    let planner = Planner::new(&model, tiny.as_ref()).unwrap();
    let shape = Shape::new(ShapeKind::Circle, 0.05, 1.0, 0.0, [0.0, 0.0], 300);
    let plan = planner
        .plan(
            &ObjectInput {
                contour: shape.contour,
                center_of_mass: None,
            },
            &PlannerSettings::default(),
        )
        .unwrap();
    assert!(plan.grasps.is_empty());
    let reason = plan.reason.expect("an empty plan has a reason");
    assert_eq!(reason.stage, Stage::SetEnumeration);
    assert!(reason.reason.contains("reachable"), "{}", reason.reason);
}

#[test]
fn a_model_survives_serialisation_and_plans_the_same() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let json = serde_json::to_string(&model).unwrap();
    let back: ModelBundle = serde_json::from_str(&json).unwrap();
    assert_eq!(back, model);
    let shape = Shape::new(ShapeKind::Trapezoid, 0.05, 1.0, 1.0, [0.01, 0.0], 300);
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    let a = Planner::new(&model, hand.as_ref())
        .unwrap()
        .plan(&object, &PlannerSettings::default())
        .unwrap();
    let b = Planner::new(&back, hand.as_ref())
        .unwrap()
        .plan(&object, &PlannerSettings::default())
        .unwrap();
    assert_eq!(a.grasps, b.grasps);
    assert_eq!(a.stages, b.stages);
}

#[test]
fn training_names_the_example_and_field_it_cannot_use() {
    let hand = jaw();
    let mut exs = examples(hand.as_ref(), 3, 5);
    exs[1].contacts[1] = 10_000;
    let err = train(hand.as_ref(), "default", &exs, &TrainingSettings::default()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("examples[1]") && msg.contains("contacts[1]"),
        "{msg}"
    );
    exs[1].contacts = vec![1, 2, 3];
    let msg = train(hand.as_ref(), "default", &exs, &TrainingSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("contacts") && msg.contains("2 fingers"),
        "{msg}"
    );
    exs[1].object.contour[4][0] = f64::NAN;
    let msg = train(hand.as_ref(), "default", &exs, &TrainingSettings::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("object.contour[4][0]"), "{msg}");
    let msg = train(hand.as_ref(), "pour", &exs, &TrainingSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("at least 2 good examples") && msg.contains("pour"),
        "{msg}"
    );
}

#[test]
fn ranking_only_the_best_candidates_gives_the_head_of_the_full_ranking() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    let settings = PlannerSettings::default();
    for (kind, seed) in [
        (ShapeKind::Egg, 1),
        (ShapeKind::Pentagon, 2),
        (ShapeKind::Cross, 3),
    ] {
        let shape = Shape::random(kind, &mut SplitMix64::new(seed), 400);
        let surface = planner
            .surface(&ObjectInput {
                contour: shape.contour,
                center_of_mass: None,
            })
            .unwrap();
        let valid = planner
            .point_filter(&surface, true, settings.point_threshold)
            .valid;
        let sets = planner.set_enumeration(&surface, &valid, u64::MAX);
        let full = planner.set_selection(&surface, &sets.sets, &settings, None);
        assert!(full.complete);
        assert_eq!(full.ranked.len(), full.admitted);
        for keep in [1, 5, 32] {
            let head = planner.set_selection(&surface, &sets.sets, &settings, Some(keep));
            assert_eq!(head.admitted, full.admitted);
            let n = keep.min(full.admitted);
            assert_eq!(head.ranked, full.ranked[..n], "{kind:?} keep {keep}");
            assert_eq!(head.complete, n == full.admitted);
        }
    }
}

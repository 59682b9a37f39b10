//! The paper's claim at small scale: after ~40 operator examples on some shapes, the planner
//! grasps shapes it never saw.

use grasp_synth::geometry::ObjectInput;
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
    let out = ScriptedOperator::default().examples(hand, &TRAIN_KINDS, count, seed, 240);
    assert_eq!(out.len(), count, "the operator found too few grasps");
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

fn point(p: &[f64]) -> [f64; 2] {
    [p[0], p[1]]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}

/// Whether segments pq and rs properly cross or touch.
fn segments_meet(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let d1 = cross(sub(s, r), sub(p, r));
    let d2 = cross(sub(s, r), sub(q, r));
    let d3 = cross(sub(q, p), sub(r, p));
    let d4 = cross(sub(q, p), sub(s, p));
    (d1 > 0.0) != (d2 > 0.0) && (d3 > 0.0) != (d4 > 0.0)
}

/// Crossing-number point-in-polygon test over every edge.
fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut odd = false;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
        {
            odd = !odd;
        }
    }
    odd
}

fn hits(poly: &[[f64; 2]], p: [f64; 2], q: [f64; 2]) -> bool {
    (0..poly.len()).any(|k| segments_meet(p, q, poly[k], poly[(k + 1) % poly.len()]))
}

/// The parallel-jaw definition, by brute force over the edges of the polygon as given.
fn naive_reachable(
    poly: &[[f64; 2]],
    a: [f64; 2],
    b: [f64; 2],
    min: f64,
    max: f64,
    depth: f64,
) -> bool {
    let d = norm(sub(b, a));
    if d < min || d > max {
        return false;
    }
    let u = [(b[0] - a[0]) / d, (b[1] - a[1]) / d];
    let at = |p: [f64; 2], t: f64| [p[0] + u[0] * t, p[1] + u[1] * t];
    let e = 1e-6 * d;
    !hits(poly, at(a, e), at(b, -e))
        && inside(poly, at(a, d / 2.0))
        && !hits(poly, at(a, -e), at(a, -depth))
        && !hits(poly, at(b, e), at(b, depth))
        && !inside(poly, at(a, -e))
        && !inside(poly, at(b, e))
}

/// Inward unit normal of the polygon edge nearest to `p` (the polygon is counter-clockwise).
fn edge_normal(poly: &[[f64; 2]], p: [f64; 2]) -> [f64; 2] {
    let mut best = (f64::INFINITY, [0.0, 0.0]);
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        let ab = sub(b, a);
        let t = ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1]);
        let t = t.clamp(0.0, 1.0);
        let dist = norm(sub(p, [a[0] + ab[0] * t, a[1] + ab[1] * t]));
        if dist < best.0 {
            let l = norm(ab);
            best = (dist, [-ab[1] / l, ab[0] / l]);
        }
    }
    best.1
}

/// Nguyen's antipodal test with the edge normals of the polygon as given.
fn naive_antipodal(poly: &[[f64; 2]], a: [f64; 2], b: [f64; 2], mu: f64) -> bool {
    let d = sub(b, a);
    let angle = |n: [f64; 2], v: [f64; 2]| cross(n, v).abs().atan2(n[0] * v[0] + n[1] * v[1]);
    let half = mu.atan();
    angle(edge_normal(poly, a), d) < half && angle(edge_normal(poly, b), [-d[0], -d[1]]) < half
}

#[test]
fn the_independent_checks_are_right_on_known_cases() {
    // A 4 cm square: across is reachable and closes, along a side is neither.
    let sq = vec![[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]];
    assert!(naive_reachable(
        &sq,
        [0.02, 0.0],
        [0.02, 0.04],
        0.0,
        0.08,
        0.02
    ));
    assert!(naive_antipodal(&sq, [0.02, 0.0], [0.02, 0.04], 0.5));
    assert!(!naive_reachable(
        &sq,
        [0.01, 0.0],
        [0.03, 0.0],
        0.0,
        0.08,
        0.02
    ));
    assert!(!naive_reachable(
        &sq,
        [0.02, 0.0],
        [0.02, 0.04],
        0.0,
        0.03,
        0.02
    ));
    assert!(!naive_antipodal(&sq, [0.0, 0.01], [0.04, 0.035], 0.5));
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
        // The paper's method alone: the relaxed pass (a product fallback) is off.
        let strict = PlannerSettings {
            relax: false,
            ..PlannerSettings::default()
        };
        let plan = planner.plan(&object, &strict).unwrap();
        let Some(grasp) = plan.grasps.first() else {
            eprintln!("{}: no grasp ({:?})", shape.name, plan.reason);
            continue;
        };
        // Check the grasp independently of the planner: reachability by brute force against
        // the polygon as given, closure by Nguyen's test on the contour's own edge normals.
        let contacts: Vec<usize> = grasp.contacts.iter().map(|c| c.index).collect();
        let (a, b) = (
            point(&grasp.contacts[0].point),
            point(&grasp.contacts[1].point),
        );
        let reachable = naive_reachable(&shape.contour, a, b, 0.0, 0.08, 0.02);
        let closure = naive_antipodal(&shape.contour, a, b, 0.5);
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
    let shape = Shape::new(ShapeKind::Ellipse, 0.06, 0.6, 0.3, [0.0, 0.0], 500);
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
    assert_eq!(filtered.stages.points, 500);
    assert_eq!(brute.stages.valid_points, 500);
    assert!(filtered.stages.valid_points < 500);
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
fn a_model_that_does_not_fit_its_own_settings_is_refused() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let mut edited = model.clone();
    edited.features.scales.pop();
    let err = Planner::new(&edited, hand.as_ref())
        .unwrap_err()
        .to_string();
    assert!(err.contains("model"), "{err}");
    let other = Registry::default()
        .build("parallel_jaw", &serde_json::json!({"max_aperture": 0.05}))
        .unwrap();
    assert!(
        Planner::new(&model, other.as_ref()).is_ok(),
        "same plugin, other parameters: fine"
    );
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
    let grasp_synth::geometry::Object::Contour(object) = &mut exs[1].object else {
        unreachable!("2D examples")
    };
    object.contour[4][0] = f64::NAN;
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
        // The set tree's fast evaluation (cosines, features read on demand) admits exactly
        // what the tree admits on the full feature vectors.
        let admitted: Vec<usize> = sets
            .sets
            .chunks(2)
            .enumerate()
            .filter(|(_, set)| {
                model
                    .set_tree
                    .predict_class(&surface.global_features(set).values)
                    == 1
            })
            .map(|(k, _)| k)
            .collect();
        let mut ranked: Vec<usize> = full.ranked.iter().map(|r| r.set).collect();
        ranked.sort_unstable();
        assert_eq!(ranked, admitted, "{kind:?}");
        for r in &full.ranked {
            let set = &sets.sets[r.set * 2..r.set * 2 + 2];
            let all = model
                .good_sets
                .nearest(&surface.global_features(set).values, usize::MAX)
                .unwrap();
            assert!((all[0].distance - r.distance).abs() < 1e-9);
            // Examples at the same distance (two circles) may be named either way.
            assert!(all.iter().any(|nb| nb.id == r.nearest_example && (nb.distance - r.distance).abs() < 1e-9));
        }
        for keep in [1, 5, 32] {
            let head = planner.set_selection(&surface, &sets.sets, &settings, Some(keep));
            assert_eq!(head.admitted, full.admitted);
            let n = keep.min(full.admitted);
            assert_eq!(head.ranked, full.ranked[..n], "{kind:?} keep {keep}");
            assert_eq!(head.complete, n == full.admitted);
        }
    }
}

#[test]
fn when_the_strict_pass_finds_nothing_the_relaxed_pass_answers_and_says_why() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    let mut rng = SplitMix64::new(5);
    let strict_settings = PlannerSettings {
        relax: false,
        ..PlannerSettings::default()
    };
    let mut relaxations = 0;
    for k in 0..16 {
        // Crescents (never shown) and, to be sure to meet an empty strict pass, on half of
        // them a threshold of 1.0, which only points in a pure "valid" leaf reach.
        let shape = Shape::random(ShapeKind::Crescent, &mut rng, 300);
        let object = ObjectInput {
            contour: shape.contour.clone(),
            center_of_mass: None,
        };
        let threshold = if k % 2 == 0 { 0.3 } else { 1.0 };
        let strict = planner
            .plan(
                &object,
                &PlannerSettings {
                    point_threshold: threshold,
                    ..strict_settings.clone()
                },
            )
            .unwrap();
        let relaxed = planner
            .plan(
                &object,
                &PlannerSettings {
                    point_threshold: threshold,
                    ..PlannerSettings::default()
                },
            )
            .unwrap();
        if !strict.grasps.is_empty() {
            assert_eq!(relaxed.grasps, strict.grasps);
            assert!(relaxed.relaxed.is_none());
            continue;
        }
        let why = strict.reason.clone().expect("an empty plan says why");
        if relaxed.grasps.is_empty() {
            assert_eq!(relaxed.reason, strict.reason);
            continue;
        }
        relaxations += 1;
        assert_eq!(relaxed.relaxed, Some(why));
        assert!(relaxed.reason.is_none());
        // The relaxed pass kept a quarter of the points.
        assert_eq!(
            relaxed.stages.valid_points,
            (0.25 * relaxed.stages.points as f64).ceil() as usize
        );
    }
    assert!(relaxations > 0, "no strict pass came back empty");
}

#[test]
fn when_the_most_probable_points_reach_nothing_points_spread_over_the_object_do() {
    // A threshold no point reaches, and a relaxed pass keeping only the 2 most probable
    // points of each contour: where those 2 are not a reachable pair, the last resort
    // spreads as many points as the budget allows (all of a 256–512 point contour up to
    // 316) over it and answers, saying the strict pass found nothing.
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    let settings = PlannerSettings {
        point_threshold: 1.0,
        relaxed_fraction: 0.001,
        ..PlannerSettings::default()
    };
    let mut rng = SplitMix64::new(9);
    let mut spread = 0;
    for _ in 0..8 {
        let shape = Shape::random(ShapeKind::Crescent, &mut rng, 300);
        let object = ObjectInput {
            contour: shape.contour.clone(),
            center_of_mass: None,
        };
        let plan = planner.plan(&object, &settings).unwrap();
        let Some(strict) = &plan.strict_stages else {
            continue;
        };
        assert!(plan.relaxed.is_some());
        if plan.stages.valid_points > 2 {
            spread += 1;
            assert!(!plan.grasps.is_empty());
            assert!(strict.valid_points < plan.stages.valid_points);
            assert_eq!(plan.stages.valid_points, plan.stages.points.min(316));
        }
    }
    assert!(
        spread > 0,
        "no plan came from points spread over the object"
    );
}

#[test]
fn a_parallel_step_2_finds_the_sets_of_a_plain_double_loop_in_the_same_order() {
    let hand = jaw();
    let model = model(hand.as_ref());
    let planner = Planner::new(&model, hand.as_ref()).unwrap();
    // 400 points, all valid: C(400, 2) = 79,800 sets, enough for the parallel path.
    let shape = Shape::new(ShapeKind::Star, 0.05, 1.0, 0.1, [0.0, 0.0], 400);
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    let surface = planner.surface(&object).unwrap();
    let valid: Vec<usize> = (0..surface.len()).collect();
    let out = planner.set_enumeration(&surface, &valid, u64::MAX);
    let span = hand.span();
    let mut expected = Vec::new();
    let mut candidates = 0u64;
    for i in 0..valid.len() {
        for j in i + 1..valid.len() {
            if surface.distance(i, j) > span {
                continue;
            }
            candidates += 1;
            if hand.reachable(&surface, &[i, j]) {
                expected.extend([i, j]);
            }
        }
    }
    assert!(expected.len() > 1000, "{} reachable", expected.len() / 2);
    assert_eq!(out.candidates, candidates);
    assert_eq!(out.sets, expected);
    assert_eq!(out.coverage, 1.0);
    assert!(!out.truncated && !out.timed_out);
    // max_sets still stops it, and says so.
    let cut = planner.set_enumeration(&surface, &valid, 1000);
    assert!(cut.truncated && cut.candidates == 1000 && cut.coverage < 1.0);
}

#[test]
fn a_training_whose_request_is_gone_stops_and_one_never_cancelled_is_unchanged() {
    use grasp_synth::cancel::Cancel;
    use grasp_synth::training::{TrainingError, train_until};
    let hand = jaw();
    let shown = examples(hand.as_ref(), 40, 11);
    let cancel = Cancel::default();
    cancel.cancel();
    let stopped = train_until(
        hand.as_ref(),
        "default",
        &shown,
        &TrainingSettings::default(),
        &cancel,
    );
    assert_eq!(stopped.unwrap_err(), TrainingError::Cancelled);
    let never = train_until(
        hand.as_ref(),
        "default",
        &shown,
        &TrainingSettings::default(),
        &Cancel::never(),
    )
    .unwrap();
    let plain = model(hand.as_ref());
    assert_eq!(
        serde_json::to_string(&never).unwrap(),
        serde_json::to_string(&plain).unwrap()
    );
}

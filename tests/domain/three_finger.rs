//! The three-finger hand: step 4 follows the operator's finger posture; a plan with no force
//! closure in the strict pass looks past the point filter.

use grasp_synth::geometry::{FeatureSettings, Object, Sampling, Surface};
use grasp_synth::hands::{Configuration, Hand, ThreeFinger, ThreeFingerParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{
    COMPOUNDS, SOLIDS, Solid, THREE_FINGER_SCALE, sample_cloud, scripted_examples_3d,
};
use grasp_synth::training::{TrainingSettings, train};

/// How curled a configuration's fingers are: the sum of the distal joints.
fn curl(c: &Configuration) -> f64 {
    ["thumb_distal", "finger1_distal", "finger2_distal"]
        .iter()
        .map(|j| c.joints[*j])
        .sum()
}

/// The four solids at the three-finger hand's scale.
fn scaled_solids() -> Vec<Solid> {
    SOLIDS
        .iter()
        .map(|s| s.scaled(THREE_FINGER_SCALE))
        .collect()
}

fn surface(object: &Object) -> Surface {
    Surface::from_input(object, &Sampling::default(), &FeatureSettings::default()).unwrap()
}

#[test]
fn step_4_follows_the_operators_finger_posture() {
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE).unwrap();
    let solids = scaled_solids();
    // Examples and plans on spheres of different sizes and poses: joint values compare
    // across objects of one kind (a box's grasps have other joint values than a sphere's
    // whatever the posture).
    let base = scripted_examples_3d(&hand, &solids[..1], 14, 1200, 11);
    assert!(base.len() >= 12, "{} examples", base.len());
    let mut rng = SplitMix64::new(12);
    let unseen: Vec<Object> = (0..4)
        .map(|_| {
            Object::Cloud(
                sample_cloud(
                    solids[0].random_like(&mut rng),
                    3000,
                    0.0005,
                    None,
                    &mut rng,
                )
                .input,
            )
        })
        .collect();
    let settings = PlannerSettings {
        top_k: 2,
        ..PlannerSettings::default()
    };
    // The operator always curls the fingers as much (sign +1) or as little (−1) as the
    // grasp allows.
    let mut chosen_curl = Vec::new();
    for sign in [1.0, -1.0] {
        let mut examples = base.clone();
        for ex in &mut examples {
            let s = surface(&ex.object);
            let contacts: Vec<usize> = ex
                .contacts
                .iter()
                .map(|&c| s.index_of_source(c).unwrap())
                .collect();
            let best = hand
                .configurations(&s, &contacts)
                .into_iter()
                .max_by(|a, b| (sign * curl(a)).total_cmp(&(sign * curl(b))))
                .expect("the operator's grasps are reachable");
            ex.joints = Some(best.joints);
        }
        let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
        let planner = Planner::new(&model, &hand).unwrap();
        let (mut on_side, mut total, mut sum) = (0, 0, 0.0);
        for object in &unseen {
            let plan = planner.plan(object, &settings).unwrap();
            assert!(!plan.grasps.is_empty(), "{:?}", plan.reason);
            let s = planner.surface(object).unwrap();
            for g in &plan.grasps {
                let contacts: Vec<usize> = g.contacts.iter().map(|c| c.index).collect();
                let all = hand.configurations(&s, &contacts);
                assert_eq!(all.len(), g.explanation.configurations_considered);
                let mean = all.iter().map(curl).sum::<f64>() / all.len() as f64;
                let c = curl(&g.configuration);
                // Strictly on the operator's side of the mean, or every option alike.
                if sign * (c - mean) > 1e-9 || all.iter().all(|a| (curl(a) - c).abs() < 1e-9) {
                    on_side += 1;
                }
                total += 1;
                sum += c;
            }
        }
        assert!(
            on_side * 4 >= total * 3,
            "sign {sign}: {on_side} of {total} grasps on the operator's side"
        );
        chosen_curl.push(sum / total as f64);
    }
    assert!(
        chosen_curl[0] > chosen_curl[1] + 0.1,
        "mean curl {:.3} (curled operator) against {:.3} (extended)",
        chosen_curl[0],
        chosen_curl[1]
    );
}

/// A three-finger hand holds only in force closure: when the strict pass's grasps are not
/// (the point filter, learned on the primitives, admits points of an everyday object where
/// three fingertips find none: a mug, a bottle or a hammer here, depending on the cloud), the planner looks past the filter and returns a
/// force-closure grasp from the relaxed pass (`stages.relaxed_for_closure`); otherwise it
/// keeps the strict pass's grasps.
#[test]
fn a_three_finger_plan_with_no_force_closure_in_the_strict_pass_looks_past_the_filter() {
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE).unwrap();
    let solids = scaled_solids();
    let examples = scripted_examples_3d(&hand, &solids, 6, 1200, 21);
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
    let planner = Planner::new(&model, &hand).unwrap();
    let strict_only = PlannerSettings {
        relax: false,
        ..PlannerSettings::default()
    };
    let mut rng = SplitMix64::new(22);
    let mu = PlannerSettings::default().mu;
    let mut looked_past = 0;
    for solid in COMPOUNDS.iter().chain(&COMPOUNDS).copied() {
        let object = Object::Cloud(sample_cloud(solid, 2000, 0.0005, None, &mut rng).input);
        let s = planner.surface(&object).unwrap();
        let closure = |plan: &grasp_synth::planning::Plan| {
            plan.grasps.first().is_some_and(|g| {
                let set: Vec<usize> = g.contacts.iter().map(|c| c.index).collect();
                s.force_closure(&set, mu)
            })
        };
        let strict = planner.plan(&object, &strict_only).unwrap();
        let plan = planner.plan(&object, &PlannerSettings::default()).unwrap();
        eprintln!(
            "{solid:?}: strict {} grasps, closure {}; default closure {}, relaxed_for_closure {}",
            strict.grasps.len(),
            closure(&strict),
            closure(&plan),
            plan.stages.relaxed_for_closure
        );
        let contacts = |plan: &grasp_synth::planning::Plan| -> Vec<Vec<usize>> {
            let set =
                |g: &grasp_synth::planning::Grasp| g.contacts.iter().map(|c| c.index).collect();
            plan.grasps.iter().map(set).collect()
        };
        if plan.stages.relaxed_for_closure {
            looked_past += 1;
            // Only from a strict pass with grasps and no force closure, and only for one.
            assert!(!strict.grasps.is_empty() && !closure(&strict), "{solid:?}");
            assert!(closure(&plan), "{solid:?}");
            assert!(plan.relaxed.is_none() && !plan.stages.relaxed_for_lever);
            let counts = plan
                .strict_stages
                .as_ref()
                .expect("the strict pass's counts");
            assert_eq!(counts.valid_points, strict.stages.valid_points);
            assert_eq!(counts.reachable_sets, strict.stages.reachable_sets);
        } else if !strict.grasps.is_empty() && !plan.stages.relaxed_for_lever {
            // Kept: the strict pass's very grasps.
            assert_eq!(contacts(&plan), contacts(&strict), "{solid:?}");
            assert!(plan.strict_stages.is_none(), "{solid:?}");
        }
    }
    assert!(looked_past >= 1, "no plan looked past the filter");
}

/// Never a set the planner judges open before one it judges force closure: with friction
/// low enough (μ 0.2) that no contact's cone survives its normal spread on a noisy sphere,
/// no set is robust force closure, and examples that teach open sets rank open sets
/// first; a set force closure by the estimated normals lies past the first ones ranked,
/// and a hand that holds only in force closure must find it there.
#[test]
fn a_three_finger_plan_puts_a_set_it_judges_force_closure_before_open_ones_it_ranks_higher() {
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE).unwrap();
    let sphere = scaled_solids()[0];
    let mu = 0.2;
    let mut rng = SplitMix64::new(31);
    // The operator shows grasps the hand reaches that are not force closure (three
    // contacts on one side).
    let mut examples = Vec::new();
    for _ in 0..8 {
        let cloud = sample_cloud(sphere, 1500, 0.0005, None, &mut rng).input;
        let object = Object::Cloud(cloud);
        let s = surface(&object);
        for _ in 0..20_000 {
            let set: Vec<usize> = (0..3).map(|_| rng.below(s.len())).collect();
            if set[0] != set[1]
                && set[1] != set[2]
                && set[0] != set[2]
                && hand.reachable(&s, &set)
                && !s.force_closure(&set, mu)
            {
                let contacts = set.iter().map(|&i| s.source_index(i)).collect();
                examples.push(grasp_synth::training::TrainingExample {
                    id: examples.len() as i64,
                    object: object.clone(),
                    contacts,
                    joints: None,
                    label: grasp_synth::training::Label::Good,
                    task: "default".into(),
                });
                break;
            }
        }
    }
    assert_eq!(examples.len(), 8, "an open reachable set on each cloud");
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
    let planner = Planner::new(&model, &hand).unwrap();
    // (On a sphere the point filter admits nothing: the relaxed pass plans.)
    let settings = PlannerSettings {
        top_k: 1,
        mu,
        ..PlannerSettings::default()
    };
    for _ in 0..4 {
        let object = Object::Cloud(sample_cloud(sphere, 1500, 0.0005, None, &mut rng).input);
        let plan = planner.plan(&object, &settings).unwrap();
        let s = planner.surface(&object).unwrap();
        let g = plan
            .grasps
            .first()
            .unwrap_or_else(|| panic!("no grasp: {:?} {:?}", plan.stages, plan.reason));
        let set: Vec<usize> = g.contacts.iter().map(|c| c.index).collect();
        assert!(
            !g.quality.force_closure,
            "robust closure at μ {mu}: {set:?}"
        );
        assert!(
            s.force_closure(&set, mu),
            "{set:?}: open, with {} reachable sets",
            plan.stages.reachable_sets
        );
    }
}

//! The three-finger hand: step 4 follows the operator's finger posture.

use grasp_synth::geometry::{FeatureSettings, Object, Sampling, Surface};
use grasp_synth::hands::{Configuration, Hand, ThreeFinger, ThreeFingerParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{SOLIDS, Solid, THREE_FINGER_SCALE, sample_cloud, scripted_examples_3d};
use grasp_synth::training::{TrainingSettings, train};

/// How curled a configuration's fingers are: the sum of the distal joints.
fn curl(c: &Configuration) -> f64 {
    ["thumb_distal", "finger1_distal", "finger2_distal"]
        .iter()
        .map(|j| c.joints[*j])
        .sum()
}

fn surface(object: &Object) -> Surface {
    Surface::from_input(object, &Sampling::default(), &FeatureSettings::default()).unwrap()
}

#[test]
fn step_4_follows_the_operators_finger_posture() {
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE).unwrap();
    let solids: Vec<Solid> = SOLIDS
        .iter()
        .map(|s| s.scaled(THREE_FINGER_SCALE))
        .collect();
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

//! One plan on a 20,000-point cloud with the 3D parallel jaw, stage by stage, beside the
//! brute-force variant (no point filter) in the same run:
//! `cargo run --release --features dev-tools --example profile_cloud [points] [solid 0-3]`; `TREE=1` prints the
//! point tree, `RATIO=r` trains with r negative points per positive (default 5), `EXTENDED=0`
//! without the extended local features, `HAND=three` with the three-finger hand.

use grasp_synth::hands::{Hand, ParallelJaw, ParallelJawParams, ThreeFinger, ThreeFingerParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{SOLIDS, Solid, THREE_FINGER_SCALE, sample_cloud, scripted_examples_3d};
use grasp_synth::training::{TrainingSettings, train};
use std::time::Instant;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let points = args.first().copied().unwrap_or(20_000);
    let three = std::env::var("HAND").is_ok_and(|h| h == "three");
    // The three-finger hand holds objects of a hand's size: the solids 1.8 times as large.
    let scale = if three { THREE_FINGER_SCALE } else { 1.0 };
    let solids: Vec<Solid> = SOLIDS.iter().map(|s| s.scaled(scale)).collect();
    let solid = solids[args.get(1).copied().unwrap_or(0) % SOLIDS.len()];
    let hand: Box<dyn Hand> = if three {
        Box::new(ThreeFinger::new(ThreeFingerParams::EXAMPLE).expect("valid"))
    } else {
        Box::new(ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).expect("valid"))
    };
    let hand = hand.as_ref();
    let t = Instant::now();
    let examples = scripted_examples_3d(hand, &solids[1..], 10, 1500, 5);
    let ratio: f64 = std::env::var("RATIO")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5.0);
    let extended = std::env::var("EXTENDED").map_or(true, |v| v != "0");
    let settings = TrainingSettings {
        point_negative_ratio: ratio,
        features: grasp_synth::geometry::FeatureSettings {
            extended,
            ..Default::default()
        },
        ..TrainingSettings::default()
    };
    let model = train(hand, "default", &examples, &settings).expect("trains");
    eprintln!(
        "{} examples, trained in {:.1?}",
        examples.len(),
        t.elapsed()
    );
    if std::env::var("TREE").is_ok() {
        eprintln!("{}", model.point_tree.to_text());
    }
    let planner = Planner::new(&model, hand).expect("same hand");
    let mut rng = SplitMix64::new(4);
    let cloud = sample_cloud(solid, points, 0.0005, None, &mut rng);
    for (name, settings) in [
        ("filtered", PlannerSettings::default()),
        (
            "brute force",
            PlannerSettings {
                point_filter: false,
                // C(2,048, 3) is 1.4 billion sets: the three-finger brute force is cut short.
                max_sets: if three { 1_000_000 } else { 5_000_000 },
                ..PlannerSettings::default()
            },
        ),
    ] {
        let t = Instant::now();
        let plan = planner.plan(&cloud.input, &settings).expect("valid cloud");
        println!(
            "{} {name}: {:.1?}; z {} z' {} candidates {} reachable {} relaxed {} grasp {}; µs {:?}",
            solid.name(),
            t.elapsed(),
            plan.stages.points,
            plan.stages.valid_points,
            plan.stages.candidate_sets,
            plan.stages.reachable_sets,
            plan.relaxed.is_some(),
            plan.grasps.first().map_or("none".to_string(), |g| format!(
                "force closure {}",
                g.quality.force_closure
            )),
            plan.timings_us
        );
        if let Some(r) = &plan.relaxed {
            println!("  strict pass: {r:?}; {:?}", plan.strict_stages);
        }
    }
}

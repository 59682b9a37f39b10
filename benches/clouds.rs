//! 3D planning speed: a plan with the 3D parallel jaw on a 20,000-point cloud of a box (the
//! service thins it on a voxel grid first), beside the brute-force variant (no point filter)
//! in the same run. The model is trained on 30 scripted examples on the other solids.

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_synth::hands::{ParallelJaw, ParallelJawParams, ThreeFinger, ThreeFingerParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{SOLIDS, Solid, THREE_FINGER_SCALE, sample_cloud, scripted_examples_3d};
use grasp_synth::training::{TrainingSettings, train};
use std::hint::black_box;
use std::time::Duration;

fn benches(c: &mut Criterion) {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).expect("valid");
    let trained_on = [SOLIDS[0], SOLIDS[2], SOLIDS[3]];
    let examples = scripted_examples_3d(&hand, &trained_on, 10, 1500, 5);
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).expect("trains");
    let planner = Planner::new(&model, &hand).expect("same hand");
    let solid = Solid::Cuboid {
        size: [0.05, 0.04, 0.06],
    };
    let cloud = sample_cloud(solid, 20_000, 0.0005, None, &mut SplitMix64::new(4));
    let filtered = PlannerSettings::default();
    let brute = PlannerSettings {
        point_filter: false,
        ..PlannerSettings::default()
    };
    let p = planner.plan(&cloud.input, &filtered).expect("valid cloud");
    let b = planner.plan(&cloud.input, &brute).expect("valid cloud");
    eprintln!(
        "20,000 points -> z = {}: z' = {} (relaxed: {}), candidates {} (brute force {}, truncated {}), reachable {} (brute force {})",
        p.stages.points,
        p.stages.valid_points,
        p.relaxed.is_some(),
        p.stages.candidate_sets,
        b.stages.candidate_sets,
        b.stages.truncated,
        p.stages.reachable_sets,
        b.stages.reachable_sets
    );
    let mut g = c.benchmark_group("plan_3d");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    g.bench_function("parallel_jaw_20000_points", |bch| {
        bch.iter(|| planner.plan(black_box(&cloud.input), &filtered))
    });
    g.measurement_time(Duration::from_secs(20));
    g.bench_function("parallel_jaw_20000_points_brute_force", |bch| {
        bch.iter(|| planner.plan(black_box(&cloud.input), &brute))
    });
    g.finish();
    three_finger(c);
}

/// The three-finger hand on a 20,000-point cloud of a box 1.8 times as large (a hand-sized
/// object), trained on the other solids at that scale. Its brute force is cut at one million
/// sets of the 1.4 billion: the ratio is a lower bound.
fn three_finger(c: &mut Criterion) {
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE).expect("valid");
    let trained_on: Vec<Solid> = [SOLIDS[0], SOLIDS[2], SOLIDS[3]]
        .iter()
        .map(|s| s.scaled(THREE_FINGER_SCALE))
        .collect();
    let examples = scripted_examples_3d(&hand, &trained_on, 10, 1500, 5);
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).expect("trains");
    let planner = Planner::new(&model, &hand).expect("same hand");
    let cloud = sample_cloud(
        SOLIDS[1].scaled(THREE_FINGER_SCALE),
        20_000,
        0.0005,
        None,
        &mut SplitMix64::new(4),
    );
    let filtered = PlannerSettings::default();
    let brute = PlannerSettings {
        point_filter: false,
        max_sets: 1_000_000,
        ..PlannerSettings::default()
    };
    let p = planner.plan(&cloud.input, &filtered).expect("valid cloud");
    eprintln!(
        "three_finger: z = {}, z' = {} (relaxed: {}), candidates {}, reachable {}, force closure {:?}",
        p.stages.points,
        p.stages.valid_points,
        p.relaxed.is_some(),
        p.stages.candidate_sets,
        p.stages.reachable_sets,
        p.grasps.first().map(|g| g.quality.force_closure)
    );
    let mut g = c.benchmark_group("plan_3d");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(15));
    g.bench_function("three_finger_20000_points", |bch| {
        bch.iter(|| planner.plan(black_box(&cloud.input), &filtered))
    });
    g.bench_function("three_finger_20000_points_brute_force_1m_sets", |bch| {
        bch.iter(|| planner.plan(black_box(&cloud.input), &brute))
    });
    g.finish();
}

criterion_group!(clouds, benches);
criterion_main!(clouds);

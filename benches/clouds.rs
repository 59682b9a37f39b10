//! 3D planning speed: a plan with the 3D parallel jaw on a 20,000-point cloud of a box (the
//! service thins it on a voxel grid first), beside the brute-force variant (no point filter)
//! in the same run. The model is trained on 30 scripted examples on the other solids.
//! `three_finger_real`: the three-finger hand on the real-mesh eval's clouds (trained on the
//! other objects' operator grasps, as `grasp-synth eval --real` does), and its step 2 with
//! and without the trig-free screens in front of the exact tests, in the same run.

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

/// Objects of the real-mesh set planned by `three_finger_real`: the slowest of the eval and
/// some typical ones.
const REAL_OBJECTS: [&str; 6] = [
    "bread",
    "gso_white_bowl",
    "gso_porcelain_ramekin",
    "milk",
    "ycb_mustard_bottle",
    "ycb_sugar_box",
];

fn three_finger_real(c: &mut Criterion) {
    use grasp_synth::eval::real::{RealSettings, leave_out, operator_examples_all};
    use grasp_synth::geometry::{Support, Surface, Vec3};
    use grasp_synth::sim::mesh::{load_objects, objects_dir};
    let objects = load_objects(&objects_dir()).expect("the committed meshes load");
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE).expect("valid");
    let settings = RealSettings::full(1);
    let mut rng = SplitMix64::new(1);
    let shown = operator_examples_all(&hand, &objects, &settings, &mut rng);
    let mut g = c.benchmark_group("three_finger_real");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(4));
    for name in REAL_OBJECTS {
        let target = objects
            .iter()
            .position(|o| o.name == name)
            .expect("a committed object");
        let object = &objects[target];
        let model = train(
            &hand,
            "default",
            &leave_out(&shown, target),
            &settings.training(),
        )
        .expect("trains");
        let planner = Planner::new(&model, &hand).expect("same hand");
        let mut full = object.full_cloud(settings.full_points, settings.noise, false, &mut rng);
        let (lo, hi) = object.bounds();
        let at = (lo + hi) * 0.5 + Vec3::new(0.3, -0.1, 0.35);
        let mut view = object.view(
            at,
            settings.view_spacing,
            settings.noise,
            settings.view_points,
            false,
            &mut rng,
        );
        for (mode, cloud) in [("full", &mut full), ("view", &mut view)] {
            cloud.input.support = Some(Support::Plane([0.0, 0.0, 1.0, 0.0]));
            let input = &cloud.input;
            g.bench_function(format!("plan/{name}/{mode}"), |bch| {
                bch.iter(|| planner.plan(black_box(input), &PlannerSettings::default()))
            });
        }
        if name == "ycb_mustard_bottle" {
            // Step 2 alone on the full cloud's valid points: every triple, screened or not.
            let defaults = PlannerSettings::default();
            let surface = planner
                .surface_with(&full.input, defaults.mirror_hidden_side)
                .expect("valid cloud");
            // As many valid points as the planner keeps (67 give 47,905 triples), every
            // k-th of them (the planner spreads them over the surface).
            let valid = planner
                .point_filter(&surface, true, defaults.point_threshold)
                .valid;
            let valid: Vec<usize> = valid
                .iter()
                .step_by(valid.len().div_ceil(67).max(1))
                .copied()
                .collect();
            let Surface::Cloud(cloud) = &surface else {
                unreachable!("a cloud")
            };
            let mut triples = Vec::new();
            for (i, &a) in valid.iter().enumerate() {
                for (j, &b) in valid.iter().enumerate().skip(i + 1) {
                    for &c in &valid[j + 1..] {
                        triples.push([a, b, c]);
                    }
                }
            }
            eprintln!("three_finger_real step 2: {} triples", triples.len());
            for (label, screened) in [("screened", true), ("exact_only", false)] {
                g.bench_function(format!("step2/{name}/{label}"), |bch| {
                    bch.iter(|| {
                        triples
                            .iter()
                            .filter(|t| {
                                !hand
                                    .solve_screened(cloud, black_box(&t[..]), true, screened)
                                    .is_empty()
                            })
                            .count()
                    })
                });
            }
        }
    }
    g.finish();
}

criterion_group!(clouds, benches, three_finger_real);
criterion_main!(clouds);

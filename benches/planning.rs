//! Planning and training speed: a plan on a 1,000-point contour with and without the point
//! filter (the reduction shows as their ratio), and training on 40 examples. The model keeps
//! all 1,000 samples (z = 1,000, as issue 2 specified); the default sampling, which caps z at
//! 512, is measured beside it.

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::sim::{benchmark_scene, full_resolution_training};
use grasp_synth::training::{TrainingSettings, train};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let (hand, examples, object) = benchmark_scene();
    let settings = full_resolution_training();
    let model = train(&hand, "default", &examples, &settings).expect("training works");
    let planner = Planner::new(&model, &hand).expect("same hand");
    let default_model =
        train(&hand, "default", &examples, &TrainingSettings::default()).expect("training works");
    let default_planner = Planner::new(&default_model, &hand).expect("same hand");
    let filtered = PlannerSettings::default();
    let brute = PlannerSettings {
        point_filter: false,
        ..PlannerSettings::default()
    };
    let p = planner.plan(&object, &filtered).expect("valid object");
    let b = planner.plan(&object, &brute).expect("valid object");
    eprintln!(
        "plan z = {}: z' = {}, candidate sets {} (brute force {}), reachable {} (brute force {}), r = {:.1}",
        p.stages.points,
        p.stages.valid_points,
        p.stages.candidate_sets,
        b.stages.candidate_sets,
        p.stages.reachable_sets,
        b.stages.reachable_sets,
        p.stages.reduction.unwrap_or(f64::NAN)
    );

    let mut g = c.benchmark_group("plan");
    g.bench_function("plan_z1000", |bch| {
        bch.iter(|| planner.plan(black_box(&object), &filtered))
    });
    g.bench_function("plan_1000_vertices_default_sampling", |bch| {
        bch.iter(|| default_planner.plan(black_box(&object), &filtered))
    });
    g.sample_size(10);
    g.bench_function("plan_z1000_brute_force", |bch| {
        bch.iter(|| planner.plan(black_box(&object), &brute))
    });
    g.finish();

    let mut g = c.benchmark_group("train");
    g.sample_size(20);
    g.bench_function("train_40_examples", |bch| {
        bch.iter(|| train(&hand, "default", black_box(&examples), &settings))
    });
    g.finish();
}

criterion_group!(planning, benches);
criterion_main!(planning);

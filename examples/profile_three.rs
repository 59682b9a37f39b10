//! The three-finger hand on the real-mesh eval's clouds, stage by stage: the eval's protocol
//! (the operator's grasps on the other objects, drawn after the jaw's as the eval draws
//! them, so that the models are the eval's), then each named object's rows planned — the
//! eval's own clouds (`eval::real::row_seed`, the three-finger hand's rows), full clouds,
//! views with a center and views without — with each plan's stage times and counts.
//! `cargo run --release --features dev-tools --example profile_three -- [names,comma,separated] [plans]`
//! (all objects, 2 plans each, by default); `MODES=view` (or `full`, `view+com`, comma
//! separated) picks the rows; `REPEAT=n` plans each cloud n more times first, for a
//! profiler; `SHEETS=0` trains (and so plans) without thin walls kept apart; `DETAIL=1`
//! prints each plan's first grasp judged on the mesh, contact by contact.
use grasp_synth::eval::real::{
    RealSettings, leave_out, operator_examples_all, pressed, row_cloud, row_seed,
};
use grasp_synth::hands::{ParallelJaw, ParallelJawParams, ThreeFinger, ThreeFingerParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::training::train;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> = args
        .first()
        .filter(|a| !a.is_empty() && *a != "all")
        .map(|a| a.split(',').collect())
        .unwrap_or_default();
    let plans: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(2);
    let objects = load_objects(&objects_dir())?;
    let hand = ThreeFinger::new(ThreeFingerParams::EXAMPLE)?;
    let modes = std::env::var("MODES").unwrap_or_else(|_| "full,view+com,view".into());
    let modes: Vec<&str> = modes.split(',').collect();
    let settings = RealSettings::full(1);
    let mut rng = SplitMix64::new(1);
    // The eval draws the jaw's operator grasps first, from the same stream.
    let jaw = ParallelJaw::new(ParallelJawParams::FRANKA)?;
    operator_examples_all(&jaw, &objects, &settings, &mut rng);
    let shown = operator_examples_all(&hand, &objects, &settings, &mut rng);
    let repeat: usize = std::env::var("REPEAT")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(0);
    let mut times = Vec::new();
    for (target, object) in objects.iter().enumerate() {
        if !names.is_empty() && !names.contains(&object.name.as_str()) {
            continue;
        }
        let examples = leave_out(&shown, target);
        let mut training = settings.training();
        training.features.sheets &= std::env::var("SHEETS").map_or(true, |v| v != "0");
        let model = train(&hand, "default", &examples, &training)?;
        let planner = Planner::new(&model, &hand)?;
        for mode_index in 0..3 {
            // The eval's own rows (`eval::real::row_seed`, the three-finger hand is hand 1).
            let mode = ["full", "view+com", "view"][mode_index];
            if !modes.contains(&mode) {
                continue;
            }
            let mut rng = SplitMix64::new(row_seed(settings.seed, 1, target, mode_index));
            for k in 0..plans {
                let cloud = row_cloud(object, &settings, mode, k, &mut rng);
                // REPEAT=n plans each cloud n more times first (for a profiler).
                for _ in 0..repeat {
                    planner.plan(&cloud.input, &PlannerSettings::default())?;
                }
                let t = Instant::now();
                let plan = planner.plan(&cloud.input, &PlannerSettings::default())?;
                let ms = t.elapsed().as_secs_f64() * 1e3;
                times.push(ms);
                let s = &plan.stages;
                let us = &plan.timings_us;
                println!(
                    "{:<24} {mode} #{k}: {ms:6.1} ms | surface {:>6} filter {:>6} sets {:>7} select {:>7} config {:>7} µs | z {} z' {} cand {} reach {} admit {} relaxed {} grasps {}",
                    object.name,
                    us.surface,
                    us.point_filter,
                    us.set_enumeration,
                    us.set_selection,
                    us.hand_configuration,
                    s.points,
                    s.valid_points,
                    s.candidate_sets,
                    s.reachable_sets,
                    s.admitted_sets,
                    plan.relaxed.is_some(),
                    plan.grasps.len(),
                );
                if std::env::var("DETAIL").is_ok_and(|v| v == "1") {
                    for g in plan.grasps.iter().take(1) {
                        let v3 = |v: &[f64]| grasp_synth::geometry::Vec3::new(v[0], v[1], v[2]);
                        let points = pressed(g);
                        println!(
                            "    first grasp: flagged {} confidence {:.2}, on the mesh {}",
                            g.quality.force_closure,
                            g.quality.confidence,
                            object.force_closure(&points, 0.5)
                        );
                        for c in &g.contacts {
                            let p = v3(&c.point);
                            let (q, n) = object.nearest(p);
                            let e = v3(&c.normal);
                            println!(
                                "      at {:.3?}: {:.1} mm off the mesh, normal {:.0}° off the mesh's, seen {}",
                                c.point,
                                (q - p).length() * 1e3,
                                e.dot(n).clamp(-1.0, 1.0).acos().to_degrees(),
                                c.observed
                            );
                        }
                    }
                }
            }
        }
    }
    if times.is_empty() {
        println!("no plans: no object of that name (see tests/data/objects)");
        return Ok(());
    }
    times.sort_by(f64::total_cmp);
    let q = |f: f64| times[((times.len() as f64 * f).ceil() as usize).clamp(1, times.len()) - 1];
    println!(
        "{} plans: p50 {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        times.len(),
        q(0.5),
        q(0.95),
        q(1.0)
    );
    Ok(())
}

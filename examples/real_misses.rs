//! Why the 3D jaw returns no grasp on a real object: the real-mesh eval's protocol (train
//! on the other objects' operator grasps) for the objects named, printing each plan's stage
//! counts and reason, and the same cloud planned without the point filter.
//! `cargo run --release --example real_misses -- gso_white_bowl,mug [seed]`.
use grasp_synth::geometry::{Object, Support};
use grasp_synth::hands::{Hand, ParallelJaw, ParallelJawParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::scripted_grasp_on;
use grasp_synth::training::{Label, TrainingExample, TrainingSettings, train};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> = args
        .first()
        .map(|a| a.split(',').collect())
        .unwrap_or_default();
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let objects = load_objects(&objects_dir())?;
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA)?;
    let table = Support::Plane([0.0, 0.0, 1.0, 0.0]);
    let mut rng = SplitMix64::new(seed);
    let mut shown = Vec::new();
    for object in &objects {
        let mut mine = Vec::new();
        for _ in 0..4 {
            let mut cloud = object.full_cloud(4000, 0.0005, false, &mut rng);
            cloud.input.support = Some(table);
            if let Some(contacts) =
                scripted_grasp_on(&hand, &cloud.input, &cloud.normals, 0.5, 1000, &mut rng)
            {
                mine.push(TrainingExample {
                    id: 0,
                    object: Object::Cloud(cloud.input),
                    contacts,
                    joints: None,
                    label: Label::Good,
                    task: "default".into(),
                });
            }
        }
        println!("{}: {} operator examples", object.name, mine.len());
        shown.push(mine);
    }
    for (target, object) in objects.iter().enumerate() {
        if !names.contains(&object.name.as_str()) {
            continue;
        }
        let mut examples: Vec<TrainingExample> = shown
            .iter()
            .enumerate()
            .filter(|&(k, _)| k != target)
            .flat_map(|(_, e)| e.iter().cloned())
            .collect();
        for (i, e) in examples.iter_mut().enumerate() {
            e.id = i as i64 + 1;
        }
        let model = train(&hand, "default", &examples, &TrainingSettings::default())?;
        let planner = Planner::new(&model, &hand)?;
        for k in 0..3 {
            let mut cloud = object.full_cloud(4000, 0.0005, false, &mut rng);
            cloud.input.support = Some(table);
            for (label, filter) in [("learned", true), ("no filter", false)] {
                let settings = PlannerSettings {
                    point_filter: filter,
                    ..PlannerSettings::default()
                };
                match planner.plan(&cloud.input, &settings) {
                    Ok(plan) => {
                        let s = &plan.stages;
                        println!(
                            "{} #{k} {label}: grasps {} relaxed {:?} z {} z' {} candidates {} reachable {} admitted {} reason {:?}",
                            object.name,
                            plan.grasps.len(),
                            plan.relaxed.as_ref().map(|r| format!("{:?}", r.stage)),
                            s.points,
                            s.valid_points,
                            s.candidate_sets,
                            s.reachable_sets,
                            s.admitted_sets,
                            plan.reason
                                .as_ref()
                                .map(|r| format!("{:?}: {}", r.stage, r.reason)),
                        );
                        if let Some(st) = &plan.strict_stages {
                            println!(
                                "    strict: z' {} candidates {} reachable {} admitted {}",
                                st.valid_points,
                                st.candidate_sets,
                                st.reachable_sets,
                                st.admitted_sets
                            );
                        }
                    }
                    Err(e) => println!("{} #{k} {label}: error {e}", object.name),
                }
            }
        }
    }
    let _ = hand.plugin();
    Ok(())
}

//! Why the 3D jaw returns no grasp on a real object: the real-mesh eval's protocol (train
//! on the other objects' operator grasps) for the objects named, printing each plan's stage
//! counts and reason, and the same cloud planned without the point filter. The clouds are
//! the eval's own (its rows' seeds): `MODES=full,view+com,view` picks which (`full` by
//! default).
//! `cargo run --release --features dev-tools --example real_misses -- gso_white_bowl,mug [seed]` (`SHEETS=0`:
//! trained and planned without thin walls kept apart, which the eval does by default;
//! `JUDGE=1`: each first grasp's open hand placed as the physics judge places it, and for
//! each box that overlaps the decomposition or holds cloud points, whether it overlaps the
//! true mesh, by how many whole millimetres, and how many of the cloud's points lie in it).
use grasp_synth::eval::real::{RealSettings, leave_out, operator_examples, row_cloud, row_seed};
use grasp_synth::geometry::Vec3;
use grasp_synth::hands::{ParallelJaw, ParallelJawParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::physics::{FrankaHand, JawGrasp, JudgedObject, open_boxes};
use grasp_synth::training::train;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> = args
        .first()
        .map(|a| a.split(',').collect())
        .unwrap_or_default();
    let seed: u64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let objects = load_objects(&objects_dir())?;
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA)?;
    let mut rng = SplitMix64::new(seed);
    let settings = RealSettings::full(seed);
    let mut shown = Vec::new();
    for object in &objects {
        let mine = operator_examples(&hand, object, &settings, &mut rng);
        println!("{}: {} operator examples", object.name, mine.len());
        shown.push(mine);
    }
    for (target, object) in objects.iter().enumerate() {
        if !names.contains(&object.name.as_str()) {
            continue;
        }
        let examples = leave_out(&shown, target);
        let mut training = settings.training();
        training.features.sheets &= std::env::var("SHEETS").map_or(true, |v| v != "0");
        let model = train(&hand, "default", &examples, &training)?;
        let planner = Planner::new(&model, &hand)?;
        let judged =
            (std::env::var("JUDGE").is_ok_and(|v| v == "1")).then(|| JudgedObject::new(object));
        let modes = std::env::var("MODES").unwrap_or_else(|_| "full".into());
        for (mode_index, mode) in ["full", "view+com", "view"].into_iter().enumerate() {
            if !modes.split(',').any(|m| m == mode) {
                continue;
            }
            let mut rng = SplitMix64::new(row_seed(seed, 0, target, mode_index));
            for k in 0..settings.plans {
                let cloud = row_cloud(object, &settings, mode, k, &mut rng);
                for (label, filter) in [("learned", true), ("no filter", false)] {
                    let settings = PlannerSettings {
                        point_filter: filter,
                        ..PlannerSettings::default()
                    };
                    match planner.plan(&cloud.input, &settings) {
                        Ok(plan) => {
                            if let (Some(g), Some(judged)) = (plan.grasps.first(), &judged) {
                                let pose = &g.configuration.pose;
                                if let Some(grasp) =
                                    JawGrasp::from_pose(&pose.position, &pose.rotation)
                                {
                                    for ((at, half), name) in open_boxes(&FrankaHand::URDF, &grasp)
                                        .iter()
                                        .zip(["palm", "finger -x", "finger +x"])
                                    {
                                        let inside = cloud
                                            .input
                                            .points
                                            .iter()
                                            .filter(|p| {
                                                let q = at
                                                    .inverse_transform_point(Vec3::from_array(**p));
                                                q.abs().cmple(*half).all()
                                            })
                                            .count();
                                        let decomposition = judged.box_hits(at, *half);
                                        if decomposition || inside > 0 {
                                            // How deep into the mesh: the largest shrink of
                                            // the box, in mm, that still overlaps it.
                                            let depth = (0..=10)
                                                .take_while(|&mm| {
                                                    let shrunk = (*half
                                                        - Vec3::splat(mm as f64 * 1e-3))
                                                    .max(Vec3::splat(1e-4));
                                                    object.box_hits(at, shrunk)
                                                })
                                                .last();
                                            println!(
                                                "    open {name}: decomposition {decomposition}, mesh {} (still with the box {depth:?} mm smaller), cloud points inside {inside}",
                                                object.box_hits(at, *half)
                                            );
                                        }
                                    }
                                }
                            }
                            let s = &plan.stages;
                            println!(
                                "{} {mode} #{k} {label}: grasps {} relaxed {:?} z {} z' {} candidates {} reachable {} admitted {} step 2 {:.0} ms, plan {:.0} ms, reason {:?}",
                                object.name,
                                plan.grasps.len(),
                                plan.relaxed.as_ref().map(|r| format!("{:?}", r.stage)),
                                s.points,
                                s.valid_points,
                                s.candidate_sets,
                                s.reachable_sets,
                                s.admitted_sets,
                                plan.timings_us.set_enumeration as f64 / 1e3,
                                plan.timings_us.total as f64 / 1e3,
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
                        Err(e) => println!("{} {mode} #{k} {label}: error {e}", object.name),
                    }
                }
            }
        }
    }
    Ok(())
}

//! A check from outside, against the release binary over HTTP (`scripts/outside.sh`):
//! `make DIR` writes a 3D Franka jaw, the scripted operator's grasps on full clouds of every
//! real mesh but the mustard bottle (as NDJSON examples), and a camera's view of the bottle
//! standing on a table (the table's points in the view, `support: "detect"`, the
//! `viewpoint`, no center of mass); `judge DIR` reads the service's answer and judges each
//! grasp on the true mesh and by physics. `OBJECT=name` holds out another mesh; `FULL=1`
//! plans on a full cloud of it (4,000 points, the table as `support: {"plane": …}`) instead
//! of the camera's view. `HAND=three_finger` registers the three-finger hand instead (named
//! `three_finger`; its grasps are judged on the mesh only, physics simulates the Franka
//! hand).

use grasp_synth::geometry::Vec3;
use grasp_synth::hands::{Hand, ParallelJaw, ParallelJawParams, ThreeFinger, ThreeFingerParams};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::physics::{FrankaHand, JawGrasp, JudgeSettings, JudgedObject};
use grasp_synth::sim::scripted_grasp_on;
use serde_json::json;
use std::io::Write;

const HELD_OUT: &str = "ycb_mustard_bottle";

fn held_out() -> String {
    std::env::var("OBJECT").unwrap_or_else(|_| HELD_OUT.into())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (mode, dir) = (
        args.get(1).cloned().unwrap_or_default(),
        std::path::PathBuf::from(args.get(2).cloned().unwrap_or_else(|| "outside".into())),
    );
    let objects = load_objects(&objects_dir())?;
    let name = held_out();
    let bottle = objects
        .iter()
        .find(|o| o.name == name)
        .ok_or("no such object in tests/data/objects")?;
    let camera = Vec3::new(0.35, -0.2, 0.3);
    let three = std::env::var("HAND").is_ok_and(|h| h == "three_finger");
    if mode == "make" {
        std::fs::create_dir_all(&dir)?;
        let (hand, description): (Box<dyn Hand>, _) = if three {
            (
                Box::new(ThreeFinger::new(ThreeFingerParams::EXAMPLE)?),
                json!({"name": "three_finger", "plugin": "three_finger",
                       "params": serde_json::to_value(ThreeFingerParams::EXAMPLE)?}),
            )
        } else {
            (
                Box::new(ParallelJaw::new(ParallelJawParams::FRANKA)?),
                json!({"name": "franka", "plugin": "parallel_jaw",
                       "params": serde_json::to_value(ParallelJawParams::FRANKA)?}),
            )
        };
        std::fs::write(dir.join("hand.json"), description.to_string())?;
        let hand = hand.as_ref();
        let mut rng = SplitMix64::new(7);
        let mut out = std::fs::File::create(dir.join("examples.ndjson"))?;
        for o in objects.iter().filter(|o| o.name != name) {
            for _ in 0..4 {
                let mut cloud = o.full_cloud(4000, 0.0005, false, &mut rng);
                cloud.input.support =
                    Some(grasp_synth::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0]));
                if let Some(contacts) =
                    scripted_grasp_on(hand, &cloud.input, &cloud.normals, 0.5, 1000, &mut rng)
                {
                    writeln!(
                        out,
                        "{}",
                        json!({"object": cloud.input, "contacts": contacts, "operator": "script"})
                    )?;
                }
            }
        }
        if std::env::var("FULL").is_ok_and(|v| v == "1") {
            let cloud = bottle.full_cloud(4000, 0.0005, false, &mut rng);
            std::fs::write(dir.join("plan.json"), json!({"object": {"points": cloud.input.points, "support": {"plane": [0.0, 0.0, 1.0, 0.0]}}, "top_k": 3}).to_string())?;
            println!("wrote {}", dir.display());
            return Ok(());
        }
        let view = bottle.view(camera, 0.002, 0.0005, 4000, false, &mut rng);
        let mut points = view.input.points.clone();
        // What the camera sees of the table around the bottle.
        for a in -40..=40 {
            for b in -40..=40 {
                let (x, y) = (a as f64 * 0.004, b as f64 * 0.004);
                let p = Vec3::new(x, y, 0.0);
                if bottle.nearest(p).0.distance(p) > 0.01 && (x * x + y * y).sqrt() < 0.16 {
                    points.push([
                        x + rng.range(-0.0005, 0.0005),
                        y + rng.range(-0.0005, 0.0005),
                        rng.range(-0.0005, 0.0005),
                    ]);
                }
            }
        }
        std::fs::write(dir.join("plan.json"), json!({"object": {"points": points, "viewpoint": camera.to_array(), "support": "detect"}, "top_k": 3}).to_string())?;
        println!("wrote {}", dir.display());
    } else {
        let answer: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("answer.json"))?)?;
        let judged = JudgedObject::new(bottle);
        for (k, g) in answer["grasps"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            let nums = |v: &serde_json::Value| -> Vec<f64> {
                v.as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(|x| x.as_f64())
                    .collect()
            };
            let contacts: Vec<([f64; 3], [f64; 3])> = g["contacts"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|c| {
                    let (p, n) = (nums(&c["point"]), nums(&c["normal"]));
                    ([p[0], p[1], p[2]], [n[0], n[1], n[2]])
                })
                .collect();
            let physics = if three {
                "not simulated (three fingers)".to_string()
            } else {
                let pose = &g["configuration"]["pose"];
                let grasp = JawGrasp::from_pose(&nums(&pose["position"]), &nums(&pose["rotation"]))
                    .ok_or("no pose")?;
                format!(
                    "{:?}",
                    judged.judge(&FrankaHand::URDF, &grasp, &JudgeSettings::default())
                )
            };
            println!(
                "grasp {k}: service force_closure {} confidence {:.2}; mesh force closure {}; physics {physics}",
                g["quality"]["force_closure"],
                g["quality"]["confidence"].as_f64().unwrap_or(0.0),
                bottle.force_closure(&contacts, 0.5),
            );
        }
    }
    Ok(())
}

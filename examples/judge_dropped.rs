//! Re-judges the jaw grasps the physics judge dropped in a real-mesh report, with more
//! friction and with a lighter object, to tell a weak hold from a wrong one:
//! `cargo run --release --features dev-tools --example judge_dropped [docs/eval/real-meshes.json]`.

use grasp_synth::eval::real::RealReport;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::physics::{FrankaHand, JudgeSettings, JudgedObject, Outcome};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "docs/eval/real-meshes.json".into());
    let report: RealReport = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let objects = load_objects(&objects_dir())?;
    let variants = [
        ("as judged", JudgeSettings::default()),
        (
            "μ 1.0",
            JudgeSettings {
                friction: 1.0,
                ..JudgeSettings::default()
            },
        ),
        (
            "0.05 kg",
            JudgeSettings {
                object_mass: 0.05,
                ..JudgeSettings::default()
            },
        ),
    ];
    for row in &report.rows {
        let Some(object) = objects.iter().find(|o| o.name == row.object) else {
            continue;
        };
        let mut judged = None;
        for g in row.judged.iter().filter(|g| g.outcome == Outcome::Dropped) {
            let Some(grasp) = g.grasp() else {
                continue;
            };
            let judged = judged.get_or_insert_with(|| JudgedObject::new(object));
            let outcomes: Vec<String> = variants
                .iter()
                .map(|(label, s)| {
                    let o: Outcome = judged.judge(&FrankaHand::URDF, &grasp, s);
                    format!("{label}: {o:?}")
                })
                .collect();
            println!("{} ({}): {}", row.object, row.mode, outcomes.join(", "));
        }
    }
    Ok(())
}

//! How the physics judge saw one grasp of a real-mesh report, every 0.05 s: the object's
//! center, how far it turned, the opening between the pads.
//! `cargo run --release --features dev-tools --example judge_trace -- lemon [full] [0] [docs/eval/real-meshes.json]`
//! (object, mode, which of its judged grasps).
use grasp_synth::eval::real::RealReport;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::physics::{FrankaHand, JudgeSettings, JudgedObject};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().cloned().unwrap_or_else(|| "lemon".into());
    let mode = args.get(1).cloned().unwrap_or_else(|| "full".into());
    let index: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0);
    let path = args
        .get(3)
        .cloned()
        .unwrap_or_else(|| "docs/eval/real-meshes.json".into());
    let report: RealReport = serde_json::from_str(&std::fs::read_to_string(&path)?)?;
    let objects = load_objects(&objects_dir())?;
    let object = objects
        .iter()
        .find(|o| o.name == name)
        .ok_or("no such object")?;
    let row = report
        .rows
        .iter()
        .find(|r| r.object == name && r.mode == mode && r.hand == "parallel_jaw")
        .ok_or("no such row")?;
    let g = row.judged.get(index).ok_or("no such judged grasp")?;
    let grasp = g.grasp().ok_or("not a pose")?;
    println!("{name} {mode} #{index}: reported {:?}", g.outcome);
    let judged = JudgedObject::new(object);
    let (lo, hi) = object.bounds();
    println!(
        "mesh bounds {:.1?} .. {:.1?} mm",
        (lo * 1e3).to_array(),
        (hi * 1e3).to_array()
    );
    for (lo, hi) in judged.parts() {
        println!(
            "part {:.1?} .. {:.1?} mm",
            lo.map(|v| v * 1e3),
            hi.map(|v| v * 1e3)
        );
    }
    for &c in &g.contacts {
        let p = grasp_synth::geometry::Vec3::from(c);
        let (on, _) = object.nearest(p);
        println!(
            "contact {:.1?} mm: {:.2} mm from the mesh, {:.2} mm from the decomposition (its mesh point {:.2} mm)",
            c.map(|v| v * 1e3),
            (on - p).length() * 1e3,
            judged.distance(p) * 1e3,
            judged.distance(on) * 1e3
        );
    }
    let mut settings = JudgeSettings::default();
    if let Some(hz) = std::env::var("STEP_HZ")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        settings.dt = 1.0 / hz;
    }
    for ((at, half), name) in grasp_synth::sim::physics::open_boxes(&FrankaHand::URDF, &grasp)
        .iter()
        .zip(["palm", "finger −x", "finger +x"])
    {
        println!(
            "open hand, {name}: overlaps the decomposition {}, the mesh {}",
            judged.box_hits(at, *half),
            object.box_hits(at, *half)
        );
    }
    if let Err(refused) = judged.fit(&FrankaHand::URDF, &grasp) {
        println!("judged again: {refused:?} (the open hand does not fit; nothing simulated)");
        return Ok(());
    }
    let (outcome, steps) = judged.trace(&FrankaHand::URDF, &grasp, &settings);
    println!("judged again: {outcome:?}");
    println!("t s | center mm | turned ° | opening mm");
    for s in steps
        .iter()
        .step_by(((0.05 / settings.dt).round() as usize).max(1))
    {
        println!(
            "{:.2} | {:.1} {:.1} {:.1} | {:.1} | {:.1}",
            s.t,
            s.center[0] * 1e3,
            s.center[1] * 1e3,
            s.center[2] * 1e3,
            s.turned.to_degrees(),
            s.opening * 1e3
        );
    }
    Ok(())
}

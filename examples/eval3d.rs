//! Part 6 of `eval` alone (3D leave one object out), for trying planner changes quickly:
//! `cargo run --release --features dev-tools --example eval3d [seed] [--solids]` (`--solids`: the four solids only).

use grasp_synth::eval::{EvalSettings, three_d};
use grasp_synth::rng::SplitMix64;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed = args.iter().find_map(|a| a.parse().ok()).unwrap_or(1);
    let mut settings = EvalSettings::full(seed);
    settings.compounds = !args.iter().any(|a| a == "--solids");
    let mut rng = SplitMix64::new(seed);
    let t = std::time::Instant::now();
    let results = three_d::leave_one_solid_out(&settings, &mut rng, &mut |_, _, _| {})?;
    println!("hand solid planned fc est_fc single_fc mirrored required relaxed median_ms");
    for r in &results {
        println!(
            "{} {} {} {} {} {} {} {} {} {:.0}",
            r.hand,
            r.solid,
            r.planned,
            r.force_closure,
            r.estimated_force_closure,
            r.force_closure_single_view,
            r.on_mirrored,
            r.required_force_closure,
            r.relaxed,
            r.median_ms
        );
    }
    for hand in ["parallel_jaw", "three_finger"] {
        let (f, n) = three_d::force_closure_share(&results, hand);
        println!("{hand}: {f}/{n}");
    }
    println!("{:.0} s", t.elapsed().as_secs_f64());
    Ok(())
}

//! Which real objects a Franka hand can lift at all, by the antipodal search of
//! `sim::oracle` judged by physics, with the draws of `eval --real` at seed 1: `cargo run
//! --release --features dev-tools --example oracle`.

use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::oracle::{SearchSettings, search};
use grasp_synth::sim::physics::{FrankaHand, JudgedObject};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let objects = load_objects(&objects_dir())?;
    let settings = SearchSettings::default();
    println!("| object | pairs | fitting | simulated | lifts | ms |");
    println!("|---|---|---|---|---|---|");
    for (k, object) in objects.iter().enumerate() {
        let t = Instant::now();
        let judged = JudgedObject::new(object);
        let found = search(
            object,
            &judged,
            &FrankaHand::URDF,
            &settings,
            // The real-mesh eval's draws for this object at seed 1.
            &mut SplitMix64::new(1 ^ ((k as u64 + 1) << 32)),
        );
        println!(
            "| {} | {} | {} | {} | {} | {:.0} |",
            object.name,
            found.pairs,
            found.fitting,
            found.simulated,
            if found.graspable() { "yes" } else { "no" },
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

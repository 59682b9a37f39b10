//! The collision bodies each committed real hand description gives the `urdf` plugin, and
//! the links it cannot check: `cargo run --release --features dev-tools --example urdf_bodies`.
// The tests' registrations of the real hands; their test objects are not needed here.
#[allow(dead_code)]
#[path = "../tests/common/hands.rs"]
mod hands;

use grasp_synth::hands::{Hand, UrdfHand};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for real in hands::real_hands() {
        let hand = UrdfHand::new(real.params())?;
        let parsed = hand.describe().unwrap_or_default();
        println!(
            "{}: {} collision bodies, unchecked links {}, accepts support and keep_out: {}",
            real.file,
            parsed["collision_bodies"],
            parsed["unchecked_links"],
            hand.avoids_obstacles()
        );
    }
    Ok(())
}

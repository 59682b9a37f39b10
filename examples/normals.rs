//! How far the estimated normals are from the true ones, per simulated object: a 5,000-point
//! cloud of each (the solids ×1.8 as the three-finger hand sees them, then the everyday
//! objects), 0.5 mm noise, downsampled as a plan would. Prints the median, 90th and 99th
//! percentile error and how many normals are more than 20° off.
//! `cargo run --release --features dev-tools --example normals [seed]` (seed 3 by default).

use grasp_synth::geometry::{FeatureSettings, Sampling, Surface};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{COMPOUNDS, SOLIDS, THREE_FINGER_SCALE, sample_cloud};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(3);
    let mut rng = SplitMix64::new(seed);
    let solids = SOLIDS.iter().map(|s| s.scaled(THREE_FINGER_SCALE));
    for solid in solids.chain(COMPOUNDS) {
        let cloud = sample_cloud(solid, 5000, 0.0005, None, &mut rng);
        let surface = Surface::from_input(
            &cloud.input,
            &Sampling::default(),
            &FeatureSettings::default(),
        )?;
        let mut errors: Vec<f64> = (0..surface.len())
            .map(|i| {
                let t = cloud.normals[surface.source_index(i)];
                let n = surface.normal(i);
                (n[0] * t[0] + n[1] * t[1] + n[2] * t[2])
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees()
            })
            .collect();
        errors.sort_by(f64::total_cmp);
        let q = |f: f64| errors[((errors.len() - 1) as f64 * f) as usize];
        let off = errors.iter().filter(|&&a| a > 20.0).count();
        println!(
            "{:10} {} points: median {:.1}°, p90 {:.1}°, p99 {:.1}°, > 20° off: {off}",
            solid.name(),
            errors.len(),
            q(0.5),
            q(0.9),
            q(0.99)
        );
    }
    Ok(())
}

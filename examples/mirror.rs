//! How close a single view's mirrored hidden side lies to the true object: per simulated
//! object, 8 random single views (5,000 points, 0.5 mm noise), the share of mirrored points
//! within 3 mm of the true surface. `cargo run --release --features dev-tools --example mirror [seed]`.

use grasp_synth::geometry::{FeatureSettings, Sampling, Surface, Vec3};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{COMPOUNDS, SOLIDS, THREE_FINGER_SCALE, TRUTH_TOLERANCE, sample_cloud};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let mut rng = SplitMix64::new(seed);
    let solids = SOLIDS.iter().map(|s| s.scaled(THREE_FINGER_SCALE));
    for solid in solids.chain(COMPOUNDS) {
        let (mut near, mut all) = (0, 0);
        for _ in 0..8 {
            let v = [rng.normal(), rng.normal(), rng.normal()];
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
            let cloud = sample_cloud(solid, 5000, 0.0005, Some(v.map(|c| c / l)), &mut rng);
            let truth = cloud.truth();
            let surface = Surface::from_input_completed(
                &cloud.input,
                &Sampling::default(),
                &FeatureSettings::default(),
                true,
            )?;
            for i in (0..surface.len()).filter(|&i| !surface.is_observed(i)) {
                let p = surface.point(i);
                let q = Vec3::new(p[0], p[1], p[2]);
                let (t, _) = truth.nearest(q).expect("a true surface");
                all += 1;
                near += usize::from((t - q).length() <= TRUTH_TOLERANCE);
            }
        }
        println!(
            "{:10} {near} of {all} mirrored points within 3 mm ({:.0} %)",
            solid.name(),
            100.0 * near as f64 / all.max(1) as f64
        );
    }
    Ok(())
}

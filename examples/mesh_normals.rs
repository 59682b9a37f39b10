//! How the estimated normals of the real meshes' full clouds compare with the meshes' own,
//! and how long a cloud's surface takes to build: 4,000 points with 0.5 mm of noise per
//! axis (as `grasp-synth eval --real` samples them), downsampled as a plan would. Per object:
//! the share of normals facing out (within 90° of the true one), the share more than 20°
//! off, and the median time of `CloudSurface::new` over five clouds.
//! `cargo run --release --features dev-tools --example mesh_normals [noise_mm] [sheets]` (`sheets`: with
//! `FeatureSettings::sheets`).

use grasp_synth::geometry::{CloudSurface, FeatureSettings, Sampling, Vec3};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let noise = std::env::args()
        .nth(1)
        .and_then(|a| a.parse::<f64>().ok())
        .unwrap_or(0.5)
        / 1000.0;
    let features = FeatureSettings {
        sheets: std::env::args().nth(2).is_some_and(|a| a == "sheets"),
        ..FeatureSettings::default()
    };
    let objects = load_objects(&objects_dir())?;
    let mut rng = SplitMix64::new(1);
    let (mut out_all, mut off_all, mut n_all) = (0usize, 0usize, 0usize);
    println!("| object | points | facing out | > 20° off | build ms |");
    println!("|---|---|---|---|---|");
    for object in &objects {
        let mut times = Vec::new();
        let (mut out, mut off, mut n) = (0, 0, 0);
        for _ in 0..5 {
            let cloud = object.full_cloud(4000, noise, false, &mut rng);
            let t = Instant::now();
            let s = CloudSurface::new(&cloud.input, &Sampling::default(), &features, false)?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
            for i in 0..s.len() {
                let truth = Vec3::from(cloud.normals[s.source_index(i)]);
                let c = s.normal(i).dot(truth);
                out += usize::from(c > 0.0);
                off += usize::from(c < 20f64.to_radians().cos());
                n += 1;
            }
        }
        times.sort_by(f64::total_cmp);
        println!(
            "| {} | {} | {:.1} % | {:.1} % | {:.1} |",
            object.name,
            n / 5,
            100.0 * out as f64 / n as f64,
            100.0 * off as f64 / n as f64,
            times[2]
        );
        (out_all, off_all, n_all) = (out_all + out, off_all + off, n_all + n);
    }
    println!(
        "| all | {} | {:.1} % | {:.1} % | |",
        n_all / 5,
        100.0 * out_all as f64 / n_all as f64,
        100.0 * off_all as f64 / n_all as f64
    );
    Ok(())
}

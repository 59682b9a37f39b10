//! How close a single view's hidden side (mirrored, or hung from the footprint's rim) lies
//! to the true mesh, on the real-mesh eval's own views (its rows' seeds): per object and
//! view mode, the hidden points within 3 mm of the mesh, their median distance to it, and
//! the share of the mesh's unseen surface (1,000 samples per view more than 3 mm from a seen
//! point and 5 mm above the table) that a hidden point lies within 3 mm of.
//! `cargo run --release --features dev-tools --example mirror_real [seed]` (`ONLY=name`: one object;
//! `CENTER=1`: also print how far each estimated center is from the mesh's; `HAND=1`: the
//! three-finger hand's rows' views, the jaw's by default).
use grasp_synth::eval::real::{RealSettings, row_cloud, row_seed};
use grasp_synth::geometry::{FeatureSettings, Sampling, Surface, Vec3};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::TRUTH_TOLERANCE;
use grasp_synth::sim::mesh::{load_objects, objects_dir};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let objects = load_objects(&objects_dir())?;
    let settings = RealSettings::full(seed);
    let features = FeatureSettings {
        sheets: true,
        ..FeatureSettings::default()
    };
    let (mut near_all, mut all_all) = (0, 0);
    let (mut cov_all, mut hid_all) = (0, 0);
    let only = std::env::var("ONLY").ok();
    // Whose rows' views: the jaw's (0) or the three-finger hand's (`HAND=1`).
    let hand: usize = std::env::var("HAND")
        .ok()
        .and_then(|h| h.parse().ok())
        .unwrap_or(0);
    for (target, object) in objects.iter().enumerate() {
        if only.as_ref().is_some_and(|o| o != &object.name) {
            continue;
        }
        for (mode_index, mode) in [(1, "view+com"), (2, "view")] {
            let mut rng = SplitMix64::new(row_seed(seed, hand, target, mode_index));
            let (mut near, mut all, mut d) = (0, 0, Vec::new());
            let (mut covered, mut hidden) = (0, 0);
            for k in 0..settings.plans {
                let cloud = row_cloud(object, &settings, mode, k, &mut rng);
                let surface = Surface::from_input_completed(
                    &cloud.input,
                    &Sampling::default(),
                    &features,
                    true,
                )?;
                if std::env::var("CENTER").is_ok() {
                    let e = surface.center_of_mass();
                    let t = object.center_of_mass();
                    let v = cloud
                        .input
                        .viewpoint
                        .map(Vec3::from_array)
                        .unwrap_or(Vec3::Z);
                    let mut along = v - t;
                    along.z = 0.0;
                    let along = along.normalize_or_zero();
                    let d = Vec3::new(e[0], e[1], e[2]) - t;
                    eprintln!(
                        "{} {mode} k {k}: center off {:.1} mm toward the camera, {:.1} across, {:.1} up",
                        object.name,
                        1e3 * d.dot(along),
                        1e3 * d.dot(Vec3::Z.cross(along)),
                        1e3 * d.z
                    );
                }
                let pts: Vec<Vec3> = (0..surface.len())
                    .map(|i| {
                        let p = surface.point(i);
                        Vec3::new(p[0], p[1], p[2])
                    })
                    .collect();
                let (seen, mirrored): (Vec<usize>, Vec<usize>) =
                    (0..pts.len()).partition(|&i| surface.is_observed(i));
                let mut srng = SplitMix64::new(7 + k as u64);
                for _ in 0..1000 {
                    let (t, _) = object.sample(&mut srng);
                    let near_to = |set: &[usize]| {
                        set.iter()
                            .any(|&i| (pts[i] - t).length() <= TRUTH_TOLERANCE)
                    };
                    if t.z < 0.005 || near_to(&seen) {
                        continue;
                    }
                    hidden += 1;
                    covered += usize::from(near_to(&mirrored));
                }
                for i in (0..surface.len()).filter(|&i| !surface.is_observed(i)) {
                    let p = surface.point(i);
                    let q = Vec3::new(p[0], p[1], p[2]);
                    let (t, _) = object.nearest(q);
                    let e = (t - q).length();
                    all += 1;
                    near += usize::from(e <= TRUTH_TOLERANCE);
                    d.push(e);
                }
            }
            d.sort_by(f64::total_cmp);
            near_all += near;
            all_all += all;
            println!(
                "{:24} {:9} {near:5} of {all:5} within 3 mm ({:3.0} %), median {:5.1} mm, hidden covered {:3.0} %",
                object.name,
                mode,
                100.0 * near as f64 / all.max(1) as f64,
                1e3 * d.get(d.len() / 2).copied().unwrap_or(f64::NAN),
                100.0 * covered as f64 / hidden.max(1) as f64
            );
            cov_all += covered;
            hid_all += hidden;
        }
    }
    println!(
        "all: {near_all} of {all_all} ({:.0} %); hidden covered {:.0} %",
        100.0 * near_all as f64 / all_all.max(1) as f64,
        100.0 * cov_all as f64 / hid_all.max(1) as f64
    );
    Ok(())
}

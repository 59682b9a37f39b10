//! What in the planner's jaw model refuses a pair the physics judge lifts: for each real
//! object the oracle (`sim::oracle`) lifts, the planner's `reachable` at the cloud points
//! within 3 mm of the lifting pair (true normals), with the parameters changed one at a time:
//! how many of those point pairs it reaches.
//! `cargo run --release --features dev-tools --example oracle_vs_jaw [objects,…]`.
use grasp_synth::geometry::{CloudInput, FeatureSettings, Sampling, Surface, Vec3};
use grasp_synth::hands::{Hand, ParallelJaw, ParallelJawParams};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::mesh::{load_objects, objects_dir};
use grasp_synth::sim::oracle::{SearchSettings, search};
use grasp_synth::sim::physics::{FrankaHand, JudgedObject};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let only: Option<String> = std::env::args().nth(1);
    let objects = load_objects(&objects_dir())?;
    let base = ParallelJawParams::FRANKA;
    let variants: Vec<(&str, ParallelJawParams)> = vec![
        ("franka", base),
        (
            "pad 10 mm",
            ParallelJawParams {
                finger_width: 0.010,
                ..base
            },
        ),
        (
            "opening 50 mm",
            ParallelJawParams {
                max_aperture: 0.05,
                ..base
            },
        ),
        (
            "no palm",
            ParallelJawParams {
                palm_width: 0.001,
                palm_depth: 0.001,
                palm_height: 0.001,
                ..base
            },
        ),
        (
            "no clearance",
            ParallelJawParams {
                aperture_clearance: 0.0,
                ..base
            },
        ),
        (
            "finger_depth 5 mm",
            ParallelJawParams {
                finger_depth: 0.005,
                ..base
            },
        ),
    ];
    for object in &objects {
        if only
            .as_ref()
            .is_some_and(|o| !o.split(',').any(|n| n == object.name))
        {
            continue;
        }
        let judged = JudgedObject::new(object);
        let found = search(
            object,
            &judged,
            &FrankaHand::URDF,
            &SearchSettings::default(),
            &mut SplitMix64::new(1),
        );
        let Some([a, b]) = found.contacts else {
            println!("{}: nothing lifts", object.name);
            continue;
        };
        let mut rng = SplitMix64::new(2);
        let mut cloud = object.full_cloud(4000, 0.0005, false, &mut rng);
        cloud.input.support = Some(grasp_synth::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0]));
        let known = CloudInput {
            normals: Some(cloud.normals.clone()),
            ..cloud.input.clone()
        };
        let mut line = format!(
            "{} (width {:.1} mm):",
            object.name,
            (Vec3::from(a) - Vec3::from(b)).length() * 1e3
        );
        for (label, params) in &variants {
            let hand = ParallelJaw::new(*params)?;
            let surface =
                Surface::from_input(&known, &Sampling::default(), &FeatureSettings::default())?;
            let Surface::Cloud(c) = &surface else {
                continue;
            };
            // The pair and its neighbours within 3 mm.
            let near = |p: [f64; 3]| -> Vec<usize> {
                let p = Vec3::from(p);
                (0..c.points().len())
                    .filter(|&i| (c.points()[i] - p).length() < 0.003)
                    .collect()
            };
            let (na, nb) = (near(a), near(b));
            let mut ok = 0;
            for &i in &na {
                for &j in &nb {
                    if i != j && hand.reachable(&surface, &[i.min(j), i.max(j)]) {
                        ok += 1;
                    }
                }
            }
            line += &format!(" {label} {ok}/{}", na.len() * nb.len());
        }
        println!("{line}");
    }
    Ok(())
}

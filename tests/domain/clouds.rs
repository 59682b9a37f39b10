//! 3D point clouds end to end: feature invariance, and the 3D parallel jaw trained on scripted
//! examples planning force-closure grasps on solids it never saw.

use grasp_synth::geometry::{CloudInput, FeatureSettings, Sampling, Surface};
use grasp_synth::hands::{Hand, ParallelJaw, ParallelJawParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{COMPOUNDS, SOLIDS, Solid, sample_cloud, scripted_examples_3d};
use grasp_synth::training::{TrainingSettings, train};

fn surface(input: &CloudInput) -> Surface {
    Surface::from_input(input, &Sampling::default(), &FeatureSettings::default()).unwrap()
}

/// The largest |a − b| over two equally long feature vectors.
fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn features_do_not_change_under_rigid_motion_and_scale() {
    let mut rng = SplitMix64::new(11);
    let cloud = sample_cloud(SOLIDS[3], 1500, 0.0003, None, &mut rng);
    let base = surface(&cloud.input);
    // Turn by 40° about a tilted axis, scale by 2.5, move.
    let rot = nalgebra::UnitQuaternion::from_axis_angle(
        &nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.3, -0.5, 0.8)),
        40f64.to_radians(),
    );
    let scale = 2.5;
    let shift = nalgebra::Vector3::new(0.7, -0.1, 0.4);
    let moved = |p: &[f64; 3]| {
        let q = rot * nalgebra::Vector3::new(p[0], p[1], p[2]) * scale + shift;
        [q.x, q.y, q.z]
    };
    let input = CloudInput {
        points: cloud.input.points.iter().map(moved).collect(),
        normals: None,
        center_of_mass: cloud.input.center_of_mass.as_ref().map(moved),
        viewpoint: None,
        support: None,
        keep_out: Vec::new(),
    };
    let other = surface(&input);
    assert_eq!(base.len(), other.len());
    let d = max_diff(&base.local_features(), &other.local_features());
    assert!(d < 1e-6, "local features differ by {d}");
    for _ in 0..200 {
        let (i, j) = (rng.below(base.len()), rng.below(base.len()));
        if i == j {
            continue;
        }
        let a = base.global_features(&[i, j]);
        let b = other.global_features(&[i, j]);
        assert!(max_diff(&a.values, &b.values) < 1e-6, "{i} {j}");
        assert_eq!(a.order, b.order);
    }
}

#[test]
fn the_3d_jaw_trained_on_three_solids_grasps_ones_it_never_saw() {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    let trained_on = [SOLIDS[1], SOLIDS[2], SOLIDS[3]];
    let t = std::time::Instant::now();
    let examples = scripted_examples_3d(&hand, &trained_on, 10, 1500, 5);
    eprintln!("examples: {:?}", t.elapsed());
    assert!(examples.len() >= 25, "{} examples", examples.len());
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
    eprintln!("trained: {:?}", t.elapsed());
    let planner = Planner::new(&model, &hand).unwrap();
    let mut rng = SplitMix64::new(21);
    let (mut planned, mut closed, mut total) = (0, 0, 0);
    let unseen = [
        (Solid::Sphere { r: 0.03 }, true),
        (
            Solid::Cuboid {
                size: [0.03, 0.07, 0.05],
            },
            true,
        ),
        // Everyday objects with a handle or a neck, whole.
        (COMPOUNDS[1], false),
        (COMPOUNDS[3], false),
        (COMPOUNDS[4], false),
    ];
    for (solid, both_views) in unseen {
        let views: &[Option<[f64; 3]>] = if both_views {
            &[None, Some([0.0, 0.0, -1.0])]
        } else {
            &[None]
        };
        for &view in views {
            total += 1;
            let cloud = sample_cloud(solid.random_like(&mut rng), 1500, 0.0005, view, &mut rng);
            let plan = planner
                .plan(&cloud.input, &PlannerSettings::default())
                .unwrap();
            let Some(grasp) = plan.grasps.first() else {
                eprintln!("{}: no grasp ({:?})", solid.name(), plan.reason);
                continue;
            };
            planned += 1;
            // Judged on the true object: its exact surface and normals at the contacts.
            let points: Vec<[f64; 3]> = grasp
                .contacts
                .iter()
                .map(|c| [c.point[0], c.point[1], c.point[2]])
                .collect();
            let truly = cloud.truth_force_closure(&points, 0.5);
            eprintln!(
                "{} view {view:?}: relaxed {:?} timings {:?} z {} z' {} reachable {} grasp {:?} force closure {} (planner: {})",
                solid.name(),
                plan.relaxed,
                plan.timings_us,
                plan.stages.points,
                plan.stages.valid_points,
                plan.stages.reachable_sets,
                grasp
                    .contacts
                    .iter()
                    .map(|c| c.input_index)
                    .collect::<Vec<_>>(),
                truly,
                grasp.quality.force_closure
            );
            assert!(hand.reachable(
                &planner.surface(&cloud.input).unwrap(),
                &grasp.contacts.iter().map(|c| c.index).collect::<Vec<_>>()
            ));
            closed += usize::from(truly);
        }
    }
    assert!(planned == total, "{planned} of {total} plans gave a grasp");
    assert!(closed >= 5, "{closed} of {total} grasps are force closure");
}

/// The 3D jaw and its model of 8 scripted grasps on each of the box and the cylinder.
fn jaw_trained_on_box_and_cylinder() -> (ParallelJaw, grasp_synth::training::ModelBundle) {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    let examples = scripted_examples_3d(&hand, &[SOLIDS[1], SOLIDS[2]], 8, 1500, 9);
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
    (hand, model)
}

#[test]
fn a_single_view_of_a_box_is_grasped_across_its_mirrored_hidden_side() {
    let (hand, model) = jaw_trained_on_box_and_cylinder();
    let planner = Planner::new(&model, &hand).unwrap();
    let mut rng = SplitMix64::new(4);
    let box_ = Solid::Cuboid {
        size: [0.04, 0.05, 0.06],
    };
    // Across a corner: three faces seen, no two of them opposite.
    let corner = [1.0, 1.0, 1.0].map(|v: f64| v / 3f64.sqrt());
    let (mut mirrored_grasps, mut truly) = (0, 0);
    for _ in 0..3 {
        let cloud = sample_cloud(box_, 3000, 0.0005, Some(corner), &mut rng);
        let off = PlannerSettings {
            mirror_hidden_side: false,
            ..PlannerSettings::default()
        };
        let seen_only = planner.plan(&cloud.input, &off).unwrap();
        assert_eq!(seen_only.stages.mirrored_points, 0);
        assert!(
            seen_only
                .grasps
                .iter()
                .all(|g| g.contacts.iter().all(|c| c.observed)),
            "a contact off the seen points without mirroring"
        );
        let plan = planner
            .plan(&cloud.input, &PlannerSettings::default())
            .unwrap();
        assert!(
            plan.stages.mirrored_points > plan.stages.points / 3,
            "{} of {} points mirrored",
            plan.stages.mirrored_points,
            plan.stages.points
        );
        let Some(g) = plan.grasps.first() else {
            continue;
        };
        mirrored_grasps += usize::from(g.contacts.iter().any(|c| !c.observed));
        let points: Vec<[f64; 3]> = g
            .contacts
            .iter()
            .map(|c| [c.point[0], c.point[1], c.point[2]])
            .collect();
        truly += usize::from(cloud.truth_force_closure(&points, 0.5));
    }
    // A box seen across a corner has no opposite faces to grasp; mirrored, it has.
    assert!(
        mirrored_grasps >= 2,
        "{mirrored_grasps} of 3 grasps use the hidden side"
    );
    assert!(
        truly >= 2,
        "{truly} of 3 grasps are force closure on the true box"
    );
}

#[test]
fn the_3d_jaws_last_resort_spreads_every_point_of_a_cloud() {
    // A threshold no point reaches and a relaxed pass keeping the 2 most probable points:
    // where those are no reachable pair, the jaw's last resort takes every point of the
    // cloud (C(z, 2) within its budget), not the 316 a quarter of its step-1 budget leaves,
    // and answers, saying the strict pass found nothing.
    let (hand, model) = jaw_trained_on_box_and_cylinder();
    let planner = Planner::new(&model, &hand).unwrap();
    let settings = PlannerSettings {
        point_threshold: 1.0,
        relaxed_fraction: 0.001,
        ..PlannerSettings::default()
    };
    let mut rng = SplitMix64::new(5);
    let mut spread = 0;
    for solid in SOLIDS.iter().take(3) {
        let cloud = sample_cloud(*solid, 1500, 0.0005, None, &mut rng);
        let plan = planner.plan(&cloud.input, &settings).unwrap();
        let Some(strict) = &plan.strict_stages else {
            continue;
        };
        assert!(plan.relaxed.is_some());
        if plan.stages.valid_points > 2 {
            spread += 1;
            assert!(!plan.grasps.is_empty());
            assert!(strict.valid_points < plan.stages.valid_points);
            assert_eq!(plan.stages.valid_points, plan.stages.points);
            assert!(plan.stages.points > 316, "{}", plan.stages.points);
        }
    }
    assert!(spread > 0, "no plan came from the last resort");
}

#[test]
fn a_deadline_cuts_step_2_short_and_the_plan_says_how_far_it_got() {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    let examples = scripted_examples_3d(&hand, &SOLIDS[1..3], 4, 800, 9);
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
    let planner = Planner::new(&model, &hand).unwrap();
    let mut rng = SplitMix64::new(2);
    let cloud = sample_cloud(SOLIDS[0], 1500, 0.0005, None, &mut rng);
    let brute = PlannerSettings {
        point_filter: false,
        ..PlannerSettings::default()
    };
    // C(1500, 2) ≈ 1.1 million sets cannot all be tested within a millisecond.
    let cut = planner
        .plan(
            &cloud.input,
            &PlannerSettings {
                deadline_ms: Some(1),
                ..brute.clone()
            },
        )
        .unwrap();
    assert!(cut.stages.timed_out, "{:?}", cut.stages);
    assert!(!cut.stages.truncated);
    assert!(
        cut.stages.coverage < 1.0 && cut.stages.coverage >= 0.0,
        "{:?}",
        cut.stages
    );
    let full = planner.plan(&cloud.input, &brute).unwrap();
    assert!(!full.stages.timed_out);
    assert_eq!(full.stages.coverage, 1.0);
    assert!(cut.stages.candidate_sets < full.stages.candidate_sets);
    assert!(
        full.stages.reachable_sets > 0 && cut.stages.reachable_sets <= full.stages.reachable_sets
    );
}

/// A camera sees every point from its outward side: with the viewpoint, the estimated
/// normals of a single view face the way the real object's do, also on thin walls (a bowl,
/// a plate, a pan, a mug's open rim) where orienting along the surface alone turns some
/// inside out.
#[test]
fn a_single_views_normals_face_its_camera_on_thin_walled_real_objects() {
    use grasp_synth::geometry::{CloudSurface, Vec3};
    use grasp_synth::sim::mesh::{MeshObject, objects_dir};
    for name in ["gso_white_bowl", "gso_plate", "gso_frypan", "mug"] {
        let object = MeshObject::load(&objects_dir().join(format!("{name}.obj"))).unwrap();
        let mut rng = SplitMix64::new(5);
        let (lo, hi) = object.bounds();
        // 0.5 m away, 60° above the table.
        let camera = (lo + hi) * 0.5 + Vec3::new(0.25, 0.0, 0.433);
        let view = object.view(camera, 0.002, 0.0005, 4000, false, &mut rng);
        let agree = |input: &CloudInput| {
            let s = CloudSurface::new(
                input,
                &Sampling::default(),
                &FeatureSettings::default(),
                false,
            )
            .unwrap();
            let good = (0..s.len())
                .filter(|&i| {
                    let truth = Vec3::from_array(view.normals[s.source_index(i)]);
                    s.normal(i).dot(truth) > 0.0
                })
                .count();
            good as f64 / s.len() as f64
        };
        let with = agree(&view.input);
        let without = agree(&CloudInput {
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
            ..view.input.clone()
        });
        eprintln!(
            "{name}: {with:.3} of the normals outward with the viewpoint, {without:.3} without"
        );
        // What is left is seen edge-on (a rim, a wall the rays graze), where an estimated and
        // the true normal can both face the camera and still part by more than 90°.
        assert!(with >= 0.95, "{name}: {with:.3} outward");
    }
}

#[test]
fn a_grasp_the_planner_vouches_for_never_ranks_below_one_it_does_not() {
    let (hand, model) = jaw_trained_on_box_and_cylinder();
    let planner = Planner::new(&model, &hand).unwrap();
    let mut rng = SplitMix64::new(12);
    // Without `prefer_force_closure` step 4 takes the sets in the nearest example's order
    // alone: the order of the answer is then the final ranking's doing.
    let (mut plans, mut mixed) = (0, 0);
    for (solid, prefer) in SOLIDS
        .iter()
        .chain(COMPOUNDS.iter())
        .flat_map(|s| [(s, true), (s, false)])
    {
        let settings = PlannerSettings {
            top_k: 8,
            prefer_force_closure: prefer,
            ..PlannerSettings::default()
        };
        for view in [None, Some([0.3, -0.5, 0.8])] {
            let cloud = sample_cloud(*solid, 1500, 0.0005, view, &mut rng);
            let Ok(plan) = planner.plan(&cloud.input, &settings) else {
                continue;
            };
            let flags: Vec<bool> = plan
                .grasps
                .iter()
                .map(|g| g.quality.force_closure)
                .collect();
            plans += 1;
            mixed += usize::from(flags.contains(&true) && flags.contains(&false));
            assert!(
                flags.windows(2).all(|w| w[0] || !w[1]),
                "{solid:?} {view:?} prefer {prefer}: {flags:?}"
            );
        }
    }
    assert!(plans >= 20, "{plans} plans");
    assert!(
        mixed >= 2,
        "only {mixed} plans mix vouched and other grasps"
    );
}

/// A long bar lying on a table (z = 0): `n` points on its faces off the table with their
/// normals, its center of mass `com`.
fn bar_on_a_table(size: [f64; 3], com: [f64; 3], n: usize, rng: &mut SplitMix64) -> CloudInput {
    let bar = Solid::Cuboid { size };
    let (mut points, mut normals) = (Vec::with_capacity(n), Vec::with_capacity(n));
    while points.len() < n {
        let (p, normal) = bar.sample(rng);
        // The bottom face rests on the table.
        if normal.z < -0.5 {
            continue;
        }
        points.push([p.x, p.y, p.z + size[2] / 2.0]);
        normals.push([normal.x, normal.y, normal.z]);
    }
    CloudInput {
        points,
        normals: Some(normals),
        center_of_mass: Some(com),
        viewpoint: None,
        support: Some(grasp_synth::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
        keep_out: Vec::new(),
    }
}

#[test]
fn a_bar_on_a_table_is_taken_within_the_lever_asked() {
    let (hand, model) = jaw_trained_on_box_and_cylinder();
    let planner = Planner::new(&model, &hand).unwrap();
    let mut rng = SplitMix64::new(31);
    // 24 cm long, its weight a quarter of the way from one end (a hammer's head). The
    // features already lead the planner near the center of mass; a tight `max_lever` asks
    // for closer than the nearest example alone gives.
    let com = [0.06, 0.0, 0.02];
    let tight = PlannerSettings {
        max_lever: 0.005,
        ..PlannerSettings::default()
    };
    let free = PlannerSettings {
        max_lever: 10.0,
        ..PlannerSettings::default()
    };
    let lever = |settings: &PlannerSettings, cloud: &CloudInput| {
        let plan = planner.plan(cloud, settings).unwrap();
        let g = plan.grasps.first().expect("a grasp on the bar");
        assert!(g.quality.force_closure, "{:?}", g.quality);
        let lever = g
            .quality
            .lever
            .expect("two contacts on a cloud have a lever");
        // Across the bar the lever is the center's offset along it from the closing line.
        let mid_x = 0.5 * (g.contacts[0].point[0] + g.contacts[1].point[0]);
        // (Straight across: a skewed line turns the offset by its angle.)
        let across = (g.contacts[0].point[0] - g.contacts[1].point[0]).abs() < 0.002;
        if across {
            assert!(
                (lever - (mid_x - com[0]).abs()).abs() < 0.002,
                "{lever} at x {mid_x}"
            );
        }
        lever
    };
    let (mut within, mut over_when_free) = (0, 0);
    for _ in 0..3 {
        let cloud = bar_on_a_table([0.24, 0.04, 0.04], com, 2000, &mut rng);
        let (t, f) = (lever(&tight, &cloud), lever(&free, &cloud));
        eprintln!("lever {t:.4} asked, {f:.4} free");
        within += usize::from(t <= tight.max_lever);
        over_when_free += usize::from(f > tight.max_lever);
    }
    assert_eq!(
        within, 3,
        "{within} of 3 first grasps within the lever asked"
    );
    assert!(over_when_free >= 1, "the rule changed nothing on this bar");
}

//! The `urdf` plugin on the real hand descriptions (`tests/data/hands/`, copied from the
//! project's shared data with their README and licences): parsed joints and limits, the
//! grippers' opening against the README's figures, every malformed case named, and a plan
//! for each hand whose joint values are within limits and whose forward kinematics puts
//! each contact point on its contact.

#[path = "../common/hands.rs"]
mod hands;

use grasp_synth::hands::urdf::Motion;
use grasp_synth::hands::{Hand, HandError, UrdfHand};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{sample_cloud, scripted_examples_3d};
use grasp_synth::training::{TrainingSettings, train};
use hands::{hand_file, real_hands};
use nalgebra::{Point3, UnitQuaternion, Vector3};

fn build(file: &str) -> UrdfHand {
    let h = real_hands().into_iter().find(|h| h.file == file).unwrap();
    UrdfHand::new(h.params()).unwrap()
}

fn limits(hand: &UrdfHand, joint: &str) -> ([f64; 2], Motion, Option<String>) {
    let j = hand
        .joint_models()
        .iter()
        .find(|j| j.name == joint)
        .unwrap_or_else(|| panic!("no joint {joint}"));
    (j.limits, j.motion, j.mimics.clone())
}

#[test]
fn the_parsed_joints_and_limits_match_the_files() {
    // As the hands' README lists them.
    let franka = build("franka_hand.urdf");
    assert_eq!(
        limits(&franka, "panda_finger_joint1"),
        ([0.0, 0.04], Motion::Prismatic, None)
    );
    assert_eq!(
        limits(&franka, "panda_finger_joint2"),
        (
            [0.0, 0.04],
            Motion::Prismatic,
            Some("panda_finger_joint1".into())
        )
    );
    assert_eq!(franka.independent_joints(), ["panda_finger_joint1"]);

    let robotiq = build("robotiq_2f85.urdf");
    assert_eq!(robotiq.independent_joints(), ["finger_joint"]);
    assert_eq!(limits(&robotiq, "finger_joint").0, [0.0, 0.8]);
    assert_eq!(limits(&robotiq, "right_outer_knuckle_joint").0, [0.0, 0.81]);
    assert_eq!(limits(&robotiq, "left_inner_finger_joint").0, [0.0, 0.8757]);
    // The inner fingers mimic with multiplier −1: at finger_joint = 0.5 they are at −0.5,
    // outside their own limit, as in the file.
    let values = robotiq.joint_values(&[0.5]);
    assert!((values["left_inner_finger_joint"] + 0.5).abs() < 1e-12);
    assert!((values["right_outer_knuckle_joint"] - 0.5).abs() < 1e-12);

    let wsg = build("schunk_wsg50.urdf");
    assert_eq!(
        wsg.independent_joints(),
        ["gripper_left_hinge_joint", "gripper_right_hinge_joint"]
    );
    assert_eq!(limits(&wsg, "gripper_left_hinge_joint").0, [-0.01, 0.05]);

    let barrett = build("barrett_bh282.urdf");
    assert_eq!(
        barrett.independent_joints(),
        [
            "bh_j11_joint",
            "bh_j12_joint",
            "bh_j22_joint",
            "bh_j32_joint"
        ]
    );
    // The file writes 3.1416, not π.
    assert_eq!(
        limits(&barrett, "bh_j11_joint").0,
        [0.0, 31_416.0 / 10_000.0]
    );
    assert_eq!(limits(&barrett, "bh_j12_joint").0, [0.0, 2.44]);
    assert_eq!(limits(&barrett, "bh_j13_joint").0, [0.0, 0.84]);
    assert_eq!(
        limits(&barrett, "bh_j21_joint").2.as_deref(),
        Some("bh_j11_joint")
    );
    // Distal = proximal × 0.3442622950819672, no offset.
    let v = barrett.joint_values(&[0.3, 2.0, 1.0, 0.5]);
    assert!((v["bh_j13_joint"] - 2.0 * 0.3442622950819672).abs() < 1e-12);
    assert!((v["bh_j21_joint"] - 0.3).abs() < 1e-12);

    let allegro = build("allegro_hand_right.urdf");
    assert_eq!(allegro.independent_joints().len(), 16);
    assert_eq!(limits(&allegro, "joint_12.0").0, [0.263, 1.396]);
    assert_eq!(limits(&allegro, "joint_0.0").0, [-0.47, 0.47]);
    assert_eq!(limits(&allegro, "joint_15.0").0, [-0.162, 1.719]);

    let leap = build("leap_hand_right.urdf");
    // Numeric names, not in chain order: "1" precedes "0".
    assert_eq!(&leap.independent_joints()[..4], ["1", "0", "2", "3"]);
    assert_eq!(limits(&leap, "1").0, [-0.314, 2.23]);
    assert_eq!(limits(&leap, "13").0, [-0.47, 2.443]);
}

#[test]
fn the_grippers_open_as_wide_as_their_files_say() {
    // The hands' README: Franka 80.0 (finger frames), Robotiq 86.0 (the pads' inner faces,
    // which is where the contacts are), WSG 50 130.0 (jaw frames at the −0.01 limit).
    for (file, mm) in [
        ("franka_hand.urdf", 80.0),
        ("robotiq_2f85.urdf", 86.0),
        ("schunk_wsg50.urdf", 130.0),
    ] {
        let opening = build(file).opening();
        assert!(
            (opening[1] * 1e3 - mm).abs() <= 1.0,
            "{file}: {:.1} mm, the README says {mm}",
            opening[1] * 1e3
        );
    }
}

/// The error's field, or a panic when the hand was built.
fn rejected(params: grasp_synth::hands::UrdfParams) -> (String, String) {
    match UrdfHand::new(params) {
        Ok(_) => panic!("accepted"),
        Err(HandError::InvalidParam { field, reason }) => (field, reason),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn each_malformed_description_is_rejected_naming_the_link_or_joint() {
    let hands = real_hands();
    let franka = &hands[0];
    let text = hand_file(franka.file);
    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        text.replacen(from, to, 1)
    };
    let cases: Vec<(&str, String, &str)> = vec![
        ("not XML", text[..text.len() / 2].to_string(), "urdf"),
        (
            "not URDF",
            "<sdf version=\"1.6\"><model name=\"x\"/></sdf>".into(),
            "urdf",
        ),
        (
            "a missing link",
            edit(
                "<child link=\"panda_leftfinger\"/>",
                "<child link=\"panda_leftfingr\"/>",
            ),
            "urdf.joints.panda_finger_joint1.child",
        ),
        (
            "a limit with lower above upper",
            edit(
                "lower=\"0.0\" upper=\"0.04\"",
                "lower=\"0.04\" upper=\"0.0\"",
            ),
            "urdf.joints.panda_finger_joint1.limit",
        ),
        (
            "no movable joint",
            text.replace("type=\"prismatic\"", "type=\"fixed\""),
            "fingers[0].tip_link",
        ),
        (
            "a cycle",
            edit(
                "</robot>",
                "<joint name=\"loop\" type=\"fixed\"><parent link=\"panda_leftfinger\"/><child link=\"panda_hand\"/></joint></robot>",
            ),
            "urdf.links.panda_hand",
        ),
    ];
    for (case, urdf, field) in cases {
        let (got, reason) = rejected(franka.params_with(urdf));
        assert_eq!(got, field, "{case}: {reason}");
        eprintln!("{case}: {got}: {reason}");
    }
    // A fingertip whose chain does not reach the palm: the palm is one finger's link.
    let mut p = franka.params();
    p.palm_link = "panda_rightfinger".into();
    let (field, reason) = rejected(p);
    assert_eq!(field, "fingers[0].tip_link", "{reason}");
    assert!(reason.contains("panda_rightfinger"), "{reason}");
    // URDF 1.2 leaves omitted limits infinite: a chain joint needs finite ones.
    let no_limits = text
        .replacen("<robot ", "<robot version=\"1.2\" ", 1)
        .replacen("lower=\"0.0\" upper=\"0.04\"", "", 1);
    let (field, reason) = rejected(franka.params_with(no_limits));
    assert_eq!(field, "urdf.joints.panda_finger_joint1.limit", "{reason}");
    // An unknown parameter is named as itself.
    use grasp_synth::hands::HandPlugin;
    let mut json = serde_json::to_value(franka.params()).unwrap();
    json["fingertips"] = serde_json::json!(2);
    match grasp_synth::hands::UrdfPlugin::new().build(&json) {
        Err(HandError::InvalidParam { field, .. }) => assert_eq!(field, "fingertips"),
        other => panic!("{other:?}"),
    }
    // A palm link that is not there.
    let mut p = franka.params();
    p.palm_link = "hand".into();
    assert_eq!(rejected(p).0, "palm_link");
}

// One test per hand (numeric IK: the slowest tests of the suite, so that the harness's
// threads share them), in the order of `real_hands`.
#[test]
fn the_franka_hand_plans_joint_values_within_limits_that_reach_the_contacts() {
    real_hand_plans_within_limits(0);
}

#[test]
fn the_robotiq_2f85_plans_joint_values_within_limits_that_reach_the_contacts() {
    real_hand_plans_within_limits(1);
}

#[test]
fn the_schunk_wsg50_plans_joint_values_within_limits_that_reach_the_contacts() {
    real_hand_plans_within_limits(2);
}

#[test]
fn the_barrett_bh282_plans_joint_values_within_limits_that_reach_the_contacts() {
    real_hand_plans_within_limits(3);
}

#[test]
fn the_allegro_hand_plans_joint_values_within_limits_that_reach_the_contacts() {
    real_hand_plans_within_limits(4);
}

#[test]
fn the_leap_hand_plans_joint_values_within_limits_that_reach_the_contacts() {
    real_hand_plans_within_limits(5);
}

#[test]
fn each_real_hand_has_its_planning_test_above() {
    let files: Vec<_> = real_hands().iter().map(|h| h.file).collect();
    assert_eq!(
        files,
        [
            "franka_hand.urdf",
            "robotiq_2f85.urdf",
            "schunk_wsg50.urdf",
            "barrett_bh282.urdf",
            "allegro_hand_right.urdf",
            "leap_hand_right.urdf"
        ]
    );
}

/// Real hand `k` of [`real_hands`]: the scripted operator's grasps, a model, a plan whose
/// joints are within limits and reach the contacts, and on a table no body below it.
fn real_hand_plans_within_limits(k: usize) {
    {
        let real = real_hands().swap_remove(k);
        let hand = UrdfHand::new(real.params()).unwrap();
        let n = hand.fingers();
        let solid = hands::object_for(n);
        let t = std::time::Instant::now();
        let examples = scripted_examples_3d(&hand, &[solid], 4, 1200, 30 + k as u64);
        assert!(
            !examples.is_empty(),
            "{}: the scripted operator found no grasp",
            real.file
        );
        let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
        let planner = Planner::new(&model, &hand).unwrap();
        let mut rng = SplitMix64::new(40 + k as u64);
        let cloud = sample_cloud(solid.random_like(&mut rng), 1200, 0.0005, None, &mut rng);
        let plan = planner
            .plan(&cloud.input, &PlannerSettings::default())
            .unwrap();
        let grasp = plan
            .grasps
            .first()
            .unwrap_or_else(|| panic!("{}: no grasp ({:?})", real.file, plan.reason));
        // On a table under the object's lowest point, no collision body of any grasp dips
        // below it (the hand's boxes, and the bounding boxes of its other shapes).
        let floor = cloud
            .input
            .points
            .iter()
            .map(|p| p[2])
            .fold(f64::INFINITY, f64::min)
            - 0.001;
        let mut on_table = cloud.input.clone();
        on_table.support = Some(grasp_synth::geometry::Support::Plane([
            0.0, 0.0, 1.0, -floor,
        ]));
        let planned = planner.plan(&on_table, &PlannerSettings::default());
        if hand.avoids_obstacles() {
            let on_table = planned.unwrap();
            assert!(
                !on_table.grasps.is_empty(),
                "{}: no grasp on the table",
                real.file
            );
            for g in &on_table.grasps {
                let (lowest, _) = body_z_range(&hand, &g.configuration);
                assert!(
                    lowest >= floor - 1e-9,
                    "{}: a body reaches {lowest:.4}, below the table at {floor:.4}",
                    real.file
                );
            }
        } else {
            // Geometry it cannot check (the Robotiq's inner knuckles hang from a mimic joint
            // off the chains): it refuses a support rather than cross it unseen.
            let refused = planned.map(|_| ()).unwrap_err().to_string();
            assert!(refused.contains("support"), "{}: {refused}", real.file);
        }
        eprintln!(
            "{}: {} examples, plan z′ {} reachable {} in {:?} total",
            real.file,
            examples.len(),
            plan.stages.valid_points,
            plan.stages.reachable_sets,
            t.elapsed()
        );
        let c = &grasp.configuration;
        for j in hand.joint_models() {
            let v = c.joints[&j.name];
            if j.mimics.is_none() {
                assert!(
                    v >= j.limits[0] - 1e-9 && v <= j.limits[1] + 1e-9,
                    "{}: {} = {v} outside {:?}",
                    real.file,
                    j.name,
                    j.limits
                );
            }
        }
        let [w, x, y, z] = [
            c.pose.rotation[0],
            c.pose.rotation[1],
            c.pose.rotation[2],
            c.pose.rotation[3],
        ];
        let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let at = Vector3::new(c.pose.position[0], c.pose.position[1], c.pose.position[2]);
        for (f, contact) in grasp.contacts.iter().enumerate() {
            let local = Point3::from(hand.contact_point(f, &c.joints));
            let world = rot * local + at;
            let target = Point3::new(contact.point[0], contact.point[1], contact.point[2]);
            let off = (world - target).norm();
            assert!(
                off <= 0.002,
                "{}: finger {f} is {:.2} mm off its contact",
                real.file,
                off * 1e3
            );
        }
    }
}

/// The world pose of a configuration's palm.
fn palm_pose(c: &grasp_synth::hands::Configuration) -> nalgebra::Isometry3<f64> {
    let [w, x, y, z] = [
        c.pose.rotation[0],
        c.pose.rotation[1],
        c.pose.rotation[2],
        c.pose.rotation[3],
    ];
    nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(c.pose.position[0], c.pose.position[1], c.pose.position[2]),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z)),
    )
}

/// The lowest and highest z of the bounding boxes of a configuration's collision bodies.
fn body_z_range(hand: &UrdfHand, c: &grasp_synth::hands::Configuration) -> (f64, f64) {
    let palm = palm_pose(c);
    hand.collision_bodies(&c.joints)
        .iter()
        .flat_map(|(_, pose, shape)| {
            let [a, b, h] = shape.half_box();
            let world = palm * pose;
            (0..8).map(move |k| {
                let corner = Point3::new(
                    if k & 1 == 0 { -a } else { a },
                    if k & 2 == 0 { -b } else { b },
                    if k & 4 == 0 { -h } else { h },
                );
                (world * corner).z
            })
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), z| {
            (lo.min(z), hi.max(z))
        })
}

#[test]
fn the_franka_hands_boxes_from_its_urdf_keep_out_of_a_bar_and_above_the_table() {
    // A bar 30 × 2 × 2 cm lying on a table, sampled with 0.5 mm of noise; contact pairs across
    // its middle. Judged independently by parry: no box of the hand (palm, fingers) may
    // overlap the bar shrunk by 4 mm (the pads press its faces within the 2 mm IK
    // tolerance), and none may reach below the table. Before the hand took its collision
    // geometry from the URDF, solutions came in along the bar through it.
    use grasp_synth::geometry::{CloudInput, FeatureSettings, Sampling, Support, Surface};
    use grasp_synth::hands::urdf_collision::Shape;
    use parry3d_f64::math::{Pose, Rotation, Vector};
    use parry3d_f64::shape::Cuboid;
    let hand = build("franka_hand.urdf");
    let (hx, hy, hz) = (0.15, 0.01, 0.01);
    let mut rng = SplitMix64::new(21);
    let mut points = Vec::new();
    let faces = [(hy * hz, 0), (hx * hz, 1), (hx * hy, 2)];
    let total: f64 = faces.iter().map(|f| f.0).sum();
    while points.len() < 3000 {
        let mut pick = rng.range(0.0, total);
        let axis = faces
            .iter()
            .find(|f| {
                pick -= f.0;
                pick <= 0.0
            })
            .map_or(2, |f| f.1);
        let half = [hx, hy, hz];
        let mut p = [0.0; 3];
        for (k, v) in p.iter_mut().enumerate() {
            *v = rng.range(-half[k], half[k]);
        }
        p[axis] = if rng.next_f64() < 0.5 {
            -half[axis]
        } else {
            half[axis]
        };
        if p[2] <= -hz + 1e-9 {
            continue; // the face on the table is not seen
        }
        points.push([
            p[0] + 0.0005 * rng.normal(),
            p[1] + 0.0005 * rng.normal(),
            p[2] + hz + 0.0005 * rng.normal(),
        ]);
    }
    let input = CloudInput {
        points,
        normals: None,
        center_of_mass: Some([0.0, 0.0, hz]),
        viewpoint: None,
        support: Some(Support::Plane([0.0, 0.0, 1.0, 0.0])),
        keep_out: Vec::new(),
    };
    let surface =
        Surface::from_input(&input, &Sampling::Count(3000), &FeatureSettings::default()).unwrap();
    let Surface::Cloud(cloud) = &surface else {
        unreachable!()
    };
    // Pairs across the bar (y faces), within 4 cm of its middle.
    let side = |sign: f64| -> Vec<usize> {
        (0..cloud.len())
            .filter(|&i| {
                let p = cloud.points()[i];
                (p.y - sign * hy).abs() < 0.001 && p.x.abs() < 0.04 && (p.z - hz).abs() < 0.006
            })
            .collect()
    };
    let (left, right) = (side(-1.0), side(1.0));
    // Shrunk by 4 mm: the 2 mm IK tolerance, the 1 mm the planner allows for noise, and
    // 1 mm for a finger cutting between the samples (2.5 mm apart).
    let bar = Cuboid::new(Vector::new(hx - 0.004, hy - 0.004, hz - 0.004));
    let bar_at = Pose::from_parts(Vector::new(0.0, 0.0, hz), Rotation::IDENTITY);
    let (mut configurations, mut pairs) = (0, 0);
    // Each left point with the right point straight across from it.
    let across = |a: usize| -> usize {
        let p = cloud.points()[a];
        *right
            .iter()
            .min_by(|&&i, &&j| {
                let d = |k: usize| {
                    let q = cloud.points()[k];
                    (q.x - p.x).abs() + (q.z - p.z).abs()
                };
                d(i).total_cmp(&d(j))
            })
            .unwrap()
    };
    for &a in left.iter().step_by(left.len().div_ceil(12).max(1)) {
        let b = across(a);
        let found = hand.configurations(&surface, &[a, b]);
        pairs += usize::from(!found.is_empty());
        for c in &found {
            configurations += 1;
            assert!(body_z_range(&hand, c).0 >= -1e-9, "below the table");
            let palm = palm_pose(c);
            for (link, pose, shape) in hand.collision_bodies(&c.joints) {
                let Shape::Cuboid(h) = shape else {
                    panic!("the Franka hand's URDF has boxes only")
                };
                let world = palm * pose;
                let (t, r) = (world.translation.vector, world.rotation);
                let at = Pose::from_parts(
                    Vector::new(t.x, t.y, t.z),
                    Rotation::from_xyzw(r.i, r.j, r.k, r.w),
                );
                let hit = parry3d_f64::query::intersection_test(
                    &at,
                    &Cuboid::new(Vector::new(h[0], h[1], h[2])),
                    &bar_at,
                    &bar,
                )
                .unwrap()
                .intersecting;
                assert!(
                    !hit,
                    "{link} overlaps the bar: palm at {:?}",
                    c.pose.position
                );
            }
        }
    }
    assert!(
        pairs >= 6,
        "{pairs} pairs held, {configurations} configurations"
    );

    // A shelf 3 cm above the bar as a keep-out box: no body reaches into it, and without it
    // some configurations did.
    let shelf = 2.0 * hz + 0.03;
    let mut under_shelf = input.clone();
    under_shelf.keep_out = vec![[[-1.0, -1.0, shelf], [1.0, 1.0, shelf + 0.01]]];
    let shelved = Surface::from_input(
        &under_shelf,
        &Sampling::Count(3000),
        &FeatureSettings::default(),
    )
    .unwrap();
    let (mut above, mut below) = (0, 0);
    for &a in left.iter().step_by(left.len().div_ceil(12).max(1)) {
        let b = across(a);
        for c in &hand.configurations(&surface, &[a, b]) {
            above += usize::from(body_z_range(&hand, c).1 > shelf);
        }
        for c in &hand.configurations(&shelved, &[a, b]) {
            below += 1;
            let (_, highest) = body_z_range(&hand, c);
            assert!(
                highest <= shelf + 1e-9,
                "a body reaches {highest:.4} into the shelf"
            );
        }
    }
    assert!(
        above > 0,
        "no configuration reached the shelf's height: it tests nothing"
    );
    eprintln!("{above} configurations reach the shelf's height without it, {below} under it");
}

#[test]
fn a_urdf_hand_whose_geometry_it_cannot_check_refuses_supports() {
    // The Franka file with its palm's box turned into a mesh: the planner cannot keep that
    // link out of a table, so the hand says it does not avoid obstacles (a cloud with a
    // support gets a 422) and lists the link.
    let real = real_hands()
        .into_iter()
        .find(|h| h.file == "franka_hand.urdf")
        .unwrap();
    let text = hand_file(real.file).replacen(
        r#"<box size="0.063252 0.204416 0.091887"/>"#,
        r#"<mesh filename="package://franka/hand.stl"/>"#,
        1,
    );
    let hand = UrdfHand::new(real.params_with(text)).unwrap();
    assert!(!hand.avoids_obstacles());
    let parsed = hand.describe().unwrap();
    assert_eq!(
        parsed["unchecked_links"],
        serde_json::json!(["panda_hand"]),
        "{parsed}"
    );
    assert!(build("franka_hand.urdf").avoids_obstacles());
}

#[test]
fn a_urdf_gripper_plans_on_a_contour_with_its_palm_above_the_plane() {
    use grasp_synth::sim::{Shape, ShapeKind};
    let franka = &real_hands()[0];
    let mut params = franka.params();
    params.dims = grasp_synth::hands::Dims::Two;
    let hand = UrdfHand::new(params).unwrap();
    // The first reachable force-closure pair of random ones on each of a few contours.
    use grasp_synth::geometry::{FeatureSettings, ObjectInput, Sampling, Surface};
    use grasp_synth::training::{Label, TrainingExample};
    let mut rng = SplitMix64::new(3);
    let mut examples = Vec::new();
    for kind in [ShapeKind::Rectangle, ShapeKind::Circle, ShapeKind::Ellipse].repeat(3) {
        let shape = Shape::random(kind, &mut rng, 120);
        let object = ObjectInput {
            contour: shape.contour,
            center_of_mass: None,
        };
        let surface =
            Surface::from_input(&object, &Sampling::default(), &FeatureSettings::default())
                .unwrap();
        let found = (0..400).find_map(|_| {
            let set = [rng.below(surface.len()), rng.below(surface.len())];
            (set[0] != set[1] && hand.reachable(&surface, &set) && surface.force_closure(&set, 0.5))
                .then_some(set)
        });
        if let Some(set) = found {
            examples.push(TrainingExample {
                id: examples.len() as i64 + 1,
                object: object.into(),
                contacts: set.iter().map(|&i| surface.source_index(i)).collect(),
                joints: None,
                label: Label::Good,
                task: "default".into(),
            });
        }
    }
    assert!(examples.len() >= 5, "{} examples", examples.len());
    let model = train(&hand, "default", &examples, &TrainingSettings::default()).unwrap();
    let planner = Planner::new(&model, &hand).unwrap();
    let shape = Shape::new(ShapeKind::Hexagon, 0.05, 0.8, 0.5, [0.1, -0.2], 300);
    let object = ObjectInput {
        contour: shape.contour,
        center_of_mass: None,
    };
    let plan = planner.plan(&object, &PlannerSettings::default()).unwrap();
    let grasp = plan.grasps.first().expect("a grasp on the hexagon");
    let c = &grasp.configuration;
    // The palm is above the plane, the contacts in it (z = 0) where forward kinematics puts
    // the fingers.
    assert!(c.pose.position[2] > 0.0, "palm at {:?}", c.pose.position);
    let q = &c.pose.rotation;
    let rot = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    let at = Vector3::new(c.pose.position[0], c.pose.position[1], c.pose.position[2]);
    for (f, contact) in grasp.contacts.iter().enumerate() {
        let world = rot * Point3::from(hand.contact_point(f, &c.joints)) + at;
        let target = Point3::new(contact.point[0], contact.point[1], 0.0);
        assert!(
            (world - target).norm() <= 0.002,
            "finger {f}: {world} vs {target}"
        );
    }
}

#[test]
fn forward_kinematics_matches_the_figures_computed_from_the_files() {
    use std::collections::BTreeMap;
    // The hands' README (computed there with yourdfpy, cross-checked by numpy).
    let at = |hand: &UrdfHand, f: usize, joints: &BTreeMap<String, f64>, local: [f64; 3]| {
        let (o, r) = hand.tip_pose(f, joints);
        let v = Vector3::from(o)
            + nalgebra::Matrix3::from_row_slice(&r.concat()) * Vector3::from(local);
        Point3::from(v)
    };
    // Barrett, fingers straight, spread 0: F3–F1 tips 336.1 mm apart (the tip is the centre
    // of the distal box face farthest from the distal joint).
    let barrett = build("barrett_bh282.urdf");
    let tip = [-0.019111 - 0.057184 / 2.0, 0.015394, 0.0006];
    let zero = BTreeMap::new();
    let d = (at(&barrett, 0, &zero, tip) - at(&barrett, 2, &zero, tip)).norm();
    assert!((d * 1e3 - 336.1).abs() < 0.5, "{:.1} mm", d * 1e3);
    // Allegro, every joint at its upper limit: thumb and index tips (the tip links'
    // origins) 82.4 mm apart.
    let allegro = build("allegro_hand_right.urdf");
    let upper: BTreeMap<String, f64> = allegro
        .joint_models()
        .iter()
        .map(|j| (j.name.clone(), j.limits[1]))
        .collect();
    let d = (at(&allegro, 0, &upper, [0.0; 3]) - at(&allegro, 3, &upper, [0.0; 3])).norm();
    assert!((d * 1e3 - 82.4).abs() < 0.5, "{:.1} mm", d * 1e3);
}

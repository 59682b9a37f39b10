use super::jaw3d::*;
use super::*;
use crate::geometry::cloud::Cells;
use crate::geometry::{CloudSurface, Vec3};
use crate::geometry::{FeatureSettings, ObjectInput, Sampling};
use crate::hands::HandPlugin;
use crate::sim::{Shape, ShapeKind};
use serde_json::json;

fn jaw() -> Arc<dyn Hand> {
    ParallelJawPlugin::new()
        .build(&json!({"min_aperture": 0.0, "max_aperture": 0.08, "finger_width": 0.01, "finger_depth": 0.02}))
        .unwrap()
}

fn surface(contour: Vec<[f64; 2]>, z: usize) -> Surface {
    Surface::from_input(
        &ObjectInput {
            contour,
            center_of_mass: None,
        },
        &Sampling::Count(z),
        &FeatureSettings::default(),
    )
    .unwrap()
}

#[test]
fn params_are_validated_with_the_field_named() {
    let err = |v| match ParallelJawPlugin::new().build(&v).unwrap_err() {
        HandError::InvalidParam { field, .. } => field,
        e => panic!("{e}"),
    };
    assert_eq!(err(json!({"min_aperture": 0.0})), "max_aperture");
    assert_eq!(err(json!({"max_aperture": "wide"})), "max_aperture");
    assert_eq!(
        err(json!({"max_aperture": 0.05, "min_aperture": 0.06})),
        "min_aperture"
    );
    assert_eq!(
        err(json!({"max_aperture": 0.05, "finger_width": -1.0})),
        "finger_width"
    );
    assert_eq!(
        err(json!({"max_aperture": 0.05, "finger_depth": 0.0})),
        "finger_depth"
    );
    assert_eq!(err(json!({"max_aperture": 0.05, "colour": 3})), "colour");
    assert!(ParallelJawPlugin::new().build(&json!([1, 2])).is_err());
    let h = ParallelJawPlugin::new()
        .build(&json!({"max_aperture": 0.05}))
        .unwrap();
    assert_eq!(h.params()["finger_depth"], json!(0.02));
}

#[test]
fn a_square_is_reachable_across_but_not_along_a_side() {
    // 4 cm square, 40 samples: sample 5 is the middle of the bottom side, 25 of the top.
    let s = surface(vec![[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]], 40);
    let h = jaw();
    assert!(h.reachable(&s, &[5, 25]));
    assert!(!h.reachable(&s, &[3, 7]), "two points of one side");
    let big = surface(vec![[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]], 40);
    assert!(!h.reachable(&big, &[5, 25]), "wider than the aperture");
    let conf = h.configurations(&s, &[5, 25]);
    assert_eq!(conf.len(), 1);
    assert!((conf[0].joints["opening"] - 0.04).abs() < 1e-9);
    assert!((conf[0].pose.position[0] - 0.02).abs() < 1e-9);
    assert!((conf[0].pose.rotation[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
}

#[test]
fn the_convex_and_hull_shortcuts_agree_with_plain_ray_casts() {
    let jaw = ParallelJaw::new(ParallelJawParams {
        min_aperture: 0.0,
        max_aperture: 0.08,
        ..ParallelJawParams::EXAMPLE
    })
    .unwrap();
    let mut rng = crate::rng::SplitMix64::new(5);
    let mut surfaces: Vec<(String, Surface, bool)> = [
        ShapeKind::Ellipse,
        ShapeKind::Egg,
        ShapeKind::Square,
        ShapeKind::Triangle,
        ShapeKind::Pentagon,
        ShapeKind::Rhombus,
        ShapeKind::Star,
        ShapeKind::Cross,
        ShapeKind::LShape,
    ]
    .into_iter()
    .map(|kind| {
        let shape = Shape::random(kind, &mut rng, 150);
        let convex = !matches!(kind, ShapeKind::Star | ShapeKind::Cross | ShapeKind::LShape);
        (format!("{kind:?}"), surface(shape.contour, 150), convex)
    })
    .collect();
    // A 4-vertex CAD outline, where samples land a hair before the corners.
    let cad = vec![[0.0, 0.0], [0.05, 0.0], [0.05, 0.05], [0.0, 0.05]];
    surfaces.push(("cad square".into(), surface(cad, 40), true));
    for (name, surface, convex) in &surfaces {
        let Surface::Contour(s) = surface else {
            unreachable!("a contour")
        };
        assert_eq!(s.is_convex(), *convex, "{name}");
        let (mut reachable, mut along) = (0, 0);
        for i in 0..s.len() {
            for j in i + 1..s.len() {
                if !jaw.closing_line_enters(s, i, j) {
                    continue;
                }
                let gap = s.distance_to_boundary((s.points()[i] + s.points()[j]) * 0.5);
                if gap < 1e-9 * s.radius() {
                    // The chord runs along a side: never a grasp.
                    assert!(
                        !jaw.reachable(surface, &[i, j]),
                        "{name} {i} {j} along a side"
                    );
                    along += 1;
                } else if gap > 1e-6 * s.radius() {
                    // Clear of the boundary, where ray casts are well conditioned.
                    let plain = jaw.free_by_rays(s, i, j, false);
                    assert_eq!(jaw.reachable(surface, &[i, j]), plain, "{name} {i} {j}");
                    reachable += usize::from(plain);
                }
            }
        }
        assert!(reachable > 100, "{name}: {reachable}");
        if name == "cad square" {
            assert!(along > 0, "the CAD square has chords along its sides");
        }
    }
}

#[test]
fn a_segment_leaving_the_object_or_a_blocked_jaw_is_not_reachable() {
    // A U shape opening upward: the two arm tips cannot be closed on (segment crosses air),
    // and closing across the gap from inside the arms' inner walls is blocked.
    let u = vec![
        [0.0, 0.0],
        [0.06, 0.0],
        [0.06, 0.04],
        [0.045, 0.04],
        [0.045, 0.015],
        [0.015, 0.015],
        [0.015, 0.04],
        [0.0, 0.04],
    ];
    let s = surface(u, 400);
    let h = jaw();
    let Surface::Contour(c) = &s else {
        unreachable!("a contour")
    };
    let near = |x: f64, y: f64| {
        (0..c.len())
            .min_by(|&a, &b| {
                let pa = c.points()[a] - Vec2::new(x, y);
                let pb = c.points()[b] - Vec2::new(x, y);
                pa.length().total_cmp(&pb.length())
            })
            .unwrap()
    };
    // Outer walls of the left arm, across: fine.
    assert!(h.reachable(&s, &[near(0.0, 0.03), near(0.015, 0.03)]));
    // Outer left wall to outer right wall at arm height: the segment crosses the gap.
    assert!(!h.reachable(&s, &[near(0.0, 0.03), near(0.06, 0.03)]));
    // Bottom to the gap's floor: the jaw at the floor must come from above, through the
    // gap, which is free, so this is reachable; bottom to the arm top is too, but the
    // inner floor to the outer bottom with a 3 cm jaw depth is still free.
    assert!(h.reachable(&s, &[near(0.03, 0.0), near(0.03, 0.015)]));
    let deep = ParallelJawPlugin::new()
        .build(&json!({"max_aperture": 0.08, "finger_depth": 0.05}))
        .unwrap();
    // A 5 cm deep jaw on the inner wall of the left arm hits the right arm.
    assert!(!deep.reachable(&s, &[near(0.0, 0.03), near(0.015, 0.03)]));
    assert!(h.reachable(&s, &[near(0.0, 0.03), near(0.015, 0.03)]));
}

/// The surface of a box's face samples, every point kept.
fn box_surface(points: Vec<[f64; 3]>, center_of_mass: [f64; 3]) -> Surface {
    let cloud = crate::geometry::CloudInput {
        center_of_mass: Some(center_of_mass),
        ..cloud_input(points, None)
    };
    sampled(&cloud, Sampling::Count(100_000))
}

/// A cloud of these points (and normals), nothing else given.
fn cloud_input(
    points: Vec<[f64; 3]>,
    normals: Option<Vec<[f64; 3]>>,
) -> crate::geometry::CloudInput {
    crate::geometry::CloudInput {
        points,
        normals,
        center_of_mass: None,
        viewpoint: None,
        support: None,
        keep_out: Vec::new(),
    }
}

/// The surface of `cloud` sampled so, with the default features.
fn sampled(cloud: &crate::geometry::CloudInput, sampling: Sampling) -> Surface {
    Surface::from_input(cloud, &sampling, &FeatureSettings::default()).unwrap()
}

/// The samples nearest to `a` and `b`, as a sorted contact set.
fn pair(s: &Surface, a: [f64; 3], b: [f64; 3]) -> [usize; 2] {
    let near = |p: [f64; 3]| {
        (0..s.len())
            .min_by(|&x, &y| {
                let d = |k: usize| {
                    let q = s.point(k);
                    (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)
                };
                d(x).total_cmp(&d(y))
            })
            .unwrap()
    };
    let (i, j) = (near(a), near(b));
    if i < j { [i, j] } else { [j, i] }
}

#[test]
fn a_3d_jaw_keeps_its_aperture_clearance() {
    // A 78 mm wide box, 4 cm deep and tall: an 80 mm jaw would close on it at 2 mm from
    // its limit; with the default 5 mm clearance it does not try, with none it does.
    let mut points = Vec::new();
    for a in 0..=39 {
        for b in 0..=20 {
            let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
            points.push([u, v, 0.0]);
            points.push([u, v, 0.04]);
            points.push([u, 0.0, v]);
            points.push([u, 0.04, v]);
        }
    }
    for a in 0..=20 {
        for b in 0..=20 {
            let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
            points.push([0.0, u, v]);
            points.push([0.078, u, v]);
        }
    }
    let s = box_surface(points, [0.039, 0.02, 0.02]);
    let set = pair(&s, [0.0, 0.02, 0.02], [0.078, 0.02, 0.02]);
    let with = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    assert!(!with.reachable(&s, &set));
    assert!(with.configurations(&s, &set).is_empty());
    let without = ParallelJaw::new(ParallelJawParams {
        aperture_clearance: 0.0,
        ..ParallelJawParams::EXAMPLE_3D
    })
    .unwrap();
    assert!(without.reachable(&s, &set));
    let err = ParallelJawPlugin::new()
        .build(&json!({"max_aperture": 0.08, "aperture_clearance": 0.09, "dims": "3d"}))
        .unwrap_err();
    assert!(
        matches!(err, HandError::InvalidParam { ref field, .. } if field == "aperture_clearance"),
        "{err}"
    );
    // A 2D jaw does not use it, and keeps accepting what it accepted.
    assert!(
        ParallelJawPlugin::new()
            .build(&json!({"max_aperture": 0.004, "aperture_clearance": 0.005}))
            .is_ok()
    );
}

#[test]
fn a_3d_jaw_opens_wider_past_a_contact_on_a_views_hidden_side() {
    // A box `w` wide along x, 4 cm deep and tall, on the table, seen from the -x side
    // and above (its top and its x = 0 face) with its center given: the x = w face is
    // mirrored. Across x, a 75 mm jaw (80 mm less the 5 mm clearance) reaches a 73.5 mm
    // box when it sees both faces, but not with one of them mirrored; a 71 mm one it
    // reaches either way.
    let faces = |w: f64, whole: bool| {
        let mut points = Vec::new();
        let n = (w / 0.002).round() as usize;
        for a in 0..=n {
            for b in 0..=20 {
                points.push([w * a as f64 / n as f64, b as f64 * 0.002, 0.04]);
            }
        }
        for a in 1..20 {
            for b in 0..=20 {
                let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
                points.push([0.0, u, v]);
                if whole {
                    points.push([w, u, v]);
                }
            }
        }
        points
    };
    let surface = |w: f64, whole: bool| {
        let cloud = crate::geometry::CloudInput {
            center_of_mass: Some([w / 2.0, 0.02, 0.02]),
            viewpoint: (!whole).then_some([-0.3, 0.02, 0.3]),
            support: Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
            ..cloud_input(faces(w, whole), None)
        };
        Surface::from_input_completed(
            &cloud,
            &Sampling::Count(100_000),
            &FeatureSettings::default(),
            !whole,
        )
        .unwrap()
    };
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    for (w, whole, reached) in [
        (0.0735, true, true),
        (0.0735, false, false),
        (0.071, false, true),
    ] {
        let s = surface(w, whole);
        let set = pair(&s, [0.0, 0.02, 0.02], [w, 0.02, 0.02]);
        assert_eq!(
            s.is_observed(set[0]) && s.is_observed(set[1]),
            whole,
            "{w} {whole}"
        );
        assert_eq!(
            hand.reachable(&s, &set),
            reached,
            "{w} m, both faces seen {whole}"
        );
    }
}

#[test]
fn a_3d_jaw_closes_across_a_box_with_a_proper_pose() {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    assert_eq!(hand.dims(), Dims::Three);
    let s = box_surface(cube_points(), [0.02, 0.02, 0.02]);
    let near = |p: [f64; 3]| {
        let p = Vec3::from_array(p);
        (0..s.len())
            .min_by(|&a, &b| {
                let da =
                    (Vec3::from_array([s.point(a)[0], s.point(a)[1], s.point(a)[2]]) - p).length();
                let db =
                    (Vec3::from_array([s.point(b)[0], s.point(b)[1], s.point(b)[2]]) - p).length();
                da.total_cmp(&db)
            })
            .unwrap()
    };
    let (i, j) = (near([0.0, 0.02, 0.02]), near([0.04, 0.02, 0.02]));
    let set = if i < j { [i, j] } else { [j, i] };
    assert!(hand.reachable(&s, &set));
    let configurations = hand.configurations(&s, &set);
    assert!(!configurations.is_empty());
    for c in &configurations {
        assert!((c.joints["opening"] - 0.04).abs() < 1e-9);
        let q = &c.pose.rotation;
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[0], q[1], q[2], q[3],
        ));
        let x = q * nalgebra::Vector3::x();
        let y = q * nalgebra::Vector3::y();
        let z = q * nalgebra::Vector3::z();
        // Right-handed: y = z × x.
        assert!((z.cross(&x) - y).norm() < 1e-9, "{x:?} {y:?} {z:?}");
        // x is the closing line, z the approach, perpendicular to it.
        assert!((x.x.abs() - 1.0).abs() < 1e-9, "{x:?}");
        assert!(z.x.abs() < 1e-9, "{z:?}");
    }
    // Two points of one face: the closing line does not enter.
    let (k, l) = (near([0.0, 0.01, 0.01]), near([0.0, 0.03, 0.03]));
    assert!(!hand.reachable(&s, &[k.min(l), k.max(l)]));
    // Wider than the aperture.
    let narrow = ParallelJaw::new(ParallelJawParams {
        max_aperture: 0.03,
        ..ParallelJawParams::EXAMPLE_3D
    })
    .unwrap();
    assert!(!narrow.reachable(&s, &set), "wider than the aperture");
    // A plate 1 cm behind the face x = 0, larger than the jaw can reach around: the jaw
    // at that contact, 2 cm deep, has no room on any approach.
    let mut walled = cube_points();
    for a in -30..=50 {
        for b in -30..=50 {
            walled.push([-0.01, a as f64 * 0.002, b as f64 * 0.002]);
        }
    }
    let w = box_surface(walled, [0.02, 0.02, 0.02]);
    // The cube's points keep their indices: the plate was appended.
    assert!(!hand.reachable(&w, &set), "a jaw inside the plate");
}

/// A 4 cm cube standing on z = 0, sampled on a 2 mm grid over its faces.
fn cube_points() -> Vec<[f64; 3]> {
    let mut points = Vec::new();
    for a in 0..=20 {
        for b in 0..=20 {
            let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
            for w in [0.0, 0.04] {
                points.push([u, v, w]);
                points.push([u, w, v]);
                points.push([w, u, v]);
            }
        }
    }
    points
}

/// The cube with obstacles, and its pair across x at mid-height.
fn cube_scene(
    extra: Vec<[f64; 3]>,
    support: Option<crate::geometry::Support>,
    keep_out: Vec<[[f64; 3]; 2]>,
) -> (Surface, [usize; 2]) {
    let mut points = cube_points();
    points.extend(extra);
    let cloud = crate::geometry::CloudInput {
        points,
        normals: None,
        center_of_mass: Some([0.02, 0.02, 0.02]),
        viewpoint: None,
        support,
        keep_out,
    };
    let s = Surface::from_input(
        &cloud,
        &Sampling::Count(100_000),
        &FeatureSettings::default(),
    )
    .unwrap();
    let set = pair(&s, [0.0, 0.02, 0.02], [0.04, 0.02, 0.02]);
    (s, set)
}

/// The approach direction (the pose's z axis) of each configuration.
fn approaches(hand: &ParallelJaw, s: &Surface, set: &[usize]) -> Vec<[f64; 3]> {
    hand.configurations(s, set)
        .iter()
        .map(|c| {
            let q = &c.pose.rotation;
            let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            ));
            let z = q * nalgebra::Vector3::z();
            [z.x, z.y, z.z]
        })
        .collect()
}

#[test]
fn the_palm_is_the_hands_real_body() {
    // A post 5 cm beyond the cube's side x = 0.04, as tall as three cubes: the jaws'
    // sweep (to 2 cm past the full opening) misses it, the 20 cm wide palm of a hand
    // coming from above does not.
    let mut post = Vec::new();
    for a in 0..=5 {
        for b in 0..=75 {
            let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
            post.push([0.09, 0.01 + 2.0 * u, v]);
            post.push([0.10, 0.01 + 2.0 * u, v]);
            post.push([0.09 + u, 0.01, v]);
            post.push([0.09 + u, 0.03, v]);
        }
    }
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    let from_above = |dirs: &[[f64; 3]]| dirs.iter().any(|z| z[2] < -0.99);
    let (free, set) = cube_scene(Vec::new(), None, Vec::new());
    assert!(from_above(&approaches(&hand, &free, &set)), "free cube");
    let (s, set) = cube_scene(post, None, Vec::new());
    let dirs = approaches(&hand, &s, &set);
    assert!(!from_above(&dirs), "the palm over the post: {dirs:?}");
    assert!(!dirs.is_empty(), "other approaches stay free");
    // A palm only as wide as the jaws' reach comes in from above.
    let slim = ParallelJaw::new(ParallelJawParams {
        palm_width: 0.08,
        ..ParallelJawParams::EXAMPLE_3D
    })
    .unwrap();
    assert!(from_above(&approaches(&slim, &s, &set)));
}

#[test]
fn no_part_of_the_hand_crosses_the_support_plane() {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    let (free, set) = cube_scene(Vec::new(), None, Vec::new());
    let dirs = approaches(&hand, &free, &set);
    assert!(dirs.iter().any(|z| z[2] > 0.5), "from below: {dirs:?}");
    let table = crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0]);
    let (s, set) = cube_scene(Vec::new(), Some(table), Vec::new());
    let dirs = approaches(&hand, &s, &set);
    assert!(!dirs.is_empty());
    // Coming in level, the 6.3 cm palm would reach below the table: only approaches
    // from above are left.
    for z in &dirs {
        assert!(z[2] < -0.5, "{dirs:?}");
    }
    // The plane as a multiple of itself is the same plane.
    let scaled = crate::geometry::Support::Plane([0.0, 0.0, 3.0, 0.0]);
    let (t, set2) = cube_scene(Vec::new(), Some(scaled), Vec::new());
    assert_eq!(approaches(&hand, &t, &set2), dirs);
}

#[test]
fn keep_out_boxes_close_the_approaches_through_them() {
    let hand = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).unwrap();
    // A shelf 2 cm above the cube.
    let shelf = vec![[[-0.2, -0.2, 0.06], [0.2, 0.2, 0.07]]];
    let (s, set) = cube_scene(Vec::new(), None, shelf);
    let dirs = approaches(&hand, &s, &set);
    assert!(!dirs.is_empty());
    for z in &dirs {
        assert!(
            z[2] > -0.5,
            "under a shelf nothing comes from above: {dirs:?}"
        );
    }
}

/// A cup's wall, as a scanner gives it: a cylindrical shell (outer radius 40 mm, wall
/// `wall` thick, 40 mm high, open at the top) on a table, 4,000 points with 0.5 mm of
/// noise and their true normals.
fn cup(wall: f64) -> Surface {
    let mut rng = crate::rng::SplitMix64::new(11);
    let (ro, ri, h) = (0.04, 0.04 - wall, 0.04);
    let (outer, inner, rim) = (ro * h, ri * h, (ro * ro - ri * ri) / 2.0);
    let mut points = Vec::new();
    let mut normals = Vec::new();
    while points.len() < 4000 {
        let t = rng.range(0.0, std::f64::consts::TAU);
        let pick = rng.range(0.0, outer + inner + rim);
        let (r, z, n) = if pick < outer {
            (ro, rng.range(0.0, h), [t.cos(), t.sin(), 0.0])
        } else if pick < outer + inner {
            (ri, rng.range(0.0, h), [-t.cos(), -t.sin(), 0.0])
        } else {
            (rng.range(ri, ro), h, [0.0, 0.0, 1.0])
        };
        let mut jitter = || 0.0005 * rng.normal();
        let (dx, dy, dz) = (jitter(), jitter(), jitter());
        points.push([r * t.cos() + dx, r * t.sin() + dy, z + dz]);
        normals.push(n);
    }
    with_normals(
        points,
        normals,
        Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
    )
}

/// A cloud with its true normals, as the service builds it.
fn with_normals(
    points: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
    support: Option<crate::geometry::Support>,
) -> Surface {
    let input = crate::geometry::CloudInput {
        support,
        ..cloud_input(points, Some(normals))
    };
    sampled(&input, Sampling::default())
}

/// Pairs across the cup's wall (within `wall` + 2 mm, facing opposite ways) the Franka
/// jaw reaches, of those tried.
fn wall_pinches(wall: f64) -> (usize, usize) {
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let s = cup(wall);
    let Surface::Cloud(c) = &s else {
        unreachable!()
    };
    let (mut tried, mut reached) = (0, 0);
    for i in 0..c.points().len() {
        for j in i + 1..c.points().len() {
            let (a, b) = (c.points()[i], c.points()[j]);
            if (a - b).length() > wall + 0.002 || c.normal(i).dot(c.normal(j)) > -0.9 || a.z > 0.035
            {
                continue;
            }
            tried += 1;
            reached += usize::from(hand.reachable(&s, &[i, j]));
        }
    }
    (tried, reached)
}

#[test]
fn the_jaw_pinches_a_cups_wall_from_above() {
    // A flat 21 mm pad cannot lie on the inside of a 37 mm radius wall at its contact (the
    // wall comes 1.5 mm into it at its edges), and the line between two noisy points
    // 3 mm apart is rarely square to the wall: before the pads closed square to the
    // faces and rested on a concave one, 4 of 3,874 pairs across the 3 mm wall were
    // reachable (1,420 now).
    for wall in [0.003, 0.005] {
        let (tried, reached) = wall_pinches(wall);
        eprintln!(
            "wall {:.0} mm: {reached} of {tried} pairs across it reached",
            wall * 1e3
        );
        assert!(tried > 100, "{tried}");
        assert!(reached * 20 >= tried, "{reached} of {tried}");
    }
}

/// A vertical plate 3 mm thick (y from 0 to 3 mm, 60 × 40 mm), both faces on a 1 mm
/// grid with their true normals; with `lip`, the face at y = 0 carries a step 3 mm high
/// beside x = 9 mm: flat at y = −3 mm for x ≤ 2 mm, then a 30° slope back to the face at
/// x = 7.2 mm. Returns the surface and the pair across the plate at x = 9, z = 20 mm.
fn plate(lip: bool) -> (Surface, [usize; 2]) {
    let slope: f64 = 3.0 / 5.2;
    let tilt = (1.0 + slope * slope).sqrt();
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for a in 0..=60 {
        let x = (a as f64 - 30.0) * 1e-3;
        for b in 0..=40 {
            let z = b as f64 * 1e-3;
            let (y, n) = match x {
                x if lip && x <= 0.002 => (-0.003, [0.0, -1.0, 0.0]),
                x if lip && x < 0.0072 => (
                    -0.003 + (x - 0.002) * slope,
                    [slope / tilt, -1.0 / tilt, 0.0],
                ),
                _ => (0.0, [0.0, -1.0, 0.0]),
            };
            points.push([x, y, z]);
            normals.push(n);
            points.push([x, 0.003, z]);
            normals.push([0.0, 1.0, 0.0]);
        }
    }
    let s = with_normals(points, normals, None);
    let Surface::Cloud(c) = &s else {
        unreachable!()
    };
    let nearest = |at: Vec3| {
        (0..c.points().len())
            .min_by(|&i, &j| {
                (c.points()[i] - at)
                    .length()
                    .total_cmp(&(c.points()[j] - at).length())
            })
            .unwrap()
    };
    let pair = [
        nearest(Vec3::new(0.009, 0.0, 0.02)),
        nearest(Vec3::new(0.009, 0.003, 0.02)),
    ];
    (s, pair)
}

#[test]
fn a_step_beside_a_square_pad_is_a_collision() {
    // A flat pad square to a face may rest a little behind its contact where the face
    // curves away from it (the inside of a bowl), not on a step 3 mm high a few
    // millimetres beside it: the pad stops on the step, not on the contact.
    // Set back half a half pad (DEPTHS), the pad's tip ends 5.25 mm past the contact,
    // before the step's part proud by more than the clearance: that grasp is free.
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let centred = |s: &Surface, [i, j]: [usize; 2]| {
        let Surface::Cloud(c) = s else { unreachable!() };
        let g = hand.grip_3d(c, i, j).unwrap();
        assert_eq!(g.depth, 0.0);
        hand.free_approaches(c, &g, false, c.cells())
    };
    let (flat, pair) = plate(false);
    assert!(hand.reachable(&flat, &pair), "the plain plate is pinched");
    assert_ne!(centred(&flat, pair), 0);
    let (stepped, pair) = plate(true);
    assert_eq!(centred(&stepped, pair), 0, "the pad would land on the step");
    let set_back = DEPTHS[1].abs() * ParallelJawParams::FRANKA.finger_width / 2.0;
    let Surface::Cloud(c) = &stepped else {
        unreachable!()
    };
    let contacts = (c.points()[pair[0]] + c.points()[pair[1]]) * 0.5;
    for conf in hand.configurations(&stepped, &pair) {
        let at = Vec3::new(
            conf.pose.position[0],
            conf.pose.position[1],
            conf.pose.position[2],
        );
        assert!(((at - contacts).length() - set_back).abs() < 1e-9);
    }
}

/// [`ParallelJaw::free_approaches`] as a plain scan: every point the body is tested
/// against (the cells', taken all) against every direction's boxes, no culling.
fn free_by_scan(hand: &ParallelJaw, s: &CloudSurface, g: &Grip3, cells: &Cells) -> u8 {
    let p = &hand.params;
    let (hw, fl, c) = (p.finger_width / 2.0, p.finger_length, g.width / 2.0);
    let clear = CLEARANCE * p.finger_width;
    let reach = p.max_aperture / 2.0 + p.finger_depth;
    let back = fl + p.palm_height;
    let e0 = g.d.cross(g.reference);
    let dirs = approach_dirs();
    let mut blocked = hand.blocked_by_obstacles(s, g, &dirs);
    for (point, k) in (0..cells.balls.len()).flat_map(|c| cells.points(c)) {
        let q = point - g.a;
        let x = q.dot(g.d);
        let r = q - g.d * x;
        let in_jaw = (x >= c - reach && x <= -clear) || (x >= g.width + clear && x <= c + reach);
        let in_palm = (x - c).abs() <= p.palm_width / 2.0 + PALM_MARGIN;
        for (bit, &(cs, sn)) in dirs.iter().enumerate() {
            let u = g.reference * cs + e0 * sn;
            let (along, lateral) = (r.dot(u) - g.depth, r.dot(g.d.cross(u)).abs());
            let palm = in_palm
                && lateral <= p.palm_depth / 2.0 + PALM_MARGIN
                && along >= -back
                && along <= -(fl - PALM_MARGIN);
            let jaw = in_jaw
                && lateral <= hw
                && along >= -fl
                && along <= hw
                && !hand.pad_rests_on(s, g, k, x, r.length_squared());
            if palm || jaw {
                blocked |= 1 << bit;
            }
        }
    }
    !blocked & (((1u16 << APPROACHES) - 1) as u8)
}

#[test]
fn the_cells_free_the_approaches_a_plain_scan_frees() {
    // On the cup's thin wall (square pads resting on its faces) and on a box on a table,
    // pairs of every kind: the culled test gives the plain scan's directions, and with
    // `first_only` the first of them, on the thinned points and on the caller's.
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let boxed = crate::geometry::CloudInput {
        points: cube_points(),
        normals: None,
        center_of_mass: None,
        viewpoint: None,
        support: Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
        keep_out: Vec::new(),
    };
    let boxed =
        Surface::from_input(&boxed, &Sampling::default(), &FeatureSettings::default()).unwrap();
    let mut rng = crate::rng::SplitMix64::new(5);
    let (mut grips, mut some_free, mut some_blocked) = (0, 0, 0);
    for surface in [cup(0.003), boxed] {
        let Surface::Cloud(s) = &surface else {
            unreachable!()
        };
        for _ in 0..20_000 {
            let (i, j) = (rng.below(s.len()), rng.below(s.len()));
            let Some(g) = hand.grip_3d(s, i, j) else {
                continue;
            };
            // At every depth the jaw tries.
            let g = Grip3 {
                depth: DEPTHS[grips % DEPTHS.len()] * hand.params.finger_width / 2.0,
                ..g
            };
            grips += 1;
            // The thinned points and the caller's (both clouds are thinned).
            assert!(!std::ptr::eq(s.cells(), s.body_cells()));
            for cells in [s.cells(), s.body_cells()] {
                let plain = free_by_scan(&hand, s, &g, cells);
                let all = hand.free_approaches(s, &g, false, cells);
                assert_eq!(all, plain, "pair {i}, {j}");
                let first = if plain == 0 {
                    0
                } else {
                    1 << plain.trailing_zeros()
                };
                assert_eq!(
                    hand.free_approaches(s, &g, true, cells),
                    first,
                    "pair {i}, {j}"
                );
                some_free += usize::from(plain != 0);
                some_blocked += usize::from(plain.count_ones() < APPROACHES as u32);
            }
        }
    }
    assert!(
        grips > 1000 && some_free > 100 && some_blocked > 100,
        "{grips} {some_free} {some_blocked}"
    );
}

#[test]
fn a_palm_face_less_than_its_margin_above_a_surface_is_a_collision() {
    // Between samples 2 mm apart a surface may come closer than any sample: a palm face
    // 0.5 mm above a flat top is within PALM_MARGIN of it, 2 mm above is clear. The top
    // lies between the jaws (a 40 mm grip along x, approached from above), so only the
    // palm can meet it.
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let fl = ParallelJawParams::FRANKA.finger_length;
    const { assert!(PALM_MARGIN > 0.0005 && PALM_MARGIN < 0.002) };
    let g = Grip3 {
        a: Vec3::ZERO,
        d: Vec3::X,
        width: 0.04,
        square: [false, false],
        reference: -Vec3::Z,
        depth: 0.0,
    };
    let free_from_above = |gap: f64| {
        let mut points = Vec::new();
        for i in 0..=14 {
            for j in 0..=40 {
                points.push([0.006 + 0.002 * i as f64, -0.04 + 0.002 * j as f64, fl - gap]);
            }
        }
        let normals = vec![[0.0, 0.0, 1.0]; points.len()];
        let s = with_normals(points, normals, None);
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        hand.free_approaches(c, &g, false, c.cells()) & 1 != 0
    };
    assert!(!free_from_above(0.0005), "the palm grazes the top");
    assert!(free_from_above(0.002), "2 mm is clear of the top");
}

#[test]
fn a_jaw_meets_the_callers_points_that_thinning_moved_out_of_it() {
    // Six points in a row across the -x jaw's side face (10.5 mm from the closing line),
    // 9.5 to 14.5 mm out: thinned on a 6 mm grid they are one point at 12 mm, outside the
    // jaw, but the first of them is inside it. A dozen far points make the cloud.
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let g = Grip3 {
        a: Vec3::ZERO,
        d: Vec3::X,
        width: 0.04,
        square: [false, false],
        reference: -Vec3::Z,
        depth: 0.0,
    };
    let free_with = |first: f64| {
        let mut points: Vec<[f64; 3]> = (0..6)
            .map(|k| [-0.03, first + 0.001 * k as f64, 0.0])
            .collect();
        points.extend((0..12).map(|k| [0.3 + 0.01 * k as f64, 0.3, 0.0]));
        let normals = vec![[0.0, 0.0, 1.0]; points.len()];
        let s = sampled(
            &cloud_input(points, Some(normals)),
            Sampling::Spacing(0.006),
        );
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        assert_eq!(c.len(), 13, "the row is one point");
        assert_eq!(
            hand.free_approaches(c, &g, false, c.cells()) & 1,
            1,
            "the thinned points leave it free"
        );
        hand.free_approaches(c, &g, false, c.body_cells()) & 1 != 0
    };
    assert!(!free_with(0.0095), "a point 9.5 mm out is inside the jaw");
    assert!(free_with(0.011), "11 mm out the row is clear of it");
}

#[test]
fn a_jaws_final_poses_meet_the_callers_points_its_step_2_does_not() {
    // Two contacts 40 mm apart across x, the center of mass below them (approach 0 comes
    // from above, along -z), and the row of the test above beside the -x jaw: 9.7 to
    // 14.7 mm out, thinned on a 6 mm grid (a far point sets the grid's origin) to one
    // mean 12.2 mm out. Step 2 asks the thinned points: approach 0 is free. The poses
    // step 4 returns come from the caller's points: none comes in along approach 0.
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let mut points = vec![[0.0, 0.0, 0.0], [0.04, 0.0, 0.0]];
    let mut normals = vec![[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    for k in 0..6 {
        points.push([-0.03, 0.0097 + 0.001 * k as f64, 0.0]);
        normals.push([0.0, 0.0, 1.0]);
    }
    points.push([0.3, -0.0025, 0.0]);
    normals.push([0.0, 0.0, 1.0]);
    for k in 0..11 {
        points.push([0.31 + 0.01 * k as f64, 0.3, 0.0]);
        normals.push([0.0, 0.0, 1.0]);
    }
    let cloud = crate::geometry::CloudInput {
        center_of_mass: Some([0.02, 0.0, -0.1]),
        ..cloud_input(points, Some(normals))
    };
    let s = sampled(&cloud, Sampling::Spacing(0.006));
    let Surface::Cloud(c) = &s else {
        unreachable!()
    };
    assert_eq!(c.len(), 15, "the row is one point");
    let set = pair(&s, [0.0, 0.0, 0.0], [0.04, 0.0, 0.0]);
    assert!(hand.reachable(&s, &set));
    let first = hand.approaches_3d(c, set[0], set[1], true);
    assert!((first[0].1 + Vec3::Z).length() < 1e-9, "{:?}", first[0].1);
    let poses = hand.configurations(&s, &set);
    assert!(!poses.is_empty());
    assert!(
        poses.iter().all(|p| p.joints["approach"].abs() > 1e-6),
        "{:?}",
        poses
            .iter()
            .map(|p| p.joints["approach"])
            .collect::<Vec<_>>()
    );
}

#[test]
fn a_contact_low_above_the_table_is_held_near_the_fingertips() {
    // A 20 mm wide block on a table, its sides pinched 8 mm up: with the pads' centres at
    // the contacts the fingertips (half a pad, 10.5 mm, beyond them) would reach under
    // the table whatever the approach; with the centres half a half pad back towards the
    // palm they stop 2.75 mm above it, coming from above.
    let hand = ParallelJaw::new(ParallelJawParams::FRANKA).unwrap();
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for a in 0..=20 {
        for b in 0..=15 {
            let (y, z) = (-0.02 + 0.002 * a as f64, 0.002 * b as f64);
            points.extend([[0.0, y, z], [0.02, y, z]]);
            normals.extend([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
        }
        for b in 1..10 {
            let (y, x) = (-0.02 + 0.002 * a as f64, 0.002 * b as f64);
            points.push([x, y, 0.03]);
            normals.push([0.0, 0.0, 1.0]);
        }
    }
    let s = with_normals(
        points,
        normals,
        Some(crate::geometry::Support::Plane([0.0, 0.0, 1.0, 0.0])),
    );
    let Surface::Cloud(c) = &s else {
        unreachable!()
    };
    let nearest = |q: Vec3| {
        (0..c.len())
            .min_by(|&a, &b| {
                (c.points()[a] - q)
                    .length()
                    .total_cmp(&(c.points()[b] - q).length())
            })
            .unwrap()
    };
    let (i, j) = (
        nearest(Vec3::new(0.0, 0.0, 0.008)),
        nearest(Vec3::new(0.02, 0.0, 0.008)),
    );
    let contact_z = c.points()[i].z;
    assert!((contact_z - 0.008).abs() < 0.0015, "{contact_z}");
    let g = hand.grip_3d(c, i, j).unwrap();
    assert_eq!(g.depth, 0.0);
    assert_eq!(
        hand.free_approaches(c, &g, false, c.cells()),
        0,
        "no approach at the contacts"
    );
    let set = if i < j { [i, j] } else { [j, i] };
    assert!(hand.reachable(&s, &set));
    let configurations = hand.configurations(&s, &set);
    assert!(!configurations.is_empty());
    let back = DEPTHS[1].abs() * ParallelJawParams::FRANKA.finger_width / 2.0;
    for conf in &configurations {
        // Between the pads' centres: above the contacts by that much, from above.
        let z = conf.pose.position[2];
        assert!((z - (contact_z + back)).abs() < 1e-3, "{z} {contact_z}");
    }
}

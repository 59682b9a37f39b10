use super::*;
use super::{downsample::*, features::*, mirror::*, neighbours::*, validate::*};
use crate::rng::SplitMix64;

/// Points spread evenly over a sphere (a Fibonacci lattice), with optional noise.
fn sphere(n: usize, r: f64, c: [f64; 3], noise: f64, rng: &mut SplitMix64) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let rho = (1.0 - y * y).sqrt();
            let t = golden * i as f64;
            let rr = r + noise * rng.normal();
            [
                c[0] + rr * rho * t.cos(),
                c[1] + rr * y,
                c[2] + rr * rho * t.sin(),
            ]
        })
        .collect()
}

fn cloud(points: Vec<[f64; 3]>) -> CloudSurface {
    CloudSurface::new(
        &CloudInput {
            points,
            normals: None,
            center_of_mass: None,
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        &Sampling::default(),
        &FeatureSettings::default(),
        false,
    )
    .unwrap()
}

/// A sampled cloud's surface with estimated normals, not completed.
fn estimated(cloud: &crate::sim::SampledCloud) -> CloudSurface {
    CloudSurface::new(
        &cloud.input,
        &Sampling::default(),
        &FeatureSettings::default(),
        false,
    )
    .unwrap()
}

/// A box ×1.8 as the three-finger hand sees it, 5,000 points, 0.5 mm noise.
fn sampled_box(seed: u64) -> (crate::sim::SampledCloud, CloudSurface) {
    let mut rng = SplitMix64::new(seed);
    let solid = crate::sim::Solid::Cuboid {
        size: [0.09, 0.072, 0.108],
    };
    let cloud = crate::sim::sample_cloud(solid, 5000, 0.0005, None, &mut rng);
    let s = estimated(&cloud);
    (cloud, s)
}

#[test]
fn normals_beside_a_box_edge_are_the_face_normals() {
    // Plain PCA over 16 neighbours leaves about 18 % of these normals more than 20° off
    // (a band along every edge, 45° off on it); the shifted neighbourhoods under 3 % on
    // these draws (the test allows 6 %).
    for seed in [3, 4] {
        let (cloud, s) = sampled_box(seed);
        let off = (0..s.len())
            .filter(|&i| {
                let truth = vec3(&cloud.normals[s.source_index(i)]);
                angle3(s.normal(i), truth) > 20f64.to_radians()
            })
            .count();
        assert!(
            off * 100 < s.len() * 6,
            "{off} of {} normals more than 20° off",
            s.len()
        );
    }
}

#[test]
fn normals_spread_little_on_faces_and_much_at_edges() {
    let (cloud, s) = sampled_box(5);
    let place = |v: [f64; 3]| {
        let r = cloud.rotation * nalgebra::Vector3::new(v[0], v[1], v[2]);
        Vec3::new(r.x, r.y, r.z) + cloud.offset
    };
    let nearest = |v: [f64; 3]| {
        let q = place(v);
        (0..s.len())
            .min_by(|&a, &b| {
                (s.points[a] - q)
                    .length_squared()
                    .total_cmp(&(s.points[b] - q).length_squared())
            })
            .unwrap()
    };
    // A thumb on the middle of the +x face, two fingers on the −x face.
    let faces = [
        nearest([0.045, 0.0, 0.0]),
        nearest([-0.045, 0.02, 0.0]),
        nearest([-0.045, -0.02, 0.0]),
    ];
    assert!(s.force_closure(&faces, 0.5));
    assert!(s.robust_force_closure(&faces, 0.5));
    for &i in &faces {
        assert!(s.normal_spread(i) < 0.2, "{}", s.normal_spread(i));
    }
    // The same hand on three edges: the +x face's edge with +y, the −x face's edges
    // with +z and −z.
    let edges = [
        nearest([0.045, 0.036, 0.0]),
        nearest([-0.045, 0.0, 0.054]),
        nearest([-0.045, 0.0, -0.054]),
    ];
    // Their cones narrow to nothing (atan 0.5 ≈ 0.46 rad), so no set of them is robust.
    for &i in &edges {
        assert!(s.normal_spread(i) > 0.6, "{}", s.normal_spread(i));
    }
}

#[test]
fn normals_of_a_sampled_sphere_point_outward_within_five_degrees() {
    let mut rng = SplitMix64::new(3);
    let c = [0.1, -0.2, 0.3];
    let s = cloud(sphere(3000, 0.05, c, 0.0002, &mut rng));
    let centre = vec3(&c);
    let mut worst: f64 = 0.0;
    for i in 0..s.len() {
        let radial = (s.points[i] - centre).normalize();
        worst = worst.max(angle3(s.normal(i), radial).to_degrees());
    }
    assert!(
        worst < 5.0,
        "worst normal is {worst:.2}° off the radial direction"
    );
}

#[test]
fn invalid_clouds_name_the_field() {
    let mut rng = SplitMix64::new(1);
    let good = sphere(50, 0.05, [0.0; 3], 0.0, &mut rng);
    let build = |input: CloudInput| {
        CloudSurface::new(
            &input,
            &Sampling::default(),
            &FeatureSettings::default(),
            false,
        )
        .map(|_| ())
        .map_err(|e| e.field().to_string())
    };
    let mut nan = good.clone();
    nan[7][2] = f64::NAN;
    let input = |points: Vec<[f64; 3]>| CloudInput {
        points,
        normals: None,
        center_of_mass: None,
        viewpoint: None,
        support: None,
        keep_out: Vec::new(),
    };
    assert_eq!(build(input(nan)), Err("points[7][2]".into()));
    assert_eq!(build(input(vec![[0.0; 3]; 40])), Err("points".into()));
    let mut short = input(good.clone());
    short.normals = Some(vec![[0.0, 0.0, 1.0]; 3]);
    assert_eq!(build(short), Err("normals".into()));
    let mut zero = input(good.clone());
    let mut ns = vec![[0.0, 0.0, 1.0]; good.len()];
    ns[4] = [0.0; 3];
    zero.normals = Some(ns);
    assert_eq!(build(zero), Err("normals[4]".into()));
    let mut com = input(good.clone());
    com.center_of_mass = Some([0.0, f64::INFINITY, 0.0]);
    assert_eq!(build(com), Err("center_of_mass[1]".into()));
    assert_eq!(build(input(good)), Ok(()));
}

#[test]
fn normals_point_outward_where_the_surface_faces_the_center_of_mass() {
    use crate::sim::{COMPOUNDS, sample_cloud};
    let mut rng = SplitMix64::new(12);
    // The torus's inner ring and the mug's inside face the center of mass; the pan is a
    // thin wall whose two faces are millimetres apart.
    for solid in [COMPOUNDS[0], COMPOUNDS[1], COMPOUNDS[2]] {
        let cloud = sample_cloud(solid, 5000, 0.0002, None, &mut rng);
        let s = estimated(&cloud);
        let agree = (0..s.len())
            .filter(|&i| {
                let truth = vec3(&cloud.normals[s.source_index(i)]);
                s.normal(i).dot(truth) > 0.0
            })
            .count();
        assert!(
            agree * 100 >= s.len() * 97,
            "{}: {agree} of {} normals outward",
            solid.name(),
            s.len()
        );
    }
}

#[test]
fn a_grasp_on_a_mirrored_point_is_not_vouched_for_and_a_seen_one_is() {
    let mut rng = SplitMix64::new(8);
    let c = [0.0, 0.0, 0.0];
    let seen: Vec<[f64; 3]> = sphere(3000, 0.04, c, 0.0002, &mut rng)
        .into_iter()
        .filter(|p| p[1] > 0.0)
        .collect();
    let s = CloudSurface::new(
        &CloudInput {
            points: seen,
            normals: None,
            center_of_mass: Some(c),
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        &Sampling::default(),
        &FeatureSettings::default(),
        true,
    )
    .unwrap();
    let nearest = |p: Vec3, observed: bool| {
        (0..s.len())
            .filter(|&i| s.is_observed(i) == observed)
            .min_by(|&a, &b| {
                (s.points[a] - p)
                    .length()
                    .total_cmp(&(s.points[b] - p).length())
            })
            .unwrap()
    };
    // Across the sphere along x, both seen (y > 0 side, just off the rim).
    let a = nearest(Vec3::new(0.04, 0.01, 0.0), true);
    let b = nearest(Vec3::new(-0.04, 0.01, 0.0), true);
    let seen_q = s.vouched_quality(&[a, b], 0.5);
    assert!(seen_q.force_closure, "{seen_q:?}");
    // 14° off antipodal (the rim of the view is 1 cm off the equator): half the friction
    // is needed, the margin is about a half.
    assert!(
        seen_q.confidence > 0.2 && seen_q.confidence < 0.7,
        "{seen_q:?}"
    );
    // Along y: the far contact is on the mirrored hidden side. The estimate closes; the
    // planner cannot vouch for it, and the unseen contact halves its factor (at most
    // √½ for two contacts).
    let front = nearest(Vec3::new(0.0, 0.04, 0.0), true);
    let back = nearest(Vec3::new(0.0, -0.04, 0.0), false);
    assert!(s.quality(&[front, back], 0.5).force_closure);
    let mirrored_q = s.vouched_quality(&[front, back], 0.5);
    assert!(!mirrored_q.force_closure, "{mirrored_q:?}");
    assert!(
        mirrored_q.confidence > 0.0 && mirrored_q.confidence <= 0.5f64.sqrt() + 1e-9,
        "{mirrored_q:?}"
    );
    // Two contacts on one side close nothing: no confidence.
    let side = nearest(Vec3::new(0.03, 0.03, 0.0), true);
    let q = s.vouched_quality(&[a, side], 0.5);
    assert!(!q.force_closure && q.confidence == 0.0, "{q:?}");
}

#[test]
fn a_single_view_gets_its_hidden_side_mirrored_through_the_center() {
    let mut rng = SplitMix64::new(8);
    let c = [0.1, -0.2, 0.3];
    // The half of a sphere a camera on +y sees.
    let seen: Vec<[f64; 3]> = sphere(3000, 0.04, c, 0.0002, &mut rng)
        .into_iter()
        .filter(|p| p[1] > c[1])
        .collect();
    let build = |com: Option<[f64; 3]>, complete: bool| {
        CloudSurface::new(
            &CloudInput {
                points: seen.clone(),
                normals: None,
                center_of_mass: com,
                viewpoint: None,
                support: None,
                keep_out: Vec::new(),
            },
            &Sampling::default(),
            &FeatureSettings::default(),
            complete,
        )
        .unwrap()
    };
    let s = build(Some(c), true);
    assert!(s.is_one_sided());
    assert_eq!(s.observed_len(), seen.len());
    let added = s.len() - s.observed_len();
    // Near the rim of the view the mirror lands on seen points and is skipped.
    assert!(
        added > seen.len() * 8 / 10,
        "{added} of {} mirrored",
        seen.len()
    );
    let centre = vec3(&c);
    for i in s.observed_len()..s.len() {
        let p = s.points[i];
        assert!(!s.is_observed(i));
        assert!(p.y < centre.y + 0.002, "a mirrored point on the seen side");
        assert!(((p - centre).length() - 0.04).abs() < 0.002);
        let out = (p - centre).normalize();
        assert!(s.normal(i).dot(out) > 0.95, "mirrored normal not outward");
    }
    // Whole, the sphere is no longer one-sided; R is the sphere's.
    let mean = s.normals[0].iter().copied().sum::<Vec3>() / s.len() as f64;
    assert!(mean.length() < 0.1, "{mean}");
    assert!((s.radius() - 0.04).abs() < 0.002);
    // A center of mass 1 cm off the sphere's center across the view (x) would put a
    // strip of the mirror outside the silhouette the camera saw: that strip is dropped,
    // the rest kept (checked to fail when every mirrored point is kept).
    let off = build(Some([c[0] + 0.01, c[1], c[2]]), true);
    let kept = off.len() - off.observed_len();
    assert!(
        kept > added / 2 && kept < added * 9 / 10,
        "{kept} of {added}"
    );
    for i in off.observed_len()..off.len() {
        let p = off.points[i] - centre;
        let across = (p.x * p.x + p.z * p.z).sqrt();
        // Within two point spacings (about 5 mm here) of the silhouette.
        assert!(across < 0.047, "a mirrored point {across} m off the axis");
    }
    // Without the center, or without completion, nothing is added.
    assert_eq!(build(None, true).len(), seen.len());
    assert_eq!(build(Some(c), false).len(), seen.len());
    // A whole sphere is not one-sided and gets nothing.
    let whole = CloudSurface::new(
        &CloudInput {
            points: sphere(3000, 0.04, c, 0.0002, &mut rng),
            normals: None,
            center_of_mass: Some(c),
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        &Sampling::default(),
        &FeatureSettings::default(),
        true,
    )
    .unwrap();
    assert!(!whole.is_one_sided());
    assert_eq!(whole.len(), whole.observed_len());
}

#[test]
fn a_dense_cloud_is_downsampled_with_maps_both_ways() {
    let mut rng = SplitMix64::new(2);
    let pts = sphere(20_000, 0.05, [0.0; 3], 0.0, &mut rng);
    let s = CloudSurface::new(
        &CloudInput {
            points: pts.clone(),
            normals: None,
            center_of_mass: None,
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        &Sampling::Count(2000),
        &FeatureSettings::default(),
        false,
    )
    .unwrap();
    assert!(s.len() <= 2000 && s.len() > 1000, "{} points", s.len());
    assert_eq!(s.source_len(), 20_000);
    for i in (0..s.len()).step_by(97) {
        let src = s.source_index(i);
        assert_eq!(s.index_of_source(src), Some(i));
        assert!((vec3(&pts[src]) - s.points[i]).length() < 0.01);
    }
}

#[test]
fn thinning_moves_with_the_cloud() {
    let mut rng = SplitMix64::new(5);
    // On a grid of 2⁻²⁰ m and moved by multiples of it, every coordinate and every
    // difference is exact: the same points must fall into the same voxels.
    let grid = |v: f64| (v * 1048576.0).round() / 1048576.0;
    let pts: Vec<[f64; 3]> = sphere(20_000, 0.05, [0.0; 3], 0.0002, &mut rng)
        .into_iter()
        .map(|p| p.map(grid))
        .collect();
    let shift = [12.5, -6.75, 0.125];
    let moved: Vec<[f64; 3]> = pts
        .iter()
        .map(|p| [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]])
        .collect();
    let (a, b) = (cloud(pts), cloud(moved));
    assert_eq!(a.len(), b.len());
    assert!(a.len() <= AUTO_CLOUD_FACTOR * 512, "{} points", a.len());
    let d = vec3(&shift);
    for i in 0..a.len() {
        assert_eq!(a.source_index(i), b.source_index(i));
        assert!((a.points[i] + d - b.points[i]).length() < 1e-9);
    }
}

#[test]
fn the_neighbour_table_answers_as_a_query_does() {
    let mut rng = SplitMix64::new(6);
    let s = cloud(sphere(1500, 0.05, [0.0; 3], 0.0002, &mut rng));
    let sorted = |mut v: Vec<usize>| {
        v.sort_unstable();
        v
    };
    for radius in [0.006, 0.011, 0.006] {
        // The first radius is tabled, the second queried.
        for i in (0..s.len()).step_by(37) {
            let got: Vec<usize> = s
                .near_point(i, radius)
                .iter()
                .map(|&k| k as usize)
                .collect();
            assert_eq!(
                sorted(got),
                sorted(s.within(s.points[i], radius)),
                "point {i}"
            );
        }
    }
    assert!(
        s.near
            .get()
            .is_some_and(|t| t.as_ref().is_some_and(|t| t.radius == 0.006))
    );
    // A ball holding the whole cloud is scanned point by point.
    let all = s.points_within(s.center_of_mass(), 2.0 * s.radius());
    assert!(matches!(all, PointsWithin::All(_)));
    assert_eq!(all.count(), s.len());
    // A smaller one is a query: what it gives lies within the radius.
    let (at, r) = (s.points()[0], 0.5 * s.radius());
    let some = s.points_within(at, r);
    assert!(matches!(some, PointsWithin::Some(_)));
    let some: Vec<usize> = some.collect();
    assert!(some.contains(&0) && some.len() < s.len());
    assert!(some.iter().all(|&k| (s.points()[k] - at).length() <= r));
}

#[test]
fn exact_duplicates_become_one_point_with_a_sound_normal() {
    let mut rng = SplitMix64::new(4);
    let mut pts = sphere(300, 0.05, [0.0; 3], 0.0, &mut rng);
    let first = pts[0];
    pts.extend(std::iter::repeat_n(first, 20));
    let s = cloud(pts.clone());
    assert_eq!(s.len(), 300);
    assert_eq!(s.source_len(), 320);
    let at = s.index_of_source(0).unwrap();
    for copy in 300..320 {
        assert_eq!(s.index_of_source(copy), Some(at));
    }
    let radial = vec3(&first).normalize();
    assert!(angle3(s.normal(at), radial).to_degrees() < 10.0);
    // Huge and tiny given normals keep their direction.
    let mut normals = vec![[0.0, 0.0, 1.0]; 300];
    normals[5] = [1e200, 0.0, 0.0];
    normals[6] = [0.0, 1e-200, 0.0];
    let given = CloudSurface::new(
        &CloudInput {
            points: pts[..300].to_vec(),
            normals: Some(normals),
            center_of_mass: None,
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        &Sampling::default(),
        &FeatureSettings::default(),
        false,
    )
    .unwrap();
    assert_eq!(given.normal(5), Vec3::X);
    assert_eq!(given.normal(6), Vec3::Y);
}

/// A 4 cm cube's upper five faces as a camera above sees them, on a 20 cm table sampled
/// every 4 mm around it.
fn cube_on_table(rng: &mut SplitMix64) -> Vec<[f64; 3]> {
    let mut points = Vec::new();
    let mut jitter = |p: [f64; 3]| p.map(|v| v + rng.range(-0.0003, 0.0003));
    for a in 0..=20 {
        for b in 0..=20 {
            let (u, v) = (a as f64 * 0.002, b as f64 * 0.002);
            points.push(jitter([u, v, 0.04]));
            points.push(jitter([u, 0.0, v]));
            points.push(jitter([0.0, u, v]));
        }
    }
    for a in -25..=35 {
        for b in -25..=35 {
            let (x, y) = (a as f64 * 0.004, b as f64 * 0.004);
            if !(0.0..=0.04).contains(&x) || !(0.0..=0.04).contains(&y) {
                points.push(jitter([x, y, 0.0]));
            }
        }
    }
    points
}

#[test]
fn a_detected_support_is_the_table_and_its_points_are_gone() {
    let mut rng = SplitMix64::new(3);
    let points = cube_on_table(&mut rng);
    let table_points = points.iter().filter(|p| p[2].abs() < 0.001).count();
    let input = CloudInput {
        points: points.clone(),
        normals: None,
        center_of_mass: None,
        viewpoint: Some([-0.3, -0.3, 0.4]),
        support: Some(Support::Detect),
        keep_out: Vec::new(),
    };
    let s = CloudSurface::new(
        &input,
        &Sampling::Count(100_000),
        &FeatureSettings::default(),
        false,
    )
    .unwrap();
    let plane = s.obstacles().support.expect("a plane");
    assert!(plane.normal.z > 0.999, "{plane:?}");
    assert!(plane.offset.abs() < 0.001, "{plane:?}");
    assert!(
        s.len() <= points.len() - table_points,
        "{} of {}",
        s.len(),
        points.len()
    );
    assert!(
        s.points().iter().all(|p| p.z > SUPPORT_INLIER),
        "no table point is left"
    );
    // The removed points map to nothing; the cube's still map to themselves.
    let first_table = points
        .iter()
        .position(|p| p[2].abs() < 0.001 && p[0] < -0.01)
        .unwrap();
    assert_eq!(s.index_of_source(first_table), None);
    assert!(s.index_of_source(0).is_some());
    // With the camera below the table the table does not qualify (the camera must be on
    // the object's side); the cube's top, seen from below, holds too few points.
    let under = CloudInput {
        viewpoint: Some([0.02, 0.02, -0.5]),
        ..input.clone()
    };
    let err = CloudSurface::new(
        &under,
        &Sampling::Count(100_000),
        &FeatureSettings::default(),
        false,
    )
    .unwrap_err();
    assert_eq!(err.field(), "support");
}

#[test]
fn a_given_support_must_have_the_object_on_its_free_side() {
    let mut rng = SplitMix64::new(4);
    let points = sphere(200, 0.03, [0.0, 0.0, 0.03], 0.0, &mut rng);
    let with = |support: Support, keep_out: Vec<[[f64; 3]; 2]>| {
        CloudSurface::new(
            &CloudInput {
                points: points.clone(),
                normals: None,
                center_of_mass: None,
                viewpoint: None,
                support: Some(support),
                keep_out,
            },
            &Sampling::default(),
            &FeatureSettings::default(),
            false,
        )
        .map(|s| s.obstacles().clone())
        .map_err(|e| e.field().to_string())
    };
    let up = with(Support::Plane([0.0, 0.0, 2.0, 0.0]), Vec::new()).unwrap();
    assert_eq!(up.support.unwrap().normal, Vec3::Z);
    assert_eq!(
        with(Support::Plane([0.0, 0.0, -1.0, 0.0]), Vec::new()).unwrap_err(),
        "support.plane"
    );
    assert_eq!(
        with(Support::Plane([0.0, 0.0, 0.0, 1.0]), Vec::new()).unwrap_err(),
        "support.plane"
    );
    assert_eq!(
        with(Support::Plane([0.0, 0.0, 1.0, f64::NAN]), Vec::new()).unwrap_err(),
        "support.plane[3]"
    );
    assert_eq!(
        with(
            Support::Plane([0.0, 0.0, 1.0, 0.0]),
            vec![
                [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]],
                [[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]
            ]
        )
        .unwrap_err(),
        "keep_out[1]"
    );
}

#[test]
fn a_single_view_on_a_table_without_a_center_gets_one_and_its_hidden_side() {
    let mut rng = SplitMix64::new(5);
    // The cube's three faces a camera above and in front sees, no table points.
    let points: Vec<[f64; 3]> = cube_on_table(&mut rng)
        .into_iter()
        .filter(|p| p[2] > 0.001)
        .collect();
    let view = |support: Option<Support>| {
        CloudSurface::new(
            &CloudInput {
                points: points.clone(),
                normals: None,
                center_of_mass: None,
                viewpoint: Some([-0.3, -0.3, 0.4]),
                support,
                keep_out: Vec::new(),
            },
            &Sampling::Count(100_000),
            &FeatureSettings::default(),
            true,
        )
        .unwrap()
    };
    let s = view(Some(Support::Plane([0.0, 0.0, 1.0, 0.0])));
    assert!(s.is_center_estimated());
    let c = s.center_of_mass();
    assert!((c - Vec3::splat(0.02)).length() < 0.004, "{c:?}");
    assert!(
        s.len() > s.observed_len() + s.observed_len() / 2,
        "the hidden side is added"
    );
    // Every mirrored point is on the far faces, within 4 mm of the true cube.
    for p in &s.points()[s.observed_len()..] {
        let off = [p.x, p.y, p.z]
            .iter()
            .map(|&v| (v - 0.04).abs().min(v.abs()))
            .fold(f64::INFINITY, f64::min);
        assert!(off < 0.004 && p.z > -0.004, "{p:?}");
    }
    // Without the table it stays a view, centered on its points.
    let bare = view(None);
    assert!(!bare.is_center_estimated());
    assert_eq!(bare.len(), bare.observed_len());
}

/// OBJ text of a closed frustum standing on z = 0: radius `r0` at the bottom, `r1` at
/// height `h`, `n` sides.
fn frustum_obj(r0: f64, r1: f64, h: f64, n: usize) -> String {
    let ring = |r: f64, z: f64| {
        (0..n).map(move |k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            format!("v {} {} {z}\n", r * a.cos(), r * a.sin())
        })
    };
    let mut text: String = ring(r0, 0.0).chain(ring(r1, h)).collect();
    for k in 0..n {
        let (a, b) = (k + 1, (k + 1) % n + 1);
        text.push_str(&format!("f {a} {b} {} {}\n", b + n, a + n));
    }
    let bottom: Vec<String> = (1..=n).rev().map(|k| k.to_string()).collect();
    let top: Vec<String> = (n + 1..=2 * n).map(|k| k.to_string()).collect();
    text.push_str(&format!("f {}\nf {}\n", bottom.join(" "), top.join(" ")));
    text
}

/// A single view of an object on the table, as the camera at `camera` sees it, with the
/// mesh's center of mass.
fn view_on_table(mesh: &crate::sim::mesh::MeshObject, camera: Vec3, seed: u64) -> CloudSurface {
    view_on_support(mesh, camera, seed, true, [0.0, 0.0, 1.0, 0.0])
}

/// A single view of `mesh` from `camera` on the support `plane`, with its center of mass
/// or without.
fn view_on_support(
    mesh: &crate::sim::mesh::MeshObject,
    camera: Vec3,
    seed: u64,
    with_center: bool,
    plane: [f64; 4],
) -> CloudSurface {
    let mut rng = SplitMix64::new(seed);
    let mut cloud = mesh.view(camera, 0.002, 0.0002, 4000, with_center, &mut rng);
    cloud.input.support = Some(Support::Plane(plane));
    CloudSurface::new(
        &cloud.input,
        &Sampling::default(),
        &FeatureSettings::default(),
        true,
    )
    .unwrap()
}

#[test]
fn a_can_seen_from_above_gets_its_axis_where_its_side_normals_cross() {
    use crate::sim::mesh::MeshObject;
    // A can 66 mm across and 100 mm tall: its flat top reaches across the view, and its
    // round sides place the axis (0.4–0.5 mm off; the extents' middle, which the sides
    // replace here, 0.25 mm: on the real cans' views the crossing was the closer one more
    // often, the master chef can's 1.4 → 0.2 mm).
    let mesh = MeshObject::from_obj("can", &frustum_obj(0.033, 0.033, 0.1, 64)).unwrap();
    for (seed, camera) in [
        (1, Vec3::new(0.3, 0.1, 0.35)),
        (2, Vec3::new(-0.1, -0.3, 0.3)),
    ] {
        let s = view_on_support(&mesh, camera, seed, false, [0.0, 0.0, 1.0, 0.0]);
        assert!(s.is_center_estimated());
        let c = s.center_of_mass();
        assert!(c.truncate().length() < 0.001, "{c:?} from {camera:?}");
    }
    // Sides round about a tilted up: the crossing in the support's frame, at the height
    // asked.
    let tilt = 10f64.to_radians();
    let up = Vec3::new(tilt.sin(), 0.0, tilt.cos());
    let e1 = up.any_orthonormal_vector();
    let e2 = up.cross(e1);
    let points: Vec<Vec3> = (0..240)
        .map(|i| {
            let f = -1.3 + 2.6 * (i % 40) as f64 / 39.0;
            (e1 * f.cos() + e2 * f.sin()) * 0.03 + up * (0.01 + 0.005 * (i / 40) as f64)
        })
        .collect();
    let normals: Vec<Vec3> = points
        .iter()
        .map(|p| (*p - up * p.dot(up)).normalize())
        .collect();
    let at = normal_lines_axis(&points, &normals, up, up * 0.05, None).expect("round");
    assert!((at - up * 0.05).length() < 1e-9, "{at:?}");
}

#[test]
fn a_box_seen_from_above_gets_its_axis_at_the_middle_of_its_extents() {
    use crate::sim::mesh::MeshObject;
    // Boxes the sizes of the sugar and the pudding box, turned on the table, each seen
    // from 30° and 60° above at twelve azimuths: a box's extents are central, and the
    // guess half the seen width behind the near flank (for round objects narrowing
    // upwards) must not replace their middle on a margin of its cost.
    let mut worst: f64 = 0.0;
    for (k, size) in [[0.038, 0.089, 0.175], [0.11, 0.089, 0.035]]
        .iter()
        .enumerate()
    {
        let mesh = MeshObject::cuboid("box", *size);
        for a in 0..12 {
            for elevation in [30f64, 60f64] {
                let (azimuth, e) = ((a as f64 * 30.0 + 7.0).to_radians(), elevation.to_radians());
                let camera = Vec3::new(e.cos() * azimuth.cos(), e.cos() * azimuth.sin(), e.sin())
                    * 0.5
                    + Vec3::Z * (size[2] / 2.0);
                let s = view_on_support(
                    &mesh,
                    camera,
                    10 * k as u64 + a,
                    false,
                    [0.0, 0.0, 1.0, 0.0],
                );
                worst = worst.max(s.center_of_mass().truncate().length());
            }
        }
    }
    // 1.8 mm at worst; 4.6 mm when the guess wins on any margin (checked).
    assert!(worst < 0.0025, "{:.1} mm off", worst * 1e3);
}

#[test]
fn a_view_on_a_table_is_mirrored_about_the_vertical_keeping_heights() {
    use crate::sim::mesh::MeshObject;
    // A bucket: 20 mm across the bottom, 35 mm across the top, 40 mm tall. Turned
    // through its center its wide top would land at its narrow bottom.
    let mesh = MeshObject::from_obj("frustum", &frustum_obj(0.02, 0.035, 0.04, 48)).unwrap();
    assert!(mesh.is_closed());
    for (seed, camera) in [
        (1, Vec3::new(0.3, 0.1, 0.25)),
        (2, Vec3::new(-0.2, 0.25, 0.3)),
    ] {
        let s = view_on_table(&mesh, camera, seed);
        // The turned flank, its normals still tilted down (a point reflection turns
        // them up); the rest hangs from the rim where the view and the turn leave gaps.
        let (turned, hung): (Vec<usize>, Vec<usize>) =
            (s.observed_len()..s.len()).partition(|&i| s.normal(i).z < -0.2);
        assert!(turned.len() > s.observed_len() / 5, "{}", turned.len());
        let off = |i: usize| (mesh.nearest(s.points()[i]).0 - s.points()[i]).length();
        let on = turned.iter().filter(|&&i| off(i) < 0.003).count();
        assert!(
            on * 100 >= turned.len() * 95,
            "{on} of {} turned points within 3 mm of the bucket",
            turned.len()
        );
        // A wall is 7.5 mm out per 20 mm down the flank: the gaps are near the rim.
        assert!(
            !hung.is_empty(),
            "the flanks beside the silhouette get walls"
        );
        for i in hung {
            assert!(
                off(i) < 0.012,
                "{:?} {} mm off",
                s.points()[i],
                off(i) * 1e3
            );
        }
    }
}

/// A pan: a low body and a handle 24 mm wide, 15 to 30 mm above the table, reaching out
/// along +x.
fn pan_with_handle() -> crate::sim::mesh::MeshObject {
    let mm = 0.001;
    let quads = [
        box_quads(Vec3::new(-0.04, -0.04, 0.0), Vec3::new(0.04, 0.04, 0.03)),
        box_quads(
            Vec3::new(0.04, -12.0 * mm, 15.0 * mm),
            Vec3::new(0.14, 12.0 * mm, 30.0 * mm),
        ),
    ]
    .concat();
    crate::sim::mesh::MeshObject::from_obj("pan", &obj_of(&quads)).unwrap()
}

#[test]
fn a_support_far_below_a_view_bounds_its_walls() {
    let mesh = pan_with_handle();
    // A support a kilometre below: walls would reach down to it.
    let s = view_on_support(
        &mesh,
        Vec3::new(0.09, -0.3, 0.3),
        3,
        true,
        [0.0, 0.0, 1.0, 1000.0],
    );
    // Nothing hangs below the lowest seen point by more than a cell.
    let lowest = s.points()[..s.observed_len()]
        .iter()
        .map(|p| p.z)
        .fold(f64::INFINITY, f64::min);
    assert!(s.points().iter().all(|p| p.z > lowest - 0.01), "{lowest}");
    assert!(
        s.len() < 4 * s.observed_len(),
        "{} of {}",
        s.len(),
        s.observed_len()
    );
}

#[test]
fn a_round_object_narrowing_upwards_gets_its_axis_behind_its_near_flank() {
    use crate::sim::mesh::MeshObject;
    // 70 mm across at the table, 30 mm at the top, 60 mm tall: the camera above sees
    // the near flank and the top, the far flank's wide part is hidden.
    let mesh = MeshObject::from_obj("cone", &frustum_obj(0.035, 0.015, 0.06, 48)).unwrap();
    let cameras = [Vec3::new(0.3, 0.1, 0.25), Vec3::new(-0.2, 0.25, 0.3)];
    assert_estimated_axis_within(&mesh, &cameras, 0.003);
}

/// Each view of `mesh` (standing on z = 0 about the z axis) from the `cameras`, without
/// its center of mass, gets an estimated center within `tolerance` (metres) of the axis.
fn assert_estimated_axis_within(
    mesh: &crate::sim::mesh::MeshObject,
    cameras: &[Vec3],
    tolerance: f64,
) {
    for (seed, &camera) in (1..).zip(cameras) {
        let s = view_on_support(mesh, camera, seed, false, [0.0, 0.0, 1.0, 0.0]);
        assert!(s.is_center_estimated());
        let c = s.center_of_mass();
        assert!(c.truncate().length() < tolerance, "{c:?} from {camera:?}");
    }
}

/// OBJ text of an ellipsoid with semi-axes `a` (x), `b` (y), `c` (z) resting on z = 0,
/// `n` segments around and `n / 2` from pole to pole.
fn ellipsoid_obj(a: f64, b: f64, c: f64, n: usize) -> String {
    assert!(n >= 4);
    let rings = n / 2;
    let mut text = format!("v 0 0 {}\n", 2.0 * c);
    for i in 1..rings {
        let t = std::f64::consts::PI * i as f64 / rings as f64;
        for k in 0..n {
            let f = std::f64::consts::TAU * k as f64 / n as f64;
            let (x, y, z) = (a * t.sin() * f.cos(), b * t.sin() * f.sin(), c * t.cos());
            text.push_str(&format!("v {x} {y} {}\n", z + c));
        }
    }
    text.push_str("v 0 0 0\n");
    // Vertex numbers: the top pole 1, ring i (1-based) from 2 + (i - 1) n, the bottom last.
    let at = |i: usize, k: usize| 2 + (i - 1) * n + k % n;
    let bottom = 2 + (rings - 1) * n;
    for k in 0..n {
        text.push_str(&format!("f 1 {} {}\n", at(1, k), at(1, k + 1)));
        for i in 1..rings - 1 {
            let (p, q, r, t) = (at(i, k), at(i + 1, k), at(i + 1, k + 1), at(i, k + 1));
            text.push_str(&format!("f {p} {q} {r} {t}\n"));
        }
        text.push_str(&format!(
            "f {} {bottom} {}\n",
            at(rings - 1, k),
            at(rings - 1, k + 1)
        ));
    }
    text
}

#[test]
fn a_round_object_without_a_flat_top_gets_its_axis_where_its_turn_fits_the_view() {
    use crate::sim::mesh::MeshObject;
    // A lemon lying on the table, 70 × 50 mm across and 50 mm tall, seen from 45° above:
    // the far extreme of the view is where the camera's rays graze it, about 18 mm behind
    // the center (its near flank 25 mm in front), so the middle of the extents lies 4 mm
    // too near the camera; half the seen width behind the near flank is 10 mm too far.
    let mesh = MeshObject::from_obj("lemon", &ellipsoid_obj(0.025, 0.035, 0.025, 48)).unwrap();
    assert!(mesh.is_closed());
    let cameras = [Vec3::new(0.3, 0.02, 0.3), Vec3::new(0.28, -0.03, 0.26)];
    assert_estimated_axis_within(&mesh, &cameras, 0.002);
}

#[test]
fn a_round_object_without_a_flat_top_gets_its_axis_where_its_side_normals_cross() {
    use crate::sim::mesh::MeshObject;
    // A ball 60 mm across seen from 30° and 60° above: the search along the line of
    // sight stops 1.2–2.6 mm off its axis; the lines along the side normals cross on it.
    let mesh = MeshObject::from_obj("ball", &ellipsoid_obj(0.03, 0.03, 0.03, 64)).unwrap();
    let cameras = [
        Vec3::new(0.26, 0.15, 0.28),
        Vec3::new(-0.12, 0.2, 0.46),
        Vec3::new(0.05, -0.3, 0.2),
    ];
    assert_estimated_axis_within(&mesh, &cameras, 0.001);
}

#[test]
fn the_side_normals_of_a_box_or_an_oval_place_no_axis() {
    // Two faces of a box seen across its corner, and the arc of an ellipse twice as long
    // as wide (40 points a slice over 6 slices, ±69° of it): their normal lines cross
    // (the ellipse's spread by 4.5 % of their distance, barely over ROUND_SPREAD: an
    // oval less long passes as round), but the sides are not round about the crossing.
    let up = Vec3::Z;
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for k in 0..6 {
        let z = 0.01 + 0.005 * k as f64;
        for i in 0..20 {
            let t = -0.02 + 0.04 * i as f64 / 19.0;
            points.push(Vec3::new(0.02, t, z));
            normals.push(Vec3::X);
            points.push(Vec3::new(t, 0.03, z));
            normals.push(Vec3::Y);
        }
    }
    let camera = Some(Vec3::new(0.3, 0.4, 0.3));
    assert_eq!(
        normal_lines_axis(&points, &normals, up, Vec3::ZERO, camera),
        None
    );
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for k in 0..6 {
        let z = 0.01 + 0.005 * k as f64;
        for i in 0..40 {
            let f = -1.2 + 2.4 * i as f64 / 39.0;
            let (a, b) = (0.04, 0.02);
            points.push(Vec3::new(a * f.cos(), b * f.sin(), z));
            normals.push(Vec3::new(b * f.cos(), a * f.sin(), 0.0).normalize());
        }
    }
    assert_eq!(
        normal_lines_axis(
            &points,
            &normals,
            up,
            Vec3::ZERO,
            Some(Vec3::new(0.5, 0.0, 0.3))
        ),
        None
    );
    // A circle's arc as wide gives its center.
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for k in 0..6 {
        for i in 0..40 {
            let f = -1.2 + 2.4 * i as f64 / 39.0;
            let n = Vec3::new(f.cos(), f.sin(), 0.0);
            points.push(n * 0.03 + Vec3::Z * (0.01 + 0.005 * k as f64));
            normals.push(n);
        }
    }
    let c = normal_lines_axis(
        &points,
        &normals,
        up,
        Vec3::ZERO,
        Some(Vec3::new(0.5, 0.0, 0.3)),
    )
    .expect("a circle's normals cross at its center");
    assert!(c.length() < 1e-9, "{c:?}");
    // A sixth of its turn only: the lines come from too narrow a spread of directions.
    let (p, n): (Vec<Vec3>, Vec<Vec3>) = points
        .iter()
        .zip(&normals)
        .filter(|(p, _)| p.y.atan2(p.x).abs() <= 0.53)
        .map(|(p, n)| (*p, *n))
        .unzip();
    assert!(p.len() >= 20);
    assert_eq!(
        normal_lines_axis(&p, &n, up, Vec3::ZERO, Some(Vec3::new(0.5, 0.0, 0.3))),
        None
    );
}

#[test]
fn a_handle_seen_from_one_side_gets_its_other_side_hung_from_its_top() {
    let mm = 0.001;
    // The camera sees the handle's top and its -y side.
    let mesh = pan_with_handle();
    let s = view_on_table(&mesh, Vec3::new(0.09, -0.3, 0.3), 3);
    let far_side = (s.observed_len()..s.len())
        .filter(|&i| {
            let p = s.points()[i];
            (p.y - 12.0 * mm).abs() < 3.0 * mm
                && (0.05..0.13).contains(&p.x)
                && (16.0 * mm..29.0 * mm).contains(&p.z)
        })
        .collect::<Vec<_>>();
    assert!(
        far_side.len() >= 20,
        "{} points on the handle's far side",
        far_side.len()
    );
    for &i in &far_side {
        assert!(s.normal(i).dot(Vec3::Y) > 0.9, "{:?}", s.normal(i));
    }
    // Nothing seen is on that side.
    assert!((0..s.observed_len()).all(|i| {
        let p = s.points()[i];
        !((p.y - 12.0 * mm).abs() < 1.0 * mm && p.x > 0.05 && p.z < 29.0 * mm)
    }));
}

/// OBJ text of quads, each wound so that its normal points along its `out` direction.
fn obj_of(quads: &[([Vec3; 4], Vec3)]) -> String {
    let mut vertices: Vec<Vec3> = Vec::new();
    let mut faces = String::new();
    for (q, out) in quads {
        let n = (q[1] - q[0]).cross(q[2] - q[0]);
        let order: [usize; 4] = if n.dot(*out) >= 0.0 {
            [0, 1, 2, 3]
        } else {
            [3, 2, 1, 0]
        };
        faces.push('f');
        for k in order {
            let id = match vertices.iter().position(|v| (*v - q[k]).length() < 1e-12) {
                Some(id) => id,
                None => {
                    vertices.push(q[k]);
                    vertices.len() - 1
                }
            };
            faces.push_str(&format!(" {}", id + 1));
        }
        faces.push('\n');
    }
    let mut text: String = vertices
        .iter()
        .map(|v| format!("v {} {} {}\n", v.x, v.y, v.z))
        .collect();
    text.push_str(&faces);
    text
}

/// The six faces of the box `lo`–`hi`.
fn box_quads(lo: Vec3, hi: Vec3) -> Vec<([Vec3; 4], Vec3)> {
    let at =
        |i: usize, j: usize, k: usize| Vec3::new([lo.x, hi.x][i], [lo.y, hi.y][j], [lo.z, hi.z][k]);
    vec![
        (
            [at(0, 0, 0), at(0, 1, 0), at(0, 1, 1), at(0, 0, 1)],
            Vec3::NEG_X,
        ),
        (
            [at(1, 0, 0), at(1, 1, 0), at(1, 1, 1), at(1, 0, 1)],
            Vec3::X,
        ),
        (
            [at(0, 0, 0), at(1, 0, 0), at(1, 0, 1), at(0, 0, 1)],
            Vec3::NEG_Y,
        ),
        (
            [at(0, 1, 0), at(1, 1, 0), at(1, 1, 1), at(0, 1, 1)],
            Vec3::Y,
        ),
        (
            [at(0, 0, 0), at(1, 0, 0), at(1, 1, 0), at(0, 1, 0)],
            Vec3::NEG_Z,
        ),
        (
            [at(0, 0, 1), at(1, 0, 1), at(1, 1, 1), at(0, 1, 1)],
            Vec3::Z,
        ),
    ]
}

/// A hollow brick: a rectangular tube `outer` wide (x, y) and `height` tall, walls
/// `wall` thick, open at both ends; its inner faces look into the hole, at the center of
/// mass.
fn tube_quads(outer: [f64; 2], height: f64, wall: f64) -> Vec<([Vec3; 4], Vec3)> {
    let ring = |half: [f64; 2], z: f64| {
        [
            Vec3::new(-half[0], -half[1], z),
            Vec3::new(half[0], -half[1], z),
            Vec3::new(half[0], half[1], z),
            Vec3::new(-half[0], half[1], z),
        ]
    };
    let (ho, hi) = (
        [outer[0] / 2.0, outer[1] / 2.0],
        [outer[0] / 2.0 - wall, outer[1] / 2.0 - wall],
    );
    let (o0, o1, i0, i1) = (
        ring(ho, 0.0),
        ring(ho, height),
        ring(hi, 0.0),
        ring(hi, height),
    );
    let sides = [Vec3::NEG_Y, Vec3::X, Vec3::Y, Vec3::NEG_X];
    let mut quads = Vec::new();
    for k in 0..4 {
        let m = (k + 1) % 4;
        quads.push(([o0[k], o0[m], o1[m], o1[k]], sides[k]));
        quads.push(([i0[k], i0[m], i1[m], i1[k]], -sides[k]));
        quads.push(([o1[k], o1[m], i1[m], i1[k]], Vec3::Z));
        quads.push(([o0[k], o0[m], i0[m], i0[k]], Vec3::NEG_Z));
    }
    quads
}

#[test]
fn the_far_face_of_a_thin_wall_does_not_widen_a_normals_spread() {
    // A 3 mm wall sampled every 2 mm, each face with its own outward normal given: the
    // far face's points are among every point's 16 nearest, and say nothing of its
    // normal. A point on the top face beside one turned over on its own face keeps that
    // neighbour's 180°.
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for i in 0..21 {
        for j in 0..21 {
            let (x, y) = (i as f64 * 0.002, j as f64 * 0.002);
            for (z, nz) in [(0.0015, 1.0), (-0.0015, -1.0)] {
                points.push([x, y, z]);
                normals.push([0.0, 0.0, nz]);
            }
        }
    }
    let flipped = 2 * (21 * 5 + 5);
    normals[flipped] = [0.0, 0.0, -1.0];
    let s = CloudSurface::new(
        &CloudInput {
            points: points.clone(),
            normals: Some(normals),
            center_of_mass: Some([0.02, 0.02, 0.0]),
            viewpoint: None,
            support: None,
            keep_out: Vec::new(),
        },
        &Sampling::Count(100_000),
        &FeatureSettings::default(),
        false,
    )
    .unwrap();
    let at = |p: [f64; 3]| s.index_of_source(points.iter().position(|&q| q == p).unwrap());
    for p in [
        [0.02, 0.02, 0.0015],
        [0.02, 0.02, -0.0015],
        [0.03, 0.01, 0.0015],
    ] {
        let i = at(p).unwrap();
        assert!(s.normal_spread(i) < 1e-6, "{p:?}: {}", s.normal_spread(i));
    }
    let beside = at([0.012, 0.010, 0.0015]).unwrap();
    assert!(s.normal_spread(beside) > 3.1, "{}", s.normal_spread(beside));
}

#[test]
fn thin_walls_and_facing_sheets_keep_their_own_sides() {
    use crate::sim::mesh::MeshObject;
    let mm = 0.001;
    let plates = [
        box_quads(
            Vec3::new(-0.03, -0.02, 0.0),
            Vec3::new(0.03, 0.02, 3.0 * mm),
        ),
        box_quads(
            Vec3::new(-0.03, -0.02, 4.0 * mm),
            Vec3::new(0.03, 0.02, 7.0 * mm),
        ),
    ]
    .concat();
    let objects = [
        (
            "hollow brick, 2 mm walls",
            tube_quads([0.06, 0.04], 0.03, 2.0 * mm),
        ),
        (
            "1 mm wall",
            box_quads(Vec3::new(-0.03, -0.02, 0.0), Vec3::new(0.03, 0.02, mm)),
        ),
        ("two plates 1 mm apart", plates),
    ];
    for (name, quads) in objects {
        let mesh = MeshObject::from_obj(name, &obj_of(&quads)).unwrap();
        assert!(mesh.is_closed(), "{name}");
        for seed in [1, 2] {
            let mut rng = SplitMix64::new(seed);
            // A good sensor: 0.1 mm per axis, a tenth of the thinnest gap.
            let cloud = mesh.full_cloud(4000, 0.0001, false, &mut rng);
            let sheets = FeatureSettings {
                sheets: true,
                ..FeatureSettings::default()
            };
            let s = CloudSurface::new(&cloud.input, &Sampling::default(), &sheets, false).unwrap();
            let default = CloudSurface::new(
                &cloud.input,
                &Sampling::default(),
                &FeatureSettings::default(),
                false,
            )
            .unwrap();
            let outward = |s: &CloudSurface| {
                let out = (0..s.len())
                    .filter(|&i| s.normal(i).dot(vec3(&cloud.normals[s.source_index(i)])) > 0.0)
                    .count();
                100.0 * out as f64 / s.len() as f64
            };
            // The figures of `docs/3d.md`: `cargo test --lib thin_walls -- --nocapture`.
            eprintln!(
                "{name}, seed {seed}: {:.1} % of normals outward with sheets, {:.1} % without",
                outward(&s),
                outward(&default)
            );
            // Per face (its outward normal, and whether it faces the center: a brick's
            // outer and inner faces): how many of its points' normals face out.
            let mut faces: std::collections::BTreeMap<([i32; 3], bool), (usize, usize)> =
                std::collections::BTreeMap::new();
            for i in 0..s.len() {
                let truth = vec3(&cloud.normals[s.source_index(i)]);
                let inward = truth.dot(s.points()[i] - s.center_of_mass()) < 0.0;
                let face = truth.to_array().map(|x| x.round() as i32);
                let e = faces.entry((face, inward)).or_default();
                e.1 += 1;
                if s.normal(i).dot(truth) > 0.0 {
                    e.0 += 1;
                }
            }
            let agree: usize = faces.values().map(|f| f.0).sum();
            assert!(
                agree * 100 >= s.len() * 93,
                "{name}, seed {seed}: {agree} of {} normals outward",
                s.len()
            );
            // No face of a tenth of the points or more turned inside out.
            for (face, (out, all)) in faces.iter().filter(|(_, f)| f.1 * 10 >= s.len()) {
                assert!(
                    out * 10 >= all * 9,
                    "{name}, seed {seed}: face {face:?} has {out} of {all} outward"
                );
            }
        }
    }
}

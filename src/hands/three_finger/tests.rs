use super::reach::*;
use super::*;
use crate::geometry::{CloudInput, FeatureSettings, Sampling, Support};
use crate::hands::HandPlugin;
use crate::hands::within;

fn hand() -> ThreeFinger {
    ThreeFinger::new(ThreeFingerParams::EXAMPLE).unwrap()
}

/// A sphere of radius r on a Fibonacci lattice, exact normals.
fn sphere(r: f64, n: usize) -> Surface {
    sphere_on(r, n, None)
}

/// [`sphere`] standing on `support`.
fn sphere_on(r: f64, n: usize, support: Option<Support>) -> Surface {
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut points = Vec::new();
    let mut normals = Vec::new();
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let rho = (1.0 - z * z).sqrt();
        let t = golden * i as f64;
        let d = [rho * t.cos(), rho * t.sin(), z];
        points.push(d.map(|v| v * r));
        normals.push(d);
    }
    let input = CloudInput {
        points,
        normals: Some(normals),
        center_of_mass: Some([0.0; 3]),
        viewpoint: None,
        support,
        keep_out: Vec::new(),
    };
    Surface::from_input(&input, &Sampling::Count(n), &FeatureSettings::default()).unwrap()
}

#[test]
fn a_pad_does_not_press_from_beneath_the_support_an_object_stands_on() {
    // A ball of 3 cm radius standing on the table z = -3 cm: a pad on its underside
    // would press from inside the table, though the contact itself lies above it.
    let (r, n) = (0.03, 400);
    let free = sphere(r, n);
    let standing = sphere_on(r, n, Some(Support::Plane([0.0, 0.0, 1.0, r])));
    let Surface::Cloud(c) = &standing else {
        unreachable!()
    };
    let h = hand();
    let radius = h.params.pad_radius;
    let beneath = |i: usize| c.points()[i].z + c.normal(i).z * radius < -r;
    let low: Vec<usize> = (0..c.len()).filter(|&i| beneath(i)).collect();
    // Sets with no pad beneath the table still reach (its top half, say).
    let high: Vec<usize> = (0..c.len()).filter(|&i| c.points()[i].z > 0.0).collect();
    let mut reached_standing = 0;
    for &a in high.iter().step_by(5) {
        for &b in high.iter().step_by(7) {
            for &k in high.iter().step_by(11) {
                if a != b && b != k && a != k {
                    reached_standing += usize::from(h.reachable(&standing, &[a, b, k]));
                }
            }
        }
    }
    assert!(reached_standing > 0, "nothing reached on the standing ball");
    let mut reached_free = 0;
    for &a in low.iter().step_by(4) {
        for b in (0..c.len()).step_by(7) {
            for k in (0..c.len()).step_by(11) {
                if a == b || b == k || a == k {
                    continue;
                }
                let set = [a, b, k];
                reached_free += usize::from(h.reachable(&free, &set));
                assert!(!h.reachable(&standing, &set), "{set:?}");
            }
        }
    }
    assert!(
        reached_free > 0,
        "no set with a pad beneath the table is reached even free"
    );
}

fn nearest(s: &Surface, p: Vec3) -> usize {
    let Surface::Cloud(c) = s else { unreachable!() };
    (0..c.len())
        .min_by(|&a, &b| {
            (c.points()[a] - p)
                .length()
                .total_cmp(&(c.points()[b] - p).length())
        })
        .unwrap()
}

#[test]
fn params_are_validated_with_the_field_named() {
    let err = |v: serde_json::Value| match ThreeFingerPlugin::new().build(&v) {
        Err(HandError::InvalidParam { field, .. }) => field,
        other => panic!("expected an error, got {other:?}"),
    };
    assert_eq!(err(serde_json::json!({"link1": 0})), "link1");
    assert_eq!(
        err(serde_json::json!({"spread_limits": [1, 0]})),
        "spread_limits"
    );
    assert_eq!(err(serde_json::json!({"palm": 1})), "palm");
    assert!(
        ThreeFingerPlugin::new()
            .build(&serde_json::json!({}))
            .is_ok()
    );
}

#[test]
fn three_contacts_around_a_sphere_are_held_and_fk_puts_every_tip_on_its_contact() {
    let h = hand();
    let s = sphere(0.05, 3000);
    let Surface::Cloud(c) = &s else {
        unreachable!()
    };
    let set: Vec<usize> = (0..3)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / 3.0 + 0.2;
            nearest(&s, Vec3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.0))
        })
        .collect();
    let grasps = h.solve(c, &set, false);
    assert!(!grasps.is_empty(), "an equatorial triple must be reachable");
    assert!(h.reachable(&s, &set));
    let p = &h.params;
    for g in &grasps {
        assert!(within(g.spread, p.spread_limits));
        for k in 0..3 {
            let [q1, q2] = g.joints[k];
            assert!(within(q1, p.proximal_limits) && within(q2, p.distal_limits));
            assert!(g.pad_offsets[k].abs() <= p.pad_radius);
            let tip = g.contact_point(&h, k);
            let target = c.points()[set[g.assignment[k]]];
            assert!(
                (tip - target).length() < 1e-4,
                "finger {k}: tip {tip:?} is {:.2e} m from its contact",
                (tip - target).length()
            );
        }
        // A right-handed palm frame facing the sphere's centre from outside.
        let [x, y, z] = g.axes;
        assert!((x.cross(y) - z).length() < 1e-9);
        assert!(z.dot(-g.palm) > 0.0);
    }
    let configs = h.configurations(&s, &set);
    assert_eq!(configs.len(), grasps.len());
    assert_eq!(configs[0].joints.len(), 7);
}

#[test]
fn contacts_whose_normals_face_inwards_or_lie_on_one_side_are_not_reachable() {
    let h = hand();
    let s = sphere(0.03, 3000);
    // Three points close together on the top: the palm sits outside, but no pad can push
    // within the cone of such nearly parallel normals with these joint limits.
    let cap: Vec<usize> = [[0.0, 0.0, 1.0], [0.1, 0.0, 0.995], [0.0, 0.1, 0.995]]
        .iter()
        .map(|d| nearest(&s, Vec3::new(d[0], d[1], d[2]) * 0.03))
        .collect();
    assert!(!h.reachable(&s, &cap));
    // The equatorial triple that is held (the test above), with its normals turned
    // inwards: rejected before any search.
    let s = sphere(0.05, 3000);
    let set: Vec<usize> = (0..3)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / 3.0 + 0.2;
            nearest(&s, Vec3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.0))
        })
        .collect();
    assert!(h.reachable(&s, &set));
    let Surface::Cloud(c) = &s else {
        unreachable!()
    };
    let mut flipped = c.clone();
    flipped.normals[0] = flipped.normals[0].iter().map(|&n| -n).collect();
    assert!(h.solve(&flipped, &set, true).is_empty());
    // A 2D contour is never reachable by a 3D hand.
    let contour = Surface::from_input(
        &crate::geometry::ObjectInput {
            contour: (0..40)
                .map(|i| {
                    let a = i as f64 * 0.157;
                    [0.03 * a.cos(), 0.03 * a.sin()]
                })
                .collect(),
            center_of_mass: None,
        },
        &Sampling::default(),
        &FeatureSettings::default(),
    )
    .unwrap();
    assert!(!h.reachable(&contour, &[0, 13, 26]));
}
/// A random valid hand: links, bases, pads and limits drawn around the example's, the
/// limits sometimes narrow, the joints' sometimes below 0.
fn random_hand(rng: &mut crate::rng::SplitMix64) -> ThreeFinger {
    let mut limits = |lo: f64, hi: f64| {
        let a = rng.range(lo, hi);
        let b = rng.range(lo, hi);
        [a.min(b), a.max(b)]
    };
    let (spread, proximal, distal) = (limits(0.0, PI), limits(-PI, PI), limits(-PI, PI));
    let e = ThreeFingerParams::EXAMPLE;
    ThreeFinger::new(ThreeFingerParams {
        finger_base: e.finger_base * rng.range(0.5, 1.5),
        finger_separation: e.finger_separation * rng.range(0.5, 1.5),
        link1: e.link1 * rng.range(0.5, 1.5),
        link2: e.link2 * rng.range(0.5, 1.5),
        pad_radius: e.pad_radius * rng.range(0.5, 2.0),
        spread_limits: spread,
        proximal_limits: proximal,
        distal_limits: distal,
        ..e
    })
    .unwrap()
}

/// 200 random hands ([`random_hand`]) × 500 tips (ρ across the reach, heights from a
/// fifth of it below the base to its whole above) with random normals, each given to `f`.
fn for_random_tips(seed: u64, mut f: impl FnMut(&ThreeFinger, f64, f64, Vec3)) {
    let mut rng = crate::rng::SplitMix64::new(seed);
    for _ in 0..200 {
        let h = random_hand(&mut rng);
        let reach = h.params.link1 + h.params.link2;
        for _ in 0..500 {
            let (rho, height) = (rng.range(-reach, reach), rng.range(-0.2, 1.0) * reach);
            let normal = Vec3::new(rng.normal(), rng.normal(), rng.normal()).normalize_or_zero();
            f(&h, rho, height, normal);
        }
    }
}

/// The tip of joints (q1, q2) in the finger's plane: along z and inward (towards −u).
fn tip(p: &ThreeFingerParams, q1: f64, q2: f64) -> (f64, f64) {
    (
        p.link1 * q1.cos() + p.link2 * (q1 + q2).cos(),
        p.link1 * q1.sin() + p.link2 * (q1 + q2).sin(),
    )
}

#[test]
fn the_finger_screen_takes_every_solution_the_exact_ik_finds() {
    let (mut found, mut refused) = (0, 0);
    for_random_tips(5, |h, rho, height, normal| {
        let (u, z) = (Vec3::X, Vec3::Z);
        let may = h.finger_may_reach(rho, height, normal.dot(z), normal.dot(u));
        if h.finger_ik(rho, height, u, z, normal).is_some() {
            found += 1;
            assert!(
                may,
                "rho {rho} h {height} normal {normal:?}: {:?}",
                h.params
            );
        } else if !may {
            refused += 1;
        }
    });
    // Both kinds of case occur: the test sees solutions, and the screen does refuse.
    assert!(
        found > 1_000 && refused > 10_000,
        "{found} found, {refused} refused"
    );
}

#[test]
fn every_solution_of_the_exact_ik_lies_in_its_heights_slice() {
    // Random hands, tips and normals: wherever the exact IK finds joints, the tip's ρ
    // lies within the slice of its height; and the slices are not the whole reach (they
    // refuse tips the IK would try).
    // `outside`: tips within the links' reach (the elbow's cosine in [−1, 1]) that the
    // slice refuses, so that it refuses more than the reach does.
    let (mut found, mut outside) = (0, 0);
    for_random_tips(11, |h, rho, height, normal| {
        let slice = tip_slice(&h.params, height);
        let inside = slice.is_some_and(|(lo, hi)| rho >= lo && rho <= hi);
        let p = &h.params;
        let c2 = (rho * rho + height * height - p.link1 * p.link1 - p.link2 * p.link2)
            / (2.0 * p.link1 * p.link2);
        if h.finger_ik(rho, height, Vec3::X, Vec3::Z, normal).is_some() {
            found += 1;
            assert!(inside, "rho {rho} h {height} {slice:?}: {:?}", h.params);
        } else if !inside && (-1.0..=1.0).contains(&c2) {
            outside += 1;
        }
    });
    assert!(
        found > 1_000 && outside > 10_000,
        "{found} found, {outside} outside"
    );
    // Tips put exactly at the limits by forward kinematics (0 and ±π among them): each
    // lies in its height's slice.
    for limits in [
        [0.0, 1.6],
        [0.0, PI],
        [-PI, 0.0],
        [-0.5, 0.5],
        [1.0, 1.0 + 1e-9],
    ] {
        for proximal in [limits, [-0.8, 2.44], [-PI, PI]] {
            let p = ThreeFingerParams {
                distal_limits: limits,
                proximal_limits: proximal,
                ..ThreeFingerParams::EXAMPLE
            };
            for q1 in [proximal[0], proximal[1], 0.5 * (proximal[0] + proximal[1])] {
                for q2 in [limits[0], limits[1], 0.5 * (limits[0] + limits[1])] {
                    let (along, inward) = tip(&p, q1, q2);
                    let slice = tip_slice(&p, along);
                    assert!(
                        slice.is_some_and(|(lo, hi)| -inward >= lo && -inward <= hi),
                        "limits {limits:?} {proximal:?} q {q1} {q2}: {slice:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_finger_screen_takes_solutions_at_the_limits_and_the_cone_edge() {
    // Joints exactly at their limits (0 and π included, where the screens' cosines are
    // flat), tips put there by forward kinematics, normals on the push cone's edge: the
    // exact IK may take or refuse them by a rounding, the screen must take every one it
    // takes.
    let (mut found, mut tried) = (0, 0);
    for limits in [
        [0.0, 1.6],
        [0.0, PI],
        [-PI, 0.0],
        [-0.5, 0.5],
        [1.0, 1.0 + 1e-9],
    ] {
        let h = ThreeFinger::new(ThreeFingerParams {
            distal_limits: limits,
            proximal_limits: limits,
            ..ThreeFingerParams::EXAMPLE
        })
        .unwrap();
        let p = h.params;
        for &q1 in &[limits[0], limits[1], 0.5 * (limits[0] + limits[1])] {
            for &q2 in &[limits[0], limits[1]] {
                let (along, inward) = tip(&p, q1, q2);
                let (u, z) = (Vec3::X, Vec3::Z);
                let phi = q1 + q2;
                let push = -z * phi.sin() - u * phi.cos();
                // Normals whose inward direction is at the cone's half-angle from the push.
                let side = push.cross(Vec3::Y).normalize_or_zero();
                for turn in [-PUSH_CONE, 0.0, PUSH_CONE] {
                    let inward_n = push * turn.cos() + side * turn.sin();
                    let normal = -inward_n;
                    tried += 1;
                    // The tip lies `inward` towards −u: rho (outward along u) is its negative.
                    let rho = -inward;
                    if h.finger_ik(rho, along, u, z, normal).is_some() {
                        found += 1;
                        assert!(
                            h.finger_may_reach(rho, along, normal.dot(z), normal.dot(u)),
                            "limits {limits:?} q {q1} {q2} turn {turn}"
                        );
                    }
                }
            }
        }
    }
    eprintln!("{found} of {tried} found by the exact IK");
    assert!(found > 10, "{found} of {tried} found by the exact IK");
}

#[test]
fn screens_refuse_nothing_the_exact_tests_take() {
    // Random hands on spheres and boxes of random sizes: every grasp of every triple tried
    // is the same with and without the screens, and some triples are held.
    let mut rng = crate::rng::SplitMix64::new(9);
    let mut held = 0;
    for round in 0..12 {
        let h = random_hand(&mut rng);
        let r = rng.range(0.02, 0.08);
        let s = if round % 2 == 0 {
            sphere(r, 400)
        } else {
            let solid = crate::sim::SOLIDS[round % crate::sim::SOLIDS.len()];
            let cloud = crate::sim::sample_cloud(solid.scaled(r / 0.04), 400, 0.0, None, &mut rng);
            let input = CloudInput {
                normals: Some(cloud.normals),
                ..cloud.input
            };
            Surface::from_input(&input, &Sampling::Count(400), &FeatureSettings::default()).unwrap()
        };
        let Surface::Cloud(c) = &s else {
            unreachable!()
        };
        for _ in 0..300 {
            let set: Vec<usize> = (0..3).map(|_| rng.below(c.len())).collect();
            let screened = h.solve_screened(c, &set, false, true);
            assert_eq!(screened, h.solve_screened(c, &set, false, false), "{set:?}");
            held += usize::from(!screened.is_empty());
        }
    }
    assert!(held > 20, "{held} triples held");
}

//! Why three-finger plans miss force closure on the true object: eval part 6's protocol
//! for the three-finger hand alone (its own random stream), printing each miss — per
//! contact its distance to the true surface, the angle between the planner's normal and the
//! true one, and whether it was seen or mirrored — and for a plan with no grasp its stage
//! counts. `cargo run --release --features dev-tools --example misses3d [seed] [models per object] [objects,…]
//! [-v]` (`-v`: every plan, not only the misses).
use grasp_synth::geometry::Vec3;
use grasp_synth::hands::{Hand, ThreeFinger, ThreeFingerParams};
use grasp_synth::planning::{Planner, PlannerSettings};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::{
    COMPOUNDS, SOLIDS, Solid, THREE_FINGER_SCALE, sample_cloud, scripted_examples_3d,
};
use grasp_synth::training::{TrainingSettings, train};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(1);
    let models: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1);
    let three = ThreeFinger::new(ThreeFingerParams::EXAMPLE)?;
    let hand: &dyn Hand = &three;
    let solids: Vec<Solid> = SOLIDS
        .iter()
        .map(|s| s.scaled(THREE_FINGER_SCALE))
        .chain(COMPOUNDS.iter().copied())
        .collect();
    let mut rng = SplitMix64::new(seed);
    let mut total = (0, 0);
    let only: Option<&str> = args.get(2).map(|s| s.as_str()).filter(|s| *s != "-v");
    for (k, &left_out) in solids.iter().enumerate() {
        if only.is_some_and(|o| !o.split(',').any(|x| x == left_out.name())) {
            continue;
        }
        let others: Vec<Solid> = solids
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != k)
            .map(|(_, &s)| s)
            .collect();
        let mut fc = 0;
        let mut n = 0;
        for _ in 0..models {
            let examples = scripted_examples_3d(hand, &others, 10, 1500, rng.next_u64());
            let model = train(
                hand,
                "default",
                &examples,
                &TrainingSettings {
                    seed: rng.next_u64(),
                    ..TrainingSettings::default()
                },
            )?;
            let planner = Planner::new(&model, hand)?;
            for p in 0..10 {
                let variant = left_out.random_like(&mut rng);
                let view = (p % 2 == 1).then(|| {
                    let v = [rng.normal(), rng.normal(), rng.normal()];
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
                    v.map(|c| c / l)
                });
                let cloud = sample_cloud(variant, 5000, 0.0005, view, &mut rng);
                let plan = planner.plan(&cloud.input, &PlannerSettings::default())?;
                let truth = cloud.truth();
                n += 1;
                let Some(g) = plan.grasps.first() else {
                    let pf = PlannerSettings {
                        point_filter: false,
                        ..PlannerSettings::default()
                    };
                    let b = planner.plan(&cloud.input, &pf)?;
                    let th = PlannerSettings {
                        point_threshold: 0.9,
                        ..PlannerSettings::default()
                    };
                    let t9 = planner.plan(&cloud.input, &th)?;
                    let surf = planner.surface_with(&cloud.input, true)?;
                    let f = planner.point_filter(&surf, true, 0.3);
                    let com = cloud.input.center_of_mass.unwrap();
                    let d_com = |i: usize| {
                        let p = surf.point(i);
                        ((p[0] - com[0]).powi(2)
                            + (p[1] - com[1]).powi(2)
                            + (p[2] - com[2]).powi(2))
                        .sqrt()
                    };
                    let ds: Vec<f64> = f.valid.iter().map(|&i| d_com(i)).collect();
                    let all: Vec<f64> = (0..surf.len()).map(d_com).collect();
                    let mm = |v: &[f64]| {
                        (
                            v.iter().cloned().fold(f64::INFINITY, f64::min),
                            v.iter().cloned().fold(0.0, f64::max),
                        )
                    };
                    println!(
                        "  admitted {} d_com {:?} all {:?} axes {:?}",
                        f.valid.len(),
                        mm(&ds),
                        mm(&all),
                        cloud.solid
                    );
                    println!(
                        "  brute: {} grasps, reachable {} of {}; thr0.9: valid {} reach {}",
                        b.grasps.len(),
                        b.stages.reachable_sets,
                        b.stages.candidate_sets,
                        t9.stages.valid_points,
                        t9.stages.reachable_sets
                    );
                    println!(
                        "  {} p{p}: no grasp {:?} reason={:?}",
                        left_out.name(),
                        plan.stages,
                        plan.reason
                    );
                    continue;
                };
                let pts: Vec<[f64; 3]> = g
                    .contacts
                    .iter()
                    .map(|c| [c.point[0], c.point[1], c.point[2]])
                    .collect();
                let ok = truth.force_closure(&pts, 0.5);
                fc += usize::from(ok);
                if !ok || args.iter().any(|a| a == "-v") {
                    let mut s = String::new();
                    for c in &g.contacts {
                        let q = Vec3::new(c.point[0], c.point[1], c.point[2]);
                        let (tp, tn) = truth.nearest(q).unwrap();
                        let en = Vec3::new(c.normal[0], c.normal[1], c.normal[2]);
                        s += &format!(
                            " [d {:.1}mm ang {:.0}° {}]",
                            (tp - q).length() * 1e3,
                            en.dot(tn).clamp(-1.0, 1.0).acos().to_degrees(),
                            if c.observed { "seen" } else { "MIRR" }
                        );
                    }
                    let req = planner.plan(
                        &cloud.input,
                        &PlannerSettings {
                            require_force_closure: true,
                            ..PlannerSettings::default()
                        },
                    )?;
                    let rq = req.grasps.first().map(|g| {
                        truth.force_closure(
                            &g.contacts
                                .iter()
                                .map(|c| [c.point[0], c.point[1], c.point[2]])
                                .collect::<Vec<_>>(),
                            0.5,
                        )
                    });
                    println!(
                        "  {} p{p} view={} fc={} est={} eps={:.3} dist={:.3} req={:?} admitted={}{s}",
                        left_out.name(),
                        view.is_some(),
                        ok,
                        g.quality.force_closure,
                        g.quality.epsilon,
                        g.distance,
                        rq,
                        plan.stages.admitted_sets
                    );
                }
            }
        }
        println!("{}: {fc}/{n}", left_out.name());
        total.0 += fc;
        total.1 += n;
    }
    println!("three_finger: {}/{}", total.0, total.1);
    Ok(())
}

//! Part 6 of `eval`: leave one object out in 3D, for the 3D parallel jaw and the three-finger
//! hand. The objects are the four solids (1.8 times as large for the three-finger hand) and,
//! in the full protocol, the everyday objects at their real sizes (torus, mug, pan, bottle,
//! hammer). For each, a model is trained on the scripted operator's grasps of the others,
//! and plans are made on new random draws of the one left out (sizes
//! ±20 %, random pose, 0.5 mm noise; every other draw a single-view partial cloud). A plan
//! counts as force closure when its first grasp is; a plan with no grasp counts against.
//! Each cloud is planned on again with `require_force_closure`, reported beside.

use super::{EvalError, EvalSettings, Progress};
use crate::hands::{Hand, ParallelJaw, ParallelJawParams, ThreeFinger, ThreeFingerParams};
use crate::planning::{Planner, PlannerSettings};
use crate::rng::SplitMix64;
use crate::sim::{
    COMPOUNDS, SOLIDS, Solid, THREE_FINGER_SCALE, sample_cloud, scripted_examples_3d,
};
use crate::training::{TrainingSettings, train};
use serde::Serialize;
use std::time::Instant;

/// Points of each training cloud the operator is shown.
const TRAINING_POINTS: usize = 1500;

/// One hand on one left-out solid.
#[derive(Debug, Clone, Serialize)]
pub struct SolidResult {
    /// The hand's plugin.
    pub hand: String,
    /// The solid left out.
    pub solid: String,
    /// Examples the model was trained on.
    pub examples: usize,
    /// Plans made.
    pub plans: usize,
    /// Plans that returned a grasp.
    pub planned: usize,
    /// Plans whose first grasp is force closure on the true object (contacts within
    /// `TRUTH_TOLERANCE` of the whole noise-free surface, judged with its normals).
    pub force_closure: usize,
    /// Plans whose first grasp the planner itself rated force closure (on its estimated
    /// normals and, for a single view, its mirrored hidden side).
    pub estimated_force_closure: usize,
    /// Plans whose first grasp puts a contact on a mirrored (unseen) point.
    pub on_mirrored: usize,
    /// Of those, on single-view (partial) clouds; half the plans are on such clouds.
    pub force_closure_single_view: usize,
    /// Plans with `require_force_closure` (step 3 keeps only force-closure sets) that
    /// returned a grasp, i.e. found a force-closure grasp.
    pub required_force_closure: usize,
    /// Plans made by the relaxed pass (when the strict one found nothing, or none within
    /// `max_lever`).
    pub relaxed: usize,
    /// Median plan time, milliseconds.
    pub median_ms: f64,
}

/// Runs the part for both hands.
///
/// # Errors
/// [`EvalError`] when training or planning fails.
pub fn leave_one_solid_out(
    settings: &EvalSettings,
    rng: &mut SplitMix64,
    progress: Progress<'_>,
) -> Result<Vec<SolidResult>, EvalError> {
    let jaw = ParallelJaw::new(ParallelJawParams::EXAMPLE_3D).expect("valid example");
    let three = ThreeFinger::new(ThreeFingerParams::EXAMPLE).expect("valid example");
    let hands: [(&dyn Hand, f64); 2] = [(&jaw, 1.0), (&three, THREE_FINGER_SCALE)];
    let everyday: &[Solid] = if settings.compounds { &COMPOUNDS } else { &[] };
    let units = hands.len() * (SOLIDS.len() + everyday.len()) * settings.solid_plans;
    let mut done = 0;
    let mut out = Vec::new();
    for (hand, scale) in hands {
        let solids: Vec<Solid> = SOLIDS
            .iter()
            .map(|s| s.scaled(scale))
            .chain(everyday.iter().copied())
            .collect();
        for (k, &left_out) in solids.iter().enumerate() {
            let others: Vec<Solid> = solids
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, &s)| s)
                .collect();
            let examples = scripted_examples_3d(
                hand,
                &others,
                settings.solid_examples,
                TRAINING_POINTS,
                rng.next_u64(),
            );
            let training = TrainingSettings {
                seed: rng.next_u64(),
                ..TrainingSettings::default()
            };
            let model = train(hand, "default", &examples, &training)?;
            let planner = Planner::new(&model, hand)?;
            let mut result = SolidResult {
                hand: hand.plugin().into(),
                solid: left_out.name().into(),
                examples: examples.len(),
                plans: 0,
                planned: 0,
                force_closure: 0,
                estimated_force_closure: 0,
                on_mirrored: 0,
                force_closure_single_view: 0,
                required_force_closure: 0,
                relaxed: 0,
                median_ms: 0.0,
            };
            let mut times = Vec::new();
            for p in 0..settings.solid_plans {
                let variant = left_out.random_like(rng);
                let view = (p % 2 == 1).then(|| {
                    let v = [rng.normal(), rng.normal(), rng.normal()];
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
                    v.map(|c| c / l)
                });
                let cloud = sample_cloud(variant, settings.solid_points, 0.0005, view, rng);
                let t = Instant::now();
                let plan = planner.plan(&cloud.input, &PlannerSettings::default())?;
                times.push(t.elapsed().as_secs_f64() * 1e3);
                result.plans += 1;
                result.planned += usize::from(!plan.grasps.is_empty());
                result.relaxed += usize::from(plan.from_relaxed_pass());
                // Built once: both plans of this cloud are judged on it.
                let truth = cloud.truth();
                let truly = |g: &crate::planning::Grasp| {
                    let points: Vec<[f64; 3]> = g
                        .contacts
                        .iter()
                        .map(|c| [c.point[0], c.point[1], c.point[2]])
                        .collect();
                    truth.force_closure(&points, PlannerSettings::default().mu)
                };
                let first = plan.grasps.first();
                let closes = first.is_some_and(truly);
                result.force_closure += usize::from(closes);
                result.estimated_force_closure +=
                    usize::from(first.is_some_and(|g| g.quality.force_closure));
                result.on_mirrored +=
                    usize::from(first.is_some_and(|g| g.contacts.iter().any(|c| !c.observed)));
                result.force_closure_single_view += usize::from(closes && view.is_some());
                let required = PlannerSettings {
                    require_force_closure: true,
                    ..PlannerSettings::default()
                };
                let with_closure = planner.plan(&cloud.input, &required)?;
                result.required_force_closure +=
                    usize::from(with_closure.grasps.first().is_some_and(truly));
                done += 1;
                progress("3D leave one object out", done, units);
            }
            times.sort_by(f64::total_cmp);
            result.median_ms = times.get(times.len() / 2).copied().unwrap_or(0.0);
            out.push(result);
        }
    }
    Ok(out)
}

/// Share of a hand's plans whose first grasp is force closure: (force closure, plans).
pub fn force_closure_share(results: &[SolidResult], hand: &str) -> (usize, usize) {
    results
        .iter()
        .filter(|r| r.hand == hand)
        .fold((0, 0), |(f, n), r| (f + r.force_closure, n + r.plans))
}

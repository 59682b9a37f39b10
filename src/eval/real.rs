//! The real-mesh part of `eval` (`grasp-synth eval --real`): leave one real object out, on
//! the meshes of `tests/data/objects/`, judged on the mesh.
//!
//! For each hand and each object, a model is trained through the same code as the API on
//! scripted grasps of the *other* objects (full clouds; the operator sees the true normals),
//! and plans are made on the object left out, as a client would send it:
//! - `full`: a cloud over the whole surface, no center of mass;
//! - `view+com`: what a depth camera above the table sees (one side), with the center of
//!   mass given (the planner mirrors the hidden side through it);
//! - `view`: the same view, without the center of mass.
//!
//! Each plan's first grasp is judged on the true mesh: each fingertip, pressing at its contact
//! along the plan's normal from 3 mm outside and above the table, must meet a face of the
//! mesh that faces it within 3 mm of the contact ([`MeshObject::touched`]), and the faces met
//! must make force closure with their own normals and the mesh's center of mass. Beside it: how often the
//! planner's own `quality.force_closure` said so, and how often that was true
//! (calibration), the share of plans the strict pass made (no relaxed point filter), and the
//! plan times. The jaw's first grasps are also judged by physics
//! ([`crate::sim::physics`]): a simulated Franka hand closes on the object and lifts it.

use super::{EvalError, Progress};
use crate::geometry::{Object, Support, Vec3};
use crate::hands::{Hand, ParallelJaw, ParallelJawParams, ThreeFinger, ThreeFingerParams};
use crate::planning::{Planner, PlannerSettings};
use crate::rng::SplitMix64;
use crate::sim::mesh::{MeshCloud, MeshObject};
use crate::sim::oracle::{Search, SearchSettings, search};
use crate::sim::physics::{FrankaHand, JawGrasp, JudgeSettings, JudgedObject, Outcome};
use crate::sim::scripted_grasp_on;
use crate::training::{Label, TrainingExample, TrainingSettings, train};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// How much of the real-mesh part to run.
#[derive(Debug, Clone)]
pub struct RealSettings {
    /// Seed of every draw.
    pub seed: u64,
    /// Scripted examples per training object.
    pub examples_per_object: usize,
    /// Plans per left-out object, hand and mode.
    pub plans: usize,
    /// Points of a full cloud.
    pub full_points: usize,
    /// Most points of a camera view.
    pub view_points: usize,
    /// Ray spacing of a view at the object, metres.
    pub view_spacing: f64,
    /// Sensor noise, metres per axis.
    pub noise: f64,
    /// Only these objects are left out (all are trained on); `None`: every object.
    pub objects: Option<Vec<String>>,
    /// The three-finger hand as well as the 3D jaw.
    pub three_finger: bool,
    /// Train (and so plan) with [`crate::geometry::FeatureSettings::sheets`], as the
    /// service does for 3D hands unless told otherwise.
    pub sheets: bool,
}

impl RealSettings {
    /// How the eval trains: the defaults, with [`RealSettings::sheets`].
    pub fn training(&self) -> TrainingSettings {
        let mut training = TrainingSettings::default();
        training.features.sheets = self.sheets;
        training
    }

    /// The whole protocol.
    pub fn full(seed: u64) -> Self {
        Self {
            seed,
            examples_per_object: 4,
            plans: 2,
            full_points: 4000,
            view_points: 4000,
            view_spacing: 0.002,
            noise: 0.0005,
            objects: None,
            three_finger: true,
            sheets: true,
        }
    }
}

/// One hand, one left-out object, one way of seeing it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RealRow {
    /// The hand's plugin.
    pub hand: String,
    /// The object left out.
    pub object: String,
    /// `full`, `view+com` or `view`.
    pub mode: String,
    /// Examples the model was trained on.
    pub examples: usize,
    /// Plans made.
    pub plans: usize,
    /// Plans that returned a grasp.
    pub planned: usize,
    /// First grasps that are force closure on the true mesh.
    pub force_closure: usize,
    /// First grasps the planner called force closure.
    pub flagged: usize,
    /// Of those, force closure on the true mesh.
    pub flagged_true: usize,
    /// Plans the strict pass made (not the relaxed point filter).
    pub strict: usize,
    /// Plan times, milliseconds.
    pub times_ms: Vec<f64>,
    /// Each first grasp's `quality.confidence`, and whether it is force closure on the mesh.
    pub confidences: Vec<(f64, bool)>,
    /// The contacts of each first grasp the planner called force closure that is not on the
    /// true mesh, each a point and the plan's normal there (as the judge took them): the
    /// calibration's misses.
    #[serde(default)]
    pub flagged_misses: Vec<Vec<([f64; 3], [f64; 3])>>,
    /// The jaw: each first grasp's pose and contacts, and what the physics judge made of it
    /// (a simulated Franka hand closing on it and lifting the object 10 cm).
    pub judged: Vec<JudgedPose>,
}

/// A first grasp of the jaw as the physics judge took it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct JudgedPose {
    /// The grasp frame's origin, between the pads.
    pub position: Vec<f64>,
    /// Its orientation `[w, x, y, z]` (x closes, z approaches).
    pub rotation: Vec<f64>,
    /// The contacts.
    pub contacts: Vec<[f64; 3]>,
    /// What the judge made of it.
    pub outcome: Outcome,
}

impl JudgedPose {
    /// The pose as the judge takes it (`None` when it is not one).
    pub fn grasp(&self) -> Option<JawGrasp> {
        JawGrasp::from_pose(&self.position, &self.rotation)
    }
}

impl RealRow {
    /// First grasps the physics judge lifted.
    pub fn lifted(&self) -> usize {
        self.judged.iter().filter(|j| j.outcome.lifted()).count()
    }
}

/// Whether any grasp of the Franka hand lifts an object: the planner-free search of
/// [`crate::sim::oracle`] on its true mesh, judged by physics.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OracleRow {
    /// The object.
    pub object: String,
    /// What the search found.
    pub search: Search,
}

/// The real-mesh part's results.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RealReport {
    /// Every row.
    pub rows: Vec<RealRow>,
    /// For each object left out, whether a grasp of the Franka hand lifts it at all.
    #[serde(default)]
    pub oracle: Vec<OracleRow>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// The table every object stands on, as a client tells the service.
const TABLE: Support = Support::Plane([0.0, 0.0, 1.0, 0.0]);

/// Where the camera of view `k` of an object stands: 0.5 m from its center, 30° or 60°
/// above the table, at a random azimuth.
pub fn camera(object: &MeshObject, k: usize, rng: &mut SplitMix64) -> Vec3 {
    let (lo, hi) = object.bounds();
    let center = (lo + hi) * 0.5;
    let elevation = if k.is_multiple_of(2) { 30f64 } else { 60f64 }.to_radians();
    let azimuth = rng.range(0.0, std::f64::consts::TAU);
    center
        + Vec3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        ) * 0.5
}

/// The hands of the part.
fn hands(settings: &RealSettings) -> Vec<Box<dyn Hand>> {
    let mut out: Vec<Box<dyn Hand>> = vec![Box::new(
        ParallelJaw::new(ParallelJawParams::FRANKA).expect("the Franka parameters are valid"),
    )];
    if settings.three_finger {
        out.push(Box::new(
            ThreeFinger::new(ThreeFingerParams::EXAMPLE).expect("the example parameters are valid"),
        ));
    }
    out
}

/// What the operator shows on `object`: `examples_per_object` full clouds on the table, each
/// with the best scripted grasp of 1,000 tries judged with the true normals (none when no
/// try is reachable and force closure).
pub fn operator_examples(
    hand: &dyn Hand,
    object: &MeshObject,
    settings: &RealSettings,
    rng: &mut SplitMix64,
) -> Vec<TrainingExample> {
    let mut mine = Vec::new();
    for _ in 0..settings.examples_per_object {
        let mut cloud = object.full_cloud(settings.full_points, settings.noise, false, rng);
        cloud.input.support = Some(TABLE);
        if let Some(contacts) =
            scripted_grasp_on(hand, &cloud.input, &cloud.normals, 0.5, 1000, rng)
        {
            mine.push(TrainingExample {
                id: 0,
                object: Object::Cloud(cloud.input),
                contacts,
                joints: None,
                label: Label::Good,
                task: "default".into(),
            });
        }
    }
    mine
}

/// [`operator_examples`] on every object, in order, from one stream of draws.
pub fn operator_examples_all(
    hand: &dyn Hand,
    objects: &[MeshObject],
    settings: &RealSettings,
    rng: &mut SplitMix64,
) -> Vec<Vec<TrainingExample>> {
    objects
        .iter()
        .map(|o| operator_examples(hand, o, settings, rng))
        .collect()
}

/// The examples shown on every object but `target`, numbered from 1.
pub fn leave_out(shown: &[Vec<TrainingExample>], target: usize) -> Vec<TrainingExample> {
    let mut examples: Vec<TrainingExample> = shown
        .iter()
        .enumerate()
        .filter(|&(k, _)| k != target)
        .flat_map(|(_, e)| e.iter().cloned())
        .collect();
    for (i, e) in examples.iter_mut().enumerate() {
        e.id = i as i64 + 1;
    }
    examples
}

/// Runs the part on `objects`.
///
/// # Errors
/// [`EvalError`] when training or planning fails.
pub fn leave_one_real_object_out(
    objects: &[MeshObject],
    settings: &RealSettings,
    progress: Progress<'_>,
) -> Result<RealReport, EvalError> {
    let started = Instant::now();
    let mut rng = SplitMix64::new(settings.seed);
    let mut rows = Vec::new();
    let mut oracle = Vec::new();
    if let Some(names) = &settings.objects
        && let Some(unknown) = names
            .iter()
            .find(|n| !objects.iter().any(|o| o.name == **n))
    {
        return Err(EvalError::UnknownObject(format!(
            "'{unknown}' (known: {})",
            objects
                .iter()
                .map(|o| o.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let targets: Vec<usize> = (0..objects.len())
        .filter(|&k| {
            settings
                .objects
                .as_ref()
                .is_none_or(|names| names.iter().any(|n| *n == objects[k].name))
        })
        .collect();
    for (hand_index, hand) in hands(settings).iter().enumerate() {
        let hand = hand.as_ref();
        // The operator's grasps on every object, once: each model takes the others'.
        let mut shown: Vec<Vec<TrainingExample>> = Vec::with_capacity(objects.len());
        for (k, object) in objects.iter().enumerate() {
            let mine = operator_examples(hand, object, settings, &mut rng);
            shown.push(mine);
            progress(
                &format!("real meshes: {} operator", hand.plugin()),
                k + 1,
                objects.len(),
            );
        }
        for (done, &target) in targets.iter().enumerate() {
            let examples = leave_out(&shown, target);
            let model = train(hand, "default", &examples, &settings.training())?;
            let planner = Planner::new(&model, hand)?;
            let object = &objects[target];
            let judged = (hand.plugin() == "parallel_jaw").then(|| JudgedObject::new(object));
            if let Some(judged) = &judged {
                // Its own draws, so that the plans' clouds do not depend on it.
                let mut draws = SplitMix64::new(settings.seed ^ ((target as u64 + 1) << 32));
                oracle.push(OracleRow {
                    object: object.name.clone(),
                    search: search(
                        object,
                        judged,
                        &FrankaHand::URDF,
                        &SearchSettings::default(),
                        &mut draws,
                    ),
                });
            }
            for (mode_index, mode) in ["full", "view+com", "view"].into_iter().enumerate() {
                // Each row's clouds and cameras from its own draws, so that `--only` gives
                // the same rows as the whole run.
                let mut rng =
                    SplitMix64::new(row_seed(settings.seed, hand_index, target, mode_index));
                let mut row = RealRow {
                    hand: hand.plugin().to_string(),
                    object: object.name.clone(),
                    mode: mode.to_string(),
                    examples: examples.len(),
                    plans: 0,
                    planned: 0,
                    force_closure: 0,
                    flagged: 0,
                    flagged_true: 0,
                    strict: 0,
                    times_ms: Vec::new(),
                    confidences: Vec::new(),
                    flagged_misses: Vec::new(),
                    judged: Vec::new(),
                };
                for k in 0..settings.plans {
                    let cloud = row_cloud(object, settings, mode, k, &mut rng);
                    if cloud.input.points.len() < 10 {
                        row.plans += 1;
                        continue;
                    }
                    let t = Instant::now();
                    // A view the planner refuses (too few distinct points, say) is a plan
                    // with no grasp, as a client would get a 422.
                    let planned = planner.plan(&cloud.input, &PlannerSettings::default());
                    row.times_ms.push(t.elapsed().as_secs_f64() * 1e3);
                    row.plans += 1;
                    let Ok(plan) = planned else {
                        continue;
                    };
                    row.strict += usize::from(!plan.from_relaxed_pass() && !plan.grasps.is_empty());
                    let Some(g) = plan.grasps.first() else {
                        continue;
                    };
                    row.planned += 1;
                    let pressed = pressed(g);
                    let contacts: Vec<[f64; 3]> = pressed.iter().map(|&(p, _)| p).collect();
                    let truly = object.force_closure(&pressed, PlannerSettings::default().mu);
                    row.force_closure += usize::from(truly);
                    row.confidences.push((g.quality.confidence, truly));
                    if let Some(judged) = &judged {
                        let pose = &g.configuration.pose;
                        let outcome = JawGrasp::from_pose(&pose.position, &pose.rotation).map_or(
                            Outcome::Dropped,
                            |grasp| {
                                judged.judge(&FrankaHand::URDF, &grasp, &JudgeSettings::default())
                            },
                        );
                        row.judged.push(JudgedPose {
                            position: pose.position.clone(),
                            rotation: pose.rotation.clone(),
                            contacts: contacts.clone(),
                            outcome,
                        });
                    }
                    if g.quality.force_closure {
                        row.flagged += 1;
                        row.flagged_true += usize::from(truly);
                        if !truly {
                            row.flagged_misses.push(pressed.clone());
                        }
                    }
                }
                rows.push(row);
            }
            progress(
                &format!("real meshes: {} plans", hand.plugin()),
                done + 1,
                targets.len(),
            );
        }
    }
    Ok(RealReport {
        rows,
        oracle,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Plan `k` of a row's cloud of `object` in `mode` (`full`, `view+com` or `view`), drawn
/// from the row's draws ([`row_seed`]), on the table as a client tells the service.
pub fn row_cloud(
    object: &MeshObject,
    settings: &RealSettings,
    mode: &str,
    k: usize,
    rng: &mut SplitMix64,
) -> MeshCloud {
    let mut cloud = if mode == "full" {
        object.full_cloud(settings.full_points, settings.noise, false, rng)
    } else {
        let at = camera(object, k, rng);
        object.view(
            at,
            settings.view_spacing,
            settings.noise,
            settings.view_points,
            mode == "view+com",
            rng,
        )
    };
    cloud.input.support = Some(TABLE);
    cloud
}

/// The seed of one row's draws (hand, left-out object, mode): the run's seed mixed with
/// them, apart from the oracle's (`seed ^ (target + 1) << 32`).
pub fn row_seed(seed: u64, hand: usize, target: usize, mode: usize) -> u64 {
    let mut mix = SplitMix64::new(
        seed ^ 0x5EED_0000_0000_0000 ^ ((hand as u64) << 40) ^ ((target as u64) << 8) ^ mode as u64,
    );
    mix.next_u64()
}

/// A 3D grasp's contacts as the mesh judge takes them ([`MeshObject::force_closure`]): each
/// point with the plan's outward normal there.
pub fn pressed(grasp: &crate::planning::Grasp) -> Vec<([f64; 3], [f64; 3])> {
    let v3 = |v: &[f64]| [v[0], v[1], v[2]];
    grasp
        .contacts
        .iter()
        .map(|c| (v3(&c.point), v3(&c.normal)))
        .collect()
}

/// The real-mesh report's physics tables: the jaw's first grasps judged by physics per
/// mode, and the oracle's search.
fn physics_section(out: &mut String, report: &RealReport) {
    // Liftable: the oracle found a lifting grasp, or a planned one lifted it.
    let liftable = |object: &str| {
        report
            .oracle
            .iter()
            .any(|o| o.object == object && o.search.graspable())
            || report
                .rows
                .iter()
                .any(|r| r.object == object && r.lifted() > 0)
    };
    out.push_str("\n## Physics\n\nWhat the physics judge made of the jaw's first grasps: a Franka hand (the boxes of `franka_hand.urdf`) placed where the plan says, fingers closed with 70 N, lifted 10 cm in 1 s and held 1 s, the object a V-HACD decomposition of its mesh on the table (friction 0.5, 0.3 kg). `liftable`: the plans on objects that some grasp of the hand lifts (the search below found one, or a planned grasp lifted it), and of those, how many the first grasp lifted and how many got no grasp.\n\n| mode | lifted | dropped | open hand hits the object | hand below the table | no grasp | liftable | lifted of liftable | no grasp, though one lifts |\n|---|---|---|---|---|---|---|---|---|\n");
    for mode in ["full", "view+com", "view"] {
        let rows: Vec<&RealRow> = report
            .rows
            .iter()
            .filter(|r| r.hand == "parallel_jaw" && r.mode == mode)
            .collect();
        let count = |o: Outcome| {
            rows.iter()
                .flat_map(|r| r.judged.iter())
                .filter(|j| j.outcome == o)
                .count()
        };
        let ungrasped: usize = rows.iter().map(|r| r.plans - r.judged.len()).sum();
        let can: Vec<&&RealRow> = rows.iter().filter(|r| liftable(&r.object)).collect();
        let can_plans: usize = can.iter().map(|r| r.plans).sum();
        let can_lifted: usize = can.iter().map(|r| r.lifted()).sum();
        let missed: usize = can.iter().map(|r| r.plans - r.judged.len()).sum();
        out.push_str(&format!(
            "| {mode} | {} | {} | {} | {} | {ungrasped} | {can_plans} | {can_lifted} ({}) | {missed} |\n",
            count(Outcome::Lifted),
            count(Outcome::Dropped),
            count(Outcome::HitsObject),
            count(Outcome::HitsTable),
            percent(can_lifted, can_plans),
        ));
    }
    if !report.oracle.is_empty() {
        out.push_str("\n## Can the hand lift it at all?\n\nA search that does not use the planner (`sim::oracle`): pairs of points on the true mesh facing each other across less than the opening minus 5 mm (the second normal within the friction cone of μ 0.5), the hand turned about their line in 8 steps at 4 depths, kept when the open hand fits, then simulated as above, the smallest gravity lever first, until one lifts (at most 48, at most 4 per pair; a pose within 5 mm of one simulated, its approach and closing line within 20°, is skipped). `no` means none of them lifted: as far as this search can tell, no grasp of the Franka hand lifts the object.\n\n| object | pairs | poses that fit | simulated | a grasp lifts it |\n|---|---|---|---|---|\n");
        for o in &report.oracle {
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} |\n",
                o.object,
                o.search.pairs,
                o.search.fitting,
                o.search.simulated,
                if o.search.graspable() { "yes" } else { "no" }
            ));
        }
    }
}

/// The real-mesh report's calibration table: first grasps by confidence.
fn confidence_section(out: &mut String, report: &RealReport) {
    out.push_str("\n## Confidence\n\nFirst grasps by their `quality.confidence`, and the share of them force closure on the mesh.\n\n| hand | confidence | grasps | force closure |\n|---|---|---|---|\n");
    let mut hands: Vec<&str> = report.rows.iter().map(|r| r.hand.as_str()).collect();
    hands.dedup();
    for hand in hands {
        for (lo, hi) in [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01)] {
            let got: Vec<bool> = report
                .rows
                .iter()
                .filter(|r| r.hand == hand)
                .flat_map(|r| r.confidences.iter())
                .filter(|(c, _)| *c >= lo && *c < hi)
                .map(|&(_, t)| t)
                .collect();
            let truly = got.iter().filter(|&&t| t).count();
            out.push_str(&format!(
                "| {hand} | {lo:.2}–{:.2} | {} | {} |\n",
                hi.min(1.0),
                got.len(),
                if got.is_empty() {
                    "—".to_string()
                } else {
                    format!("{truly} ({:.0} %)", 100.0 * truly as f64 / got.len() as f64)
                }
            ));
        }
    }
}

/// A quantile of times (nearest rank), or 0 for none.
fn quantile(times: &[f64], q: f64) -> f64 {
    if times.is_empty() {
        return 0.0;
    }
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    t[((q * t.len() as f64).ceil() as usize).clamp(1, t.len()) - 1]
}

/// `a` of `b` as a whole percentage, "—" of none.
fn percent(a: usize, b: usize) -> String {
    if b == 0 {
        "—".to_string()
    } else {
        format!("{:.0} %", 100.0 * a as f64 / b as f64)
    }
}

/// The report as Markdown: one table per hand (a row per object and mode), then the totals
/// per hand and mode.
pub fn real_markdown(report: &RealReport) -> String {
    let mut out = String::from(
        "# Real meshes: leave one object out\n\n\
         Force closure judged on the true mesh (each fingertip, pressing along the plan's \
         normal from 3 mm outside and above the table, meets a face of it that faces it within \
         3 mm of the contact; the faces' normals, the mesh's center of mass); `flagged`: the planner's own `quality.force_closure`; `calibrated`: of \
         the flagged, the share truly force closure; `strict`: plans made without the relaxed \
         point filter. Generated by `grasp-synth eval --real`.\n",
    );
    let mut hands: Vec<&str> = report.rows.iter().map(|r| r.hand.as_str()).collect();
    hands.dedup();
    for hand in hands {
        out.push_str(&format!(
            "\n## {hand}\n\n| object | mode | plans | grasp | force closure | lifted | flagged | calibrated | strict | median ms | p95 ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
        ));
        for r in report.rows.iter().filter(|r| r.hand == hand) {
            let judged = r.hand == "parallel_jaw";
            let lifted = if judged {
                r.lifted().to_string()
            } else {
                "—".to_string()
            };
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {}/{} | {} | {:.0} | {:.0} |\n",
                r.object,
                r.mode,
                r.plans,
                r.planned,
                r.force_closure,
                lifted,
                r.flagged,
                r.flagged_true,
                r.flagged,
                r.strict,
                quantile(&r.times_ms, 0.5),
                quantile(&r.times_ms, 0.95)
            ));
        }
        out.push_str("\n| mode | plans | force closure | lifted | calibrated | strict | median ms | p95 ms |\n|---|---|---|---|---|---|---|---|\n");
        for mode in ["full", "view+com", "view"] {
            let rows: Vec<&RealRow> = report
                .rows
                .iter()
                .filter(|r| r.hand == hand && r.mode == mode)
                .collect();
            let sum = |f: fn(&RealRow) -> usize| rows.iter().map(|r| f(r)).sum::<usize>();
            let plans = sum(|r| r.plans);
            let times: Vec<f64> = rows
                .iter()
                .flat_map(|r| r.times_ms.iter().copied())
                .collect();
            let lifted = if hand == "parallel_jaw" {
                format!(
                    "{} ({})",
                    sum(|r| r.lifted()),
                    percent(sum(|r| r.lifted()), plans)
                )
            } else {
                "—".to_string()
            };
            out.push_str(&format!(
                "| {mode} | {plans} | {} ({}) | {lifted} | {} ({}/{}) | {} | {:.0} | {:.0} |\n",
                sum(|r| r.force_closure),
                percent(sum(|r| r.force_closure), plans),
                percent(sum(|r| r.flagged_true), sum(|r| r.flagged)),
                sum(|r| r.flagged_true),
                sum(|r| r.flagged),
                percent(sum(|r| r.strict), plans),
                quantile(&times, 0.5),
                quantile(&times, 0.95)
            ));
        }
    }
    physics_section(&mut out, report);
    confidence_section(&mut out, report);
    out.push_str(&format!("\n{:.0} s in all.\n", report.seconds));
    out
}

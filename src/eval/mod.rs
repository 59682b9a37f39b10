//! `grasp-synth eval`: the paper's experiments, reproduced on the simulated library.
//!
//! 1. Table 1 — good grasps against random bad ones, classified from their global features
//!    by nearest neighbour, C4.5, Gaussian naive Bayes and CART, in stratified 10-fold
//!    cross-validation repeated 40 times.
//! 2. Figure 3 — accuracy against the number of training examples (20 to 380).
//! 3. Leave one object out — train on 40 examples of the other objects, plan on the one
//!    left out: geometric-only training, then mixed with the operational objects. An
//!    operational object is *not* left out of the mixed training (its handle is what the
//!    operator teaches, as in the paper): only a new draw of it is planned on.
//! 4. Complexity — z, z′ and r = C(z, 2) / C(z′, 2) of those plans.
//! 5. Figures 7 and 8 — valid points, admitted sets and the chosen grasp, per object.
//! 6. 3D, beyond the paper — leave one object out with the 3D parallel jaw and the
//!    three-finger hand on simulated point clouds of solids and everyday objects
//!    ([`three_d`]).
//!
//! Everything is seeded: the same seed gives the same report, timings aside.

pub mod real;
mod report;
mod svg;
pub mod three_d;

use crate::geometry::{FeatureSettings, ObjectInput, Sampling, Surface};
use crate::hands::{Hand, ParallelJaw, ParallelJawParams};
use crate::learning::baselines::{Cart, GaussianNaiveBayes, NearestNeighbour, stratified_folds};
use crate::learning::{Attribute, C45Params, Dataset, DecisionTree};
use crate::planning::{Plan, Planner, PlannerSettings, StageCounts};
use crate::rng::SplitMix64;
use crate::sim::{Category, LibraryObject, LibraryShape, SimulatedOperator};
use crate::training::{Label, TrainingExample, TrainingSettings, train};
use serde::Serialize;
use std::time::Instant;

/// How much of the protocol to run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalSettings {
    /// Seed of every draw.
    pub seed: u64,
    /// Demonstrations drawn per object for the example pool.
    pub variants_per_object: usize,
    /// Good (and as many bad) examples of Table 1.
    pub table1_good: usize,
    /// Repetitions of the 10-fold cross-validation.
    pub cv_repetitions: usize,
    /// Training sizes of Figure 3.
    pub curve_sizes: Vec<usize>,
    /// Repetitions per training size.
    pub curve_repetitions: usize,
    /// Examples per leave-one-object-out model (the paper: 40).
    pub loo_examples: usize,
    /// Models (and plans) per left-out object and training mix.
    pub loo_repetitions: usize,
    /// Contour points of the objects the operator is shown.
    pub training_vertices: usize,
    /// Contour points of the objects planned on.
    pub test_vertices: usize,
    /// 3D: scripted examples per training solid.
    pub solid_examples: usize,
    /// 3D: plans per left-out solid and hand.
    pub solid_plans: usize,
    /// 3D: points of each cloud planned on.
    pub solid_points: usize,
    /// 3D: the everyday objects (torus, mug, pan, bottle, hammer) join the four solids.
    pub compounds: bool,
}

impl EvalSettings {
    /// The paper's protocol.
    pub fn full(seed: u64) -> Self {
        Self {
            seed,
            variants_per_object: 30,
            table1_good: 200,
            cv_repetitions: 40,
            curve_sizes: (1..=19).map(|k| 20 * k).collect(),
            curve_repetitions: 40,
            loo_examples: 40,
            loo_repetitions: 10,
            training_vertices: 240,
            test_vertices: 300,
            solid_examples: 10,
            solid_plans: 10,
            solid_points: 5000,
            compounds: true,
        }
    }

    /// A reduced protocol that runs in well under a minute, for tests and a first look.
    pub fn quick(seed: u64) -> Self {
        Self {
            seed,
            variants_per_object: 6,
            table1_good: 120,
            cv_repetitions: 3,
            curve_sizes: vec![20, 60, 100, 160, 220],
            curve_repetitions: 3,
            loo_examples: 40,
            loo_repetitions: 1,
            training_vertices: 160,
            test_vertices: 200,
            solid_examples: 4,
            solid_plans: 2,
            solid_points: 2000,
            compounds: false,
        }
    }
}

/// One classifier's Table 1 row.
#[derive(Debug, Clone, Serialize)]
pub struct ClassifierResult {
    /// Short name (`NN`, `DT (C4.5)`, `NB`, `CART`).
    pub name: String,
    /// Mean accuracy over the repetitions, in [0, 1].
    pub mean: f64,
    /// Standard deviation over the repetitions.
    pub std: f64,
    /// The paper's mean and deviation, when it reports this classifier.
    pub paper: Option<(f64, f64)>,
}

/// One point of Figure 3.
#[derive(Debug, Clone, Serialize)]
pub struct CurvePoint {
    /// Training examples.
    pub examples: usize,
    /// Mean accuracy on the rest, per classifier in Table 1's order.
    pub accuracy: Vec<f64>,
}

/// Results on one left-out object in one training mix.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectResult {
    /// The object.
    pub object: String,
    /// Geometric or operational.
    pub category: Category,
    /// `geometric` or `mixed`.
    pub training: String,
    /// Plans made.
    pub plans: usize,
    /// Plans that returned a grasp.
    pub planned: usize,
    /// Plans whose first grasp is force closure.
    pub force_closure: usize,
    /// Plans whose first grasp has both contacts on the handle (operational objects).
    pub on_handle: usize,
    /// Plans that succeeded: force closure (geometric), both contacts on the handle
    /// (operational).
    pub successes: usize,
    /// Plans whose grasp came from the relaxed pass (the strict one found nothing).
    pub relaxed: usize,
    /// Successes whose grasp came from the relaxed pass: `successes - relaxed_successes`
    /// is what the strict method of the paper achieves.
    pub relaxed_successes: usize,
    /// Beyond the paper: plans with the analytic filter on (`require_force_closure`) whose
    /// first grasp is force closure.
    pub filtered_force_closure: usize,
    /// For plans without a grasp, the stage that left nothing.
    pub empty_stages: Vec<crate::planning::Stage>,
    /// z, z′ and r of each plan.
    pub complexity: Vec<Complexity>,
}

impl ObjectResult {
    /// Whether most plans succeeded.
    pub fn succeeded(&self) -> bool {
        2 * self.successes > self.plans
    }
}

/// Sizes of one plan.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Complexity {
    /// Points on the surface.
    pub z: usize,
    /// Points the filter kept.
    pub z_valid: usize,
    /// C(z, 2) / C(z′, 2), when z′ ≥ 2.
    pub reduction: Option<f64>,
}

/// A picture of one object's plan.
#[derive(Debug, Clone, Serialize)]
pub struct Figure {
    /// File name, e.g. `figure-pan.svg`.
    pub file: String,
    /// The object.
    pub object: String,
    /// The SVG text.
    #[serde(skip)]
    pub svg: String,
}

/// A target of the issue, measured.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    /// What is measured.
    pub name: String,
    /// The target.
    pub target: String,
    /// The measured value.
    pub value: String,
    /// Whether the target is met.
    pub met: bool,
}

/// Everything `eval` measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The protocol.
    pub settings: EvalSettings,
    /// Table 1, in the order NN, DT, NB, CART.
    pub table1: Vec<ClassifierResult>,
    /// Examples in Table 1's data (good, bad).
    pub table1_examples: (usize, usize),
    /// Figure 3.
    pub curve: Vec<CurvePoint>,
    /// Leave one object out: geometric-only training, on the 16 geometric objects.
    pub loo_geometric: Vec<ObjectResult>,
    /// Leave one object out: mixed training, on all 24 objects.
    pub loo_mixed: Vec<ObjectResult>,
    /// Figures 7 and 8.
    pub figures: Vec<Figure>,
    /// 3D leave one object out, per hand and object.
    pub solids: Vec<three_d::SolidResult>,
    /// The targets, met or not.
    pub checks: Vec<Check>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Reports progress: the stage's name, units done, units in the stage.
pub type Progress<'a> = &'a mut dyn FnMut(&str, usize, usize);

/// Why `eval` could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The simulated operator found no grasp on too many draws of an object.
    #[error("the simulated operator found no grasp on {0}")]
    NoDemonstration(String),
    /// Training failed.
    #[error("training failed: {0}")]
    Training(#[from] crate::training::TrainingError),
    /// Planning failed.
    #[error("planning failed: {0}")]
    Planning(#[from] crate::planning::PlanError),
    /// Learning failed.
    #[error("learning failed: {0}")]
    Learning(#[from] crate::learning::LearningError),
    /// An object asked for is not among those given.
    #[error("no object named {0}")]
    UnknownObject(String),
}

/// A demonstration in the pool: the object drawn and the operator's contacts on it.
#[derive(Debug, Clone)]
struct Shown {
    shape: LibraryShape,
    contacts: Vec<usize>,
}

/// The hand of the experiments: the paper's two-jaw gripper (0–8 cm opening).
pub fn eval_hand() -> ParallelJaw {
    ParallelJaw::new(ParallelJawParams::EXAMPLE).expect("the example parameters are valid")
}

/// Runs the protocol.
///
/// # Errors
/// [`EvalError`] when the operator, training or planning fails (none should with the
/// library's objects).
pub fn run(settings: &EvalSettings, progress: Progress<'_>) -> Result<Report, EvalError> {
    let started = Instant::now();
    let hand = eval_hand();
    let operator = SimulatedOperator::default();
    let objects = LibraryObject::all();
    let mut rng = SplitMix64::new(settings.seed);

    // The pool: the operator's grasps on seeded draws of every object.
    let total = objects.len() * settings.variants_per_object;
    let mut pool: Vec<Vec<Shown>> = Vec::with_capacity(objects.len());
    for (k, &object) in objects.iter().enumerate() {
        let mut shown = Vec::new();
        let mut tries = 0;
        while shown.len() < settings.variants_per_object {
            tries += 1;
            if tries > 10 * settings.variants_per_object {
                return Err(EvalError::NoDemonstration(object.name().into()));
            }
            let shape = object.sample(&mut rng, settings.training_vertices);
            if let Some(d) = operator.demonstrate(&hand, &shape, &mut rng) {
                shown.push(Shown {
                    shape,
                    contacts: d.contacts,
                });
                progress(
                    "operator demonstrations",
                    k * settings.variants_per_object + shown.len(),
                    total,
                );
            }
        }
        pool.push(shown);
    }

    let (rows, labels) = table1_data(settings, &hand, &operator, &pool, &mut rng);
    let table1_examples = (
        labels.iter().filter(|&&l| l == 1).count(),
        labels.iter().filter(|&&l| l == 0).count(),
    );
    let table1 = cross_validation(settings, &rows, &labels, &mut rng, progress)?;
    let curve = learning_curve(settings, &rows, &labels, &mut rng, progress)?;

    let geometric: Vec<usize> = (0..objects.len())
        .filter(|&k| objects[k].category() == Category::Geometric)
        .collect();
    let all: Vec<usize> = (0..objects.len()).collect();
    let mut figures = Vec::new();
    let units = (geometric.len() + all.len()) * settings.loo_repetitions;
    let mut done = 0;
    let mut loo = |mix: &[usize], name: &str, figures: &mut Vec<Figure>| {
        let mut out = Vec::new();
        for &target in mix {
            let object = objects[target];
            // Operational objects are among those shown, as in the paper; geometric ones
            // are left out.
            let shown_from: Vec<usize> = if object.category() == Category::Operational {
                mix.to_vec()
            } else {
                mix.iter().copied().filter(|&k| k != target).collect()
            };
            let mut result = ObjectResult {
                object: object.name().into(),
                category: object.category(),
                training: name.into(),
                plans: 0,
                planned: 0,
                force_closure: 0,
                on_handle: 0,
                successes: 0,
                relaxed: 0,
                relaxed_successes: 0,
                filtered_force_closure: 0,
                empty_stages: Vec::new(),
                complexity: Vec::new(),
            };
            for rep in 0..settings.loo_repetitions {
                let examples = draw_examples(&pool, &shown_from, settings.loo_examples, &mut rng);
                let training = TrainingSettings {
                    seed: rng.next_u64(),
                    ..TrainingSettings::default()
                };
                let model = train(&hand, "default", &examples, &training)?;
                let planner = Planner::new(&model, &hand)?;
                let test = object.sample(&mut rng, settings.test_vertices);
                let input = ObjectInput {
                    contour: test.contour.clone(),
                    center_of_mass: None,
                };
                let plan = planner.plan(&input, &PlannerSettings::default())?;
                // Complexity is the strict pass's: a relaxed plan's z′ is a fixed share of z.
                let strict = plan.strict_stages.as_ref().unwrap_or(&plan.stages);
                score(&mut result, &plan, strict, &test);
                let with_filter = PlannerSettings {
                    require_force_closure: true,
                    ..PlannerSettings::default()
                };
                let filtered = planner.plan(&input, &with_filter)?;
                result.filtered_force_closure += usize::from(
                    filtered
                        .grasps
                        .first()
                        .is_some_and(|g| g.quality.force_closure),
                );
                let wanted = match object.category() {
                    Category::Geometric => name == "geometric",
                    Category::Operational => true,
                };
                if rep == 0 && wanted {
                    figures.push(figure(&planner, &input, &test, &plan)?);
                }
                done += 1;
                progress("leave one object out", done, units);
            }
            out.push(result);
        }
        Ok::<_, EvalError>(out)
    };
    let loo_geometric = loo(&geometric, "geometric", &mut figures)?;
    let loo_mixed = loo(&all, "mixed", &mut figures)?;
    let solids = three_d::leave_one_solid_out(settings, &mut rng, progress)?;

    let mut report = Report {
        settings: settings.clone(),
        table1,
        table1_examples,
        curve,
        loo_geometric,
        loo_mixed,
        figures,
        solids,
        checks: Vec::new(),
        seconds: started.elapsed().as_secs_f64(),
    };
    report.checks = report::checks(&report);
    Ok(report)
}

/// Table 1's data: the operator's good grasps and as many random bad ones on the same draws,
/// as global-feature rows (label 1 good, 0 bad). Objects are taken in turn.
fn table1_data(
    settings: &EvalSettings,
    hand: &dyn Hand,
    operator: &SimulatedOperator,
    pool: &[Vec<Shown>],
    rng: &mut SplitMix64,
) -> (Vec<Vec<f64>>, Vec<usize>) {
    let mut rows = Vec::new();
    let mut labels = Vec::new();
    let features = FeatureSettings::default();
    let mut k = 0;
    while labels.iter().filter(|&&l| l == 1).count() < settings.table1_good
        && k < 100 * settings.table1_good
    {
        let shown = &pool[k % pool.len()][(k / pool.len()) % pool[k % pool.len()].len()];
        k += 1;
        let Some(bad) = operator.bad_example(hand, &shown.shape, &shown.contacts, rng) else {
            continue;
        };
        let input = ObjectInput {
            contour: shown.shape.contour.clone(),
            center_of_mass: None,
        };
        let Ok(surface) =
            Surface::from_input(&input, &Sampling::Count(input.contour.len()), &features)
        else {
            continue;
        };
        let as_samples = |set: &[usize]| -> Option<Vec<usize>> {
            set.iter().map(|&c| surface.index_of_source(c)).collect()
        };
        let (Some(good), Some(bad)) = (as_samples(&shown.contacts), as_samples(&bad)) else {
            continue;
        };
        rows.push(surface.global_features(&good).values);
        labels.push(1);
        rows.push(surface.global_features(&bad).values);
        labels.push(0);
    }
    (rows, labels)
}

/// The classifiers of Table 1, by name, in order.
const CLASSIFIERS: [&str; 4] = ["NN", "DT (C4.5)", "NB", "CART"];

/// The paper's Table 1 (mean %, deviation) for the classifiers it reports.
fn paper_figure(name: &str) -> Option<(f64, f64)> {
    match name {
        "NN" => Some((94.57, 0.86)),
        "DT (C4.5)" => Some((91.25, 0.96)),
        "NB" => Some((79.0, 1.73)),
        _ => None,
    }
}

/// Accuracy of each classifier, trained on `train` rows and tested on `test` rows.
fn accuracies(
    rows: &[Vec<f64>],
    labels: &[usize],
    train: &[usize],
    test: &[usize],
) -> Result<[f64; 4], EvalError> {
    let tr: Vec<Vec<f64>> = train.iter().map(|&i| rows[i].clone()).collect();
    let ty: Vec<usize> = train.iter().map(|&i| labels[i]).collect();
    let nn = NearestNeighbour::fit(&tr, &ty);
    let nb = GaussianNaiveBayes::fit(&tr, &ty, 2);
    let cart = Cart::fit(&tr, &ty, 2, 2);
    let d = rows.first().map_or(0, Vec::len);
    let attributes = (0..d)
        .map(|j| Attribute::continuous(format!("f{j}")))
        .collect();
    let mut data = Dataset::new(attributes, vec!["bad".into(), "good".into()])?;
    for (r, &l) in tr.iter().zip(&ty) {
        data.push(r, l)?;
    }
    let tree = DecisionTree::fit(&C45Params::default(), &data)?;
    let mut right = [0usize; 4];
    for &i in test {
        let x = &rows[i];
        let predicted = [
            nn.predict(x),
            tree.predict_class(x),
            nb.predict(x),
            cart.predict(x),
        ];
        for (r, p) in right.iter_mut().zip(predicted) {
            *r += usize::from(p == labels[i]);
        }
    }
    let n = test.len().max(1) as f64;
    Ok(right.map(|r| r as f64 / n))
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// Table 1: per repetition, the accuracy pooled over 10 stratified folds; mean and deviation
/// over the repetitions.
fn cross_validation(
    settings: &EvalSettings,
    rows: &[Vec<f64>],
    labels: &[usize],
    rng: &mut SplitMix64,
    progress: Progress<'_>,
) -> Result<Vec<ClassifierResult>, EvalError> {
    let mut per_rep: Vec<[f64; 4]> = Vec::new();
    for rep in 0..settings.cv_repetitions {
        let folds = stratified_folds(labels, 10, rng);
        let mut right = [0.0; 4];
        for f in 0..10 {
            let train: Vec<usize> = (0..rows.len()).filter(|&i| folds[i] != f).collect();
            let test: Vec<usize> = (0..rows.len()).filter(|&i| folds[i] == f).collect();
            let acc = accuracies(rows, labels, &train, &test)?;
            for (r, a) in right.iter_mut().zip(acc) {
                *r += a * test.len() as f64;
            }
        }
        per_rep.push(right.map(|r| r / rows.len() as f64));
        progress(
            "table 1: 10-fold cross-validation",
            rep + 1,
            settings.cv_repetitions,
        );
    }
    Ok(CLASSIFIERS
        .iter()
        .enumerate()
        .map(|(c, name)| {
            let v: Vec<f64> = per_rep.iter().map(|r| r[c]).collect();
            let (mean, std) = mean_std(&v);
            ClassifierResult {
                name: (*name).into(),
                mean,
                std,
                paper: paper_figure(name),
            }
        })
        .collect())
}

/// Figure 3: for each size, a stratified random training set of that size, tested on the
/// rest; mean over the repetitions.
fn learning_curve(
    settings: &EvalSettings,
    rows: &[Vec<f64>],
    labels: &[usize],
    rng: &mut SplitMix64,
    progress: Progress<'_>,
) -> Result<Vec<CurvePoint>, EvalError> {
    let mut out = Vec::new();
    let sizes: Vec<usize> = settings
        .curve_sizes
        .iter()
        .copied()
        .filter(|&s| s >= 4 && s < rows.len())
        .collect();
    let total = sizes.len() * settings.curve_repetitions;
    for (k, &size) in sizes.iter().enumerate() {
        let mut sum = [0.0; 4];
        for rep in 0..settings.curve_repetitions {
            let mut good: Vec<usize> = (0..rows.len()).filter(|&i| labels[i] == 1).collect();
            let mut bad: Vec<usize> = (0..rows.len()).filter(|&i| labels[i] == 0).collect();
            rng.shuffle(&mut good);
            rng.shuffle(&mut bad);
            let half = size / 2;
            let mut train: Vec<usize> = good[..half.min(good.len())].to_vec();
            train.extend_from_slice(&bad[..(size - half).min(bad.len())]);
            let mut in_train = vec![false; rows.len()];
            for &i in &train {
                in_train[i] = true;
            }
            let test: Vec<usize> = (0..rows.len()).filter(|&i| !in_train[i]).collect();
            let acc = accuracies(rows, labels, &train, &test)?;
            for (s, a) in sum.iter_mut().zip(acc) {
                *s += a;
            }
            progress(
                "figure 3: accuracy against examples",
                k * settings.curve_repetitions + rep + 1,
                total,
            );
        }
        out.push(CurvePoint {
            examples: size,
            accuracy: sum.map(|s| s / settings.curve_repetitions as f64).to_vec(),
        });
    }
    Ok(out)
}

/// `count` examples drawn at random from the pool entries of `objects` (an object may come
/// up more than once, as in the paper), ids 1, 2, ….
fn draw_examples(
    pool: &[Vec<Shown>],
    objects: &[usize],
    count: usize,
    rng: &mut SplitMix64,
) -> Vec<TrainingExample> {
    let mut entries: Vec<(usize, usize)> = objects
        .iter()
        .flat_map(|&o| (0..pool[o].len()).map(move |v| (o, v)))
        .collect();
    rng.shuffle(&mut entries);
    entries
        .iter()
        .cycle()
        .take(count)
        .enumerate()
        .map(|(k, &(o, v))| {
            let shown = &pool[o][v];
            TrainingExample {
                id: k as i64 + 1,
                object: ObjectInput {
                    contour: shown.shape.contour.clone(),
                    center_of_mass: None,
                }
                .into(),
                contacts: shown.contacts.clone(),
                joints: None,
                label: Label::Good,
                task: "default".into(),
            }
        })
        .collect()
}

fn score(result: &mut ObjectResult, plan: &Plan, strict: &StageCounts, test: &LibraryShape) {
    result.plans += 1;
    result.complexity.push(Complexity {
        z: strict.points,
        z_valid: strict.valid_points,
        reduction: strict.reduction,
    });
    let Some(grasp) = plan.grasps.first() else {
        if let Some(r) = &plan.reason {
            result.empty_stages.push(r.stage);
        }
        return;
    };
    result.planned += 1;
    result.relaxed += usize::from(plan.relaxed.is_some());
    let fc = grasp.quality.force_closure;
    let handle = grasp.contacts.iter().all(|c| test.on_handle(c.input_index));
    result.force_closure += usize::from(fc);
    result.on_handle += usize::from(handle && test.handle.is_some());
    let ok = match test.object.category() {
        Category::Geometric => fc,
        Category::Operational => handle,
    };
    result.successes += usize::from(ok);
    result.relaxed_successes += usize::from(ok && plan.relaxed.is_some());
}

/// The three panels of Figures 7 and 8 for one plan.
fn figure(
    planner: &Planner<'_>,
    input: &ObjectInput,
    test: &LibraryShape,
    plan: &Plan,
) -> Result<Figure, EvalError> {
    let settings = PlannerSettings::default();
    let surface = planner.surface(input)?;
    // The panels show the pass the grasp came from.
    let relaxed = plan.relaxed.is_some();
    let filtered = if relaxed {
        planner.relaxed_point_filter(&surface, &settings)
    } else {
        planner.point_filter(&surface, true, settings.point_threshold)
    };
    let sets = planner.set_enumeration(&surface, &filtered.valid, settings.max_sets);
    let point = |i: usize| {
        let p = surface.point(i);
        [p[0], p[1]]
    };
    let admitted: Vec<[[f64; 2]; 2]> = if relaxed {
        sets.sets
            .chunks_exact(2)
            .map(|s| [point(s[0]), point(s[1])])
            .collect()
    } else {
        planner
            .set_selection(&surface, &sets.sets, &settings, None)
            .ranked
            .iter()
            .map(|r| [point(sets.sets[2 * r.set]), point(sets.sets[2 * r.set + 1])])
            .collect()
    };
    let valid: Vec<[f64; 2]> = filtered.valid.iter().map(|&i| point(i)).collect();
    let chosen: Vec<[f64; 2]> = plan
        .grasps
        .first()
        .map(|g| {
            g.contacts
                .iter()
                .map(|c| [c.point[0], c.point[1]])
                .collect()
        })
        .unwrap_or_default();
    let handle: Vec<[f64; 2]> = (0..test.contour.len())
        .filter(|&i| test.on_handle(i))
        .map(|i| test.contour[i])
        .collect();
    let name = test.object.name();
    Ok(Figure {
        file: format!("figure-{name}.svg"),
        object: name.into(),
        svg: svg::three_panels(
            &if relaxed {
                format!("{name} (relaxed)")
            } else {
                name.to_string()
            },
            &test.contour,
            &handle,
            &valid,
            &admitted,
            &chosen,
        ),
    })
}

pub use report::{markdown, write_report};

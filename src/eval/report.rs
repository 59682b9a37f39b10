//! The report: Markdown for people, JSON for programs, SVG pictures.

use super::{Category, Check, ObjectResult, Report, svg};
use crate::sim::THREE_FINGER_SCALE;
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn pct(v: f64) -> String {
    format!("{:.2}", 100.0 * v)
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Objects that succeeded in most of their plans, and how many objects there were.
pub(super) fn object_successes(results: &[ObjectResult], category: Category) -> (usize, usize) {
    let of: Vec<&ObjectResult> = results.iter().filter(|r| r.category == category).collect();
    (of.iter().filter(|r| r.succeeded()).count(), of.len())
}

/// The targets, measured.
pub(super) fn checks(report: &Report) -> Vec<Check> {
    let mut out = Vec::new();
    for (name, index) in [("NN", 0), ("DT (C4.5)", 1)] {
        if let Some(r) = report.table1.get(index) {
            out.push(Check {
                name: format!("Table 1: {name} accuracy"),
                target: "≥ 90 %".into(),
                value: format!("{} %", pct(r.mean)),
                met: r.mean >= 0.9,
            });
        }
    }
    let (g, gn) = object_successes(&report.loo_geometric, Category::Geometric);
    out.push(Check {
        name: "leave one object out, geometric training: geometric objects".into(),
        target: "≥ 90 % of the objects".into(),
        value: format!("{g} of {gn}"),
        met: gn > 0 && g as f64 >= 0.9 * gn as f64,
    });
    let (mg, mgn) = object_successes(&report.loo_mixed, Category::Geometric);
    out.push(Check {
        name: "leave one object out, mixed training: geometric objects".into(),
        target: "≥ 90 % of the objects".into(),
        value: format!("{mg} of {mgn}"),
        met: mgn > 0 && mg as f64 >= 0.9 * mgn as f64,
    });
    let (o, on) = object_successes(&report.loo_mixed, Category::Operational);
    out.push(Check {
        name: "leave one object out, mixed training: operational objects on the handle".into(),
        target: "≥ 6 of 8".into(),
        value: format!("{o} of {on}"),
        met: o >= 6,
    });
    for (hand, label, share) in [
        ("parallel_jaw", "3D parallel jaw", 0.85),
        ("three_finger", "three-finger hand", 0.80),
    ] {
        let (f, n) = super::three_d::force_closure_share(&report.solids, hand);
        out.push(Check {
            name: format!("3D leave one object out: {label} plans that are force closure"),
            target: format!("≥ {:.0} %", share * 100.0),
            value: format!("{f} of {n}"),
            met: n > 0 && f as f64 >= share * n as f64,
        });
    }
    out
}

/// Plan-level counts of a mix for one category.
struct PlanRates {
    successes: usize,
    strict_successes: usize,
    filtered_force_closure: usize,
    plans: usize,
}

fn plan_rates(results: &[ObjectResult], category: Category) -> PlanRates {
    let mut rates = PlanRates {
        successes: 0,
        strict_successes: 0,
        filtered_force_closure: 0,
        plans: 0,
    };
    for r in results.iter().filter(|r| r.category == category) {
        rates.successes += r.successes;
        rates.strict_successes += r.successes - r.relaxed_successes;
        rates.filtered_force_closure += r.filtered_force_closure;
        rates.plans += r.plans;
    }
    rates
}

fn loo_table(out: &mut String, results: &[ObjectResult]) {
    let _ = writeln!(
        out,
        "| object | category | plans | a grasp | of which relaxed | force closure | both on handle | success | of which relaxed | no grasp: stage | force closure, filter on |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        let handle = match r.category {
            Category::Operational => r.on_handle.to_string(),
            Category::Geometric => "—".into(),
        };
        let empty: Vec<String> = r.empty_stages.iter().map(|s| format!("{s:?}")).collect();
        let _ = writeln!(
            out,
            "| {} | {:?} | {} | {} | {} | {} | {} | {} of {}{} | {} | {} | {} |",
            r.object,
            r.category,
            r.plans,
            r.planned,
            r.relaxed,
            r.force_closure,
            handle,
            r.successes,
            r.plans,
            if r.succeeded() { "" } else { " ✗" },
            r.relaxed_successes,
            empty.join(", "),
            r.filtered_force_closure
        );
    }
    for category in [Category::Geometric, Category::Operational] {
        let r = plan_rates(results, category);
        let n = r.plans;
        if n > 0 {
            let pct = |k: usize| 100.0 * k as f64 / n as f64;
            let _ = writeln!(
                out,
                "\n{category:?} objects: {} of {n} plans succeeded ({:.0} %; {} of them, {:.0} %, without the relaxed pass); with the force-closure filter on, {} of {n} first grasps are force closure ({:.0} %).",
                r.successes,
                pct(r.successes),
                r.strict_successes,
                pct(r.strict_successes),
                r.filtered_force_closure,
                pct(r.filtered_force_closure)
            );
        }
    }
}

/// The report as Markdown (pictures referenced by file name).
pub fn markdown(report: &Report) -> String {
    let mut out = String::new();
    let s = &report.settings;
    let _ = writeln!(out, "# grasp-synth eval\n");
    let _ = writeln!(
        out,
        "Seed {}, {} demonstrations per object, {} cross-validation repetitions, {} leave-one-object-out models per object and mix; {:.0} s. Hand: parallel jaw, 0–8 cm opening, 1 cm pads; μ = 0.5.\n",
        s.seed, s.variants_per_object, s.cv_repetitions, s.loo_repetitions, report.seconds
    );
    targets(&mut out, report);
    table_1(&mut out, report);
    figure_3(&mut out, report);
    leave_one_object_out(&mut out, report);
    complexity(&mut out, report);
    figures_7_and_8(&mut out, report);
    solids_3d(&mut out, report);
    out
}

/// The targets and whether each is met.
fn targets(out: &mut String, report: &Report) {
    let _ = writeln!(out, "## Targets\n");
    let _ = writeln!(out, "| check | target | measured | met |");
    let _ = writeln!(out, "|---|---|---|---|");
    for c in &report.checks {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            c.name,
            c.target,
            c.value,
            if c.met { "yes" } else { "**no**" }
        );
    }
}

/// Part 1: Table 1, classifying grasps.
fn table_1(out: &mut String, report: &Report) {
    let s = &report.settings;
    let _ = writeln!(out, "\n## 1. Table 1: classifying grasps\n");
    let _ = writeln!(
        out,
        "{} good grasps by the simulated operator and {} random reachable bad ones (rejected when close to the good grasp), described by their global features (d_ref and α at four scales); stratified 10-fold cross-validation repeated {} times; accuracy pooled over the folds of a repetition, mean ± standard deviation over the repetitions.\n",
        report.table1_examples.0, report.table1_examples.1, s.cv_repetitions
    );
    let _ = writeln!(out, "| classifier | ours (%) | σ | paper (%) | σ |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    for r in &report.table1 {
        let (pm, ps) = r.paper.map_or(("—".into(), "—".into()), |(m, d)| {
            (format!("{m:.2}"), format!("{d:.2}"))
        });
        let _ = writeln!(
            out,
            "| {} | {} | {} | {pm} | {ps} |",
            r.name,
            pct(r.mean),
            pct(r.std)
        );
    }
    let _ = writeln!(
        out,
        "\nThe paper also reports an MLP (88.70 ± 1.38) and an RBF network (83.19 ± 2.24); they are not run here. CART (Gini, unpruned) is our extra baseline."
    );
}

/// Part 2: Figure 3, accuracy against training examples.
fn figure_3(out: &mut String, report: &Report) {
    let _ = writeln!(
        out,
        "\n## 2. Figure 3: accuracy against training examples\n"
    );
    let _ = writeln!(out, "![Figure 3](figure3.svg)\n");
    let names: Vec<&str> = report.table1.iter().map(|r| r.name.as_str()).collect();
    let _ = writeln!(out, "| examples | {} |", names.join(" | "));
    let _ = writeln!(out, "|---|{}", "---|".repeat(names.len()));
    for p in &report.curve {
        let cells: Vec<String> = p.accuracy.iter().map(|&a| pct(a)).collect();
        let _ = writeln!(out, "| {} | {} |", p.examples, cells.join(" | "));
    }
}

/// Part 3: leave one object out.
fn leave_one_object_out(out: &mut String, report: &Report) {
    let s = &report.settings;
    let _ = writeln!(out, "\n## 3. Leave one object out\n");
    let _ = writeln!(
        out,
        "Each model is trained on {} operator examples drawn from the other objects (an operational object is among those shown, as in the paper) and plans on a new draw of the object. Success: force closure for a geometric object; both contacts on the handle for an operational one. An object succeeds when most of its plans do (✗ marks the others). \"Relaxed\": the strict pass found nothing and the planner's relaxed pass (`PlannerSettings::relax`, on by default) gave the grasp. The last column is beyond the paper: the same models with the analytic force-closure filter on.\n",
        s.loo_examples
    );
    let (g, gn) = object_successes(&report.loo_geometric, Category::Geometric);
    let _ = writeln!(out, "### Geometric objects only — {g} of {gn} objects\n");
    loo_table(out, &report.loo_geometric);
    let (mg, mgn) = object_successes(&report.loo_mixed, Category::Geometric);
    let (o, on) = object_successes(&report.loo_mixed, Category::Operational);
    let _ = writeln!(
        out,
        "\n### Mixed training — geometric {mg} of {mgn}, operational {o} of {on}\n"
    );
    loo_table(out, &report.loo_mixed);
}

/// Part 4: complexity, z and z′ per object.
fn complexity(out: &mut String, report: &Report) {
    let _ = writeln!(out, "\n## 4. Complexity\n");
    let _ = writeln!(
        out,
        "Per object, medians over its plans in both mixes: z points, z′ after the point filter, z/z′, and r = C(z, 2) / C(z′, 2). The paper reports 10 to 100 times fewer points after the filter.\n"
    );
    let _ = writeln!(out, "| object | z | z′ | z/z′ | r |");
    let _ = writeln!(out, "|---|---|---|---|---|");
    let mut ratios = Vec::new();
    let mut reductions = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    for r in report.loo_geometric.iter().chain(&report.loo_mixed) {
        if !names.contains(&r.object.as_str()) {
            names.push(&r.object);
        }
    }
    for name in names {
        let plans: Vec<_> = report
            .loo_geometric
            .iter()
            .chain(&report.loo_mixed)
            .filter(|r| r.object == name)
            .flat_map(|r| r.complexity.iter())
            .collect();
        let mut z: Vec<f64> = plans.iter().map(|c| c.z as f64).collect();
        let mut zv: Vec<f64> = plans.iter().map(|c| c.z_valid as f64).collect();
        let mut ratio: Vec<f64> = plans
            .iter()
            .filter(|c| c.z_valid > 0)
            .map(|c| c.z as f64 / c.z_valid as f64)
            .collect();
        let mut red: Vec<f64> = plans.iter().filter_map(|c| c.reduction).collect();
        let (mz, mzv, mr, mred) = (
            median(&mut z),
            median(&mut zv),
            median(&mut ratio),
            median(&mut red),
        );
        ratios.push(mr);
        reductions.push(mred);
        let _ = writeln!(out, "| {name} | {mz:.0} | {mzv:.0} | {mr:.1} | {mred:.1} |");
    }
    let range = |v: &[f64]| {
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let (rlo, rhi) = range(&ratios);
    let (dlo, dhi) = range(&reductions);
    let median_ratio = median(&mut ratios.clone());
    let _ = writeln!(
        out,
        "\nOver the objects: z/z′ median {median_ratio:.1} (range {rlo:.1}–{rhi:.1}); r median {:.1} (range {dlo:.1}–{dhi:.1}).",
        median(&mut reductions.clone())
    );
    if median_ratio < 10.0 {
        let _ = writeln!(
            out,
            "\nThis is **short of the paper's 10 to 100 times fewer points**: step 1 keeps a point when the tree gives it a probability of at least 0.3 (`PlannerSettings::point_threshold`), which keeps more points on objects the model never saw; a relaxed plan keeps a quarter of them."
        );
    }
}

/// Part 5: Figures 7 and 8.
fn figures_7_and_8(out: &mut String, report: &Report) {
    let _ = writeln!(out, "\n## 5. Figures 7 and 8\n");
    let _ = writeln!(
        out,
        "Per object, the first plan (geometric objects: geometric training; operational: mixed): the valid points of step 1, the sets step 3's tree admitted, the chosen grasp. The handle region is drawn in yellow.\n"
    );
    for f in &report.figures {
        let _ = writeln!(out, "![{}]({})\n", f.object, f.file);
    }
}

/// Part 6: 3D, leave one object out.
fn solids_3d(out: &mut String, report: &Report) {
    let s = &report.settings;
    let _ = writeln!(out, "\n## 6. 3D: leave one object out\n");
    let _ = writeln!(
        out,
        "Beyond the paper. Per hand and object: a model trained on {} scripted grasps (the best ε of random reachable force-closure sets, judged on the true normals) on each of the other objects, {} plans on new draws of the one left out ({} points, sizes ±20 %, random pose, 0.5 mm noise, every other draw a single-view partial cloud). The objects are the four solids (for the three-finger hand {THREE_FINGER_SCALE} times as large) and, in the full protocol, a torus, a mug, a pan, a bottle and a hammer at their real sizes. A plan counts as force closure when its first grasp is on the true object: every contact within {:.0} mm of the whole noise-free surface (a contact mirrored onto a hidden side that is not there fails) and force closure with the true normals and center of mass. The planner's own verdict (on its estimated normals and mirrored points) is beside. A single view's hidden side is mirrored through the given center of mass, except where the camera would have seen it (`mirror_hidden_side`, on by default). The operator and the count ignore handles.\n",
        s.solid_examples,
        s.solid_plans,
        s.solid_points,
        crate::sim::solids::TRUTH_TOLERANCE * 1e3
    );
    let _ = writeln!(
        out,
        "| hand | object left out | examples | plans | with a grasp | force closure | of them single-view | by the planner's verdict | a contact mirrored | relaxed | median ms | force closure with `require_force_closure` |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &report.solids {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} | {} |",
            r.hand,
            r.solid,
            r.examples,
            r.plans,
            r.planned,
            r.force_closure,
            r.force_closure_single_view,
            r.estimated_force_closure,
            r.on_mirrored,
            r.relaxed,
            r.median_ms,
            r.required_force_closure
        );
    }
    for hand in ["parallel_jaw", "three_finger"] {
        let of: Vec<_> = report.solids.iter().filter(|r| r.hand == hand).collect();
        let full: usize = of.iter().map(|r| r.plans.div_ceil(2)).sum();
        let full_fc: usize = of
            .iter()
            .map(|r| r.force_closure - r.force_closure_single_view)
            .sum();
        let single: usize = of.iter().map(|r| r.plans / 2).sum();
        let single_fc: usize = of.iter().map(|r| r.force_closure_single_view).sum();
        let _ = writeln!(
            out,
            "\n{hand}: force closure on {full_fc} of {full} full clouds, {single_fc} of {single} single views."
        );
    }
    let _ = writeln!(
        out,
        "\nA single view shows one side: of a box at most three faces, meeting at a corner, no two of which face each other; of a pan its top or its bottom. Few grasps of the visible points alone are force closure; mirrored through the center of mass, the box, cylinder, sphere, ellipsoid and torus are whole again, the mug, pan, bottle and hammer only roughly."
    );
}

/// Writes `report.md`, `report.json`, `figure3.svg` and the per-object figures into `dir`
/// (created if missing); returns the paths written.
///
/// # Errors
/// When a file cannot be written.
pub fn write_report(report: &Report, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    let mut put = |name: &str, text: &str| -> std::io::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text)?;
        written.push(path);
        Ok(())
    };
    put("report.md", &markdown(report))?;
    let json = serde_json::to_string_pretty(report).map_err(std::io::Error::other)?;
    put("report.json", &json)?;
    let x: Vec<usize> = report.curve.iter().map(|p| p.examples).collect();
    let series: Vec<(String, Vec<f64>)> = report
        .table1
        .iter()
        .enumerate()
        .map(|(k, r)| {
            (
                r.name.clone(),
                report.curve.iter().map(|p| p.accuracy[k]).collect(),
            )
        })
        .collect();
    let lowest = series
        .iter()
        .flat_map(|(_, v)| v.iter().copied())
        .fold(1.0_f64, f64::min);
    let y_min = ((lowest - 0.02) * 20.0).floor() / 20.0;
    put(
        "figure3.svg",
        &svg::line_plot(
            "Figure 3: accuracy against training examples",
            &x,
            &series,
            y_min.clamp(0.0, 0.9),
        ),
    )?;
    for f in &report.figures {
        put(&f.file, &f.svg)?;
    }
    Ok(written)
}

//! `grasp-synth eval --quick` and `grasp-synth demo`, run as a user runs them.

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("grasp-synth-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn eval_quick_writes_a_report_with_all_six_parts_and_numbers_in_range() {
    let out = temp_dir("eval");
    let status = Command::new(env!("CARGO_BIN_EXE_grasp-synth"))
        .args(["eval", "--quick", "--seed", "3", "--out"])
        .arg(&out)
        .status()
        .expect("the binary runs");
    assert!(status.success());

    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for part in [
        "## 1. Table 1",
        "## 2. Figure 3",
        "## 3. Leave one object out",
        "## 4. Complexity",
        "## 5. Figures 7 and 8",
        "## 6. 3D: leave one object out",
        "| DT (C4.5) |",
        "91.25",
    ] {
        assert!(md.contains(part), "report.md lacks {part:?}");
    }
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();

    // 1. Table 1: four classifiers, accuracies in [0, 1]; both the paper's choices well above
    // chance on this easy split of good grasps against random ones.
    let table = report["table1"].as_array().unwrap();
    assert_eq!(table.len(), 4);
    for row in table {
        let mean = row["mean"].as_f64().unwrap();
        let std = row["std"].as_f64().unwrap();
        assert!(
            (0.0..=1.0).contains(&mean) && (0.0..0.5).contains(&std),
            "{row}"
        );
    }
    assert!(table[0]["mean"].as_f64().unwrap() > 0.8, "NN: {}", table[0]);
    assert!(
        table[1]["mean"].as_f64().unwrap() > 0.8,
        "C4.5: {}",
        table[1]
    );
    assert_eq!(report["table1_examples"][0], report["table1_examples"][1]);

    // 2. Figure 3: the sizes asked for, four accuracies each, and the plot.
    let curve = report["curve"].as_array().unwrap();
    assert_eq!(curve.len(), 5);
    assert!(
        curve
            .iter()
            .all(|p| p["accuracy"].as_array().unwrap().len() == 4)
    );
    let plot = std::fs::read_to_string(out.join("figure3.svg")).unwrap();
    assert!(plot.starts_with("<svg") && plot.matches("<polyline").count() == 4);

    // 3 and 4. Leave one object out: 16 geometric objects, then all 24; sizes consistent.
    let geometric = report["loo_geometric"].as_array().unwrap();
    let mixed = report["loo_mixed"].as_array().unwrap();
    assert_eq!(geometric.len(), 16);
    assert_eq!(mixed.len(), 24);
    for r in geometric.iter().chain(mixed) {
        let plans = r["plans"].as_u64().unwrap();
        assert!(r["successes"].as_u64().unwrap() <= r["planned"].as_u64().unwrap());
        assert!(r["planned"].as_u64().unwrap() <= plans);
        for c in r["complexity"].as_array().unwrap() {
            let (z, zv) = (c["z"].as_u64().unwrap(), c["z_valid"].as_u64().unwrap());
            assert!(zv <= z && z >= 200, "{c}");
            if let Some(r) = c["reduction"].as_f64() {
                assert!(r >= 1.0);
            }
        }
    }
    // Most geometric plans succeed even in the quick protocol.
    let ok: u64 = geometric
        .iter()
        .map(|r| r["successes"].as_u64().unwrap())
        .sum();
    assert!(ok >= 10, "{ok} of 16 geometric plans");
    let checks = report["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 7);

    // 5. One three-panel figure per object.
    let figures = report["figures"].as_array().unwrap();
    assert_eq!(figures.len(), 24);
    for f in figures {
        let svg = std::fs::read_to_string(out.join(f["file"].as_str().unwrap())).unwrap();
        assert!(svg.starts_with("<svg") && svg.matches("<polygon").count() == 3);
        assert!(md.contains(f["file"].as_str().unwrap()));
    }

    // 6. 3D: both hands on each of the four solids left out, counts consistent; the jaw
    // grasps most of them.
    let solids = report["solids"].as_array().unwrap();
    assert_eq!(solids.len(), 8);
    let mut jaw_planned = 0;
    for r in solids {
        let n = |k: &str| r[k].as_u64().unwrap();
        assert_eq!(n("plans"), 2, "{r}");
        assert!(n("force_closure") <= n("planned") && n("planned") <= n("plans"));
        assert!(n("examples") >= 6, "{r}");
        if r["hand"] == "parallel_jaw" {
            jaw_planned += n("planned");
        }
    }
    assert!(
        jaw_planned >= 6,
        "{jaw_planned} of 8 jaw plans found a grasp"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn demo_stores_a_trained_hand_once() {
    let dir = temp_dir("demo");
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("demo.db");
    let run = || {
        let out = Command::new(env!("CARGO_BIN_EXE_grasp-synth"))
            .args(["demo", "--database"])
            .arg(&db)
            .output()
            .expect("the binary runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let first = run();
    assert!(
        first.contains("stored hand 'demo-jaw' with 48 examples and model version 1"),
        "{first}"
    );
    let second = run();
    assert!(second.contains("exists"), "{second}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The real-mesh part on four of the committed objects (the full set runs from
/// `grasp-synth eval --real`): every row is there, its counts are consistent, and the 3D
/// jaw plans on full clouds of real objects.
#[test]
fn the_real_mesh_part_runs_on_a_subset_of_the_objects() {
    use grasp_synth::eval::real::{RealSettings, leave_one_real_object_out, real_markdown};
    use grasp_synth::sim::mesh::{load_objects, objects_dir};
    let all = load_objects(&objects_dir()).unwrap();
    let objects: Vec<_> = all
        .into_iter()
        .filter(|o| ["can", "milk", "ycb_tuna_fish_can", "bread"].contains(&o.name.as_str()))
        .collect();
    assert_eq!(objects.len(), 4);
    let settings = RealSettings {
        examples_per_object: 3,
        plans: 1,
        full_points: 1500,
        view_points: 1500,
        three_finger: false,
        ..RealSettings::full(7)
    };
    let report = leave_one_real_object_out(&objects, &settings, &mut |_, _, _| {}).unwrap();
    assert_eq!(report.rows.len(), 4 * 3);
    for r in &report.rows {
        assert_eq!(r.plans, 1, "{r:?}");
        assert!(r.flagged_true <= r.flagged && r.flagged <= r.planned && r.planned <= r.plans);
        assert!(r.force_closure <= r.planned && r.strict <= r.planned);
    }
    let full_planned: usize = report
        .rows
        .iter()
        .filter(|r| r.mode == "full")
        .map(|r| r.planned)
        .sum();
    assert!(full_planned >= 3, "{}", real_markdown(&report));
    assert!(real_markdown(&report).contains("| view+com |"));
}

use super::text::*;
use super::*;
use proptest::prelude::*;

fn golf() -> Dataset {
    let mut d = Dataset::new(
        vec![
            Attribute::discrete("outlook", &["sunny", "overcast", "rain"]),
            Attribute::continuous("temperature"),
            Attribute::continuous("humidity"),
            Attribute::discrete("windy", &["true", "false"]),
        ],
        vec!["Play".into(), "Don't Play".into()],
    )
    .unwrap();
    let rows: [(f64, f64, f64, f64, usize); 14] = [
        (0., 75., 70., 0., 0),
        (0., 80., 90., 0., 1),
        (0., 85., 85., 1., 1),
        (0., 72., 95., 1., 1),
        (0., 69., 70., 1., 0),
        (1., 72., 90., 0., 0),
        (1., 83., 78., 1., 0),
        (1., 64., 65., 0., 0),
        (1., 81., 75., 1., 0),
        (2., 71., 80., 0., 1),
        (2., 65., 70., 0., 1),
        (2., 75., 80., 1., 0),
        (2., 68., 80., 1., 0),
        (2., 70., 96., 1., 0),
    ];
    for (o, t, h, w, c) in rows {
        d.push(&[o, t, h, w], c).unwrap();
    }
    d
}

const GOLF_TREE: &str = "\
outlook = sunny:
|   humidity <= 75 : Play (2.0)
|   humidity > 75 : Don't Play (3.0)
outlook = overcast: Play (4.0)
outlook = rain:
|   windy = true: Don't Play (2.0)
|   windy = false: Play (3.0)
";

fn unpruned() -> C45Params {
    C45Params {
        prune: false,
        ..C45Params::default()
    }
}

/// Splits and classes only, to compare trees whose counts differ.
fn shape(tree: &DecisionTree) -> Vec<(Split, usize)> {
    tree.nodes()
        .iter()
        .map(|n| (n.split.clone(), n.class))
        .collect()
}

/// Deterministic xorshift for test data.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn noisy(n: usize, seed: u64, unknown_rate: f64) -> Dataset {
    let mut rng = Rng(seed);
    let mut d = Dataset::new(
        vec![
            Attribute::continuous("a"),
            Attribute::continuous("b"),
            Attribute::discrete("c", &["x", "y", "z"]),
        ],
        vec!["no".into(), "yes".into()],
    )
    .unwrap();
    for _ in 0..n {
        let a = (rng.next() * 100.0).round() / 100.0;
        let b = (rng.next() * 100.0).round() / 100.0;
        let c = (rng.next() * 3.0).floor().min(2.0);
        let mut class = usize::from(a + 0.3 * c > b + 0.2);
        if rng.next() < 0.15 {
            class = 1 - class;
        }
        let mut row = [a, b, c];
        for v in &mut row {
            if rng.next() < unknown_rate {
                *v = f64::NAN;
            }
        }
        d.push(&row, class).unwrap();
    }
    d
}

#[test]
fn confidence_coefficient_for_cf_025_is_0_6925() {
    assert!((confidence_z(0.25) - 0.6925).abs() < 1e-12);
    assert!((confidence_z(0.25).powi(2) - 0.47956).abs() < 1e-5);
    assert_eq!(confidence_z(0.001), 3.09);
}

#[test]
fn add_errs_matches_the_release_8_check_values() {
    let cases = [
        (2.0, 0.0, 0.500, 1e-3),
        (3.0, 0.0, 0.370, 1e-3),
        (4.0, 0.0, 0.2929, 1e-4),
        (6.0, 0.0, 0.2063, 1e-4),
        (9.0, 0.0, 0.1428, 1e-4),
        (16.0, 1.0, 0.1567, 1e-4),
        (14.0, 5.0, 0.4854, 1e-4),
    ];
    for (n, e, u, tolerance) in cases {
        let got = (e + add_errs(n, e, 0.25)) / n;
        assert!(
            (got - u).abs() <= tolerance / 2.0 + 1e-9,
            "U({n},{e}) = {got}, expected {u}"
        );
    }
    // The interpolated and the "almost all wrong" branches.
    let v0 = add_errs(10.0, 0.0, 0.25);
    let v1 = add_errs(10.0, 1.0, 0.25);
    assert!((add_errs(10.0, 0.5, 0.25) - (v0 + 0.5 * (v1 - v0))).abs() < 1e-12);
    assert!((add_errs(4.0, 3.6, 0.25) - 0.67 * 0.4).abs() < 1e-12);
}

#[test]
fn fast_paths_agree_with_predict() {
    let data = golf();
    let tree = DecisionTree::fit(&C45Params::default(), &data).unwrap();
    let mut rows: Vec<Vec<f64>> = (0..data.len()).map(|i| data.row(i).to_vec()).collect();
    rows.push(vec![0.0, f64::NAN, f64::NAN, 1.0]);
    rows.push(vec![f64::NAN, 70.0, 90.0, f64::NAN]);
    for x in &rows {
        let p = tree.predict(x);
        assert_eq!(tree.predict_class(x), p.class);
        for c in 0..2 {
            assert!((tree.class_probability(x, c) - p.distribution[c]).abs() < 1e-12);
        }
        match tree.predict_class_lazy(|a| x[a]) {
            Some(c) => assert_eq!(c, p.class),
            None => assert!(x.iter().any(|v| v.is_nan())),
        }
    }
}

#[test]
fn golf_tree_is_quinlans_tree() {
    let data = golf();
    for params in [C45Params::default(), unpruned()] {
        let tree = DecisionTree::fit(&params, &data).unwrap();
        assert_eq!(tree.to_text(), GOLF_TREE);
        assert_eq!(tree.accuracy(&data), 1.0);
        assert_eq!((tree.size(), tree.leaves(), tree.depth()), (8, 5, 2));
    }
}

#[test]
fn a_fit_asked_to_stop_stops_and_one_never_asked_is_the_same_tree() {
    let data = golf();
    let asked = std::cell::Cell::new(0);
    let stopped = DecisionTree::fit_until(&C45Params::default(), &data, &|| {
        asked.set(asked.get() + 1);
        asked.get() > 2
    });
    assert_eq!(stopped.unwrap_err(), LearningError::Stopped);
    let tree = DecisionTree::fit_until(&C45Params::default(), &data, &|| false).unwrap();
    assert_eq!(tree.to_text(), GOLF_TREE);
}

#[test]
fn golf_tree_predicts_and_explains() {
    let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
    let play = 0;
    let dont = 1;
    assert_eq!(tree.predict_class(&[0.0, 70.0, 75.0, 0.0]), play);
    assert_eq!(tree.predict_class(&[0.0, 70.0, 75.5, 0.0]), dont);
    assert_eq!(tree.predict_class(&[1.0, 99.0, 99.0, 0.0]), play);
    assert_eq!(tree.predict_class(&[2.0, 60.0, 60.0, 0.0]), dont);
    assert_eq!(tree.predict_class(&[2.0, 60.0, 60.0, 1.0]), play);
    let p = tree.predict(&[2.0, 60.0, 60.0, 1.0]);
    assert_eq!(p.distribution, vec![1.0, 0.0]);
    assert_eq!(p.confidence(), 1.0);

    let path = tree.decision_path(&[0.0, 70.0, 90.0, 0.0]);
    assert_eq!(
        path.to_rule_string(),
        "outlook = sunny ∧ humidity > 75 → Don't Play"
    );
    assert_eq!(path.steps[1].value, Some(90.0));
    assert_eq!((path.cases, path.errors), (3.0, 0.0));

    // Unknown humidity: the heavier branch (3 cases) is followed and marked.
    let path = tree.decision_path(&[0.0, 70.0, f64::NAN, 0.0]);
    assert_eq!(path.steps[1].condition, "> 75");
    assert_eq!(path.steps[1].value, None);
    assert_eq!(
        path.to_rule_string(),
        "outlook = sunny ∧ humidity > 75 (unknown) → Don't Play"
    );
    // ... while the prediction mixes both branches 2 : 3.
    let p = tree.predict(&[0.0, 70.0, f64::NAN, 0.0]);
    assert!((p.distribution[play] - 0.4).abs() < 1e-12);
    assert_eq!(p.class, dont);
    // Missing trailing values count as unknown rather than panicking.
    assert_eq!(tree.predict(&[]).distribution.len(), 2);
    assert_eq!(
        tree.try_predict(&[0.0]).unwrap_err(),
        LearningError::DimensionMismatch {
            expected: 4,
            found: 1
        }
    );
}

#[test]
fn golf_rules_carry_pessimistic_accuracy() {
    let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
    assert_eq!(
        tree.rules_text(),
        "\
Rule 1: outlook = sunny ∧ humidity <= 75 → Play [50.0%]
Rule 2: outlook = sunny ∧ humidity > 75 → Don't Play [63.0%]
Rule 3: outlook = overcast → Play [70.7%]
Rule 4: outlook = rain ∧ windy = true → Don't Play [50.0%]
Rule 5: outlook = rain ∧ windy = false → Play [63.0%]
"
    );
    let rules = tree.rules();
    assert_eq!(rules.len(), 5);
    assert_eq!(rules[2].cases, 4.0);
    assert!((rules[2].accuracy - 100.0 * (1.0 - 0.2929)).abs() < 0.01);
    // Book figures for the pruned golf tree: 0 + 1.0 + 1.1 + 1.2 + 1.0 + 1.1 errors.
    assert!((tree.estimated_errors() - 5.39).abs() < 0.01);
}

#[test]
fn a_single_class_gives_a_single_leaf() {
    let mut d = golf();
    d = d.subset(&[5, 6, 7, 8]);
    let tree = DecisionTree::fit(&C45Params::default(), &d).unwrap();
    assert_eq!(tree.to_text(), "Play (4.0)\n");
    assert_eq!(tree.depth(), 0);
    assert_eq!(tree.rules_text(), "Rule 1: true → Play [70.7%]\n");
}

#[test]
fn format_g_prints_like_c() {
    for (x, s) in [
        (75.0, "75"),
        (0.42, "0.42"),
        (-0.01, "-0.01"),
        (1234567.0, "1.23457e+06"),
        (123456.0, "123456"),
        (0.0001, "0.0001"),
        (0.00001234, "1.234e-05"),
        (2.5e-10, "2.5e-10"),
        (0.0, "0"),
        (1.0 / 3.0, "0.333333"),
        (999999.5, "1e+06"),
    ] {
        assert_eq!(format_g(x), s, "{x}");
    }
}

#[test]
fn unknown_values_fit_and_mix_branches() {
    let data = noisy(300, 7, 0.1);
    let tree = DecisionTree::fit(&C45Params::default(), &data).unwrap();
    assert!(tree.size() > 1);
    assert!(tree.accuracy(&data) > 0.7);
    // Fractional cases show up in the counts.
    assert!(tree.nodes().iter().any(|n| n.cases.fract() != 0.0));

    let root = &tree.nodes()[tree.root()];
    let attribute = root.split.attribute().unwrap();
    let mut x = vec![0.5, 0.5, 1.0];
    x[attribute] = f64::NAN;
    // Expected: the branches' predictions weighted by their training weight.
    let mut expected = vec![0.0; 2];
    for &c in root.split.children() {
        let sub = DecisionTree {
            nodes: compact(tree.nodes(), c),
            root: 0,
            ..tree.clone()
        };
        let share = tree.nodes()[c].cases / root.cases;
        for (e, p) in expected.iter_mut().zip(sub.predict(&x).distribution) {
            *e += share * p;
        }
    }
    let got = tree.predict(&x).distribution;
    for (g, e) in got.iter().zip(&expected) {
        assert!((g - e).abs() < 1e-9, "{got:?} vs {expected:?}");
    }
    let all_unknown = tree.predict(&[f64::NAN; 3]);
    assert!((all_unknown.distribution.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    assert!(all_unknown.distribution.iter().all(|&p| p > 0.0 && p < 1.0));
}

#[test]
fn an_unknown_root_value_gives_the_weighted_mix_of_leaves() {
    let mut d = Dataset::new(
        vec![Attribute::continuous("x"), Attribute::continuous("noise")],
        vec!["a".into(), "b".into()],
    )
    .unwrap();
    for i in 0..20 {
        d.push(&[i as f64, (i * 7 % 5) as f64], usize::from(i >= 12))
            .unwrap();
    }
    d.push(&[f64::NAN, 1.0], 0).unwrap();
    let tree = DecisionTree::fit(&C45Params::default(), &d).unwrap();
    assert_eq!(tree.leaves(), 2);
    // The unknown case went both ways: 13 of the 21 cases on the left.
    let left = &tree.nodes()[1];
    assert!((left.cases - (12.0 + 12.0 / 20.0)).abs() < 1e-12);
    let p = tree.predict(&[f64::NAN, 0.0]);
    assert!((p.distribution[0] - (12.0 + 12.0 / 20.0 + 8.0 / 20.0) / 21.0).abs() < 1e-12);
    assert_eq!(p.class, 0);
}

#[test]
fn doubling_weights_keeps_the_tree_structure() {
    // C4.5's MINOBJS, MinSplit, MDL term and AddErrs are absolute weights, so this
    // holds for data whose splits are clear of those limits, like these.
    let mut rng = Rng(11);
    let mut single = Dataset::new(
        vec![Attribute::continuous("x"), Attribute::continuous("y")],
        vec!["a".into(), "b".into()],
    )
    .unwrap();
    let mut double = single.clone();
    for _ in 0..200 {
        let x = (rng.next() * 1000.0).round() / 1000.0;
        let y = (rng.next() * 1000.0).round() / 1000.0;
        let class = usize::from(x > 0.5 && y > 0.3);
        single.push(&[x, y], class).unwrap();
        double.push_weighted(&[x, y], class, 2.0).unwrap();
    }
    for params in [C45Params::default(), unpruned()] {
        let a = DecisionTree::fit(&params, &single).unwrap();
        let b = DecisionTree::fit(&params, &double).unwrap();
        assert_eq!(shape(&a), shape(&b));
        assert!(a.size() > 1);
        for (na, nb) in a.nodes().iter().zip(b.nodes()) {
            assert_eq!(2.0 * na.cases, nb.cases);
        }
    }
}

#[test]
fn golf_with_doubled_weights_keeps_its_unpruned_tree() {
    let data = golf();
    let mut double = Dataset::new(data.attributes().to_vec(), data.classes().to_vec()).unwrap();
    for i in 0..data.len() {
        double
            .push_weighted(data.row(i), data.label(i), 2.0)
            .unwrap();
    }
    let a = DecisionTree::fit(&unpruned(), &data).unwrap();
    let b = DecisionTree::fit(&unpruned(), &double).unwrap();
    assert_eq!(shape(&a), shape(&b));
}

#[test]
fn a_weight_of_three_is_three_copies() {
    let base = noisy(120, 3, 0.05);
    let mut weighted = Dataset::new(base.attributes().to_vec(), base.classes().to_vec()).unwrap();
    let mut copies = weighted.clone();
    for i in 0..base.len() {
        let w = if i % 4 == 0 { 3.0 } else { 1.0 };
        weighted
            .push_weighted(base.row(i), base.label(i), w)
            .unwrap();
        for _ in 0..w as usize {
            copies.push(base.row(i), base.label(i)).unwrap();
        }
    }
    for params in [C45Params::default(), unpruned()] {
        let a = DecisionTree::fit(&params, &weighted).unwrap();
        let b = DecisionTree::fit(&params, &copies).unwrap();
        assert_eq!(shape(&a), shape(&b));
        assert_eq!(a.to_text(), b.to_text());
        assert!(a.size() > 1);
    }
}

#[test]
fn pruning_never_grows_the_tree() {
    for seed in 1..6 {
        let data = noisy(400, seed, 0.0);
        let full = DecisionTree::fit(&unpruned(), &data).unwrap();
        let pruned = DecisionTree::fit(&C45Params::default(), &data).unwrap();
        let no_raising = DecisionTree::fit(
            &C45Params {
                subtree_raising: false,
                ..C45Params::default()
            },
            &data,
        )
        .unwrap();
        assert!(pruned.size() <= full.size(), "seed {seed}");
        assert!(no_raising.size() <= full.size(), "seed {seed}");
        assert!(
            pruned.size() < full.size(),
            "noise is pruned away (seed {seed})"
        );
        // Without raising, pruning only turns tests into leaves: the pruned tree
        // is the top of the unpruned one.
        let mut stack = vec![(0usize, 0usize)];
        while let Some((p, f)) = stack.pop() {
            let (pn, fnode) = (&no_raising.nodes()[p], &full.nodes()[f]);
            if !pn.is_leaf() {
                assert_eq!(pn.split.attribute(), fnode.split.attribute());
                for (&pc, &fc) in pn.split.children().iter().zip(fnode.split.children()) {
                    stack.push((pc, fc));
                }
            }
        }
        // Counts stay those of the training data routed through the final tree.
        for tree in [&pruned, &no_raising] {
            assert!((tree.nodes()[0].cases - 400.0).abs() < 1e-9);
            for node in tree.nodes() {
                let children = node.split.children();
                if !children.is_empty() {
                    let sum: f64 = children.iter().map(|&c| tree.nodes()[c].cases).sum();
                    assert!((sum - node.cases).abs() < 1e-9);
                }
            }
        }
    }
}

#[test]
fn subtree_raising_changes_some_trees() {
    let differs = (1..30).any(|seed| {
        let data = noisy(300, seed, 0.0);
        let with = DecisionTree::fit(&C45Params::default(), &data).unwrap();
        let without = DecisionTree::fit(
            &C45Params {
                subtree_raising: false,
                ..C45Params::default()
            },
            &data,
        )
        .unwrap();
        shape(&with) != shape(&without)
    });
    assert!(differs);
}

#[test]
fn bad_params_and_empty_data_are_refused() {
    let data = golf();
    for (params, name) in [
        (
            C45Params {
                cf: 0.0,
                ..C45Params::default()
            },
            "cf",
        ),
        (
            C45Params {
                cf: 1.0,
                ..C45Params::default()
            },
            "cf",
        ),
        (
            C45Params {
                cf: f64::NAN,
                ..C45Params::default()
            },
            "cf",
        ),
        (
            C45Params {
                min_objs: 0.5,
                ..C45Params::default()
            },
            "min_objs",
        ),
        (
            C45Params {
                min_objs: f64::INFINITY,
                ..C45Params::default()
            },
            "min_objs",
        ),
    ] {
        match DecisionTree::fit(&params, &data) {
            Err(LearningError::InvalidParam { name: got, .. }) => assert_eq!(got, name),
            other => panic!("expected InvalidParam for {name}, got {other:?}"),
        }
    }
    let empty = Dataset::new(data.attributes().to_vec(), data.classes().to_vec()).unwrap();
    assert_eq!(
        DecisionTree::fit(&C45Params::default(), &empty).unwrap_err(),
        LearningError::EmptyDataset
    );
}

#[test]
fn json_is_readable_and_round_trips() {
    let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
    let value = serde_json::to_value(&tree).unwrap();
    assert_eq!(value["nodes"][0]["split"]["kind"], "discrete");
    assert_eq!(value["nodes"][1]["split"]["kind"], "threshold");
    assert_eq!(value["nodes"][1]["split"]["threshold"], 75.0);
    assert_eq!(value["nodes"][2]["split"]["kind"], "leaf");
    let back: DecisionTree = serde_json::from_value(value).unwrap();
    assert_eq!(back, tree);
    let text = serde_json::to_string(&tree).unwrap();
    let back: DecisionTree = serde_json::from_str(&text).unwrap();
    assert_eq!(back, tree);
}

#[test]
fn inconsistent_json_is_refused() {
    let tree = DecisionTree::fit(&C45Params::default(), &golf()).unwrap();
    let value = serde_json::to_value(&tree).unwrap();
    let mut cycle = value.clone();
    cycle["nodes"][1]["split"]["children"][0] = serde_json::json!(0);
    let mut out_of_range = value.clone();
    out_of_range["nodes"][0]["split"]["attribute"] = serde_json::json!(9);
    let mut wrong_kind = value.clone();
    wrong_kind["nodes"][0]["split"]["attribute"] = serde_json::json!(1);
    let mut bad_class = value;
    bad_class["nodes"][3]["class"] = serde_json::json!(2);
    for bad in [cycle, out_of_range, wrong_kind, bad_class] {
        assert!(serde_json::from_value::<DecisionTree>(bad).is_err());
    }
}

#[test]
fn deep_chains_do_not_overflow_the_stack() {
    // Alternating pure blocks of 30 along x: each split peels one block off an end
    // (a middle cut gains almost nothing), so the tree is a chain.
    let chain = |rows: usize| {
        let mut d = Dataset::new(
            vec![Attribute::continuous("x")],
            vec!["a".into(), "b".into()],
        )
        .unwrap();
        for i in 0..rows {
            d.push(&[i as f64], (i / 30) % 2).unwrap();
        }
        d
    };
    let long = chain(30_000);
    let tree = DecisionTree::fit(&unpruned(), &long).unwrap();
    assert!(tree.depth() >= 500, "depth {}", tree.depth());
    assert_eq!(tree.accuracy(&long), 1.0);
    assert!(tree.to_text().lines().count() >= 1000);
    assert_eq!(tree.rules().len(), tree.leaves());
    // Subtree raising is quadratic in the depth of a chain, so prune a shorter one.
    let short = chain(3_000);
    let pruned = DecisionTree::fit(&C45Params::default(), &short).unwrap();
    assert_eq!(pruned.accuracy(&short), 1.0);
}

fn separable_1d() -> impl Strategy<Value = (Vec<i32>, Vec<i32>, i32)> {
    (
        prop::collection::vec(0i32..1000, 4..40),
        prop::collection::vec(0i32..1000, 4..40),
        -500i32..500,
    )
}

fn random_rows() -> impl Strategy<Value = Vec<(f64, f64, f64, usize, bool)>> {
    prop::collection::vec(
        (
            prop::option::weighted(0.9, -50i32..50)
                .prop_map(|v| v.map_or(f64::NAN, |v| v as f64 / 10.0)),
            prop::option::weighted(0.9, 0i32..20).prop_map(|v| v.map_or(f64::NAN, f64::from)),
            prop::option::weighted(0.9, 0u8..3).prop_map(|v| v.map_or(f64::NAN, f64::from)),
            0usize..3,
            any::<bool>(),
        ),
        1..120,
    )
}

fn dataset_of(rows: &[(f64, f64, f64, usize, bool)]) -> Dataset {
    let mut d = Dataset::new(
        vec![
            Attribute::continuous("p"),
            Attribute::continuous("q"),
            Attribute::discrete("r", &["u", "v", "w"]),
        ],
        vec!["k0".into(), "k1".into(), "k2".into()],
    )
    .unwrap();
    for &(p, q, r, class, heavy) in rows {
        d.push_weighted(&[p, q, r], class, if heavy { 2.5 } else { 1.0 })
            .unwrap();
    }
    d
}

proptest! {
    #[test]
    fn an_unpruned_tree_fits_separable_1d_data((low, high, offset) in separable_1d()) {
        let mut d = Dataset::new(
            vec![Attribute::continuous("x")],
            vec!["low".into(), "high".into()],
        ).unwrap();
        // Class "low" below the gap, "high" above, in shuffled-ish order.
        for (k, v) in low.iter().enumerate() {
            d.push(&[f64::from(offset + v - 1000) / 100.0], 0).unwrap();
            if let Some(h) = high.get(k) {
                d.push(&[f64::from(offset + h + 1) / 100.0], 1).unwrap();
            }
        }
        for h in high.iter().skip(low.len()) {
            d.push(&[f64::from(offset + h + 1) / 100.0], 1).unwrap();
        }
        let tree = DecisionTree::fit(&unpruned(), &d).unwrap();
        prop_assert_eq!(tree.accuracy(&d), 1.0);
    }

    #[test]
    fn an_unpruned_tree_fits_axis_aligned_data(
        points in prop::collection::vec((0i32..100, 0i32..100), 8..80),
        cut in 20i32..80,
    ) {
        let mut d = Dataset::new(
            vec![Attribute::continuous("noise"), Attribute::continuous("signal")],
            vec!["below".into(), "above".into()],
        ).unwrap();
        let below = points.iter().filter(|p| p.1 < cut).count();
        prop_assume!(below >= 4 && points.len() - below >= 4);
        for &(noise, signal) in &points {
            d.push(&[f64::from(noise), f64::from(signal)], usize::from(signal >= cut)).unwrap();
        }
        let tree = DecisionTree::fit(&unpruned(), &d).unwrap();
        prop_assert_eq!(tree.accuracy(&d), 1.0);
    }

    #[test]
    fn predictions_are_distributions(rows in random_rows(), probe in random_rows()) {
        let data = dataset_of(&rows);
        for params in [C45Params::default(), unpruned()] {
            let tree = DecisionTree::fit(&params, &data).unwrap();
            for &(p, q, r, _, _) in &probe {
                let prediction = tree.predict(&[p, q, r]);
                let sum: f64 = prediction.distribution.iter().sum();
                prop_assert!((sum - 1.0).abs() < 1e-9);
                prop_assert!(prediction.distribution.iter().all(|&v| v >= 0.0));
                prop_assert!(prediction.class < 3);
                let max = prediction.distribution.iter().cloned().fold(0.0, f64::max);
                prop_assert!(prediction.confidence() >= max - 1e-9);
            }
            // Counts at the root are the data's class weights.
            let root = &tree.nodes()[tree.root()];
            for (a, b) in root.distribution.iter().zip(data.class_weights()) {
                prop_assert!((a - b).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn serde_round_trip_is_exact(rows in random_rows()) {
        let data = dataset_of(&rows);
        let tree = DecisionTree::fit(&C45Params::default(), &data).unwrap();
        let back: DecisionTree =
            serde_json::from_value(serde_json::to_value(&tree).unwrap()).unwrap();
        prop_assert_eq!(&back, &tree);
        let text: DecisionTree =
            serde_json::from_str(&serde_json::to_string(&tree).unwrap()).unwrap();
        // Exact through text too, given serde_json's `float_roundtrip` feature.
        prop_assert_eq!(&text, &tree);
        for &(p, q, r, _, _) in &rows {
            prop_assert_eq!(back.predict(&[p, q, r]), tree.predict(&[p, q, r]));
            prop_assert_eq!(text.predict_class(&[p, q, r]), tree.predict_class(&[p, q, r]));
        }
    }
}

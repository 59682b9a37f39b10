//! `DecisionTree::fit` on 100 000 rows × 5 continuous attributes, 2 classes
//! (class = x0 + 0.5·x1² > x2 with 5 % label noise; x3, x4 are noise), pruned and
//! unpruned, and pruned with 5 % of the values unknown.
//!
//! Run: `cargo bench --bench c45`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use grasp_synth::learning::{Attribute, C45Params, Dataset, DecisionTree};

/// SplitMix64, so the data are the same on every run without a `rand` dependency.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn noisy_rule_data(rows: usize, seed: u64, unknown_rate: f64) -> Dataset {
    let attributes = (0..5)
        .map(|i| Attribute::continuous(format!("x{i}")))
        .collect();
    let mut data =
        Dataset::new(attributes, vec!["neg".into(), "pos".into()]).expect("valid declarations");
    let mut rng = SplitMix(seed);
    let mut row = [0.0; 5];
    for _ in 0..rows {
        for v in &mut row {
            *v = 2.0 * rng.next_f64() - 1.0;
        }
        let mut class = usize::from(row[0] + 0.5 * row[1] * row[1] > row[2]);
        if rng.next_f64() < 0.05 {
            class = 1 - class;
        }
        if unknown_rate > 0.0 {
            for v in &mut row {
                if rng.next_f64() < unknown_rate {
                    *v = f64::NAN;
                }
            }
        }
        data.push(&row, class).expect("valid row");
    }
    data
}

fn fit_100k_by_5(c: &mut Criterion) {
    let data = noisy_rule_data(100_000, 42, 0.0);
    let params = C45Params::default();
    let tree = DecisionTree::fit(&params, &data).expect("fit");
    println!(
        "pruned tree: {} nodes, {} leaves, depth {}, training accuracy {:.4}",
        tree.size(),
        tree.leaves(),
        tree.depth(),
        tree.accuracy(&data)
    );
    let mut group = c.benchmark_group("c45");
    group.sample_size(10);
    group.bench_function("fit_100k_x5", |b| {
        b.iter(|| DecisionTree::fit(black_box(&params), black_box(&data)).expect("fit"))
    });
    let unpruned = C45Params {
        prune: false,
        ..C45Params::default()
    };
    group.bench_function("fit_100k_x5_unpruned", |b| {
        b.iter(|| DecisionTree::fit(black_box(&unpruned), black_box(&data)).expect("fit"))
    });
    // Unknown values make fractional cases: the slower, fully weighted code path.
    let with_unknowns = noisy_rule_data(100_000, 42, 0.05);
    group.bench_function("fit_100k_x5_5pct_unknown", |b| {
        b.iter(|| DecisionTree::fit(black_box(&params), black_box(&with_unknowns)).expect("fit"))
    });
    group.finish();
}

criterion_group!(benches, fit_100k_by_5);
criterion_main!(benches);

//! The `urdf` plugin's cost per contact set on each real hand (`tests/data/hands/`):
//! `reachable` over 40 random sets within the hand's span on a sampled object (the mix step 2
//! sees: mostly unreachable), and `configurations` (every IK solution) over reachable ones.
//! Criterion reports the time per batch; with `Throughput::Elements` also sets per second.

#[path = "../tests/common/hands.rs"]
mod hands;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use grasp_synth::geometry::{FeatureSettings, Sampling, Surface};
use grasp_synth::hands::{Hand, UrdfHand};
use grasp_synth::rng::SplitMix64;
use grasp_synth::sim::sample_cloud;
use std::hint::black_box;
use std::time::Duration;

const SETS: usize = 40;

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("urdf");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(4));
    for real in hands::real_hands() {
        let hand = UrdfHand::new(real.params()).expect("the real hands build");
        let n = hand.fingers();
        let solid = hands::object_for(n);
        let mut rng = SplitMix64::new(9);
        let cloud = sample_cloud(solid, 1500, 0.0005, None, &mut rng);
        let surface = Surface::from_input(
            &cloud.input,
            &Sampling::default(),
            &FeatureSettings::default(),
        )
        .expect("valid cloud");
        let within_span = |set: &[usize]| {
            set.iter().enumerate().all(|(a, &i)| {
                set[a + 1..]
                    .iter()
                    .all(|&j| surface.distance(i, j) <= hand.span())
            })
        };
        let (mut any, mut reachable) = (Vec::new(), Vec::new());
        for _ in 0..200_000 {
            if any.len() >= SETS && reachable.len() >= SETS {
                break;
            }
            let set: Vec<usize> = (0..n).map(|_| rng.below(surface.len())).collect();
            if !within_span(&set) {
                continue;
            }
            let ok = reachable.len() < SETS && hand.reachable(&surface, &set);
            if any.len() < SETS {
                any.push(set.clone());
            }
            if ok {
                reachable.push(set);
            }
        }
        let name = real.file.trim_end_matches(".urdf");
        let share = any.iter().filter(|s| hand.reachable(&surface, s)).count();
        eprintln!(
            "{name}: {share} of {} random sets within the span reachable; {} reachable sets for configurations",
            any.len(),
            reachable.len()
        );
        g.throughput(Throughput::Elements(any.len() as u64));
        g.bench_function(format!("reachable/{name}"), |b| {
            b.iter(|| {
                any.iter()
                    .filter(|s| hand.reachable(&surface, black_box(s)))
                    .count()
            })
        });
        if !reachable.is_empty() {
            g.throughput(Throughput::Elements(reachable.len() as u64));
            g.bench_function(format!("configurations/{name}"), |b| {
                b.iter(|| {
                    reachable
                        .iter()
                        .map(|s| hand.configurations(&surface, black_box(s)).len())
                        .sum::<usize>()
                })
            });
        }
    }
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);

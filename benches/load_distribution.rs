//! One load distribution per control sample (Chapter 4): Algorithm 4.1 for
//! two and three robots with 3-DOF arms and a 3-D load and with 6-DOF arms
//! and a 6-D load, cold (from e/K) and warm (from the previous sample's
//! optimum of a slightly different load), and Algorithm 4.2.
//! `cargo bench --bench load_distribution`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dynreg_runtime::load_distribution::{Problem, Settings};

fn problem<const K: usize, const N: usize, const M: usize>(seed: f64) -> Problem<f64, K, N, M> {
    let wave = |a: usize, b: usize, c: usize| ((a * 7 + b * 3 + c) as f64 * 0.37 + seed).sin();
    Problem {
        jacobians: std::array::from_fn(|k| {
            std::array::from_fn(|j| std::array::from_fn(|i| wave(k, j, i)))
        }),
        torques: std::array::from_fn(|k| std::array::from_fn(|i| 10.0 * wave(k, i, 1))),
        bounds: std::array::from_fn(|k| std::array::from_fn(|i| 60.0 + 20.0 * wave(k, i, 2))),
        load: std::array::from_fn(|j| 40.0 * wave(j, 0, 3) + 20.0),
    }
}

const SETTINGS: Settings<f64> = Settings {
    p: 6,
    epsilon: 1.0,
    mu: 0.0,
    tolerance: 1e-9,
    max_iterations: 50,
};

fn newton_case<const K: usize, const N: usize, const M: usize>(c: &mut Criterion, name: &str) {
    let first = problem::<K, N, M>(0.0);
    let previous = first.newton(&SETTINGS, None).unwrap().lambda;
    let mut next = first;
    for f in next.load.iter_mut() {
        *f *= 1.01;
    }
    let mut group = c.benchmark_group(name);
    group.bench_function("cold", |b| {
        b.iter(|| black_box(&next).newton(&SETTINGS, None).unwrap())
    });
    group.bench_function("warm", |b| {
        b.iter(|| {
            black_box(&next)
                .newton(&SETTINGS, Some(black_box(&previous)))
                .unwrap()
        })
    });
    group.finish();
}

fn algorithm_4_1(c: &mut Criterion) {
    newton_case::<2, 3, 3>(c, "algorithm_4_1_k2_3dof_3d_load");
    newton_case::<3, 3, 3>(c, "algorithm_4_1_k3_3dof_3d_load");
    newton_case::<2, 6, 6>(c, "algorithm_4_1_k2_6dof_6d_load");
    newton_case::<3, 6, 6>(c, "algorithm_4_1_k3_6dof_6d_load");
}

fn algorithm_4_2(c: &mut Criterion) {
    let two = problem::<2, 3, 3>(0.0);
    let previous = two.scalar(6, None, 1e-9, 50).unwrap().lambda[0][0];
    let mut group = c.benchmark_group("algorithm_4_2_k2_3dof");
    group.bench_function("cold", |b| {
        b.iter(|| black_box(&two).scalar(6, None, 1e-9, 50).unwrap())
    });
    group.bench_function("warm", |b| {
        b.iter(|| {
            black_box(&two)
                .scalar(6, Some(black_box(previous + 0.002)), 1e-9, 50)
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(distribution, algorithm_4_1, algorithm_4_2);
criterion_main!(distribution);

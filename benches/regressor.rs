//! Generated versus generic (run-time) regressor and inverse dynamics on the
//! PUMA 560 and a 7-DOF arm, f64 and f32; the full regressor against its
//! structurally nonzero entries; the inverse dynamics against its `checked`
//! form; the recursive against the closed form; the PUMA in full, base and
//! base-reduced parameters.
//! `cargo bench --bench regressor`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::{LoadOptions, load_model, regressor_recursive, rnea};

macro_rules! bench_model {
    ($c:expr, $label:literal, $module:ident, $file:literal) => {{
        use dynreg::$module as generated;
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/", $file);
        let model = load_model(path, &LoadOptions::default())
            .unwrap()
            .rigid_only();
        let layout = ParamLayout::new(ParamKind::Ten, false);
        let q: [f64; generated::DOF] = core::array::from_fn(|i| 0.3 + 0.1 * i as f64);
        let qd: [f64; generated::DOF] = core::array::from_fn(|i| -0.2 + 0.05 * i as f64);
        let qdd: [f64; generated::DOF] = core::array::from_fn(|i| 0.5 - 0.07 * i as f64);
        let theta = generated::THETA_NOMINAL;
        let mut group = $c.benchmark_group($label);
        group.bench_function("regressor/generated", |b| {
            let mut y = [[0.0; generated::NUM_PARAMS]; generated::DOF];
            b.iter(|| {
                generated::regressor(black_box(&q), black_box(&qd), black_box(&qdd), &mut y);
                black_box(&y);
            })
        });
        group.bench_function("regressor/generated_nonzero", |b| {
            let mut y = [0.0; generated::NNZ];
            b.iter(|| {
                generated::regressor_nonzero(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    &mut y,
                );
                black_box(&y);
            })
        });
        group.bench_function("regressor/generic", |b| {
            b.iter(|| {
                regressor_recursive::regressor(
                    &model,
                    layout,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                )
            })
        });
        group.bench_function("inverse_dynamics/generated", |b| {
            let mut tau = [0.0; generated::DOF];
            b.iter(|| {
                generated::inverse_dynamics(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    black_box(&theta),
                    &mut tau,
                );
                black_box(&tau);
            })
        });
        group.bench_function("inverse_dynamics/generated_checked", |b| {
            let mut tau = [0.0; generated::DOF];
            b.iter(|| {
                let found = generated::checked::inverse_dynamics(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    black_box(&theta),
                    &mut tau,
                );
                black_box((&found, &tau));
            })
        });
        group.bench_function("inverse_dynamics/generic_newton_euler", |b| {
            b.iter(|| {
                rnea::inverse_dynamics(&model, black_box(&q), black_box(&qd), black_box(&qdd))
            })
        });
        group.finish();
    }};
}

/// The generated `regressor` and `inverse_dynamics` of module `$m` in
/// `$group`, named `regressor/$name` and `inverse_dynamics/$name`, at the
/// same state for every module (rounded to `$t`).
macro_rules! bench_generated {
    ($group:expr, $m:ident, $name:literal, $t:ty) => {{
        use dynreg::$m as g;
        let q: [$t; g::DOF] = core::array::from_fn(|i| 0.3 + 0.1 * i as $t);
        let qd: [$t; g::DOF] = core::array::from_fn(|i| -0.2 + 0.05 * i as $t);
        let qdd: [$t; g::DOF] = core::array::from_fn(|i| 0.5 - 0.07 * i as $t);
        $group.bench_function(concat!("regressor/", $name), |b| {
            let mut y = [[0.0; g::NUM_PARAMS]; g::DOF];
            b.iter(|| {
                g::regressor(black_box(&q), black_box(&qd), black_box(&qdd), &mut y);
                black_box(&y);
            })
        });
        $group.bench_function(concat!("inverse_dynamics/", $name), |b| {
            let mut tau = [0.0; g::DOF];
            b.iter(|| {
                g::inverse_dynamics(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                    black_box(&g::THETA_NOMINAL),
                    &mut tau,
                );
                black_box(&tau);
            })
        });
    }};
}

/// Generated recursive versus generated closed form (same API; the closed
/// modules drop identically zero columns).
macro_rules! bench_forms {
    ($c:expr, $label:literal, $recursive:ident, $closed:ident) => {{
        let mut group = $c.benchmark_group(concat!("forms/", $label));
        bench_generated!(group, $recursive, "recursive", f64);
        bench_generated!(group, $closed, "closed", f64);
        group.finish();
    }};
}

/// A generated f32 module (firmware's scalar).
macro_rules! bench_f32 {
    ($c:expr, $label:literal, $module:ident) => {{
        let mut group = $c.benchmark_group(concat!("f32/", $label));
        bench_generated!(group, $module, "generated", f32);
        group.finish();
    }};
}

/// The same robot in full, base and base-without-nominal-zeros parameters.
macro_rules! bench_params {
    ($c:expr, $label:literal, $full:ident, $base:ident, $reduced:ident) => {{
        let mut group = $c.benchmark_group(concat!("params/", $label));
        bench_generated!(group, $full, "full", f64);
        bench_generated!(group, $base, "base", f64);
        bench_generated!(group, $reduced, "base_reduced", f64);
        group.finish();
    }};
}

fn benches(c: &mut Criterion) {
    bench_model!(c, "puma560", puma560, "puma560.toml");
    bench_model!(c, "kuka_like_7dof", kuka_like_7dof, "kuka_like_7dof.urdf");
    bench_f32!(c, "puma560", puma560_f32);
    bench_f32!(c, "kuka_like_7dof", kuka_like_7dof_f32);
}

fn forms(c: &mut Criterion) {
    bench_forms!(c, "impedance_2dof", impedance_2dof, impedance_2dof_closed);
    bench_forms!(
        c,
        "worked_example_2dof",
        worked_example_2dof,
        worked_example_2dof_closed
    );
    bench_forms!(
        c,
        "puma_planar_235",
        puma_planar_235,
        puma_planar_235_closed
    );
    bench_forms!(
        c,
        "case_study_4dof",
        case_study_4dof,
        case_study_4dof_closed
    );
    bench_forms!(c, "puma560", puma560, puma560_closed);
    bench_params!(c, "puma560", puma560, puma560_base, puma560_base_reduced);
}

criterion_group!(regressor, benches, forms);
criterion_main!(regressor);

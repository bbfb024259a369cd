//! Generated code against the generic (run-time) regressor and the oracle
//! Newton–Euler on every shipped model, thousands of states each; the
//! expression graph's interpreter on random models; the f32 error bound.

mod common;

use common::*;
use dynreg_codegen::Columns;
use dynreg_codegen::columns::column_set;
use dynreg_codegen::expr::Input;
use dynreg_codegen::generate::{
    Form, SlideFrames, build_symbolic, state_inputs, symbolic_inverse_dynamics, symbolic_regressor,
    theta_inputs,
};
use dynreg_codegen::identities::merge_proportional;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::{self, regressor};
use dynreg_codegen::{Model, dynamics, mimic, rnea};
use proptest::prelude::*;

const STATES: usize = 2000;
const TOL: f64 = 1e-12;

macro_rules! check_module {
    ($test:ident, $module:ident, $file:expr, $kind:expr, $drive:expr) => {
        #[test]
        fn $test() {
            use dynreg::$module as generated;
            const N: usize = generated::DOF;
            let model = shipped($file);
            let model = if $drive { model } else { model.rigid_only() };
            let layout = ParamLayout::new($kind, $drive);
            assert_eq!(generated::NUM_PARAMS, layout.count(&model));
            assert_eq!(generated::JOINT_NAMES.to_vec(), model.coordinate_names());
            assert_eq!(generated::PARAM_NAMES.to_vec(), layout.names(&model));
            let theta = layout.nominal(&model);
            assert_eq!(generated::THETA_NOMINAL.as_slice(), theta.as_slice());
            let mut worst = 0.0f64;
            for (q, qd, qdd) in states(N, STATES, 21) {
                let (qa, qda, qdda): ([f64; N], [f64; N], [f64; N]) = (
                    q.clone().try_into().unwrap(),
                    qd.clone().try_into().unwrap(),
                    qdd.clone().try_into().unwrap(),
                );
                let mut y = [[f64::NAN; generated::NUM_PARAMS]; N];
                generated::regressor(&qa, &qda, &qdda, &mut y);
                // The generic code runs in joint space; mimic joints (if
                // any) are expanded and their rows folded (identity otherwise).
                let (qj, qdj, qddj) = (
                    mimic::positions(&model, &q),
                    mimic::rates(&model, &qd),
                    mimic::rates(&model, &qdd),
                );
                let generic =
                    mimic::reduce_rows(&model, &regressor(&model, layout, &qj, &qdj, &qddj));
                let scale = generic.amax().max(1.0);
                for i in 0..N {
                    for k in 0..generated::NUM_PARAMS {
                        // Outside the pattern the generated entry is exactly
                        // 0 and the generic one 0 to rounding (the merged
                        // graph finds zeros that the generic code computes
                        // as, e.g., 1.4e-17).
                        if !generated::SPARSITY[i][k] {
                            assert_eq!(y[i][k], 0.0, "generated Y[{i}][{k}] outside the pattern");
                            assert!(
                                generic[(i, k)].abs() <= 1e-14 * scale,
                                "generic Y[{i}][{k}] = {} outside the pattern",
                                generic[(i, k)]
                            );
                        }
                    }
                }
                let s_vec: [f64; N] = std::array::from_fn(|i| qd[(i + 1) % N] - 0.3 * q[i]);
                let mut yts = [f64::NAN; generated::NUM_PARAMS];
                generated::regressor_transpose_times(&qa, &qda, &qdda, &s_vec, &mut yts);
                let expected: Vec<f64> = (0..generated::NUM_PARAMS)
                    .map(|k| (0..N).map(|i| y[i][k] * s_vec[i]).sum())
                    .collect();
                worst = worst.max(rel_err_slice(&yts, &expected));
                // The compact regressor holds exactly the nonzero pattern.
                let mut compact = [f64::NAN; generated::NNZ];
                generated::regressor_nonzero(&qa, &qda, &qdda, &mut compact);
                for (k, &(i, c)) in generated::NONZERO_INDEX.iter().enumerate() {
                    assert!(generated::SPARSITY[i][c]);
                    assert_eq!(compact[k], y[i][c], "compact entry {k}");
                }
                let pattern = generated::SPARSITY.iter().flatten().filter(|&&f| f).count();
                assert_eq!(pattern, generated::NNZ);
                // The fused kernel equals the two separate functions.
                let theta_fused: [f64; generated::NUM_PARAMS] =
                    theta.as_slice().try_into().unwrap();
                let (mut tau_f, mut yts_f) = ([f64::NAN; N], [f64::NAN; generated::NUM_PARAMS]);
                generated::inverse_dynamics_and_transpose_times(
                    &qa,
                    &qda,
                    &qdda,
                    &theta_fused,
                    &s_vec,
                    &mut tau_f,
                    &mut yts_f,
                );
                let mut tau_s = [0.0; N];
                generated::inverse_dynamics(&qa, &qda, &qdda, &theta_fused, &mut tau_s);
                // The fused kernel may build its torque from the other θ
                // (regrouped or not, whichever costs less beside Yᵀs).
                assert!(rel_err_slice(&tau_f, &tau_s) < 1e-13, "fused τ");
                assert_eq!(yts_f, yts);
                let qd_ref: [f64; N] = std::array::from_fn(|i| 0.6 * qd[i] + 0.2 * q[i]);
                let mut y_sl = [[f64::NAN; generated::NUM_PARAMS]; N];
                generated::slotine_li_regressor(&qa, &qda, &qd_ref, &qdda, &mut y_sl);
                let generic_sl = mimic::reduce_rows(
                    &model,
                    &dynreg_codegen::regressor_slotine_li::regressor_slotine_li(
                        &model,
                        layout,
                        &qj,
                        &qdj,
                        &mimic::rates(&model, &qd_ref),
                        &qddj,
                    ),
                );
                let flat_sl: Vec<f64> = (0..generated::NUM_PARAMS)
                    .flat_map(|k| (0..N).map(move |i| (i, k)))
                    .map(|(i, k)| y_sl[i][k])
                    .collect();
                worst = worst.max(rel_err_slice(&flat_sl, generic_sl.as_slice()));
                // The fused Slotine–Li kernel against the regressor it sums.
                let (mut tau_sl, mut yts_sl) = ([0.0; N], [0.0; generated::NUM_PARAMS]);
                generated::slotine_li_torque_and_transpose_times(
                    &qa,
                    &qda,
                    &qd_ref,
                    &qdda,
                    &theta_fused,
                    &qd_ref,
                    &mut tau_sl,
                    &mut yts_sl,
                );
                let sl_theta: Vec<f64> = (0..N)
                    .map(|i| {
                        (0..generated::NUM_PARAMS)
                            .map(|k| y_sl[i][k] * theta_fused[k])
                            .sum()
                    })
                    .collect();
                let sl_t_s: Vec<f64> = (0..generated::NUM_PARAMS)
                    .map(|k| (0..N).map(|i| y_sl[i][k] * qd_ref[i]).sum())
                    .collect();
                worst = worst.max(rel_err_slice(&tau_sl, &sl_theta));
                worst = worst.max(rel_err_slice(&yts_sl, &sl_t_s));
                let flat: Vec<f64> = (0..generated::NUM_PARAMS)
                    .flat_map(|k| (0..N).map(move |i| (i, k)))
                    .map(|(i, k)| y[i][k])
                    .collect();
                let e = rel_err_slice(&flat, generic.as_slice());
                worst = worst.max(e);
                let mut tau = [0.0; N];
                let theta_arr: [f64; generated::NUM_PARAMS] = theta.as_slice().try_into().unwrap();
                generated::inverse_dynamics(&qa, &qda, &qdda, &theta_arr, &mut tau);
                let oracle = mimic::inverse_dynamics(&model, &q, &qd, &qdd);
                worst = worst.max(rel_err_slice(&tau, &oracle));
                let mut g = [0.0; N];
                generated::gravity(&qa, &theta_arr, &mut g);
                let zero = vec![0.0; N];
                let g_oracle = mimic::inverse_dynamics(&model, &q, &zero, &zero);
                worst = worst.max(rel_err_slice(&g, &g_oracle));
                // H against the oracle's Newton–Euler columns, exactly symmetric.
                let mut h = [[f64::NAN; N]; N];
                generated::mass_matrix(&qa, &theta_arr, &mut h);
                let h_oracle =
                    mimic::congruence(&model, &dynreg_codegen::dynamics::mass_matrix(&model, &qj));
                worst = worst.max(rel_err_slice(&h.concat(), h_oracle.transpose().as_slice()));
                for i in 0..N {
                    for j in 0..i {
                        assert_eq!(h[i][j], h[j][i], "H[{i}][{j}] symmetric");
                    }
                }
                // The `_with_trig` forms given `joint_trig(q)`: equal to the bit.
                let (mut sin, mut cos) = ([f64::NAN; N], [f64::NAN; N]);
                generated::joint_trig(&qa, &mut sin, &mut cos);
                for i in 0..N {
                    assert_eq!((sin[i], cos[i]), libm::sincos(qa[i]), "joint_trig[{i}]");
                }
                let mut tau_t = [f64::NAN; N];
                generated::inverse_dynamics_with_trig(
                    &sin, &cos, &qa, &qda, &qdda, &theta_arr, &mut tau_t,
                );
                assert_eq!(tau_t, tau, "inverse_dynamics_with_trig");
                let mut g_t = [f64::NAN; N];
                generated::gravity_with_trig(&sin, &cos, &qa, &theta_arr, &mut g_t);
                assert_eq!(g_t, g, "gravity_with_trig");
                let mut yts_t = [f64::NAN; generated::NUM_PARAMS];
                generated::regressor_transpose_times_with_trig(
                    &sin, &cos, &qa, &qda, &qdda, &s_vec, &mut yts_t,
                );
                assert_eq!(yts_t, yts, "regressor_transpose_times_with_trig");
                let (mut tau_ft, mut yts_ft) = ([f64::NAN; N], [f64::NAN; generated::NUM_PARAMS]);
                generated::inverse_dynamics_and_transpose_times_with_trig(
                    &sin,
                    &cos,
                    &qa,
                    &qda,
                    &qdda,
                    &theta_fused,
                    &s_vec,
                    &mut tau_ft,
                    &mut yts_ft,
                );
                assert_eq!((tau_ft, yts_ft), (tau_f, yts_f), "fused _with_trig");
                let (mut tau_slt, mut yts_slt) = ([f64::NAN; N], [f64::NAN; generated::NUM_PARAMS]);
                generated::slotine_li_torque_and_transpose_times_with_trig(
                    &sin,
                    &cos,
                    &qa,
                    &qda,
                    &qd_ref,
                    &qdda,
                    &theta_fused,
                    &qd_ref,
                    &mut tau_slt,
                    &mut yts_slt,
                );
                assert_eq!(
                    (tau_slt, yts_slt),
                    (tau_sl, yts_sl),
                    "Slotine–Li _with_trig"
                );
                let mut h_t = [[f64::NAN; N]; N];
                generated::mass_matrix_with_trig(&sin, &cos, &qa, &theta_arr, &mut h_t);
                assert_eq!(h_t, h, "mass_matrix_with_trig");
                let mut y_t = [[f64::NAN; generated::NUM_PARAMS]; N];
                generated::regressor_with_trig(&sin, &cos, &qa, &qda, &qdda, &mut y_t);
                assert_eq!(y_t, y, "regressor_with_trig");
            }
            assert!(worst < TOL, "worst relative error {worst:e}");
        }
    };
}

/// f32 code against f64 code: the bound is relative to the largest
/// torque-scale quantity, `|Y|_∞ · (1 + |θ|_∞)`, and stated in the README.
macro_rules! check_f32_error_bound {
    ($test:ident, $f64m:ident, $f32m:ident) => {
        #[test]
        fn $test() {
            use dynreg::{$f32m as f32m, $f64m as f64m};
            const N: usize = f64m::DOF;
            const P: usize = f64m::NUM_PARAMS;
            let mut worst_y = 0.0f64;
            let mut worst_tau = 0.0f64;
            let theta32: [f32; P] = f32m::THETA_NOMINAL;
            for (q, qd, qdd) in states(N, STATES, 5) {
                let to32 = |v: &[f64]| -> [f32; N] { std::array::from_fn(|i| v[i] as f32) };
                let to64 = |v: &[f64]| -> [f64; N] { std::array::from_fn(|i| v[i] as f32 as f64) };
                let mut y32 = [[0.0f32; P]; N];
                let mut y64 = [[0.0f64; P]; N];
                f32m::regressor(&to32(&q), &to32(&qd), &to32(&qdd), &mut y32);
                f64m::regressor(&to64(&q), &to64(&qd), &to64(&qdd), &mut y64);
                let scale = y64.iter().flatten().fold(1.0f64, |m, x| m.max(x.abs()));
                for (a, b) in y32.iter().flatten().zip(y64.iter().flatten()) {
                    worst_y = worst_y.max((*a as f64 - b).abs() / scale);
                }
                let mut t32 = [0.0f32; N];
                let mut t64 = [0.0f64; N];
                f32m::inverse_dynamics(&to32(&q), &to32(&qd), &to32(&qdd), &theta32, &mut t32);
                f64m::inverse_dynamics(
                    &to64(&q),
                    &to64(&qd),
                    &to64(&qdd),
                    &f64m::THETA_NOMINAL,
                    &mut t64,
                );
                let scale = t64.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                for (a, b) in t32.iter().zip(&t64) {
                    worst_tau = worst_tau.max((*a as f64 - b).abs() / scale);
                }
            }
            assert!(worst_y < 2e-5, "f32 regressor error {worst_y:e}");
            assert!(worst_tau < 2e-5, "f32 torque error {worst_tau:e}");
        }
    };
}

check_f32_error_bound!(puma560_f32_error_bound, puma560, puma560_f32);
check_f32_error_bound!(
    kuka_like_7dof_f32_error_bound,
    kuka_like_7dof,
    kuka_like_7dof_f32
);

fn interpret(
    model: &Model,
    layout: ParamLayout,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    theta: &[f64],
) -> Result<(), String> {
    let inputs = |kind: Input, i: u32| match kind {
        Input::Q => q[i as usize],
        Input::Qd => qd[i as usize],
        Input::Qdd => qdd[i as usize],
        Input::Theta => theta[i as usize],
        Input::S | Input::QdRef | Input::QddRef | Input::W | Input::Sin | Input::Cos => 0.0,
    };
    // Each graph as built and with its proportional nodes merged (what the
    // generated code computes).
    let (graph, ids) = symbolic_regressor(model, layout);
    let merged = merge_proportional(&graph, &[ids.concat()]);
    let generic = regressor(model, layout, q, qd, qdd);
    for (graph, ids) in [(&graph, ids.clone()), (&merged.graph, merged.matrix(&ids))] {
        let values = graph.evaluate(inputs);
        for (i, row) in ids.iter().enumerate() {
            for (k, &id) in row.iter().enumerate() {
                let (a, b) = (values[id as usize], generic[(i, k)]);
                if (a - b).abs() > TOL * generic.amax().max(1.0) {
                    return Err(format!("Y[{i}][{k}]: graph {a} generic {b}"));
                }
            }
        }
    }
    module_graphs(model, layout, q, qd, qdd, &inputs)?;
    let (graph, tau_ids) = symbolic_inverse_dynamics(model, layout, false);
    let merged = merge_proportional(&graph, std::slice::from_ref(&tau_ids));
    let oracle = rnea::inverse_dynamics(model, q, qd, qdd);
    for (graph, tau_ids) in [
        (&graph, tau_ids.clone()),
        (&merged.graph, merged.vector(&tau_ids)),
    ] {
        let values = graph.evaluate(inputs);
        let tau: Vec<f64> = tau_ids.iter().map(|&id| values[id as usize]).collect();
        let e = rel_err_slice(&tau, oracle.as_slice());
        if e > TOL {
            return Err(format!("τ graph vs Newton–Euler: {e:e}"));
        }
    }
    Ok(())
}

/// The torque, gravity and mass matrix graphs a module emits (θ regrouped
/// by the exact rules where they apply, then simplified), against the
/// Newton–Euler oracle; the closed form too on small models.
fn module_graphs(
    model: &Model,
    layout: ParamLayout,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    inputs: &impl Fn(Input, u32) -> f64,
) -> Result<(), String> {
    let kept: Vec<usize> = (0..layout.count(model)).collect();
    let forms = if model.dof() <= 4 {
        vec![Form::Recursive, Form::Closed]
    } else {
        vec![Form::Recursive]
    };
    let n = model.dof();
    let tau = rnea::inverse_dynamics(model, q, qd, qdd);
    let gravity = rnea::inverse_dynamics(model, q, &vec![0.0; n], &vec![0.0; n]);
    let h = dynamics::mass_matrix(model, q);
    // The regrouped θ's torque graph itself, whichever variant the module
    // chose (general rotations seldom take it).
    let (graph, ids) = dynreg_codegen::expr::Graph::build(|| {
        let (q, qd, qdd) = state_inputs(model);
        let theta = theta_inputs(layout.count(model), &kept);
        let theta = dynreg_codegen::regrouping::regrouped(model, layout, &theta);
        let tau = regressor_recursive::inverse_dynamics(model, layout, &q, &qd, &qdd, &theta);
        mimic::reduce(model, &tau)
            .into_iter()
            .map(|t| t.0)
            .collect::<Vec<_>>()
    });
    let values = graph.evaluate(inputs);
    let grouped: Vec<f64> = ids.iter().map(|&id| values[id as usize]).collect();
    let e = rel_err_slice(&grouped, tau.as_slice());
    if e > TOL {
        return Err(format!(
            "τ from the regrouped symbolic θ vs Newton–Euler: {e:e}"
        ));
    }
    let slides = [SlideFrames::Never, SlideFrames::FewestOperations];
    let variants = forms
        .into_iter()
        .flat_map(|form| slides.map(|slide| (form, slide)));
    let y = regressor(model, layout, q, qd, qdd);
    let s: Vec<f64> = (0..y.nrows()).map(|i| 0.1 * i as f64 - 0.3).collect();
    let y_transpose_s = y.transpose() * nalgebra::DVector::from_column_slice(&s);
    let with_s = |kind: Input, i: u32| match kind {
        Input::S => s[i as usize],
        _ => inputs(kind, i),
    };
    for (form, slide_frames) in variants {
        let sym = build_symbolic(model, layout, form, &kept, usize::MAX, slide_frames)
            .map_err(|e| e.to_string())?
            .merged_with(slide_frames.signs());
        let values = sym.graph.evaluate(with_s);
        let read =
            |ids: &[u32]| -> Vec<f64> { ids.iter().map(|&id| values[id as usize]).collect() };
        let checks = [
            ("τ", read(&sym.tau), tau.as_slice().to_vec()),
            (
                "τ beside Yᵀ s",
                read(&sym.tau_fused),
                tau.as_slice().to_vec(),
            ),
            ("g", read(&sym.gravity), gravity.as_slice().to_vec()),
            (
                "H",
                read(&sym.mass_matrix.concat()),
                h.transpose().as_slice().to_vec(),
            ),
            (
                "Y",
                read(&sym.y.concat()),
                y.transpose().as_slice().to_vec(),
            ),
            (
                "Yᵀ s beside τ",
                read(&sym.y_transpose_s_fused),
                y_transpose_s.as_slice().to_vec(),
            ),
            (
                "Yᵀ s",
                read(&sym.y_transpose_s),
                y_transpose_s.as_slice().to_vec(),
            ),
        ];
        for (what, graph, oracle) in checks {
            let e = rel_err_slice(&graph, &oracle);
            if e > TOL {
                return Err(format!(
                    "{form:?} module (slid frames: {slide_frames:?}) {what} vs Newton–Euler and the generic regressor: {e:e}"
                ));
            }
        }
    }
    Ok(())
}

/// The regrouped θ gives the same Slotine–Li torque `Y(q, q̇, q̇_r, q̈_r) θ`
/// as θ itself, for `q̇_r ≠ q̇` too (the fused Slotine–Li kernel may be built
/// from it): the shares the rules move are blind to their joint's motion.
fn slotine_li_torque_regrouped(model: &Model, layout: ParamLayout, seed: u8) -> Result<(), String> {
    let theta = layout.nominal(model);
    let grouped = dynreg_codegen::regrouping::regrouped(model, layout, theta.as_slice());
    for (k, (q, qd, qdd)) in states(model.dof(), 4, seed).into_iter().enumerate() {
        let qd_ref: Vec<f64> = qd
            .iter()
            .zip(&q)
            .map(|(v, x)| 0.6 * v - 0.3 * x + 0.1 * k as f64)
            .collect();
        let state = [&q[..], &qd[..], &qd_ref[..], &qdd[..]];
        let torque = |theta: &[f64]| {
            dynreg_codegen::regressor_slotine_li::torque(model, layout, state, theta)
        };
        let e = rel_err_slice(&torque(&grouped), &torque(theta.as_slice()));
        if e > TOL {
            return Err(format!("Slotine–Li torque from the regrouped θ: {e:e}"));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn slotine_li_torque_regrouped_on_random_trees((text, model) in urdf_model_strategy(6), seed in any::<u8>()) {
        let model = model.rigid_only();
        let layout = ParamLayout::new(ParamKind::Ten, false);
        slotine_li_torque_regrouped(&model, layout, seed).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }

    #[test]
    fn slotine_li_torque_regrouped_on_random_dh((text, model) in dh_model_strategy(6), seed in any::<u8>()) {
        slotine_li_torque_regrouped(&model, ParamLayout::new(ParamKind::Ten, true), seed).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }

    #[test]
    fn graph_interpreter_on_random_trees((text, model) in urdf_model_strategy(6), seed in any::<u8>()) {
        let model = model.rigid_only();
        let layout = ParamLayout::new(ParamKind::Ten, false);
        let theta = layout.nominal(&model);
        for (q, qd, qdd) in states(model.dof(), 4, seed) {
            interpret(&model, layout, &q, &qd, &qdd, theta.as_slice()).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }

    /// Joints parallel or antiparallel to their parents' (the compound
    /// angles of `codegen::compound_angles`) in every module graph.
    #[test]
    fn graph_interpreter_on_parallel_dh(
        (text, model) in dh_model_strategy(5),
        senses in senses_strategy(5, true),
        seed in any::<u8>(),
    ) {
        let mut model = model.rigid_only();
        make_parallel(&mut model, &senses, |j| 0.2 * j as f64);
        let layout = ParamLayout::new(ParamKind::Ten, false);
        let theta = layout.nominal(&model);
        for (q, qd, qdd) in states(model.dof(), 2, seed) {
            interpret(&model, layout, &q, &qd, &qdd, theta.as_slice()).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }

    #[test]
    fn graph_interpreter_on_random_dh((text, model) in dh_model_strategy(6), seed in any::<u8>()) {
        for kind in [ParamKind::Ten, ParamKind::Sixteen] {
            let layout = ParamLayout::new(kind, true);
            let theta = layout.nominal(&model);
            for (q, qd, qdd) in states(model.dof(), 3, seed) {
                interpret(&model, layout, &q, &qd, &qdd, theta.as_slice()).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            }
        }
    }
}

/// The closed-form modules: same API, dropped columns named; checked
/// against the generic regressor (by parameter name), the oracle
/// Newton–Euler, its mass matrix, and `C q̇` = velocity terms.
macro_rules! check_closed_module {
    ($test:ident, $module:ident, $file:expr) => {
        #[test]
        fn $test() {
            use dynreg::$module as generated;
            const N: usize = generated::DOF;
            let model = shipped($file).rigid_only();
            let layout = ParamLayout::new(ParamKind::Ten, false);
            let names = layout.names(&model);
            let columns: Vec<usize> = generated::PARAM_NAMES
                .iter()
                .map(|p| names.iter().position(|n| n == p).unwrap())
                .collect();
            assert_eq!(
                columns.len() + generated::DROPPED_COLUMNS.len(),
                layout.count(&model)
            );
            let theta_full = layout.nominal(&model);
            let mut worst = 0.0f64;
            for (q, qd, qdd) in states(N, 300, 23) {
                let arr = |v: &[f64]| -> [f64; N] { v.try_into().unwrap() };
                let (qa, qda, qdda) = (arr(&q), arr(&qd), arr(&qdd));
                let mut y = [[0.0; generated::NUM_PARAMS]; N];
                generated::regressor(&qa, &qda, &qdda, &mut y);
                let generic = regressor(&model, layout, &q, &qd, &qdd);
                let scale = generic.amax().max(1.0);
                for i in 0..N {
                    for (k, &c) in columns.iter().enumerate() {
                        worst = worst.max((y[i][k] - generic[(i, c)]).abs() / scale);
                    }
                }
                for d in generated::DROPPED_COLUMNS {
                    let c = names.iter().position(|n| n == d.0).unwrap();
                    assert!(
                        generic.column(c).amax() <= 1e-12 * scale,
                        "dropped column {} is not zero",
                        d.0
                    );
                }
                let mut tau = [0.0; N];
                generated::inverse_dynamics(&qa, &qda, &qdda, &generated::THETA_NOMINAL, &mut tau);
                let oracle = rnea::inverse_dynamics(&model, &q, &qd, &qdd);
                worst = worst.max(rel_err_slice(&tau, oracle.as_slice()));
                let mut h = [[0.0; N]; N];
                generated::mass_matrix(&qa, &generated::THETA_NOMINAL, &mut h);
                let h_oracle = dynreg_codegen::dynamics::mass_matrix(&model, &q);
                for i in 0..N {
                    worst = worst.max(rel_err_slice(&h[i], h_oracle.row(i).transpose().as_slice()));
                    assert_eq!(
                        h[i][(i + 1) % N],
                        h[(i + 1) % N][i],
                        "H symmetric by construction"
                    );
                }
                let mut c = [[0.0; N]; N];
                generated::coriolis_matrix(&qa, &qda, &generated::THETA_NOMINAL, &mut c);
                let zero = vec![0.0; N];
                let bias = rnea::inverse_dynamics(&model, &q, &qd, &zero)
                    - rnea::inverse_dynamics(&model, &q, &zero, &zero);
                let cq: Vec<f64> = (0..N)
                    .map(|i| (0..N).map(|j| c[i][j] * qd[j]).sum())
                    .collect();
                worst = worst.max(rel_err_slice(&cq, bias.as_slice()));
            }
            assert_eq!(theta_full.len(), layout.count(&model));
            assert!(worst < TOL, "worst relative error {worst:e}");
        }
    };
}

/// The generated Slotine–Li regressor's Coriolis matrix on the PUMA:
/// `C e_j = Y(q, q̇, e_j, 0) θ − g(q)`, and `Ḣ − 2C` is skew-symmetric
/// (`Ḣ` by central differences of the oracle mass matrix).
#[test]
fn puma560_slotine_li_coriolis_is_skew() {
    use dynreg::puma560 as g;
    let model = shipped("puma560.toml").rigid_only();
    for (q, qd, _) in states(6, 50, 41) {
        let (qa, qda): ([f64; 6], [f64; 6]) = (
            q.clone().try_into().unwrap(),
            qd.clone().try_into().unwrap(),
        );
        let mut grav = [0.0; 6];
        g::gravity(&qa, &g::THETA_NOMINAL, &mut grav);
        let mut c = nalgebra::DMatrix::zeros(6, 6);
        for j in 0..6 {
            let mut e = [0.0; 6];
            e[j] = 1.0;
            let mut y = [[0.0; g::NUM_PARAMS]; 6];
            g::slotine_li_regressor(&qa, &qda, &e, &[0.0; 6], &mut y);
            for i in 0..6 {
                c[(i, j)] = (0..g::NUM_PARAMS)
                    .map(|k| y[i][k] * g::THETA_NOMINAL[k])
                    .sum::<f64>()
                    - grav[i];
            }
        }
        let h = 1e-6;
        let shift = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
        let hdot = (dynreg_codegen::dynamics::mass_matrix(&model, &shift(h))
            - dynreg_codegen::dynamics::mass_matrix(&model, &shift(-h)))
            / (2.0 * h);
        let n = &hdot - 2.0 * &c;
        let skew = (&n + n.transpose()).amax() / hdot.amax().max(1.0);
        assert!(skew < 1e-6, "Ḣ − 2C not skew: {skew:e}");
    }
}

/// A base-parameter module: `Y_b` is the full regressor's independent
/// columns, `THETA_NOMINAL = BASE_MAP θ`, and `Y_b θ_b`, the generated
/// torque and the Slotine–Li regressor times `θ_b` equal the oracle's.
macro_rules! check_base_module {
    ($module:ident, $file:expr, $kind:expr, $drive:expr, $columns:expr) => {
        #[test]
        fn $module() {
            use dynreg::$module as generated;
            const N: usize = generated::DOF;
            let model = shipped($file);
            let model = if $drive { model } else { model.rigid_only() };
            let layout = ParamLayout::new($kind, $drive);
            let set = column_set(&model, layout, $columns).unwrap();
            assert_eq!(generated::NUM_PARAMS, set.kept.len());
            assert_eq!(generated::NUM_FULL_PARAMS, layout.count(&model));
            let theta = layout.nominal(&model);
            let theta_b: Vec<f64> = (0..generated::NUM_PARAMS)
                .map(|b| {
                    (0..generated::NUM_FULL_PARAMS)
                        .map(|c| generated::BASE_MAP[b][c] * theta[c])
                        .sum()
                })
                .collect();
            assert!(rel_err_slice(&theta_b, &generated::THETA_NOMINAL) < 1e-12);
            // The base parameters left out are those of the full base set
            // that the module does not keep, each nominally zero.
            let base = dynreg_codegen::base_parameters::base_parameters(&model, layout, 0).unwrap();
            let left_out = base.independent.len() - generated::NUM_PARAMS;
            assert_eq!(generated::NUM_DROPPED_BASE, left_out);
            let scale = theta_b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for row in &generated::DROPPED_BASE_MAP {
                let value: f64 = row.iter().zip(&theta).map(|(k, t)| k * t).sum();
                assert!(
                    value.abs() <= 1e-12 * scale,
                    "left-out base parameter {value:e}"
                );
            }
            let mut worst = 0.0f64;
            for (q, qd, qdd) in states(N, 500, 31) {
                let arr = |v: &[f64]| -> [f64; N] { v.try_into().unwrap() };
                let (qa, qda, qdda) = (arr(&q), arr(&qd), arr(&qdd));
                let mut y = [[0.0; generated::NUM_PARAMS]; N];
                generated::regressor(&qa, &qda, &qdda, &mut y);
                let generic = regressor(&model, layout, &q, &qd, &qdd);
                for i in 0..N {
                    for (k, &c) in set.kept.iter().enumerate() {
                        worst =
                            worst.max((y[i][k] - generic[(i, c)]).abs() / generic.amax().max(1.0));
                    }
                }
                let oracle = rnea::inverse_dynamics(&model, &q, &qd, &qdd);
                let mut tau = [0.0; N];
                generated::inverse_dynamics(&qa, &qda, &qdda, &generated::THETA_NOMINAL, &mut tau);
                worst = worst.max(rel_err_slice(&tau, oracle.as_slice()));
                let yb_theta: Vec<f64> = (0..N)
                    .map(|i| {
                        (0..generated::NUM_PARAMS)
                            .map(|k| y[i][k] * generated::THETA_NOMINAL[k])
                            .sum()
                    })
                    .collect();
                worst = worst.max(rel_err_slice(&yb_theta, oracle.as_slice()));
                let qd_ref: [f64; N] = std::array::from_fn(|i| 0.6 * qd[i] + 0.2 * q[i]);
                let mut y_sl = [[0.0; generated::NUM_PARAMS]; N];
                generated::slotine_li_regressor(&qa, &qda, &qd_ref, &qdda, &mut y_sl);
                let sl: Vec<f64> = (0..N)
                    .map(|i| {
                        (0..generated::NUM_PARAMS)
                            .map(|k| y_sl[i][k] * generated::THETA_NOMINAL[k])
                            .sum()
                    })
                    .collect();
                let passivity = dynreg_codegen::dynamics::passivity_torque(
                    &model,
                    &q,
                    &qd,
                    &qd_ref,
                    &qdd,
                    &model.gravity,
                );
                worst = worst.max(rel_err_slice(&sl, passivity.as_slice()));
            }
            assert!(worst < 1e-9, "worst relative error {worst:e}");
        }
    };
}

// Every module of `models/registry.rs` against the oracle (f32 modules:
// `puma560_f32_error_bound`).
macro_rules! registry {
    (@check $module:ident, $file:literal, $params:ident, F64, Recursive, $drive:literal, Default) => {
        check_module!($module, $module, $file, ParamKind::$params, $drive);
    };
    (@check $module:ident, $file:literal, $params:ident, F64, Closed, $drive:literal, Default) => {
        check_closed_module!($module, $module, $file);
    };
    (@check $module:ident, $file:literal, $params:ident, F64, Recursive, $drive:literal, $columns:ident) => {
        check_base_module!($module, $file, ParamKind::$params, $drive, Columns::$columns);
    };
    (@check $module:ident, $file:literal, $params:ident, F32, $form:ident, $drive:literal, $columns:ident) => {};
    ($($(#[$doc:meta])* $module:ident: $file:literal, $params:ident, $scalar:ident, $form:ident, drive = $drive:literal, columns = $columns:ident;)*) => {
        $(registry!(@check $module, $file, $params, $scalar, $form, $drive, $columns);)*
    };
}

include!("../models/registry.rs");

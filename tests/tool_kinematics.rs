//! Tool-frame kinematics (`codegen::kinematics::tool_kinematics`) on random
//! trees: pose against forward kinematics, the Jacobian against the
//! geometric Jacobian and finite differences of the pose, `J̇ q̇` against
//! finite differences of `J q̇` along the motion; the generator's graphs
//! (with mimic joints folded) and the compiled `tool_*` functions of the
//! shipped chains against the generic code and finite differences.

mod common;

use common::*;
use dynreg_codegen::Model;
use dynreg_codegen::expr::Input;
use dynreg_codegen::kinematics::{
    frame_pose, geometric_jacobian, tool_kinematics, tool_kinematics_in_coordinates,
};
use dynreg_codegen::model::Frame;
use dynreg_codegen::symbolic::symbolic_tool;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;

fn jacobian(model: &Model, frame: &Frame, q: &[f64]) -> DMatrix<f64> {
    let k = tool_kinematics(model, frame, q, &vec![0.0; q.len()]);
    DMatrix::from_fn(6, q.len(), |r, c| k.columns[c][r])
}

fn check(model: &Model, frame: &Frame, q: &[f64], qd: &[f64]) -> Result<(), String> {
    let n = q.len();
    let k = tool_kinematics(model, frame, q, qd);
    let pose = frame_pose(model, q, &frame.name).ok_or("frame")?;
    let r_fk = pose.rotation.to_rotation_matrix().into_inner();
    if (k.position - pose.translation.vector).amax() > 1e-12 || (k.rotation - r_fk).amax() > 1e-12 {
        return Err("pose differs from forward kinematics".into());
    }
    let j = jacobian(model, frame, q);
    if let Some(b) = frame.body {
        let g = geometric_jacobian(model, q, b, &frame.offset.translation.vector);
        if (&j - &g).amax() > 1e-12 * g.amax().max(1.0) {
            return Err(format!("J differs from the geometric Jacobian:\n{j}\n{g}"));
        }
    }
    let h = 1e-6;
    let shifted =
        |d: &[f64], s: f64| -> Vec<f64> { q.iter().zip(d).map(|(a, b)| a + s * b).collect() };
    for c in 0..n {
        let e: Vec<f64> = (0..n).map(|i| if i == c { 1.0 } else { 0.0 }).collect();
        let (plus, minus) = (
            tool_kinematics(model, frame, &shifted(&e, h), qd),
            tool_kinematics(model, frame, &shifted(&e, -h), qd),
        );
        let v = (plus.position - minus.position) / (2.0 * h);
        let dr: Matrix3<f64> = (plus.rotation - minus.rotation) / (2.0 * h);
        let w_skew = dr * k.rotation.transpose();
        let w = Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
        for r in 0..3 {
            if (v[r] - j[(r, c)]).abs() > 1e-6 || (w[r] - j[(3 + r, c)]).abs() > 1e-6 {
                return Err(format!("column {c} differs from finite differences"));
            }
        }
    }
    let qd_v = DVector::from_column_slice(qd);
    let fd = (jacobian(model, frame, &shifted(qd, h)) * &qd_v
        - jacobian(model, frame, &shifted(qd, -h)) * &qd_v)
        / (2.0 * h);
    let bias = DVector::from_column_slice(&k.bias);
    if (&bias - &fd).amax() > 1e-5 * fd.amax().max(1.0) {
        return Err(format!("J̇ q̇ {bias} vs finite differences {fd}"));
    }
    let jd_fd = (jacobian(model, frame, &shifted(qd, h))
        - jacobian(model, frame, &shifted(qd, -h)))
        / (2.0 * h);
    let jd = DMatrix::from_fn(6, n, |r, c| k.column_rates[c][r]);
    if (&jd - &jd_fd).amax() > 1e-5 * jd_fd.amax().max(1.0) {
        return Err(format!("J̇ {jd} vs finite differences {jd_fd}"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_trees((text, model) in urdf_model_strategy(6), seed in any::<u8>()) {
        for frame in model.frames.iter().filter(|f| f.body.is_some()) {
            for (q, qd, _) in states(model.dof(), 2, seed) {
                check(&model, frame, &q, &qd).map_err(|e| TestCaseError::fail(format!("{}: {e}\n{text}", frame.name)))?;
            }
        }
    }

    #[test]
    fn random_chains((text, model) in dh_model_strategy(6), seed in any::<u8>()) {
        let frame = model.frames.last().unwrap().clone();
        for (q, qd, _) in states(model.dof(), 2, seed) {
            check(&model, &frame, &q, &qd).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }
}

/// The generic tool kinematics in coordinates (mimic columns folded), as
/// `(position, rotation row-major, J, J̇ q̇)`.
fn in_coordinates(
    model: &Model,
    frame: &Frame,
    q: &[f64],
    qd: &[f64],
) -> (Vec<f64>, Vec<f64>, DMatrix<f64>, Vec<f64>) {
    let k = tool_kinematics_in_coordinates(model, frame, q, qd);
    let j = DMatrix::from_fn(6, model.nq(), |r, c| k.columns[c][r]);
    (
        k.position.as_slice().to_vec(),
        k.rotation.transpose().as_slice().to_vec(),
        j,
        k.bias.to_vec(),
    )
}

/// The generic `J̇` in coordinates, row-major.
fn jacobian_rate_rows(model: &Model, frame: &Frame, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let k = tool_kinematics_in_coordinates(model, frame, q, qd);
    (0..6)
        .flat_map(|r| k.column_rates.iter().map(move |c| c[r]))
        .collect()
}

fn interpret(model: &Model, frame: &Frame, q: &[f64], qd: &[f64]) -> Result<(), String> {
    let sym = symbolic_tool(model, frame, usize::MAX).map_err(|n| format!("{n} nodes"))?;
    let w = [0.3, -1.2, 0.7, 0.05, -0.4, 0.9];
    let v = sym.graph.evaluate(|kind, i| match kind {
        Input::Q => q[i as usize],
        Input::Qd => qd[i as usize],
        Input::W => w[i as usize],
        _ => f64::NAN,
    });
    let (p, r, j, bias) = in_coordinates(model, frame, q, qd);
    let get = |ids: &[u32]| ids.iter().map(|&id| v[id as usize]).collect::<Vec<f64>>();
    let flat = |m: &[Vec<u32>]| m.iter().flat_map(|row| get(row)).collect::<Vec<f64>>();
    let j_rows: Vec<f64> = (0..6)
        .flat_map(|r| (0..model.nq()).map(move |c| (r, c)))
        .map(|(r, c)| j[(r, c)])
        .collect();
    let jtw = j.transpose() * DVector::from_column_slice(&w);
    for (name, a, b) in [
        ("position", get(&sym.position), p),
        ("rotation", flat(&sym.rotation), r),
        ("jacobian", flat(&sym.jacobian), j_rows),
        ("bias", get(&sym.bias), bias),
        (
            "J̇",
            flat(&sym.jacobian_rate),
            jacobian_rate_rows(model, frame, q, qd),
        ),
        (
            "Jᵀw",
            get(&sym.jacobian_transpose_w),
            jtw.as_slice().to_vec(),
        ),
    ] {
        if rel_err_slice(&a, &b) > 1e-12 {
            return Err(format!("{name}: graph {a:?} generic {b:?}"));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn generator_graph_on_random_trees((text, model) in urdf_model_strategy(5), seed in any::<u8>()) {
        let frame = model.frames.iter().rev().find(|f| f.body.is_some()).unwrap().clone();
        for (q, qd, _) in states(model.nq(), 2, seed) {
            interpret(&model, &frame, &q, &qd).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }
}

#[test]
fn generator_graph_with_mimic_joints() {
    let model = shipped("gripper_mimic.urdf");
    for name in ["finger_right", "finger_left", "wrist"] {
        let frame = model.frame(name).unwrap().clone();
        for (q, qd, _) in states(model.nq(), 10, 3) {
            interpret(&model, &frame, &q, &qd).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

macro_rules! check_generated_tool {
    ($test:ident, $module:ident, $file:expr) => {
        #[test]
        fn $test() {
            use dynreg::$module as generated;
            const N: usize = generated::DOF;
            let model = shipped($file);
            let frame = model.frame(generated::TOOL_FRAME).unwrap().clone();
            let mut worst = 0.0f64;
            for (q, qd, _) in states(N, 200, 8) {
                let (qa, qda): ([f64; N], [f64; N]) = (
                    q.clone().try_into().unwrap(),
                    qd.clone().try_into().unwrap(),
                );
                let (mut p, mut r, mut j, mut a) =
                    ([0.0; 3], [[0.0; 3]; 3], [[0.0; N]; 6], [0.0; 6]);
                generated::tool_pose(&qa, &mut p, &mut r);
                generated::tool_jacobian(&qa, &mut j);
                generated::tool_bias_acceleration(&qa, &qda, &mut a);
                let w = [1.0, -2.0, 0.5, 0.1, 0.2, -0.3];
                let mut tau = [0.0; N];
                generated::tool_jacobian_transpose_times(&qa, &w, &mut tau);
                let (gp, gr, gj, gb) = in_coordinates(&model, &frame, &q, &qd);
                worst = worst.max(rel_err_slice(&p, &gp));
                worst = worst.max(rel_err_slice(&r.concat(), &gr));
                let j_rows: Vec<f64> = j.iter().flatten().copied().collect();
                let g_rows: Vec<f64> = (0..6)
                    .flat_map(|row| (0..N).map(move |c| (row, c)))
                    .map(|(row, c)| gj[(row, c)])
                    .collect();
                worst = worst.max(rel_err_slice(&j_rows, &g_rows));
                worst = worst.max(rel_err_slice(&a, &gb));
                let jtw: Vec<f64> = (0..N)
                    .map(|c| (0..6).map(|row| j[row][c] * w[row]).sum())
                    .collect();
                worst = worst.max(rel_err_slice(&tau, &jtw));
                let mut jd = [[0.0; N]; 6];
                generated::tool_jacobian_derivative(&qa, &qda, &mut jd);
                let jd_rows: Vec<f64> = jd.iter().flatten().copied().collect();
                worst = worst.max(rel_err_slice(
                    &jd_rows,
                    &jacobian_rate_rows(&model, &frame, &q, &qd),
                ));
                let jd_qd: Vec<f64> = jd
                    .iter()
                    .map(|row| (0..N).map(|c| row[c] * qda[c]).sum())
                    .collect();
                worst = worst.max(rel_err_slice(&jd_qd, &a));
                // The fused kernel evaluates the same expressions: equal to the bit.
                let (mut fp, mut fr, mut fj, mut fjd) =
                    ([0.0; 3], [[0.0; 3]; 3], [[0.0; N]; 6], [[0.0; N]; 6]);
                generated::tool_kinematics(&qa, &qda, &mut fp, &mut fr, &mut fj, &mut fjd);
                assert_eq!((fp, fr, fj, fjd), (p, r, j, jd), "tool_kinematics");
                // With the step's shared trigonometry: equal to the bit.
                let (mut sin, mut cos) = ([f64::NAN; N], [f64::NAN; N]);
                generated::joint_trig(&qa, &mut sin, &mut cos);
                let (mut tp, mut tr, mut tj, mut tjd) =
                    ([0.0; 3], [[0.0; 3]; 3], [[0.0; N]; 6], [[0.0; N]; 6]);
                generated::tool_kinematics_with_trig(
                    &sin, &cos, &qa, &qda, &mut tp, &mut tr, &mut tj, &mut tjd,
                );
                assert_eq!(
                    (tp, tr, tj, tjd),
                    (p, r, j, jd),
                    "tool_kinematics_with_trig"
                );
                let mut tau_t = [f64::NAN; N];
                generated::tool_jacobian_transpose_times_with_trig(&sin, &cos, &qa, &w, &mut tau_t);
                assert_eq!(tau_t, tau, "tool_jacobian_transpose_times_with_trig");
                // The generated Jacobian against finite differences of the generated pose.
                let h = 1e-6;
                for c in 0..N {
                    let (mut qp, mut qm) = (qa, qa);
                    qp[c] += h;
                    qm[c] -= h;
                    let (mut pp, mut rp, mut pm, mut rm) =
                        ([0.0; 3], [[0.0; 3]; 3], [0.0; 3], [[0.0; 3]; 3]);
                    generated::tool_pose(&qp, &mut pp, &mut rp);
                    generated::tool_pose(&qm, &mut pm, &mut rm);
                    for k in 0..3 {
                        assert!(
                            ((pp[k] - pm[k]) / (2.0 * h) - j[k][c]).abs() < 1e-6,
                            "J[{k}][{c}] vs finite differences"
                        );
                    }
                }
            }
            assert!(worst < 1e-12, "worst relative error {worst:e}");
        }
    };
}

check_generated_tool!(puma560_tool, puma560, "puma560.toml");
check_generated_tool!(kuka_like_7dof_tool, kuka_like_7dof, "kuka_like_7dof.urdf");
check_generated_tool!(puma560_closed_tool, puma560_closed, "puma560.toml");

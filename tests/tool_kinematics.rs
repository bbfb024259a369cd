//! Tool-frame kinematics (`codegen::kinematics::tool_kinematics`) on random
//! trees: pose against forward kinematics, the Jacobian against the
//! geometric Jacobian and finite differences of the pose, `J̇ q̇` against
//! finite differences of `J q̇` along the motion.

mod common;

use common::*;
use dynreg_codegen::Model;
use dynreg_codegen::kinematics::{frame_pose, geometric_jacobian, tool_kinematics};
use dynreg_codegen::model::Frame;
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

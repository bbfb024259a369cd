//! The closed-form (Lagrangian) regressor against the recursive one and the
//! oracle, through the graph interpreter: Y, τ, g, H (against the oracle's
//! mass matrix) and the Christoffel C (`C q̇` = velocity terms, `Ḣ − 2C`
//! skew) on random chains and trees and on the shipped models.

mod common;

use common::*;
use dynreg_codegen::dynamics::{gravity_torque, mass_matrix};
use dynreg_codegen::expr::Input;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_closed_form::closed_form;
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::{Model, rnea};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

const TOL: f64 = 1e-12;

fn check(model: &Model, layout: ParamLayout, count: usize, seed: u8) -> Result<(), String> {
    let n = model.dof();
    let cf = closed_form(model, layout);
    let theta = layout.nominal(model);
    for (q, qd, qdd) in states(n, count, seed) {
        let eval = |q: &[f64], qd: &[f64]| {
            cf.graph.evaluate(|kind, i| match kind {
                Input::Q => q[i as usize],
                Input::Qd => qd[i as usize],
                Input::Qdd => qdd[i as usize],
                Input::Theta => theta[i as usize],
                Input::S | Input::QdRef | Input::QddRef | Input::W | Input::Sin | Input::Cos => 0.0,
            })
        };
        let v = eval(&q, &qd);
        let y = DMatrix::from_fn(n, layout.count(model), |i, k| v[cf.y[i][k] as usize]);
        let e = rel_err(&y, &regressor(model, layout, &q, &qd, &qdd));
        if e > TOL {
            return Err(format!("closed-form Y vs recursive: {e:e}"));
        }
        let tau = DVector::from_iterator(n, cf.tau.iter().map(|&id| v[id as usize]));
        let e = rel_err(&tau, &rnea::inverse_dynamics(model, &q, &qd, &qdd));
        if e > TOL {
            return Err(format!("closed-form τ vs Newton–Euler: {e:e}"));
        }
        let g = DVector::from_iterator(n, cf.gravity.iter().map(|&id| v[id as usize]));
        let e = rel_err(&g, &gravity_torque(model, &q));
        if e > TOL {
            return Err(format!("closed-form g vs Newton–Euler: {e:e}"));
        }
        let h_of = |v: &[f64]| DMatrix::from_fn(n, n, |i, j| v[cf.mass_matrix[i][j] as usize]);
        let h = h_of(&v);
        let e = rel_err(&h, &mass_matrix(model, &q));
        if e > TOL {
            return Err(format!("closed-form H vs Newton–Euler columns: {e:e}"));
        }
        let c = DMatrix::from_fn(n, n, |i, j| v[cf.coriolis[i][j] as usize]);
        let zero = vec![0.0; n];
        let bias =
            rnea::inverse_dynamics(&model.rigid_only(), &q, &qd, &zero) - gravity_torque(model, &q);
        let e = rel_err(&(&c * DVector::from_column_slice(&qd)), &bias);
        if e > TOL {
            return Err(format!("Christoffel C q̇ vs Newton–Euler: {e:e}"));
        }
        let step = 1e-6;
        let shift = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
        let hdot =
            (h_of(&eval(&shift(step), &qd)) - h_of(&eval(&shift(-step), &qd))) / (2.0 * step);
        let skew = &hdot - 2.0 * &c;
        let e = (&skew + skew.transpose()).amax() / hdot.amax().max(1.0);
        if e > 1e-6 {
            return Err(format!("Ḣ − 2C not skew: {e:e}"));
        }
    }
    Ok(())
}

#[test]
fn shipped_models() {
    for name in [
        "puma560.toml",
        "worked_example_2dof.toml",
        "impedance_2dof.toml",
        "case_study_4dof.toml",
        "puma_planar_235.toml",
        "kuka_like_7dof.urdf",
    ] {
        let model = shipped(name);
        for (kind, drive) in [(ParamKind::Ten, true), (ParamKind::Sixteen, false)] {
            let m = if drive {
                model.clone()
            } else {
                model.rigid_only()
            };
            check(&m, ParamLayout::new(kind, drive), 20, 3)
                .unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn random_trees((text, model) in urdf_model_strategy(5), seed in any::<u8>()) {
        check(&model.rigid_only(), ParamLayout::new(ParamKind::Ten, false), 3, seed).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }

    #[test]
    fn random_dh((text, model) in dh_model_strategy(5), seed in any::<u8>()) {
        check(&model, ParamLayout::new(ParamKind::Sixteen, true), 3, seed).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }
}

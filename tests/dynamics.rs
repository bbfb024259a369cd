//! The generic dynamics against independent computations: Newton–Euler,
//! linearity, `Y16 = Y10·L`, mass-matrix properties, `Ḣ − 2C` skew and the
//! energy balance, on random URDF trees and DH chains and on the shipped
//! models.

mod common;

use common::*;
use dynreg_codegen::Model;
use dynreg_codegen::dynamics::{
    coriolis_matrix, forward_dynamics, gravity_torque, kinetic_energy, mass_matrix,
    potential_energy,
};
use dynreg_codegen::params::{ParamKind, ParamLayout, l_matrix};
use dynreg_codegen::regressor_recursive::{
    inverse_dynamics, regressor, regressor_projected, regressor_transpose_times,
};
use dynreg_codegen::rnea;
use nalgebra::DVector;
use proptest::prelude::*;

const TOL: f64 = 1e-10;

/// Every regressor identity at one state; returns a description of the
/// first failure.
fn check_regressors(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), String> {
    let tau = rnea::inverse_dynamics(model, q, qd, qdd);
    for drive in [false, true] {
        let l10 = ParamLayout::new(ParamKind::Ten, drive);
        let l16 = ParamLayout::new(ParamKind::Sixteen, drive);
        let expected = if drive {
            tau.clone()
        } else {
            rnea::inverse_dynamics(&model.rigid_only(), q, qd, qdd)
        };
        let y10 = regressor(model, l10, q, qd, qdd);
        let y16 = regressor(model, l16, q, qd, qdd);
        let t10 = l10.nominal(model);
        let t16 = l16.nominal(model);
        let e = rel_err(&(&y10 * &t10), &expected);
        if e > TOL {
            return Err(format!("Y10 θ10 vs Newton–Euler (drive {drive}): {e:e}"));
        }
        let e = rel_err(&(&y16 * &t16), &expected);
        if e > TOL {
            return Err(format!("Y16 θ16 vs Newton–Euler (drive {drive}): {e:e}"));
        }
        for (layout, y) in [(l10, &y10), (l16, &y16)] {
            let e = rel_err(&regressor_projected(model, layout, q, qd, qdd), y);
            if e > TOL {
                return Err(format!(
                    "projected vs column-transport inward pass ({layout:?}): {e:e}"
                ));
            }
        }
        let e = rel_err(&(&y10 * l_matrix(model, drive)), &y16);
        if e > TOL {
            return Err(format!("Y16 vs Y10·L (drive {drive}): {e:e}"));
        }
        let e = rel_err(&(l_matrix(model, drive) * &t16), &t10);
        if e > TOL {
            return Err(format!("θ10 vs L θ16: {e:e}"));
        }
        let s: Vec<f64> = qd.iter().zip(q).map(|(a, b)| a - 0.5 * b).collect();
        let yts = regressor_transpose_times(model, l10, q, qd, qdd, &s);
        let e = rel_err_slice(
            &yts,
            (y10.transpose() * nalgebra::DVector::from_column_slice(&s)).as_slice(),
        );
        if e > TOL {
            return Err(format!("Yᵀ s (O(n)) vs the transpose of Y: {e:e}"));
        }
        let id = inverse_dynamics(model, l10, q, qd, qdd, t10.as_slice());
        let e = rel_err_slice(&id, expected.as_slice());
        if e > TOL {
            return Err(format!("inverse dynamics from θ (drive {drive}): {e:e}"));
        }
    }
    Ok(())
}

/// Column k of Y is Newton–Euler of the model whose parameters are e_k:
/// checked through the θ-contracted inverse dynamics at θ = e_k.
fn check_linearity(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), String> {
    for kind in [ParamKind::Ten, ParamKind::Sixteen] {
        let layout = ParamLayout::new(kind, true);
        let y = regressor(model, layout, q, qd, qdd);
        for k in 0..y.ncols() {
            let mut theta = vec![0.0; y.ncols()];
            theta[k] = 1.0;
            let col = inverse_dynamics(model, layout, q, qd, qdd, &theta);
            let e = rel_err_slice(&col, y.column(k).as_slice());
            if e > TOL {
                return Err(format!("column {k} of {kind:?}: {e:e}"));
            }
        }
    }
    Ok(())
}

/// Column k of Y10 against the oracle Newton–Euler of a model whose body
/// inertias are rebuilt from θ10 = e_k... for the mass and first moments,
/// which map to physical bodies directly.
fn check_mass_columns(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), String> {
    let layout = ParamLayout::new(ParamKind::Ten, false);
    let y = regressor(model, layout, q, qd, qdd);
    for body in 0..model.dof() {
        // A unit point mass at the body origin: θ10 = e_m.
        let mut point = model.rigid_only();
        point.attachments.clear();
        for b in &mut point.bodies {
            b.inertia = dynreg_codegen::model::RigidInertia::zero();
        }
        point.bodies[body].inertia.mass = 1.0;
        let tau = rnea::inverse_dynamics(&point, q, qd, qdd);
        let e = rel_err_slice(tau.as_slice(), y.column(10 * body).as_slice());
        if e > TOL {
            return Err(format!("mass column of body {body}: {e:e}"));
        }
    }
    Ok(())
}

fn check_mass_matrix(model: &Model, q: &[f64], qd: &[f64]) -> Result<(), String> {
    let n = model.dof();
    let h = mass_matrix(model, q);
    let asym = rel_err(&h, &h.transpose());
    if asym > TOL {
        return Err(format!("H not symmetric: {asym:e}"));
    }
    if h.clone().cholesky().is_none() {
        return Err(format!("H not positive definite: {h}"));
    }
    // C q̇ + g + friction = Newton–Euler with q̈ = 0.
    let c = coriolis_matrix(model, q, qd);
    let g = gravity_torque(model, q);
    let zero = vec![0.0; n];
    let bias = rnea::inverse_dynamics(&model.rigid_only(), q, qd, &zero);
    let cq = &c * DVector::from_column_slice(qd) + g;
    let e = rel_err_slice(cq.as_slice(), bias.as_slice());
    if e > TOL {
        return Err(format!("C q̇ + g vs Newton–Euler: {e:e}"));
    }
    // Ḣ by central differences along q̇.
    let step = 1e-6;
    let plus: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + step * b).collect();
    let minus: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - step * b).collect();
    let hdot = (mass_matrix(model, &plus) - mass_matrix(model, &minus)) / (2.0 * step);
    let n_mat = &hdot - 2.0 * &c;
    let skew = (&n_mat + n_mat.transpose()).amax() / hdot.amax().max(1.0);
    if skew > 1e-6 {
        return Err(format!("Ḣ − 2C not skew: {skew:e}"));
    }
    Ok(())
}

/// d/dt (T + V) = q̇ᵀ (τ − f): the power balance along the motion that τ
/// produces, with the energy derivative by central differences.
fn check_energy(model: &Model, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<(), String> {
    let qdd = forward_dynamics(model, q, qd, tau).map_err(|e| format!("{e:?}"))?;
    let energy = |t: f64| {
        let qt: Vec<f64> = q
            .iter()
            .zip(qd)
            .zip(qdd.iter())
            .map(|((a, v), acc)| a + t * v + 0.5 * t * t * acc)
            .collect();
        let vt: Vec<f64> = qd
            .iter()
            .zip(qdd.iter())
            .map(|(v, acc)| v + t * acc)
            .collect();
        kinetic_energy(model, &qt, &vt) + potential_energy(model, &qt)
    };
    // Fourth-order central difference: fast joints (large q̈) stay accurate.
    let h = 1e-4;
    let de = (energy(-2.0 * h) - 8.0 * energy(-h) + 8.0 * energy(h) - energy(2.0 * h)) / (12.0 * h);
    let friction: Vec<f64> = model
        .joints
        .iter()
        .zip(qd)
        .map(|(j, v)| j.viscous * v + j.coulomb * rnea::sign(*v))
        .collect();
    let power: f64 = qd
        .iter()
        .zip(tau)
        .zip(&friction)
        .map(|((v, t), f)| v * (t - f))
        .sum();
    let scale = power.abs().max(kinetic_energy(model, q, qd)).max(1.0);
    if (de - power).abs() / scale > 1e-7 {
        return Err(format!("dE/dt {de} vs q̇ᵀ(τ − f) {power}"));
    }
    Ok(())
}

/// The Slotine–Li regressor against the independent spatial passivity
/// recursion, and against the plain regressor when `q̇_r = q̇`.
fn check_slotine_li(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<(), String> {
    use dynreg_codegen::dynamics::passivity_torque;
    use dynreg_codegen::regressor_slotine_li::regressor_slotine_li;
    let rigid = model.rigid_only();
    let qd_ref: Vec<f64> = qd.iter().zip(q).map(|(a, b)| 0.7 * a - 0.4 * b).collect();
    for kind in [ParamKind::Ten, ParamKind::Sixteen] {
        let layout = ParamLayout::new(kind, false);
        let y = regressor_slotine_li(&rigid, layout, q, qd, &qd_ref, qdd);
        let expected = passivity_torque(&rigid, q, qd, &qd_ref, qdd, &rigid.gravity);
        let e = rel_err(&(&y * layout.nominal(&rigid)), &expected);
        if e > TOL {
            return Err(format!(
                "Slotine–Li regressor ({kind:?}) vs passivity recursion: {e:e}"
            ));
        }
        let e = rel_err(
            &regressor_slotine_li(&rigid, layout, q, qd, qd, qdd),
            &regressor(&rigid, layout, q, qd, qdd),
        );
        if e > TOL {
            return Err(format!(
                "Slotine–Li regressor at q̇_r = q̇ vs Y ({kind:?}): {e:e}"
            ));
        }
        check_slotine_li_products(model, ParamLayout::new(kind, true), [q, qd, &qd_ref, qdd])?;
    }
    Ok(())
}

/// The O(n) Slotine–Li torque and `Yᵀ s` against `Y θ` and `Yᵀ s` of the
/// formed regressor, for an arbitrary θ and `s`, drive columns included.
fn check_slotine_li_products(
    model: &Model,
    layout: ParamLayout,
    state: [&[f64]; 4],
) -> Result<(), String> {
    use dynreg_codegen::regressor_slotine_li::{regressor_slotine_li, torque, transpose_times};
    let [q, qd, qd_ref, qdd_ref] = state;
    let y = regressor_slotine_li(model, layout, q, qd, qd_ref, qdd_ref);
    let theta: Vec<f64> = (0..y.ncols()).map(|k| (k as f64 * 0.37).sin()).collect();
    let s: Vec<f64> = (0..y.nrows()).map(|i| (i as f64 * 1.3).cos()).collect();
    let tau = DVector::from_vec(torque(model, layout, state, &theta));
    let e = rel_err(&tau, &(&y * DVector::from_column_slice(&theta)));
    if e > TOL {
        return Err(format!("O(n) Slotine–Li torque vs Y θ ({layout:?}): {e:e}"));
    }
    let yts = DVector::from_vec(transpose_times(model, layout, state, &s));
    let e = rel_err(&yts, &(y.transpose() * DVector::from_column_slice(&s)));
    if e > TOL {
        return Err(format!(
            "O(n) Slotine–Li Yᵀ s vs the formed Y ({layout:?}): {e:e}"
        ));
    }
    Ok(())
}

fn check_all(model: &Model, state: &(Vec<f64>, Vec<f64>, Vec<f64>)) -> Result<(), TestCaseError> {
    let (q, qd, qdd) = state;
    check_slotine_li(model, q, qd, qdd).map_err(TestCaseError::fail)?;
    check_regressors(model, q, qd, qdd).map_err(TestCaseError::fail)?;
    check_linearity(model, q, qd, qdd).map_err(TestCaseError::fail)?;
    check_mass_columns(model, q, qd, qdd).map_err(TestCaseError::fail)?;
    check_mass_matrix(model, q, qd).map_err(TestCaseError::fail)?;
    check_energy(model, q, qd, qdd).map_err(TestCaseError::fail)?;
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_urdf_trees((text, model) in urdf_model_strategy(7), seed in any::<u8>()) {
        for state in states(model.dof(), 3, seed) {
            check_all(&model, &state).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }

    #[test]
    fn random_dh_chains((text, model) in dh_model_strategy(7), seed in any::<u8>()) {
        for state in states(model.dof(), 3, seed) {
            check_all(&model, &state).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }
}

#[test]
fn shipped_models() {
    for name in [
        "puma560.toml",
        "puma560.urdf",
        "worked_example_2dof.toml",
        "impedance_2dof.toml",
        "case_study_4dof.toml",
        "puma_planar_235.toml",
    ] {
        let model = shipped(name);
        for state in states(model.dof(), 20, 7) {
            check_all(&model, &state).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

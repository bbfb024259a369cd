//! Body frames slid along their joint axes (`codegen::frame_slide`): the
//! slid model with `T θ` gives the joint torques of the model with θ, for
//! any θ (not only physical ones) and state, regrouped there too, and the
//! same Slotine–Li torque `Y(q, q̇, q̇_r, q̈_r) θ` for `q̇_r ≠ q̇`; every
//! named frame stays where it was; and the thesis PUMA's shoulder offsets
//! move as the module's doc says. The generated functions that take the
//! slid form are checked against Newton–Euler with the others
//! (tests/generated.rs, the graph interpreter on random trees and chains).

mod common;

use common::*;
use dynreg_codegen::expr::Input;
use dynreg_codegen::frame_slide::{FrameSlide, frame_slide};
use dynreg_codegen::generate::{Form, SlideFrames, build_symbolic};
use dynreg_codegen::kinematics::frame_pose;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::{inverse_dynamics, regressor};
use dynreg_codegen::regressor_slotine_li::torque;
use dynreg_codegen::regrouping::regrouped;
use dynreg_codegen::symbolic::{ThetaEntry, ThetaForm};
use dynreg_codegen::{Columns, Model};
use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const TOL: f64 = 1e-10;

/// A θ of every sign and scale, not a physical body's (`T` is linear).
fn arbitrary_theta(count: usize, seed: u8) -> Vec<f64> {
    let (a, b, c) = states(count, 1, seed).remove(0);
    (0..count).map(|k| a[k] + 0.1 * b[k] * c[k]).collect()
}

/// `τ` of the slid model from `T θ` (as given and regrouped there) against
/// `τ` of the model from θ, on a few states; the named frames in place.
fn slid_torques_agree(model: &Model, slide: &FrameSlide, seed: u8) -> Result<(), String> {
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let theta = arbitrary_theta(layout.count(model), seed);
    let moved = slide.theta(layout, &theta);
    let grouped = regrouped(&slide.model, layout, &moved);
    for (q, qd, qdd) in states(model.dof(), 3, seed) {
        let tau = inverse_dynamics(model, layout, &q, &qd, &qdd, &theta);
        for (what, t) in [("T θ", &moved), ("T θ regrouped", &grouped)] {
            let slid = inverse_dynamics(&slide.model, layout, &q, &qd, &qdd, t);
            let e = rel_err_slice(&slid, &tau);
            if e > TOL {
                return Err(format!("slid model from {what}: relative error {e:e}"));
            }
        }
        let qd_ref: Vec<f64> = qd.iter().zip(&q).map(|(v, x)| 0.6 * v - 0.3 * x).collect();
        let state = [&q[..], &qd[..], &qd_ref[..], &qdd[..]];
        let slotine_li = |model: &Model, theta: &[f64]| torque(model, layout, state, theta);
        let e = rel_err_slice(
            &slotine_li(&slide.model, &grouped),
            &slotine_li(model, &theta),
        );
        if e > TOL {
            return Err(format!("slid Slotine–Li torque: relative error {e:e}"));
        }
        for frame in &model.frames {
            let before = frame_pose(model, &q, &frame.name).unwrap();
            let after = frame_pose(&slide.model, &q, &frame.name).unwrap();
            let moved = (before.translation.vector - after.translation.vector).norm();
            if moved > 1e-12 * (1.0 + before.translation.vector.norm()) {
                return Err(format!("frame '{}' moved by {moved:e} m", frame.name));
            }
        }
    }
    Ok(())
}

#[test]
fn the_puma_shoulder_frame_slides_onto_the_base_axis() {
    let model = shipped("puma560.toml");
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let slide = frame_slide(&model, layout).expect("the PUMA's parallel axes 2 and 3 slide");
    assert_eq!(slide.shifts.len(), 6);
    // Along joint 2's axis, z in its own frame.
    let expected = Vector3::new(0.0, 0.0, -0.234);
    assert!(
        (slide.shifts[1] - expected).norm() < 1e-15,
        "{:?}",
        slide.shifts
    );
    assert!(
        slide
            .shifts
            .iter()
            .enumerate()
            .all(|(i, c)| i == 1 || *c == Vector3::zeros())
    );
    let origin = |i: usize| slide.model.joints[i].origin.translation.vector;
    assert_eq!(origin(1), Vector3::zeros());
    assert!((origin(2) - Vector3::new(0.432, 0.0, 0.14)).norm() < 1e-15);
    slid_torques_agree(&model, &slide, 7).unwrap();
}

/// The slid module's `τ`, `g` and `H` for the kept columns of `policy`
/// from an arbitrary θ of those columns, against the generic regressor's
/// columns times it (and its rows at rest, and its columns at `q̈ = e_j`
/// without gravity); returns how `τ` was built.
fn slid_module_agrees(model: &Model, policy: Columns, seed: u8) -> Result<ThetaEntry, String> {
    let layout = ParamLayout::new(ParamKind::Ten, false);
    let kept = dynreg_codegen::columns::column_set(model, layout, policy)?.kept;
    let sym = build_symbolic(
        model,
        layout,
        Form::Recursive,
        &kept,
        usize::MAX,
        SlideFrames::FewestOperations,
    )
    .map_err(|e| e.to_string())?
    .merged_with(SlideFrames::FewestOperations.signs());
    let theta_kept = arbitrary_theta(kept.len(), seed);
    let mut theta = vec![0.0; layout.count(model)];
    for (&c, &x) in kept.iter().zip(&theta_kept) {
        theta[c] = x;
    }
    let n = model.dof();
    for (q, qd, qdd) in states(n, 3, seed) {
        let values = sym.graph.evaluate(|kind, i| match kind {
            Input::Q => q[i as usize],
            Input::Qd => qd[i as usize],
            Input::Qdd => qdd[i as usize],
            Input::Theta => theta_kept[i as usize],
            _ => 0.0,
        });
        let read =
            |ids: &[u32]| -> Vec<f64> { ids.iter().map(|&id| values[id as usize]).collect() };
        let y_theta = |qd: &[f64], qdd: &[f64], flat: bool| {
            let m = if flat {
                model.with_gravity(Vector3::zeros())
            } else {
                model.clone()
            };
            regressor(&m, layout, &q, qd, qdd) * nalgebra::DVector::from_column_slice(&theta)
        };
        let rest = vec![0.0; n];
        let h: Vec<f64> = (0..n)
            .flat_map(|j| {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                y_theta(&rest, &e, true).iter().copied().collect::<Vec<_>>()
            })
            .collect();
        let checks = [
            (
                "τ",
                read(&sym.tau),
                y_theta(&qd, &qdd, false).as_slice().to_vec(),
            ),
            (
                "g",
                read(&sym.gravity),
                y_theta(&rest, &rest, false).as_slice().to_vec(),
            ),
            ("H", read(&sym.mass_matrix.concat()), h),
        ];
        for (what, graph, oracle) in checks {
            let e = rel_err_slice(&graph, &oracle);
            if e > TOL {
                return Err(format!(
                    "{policy:?} slid module {what}: relative error {e:e}"
                ));
            }
        }
    }
    Ok(sym.regrouped.tau)
}

#[test]
fn slid_modules_of_every_column_policy() {
    for name in [
        "puma560.toml",
        "kuka_like_7dof.urdf",
        "case_study_4dof.toml",
    ] {
        let model = shipped(name).rigid_only();
        for policy in [
            Columns::Full,
            Columns::Reduced,
            Columns::Base,
            Columns::BaseReduced,
        ] {
            let entry =
                slid_module_agrees(&model, policy, 11).unwrap_or_else(|e| panic!("{name}: {e}"));
            if name == "puma560.toml" && policy == Columns::BaseReduced {
                assert_eq!(entry.theta, ThetaForm::Slid);
            }
        }
    }
}

#[test]
fn a_prismatic_frame_moves_in_any_direction() {
    // A revolute base, a prismatic joint offset in x and z from it, a
    // revolute wrist offset from the slider: the slider's frame can take
    // the whole of its offset, which then sits at the wrist.
    let text = "name = \"slider\"\nconvention = \"modified\"\nangle_unit = \"rad\"\nproducts_of_inertia = \"tensor\"\ngravity = [0.0, 0.0, -9.81]\n\
        [[link]]\nname = \"l1\"\nalpha = 0.0\na = 0.0\nd = 0.0\nmass = 1.0\ncom = [0.1, 0.0, 0.0]\ninertia = [0.01, 0.01, 0.01, 0.0, 0.0, 0.0]\n\
        [[link]]\nname = \"l2\"\ntype = \"prismatic\"\nalpha = 1.0\na = 0.3\nd = 0.2\nmass = 2.0\ncom = [0.0, 0.05, 0.1]\ninertia = [0.02, 0.03, 0.01, 0.0, 0.0, 0.0]\n\
        [[link]]\nname = \"l3\"\nalpha = 0.5\na = 0.25\nd = 0.15\nmass = 0.5\ncom = [0.0, 0.0, 0.05]\ninertia = [0.002, 0.002, 0.001, 0.0, 0.0, 0.0]\n";
    let model =
        dynreg_codegen::dh::from_str(text, "slider.toml", &dynreg_codegen::LoadOptions::default())
            .unwrap();
    let slide = frame_slide(&model, ParamLayout::new(ParamKind::Ten, true)).unwrap();
    assert_ne!(slide.shifts[1], Vector3::zeros(), "{:?}", slide.shifts);
    assert_eq!(
        slide.model.joints[1].origin.translation.vector,
        Vector3::zeros()
    );
    slid_torques_agree(&model, &slide, 5).unwrap();
}

#[test]
fn no_slide_without_an_offset_to_remove() {
    // The planar arm's axes are parallel, but its offsets are all along x.
    let model = shipped("planar_3dof.toml");
    let layout = ParamLayout::new(ParamKind::Ten, true);
    assert!(frame_slide(&model, layout).is_none());
    assert!(frame_slide(&model, ParamLayout::new(ParamKind::Sixteen, true)).is_none());
}

#[test]
fn shipped_models() {
    for name in [
        "puma560.toml",
        "kuka_like_7dof.urdf",
        "case_study_4dof.toml",
    ] {
        let model = shipped(name);
        let layout = ParamLayout::new(ParamKind::Ten, true);
        let slide = frame_slide(&model, layout).unwrap_or_else(|| panic!("{name}: no slide"));
        slid_torques_agree(&model, &slide, 3).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_dh((text, model) in dh_model_strategy(6), seed in any::<u8>()) {
        if let Some(slide) = frame_slide(&model, ParamLayout::new(ParamKind::Ten, true)) {
            slid_torques_agree(&model, &slide, seed).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }

    #[test]
    fn random_trees((text, model) in urdf_model_strategy(6), seed in any::<u8>()) {
        if let Some(slide) = frame_slide(&model, ParamLayout::new(ParamKind::Ten, true)) {
            slid_torques_agree(&model, &slide, seed).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        }
    }
}

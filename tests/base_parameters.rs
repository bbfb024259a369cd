//! Base parameters (`codegen::base_parameters`): the count equals the
//! numerical rank of a freshly stacked regressor (columns scaled to unit
//! norm), `Y θ = Y_b θ_b` on fresh random states, the regrouping `K`
//! reproduces a freshly stacked regressor (`W_B K = W`, which makes it the
//! unique one), on every shipped model and on random trees and chains; the exact rules (`codegen::regrouping`)
//! preserve `Y θ` and leave nothing to the numerical step on the shipped
//! chains; and the classical counts.

mod common;

use common::*;
use dynreg_codegen::base_parameters::{BaseParameters, base_parameters, stacked_regressor};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::regrouping::regrouping;
use dynreg_codegen::{LoadOptions, Model, urdf};
use nalgebra::DVector;
use proptest::prelude::*;

/// Numerical rank by singular values of the stacked regressor with its
/// columns scaled to unit norm (columns below 1e-12 of the largest norm
/// dropped as rounding of a structural zero), tolerance 1e-8.
fn rank(model: &Model, layout: ParamLayout, states: usize) -> usize {
    let w = stacked_regressor(model, layout, states);
    let norms: Vec<f64> = w.column_iter().map(|c| c.norm()).collect();
    let scale = norms.iter().copied().fold(0.0, f64::max);
    let kept: Vec<usize> = (0..w.ncols())
        .filter(|&c| norms[c] > 1e-12 * scale)
        .collect();
    let mut scaled = w.select_columns(kept.iter());
    for (k, &c) in kept.iter().enumerate() {
        scaled.column_mut(k).unscale_mut(norms[c]);
    }
    let s = scaled.singular_values();
    let max = s.max();
    s.iter().filter(|&&x| x > 1e-8 * max).count()
}

fn check(model: &Model, layout: ParamLayout) -> Result<usize, String> {
    let base = base_parameters(model, layout, 0).unwrap();
    let r = base.independent.len();
    let expected = rank(model, layout, base.states + 20);
    if r != expected {
        return Err(format!("{r} base parameters, numerical rank {expected}"));
    }
    for (b, &c) in base.independent.iter().enumerate() {
        if (base.regrouping[(b, c)] - 1.0).abs() > 1e-9 {
            return Err(format!("K[{b}][{c}] = {}", base.regrouping[(b, c)]));
        }
    }
    separate_parts_stay_apart(model, layout, &base)?;
    let theta = layout.nominal(model);
    let theta_b = base.theta(&theta);
    for (q, qd, qdd) in states(model.nq(), 20, 77) {
        let y = regressor(model, layout, &q, &qd, &qdd);
        let full = &y * &theta;
        let reduced = base.regressor(&y) * &theta_b;
        let e = rel_err(&reduced, &full);
        if e > 1e-9 {
            return Err(format!("Y_b θ_b vs Y θ: {e:e}"));
        }
    }
    // K reproduces a fresh stack: W_B K = W (W_B has full column rank, so
    // this K is the unique one). Judged by its effect on the torques, not
    // entry by entry: an entry onto a column 1e-9 the size of the others is
    // only determined to 1e-7, and matters as little. (Fitted by SVD, K was
    // 1.5e-9 off on a random tree of 2 400: nalgebra's SVD reproduced W_B
    // to 5e-10 there; by QR every one of them is within 1e-12.)
    let w = stacked_regressor(model, layout, base.states + 7);
    let w_b = w.select_columns(base.independent.iter());
    let e = (&w_b * &base.regrouping - &w).amax() / w.amax();
    if e > 1e-11 {
        return Err(format!("W_B K vs W: {e:e}"));
    }
    // Any θ, not only the nominal one: τ depends on θ through K θ alone.
    let other = DVector::from_fn(layout.count(model), |i, _| ((i * 37 % 11) as f64) - 5.0);
    let (q, qd, qdd) = &states(model.nq(), 1, 5)[0];
    let y = regressor(model, layout, q, qd, qdd);
    let e = rel_err(&(base.regressor(&y) * base.theta(&other)), &(&y * &other));
    if e > 1e-8 {
        return Err(format!("arbitrary θ: {e:e}"));
    }
    Ok(r)
}

/// The shipped models without mimic joints.
const SHIPPED: [&str; 6] = [
    "puma560.toml",
    "kuka_like_7dof.urdf",
    "worked_example_2dof.toml",
    "impedance_2dof.toml",
    "case_study_4dof.toml",
    "puma_planar_235.toml",
];

#[test]
fn shipped_models() {
    for file in SHIPPED {
        let model = shipped(file);
        for layout in [
            ParamLayout::new(ParamKind::Ten, false),
            ParamLayout::new(ParamKind::Ten, true),
            ParamLayout::new(ParamKind::Sixteen, false),
        ] {
            check(&model, layout).unwrap_or_else(|e| panic!("{file} {layout:?}: {e}"));
        }
    }
}

/// Columns and joints linked where a column acts on a joint fall into
/// connected parts (a tree's branches below the root); the least squares
/// then separates into one problem per part, so `K` is zero between parts
/// but for rounding: at most 1e-10 once scaled to unit columns (`K[b][c]
/// |W_b| / |W_c|`; rounding reached 2e-12 in a random tree). Fitted by nalgebra's SVD, a random tree had 5e-9
/// there; pivoting a column 1e-7 the size of its proportional neighbours,
/// another had 8.7e-9.
fn separate_parts_stay_apart(
    model: &Model,
    layout: ParamLayout,
    base: &BaseParameters,
) -> Result<(), String> {
    let w = stacked_regressor(model, layout, base.states);
    let n = model.nq();
    // Union–find over joints: each column links the joints it acts on.
    let mut part: Vec<usize> = (0..n).collect();
    fn root(part: &mut [usize], mut j: usize) -> usize {
        while part[j] != j {
            j = part[j];
        }
        j
    }
    let acts = |c: usize| -> Vec<usize> {
        (0..n)
            .filter(|&j| (0..base.states).any(|k| w[(k * n + j, c)] != 0.0))
            .collect()
    };
    for c in 0..w.ncols() {
        let joints = acts(c);
        for pair in joints.windows(2) {
            let (a, b) = (root(&mut part, pair[0]), root(&mut part, pair[1]));
            part[a] = b;
        }
    }
    let mut part_of = |c: usize| acts(c).first().map(|&j| root(&mut part, j));
    let norm = |c: usize| w.column(c).norm();
    for (b, &own) in base.independent.iter().enumerate() {
        let own_part = part_of(own);
        for c in 0..w.ncols() {
            let scaled = base.regrouping[(b, c)] * norm(own) / norm(c).max(f64::MIN_POSITIVE);
            if part_of(c) != own_part && scaled.abs() > 1e-10 {
                return Err(format!(
                    "K[{b}][{c}] = {:e} ({scaled:e} scaled) between separate parts of the model",
                    base.regrouping[(b, c)]
                ));
            }
        }
    }
    Ok(())
}

/// Known counts: the planar two-link arm with gravity in its plane has six
/// (ZZ1R, MX1R, MY1, ZZ2, MX2, MY2; the worked example's separate payload
/// block regroups onto link 2's), the planar three-link arm nine.
#[test]
fn classical_counts() {
    let layout = ParamLayout::new(ParamKind::Ten, false);
    // Planar 2R and 3R arms with gravity in the plane: 6 and 9.
    assert_eq!(
        check(&shipped("worked_example_2dof.toml"), layout).unwrap(),
        6
    );
    assert_eq!(check(&shipped("puma_planar_235.toml"), layout).unwrap(), 9);
    // The PUMA 560 with full inertias: 36 (Gautier and Khalil's count).
    assert_eq!(check(&shipped("puma560.toml"), layout).unwrap(), 36);
}

/// `Y K_r θ = Y θ` for an arbitrary θ at fresh states.
fn check_rules(model: &Model, layout: ParamLayout) -> Result<(), String> {
    let Some(rules) = regrouping(model, layout) else {
        return Ok(());
    };
    let theta = DVector::from_fn(layout.count(model), |i, _| ((i * 53 % 17) as f64) - 8.0);
    let regrouped = &rules.k * &theta;
    for &c in &rules.eliminated {
        if regrouped[c] != 0.0 {
            return Err(format!("eliminated coordinate {c} is {}", regrouped[c]));
        }
    }
    for (q, qd, qdd) in states(model.nq(), 10, 91) {
        let y = regressor(model, layout, &q, &qd, &qdd);
        let e = rel_err(&(&y * &regrouped), &(&y * &theta));
        if e > 1e-10 {
            return Err(format!("Y K_r θ vs Y θ: {e:e}"));
        }
    }
    Ok(())
}

#[test]
fn exact_rules_preserve_the_torque_and_leave_nothing_numerical_on_the_shipped_chains() {
    let rigid = ParamLayout::new(ParamKind::Ten, false);
    for file in SHIPPED {
        let model = shipped(file);
        for layout in [rigid, ParamLayout::new(ParamKind::Ten, true)] {
            check_rules(&model, layout).unwrap_or_else(|e| panic!("{file} {layout:?}: {e}"));
        }
        let base = base_parameters(&model.rigid_only(), rigid, 0).unwrap();
        let numerical: Vec<&String> = base
            .names
            .iter()
            .zip(&base.exact)
            .filter(|(_, e)| !**e)
            .map(|(n, _)| n)
            .collect();
        assert!(
            numerical.is_empty(),
            "{file}: regrouped numerically: {numerical:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn rules_on_random_trees((text, model) in urdf_model_strategy(5)) {
        check_rules(&model, ParamLayout::new(ParamKind::Ten, true)).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }


    #[test]
    fn random_trees((text, model) in urdf_model_strategy(5)) {
        let layout = ParamLayout::new(ParamKind::Ten, false);
        check(&model.rigid_only(), layout).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }

    #[test]
    fn random_chains((text, model) in dh_model_strategy(5)) {
        let layout = ParamLayout::new(ParamKind::Ten, true);
        check(&model, layout).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
    }
}

/// pybullet's minitaur legs: the knee axis is parallel to the hip axis but
/// for a 4.6e-5 rad misalignment (an `rpy` of 1.57075 where π/2 was meant),
/// which makes four more parameters of the lower leg identifiable, through
/// columns 1e-9 the size of the others; and a light finger beside a heavy
/// arm. The count must still be the rank (scale-free), and `Y θ = Y_b θ_b`.
#[test]
fn small_but_independent_columns_count() {
    let inertial = |m: f64, i: f64| {
        format!(
            r#"<inertial><origin xyz="0.01 0.02 0.1"/><mass value="{m}"/><inertia ixx="{i}" ixy="0" ixz="0" iyy="{}" iyz="0" izz="{}"/></inertial>"#,
            1.3 * i,
            0.8 * i
        )
    };
    let joint = |name: &str, parent: &str, child: &str, rpy: &str, axis: &str| {
        format!(
            r#"<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0.045 -0.0145" rpy="{rpy}"/><axis xyz="{axis}"/></joint>"#
        )
    };
    let leg = format!(
        r#"<robot name="leg"><link name="base"/><link name="motor">{}</link><link name="upper"/><link name="lower">{}</link>{}{}<joint name="hip" type="fixed"><parent link="motor"/><child link="upper"/><origin rpy="-1.57075 0 0"/></joint></robot>"#,
        inertial(0.106, 1e-5),
        inertial(0.086, 4e-5),
        joint(
            "motor_joint",
            "base",
            "motor",
            "1.57075 0 3.141592",
            "0 0 1"
        ),
        joint("knee", "upper", "lower", "0 0 0", "0 1 0"),
    );
    let model = urdf::from_str(&leg, "leg.urdf", &LoadOptions::default()).unwrap();
    let layout = ParamLayout::new(ParamKind::Ten, false);
    // Exactly planar it would be the classical 6 (with the axes horizontal).
    assert_eq!(check(&model, layout).unwrap(), 10);
    let exact = leg.replace("1.57075", "1.5707963267948966");
    let planar = urdf::from_str(&exact, "leg.urdf", &LoadOptions::default()).unwrap();
    assert_eq!(check(&planar, layout).unwrap(), 6);

    let finger = format!(
        r#"<robot name="hand"><link name="base"/><link name="arm">{}</link><link name="finger">{}</link>{}{}</robot>"#,
        inertial(20.0, 0.5),
        inertial(0.002, 1e-8),
        joint("shoulder", "base", "arm", "0.3 0.2 0.1", "0 0 1"),
        joint("tip", "arm", "finger", "0.4 -0.7 0.2", "1 0 0"),
    );
    let model = urdf::from_str(&finger, "hand.urdf", &LoadOptions::default()).unwrap();
    check(&model, layout).unwrap();
}

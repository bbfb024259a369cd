//! Bodies symmetric about their joint axis (`codegen::axisymmetric`): the
//! inverse dynamics forms their wrenches before the joint's rotation. For
//! any θ with such bodies (chosen at random among arbitrary and
//! nearly symmetric ones, leaves and bodies with
//! children, on random DH chains and on URDF trees with general fixed
//! rotations), `τ` equals the regressor's `Y θ`, which never takes that
//! route; and the thesis PUMA's base-reduced torque, whose last body keeps
//! only `Izz`, built for the fewest operations no longer depends on `q₆`.

mod common;

use common::*;
use dynreg_codegen::columns::column_set;
use dynreg_codegen::expr::{Id, Input, Node};
use dynreg_codegen::generate::{Form, SlideFrames, build_symbolic};
use dynreg_codegen::model::JointKind;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::{Route, inverse_dynamics_routed, regressor};
use dynreg_codegen::{Columns, Model};
use nalgebra::{DVector, Matrix3, Unit, Vector3};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const TOL: f64 = 1e-10;

/// Where a body's symmetric tensors sit in its block, each with its six
/// entries' index pairs in layout order (`ParamLayout`'s documented
/// orders: Ten `[m, m·c (3), Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, Sixteen
/// `[m, m·p (3), m·pa·pb (xx, yy, zz, xy, xz, yz), Ixx, Iyy, Izz, Ixy, Ixz,
/// Iyz]`).
fn tensors(kind: ParamKind) -> Vec<(usize, [(usize, usize); 6])> {
    let ten = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];
    let sixteen = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
    match kind {
        ParamKind::Ten => vec![(4, ten)],
        ParamKind::Sixteen => vec![(4, sixteen), (10, sixteen)],
    }
}

/// Where tensor entry `(a, b)` sits among a block's six `pairs`.
fn pair_index(pairs: &[(usize, usize); 6], a: usize, b: usize) -> usize {
    let key = (a.min(b), a.max(b));
    pairs.iter().position(|&p| p == key).unwrap()
}

/// Makes body `d`'s block of θ symmetric about frame axis `k`: first moment
/// on the axis, no products with or across it, equal moments across it.
fn symmetrise(block: &mut [f64], kind: ParamKind, k: usize) {
    let (j, l) = ((k + 1) % 3, (k + 2) % 3);
    block[1 + j] = 0.0;
    block[1 + l] = 0.0;
    for (offset, pairs) in tensors(kind) {
        let at = |a, b| offset + pair_index(&pairs, a, b);
        for (a, b) in [(j, l), (j, k), (l, k)] {
            block[at(a, b)] = 0.0;
        }
        block[at(l, l)] = block[at(j, j)];
    }
}

/// Breaks one of the conditions [`symmetrise`] made (`which` of them,
/// cyclically): a first-moment component off the axis, a product, or
/// unequal moments across the axis.
fn break_symmetry(block: &mut [f64], kind: ParamKind, k: usize, which: usize) {
    let (j, l) = ((k + 1) % 3, (k + 2) % 3);
    let mut entries = vec![1 + j, 1 + l];
    for (offset, pairs) in tensors(kind) {
        let at = |a, b| offset + pair_index(&pairs, a, b);
        entries.extend([at(j, l), at(j, k), at(l, k), at(l, l)]);
    }
    block[entries[which % entries.len()]] += 0.37;
}

/// The frame axis a joint turns about, if it is one.
fn frame_axis(model: &Model, d: usize) -> Option<usize> {
    let a = model.joints[d].axis;
    (0..3).find(|&k| (a[k].abs() - 1.0).abs() < 1e-15)
}

/// How a test treats a body's block of θ.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    /// Arbitrary.
    General,
    /// Symmetric about the joint axis.
    Symmetric,
    /// Symmetric but for one condition (chosen by body and seed).
    AlmostSymmetric,
}

fn shape_strategy() -> impl Strategy<Value = Shape> {
    prop_oneof![
        Just(Shape::General),
        Just(Shape::Symmetric),
        Just(Shape::AlmostSymmetric)
    ]
}

/// `τ` from θ with the revolute bodies shaped by `shapes` (cyclically)
/// against `Y θ`, for both layouts; returns how many bodies were symmetric.
fn symmetric_bodies_agree(
    model: &Model,
    shapes: &[Shape],
    seed: u8,
) -> Result<usize, TestCaseError> {
    let mut symmetric = 0;
    for kind in [ParamKind::Ten, ParamKind::Sixteen] {
        let layout = ParamLayout::new(kind, true);
        let mut theta = arbitrary_theta(layout.count(model), seed);
        symmetric = 0;
        for d in 0..model.dof() {
            let shape = shapes[d % shapes.len()];
            let revolute = model.joints[d].kind == JointKind::Revolute;
            let (Some(k), true, false) = (frame_axis(model, d), revolute, shape == Shape::General)
            else {
                continue;
            };
            let block = &mut theta[layout.body_offset(d)..][..kind.per_body()];
            symmetrise(block, kind, k);
            if shape == Shape::AlmostSymmetric {
                break_symmetry(block, kind, k, d + usize::from(seed));
            } else {
                symmetric += 1;
            }
        }
        for (q, qd, qdd) in states(model.dof(), 3, seed) {
            let y_theta =
                regressor(model, layout, &q, &qd, &qdd) * DVector::from_column_slice(&theta);
            for compound in [0, u64::MAX] {
                let route = Route {
                    unturned: true,
                    compound,
                };
                let tau = inverse_dynamics_routed(model, layout, [&q, &qd, &qdd], &theta, route);
                let e = rel_err_slice(&tau, y_theta.as_slice());
                prop_assert!(
                    e < TOL,
                    "{route:?} {kind:?}: relative error {e:e}, shapes {shapes:?}"
                );
            }
        }
    }
    Ok(symmetric)
}

/// A θ of every sign and scale, not a physical body's.
fn arbitrary_theta(count: usize, seed: u8) -> Vec<f64> {
    let (a, b, c) = states(count, 1, seed).remove(0);
    (0..count).map(|k| a[k] + 0.1 * b[k] * c[k]).collect()
}

/// Gives every revolute leaf body about a frame axis a symmetric inertia
/// (centre of mass on the axis, equal moments across it, no products), so
/// that its base parameters off the axis are nominally zero.
fn symmetric_leaves(model: &mut Model) {
    for d in 0..model.dof() {
        let leaf = !model.joints.iter().any(|j| j.parent == Some(d));
        let revolute = model.joints[d].kind == JointKind::Revolute;
        let (Some(k), true, true) = (frame_axis(model, d), leaf, revolute) else {
            continue;
        };
        let (j, l) = ((k + 1) % 3, (k + 2) % 3);
        let body = &mut model.bodies[d].inertia;
        let across = 0.5 * (body.inertia_com[(j, j)] + body.inertia_com[(l, l)]);
        let along = body.inertia_com[(k, k)].min(2.0 * across);
        body.inertia_com = Matrix3::zeros();
        body.inertia_com[(j, j)] = across;
        body.inertia_com[(l, l)] = across;
        body.inertia_com[(k, k)] = along;
        let on_axis = body.com[k];
        body.com = Vector3::zeros();
        body.com[k] = on_axis;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The generated functions (as the graph computes them) on chains with
    /// symmetric leaves.
    #[test]
    fn base_reduced_modules_with_symmetric_leaves(
        (_, model) in dh_model_strategy(5),
        seed in any::<u8>(),
    ) {
        let mut model = model.rigid_only();
        symmetric_leaves(&mut model);
        base_reduced_fewest_agrees(&model, seed)?;
    }

    #[test]
    fn symmetric_bodies_on_dh_chains(
        (_, model) in dh_model_strategy(6),
        shapes in prop::collection::vec(shape_strategy(), 1..7),
        seed in any::<u8>(),
    ) {
        symmetric_bodies_agree(&model, &shapes, seed)?;
    }

    /// Axes along ±x, ±y or ±z of frames at general fixed rotations.
    #[test]
    fn symmetric_bodies_on_urdf_trees(
        (_, mut model) in urdf_model_strategy(6),
        axes in prop::collection::vec((0usize..3, any::<bool>()), 6),
        shapes in prop::collection::vec(shape_strategy(), 1..7),
        seed in any::<u8>(),
    ) {
        for (joint, &(k, negative)) in model.joints.iter_mut().zip(&axes) {
            let mut a = Vector3::zeros();
            a[k] = if negative { -1.0 } else { 1.0 };
            joint.axis = Unit::new_normalize(a);
        }
        symmetric_bodies_agree(&model, &shapes, seed)?;
    }
}

/// Every body symmetric, so that every inward step takes the new route
/// (with children on every body but the last).
#[test]
fn an_all_symmetric_chain_agrees() {
    let model = shipped("puma560.toml");
    let n = symmetric_bodies_agree(&model, &[Shape::Symmetric], 3).unwrap();
    assert_eq!(n, 6);
    let model = shipped("kuka_like_7dof.urdf");
    let n = symmetric_bodies_agree(&model, &[Shape::Symmetric], 4).unwrap();
    assert_eq!(n, 7);
}

/// Link 6 of the thesis PUMA keeps only `Izz` among the nonzero base
/// parameters: its torque is the same at every `q₆`, and the base-reduced
/// inverse dynamics, by default and built for the fewest operations (link
/// 6 unturned, joints 2 and 3 by their compound angle), reads neither
/// `sin q₆` nor `cos q₆`.
#[test]
fn the_puma_base_reduced_torque_ignores_the_last_joint_angle() {
    let model = shipped("puma560.toml");
    let layout = ParamLayout::new(ParamKind::Ten, false);
    let kept = column_set(&model, layout, Columns::BaseReduced)
        .unwrap()
        .kept;
    for slide in [SlideFrames::WhenItPays, SlideFrames::FewestOperations] {
        let sym = build_symbolic(&model, layout, Form::Recursive, &kept, usize::MAX, slide)
            .unwrap()
            .merged_with(slide.signs());
        let reads = |joint: u32| {
            let live = sym.graph.live(&sym.tau);
            (0..sym.graph.len()).filter(|&id| live[id]).any(|id| {
                matches!(sym.graph.node(id as Id),
                    Node::Input(Input::Q | Input::Sin | Input::Cos, i) if i == joint)
            })
        };
        assert!(sym.regrouped.tau.unturned, "{slide:?}");
        assert_ne!(sym.regrouped.tau.compound, 0, "{slide:?}");
        assert!(!reads(5), "{slide:?}: τ reads q₆");
        assert!(reads(4), "{slide:?}: τ does not read q₅");
    }
}

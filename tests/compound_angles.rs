//! Compound angles of parallel revolute joints (`codegen::compound_angles`):
//! the inverse dynamics by every route (compound, unturned, both) equals
//! `Y θ` for any θ (not only physical ones) on chains and trees whose
//! joints are parallel or antiparallel to their parents' by construction,
//! prismatic joints and drive terms included; the route forced on every
//! parallel joint, as an expression graph simplified both ways, equals
//! Newton–Euler on such trees (random geometry seldom makes the generator
//! choose it: none of 1 000 random base-reduced chains did); the generated
//! base-reduced functions equal Newton–Euler whichever route they take; and
//! the thesis PUMA's fewest-operations base-reduced inverse dynamics takes
//! it for joint 3.

mod common;

use common::*;
use dynreg_codegen::expr::{Graph, Sym};
use dynreg_codegen::identities::{Signs, simplify};
use dynreg_codegen::inputs;
use dynreg_codegen::model::JointKind;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::{
    Route, inverse_dynamics_routed, regressor, regressor_transpose_times,
    regressor_transpose_times_routed,
};
use dynreg_codegen::{Model, rnea};
use nalgebra::DVector;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const TOL: f64 = 1e-10;

/// A θ of every sign and scale, not a physical body's.
fn arbitrary_theta(count: usize, seed: u8) -> Vec<f64> {
    let (a, b, c) = states(count, 1, seed).remove(0);
    (0..count).map(|k| a[k] + 0.1 * b[k] * c[k]).collect()
}

const ROUTES: [Route; 4] = [
    Route {
        unturned: false,
        compound: 0,
    },
    Route {
        unturned: false,
        compound: u64::MAX,
    },
    Route {
        unturned: true,
        compound: 0,
    },
    Route {
        unturned: true,
        compound: u64::MAX,
    },
];

/// `τ` by every route against `Y θ`, and `Yᵀ s` through the compound
/// angles against the plain one, both layouts, a few states.
fn routes_agree(model: &Model, seed: u8) -> Result<(), TestCaseError> {
    for kind in [ParamKind::Ten, ParamKind::Sixteen] {
        let layout = ParamLayout::new(kind, true);
        let theta = arbitrary_theta(layout.count(model), seed);
        for (q, qd, qdd) in states(model.dof(), 3, seed) {
            let s: Vec<f64> = qd.iter().zip(&qdd).map(|(v, a)| v - 0.3 * a).collect();
            let plain = regressor_transpose_times(model, layout, &q, &qd, &qdd, &s);
            let routed =
                regressor_transpose_times_routed(model, layout, [&q, &qd, &qdd], &s, u64::MAX);
            let e = rel_err_slice(&routed, &plain);
            prop_assert!(e < TOL, "compound Yᵀ s {kind:?}: relative error {e:e}");
            let y_theta =
                regressor(model, layout, &q, &qd, &qdd) * DVector::from_column_slice(&theta);
            for route in ROUTES {
                let tau = inverse_dynamics_routed(model, layout, [&q, &qd, &qdd], &theta, route);
                let e = rel_err_slice(&tau, y_theta.as_slice());
                prop_assert!(e < TOL, "{route:?} {kind:?}: relative error {e:e}");
            }
        }
    }
    Ok(())
}

/// The number of joints parallel to their revolute parents.
fn parallel_count(model: &Model) -> usize {
    (0..model.dof())
        .filter(|&j| {
            let joint = &model.joints[j];
            joint.parent.is_some_and(|p| {
                let along = joint.origin.rotation * joint.axis.into_inner();
                let parent = &model.joints[p];
                (along.dot(&parent.axis.into_inner()).abs() - 1.0).abs() < 1e-12
                    && parent.kind == JointKind::Revolute
                    && joint.kind == JointKind::Revolute
            })
        })
        .count()
}

/// The compound route forced on every parallel joint, as the generator
/// emits it (the expression graph built from symbolic θ, then simplified
/// both ways), against Newton–Euler at the model's θ: random geometry
/// seldom makes the generator choose the route, so this is where its
/// symbolic form meets random models.
fn forced_route_graph_agrees(model: &Model, seed: u8) -> Result<(), TestCaseError> {
    let layout = ParamLayout::new(ParamKind::Ten, false);
    let count = layout.count(model);
    let theta = layout.nominal(model);
    for unturned in [false, true] {
        let route = Route {
            unturned,
            compound: u64::MAX,
        };
        let (graph, tau) = Graph::build(|| {
            let (q, qd, qdd) = inputs::state_inputs(model);
            let all: Vec<usize> = (0..count).collect();
            let symbolic = inputs::theta_inputs(count, &all);
            let tau: Vec<Sym> =
                inverse_dynamics_routed(model, layout, [&q, &qd, &qdd], &symbolic, route);
            tau.into_iter().map(|t| t.0).collect::<Vec<_>>()
        });
        for signs in [Signs::Built, Signs::Carried] {
            let merged = simplify(&graph, std::slice::from_ref(&tau), signs);
            let ids = merged.vector(&tau);
            for (q, qd, qdd) in states(model.dof(), 2, seed) {
                let values = merged
                    .graph
                    .evaluate(graph_inputs([&q, &qd, &qdd], theta.as_slice()));
                let graph_tau: Vec<f64> = ids.iter().map(|&id| values[id as usize]).collect();
                let oracle = rnea::inverse_dynamics(model, &q, &qd, &qdd);
                let e = rel_err_slice(&graph_tau, oracle.as_slice());
                prop_assert!(e < TOL, "{route:?} {signs:?}: relative error {e:e}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// DH chains with some twists 0 or π (parallel, antiparallel axes).
    #[test]
    fn routes_agree_on_dh_chains(
        (_, mut model) in dh_model_strategy(6),
        senses in senses_strategy(6, true),
        turns in prop::collection::vec(-3.0f64..3.0, 6),
        seed in any::<u8>(),
    ) {
        make_parallel(&mut model, &senses, |j| turns[j]);
        routes_agree(&model, seed)?;
    }

    /// Trees (siblings parallel to one parent, chains of three parallel).
    #[test]
    fn routes_agree_on_urdf_trees(
        (_, mut model) in urdf_model_strategy(7),
        senses in senses_strategy(7, true),
        turns in prop::collection::vec(-3.0f64..3.0, 7),
        seed in any::<u8>(),
    ) {
        make_parallel(&mut model, &senses, |j| turns[j]);
        routes_agree(&model, seed)?;
    }

    /// The forced compound route through the graph and its simplification.
    #[test]
    fn forced_route_graphs_on_parallel_trees(
        (_, model) in urdf_model_strategy(6),
        senses in senses_strategy(6, true),
        seed in any::<u8>(),
    ) {
        let mut model = model.rigid_only();
        make_parallel(&mut model, &senses, |j| 0.4 * j as f64);
        forced_route_graph_agrees(&model, seed)?;
    }

    /// The generated functions (as the graph computes them) on rigid DH
    /// chains with parallel joints, whichever route they take.
    #[test]
    fn base_reduced_modules_with_parallel_joints(
        (_, model) in dh_model_strategy(5),
        senses in senses_strategy(5, false),
        seed in any::<u8>(),
    ) {
        let mut model = model.rigid_only();
        make_parallel(&mut model, &senses, |j| 0.3 * j as f64);
        base_reduced_fewest_agrees(&model, seed)?;
    }
}

/// The shipped models with parallel joints agree by every route, and the
/// PUMA's and planar arms' parallel pairs are found.
#[test]
fn shipped_models_agree_by_every_route() {
    for (name, parallel) in [
        ("puma560.toml", 1),
        ("planar_3dof.toml", 2),
        ("puma_like_3dof.toml", 1),
        ("kuka_like_7dof.urdf", 0),
        ("case_study_4dof.toml", usize::MAX),
    ] {
        let model = shipped(name);
        if parallel != usize::MAX {
            assert_eq!(parallel_count(&model), parallel, "{name}");
        }
        routes_agree(&model, 11).unwrap();
    }
}

/// The thesis PUMA's base-reduced inverse dynamics for the fewest
/// operations takes the compound route (joints 2 and 3) and equals
/// Newton–Euler.
#[test]
fn the_puma_base_reduced_torque_takes_the_compound_angle() {
    let model = shipped("puma560.toml").rigid_only();
    assert_eq!(
        base_reduced_fewest_agrees(&model, 5).unwrap().compound,
        1 << 2
    );
}

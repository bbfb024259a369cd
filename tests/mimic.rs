//! Mimic joints folded into reduced coordinates (`codegen::mimic`):
//! against the same robot with the coupling written out by hand, against
//! the Euler–Lagrange equations of the reduced Lagrangian (finite
//! differences of the energies), the structure of `H` and `C`, the edge
//! cases (chains, locked masters, cycles, missing or fixed masters) and the
//! generator (recursive and closed form) through the graph interpreter.

mod common;

use common::*;
use dynreg_codegen::dynamics::{coriolis_matrix, kinetic_energy, mass_matrix, potential_energy};
use dynreg_codegen::expr::Input;
use dynreg_codegen::generate::{Form, SlideFrames, build_symbolic, symbolic_regressor};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::{LoadOptions, MimicMode, Model, mimic, rnea, urdf};
use nalgebra::DMatrix;

const A: f64 = -1.5;
const B: f64 = 0.2;

fn link(name: &str, mass: f64, com: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 -0.2 0.3"/><mass value="{mass}"/><inertia ixx="0.011" ixy="0.001" ixz="0" iyy="0.02" iyz="0.002" izz="0.03"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, axis: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="0.3 0.05 -0.1" rpy="0.2 0.1 -0.3"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/><dynamics damping="0.3" friction="0.2"/>{extra}</joint>"#
    )
}

/// A 3-joint arm whose third joint (revolute about z, on the first body)
/// mimics the second (prismatic): `q3 = A·q2 + B` when `mimic`.
fn arm(mimic: bool) -> String {
    let m = if mimic {
        format!(r#"<mimic joint="slide" multiplier="{A}" offset="{B}"/>"#)
    } else {
        String::new()
    };
    format!(
        r#"<robot name="arm"><link name="base"/>{}{}{}{}{}{}</robot>"#,
        link("upper", 2.0, "0.2 0 0.1"),
        link("carriage", 0.7, "0.05 0.02 0"),
        link("flap", 0.4, "0 0.1 0.03"),
        joint("shoulder", "revolute", "base", "upper", "0 1 0", ""),
        joint("slide", "prismatic", "upper", "carriage", "1 0 0", ""),
        joint("turn", "revolute", "upper", "flap", "0 0 1", &m),
    )
}

fn load(text: &str, options: &LoadOptions) -> Model {
    urdf::from_str(text, "mimic.urdf", options).unwrap_or_else(|e| panic!("{e}"))
}

fn folded(text: &str) -> Model {
    load(text, &LoadOptions::default())
}

/// `G` of the arm written out: coordinates (shoulder, slide), joints
/// (shoulder, slide, turn).
fn g_by_hand() -> DMatrix<f64> {
    DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.0, A])
}

fn expand_by_hand(q: &[f64], offset: f64) -> Vec<f64> {
    vec![q[0], q[1], A * q[1] + offset]
}

#[test]
fn fold_equals_the_coupling_written_out_by_hand() {
    let model = folded(&arm(true));
    let free = load(&arm(false), &LoadOptions::default());
    assert_eq!(model.coordinate_names(), ["shoulder", "slide"]);
    assert_eq!(model.dof(), 3);
    let g = g_by_hand();
    for layout in [
        ParamLayout::new(ParamKind::Ten, true),
        ParamLayout::new(ParamKind::Sixteen, false),
    ] {
        for (q, qd, qdd) in states(2, 30, 9) {
            let (qj, qdj, qddj) = (
                expand_by_hand(&q, B),
                expand_by_hand(&qd, 0.0),
                expand_by_hand(&qdd, 0.0),
            );
            let tau_free = rnea::inverse_dynamics(&free, &qj, &qdj, &qddj);
            let tau = mimic::inverse_dynamics(&model, &q, &qd, &qdd);
            let by_hand = [tau_free[0], tau_free[1] + A * tau_free[2]];
            assert!(
                rel_err_slice(&tau, &by_hand) < 1e-12,
                "{tau:?} vs {by_hand:?}"
            );
            let y = mimic::reduce_rows(
                &model,
                &regressor(
                    &model,
                    layout,
                    &mimic::positions(&model, &q),
                    &mimic::rates(&model, &qd),
                    &mimic::rates(&model, &qdd),
                ),
            );
            let y_hand = g.transpose() * regressor(&free, layout, &qj, &qdj, &qddj);
            assert!(rel_err(&y, &y_hand) < 1e-12);
            let theta = layout.nominal(&model);
            let plant = if layout.drive {
                model.clone()
            } else {
                model.rigid_only()
            };
            let tau_layout = mimic::inverse_dynamics(&plant, &q, &qd, &qdd);
            assert!(rel_err_slice((&y * &theta).as_slice(), &tau_layout) < 1e-12);
            let h = mimic::congruence(&model, &mass_matrix(&model, &mimic::positions(&model, &q)));
            let h_hand = g.transpose() * mass_matrix(&free, &qj) * &g;
            assert!(rel_err(&h, &h_hand) < 1e-12);
        }
    }
}

/// `q(t) = q + q̇ t + q̈ t²/2` in coordinates, expanded to joints.
fn lagrangian(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let (qj, qdj) = (mimic::positions(model, q), mimic::rates(model, qd));
    kinetic_energy(model, &qj, &qdj) - potential_energy(model, &qj)
}

/// `d/dt ∂L/∂q̇ − ∂L/∂q` of the reduced Lagrangian by central differences.
fn euler_lagrange(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let n = q.len();
    let h = 1e-4;
    let shift = |x: &[f64], k: usize, d: f64| {
        let mut y = x.to_vec();
        y[k] += d;
        y
    };
    let dl_dqd = |q: &[f64], qd: &[f64], k: usize| {
        (lagrangian(model, q, &shift(qd, k, h)) - lagrangian(model, q, &shift(qd, k, -h)))
            / (2.0 * h)
    };
    let at = |t: f64| -> (Vec<f64>, Vec<f64>) {
        (
            (0..n)
                .map(|i| q[i] + qd[i] * t + 0.5 * qdd[i] * t * t)
                .collect(),
            (0..n).map(|i| qd[i] + qdd[i] * t).collect(),
        )
    };
    (0..n)
        .map(|k| {
            let (qp, qdp) = at(h);
            let (qm, qdm) = at(-h);
            let ddt = (dl_dqd(&qp, &qdp, k) - dl_dqd(&qm, &qdm, k)) / (2.0 * h);
            let dq = (lagrangian(model, &shift(q, k, h), qd)
                - lagrangian(model, &shift(q, k, -h), qd))
                / (2.0 * h);
            ddt - dq
        })
        .collect()
}

#[test]
fn reduced_dynamics_obey_the_reduced_lagrangian() {
    let model = folded(&arm(true)).rigid_only();
    for (q, qd, qdd) in states(2, 10, 4) {
        let tau = mimic::inverse_dynamics(&model, &q, &qd, &qdd);
        let el = euler_lagrange(&model, &q, &qd, &qdd);
        assert!(rel_err_slice(&tau, &el) < 1e-6, "{tau:?} vs {el:?}");
        // H symmetric positive definite; Ḣ − 2C skew (Ḣ by differences).
        let qj = mimic::positions(&model, &q);
        let h = mimic::congruence(&model, &mass_matrix(&model, &qj));
        assert!(rel_err(&h, &h.transpose()) < 1e-14);
        assert!(h.clone().cholesky().is_some());
        let step = 1e-6;
        let later: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + b * step).collect();
        let earlier: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - b * step).collect();
        let hd = (mimic::congruence(
            &model,
            &mass_matrix(&model, &mimic::positions(&model, &later)),
        ) - mimic::congruence(
            &model,
            &mass_matrix(&model, &mimic::positions(&model, &earlier)),
        )) / (2.0 * step);
        let c = mimic::congruence(
            &model,
            &coriolis_matrix(&model, &qj, &mimic::rates(&model, &qd)),
        );
        let n = &hd - &c * 2.0;
        assert!((&n + n.transpose()).amax() < 1e-6 * hd.amax().max(1.0));
    }
}

/// A 4-joint chain; `extras[k]` goes into joint k.
fn chain(extras: [&str; 4], kinds: [&str; 4]) -> String {
    let mut text = String::from(r#"<robot name="chain"><link name="l0"/>"#);
    for k in 1..=4 {
        text += &link(&format!("l{k}"), 1.0 + k as f64 * 0.3, "0.1 0.02 0.05");
        let axis = ["0 0 1", "0 1 0", "1 0 0", "0.6 0 0.8"][k - 1];
        text += &joint(
            &format!("j{k}"),
            kinds[k - 1],
            &format!("l{}", k - 1),
            &format!("l{k}"),
            axis,
            extras[k - 1],
        );
    }
    text + "</robot>"
}

const REVOLUTE: [&str; 4] = ["revolute"; 4];

#[test]
fn chains_compose_and_locked_masters_lock_their_followers() {
    // j4 mimics j3 mimics j1 = j4 mimics j1 with the composed coupling.
    let chained = folded(&chain(
        [
            "",
            "",
            r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#,
            r#"<mimic joint="j3" multiplier="-0.5" offset="0.3"/>"#,
        ],
        REVOLUTE,
    ));
    let direct = folded(&chain(
        [
            "",
            "",
            r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#,
            r#"<mimic joint="j1" multiplier="-1" offset="0.25"/>"#,
        ],
        REVOLUTE,
    ));
    assert_eq!(chained.coordinate_names(), ["j1", "j2"]);
    for (q, qd, qdd) in states(2, 10, 2) {
        let a = mimic::inverse_dynamics(&chained, &q, &qd, &qdd);
        let b = mimic::inverse_dynamics(&direct, &q, &qd, &qdd);
        assert!(rel_err_slice(&a, &b) < 1e-12);
    }
    // Locking j1 at 0.4 locks j3 at 0.9 and j4 at -0.15.
    let options = LoadOptions {
        locks: vec![("j1".into(), 0.4)],
        ..LoadOptions::default()
    };
    let locked = urdf::from_str(
        &chain(
            [
                "",
                "",
                r#"<mimic joint="j1" multiplier="2" offset="0.1"/>"#,
                r#"<mimic joint="j3" multiplier="-0.5" offset="0.3"/>"#,
            ],
            REVOLUTE,
        ),
        "c.urdf",
        &options,
    )
    .unwrap();
    let by_hand = LoadOptions {
        locks: vec![("j1".into(), 0.4), ("j3".into(), 0.9), ("j4".into(), -0.15)],
        ..LoadOptions::default()
    };
    let plain = urdf::from_str(&chain(["", "", "", ""], REVOLUTE), "c.urdf", &by_hand).unwrap();
    assert_eq!(locked.coordinate_names(), ["j2"]);
    for (q, qd, qdd) in states(1, 5, 3) {
        let a = mimic::inverse_dynamics(&locked, &q, &qd, &qdd);
        let b = rnea::inverse_dynamics(&plain, &q, &qd, &qdd);
        assert!(rel_err_slice(&a, b.as_slice()) < 1e-12);
    }
}

#[test]
fn bad_mimics_are_refused_clearly() {
    let err = |extras: [&str; 4], kinds: [&str; 4]| {
        urdf::from_str(&chain(extras, kinds), "bad.urdf", &LoadOptions::default())
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let cycle = err(
        ["", r#"<mimic joint="j3"/>"#, r#"<mimic joint="j2"/>"#, ""],
        REVOLUTE,
    );
    assert!(
        cycle.contains("bad.urdf") && cycle.contains("cycle"),
        "{cycle}"
    );
    let missing = err(["", r#"<mimic joint="ghost"/>"#, "", ""], REVOLUTE);
    assert!(
        missing.contains("'ghost' is not a moving joint"),
        "{missing}"
    );
    let fixed = err(
        ["", r#"<mimic joint="j3"/>"#, "", ""],
        ["revolute", "revolute", "fixed", "revolute"],
    );
    assert!(fixed.contains("'j3' is not a moving joint"), "{fixed}");
    let nan = err(
        ["", r#"<mimic joint="j1" multiplier="nan"/>"#, "", ""],
        REVOLUTE,
    );
    assert!(
        nan.contains("<mimic>") && nan.contains("non-finite"),
        "{nan}"
    );
    // Independent: an ordinary joint.
    let independent = LoadOptions {
        mimic: MimicMode::Independent,
        ..LoadOptions::default()
    };
    let m = urdf::from_str(
        &chain(["", r#"<mimic joint="j1"/>"#, "", ""], REVOLUTE),
        "i.urdf",
        &independent,
    )
    .unwrap();
    assert_eq!(m.nq(), 4);
}

/// The generator's graphs (recursive and closed form) on mimic models
/// against the oracle Newton–Euler in coordinates.
#[test]
fn generated_graphs_in_coordinates() {
    let models = [
        folded(&arm(true)),
        folded(&chain(
            [
                "",
                r#"<mimic joint="j1" multiplier="0.7" offset="-0.2"/>"#,
                "",
                r#"<mimic joint="j3" multiplier="-1.2"/>"#,
            ],
            ["revolute", "prismatic", "revolute", "prismatic"],
        )),
    ];
    for model in &models {
        let layout = ParamLayout::new(ParamKind::Ten, true);
        let count = layout.count(model);
        let kept: Vec<usize> = (0..count).collect();
        let theta = layout.nominal(model);
        let (graph, y_ids) = symbolic_regressor(model, layout);
        let build = |form| {
            build_symbolic(model, layout, form, &kept, usize::MAX, SlideFrames::Never).unwrap()
        };
        let (closed, recursive) = (build(Form::Closed), build(Form::Recursive));
        for (q, qd, qdd) in states(model.nq(), 10, 6) {
            let s: Vec<f64> = (0..model.nq()).map(|i| 0.3 - 0.2 * i as f64).collect();
            let inputs = |kind: Input, i: u32| match kind {
                Input::Q => q[i as usize],
                Input::Qd => qd[i as usize],
                Input::Qdd => qdd[i as usize],
                Input::Theta => theta[i as usize],
                Input::S => s[i as usize],
                Input::QdRef | Input::QddRef | Input::W | Input::Sin | Input::Cos => 0.0,
            };
            let oracle = mimic::inverse_dynamics(model, &q, &qd, &qdd);
            let values = graph.evaluate(inputs);
            let y = DMatrix::from_fn(model.nq(), count, |i, k| values[y_ids[i][k] as usize]);
            assert!(rel_err_slice((&y * &theta).as_slice(), &oracle) < 1e-12);
            for sym in [&recursive, &closed] {
                let v = sym.graph.evaluate(inputs);
                let tau: Vec<f64> = sym.tau.iter().map(|&id| v[id as usize]).collect();
                assert!(
                    rel_err_slice(&tau, &oracle) < 1e-11,
                    "{tau:?} vs {oracle:?}"
                );
                let yts: Vec<f64> = sym.y_transpose_s.iter().map(|&id| v[id as usize]).collect();
                let expected = y.transpose() * nalgebra::DVector::from_vec(s.clone());
                assert!(rel_err_slice(&yts, expected.as_slice()) < 1e-11);
            }
            let v = closed.graph.evaluate(inputs);
            let h_closed = DMatrix::from_fn(model.nq(), model.nq(), |i, j| {
                v[closed.mass_matrix[i][j] as usize]
            });
            let h = mimic::congruence(model, &mass_matrix(model, &mimic::positions(model, &q)));
            assert!(rel_err(&h_closed, &h) < 1e-11);
        }
    }
}

//! The model readers: DH PUMA = URDF PUMA, golden URDF cases (rotated
//! inertials, fixed-joint chains, massless roots, grippers, element order)
//! and the thesis's worked example (§4.1).

mod common;

use common::*;
use dynreg_codegen::dynamics::{gravity_torque, mass_matrix};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::{LoadOptions, rnea, urdf};
use nalgebra::{DMatrix, Matrix3};

fn parse(text: &str, locks: &[(&str, f64)]) -> dynreg_codegen::Model {
    let options = LoadOptions {
        locks: locks.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        ..LoadOptions::default()
    };
    urdf::from_str(text, "golden.urdf", &options).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn dh_puma_equals_urdf_puma() {
    let dh = shipped("puma560.toml").rigid_only();
    let urdf = shipped("puma560.urdf").rigid_only();
    assert_eq!(dh.joint_names(), urdf.joint_names());
    for (q, qd, qdd) in states(6, 50, 3) {
        let a = rnea::inverse_dynamics(&dh, &q, &qd, &qdd);
        let b = rnea::inverse_dynamics(&urdf, &q, &qd, &qdd);
        assert!(rel_err(&a, &b) < 1e-12, "tau {a} vs {b}");
        assert!(rel_err(&mass_matrix(&dh, &q), &mass_matrix(&urdf, &q)) < 1e-12);
        assert!(rel_err(&gravity_torque(&dh, &q), &gravity_torque(&urdf, &q)) < 1e-12);
    }
    let urdf_drive = shipped("puma560.urdf");
    assert_eq!(
        urdf_drive.joints[1].viscous, 27.63,
        "<dynamics damping> is viscous friction"
    );
}

#[test]
fn rotated_inertial_rpy_is_rotated_into_the_link_frame() {
    let text = r#"<robot name="r"><link name="base"/>
      <link name="arm"><inertial><origin xyz="0.1 0.2 0.3" rpy="0 0 1.5707963267948966"/>
        <mass value="2"/><inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/></inertial></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let m = parse(text, &[]);
    let i = &m.bodies[0].inertia;
    let expected = Matrix3::from_diagonal(&nalgebra::Vector3::new(2.0, 1.0, 3.0));
    assert!(
        (i.inertia_com - expected).amax() < 1e-12,
        "{}",
        i.inertia_com
    );
    assert!((i.com - nalgebra::Vector3::new(0.1, 0.2, 0.3)).amax() < 1e-15);
    // τ about z = (Izz + m(x² + y²)) q̈ at rest without gravity along z.
    let tau = rnea::inverse_dynamics(&m, &[0.3], &[0.0], &[1.0]);
    assert!((tau[0] - (3.0 + 2.0 * (0.01 + 0.04))).abs() < 1e-12);
}

/// A chain whose fixed joints carry offset, rotated inertials must give the
/// torques of the same chain with those joints made revolute and held still.
#[test]
fn fixed_joint_chain_merges_exactly() {
    let template = |fixed: &str| {
        format!(
            r#"<robot name="chain"><link name="base"/>
      <link name="a"><inertial><origin xyz="0.1 0 0.05" rpy="0.3 0.2 0.1"/><mass value="1.5"/>
        <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.04"/></inertial></link>
      <link name="b"><inertial><origin xyz="0 0.2 0.1" rpy="-0.4 0.1 0.7"/><mass value="0.7"/>
        <inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
      <link name="c"><inertial><origin xyz="0.05 0.05 0" rpy="0 0.5 0"/><mass value="0.3"/>
        <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial></link>
      <link name="d"><inertial><origin xyz="0.1 0 0"/><mass value="0.9"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.3" rpy="0.1 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="f1" type="{fixed}"><parent link="a"/><child link="b"/><origin xyz="0.4 0 0" rpy="0 0.3 0.2"/>
        <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="f2" type="{fixed}"><parent link="b"/><child link="c"/><origin xyz="0 0.2 0.1" rpy="0.5 0 0"/>
        <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0.3 0 0" rpy="0 0 0.4"/>
        <axis xyz="0 1 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"#
        )
    };
    let merged = parse(&template("fixed"), &[]);
    let full = parse(&template("revolute"), &[]);
    assert_eq!(merged.dof(), 2);
    assert_eq!(full.dof(), 4);
    let names: Vec<_> = merged.bodies[0]
        .merged
        .iter()
        .map(|m| m.link.as_str())
        .collect();
    assert_eq!(names, ["b", "c"]);
    for (q, qd, qdd) in states(2, 20, 11) {
        let tau = rnea::inverse_dynamics(&merged, &q, &qd, &qdd);
        let expand = |v: &[f64]| vec![v[0], 0.0, 0.0, v[1]];
        let full_tau = rnea::inverse_dynamics(&full, &expand(&q), &expand(&qd), &expand(&qdd));
        assert!((tau[0] - full_tau[0]).abs() < 1e-12 * full_tau.amax().max(1.0));
        assert!((tau[1] - full_tau[3]).abs() < 1e-12 * full_tau.amax().max(1.0));
    }
    // Locking the revolute version at 0 is the fixed version.
    let locked = parse(&template("revolute"), &[("f1", 0.0), ("f2", 0.0)]);
    for (q, qd, qdd) in states(2, 5, 12) {
        let a = rnea::inverse_dynamics(&merged, &q, &qd, &qdd);
        let b = rnea::inverse_dynamics(&locked, &q, &qd, &qdd);
        assert!(rel_err(&a, &b) < 1e-12);
    }
}

#[test]
fn dummy_massless_root_link() {
    let text = r#"<robot name="r"><link name="world"/>
      <link name="base_link"><inertial><mass value="5"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/></joint>
      <joint name="shoulder" type="continuous"><parent link="base_link"/><child link="arm"/><axis xyz="0 1 0"/></joint></robot>"#;
    let m = parse(text, &[]);
    assert_eq!(m.dof(), 1);
    assert_eq!(m.base.name, "world");
    assert_eq!(m.base.merged[0].link, "base_link");
    assert!(
        !m.warnings.iter().any(|w| w.contains("'world'")),
        "{:?}",
        m.warnings
    );
    // Gravity torque about y of a point at 0.5 m along x with g = −9.81 z.
    let g = gravity_torque(&m, &[0.0]);
    assert!((g[0] - (-0.5 * 9.81)).abs() < 1e-12, "{g}");
}

fn gripper(mimic: bool) -> String {
    let mimic = |j: &str| {
        if mimic {
            format!(r#"<mimic joint="{j}" multiplier="1" offset="0"/>"#)
        } else {
            String::new()
        }
    };
    format!(
        r#"<robot name="g"><link name="base"/>
      <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
      <link name="finger_l"><inertial><origin xyz="0 0.02 0.05"/><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
      <link name="finger_r"><inertial><origin xyz="0 -0.02 0.05"/><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
      <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="finger_l_joint" type="prismatic"><parent link="arm"/><child link="finger_l"/><origin xyz="0.6 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
      <joint name="finger_r_joint" type="prismatic"><parent link="arm"/><child link="finger_r"/><origin xyz="0.6 0 0"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>{}</joint></robot>"#,
        mimic("finger_l_joint")
    )
}

#[test]
fn gripper_with_mimic_and_locked_fingers() {
    // Folded by default: finger_r follows finger_l and has no coordinate.
    let folded = parse(&gripper(true), &[]);
    assert_eq!(folded.coordinate_names(), ["shoulder", "finger_l_joint"]);
    let independent = LoadOptions {
        mimic: dynreg_codegen::MimicMode::Independent,
        ..LoadOptions::default()
    };
    let read = urdf::from_str(&gripper(true), "gripper.urdf", &independent).unwrap();
    assert_eq!(
        read.coordinate_names(),
        parse(&gripper(false), &[]).joint_names()
    );
    assert_ne!(read.content_hash, folded.content_hash);
    let locks = [("finger_l_joint", 0.03), ("finger_r_joint", 0.03)];
    let locked = parse(&gripper(true), &locks);
    assert_eq!(locked.joint_names(), ["shoulder"]);
    assert_eq!(locked.bodies[0].merged.len(), 2);
    let free = parse(&gripper(false), &[]);
    for (q, qd, qdd) in states(1, 10, 5) {
        let a = rnea::inverse_dynamics(&locked, &q, &qd, &qdd);
        let x = |v: f64, lock: f64| vec![v, lock, lock];
        let b = rnea::inverse_dynamics(&free, &x(q[0], 0.03), &x(qd[0], 0.0), &x(qdd[0], 0.0));
        assert!((a[0] - b[0]).abs() < 1e-12 * b.amax().max(1.0));
    }
}

#[test]
fn origin_after_geometry_and_other_element_orders() {
    let ordered = r#"<robot name="o"><link name="base"/>
      <link name="l"><inertial><origin xyz="0.1 0.2 0" rpy="0.1 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>
        <visual><origin xyz="1 0 0"/><geometry><box size="1 1 1"/></geometry></visual></link>
      <joint name="j" type="revolute"><origin xyz="0 0 1" rpy="0 0.2 0"/><parent link="base"/><child link="l"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let shuffled = r#"<robot name="o">
      <joint name="j" type="revolute"><axis xyz="1 0 0"/><child link="l"/><limit lower="-1" upper="1" effort="1" velocity="1"/><parent link="base"/><origin xyz="0 0 1" rpy="0 0.2 0"/></joint>
      <link name="l"><visual><geometry><box size="1 1 1"/></geometry><origin xyz="1 0 0"/></visual>
        <inertial><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/><mass value="1"/><origin xyz="0.1 0.2 0" rpy="0.1 0 0"/></inertial></link>
      <link name="base"/></robot>"#;
    let a = parse(ordered, &[]);
    let b = parse(shuffled, &[]);
    assert_eq!(a.joints, b.joints);
    assert_eq!(a.bodies, b.bodies);
}

/// The thesis's worked-example regressor (digest §4.1) for
/// θ = [m2, m3, m3·px, m3·px², Izz] with the shipped model's l1 = 0.5 m,
/// l2 = 0.4 m. The m2 entry of row 1 reads `l1 c1 g` in the OCR; the point
/// mass m2 at distance l1 also has inertia m2 l1², so the entry is
/// `l1² q̈1 + l1 c1 g` (a term the OCR lost).
fn thesis_worked_example(q: &[f64], qd: &[f64], qdd: &[f64]) -> DMatrix<f64> {
    let (l1, l2, g) = (0.5, 0.4, 9.81);
    let (c1, c2, s2, c12) = (q[0].cos(), q[1].cos(), q[1].sin(), (q[0] + q[1]).cos());
    let (a1, a2, v1, v2) = (qdd[0], qdd[1], qd[0], qd[1]);
    DMatrix::from_row_slice(
        2,
        5,
        &[
            l1 * l1 * a1 + l1 * c1 * g,
            (l1 * l1 + 2.0 * l1 * l2 * c2 + l2 * l2) * a1 + l2 * (l1 * c2 + l2) * a2
                - l1 * l2 * s2 * v2 * (2.0 * v1 + v2)
                + (l1 * c1 + l2 * c12) * g,
            2.0 * (l1 * c2 + l2) * a1 + (l1 * c2 + 2.0 * l2) * a2 - l1 * s2 * v2 * (2.0 * v1 + v2)
                + c12 * g,
            a1 + a2,
            a1 + a2,
            0.0,
            l2 * (l1 * c2 + l2) * a1 + l2 * l2 * a2 + l1 * l2 * s2 * v1 * v1 + l2 * c12 * g,
            (l1 * c2 + 2.0 * l2) * a1 + 2.0 * l2 * a2 + l1 * s2 * v1 * v1 + c12 * g,
            a1 + a2,
            a1 + a2,
        ],
    )
}

/// The worked example (digest §4.1): the thesis's 5-parameter regressor
/// equals the generic Y10 mapped onto θ = [m2, m3, m3·px, m3·px², Izz].
#[test]
fn worked_example_closed_form() {
    let model = shipped("worked_example_2dof.toml");
    // θ10 blocks: body 1, body 2 (m2 at its origin), the bar in the tip
    // frame (the thesis's link 3): m = m3, mcx = m3 px, Izz_O = Izz + m3 px².
    let mut map = DMatrix::zeros(30, 5);
    map[(10, 0)] = 1.0;
    map[(20, 1)] = 1.0;
    map[(21, 2)] = 1.0;
    map[(29, 3)] = 1.0;
    map[(29, 4)] = 1.0;
    for (q, qd, qdd) in states(2, 50, 9) {
        let thesis = thesis_worked_example(&q, &qd, &qdd);
        let y10 = regressor(
            &model,
            ParamLayout::new(ParamKind::Ten, false),
            &q,
            &qd,
            &qdd,
        );
        assert_eq!(y10.ncols(), 30, "two bodies and the separate bar block");
        let generic = &y10 * &map;
        assert!(
            rel_err(&generic, &thesis) < 1e-12,
            "generic {generic} thesis {thesis}"
        );
    }
}

/// The closed form on the worked example, with the point-mass and
/// COM-on-axis reductions: exactly the thesis's θ = [m2, m3, m3·px, m3·px², Izz].
#[test]
fn worked_example_reduced_closed_form_parameters() {
    use dynreg_codegen::generate::{Columns, Form, GenerateOptions, select_columns};
    let model = shipped("worked_example_2dof.toml");
    let layout = ParamLayout::new(ParamKind::Sixteen, false);
    let (kept, dropped) = select_columns(&model, layout, Columns::Reduced);
    let names = layout.names(&model);
    let kept: Vec<&str> = kept.iter().map(|&k| names[k].as_str()).collect();
    assert_eq!(
        kept,
        [
            "link2.m",
            "payload.m",
            "payload.mpx",
            "payload.mpx2",
            "payload.Iczz"
        ]
    );
    assert!(
        dropped
            .iter()
            .any(|d| d.name == "link1.m" && d.reason.contains("zero"))
    );
    assert!(
        dropped
            .iter()
            .any(|d| d.name == "payload.Icyy" && !d.reason.starts_with("nominal")),
        "planar motion: no torque from Icyy"
    );
    assert!(
        dropped
            .iter()
            .any(|d| d.name == "payload.mpy" && d.reason.starts_with("nominal value 0"))
    );
    let options = GenerateOptions {
        form: Form::Closed,
        params: ParamKind::Sixteen,
        columns: Some(Columns::Reduced),
        ..GenerateOptions::default()
    };
    let (text, stats) = dynreg_codegen::generate::module_source(&model, &options).unwrap();
    assert_eq!(stats.num_params, 5);
    assert!(
        text.contains("pub const DROPPED_COLUMNS: [(&str, &str); 43]"),
        "every dropped column is listed with its reason"
    );
}

/// A fixed-attached link kept as its own parameter block: same dynamics as
/// merged, its columns are the payload's, and naming a link that cannot be
/// separate is an error.
#[test]
fn separate_payload_block() {
    let path = models_dir().join("puma560.urdf");
    let merged = shipped("puma560.urdf").rigid_only();
    let options = LoadOptions {
        separate: vec!["hand".into()],
        ..LoadOptions::default()
    };
    let separate = dynreg_codegen::load_model(&path, &options)
        .unwrap()
        .rigid_only();
    assert_eq!(separate.attachments.len(), 1);
    let layout = ParamLayout::new(ParamKind::Ten, false);
    assert_eq!(layout.count(&separate), 70);
    assert!(
        layout.names(&separate)[60..]
            .iter()
            .all(|n| n.starts_with("hand."))
    );
    for (q, qd, qdd) in states(6, 20, 4) {
        let a = rnea::inverse_dynamics(&merged, &q, &qd, &qdd);
        let b = rnea::inverse_dynamics(&separate, &q, &qd, &qdd);
        assert!(rel_err(&a, &b) < 1e-12);
        let y = regressor(&separate, layout, &q, &qd, &qdd);
        assert!(rel_err(&(&y * layout.nominal(&separate)), &a) < 1e-12);
    }
    let bad = LoadOptions {
        separate: vec!["link3".into()],
        ..LoadOptions::default()
    };
    let e = dynreg_codegen::load_model(&path, &bad)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--separate link3") && e.contains("fixed joint"),
        "{e}"
    );
}

/// The reduced closed form's Y on the worked example is the thesis's 2 × 5
/// expression (with the `l1² q̈1` term of the m2 column the OCR lost).
#[test]
fn worked_example_closed_form_matches_the_thesis_expression() {
    use dynreg_codegen::expr::Input;
    use dynreg_codegen::generate::{Columns, Form, SlideFrames, build_symbolic, select_columns};
    let model = shipped("worked_example_2dof.toml");
    let layout = ParamLayout::new(ParamKind::Sixteen, false);
    let (kept, _) = select_columns(&model, layout, Columns::Reduced);
    let sym = build_symbolic(
        &model,
        layout,
        Form::Closed,
        &kept,
        usize::MAX,
        SlideFrames::Never,
    )
    .unwrap();
    for (q, qd, qdd) in states(2, 50, 13) {
        let values = sym.graph.evaluate(|kind, i| match kind {
            Input::Q => q[i as usize],
            Input::Qd => qd[i as usize],
            Input::Qdd => qdd[i as usize],
            Input::Theta
            | Input::S
            | Input::QdRef
            | Input::QddRef
            | Input::W
            | Input::Sin
            | Input::Cos => 0.0,
        });
        let y = DMatrix::from_fn(2, 5, |i, k| values[sym.y[i][k] as usize]);
        let thesis = thesis_worked_example(&q, &qd, &qdd);
        assert!(
            rel_err(&y, &thesis) < 1e-12,
            "closed form {y} thesis {thesis}"
        );
    }
}

/// Past the size budget the closed form stops with a message naming the
/// model and the ways out; with the fallback it emits the recursive form.
#[test]
fn closed_form_size_budget_and_fallback() {
    use dynreg_codegen::generate::{Form, GenerateOptions, module_source};
    let model = shipped("kuka_like_7dof.urdf");
    let options = GenerateOptions {
        form: Form::Closed,
        size_budget: 20_000,
        ..GenerateOptions::default()
    };
    let e = module_source(&model, &options).unwrap_err().to_string();
    assert!(
        e.contains("kuka_like_7dof") && e.contains("size budget") && e.contains("recursive"),
        "{e}"
    );
    // The recursive form over budget is not told to use the recursive form.
    let recursive = GenerateOptions {
        form: Form::Recursive,
        size_budget: 2_000,
        ..options
    };
    let e = module_source(&model, &recursive).unwrap_err().to_string();
    assert!(
        e.contains("size budget") && e.contains("lock joints") && !e.contains("--form"),
        "{e}"
    );
    let (text, stats) = module_source(
        &model,
        &GenerateOptions {
            fallback: true,
            ..options
        },
    )
    .unwrap();
    assert_eq!(stats.form, Form::Recursive);
    assert!(
        text.starts_with("// Closed form not generated"),
        "the header says what happened"
    );
}

/// Geometric Jacobians against finite differences of forward kinematics.
#[test]
fn jacobians_match_forward_kinematics() {
    use dynreg_codegen::kinematics::{forward_kinematics, frame_pose, geometric_jacobian};
    for name in [
        "puma560.toml",
        "kuka_like_7dof.urdf",
        "case_study_4dof.toml",
    ] {
        let model = shipped(name);
        let n = model.dof();
        for (q, qd, _) in states(n, 10, 31) {
            for body in 0..n {
                let offset = nalgebra::Vector3::new(0.1, -0.05, 0.2);
                let j = geometric_jacobian(&model, &q, body, &offset);
                let twist = &j * nalgebra::DVector::from_column_slice(&qd);
                let h = 1e-6;
                let at = |s: f64| -> nalgebra::Isometry3<f64> {
                    let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                    forward_kinematics(&model, &qs)[body]
                };
                let (p, m) = (at(h), at(-h));
                let v = (p.transform_point(&offset.into()) - m.transform_point(&offset.into()))
                    / (2.0 * h);
                let dr = (p.rotation.to_rotation_matrix().matrix()
                    - m.rotation.to_rotation_matrix().matrix())
                    / (2.0 * h);
                let w_skew = dr * at(0.0).rotation.to_rotation_matrix().matrix().transpose();
                let w = nalgebra::Vector3::new(w_skew[(2, 1)], w_skew[(0, 2)], w_skew[(1, 0)]);
                assert!(
                    (twist.fixed_rows::<3>(0) - v).amax() < 1e-7,
                    "{name} body {body} linear"
                );
                assert!(
                    (twist.fixed_rows::<3>(3) - w).amax() < 1e-7,
                    "{name} body {body} angular"
                );
            }
        }
        let tip = model.frames.last().unwrap().name.clone();
        assert!(frame_pose(&model, &vec![0.0; n], &tip).is_some());
    }
}

/// Joint order is depth first with a link's child joints sorted by name,
/// as Pinocchio 4.1.0 numbers this file (checked with `pin`):
/// `m_left, b_leftchild, z_right, a_rightchild2, y_rightchild`, although
/// the file lists `z_right` first and `y_rightchild` before `a_rightchild2`.
#[test]
fn tree_joint_order_is_depth_first_by_joint_name() {
    let text = include_str!("data/tree_order.urdf");
    let model = parse(text, &[]);
    assert_eq!(
        model.joint_names(),
        [
            "m_left",
            "b_leftchild",
            "z_right",
            "a_rightchild2",
            "y_rightchild"
        ]
    );
    for (i, joint) in model.joints.iter().enumerate() {
        assert!(joint.parent.is_none_or(|p| p < i), "parent after child");
    }
}

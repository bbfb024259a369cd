//! The Chapter 3 runtime against independent computations: the orientation
//! errors against nalgebra's rotation logarithm, `J⁻¹` (LU, damped least
//! squares) against nalgebra's solvers, the TIRT's discretisation against
//! nalgebra's matrix exponential, Hogan's impedance by the closed-loop
//! identity it imposes (generic forward dynamics), Algorithms 3.1 and 3.2
//! against the same laws written with the generic (run-time) dynamics, and
//! the failure modes (non-finite input, a singular Jacobian) with the state
//! unchanged.

mod common;

use common::*;
use dynreg_codegen::Model;
use dynreg_codegen::dynamics::forward_dynamics;
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::regressor_slotine_li::regressor_slotine_li;
use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::adaptive_impedance_craig::{AdaptiveImpedanceCraig, AdaptiveImpedanceError};
use dynreg_runtime::adaptive_impedance_slotine_li::AdaptiveImpedanceSlotineLi;
use dynreg_runtime::force_filter::ForceFilter;
use dynreg_runtime::impedance::{Impedance, TargetImpedance};
use dynreg_runtime::linalg::lu_solve;
use dynreg_runtime::task_space::{
    OrientationError, Pose, TaskSample, TaskSpace, orientation_error,
};
use dynreg_runtime::tirt::{DiagonalImpedance, Tirt};
use dynreg_runtime::{ControlError, Measurement, RobotModel};
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Rotation3, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

dynreg_runtime::impl_robot_model!(Puma, dynreg::puma560);
dynreg_runtime::impl_tool_model!(Puma, dynreg::puma560);
dynreg_runtime::impl_robot_model!(PumaBaseReduced, dynreg::puma560_base_reduced);
dynreg_runtime::impl_tool_model!(PumaBaseReduced, dynreg::puma560_base_reduced);
dynreg_runtime::impl_robot_model!(PumaF32, dynreg::puma560_f32);
dynreg_runtime::impl_tool_model!(PumaF32, dynreg::puma560_f32);
dynreg_runtime::impl_robot_model!(TwoLink, dynreg::impedance_2dof);
dynreg_runtime::impl_tool_model!(TwoLink, dynreg::impedance_2dof);

fn rows(r: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]))
}

fn random_rotation(rng: &mut StdRng, max_angle: f64) -> Rotation3<f64> {
    let axis = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    Rotation3::from_scaled_axis(axis.normalize() * rng.random_range(0.0..max_angle))
}

#[test]
fn orientation_errors_match_the_rotation_logarithm() {
    let mut rng = StdRng::seed_from_u64(3);
    for _ in 0..500 {
        let target = random_rotation(&mut rng, std::f64::consts::PI);
        let relative = random_rotation(&mut rng, std::f64::consts::PI);
        let actual = relative * target;
        let log = (actual * target.transpose()).scaled_axis();
        let exact = orientation_error(
            &rows(actual.matrix()),
            &rows(target.matrix()),
            OrientationError::AxisAngle,
        )
        .unwrap();
        assert!(
            rel_err_slice(&exact, log.as_slice()) < 1e-9,
            "{exact:?} vs {log}"
        );
        let angle = log.norm();
        let cross = orientation_error(
            &rows(actual.matrix()),
            &rows(target.matrix()),
            OrientationError::CrossProduct,
        );
        if angle < 0.49 * std::f64::consts::PI {
            let sin_axis = log * (angle.sin() / angle);
            assert!(rel_err_slice(&cross.unwrap(), sin_axis.as_slice()) < 1e-9);
        } else if angle > 0.51 * std::f64::consts::PI {
            assert_eq!(cross, Err(ControlError::OrientationOutOfRange));
        }
    }
}

#[test]
fn axis_angle_near_and_at_180_degrees() {
    let mut rng = StdRng::seed_from_u64(4);
    for gap in [0.0, 1e-12, 1e-8, 1e-5, 1e-3, 2e-3] {
        for _ in 0..50 {
            let target = random_rotation(&mut rng, std::f64::consts::PI);
            let axis = random_rotation(&mut rng, 3.0) * Vector3::x();
            let relative = Rotation3::from_scaled_axis(axis * (std::f64::consts::PI - gap));
            let actual = relative * target;
            let e = orientation_error(
                &rows(actual.matrix()),
                &rows(target.matrix()),
                OrientationError::AxisAngle,
            )
            .unwrap();
            // The error vector must reproduce the relative rotation (its sign is
            // free at exactly 180°).
            let rebuilt = Rotation3::from_scaled_axis(Vector3::from(e));
            assert!(
                (rebuilt.matrix() - relative.matrix()).amax() < 1e-6,
                "gap {gap}: {e:?}"
            );
            assert!((Vector3::from(e).norm() - (std::f64::consts::PI - gap)).abs() < 1e-6);
        }
    }
}

#[test]
fn square_solve_matches_nalgebra_and_flags_singular_jacobians() {
    let mut rng = StdRng::seed_from_u64(5);
    let task = TaskSpace::<f64, 6>::new([0, 1, 2, 3, 4, 5]).unwrap();
    for _ in 0..200 {
        let a: [[f64; 6]; 6] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let b: [f64; 6] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let m = DMatrix::from_fn(6, 6, |r, c| a[r][c]);
        let expected = m
            .clone()
            .lu()
            .solve(&DVector::from_column_slice(&b))
            .unwrap();
        let (x, ratio) = lu_solve(&a, &b).unwrap();
        // The same partial pivoting: the same U, so the same pivot ratio.
        let u = m.clone().lu().u().diagonal().abs();
        assert!((ratio - u.min() / u.max()).abs() <= 1e-12 * ratio);
        let scale = expected.amax().max(1.0);
        assert!((DVector::from_column_slice(&x) - &expected).amax() < 1e-9 * scale * (1.0 / ratio));
        if ratio >= task.min_pivot_ratio {
            let solved = task.solve(&a, &b).unwrap();
            assert!(
                (DVector::from_column_slice(&solved) - &expected).amax() < 1e-9 * scale / ratio
            );
        }
    }
    let mut singular: [[f64; 6]; 6] =
        std::array::from_fn(|r| std::array::from_fn(|c| (r * 6 + c) as f64));
    singular[5] = singular[4];
    assert_eq!(
        task.solve(&singular, &[1.0; 6]),
        Err(ControlError::NearSingular)
    );
    // A pivot whose inverse overflows, a NaN entry and an infinite one: no
    // factorisation, never a non-finite solution.
    let identity: [[f64; 3]; 3] =
        std::array::from_fn(|r| std::array::from_fn(|c| f64::from(u8::from(r == c))));
    for (entry, value) in [
        ((1, 1), 1e-310),
        ((2, 0), f64::NAN),
        ((0, 2), f64::INFINITY),
    ] {
        let mut a = identity;
        a[entry.0][entry.1] = value;
        assert_eq!(lu_solve(&a, &[1.0; 3]), None, "{value} at {entry:?}");
    }
}

/// `q̇_ref = q̇ − J⁻¹ s` (Algorithm 3.2's shortcut for a square `J`) equals
/// `J⁻¹ ẋ_ref` with `ẋ_ref = J q̇ − s`; a redundant arm's damped least
/// squares still solves for `ẋ_ref`.
#[test]
fn reference_velocity_equals_the_solve_it_replaces() {
    let mut rng = StdRng::seed_from_u64(9);
    let square = TaskSpace::<f64, 6>::new([0, 1, 2, 3, 4, 5]).unwrap();
    let wide = TaskSpace::<f64, 2>::new([0, 2]).unwrap();
    for _ in 0..100 {
        let j: [[f64; 6]; 6] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let (qd, s): ([f64; 6], [f64; 6]) = (
            std::array::from_fn(|_| rng.random_range(-1.0..1.0)),
            std::array::from_fn(|_| rng.random_range(-1.0..1.0)),
        );
        let Ok(inverse) = square.factor(&j) else {
            continue;
        };
        let xd_ref: [f64; 6] =
            std::array::from_fn(|r| (0..6).map(|c| j[r][c] * qd[c]).sum::<f64>() - s[r]);
        let joint_s = inverse.solve(&s).unwrap();
        let shortcut = inverse.reference_velocity(&qd, &xd_ref, &joint_s).unwrap();
        let solved = inverse.solve(&xd_ref).unwrap();
        let scale = solved.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
        let ratio = lu_solve(&j, &s).unwrap().1;
        for (a, b) in shortcut.iter().zip(&solved) {
            assert!((a - b).abs() <= 1e-12 * scale / ratio, "{a} against {b}");
        }

        let j: [[f64; 3]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let inverse = wide.factor(&j).unwrap();
        let (qd, xd_ref) = ([0.3, -0.2, 0.5], [0.1, -0.4]);
        let joint_s = [9.0; 3];
        assert_eq!(
            inverse.reference_velocity(&qd, &xd_ref, &joint_s),
            inverse.solve(&xd_ref)
        );
    }
}

#[test]
fn damped_least_squares_matches_its_formula() {
    let mut rng = StdRng::seed_from_u64(6);
    let wide = TaskSpace::<f64, 2>::new([0, 2])
        .unwrap()
        .with_conditioning(1e-6, 0.05)
        .unwrap();
    let tall = TaskSpace::<f64, 4>::new([0, 1, 2, 5])
        .unwrap()
        .with_conditioning(1e-6, 0.05)
        .unwrap();
    for _ in 0..100 {
        let j: [[f64; 3]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let b = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
        let m = DMatrix::from_fn(2, 3, |r, c| j[r][c]);
        let damped = &m * m.transpose() + DMatrix::identity(2, 2) * 0.0025;
        let expected = m.transpose() * damped.lu().solve(&DVector::from_column_slice(&b)).unwrap();
        assert!(rel_err_slice(&wide.solve(&j, &b).unwrap(), expected.as_slice()) < 1e-10);

        let j: [[f64; 3]; 4] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let b: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let m = DMatrix::from_fn(4, 3, |r, c| j[r][c]);
        let damped = m.transpose() * &m + DMatrix::identity(3, 3) * 0.0025;
        let expected = damped
            .lu()
            .solve(&(m.transpose() * DVector::from_column_slice(&b)))
            .unwrap();
        assert!(rel_err_slice(&tall.solve(&j, &b).unwrap(), expected.as_slice()) < 1e-10);
    }
}

/// One factorisation serves every right-hand side of a step: `factor(J)`
/// then `solve(b)` is `solve(J, b)` to the bit, square, wide and tall.
#[test]
fn one_factorisation_serves_several_right_hand_sides() {
    fn check<const N: usize, const M: usize>(task: &TaskSpace<f64, M>, rng: &mut StdRng) {
        let j: [[f64; N]; M] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let Ok(inverse) = task.factor(&j) else {
            assert!(task.solve(&j, &[1.0; M]).is_err());
            return;
        };
        for _ in 0..3 {
            let b: [f64; M] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            assert_eq!(inverse.solve(&b).unwrap(), task.solve(&j, &b).unwrap());
        }
    }
    let mut rng = StdRng::seed_from_u64(7);
    let square = TaskSpace::<f64, 6>::new([0, 1, 2, 3, 4, 5]).unwrap();
    let wide = TaskSpace::<f64, 2>::new([0, 2]).unwrap();
    let tall = TaskSpace::<f64, 4>::new([0, 1, 2, 5]).unwrap();
    for _ in 0..100 {
        check::<6, 6>(&square, &mut rng);
        check::<3, 2>(&wide, &mut rng);
        check::<3, 4>(&tall, &mut rng);
    }
}

#[test]
fn tirt_is_the_exact_discretisation_of_the_target_impedance() {
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..50 {
        let (m, b, k) = (
            rng.random_range(0.5..5.0),
            rng.random_range(0.0..400.0),
            rng.random_range(10.0..5000.0),
        );
        let dt = rng.random_range(1e-4..2e-2);
        let force = rng.random_range(5.0..100.0);
        let impedance = DiagonalImpedance::new([m], [b], [k]).unwrap();
        let mut tirt = Tirt::new(impedance, 1.0, 0.5).unwrap();
        // The oracle: z(t) = e^{At} z0 + ∫ e^{Aτ} dτ B u, from nalgebra's exp.
        let a = Matrix2::new(0.0, 1.0, -k / m, -b / m);
        let input = Vector2::new(0.0, -force / m);
        let mut z = Vector2::<f64>::zeros();
        for step in 0..40 {
            // The sample time changes every few samples, as in a loop
            // with jitter: each change must replace the cached
            // discretisation, and a repeated one must reuse it.
            let dt = dt * [1.0, 1.0, 1.5, 1.5, 0.5, 0.5][step % 6];
            let (reference, next) = tirt.sample(&[force], dt);
            assert!(reference.in_contact);
            assert!((reference.offset[0] - z[0]).abs() <= 1e-9 * (z[0].abs() + force / k));
            assert!((reference.rate[0] - z[1]).abs() <= 1e-9 * (z[1].abs() + force / k / dt));
            let expected_acc = (-force - b * z[1] - k * z[0]) / m;
            assert!(
                (reference.acceleration[0] - expected_acc).abs()
                    <= 1e-8 * expected_acc.abs().max(force / m)
            );
            tirt.commit(next);
            let phi = (a * dt).exp();
            let gamma = a.try_inverse().unwrap() * (phi - Matrix2::identity()) * input;
            z = phi * z + gamma;
        }
    }
}

#[test]
fn tirt_contact_hysteresis_and_onset_reset() {
    let impedance = DiagonalImpedance::new([2.0, 2.0], [340.0, 340.0], [4000.0, 4000.0]).unwrap();
    let mut tirt = Tirt::new(impedance, 10.0, 5.0).unwrap();
    let drive = |tirt: &mut Tirt<f64, 2>, f: [f64; 2]| {
        let (r, next) = tirt.sample(&f, 1e-3);
        tirt.commit(next);
        r
    };
    assert!(!drive(&mut tirt, [3.0, 4.0]).in_contact);
    assert!(!drive(&mut tirt, [6.0, 8.0]).in_contact); // |F| = 10: not above `on`
    let onset = drive(&mut tirt, [8.0, 6.5]);
    assert!(onset.in_contact);
    assert_eq!(onset.offset, [0.0, 0.0]);
    for _ in 0..1000 {
        drive(&mut tirt, [30.0, 0.0]);
    }
    assert!((tirt.offset()[0] + 30.0 / 4000.0).abs() < 1e-4);
    assert!(drive(&mut tirt, [4.0, 3.0]).in_contact); // |F| = 5: still in contact
    assert!(!drive(&mut tirt, [3.0, 3.0]).in_contact);
    // In free motion the offset relaxes instead of jumping to zero.
    assert!(tirt.offset()[0] < 0.0);
    for _ in 0..2000 {
        drive(&mut tirt, [0.0, 0.0]);
    }
    assert!(tirt.offset()[0].abs() < 1e-9);
}

/// A random virtual trajectory sample near the tool's pose at `q`.
fn virtual_near(model: &Model, q: &[f64], rng: &mut StdRng) -> TaskSample<f64> {
    let frame = model.frame(model.tool.as_deref().unwrap()).unwrap();
    let k = tool_kinematics_in_coordinates(model, frame, q, &vec![0.0; q.len()]);
    let turn = random_rotation(rng, 0.3);
    let mut r = |s: f64| rng.random_range(-s..s);
    TaskSample {
        pose: Pose {
            position: std::array::from_fn(|i| k.position[i] + r(0.05)),
            rotation: rows(&(turn.matrix() * k.rotation)),
        },
        velocity: std::array::from_fn(|_| r(0.5)),
        acceleration: std::array::from_fn(|_| r(2.0)),
    }
}

/// `(x − x_v, ẋ, ẍ)` of the plant's tool in the task rows, the angular
/// error as `sin θ · axis` from nalgebra's logarithm.
fn tool_motion(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    target: &TaskSample<f64>,
) -> ([f64; 6], [f64; 6], [f64; 6]) {
    let frame = model.frame(model.tool.as_deref().unwrap()).unwrap();
    let k = tool_kinematics_in_coordinates(model, frame, q, qd);
    let r_v = Matrix3::from_fn(|i, j| target.pose.rotation[i][j]);
    let log = Rotation3::from_matrix_unchecked(k.rotation * r_v.transpose()).scaled_axis();
    let sin_axis = if log.norm() > 0.0 {
        log * (log.norm().sin() / log.norm())
    } else {
        log
    };
    let row = |r: usize, v: &[f64]| k.columns.iter().zip(v).map(|(c, x)| c[r] * x).sum::<f64>();
    let e = std::array::from_fn(|r| {
        if r < 3 {
            k.position[r] - target.pose.position[r]
        } else {
            sin_axis[r - 3]
        }
    });
    (
        e,
        std::array::from_fn(|r| row(r, qd)),
        std::array::from_fn(|r| row(r, qdd) + k.bias[r]),
    )
}

/// Hogan's law imposes `M(ẍ − ẍ_v) + B(ẋ − ẋ_v) + K e = −F` exactly on the
/// plant with the exact model and sensor; checked with full `M`, `B`, `K`.
fn check_impedance_identity<const N: usize, const P: usize, const M: usize, R>(
    model: &Model,
    rows_: [usize; M],
    seed: u64,
) where
    R: dynreg_runtime::ToolModel<N, P, Scalar = f64>,
{
    let mut rng = StdRng::seed_from_u64(seed);
    let spd = |rng: &mut StdRng, scale: f64| -> [[f64; M]; M] {
        let a = DMatrix::from_fn(M, M, |_, _| rng.random_range(-1.0..1.0));
        let s = &a * a.transpose() * 0.3 + DMatrix::identity(M, M);
        std::array::from_fn(|i| std::array::from_fn(|j| s[(i, j)] * scale))
    };
    let (mm, bb, kk) = (
        spd(&mut rng, 3.0),
        spd(&mut rng, 150.0),
        spd(&mut rng, 2000.0),
    );
    let mut law = Impedance::<f64, N, P, M> {
        target: TargetImpedance::new(mm, bb, kk).unwrap(),
        task: TaskSpace::new(rows_).unwrap(),
        theta: R::theta_nominal(),
        filter: ForceFilter::none(),
        torque_limit: None,
    };
    for (q, qd, _) in states(N, 30, seed as u8) {
        let target = virtual_near(model, &q, &mut rng);
        let force: [f64; M] = std::array::from_fn(|_| rng.random_range(-40.0..40.0));
        let m = Measurement {
            q: q.clone().try_into().unwrap(),
            qd: qd.clone().try_into().unwrap(),
            qdd: None,
        };
        let tau = law.step::<R>(&m, &force, &target, 1e-3).unwrap();
        // The plant feels −F at the tool: τ_total = τ − Jᵀ F.
        let frame = model.frame(model.tool.as_deref().unwrap()).unwrap();
        let k = tool_kinematics_in_coordinates(model, frame, &q, &qd);
        let total: Vec<f64> = (0..N)
            .map(|i| {
                tau[i]
                    - rows_
                        .iter()
                        .enumerate()
                        .map(|(t, &r)| k.columns[i][r] * force[t])
                        .sum::<f64>()
            })
            .collect();
        let qdd = forward_dynamics(model, &q, &qd, &total).unwrap();
        let (e, xd, xdd) = tool_motion(model, &q, &qd, qdd.as_slice(), &target);
        for (a, &ra) in rows_.iter().enumerate() {
            let residual: f64 = (0..M)
                .map(|b| {
                    let rb = rows_[b];
                    mm[a][b] * (xdd[rb] - target.acceleration[rb])
                        + bb[a][b] * (xd[rb] - target.velocity[rb])
                        + kk[a][b] * e[rb]
                })
                .sum::<f64>()
                + force[a];
            let scale = force[a].abs() + kk[a][a] * 0.05 + 1.0;
            assert!(
                residual.abs() < 1e-9 * scale,
                "row {ra}: residual {residual:e}"
            );
        }
    }
}

#[test]
fn hogan_impedance_imposes_the_target_on_the_planar_arm() {
    let model = shipped("impedance_2dof.toml");
    check_impedance_identity::<2, 20, 2, TwoLink>(&model, [0, 1], 11);
}

#[test]
fn hogan_impedance_imposes_the_target_on_the_puma_in_six_dimensions() {
    let model = shipped("puma560.toml").rigid_only();
    check_impedance_identity::<6, 60, 6, Puma>(&model, [0, 1, 2, 3, 4, 5], 12);
}

fn payload_adaptation(initial: f64, gain: f64) -> Adaptation<f64, 60, 1> {
    let column: [f64; 60] = unit_point_mass(50, [0.0, 0.0, 0.1]).unwrap();
    Adaptation::new(
        Puma::theta_nominal(),
        column.map(|x| [x]),
        [initial],
        [gain],
        [-5.0],
        [20.0],
    )
    .unwrap()
}

fn tirt6() -> Tirt<f64, 6> {
    let impedance = DiagonalImpedance::new(
        [5.0, 5.0, 5.0, 0.2, 0.2, 0.2],
        [200.0; 6],
        [2000.0, 2000.0, 2000.0, 50.0, 50.0, 50.0],
    )
    .unwrap();
    Tirt::new(impedance, 8.0, 4.0).unwrap()
}

/// `ẍ_r` of [`tirt6`] at its first sample: `δ = δ̇ = 0`, so
/// `ẍ_r = ẍ_v − M⁻¹ F̂` in contact (`|F̂| > 8 N`) and `ẍ_v` in free motion.
fn reference_acceleration(target: &TaskSample<f64>, force: &[f64; 6]) -> DVector<f64> {
    let mass = [5.0, 5.0, 5.0, 0.2, 0.2, 0.2];
    let contact = force.iter().map(|f| f * f).sum::<f64>().sqrt() > 8.0;
    DVector::from_fn(6, |r, _| {
        target.acceleration[r] - if contact { force[r] / mass[r] } else { 0.0 }
    })
}

/// Algorithm 3.2's torque and update, written with the generic dynamics and
/// nalgebra: `τ = Y_SL(q, q̇, q̇_ref, q̈_ref) θ̂ − Jᵀ K_d s + Jᵀ F̂`,
/// `θ̂_u ← θ̂_u − Γ dt Bᵀ Yᵀ J⁻¹ s`, at the first sample (`δ = 0`).
#[test]
fn algorithm_3_2_matches_the_generic_law() {
    let model = shipped("puma560.toml").rigid_only();
    let frame = model.frame("tool").unwrap().clone();
    let mut rng = StdRng::seed_from_u64(21);
    let (psi, kd, gain, dt) = (
        [8.0, 8.0, 8.0, 4.0, 4.0, 4.0],
        [100.0, 100.0, 100.0, 5.0, 5.0, 5.0],
        3.0,
        2e-3,
    );
    for (q, qd, _) in states(6, 20, 21) {
        let target = virtual_near(&model, &q, &mut rng);
        let force: [f64; 6] = std::array::from_fn(|k| {
            if k < 3 {
                rng.random_range(-20.0..20.0)
            } else {
                0.0
            }
        });
        let mut law = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
            tirt6(),
            psi,
            kd,
            payload_adaptation(0.5, gain),
        )
        .unwrap();
        let m = Measurement {
            q: q.clone().try_into().unwrap(),
            qd: qd.clone().try_into().unwrap(),
            qdd: None,
        };
        let tau = law.step::<Puma>(&m, &force, &target, dt).unwrap();
        // The same law in the PUMA's 20 nominally nonzero base parameters.
        use dynreg::puma560_base_reduced as reduced;
        let in_base = payload_adaptation(0.5, gain)
            .in_base(&reduced::BASE_MAP, &reduced::DROPPED_BASE_MAP)
            .unwrap();
        let mut law_b = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
            tirt6(),
            psi,
            kd,
            in_base,
        )
        .unwrap();
        let tau_b = law_b
            .step::<PumaBaseReduced>(&m, &force, &target, dt)
            .unwrap();

        let k = tool_kinematics_in_coordinates(&model, &frame, &q, &qd);
        let j = DMatrix::from_fn(6, 6, |r, c| k.columns[c][r]);
        let jd = DMatrix::from_fn(6, 6, |r, c| k.column_rates[c][r]);
        let (e, xd, _) = tool_motion(&model, &q, &qd, &[0.0; 6], &target);
        let v = |a: &[f64; 6]| DVector::from_column_slice(a);
        let (e, xd, xd_v) = (v(&e), v(&xd), v(&target.velocity));
        let xdd_v = reference_acceleration(&target, &force);
        let ed = &xd - &xd_v;
        let psi_m = DMatrix::from_diagonal(&v(&psi));
        let s = &ed + &psi_m * &e;
        let xd_ref = &xd_v - &psi_m * &e;
        let lu = j.clone().lu();
        let qd_ref = lu.solve(&xd_ref).unwrap();
        let qdd_ref = lu.solve(&(&xdd_v - &psi_m * &ed - &jd * &qd_ref)).unwrap();
        let layout = ParamLayout::new(ParamKind::Ten, false);
        let y = regressor_slotine_li(
            &model,
            layout,
            &q,
            &qd,
            qd_ref.as_slice(),
            qdd_ref.as_slice(),
        );
        let theta = DVector::from_column_slice(&payload_adaptation(0.5, gain).theta());
        let wrench = v(&force) - DMatrix::from_diagonal(&v(&kd)) * &s;
        let expected = &y * &theta + j.transpose() * &wrench;
        for t in [&tau, &tau_b] {
            assert!(
                rel_err_slice(t, expected.as_slice()) < 1e-9,
                "{t:?}\n{expected}"
            );
        }
        let column =
            DVector::from_column_slice(&unit_point_mass::<f64, 60>(50, [0.0, 0.0, 0.1]).unwrap());
        let step = -gain * dt * column.dot(&(y.transpose() * lu.solve(&s).unwrap()));
        for estimate in [law.adaptation.estimate[0], law_b.adaptation.estimate[0]] {
            let moved = estimate - 0.5;
            assert!(
                (moved - step).abs() < 1e-9 * step.abs().max(1e-6),
                "{moved} vs {step}"
            );
        }
    }
}

/// Algorithm 3.1's torque and update, written with the generic dynamics:
/// `τ = H q̈* + h + Jᵀ F̂ − γ H J⁻¹ e*`, `θ̂_u ← θ̂_u − Γ dt Bᵀ Yᵀ(q, q̇, q̈) H⁻¹ Jᵀ e*`.
#[test]
fn algorithm_3_1_matches_the_generic_law() {
    let model = shipped("puma560.toml").rigid_only();
    let frame = model.frame("tool").unwrap().clone();
    let mut rng = StdRng::seed_from_u64(31);
    let (psi, gamma, gain, dt) = ([8.0, 8.0, 8.0, 4.0, 4.0, 4.0], 3.0, 2.0, 2e-3);
    for (q, qd, qdd) in states(6, 20, 31) {
        let target = virtual_near(&model, &q, &mut rng);
        let force: [f64; 6] = std::array::from_fn(|k| {
            if k < 3 {
                rng.random_range(-20.0..20.0)
            } else {
                0.0
            }
        });
        let mut law = AdaptiveImpedanceCraig::new(
            TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
            tirt6(),
            psi,
            gamma,
            1,
            payload_adaptation(0.5, gain),
        )
        .unwrap();
        let m = Measurement {
            q: q.clone().try_into().unwrap(),
            qd: qd.clone().try_into().unwrap(),
            qdd: Some(qdd.clone().try_into().unwrap()),
        };
        let tau = law.step::<Puma>(&m, &force, &target, dt).unwrap();

        let theta = payload_adaptation(0.5, gain).theta();
        let layout = ParamLayout::new(ParamKind::Ten, false);
        let k = tool_kinematics_in_coordinates(&model, &frame, &q, &qd);
        let j = DMatrix::from_fn(6, 6, |r, c| k.columns[c][r]);
        let (e, xd, _) = tool_motion(&model, &q, &qd, &[0.0; 6], &target);
        let v = |a: &[f64; 6]| DVector::from_column_slice(a);
        let (e, ed) = (v(&e), v(&xd) - v(&target.velocity));
        let (mass, damping, stiffness) = (
            v(&[5.0, 5.0, 5.0, 0.2, 0.2, 0.2]),
            v(&[200.0; 6]),
            v(&[2000.0, 2000.0, 2000.0, 50.0, 50.0, 50.0]),
        );
        let task_acc = reference_acceleration(&target, &force)
            - (damping.component_mul(&ed) + stiffness.component_mul(&e)).component_div(&mass)
            - v(&k.bias);
        let lu = j.clone().lu();
        let qdd_star = lu.solve(&task_acc).unwrap();
        let e_star = &ed + DMatrix::from_diagonal(&v(&psi)) * &e;
        let theta_v = DVector::from_column_slice(&theta);
        let y_star = regressor(&model, layout, &q, &qd, qdd_star.as_slice());
        // H(θ̂) from the regressor: columns Y(q, 0, e_i) θ̂ − g.
        let gravity = regressor(&model, layout, &q, &[0.0; 6], &[0.0; 6]) * &theta_v;
        let h = DMatrix::from_fn(6, 6, |r, c| {
            let mut unit = [0.0; 6];
            unit[c] = 1.0;
            (regressor(&model, layout, &q, &[0.0; 6], &unit) * &theta_v)[r] - gravity[r]
        });
        let expected = &y_star * &theta_v + j.transpose() * v(&force)
            - gamma * &h * lu.solve(&e_star).unwrap();
        assert!(
            rel_err_slice(&tau, expected.as_slice()) < 1e-9,
            "{tau:?}\n{expected}"
        );
        let y = regressor(&model, layout, &q, &qd, &qdd);
        let x = h
            .clone()
            .cholesky()
            .unwrap()
            .solve(&(j.transpose() * &e_star));
        let column =
            DVector::from_column_slice(&unit_point_mass::<f64, 60>(50, [0.0, 0.0, 0.1]).unwrap());
        let step = -gain * dt * column.dot(&(y.transpose() * x));
        let moved = law.adaptation.estimate[0] - 0.5;
        assert!(
            (moved - step).abs() < 1e-9 * step.abs().max(1e-6),
            "{moved} vs {step}"
        );
    }
}

#[test]
fn craig_impedance_checks_the_spr_condition() {
    let adaptation = payload_adaptation(0.5, 1.0);
    let err = AdaptiveImpedanceCraig::<f64, 6, 60, 1, 6>::new(
        TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
        tirt6(),
        [50.0; 6],
        0.0,
        1,
        adaptation,
    );
    // b/m = 40 on the translational rows: ψ = 50 breaks 0 < ψ < b/m.
    assert_eq!(
        err.err(),
        Some(AdaptiveImpedanceError::NotStrictlyPositiveReal(0))
    );
}

#[test]
fn rejected_samples_leave_every_controller_unchanged() {
    let model = shipped("puma560.toml").rigid_only();
    let mut rng = StdRng::seed_from_u64(41);
    let (q, qd, _) = states(6, 1, 41).remove(0);
    let target = virtual_near(&model, &q, &mut rng);
    let m = Measurement {
        q: q.try_into().unwrap(),
        qd: qd.try_into().unwrap(),
        qdd: None,
    };
    let bad_force = [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    let mut slotine = AdaptiveImpedanceSlotineLi::new(
        TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
        tirt6(),
        [8.0; 6],
        [50.0; 6],
        payload_adaptation(0.5, 1.0),
    )
    .unwrap();
    slotine.filter = ForceFilter::new(0.01).unwrap();
    let before = slotine;
    assert_eq!(
        slotine.step::<Puma>(&m, &bad_force, &target, 1e-3),
        Err(ControlError::NonFiniteInput)
    );
    assert_eq!(slotine, before);
    let mut craig = AdaptiveImpedanceCraig::new(
        TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
        tirt6(),
        [8.0; 6],
        1.0,
        1,
        payload_adaptation(0.5, 1.0),
    )
    .unwrap();
    let before = craig;
    assert_eq!(
        craig.step::<Puma>(&m, &bad_force, &target, 1e-3),
        Err(ControlError::NonFiniteInput)
    );
    assert_eq!(craig, before);
    let mut bad_target = target;
    bad_target.velocity[4] = f64::INFINITY;
    assert_eq!(
        craig.step::<Puma>(&m, &[0.0; 6], &bad_target, 1e-3),
        Err(ControlError::NonFiniteInput)
    );
    assert_eq!(craig, before);

    // The 2-DOF arm stretched straight: J is singular.
    let mut hogan = Impedance::<f64, 2, 20, 2> {
        target: TargetImpedance::diagonal([2.0; 2], [100.0; 2], [4000.0; 2]).unwrap(),
        task: TaskSpace::new([0, 1]).unwrap(),
        theta: TwoLink::theta_nominal(),
        filter: ForceFilter::new(0.01).unwrap(),
        torque_limit: None,
    };
    let before = hogan;
    let straight = Measurement {
        q: [0.3, 0.0],
        qd: [0.1, 0.2],
        qdd: None,
    };
    let plane = shipped("impedance_2dof.toml");
    let near = virtual_near(&plane, &[0.3, 0.0], &mut rng);
    assert_eq!(
        hogan.step::<TwoLink>(&straight, &[1.0, 2.0], &near, 1e-3),
        Err(ControlError::NearSingular)
    );
    assert_eq!(hogan, before);
}

#[test]
fn algorithm_3_2_in_f32_agrees_with_f64() {
    let model = shipped("puma560.toml").rigid_only();
    let mut rng = StdRng::seed_from_u64(51);
    for (q, qd, _) in states(6, 10, 51) {
        let target = virtual_near(&model, &q, &mut rng);
        let force = [5.0, -3.0, 2.0, 0.0, 0.0, 0.0];
        let mut law64 = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
            tirt6(),
            [8.0; 6],
            [50.0; 6],
            payload_adaptation(0.5, 1.0),
        )
        .unwrap();
        let m64 = Measurement {
            q: q.clone().try_into().unwrap(),
            qd: qd.clone().try_into().unwrap(),
            qdd: None,
        };
        let tau64 = law64.step::<Puma>(&m64, &force, &target, 1e-3).unwrap();
        let f = |x: &[f64]| -> Vec<f32> { x.iter().map(|&v| v as f32).collect() };
        let column: [f32; 60] = unit_point_mass(50, [0.0, 0.0, 0.1]).unwrap();
        let adaptation = Adaptation::new(
            PumaF32::theta_nominal(),
            column.map(|x| [x]),
            [0.5],
            [1.0],
            [-5.0],
            [20.0],
        )
        .unwrap();
        let impedance = DiagonalImpedance::new(
            [5.0, 5.0, 5.0, 0.2, 0.2, 0.2],
            [200.0; 6],
            [2000.0, 2000.0, 2000.0, 50.0, 50.0, 50.0],
        )
        .unwrap();
        let mut law32 = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new([0, 1, 2, 3, 4, 5]).unwrap(),
            Tirt::new(impedance, 8.0, 4.0).unwrap(),
            [8.0; 6],
            [50.0; 6],
            adaptation,
        )
        .unwrap();
        let m32 = Measurement {
            q: f(&m64.q).try_into().unwrap(),
            qd: f(&m64.qd).try_into().unwrap(),
            qdd: None,
        };
        let v32 = TaskSample {
            pose: Pose {
                position: f(&target.pose.position).try_into().unwrap(),
                rotation: target.pose.rotation.map(|r| f(&r).try_into().unwrap()),
            },
            velocity: f(&target.velocity).try_into().unwrap(),
            acceleration: f(&target.acceleration).try_into().unwrap(),
        };
        let tau32 = law32
            .step::<PumaF32>(&m32, &f(&force).try_into().unwrap(), &v32, 1e-3)
            .unwrap();
        let scale = tau64.iter().fold(0.0f64, |a, t| a.max(t.abs()));
        for (a, b) in tau32.iter().zip(&tau64) {
            assert!(
                (f64::from(*a) - b).abs() < 1e-4 * scale,
                "{tau32:?} vs {tau64:?}"
            );
        }
    }
}

/// [4.10]: the twist by finite difference of two poses reproduces a
/// constant twist exactly (angular part by the rotation logarithm).
#[test]
fn twist_by_difference_recovers_a_constant_twist() {
    use dynreg_runtime::task_space::twist_by_difference;
    let mut rng = StdRng::seed_from_u64(61);
    for _ in 0..100 {
        let start = random_rotation(&mut rng, std::f64::consts::PI);
        let omega = Vector3::new(
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
            rng.random_range(-2.0..2.0),
        );
        let v = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        let dt = 0.005;
        let p0 = [0.1, 0.2, 0.3];
        let previous = Pose {
            position: p0,
            rotation: rows(start.matrix()),
        };
        let turned = Rotation3::from_scaled_axis(omega * dt) * start;
        let current = Pose {
            position: std::array::from_fn(|k| p0[k] + v[k] * dt),
            rotation: rows(turned.matrix()),
        };
        let twist = twist_by_difference(&previous, &current, dt).unwrap();
        let expected = [v[0], v[1], v[2], omega.x, omega.y, omega.z];
        assert!(
            rel_err_slice(&twist, &expected) < 1e-9,
            "{twist:?} vs {expected:?}"
        );
    }
    let pose = Pose {
        position: [0.0; 3],
        rotation: rows(&Matrix3::identity()),
    };
    assert_eq!(
        twist_by_difference(&pose, &pose, 0.0),
        Err(ControlError::BadSampleTime)
    );
}

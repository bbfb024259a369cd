//! The runtime's controllers in closed loop with a simulated robot: the
//! plant is the generic forward dynamics of the model (RK4, 0.25 ms), the
//! controller runs on the generated code at its own rate with zero-order
//! hold. Gains and trajectories are stated in each test.

mod common;

use common::*;
use dynreg_codegen::Model;
use dynreg_codegen::model::RigidInertia;
use dynreg_runtime::adaptation::{Adaptation, AdaptationError, Consistency, unit_point_mass};
use dynreg_runtime::computed_torque::ComputedTorque;
use dynreg_runtime::craig::{Craig, CraigConfigError};
use dynreg_runtime::pd::Pd;
use dynreg_runtime::slotine_li_modified::{Law, ModifiedSlotineLi};
use dynreg_runtime::{ControlError, Desired, Measurement, RobotModel};
use dynreg_sim::trajectory::Sinusoid;
use dynreg_sim::{FnController, Setup};
use nalgebra::Vector3;

dynreg_runtime::impl_robot_model!(Puma, dynreg::puma560);
dynreg_runtime::impl_robot_model!(TwoLink, dynreg::impedance_2dof);
dynreg_runtime::impl_robot_model!(PumaBase, dynreg::puma560_base);
dynreg_runtime::impl_robot_model!(PumaBaseReduced, dynreg::puma560_base_reduced);

/// The thesis's PUMA trajectory (§2.4) on joints 1–3 with 20° wrist
/// sinusoids, from the simulator's trajectory definitions.
fn puma_desired(t: f64) -> Desired<f64, 6> {
    Sinusoid::puma(20.0).desired(t)
}

/// Runs `controller` against `plant` in the simulator (RK4 at ≤ 0.5 ms,
/// zero-order hold); returns the max-norm error history per control
/// sample. A rejected sample fails the test.
fn simulate<const N: usize>(
    plant: &Model,
    q0: [f64; N],
    desired: impl Fn(f64) -> Desired<f64, N>,
    control_period: f64,
    duration: f64,
    controller: impl FnMut(
        &Measurement<f64, N>,
        &Desired<f64, N>,
        f64,
    ) -> Result<[f64; N], ControlError>,
) -> Vec<f64> {
    let setup = Setup {
        plant,
        payload: None,
        q0,
        desired: &desired,
        rate_hz: 1.0 / control_period,
        duration,
        torque_limit: None,
        noise: 0.0,
        seed: 0,
        measure_acceleration: false,
    };
    let trace = dynreg_sim::run(&setup, &mut FnController(controller)).expect("plant");
    assert_eq!(trace.rejected, 0, "the controller rejected samples");
    assert!(trace.diverged_at.is_none(), "diverged");
    (0..trace.t.len()).map(|k| trace.max_error(k)).collect()
}

fn puma_plant(extra_payload: f64) -> Model {
    let mut plant = shipped("puma560.toml").rigid_only();
    let point = RigidInertia {
        mass: extra_payload,
        com: Vector3::new(0.0, 0.0, 0.062),
        inertia_com: nalgebra::Matrix3::zeros(),
    };
    plant.bodies[5].inertia = plant.bodies[5].inertia.combined(&point);
    plant
}

#[test]
fn computed_torque_tracks_the_puma_trajectory() {
    let plant = puma_plant(0.0);
    let ct = ComputedTorque::critically_damped([20.0; 6], Puma::theta_nominal());
    let mut q0 = puma_desired(0.0).q;
    q0[1] += 0.05;
    let errors = simulate(&plant, q0, puma_desired, 0.001, 1.5, |m, d, dt| {
        ct.step::<Puma>(m, d, dt)
    });
    let last = errors.last().unwrap();
    assert!(*last < 1e-4, "final error {last} rad");
}

#[test]
fn pd_with_gravity_compensation_holds_a_setpoint() {
    let plant = puma_plant(0.0);
    // The wrist links carry about 1e-3 kg·m²: their gains are scaled to it.
    let pd = Pd {
        kp: [300.0, 300.0, 300.0, 2.0, 2.0, 2.0],
        kv: [30.0, 30.0, 30.0, 0.1, 0.1, 0.1],
        gravity_theta: Some(Puma::theta_nominal()),
        torque_limit: None,
    };
    let target = Desired {
        q: [0.3, -1.2, 0.4, 0.2, -0.3, 0.1],
        qd: [0.0; 6],
        qdd: [0.0; 6],
    };
    let errors = simulate(
        &plant,
        [0.0, -1.0, 0.2, 0.0, 0.0, 0.0],
        |_| target,
        0.001,
        4.0,
        |m, d, dt| pd.step::<Puma>(m, d, dt),
    );
    assert!(
        *errors.last().unwrap() < 1e-3,
        "final error {}",
        errors.last().unwrap()
    );
}

/// The payload mass as the one unknown: the column of a unit point mass at
/// the hand's COM on link 6 (block offset 50). True extra payload 2 kg,
/// initial estimate 0.
fn payload_adaptation(gain: f64) -> Adaptation<f64, 60, 1> {
    let column: [f64; 60] = unit_point_mass(50, [0.0, 0.0, 0.062]).unwrap();
    let basis: [[f64; 1]; 60] = column.map(|x| [x]);
    Adaptation::new(Puma::theta_nominal(), basis, [0.0], [gain], [0.0], [20.0]).unwrap()
}

#[test]
fn modified_slotine_li_identifies_the_payload_on_the_puma() {
    for law in [Law::Standard, Law::QuasiComputedTorque] {
        let plant = puma_plant(2.0);
        // 200 Hz as in the thesis; K scaled to each joint's inertia.
        let k = [60.0, 60.0, 30.0, 0.3, 0.3, 0.3];
        let mut controller = ModifiedSlotineLi {
            lambda: [10.0; 6],
            k,
            law,
            adaptation: payload_adaptation(20.0),
            torque_limit: None,
        };
        let errors = simulate(
            &plant,
            puma_desired(0.0).q,
            puma_desired,
            0.005,
            10.0,
            |m, d, dt| controller.step::<Puma>(m, d, dt),
        );
        assert_identified(
            &format!("{law:?}"),
            &errors,
            controller.adaptation.estimate[0],
        );
    }
}

/// Three unknowns of the full layout: the payload mass (a unit point mass
/// at the hand's COM), link 3's mass (regrouped into five base
/// parameters) and link 2's first moment `mcx`; true extra payload 2 kg.
fn three_unknowns() -> Adaptation<f64, 60, 3> {
    let payload: [f64; 60] = unit_point_mass(50, [0.0, 0.0, 0.062]).unwrap();
    let mut basis = [[0.0; 3]; 60];
    for (row, x) in basis.iter_mut().zip(payload) {
        row[0] = x;
    }
    basis[20][1] = 1.0;
    basis[11][2] = 1.0;
    let mut known = Puma::theta_nominal();
    (known[20], known[11]) = (0.0, 0.0);
    let nominal = Puma::theta_nominal();
    Adaptation::new(
        known,
        basis,
        [0.0, 0.8 * nominal[20], 1.1 * nominal[11]],
        [20.0, 5.0, 1.0],
        [0.0, 0.0, -10.0],
        [20.0, 40.0, 10.0],
    )
    .unwrap()
}

/// The modified Slotine–Li controller on `adaptation` in the full layout
/// (the 200 Hz payload test's gains).
fn msl<const P: usize, const U: usize>(
    adaptation: Adaptation<f64, P, U>,
) -> ModifiedSlotineLi<f64, 6, P, U> {
    ModifiedSlotineLi {
        lambda: [10.0; 6],
        k: [60.0, 60.0, 30.0, 0.3, 0.3, 0.3],
        law: Law::Standard,
        adaptation,
        torque_limit: None,
    }
}

/// Whether two torque or estimate vectors agree to 1e-10 of their size.
fn assert_same(label: &str, a: &[f64], b: &[f64]) {
    let scale = a.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let gap = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(gap <= 1e-10 * scale, "{label}: {a:?} against {b:?}");
}

#[test]
fn slotine_li_in_base_parameters_is_the_same_controller() {
    use dynreg::{puma560_base as base, puma560_base_reduced as reduced};
    let plant = puma_plant(2.0);
    let full = three_unknowns();
    let mut on_full = msl(full);
    let mut on_base = msl(full
        .in_base(&base::BASE_MAP, &base::DROPPED_BASE_MAP)
        .unwrap());
    let mut on_reduced = msl(full
        .in_base(&reduced::BASE_MAP, &reduced::DROPPED_BASE_MAP)
        .unwrap());
    assert_eq!((base::NUM_DROPPED_BASE, reduced::NUM_DROPPED_BASE), (0, 16));
    let errors = simulate(
        &plant,
        puma_desired(0.0).q,
        puma_desired,
        0.005,
        4.0,
        |m, d, dt| {
            let tau = on_full.step::<Puma>(m, d, dt)?;
            let tau_base = on_base.step::<PumaBase>(m, d, dt)?;
            let tau_reduced = on_reduced.step::<PumaBaseReduced>(m, d, dt)?;
            assert_same("torque, base", &tau, &tau_base);
            assert_same("torque, base-reduced", &tau, &tau_reduced);
            Ok(tau)
        },
    );
    let estimate = on_full.adaptation.estimate;
    assert_same("estimate, base", &estimate, &on_base.adaptation.estimate);
    assert_same(
        "estimate, base-reduced",
        &estimate,
        &on_reduced.adaptation.estimate,
    );
    assert!((estimate[0] - 2.0).abs() < 0.5, "payload {estimate:?}");
    assert!(errors.iter().all(|e| e.is_finite()));
}

#[test]
fn base_coordinates_refuse_what_the_module_left_out() {
    use dynreg::{puma560_base as base, puma560_base_reduced as reduced};
    // link6.Ixx alone: its base parameter (link6.Ixx − link6.Iyy) has
    // nominal value 0, so the base-reduced module left it out.
    let alone = Adaptation::select(Puma::theta_nominal(), [54], [0.0], [1.0], [0.0], [1.0]);
    let alone = alone.unwrap();
    assert!(
        alone
            .in_base(&base::BASE_MAP, &base::DROPPED_BASE_MAP)
            .is_ok()
    );
    assert_eq!(
        alone.in_base(&reduced::BASE_MAP, &reduced::DROPPED_BASE_MAP),
        Err(AdaptationError::OutsideBaseModule)
    );
    // A known part outside the reduced set is refused the same way.
    let mut tilted = Puma::theta_nominal();
    tilted[54] += 1e-3;
    let known = Adaptation::new(tilted, [[0.0]; 60], [0.0], [1.0], [0.0], [1.0]).unwrap();
    assert_eq!(
        known.in_base(&reduced::BASE_MAP, &reduced::DROPPED_BASE_MAP),
        Err(AdaptationError::OutsideBaseModule)
    );
    // Base parameters are not bodies: consistent blocks are refused.
    let body = Adaptation::new(
        Puma::theta_nominal(),
        core::array::from_fn(|i| core::array::from_fn(|u| f64::from(u8::from(i == 50 + u)))),
        unit_point_mass::<f64, 10>(0, [0.0, 0.0, 0.1]).unwrap(),
        [1.0; 10],
        [-1.0; 10],
        [1.0; 10],
    )
    .unwrap()
    .with_consistency(Consistency::Projected {
        bodies: 1,
        epsilon: 0.0,
    })
    .unwrap();
    assert_eq!(
        body.in_base(&base::BASE_MAP, &base::DROPPED_BASE_MAP),
        Err(AdaptationError::BadConsistency)
    );
}

/// The 2 kg payload identified to 0.1 kg, tracking within 0.5° over the
/// last second of the 10 s run at 200 Hz.
fn assert_identified(label: &str, errors: &[f64], estimate: f64) {
    assert!(
        (estimate - 2.0).abs() < 0.1,
        "{label}: payload estimate {estimate} kg, true 2 kg"
    );
    let late = errors[errors.len() - 200..]
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    assert!(late < 0.5f64.to_radians(), "{label}: late error {late} rad");
}

#[test]
fn slotine_li_identifies_the_payload_on_the_puma() {
    use dynreg_runtime::slotine_li::SlotineLi;
    let plant = puma_plant(2.0);
    let k = [60.0, 60.0, 30.0, 0.3, 0.3, 0.3];
    let mut controller = SlotineLi {
        lambda: [10.0; 6],
        k,
        adaptation: payload_adaptation(20.0),
        torque_limit: None,
    };
    let errors = simulate(
        &plant,
        puma_desired(0.0).q,
        puma_desired,
        0.005,
        10.0,
        |m, d, dt| controller.step::<Puma>(m, d, dt),
    );
    assert_identified(
        "original Slotine–Li",
        &errors,
        controller.adaptation.estimate[0],
    );
}

#[test]
fn craig_identifies_the_payload_on_the_two_link_arm() {
    // True payload 1.0 kg at the tip instead of the model's 0.5 kg.
    let mut plant = shipped("impedance_2dof.toml").rigid_only();
    let tip = RigidInertia {
        mass: 0.5,
        com: Vector3::new(1.0, 0.0, 0.0),
        inertia_com: nalgebra::Matrix3::zeros(),
    };
    plant.bodies[1].inertia = plant.bodies[1].inertia.combined(&tip);
    let column: [f64; 20] = unit_point_mass(10, [1.0, 0.0, 0.0]).unwrap();
    let nominal = TwoLink::theta_nominal();
    let adaptation =
        Adaptation::new(nominal, column.map(|x| [x]), [0.0], [5.0], [-0.5], [5.0]).unwrap();
    let mut craig = Craig::new([100.0; 2], [20.0; 2], [5.0; 2], adaptation).unwrap();
    let desired = |t: f64| {
        let (w1, w2) = (2.0, 3.1);
        Desired {
            q: [0.5 * (w1 * t).sin(), 0.8 + 0.6 * (w2 * t).sin()],
            qd: [0.5 * w1 * (w1 * t).cos(), 0.6 * w2 * (w2 * t).cos()],
            qdd: [
                -0.5 * w1 * w1 * (w1 * t).sin(),
                -0.6 * w2 * w2 * (w2 * t).sin(),
            ],
        }
    };
    simulate(&plant, desired(0.0).q, desired, 0.002, 15.0, |m, d, dt| {
        craig.step::<TwoLink>(m, d, dt)
    });
    let extra = craig.adaptation.estimate[0];
    assert!(
        (extra - 0.5).abs() < 0.05,
        "extra payload estimate {extra} kg, true 0.5 kg"
    );
}

#[test]
fn craig_checks_the_spr_condition() {
    let adaptation =
        Adaptation::select(TwoLink::theta_nominal(), [10], [1.0], [1.0], [0.0], [5.0]).unwrap();
    assert_eq!(
        Craig::new([100.0; 2], [20.0; 2], [5.0, 25.0], adaptation).unwrap_err(),
        CraigConfigError::NotStrictlyPositiveReal(1)
    );
    assert_eq!(
        Craig::new([100.0; 2], [20.0; 2], [0.0, 5.0], adaptation).unwrap_err(),
        CraigConfigError::NotStrictlyPositiveReal(0)
    );
}

#[test]
fn non_finite_inputs_give_errors_and_leave_the_state() {
    let mut controller = ModifiedSlotineLi {
        lambda: [5.0; 6],
        k: [20.0; 6],
        law: Law::Standard,
        adaptation: payload_adaptation(1.0),
        torque_limit: None,
    };
    let d = puma_desired(0.3);
    let good = Measurement {
        q: d.q,
        qd: d.qd,
        qdd: None,
    };
    controller.step::<Puma>(&good, &d, 0.005).unwrap();
    let before = controller;
    let mut bad = good;
    bad.q[2] = f64::NAN;
    assert_eq!(
        controller.step::<Puma>(&bad, &d, 0.005),
        Err(ControlError::NonFiniteInput)
    );
    let mut bad_d = d;
    bad_d.qdd[0] = f64::INFINITY;
    assert_eq!(
        controller.step::<Puma>(&good, &bad_d, 0.005),
        Err(ControlError::NonFiniteInput)
    );
    assert_eq!(
        controller.step::<Puma>(&good, &d, 0.0),
        Err(ControlError::BadSampleTime)
    );
    assert_eq!(controller, before, "a rejected sample changes no state");
    let ct = ComputedTorque::critically_damped([10.0; 6], Puma::theta_nominal());
    assert_eq!(
        ct.step::<Puma>(&bad, &d, 0.005),
        Err(ControlError::NonFiniteInput)
    );
}

#[test]
fn torque_saturation_and_projection() {
    let mut ct = ComputedTorque::critically_damped([30.0; 6], Puma::theta_nominal());
    ct.torque_limit = Some([5.0; 6]);
    let d = puma_desired(0.0);
    let far = Measurement {
        q: [1.0; 6],
        qd: [0.0; 6],
        qdd: None,
    };
    let tau = ct.step::<Puma>(&far, &d, 0.001).unwrap();
    assert!(
        tau.iter().all(|t| t.abs() <= 5.0) && tau.iter().any(|t| t.abs() == 5.0),
        "{tau:?}"
    );
    // A mass estimate never leaves [0, 20] kg, however large the update.
    let a = payload_adaptation(1e9);
    assert_eq!(a.stepped(&[-1.0], 1.0), Some([0.0]));
    assert_eq!(a.stepped(&[1.0], 1.0), Some([20.0]));
}

#[test]
fn runtime_mass_matrix_matches_the_oracle() {
    let model = shipped("puma560.toml").rigid_only();
    for (q, _, _) in states(6, 20, 8) {
        let mut h = [[0.0; 6]; 6];
        Puma::mass_matrix(
            &q.clone().try_into().unwrap(),
            &Puma::theta_nominal(),
            &mut h,
        );
        let oracle = dynreg_codegen::dynamics::mass_matrix(&model, &q);
        for (row, expected) in h.iter().zip(oracle.row_iter()) {
            assert!(rel_err_slice(row, expected.transpose().as_slice()) < 1e-12);
        }
    }
}

/// The trait's defaults: the joint trigonometry and the plain methods.
struct Defaults;

impl RobotModel<6, 60> for Defaults {
    type Scalar = f64;
    fn regressor(q: &[f64; 6], qd: &[f64; 6], qdd: &[f64; 6], y: &mut [[f64; 60]; 6]) {
        Puma::regressor(q, qd, qdd, y);
    }
    fn regressor_transpose_times(
        q: &[f64; 6],
        qd: &[f64; 6],
        qdd: &[f64; 6],
        s: &[f64; 6],
        out: &mut [f64; 60],
    ) {
        Puma::regressor_transpose_times(q, qd, qdd, s, out);
    }
    fn slotine_li_regressor(
        q: &[f64; 6],
        qd: &[f64; 6],
        qd_ref: &[f64; 6],
        qdd_ref: &[f64; 6],
        y: &mut [[f64; 60]; 6],
    ) {
        Puma::slotine_li_regressor(q, qd, qd_ref, qdd_ref, y);
    }
    fn inverse_dynamics(
        q: &[f64; 6],
        qd: &[f64; 6],
        qdd: &[f64; 6],
        theta: &[f64; 60],
        tau: &mut [f64; 6],
    ) {
        Puma::inverse_dynamics(q, qd, qdd, theta, tau);
    }
    fn gravity(q: &[f64; 6], theta: &[f64; 60], g: &mut [f64; 6]) {
        Puma::gravity(q, theta, g);
    }
    fn theta_nominal() -> [f64; 60] {
        Puma::theta_nominal()
    }
}

/// A step's shared trigonometry changes no result: the generated
/// `joint_trig` is the trait's default, and each `_with_trig` method
/// equals its plain method to the bit.
#[test]
fn shared_joint_trigonometry_changes_no_result() {
    let theta = Puma::theta_nominal();
    for (q, qd, qdd) in states(6, 50, 9) {
        let (q, qd, qdd): ([f64; 6], [f64; 6], [f64; 6]) =
            (to_array(&q), to_array(&qd), to_array(&qdd));
        let trig = Puma::joint_trig(&q);
        assert_eq!(trig, Defaults::joint_trig(&q));
        let (mut plain, mut shared) = ([0.0; 6], [0.0; 6]);
        Puma::inverse_dynamics(&q, &qd, &qdd, &theta, &mut plain);
        Puma::inverse_dynamics_with_trig(&trig, &q, &qd, &qdd, &theta, &mut shared);
        assert_eq!(plain, shared);
        Puma::gravity(&q, &theta, &mut plain);
        Puma::gravity_with_trig(&trig, &q, &theta, &mut shared);
        assert_eq!(plain, shared);
        // The generated H against the default's seven inverse-dynamics calls.
        let (mut h, mut h_shared, mut h_default) = ([[0.0; 6]; 6], [[0.0; 6]; 6], [[0.0; 6]; 6]);
        Puma::mass_matrix(&q, &theta, &mut h);
        Puma::mass_matrix_with_trig(&trig, &q, &theta, &mut h_shared);
        assert_eq!(h, h_shared);
        Defaults::mass_matrix(&q, &theta, &mut h_default);
        assert!(rel_err_slice(&h.concat(), &h_default.concat()) < 1e-12);
        let (mut out, mut out_shared) = ([0.0; 60], [0.0; 60]);
        Puma::regressor_transpose_times(&q, &qd, &qdd, &qd, &mut out);
        Puma::regressor_transpose_times_with_trig(&trig, &q, &qd, &qdd, &qd, &mut out_shared);
        assert_eq!(out, out_shared);
        Puma::slotine_li_torque_and_transpose_times(
            &q, &qd, &qdd, &qd, &theta, &qdd, &mut plain, &mut out,
        );
        Puma::slotine_li_torque_and_transpose_times_with_trig(
            &trig,
            &q,
            &qd,
            &qdd,
            &qd,
            &theta,
            &qdd,
            &mut shared,
            &mut out_shared,
        );
        assert_eq!((plain, out), (shared, out_shared));
    }
}

fn to_array(v: &[f64]) -> [f64; 6] {
    v.try_into().unwrap()
}

dynreg_runtime::impl_robot_model!(PumaF32, dynreg::puma560_f32);

/// The same controllers in f32 on the f32 generated code agree with f64.
#[test]
fn f32_controllers_agree_with_f64() {
    let d = puma_desired(0.7);
    let m = Measurement {
        q: d.q.map(|x| x + 0.01),
        qd: d.qd,
        qdd: None,
    };
    let ct = ComputedTorque::critically_damped([10.0; 6], Puma::theta_nominal());
    let ct32 = ComputedTorque::critically_damped([10.0f32; 6], PumaF32::theta_nominal());
    let to32 = |v: [f64; 6]| v.map(|x| x as f32);
    let m32 = Measurement {
        q: to32(m.q),
        qd: to32(m.qd),
        qdd: None,
    };
    let d32 = Desired {
        q: to32(d.q),
        qd: to32(d.qd),
        qdd: to32(d.qdd),
    };
    let a = ct.step::<Puma>(&m, &d, 0.005).unwrap();
    let b = ct32.step::<PumaF32>(&m32, &d32, 0.005).unwrap();
    let scale = a.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - f64::from(*y)).abs() < 1e-4 * scale, "{a:?} vs {b:?}");
    }
    let column: [f32; 60] = unit_point_mass(50, [0.0, 0.0, 0.062]).unwrap();
    let adaptation = Adaptation::new(
        PumaF32::theta_nominal(),
        column.map(|x| [x]),
        [0.0],
        [20.0],
        [0.0],
        [20.0],
    )
    .unwrap();
    let mut sl = dynreg_runtime::slotine_li::SlotineLi {
        lambda: [10.0f32; 6],
        k: [10.0; 6],
        adaptation,
        torque_limit: None,
    };
    let tau = sl.step::<PumaF32>(&m32, &d32, 0.005).unwrap();
    assert!(tau.iter().all(|t| t.is_finite()));
}

/// `θ̂ = θ_known + B θ̂_u` and `Bᵀ v` equal nalgebra's products, for a `B`
/// with at most P nonzero entries (kept as a list) and for a dense one
/// (used as it is), with zeros scattered in both; a non-finite `B` is
/// refused.
#[test]
fn adaptation_products_match_dense_linear_algebra() {
    use dynreg_runtime::adaptation::AdaptationError;
    use nalgebra::{DMatrix, DVector};
    let mut seed = 7_u64;
    let mut next = || {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for keep in [0.05, 0.9] {
        let mut basis = [[0.0; 4]; 20];
        for row in &mut basis {
            for b in row.iter_mut() {
                let x = next();
                *b = if x.abs() < keep { next() } else { 0.0 };
            }
        }
        let known: [f64; 20] = core::array::from_fn(|_| next());
        let estimate: [f64; 4] = core::array::from_fn(|_| next());
        let v: [f64; 20] = core::array::from_fn(|_| next());
        let a = Adaptation::new(known, basis, estimate, [1.0; 4], [-2.0; 4], [2.0; 4]).unwrap();
        let b = DMatrix::from_fn(20, 4, |i, u| basis[i][u]);
        let theta = DVector::from_column_slice(&known) + &b * DVector::from_column_slice(&estimate);
        let projected = b.transpose() * DVector::from_column_slice(&v);
        let nonzeros = basis.iter().flatten().filter(|x| **x != 0.0).count();
        // Both representations are exercised: a list (≤ 20) and dense.
        assert_eq!(nonzeros <= 20, keep < 0.5, "{nonzeros} nonzeros");
        for (got, want) in a.theta().iter().zip(theta.iter()) {
            assert!(
                (got - want).abs() <= 1e-14 * (1.0 + want.abs()),
                "{nonzeros} nonzeros"
            );
        }
        for (got, want) in a.project(&v).iter().zip(projected.iter()) {
            assert!(
                (got - want).abs() <= 1e-14 * (1.0 + want.abs()),
                "{nonzeros} nonzeros"
            );
        }
    }
    let mut bad = [[0.0; 1]; 20];
    bad[3][0] = f64::NAN;
    assert_eq!(
        Adaptation::new([0.0; 20], bad, [0.0], [1.0], [-1.0], [1.0]),
        Err(AdaptationError::BadGainOrBounds)
    );
}

//! Panic-freedom, proven by the linker: this binary's `#[panic_handler]`
//! calls `dynreg_panic_path_reachable`, a function defined nowhere. After
//! optimisation (fat LTO, one codegen unit) the linker drops every unused
//! section, so the build succeeds only if no panic path (bounds check,
//! integer overflow or division, `unwrap`, slice copy length check) is
//! left in anything called here: every function of the generated PUMA 560
//! module (f64 and f32, recursive and closed form, with drive columns, the
//! tool kinematics) and
//! the `step` of every `dynreg-runtime` controller, on inputs the
//! optimiser cannot see (`black_box`). A failed proof is a link error
//! naming `dynreg_panic_path_reachable`.
#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::computed_torque::ComputedTorque;
use dynreg_runtime::craig::Craig;
use dynreg_runtime::pd::Pd;
use dynreg_runtime::slotine_li::SlotineLi;
use dynreg_runtime::slotine_li_modified::{Law, ModifiedSlotineLi};
use dynreg_runtime::{Desired, Measurement};

dynreg_runtime::impl_robot_model!(Puma, dynreg::puma560);
dynreg_runtime::impl_robot_model!(Puma32, dynreg::puma560_f32);

unsafe extern "C" {
    /// Defined nowhere: any call that survives optimisation fails the link.
    fn dynreg_panic_path_reachable() -> !;
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // SAFETY: never called in a binary that links; see the module docs.
    unsafe { dynreg_panic_path_reachable() }
}

mod rt;

/// Calls every function of one generated PUMA module on opaque inputs and
/// folds the results into a checksum.
macro_rules! every_generated_function {
    ($module:path, $t:ty) => {{
        use $module as m;
        let q: [$t; m::DOF] = black_box([0.1; m::DOF]);
        let qd: [$t; m::DOF] = black_box([0.2; m::DOF]);
        let qdd: [$t; m::DOF] = black_box([0.3; m::DOF]);
        let theta: [$t; m::NUM_PARAMS] = black_box(m::THETA_NOMINAL);
        let mut y = [[0.0; m::NUM_PARAMS]; m::DOF];
        let mut out = [0.0; m::NUM_PARAMS];
        let mut tau = [0.0; m::DOF];
        let mut g = [0.0; m::DOF];
        m::regressor(&q, &qd, &qdd, &mut y);
        m::regressor_transpose_times(&q, &qd, &qdd, &qdd, &mut out);
        m::inverse_dynamics(&q, &qd, &qdd, &theta, &mut tau);
        m::gravity(&q, &theta, &mut g);
        black_box((&y, &out, &tau, &g));
        m::slotine_li_regressor(&q, &qd, &qd, &qdd, &mut y);
        black_box(&y);
        let mut compact = [0.0; m::NNZ];
        m::regressor_nonzero(&q, &qd, &qdd, &mut compact);
        m::inverse_dynamics_and_transpose_times(&q, &qd, &qdd, &theta, &qdd, &mut tau, &mut out);
        black_box((&compact, &tau, &out));
        let (mut p, mut r, mut j, mut a) = ([0.0; 3], [[0.0; 3]; 3], [[0.0; m::DOF]; 6], [0.0; 6]);
        m::tool_pose(&q, &mut p, &mut r);
        m::tool_jacobian(&q, &mut j);
        m::tool_bias_acceleration(&q, &qd, &mut a);
        let w: [$t; 6] = black_box([0.5; 6]);
        m::tool_jacobian_transpose_times(&q, &w, &mut g);
        black_box((&p, &r, &j, &a, &g));
        f64::from(tau[1]) + f64::from(y[1][3]) + f64::from(g[2]) + f64::from(out[5])
    }};
}

macro_rules! closed_form_matrices {
    ($module:path) => {{
        use $module as m;
        let q = black_box([0.1; m::DOF]);
        let qd = black_box([0.2; m::DOF]);
        let theta = black_box(m::THETA_NOMINAL);
        let mut h = [[0.0; m::DOF]; m::DOF];
        let mut c = [[0.0; m::DOF]; m::DOF];
        m::mass_matrix(&q, &theta, &mut h);
        m::coriolis_matrix(&q, &qd, &theta, &mut c);
        h[1][1] + c[1][2]
    }};
}

/// Every controller's `step` (and its constructor) on opaque inputs.
fn every_controller_step() -> f64 {
    use dynreg::puma560 as m;
    const N: usize = m::DOF;
    const P: usize = m::NUM_PARAMS;
    let measurement = black_box(Measurement {
        q: [0.1; N],
        qd: [0.2; N],
        qdd: Some([0.3; N]),
    });
    let desired = black_box(Desired {
        q: [0.0; N],
        qd: [0.0; N],
        qdd: [0.0; N],
    });
    let dt = black_box(0.005);
    let gains = black_box([20.0; N]);
    let mut sum = 0.0;
    let mut add = |r: Result<[f64; N], dynreg_runtime::ControlError>| {
        sum += r.map_or(1.0, |t| t[1]);
    };
    let pd = Pd::<f64, N, P> {
        kp: gains,
        kv: gains,
        gravity_theta: Some(m::THETA_NOMINAL),
        torque_limit: Some(gains),
    };
    add(pd.step::<Puma>(&measurement, &desired, dt));
    let ct = ComputedTorque::critically_damped(gains, black_box(m::THETA_NOMINAL));
    add(ct.step::<Puma>(&measurement, &desired, dt));
    let column = unit_point_mass::<f64, P>(black_box(50), black_box([0.0, 0.0, 0.1]));
    let basis = column.map_or([[0.0; 1]; P], |c| c.map(|x| [x]));
    let adaptation = Adaptation::new(m::THETA_NOMINAL, basis, [1.0], [0.5], [0.0], [10.0]);
    let selected = Adaptation::select(
        m::THETA_NOMINAL,
        black_box([50]),
        [1.0],
        [0.5],
        [0.0],
        [10.0],
    );
    if let (Ok(adaptation), Ok(selected)) = (adaptation, selected) {
        let mut msl = ModifiedSlotineLi {
            lambda: gains,
            k: gains,
            law: black_box(Law::Standard),
            adaptation,
            torque_limit: None,
        };
        add(msl.step::<Puma>(&measurement, &desired, dt));
        let mut sl = SlotineLi {
            lambda: gains,
            k: gains,
            adaptation: selected,
            torque_limit: Some(gains),
        };
        add(sl.step::<Puma>(&measurement, &desired, dt));
        if let Ok(mut craig) = Craig::new(gains, gains, black_box([5.0; N]), adaptation) {
            add(craig.step::<Puma>(&measurement, &desired, dt));
            add(craig.step::<Puma>(
                &black_box(Measurement {
                    qdd: None,
                    ..measurement
                }),
                &desired,
                dt,
            ));
        }
    }
    sum
}

/// f32 controllers share the generic code; one step on the f32 module
/// covers the f32 instantiation of the shared helpers.
fn f32_controller_step() -> f32 {
    use dynreg::puma560_f32 as m;
    let ct = ComputedTorque::critically_damped(black_box([20.0; m::DOF]), m::THETA_NOMINAL);
    let measurement = black_box(Measurement {
        q: [0.1; m::DOF],
        qd: [0.2; m::DOF],
        qdd: None,
    });
    let desired = black_box(Desired {
        q: [0.0; m::DOF],
        qd: [0.0; m::DOF],
        qdd: [0.0; m::DOF],
    });
    ct.step::<Puma32>(&measurement, &desired, black_box(0.005))
        .map_or(1.0, |t| t[1])
}

extern "C" fn check() -> ! {
    let sum = every_generated_function!(dynreg::puma560, f64)
        + every_generated_function!(dynreg::puma560_f32, f32)
        + every_generated_function!(dynreg::puma560_drive, f64)
        + every_generated_function!(dynreg::puma560_closed, f64)
        + closed_form_matrices!(dynreg::puma560_closed)
        + every_controller_step()
        + f64::from(f32_controller_step());
    rt::exit(i32::from(!sum.is_finite()))
}

//! A bare binary: `#![no_std]`, `#![no_main]`, its own panic handler and no
//! global allocator. It links the generated PUMA 560 code and the runtime;
//! if either pulled in `std` or `alloc`, this would not build (duplicate
//! `panic_impl` lang item, or no allocator).
#![no_std]
#![no_main]

use core::panic::PanicInfo;

use dynreg::puma560 as puma;
use dynreg_runtime::computed_torque::ComputedTorque;
use dynreg_runtime::{Desired, Measurement};

dynreg_runtime::impl_robot_model!(Puma, dynreg::puma560);

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {}
}

mod rt;

/// Evaluates the regressor and torque once and exits with a status derived
/// from the result, so nothing is optimised away.
extern "C" fn check() -> ! {
    let q = [0.1, -0.5, 0.3, 0.2, -0.4, 0.6];
    let qd = [0.2; puma::DOF];
    let qdd = [0.5; puma::DOF];
    let mut y = [[0.0; puma::NUM_PARAMS]; puma::DOF];
    puma::regressor(&q, &qd, &qdd, &mut y);
    let mut tau = [0.0; puma::DOF];
    puma::inverse_dynamics(&q, &qd, &qdd, &puma::THETA_NOMINAL, &mut tau);
    let controller = ComputedTorque::critically_damped([20.0; puma::DOF], puma::THETA_NOMINAL);
    let measurement = Measurement { q, qd, qdd: None };
    let desired = Desired {
        q: [0.0; puma::DOF],
        qd: [0.0; puma::DOF],
        qdd: [0.0; puma::DOF],
    };
    let command = controller.step::<Puma>(&measurement, &desired, 0.005);
    let ok = tau[1].is_finite() && y[1][10].is_finite() && command.is_ok_and(|t| t[1].is_finite());
    let status = i32::from(ok) ^ 1;
    rt::exit(status)
}

//! Generated dynamics of the shipped robot models, built from `models/` by
//! `build.rs` with `dynreg_codegen::Config`. Each module exposes `DOF`,
//! `NUM_PARAMS`, `JOINT_NAMES`, `PARAM_NAMES`, `THETA_NOMINAL`, `GRAVITY`,
//! `SPARSITY`, `DROPPED_COLUMNS`, `regressor`, `regressor_transpose_times`,
//! `slotine_li_regressor`, `inverse_dynamics` and `gravity` (the `_closed`
//! modules also `mass_matrix` and `coriolis_matrix`): unrolled,
//! allocation-free, branch-free straight-line code that only needs `core`
//! and `libm`.
#![no_std]

macro_rules! generated {
    ($($(#[$doc:meta])* $name:ident),* $(,)?) => {
        $(
            $(#[$doc])*
            pub mod $name {
                include!(concat!(env!("OUT_DIR"), "/", stringify!($name), ".rs"));
            }
        )*
    };
}

generated! {
    /// PUMA 560 (thesis Tables 2.1, 2.2), 10 parameters per body, f64.
    puma560,
    /// PUMA 560 in f32.
    puma560_f32,
    /// PUMA 560 with the thesis's 16 parameters per body.
    puma560_p16,
    /// PUMA 560 with rotor-inertia and friction columns.
    puma560_drive,
    /// The 2-DOF arm of the worked example (thesis §2.3.5).
    worked_example_2dof,
    /// The 2-DOF arm of the impedance simulation (thesis §3.7).
    impedance_2dof,
    /// The 4-DOF arm of case study 2.3.10.
    case_study_4dof,
    /// PUMA 560 joints 2, 3, 5 as a planar arm (Tables 3.1, 3.2).
    puma_planar_235,
    /// A 7-DOF arm with KUKA LBR iiwa-like geometry (benchmarks, tests).
    kuka_like_7dof,
    /// A 3-DOF arm with a mimic wrist and a mimic gripper finger (folded:
    /// 3 coordinates), with drive columns.
    gripper_mimic,
    /// PUMA 560, closed (Lagrangian) form, identically zero columns dropped.
    puma560_closed,
    /// Worked example, closed form.
    worked_example_2dof_closed,
    /// Impedance 2-DOF arm, closed form.
    impedance_2dof_closed,
    /// Case study 4-DOF arm, closed form.
    case_study_4dof_closed,
    /// PUMA joints 2, 3, 5, closed form.
    puma_planar_235_closed,
}

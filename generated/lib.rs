//! Generated dynamics of the shipped robot models, built from `models/` by
//! `build.rs` with `dynreg_codegen::Config`; the modules are listed once, in
//! `models/registry.rs`. Each module exposes `DOF`, `NUM_PARAMS`,
//! `JOINT_NAMES`, `PARAM_NAMES`, `THETA_NOMINAL`, `GRAVITY`, `SPARSITY`,
//! `DROPPED_COLUMNS`, `regressor`, `regressor_transpose_times`,
//! `slotine_li_regressor`, `inverse_dynamics` and `gravity` (the `_closed`
//! modules also `mass_matrix` and `coriolis_matrix`; chains and DH tables
//! also `TOOL_FRAME` and the `tool_*` task-space kinematics; the `_base`
//! modules `BASE_MAP` and `DROPPED_BASE_MAP`): unrolled,
//! allocation-free, branch-free straight-line code that only needs `core`
//! and `libm`. Each module's `checked` submodule has every function again
//! with its inputs and outputs checked for NaN and infinities
//! (`NonFinite`).
#![no_std]

macro_rules! registry {
    ($($(#[$doc:meta])* $module:ident: $file:literal, $params:ident, $scalar:ident, $form:ident, drive = $drive:literal, columns = $columns:ident;)*) => {
        $(
            $(#[$doc])*
            #[doc = concat!("\n\nGenerated from `models/", $file, "`.")]
            pub mod $module {
                include!(concat!(env!("OUT_DIR"), "/", stringify!($module), ".rs"));
            }
        )*
    };
}

include!("../models/registry.rs");

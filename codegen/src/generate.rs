//! What to generate for one model ([`GenerateOptions`]) and the entry
//! point [`module_source`]. The generator is split along its seams:
//! [`crate::symbolic`] builds the expression graphs, [`crate::columns`]
//! selects the regressor columns, [`crate::emit_module`] turns the table of
//! generated functions into Rust, [`crate::stats`] counts what it emitted.

pub use crate::columns::{Columns, DroppedColumn, select_columns};
pub use crate::emit_module::module_source;
pub use crate::frame_slide::SlideFrames;
pub use crate::inputs::{position_velocity_inputs, state_inputs, theta_inputs};
pub use crate::stats::{FunctionStats, Stats};
pub use crate::symbolic::{
    Symbolic, build_symbolic, estimated_operations, symbolic_inverse_dynamics, symbolic_regressor,
};

use crate::emit::ScalarType;
use crate::params::ParamKind;

/// What to generate for one model.
#[derive(Clone, Copy, Debug)]
pub struct GenerateOptions {
    /// The scalar type of the generated code.
    pub scalar: ScalarType,
    /// Parameters per body: 10 or the thesis's 16 [2.52].
    pub params: ParamKind,
    /// Rotor inertia and friction columns `[I_m, F_v, F_c]` per joint.
    pub drive: bool,
    /// Statements per emitted function before it is split into parts.
    pub max_statements_per_fn: usize,
    /// Past this many operations in total, generation stops with an error.
    pub size_budget: usize,
    /// Recursive (Algorithm 2.1) or closed (Lagrangian) form.
    pub form: Form,
    /// Which columns to keep; `None`: all for the recursive form, the
    /// nonzero ones for the closed form.
    pub columns: Option<Columns>,
    /// When the closed form exceeds the size budget, emit the recursive
    /// form (with a note in the header) instead of failing.
    pub fallback: bool,
    /// When the functions that take θ may compute in body frames slid along
    /// the joint axes ([`crate::frame_slide`]).
    pub slide_frames: SlideFrames,
}

/// The formulation of the emitted regressor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Form {
    /// Algorithm 2.1, O(n) per column block [2.87]–[2.106].
    #[default]
    Recursive,
    /// The Lagrangian route with Appendix A extraction [2.30]–[2.69];
    /// its `mass_matrix` is `∂²T/∂q̇²`, and it also emits `coriolis_matrix`.
    Closed,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            scalar: ScalarType::F64,
            params: ParamKind::Ten,
            drive: false,
            max_statements_per_fn: 2000,
            size_budget: 500_000,
            form: Form::Recursive,
            columns: None,
            fallback: false,
            slide_frames: SlideFrames::WhenItPays,
        }
    }
}

/// Generation failure.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GenerateError(pub String);

impl std::fmt::Display for GenerateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for GenerateError {}

//! dynreg's code generator and everything it stands on: validated robot
//! models read from URDF or Denavit–Hartenberg tables, generic (run-time)
//! dynamics and regressors used as the oracle, and the symbolic generator
//! that emits unrolled, allocation-free Rust.

#![warn(missing_docs)]

pub mod axisymmetric;
pub mod base_parameters;
pub mod columns;
pub mod compound_angles;
pub mod config;
pub mod consistent_least_squares;
pub mod dh;
pub mod dynamics;
pub mod emit;
pub mod emit_c;
pub mod emit_checked;
pub mod emit_module;
pub mod error;
pub mod excitation;
pub mod expr;
pub mod factoring;
pub mod frame_slide;
pub mod generate;
pub mod identification;
pub mod identities;
pub mod inputs;
pub mod kinematics;
pub mod load;
pub mod lock;
pub mod mimic;
pub mod model;
pub mod params;
pub mod physical_identification;
pub mod regressor_closed_form;
pub mod regressor_recursive;
pub mod regressor_slotine_li;
pub mod regrouping;
pub mod rnea;
pub mod sanitize;
pub mod scalar;
pub mod spatial;
pub mod standalone;
pub mod stats;
pub mod symbolic;
pub mod urdf;
pub mod urdf_check;

pub use config::{Config, Lang};
pub use emit::ScalarType;
pub use error::ModelError;
pub use generate::{Columns, Form};
pub use load::{LoadOptions, MimicMode, load_model};
pub use model::Model;
pub use params::ParamKind;

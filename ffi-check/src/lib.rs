//! The generated C of every shipped module, compiled warning-free by
//! `build.rs` (`-std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror`)
//! and linked here, with [`ENTRIES`]: every C function beside the generated
//! Rust function of the same module and name, both callable on `f64` data
//! (the `f32` modules convert at the boundary). `tests/` compares them.

/// One generated function in C and in Rust.
pub struct Entry {
    /// The module (registry name, C prefix).
    pub module: &'static str,
    /// The function name (without the prefix).
    pub function: &'static str,
    /// Lengths of the input arrays, in parameter order.
    pub inputs: &'static [usize],
    /// Lengths of the output arrays (matrices row-major).
    pub outputs: &'static [usize],
    /// Calls the C function.
    pub c: fn(&[Vec<f64>], &mut [Vec<f64>]),
    /// Calls the Rust function.
    pub rust: fn(&[Vec<f64>], &mut [Vec<f64>]),
}

/// What a `_checked` function (C) or a `checked` one (Rust) reported.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Finding {
    /// A non-finite input: its name and the entry.
    Input(String, usize),
    /// A non-finite output of finite inputs: its name and the entry.
    Output(String, usize),
}

/// One generated `_checked` function in C and its `checked` counterpart in
/// Rust, on `f64` data as [`Entry`], each returning its finding.
pub struct CheckedEntry {
    /// The module (registry name, C prefix).
    pub module: &'static str,
    /// The function name (without the prefix and the suffix).
    pub function: &'static str,
    /// Lengths of the input arrays, in parameter order.
    pub inputs: &'static [usize],
    /// Lengths of the output arrays (matrices row-major).
    pub outputs: &'static [usize],
    /// Calls the C function.
    pub c: CheckedCall,
    /// Calls the Rust function.
    pub rust: CheckedCall,
}

/// A checked function on `f64` inputs and outputs.
pub type CheckedCall = fn(&[Vec<f64>], &mut [Vec<f64>]) -> Option<Finding>;

/// Every module's `<module>_non_finite`: the same layout in each header.
#[repr(C)]
pub struct NonFiniteC {
    kind: std::ffi::c_uint,
    argument: *const std::ffi::c_char,
    index: std::ffi::c_int,
}

/// The C finding in the Rust module's terms: each language names its own
/// parameters, and C's joint trigonometry is `sin_q`, `cos_q` where Rust's
/// is `sin`, `cos`.
fn c_finding(found: NonFiniteC) -> Option<Finding> {
    let argument = c_text(found.argument).unwrap_or_default();
    let argument = match argument.as_str() {
        "sin_q" => "sin".to_string(),
        "cos_q" => "cos".to_string(),
        _ => argument,
    };
    let index = usize::try_from(found.index).expect("a nonnegative index");
    match found.kind {
        0 => None,
        1 => Some(Finding::Input(argument, index)),
        2 => Some(Finding::Output(argument, index)),
        other => panic!("a finding of kind {other}"),
    }
}

/// `f32` or `f64`, converted from and to `f64` at the boundary.
pub trait Scalar: Copy + Into<f64> {
    /// The nearest value of this type.
    fn from_f64(x: f64) -> Self;
}

impl Scalar for f64 {
    fn from_f64(x: f64) -> Self {
        x
    }
}

impl Scalar for f32 {
    fn from_f64(x: f64) -> Self {
        x as f32
    }
}

fn narrow<T: Scalar>(inputs: &[Vec<f64>]) -> Vec<Vec<T>> {
    inputs
        .iter()
        .map(|v| v.iter().map(|&x| T::from_f64(x)).collect())
        .collect()
}

fn zeros<T: Scalar>(outputs: &[Vec<f64>]) -> Vec<Vec<T>> {
    outputs
        .iter()
        .map(|v| vec![T::from_f64(0.0); v.len()])
        .collect()
}

fn widen<T: Scalar>(values: &[Vec<T>], outputs: &mut [Vec<f64>]) {
    for (out, v) in outputs.iter_mut().zip(values) {
        *out = v.iter().map(|&x| x.into()).collect();
    }
}

fn wide<T: Scalar>(x: T) -> f64 {
    x.into()
}

fn array<T: Scalar, const N: usize>(v: &[f64]) -> [T; N] {
    std::array::from_fn(|k| T::from_f64(v[k]))
}

include!(concat!(env!("OUT_DIR"), "/ffi_table.rs"));

unsafe extern "C" {
    fn dynreg_hostile_model_name() -> *const std::ffi::c_char;
    fn dynreg_hostile_joint_name(i: u32) -> *const std::ffi::c_char;
    fn dynreg_hostile_param_name(i: u32) -> *const std::ffi::c_char;
    fn dynreg_readme_example(
        q: *const f64,
        qd: *const f64,
        qdd_ref: *const f64,
        tau: *mut f64,
        g: *mut f64,
    );
}

/// The README's C example on the PUMA 560 (`build.rs`): `(τ, g)` at the
/// nominal parameters.
pub fn readme_example(q: &[f64; 6], qd: &[f64; 6], qdd_ref: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
    let (mut tau, mut g) = ([0.0; 6], [0.0; 6]);
    // SAFETY: every array has the PUMA560_DOF = 6 entries the C reads or writes.
    unsafe {
        dynreg_readme_example(
            q.as_ptr(),
            qd.as_ptr(),
            qdd_ref.as_ptr(),
            tau.as_mut_ptr(),
            g.as_mut_ptr(),
        );
    }
    (tau, g)
}

fn c_text(p: *const std::ffi::c_char) -> Option<String> {
    if p.is_null() {
        return None;
    }
    // SAFETY: the pointers come from string literals in the generated C.
    let text = unsafe { std::ffi::CStr::from_ptr(p) };
    Some(String::from_utf8_lossy(text.to_bytes()).into_owned())
}

/// The hostile model's name as its generated C spells it.
pub fn hostile_model_name() -> String {
    // SAFETY: a function of the C compiled by build.rs, no arguments.
    c_text(unsafe { dynreg_hostile_model_name() }).unwrap_or_default()
}

/// The hostile model's joint names as its generated C spells them.
pub fn hostile_joint_names() -> Vec<String> {
    // SAFETY: out-of-range indices return a null pointer.
    (0..)
        .map_while(|i| c_text(unsafe { dynreg_hostile_joint_name(i) }))
        .collect()
}

/// The hostile model's parameter names as its generated C spells them.
pub fn hostile_param_names() -> Vec<String> {
    // SAFETY: out-of-range indices return a null pointer.
    (0..)
        .map_while(|i| c_text(unsafe { dynreg_hostile_param_name(i) }))
        .collect()
}

//! The `checked` functions of a generated Rust module: every table entry of
//! [`crate::emit_module`] again, in its plain and its `_with_trig` form,
//! and `joint_trig`, its inputs checked for NaN and infinities before the
//! call and its outputs after it (finite inputs can still overflow), a
//! finding reported as `NonFinite` with the argument's name and the entry's
//! index. The plain functions stay branch-free for callers
//! that check once per control step, as the runtime's controllers do; a
//! caller of the generated code alone gets the report instead of a torque
//! that is silently NaN.

use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

use crate::emit::ScalarType;
use crate::emit_module::{GeneratedFunction, OutputArray, forwarding};

/// `NonFinite` and the module `checked` with one function per entry of
/// `table`.
pub(crate) fn checked_functions(
    table: &[GeneratedFunction<'_>],
    scalar: ScalarType,
) -> TokenStream {
    let t = scalar.ident();
    let functions = table.iter().map(|f| checked_function(f, &t));
    let joint_trig = checked_joint_trig(&t);
    quote! {
        /// A NaN or an infinity that a function of [`checked`] found.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum NonFinite {
            /// In this input, at this entry (row-major in a matrix): nothing was written.
            Input { argument: &'static str, index: usize },
            /// In this output although the inputs were finite (an overflow): the outputs were
            /// written and are not to be used.
            Output { argument: &'static str, index: usize },
        }

        /// The functions of this module with their inputs checked for NaN and infinities
        /// before the call and their outputs after it. The first non-finite entry found is
        /// returned as [`NonFinite`]; a non-finite input leaves the outputs untouched. The
        /// plain functions do not check: NaN in, NaN out.
        #[allow(clippy::too_many_arguments)]
        pub mod checked {
            use super::*;

            /// One branch-free pass over `values` (which the compiler vectorises), the
            /// position only after a finding.
            fn first_non_finite(values: &[#t]) -> Option<usize> {
                match values.iter().fold(true, |all, x| all & x.is_finite()) {
                    true => None,
                    false => values.iter().position(|x| !x.is_finite()),
                }
            }

            fn input(argument: &'static str, values: &[#t]) -> Result<(), NonFinite> {
                match first_non_finite(values) {
                    Some(index) => Err(NonFinite::Input { argument, index }),
                    None => Ok(()),
                }
            }

            fn output(argument: &'static str, values: &[#t]) -> Result<(), NonFinite> {
                match first_non_finite(values) {
                    Some(index) => Err(NonFinite::Output { argument, index }),
                    None => Ok(()),
                }
            }

            #joint_trig
            #(#functions)*
        }
    }
}

/// `checked::name` and `checked::name_with_trig`: the inputs (and the
/// given sines and cosines) checked, the plain function, the outputs
/// checked.
fn checked_function(f: &GeneratedFunction<'_>, t: &Ident) -> TokenStream {
    let (params, args) = forwarding(f, t);
    let inputs: Vec<TokenStream> = f.inputs.iter().map(|i| input_check(i.name())).collect();
    let outputs: Vec<TokenStream> = f.outputs.iter().map(output_check).collect();
    let plain = wrapper(f.name, params.clone(), args.clone(), &inputs, &outputs);
    let with_trig = format!("{}_with_trig", f.name);
    let trig_inputs = [input_check("sin"), input_check("cos")];
    let trig = wrapper(
        &with_trig,
        quote!(sin: &[#t; DOF], cos: &[#t; DOF], #params),
        quote!(sin, cos, #args),
        &[&trig_inputs[..], &inputs].concat(),
        &outputs,
    );
    quote!(#plain #trig)
}

/// `checked::joint_trig`: `q` checked, the sines and cosines after (never
/// non-finite for a finite `q`, checked as every output is).
fn checked_joint_trig(t: &Ident) -> TokenStream {
    let outputs = [quote!(output("sin", sin)?;), quote!(output("cos", cos)?;)];
    wrapper(
        "joint_trig",
        quote!(q: &[#t; DOF], sin: &mut [#t; DOF], cos: &mut [#t; DOF]),
        quote!(q, sin, cos),
        &[input_check("q")],
        &outputs,
    )
}

fn input_check(argument: &str) -> TokenStream {
    let value = format_ident!("{argument}");
    quote!(input(#argument, #value)?;)
}

fn output_check(o: &OutputArray<'_>) -> TokenStream {
    let (argument, value) = (o.name(), format_ident!("{}", o.name()));
    match o {
        OutputArray::Vector { .. } => quote!(output(#argument, #value)?;),
        OutputArray::Matrix { .. } => quote!(output(#argument, #value.as_flattened())?;),
    }
}

/// `pub fn name(params) -> Result<(), NonFinite>` around `super::name(args)`.
fn wrapper(
    name: &str,
    params: TokenStream,
    args: TokenStream,
    inputs: &[TokenStream],
    outputs: &[TokenStream],
) -> TokenStream {
    let doc = format!(" [`super::{name}`], its inputs and outputs checked.");
    let name = format_ident!("{name}");
    quote! {
        #[doc = #doc]
        pub fn #name(#params) -> Result<(), NonFinite> {
            #(#inputs)*
            super::#name(#args);
            #(#outputs)*
            Ok(())
        }
    }
}

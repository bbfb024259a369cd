//! Symbolic Algorithm 2.1 over the expression graph, and the generated
//! module of one model: constants, `regressor`, `inverse_dynamics`,
//! `gravity` and the sparsity pattern.

use std::fmt::Write as _;

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::Model;
use crate::emit::{self, EmitOptions, FunctionSpec, Output, ScalarType};
use crate::expr::{Graph, Id, Input, OpCounts, Sym};
use crate::params::{ParamKind, ParamLayout};
use crate::regressor_recursive as rr;
use crate::scalar::Real;

/// What to generate for one model.
#[derive(Clone, Copy, Debug)]
pub struct GenerateOptions {
    pub scalar: ScalarType,
    pub params: ParamKind,
    /// Rotor inertia and friction columns `[I_m, F_v, F_c]` per joint.
    pub drive: bool,
    pub max_statements_per_fn: usize,
    /// Past this many operations in total, generation stops with an error.
    pub size_budget: usize,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            scalar: ScalarType::F64,
            params: ParamKind::Ten,
            drive: false,
            max_statements_per_fn: 4000,
            size_budget: 2_000_000,
        }
    }
}

/// Sizes and operation counts of a generated module.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub dof: usize,
    pub num_params: usize,
    /// Structurally nonzero entries of `Y`.
    pub nonzeros: usize,
    pub regressor: OpCounts,
    pub inverse_dynamics: OpCounts,
    pub gravity: OpCounts,
    pub bytes: usize,
    pub lines: usize,
}

impl Stats {
    pub fn summary(&self) -> String {
        let f = |c: &OpCounts| {
            format!(
                "{} adds, {} muls, {} negs, {} trig{}",
                c.adds,
                c.muls,
                c.negs,
                c.trig,
                if c.signs > 0 {
                    format!(", {} sign", c.signs)
                } else {
                    String::new()
                }
            )
        };
        format!(
            "DOF {}, {} parameters, {} of {} regressor entries structurally nonzero\n\
             regressor:        {}\ninverse_dynamics: {}\ngravity:          {}\n\
             generated source: {} lines, {} bytes",
            self.dof,
            self.num_params,
            self.nonzeros,
            self.dof * self.num_params,
            f(&self.regressor),
            f(&self.inverse_dynamics),
            f(&self.gravity),
            self.lines,
            self.bytes
        )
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

/// The symbolic regressor: graph and the id of every entry (row-major).
pub fn symbolic_regressor(model: &Model, layout: ParamLayout) -> (Graph, Vec<Vec<Id>>) {
    let n = model.dof();
    Graph::build(|| {
        let q = Sym::inputs(Input::Q, n);
        let qd = Sym::inputs(Input::Qd, n);
        let qdd = Sym::inputs(Input::Qdd, n);
        let y = rr::regressor_projected(model, layout, &q, &qd, &qdd);
        (0..n)
            .map(|i| (0..y.ncols()).map(|k| y[(i, k)].0).collect())
            .collect()
    })
}

/// The symbolic `τ = Y θ` without forming `Y`; `at_rest` gives `g(q)`.
pub fn symbolic_inverse_dynamics(
    model: &Model,
    layout: ParamLayout,
    at_rest: bool,
) -> (Graph, Vec<Id>) {
    let n = model.dof();
    Graph::build(|| {
        let q = Sym::inputs(Input::Q, n);
        let (qd, qdd) = if at_rest {
            (vec![Sym::constant(0.0); n], vec![Sym::constant(0.0); n])
        } else {
            (Sym::inputs(Input::Qd, n), Sym::inputs(Input::Qdd, n))
        };
        let theta = Sym::inputs(Input::Theta, layout.count(model));
        rr::inverse_dynamics(model, layout, &q, &qd, &qdd, &theta)
            .into_iter()
            .map(|s| s.0)
            .collect()
    })
}

fn lit_usize(x: usize) -> Literal {
    Literal::usize_unsuffixed(x)
}

/// The generated module's source text (items only, no inner attributes, so
/// it can be `include!`d into a `mod` or become a crate root).
pub fn module_source(
    model: &Model,
    options: &GenerateOptions,
) -> Result<(String, Stats), GenerateError> {
    let layout = ParamLayout::new(options.params, options.drive);
    let n = model.dof();
    let p = layout.count(model);
    let scalar = options.scalar;
    let t = scalar.ident();

    let (y_graph, y_ids) = symbolic_regressor(model, layout);
    let (id_graph, tau_ids) = symbolic_inverse_dynamics(model, layout, false);
    let (g_graph, g_ids) = symbolic_inverse_dynamics(model, layout, true);
    let y_roots: Vec<Id> = y_ids.iter().flatten().copied().collect();
    let mut stats = Stats {
        dof: n,
        num_params: p,
        nonzeros: y_roots
            .iter()
            .filter(|&&id| y_graph.constant(id) != Some(0.0))
            .count(),
        regressor: y_graph.op_counts(&y_roots),
        inverse_dynamics: id_graph.op_counts(&tau_ids),
        gravity: g_graph.op_counts(&g_ids),
        ..Stats::default()
    };
    let total = stats.regressor.total() + stats.inverse_dynamics.total() + stats.gravity.total();
    if total > options.size_budget {
        return Err(GenerateError(format!(
            "model '{}' ({n} DOF) needs {total} operations, over the size budget of {}: \
             lock joints to reduce it, or raise the budget (Config::size_budget, --size-budget)",
            model.name, options.size_budget
        )));
    }

    let emit_options = EmitOptions {
        scalar,
        max_statements_per_fn: options.max_statements_per_fn,
    };
    let arr = |len: TokenStream| quote!(&[#t; #len]);
    let state_types = [arr(quote!(DOF)), arr(quote!(DOF)), arr(quote!(DOF))];

    // Every entry is written: the structural zeros as literal zeros (no
    // memset of the whole array first).
    let y_outputs: Vec<Output> = y_ids
        .iter()
        .enumerate()
        .flat_map(|(i, row)| {
            row.iter().enumerate().map(move |(k, &id)| {
                let (i, k) = (lit_usize(i), lit_usize(k));
                Output {
                    target: quote!(y[#i][#k]),
                    value: id,
                }
            })
        })
        .collect();
    let regressor_fn = emit::function(
        &y_graph,
        &FunctionSpec {
            name: "regressor",
            doc: format!(
                " The regressor `Y(q, q̇, q̈)` (thesis Algorithm 2.1): `τ = Y θ` for any θ in the\n \
                 layout of [`PARAM_NAMES`]. Every entry of `y` is written (structural zeros\n \
                 included).\n\n Operation count: {} adds, {} muls, {} negs, {} trig.",
                stats.regressor.adds,
                stats.regressor.muls,
                stats.regressor.negs,
                stats.regressor.trig
            ),
            params: quote!(q: &[#t; DOF], qd: &[#t; DOF], qdd: &[#t; DOF], y: &mut [[#t; NUM_PARAMS]; DOF]),
            inputs: &[Input::Q, Input::Qd, Input::Qdd],
            input_types: &state_types,
            prelude: quote!(),
            outputs: y_outputs,
        },
        &emit_options,
    );
    let tau_outputs = |ids: &[Id], name: &str| -> Vec<Output> {
        let target = proc_macro2::Ident::new(name, proc_macro2::Span::call_site());
        ids.iter()
            .enumerate()
            .map(|(i, &id)| {
                let i = lit_usize(i);
                Output {
                    target: quote!(#target[#i]),
                    value: id,
                }
            })
            .collect()
    };
    let id_types = [
        arr(quote!(DOF)),
        arr(quote!(DOF)),
        arr(quote!(DOF)),
        arr(quote!(NUM_PARAMS)),
    ];
    let inverse_fn = emit::function(
        &id_graph,
        &FunctionSpec {
            name: "inverse_dynamics",
            doc: format!(
                " Inverse dynamics `τ = Y(q, q̇, q̈) θ`, computed without forming `Y` (one\n \
                 inward pass of body wrenches).\n\n Operation count: {} adds, {} muls, {} negs, {} trig.",
                stats.inverse_dynamics.adds,
                stats.inverse_dynamics.muls,
                stats.inverse_dynamics.negs,
                stats.inverse_dynamics.trig
            ),
            params: quote!(q: &[#t; DOF], qd: &[#t; DOF], qdd: &[#t; DOF], theta: &[#t; NUM_PARAMS], tau: &mut [#t; DOF]),
            inputs: &[Input::Q, Input::Qd, Input::Qdd, Input::Theta],
            input_types: &id_types,
            prelude: quote!(),
            outputs: tau_outputs(&tau_ids, "tau"),
        },
        &emit_options,
    );
    let g_types = [arr(quote!(DOF)), arr(quote!(NUM_PARAMS))];
    let gravity_fn = emit::function(
        &g_graph,
        &FunctionSpec {
            name: "gravity",
            doc: format!(
                " Gravity torque `g(q) = Y(q, 0, 0) θ`.\n\n Operation count: {} adds, {} muls, {} negs, {} trig.",
                stats.gravity.adds, stats.gravity.muls, stats.gravity.negs, stats.gravity.trig
            ),
            params: quote!(q: &[#t; DOF], theta: &[#t; NUM_PARAMS], g: &mut [#t; DOF]),
            inputs: &[Input::Q, Input::Theta],
            input_types: &g_types,
            prelude: quote!(),
            outputs: tau_outputs(&g_ids, "g"),
        },
        &emit_options,
    );

    let joint_names = model.joint_names();
    let param_names = layout.names(model);
    let theta: Vec<TokenStream> = layout
        .nominal(model)
        .iter()
        .map(|&x| scalar.literal(x))
        .collect();
    let gravity: Vec<TokenStream> = model.gravity.iter().map(|&x| scalar.literal(x)).collect();
    let sparsity: Vec<TokenStream> = y_ids
        .iter()
        .map(|row| {
            let flags = row.iter().map(|&id| y_graph.constant(id) != Some(0.0));
            quote!([#(#flags),*])
        })
        .collect();
    let (dof, num_params) = (lit_usize(n), lit_usize(p));
    let model_name = &model.name;
    let hash = &model.content_hash;
    let version = env!("CARGO_PKG_VERSION");
    let kind_doc = match options.params {
        ParamKind::Ten => {
            " Ten per body: `[m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, inertia about the body-frame origin (tensor entries)."
        }
        ParamKind::Sixteen => {
            " Sixteen per body (thesis [2.52]): `[m, m·p, m·pa·pb, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`, inertia about the COM with positive products."
        }
    };
    let sign_helper = stats.regressor.signs > 0 || stats.inverse_dynamics.signs > 0;
    let sign_fn = sign_helper.then(|| {
        let one = scalar.literal(1.0);
        let zero = scalar.literal(0.0);
        quote! {
            /// `sign(x)` with `sign(0) = 0` (and 0 for NaN), branch-free.
            #[inline(always)]
            fn sign(x: #t) -> #t {
                ((x > #zero) as i8 - (x < #zero) as i8) as #t * #one
            }
        }
    });
    let items = quote! {
        /// Name of the model this code was generated from.
        pub const MODEL_NAME: &str = #model_name;
        /// Content hash of the model source and load options.
        pub const MODEL_HASH: &str = #hash;
        /// Version of dynreg-codegen that generated this code.
        pub const GENERATOR_VERSION: &str = #version;
        /// The scalar type of this module.
        pub type Scalar = #t;
        /// Number of moving joints (rows of the regressor).
        pub const DOF: usize = #dof;
        /// Number of parameters (columns of the regressor).
        #[doc = #kind_doc]
        pub const NUM_PARAMS: usize = #num_params;
        /// Joint names in row order.
        pub const JOINT_NAMES: [&str; DOF] = [#(#joint_names),*];
        /// Parameter names in column order, `body.parameter`.
        pub const PARAM_NAMES: [&str; NUM_PARAMS] = [#(#param_names),*];
        /// The model's nominal parameters.
        pub const THETA_NOMINAL: [#t; NUM_PARAMS] = [#(#theta),*];
        /// Gravity in the base frame the code was generated for (m/s²).
        pub const GRAVITY: [#t; 3] = [#(#gravity),*];
        /// `SPARSITY[i][k]`: whether `Y[i][k]` is structurally nonzero.
        pub const SPARSITY: [[bool; NUM_PARAMS]; DOF] = [#(#sparsity),*];
        #regressor_fn
        #inverse_fn
        #gravity_fn
        #sign_fn
    };
    let file: syn::File = syn::parse2(items)
        .map_err(|e| GenerateError(format!("internal error: emitted code does not parse: {e}")))?;
    let body = prettyplease::unparse(&file);
    let mut text = String::new();
    let _ = writeln!(
        text,
        "// @generated by dynreg-codegen {version}: do not edit."
    );
    let _ = writeln!(
        text,
        "// Model '{}' (content hash {}), {} DOF, {} scalars.",
        model.name,
        hash,
        n,
        if scalar == ScalarType::F64 {
            "f64"
        } else {
            "f32"
        }
    );
    for line in stats
        .summary()
        .lines()
        .filter(|l| !l.starts_with("generated source"))
    {
        let _ = writeln!(text, "// {line}");
    }
    text.push('\n');
    text.push_str(&body);
    stats.bytes = text.len();
    stats.lines = text.lines().count();
    Ok((text, stats))
}

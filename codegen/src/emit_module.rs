//! The generated module of one model, table-driven in the manner of
//! `prost-build`'s code generator: `function_table` lists every generated
//! function as one `GeneratedFunction` (name, doc, input arrays, graph,
//! output array); parameters, types, operation counts, statistics and the
//! emitted code all follow from the entry. Adding a generated function is
//! one entry here plus its algorithm in [`crate::symbolic`].

use std::fmt::Write as _;

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use crate::Model;
use crate::columns::{BaseMap, ColumnSet, Columns, column_set};
use crate::emit::{self, EmitOptions, FunctionSpec, Output, ScalarType, StatementOrder};
use crate::expr::{Graph, Id, Input, OpCounts};
use crate::generate::{Form, GenerateError, GenerateOptions};
use crate::params::{ParamKind, ParamLayout};
use crate::stats::{FunctionStats, Stats};
use crate::symbolic::{self, Symbolic, ThetaEntry, ThetaForm, ToolSymbolic};

/// The length of a generated array: `DOF`, `NUM_PARAMS` or a number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Len {
    Dof,
    Params,
    /// `NNZ`, the structurally nonzero entries of `Y`.
    Nonzeros,
    Fixed(usize),
}

impl Len {
    pub(crate) fn of(input: Input) -> Len {
        match input {
            Input::Theta => Len::Params,
            Input::W => Len::Fixed(6),
            _ => Len::Dof,
        }
    }

    fn tokens(self) -> TokenStream {
        match self {
            Len::Dof => quote!(DOF),
            Len::Params => quote!(NUM_PARAMS),
            Len::Nonzeros => quote!(NNZ),
            Len::Fixed(n) => {
                let n = Literal::usize_unsuffixed(n);
                quote!(#n)
            }
        }
    }
}

/// The array a generated function writes, every entry of it.
pub(crate) enum OutputArray<'g> {
    /// `name: &mut [T; len]`.
    Vector {
        name: &'static str,
        len: Len,
        values: &'g [Id],
    },
    /// `name: &mut [[T; cols]; rows]`, row-major values.
    Matrix {
        name: &'static str,
        rows: Len,
        cols: Len,
        values: &'g [Vec<Id>],
    },
}

impl OutputArray<'_> {
    pub(crate) fn roots(&self) -> Vec<Id> {
        match self {
            OutputArray::Vector { values, .. } => values.to_vec(),
            OutputArray::Matrix { values, .. } => values.iter().flatten().copied().collect(),
        }
    }

    fn parameter(&self, t: &Ident) -> TokenStream {
        match self {
            OutputArray::Vector { name, len, .. } => {
                let (name, len) = (format_ident!("{name}"), len.tokens());
                quote!(#name: &mut [#t; #len])
            }
            OutputArray::Matrix {
                name, rows, cols, ..
            } => {
                let (name, rows, cols) = (format_ident!("{name}"), rows.tokens(), cols.tokens());
                quote!(#name: &mut [[#t; #cols]; #rows])
            }
        }
    }

    pub(crate) fn name(&self) -> &'static str {
        match self {
            OutputArray::Vector { name, .. } | OutputArray::Matrix { name, .. } => name,
        }
    }

    /// The next values of `roots` (in the order of [`Self::roots`]) in
    /// this array's shape, as rows (one row for a vector).
    fn regrouped(&self, roots: &mut impl Iterator<Item = Id>) -> Vec<Vec<Id>> {
        let mut take = |n: usize| roots.by_ref().take(n).collect::<Vec<Id>>();
        match self {
            OutputArray::Vector { values, .. } => vec![take(values.len())],
            OutputArray::Matrix { values, .. } => {
                values.iter().map(|row| take(row.len())).collect()
            }
        }
    }

    /// This array with `rows` (from [`Self::regrouped`]) as its values.
    fn with_values<'h>(&self, rows: &'h [Vec<Id>]) -> OutputArray<'h> {
        match *self {
            OutputArray::Vector { name, len, .. } => OutputArray::Vector {
                name,
                len,
                values: &rows[0],
            },
            OutputArray::Matrix {
                name,
                rows: r,
                cols,
                ..
            } => OutputArray::Matrix {
                name,
                rows: r,
                cols,
                values: rows,
            },
        }
    }

    /// One assignment per entry (structural zeros as literal zeros).
    fn outputs(&self) -> Vec<Output> {
        let index = Literal::usize_unsuffixed;
        match self {
            OutputArray::Vector { name, values, .. } => {
                let target = format_ident!("{name}");
                values
                    .iter()
                    .enumerate()
                    .map(|(i, &value)| {
                        let i = index(i);
                        Output {
                            target: quote!(#target[#i]),
                            value,
                        }
                    })
                    .collect()
            }
            OutputArray::Matrix { name, values, .. } => {
                let target = format_ident!("{name}");
                let cells = values.iter().enumerate().flat_map(|(i, row)| {
                    row.iter().enumerate().map(move |(k, &value)| (i, k, value))
                });
                cells
                    .map(|(i, k, value)| {
                        let (i, k) = (index(i), index(k));
                        Output {
                            target: quote!(#target[#i][#k]),
                            value,
                        }
                    })
                    .collect()
            }
        }
    }
}

/// One generated function: everything emission needs.
pub(crate) struct GeneratedFunction<'g> {
    pub(crate) name: &'static str,
    /// What it computes; the operation count is appended.
    pub(crate) doc: String,
    /// Its input arrays, in parameter order (the outputs come last).
    pub(crate) inputs: &'static [Input],
    pub(crate) graph: &'g Graph,
    pub(crate) outputs: Vec<OutputArray<'g>>,
}

impl GeneratedFunction<'_> {
    pub(crate) fn roots(&self) -> Vec<Id> {
        self.outputs.iter().flat_map(OutputArray::roots).collect()
    }
}

/// The structurally nonzero entries of `Y`, row-major, and where they are.
pub(crate) struct Compact {
    values: Vec<Id>,
    pub(crate) index: Vec<(usize, usize)>,
}

impl Compact {
    fn of(sym: &Symbolic) -> Compact {
        let mut compact = Compact {
            values: Vec::new(),
            index: Vec::new(),
        };
        for (i, row) in sym.y.iter().enumerate() {
            for (k, &id) in row.iter().enumerate() {
                if sym.graph.constant(id) != Some(0.0) {
                    compact.values.push(id);
                    compact.index.push((i, k));
                }
            }
        }
        compact
    }
}

/// The Slotine–Li regressor's graph, built apart from the others.
struct SlotineLi {
    graph: Graph,
    roots: symbolic::SlotineLiRoots,
}

/// Every generated function of a module, in emission order.
fn function_table<'g>(
    sym: &'g Symbolic,
    compact: &'g Compact,
    slotine_li: &'g SlotineLi,
    tool: Option<&'g ToolSymbolic>,
    form: Form,
) -> Vec<GeneratedFunction<'g>> {
    let mut table = regressor_functions(sym, form);
    table.extend(slotine_li_functions(slotine_li));
    table.extend(dynamics_functions(sym, form));
    table.extend(compact_and_fused_functions(sym, compact));
    if let Some(tool) = tool {
        table.extend(tool_functions(tool));
    }
    table
}

/// `doc`, and when θ enters regrouped or slid, a paragraph saying so (the
/// sums of θ at the top of the function are the regrouped parameters).
fn with_regrouped(doc: &str, entry: ThetaEntry) -> String {
    let regrouped = "θ enters regrouped by the exact base-parameter rules (`θ' = K θ`: each body's\n \
                     mass, first moment along its joint axis and one inertia entry moved to its parent;\n \
                     the same result for every θ, from fewer operations).";
    let slid = "θ enters re-expressed in body frames slid along their joint axes where that removes\n \
                offsets (a revolute joint's torque is the same about every point of its axis; each\n \
                slid body's parameters about its new origin, `T θ`), then regrouped there by the\n \
                exact base-parameter rules: the same result for every θ, from fewer operations.";
    let unturned = "Bodies symmetric about their joint axes in that θ (first moment on the axis,\n \
                    inertia `α 1 + β a aᵀ`) form their wrenches before their joints' rotation: the\n \
                    same result without turning them into their frames and back.";
    let doc = match entry.theta {
        ThetaForm::Given => doc.to_string(),
        ThetaForm::Regrouped => format!("{doc}\n\n {regrouped}"),
        ThetaForm::Slid => format!("{doc}\n\n {slid}"),
    };
    let compound = "Bodies whose joints are parallel to their parents' take their angular motion from,\n \
                    and pass their moments to, their grandparents through the compound angle\n \
                    (`sin(q_p + q_j)` from products of the joints' sines and cosines).";
    let doc = if entry.unturned {
        format!("{doc}\n\n {unturned}")
    } else {
        doc
    };
    if entry.compound != 0 {
        format!("{doc}\n\n {compound}")
    } else {
        doc
    }
}

impl<'g> GeneratedFunction<'g> {
    fn new(
        name: &'static str,
        doc: impl Into<String>,
        inputs: &'static [Input],
        graph: &'g Graph,
        outputs: Vec<OutputArray<'g>>,
    ) -> Self {
        GeneratedFunction {
            name,
            doc: doc.into(),
            inputs,
            graph,
            outputs,
        }
    }
}

impl<'g> OutputArray<'g> {
    fn vector(name: &'static str, len: Len, values: &'g [Id]) -> Self {
        OutputArray::Vector { name, len, values }
    }

    fn matrix(name: &'static str, rows: Len, cols: Len, values: &'g [Vec<Id>]) -> Self {
        OutputArray::Matrix {
            name,
            rows,
            cols,
            values,
        }
    }
}

const REGRESSOR_TRANSPOSE_DOC: &str = " The adaptation product `Y(q, q̇, q̈)ᵀ s` (O(n): `s` propagated outward like a\n \
     joint velocity, no `Y` formed), written to every entry of `out`.";

/// `regressor` and `regressor_transpose_times`.
fn regressor_functions(sym: &Symbolic, form: Form) -> Vec<GeneratedFunction<'_>> {
    use Input::{Q, Qd, Qdd, S};
    let form_doc = match form {
        Form::Recursive => "thesis Algorithm 2.1",
        Form::Closed => "closed form, Lagrangian route [2.36]",
    };
    let regressor_doc = format!(
        " The regressor `Y(q, q̇, q̈)` ({form_doc}): `τ = Y θ` for any θ in the layout of\n \
         [`PARAM_NAMES`]. Every entry of `y` is written (structural zeros included)."
    );
    let graph = &sym.graph;
    let y = OutputArray::matrix("y", Len::Dof, Len::Params, &sym.y);
    let out = OutputArray::vector("out", Len::Params, &sym.y_transpose_s);
    vec![
        GeneratedFunction::new("regressor", regressor_doc, &[Q, Qd, Qdd], graph, vec![y]),
        GeneratedFunction::new(
            "regressor_transpose_times",
            REGRESSOR_TRANSPOSE_DOC,
            &[Q, Qd, Qdd, S],
            graph,
            vec![out],
        ),
    ]
}

const SLOTINE_LI_REGRESSOR_DOC: &str = " The Slotine–Li regressor `Y(q, q̇, q̇_r, q̈_r)`: `Y θ = H q̈_r + C(q, q̇) q̇_r + g`\n \
     with `Ḣ − 2C` skew-symmetric (Niemeyer–Slotine construction), as the original Slotine–Li law\n \
     [1.32]–[1.36] needs; `q̇_r = q̇` gives `regressor`. Every entry written.";

const SLOTINE_LI_FUSED_DOC: &str = " `τ = Y(q, q̇, q̇_r, q̈_r) θ` and `Y(q, q̇, q̇_r, q̈_r)ᵀ s` from one evaluation of the\n \
     Slotine–Li regressor's entries (no `Y` written): the torque and adaptation product of\n \
     the Slotine–Li-type laws (Algorithm 3.2).";

/// `slotine_li_regressor` and the fused Slotine–Li kernel.
fn slotine_li_functions(slotine_li: &SlotineLi) -> Vec<GeneratedFunction<'_>> {
    use Input::{Q, Qd, QdRef, QddRef, S, Theta};
    let (graph, roots) = (&slotine_li.graph, &slotine_li.roots);
    let y = OutputArray::matrix("y", Len::Dof, Len::Params, &roots.y);
    let fused = vec![
        OutputArray::vector("tau", Len::Dof, &roots.tau),
        OutputArray::vector("out", Len::Params, &roots.y_transpose_s),
    ];
    vec![
        GeneratedFunction::new(
            "slotine_li_regressor",
            SLOTINE_LI_REGRESSOR_DOC,
            &[Q, Qd, QdRef, QddRef],
            graph,
            vec![y],
        ),
        GeneratedFunction::new(
            "slotine_li_torque_and_transpose_times",
            with_regrouped(SLOTINE_LI_FUSED_DOC, roots.regrouped),
            &[Q, Qd, QdRef, QddRef, Theta, S],
            graph,
            fused,
        ),
    ]
}

/// `inverse_dynamics` and `gravity`.
fn dynamics_functions(sym: &Symbolic, form: Form) -> Vec<GeneratedFunction<'_>> {
    use Input::{Q, Qd, Qdd, Theta};
    let how = match form {
        Form::Recursive => ", computed without forming `Y` (one inward pass of body wrenches)",
        Form::Closed => "",
    };
    let graph = &sym.graph;
    let tau = OutputArray::vector("tau", Len::Dof, &sym.tau);
    let g = OutputArray::vector("g", Len::Dof, &sym.gravity);
    vec![
        GeneratedFunction::new(
            "inverse_dynamics",
            with_regrouped(
                &format!(" Inverse dynamics `τ = Y(q, q̇, q̈) θ`{how}."),
                sym.regrouped.tau,
            ),
            &[Q, Qd, Qdd, Theta],
            graph,
            vec![tau],
        ),
        GeneratedFunction::new(
            "gravity",
            with_regrouped(
                " Gravity torque `g(q) = Y(q, 0, 0) θ`.",
                sym.regrouped.gravity,
            ),
            &[Q, Theta],
            graph,
            vec![g],
        ),
    ]
}

const REGRESSOR_NONZERO_DOC: &str = " The structurally nonzero entries of `Y(q, q̇, q̈)` only, in the order of\n \
     [`NONZERO_INDEX`] (`y[k] = Y[NONZERO_INDEX[k].0][NONZERO_INDEX[k].1]`); the other\n \
     entries of `Y` are zero at every state.";

const INVERSE_DYNAMICS_FUSED_DOC: &str = " `τ = Y θ` and `Yᵀ s` in one pass over the shared kinematics: what an adaptive\n \
     control step needs (torque and adaptation product) at the cost of about one.";

const CORIOLIS_DOC: &str = " The Christoffel Coriolis matrix `C_ij = Σ_k Γ_kij q̇_k`: `C q̇` are the\n \
     velocity terms and `Ḣ − 2C` is skew-symmetric.";

/// `regressor_nonzero`, the fused inverse dynamics, the mass matrix and
/// (closed form) the Coriolis matrix.
fn compact_and_fused_functions<'g>(
    sym: &'g Symbolic,
    compact: &'g Compact,
) -> Vec<GeneratedFunction<'g>> {
    use Input::{Q, Qd, Qdd, S, Theta};
    let graph = &sym.graph;
    let nonzero = OutputArray::vector("y", Len::Nonzeros, &compact.values);
    let fused = vec![
        OutputArray::vector("tau", Len::Dof, &sym.tau_fused),
        OutputArray::vector("out", Len::Params, &sym.y_transpose_s_fused),
    ];
    let h = OutputArray::matrix("h", Len::Dof, Len::Dof, &sym.mass_matrix);
    let mut table = vec![
        GeneratedFunction::new(
            "regressor_nonzero",
            REGRESSOR_NONZERO_DOC,
            &[Q, Qd, Qdd],
            graph,
            vec![nonzero],
        ),
        GeneratedFunction::new(
            "inverse_dynamics_and_transpose_times",
            with_regrouped(INVERSE_DYNAMICS_FUSED_DOC, sym.regrouped.tau_fused),
            &[Q, Qd, Qdd, Theta, S],
            graph,
            fused,
        ),
        GeneratedFunction::new(
            "mass_matrix",
            with_regrouped(
                " The mass matrix `H(q) = ∂²T/∂q̇²` (symmetric by construction).",
                sym.regrouped.mass_matrix,
            ),
            &[Q, Theta],
            graph,
            vec![h],
        ),
    ];
    if let Some(c) = &sym.coriolis {
        let c = OutputArray::matrix("c", Len::Dof, Len::Dof, c);
        table.push(GeneratedFunction::new(
            "coriolis_matrix",
            with_regrouped(CORIOLIS_DOC, sym.regrouped.tau),
            &[Q, Qd, Theta],
            graph,
            vec![c],
        ));
    }
    table
}

const TOOL_JACOBIAN_DOC: &str = " The geometric Jacobian of the tool frame's origin: rows `[v_x, v_y, v_z, ω_x, ω_y, ω_z]`\n \
     in base axes (Pinocchio's `LOCAL_WORLD_ALIGNED`), one column per coordinate.";

const TOOL_BIAS_DOC: &str = " `J̇ q̇` at `q̈ = 0`: the classical acceleration of the tool frame's origin and its angular\n \
     acceleration (base axes), so that `ẍ = J q̈ + J̇ q̇`.";

const TOOL_JACOBIAN_RATE_DOC: &str = " `J̇(q, q̇)`, the time derivative of `tool_jacobian` along `q̇` (same rows and columns):\n \
     the task-space laws need `J̇ q̇_ref` for a reference rate, not only `J̇ q̇`.";

const TOOL_TRANSPOSE_DOC: &str = " `Jᵀ w` for a tool wrench `w = [f; n]` (force, moment about the tool origin, base axes):\n \
     the joint torques that balance it.";

const TOOL_KINEMATICS_DOC: &str = " `tool_pose`, `tool_jacobian` and `tool_jacobian_derivative` from one evaluation of the\n \
     shared kinematics and joint trigonometry: what a task-space control step needs (`J̇ q̇`\n \
     and `J̇ q̇_ref` are then products with `jd`).";

/// The task-space functions of the tool frame (`TOOL_FRAME`).
fn tool_functions(tool: &ToolSymbolic) -> Vec<GeneratedFunction<'_>> {
    use Input::{Q, Qd, W};
    let graph = &tool.graph;
    let p = || OutputArray::vector("p", Len::Fixed(3), &tool.position);
    let r = || OutputArray::matrix("r", Len::Fixed(3), Len::Fixed(3), &tool.rotation);
    let j = || OutputArray::matrix("j", Len::Fixed(6), Len::Dof, &tool.jacobian);
    let jd = || OutputArray::matrix("jd", Len::Fixed(6), Len::Dof, &tool.jacobian_rate);
    let a = OutputArray::vector("a", Len::Fixed(6), &tool.bias);
    let tau = OutputArray::vector("tau", Len::Dof, &tool.jacobian_transpose_w);
    let entry =
        |name, doc, inputs, outputs| GeneratedFunction::new(name, doc, inputs, graph, outputs);
    vec![
        entry(
            "tool_pose",
            " The tool frame's origin `p` and rotation `r` (base frame).",
            &[Q],
            vec![p(), r()],
        ),
        entry("tool_jacobian", TOOL_JACOBIAN_DOC, &[Q], vec![j()]),
        entry("tool_bias_acceleration", TOOL_BIAS_DOC, &[Q, Qd], vec![a]),
        entry(
            "tool_jacobian_derivative",
            TOOL_JACOBIAN_RATE_DOC,
            &[Q, Qd],
            vec![jd()],
        ),
        entry(
            "tool_jacobian_transpose_times",
            TOOL_TRANSPOSE_DOC,
            &[Q, W],
            vec![tau],
        ),
        entry(
            "tool_kinematics",
            TOOL_KINEMATICS_DOC,
            &[Q, Qd],
            vec![p(), r(), j(), jd()],
        ),
    ]
}

/// The emitted functions of one table entry: `name` and `name_with_trig`,
/// which takes `sin q_i` and `cos q_i` as inputs, so that a control step
/// calling several functions at one `q` evaluates them once
/// ([`joint_trig_function`]). When the function uses the joint
/// trigonometry, `name` evaluates the sines and cosines it needs and calls
/// `name_with_trig`, so the code is not emitted twice; otherwise
/// `name_with_trig` calls `name`.
fn emit_entry(
    f: &GeneratedFunction<'_>,
    counts: &OpCounts,
    dof: usize,
    order: StatementOrder,
    options: &EmitOptions,
) -> TokenStream {
    let roots = f.roots();
    let coordinates = f.graph.trig_coordinates(&roots);
    let doc = with_counts(&f.doc, counts);
    let name = format!("{}_with_trig", f.name);
    let trig_doc = format!(
        " `{}` with `sin[i] = sin q[i]` and `cos[i] = cos q[i]` given (from\n \
         [`joint_trig`]), so that the functions one control step calls at the same `q` share\n \
         one evaluation of the joint trigonometry. They must be those of `q`.",
        f.name
    );
    if coordinates.is_empty() {
        let plain = emit_function(f.name, doc, f.inputs, f.graph, &f.outputs, order, options);
        let forward = trig_forward(f, &trig_doc, &name, options.scalar);
        return quote!(#plain #forward);
    }
    let trig = TrigForm::of(f);
    let outputs = trig.outputs(f);
    let trig_doc = with_counts(&trig_doc, &trig.graph.op_counts(&graph_roots(&outputs)));
    let body = emit_function(
        &name,
        trig_doc,
        &trig.inputs,
        &trig.graph,
        &outputs,
        order,
        options,
    );
    let wrapper = trig_wrapper(f, doc, &name, &coordinates, dof, options.scalar);
    quote!(#wrapper #body)
}

/// The recursive form's functions of θ (torque, gravity, mass matrix, the
/// fused kernels) are emitted in the algorithm's order, every other one in
/// demand order: measured side by side on the shipped models, the first
/// made the default build's recursive inverse dynamics 7–17 % faster, while
/// the regressors in the algorithm's order were up to 11 % slower with FMA
/// (docs/performance.md, "Statement order of the functions of θ").
fn statement_order(f: &GeneratedFunction<'_>, form: Form) -> StatementOrder {
    match form == Form::Recursive && f.inputs.contains(&Input::Theta) {
        true => StatementOrder::Creation,
        false => StatementOrder::Demand,
    }
}

/// A function with the joint trigonometry as inputs (its `_with_trig`
/// form, in Rust and C): `sin q_i` and `cos q_i` become `Input::Sin` and
/// `Input::Cos`, given before the function's own inputs.
pub(crate) struct TrigForm {
    pub(crate) graph: Graph,
    pub(crate) inputs: Vec<Input>,
    /// The outputs' values in `graph`, grouped as the function's outputs.
    values: Vec<Vec<Vec<Id>>>,
}

impl TrigForm {
    pub(crate) fn of(f: &GeneratedFunction<'_>) -> TrigForm {
        let (graph, mapped) = f.graph.with_trig_inputs(&f.roots());
        let mut mapped = mapped.into_iter();
        TrigForm {
            graph,
            inputs: [Input::Sin, Input::Cos]
                .iter()
                .chain(f.inputs)
                .copied()
                .collect(),
            values: f.outputs.iter().map(|o| o.regrouped(&mut mapped)).collect(),
        }
    }

    /// `f`'s output arrays with this form's values.
    pub(crate) fn outputs(&self, f: &GeneratedFunction<'_>) -> Vec<OutputArray<'_>> {
        f.outputs
            .iter()
            .zip(&self.values)
            .map(|(o, v)| o.with_values(v))
            .collect()
    }
}

/// `name_with_trig` of a function without joint trigonometry: `name`.
fn trig_forward(
    f: &GeneratedFunction<'_>,
    doc: &str,
    with_trig: &str,
    scalar: ScalarType,
) -> TokenStream {
    let t = scalar.ident();
    let name = format_ident!("{}", f.name);
    let with_trig = format_ident!("{with_trig}");
    let (params, args) = forwarding(f, &t);
    let doc = format!("{doc}\n\n This function uses no joint trigonometry.");
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, clippy::all)]
        pub fn #with_trig(sin: &[#t; DOF], cos: &[#t; DOF], #params) {
            #name(#args)
        }
    }
}

/// `f`'s parameter list and the arguments that pass its parameters on.
pub(crate) fn forwarding(f: &GeneratedFunction<'_>, t: &Ident) -> (TokenStream, TokenStream) {
    let input_types = input_types(f.inputs, t);
    let names: Vec<Ident> = f
        .inputs
        .iter()
        .map(|i| format_ident!("{}", i.name()))
        .collect();
    let outputs = f.outputs.iter().map(|o| o.parameter(t));
    let output_names = f.outputs.iter().map(|o| format_ident!("{}", o.name()));
    (
        quote!(#(#names: #input_types,)* #(#outputs),*),
        quote!(#(#names,)* #(#output_names),*),
    )
}

fn graph_roots(outputs: &[OutputArray<'_>]) -> Vec<Id> {
    outputs.iter().flat_map(OutputArray::roots).collect()
}

fn with_counts(doc: &str, counts: &OpCounts) -> String {
    format!(
        "{doc}\n\n Operation count: {} adds, {} muls, {} negs, {} trig.",
        counts.adds, counts.muls, counts.negs, counts.trig
    )
}

/// `name`: the sines and cosines of `coordinates`, then `name_with_trig`.
fn trig_wrapper(
    f: &GeneratedFunction<'_>,
    doc: String,
    with_trig: &str,
    coordinates: &[u32],
    dof: usize,
    scalar: ScalarType,
) -> TokenStream {
    let t = scalar.ident();
    let name = format_ident!("{}", f.name);
    let with_trig = format_ident!("{with_trig}");
    let (params, args) = forwarding(f, &t);
    let sincos = scalar.libm("sincos");
    let evaluations = coordinates.iter().map(|&i| {
        let (s, c) = (format_ident!("sin{i}"), format_ident!("cos{i}"));
        let i = Literal::usize_unsuffixed(i as usize);
        quote!(let (#s, #c) = libm::#sincos(q[#i]);)
    });
    // Coordinates without trigonometry (prismatic, or not moving the
    // outputs) are never read: 0.
    let zero = scalar.literal(0.0);
    let entries = |prefix: &str| -> Vec<TokenStream> {
        (0..dof)
            .map(|i| match coordinates.contains(&(i as u32)) {
                true => {
                    let v = format_ident!("{prefix}{i}");
                    quote!(#v)
                }
                false => zero.clone(),
            })
            .collect()
    };
    let (sin, cos) = (entries("sin"), entries("cos"));
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, clippy::all)]
        pub fn #name(#params) {
            #(#evaluations)*
            #with_trig(&[#(#sin),*], &[#(#cos),*], #args)
        }
    }
}

fn input_types(inputs: &[Input], t: &Ident) -> Vec<TokenStream> {
    inputs
        .iter()
        .map(|&i| {
            let len = Len::of(i).tokens();
            quote!(&[#t; #len])
        })
        .collect()
}

/// One emitted function from its parts.
fn emit_function(
    name: &str,
    doc: String,
    inputs: &[Input],
    graph: &Graph,
    outputs: &[OutputArray<'_>],
    order: StatementOrder,
    options: &EmitOptions,
) -> TokenStream {
    let t = options.scalar.ident();
    let input_types = input_types(inputs, &t);
    let names = inputs.iter().map(|i| format_ident!("{}", i.name()));
    let parameters = outputs.iter().map(|o| o.parameter(&t));
    emit::function(
        graph,
        &FunctionSpec {
            name,
            doc,
            params: quote!(#(#names: #input_types,)* #(#parameters),*),
            inputs,
            input_types: &input_types,
            outputs: outputs.iter().flat_map(OutputArray::outputs).collect(),
            order,
        },
        options,
    )
}

/// `joint_trig`, the sines and cosines the `_with_trig` functions take, of
/// every coordinate.
fn joint_trig_function(dof: usize, scalar: ScalarType) -> TokenStream {
    let t = scalar.ident();
    let sincos = scalar.libm("sincos");
    let evaluations = (0..dof).map(|i| {
        let i = Literal::usize_unsuffixed(i);
        quote!((sin[#i], cos[#i]) = libm::#sincos(q[#i]);)
    });
    quote! {
        /// `sin[i] = sin q[i]` and `cos[i] = cos q[i]` of every coordinate, for the
        /// `_with_trig` functions: a control step that calls several generated functions at
        /// one `q` evaluates the joint trigonometry once.
        pub fn joint_trig(q: &[#t; DOF], sin: &mut [#t; DOF], cos: &mut [#t; DOF]) {
            #(#evaluations)*
        }
    }
}

/// The generated module's source text (items only, no inner attributes, so
/// it can be `include!`d into a `mod` or become a crate root).
///
/// # Errors
/// A model over the size budget (unless `fallback` moves a closed form to
/// the recursive one), or constants the scalar type cannot represent.
pub fn module_source(
    model: &Model,
    options: &GenerateOptions,
) -> Result<(String, Stats), GenerateError> {
    match module_source_exact(model, options) {
        Err(e) if options.fallback && options.form == Form::Closed => {
            let recursive = GenerateOptions {
                form: Form::Recursive,
                ..*options
            };
            let (text, stats) = module_source_exact(model, &recursive)?;
            let note = format!(
                "// Closed form not generated ({}); fell back to the recursive form.\n",
                crate::sanitize::comment(&e.to_string())
            );
            Ok((note + &text, stats))
        }
        other => other,
    }
}

/// Everything the functions of one module are built from: the columns and
/// the expression graphs. Shared by the Rust and the C emitters.
pub(crate) struct ModuleParts {
    pub(crate) layout: ParamLayout,
    pub(crate) columns: ColumnSet,
    pub(crate) sym: Symbolic,
    slotine_li: SlotineLi,
    tool: Option<ToolSymbolic>,
    pub(crate) compact: Compact,
    form: Form,
}

impl ModuleParts {
    /// The graphs of `model` under `options`, within the size budget and
    /// representable in the scalar type.
    pub(crate) fn build(model: &Model, options: &GenerateOptions) -> Result<Self, GenerateError> {
        let layout = ParamLayout::new(options.params, options.drive);
        check_estimate(model, layout, options)?;
        let policy = options.columns.unwrap_or(match options.form {
            Form::Recursive => Columns::Full,
            Form::Closed => Columns::NonZero,
        });
        let columns = column_set(model, layout, policy).map_err(GenerateError)?;
        let kept = &columns.kept;
        let sym = symbolic::build_symbolic(
            model,
            layout,
            options.form,
            kept,
            options.size_budget,
            options.slide_frames,
        )?
        .merged_with(options.slide_frames.signs());
        let node_limit = options
            .size_budget
            .saturating_mul(symbolic::NODES_PER_OPERATION);
        let over = |nodes| symbolic::over_budget(model, options.form, nodes, options.size_budget);
        let (graph, roots) = Graph::build_limited(node_limit, || {
            symbolic::slotine_li_roots(model, layout, kept)
        })
        .map_err(over)?;
        let (graph, roots) = roots.merged(&graph, options.slide_frames.signs());
        let slotine_li = SlotineLi { graph, roots };
        let tool_frame = model.tool.as_ref().and_then(|name| model.frame(name));
        let tool = tool_frame
            .map(|frame| symbolic::symbolic_tool(model, frame, node_limit))
            .transpose()
            .map_err(over)?
            .map(|tool| tool.merged(options.slide_frames.signs()));
        symbolic::check_representable(
            model,
            layout,
            options.scalar,
            &[&sym.graph, &slotine_li.graph]
                .into_iter()
                .chain(tool.as_ref().map(|t| &t.graph))
                .collect::<Vec<_>>(),
        )?;
        let compact = Compact::of(&sym);
        Ok(ModuleParts {
            layout,
            columns,
            sym,
            slotine_li,
            tool,
            compact,
            form: options.form,
        })
    }

    /// Every generated function, in emission order.
    pub(crate) fn table(&self) -> Vec<GeneratedFunction<'_>> {
        function_table(
            &self.sym,
            &self.compact,
            &self.slotine_li,
            self.tool.as_ref(),
            self.form,
        )
    }

    /// Sizes and operation counts of `table`, checked against the budget.
    pub(crate) fn stats(
        &self,
        model: &Model,
        table: &[GeneratedFunction<'_>],
        options: &GenerateOptions,
    ) -> Result<Stats, GenerateError> {
        let sym = &self.sym;
        let stats = Stats {
            dof: model.nq(),
            num_params: self.columns.kept.len(),
            nonzeros: sym
                .y
                .iter()
                .flatten()
                .filter(|&&id| sym.graph.constant(id) != Some(0.0))
                .count(),
            functions: table
                .iter()
                .map(|f| FunctionStats {
                    name: f.name,
                    counts: f.graph.op_counts(&f.roots()),
                    critical_path: f.graph.critical_path(
                        &f.roots(),
                        crate::stats::SINCOS_CYCLES / crate::stats::ARITHMETIC_LATENCY,
                    ),
                })
                .collect(),
            dropped: self.columns.dropped.clone(),
            form: options.form,
            ..Stats::default()
        };
        check_total(model, &stats, options)?;
        Ok(stats)
    }
}

fn module_source_exact(
    model: &Model,
    options: &GenerateOptions,
) -> Result<(String, Stats), GenerateError> {
    let parts = ModuleParts::build(model, options)?;
    let table = parts.table();
    let mut stats = parts.stats(model, &table, options)?;
    let emit_options = EmitOptions {
        scalar: options.scalar,
        max_statements_per_fn: options.max_statements_per_fn,
    };
    let functions = table.iter().zip(&stats.functions).map(|(f, s)| {
        let order = statement_order(f, parts.form);
        emit_entry(f, &s.counts, model.nq(), order, &emit_options)
    });
    let joint_trig = joint_trig_function(model.nq(), options.scalar);
    let constants = constants(
        model,
        parts.layout,
        options,
        &parts.columns,
        &parts.sym,
        &parts.compact,
    );
    let sign = sign_helper(&stats, options.scalar);
    let checked = crate::emit_checked::checked_functions(&table, options.scalar);
    let items = quote! {
        #constants
        #(#functions)*
        #joint_trig
        #sign
        #checked
    };
    let file: syn::File = syn::parse2(items)
        .map_err(|e| GenerateError(format!("internal error: emitted code does not parse: {e}")))?;
    let text = header(
        model,
        &options.scalar.ident().to_string(),
        &stats,
        str::to_string,
    ) + &prettyplease::unparse(&file);
    stats.bytes = text.len();
    stats.lines = text.lines().count();
    Ok((text, stats))
}

fn check_estimate(
    model: &Model,
    layout: ParamLayout,
    options: &GenerateOptions,
) -> Result<(), GenerateError> {
    let estimate = symbolic::estimated_operations(model, layout, options.form);
    within_budget(
        model,
        options,
        estimate,
        "at least ",
        " (estimated from its structure)",
    )
}

fn check_total(
    model: &Model,
    stats: &Stats,
    options: &GenerateOptions,
) -> Result<(), GenerateError> {
    within_budget(model, options, stats.total_operations(), "", "")
}

/// `Ok` when `operations` fit the size budget, else the error saying how
/// to reduce the model.
fn within_budget(
    model: &Model,
    options: &GenerateOptions,
    operations: usize,
    qualifier: &str,
    source: &str,
) -> Result<(), GenerateError> {
    if operations <= options.size_budget {
        return Ok(());
    }
    let other_form = match options.form {
        Form::Closed => "use the recursive form (--form recursive), ",
        Form::Recursive => "",
    };
    Err(GenerateError(format!(
        "model '{}' ({} DOF, {:?} form) needs {qualifier}{operations} operations{source}, over the size budget of {}: \
         lock joints to reduce it, {other_form}or raise the budget (Config::size_budget, --size-budget)",
        crate::sanitize::comment(&model.name),
        model.nq(),
        options.form,
        options.size_budget
    )))
}

/// The module's constants: names, sizes, nominal parameters, gravity,
/// sparsity and dropped columns.
fn constants(
    model: &Model,
    layout: ParamLayout,
    options: &GenerateOptions,
    columns: &ColumnSet,
    sym: &Symbolic,
    compact: &Compact,
) -> TokenStream {
    let identity = identity_constants(model, options, columns);
    let structure = structure_constants(columns, sym, compact);
    let base_map = columns
        .base_map
        .as_ref()
        .map(|k| base_map_items(model, layout, k, options.scalar));
    let tool_frame = model
        .tool
        .as_ref()
        .filter(|t| model.frame(t).is_some())
        .map(|name| {
            quote! {
                /// The frame of the `tool_*` functions (a link or frame of the model).
                pub const TOOL_FRAME: &str = #name;
            }
        });
    quote! {
        #identity
        #structure
        #base_map
        #tool_frame
    }
}

/// What the module was generated from and for: model, generator, scalar,
/// sizes, names, nominal parameters and gravity.
fn identity_constants(
    model: &Model,
    options: &GenerateOptions,
    columns: &ColumnSet,
) -> TokenStream {
    let scalar = options.scalar;
    let t = scalar.ident();
    let joint_names = model.coordinate_names();
    let param_names = &columns.names;
    let theta: Vec<TokenStream> = columns.nominal.iter().map(|&x| scalar.literal(x)).collect();
    let gravity: Vec<TokenStream> = model.gravity.iter().map(|&x| scalar.literal(x)).collect();
    let dof = Literal::usize_unsuffixed(model.nq());
    let num_params = Literal::usize_unsuffixed(columns.kept.len());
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
    quote! {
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
    }
}

/// The regressor's structure: sparsity, dropped columns, nonzero entries.
fn structure_constants(columns: &ColumnSet, sym: &Symbolic, compact: &Compact) -> TokenStream {
    let sparsity = sym.y.iter().map(|row| {
        let flags = row.iter().map(|&id| sym.graph.constant(id) != Some(0.0));
        quote!([#(#flags),*])
    });
    let dropped = &columns.dropped;
    let dropped_len = Literal::usize_unsuffixed(dropped.len());
    let dropped_items = dropped.iter().map(|d| {
        let (name, reason) = (&d.name, d.reason);
        quote!((#name, #reason))
    });
    let nnz = Literal::usize_unsuffixed(compact.index.len());
    let nonzero_index = compact.index.iter().map(|&(i, k)| {
        let (i, k) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(k));
        quote!((#i, #k))
    });
    quote! {
        /// `SPARSITY[i][k]`: whether `Y[i][k]` is structurally nonzero.
        pub const SPARSITY: [[bool; NUM_PARAMS]; DOF] = [#(#sparsity),*];
        /// Columns of the full layout left out of this module, and why.
        pub const DROPPED_COLUMNS: [(&str, &str); #dropped_len] = [#(#dropped_items),*];
        /// Number of structurally nonzero entries of `Y`.
        pub const NNZ: usize = #nnz;
        /// `(row, column)` of each entry of [`regressor_nonzero`], row-major.
        pub const NONZERO_INDEX: [(usize, usize); NNZ] = [#(#nonzero_index),*];
    }
}

/// `NUM_FULL_PARAMS`, `FULL_PARAM_NAMES`, `BASE_MAP` (`θ_b = K θ`) and
/// `DROPPED_BASE_MAP` of a base-parameter module.
fn base_map_items(
    model: &Model,
    layout: ParamLayout,
    k: &BaseMap,
    scalar: ScalarType,
) -> TokenStream {
    let t = scalar.ident();
    let full = Literal::usize_unsuffixed(k.kept.ncols());
    let names = layout.names(model);
    let rows = matrix_rows(&k.kept, scalar);
    let dropped = Literal::usize_unsuffixed(k.dropped.nrows());
    let dropped_rows = matrix_rows(&k.dropped, scalar);
    quote! {
        /// Parameters of the full layout (10 or 16 per body, then drive).
        pub const NUM_FULL_PARAMS: usize = #full;
        /// Names of the full layout's parameters, `body.parameter`.
        pub const FULL_PARAM_NAMES: [&str; NUM_FULL_PARAMS] = [#(#names),*];
        /// `θ_b = BASE_MAP · θ`: the base parameters from a full parameter
        /// vector (numerical method, relative tolerance 1e-9); a `static`, so
        /// it is stored once (in flash on firmware), not copied per use.
        pub static BASE_MAP: [[#t; NUM_FULL_PARAMS]; NUM_PARAMS] = [#(#rows),*];
        /// Base parameters left out because their nominal value is zero.
        pub const NUM_DROPPED_BASE: usize = #dropped;
        /// Their rows of the regrouping: this module computes the torque of a
        /// full θ only if `DROPPED_BASE_MAP · θ = 0` (checked by
        /// `dynreg_runtime::adaptation::Adaptation::in_base`).
        pub static DROPPED_BASE_MAP: [[#t; NUM_FULL_PARAMS]; NUM_DROPPED_BASE] = [#(#dropped_rows),*];
    }
}

/// The rows of `k` as array literals in `scalar`.
fn matrix_rows(k: &nalgebra::DMatrix<f64>, scalar: ScalarType) -> Vec<TokenStream> {
    k.row_iter()
        .map(|row| {
            let entries = row.iter().map(|&x| scalar.literal(x));
            quote!([#(#entries),*])
        })
        .collect()
}

/// `sign`, for the Coulomb friction columns, when a function uses it.
fn sign_helper(stats: &Stats, scalar: ScalarType) -> Option<TokenStream> {
    let used = stats.functions.iter().any(|f| f.counts.signs > 0);
    used.then(|| {
        let t = scalar.ident();
        let one = scalar.literal(1.0);
        let zero = scalar.literal(0.0);
        quote! {
            /// `sign(x)` with `sign(0) = 0` (and 0 for NaN), branch-free.
            #[inline(always)]
            fn sign(x: #t) -> #t {
                ((x > #zero) as i8 - (x < #zero) as i8) as #t * #one
            }
        }
    })
}

/// The comment header: generator, model, sizes and counts, each line
/// through `line` (the target language's comment escape; the model's name
/// is bounded by it, the dropped-column names in the counts already are).
pub(crate) fn header(
    model: &Model,
    scalar: &str,
    stats: &Stats,
    line: impl Fn(&str) -> String,
) -> String {
    let mut text = format!(
        "// @generated by dynreg-codegen {}: do not edit.\n",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        text,
        "// Model '{}' (content hash {}), {} DOF, {scalar} scalars.",
        line(&crate::sanitize::comment(&model.name)),
        line(&model.content_hash),
        model.nq(),
    );
    for summary in stats
        .summary()
        .lines()
        .filter(|l| !l.starts_with("generated source"))
    {
        let _ = writeln!(text, "// {}", line(summary));
    }
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Input;
    use crate::generate::SlideFrames;

    /// Every output of the module's graphs at the inputs `x`, with the
    /// largest magnitude among them.
    fn outputs(parts: &ModuleParts, x: &dyn Fn(Input, u32) -> f64) -> (Vec<f64>, f64) {
        let read = |graph: &Graph, roots: Vec<Id>| -> Vec<f64> {
            let values = graph.evaluate(x);
            roots.iter().map(|&r| values[r as usize]).collect()
        };
        let sym = &parts.sym;
        let mut out = read(
            &sym.graph,
            [
                sym.y.concat(),
                sym.y_transpose_s.clone(),
                sym.y_transpose_s_fused.clone(),
                sym.tau.clone(),
                sym.tau_fused.clone(),
                sym.gravity.clone(),
                sym.mass_matrix.concat(),
            ]
            .concat(),
        );
        let sl = &parts.slotine_li.roots;
        let sl_roots = [sl.y.concat(), sl.tau.clone(), sl.y_transpose_s.clone()].concat();
        out.extend(read(&parts.slotine_li.graph, sl_roots));
        if let Some(t) = &parts.tool {
            let tool_roots = [
                t.position.clone(),
                t.rotation.concat(),
                t.jacobian.concat(),
                t.bias.clone(),
                t.jacobian_rate.concat(),
                t.jacobian_transpose_w.clone(),
            ];
            out.extend(read(&t.graph, tool_roots.concat()));
        }
        let largest = out.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        (out, largest)
    }

    /// A pseudo-random input value in `(−1, 1)` (positions' sines and
    /// cosines consistent with them).
    fn input(state: u64, kind: Input, index: u32) -> f64 {
        let uniform = |kind: Input| {
            let x = (state * 1000 + kind as u64 * 100 + u64::from(index) + 1) as f64;
            (x * 12.9898).sin() * 43_758.545 % 1.0
        };
        match kind {
            Input::Sin => (3.0 * uniform(Input::Q)).sin(),
            Input::Cos => (3.0 * uniform(Input::Q)).cos(),
            Input::Q => 3.0 * uniform(Input::Q),
            _ => uniform(kind),
        }
    }

    #[test]
    fn fewest_operations_modules_compute_what_the_default_ones_do() {
        let models = [
            "puma560.toml",
            "kuka_like_7dof.urdf",
            "gripper_mimic.urdf",
            "case_study_4dof.toml",
        ];
        for name in models {
            let path = format!("{}/../models/{name}", env!("CARGO_MANIFEST_DIR"));
            let model = crate::load_model(&path, &crate::LoadOptions::default())
                .expect("a shipped model loads");
            for (columns, drive) in [(Columns::Full, true), (Columns::BaseReduced, false)] {
                let build = |slide_frames| {
                    let options = GenerateOptions {
                        columns: Some(columns),
                        drive,
                        slide_frames,
                        ..GenerateOptions::default()
                    };
                    ModuleParts::build(&model, &options).expect("the module builds")
                };
                let default = build(SlideFrames::WhenItPays);
                let fewest = build(SlideFrames::FewestOperations);
                for state in 0..4 {
                    let x = |kind, index| input(state, kind, index);
                    let (expected, largest) = outputs(&default, &x);
                    let (got, _) = outputs(&fewest, &x);
                    assert_eq!(got.len(), expected.len());
                    for (k, (a, b)) in got.iter().zip(&expected).enumerate() {
                        let error = (a - b).abs() / largest;
                        assert!(error < 1e-12, "{name} {columns:?} output {k}: {a} vs {b}");
                    }
                }
            }
        }
    }
}

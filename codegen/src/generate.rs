//! Symbolic Algorithm 2.1 over the expression graph, and the generated
//! module of one model: constants, `regressor`, `inverse_dynamics`,
//! `gravity` and the sparsity pattern.

use std::fmt::Write as _;

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::Model;
use crate::emit::{self, EmitOptions, FunctionSpec, Output, ScalarType};
use crate::expr::{Graph, Id, Input, OpCounts, Sym};
use crate::mimic;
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
    /// Recursive (Algorithm 2.1) or closed (Lagrangian) form.
    pub form: Form,
    /// Which columns to keep; `None`: all for the recursive form, the
    /// nonzero ones for the closed form.
    pub columns: Option<Columns>,
    /// When the closed form exceeds the size budget, emit the recursive
    /// form (with a note in the header) instead of failing.
    pub fallback: bool,
}

/// The formulation of the emitted regressor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Form {
    /// Algorithm 2.1, O(n) per column block [2.87]–[2.106].
    #[default]
    Recursive,
    /// The Lagrangian route with Appendix A extraction [2.30]–[2.69];
    /// also emits `mass_matrix` and `coriolis_matrix`.
    Closed,
}

/// Column policy of the emitted regressor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Columns {
    /// The full layout.
    Full,
    /// Drop columns that are identically zero for this model.
    NonZero,
    /// Also drop columns whose nominal parameter is zero: the point-mass
    /// [2.70] and principal-axes / COM-on-an-axis [2.71]–[2.80] reductions.
    Reduced,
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
    /// `regressor_transpose_times`.
    pub regressor_transpose: OpCounts,
    /// `slotine_li_regressor`.
    pub slotine_li: OpCounts,
    pub inverse_dynamics: OpCounts,
    pub gravity: OpCounts,
    /// Closed form only.
    pub mass_matrix: Option<OpCounts>,
    /// Closed form only.
    pub coriolis: Option<OpCounts>,
    pub dropped: Vec<DroppedColumn>,
    pub form: Form,
    pub bytes: usize,
    pub lines: usize,
}

impl Stats {
    /// Operations of every emitted function together.
    pub fn total_operations(&self) -> usize {
        self.regressor.total()
            + self.regressor_transpose.total()
            + self.slotine_li.total()
            + self.inverse_dynamics.total()
            + self.gravity.total()
            + self.mass_matrix.map_or(0, |c| c.total())
            + self.coriolis.map_or(0, |c| c.total())
    }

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
        let mut out = format!(
            "{:?} form, DOF {}, {} parameters ({} dropped), {} of {} regressor entries structurally nonzero\n\
             regressor:        {}\nregressor_transpose_times: {}\nslotine_li_regressor: {}\ninverse_dynamics: {}\ngravity:          {}\n",
            self.form,
            self.dof,
            self.num_params,
            self.dropped.len(),
            self.nonzeros,
            self.dof * self.num_params,
            f(&self.regressor),
            f(&self.regressor_transpose),
            f(&self.slotine_li),
            f(&self.inverse_dynamics),
            f(&self.gravity),
        );
        if let Some(c) = &self.mass_matrix {
            out += &format!("mass_matrix:      {}\n", f(c));
        }
        if let Some(c) = &self.coriolis {
            out += &format!("coriolis_matrix:  {}\n", f(c));
        }
        for d in &self.dropped {
            out += &format!(
                "dropped {}: {}\n",
                crate::sanitize::comment(&d.name),
                d.reason
            );
        }
        out + &format!(
            "generated source: {} lines, {} bytes",
            self.lines, self.bytes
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
    let n = model.nq();
    Graph::build(|| {
        let (q, qd, qdd) = state_inputs(model);
        let y = mimic::reduce_rows(
            model,
            &rr::regressor_projected(model, layout, &q, &qd, &qdd),
        );
        (0..n)
            .map(|i| (0..y.ncols()).map(|k| y[(i, k)].0).collect())
            .collect()
    })
}

/// `q`, `q̇`, `q̈` of every joint as graph expressions of the coordinate
/// inputs (mimic joints follow their masters, [`mimic`]).
pub fn state_inputs(model: &Model) -> (Vec<Sym>, Vec<Sym>, Vec<Sym>) {
    let (q, qd) = position_velocity_inputs(model);
    (
        q,
        qd,
        mimic::rates(model, &Sym::inputs(Input::Qdd, model.nq())),
    )
}

/// `q` and `q̇` of every joint as in [`state_inputs`], for functions that
/// take no `q̈` (no unused input node, so node numbering stays stable).
pub fn position_velocity_inputs(model: &Model) -> (Vec<Sym>, Vec<Sym>) {
    let n = model.nq();
    (
        mimic::positions(model, &Sym::inputs(Input::Q, n)),
        mimic::rates(model, &Sym::inputs(Input::Qd, n)),
    )
}

/// θ as graph inputs for the kept columns (`kept[k]` is `theta[k]`) and
/// zero for dropped ones.
pub fn theta_inputs(count: usize, kept: &[usize]) -> Vec<Sym> {
    let mut theta = vec![Sym::constant(0.0); count];
    for (k, &column) in kept.iter().enumerate() {
        theta[column] = Sym::input(Input::Theta, k);
    }
    theta
}

/// The symbolic `τ = Y θ` without forming `Y`; `at_rest` gives `g(q)`.
pub fn symbolic_inverse_dynamics(
    model: &Model,
    layout: ParamLayout,
    at_rest: bool,
) -> (Graph, Vec<Id>) {
    let all: Vec<usize> = (0..layout.count(model)).collect();
    let n = model.dof();
    Graph::build(|| {
        let (q, mut qd, mut qdd) = state_inputs(model);
        if at_rest {
            (qd, qdd) = (vec![Sym::constant(0.0); n], vec![Sym::constant(0.0); n]);
        }
        let theta = theta_inputs(layout.count(model), &all);
        let tau = rr::inverse_dynamics(model, layout, &q, &qd, &qdd, &theta);
        mimic::reduce(model, &tau)
            .into_iter()
            .map(|s| s.0)
            .collect()
    })
}

/// Every symbolic output of one model, in one graph.
pub struct Symbolic {
    pub graph: Graph,
    pub y: Vec<Vec<Id>>,
    /// `(Yᵀ s)_k` for the kept columns, `s` an input.
    pub y_transpose_s: Vec<Id>,
    pub tau: Vec<Id>,
    pub gravity: Vec<Id>,
    pub mass_matrix: Option<Vec<Vec<Id>>>,
    pub coriolis: Option<Vec<Vec<Id>>>,
}

/// Builds the outputs of `form` for the `kept` columns (`kept[k]` is
/// `theta[k]` and column `k` of the emitted `Y`).
pub fn build_symbolic(
    model: &Model,
    layout: ParamLayout,
    form: Form,
    kept: &[usize],
    size_budget: usize,
) -> Result<Symbolic, GenerateError> {
    let (n, nq) = (model.dof(), model.nq());
    match form {
        Form::Recursive => {
            let node_limit = size_budget.saturating_mul(NODES_PER_OPERATION);
            let built = Graph::build_limited(node_limit, || {
                let (q, qd, qdd) = state_inputs(model);
                let theta = theta_inputs(layout.count(model), kept);
                let full = rr::regressor_projected(model, layout, &q, &qd, &qdd);
                let full = mimic::reduce_rows(model, &full);
                let y: Vec<Vec<Id>> = (0..nq)
                    .map(|i| kept.iter().map(|&k| full[(i, k)].0).collect())
                    .collect();
                let s = mimic::rates(model, &Sym::inputs(Input::S, nq));
                let yts = rr::regressor_transpose_times(model, layout, &q, &qd, &qdd, &s);
                let tau = mimic::reduce(
                    model,
                    &rr::inverse_dynamics(model, layout, &q, &qd, &qdd, &theta),
                );
                let zero = vec![Sym::constant(0.0); n];
                let gravity = mimic::reduce(
                    model,
                    &rr::inverse_dynamics(model, layout, &q, &zero, &zero, &theta),
                );
                (
                    y,
                    kept.iter().map(|&k| yts[k].0).collect::<Vec<Id>>(),
                    tau.iter().map(|s| s.0).collect(),
                    gravity.iter().map(|s| s.0).collect(),
                )
            });
            let (graph, (y, y_transpose_s, tau, gravity)) =
                built.map_err(|nodes| over_budget(model, form, nodes, size_budget))?;
            Ok(Symbolic {
                graph,
                y,
                y_transpose_s,
                tau,
                gravity,
                mass_matrix: None,
                coriolis: None,
            })
        }
        Form::Closed => {
            let node_limit = size_budget.saturating_mul(NODES_PER_OPERATION);
            let cf =
                crate::regressor_closed_form::closed_form_with(model, layout, kept, node_limit)
                    .map_err(|nodes| over_budget(model, form, nodes, size_budget))?;
            let y: Vec<Vec<Id>> =
                cf.y.iter()
                    .map(|row| kept.iter().map(|&k| row[k]).collect())
                    .collect();
            let mut graph = cf.graph;
            let y_transpose_s = (0..kept.len())
                .map(|k| {
                    let mut acc = graph.constant_node(0.0);
                    for (i, row) in y.iter().enumerate() {
                        let s = graph.input(Input::S, i as u32);
                        let p = graph.mul(row[k], s);
                        acc = graph.add(acc, p);
                    }
                    acc
                })
                .collect();
            Ok(Symbolic {
                graph,
                y,
                y_transpose_s,
                tau: cf.tau,
                gravity: cf.gravity,
                mass_matrix: Some(cf.mass_matrix),
                coriolis: Some(cf.coriolis),
            })
        }
    }
}

/// Graph nodes allowed per operation of the size budget: the graph also
/// holds dead and intermediate nodes, so it may grow past the operation
/// count, but never unboundedly.
const NODES_PER_OPERATION: usize = 2;

fn over_budget(model: &Model, form: Form, nodes: usize, size_budget: usize) -> GenerateError {
    GenerateError(format!(
        "{form:?} form of '{}' ({} DOF) stopped at {nodes} graph nodes, past the size budget of {size_budget} operations: \
         lock joints to reduce it, use the recursive form (--form recursive), or raise the budget (Config::size_budget, --size-budget)",
        crate::sanitize::comment(&model.name),
        model.dof()
    ))
}

/// A lower estimate of the operations of every generated function,
/// from the structure alone (no graph): row `i` of `Y` holds the
/// parameter blocks of the bodies joint `i` moves, about five operations
/// per entry for each of the regressor and the Slotine–Li regressor
/// (`docs/scaling.md`: 51·n² regressor operations for an n-DOF chain);
/// the closed form about ten times that from 4 DOF on, growing with n².
pub fn estimated_operations(model: &Model, layout: ParamLayout, form: Form) -> usize {
    let n = model.dof();
    let per_body = layout.count(model) / (n + model.attachments.len()).max(1);
    let blocks: usize = (0..n).map(|j| model.ancestors(j).len() + 1).sum();
    let recursive = blocks.saturating_mul(per_body).saturating_mul(8);
    match form {
        Form::Recursive => recursive,
        Form::Closed => recursive.saturating_mul(n).saturating_mul(n) / 4,
    }
}

/// Every constant the module would contain (graph constants, nominal
/// parameters, gravity) must be a finite value of the scalar type: huge
/// model values overflow when folded, and an infinite literal is no code.
fn check_representable(
    model: &Model,
    layout: ParamLayout,
    scalar: ScalarType,
    graphs: &[&Graph],
) -> Result<(), GenerateError> {
    let from_graphs = graphs
        .iter()
        .find_map(|g| g.bad_constant(|x| scalar.represents(x)));
    let from_model = layout
        .nominal(model)
        .iter()
        .chain(model.gravity.iter())
        .copied()
        .find(|&x| !scalar.represents(x));
    match from_graphs.or(from_model) {
        None => Ok(()),
        Some(x) => Err(GenerateError(format!(
            "model '{}': a constant of the generated code is {x} in {scalar:?} (the model's values are too large for the scalar type): \
             use values within range (SI units), or --scalar f64",
            crate::sanitize::comment(&model.name)
        ))),
    }
}

/// The Slotine–Li regressor `Y(q, q̇, q̇_r, q̈_r)` for the kept columns, in
/// a graph of its own.
pub fn symbolic_slotine_li(
    model: &Model,
    layout: ParamLayout,
    kept: &[usize],
) -> (Graph, Vec<Vec<Id>>) {
    Graph::build(|| slotine_li_roots(model, layout, kept))
}

fn slotine_li_roots(model: &Model, layout: ParamLayout, kept: &[usize]) -> Vec<Vec<Id>> {
    let n = model.nq();
    {
        let (q, qd) = position_velocity_inputs(model);
        let qd_ref = mimic::rates(model, &Sym::inputs(Input::QdRef, n));
        let qdd_ref = mimic::rates(model, &Sym::inputs(Input::QddRef, n));
        let y = crate::regressor_slotine_li::regressor_slotine_li(
            model, layout, &q, &qd, &qd_ref, &qdd_ref,
        );
        let y = mimic::reduce_rows(model, &y);
        (0..n)
            .map(|i| kept.iter().map(|&k| y[(i, k)].0).collect())
            .collect()
    }
}

/// A dropped column and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DroppedColumn {
    pub name: String,
    pub reason: &'static str,
}

const STRUCTURAL: &str = "structurally zero: the parameter cannot act on any joint of this model";
const VANISHES: &str = "identically zero: it vanishes at every state (checked at 8 random states), e.g. a mass moment along the only axis that moves the body";
const NOMINAL: &str = "nominal value 0 in the model (point mass [2.70], COM on an axis or principal axes [2.71]-[2.80])";

/// Classifies the columns of `Y` for `policy`: kept indices and dropped
/// columns with reasons.
pub fn select_columns(
    model: &Model,
    layout: ParamLayout,
    policy: Columns,
) -> (Vec<usize>, Vec<DroppedColumn>) {
    let count = layout.count(model);
    if policy == Columns::Full {
        return ((0..count).collect(), Vec::new());
    }
    let (graph, y) = symbolic_regressor(model, layout);
    // Deterministic, well-spread states (no two joints in phase).
    let samples: Vec<Vec<f64>> = (0..8)
        .map(|s| {
            let values = graph.evaluate(|kind, i| {
                let x = f64::from(i) * 1.618 + f64::from(s) * 2.414 + kind as u8 as f64 * 0.577;
                (x * 12.9898).sin() * 2.5
            });
            y.iter().flatten().map(|&id| values[id as usize]).collect()
        })
        .collect();
    let scale = samples
        .iter()
        .flatten()
        .fold(1e-300f64, |m, x| m.max(x.abs()));
    let names = layout.names(model);
    let nominal = layout.nominal(model);
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    for k in 0..count {
        let column = |row: usize| y[row][k];
        let structural = (0..model.nq()).all(|r| graph.constant(column(r)) == Some(0.0));
        let vanishes = samples
            .iter()
            .all(|s| (0..model.nq()).all(|r| s[r * count + k].abs() <= 1e-13 * scale));
        let reason = if structural {
            Some(STRUCTURAL)
        } else if vanishes {
            Some(VANISHES)
        } else if policy == Columns::Reduced && nominal[k] == 0.0 {
            Some(NOMINAL)
        } else {
            None
        };
        match reason {
            Some(reason) => dropped.push(DroppedColumn {
                name: names[k].clone(),
                reason,
            }),
            None => kept.push(k),
        }
    }
    (kept, dropped)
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

fn module_source_exact(
    model: &Model,
    options: &GenerateOptions,
) -> Result<(String, Stats), GenerateError> {
    let layout = ParamLayout::new(options.params, options.drive);
    let n = model.nq();
    let scalar = options.scalar;
    let t = scalar.ident();
    let estimate = estimated_operations(model, layout, options.form);
    if estimate > options.size_budget {
        return Err(GenerateError(format!(
            "model '{}' ({n} DOF, {:?} form) needs at least {estimate} operations (estimated from its structure), over the size budget of {}: \
             lock joints to reduce it, use the recursive form, or raise the budget (Config::size_budget, --size-budget)",
            crate::sanitize::comment(&model.name),
            options.form,
            options.size_budget
        )));
    }
    let policy = options.columns.unwrap_or(match options.form {
        Form::Recursive => Columns::Full,
        Form::Closed => Columns::NonZero,
    });
    let (kept, dropped) = select_columns(model, layout, policy);
    let p = kept.len();
    let sym = build_symbolic(model, layout, options.form, &kept, options.size_budget)?;
    let graph = &sym.graph;
    let y_roots: Vec<Id> = sym.y.iter().flatten().copied().collect();
    let counts = |ids: &[Id]| graph.op_counts(ids);
    let flat =
        |m: &Option<Vec<Vec<Id>>>| m.iter().flatten().flatten().copied().collect::<Vec<Id>>();
    let mut stats = Stats {
        dof: n,
        num_params: p,
        nonzeros: y_roots
            .iter()
            .filter(|&&id| graph.constant(id) != Some(0.0))
            .count(),
        regressor: counts(&y_roots),
        regressor_transpose: counts(&sym.y_transpose_s),
        inverse_dynamics: counts(&sym.tau),
        gravity: counts(&sym.gravity),
        mass_matrix: sym
            .mass_matrix
            .as_ref()
            .map(|_| counts(&flat(&sym.mass_matrix))),
        coriolis: sym.coriolis.as_ref().map(|_| counts(&flat(&sym.coriolis))),
        dropped: dropped.clone(),
        form: options.form,
        ..Stats::default()
    };
    let node_limit = options.size_budget.saturating_mul(NODES_PER_OPERATION);
    let (sl_graph, sl_y) =
        Graph::build_limited(node_limit, || slotine_li_roots(model, layout, &kept))
            .map_err(|nodes| over_budget(model, options.form, nodes, options.size_budget))?;
    let sl_roots: Vec<Id> = sl_y.iter().flatten().copied().collect();
    stats.slotine_li = sl_graph.op_counts(&sl_roots);
    check_representable(model, layout, scalar, &[graph, &sl_graph])?;
    let total = stats.total_operations();
    if total > options.size_budget {
        return Err(GenerateError(format!(
            "model '{}' ({n} DOF, {:?} form) needs {total} operations, over the size budget of {}: \
             lock joints to reduce it, use the recursive form, or raise the budget (Config::size_budget, --size-budget)",
            crate::sanitize::comment(&model.name),
            options.form,
            options.size_budget
        )));
    }

    let emit_options = EmitOptions {
        scalar,
        max_statements_per_fn: options.max_statements_per_fn,
    };
    let arr = |len: TokenStream| quote!(&[#t; #len]);
    let dof_t = arr(quote!(DOF));
    let theta_t = arr(quote!(NUM_PARAMS));
    let op_doc = |c: &OpCounts| {
        format!(
            "\n\n Operation count: {} adds, {} muls, {} negs, {} trig.",
            c.adds, c.muls, c.negs, c.trig
        )
    };
    let vector_outputs = |ids: &[Id], name: &str| -> Vec<Output> {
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
    // Every entry is written: structural zeros as literal zeros.
    let matrix_outputs = |rows: &[Vec<Id>], name: &str| -> Vec<Output> {
        let target = proc_macro2::Ident::new(name, proc_macro2::Span::call_site());
        rows.iter()
            .enumerate()
            .flat_map(|(i, row)| {
                let target = target.clone();
                row.iter().enumerate().map(move |(k, &id)| {
                    let (i, k) = (lit_usize(i), lit_usize(k));
                    Output {
                        target: quote!(#target[#i][#k]),
                        value: id,
                    }
                })
            })
            .collect()
    };
    let form_doc = match options.form {
        Form::Recursive => "thesis Algorithm 2.1",
        Form::Closed => "closed form, Lagrangian route [2.36]",
    };
    let emit = |name: &str,
                doc: String,
                params: TokenStream,
                inputs: &[Input],
                types: &[TokenStream],
                outputs: Vec<Output>| {
        emit::function(
            graph,
            &FunctionSpec {
                name,
                doc,
                params,
                inputs,
                input_types: types,
                prelude: quote!(),
                outputs,
            },
            &emit_options,
        )
    };
    let state = [dof_t.clone(), dof_t.clone(), dof_t.clone()];
    let regressor_fn = emit(
        "regressor",
        format!(
            " The regressor `Y(q, q̇, q̈)` ({form_doc}): `τ = Y θ` for any θ in the layout of\n \
             [`PARAM_NAMES`]. Every entry of `y` is written (structural zeros included).{}",
            op_doc(&stats.regressor)
        ),
        quote!(q: &[#t; DOF], qd: &[#t; DOF], qdd: &[#t; DOF], y: &mut [[#t; NUM_PARAMS]; DOF]),
        &[Input::Q, Input::Qd, Input::Qdd],
        &state,
        matrix_outputs(&sym.y, "y"),
    );
    let slotine_li_fn = emit::function(
        &sl_graph,
        &FunctionSpec {
            name: "slotine_li_regressor",
            doc: format!(
                " The Slotine–Li regressor `Y(q, q̇, q̇_r, q̈_r)`: `Y θ = H q̈_r + C(q, q̇) q̇_r + g`\n \
                 with `Ḣ − 2C` skew-symmetric (digest §5.1), as the original Slotine–Li law\n \
                 [1.32]–[1.36] needs; `q̇_r = q̇` gives `regressor`. Every entry written.{}",
                op_doc(&stats.slotine_li)
            ),
            params: quote!(q: &[#t; DOF], qd: &[#t; DOF], qd_ref: &[#t; DOF], qdd_ref: &[#t; DOF], y: &mut [[#t; NUM_PARAMS]; DOF]),
            inputs: &[Input::Q, Input::Qd, Input::QdRef, Input::QddRef],
            input_types: &[dof_t.clone(), dof_t.clone(), dof_t.clone(), dof_t.clone()],
            prelude: quote!(),
            outputs: matrix_outputs(&sl_y, "y"),
        },
        &emit_options,
    );
    let transpose_fn = emit(
        "regressor_transpose_times",
        format!(
            " The adaptation product `Y(q, q̇, q̈)ᵀ s` (O(n): `s` propagated outward like a\n \
             joint velocity, no `Y` formed), written to every entry of `out`.{}",
            op_doc(&stats.regressor_transpose)
        ),
        quote!(q: &[#t; DOF], qd: &[#t; DOF], qdd: &[#t; DOF], s: &[#t; DOF], out: &mut [#t; NUM_PARAMS]),
        &[Input::Q, Input::Qd, Input::Qdd, Input::S],
        &[dof_t.clone(), dof_t.clone(), dof_t.clone(), dof_t.clone()],
        vector_outputs(&sym.y_transpose_s, "out"),
    );
    let inverse_fn = emit(
        "inverse_dynamics",
        format!(
            " Inverse dynamics `τ = Y(q, q̇, q̈) θ`{}.{}",
            if options.form == Form::Recursive {
                ", computed without forming `Y` (one inward pass of body wrenches)"
            } else {
                ""
            },
            op_doc(&stats.inverse_dynamics)
        ),
        quote!(q: &[#t; DOF], qd: &[#t; DOF], qdd: &[#t; DOF], theta: &[#t; NUM_PARAMS], tau: &mut [#t; DOF]),
        &[Input::Q, Input::Qd, Input::Qdd, Input::Theta],
        &[dof_t.clone(), dof_t.clone(), dof_t.clone(), theta_t.clone()],
        vector_outputs(&sym.tau, "tau"),
    );
    let gravity_fn = emit(
        "gravity",
        format!(
            " Gravity torque `g(q) = Y(q, 0, 0) θ`.{}",
            op_doc(&stats.gravity)
        ),
        quote!(q: &[#t; DOF], theta: &[#t; NUM_PARAMS], g: &mut [#t; DOF]),
        &[Input::Q, Input::Theta],
        &[dof_t.clone(), theta_t.clone()],
        vector_outputs(&sym.gravity, "g"),
    );
    let mass_fn = sym.mass_matrix.as_ref().map(|h| {
        emit(
            "mass_matrix",
            format!(
                " The mass matrix `H(q) = ∂²T/∂q̇²` (symmetric by construction).{}",
                op_doc(stats.mass_matrix.as_ref().expect("closed form"))
            ),
            quote!(q: &[#t; DOF], theta: &[#t; NUM_PARAMS], h: &mut [[#t; DOF]; DOF]),
            &[Input::Q, Input::Theta],
            &[dof_t.clone(), theta_t.clone()],
            matrix_outputs(h, "h"),
        )
    });
    let coriolis_fn = sym.coriolis.as_ref().map(|c| {
        emit(
            "coriolis_matrix",
            format!(
                " The Christoffel Coriolis matrix `C_ij = Σ_k Γ_kij q̇_k`: `C q̇` are the\n \
                 velocity terms and `Ḣ − 2C` is skew-symmetric.{}",
                op_doc(stats.coriolis.as_ref().expect("closed form"))
            ),
            quote!(q: &[#t; DOF], qd: &[#t; DOF], theta: &[#t; NUM_PARAMS], c: &mut [[#t; DOF]; DOF]),
            &[Input::Q, Input::Qd, Input::Theta],
            &[dof_t.clone(), dof_t.clone(), theta_t.clone()],
            matrix_outputs(c, "c"),
        )
    });

    let joint_names = model.coordinate_names();
    let all_names = layout.names(model);
    let all_theta = layout.nominal(model);
    let param_names: Vec<&String> = kept.iter().map(|&k| &all_names[k]).collect();
    let theta: Vec<TokenStream> = kept.iter().map(|&k| scalar.literal(all_theta[k])).collect();
    let gravity: Vec<TokenStream> = model.gravity.iter().map(|&x| scalar.literal(x)).collect();
    let sparsity: Vec<TokenStream> = sym
        .y
        .iter()
        .map(|row| {
            let flags = row.iter().map(|&id| graph.constant(id) != Some(0.0));
            quote!([#(#flags),*])
        })
        .collect();
    let dropped_len = lit_usize(dropped.len());
    let dropped_items: Vec<TokenStream> = dropped
        .iter()
        .map(|d| {
            let (name, reason) = (&d.name, d.reason);
            quote!((#name, #reason))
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
        /// Columns of the full layout left out of this module, and why.
        pub const DROPPED_COLUMNS: [(&str, &str); #dropped_len] = [#(#dropped_items),*];
        #regressor_fn
        #transpose_fn
        #slotine_li_fn
        #inverse_fn
        #gravity_fn
        #mass_fn
        #coriolis_fn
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
        crate::sanitize::comment(&model.name),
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

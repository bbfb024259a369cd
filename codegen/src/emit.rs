//! Emission of straight-line Rust from expression graphs: one `let` per live
//! operation in topological (node) order, no loops, no branches, no heap,
//! constant indices only, trig through `libm`; formatted by `prettyplease`.
//!
//! Functions larger than [`EmitOptions::max_statements_per_fn`] are split
//! into part functions that pass the values crossing a split through a
//! stack array, so no single function grows without bound.

use std::collections::{BTreeMap, BTreeSet};

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::expr::{Graph, Id, Input, Node};

/// The scalar type of the emitted code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ScalarType {
    #[default]
    /// `f64` code (`libm::sin`, `cos`, `sincos`).
    F64,
    /// `f32` code (`libm::sinf`, `cosf`, `sincosf`).
    F32,
}

impl ScalarType {
    /// The Rust type name.
    pub fn ident(self) -> Ident {
        match self {
            ScalarType::F64 => format_ident!("f64"),
            ScalarType::F32 => format_ident!("f32"),
        }
    }

    /// Whether `x` is a finite value of this type (what [`Self::literal`]
    /// can write).
    pub fn represents(self, x: f64) -> bool {
        match self {
            ScalarType::F64 => x.is_finite(),
            ScalarType::F32 => (x as f32).is_finite(),
        }
    }

    /// `x` as a literal of this type (negative values parenthesised); `x`
    /// must be [representable](Self::represents).
    pub fn literal(self, x: f64) -> TokenStream {
        let lit = match self {
            ScalarType::F64 => Literal::f64_unsuffixed(x.abs()),
            ScalarType::F32 => Literal::f32_unsuffixed(x.abs() as f32),
        };
        if x.is_sign_negative() && x != 0.0 {
            quote!((-#lit))
        } else {
            quote!(#lit)
        }
    }

    /// The `libm` function `name` of this type (`sin` or `sinf`).
    pub(crate) fn libm(self, name: &str) -> Ident {
        match self {
            ScalarType::F64 => Ident::new(name, Span::call_site()),
            ScalarType::F32 => format_ident!("{}f", name),
        }
    }
}

/// Where an output value goes, e.g. `y[2][17]` or `tau[0]`.
pub struct Output {
    /// The place written, e.g. `y[2][17]`.
    pub target: TokenStream,
    /// The graph node whose value is written there.
    pub value: Id,
}

/// A function to emit: name, doc text, parameter list and its outputs.
pub struct FunctionSpec<'a> {
    /// The function's name.
    pub name: &'a str,
    /// Its doc comment text (one `#[doc]`).
    pub doc: String,
    /// `q: &[Scalar; DOF]`, …
    pub params: TokenStream,
    /// The input arrays the parameters provide, passed on to part functions.
    pub inputs: &'a [Input],
    /// The input arrays' types, in the order of `inputs`.
    pub input_types: &'a [TokenStream],
    /// One assignment per output entry.
    pub outputs: Vec<Output>,
    /// The order of its statements.
    pub order: StatementOrder,
}

/// The order in which a function's statements are emitted. Both are
/// topological and deterministic; which one the compiler turns into faster
/// code depends on the function's shape (docs/performance.md, "Statement
/// order of the functions of θ").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatementOrder {
    /// Each operation just before its first use, the outputs in turn
    /// (`demand_order`): a matrix of many outputs is stored as it is
    /// finished, so few values stay live.
    Demand,
    /// The order the graph was built in, which is the algorithm's: the
    /// outward pass, each body's wrench, the inward pass. For a torque-like
    /// function (few outputs, each a sum over the whole graph) the demand
    /// order would nest the inward pass inside out from the first output.
    Creation,
}

impl StatementOrder {
    /// The statements computing `roots`, in this order.
    pub(crate) fn statements(self, graph: &Graph, roots: impl IntoIterator<Item = Id>) -> Vec<Id> {
        let mut statements = demand_order(graph, roots);
        if self == StatementOrder::Creation {
            // A node's operands are created before it, so id order is
            // topological.
            statements.sort_unstable();
        }
        statements
    }
}

/// Emission settings.
#[derive(Clone, Copy, Debug)]
pub struct EmitOptions {
    /// The scalar type of the emitted code.
    pub scalar: ScalarType,
    /// Statements per function before it is split into part functions.
    pub max_statements_per_fn: usize,
}

fn value_ident(id: Id) -> Ident {
    format_ident!("v{}", id)
}

fn operand(
    graph: &Graph,
    id: Id,
    scalar: ScalarType,
    slots: &BTreeMap<Id, usize>,
    local: bool,
) -> TokenStream {
    match graph.node(id) {
        Node::Const(bits) => scalar.literal(f64::from_bits(bits)),
        Node::Input(kind, i) => {
            let name = format_ident!("{}", kind.name());
            let i = Literal::usize_unsuffixed(i as usize);
            quote!(#name[#i])
        }
        _ if local => {
            let v = value_ident(id);
            quote!(#v)
        }
        _ => {
            let k = Literal::usize_unsuffixed(slots[&id]);
            quote!(scratch[#k])
        }
    }
}

fn expression(
    graph: &Graph,
    id: Id,
    scalar: ScalarType,
    arg: impl Fn(Id) -> TokenStream,
) -> TokenStream {
    match graph.node(id) {
        Node::Add(a, b) => {
            let (a, b) = (arg(a), arg(b));
            quote!(#a + #b)
        }
        Node::Sub(a, b) => {
            let (a, b) = (arg(a), arg(b));
            quote!(#a - #b)
        }
        Node::Mul(a, b) => {
            let (a, b) = (arg(a), arg(b));
            quote!(#a * #b)
        }
        Node::Neg(a) => {
            let a = arg(a);
            quote!(-#a)
        }
        Node::Sin(a) => {
            let f = scalar.libm("sin");
            let a = arg(a);
            quote!(libm::#f(#a))
        }
        Node::Cos(a) => {
            let f = scalar.libm("cos");
            let a = arg(a);
            quote!(libm::#f(#a))
        }
        Node::Sign(a) => {
            let a = arg(a);
            quote!(sign(#a))
        }
        Node::Const(_) | Node::Input(..) => unreachable!("leaves are not statements"),
    }
}

/// The operations the outputs need, each placed just before its first use
/// when the outputs are written in order (post-order from each output in
/// turn). Short live ranges keep register pressure low in the emitted code;
/// the order is still topological and deterministic.
pub(crate) fn demand_order(graph: &Graph, roots: impl IntoIterator<Item = Id>) -> Vec<Id> {
    let mut placed = vec![false; graph.len()];
    let mut order = Vec::new();
    for root in roots {
        let mut stack: Vec<(Id, bool)> = vec![(root, false)];
        while let Some((id, expanded)) = stack.pop() {
            if placed[id as usize] {
                continue;
            }
            let node = graph.node(id);
            if matches!(node, Node::Const(_) | Node::Input(..)) {
                placed[id as usize] = true;
                continue;
            }
            if expanded {
                placed[id as usize] = true;
                order.push(id);
                continue;
            }
            stack.push((id, true));
            // Reversed: the stack then places the first operand first.
            for a in node.operands().rev() {
                if !placed[a as usize] {
                    stack.push((a, false));
                }
            }
        }
    }
    order
}

/// `sin x` and `cos x` that are both computed (in the same part) become one
/// `libm::sincos` call: maps the first of each pair (in statement order) to
/// the second.
fn sincos_pairs(graph: &Graph, statements: &[Id], part: impl Fn(Id) -> usize) -> BTreeMap<Id, Id> {
    let position: BTreeMap<Id, usize> = statements
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k))
        .collect();
    let set = &position;
    let mut pairs = BTreeMap::new();
    for &id in statements {
        if let Node::Sin(x) = graph.node(id)
            && let Some(c) = graph.find(Node::Cos(x))
            && set.contains_key(&c)
            && part(id) == part(c)
        {
            let (first, second) = if position[&id] < position[&c] {
                (id, c)
            } else {
                (c, id)
            };
            pairs.insert(first, second);
        }
    }
    pairs
}

/// The `let` statement(s) of one node: a sin/cos pair is one `sincos`.
fn statement(
    graph: &Graph,
    id: Id,
    scalar: ScalarType,
    pairs: &BTreeMap<Id, Id>,
    arg: impl Fn(Id) -> TokenStream,
) -> Option<TokenStream> {
    if pairs.values().any(|&second| second == id) {
        return None;
    }
    let v = value_ident(id);
    if let Some(&second) = pairs.get(&id) {
        let w = value_ident(second);
        let f = scalar.libm("sincos");
        let (Node::Sin(x) | Node::Cos(x)) = graph.node(id) else {
            unreachable!("pairs hold sin and cos nodes")
        };
        let x = arg(x);
        let (sin, cos) = if matches!(graph.node(id), Node::Sin(_)) {
            (v, w)
        } else {
            (w, v)
        };
        return Some(quote!(let (#sin, #cos) = libm::#f(#x);));
    }
    let e = expression(graph, id, scalar, arg);
    Some(quote!(let #v = #e;))
}

/// Where each output (by index) is stored in a function body: outputs that
/// are constants or inputs first, every other one right after the statement
/// computing its value, so that no finished value stays live (and spilled)
/// to the end of the body. The stored values do not change, only the order.
pub(crate) struct StoreSchedule {
    pub(crate) leading: Vec<usize>,
    after: BTreeMap<Id, Vec<usize>>,
}

impl StoreSchedule {
    pub(crate) fn new(statements: &[Id], values: &[Id]) -> Self {
        let computed: BTreeSet<Id> = statements.iter().copied().collect();
        let mut leading = Vec::new();
        let mut after: BTreeMap<Id, Vec<usize>> = BTreeMap::new();
        for (k, value) in values.iter().enumerate() {
            if computed.contains(value) {
                after.entry(*value).or_default().push(k);
            } else {
                leading.push(k);
            }
        }
        Self { leading, after }
    }

    /// The outputs stored right after `statement`.
    pub(crate) fn after(&self, statement: Id) -> impl Iterator<Item = usize> + '_ {
        self.after.get(&statement).into_iter().flatten().copied()
    }
}

/// Emits one function (and its part functions when it is split).
pub fn function(graph: &Graph, spec: &FunctionSpec<'_>, options: &EmitOptions) -> TokenStream {
    let statements = spec
        .order
        .statements(graph, spec.outputs.iter().map(|o| o.value));
    let chunk = options.max_statements_per_fn.max(1);
    if statements.len() <= chunk {
        single_function(graph, spec, options.scalar, &statements)
    } else {
        split_function(graph, spec, options.scalar, &statements, chunk)
    }
}

/// One straight-line function: each output is stored right after the
/// statement that computes it (constants and inputs first).
fn single_function(
    graph: &Graph,
    spec: &FunctionSpec<'_>,
    scalar: ScalarType,
    statements: &[Id],
) -> TokenStream {
    let (name, doc, params) = (format_ident!("{}", spec.name), &spec.doc, &spec.params);
    let pairs = sincos_pairs(graph, statements, |_| 0);
    let write = |o: &Output| {
        let target = &o.target;
        let value = operand(graph, o.value, scalar, &BTreeMap::new(), true);
        quote!(#target = #value;)
    };
    let values: Vec<Id> = spec.outputs.iter().map(|o| o.value).collect();
    let schedule = StoreSchedule::new(statements, &values);
    let placed: Vec<TokenStream> = schedule
        .leading
        .iter()
        .map(|&k| write(&spec.outputs[k]))
        .collect();
    let body = statements.iter().map(|&id| {
        let computed = statement(graph, id, scalar, &pairs, |a| {
            operand(graph, a, scalar, &BTreeMap::new(), true)
        });
        let writes = schedule.after(id).map(|k| write(&spec.outputs[k]));
        quote!(#computed #(#writes)*)
    });
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, unused_parens, clippy::all)]
        pub fn #name(#params) {
            #(#placed)*
            #(#body)*
        }
    }
}

/// The scratch slot of every value used outside its part, and of every
/// output (`part_of` maps each statement to its part).
fn scratch_slots(
    graph: &Graph,
    spec: &FunctionSpec<'_>,
    statements: &[Id],
    part_of: &BTreeMap<Id, usize>,
) -> BTreeMap<Id, usize> {
    let mut slots: BTreeMap<Id, usize> = BTreeMap::new();
    let mut need_slot = |id: Id| {
        if part_of.contains_key(&id) && !slots.contains_key(&id) {
            let k = slots.len();
            slots.insert(id, k);
        }
    };
    for &id in statements {
        for a in graph.node(id).operands() {
            if part_of.get(&a).is_some_and(|&p| p != part_of[&id]) {
                need_slot(a);
            }
        }
    }
    for o in &spec.outputs {
        need_slot(o.value);
    }
    slots
}

/// What the parts of one split function share: which part computes each
/// statement, the scratch slots of the values that cross a split, and the
/// `sincos` pairs.
struct Split<'s, 'a> {
    graph: &'s Graph,
    spec: &'s FunctionSpec<'a>,
    scalar: ScalarType,
    part_of: BTreeMap<Id, usize>,
    slots: BTreeMap<Id, usize>,
    pairs: BTreeMap<Id, Id>,
}

impl Split<'_, '_> {
    /// The `#[inline(never)]` function of part `p` (of `parts`), computing
    /// the statements `mine` and storing those others need in `scratch`.
    fn part_function(&self, p: usize, parts: usize, mine: &[Id]) -> TokenStream {
        let (graph, scalar) = (self.graph, self.scalar);
        let part_name = format_ident!("{}_part{}", self.spec.name, p);
        let lets = mine.iter().map(|&id| {
            let v = value_ident(id);
            let stmt = statement(graph, id, scalar, &self.pairs, |a| {
                let local = self.part_of.get(&a).is_none_or(|&q| q == p);
                operand(graph, a, scalar, &self.slots, local)
            });
            let store = self.slots.get(&id).map(|&k| {
                let k = Literal::usize_unsuffixed(k);
                quote!(scratch[#k] = #v;)
            });
            quote!(#stmt #store)
        });
        let part_doc = format!("Part {} of {} of [`{}`].", p + 1, parts, self.spec.name);
        let (inputs, input_types) = (self.input_idents(), self.spec.input_types);
        let (t, scratch_len) = (scalar.ident(), self.scratch_len());
        quote! {
            #[doc = #part_doc]
            #[allow(unused_variables, unused_parens, clippy::all)]
            #[inline(never)]
            fn #part_name(#(#inputs: #input_types,)* scratch: &mut [#t; #scratch_len]) {
                #(#lets)*
            }
        }
    }

    fn input_idents(&self) -> Vec<Ident> {
        let inputs = self.spec.inputs.iter();
        inputs.map(|i| format_ident!("{}", i.name())).collect()
    }

    fn scratch_len(&self) -> Literal {
        Literal::usize_unsuffixed(self.slots.len().max(1))
    }
}

/// A function split into parts of `chunk` statements (each its own
/// `#[inline(never)]` function, so that no single function grows without
/// bound), passing the values that cross a split through a scratch array.
fn split_function(
    graph: &Graph,
    spec: &FunctionSpec<'_>,
    scalar: ScalarType,
    statements: &[Id],
    chunk: usize,
) -> TokenStream {
    let part_of: BTreeMap<Id, usize> = statements
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k / chunk))
        .collect();
    let split = Split {
        graph,
        spec,
        scalar,
        slots: scratch_slots(graph, spec, statements, &part_of),
        pairs: sincos_pairs(graph, statements, |id| part_of[&id]),
        part_of,
    };
    let parts = statements.len().div_ceil(chunk);
    let inputs = split.input_idents();
    let part_fns = statements.chunks(chunk).enumerate();
    let part_fns: Vec<TokenStream> = part_fns
        .map(|(p, mine)| split.part_function(p, parts, mine))
        .collect();
    let calls = (0..parts).map(|p| {
        let part_name = format_ident!("{}_part{}", spec.name, p);
        quote!(#part_name(#(#inputs,)* &mut scratch);)
    });
    let writes = spec.outputs.iter().map(|o| {
        let target = &o.target;
        let value = operand(graph, o.value, scalar, &split.slots, false);
        quote!(#target = #value;)
    });
    let (name, doc, params) = (format_ident!("{}", spec.name), &spec.doc, &spec.params);
    let (zero, scratch_len) = (scalar.literal(0.0), split.scratch_len());
    quote! {
        #[doc = #doc]
        #[allow(unused_variables, unused_parens, clippy::all)]
        pub fn #name(#params) {
            let mut scratch = [#zero; #scratch_len];
            #(#calls)*
            #(#writes)*
        }
        #(#part_fns)*
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `out[0] = sin q0 · cos q0 + q1`, `out[1] = q1 · q1`.
    fn small_graph() -> (Graph, Vec<Id>) {
        let mut g = Graph::default();
        let q0 = g.input(Input::Q, 0);
        let q1 = g.input(Input::Q, 1);
        let s = g.sin(q0);
        let c = g.cos(q0);
        let p = g.mul(s, c);
        let a = g.add(p, q1);
        let b = g.mul(q1, q1);
        (g, vec![a, b])
    }

    fn emitted(max_statements_per_fn: usize) -> String {
        let (g, ids) = small_graph();
        let outputs = ids
            .iter()
            .enumerate()
            .map(|(i, &value)| {
                let i = Literal::usize_unsuffixed(i);
                Output {
                    target: quote!(out[#i]),
                    value,
                }
            })
            .collect();
        let ty = quote!(&[f64; 2]);
        let tokens = function(
            &g,
            &FunctionSpec {
                name: "small",
                doc: " A test.".into(),
                params: quote!(q: &[f64; 2], out: &mut [f64; 2]),
                inputs: &[Input::Q],
                input_types: std::slice::from_ref(&ty),
                outputs,
                order: StatementOrder::Demand,
            },
            &EmitOptions {
                scalar: ScalarType::F64,
                max_statements_per_fn,
            },
        );
        prettyplease::unparse(&syn::parse2(tokens).expect("emitted code parses"))
    }

    #[test]
    fn sin_and_cos_of_one_angle_are_one_sincos() {
        let text = emitted(100);
        assert_eq!(text.matches("libm::sincos(q[0])").count(), 1, "{text}");
        assert!(
            !text.contains("libm::sin(") && !text.contains("for "),
            "{text}"
        );
        assert!(
            text.contains("out[0] =") && text.contains("out[1] ="),
            "{text}"
        );
    }

    /// Every operand of a statement is a leaf or an earlier statement.
    fn topological(graph: &Graph, statements: &[Id]) -> bool {
        let mut done = BTreeSet::new();
        statements.iter().all(|&id| {
            let ready = graph.node(id).operands().all(|a| {
                matches!(graph.node(a), Node::Const(_) | Node::Input(..)) || done.contains(&a)
            });
            done.insert(id);
            ready
        })
    }

    #[test]
    fn both_statement_orders_are_topological_and_compute_the_same_statements() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/puma560.toml");
        let model = crate::load_model(path, &crate::LoadOptions::default())
            .expect("the shipped PUMA loads")
            .rigid_only();
        let layout = crate::params::ParamLayout::new(crate::ParamKind::Ten, false);
        let (raw, tau) = crate::symbolic::symbolic_inverse_dynamics(&model, layout, false);
        let merged = crate::identities::simplify(
            &raw,
            std::slice::from_ref(&tau),
            crate::identities::Signs::Built,
        );
        let roots = merged.vector(&tau);
        let demand = StatementOrder::Demand.statements(&merged.graph, roots.iter().copied());
        let creation = StatementOrder::Creation.statements(&merged.graph, roots.iter().copied());
        assert!(topological(&merged.graph, &demand));
        assert!(topological(&merged.graph, &creation));
        assert_ne!(demand, creation, "the orders differ on a real torque graph");
        // The `_with_trig` function is emitted from a copy of the graph with
        // the joint trigonometry as inputs: its id order must stay topological.
        let (trig_graph, trig_roots) = merged.graph.with_trig_inputs(&roots);
        let trig_creation = StatementOrder::Creation.statements(&trig_graph, trig_roots);
        assert!(topological(&trig_graph, &trig_creation));
        let (mut a, mut b) = (demand, creation.clone());
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
        assert_eq!(b, creation);
    }

    #[test]
    fn large_functions_split_into_parts() {
        let text = emitted(1);
        assert!(
            text.contains("fn small_part0(") && text.contains("scratch"),
            "{text}"
        );
    }

    #[test]
    fn literals_parenthesise_negatives_and_check_range() {
        assert_eq!(ScalarType::F64.literal(-2.5).to_string(), "(- 2.5)");
        assert!(ScalarType::F64.represents(1e300));
        assert!(!ScalarType::F32.represents(1e300));
        assert!(!ScalarType::F64.represents(f64::NAN));
    }
}

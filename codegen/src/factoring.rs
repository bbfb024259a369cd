//! Factoring common factors out of sums of products (beyond the thesis; a
//! lever of issue 12's expression-level simplification and of issue 13's
//! operation count).
//!
//! Algorithm 2.1 contracts each body's regressor columns with θ
//! ([2.87]–[2.106]) and rotates the sums back through the joints, so the
//! graph holds sums like `θ₁₇·a − θ₁₈·a` and `c·(θ₁₉·u) + s·(θ₁₉·v)`: one
//! multiplication more than `(θ₁₇ − θ₁₈)·a` and `θ₁₉·(c·u + s·v)`. The rules
//! of [`crate::expr`] look at one node at a time and cannot see them.
//!
//! Here every maximal sum of products is read as one linear form: a node
//! used exactly once, by a sum, difference or negation, is part of its
//! consumer's form, and a product used once by a sum or product is a term
//! whose factors are flattened the same way. A node used more than once (or
//! an output) stays a leaf, so nothing is computed twice and every output
//! group computes no more than before. Like terms are combined, then the
//! factor shared by most terms is taken out, repeatedly (greedy, ties to
//! the earliest node, so the output is deterministic); a product of `k`
//! factors shared by `j` terms saves `j − 1` multiplications. The remaining
//! sums and products are built as balanced trees by dependency depth
//! (Huffman order), which keeps the critical path short.
//!
//! Signs are carried, not built (issue 12's sign propagation): a form whose
//! terms are the negation of an earlier form's (`a − b` beside `b − a`,
//! which a model's rotations make often) is that form negated, and a
//! negated value (that, `−x`, or a product with a negative coefficient)
//! reaches its consumers as a node and a sign, which their forms absorb
//! into their coefficients; only an output or an operand of `sin`, `cos`
//! or `sign` is negated by an operation. A sum that contains an earlier
//! two-term form, or its negation, among its terms uses it (`x + (a − b)`
//! beside `b − a` is `x − (b − a)`).
//!
//! The rewrite is exact in real arithmetic; in floating point it
//! reassociates, so results change by rounding only (the generated code is
//! checked against Newton–Euler like any other, tests/generated.rs).

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap, HashMap};

use crate::expr::{Graph, Id, Node};
use crate::identities::Merged;

/// One product of a linear form: `coefficient · Π factors` (factors are
/// ids of the rebuilt graph, ascending).
#[derive(Clone, Debug)]
struct Term {
    coefficient: f64,
    factors: Vec<Id>,
}

/// A value of the rebuilt graph: a node, or the node negated without an
/// operation (its consumers absorb the sign).
#[derive(Clone, Copy, Debug, Default)]
struct Signed {
    id: Id,
    negative: bool,
}

impl Signed {
    fn positive(id: Id) -> Signed {
        Signed {
            id,
            negative: false,
        }
    }

    fn negated(self) -> Signed {
        Signed {
            negative: !self.negative,
            ..self
        }
    }

    /// `±1`, the sign as a coefficient.
    fn sign(self) -> f64 {
        if self.negative { -1.0 } else { 1.0 }
    }
}

/// A form's like-combined terms, ordered by factors, coefficients as bits:
/// what identifies a form, and, negated, the form it is the negation of.
type FormKey = Vec<(Vec<Id>, u64)>;

/// What may be taken out of several terms: a node or a constant magnitude.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Factor {
    Node(Id),
    Magnitude(u64),
}

/// `graph` with the sums of products reachable from `groups` factored
/// (module documentation), signs built where they arise.
pub fn factor_sums(graph: &Graph, groups: &[Vec<Id>]) -> Merged {
    factor_sums_carrying(graph, groups, &vec![false; graph.len()])
}

/// [`factor_sums`] with the signs carried (module documentation) wherever
/// that costs no group of outputs an operation: where a group would cost
/// more, the signs of every node it depends on are built instead, until none
/// does. A group none of whose nodes carries a sign is built as
/// [`factor_sums`] builds it, so each round adds a group and the rounds end
/// within one per group (the plain graph, should they not).
pub fn factor_sums_with_signs(graph: &Graph, groups: &[Vec<Id>]) -> Merged {
    let plain = factor_sums(graph, groups);
    let cost =
        |merged: &Merged, group: &[Id]| merged.graph.op_counts(&merged.vector(group)).total();
    let plain_costs: Vec<usize> = groups.iter().map(|g| cost(&plain, g)).collect();
    let mut signs = vec![true; graph.len()];
    for _ in 0..=groups.len() {
        let carried = factor_sums_carrying(graph, groups, &signs);
        let worse: Vec<&Vec<Id>> = groups
            .iter()
            .zip(&plain_costs)
            .filter(|&(g, &c)| cost(&carried, g) > c)
            .map(|(g, _)| g)
            .collect();
        if worse.is_empty() {
            return carried;
        }
        for group in worse {
            for (id, live) in graph.live(group).into_iter().enumerate() {
                signs[id] &= !live;
            }
        }
    }
    plain
}

/// The factored graph, signs carried from the nodes where `signs` holds.
fn factor_sums_carrying(graph: &Graph, groups: &[Vec<Id>], signs: &[bool]) -> Merged {
    let roots: Vec<Id> = groups.concat();
    let absorbed = absorbed_nodes(graph, &roots);
    let live = graph.live(&roots);
    let mut sign_free = sign_free_nodes(graph, &absorbed, &live, &roots);
    sign_free
        .iter_mut()
        .zip(signs)
        .for_each(|(free, &s)| *free &= s);
    let mut builder = Builder {
        old: graph,
        absorbed: &absorbed,
        signs,
        sign_free: &sign_free,
        new: Graph::default(),
        map: vec![Signed::default(); graph.len()],
        depth: Vec::new(),
        forms: HashMap::new(),
    };
    let rebuilt: Vec<usize> = (0..graph.len())
        .filter(|&id| live[id] && !absorbed[id])
        .collect();
    for &id in &rebuilt {
        builder.map[id] = builder.rebuild(id as Id);
    }
    let mut map = vec![0; graph.len()];
    for id in rebuilt {
        map[id] = builder.materialized(builder.map[id]);
    }
    Merged::from_parts(builder.new, map)
}

/// For each node: whether it is part of its single consumer's linear form
/// (a sum-like node in a sum-like one, a product in a sum or a product).
fn absorbed_nodes(graph: &Graph, roots: &[Id]) -> Vec<bool> {
    let live = graph.live(roots);
    let mut uses = vec![0_u32; graph.len()];
    let mut consumer: Vec<Option<Id>> = vec![None; graph.len()];
    for &root in roots {
        uses[root as usize] += 2;
    }
    for id in (0..graph.len()).filter(|&id| live[id]) {
        for operand in graph.node(id as Id).operands() {
            uses[operand as usize] += 1;
            consumer[operand as usize] = Some(id as Id);
        }
    }
    (0..graph.len())
        .map(|id| {
            let Some(parent) = consumer[id].filter(|_| uses[id] == 1) else {
                return false;
            };
            let sum_like = |n: Node| matches!(n, Node::Add(..) | Node::Sub(..) | Node::Neg(_));
            match graph.node(id as Id) {
                Node::Mul(..) => sum_like(graph.node(parent)) || is_mul(graph.node(parent)),
                n if sum_like(n) => sum_like(graph.node(parent)),
                _ => false,
            }
        })
        .collect()
}

/// For each live node kept as a leaf: whether its value can reach every
/// consumer negated at no cost. A sum of two or more terms absorbs the sign
/// into a coefficient; a single-term form (a product, a negation) passes it
/// on to its own consumers; an output or an operand of `sin`, `cos` or
/// `sign` needs the operation.
fn sign_free_nodes(graph: &Graph, absorbed: &[bool], live: &[bool], roots: &[Id]) -> Vec<bool> {
    let mut free = vec![true; graph.len()];
    roots.iter().for_each(|&r| free[r as usize] = false);
    for id in (0..graph.len())
        .rev()
        .filter(|&id| live[id] && !absorbed[id])
    {
        let node = graph.node(id as Id);
        if !matches!(
            node,
            Node::Add(..) | Node::Sub(..) | Node::Neg(_) | Node::Mul(..)
        ) {
            node.operands().for_each(|o| free[o as usize] = false);
            continue;
        }
        let leaves = form_leaves(graph, absorbed, id as Id);
        if leaves.terms == 1 && !free[id] {
            leaves.ids.iter().for_each(|&o| free[o as usize] = false);
        }
    }
    free
}

/// The leaves of the form of old node `root` and its number of terms.
struct FormLeaves {
    ids: Vec<Id>,
    terms: usize,
}

/// [`FormLeaves`] of `root`, walked as [`Builder::collect_terms`] does.
fn form_leaves(graph: &Graph, absorbed: &[bool], root: Id) -> FormLeaves {
    let mut leaves = FormLeaves {
        ids: Vec::new(),
        terms: 0,
    };
    let mut stack = vec![(root, true)];
    while let Some((id, in_sum)) = stack.pop() {
        let expand = id == root || absorbed[id as usize];
        match graph.node(id) {
            Node::Add(a, b) | Node::Sub(a, b) if expand && in_sum => {
                stack.extend([(a, true), (b, true)])
            }
            Node::Neg(a) if expand && in_sum => stack.push((a, true)),
            Node::Mul(a, b) if expand => {
                leaves.terms += usize::from(in_sum);
                stack.extend([(a, false), (b, false)]);
            }
            _ => {
                leaves.terms += usize::from(in_sum);
                if graph.constant(id).is_none() {
                    leaves.ids.push(id);
                }
            }
        }
    }
    leaves
}

fn is_mul(node: Node) -> bool {
    matches!(node, Node::Mul(..))
}

/// The rebuild of one graph into another, node by node in id order.
struct Builder<'a> {
    old: &'a Graph,
    absorbed: &'a [bool],
    /// Whether each old node's form carries signs: looks up the forms it
    /// is the negation of and leaves its inner factored sums signed.
    signs: &'a [bool],
    /// Whether each old node's value may reach its consumers negated
    /// ([`sign_free_nodes`], where `signs` holds); the others are built as
    /// themselves.
    sign_free: &'a [bool],
    new: Graph,
    /// New value of each old node that is not absorbed (operands first).
    map: Vec<Signed>,
    /// Dependency depth of each new node (extended as nodes are added).
    depth: Vec<u32>,
    /// The value of each form built so far, by its key.
    forms: HashMap<FormKey, Signed>,
}

impl Builder<'_> {
    /// The new value of old node `id` (not absorbed).
    fn rebuild(&mut self, id: Id) -> Signed {
        let node = self.old.node(id);
        // The operand of `sin`, `cos` or `sign`, negated by an operation
        // if it is carried negated.
        let mut operand = |a: Id| self.materialized(self.map[a as usize]);
        let id = match node {
            Node::Add(..) | Node::Sub(..) | Node::Neg(_) | Node::Mul(..) => {
                let mut terms = Vec::new();
                self.collect_terms(id, &mut terms);
                let (signs, free) = (self.signs[id as usize], self.sign_free[id as usize]);
                let value = self.form(terms, signs, free);
                return if free {
                    value
                } else {
                    Signed::positive(self.materialized(value))
                };
            }
            Node::Const(bits) => self.new.constant_node(f64::from_bits(bits)),
            Node::Input(kind, index) => self.new.input(kind, index),
            Node::Sin(a) => {
                let a = operand(a);
                self.new.sin(a)
            }
            Node::Cos(a) => {
                let a = operand(a);
                self.new.cos(a)
            }
            Node::Sign(a) => {
                let a = operand(a);
                self.new.sign(a)
            }
        };
        Signed::positive(id)
    }

    /// The node of `value`, negated by an operation if it must be.
    fn materialized(&mut self, value: Signed) -> Id {
        if value.negative {
            self.new.neg(value.id)
        } else {
            value.id
        }
    }

    /// The terms of the linear form of old node `root`, depth first with
    /// the operands in order (the order decides ties), without recursion: a
    /// model's sums can be long chains.
    fn collect_terms(&self, root: Id, terms: &mut Vec<Term>) {
        let part = |o: Id| self.absorbed[o as usize];
        let mut stack = vec![(root, 1.0, true)];
        while let Some((id, sign, expand)) = stack.pop() {
            if !expand {
                terms.push(self.leaf_term(id, sign));
                continue;
            }
            match self.old.node(id) {
                Node::Add(a, b) => stack.extend([(b, sign, part(b)), (a, sign, part(a))]),
                Node::Sub(a, b) => stack.extend([(b, -sign, part(b)), (a, sign, part(a))]),
                Node::Neg(a) => stack.push((a, -sign, part(a))),
                Node::Mul(..) => terms.push(self.product_term(id, sign)),
                _ => terms.push(self.leaf_term(id, sign)),
            }
        }
    }

    /// `sign ·` the product old node `root` as one term, its single-use
    /// products flattened into it (in operand order, without recursion).
    fn product_term(&self, root: Id, sign: f64) -> Term {
        let mut term = Term {
            coefficient: sign,
            factors: Vec::new(),
        };
        let mut stack = vec![root];
        while let Some(id) = stack.pop() {
            let flatten = id == root || (self.absorbed[id as usize] && is_mul(self.old.node(id)));
            if flatten {
                stack.extend(self.old.node(id).operands().rev());
            } else if let Some(c) = self.old.constant(id) {
                term.coefficient *= c;
            } else {
                let value = self.map[id as usize];
                term.coefficient *= value.sign();
                term.factors.push(value.id);
            }
        }
        term.factors.sort_unstable();
        term
    }

    /// `sign ·` the value of old node `id`, which is built already.
    fn leaf_term(&self, id: Id, sign: f64) -> Term {
        match self.old.constant(id) {
            Some(c) => Term {
                coefficient: sign * c,
                factors: Vec::new(),
            },
            None => {
                let value = self.map[id as usize];
                Term {
                    coefficient: sign * value.sign(),
                    factors: vec![value.id],
                }
            }
        }
    }

    /// The sum of `terms`, with like terms combined and shared factors
    /// taken out greedily; with `signs`, the negation of an earlier form
    /// where it is one and `may_negate`.
    fn form(&mut self, terms: Vec<Term>, signs: bool, may_negate: bool) -> Signed {
        let terms = combine_like_terms(terms);
        if !signs {
            return self.factored(terms, false);
        }
        let key = form_key(&terms, 1.0);
        if let Some(&value) = self.forms.get(&key) {
            return value;
        }
        if may_negate && let Some(&value) = self.forms.get(&form_key(&terms, -1.0)) {
            return value.negated();
        }
        let terms = self.with_built_pairs(terms);
        let value = self.factored(terms, true);
        self.forms.insert(key, value);
        value
    }

    /// `terms` with every pair that is an earlier two-term form, or its
    /// negation, replaced by that form's value (`x + (a − b)` beside a
    /// built `b − a` is `x − (b − a)`: one addition fewer). Forms of at
    /// most [`PAIRED_TERMS`] terms only: the search is quadratic.
    fn with_built_pairs(&self, mut terms: Vec<Term>) -> Vec<Term> {
        if terms.len() > PAIRED_TERMS {
            return terms;
        }
        while let Some((i, j, term)) = self.built_pair(&terms) {
            terms.remove(j);
            terms[i] = term;
        }
        terms
    }

    /// The first pair of `terms` (`i < j`) that is a built form or its
    /// negation, with the term that replaces it.
    fn built_pair(&self, terms: &[Term]) -> Option<(usize, usize, Term)> {
        for j in 1..terms.len() {
            for i in 0..j {
                let pair = [terms[i].clone(), terms[j].clone()];
                for sign in [1.0, -1.0] {
                    if let Some(&value) = self.forms.get(&form_key(&pair, sign)) {
                        let term = Term {
                            coefficient: sign * value.sign(),
                            factors: vec![value.id],
                        };
                        return Some((i, j, term));
                    }
                }
            }
        }
        None
    }

    /// The sum of `terms` (like terms combined) with shared factors taken
    /// out greedily, the inner sums' signs carried with `signs`.
    fn factored(&mut self, mut terms: Vec<Term>, signs: bool) -> Signed {
        while let Some(factor) = most_shared_factor(&terms) {
            let (with, rest): (Vec<Term>, Vec<Term>) =
                terms.into_iter().partition(|t| contains(t, factor));
            let inner = with.into_iter().map(|t| without(t, factor)).collect();
            let mut inner = self.form(inner, signs, signs);
            if !signs {
                inner = Signed::positive(self.materialized(inner));
            }
            let factor_id = match factor {
                Factor::Node(id) => id,
                Factor::Magnitude(bits) => self.new.constant_node(f64::from_bits(bits)),
            };
            let product = self.new.mul(factor_id, inner.id);
            terms = rest;
            terms.push(Term {
                coefficient: inner.sign(),
                factors: vec![product],
            });
        }
        self.sum(terms)
    }

    /// `Σ terms` as a balanced tree by depth, each term a balanced product.
    fn sum(&mut self, terms: Vec<Term>) -> Signed {
        let mut signed: Vec<(Id, bool)> = terms
            .into_iter()
            .map(|t| {
                let negative = t.coefficient < 0.0;
                let mut factors = t.factors;
                if t.coefficient.abs() != 1.0 || factors.is_empty() {
                    factors.push(self.new.constant_node(t.coefficient.abs()));
                }
                (self.product(factors), negative)
            })
            .collect();
        if signed.is_empty() {
            return Signed::positive(self.new.constant_node(0.0));
        }
        let all_negative = signed.iter().all(|&(_, negative)| negative);
        if all_negative {
            signed.iter_mut().for_each(|t| t.1 = false);
        }
        Signed {
            id: self.signed_sum(signed),
            negative: all_negative,
        }
    }

    /// `Σ ±terms` (at least one positive) combined shallowest first.
    fn signed_sum(&mut self, terms: Vec<(Id, bool)>) -> Id {
        let (sum, _) = self.shallowest_first(terms, |g, (a, a_negative), (b, b_negative)| {
            match (a_negative, b_negative) {
                (false, false) => (g.add(a, b), false),
                (true, true) => (g.add(a, b), true),
                (false, true) => (g.sub(a, b), false),
                (true, false) => (g.sub(b, a), false),
            }
        });
        sum
    }

    /// `Π factors` combined shallowest first.
    fn product(&mut self, factors: Vec<Id>) -> Id {
        let items = factors.into_iter().map(|id| (id, ())).collect();
        self.shallowest_first(items, |g, (a, ()), (b, ())| (g.mul(a, b), ()))
            .0
    }

    /// `items` (at least one) joined two at a time, the two shallowest by
    /// dependency depth first (ties to the smaller id), as a Huffman tree:
    /// the shortest critical path for the operations given.
    fn shallowest_first<T: Copy + Ord>(
        &mut self,
        items: Vec<(Id, T)>,
        join: impl Fn(&mut Graph, (Id, T), (Id, T)) -> (Id, T),
    ) -> (Id, T) {
        let mut heap: BinaryHeap<Reverse<(u32, Id, T)>> = items
            .into_iter()
            .map(|(id, tag)| Reverse((self.depth_of(id), id, tag)))
            .collect();
        loop {
            let Reverse((_, a, a_tag)) = heap.pop().expect("at least one item");
            let Some(Reverse((_, b, b_tag))) = heap.pop() else {
                return (a, a_tag);
            };
            let (id, tag) = join(&mut self.new, (a, a_tag), (b, b_tag));
            heap.push(Reverse((self.depth_of(id), id, tag)));
        }
    }

    /// The dependency depth of new node `id` (0 for inputs and constants).
    fn depth_of(&mut self, id: Id) -> u32 {
        for next in self.depth.len()..self.new.len() {
            let node = self.new.node(next as Id);
            let below = node
                .operands()
                .map(|o| self.depth[o as usize])
                .max()
                .unwrap_or(0);
            let own = u32::from(!matches!(node, Node::Const(_) | Node::Input(..)));
            self.depth.push(below + own);
        }
        self.depth[id as usize]
    }
}

/// The most terms a form may have for [`Builder::with_built_pairs`] to look
/// for built pairs in it.
const PAIRED_TERMS: usize = 16;

/// The key of the form `sign · Σ terms` (`terms` like-combined).
fn form_key(terms: &[Term], sign: f64) -> FormKey {
    let mut key: FormKey = terms
        .iter()
        .map(|t| (t.factors.clone(), (sign * t.coefficient).to_bits()))
        .collect();
    key.sort_unstable();
    key
}

/// `terms` with equal factor lists merged (coefficients added) and zero
/// terms dropped, in first-appearance order.
fn combine_like_terms(terms: Vec<Term>) -> Vec<Term> {
    let mut combined: Vec<Term> = Vec::with_capacity(terms.len());
    let mut index: BTreeMap<Vec<Id>, usize> = BTreeMap::new();
    for term in terms {
        match index.get(&term.factors) {
            Some(&k) => combined[k].coefficient += term.coefficient,
            None => {
                index.insert(term.factors.clone(), combined.len());
                combined.push(term);
            }
        }
    }
    combined.retain(|t| t.coefficient != 0.0);
    combined
}

/// The factor in most terms, if one is in at least two (ties: the
/// smallest).
fn most_shared_factor(terms: &[Term]) -> Option<Factor> {
    let mut counts: BTreeMap<Factor, usize> = BTreeMap::new();
    for term in terms {
        let mut own: Vec<Factor> = term.factors.iter().map(|&id| Factor::Node(id)).collect();
        own.dedup();
        if term.coefficient.abs() != 1.0 && !term.factors.is_empty() {
            own.push(Factor::Magnitude(term.coefficient.abs().to_bits()));
        }
        for factor in own {
            *counts.entry(factor).or_default() += 1;
        }
    }
    let best = counts.values().copied().max().filter(|&c| c >= 2)?;
    counts.into_iter().find(|&(_, c)| c == best).map(|(f, _)| f)
}

fn contains(term: &Term, factor: Factor) -> bool {
    match factor {
        Factor::Node(id) => term.factors.contains(&id),
        Factor::Magnitude(bits) => {
            !term.factors.is_empty() && term.coefficient.abs().to_bits() == bits
        }
    }
}

/// `term` with one occurrence of `factor` divided out.
fn without(mut term: Term, factor: Factor) -> Term {
    match factor {
        Factor::Node(id) => {
            let at = term.factors.iter().position(|&f| f == id);
            term.factors
                .remove(at.expect("the term contains the factor"));
        }
        Factor::Magnitude(_) => term.coefficient = term.coefficient.signum(),
    }
    term
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Input;

    fn inputs(g: &mut Graph, n: u32) -> Vec<Id> {
        (0..n).map(|i| g.input(Input::Qd, i)).collect()
    }

    fn value(graph: &Graph, id: Id, x: &[f64]) -> f64 {
        graph.evaluate(|_, i| x[i as usize])[id as usize]
    }

    #[test]
    fn a_shared_factor_is_taken_out_of_a_difference() {
        // θa·x − θb·x + θc·y·x → x·(θa − θb + θc·y): 2 multiplications, not 4.
        let mut g = Graph::default();
        let v = inputs(&mut g, 5);
        let (ax, bx) = (g.mul(v[0], v[3]), g.mul(v[1], v[3]));
        let cy = g.mul(v[2], v[4]);
        let cyx = g.mul(cy, v[3]);
        let d = g.sub(ax, bx);
        let root = g.add(d, cyx);
        assert_eq!(g.op_counts(&[root]).muls, 4);
        let f = factor_sums(&g, &[vec![root]]);
        let counts = f.graph.op_counts(&[f.id(root)]);
        assert_eq!((counts.muls, counts.adds), (2, 2));
        let x = [0.3, -1.7, 2.5, 0.9, -0.4];
        let expected = value(&g, root, &x);
        assert!((value(&f.graph, f.id(root), &x) - expected).abs() < 1e-15);
    }

    #[test]
    fn a_long_chain_is_factored_without_recursion() {
        // x₀·y + x₁·y + … as one chain of 200 000 sums: y·(x₀ + x₁ + …).
        let mut g = Graph::default();
        let y = g.input(Input::Qdd, 0);
        let mut sum = g.constant_node(0.0);
        for i in 0..200_000 {
            let x = g.input(Input::Qd, i);
            let term = g.mul(x, y);
            sum = g.add(sum, term);
        }
        let f = factor_sums(&g, &[vec![sum]]);
        let counts = f.graph.op_counts(&[f.id(sum)]);
        assert_eq!((counts.muls, counts.adds), (1, 199_999));
    }

    #[test]
    fn shared_nodes_and_outputs_stay_leaves() {
        // a·x is an output and a term of the sum: it is computed once.
        let mut g = Graph::default();
        let v = inputs(&mut g, 3);
        let (ax, bx) = (g.mul(v[0], v[2]), g.mul(v[1], v[2]));
        let sum = g.add(ax, bx);
        let f = factor_sums(&g, &[vec![sum], vec![ax]]);
        let counts = f.graph.op_counts(&[f.id(sum), f.id(ax)]);
        assert_eq!((counts.muls, counts.adds), (2, 1));
    }

    #[test]
    fn like_terms_cancel_and_constants_are_factored() {
        // 0.5·a + 0.5·b − ((a·c)·b − a·(c·b)) = 0.5·(a + b); −a − b = −(a + b).
        let mut g = Graph::default();
        let v = inputs(&mut g, 3);
        let half = g.constant_node(0.5);
        let (ha, hb) = (g.mul(half, v[0]), g.mul(half, v[1]));
        let (ac, cb) = (g.mul(v[0], v[2]), g.mul(v[2], v[1]));
        let (acb, a_cb) = (g.mul(ac, v[1]), g.mul(v[0], cb));
        let s = g.add(ha, hb);
        let zero_in_real_arithmetic = g.sub(acb, a_cb);
        let root = g.sub(s, zero_in_real_arithmetic);
        let na = g.neg(v[0]);
        let negative = g.sub(na, v[1]);
        let f = factor_sums(&g, &[vec![root, negative]]);
        let counts = f.graph.op_counts(&[f.id(root)]);
        assert_eq!((counts.muls, counts.adds), (1, 1));
        let x = [0.3, -1.7, 2.5];
        for r in [root, negative] {
            assert!((value(&f.graph, f.id(r), &x) - value(&g, r, &x)).abs() < 1e-15);
        }
    }

    #[test]
    fn a_difference_beside_its_negation_is_computed_once() {
        // x + (a − b)·p and y + (b − a)·r: the second is y − (a − b)·r.
        let mut g = Graph::default();
        let v = inputs(&mut g, 6);
        let (d, e) = (g.sub(v[0], v[1]), g.sub(v[1], v[0]));
        let (dp, er) = (g.mul(d, v[2]), g.mul(e, v[3]));
        let roots = vec![g.add(v[4], dp), g.add(v[5], er)];
        let plain = factor_sums(&g, std::slice::from_ref(&roots));
        let carried = factor_sums_with_signs(&g, std::slice::from_ref(&roots));
        let ops = |m: &Merged| m.graph.op_counts(&m.vector(&roots)).total();
        assert_eq!((ops(&plain), ops(&carried)), (6, 5));
        let x = [0.3, -1.7, 2.5, 0.9, -0.4, 1.1];
        for r in roots {
            assert!((value(&carried.graph, carried.id(r), &x) - value(&g, r, &x)).abs() < 1e-15);
        }
    }

    #[test]
    fn a_sum_containing_a_built_difference_uses_it() {
        // a − b, and (c + b) − a = c − (a − b): two additions, not three.
        let mut g = Graph::default();
        let v = inputs(&mut g, 3);
        let d = g.sub(v[0], v[1]);
        let t = g.add(v[2], v[1]);
        let roots = vec![d, g.sub(t, v[0])];
        let plain = factor_sums(&g, std::slice::from_ref(&roots));
        let carried = factor_sums_with_signs(&g, std::slice::from_ref(&roots));
        let ops = |m: &Merged| m.graph.op_counts(&m.vector(&roots)).total();
        assert_eq!((ops(&plain), ops(&carried)), (3, 2));
        let x = [0.3, -1.7, 2.5];
        for r in roots {
            assert!((value(&carried.graph, carried.id(r), &x) - value(&g, r, &x)).abs() < 1e-15);
        }
    }

    /// A random graph over `inputs` inputs rich in differences and their
    /// negations, and three groups of outputs drawn from it.
    fn random_graph(seed: u64, inputs: u32) -> (Graph, Vec<Vec<Id>>) {
        let mut state = seed;
        let mut next = move |n: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as usize % n
        };
        let mut g = Graph::default();
        let mut nodes: Vec<Id> = (0..inputs).map(|i| g.input(Input::Qd, i)).collect();
        for _ in 0..40 {
            let (a, b) = (nodes[next(nodes.len())], nodes[next(nodes.len())]);
            let node = match next(6) {
                0 | 1 => {
                    let d = g.sub(a, b);
                    nodes.push(g.sub(b, a));
                    d
                }
                2 => g.add(a, b),
                3 => g.neg(a),
                _ => g.mul(a, b),
            };
            nodes.push(node);
        }
        let groups = (0..3)
            .map(|_| {
                (0..3)
                    .map(|_| nodes[inputs as usize + next(nodes.len() - inputs as usize)])
                    .collect()
            })
            .collect();
        (g, groups)
    }

    #[test]
    fn carried_signs_never_cost_a_group_an_operation() {
        let x = [0.3, -1.7, 2.5, 0.9, -0.4];
        for seed in 0..300 {
            let (g, groups) = random_graph(seed, 5);
            let plain = factor_sums(&g, &groups);
            let carried = factor_sums_with_signs(&g, &groups);
            for group in &groups {
                let ops = |m: &Merged| m.graph.op_counts(&m.vector(group)).total();
                assert!(ops(&carried) <= ops(&plain), "seed {seed}");
                for &r in group {
                    let (got, expected) =
                        (value(&carried.graph, carried.id(r), &x), value(&g, r, &x));
                    assert!(
                        (got - expected).abs() <= 1e-12 * expected.abs().max(1.0),
                        "seed {seed}"
                    );
                }
            }
        }
    }
}

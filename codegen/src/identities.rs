//! Merging the nodes of a graph that compute the same function up to a
//! constant factor, found by evaluating the graph (beyond the thesis; a
//! lever of issue 12's expression-level simplification).
//!
//! Algorithm 2.1 forms each body's quantities in the body's frame and
//! projects them back through the joint rotations ([2.87]–[2.106]), so the
//! graph holds products like `(c·a + s·b)·c + (s·a − c·b)·s` that are `a`
//! (`R Rᵀ = 1`, `s² + c² = 1`). The rewrite rules of [`crate::expr`] look at
//! one node at a time and cannot see them. Here every node is evaluated at
//! [`STATES`] pseudo-random states (seeded, so the output is deterministic);
//! a node whose values are `c` times those of an earlier node at every
//! state, to [`TOLERANCE`] of the magnitudes it was computed from, is
//! replaced by `c ·` that node (by the node itself for `c = ±1`, by a
//! constant when the earlier node is one, by zero when it vanishes). The
//! tolerance is the rounding of the original computation, so the merged
//! graph computes the same function to rounding; the generated code is then
//! checked against Newton–Euler like any other (tests/generated.rs).
//! The graph's outputs come in groups (one per generated output array); a
//! node is only replaced by one that every group reaching it reaches too,
//! so no generated function computes more than before.
//! Nodes that depend on `sign` (friction) are left alone: a discontinuous
//! function takes few distinct values, and matching on them could be chance.

use std::collections::HashMap;

use crate::expr::{Graph, Id, Input, Node};

/// States each node is evaluated at.
pub const STATES: usize = 8;

/// Largest difference, relative to the largest magnitude the node or its
/// operands take, for two nodes to count as proportional (a few units of
/// rounding of one f64 operation chain).
pub const TOLERANCE: f64 = 1e-14;

/// The quantisation of the normalised values that groups candidates (the
/// candidates are then checked against [`TOLERANCE`]).
const KEY_SCALE: f64 = 1e8;

/// What replaces a node.
#[derive(Clone, Copy)]
enum Replacement {
    /// It vanishes at every state.
    Zero,
    /// `factor ·` an earlier node.
    Scaled(f64, Id),
}

/// A graph rebuilt by [`merge_proportional`] and where each old node went.
pub struct Merged {
    /// The rebuilt graph.
    pub graph: Graph,
    map: Vec<Id>,
}

impl Merged {
    /// A rebuilt graph and the new id of each old node (the entries of
    /// nodes that were not carried over are never read).
    pub(crate) fn from_parts(graph: Graph, map: Vec<Id>) -> Merged {
        Merged { graph, map }
    }

    /// The new id of an old node reachable from the roots.
    pub fn id(&self, old: Id) -> Id {
        self.map[old as usize]
    }

    /// [`Merged::id`] of each entry.
    pub fn vector(&self, old: &[Id]) -> Vec<Id> {
        old.iter().map(|&id| self.id(id)).collect()
    }

    /// [`Merged::id`] of each entry of each row.
    pub fn matrix(&self, old: &[Vec<Id>]) -> Vec<Vec<Id>> {
        old.iter().map(|row| self.vector(row)).collect()
    }
}

/// `graph` with every node reachable from the output `groups` that is a
/// constant multiple of an earlier one replaced by that multiple (module
/// documentation).
pub fn merge_proportional(graph: &Graph, groups: &[Vec<Id>]) -> Merged {
    let reach = reaching_groups(graph, groups);
    let live: Vec<bool> = reach.iter().map(|&groups| groups != 0).collect();
    let values = sample_values(graph);
    let replacements = proportional_nodes(graph, &reach, &values);
    let mut rebuilt = Graph::default();
    let mut map = vec![0; graph.len()];
    for id in (0..graph.len()).filter(|&id| live[id]) {
        map[id] = match replacements[id] {
            Some(Replacement::Zero) => rebuilt.constant_node(0.0),
            Some(Replacement::Scaled(factor, earlier)) => {
                let factor_node = rebuilt.constant_node(factor);
                rebuilt.mul(factor_node, map[earlier as usize])
            }
            None => rebuild(&mut rebuilt, graph.node(id as Id), &map),
        };
    }
    Merged {
        graph: rebuilt,
        map,
    }
}

/// Whether [`simplify`] carries negations to the consumers that absorb them
/// ([`crate::factoring::factor_sums_with_signs`]) or builds them where they
/// arise ([`crate::factoring::factor_sums`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Signs {
    /// Built where they arise.
    #[default]
    Built,
    /// Carried wherever that costs no group of outputs an operation.
    Carried,
}

/// [`merge_proportional`], then [`crate::factoring::factor_sums`] on the
/// result (with the `signs`): the simplification every symbolic module goes
/// through.
pub fn simplify(graph: &Graph, groups: &[Vec<Id>], signs: Signs) -> Merged {
    let merged = merge_proportional(graph, groups);
    let groups: Vec<Vec<Id>> = groups.iter().map(|g| merged.vector(g)).collect();
    let factored = match signs {
        Signs::Built => crate::factoring::factor_sums(&merged.graph, &groups),
        Signs::Carried => crate::factoring::factor_sums_with_signs(&merged.graph, &groups),
    };
    let map = merged
        .map
        .iter()
        .map(|&id| factored.map[id as usize])
        .collect();
    Merged {
        graph: factored.graph,
        map,
    }
}

/// For each node, the set of `groups` (as bits; the groups beyond 64 are
/// counted with the 64th) whose outputs depend on it.
fn reaching_groups(graph: &Graph, groups: &[Vec<Id>]) -> Vec<u64> {
    let mut reach = vec![0_u64; graph.len()];
    for (g, roots) in groups.iter().enumerate() {
        let bit = 1_u64 << g.min(63);
        for (id, live) in graph.live(roots).into_iter().enumerate() {
            if live {
                reach[id] |= bit;
            }
        }
    }
    reach
}

/// `node` in `graph` with its operands renamed by `map`, through the
/// rewrite rules.
fn rebuild(graph: &mut Graph, node: Node, map: &[Id]) -> Id {
    let m = |id: Id| map[id as usize];
    match node {
        Node::Const(bits) => graph.constant_node(f64::from_bits(bits)),
        Node::Input(kind, index) => graph.input(kind, index),
        Node::Add(a, b) => graph.add(m(a), m(b)),
        Node::Sub(a, b) => graph.sub(m(a), m(b)),
        Node::Mul(a, b) => graph.mul(m(a), m(b)),
        Node::Neg(a) => graph.neg(m(a)),
        Node::Sin(a) => graph.sin(m(a)),
        Node::Cos(a) => graph.cos(m(a)),
        Node::Sign(a) => graph.sign(m(a)),
    }
}

/// Every node's value at each of the [`STATES`] states.
fn sample_values(graph: &Graph) -> Vec<[f64; STATES]> {
    let states: [Vec<f64>; STATES] =
        std::array::from_fn(|state| graph.evaluate(|kind, index| sample(kind, index, state)));
    (0..graph.len())
        .map(|node| std::array::from_fn(|state| states[state][node]))
        .collect()
}

/// The value of input entry `(kind, index)` at `state`: positions in
/// `(−π, π)`, their sines and cosines consistent with them, everything else
/// in `(−2, 2)`.
fn sample(kind: Input, index: u32, state: usize) -> f64 {
    let uniform = |kind: Input| {
        let seed = ((kind as u64) << 40) ^ (u64::from(index) << 8) ^ state as u64;
        let bits = splitmix64(seed) >> 11;
        2.0 * (bits as f64 / (1u64 << 53) as f64) - 1.0
    };
    let angle = || std::f64::consts::PI * uniform(Input::Q);
    match kind {
        Input::Q => angle(),
        Input::Sin => angle().sin(),
        Input::Cos => angle().cos(),
        _ => 2.0 * uniform(kind),
    }
}

/// One step of the splitmix64 generator: a well-mixed hash of `x`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// For each live operation node that vanishes or is proportional to an
/// earlier node: its replacement.
fn proportional_nodes(
    graph: &Graph,
    reach: &[u64],
    values: &[[f64; STATES]],
) -> Vec<Option<Replacement>> {
    let mut replacements = vec![None; graph.len()];
    let mut magnitude = vec![0.0_f64; graph.len()];
    let mut discontinuous = vec![false; graph.len()];
    let mut with_shape: HashMap<[i64; STATES], Vec<Id>> = HashMap::new();
    for id in (0..graph.len()).filter(|&id| reach[id] != 0) {
        let node = graph.node(id as Id);
        let operands = || node.operands().map(|o| o as usize);
        discontinuous[id] = matches!(node, Node::Sign(_)) || operands().any(|o| discontinuous[o]);
        let own = values[id].iter().fold(0.0, |m: f64, x| m.max(x.abs()));
        magnitude[id] = operands().fold(own, |m, o| m.max(magnitude[o]));
        if discontinuous[id] || !values[id].iter().all(|x| x.is_finite()) {
            continue;
        }
        let replaceable = !matches!(
            node,
            Node::Const(_) | Node::Input(..) | Node::Sin(_) | Node::Cos(_)
        );
        if own <= TOLERANCE * magnitude[id] {
            if replaceable {
                replacements[id] = Some(Replacement::Zero);
            }
            continue;
        }
        let Some(key) = shape(&values[id]) else {
            continue;
        };
        let candidates = with_shape.entry(key).or_default();
        let covering = candidates
            .iter()
            .filter(|&&earlier| reach[id] & !reach[earlier as usize] == 0);
        replacements[id] = covering.filter(|_| replaceable).find_map(|&earlier| {
            factor(&values[id], &values[earlier as usize], magnitude[id])
                .map(|c| Replacement::Scaled(c, earlier))
        });
        if replacements[id].is_none() {
            candidates.push(id as Id);
        }
    }
    replacements
}

/// The values divided by the largest in magnitude, quantised: nodes
/// proportional to each other share it (up to the quantisation's edges,
/// where a pair is missed, never wrongly merged).
fn shape(values: &[f64; STATES]) -> Option<[i64; STATES]> {
    let pivot = values
        .iter()
        .copied()
        .max_by(|a, b| a.abs().total_cmp(&b.abs()))?;
    if pivot == 0.0 {
        return None;
    }
    Some(values.map(|x| (x / pivot * KEY_SCALE).round() as i64))
}

/// `c` with `values = c · earlier` at every state to the tolerance, `±1`
/// snapped exactly; `None` otherwise.
fn factor(values: &[f64; STATES], earlier: &[f64; STATES], magnitude: f64) -> Option<f64> {
    let best = (0..STATES).max_by(|&a, &b| earlier[a].abs().total_cmp(&earlier[b].abs()))?;
    let mut c = values[best] / earlier[best];
    for snapped in [1.0, -1.0] {
        if (c - snapped).abs() <= TOLERANCE {
            c = snapped;
        }
    }
    let agrees = (0..STATES).all(|k| (values[k] - c * earlier[k]).abs() <= TOLERANCE * magnitude);
    (c.is_finite() && agrees).then_some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The merged graph's value of `root` at `q = (0.3, −1.1)`, `q̇ = (0.7, 2.0)`.
    fn value(merged: &Merged, root: Id) -> f64 {
        let values = merged.graph.evaluate(|kind, i| match kind {
            Input::Q => [0.3, -1.1][i as usize],
            _ => [0.7, 2.0][i as usize],
        });
        values[merged.id(root) as usize]
    }

    fn ops(merged: &Merged, roots: &[Id]) -> usize {
        merged.graph.op_counts(&merged.vector(roots)).total()
    }

    #[test]
    fn a_rotation_and_its_inverse_cancel() {
        // (c·a + s·b)·c + (s·a − c·b)·s = a: rotate (a, b) and take the
        // first entry of the rotation back.
        let mut g = Graph::default();
        let q = g.input(Input::Q, 0);
        let (s, c) = (g.sin(q), g.cos(q));
        let (a, b) = (g.input(Input::Qd, 0), g.input(Input::Qd, 1));
        let (ca, sb, sa, cb) = (g.mul(c, a), g.mul(s, b), g.mul(s, a), g.mul(c, b));
        let (x, y) = (g.add(ca, sb), g.sub(sa, cb));
        let (xc, ys) = (g.mul(x, c), g.mul(y, s));
        let back = g.add(xc, ys);
        let three = g.constant_node(3.0);
        let scaled = g.mul(three, back);
        let (cc, ss) = (g.mul(c, c), g.mul(s, s));
        let one = g.add(cc, ss);
        let merged = merge_proportional(&g, &[vec![back, scaled, one]]);
        assert_eq!(
            merged.id(back),
            merged.graph.find(Node::Input(Input::Qd, 0)).unwrap()
        );
        assert_eq!(merged.graph.constant(merged.id(one)), Some(1.0));
        assert_eq!(ops(&merged, &[back, scaled, one]), 1, "only 3·a is left");
        assert!((value(&merged, scaled) - 2.1).abs() < 1e-15);
    }

    #[test]
    fn nearly_proportional_and_discontinuous_nodes_are_kept() {
        let mut g = Graph::default();
        let (x, y) = (g.input(Input::Qd, 0), g.input(Input::Qd, 1));
        let tiny = g.constant_node(1e-9);
        let small = g.mul(tiny, y);
        let product = g.mul(x, y);
        let almost = g.add(product, small);
        let twice = g.add(product, product);
        // sign(x)·x and sign(y)·x agree wherever x and y have the same
        // sign; sign(x)² is 1 at every state but 0 at x = 0.
        let (sx, sy) = (g.sign(x), g.sign(y));
        let (a, b) = (g.mul(sx, x), g.mul(sy, x));
        let squared = g.mul(sx, sx);
        let roots = [almost, twice, a, b, squared];
        let merged = merge_proportional(&g, &[roots.to_vec()]);
        let node = |r: Id| merged.graph.node(merged.id(r));
        assert!(matches!(node(almost), Node::Add(..)));
        assert!((value(&merged, almost) - (1.4 + 2e-9)).abs() < 1e-15);
        assert_ne!(merged.id(a), merged.id(b));
        assert!(matches!(node(squared), Node::Mul(..)));
        assert!((value(&merged, twice) - 2.8).abs() < 1e-15);
    }

    #[test]
    fn a_group_never_gains_work_from_another() {
        // `d = 2·(x·y)` in group 1 must not become `2·p` with `p = x·y`
        // computed only for group 0, or group 1 would compute `p` too.
        let mut g = Graph::default();
        let (x, y) = (g.input(Input::Qd, 0), g.input(Input::Qd, 1));
        let p = g.mul(x, y);
        let two = g.constant_node(2.0);
        let tx = g.mul(two, x);
        let d = g.mul(tx, y);
        let merged = merge_proportional(&g, &[vec![p], vec![d]]);
        assert_eq!(ops(&merged, &[d]), 2);
        let together = merge_proportional(&g, &[vec![p, d]]);
        assert_eq!(ops(&together, &[p, d]), 2, "p and 2·p");
    }
}

//! The symbolic expression graph: a hash-consed DAG of scalar operations.
//!
//! Identical subexpressions are one node; constants are folded and zeros,
//! ones and negations simplified as nodes are built, so a product with a
//! structural zero never exists and `sin q_i`, `cos q_i` are each one node.
//! Node ids grow in creation order, which is a topological order, and the
//! graph is deterministic for a deterministic construction.
//!
//! [`Sym`] implements [`Real`] over a graph held by [`Graph::build`], so the
//! numeric algorithms (Algorithm 2.1 in `regressor_recursive`) run on it
//! unchanged.

use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{Add, AddAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use num_traits::{One, Zero};

use crate::scalar::Real;

/// Index of a node in its graph.
pub type Id = u32;

/// A run-time input array of the generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Input {
    /// Joint (coordinate) positions `q`.
    Q,
    /// Velocities `q̇`.
    Qd,
    /// Accelerations `q̈`.
    Qdd,
    /// Parameters `θ`.
    Theta,
    /// The joint-space vector of `Yᵀ s` (e.g. Slotine–Li's `s`).
    S,
    /// Slotine–Li reference velocity `q̇_r`.
    QdRef,
    /// Slotine–Li reference acceleration `q̈_r`.
    QddRef,
    /// A task-space 6-vector `[f; n]` (e.g. of `Jᵀ w`).
    W,
    /// `sin q_i`, given to a `_with_trig` function ([`Graph::with_trig_inputs`]).
    Sin,
    /// `cos q_i`, given to a `_with_trig` function.
    Cos,
}

impl Input {
    /// The parameter name of the input array in generated code.
    pub fn name(self) -> &'static str {
        match self {
            Input::Q => "q",
            Input::Qd => "qd",
            Input::Qdd => "qdd",
            Input::Theta => "theta",
            Input::S => "s",
            Input::QdRef => "qd_ref",
            Input::QddRef => "qdd_ref",
            Input::W => "w",
            Input::Sin => "sin",
            Input::Cos => "cos",
        }
    }
}

/// One operation. Commutative operands are stored in id order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// `f64` bits, `-0.0` normalised to `0.0`.
    Const(u64),
    /// Entry `index` of an input array.
    Input(Input, u32),
    /// `a + b`.
    Add(Id, Id),
    /// `a − b`.
    Sub(Id, Id),
    /// `a · b`.
    Mul(Id, Id),
    /// `−a`.
    Neg(Id),
    /// `sin a`.
    Sin(Id),
    /// `cos a`.
    Cos(Id),
    /// `sign(x)`, 0 at 0.
    Sign(Id),
}

impl Node {
    /// The same operation on the operands `f` maps to.
    fn map_operands(self, f: impl Fn(Id) -> Id) -> Node {
        match self {
            Node::Add(a, b) => Node::Add(f(a), f(b)),
            Node::Sub(a, b) => Node::Sub(f(a), f(b)),
            Node::Mul(a, b) => Node::Mul(f(a), f(b)),
            Node::Neg(a) => Node::Neg(f(a)),
            Node::Sin(a) => Node::Sin(f(a)),
            Node::Cos(a) => Node::Cos(f(a)),
            Node::Sign(a) => Node::Sign(f(a)),
            Node::Const(_) | Node::Input(..) => self,
        }
    }

    /// The nodes this one reads, in operand order.
    pub fn operands(self) -> impl DoubleEndedIterator<Item = Id> {
        let (ids, count) = match self {
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => ([a, b], 2),
            Node::Neg(a) | Node::Sin(a) | Node::Cos(a) | Node::Sign(a) => ([a, a], 1),
            Node::Const(_) | Node::Input(..) => ([0, 0], 0),
        };
        ids.into_iter().take(count)
    }
}

/// The graph of one generation run.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    /// Node budget of a [`Graph::build_limited`] run.
    limit: Option<usize>,
    /// Set when a node was refused for the budget; the graph is then
    /// garbage and the run fails.
    overflowed: bool,
}

/// Operation counts of the live part of a graph.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub adds: usize,
    /// Multiplications.
    pub muls: usize,
    /// Negations.
    pub negs: usize,
    /// `sin` and `cos` calls.
    pub trig: usize,
    /// `sign` evaluations (Coulomb friction).
    pub signs: usize,
}

impl OpCounts {
    /// All operations together.
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.negs + self.trig + self.signs
    }
}

/// The longest chain of dependent operations among the live nodes: what
/// no amount of instruction-level parallelism can shorten.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CriticalPath {
    /// Arithmetic operations (add, sub, mul, neg, sign) on the chain.
    pub arithmetic: usize,
    /// `sin`/`cos` evaluations on the chain (the joint trigonometry starts
    /// chains, so at most one per chain in these graphs).
    pub trig: usize,
}

impl CriticalPath {
    /// Latency of the chain in cycles with `arithmetic_latency` per
    /// arithmetic operation and `trig_latency` per trigonometric call.
    pub fn cycles(&self, arithmetic_latency: usize, trig_latency: usize) -> usize {
        self.arithmetic * arithmetic_latency + self.trig * trig_latency
    }
}

thread_local! {
    static CURRENT: RefCell<Option<Graph>> = const { RefCell::new(None) };
}

fn with<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
    CURRENT.with(|cell| {
        let mut slot = cell.borrow_mut();
        let graph = slot
            .as_mut()
            .expect("symbolic values exist only inside Graph::build");
        f(graph)
    })
}

impl Graph {
    /// Runs `f` with a fresh current graph (nested calls are not allowed)
    /// and returns the graph with what `f` returned.
    ///
    /// # Panics
    /// When called inside another `build` on the same thread.
    pub fn build<R>(f: impl FnOnce() -> R) -> (Graph, R) {
        Self::build_with(Graph::default(), f)
    }

    /// [`Graph::build`] holding at most `limit` nodes, so that a model too
    /// large to generate fails in bounded memory: once the budget is spent
    /// every new node is refused (the construction finishes on a dummy
    /// node, quickly) and the result is `Err(limit)`.
    ///
    /// # Errors
    /// `Err(limit)` when the graph would hold more than `limit` nodes.
    pub fn build_limited<R>(limit: usize, f: impl FnOnce() -> R) -> Result<(Graph, R), usize> {
        let graph = Graph {
            limit: Some(limit.max(1)),
            ..Graph::default()
        };
        let (graph, result) = Self::build_with(graph, f);
        if graph.overflowed {
            return Err(limit);
        }
        Ok((graph, result))
    }

    fn build_with<R>(graph: Graph, f: impl FnOnce() -> R) -> (Graph, R) {
        CURRENT.with(|cell| {
            let previous = cell.borrow_mut().replace(graph);
            assert!(previous.is_none(), "Graph::build does not nest");
        });
        let result = f();
        let graph = CURRENT.with(|cell| cell.borrow_mut().take().expect("graph present"));
        (graph, result)
    }

    /// The node with id `id`.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id as usize]
    }

    /// Number of nodes (live or dead).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The constant value of a node, if it is one.
    pub fn constant(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    /// The id of `node` if the graph holds it.
    pub fn find(&self, node: Node) -> Option<Id> {
        self.index.get(&node).copied()
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        if self.limit.is_some_and(|l| self.nodes.len() >= l) {
            // Any existing node: the graph is discarded by build_limited.
            self.overflowed = true;
            return 0;
        }
        let id = Id::try_from(self.nodes.len()).expect("graph larger than u32::MAX nodes");
        self.nodes.push(node);
        self.index.insert(node, id);
        id
    }

    /// The node of constant `x` (`-0.0` is `0.0`).
    pub fn constant_node(&mut self, x: f64) -> Id {
        let x = if x == 0.0 { 0.0 } else { x };
        self.intern(Node::Const(x.to_bits()))
    }

    /// The node of input entry `(input, index)`.
    pub fn input(&mut self, input: Input, index: u32) -> Id {
        self.intern(Node::Input(input, index))
    }

    fn is(&self, id: Id, value: f64) -> bool {
        self.constant(id) == Some(value)
    }

    fn negated(&self, id: Id) -> Option<Id> {
        match self.node(id) {
            Node::Neg(x) => Some(x),
            _ => None,
        }
    }

    /// `a + b`, folded and simplified (`x + 0`, `(x − y) + y`, negations).
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.constant_node(x + y);
        }
        if self.is(a, 0.0) {
            return b;
        }
        if self.is(b, 0.0) {
            return a;
        }
        if let Some(x) = self.negated(b) {
            return self.sub(a, x);
        }
        if let Some(x) = self.negated(a) {
            return self.sub(b, x);
        }
        // (x − y) + y = x
        for (s, other) in [(a, b), (b, a)] {
            if let Node::Sub(x, y) = self.node(s)
                && y == other
            {
                return x;
            }
        }
        self.intern(Node::Add(a.min(b), a.max(b)))
    }

    /// `a − b`, folded and simplified (`x − x`, `x − 0`, sums and differences that cancel).
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.constant_node(x - y);
        }
        if a == b {
            return self.constant_node(0.0);
        }
        if self.is(b, 0.0) {
            return a;
        }
        if self.is(a, 0.0) {
            return self.neg(b);
        }
        if let Some(x) = self.negated(b) {
            return self.add(a, x);
        }
        if let Some(x) = self.negated(a) {
            // −x − b = −(x + b)
            let s = self.add(x, b);
            return self.neg(s);
        }
        // (x + y) − y = x, (x + y) − x = y, (x − y) − x = −y
        match self.node(a) {
            Node::Add(x, y) if y == b => return x,
            Node::Add(x, y) if x == b => return y,
            Node::Sub(x, y) if x == b => return self.neg(y),
            _ => {}
        }
        // x − (x + y) = −y, x − (x − y) = y
        match self.node(b) {
            Node::Add(x, y) if x == a => return self.neg(y),
            Node::Add(x, y) if y == a => return self.neg(x),
            Node::Sub(x, y) if x == a => return y,
            _ => {}
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a · b`, folded and simplified (zeros, ones, signs; a negative constant factor becomes a negation).
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.constant_node(x * y);
        }
        if self.is(a, 0.0) || self.is(b, 0.0) {
            return self.constant_node(0.0);
        }
        if self.is(a, 1.0) {
            return b;
        }
        if self.is(b, 1.0) {
            return a;
        }
        if self.is(a, -1.0) {
            return self.neg(b);
        }
        if self.is(b, -1.0) {
            return self.neg(a);
        }
        if let Some(x) = self.negated(a) {
            let p = self.mul(x, b);
            return self.neg(p);
        }
        if let Some(y) = self.negated(b) {
            let p = self.mul(a, y);
            return self.neg(p);
        }
        // A negative constant factor becomes a negation of the positive one,
        // so `-c·x` and `c·x` share their product.
        for (k, x) in [(a, b), (b, a)] {
            if let Some(c) = self.constant(k)
                && c < 0.0
            {
                let pos = self.constant_node(-c);
                let p = self.mul(pos, x);
                return self.neg(p);
            }
        }
        self.intern(Node::Mul(a.min(b), a.max(b)))
    }

    /// `−a` (`−(−x) = x`, `−(x − y) = y − x`).
    pub fn neg(&mut self, a: Id) -> Id {
        if let Some(x) = self.constant(a) {
            return self.constant_node(-x);
        }
        match self.node(a) {
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `sin a` (folded for constants).
    pub fn sin(&mut self, a: Id) -> Id {
        match self.constant(a) {
            Some(x) => self.constant_node(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    /// `cos a` (folded for constants).
    pub fn cos(&mut self, a: Id) -> Id {
        match self.constant(a) {
            Some(x) => self.constant_node(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// `sign a` with `sign 0 = 0` (folded for constants).
    pub fn sign(&mut self, a: Id) -> Id {
        match self.constant(a) {
            Some(x) => self.constant_node(crate::rnea::sign(x)),
            None => self.intern(Node::Sign(a)),
        }
    }

    /// `∂f/∂x` for the input `x = (kind, index)`, built in this graph with
    /// the same simplifications (sum, product and chain rules; `sign` is
    /// treated as locally constant). `cache` memoises per variable.
    pub fn derivative(
        &mut self,
        f: Id,
        x: (Input, u32),
        cache: &mut HashMap<(Id, Input, u32), Id>,
    ) -> Id {
        if let Some(&d) = cache.get(&(f, x.0, x.1)) {
            return d;
        }
        let d = match self.node(f) {
            Node::Const(_) | Node::Sign(_) => self.constant_node(0.0),
            Node::Input(kind, i) => self.constant_node(if (kind, i) == x { 1.0 } else { 0.0 }),
            Node::Add(a, b) => {
                let (da, db) = (self.derivative(a, x, cache), self.derivative(b, x, cache));
                self.add(da, db)
            }
            Node::Sub(a, b) => {
                let (da, db) = (self.derivative(a, x, cache), self.derivative(b, x, cache));
                self.sub(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (self.derivative(a, x, cache), self.derivative(b, x, cache));
                let (l, r) = (self.mul(da, b), self.mul(a, db));
                self.add(l, r)
            }
            Node::Neg(a) => {
                let da = self.derivative(a, x, cache);
                self.neg(da)
            }
            Node::Sin(a) => {
                let da = self.derivative(a, x, cache);
                let c = self.cos(a);
                self.mul(c, da)
            }
            Node::Cos(a) => {
                let da = self.derivative(a, x, cache);
                let s = self.sin(a);
                let p = self.mul(s, da);
                self.neg(p)
            }
        };
        cache.insert((f, x.0, x.1), d);
        d
    }

    /// The total time derivative `Σ_j q̇_j ∂f/∂q_j + q̈_j ∂f/∂q̇_j` over
    /// `dof` joints.
    pub fn time_derivative(
        &mut self,
        f: Id,
        dof: usize,
        cache: &mut HashMap<(Id, Input, u32), Id>,
    ) -> Id {
        let mut total = self.constant_node(0.0);
        for j in 0..dof as u32 {
            for (wrt, rate) in [(Input::Q, Input::Qd), (Input::Qd, Input::Qdd)] {
                let d = self.derivative(f, (wrt, j), cache);
                let r = self.input(rate, j);
                let term = self.mul(r, d);
                total = self.add(total, term);
            }
        }
        total
    }

    /// Nodes reachable from `roots`, as a mask over all node ids.
    pub fn live(&self, roots: &[Id]) -> Vec<bool> {
        let mut live = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut live[id as usize], true) {
                continue;
            }
            stack.extend(self.node(id).operands());
        }
        live
    }

    /// The first constant of the graph for which `ok` fails (constants
    /// folded from huge model values can overflow to infinity).
    pub fn bad_constant(&self, ok: impl Fn(f64) -> bool) -> Option<f64> {
        self.nodes.iter().find_map(|n| match n {
            Node::Const(bits) if !ok(f64::from_bits(*bits)) => Some(f64::from_bits(*bits)),
            _ => None,
        })
    }

    /// The coordinates `i` whose `sin q_i` or `cos q_i` the nodes reachable
    /// from `roots` use, in increasing order.
    pub fn trig_coordinates(&self, roots: &[Id]) -> Vec<u32> {
        let mut used: Vec<u32> = self
            .live(roots)
            .into_iter()
            .enumerate()
            .filter(|&(_, live)| live)
            .filter_map(|(id, _)| self.trig_of_coordinate(id as Id).map(|(_, i)| i))
            .collect();
        used.sort_unstable();
        used.dedup();
        used
    }

    /// `(Input::Sin, i)` for `sin q_i`, `(Input::Cos, i)` for `cos q_i`.
    fn trig_of_coordinate(&self, id: Id) -> Option<(Input, u32)> {
        let (kind, x) = match self.node(id) {
            Node::Sin(x) => (Input::Sin, x),
            Node::Cos(x) => (Input::Cos, x),
            _ => return None,
        };
        match self.node(x) {
            Node::Input(Input::Q, i) => Some((kind, i)),
            _ => None,
        }
    }

    /// A copy of the nodes reachable from `roots` in which `sin q_i` and
    /// `cos q_i` of a coordinate are the inputs `sin[i]` and `cos[i]`, with
    /// the copied roots: the `_with_trig` form of a function, so that the
    /// calls of one control step share one evaluation of the joint
    /// trigonometry. Nodes are copied as they are (no simplification runs
    /// again), so the arithmetic is the original's operation for operation;
    /// trigonometry of other arguments (mimic joints) stays.
    pub fn with_trig_inputs(&self, roots: &[Id]) -> (Graph, Vec<Id>) {
        let mut copy = Graph::default();
        let mut map: Vec<Id> = vec![0; self.nodes.len()];
        for (id, live) in self.live(roots).into_iter().enumerate() {
            if !live {
                continue;
            }
            let node = match self.trig_of_coordinate(id as Id) {
                Some((kind, i)) => Node::Input(kind, i),
                None => self.nodes[id].map_operands(|o| map[o as usize]),
            };
            map[id] = copy.intern(node);
        }
        let roots = roots.iter().map(|&r| map[r as usize]).collect();
        (copy, roots)
    }

    /// Operation counts of the nodes reachable from `roots`.
    pub fn op_counts(&self, roots: &[Id]) -> OpCounts {
        let mut counts = OpCounts::default();
        for (id, live) in self.live(roots).into_iter().enumerate() {
            if !live {
                continue;
            }
            match self.nodes[id] {
                Node::Add(..) | Node::Sub(..) => counts.adds += 1,
                Node::Mul(..) => counts.muls += 1,
                Node::Neg(_) => counts.negs += 1,
                Node::Sin(_) | Node::Cos(_) => counts.trig += 1,
                Node::Sign(_) => counts.signs += 1,
                Node::Const(_) | Node::Input(..) => {}
            }
        }
        counts
    }

    /// The critical path of the nodes reachable from `roots`, the longest
    /// by latency with `trig_weight` arithmetic operations per trigonometric
    /// call (operands always precede their nodes, so one pass in id order).
    pub fn critical_path(&self, roots: &[Id], trig_weight: usize) -> CriticalPath {
        let weight = |p: &CriticalPath| p.cycles(1, trig_weight);
        let mut path = vec![CriticalPath::default(); self.nodes.len()];
        for (id, live) in self.live(roots).into_iter().enumerate() {
            if !live {
                continue;
            }
            let node = self.nodes[id];
            let longest = node
                .operands()
                .map(|o| path[o as usize])
                .max_by_key(weight)
                .unwrap_or_default();
            path[id] = match node {
                Node::Const(_) | Node::Input(..) => longest,
                Node::Sin(_) | Node::Cos(_) => CriticalPath {
                    trig: longest.trig + 1,
                    ..longest
                },
                _ => CriticalPath {
                    arithmetic: longest.arithmetic + 1,
                    ..longest
                },
            };
        }
        roots
            .iter()
            .map(|&r| path[r as usize])
            .max_by_key(weight)
            .unwrap_or_default()
    }

    /// Evaluates every node numerically (the interpreter used by tests):
    /// `inputs(kind, index)` supplies the input values.
    pub fn evaluate(&self, inputs: impl Fn(Input, u32) -> f64) -> Vec<f64> {
        let mut values: Vec<f64> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let v = |id: &Id| values[*id as usize];
            let x = match node {
                Node::Const(bits) => f64::from_bits(*bits),
                Node::Input(kind, i) => inputs(*kind, *i),
                Node::Add(a, b) => v(a) + v(b),
                Node::Sub(a, b) => v(a) - v(b),
                Node::Mul(a, b) => v(a) * v(b),
                Node::Neg(a) => -v(a),
                Node::Sin(a) => v(a).sin(),
                Node::Cos(a) => v(a).cos(),
                Node::Sign(a) => crate::rnea::sign(v(a)),
            };
            values.push(x);
        }
        values
    }
}

/// A node of the current graph, usable as a [`Real`].
///
/// # Panics
/// Arithmetic on a `Sym` outside [`Graph::build`] (or
/// [`Graph::build_limited`]) panics: the graph it refers to is gone.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sym(pub Id);

impl Sym {
    /// Runs `f` on the current graph (for operations beyond arithmetic,
    /// such as differentiation).
    pub fn with_graph<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
        with(f)
    }

    /// Entry `index` of input array `kind` in the current graph.
    pub fn input(kind: Input, index: usize) -> Sym {
        Sym(with(|g| g.input(kind, index as u32)))
    }

    /// Inputs `kind[0..n]`.
    pub fn inputs(kind: Input, n: usize) -> Vec<Sym> {
        (0..n).map(|i| Sym::input(kind, i)).collect()
    }
}

impl Add for Sym {
    type Output = Sym;
    fn add(self, b: Sym) -> Sym {
        Sym(with(|g| g.add(self.0, b.0)))
    }
}
impl Sub for Sym {
    type Output = Sym;
    fn sub(self, b: Sym) -> Sym {
        Sym(with(|g| g.sub(self.0, b.0)))
    }
}
impl Mul for Sym {
    type Output = Sym;
    fn mul(self, b: Sym) -> Sym {
        Sym(with(|g| g.mul(self.0, b.0)))
    }
}
impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        Sym(with(|g| g.neg(self.0)))
    }
}
impl AddAssign for Sym {
    fn add_assign(&mut self, b: Sym) {
        *self = *self + b;
    }
}
impl SubAssign for Sym {
    fn sub_assign(&mut self, b: Sym) {
        *self = *self - b;
    }
}
impl MulAssign for Sym {
    fn mul_assign(&mut self, b: Sym) {
        *self = *self * b;
    }
}
impl Zero for Sym {
    fn zero() -> Sym {
        Sym(with(|g| g.constant_node(0.0)))
    }
    fn is_zero(&self) -> bool {
        with(|g| g.is(self.0, 0.0))
    }
}
impl One for Sym {
    fn one() -> Sym {
        Sym(with(|g| g.constant_node(1.0)))
    }
}

impl Real for Sym {
    fn constant(x: f64) -> Sym {
        Sym(with(|g| g.constant_node(x)))
    }
    fn sin(self) -> Sym {
        Sym(with(|g| g.sin(self.0)))
    }
    fn cos(self) -> Sym {
        Sym(with(|g| g.cos(self.0)))
    }
    fn sign(self) -> Sym {
        Sym(with(|g| g.sign(self.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph_with(f: impl FnOnce(&mut Graph) -> Vec<Id>) -> (Graph, Vec<Id>) {
        let mut g = Graph::default();
        let ids = f(&mut g);
        (g, ids)
    }

    #[test]
    fn critical_path_is_the_longest_weighted_chain() {
        let (g, roots) = graph_with(|g| {
            let (x, y, q) = (
                g.input(Input::Qd, 0),
                g.input(Input::Qd, 1),
                g.input(Input::Q, 0),
            );
            // Four arithmetic operations on x and y ...
            let a = g.mul(x, y);
            let b = g.add(a, x);
            let c = g.mul(b, y);
            let long = g.sub(c, x);
            // ... against one trig call and one product.
            let s = g.sin(q);
            let short = g.mul(s, x);
            vec![long, short]
        });
        let arithmetic_only = CriticalPath {
            arithmetic: 4,
            trig: 0,
        };
        let through_trig = CriticalPath {
            arithmetic: 1,
            trig: 1,
        };
        assert_eq!(g.critical_path(&roots, 1), arithmetic_only);
        assert_eq!(g.critical_path(&roots, 10), through_trig);
        assert_eq!(through_trig.cycles(3, 40), 43);
        assert_eq!(g.critical_path(&[], 10), CriticalPath::default());
    }

    #[test]
    fn simplification_rules() {
        let (g, ids) = graph_with(|g| {
            let x = g.input(Input::Q, 0);
            let y = g.input(Input::Q, 1);
            let zero = g.constant_node(0.0);
            let one = g.constant_node(1.0);
            let minus_one = g.constant_node(-1.0);
            let nx = g.neg(x);
            let d = g.sub(x, y);
            vec![
                g.add(x, zero),      // x
                g.mul(x, one),       // x
                g.mul(x, zero),      // 0
                g.neg(nx),           // x
                g.add(d, y),         // x
                g.sub(x, x),         // 0
                g.mul(minus_one, x), // −x
                g.add(x, y),
                g.add(y, x), // the same node: commutative operands sorted
            ]
        });
        let x = g.find(Node::Input(Input::Q, 0)).unwrap();
        assert_eq!(&ids[..2], &[x, x]);
        assert_eq!(g.constant(ids[2]), Some(0.0));
        assert_eq!(ids[3], x);
        assert_eq!(ids[4], x);
        assert_eq!(g.constant(ids[5]), Some(0.0));
        assert_eq!(g.node(ids[6]), Node::Neg(x));
        assert_eq!(ids[7], ids[8]);
    }

    #[test]
    fn constants_fold_and_negative_factors_share_products() {
        let (g, ids) = graph_with(|g| {
            let x = g.input(Input::Qd, 0);
            let two = g.constant_node(2.0);
            let three = g.constant_node(3.0);
            let minus_two = g.constant_node(-2.0);
            vec![g.mul(two, three), g.mul(two, x), g.mul(minus_two, x)]
        });
        assert_eq!(g.constant(ids[0]), Some(6.0));
        assert_eq!(g.node(ids[2]), Node::Neg(ids[1]));
    }

    #[test]
    fn derivatives_follow_the_chain_rule() {
        let (mut g, f) = graph_with(|g| {
            let q = g.input(Input::Q, 0);
            let s = g.sin(q);
            vec![g.mul(s, q)] // q sin q
        });
        let mut cache = HashMap::new();
        let d = g.derivative(f[0], (Input::Q, 0), &mut cache);
        let q = 0.7f64;
        let v = g.evaluate(|_, _| q);
        assert!((v[d as usize] - (q.cos() * q + q.sin())).abs() < 1e-15);
    }

    #[test]
    fn build_limited_refuses_past_the_node_budget() {
        let grown = Graph::build_limited(50, || {
            let mut acc = Sym::input(Input::Q, 0);
            for k in 1..100 {
                acc = acc * Sym::input(Input::Q, k) + Sym::constant(k as f64);
            }
            acc
        });
        assert_eq!(grown.err(), Some(50));
        let small = Graph::build_limited(50, || Sym::input(Input::Q, 0) * Sym::input(Input::Q, 1));
        assert!(small.is_ok());
    }

    #[test]
    fn op_counts_count_live_nodes_only() {
        let (g, ids) = graph_with(|g| {
            let x = g.input(Input::Q, 0);
            let y = g.input(Input::Q, 1);
            let _dead = g.mul(x, y);
            let s = g.sin(x);
            vec![g.add(s, y)]
        });
        let c = g.op_counts(&ids);
        assert_eq!((c.adds, c.muls, c.trig), (1, 0, 1));
    }
}

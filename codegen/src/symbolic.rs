//! Building the expression graphs of a model's generated functions:
//! symbolic Algorithm 2.1 [2.87]–[2.106] (recursive form) or the Lagrangian
//! route [2.30]–[2.69] (closed form), the Slotine–Li regressor, under the
//! size budget (an estimate from the structure first, then a graph node
//! limit), and the check that every constant is representable.

use crate::Model;
use crate::compound_angles;
use crate::emit::ScalarType;
use crate::expr::{Graph, Id, Input, Sym};
use crate::frame_slide::{FrameSlide, SlideFrames, frame_slide};
use crate::generate::{Form, GenerateError};
use crate::identities::{Signs, simplify};
use crate::inputs;
use crate::mimic;
use crate::params::ParamLayout;
use crate::regressor_recursive::{self as rr, Route};
use crate::regrouping::regrouped;
use crate::scalar::Real;

/// The symbolic regressor: graph and the id of every entry (row-major).
pub fn symbolic_regressor(model: &Model, layout: ParamLayout) -> (Graph, Vec<Vec<Id>>) {
    let n = model.nq();
    Graph::build(|| {
        let (q, qd, qdd) = inputs::state_inputs(model);
        let y = mimic::reduce_rows(
            model,
            &rr::regressor_projected(model, layout, &q, &qd, &qdd),
        );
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
    let all: Vec<usize> = (0..layout.count(model)).collect();
    let n = model.dof();
    Graph::build(|| {
        let (q, mut qd, mut qdd) = inputs::state_inputs(model);
        if at_rest {
            (qd, qdd) = (vec![Sym::constant(0.0); n], vec![Sym::constant(0.0); n]);
        }
        let theta = inputs::theta_inputs(layout.count(model), &all);
        let tau = rr::inverse_dynamics(model, layout, &q, &qd, &qdd, &theta);
        mimic::reduce(model, &tau)
            .into_iter()
            .map(|s| s.0)
            .collect()
    })
}

/// Every symbolic output of one model, in one graph.
pub struct Symbolic {
    /// The graph holding every output.
    pub graph: Graph,
    /// `Y`, row-major, kept columns only.
    pub y: Vec<Vec<Id>>,
    /// `(Yᵀ s)_k` for the kept columns, `s` an input.
    pub y_transpose_s: Vec<Id>,
    /// The same `Yᵀ s` as the fused kernel computes it beside `tau_fused`
    /// (through the compound angles where that kernel takes them).
    pub y_transpose_s_fused: Vec<Id>,
    /// `τ = Y θ`.
    pub tau: Vec<Id>,
    /// `τ = Y θ` as the fused kernel computes it beside `Yᵀ s` (θ regrouped
    /// or not, whichever costs less there).
    pub tau_fused: Vec<Id>,
    /// `g(q)`.
    pub gravity: Vec<Id>,
    /// `H(q)`.
    pub mass_matrix: Vec<Vec<Id>>,
    /// The Christoffel `C(q, q̇)` (closed form only).
    pub coriolis: Option<Vec<Vec<Id>>>,
    /// How each of the outputs above that take θ is built from it.
    pub regrouped: Regrouped,
}

/// How the outputs that take θ are built from it (as given, regrouped by
/// the exact rules, or in slid frames); the generated functions say so in
/// their docs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Regrouped {
    /// `tau` (and, in the closed form, `coriolis`).
    pub tau: ThetaEntry,
    /// `tau_fused`.
    pub tau_fused: ThetaEntry,
    /// `gravity`.
    pub gravity: ThetaEntry,
    /// `mass_matrix`.
    pub mass_matrix: ThetaEntry,
}

/// How a function that takes θ computes from it: each is the same `Y θ`
/// for every θ, and the generator takes the regrouped, slid or unturned
/// form only where it saves the margin that form must save
/// ([`REGROUPING_MARGIN`], [`crate::frame_slide::SlideFrames`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ThetaEntry {
    /// The θ the function computes from.
    pub theta: ThetaForm,
    /// Whether the bodies symmetric about their joint axes in that θ form
    /// their wrenches before their joints' rotation
    /// ([`crate::axisymmetric`]).
    pub unturned: bool,
    /// The joints (bit `j` for joint `j`) whose bodies move through the
    /// compound angle with their parents ([`crate::compound_angles`]).
    pub compound: u64,
}

/// The θ a function that takes θ computes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ThetaForm {
    /// θ as given.
    #[default]
    Given,
    /// θ regrouped by the exact rules ([`regrouped`]).
    Regrouped,
    /// θ re-expressed in frames slid along the joint axes
    /// ([`crate::frame_slide`]) and regrouped there.
    Slid,
}

impl ThetaForm {
    /// This θ, by `route`.
    fn entry(self, route: Route) -> ThetaEntry {
        ThetaEntry {
            theta: self,
            unturned: route.unturned,
            compound: route.compound,
        }
    }
}

impl Symbolic {
    /// The same outputs with the nodes that are constant multiples of
    /// others merged ([`crate::identities`]).
    pub fn merged(self) -> Symbolic {
        self.merged_with(Signs::Built)
    }

    /// [`Symbolic::merged`], with the `signs`.
    pub fn merged_with(self, signs: Signs) -> Symbolic {
        let flat = |m: &[Vec<Id>]| m.concat();
        let mut groups = vec![
            flat(&self.y),
            self.y_transpose_s.clone(),
            self.y_transpose_s_fused.clone(),
            self.tau.clone(),
            self.tau_fused.clone(),
            self.gravity.clone(),
            flat(&self.mass_matrix),
        ];
        groups.extend(self.coriolis.as_deref().map(flat));
        let m = simplify(&self.graph, &groups, signs);
        Symbolic {
            y: m.matrix(&self.y),
            y_transpose_s: m.vector(&self.y_transpose_s),
            y_transpose_s_fused: m.vector(&self.y_transpose_s_fused),
            tau: m.vector(&self.tau),
            tau_fused: m.vector(&self.tau_fused),
            gravity: m.vector(&self.gravity),
            mass_matrix: m.matrix(&self.mass_matrix),
            coriolis: self.coriolis.as_ref().map(|c| m.matrix(c)),
            regrouped: self.regrouped,
            graph: m.graph,
        }
    }
}

/// Builds the outputs of `form` for the `kept` columns (`kept[k]` is
/// `theta[k]` and column `k` of the emitted `Y`); `slide_frames` says when
/// the recursive form's functions that take θ may compute in slid frames
/// ([`crate::frame_slide`]).
pub fn build_symbolic(
    model: &Model,
    layout: ParamLayout,
    form: Form,
    kept: &[usize],
    size_budget: usize,
    slide_frames: SlideFrames,
) -> Result<Symbolic, GenerateError> {
    let node_limit = size_budget.saturating_mul(NODES_PER_OPERATION);
    let built = match form {
        Form::Recursive => build_recursive(model, layout, kept, node_limit, slide_frames),
        Form::Closed => build_closed(model, layout, kept, node_limit),
    };
    built.map_err(|nodes| over_budget(model, form, nodes, size_budget))
}

/// Algorithm 2.1's outputs; `Err(nodes)` past the node limit.
fn build_recursive(
    model: &Model,
    layout: ParamLayout,
    kept: &[usize],
    node_limit: usize,
    slide_frames: SlideFrames,
) -> Result<Symbolic, usize> {
    let nq = model.nq();
    let built = Graph::build_limited(node_limit, || {
        let (q, qd, qdd) = inputs::state_inputs(model);
        let full = rr::regressor_projected(model, layout, &q, &qd, &qdd);
        let full = mimic::reduce_rows(model, &full);
        let y: Vec<Vec<Id>> = (0..nq)
            .map(|i| kept.iter().map(|&k| full[(i, k)].0).collect())
            .collect();
        let s = mimic::rates(model, &Sym::inputs(Input::S, nq));
        let yts_of = |compound| {
            let yts =
                rr::regressor_transpose_times_routed(model, layout, [&q, &qd, &qdd], &s, compound);
            kept.iter().map(|&k| yts[k]).collect::<Vec<_>>()
        };
        let yts = ids(&yts_of(0));
        let mut forms = ThetaForms::new(model, layout, kept, slide_frames);
        let outputs = theta_outputs(&mut forms, layout, [&q, &qd, &qdd], &yts_of);
        (y, yts, outputs)
    });
    let (graph, (y, y_transpose_s, outputs)) = built?;
    Ok(Symbolic {
        graph,
        y,
        y_transpose_s,
        y_transpose_s_fused: outputs.y_transpose_s_fused,
        tau: outputs.tau,
        tau_fused: outputs.tau_fused,
        gravity: outputs.gravity,
        mass_matrix: outputs.mass_matrix,
        coriolis: None,
        regrouped: outputs.regrouped,
    })
}

/// The outputs of the recursive form that take θ.
struct ThetaOutputs {
    tau: Vec<Id>,
    tau_fused: Vec<Id>,
    y_transpose_s_fused: Vec<Id>,
    gravity: Vec<Id>,
    mass_matrix: Vec<Vec<Id>>,
    regrouped: Regrouped,
}

/// `τ`, `τ` beside `Yᵀ s` (`yts_of` the compound joints), `g` and `H`,
/// each built from θ as given, regrouped or slid, whichever [`cheapest`].
fn theta_outputs(
    forms: &mut ThetaForms,
    layout: ParamLayout,
    [q, qd, qdd]: [&[Sym]; 3],
    yts_of: &dyn Fn(u64) -> Vec<Sym>,
) -> ThetaOutputs {
    let model = forms.model;
    let id = |model: &Model, qd: &[Sym], qdd: &[Sym], theta: &[Sym], route: Route| {
        let tau = rr::inverse_dynamics_routed(model, layout, [q, qd, qdd], theta, route);
        mimic::reduce(model, &tau)
    };
    let tau_of = |model: &Model, theta: &[Sym], route| id(model, qd, qdd, theta, route);
    forms.find_compound(&tau_of);
    let (tau_entry, tau) = forms.cheapest(&tau_of, &[]);
    // `Yᵀ s` of the model's own θ, through the route's compound angles.
    let fused_of = |model: &Model, theta: &[Sym], route: Route| {
        [tau_of(model, theta, route), yts_of(route.compound)].concat()
    };
    let (fused_entry, fused) = forms.cheapest(&fused_of, &[]);
    let (tau_fused, y_transpose_s_fused) = fused.split_at(model.nq());
    let zero = vec![Sym::constant(0.0); model.dof()];
    let gravity_of = |model: &Model, theta: &[Sym], route| id(model, &zero, &zero, theta, route);
    let (gravity_entry, gravity) = forms.cheapest(&gravity_of, &[]);
    let mass_matrix_of = |model: &Model, theta: &[Sym], route| {
        let h = mass_matrix_recursive(model, layout, q, theta, route);
        h.concat().into_iter().map(Sym).collect::<Vec<_>>()
    };
    let (mass_matrix_entry, h) = forms.cheapest(&mass_matrix_of, &[]);
    let nq = model.nq();
    ThetaOutputs {
        tau,
        tau_fused: tau_fused.to_vec(),
        y_transpose_s_fused: y_transpose_s_fused.to_vec(),
        gravity,
        mass_matrix: h.chunks(nq).map(<[Id]>::to_vec).collect(),
        regrouped: Regrouped {
            tau: tau_entry,
            tau_fused: fused_entry,
            gravity: gravity_entry,
            mass_matrix: mass_matrix_entry,
        },
    }
}

/// The symbolic θ of a module in each form its functions may take it.
struct ThetaForms<'m> {
    model: &'m Model,
    layout: ParamLayout,
    /// θ as given (the kept columns inputs, the rest zero).
    given: Vec<Sym>,
    /// Regrouped by the exact rules.
    grouped: Vec<Sym>,
    /// The model in slid frames with `T θ` regrouped there, if any frame
    /// slides.
    slid: Option<(FrameSlide, Vec<Sym>)>,
    /// The saving a slid or unturned form must make; `None`: neither is
    /// built.
    margin: Option<f64>,
    /// The parallel joints whose compound angle saves operations in `τ`
    /// ([`ThetaForms::find_compound`]).
    compound: u64,
}

/// The outputs of a function of (model, θ) by a route.
type ThetaFunction<'a> = dyn Fn(&Model, &[Sym], Route) -> Vec<Sym> + 'a;

impl<'m> ThetaForms<'m> {
    fn new(model: &'m Model, layout: ParamLayout, kept: &[usize], when: SlideFrames) -> Self {
        let mut forms = Self::unslid(model, layout, kept);
        forms.margin = when.margin();
        if forms.margin.is_some() {
            forms.slid = frame_slide(model, layout).map(|slide| {
                let theta = regrouped(&slide.model, layout, &slide.theta(layout, &forms.given));
                (slide, theta)
            });
        }
        forms
    }

    /// As given and regrouped only.
    fn unslid(model: &'m Model, layout: ParamLayout, kept: &[usize]) -> Self {
        let given = inputs::theta_inputs(layout.count(model), kept);
        ThetaForms {
            model,
            layout,
            grouped: regrouped(model, layout, &given),
            given,
            slid: None,
            margin: None,
            compound: 0,
        }
    }

    /// The outputs `of` (model, θ, route) in the form of fewest
    /// operations (with the other outputs `with` of the same function):
    /// regrouped where [`regrouping_pays`]; slid, or by another route,
    /// where the cheapest of those saves the margin more. Counted before
    /// [`simplify`], which may take back a few operations of a route:
    /// counting each candidate simplified alone predicted the emitted
    /// counts worse (the 7-DOF arm's base-reduced inverse dynamics 400 →
    /// 442).
    fn cheapest(&self, of: &ThetaFunction, with: &[Id]) -> (ThetaEntry, Vec<Id>) {
        let (base, theta, mut best) = self.base_form(of, with);
        let mut entry = base.entry(Route::default());
        if let Some(margin) = self.margin {
            let mut bound = (1.0 - margin) * cost(&best, with) as f64;
            for (candidate, out) in self.alternatives(base, theta, of) {
                let c = cost(&out, with) as f64;
                if c < bound {
                    (entry, best, bound) = (candidate, out, c);
                }
            }
        }
        (entry, ids(&best))
    }

    /// θ as given or regrouped, whichever [`regrouping_pays`], with the
    /// outputs from it.
    fn base_form(&self, of: &ThetaFunction, with: &[Id]) -> (ThetaForm, &[Sym], Vec<Sym>) {
        let plain = of(self.model, &self.given, Route::default());
        let grouped = of(self.model, &self.grouped, Route::default());
        if regrouping_pays(&plain, &grouped, with) {
            (ThetaForm::Regrouped, &self.grouped, grouped)
        } else {
            (ThetaForm::Given, &self.given, plain)
        }
    }

    /// The parallel joints to move by their compound angles: added one at a
    /// time, in joint order, where `of` (the inverse dynamics) then costs
    /// fewer operations, from θ as [`ThetaForms::base_form`] takes it. Per
    /// joint, because it pays where the grandparent's motion is simple (the
    /// PUMA's joint 3 under the base joint) and not further out (a UR arm's
    /// joint 4 under two turned joints: 13 operations more).
    fn find_compound(&mut self, of: &ThetaFunction) {
        if self.margin.is_none() {
            return;
        }
        let (_, theta, _) = self.base_form(of, &[]);
        let theta = theta.to_vec();
        let cost_of = |compound| {
            cost(
                &of(
                    self.model,
                    &theta,
                    Route {
                        unturned: false,
                        compound,
                    },
                ),
                &[],
            )
        };
        let mut best = cost_of(0);
        let mut joints = 0;
        for j in compound_angles::parallel_joints(self.model) {
            let c = cost_of(joints | 1 << j);
            if c < best {
                (best, joints) = (c, joints | 1 << j);
            }
        }
        self.compound = joints;
    }

    /// The outputs in the slid frames, and from the base form `base` (θ
    /// `theta`) and the slid one by the other routes where they differ
    /// (symmetric bodies unturned, the compound angles of
    /// [`ThetaForms::find_compound`]'s joints).
    fn alternatives(
        &self,
        base: ThetaForm,
        theta: &[Sym],
        of: &ThetaFunction,
    ) -> Vec<(ThetaEntry, Vec<Sym>)> {
        let slid = self
            .slid
            .iter()
            .map(|(s, t)| (ThetaForm::Slid, &s.model, &t[..]));
        let compounds: &[u64] = if self.compound == 0 {
            &[0]
        } else {
            &[0, self.compound]
        };
        let mut out = vec![];
        for (form, model, theta) in std::iter::once((base, self.model, theta)).chain(slid) {
            let symmetric = crate::axisymmetric::any_symmetric(model, self.layout, theta);
            for unturned in [false, true] {
                for &compound in compounds {
                    let plain = !unturned && compound == 0;
                    if (plain && form != ThetaForm::Slid) || (unturned && !symmetric) {
                        continue;
                    }
                    let route = Route { unturned, compound };
                    out.push((form.entry(route), of(model, theta, route)));
                }
            }
        }
        out
    }
}

/// Whether outputs cost clearly fewer operations built from θ regrouped by
/// the exact rules ([`regrouped`], the same `Y θ` from fewer parameters)
/// than from θ as given, counted with the other outputs `with` of the same
/// function (`Yᵀ s` for a fused kernel, which computes every column
/// anyway). The rules pay on frames with DH structure (PUMA 560 inverse
/// dynamics 640 → 599 operations, mass matrix 704 → 574, gravity 123 → 80)
/// and cost on general rotations (a 6-DOF chain with full inertias: 1 003
/// → 1 131). A saving under [`REGROUPING_MARGIN`] is not taken: the sums
/// of θ' are computed first and stay live, and in the PUMA's Slotine–Li
/// kernel 3 % fewer operations were 5 % more instructions.
fn regrouping_pays(plain: &[Sym], grouped: &[Sym], with: &[Id]) -> bool {
    regrouping_saves(plain, grouped, with, REGROUPING_MARGIN)
}

/// Whether the regrouped outputs cost less than `1 − margin` times the
/// plain ones (with `with`).
fn regrouping_saves(plain: &[Sym], grouped: &[Sym], with: &[Id], margin: f64) -> bool {
    (cost(grouped, with) as f64) < (1.0 - margin) * cost(plain, with) as f64
}

/// Operations of `out` with the other outputs `with` of the same function.
fn cost(out: &[Sym], with: &[Id]) -> usize {
    let roots = roots(out, with);
    Sym::with_graph(|g| g.op_counts(&roots).total())
}

/// The nodes of `out` and `with`.
fn roots(out: &[Sym], with: &[Id]) -> Vec<Id> {
    out.iter()
        .map(|t| t.0)
        .chain(with.iter().copied())
        .collect()
}

/// The fraction of a function's operations regrouping must save.
pub const REGROUPING_MARGIN: f64 = 0.05;

fn ids(values: &[Sym]) -> Vec<Id> {
    values.iter().map(|v| v.0).collect()
}

/// Whether the closed form's torques are built from the regrouped θ: when
/// the recursive inverse dynamics costs less from it at all (building the
/// Lagrangian twice would double its cost). No margin: contracting the
/// Lagrangian with fewer parameters saves more than the recursion does
/// (the 4-DOF case study: 3 % fewer operations recursively, 18 % in closed
/// form; the PUMA's closed inverse dynamics ran 1.37 → 0.87 µs).
fn closed_form_regroups(model: &Model, layout: ParamLayout, kept: &[usize]) -> bool {
    let (_, pays) = Graph::build(|| {
        let (q, qd, qdd) = inputs::state_inputs(model);
        let theta = inputs::theta_inputs(layout.count(model), kept);
        let tau_of = |theta: &[Sym]| rr::inverse_dynamics(model, layout, &q, &qd, &qdd, theta);
        regrouping_saves(
            &tau_of(&theta),
            &tau_of(&regrouped(model, layout, &theta)),
            &[],
            0.0,
        )
    });
    pays
}

/// The Lagrangian (closed-form) outputs, `Yᵀ s` as the sum over rows;
/// `Err(nodes)` past the node limit.
fn build_closed(
    model: &Model,
    layout: ParamLayout,
    kept: &[usize],
    node_limit: usize,
) -> Result<Symbolic, usize> {
    let regroup = closed_form_regroups(model, layout, kept);
    let cf =
        crate::regressor_closed_form::closed_form_with(model, layout, kept, regroup, node_limit)?;
    let y: Vec<Vec<Id>> =
        cf.y.iter()
            .map(|row| kept.iter().map(|&k| row[k]).collect())
            .collect();
    let mut graph = cf.graph;
    let y_transpose_s: Vec<Id> = (0..kept.len())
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
        y_transpose_s_fused: y_transpose_s.clone(),
        y_transpose_s,
        tau_fused: cf.tau.clone(),
        tau: cf.tau,
        gravity: cf.gravity,
        mass_matrix: cf.mass_matrix,
        coriolis: Some(cf.coriolis),
        regrouped: {
            let form = if regroup {
                ThetaForm::Regrouped
            } else {
                ThetaForm::Given
            };
            let entry = form.entry(Route::default());
            Regrouped {
                tau: entry,
                tau_fused: entry,
                gravity: entry,
                mass_matrix: entry,
            }
        },
    })
}

/// `H(q)` from Algorithm 2.1's inverse dynamics without gravity at `q̇ = 0`,
/// `q̈ = e_j` (column `j`, rotor inertia included with the drive columns;
/// `q` of every joint): only the lower triangle is formed, so column `j`'s
/// backward pass ends at coordinate `j` (the composite-rigid-body
/// algorithm's work, as the graph removes the rest), and mirrored.
fn mass_matrix_recursive(
    model: &Model,
    layout: ParamLayout,
    q: &[Sym],
    theta: &[Sym],
    route: Route,
) -> Vec<Vec<Id>> {
    let flat = model.with_gravity(nalgebra::Vector3::zeros());
    let (n, nq) = (model.dof(), model.nq());
    let rest = vec![Sym::constant(0.0); n];
    let mut h = vec![vec![0; nq]; nq];
    for j in 0..nq {
        let mut e = vec![Sym::constant(0.0); nq];
        e[j] = Sym::constant(1.0);
        let qdd = mimic::rates(model, &e);
        let torque = rr::inverse_dynamics_routed(&flat, layout, [q, &rest, &qdd], theta, route);
        let column = mimic::reduce(model, &torque);
        for i in j..nq {
            (h[i][j], h[j][i]) = (column[i].0, column[i].0);
        }
    }
    h
}

/// The tool-frame functions' outputs, in a graph of their own.
pub struct ToolSymbolic {
    /// The graph holding every output.
    pub graph: Graph,
    /// Frame origin, base frame (3).
    pub position: Vec<Id>,
    /// Rotation, row-major (3 × 3).
    pub rotation: Vec<Vec<Id>>,
    /// `J` (6 × coordinates), rows `[v; ω]`.
    pub jacobian: Vec<Vec<Id>>,
    /// `J̇ q̇` (6).
    pub bias: Vec<Id>,
    /// `J̇` (6 × coordinates).
    pub jacobian_rate: Vec<Vec<Id>>,
    /// `Jᵀ w` (coordinates).
    pub jacobian_transpose_w: Vec<Id>,
}

impl ToolSymbolic {
    /// The same outputs with proportional nodes merged
    /// ([`crate::identities`]), with the `signs`.
    pub fn merged(self, signs: Signs) -> ToolSymbolic {
        let groups = [
            [self.position.clone(), self.rotation.concat()].concat(),
            self.jacobian.concat(),
            self.bias.clone(),
            self.jacobian_rate.concat(),
            self.jacobian_transpose_w.clone(),
        ];
        let m = simplify(&self.graph, &groups, signs);
        ToolSymbolic {
            position: m.vector(&self.position),
            rotation: m.matrix(&self.rotation),
            jacobian: m.matrix(&self.jacobian),
            bias: m.vector(&self.bias),
            jacobian_rate: m.matrix(&self.jacobian_rate),
            jacobian_transpose_w: m.vector(&self.jacobian_transpose_w),
            graph: m.graph,
        }
    }
}

/// The tool functions of `frame` in the coordinates (mimic columns folded:
/// `J = J_joints G`), under a node limit.
///
/// # Errors
/// The node limit reached.
pub fn symbolic_tool(
    model: &Model,
    frame: &crate::model::Frame,
    node_limit: usize,
) -> Result<ToolSymbolic, usize> {
    let nq = model.nq();
    let built = Graph::build_limited(node_limit, || {
        let (q, qd) = inputs::position_velocity_inputs(model);
        let k = crate::kinematics::tool_kinematics(model, frame, &q, &qd);
        let fold = |per_joint: &[[Sym; 6]]| {
            let mut matrix = vec![vec![Sym::constant(0.0); nq]; 6];
            for (column, c) in per_joint.iter().zip(model.coupling()) {
                for (r, row) in matrix.iter_mut().enumerate() {
                    row[c.coordinate] += Sym::constant(c.multiplier) * column[r];
                }
            }
            matrix
        };
        let jacobian = fold(&k.columns);
        let jacobian_rate = fold(&k.column_rates);
        let w = Sym::inputs(Input::W, 6);
        let jtw: Vec<Sym> = (0..nq)
            .map(|c| (0..6).fold(Sym::constant(0.0), |acc, r| acc + jacobian[r][c] * w[r]))
            .collect();
        let ids = |v: &[Sym]| v.iter().map(|s| s.0).collect::<Vec<Id>>();
        (
            ids(k.position.as_slice()),
            (0..3)
                .map(|r| (0..3).map(|c| k.rotation[(r, c)].0).collect())
                .collect(),
            jacobian.iter().map(|row| ids(row)).collect(),
            ids(&k.bias),
            jacobian_rate.iter().map(|row| ids(row)).collect(),
            ids(&jtw),
        )
    });
    let (graph, (position, rotation, jacobian, bias, jacobian_rate, jacobian_transpose_w)) = built?;
    Ok(ToolSymbolic {
        graph,
        position,
        rotation,
        jacobian,
        bias,
        jacobian_rate,
        jacobian_transpose_w,
    })
}

/// Graph nodes allowed per operation of the size budget: the graph also
/// holds dead and intermediate nodes, so it may grow past the operation
/// count, but never unboundedly.
pub(crate) const NODES_PER_OPERATION: usize = 2;

pub(crate) fn over_budget(
    model: &Model,
    form: Form,
    nodes: usize,
    size_budget: usize,
) -> GenerateError {
    let other_form = match form {
        Form::Closed => "use the recursive form (--form recursive), ",
        Form::Recursive => "",
    };
    GenerateError(format!(
        "{form:?} form of '{}' ({} DOF) stopped at {nodes} graph nodes, past the size budget of {size_budget} operations: \
         lock joints to reduce it, {other_form}or raise the budget (Config::size_budget, --size-budget)",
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
pub(crate) fn check_representable(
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

/// The Slotine–Li regressor `Y(q, q̇, q̇_r, q̈_r)` for the kept columns
/// (built by the caller in a graph of its own), with `Y θ` and `Yᵀ s` from
/// the same entries (`θ`, `s` inputs): the fused kernel of Algorithm 3.2.
pub(crate) struct SlotineLiRoots {
    /// `Y`, row-major, kept columns.
    pub y: Vec<Vec<Id>>,
    /// `Y θ`.
    pub tau: Vec<Id>,
    /// `Yᵀ s` for the kept columns.
    pub y_transpose_s: Vec<Id>,
    /// How `tau` is built from θ.
    pub regrouped: ThetaEntry,
}

impl SlotineLiRoots {
    /// `graph` and these roots with proportional nodes merged
    /// ([`crate::identities`]), with the `signs`.
    pub(crate) fn merged(self, graph: &Graph, signs: Signs) -> (Graph, SlotineLiRoots) {
        let groups = [
            self.y.concat(),
            self.tau.clone(),
            self.y_transpose_s.clone(),
        ];
        let m = simplify(graph, &groups, signs);
        let merged = SlotineLiRoots {
            y: m.matrix(&self.y),
            tau: m.vector(&self.tau),
            y_transpose_s: m.vector(&self.y_transpose_s),
            regrouped: self.regrouped,
        };
        (m.graph, merged)
    }
}

pub(crate) fn slotine_li_roots(
    model: &Model,
    layout: ParamLayout,
    kept: &[usize],
) -> SlotineLiRoots {
    let n = model.nq();
    let (q, qd) = inputs::position_velocity_inputs(model);
    let qd_ref = mimic::rates(model, &Sym::inputs(Input::QdRef, n));
    let qdd_ref = mimic::rates(model, &Sym::inputs(Input::QddRef, n));
    let y = crate::regressor_slotine_li::regressor_slotine_li(
        model, layout, &q, &qd, &qd_ref, &qdd_ref,
    );
    let y = mimic::reduce_rows(model, &y);
    let s = mimic::rates(model, &Sym::inputs(Input::S, n));
    let state = [&q[..], &qd[..], &qd_ref[..], &qdd_ref[..]];
    let yts = crate::regressor_slotine_li::transpose_times(model, layout, state, &s);
    let y_transpose_s: Vec<Id> = kept.iter().map(|&k| yts[k].0).collect();
    // Unslid forms build no unturned variant.
    let tau_of = |model: &Model, theta: &[Sym], _unturned| {
        mimic::reduce(
            model,
            &crate::regressor_slotine_li::torque(model, layout, state, theta),
        )
    };
    // Not slid: the slid torque shares nodes with the Slotine–Li regressor
    // that stop `identities` from merging them there (PUMA 560: kernel
    // 1 063 → 1 057 operations, regressor 909 → 918).
    let (entry, tau) = ThetaForms::unslid(model, layout, kept).cheapest(&tau_of, &y_transpose_s);
    SlotineLiRoots {
        y: (0..n)
            .map(|i| kept.iter().map(|&k| y[(i, k)].0).collect())
            .collect(),
        tau,
        y_transpose_s,
        regrouped: entry,
    }
}

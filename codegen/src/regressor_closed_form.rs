//! The closed-form regressor by the Lagrangian route, thesis [2.30]–[2.69]:
//! each link Lagrangian is linear in the link's parameters,
//! `l_i = ℓ_i(q, q̇)ᵀ θ⁽ⁱ⁾` [2.31], and
//! `Y⁽ⁱ⁾ = d/dt(∂ℓ_i/∂q̇) − ∂ℓ_i/∂q` [2.36], applied symbolically in the
//! expression graph.
//!
//! The coefficients come from the link Jacobians and rotations [2.45]–[2.47]:
//! `⁰v = J_v q̇` (frame origin), `ω = ⁰Rᵀ J_ω q̇`, `u = −m ⁰gᵀ(⁰P + ⁰R p)`,
//! extracted with the Appendix A identities: [A.3] for `m·p`
//! (`⁰Rᵀ(J_v q̇ × J_ω q̇)`), [A.22]–[A.34] for the quadratic `θ4` terms and
//! [A.11] for `θ3`. The mass matrix `H = ∂²T/∂q̇²` and the Christoffel
//! Coriolis matrix come from the same kinetic coefficients.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

use crate::Model;
use crate::expr::{Graph, Id, Input, Sym};
use crate::model::JointKind;
use crate::params::{ParamKind, ParamLayout};
use crate::regressor_recursive::{joint_placement, snap};
use crate::scalar::Real;

/// A body orientation `⁰R = S · Rot(a, φ) · T` in which consecutive
/// parallel revolute axes share one angle `φ = ±q_j ± q_k …`: the product
/// `Rot(a, q_j) M Rot(b, q_k)` with `M b = ±a` is `Rot(a, q_j ± q_k) M`, so
/// `cos(q_j + q_k)` is one node instead of an expanded product of sines and
/// cosines (what the thesis's hand expansion writes as `c12`).
#[derive(Clone)]
struct AngleGroup {
    /// Orientation of the frame where the group starts (symbolic).
    start: Matrix3<Sym>,
    /// The common axis in the start frame.
    axis: Vector3<f64>,
    angle: Sym,
    /// Constant rotation after the group's rotation.
    tail: Matrix3<f64>,
}

impl AngleGroup {
    fn matrix(&self) -> Matrix3<Sym> {
        let a = self.axis;
        let aat = a * a.transpose();
        let constant = |m: Matrix3<f64>| m.map(|x| Sym::constant(snap(x)));
        let (s, c) = (self.angle.sin(), self.angle.cos());
        let rot = constant(Matrix3::identity() - aat).map(|x| x * c)
            + constant(a.cross_matrix()).map(|x| x * s)
            + constant(aat);
        self.start * rot * constant(self.tail)
    }

    /// Body `i`'s orientation from its parent's group and orientation.
    fn extend(
        model: &Model,
        i: usize,
        q: Sym,
        parent: Option<(&AngleGroup, &Matrix3<Sym>)>,
    ) -> AngleGroup {
        let joint = &model.joints[i];
        let r_o = *joint.origin.rotation.to_rotation_matrix().matrix();
        let a = joint.axis.into_inner();
        let Some((group, parent_rot)) = parent else {
            return AngleGroup {
                start: r_o.map(|x| Sym::constant(snap(x))),
                axis: a,
                angle: match joint.kind {
                    JointKind::Revolute => q,
                    JointKind::Prismatic => Sym::constant(0.0),
                },
                tail: Matrix3::identity(),
            };
        };
        let m = group.tail * r_o;
        match joint.kind {
            JointKind::Prismatic => AngleGroup {
                tail: m,
                ..group.clone()
            },
            JointKind::Revolute => {
                let along = m * a;
                if (along - group.axis).amax() < 1e-12 {
                    AngleGroup {
                        angle: group.angle + q,
                        tail: m,
                        ..group.clone()
                    }
                } else if (along + group.axis).amax() < 1e-12 {
                    AngleGroup {
                        angle: group.angle - q,
                        tail: m,
                        ..group.clone()
                    }
                } else {
                    AngleGroup {
                        start: parent_rot * r_o.map(|x| Sym::constant(snap(x))),
                        axis: a,
                        angle: q,
                        tail: Matrix3::identity(),
                    }
                }
            }
        }
    }
}

/// The Lagrangian coefficients of every parameter column, split into the
/// kinetic part (quadratic in q̇) and the potential part (q only). Drive
/// friction columns are not Lagrangian: their entries are `None`.
pub struct Coefficients {
    /// `ℓ_T` per column: the kinetic-energy coefficients.
    pub kinetic: Vec<Sym>,
    /// `ℓ_U` per column: the potential-energy coefficients.
    pub potential: Vec<Sym>,
}

/// `ℓ_T` and `ℓ_U` of every column for symbolic `q`, `q̇`.
pub fn coefficients(model: &Model, layout: ParamLayout, q: &[Sym], qd: &[Sym]) -> Coefficients {
    let n = model.dof();
    let zero = Sym::constant(0.0);
    let half = Sym::constant(0.5);
    let gravity = model.gravity.map(Sym::constant);
    let mut rot: Vec<Matrix3<Sym>> = Vec::with_capacity(n);
    let mut pos: Vec<Vector3<Sym>> = Vec::with_capacity(n);
    let mut kinetic = vec![zero; layout.count(model)];
    let mut potential = vec![zero; layout.count(model)];
    let mut groups: Vec<AngleGroup> = Vec::with_capacity(n);
    for i in 0..n {
        let joint = &model.joints[i];
        let (_, p) = joint_placement(model, i, q[i]);
        let group = AngleGroup::extend(model, i, q[i], joint.parent.map(|k| (&groups[k], &rot[k])));
        rot.push(group.matrix());
        pos.push(match joint.parent {
            Some(k) => pos[k] + rot[k] * p,
            None => p,
        });
        groups.push(group);
        // Jacobian columns of frame i's origin (base axes), times q̇.
        let mut jv = Vector3::repeat(zero);
        let mut jw = Vector3::repeat(zero);
        for j in model.ancestors(i) {
            let axis = rot[j] * model.joints[j].axis.into_inner().map(Sym::constant);
            match model.joints[j].kind {
                JointKind::Revolute => {
                    jw += axis * qd[j];
                    jv += axis.cross(&(pos[i] - pos[j])) * qd[j];
                }
                JointKind::Prismatic => jv += axis * qd[j],
            }
        }
        let mut write =
            |offset: usize, rot0: &Matrix3<Sym>, pos0: &Vector3<Sym>, jv: Vector3<Sym>| {
                let (kin, pot) = block_coefficients(layout.kind, rot0, pos0, jv, jw, &gravity);
                kinetic[offset..offset + kin.len()].copy_from_slice(&kin);
                potential[offset..offset + pot.len()].copy_from_slice(&pot);
            };
        write(layout.body_offset(i), &rot[i], &pos[i], jv);
        // Attachments: the frame at the offset, velocity of its origin.
        for (a, attachment) in model
            .attachments
            .iter()
            .enumerate()
            .filter(|(_, a)| a.body == i)
        {
            let r_off = attachment
                .offset
                .rotation
                .to_rotation_matrix()
                .matrix()
                .map(|x| Sym::constant(snap(x)));
            let p_off = attachment
                .offset
                .translation
                .vector
                .map(|x| Sym::constant(snap(x)));
            let arm = rot[i] * p_off;
            write(
                layout.attachment_offset(model, a),
                &(rot[i] * r_off),
                &(pos[i] + arm),
                jv + jw.cross(&arm),
            );
        }
        if layout.drive {
            kinetic[layout.drive_offset(model, i)] = half * qd[i] * qd[i];
        }
    }
    Coefficients { kinetic, potential }
}

/// The kinetic and potential coefficients of one inertial block whose frame
/// has orientation `rot0` and origin `pos0` (base frame), origin velocity
/// `jv = J_v q̇` and angular velocity `jw = J_ω q̇` (base axes).
fn block_coefficients(
    kind: ParamKind,
    rot0: &Matrix3<Sym>,
    pos0: &Vector3<Sym>,
    jv: Vector3<Sym>,
    jw: Vector3<Sym>,
    gravity: &Vector3<Sym>,
) -> (Vec<Sym>, Vec<Sym>) {
    let zero = Sym::constant(0.0);
    let half = Sym::constant(0.5);
    let rt = rot0.transpose();
    let (v, w) = (rt * jv, rt * jw);
    let g_body = rt * gravity;
    let vxw = v.cross(&w);
    // m: ½|J_v q̇|² + ⁰gᵀ ⁰P;  m·p: ⁰Rᵀ(J_v q̇ × J_ω q̇) + ⁰Rᵀ ⁰g  [A.3]
    let mut kinetic = vec![half * v.dot(&v), vxw[0], vxw[1], vxw[2]];
    let mut potential = vec![gravity.dot(pos0), g_body[0], g_body[1], g_body[2]];
    let sq = |a: usize| w[a] * w[a];
    let (xx, yy, zz) = (half * sq(0), half * sq(1), half * sq(2));
    let (xy, xz, yz) = (w[0] * w[1], w[0] * w[2], w[1] * w[2]);
    match kind {
        // ½ ωᵀ I_O ω with I_O = [Ixx, Ixy, Iyy, Ixz, Iyz, Izz] tensor entries.
        ParamKind::Ten => kinetic.extend([xx, xy, yy, xz, yz, zz]),
        // θ4 = m[px², py², pz², px·py, px·pz, py·pz]: ½ ωᵀ(|p|²1 − ppᵀ)ω
        // [A.22]–[A.34]; θ3 = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], positive
        // products: ½ ωᵀ ᶜI ω [A.11].
        ParamKind::Sixteen => kinetic.extend([
            yy + zz,
            xx + zz,
            xx + yy,
            -xy,
            -xz,
            -yz,
            xx,
            yy,
            zz,
            -xy,
            -xz,
            -yz,
        ]),
    }
    potential.resize(kinetic.len(), zero);
    (kinetic, potential)
}

/// The symbolic closed-form products of one model.
pub struct ClosedForm {
    /// The graph holding every output.
    pub graph: Graph,
    /// `Y[row][column]`.
    pub y: Vec<Vec<Id>>,
    /// `τ = Y θ` with θ an input.
    pub tau: Vec<Id>,
    /// `g(q) = −∂(Σ ℓ_U θ)/∂q`.
    pub gravity: Vec<Id>,
    /// `H(q) = Σ θ ∂²ℓ_T/∂q̇²` (plus rotor inertia), symmetric by construction.
    pub mass_matrix: Vec<Vec<Id>>,
    /// Christoffel `C_ij = Σ_k ½(∂H_ij/∂q_k + ∂H_ik/∂q_j − ∂H_jk/∂q_i) q̇_k`.
    pub coriolis: Vec<Vec<Id>>,
}

/// Builds `Y`, `τ`, `g`, `H` and `C` in closed form, with every column's
/// parameter an input.
pub fn closed_form(model: &Model, layout: ParamLayout) -> ClosedForm {
    let all: Vec<usize> = (0..layout.count(model)).collect();
    closed_form_with(model, layout, &all, usize::MAX).expect("no node limit")
}

/// As [`closed_form`] for a subset of the columns: parameter `kept[k]` is
/// input `theta[k]`, the others are zero (dropped columns). Stops with
/// `Err(nodes)` once the graph grows past `node_limit` nodes.
// H and C are filled by (i, j) index: H symmetrically, C from three
// derivatives of H with permuted indices.
#[allow(clippy::needless_range_loop)]
pub fn closed_form_with(
    model: &Model,
    layout: ParamLayout,
    kept: &[usize],
    node_limit: usize,
) -> Result<ClosedForm, usize> {
    // Rows and derivatives are in the coordinates: with mimic joints, the
    // Lagrangian of the joint motion expressed in them (crate::mimic).
    let n = model.nq();
    let count = layout.count(model);
    let (graph, result) = Graph::build(|| {
        let (q, qd) = crate::inputs::position_velocity_inputs(model);
        let joint_qd = qd.clone();
        let theta = crate::inputs::theta_inputs(count, kept);
        let c = coefficients(model, layout, &q, &qd);
        Sym::with_graph(|g| {
            let mut cache = HashMap::new();
            let var = |kind: Input, r: usize| (kind, r as u32);
            // Euler–Lagrange operator per column [2.36].
            let mut y = vec![vec![0; count]; n];
            for (k, (lt, lu)) in c.kinetic.iter().zip(&c.potential).enumerate() {
                if g.len() > node_limit {
                    return Err(g.len());
                }
                for (r, row) in y.iter_mut().enumerate() {
                    let p = g.derivative(lt.0, var(Input::Qd, r), &mut cache);
                    let dt = g.time_derivative(p, n, &mut cache);
                    let dq_t = g.derivative(lt.0, var(Input::Q, r), &mut cache);
                    let dq_u = g.derivative(lu.0, var(Input::Q, r), &mut cache);
                    let a = g.sub(dt, dq_t);
                    row[k] = g.sub(a, dq_u);
                }
            }
            if layout.drive {
                // Friction F_v q̇_j + F_c sign(q̇_j) of joint j acts on its
                // coordinate with the multiplier (generalised force).
                for (j, c) in model.coupling().iter().enumerate() {
                    let c0 = layout.drive_offset(model, j);
                    let a = g.constant_node(c.multiplier);
                    let rate = joint_qd[j].0;
                    let sign = g.sign(rate);
                    y[c.coordinate][c0 + 1] = g.mul(a, rate);
                    y[c.coordinate][c0 + 2] = g.mul(a, sign);
                }
            }
            let dot = |g: &mut Graph, terms: &mut dyn Iterator<Item = (Id, Id)>| {
                let mut acc = g.constant_node(0.0);
                for (a, b) in terms {
                    let p = g.mul(a, b);
                    acc = g.add(acc, p);
                }
                acc
            };
            let potential: Vec<(Id, Id)> = c
                .potential
                .iter()
                .map(|s| s.0)
                .zip(theta.iter().map(|t| t.0))
                .collect();
            let u = dot(g, &mut potential.into_iter());
            let gravity: Vec<Id> = (0..n)
                .map(|r| {
                    let d = g.derivative(u, var(Input::Q, r), &mut cache);
                    g.neg(d)
                })
                .collect();
            let kinetic: Vec<(Id, Id)> = c
                .kinetic
                .iter()
                .map(|s| s.0)
                .zip(theta.iter().map(|t| t.0))
                .collect();
            let t = dot(g, &mut kinetic.into_iter());
            // τ from the contracted Lagrangian T = ℓ_Tᵀθ (and g from ℓ_Uᵀθ): one
            // Euler–Lagrange operator on a scalar instead of Y θ; friction
            // is not Lagrangian and is added as F_v q̇ + F_c sign(q̇).
            let tau: Vec<Id> = (0..n)
                .map(|r| {
                    let p = g.derivative(t, var(Input::Qd, r), &mut cache);
                    let dt = g.time_derivative(p, n, &mut cache);
                    let dq = g.derivative(t, var(Input::Q, r), &mut cache);
                    let mut tau_r = g.sub(dt, dq);
                    tau_r = g.add(tau_r, gravity[r]);
                    if layout.drive {
                        let joints = model.coupling().into_iter().enumerate();
                        for (j, _) in joints.filter(|(_, c)| c.coordinate == r) {
                            let c0 = layout.drive_offset(model, j);
                            for col in [c0 + 1, c0 + 2] {
                                let term = g.mul(theta[col].0, y[r][col]);
                                tau_r = g.add(tau_r, term);
                            }
                        }
                    }
                    tau_r
                })
                .collect();
            let mut h = vec![vec![0; n]; n];
            for i in 0..n {
                let di = g.derivative(t, var(Input::Qd, i), &mut cache);
                for j in i..n {
                    let hij = g.derivative(di, var(Input::Qd, j), &mut cache);
                    h[i][j] = hij;
                    h[j][i] = hij;
                }
            }
            let mut dh = |g: &mut Graph, i: usize, j: usize, k: usize| {
                g.derivative(h[i][j], var(Input::Q, k), &mut cache)
            };
            let mut cor = vec![vec![0; n]; n];
            for i in 0..n {
                for j in 0..n {
                    let mut acc = g.constant_node(0.0);
                    for k in 0..n {
                        let (a, b, c) = (dh(g, i, j, k), dh(g, i, k, j), dh(g, j, k, i));
                        let s = g.add(a, b);
                        let s = g.sub(s, c);
                        let half = g.constant_node(0.5);
                        let s = g.mul(half, s);
                        let qdk = g.input(Input::Qd, k as u32);
                        let term = g.mul(s, qdk);
                        acc = g.add(acc, term);
                    }
                    cor[i][j] = acc;
                }
            }
            Ok((y, tau, gravity, h, cor))
        })
    });
    let (y, tau, gravity, mass_matrix, coriolis) = result?;
    Ok(ClosedForm {
        graph,
        y,
        tau,
        gravity,
        mass_matrix,
        coriolis,
    })
}

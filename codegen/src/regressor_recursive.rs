//! The recursive regressor, thesis Algorithm 2.1 [2.87]–[2.106],
//! for the 16-parameter (thesis) and the 10-parameter (standard) vectors,
//! on chains and trees, with general joint axes and prismatic joints
//! [2.3a]–[2.5a].
//!
//! Generic over [`Real`]: with `f64` it is the run-time (generic) regressor;
//! with expression-graph nodes it builds the symbolic regressor that the
//! code generator emits.
//!
//! The inward pass of Algorithm 2.1 is linear and separates by column
//! block: the block of body `d` in `Λ_i, Π_i` is nonzero only for the
//! ancestors `i` of `d`. So each body's 6 × k block (force rows `A_d`
//! [2.88], moment rows `Φ_d + E_d` [2.90]–[2.94], here about the body
//! origin) is transported up its ancestor chain with
//! `Λ ← R Λ`, `Π ← R Π + Ω(P) R Λ` [2.102]–[2.105], and row `i` of `Y`
//! reads `aᵢᵀ Π` (revolute) or `aᵢᵀ Λ` (prismatic) [2.106]. No structurally
//! zero block is ever formed.

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::axisymmetric;
use crate::compound_angles::{self, Compound};
use crate::model::{JointKind, Model};
use crate::params::{ParamKind, ParamLayout};
use crate::scalar::Real;
use crate::spatial::{Force, Motion};

/// Rounds geometry constants that are zero or ±1 up to floating-point noise
/// (e.g. `cos 90°`), so that the symbolic graph sees the exact structure.
pub fn snap(x: f64) -> f64 {
    if x.abs() < 1e-13 {
        0.0
    } else if (x.abs() - 1.0).abs() < 1e-13 {
        x.signum()
    } else {
        x
    }
}

pub(crate) fn constant_matrix<T: Real>(m: &Matrix3<f64>) -> Matrix3<T> {
    m.map(|x| T::constant(snap(x)))
}

pub(crate) fn constant_vector<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    v.map(|x| T::constant(snap(x)))
}

/// Outward-pass quantities of every body, in its own frame [2.3]–[2.5].
pub struct Kinematics<T: Real> {
    /// `R(parent → i)`: body `i`'s axes in the parent frame.
    pub rot: Vec<Matrix3<T>>,
    /// `P(parent, i)`: body `i`'s origin in the parent frame.
    pub pos: Vec<Vector3<T>>,
    /// Angular velocity of each body (own axes).
    pub w: Vec<Vector3<T>>,
    /// Angular acceleration of each body (own axes).
    pub wd: Vec<Vector3<T>>,
    /// Linear acceleration of the body origin, gravity included as a base
    /// acceleration `v̇₀ = −g`.
    pub vd: Vec<Vector3<T>>,
}

/// Joint placement `R(parent → i)`, `P(parent, i)` at position `q`.
/// Revolute about unit axis `a`: `R = R_o (c (1 − a aᵀ) + s Ω(a) + a aᵀ)`.
pub fn joint_placement<T: Real>(model: &Model, i: usize, q: T) -> (Matrix3<T>, Vector3<T>) {
    let joint = &model.joints[i];
    let r_o = *joint.origin.rotation.to_rotation_matrix().matrix();
    let p_o = joint.origin.translation.vector;
    let a = joint.axis.into_inner();
    match joint.kind {
        JointKind::Revolute => (axis_rotation(&r_o, &a, q), constant_vector(&p_o)),
        JointKind::Prismatic => {
            let dir = constant_vector::<T>(&(r_o * a));
            (
                constant_matrix(&r_o),
                constant_vector::<T>(&p_o) + dir.map(|x| x * q),
            )
        }
    }
}

/// `pre · (c (1 − a aᵀ) + s Ω(a) + a aᵀ)`, the rotation by `q` about the
/// unit axis `a` after the constant rotation `pre` (folded into the
/// constants, so that the graph multiplies `c` and `s` once per entry).
pub(crate) fn axis_rotation<T: Real>(pre: &Matrix3<f64>, a: &Vector3<f64>, q: T) -> Matrix3<T> {
    let turn = Turn::new(pre, a, &Matrix3::identity());
    turn.at(q.sin(), q.cos())
}

/// `pre · Rot(a, φ) · post` as its three constant parts, folded.
pub(crate) struct Turn<T: Real> {
    cos_part: Matrix3<T>,
    sin_part: Matrix3<T>,
    fixed_part: Matrix3<T>,
}

impl<T: Real> Turn<T> {
    pub(crate) fn new(pre: &Matrix3<f64>, a: &Vector3<f64>, post: &Matrix3<f64>) -> Self {
        let aat = a * a.transpose();
        Turn {
            cos_part: constant_matrix(&(pre * (Matrix3::identity() - aat) * post)),
            sin_part: constant_matrix(&(pre * a.cross_matrix() * post)),
            fixed_part: constant_matrix(&(pre * aat * post)),
        }
    }

    /// The rotation at `sin φ`, `cos φ`.
    pub(crate) fn at(&self, s: T, c: T) -> Matrix3<T> {
        self.cos_part.map(|x| x * c) + self.sin_part.map(|x| x * s) + self.fixed_part
    }
}

/// The outward pass of Algorithm 2.1 (no parameters involved).
pub fn outward<T: Real>(model: &Model, q: &[T], qd: &[T], qdd: &[T]) -> Kinematics<T> {
    outward_compound(model, [q, qd, qdd], &[])
}

/// The outward pass with the angular motion of the bodies that have a
/// `compound` frame taken from their grandparents
/// ([`crate::compound_angles`]).
fn outward_compound<T: Real>(
    model: &Model,
    [q, qd, qdd]: [&[T]; 3],
    compound: &[Option<Compound<T>>],
) -> Kinematics<T> {
    let n = model.dof();
    let mut kin = Kinematics {
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        w: Vec::with_capacity(n),
        wd: Vec::with_capacity(n),
        vd: Vec::with_capacity(n),
    };
    for i in 0..n {
        let (rot, pos) = joint_placement(model, i, q[i]);
        let (mut w, mut wd, vd) =
            frame_motion(model, &kin, i, &rot.transpose(), &pos, qd[i], qdd[i]);
        if let Some(Some(frame)) = compound.get(i) {
            (w, wd) = compound_angles::motion(model, &kin, i, frame, qd, qdd);
        }
        kin.rot.push(rot);
        kin.pos.push(pos);
        kin.w.push(w);
        kin.wd.push(wd);
        kin.vd.push(vd);
    }
    kin
}

/// Angular velocity, angular acceleration and origin acceleration of body
/// `i` in the axes `rt · (parent axes)` from its parent's in `kin` (the
/// base: at rest, accelerating at `−g`), its origin at `pos` in the parent
/// frame, the joint's axis the same in both frames, joint rate `qd` and
/// acceleration `qdd` [2.3]–[2.5].
pub(crate) fn frame_motion<T: Real>(
    model: &Model,
    kin: &Kinematics<T>,
    i: usize,
    rt: &Matrix3<T>,
    pos: &Vector3<T>,
    qd: T,
    qdd: T,
) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
    let joint = &model.joints[i];
    let (w_p, wd_p, vd_p) = match joint.parent {
        Some(p) => (kin.w[p], kin.wd[p], kin.vd[p]),
        None => (
            Vector3::zeros(),
            Vector3::zeros(),
            -constant_vector::<T>(&model.gravity),
        ),
    };
    let z = constant_vector::<T>(&joint.axis.into_inner());
    let w_in = rt * w_p;
    let vd_origin = rt * (acceleration_matrix(&w_p, &wd_p) * pos + vd_p);
    let zqd = z * qd;
    match joint.kind {
        JointKind::Revolute => (
            w_in + zqd,
            rt * wd_p + w_in.cross(&zqd) + z * qdd,
            vd_origin,
        ),
        JointKind::Prismatic => (
            w_in,
            rt * wd_p,
            vd_origin + w_in.cross(&zqd) * T::constant(2.0) + z * qdd,
        ),
    }
}

/// `Hm = Ω(ω̇) + ω ωᵀ − |ω|² 1` [2.89]: `ω̇ × p + ω × (ω × p) = Hm p`.
/// The outward pass moves a child's origin acceleration with it and the
/// first-moment columns are its columns, so both share one set of
/// products (Khalil's `U` matrix): 23 fewer operations in the PUMA 560's
/// inverse dynamics than forming the cross products separately.
fn acceleration_matrix<T: Real>(w: &Vector3<T>, wd: &Vector3<T>) -> Matrix3<T> {
    reference_acceleration_matrix(w, w, wd)
}

/// `U_r = Ω(α) + ω ω_rᵀ − (ω_r · ω) 1`: `α × p + ω_r × (ω × p) = U_r p`,
/// the Slotine–Li counterpart of [`acceleration_matrix`] (which is `U_r`
/// with `ω_r = ω`, `α = ω̇`).
/// The diagonal is formed as −(ω_b ω_r,b + ω_c ω_r,c), which is what
/// remains of ω_a ω_r,a − ω_r · ω, so no cancellation is left in the
/// expression graph.
pub(crate) fn reference_acceleration_matrix<T: Real>(
    w: &Vector3<T>,
    wr: &Vector3<T>,
    alpha: &Vector3<T>,
) -> Matrix3<T> {
    Matrix3::from_fn(|j, k| {
        if j == k {
            let (b, c) = ((j + 1) % 3, (j + 2) % 3);
            -(w[b] * wr[b] + w[c] * wr[c])
        } else {
            // Ω(α)[j][k] = −ε_jkl α_l
            let l = 3 - j - k;
            let skew = if (j + 1) % 3 == k {
                -alpha[l]
            } else {
                alpha[l]
            };
            skew + w[j] * wr[k]
        }
    })
}

// One regressor column of a body is a `Force`: the moment about the body
// origin and the force that a unit value of the parameter produces, in the
// body frame.

/// `E w` for the symmetric unit matrix of tensor entry `(j, k)`.
pub(crate) fn unit_sym<T: Real>(j: usize, k: usize, w: &Vector3<T>) -> Vector3<T> {
    let mut out = Vector3::zeros();
    out[j] = w[k];
    if j != k {
        out[k] = w[j];
    }
    out
}

/// Index pairs of the six inertia-like entries, in each parameter order.
pub(crate) const PAIRS10: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];
pub(crate) const PAIRS16_MPP: [(usize, usize); 6] =
    [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// The body regressor of body `i` (6 × k, as columns): [2.87]–[2.94] for
/// 16 parameters, the standard Newton–Euler body regressor for 10.
pub fn body_columns<T: Real>(kind: ParamKind, kin: &Kinematics<T>, i: usize) -> Vec<Force<T>> {
    frame_columns(kind, kin.w[i], kin.wd[i], kin.vd[i])
}

/// The regressor columns of a rigid body in a frame with angular velocity
/// `w`, angular acceleration `wd` and origin acceleration `vd` (own axes).
pub fn frame_columns<T: Real>(
    kind: ParamKind,
    w: Vector3<T>,
    wd: Vector3<T>,
    vd: Vector3<T>,
) -> Vec<Force<T>> {
    let hm = acceleration_matrix(&w, &wd);
    let zero = Vector3::zeros();
    let e = |a: usize| {
        let mut v = Vector3::zeros();
        v[a] = T::one();
        v
    };
    let mut cols = Vec::with_capacity(kind.per_body());
    // m: F = v̇ [2.88]
    cols.push(Force::new(zero, vd));
    // m·p: F = Hm e_a, moment p × F gives e_a × v̇ [2.93]
    for a in 0..3 {
        cols.push(Force::new(e(a).cross(&vd), hm.column(a).into_owned()));
    }
    match kind {
        ParamKind::Ten => {
            // Inertia about the origin: n = I ω̇ + ω × I ω.
            for &(j, k) in &PAIRS10 {
                let n = unit_sym(j, k, &wd) + w.cross(&unit_sym(j, k, &w));
                cols.push(Force::new(n, zero));
            }
        }
        ParamKind::Sixteen => {
            // m·pa·pb: p × Hm p collected per entry (Ψ, [A.13]–[A.21]).
            for &(a, b) in &PAIRS16_MPP {
                let ha = hm.column(a).into_owned();
                let hb = hm.column(b).into_owned();
                let n = if a == b {
                    e(a).cross(&ha)
                } else {
                    e(a).cross(&hb) + e(b).cross(&ha)
                };
                cols.push(Force::new(n, zero));
            }
            // Inertia about the COM with positive products: ᶜI d = B(d) θ3,
            // N = B(ω̇) θ3 + Ω(ω) B(ω) θ3 [2.90, 2.91, A.11].
            for &(j, k) in &PAIRS16_MPP {
                let sign = if j == k { T::one() } else { -T::one() };
                let n = unit_sym(j, k, &wd) + w.cross(&unit_sym(j, k, &w));
                cols.push(Force::new(n * sign, zero));
            }
        }
    }
    cols
}

/// Constant rotation and translation of an attachment on its body.
fn attachment_placement<T: Real>(model: &Model, a: usize) -> (Matrix3<T>, Vector3<T>) {
    let offset = &model.attachments[a].offset;
    (
        constant_matrix(offset.rotation.to_rotation_matrix().matrix()),
        constant_vector(&offset.translation.vector),
    )
}

/// Columns of attachment `a`, expressed as wrenches in its body's frame.
pub fn attachment_columns<T: Real>(
    model: &Model,
    kind: ParamKind,
    kin: &Kinematics<T>,
    a: usize,
) -> Vec<Force<T>> {
    let d = model.attachments[a].body;
    let (rot, pos) = attachment_placement::<T>(model, a);
    let rt = rot.transpose();
    let (w, wd, vd) = (kin.w[d], kin.wd[d], kin.vd[d]);
    let vd_a = rt * (acceleration_matrix(&w, &wd) * pos + vd);
    frame_columns(kind, rt * w, rt * wd, vd_a)
        .iter()
        .map(|c| c.to_parent(&rot, &pos))
        .collect()
}

/// Every inertial block's columns as wrenches in the frame of the body that
/// carries it, with the block's first column and that body; the own blocks
/// of the bodies `skip` says are formed elsewhere left out.
fn block_columns<T: Real>(
    model: &Model,
    layout: ParamLayout,
    kin: &Kinematics<T>,
    skip: &dyn Fn(usize) -> bool,
) -> Vec<(usize, usize, Vec<Force<T>>)> {
    let mut blocks: Vec<(usize, usize, Vec<Force<T>>)> = (0..model.dof())
        .filter(|&d| !skip(d))
        .map(|d| (layout.body_offset(d), d, body_columns(layout.kind, kin, d)))
        .collect();
    for a in 0..model.attachments.len() {
        blocks.push((
            layout.attachment_offset(model, a),
            model.attachments[a].body,
            attachment_columns(model, layout.kind, kin, a),
        ));
    }
    blocks
}

/// The joint's generalised force from a force in its body frame [2.106].
pub fn project<T: Real>(model: &Model, i: usize, f: &Force<T>) -> T {
    let z = constant_vector::<T>(&model.joints[i].axis.into_inner());
    match model.joints[i].kind {
        JointKind::Revolute => z.dot(&f.moment),
        JointKind::Prismatic => z.dot(&f.force),
    }
}

/// The drive columns `[q̈_i, q̇_i, sign(q̇_i)]` of rotor inertia, viscous
/// and Coulomb friction (§1.4), when the layout has them.
fn drive_columns<T: Real>(
    model: &Model,
    layout: ParamLayout,
    qd: &[T],
    qdd: &[T],
    y: &mut DMatrix<T>,
) {
    if layout.drive {
        for i in 0..model.dof() {
            let c = layout.drive_offset(model, i);
            for (k, value) in ParamLayout::drive_columns(qdd[i], qd[i])
                .into_iter()
                .enumerate()
            {
                y[(i, c + k)] = value;
            }
        }
    }
}

/// The regressor `Y(q, q̇, q̈)` (DOF × layout.count), `τ = Y θ`.
pub fn regressor<T: Real>(
    model: &Model,
    layout: ParamLayout,
    q: &[T],
    qd: &[T],
    qdd: &[T],
) -> DMatrix<T> {
    let n = model.dof();
    let kin = outward(model, q, qd, qdd);
    let mut y = DMatrix::zeros(n, layout.count(model));
    for (offset, d, columns) in block_columns(model, layout, &kin, &|_| false) {
        for (k, col) in columns.into_iter().enumerate() {
            let mut wrench = col;
            let mut i = d;
            loop {
                y[(i, offset + k)] = project(model, i, &wrench);
                match model.joints[i].parent {
                    Some(p) => {
                        wrench = wrench.to_parent(&kin.rot[i], &kin.pos[i]);
                        i = p;
                    }
                    None => break,
                }
            }
        }
    }
    drive_columns(model, layout, qd, qdd, &mut y);
    y
}

/// The same `Y` with the inward pass in transposed form: instead of moving
/// each of body `d`'s k columns up to every ancestor `i`, joint `i`'s motion
/// axis `Sᵢ` is moved down to frame `d` once (`s = X_{d←i} Sᵢ`, as a
/// velocity), and `Y[i, block d] = s_ωᵀ Π_d + s_vᵀ Λ_d` for the body's own
/// force and moment columns. It computes the numbers of [2.102]–[2.106]
/// with one 6-vector per (i, d) pair instead of k; the code generator emits
/// this form.
pub fn regressor_projected<T: Real>(
    model: &Model,
    layout: ParamLayout,
    q: &[T],
    qd: &[T],
    qdd: &[T],
) -> DMatrix<T> {
    let n = model.dof();
    let kin = outward(model, q, qd, qdd);
    let blocks = block_columns(model, layout, &kin, &|_| false);
    let mut y = DMatrix::zeros(n, layout.count(model));
    for i in 0..n {
        let z = constant_vector::<T>(&model.joints[i].axis.into_inner());
        let own = Motion::joint_axis(z, model.joints[i].kind == JointKind::Revolute);
        // axis[d]: joint i's axis as a motion vector in frame d, for d in
        // the subtree of i (bodies are ordered parents first).
        let mut axis: Vec<Option<Motion<T>>> = vec![None; n];
        axis[i] = Some(own);
        for d in i..n {
            if d > i {
                let Some(parent) = model.joints[d].parent.and_then(|p| axis[p]) else {
                    continue;
                };
                axis[d] = Some(parent.to_child(&kin.rot[d], &kin.pos[d]));
            }
            let s = axis[d].expect("set above");
            for (offset, _, columns) in blocks.iter().filter(|b| b.1 == d) {
                for (k, column) in columns.iter().enumerate() {
                    y[(i, offset + k)] = s.dot(column);
                }
            }
        }
    }
    drive_columns(model, layout, qd, qdd, &mut y);
    y
}

/// The adaptation product `Y(q, q̇, q̈)ᵀ s` in O(n) without forming `Y`:
/// `s` is propagated outward like a joint velocity,
/// `u_d = X_{d←p} u_p + S_d s_d`, so `u_d = Σ_{i ≤ d} s_i X_{d←i} S_i`, and
/// each block's entries are its body columns dotted with `u_d`
/// (`(Yᵀ s)_k = Σ_i s_i Y_ik`, the transposed form of [2.106]).
pub fn regressor_transpose_times<T: Real>(
    model: &Model,
    layout: ParamLayout,
    q: &[T],
    qd: &[T],
    qdd: &[T],
    s: &[T],
) -> Vec<T> {
    regressor_transpose_times_routed(model, layout, [q, qd, qdd], s, 0)
}

/// The same `Yᵀ s` with the bodies of the `compound` joints (bit `j`)
/// parallel to their parents' moving through the compound angle
/// ([`crate::compound_angles`]): their angular motion, and the angular
/// part of `u`, `Rᵀ u_pp + (σ s_p + s_j) a_j`, straight from the
/// grandparent.
pub fn regressor_transpose_times_routed<T: Real>(
    model: &Model,
    layout: ParamLayout,
    [q, qd, qdd]: [&[T]; 3],
    s: &[T],
    compound: u64,
) -> Vec<T> {
    let n = model.dof();
    let frames = compound_angles::compound_frames(model, q, compound);
    let kin = outward_compound(model, [q, qd, qdd], &frames);
    let mut u: Vec<Motion<T>> = Vec::with_capacity(n);
    for (d, joint) in model.joints.iter().enumerate() {
        let parent = joint.parent.map_or(Motion::zero(), |p| u[p]);
        let z = constant_vector::<T>(&joint.axis.into_inner()) * s[d];
        let mut m = parent.to_child(&kin.rot[d], &kin.pos[d]);
        if let Some(frame) = &frames[d] {
            m.angular = compound_angles::motion_rate(model, &u, d, frame, s);
        }
        u.push(match joint.kind {
            JointKind::Revolute => Motion::new(m.angular + z, m.linear),
            JointKind::Prismatic => Motion::new(m.angular, m.linear + z),
        });
    }
    let mut out = vec![T::zero(); layout.count(model)];
    for (offset, d, columns) in block_columns(model, layout, &kin, &|_| false) {
        for (k, column) in columns.iter().enumerate() {
            out[offset + k] = u[d].dot(column);
        }
    }
    if layout.drive {
        for i in 0..n {
            let c = layout.drive_offset(model, i);
            for (k, value) in ParamLayout::drive_columns(qdd[i], qd[i])
                .into_iter()
                .enumerate()
            {
                out[c + k] = value * s[i];
            }
        }
    }
    out
}

/// `τ = Y(q, q̇, q̈) θ` computed without forming `Y`: each body's wrench
/// is its columns contracted with θ, then one inward pass.
pub fn inverse_dynamics<T: Real>(
    model: &Model,
    layout: ParamLayout,
    q: &[T],
    qd: &[T],
    qdd: &[T],
    theta: &[T],
) -> Vec<T> {
    inverse_dynamics_routed(model, layout, [q, qd, qdd], theta, Route::default())
}

/// How [`inverse_dynamics_routed`] passes motion out and wrenches in; every
/// route computes the same `τ` up to rounding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Route {
    /// Every body symmetric about its joint axis in θ forms its wrench
    /// before the joint's rotation ([`crate::axisymmetric`]): fewer
    /// operations where such a body has no children.
    pub unturned: bool,
    /// The joints (bit `j` for joint `j`) whose bodies, where the joint is
    /// parallel to its parent's, take their angular motion from, and pass
    /// their moment to, their grandparent through the compound angle
    /// ([`crate::compound_angles`]); joints from 64 on never do.
    pub compound: u64,
}

/// `τ = Y(q, q̇, q̈) θ` by `route`.
pub fn inverse_dynamics_routed<T: Real>(
    model: &Model,
    layout: ParamLayout,
    [q, qd, qdd]: [&[T]; 3],
    theta: &[T],
    route: Route,
) -> Vec<T> {
    let n = model.dof();
    let mut compound = compound_angles::compound_frames(model, q, route.compound);
    let kin = outward_compound(model, [q, qd, qdd], &compound);
    let unturned: Vec<_> = (0..n)
        .map(|d| {
            route
                .unturned
                .then(|| {
                    axisymmetric::unturned(model, layout, &kin, d, [q[d], qd[d], qdd[d]], theta)
                })
                .flatten()
        })
        .collect();
    for j in 0..n {
        let turned_near = compound[j]
            .as_ref()
            .is_some_and(|c| unturned[j].is_some() || unturned[c.parent].is_some());
        if turned_near {
            compound[j] = None;
        }
    }
    let routes = Routes {
        unturned: &unturned,
        compound: &compound,
    };
    inward(model, layout, &kin, [qd, qdd], theta, routes)
}

/// The bodies' own routes for the inward pass.
struct Routes<'a, T: Real> {
    unturned: &'a [Option<axisymmetric::Unturned<T>>],
    compound: &'a [Option<Compound<T>>],
}

/// The bodies' wrenches from θ and the inward pass to `τ`; the bodies with
/// an [`axisymmetric::Unturned`] frame bring their own block from there,
/// those with a [`Compound`] frame pass their moment to the grandparent.
fn inward<T: Real>(
    model: &Model,
    layout: ParamLayout,
    kin: &Kinematics<T>,
    [qd, qdd]: [&[T]; 2],
    theta: &[T],
    routes: Routes<T>,
) -> Vec<T> {
    let n = model.dof();
    let unturned = routes.unturned;
    let mut wrenches: Vec<Force<T>> = vec![Force::zero(); n];
    for (offset, d, columns) in block_columns(model, layout, kin, &|d| unturned[d].is_some()) {
        for (k, column) in columns.into_iter().enumerate() {
            let t = theta[offset + k];
            wrenches[d].force += column.force * t;
            wrenches[d].moment += column.moment * t;
        }
    }
    let mut tau = vec![T::zero(); n];
    // Moment torques of compound children (σ a_j · n_j), by parent.
    let mut passed: Vec<Option<T>> = vec![None; n];
    for i in (0..n).rev() {
        let own = unturned[i].as_ref().map_or(Force::zero(), |u| u.wrench);
        let moment_torque = project(model, i, &(wrenches[i] + own));
        tau[i] = passed[i].map_or(moment_torque, |t| moment_torque + t);
        if layout.drive {
            let c = layout.drive_offset(model, i);
            let [a, v, s] = ParamLayout::drive_columns(qdd[i], qd[i]);
            tau[i] += theta[c] * a + theta[c + 1] * v + theta[c + 2] * s;
        }
        let Some(p) = model.joints[i].parent else {
            continue;
        };
        let up = match (&unturned[i], &routes.compound[i]) {
            (Some(u), _) => u.to_parent(&wrenches[i], &kin.pos[i]),
            (None, Some(frame)) => {
                let (up, moment) =
                    compound_angles::split(model, i, frame, &wrenches[i], &kin.rot[i]);
                if let Some(pp) = model.joints[p].parent {
                    wrenches[pp].moment += moment;
                }
                let signed = if frame.sign > 0.0 {
                    moment_torque
                } else {
                    -moment_torque
                };
                passed[p] = Some(passed[p].map_or(signed, |t| t + signed));
                up
            }
            (None, None) => wrenches[i].to_parent(&kin.rot[i], &kin.pos[i]),
        };
        wrenches[p].force += up.force;
        wrenches[p].moment += up.moment;
    }
    tau
}

//! The Slotine–Li regressor `Y(q, q̇, q̇_r, q̈_r)` (beyond the
//! thesis): the regressor of `H q̈_r + C(q, q̇) q̇_r + g` for a `C` with
//! `Ḣ − 2C` skew-symmetric, which the original Slotine–Li law [1.32]–[1.36]
//! needs. Per body, in spatial notation (Niemeyer & Slotine):
//!
//! `v_i = X v_{i−1} + S q̇_i`, `v_r,i = X v_r,i−1 + S q̇_r,i`,
//! `a_r,i = X a_r,i−1 + S q̈_r,i + v_i × S q̇_r,i` (`a_r,0 = −g`),
//! `f_i = I a_r + ½[v ×* (I v_r) − I(v × v_r) + v_r ×* (I v)]`,
//!
//! each term linear in the 10 inertial parameters, so the body's columns are
//! `f_i` for unit spatial inertias, projected onto the joint axes as in the
//! generated recursive regressor. With `q̇_r = q̇` it is the ordinary
//! regressor.

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::Model;
use crate::model::JointKind;
use crate::params::{ParamKind, ParamLayout, l_block};
use crate::regressor_recursive::{
    PAIRS10, joint_placement, reference_acceleration_matrix, snap, unit_sym,
};
use crate::scalar::Real;
use crate::spatial::{Force, Motion};

/// The 10 force columns `(n, f)` of a rigid body, parameter order
/// `[m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, from its angular
/// velocity `w`, reference angular velocity `wr`, reference angular
/// acceleration `alpha` and reference origin acceleration `fm` (own frame).
///
/// They are the unit-inertia columns of `I a_r + ½[v ×* (I v_r) −
/// I(v × v_r) + v_r ×* (I v)]` with the spatial products worked out (the
/// Jacobi identity cancels every term in the linear velocity): mass
/// `(0, f_m)`, first moment `e_a` `(e_a × f_m, U_r e_a)`, inertia entry `E`
/// `E α + ½[ω × E ω_r + ω_r × E ω − E(ω × ω_r)]`, with
/// `f_m = a_r,lin + ω_r × v` and `U_r` of
/// [`reference_acceleration_matrix`] — the Slotine–Li counterparts of the
/// recursive regressor's `v̇` and `U` [2.88]–[2.93].
fn columns10<T: Real>(
    w: &Vector3<T>,
    wr: &Vector3<T>,
    alpha: &Vector3<T>,
    fm: &Vector3<T>,
) -> Vec<Force<T>> {
    let zero = Vector3::zeros();
    let ur = reference_acceleration_matrix(w, wr, alpha);
    let unit = |a: usize| {
        let mut e = Vector3::zeros();
        e[a] = T::one();
        e
    };
    let mut cols = Vec::with_capacity(10);
    cols.push(Force::new(zero, *fm));
    for a in 0..3 {
        cols.push(Force::new(unit(a).cross(fm), ur.column(a).into_owned()));
    }
    // ½[ω × E ω_r + ω_r × E ω] = Σ_(c,b): E_cb ≠ 0 S_c × e_b with S the
    // symmetric part of ω ω_rᵀ, and ½ E(ω × ω_r) = E A: the halves are
    // taken once per body, on the products U_r already forms.
    let half = T::constant(0.5);
    let sym = Matrix3::from_fn(|a, c| {
        if a == c {
            w[a] * wr[a]
        } else {
            (w[a] * wr[c] + w[c] * wr[a]) * half
        }
    });
    let anti = w.cross(wr) * half;
    for &(j, k) in &PAIRS10 {
        let gyro = if j == k {
            sym.column(j).cross(&unit(j))
        } else {
            sym.column(j).cross(&unit(k)) + sym.column(k).cross(&unit(j))
        };
        cols.push(Force::new(
            unit_sym(j, k, alpha) + gyro - unit_sym(j, k, &anti),
            zero,
        ));
    }
    cols
}

/// The outward pass: per body its placement, angular velocity `w`,
/// reference angular velocity `wr`, reference angular acceleration `alpha`
/// and reference origin acceleration `fm` (own frame).
struct Outward<T: Real> {
    rot: Vec<Matrix3<T>>,
    pos: Vec<Vector3<T>>,
    w: Vec<Vector3<T>>,
    wr: Vec<Vector3<T>>,
    alpha: Vec<Vector3<T>>,
    fm: Vec<Vector3<T>>,
}

fn axis_motion<T: Real>(model: &Model, i: usize) -> Motion<T> {
    Motion::joint_axis(axis(model, i), model.joints[i].kind == JointKind::Revolute)
}

fn axis<T: Real>(model: &Model, i: usize) -> Vector3<T> {
    model.joints[i]
        .axis
        .into_inner()
        .map(|x| T::constant(snap(x)))
}

/// Of the spatial recursion `v_i = X v_p + S q̇_i`, `v_r,i = X v_r,p + S q̇_r,i`,
/// `a_r,i = X a_r,p + S q̈_r,i + v_i × S q̇_r,i` (`a_r,0 = −g`) this keeps
/// the angular parts and `f_m = a_r,lin + ω_r × v_lin`, which moves from
/// parent to child as `f_m,i = Rᵀ(f_m,p + U_r,p P)` (plus, for a prismatic
/// joint, `z q̈_r + ω × z q̇_r + ω_r × z q̇`): no linear velocity is formed.
fn outward<T: Real>(model: &Model, q: &[T], qd: &[T], qd_ref: &[T], qdd_ref: &[T]) -> Outward<T> {
    let n = model.dof();
    let gravity = model.gravity.map(|x| T::constant(snap(x)));
    let mut out = Outward {
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        w: Vec::with_capacity(n),
        wr: Vec::with_capacity(n),
        alpha: Vec::with_capacity(n),
        fm: Vec::with_capacity(n),
    };
    for i in 0..n {
        let (r, p) = joint_placement(model, i, q[i]);
        let zero = Vector3::zeros();
        let (w_p, wr_p, alpha_p, fm_p) = match model.joints[i].parent {
            Some(k) => (out.w[k], out.wr[k], out.alpha[k], out.fm[k]),
            // The base accelerates upward by −g: every body then feels gravity.
            None => (zero, zero, zero, -gravity),
        };
        let rt = r.transpose();
        let z = axis::<T>(model, i);
        let (w_in, wr_in) = (rt * w_p, rt * wr_p);
        let fm_origin = rt * (reference_acceleration_matrix(&w_p, &wr_p, &alpha_p) * p + fm_p);
        let (zqd, zqr) = (z * qd[i], z * qd_ref[i]);
        let (w, wr, alpha, fm) = match model.joints[i].kind {
            JointKind::Revolute => (
                w_in + zqd,
                wr_in + zqr,
                rt * alpha_p + w_in.cross(&zqr) + z * qdd_ref[i],
                fm_origin,
            ),
            JointKind::Prismatic => (
                w_in,
                wr_in,
                rt * alpha_p,
                fm_origin + z * qdd_ref[i] + w_in.cross(&zqr) + wr_in.cross(&zqd),
            ),
        };
        out.rot.push(r);
        out.pos.push(p);
        out.w.push(w);
        out.wr.push(wr);
        out.alpha.push(alpha);
        out.fm.push(fm);
    }
    out
}

/// Every 10-parameter block as force columns in its carrying body's
/// frame: `(block, body, columns)`.
fn blocks<T: Real>(model: &Model, kin: &Outward<T>) -> Vec<(usize, usize, Vec<Force<T>>)> {
    let n = model.dof();
    let mut blocks: Vec<(usize, usize, Vec<Force<T>>)> = (0..n)
        .map(|d| {
            (
                d,
                d,
                columns10(&kin.w[d], &kin.wr[d], &kin.alpha[d], &kin.fm[d]),
            )
        })
        .collect();
    for (a, attachment) in model.attachments.iter().enumerate() {
        let d = attachment.body;
        let r = attachment
            .offset
            .rotation
            .to_rotation_matrix()
            .matrix()
            .map(|x| T::constant(snap(x)));
        let p = attachment
            .offset
            .translation
            .vector
            .map(|x| T::constant(snap(x)));
        // A rigid attachment moves like a child on a fixed joint.
        let rt = r.transpose();
        let ur = reference_acceleration_matrix(&kin.w[d], &kin.wr[d], &kin.alpha[d]);
        let cols = columns10(
            &(rt * kin.w[d]),
            &(rt * kin.wr[d]),
            &(rt * kin.alpha[d]),
            &(rt * (ur * p + kin.fm[d])),
        );
        let to_body = |f: &Force<T>| f.to_parent(&r, &p);
        blocks.push((n + a, d, cols.iter().map(to_body).collect()));
    }
    blocks
}

/// The Slotine–Li regressor (DOF × layout.count).
pub fn regressor_slotine_li<T: Real>(
    model: &Model,
    layout: ParamLayout,
    q: &[T],
    qd: &[T],
    qd_ref: &[T],
    qdd_ref: &[T],
) -> DMatrix<T> {
    let n = model.dof();
    let kin = outward(model, q, qd, qd_ref, qdd_ref);
    let (rot, pos) = (&kin.rot, &kin.pos);
    let blocks = blocks(model, &kin);
    let per = layout.kind.per_body();
    let mut y = DMatrix::zeros(n, layout.count(model));
    for i in 0..n {
        let own = axis_motion(model, i);
        let mut axis: Vec<Option<Motion<T>>> = vec![None; n];
        axis[i] = Some(own);
        for d in i..n {
            if d > i {
                let Some(u) = model.joints[d].parent.and_then(|p| axis[p]) else {
                    continue;
                };
                axis[d] = Some(u.to_child(&rot[d], &pos[d]));
            }
            let s = axis[d].expect("set above");
            for (block, _, cols) in blocks.iter().filter(|b| b.1 == d) {
                let row10: Vec<T> = cols.iter().map(|f| s.dot(f)).collect();
                for (k, x) in in_layout(layout, &row10).into_iter().enumerate() {
                    y[(i, block * per + k)] = x;
                }
            }
        }
    }
    if layout.drive {
        for i in 0..n {
            let c = layout.drive_offset(model, i);
            let columns = ParamLayout::drive_columns(qdd_ref[i], qd[i]);
            for (k, value) in columns.into_iter().enumerate() {
                y[(i, c + k)] = value;
            }
        }
    }
    y
}

/// One block's 10-parameter row in the layout's parameters: itself, or
/// `Y16 = Y10 L` for the thesis's 16.
fn in_layout<T: Real>(layout: ParamLayout, row10: &[T]) -> Vec<T> {
    match layout.kind {
        ParamKind::Ten => row10.to_vec(),
        ParamKind::Sixteen => {
            let l = l_block();
            (0..16)
                .map(|c| {
                    (0..10)
                        .filter(|&r| l[(r, c)] != 0.0)
                        .fold(T::zero(), |acc, r| acc + row10[r] * T::constant(l[(r, c)]))
                })
                .collect()
        }
    }
}

/// The 10 columns of a block contracted with its parameters (`θ16`
/// through `L`: `Y16 θ16 = Y10 (L θ16)`).
fn block_theta<T: Real>(layout: ParamLayout, theta: &[T], block: usize) -> Vec<T> {
    let per = layout.kind.per_body();
    let own = &theta[block * per..(block + 1) * per];
    match layout.kind {
        ParamKind::Ten => own.to_vec(),
        ParamKind::Sixteen => {
            let l = l_block();
            (0..10)
                .map(|r| {
                    (0..16)
                        .filter(|&c| l[(r, c)] != 0.0)
                        .fold(T::zero(), |acc, c| acc + own[c] * T::constant(l[(r, c)]))
                })
                .collect()
        }
    }
}

/// `τ = Y(q, q̇, q̇_r, q̈_r) θ` without forming `Y`: each body's wrench is
/// its columns contracted with θ, then one inward pass (O(n)).
pub fn torque<T: Real>(
    model: &Model,
    layout: ParamLayout,
    state: [&[T]; 4],
    theta: &[T],
) -> Vec<T> {
    let [q, qd, qd_ref, qdd_ref] = state;
    let n = model.dof();
    let kin = outward(model, q, qd, qd_ref, qdd_ref);
    let mut wrenches: Vec<Force<T>> = vec![Force::zero(); n];
    for (block, d, columns) in blocks(model, &kin) {
        for (column, t) in columns.iter().zip(block_theta(layout, theta, block)) {
            wrenches[d] = wrenches[d] + column.scaled(t);
        }
    }
    let mut tau = vec![T::zero(); n];
    for i in (0..n).rev() {
        tau[i] = axis_motion(model, i).dot(&wrenches[i]);
        if layout.drive {
            let c = layout.drive_offset(model, i);
            let [a, v, s] = ParamLayout::drive_columns(qdd_ref[i], qd[i]);
            tau[i] += theta[c] * a + theta[c + 1] * v + theta[c + 2] * s;
        }
        if let Some(p) = model.joints[i].parent {
            let up = wrenches[i].to_parent(&kin.rot[i], &kin.pos[i]);
            wrenches[p] = wrenches[p] + up;
        }
    }
    tau
}

/// `Y(q, q̇, q̇_r, q̈_r)ᵀ s` without forming `Y` (O(n)): `s` moves outward
/// like a joint velocity, `u_d = X u_parent + S_d s_d`, and the block of
/// body `d` reads `u_d · f_k` (`Lᵀ` of that for 16 parameters).
pub fn transpose_times<T: Real>(
    model: &Model,
    layout: ParamLayout,
    state: [&[T]; 4],
    s: &[T],
) -> Vec<T> {
    let [q, qd, qd_ref, qdd_ref] = state;
    let n = model.dof();
    let kin = outward(model, q, qd, qd_ref, qdd_ref);
    let mut u: Vec<Motion<T>> = Vec::with_capacity(n);
    for (d, &s_d) in s.iter().enumerate().take(n) {
        let parent = model.joints[d].parent.map_or(Motion::zero(), |p| u[p]);
        u.push(parent.to_child(&kin.rot[d], &kin.pos[d]) + axis_motion(model, d).scaled(s_d));
    }
    let per = layout.kind.per_body();
    let mut out = vec![T::zero(); layout.count(model)];
    for (block, d, columns) in blocks(model, &kin) {
        let row10: Vec<T> = columns.iter().map(|f| u[d].dot(f)).collect();
        out[block * per..(block + 1) * per].copy_from_slice(&in_layout(layout, &row10));
    }
    if layout.drive {
        for i in 0..n {
            let c = layout.drive_offset(model, i);
            for (k, value) in ParamLayout::drive_columns(qdd_ref[i], qd[i])
                .into_iter()
                .enumerate()
            {
                out[c + k] = value * s[i];
            }
        }
    }
    out
}

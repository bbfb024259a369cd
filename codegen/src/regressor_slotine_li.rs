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
use crate::regressor_recursive::{joint_placement, snap};
use crate::scalar::Real;
use crate::spatial::{Force, Motion};

/// The 10 unit spatial inertias (about the frame origin) applied to a
/// motion vector: parameter order `[m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`.
fn unit_inertia<T: Real>(k: usize, m: &Motion<T>) -> Force<T> {
    let (w, v) = (&m.angular, &m.linear);
    let zero = Vector3::zeros();
    let e = |a: usize| {
        let mut u = Vector3::zeros();
        u[a] = T::one();
        u
    };
    match k {
        0 => Force::new(zero, *v),
        1..=3 => {
            let c = e(k - 1);
            Force::new(c.cross(v), -c.cross(w))
        }
        _ => {
            const PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];
            let (j, l) = PAIRS[k - 4];
            let mut n = Vector3::zeros();
            n[j] = w[l];
            if j != l {
                n[l] = w[j];
            }
            Force::new(n, zero)
        }
    }
}

/// The 10 force columns `(n, f)` of a rigid body with velocity `v`,
/// reference velocity `vr` and reference acceleration `ar` (own frame).
fn columns10<T: Real>(v: &Motion<T>, vr: &Motion<T>, ar: &Motion<T>) -> Vec<Force<T>> {
    let half = T::constant(0.5);
    let v_vr = v.cross(vr);
    (0..10)
        .map(|k| {
            let a = v.cross_force(&unit_inertia(k, vr));
            let b = unit_inertia(k, &v_vr);
            let c = vr.cross_force(&unit_inertia(k, v));
            let gyro = Force::new(a.moment - b.moment + c.moment, a.force - b.force + c.force);
            unit_inertia(k, ar) + gyro.scaled(half)
        })
        .collect()
}

/// The outward pass: per body its placement, velocity `v`, reference
/// velocity `v_r` and reference acceleration `a_r` (own frame).
struct Outward<T: Real> {
    rot: Vec<Matrix3<T>>,
    pos: Vec<Vector3<T>>,
    v: Vec<Motion<T>>,
    vr: Vec<Motion<T>>,
    ar: Vec<Motion<T>>,
}

fn axis_motion<T: Real>(model: &Model, i: usize) -> Motion<T> {
    let a = model.joints[i]
        .axis
        .into_inner()
        .map(|x| T::constant(snap(x)));
    Motion::joint_axis(a, model.joints[i].kind == JointKind::Revolute)
}

fn outward<T: Real>(model: &Model, q: &[T], qd: &[T], qd_ref: &[T], qdd_ref: &[T]) -> Outward<T> {
    let n = model.dof();
    let zero = Vector3::zeros();
    let gravity = model.gravity.map(|x| T::constant(snap(x)));
    let mut out = Outward {
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        v: Vec::with_capacity(n),
        vr: Vec::with_capacity(n),
        ar: Vec::with_capacity(n),
    };
    for i in 0..n {
        let (r, p) = joint_placement(model, i, q[i]);
        let (v_p, vr_p, ar_p) = match model.joints[i].parent {
            Some(k) => (out.v[k], out.vr[k], out.ar[k]),
            // The base accelerates upward by −g: every body then feels gravity.
            None => (Motion::zero(), Motion::zero(), Motion::new(zero, -gravity)),
        };
        let s = axis_motion(model, i);
        let vi = v_p.to_child(&r, &p) + s.scaled(qd[i]);
        let vri = vr_p.to_child(&r, &p) + s.scaled(qd_ref[i]);
        let ari = (ar_p.to_child(&r, &p) + s.scaled(qdd_ref[i])) + vi.cross(&s.scaled(qd_ref[i]));
        out.rot.push(r);
        out.pos.push(p);
        out.v.push(vi);
        out.vr.push(vri);
        out.ar.push(ari);
    }
    out
}

/// Every 10-parameter block as force columns in its carrying body's
/// frame: `(block, body, columns)`.
fn blocks<T: Real>(model: &Model, kin: &Outward<T>) -> Vec<(usize, usize, Vec<Force<T>>)> {
    let n = model.dof();
    let mut blocks: Vec<(usize, usize, Vec<Force<T>>)> = (0..n)
        .map(|d| (d, d, columns10(&kin.v[d], &kin.vr[d], &kin.ar[d])))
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
        let cols = columns10(
            &kin.v[d].to_child(&r, &p),
            &kin.vr[d].to_child(&r, &p),
            &kin.ar[d].to_child(&r, &p),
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

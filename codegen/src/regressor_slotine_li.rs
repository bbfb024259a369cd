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

use nalgebra::{DMatrix, Vector3};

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
    let zero = Vector3::zeros();
    let gravity = model.gravity.map(|x| T::constant(snap(x)));
    let mut rot = Vec::with_capacity(n);
    let mut pos = Vec::with_capacity(n);
    let mut v: Vec<Motion<T>> = Vec::with_capacity(n);
    let mut vr: Vec<Motion<T>> = Vec::with_capacity(n);
    let mut ar: Vec<Motion<T>> = Vec::with_capacity(n);
    for i in 0..n {
        let joint = &model.joints[i];
        let (r, p) = joint_placement(model, i, q[i]);
        let (v_p, vr_p, ar_p) = match joint.parent {
            Some(k) => (v[k], vr[k], ar[k]),
            // The base accelerates upward by −g: every body then feels gravity.
            None => (Motion::zero(), Motion::zero(), Motion::new(zero, -gravity)),
        };
        let a = joint.axis.into_inner().map(|x| T::constant(snap(x)));
        let s = Motion::joint_axis(a, joint.kind == JointKind::Revolute);
        let vi = v_p.to_child(&r, &p) + s.scaled(qd[i]);
        let vri = vr_p.to_child(&r, &p) + s.scaled(qd_ref[i]);
        let ari = (ar_p.to_child(&r, &p) + s.scaled(qdd_ref[i])) + vi.cross(&s.scaled(qd_ref[i]));
        rot.push(r);
        pos.push(p);
        v.push(vi);
        vr.push(vri);
        ar.push(ari);
    }
    // Every 10-parameter block as force columns in its carrying body's frame.
    let mut blocks: Vec<(usize, usize, Vec<Force<T>>)> = (0..n)
        .map(|d| (d, d, columns10(&v[d], &vr[d], &ar[d])))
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
            &v[d].to_child(&r, &p),
            &vr[d].to_child(&r, &p),
            &ar[d].to_child(&r, &p),
        );
        let to_body = |f: &Force<T>| f.to_parent(&r, &p);
        blocks.push((n + a, d, cols.iter().map(to_body).collect()));
    }
    let per = layout.kind.per_body();
    let l = l_block();
    let mut y = DMatrix::zeros(n, layout.count(model));
    for i in 0..n {
        let a = model.joints[i]
            .axis
            .into_inner()
            .map(|x| T::constant(snap(x)));
        let own = Motion::joint_axis(a, model.joints[i].kind == JointKind::Revolute);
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
                match layout.kind {
                    ParamKind::Ten => {
                        for (k, x) in row10.into_iter().enumerate() {
                            y[(i, block * per + k)] = x;
                        }
                    }
                    // Y16 = Y10 L, block by block.
                    ParamKind::Sixteen => {
                        for c in 0..16 {
                            let mut x = T::zero();
                            for (r10, value) in row10.iter().enumerate() {
                                let coefficient = l[(r10, c)];
                                if coefficient != 0.0 {
                                    x += *value * T::constant(coefficient);
                                }
                            }
                            y[(i, block * per + c)] = x;
                        }
                    }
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

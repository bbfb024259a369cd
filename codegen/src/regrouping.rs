//! Exact regrouping of the inertial parameters (the rules of Gautier and
//! Khalil, in coordinate-free form), the structural part of the base
//! parameters before any numerical rank decision.
//!
//! A revolute joint rotates its body about the axis `u` through the body
//! frame's origin. Three directions of the body's ten parameters
//! `[m, h, I_O]` are both invariant under that rotation and blind to it (the
//! spatial inertia annihilates the joint's twist): a point mass at the
//! origin, a first moment along `u` without mass, and the rotational inertia
//! `1 − u uᵀ`. Their share of the body moves with the parent exactly as if it
//! were part of it, so it is moved there (through the joint's fixed origin
//! transform) and the body keeps the rest, with three coordinates zeroed: the
//! mass, the first moment along `u`'s largest component and the inertia entry
//! of `1 − u uᵀ` of largest magnitude (`Iyy` for `u = z`: Khalil's `XXR = XX −
//! YY`). A prismatic joint translates its body: its rotational inertia (no
//! mass, no first moment) moves to the parent. A body fixed to another (an
//! attachment block) moves there whole. Moved to the fixed base, a share has
//! no effect at all. Tip to base, every rule is linear in θ with
//! coefficients that are functions of the geometry alone: `θ' = K θ` with
//! `Y θ' = Y θ` for every state.
//!
//! The rules are generic over the scalar: on numbers they give `K` (the
//! base parameters start from it); on the generator's symbolic θ they give
//! the θ' from which a generated torque, gravity or mass matrix is computed
//! when that costs fewer operations ([`regrouped`], chosen in
//! [`crate::symbolic`]): the eliminated columns then cost nothing.

use nalgebra::{DMatrix, Isometry3, Matrix3, Vector3};

use crate::Model;
use crate::model::JointKind;
use crate::params::{ParamKind, ParamLayout};
use crate::regressor_recursive::{constant_matrix, constant_vector, snap};
use crate::scalar::Real;

/// The exact regrouping of a model's parameters.
#[derive(Clone, Debug)]
pub struct Regrouping {
    /// `K` (full × full): `θ' = K θ`, zero on the eliminated coordinates.
    pub k: DMatrix<f64>,
    /// Coordinates the rules eliminate (regrouped into an ancestor or into
    /// the base), ascending.
    pub eliminated: Vec<usize>,
}

/// The rules applied to `model` in `layout`; `None` where they do not apply
/// (the sixteen-parameter layout, mimic joints, or a joint whose parent
/// comes after it).
pub fn regrouping(model: &Model, layout: ParamLayout) -> Option<Regrouping> {
    if !applies(model, layout) {
        return None;
    }
    let p = layout.count(model);
    let mut eliminated = Vec::new();
    let mut k = DMatrix::zeros(p, p);
    for c in 0..p {
        let mut theta = vec![0.0f64; p];
        theta[c] = 1.0;
        eliminated = regroup(model, layout, &mut theta);
        k.set_column(c, &nalgebra::DVector::from_vec(theta));
    }
    eliminated.sort_unstable();
    Some(Regrouping { k, eliminated })
}

/// Whether the rules apply: the ten-parameter layout, no mimic joint, every
/// parent before its children.
fn applies(model: &Model, layout: ParamLayout) -> bool {
    let ordered = model
        .joints
        .iter()
        .enumerate()
        .all(|(i, j)| j.parent.is_none_or(|p| p < i));
    layout.kind == ParamKind::Ten && ordered && model.joints.iter().all(|j| j.mimic.is_none())
}

/// `θ` regrouped by the rules where they apply (see [`regrouping`]), else
/// unchanged: for the symbolic θ of a generated
/// torque, the same torque from fewer parameters (`Y θ' = Y θ`).
pub fn regrouped<T: Real>(model: &Model, layout: ParamLayout, theta: &[T]) -> Vec<T> {
    let mut theta = theta.to_vec();
    if applies(model, layout) {
        regroup(model, layout, &mut theta);
    }
    theta
}

/// Applies every rule to `theta` in place; returns the eliminated
/// coordinates (the same for every θ).
fn regroup<T: Real>(model: &Model, layout: ParamLayout, theta: &mut [T]) -> Vec<usize> {
    let mut eliminated = Vec::new();
    for (a, attachment) in model.attachments.iter().enumerate() {
        let from = layout.attachment_offset(model, a);
        let share = block(theta, from);
        add_block(
            theta,
            layout.body_offset(attachment.body),
            &transformed(&share, &attachment.offset),
        );
        eliminated.extend(from..from + 10);
        theta[from..from + 10].fill(T::zero());
    }
    for (i, joint) in model.joints.iter().enumerate().rev() {
        let offset = layout.body_offset(i);
        let body = block(theta, offset);
        let (share, zeroed) = match joint.kind {
            JointKind::Revolute => {
                let (share, zeroed) = revolute_share(&body, &joint.axis);
                (share, zeroed.to_vec())
            }
            JointKind::Prismatic => prismatic_share(&body),
        };
        for (x, s) in theta[offset..offset + 10].iter_mut().zip(&share) {
            *x -= *s;
        }
        for &z in &zeroed {
            theta[offset + z] = T::zero();
        }
        eliminated.extend(zeroed.iter().map(|z| offset + z));
        if let Some(parent) = joint.parent {
            add_block(
                theta,
                layout.body_offset(parent),
                &transformed(&share, &joint.origin),
            );
        }
    }
    eliminated
}

fn block<T: Real>(theta: &[T], offset: usize) -> [T; 10] {
    std::array::from_fn(|k| theta[offset + k])
}

fn add_block<T: Real>(theta: &mut [T], offset: usize, value: &[T; 10]) {
    for (x, v) in theta[offset..offset + 10].iter_mut().zip(value) {
        *x += *v;
    }
}

/// Index of each inertia entry `[Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` in the
/// block, with its row and column.
const INERTIA: [(usize, usize, usize); 6] = [
    (4, 0, 0),
    (5, 0, 1),
    (6, 1, 1),
    (7, 0, 2),
    (8, 1, 2),
    (9, 2, 2),
];

/// The share of `body` a revolute joint about `axis` lets its parent carry,
/// and the three block coordinates it zeroes.
fn revolute_share<T: Real>(body: &[T; 10], axis: &Vector3<f64>) -> ([T; 10], [usize; 3]) {
    let u = axis.normalize();
    let along = (0..3).fold(
        0,
        |best, k| if u[k].abs() > u[best].abs() { k } else { best },
    );
    let symmetric = Matrix3::identity() - u * u.transpose();
    // The largest entry of 1 − u uᵀ; on ties the later one (Iyy for u = z).
    let (entry, row, col) = INERTIA.iter().copied().fold(INERTIA[0], |best, e| {
        if symmetric[(e.1, e.2)].abs() >= symmetric[(best.1, best.2)].abs() {
            e
        } else {
            best
        }
    });
    let scaled = |x: T, ratio: f64| x * T::constant(snap(ratio));
    let mut share = [T::zero(); 10];
    share[0] = body[0];
    for k in 0..3 {
        share[1 + k] = scaled(body[1 + along], u[k] / u[along]);
    }
    for (index, r, c) in INERTIA {
        share[index] = scaled(body[entry], symmetric[(r, c)] / symmetric[(row, col)]);
    }
    (share, [0, 1 + along, entry])
}

/// The share of `body` a prismatic joint lets its parent carry (its
/// rotational inertia); its coordinates are zeroed.
fn prismatic_share<T: Real>(body: &[T; 10]) -> ([T; 10], Vec<usize>) {
    let mut share = [T::zero(); 10];
    share[4..].copy_from_slice(&body[4..]);
    (share, (4..10).collect())
}

/// Ten parameters given in a frame at `pose` (parent_X_frame) expressed in
/// the parent frame: `m`, `h' = R h + m p`, and `I'_O = R I Rᵀ + m (|p|² 1
/// − p pᵀ) + 2 (pᵀ h'') 1 − p h''ᵀ − h'' pᵀ` with `h'' = R h`, linear in
/// the parameters (valid without a physical centre of mass). The geometry
/// is snapped as in the outward pass, so a symbolic θ sees its structure.
pub(crate) fn transformed<T: Real>(theta: &[T; 10], pose: &Isometry3<f64>) -> [T; 10] {
    let r: Matrix3<T> = constant_matrix(&pose.rotation.to_rotation_matrix().into_inner());
    let p: Vector3<T> = constant_vector(&pose.translation.vector);
    let m = theta[0];
    let h = r * Vector3::new(theta[1], theta[2], theta[3]);
    let mut inertia = Matrix3::zeros();
    for (index, row, col) in INERTIA {
        inertia[(row, col)] = theta[index];
        inertia[(col, row)] = theta[index];
    }
    let identity = Matrix3::<T>::identity();
    let shifted = r * inertia * r.transpose()
        + (identity * p.dot(&p) - p * p.transpose()) * m
        + identity * (T::constant(2.0) * p.dot(&h))
        - p * h.transpose()
        - h * p.transpose();
    let moment = h + p * m;
    let mut out = [T::zero(); 10];
    out[0] = m;
    for k in 0..3 {
        out[1 + k] = moment[k];
    }
    for (index, row, col) in INERTIA {
        out[index] = shifted[(row, col)];
    }
    out
}

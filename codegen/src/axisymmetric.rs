//! Bodies symmetric about their joint axis, in the inverse dynamics
//! `τ = Y θ` (the inward pass of Algorithm 2.1, [2.102]–[2.106]).
//!
//! A revolute body whose parameters are unchanged by a rotation about its
//! joint axis `a` (first moment on the axis, inertia `α 1 + β a aᵀ`) has
//! the same wrench, rotated, in every frame turned about `a`:
//! `W(Rotᵀ x) = Rotᵀ W(x)` for its motion `x = (ω, ω̇, v̇)`. So its wrench
//! can be formed in the frame before the joint's rotation (the parent's
//! axes turned by the joint origin's fixed rotation `R_o` alone), from that
//! frame's motion, and passed to the parent through `R_o`; its joint torque
//! `a · n` is the same in both frames. The children's wrenches still turn
//! by `Rot(q)` on the way up; a body without children skips the rotation
//! into its frame and back, which the expression graph cannot see
//! (`c² + s² = 1`). Base parameters with nominally zero ones dropped often
//! leave the last body only `Izz`: the PUMA 560's base-reduced inverse
//! dynamics saves 12 operations of 353. The generator takes this form like
//! slid frames, where it saves their margin
//! ([`crate::frame_slide::SlideFrames`]): on x86-64's default target
//! LLVM's SLP vectoriser packed the PUMA's 3 % smaller function into SSE2
//! pairs and it ran 70 ns against 59 (51 ns unpacked).

use nalgebra::{Matrix3, Vector3};

use crate::model::{JointKind, Model};
use crate::params::{ParamKind, ParamLayout};
use crate::regressor_recursive::{
    Kinematics, PAIRS10, PAIRS16_MPP, axis_rotation, constant_matrix, frame_columns, frame_motion,
    snap,
};
use crate::scalar::Real;
use crate::spatial::Force;

/// A symmetric body's frame before its joint's rotation.
pub(crate) struct Unturned<T: Real> {
    /// `R_o`: the frame's axes in the parent's.
    fixed: Matrix3<T>,
    /// `Rot(q)`: the body frame's axes in this one's.
    turn: Matrix3<T>,
    /// The wrench of the body's own block of θ, in this frame.
    pub(crate) wrench: Force<T>,
}

impl<T: Real> Unturned<T> {
    /// The body's wrench with `children` (its children's and attachments',
    /// body frame) added, in the parent frame: `X(R_o, P) (W + Rot · children)`.
    pub(crate) fn to_parent(&self, children: &Force<T>, pos: &Vector3<T>) -> Force<T> {
        let turned = children.to_parent(&self.turn, &Vector3::zeros());
        (self.wrench + turned).to_parent(&self.fixed, pos)
    }
}

/// Body `d`'s frame before its joint's rotation with its own block's
/// wrench from `theta` there, if the body is revolute about an axis along a
/// frame axis and its block is symmetric about it. (Attachments' wrenches
/// stay in the body frame with the children's.)
pub(crate) fn unturned<T: Real>(
    model: &Model,
    layout: ParamLayout,
    kin: &Kinematics<T>,
    d: usize,
    [q, qd, qdd]: [T; 3],
    theta: &[T],
) -> Option<Unturned<T>> {
    if !symmetric(model, layout, d, theta) {
        return None;
    }
    let joint = &model.joints[d];
    let axis = joint.axis.into_inner();
    let block = &theta[layout.body_offset(d)..][..layout.kind.per_body()];
    let r_o = *joint.origin.rotation.to_rotation_matrix().matrix();
    let fixed = constant_matrix::<T>(&r_o);
    let (w, wd, vd) = frame_motion(model, kin, d, &fixed.transpose(), &kin.pos[d], qd, qdd);
    let mut wrench = Force::zero();
    for (column, &t) in frame_columns(layout.kind, w, wd, vd).iter().zip(block) {
        wrench.force += column.force * t;
        wrench.moment += column.moment * t;
    }
    Some(Unturned {
        fixed,
        turn: axis_rotation(&Matrix3::identity(), &axis, q),
        wrench,
    })
}

/// Whether some body of `model` is symmetric about its joint axis in
/// `theta` (so that the unturned route of
/// [`crate::regressor_recursive::inverse_dynamics_routed`]
/// differs from the plain inverse dynamics).
pub fn any_symmetric<T: Real>(model: &Model, layout: ParamLayout, theta: &[T]) -> bool {
    (0..model.dof()).any(|d| symmetric(model, layout, d, theta))
}

/// Whether body `d` is revolute about an axis along a frame axis and its
/// own block of `theta` is symmetric about it.
fn symmetric<T: Real>(model: &Model, layout: ParamLayout, d: usize, theta: &[T]) -> bool {
    let joint = &model.joints[d];
    let axis = joint.axis.into_inner();
    let block = &theta[layout.body_offset(d)..][..layout.kind.per_body()];
    joint.kind == JointKind::Revolute
        && (0..3)
            .find(|&k| snap(axis[k]).abs() == 1.0)
            .is_some_and(|k| symmetric_about(layout.kind, block, k))
}

/// Whether a body's parameter `block` is unchanged by rotations about
/// frame axis `k`: its first moment along `k`, and each inertia-like tensor
/// with no products involving `k` or across it and equal diagonal entries
/// across it.
fn symmetric_about<T: Real>(kind: ParamKind, block: &[T], k: usize) -> bool {
    let (j, l) = ((k + 1) % 3, (k + 2) % 3);
    let tensors: &[(usize, &[(usize, usize); 6])] = match kind {
        ParamKind::Ten => &[(4, &PAIRS10)],
        ParamKind::Sixteen => &[(4, &PAIRS16_MPP), (10, &PAIRS16_MPP)],
    };
    let first_moment_on_axis = block[1 + j].is_zero() && block[1 + l].is_zero();
    first_moment_on_axis
        && tensors.iter().all(|&(offset, pairs)| {
            let entry = |a: usize, b: usize| {
                let at = pairs.iter().position(|&p| p == (a.min(b), a.max(b)));
                block[offset + at.expect("every pair is listed")]
            };
            [entry(j, l), entry(j, k), entry(l, k)]
                .iter()
                .all(T::is_zero)
                && entry(j, j) == entry(l, l)
        })
}

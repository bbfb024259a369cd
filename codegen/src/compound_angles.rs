//! Compound angles of parallel revolute joints, in the inverse dynamics
//! `τ = Y θ` (Algorithm 2.1's outward pass [2.3]–[2.5] and inward pass
//! [2.102]–[2.106]).
//!
//! When a revolute joint `j`'s axis is its revolute parent `p`'s
//! (`R_o,j a_j = σ a_p`, σ = ±1: the PUMA 560's joints 2 and 3, a UR arm's
//! 2, 3 and 4), body `j`'s axes in its grandparent's depend on
//! `φ = q_p + σ q_j` alone: `R(pp → j) = R_o,p Rot(a_p, φ) R_o,j`, with
//! `sin φ`, `cos φ` from products of the joints' own (six operations, no
//! more trigonometry). Hand-derived models are written in them
//! (Armstrong, Khatib and Burdick's `S23`, `C23`); the rotation by `q_p` and
//! then `q_j` hides them from the expression graph. With them:
//!
//! - outward, straight from the grandparent:
//!   `ω_j = Rᵀ ω_pp + ρ a_j`, `ω̇_j = Rᵀ ω̇_pp + (Rᵀ ω_pp) × ρ a_j + ρ̇ a_j`,
//!   `ρ = σ q̇_p + q̇_j`, `ρ̇ = σ q̈_p + q̈_j` (both joints turn about one axis);
//! - inward, body `j`'s moment passes to the grandparent through `R` alone.
//!   With `P_j = d a_p + P_⊥` (the joint's origin in `p`'s frame split along
//!   the axis), the moment of `j`'s wrench about `p`'s origin is
//!   `R_j M + P_⊥ × R_j f` with `M = n + d σ a_j × f`: the parent keeps the
//!   force and `P_⊥ × R_j f`, joint `p`'s torque adds `a_p · R_j M =
//!   σ a_j · n` (joint `j`'s own moment torque), and the grandparent takes
//!   `R M`.
//!
//! The adaptation product `Yᵀ s` of a fused kernel moves the same way (its
//! `u`'s angular part `Rᵀ u_pp + (σ s_p + s_j) a_j`). Each is exact; the
//! generator takes this route joint by joint where it costs fewer
//! operations, like slid frames ([`crate::frame_slide::SlideFrames`]): the
//! PUMA 560's base-reduced inverse dynamics in its fewest-operations form
//! goes from 317 to 304 operations, by default from 353 to 307
//! (docs/performance.md, "Compound angles of parallel joints").

use nalgebra::{Matrix3, Vector3};

use crate::model::{JointKind, Model};
use crate::regressor_recursive::{Kinematics, Turn, constant_vector};
use crate::scalar::Real;
use crate::spatial::{Force, Motion};

/// How close `|R_o,j a_j · a_p|` must be to 1 for the axes to count as
/// parallel: the compound route is exact only for parallel axes, so only
/// rounding of the model's angles may separate them.
const PARALLEL: f64 = 1e-12;

/// Body `j`'s axes in its grandparent's through the compound angle, where
/// joint `j` and its parent turn about one axis.
pub(crate) struct Compound<T: Real> {
    /// The parent `p`.
    pub(crate) parent: usize,
    /// σ: `+1` where the axes have the same sense, `−1` where opposite.
    pub(crate) sign: f64,
    /// `d = a_p · P_j`, the joint origin's offset along the common axis.
    axial: f64,
    /// `R(pp → j) = R_o,p Rot(a_p, q_p + σ q_j) R_o,j`.
    rot: Matrix3<T>,
}

/// The parent of revolute joint `j` and the sense of its axis, where the
/// parent is revolute about the same axis.
fn parallel_parent(model: &Model, j: usize) -> Option<(usize, f64)> {
    let joint = &model.joints[j];
    let p = joint.parent?;
    let parent = &model.joints[p];
    if joint.kind != JointKind::Revolute || parent.kind != JointKind::Revolute {
        return None;
    }
    let along = joint.origin.rotation * joint.axis.into_inner();
    let dot = along.dot(&parent.axis.into_inner());
    ((dot.abs() - 1.0).abs() < PARALLEL).then_some((p, dot.signum()))
}

/// The joints of `model` parallel to their parents' (below 64, the joints
/// a [`crate::regressor_recursive::Route`] can name).
pub fn parallel_joints(model: &Model) -> Vec<usize> {
    (0..model.dof().min(64))
        .filter(|&j| parallel_parent(model, j).is_some())
        .collect()
}

/// The compound frame of every body whose joint is in `joints` (bit `j`)
/// and parallel to its parent's (`None` for the others) at positions `q`.
pub(crate) fn compound_frames<T: Real>(
    model: &Model,
    q: &[T],
    joints: u64,
) -> Vec<Option<Compound<T>>> {
    (0..model.dof())
        .map(|j| {
            if j >= 64 || joints & (1 << j) == 0 {
                return None;
            }
            let (p, sign) = parallel_parent(model, j)?;
            let (joint, parent) = (&model.joints[j], &model.joints[p]);
            let a_p = parent.axis.into_inner();
            let sigma = T::constant(sign);
            let (s_p, c_p, s_j, c_j) = (q[p].sin(), q[p].cos(), q[j].sin(), q[j].cos());
            let sin = s_p * c_j + sigma * c_p * s_j;
            let cos = c_p * c_j - sigma * s_p * s_j;
            let pre = parent.origin.rotation.to_rotation_matrix().into_inner();
            let post = joint.origin.rotation.to_rotation_matrix().into_inner();
            Some(Compound {
                parent: p,
                sign,
                axial: a_p.dot(&joint.origin.translation.vector),
                rot: Turn::new(&pre, &a_p, &post).at(sin, cos),
            })
        })
        .collect()
}

/// Body `j`'s angular velocity and acceleration from its grandparent's in
/// `kin` (the base at rest where the parent is a root), joint rates `qd`
/// and accelerations `qdd`.
pub(crate) fn motion<T: Real>(
    model: &Model,
    kin: &Kinematics<T>,
    j: usize,
    frame: &Compound<T>,
    qd: &[T],
    qdd: &[T],
) -> (Vector3<T>, Vector3<T>) {
    let p = frame.parent;
    let (w_pp, wd_pp) = model.joints[p]
        .parent
        .map_or((Vector3::zeros(), Vector3::zeros()), |pp| {
            (kin.w[pp], kin.wd[pp])
        });
    let a = constant_vector::<T>(&model.joints[j].axis.into_inner());
    let sigma = T::constant(frame.sign);
    let rate = a * (sigma * qd[p] + qd[j]);
    let rt = frame.rot.transpose();
    let w_in = rt * w_pp;
    let wd = rt * wd_pp + w_in.cross(&rate) + a * (sigma * qdd[p] + qdd[j]);
    (w_in + rate, wd)
}

/// The angular part of body `j`'s motion vector `u` in the adaptation
/// product `Yᵀ s` before its own joint's rate (`Rᵀ u_pp + σ s_p a_j`, the
/// rates `s` in place of `q̇`), from the grandparent's in `u`.
pub(crate) fn motion_rate<T: Real>(
    model: &Model,
    u: &[Motion<T>],
    j: usize,
    frame: &Compound<T>,
    s: &[T],
) -> Vector3<T> {
    let p = frame.parent;
    let u_pp = model.joints[p]
        .parent
        .map_or(Vector3::zeros(), |pp| u[pp].angular);
    let a = constant_vector::<T>(&model.joints[j].axis.into_inner());
    frame.rot.transpose() * u_pp + a * (T::constant(frame.sign) * s[p])
}

/// Body `j`'s wrench `w` (own frame, children included) split for the
/// inward pass: the part its parent takes (`[P_⊥ × R_j f; R_j f]`, parent
/// frame, `rot` = `R_j`) and the moment its grandparent takes (`R M`,
/// grandparent frame). Joint `p`'s torque adds σ times joint `j`'s
/// `a_j · n`.
pub(crate) fn split<T: Real>(
    model: &Model,
    j: usize,
    frame: &Compound<T>,
    w: &Force<T>,
    rot: &Matrix3<T>,
) -> (Force<T>, Vector3<T>) {
    let joint = &model.joints[j];
    let a_p = model.joints[frame.parent].axis.into_inner();
    let perpendicular = joint.origin.translation.vector - a_p * frame.axial;
    let force = rot * w.force;
    let to_parent = Force::new(constant_vector::<T>(&perpendicular).cross(&force), force);
    let lever = constant_vector::<T>(&(joint.axis.into_inner() * (frame.axial * frame.sign)));
    let moment = frame.rot * (w.moment + lever.cross(&w.force));
    (to_parent, moment)
}

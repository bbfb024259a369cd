//! Forward kinematics and geometric Jacobians of any body or named frame.

use nalgebra::{Isometry3, Matrix6xX, Vector3};

use crate::model::{JointKind, Model};

/// World (base-frame) pose of every body at `q`.
pub fn forward_kinematics(model: &Model, q: &[f64]) -> Vec<Isometry3<f64>> {
    let mut poses: Vec<Isometry3<f64>> = Vec::with_capacity(model.dof());
    for (i, joint) in model.joints.iter().enumerate() {
        let parent = joint.parent.map_or(Isometry3::identity(), |p| poses[p]);
        poses.push(parent * joint.transform(q[i]));
    }
    poses
}

/// World pose of a named frame (URDF link or DH frame), `None` if unknown.
pub fn frame_pose(model: &Model, q: &[f64], name: &str) -> Option<Isometry3<f64>> {
    let frame = model.frame(name)?;
    let body = frame
        .body
        .map_or(Isometry3::identity(), |b| forward_kinematics(model, q)[b]);
    Some(body * frame.offset)
}

/// Geometric Jacobian (6 × DOF, base frame) of a point fixed to `body` at
/// `offset` (body frame): rows 0–2 the point's linear velocity, rows 3–5
/// the body's angular velocity.
pub fn geometric_jacobian(
    model: &Model,
    q: &[f64],
    body: usize,
    offset: &Vector3<f64>,
) -> Matrix6xX<f64> {
    let poses = forward_kinematics(model, q);
    let point = poses[body].transform_point(&(*offset).into()).coords;
    let mut jac = Matrix6xX::zeros(model.dof());
    for j in model.ancestors(body) {
        let axis = poses[j].rotation * model.joints[j].axis.into_inner();
        let origin = poses[j].translation.vector;
        let (lin, ang) = match model.joints[j].kind {
            JointKind::Revolute => (axis.cross(&(point - origin)), axis),
            JointKind::Prismatic => (axis, Vector3::zeros()),
        };
        jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
        jac.fixed_view_mut::<3, 1>(3, j).copy_from(&ang);
    }
    jac
}

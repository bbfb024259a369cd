//! Forward kinematics and geometric Jacobians of any body or named frame,
//! and the tool-frame kinematics the task-space controllers need (pose,
//! Jacobian, `J̇ q̇`), generic over [`Real`] for the generator.

use nalgebra::{Isometry3, Matrix3, Matrix6xX, Vector3};

use crate::model::{Frame, JointKind, Model};
use crate::regressor_recursive::{joint_placement, snap};
use crate::scalar::Real;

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

/// Base-frame pose, geometric Jacobian and `J̇ q̇` of a frame (the tool),
/// in joint space, over any [`Real`] (numbers or graph nodes).
#[derive(Clone, Debug)]
pub struct ToolKinematics<T: Real> {
    /// Position of the frame origin (base frame).
    pub position: Vector3<T>,
    /// Rotation of the frame (base axes).
    pub rotation: Matrix3<T>,
    /// Per joint, the Jacobian column `[v; ω]` of the frame origin (base
    /// axes, Pinocchio's `LOCAL_WORLD_ALIGNED`); zero for joints that do
    /// not move the frame.
    pub columns: Vec<[T; 6]>,
    /// Per joint, the time derivative of its column along `q̇`: `J̇`
    /// column by column (the Slotine–Li-type task-space laws need `J̇ q̇_ref`,
    /// not only `J̇ q̇`).
    pub column_rates: Vec<[T; 6]>,
    /// `J̇ q̇ = [a; α]` at `q̈ = 0`: the classical acceleration of the frame
    /// origin and the angular acceleration, so that `ẍ = J q̈ + J̇ q̇`.
    pub bias: [T; 6],
}

fn stack<T: Real>(linear: Vector3<T>, angular: Vector3<T>) -> [T; 6] {
    [
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
    ]
}

/// Every body's world rotation, origin, angular velocity, origin velocity
/// and joint axis (world axes).
struct WorldPass<T: Real> {
    rot: Vec<Matrix3<T>>,
    pos: Vec<Vector3<T>>,
    omega: Vec<Vector3<T>>,
    vel: Vec<Vector3<T>>,
    axis: Vec<Vector3<T>>,
}

/// The outward pass in world axes.
fn world_pass<T: Real>(model: &Model, q: &[T], qd: &[T]) -> WorldPass<T> {
    let n = model.dof();
    let zero = Vector3::<T>::zeros();
    let mut w = WorldPass {
        rot: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        omega: Vec::with_capacity(n),
        vel: Vec::with_capacity(n),
        axis: Vec::with_capacity(n),
    };
    for (i, joint) in model.joints.iter().enumerate() {
        let (r, p) = joint_placement(model, i, q[i]);
        let (r_p, p_p, w_p, v_p) = match joint.parent {
            Some(k) => (w.rot[k], w.pos[k], w.omega[k], w.vel[k]),
            None => (Matrix3::identity(), zero, zero, zero),
        };
        let r_i = r_p * r;
        let p_i = p_p + r_p * p;
        let a = r_i * joint.axis.into_inner().map(|x| T::constant(snap(x)));
        let v_origin = v_p + w_p.cross(&(p_i - p_p));
        let (w_i, v_i) = match joint.kind {
            JointKind::Revolute => (w_p + a * qd[i], v_origin),
            JointKind::Prismatic => (w_p, v_origin + a * qd[i]),
        };
        w.rot.push(r_i);
        w.pos.push(p_i);
        w.omega.push(w_i);
        w.vel.push(v_i);
        w.axis.push(a);
    }
    w
}

/// The frame's rotation, origin and origin velocity (world axes).
fn frame_motion<T: Real>(frame: &Frame, w: &WorldPass<T>) -> (Matrix3<T>, Vector3<T>, Vector3<T>) {
    let r_off = frame
        .offset
        .rotation
        .to_rotation_matrix()
        .matrix()
        .map(|x| T::constant(snap(x)));
    let p_off = frame
        .offset
        .translation
        .vector
        .map(|x| T::constant(snap(x)));
    match frame.body {
        Some(b) => {
            let arm = w.rot[b] * p_off;
            (
                w.rot[b] * r_off,
                w.pos[b] + arm,
                w.vel[b] + w.omega[b].cross(&arm),
            )
        }
        None => (r_off, p_off, Vector3::zeros()),
    }
}

/// [`ToolKinematics`] of `frame` at joint positions `q` and rates `qd`.
pub fn tool_kinematics<T: Real>(
    model: &Model,
    frame: &Frame,
    q: &[T],
    qd: &[T],
) -> ToolKinematics<T> {
    let n = model.dof();
    let zero = Vector3::<T>::zeros();
    let w = world_pass(model, q, qd);
    let (rotation, position, v_t) = frame_motion(frame, &w);
    let WorldPass {
        pos,
        omega,
        vel,
        axis,
        ..
    } = w;
    let mut columns = vec![[T::zero(); 6]; n];
    let mut column_rates = vec![[T::zero(); 6]; n];
    let mut bias = [T::zero(); 6];
    let ancestors = frame.body.map_or(Vec::new(), |b| model.ancestors(b));
    for &j in ancestors.iter().rev() {
        let (a, r) = (axis[j], position - pos[j]);
        // The axis is fixed in body j: it turns with ω_j.
        let a_dot = omega[j].cross(&a);
        match model.joints[j].kind {
            JointKind::Revolute => {
                columns[j] = stack(a.cross(&r), a);
                column_rates[j] = stack(a_dot.cross(&r) + a.cross(&(v_t - vel[j])), a_dot);
            }
            JointKind::Prismatic => {
                columns[j] = stack(a, zero);
                column_rates[j] = stack(a_dot, zero);
            }
        }
        for (b, rate) in bias.iter_mut().zip(&column_rates[j]) {
            *b += *rate * qd[j];
        }
    }
    ToolKinematics {
        position,
        rotation,
        columns,
        column_rates,
        bias,
    }
}

/// [`tool_kinematics`] in the generalised coordinates: `q`, `q̇` per
/// coordinate, one Jacobian column per coordinate (mimic columns folded,
/// `J = J_joints G`).
pub fn tool_kinematics_in_coordinates(
    model: &Model,
    frame: &Frame,
    q: &[f64],
    qd: &[f64],
) -> ToolKinematics<f64> {
    let joints = tool_kinematics(
        model,
        frame,
        &crate::mimic::positions(model, q),
        &crate::mimic::rates(model, qd),
    );
    let fold = |per_joint: &[[f64; 6]]| {
        let mut folded = vec![[0.0; 6]; model.nq()];
        for (column, c) in per_joint.iter().zip(model.coupling()) {
            for (out, x) in folded[c.coordinate].iter_mut().zip(column) {
                *out += c.multiplier * x;
            }
        }
        folded
    };
    ToolKinematics {
        columns: fold(&joints.columns),
        column_rates: fold(&joints.column_rates),
        ..joints
    }
}

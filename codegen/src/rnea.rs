//! Plain recursive Newton–Euler inverse dynamics (Luh–Walker–Paul, in
//! Craig's centre-of-mass form, thesis [2.3]–[2.5] and the inward force and
//! moment balance). It is written independently of every regressor and
//! serves as the oracle the regressors and the generated code are checked
//! against.

use nalgebra::{DVector, Matrix3, Vector3};

use crate::model::{JointKind, Model};

/// `τ = H(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇, q̈)` with the model's gravity,
/// including rotor inertia `I_m q̈` and friction `F_v q̇ + F_c sign(q̇)`.
pub fn inverse_dynamics(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
    inverse_dynamics_with_gravity(model, q, qd, qdd, &model.gravity)
}

/// As [`inverse_dynamics`] with another gravity vector (zero gives the
/// velocity and inertial terms alone).
pub fn inverse_dynamics_with_gravity(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
) -> DVector<f64> {
    let n = model.dof();
    assert!(
        q.len() == n && qd.len() == n && qdd.len() == n,
        "state length must equal DOF {n}"
    );
    let bodies = outward(model, q, qd, qdd, gravity);
    inward(model, qd, qdd, bodies)
}

/// Each body's joint transform (rotation and origin in the parent's frame)
/// and the net force and moment about its origin, in its own frame.
struct BodyWrenches {
    rot: Vec<Matrix3<f64>>,
    pos: Vec<Vector3<f64>>,
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
}

/// The outward pass: velocities and accelerations from the base (moving
/// with `−gravity`), then each body's `m a_c` and moment about its origin.
fn outward(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    gravity: &Vector3<f64>,
) -> BodyWrenches {
    let n = model.dof();
    let mut bodies = BodyWrenches {
        rot: vec![Matrix3::zeros(); n],
        pos: vec![Vector3::zeros(); n],
        force: vec![Vector3::zeros(); n],
        moment: vec![Vector3::zeros(); n],
    };
    let mut w = vec![Vector3::zeros(); n];
    let mut wd = vec![Vector3::zeros(); n];
    let mut vd = vec![Vector3::zeros(); n];
    for i in 0..n {
        let joint = &model.joints[i];
        let x = joint.transform(q[i]);
        let (rot, pos) = (
            *x.rotation.to_rotation_matrix().matrix(),
            x.translation.vector,
        );
        let rt = rot.transpose();
        let (w_p, wd_p, vd_p) = match joint.parent {
            Some(p) => (w[p], wd[p], vd[p]),
            None => (Vector3::zeros(), Vector3::zeros(), -gravity),
        };
        let z = joint.axis.into_inner();
        let w_in = rt * w_p;
        let vd_origin = rt * (wd_p.cross(&pos) + w_p.cross(&w_p.cross(&pos)) + vd_p);
        match joint.kind {
            JointKind::Revolute => {
                w[i] = w_in + z * qd[i];
                wd[i] = rt * wd_p + w_in.cross(&(z * qd[i])) + z * qdd[i];
                vd[i] = vd_origin;
            }
            JointKind::Prismatic => {
                w[i] = w_in;
                wd[i] = rt * wd_p;
                vd[i] = vd_origin + 2.0 * w[i].cross(&(z * qd[i])) + z * qdd[i];
            }
        }
        let body = &model.effective_inertia(i);
        let c = body.com;
        let vd_com = wd[i].cross(&c) + w[i].cross(&w[i].cross(&c)) + vd[i];
        let force = body.mass * vd_com;
        bodies.moment[i] =
            body.inertia_com * wd[i] + w[i].cross(&(body.inertia_com * w[i])) + c.cross(&force);
        (bodies.rot[i], bodies.pos[i], bodies.force[i]) = (rot, pos, force);
    }
    bodies
}

/// The inward pass: each joint's torque (or force) from the wrench of its
/// subtree, plus its drive terms; the wrench then moved to the parent.
fn inward(model: &Model, qd: &[f64], qdd: &[f64], mut bodies: BodyWrenches) -> DVector<f64> {
    let n = model.dof();
    let mut tau = DVector::zeros(n);
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        let z = joint.axis.into_inner();
        tau[i] = match joint.kind {
            JointKind::Revolute => z.dot(&bodies.moment[i]),
            JointKind::Prismatic => z.dot(&bodies.force[i]),
        } + joint.rotor_inertia * qdd[i]
            + joint.viscous * qd[i]
            + joint.coulomb * sign(qd[i]);
        if let Some(p) = joint.parent {
            let f = bodies.rot[i] * bodies.force[i];
            let m = bodies.rot[i] * bodies.moment[i] + bodies.pos[i].cross(&f);
            bodies.moment[p] += m;
            bodies.force[p] += f;
        }
    }
    tau
}

/// `sign(x)` with `sign(0) = 0`.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

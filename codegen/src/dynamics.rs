//! Whole-model dynamics from the oracle Newton–Euler and a passivity-based
//! recursion: mass matrix, gravity, a Coriolis matrix with `Ḣ − 2C`
//! skew-symmetric, forward dynamics and energy.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::kinematics::forward_kinematics;
use crate::model::{JointKind, Model};
use crate::rnea::inverse_dynamics_with_gravity;
use crate::spatial::{Force, Motion};

/// `H(q)`, including rotor inertia: column `j` is Newton–Euler with
/// `q̇ = 0`, `q̈ = e_j` and no gravity.
pub fn mass_matrix(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let n = model.dof();
    let zero = vec![0.0; n];
    let mut h = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        h.set_column(
            j,
            &inverse_dynamics_with_gravity(model, q, &zero, &e, &Vector3::zeros()),
        );
    }
    h
}

/// `g(q)`: Newton–Euler at rest.
pub fn gravity_torque(model: &Model, q: &[f64]) -> DVector<f64> {
    let zero = vec![0.0; model.dof()];
    inverse_dynamics_with_gravity(model, q, &zero, &zero, &model.gravity)
}

/// The passivity-based recursion (Niemeyer & Slotine; Slotine–Li [1.32]–[1.36]):
/// `H q̈_r + C(q, q̇) q̇_r + g` with a `C` for which `Ḣ − 2C` is
/// skew-symmetric, rigid-body terms only (no rotor inertia or friction).
pub fn passivity_torque(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    qd_ref: &[f64],
    qdd_ref: &[f64],
    gravity: &Vector3<f64>,
) -> DVector<f64> {
    let n = model.dof();
    let mut rot: Vec<Matrix3<f64>> = Vec::with_capacity(n);
    let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(n);
    let mut v: Vec<Motion<f64>> = Vec::with_capacity(n);
    let mut vr: Vec<Motion<f64>> = Vec::with_capacity(n);
    let mut ar: Vec<Motion<f64>> = Vec::with_capacity(n);
    let mut f: Vec<Force<f64>> = Vec::with_capacity(n);
    let zero = Vector3::zeros();
    for i in 0..n {
        let joint = &model.joints[i];
        let x = joint.transform(q[i]);
        let r = *x.rotation.to_rotation_matrix().matrix();
        let p = x.translation.vector;
        let (v_p, vr_p, ar_p) = match joint.parent {
            Some(k) => (v[k], vr[k], ar[k]),
            None => (Motion::zero(), Motion::zero(), Motion::new(zero, -gravity)),
        };
        let s = Motion::joint_axis(joint.axis.into_inner(), joint.kind == JointKind::Revolute);
        let vi = v_p.to_child(&r, &p) + s.scaled(qd[i]);
        let vri = vr_p.to_child(&r, &p) + s.scaled(qd_ref[i]);
        let ari = ar_p.to_child(&r, &p) + s.scaled(qdd_ref[i]) + vi.cross(&s.scaled(qd_ref[i]));
        f.push(passivity_body_force(model, i, &vi, &vri, &ari));
        rot.push(r);
        pos.push(p);
        v.push(vi);
        vr.push(vri);
        ar.push(ari);
    }
    joint_torques(model, f, &rot, &pos)
}

/// Body `i`'s force in the passivity recursion: `I a_r + ½ (v ×* I v_r −
/// I (v × v_r) + v_r ×* I v)`, whose velocity part makes `Ḣ − 2C` skew.
fn passivity_body_force(
    model: &Model,
    i: usize,
    v: &Motion<f64>,
    v_ref: &Motion<f64>,
    a_ref: &Motion<f64>,
) -> Force<f64> {
    let body = &model.effective_inertia(i);
    let (m, c, i_o) = (body.mass, body.com * body.mass, body.inertia_origin());
    // The spatial inertia about the body origin applied to a motion.
    let inertia = |u: &Motion<f64>| {
        Force::new(
            i_o * u.angular + c.cross(&u.linear),
            u.linear * m - c.cross(&u.angular),
        )
    };
    let gyro = v.cross_force(&inertia(v_ref))
        + inertia(&v.cross(v_ref)).scaled(-1.0)
        + v_ref.cross_force(&inertia(v));
    inertia(a_ref) + gyro.scaled(0.5)
}

/// The inward pass: each body's force `f` projected on its joint's axis,
/// then carried to its parent (`rot`, `pos`: the orientation and origin of
/// each joint's child frame in its parent's).
fn joint_torques(
    model: &Model,
    mut f: Vec<Force<f64>>,
    rot: &[Matrix3<f64>],
    pos: &[Vector3<f64>],
) -> DVector<f64> {
    let n = model.dof();
    let mut tau = DVector::zeros(n);
    for i in (0..n).rev() {
        let joint = &model.joints[i];
        let a = joint.axis.into_inner();
        tau[i] = match joint.kind {
            JointKind::Revolute => a.dot(&f[i].moment),
            JointKind::Prismatic => a.dot(&f[i].force),
        };
        if let Some(k) = joint.parent {
            let up = f[i].to_parent(&rot[i], &pos[i]);
            f[k] = f[k] + up;
        }
    }
    tau
}

/// A Coriolis matrix `C(q, q̇)` with `C q̇` the velocity terms and
/// `Ḣ − 2C` skew-symmetric (column `j` from [`passivity_torque`] with `q̇_r = e_j`).
pub fn coriolis_matrix(model: &Model, q: &[f64], qd: &[f64]) -> DMatrix<f64> {
    let n = model.dof();
    let zero = vec![0.0; n];
    let mut c = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        c.set_column(
            j,
            &passivity_torque(model, q, qd, &e, &zero, &Vector3::zeros()),
        );
    }
    c
}

/// Why forward dynamics failed.
#[derive(Clone, Debug, PartialEq)]
pub enum ForwardDynamicsError {
    /// `H(q)` is not positive definite (massless subtree or bad data).
    SingularMassMatrix,
}

/// `q̈ = H⁻¹ (τ − C q̇ − g − f)` by Cholesky.
pub fn forward_dynamics(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<DVector<f64>, ForwardDynamicsError> {
    let zero = vec![0.0; model.dof()];
    let bias = inverse_dynamics_with_gravity(model, q, qd, &zero, &model.gravity);
    let h = mass_matrix(model, q);
    let chol = h
        .cholesky()
        .ok_or(ForwardDynamicsError::SingularMassMatrix)?;
    Ok(chol.solve(&(DVector::from_column_slice(tau) - bias)))
}

/// Kinetic energy computed from body velocities (independent of `H`),
/// rotor energy `½ I_m q̇²` included.
pub fn kinetic_energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let n = model.dof();
    let mut w: Vec<Vector3<f64>> = Vec::with_capacity(n);
    let mut v: Vec<Vector3<f64>> = Vec::with_capacity(n);
    let mut energy = 0.0;
    for i in 0..n {
        let joint = &model.joints[i];
        let x = joint.transform(q[i]);
        let rt = x.rotation.inverse();
        let p = x.translation.vector;
        let (w_p, v_p) = joint
            .parent
            .map_or((Vector3::zeros(), Vector3::zeros()), |k| (w[k], v[k]));
        let a = joint.axis.into_inner();
        let (mut wi, mut vi) = (rt * w_p, rt * (v_p + w_p.cross(&p)));
        match joint.kind {
            JointKind::Revolute => wi += a * qd[i],
            JointKind::Prismatic => vi += a * qd[i],
        }
        let body = &model.effective_inertia(i);
        let vc = vi + wi.cross(&body.com);
        energy += 0.5 * body.mass * vc.norm_squared()
            + 0.5 * wi.dot(&(body.inertia_com * wi))
            + 0.5 * joint.rotor_inertia * qd[i] * qd[i];
        w.push(wi);
        v.push(vi);
    }
    energy
}

/// Potential energy `−Σ m gᵀ p_c` (base frame).
pub fn potential_energy(model: &Model, q: &[f64]) -> f64 {
    forward_kinematics(model, q)
        .iter()
        .enumerate()
        .map(|(i, pose)| {
            let body = model.effective_inertia(i);
            let c = pose.transform_point(&body.com.into()).coords;
            -body.mass * model.gravity.dot(&c)
        })
        .sum()
}

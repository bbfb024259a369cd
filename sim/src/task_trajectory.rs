//! Virtual tool trajectories `x_v(t)` of the Chapter 3 experiments, and a
//! numerical inverse kinematics for their initial configurations.

use dynreg_codegen::Model;
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::model::Frame;
use dynreg_runtime::task_space::{OrientationError, Pose, TaskSample, orientation_error};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// §3.7: the ellipse `x₁ = a cos ωt`, `x₂ = b sin ωt`, with the part
/// beyond the wall `x₁ = wall_x` replaced by a straight segment `depth`
/// behind it (so that the target presses with about `K · depth`). The
/// corners are rounded by a softplus of width `blend` so that `ẋ_v` and
/// `ẍ_v` are continuous: a corner would ask for a velocity step of 2.8 m/s
/// when the segment ends.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct EllipseWithWall {
    /// Semi-axis along x₁ (m).
    pub a_m: f64,
    /// Semi-axis along x₂ (m).
    pub b_m: f64,
    /// Angular rate (rad/s).
    pub omega_rad_s: f64,
    /// The wall's position `x₁ = wall_x` (m).
    pub wall_x_m: f64,
    /// How far behind the wall the straight segment lies (m).
    pub depth_m: f64,
    /// Width of the rounded corners (m).
    pub blend_m: f64,
}

impl EllipseWithWall {
    /// `x_v(t)`; orientation fixed (the planar task has no angular rows).
    pub fn at(&self, t: f64) -> TaskSample<f64> {
        let (s, c) = (self.omega_rad_s * t).sin_cos();
        let w = self.omega_rad_s;
        let segment = self.wall_x_m - self.depth_m;
        // x₁ = segment + softplus(u), u = a cos ωt − segment.
        let (u, ud, udd) = (
            self.a_m * c - segment,
            -self.a_m * w * s,
            -self.a_m * w * w * c,
        );
        let z = u / self.blend_m;
        let softplus = self.blend_m * ((-z.abs()).exp().ln_1p() + z.max(0.0));
        let sigmoid = 1.0 / (1.0 + (-z).exp());
        let x1 = segment + softplus;
        let v1 = sigmoid * ud;
        let a1 = sigmoid * (1.0 - sigmoid) * ud * ud / self.blend_m + sigmoid * udd;
        TaskSample {
            pose: Pose {
                position: [x1, self.b_m * s, 0.0],
                rotation: IDENTITY,
            },
            velocity: [v1, self.b_m * w * c, 0.0, 0.0, 0.0, 0.0],
            acceleration: [a1, -self.b_m * w * w * s, 0.0, 0.0, 0.0, 0.0],
        }
    }
}

/// A joint path by piecewise cubic Hermite interpolation through knots
/// `(t, q, q̇)`, mapped to the tool: `x_v = L(q)`, `ẋ_v = J q̇`,
/// `ẍ_v = J q̈ + J̇ q̇` (reachable and away from singularities by design).
#[derive(Clone, Debug, Serialize)]
pub struct JointPath {
    /// Knot times (s), increasing.
    pub times: Vec<f64>,
    /// Knot positions.
    pub positions: Vec<Vec<f64>>,
    /// Knot velocities.
    pub velocities: Vec<Vec<f64>>,
}

impl JointPath {
    /// `q`, `q̇`, `q̈` at `t` (held at the ends).
    pub fn joints(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let last = self.times.len() - 1;
        let t = t.clamp(self.times[0], self.times[last]);
        let k = (0..last)
            .find(|&k| t <= self.times[k + 1])
            .unwrap_or(last - 1);
        let h = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / h;
        let (p0, p1, v0, v1) = (
            &self.positions[k],
            &self.positions[k + 1],
            &self.velocities[k],
            &self.velocities[k + 1],
        );
        let basis = [
            (
                2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                6.0 * s * s - 6.0 * s,
                12.0 * s - 6.0,
            ),
            (
                s.powi(3) - 2.0 * s * s + s,
                3.0 * s * s - 4.0 * s + 1.0,
                6.0 * s - 4.0,
            ),
            (
                -2.0 * s.powi(3) + 3.0 * s * s,
                -6.0 * s * s + 6.0 * s,
                -12.0 * s + 6.0,
            ),
            (s.powi(3) - s * s, 3.0 * s * s - 2.0 * s, 6.0 * s - 2.0),
        ];
        let n = p0.len();
        let mut out = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let values = [p0[i], h * v0[i], p1[i], h * v1[i]];
            for (b, v) in basis.iter().zip(values) {
                out.0[i] += b.0 * v;
                out.1[i] += b.1 * v / h;
                out.2[i] += b.2 * v / (h * h);
            }
        }
        out
    }

    /// The tool sample of the path at `t`.
    pub fn at(&self, model: &Model, frame: &Frame, t: f64) -> TaskSample<f64> {
        let (q, qd, qdd) = self.joints(t);
        tool_sample(model, frame, &q, &qd, &qdd)
    }
}

/// The tool's pose, velocity and acceleration for a joint motion.
pub fn tool_sample(
    model: &Model,
    frame: &Frame,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> TaskSample<f64> {
    let k = tool_kinematics_in_coordinates(model, frame, q, qd);
    let row = |r: usize, v: &[f64]| k.columns.iter().zip(v).map(|(c, x)| c[r] * x).sum::<f64>();
    TaskSample {
        pose: Pose {
            position: k.position.into(),
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| k.rotation[(i, j)])),
        },
        velocity: std::array::from_fn(|r| row(r, qd)),
        acceleration: std::array::from_fn(|r| row(r, qdd) + k.bias[r]),
    }
}

/// Joint positions that put the tool at `target` in the given task rows
/// (damped Newton from `guess`, orientation by the axis-angle error).
///
/// # Errors
/// No convergence to 1e-10 in 200 iterations.
pub fn inverse_kinematics(
    model: &Model,
    frame: &Frame,
    target: &Pose<f64>,
    rows: &[usize],
    guess: &[f64],
) -> Result<Vec<f64>, String> {
    let mut q = guess.to_vec();
    let zero = vec![0.0; q.len()];
    for _ in 0..200 {
        let k = tool_kinematics_in_coordinates(model, frame, &q, &zero);
        let rotation = std::array::from_fn(|i| std::array::from_fn(|j| k.rotation[(i, j)]));
        let angular = orientation_error(&rotation, &target.rotation, OrientationError::AxisAngle)
            .map_err(|e| format!("{e:?}"))?;
        let full: Vec<f64> = (0..3)
            .map(|r| k.position[r] - target.position[r])
            .chain(angular)
            .collect();
        let e = DVector::from_iterator(rows.len(), rows.iter().map(|&r| full[r]));
        if e.amax() < 1e-10 {
            return Ok(q);
        }
        let j = DMatrix::from_fn(rows.len(), q.len(), |r, c| k.columns[c][rows[r]]);
        let damped = &j * j.transpose() + DMatrix::identity(rows.len(), rows.len()) * 1e-8;
        let step = j.transpose() * damped.lu().solve(&e).ok_or("singular IK step")?;
        for (x, d) in q.iter_mut().zip(step.iter()) {
            *x -= d;
        }
    }
    Err(format!(
        "inverse kinematics did not converge for {target:?}"
    ))
}

/// The joint velocity that gives the tool velocity `velocity` in the task
/// rows (least squares, minimum norm).
///
/// # Errors
/// A singular Jacobian.
pub fn joint_velocity(
    model: &Model,
    frame: &Frame,
    q: &[f64],
    rows: &[usize],
    velocity: &[f64; 6],
) -> Result<Vec<f64>, String> {
    let k = tool_kinematics_in_coordinates(model, frame, q, &vec![0.0; q.len()]);
    let j = DMatrix::from_fn(rows.len(), q.len(), |r, c| k.columns[c][rows[r]]);
    let v = DVector::from_iterator(rows.len(), rows.iter().map(|&r| velocity[r]));
    let qd = j
        .svd(true, true)
        .solve(&v, 1e-12)
        .map_err(|e| format!("joint velocity: {e}"))?;
    Ok(qd.as_slice().to_vec())
}

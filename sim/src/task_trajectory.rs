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

/// Minimum-jerk time scaling `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` on `[t0, t1]`:
/// `(s, ṡ, s̈)`, at rest outside.
pub fn minimum_jerk(t: f64, t0: f64, t1: f64) -> (f64, f64, f64) {
    let d = t1 - t0;
    let tau = ((t - t0) / d).clamp(0.0, 1.0);
    if tau <= 0.0 || tau >= 1.0 {
        return (tau, 0.0, 0.0);
    }
    let (t2, t3) = (tau * tau, tau * tau * tau);
    (
        10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2,
        (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / d,
        (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (d * d),
    )
}

/// The leg that has started last at `t` (the first before any has).
fn active_leg<L: Copy>(legs: &[L], t: f64, start: fn(&L) -> f64) -> Option<L> {
    legs.iter()
        .rev()
        .find(|l| t >= start(l))
        .or(legs.first())
        .copied()
}

/// One leg of a planar tool path: a quadratic Bézier curve from `from`
/// through the pull of `control` to `to`, the tool angle (about z)
/// interpolated from `angle_from` to `angle_to`, both on a minimum-jerk
/// time scaling over `[t0, t1]`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct BezierLeg {
    /// Start and end time (s).
    pub time_s: [f64; 2],
    /// Start point (m).
    pub from: [f64; 2],
    /// Control point (m).
    pub control: [f64; 2],
    /// End point (m).
    pub to: [f64; 2],
    /// Tool angle at the start and the end (rad).
    pub angle_rad: [f64; 2],
}

/// A planar tool path in the x–y plane at height `z`: legs one after the
/// other, at rest between them.
#[derive(Clone, Debug, Serialize)]
pub struct PlanarPath {
    /// The legs, in time order.
    pub legs: Vec<BezierLeg>,
    /// The plane's z (m).
    pub z_m: f64,
}

impl PlanarPath {
    /// `x_v(t)`: position, rotation about z, and their rates.
    pub fn at(&self, t: f64) -> TaskSample<f64> {
        let leg = active_leg(&self.legs, t, |l| l.time_s[0]).unwrap_or(BezierLeg {
            time_s: [0.0, 1.0],
            from: [0.0; 2],
            control: [0.0; 2],
            to: [0.0; 2],
            angle_rad: [0.0; 2],
        });
        let (s, sd, sdd) = minimum_jerk(t, leg.time_s[0], leg.time_s[1]);
        let curve = |k: usize| {
            let (a, b, c) = (leg.from[k], leg.control[k], leg.to[k]);
            let value = (1.0 - s) * (1.0 - s) * a + 2.0 * s * (1.0 - s) * b + s * s * c;
            let slope = 2.0 * (1.0 - s) * (b - a) + 2.0 * s * (c - b);
            let curvature = 2.0 * (a - 2.0 * b + c);
            (value, slope * sd, curvature * sd * sd + slope * sdd)
        };
        let ((x, xd, xdd), (y, yd, ydd)) = (curve(0), curve(1));
        let [a0, a1] = leg.angle_rad;
        let angle = a0 + (a1 - a0) * s;
        let (sin, cos) = angle.sin_cos();
        TaskSample {
            pose: Pose {
                position: [x, y, self.z_m],
                rotation: [[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]],
            },
            velocity: [xd, yd, 0.0, 0.0, 0.0, (a1 - a0) * sd],
            acceleration: [xdd, ydd, 0.0, 0.0, 0.0, (a1 - a0) * sdd],
        }
    }
}

/// One straight leg of a tool path in space, on a minimum-jerk time
/// scaling over `[t0, t1]`.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct StraightLeg {
    /// Start and end time (s).
    pub time_s: [f64; 2],
    /// Start point (m).
    pub from: [f64; 3],
    /// End point (m).
    pub to: [f64; 3],
}

/// A tool path of straight legs at a constant orientation, at rest
/// between the legs.
#[derive(Clone, Debug, Serialize)]
pub struct CartesianPath {
    /// The legs, in time order.
    pub legs: Vec<StraightLeg>,
    /// The tool orientation (row-major).
    pub rotation: [[f64; 3]; 3],
}

impl CartesianPath {
    /// `x_v(t)`.
    pub fn at(&self, t: f64) -> TaskSample<f64> {
        let rest = StraightLeg {
            time_s: [0.0, 1.0],
            from: [0.0; 3],
            to: [0.0; 3],
        };
        let leg = active_leg(&self.legs, t, |l| l.time_s[0]).unwrap_or(rest);
        let (s, sd, sdd) = minimum_jerk(t, leg.time_s[0], leg.time_s[1]);
        let d: [f64; 3] = std::array::from_fn(|k| leg.to[k] - leg.from[k]);
        TaskSample {
            pose: Pose {
                position: std::array::from_fn(|k| leg.from[k] + s * d[k]),
                rotation: self.rotation,
            },
            velocity: [d[0] * sd, d[1] * sd, d[2] * sd, 0.0, 0.0, 0.0],
            acceleration: [d[0] * sdd, d[1] * sdd, d[2] * sdd, 0.0, 0.0, 0.0],
        }
    }
}

/// The tool's pose at `q`.
pub fn tool_pose(model: &Model, frame: &Frame, q: &[f64]) -> Pose<f64> {
    let k = tool_kinematics_in_coordinates(model, frame, q, &vec![0.0; q.len()]);
    Pose {
        position: k.position.into(),
        rotation: std::array::from_fn(|i| std::array::from_fn(|j| k.rotation[(i, j)])),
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
            wrap_revolute(model, &mut q);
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

/// Revolute coordinates into `(−π, π]` (the solution nearest the
/// interpolation's natural range; the pose is unchanged).
fn wrap_revolute(model: &Model, q: &mut [f64]) {
    use std::f64::consts::{PI, TAU};
    for (joint, c) in model.joints.iter().zip(model.coupling()) {
        let independent = c.multiplier == 1.0 && c.offset == 0.0;
        if independent && joint.kind == dynreg_codegen::model::JointKind::Revolute {
            let x = q[c.coordinate];
            q[c.coordinate] = x - TAU * ((x + PI) / TAU).ceil() + TAU;
        }
    }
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
    let svd = j.clone().svd(true, true);
    let solve = |b: &DVector<f64>| {
        svd.solve(b, 1e-12)
            .map_err(|e| format!("joint velocity: {e}"))
    };
    // Then the same solve of its own residual: nalgebra's SVD sometimes
    // reproduces its matrix to only 5·10⁻¹⁰ (nalgebra issue 1172).
    let first = solve(&v)?;
    let qd = &first + solve(&(&v - &j * &first))?;
    Ok(qd.as_slice().to_vec())
}

/// `(J, q̇, τ)` of [`joint_motion`].
pub type JointMotion = (DMatrix<f64>, DVector<f64>, DVector<f64>);

/// The joint motion that gives the tool the task-row velocity and
/// acceleration `velocity`, `acceleration` at `q` (`q̇ = J⁻¹ẋ`,
/// `q̈ = J⁻¹(ẍ − J̇q̇)`, square `J`), with the task-row Jacobian and the
/// generic inverse dynamics of that motion: `(J, q̇, τ)`.
///
/// # Errors
/// A singular task Jacobian.
pub fn joint_motion(
    model: &Model,
    frame: &Frame,
    q: &[f64],
    rows: &[usize],
    velocity: &[f64],
    acceleration: &[f64],
) -> Result<JointMotion, String> {
    let n = q.len();
    let k0 = tool_kinematics_in_coordinates(model, frame, q, &vec![0.0; n]);
    let j = DMatrix::from_fn(rows.len(), n, |r, c| k0.columns[c][rows[r]]);
    let lu = j.clone().lu();
    let qd = lu
        .solve(&DVector::from_column_slice(velocity))
        .ok_or("singular arm Jacobian")?;
    let k1 = tool_kinematics_in_coordinates(model, frame, q, qd.as_slice());
    let bias = DVector::from_iterator(rows.len(), rows.iter().map(|&r| k1.bias[r]));
    let qdd = lu
        .solve(&(DVector::from_column_slice(acceleration) - bias))
        .ok_or("singular arm Jacobian")?;
    let torque = dynreg_codegen::rnea::inverse_dynamics(model, q, qd.as_slice(), qdd.as_slice());
    Ok((j, qd, torque))
}

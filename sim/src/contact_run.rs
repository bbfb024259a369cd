//! The closed loop of a task-space (impedance) controller against a plant
//! whose tool meets an [`Environment`]: the controller at its own rate with
//! zero-order hold, the plant by RK4 with the contact force at every stage,
//! a noisy force sensor; what happened is recorded per control sample.

use dynreg_codegen::Model;
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::model::Frame;
use dynreg_runtime::task_space::TaskSample;
use dynreg_runtime::{ControlError, Measurement};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::contact::{Environment, ForceSensor, ToolContact, contact_step};
use crate::run::limited;

/// A task-space controller under test.
pub trait TaskController<const N: usize> {
    /// One control sample from the joint measurement, the sensor's wrench
    /// `[f; n]` (what the tool exerts, base axes) and the virtual
    /// trajectory sample.
    fn step(
        &mut self,
        m: &Measurement<f64, N>,
        wrench: &[f64; 6],
        virtual_sample: &TaskSample<f64>,
        dt: f64,
    ) -> Result<[f64; N], ControlError>;
    /// The current estimate of the unknown parameter, if it adapts.
    fn estimate(&self) -> Option<f64> {
        None
    }
    /// `x_r − x_v` of the position rows, if the controller has a TIRT.
    fn reference_offset(&self) -> Option<[f64; 3]> {
        None
    }
}

/// The target impedance of one base axis, for the force the target
/// prescribes: its spring–damper part `F_target = k(x_v − x) + b(ẋ_v − ẋ)`.
/// The inertial part `m(ẍ_v − ẍ)` is left out: it is the instantaneous
/// tool acceleration, which on a light tool is dominated by sensor noise
/// fed through `Jᵀ F̂` (a 3 N noise moves the planar PUMA's tip by the
/// equivalent of hundreds of newtons), not by the contact.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AxisImpedance {
    /// Target damping (N·s/m).
    pub damping: f64,
    /// Target stiffness (N/m).
    pub stiffness: f64,
}

/// A contact simulation.
pub struct ContactSetup<'a, const N: usize> {
    /// The true robot.
    pub plant: &'a Model,
    /// The tool frame the force acts on.
    pub tool: &'a str,
    /// The walls.
    pub environment: &'a Environment,
    /// Initial positions and velocities.
    pub q0: [f64; N],
    /// Initial velocities.
    pub qd0: [f64; N],
    /// The virtual trajectory `x_v(t)`.
    pub virtual_trajectory: &'a dyn Fn(f64) -> TaskSample<f64>,
    /// The target impedance per base axis x, y, z (`None`: not a task row).
    pub target: [Option<AxisImpedance>; 3],
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Actuator limits of the plant.
    pub torque_limit: Option<[f64; N]>,
    /// Force sensor noise, standard deviation (N) per force row.
    pub force_noise_n: f64,
    /// Moment noise, standard deviation (N·m) per moment row.
    pub moment_noise_nm: f64,
    /// Seed of the noise.
    pub seed: u64,
}

/// What a contact run recorded, one entry per control sample.
#[derive(Clone, Debug, Default)]
pub struct ContactTrace {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Tool position (m).
    pub position: Vec<[f64; 3]>,
    /// Virtual trajectory position (m).
    pub virtual_position: Vec<[f64; 3]>,
    /// TIRT position `x_r`, if the controller has one.
    pub reference_position: Vec<Option<[f64; 3]>>,
    /// True force the tool exerts on the environment (N).
    pub force: Vec<[f64; 3]>,
    /// The sensor's force reading (N).
    pub measured_force: Vec<[f64; 3]>,
    /// The force the target impedance's spring and damper prescribe for
    /// the actual motion ([`AxisImpedance`]).
    pub target_force: Vec<[f64; 3]>,
    /// Whether the tool is inside a wall.
    pub in_contact: Vec<bool>,
    /// Applied (saturated) torques per joint.
    pub tau: Vec<Vec<f64>>,
    /// Angle between the tool and the virtual orientation (rad).
    pub orientation_error: Vec<f64>,
    /// The controller's estimate, if it adapts.
    pub estimate: Vec<Option<f64>>,
    /// Samples where the controller returned an error (torque held).
    pub rejected: usize,
    /// When the simulated robot left any sensible range (run stopped).
    pub diverged_at: Option<f64>,
}

impl ContactTrace {
    /// Per sample: whether it is at least `transient` seconds after the
    /// latest contact onset (or in free motion before any).
    pub fn outside_impacts(&self, transient: f64) -> Vec<bool> {
        let mut onset = f64::NEG_INFINITY;
        (0..self.t.len())
            .map(|k| {
                if self.in_contact[k] && (k == 0 || !self.in_contact[k - 1]) {
                    onset = self.t[k];
                }
                self.t[k] - onset >= transient
            })
            .collect()
    }
}

/// Runs one task controller against the plant and environment of `setup`.
///
/// # Errors
/// An unknown tool frame, bad sensor noise, or a plant whose forward
/// dynamics fail.
pub fn run_contact<const N: usize>(
    setup: &ContactSetup<'_, N>,
    controller: &mut dyn TaskController<N>,
) -> Result<ContactTrace, String> {
    let frame = setup
        .plant
        .frame(setup.tool)
        .ok_or_else(|| format!("the plant has no tool frame '{}'", setup.tool))?;
    let contact = ToolContact {
        model: setup.plant,
        frame,
        environment: setup.environment,
    };
    let mut sensor = ForceSensor::new(setup.force_noise_n, setup.moment_noise_nm, setup.seed)?;
    let dt = 1.0 / setup.rate_hz;
    let (substeps, h) = integration_steps(setup, frame, dt);
    let (mut q, mut qd) = (setup.q0.to_vec(), setup.qd0.to_vec());
    let mut tau = [0.0; N];
    let mut trace = ContactTrace::default();
    let steps = (setup.duration * setup.rate_hz).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let target = (setup.virtual_trajectory)(t);
        let (position, _, wall_force) = contact.state(&q, &qd);
        let f_ext = -wall_force;
        let wrench = sensor.measure(&f_ext);
        let m = Measurement {
            q: std::array::from_fn(|i| q[i]),
            qd: std::array::from_fn(|i| qd[i]),
            qdd: None,
        };
        match controller.step(&m, &wrench, &target, dt) {
            Ok(command) => tau = limited(command, &setup.torque_limit),
            Err(_) => trace.rejected += 1,
        }
        let target_force = prescribed_force(setup, frame, &q, &qd, &target);
        record(
            &mut trace,
            t,
            &q,
            &qd,
            frame,
            setup.plant,
            &target,
            controller,
        );
        trace.force.push(f_ext.into());
        trace.measured_force.push([wrench[0], wrench[1], wrench[2]]);
        trace.target_force.push(target_force);
        trace
            .in_contact
            .push(setup.environment.in_contact(&position));
        trace.tau.push(tau.to_vec());
        let stepped = (0..substeps).try_for_each(|_| contact.step(&mut q, &mut qd, &tau, h));
        if stepped.is_err() || q.iter().chain(&qd).any(|x| !x.is_finite() || x.abs() > 1e4) {
            trace.diverged_at = Some(t);
            break;
        }
    }
    Ok(trace)
}

/// RK4 substeps per control sample and their length: `ω h ≤ 0.05` for the
/// stiffest wall against half the tool's smallest effective mass at the
/// start, and at most 0.5 ms.
fn integration_steps<const N: usize>(
    setup: &ContactSetup<'_, N>,
    frame: &Frame,
    dt: f64,
) -> (usize, f64) {
    let tool_mass = 0.5 * min_effective_mass(setup.plant, frame, &setup.q0);
    let max_step = contact_step(setup.environment.max_stiffness(), tool_mass, 5e-4);
    let substeps = (dt / max_step).ceil().max(1.0) as usize;
    (substeps, dt / substeps as f64)
}

/// Pose-related entries of one sample.
#[allow(clippy::too_many_arguments)]
fn record<const N: usize>(
    trace: &mut ContactTrace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    frame: &Frame,
    plant: &Model,
    target: &TaskSample<f64>,
    controller: &dyn TaskController<N>,
) {
    let k = tool_kinematics_in_coordinates(plant, frame, q, qd);
    let r_v = Matrix3::from_fn(|i, j| target.pose.rotation[i][j]);
    let cos = (((k.rotation * r_v.transpose()).trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    let p_v = target.pose.position;
    trace.t.push(t);
    trace.position.push(k.position.into());
    trace.virtual_position.push(p_v);
    trace.reference_position.push(
        controller
            .reference_offset()
            .map(|d| [p_v[0] + d[0], p_v[1] + d[1], p_v[2] + d[2]]),
    );
    trace.orientation_error.push(cos.acos());
    trace.estimate.push(controller.estimate());
}

/// `F_target = K(x_v − x) + B(ẋ_v − ẋ)` per target axis ([`AxisImpedance`]).
fn prescribed_force<const N: usize>(
    setup: &ContactSetup<'_, N>,
    frame: &Frame,
    q: &[f64],
    qd: &[f64],
    target: &TaskSample<f64>,
) -> [f64; 3] {
    let k = tool_kinematics_in_coordinates(setup.plant, frame, q, qd);
    let mut force = [0.0; 3];
    for (axis, impedance) in setup.target.iter().enumerate() {
        if let Some(z) = impedance {
            let x = k.position[axis] - target.pose.position[axis];
            let xd = k
                .columns
                .iter()
                .zip(qd)
                .map(|(c, v)| c[axis] * v)
                .sum::<f64>()
                - target.velocity[axis];
            force[axis] = -(z.damping * xd + z.stiffness * x);
        }
    }
    force
}

/// The smallest effective mass of the tool point at `q`, `1 / λ_max(J_v H⁻¹ J_vᵀ)`
/// (kg): it sets the contact's stiffest frequency.
fn min_effective_mass(plant: &Model, frame: &Frame, q: &[f64]) -> f64 {
    let h = dynreg_codegen::dynamics::mass_matrix(plant, q);
    let k = tool_kinematics_in_coordinates(plant, frame, q, &vec![0.0; q.len()]);
    let j = nalgebra::DMatrix::from_fn(3, q.len(), |r, c| k.columns[c][r]);
    let mobility = h
        .cholesky()
        .map(|c| &j * c.inverse() * j.transpose())
        .map(|m| m.symmetric_eigenvalues().max());
    match mobility {
        Some(largest) if largest > 0.0 => 1.0 / largest,
        _ => 1.0,
    }
}

/// `|v|` of a 3-vector.
pub fn norm3(v: &[f64; 3]) -> f64 {
    Vector3::from(*v).norm()
}

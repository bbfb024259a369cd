//! Hogan's conventional impedance control [3.3]–[3.7] in joint form. The
//! target impedance [3.3] `M(ẍ − ẍ_v) + B(ẋ − ẋ_v) + K(x − x_v) = −F_ext`
//! is imposed by
//! `τ = Y(q, q̇, q̈*) θ + Jᵀ F_ext`,
//! `q̈* = (M J)⁻¹ [K(x_v − x) + B(ẋ_v − J q̇) + M ẍ_v − M J̇ q̇ − F_ext]` [3.7],
//! i.e. `J q̈* = ẍ_v − M⁻¹[K e + B ė + F_ext] − J̇ q̇` with `e = x − x_v`.
//!
//! `F_ext` is the force the tool exerts on the environment (the sensor's
//! reading, task rows, base axes); the robot feels `−F_ext`. `M`, `B`, `K`
//! may be full; they are checked symmetric positive definite. With exact
//! `θ`, a perfect sensor and a square, well-conditioned `J` the closed loop
//! is exactly [3.3]; the model is not adapted (Algorithms 3.1 and 3.2 do).

use crate::force_filter::ForceFilter;
use crate::linalg::{cholesky_solve, is_symmetric_positive_definite, mat_t_vec, mat_vec};
use crate::model::ToolModel;
use crate::scalar::Float;
use crate::task_space::{TaskSample, TaskSpace};
use crate::{ControlError, Measurement, all_finite, saturate};

/// Why an impedance controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImpedanceError {
    /// `M`, `B` or `K` is not symmetric positive definite (or not finite).
    NotPositiveDefinite,
}

/// A full target impedance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetImpedance<S, const M: usize> {
    mass: [[S; M]; M],
    damping: [[S; M]; M],
    stiffness: [[S; M]; M],
}

impl<S: Float, const M: usize> TargetImpedance<S, M> {
    /// Checks each matrix symmetric positive definite.
    pub fn new(
        mass: [[S; M]; M],
        damping: [[S; M]; M],
        stiffness: [[S; M]; M],
    ) -> Result<Self, ImpedanceError> {
        let ok = [&mass, &damping, &stiffness]
            .iter()
            .all(|m| is_symmetric_positive_definite(m));
        if !ok {
            return Err(ImpedanceError::NotPositiveDefinite);
        }
        Ok(TargetImpedance {
            mass,
            damping,
            stiffness,
        })
    }

    /// Diagonal `M`, `B`, `K`.
    pub fn diagonal(
        mass: [S; M],
        damping: [S; M],
        stiffness: [S; M],
    ) -> Result<Self, ImpedanceError> {
        let diag = |d: [S; M]| -> [[S; M]; M] {
            core::array::from_fn(|i| {
                core::array::from_fn(|j| if i == j { d[i] } else { S::zero() })
            })
        };
        Self::new(diag(mass), diag(damping), diag(stiffness))
    }

    /// `M⁻¹(−K e − B ė − f)`: the acceleration the target imposes on `e`.
    pub fn acceleration(&self, e: &[S; M], ed: &[S; M], force: &[S; M]) -> Option<[S; M]> {
        let (ke, be) = (mat_vec(&self.stiffness, e), mat_vec(&self.damping, ed));
        let rhs: [S; M] = core::array::from_fn(|k| -ke[k] - be[k] - force[k]);
        cholesky_solve(&self.mass, &rhs)
    }
}

/// The controller: target impedance, task, model parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impedance<S, const N: usize, const P: usize, const M: usize> {
    /// The target impedance [3.3].
    pub target: TargetImpedance<S, M>,
    /// The task rows and `J⁻¹`.
    pub task: TaskSpace<S, M>,
    /// The model parameters `θ` (exact or not: no adaptation).
    pub theta: [S; P],
    /// Optional low-pass filter of the measured force.
    pub filter: ForceFilter<S, M>,
    /// Actuator limits: each torque clamped to `±limit`.
    pub torque_limit: Option<[S; N]>,
}

impl<S: Float, const N: usize, const P: usize, const M: usize> Impedance<S, N, P, M> {
    /// One sample: the torque for the measured state, the measured force
    /// `force` (`F_ext`, task rows) and the virtual trajectory sample.
    ///
    /// # Errors
    /// [`ControlError::NonFiniteInput`], [`ControlError::BadSampleTime`],
    /// [`ControlError::NearSingular`], [`ControlError::OrientationOutOfRange`],
    /// [`ControlError::NonFiniteOutput`]; the filter is left unchanged.
    pub fn step<R: ToolModel<N, P, Scalar = S>>(
        &mut self,
        m: &Measurement<S, N>,
        force: &[S; M],
        virtual_sample: &TaskSample<S>,
        dt: S,
    ) -> Result<[S; N], ControlError> {
        crate::check_task_inputs(m, virtual_sample, dt)?;
        let force = self.filter.peek(force, dt)?;
        let trig = R::joint_trig(&m.q);
        let tool = self.task.tool_state::<N, P, R>(&trig, &m.q, &m.qd);
        let e = self.task.pose_error(&tool.pose, &virtual_sample.pose)?;
        let target_velocity = self.task.select(&virtual_sample.velocity);
        let ed: [S; M] = core::array::from_fn(|k| tool.velocity[k] - target_velocity[k]);
        let correction = self
            .target
            .acceleration(&e, &ed, &force)
            .ok_or(ControlError::NonFiniteOutput)?;
        let (bias, xdd_v) = (
            mat_vec(&tool.jacobian_rate, &m.qd),
            self.task.select(&virtual_sample.acceleration),
        );
        let task_acceleration: [S; M] =
            core::array::from_fn(|k| xdd_v[k] + correction[k] - bias[k]);
        let qdd_star = self.task.solve(&tool.jacobian, &task_acceleration)?;
        let mut tau = [S::zero(); N];
        R::inverse_dynamics_with_trig(&trig, &m.q, &m.qd, &qdd_star, &self.theta, &mut tau);
        let jt_f = mat_t_vec(&tool.jacobian, &force);
        for i in 0..N {
            tau[i] += jt_f[i];
        }
        if !all_finite(&tau) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.filter.commit(force);
        saturate(&mut tau, &self.torque_limit);
        Ok(tau)
    }
}

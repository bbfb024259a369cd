//! Computed torque [1.9]–[1.13]: `τ = H q̈* + C q̇ + g` with
//! `q̈* = q̈_d + K_v ė + K_p e`, evaluated as one inverse-dynamics call.

use crate::model::RobotModel;
use crate::scalar::Float;
use crate::{ControlError, Desired, Measurement, all_finite, check_inputs, saturate};

/// Computed-torque gains, the model's parameters and torque limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComputedTorque<S, const N: usize, const P: usize> {
    /// Position gains `K_p`.
    pub kp: [S; N],
    /// Velocity gains `K_v`.
    pub kv: [S; N],
    /// The model parameters θ used for `Y θ`.
    pub theta: [S; P],
    /// Actuator limits: each torque clamped to `±limit`.
    pub torque_limit: Option<[S; N]>,
}

impl<S: Float, const N: usize, const P: usize> ComputedTorque<S, N, P> {
    /// Critically damped gains `K_p = ω²`, `K_v = 2ω` [1.13].
    pub fn critically_damped(omega: [S; N], theta: [S; P]) -> Self {
        let two = S::from_f64(2.0);
        ComputedTorque {
            kp: omega.map(|w| w * w),
            kv: omega.map(|w| two * w),
            theta,
            torque_limit: None,
        }
    }

    /// One sample: `τ = Y(q, q̇, q̈_d + K_v ė + K_p e) θ` [1.9]–[1.13].
    ///
    /// # Errors
    /// [`ControlError::NonFiniteInput`], [`ControlError::BadSampleTime`],
    /// [`ControlError::NonFiniteOutput`].
    pub fn step<M: RobotModel<N, P, Scalar = S>>(
        &self,
        m: &Measurement<S, N>,
        d: &Desired<S, N>,
        dt: S,
    ) -> Result<[S; N], ControlError> {
        check_inputs(m, d, dt)?;
        let mut qdd = d.qdd;
        for i in 0..N {
            qdd[i] += self.kv[i] * (d.qd[i] - m.qd[i]) + self.kp[i] * (d.q[i] - m.q[i]);
        }
        let mut tau = [S::zero(); N];
        M::inverse_dynamics(&m.q, &m.qd, &qdd, &self.theta, &mut tau);
        if !all_finite(&tau) {
            return Err(ControlError::NonFiniteOutput);
        }
        saturate(&mut tau, &self.torque_limit);
        Ok(tau)
    }
}

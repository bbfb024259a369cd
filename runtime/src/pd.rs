//! PD control [1.2] and PD with gravity compensation [1.8]:
//! `τ = K_p e + K_v ė (+ g(q))`, `e = q_d − q`.

use crate::model::RobotModel;
use crate::scalar::Float;
use crate::{ControlError, Desired, Measurement, all_finite, check_inputs, saturate};

/// PD gains, optional gravity compensation and torque limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pd<S, const N: usize, const P: usize> {
    /// Position gains `K_p`.
    pub kp: [S; N],
    /// Velocity gains `K_v`.
    pub kv: [S; N],
    /// `Some(θ)`: add `g(q)` computed with θ [1.8].
    pub gravity_theta: Option<[S; P]>,
    /// Actuator limits: each torque clamped to `±limit`.
    pub torque_limit: Option<[S; N]>,
}

impl<S: Float, const N: usize, const P: usize> Pd<S, N, P> {
    /// One sample: `τ = K_p e + K_v ė (+ g(q))`.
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
        let mut tau = [S::zero(); N];
        if let Some(theta) = &self.gravity_theta {
            M::gravity(&m.q, theta, &mut tau);
        }
        for i in 0..N {
            tau[i] += self.kp[i] * (d.q[i] - m.q[i]) + self.kv[i] * (d.qd[i] - m.qd[i]);
        }
        if !all_finite(&tau) {
            return Err(ControlError::NonFiniteOutput);
        }
        saturate(&mut tau, &self.torque_limit);
        Ok(tau)
    }
}

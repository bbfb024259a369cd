//! Craig's adaptive computed torque [1.15]–[1.30]:
//! `τ = Y(q, q̇, q̈*) θ̂` with `q̈* = q̈_d + K_v ė + K_p e`, `e = q_d − q`;
//! filtered error `e₁ = ė + Ψ e` with `0 < ψ_j < k_vj` so that
//! `(s + ψ_j)/(s² + k_vj s + k_pj)` is strictly positive real (Appendix B);
//! update `θ̂̇_u = Γ Y_u(q, q̇, q̈)ᵀ Ĥ⁻¹ e₁`. It needs `q̈` (measured, or
//! estimated here by differencing `q̇` when the measurement has none) and
//! `Ĥ⁻¹`, applied by Cholesky.
//!
//! Failure mode: when `Ĥ(θ̂)` is not positive definite the step returns
//! [`ControlError::SingularMassMatrix`] and leaves the estimate unchanged;
//! [`Craig::last_torque`] still holds the computed-torque command of that
//! sample, which the caller may apply.

use crate::adaptation::Adaptation;
use crate::linalg::cholesky_solve;
use crate::model::RobotModel;
use crate::scalar::Float;
use crate::{ControlError, Desired, Measurement, all_finite, check_inputs, saturate};

/// Why Craig's controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CraigConfigError {
    /// Joint `j` breaks `0 < ψ_j < k_vj` (the SPR condition) or `k_pj > 0`.
    NotStrictlyPositiveReal(usize),
}

/// Controller state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Craig<S, const N: usize, const P: usize, const U: usize> {
    kp: [S; N],
    kv: [S; N],
    psi: [S; N],
    /// The known/unknown split and the estimate `θ̂_u`.
    pub adaptation: Adaptation<S, P, U>,
    /// Actuator limits: each torque clamped to `±limit`.
    pub torque_limit: Option<[S; N]>,
    previous_qd: Option<[S; N]>,
    last_torque: [S; N],
}

impl<S: Float, const N: usize, const P: usize, const U: usize> Craig<S, N, P, U> {
    /// Checks the SPR condition `0 < ψ < k_v` and `k_p > 0` per joint.
    pub fn new(
        kp: [S; N],
        kv: [S; N],
        psi: [S; N],
        adaptation: Adaptation<S, P, U>,
    ) -> Result<Self, CraigConfigError> {
        for j in 0..N {
            if !(psi[j] > S::zero() && psi[j] < kv[j] && kp[j] > S::zero()) {
                return Err(CraigConfigError::NotStrictlyPositiveReal(j));
            }
        }
        Ok(Craig {
            kp,
            kv,
            psi,
            adaptation,
            torque_limit: None,
            previous_qd: None,
            last_torque: [S::zero(); N],
        })
    }

    /// The torque computed in the last step (also when it returned
    /// [`ControlError::SingularMassMatrix`]).
    pub fn last_torque(&self) -> [S; N] {
        self.last_torque
    }

    /// One sample: the torque, and the estimate advanced over `dt` with the
    /// filtered error `e₁ = ė + ψ e` and `Ĥ⁻¹` (Cholesky).
    ///
    /// # Errors
    /// [`ControlError::NonFiniteInput`], [`ControlError::BadSampleTime`],
    /// [`ControlError::SingularMassMatrix`] (estimate unchanged),
    /// [`ControlError::NonFiniteOutput`].
    pub fn step<M: RobotModel<N, P, Scalar = S>>(
        &mut self,
        m: &Measurement<S, N>,
        d: &Desired<S, N>,
        dt: S,
    ) -> Result<[S; N], ControlError> {
        check_inputs(m, d, dt)?;
        let mut qdd_star = d.qdd;
        let mut e1 = [S::zero(); N];
        for i in 0..N {
            let e = d.q[i] - m.q[i];
            let ed = d.qd[i] - m.qd[i];
            qdd_star[i] += self.kv[i] * ed + self.kp[i] * e;
            e1[i] = ed + self.psi[i] * e;
        }
        let theta = self.adaptation.theta();
        let mut tau = [S::zero(); N];
        M::inverse_dynamics(&m.q, &m.qd, &qdd_star, &theta, &mut tau);
        if !all_finite(&tau) {
            return Err(ControlError::NonFiniteOutput);
        }
        saturate(&mut tau, &self.torque_limit);
        let qdd = match (m.qdd, self.previous_qd) {
            (Some(a), _) => a,
            (None, Some(prev)) => core::array::from_fn(|i| (m.qd[i] - prev[i]) / dt),
            (None, None) => qdd_star,
        };
        self.previous_qd = Some(m.qd);
        self.last_torque = tau;
        let mut h = [[S::zero(); N]; N];
        M::mass_matrix(&m.q, &theta, &mut h);
        let x = cholesky_solve(&h, &e1).ok_or(ControlError::SingularMassMatrix)?;
        let mut ytx = [S::zero(); P];
        M::regressor_transpose_times(&m.q, &m.qd, &qdd, &x, &mut ytx);
        let direction = self.adaptation.project(&ytx);
        self.adaptation.estimate = self
            .adaptation
            .stepped(&direction, dt)
            .ok_or(ControlError::NonFiniteOutput)?;
        Ok(tau)
    }
}

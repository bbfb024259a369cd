//! Algorithm 3.1, the Craig-type adaptive impedance controller [3.9]–[3.25].
//!
//! The reference `x_r` is the TIRT ([`crate::tirt`]); `e = x − x_r`,
//! `B_m = M⁻¹B`, `K_m = M⁻¹K` (diagonal). Control [3.10]:
//! `τ = Y(q, q̇, q̈*) θ̂ + Jᵀ F̂ + Jᵀ F_c`,
//! `J q̈* = ẍ_r − B_m ė − K_m e − J̇ q̇`; robust term `F_c = −γ Ĥ_x e*` [3.22]
//! with the filtered error `e* = ė + Ψ e`, `0 < ψ_i < b_mi` (the SPR
//! condition of Appendix B, checked at construction); update [3.19]
//! `θ̂̇ = −Γ Y_xᵀ Ĥ_x⁻¹ e* = −Γ Y(q, q̇, q̈)ᵀ Ĥ⁻¹ Jᵀ e*` (joint form, as
//! `Y_x = J⁻ᵀY`, `Ĥ_x⁻¹ = J Ĥ⁻¹ Jᵀ`). It needs `q̈` (measured, or the
//! difference of `q̇` over the sample) and `Ĥ⁻¹` (Cholesky; a mass matrix
//! that is not positive definite is [`ControlError::SingularMassMatrix`]).
//! `Jᵀ F_c = −γ Ĥ J⁻¹ e*`, so `Ĥ_x` is never formed.
//!
//! **The robust gain γ** (the OCR of [3.23] is unclear; derived here). With
//! `θ̃ = θ − θ̂` and the force error `ΔF = F̂ − F`, the plant
//! `H q̈ + h = τ − Jᵀ F` under this law gives
//! `ë + B_m ė + K_m e = Ĥ_x⁻¹(−Y_x θ̃ + ΔF + F_c)`.
//! For `X = [e; ė]` and the SPR pair `(P, Q)` of `(s + ψ)/(s² + b_m s + k_m)`,
//! `V = Xᵀ P X + θ̃ᵀ Γ⁻¹ θ̃` has
//! `V̇ = −Xᵀ Q X + 2 e*ᵀ Ĥ_x⁻¹(−Y_x θ̃ + ΔF + F_c) + 2 θ̃ᵀ Γ⁻¹ θ̃̇`.
//! The update cancels the `θ̃` terms; `F_c = −γ Ĥ_x e*` gives `−2γ|e*|²`;
//! with `|ΔF| ≤ δ` [3.21] and `μ = |Ĥ_x⁻¹ e*|`,
//! `V̇ ≤ −α − 2γβ² + 2μδ`, `α = XᵀQX`, `β = |e*|`.
//! So `V̇ < 0` whenever `γ > max(0, (2μδ − α)/(2β²))` (the thesis's [3.25]
//! with its `β²` standing for `2|e*|²`). Since `μ ≤ β / λ_min(Ĥ_x)`, a
//! constant `γ` makes `V̇ < 0` outside `|e*| ≤ δ / (γ λ_min(Ĥ_x))`: the
//! error is ultimately bounded, and [`robust_gain`] picks `γ` for a wanted
//! bound. `γ = 0` (no noise) is the plain adaptive law.
//!
//! The update may run every `update_every` samples (over the elapsed time)
//! to save the `Ĥ` and Cholesky work; the torque is computed every sample.

use crate::adaptation::Adaptation;
use crate::force_filter::ForceFilter;
use crate::linalg::{cholesky_solve, mat_t_vec, mat_vec};
use crate::model::{JointTrig, ToolModel};
use crate::scalar::Float;
use crate::task_space::{TaskSample, TaskSpace};
use crate::tirt::{Tirt, Tracked, track};
use crate::{ControlError, Measurement, all_finite, saturate};

/// Why Algorithm 3.1 could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdaptiveImpedanceError {
    /// Row `k` breaks `0 < ψ_k < b_k / m_k` (SPR).
    NotStrictlyPositiveReal(usize),
    /// `γ` negative or not finite, or `update_every` zero.
    BadGain,
}

/// `γ = δ / (λ_min(Ĥ_x) · bound)`: the robust gain that keeps `|e*|`
/// ultimately below `bound` for a force error `|ΔF| ≤ δ` (module docs).
pub fn robust_gain<S: Float>(force_error_bound: S, min_task_inertia: S, bound: S) -> S {
    force_error_bound / (min_task_inertia * bound)
}

/// Controller state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveImpedanceCraig<S, const N: usize, const P: usize, const U: usize, const M: usize>
{
    psi: [S; M],
    gamma: S,
    update_every: u32,
    samples_since_update: u32,
    previous_qd: Option<[S; N]>,
    /// The task rows and `J⁻¹`.
    pub task: TaskSpace<S, M>,
    /// The reference trajectory (and the target impedance).
    pub tirt: Tirt<S, M>,
    /// The known/unknown split and the estimate `θ̂_u`.
    pub adaptation: Adaptation<S, P, U>,
    /// Optional low-pass filter of the measured force.
    pub filter: ForceFilter<S, M>,
    /// Actuator limits: each torque clamped to `±limit`.
    pub torque_limit: Option<[S; N]>,
}

impl<S: Float, const N: usize, const P: usize, const U: usize, const M: usize>
    AdaptiveImpedanceCraig<S, N, P, U, M>
{
    /// Checks `0 < ψ < b/m` per row, `γ ≥ 0`, `update_every ≥ 1`.
    pub fn new(
        task: TaskSpace<S, M>,
        tirt: Tirt<S, M>,
        psi: [S; M],
        gamma: S,
        update_every: u32,
        adaptation: Adaptation<S, P, U>,
    ) -> Result<Self, AdaptiveImpedanceError> {
        let target = &tirt.impedance;
        for k in 0..M {
            if !(psi[k] > S::zero() && psi[k] < target.damping[k] / target.mass[k]) {
                return Err(AdaptiveImpedanceError::NotStrictlyPositiveReal(k));
            }
        }
        if !(gamma.is_finite() && gamma >= S::zero() && update_every > 0) {
            return Err(AdaptiveImpedanceError::BadGain);
        }
        Ok(AdaptiveImpedanceCraig {
            psi,
            gamma,
            update_every,
            samples_since_update: 0,
            previous_qd: None,
            task,
            tirt,
            adaptation,
            filter: ForceFilter::none(),
            torque_limit: None,
        })
    }

    /// One sample: the torque for the measured state, the measured force
    /// `force` (`F̂_ext`, task rows) and the virtual trajectory sample; the
    /// estimate advanced (every `update_every` samples).
    ///
    /// # Errors
    /// [`ControlError::NonFiniteInput`], [`ControlError::BadSampleTime`],
    /// [`ControlError::NearSingular`], [`ControlError::OrientationOutOfRange`],
    /// [`ControlError::SingularMassMatrix`], [`ControlError::NonFiniteOutput`];
    /// nothing is changed.
    pub fn step<R: ToolModel<N, P, Scalar = S>>(
        &mut self,
        m: &Measurement<S, N>,
        force: &[S; M],
        virtual_sample: &TaskSample<S>,
        dt: S,
    ) -> Result<[S; N], ControlError> {
        let Tracked {
            trig,
            force,
            next_tirt,
            tool,
            e,
            ed,
            xdd_r,
        } = track::<S, N, P, M, R>(
            &self.task,
            &self.tirt,
            &self.filter,
            m,
            force,
            virtual_sample,
            dt,
        )?;
        let target = &self.tirt.impedance;
        let bias = mat_vec(&tool.jacobian_rate, &m.qd);
        let task_acceleration: [S; M] = core::array::from_fn(|k| {
            xdd_r[k]
                - (target.damping[k] * ed[k] + target.stiffness[k] * e[k]) / target.mass[k]
                - bias[k]
        });
        let e_star: [S; M] = core::array::from_fn(|k| ed[k] + self.psi[k] * e[k]);
        let inverse = self.task.factor(&tool.jacobian)?;
        let qdd_star = inverse.solve(&task_acceleration)?;
        let theta = self.adaptation.theta();
        let mut tau = [S::zero(); N];
        R::inverse_dynamics_with_trig(&trig, &m.q, &m.qd, &qdd_star, &theta, &mut tau);
        let jt_f = mat_t_vec(&tool.jacobian, &force);
        let mut h = [[S::zero(); N]; N];
        R::mass_matrix_with_trig(&trig, &m.q, &theta, &mut h);
        let robust = inverse.solve(&e_star)?;
        for i in 0..N {
            let h_row = (0..N).fold(S::zero(), |acc, j| acc + h[i][j] * robust[j]);
            tau[i] += jt_f[i] - self.gamma * h_row;
        }
        if !all_finite(&tau) {
            return Err(ControlError::NonFiniteOutput);
        }
        let estimate = self.updated_estimate::<R>(&trig, m, &h, &tool.jacobian, &e_star, dt)?;
        self.previous_qd = Some(m.qd);
        self.samples_since_update = if estimate.is_some() {
            0
        } else {
            self.samples_since_update + 1
        };
        if let Some(estimate) = estimate {
            self.adaptation.estimate = estimate;
        }
        self.tirt.commit(next_tirt);
        self.filter.commit(force);
        saturate(&mut tau, &self.torque_limit);
        Ok(tau)
    }

    /// The new estimate when this sample updates it: `θ̂̇_u = −Γ Y_uᵀ Ĥ⁻¹ Jᵀ e*`
    /// over the time since the last update.
    fn updated_estimate<R: ToolModel<N, P, Scalar = S>>(
        &self,
        trig: &JointTrig<S, N>,
        m: &Measurement<S, N>,
        h: &[[S; N]; N],
        jacobian: &[[S; N]; M],
        e_star: &[S; M],
        dt: S,
    ) -> Result<Option<[S; U]>, ControlError> {
        if self.samples_since_update + 1 < self.update_every {
            return Ok(None);
        }
        let qdd = match (m.qdd, self.previous_qd) {
            (Some(a), _) => a,
            (None, Some(previous)) => core::array::from_fn(|i| (m.qd[i] - previous[i]) / dt),
            (None, None) => [S::zero(); N],
        };
        let x = cholesky_solve(h, &mat_t_vec(jacobian, e_star))
            .ok_or(ControlError::SingularMassMatrix)?;
        let mut ytx = [S::zero(); P];
        R::regressor_transpose_times_with_trig(trig, &m.q, &m.qd, &qdd, &x, &mut ytx);
        let direction = self.adaptation.project(&ytx).map(|v| -v);
        let elapsed = dt * S::from_f64(f64::from(self.update_every));
        self.adaptation
            .stepped(&direction, elapsed)
            .map(Some)
            .ok_or(ControlError::NonFiniteOutput)
    }
}

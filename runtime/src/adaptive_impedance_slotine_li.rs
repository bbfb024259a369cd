//! Algorithm 3.2, the Slotine–Li-type adaptive impedance controller
//! [3.29]–[3.36].
//!
//! With the TIRT reference `x_r` ([`crate::tirt`]) and `e = x − x_r`:
//! `s = ė + Ψ_s e`, `ẋ_ref = ẋ − s = ẋ_r − Ψ_s e` [3.31],
//! `ẍ_ref = ẍ_r − Ψ_s ė`, `q̇_ref = J⁻¹ ẋ_ref` (`= q̇ − J⁻¹ s` for a
//! square `J`, since `ẋ = J q̇`: one solve fewer),
//! `q̈_ref = J⁻¹(ẍ_ref − J̇ q̇_ref)` (the generated `tool_kinematics`
//! gives `J̇`, exact);
//! `τ = Y(q, q̇, q̇_ref, q̈_ref) θ̂ − Jᵀ K_d s + Jᵀ F̂` [3.36] with the
//! generated Slotine–Li regressor (`Ḣ − 2C` skew, so the Lyapunov argument
//! of [3.34] holds); update [3.33] `θ̂̇ = −Γ Y_xᵀ s = −Γ Yᵀ J⁻¹ s`.
//! No `ẍ`, no `Ĥ⁻¹`. With a force error `|ΔF| ≤ δ`,
//! `V̇ ≤ −(k_d − c)|s|² + δ|s|` [3.35]: `s` is ultimately bounded by
//! `δ / (k_d − c)`.
//!
//! The generated `slotine_li_torque_and_transpose_times` gives `Y θ̂` and
//! `Yᵀ J⁻¹ s` from one evaluation of the regressor's entries; `Y` is never
//! written.

use crate::adaptation::Adaptation;
use crate::force_filter::ForceFilter;
use crate::linalg::{mat_t_vec, mat_vec};
use crate::model::ToolModel;
use crate::scalar::Float;
use crate::task_space::{TaskSample, TaskSpace};
use crate::tirt::{Tirt, Tracked, track};
use crate::{ControlError, Measurement};

/// Why Algorithm 3.2 could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlotineLiImpedanceError {
    /// Row `k` has `ψ_s ≤ 0` or `k_d ≤ 0` (or a value not finite).
    BadGain(usize),
}

/// Controller state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveImpedanceSlotineLi<
    S,
    const N: usize,
    const P: usize,
    const U: usize,
    const M: usize,
> {
    psi: [S; M],
    kd: [S; M],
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
    AdaptiveImpedanceSlotineLi<S, N, P, U, M>
{
    /// Checks `ψ_s > 0` and `k_d > 0` per row.
    pub fn new(
        task: TaskSpace<S, M>,
        tirt: Tirt<S, M>,
        psi: [S; M],
        kd: [S; M],
        adaptation: Adaptation<S, P, U>,
    ) -> Result<Self, SlotineLiImpedanceError> {
        for k in 0..M {
            let ok = |x: S| x.is_finite() && x > S::zero();
            if !(ok(psi[k]) && ok(kd[k])) {
                return Err(SlotineLiImpedanceError::BadGain(k));
            }
        }
        Ok(AdaptiveImpedanceSlotineLi {
            psi,
            kd,
            task,
            tirt,
            adaptation,
            filter: ForceFilter::none(),
            torque_limit: None,
        })
    }

    /// One sample: the torque for the measured state, the measured force
    /// `force` (`F̂_ext`, task rows) and the virtual trajectory sample; the
    /// estimate advanced over `dt`.
    ///
    /// # Errors
    /// [`ControlError::NonFiniteInput`], [`ControlError::BadSampleTime`],
    /// [`ControlError::NearSingular`], [`ControlError::OrientationOutOfRange`],
    /// [`ControlError::NonFiniteOutput`]; nothing is changed.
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
        let s: [S; M] = core::array::from_fn(|k| ed[k] + self.psi[k] * e[k]);
        let xd_ref: [S; M] = core::array::from_fn(|k| tool.velocity[k] - s[k]);
        let inverse = self.task.factor(&tool.jacobian)?;
        let joint_s = inverse.solve(&s)?;
        let qd_ref = inverse.reference_velocity(&m.qd, &xd_ref, &joint_s)?;
        let jd_qd_ref = mat_vec(&tool.jacobian_rate, &qd_ref);
        let task_acceleration: [S; M] =
            core::array::from_fn(|k| xdd_r[k] - self.psi[k] * ed[k] - jd_qd_ref[k]);
        let qdd_ref = inverse.solve(&task_acceleration)?;
        let theta = self.adaptation.theta();
        let (mut tau, mut yts) = ([S::zero(); N], [S::zero(); P]);
        R::slotine_li_torque_and_transpose_times_with_trig(
            &trig, &m.q, &m.qd, &qd_ref, &qdd_ref, &theta, &joint_s, &mut tau, &mut yts,
        );
        let wrench: [S; M] = core::array::from_fn(|k| force[k] - self.kd[k] * s[k]);
        let jt_w = mat_t_vec(&tool.jacobian, &wrench);
        for i in 0..N {
            tau[i] += jt_w[i];
        }
        let tau = self.adaptation.descend(&yts, dt, tau, &self.torque_limit)?;
        self.tirt.commit(next_tirt);
        self.filter.commit(force);
        Ok(tau)
    }
}

//! Task spaces for the impedance controllers of Chapter 3: `M` of the six
//! rows `[v_x, v_y, v_z, ω_x, ω_y, ω_z]` of the tool Jacobian (e.g.
//! `[v_x, v_y]` for a vertical planar arm, all six for the PUMA 560), the
//! pose error, and `J⁻¹ b`.
//!
//! **Pose error** `x − x_v` (actual minus target, base axes): position rows
//! `p − p_v`; angular rows from the orientation error, in one of two forms:
//! - [`OrientationError::CrossProduct`], the thesis's [4.7]:
//!   `e_o = ½ Σ_i r_v,i × r_i` over the rotation columns (n, o, a) of the
//!   target and the actual frame. It equals `sin θ · axis` of the rotation
//!   from the target to the actual frame (the thesis writes it desired minus
//!   actual, on the actual frame's axes: the same vector up to sign and
//!   axes). It is monotone only for `θ < 90°` and vanishes again at 180°,
//!   a false equilibrium, so beyond 90° the step fails with
//!   [`ControlError::OrientationOutOfRange`] instead of pushing the wrong way.
//! - [`OrientationError::AxisAngle`] (beyond the thesis): `θ · axis`, exact
//!   up to 180°; near 180° (`sin θ` vanishing) the axis is taken from the
//!   symmetric part of the rotation, `(R + 1)/2 ≈ a aᵀ`.
//!
//! **`J⁻¹ b`**: a square `J` (`M = N`) by LU with partial pivoting, failing
//! with [`ControlError::NearSingular`] when the pivot ratio
//! `min |u_ii| / max |u_ii|` is below [`TaskSpace::min_pivot_ratio`] (it
//! bounds `1/cond(J)` from above in practice; it depends on the units of the
//! rows, metres against radians). A non-square `J` (beyond the thesis) by
//! damped least squares: `Jᵀ (J Jᵀ + λ² 1)⁻¹ b` for a redundant arm
//! (`M < N`; the minimum-norm joint motion, no null-space control), or
//! `(JᵀJ + λ² 1)⁻¹ Jᵀ b` (`M > N`, least squares). [`TaskSpace::factor`]
//! keeps the factorisation ([`TaskSolver`]) for the several right-hand sides
//! of one control step.

use crate::linalg::{Cholesky, Lu, mat_t_vec, mat_vec};
use crate::model::{JointTrig, ToolModel};
use crate::scalar::Float;
use crate::{ControlError, all_finite};

/// A frame's pose in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<S> {
    /// Origin (m).
    pub position: [S; 3],
    /// Rotation, row-major (columns n, o, a in base axes).
    pub rotation: [[S; 3]; 3],
}

/// One sample of a virtual (target) tool trajectory `x_v`: the pose and
/// all six rows of its velocity and acceleration `[v; ω]`, `[a; α]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSample<S> {
    /// Pose `x_v`.
    pub pose: Pose<S>,
    /// `ẋ_v` (linear, angular; base axes).
    pub velocity: [S; 6],
    /// `ẍ_v`.
    pub acceleration: [S; 6],
}

/// The form of the orientation error (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrientationError {
    /// The thesis's [4.7], `sin θ · axis`, for `θ < 90°`.
    CrossProduct,
    /// `θ · axis`, up to 180°.
    AxisAngle,
}

/// Why a task space could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskSpaceError {
    /// Rows must be distinct, ascending and below 6.
    BadRows,
    /// The pivot ratio or the damping is negative or not finite.
    BadThreshold,
}

/// The rows of the task and how `J⁻¹` is applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSpace<S, const M: usize> {
    rows: [usize; M],
    /// The orientation error of angular rows.
    pub orientation: OrientationError,
    /// `NearSingular` below this LU pivot ratio (square `J`).
    pub min_pivot_ratio: S,
    /// `λ` of the damped least squares (non-square `J`).
    pub damping: S,
}

/// What the controllers read from the tool at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolState<S, const N: usize, const M: usize> {
    /// The tool pose.
    pub pose: Pose<S>,
    /// The task rows of `J`.
    pub jacobian: [[S; N]; M],
    /// `ẋ = J q̇` (task rows).
    pub velocity: [S; M],
    /// The task rows of `J̇`.
    pub jacobian_rate: [[S; N]; M],
}

impl<S: Float, const M: usize> TaskSpace<S, M> {
    /// Rows `rows` (ascending, distinct, `< 6`), [4.7] orientation error,
    /// pivot ratio threshold `1e-6`, damping `1e-3`.
    pub fn new(rows: [usize; M]) -> Result<Self, TaskSpaceError> {
        let ascending = rows.windows(2).all(|w| w[0] < w[1]);
        if !ascending || rows.iter().any(|&r| r >= 6) {
            return Err(TaskSpaceError::BadRows);
        }
        Ok(TaskSpace {
            rows,
            orientation: OrientationError::CrossProduct,
            min_pivot_ratio: S::from_f64(1e-6),
            damping: S::from_f64(1e-3),
        })
    }

    /// With a given pivot-ratio threshold and damping.
    pub fn with_conditioning(
        mut self,
        min_pivot_ratio: S,
        damping: S,
    ) -> Result<Self, TaskSpaceError> {
        let ok = |x: S| x.is_finite() && x >= S::zero();
        if !(ok(min_pivot_ratio) && ok(damping)) {
            return Err(TaskSpaceError::BadThreshold);
        }
        self.min_pivot_ratio = min_pivot_ratio;
        self.damping = damping;
        Ok(self)
    }

    /// The task rows (indices into `[v_x, v_y, v_z, ω_x, ω_y, ω_z]`).
    pub fn rows(&self) -> [usize; M] {
        self.rows
    }

    /// The task rows of a 6-vector. (`get` instead of indexing: the rows
    /// were checked at construction, and this keeps the step panic-free
    /// without the optimiser having to know it.)
    pub fn select(&self, full: &[S; 6]) -> [S; M] {
        core::array::from_fn(|k| full.get(self.rows[k]).copied().unwrap_or(S::zero()))
    }

    /// A task vector as a 6-vector (zero in the other rows).
    pub fn expand(&self, task: &[S; M]) -> [S; 6] {
        let mut full = [S::zero(); 6];
        for (&r, &value) in self.rows.iter().zip(task) {
            if let Some(slot) = full.get_mut(r) {
                *slot = value;
            }
        }
        full
    }

    /// The task rows of a 6 × N matrix.
    pub fn select_rows<const N: usize>(&self, full: &[[S; N]; 6]) -> [[S; N]; M] {
        core::array::from_fn(|k| full.get(self.rows[k]).copied().unwrap_or([S::zero(); N]))
    }

    /// Pose, task Jacobian and task velocity of the tool of `R` at `q`, `q̇`
    /// (`trig` = `R::joint_trig(q)`, shared with the step's other calls).
    pub fn tool_state<const N: usize, const P: usize, R: ToolModel<N, P, Scalar = S>>(
        &self,
        trig: &JointTrig<S, N>,
        q: &[S; N],
        qd: &[S; N],
    ) -> ToolState<S, N, M> {
        let mut tool = ToolState {
            pose: Pose {
                position: [S::zero(); 3],
                rotation: [[S::zero(); 3]; 3],
            },
            jacobian: [[S::zero(); N]; M],
            velocity: [S::zero(); M],
            jacobian_rate: [[S::zero(); N]; M],
        };
        let pose = (&mut tool.pose.position, &mut tool.pose.rotation);
        // All six rows (the only ascending six): written in place, since
        // copying rows just written entry by entry stalls store forwarding.
        let all_rows = (
            <&mut [[S; N]; 6]>::try_from(&mut tool.jacobian[..]),
            <&mut [[S; N]; 6]>::try_from(&mut tool.jacobian_rate[..]),
        );
        if let (Ok(jacobian), Ok(rate)) = all_rows {
            R::tool_kinematics_with_trig(trig, q, qd, pose, jacobian, rate);
        } else {
            let (mut full, mut rate) = ([[S::zero(); N]; 6], [[S::zero(); N]; 6]);
            R::tool_kinematics_with_trig(trig, q, qd, pose, &mut full, &mut rate);
            tool.jacobian = self.select_rows(&full);
            tool.jacobian_rate = self.select_rows(&rate);
        }
        tool.velocity = mat_vec(&tool.jacobian, qd);
        tool
    }

    /// `x − x_v` in the task rows (module documentation).
    ///
    /// # Errors
    /// [`ControlError::OrientationOutOfRange`] for the [4.7] form beyond 90°.
    pub fn pose_error(&self, actual: &Pose<S>, target: &Pose<S>) -> Result<[S; M], ControlError> {
        let angular = if self.rows.iter().any(|&r| r >= 3) {
            orientation_error(&actual.rotation, &target.rotation, self.orientation)?
        } else {
            [S::zero(); 3]
        };
        Ok(core::array::from_fn(|k| match self.rows[k] {
            r @ 0..3 => actual.position[r] - target.position[r],
            r => angular.get(r - 3).copied().unwrap_or(S::zero()),
        }))
    }

    /// `J⁻¹ b` (module documentation).
    ///
    /// # Errors
    /// [`ControlError::NearSingular`].
    pub fn solve<const N: usize>(
        &self,
        j: &[[S; N]; M],
        b: &[S; M],
    ) -> Result<[S; N], ControlError> {
        self.factor(j)?.solve(b)
    }

    /// `J` factored once for several `J⁻¹ b` with the same Jacobian (a
    /// control step solves for the reference velocity, the reference
    /// acceleration and the sliding variable).
    ///
    /// # Errors
    /// [`ControlError::NearSingular`].
    // Inlined for the reason given at `Lu::factor`: an Algorithm 3.2 step
    // went from 1.03–1.05 µs to 0.91–0.94 µs (criterion, 2026-12-21).
    #[inline(always)]
    pub fn factor<'j, const N: usize>(
        &self,
        j: &'j [[S; N]; M],
    ) -> Result<TaskSolver<'j, S, N, M>, ControlError> {
        let damping = self.damping * self.damping;
        let factors = if M == N {
            let square: [[S; M]; M] = core::array::from_fn(|r| {
                core::array::from_fn(|c| j[r].get(c).copied().unwrap_or(S::zero()))
            });
            let lu = Lu::factor(&square).ok_or(ControlError::NearSingular)?;
            // A NaN ratio counts as singular.
            let ratio = lu.pivot_ratio();
            if ratio.partial_cmp(&self.min_pivot_ratio) == Some(core::cmp::Ordering::Less)
                || !ratio.is_finite()
            {
                return Err(ControlError::NearSingular);
            }
            Factors::Square(lu)
        } else if M < N {
            let jjt: [[S; M]; M] = core::array::from_fn(|r| {
                core::array::from_fn(|c| {
                    let dot = (0..N).fold(S::zero(), |acc, k| acc + j[r][k] * j[c][k]);
                    if r == c { dot + damping } else { dot }
                })
            });
            Factors::Wide(Cholesky::factor(&jjt).ok_or(ControlError::NearSingular)?)
        } else {
            let jtj: [[S; N]; N] = core::array::from_fn(|r| {
                core::array::from_fn(|c| {
                    let dot = (0..M).fold(S::zero(), |acc, k| acc + j[k][r] * j[k][c]);
                    if r == c { dot + damping } else { dot }
                })
            });
            Factors::Tall(Cholesky::factor(&jtj).ok_or(ControlError::NearSingular)?)
        };
        Ok(TaskSolver {
            jacobian: j,
            factors,
        })
    }
}

fn column<S: Float>(r: &[[S; 3]; 3], c: usize) -> [S; 3] {
    [r[0][c], r[1][c], r[2][c]]
}

fn cross<S: Float>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The rotation from `target` to `actual` as an error vector in base axes
/// (module documentation).
///
/// # Errors
/// [`ControlError::OrientationOutOfRange`] for the [4.7] form beyond 90°.
pub fn orientation_error<S: Float>(
    actual: &[[S; 3]; 3],
    target: &[[S; 3]; 3],
    form: OrientationError,
) -> Result<[S; 3], ControlError> {
    let half = S::from_f64(0.5);
    let mut sin_axis = [S::zero(); 3];
    let mut trace = S::zero();
    for c in 0..3 {
        let (a, t) = (column(actual, c), column(target, c));
        let term = cross(&t, &a);
        for k in 0..3 {
            sin_axis[k] += half * term[k];
            trace += a[k] * t[k];
        }
    }
    // trace(R Rᵥᵀ) = 1 + 2 cos θ.
    let cos = (trace - S::one()) * half;
    match form {
        OrientationError::CrossProduct if cos > S::zero() => Ok(sin_axis),
        OrientationError::CrossProduct => Err(ControlError::OrientationOutOfRange),
        OrientationError::AxisAngle => Ok(axis_angle(actual, target, sin_axis, cos)),
    }
}

/// `θ · axis` from `sin θ · axis` and `cos θ`; near 180° the axis comes
/// from `(R Rᵥᵀ + 1)/2 ≈ a aᵀ`, signed to agree with `sin θ · axis`.
fn axis_angle<S: Float>(
    actual: &[[S; 3]; 3],
    target: &[[S; 3]; 3],
    sin_axis: [S; 3],
    cos: S,
) -> [S; 3] {
    let sin =
        (sin_axis[0] * sin_axis[0] + sin_axis[1] * sin_axis[1] + sin_axis[2] * sin_axis[2]).sqrt();
    let angle = sin.atan2(cos);
    if sin > S::from_f64(1e-3) || cos > S::zero() {
        // θ / sin θ is smooth here (→ 1 as θ → 0).
        let scale = if sin > S::zero() {
            angle / sin
        } else {
            S::one()
        };
        return sin_axis.map(|x| x * scale);
    }
    // R Rᵥᵀ entry (i, j) = Σ_c actual[i][c] target[j][c].
    let relative: [[S; 3]; 3] = core::array::from_fn(|i| {
        core::array::from_fn(|j| (0..3).fold(S::zero(), |acc, c| acc + actual[i][c] * target[j][c]))
    });
    let k = (0..3).fold(0, |best, i| {
        if relative[i][i] > relative[best][best] {
            i
        } else {
            best
        }
    });
    let mut axis: [S; 3] = core::array::from_fn(|i| {
        let symmetric = (relative[i][k] + relative[k][i]) * S::from_f64(0.5);
        if i == k {
            symmetric + S::one()
        } else {
            symmetric
        }
    });
    let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let dot = axis[0] * sin_axis[0] + axis[1] * sin_axis[1] + axis[2] * sin_axis[2];
    let sign = if dot < S::zero() { -S::one() } else { S::one() };
    for a in axis.iter_mut() {
        *a = *a * sign * angle / norm;
    }
    axis
}

/// The desired twist `[v; ω]` between two poses one sample apart, by
/// finite difference [4.10]: `v = (p₁ − p₀)/dt`, `ω = log(R₁ R₀ᵀ)/dt` (the
/// axis-angle form, exact for a constant angular velocity over the
/// sample).
///
/// # Errors
/// [`ControlError::BadSampleTime`] for `dt ≤ 0` or not finite.
pub fn twist_by_difference<S: Float>(
    previous: &Pose<S>,
    current: &Pose<S>,
    dt: S,
) -> Result<[S; 6], ControlError> {
    if !(dt.is_finite() && dt > S::zero()) {
        return Err(ControlError::BadSampleTime);
    }
    let w = orientation_error(
        &current.rotation,
        &previous.rotation,
        OrientationError::AxisAngle,
    )?;
    Ok(core::array::from_fn(|k| {
        if k < 3 {
            (current.position[k] - previous.position[k]) / dt
        } else {
            w[k - 3] / dt
        }
    }))
}

/// A task Jacobian factored by [`TaskSpace::factor`]: `J⁻¹ b` for any
/// number of right-hand sides at the cost of the substitutions.
#[derive(Clone, Copy, Debug)]
pub struct TaskSolver<'j, S, const N: usize, const M: usize> {
    /// Borrowed, not copied: the step that factors `J` holds it anyway.
    jacobian: &'j [[S; N]; M],
    factors: Factors<S, N, M>,
}

#[derive(Clone, Copy, Debug)]
enum Factors<S, const N: usize, const M: usize> {
    /// `M = N`: `P J = L U`.
    Square(Lu<S, M>),
    /// `M < N`: Cholesky of `J Jᵀ + λ² 1`.
    Wide(Cholesky<S, M>),
    /// `M > N`: Cholesky of `JᵀJ + λ² 1`.
    Tall(Cholesky<S, N>),
}

impl<S: Float, const N: usize, const M: usize> TaskSolver<'_, S, N, M> {
    /// The reference joint velocity `q̇_ref = J⁻¹ ẋ_ref` for
    /// `ẋ_ref = J q̇ − s`, given `joint_s = J⁻¹ s`: for a square `J`
    /// that is `q̇ − J⁻¹ s`, one solve fewer per step; the damped least
    /// squares of a non-square `J` is not an inverse of `J`, so there it
    /// is solved.
    ///
    /// # Errors
    /// [`ControlError::NearSingular`] when the solution is not finite.
    pub fn reference_velocity(
        &self,
        qd: &[S; N],
        xd_ref: &[S; M],
        joint_s: &[S; N],
    ) -> Result<[S; N], ControlError> {
        match self.factors {
            Factors::Square(_) => Ok(core::array::from_fn(|i| qd[i] - joint_s[i])),
            Factors::Wide(_) | Factors::Tall(_) => self.solve(xd_ref),
        }
    }

    /// `J⁻¹ b` (module documentation).
    ///
    /// # Errors
    /// [`ControlError::NearSingular`] when the solution is not finite.
    pub fn solve(&self, b: &[S; M]) -> Result<[S; N], ControlError> {
        let x = match &self.factors {
            Factors::Square(lu) => {
                let x = lu.solve(b).ok_or(ControlError::NearSingular)?;
                core::array::from_fn(|c| x.get(c).copied().unwrap_or(S::zero()))
            }
            Factors::Wide(cholesky) => mat_t_vec(self.jacobian, &cholesky.solve(b)),
            Factors::Tall(cholesky) => cholesky.solve(&mat_t_vec(self.jacobian, b)),
        };
        if all_finite(&x) {
            Ok(x)
        } else {
            Err(ControlError::NearSingular)
        }
    }
}

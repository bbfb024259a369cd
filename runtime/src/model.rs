//! The interface generated models implement: DOF `N` and parameter count
//! `P` as const generics, so controllers size their state at compile time.
//!
//! A control step that calls several generated functions at one `q`
//! evaluates the joint trigonometry once ([`RobotModel::joint_trig`]) and
//! passes it to the `_with_trig` methods; their defaults ignore it and call
//! the plain methods, so a model without generated `_with_trig` functions
//! implements only those.

use crate::scalar::Float;

/// `sin q_i` and `cos q_i` of every coordinate at one `q`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointTrig<S, const N: usize> {
    /// `sin q_i`.
    pub sin: [S; N],
    /// `cos q_i`.
    pub cos: [S; N],
}

/// A generated dynamics module seen by the controllers.
pub trait RobotModel<const N: usize, const P: usize> {
    /// The scalar type of the generated module (`f32` or `f64`).
    type Scalar: Float;
    /// `Y(q, q̇, q̈)`, every entry written.
    fn regressor(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qdd: &[Self::Scalar; N],
        y: &mut [[Self::Scalar; P]; N],
    );
    /// `Y(q, q̇, q̈)ᵀ s` in O(n), without forming `Y`.
    fn regressor_transpose_times(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qdd: &[Self::Scalar; N],
        s: &[Self::Scalar; N],
        out: &mut [Self::Scalar; P],
    );
    /// The Slotine–Li regressor `Y(q, q̇, q̇_r, q̈_r)` (`Ḣ − 2C` skew).
    fn slotine_li_regressor(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qd_ref: &[Self::Scalar; N],
        qdd_ref: &[Self::Scalar; N],
        y: &mut [[Self::Scalar; P]; N],
    );
    /// `τ = Y_SL(q, q̇, q̇_r, q̈_r) θ` and `Y_SLᵀ s` in one evaluation (the
    /// generated fused kernel; by default from [`RobotModel::slotine_li_regressor`]).
    #[allow(clippy::too_many_arguments)]
    fn slotine_li_torque_and_transpose_times(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qd_ref: &[Self::Scalar; N],
        qdd_ref: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        s: &[Self::Scalar; N],
        tau: &mut [Self::Scalar; N],
        out: &mut [Self::Scalar; P],
    ) {
        let mut y = [[Self::Scalar::zero(); P]; N];
        Self::slotine_li_regressor(q, qd, qd_ref, qdd_ref, &mut y);
        *out = [Self::Scalar::zero(); P];
        for i in 0..N {
            tau[i] = Self::Scalar::zero();
            for p in 0..P {
                tau[i] += y[i][p] * theta[p];
                out[p] += y[i][p] * s[i];
            }
        }
    }
    /// `τ = Y(q, q̇, q̈) θ`.
    fn inverse_dynamics(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qdd: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        tau: &mut [Self::Scalar; N],
    );
    /// `τ = Y(q, q̇, q̈) θ` and `Y(q, q̇, q̈)ᵀ s` in one pass over the shared
    /// kinematics (the generated fused kernel; by default the two calls).
    fn inverse_dynamics_and_transpose_times(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qdd: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        s: &[Self::Scalar; N],
        tau: &mut [Self::Scalar; N],
        out: &mut [Self::Scalar; P],
    ) {
        Self::inverse_dynamics(q, qd, qdd, theta, tau);
        Self::regressor_transpose_times(q, qd, qdd, s, out);
    }
    /// `g(q) = Y(q, 0, 0) θ`.
    fn gravity(q: &[Self::Scalar; N], theta: &[Self::Scalar; P], g: &mut [Self::Scalar; N]);
    /// The model's nominal parameters.
    fn theta_nominal() -> [Self::Scalar; P];

    /// The joint trigonometry at `q` for the `_with_trig` methods.
    fn joint_trig(q: &[Self::Scalar; N]) -> JointTrig<Self::Scalar, N> {
        let pairs: [(Self::Scalar, Self::Scalar); N] = core::array::from_fn(|i| q[i].sin_cos());
        JointTrig {
            sin: core::array::from_fn(|i| pairs[i].0),
            cos: core::array::from_fn(|i| pairs[i].1),
        }
    }
    /// [`RobotModel::inverse_dynamics`] with `trig` = `joint_trig(q)`.
    fn inverse_dynamics_with_trig(
        trig: &JointTrig<Self::Scalar, N>,
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qdd: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        tau: &mut [Self::Scalar; N],
    ) {
        let _ = trig;
        Self::inverse_dynamics(q, qd, qdd, theta, tau);
    }
    /// [`RobotModel::gravity`] with `trig` = `joint_trig(q)`.
    fn gravity_with_trig(
        trig: &JointTrig<Self::Scalar, N>,
        q: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        g: &mut [Self::Scalar; N],
    ) {
        let _ = trig;
        Self::gravity(q, theta, g);
    }
    /// [`RobotModel::regressor_transpose_times`] with `trig` = `joint_trig(q)`.
    fn regressor_transpose_times_with_trig(
        trig: &JointTrig<Self::Scalar, N>,
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qdd: &[Self::Scalar; N],
        s: &[Self::Scalar; N],
        out: &mut [Self::Scalar; P],
    ) {
        let _ = trig;
        Self::regressor_transpose_times(q, qd, qdd, s, out);
    }
    /// [`RobotModel::slotine_li_torque_and_transpose_times`] with `trig` =
    /// `joint_trig(q)`.
    #[allow(clippy::too_many_arguments)]
    fn slotine_li_torque_and_transpose_times_with_trig(
        trig: &JointTrig<Self::Scalar, N>,
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        qd_ref: &[Self::Scalar; N],
        qdd_ref: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        s: &[Self::Scalar; N],
        tau: &mut [Self::Scalar; N],
        out: &mut [Self::Scalar; P],
    ) {
        let _ = trig;
        Self::slotine_li_torque_and_transpose_times(q, qd, qd_ref, qdd_ref, theta, s, tau, out);
    }

    /// `H(q)`: generated modules have it generated; by default from
    /// `N + 1` inverse-dynamics calls sharing one evaluation of the joint
    /// trigonometry, column `j` being `τ(q, 0, e_j) − g(q)`.
    fn mass_matrix(
        q: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        h: &mut [[Self::Scalar; N]; N],
    ) {
        Self::mass_matrix_with_trig(&Self::joint_trig(q), q, theta, h);
    }
    /// [`RobotModel::mass_matrix`] with `trig` = `joint_trig(q)`.
    fn mass_matrix_with_trig(
        trig: &JointTrig<Self::Scalar, N>,
        q: &[Self::Scalar; N],
        theta: &[Self::Scalar; P],
        h: &mut [[Self::Scalar; N]; N],
    ) {
        let zero = [Self::Scalar::zero(); N];
        let mut g = [Self::Scalar::zero(); N];
        Self::gravity_with_trig(trig, q, theta, &mut g);
        let mut column = [Self::Scalar::zero(); N];
        for j in 0..N {
            let mut e = zero;
            e[j] = Self::Scalar::one();
            Self::inverse_dynamics_with_trig(trig, q, &zero, &e, theta, &mut column);
            for i in 0..N {
                h[i][j] = column[i] - g[i];
            }
        }
    }
}

/// Implements [`RobotModel`] for a unit struct over a generated module:
/// `impl_robot_model!(Puma, dynreg::puma560);`
#[macro_export]
macro_rules! impl_robot_model {
    ($name:ident, $($module:ident)::+) => {
        /// Generated dynamics as a [`RobotModel`]($crate::RobotModel).
        #[derive(Clone, Copy, Debug, Default)]
        pub struct $name;
        impl $crate::RobotModel<{ $($module)::+::DOF }, { $($module)::+::NUM_PARAMS }> for $name {
            type Scalar = $($module)::+::Scalar;
            fn regressor(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qdd: &[Self::Scalar; $($module)::+::DOF],
                y: &mut [[Self::Scalar; $($module)::+::NUM_PARAMS]; $($module)::+::DOF],
            ) {
                $($module)::+::regressor(q, qd, qdd, y)
            }
            fn regressor_transpose_times(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qdd: &[Self::Scalar; $($module)::+::DOF],
                s: &[Self::Scalar; $($module)::+::DOF],
                out: &mut [Self::Scalar; $($module)::+::NUM_PARAMS],
            ) {
                $($module)::+::regressor_transpose_times(q, qd, qdd, s, out)
            }
            fn slotine_li_regressor(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qd_ref: &[Self::Scalar; $($module)::+::DOF],
                qdd_ref: &[Self::Scalar; $($module)::+::DOF],
                y: &mut [[Self::Scalar; $($module)::+::NUM_PARAMS]; $($module)::+::DOF],
            ) {
                $($module)::+::slotine_li_regressor(q, qd, qd_ref, qdd_ref, y)
            }
            fn slotine_li_torque_and_transpose_times(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qd_ref: &[Self::Scalar; $($module)::+::DOF],
                qdd_ref: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                s: &[Self::Scalar; $($module)::+::DOF],
                tau: &mut [Self::Scalar; $($module)::+::DOF],
                out: &mut [Self::Scalar; $($module)::+::NUM_PARAMS],
            ) {
                $($module)::+::slotine_li_torque_and_transpose_times(q, qd, qd_ref, qdd_ref, theta, s, tau, out)
            }
            fn inverse_dynamics(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qdd: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                tau: &mut [Self::Scalar; $($module)::+::DOF],
            ) {
                $($module)::+::inverse_dynamics(q, qd, qdd, theta, tau)
            }
            fn inverse_dynamics_and_transpose_times(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qdd: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                s: &[Self::Scalar; $($module)::+::DOF],
                tau: &mut [Self::Scalar; $($module)::+::DOF],
                out: &mut [Self::Scalar; $($module)::+::NUM_PARAMS],
            ) {
                $($module)::+::inverse_dynamics_and_transpose_times(q, qd, qdd, theta, s, tau, out)
            }
            fn gravity(
                q: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                g: &mut [Self::Scalar; $($module)::+::DOF],
            ) {
                $($module)::+::gravity(q, theta, g)
            }
            fn theta_nominal() -> [Self::Scalar; $($module)::+::NUM_PARAMS] {
                $($module)::+::THETA_NOMINAL
            }
            fn mass_matrix(
                q: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                h: &mut [[Self::Scalar; $($module)::+::DOF]; $($module)::+::DOF],
            ) {
                $($module)::+::mass_matrix(q, theta, h)
            }
            fn mass_matrix_with_trig(
                trig: &$crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }>,
                q: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                h: &mut [[Self::Scalar; $($module)::+::DOF]; $($module)::+::DOF],
            ) {
                $($module)::+::mass_matrix_with_trig(&trig.sin, &trig.cos, q, theta, h)
            }
            fn joint_trig(
                q: &[Self::Scalar; $($module)::+::DOF],
            ) -> $crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }> {
                let mut trig = $crate::model::JointTrig {
                    sin: [0.0; $($module)::+::DOF],
                    cos: [0.0; $($module)::+::DOF],
                };
                $($module)::+::joint_trig(q, &mut trig.sin, &mut trig.cos);
                trig
            }
            fn inverse_dynamics_with_trig(
                trig: &$crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }>,
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qdd: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                tau: &mut [Self::Scalar; $($module)::+::DOF],
            ) {
                $($module)::+::inverse_dynamics_with_trig(&trig.sin, &trig.cos, q, qd, qdd, theta, tau)
            }
            fn gravity_with_trig(
                trig: &$crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }>,
                q: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                g: &mut [Self::Scalar; $($module)::+::DOF],
            ) {
                $($module)::+::gravity_with_trig(&trig.sin, &trig.cos, q, theta, g)
            }
            fn regressor_transpose_times_with_trig(
                trig: &$crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }>,
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qdd: &[Self::Scalar; $($module)::+::DOF],
                s: &[Self::Scalar; $($module)::+::DOF],
                out: &mut [Self::Scalar; $($module)::+::NUM_PARAMS],
            ) {
                $($module)::+::regressor_transpose_times_with_trig(&trig.sin, &trig.cos, q, qd, qdd, s, out)
            }
            fn slotine_li_torque_and_transpose_times_with_trig(
                trig: &$crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }>,
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                qd_ref: &[Self::Scalar; $($module)::+::DOF],
                qdd_ref: &[Self::Scalar; $($module)::+::DOF],
                theta: &[Self::Scalar; $($module)::+::NUM_PARAMS],
                s: &[Self::Scalar; $($module)::+::DOF],
                tau: &mut [Self::Scalar; $($module)::+::DOF],
                out: &mut [Self::Scalar; $($module)::+::NUM_PARAMS],
            ) {
                $($module)::+::slotine_li_torque_and_transpose_times_with_trig(
                    &trig.sin, &trig.cos, q, qd, qd_ref, qdd_ref, theta, s, tau, out,
                )
            }
        }
    };
}

/// The task-space functions of a generated module with a tool frame
/// (`tool_*`): what the impedance controllers of Chapter 3 need.
pub trait ToolModel<const N: usize, const P: usize>: RobotModel<N, P> {
    /// Tool origin `p` and rotation `r` (base frame).
    fn tool_pose(q: &[Self::Scalar; N], p: &mut [Self::Scalar; 3], r: &mut [[Self::Scalar; 3]; 3]);
    /// Geometric Jacobian, rows `[v; ω]` in base axes.
    fn tool_jacobian(q: &[Self::Scalar; N], j: &mut [[Self::Scalar; N]; 6]);
    /// `J̇(q, q̇)` (same layout as the Jacobian).
    fn tool_jacobian_derivative(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        jd: &mut [[Self::Scalar; N]; 6],
    );
    /// `J̇ q̇`: classical acceleration of the tool origin at `q̈ = 0`.
    fn tool_bias_acceleration(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        a: &mut [Self::Scalar; 6],
    );
    /// `Jᵀ w` for a tool wrench `w = [f; n]` (base axes).
    fn tool_jacobian_transpose_times(
        q: &[Self::Scalar; N],
        w: &[Self::Scalar; 6],
        tau: &mut [Self::Scalar; N],
    );
    /// Pose, `J` and `J̇` together; generated modules share one evaluation
    /// of the kinematics and trigonometry (`tool_kinematics`), the default
    /// calls the three functions.
    fn tool_kinematics(
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        pose: (&mut [Self::Scalar; 3], &mut [[Self::Scalar; 3]; 3]),
        j: &mut [[Self::Scalar; N]; 6],
        jd: &mut [[Self::Scalar; N]; 6],
    ) {
        Self::tool_pose(q, pose.0, pose.1);
        Self::tool_jacobian(q, j);
        Self::tool_jacobian_derivative(q, qd, jd);
    }
    /// [`ToolModel::tool_kinematics`] with `trig` = `joint_trig(q)`.
    fn tool_kinematics_with_trig(
        trig: &JointTrig<Self::Scalar, N>,
        q: &[Self::Scalar; N],
        qd: &[Self::Scalar; N],
        pose: (&mut [Self::Scalar; 3], &mut [[Self::Scalar; 3]; 3]),
        j: &mut [[Self::Scalar; N]; 6],
        jd: &mut [[Self::Scalar; N]; 6],
    ) {
        let _ = trig;
        Self::tool_kinematics(q, qd, pose, j, jd);
    }
}

/// Implements [`ToolModel`] for a struct that [`impl_robot_model!`] made:
/// `impl_tool_model!(Puma, dynreg::puma560);`
#[macro_export]
macro_rules! impl_tool_model {
    ($name:ident, $($module:ident)::+) => {
        impl $crate::model::ToolModel<{ $($module)::+::DOF }, { $($module)::+::NUM_PARAMS }> for $name {
            fn tool_pose(
                q: &[Self::Scalar; $($module)::+::DOF],
                p: &mut [Self::Scalar; 3],
                r: &mut [[Self::Scalar; 3]; 3],
            ) {
                $($module)::+::tool_pose(q, p, r)
            }
            fn tool_jacobian(
                q: &[Self::Scalar; $($module)::+::DOF],
                j: &mut [[Self::Scalar; $($module)::+::DOF]; 6],
            ) {
                $($module)::+::tool_jacobian(q, j)
            }
            fn tool_jacobian_derivative(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                jd: &mut [[Self::Scalar; $($module)::+::DOF]; 6],
            ) {
                $($module)::+::tool_jacobian_derivative(q, qd, jd)
            }
            fn tool_bias_acceleration(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                a: &mut [Self::Scalar; 6],
            ) {
                $($module)::+::tool_bias_acceleration(q, qd, a)
            }
            fn tool_jacobian_transpose_times(
                q: &[Self::Scalar; $($module)::+::DOF],
                w: &[Self::Scalar; 6],
                tau: &mut [Self::Scalar; $($module)::+::DOF],
            ) {
                $($module)::+::tool_jacobian_transpose_times(q, w, tau)
            }
            fn tool_kinematics(
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                pose: (&mut [Self::Scalar; 3], &mut [[Self::Scalar; 3]; 3]),
                j: &mut [[Self::Scalar; $($module)::+::DOF]; 6],
                jd: &mut [[Self::Scalar; $($module)::+::DOF]; 6],
            ) {
                $($module)::+::tool_kinematics(q, qd, pose.0, pose.1, j, jd)
            }
            fn tool_kinematics_with_trig(
                trig: &$crate::model::JointTrig<Self::Scalar, { $($module)::+::DOF }>,
                q: &[Self::Scalar; $($module)::+::DOF],
                qd: &[Self::Scalar; $($module)::+::DOF],
                pose: (&mut [Self::Scalar; 3], &mut [[Self::Scalar; 3]; 3]),
                j: &mut [[Self::Scalar; $($module)::+::DOF]; 6],
                jd: &mut [[Self::Scalar; $($module)::+::DOF]; 6],
            ) {
                $($module)::+::tool_kinematics_with_trig(&trig.sin, &trig.cos, q, qd, pose.0, pose.1, j, jd)
            }
        }
    };
}

//! Two-level coordination of K arms carrying one object, thesis §4.4.1
//! [4.41]–[4.44], and the two schemes it is compared with (§1.3.1, §1.3.2).
//!
//! **Object level** [4.41]: computed torque on the object at its mass
//! centre, `f_o = M_o(ẍ_od + K_ov ė_o + K_op e_o) + B_o ẋ_o + M_o g_o`, with
//! `e_o = x_od − x_o` ([4.7], desired minus actual) and `M_o g_o = −M_o g`
//! for the gravitational acceleration `g`. Closing it gives
//! `ë_o + K_ov ė_o + K_op e_o = 0` [4.43].
//!
//! **Distribution** [4.15], [4.22]: `f_o` is split by `A_k = diag(λ_k)`,
//! `Σ λ_k = e`, with λ from [`crate::load_distribution`]; arm k supplies the
//! object-centre wrench `A_k f_o` through `τ_k = p_k + J_okᵀ A_k f_o`, where
//! `J_ok` maps its joints to the object's twist ([`object_jacobian`]).
//!
//! **Task level** [4.42]: each arm tracks its gripper trajectory `x_dk`
//! (the object's desired trajectory carried through the rigid grasp,
//! [`attached_sample`]) by computed torque on its generated dynamics,
//! `p_k = H_k q̈_rk + C_k q̇_k + g_k`, `q̈_rk = J_k⁻¹(ẍ_dk + K_vk ė_k + K_pk e_k − J̇_k q̇_k)`,
//! which is `Jᵀ[H_x(ẍ_d + K_v ė + K_p e) + C_x ẋ + g_x]` for a square `J`, so
//! `ë_k + K_vk ė_k + K_pk e_k = 0` [4.44] when the grasp delivers `A_k f_o`.
//!
//! **Internal forces** (remark 3): object-centre wrenches `f_k^int` with
//! `Σ_k f_k^int = 0` added to the arms' shares; they squeeze or twist the
//! object without moving it. [`squeeze`] builds the pair that pushes two
//! grasps together along the line between them.
//!
//! **Grasp compliance** (beyond the thesis, which assumes rigid grasps): a
//! grasp of compliance `C` (m/N, rad/(N·m) per axis, at the gripper) only
//! transmits the wrench `w` when the gripper is displaced by `C w` from the
//! grasp point, so the gripper reference is displaced by the previous
//! sample's share (`C = 0`: rigid, the thesis's case).
//!
//! **Schemes** compared in §4.4.2: [`Scheme::Object`] (the above);
//! [`Scheme::Parallel`] (Zheng and Luh: every arm tracks its own grasp
//! trajectory with the nominal load `M_o(ẍ_od − g) + B_o ẋ_od` as feed
//! forward, no object feedback); [`Scheme::MasterSlave`] (the master tracks
//! its grasp trajectory, every other arm the trajectory the master's
//! *actual* gripper motion implies through the grasp geometry, with the
//! master's commanded acceleration; the same nominal feed forward).

use crate::load_distribution::{DistributionError, Problem, Settings, Solution};
use crate::model::ToolModel;
use crate::scalar::Float;
use crate::task_space::{Pose, TaskSample, TaskSpace};
use crate::{ControlError, all_finite};

/// Why a coordination step produced no torques.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoordinationError {
    /// A controller failed (non-finite input, singular Jacobian, …).
    Control(ControlError),
    /// The distribution problem was refused.
    Distribution(DistributionError),
    /// The internal forces do not sum to zero (relative to their size).
    UnbalancedInternalForces,
    /// The master index is not an arm.
    BadMaster,
}

impl From<ControlError> for CoordinationError {
    fn from(e: ControlError) -> Self {
        CoordinationError::Control(e)
    }
}

impl From<DistributionError> for CoordinationError {
    fn from(e: DistributionError) -> Self {
        CoordinationError::Distribution(e)
    }
}

/// The object at its mass centre in the task rows [4.12]:
/// `M_o ẍ_o + B_o ẋ_o − M_o g = f`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidObject<S, const M: usize> {
    /// `M_o` (kg, kg·m²).
    pub mass: [[S; M]; M],
    /// `B_o` (velocity-proportional terms).
    pub damping: [[S; M]; M],
    /// Gravitational acceleration `g` in the task rows (m/s², rad/s²).
    pub gravity: [S; M],
}

/// PD gains per task row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<S, const M: usize> {
    /// Position gains `K_p` (1/s²).
    pub kp: [S; M],
    /// Velocity gains `K_v` (1/s).
    pub kv: [S; M],
}

/// The object-level controller [4.41].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectController<S, const M: usize> {
    /// The object's task rows (e.g. `[0, 1, 5]` in the vertical plane).
    pub task: TaskSpace<S, M>,
    /// The object model.
    pub object: RigidObject<S, M>,
    /// `K_op`, `K_ov`.
    pub gains: Gains<S, M>,
}

impl<S: Float, const M: usize> ObjectController<S, M> {
    /// `f_o` [4.41] from the desired sample and the measured pose and twist
    /// (task rows).
    ///
    /// # Errors
    /// Non-finite inputs or output, the orientation error's range.
    pub fn wrench(
        &self,
        desired: &TaskSample<S>,
        pose: &Pose<S>,
        velocity: &[S; M],
    ) -> Result<[S; M], ControlError> {
        check_sample(desired)?;
        check_pose(pose)?;
        if !all_finite(velocity) {
            return Err(ControlError::NonFiniteInput);
        }
        let e = self.task.pose_error(&desired.pose, pose)?;
        let vd = self.task.select(&desired.velocity);
        let ad = self.task.select(&desired.acceleration);
        let g = &self.gains;
        let command: [S; M] = core::array::from_fn(|r| {
            ad[r] + g.kv[r] * (vd[r] - velocity[r]) + g.kp[r] * e[r] - self.object.gravity[r]
        });
        self.dynamics(&command, velocity)
    }

    /// The nominal load of the desired motion, `M_o(ẍ_od − g) + B_o ẋ_od`
    /// (the feed forward of the baseline schemes).
    ///
    /// # Errors
    /// Non-finite inputs or output.
    pub fn feedforward(&self, desired: &TaskSample<S>) -> Result<[S; M], ControlError> {
        check_sample(desired)?;
        let vd = self.task.select(&desired.velocity);
        let ad = self.task.select(&desired.acceleration);
        let command: [S; M] = core::array::from_fn(|r| ad[r] - self.object.gravity[r]);
        self.dynamics(&command, &vd)
    }

    /// `M_o a + B_o v`, checked.
    fn dynamics(&self, a: &[S; M], v: &[S; M]) -> Result<[S; M], ControlError> {
        let o = &self.object;
        let f: [S; M] = core::array::from_fn(|r| {
            (0..M).fold(S::zero(), |acc, c| {
                acc + o.mass[r][c] * a[c] + o.damping[r][c] * v[c]
            })
        });
        if all_finite(&f) {
            Ok(f)
        } else {
            Err(ControlError::NonFiniteOutput)
        }
    }
}

/// The sample of a frame rigidly attached to the moving object: `grasp` is
/// the frame's pose in the object frame. `p = p_o + ρ`, `ρ = R_o r`,
/// `R = R_o R_g`, `v = v_o + ω × ρ`, `a = a_o + α × ρ + ω × (ω × ρ)`, same
/// `ω` and `α`.
pub fn attached_sample<S: Float>(object: &TaskSample<S>, grasp: &Pose<S>) -> TaskSample<S> {
    let ro = &object.pose.rotation;
    let rho = rotate(ro, &grasp.position);
    let [v, w] = split(&object.velocity);
    let [a, alpha] = split(&object.acceleration);
    let w_rho = cross(&w, &rho);
    let linear_v = add(&v, &w_rho);
    let linear_a = add(&add(&a, &cross(&alpha, &rho)), &cross(&w, &w_rho));
    TaskSample {
        pose: Pose {
            position: add(&object.pose.position, &rho),
            rotation: matmul(ro, &grasp.rotation),
        },
        velocity: join(&linear_v, &w),
        acceleration: join(&linear_a, &alpha),
    }
}

/// `J_o = [[1, −[ρ]×], [0, 1]] J`: the arm's joints to the twist of the
/// point `ρ` away from its gripper (`ρ = p_o − p_gripper`, base axes).
pub fn object_jacobian<S: Float, const N: usize>(
    jacobian: &[[S; N]; 6],
    rho: &[S; 3],
) -> [[S; N]; 6] {
    let mut out = *jacobian;
    for c in 0..N {
        let w = [jacobian[3][c], jacobian[4][c], jacobian[5][c]];
        let shift = cross(&w, rho);
        for r in 0..3 {
            out[r][c] += shift[r];
        }
    }
    out
}

/// The object-centre wrench `w = [f; n]` as a wrench at the gripper,
/// `[f; n + ρ × f]` (the transpose of [`object_jacobian`]'s shift).
pub fn wrench_at_gripper<S: Float>(w: &[S; 6], rho: &[S; 3]) -> [S; 6] {
    let [f, n] = split(w);
    join(&f, &add(&n, &cross(rho, &f)))
}

/// The internal-force pair that pushes grasps at `p1` and `p2` (base
/// frame) towards each other with force `t` (N; negative pulls), as
/// object-centre wrenches about `centre` (their sum is zero).
pub fn squeeze<S: Float>(p1: &[S; 3], p2: &[S; 3], centre: &[S; 3], t: S) -> [[S; 6]; 2] {
    let d = sub(p2, p1);
    let length = dot(&d, &d).sqrt();
    // Coincident grasps (or NaN): no line to push along.
    if length.partial_cmp(&S::zero()) != Some(core::cmp::Ordering::Greater) {
        return [[S::zero(); 6]; 2];
    }
    let f1: [S; 3] = core::array::from_fn(|i| t * d[i] / length);
    let f2: [S; 3] = core::array::from_fn(|i| -f1[i]);
    let n1 = cross(&sub(p1, centre), &f1);
    let n2 = cross(&sub(p2, centre), &f2);
    [join(&f1, &n1), join(&f2, &n2)]
}

/// One arm's task-level controller [4.42].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskLevel<S, const M: usize> {
    /// The gripper's task rows (world axes).
    pub task: TaskSpace<S, M>,
    /// `K_pk`, `K_vk`.
    pub gains: Gains<S, M>,
    /// The arm's base frame in the world (the generated model's frame).
    pub base: Pose<S>,
}

/// What an arm's task level computes before the distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmReference<S, const N: usize, const M: usize> {
    /// The gripper pose (world).
    pub pose: Pose<S>,
    /// The full 6-row gripper Jacobian (world axes).
    pub jacobian: [[S; N]; 6],
    /// The gripper twist (task rows).
    pub velocity: [S; M],
    /// The commanded task acceleration `ẍ_d + K_v ė + K_p e` (task rows).
    pub acceleration: [S; M],
    /// `p_k`: the arm's own computed-torque term.
    pub torque: [S; N],
}

impl<S: Float, const M: usize> TaskLevel<S, M> {
    /// `p_k` and the gripper's state for the desired gripper sample.
    ///
    /// # Errors
    /// Non-finite input, a singular Jacobian, the orientation error's range.
    pub fn reference<const N: usize, const P: usize, R: ToolModel<N, P, Scalar = S>>(
        &self,
        q: &[S; N],
        qd: &[S; N],
        theta: &[S; P],
        desired: &TaskSample<S>,
    ) -> Result<ArmReference<S, N, M>, ControlError> {
        check_sample(desired)?;
        if !(all_finite(q) && all_finite(qd) && all_finite(theta)) {
            return Err(ControlError::NonFiniteInput);
        }
        let (pose, jacobian, bias) = self.in_world::<N, P, R>(q, qd);
        let rows = self.task.select_rows(&jacobian);
        let velocity: [S; M] =
            core::array::from_fn(|r| (0..N).fold(S::zero(), |acc, c| acc + rows[r][c] * qd[c]));
        let e = self.task.pose_error(&desired.pose, &pose)?;
        let vd = self.task.select(&desired.velocity);
        let ad = self.task.select(&desired.acceleration);
        let g = &self.gains;
        let acceleration: [S; M] =
            core::array::from_fn(|r| ad[r] + g.kv[r] * (vd[r] - velocity[r]) + g.kp[r] * e[r]);
        let bias = self.task.select(&bias);
        let b: [S; M] = core::array::from_fn(|r| acceleration[r] - bias[r]);
        let qdd = self.task.solve(&rows, &b)?;
        let mut torque = [S::zero(); N];
        R::inverse_dynamics(q, qd, &qdd, theta, &mut torque);
        if !all_finite(&torque) {
            return Err(ControlError::NonFiniteOutput);
        }
        Ok(ArmReference {
            pose,
            jacobian,
            velocity,
            acceleration,
            torque,
        })
    }

    /// The gripper pose, the 6-row Jacobian and `J̇ q̇` in world axes.
    #[allow(clippy::type_complexity)]
    fn in_world<const N: usize, const P: usize, R: ToolModel<N, P, Scalar = S>>(
        &self,
        q: &[S; N],
        qd: &[S; N],
    ) -> (Pose<S>, [[S; N]; 6], [S; 6]) {
        let mut local = Pose {
            position: [S::zero(); 3],
            rotation: [[S::zero(); 3]; 3],
        };
        R::tool_pose(q, &mut local.position, &mut local.rotation);
        let mut j = [[S::zero(); N]; 6];
        R::tool_jacobian(q, &mut j);
        let mut bias = [S::zero(); 6];
        R::tool_bias_acceleration(q, qd, &mut bias);
        let rb = &self.base.rotation;
        let pose = Pose {
            position: add(&self.base.position, &rotate(rb, &local.position)),
            rotation: matmul(rb, &local.rotation),
        };
        let mut jacobian = [[S::zero(); N]; 6];
        for c in 0..N {
            let [v, w] = split(&core::array::from_fn(|r| j[r][c]));
            let column = join(&rotate(rb, &v), &rotate(rb, &w));
            for r in 0..6 {
                jacobian[r][c] = column[r];
            }
        }
        let [a, alpha] = split(&bias);
        (pose, jacobian, join(&rotate(rb, &a), &rotate(rb, &alpha)))
    }
}

/// The coordination scheme (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// Object-level control, distribution, task-level control (§4.4.1).
    Object,
    /// Every arm on its own grasp trajectory, nominal load, no object feedback.
    Parallel,
    /// Arm `master` on its grasp trajectory, the others following it.
    MasterSlave {
        /// The master's index.
        master: usize,
    },
}

/// How `f_o` is split.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distribution<S> {
    /// Algorithm 4.1, warm started from the previous sample.
    Newton(Settings<S>),
    /// Least squares (p = 1).
    LeastSquares,
    /// `λ_k = e/K`.
    EqualSplit,
}

/// The measured object: pose and twist (task rows) of its mass centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectState<S, const M: usize> {
    /// Pose.
    pub pose: Pose<S>,
    /// Twist (task rows).
    pub velocity: [S; M],
}

/// The result of one coordination step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<S, const K: usize, const N: usize, const M: usize> {
    /// Joint torques per arm.
    pub tau: [[S; N]; K],
    /// The object-level wrench `f_o` (task rows).
    pub object_wrench: [S; M],
    /// The distribution problem of the sample (object-centre Jacobians,
    /// the arms' own torques, bounds, `f_o`).
    pub problem: Problem<S, K, N, M>,
    /// The distribution of `f_o`.
    pub distribution: Solution<S, K, N, M>,
    /// Each gripper's desired sample (after the compliance offset).
    pub gripper_targets: [TaskSample<S>; K],
}

/// K arms of one generated model `R` carrying an object (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordinator<S, const K: usize, const M: usize> {
    /// The object level.
    pub object: ObjectController<S, M>,
    /// The task level of each arm (its rows must be the object's rows).
    pub arms: [TaskLevel<S, M>; K],
    /// Each gripper's pose in the object frame.
    pub grasps: [Pose<S>; K],
    /// Grasp compliance at the gripper `[x, y, z, rx, ry, rz]` (0: rigid).
    pub compliance: [S; 6],
    /// The scheme.
    pub scheme: Scheme,
    /// The distribution.
    pub distribution: Distribution<S>,
    /// Each arm's share of the previous sample, a wrench at its gripper
    /// (for the compliance offset); zero before the first step.
    pub previous_share: [[S; 6]; K],
    /// λ of the previous sample (Newton's warm start).
    pub previous_lambda: Option<[[S; M]; K]>,
}

impl<S: Float, const K: usize, const M: usize> Coordinator<S, K, M> {
    /// One step: torques for every arm (on each arm's parameters `theta[k]`
    /// and bounds), given the object's desired sample, the measured object, the
    /// arms' joint states and the internal forces (object-centre wrenches in
    /// the task rows, summing to zero). The state changes only on success.
    ///
    /// # Errors
    /// [`CoordinationError`].
    #[allow(clippy::too_many_arguments)]
    pub fn step<const N: usize, const P: usize, R: ToolModel<N, P, Scalar = S>>(
        &mut self,
        theta: &[[S; P]; K],
        bounds: &[[S; N]; K],
        desired: &TaskSample<S>,
        object: &ObjectState<S, M>,
        joints: &[([S; N], [S; N]); K],
        internal: &[[S; M]; K],
    ) -> Result<Step<S, K, N, M>, CoordinationError> {
        check_internal(internal)?;
        let f_o = match self.scheme {
            Scheme::Object => self
                .object
                .wrench(desired, &object.pose, &object.velocity)?,
            Scheme::Parallel | Scheme::MasterSlave { .. } => self.object.feedforward(desired)?,
        };
        let (targets, references) = self.references::<N, P, R>(theta, desired, joints)?;
        let (problem, rhos) = self.problem(bounds, f_o, &references);
        let distribution = match self.distribution {
            Distribution::Newton(settings) => {
                problem.newton(&settings, self.previous_lambda.as_ref())?
            }
            Distribution::LeastSquares => problem.least_squares()?,
            Distribution::EqualSplit => problem.equal_split()?,
        };
        let (tau, shares) = self.add_internal(&problem, &distribution, &rhos, internal);
        if !tau.iter().all(|t| all_finite(t)) {
            return Err(ControlError::NonFiniteOutput.into());
        }
        self.previous_share = shares;
        self.previous_lambda = Some(distribution.lambda);
        Ok(Step {
            tau,
            object_wrench: f_o,
            problem,
            distribution,
            gripper_targets: targets,
        })
    }

    /// The load-distribution problem of this sample: each arm's object
    /// Jacobian (task rows) and own torque, with its centre offset `ρ_k`.
    fn problem<const N: usize>(
        &self,
        bounds: &[[S; N]; K],
        f_o: [S; M],
        references: &[ArmReference<S, N, M>; K],
    ) -> (Problem<S, K, N, M>, [[S; 3]; K]) {
        let mut problem = Problem {
            jacobians: [[[S::zero(); N]; M]; K],
            torques: [[S::zero(); N]; K],
            bounds: *bounds,
            load: f_o,
        };
        let mut rhos = [[S::zero(); 3]; K];
        for k in 0..K {
            rhos[k] = self.centre_offset(k, &references[k].pose);
            let j_o = object_jacobian(&references[k].jacobian, &rhos[k]);
            problem.jacobians[k] = self.object.task.select_rows(&j_o);
            problem.torques[k] = references[k].torque;
        }
        (problem, rhos)
    }

    /// The distributed torques plus each arm's internal force `J_oᵀ f_int,k`,
    /// and each arm's share `λ_k f_o + f_int,k` as a wrench at its gripper.
    fn add_internal<const N: usize>(
        &self,
        problem: &Problem<S, K, N, M>,
        distribution: &Solution<S, K, N, M>,
        rhos: &[[S; 3]; K],
        internal: &[[S; M]; K],
    ) -> ([[S; N]; K], [[S; 6]; K]) {
        let mut tau = distribution.tau;
        let mut shares = [[S::zero(); 6]; K];
        for k in 0..K {
            let jo = &problem.jacobians[k];
            for (c, t) in tau[k].iter_mut().enumerate() {
                *t += (0..M).fold(S::zero(), |acc, r| acc + jo[r][c] * internal[k][r]);
            }
            let share: [S; M] = core::array::from_fn(|r| {
                distribution.lambda[k][r] * problem.load[r] + internal[k][r]
            });
            shares[k] = wrench_at_gripper(&self.object.task.expand(&share), &rhos[k]);
        }
        (tau, shares)
    }

    /// Every arm's gripper target and task-level reference, by scheme.
    #[allow(clippy::type_complexity)]
    fn references<const N: usize, const P: usize, R: ToolModel<N, P, Scalar = S>>(
        &self,
        theta: &[[S; P]; K],
        desired: &TaskSample<S>,
        joints: &[([S; N], [S; N]); K],
    ) -> Result<([TaskSample<S>; K], [ArmReference<S, N, M>; K]), CoordinationError> {
        let mut targets = [*desired; K];
        let mut references = [ArmReference {
            pose: desired.pose,
            jacobian: [[S::zero(); N]; 6],
            velocity: [S::zero(); M],
            acceleration: [S::zero(); M],
            torque: [S::zero(); N],
        }; K];
        let master = match self.scheme {
            Scheme::MasterSlave { master } if master < K => Some(master),
            Scheme::MasterSlave { .. } => return Err(CoordinationError::BadMaster),
            _ => None,
        };
        // The master first (indices from bounded loops keep the step
        // panic-free): its grasp-point sample leads the others.
        let mut leader: Option<(TaskSample<S>, Pose<S>)> = None;
        for k in 0..K {
            if Some(k) == master {
                let share = &self.previous_share[k];
                targets[k] =
                    self.displaced(&attached_sample(desired, &self.grasps[k]), share, S::one());
                let (q, qd) = &joints[k];
                let r = self.arms[k].reference::<N, P, R>(q, qd, &theta[k], &targets[k])?;
                let actual = TaskSample {
                    pose: r.pose,
                    velocity: self.arms[k].task.expand(&r.velocity),
                    acceleration: self.arms[k].task.expand(&r.acceleration),
                };
                // Its grasp point: the gripper less its own compliance offset.
                leader = Some((self.displaced(&actual, share, -S::one()), self.grasps[k]));
                references[k] = r;
            }
        }
        for k in 0..K {
            if Some(k) == master {
                continue;
            }
            let target = match &leader {
                Some((sample, grasp)) => attached_sample(sample, &relative(grasp, &self.grasps[k])),
                None => attached_sample(desired, &self.grasps[k]),
            };
            targets[k] = self.displaced(&target, &self.previous_share[k], S::one());
            let (q, qd) = &joints[k];
            references[k] = self.arms[k].reference::<N, P, R>(q, qd, &theta[k], &targets[k])?;
        }
        Ok((targets, references))
    }

    /// `ρ_k = p_o − p_gripper` from the gripper's pose and the rigid grasp.
    fn centre_offset(&self, k: usize, gripper: &Pose<S>) -> [S; 3] {
        let grasp = &self.grasps[k];
        let centre_in_gripper = rotate_transposed(&grasp.rotation, &grasp.position);
        let back = rotate(&gripper.rotation, &centre_in_gripper);
        core::array::from_fn(|i| -back[i])
    }

    /// The target moved by `sign` times the compliance times an arm's
    /// previous share `w` (a wrench at its gripper).
    fn displaced(&self, target: &TaskSample<S>, w: &[S; 6], sign: S) -> TaskSample<S> {
        let c = &self.compliance;
        let mut out = *target;
        for i in 0..3 {
            out.pose.position[i] += sign * c[i] * w[i];
        }
        let turn = [sign * c[3] * w[3], sign * c[4] * w[4], sign * c[5] * w[5]];
        out.pose.rotation = matmul(&cayley(&turn), &target.pose.rotation);
        out
    }
}

/// The pose of grasp `b` in the frame of grasp `a` (both in the object frame).
fn relative<S: Float>(a: &Pose<S>, b: &Pose<S>) -> Pose<S> {
    let d = sub(&b.position, &a.position);
    let rt: [[S; 3]; 3] = core::array::from_fn(|r| core::array::from_fn(|c| a.rotation[c][r]));
    Pose {
        position: rotate(&rt, &d),
        rotation: matmul(&rt, &b.rotation),
    }
}

/// The rotation by about `|φ|` about `φ` without trigonometry (Cayley:
/// angle `2 atan(|φ|/2)`, exact to third order).
fn cayley<S: Float>(phi: &[S; 3]) -> [[S; 3]; 3] {
    let half = S::from_f64(0.5);
    let a = [phi[0] * half, phi[1] * half, phi[2] * half];
    let k = [
        [S::zero(), -a[2], a[1]],
        [a[2], S::zero(), -a[0]],
        [-a[1], a[0], S::zero()],
    ];
    let k2 = matmul(&k, &k);
    let scale = S::from_f64(2.0) / (S::one() + dot(&a, &a));
    core::array::from_fn(|r| {
        core::array::from_fn(|c| {
            let identity = if r == c { S::one() } else { S::zero() };
            identity + scale * (k[r][c] + k2[r][c])
        })
    })
}

fn check_internal<S: Float, const K: usize, const M: usize>(
    internal: &[[S; M]; K],
) -> Result<(), CoordinationError> {
    if !internal.iter().all(|w| all_finite(w)) {
        return Err(ControlError::NonFiniteInput.into());
    }
    let size = internal
        .iter()
        .flatten()
        .fold(S::zero(), |m, x| if x.abs() > m { x.abs() } else { m });
    let tolerance = S::from_f64(1e3) * S::epsilon() * (S::one() + size);
    for r in 0..M {
        let sum = internal.iter().fold(S::zero(), |acc, w| acc + w[r]);
        if sum.abs() > tolerance {
            return Err(CoordinationError::UnbalancedInternalForces);
        }
    }
    Ok(())
}

fn check_pose<S: Float>(pose: &Pose<S>) -> Result<(), ControlError> {
    if all_finite(&pose.position) && pose.rotation.iter().all(|r| all_finite(r)) {
        Ok(())
    } else {
        Err(ControlError::NonFiniteInput)
    }
}

fn check_sample<S: Float>(sample: &TaskSample<S>) -> Result<(), ControlError> {
    check_pose(&sample.pose)?;
    if all_finite(&sample.velocity) && all_finite(&sample.acceleration) {
        Ok(())
    } else {
        Err(ControlError::NonFiniteInput)
    }
}

fn split<S: Float>(v: &[S; 6]) -> [[S; 3]; 2] {
    [[v[0], v[1], v[2]], [v[3], v[4], v[5]]]
}

fn join<S: Float>(a: &[S; 3], b: &[S; 3]) -> [S; 6] {
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

fn add<S: Float>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    core::array::from_fn(|i| a[i] + b[i])
}

fn sub<S: Float>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    core::array::from_fn(|i| a[i] - b[i])
}

fn dot<S: Float>(a: &[S; 3], b: &[S; 3]) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross<S: Float>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn rotate<S: Float>(r: &[[S; 3]; 3], v: &[S; 3]) -> [S; 3] {
    core::array::from_fn(|i| dot(&r[i], v))
}

fn rotate_transposed<S: Float>(r: &[[S; 3]; 3], v: &[S; 3]) -> [S; 3] {
    core::array::from_fn(|i| r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2])
}

fn matmul<S: Float>(a: &[[S; 3]; 3], b: &[[S; 3]; 3]) -> [[S; 3]; 3] {
    core::array::from_fn(|r| {
        core::array::from_fn(|c| a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c])
    })
}

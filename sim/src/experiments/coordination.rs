//! §4.4.2: two 3-DOF vertical planar arms (`models/planar_3dof.toml`, the
//! generated `dynreg::planar_3dof` in the controllers, the generic dynamics
//! in the plant) carry a 10 kg plate from A to B along the upper half of a
//! circle in 1 s, held by spring–damper grasps ([`crate::coordination_plant`]),
//! their third links vertical. Compared: the thesis's two-level scheme
//! (object-level computed torque, Algorithm 4.1, task-level computed
//! torque), the same with the equal split (which isolates the distribution's
//! part), parallel control and master–slave control
//! ([`dynreg_runtime::coordination`]); `trace.csv`, plots and
//! `summary.json`. Every run starts with the plate at
//! rest at A and the springs relaxed, holds A for `settle_s` (the springs
//! take up the load), then moves; figures are over the motion.

use std::collections::BTreeMap;
use std::path::Path;

use dynreg_runtime::RobotModel;
use dynreg_runtime::coordination::{
    Coordinator, Distribution, Gains, ObjectController, ObjectState, RigidObject, Scheme, TaskLevel,
};
use dynreg_runtime::load_distribution::Settings;
use dynreg_runtime::task_space::{Pose, TaskSample, TaskSpace};
use serde::Serialize;
use serde_json::{Value, json};

use super::choices_json;
use super::load_distribution::{Arm, inadmissible_intervals, lp_optimum};
use crate::coordination_plant::{CoordinationPlant, GraspSpring, Mount, Plate, State};
use crate::models::shipped;
use crate::report::plot_xy;
use crate::task_trajectory::{inverse_kinematics, minimum_jerk};

dynreg_runtime::impl_robot_model!(Planar3, dynreg::planar_3dof);
dynreg_runtime::impl_tool_model!(Planar3, dynreg::planar_3dof);

const N: usize = dynreg::planar_3dof::DOF;
const P: usize = dynreg::planar_3dof::NUM_PARAMS;
/// Task rows: x, y and the rotation about z.
const ROWS: [usize; 3] = [0, 1, 5];

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct Coordination {
    /// What the arms are.
    pub arm_model: &'static str,
    /// The two arms (bases, grasps, elbows) of `load-distribution`.
    pub arms: [Arm; 2],
    /// The plate: 10 kg lumped at the grasps (inertia `Σ m_k r_k²`).
    pub plate: Plate,
    /// The grasps: the thesis's stiffness 1000 (N/m), damping and torsion chosen.
    pub spring: GraspSpring,
    /// Centre of the circle (m) and its radius (m).
    pub circle_m: [f64; 3],
    /// Duration of the half circle (s), minimum-jerk timing.
    pub duration_s: f64,
    /// Hold at A before the motion (s).
    pub settle_s: f64,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// RK4 steps per control sample.
    pub substeps: usize,
    /// Object-level gains `K_op` (1/s²), `K_ov` (1/s), per row x, y, φ.
    pub object_gains: ([f64; 3], [f64; 3]),
    /// Task-level gains `K_p`, `K_v` of every arm.
    pub arm_gains: ([f64; 3], [f64; 3]),
    /// Actuator bounds per joint (N·m) for the normalisation.
    pub bounds_nm: [f64; N],
    /// Algorithm 4.1's p and threshold ε (N, N·m).
    pub p: u32,
    /// Threshold ε.
    pub epsilon: f64,
    /// Whether the gripper references include the grasp compliance.
    pub compensate_compliance: bool,
    /// The plate mass the controllers use (kg): a model error common to all schemes.
    pub plate_mass_estimate_kg: f64,
    /// Each arm's parameters in its controller, as a multiple of the true
    /// ones (every link's mass, first moments and inertias): opposite model
    /// errors, so that independently controlled arms disagree.
    pub arm_parameter_scale: [f64; 2],
}

impl Default for Coordination {
    fn default() -> Self {
        let arms = super::load_distribution::LoadDistribution::default().arms;
        Coordination {
            arm_model: "models/planar_3dof.toml (1, 1, 0.5 m; 6, 4, 1.5 kg)",
            arms,
            plate: Plate {
                mass_kg: 10.0,
                gravity: [0.0, -9.81],
            },
            spring: GraspSpring {
                stiffness: 1000.0,
                damping: 100.0,
                torsion: 1000.0,
                torsion_damping: 20.0,
            },
            circle_m: [0.0, 0.6, 0.3],
            duration_s: 1.0,
            settle_s: 0.5,
            rate_hz: 1000.0,
            substeps: 2,
            object_gains: ([100.0; 3], [20.0; 3]),
            arm_gains: ([400.0; 3], [40.0; 3]),
            bounds_nm: [420.0, 180.0, 32.0],
            p: 6,
            epsilon: 15.0,
            compensate_compliance: true,
            plate_mass_estimate_kg: 9.0,
            arm_parameter_scale: [1.1, 0.9],
        }
    }
}

/// One scheme's record over the run.
#[derive(Default)]
struct Series {
    t: Vec<f64>,
    object_error: Vec<f64>,
    object_xy: Vec<(f64, f64)>,
    internal_force: Vec<f64>,
    internal_moment: Vec<f64>,
    squeeze: Vec<f64>,
    gripper_error: Vec<[f64; 2]>,
    lambda_x: Vec<f64>,
    lambda_y: Vec<f64>,
    normalized_max: Vec<f64>,
    lp: Vec<f64>,
    iterations: Vec<u32>,
}

impl Coordination {
    /// The object's desired sample at motion time `t` (held before 0 and after the end).
    fn desired(&self, t: f64) -> TaskSample<f64> {
        let [cx, cy, radius] = self.circle_m;
        let (s, sd, sdd) = minimum_jerk(t.clamp(0.0, self.duration_s), 0.0, self.duration_s);
        let pi = std::f64::consts::PI;
        let (phi, phid, phidd) = (pi * s, pi * sd, pi * sdd);
        let (sin, cos) = phi.sin_cos();
        TaskSample {
            pose: pose2(cx + radius * cos, cy + radius * sin, 0.0),
            velocity: [
                -radius * sin * phid,
                radius * cos * phid,
                0.0,
                0.0,
                0.0,
                0.0,
            ],
            acceleration: [
                -radius * (cos * phid * phid + sin * phidd),
                radius * (-sin * phid * phid + cos * phidd),
                0.0,
                0.0,
                0.0,
                0.0,
            ],
        }
    }

    fn mounts(&self) -> Vec<Mount> {
        self.arms
            .iter()
            .map(|a| Mount {
                base: a.base_m,
                grasp: a.grasp_m,
                angle: a.link3_angle_rad,
            })
            .collect()
    }

    fn coordinator(
        &self,
        scheme: Scheme,
        distribution: Distribution<f64>,
    ) -> Result<Coordinator<f64, 2, 3>, String> {
        let task = TaskSpace::new(ROWS).map_err(|e| format!("{e:?}"))?;
        let inertia: f64 = self
            .arms
            .iter()
            .map(|a| {
                0.5 * self.plate_mass_estimate_kg * (a.grasp_m[0].powi(2) + a.grasp_m[1].powi(2))
            })
            .sum();
        let m = self.plate_mass_estimate_kg;
        let object = ObjectController {
            task,
            object: RigidObject {
                mass: [[m, 0.0, 0.0], [0.0, m, 0.0], [0.0, 0.0, inertia]],
                damping: [[0.0; 3]; 3],
                gravity: [self.plate.gravity[0], self.plate.gravity[1], 0.0],
            },
            gains: Gains {
                kp: self.object_gains.0,
                kv: self.object_gains.1,
            },
        };
        let gains = Gains {
            kp: self.arm_gains.0,
            kv: self.arm_gains.1,
        };
        let arms = self.arms.map(|a| TaskLevel {
            task,
            gains,
            base: pose2(a.base_m[0], a.base_m[1], 0.0),
        });
        let compliance = if self.compensate_compliance {
            let (c, r) = (1.0 / self.spring.stiffness, 1.0 / self.spring.torsion);
            [c, c, c, r, r, r]
        } else {
            [0.0; 6]
        };
        Ok(Coordinator {
            object,
            arms,
            grasps: std::array::from_fn(|k| {
                let a = &self.arms[k];
                pose2(a.grasp_m[0], a.grasp_m[1], a.link3_angle_rad)
            }),
            compliance,
            scheme,
            distribution,
            previous_share: [[0.0; 6]; 2],
            previous_lambda: None,
        })
    }

    /// The plant at A with the springs relaxed.
    fn initial_state(&self, plant: &CoordinationPlant<'_>) -> Result<State, String> {
        let start = self.desired(0.0).pose.position;
        let mut q = Vec::new();
        for arm in &self.arms {
            let (s, c) = arm.link3_angle_rad.sin_cos();
            let target = Pose {
                position: [
                    start[0] + arm.grasp_m[0] - arm.base_m[0],
                    start[1] + arm.grasp_m[1] - arm.base_m[1],
                    0.0,
                ],
                rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
            };
            q.push(inverse_kinematics(
                plant.model,
                plant.frame,
                &target,
                &ROWS,
                &arm.ik_guess_rad,
            )?);
        }
        Ok(State {
            qd: vec![vec![0.0; N]; q.len()],
            q,
            x: [start[0], start[1], 0.0],
            xd: [0.0; 3],
        })
    }

    /// One scheme from A to B.
    fn run_scheme(
        &self,
        plant: &CoordinationPlant<'_>,
        mut coordinator: Coordinator<f64, 2, 3>,
    ) -> Result<Series, String> {
        let mut state = self.initial_state(plant)?;
        let nominal = Planar3::theta_nominal();
        let theta = self.arm_parameter_scale.map(|s| nominal.map(|x| s * x));
        let dt = 1.0 / self.rate_hz;
        let steps = ((self.settle_s + self.duration_s) * self.rate_hz).round() as usize;
        let mut series = Series::default();
        for step in 0..=steps {
            let t = step as f64 * dt - self.settle_s;
            let desired = self.desired(t);
            let object = ObjectState {
                pose: pose2(state.x[0], state.x[1], state.x[2]),
                velocity: state.xd,
            };
            let joints: [([f64; N], [f64; N]); 2] = std::array::from_fn(|k| {
                (
                    std::array::from_fn(|i| state.q[k][i]),
                    std::array::from_fn(|i| state.qd[k][i]),
                )
            });
            let out = coordinator
                .step::<N, P, Planar3>(
                    &theta,
                    &[self.bounds_nm; 2],
                    &desired,
                    &object,
                    &joints,
                    &[[0.0; 3]; 2],
                )
                .map_err(|e| format!("t = {t:.3} s: {e:?}"))?;
            if t >= -1e-12 {
                self.record(&mut series, plant, &state, &desired, &out, t);
            }
            let tau: Vec<Vec<f64>> = out.tau.iter().map(|t| t.to_vec()).collect();
            for _ in 0..self.substeps {
                plant.step(&mut state, &tau, dt / self.substeps as f64)?;
            }
        }
        Ok(series)
    }

    fn record(
        &self,
        series: &mut Series,
        plant: &CoordinationPlant<'_>,
        state: &State,
        desired: &TaskSample<f64>,
        out: &dynreg_runtime::coordination::Step<f64, 2, N, 3>,
        t: f64,
    ) {
        let d = desired.pose.position;
        series.t.push(t);
        series
            .object_error
            .push((state.x[0] - d[0]).hypot(state.x[1] - d[1]));
        series.object_xy.push((state.x[0], state.x[1]));
        let internal = plant.internal_wrenches(state);
        series
            .internal_force
            .push(internal[0][0].hypot(internal[0][1]));
        series
            .internal_moment
            .push(0.5 * (internal[0][2].abs() + internal[1][2].abs()));
        let w = plant.grasp_wrenches(state);
        let (g1, _) = plant.gripper_state(0, state);
        let (g2, _) = plant.gripper_state(1, state);
        let (ux, uy) = (g2[0] - g1[0], g2[1] - g1[1]);
        let length = ux.hypot(uy);
        series
            .squeeze
            .push(0.5 * ((w[0][0] - w[1][0]) * ux + (w[0][1] - w[1][1]) * uy) / length);
        series.gripper_error.push(std::array::from_fn(|k| {
            let (g, _) = plant.gripper_state(k, state);
            let target = out.gripper_targets[k].pose.position;
            (g[0] - target[0]).hypot(g[1] - target[1])
        }));
        series.lambda_x.push(out.distribution.lambda[0][0]);
        series.lambda_y.push(out.distribution.lambda[0][1]);
        series.normalized_max.push(out.distribution.normalized_max);
        series.lp.push(lp_optimum(&out.problem, self.epsilon));
        series.iterations.push(out.distribution.iterations);
    }

    /// Runs every scheme; writes plots and `summary.json` into `out`.
    ///
    /// # Errors
    /// An unreachable start, a failing controller, or I/O.
    pub fn run(&self, out: &Path) -> Result<Vec<String>, String> {
        let model = shipped("planar_3dof.toml", false)?;
        let frame = model.frame("tool").ok_or("no tool frame")?.clone();
        let plant = CoordinationPlant {
            model: &model,
            frame: &frame,
            mounts: self.mounts(),
            plate: self.plate,
            spring: self.spring,
        };
        let newton = Distribution::Newton(Settings {
            p: self.p,
            epsilon: self.epsilon,
            mu: 0.0,
            tolerance: 1e-9,
            max_iterations: 50,
        });
        let runs = [
            ("object_level_algorithm_4_1", Scheme::Object, newton),
            (
                "object_level_equal_split",
                Scheme::Object,
                Distribution::EqualSplit,
            ),
            ("parallel", Scheme::Parallel, Distribution::EqualSplit),
            (
                "master_slave",
                Scheme::MasterSlave { master: 0 },
                Distribution::EqualSplit,
            ),
        ];
        let mut schemes = BTreeMap::new();
        for (name, scheme, distribution) in runs {
            let series = self.run_scheme(&plant, self.coordinator(scheme, distribution)?)?;
            schemes.insert(name, series);
        }
        write_outputs(out, &schemes, choices_json(self)?)
    }
}

/// A planar pose `(x, y, φ)`.
fn pose2(x: f64, y: f64, phi: f64) -> Pose<f64> {
    let (s, c) = phi.sin_cos();
    Pose {
        position: [x, y, 0.0],
        rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn summary(s: &Series) -> Value {
    let n = s.t.len().max(1) as f64;
    let arm = |k: usize| s.gripper_error.iter().map(|e| e[k]).collect::<Vec<_>>();
    let gap: Vec<f64> = s
        .normalized_max
        .iter()
        .zip(&s.lp)
        .map(|(v, lp)| v / lp)
        .collect();
    json!({
        "internal_force_rms_N": rms(&s.internal_force),
        "internal_force_max_N": max_abs(&s.internal_force),
        "internal_moment_rms_Nm": rms(&s.internal_moment),
        "squeeze_rms_N": rms(&s.squeeze),
        "squeeze_max_N": max_abs(&s.squeeze),
        "object_tracking_rms_m": rms(&s.object_error),
        "object_tracking_max_m": max_abs(&s.object_error),
        "gripper_tracking_rms_m": [rms(&arm(0)), rms(&arm(1))],
        "max_normalized_torque": s.normalized_max.iter().fold(0.0f64, |m, v| m.max(*v)),
        "admissible_fraction": s.normalized_max.iter().filter(|&&v| v <= 1.0).count() as f64 / n,
        "inadmissible_intervals_s": inadmissible_intervals(&s.t, &s.normalized_max),
        // |τ̄|∞ over the LP optimum of the same sample (the arms' own torques
        // at their actual states) with the same components fixed by ε: free
        // shares of tiny components would buy unbounded internal wrenches.
        "optimality_gap_vs_lp": {
            "max": gap.iter().fold(0.0f64, |m, g| m.max(*g)),
            "max_where_loaded": (0..gap.len()).filter(|&k| s.lp[k] >= 0.5).map(|k| gap[k]).fold(0.0f64, f64::max),
        },
        "iterations": {
            "mean": s.iterations.iter().map(|&i| f64::from(i)).sum::<f64>() / n,
            "max": s.iterations.iter().max(),
            "first": s.iterations.first(),
        },
    })
}

/// `trace.csv`: every scheme, every sample.
fn write_csv(path: &Path, schemes: &BTreeMap<&'static str, Series>) -> Result<(), String> {
    let mut text = String::from(
        "scheme,t,object_x_m,object_y_m,object_error_m,internal_force_N,squeeze_N,internal_moment_Nm,\
         gripper1_error_m,gripper2_error_m,lambda1_x,lambda1_y,max_normalized_torque,lp_optimum,iterations\n",
    );
    for (name, s) in schemes {
        for k in 0..s.t.len() {
            text += &format!(
                "{name},{:.4},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{}\n",
                s.t[k],
                s.object_xy[k].0,
                s.object_xy[k].1,
                s.object_error[k],
                s.internal_force[k],
                s.squeeze[k],
                s.internal_moment[k],
                s.gripper_error[k][0],
                s.gripper_error[k][1],
                s.lambda_x[k],
                s.lambda_y[k],
                s.normalized_max[k],
                s.lp[k],
                s.iterations[k]
            );
        }
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// One plotted quantity of a series at a sample.
type Column = fn(&Series, usize) -> f64;

/// The per-sample plots of every scheme: file, title, axis labels, value.
const PLOTS: [(&str, &str, (&str, &str), Column); 6] = [
    (
        "internal_force.svg",
        "coordination: internal force |f_1^int| (Erhart–Hirche)",
        ("t (s)", "N"),
        |s, k| s.internal_force[k],
    ),
    (
        "squeeze.svg",
        "coordination: squeeze along the grasp line (+ pushes)",
        ("t (s)", "N"),
        |s, k| s.squeeze[k],
    ),
    (
        "internal_moment.svg",
        "coordination: internal moment at the grasps",
        ("t (s)", "N·m"),
        |s, k| s.internal_moment[k],
    ),
    (
        "object_error.svg",
        "coordination: object position error",
        ("t (s)", "m"),
        |s, k| s.object_error[k],
    ),
    (
        "iterations.svg",
        "coordination: distribution iterations per sample",
        ("t (s)", "iterations"),
        |s, k| f64::from(s.iterations[k]),
    ),
    (
        "normalized_torque.svg",
        "coordination: max |τ̄| per sample (bound 1)",
        ("t (s)", "|τ̄|∞"),
        |s, k| s.normalized_max[k],
    ),
];

/// The SVG plots: one curve per scheme for each quantity, plus the LP
/// optimum and the bound on the normalised torques and Algorithm 4.1's
/// shares.
fn write_plots(out: &Path, schemes: &BTreeMap<&'static str, Series>) -> Result<(), String> {
    let algorithm_4_1 = schemes.get("object_level_algorithm_4_1");
    for (file, title, labels, value) in PLOTS {
        let mut curves: Vec<(String, Vec<(f64, f64)>)> = schemes
            .iter()
            .map(|(name, s)| (name.to_string(), samples(s, |k| value(s, k))))
            .collect();
        if file == "normalized_torque.svg" {
            if let Some(s) = algorithm_4_1 {
                let lp = samples(s, |k| s.lp[k]);
                curves.push(("LP optimum, same ε (Algorithm 4.1's samples)".into(), lp));
            }
            curves.push(("bound".into(), vec![(0.0, 1.0), (1.0, 1.0)]));
        }
        plot_xy(&out.join(file), title, labels, &curves)?;
    }
    if let Some(s) = algorithm_4_1 {
        let lambda = vec![
            ("λ_1,x".to_string(), samples(s, |k| s.lambda_x[k])),
            ("λ_1,y".to_string(), samples(s, |k| s.lambda_y[k])),
        ];
        plot_xy(
            &out.join("lambda.svg"),
            "coordination (Algorithm 4.1): arm 1's share",
            ("t (s)", "λ"),
            &lambda,
        )?;
    }
    Ok(())
}

/// `(t_k, value(k))` over a scheme's samples.
fn samples(s: &Series, value: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    (0..s.t.len()).map(|k| (s.t[k], value(k))).collect()
}

fn write_outputs(
    out: &Path,
    schemes: &BTreeMap<&'static str, Series>,
    choices: Value,
) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_csv(&out.join("trace.csv"), schemes)?;
    write_plots(out, schemes)?;
    let entries: serde_json::Map<String, Value> = schemes
        .iter()
        .map(|(n, s)| (n.to_string(), summary(s)))
        .collect();
    let text = serde_json::to_string_pretty(
        &json!({"experiment": "coordination", "methods": entries, "choices": choices}),
    )
    .map_err(|e| e.to_string())?;
    let path = out.join("summary.json");
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = vec![format!("coordination: wrote {}", out.display())];
    for (n, e) in &entries {
        lines.push(format!(
            "  {n:<28} internal force RMS {:.2} N (squeeze {:.2} N, moment {:.2} N·m), object RMS {:.2} mm, max |τ̄| {:.3}",
            e["internal_force_rms_N"].as_f64().unwrap_or(f64::NAN),
            e["squeeze_rms_N"].as_f64().unwrap_or(f64::NAN),
            e["internal_moment_rms_Nm"].as_f64().unwrap_or(f64::NAN),
            1e3 * e["object_tracking_rms_m"].as_f64().unwrap_or(f64::NAN),
            e["max_normalized_torque"].as_f64().unwrap_or(f64::NAN),
        ));
    }
    Ok(lines)
}

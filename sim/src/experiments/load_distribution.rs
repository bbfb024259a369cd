//! §4.3.4: two 3-DOF vertical planar arms (`models/planar_3dof.toml`)
//! carry a plate along the upper half of a circle in 1 s, their third links
//! vertical. Along the trajectory, per sample: the object's load
//! `f = M_o (ẍ_o − g)` (force and zero moment about its centre), each arm's
//! own computed-torque term `p_k` (generic inverse dynamics of its motion
//! from inverse kinematics), the grasp Jacobians `J_k` (joints → object
//! twist), and the distribution by Algorithm 4.1 (p = 6, ε = 15, warm
//! started), least squares, Algorithm 4.2, the equal split, Algorithm 4.1
//! with a heavier plate, and the exact min–max optimum by linear
//! programming; beyond the thesis, a third arm under the plate (K = 3).

use std::collections::BTreeMap;
use std::path::Path;

use dynreg_codegen::Model;
use dynreg_codegen::model::Frame;
use dynreg_runtime::load_distribution::{Problem, Settings, Solution};
use dynreg_runtime::task_space::Pose;
use serde::Serialize;
use serde_json::{Value, json};

use super::choices_json;
use crate::models::shipped;
use crate::report::plot_xy;
use crate::task_trajectory::{inverse_kinematics, joint_motion, minimum_jerk};

pub(crate) const N: usize = 3;
pub(crate) const M: usize = 3;
/// Task rows of each arm: x, y and the rotation about z.
const ROWS: [usize; 3] = [0, 1, 5];

/// One arm: its base and which side of the plate it holds.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Arm {
    /// Base position (m).
    pub base_m: [f64; 2],
    /// Grasp point relative to the plate's centre (m).
    pub grasp_m: [f64; 2],
    /// Direction of link 3 (rad): −90° hangs down onto the plate, 90° holds it from below.
    pub link3_angle_rad: f64,
    /// Start of its inverse kinematics (picks the elbow).
    pub ik_guess_rad: [f64; N],
}

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct LoadDistribution {
    /// What the arms are.
    pub arm_model: &'static str,
    /// The two arms of the thesis.
    pub arms: [Arm; 2],
    /// The third arm of the K = 3 case.
    pub third_arm: Arm,
    /// Actuator bounds per joint (N·m), the same for every arm.
    pub bounds_nm: [f64; N],
    /// Plate masses: the thesis's, and the heavier one (kg).
    pub plate_kg: [f64; 2],
    /// Centre of the circle (m) and its radius (m).
    pub circle_m: [f64; 3],
    /// Duration of the half circle (s), minimum-jerk timing.
    pub duration_s: f64,
    /// Samples per second.
    pub rate_hz: f64,
    /// Algorithm 4.1's p and threshold ε (N).
    pub p: u32,
    /// Threshold ε of Algorithm 4.1 (N, N·m): the thesis's.
    pub epsilon: f64,
    /// A smaller threshold, for comparison (N, N·m).
    pub small_epsilon: f64,
}

impl Default for LoadDistribution {
    fn default() -> Self {
        let down = -std::f64::consts::FRAC_PI_2;
        LoadDistribution {
            arm_model: "models/planar_3dof.toml (1, 1, 0.5 m; 6, 4, 1.5 kg)",
            arms: [
                Arm {
                    base_m: [-0.6, 0.0],
                    grasp_m: [-0.3, 0.0],
                    link3_angle_rad: down,
                    ik_guess_rad: [1.9, -1.6, -1.9],
                },
                Arm {
                    base_m: [0.6, 0.0],
                    grasp_m: [0.3, 0.0],
                    link3_angle_rad: down,
                    ik_guess_rad: [1.2, 1.6, -4.4],
                },
            ],
            third_arm: Arm {
                base_m: [0.0, -0.9],
                grasp_m: [0.0, 0.0],
                link3_angle_rad: -down,
                ik_guess_rad: [1.2, 0.8, -0.4],
            },
            bounds_nm: [210.0, 90.0, 16.0],
            plate_kg: [5.0, 5.5],
            circle_m: [0.0, 0.6, 0.3],
            duration_s: 1.0,
            rate_hz: 1000.0,
            p: 6,
            epsilon: 15.0,
            small_epsilon: 1.0,
        }
    }
}

/// One sample of a K-arm problem.
pub(crate) struct Sample<const K: usize> {
    pub(crate) t: f64,
    pub(crate) problem: Problem<f64, K, N, M>,
}

/// A method's results over the trajectory.
#[derive(Default)]
pub(crate) struct Series {
    t: Vec<f64>,
    normalized_max: Vec<f64>,
    lambda_y: Vec<Vec<f64>>,
    iterations: Vec<u32>,
    lp: Vec<f64>,
}

impl LoadDistribution {
    /// Samples the trajectory for `arms` and `plate` kg.
    fn samples<const K: usize>(
        &self,
        model: &Model,
        frame: &Frame,
        arms: [Arm; K],
        plate: f64,
    ) -> Result<Vec<Sample<K>>, String> {
        let [cx, cy, radius] = self.circle_m;
        let steps = (self.duration_s * self.rate_hz).round() as usize;
        let mut guesses: [Vec<f64>; K] = std::array::from_fn(|k| arms[k].ik_guess_rad.to_vec());
        let mut out = Vec::with_capacity(steps + 1);
        for step in 0..=steps {
            let t = step as f64 / self.rate_hz;
            let (s, sd, sdd) = minimum_jerk(t, 0.0, self.duration_s);
            let phi = std::f64::consts::PI * s;
            let (phid, phidd) = (std::f64::consts::PI * sd, std::f64::consts::PI * sdd);
            let (sin, cos) = phi.sin_cos();
            let centre = [cx + radius * cos, cy + radius * sin];
            let velocity = [-radius * sin * phid, radius * cos * phid];
            let acceleration = [
                -radius * (cos * phid * phid + sin * phidd),
                radius * (-sin * phid * phid + cos * phidd),
            ];
            let load = [
                plate * acceleration[0],
                plate * (acceleration[1] + 9.81),
                0.0,
            ];
            let mut problem = Problem {
                jacobians: [[[0.0; N]; M]; K],
                torques: [[0.0; N]; K],
                bounds: [self.bounds_nm; K],
                load,
            };
            for (k, arm) in arms.iter().enumerate() {
                let grasp = [
                    centre[0] + arm.grasp_m[0] - arm.base_m[0],
                    centre[1] + arm.grasp_m[1] - arm.base_m[1],
                ];
                let (jacobian, torque, q) = arm_terms(
                    model,
                    frame,
                    arm,
                    grasp,
                    [velocity[0], velocity[1]],
                    [acceleration[0], acceleration[1]],
                    &guesses[k],
                )?;
                guesses[k] = q;
                problem.jacobians[k] = jacobian;
                problem.torques[k] = torque;
            }
            out.push(Sample { t, problem });
        }
        Ok(out)
    }

    /// Runs every method; writes CSV, plots and `summary.json` into `out`.
    ///
    /// # Errors
    /// An unreachable trajectory, a failing solver, or I/O.
    pub fn run(&self, out: &Path) -> Result<Vec<String>, String> {
        let model = shipped("planar_3dof.toml", false)?;
        let frame = model.frame("tool").ok_or("no tool frame")?.clone();
        let two = self.samples(&model, &frame, self.arms, self.plate_kg[0])?;
        let heavy = self.samples(&model, &frame, self.arms, self.plate_kg[1])?;
        let three = self.samples(
            &model,
            &frame,
            [self.arms[0], self.arms[1], self.third_arm],
            self.plate_kg[0],
        )?;
        let settings = Settings {
            p: self.p,
            epsilon: self.epsilon,
            mu: 0.0,
            tolerance: 1e-9,
            max_iterations: 50,
        };
        let mut methods: BTreeMap<&'static str, Series> = BTreeMap::new();
        methods.insert("algorithm_4_1", run_newton(&two, &settings)?);
        let small = Settings {
            epsilon: self.small_epsilon,
            ..settings
        };
        methods.insert("algorithm_4_1_small_epsilon", run_newton(&two, &small)?);
        methods.insert("algorithm_4_1_heavy_plate", run_newton(&heavy, &settings)?);
        methods.insert("algorithm_4_1_three_arms", run_newton(&three, &settings)?);
        methods.insert(
            "least_squares",
            run_method(&two, |s, _| s.problem.least_squares())?,
        );
        methods.insert(
            "equal_split",
            run_method(&two, |s, _| s.problem.equal_split())?,
        );
        methods.insert("algorithm_4_2", run_scalar(&two, self.p)?);
        write_outputs(out, "load-distribution", &methods, choices_json(self)?)
    }
}

/// One arm at one sample: the grasp Jacobian (joints → object twist, rows
/// x, y, ω), its own computed-torque term and its joint positions.
pub(crate) type ArmTerms = ([[f64; N]; M], [f64; N], Vec<f64>);

/// [`ArmTerms`] of `arm` holding the plate at `grasp` (relative to its base).
#[allow(clippy::too_many_arguments)]
fn arm_terms(
    model: &Model,
    frame: &Frame,
    arm: &Arm,
    grasp: [f64; 2],
    velocity: [f64; 2],
    acceleration: [f64; 2],
    guess: &[f64],
) -> Result<ArmTerms, String> {
    let (sin, cos) = arm.link3_angle_rad.sin_cos();
    let target = Pose {
        position: [grasp[0], grasp[1], 0.0],
        rotation: [[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]],
    };
    let q = inverse_kinematics(model, frame, &target, &ROWS, guess)?;
    let (j, _, torque) = joint_motion(
        model,
        frame,
        &q,
        &ROWS,
        &[velocity[0], velocity[1], 0.0],
        &[acceleration[0], acceleration[1], 0.0],
    )?;
    // The object's twist from the tip's: v_o = v_tip − ω × r, r = tip − centre.
    let r = arm.grasp_m;
    let jacobian = [
        std::array::from_fn(|c| j[(0, c)] + r[1] * j[(2, c)]),
        std::array::from_fn(|c| j[(1, c)] - r[0] * j[(2, c)]),
        std::array::from_fn(|c| j[(2, c)]),
    ];
    Ok((jacobian, std::array::from_fn(|i| torque[i]), q))
}

fn record<const K: usize>(
    series: &mut Series,
    sample: &Sample<K>,
    solution: &Solution<f64, K, N, M>,
) {
    series.t.push(sample.t);
    series.normalized_max.push(solution.normalized_max);
    series
        .lambda_y
        .push(solution.lambda.iter().map(|l| l[1]).collect());
    series.iterations.push(solution.iterations);
    series.lp.push(lp_optimum(&sample.problem, 0.0));
}

pub(crate) fn run_method<const K: usize>(
    samples: &[Sample<K>],
    method: impl Fn(
        &Sample<K>,
        Option<&Solution<f64, K, N, M>>,
    ) -> Result<
        Solution<f64, K, N, M>,
        dynreg_runtime::load_distribution::DistributionError,
    >,
) -> Result<Series, String> {
    let mut series = Series::default();
    let mut previous: Option<Solution<f64, K, N, M>> = None;
    for sample in samples {
        let solution =
            method(sample, previous.as_ref()).map_err(|e| format!("t = {}: {e:?}", sample.t))?;
        record(&mut series, sample, &solution);
        previous = Some(solution);
    }
    Ok(series)
}

pub(crate) fn run_newton<const K: usize>(
    samples: &[Sample<K>],
    settings: &Settings<f64>,
) -> Result<Series, String> {
    run_method(samples, |s, previous| {
        s.problem.newton(settings, previous.map(|p| &p.lambda))
    })
}

fn run_scalar(samples: &[Sample<2>], p: u32) -> Result<Series, String> {
    run_method(samples, |s, previous| {
        s.problem
            .scalar(p, previous.map(|p| p.lambda[0][0]), 1e-9, 50)
    })
}

/// The exact min–max optimum `min |τ̄|_∞` by linear programming (microlp),
/// with the shares of load components `|f_j| ≤ fixed_below` fixed at `1/K`
/// (Algorithm 4.1's threshold; 0 frees every nonzero component).
pub fn lp_optimum<const K: usize>(problem: &Problem<f64, K, N, M>, fixed_below: f64) -> f64 {
    use microlp::{ComparisonOp, OptimizationDirection, Problem as Lp};
    let mut lp = Lp::new(OptimizationDirection::Minimize);
    let t = lp.add_var(1.0, (0.0, f64::INFINITY));
    let lambda: Vec<Vec<_>> = (0..K)
        .map(|_| {
            (0..M)
                .map(|_| lp.add_var(0.0, (f64::NEG_INFINITY, f64::INFINITY)))
                .collect()
        })
        .collect();
    for j in 0..M {
        let sum: Vec<_> = lambda.iter().map(|robot| (robot[j], 1.0)).collect();
        lp.add_constraint(&sum, ComparisonOp::Eq, 1.0);
        if problem.load[j].abs() <= fixed_below {
            for robot in &lambda {
                lp.add_constraint([(robot[j], 1.0)], ComparisonOp::Eq, 1.0 / K as f64);
            }
        }
    }
    for (k, robot) in lambda.iter().enumerate() {
        for i in 0..N {
            let b = problem.bounds[k][i];
            let coefficient = |j: usize| problem.jacobians[k][j][i] * problem.load[j] / b;
            let c = problem.torques[k][i] / b;
            let upper: Vec<_> = (0..M)
                .map(|j| (robot[j], coefficient(j)))
                .chain([(t, -1.0)])
                .collect();
            lp.add_constraint(&upper, ComparisonOp::Le, -c);
            let lower: Vec<_> = (0..M)
                .map(|j| (robot[j], -coefficient(j)))
                .chain([(t, -1.0)])
                .collect();
            lp.add_constraint(&lower, ComparisonOp::Le, c);
        }
    }
    lp.solve()
        .ok()
        .and_then(|s| s.into_solution().ok())
        .map_or(f64::NAN, |s| s.objective())
}

/// The time intervals `[start, end]` where `|τ̄|∞ > 1`.
pub(crate) fn inadmissible_intervals(t: &[f64], normalized_max: &[f64]) -> Vec<[f64; 2]> {
    let mut intervals = Vec::new();
    let mut start = None;
    for (k, &v) in normalized_max.iter().enumerate() {
        match (v <= 1.0, start) {
            (false, None) => start = Some(t[k]),
            (true, Some(s)) => {
                intervals.push([s, t[k - 1]]);
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(last)) = (start, t.last()) {
        intervals.push([s, *last]);
    }
    intervals
}

/// The figures of one method.
fn summary(series: &Series) -> Value {
    let admissible: Vec<bool> = series.normalized_max.iter().map(|&v| v <= 1.0).collect();
    let intervals = inadmissible_intervals(&series.t, &series.normalized_max);
    let gap: Vec<f64> = series
        .normalized_max
        .iter()
        .zip(&series.lp)
        .map(|(v, lp)| v / lp)
        .collect();
    let n = series.t.len().max(1) as f64;
    json!({
        "admissible_fraction": admissible.iter().filter(|&&a| a).count() as f64 / n,
        "max_normalized_torque": series.normalized_max.iter().fold(0.0f64, |m, v| m.max(*v)),
        "inadmissible_intervals_s": intervals,
        "iterations": {
            "mean": series.iterations.iter().map(|&i| f64::from(i)).sum::<f64>() / n,
            "max": series.iterations.iter().max(),
            "first": series.iterations.first(),
        },
        "optimality_gap_vs_lp": {
            "mean": gap.iter().sum::<f64>() / n,
            "max": gap.iter().fold(0.0f64, |m, g| m.max(*g)),
            "max_at_s": (0..gap.len()).max_by(|&a, &b| gap[a].total_cmp(&gap[b])).map(|k| series.t[k]),
            // Where the load matters (LP optimum ≥ 0.5): the threshold's fixed
            // shares dominate the ratio where every torque is near zero.
            "max_where_loaded": (0..gap.len()).filter(|&k| series.lp[k] >= 0.5).map(|k| gap[k]).fold(0.0f64, f64::max),
        },
        "lp_max_normalized_torque": series.lp.iter().fold(0.0f64, |m, v| m.max(*v)),
    })
}

/// `trace.csv`: every method, every sample.
fn write_csv(path: &Path, methods: &BTreeMap<&'static str, Series>) -> Result<(), String> {
    let mut text = String::from("method,t,max_normalized_torque,lambda1_y,iterations,lp_optimum\n");
    for (name, s) in methods {
        for k in 0..s.t.len() {
            text += &format!(
                "{name},{:.4},{:.6e},{:.6e},{},{:.6e}\n",
                s.t[k], s.normalized_max[k], s.lambda_y[k][0], s.iterations[k], s.lp[k]
            );
        }
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Plots, `trace.csv` and summary of the methods.
pub(crate) fn write_outputs(
    out: &Path,
    name: &str,
    methods: &BTreeMap<&'static str, Series>,
    choices: Value,
) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_csv(&out.join("trace.csv"), methods)?;
    write_plots(out, name, methods)?;
    write_summary(out, name, methods, choices)
}

/// The normalised torque (with the LP optimum and the bound), `λ_1` and
/// iteration plots of the methods.
fn write_plots(
    out: &Path,
    name: &str,
    methods: &BTreeMap<&'static str, Series>,
) -> Result<(), String> {
    let curve = |f: &dyn Fn(&Series, usize) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
        methods
            .iter()
            .map(|(n, s)| {
                (
                    n.to_string(),
                    (0..s.t.len()).map(|k| (s.t[k], f(s, k))).collect(),
                )
            })
            .collect()
    };
    let mut torques = curve(&|s, k| s.normalized_max[k]);
    if let Some((_, s)) = methods.iter().next() {
        torques.push((
            "LP optimum (two arms)".into(),
            (0..s.t.len()).map(|k| (s.t[k], s.lp[k])).collect(),
        ));
        torques.push((
            "bound".into(),
            vec![(0.0, 1.0), (*s.t.last().unwrap_or(&1.0), 1.0)],
        ));
    }
    plot_xy(
        &out.join("normalized_torque.svg"),
        &format!("{name}: max |τ̄| per sample"),
        ("t (s)", "|τ̄|∞"),
        &torques,
    )?;
    plot_xy(
        &out.join("lambda.svg"),
        &format!("{name}: λ_1 of the vertical load"),
        ("t (s)", "λ_1,y"),
        &curve(&|s, k| s.lambda_y[k][0]),
    )?;
    plot_xy(
        &out.join("iterations.svg"),
        &format!("{name}: iterations per sample"),
        ("t (s)", "iterations"),
        &curve(&|s, k| f64::from(s.iterations[k])),
    )?;
    Ok(())
}

/// `summary.json` of the methods, and one printed line per method.
fn write_summary(
    out: &Path,
    name: &str,
    methods: &BTreeMap<&'static str, Series>,
    choices: Value,
) -> Result<Vec<String>, String> {
    let entries: serde_json::Map<String, Value> = methods
        .iter()
        .map(|(n, s)| (n.to_string(), summary(s)))
        .collect();
    let text = serde_json::to_string_pretty(
        &json!({"experiment": name, "methods": entries, "choices": choices}),
    )
    .map_err(|e| e.to_string())?;
    let path = out.join("summary.json");
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = vec![format!("{name}: wrote {}", out.display())];
    for (n, e) in &entries {
        lines.push(format!(
                "  {n:<28} admissible {:>5.1} %, max |τ̄| {:.3}, iterations mean {:.2} max {}, gap to LP max {:.3}",
                100.0 * e["admissible_fraction"].as_f64().unwrap_or(0.0),
                e["max_normalized_torque"].as_f64().unwrap_or(f64::NAN),
                e["iterations"]["mean"].as_f64().unwrap_or(f64::NAN),
                e["iterations"]["max"],
                e["optimality_gap_vs_lp"]["max"].as_f64().unwrap_or(f64::NAN),
            ));
    }
    Ok(lines)
}

//! `dynreg distribute PROBLEM.json`: the load distribution of Chapter 4
//! (`dynreg_runtime::load_distribution`) for robots the user brings: their
//! Jacobians (rows: the task directions of the load), own joint torques and
//! actuator bounds. The runtime's fixed sizes are reached by padding: each
//! robot to [`MAX_JOINTS`] joints (zero Jacobian columns, zero torque, unit
//! bounds, which never count) and the load to [`MAX_LOAD`] components (zero
//! components are split equally and removed); 2 to [`MAX_ROBOTS`] robots.

use std::path::PathBuf;

use clap::Args;
use dynreg_runtime::load_distribution::{DistributionError, Problem, Settings, Solution};
use serde::Deserialize;
use serde_json::json;

/// Most joints per robot.
pub const MAX_JOINTS: usize = 12;
/// Most load components (a 6-D wrench).
pub const MAX_LOAD: usize = 6;
/// Most robots.
pub const MAX_ROBOTS: usize = 6;

#[derive(Args)]
pub struct DistributeArgs {
    /// The problem: `{"p", "epsilon", "mu", "method": "newton"|"scalar"|"least-squares",
    /// "load": [m], "robots": [{"jacobian": [[m × n_k]], "torque": [n_k], "bounds": [n_k]}]}`.
    problem: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Input {
    #[serde(default = "default_p")]
    p: u32,
    #[serde(default)]
    epsilon: f64,
    #[serde(default)]
    mu: f64,
    #[serde(default = "default_method")]
    method: Method,
    load: Vec<f64>,
    robots: Vec<Robot>,
}

fn default_p() -> u32 {
    6
}

fn default_method() -> Method {
    Method::Newton
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum Method {
    Newton,
    Scalar,
    LeastSquares,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Robot {
    jacobian: Vec<Vec<f64>>,
    torque: Vec<f64>,
    bounds: Vec<f64>,
}

/// Checks sizes and values against each other and the limits.
fn check(input: &Input) -> Result<(), String> {
    let m = input.load.len();
    if !(1..=MAX_LOAD).contains(&m) {
        return Err(format!("load: {m} components; expected 1 to {MAX_LOAD}"));
    }
    let k = input.robots.len();
    if !(2..=MAX_ROBOTS).contains(&k) {
        return Err(format!(
            "robots: {k}; expected 2 to {MAX_ROBOTS} (one robot needs no distribution)"
        ));
    }
    if input.method == Method::Scalar && k != 2 {
        return Err(format!(
            "method scalar (Algorithm 4.2) is for 2 robots, not {k}"
        ));
    }
    if input.p == 0 || input.p > 50 {
        return Err(format!("p = {}: expected 1 to 50", input.p));
    }
    if !(input.epsilon.is_finite()
        && input.epsilon >= 0.0
        && input.mu.is_finite()
        && input.mu >= 0.0)
    {
        return Err("epsilon and mu must be finite and ≥ 0".into());
    }
    if input.load.iter().any(|x| !x.is_finite()) {
        return Err("load: a value is not finite".into());
    }
    for (index, robot) in input.robots.iter().enumerate() {
        check_robot(index, robot, m)?;
    }
    Ok(())
}

/// Checks robot `index`'s sizes against each other and the `m` load
/// components, and its values.
fn check_robot(index: usize, robot: &Robot, m: usize) -> Result<(), String> {
    let n = robot.torque.len();
    let at = |what: &str| format!("robots[{index}].{what}");
    if !(1..=MAX_JOINTS).contains(&n) {
        return Err(format!(
            "{}: {n} joints; expected 1 to {MAX_JOINTS}",
            at("torque")
        ));
    }
    if robot.bounds.len() != n {
        return Err(format!(
            "{}: {} entries for {n} joints",
            at("bounds"),
            robot.bounds.len()
        ));
    }
    if robot.jacobian.len() != m || robot.jacobian.iter().any(|row| row.len() != n) {
        return Err(format!(
            "{}: expected {m} rows (one per load component) of {n} columns",
            at("jacobian")
        ));
    }
    if let Some(b) = robot.bounds.iter().find(|b| !(b.is_finite() && **b > 0.0)) {
        return Err(format!("{}: {b} is not a positive bound", at("bounds")));
    }
    let finite = robot
        .torque
        .iter()
        .chain(robot.jacobian.iter().flatten())
        .all(|x| x.is_finite());
    if !finite {
        return Err(format!(
            "robots[{index}]: a torque or Jacobian entry is not finite"
        ));
    }
    Ok(())
}

fn padded<const K: usize>(input: &Input) -> Problem<f64, K, MAX_JOINTS, MAX_LOAD> {
    let mut problem = Problem {
        jacobians: [[[0.0; MAX_JOINTS]; MAX_LOAD]; K],
        torques: [[0.0; MAX_JOINTS]; K],
        bounds: [[1.0; MAX_JOINTS]; K],
        load: [0.0; MAX_LOAD],
    };
    problem.load[..input.load.len()].copy_from_slice(&input.load);
    for (k, robot) in input.robots.iter().enumerate().take(K) {
        let n = robot.torque.len();
        problem.torques[k][..n].copy_from_slice(&robot.torque);
        problem.bounds[k][..n].copy_from_slice(&robot.bounds);
        for (j, row) in robot.jacobian.iter().enumerate() {
            problem.jacobians[k][j][..n].copy_from_slice(row);
        }
    }
    problem
}

/// Solves with K robots and reports the unpadded result.
fn solve<const K: usize>(input: &Input) -> Result<serde_json::Value, String> {
    let problem = padded::<K>(input);
    let settings = Settings {
        p: input.p,
        epsilon: input.epsilon,
        mu: input.mu,
        tolerance: 1e-10,
        max_iterations: 100,
    };
    let solution = match input.method {
        Method::Newton => problem.newton(&settings, None),
        Method::LeastSquares => problem.least_squares(),
        Method::Scalar => {
            let two = Problem::<f64, 2, MAX_JOINTS, MAX_LOAD> {
                jacobians: [problem.jacobians[0], problem.jacobians[1]],
                torques: [problem.torques[0], problem.torques[1]],
                bounds: [problem.bounds[0], problem.bounds[1]],
                load: problem.load,
            };
            return two
                .scalar(input.p, None, 1e-12, 100)
                .map_err(explain)
                .and_then(|s| report(input, &s));
        }
    };
    solution.map_err(explain).and_then(|s| report(input, &s))
}

/// The runtime's refusal in words (`check` has already refused what it
/// can see in the input itself).
fn explain(e: DistributionError) -> String {
    match e {
        DistributionError::NonFiniteOutput => "the distribution's shares or torques overflow \
            f64: expected a load, Jacobians and torques whose products J·f and torques, \
            divided by the bounds, stay finite (scale the units)"
            .into(),
        other => format!("the problem was refused: {other:?}"),
    }
}

fn report<const K: usize>(
    input: &Input,
    solution: &Solution<f64, K, MAX_JOINTS, MAX_LOAD>,
) -> Result<serde_json::Value, String> {
    let m = input.load.len();
    let p = if input.method == Method::LeastSquares {
        1
    } else {
        input.p
    };
    let lambda: Vec<Vec<f64>> = solution.lambda.iter().map(|l| l[..m].to_vec()).collect();
    let tau: Vec<Vec<f64>> = input
        .robots
        .iter()
        .zip(&solution.tau)
        .map(|(robot, t)| t[..robot.torque.len()].to_vec())
        .collect();
    let objective = objective(input, &tau, p);
    if !objective.is_finite() {
        return Err(format!(
            "the objective Σ τ̄^{{2p}} at the solution overflows f64 (|τ̄|∞ = {:e}, p = {p}): \
             expected a smaller p or torques nearer their bounds",
            solution.normalized_max
        ));
    }
    Ok(json!({
        "lambda": lambda,
        "tau": tau,
        "normalized_tau_inf": solution.normalized_max,
        "objective": objective,
        "iterations": solution.iterations,
        "converged": solution.converged,
        "admissible": solution.admissible(),
    }))
}

/// `Σ τ̄^{2p}` over every robot's joints.
fn objective(input: &Input, tau: &[Vec<f64>], p: u32) -> f64 {
    let robots = input.robots.iter().zip(tau);
    robots
        .flat_map(|(robot, t)| {
            let normalized = t.iter().zip(&robot.bounds).map(|(t, b)| t / b);
            normalized.map(|x| x.powi(2 * p as i32))
        })
        .sum()
}

pub fn run(args: &DistributeArgs) -> Result<(), String> {
    let path = args.problem.display();
    let text = std::fs::read_to_string(&args.problem).map_err(|e| format!("{path}: {e}"))?;
    let input: Input = serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
    check(&input).map_err(|e| format!("{path}: {e}"))?;
    let result = match input.robots.len() {
        2 => solve::<2>(&input),
        3 => solve::<3>(&input),
        4 => solve::<4>(&input),
        5 => solve::<5>(&input),
        _ => solve::<6>(&input),
    }
    .map_err(|e| format!("{path}: {e}"))?;
    if args.json {
        say!("{result}");
    } else {
        say!(
            "admissible: {}  |τ̄|∞ = {:.6}  iterations: {}",
            result["admissible"],
            result["normalized_tau_inf"],
            result["iterations"]
        );
        for (k, lambda) in result["lambda"]
            .as_array()
            .into_iter()
            .flatten()
            .enumerate()
        {
            say!("robot {}: λ = {lambda}  τ = {}", k + 1, result["tau"][k]);
        }
    }
    Ok(())
}

//! `dynreg identify` end to end: a log of the shipped PUMA 560 (with rotor
//! inertia, viscous and Coulomb friction) along an exciting trajectory,
//! torques from its Newton–Euler dynamics plus Gaussian noise of a
//! different level per joint, written as CSV; the identified base
//! parameters must match the true ones within their stated standard
//! deviations, the residuals the noise; a changed payload shows in the
//! nominal model's residuals; bad logs are clear errors.

// Joint loops over fixed-size arrays read as the formulas they build.
#![allow(clippy::needless_range_loop)]

use std::fmt::Write as _;

use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::{LoadOptions, Model, base_parameters, load_model, mimic};
use nalgebra::DVector;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use serde_json::Value;

mod common;

use common::{dynreg, model};

const NOISE: [f64; 6] = [1.0, 2.0, 0.5, 0.1, 0.1, 0.1];

fn puma() -> (String, Model) {
    let path = model("puma560.toml");
    let model = load_model(&path, &LoadOptions::default()).unwrap();
    (path, model)
}

/// A sum of five sines per joint (periods 20 s down to 4 s) and its rates.
fn exciting(t: f64) -> [[f64; 6]; 3] {
    let mut out = [[0.0; 6]; 3];
    for j in 0..6 {
        for k in 1..=5 {
            let w = 2.0 * std::f64::consts::PI * 0.05 * k as f64;
            let a = 0.9 / k as f64 * (1.0 + 0.1 * j as f64);
            let phase = 0.7 * (j * k) as f64;
            let (s, c) = (w * t + phase).sin_cos();
            out[0][j] += a * s;
            out[1][j] += a * w * c;
            out[2][j] -= a * w * w * s;
        }
    }
    out
}

/// The true parameters: the model's nominal ones with Coulomb friction.
fn true_theta(model: &Model, layout: ParamLayout) -> DVector<f64> {
    let mut theta = layout.nominal(model);
    for j in 0..model.nq() {
        theta[layout.drive_offset(model, j) + 2] = 3.0 + j as f64;
    }
    theta
}

/// A CSV log of `count` samples at `rate` Hz of `plant` under `theta`.
fn log(
    plant: &Model,
    layout: ParamLayout,
    theta: &DVector<f64>,
    count: usize,
    rate: f64,
    accelerations: bool,
) -> String {
    let names = plant.coordinate_names();
    let mut header = vec!["t".to_string()];
    let mut kinds = vec!["q", "qd"];
    if accelerations {
        kinds.push("qdd");
    }
    kinds.push("tau");
    for kind in kinds {
        header.extend(names.iter().map(|n| format!("{kind}_{n}")));
    }
    let mut text = header.join(",") + "\n";
    let mut rng = StdRng::seed_from_u64(13);
    for k in 0..count {
        let t = k as f64 / rate;
        let [q, qd, qdd] = exciting(t);
        let y = dynreg_codegen::regressor_recursive::regressor(
            plant,
            layout,
            &mimic::positions(plant, &q),
            &mimic::rates(plant, &qd),
            &mimic::rates(plant, &qdd),
        );
        let tau = y * theta;
        let _ = write!(text, "{t}");
        let mut fields: Vec<f64> = q.iter().chain(&qd).copied().collect();
        if accelerations {
            fields.extend(qdd);
        }
        fields
            .extend((0..6).map(|j| tau[j] + Normal::new(0.0, NOISE[j]).unwrap().sample(&mut rng)));
        for x in fields {
            let _ = write!(text, ",{x}");
        }
        text.push('\n');
    }
    text
}

fn identify_json(path: &str, log: &str, extra: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("log.csv");
    std::fs::write(&csv, log).unwrap();
    let mut args = vec![
        "identify",
        path,
        "--data",
        csv.to_str().unwrap(),
        "--drive",
        "--json",
    ];
    args.extend(extra);
    let (ok, out, err) = dynreg(&args);
    assert!(ok, "{err}");
    serde_json::from_str(&out).unwrap()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn identification_recovers_the_base_parameters_within_their_deviations() {
    let (path, model) = puma();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let theta = true_theta(&model, layout);
    let result = identify_json(&path, &log(&model, layout, &theta, 4000, 100.0, true), &[]);
    let base = base_parameters::base_parameters(&model, layout, 0).unwrap();
    let truth = base.theta(&theta);
    let estimate = numbers(&result["estimate"]);
    let std_dev = numbers(&result["std_dev"]);
    assert_eq!(estimate.len(), truth.len());
    let mut within_two = 0;
    let mut largest: f64 = 0.0;
    for k in 0..estimate.len() {
        let z = (estimate[k] - truth[k]) / std_dev[k];
        largest = largest.max(z.abs());
        assert!(
            z.abs() < 4.5,
            "{}: {} vs {} (σ {}, z {z})",
            result["param_names"][k],
            estimate[k],
            truth[k],
            std_dev[k]
        );
        within_two += usize::from(z.abs() < 2.0);
    }
    eprintln!(
        "{within_two} of {} base parameters within 2σ, largest |z| {largest:.2}",
        estimate.len()
    );
    // About 95 % of a Gaussian lies within 2σ.
    assert!(
        within_two as f64 >= 0.85 * estimate.len() as f64,
        "{within_two} of {}",
        estimate.len()
    );
    for (r, s) in numbers(&result["residual_rms_per_joint"]).iter().zip(NOISE) {
        assert!((r / s - 1.0).abs() < 0.1, "residual {r} against noise {s}");
    }
    assert_eq!(result["samples_used"], 4000);
}

#[test]
fn identification_from_positions_only_filters_and_differentiates() {
    let (path, model) = puma();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let theta = true_theta(&model, layout);
    let result = identify_json(
        &path,
        &log(&model, layout, &theta, 10_000, 500.0, false),
        &["--cutoff", "5"],
    );
    let truth = base_parameters::base_parameters(&model, layout, 0)
        .unwrap()
        .theta(&theta);
    let estimate = numbers(&result["estimate"]);
    let relative: Vec<f64> = numbers(&result["relative_std_pct"]);
    // Filtering bends the accelerations a little: the well-determined
    // parameters (σ below 0.5 %) within 2 %.
    let mut checked = 0;
    for k in (0..estimate.len()).filter(|&k| relative[k] < 0.5) {
        assert!(
            ((estimate[k] - truth[k]) / truth[k]).abs() < 0.02,
            "{}: {} vs {}",
            result["param_names"][k],
            estimate[k],
            truth[k]
        );
        checked += 1;
    }
    eprintln!(
        "{checked} of {} parameters with σ < 0.5 % within 2 %",
        estimate.len()
    );
    assert!(checked >= 8, "{checked}");
}

#[test]
fn a_changed_payload_shows_in_the_nominal_residuals() {
    let (path, model) = puma();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let nominal = layout.nominal(&model);
    let right = identify_json(
        &path,
        &log(&model, layout, &nominal, 2000, 100.0, true),
        &[],
    );
    let payload = dynreg_sim::plant::Payload {
        body: 5,
        com: [0.0, 0.0, 0.1],
        schedule: vec![],
        mass_spread_m: [0.0; 3],
    };
    let heavy = payload.added_to(&model, 3.0);
    let wrong = identify_json(
        &path,
        &log(&heavy, layout, &layout.nominal(&heavy), 2000, 100.0, true),
        &[],
    );
    let (r, w) = (
        numbers(&right["nominal_residual_rms_per_joint"]),
        numbers(&wrong["nominal_residual_rms_per_joint"]),
    );
    for j in 0..6 {
        assert!(
            r[j] < 1.1 * NOISE[j],
            "joint {j}: nominal residual {} against noise {}",
            r[j],
            NOISE[j]
        );
    }
    for j in [1, 2] {
        assert!(
            w[j] > 5.0 * NOISE[j],
            "joint {j}: the payload is not visible: {}",
            w[j]
        );
    }
    // The fit itself absorbs the payload: its residuals stay at the noise.
    for (f, s) in numbers(&wrong["residual_rms_per_joint"]).iter().zip(NOISE) {
        assert!(f / s < 1.1);
    }
}

/// `--physical`: from a log of a realisable PUMA (the table's inconsistent
/// links 1 and 3 made consistent), every estimated body is realisable
/// (pseudo-inertia positive semidefinite to rounding: where the noisy data
/// favours an unrealisable body the estimate sits on the boundary), the fit
/// is as good as the unconstrained one, and its base combinations agree
/// with the unconstrained estimate within its deviations.
#[test]
fn physical_identification_stays_realisable_and_fits() {
    use dynreg_codegen::physical_identification::{
        log_cholesky_from_theta, theta_from_log_cholesky,
    };
    let (path, model) = puma();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let mut theta = true_theta(&model, layout);
    for b in 0..6 {
        let body = theta_from_log_cholesky(&log_cholesky_from_theta(
            &theta.as_slice()[10 * b..10 * b + 10],
            1e-2,
        ));
        theta.rows_mut(10 * b, 10).copy_from_slice(&body);
    }
    let data = log(&model, layout, &theta, 2000, 100.0, true);
    let physical = identify_json(&path, &data, &["--physical"]);
    let base = identify_json(&path, &data, &[]);
    let free = identify_json(&path, &data, &["--params", "full"]);
    let unconstrained = numbers(&free["pseudo_inertia_min_eigenvalue"]);
    eprintln!("smallest pseudo-inertia eigenvalues: unconstrained {unconstrained:?}");
    // The same data fitted without the constraint gives unrealisable bodies.
    assert!(
        unconstrained.iter().filter(|&&e| e < -1e-3).count() >= 3,
        "{unconstrained:?}"
    );
    let eigenvalues = numbers(&physical["pseudo_inertia_min_eigenvalue"]);
    assert_eq!(eigenvalues.len(), 6);
    eprintln!("physically consistent {eigenvalues:?}");
    assert!(eigenvalues.iter().all(|&e| e > -1e-12), "{eigenvalues:?}");
    for (r, s) in numbers(&physical["residual_rms_per_joint"])
        .iter()
        .zip(NOISE)
    {
        assert!((r / s - 1.0).abs() < 0.1, "residual {r} against noise {s}");
    }
    let k = base_parameters::base_parameters(&model, layout, 0).unwrap();
    let projected = k.theta(&DVector::from_vec(numbers(&physical["estimate"])));
    let (estimate, std_dev) = (numbers(&base["estimate"]), numbers(&base["std_dev"]));
    for b in 0..estimate.len() {
        let z = (projected[b] - estimate[b]) / std_dev[b];
        assert!(
            z.abs() < 3.0,
            "{}: physical {} vs {} (σ {})",
            base["param_names"][b],
            projected[b],
            estimate[b],
            std_dev[b]
        );
    }
}

/// `--prior-weight`: a heavier prior trades fit for the nominal values.
/// On the convex problem the weighted misfit can only grow with μ (compare
/// the optimality of two weights), and does here, a hundredfold from 10⁻⁶
/// to 10²; weights that are not finite and positive are errors, and the
/// flag needs `--physical`.
#[test]
fn the_prior_weight_trades_fit_for_the_nominal_values() {
    let (path, model) = puma();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let data = log(
        &model,
        layout,
        &true_theta(&model, layout),
        1000,
        100.0,
        true,
    );
    // The rows' weights --physical uses: the weighted full fit's residuals.
    let noise =
        numbers(&identify_json(&path, &data, &["--params", "full"])["residual_rms_per_joint"]);
    let misfit = |weight: &str| {
        let fit = identify_json(&path, &data, &["--physical", "--prior-weight", weight]);
        numbers(&fit["residual_rms_per_joint"])
            .iter()
            .zip(&noise)
            .map(|(r, s)| (r / s).powi(2))
            .sum::<f64>()
    };
    let misfits: Vec<f64> = ["1e-6", "1e-2", "1e2"].iter().map(|w| misfit(w)).collect();
    assert!(
        misfits.windows(2).all(|m| m[1] >= m[0] * (1.0 - 1e-9)),
        "{misfits:?}"
    );
    assert!(misfits[2] > 100.0 * misfits[0], "{misfits:?}");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("log.csv");
    std::fs::write(&csv, &data).unwrap();
    let csv = csv.to_str().unwrap();
    for bad in ["0", "-1", "nan", "inf"] {
        let (ok, _, err) = dynreg(&[
            "identify",
            &path,
            "--data",
            csv,
            "--physical",
            "--prior-weight",
            bad,
        ]);
        assert!(!ok && err.contains("prior weight"), "{bad}: {err}");
    }
    let (ok, _, err) = dynreg(&["identify", &path, "--data", csv, "--prior-weight", "1e-3"]);
    assert!(!ok && err.contains("--physical"), "{err}");
}

#[test]
fn bad_logs_are_clear_errors() {
    let (path, model) = puma();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let good = log(&model, layout, &layout.nominal(&model), 200, 100.0, true);
    let dir = tempfile::tempdir().unwrap();
    let run = |text: &str| {
        let csv = dir.path().join("bad.csv");
        std::fs::write(&csv, text).unwrap();
        let (ok, _, err) = dynreg(&[
            "identify",
            &path,
            "--data",
            csv.to_str().unwrap(),
            "--drive",
        ]);
        assert!(!ok);
        err
    };
    let missing = good.replacen("tau_link3_joint", "torque3", 1);
    assert!(run(&missing).contains("no column 'tau_link3_joint'"));
    // The log with field `column` of line `line` replaced by `value`.
    let with_field = |line: usize, column: usize, value: &str| {
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[line] = lines[line]
            .split(',')
            .enumerate()
            .map(|(i, f)| if i == column { value } else { f })
            .collect::<Vec<_>>()
            .join(",");
        lines.join("\n")
    };
    let err = run(&with_field(5, 3, "nan"));
    assert!(
        err.contains("line 6") && err.contains("not a finite number"),
        "{err}"
    );
    let mut swapped: Vec<&str> = good.lines().collect();
    swapped.swap(3, 4);
    assert!(run(&swapped.join("\n")).contains("is not after"));
    let few: Vec<&str> = good.lines().take(4).collect();
    assert!(run(&few.join("\n")).contains("record more samples"));
    // Finite speeds whose regressor overflows: an error naming the sample,
    // not a hang in the SVD.
    let header: Vec<&str> = good.lines().next().unwrap().split(',').collect();
    let qd1 = header.iter().position(|h| *h == "qd_link1_joint").unwrap();
    let err = run(&with_field(3, qd1, "1e200"));
    assert!(
        err.contains("sample 2 (t = ") && err.contains("not finite or exceeds 1e120"),
        "{err}"
    );
    // Every joint held still: nothing but gravity is excited.
    let still: Vec<String> = good
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                return l.to_string();
            }
            l.split(',')
                .enumerate()
                .map(|(i, f)| {
                    if (1..=18).contains(&i) {
                        if i <= 6 { "0.3" } else { "0" }
                    } else {
                        f
                    }
                })
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let err = run(&still.join("\n"));
    assert!(
        err.contains("excites only") && err.contains("condition number"),
        "{err}"
    );
}

/// `dynreg excite` lowers the base regressor's condition number, and its
/// CSV is a log in `identify`'s format, whose zero torques `identify`
/// refuses until they are measured.
#[test]
fn excite_writes_an_identifiable_trajectory() {
    let (path, _) = puma();
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("excite.csv");
    let (ok, out, err) = dynreg(&[
        "excite",
        &path,
        "--iterations",
        "200",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let result: Value = serde_json::from_str(&out).unwrap();
    let (found, initial) = (
        result["condition_number"].as_f64().unwrap(),
        result["initial_condition_number"].as_f64().unwrap(),
    );
    assert!(found < 0.1 * initial, "{found} vs {initial}");
    let (ok, _, err) = dynreg(&[
        "identify",
        &path,
        "--data",
        csv.to_str().unwrap(),
        "--ordinary",
        "--json",
    ]);
    assert!(!ok);
    assert!(err.contains("every tau_ value is 0"), "{err}");
    // With torques filled in (the model's own), the log identifies.
    let text = std::fs::read_to_string(&csv).unwrap();
    let plant = load_model(&path, &LoadOptions::default()).unwrap();
    let filled = with_model_torques(&plant, &text);
    let fit = identify_json(&path, &filled, &["--ordinary"]);
    assert!(
        numbers(&fit["residual_rms_per_joint"])
            .iter()
            .all(|r| *r < 1e-9)
    );
}

/// `log` (a CSV with q_, qd_, qdd_ and tau_ columns) with its torques
/// replaced by the rigid-body torques of `plant` at its states.
fn with_model_torques(plant: &Model, log: &str) -> String {
    let layout = ParamLayout::new(ParamKind::Ten, false);
    let theta = layout.nominal(plant);
    let n = plant.nq();
    let mut lines = log.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let mut fields: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
        let state = |k: usize| fields[1 + k * n..1 + (k + 1) * n].to_vec();
        let y = dynreg_codegen::regressor_recursive::regressor(
            plant,
            layout,
            &state(0),
            &state(1),
            &state(2),
        );
        let tau = y * &theta;
        fields[1 + 3 * n..].copy_from_slice(tau.as_slice());
        let text: Vec<String> = fields.iter().map(f64::to_string).collect();
        out.push_str(&text.join(","));
        out.push('\n');
    }
    out
}

/// A noise-free log of `plant` under its nominal parameters along five
/// sines per joint (any number of joints), with accelerations.
fn noise_free_log(plant: &Model, layout: ParamLayout, count: usize) -> String {
    let names = plant.coordinate_names();
    let n = names.len();
    let mut text = String::from("t");
    for kind in ["q", "qd", "qdd", "tau"] {
        for name in &names {
            let _ = write!(text, ",{kind}_{name}");
        }
    }
    text.push('\n');
    let theta = layout.nominal(plant);
    for k in 0..count {
        let t = k as f64 / 50.0;
        let mut state = vec![vec![0.0; n]; 3];
        for j in 0..n {
            for h in 1..=5 {
                let w = 2.0 * std::f64::consts::PI * 0.05 * h as f64;
                let a = 0.8 / h as f64;
                let (s, c) = (w * t + 0.9 * (j * h) as f64).sin_cos();
                state[0][j] += a * s;
                state[1][j] += a * w * c;
                state[2][j] -= a * w * w * s;
            }
        }
        let y = dynreg_codegen::regressor_recursive::regressor(
            plant, layout, &state[0], &state[1], &state[2],
        );
        let tau = y * &theta;
        let _ = write!(text, "{t}");
        for x in state.iter().flatten().chain(tau.iter()) {
            let _ = write!(text, ",{x}");
        }
        text.push('\n');
    }
    text
}

/// Noise-free data determine the base parameters to rounding: ordinary
/// least squares on the PUMA's and the 7-DOF arm's own torques (drive
/// terms included) returns
/// `θ_b = K θ` of the nominal model to 1e-9 of its largest entry (the
/// solution through nalgebra's SVD is refined against its residual, since
/// that SVD sometimes reproduces its matrix to only 5e-10).
#[test]
fn noise_free_identification_returns_the_base_parameters() {
    for file in ["puma560.toml", "kuka_like_7dof.urdf"] {
        let path = model(file);
        let plant = load_model(&path, &LoadOptions::default()).unwrap();
        let layout = ParamLayout::new(ParamKind::Ten, true);
        let fit = identify_json(
            &path,
            &noise_free_log(&plant, layout, 1500),
            &["--ordinary"],
        );
        let base = base_parameters::base_parameters(&plant, layout, 0).unwrap();
        let truth = base.theta(&layout.nominal(&plant));
        let estimate = DVector::from_vec(numbers(&fit["estimate"]));
        assert_eq!(estimate.len(), truth.len(), "{file}");
        let error = (&estimate - &truth).amax() / truth.amax();
        assert!(error < 1e-9, "{file}: {error:e}");
    }
}

/// A realisable nominal model fits its own noise-free data exactly: the
/// consistent projection leaves realisable bodies as they are. (With every
/// eigenvalue raised to 1 % of the largest, as before 2026-12-22, the 7-DOF
/// arm's small wrist links were inflated and the fit kept residuals of up
/// to 0.056 N·m.)
#[test]
fn physical_identification_fits_a_realisable_model_exactly() {
    let path = model("kuka_like_7dof.urdf");
    let plant = load_model(&path, &LoadOptions::default()).unwrap();
    let layout = ParamLayout::new(ParamKind::Ten, true);
    let data = noise_free_log(&plant, layout, 1000);
    let physical = identify_json(&path, &data, &["--physical"]);
    let residuals = numbers(&physical["residual_rms_per_joint"]);
    assert!(residuals.iter().all(|r| *r < 1e-6), "{residuals:?}");
    let eigenvalues = numbers(&physical["pseudo_inertia_min_eigenvalue"]);
    assert!(eigenvalues.iter().all(|&e| e > 0.0), "{eigenvalues:?}");
    // The table says where undetermined parameters come from (not the
    // nominal values: the prior and the constraint put them there) and
    // prints each body's smallest pseudo-inertia eigenvalue.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("log.csv");
    std::fs::write(&csv, &data).unwrap();
    let args = [
        "identify",
        &path,
        "--data",
        csv.to_str().unwrap(),
        "--drive",
    ];
    let (ok, table, err) = dynreg(&[&args[..], &["--physical"]].concat());
    assert!(ok, "{err}");
    assert!(
        table.contains("(not determined: prior and consistency)"),
        "{table}"
    );
    assert!(!table.contains("(not determined: nominal)"), "{table}");
    assert!(
        table.contains("smallest pseudo-inertia eigenvalue per body: "),
        "{table}"
    );
    let (ok, table, err) = dynreg(&args);
    assert!(ok, "{err}");
    assert!(!table.contains("pseudo-inertia"), "{table}");
}

//! The `dynreg` command end to end: info, eval --json (shape and keys),
//! errors for bad input, generate --stats, and the case-study simulation's
//! summary.json.

use std::process::Command;

fn dynreg(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dynreg"))
        .args(args)
        .output()
        .expect("run dynreg");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn model(name: &str) -> String {
    format!("{}/../models/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn info_lists_joints_parameters_and_warnings() {
    let (ok, out, _) = dynreg(&["info", &model("puma560.toml")]);
    assert!(ok);
    assert!(
        out.contains("link2_joint")
            && out.contains("link6.Izz")
            && out.contains("triangle inequality"),
        "{out}"
    );
}

#[test]
fn eval_json_has_the_documented_shape() {
    let (ok, out, err) = dynreg(&[
        "eval",
        &model("puma560.urdf"),
        "--q",
        "0,-0.5,0.3,0,0.2,0",
        "--qd",
        "0.1,0,0,0,0,0",
        "--qdd",
        "1,0,0,0,0,-1",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["joint_names"].as_array().unwrap().len(), 6);
    assert_eq!(v["param_names10"].as_array().unwrap().len(), 60);
    assert_eq!(v["theta16"].as_array().unwrap().len(), 96);
    let state = &v["states"][0];
    assert_eq!(state["Y10"].as_array().unwrap().len(), 6);
    assert_eq!(state["Y10"][0].as_array().unwrap().len(), 60);
    assert_eq!(state["Y16"][0].as_array().unwrap().len(), 96);
    assert_eq!(state["H"].as_array().unwrap().len(), 6);
    let tau: Vec<f64> = state["tau"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let y = &state["Y10"];
    let theta: Vec<f64> = v["theta10"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for (i, t) in tau.iter().enumerate() {
        let yt: f64 = (0..60).map(|k| y[i][k].as_f64().unwrap() * theta[k]).sum();
        assert!((yt - t).abs() < 1e-9 * t.abs().max(1.0));
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let (ok, _, err) = dynreg(&[
        "eval",
        &model("puma560.toml"),
        "--q",
        "0,0",
        "--qd",
        "0,0",
        "--qdd",
        "0,0",
    ]);
    assert!(
        !ok && err.contains("q has 2 values; the model has 6 joints"),
        "{err}"
    );
    let (ok, _, err) = dynreg(&["info", "/nonexistent.urdf"]);
    assert!(!ok && err.contains("cannot be read"), "{err}");
    let (ok, _, err) = dynreg(&["info", &model("puma560.urdf"), "--lock", "elbow=1"]);
    assert!(!ok && err.contains("no moving joint 'elbow'"), "{err}");
    let (ok, _, err) = dynreg(&[
        "eval",
        &model("puma560.toml"),
        "--q",
        "0,0,0,0,0,nan",
        "--qd",
        "0,0,0,0,0,0",
        "--qdd",
        "0,0,0,0,0,0",
    ]);
    assert!(!ok && err.contains("non-finite"), "{err}");
}

#[test]
fn generate_stats_reports_operation_counts() {
    let (ok, out, err) = dynreg(&[
        "generate",
        &model("impedance_2dof.toml"),
        "--form",
        "closed",
        "--stats",
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("Closed form") && out.contains("mass_matrix:") && out.contains("dropped"),
        "{out}"
    );
}

#[test]
fn case_study_simulation_writes_summary_plots_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let (ok, stdout, err) = dynreg(&["simulate", "case-study-4dof", "--out", out]);
    assert!(ok, "{err}");
    assert!(stdout.contains("original_slotine_li"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["experiment"], "case-study-4dof");
    for name in ["modified_slotine_li", "original_slotine_li", "craig"] {
        let c = &summary["controllers"][name];
        let settle = c["settle_time_s"].as_f64().unwrap_or(f64::INFINITY);
        assert!(settle < 1.0, "{name} settles at {settle}");
        let m4 = c["final_estimates"]["m4"].as_f64().unwrap();
        assert!((m4 - 1.0).abs() < 0.05, "{name}: m4 {m4}");
        assert!(c["rms_error_after_1s_rad"].as_f64().unwrap() < 0.01);
    }
    assert!(dir.path().join("errors_error.svg").exists() && dir.path().join("trace.csv").exists());
}

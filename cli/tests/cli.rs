//! The `dynreg` command end to end: info, eval --json (shape and keys),
//! errors for bad input, generate --stats, and the case-study simulation's
//! summary.json.

mod common;

use common::{dynreg, model};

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
    // τ = H q̈ + C q̇ + g with the printed C.
    let entry = |name: &str, i: usize, j: usize| state[name][i][j].as_f64().unwrap();
    let (qd, qdd) = (
        [0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, -1.0],
    );
    for (i, t) in tau.iter().enumerate() {
        let sum: f64 = (0..6)
            .map(|j| entry("H", i, j) * qdd[j] + entry("C", i, j) * qd[j])
            .sum::<f64>()
            + state["g"][i].as_f64().unwrap();
        assert!(
            (sum - t).abs() < 1e-9 * t.abs().max(1.0),
            "row {i}: {sum} vs {t}"
        );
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
fn generate_lang_c_writes_header_and_source_and_needs_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let arm = model("impedance_2dof.toml");
    let (ok, _, err) = dynreg(&[
        "generate", &arm, "--lang", "c", "--out", out, "--name", "arm",
    ]);
    assert!(ok, "{err}");
    let header = std::fs::read_to_string(dir.path().join("arm.h")).unwrap();
    let source = std::fs::read_to_string(dir.path().join("arm.c")).unwrap();
    assert!(header.contains("#define ARM_DOF 2") && header.contains("void arm_regressor("));
    assert!(source.contains("#include \"arm.h\"") && source.contains("void arm_tool_jacobian("));
    let (ok, _, err) = dynreg(&["generate", &arm, "--lang", "c"]);
    assert!(!ok && err.contains("--out DIR"), "{err}");
    let (ok, _, err) = dynreg(&[
        "generate", &arm, "--lang", "c", "--out", out, "--name", "double",
    ]);
    assert!(!ok && err.contains("C keyword"), "{err}");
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

const BODY: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

/// A one-joint URDF (inverted limits) with the given robot name, axis and
/// link mass, written into `dir`.
fn one_joint(dir: &std::path::Path, file: &str, robot: &str, axis: &str, mass: &str) -> String {
    let text = format!(
        r#"<robot name="{robot}"><link name="base"/><link name="a"><inertial><origin xyz="0.2 0 0"/><mass value="{mass}"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<joint name="j" type="revolute"><parent link="base"/><child link="a"/><axis xyz="{axis}"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint></robot>"#
    );
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn negative_leading_values_are_values() {
    let (ok, out, err) = dynreg(&[
        "eval",
        &model("puma560.urdf"),
        "--q",
        "-0.1,-0.2,0,0,0,0",
        "--qd",
        "-1,0,0,0,0,0",
        "--qdd",
        "-0.5,0,0,0,0,0",
        "--gravity",
        "-9.81,0,0",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["states"][0]["q"][1], -0.2);
    for noise in ["-1", "nan", "inf", "1e300"] {
        let (ok, _, err) = dynreg(&["simulate", "puma-payload", "--noise", noise]);
        assert!(!ok && err.contains("not a noise level"), "{noise}: {err}");
    }
}

#[test]
fn papercuts_give_clear_messages() {
    let dir = tempfile::tempdir().unwrap();
    let puma = model("puma560.urdf");
    let (ok, _, err) = dynreg(&[
        "info",
        &puma,
        "--lock",
        "link1_joint=0",
        "--lock",
        "link1_joint=1",
    ]);
    assert!(!ok && err.contains("locked twice"), "{err}");
    // Control characters in names are escaped; inverted limits warn.
    let hostile = one_joint(
        dir.path(),
        "ctl.urdf",
        "evil&#133;&#10;name\u{202e}",
        "0 0 1",
        "1",
    );
    let (ok, out, err) = dynreg(&["info", &hostile]);
    assert!(ok, "{err}");
    assert!(out.contains("evil\\u{85}\\u{a}name\\u{202e}"), "{out}");
    assert!(out.contains("is inverted"), "{out}");
    let dh = std::fs::read_to_string(model("impedance_2dof.toml")).unwrap();
    let (_, rest) = dh.split_once("\nconvention").unwrap();
    let escape = dir.path().join("esc.toml");
    std::fs::write(
        &escape,
        format!("name = \"x\\u001b[2Jy\"\nconvention{rest}"),
    )
    .unwrap();
    let (ok, out, err) = dynreg(&["info", escape.to_str().unwrap()]);
    assert!(
        ok && out.contains("x\\u{1b}[2Jy") && !out.contains('\u{1b}'),
        "{out}{err}"
    );
    // --crate refuses a directory it did not write, naming it.
    let theirs = dir.path().join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("Cargo.toml"), "[package]\n").unwrap();
    let (ok, _, err) = dynreg(&["generate", &puma, "--crate", theirs.to_str().unwrap()]);
    assert!(
        !ok && err.contains("--force") && err.contains("theirs"),
        "{err}"
    );
    let file = dir.path().join("a_file");
    std::fs::write(&file, "").unwrap();
    let (ok, _, err) = dynreg(&["generate", &puma, "--crate", file.to_str().unwrap()]);
    assert!(!ok && err.contains("a_file"), "{err}");
    // The crate is named after the file stem, or --name.
    let (ok, _, err) = dynreg(&[
        "generate",
        &puma,
        "--crate",
        dir.path().join("c").to_str().unwrap(),
    ]);
    assert!(ok && err.contains("puma560-dynamics"), "{err}");
    let (ok, _, err) = dynreg(&[
        "generate",
        &puma,
        "--name",
        "9x",
        "--crate",
        dir.path().join("d").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("not a usable module name"), "{err}");
}

#[test]
fn numeric_edge_cases() {
    let dir = tempfile::tempdir().unwrap();
    let state = ["--q", "0.3", "--qd", "0.5", "--qdd", "1", "--json"];
    // Huge and tiny axes are directions; the zero axis is an error.
    for axis in ["1e308 1e308 0", "1e-200 1e-200 0"] {
        let path = one_joint(dir.path(), "axis.urdf", "r", axis, "1");
        let (ok, out, err) = dynreg(&[&["eval", &path][..], &state[..]].concat());
        assert!(ok, "{axis}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(v["states"][0]["tau"][0].as_f64().unwrap().is_finite());
    }
    let path = one_joint(dir.path(), "zero.urdf", "r", "0 0 0", "1");
    let (ok, _, err) = dynreg(&["info", &path]);
    assert!(!ok && err.contains("zero vector"), "{err}");
    // A mass too large for f64 arithmetic: an error naming the state.
    let path = one_joint(dir.path(), "huge.urdf", "r", "0 0 1", "1e308");
    let (ok, out, err) = dynreg(&[&["eval", &path][..], &state[..]].concat());
    assert!(
        !ok && err.contains("state 0") && err.contains("not finite"),
        "{err}"
    );
    assert!(!out.contains("null"), "{out}");
}

/// Finite lengths whose regressor overflows f64: every command that needs
/// the base parameters says so instead of panicking or looping in an SVD.
#[test]
fn oversized_geometry_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let text = r#"<robot name="far"><link name="base"/>
<link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1e200 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let path = dir.path().join("far.urdf");
    std::fs::write(&path, text).unwrap();
    let path = path.to_str().unwrap();
    for command in [
        &["info", path, "--base"][..],
        &["excite", path],
        &["generate", path, "--params", "base", "--stats"],
    ] {
        let (ok, _, err) = dynreg(command);
        assert!(
            !ok && err.contains("model 'far'")
                && err.contains("not finite")
                && err.contains("expected a robot's dimensions")
                && !err.contains("panicked"),
            "{command:?}: {err}"
        );
    }
}

/// Search and sweep sizes beyond their ranges, and a split into functions of
/// no statements, are refused before any work.
#[test]
fn runaway_sizes_are_refused() {
    let puma = model("puma560.toml");
    for (args, range) in [
        (&["excite", &puma, "--harmonics", "1000000"][..], "1..=50"),
        (&["excite", &puma, "--samples", "100000000"], "1..=20000"),
        (&["excite", &puma, "--iterations", "0"], "1..=100000"),
        (&["scale", "--max-dof", "5000"], "1..=1000"),
        (
            &["generate", &puma, "--max-statements", "0"],
            "0 is not in 1..",
        ),
    ] {
        let (ok, _, err) = dynreg(args);
        assert!(!ok && err.contains(range), "{args:?}: {err}");
    }
}

#[test]
fn deep_and_huge_inputs_fail_fast() {
    let dir = tempfile::tempdir().unwrap();
    let deep = dir.path().join("deep.urdf");
    let d = 200_000;
    std::fs::write(
        &deep,
        format!(
            "<robot name=\"x\">{}{}</robot>",
            "<a>".repeat(d),
            "</a>".repeat(d)
        ),
    )
    .unwrap();
    let (ok, _, err) = dynreg(&["info", deep.to_str().unwrap()]);
    assert!(
        !ok && err.contains("nested 65 elements deep") && err.contains("line 1"),
        "{err}"
    );
    let mut text = String::from(r#"<robot name="long"><link name="l0"/>"#);
    for k in 1..=10_000 {
        text += &format!(
            r#"<link name="l{k}">{BODY}</link><joint name="j{k}" type="continuous"><parent link="l{}"/><child link="l{k}"/><axis xyz="0 0 1"/></joint>"#,
            k - 1
        );
    }
    text += "</robot>";
    let long = dir.path().join("long.urdf");
    std::fs::write(&long, text).unwrap();
    let (ok, _, err) = dynreg(&[
        "eval",
        long.to_str().unwrap(),
        "--q",
        "0",
        "--qd",
        "0",
        "--qdd",
        "0",
    ]);
    assert!(
        !ok && err.contains("10000 moving joints") && err.contains("at most 1000"),
        "{err}"
    );
}

fn problem_file(dir: &tempfile::TempDir, name: &str, json: &serde_json::Value) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, json.to_string()).unwrap();
    path.display().to_string()
}

/// `distribute`: the documented output keys, Σλ = e, τ = p + Jᵀ diag(f) λ
/// recomputed here from the output, the 2p-norm solution no worse in
/// |τ̄|∞ than least squares' by more than [4.29]'s factor, and clear errors.
#[test]
fn distribute_solves_and_checks_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let robots = serde_json::json!([
        {"jacobian": [[1.0, 0.5, 0.2], [0.3, 1.0, 0.4]], "torque": [10.0, -5.0, 2.0], "bounds": [80.0, 60.0, 30.0]},
        {"jacobian": [[0.8, 0.2], [0.1, 0.9]], "torque": [3.0, 4.0], "bounds": [70.0, 50.0]},
        {"jacobian": [[0.5, 0.5], [0.5, -0.5]], "torque": [0.0, 1.0], "bounds": [40.0, 40.0]}
    ]);
    let load = [60.0, -45.0];
    let mut results = Vec::new();
    for method in ["newton", "least-squares"] {
        let input = serde_json::json!({"p": 6, "method": method, "load": load, "robots": robots});
        let (ok, out, err) = dynreg(&[
            "distribute",
            &problem_file(&dir, "p.json", &input),
            "--json",
        ]);
        assert!(ok, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        for key in [
            "lambda",
            "tau",
            "normalized_tau_inf",
            "objective",
            "iterations",
            "admissible",
        ] {
            assert!(v.get(key).is_some(), "{key} missing: {v}");
        }
        for j in 0..2 {
            let total: f64 = (0..3).map(|k| v["lambda"][k][j].as_f64().unwrap()).sum();
            assert!((total - 1.0).abs() < 1e-12);
        }
        for k in 0..3 {
            let n = robots[k]["torque"].as_array().unwrap().len();
            for i in 0..n {
                let push: f64 = (0..2)
                    .map(|j| {
                        robots[k]["jacobian"][j][i].as_f64().unwrap()
                            * load[j]
                            * v["lambda"][k][j].as_f64().unwrap()
                    })
                    .sum();
                let tau = robots[k]["torque"][i].as_f64().unwrap() + push;
                assert!((tau - v["tau"][k][i].as_f64().unwrap()).abs() < 1e-9);
            }
        }
        results.push(v["normalized_tau_inf"].as_f64().unwrap());
    }
    assert!(
        results[0] <= results[1] * 7f64.powf(1.0 / 12.0) * (1.0 + 1e-9),
        "{results:?}"
    );
    for (input, expected) in [
        (
            serde_json::json!({"load": [1.0], "robots": [robots[0]]}),
            "robots: 1",
        ),
        (
            serde_json::json!({"load": load, "robots": [robots[0], {"jacobian": [[1.0]], "torque": [0.0, 1.0], "bounds": [1.0, 1.0]}]}),
            "robots[1].jacobian",
        ),
        (
            serde_json::json!({"load": load, "robots": [robots[0], {"jacobian": [[1.0, 0.0], [0.0, 1.0]], "torque": [0.0, 1.0], "bounds": [1.0, -2.0]}]}),
            "not a positive bound",
        ),
        (
            serde_json::json!({"method": "scalar", "load": load, "robots": robots}),
            "for 2 robots",
        ),
        (
            serde_json::json!({"method": "simplex", "load": load, "robots": robots}),
            "unknown variant",
        ),
        (
            serde_json::json!({"load": [1e308, 1e308], "robots": [
                {"jacobian": [[1.0], [1.0]], "torque": [0.0], "bounds": [1e-308]},
                {"jacobian": [[1.0], [1.0]], "torque": [0.0], "bounds": [1e-308]}]}),
            "shares or torques overflow f64",
        ),
        (
            serde_json::json!({"load": [1e30, 1.0], "robots": [
                {"jacobian": [[1.0], [1.0]], "torque": [0.0], "bounds": [1.0]},
                {"jacobian": [[1.0], [1.0]], "torque": [0.0], "bounds": [1.0]}]}),
            "objective Σ τ̄^{2p} at the solution overflows f64",
        ),
    ] {
        let (ok, _, err) = dynreg(&["distribute", &problem_file(&dir, "bad.json", &input)]);
        assert!(
            !ok && err.contains(expected) && err.contains("bad.json"),
            "{expected}: {err}"
        );
    }
}

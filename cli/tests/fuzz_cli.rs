//! Fuzzing of the `dynreg` command's argument, state and log parsing:
//! argument vectors built from a dictionary of subcommands, flags and
//! awkward values, mutated `--states` files, mutated `identify --data` CSV
//! logs and mutated `distribute` problems never panic (exit 101 or
//! "panicked") and always end. Bounded in CI; `cargo test -p dynreg-cli --test fuzz_cli --
//! --ignored` runs the long version.

use std::process::Command;

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn model(name: &str) -> String {
    format!("{}/../models/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn words() -> Vec<String> {
    let mut words: Vec<String> = [
        "info",
        "eval",
        "generate",
        "--q",
        "--qd",
        "--qdd",
        "--states",
        "--json",
        "--drive",
        "--lock",
        "--separate",
        "--gravity",
        "--stats",
        "--form",
        "closed",
        "recursive",
        "--columns",
        "reduced",
        "--params",
        "16",
        "10",
        "--scalar",
        "f32",
        "--name",
        "--size-budget",
        "--max-statements",
        "-0.1,-0.2,0,0,0,0",
        "0,0,0,0,0,0",
        "1,2",
        "nan",
        "inf",
        "-1e999",
        "",
        "=",
        "link1_joint=0",
        "link1_joint=nan",
        "ghost=1",
        "-",
        "--",
        "-9.81,0,0",
        "0,0",
        "999999999999",
        "\u{202e}",
        "\n",
        "/nonexistent",
        "/dev/null",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    words.extend(["puma560.urdf", "puma560.toml", "impedance_2dof.toml"].map(model));
    words
}

/// The file a mutated input is written to, and the flag that reads it.
#[derive(Clone, Copy)]
enum InputFile {
    States,
    Log,
    Problem,
}

fn run(args: &[String], input: Option<(InputFile, &str)>) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let mut args = args.to_vec();
    if let Some((kind, text)) = input {
        let (name, flag) = match kind {
            InputFile::States => ("states.json", Some("--states")),
            InputFile::Log => ("log.csv", Some("--data")),
            InputFile::Problem => ("problem.json", None),
        };
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        args.extend(flag.map(String::from));
        args.push(path.to_string_lossy().into_owned());
    }
    // Keep generation small and write nothing outside the temporary directory.
    if args.iter().any(|a| a == "generate") {
        args.extend(["--size-budget".into(), "20000".into(), "--out".into()]);
        args.push(dir.path().join("out.rs").to_string_lossy().into_owned());
    }
    let out = Command::new(env!("CARGO_BIN_EXE_dynreg"))
        .args(&args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    prop_assert!(
        out.status.code() != Some(101) && !stderr.contains("panicked"),
        "dynreg {args:?} panicked: {stderr}"
    );
    Ok(())
}

fn fuzz_arguments(cases: u32) {
    let words = words();
    let strategy = prop::collection::vec(0..words.len(), 0..8);
    TestRunner::new(Config::with_cases(cases))
        .run(&strategy, |picks| {
            let args: Vec<String> = picks.iter().map(|&k| words[k].clone()).collect();
            run(&args, None)
        })
        .unwrap();
}

const STATES: &str = r#"[{"q": [0.1, -0.2, 0.3, 0, 0, 0], "qd": [0, 0, 0, 0, 0, 0], "qdd": [1, 0, 0, 0, 0, -1]}, {"q": [0, 0, 0, 0, 0, 0], "qd": [1, 1, 1, 1, 1, 1], "qdd": [0, 0, 0, 0, 0, 0]}]"#;

/// `text` with up to five random byte edits: deletions, insertions and
/// replacements by characters the format gives meaning to.
fn mutate(text: &str, edits: &[(usize, u8, u8)], alphabet: &[u8]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, op, byte) in edits {
        let at = at % bytes.len().max(1);
        match op % 3 {
            0 if !bytes.is_empty() => {
                bytes.remove(at);
            }
            1 => bytes.insert(at, byte),
            _ if !bytes.is_empty() => bytes[at] = alphabet[usize::from(byte) % alphabet.len()],
            _ => {}
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn edits() -> impl Strategy<Value = Vec<(usize, u8, u8)>> {
    prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..6)
}

fn fuzz_states(cases: u32) {
    TestRunner::new(Config::with_cases(cases))
        .run(&edits(), |edits| {
            let text = mutate(STATES, &edits, b"[]{},:\"-e.0129 nqa");
            run(
                &["eval".into(), model("puma560.urdf"), "--json".into()],
                Some((InputFile::States, &text)),
            )
        })
        .unwrap();
}

/// A log of the impedance 2-DOF arm that `identify` accepts: 40 samples of
/// smooth motion (the torques need not be the model's for a parser test).
fn log() -> String {
    let mut text = String::from(
        "t,q_link1_joint,q_link2_joint,qd_link1_joint,qd_link2_joint,\
         qdd_link1_joint,qdd_link2_joint,tau_link1_joint,tau_link2_joint\n",
    );
    for k in 0..40 {
        let t = 0.01 * f64::from(k);
        let (a, b) = (1.3 * t, 2.1 * t + 0.4);
        let row = [
            t,
            a.sin(),
            b.sin(),
            1.3 * a.cos(),
            2.1 * b.cos(),
            -1.69 * a.sin(),
            -4.41 * b.sin(),
            3.0 * a.cos() + 0.5 * b.sin(),
            b.cos() - 0.2 * a.sin(),
        ];
        let cells: Vec<String> = row.iter().map(|v| format!("{v:.6}")).collect();
        text += &(cells.join(",") + "\n");
    }
    text
}

fn fuzz_logs(cases: u32) {
    let log = log();
    let flags = [
        vec![],
        vec!["--json"],
        vec!["--params", "full"],
        vec!["--physical"],
        vec!["--physical", "--prior-weight", "1e3"],
    ];
    let strategy = (edits(), 0..flags.len());
    TestRunner::new(Config::with_cases(cases))
        .run(&strategy, |(edits, pick)| {
            let text = mutate(&log, &edits, b",\n\r-e.0129 ntaqd_\"");
            let mut args = vec!["identify".to_string(), model("impedance_2dof.toml")];
            args.extend(flags[pick].iter().map(|f| f.to_string()));
            run(&args, Some((InputFile::Log, &text)))
        })
        .unwrap();
}

/// Three robots sharing a 2-D load, as `distribute`'s own test has them.
const PROBLEM: &str = r#"{"p": 6, "method": "newton", "load": [60.0, -45.0], "robots": [
{"jacobian": [[1.0, 0.5, 0.2], [0.3, 1.0, 0.4]], "torque": [10.0, -5.0, 2.0], "bounds": [80.0, 60.0, 30.0]},
{"jacobian": [[0.8, 0.2], [0.1, 0.9]], "torque": [3.0, 4.0], "bounds": [70.0, 50.0]},
{"jacobian": [[0.5, 0.5], [0.5, -0.5]], "torque": [0.0, 1.0], "bounds": [40.0, 40.0]}]}"#;

fn fuzz_problems(cases: u32) {
    let methods = ["newton", "scalar", "least-squares"];
    let strategy = (edits(), 0..methods.len());
    TestRunner::new(Config::with_cases(cases))
        .run(&strategy, |(edits, pick)| {
            let problem = PROBLEM.replace("newton", methods[pick]);
            let text = mutate(&problem, &edits, b"[]{},:\"-e.0129 pmu");
            run(
                &["distribute".into(), "--json".into()],
                Some((InputFile::Problem, &text)),
            )
        })
        .unwrap();
}

#[test]
fn the_unmutated_log_identifies() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.csv");
    std::fs::write(&path, log()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dynreg"))
        .args(["identify", &model("impedance_2dof.toml"), "--data"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn arguments_never_panic() {
    fuzz_arguments(120);
}

#[test]
fn state_files_never_panic() {
    fuzz_states(80);
}

#[test]
fn identification_logs_never_panic() {
    fuzz_logs(60);
}

#[test]
fn distribution_problems_never_panic() {
    fuzz_problems(60);
}

#[test]
#[ignore = "long fuzzing run: cargo test -p dynreg-cli --test fuzz_cli -- --ignored"]
fn arguments_and_files_never_panic_long() {
    fuzz_arguments(5000);
    fuzz_states(5000);
    fuzz_logs(2000);
    fuzz_problems(2000);
}

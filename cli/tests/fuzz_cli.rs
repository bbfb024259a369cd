//! Fuzzing of the `dynreg` command's argument and state parsing: argument
//! vectors built from a dictionary of subcommands, flags and awkward values,
//! and mutated `--states` files, never panic (exit 101 or "panicked") and
//! always end. Bounded in CI; `cargo test -p dynreg-cli --test fuzz_cli --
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

fn run(args: &[String], states: Option<&str>) -> Result<(), TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    let mut args = args.to_vec();
    if let Some(text) = states {
        let path = dir.path().join("states.json");
        std::fs::write(&path, text).unwrap();
        args.extend(["--states".into(), path.to_string_lossy().into_owned()]);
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

fn fuzz_states(cases: u32) {
    let strategy = prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..6);
    TestRunner::new(Config::with_cases(cases))
        .run(&strategy, |edits| {
            let mut bytes = STATES.as_bytes().to_vec();
            for (at, op, byte) in edits {
                let at = at % bytes.len().max(1);
                match op % 3 {
                    0 if !bytes.is_empty() => {
                        bytes.remove(at);
                    }
                    1 => bytes.insert(at, byte),
                    _ if !bytes.is_empty() => {
                        bytes[at] = b"[]{},:\"-e.0129 nqa"[usize::from(byte) % 18]
                    }
                    _ => {}
                }
            }
            let text = String::from_utf8_lossy(&bytes).into_owned();
            run(
                &["eval".into(), model("puma560.urdf"), "--json".into()],
                Some(&text),
            )
        })
        .unwrap();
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
#[ignore = "long fuzzing run: cargo test -p dynreg-cli --test fuzz_cli -- --ignored"]
fn arguments_and_states_never_panic_long() {
    fuzz_arguments(5000);
    fuzz_states(5000);
}

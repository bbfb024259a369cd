//! `dynreg_codegen::standalone` writes a complete no_std crate for a random
//! URDF; it is built offline with cargo (through a small checker binary that
//! depends on it) and its output compared with the generic regressor.

mod common;

use common::*;
use dynreg_codegen::generate::GenerateOptions;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::standalone::{CrateTarget, write_crate};
use dynreg_codegen::{ScalarType, rnea};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

#[test]
fn standalone_crate_builds_offline_and_matches_generic() {
    let mut runner = TestRunner::new_with_rng(
        Config::default(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[42; 32]),
    );
    let (_, model) = urdf_model_strategy(6)
        .prop_filter("at least 3 DOF", |(_, m)| m.dof() >= 3)
        .new_tree(&mut runner)
        .unwrap()
        .current();
    let model = model.rigid_only();
    let n = model.dof();
    let dir = tempfile::tempdir().unwrap();
    let crate_dir = dir.path().join("robot");
    // A small statement limit so the split into part functions is built and checked too.
    let options = GenerateOptions {
        scalar: ScalarType::F64,
        params: ParamKind::Ten,
        max_statements_per_fn: 150,
        ..GenerateOptions::default()
    };
    let target = CrateTarget {
        dir: &crate_dir,
        module: Some("robot"),
        force: false,
    };
    let (name, _) = write_crate(&model, &options, target).unwrap();
    let manifest = std::fs::read_to_string(crate_dir.join("Cargo.toml")).unwrap();
    let parsed: toml::Table = manifest.parse().unwrap();
    assert_eq!(
        parsed["dependencies"]
            .as_table()
            .unwrap()
            .keys()
            .collect::<Vec<_>>(),
        ["libm"],
        "only libm: {manifest}"
    );
    let lib_rs = std::fs::read_to_string(crate_dir.join("src/lib.rs")).unwrap();
    assert!(lib_rs.contains("#![no_std]"));
    assert!(
        lib_rs.contains("fn regressor_with_trig_part1("),
        "the regressor was not split"
    );

    let cases = states(n, 50, 17);
    let checker = dir.path().join("checker");
    std::fs::create_dir_all(checker.join("src")).unwrap();
    std::fs::write(
        checker.join("Cargo.toml"),
        format!("[package]\nname = \"checker\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n[dependencies]\nrobot = {{ package = \"{name}\", path = \"../robot\" }}\n\n[workspace]\n"),
    )
    .unwrap();
    let literal = |v: &[f64]| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let states_src: Vec<String> = cases
        .iter()
        .map(|(q, qd, qdd)| format!("({}, {}, {})", literal(q), literal(qd), literal(qdd)))
        .collect();
    std::fs::write(
        checker.join("src/main.rs"),
        format!(
            "use robot::*;\nconst STATES: [([f64; DOF], [f64; DOF], [f64; DOF]); {}] = [{}];\n\
             fn main() {{\n  for (q, qd, qdd) in STATES.iter() {{\n    let mut y = [[0.0; NUM_PARAMS]; DOF];\n    regressor(q, qd, qdd, &mut y);\n\
             let mut tau = [0.0; DOF];\n    inverse_dynamics(q, qd, qdd, &THETA_NOMINAL, &mut tau);\n\
             for row in y.iter() {{ for v in row.iter() {{ print!(\"{{v:?}} \"); }} }}\n    for v in tau.iter() {{ print!(\"{{v:?}} \"); }}\n    println!();\n  }}\n}}\n",
            cases.len(),
            states_src.join(",\n")
        ),
    )
    .unwrap();
    let stdout = cargo_offline(
        &["run"],
        &checker.join("Cargo.toml"),
        &dir.path().join("target"),
    );
    let layout = ParamLayout::new(ParamKind::Ten, false);
    for ((q, qd, qdd), line) in cases.iter().zip(stdout.lines()) {
        let values: Vec<f64> = line
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let p = layout.count(&model);
        let generic = regressor(&model, layout, q, qd, qdd);
        let row_major: Vec<f64> = (0..n)
            .flat_map(|i| (0..p).map(move |k| (i, k)))
            .map(|(i, k)| generic[(i, k)])
            .collect();
        assert!(rel_err_slice(&values[..n * p], &row_major) < 1e-12);
        let tau = rnea::inverse_dynamics(&model, q, qd, qdd);
        assert!(rel_err_slice(&values[n * p..], tau.as_slice()) < 1e-12);
    }
    assert_eq!(stdout.lines().count(), cases.len());
}

//! The §4.3.4 load-distribution experiment against the thesis's statements
//! (with the differences of docs/reproduction.md): the 2p-norm distribution
//! stays admissible where least squares does not, Newton needs a few
//! iterations per sample when warm started, the scalar search about three,
//! and the 2p-norm optimum is within [4.29]'s factor of the LP optimum.

use dynreg_sim::experiments::load_distribution::LoadDistribution;
use serde_json::Value;

#[test]
fn load_distribution_reproduces_the_thesis() {
    let dir = tempfile::tempdir().unwrap();
    LoadDistribution::default().run(dir.path()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    let method = |name: &str| summary["methods"][name].clone();
    let number = |v: &Value, key: &str| v[key].as_f64().unwrap_or_else(|| panic!("{key}: {v}"));
    let small = method("algorithm_4_1_small_epsilon");
    assert_eq!(number(&small, "admissible_fraction"), 1.0, "{small}");
    let least_squares = method("least_squares");
    assert!(
        number(&least_squares, "admissible_fraction") < 0.9,
        "{least_squares}"
    );
    assert_eq!(
        number(&method("algorithm_4_1_three_arms"), "admissible_fraction"),
        1.0
    );
    assert!(number(&small["iterations"], "mean") < 5.0);
    assert!(number(&method("algorithm_4_2")["iterations"], "mean") < 4.0);
    // [4.29] with 6 normalised torques and p = 6, where the load matters.
    let bound = 6f64.powf(1.0 / 12.0);
    assert!(number(&small["optimality_gap_vs_lp"], "max_where_loaded") <= bound * (1.0 + 1e-6));
    assert!(
        number(&method("equal_split"), "max_normalized_torque")
            > number(&small, "max_normalized_torque")
    );
    for name in ["normalized_torque.svg", "lambda.svg", "iterations.svg"] {
        assert!(dir.path().join(name).exists(), "{name}");
    }
}

/// The non-planar case: Newton needs two or three iterations per sample
/// (its first sample included), the 2p-norm optimum is within [4.29]'s
/// factor of the LP optimum; `H + μ·1` converges more slowly.
#[test]
fn load_distribution_3d_converges_in_a_few_iterations() {
    use dynreg_sim::experiments::load_distribution_3d::LoadDistribution3d;
    let dir = tempfile::tempdir().unwrap();
    LoadDistribution3d::default().run(dir.path()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
    let summary: Value = serde_json::from_str(&text).unwrap();
    let newton = &summary["methods"]["algorithm_4_1"];
    assert_eq!(newton["admissible_fraction"].as_f64(), Some(1.0));
    assert!(
        newton["iterations"]["mean"].as_f64().unwrap() < 4.0,
        "{newton}"
    );
    assert!(newton["iterations"]["first"].as_u64().unwrap() <= 6);
    let bound = 6f64.powf(1.0 / 12.0);
    assert!(
        newton["optimality_gap_vs_lp"]["max_where_loaded"]
            .as_f64()
            .unwrap()
            <= bound * (1.0 + 1e-6)
    );
    let damped = &summary["methods"]["algorithm_4_1_mu"];
    assert!(
        damped["iterations"]["mean"].as_f64().unwrap()
            > newton["iterations"]["mean"].as_f64().unwrap()
    );
}

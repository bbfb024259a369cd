//! The generated C against the generated Rust: every function of every
//! module of `models/registry.rs` on random inputs (f64: 1e-14 relative
//! to the largest entry of the output; f32: 1e-5, the two languages' `sinf`
//! differing in the last bits); every `_checked` function against the
//! Rust `checked` one on finite, non-finite and overflowing inputs; and the
//! hostile model's names read back from its C byte for byte.

use dynreg_codegen::params::ParamLayout;
use dynreg_codegen::{LoadOptions, load_model};
use dynreg_ffi_check::{
    CHECKED, ENTRIES, Finding, hostile_joint_names, hostile_model_name, hostile_param_names,
    readme_example,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

#[test]
fn every_c_function_matches_its_rust_counterpart() {
    let mut rng = StdRng::seed_from_u64(14);
    // Worst relative difference, [f64, f32].
    let mut worst: [(f64, &str, &str); 2] = [(0.0, "", ""); 2];
    for entry in ENTRIES {
        let single = usize::from(entry.module.contains("f32"));
        let tolerance = [1e-14, 1e-5][single];
        for _ in 0..20 {
            let inputs: Vec<Vec<f64>> = entry
                .inputs
                .iter()
                .map(|&n| (0..n).map(|_| rng.random_range(-2.0..2.0)).collect())
                .collect();
            let mut c: Vec<Vec<f64>> = entry.outputs.iter().map(|&n| vec![f64::NAN; n]).collect();
            let mut rust = c.clone();
            (entry.c)(&inputs, &mut c);
            (entry.rust)(&inputs, &mut rust);
            for (a, b) in c.iter().zip(&rust) {
                let scale = b.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
                for (x, y) in a.iter().zip(b) {
                    assert!(
                        x.is_finite(),
                        "{}::{}: C wrote {x}",
                        entry.module,
                        entry.function
                    );
                    let error = (x - y).abs() / scale;
                    if error > worst[single].0 {
                        worst[single] = (error, entry.module, entry.function);
                    }
                    assert!(
                        error <= tolerance,
                        "{}::{}: C {x} against Rust {y} (relative {error:e})",
                        entry.module,
                        entry.function
                    );
                }
            }
        }
    }
    for (w, t) in worst.iter().zip(["f64", "f32"]) {
        eprintln!("worst {t} C/Rust difference: {:e} in {}::{}", w.0, w.1, w.2);
    }
}

/// Every C `_checked` function reports what the Rust `checked` one does:
/// nothing on finite inputs (writing what the plain function writes), the
/// same argument and entry for a NaN or an infinity put into any input,
/// the same overflowing output entry for huge inputs; and every plain
/// function of `q` (not the `_with_trig` forms) has one.
#[test]
fn every_checked_c_function_reports_what_the_rust_one_does() {
    let mut rng = StdRng::seed_from_u64(16);
    let mut overflows = 0;
    for entry in CHECKED {
        let what = format!("{}::{}_checked", entry.module, entry.function);
        let single = entry.module.contains("f32");
        let random = |rng: &mut StdRng| -> Vec<Vec<f64>> {
            let mut value = || rng.random_range(-2.0..2.0);
            entry
                .inputs
                .iter()
                .map(|&n| (0..n).map(|_| value()).collect())
                .collect()
        };
        let both = |inputs: &[Vec<f64>]| {
            let mut c: Vec<Vec<f64>> = entry.outputs.iter().map(|&n| vec![0.0; n]).collect();
            let mut rust = c.clone();
            (
                (entry.c)(inputs, &mut c),
                (entry.rust)(inputs, &mut rust),
                c,
                rust,
            )
        };
        for _ in 0..5 {
            let (c, rust, c_out, rust_out) = both(&random(&mut rng));
            assert_eq!((c, rust), (None, None), "{what}: finite inputs");
            for (a, b) in c_out.iter().flatten().zip(rust_out.iter().flatten()) {
                assert!(
                    (a - b).abs() <= 1e-5 * (1.0 + b.abs()),
                    "{what}: C {a}, Rust {b}"
                );
            }
        }
        for (k, &n) in entry.inputs.iter().enumerate() {
            let mut inputs = random(&mut rng);
            let index = rng.random_range(0..n);
            inputs[k][index] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][k % 3];
            let (c, rust, c_out, _) = both(&inputs);
            assert!(
                matches!(&c, Some(Finding::Input(_, i)) if *i == index),
                "{what}: {c:?}"
            );
            assert_eq!(c, rust, "{what}");
            assert!(c_out.iter().flatten().all(|&x| x == 0.0), "{what}: wrote");
        }
        // Every input huge, then one entry of each input (overflows that
        // start past an output's first row).
        let huge = if single { 1e37 } else { 1e300 };
        let mut huge_inputs = vec![entry.inputs.iter().map(|&n| vec![huge; n]).collect()];
        for (k, &n) in entry.inputs.iter().enumerate() {
            let mut inputs = random(&mut rng);
            inputs[k][rng.random_range(0..n)] = huge;
            huge_inputs.push(inputs);
        }
        for inputs in &huge_inputs {
            let (c, rust, _, _) = both(inputs);
            assert_eq!(c, rust, "{what}: huge inputs");
            overflows += usize::from(matches!(c, Some(Finding::Output(_, i)) if i > 0));
        }
    }
    assert!(
        overflows > 0,
        "no overflow: the output scans are not exercised"
    );
    // Every C function, `_with_trig` forms and `joint_trig` included, has
    // its checked form.
    for entry in ENTRIES {
        let checked = CHECKED
            .iter()
            .any(|c| c.module == entry.module && c.function == entry.function);
        assert!(checked, "{}::{}", entry.module, entry.function);
    }
}

/// Every module of the registry is in C with every function: the regressor
/// family, the fused kernels, inverse dynamics and gravity, each also as
/// `_with_trig`, and `joint_trig`; the closed form's H and C; the tool
/// kinematics where the model has a tool.
#[test]
fn every_module_and_function_is_generated() {
    let functions = |module: &str| -> Vec<&str> {
        ENTRIES
            .iter()
            .filter(|e| e.module == module)
            .map(|e| e.function)
            .collect()
    };
    let registry = include_str!("../../models/registry.rs");
    let modules: Vec<&str> = registry
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("//"))
        .filter_map(|l| l.split_once(": \""))
        .map(|(m, _)| m)
        .collect();
    let mut in_c: Vec<&str> = ENTRIES.iter().map(|e| e.module).collect();
    in_c.dedup();
    assert_eq!(in_c, modules);
    for module in modules {
        let have = functions(module);
        for f in [
            "regressor",
            "regressor_transpose_times",
            "slotine_li_regressor",
            "slotine_li_torque_and_transpose_times",
            "inverse_dynamics",
            "gravity",
            "regressor_nonzero",
            "inverse_dynamics_and_transpose_times",
        ] {
            assert!(have.contains(&f), "{module} has no C {f}: {have:?}");
            let with_trig = format!("{f}_with_trig");
            assert!(
                have.contains(&with_trig.as_str()),
                "{module} has no C {with_trig}"
            );
        }
        assert!(have.contains(&"joint_trig"), "{module} has no C joint_trig");
        if module.ends_with("_closed") {
            assert!(have.contains(&"mass_matrix") && have.contains(&"coriolis_matrix"));
        }
    }
    for f in [
        "tool_pose",
        "tool_jacobian",
        "tool_jacobian_derivative",
        "tool_bias_acceleration",
        "tool_kinematics",
    ] {
        assert!(functions("puma560").contains(&f), "no C {f}");
    }
}

#[test]
fn hostile_names_round_trip_through_the_generated_c() {
    let path = std::path::Path::new(env!("OUT_DIR")).join("hostile.urdf");
    let model = load_model(&path, &LoadOptions::default()).unwrap();
    assert_eq!(hostile_model_name(), model.name);
    assert_eq!(hostile_joint_names(), model.coordinate_names());
    let layout = ParamLayout::new(dynreg_codegen::ParamKind::Ten, false);
    assert_eq!(hostile_param_names(), layout.names(&model));
    assert!(model.name.contains("*/") && hostile_joint_names().iter().any(|n| n.contains("??/")));
}

/// The README's C example compiles and computes the generated Rust's
/// inverse dynamics and gravity (the trigonometry shared: bit for bit
/// against the Rust `_with_trig` forms, which equal the plain ones).
#[test]
fn readme_c_example_matches_the_rust() {
    use dynreg::puma560 as m;
    let mut rng = StdRng::seed_from_u64(15);
    for _ in 0..20 {
        let mut state = || -> [f64; 6] { std::array::from_fn(|_| rng.random_range(-2.0..2.0)) };
        let (q, qd, qdd) = (state(), state(), state());
        let (tau, g) = readme_example(&q, &qd, &qdd);
        let (mut tau_rust, mut g_rust) = ([0.0; 6], [0.0; 6]);
        m::inverse_dynamics(&q, &qd, &qdd, &m::THETA_NOMINAL, &mut tau_rust);
        m::gravity(&q, &m::THETA_NOMINAL, &mut g_rust);
        for (c, rust) in [(tau, tau_rust), (g, g_rust)] {
            let scale = rust.iter().fold(1e-300f64, |s, x| s.max(x.abs()));
            for (x, y) in c.iter().zip(&rust) {
                assert!((x - y).abs() <= 1e-14 * scale, "C {x} against Rust {y}");
            }
        }
    }
}

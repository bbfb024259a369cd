//! The generated code of the PUMA 560 and of the impedance 2-DOF arm is kept
//! in `generated/golden/` as readable files, and a matrix of options on the
//! worked example's 2-DOF arm (closed form, f32, 16 parameters, drive
//! columns, split into parts, mimic folding); this fails if regenerating
//! would change them (and shows the first differing line). `DYNREG_BLESS=1
//! cargo test --test golden` rewrites them after an intended change.

mod common;

use dynreg_codegen::generate::{GenerateOptions, module_source};
use dynreg_codegen::{Columns, Form, LoadOptions, ParamKind, ScalarType, load_model};

fn check(model_file: &str, golden: &str) {
    check_with(model_file, golden, GenerateOptions::default());
    // The build script's output for the same model is the same text.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("generated/golden").join(golden)).unwrap();
    let built = match golden {
        "puma560.rs" => include_str!(concat!(env!("OUT_DIR"), "/puma560.rs")),
        _ => include_str!(concat!(env!("OUT_DIR"), "/impedance_2dof.rs")),
    };
    assert_eq!(built, text, "build.rs output differs from the golden file");
}

fn check_with(model_file: &str, golden: &str, options: GenerateOptions) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = load_model(
        root.join("models").join(model_file),
        &LoadOptions::default(),
    )
    .unwrap();
    let (text, _) = module_source(&model, &options).unwrap();
    let (again, _) = module_source(&model, &options).unwrap();
    assert_eq!(text, again, "generation is not deterministic");
    let path = root.join("generated/golden").join(golden);
    if std::env::var_os("DYNREG_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
        return;
    }
    let stored = std::fs::read_to_string(&path).unwrap_or_default();
    if stored != text {
        let line = stored
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(stored.lines().count().min(text.lines().count()));
        panic!(
            "{} is stale from line {}: regenerate with DYNREG_BLESS=1 cargo test --test golden",
            path.display(),
            line + 1
        );
    }
}

#[test]
fn puma560_golden() {
    check("puma560.toml", "puma560.rs");
}

#[test]
fn impedance_2dof_golden() {
    check("impedance_2dof.toml", "impedance_2dof.rs");
}

/// The option matrix on a small model: each variant's text is kept.
#[test]
fn option_matrix_golden() {
    let base = GenerateOptions::default();
    let variants = [
        (
            "matrix/closed.rs",
            GenerateOptions {
                form: Form::Closed,
                ..base
            },
        ),
        (
            "matrix/closed_reduced_p16.rs",
            GenerateOptions {
                form: Form::Closed,
                params: ParamKind::Sixteen,
                columns: Some(Columns::Reduced),
                ..base
            },
        ),
        (
            "matrix/f32.rs",
            GenerateOptions {
                scalar: ScalarType::F32,
                ..base
            },
        ),
        (
            "matrix/p16.rs",
            GenerateOptions {
                params: ParamKind::Sixteen,
                ..base
            },
        ),
        (
            "matrix/drive.rs",
            GenerateOptions {
                drive: true,
                ..base
            },
        ),
        (
            "matrix/split.rs",
            GenerateOptions {
                max_statements_per_fn: 40,
                ..base
            },
        ),
    ];
    for (golden, options) in variants {
        check_with("worked_example_2dof.toml", golden, options);
    }
    check_with(
        "gripper_mimic.urdf",
        "matrix/mimic_drive.rs",
        GenerateOptions {
            drive: true,
            ..base
        },
    );
}

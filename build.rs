//! Generates the code of every shipped model into `OUT_DIR` through the
//! same `Config` entry point firmware users call from their own build.rs.

use dynreg_codegen::generate::Form;
use dynreg_codegen::{Config, ScalarType, params::ParamKind};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let mut config = Config::new();
    for (file, module) in [
        ("models/puma560.toml", "puma560"),
        ("models/worked_example_2dof.toml", "worked_example_2dof"),
        ("models/impedance_2dof.toml", "impedance_2dof"),
        ("models/case_study_4dof.toml", "case_study_4dof"),
        ("models/puma_planar_235.toml", "puma_planar_235"),
        ("models/kuka_like_7dof.urdf", "kuka_like_7dof"),
    ] {
        config.model(file).module(module);
    }
    config
        .model("models/gripper_mimic.urdf")
        .module("gripper_mimic")
        .drive(true);
    config
        .model("models/puma560.toml")
        .module("puma560_f32")
        .scalar(ScalarType::F32);
    config
        .model("models/puma560.toml")
        .module("puma560_p16")
        .params(ParamKind::Sixteen);
    config
        .model("models/puma560.toml")
        .module("puma560_drive")
        .drive(true);
    for (file, module) in [
        ("models/puma560.toml", "puma560_closed"),
        (
            "models/worked_example_2dof.toml",
            "worked_example_2dof_closed",
        ),
        ("models/impedance_2dof.toml", "impedance_2dof_closed"),
        ("models/case_study_4dof.toml", "case_study_4dof_closed"),
        ("models/puma_planar_235.toml", "puma_planar_235_closed"),
    ] {
        config.model(file).module(module).form(Form::Closed);
    }
    if let Err(e) = config.generate() {
        eprintln!("dynreg code generation failed: {e}");
        std::process::exit(1);
    }
}

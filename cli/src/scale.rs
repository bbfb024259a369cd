//! `dynreg scale`: generation time, generated size and operation counts
//! versus DOF for serial chains of 1…N DOF and a branched tree, optionally
//! compiling each generated crate.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use clap::Args;
use dynreg_codegen::generate::{GenerateOptions, module_source};
use dynreg_codegen::standalone::{CrateTarget, write_crate};
use dynreg_codegen::{LoadOptions, Model, urdf};

#[derive(Args)]
pub struct ScaleArgs {
    /// Largest chain DOF (1 to 1000, the models' joint limit).
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=1000))]
    max_dof: u32,
    /// Also build every generated crate (release) in this scratch directory and time it.
    #[arg(long, value_name = "DIR")]
    compile: Option<PathBuf>,
    /// With --compile: build the debug profile (full debug info) instead of release.
    #[arg(long)]
    debug: bool,
    /// Regressor formulation to measure.
    #[arg(long, value_enum, default_value = "recursive")]
    form: crate::generate::FormArg,
}

/// A serial chain of `n` revolute joints with varied axes, offsets and full
/// inertias (no structure for the generator to exploit beyond the joints).
pub fn chain_urdf(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\"><link name=\"l0\"/>");
    for i in 1..=n {
        let f = i as f64;
        let axis = ["0 0 1", "0 1 0", "1 0 0"][i % 3];
        let _ = write!(
            s,
            "<link name=\"l{i}\"><inertial><origin xyz=\"{:.3} {:.3} {:.3}\" rpy=\"{:.2} {:.2} 0\"/><mass value=\"{:.3}\"/>\
             <inertia ixx=\"{:.4}\" ixy=\"0.001\" ixz=\"-0.002\" iyy=\"{:.4}\" iyz=\"0.0015\" izz=\"{:.4}\"/></inertial></link>\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{:.3} 0.02 {:.3}\" rpy=\"{:.3} 0 {:.3}\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>",
            0.05 + 0.01 * (f * 1.3).sin(),
            0.02 * (f * 0.7).cos(),
            0.1 + 0.02 * f.sin(),
            0.1 * f.sin(),
            0.2 * f.cos(),
            2.0 + (f * 0.9).sin(),
            0.05 + 0.01 * f.cos(),
            0.06 + 0.01 * f.sin(),
            0.07,
            i - 1,
            0.1 * (f * 0.4).cos(),
            0.2 + 0.05 * f.sin(),
            0.3 * (f * 1.1).sin(),
            0.25 * f.cos(),
        );
    }
    s + "</robot>"
}

/// A humanoid-like upper body: a 2-DOF torso carrying two 7-DOF arms.
pub fn tree_urdf() -> String {
    let arm = chain_urdf(7);
    let body: String = arm
        .trim_start_matches("<robot name=\"chain\"><link name=\"l0\"/>")
        .trim_end_matches("</robot>")
        .to_string();
    let left = body
        .replace("\"l", "\"left_l")
        .replace("\"j", "\"left_j")
        .replace("left_l0", "torso");
    let right = body
        .replace("\"l", "\"right_l")
        .replace("\"j", "\"right_j")
        .replace("right_l0", "torso");
    let torso = chain_urdf(2)
        .trim_end_matches("</robot>")
        .replace("name=\"l2\"", "name=\"torso\"")
        .replace("link=\"l2\"", "link=\"torso\"")
        .replace("robot name=\"chain\"", "robot name=\"tree\"");
    format!("{torso}{left}{right}</robot>")
}

fn measure(name: &str, model: &Model, args: &ScaleArgs, out: &mut String) -> Result<(), String> {
    let options = GenerateOptions {
        form: args.form.into(),
        ..GenerateOptions::default()
    };
    let start = Instant::now();
    // A model past the size budget is a row of the table, not the end of it.
    let (text, stats) = match module_source(model, &options) {
        Ok(generated) => generated,
        Err(e) => {
            let _ = writeln!(
                out,
                "| {name} | {} | refused: {e} | – | – | – | – | – | – |",
                model.dof()
            );
            return Ok(());
        }
    };
    let generation = start.elapsed();
    let compile = match &args.compile {
        Some(dir) => {
            let crate_dir = dir.join(name);
            let target = CrateTarget {
                dir: &crate_dir,
                module: None,
                force: false,
            };
            write_crate(model, &options, target).map_err(|e| e.to_string())?;
            let start = Instant::now();
            let profile: &[&str] = if args.debug { &[] } else { &["--release"] };
            let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
                .arg("build")
                .args(profile)
                .args(["--offline", "--quiet", "--manifest-path"])
                .arg(crate_dir.join("Cargo.toml"))
                .env("CARGO_TARGET_DIR", dir.join("target"))
                .status()
                .map_err(|e| format!("cargo: {e}"))?;
            if !status.success() {
                return Err(format!("the generated crate for {name} did not build"));
            }
            format!("{:.1}", start.elapsed().as_secs_f64())
        }
        None => "–".into(),
    };
    let ops = |c: &dynreg_codegen::expr::OpCounts| c.adds + c.muls + c.negs;
    let _ = writeln!(
        out,
        "| {name} | {} | {} | {} | {} | {} | {} | {:.1} | {} |",
        stats.dof,
        stats.nonzeros,
        ops(&stats.counts("regressor").unwrap_or_default()),
        ops(&stats.counts("inverse_dynamics").unwrap_or_default()),
        text.lines().count(),
        text.len() / 1024,
        generation.as_secs_f64() * 1e3,
        compile
    );
    Ok(())
}

pub fn run(args: &ScaleArgs) -> Result<(), String> {
    let mut out = String::from(
        "| model | DOF | nonzero Y entries | regressor ops | inverse dynamics ops | lines | KiB | generation ms | build s |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let load = |text: &str| {
        urdf::from_str(text, "generated.urdf", &LoadOptions::default()).map_err(|e| e.to_string())
    };
    for n in (1..=args.max_dof as usize).filter(|n| *n <= 8 || n % 2 == 0) {
        measure(&format!("chain{n}"), &load(&chain_urdf(n))?, args, &mut out)?;
        eprint!(".");
    }
    measure("tree (2 + 2×7)", &load(&tree_urdf())?, args, &mut out)?;
    eprintln!();
    say_inline!("{out}");
    Ok(())
}

//! `dynreg`: inspect robot models, evaluate their dynamics and generate
//! code for them.

/// `println!` that ends the process quietly when stdout is closed (as in
/// `dynreg info … | head`) instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `print!` with the same behaviour as [`say!`].
macro_rules! say_inline {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

mod distribute;
mod eval;
mod excite;
mod generate;
mod identify;
mod info;
mod scale;
mod simulate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use dynreg_codegen::LoadOptions;
use nalgebra::Vector3;

#[derive(Parser)]
#[command(
    name = "dynreg",
    version,
    about = "Verified dynamics and regressor code for robot arms"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Joints, bodies, merged links, parameters and warnings of a model.
    Info {
        #[command(flatten)]
        model: ModelArgs,
        /// Also the base (identifiable) parameters: count, independent columns, regrouping.
        #[arg(long)]
        base: bool,
    },
    /// Torques, regressors, mass and Coriolis matrices and gravity at given states.
    Eval(eval::EvalArgs),
    /// Generate unrolled no_std Rust: a standalone crate (--crate) or a module.
    Generate(generate::GenerateArgs),
    /// Generation time, size and operation counts versus DOF (random-like chains and a tree).
    Scale(scale::ScaleArgs),
    /// The thesis's experiments in simulation (Chapters 2–4): CSV, SVG plots, summary.json.
    Simulate(simulate::SimulateArgs),
    /// Distribute a load among robots (Algorithms 4.1, 4.2, least squares) for a problem in JSON.
    Distribute(distribute::DistributeArgs),
    /// Identify the base (or full) parameters from a log (CSV) by weighted least squares.
    Identify(identify::IdentifyArgs),
    /// A Fourier-series excitation trajectory that lowers the base regressor's condition number.
    Excite(excite::ExciteArgs),
}

/// How to load a model, shared by every subcommand.
#[derive(Args, Clone)]
pub struct ModelArgs {
    /// A URDF file (.urdf) or a DH table (.toml).
    pub model: PathBuf,
    /// Fix a joint at a position (radians, metres for prismatic): JOINT=VALUE. Repeatable.
    #[arg(long = "lock", value_name = "JOINT=VALUE", value_parser = parse_lock)]
    pub locks: Vec<(String, f64)>,
    /// Keep a fixed-attached URDF link (payload, tool) as its own parameter block. Repeatable.
    #[arg(long = "separate", value_name = "LINK")]
    pub separate: Vec<String>,
    /// The tool frame of the task-space functions (a link or frame name; default: a
    /// chain's single leaf link, a DH table's `tool` frame).
    #[arg(long, value_name = "LINK")]
    pub tool: Option<String>,
    /// URDF `<mimic>` joints: fold into the master's coordinate (default) or read as independent joints.
    #[arg(long, value_enum, default_value = "fold")]
    pub mimic: MimicArg,
    /// Gravity in the base frame, m/s² (URDF default 0,0,-9.81; DH tables state their own).
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true,
        num_args = 1
    )]
    pub gravity: Option<Vec<f64>>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum MimicArg {
    /// q_m = a·q_master + b: no coordinate of its own, its torque row added a times to the master's.
    Fold,
    /// Mimic joints as ordinary joints with their own coordinate (the coupling ignored).
    Independent,
}

impl ModelArgs {
    pub fn load(&self) -> Result<dynreg_codegen::Model, String> {
        let gravity = match &self.gravity {
            None => None,
            Some(g) if g.len() == 3 => Some(Vector3::new(g[0], g[1], g[2])),
            Some(g) => {
                return Err(format!(
                    "--gravity takes three numbers X,Y,Z, got {}",
                    g.len()
                ));
            }
        };
        let options = LoadOptions {
            locks: self.locks.clone(),
            gravity,
            separate: self.separate.clone(),
            tool: self.tool.clone(),
            mimic: match self.mimic {
                MimicArg::Fold => dynreg_codegen::MimicMode::Fold,
                MimicArg::Independent => dynreg_codegen::MimicMode::Independent,
            },
        };
        dynreg_codegen::load_model(&self.model, &options).map_err(|e| e.to_string())
    }
}

fn parse_lock(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("'{text}' is not JOINT=VALUE"))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| format!("'{value}' in '{text}' is not a number"))?;
    Ok((name.trim().to_string(), value))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info { model, base } => info::run(&model, base),
        Command::Eval(args) => eval::run(&args),
        Command::Generate(args) => generate::run(&args),
        Command::Scale(args) => scale::run(&args),
        Command::Simulate(args) => simulate::run_experiment(&args),
        Command::Distribute(args) => distribute::run(&args),
        Command::Identify(args) => identify::run(&args),
        Command::Excite(args) => excite::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {}", dynreg_codegen::sanitize::display(&message));
            ExitCode::FAILURE
        }
    }
}

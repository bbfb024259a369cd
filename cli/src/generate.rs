//! `dynreg generate`: emit the generated code of a model as a standalone
//! no_std crate or a single module file.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use dynreg_codegen::ScalarType;
use dynreg_codegen::emit_c::c_module;
use dynreg_codegen::generate::{Columns, Form, GenerateOptions, SlideFrames, module_source};
use dynreg_codegen::params::ParamKind;
use dynreg_codegen::sanitize;
use dynreg_codegen::standalone::{CrateTarget, write_crate};

use crate::ModelArgs;

#[derive(Clone, Copy, ValueEnum)]
pub enum Scalar {
    F64,
    F32,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LangArg {
    /// A Rust module or crate.
    Rust,
    /// C99: `<NAME>.h` and `<NAME>.c` in the directory --out (functions prefixed NAME_).
    C,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum FormArg {
    /// Algorithm 2.1 (thesis §2.3.7).
    Recursive,
    /// The Lagrangian route with Appendix A extraction; adds coriolis_matrix.
    Closed,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ColumnsArg {
    /// Every column of the layout.
    Full,
    /// Drop identically zero columns.
    Nonzero,
    /// Also drop columns whose nominal parameter is zero (point masses, COM on an axis).
    Reduced,
    /// The base parameters: independent columns only, θ_b = BASE_MAP θ.
    Base,
    /// The base parameters without the nominally zero ones.
    BaseReduced,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum SlideArg {
    /// Never.
    Never,
    /// Where a function costs 10 % fewer operations.
    WhenItPays,
    /// Wherever a function costs fewer operations (and negations carried to the sums that absorb them).
    FewestOperations,
}

impl From<FormArg> for Form {
    fn from(f: FormArg) -> Form {
        match f {
            FormArg::Recursive => Form::Recursive,
            FormArg::Closed => Form::Closed,
        }
    }
}

#[derive(Args)]
pub struct GenerateArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Scalar type of the generated code.
    #[arg(long, value_enum, default_value = "f64")]
    scalar: Scalar,
    /// Language of the generated code (C needs --out DIR).
    #[arg(long, value_enum, default_value = "rust", conflicts_with = "crate_dir")]
    lang: LangArg,
    /// Inertial parameters per body: 10 (standard) or 16 (thesis); `base`:
    /// 10 per body reduced to the base parameters (same as --columns base).
    #[arg(long, default_value = "10", value_parser = ["10", "16", "base"])]
    params: String,
    /// Regressor formulation.
    #[arg(long, value_enum, default_value = "recursive")]
    form: FormArg,
    /// Column policy (default: full for recursive, nonzero for closed).
    #[arg(long, value_enum)]
    columns: Option<ColumnsArg>,
    /// With --form closed: emit the recursive form instead of failing past the size budget.
    #[arg(long)]
    fallback: bool,
    /// Add rotor-inertia and friction columns [Im, Fv, Fc] per joint.
    #[arg(long)]
    drive: bool,
    /// When the functions that take θ may compute in body frames slid along the joint axes
    /// (and form the wrenches of bodies symmetric about their joint axes before the joint's
    /// rotation, and move joints parallel to their parents' by the compound angle): where that
    /// saves 10 % of the operations (faster on x86-64), wherever it saves
    /// any (for a scalar FPU or a native + FMA build; negations are then also carried to the
    /// sums that absorb them), or never.
    #[arg(long, value_enum, default_value = "when-it-pays")]
    slide_frames: SlideArg,
    /// Write a complete no_std crate (Cargo.toml, src/lib.rs) into DIR.
    #[arg(long = "crate", value_name = "DIR", conflicts_with = "out")]
    crate_dir: Option<PathBuf>,
    /// Write the module source to FILE (for include! in your own crate);
    /// with --lang c, the directory for NAME.h and NAME.c.
    #[arg(long, value_name = "FILE|DIR")]
    out: Option<PathBuf>,
    /// With --crate: module name NAME, crate NAME-dynamics; with --lang c:
    /// the files NAME.h, NAME.c and the prefix NAME_ (a-z, 0-9, _;
    /// default: the model file's stem, e.g. my_arm for my_arm.urdf).
    #[arg(long, value_name = "NAME")]
    name: Option<String>,
    /// With --crate: overwrite a directory that dynreg did not write.
    #[arg(long)]
    force: bool,
    /// Print operation counts and sizes.
    #[arg(long)]
    stats: bool,
    /// Statements per emitted function before it is split into parts (at
    /// least 1).
    #[arg(
        long,
        default_value_t = GenerateOptions::default().max_statements_per_fn as u64,
        value_parser = clap::value_parser!(u64).range(1..)
    )]
    max_statements: u64,
    /// Total operations past which generation stops with an error.
    #[arg(long, default_value_t = GenerateOptions::default().size_budget)]
    size_budget: usize,
}

pub fn run(args: &GenerateArgs) -> Result<(), String> {
    let model = args.model.load()?;
    let options = options(args);
    if args.lang == LangArg::C {
        let stats = write_c(args, &model, &options)?;
        return report(args, &model, &stats);
    }
    let stats = match (&args.crate_dir, &args.out) {
        (Some(dir), _) => {
            let module = match &args.name {
                Some(name) => name.clone(),
                None => default_module(&args.model.model)?,
            };
            let target = CrateTarget {
                dir,
                module: Some(&module),
                force: args.force,
            };
            let (name, stats) = write_crate(&model, &options, target).map_err(|e| e.to_string())?;
            eprintln!("wrote crate '{name}' to {}", dir.display());
            stats
        }
        (None, Some(file)) => {
            let (text, stats) = module_source(&model, &options).map_err(|e| e.to_string())?;
            std::fs::write(file, text)
                .map_err(|e| format!("{}: cannot be written: {e}", file.display()))?;
            eprintln!("wrote {}", file.display());
            stats
        }
        (None, None) => {
            let (text, stats) = module_source(&model, &options).map_err(|e| e.to_string())?;
            if !args.stats {
                say_inline!("{text}");
            }
            stats
        }
    };
    report(args, &model, &stats)
}

/// The generator's options from the command line (`--params base` alone
/// selects the base columns).
fn options(args: &GenerateArgs) -> GenerateOptions {
    GenerateOptions {
        scalar: match args.scalar {
            Scalar::F64 => ScalarType::F64,
            Scalar::F32 => ScalarType::F32,
        },
        params: if args.params == "16" {
            ParamKind::Sixteen
        } else {
            ParamKind::Ten
        },
        drive: args.drive,
        size_budget: args.size_budget,
        form: args.form.into(),
        columns: match (args.params.as_str(), args.columns) {
            ("base", None) => Some(Columns::Base),
            (_, columns) => columns.map(|c| match c {
                ColumnsArg::Full => Columns::Full,
                ColumnsArg::Nonzero => Columns::NonZero,
                ColumnsArg::Reduced => Columns::Reduced,
                ColumnsArg::Base => Columns::Base,
                ColumnsArg::BaseReduced => Columns::BaseReduced,
            }),
        },
        fallback: args.fallback,
        slide_frames: match args.slide_frames {
            SlideArg::Never => SlideFrames::Never,
            SlideArg::WhenItPays => SlideFrames::WhenItPays,
            SlideArg::FewestOperations => SlideFrames::FewestOperations,
        },
        max_statements_per_fn: usize::try_from(args.max_statements).unwrap_or(usize::MAX),
    }
}

/// `--lang c`: NAME.h and NAME.c into the directory `--out`.
fn write_c(
    args: &GenerateArgs,
    model: &dynreg_codegen::Model,
    options: &GenerateOptions,
) -> Result<dynreg_codegen::generate::Stats, String> {
    let dir = args
        .out
        .as_ref()
        .ok_or("--lang c writes NAME.h and NAME.c: give the directory with --out DIR")?;
    let name = match &args.name {
        Some(name) => name.clone(),
        None => default_module(&args.model.model)?,
    };
    let c = c_module(model, options, &name).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot be created: {e}", dir.display()))?;
    for (ext, text) in [("h", &c.header), ("c", &c.source)] {
        let path = dir.join(format!("{name}.{ext}"));
        std::fs::write(&path, text)
            .map_err(|e| format!("{}: cannot be written: {e}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(c.stats)
}

/// Warnings, and with --stats the sizes and counts.
fn report(
    args: &GenerateArgs,
    model: &dynreg_codegen::Model,
    stats: &dynreg_codegen::generate::Stats,
) -> Result<(), String> {
    for w in &model.warnings {
        eprintln!("warning: {}", dynreg_codegen::sanitize::display(w));
    }
    if args.stats {
        say!(
            "model {} ({})",
            dynreg_codegen::sanitize::display(&model.name),
            model.content_hash
        );
        say!("{}", stats.summary());
    }
    Ok(())
}

/// The module name from the model file's stem (`my_arm.urdf` → `my_arm`).
fn default_module(model: &std::path::Path) -> Result<String, String> {
    let stem = model
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    sanitize::module_ident(&stem).map_err(|e| format!("{}: {e}", model.display()))
}

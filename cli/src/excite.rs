//! `dynreg excite MODEL`: a finite-Fourier-series excitation trajectory
//! within the joint limits that lowers the condition number of the stacked
//! base regressor (`dynreg_codegen::excitation`); prints the coefficients,
//! optionally writes one period as a CSV with the `identify` header (torque
//! columns zero, to be replaced by the robot's measurements).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use dynreg_codegen::excitation::{ExcitationSettings, excite};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use serde_json::json;

use crate::ModelArgs;

#[derive(Args)]
pub struct ExciteArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Harmonics per joint (1 to 50).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=50))]
    harmonics: u32,
    /// Period of the trajectory (s).
    #[arg(long, default_value_t = 10.0)]
    period: f64,
    /// Largest joint speed (rad/s or m/s).
    #[arg(long, default_value_t = 2.0)]
    max_speed: f64,
    /// Samples of one period in the stacked regressor (1 to 20 000: the
    /// stacked regressor is samples × joints × parameters numbers).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=20_000))]
    samples: u32,
    /// Search steps (1 to 100 000).
    #[arg(long, default_value_t = 400, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    iterations: u32,
    /// Also the drive columns (rotor inertia, friction).
    #[arg(long)]
    drive: bool,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write one period (at --samples points) as CSV in `identify`'s format.
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
}

pub fn run(args: &ExciteArgs) -> Result<(), String> {
    let model = args.model.load()?;
    let settings = ExcitationSettings {
        harmonics: args.harmonics as usize,
        period_s: args.period,
        samples: args.samples as usize,
        iterations: args.iterations as usize,
        max_speed: args.max_speed,
        seed: args.seed,
    };
    let layout = ParamLayout::new(ParamKind::Ten, args.drive);
    let found = excite(&model, layout, &settings)?;
    let t = &found.trajectory;
    if let Some(path) = &args.csv {
        let names = model.coordinate_names();
        let mut text = String::from("t");
        for kind in ["q", "qd", "qdd", "tau"] {
            for n in &names {
                let _ = write!(text, ",{kind}_{n}");
            }
        }
        text.push('\n');
        let samples = t.samples(args.samples as usize);
        for k in 0..samples.t.len() {
            let _ = write!(text, "{}", samples.t[k]);
            for row in [
                &samples.q[k],
                &samples.qd[k],
                &samples.qdd[k],
                &samples.tau[k],
            ] {
                for x in row.iter() {
                    let _ = write!(text, ",{x}");
                }
            }
            text.push('\n');
        }
        std::fs::write(path, text)
            .map_err(|e| format!("{}: cannot be written: {e}", path.display()))?;
    }
    let value = json!({
        "omega_rad_s": t.omega,
        "offset": t.offset,
        "a": t.a,
        "b": t.b,
        "condition_number": found.condition_number,
        "initial_condition_number": found.initial_condition_number,
    });
    say!(
        "{}",
        serde_json::to_string_pretty(&value).unwrap_or_default()
    );
    Ok(())
}

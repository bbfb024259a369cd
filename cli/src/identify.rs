//! `dynreg identify MODEL --data FILE.csv`: the base (or full) parameters
//! from a robot's log by least squares (`dynreg_codegen::identification`).
//! The CSV header names `t`, `q_<joint>`, `qd_<joint>`, optionally
//! `qdd_<joint>`, and `tau_<joint>` for every joint of the model (other
//! columns are ignored); without `qdd_` columns, velocities and
//! accelerations come from zero-phase filtered differences of `q`.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use dynreg_codegen::identification::{
    Identification, ParamSet, Samples, Weighting, filtered_derivatives, identify,
};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::physical_identification::{PRIOR_WEIGHT, identify_physical};
use dynreg_codegen::sanitize;
use serde_json::json;

use crate::ModelArgs;

#[derive(Clone, Copy, ValueEnum)]
pub enum ParamsArg {
    /// The base (identifiable) parameters.
    Base,
    /// Every parameter, the data's part fitted, the rest at the nominal values.
    Full,
}

#[derive(Args)]
pub struct IdentifyArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// The log: CSV with `t`, `q_<joint>`, `qd_<joint>`, `[qdd_<joint>]`, `tau_<joint>`.
    #[arg(long, value_name = "FILE.csv")]
    data: PathBuf,
    /// Which parameters to estimate.
    #[arg(long, value_enum, default_value = "base")]
    params: ParamsArg,
    /// Also rotor inertia, viscous and Coulomb friction per joint.
    #[arg(long)]
    drive: bool,
    /// Ordinary least squares only (default: weighted by the per-joint noise).
    #[arg(long)]
    ordinary: bool,
    /// Every body's parameters constrained to a physically realisable mass
    /// distribution (pseudo-inertia positive definite), regularised towards
    /// the nominal values; implies --params full.
    #[arg(long, conflicts_with = "ordinary")]
    physical: bool,
    /// With --physical: the weight of the nominal values, μ as a fraction
    /// of the regressor's mean squared column norm (larger trusts the model
    /// more; any finite number above 0).
    #[arg(long, requires = "physical", default_value_t = PRIOR_WEIGHT, value_name = "WEIGHT", allow_negative_numbers = true)]
    prior_weight: f64,
    /// Low-pass cutoff (Hz) of the positions when the log has no qdd_ columns.
    #[arg(long, default_value_t = 10.0)]
    cutoff: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &IdentifyArgs) -> Result<(), String> {
    let model = args.model.load()?;
    let joints = model.coordinate_names();
    let file = args.data.display().to_string();
    let samples =
        read_samples(&args.data, &joints, args.cutoff).map_err(|e| format!("{file}: {e}"))?;
    let layout = ParamLayout::new(ParamKind::Ten, args.drive);
    let params = match args.params {
        ParamsArg::Base => ParamSet::Base,
        ParamsArg::Full => ParamSet::Full,
    };
    let weighting = if args.ordinary {
        Weighting::Ordinary
    } else {
        Weighting::PerJointNoise
    };
    let result = if args.physical {
        identify_physical(&model, args.drive, &samples, args.prior_weight)
    } else {
        identify(&model, layout, &samples, params, weighting)
    }
    .map_err(|e| format!("{file}: {e}"))?;
    if args.json {
        say!("{}", to_json(&result));
    } else {
        print_table(&result, &joints, args.physical);
    }
    Ok(())
}

fn to_json(r: &Identification) -> String {
    let value = json!({
        "param_names": r.param_names,
        "estimate": r.estimate,
        "std_dev": r.std_dev,
        "relative_std_pct": r.relative_std_pct,
        "determined": r.determined,
        "condition_number": r.condition_number,
        "residual_rms_per_joint": r.residual_rms_per_joint,
        "nominal_residual_rms_per_joint": r.nominal_residual_rms_per_joint,
        "samples_used": r.samples_used,
        "pseudo_inertia_min_eigenvalue": r.pseudo_inertia_min_eigenvalue,
    });
    serde_json::to_string_pretty(&value).unwrap_or_default()
}

/// The table of estimates; `physical`: the undetermined parameters are
/// where the prior and the consistency constraint put them, not nominal,
/// and each body's smallest pseudo-inertia eigenvalue is printed.
fn print_table(r: &Identification, joints: &[String], physical: bool) {
    say!(
        "{} samples, condition number {:.3e}",
        r.samples_used,
        r.condition_number
    );
    say!("{:>14} {:>10}  parameter", "estimate", "σ (%)");
    for k in 0..r.estimate.len() {
        let std = r.relative_std_pct[k].map_or("—".to_string(), |s| format!("{s:.2}"));
        let flag = match (r.determined[k], physical) {
            (true, _) => "",
            (false, false) => "  (not determined: nominal)",
            (false, true) => "  (not determined: prior and consistency)",
        };
        say!(
            "{:>14.6} {std:>10}  {}{flag}",
            r.estimate[k],
            sanitize::display(&r.param_names[k])
        );
    }
    if physical {
        let smallest: Vec<String> = r
            .pseudo_inertia_min_eigenvalue
            .iter()
            .map(|e| format!("{e:.3e}"))
            .collect();
        say!(
            "smallest pseudo-inertia eigenvalue per body: {}",
            smallest.join(", ")
        );
    }
    say!("residual RMS per joint (fitted / nominal parameters):");
    for (j, name) in joints.iter().enumerate() {
        say!(
            "  {:<24} {:.4} / {:.4}",
            sanitize::display(name),
            r.residual_rms_per_joint[j],
            r.nominal_residual_rms_per_joint[j]
        );
    }
}

/// Column indices of one joint's quantities.
struct JointColumns {
    q: usize,
    qd: Option<usize>,
    qdd: Option<usize>,
    tau: usize,
}

/// Where the log's columns are: time, per joint, and whether `qd_` and
/// `qdd_` are given (for every joint or for none).
struct Layout {
    time: usize,
    joints: Vec<JointColumns>,
    measured: bool,
}

fn layout(header: &csv::StringRecord, joints: &[String]) -> Result<Layout, String> {
    let find = |name: &str| header.iter().position(|h| h == name);
    let expected = || {
        format!(
            "expected a header with t, q_<joint>, qd_<joint>, optionally qdd_<joint>, and tau_<joint> for the joints {}",
            joints
                .iter()
                .map(|j| sanitize::display(j))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let need = |name: String| {
        find(&name)
            .ok_or_else(|| format!("no column '{}': {}", sanitize::display(&name), expected()))
    };
    let time = need("t".into())?;
    let columns: Vec<JointColumns> = joints
        .iter()
        .map(|j| {
            Ok(JointColumns {
                q: need(format!("q_{j}"))?,
                qd: find(&format!("qd_{j}")),
                qdd: find(&format!("qdd_{j}")),
                tau: need(format!("tau_{j}"))?,
            })
        })
        .collect::<Result<_, String>>()?;
    let measured = columns.iter().all(|c| c.qdd.is_some() && c.qd.is_some());
    if !measured && columns.iter().any(|c| c.qdd.is_some()) {
        return Err(format!(
            "qdd_ (and qd_) columns must be given for every joint or for none: {}",
            expected()
        ));
    }
    Ok(Layout {
        time,
        joints: columns,
        measured,
    })
}

/// One row of the log into `samples`, checked (finite, time increasing).
fn push_record(
    samples: &mut Samples,
    record: &csv::StringRecord,
    header: &csv::StringRecord,
    layout: &Layout,
    line: usize,
) -> Result<(), String> {
    let value = |c: usize| -> Result<f64, String> {
        let text = record.get(c).unwrap_or("");
        match text.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!(
                "line {line}, column '{}': '{}' is not a finite number",
                sanitize::display(&header[c]),
                sanitize::display(text)
            )),
        }
    };
    let column = |pick: &dyn Fn(&JointColumns) -> usize| -> Result<Vec<f64>, String> {
        layout.joints.iter().map(|c| value(pick(c))).collect()
    };
    let t = value(layout.time)?;
    if let Some(&previous) = samples.t.last()
        && t <= previous
    {
        return Err(format!(
            "line {line}: time {t} is not after the previous sample's {previous}: sort the log by t"
        ));
    }
    samples.t.push(t);
    samples.q.push(column(&|c| c.q)?);
    samples.tau.push(column(&|c| c.tau)?);
    if layout.measured {
        samples.qd.push(column(&|c| c.qd.unwrap_or(c.q))?);
        samples.qdd.push(column(&|c| c.qdd.unwrap_or(c.q))?);
    }
    Ok(())
}

fn read_samples(path: &std::path::Path, joints: &[String], cutoff: f64) -> Result<Samples, String> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format!("cannot be read: {e}"))?;
    let header = reader
        .headers()
        .map_err(|e| format!("no CSV header: {e}"))?
        .clone();
    let layout = layout(&header, joints)?;
    let mut samples = Samples::default();
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record = record.map_err(|e| format!("line {line}: {e}"))?;
        push_record(&mut samples, &record, &header, &layout, line)?;
    }
    if samples.t.is_empty() {
        return Err("no samples after the header".into());
    }
    if samples.tau.iter().flatten().all(|&x| x == 0.0) {
        return Err("every tau_ value is 0: no torques were measured (a `dynreg excite --csv` log holds zeros until you fill in the robot's torques)".into());
    }
    if !layout.measured {
        (samples.qd, samples.qdd) = filtered_derivatives(&samples.t, &samples.q, cutoff)?;
    }
    Ok(samples)
}

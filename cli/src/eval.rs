//! `dynreg eval`: Newton–Euler torque, regressors, mass matrix and gravity
//! at given states, as text or JSON.

use std::path::PathBuf;

use clap::Args;
use dynreg_codegen::dynamics::{gravity_torque, mass_matrix};
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::{Model, rnea};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::ModelArgs;

#[derive(Args)]
pub struct EvalArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Joint positions, one per joint (rad, m for prismatic).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true, num_args = 1, requires_all = ["qd", "qdd"], conflicts_with = "states")]
    q: Option<Vec<f64>>,
    /// Joint velocities.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        num_args = 1
    )]
    qd: Option<Vec<f64>>,
    /// Joint accelerations.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        num_args = 1
    )]
    qdd: Option<Vec<f64>>,
    /// JSON array of {"q": [...], "qd": [...], "qdd": [...]}.
    #[arg(long)]
    states: Option<PathBuf>,
    /// Include rotor inertia and friction: drive columns [Im, Fv, Fc] per
    /// joint, and their terms in tau and H. Off by default, matching
    /// rigid-body libraries on URDF.
    #[arg(long)]
    drive: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Deserialize, Serialize, Clone)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

fn read_states(args: &EvalArgs, dof: usize) -> Result<Vec<State>, String> {
    let states = match (&args.states, &args.q, &args.qd, &args.qdd) {
        (Some(path), _, _, _) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("{}: cannot be read: {e}", path.display()))?;
            serde_json::from_str::<Vec<State>>(&text).map_err(|e| {
                format!(
                    "{}: {e} (expected a JSON array of {{\"q\": [...], \"qd\": [...], \"qdd\": [...]}})",
                    path.display()
                )
            })?
        }
        (None, Some(q), Some(qd), Some(qdd)) => vec![State {
            q: q.clone(),
            qd: qd.clone(),
            qdd: qdd.clone(),
        }],
        _ => return Err("give --q, --qd and --qdd, or --states FILE".into()),
    };
    for (k, s) in states.iter().enumerate() {
        for (name, v) in [("q", &s.q), ("qd", &s.qd), ("qdd", &s.qdd)] {
            if v.len() != dof {
                return Err(format!(
                    "state {k}: {name} has {} values; the model has {dof} joints",
                    v.len()
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(format!("state {k}: {name} holds the non-finite value {x}"));
            }
        }
    }
    Ok(states)
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

pub fn run(args: &EvalArgs) -> Result<(), String> {
    let loaded = args.model.load()?;
    let model: Model = if args.drive {
        loaded
    } else {
        loaded.rigid_only()
    };
    let states = read_states(args, model.dof())?;
    let l10 = ParamLayout::new(ParamKind::Ten, args.drive);
    let l16 = ParamLayout::new(ParamKind::Sixteen, args.drive);
    let theta10 = l10.nominal(&model);
    let theta16 = l16.nominal(&model);
    let results: Vec<serde_json::Value> = states
        .iter()
        .map(|s| {
            let tau = rnea::inverse_dynamics(&model, &s.q, &s.qd, &s.qdd);
            let y10 = regressor(&model, l10, &s.q, &s.qd, &s.qdd);
            let y16 = regressor(&model, l16, &s.q, &s.qd, &s.qdd);
            json!({
                "q": s.q, "qd": s.qd, "qdd": s.qdd,
                "tau": tau.as_slice(),
                "Y10": rows(&y10),
                "Y16": rows(&y16),
                "H": rows(&mass_matrix(&model, &s.q)),
                "g": gravity_torque(&model, &s.q).as_slice(),
            })
        })
        .collect();
    if args.json {
        let out = json!({
            "model": model.name,
            "joint_names": model.joint_names(),
            "param_names10": l10.names(&model),
            "param_names16": l16.names(&model),
            "theta10": theta10.as_slice(),
            "theta16": theta16.as_slice(),
            "states": results,
        });
        say!(
            "{}",
            serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    say!(
        "model {} ({} joints: {})",
        dynreg_codegen::sanitize::display(&model.name),
        model.dof(),
        dynreg_codegen::sanitize::display(&model.joint_names().join(", "))
    );
    for (k, r) in results.iter().enumerate() {
        say!("\nstate {k}: q = {}", r["q"]);
        say!("  tau = {}", r["tau"]);
        say!("  g   = {}", r["g"]);
        say!("  H   =");
        for row in r["H"].as_array().into_iter().flatten() {
            say!("    {row}");
        }
        say!(
            "  Y10 ({} × {}), nonzero entries:",
            model.dof(),
            theta10.len()
        );
        let names = l10.names(&model);
        for (i, row) in r["Y10"].as_array().into_iter().flatten().enumerate() {
            for (c, v) in row.as_array().into_iter().flatten().enumerate() {
                if v.as_f64().is_some_and(|x| x != 0.0) {
                    say!("    Y[{i}][{}] = {v}", names[c]);
                }
            }
        }
    }
    Ok(())
}

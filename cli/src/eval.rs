//! `dynreg eval`: Newton–Euler torque, regressors, mass and Coriolis matrices and gravity
//! at given states, as text or JSON.

use std::path::PathBuf;

use clap::Args;
use dynreg_codegen::dynamics::{coriolis_matrix, gravity_torque, mass_matrix};
use dynreg_codegen::kinematics::tool_kinematics_in_coordinates;
use dynreg_codegen::model::Frame;
use dynreg_codegen::params::{ParamKind, ParamLayout};
use dynreg_codegen::regressor_recursive::regressor;
use dynreg_codegen::{Model, mimic, rnea};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::ModelArgs;

#[derive(Args)]
pub struct EvalArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Joint positions, one per joint (rad, m for prismatic).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, num_args = 1, requires_all = ["qd", "qdd"], conflicts_with = "states")]
    q: Option<Vec<f64>>,
    /// Joint velocities.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, num_args = 1)]
    qd: Option<Vec<f64>>,
    /// Joint accelerations.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, num_args = 1)]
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

impl State {
    fn check(&self, k: usize, dof: usize) -> Result<(), String> {
        for (name, v) in [("q", &self.q), ("qd", &self.qd), ("qdd", &self.qdd)] {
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
        Ok(())
    }
}

/// Calls `each` for every state of a JSON array as it is read, so memory
/// stays one state whatever the file's length.
struct EachState<'a>(&'a mut dyn FnMut(State) -> Result<(), String>);

impl<'de> serde::de::Visitor<'de> for EachState<'_> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON array of {\"q\": [...], \"qd\": [...], \"qdd\": [...]}")
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while let Some(state) = seq.next_element::<State>()? {
            (self.0)(state).map_err(serde::de::Error::custom)?;
        }
        Ok(())
    }
}

fn for_each_state(
    args: &EvalArgs,
    mut each: impl FnMut(State) -> Result<(), String>,
) -> Result<(), String> {
    match (&args.states, &args.q, &args.qd, &args.qdd) {
        (Some(path), _, _, _) => {
            let file = std::fs::File::open(path)
                .map_err(|e| format!("{}: cannot be read: {e}", path.display()))?;
            let mut reader = serde_json::Deserializer::from_reader(std::io::BufReader::new(file));
            serde::Deserializer::deserialize_seq(&mut reader, EachState(&mut each))
                .and_then(|()| reader.end())
                .map_err(|e| format!("{}: {e}", path.display()))
        }
        (None, Some(q), Some(qd), Some(qdd)) => each(State {
            q: q.clone(),
            qd: qd.clone(),
            qdd: qdd.clone(),
        }),
        _ => Err("give --q, --qd and --qdd, or --states FILE".into()),
    }
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// Every result of one state; an error names the state and the first
/// non-finite quantity (values too large for f64, e.g. huge masses).
fn evaluate(
    model: &Model,
    s: &State,
    k_index: usize,
    l10: ParamLayout,
    l16: ParamLayout,
) -> Result<serde_json::Value, String> {
    // Joint space first, then reduced to the coordinates (mimic joints).
    let (q, qd, qdd) = (
        mimic::positions(model, &s.q),
        mimic::rates(model, &s.qd),
        mimic::rates(model, &s.qdd),
    );
    let tau = mimic::reduce(
        model,
        rnea::inverse_dynamics(model, &q, &qd, &qdd).as_slice(),
    );
    let y10 = mimic::reduce_rows(model, &regressor(model, l10, &q, &qd, &qdd));
    let y16 = mimic::reduce_rows(model, &regressor(model, l16, &q, &qd, &qdd));
    let h = mimic::congruence(model, &mass_matrix(model, &q));
    // The Christoffel-consistent C (`Ḣ − 2C` skew), which the Slotine–Li
    // regressor uses; in the coordinates `Gᵀ C G` like H (q̇ = G q̇_c).
    let c = mimic::congruence(model, &coriolis_matrix(model, &q, &qd));
    let g = mimic::reduce(model, gravity_torque(model, &q).as_slice());
    for (name, values) in [
        ("tau", &tau[..]),
        ("Y10", y10.as_slice()),
        ("Y16", y16.as_slice()),
        ("H", h.as_slice()),
        ("C", c.as_slice()),
        ("g", &g[..]),
    ] {
        if values.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "state {k_index}: {name} is not finite (the model's values or the state are too large for f64)"
            ));
        }
    }
    let mut result = json!({
        "q": s.q, "qd": s.qd, "qdd": s.qdd,
        "tau": tau,
        "Y10": rows(&y10),
        "Y16": rows(&y16),
        "H": rows(&h),
        "C": rows(&c),
        "g": g,
    });
    if let Some(frame) = model.tool.as_ref().and_then(|t| model.frame(t)) {
        result["tool"] = tool_result(model, frame, s, k_index)?;
    }
    Ok(result)
}

/// The tool frame's pose, Jacobian, `J̇` and `J̇ q̇` at one state.
fn tool_result(
    model: &Model,
    frame: &Frame,
    s: &State,
    k_index: usize,
) -> Result<serde_json::Value, String> {
    let k = tool_kinematics_in_coordinates(model, frame, &s.q, &s.qd);
    let by_rows = |columns: &[[f64; 6]]| -> Vec<Vec<f64>> {
        (0..6)
            .map(|r| columns.iter().map(|c| c[r]).collect())
            .collect()
    };
    let (jacobian, jacobian_rate) = (by_rows(&k.columns), by_rows(&k.column_rates));
    let rotation: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|c| k.rotation[(r, c)]).collect())
        .collect();
    let values = k
        .position
        .iter()
        .chain(&k.bias)
        .chain(jacobian.iter().flatten())
        .chain(jacobian_rate.iter().flatten());
    if values.copied().any(|x: f64| !x.is_finite()) {
        return Err(format!(
            "state {k_index}: the tool kinematics are not finite"
        ));
    }
    Ok(json!({
        "name": frame.name,
        "position": k.position.as_slice(),
        "rotation": rotation,
        "J": jacobian,
        "Jdot_qd": k.bias,
        "Jdot": jacobian_rate,
    }))
}

pub fn run(args: &EvalArgs) -> Result<(), String> {
    let loaded = args.model.load()?;
    let model: Model = if args.drive {
        loaded
    } else {
        loaded.rigid_only()
    };
    let l10 = ParamLayout::new(ParamKind::Ten, args.drive);
    let l16 = ParamLayout::new(ParamKind::Sixteen, args.drive);
    let theta10 = l10.nominal(&model);
    let theta16 = l16.nominal(&model);
    for (name, theta) in [("theta10", &theta10), ("theta16", &theta16)] {
        if theta.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "{name} of the model is not finite (values too large for f64)"
            ));
        }
    }
    if args.json {
        return print_json(args, &model, [l10, l16], [&theta10, &theta16]);
    }
    say!(
        "model {} ({} joints: {})",
        dynreg_codegen::sanitize::display(&model.name),
        model.nq(),
        dynreg_codegen::sanitize::display(&model.coordinate_names().join(", "))
    );
    let names = l10.names(&model);
    let mut count = 0usize;
    for_each_state(args, |s| {
        s.check(count, model.nq())?;
        let r = evaluate(&model, &s, count, l10, l16)?;
        print_state(count, &r, &names, theta10.len(), model.nq());
        count += 1;
        Ok(())
    })
}

/// `--json`: the model's names and nominal parameters, then each state's
/// results as it is computed (streamed, so a long `--states` file does
/// not wait for the last state).
fn print_json(
    args: &EvalArgs,
    model: &Model,
    [l10, l16]: [ParamLayout; 2],
    [theta10, theta16]: [&DVector<f64>; 2],
) -> Result<(), String> {
    let header = json!({
        "model": model.name,
        "joint_names": model.coordinate_names(),
        "param_names10": l10.names(model),
        "param_names16": l16.names(model),
        "theta10": theta10.as_slice(),
        "theta16": theta16.as_slice(),
    });
    let header = serde_json::to_string_pretty(&header).map_err(|e| e.to_string())?;
    // The header object without its closing brace, then the states as
    // they are computed.
    say_inline!(
        "{},\n  \"states\": [",
        header.trim_end().trim_end_matches('}').trim_end()
    );
    let mut count = 0usize;
    for_each_state(args, |s| {
        s.check(count, model.nq())?;
        let result = evaluate(model, &s, count, l10, l16)?;
        let text = serde_json::to_string(&result).map_err(|e| e.to_string())?;
        say_inline!("{}\n    {text}", if count == 0 { "" } else { "," });
        count += 1;
        Ok(())
    })?;
    say!("\n  ]\n}}");
    Ok(())
}

fn print_state(k: usize, r: &serde_json::Value, names: &[String], params: usize, dof: usize) {
    say!("\nstate {k}: q = {}", r["q"]);
    say!("  tau = {}", r["tau"]);
    say!("  g   = {}", r["g"]);
    say!("  H   =");
    for row in r["H"].as_array().into_iter().flatten() {
        say!("    {row}");
    }
    say!("  C   =");
    for row in r["C"].as_array().into_iter().flatten() {
        say!("    {row}");
    }
    say!("  Y10 ({dof} × {params}), nonzero entries:");
    for (i, row) in r["Y10"].as_array().into_iter().flatten().enumerate() {
        for (c, v) in row.as_array().into_iter().flatten().enumerate() {
            if v.as_f64().is_some_and(|x| x != 0.0) {
                say!("    Y[{i}][{}] = {v}", names[c]);
            }
        }
    }
}

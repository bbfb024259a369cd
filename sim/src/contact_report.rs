//! What a contact experiment writes: `trace.csv`, SVG plots (the tool path
//! with the walls, the pressing force against the target impedance's, the
//! estimate against the truth, the torques against their limits) and
//! `summary.json` with the figures per controller and the choices.

use std::path::Path;

use serde_json::{Value, json};

use crate::contact_run::{ContactTrace, norm3};
use crate::experiments::task::ContactOutcome;
use crate::report::plot_xy;

type Series = Vec<(String, Vec<(f64, f64)>)>;

fn rms(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v * v, c + 1));
    (count > 0).then(|| (sum / count as f64).sqrt())
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    norm3(&[a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

/// The largest `100 |estimate − truth| / |truth|` over `samples`.
fn max_deviation(trace: &ContactTrace, samples: &[usize], true_value: f64) -> Option<f64> {
    samples
        .iter()
        .filter_map(|&k| trace.estimate[k])
        .map(|e| 100.0 * (e - true_value).abs() / true_value.abs())
        .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))))
}

/// The figures of one controller.
pub fn summary_entry(
    trace: &ContactTrace,
    limit: Option<&[f64]>,
    outcome: &ContactOutcome,
) -> Value {
    let samples = 0..trace.t.len();
    let free: Vec<usize> = samples.clone().filter(|&k| !trace.in_contact[k]).collect();
    let contact: Vec<usize> = samples.clone().filter(|&k| trace.in_contact[k]).collect();
    let outside = trace.outside_impacts(outcome.impact_transient_s);
    let sustained: Vec<usize> = contact.iter().copied().filter(|&k| outside[k]).collect();
    let estimate_name = outcome.estimate_name;
    let saturated = limit.map_or(0, |l| {
        trace
            .tau
            .iter()
            .filter(|tau| tau.iter().zip(l).any(|(t, l)| t.abs() >= l * (1.0 - 1e-9)))
            .count()
    });
    let mut estimates = serde_json::Map::new();
    if let Some(Some(e)) = trace.estimate.last() {
        estimates.insert(estimate_name.into(), json!(e));
    }
    json!({
        "free_motion_rms_error_m": rms(free.iter().map(|&k| distance(&trace.position[k], &trace.virtual_position[k]))),
        "contact_force_rms_error_N": rms(contact.iter().map(|&k| distance(&trace.force[k], &trace.target_force[k]))),
        "sustained_contact_force_rms_error_N": rms(sustained.iter().map(|&k| distance(&trace.force[k], &trace.target_force[k]))),
        "max_contact_force_N": trace.force.iter().map(norm3).fold(0.0, f64::max),
        "max_abs_torque_Nm": trace.tau.iter().flatten().fold(0.0f64, |m, t| m.max(t.abs())),
        "rms_torque_Nm": rms(trace.tau.iter().map(|tau| tau.iter().map(|t| t * t).sum::<f64>().sqrt())),
        "saturated_fraction": saturated as f64 / trace.t.len().max(1) as f64,
        "final_estimates": estimates,
        "estimate_max_deviation_in_contact_pct": max_deviation(trace, &contact, outcome.true_value),
        "estimate_max_deviation_in_sustained_contact_pct": max_deviation(trace, &sustained, outcome.true_value),
        "rejected_samples": trace.rejected,
        "contact_samples": contact.len(),
        "contact_interval_s": contact.first().zip(contact.last()).map(|(a, b)| [trace.t[*a], trace.t[*b]]),
        "max_orientation_error_deg": outcome.orientation_task.then(|| trace.orientation_error.iter().fold(0.0f64, |m, e| m.max(e.to_degrees()))),
        "rms_orientation_error_deg": outcome.orientation_task.then(|| rms(trace.orientation_error.iter().map(|e| e.to_degrees()))).flatten(),
        "diverged_at_s": trace.diverged_at,
    })
}

fn write_csv(path: &Path, outcome: &ContactOutcome) -> Result<(), String> {
    let mut out = String::from(
        "controller,t,x,y,z,x_v,y_v,z_v,x_r,y_r,z_r,f_x,f_y,f_z,f_meas_x,f_meas_y,f_meas_z,\
         f_target_x,f_target_y,f_target_z,in_contact,orientation_error_deg,estimate",
    );
    let n = outcome
        .traces
        .values()
        .next()
        .map_or(0, |(t, _)| t.tau.first().map_or(0, Vec::len));
    for i in 0..n {
        out += &format!(",tau{}", i + 1);
    }
    out.push('\n');
    let join = |v: &[f64; 3]| format!("{:.6e},{:.6e},{:.6e}", v[0], v[1], v[2]);
    for (name, (trace, _)) in &outcome.traces {
        for k in 0..trace.t.len() {
            let reference = trace.reference_position[k].map_or(",,".to_string(), |r| join(&r));
            out += &format!(
                "{name},{:.4},{},{},{reference},{},{},{},{},{:.4},{}",
                trace.t[k],
                join(&trace.position[k]),
                join(&trace.virtual_position[k]),
                join(&trace.force[k]),
                join(&trace.measured_force[k]),
                join(&trace.target_force[k]),
                u8::from(trace.in_contact[k]),
                trace.orientation_error[k].to_degrees(),
                trace.estimate[k].map_or(String::new(), |e| format!("{e:.6}")),
            );
            for t in &trace.tau[k] {
                out += &format!(",{t:.6e}");
            }
            out.push('\n');
        }
    }
    std::fs::write(path, out).map_err(|e| format!("{}: {e}", path.display()))
}

fn path_series(outcome: &ContactOutcome, names: &[String]) -> Series {
    let view = &outcome.path_view;
    let project = |p: &[f64; 3]| view.project(p);
    let mut series: Series = Vec::new();
    if let Some((first, _)) = names.first().and_then(|n| outcome.traces.get(n)) {
        series.push((
            "virtual x_v".into(),
            first.virtual_position.iter().map(project).collect(),
        ));
    }
    for name in names {
        if let Some((trace, _)) = outcome.traces.get(name) {
            series.push((name.clone(), trace.position.iter().map(project).collect()));
        }
    }
    let (lo, hi) = series
        .iter()
        .flat_map(|(_, s)| s.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(x, y)| {
            (lo.min(x).min(y), hi.max(x).max(y))
        });
    let reach = (hi - lo).max(1e-3);
    for (k, wall) in outcome.walls.iter().enumerate() {
        if let Some(segment) = view.wall_line(wall, reach) {
            series.push((format!("wall {}", k + 1), segment));
        }
    }
    series
}

fn time_series(
    outcome: &ContactOutcome,
    names: &[String],
    value: &dyn Fn(&ContactTrace, usize) -> Option<f64>,
) -> Series {
    names
        .iter()
        .filter_map(|n| outcome.traces.get(n).map(|(t, _)| (n, t)))
        .map(|(n, t)| {
            (
                n.clone(),
                (0..t.t.len())
                    .filter_map(|k| value(t, k).map(|v| (t.t[k], v)))
                    .collect(),
            )
        })
        .filter(|(_, s): &(String, Vec<(f64, f64)>)| !s.is_empty())
        .collect()
}

fn plots(
    out: &Path,
    outcome: &ContactOutcome,
    label: &str,
    names: &[String],
) -> Result<(), String> {
    let name = outcome.name;
    let labels = &outcome.path_view.labels;
    plot_xy(
        &out.join(format!("{label}_path.svg")),
        &format!("{name}: tool path ({label})"),
        (labels[0], labels[1]),
        &path_series(outcome, names),
    )?;
    let mut forces = time_series(outcome, names, &|t, k| Some(norm3(&t.force[k])));
    let targets = time_series(outcome, names, &|t, k| {
        t.in_contact[k].then(|| norm3(&t.target_force[k]))
    });
    forces.extend(targets.into_iter().map(|(n, s)| (format!("{n} target"), s)));
    plot_xy(
        &out.join(format!("{label}_force.svg")),
        &format!("{name}: contact force |F| and the target impedance's ({label})"),
        ("t (s)", "N"),
        &forces,
    )?;
    estimate_plot(out, outcome, label, names)?;
    torque_plot(out, outcome, label, names)
}

/// The adapted estimate of every law beside the true value (when the laws
/// adapt one).
fn estimate_plot(
    out: &Path,
    outcome: &ContactOutcome,
    label: &str,
    names: &[String],
) -> Result<(), String> {
    let mut estimates = time_series(outcome, names, &|t, k| t.estimate[k]);
    if estimates.is_empty() {
        return Ok(());
    }
    let t_end = outcome
        .traces
        .values()
        .map(|(t, _)| t.t.last().copied().unwrap_or(0.0))
        .fold(0.0, f64::max);
    estimates.push((
        "true value".into(),
        vec![(0.0, outcome.true_value), (t_end, outcome.true_value)],
    ));
    plot_xy(
        &out.join(format!("{label}_estimate.svg")),
        &format!(
            "{}: estimated {} ({label})",
            outcome.name, outcome.estimate_name
        ),
        ("t (s)", "kg"),
        &estimates,
    )
}

/// Every law's joint torques, divided by the limits where a law has them.
fn torque_plot(
    out: &Path,
    outcome: &ContactOutcome,
    label: &str,
    names: &[String],
) -> Result<(), String> {
    let mut torques: Series = Vec::new();
    for n in names {
        let Some((trace, limit)) = outcome.traces.get(n) else {
            continue;
        };
        let joints = trace.tau.first().map_or(0, Vec::len);
        for i in 0..joints {
            let scale = limit.as_ref().map_or(1.0, |l| l[i]);
            let samples = trace.t.iter().zip(&trace.tau);
            let curve = samples.map(|(t, tau)| (*t, tau[i] / scale)).collect();
            torques.push((format!("{n} τ{}", i + 1), curve));
        }
    }
    let normalised = names
        .iter()
        .any(|n| outcome.traces.get(n).is_some_and(|(_, l)| l.is_some()));
    plot_xy(
        &out.join(format!("{label}_torque.svg")),
        &format!(
            "{}: joint torques{} ({label})",
            outcome.name,
            if normalised { " / limit" } else { "" }
        ),
        ("t (s)", if normalised { "τ / τ_limit" } else { "N·m" }),
        &torques,
    )
}

/// Writes CSV, plots and `summary.json` of `outcome` into `out`; returns a
/// one-line summary per controller.
///
/// # Errors
/// I/O and plotting failures, naming the file.
pub fn write(out: &Path, outcome: &ContactOutcome) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    write_csv(&out.join("trace.csv"), outcome)?;
    for (label, names) in &outcome.plots {
        plots(out, outcome, label, names)?;
    }
    let controllers: serde_json::Map<String, Value> = outcome
        .traces
        .iter()
        .map(|(n, (t, l))| (n.clone(), summary_entry(t, l.as_deref(), outcome)))
        .collect();
    let summary = json!({
        "experiment": outcome.name,
        "impact_transient_s": outcome.impact_transient_s,
        "controllers": controllers,
        "choices": outcome.choices,
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    let summary_path = out.join("summary.json");
    std::fs::write(&summary_path, &text).map_err(|e| format!("{}: {e}", summary_path.display()))?;
    let mut lines = vec![format!("{}: wrote {}", outcome.name, out.display())];
    for (n, entry) in &controllers {
        let get = |k: &str| {
            entry[k]
                .as_f64()
                .map_or("-".to_string(), |v| format!("{v:.4}"))
        };
        lines.push(format!(
            "  {n:<26} free-motion RMS {} m, contact force RMS error {} N, max force {} N, max |τ| {} N·m, final {} {}",
            get("free_motion_rms_error_m"),
            get("contact_force_rms_error_N"),
            get("max_contact_force_N"),
            get("max_abs_torque_Nm"),
            outcome.estimate_name,
            entry["final_estimates"][outcome.estimate_name].as_f64().map_or("-".to_string(), |v| format!("{v:.3}")),
        ));
    }
    Ok(lines)
}

//! `dynreg simulate`: the thesis's Chapter 2 experiments in simulation
//! (digest §8.3 items 1 and 2). Every value the thesis does not give is a
//! stated choice, written into `summary.json` under `"choices"`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use dynreg_codegen::{LoadOptions, Model, dh};
use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::computed_torque::ComputedTorque;
use dynreg_runtime::craig::Craig;
use dynreg_runtime::pd::Pd;
use dynreg_runtime::slotine_li::SlotineLi;
use dynreg_runtime::slotine_li_modified::{Law, ModifiedSlotineLi};
use dynreg_runtime::{ControlError, Desired, Measurement, RobotModel};
use nalgebra::Vector3;
use plotters::prelude::*;
use serde_json::{Value, json};

use crate::sim::{Controller, Payload, Setup, Trace, run};

dynreg_runtime::impl_robot_model!(Puma, dynreg::puma560_drive);
dynreg_runtime::impl_robot_model!(CaseStudy, dynreg::case_study_4dof);

#[derive(Clone, Copy, ValueEnum)]
pub enum Experiment {
    /// Case study 2.3.10: 4-DOF arm, unknown load; modified Slotine–Li vs Craig.
    #[value(name = "case-study-4dof")]
    CaseStudy4dof,
    /// §2.4: PUMA 560 joints 1–3, payload 6 → 6.42 → 6.93 kg; PD, computed torque, adaptive, rate sweep.
    PumaPayload,
}

#[derive(Args)]
pub struct SimulateArgs {
    #[arg(value_enum)]
    experiment: Experiment,
    /// Output directory for CSV, SVG plots and summary.json.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Seed of the measurement noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Position measurement noise, standard deviation in rad (finite, ≥ 0).
    #[arg(long, default_value_t = 0.0, value_parser = parse_noise, allow_hyphen_values = true)]
    noise: f64,
}

fn parse_noise(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!(
            "'{text}' is not a noise level: expected a finite standard deviation ≥ 0 in rad"
        )),
    }
}

/// Settle tolerance on the max-norm joint error: 1° (the thesis's bound
/// for the PUMA experiment).
const SETTLE_TOLERANCE: f64 = std::f64::consts::PI / 180.0;

/// An adaptive controller bound to its model type.
struct Adaptive<C, M> {
    controller: C,
    model: std::marker::PhantomData<M>,
    /// Maps the adapted parameter to the reported estimate.
    offset: f64,
}

macro_rules! controller_impl {
    ($ty:ty, $n:expr, $model:ty) => {
        impl Controller<$n> for $ty {
            fn step(
                &mut self,
                m: &Measurement<f64, $n>,
                d: &Desired<f64, $n>,
                dt: f64,
            ) -> Result<[f64; $n], ControlError> {
                <$ty>::step::<$model>(self, m, d, dt)
            }
            fn estimate(&self) -> Option<f64> {
                None
            }
        }
    };
}
controller_impl!(Pd<f64, 6, 78>, 6, Puma);
controller_impl!(ComputedTorque<f64, 6, 78>, 6, Puma);

/// The adaptive controllers report `offset + θ̂_u[0]`.
macro_rules! adaptive_impl {
    ($($controller:ident),*) => {$(
        impl<const N: usize, const P: usize, M: RobotModel<N, P, Scalar = f64>> Controller<N>
            for Adaptive<$controller<f64, N, P, 1>, M>
        {
            fn step(&mut self, m: &Measurement<f64, N>, d: &Desired<f64, N>, dt: f64) -> Result<[f64; N], ControlError> {
                self.controller.step::<M>(m, d, dt)
            }
            fn estimate(&self) -> Option<f64> {
                Some(self.offset + self.controller.adaptation.estimate[0])
            }
        }
    )*};
}
adaptive_impl!(ModifiedSlotineLi, SlotineLi, Craig);

/// The shipped models the experiments simulate, embedded in the binary so
/// that an installed `dynreg` works without the source tree.
const SHIPPED: [(&str, &str); 2] = [
    ("puma560.toml", include_str!("../../models/puma560.toml")),
    (
        "case_study_4dof.toml",
        include_str!("../../models/case_study_4dof.toml"),
    ),
];

/// A shipped model, with (`drive`) or without rotor inertia and friction.
fn model(name: &str, drive: bool) -> Result<Model, String> {
    let (_, text) = SHIPPED
        .iter()
        .find(|(file, _)| *file == name)
        .ok_or_else(|| format!("no shipped model '{name}'"))?;
    let file = format!("models/{name} (embedded)");
    let model = dh::from_str(text, &file, &LoadOptions::default()).map_err(|e| e.to_string())?;
    Ok(if drive { model } else { model.rigid_only() })
}

fn summary_entry(trace: &Trace, estimate_name: &str) -> Value {
    let mut estimates = serde_json::Map::new();
    if let Some(Some(e)) = trace.estimate.last() {
        estimates.insert(estimate_name.into(), json!(e));
    }
    json!({
        "settle_time_s": trace.settle_time(SETTLE_TOLERANCE),
        "rms_error_after_1s_rad": if trace.diverged_at.is_some() { Value::Null } else { json!(trace.rms_after(1.0)) },
        "max_error_after_1s_rad": (0..trace.t.len()).filter(|&k| trace.t[k] >= 1.0).map(|k| trace.max_error(k)).fold(0.0, f64::max),
        "max_abs_torque": trace.tau.iter().flatten().fold(0.0f64, |m, t| m.max(t.abs())),
        "rejected_samples": trace.rejected,
        "diverged_at_s": trace.diverged_at,
        "final_estimates": estimates,
    })
}

fn write_csv(path: &Path, traces: &BTreeMap<String, Trace>) -> Result<(), String> {
    let mut out = String::from("controller,t,payload_kg,estimate,max_error_rad");
    let n = traces
        .values()
        .next()
        .map_or(0, |t| t.error.first().map_or(0, Vec::len));
    for i in 0..n {
        out += &format!(",error{}_rad,tau{}", i + 1, i + 1);
    }
    out.push('\n');
    for (name, trace) in traces {
        for k in 0..trace.t.len() {
            out += &format!(
                "{name},{:.4},{},{},{:.6e}",
                trace.t[k],
                trace.payload[k],
                trace.estimate[k].map_or(String::new(), |e| format!("{e:.6}")),
                trace.max_error(k)
            );
            for i in 0..n {
                out += &format!(",{:.6e},{:.6e}", trace.error[k][i], trace.tau[k][i]);
            }
            out.push('\n');
        }
    }
    std::fs::write(path, out).map_err(|e| format!("{}: {e}", path.display()))
}

/// Line plot of one quantity per controller.
fn plot(
    path: &Path,
    title: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let root = SVGBackend::new(path, (960, 540)).into_drawing_area();
    let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let points = series.iter().flat_map(|(_, s)| s.iter());
    let (t_max, y_min, y_max) = points.fold(
        (0.0f64, f64::INFINITY, f64::NEG_INFINITY),
        |(t, lo, hi), &(x, y)| (t.max(x), lo.min(y), hi.max(y)),
    );
    let pad = ((y_max - y_min) * 0.05).max(1e-9);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_max.max(1e-9), (y_min - pad)..(y_max + pad))
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_label)
        .draw()
        .map_err(|e| fail(&e))?;
    for (k, (name, data)) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(data.iter().copied(), color.stroke_width(2)))
            .map_err(|e| fail(&e))?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

fn error_series(
    traces: &BTreeMap<String, Trace>,
    names: &[&str],
) -> Vec<(String, Vec<(f64, f64)>)> {
    names
        .iter()
        .filter_map(|n| {
            traces.get(*n).map(|t| {
                (
                    n.to_string(),
                    (0..t.t.len())
                        .map(|k| (t.t[k], t.max_error(k).to_degrees()))
                        .collect(),
                )
            })
        })
        .collect()
}

fn estimate_series(
    traces: &BTreeMap<String, Trace>,
    names: &[&str],
) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = names
        .iter()
        .filter_map(|n| {
            traces.get(*n).map(|t| {
                (
                    n.to_string(),
                    (0..t.t.len())
                        .filter_map(|k| t.estimate[k].map(|e| (t.t[k], e)))
                        .collect(),
                )
            })
        })
        .collect();
    if let Some(t) = names.first().and_then(|n| traces.get(*n)) {
        out.push((
            "true value".into(),
            t.t.iter().copied().zip(t.payload.iter().copied()).collect(),
        ));
    }
    out
}

fn puma_desired(t: f64) -> Desired<f64, 6> {
    let w = 0.628;
    let amp = [60.0f64, 50.0, 40.0, 0.0, 0.0, 0.0].map(f64::to_radians);
    let offset = [0.0, -90.0f64.to_radians(), 0.0, 0.0, 0.0, 0.0];
    Desired {
        q: std::array::from_fn(|i| offset[i] + amp[i] * (w * t).sin()),
        qd: std::array::from_fn(|i| amp[i] * w * (w * t).cos()),
        qdd: std::array::from_fn(|i| -amp[i] * w * w * (w * t).sin()),
    }
}

fn puma_payload(args: &SimulateArgs) -> Result<(BTreeMap<String, Trace>, Value), String> {
    let plant = model("puma560.toml", true)?;
    let com = [0.0, 0.0, 0.1];
    let payload = Payload {
        body: 5,
        com: Vector3::from(com),
        schedule: vec![(0.0, 6.0), (4.0, 6.42), (8.0, 6.93)],
    };
    let column: [f64; 78] = unit_point_mass(50, com).ok_or("payload block outside the layout")?;
    let with_mass =
        |m: f64| -> [f64; 78] { std::array::from_fn(|k| Puma::theta_nominal()[k] + m * column[k]) };
    let torque_limit = [97.6, 186.4, 89.4, 24.2, 20.1, 21.3];
    let setup = |rate_hz: f64| Setup {
        plant: &plant,
        payload: Some(payload.clone()),
        q0: puma_desired(0.0).q,
        desired: &puma_desired,
        rate_hz,
        duration: 12.0,
        torque_limit: Some(torque_limit),
        noise: args.noise,
        seed: args.seed,
        measure_acceleration: false,
    };
    let adaptive = |lambda: f64,
                    k: [f64; 6]|
     -> Result<Adaptive<ModifiedSlotineLi<f64, 6, 78, 1>, Puma>, String> {
        let adaptation = Adaptation::new(
            Puma::theta_nominal(),
            column.map(|x| [x]),
            [10.0],
            [20.0],
            [0.0],
            [30.0],
        )
        .map_err(|e| format!("{e:?}"))?;
        Ok(Adaptive {
            controller: ModifiedSlotineLi {
                lambda: [lambda; 6],
                k,
                law: Law::Standard,
                adaptation,
                torque_limit: Some(torque_limit),
            },
            model: std::marker::PhantomData,
            offset: 0.0,
        })
    };
    let k = [60.0, 60.0, 30.0, 1.0, 1.0, 1.0];
    let mut traces = BTreeMap::new();
    let mut pd = Pd {
        kp: [900.0, 900.0, 600.0, 20.0, 20.0, 20.0],
        kv: [60.0, 60.0, 40.0, 1.0, 1.0, 1.0],
        gravity_theta: None,
        torque_limit: Some(torque_limit),
    };
    traces.insert("pd".to_string(), run(&setup(200.0), &mut pd)?);
    let mut ct_right = ComputedTorque::critically_damped([10.0; 6], with_mass(6.0));
    traces.insert(
        "computed_torque_6kg".to_string(),
        run(&setup(200.0), &mut ct_right)?,
    );
    let mut ct_wrong = ComputedTorque::critically_damped([10.0; 6], with_mass(10.0));
    traces.insert(
        "computed_torque_10kg".to_string(),
        run(&setup(200.0), &mut ct_wrong)?,
    );
    for rate in [200.0, 133.0, 100.0] {
        traces.insert(
            format!("adaptive_{rate:.0}hz"),
            run(&setup(rate), &mut adaptive(10.0, k)?)?,
        );
    }
    traces.insert(
        "adaptive_40hz".to_string(),
        run(&setup(40.0), &mut adaptive(10.0, k)?)?,
    );
    traces.insert(
        "adaptive_40hz_low_gains".to_string(),
        run(&setup(40.0), &mut adaptive(4.0, k.map(|x| 0.4 * x))?)?,
    );
    let choices = json!({
        "trajectory": "theta1 = 60 sin(0.628 t), theta2 = 50 sin(0.628 t) - 90, theta3 = 40 sin(0.628 t) deg (thesis); wrist joints held at 0",
        "plant": "models/puma560.toml with its rotor inertias and viscous friction (Table 2.2), generic forward dynamics, RK4 at <= 0.5 ms; controllers use the generated puma560_drive module (78 parameters) with the nominal values",
        "payload": "point mass at [0, 0, 0.1] m in the link-6 frame; 6 kg, 6.42 kg from t = 4 s, 6.93 kg from t = 8 s",
        "torque_limits_Nm": torque_limit,
        "pd": "Kp = [900, 900, 600, 20, 20, 20], Kv = [60, 60, 40, 1, 1, 1], no gravity compensation",
        "computed_torque": "critically damped, omega = 10 rad/s, payload model 6 kg (right) or 10 kg (wrong)",
        "adaptive": "modified Slotine-Li [2.107]-[2.112], lambda = 10, K = [60, 60, 30, 1, 1, 1], Gamma = 20, payload mass unknown, start 10 kg, bounds [0, 30] kg; low gains at 40 Hz: lambda = 4, K x 0.4",
        "duration_s": 12.0,
        "noise_rad": args.noise,
        "seed": args.seed,
    });
    Ok((traces, choices))
}

fn case_study_desired(t: f64) -> Desired<f64, 4> {
    use std::f64::consts::PI;
    let c = [8.0 * PI / 9.0, 2.0 * PI / 3.0, PI / 4.0, 15.0 * PI / 18.0];
    let a = [4.0 * PI / 9.0, PI / 3.0, PI / 4.0, 8.0 * PI / 18.0];
    let w = PI;
    // f_i(ωt) = sin ωt, cos(ωt/2), sin(ωt/3), cos(ωt/4) and derivatives.
    let (s1, c1) = (w * t).sin_cos();
    let (s2, c2) = (w * t / 2.0).sin_cos();
    let (s3, c3) = (w * t / 3.0).sin_cos();
    let (s4, c4) = (w * t / 4.0).sin_cos();
    let f = [s1, c2, s3, c4];
    let fd = [w * c1, -w / 2.0 * s2, w / 3.0 * c3, -w / 4.0 * s4];
    let fdd = [
        -w * w * s1,
        -w * w / 4.0 * c2,
        -w * w / 9.0 * s3,
        -w * w / 16.0 * c4,
    ];
    Desired {
        q: std::array::from_fn(|i| c[i] + a[i] * f[i]),
        qd: std::array::from_fn(|i| a[i] * fd[i]),
        qdd: std::array::from_fn(|i| a[i] * fdd[i]),
    }
}

fn case_study(args: &SimulateArgs) -> Result<(BTreeMap<String, Trace>, Value), String> {
    const GAMMA: f64 = 2.0;
    // The model's link 4 holds m4 = 0.5 kg plus the 0.5 kg load at
    // [0.1, 0, 0]; the load is the unknown, so θ_known excludes it.
    let plant = model("case_study_4dof.toml", false)?;
    let com = [0.1, 0.0, 0.0];
    let column: [f64; 40] = unit_point_mass(30, com).ok_or("load block outside the layout")?;
    let known: [f64; 40] = std::array::from_fn(|k| CaseStudy::theta_nominal()[k] - 0.5 * column[k]);
    let payload = Payload {
        body: 3,
        com: Vector3::from(com),
        schedule: vec![(0.0, 0.0)],
    };
    let q0 = case_study_desired(0.0).q.map(|x| 1.2 * x);
    let setup = Setup {
        plant: &plant,
        payload: Some(payload),
        q0,
        desired: &case_study_desired,
        rate_hz: 500.0,
        duration: 2.0,
        torque_limit: None,
        noise: args.noise,
        seed: args.seed,
        measure_acceleration: true,
    };
    let adaptation = || {
        Adaptation::new(known, column.map(|x| [x]), [0.0], [GAMMA], [0.0], [5.0])
            .map_err(|e| format!("{e:?}"))
    };
    let mut traces = BTreeMap::new();
    let mut slotine = Adaptive::<_, CaseStudy> {
        controller: ModifiedSlotineLi {
            lambda: [20.0; 4],
            k: [20.0, 20.0, 10.0, 1.0],
            law: Law::Standard,
            adaptation: adaptation()?,
            torque_limit: None,
        },
        model: std::marker::PhantomData,
        offset: 0.5,
    };
    traces.insert(
        "modified_slotine_li".to_string(),
        run(&setup, &mut slotine)?,
    );
    let mut quasi = Adaptive::<_, CaseStudy> {
        controller: ModifiedSlotineLi {
            lambda: [20.0; 4],
            k: [0.0; 4],
            law: Law::QuasiComputedTorque,
            adaptation: adaptation()?,
            torque_limit: None,
        },
        model: std::marker::PhantomData,
        offset: 0.5,
    };
    traces.insert(
        "modified_slotine_li_quasi_ct".to_string(),
        run(&setup, &mut quasi)?,
    );
    let mut original = Adaptive::<_, CaseStudy> {
        controller: SlotineLi {
            lambda: [20.0; 4],
            k: [20.0, 20.0, 10.0, 1.0],
            adaptation: adaptation()?,
            torque_limit: None,
        },
        model: std::marker::PhantomData,
        offset: 0.5,
    };
    traces.insert(
        "original_slotine_li".to_string(),
        run(&setup, &mut original)?,
    );
    let craig = Craig::new([400.0; 4], [40.0; 4], [10.0; 4], adaptation()?)
        .map_err(|e| format!("{e:?}"))?;
    let mut craig = Adaptive::<_, CaseStudy> {
        controller: craig,
        model: std::marker::PhantomData,
        offset: 0.5,
    };
    traces.insert("craig".to_string(), run(&setup, &mut craig)?);
    for trace in traces.values_mut() {
        // Report m4 (link + load): the true value is 1 kg.
        trace.payload.iter_mut().for_each(|m| *m = 1.0);
    }
    let choices = json!({
        "trajectory": "q_i = c_i + a_i {sin wt, cos(wt/2), sin(wt/3), cos(wt/4)}, c = [8pi/9, 2pi/3, pi/4, 15pi/18], a = [4pi/9, pi/3, pi/4, 8pi/18] (thesis, uncertain reading); w = pi rad/s (not given)",
        "initial_error": "q(0) = 1.2 q_d(0) (20 %)",
        "plant": "models/case_study_4dof.toml: PUMA links 1-4 geometry, point masses; generic forward dynamics, RK4 at <= 0.5 ms",
        "unknown": "m4 = link (0.5 kg) + load; estimate starts at 0.5 kg (load 0), true 1 kg",
        "rate_hz": 500,
        "modified_slotine_li": "lambda = 20, K = [20, 20, 10, 1], Gamma = 2",
        "modified_slotine_li_quasi_ct": "lambda = 20 (K = lambda H implicit), Gamma = 2",
        "original_slotine_li": "[1.32]-[1.36] with the generated Slotine-Li regressor, lambda = 20, K = [20, 20, 10, 1], Gamma = 2",
        "craig": "Kp = 400, Kv = 40, psi = 10 (SPR: 0 < psi < Kv), Gamma = 2, measured acceleration",
        "load_bounds_kg": [0.0, 5.0],
        "noise_rad": args.noise,
        "seed": args.seed,
    });
    Ok((traces, choices))
}

pub fn run_experiment(args: &SimulateArgs) -> Result<(), String> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let (name, estimate_name, (traces, choices), plots): (&str, &str, _, Vec<(&str, Vec<&str>)>) =
        match args.experiment {
            Experiment::CaseStudy4dof => (
                "case-study-4dof",
                "m4",
                case_study(args)?,
                vec![(
                    "errors",
                    vec![
                        "modified_slotine_li",
                        "modified_slotine_li_quasi_ct",
                        "original_slotine_li",
                        "craig",
                    ],
                )],
            ),
            Experiment::PumaPayload => (
                "puma-payload",
                "payload.m",
                puma_payload(args)?,
                vec![
                    (
                        "controllers",
                        vec![
                            "pd",
                            "computed_torque_6kg",
                            "computed_torque_10kg",
                            "adaptive_200hz",
                        ],
                    ),
                    (
                        "rates",
                        vec![
                            "adaptive_200hz",
                            "adaptive_133hz",
                            "adaptive_100hz",
                            "adaptive_40hz",
                            "adaptive_40hz_low_gains",
                        ],
                    ),
                ],
            ),
        };
    write_csv(&args.out.join("trace.csv"), &traces)?;
    for (label, names) in &plots {
        plot(
            &args.out.join(format!("{label}_error.svg")),
            &format!("{name}: max-norm joint error ({label})"),
            "error (deg)",
            &error_series(&traces, names),
        )?;
        let estimates = estimate_series(
            &traces,
            &names
                .iter()
                .copied()
                .filter(|n| traces[*n].estimate.iter().any(Option::is_some))
                .collect::<Vec<_>>(),
        );
        if estimates.len() > 1 {
            plot(
                &args.out.join(format!("{label}_estimate.svg")),
                &format!("{name}: estimated {estimate_name} ({label})"),
                "kg",
                &estimates,
            )?;
        }
    }
    let controllers: serde_json::Map<String, Value> = traces
        .iter()
        .map(|(n, t)| (n.clone(), summary_entry(t, estimate_name)))
        .collect();
    let summary = json!({
        "experiment": name,
        "settle_tolerance_rad": SETTLE_TOLERANCE,
        "controllers": controllers,
        "choices": choices,
    });
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(args.out.join("summary.json"), &text).map_err(|e| e.to_string())?;
    say!("{name}: wrote {}", args.out.display());
    for (n, t) in &traces {
        let settle = t
            .settle_time(SETTLE_TOLERANCE)
            .map_or("never".to_string(), |s| format!("{s:.2} s"));
        let estimate = t
            .estimate
            .last()
            .copied()
            .flatten()
            .map_or(String::new(), |e| {
                format!(", final {estimate_name} {e:.3} kg")
            });
        let diverged = t
            .diverged_at
            .map_or(String::new(), |d| format!(", DIVERGED at {d:.2} s"));
        say!(
            "  {n:<30} settles (1°) {settle:>8}, RMS error after 1 s {:.4}°{estimate}{diverged}",
            t.rms_after(1.0).to_degrees()
        );
    }
    Ok(())
}

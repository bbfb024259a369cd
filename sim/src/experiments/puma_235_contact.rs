//! §3.8: the PUMA 560 with joints 1, 4 and 6 fixed is a vertical planar
//! arm (joints 2, 3, 5). Its tip goes from (1.2, 0) to (−0.6, 1) and back
//! along another path that a hard floor blocks for a while; the mass of the
//! last link with the force sensor (true 1.36 kg) is estimated online from
//! a 3 kg guess by Algorithm 3.2 (update [3.33]) at 200 Hz. Conventional
//! impedance with the exact and with the wrong mass for comparison.

use std::collections::BTreeMap;

use dynreg_codegen::Model;
use dynreg_runtime::RobotModel;
use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::adaptive_impedance_slotine_li::AdaptiveImpedanceSlotineLi;
use dynreg_runtime::force_filter::ForceFilter;
use dynreg_runtime::impedance::{Impedance, TargetImpedance};
use dynreg_runtime::task_space::TaskSpace;
use dynreg_runtime::tirt::{DiagonalImpedance, Tirt};
use serde::Serialize;

use super::task::{ContactOutcome, PathView, Task, Traces};
use super::{PumaPlanar as Arm, choices_json};
use crate::contact::{Environment, Plane};
use crate::contact_run::{AxisImpedance, ContactSetup, run_contact};
use crate::models::shipped;
use crate::plant::Payload;
use crate::task_trajectory::{BezierLeg, PlanarPath, inverse_kinematics};

const N: usize = 3;
/// 10 parameters per body and the drive columns (rotor inertia, viscous
/// and Coulomb friction per joint).
const P: usize = 39;
const M: usize = 3;
/// Task rows: x, y and the rotation about z.
const ROWS: [usize; M] = [0, 1, 5];
/// Block offset of the last body (links 4–6 with the sensor) in θ.
const LAST: usize = 20;

/// Gains of Algorithm 3.2.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Gains {
    /// `Ψ_s` per row.
    pub psi: [f64; M],
    /// `K_d` per row.
    pub kd: [f64; M],
    /// Adaptation gain `Γ`.
    pub adaptation_gain: f64,
}

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct Puma235Contact {
    /// What the plant is.
    pub plant: &'static str,
    /// The force sensor's mass, added at the last body's centre of mass
    /// (kg): Table 3.2's 1.25 kg plus this is the thesis's 1.36 kg.
    pub sensor_mass_kg: f64,
    /// The tip path: out over the top, back along a curve that dips under
    /// the floor's height.
    pub path: PlanarPath,
    /// Start of the inverse kinematics of the first pose (picks the elbow).
    pub initial_guess_rad: [f64; N],
    /// How far the path passes behind the floor at its lowest point (m).
    pub floor_depth_m: f64,
    /// Floor stiffness (N/m) and damping (N·s/m).
    pub floor_stiffness_damping: [f64; 2],
    /// Target impedance per row: mass, damping, stiffness.
    pub target: [[f64; 3]; M],
    /// Algorithm 3.2.
    pub gains: Gains,
    /// Initial estimate of the last body's mass (kg) and its bounds.
    pub initial_mass_kg: f64,
    /// Projection bounds on the estimate (kg).
    pub mass_bounds_kg: [f64; 2],
    /// TIRT contact thresholds: on, off (N).
    pub contact_thresholds_n: [f64; 2],
    /// Force sensor noise σ (N) — the thesis reads forces below 10 N as noise.
    pub force_noise_n: f64,
    /// Time constant of the force filter of every controller (s).
    pub force_filter_s: f64,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Default for Puma235Contact {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Puma235Contact {
            plant: "models/puma_planar_235.toml (Table 3.2 with rotor inertia and viscous friction) with the sensor mass on the last body",
            sensor_mass_kg: 0.11,
            path: PlanarPath {
                legs: vec![
                    BezierLeg {
                        time_s: [0.0, 4.0],
                        from: [1.2, 0.0],
                        control: [0.6, 1.6],
                        to: [-0.6, 1.0],
                        angle_rad: [0.0, 120.0 * deg],
                    },
                    BezierLeg {
                        time_s: [4.0, 4.6],
                        from: [-0.6, 1.0],
                        control: [0.1, 0.9],
                        to: [0.6, 0.3],
                        angle_rad: [120.0 * deg, 20.0 * deg],
                    },
                    BezierLeg {
                        time_s: [4.6, 6.8],
                        from: [0.6, 0.3],
                        control: [0.9, -0.35],
                        to: [1.2, 0.0],
                        angle_rad: [20.0 * deg, 0.0],
                    },
                ],
                z_m: 0.094,
            },
            initial_guess_rad: [-0.39, 0.78, -0.39],
            floor_depth_m: 0.04,
            floor_stiffness_damping: [1e5, 100.0],
            target: [
                [5.0, 400.0, 2000.0],
                [5.0, 400.0, 2000.0],
                [0.5, 20.0, 200.0],
            ],
            gains: Gains {
                psi: [10.0, 10.0, 10.0],
                kd: [200.0, 200.0, 20.0],
                adaptation_gain: 2.0,
            },
            initial_mass_kg: 3.0,
            mass_bounds_kg: [0.1, 10.0],
            contact_thresholds_n: [15.0, 8.0],
            force_noise_n: 3.0,
            force_filter_s: 0.01,
            rate_hz: 200.0,
            duration_s: 9.0,
            seed: 1,
        }
    }
}

/// The run-time values the experiment derives.
#[derive(Clone, Debug, Serialize)]
struct Derived {
    initial_q_rad: [f64; N],
    floor_height_m: f64,
    true_mass_kg: f64,
}

impl Puma235Contact {
    /// Runs the three controllers.
    ///
    /// # Errors
    /// A knot out of reach, a path that meets the floor elsewhere, or a
    /// failing plant.
    pub fn run(&self) -> Result<ContactOutcome, String> {
        let model = shipped("puma_planar_235.toml", true)?;
        let frame = model.frame("tool").ok_or("no tool frame")?.clone();
        let path = &self.path;
        let virtual_trajectory = |t: f64| path.at(t);
        let (floor_x, floor_height) = self.floor_height(&virtual_trajectory)?;
        let (plant, true_mass) = self.plant(&model);
        let environment = self.floor(floor_x, floor_height)?;
        let q0 = inverse_kinematics(
            &model,
            &frame,
            &path.at(0.0).pose,
            &ROWS,
            &self.initial_guess_rad,
        )?;
        let q0: [f64; N] = std::array::from_fn(|i| q0[i]);
        let axis = |r: usize| AxisImpedance {
            damping: self.target[r][1],
            stiffness: self.target[r][2],
        };
        let setup = ContactSetup {
            plant: &plant,
            tool: "tool",
            environment: &environment,
            q0,
            qd0: [0.0; N],
            virtual_trajectory: &virtual_trajectory,
            target: [Some(axis(0)), Some(axis(1)), None],
            rate_hz: self.rate_hz,
            duration: self.duration_s,
            torque_limit: None,
            force_noise_n: self.force_noise_n,
            moment_noise_nm: 0.0,
            seed: self.seed,
        };
        let mut traces = BTreeMap::new();
        let adaptive = run_contact(&setup, &mut self.adaptive_law(true_mass)?)?;
        let exact = run_contact(&setup, &mut self.conventional_law(true_mass, true_mass)?)?;
        let wrong = run_contact(
            &setup,
            &mut self.conventional_law(self.initial_mass_kg, true_mass)?,
        )?;
        traces.insert("algorithm_3_2".to_string(), (adaptive, None));
        traces.insert("conventional_exact_mass".to_string(), (exact, None));
        traces.insert("conventional_wrong_mass".to_string(), (wrong, None));
        let derived = Derived {
            initial_q_rad: q0,
            floor_height_m: floor_height,
            true_mass_kg: true_mass,
        };
        self.outcome(traces, &derived, environment.planes)
    }

    /// The plant: the model with the force sensor on the last link, and the
    /// last link's true mass with it (the 1.25 kg link plus the sensor).
    fn plant(&self, model: &Model) -> (Model, f64) {
        let sensor = Payload {
            body: 2,
            com: [0.062, 0.0, 0.0],
            schedule: vec![(0.0, self.sensor_mass_kg)],
            mass_spread_m: [0.0; 3],
        };
        let plant = sensor.added_to(model, self.sensor_mass_kg);
        (plant, 1.25 + self.sensor_mass_kg)
    }

    /// The floor: a horizontal plane at `floor_height` through `floor_x`.
    fn floor(&self, floor_x: f64, floor_height: f64) -> Result<Environment, String> {
        let [k, c] = self.floor_stiffness_damping;
        let floor = Plane::new([floor_x, floor_height, 0.0], [0.0, 1.0, 0.0], k, c)?;
        Ok(Environment {
            planes: vec![floor],
        })
    }

    /// The outcome: traces, choices and the plotted traces.
    fn outcome(
        &self,
        traces: Traces,
        derived: &Derived,
        walls: Vec<Plane>,
    ) -> Result<ContactOutcome, String> {
        Ok(ContactOutcome {
            name: "puma-235-contact",
            estimate_name: "m_last",
            true_value: derived.true_mass_kg,
            traces,
            choices: serde_json::json!({"experiment": choices_json(self)?, "derived": choices_json(derived)?}),
            plots: vec![(
                "all",
                vec![
                    "algorithm_3_2".into(),
                    "conventional_exact_mass".into(),
                    "conventional_wrong_mass".into(),
                ],
            )],
            walls,
            path_view: PathView::xy(),
            orientation_task: true,
            impact_transient_s: 0.05,
        })
    }

    /// The floor `floor_depth` above the path's lowest point (returned with
    /// that point's x); the rest of the path must stay above it.
    fn floor_height(
        &self,
        path: &dyn Fn(f64) -> dynreg_runtime::task_space::TaskSample<f64>,
    ) -> Result<(f64, f64), String> {
        let samples: Vec<(f64, [f64; 3])> = (0..=(self.duration_s * 100.0) as usize)
            .map(|k| k as f64 / 100.0)
            .map(|t| (t, path(t).pose.position))
            .collect();
        let lowest = samples
            .iter()
            .map(|s| s.1)
            .fold([0.0, f64::INFINITY, 0.0], |best, p| {
                if p[1] < best[1] { p } else { best }
            });
        let height = lowest[1] + self.floor_depth_m;
        let below: Vec<f64> = samples
            .iter()
            .filter(|s| s.1[1] < height)
            .map(|s| s.0)
            .collect();
        let contiguous = below.windows(2).all(|w| w[1] - w[0] < 0.011);
        if !contiguous {
            return Err("the tip path meets the floor more than once; move the knots".into());
        }
        Ok((lowest[0], height))
    }

    fn theta_with_mass(&self, mass: f64, true_mass: f64) -> Result<[f64; P], String> {
        let column: [f64; P] = unit_point_mass(LAST, [0.062, 0.0, 0.0]).ok_or("last block")?;
        let nominal = Arm::theta_nominal();
        // The shipped model has Table 3.2's 1.25 kg; the truth adds the sensor.
        let table = true_mass - self.sensor_mass_kg;
        Ok(std::array::from_fn(|i| {
            nominal[i] + (mass - table) * column[i]
        }))
    }

    fn target(&self) -> ([f64; M], [f64; M], [f64; M]) {
        (
            self.target.map(|r| r[0]),
            self.target.map(|r| r[1]),
            self.target.map(|r| r[2]),
        )
    }

    fn adaptive_law(
        &self,
        true_mass: f64,
    ) -> Result<Task<AdaptiveImpedanceSlotineLi<f64, N, P, 1, M>, Arm>, String> {
        let column: [f64; P] = unit_point_mass(LAST, [0.062, 0.0, 0.0]).ok_or("last block")?;
        let [lo, hi] = self.mass_bounds_kg;
        let adaptation = Adaptation::new(
            self.theta_with_mass(0.0, true_mass)?,
            column.map(|x| [x]),
            [self.initial_mass_kg],
            [self.gains.adaptation_gain],
            [lo],
            [hi],
        )
        .map_err(|e| format!("{e:?}"))?;
        let (m, b, k) = self.target();
        let [on, off] = self.contact_thresholds_n;
        let tirt = Tirt::new(
            DiagonalImpedance::new(m, b, k).map_err(|e| format!("{e:?}"))?,
            on,
            off,
        )
        .map_err(|e| format!("{e:?}"))?;
        let mut law = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new(ROWS).map_err(|e| format!("{e:?}"))?,
            tirt,
            self.gains.psi,
            self.gains.kd,
            adaptation,
        )
        .map_err(|e| format!("{e:?}"))?;
        law.filter = self.filter()?;
        Ok(Task::new(law, 0.0))
    }

    fn conventional_law(
        &self,
        mass: f64,
        true_mass: f64,
    ) -> Result<Task<Impedance<f64, N, P, M>, Arm>, String> {
        let (m, b, k) = self.target();
        Ok(Task::new(
            Impedance {
                target: TargetImpedance::diagonal(m, b, k).map_err(|e| format!("{e:?}"))?,
                task: TaskSpace::new(ROWS).map_err(|e| format!("{e:?}"))?,
                theta: self.theta_with_mass(mass, true_mass)?,
                filter: self.filter()?,
                torque_limit: None,
            },
            0.0,
        ))
    }

    fn filter(&self) -> Result<ForceFilter<f64, M>, String> {
        ForceFilter::new(self.force_filter_s).ok_or_else(|| "bad force filter".to_string())
    }
}

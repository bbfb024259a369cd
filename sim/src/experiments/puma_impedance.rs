//! Beyond the thesis (the design card's PUMA target): the full 6-DOF
//! PUMA 560 with a 6-D impedance, orientation included, presses its tool
//! against a tilted plane with Coulomb friction, slides along it and lifts
//! off, carrying a payload it does not know. Algorithm 3.2 adapting the
//! payload mass against the conventional impedance with the wrong (zero)
//! payload and with the right one.

use std::collections::BTreeMap;

use dynreg_codegen::Model;
use dynreg_codegen::model::Frame;
use dynreg_runtime::RobotModel;
use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::adaptive_impedance_slotine_li::AdaptiveImpedanceSlotineLi;
use dynreg_runtime::force_filter::ForceFilter;
use dynreg_runtime::impedance::{Impedance, TargetImpedance};
use dynreg_runtime::task_space::TaskSpace;
use dynreg_runtime::tirt::{DiagonalImpedance, Tirt};
use serde::Serialize;

use super::task::{ContactOutcome, PathView, Task, Traces};
use super::{Puma, choices_json};
use crate::contact::{Environment, Plane};
use crate::contact_run::{AxisImpedance, ContactSetup, run_contact};
use crate::models::shipped;
use crate::plant::Payload;
use crate::task_trajectory::{CartesianPath, StraightLeg};

const N: usize = 6;
/// Parameters of `puma560_drive`: 10 per body, 3 per joint.
const P: usize = 78;
const M: usize = 6;
const ROWS: [usize; M] = [0, 1, 2, 3, 4, 5];
/// Block offset of the link-6 body in θ, where the payload is.
const LINK6: usize = 50;

/// Target impedance of the translational and the rotational rows.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Target6 {
    /// Translational `M` (kg), `B` (N·s/m), `K` (N/m).
    pub linear: [f64; 3],
    /// Rotational `M` (kg·m²), `B` (N·m·s/rad), `K` (N·m/rad).
    pub angular: [f64; 3],
}

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct PumaImpedance {
    /// What the plant is.
    pub plant: &'static str,
    /// The start configuration: the tool points into the plane, 31° from
    /// vertical.
    pub q0_rad: [f64; N],
    /// How far above the plane the tool starts (m).
    pub start_height_m: f64,
    /// How far behind the plane the virtual trajectory presses (m).
    pub depth_m: f64,
    /// Slide length along the tool's x axis (m).
    pub slide_m: f64,
    /// Leg times: approach, slide, lift (s).
    pub legs_s: [[f64; 2]; 3],
    /// Plane stiffness (N/m), damping (N·s/m), Coulomb friction.
    pub plane: [f64; 3],
    /// The payload: a point mass on link 6.
    pub payload: Payload,
    /// The target impedance.
    pub target: Target6,
    /// Algorithm 3.2: `Ψ_s` (translational, rotational).
    pub psi: [f64; 2],
    /// Algorithm 3.2: `K_d` (translational, rotational).
    pub kd: [f64; 2],
    /// Adaptation gain `Γ`.
    pub adaptation_gain: f64,
    /// Projection bounds on the payload estimate (kg).
    pub payload_bounds_kg: [f64; 2],
    /// TIRT contact thresholds: on, off (N).
    pub contact_thresholds_n: [f64; 2],
    /// Sensor noise σ: force (N), moment (N·m).
    pub noise: [f64; 2],
    /// Force filter time constant (s).
    pub force_filter_s: f64,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Default for PumaImpedance {
    fn default() -> Self {
        PumaImpedance {
            plant: "models/puma560.toml with rotor inertia and friction, plus the payload",
            q0_rad: [0.26, -0.63, 1.97, 0.42, 1.46, 0.0],
            start_height_m: 0.08,
            depth_m: 0.01,
            slide_m: 0.15,
            legs_s: [[0.0, 1.5], [2.0, 4.0], [4.5, 5.5]],
            plane: [1e5, 100.0, 0.2],
            payload: Payload {
                body: 5,
                com: [0.0, 0.0, 0.1],
                schedule: vec![(0.0, 2.0)],
                mass_spread_m: [0.0; 3],
            },
            target: Target6 {
                linear: [5.0, 200.0, 2000.0],
                angular: [0.2, 8.0, 50.0],
            },
            psi: [10.0, 10.0],
            kd: [100.0, 5.0],
            adaptation_gain: 5.0,
            payload_bounds_kg: [0.0, 10.0],
            contact_thresholds_n: [8.0, 4.0],
            noise: [1.0, 0.05],
            force_filter_s: 0.005,
            rate_hz: 500.0,
            duration_s: 6.5,
            seed: 1,
        }
    }
}

/// The run-time values the experiment derives.
#[derive(Clone, Debug, Serialize)]
struct Derived {
    plane_point_m: [f64; 3],
    plane_normal: [f64; 3],
    path: CartesianPath,
}

/// The task geometry derived from the start pose.
struct Geometry {
    path: CartesianPath,
    plane: Plane,
    /// The tool's slide axis at the start (base frame).
    slide: [f64; 3],
    /// The plane's normal as given (minus the approach axis).
    normal: [f64; 3],
}

impl PumaImpedance {
    /// Runs the three controllers.
    ///
    /// # Errors
    /// A failing plant or model (a defect of the build).
    pub fn run(&self) -> Result<ContactOutcome, String> {
        let model = shipped("puma560.toml", true)?;
        let frame = model.frame("tool").ok_or("no tool frame")?.clone();
        let Geometry {
            path,
            plane,
            slide,
            normal,
        } = self.geometry(&model, &frame)?;
        let environment = Environment {
            planes: vec![plane.clone()],
        };
        let plant = self.payload.added_to(&model, self.payload.mass_at(0.0));
        let virtual_trajectory = |t: f64| path.at(t);
        let [_, b, kk] = self.target.linear;
        let axis = AxisImpedance {
            damping: b,
            stiffness: kk,
        };
        let setup = ContactSetup {
            plant: &plant,
            tool: "tool",
            environment: &environment,
            q0: self.q0_rad,
            qd0: [0.0; N],
            virtual_trajectory: &virtual_trajectory,
            target: [Some(axis); 3],
            rate_hz: self.rate_hz,
            duration: self.duration_s,
            torque_limit: None,
            force_noise_n: self.noise[0],
            moment_noise_nm: self.noise[1],
            seed: self.seed,
        };
        let true_payload = self.payload.mass_at(0.0);
        let mut traces = BTreeMap::new();
        let adaptive = run_contact(&setup, &mut self.adaptive_law()?)?;
        let wrong = run_contact(&setup, &mut self.conventional_law(0.0)?)?;
        let exact = run_contact(&setup, &mut self.conventional_law(true_payload)?)?;
        traces.insert("algorithm_3_2".to_string(), (adaptive, None));
        traces.insert("conventional_no_payload".to_string(), (wrong, None));
        traces.insert("conventional_exact_payload".to_string(), (exact, None));
        self.outcome(
            traces,
            true_payload,
            Geometry {
                path,
                plane,
                slide,
                normal,
            },
        )
    }

    /// The report of the three runs: choices, plots and the path's view.
    fn outcome(
        &self,
        traces: Traces,
        true_payload: f64,
        geometry: Geometry,
    ) -> Result<ContactOutcome, String> {
        let Geometry {
            path,
            plane,
            slide,
            normal,
        } = geometry;
        let derived = Derived {
            plane_point_m: plane.point,
            plane_normal: plane.normal,
            path,
        };
        Ok(ContactOutcome {
            name: "puma-impedance",
            estimate_name: "payload",
            true_value: true_payload,
            traces,
            choices: serde_json::json!({"experiment": choices_json(self)?, "derived": choices_json(&derived)?}),
            plots: vec![(
                "all",
                vec![
                    "algorithm_3_2".into(),
                    "conventional_no_payload".into(),
                    "conventional_exact_payload".into(),
                ],
            )],
            walls: vec![plane.clone()],
            path_view: PathView {
                origin: plane.point,
                axes: [slide, normal],
                labels: ["along the slide (m)", "height above the plane (m)"],
            },
            orientation_task: true,
            impact_transient_s: 0.05,
        })
    }

    /// The path (press down along the tool's approach axis, slide along its
    /// slide axis, lift) and the plane under the start, from the start pose.
    fn geometry(&self, model: &Model, frame: &Frame) -> Result<Geometry, String> {
        let start = crate::task_trajectory::tool_pose(model, frame, &self.q0_rad);
        let approach = [
            start.rotation[0][2],
            start.rotation[1][2],
            start.rotation[2][2],
        ];
        let slide = [
            start.rotation[0][0],
            start.rotation[1][0],
            start.rotation[2][0],
        ];
        let along = |p: [f64; 3], d: [f64; 3], s: f64| -> [f64; 3] {
            std::array::from_fn(|k| p[k] + s * d[k])
        };
        let pressed = along(start.position, approach, self.start_height_m + self.depth_m);
        let slid = along(pressed, slide, self.slide_m);
        let lifted = along(slid, approach, -(self.start_height_m + self.depth_m));
        let path = CartesianPath {
            legs: vec![
                StraightLeg {
                    time_s: self.legs_s[0],
                    from: start.position,
                    to: pressed,
                },
                StraightLeg {
                    time_s: self.legs_s[1],
                    from: pressed,
                    to: slid,
                },
                StraightLeg {
                    time_s: self.legs_s[2],
                    from: slid,
                    to: lifted,
                },
            ],
            rotation: start.rotation,
        };
        let normal = approach.map(|x| -x);
        let [k, c, mu] = self.plane;
        let mut plane = Plane::new(
            along(start.position, approach, self.start_height_m),
            normal,
            k,
            c,
        )?;
        plane.friction = mu;
        Ok(Geometry {
            path,
            plane,
            slide,
            normal,
        })
    }

    fn impedance(&self) -> ([f64; M], [f64; M], [f64; M]) {
        let (l, a) = (self.target.linear, self.target.angular);
        let row =
            |i: usize| -> [f64; M] { std::array::from_fn(|k| if k < 3 { l[i] } else { a[i] }) };
        (row(0), row(1), row(2))
    }

    fn theta_with_payload(&self, mass: f64) -> Result<[f64; P], String> {
        let column: [f64; P] = unit_point_mass(LINK6, self.payload.com).ok_or("link-6 block")?;
        let nominal = Puma::theta_nominal();
        Ok(std::array::from_fn(|i| nominal[i] + mass * column[i]))
    }

    fn filter(&self) -> Result<ForceFilter<f64, M>, String> {
        ForceFilter::new(self.force_filter_s).ok_or_else(|| "bad force filter".to_string())
    }

    fn adaptive_law(
        &self,
    ) -> Result<Task<AdaptiveImpedanceSlotineLi<f64, N, P, 1, M>, Puma>, String> {
        let column: [f64; P] = unit_point_mass(LINK6, self.payload.com).ok_or("link-6 block")?;
        let [lo, hi] = self.payload_bounds_kg;
        let adaptation = Adaptation::new(
            self.theta_with_payload(0.0)?,
            column.map(|x| [x]),
            [0.0],
            [self.adaptation_gain],
            [lo],
            [hi],
        )
        .map_err(|e| format!("{e:?}"))?;
        let (m, b, k) = self.impedance();
        let [on, off] = self.contact_thresholds_n;
        let tirt = Tirt::new(
            DiagonalImpedance::new(m, b, k).map_err(|e| format!("{e:?}"))?,
            on,
            off,
        )
        .map_err(|e| format!("{e:?}"))?;
        let split =
            |v: [f64; 2]| -> [f64; M] { std::array::from_fn(|k| if k < 3 { v[0] } else { v[1] }) };
        let mut law = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new(ROWS).map_err(|e| format!("{e:?}"))?,
            tirt,
            split(self.psi),
            split(self.kd),
            adaptation,
        )
        .map_err(|e| format!("{e:?}"))?;
        law.filter = self.filter()?;
        Ok(Task::new(law, 0.0))
    }

    fn conventional_law(
        &self,
        payload: f64,
    ) -> Result<Task<Impedance<f64, N, P, M>, Puma>, String> {
        let (m, b, k) = self.impedance();
        Ok(Task::new(
            Impedance {
                target: TargetImpedance::diagonal(m, b, k).map_err(|e| format!("{e:?}"))?,
                task: TaskSpace::new(ROWS).map_err(|e| format!("{e:?}"))?,
                theta: self.theta_with_payload(payload)?,
                filter: self.filter()?,
                torque_limit: None,
            },
            0.0,
        ))
    }
}

//! §3.7: the 2-DOF vertical planar arm follows an ellipse whose left part
//! is cut by a stiff wall. Conventional impedance with the exact link-2
//! mass and with a wrong one; Algorithm 3.1 (without and with torque
//! saturation at 75 % of its unsaturated peak) and Algorithm 3.2 (the same
//! limit) adapting `m2` from a wrong guess under a noisy force sensor.

use std::collections::BTreeMap;

use dynreg_runtime::RobotModel;
use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::adaptive_impedance_craig::AdaptiveImpedanceCraig;
use dynreg_runtime::adaptive_impedance_slotine_li::AdaptiveImpedanceSlotineLi;
use dynreg_runtime::force_filter::ForceFilter;
use dynreg_runtime::impedance::{Impedance, TargetImpedance};
use dynreg_runtime::task_space::TaskSpace;
use dynreg_runtime::tirt::{DiagonalImpedance, Tirt};
use serde::Serialize;

use super::task::{ContactOutcome, PathView, Task, Traces};
use super::{Impedance2 as Arm, choices_json};
use crate::contact::{Environment, Plane};
use crate::contact_run::{AxisImpedance, ContactSetup, ContactTrace, run_contact};
use crate::models::shipped;
use crate::task_trajectory::{EllipseWithWall, inverse_kinematics, joint_velocity};

const N: usize = 2;
const P: usize = 20;
/// Block offset of link 2 in θ.
const LINK2: usize = 10;

/// A target impedance per task row (the same in x and y).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Target {
    /// `M` (kg).
    pub mass: f64,
    /// `B` (N·s/m).
    pub damping: f64,
    /// `K` (N/m).
    pub stiffness: f64,
}

/// Gains of Algorithm 3.1.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CraigGains {
    /// `Ψ = ψ·1`, `0 < ψ < B/M`.
    pub psi: f64,
    /// Robust gain `γ` (1/s).
    pub robust_gamma: f64,
    /// Adaptation gain `Γ`.
    pub adaptation_gain: f64,
}

/// Gains of Algorithm 3.2.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SlotineLiGains {
    /// `Ψ_s = ψ_s·1`.
    pub psi: f64,
    /// `K_d = k_d·1` (N·s/m).
    pub kd: f64,
    /// Adaptation gain `Γ`.
    pub adaptation_gain: f64,
}

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct ImpedanceWall {
    /// The virtual trajectory.
    pub trajectory: EllipseWithWall,
    /// What the plant is.
    pub plant: &'static str,
    /// The wall.
    pub wall: Plane,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Target of the conventional impedance (`B = 2√(MK)`).
    pub conventional: Target,
    /// Target of the adaptive laws.
    pub adaptive: Target,
    /// True `m2` (link 0.5 kg + payload 0.5 kg at the distal end).
    pub true_m2_kg: f64,
    /// The wrong `m2` of the second conventional run and the adaptive start.
    pub wrong_m2_kg: f64,
    /// Projection bounds on the `m2` estimate.
    pub m2_bounds_kg: [f64; 2],
    /// Algorithm 3.1.
    pub craig: CraigGains,
    /// Algorithm 3.2.
    pub slotine_li: SlotineLiGains,
    /// TIRT contact thresholds on `|F̂|`: on, off (N).
    pub contact_thresholds_n: [f64; 2],
    /// Time constant of the force filter of the adaptive laws (s).
    pub force_filter_s: f64,
    /// Sensor noise σ as a fraction of the sustained contact force
    /// `K · depth` (Gaussian: the peak noise is about 3σ, the thesis's
    /// 15 %). The impact spike (about 1.1 kN: a 10⁵ N/m wall met at
    /// 2.8 m/s) is not the reference: 5 % of it would be more noise than
    /// contact force.
    pub noise_sigma_fraction: f64,
    /// Torque limit as a fraction of Algorithm 3.1's unsaturated peak.
    pub saturation_fraction: f64,
    /// The peak is taken outside this long after each contact onset: the
    /// impact on the 10⁵ N/m wall is a spike of about 1 kN for a few
    /// milliseconds, and 75 % of it would limit nothing else.
    pub impact_transient_s: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Default for ImpedanceWall {
    fn default() -> Self {
        ImpedanceWall {
            trajectory: EllipseWithWall {
                a_m: 1.5,
                b_m: 1.0,
                omega_rad_s: std::f64::consts::PI,
                wall_x_m: -1.2,
                depth_m: 0.01,
                blend_m: 0.01,
            },
            plant: "models/impedance_2dof.toml (m1 = 2 kg, m2 = 1 kg point masses at the distal ends)",
            wall: Plane {
                point: [-1.2, 0.0, 0.0],
                normal: [1.0, 0.0, 0.0],
                stiffness_n_per_m: 1e5,
                damping_ns_per_m: 50.0,
                friction: 0.0,
                slip_velocity_m_s: 1e-3,
            },
            rate_hz: 1000.0,
            duration_s: 2.0,
            conventional: Target {
                mass: 2.0,
                damping: 2.0 * (2.0f64 * 4000.0).sqrt(),
                stiffness: 4000.0,
            },
            adaptive: Target {
                mass: 2.0,
                damping: 340.0,
                stiffness: 4000.0,
            },
            true_m2_kg: 1.0,
            wrong_m2_kg: 2.5,
            m2_bounds_kg: [0.1, 5.0],
            craig: CraigGains {
                psi: 20.0,
                robust_gamma: 5.0,
                adaptation_gain: 20.0,
            },
            slotine_li: SlotineLiGains {
                psi: 20.0,
                kd: 100.0,
                adaptation_gain: 5.0,
            },
            contact_thresholds_n: [12.0, 6.0],
            force_filter_s: 0.0,
            noise_sigma_fraction: 0.05,
            saturation_fraction: 0.75,
            impact_transient_s: 0.03,
            seed: 1,
        }
    }
}

/// A contact run's setup for a target impedance, sensor noise (N) and
/// torque limit.
type SetupFor<'a> = dyn Fn(&Target, f64, Option<[f64; N]>) -> ContactSetup<'a, N> + 'a;

/// The run-time values the experiment derives (written to the choices).
#[derive(Clone, Debug, Serialize)]
struct Derived {
    initial_q_rad: [f64; N],
    noise_sigma_n: f64,
    torque_limit_nm: [f64; N],
}

impl ImpedanceWall {
    /// Runs the six controllers.
    ///
    /// # Errors
    /// A failing plant or model (a defect of the build).
    pub fn run(&self) -> Result<ContactOutcome, String> {
        let plant = shipped("impedance_2dof.toml", false)?;
        let frame = plant.frame("tool").ok_or("no tool frame")?.clone();
        let path = self.trajectory;
        let start = path.at(0.0);
        let q0 = inverse_kinematics(&plant, &frame, &start.pose, &[0, 1], &[-0.7, 1.4])?;
        let q0: [f64; N] = [q0[0], q0[1]];
        let qd0 = joint_velocity(&plant, &frame, &q0, &[0, 1], &start.velocity)?;
        let qd0: [f64; N] = [qd0[0], qd0[1]];
        let environment = Environment {
            planes: vec![self.wall.clone()],
        };
        let virtual_trajectory = |t: f64| path.at(t);
        let setup = |target: &Target, noise: f64, limit: Option<[f64; N]>| ContactSetup {
            plant: &plant,
            tool: "tool",
            environment: &environment,
            q0,
            qd0,
            virtual_trajectory: &virtual_trajectory,
            target: [Some(axis(target)), Some(axis(target)), None],
            rate_hz: self.rate_hz,
            duration: self.duration_s,
            torque_limit: limit,
            force_noise_n: noise,
            moment_noise_nm: 0.0,
            seed: self.seed,
        };
        let (traces, noise, limit) = self.run_laws(&setup)?;
        let derived = Derived {
            initial_q_rad: q0,
            noise_sigma_n: noise,
            torque_limit_nm: limit,
        };
        self.outcome(traces, &derived)
    }

    /// The six runs: the conventional law with the exact and the wrong
    /// mass, then Algorithms 3.1 and 3.2 with sensor noise, free and
    /// saturated at a fraction of Algorithm 3.1's peak torque. Returns the
    /// traces, the noise's σ and the torque limit.
    fn run_laws<'a>(&self, setup: &SetupFor<'a>) -> Result<(Traces, f64, [f64; N]), String> {
        let mut traces = BTreeMap::new();
        let exact = run_contact(
            &setup(&self.conventional, 0.0, None),
            &mut self.conventional_law(self.true_m2_kg)?,
        )?;
        let noise = self.noise_sigma_fraction * self.adaptive.stiffness * self.trajectory.depth_m;
        let wrong = run_contact(
            &setup(&self.conventional, 0.0, None),
            &mut self.conventional_law(self.wrong_m2_kg)?,
        )?;
        let craig = run_contact(&setup(&self.adaptive, noise, None), &mut self.craig_law()?)?;
        let limit =
            peak_torque(&craig, self.impact_transient_s).map(|t| t * self.saturation_fraction);
        let craig_saturated = run_contact(
            &setup(&self.adaptive, noise, Some(limit)),
            &mut self.craig_law()?,
        )?;
        let slotine_li = run_contact(
            &setup(&self.adaptive, noise, None),
            &mut self.slotine_li_law()?,
        )?;
        let slotine_li_saturated = run_contact(
            &setup(&self.adaptive, noise, Some(limit)),
            &mut self.slotine_li_law()?,
        )?;
        for (name, trace, limit) in [
            ("conventional_exact_m2", exact, None),
            ("conventional_wrong_m2", wrong, None),
            ("algorithm_3_1", craig, None),
            (
                "algorithm_3_1_saturated",
                craig_saturated,
                Some(limit.to_vec()),
            ),
            ("algorithm_3_2", slotine_li, None),
            (
                "algorithm_3_2_saturated",
                slotine_li_saturated,
                Some(limit.to_vec()),
            ),
        ] {
            traces.insert(name.to_string(), (trace, limit));
        }
        Ok((traces, noise, limit))
    }

    /// The outcome: traces, choices and which traces each plot shows.
    fn outcome(&self, traces: Traces, derived: &Derived) -> Result<ContactOutcome, String> {
        Ok(ContactOutcome {
            name: "impedance-wall",
            estimate_name: "m2",
            true_value: self.true_m2_kg,
            traces,
            choices: serde_json::json!({"experiment": choices_json(self)?, "derived": choices_json(derived)?}),
            plots: vec![
                (
                    "conventional",
                    vec![
                        "conventional_exact_m2".into(),
                        "conventional_wrong_m2".into(),
                    ],
                ),
                (
                    "adaptive",
                    vec![
                        "algorithm_3_1".into(),
                        "algorithm_3_2".into(),
                        "conventional_exact_m2".into(),
                    ],
                ),
                (
                    "saturated",
                    vec![
                        "algorithm_3_1_saturated".into(),
                        "algorithm_3_2_saturated".into(),
                    ],
                ),
            ],
            walls: vec![self.wall.clone()],
            path_view: PathView::xy(),
            orientation_task: false,
            impact_transient_s: self.impact_transient_s,
        })
    }

    fn theta_with_m2(&self, m2: f64) -> Result<[f64; P], String> {
        let column: [f64; P] = unit_point_mass(LINK2, [1.0, 0.0, 0.0]).ok_or("link-2 block")?;
        let nominal = Arm::theta_nominal();
        Ok(std::array::from_fn(|i| {
            nominal[i] + (m2 - self.true_m2_kg) * column[i]
        }))
    }

    fn adaptation(&self, gain: f64) -> Result<Adaptation<f64, P, 1>, String> {
        let column: [f64; P] = unit_point_mass(LINK2, [1.0, 0.0, 0.0]).ok_or("link-2 block")?;
        let known = self.theta_with_m2(0.0)?;
        let [lo, hi] = self.m2_bounds_kg;
        Adaptation::new(
            known,
            column.map(|x| [x]),
            [self.wrong_m2_kg],
            [gain],
            [lo],
            [hi],
        )
        .map_err(|e| format!("{e:?}"))
    }

    fn conventional_law(&self, m2: f64) -> Result<Task<Impedance<f64, N, P, N>, Arm>, String> {
        let t = &self.conventional;
        Ok(Task::new(
            Impedance {
                target: TargetImpedance::diagonal([t.mass; N], [t.damping; N], [t.stiffness; N])
                    .map_err(|e| format!("{e:?}"))?,
                task: TaskSpace::new([0, 1]).map_err(|e| format!("{e:?}"))?,
                theta: self.theta_with_m2(m2)?,
                filter: ForceFilter::none(),
                torque_limit: None,
            },
            0.0,
        ))
    }

    fn tirt(&self) -> Result<Tirt<f64, N>, String> {
        let t = &self.adaptive;
        let impedance = DiagonalImpedance::new([t.mass; N], [t.damping; N], [t.stiffness; N])
            .map_err(|e| format!("{e:?}"))?;
        let [on, off] = self.contact_thresholds_n;
        Tirt::new(impedance, on, off).map_err(|e| format!("{e:?}"))
    }

    fn filter(&self) -> Result<ForceFilter<f64, N>, String> {
        ForceFilter::new(self.force_filter_s).ok_or_else(|| "bad force filter".to_string())
    }

    fn craig_law(&self) -> Result<Task<AdaptiveImpedanceCraig<f64, N, P, 1, N>, Arm>, String> {
        let g = &self.craig;
        let mut law = AdaptiveImpedanceCraig::new(
            TaskSpace::new([0, 1]).map_err(|e| format!("{e:?}"))?,
            self.tirt()?,
            [g.psi; N],
            g.robust_gamma,
            1,
            self.adaptation(g.adaptation_gain)?,
        )
        .map_err(|e| format!("{e:?}"))?;
        law.filter = self.filter()?;
        Ok(Task::new(law, 0.0))
    }

    fn slotine_li_law(
        &self,
    ) -> Result<Task<AdaptiveImpedanceSlotineLi<f64, N, P, 1, N>, Arm>, String> {
        let g = &self.slotine_li;
        let mut law = AdaptiveImpedanceSlotineLi::new(
            TaskSpace::new([0, 1]).map_err(|e| format!("{e:?}"))?,
            self.tirt()?,
            [g.psi; N],
            [g.kd; N],
            self.adaptation(g.adaptation_gain)?,
        )
        .map_err(|e| format!("{e:?}"))?;
        law.filter = self.filter()?;
        Ok(Task::new(law, 0.0))
    }
}

fn axis(t: &Target) -> AxisImpedance {
    AxisImpedance {
        damping: t.damping,
        stiffness: t.stiffness,
    }
}

/// Peak |τ| per joint of a run outside the first `transient` seconds of
/// each contact.
pub fn peak_torque<const N: usize>(trace: &ContactTrace, transient: f64) -> [f64; N] {
    let outside = trace.outside_impacts(transient);
    std::array::from_fn(|i| {
        (0..trace.t.len())
            .filter(|&k| outside[k])
            .fold(0.0, |m: f64, k| m.max(trace.tau[k][i].abs()))
    })
}

//! Case study 2.3.10: a 4-DOF arm whose link-4 mass (link 0.5 kg plus an
//! unknown 0.5 kg load) is adapted by the modified Slotine–Li law (standard
//! and quasi-computed-torque forms), the original Slotine–Li law and
//! Craig's law.

use std::collections::BTreeMap;

use dynreg_runtime::RobotModel;
use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::craig::Craig;
use dynreg_runtime::slotine_li::SlotineLi;
use dynreg_runtime::slotine_li_modified::{Law, ModifiedSlotineLi};
use serde::Serialize;

use super::{Adaptive, CaseStudy as Model4, Outcome, choices_json};
use crate::models::shipped;
use crate::plant::Payload;
use crate::run::{Setup, Trace, run};
use crate::trajectory::CaseStudyTrajectory;

const N: usize = 4;
const P: usize = 40;
/// Block offset of link 4 in θ.
const LINK4: usize = 30;

#[derive(Clone, Copy, Debug, Serialize)]
/// Gains of a sliding-surface law.
pub struct SlidingGains {
    /// `Λ = λ·1` of `s = ė + Λ e`.
    pub lambda: f64,
    /// Diagonal `K` on `s`.
    pub k: [f64; N],
}

#[derive(Clone, Copy, Debug, Serialize)]
/// Gains of Craig's law [1.15]–[1.30].
pub struct CraigGains {
    /// Position gain `K_p` per joint.
    pub kp: f64,
    /// Velocity gain `K_v` per joint.
    pub kv: f64,
    /// SPR condition `0 < ψ < k_v`.
    pub psi: f64,
}

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct CaseStudy {
    /// The desired trajectory.
    pub trajectory: CaseStudyTrajectory,
    /// `q(0) = factor · q_d(0)`.
    pub initial_error_factor: f64,
    /// What the plant is.
    pub plant: &'static str,
    /// The load: a point mass on link 4, the unknown.
    pub load_com_m: [f64; 3],
    /// The link's own mass on link 4 (kg).
    pub link4_mass_kg: f64,
    /// The true load (kg).
    pub true_load_kg: f64,
    /// The estimate starts at the link alone (load 0).
    pub initial_load_kg: f64,
    /// Projection bounds on the load estimate (kg).
    pub load_bounds_kg: [f64; 2],
    /// Adaptation gain `Γ`.
    pub gamma: f64,
    /// Control rate (Hz).
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Gains of the modified Slotine–Li law [2.107]–[2.112].
    pub modified_slotine_li: SlidingGains,
    /// Quasi-computed-torque form: `K = λ H` implicit.
    pub quasi_computed_torque_lambda: f64,
    /// Gains of the original Slotine–Li law [1.32]–[1.36].
    pub original_slotine_li: SlidingGains,
    /// With the measured acceleration.
    pub craig: CraigGains,
    /// Position measurement noise, standard deviation (rad).
    pub noise_rad: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for CaseStudy {
    fn default() -> Self {
        let sliding = SlidingGains {
            lambda: 20.0,
            k: [20.0, 20.0, 10.0, 1.0],
        };
        CaseStudy {
            trajectory: CaseStudyTrajectory::default(),
            initial_error_factor: 1.2,
            plant: "models/case_study_4dof.toml: PUMA links 1-4 geometry, point masses; generic forward dynamics, RK4 at <= 0.5 ms",
            load_com_m: [0.1, 0.0, 0.0],
            link4_mass_kg: 0.5,
            true_load_kg: 0.5,
            initial_load_kg: 0.0,
            load_bounds_kg: [0.0, 5.0],
            gamma: 2.0,
            rate_hz: 500.0,
            duration_s: 2.0,
            modified_slotine_li: sliding,
            quasi_computed_torque_lambda: 20.0,
            original_slotine_li: sliding,
            craig: CraigGains {
                kp: 400.0,
                kv: 40.0,
                psi: 10.0,
            },
            noise_rad: 0.0,
            seed: 1,
        }
    }
}

impl CaseStudy {
    /// Runs the four adaptive controllers.
    ///
    /// # Errors
    /// A plant or configuration failure.
    pub fn run(&self) -> Result<Outcome, String> {
        // The model's link 4 holds the link and the true load; the load is
        // the unknown, so θ_known excludes it.
        let plant = shipped("case_study_4dof.toml", false)?;
        let column: [f64; P] =
            unit_point_mass(LINK4, self.load_com_m).ok_or("load block outside the layout")?;
        let known: [f64; P] =
            std::array::from_fn(|k| Model4::theta_nominal()[k] - self.true_load_kg * column[k]);
        let desired = |t: f64| self.trajectory.desired(t);
        let setup = Setup {
            plant: &plant,
            payload: Some(Payload {
                body: 3,
                com: self.load_com_m,
                schedule: vec![(0.0, 0.0)],
                mass_spread_m: [0.0; 3],
            }),
            q0: self
                .trajectory
                .desired(0.0)
                .q
                .map(|x| self.initial_error_factor * x),
            desired: &desired,
            rate_hz: self.rate_hz,
            duration: self.duration_s,
            torque_limit: None,
            noise: self.noise_rad,
            seed: self.seed,
            measure_acceleration: true,
        };
        let adaptation = || self.adaptation(known, column);
        let mut traces = self.run_laws(&setup, &adaptation)?;
        for trace in traces.values_mut() {
            // Report m4 (link + load) against its true value.
            let m4 = self.link4_mass_kg + self.true_load_kg;
            trace.payload.iter_mut().for_each(|m| *m = m4);
        }
        Ok(Outcome {
            name: "case-study-4dof",
            estimate_name: "m4",
            traces,
            choices: choices_json(self)?,
            plots: vec![(
                "errors",
                vec![
                    "modified_slotine_li",
                    "modified_slotine_li_quasi_ct",
                    "original_slotine_li",
                    "craig",
                ],
            )],
        })
    }

    /// The load mass as the one unknown, `θ = known + column · m`.
    fn adaptation(
        &self,
        known: [f64; P],
        column: [f64; P],
    ) -> Result<Adaptation<f64, P, 1>, String> {
        let [lower, upper] = self.load_bounds_kg;
        Adaptation::new(
            known,
            column.map(|x| [x]),
            [self.initial_load_kg],
            [self.gamma],
            [lower],
            [upper],
        )
        .map_err(|e| format!("{e:?}"))
    }

    /// The four laws on the same plant and trajectory: modified Slotine–Li
    /// (standard and quasi-computed-torque), original Slotine–Li, Craig.
    fn run_laws(
        &self,
        setup: &Setup<'_, N>,
        adaptation: &dyn Fn() -> Result<Adaptation<f64, P, 1>, String>,
    ) -> Result<BTreeMap<String, Trace>, String> {
        let offset = self.link4_mass_kg;
        let modified = |gains: SlidingGains, law: Law| -> Result<_, String> {
            let controller = ModifiedSlotineLi {
                lambda: [gains.lambda; N],
                k: gains.k,
                law,
                adaptation: adaptation()?,
                torque_limit: None,
            };
            Ok(Adaptive::<_, Model4>::new(controller, offset))
        };
        let mut traces = BTreeMap::new();
        let mut standard = modified(self.modified_slotine_li, Law::Standard)?;
        traces.insert(
            "modified_slotine_li".to_string(),
            run(setup, &mut standard)?,
        );
        let quasi_gains = SlidingGains {
            lambda: self.quasi_computed_torque_lambda,
            k: [0.0; N],
        };
        let mut quasi = modified(quasi_gains, Law::QuasiComputedTorque)?;
        traces.insert(
            "modified_slotine_li_quasi_ct".to_string(),
            run(setup, &mut quasi)?,
        );
        let original = SlotineLi {
            lambda: [self.original_slotine_li.lambda; N],
            k: self.original_slotine_li.k,
            adaptation: adaptation()?,
            torque_limit: None,
        };
        let mut original = Adaptive::<_, Model4>::new(original, offset);
        traces.insert(
            "original_slotine_li".to_string(),
            run(setup, &mut original)?,
        );
        let c = self.craig;
        let craig = Craig::new([c.kp; N], [c.kv; N], [c.psi; N], adaptation()?)
            .map_err(|e| format!("{e:?}"))?;
        let mut craig = Adaptive::<_, Model4>::new(craig, offset);
        traces.insert("craig".to_string(), run(setup, &mut craig)?);
        Ok(traces)
    }
}

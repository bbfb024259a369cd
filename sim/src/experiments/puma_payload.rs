//! §2.4: the PUMA 560 carries a payload that changes 6 → 6.42 → 6.93 kg;
//! PD, computed torque with the right and a wrong payload model, and the
//! modified Slotine–Li law [2.107]–[2.112] adapting the payload mass at
//! 200, 133, 100 and 40 Hz.

use std::collections::BTreeMap;

use dynreg_runtime::adaptation::{Adaptation, unit_point_mass};
use dynreg_runtime::computed_torque::ComputedTorque;
use dynreg_runtime::pd::Pd;
use dynreg_runtime::slotine_li_modified::{Law, ModifiedSlotineLi};
use dynreg_runtime::{ControlError, Desired, Measurement, RobotModel};
use serde::Serialize;

use super::{Adaptive, Outcome, Puma, choices_json};
use crate::models::shipped;
use crate::plant::Payload;
use crate::run::{Controller, Setup, Trace, run};
use crate::trajectory::Sinusoid;

const N: usize = 6;
/// Parameters of the `puma560_drive` module: 10 per body, 3 per joint.
const P: usize = 78;
/// Block offset of the link-6 body in θ, where the payload is.
const LINK6: usize = 50;

#[derive(Clone, Copy, Debug, Serialize)]
/// PD gains per joint.
pub struct PdGains {
    /// `K_p`.
    pub kp: [f64; N],
    /// `K_v`.
    pub kv: [f64; N],
}

#[derive(Clone, Copy, Debug, Serialize)]
/// Gains and adaptation of the modified Slotine–Li law.
pub struct AdaptiveGains {
    /// `Λ = λ·1`.
    pub lambda: f64,
    /// Diagonal `K` per joint.
    pub k: [f64; N],
    /// Adaptation gain `Γ`.
    pub gamma: f64,
    /// Initial payload estimate (kg).
    pub initial_kg: f64,
    /// Projection bounds on the estimate (kg).
    pub bounds_kg: [f64; 2],
}

/// The experiment and every choice it runs with.
#[derive(Clone, Debug, Serialize)]
pub struct PumaPayload {
    /// The desired trajectory.
    pub trajectory: Sinusoid<N>,
    /// What the plant is.
    pub plant: &'static str,
    /// The payload and its mass schedule.
    pub payload: Payload,
    /// Actuator limits of the plant and the controllers (N·m).
    pub torque_limits_nm: [f64; N],
    /// PD without gravity compensation.
    pub pd: PdGains,
    /// Critically damped computed torque: ω and the payload models.
    pub computed_torque_omega_rad_s: f64,
    /// The payload masses the two computed-torque models assume (kg).
    pub computed_torque_payload_models_kg: [f64; 2],
    /// The adaptive law's gains.
    pub adaptive: AdaptiveGains,
    /// Control rates of the adaptive law (Hz).
    pub adaptive_rates_hz: [f64; 4],
    /// At 40 Hz also with λ and K scaled by this factor.
    pub low_gain_scale: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Position measurement noise, standard deviation (rad).
    pub noise_rad: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for PumaPayload {
    fn default() -> Self {
        PumaPayload {
            trajectory: Sinusoid::puma(0.0),
            plant: "models/puma560.toml with its rotor inertias and viscous friction (Table 2.2), generic forward dynamics, RK4 at <= 0.5 ms; controllers use the generated puma560_drive module (78 parameters) with the nominal values",
            payload: Payload {
                body: 5,
                com: [0.0, 0.0, 0.1],
                schedule: vec![(0.0, 6.0), (4.0, 6.42), (8.0, 6.93)],
                mass_spread_m: [0.0; 3],
            },
            torque_limits_nm: [97.6, 186.4, 89.4, 24.2, 20.1, 21.3],
            pd: PdGains {
                kp: [900.0, 900.0, 600.0, 20.0, 20.0, 20.0],
                kv: [60.0, 60.0, 40.0, 1.0, 1.0, 1.0],
            },
            computed_torque_omega_rad_s: 10.0,
            computed_torque_payload_models_kg: [6.0, 10.0],
            adaptive: AdaptiveGains {
                lambda: 10.0,
                k: [60.0, 60.0, 30.0, 1.0, 1.0, 1.0],
                gamma: 20.0,
                initial_kg: 10.0,
                bounds_kg: [0.0, 30.0],
            },
            adaptive_rates_hz: [200.0, 133.0, 100.0, 40.0],
            low_gain_scale: 0.4,
            duration_s: 12.0,
            noise_rad: 0.0,
            seed: 1,
        }
    }
}

impl PumaPayload {
    /// Runs every controller.
    ///
    /// # Errors
    /// A plant or configuration failure (not a controller's rejection).
    pub fn run(&self) -> Result<Outcome, String> {
        let plant = shipped("puma560.toml", true)?;
        let column: [f64; P] =
            unit_point_mass(LINK6, self.payload.com).ok_or("payload block outside the layout")?;
        let with_mass = |m: f64| -> [f64; P] {
            std::array::from_fn(|k| Puma::theta_nominal()[k] + m * column[k])
        };
        let desired = |t: f64| self.trajectory.desired(t);
        let setup = |rate_hz: f64| Setup {
            plant: &plant,
            payload: Some(self.payload.clone()),
            q0: self.trajectory.desired(0.0).q,
            desired: &desired,
            rate_hz,
            duration: self.duration_s,
            torque_limit: Some(self.torque_limits_nm),
            noise: self.noise_rad,
            seed: self.seed,
            measure_acceleration: false,
        };
        let mut traces = BTreeMap::new();
        self.run_fixed_gain(&setup, &with_mass, &mut traces)?;
        self.run_adaptive(&setup, &column, &mut traces)?;
        Ok(Outcome {
            name: "puma-payload",
            estimate_name: "payload.m",
            traces,
            choices: choices_json(self)?,
            plots: vec![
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
        })
    }

    /// PD, and computed torque with each assumed payload, at 200 Hz.
    fn run_fixed_gain<'a>(
        &self,
        setup: &dyn Fn(f64) -> Setup<'a, N>,
        with_mass: &dyn Fn(f64) -> [f64; P],
        traces: &mut BTreeMap<String, Trace>,
    ) -> Result<(), String> {
        let mut pd = Pd {
            kp: self.pd.kp,
            kv: self.pd.kv,
            gravity_theta: None,
            torque_limit: Some(self.torque_limits_nm),
        };
        traces.insert("pd".to_string(), run(&setup(200.0), &mut Plain(&mut pd))?);
        for mass in self.computed_torque_payload_models_kg {
            let omega = [self.computed_torque_omega_rad_s; N];
            let mut ct = ComputedTorque::critically_damped(omega, with_mass(mass));
            let name = format!("computed_torque_{mass:.0}kg");
            traces.insert(name, run(&setup(200.0), &mut Plain(&mut ct))?);
        }
        Ok(())
    }

    /// The adaptive law at each rate, and at the slowest rate with the
    /// gains scaled down.
    fn run_adaptive<'a>(
        &self,
        setup: &dyn Fn(f64) -> Setup<'a, N>,
        column: &[f64; P],
        traces: &mut BTreeMap<String, Trace>,
    ) -> Result<(), String> {
        for rate in self.adaptive_rates_hz {
            let mut adaptive = self.adaptive_controller(column, self.adaptive)?;
            traces.insert(
                format!("adaptive_{rate:.0}hz"),
                run(&setup(rate), &mut adaptive)?,
            );
        }
        let s = self.low_gain_scale;
        let low = AdaptiveGains {
            lambda: self.adaptive.lambda * s,
            k: self.adaptive.k.map(|x| x * s),
            ..self.adaptive
        };
        let slowest = self
            .adaptive_rates_hz
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let mut adaptive = self.adaptive_controller(column, low)?;
        traces.insert(
            format!("adaptive_{slowest:.0}hz_low_gains"),
            run(&setup(slowest), &mut adaptive)?,
        );
        Ok(())
    }

    fn adaptive_controller(
        &self,
        column: &[f64; P],
        gains: AdaptiveGains,
    ) -> Result<Adaptive<ModifiedSlotineLi<f64, N, P, 1>, Puma>, String> {
        let [lower, upper] = gains.bounds_kg;
        let adaptation = Adaptation::new(
            Puma::theta_nominal(),
            column.map(|x| [x]),
            [gains.initial_kg],
            [gains.gamma],
            [lower],
            [upper],
        )
        .map_err(|e| format!("{e:?}"))?;
        let controller = ModifiedSlotineLi {
            lambda: [gains.lambda; N],
            k: gains.k,
            law: Law::Standard,
            adaptation,
            torque_limit: Some(self.torque_limits_nm),
        };
        Ok(Adaptive::new(controller, 0.0))
    }
}

/// A non-adaptive controller on the PUMA model.
struct Plain<'a, C>(&'a mut C);

macro_rules! plain_impl {
    ($($controller:ident),*) => {$(
        impl Controller<N> for Plain<'_, $controller<f64, N, P>> {
            fn step(&mut self, m: &Measurement<f64, N>, d: &Desired<f64, N>, dt: f64) -> Result<[f64; N], ControlError> {
                self.0.step::<Puma>(m, d, dt)
            }
        }
    )*};
}
plain_impl!(Pd, ComputedTorque);

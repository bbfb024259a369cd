//! The closed loop: a controller at its own rate with zero-order hold
//! against the plant, with payload changes, actuator saturation and seeded
//! measurement noise; what happened is recorded per control sample.

use dynreg_codegen::Model;
use dynreg_runtime::{ControlError, Desired, Measurement};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

use crate::plant::{self, Payload};

/// A controller under test, seen through one interface.
pub trait Controller<const N: usize> {
    /// One control sample: the torque, or why there is none.
    fn step(
        &mut self,
        m: &Measurement<f64, N>,
        d: &Desired<f64, N>,
        dt: f64,
    ) -> Result<[f64; N], ControlError>;
    /// The current estimate of the unknown parameter, if the controller adapts.
    fn estimate(&self) -> Option<f64> {
        None
    }
    /// The smallest pseudo-inertia eigenvalue of the adapted body, if the
    /// controller adapts a whole body (negative: not physically realisable).
    fn min_pseudo_inertia_eigenvalue(&self) -> Option<f64> {
        None
    }
}

/// A closure as a [`Controller`] (no estimate).
pub struct FnController<F>(pub F);

impl<const N: usize, F> Controller<N> for FnController<F>
where
    F: FnMut(&Measurement<f64, N>, &Desired<f64, N>, f64) -> Result<[f64; N], ControlError>,
{
    fn step(
        &mut self,
        m: &Measurement<f64, N>,
        d: &Desired<f64, N>,
        dt: f64,
    ) -> Result<[f64; N], ControlError> {
        (self.0)(m, d, dt)
    }
}

/// Simulation settings.
pub struct Setup<'a, const N: usize> {
    /// The robot without the payload.
    pub plant: &'a Model,
    /// A payload added to the plant (its mass may change over time).
    pub payload: Option<Payload>,
    /// Initial positions; initial velocities are the desired ones.
    pub q0: [f64; N],
    /// The desired trajectory.
    pub desired: &'a dyn Fn(f64) -> Desired<f64, N>,
    /// Control rate (Hz); the torque is held between samples.
    pub rate_hz: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Actuator limits (the plant saturates whatever the controller asks).
    pub torque_limit: Option<[f64; N]>,
    /// Standard deviation of the position measurement noise (rad or m).
    pub noise: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Give the controller the true acceleration as a measurement.
    pub measure_acceleration: bool,
}

/// What a run recorded, one entry per control sample.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// `q_d − q` per joint.
    pub error: Vec<Vec<f64>>,
    /// Applied (saturated) torques per joint.
    pub tau: Vec<Vec<f64>>,
    /// The controller's estimate, if it adapts.
    pub estimate: Vec<Option<f64>>,
    /// The true payload (or reported quantity) per sample.
    pub payload: Vec<f64>,
    /// The adapted body's smallest pseudo-inertia eigenvalue, if reported.
    pub min_pseudo_inertia_eigenvalue: Vec<Option<f64>>,
    /// Samples where the controller returned an error (torque held).
    pub rejected: usize,
    /// When the simulated robot left any sensible range (run stopped).
    pub diverged_at: Option<f64>,
}

impl Trace {
    /// Max-norm joint error at sample `k`.
    pub fn max_error(&self, k: usize) -> f64 {
        self.error[k].iter().fold(0.0, |m, e| m.max(e.abs()))
    }

    /// First time after which the max-norm joint error stays below `tol`.
    pub fn settle_time(&self, tol: f64) -> Option<f64> {
        if self.diverged_at.is_some() {
            return None;
        }
        let last_bad = (0..self.t.len()).rev().find(|&k| self.max_error(k) >= tol);
        match last_bad {
            None => Some(0.0),
            Some(k) if k + 1 < self.t.len() => Some(self.t[k + 1]),
            Some(_) => None,
        }
    }

    /// RMS over samples with `t ≥ from` of the max-norm joint error
    /// (infinite if the run diverged).
    pub fn rms_after(&self, from: f64) -> f64 {
        if self.diverged_at.is_some() {
            return f64::INFINITY;
        }
        let values: Vec<f64> = (0..self.t.len())
            .filter(|&k| self.t[k] >= from)
            .map(|k| self.max_error(k))
            .collect();
        (values.iter().map(|e| e * e).sum::<f64>() / values.len().max(1) as f64).sqrt()
    }
}

/// Longest plant integration step (s): each control period is split into
/// equal RK4 steps no longer than this.
pub const MAX_PLANT_STEP: f64 = 5e-4;

/// Runs one controller against the plant of `setup`.
///
/// # Errors
/// A plant whose forward dynamics fail (a degenerate model). A controller
/// error holds the previous torque and is counted in [`Trace::rejected`];
/// a diverging robot stops the run ([`Trace::diverged_at`]).
pub fn run<const N: usize>(
    setup: &Setup<'_, N>,
    controller: &mut dyn Controller<N>,
) -> Result<Trace, String> {
    let dt = 1.0 / setup.rate_hz;
    let substeps = (dt / MAX_PLANT_STEP).ceil().max(1.0) as usize;
    let h = dt / substeps as f64;
    let mut rng = StdRng::seed_from_u64(setup.seed);
    let noise = Normal::new(0.0, setup.noise.max(0.0)).map_err(|e| e.to_string())?;
    let mut position_noise = || match setup.noise > 0.0 {
        true => noise.sample(&mut rng),
        false => 0.0,
    };
    let mut q = setup.q0.to_vec();
    let mut qd = (setup.desired)(0.0).qd.to_vec();
    let mut tau = [0.0; N];
    let mut trace = Trace::default();
    let steps = (setup.duration * setup.rate_hz).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        let mass = setup.payload.as_ref().map_or(0.0, |p| p.mass_at(t));
        let plant = match &setup.payload {
            Some(p) => p.added_to(setup.plant, mass),
            None => setup.plant.clone(),
        };
        let d = (setup.desired)(t);
        let m = measure(setup, &plant, (&q, &qd, &tau), &mut position_noise);
        match controller.step(&m, &d, dt) {
            Ok(command) => tau = limited(command, &setup.torque_limit),
            Err(_) => trace.rejected += 1,
        }
        trace.t.push(t);
        trace.error.push((0..N).map(|i| d.q[i] - q[i]).collect());
        trace.tau.push(tau.to_vec());
        trace.estimate.push(controller.estimate());
        trace.payload.push(mass);
        trace
            .min_pseudo_inertia_eigenvalue
            .push(controller.min_pseudo_inertia_eigenvalue());
        let stepped = (0..substeps).try_for_each(|_| plant::rk4(&plant, &mut q, &mut qd, &tau, h));
        if stepped.is_err() || q.iter().chain(&qd).any(|x| !x.is_finite() || x.abs() > 1e4) {
            trace.diverged_at = Some(t);
            break;
        }
    }
    Ok(trace)
}

/// The controller's measurement: `q` with the position noise, `q̇` exact,
/// and `q̈` from the plant when the setup measures it.
fn measure<const N: usize>(
    setup: &Setup<'_, N>,
    plant: &Model,
    (q, qd, tau): (&[f64], &[f64], &[f64; N]),
    position_noise: &mut impl FnMut() -> f64,
) -> Measurement<f64, N> {
    let qdd = match setup.measure_acceleration {
        true => plant::acceleration(plant, q, qd, tau)
            .ok()
            .map(|a| std::array::from_fn(|i| a[i])),
        false => None,
    };
    Measurement {
        q: std::array::from_fn(|i| q[i] + position_noise()),
        qd: std::array::from_fn(|i| qd[i]),
        qdd,
    }
}

/// The command clamped to the actuators' limits, if any.
pub(crate) fn limited<const N: usize>(mut tau: [f64; N], limit: &Option<[f64; N]>) -> [f64; N] {
    if let Some(limit) = limit {
        for (t, l) in tau.iter_mut().zip(limit) {
            *t = t.clamp(-l, *l);
        }
    }
    tau
}

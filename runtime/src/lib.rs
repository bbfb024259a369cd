//! dynreg's `no_std` runtime: the thesis's position controllers (Chapters 1
//! and 2), impedance controllers (Chapter 3), load distribution and
//! coordination (Chapter 4) on top of generated dynamics code. No allocation, no panics; `f32` and
//! `f64`; every controller is a plain struct with explicit state and a
//! `step` that takes the measurement, the desired trajectory and the sample
//! time and returns the torque, or an error value (never NaN torques; the
//! state survives a rejected sample).
//!
//! A generated module becomes a [`RobotModel`] with [`impl_robot_model!`].
#![no_std]
#![warn(missing_docs)]
// Fixed-size joint-space loops read as the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod adaptation;
pub mod adaptive_impedance_craig;
pub mod adaptive_impedance_slotine_li;
pub mod bregman_barrier;
pub mod computed_torque;
pub mod coordination;
pub mod craig;
pub mod force_filter;
pub mod impedance;
pub mod linalg;
pub mod load_distribution;
pub mod model;
pub mod pd;
pub mod pseudo_inertia;
pub mod scalar;
pub mod slotine_li;
pub mod slotine_li_modified;
pub mod task_space;
pub mod tirt;

pub use model::{JointTrig, RobotModel, ToolModel};
pub use scalar::Float;

/// Why a control step produced no torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlError {
    /// A measurement, reference or sample time was NaN or infinite.
    NonFiniteInput,
    /// The sample time was not positive.
    BadSampleTime,
    /// The estimated mass matrix was not positive definite (Craig's law
    /// needs `Ĥ⁻¹`); the estimates were left unchanged.
    SingularMassMatrix,
    /// The computation produced a non-finite value (e.g. diverged estimates).
    NonFiniteOutput,
    /// The task Jacobian is singular or below the conditioning threshold
    /// (`task_space`); nothing was changed.
    NearSingular,
    /// The orientation error left the range of its form (the thesis's
    /// [4.7] beyond 90°, `task_space`).
    OrientationOutOfRange,
}

/// Joint measurement: positions, velocities and, where available,
/// accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<S, const N: usize> {
    /// Joint positions (rad, m for prismatic joints).
    pub q: [S; N],
    /// Joint velocities.
    pub qd: [S; N],
    /// Measured or estimated `q̈` (Craig's law needs it).
    pub qdd: Option<[S; N]>,
}

/// Desired joint trajectory sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired<S, const N: usize> {
    /// Desired positions `q_d`.
    pub q: [S; N],
    /// Desired velocities `q̇_d`.
    pub qd: [S; N],
    /// Desired accelerations `q̈_d`.
    pub qdd: [S; N],
}

pub(crate) fn all_finite<S: Float>(values: &[S]) -> bool {
    values.iter().all(|x| x.is_finite())
}

pub(crate) fn check_inputs<S: Float, const N: usize>(
    m: &Measurement<S, N>,
    d: &Desired<S, N>,
    dt: S,
) -> Result<(), ControlError> {
    let acc_ok = m.qdd.as_ref().is_none_or(|a| all_finite(a));
    if !(all_finite(&m.q)
        && all_finite(&m.qd)
        && acc_ok
        && all_finite(&d.q)
        && all_finite(&d.qd)
        && all_finite(&d.qdd)
        && dt.is_finite())
    {
        return Err(ControlError::NonFiniteInput);
    }
    if dt <= S::zero() {
        return Err(ControlError::BadSampleTime);
    }
    Ok(())
}

pub(crate) fn check_task_inputs<S: Float, const N: usize>(
    m: &Measurement<S, N>,
    v: &task_space::TaskSample<S>,
    dt: S,
) -> Result<(), ControlError> {
    let acc_ok = m.qdd.as_ref().is_none_or(|a| all_finite(a));
    let target_ok = all_finite(&v.pose.position)
        && v.pose.rotation.iter().all(|row| all_finite(row))
        && all_finite(&v.velocity)
        && all_finite(&v.acceleration);
    if !(all_finite(&m.q) && all_finite(&m.qd) && acc_ok && target_ok && dt.is_finite()) {
        return Err(ControlError::NonFiniteInput);
    }
    if dt <= S::zero() {
        return Err(ControlError::BadSampleTime);
    }
    Ok(())
}

/// Clamps each torque to `±limit` (actuator saturation); `None` leaves it.
pub fn saturate<S: Float, const N: usize>(tau: &mut [S; N], limit: &Option<[S; N]>) {
    if let Some(limit) = limit {
        for (t, l) in tau.iter_mut().zip(limit) {
            *t = t.clamp_to(-*l, *l);
        }
    }
}

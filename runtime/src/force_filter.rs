//! A first-order low-pass filter for measured contact forces (the thesis's
//! §3.7 adds Gaussian noise of about 15 % of the peak force to the sensor):
//! `y ← y + α (f − y)`, `α = 1 − e^{−dt/T}` (exact for a signal held over
//! the sample). `T = 0` passes the measurement through.
//!
//! The controllers compute the filtered value first ([`ForceFilter::peek`])
//! and store it only when their step succeeds ([`ForceFilter::commit`]), so
//! a rejected sample leaves the filter as it was.

use crate::ControlError;
use crate::scalar::Float;

/// Filter state over `M` task rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceFilter<S, const M: usize> {
    time_constant: S,
    state: Option<[S; M]>,
}

impl<S: Float, const M: usize> ForceFilter<S, M> {
    /// Time constant `T` (s); `None` when negative or not finite.
    pub fn new(time_constant: S) -> Option<Self> {
        (time_constant.is_finite() && time_constant >= S::zero()).then_some(ForceFilter {
            time_constant,
            state: None,
        })
    }

    /// The pass-through filter (`T = 0`).
    pub fn none() -> Self {
        ForceFilter {
            time_constant: S::zero(),
            state: None,
        }
    }

    /// The filtered value after `force` held for `dt`, not yet stored.
    ///
    /// # Errors
    /// [`ControlError::NonFiniteInput`] for a non-finite force.
    pub fn peek(&self, force: &[S; M], dt: S) -> Result<[S; M], ControlError> {
        if !crate::all_finite(force) {
            return Err(ControlError::NonFiniteInput);
        }
        let previous = match self.state {
            Some(previous) if self.time_constant > S::zero() => previous,
            _ => return Ok(*force),
        };
        let alpha = S::one() - (-(dt / self.time_constant)).exp();
        Ok(core::array::from_fn(|k| {
            previous[k] + alpha * (force[k] - previous[k])
        }))
    }

    /// Stores the value [`ForceFilter::peek`] returned.
    pub fn commit(&mut self, filtered: [S; M]) {
        self.state = Some(filtered);
    }
}

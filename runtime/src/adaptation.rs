//! The known/unknown parameter split [2.25]–[2.40] and the adaptation state.
//!
//! `θ = θ_known + B θ_u` with a constant `B` (P × U): a selection of entries
//! (the thesis's permutation, [`Adaptation::select`]) or, for a payload mass
//! at a known centre of mass, one column holding that unit mass's
//! contribution ([`unit_point_mass`]); then `Y_u = Y B`. Only `θ_u` adapts,
//! within bounds (a projection keeps, e.g., a mass ≥ 0); the rest is
//! feed-forward.

use crate::scalar::Float;
use crate::{ControlError, all_finite, saturate};

/// Adaptation state of `U` unknown parameters of a `P`-parameter model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptation<S, const P: usize, const U: usize> {
    /// `θ_known`: the known part of θ (zero where θ is adapted).
    pub theta_known: [S; P],
    /// `B`, P × U.
    pub basis: [[S; U]; P],
    /// Current estimate `θ̂_u`.
    pub estimate: [S; U],
    /// Diagonal adaptation gain `Γ`.
    pub gain: [S; U],
    /// Projection bounds on `θ̂_u`.
    pub lower: [S; U],
    /// Upper projection bounds on `θ̂_u`.
    pub upper: [S; U],
}

/// Why an adaptation could not be set up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdaptationError {
    /// A selected index is not a parameter of the model.
    IndexOutOfRange(usize),
    /// A gain is not positive, a bound is inverted, or a value not finite.
    BadGainOrBounds,
}

/// The contribution of a unit point mass at `com` (in the frame of the
/// 10-parameter block starting at `offset`) to θ: the column of `B` that
/// makes a payload mass the unknown. `None` if the block does not fit.
pub fn unit_point_mass<S: Float, const P: usize>(offset: usize, com: [S; 3]) -> Option<[S; P]> {
    if offset.checked_add(10)? > P {
        return None;
    }
    let [x, y, z] = com;
    let mut column = [S::zero(); P];
    let block = [
        S::one(),
        x,
        y,
        z,
        y * y + z * z,
        -(x * y),
        x * x + z * z,
        -(x * z),
        -(y * z),
        x * x + y * y,
    ];
    column[offset..offset + 10].copy_from_slice(&block);
    Some(column)
}

impl<S: Float, const P: usize, const U: usize> Adaptation<S, P, U> {
    /// General `B`: `θ = θ_known + B θ_u`.
    pub fn new(
        theta_known: [S; P],
        basis: [[S; U]; P],
        initial: [S; U],
        gain: [S; U],
        lower: [S; U],
        upper: [S; U],
    ) -> Result<Self, AdaptationError> {
        let ok = gain.iter().all(|g| g.is_finite() && *g > S::zero())
            && lower.iter().zip(&upper).all(|(l, u)| l <= u)
            && initial.iter().chain(&theta_known).all(|x| x.is_finite());
        if !ok {
            return Err(AdaptationError::BadGainOrBounds);
        }
        let mut estimate = initial;
        for ((e, l), u) in estimate.iter_mut().zip(&lower).zip(&upper) {
            *e = e.clamp_to(*l, *u);
        }
        Ok(Adaptation {
            theta_known,
            basis,
            estimate,
            gain,
            lower,
            upper,
        })
    }

    /// Entries `indices` of `nominal` are unknown (start at `initial`), the
    /// others known: the thesis's permutation `T`.
    pub fn select(
        nominal: [S; P],
        indices: [usize; U],
        initial: [S; U],
        gain: [S; U],
        lower: [S; U],
        upper: [S; U],
    ) -> Result<Self, AdaptationError> {
        let mut known = nominal;
        let mut basis = [[S::zero(); U]; P];
        for (u, &k) in indices.iter().enumerate() {
            if k >= P {
                return Err(AdaptationError::IndexOutOfRange(k));
            }
            known[k] = S::zero();
            basis[k][u] = S::one();
        }
        Self::new(known, basis, initial, gain, lower, upper)
    }

    /// `θ̂ = θ_known + B θ̂_u`.
    pub fn theta(&self) -> [S; P] {
        let mut theta = self.theta_known;
        for (t, row) in theta.iter_mut().zip(&self.basis) {
            for (b, e) in row.iter().zip(&self.estimate) {
                *t += *b * *e;
            }
        }
        theta
    }

    /// `Y_uᵀ v = Bᵀ (Yᵀ v)` from `ytv = Yᵀ v`.
    pub fn project(&self, ytv: &[S; P]) -> [S; U] {
        let mut out = [S::zero(); U];
        for (row, &x) in self.basis.iter().zip(ytv) {
            for (o, b) in out.iter_mut().zip(row) {
                *o += *b * x;
            }
        }
        out
    }

    /// The estimate after `θ̂̇_u = Γ direction` over `dt`, projected onto the
    /// bounds; `None` if it would not be finite.
    pub fn stepped(&self, direction: &[S; U], dt: S) -> Option<[S; U]> {
        let mut next = self.estimate;
        for u in 0..U {
            next[u] =
                (next[u] + self.gain[u] * direction[u] * dt).clamp_to(self.lower[u], self.upper[u]);
        }
        next.iter().all(|x| x.is_finite()).then_some(next)
    }

    /// Ends a Slotine–Li-type step: `θ̂̇_u = −Γ Y_uᵀ s` from `yts = Yᵀ s`
    /// over `dt`, and the torque saturated. Nothing changes if the torque or
    /// the new estimate is not finite.
    pub fn descend<const N: usize>(
        &mut self,
        yts: &[S; P],
        dt: S,
        mut tau: [S; N],
        torque_limit: &Option<[S; N]>,
    ) -> Result<[S; N], ControlError> {
        let direction = self.project(yts).map(|x| -x);
        let next = self
            .stepped(&direction, dt)
            .ok_or(ControlError::NonFiniteOutput)?;
        if !all_finite(&tau) {
            return Err(ControlError::NonFiniteOutput);
        }
        self.estimate = next;
        saturate(&mut tau, torque_limit);
        Ok(tau)
    }
}

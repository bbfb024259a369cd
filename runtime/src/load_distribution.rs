//! Load distribution among K robots carrying one object (thesis Chapter 4,
//! [4.22]–[4.40]): Algorithm 4.1 (Newton on the 2p-norm of the
//! bound-normalised joint torques), Algorithm 4.2 (one scalar λ, K = 2),
//! and the baselines least squares (p = 1) and equal split.
//!
//! Robot k supplies `diag(λ_k) f` of the load `f` (task dimension `M`),
//! `Σ_k λ_k = e`; its joint torque is `τ_k = p_k + J_kᵀ diag(f) λ_k` [4.22]
//! and its normalised torque `τ̄_k = B_k⁻¹ τ_k` [4.25]; the distribution is
//! admissible iff `|τ̄|_∞ ≤ 1` [4.26]. The objective is
//! `v = Σ_k Σ_i τ̄_k,i^{2p}` [4.30]; λ_K is eliminated (`λ_K = e − Σ_{k<K} λ_k`,
//! [4.28]) and Newton's method runs on `x = [λ_1; …; λ_{K−1}]` with the
//! analytic gradient `2p Qᵀ s^{2p−1}` and Hessian `2p(2p−1) Qᵀ S^{2p−2} Q`
//! [4.32]–[4.34].
//!
//! Beyond the thesis: any K ≥ 2 (robots with fewer joints are padded with
//! zero Jacobian columns, zero torque and unit bounds: their rows never
//! count); a backtracking (Armijo) line search, so a step can only lower
//! `v`; the objective scaled by `σ = max |τ̄|` at each iterate (the Newton
//! direction does not depend on the scale), so p = 6…20 neither overflows
//! nor underflows in f32 or f64. The threshold ε of Algorithm 4.1: load
//! components with `|f_j| ≤ ε` are split equally (`1/K`) and removed from
//! the variables (a zero component always is: it has no effect). The
//! alternative `H + μ·1` adds `μ` times the mean diagonal of the Hessian to
//! its diagonal (relative, because the objective is scaled).
//! Initial `x = e/K` (the thesis's 0.5 for two robots), or the previous
//! sample's solution (warm start).

use crate::scalar::Float;

/// Why a distribution problem was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistributionError {
    /// Fewer than two robots, or `M = 0`.
    TooFewRobots,
    /// Robot `k` has a bound that is not positive and finite.
    BadBound(usize),
    /// A value is not finite.
    NonFiniteInput,
    /// p < 1, a negative threshold, damping or tolerance, or no iterations.
    BadSettings,
    /// The distribution's shares or torques are not finite: the problem's
    /// values, finite themselves, overflow in its products (scale them).
    NonFiniteOutput,
}

/// The problem of one sample: K robots of (up to) N joints, load dimension M.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem<S, const K: usize, const N: usize, const M: usize> {
    /// `J_k` (rows: the task directions of the load).
    pub jacobians: [[[S; N]; M]; K],
    /// `p_k`: each robot's own joint torque (its computed-torque term).
    pub torques: [[S; N]; K],
    /// `b_k`: actuator bounds (positive).
    pub bounds: [[S; N]; K],
    /// The load wrench `f`.
    pub load: [S; M],
}

/// Settings of Algorithm 4.1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings<S> {
    /// The exponent p of the 2p-norm (p = 1: least squares).
    pub p: u32,
    /// Load components with `|f_j| ≤ ε` are split equally.
    pub epsilon: S,
    /// `μ` of `H + μ·1`, relative to the Hessian's mean diagonal (0: none).
    pub mu: S,
    /// Stop when `|∇v|` (scaled) is below this.
    pub tolerance: S,
    /// Iteration cap.
    pub max_iterations: u32,
}

/// A distribution and how it was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution<S, const K: usize, const N: usize, const M: usize> {
    /// `λ_k` per robot (`Σ_k λ_k = e`).
    pub lambda: [[S; M]; K],
    /// `τ_k = p_k + J_kᵀ diag(f) λ_k`.
    pub tau: [[S; N]; K],
    /// `|τ̄|_∞`.
    pub normalized_max: S,
    /// `Σ τ̄^{2p} / σ^{2p}` with `σ =` [`Solution::normalized_max`] (the
    /// objective is `σ^{2p}` times this; in f64 compute it directly).
    pub scaled_objective: S,
    /// Newton iterations (or root-search steps for Algorithm 4.2).
    pub iterations: u32,
    /// Whether the stopping test was met before the cap.
    pub converged: bool,
}

impl<S: Float, const K: usize, const N: usize, const M: usize> Solution<S, K, N, M> {
    /// `|τ̄|_∞ ≤ 1`.
    pub fn admissible(&self) -> bool {
        self.normalized_max <= S::one()
    }
}

impl<S: Float, const K: usize, const N: usize, const M: usize> Problem<S, K, N, M> {
    /// Checks K ≥ 2, M ≥ 1, positive bounds and finite values.
    pub fn validate(&self) -> Result<(), DistributionError> {
        if K < 2 || M == 0 {
            return Err(DistributionError::TooFewRobots);
        }
        for (k, bounds) in self.bounds.iter().enumerate() {
            if bounds.iter().any(|b| !(b.is_finite() && *b > S::zero())) {
                return Err(DistributionError::BadBound(k));
            }
        }
        let finite = self
            .jacobians
            .iter()
            .flatten()
            .flatten()
            .all(|x| x.is_finite())
            && self.torques.iter().flatten().all(|x| x.is_finite())
            && self.load.iter().all(|x| x.is_finite());
        if finite {
            Ok(())
        } else {
            Err(DistributionError::NonFiniteInput)
        }
    }

    /// `Q̄_k[i][j] = J_k[j][i] f_j / b_k,i`: how λ_k,j moves τ̄_k,i.
    fn sensitivity(&self, k: usize) -> [[S; M]; N] {
        core::array::from_fn(|i| {
            core::array::from_fn(|j| self.jacobians[k][j][i] * self.load[j] / self.bounds[k][i])
        })
    }

    /// `τ̄_k` for the distribution `lambda`.
    fn normalized(&self, lambda: &[[S; M]; K]) -> [[S; N]; K] {
        core::array::from_fn(|k| {
            core::array::from_fn(|i| {
                let push = (0..M).fold(S::zero(), |acc, j| {
                    acc + self.jacobians[k][j][i] * self.load[j] * lambda[k][j]
                });
                (self.torques[k][i] + push) / self.bounds[k][i]
            })
        })
    }

    /// The solution record of `lambda`, refused unless every number in it
    /// is finite.
    fn solution(
        &self,
        lambda: [[S; M]; K],
        p: u32,
        iterations: u32,
        converged: bool,
    ) -> Result<Solution<S, K, N, M>, DistributionError> {
        let normalized = self.normalized(&lambda);
        let sigma = max_abs(&normalized);
        let tau: [[S; N]; K] = core::array::from_fn(|k| {
            core::array::from_fn(|i| normalized[k][i] * self.bounds[k][i])
        });
        let scaled_objective = scaled_objective(&normalized, p, sigma);
        let finite = lambda
            .iter()
            .flatten()
            .chain(tau.iter().flatten())
            .all(|x| x.is_finite())
            && sigma.is_finite()
            && scaled_objective.is_finite();
        if !finite {
            return Err(DistributionError::NonFiniteOutput);
        }
        Ok(Solution {
            lambda,
            tau,
            normalized_max: sigma,
            scaled_objective,
            iterations,
            converged,
        })
    }

    /// The equal split `λ_k = e/K` (a baseline).
    pub fn equal_split(&self) -> Result<Solution<S, K, N, M>, DistributionError> {
        self.validate()?;
        self.solution([[share::<S, K>(); M]; K], 1, 0, true)
    }
}

fn share<S: Float, const K: usize>() -> S {
    S::one() / S::from_f64(K as f64)
}

fn max_abs<S: Float, const K: usize, const N: usize>(values: &[[S; N]; K]) -> S {
    values
        .iter()
        .flatten()
        .fold(S::zero(), |m, v| if v.abs() > m { v.abs() } else { m })
}

/// `x^n` by squaring.
fn powi<S: Float>(x: S, n: u32) -> S {
    let (mut base, mut exp, mut acc) = (x, n, S::one());
    while exp > 0 {
        if exp & 1 == 1 {
            acc = acc * base;
        }
        base = base * base;
        exp >>= 1;
    }
    acc
}

fn scaled_objective<S: Float, const K: usize, const N: usize>(
    normalized: &[[S; N]; K],
    p: u32,
    sigma: S,
) -> S {
    let scale = if sigma > S::zero() {
        S::one() / sigma
    } else {
        S::one()
    };
    normalized
        .iter()
        .flatten()
        .fold(S::zero(), |acc, &t| acc + powi(t * scale, 2 * p))
}

/// Algorithm 4.1's per-iteration state: which load components are free.
struct Free<const M: usize> {
    free: [bool; M],
}

impl<S: Float, const K: usize, const N: usize, const M: usize> Problem<S, K, N, M> {
    /// Algorithm 4.1 from `start` (the previous sample's λ, or `None` for
    /// `e/K`).
    ///
    /// # Errors
    /// [`DistributionError`] for an invalid problem or settings, or a result
    /// that is not finite.
    pub fn newton(
        &self,
        settings: &Settings<S>,
        start: Option<&[[S; M]; K]>,
    ) -> Result<Solution<S, K, N, M>, DistributionError> {
        self.validate()?;
        let ok = settings.p >= 1
            && settings.max_iterations > 0
            && settings.epsilon >= S::zero()
            && settings.mu >= S::zero()
            && settings.tolerance > S::zero();
        if !ok {
            return Err(DistributionError::BadSettings);
        }
        let free = Free {
            free: core::array::from_fn(|j| self.load[j].abs() > settings.epsilon),
        };
        let mut lambda = [[share::<S, K>(); M]; K];
        if let Some(previous) = start.filter(|s| s.iter().flatten().all(|x| x.is_finite())) {
            for k in 0..K - 1 {
                for j in (0..M).filter(|&j| free.free[j]) {
                    lambda[k][j] = previous[k][j];
                }
            }
        }
        close_last(&mut lambda);
        let sensitivities: [[[S; M]; N]; K] = core::array::from_fn(|k| self.sensitivity(k));
        for iteration in 0..settings.max_iterations {
            let normalized = self.normalized(&lambda);
            let sigma = max_abs(&normalized);
            let (gradient, hessian) =
                derivatives(&normalized, &sensitivities, &free, settings, sigma);
            let norm = gradient
                .iter()
                .flatten()
                .fold(S::zero(), |a, g| a + *g * *g)
                .sqrt();
            if norm < settings.tolerance {
                return self.solution(lambda, settings.p, iteration, true);
            }
            let Some(step) = newton_step::<S, K, M>(&hessian, &gradient, &free) else {
                return self.solution(lambda, settings.p, iteration, false);
            };
            match self.line_search(lambda, &step, &gradient, settings.p, sigma) {
                Some(next) => lambda = next,
                // No decrease left to find: at the optimum to rounding when the
                // Newton decrement −∇vᵀd has vanished relative to v.
                None => {
                    let decrement = -dot(&gradient, &step);
                    let at_optimum = decrement
                        <= S::from_f64(1e-9)
                            * (S::one() + scaled_objective(&normalized, settings.p, sigma));
                    return self.solution(lambda, settings.p, iteration + 1, at_optimum);
                }
            }
        }
        self.solution(lambda, settings.p, settings.max_iterations, false)
    }

    /// Backtracking along `step` until the (σ-scaled) objective falls by
    /// the Armijo fraction of the predicted decrease; `None` after 30
    /// halvings (no decrease left).
    fn line_search(
        &self,
        lambda: [[S; M]; K],
        step: &[[S; M]; K],
        gradient: &[[S; M]; K],
        p: u32,
        sigma: S,
    ) -> Option<[[S; M]; K]> {
        let value = |l: &[[S; M]; K]| scaled_objective(&self.normalized(l), p, sigma);
        let current = value(&lambda);
        let slope = dot(gradient, step);
        let mut t = S::one();
        for _ in 0..30 {
            let mut trial = lambda;
            for k in 0..K - 1 {
                for j in 0..M {
                    trial[k][j] += t * step[k][j];
                }
            }
            close_last(&mut trial);
            let v = value(&trial);
            if v.is_finite() && v <= current + S::from_f64(1e-4) * t * slope && v < current {
                return Some(trial);
            }
            t = t * S::from_f64(0.5);
        }
        None
    }

    /// Algorithm 4.1 with p = 1: least squares (one Newton step solves it).
    ///
    /// # Errors
    /// As [`Problem::newton`].
    pub fn least_squares(&self) -> Result<Solution<S, K, N, M>, DistributionError> {
        let settings = Settings {
            p: 1,
            epsilon: S::zero(),
            mu: S::zero(),
            tolerance: S::from_f64(1e-9),
            max_iterations: 10,
        };
        self.newton(&settings, None)
    }
}

/// `Σ_{k<K} Σ_j a_kj b_kj` over the variables.
fn dot<S: Float, const K: usize, const M: usize>(a: &[[S; M]; K], b: &[[S; M]; K]) -> S {
    (0..K - 1).fold(S::zero(), |acc, k| {
        (0..M).fold(acc, |acc, j| acc + a[k][j] * b[k][j])
    })
}

/// `λ_K = e − Σ_{k<K} λ_k`.
fn close_last<S: Float, const K: usize, const M: usize>(lambda: &mut [[S; M]; K]) {
    for j in 0..M {
        let others = (0..K - 1).fold(S::zero(), |acc, k| acc + lambda[k][j]);
        lambda[K - 1][j] = S::one() - others;
    }
}

type Hessian<S, const K: usize, const M: usize> = [[[[S; M]; K]; M]; K];

/// `(k, j)` of the flattened variable `a = k·M + j` (`k` clamped below K,
/// which it always is, so that indexing needs no bounds check).
fn split<const K: usize, const M: usize>(a: usize) -> (usize, usize) {
    ((a / M).min(K.saturating_sub(1)), a % M)
}

/// The σ-scaled gradient and Hessian of v over the free variables
/// `x_{k,j}`, k < K ([4.32]–[4.34]), with `μ` on the diagonal.
fn derivatives<S: Float, const K: usize, const N: usize, const M: usize>(
    normalized: &[[S; N]; K],
    sensitivities: &[[[S; M]; N]; K],
    free: &Free<M>,
    settings: &Settings<S>,
    sigma: S,
) -> ([[S; M]; K], Hessian<S, K, M>) {
    let scale = if sigma > S::zero() {
        S::one() / sigma
    } else {
        S::one()
    };
    let weights = |k: usize, i: usize| row_weights(normalized[k][i] * scale, settings.p, scale);
    let mut gradient = [[S::zero(); M]; K];
    let mut hessian = [[[[S::zero(); M]; K]; M]; K];
    add_free_arm_rows(sensitivities, free, &weights, &mut gradient, &mut hessian);
    add_last_arm_rows(sensitivities, free, &weights, &mut gradient, &mut hessian);
    add_relative_ridge(&mut hessian, free, settings.mu);
    (gradient, hessian)
}

/// `(w1, w2)` of one row: v̂ = Σ τ̂^{2p} with τ̂ = τ̄/σ, so ∂τ̂/∂x = Q̄/σ and
/// w1 = 2p τ̂^{2p−1}/σ, w2 = 2p(2p−1) τ̂^{2p−2}/σ².
fn row_weights<S: Float>(scaled: S, p: u32, scale: S) -> (S, S) {
    let two_p = S::from_f64(f64::from(2 * p));
    let w1 = two_p * powi(scaled, 2 * p - 1) * scale;
    let w2 = two_p * (two_p - S::one()) * powi(scaled, 2 * p - 2) * scale * scale;
    (w1, w2)
}

/// The rows of arms k < K, whose torques depend on their own `x_k` only.
fn add_free_arm_rows<S: Float, const K: usize, const N: usize, const M: usize>(
    sensitivities: &[[[S; M]; N]; K],
    free: &Free<M>,
    weights: &impl Fn(usize, usize) -> (S, S),
    gradient: &mut [[S; M]; K],
    hessian: &mut Hessian<S, K, M>,
) {
    for k in 0..K - 1 {
        for i in 0..N {
            let (w1, w2) = weights(k, i);
            let row = &sensitivities[k][i];
            for j in (0..M).filter(|&j| free.free[j]) {
                gradient[k][j] += w1 * row[j];
                for m in (0..M).filter(|&m| free.free[m]) {
                    hessian[k][j][k][m] += w2 * row[j] * row[m];
                }
            }
        }
    }
}

/// The rows of the last arm, whose share `e − Σ_{k<K} x_k` couples every
/// free variable to every other.
fn add_last_arm_rows<S: Float, const K: usize, const N: usize, const M: usize>(
    sensitivities: &[[[S; M]; N]; K],
    free: &Free<M>,
    weights: &impl Fn(usize, usize) -> (S, S),
    gradient: &mut [[S; M]; K],
    hessian: &mut Hessian<S, K, M>,
) {
    let last = K - 1;
    for i in 0..N {
        let (w1, w2) = weights(last, i);
        let row = &sensitivities[last][i];
        for k in 0..last {
            for j in (0..M).filter(|&j| free.free[j]) {
                gradient[k][j] -= w1 * row[j];
                for l in 0..last {
                    for m in (0..M).filter(|&m| free.free[m]) {
                        hessian[k][j][l][m] += w2 * row[j] * row[m];
                    }
                }
            }
        }
    }
}

/// H + μ·1 with μ relative to the mean diagonal (the thesis's absolute
/// 0.02 is in its own units; the objective here is scaled by σ^{2p}).
fn add_relative_ridge<S: Float, const K: usize, const M: usize>(
    hessian: &mut Hessian<S, K, M>,
    free: &Free<M>,
    mu: S,
) {
    let (mut trace, mut count) = (S::zero(), S::zero());
    for k in 0..K - 1 {
        for j in (0..M).filter(|&j| free.free[j]) {
            trace += hessian[k][j][k][j];
            count += S::one();
        }
    }
    let ridge = if count > S::zero() {
        mu * trace / count
    } else {
        S::zero()
    };
    for k in 0..K - 1 {
        for j in (0..M).filter(|&j| free.free[j]) {
            hessian[k][j][k][j] += ridge;
        }
    }
}

/// `−H⁻¹ ∇v` over the free variables by Cholesky (flattened index
/// `a = k·M + j`), with a ridge of 64 ε·trace (rounding level: for a large
/// p the Hessian is nearly singular where few rows dominate), then
/// √ε·trace if that fails; `None` if both fail.
fn newton_step<S: Float, const K: usize, const M: usize>(
    hessian: &Hessian<S, K, M>,
    gradient: &[[S; M]; K],
    free: &Free<M>,
) -> Option<[[S; M]; K]> {
    let variables = (K - 1) * M;
    let trace = (0..variables)
        .filter(|&a| free.free[a % M])
        .fold(S::zero(), |acc, a| {
            acc + {
                let (k, j) = split::<K, M>(a);
                hessian[k][j][k][j]
            }
        });
    let tiny = S::from_f64(1e-30);
    let rounding = trace * S::from_f64(64.0) * S::epsilon() + tiny;
    cholesky_step::<S, K, M>(hessian, gradient, free, rounding).or_else(|| {
        cholesky_step::<S, K, M>(hessian, gradient, free, trace * S::epsilon().sqrt() + tiny)
    })
}

/// Solves `(H + ridge·1) d = −∇v` over the free variables by Cholesky; L
/// is stored in an array laid out like the Hessian.
fn cholesky_step<S: Float, const K: usize, const M: usize>(
    hessian: &Hessian<S, K, M>,
    gradient: &[[S; M]; K],
    free: &Free<M>,
    ridge: S,
) -> Option<[[S; M]; K]> {
    let variables = (K - 1) * M;
    let active = |a: usize| free.free[a % M];
    let h = |a: usize, b: usize| {
        let ((k, j), (l, m)) = (split::<K, M>(a), split::<K, M>(b));
        hessian[k][j][l][m]
    };
    let mut l = [[[[S::zero(); M]; K]; M]; K];
    let at = |l: &Hessian<S, K, M>, a: usize, b: usize| {
        let ((k, j), (r, m)) = (split::<K, M>(a), split::<K, M>(b));
        l[k][j][r][m]
    };
    for a in (0..variables).filter(|&a| active(a)) {
        for b in (0..=a).filter(|&b| active(b)) {
            let mut sum = h(a, b) + if a == b { ridge } else { S::zero() };
            for c in (0..b).filter(|&c| active(c)) {
                sum -= at(&l, a, c) * at(&l, b, c);
            }
            let value = if a == b {
                // Also refuses NaN.
                if sum.partial_cmp(&S::zero()) != Some(core::cmp::Ordering::Greater) {
                    return None;
                }
                sum.sqrt()
            } else {
                sum / at(&l, b, b)
            };
            let ((k, j), (r, m)) = (split::<K, M>(a), split::<K, M>(b));
            l[k][j][r][m] = value;
        }
    }
    let mut y = [[S::zero(); M]; K];
    for a in (0..variables).filter(|&a| active(a)) {
        let (k, j) = split::<K, M>(a);
        let mut sum = -gradient[k][j];
        for c in (0..a).filter(|&c| active(c)) {
            let (ck, cj) = split::<K, M>(c);
            sum -= at(&l, a, c) * y[ck][cj];
        }
        y[k][j] = sum / at(&l, a, a);
    }
    let mut x = [[S::zero(); M]; K];
    for a in (0..variables).rev().filter(|&a| active(a)) {
        let (k, j) = split::<K, M>(a);
        let mut sum = y[k][j];
        for c in (a + 1..variables).filter(|&c| active(c)) {
            let (ck, cj) = split::<K, M>(c);
            sum -= at(&l, c, a) * x[ck][cj];
        }
        x[k][j] = sum / at(&l, a, a);
    }
    x.iter().flatten().all(|v| v.is_finite()).then_some(x)
}

impl<S: Float, const N: usize, const M: usize> Problem<S, 2, N, M> {
    /// Algorithm 4.2: one scalar λ for every load component of robot 1
    /// (`λ_1 = λ e`, `λ_2 = (1 − λ) e`), the root of `v'(λ) = 0` (v is
    /// strictly convex) by Newton's method safeguarded by bisection inside
    /// a bracket that starts at `previous ± 0.01` [4.37]–[4.40] (or `[0, 1]`
    /// cold) and is widened until `v'` changes sign.
    ///
    /// # Errors
    /// As [`Problem::newton`].
    pub fn scalar(
        &self,
        p: u32,
        previous: Option<S>,
        tolerance: S,
        max_iterations: u32,
    ) -> Result<Solution<S, 2, N, M>, DistributionError> {
        self.validate()?;
        if p < 1
            || max_iterations == 0
            || tolerance.partial_cmp(&S::zero()) != Some(core::cmp::Ordering::Greater)
        {
            return Err(DistributionError::BadSettings);
        }
        let (r, q) = self.scalar_line();
        let derivative = |lambda: S| scalar_derivatives(&r, &q, p, lambda);
        let width = S::from_f64(0.01);
        let start = match previous.filter(|x| x.is_finite()) {
            Some(x) => (x - width, x + width),
            None => (S::zero(), S::one()),
        };
        let (bracket, widenings) = sign_change_bracket(&derivative, start);
        let (lambda, newton_iterations, converged) =
            safeguarded_newton(&derivative, bracket, tolerance, max_iterations);
        let split = [[lambda; M], [S::one() - lambda; M]];
        self.solution(split, p, widenings + newton_iterations, converged)
    }

    /// `τ̄_k = r_k + λ q_k` for both robots.
    fn scalar_line(&self) -> ([[S; N]; 2], [[S; N]; 2]) {
        let sum = |k: usize, i: usize| {
            let sensitivity = self.sensitivity(k);
            (0..M).fold(S::zero(), |a, j| a + sensitivity[i][j])
        };
        let r = [
            core::array::from_fn(|i| self.torques[0][i] / self.bounds[0][i]),
            core::array::from_fn(|i| self.torques[1][i] / self.bounds[1][i] + sum(1, i)),
        ];
        let q = [
            core::array::from_fn(|i| sum(0, i)),
            core::array::from_fn(|i| -sum(1, i)),
        ];
        (r, q)
    }
}

/// `v'(λ)/(2p)` and `v''(λ)/(2p)` on the line `τ̄_k = r_k + λ q_k`, both
/// divided by `σ^{2p}` (`σ = max |τ̄|` at λ, with q scaled like τ̄): the
/// signs and the Newton step `v'/v''` are unchanged, and `τ̄^{2p}` cannot
/// overflow.
fn scalar_derivatives<S: Float, const N: usize>(
    r: &[[S; N]; 2],
    q: &[[S; N]; 2],
    p: u32,
    lambda: S,
) -> (S, S) {
    let line: [[S; N]; 2] =
        core::array::from_fn(|k| core::array::from_fn(|i| r[k][i] + lambda * q[k][i]));
    let sigma = max_abs(&line);
    let scale = if sigma > S::zero() {
        S::one() / sigma
    } else {
        S::one()
    };
    let order = S::from_f64(f64::from(2 * p - 1));
    (0..2).flat_map(|k| (0..N).map(move |i| (k, i))).fold(
        (S::zero(), S::zero()),
        |(d1, d2), (k, i)| {
            let t = line[k][i] * scale;
            let qs = q[k][i] * scale;
            (
                d1 + qs * powi(t, 2 * p - 1),
                d2 + order * qs * qs * powi(t, 2 * p - 2),
            )
        },
    )
}

/// Widens `(lo, hi)` by its own width on the side where `v'` has the wrong
/// sign until `v'(lo) ≤ 0 ≤ v'(hi)` (at most 60 times); returns the
/// bracket and the number of widenings.
fn sign_change_bracket<S: Float>(derivative: &dyn Fn(S) -> (S, S), start: (S, S)) -> ((S, S), u32) {
    let (mut lo, mut hi) = start;
    let mut widenings = 0;
    for _ in 0..60 {
        let (a, b) = (derivative(lo).0, derivative(hi).0);
        if a <= S::zero() && b >= S::zero() {
            break;
        }
        let grow = hi - lo;
        if a > S::zero() {
            lo -= grow;
        }
        if b < S::zero() {
            hi += grow;
        }
        widenings += 1;
    }
    ((lo, hi), widenings)
}

/// Newton's method on `v'` from the bracket's middle, falling back to
/// bisection when the step leaves the bracket or `v''` is not positive;
/// returns the root, the iterations and whether it converged (Newton step
/// or bracket below `tolerance`).
fn safeguarded_newton<S: Float>(
    derivative: &dyn Fn(S) -> (S, S),
    (mut lo, mut hi): (S, S),
    tolerance: S,
    max_iterations: u32,
) -> (S, u32, bool) {
    let mut lambda = (lo + hi) * S::from_f64(0.5);
    let mut iterations = 0;
    for _ in 0..max_iterations {
        iterations += 1;
        let (d1, d2) = derivative(lambda);
        if d1 > S::zero() {
            hi = lambda
        } else {
            lo = lambda
        }
        let newton = lambda - d1 / d2;
        if d2 > S::zero() && (newton - lambda).abs() < tolerance {
            // At the root to the tolerance (also when d1 is exactly 0).
            return (newton, iterations, true);
        }
        lambda = if d2 > S::zero() && newton > lo && newton < hi {
            newton
        } else {
            (lo + hi) * S::from_f64(0.5)
        };
        if hi - lo < tolerance {
            return (lambda, iterations, true);
        }
    }
    (lambda, iterations, false)
}

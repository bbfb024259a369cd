//! Least squares on the physically consistent set (beyond the thesis):
//! minimise `f(θ) = |W θ − τ|² + μ |θ − θ₀|²` subject to every body's
//! pseudo-inertia `J_b(θ) ⪰ 0` (Wensing, Kim and Slotine 2017), a convex
//! problem (`f` strictly convex for `μ > 0`, `J_b` linear in θ) with one
//! optimum. Solved by the log-det barrier method (Boyd and Vandenberghe,
//! *Convex Optimization*, §11.3): Newton's method on
//! `s f(θ) − Σ_b ln det J_b(θ)` for growing `s`, each iterate strictly
//! consistent, until the duality gap bound `4 B / s` (B bodies, each a 4 × 4
//! cone) is below [`GAP`] of `|τ|²`. Where the unconstrained optimum is
//! consistent the estimate is that optimum, in the directions only the
//! prior fixes as well; where bodies sit on the boundary it satisfies the
//! optimality conditions. Either way it does not depend on where a descent
//! happens to stop.

use nalgebra::{DMatrix, DVector, Matrix4};

use crate::physical_identification::pseudo_inertia;

/// The problem through `WᵀW`, `Wᵀτ`, `|τ|²`: every Newton step costs
/// `O(p³)`, not `O(N p²)`. The first `10 B` entries of θ are the bodies'
/// parameters `[m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, the rest are free.
pub struct NormalEquations {
    /// `WᵀW`.
    pub wtw: DMatrix<f64>,
    /// `Wᵀτ`.
    pub wtt: DVector<f64>,
    /// `|τ|²`.
    pub tt: f64,
    /// θ₀, the estimate the directions without data fall back to.
    pub prior: DVector<f64>,
    /// μ > 0.
    pub mu: f64,
}

impl NormalEquations {
    /// `∇f(θ)`.
    fn gradient(&self, theta: &DVector<f64>) -> DVector<f64> {
        (&self.wtw * theta - &self.wtt + (theta - &self.prior) * self.mu) * 2.0
    }

    /// `f(θ + δ) − f(θ)` without forming either value: their difference
    /// would lose everything below `10⁻¹⁶ |τ|²`, more than the prior's
    /// whole share of `f` in the directions the data leaves free.
    pub fn change(&self, theta: &DVector<f64>, delta: &DVector<f64>) -> f64 {
        let fit = delta.dot(&(&self.wtw * (theta * 2.0 + delta) - &self.wtt * 2.0));
        let prior = delta.dot(&((theta - &self.prior) * 2.0 + delta));
        fit + self.mu * prior
    }
}

/// The barrier method stops when its duality gap bound is below this
/// fraction of `|τ|²` (or of 1 when `τ = 0`).
pub const GAP: f64 = 1e-18;

/// Each barrier stage multiplies `s` by this.
const GROWTH: f64 = 10.0;

/// A Newton stage stops when half the squared Newton decrement (the
/// predicted decrease, dimensionless for this self-concordant function) is
/// below this.
const CENTRED: f64 = 1e-14;

/// At most this many Newton steps per stage (the centring of one stage
/// from the last takes a few).
const MAX_NEWTON: usize = 100;

/// The consistent least-squares estimate from the strictly consistent
/// `start` (every body's pseudo-inertia positive definite; a start that is
/// not is returned as it is). Every iterate is strictly consistent.
pub fn solve(eq: &NormalEquations, start: DVector<f64>, bodies: usize) -> DVector<f64> {
    let cones = 4.0 * bodies as f64;
    let scale = if eq.tt > 0.0 { eq.tt } else { 1.0 };
    let mut s = cones / scale;
    let mut theta = centre(eq, start, s, bodies);
    while cones / s > GAP * scale {
        s *= GROWTH;
        theta = centre(eq, theta, s, bodies);
    }
    theta
}

/// Newton's method with backtracking on `s f − Σ ln det J_b` from a
/// strictly consistent θ, until centred, [`MAX_NEWTON`] steps, or no step
/// lowers the function (rounding: at large `s` the Newton decrement no
/// longer reaches [`CENTRED`], yet the steps still move θ towards the
/// optimum). Every iterate is strictly consistent and lowers the function.
fn centre(eq: &NormalEquations, mut theta: DVector<f64>, s: f64, bodies: usize) -> DVector<f64> {
    let p = theta.len();
    for _ in 0..MAX_NEWTON {
        let Some(inverses) = inverse_pseudo_inertias(&theta, bodies) else {
            break;
        };
        let mut gradient = eq.gradient(&theta) * s;
        let mut hessian = (&eq.wtw + DMatrix::identity(p, p) * eq.mu) * (2.0 * s);
        for (b, inverse) in inverses.iter().enumerate() {
            let (g, h) = barrier_derivatives(inverse);
            for k in 0..10 {
                gradient[10 * b + k] -= g[k];
                for l in 0..10 {
                    hessian[(10 * b + k, 10 * b + l)] += h[k][l];
                }
            }
        }
        let Some(step) = newton_step(&hessian, &gradient) else {
            break;
        };
        let decrement = -gradient.dot(&step);
        if decrement / 2.0 <= CENTRED {
            break;
        }
        match backtrack(eq, &theta, &step, s, decrement, bodies) {
            Some(next) => theta = next,
            None => break,
        }
    }
    theta
}

/// `−H⁻¹ g`, with `H` equilibrated by its diagonal first (θ mixes kilograms
/// and kilogram square metres).
fn newton_step(hessian: &DMatrix<f64>, gradient: &DVector<f64>) -> Option<DVector<f64>> {
    let d = hessian
        .diagonal()
        .map(|x| 1.0 / x.max(f64::MIN_POSITIVE).sqrt());
    let scaled = DMatrix::from_fn(hessian.nrows(), hessian.ncols(), |r, c| {
        hessian[(r, c)] * d[r] * d[c]
    });
    let solved = scaled.cholesky()?.solve(&gradient.component_mul(&d));
    Some(-solved.component_mul(&d))
}

/// The largest of 1, ½, ¼, … at which the step stays strictly consistent
/// and lowers the barrier function by at least a quarter of the decrease
/// predicted (Armijo); `None` when no such step is found above 2⁻⁶⁰.
fn backtrack(
    eq: &NormalEquations,
    theta: &DVector<f64>,
    step: &DVector<f64>,
    s: f64,
    decrement: f64,
    bodies: usize,
) -> Option<DVector<f64>> {
    let before = log_dets(theta, bodies)?;
    let mut t = 1.0;
    for _ in 0..60 {
        let delta = step * t;
        let trial = theta + &delta;
        if let Some(after) = log_dets(&trial, bodies) {
            let change = s * eq.change(theta, &delta) - (after - before);
            if change <= -0.25 * t * decrement {
                return Some(trial);
            }
        }
        t *= 0.5;
    }
    None
}

/// `Σ_b ln det J_b(θ)`, or `None` when a pseudo-inertia is not positive
/// definite.
fn log_dets(theta: &DVector<f64>, bodies: usize) -> Option<f64> {
    let mut sum = 0.0;
    for b in 0..bodies {
        let l = pseudo_inertia(&theta.as_slice()[10 * b..10 * b + 10])
            .cholesky()?
            .l();
        sum += 2.0 * (0..4).map(|i| l[(i, i)].ln()).sum::<f64>();
    }
    sum.is_finite().then_some(sum)
}

/// Every body's `J_b⁻¹`, or `None` when one is not positive definite.
fn inverse_pseudo_inertias(theta: &DVector<f64>, bodies: usize) -> Option<Vec<Matrix4<f64>>> {
    (0..bodies)
        .map(|b| {
            pseudo_inertia(&theta.as_slice()[10 * b..10 * b + 10])
                .cholesky()
                .map(|c| c.inverse())
        })
        .collect()
}

/// `∂_k ln det J = tr(J⁻¹ E_k)` and `−∂_k ∂_l ln det J = tr(J⁻¹ E_k J⁻¹ E_l)`
/// in one body's ten parameters, from `J⁻¹`, with `E_k = J(e_k)` (J is
/// linear in θ).
fn barrier_derivatives(inverse: &Matrix4<f64>) -> ([f64; 10], [[f64; 10]; 10]) {
    let basis: [Matrix4<f64>; 10] = std::array::from_fn(|k| {
        let mut e = [0.0; 10];
        e[k] = 1.0;
        pseudo_inertia(&e)
    });
    let products: [Matrix4<f64>; 10] = std::array::from_fn(|k| inverse * basis[k]);
    let gradient = std::array::from_fn(|k| products[k].trace());
    let hessian =
        std::array::from_fn(|k| std::array::from_fn(|l| (products[k] * products[l]).trace()));
    (gradient, hessian)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physical_identification::{min_eigenvalues, theta_from_log_cholesky};

    /// A deterministic pseudo-random number in [-0.5, 0.5).
    fn noise(k: usize) -> f64 {
        ((k as f64 + 1.0) * 0.754_877_666_246_692_8).fract() - 0.5
    }

    /// A rank-deficient regressor (`free` directions without data), columns
    /// of scales 10⁻³ to 10 as a robot's masses, first moments and inertias
    /// have, `bodies` consistent bodies and two free parameters, noisy
    /// torques, and a consistent prior near the truth.
    fn problem(bodies: usize, free: usize, seed: usize, spread: f64) -> NormalEquations {
        let p = 10 * bodies + 2;
        let (rows, rank) = (4 * p, p - free);
        let a = DMatrix::from_fn(rows, rank, |r, c| noise(seed + 31 * r + 7 * c + 1));
        let b = DMatrix::from_fn(rank, p, |r, c| noise(seed + 17 * r + 5 * c + 2));
        let scales = DMatrix::from_diagonal(&DVector::from_fn(p, |r, _| {
            10f64.powf(-3.0 + 4.0 * (noise(seed + 11 * r) + 0.5))
        }));
        let w = a * b * scales;
        let mut truth = DVector::from_fn(p, |r, _| noise(seed + r));
        let mut prior = truth.clone();
        for body in 0..bodies {
            let phi: Vec<f64> = (0..10)
                .map(|k| spread * noise(seed + 13 * body + k))
                .collect();
            let near: Vec<f64> = phi
                .iter()
                .enumerate()
                .map(|(k, x)| x + 0.05 * noise(seed + 101 * body + k))
                .collect();
            let slot = 10 * body..10 * body + 10;
            truth
                .rows_mut(slot.start, 10)
                .copy_from_slice(&theta_from_log_cholesky(&phi));
            prior
                .rows_mut(slot.start, 10)
                .copy_from_slice(&theta_from_log_cholesky(&near));
        }
        let tau = &w * &truth + DVector::from_fn(rows, |r, _| 1e-3 * noise(seed + 3 * r));
        NormalEquations {
            mu: 1e-6 * w.norm_squared() / p as f64,
            wtt: w.transpose() * &tau,
            tt: tau.norm_squared(),
            wtw: w.transpose() * &w,
            prior,
        }
    }

    /// `(WᵀW + μ1)⁻¹ (Wᵀτ + μ θ₀)`, the optimum without the constraint.
    fn unconstrained(eq: &NormalEquations) -> DVector<f64> {
        let p = eq.wtw.nrows();
        (&eq.wtw + DMatrix::identity(p, p) * eq.mu)
            .cholesky()
            .unwrap()
            .solve(&(&eq.wtt + &eq.prior * eq.mu))
    }

    /// The problem is strictly convex on a convex set, so where the
    /// unconstrained optimum is realisable it is the estimate, in the
    /// directions the data leaves free as well.
    #[test]
    fn the_estimate_is_the_unconstrained_optimum_where_that_is_realisable() {
        let bodies = 2;
        for seed in (0..12).map(|k| 40 * k) {
            let eq = problem(bodies, 6, seed, 0.4);
            let optimum = unconstrained(&eq);
            let realisable = min_eigenvalues(optimum.as_slice(), bodies);
            assert!(realisable.iter().all(|&e| e > 1e-6), "{realisable:?}");
            let estimate = solve(&eq, eq.prior.clone(), bodies);
            let error = (&estimate - &optimum).amax() / optimum.amax();
            assert!(error < 1e-8, "seed {seed}: {error:e}");
        }
    }

    /// Without data the estimate is the prior; with zero torques it is
    /// still consistent and finite (`|τ|² = 0` sets the gap's scale to 1).
    #[test]
    fn degenerate_problems_give_the_prior_or_a_consistent_estimate() {
        let bodies = 2;
        let mut eq = problem(bodies, 3, 7, 0.4);
        let p = eq.wtw.nrows();
        let (wtw, wtt, tt) = (eq.wtw.clone(), eq.wtt.clone(), eq.tt);
        (eq.wtw, eq.wtt, eq.tt, eq.mu) = (DMatrix::zeros(p, p), DVector::zeros(p), 0.0, 1e-3);
        let estimate = solve(&eq, eq.prior.clone(), bodies);
        let error = (&estimate - &eq.prior).amax() / eq.prior.amax();
        assert!(error <= 1e-9, "{error:e}");
        (eq.wtw, eq.wtt, eq.tt) = (wtw, wtt * 0.0, tt * 0.0);
        let estimate = solve(&eq, eq.prior.clone(), bodies);
        // Zero torques pull every body to the boundary (θ = 0 fits them):
        // consistent to rounding.
        let smallest = min_eigenvalues(estimate.as_slice(), bodies);
        assert!(smallest.iter().all(|&e| e > -1e-12), "{smallest:?}");
        assert!(estimate.iter().all(|x| x.is_finite()));
    }

    /// Where the unconstrained optimum is not realisable, the estimate is
    /// consistent and satisfies the optimality (KKT) conditions, sufficient
    /// for this convex problem: the free parameters' gradient vanishes, and
    /// each body's gradient block `g_b` is `J_bᵀ(Z_b)` for the one symmetric
    /// `Z_b = G(g_b)` (`pseudo_inertia::gradient_matrix`) with `Z_b ⪰ 0` and
    /// `⟨Z_b, J_b⟩ = g_bᵀ θ_b = 0`.
    #[test]
    fn on_the_boundary_the_estimate_satisfies_the_optimality_conditions() {
        use dynreg_runtime::pseudo_inertia::gradient_matrix;
        let bodies = 2;
        let mut boundary_cases = 0;
        for seed in (0..16).map(|k| 37 * k + 5) {
            // Thin bodies (large log-Cholesky spreads) and torques that fit
            // badly push the unconstrained optimum out of the set.
            let mut eq = problem(bodies, 3, seed, 3.0);
            eq.wtt *= 1.0 + 0.3 * noise(seed);
            let optimum = unconstrained(&eq);
            if min_eigenvalues(optimum.as_slice(), bodies)
                .iter()
                .all(|&e| e > 0.0)
            {
                continue;
            }
            boundary_cases += 1;
            let estimate = solve(&eq, eq.prior.clone(), bodies);
            let smallest = min_eigenvalues(estimate.as_slice(), bodies);
            assert!(smallest.iter().all(|&e| e > 0.0), "{smallest:?}");
            let gradient = eq.gradient(&estimate);
            let scale = eq.gradient(&eq.prior).amax();
            assert!(
                gradient.rows(10 * bodies, 2).amax() <= 1e-9 * scale,
                "{gradient}"
            );
            for b in 0..bodies {
                let g: [f64; 10] = std::array::from_fn(|k| gradient[10 * b + k]);
                let z = gradient_matrix(&g);
                let z = Matrix4::from_fn(|r, c| z[r][c]);
                let lowest = z.symmetric_eigen().eigenvalues.min();
                assert!(
                    lowest >= -1e-9 * scale,
                    "seed {seed} body {b}: Z ⪰ 0 fails: {lowest:e}"
                );
                let theta = estimate.rows(10 * b, 10);
                let complementarity = DVector::from_row_slice(&g).dot(&theta);
                assert!(
                    complementarity.abs() <= 1e-9 * scale * theta.amax(),
                    "seed {seed} body {b}: ⟨Z, J⟩ = {complementarity:e}"
                );
            }
        }
        assert!(boundary_cases >= 4, "{boundary_cases} boundary cases");
    }
}

//! Physically consistent identification (beyond the thesis): the full
//! parameter set constrained so that every body's pseudo-inertia
//! `J = [[Σ, h], [hᵀ, m]] ⪰ 0` (`Σ = ½ tr(I)·1 − I` about the body origin,
//! `h = m c`; Wensing, Kim and Slotine 2017), which is exactly the set of
//! realisable mass distributions: `|W θ − τ|² + μ |θ − θ₀|²` minimised on
//! that set by [`crate::consistent_least_squares`] (a log-det barrier
//! method; the problem is convex, its optimum unique). The rows are
//! weighted by the per-joint noise of the ordinary fit; `θ₀` is the
//! consistent projection of the model's nominal bodies (a realisable body
//! as it is, an unrealisable or singular one with its pseudo-inertia
//! eigenvalues raised to at least 1 % of the largest) and `μ` (by default
//! 10⁻⁶ of `WᵀW`'s mean diagonal, [`PRIOR_WEIGHT`]) fixes the directions
//! the data leaves free. Where
//! noisy data favours an unrealisable body the estimate lies at the
//! boundary of the consistent set (a pseudo-inertia eigenvalue near zero: a
//! flat or point-like body), never across it. Drive parameters stay linear
//! and free. The log-Cholesky parametrisation of Rucker and Wensing (2022),
//! `J = UᵀU`, here gives consistent bodies from any ten numbers (the
//! projection, tests and simulated logs).

use nalgebra::{DVector, Matrix4};

use crate::Model;
use crate::consistent_least_squares::{self, NormalEquations};
use crate::identification::{
    self, FitColumns, Identification, ParamSet, Samples, Weighting, reduce,
};
use crate::params::{ParamKind, ParamLayout};

/// Pseudo-inertia of one body's ten parameters `[m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`
/// (the runtime's [`dynreg_runtime::pseudo_inertia::pseudo_inertia`] as a matrix).
pub fn pseudo_inertia(theta: &[f64]) -> Matrix4<f64> {
    let block: [f64; 10] = std::array::from_fn(|k| theta[k]);
    let j = dynreg_runtime::pseudo_inertia::pseudo_inertia(&block);
    Matrix4::from_fn(|r, c| j[r][c])
}

/// The smallest pseudo-inertia eigenvalue of each of the first `bodies`
/// ten-parameter blocks of `theta`.
pub fn min_eigenvalues(theta: &[f64], bodies: usize) -> Vec<f64> {
    (0..bodies)
        .map(|b| {
            pseudo_inertia(&theta[10 * b..10 * b + 10])
                .symmetric_eigen()
                .eigenvalues
                .min()
        })
        .collect()
}

/// The ten parameters of the body whose log-Cholesky numbers are `phi`
/// (`α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃`).
pub fn theta_from_log_cholesky(phi: &[f64]) -> [f64; 10] {
    let u = cholesky_factor(phi);
    parameters(&(u.transpose() * u))
}

/// `U(φ)`, with `J = UᵀU`.
fn cholesky_factor(phi: &[f64]) -> Matrix4<f64> {
    let mut u = Matrix4::identity();
    for (k, &(r, c)) in FACTOR_ENTRIES.iter().enumerate().skip(1) {
        u[(r, c)] = if r == c { phi[k].exp() } else { phi[k] };
    }
    u * phi[0].exp()
}

/// The entry of `U` each log-Cholesky number sets (after the scale α):
/// the diagonal through its logarithm, the rest as it is.
const FACTOR_ENTRIES: [(usize, usize); 10] = [
    (3, 3),
    (0, 0),
    (1, 1),
    (2, 2),
    (0, 1),
    (1, 2),
    (0, 2),
    (0, 3),
    (1, 3),
    (2, 3),
];

/// The ten parameters of the (symmetric) pseudo-inertia `j`.
fn parameters(j: &Matrix4<f64>) -> [f64; 10] {
    dynreg_runtime::pseudo_inertia::parameters(&std::array::from_fn(|r| {
        std::array::from_fn(|c| j[(r, c)])
    }))
}

/// The log-Cholesky numbers of a body, its pseudo-inertia first made
/// positive definite (eigenvalues raised to at least `floor` times the
/// largest): a consistent starting point even from inconsistent tables.
pub fn log_cholesky_from_theta(theta: &[f64], floor: f64) -> [f64; 10] {
    let j = pseudo_inertia(theta);
    let eigen = j.symmetric_eigen();
    let top = eigen.eigenvalues.max().max(1e-12);
    let clamped = eigen.eigenvalues.map(|x| x.max(floor * top));
    let spd =
        eigen.eigenvectors * Matrix4::from_diagonal(&clamped) * eigen.eigenvectors.transpose();
    let symmetric = (spd + spd.transpose()) * 0.5;
    // J = L Lᵀ, so U = Lᵀ gives J = UᵀU.
    let l = symmetric
        .cholesky()
        .map(|c| c.l())
        .unwrap_or_else(Matrix4::identity);
    let u = l.transpose();
    let scale = u[(3, 3)];
    let n = u / scale;
    std::array::from_fn(|k| match FACTOR_ENTRIES[k] {
        _ if k == 0 => scale.ln(),
        (r, c) if r == c => n[(r, c)].ln(),
        (r, c) => n[(r, c)],
    })
}

/// The default weight of the prior, μ as a fraction of `WᵀW`'s mean
/// diagonal: enough to fix the directions the data leaves free, too little
/// to move the ones it determines.
pub const PRIOR_WEIGHT: f64 = 1e-6;

/// Physically consistent identification of every body (module
/// documentation), the prior weighted by `prior_weight` (μ as a fraction of
/// `WᵀW`'s mean diagonal; [`PRIOR_WEIGHT`] by default).
///
/// # Errors
/// As [`identification::identify`]; a `prior_weight` that is not finite and
/// positive.
pub fn identify_physical(
    model: &Model,
    drive: bool,
    samples: &Samples,
    prior_weight: f64,
) -> Result<Identification, String> {
    if !(prior_weight.is_finite() && prior_weight > 0.0) {
        return Err(format!(
            "prior weight {prior_weight}: expected a finite number above 0 (default {PRIOR_WEIGHT})"
        ));
    }
    let layout = ParamLayout::new(ParamKind::Ten, drive);
    let bodies = ParamLayout::blocks(model);
    let linear = identification::identify(
        model,
        layout,
        samples,
        ParamSet::Full,
        Weighting::PerJointNoise,
    )?;
    let weights = identification::inverse_noise(&linear.residual_rms_per_joint);
    let reduced = reduce(model, layout, samples, FitColumns::All, &weights)?;
    // The divergence is from the consistent projection of the nominal
    // values (tables are not always realisable: the PUMA's links 1 and 3
    // are not), which is also where the barrier method starts.
    let prior = consistent_start(&layout.nominal(model), bodies);
    // The weighted `WᵀW = RᵀR`, `Wᵀτ = Rᵀz`, `|τ|² = |z|² + unfit` and
    // `|W|²_F = |R|²_F` of the streamed reduction.
    let (r, z) = (&reduced.r, &reduced.z);
    let normal = NormalEquations {
        wtw: r.transpose() * r,
        wtt: r.transpose() * z,
        tt: z.norm_squared() + reduced.unfit,
        mu: prior_weight * r.norm_squared() / r.ncols() as f64,
        prior: prior.clone(),
    };
    let theta = consistent_least_squares::solve(&normal, prior, bodies);
    let rms = identification::residual_rms(model, layout, samples, FitColumns::All, &theta);
    let min_eigenvalues = min_eigenvalues(theta.as_slice(), bodies);
    Ok(Identification {
        estimate: theta.iter().copied().collect(),
        std_dev: vec![None; theta.len()],
        relative_std_pct: vec![None; theta.len()],
        residual_rms_per_joint: rms,
        pseudo_inertia_min_eigenvalue: min_eigenvalues,
        ..linear
    })
}

/// Each nominal body's consistent projection (its pseudo-inertia made
/// positive definite through the log-Cholesky factor), the drive
/// parameters as they are: strictly consistent.
fn consistent_start(nominal: &DVector<f64>, bodies: usize) -> DVector<f64> {
    let mut start = nominal.clone();
    for b in 0..bodies {
        let body = &nominal.as_slice()[10 * b..10 * b + 10];
        let phi = log_cholesky_from_theta(body, projection_floor(body));
        start
            .rows_mut(10 * b, 10)
            .copy_from_slice(&theta_from_log_cholesky(&phi));
    }
    start
}

/// The eigenvalue floor of a nominal body's consistent projection, as a
/// fraction of its largest pseudo-inertia eigenvalue: a realisable body is
/// kept as it is (its smallest eigenvalue is already above 10⁻⁶ of the
/// largest), an unrealisable or singular one is raised to 1 %. A uniform
/// 1 % would inflate every link smaller than about a tenth of a metre,
/// whose second moments are below 1 % of its mass (the xArm 7's first link:
/// 1.3·10⁻³ against 2.38), and pull the estimate away from a nominal model
/// that fits the data exactly.
fn projection_floor(body: &[f64]) -> f64 {
    let eigenvalues = pseudo_inertia(body).symmetric_eigen().eigenvalues;
    if eigenvalues.min() > 1e-6 * eigenvalues.max() {
        1e-6
    } else {
        1e-2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn consistent_body(seed: u64) -> [f64; 10] {
        let x = |k: u64| ((seed * 7919 + k * 104_729) as f64 * 0.618_033_988_749_895).fract() - 0.5;
        let phi: Vec<f64> = (0..10).map(|k| x(k as u64)).collect();
        theta_from_log_cholesky(&phi)
    }

    #[test]
    fn every_log_cholesky_value_is_a_realisable_body() {
        for seed in 0..200 {
            let theta = consistent_body(seed);
            let j = pseudo_inertia(&theta);
            assert!(j.symmetric_eigen().eigenvalues.min() > 0.0, "{theta:?}");
            // Realisable bodies satisfy the triangle inequality about the COM.
            let m = theta[0];
            let c = nalgebra::Vector3::new(theta[1], theta[2], theta[3]) / m;
            let origin = nalgebra::Matrix3::new(
                theta[4], theta[5], theta[7], theta[5], theta[6], theta[8], theta[7], theta[8],
                theta[9],
            );
            let com =
                origin - m * (nalgebra::Matrix3::identity() * c.norm_squared() - c * c.transpose());
            let p = com.symmetric_eigen().eigenvalues;
            for i in 0..3 {
                assert!(p[i] + p[(i + 1) % 3] >= p[(i + 2) % 3] - 1e-12, "{p:?}");
            }
        }
    }

    #[test]
    fn log_cholesky_round_trips_consistent_bodies() {
        for seed in 0..100 {
            let theta = consistent_body(seed);
            let back = theta_from_log_cholesky(&log_cholesky_from_theta(&theta, 0.0));
            for (a, b) in theta.iter().zip(&back) {
                assert!(
                    (a - b).abs() < 1e-10 * (1.0 + a.abs()),
                    "{theta:?} → {back:?}"
                );
            }
        }
    }

    #[test]
    fn a_point_mass_has_a_rank_one_pseudo_inertia() {
        let (m, c) = (2.5, [0.1, -0.2, 0.3]);
        let h = [m * c[0], m * c[1], m * c[2]];
        let s = |a: usize, b: usize| m * c[a] * c[b];
        // Tensor entries about the origin: I = m(|c|²1 − c cᵀ).
        let r2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        let theta = [
            m,
            h[0],
            h[1],
            h[2],
            m * r2 - s(0, 0),
            -s(0, 1),
            m * r2 - s(1, 1),
            -s(0, 2),
            -s(1, 2),
            m * r2 - s(2, 2),
        ];
        let j = pseudo_inertia(&theta);
        let v = nalgebra::Vector4::new(c[0], c[1], c[2], 1.0);
        assert!((j - v * v.transpose() * m).norm() < 1e-12);
    }
}

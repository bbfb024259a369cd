//! Identification of the dynamic parameters from measured motion and
//! torque (beyond the thesis, which estimates them online): the regressor
//! stacked over the samples, `W θ = τ`, solved for the base parameters by
//! ordinary least squares and, optionally, weighted least squares with the
//! per-joint noise variance estimated from the ordinary residuals (Gautier's
//! procedure); the covariance `σ² (WᵀW)⁻¹` gives each estimate's standard
//! deviation. The full parameter set (not identifiable from torques alone)
//! is estimated as the least-squares solution closest to the model's
//! nominal values (the data fixes the row space of `W`, the nominal values
//! the rest), with a flag for the parameters the data determines.
//!
//! Without measured accelerations, velocities and accelerations come from
//! [`filtered_derivatives`]: a zero-phase (forward–backward) second-order
//! Butterworth low-pass of the positions, then central differences.

use nalgebra::{DMatrix, DVector, Dyn, SVD};

use crate::Model;
use crate::base_parameters::base_parameters;
use crate::mimic;
use crate::params::ParamLayout;
use crate::regressor_recursive::regressor;

/// Measured samples, one row per time (joint coordinates in model order).
#[derive(Clone, Debug, Default)]
pub struct Samples {
    /// Time (s), increasing.
    pub t: Vec<f64>,
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities.
    pub qd: Vec<Vec<f64>>,
    /// Accelerations.
    pub qdd: Vec<Vec<f64>>,
    /// Joint torques (forces for prismatic joints).
    pub tau: Vec<Vec<f64>>,
}

/// Which parameters to estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamSet {
    /// The base (identifiable) parameters.
    Base,
    /// Every parameter of the layout, regularised towards the nominal ones.
    Full,
}

/// Ordinary or weighted least squares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Weighting {
    /// Every row weighted alike.
    Ordinary,
    /// Rows of joint j weighted by `1/σ_j`, `σ_j` from the ordinary residuals.
    PerJointNoise,
}

/// An identification result.
#[derive(Clone, Debug)]
pub struct Identification {
    /// Names of the estimated parameters (base: readable combinations).
    pub param_names: Vec<String>,
    /// The estimate.
    pub estimate: Vec<f64>,
    /// Standard deviation of each estimate (`None` where the data does not
    /// determine the parameter).
    pub std_dev: Vec<Option<f64>>,
    /// `100 σ_i / |θ_i|` (`None` for an undetermined or zero estimate).
    pub relative_std_pct: Vec<Option<f64>>,
    /// Whether the data determines each parameter.
    pub determined: Vec<bool>,
    /// Condition number of the (weighted) stacked regressor.
    pub condition_number: f64,
    /// RMS of measured minus predicted torque, per joint.
    pub residual_rms_per_joint: Vec<f64>,
    /// The same for the model's nominal parameters: a wrong model (a changed
    /// payload, say) shows here against the fitted residuals.
    pub nominal_residual_rms_per_joint: Vec<f64>,
    /// Samples used.
    pub samples_used: usize,
    /// Per body, the smallest eigenvalue of the estimate's pseudo-inertia
    /// (not negative: physically consistent); empty for base parameters.
    pub pseudo_inertia_min_eigenvalue: Vec<f64>,
}

/// Per sample, one value per joint.
pub type Trajectory = Vec<Vec<f64>>;

/// Relative singular value below which the stacked regressor is rank deficient.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// The largest regressor entry or torque identification accepts: the normal
/// equations and residual sums square them, which must not overflow f64.
pub const MAX_MAGNITUDE: f64 = 1e120;

/// Iterations the SVD may take (it needs a few per singular value; the
/// bound turns a matrix it cannot reduce into an error instead of a hang).
const MAX_SVD_ITERATIONS: usize = 100_000;

/// Velocities and accelerations from positions sampled at a uniform rate:
/// zero-phase second-order Butterworth low-pass at `cutoff_hz`, then
/// central differences (one-sided at the ends).
///
/// # Errors
/// Fewer than 5 samples, non-uniform sampling (beyond 1 %), or a cutoff
/// not below the Nyquist frequency.
pub fn filtered_derivatives(
    t: &[f64],
    q: &[Vec<f64>],
    cutoff_hz: f64,
) -> Result<(Trajectory, Trajectory), String> {
    let count = t.len();
    if count < 5 {
        return Err(format!("{count} samples: differentiation needs at least 5"));
    }
    let dt = (t[count - 1] - t[0]) / (count - 1) as f64;
    if let Some(k) = (1..count).find(|&k| ((t[k] - t[k - 1]) - dt).abs() > 0.01 * dt) {
        return Err(format!(
            "sample {k}: time step {} s differs from the mean {dt} s; without qdd_ columns the samples must be uniform",
            t[k] - t[k - 1]
        ));
    }
    let nyquist = 0.5 / dt;
    if !(cutoff_hz > 0.0 && cutoff_hz < nyquist) {
        return Err(format!(
            "cutoff {cutoff_hz} Hz: must be positive and below the Nyquist frequency {nyquist} Hz"
        ));
    }
    let joints = q.first().map_or(0, Vec::len);
    let mut qd = vec![vec![0.0; joints]; count];
    let mut qdd = vec![vec![0.0; joints]; count];
    for j in 0..joints {
        let x: Vec<f64> = q.iter().map(|row| row[j]).collect();
        let smooth = filtfilt(&x, cutoff_hz * dt);
        let v = differentiate(&smooth, dt);
        let a = differentiate(&v, dt);
        for k in 0..count {
            qd[k][j] = v[k];
            qdd[k][j] = a[k];
        }
    }
    Ok((qd, qdd))
}

/// Second-order Butterworth low-pass (bilinear, prewarped) at
/// `cutoff · sample rate`, run forward then backward (zero phase), the
/// ends padded by odd reflection so the start-up transient stays outside.
fn filtfilt(x: &[f64], cutoff: f64) -> Vec<f64> {
    let k = (std::f64::consts::PI * cutoff).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let b = [k * k * norm, 2.0 * k * k * norm, k * k * norm];
    let a = [
        2.0 * (k * k - 1.0) * norm,
        (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
    ];
    let pad = (3.0 / cutoff).ceil().min((x.len() - 1) as f64) as usize;
    let (first, last) = (x[0], x[x.len() - 1]);
    let mut padded: Vec<f64> = (1..=pad).rev().map(|i| 2.0 * first - x[i]).collect();
    padded.extend_from_slice(x);
    padded.extend((1..=pad).map(|i| 2.0 * last - x[x.len() - 1 - i]));
    let run = |input: &[f64]| -> Vec<f64> {
        let (mut x1, mut x2, mut y1, mut y2) = (input[0], input[0], input[0], input[0]);
        input
            .iter()
            .map(|&x0| {
                let y0 = b[0] * x0 + b[1] * x1 + b[2] * x2 - a[0] * y1 - a[1] * y2;
                (x2, x1, y2, y1) = (x1, x0, y1, y0);
                y0
            })
            .collect()
    };
    let mut forward = run(&padded);
    forward.reverse();
    let mut both = run(&forward);
    both.reverse();
    both[pad..pad + x.len()].to_vec()
}

fn differentiate(x: &[f64], dt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| match k {
            0 => (x[1] - x[0]) / dt,
            k if k == n - 1 => (x[n - 1] - x[n - 2]) / dt,
            k => (x[k + 1] - x[k - 1]) / (2.0 * dt),
        })
        .collect()
}

/// The regressor of every sample stacked (`N·n × p`) and the torques.
pub fn stack(
    model: &Model,
    layout: ParamLayout,
    samples: &Samples,
) -> (DMatrix<f64>, DVector<f64>) {
    let (n, p) = (model.nq(), layout.count(model));
    let count = samples.t.len();
    let mut w = DMatrix::zeros(count * n, p);
    let mut tau = DVector::zeros(count * n);
    for k in 0..count {
        let y = regressor(
            model,
            layout,
            &mimic::positions(model, &samples.q[k]),
            &mimic::rates(model, &samples.qd[k]),
            &mimic::rates(model, &samples.qdd[k]),
        );
        w.view_mut((k * n, 0), (n, p))
            .copy_from(&mimic::reduce_rows(model, &y));
        for j in 0..n {
            tau[k * n + j] = samples.tau[k][j];
        }
    }
    (w, tau)
}

/// Identifies `params` of `model` in `layout` from `samples`.
///
/// # Errors
/// Too few samples for the parameters, or data that does not excite every
/// base parameter (rank deficiency, with the condition number).
pub fn identify(
    model: &Model,
    layout: ParamLayout,
    samples: &Samples,
    params: ParamSet,
    weighting: Weighting,
) -> Result<Identification, String> {
    let n = model.nq();
    let (w_full, tau) = stack(model, layout, samples);
    check_magnitudes(&w_full, &tau, samples, n)?;
    let nominal = layout.nominal(model);
    let nominal_residual = per_joint_rms(&(&tau - &w_full * &nominal), n);
    let (w, names, prior) = match params {
        ParamSet::Base => {
            let base = base_parameters(model, layout, 0)?;
            let w_b = base.regressor(&w_full);
            let prior = base.theta(&nominal);
            (w_b, base.names, prior)
        }
        ParamSet::Full => (w_full, layout.names(model), nominal),
    };
    let p = w.ncols();
    if w.nrows() <= p {
        return Err(format!(
            "{} samples of {n} joints give {} equations for {p} parameters: record more samples",
            samples.t.len(),
            w.nrows()
        ));
    }
    let first = solve(&w, &tau, &prior, params)?;
    let fit = match weighting {
        Weighting::Ordinary => first,
        Weighting::PerJointNoise => reweighted(&w, &tau, &prior, params, &first, n)?,
    };
    let relative_std_pct = fit
        .estimate
        .iter()
        .zip(&fit.std_dev)
        .map(|(&x, s)| s.filter(|_| x != 0.0).map(|s| 100.0 * s / x.abs()))
        .collect();
    Ok(Identification {
        param_names: names,
        estimate: fit.estimate.iter().copied().collect(),
        std_dev: fit.std_dev,
        relative_std_pct,
        determined: fit.determined,
        condition_number: fit.condition_number,
        residual_rms_per_joint: per_joint_rms(&fit.residual, n),
        nominal_residual_rms_per_joint: nominal_residual,
        samples_used: samples.t.len(),
        pseudo_inertia_min_eigenvalue: match params {
            ParamSet::Base => Vec::new(),
            ParamSet::Full => crate::physical_identification::min_eigenvalues(
                fit.estimate.as_slice(),
                ParamLayout::blocks(model),
            ),
        },
    })
}

/// Every regressor entry and torque finite and at most [`MAX_MAGNITUDE`],
/// or the sample (of `n` rows) that is not.
fn check_magnitudes(
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    samples: &Samples,
    n: usize,
) -> Result<(), String> {
    let usable = |x: &f64| x.abs() <= MAX_MAGNITUDE;
    let usable_row = |r: usize| usable(&tau[r]) && w.row(r).iter().all(usable);
    match (0..w.nrows()).find(|&r| !usable_row(r)) {
        Some(r) => Err(format!(
            "sample {} (t = {} s): its regressor or torque is not finite or exceeds \
             {MAX_MAGNITUDE:e}, too large for least squares in f64: expected a robot's \
             positions, velocities, accelerations and torques",
            r / n,
            samples.t[r / n]
        )),
        None => Ok(()),
    }
}

/// The weighted least-squares refit: each joint's rows divided by the RMS
/// of its residual in the ordinary fit `first` (its noise estimate), the
/// residual reported unweighted.
fn reweighted(
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    prior: &DVector<f64>,
    params: ParamSet,
    first: &Fit,
    n: usize,
) -> Result<Fit, String> {
    let sigma = per_joint_rms(&first.residual, n);
    let weights: Vec<f64> = sigma
        .iter()
        .map(|&s| if s > 0.0 { 1.0 / s } else { 1.0 })
        .collect();
    let scaled = DMatrix::from_fn(w.nrows(), w.ncols(), |r, c| w[(r, c)] * weights[r % n]);
    let tau_w = DVector::from_fn(tau.len(), |r, _| tau[r] * weights[r % n]);
    let weighted = solve(&scaled, &tau_w, prior, params)?;
    Ok(Fit {
        residual: tau - w * &weighted.estimate,
        ..weighted
    })
}

/// The SVD of `w` (with both factors), refused for non-finite `w` or `tau`
/// and bounded in iterations.
fn bounded_svd(w: &DMatrix<f64>, tau: &DVector<f64>) -> Result<SVD<f64, Dyn, Dyn>, String> {
    if !(w.iter().all(|x| x.is_finite()) && tau.iter().all(|x| x.is_finite())) {
        return Err("the weighted regressor or torques overflow f64: \
                    expected torques and residuals within f64's range"
            .into());
    }
    w.clone()
        .try_svd(true, true, f64::EPSILON, MAX_SVD_ITERATIONS)
        .ok_or_else(|| "the SVD of the stacked regressor did not converge".into())
}

/// One least-squares solution with its statistics.
struct Fit {
    estimate: DVector<f64>,
    std_dev: Vec<Option<f64>>,
    determined: Vec<bool>,
    condition_number: f64,
    residual: DVector<f64>,
}

/// `min |Wθ − τ|²` by SVD (base: `W` must have full rank); where `W` is
/// rank deficient (the full set), the minimiser closest to `θ₀`, so that
/// directions the data leaves free stay at the nominal values.
fn solve(
    w: &DMatrix<f64>,
    tau: &DVector<f64>,
    prior: &DVector<f64>,
    params: ParamSet,
) -> Result<Fit, String> {
    let p = w.ncols();
    let svd = bounded_svd(w, tau)?;
    let (u, v_t) = (
        svd.u.as_ref().ok_or("SVD without U")?,
        svd.v_t.as_ref().ok_or("SVD without V")?,
    );
    let s = &svd.singular_values;
    let s_max = s.max();
    let rank = s.iter().filter(|&&x| x > RANK_TOLERANCE * s_max).count();
    let s_min = s
        .iter()
        .copied()
        .filter(|&x| x > RANK_TOLERANCE * s_max)
        .fold(f64::INFINITY, f64::min);
    if params == ParamSet::Base && rank < p {
        return Err(format!(
            "the data excites only {rank} of the {p} base parameters (condition number {:.3e}): excite every joint over a wider range of positions, velocities and accelerations",
            s_max / s.min().max(f64::MIN_POSITIVE)
        ));
    }
    // θ = θ₀ + V_r S_r⁻¹ U_rᵀ (τ − W θ₀): the least-squares solution closest to θ₀.
    let offset = tau - w * prior;
    let mut estimate = prior.clone();
    for i in (0..s.len()).filter(|&i| s[i] > RANK_TOLERANCE * s_max) {
        let coefficient = u.column(i).dot(&offset) / s[i];
        estimate += v_t.row(i).transpose() * coefficient;
    }
    let residual = tau - w * &estimate;
    let dof = (w.nrows() - rank).max(1) as f64;
    let variance = residual.norm_squared() / dof;
    let kept: Vec<usize> = (0..s.len())
        .filter(|&i| s[i] > RANK_TOLERANCE * s_max)
        .collect();
    let std_dev_and_determined: Vec<(Option<f64>, bool)> = (0..p)
        .map(|c| {
            let in_row_space: f64 = kept.iter().map(|&i| v_t[(i, c)].powi(2)).sum();
            let var: f64 = kept
                .iter()
                .map(|&i| (v_t[(i, c)] / s[i]).powi(2))
                .sum::<f64>()
                * variance;
            let determined = in_row_space > 1.0 - 1e-6;
            (determined.then(|| var.sqrt()), determined)
        })
        .collect();
    Ok(Fit {
        estimate,
        std_dev: std_dev_and_determined.iter().map(|x| x.0).collect(),
        determined: std_dev_and_determined.iter().map(|x| x.1).collect(),
        condition_number: s_max / s_min,
        residual,
    })
}

/// RMS of the rows of each joint (`r[k·n + j]`).
pub(crate) fn per_joint_rms(r: &DVector<f64>, n: usize) -> Vec<f64> {
    let count = (r.len() / n.max(1)).max(1) as f64;
    (0..n)
        .map(|j| {
            (r.iter()
                .skip(j)
                .step_by(n.max(1))
                .map(|x| x * x)
                .sum::<f64>()
                / count)
                .sqrt()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slow sine passes with zero phase and its derivatives are right;
    /// a fast ripple of encoder size is suppressed (second order, run
    /// twice: −80 dB per decade, what differentiating twice needs).
    #[test]
    fn filtered_derivatives_of_sines() {
        let rate = 1000.0;
        let t: Vec<f64> = (0..5000).map(|k| k as f64 / rate).collect();
        let w = 2.0 * std::f64::consts::PI * 0.5;
        let fast = 2.0 * std::f64::consts::PI * 100.0;
        let q: Vec<Vec<f64>> = t
            .iter()
            .map(|&t| vec![(w * t).sin(), (w * t).sin() + 1e-4 * (fast * t).sin()])
            .collect();
        let (qd, qdd) = filtered_derivatives(&t, &q, 10.0).unwrap();
        for k in 500..4500 {
            let (v, a) = (w * (w * t[k]).cos(), -w * w * (w * t[k]).sin());
            for j in 0..2 {
                assert!(
                    (qd[k][j] - v).abs() < 1e-3 * w,
                    "qd {k} {j}: {} vs {v}",
                    qd[k][j]
                );
                assert!(
                    (qdd[k][j] - a).abs() < 2e-2 * w * w,
                    "qdd {k} {j}: {} vs {a}",
                    qdd[k][j]
                );
            }
        }
        assert!(filtered_derivatives(&t[..4], &q[..4], 10.0).is_err());
        assert!(
            filtered_derivatives(&t, &q, 600.0)
                .unwrap_err()
                .contains("Nyquist")
        );
        let mut uneven = t.clone();
        uneven[10] += 0.0005;
        assert!(
            filtered_derivatives(&uneven, &q, 10.0)
                .unwrap_err()
                .contains("uniform")
        );
    }
}

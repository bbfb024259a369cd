//! Base (identifiable) parameters: first the exact regrouping rules
//! ([`crate::regrouping`], `θ' = K_r θ` with coefficients from the
//! geometry), then the numerical method on the coordinates the rules keep:
//! the regressor stacked over random states, `W = [Y(x₁); …; Y(x_S)]`, its
//! independent columns chosen by Gram–Schmidt with pivoting on the largest
//! remaining column norm (Businger–Golub), and any further dependent column
//! regrouped onto them by least squares: `W_D = W_B β`, so `Y θ = Y_B θ_b`
//! with `θ_b = (θ'_B + β θ'_D) = K θ`. A base parameter is exact when the
//! least-squares step adds nothing to it (only structurally zero columns
//! left over, as for every revolute chain shipped).
//!
//! Hand-written because nalgebra's `ColPivQR` pivots on the largest entry,
//! not the largest column norm, which does not reveal rank reliably.
//! The rank decision is scale-free: each column is measured against its own
//! norm (Gram–Schmidt on the columns scaled to unit norm, re-orthogonalised
//! so that an ill-conditioned basis does not leak into the residuals), so
//! a body whose columns are small beside the others (a light link, or a
//! direction a 5·10⁻⁵ rad misalignment makes identifiable, as in pybullet's
//! minitaur legs) is judged by its direction, not by its size; only columns
//! below [`ZERO_TOLERANCE`] of the largest norm are rounding of a
//! structural zero. The number of base parameters is the numerical rank of
//! the column-scaled `W` (singular values, same tolerance), which the tests
//! check.

use nalgebra::{DMatrix, DVector};

use crate::Model;
use crate::mimic;
use crate::params::ParamLayout;
use crate::regressor_recursive::regressor;
use crate::regrouping::{Regrouping, regrouping};

/// A column is dependent when what Gram–Schmidt leaves of it is at most
/// this fraction of its own norm.
pub const TOLERANCE: f64 = 1e-9;

/// A column whose norm is at most this fraction of the largest column norm
/// is zero (the rounding of a structurally zero column, about 10⁻¹⁶).
pub const ZERO_TOLERANCE: f64 = 1e-12;

/// Relative residuals this close count as a tie in the pivoting, which then
/// takes the larger column: among proportional columns (a body's inertias
/// about a joint axis nearly along x, say) the dominant parameter becomes
/// the base one, instead of one 10⁻⁷ of its size whose base parameter reads
/// `Iyy + 2.6·10⁷ Ixx` and whose fit amplifies rounding by that ratio.
const PIVOT_TIE: f64 = 1e-6;

/// The base parameters of a model in one layout.
#[derive(Clone, Debug)]
pub struct BaseParameters {
    /// The independent columns of `Y` (ascending): `Y_b = Y[:, independent]`.
    pub independent: Vec<usize>,
    /// Columns that never act on any joint (zero in `W`).
    pub zero: Vec<usize>,
    /// `K` (base × full): `θ_b = K θ`; `K[b][independent[b]] = 1`.
    pub regrouping: DMatrix<f64>,
    /// Each base parameter as a readable combination of full parameters.
    pub names: Vec<String>,
    /// Per base parameter: its coefficients come from the exact rules
    /// alone (`false`: the least-squares step regrouped a column into it).
    pub exact: Vec<bool>,
    /// States stacked.
    pub states: usize,
}

/// A deterministic, well-spread state for sample `k` (no RNG dependency).
fn sample_state(n: usize, k: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let value = |i: usize, kind: usize| {
        let x = (k * 7919 + i * 104_729 + kind * 1_299_709) as f64;
        (x * 0.618_033_988_749_895).fract() * 2.0 - 1.0
    };
    (
        (0..n).map(|i| 3.0 * value(i, 0)).collect(),
        (0..n).map(|i| 2.0 * value(i, 1)).collect(),
        (0..n).map(|i| 4.0 * value(i, 2)).collect(),
    )
}

/// The regressor in coordinates stacked over `states` samples.
pub fn stacked_regressor(model: &Model, layout: ParamLayout, states: usize) -> DMatrix<f64> {
    let (n, p) = (model.nq(), layout.count(model));
    let mut w = DMatrix::zeros(states * n, p);
    for k in 0..states {
        let (q, qd, qdd) = sample_state(n, k);
        let y = regressor(
            model,
            layout,
            &mimic::positions(model, &q),
            &mimic::rates(model, &qd),
            &mimic::rates(model, &qdd),
        );
        w.view_mut((k * n, 0), (n, p))
            .copy_from(&mimic::reduce_rows(model, &y));
    }
    w
}

/// The norm of every column of `w`.
fn column_norms(w: &DMatrix<f64>) -> Vec<f64> {
    (0..w.ncols()).map(|c| w.column(c).norm()).collect()
}

/// Independent columns among the nonzero `candidates` by Gram–Schmidt with
/// pivoting on the largest residual relative to the column's own norm,
/// ties (within [`PIVOT_TIE`]) going to the column of the larger norm;
/// returns them in pivot order.
fn pivoted_columns(w: &DMatrix<f64>, candidates: &[usize]) -> Vec<usize> {
    let norms = column_norms(w);
    let mut residual: Vec<DVector<f64>> =
        candidates.iter().map(|&c| w.column(c) / norms[c]).collect();
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut chosen = Vec::new();
    while chosen.len() < candidates.len().min(w.nrows()) {
        let open: Vec<(usize, f64)> = (0..candidates.len())
            .filter(|k| !chosen.contains(&candidates[*k]))
            .map(|k| (k, residual[k].norm()))
            .collect();
        let largest = open.iter().map(|x| x.1).fold(0.0, f64::max);
        let Some(&(best, norm)) = open
            .iter()
            .filter(|x| x.1 >= largest * (1.0 - PIVOT_TIE))
            .reduce(
                |a, b| match norms[candidates[b.0]] > norms[candidates[a.0]] {
                    true => b,
                    false => a,
                },
            )
        else {
            break;
        };
        if norm <= TOLERANCE {
            break;
        }
        let mut u = &residual[best] / norm;
        // Twice is enough (Giraud et al.): orthogonal to the basis to rounding.
        for b in &basis {
            let projection = b.dot(&u);
            u.axpy(-projection, b, 1.0);
        }
        u.normalize_mut();
        for r in &mut residual {
            let projection = u.dot(r);
            r.axpy(-projection, &u, 1.0);
        }
        basis.push(u);
        chosen.push(candidates[best]);
    }
    chosen
}

/// Base parameters of `model` in `layout` from `states` stacked samples
/// (at least enough rows for every column).
///
/// # Errors
/// A regressor column whose norm over the samples is not finite: the
/// model's lengths (or the states) are too large for f64, where neither
/// the rank nor the regrouping means anything.
pub fn base_parameters(
    model: &Model,
    layout: ParamLayout,
    states: usize,
) -> Result<BaseParameters, String> {
    let p = layout.count(model);
    let states = states.max(p.div_ceil(model.nq().max(1)) * 3);
    let w = stacked_regressor(model, layout, states);
    let norms = column_norms(&w);
    if let Some(c) = (0..p).find(|&c| !norms[c].is_finite()) {
        return Err(format!(
            "model '{}': the regressor column of {} is not finite at the sample states \
             (|q̇| ≤ 2, |q̈| ≤ 4): the model's lengths are too large for f64; expected a \
             robot's dimensions",
            crate::sanitize::comment(&model.name),
            crate::sanitize::comment(&layout.names(model)[c])
        ));
    }
    let scale = norms.iter().copied().fold(0.0f64, f64::max);
    let zero: Vec<usize> = (0..p)
        .filter(|&c| norms[c] <= ZERO_TOLERANCE * scale)
        .collect();
    let rules = regrouping(model, layout).unwrap_or_else(|| Regrouping {
        k: DMatrix::identity(p, p),
        eliminated: Vec::new(),
    });
    let kept: Vec<usize> = (0..p).filter(|c| !rules.eliminated.contains(c)).collect();
    let nonzero: Vec<usize> = kept.iter().copied().filter(|c| !zero.contains(c)).collect();
    let mut independent = pivoted_columns(&w, &nonzero);
    independent.sort_unstable();
    let (beta, exact) = least_squares_regrouping(&w, &independent, &kept)?;
    // θ_b = β (K_r θ): the rules first, then the numerical step.
    let mut regrouping = &beta * rules.k;
    regrouping.iter_mut().for_each(|x| {
        if x.abs() < 1e-12 {
            *x = 0.0
        }
    });
    let names = readable_names(&layout.names(model), &regrouping, &independent);
    Ok(BaseParameters {
        independent,
        zero,
        regrouping,
        names,
        exact,
        states,
    })
}

/// `β` (base × full, zero outside `kept`) with `W_B β = W_kept` by least
/// squares, each row set to its exact unit vector where the fit adds
/// nothing else; and per row whether it did so. The fit is made on the
/// columns scaled to unit norm, where `W_B` is well conditioned, by
/// Householder QR: backward stable, where nalgebra's SVD sometimes
/// reproduces its matrix to only 5·10⁻¹⁰ (nalgebra issue 1172), which put
/// coefficients of that size between bodies that never share a joint.
fn least_squares_regrouping(
    w: &DMatrix<f64>,
    independent: &[usize],
    kept: &[usize],
) -> Result<(DMatrix<f64>, Vec<bool>), String> {
    let mut beta = DMatrix::zeros(independent.len(), w.ncols());
    let mut exact = vec![true; independent.len()];
    if independent.is_empty() {
        // No column acts on any joint: nothing to fit.
        return Ok((beta, exact));
    }
    let norms = column_norms(w);
    let unit = |c: usize| if norms[c] > 0.0 { norms[c] } else { 1.0 };
    let scaled = |columns: &[usize]| {
        let mut m = w.select_columns(columns.iter());
        for (k, &c) in columns.iter().enumerate() {
            m.column_mut(k).unscale_mut(unit(c));
        }
        m
    };
    let basis = scaled(independent).qr();
    let mut fit = basis
        .r()
        .solve_upper_triangular(&(basis.q().transpose() * scaled(kept)))
        .ok_or("the independent columns are singular after pivoting (a rounding failure)")?;
    for (b, &own) in independent.iter().enumerate() {
        for (k, &c) in kept.iter().enumerate() {
            fit[(b, k)] *= unit(c) / unit(own);
        }
    }
    for (b, &own) in independent.iter().enumerate() {
        for (k, &c) in kept.iter().enumerate() {
            let x = fit[(b, k)];
            let expected = if c == own { 1.0 } else { 0.0 };
            if (x - expected).abs() > 1e-10 {
                exact[b] = false;
            }
            beta[(b, c)] = x;
        }
        if exact[b] {
            beta.row_mut(b).fill(0.0);
            beta[(b, own)] = 1.0;
        }
    }
    Ok((beta, exact))
}

/// `link2.Izz + 0.1870·link3.m − …` per base parameter.
fn readable_names(names: &[String], k: &DMatrix<f64>, independent: &[usize]) -> Vec<String> {
    independent
        .iter()
        .enumerate()
        .map(|(b, &own)| {
            let mut text = names[own].clone();
            for c in (0..k.ncols()).filter(|&c| c != own && k[(b, c)] != 0.0) {
                let x = k[(b, c)];
                let sign = if x < 0.0 { '−' } else { '+' };
                text += &format!(" {sign} {:.4}·{}", x.abs(), names[c]);
            }
            text
        })
        .collect()
}

impl BaseParameters {
    /// `θ_b = K θ`.
    pub fn theta(&self, theta: &DVector<f64>) -> DVector<f64> {
        &self.regrouping * theta
    }

    /// The base regressor `Y_b = Y[:, independent]`.
    pub fn regressor(&self, y: &DMatrix<f64>) -> DMatrix<f64> {
        y.select_columns(self.independent.iter())
    }
}

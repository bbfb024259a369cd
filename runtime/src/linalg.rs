//! Fixed-size linear algebra the controllers need, without allocation.

use crate::scalar::Float;

/// Solves `A x = b` for symmetric positive definite `A` by Cholesky;
/// `None` when `A` is not positive definite (or not finite).
pub fn cholesky_solve<S: Float, const N: usize>(a: &[[S; N]; N], b: &[S; N]) -> Option<[S; N]> {
    let mut l = [[S::zero(); N]; N];
    for i in 0..N {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            if i == j {
                if sum <= S::zero() || !sum.is_finite() {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [S::zero(); N];
    for i in 0..N {
        let mut sum = b[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [S::zero(); N];
    for i in (0..N).rev() {
        let mut sum = y[i];
        for k in i + 1..N {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

/// Whether a symmetric `A` is positive definite (Cholesky succeeds) and
/// symmetric to rounding.
pub fn is_symmetric_positive_definite<S: Float, const N: usize>(a: &[[S; N]; N]) -> bool {
    let tolerance = S::from_f64(1e-9);
    let symmetric = (0..N).all(|i| {
        (0..i).all(|j| (a[i][j] - a[j][i]).abs() <= tolerance * (a[i][j].abs() + a[j][i].abs()))
    });
    symmetric && cholesky_solve(a, &[S::zero(); N]).is_some()
}

/// The solution of a square `A x = b` by LU with partial pivoting, and the
/// pivot ratio `min |u_ii| / max |u_ii|` of the factorisation (a cheap,
/// scale-dependent indicator of `1/cond(A)`); `None` when a pivot is zero
/// or a value is not finite.
pub fn lu_solve<S: Float, const N: usize>(a: &[[S; N]; N], b: &[S; N]) -> Option<([S; N], S)> {
    let (mut lu, mut x) = (*a, *b);
    for k in 0..N {
        let pivot_row = (k..N).fold(k, |best, r| {
            if lu[r][k].abs() > lu[best][k].abs() {
                r
            } else {
                best
            }
        });
        lu.swap(k, pivot_row);
        x.swap(k, pivot_row);
        let pivot = lu[k][k];
        if pivot == S::zero() || !pivot.is_finite() {
            return None;
        }
        for r in k + 1..N {
            let factor = lu[r][k] / pivot;
            for c in k..N {
                let upper = lu[k][c];
                lu[r][c] -= factor * upper;
            }
            let upper = x[k];
            x[r] -= factor * upper;
        }
    }
    for k in (0..N).rev() {
        let mut sum = x[k];
        for c in k + 1..N {
            sum -= lu[k][c] * x[c];
        }
        x[k] = sum / lu[k][k];
    }
    let (mut smallest, mut largest) = (S::from_f64(f64::INFINITY), S::zero());
    for (k, row) in lu.iter().enumerate() {
        let u = row[k].abs();
        smallest = if u < smallest { u } else { smallest };
        largest = if u > largest { u } else { largest };
    }
    crate::all_finite(&x).then_some((x, smallest / largest))
}

/// `A x` for an `R × C` matrix.
pub fn mat_vec<S: Float, const R: usize, const C: usize>(a: &[[S; C]; R], x: &[S; C]) -> [S; R] {
    core::array::from_fn(|r| (0..C).fold(S::zero(), |acc, c| acc + a[r][c] * x[c]))
}

/// `Aᵀ x` for an `R × C` matrix.
pub fn mat_t_vec<S: Float, const R: usize, const C: usize>(a: &[[S; C]; R], x: &[S; R]) -> [S; C] {
    core::array::from_fn(|c| (0..R).fold(S::zero(), |acc, r| acc + a[r][c] * x[r]))
}

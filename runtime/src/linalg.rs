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

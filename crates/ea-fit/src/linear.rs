//! Linear least squares `min ‖A p − b‖²` by singular value decomposition, with the statistics of
//! the module docs (Eqs. 3–6): for a straight line `y = a + b x` the standard errors are the
//! textbook `se_b = σ/√Σ(x−x̄)²`, `se_a = σ √(1/m + x̄²/Σ(x−x̄)²)`.

use nalgebra::{DMatrix, DVector};

use crate::FitError;

/// The result of [`linear_least_squares`].
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFit {
    /// The solution `p` (minimum-norm when rank deficient).
    pub params: Vec<f64>,
    /// Sum of squared residuals.
    pub sse: f64,
    /// `√(S/m)`.
    pub rms: f64,
    /// Numerical rank of `A` (singular values above `1e-12 σ_max`).
    pub rank: usize,
    /// `σ²(AᵀA)⁻¹`; `None` when rank deficient or `m ≤ n`.
    pub covariance: Option<DMatrix<f64>>,
    /// Standard errors; `None` with the covariance.
    pub std_errors: Option<Vec<f64>>,
}

/// Solves `min ‖A p − b‖²` for the `m × n` matrix `a` (row-major rows) and `b`.
///
/// # Errors
/// No rows or columns, rows of different lengths, non-finite entries, `m < n`, or a rank below
/// `n` ([`FitError::RankDeficient`]: the data do not determine the parameters).
pub fn linear_least_squares(rows: &[Vec<f64>], b: &[f64]) -> Result<LinearFit, FitError> {
    let m = rows.len();
    let n = rows.first().map_or(0, Vec::len);
    if m == 0 || n == 0 {
        return Err(FitError::Problem(
            "an empty linear least-squares problem".into(),
        ));
    }
    if b.len() != m || rows.iter().any(|r| r.len() != n) {
        return Err(FitError::Problem(
            "the rows and the right-hand side do not have matching lengths".into(),
        ));
    }
    if m < n {
        return Err(FitError::Problem(format!(
            "{m} equations cannot determine {n} parameters"
        )));
    }
    if rows.iter().flatten().chain(b).any(|v| !v.is_finite()) {
        return Err(FitError::Problem(
            "the linear least-squares problem has a non-finite entry".into(),
        ));
    }
    let a = DMatrix::from_fn(m, n, |i, k| rows[i][k]);
    let bv = DVector::from_column_slice(b);
    let svd = crate::svd(a.clone(), true, true).ok_or_else(|| {
        FitError::Problem("the singular value decomposition did not converge".into())
    })?;
    let smax = svd.singular_values.max();
    let tol = 1e-12 * smax;
    let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
    if rank < n {
        return Err(FitError::RankDeficient { rank, params: n });
    }
    let p = svd
        .solve(&bv, tol)
        .map_err(|e| FitError::Problem(format!("linear solve failed: {e}")))?;
    let res = &a * &p - &bv;
    let sse = res.norm_squared();
    let (rank, covariance) = crate::covariance(&a, sse, 1e-12);
    let std_errors = covariance
        .as_ref()
        .map(|c| (0..n).map(|k| c[(k, k)].max(0.0).sqrt()).collect());
    Ok(LinearFit {
        params: p.iter().copied().collect(),
        sse,
        rms: (sse / m as f64).sqrt(),
        rank,
        covariance,
        std_errors,
    })
}

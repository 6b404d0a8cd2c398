//! Input validation shared by every routine: squareness, finiteness, symmetry.

use crate::{LinalgError, Result, first_non_finite};
use faer::MatRef;

/// Default relative tolerance for [`check_symmetric`] as used by [`crate::Cholesky::new`]:
/// `|a_ij − a_ji| ≤ SYMMETRY_TOL · max_kl |a_kl|`. Default: `1e-9`.
///
/// Covariances computed as `A Σ Aᵀ + Q` in floating point are symmetric only up to
/// rounding, about `n·ε·‖A‖²‖Σ‖`; `1e-9` admits that for any sensible size while
/// still catching a transposed or mistyped entry.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// Checks that `a` is square.
///
/// # Errors
/// [`LinalgError::NotSquare`] otherwise.
pub fn check_square(a: MatRef<'_, f64>) -> Result<usize> {
    if a.nrows() == a.ncols() {
        Ok(a.nrows())
    } else {
        Err(LinalgError::NotSquare { what: "matrix", rows: a.nrows(), cols: a.ncols() })
    }
}

/// Checks that every entry of `a` is finite.
///
/// # Errors
/// [`LinalgError::NonFinite`] naming the first offending entry.
pub fn check_finite(a: MatRef<'_, f64>) -> Result<()> {
    // scan down the columns (contiguous in faer's layout, one vectorised pass each);
    // report the first offending entry in row-major order
    let mut first: Option<(usize, usize)> = None;
    let mut scratch = Vec::new();
    for col in 0..a.ncols() {
        let c = a.col(col);
        let bad = match c.try_as_col_major() {
            Some(c) => first_non_finite(c.as_slice()),
            None => {
                scratch.clear();
                scratch.extend(c.iter().copied());
                first_non_finite(&scratch)
            }
        };
        if let Some(row) = bad.filter(|&row| first.is_none_or(|f| (row, col) < f)) {
            first = Some((row, col));
        }
    }
    match first {
        None => Ok(()),
        Some((row, col)) => Err(LinalgError::NonFinite { what: "matrix", row, col }),
    }
}

/// Why a result computed from `inputs` is not finite: the first input holding a NaN or
/// an infinity (named), or else an overflow of `result`. Called only on the error path,
/// so that good input pays for one check of the result and never for a scan of the inputs.
pub(crate) fn blame(result: &'static str, inputs: &[(&'static str, MatRef<'_, f64>)]) -> LinalgError {
    inputs
        .iter()
        .find_map(|&(what, m)| check_finite(m).err().map(|e| e.named(what)))
        .unwrap_or(LinalgError::Overflow { what: result })
}

/// Largest absolute entry, `max_ij |a_ij|` (0 for an empty matrix).
pub fn max_abs(a: MatRef<'_, f64>) -> f64 {
    let mut m = 0.0_f64;
    for col in 0..a.ncols() {
        for row in 0..a.nrows() {
            m = m.max(a[(row, col)].abs());
        }
    }
    m
}

/// Checks that `a` is square, finite and symmetric within a relative tolerance:
///
/// $$ |a_{ij} - a_{ji}| \le \mathrm{rel\_tol} \cdot \max_{kl} |a_{kl}| $$
///
/// # Errors
/// [`LinalgError::InvalidTolerance`] for a `rel_tol` that is negative or not finite (a
/// NaN would accept any matrix); [`LinalgError::NotSquare`], [`LinalgError::NonFinite`],
/// or [`LinalgError::NotSymmetric`] naming the worst pair.
pub fn check_symmetric(a: MatRef<'_, f64>, rel_tol: f64) -> Result<()> {
    if !(rel_tol.is_finite() && rel_tol >= 0.0) {
        return Err(LinalgError::InvalidTolerance { value: rel_tol });
    }
    let n = check_square(a)?;
    // One pass over the matrix in 32 x 32 tiles, so that both sides of each comparison
    // a[i, j] ~ a[j, i] are read along contiguous columns (a covariance of a few thousand
    // rows would otherwise miss the cache on every transposed read), gathering the
    // largest entry and the worst asymmetry together; a non-finite entry shows as a
    // non-finite maximum, and is then located exactly by `check_finite`.
    const TILE: usize = 32;
    let mut worst = (0, 0, 0.0_f64);
    let mut max = 0.0_f64;
    for jb in (0..n).step_by(TILE) {
        for ib in (jb..n).step_by(TILE) {
            for col in jb..(jb + TILE).min(n) {
                let lo = ib.max(col);
                for row in lo..(ib + TILE).min(n) {
                    let (p, q) = (a[(row, col)], a[(col, row)]);
                    max = max.max(p.abs()).max(q.abs());
                    let d = (p - q).abs();
                    if d > worst.2 {
                        worst = (row, col, d);
                    }
                    // NaN never compares: remember it through the maximum
                    if p.is_nan() || q.is_nan() {
                        max = f64::INFINITY;
                    }
                }
            }
        }
    }
    if !max.is_finite() {
        check_finite(a)?;
    }
    let tolerance = rel_tol * max;
    if worst.2 > tolerance {
        return Err(LinalgError::NotSymmetric {
            what: "matrix",
            row: worst.0,
            col: worst.1,
            asymmetry: worst.2,
            tolerance,
        });
    }
    Ok(())
}

/// Checks that a length matches what a routine needs.
///
/// # Errors
/// [`LinalgError::DimensionMismatch`] carrying `what`.
pub fn check_dim(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got { Ok(()) } else { Err(LinalgError::DimensionMismatch { what, expected, got }) }
}

//! Checks of what the models return, and the gathering of present components.

use crate::{KalmanError, Result};
use vesta_estimate::EstimateError;
use vesta_linalg::small::{SMat, SVec, symmetrize_in_place};
use vesta_linalg::{LinalgError, SYMMETRY_TOL};

/// Every entry of a vector finite, or `NonFinite` naming `what` and the entry.
pub(crate) fn check_vec(what: &'static str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(row) => Err(LinalgError::NonFinite { what, row, col: 0 }.into()),
    }
}

/// Every entry of a matrix finite, or `NonFinite` naming `what` and the entry.
pub(crate) fn check_mat<const R: usize, const C: usize>(what: &'static str, m: &SMat<R, C>) -> Result<()> {
    for (row, r) in m.iter().enumerate() {
        if let Some(col) = r.iter().position(|x| !x.is_finite()) {
            return Err(LinalgError::NonFinite { what, row, col }.into());
        }
    }
    Ok(())
}

/// A noise covariance returned by a model: finite, symmetric within
/// [`SYMMETRY_TOL`] of its largest entry (then made exactly so), with a non-negative
/// diagonal. (Positive semi-definiteness beyond the diagonal is not checked at every step;
/// an indefinite `Q` or `R` shows up as an innovation or sigma-point covariance that is
/// not positive definite.)
pub(crate) fn check_noise<const D: usize>(what: &'static str, mut m: SMat<D, D>) -> Result<SMat<D, D>> {
    // one pass without branches for the common case; the slow path below names the fault
    let (mut finite, mut scale) = (true, 0.0f64);
    for v in m.iter().flatten() {
        finite &= v.is_finite();
        scale = scale.max(v.abs());
    }
    let mut ok = finite;
    for i in 0..D {
        ok &= m[i][i] >= 0.0;
        for j in i + 1..D {
            ok &= (m[i][j] - m[j][i]).abs() <= SYMMETRY_TOL * scale;
        }
    }
    if ok {
        symmetrize_in_place(&mut m);
        return Ok(m);
    }
    check_mat(what, &m)?;
    let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    let tolerance = SYMMETRY_TOL * scale;
    for i in 0..D {
        if m[i][i] < 0.0 {
            return Err(KalmanError::Estimate(EstimateError::NegativeVariance {
                what,
                index: i,
                value: m[i][i],
            }));
        }
        for j in i + 1..D {
            let asymmetry = (m[i][j] - m[j][i]).abs();
            if asymmetry > tolerance {
                return Err(LinalgError::NotSymmetric { what, row: i, col: j, asymmetry, tolerance }.into());
            }
        }
    }
    symmetrize_in_place(&mut m);
    Ok(m)
}

/// The present components of a measurement, gathered to the front.
pub(crate) struct Gather<const M: usize> {
    /// `idx[0..k]`: the indices of the present components.
    pub(crate) idx: [usize; M],
    /// How many are present.
    pub(crate) k: usize,
}

impl<const M: usize> Gather<M> {
    /// The component at gathered position `a`; past `k` the last present one repeats
    /// (those rows are never read: the factorisations and solves stop at `k`).
    #[inline(always)]
    pub(crate) fn at(&self, a: usize) -> usize {
        if self.k == 0 { 0 } else { self.idx[a.min(self.k - 1)] }
    }

    /// The leading `k` entries of `v` gathered, zeros after.
    #[inline(always)]
    pub(crate) fn vec(&self, v: &SVec<M>) -> SVec<M> {
        std::array::from_fn(|a| if a < self.k { v[self.at(a)] } else { 0.0 })
    }

    /// The gathered block of a symmetric `M × M` matrix.
    #[inline(always)]
    pub(crate) fn block(&self, m: &SMat<M, M>) -> SMat<M, M> {
        std::array::from_fn(|a| std::array::from_fn(|b| m[self.at(a)][self.at(b)]))
    }

    /// The entries `a < k` of a gathered vector put back at their components, 0 elsewhere.
    #[inline(always)]
    pub(crate) fn scatter(&self, v: &SVec<M>) -> SVec<M> {
        let mut out = [0.0; M];
        for a in 0..self.k {
            out[self.idx[a]] = v[a];
        }
        out
    }
}

/// The indices of the present components.
pub(crate) fn gather<const M: usize>(present: &[bool; M]) -> Gather<M> {
    let mut idx = [0usize; M];
    let mut k = 0;
    for (i, &p) in present.iter().enumerate() {
        if p {
            idx[k] = i;
            k += 1;
        }
    }
    Gather { idx, k }
}

/// The iterated EKF's parameters: `1 ≤ max_iterations ≤ MAX_ITERATIONS`, a finite
/// non-negative tolerance.
pub(crate) fn check_iterations(max_iterations: usize, tolerance: f64) -> Result<()> {
    if !(1..=super::MAX_ITERATIONS).contains(&max_iterations) {
        return Err(KalmanError::InvalidParameter { what: "max_iterations", value: max_iterations as f64 });
    }
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(KalmanError::InvalidParameter { what: "tolerance", value: tolerance });
    }
    Ok(())
}

/// A partial measurement split into which components are present and their values (0
/// where absent); `Ok(None)` with none present, `NonFinite` for a NaN or an infinity.
pub(crate) fn split_partial<const M: usize>(y: &[Option<f64>; M]) -> Result<Option<([bool; M], SVec<M>)>> {
    let present: [bool; M] = std::array::from_fn(|i| y[i].is_some());
    let values: SVec<M> = std::array::from_fn(|i| y[i].unwrap_or(0.0));
    check_vec("measurement y", &values)?;
    Ok(present.contains(&true).then_some((present, values)))
}

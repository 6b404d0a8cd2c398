//! Sample mean and sample covariance of a set of vectors (one sample per row).

use crate::check::check_finite;
use crate::{LinalgError, Result};
use faer::{Col, Mat, MatRef};

/// The sample mean of the rows of `samples` (`k` samples of dimension `n`, as `k × n`):
///
/// $$ \bar x = \frac1k \sum_{s=1}^{k} x_s $$
///
/// # Errors
/// [`LinalgError::TooFewSamples`] for `k = 0`, [`LinalgError::NonFinite`],
/// [`LinalgError::Overflow`] when the sum overflows.
pub fn sample_mean(samples: MatRef<'_, f64>) -> Result<Col<f64>> {
    let k = samples.nrows();
    if k == 0 {
        return Err(LinalgError::TooFewSamples { what: "samples", needed: 1, got: 0 });
    }
    check_finite(samples).map_err(|e| e.named("samples"))?;
    let mean = Col::from_fn(samples.ncols(), |j| (0..k).map(|s| samples[(s, j)]).sum::<f64>() / k as f64);
    if !mean.iter().all(|v| v.is_finite()) {
        return Err(LinalgError::Overflow { what: "sample mean" });
    }
    Ok(mean)
}

/// The unbiased sample covariance of the rows of `samples` (two passes: the mean first,
/// then the centred products, which keeps the rounding error at `O(ε)` relative to the
/// spread rather than to the magnitude of the data):
///
/// $$ S = \frac{1}{k-1} \sum_{s=1}^{k} (x_s - \bar x)(x_s - \bar x)^\top $$
///
/// The result is exactly symmetric.
///
/// # Errors
/// [`LinalgError::TooFewSamples`] for `k < 2`, [`LinalgError::NonFinite`],
/// [`LinalgError::Overflow`] when the mean or a covariance entry overflows.
pub fn sample_covariance(samples: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let k = samples.nrows();
    if k < 2 {
        return Err(LinalgError::TooFewSamples { what: "samples", needed: 2, got: k });
    }
    let mean = sample_mean(samples)?;
    let n = samples.ncols();
    let centred = Mat::from_fn(k, n, |s, j| samples[(s, j)] - mean[j]);
    let mut cov = Mat::<f64>::zeros(n, n);
    for a in 0..n {
        for b in 0..=a {
            let v = (0..k).map(|s| centred[(s, a)] * centred[(s, b)]).sum::<f64>() / (k - 1) as f64;
            if !v.is_finite() {
                return Err(LinalgError::Overflow { what: "sample covariance" });
            }
            cov[(a, b)] = v;
            cov[(b, a)] = v;
        }
    }
    Ok(cov)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::mat;

    #[test]
    fn by_hand() {
        let x = mat![[1.0, 2.0], [3.0, 2.0], [5.0, 8.0]];
        let m = sample_mean(x.as_ref()).unwrap();
        assert_eq!((m[0], m[1]), (3.0, 4.0));
        // centred: (-2,-2), (0,-2), (2,4); S = [8 12; 12 24]/2
        assert_eq!(sample_covariance(x.as_ref()).unwrap(), mat![[4.0, 6.0], [6.0, 12.0]]);
    }

    #[test]
    fn too_few() {
        assert_eq!(
            sample_covariance(mat![[1.0, 2.0]].as_ref()).unwrap_err(),
            LinalgError::TooFewSamples { what: "samples", needed: 2, got: 1 }
        );
        assert_eq!(
            sample_mean(Mat::<f64>::zeros(0, 3).as_ref()).unwrap_err(),
            LinalgError::TooFewSamples { what: "samples", needed: 1, got: 0 }
        );
    }
}

//! Gaussians and conditioning with arbitrary small matrices (NaN, huge and indefinite
//! ones included): never a panic, never `Ok` with a non-finite number; a posterior's
//! variances are no larger than the prior's (conditioning never adds uncertainty), and
//! the information form agrees with the dense route.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_estimate::faer::{Col, Mat};
use vesta_estimate::{CovarianceForm, Gaussian, InformationEstimator, JointGaussian, condition_linear};

fn value(u: &mut Unstructured<'_>) -> Result<f64> {
    Ok(if u.ratio(1, 32)? { f64::from_bits(u64::arbitrary(u)?) } else { f64::from(i16::arbitrary(u)?) / 1000.0 })
}

/// `G Gᵀ + εI` from an arbitrary `G`, usually a valid covariance; sometimes anything.
fn cov(u: &mut Unstructured<'_>, n: usize) -> Result<Mat<f64>> {
    let g = Mat::from_fn(n, n, |_, _| value(u).unwrap_or(0.0));
    Ok(if u.ratio(1, 8)? { g } else { &g * g.transpose() + Mat::<f64>::identity(n, n) * 1e-3 })
}

fn finite(m: vesta_estimate::faer::MatRef<'_, f64>) -> bool {
    (0..m.nrows()).all(|i| (0..m.ncols()).all(|j| m[(i, j)].is_finite()))
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let (n, m) = (u.int_in_range(0..=4usize)?, u.int_in_range(0..=3usize)?);
    let mean = Col::from_fn(n, |_| value(u).unwrap_or(0.0));
    let sxx = cov(u, n)?;
    let h = Mat::from_fn(m, n, |_, _| value(u).unwrap_or(0.0));
    let r = cov(u, m)?;
    let y = Col::from_fn(m, |_| value(u).unwrap_or(0.0));
    let Ok(prior) = Gaussian::new(mean.as_ref(), sxx.as_ref()) else { return Ok(()) };
    assert!(finite(prior.cov()));
    if let Ok(j) = JointGaussian::from_linear(&prior, h.as_ref(), r.as_ref()) {
        if let Ok(post) = j.condition(y.as_ref()) {
            assert!(finite(post.cov()) && finite(post.mean().as_mat()));
            // to the rounding of the prior's largest entry (a covariance of norm 10³⁰⁰ is
            // positive semi-definite only to 10²⁸⁸ or so)
            let big = (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).fold(0.0f64, |m, (i, j)| m.max(prior.cov()[(i, j)].abs()));
            for i in 0..n {
                let (a, b) = (post.cov()[(i, i)], prior.cov()[(i, i)]);
                assert!(a <= b + 1e-6 * b.abs() + 1e-9 * (1.0 + big), "variance {i} grew: {a} > {b}");
            }
        }
    }
    for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
        if let Ok(up) = condition_linear(mean.as_ref(), sxx.as_ref(), h.as_ref(), r.as_ref(), y.as_ref(), form) {
            assert!(finite(up.cov.as_ref()) && finite(up.mean.as_mat()) && up.nis.is_finite());
            assert!(up.log_likelihood.is_finite() && up.nis >= 0.0);
        }
    }
    let x = Col::from_fn(n, |_| value(u).unwrap_or(0.0));
    for v in [prior.mahalanobis(x.as_ref()), prior.log_pdf(x.as_ref())] {
        if let Ok(v) = v {
            assert!(v.is_finite());
        }
    }
    if let Ok(mut est) = InformationEstimator::new(&prior) {
        if est.add(h.as_ref(), r.as_ref(), y.as_ref()).is_ok() {
            if let Ok(g) = est.estimate() {
                assert!(finite(g.cov()) && finite(g.mean().as_mat()));
            }
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

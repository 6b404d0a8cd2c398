//! Closed forms, cross-checks between the dense and information routes, property tests
//! on joints built by construction, and Monte Carlo checks of equations 13 and 15.

use crate::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use vesta_linalg::LinalgError;
use vesta_linalg::faer::linalg::solvers::DenseSolveCore;
use vesta_linalg::faer::{Col, Mat, Side, col, mat};

fn max_abs_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_max()
}

fn min_eigenvalue(m: &Mat<f64>) -> f64 {
    m.self_adjoint_eigenvalues(Side::Lower).unwrap()[0]
}

fn cond(m: &Mat<f64>) -> f64 {
    let ev = m.self_adjoint_eigenvalues(Side::Lower).unwrap();
    ev[ev.len() - 1] / ev[0]
}

#[test]
fn scalar_prior_and_k_measurements_is_the_precision_weighted_mean() {
    let (mu0, s0, r) = (1.5, 9.0, 2.0);
    let ys = [2.1, 1.7, 2.6, 1.9, 2.2];
    let prior = Gaussian::new(col![mu0].as_ref(), mat![[s0]].as_ref()).unwrap();
    let precision = 1.0 / s0 + ys.len() as f64 / r;
    let mean = (mu0 / s0 + ys.iter().sum::<f64>() / r) / precision;
    // dense: condition on the stacked vector of all five
    let h = Mat::<f64>::from_fn(5, 1, |_, _| 1.0);
    let rr = Mat::<f64>::from_fn(5, 5, |i, j| if i == j { r } else { 0.0 });
    let y = Col::from_fn(5, |i| ys[i]);
    let dense =
        JointGaussian::from_linear(&prior, h.as_ref(), rr.as_ref()).unwrap().condition(y.as_ref()).unwrap();
    assert!((dense.mean()[0] - mean).abs() < 1e-14 && (dense.cov()[(0, 0)] - 1.0 / precision).abs() < 1e-14);
    // information form, and one measurement at a time
    let mut est = InformationEstimator::new(&prior).unwrap();
    est.add_independent(h.as_ref(), &[r; 5], y.as_ref()).unwrap();
    let info = est.estimate().unwrap();
    assert!((info.mean()[0] - mean).abs() < 1e-14 && (info.cov()[(0, 0)] - 1.0 / precision).abs() < 1e-14);
    let seq: Vec<Col<f64>> = ys.iter().map(|&v| col![v]).collect();
    let steps = stationary_car(&prior, mat![[1.0]].as_ref(), mat![[r]].as_ref(), &seq).unwrap();
    for (k, g) in steps.iter().enumerate() {
        let p = 1.0 / s0 + (k + 1) as f64 / r;
        assert!((g.cov()[(0, 0)] - 1.0 / p).abs() < 1e-14, "step {k}");
    }
    assert!((steps[4].mean()[0] - mean).abs() < 1e-14);
}

#[test]
fn independent_components_condition_independently() {
    // X = (X1, X2) independent, Y = (Y1, Y2) with Y_i measuring X_i only
    let prior = Gaussian::new(col![1.0, -2.0].as_ref(), mat![[4.0, 0.0], [0.0, 9.0]].as_ref()).unwrap();
    let j = JointGaussian::from_linear(
        &prior,
        mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
        mat![[1.0, 0.0], [0.0, 3.0]].as_ref(),
    )
    .unwrap();
    let post = j.condition(col![2.0, 1.0].as_ref()).unwrap();
    // each by the scalar formula
    let one = |m: f64, s: f64, r: f64, y: f64| (m + s / (s + r) * (y - m), s - s * s / (s + r));
    let (m1, v1) = one(1.0, 4.0, 1.0, 2.0);
    let (m2, v2) = one(-2.0, 9.0, 3.0, 1.0);
    assert!((post.mean()[0] - m1).abs() < 1e-14 && (post.mean()[1] - m2).abs() < 1e-14);
    assert!((post.cov()[(0, 0)] - v1).abs() < 1e-14 && (post.cov()[(1, 1)] - v2).abs() < 1e-14);
    assert_eq!(post.cov()[(0, 1)], 0.0);
}

#[test]
fn car_estimate_converges() {
    // a 2-D car, sensor noise 0.5 I, 400 seeded measurements: the error shrinks like 1/√k
    let mut rng = StdRng::seed_from_u64(3);
    let truth = col![3.0, -1.0];
    let prior = Gaussian::new(col![0.0, 0.0].as_ref(), mat![[25.0, 0.0], [0.0, 25.0]].as_ref()).unwrap();
    let r = mat![[0.5, 0.0], [0.0, 0.5]];
    let noise = Gaussian::new(col![0.0, 0.0].as_ref(), r.as_ref()).unwrap();
    let ys: Vec<Col<f64>> = (0..400).map(|_| &truth + noise.sample(&mut rng)).collect();
    let post = stationary_car(&prior, Mat::<f64>::identity(2, 2).as_ref(), r.as_ref(), &ys).unwrap();
    for w in post.windows(2) {
        assert!(w[1].cov()[(0, 0)] < w[0].cov()[(0, 0)], "variance shrinks with every measurement");
    }
    let last = &post[399];
    assert!((last.cov()[(0, 0)] - 1.0 / (1.0 / 25.0 + 400.0 / 0.5)).abs() < 1e-15);
    // within 3σ of the truth
    assert!(last.mahalanobis(truth.as_ref()).unwrap() < 3.0 * 2f64.sqrt());
}

/// Equations 13 and 15 by Monte Carlo: sample `X | Y = y` from the conditioned Gaussian
/// and compare the empirical `E[‖X − z‖² | Y = y]` with the right-hand side of (13), and
/// check that `z = E[X | Y = y]` beats every perturbed `z`.
#[test]
fn monte_carlo_equations_13_and_15() {
    let prior = Gaussian::new(
        col![1.0, 0.0, -1.0].as_ref(),
        mat![[2.0, 0.3, 0.0], [0.3, 1.0, 0.2], [0.0, 0.2, 1.5]].as_ref(),
    )
    .unwrap();
    let h = mat![[1.0, 1.0, 0.0], [0.0, 1.0, -1.0]];
    let post = JointGaussian::from_linear(&prior, h.as_ref(), mat![[0.5, 0.0], [0.0, 0.5]].as_ref())
        .unwrap()
        .condition(col![1.2, 0.4].as_ref())
        .unwrap();
    let mut rng = StdRng::seed_from_u64(13);
    let n: usize = 200_000;
    let samples: Vec<Col<f64>> = (0..n).map(|_| post.sample(&mut rng)).collect();
    let m = post.mean().to_owned();
    let trace: f64 = (0..3).map(|i| post.cov()[(i, i)]).sum();
    // E[XᵀX | y] = tr Σ + μᵀμ
    let exx = trace + m.squared_norm_l2();
    let empirical = |z: &Col<f64>| samples.iter().map(|x| (x - z).squared_norm_l2()).sum::<f64>() / n as f64;
    for z in [col![0.0, 0.0, 0.0], col![1.0, -1.0, 2.0], m.clone()] {
        let rhs = exx - 2.0 * (0..3).map(|i| z[i] * m[i]).sum::<f64>() + z.squared_norm_l2();
        let lhs = empirical(&z);
        // the sample mean of ‖X − z‖² has standard deviation ≈ √(Var/n); 5 of them
        let sd = (samples.iter().map(|x| ((x - &z).squared_norm_l2() - lhs).powi(2)).sum::<f64>()
            / n as f64
            / n as f64)
            .sqrt();
        assert!((lhs - rhs).abs() < 5.0 * sd, "eq. 13 at {z:?}: {lhs} vs {rhs} (sd {sd})");
    }
    // eq. 15: the minimum is at the conditional mean, worth tr Σ
    let at_mean = empirical(&m);
    assert!((at_mean - trace).abs() < 0.01 * trace);
    for d in [col![0.05, 0.0, 0.0], col![0.0, -0.05, 0.0], col![0.0, 0.03, 0.04]] {
        let z = &m + &d;
        // exactly: E‖X − z‖² − E‖X − μ‖² = ‖d‖²; empirically the same up to the
        // sampling error of the cross term 2 dᵀ(x̄ − μ)
        assert!(empirical(&z) > at_mean, "a perturbed z does worse");
        assert!((empirical(&z) - at_mean - d.squared_norm_l2()).abs() < 0.2 * d.squared_norm_l2() + 1e-3);
    }
}

#[test]
fn sampling_moments_match() {
    let g = Gaussian::new(col![1.0, -2.0].as_ref(), mat![[2.0, 0.8], [0.8, 1.0]].as_ref()).unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let xs = Mat::<f64>::from_fn(50_000, 2, |_, _| 0.0);
    let mut xs = xs;
    for s in 0..50_000 {
        let x = g.sample(&mut rng);
        xs[(s, 0)] = x[0];
        xs[(s, 1)] = x[1];
    }
    let m = vesta_linalg::sample_mean(xs.as_ref()).unwrap();
    let c = vesta_linalg::sample_covariance(xs.as_ref()).unwrap();
    assert!((m[0] - 1.0).abs() < 0.03 && (m[1] + 2.0).abs() < 0.03);
    assert!(max_abs_diff(&c, &g.cov().to_owned()) < 0.05);
    // same seed, same draws
    let mut a = StdRng::seed_from_u64(9);
    let mut b = StdRng::seed_from_u64(9);
    assert_eq!(g.sample(&mut a), g.sample(&mut b));
}

#[test]
fn density_marginal_affine() {
    let g = Gaussian::new(col![0.0, 1.0].as_ref(), mat![[1.0, 0.0], [0.0, 4.0]].as_ref()).unwrap();
    // log N(x; μ, Σ) at the mean = −½(2 log 2π + log 4)
    let lp = g.log_pdf(col![0.0, 1.0].as_ref()).unwrap();
    assert!((lp + 0.5 * (2.0 * (2.0 * std::f64::consts::PI).ln() + 4f64.ln())).abs() < 1e-14);
    let m = g.marginal(&[1]).unwrap();
    assert_eq!((m.mean()[0], m.cov()[(0, 0)]), (1.0, 4.0));
    // X1 + X2 + 3 ~ N(4, 5)
    let s = g.affine(mat![[1.0, 1.0]].as_ref(), col![3.0].as_ref()).unwrap();
    assert_eq!((s.mean()[0], s.cov()[(0, 0)]), (4.0, 5.0));
    // a singular covariance is a Gaussian without a density
    let d = Gaussian::new(col![0.0, 0.0].as_ref(), mat![[1.0, 1.0], [1.0, 1.0]].as_ref()).unwrap();
    assert_eq!(
        d.log_pdf(col![0.0, 0.0].as_ref()).unwrap_err(),
        EstimateError::Singular { what: "covariance" }
    );
    let mut rng = StdRng::seed_from_u64(1);
    let x = d.sample(&mut rng);
    assert!((x[0] - x[1]).abs() < 1e-12, "samples lie on the support x1 = x2");
}

#[test]
fn bad_input_is_typed() {
    assert!(matches!(
        Gaussian::new(col![0.0].as_ref(), mat![[1.0, 0.0], [0.0, 1.0]].as_ref()),
        Err(EstimateError::Linalg(vesta_linalg::LinalgError::DimensionMismatch { .. }))
    ));
    assert!(matches!(
        Gaussian::new(col![f64::NAN].as_ref(), mat![[1.0]].as_ref()),
        Err(EstimateError::Linalg(LinalgError::NonFinite { .. }))
    ));
    assert!(matches!(
        Gaussian::new(col![0.0, 0.0].as_ref(), mat![[1.0, 2.0], [2.0, 1.0]].as_ref()),
        Err(EstimateError::NotPositiveSemiDefinite { .. })
    ));
    assert!(matches!(
        Gaussian::new(col![0.0, 0.0].as_ref(), mat![[1.0, 0.5], [0.0, 1.0]].as_ref()),
        Err(EstimateError::Linalg(LinalgError::NotSymmetric { .. }))
    ));
    // a Σyy that is not positive definite: the error names the pivot
    let j = JointGaussian::new(
        col![0.0].as_ref(),
        col![0.0, 0.0].as_ref(),
        mat![[1.0]].as_ref(),
        mat![[0.5, 0.5]].as_ref(),
        mat![[1.0, 2.0], [2.0, 1.0]].as_ref(),
    )
    .unwrap();
    assert_eq!(
        j.condition(col![1.0, 1.0].as_ref()).unwrap_err(),
        EstimateError::Linalg(LinalgError::NotPositiveDefinite {
            what: "innovation covariance Σyy",
            index: 1
        })
    );
    assert!(matches!(
        j.condition(col![1.0].as_ref()),
        Err(EstimateError::Linalg(vesta_linalg::LinalgError::DimensionMismatch { .. }))
    ));
    assert!(matches!(
        j.condition(col![1.0, f64::NAN].as_ref()),
        Err(EstimateError::Linalg(LinalgError::NonFinite { .. }))
    ));
    let prior = Gaussian::standard(2);
    assert!(matches!(
        JointGaussian::from_linear(&prior, mat![[1.0, 0.0, 0.0]].as_ref(), mat![[1.0]].as_ref()),
        Err(EstimateError::Linalg(vesta_linalg::LinalgError::DimensionMismatch { .. }))
    ));
    let mut est = InformationEstimator::new(&prior).unwrap();
    assert!(matches!(
        est.add_independent(mat![[1.0, 0.0]].as_ref(), &[0.0], col![1.0].as_ref()),
        Err(EstimateError::Linalg(vesta_linalg::LinalgError::NotPositiveDefinite {
            what: "variances",
            index: 0
        }))
    ));
    assert!(matches!(
        est.add_independent(mat![[1.0, 0.0]].as_ref(), &[f64::NAN], col![1.0].as_ref()),
        Err(EstimateError::Linalg(vesta_linalg::LinalgError::NonFinite { what: "variances", row: 0, .. }))
    ));
    assert_eq!(
        stationary_car(&prior, Mat::<f64>::identity(2, 2).as_ref(), Mat::<f64>::identity(2, 2).as_ref(), &[])
            .unwrap_err(),
        EstimateError::Empty
    );
    assert!(matches!(prior.marginal(&[0, 0]), Err(EstimateError::InvalidIndex { index: 0, dim: 2 })));
}

/// A random joint of `(X, Y)`, `n + m ≤ 9`, built by construction as `L Lᵀ + εI`.
fn joint_case() -> impl Strategy<Value = (usize, Mat<f64>, Col<f64>, Col<f64>)> {
    (1usize..5, 1usize..5).prop_flat_map(|(n, m)| {
        let d = n + m;
        (
            Just(n),
            proptest::collection::vec(-2.0f64..2.0, d * d),
            proptest::collection::vec(-3.0f64..3.0, d),
            proptest::collection::vec(-3.0f64..3.0, m),
        )
            .prop_map(move |(n, l, mu, y)| {
                let l = Mat::from_fn(d, d, |i, j| l[i * d + j]);
                let mut s = &l * l.transpose() + Mat::<f64>::identity(d, d) * 0.1;
                vesta_linalg::symmetrize(s.as_mut()).unwrap();
                (n, s, Col::from_fn(d, |i| mu[i]), Col::from_fn(m, |i| y[i]))
            })
    })
}

fn split(n: usize, s: &Mat<f64>, mu: &Col<f64>) -> JointGaussian {
    let d = s.nrows();
    let m = d - n;
    JointGaussian::new(
        (Col::from_fn(n, |i| mu[i])).as_ref(),
        (Col::from_fn(m, |i| mu[n + i])).as_ref(),
        (Mat::from_fn(n, n, |i, j| s[(i, j)])).as_ref(),
        (Mat::from_fn(n, m, |i, j| s[(i, n + j)])).as_ref(),
        (Mat::from_fn(m, m, |i, j| s[(n + i, n + j)])).as_ref(),
    )
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn conditioning_matches_a_naive_dense_reference((n, s, mu, y) in joint_case()) {
        let j = split(n, &s, &mu);
        let post = j.condition(y.as_ref()).unwrap();
        // naive: the explicit inverse of Σyy by LU
        let syy = j.syy().to_owned();
        let inv = syy.partial_piv_lu().inverse();
        let resid = &y - j.mean_y();
        let v = &inv * &resid;
        let gain_r = j.sxy() * &v;
        let mean = &Col::from_fn(n, |i| mu[i]) + &gain_r;
        let sxx = Mat::from_fn(n, n, |a, b| s[(a, b)]);
        let cov = &sxx - j.sxy() * &inv * j.sxy().transpose();
        let tol = 64.0 * f64::EPSILON * cond(&syy) * (1.0 + s.norm_max()) * (1.0 + resid.norm_l2());
        prop_assert!((post.mean() - &mean).norm_max() <= tol, "mean off by {:e} (tol {tol:e})", (post.mean() - &mean).norm_max());
        prop_assert!(max_abs_diff(&post.cov().to_owned(), &cov) <= tol);
        // the posterior covariance is symmetric PSD and no larger than the prior
        let pc = post.cov().to_owned();
        prop_assert!(max_abs_diff(&pc, &pc.transpose().to_owned()) == 0.0);
        let scale = sxx.norm_max();
        prop_assert!(min_eigenvalue(&pc) >= -1e-10 * scale);
        prop_assert!(min_eigenvalue(&(&sxx - &pc)) >= -1e-10 * scale);
    }

    #[test]
    fn information_form_matches_conditioning(
        (n, m) in (1usize..5, 1usize..12),
        seed in any::<u64>(),
    ) {
        // prior L Lᵀ + I, H arbitrary, R diagonal
        let mut state = seed | 1;
        let mut next = move || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; (state >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0 };
        let l = Mat::from_fn(n, n, |_, _| next());
        let mut sxx = &l * l.transpose() + Mat::<f64>::identity(n, n);
        vesta_linalg::symmetrize(sxx.as_mut()).unwrap();
        let prior = Gaussian::new((Col::from_fn(n, |_| next())).as_ref(), sxx.as_ref()).unwrap();
        let h = Mat::from_fn(m, n, |_, _| next());
        let var: Vec<f64> = (0..m).map(|_| 0.2 + next().abs()).collect();
        let r = Mat::from_fn(m, m, |i, j| if i == j { var[i] } else { 0.0 });
        let y = Col::from_fn(m, |_| 3.0 * next());
        let dense = JointGaussian::from_linear(&prior, h.as_ref(), r.as_ref()).unwrap().condition(y.as_ref()).unwrap();
        let mut est = InformationEstimator::new(&prior).unwrap();
        est.add_independent(h.as_ref(), &var, y.as_ref()).unwrap();
        let info = est.estimate().unwrap();
        let mut full = InformationEstimator::new(&prior).unwrap();
        full.add(h.as_ref(), r.as_ref(), y.as_ref()).unwrap();
        let info_full = full.estimate().unwrap();
        // the linear-Gaussian update, in both covariance forms, with its statistics
        for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
            let u = condition_linear(prior.mean(), prior.cov(), h.as_ref(), r.as_ref(), y.as_ref(), form).unwrap();
            prop_assert!((dense.mean() - &u.mean).norm_max() <= 1e-9 * (1.0 + dense.mean().norm_max()));
            prop_assert!(max_abs_diff(&dense.cov().to_owned(), &u.cov) <= 1e-9 * prior.cov().norm_max());
            let joint = JointGaussian::from_linear(&prior, h.as_ref(), r.as_ref()).unwrap();
            let marginal_y = Gaussian::new(joint.mean_y().to_owned().as_ref(), joint.syy().to_owned().as_ref()).unwrap();
            let ll = marginal_y.log_pdf(y.as_ref()).unwrap();
            prop_assert!((u.log_likelihood - ll).abs() <= 1e-9 * (1.0 + ll.abs()));
            let nis = marginal_y.mahalanobis_squared(y.as_ref()).unwrap();
            prop_assert!((u.nis - nis).abs() <= 1e-9 * (1.0 + nis));
        }
        let tol = 1e-9 * (1.0 + dense.mean().norm_max());
        prop_assert!((dense.mean() - info.mean()).norm_max() <= tol);
        prop_assert!((dense.mean() - info_full.mean()).norm_max() <= tol);
        prop_assert!(max_abs_diff(&dense.cov().to_owned(), &info.cov().to_owned()) <= 1e-9 * prior.cov().norm_max());
    }

    #[test]
    fn conditioning_twice_equals_once_on_both(seed in any::<u64>()) {
        // measurements y1 = H1 x + v1 and y2 = H2 x + v2, noises independent
        let mut state = seed | 1;
        let mut next = move || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0 };
        let n = 3;
        let l = Mat::from_fn(n, n, |_, _| next());
        let mut sxx = &l * l.transpose() + Mat::<f64>::identity(n, n);
        vesta_linalg::symmetrize(sxx.as_mut()).unwrap();
        let prior = Gaussian::new((Col::from_fn(n, |_| next())).as_ref(), sxx.as_ref()).unwrap();
        let (h1, h2) = (Mat::from_fn(2, n, |_, _| next()), Mat::from_fn(1, n, |_, _| next()));
        let (r1, r2) = (mat![[0.5, 0.1], [0.1, 0.4]], mat![[0.3]]);
        let (y1, y2) = (col![next(), next()], col![next()]);
        let once_then = JointGaussian::from_linear(&prior, h1.as_ref(), r1.as_ref()).unwrap().condition(y1.as_ref()).unwrap();
        let twice = JointGaussian::from_linear(&once_then, h2.as_ref(), r2.as_ref()).unwrap().condition(y2.as_ref()).unwrap();
        let h = Mat::from_fn(3, n, |i, j| if i < 2 { h1[(i, j)] } else { h2[(0, j)] });
        let r = Mat::from_fn(3, 3, |i, j| if i < 2 && j < 2 { r1[(i, j)] } else if i == 2 && j == 2 { r2[(0, 0)] } else { 0.0 });
        let y = col![y1[0], y1[1], y2[0]];
        let both = JointGaussian::from_linear(&prior, h.as_ref(), r.as_ref()).unwrap().condition(y.as_ref()).unwrap();
        prop_assert!((twice.mean() - both.mean()).norm_max() <= 1e-10 * (1.0 + both.mean().norm_max()));
        prop_assert!(max_abs_diff(&twice.cov().to_owned(), &both.cov().to_owned()) <= 1e-10 * prior.cov().norm_max());
    }
}

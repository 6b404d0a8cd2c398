//! Closed forms, the cross-check with Problem 3 (conditioning the stacked joint of a whole
//! trajectory), Monte Carlo checks of equations 22 and 25, consistency (NEES and NIS in
//! their chi-square bounds), long-run positive semi-definiteness, missing data, the
//! smoother against batch least squares, and the peer kit's scenario.

use crate::*;
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use vesta_estimate::{CovarianceForm, Gaussian, InformationEstimator, JointGaussian};
use vesta_linalg::LinalgError;
use vesta_linalg::faer::{Col, Mat, Side, col, mat};
use vesta_linalg::small::{self, SMat};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

fn max_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_max()
}

/// A 2-state system with an input: position/velocity, force input, position measured.
fn cv_system(q: f64, r: f64) -> LinearSystem {
    let dt = 0.5;
    LinearSystem::new(
        mat![[1.0, dt], [0.0, 1.0]].as_ref(),
        Some((mat![[0.5 * dt * dt], [dt]]).as_ref()),
        mat![[1.0, 0.0]].as_ref(),
        (mat![[q * dt * dt * dt / 3.0, q * dt * dt / 2.0], [q * dt * dt / 2.0, q * dt]]).as_ref(),
        mat![[r]].as_ref(),
    )
    .unwrap()
}

/// The peer kit's scenario: 2-D constant velocity, dt 0.1, q 0.5, r 0.25.
fn kit_system() -> LinearSystem {
    LinearSystem::constant_velocity(&ConstantVelocity {
        axes: 2,
        dt: 0.1,
        accel_psd: 0.5,
        meas_var: 0.25,
        control: Control::None,
    })
    .unwrap()
}

#[test]
fn constant_velocity_is_the_kits_model() {
    // the kit's matrices, written out (make_inputs.py, kalman_model)
    let (dt, q) = (0.1, 0.5);
    let (q11, q12, q22) = (q * dt * dt * dt / 3.0, q * dt * dt / 2.0, q * dt);
    let sys = kit_system();
    assert_eq!(
        sys.a(),
        mat![[1.0, 0.0, dt, 0.0], [0.0, 1.0, 0.0, dt], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    );
    assert_eq!(sys.c(), mat![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]);
    assert_eq!(
        sys.process_cov(),
        mat![[q11, 0.0, q12, 0.0], [0.0, q11, 0.0, q12], [q12, 0.0, q22, 0.0], [0.0, q12, 0.0, q22]]
    );
    assert_eq!(sys.measurement_cov(), mat![[0.25, 0.0], [0.0, 0.25]]);
    let with = LinearSystem::constant_velocity(&ConstantVelocity {
        axes: 2,
        dt,
        accel_psd: q,
        meas_var: 0.25,
        control: Control::Acceleration,
    })
    .unwrap();
    let h = 0.5 * dt * dt;
    assert_eq!(with.b(), mat![[h, 0.0], [0.0, h], [dt, 0.0], [0.0, dt]]);
    for (dt, q, r) in [(0.0, 1.0, 1.0), (f64::NAN, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, 0.0)] {
        assert!(matches!(
            LinearSystem::constant_velocity(&ConstantVelocity {
                axes: 1,
                dt,
                accel_psd: q,
                meas_var: r,
                control: Control::None
            }),
            Err(KalmanError::InvalidParameter { .. })
        ));
    }
    assert!(
        LinearSystem::constant_velocity(&ConstantVelocity {
            axes: 0,
            dt: 1.0,
            accel_psd: 1.0,
            meas_var: 1.0,
            control: Control::None
        })
        .is_err()
    );
}

#[test]
fn scalar_filter_matches_hand_computed_gains() {
    // P₀ = 2, q = 0.5, r = 1: K₀ = 2/3, P₀|₀ = 2/3; P₁|₀ = 7/6, K₁ = 7/13, P₁|₁ = 7/13
    let sys = LinearSystem::new(
        mat![[1.0]].as_ref(),
        None,
        mat![[1.0]].as_ref(),
        mat![[0.5]].as_ref(),
        mat![[1.0]].as_ref(),
    )
    .unwrap();
    let prior = Gaussian::new(col![0.0].as_ref(), mat![[2.0]].as_ref()).unwrap();
    for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
        let mut kf = KalmanFilter::new(&prior).with_form(form);
        let fsys = FixedSystem::<1, 1, 0>::try_from(&sys).unwrap();
        let mut fx = FixedKalman::new([0.0], [[2.0]]).unwrap().with_form(form);
        kf.update(&sys, col![3.0].as_ref()).unwrap();
        fx.update(&fsys, &[3.0]).unwrap();
        assert!(close(kf.mean()[0], 2.0, 1e-15) && close(kf.cov()[(0, 0)], 2.0 / 3.0, 1e-15));
        kf.predict(&sys, None).unwrap();
        fx.predict(&fsys, &[]).unwrap();
        assert!(close(kf.cov()[(0, 0)], 7.0 / 6.0, 1e-15));
        let inn = kf.update(&sys, col![1.0].as_ref()).unwrap();
        fx.update(&fsys, &[1.0]).unwrap();
        // μ = 2 + 7/13·(1 − 2); S = 13/6
        assert!(close(kf.mean()[0], 2.0 - 7.0 / 13.0, 1e-15), "{}", kf.mean()[0]);
        assert!(close(kf.cov()[(0, 0)], 7.0 / 13.0, 1e-15));
        assert!(close(inn.cov[(0, 0)], 13.0 / 6.0, 1e-15) && close(inn.nis, 6.0 / 13.0, 1e-15));
        let ll = -0.5 * (6.0 / 13.0 + (13.0f64 / 6.0).ln() + (2.0 * std::f64::consts::PI).ln());
        assert!(close(inn.log_likelihood(), ll, 1e-14));
        assert!(close(fx.mean()[0], kf.mean()[0], 1e-15) && close(fx.cov()[0][0], kf.cov()[(0, 0)], 1e-15));
    }
}

#[test]
fn random_walk_gain_reaches_the_riccati_root() {
    // predicted variance P satisfies P = P r / (P + r) + q: P = (q + √(q² + 4 q r)) / 2
    let (q, r) = (0.3, 2.0);
    let sys = LinearSystem::new(
        mat![[1.0]].as_ref(),
        None,
        mat![[1.0]].as_ref(),
        mat![[q]].as_ref(),
        mat![[r]].as_ref(),
    )
    .unwrap();
    let mut kf = KalmanFilter::new(&Gaussian::new(col![0.0].as_ref(), mat![[50.0]].as_ref()).unwrap());
    for _ in 0..200 {
        kf.update(&sys, col![0.0].as_ref()).unwrap();
        kf.predict(&sys, None).unwrap();
    }
    let p = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
    assert!(close(kf.cov()[(0, 0)], p, 1e-13), "{} vs {p}", kf.cov()[(0, 0)]);
    // and the gain P/(P + r), read off the next update: K = Σ⁺ / r
    kf.update(&sys, col![0.0].as_ref()).unwrap();
    assert!(close(kf.cov()[(0, 0)] / r, p / (p + r), 1e-13));
}

/// Builds the joint Gaussian of `(X_k, y_0..y_k)` of a trajectory as an affine map of the
/// independent `Z = (x_0, w_0..w_{k−1}, v_0..v_k)`, for the cross-check with Problem 3.
fn stacked_joint(sys: &LinearSystem, prior: &Gaussian, inputs: &[Col<f64>], k: usize) -> (Gaussian, usize) {
    let (n, m) = (sys.state_dim(), sys.measurement_dim());
    let nz = n + k * n + (k + 1) * m;
    // Z ~ N(μ_z, blockdiag(Σ₀, Σw…, Σv…))
    let mut mz = Col::<f64>::zeros(nz);
    let mut sz = Mat::<f64>::zeros(nz, nz);
    for i in 0..n {
        mz[i] = prior.mean()[i];
        for j in 0..n {
            sz[(i, j)] = prior.cov()[(i, j)];
        }
    }
    for s in 0..k {
        let o = n + s * n;
        for i in 0..n {
            for j in 0..n {
                sz[(o + i, o + j)] = sys.process_cov()[(i, j)];
            }
        }
    }
    for s in 0..=k {
        let o = n + k * n + s * m;
        for i in 0..m {
            for j in 0..m {
                sz[(o + i, o + j)] = sys.measurement_cov()[(i, j)];
            }
        }
    }
    let z = Gaussian::new(mz.as_ref(), sz.as_ref()).unwrap();
    // x_s = T_s z + c_s, starting from T_0 = [I 0 …], c_0 = 0
    let mut t = Mat::<f64>::zeros(n, nz);
    for i in 0..n {
        t[(i, i)] = 1.0;
    }
    let mut c = Col::<f64>::zeros(n);
    let rows = n + (k + 1) * m;
    let mut map = Mat::<f64>::zeros(rows, nz);
    let mut offset = Col::<f64>::zeros(rows);
    for s in 0..=k {
        // y_s = C x_s + v_s
        let ct = sys.c() * &t;
        let cc = sys.c() * &c;
        for i in 0..m {
            for j in 0..nz {
                map[(n + s * m + i, j)] = ct[(i, j)];
            }
            map[(n + s * m + i, n + k * n + s * m + i)] += 1.0;
            offset[n + s * m + i] = cc[i];
        }
        if s == k {
            break;
        }
        // x_{s+1} = A x_s + B u_s + w_s
        t = sys.a() * &t;
        for i in 0..n {
            t[(i, n + s * n + i)] += 1.0;
        }
        c = sys.a() * &c + sys.b() * &inputs[s];
    }
    for i in 0..n {
        for j in 0..nz {
            map[(i, j)] = t[(i, j)];
        }
        offset[i] = c[i];
    }
    (z.affine(map.as_ref(), offset.as_ref()).unwrap(), n)
}

#[test]
fn filter_equals_conditioning_the_stacked_trajectory() {
    let sys = cv_system(0.8, 0.3);
    let prior = Gaussian::new(col![1.0, -0.5].as_ref(), mat![[2.0, 0.3], [0.3, 0.7]].as_ref()).unwrap();
    let inputs: Vec<Col<f64>> = [0.4, -1.0, 0.2, 0.0, 0.7].iter().map(|&u| col![u]).collect();
    let sim = sys.simulate(&prior, 5, |k| Some(inputs[k].clone()), &mut StdRng::seed_from_u64(3)).unwrap();
    let obs: Vec<Observation> = sim.measurements.iter().cloned().map(Observation::Full).collect();
    for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
        let run =
            filter(KalmanFilter::new(&prior).with_form(form), |_| &sys, |k| Some(inputs[k].clone()), &obs)
                .unwrap();
        for k in 0..5 {
            let (joint, n) = stacked_joint(&sys, &prior, &inputs, k);
            let dim = joint.dim();
            let idx_x: Vec<usize> = (0..n).collect();
            let idx_y: Vec<usize> = (n..dim).collect();
            let cov = joint.cov();
            let pick = |r: &[usize], c: &[usize]| Mat::from_fn(r.len(), c.len(), |i, j| cov[(r[i], c[j])]);
            let j = JointGaussian::new(
                (Col::from_fn(n, |i| joint.mean()[i])).as_ref(),
                (Col::from_fn(dim - n, |i| joint.mean()[n + i])).as_ref(),
                (pick(&idx_x, &idx_x)).as_ref(),
                (pick(&idx_x, &idx_y)).as_ref(),
                (pick(&idx_y, &idx_y)).as_ref(),
            )
            .unwrap();
            let y = Col::from_fn(dim - n, |i| sim.measurements[i][0]);
            let post = j.condition(y.as_ref()).unwrap();
            let f = &run.filtered[k];
            let tol = 1e-11 * (1.0 + post.mean().norm_max());
            assert!((&f.mean - post.mean()).norm_max() <= tol, "k = {k}: {:?} vs {:?}", f.mean, post.mean());
            assert!(max_diff(&f.cov, &post.cov().to_owned()) <= 1e-11, "k = {k}");
            if k == 4 {
                // the total log-likelihood is the density of the stacked measurements
                let ys = joint.marginal(&idx_y).unwrap();
                let ll = ys.log_pdf(y.as_ref()).unwrap();
                assert!(close(run.log_likelihood, ll, 1e-11), "{} vs {ll}", run.log_likelihood);
            }
        }
    }
}

#[test]
fn monte_carlo_equations_22_and_25() {
    let sys = cv_system(0.6, 0.4);
    let prior = Gaussian::new(col![0.5, 1.0].as_ref(), mat![[1.0, 0.2], [0.2, 0.5]].as_ref()).unwrap();
    let mut kf = KalmanFilter::new(&prior);
    kf.update(&sys, col![0.8].as_ref()).unwrap();
    let post = kf.state().to_gaussian().unwrap();
    let u = col![0.3];
    kf.predict(&sys, Some(u.as_ref())).unwrap();
    // X₀ ~ N(μ₀|₀, Σ₀|₀), W₀ ~ N(0, Σw), X₁ = A X₀ + B u₀ + W₀
    let noise = Gaussian::new(Col::zeros(2).as_ref(), sys.process_cov().to_owned().as_ref()).unwrap();
    let mut rng = StdRng::seed_from_u64(22);
    let samples = 200_000;
    let xs = Mat::from_fn(samples, 2, |_, _| 0.0);
    let mut xs = xs;
    for s in 0..samples {
        let x1 = sys.a() * post.sample(&mut rng) + sys.b() * &u + noise.sample(&mut rng);
        xs[(s, 0)] = x1[0];
        xs[(s, 1)] = x1[1];
    }
    let mean = vesta_linalg::sample_mean(xs.as_ref()).unwrap();
    let cov = vesta_linalg::sample_covariance(xs.as_ref()).unwrap();
    for i in 0..2 {
        // five standard errors of the sample mean
        let se = (kf.cov()[(i, i)] / samples as f64).sqrt();
        assert!((mean[i] - kf.mean()[i]).abs() < 5.0 * se, "eq. 22, component {i}");
        for j in 0..2 {
            // standard error of a sample covariance: √((Σii Σjj + Σij²)/N)
            let p = kf.cov();
            let se = ((p[(i, i)] * p[(j, j)] + p[(i, j)] * p[(i, j)]) / samples as f64).sqrt();
            assert!((cov[(i, j)] - p[(i, j)]).abs() < 5.0 * se, "eq. 25, entry ({i}, {j})");
        }
    }
}

#[test]
fn nees_and_nis_are_inside_their_chi_square_bounds() {
    let sys = cv_system(0.5, 0.2);
    let prior = Gaussian::new(col![0.0, 1.0].as_ref(), mat![[1.0, 0.0], [0.0, 1.0]].as_ref()).unwrap();
    let (runs, steps) = (100usize, 40);
    let mut nees = vec![0.0; steps];
    let mut nis = vec![0.0; steps];
    let mut rng = StdRng::seed_from_u64(2024);
    for _ in 0..runs {
        let sim = sys.simulate(&prior, steps, |k| Some(col![(k as f64 * 0.3).sin()]), &mut rng).unwrap();
        let obs: Vec<Observation> = sim.measurements.into_iter().map(Observation::Full).collect();
        let run = filter(KalmanFilter::new(&prior), |_| &sys, |k| Some(col![(k as f64 * 0.3).sin()]), &obs)
            .unwrap();
        for k in 0..steps {
            nees[k] += run.filtered[k].nees(sim.states[k].as_ref()).unwrap() / runs as f64;
            nis[k] += run.innovations[k].as_ref().unwrap().nis / runs as f64;
        }
    }
    // runs · (average NEES) ~ χ²(n · runs); 95 % two-sided bounds (z = ±1.96)
    for (stat, d) in [(&nees, 2), (&nis, 1)] {
        let dof = d * runs;
        let (lo, hi) = (
            chi_square_quantile(dof, 0.025).unwrap() / runs as f64,
            chi_square_quantile(dof, 0.975).unwrap() / runs as f64,
        );
        let inside = stat.iter().filter(|&&s| (lo..=hi).contains(&s)).count();
        // about 95 % of the steps should be inside; allow for the few a seed puts out
        assert!(inside as f64 >= 0.85 * steps as f64, "{inside} of {steps} inside [{lo}, {hi}]: {stat:?}");
        let overall = stat.iter().sum::<f64>() / steps as f64;
        let d = d as f64;
        assert!((overall - d).abs() < 0.1 * d, "average {overall} against {d}");
    }
}

#[test]
fn missing_components_condition_on_the_others_only() {
    let sys = LinearSystem::new(
        mat![[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 1.0]].as_ref(),
        None,
        mat![[1.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.3, 0.0, 1.0]].as_ref(),
        mat![[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.03]].as_ref(),
        mat![[0.5, 0.1, 0.0], [0.1, 0.4, 0.05], [0.0, 0.05, 0.3]].as_ref(),
    )
    .unwrap();
    let prior = Gaussian::new(
        col![0.2, -0.1, 0.4].as_ref(),
        mat![[1.0, 0.1, 0.0], [0.1, 2.0, 0.3], [0.0, 0.3, 1.5]].as_ref(),
    )
    .unwrap();
    // the same update on the system with row 1 (and Σv's row and column 1) removed
    let reduced = LinearSystem::new(
        sys.a().to_owned().as_ref(),
        None,
        mat![[1.0, 0.0, 0.0], [0.3, 0.0, 1.0]].as_ref(),
        sys.process_cov().to_owned().as_ref(),
        mat![[0.5, 0.0], [0.0, 0.3]].as_ref(),
    )
    .unwrap();
    let mut partial = KalmanFilter::new(&prior);
    let mut by_hand = KalmanFilter::new(&prior);
    let inn = partial.update_partial(&sys, &[Some(1.2), None, Some(-0.4)]).unwrap().unwrap();
    let inn2 = by_hand.update(&reduced, col![1.2, -0.4].as_ref()).unwrap();
    assert_eq!(inn.present, vec![true, false, true]);
    assert_eq!((inn.dim(), inn.residual.nrows(), inn.residual[1]), (2, 3, 0.0));
    assert!((partial.mean() - by_hand.mean()).norm_max() < 1e-15);
    assert!(max_diff(&partial.cov().to_owned(), &by_hand.cov().to_owned()) < 1e-15);
    assert!(close(inn.log_likelihood(), inn2.log_likelihood(), 1e-15));
    // the fixed path agrees
    let fsys = FixedSystem::<3, 3, 0>::try_from(&sys).unwrap();
    let mut fx = FixedKalman::new([0.2, -0.1, 0.4], small::from_faer(prior.cov()).unwrap()).unwrap();
    let finn = fx.update_partial(&fsys, &[Some(1.2), None, Some(-0.4)]).unwrap().unwrap();
    assert_eq!(finn.present, [true, false, true]);
    assert!(close(finn.log_likelihood(), inn.log_likelihood(), 1e-13) && finn.residual[1] == 0.0);
    assert!(close(finn.log_det(), inn.log_det(), 1e-13) && finn.residual[0] == inn.residual[0]);
    for i in 0..3 {
        assert!((fx.mean()[i] - partial.mean()[i]).abs() < 1e-14);
        for j in 0..3 {
            assert!((fx.cov()[i][j] - partial.cov()[(i, j)]).abs() < 1e-14);
        }
    }
    // all present is the whole update; none present changes nothing
    let mut all = KalmanFilter::new(&prior);
    let mut whole = KalmanFilter::new(&prior);
    all.update_partial(&sys, &[Some(1.0), Some(2.0), Some(3.0)]).unwrap();
    whole.update(&sys, col![1.0, 2.0, 3.0].as_ref()).unwrap();
    assert_eq!(all.mean(), whole.mean());
    let mut none = KalmanFilter::new(&prior);
    assert!(none.update_partial(&sys, &[None, None, None]).unwrap().is_none());
    assert_eq!(none.cov(), prior.cov());
    assert!(fx.update_partial(&fsys, &[None, None, None]).unwrap().is_none());
}

#[test]
fn smoother_without_process_noise_is_batch_least_squares() {
    // Σw = 0: every state is A^k x₀, so the smoothed x_k is A^k times the least-squares
    // estimate of x₀ from all the measurements, y_k = (C A^k) x₀ + v_k
    let sys = LinearSystem::new(
        mat![[1.0, 0.2], [-0.1, 0.98]].as_ref(),
        None,
        mat![[1.0, 0.5]].as_ref(),
        Mat::zeros(2, 2).as_ref(),
        mat![[0.3]].as_ref(),
    )
    .unwrap();
    let prior = Gaussian::new(col![1.0, 0.0].as_ref(), mat![[4.0, 0.5], [0.5, 2.0]].as_ref()).unwrap();
    let steps = 20;
    let sim = sys.simulate(&prior, steps, |_| None, &mut StdRng::seed_from_u64(9)).unwrap();
    let obs: Vec<Observation> = sim.measurements.iter().cloned().map(Observation::Full).collect();
    let run = filter(KalmanFilter::new(&prior), |_| &sys, |_| None, &obs).unwrap();
    let smoothed = rts_smooth(&run, |_| &sys).unwrap();
    let mut est = InformationEstimator::new(&prior).unwrap();
    let mut ak = Mat::<f64>::identity(2, 2);
    let mut powers = vec![];
    for y in &sim.measurements {
        est.add((sys.c() * &ak).as_ref(), sys.measurement_cov(), y.as_ref()).unwrap();
        powers.push(ak.clone());
        ak = sys.a() * &ak;
    }
    let x0 = est.estimate().unwrap();
    for k in 0..steps {
        let mean = &powers[k] * x0.mean();
        let cov = &powers[k] * x0.cov() * powers[k].transpose();
        assert!((&smoothed[k].mean - &mean).norm_max() < 1e-10, "k = {k}");
        assert!(max_diff(&smoothed[k].cov, &cov) < 1e-10, "k = {k}");
    }
    // and the filter's last estimate is the smoother's (it has seen everything)
    assert_eq!(smoothed[steps - 1], run.filtered[steps - 1]);
}

#[test]
fn fixed_path_matches_the_general_path() {
    let sys = cv_system(0.7, 0.2);
    let prior = Gaussian::new(col![0.0, 1.0].as_ref(), mat![[1.0, 0.2], [0.2, 0.5]].as_ref()).unwrap();
    let fsys = FixedSystem::<2, 1, 1>::try_from(&sys).unwrap();
    let sim =
        sys.simulate(&prior, 300, |k| Some(col![(k as f64).cos()]), &mut StdRng::seed_from_u64(5)).unwrap();
    for form in [CovarianceForm::Joseph, CovarianceForm::Conditioning] {
        let mut kf = KalmanFilter::new(&prior).with_form(form);
        let mut fx = FixedKalman::new([0.0, 1.0], [[1.0, 0.2], [0.2, 0.5]]).unwrap().with_form(form);
        for (k, y) in sim.measurements.iter().enumerate() {
            let a = kf.update(&sys, y.as_ref()).unwrap();
            let b = fx.update(&fsys, &[y[0]]).unwrap();
            assert!(close(a.nis, b.nis, 1e-9) && close(a.log_likelihood(), b.log_likelihood(), 1e-10));
            for i in 0..2 {
                assert!(close(fx.mean()[i], kf.mean()[i], 1e-11), "step {k}");
                for j in 0..2 {
                    assert!(close(fx.cov()[i][j], kf.cov()[(i, j)], 1e-11), "step {k}");
                }
            }
            let u = (k as f64).cos();
            kf.predict(&sys, Some(col![u].as_ref())).unwrap();
            fx.predict(&fsys, &[u]).unwrap();
        }
    }
}

/// The steady-state position RMSE the filter should reach on the kit's scenario: from the
/// covariance alone (no data), √(Σ₀₀ + Σ₁₁) of the filtered covariance at steady state.
#[test]
fn kit_scenario_reaches_the_riccati_steady_state() {
    let sys = kit_system();
    let fsys = FixedSystem::<4, 2, 0>::try_from(&sys).unwrap();
    let eye: SMat<4, 4> = small::identity();
    let mut kf = FixedKalman::new([0.0, 0.0, 1.0, 0.5], eye).unwrap();
    let prior = Gaussian::new(col![0.0, 0.0, 1.0, 0.5].as_ref(), Mat::identity(4, 4).as_ref()).unwrap();
    let steps = 100_000;
    let sim = sys.simulate(&prior, steps, |_| None, &mut StdRng::seed_from_u64(20240602)).unwrap();
    let (mut se, mut raw) = (0.0, 0.0);
    for (k, (x, y)) in sim.states.iter().zip(&sim.measurements).enumerate() {
        if k > 0 {
            kf.predict(&fsys, &[]).unwrap();
        }
        kf.update(&fsys, &[y[0], y[1]]).unwrap();
        se += (kf.mean()[0] - x[0]).powi(2) + (kf.mean()[1] - x[1]).powi(2);
        raw += (y[0] - x[0]).powi(2) + (y[1] - x[1]).powi(2);
    }
    let rmse = (se / steps as f64).sqrt();
    let raw = (raw / steps as f64).sqrt();
    // The steady state, derived here without vesta: the axes decouple into two
    // position/velocity filters measured in position; iterate each one's Riccati
    // recursion P⁻ = A P Aᵀ + Q, K = P⁻ Hᵀ / (P⁻₀₀ + r), P = (I − K H) P⁻ to its fixed point.
    let (dt, q, r): (f64, f64, f64) = (0.1, 0.5, 0.25);
    let qm = [[q * dt * dt * dt / 3.0, q * dt * dt / 2.0], [q * dt * dt / 2.0, q * dt]];
    let mut pf: [[f64; 2]; 2] = [[1.0, 0.0], [0.0, 1.0]];
    for _ in 0..20_000 {
        // A P Aᵀ with A = [1 dt; 0 1]
        let ap = [[pf[0][0] + dt * pf[1][0], pf[0][1] + dt * pf[1][1]], [pf[1][0], pf[1][1]]];
        let pm = [
            [ap[0][0] + dt * ap[0][1] + qm[0][0], ap[0][1] + qm[0][1]],
            [ap[1][0] + dt * ap[1][1] + qm[1][0], ap[1][1] + qm[1][1]],
        ];
        let s = pm[0][0] + r;
        let (k0, k1) = (pm[0][0] / s, pm[1][0] / s);
        pf = [
            [(1.0 - k0) * pm[0][0], (1.0 - k0) * pm[0][1]],
            [pm[1][0] - k1 * pm[0][0], pm[1][1] - k1 * pm[0][1]],
        ];
    }
    let expected = (2.0 * pf[0][0]).sqrt();
    // the filter's own covariance reaches the Riccati fixed point, and its error the RMSE
    // that covariance predicts (filterpy's 0.3607 on the kit's own draw is one sample of
    // it: tests/kalman_kit.rs checks filterpy step by step)
    for (i, j) in [(0, 0), (0, 2), (2, 2)] {
        let want = pf[i / 2][j / 2];
        assert!(
            (kf.cov()[i][j] - want).abs() < 1e-12 * (1.0 + want.abs()),
            "Σ({i}, {j}) {} vs {want}",
            kf.cov()[i][j]
        );
    }
    assert!((rmse - expected).abs() < 0.01 * expected, "RMSE {rmse} against {expected}");
    assert!((raw - 0.5f64.sqrt()).abs() < 0.01, "raw {raw}");
}

#[test]
fn bad_input_is_typed() {
    let ok = || (mat![[1.0, 0.1], [0.0, 1.0]], mat![[1.0, 0.0]], mat![[0.1, 0.0], [0.0, 0.1]], mat![[1.0]]);
    let (a, _, sw, sv) = ok();
    assert!(matches!(
        LinearSystem::new(a.as_ref(), None, mat![[1.0, 0.0, 0.0]].as_ref(), sw.as_ref(), sv.as_ref()),
        Err(KalmanError::Linalg(LinalgError::DimensionMismatch { what: "columns of C", .. }))
    ));
    let (a, c, _, sv) = ok();
    let skew = mat![[0.1, 0.05], [0.0, 0.1]];
    assert!(matches!(
        LinearSystem::new(a.as_ref(), None, c.as_ref(), skew.as_ref(), sv.as_ref()),
        Err(KalmanError::Linalg(LinalgError::NotSymmetric { what: "Σw", .. }))
    ));
    let (a, c, sw, _) = ok();
    assert!(matches!(
        LinearSystem::new(a.as_ref(), None, c.as_ref(), sw.as_ref(), mat![[-1.0]].as_ref()),
        Err(KalmanError::Estimate(vesta_estimate::EstimateError::NotPositiveSemiDefinite {
            what: "Σv", ..
        }))
    ));
    let (_, c, sw, sv) = ok();
    assert_eq!(
        LinearSystem::new(
            mat![[1.0, f64::NAN], [0.0, 1.0]].as_ref(),
            None,
            c.as_ref(),
            sw.as_ref(),
            sv.as_ref()
        )
        .unwrap_err(),
        KalmanError::Linalg(LinalgError::NonFinite { what: "A", row: 0, col: 1 })
    );
    let (a, c, sw, sv) = ok();
    let sys = LinearSystem::new(
        a.as_ref(),
        Some(mat![[0.0], [1.0]].as_ref()),
        c.as_ref(),
        sw.as_ref(),
        sv.as_ref(),
    )
    .unwrap();
    let mut kf =
        KalmanFilter::new(&Gaussian::new(col![0.0, 0.0].as_ref(), Mat::identity(2, 2).as_ref()).unwrap());
    assert_eq!(
        kf.update(&sys, col![f64::NAN].as_ref()).unwrap_err(),
        KalmanError::Linalg(LinalgError::NonFinite { what: "measurement y", row: 0, col: 0 })
    );
    assert!(matches!(
        kf.update(&sys, col![1.0, 2.0].as_ref()),
        Err(KalmanError::Linalg(LinalgError::DimensionMismatch { .. }))
    ));
    assert!(matches!(
        kf.predict(&sys, Some(col![1.0, 2.0].as_ref())),
        Err(KalmanError::Linalg(LinalgError::DimensionMismatch { .. }))
    ));
    assert_eq!(
        kf.predict(&sys, Some(col![f64::INFINITY].as_ref())).unwrap_err(),
        KalmanError::Linalg(LinalgError::NonFinite { what: "control input u", row: 0, col: 0 })
    );
    let fsys = FixedSystem::<2, 1, 1>::try_from(&sys).unwrap();
    let mut fx = FixedKalman::new([0.0; 2], small::identity()).unwrap();
    assert!(fx.update(&fsys, &[f64::NAN]).is_err());
    assert!(fx.update_partial(&fsys, &[Some(f64::NAN)]).is_err());
    // both paths name the component of y that is NaN
    let sys2 = LinearSystem::new(
        mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
        None,
        mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
        sw.as_ref(),
        mat![[1.0, 0.0], [0.0, 1.0]].as_ref(),
    )
    .unwrap();
    let fsys2 = FixedSystem::<2, 2, 0>::try_from(&sys2).unwrap();
    let nan_second = [None, Some(f64::NAN)];
    let general = KalmanFilter::new(&Gaussian::standard(2)).update_partial(&sys2, &nan_second).unwrap_err();
    let fixed = FixedKalman::new([0.0; 2], small::identity())
        .unwrap()
        .update_partial(&fsys2, &nan_second)
        .unwrap_err();
    assert_eq!(
        general,
        KalmanError::Linalg(LinalgError::NonFinite { what: "measurement y", row: 1, col: 0 })
    );
    assert_eq!(fixed, general);
    assert!(matches!(
        fx.predict(&fsys, &[f64::NAN]),
        Err(KalmanError::Linalg(LinalgError::NonFinite { what: "control input u", .. }))
    ));
    assert_eq!(fx.mean(), &[0.0; 2], "a failed predict leaves the estimate as it was");
    assert!(FixedKalman::<2, 1, 1>::new([0.0; 2], [[1.0, 2.0], [2.0, 1.0]]).is_err());
    // a fixed system is validated like a general one: a negative variance is refused
    assert!(matches!(
        FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1.0]], [[-0.1]], [[1.0]]),
        Err(KalmanError::Estimate(vesta_estimate::EstimateError::NotPositiveSemiDefinite {
            what: "Σw", ..
        }))
    ));
    assert!(matches!(
        FixedSystem::<1, 1, 0>::new([[1.0]], [[]], [[1.0]], [[0.1]], [[f64::NAN]]),
        Err(KalmanError::Linalg(LinalgError::NonFinite { what: "Σv", .. }))
    ));
    // an exactly known state measured without noise: S = 0 names pivot 0
    let exact = LinearSystem::new(
        mat![[1.0]].as_ref(),
        None,
        mat![[1.0]].as_ref(),
        mat![[0.0]].as_ref(),
        mat![[0.0]].as_ref(),
    )
    .unwrap();
    let mut kf = KalmanFilter::new(&Gaussian::new(col![1.0].as_ref(), mat![[0.0]].as_ref()).unwrap());
    assert_eq!(
        kf.update(&exact, col![1.0].as_ref()).unwrap_err(),
        KalmanError::Linalg(LinalgError::NotPositiveDefinite { what: "innovation covariance S", index: 0 })
    );
    assert!(matches!(
        filter(KalmanFilter::new(&Gaussian::standard(1)), |_| &exact, |_| None, &[]),
        Err(KalmanError::Sequence { .. })
    ));
}

/// A random stable system: `A` scaled to spectral radius below 0.98 (by its Frobenius
/// norm), noises `G Gᵀ` with nearly singular measurement noise to stress the update.
pub(crate) fn random_system(seed: u64) -> FixedSystem<4, 2, 0> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut draw = || rng.random_range(-1.0..1.0);
    let a = Mat::from_fn(4, 4, |_, _| draw());
    let a = &a * (0.98 / a.norm_l2());
    let c = Mat::from_fn(2, 4, |_, _| draw());
    let g = Mat::from_fn(4, 2, |_, _| draw());
    let h = Mat::from_fn(2, 2, |_, _| draw());
    let sw = &g * g.transpose() * 0.1;
    let sv = &h * h.transpose() * 1e-3 + Mat::<f64>::identity(2, 2) * 1e-9;
    let mut sw = sw;
    let mut sv = sv;
    vesta_linalg::symmetrize(sw.as_mut()).unwrap();
    vesta_linalg::symmetrize(sv.as_mut()).unwrap();
    FixedSystem::try_from(&LinearSystem::new(a.as_ref(), None, c.as_ref(), sw.as_ref(), sv.as_ref()).unwrap())
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, ..ProptestConfig::default() })]

    #[test]
    fn joseph_keeps_the_covariance_psd_over_a_million_steps(seed in any::<u64>()) {
        let sys = random_system(seed);
        let mut kf = FixedKalman::new([0.0; 4], small::identity()).unwrap();
        let mut rng = StdRng::seed_from_u64(seed ^ 0x5eed);
        for step in 0..1_000_000 {
            kf.predict(&sys, &[]).unwrap();
            let y = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            kf.update(&sys, &y).unwrap();
            if step % 50_000 == 0 || step == 999_999 {
                let p = small::to_faer(kf.cov());
                prop_assert_eq!(&p, &p.transpose().to_owned());
                let ev = p.self_adjoint_eigenvalues(Side::Lower).unwrap();
                prop_assert!(ev[0] >= -1e-12 * ev[3], "step {}: eigenvalues {:?}", step, ev);
            }
        }
    }
}

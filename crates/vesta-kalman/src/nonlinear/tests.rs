//! The nonlinear filters: the linear filter's answers on linear models, derivatives
//! against closed forms, the unscented transform's exact moments of a quadratic, the
//! iterated EKF at the posterior's mode, angles across ±π, consistency by Monte Carlo,
//! and bad input.

use super::*;
use crate::{FixedKalman, FixedSystem, KalmanError, chi_square_quantile};
use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;
use vesta_linalg::LinalgError;
use vesta_linalg::small::{SMat, SVec};

/// `f(x) = A x`, `h(x) = C x` for a [`FixedSystem`], written on a generic scalar.
struct Linear(FixedSystem<4, 2, 0>);

impl ProcessModel<4, 0> for Linear {
    fn f<S: Real>(&self, x: &[S; 4], _u: &[f64; 0], _dt: f64) -> [S; 4] {
        std::array::from_fn(|i| {
            let mut acc = S::from_f64(0.0);
            for j in 0..4 {
                acc += x[j] * self.0.a()[i][j];
            }
            acc
        })
    }
    fn noise(&self, _x: &[f64; 4], _u: &[f64; 0], _dt: f64) -> SMat<4, 4> {
        *self.0.process_cov()
    }
}

impl MeasurementModel<4, 2> for Linear {
    fn h<S: Real>(&self, x: &[S; 4]) -> [S; 2] {
        std::array::from_fn(|i| {
            let mut acc = S::from_f64(0.0);
            for j in 0..4 {
                acc += x[j] * self.0.c()[i][j];
            }
            acc
        })
    }
    fn noise(&self, _x: &[f64; 4]) -> SMat<2, 2> {
        *self.0.measurement_cov()
    }
}

fn rel_diff<const N: usize>(a: &SVec<N>, b: &SVec<N>) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

fn rel_diff_mat<const N: usize>(a: &SMat<N, N>, b: &SMat<N, N>) -> f64 {
    let scale = b.iter().flatten().fold(1e-300f64, |m, v| m.max(v.abs()));
    a.iter().flatten().zip(b.iter().flatten()).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// A random prior: mean in [−1, 1], covariance `G Gᵀ + 0.1 I`.
fn random_prior(rng: &mut StdRng) -> (SVec<4>, SMat<4, 4>) {
    let mean = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
    let g: SMat<4, 4> = std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
    let mut cov = vesta_linalg::small::mul_t_symmetric(&g, &g);
    for (i, row) in cov.iter_mut().enumerate() {
        row[i] += 0.1;
    }
    (mean, cov)
}

#[test]
fn on_linear_models_the_ekf_and_ukf_are_the_linear_filter() {
    let sets = [
        SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 0.0 },
        SigmaPoints::Merwe { alpha: 0.3, beta: 2.0, kappa: -1.0 },
        SigmaPoints::Julier { kappa: 1.0 },
    ];
    let (mut worst_ekf, mut worst_ukf) = (0.0f64, 0.0f64);
    for seed in 0..20 {
        let sys = crate::tests::random_system(seed);
        let model = Linear(sys);
        let mut rng = StdRng::seed_from_u64(seed + 1000);
        let (m0, p0) = random_prior(&mut rng);
        let mut kf = FixedKalman::<4, 2, 0>::new(m0, p0).unwrap();
        let mut ekf = FixedEkf::new(m0, p0).unwrap();
        let mut ukfs: Vec<_> = sets.iter().map(|&s| FixedUkf::new(m0, p0, s).unwrap()).collect();
        for step in 0..40 {
            let y = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
            // whole, partial (either component) and missing measurements
            let mask = match step % 4 {
                0 | 1 => [Some(y[0]), Some(y[1])],
                2 => [None, Some(y[1])],
                _ => [Some(y[0]), None],
            };
            let a = kf.update_partial(&sys, &mask).unwrap().unwrap();
            let b = ekf.update_partial(&model, &mask).unwrap().unwrap();
            assert_eq!(a.present, b.present);
            assert!((a.nis - b.nis).abs() <= 1e-10 * (1.0 + a.nis), "seed {seed} step {step}: NIS");
            assert!(
                (a.log_likelihood() - b.log_likelihood()).abs() <= 1e-10 * (1.0 + a.log_likelihood().abs())
            );
            for u in &mut ukfs {
                let c = u.update_partial(&model, &mask).unwrap().unwrap();
                assert!((a.nis - c.nis).abs() <= 1e-8 * (1.0 + a.nis), "seed {seed} step {step}: UKF NIS");
                assert!(rel_diff(&a.residual, &c.residual) < 1e-8);
            }
            kf.predict(&sys, &[]).unwrap();
            ekf.predict(&model, &[], 0.1).unwrap();
            for u in &mut ukfs {
                u.predict(&model, &[], 0.1).unwrap();
            }
            worst_ekf = worst_ekf.max(rel_diff(ekf.mean(), kf.mean())).max(rel_diff_mat(ekf.cov(), kf.cov()));
            for u in &ukfs {
                worst_ukf = worst_ukf.max(rel_diff(u.mean(), kf.mean())).max(rel_diff_mat(u.cov(), kf.cov()));
            }
        }
    }
    println!("linear models, 20 systems x 40 steps: EKF within {worst_ekf:.1e}, UKF within {worst_ukf:.1e}");
    assert!(worst_ekf < 1e-12, "EKF vs FixedKalman: {worst_ekf:e}");
    assert!(worst_ukf < 1e-9, "UKF vs FixedKalman: {worst_ukf:e}");
}

#[test]
fn the_ekf_update_is_the_linear_update_bit_for_bit() {
    // the update runs FixedKalman's code with C = H; with h(x) = C x differentiated
    // exactly, one update from the same estimate gives the same covariance bits
    let sys = crate::tests::random_system(7);
    let mut rng = StdRng::seed_from_u64(7);
    let (m0, p0) = random_prior(&mut rng);
    let (mut kf, mut ekf) = (FixedKalman::<4, 2, 0>::new(m0, p0).unwrap(), FixedEkf::new(m0, p0).unwrap());
    kf.update(&sys, &[0.3, -0.2]).unwrap();
    ekf.update(&Linear(sys), &[0.3, -0.2]).unwrap();
    assert_eq!(kf.cov(), ekf.cov());
}

/// `d/dx` of each `Real` function on dual numbers against its closed form.
#[test]
fn dual_numbers_differentiate_every_function() {
    type D = Dual<1>;
    /// A name, the function on duals, its derivative by hand, a point.
    type Case = (&'static str, fn(D) -> D, fn(f64) -> f64, f64);
    let cases: Vec<Case> = vec![
        ("sin", |x| x.sin(), f64::cos, 0.7),
        ("cos", |x| x.cos(), |x| -x.sin(), 0.7),
        ("tan", |x| x.tan(), |x| 1.0 / (x.cos() * x.cos()), 0.7),
        ("asin", |x| x.asin(), |x| 1.0 / (1.0 - x * x).sqrt(), 0.3),
        ("acos", |x| x.acos(), |x| -1.0 / (1.0 - x * x).sqrt(), 0.3),
        ("atan", |x| x.atan(), |x| 1.0 / (1.0 + x * x), 2.0),
        ("sqrt", |x| x.sqrt(), |x| 0.5 / x.sqrt(), 2.0),
        ("exp", |x| x.exp(), f64::exp, 1.5),
        ("ln", |x| x.ln(), |x| 1.0 / x, 1.5),
        ("powi", |x| x.powi(3), |x| 3.0 * x * x, -1.5),
        ("powf", |x| x.powf(2.5), |x| 2.5 * x.powf(1.5), 1.5),
        ("abs", |x| x.abs(), |_| -1.0, -1.5),
        (
            "quotient",
            |x| D::from_f64(1.0) / (x * x + 1.0),
            |x| -2.0 * x / ((x * x + 1.0) * (x * x + 1.0)),
            0.5,
        ),
        ("neg-sub", |x| -(x - 2.0) * 3.0 / 2.0, |_| -1.5, 0.5),
        ("atan2 (y)", |x| x.atan2(D::from_f64(2.0)), |x| 2.0 / (4.0 + x * x), -0.5),
        ("atan2 (x)", |x| D::from_f64(2.0).atan2(x), |x| -2.0 / (4.0 + x * x), -0.5),
        ("hypot", |x| x.hypot(D::from_f64(3.0)), |x| x / (x * x + 9.0).sqrt(), 4.0),
    ];
    for (name, f, df, x) in cases {
        let (_, j) = jacobian(|v: &[D; 1]| [f(v[0])], &[x]);
        assert!((j[0][0] - df(x)).abs() < 1e-14 * (1.0 + df(x).abs()), "{name}: {} vs {}", j[0][0], df(x));
        // and central differences agree with both
        let numeric = central_difference(|v: &[f64; 1]| [f(D::from_f64(v[0])).re], &[x]);
        assert!((numeric[0][0] - df(x)).abs() < 1e-8 * (1.0 + df(x).abs()), "{name}: central difference");
    }
}

proptest! {
    #[test]
    fn wrap_angle_lands_in_the_half_open_interval(a in -1e6f64..1e6) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI, "{} -> {}", a, w);
        // a whole number of turns away
        let turns = (a - w) / (2.0 * PI);
        prop_assert!((turns - turns.round()).abs() < 1e-9);
    }

    #[test]
    fn the_circular_mean_of_two_angles_is_their_bisector(a in -PI..PI, half in 0.0..1.5f64) {
        // the two angles a ± half (wrapped), less than π apart: the mean is a, wherever
        // ±π falls
        let pts = [[wrap_angle(a + half)], [wrap_angle(a - half)]];
        let mean = Angles::new([true]).mean(&WeightedPoints {
            center: &[wrap_angle(a)], others: &pts, w_center: 0.0, w_other: 0.5,
        });
        prop_assert!(wrap_angle(mean[0] - a).abs() < 1e-9, "{} ± {}: {}", a, half, mean[0]);
        // the chart mean of the trait's default agrees
        struct Chart;
        impl Manifold<1> for Chart {
            fn difference(&self, a: &[f64; 1], b: &[f64; 1]) -> [f64; 1] { [wrap_angle(a[0] - b[0])] }
            fn add(&self, x: &[f64; 1], dx: &[f64; 1]) -> [f64; 1] { [wrap_angle(x[0] + dx[0])] }
        }
        let chart = Chart.mean(&WeightedPoints { center: &[wrap_angle(a)], others: &pts, w_center: 0.0, w_other: 0.5 });
        prop_assert!(wrap_angle(chart[0] - a).abs() < 1e-9);
    }
}

/// `x ~ N(μ, P)` squared: the unscented transform matches the first two moments of a
/// quadratic, and Julier's `κ = 3 − n` its fourth, so `E[x²] = μ² + P` and
/// `Var[x²] = 4μ²P + 2P²` come out exactly.
#[test]
fn the_unscented_transform_of_a_square_is_exact() {
    struct Square;
    impl ProcessModel<1, 0> for Square {
        fn f<S: Real>(&self, x: &[S; 1], _u: &[f64; 0], _dt: f64) -> [S; 1] {
            [x[0] * x[0]]
        }
        fn noise(&self, _x: &[f64; 1], _u: &[f64; 0], _dt: f64) -> SMat<1, 1> {
            [[0.0]]
        }
    }
    let (mu, p) = (1.5, 0.2);
    for points in
        [SigmaPoints::Julier { kappa: 2.0 }, SigmaPoints::Merwe { alpha: 1.0, beta: 0.0, kappa: 2.0 }]
    {
        let mut ukf = FixedUkf::new([mu], [[p]], points).unwrap();
        ukf.predict(&Square, &[], 1.0).unwrap();
        assert!((ukf.mean()[0] - (mu * mu + p)).abs() < 1e-14, "{points:?}: mean {}", ukf.mean()[0]);
        let var = 4.0 * mu * mu * p + 2.0 * p * p;
        assert!((ukf.cov()[0][0] - var).abs() < 1e-14, "{points:?}: variance {}", ukf.cov()[0][0]);
    }
    // the EKF linearises: mean μ², variance (2μ)² P, missing the 2P² term and the bias P
    let mut ekf = FixedEkf::new([mu], [[p]]).unwrap();
    ekf.predict(&Square, &[], 1.0).unwrap();
    assert_eq!(ekf.mean()[0], mu * mu);
    assert!((ekf.cov()[0][0] - 4.0 * mu * mu * p).abs() < 1e-14);
}

/// `y = x³ + v`: the iterated EKF's fixed point is the mode of the posterior,
/// `(x − μ)/P = h'(x) (y − h(x))/R`, found here independently by bisection.
#[test]
fn the_iterated_ekf_reaches_the_posterior_mode() {
    struct Cube;
    impl MeasurementModel<1, 1> for Cube {
        fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] {
            [x[0] * x[0] * x[0]]
        }
        fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> {
            [[0.01]]
        }
    }
    let (mu, p, r, y) = (1.0, 0.25, 0.01, 8.0);
    let g = |x: f64| (x - mu) / p - 3.0 * x * x * (y - x * x * x) / r;
    let (mut lo, mut hi) = (1.0, 3.0);
    assert!(g(lo) < 0.0 && g(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let mode = 0.5 * (lo + hi);
    let mut plain = FixedEkf::new([mu], [[p]]).unwrap();
    plain.update(&Cube, &[y]).unwrap();
    let mut iterated = FixedEkf::new([mu], [[p]]).unwrap().with_iterations(50, 1e-12).unwrap();
    let inn = iterated.update(&Cube, &[y]).unwrap();
    println!("mode {mode}, iterated {}, plain {}", iterated.mean()[0], plain.mean()[0]);
    assert!((iterated.mean()[0] - mode).abs() < 1e-10);
    assert!((plain.mean()[0] - mode).abs() > 0.1, "one linearisation overshoots");
    // the innovation is the measurement's predictive one, at the prior mean
    assert!((inn.residual[0] - (y - 1.0)).abs() < 1e-15);
    assert!((inn.nis - 49.0 / (9.0 * p + r)).abs() < 1e-12);
    // one iteration is the plain EKF
    let mut once = FixedEkf::new([mu], [[p]]).unwrap().with_iterations(1, 0.0).unwrap();
    once.update(&Cube, &[y]).unwrap();
    assert_eq!(once.mean(), plain.mean());
}

/// A unicycle `[x, y, θ]` driven by `[speed, turn rate]`.
pub(crate) struct Unicycle {
    pub(crate) q: [f64; 3],
}

impl ProcessModel<3, 2> for Unicycle {
    fn f<S: Real>(&self, x: &[S; 3], u: &[f64; 2], dt: f64) -> [S; 3] {
        [x[0] + x[2].cos() * (u[0] * dt), x[1] + x[2].sin() * (u[0] * dt), x[2] + u[1] * dt]
    }
    fn noise(&self, _x: &[f64; 3], _u: &[f64; 2], dt: f64) -> SMat<3, 3> {
        [[self.q[0] * dt, 0.0, 0.0], [0.0, self.q[1] * dt, 0.0], [0.0, 0.0, self.q[2] * dt]]
    }
}

/// Range and bearing (relative to the heading) to two known landmarks, the bearings
/// wrapped when `wrap` is set (and plain differences when not, as a filter without
/// residual functions computes them).
pub(crate) struct TwoLandmarks {
    pub(crate) at: [[f64; 2]; 2],
    pub(crate) var: [f64; 2],
    pub(crate) wrap: bool,
}

const RB2: Angles<4> = Angles::new([false, true, false, true]);

impl MeasurementModel<3, 4> for TwoLandmarks {
    fn h<S: Real>(&self, x: &[S; 3]) -> [S; 4] {
        let mut out = [S::from_f64(0.0); 4];
        for (l, p) in self.at.iter().enumerate() {
            let (dx, dy) = (-(x[0] - p[0]), -(x[1] - p[1]));
            out[2 * l] = dx.hypot(dy);
            out[2 * l + 1] = dy.atan2(dx) - x[2];
        }
        out
    }
    fn noise(&self, _x: &[f64; 3]) -> SMat<4, 4> {
        let mut r = [[0.0; 4]; 4];
        for i in 0..4 {
            r[i][i] = self.var[i % 2];
        }
        r
    }
    fn residual(&self, y: &[f64; 4], p: &[f64; 4]) -> [f64; 4] {
        if self.wrap { RB2.difference(y, p) } else { Vector.difference(y, p) }
    }
    fn mean(&self, p: &WeightedPoints<'_, 4>) -> [f64; 4] {
        if self.wrap { RB2.mean(p) } else { Vector.mean(p) }
    }
}

const POSE: Angles<3> = Angles::new([false, false, true]);

fn gauss(rng: &mut StdRng) -> f64 {
    StandardNormal.sample(rng)
}

/// Simulates the robot driving a circle from `start`; returns the true states (after each
/// prediction) and the measurements, bearings wrapped to (−π, π] as a sensor reports them.
fn simulate(
    rng: &mut StdRng,
    start: [f64; 3],
    steps: usize,
    motion: &Unicycle,
    sensor: &TwoLandmarks,
    u: [f64; 2],
    dt: f64,
) -> Vec<([f64; 3], [f64; 4])> {
    let mut x = start;
    (0..steps)
        .map(|_| {
            let mut next = motion.f(&x, &u, dt);
            for (i, v) in next.iter_mut().enumerate() {
                *v += (motion.q[i] * dt).sqrt() * gauss(rng);
            }
            next[2] = wrap_angle(next[2]);
            x = next;
            let mut y = sensor.h(&x);
            for (i, v) in y.iter_mut().enumerate() {
                *v += sensor.var[i % 2].sqrt() * gauss(rng);
            }
            y[1] = wrap_angle(y[1]);
            y[3] = wrap_angle(y[3]);
            (x, y)
        })
        .collect()
}

#[test]
fn angles_across_pi_are_followed_and_plain_residuals_are_not() {
    let motion = Unicycle { q: [1e-4, 1e-4, 1e-5] };
    let wrapped = TwoLandmarks { at: [[-8.0, 0.5], [-8.0, -0.5]], var: [0.01, 1e-4], wrap: true };
    let plain = TwoLandmarks { wrap: false, ..wrapped };
    let mut rng = StdRng::seed_from_u64(3);
    // heading π − 0.3, turning left through ±π, landmarks straight ahead: bearings near 0
    // for the landmarks relative to the heading, but each bearing's atan2 crosses ±π
    let start = [0.0, 0.0, PI - 0.3];
    let truth = simulate(&mut rng, start, 60, &motion, &wrapped, [1.0, 0.2], 0.1);
    let p0 = [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-3]];
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let mut ekf = FixedEkf::new(start, p0).unwrap().with_space(POSE);
    let mut ukf = FixedUkf::new(start, p0, points).unwrap().with_space(POSE);
    let (mut worst_ekf, mut worst_ukf) = (0.0f64, 0.0f64);
    for (x, y) in &truth {
        ekf.predict(&motion, &[1.0, 0.2], 0.1).unwrap();
        ukf.predict(&motion, &[1.0, 0.2], 0.1).unwrap();
        ekf.update(&wrapped, y).unwrap();
        ukf.update(&wrapped, y).unwrap();
        assert!(ekf.mean()[2] > -PI && ekf.mean()[2] <= PI);
        worst_ekf = worst_ekf.max(POSE.difference(ekf.mean(), x)[2].abs());
        worst_ukf = worst_ukf.max(POSE.difference(ukf.mean(), x)[2].abs());
    }
    assert!(truth.iter().any(|(x, _)| x[2] < 0.0) && truth[0].0[2] > 0.0, "the heading crosses ±π");
    assert!(worst_ekf < 0.05 && worst_ukf < 0.05, "heading errors {worst_ekf}, {worst_ukf}");
    // without wrapped residuals (the state still wrapped) a bearing measured at −179°
    // against 179° predicted is a 358° innovation: the estimate is thrown off
    let mut naive = FixedEkf::new(start, p0).unwrap().with_space(POSE);
    let mut worst_naive = 0.0f64;
    for (x, y) in &truth {
        naive.predict(&motion, &[1.0, 0.2], 0.1).unwrap();
        if naive.update(&plain, y).is_err() {
            worst_naive = f64::INFINITY;
            break;
        }
        worst_naive = worst_naive.max(POSE.difference(naive.mean(), x)[2].abs());
    }
    println!("heading error: EKF {worst_ekf:.2e}, UKF {worst_ukf:.2e}, without wrapping {worst_naive:.2e}");
    assert!(worst_naive > 0.5, "plain residuals should fail at the crossing: {worst_naive}");
}

/// Average NEES and NIS of the EKF and the UKF over seeded Monte Carlo runs of the
/// robot, inside their two-sided 99 % χ² bounds.
#[test]
fn nees_and_nis_are_consistent_by_monte_carlo() {
    let motion = Unicycle { q: [2e-3, 2e-3, 2e-4] };
    let sensor = TwoLandmarks { at: [[4.0, 3.0], [-2.0, 5.0]], var: [0.01, 1e-3], wrap: true };
    let (runs, steps, dt, u) = (100, 50, 0.1, [1.0, 0.3]);
    let start = [0.0, 0.0, 0.5];
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let mut rng = StdRng::seed_from_u64(11);
    let (mut nees, mut nis) = ([0.0; 2], [0.0; 2]);
    for _ in 0..runs {
        // the true start drawn from the prior
        let x0 = [
            start[0] + 0.1 * gauss(&mut rng),
            start[1] + 0.1 * gauss(&mut rng),
            start[2] + 0.005f64.sqrt() * gauss(&mut rng),
        ];
        let truth = simulate(&mut rng, x0, steps, &motion, &sensor, u, dt);
        let mut ekf = FixedEkf::new(start, p0).unwrap().with_space(POSE);
        let mut ukf = FixedUkf::new(start, p0, points).unwrap().with_space(POSE);
        for (x, y) in &truth {
            ekf.predict(&motion, &u, dt).unwrap();
            ukf.predict(&motion, &u, dt).unwrap();
            nis[0] += ekf.update(&sensor, y).unwrap().nis;
            nis[1] += ukf.update(&sensor, y).unwrap().nis;
            nees[0] += nees_of(&POSE.difference(x, ekf.mean()), ekf.cov());
            nees[1] += nees_of(&POSE.difference(x, ukf.mean()), ukf.cov());
        }
    }
    let count = (runs * steps) as f64;
    for (what, sums, dof) in [("NEES", nees, 3usize), ("NIS", nis, 4)] {
        let total = runs * steps * dof;
        let lo = chi_square_quantile(total, 0.005).unwrap() / count;
        let hi = chi_square_quantile(total, 0.995).unwrap() / count;
        for (name, s) in ["EKF", "UKF"].iter().zip(sums) {
            let avg = s / count;
            println!("{name} average {what} {avg:.3}, bounds [{lo:.3}, {hi:.3}]");
            assert!(avg > lo && avg < hi, "{name} {what} {avg} outside [{lo}, {hi}]");
        }
    }
}

/// `eᵀ Σ⁻¹ e` through a Cholesky factor.
fn nees_of(e: &[f64; 3], cov: &SMat<3, 3>) -> f64 {
    let mut l = *cov;
    vesta_linalg::small::cholesky_in_place(&mut l, 3).unwrap();
    let d = vesta_linalg::small::inverse_diagonal(&l, 3);
    let mut z = *e;
    vesta_linalg::small::solve_lower_in_place(&l, &d, 3, &mut z);
    z.iter().map(|v| v * v).sum()
}

#[test]
fn sigma_point_weights_follow_their_formulas() {
    for n in 1..=6usize {
        let nf = n as f64;
        for (alpha, beta, kappa) in [(1.0, 2.0, 0.0), (1e-3, 2.0, 0.0), (0.5, 0.0, 3.0 - nf), (0.1, 2.0, 1.0)]
        {
            if nf + kappa <= 0.0 {
                continue;
            }
            let w = SigmaPoints::Merwe { alpha, beta, kappa }.weights(n).unwrap();
            let lambda = alpha * alpha * (nf + kappa) - nf;
            // n + λ = α²(n + κ) loses digits in the textbook's order for small α (vesta
            // computes α²(n + κ) directly): compare to 1e-9
            assert!((w.scale - (nf + lambda).sqrt()).abs() < 1e-9 * w.scale);
            assert!((w.mean_center - lambda / (nf + lambda)).abs() < 1e-9 * (1.0 + w.mean_center.abs()));
            assert!(
                (w.cov_center - (lambda / (nf + lambda) + 1.0 - alpha * alpha + beta)).abs()
                    < 1e-9 * (1.0 + w.cov_center.abs())
            );
            assert!((w.other - 1.0 / (2.0 * (nf + lambda))).abs() < 1e-9 * w.other);
            // the mean's weights sum to 1
            let sum = w.mean_center + 2.0 * nf * w.other;
            assert!((sum - 1.0).abs() < 1e-9 * w.mean_center.abs().max(1.0), "n {n} α {alpha}: {sum}");
        }
        // κ = 3 − n: n + κ = 3 whatever n, W₀ = (3 − n)/3 (negative past 3 states)
        let w = SigmaPoints::Julier { kappa: 3.0 - nf }.weights(n).unwrap();
        assert_eq!(
            (w.mean_center, w.cov_center, w.other, w.scale),
            ((3.0 - nf) / 3.0, (3.0 - nf) / 3.0, 1.0 / 6.0, 3f64.sqrt())
        );
    }
}

#[test]
fn bad_input_is_refused_and_the_estimate_kept() {
    fn bad<T>(r: crate::Result<T>) -> KalmanError {
        r.map(|_| ()).unwrap_err()
    }
    let param = |what: &'static str| move |e: KalmanError| matches!(e, KalmanError::InvalidParameter { what: w, .. } if w == what);
    for (points, what) in [
        (SigmaPoints::Merwe { alpha: 0.0, beta: 2.0, kappa: 0.0 }, "alpha"),
        (SigmaPoints::Merwe { alpha: 1.5, beta: 2.0, kappa: 0.0 }, "alpha"),
        (SigmaPoints::Merwe { alpha: f64::NAN, beta: 2.0, kappa: 0.0 }, "alpha"),
        (SigmaPoints::Merwe { alpha: 1e-200, beta: 2.0, kappa: 0.0 }, "alpha"),
        (SigmaPoints::Merwe { alpha: 1.0, beta: -1.0, kappa: 0.0 }, "beta"),
        (SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: -3.0 }, "kappa"),
        (SigmaPoints::Julier { kappa: f64::INFINITY }, "kappa"),
        (SigmaPoints::Julier { kappa: -3.0 }, "kappa"),
    ] {
        assert!(
            param(what)(bad(FixedUkf::new(
                [0.0; 3],
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                points
            ))),
            "{points:?}"
        );
    }
    assert!(param("max_iterations")(bad(FixedEkf::new([0.0], [[1.0]]).unwrap().with_iterations(0, 1e-6))));
    assert!(param("max_iterations")(bad(FixedEkf::new([0.0], [[1.0]]).unwrap().with_iterations(101, 1e-6))));
    assert!(param("tolerance")(bad(FixedEkf::new([0.0], [[1.0]]).unwrap().with_iterations(5, -1.0))));

    let motion = Unicycle { q: [1e-3; 3] };
    let sensor = TwoLandmarks { at: [[4.0, 3.0], [-2.0, 5.0]], var: [0.01, 1e-3], wrap: true };
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]];
    let pts = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let mut ekf = FixedEkf::new([0.0; 3], p0).unwrap().with_space(POSE);
    let mut ukf = FixedUkf::new([0.0; 3], p0, pts).unwrap().with_space(POSE);
    let nonfinite = |what: &'static str| move |e: KalmanError| matches!(e, KalmanError::Linalg(LinalgError::NonFinite { what: w, .. }) if w == what);
    let (em, ec, um, uc) = (*ekf.mean(), *ekf.cov(), *ukf.mean(), *ukf.cov());
    assert!(nonfinite("control input u")(bad(ekf.predict(&motion, &[f64::NAN, 0.0], 0.1))));
    assert!(nonfinite("time step dt")(bad(ukf.predict(&motion, &[1.0, 0.0], f64::INFINITY))));
    assert!(nonfinite("measurement y")(bad(ekf.update(&sensor, &[1.0, f64::NAN, 1.0, 0.0]))));
    assert!(nonfinite("measurement y")(bad(
        ukf.update_partial(&sensor, &[Some(1.0), None, Some(f64::NAN), None])
    )));
    // a landmark at the robot: the bearing's derivative is 0/0
    let on_top = TwoLandmarks { at: [[0.0, 0.0], [1.0, 1.0]], ..sensor };
    assert!(nonfinite("Jacobian H of the measurement model")(bad(ekf.update(&on_top, &[0.0; 4]))));
    // √x₀ at x₀ = 0: a finite value with an infinite slope (the EKF), and NaN at the
    // sigma point below 0 (the UKF)
    struct Blowup;
    impl ProcessModel<3, 2> for Blowup {
        fn f<S: Real>(&self, x: &[S; 3], _u: &[f64; 2], _dt: f64) -> [S; 3] {
            [x[0].sqrt(), x[1], x[2]]
        }
        fn noise(&self, _x: &[f64; 3], _u: &[f64; 2], _dt: f64) -> SMat<3, 3> {
            [[0.0; 3]; 3]
        }
    }
    assert!(nonfinite("process model f(x, u, dt)")(bad(ukf.predict(&Blowup, &[0.0; 2], 0.1))));
    assert!(nonfinite("Jacobian F of the process model")(bad(ekf.predict(&Blowup, &[0.0; 2], 0.1))));
    // noise covariances: NaN, asymmetric, negative variance
    struct Noisy(SMat<3, 3>);
    impl ProcessModel<3, 2> for Noisy {
        fn f<S: Real>(&self, x: &[S; 3], _u: &[f64; 2], _dt: f64) -> [S; 3] {
            *x
        }
        fn noise(&self, _x: &[f64; 3], _u: &[f64; 2], _dt: f64) -> SMat<3, 3> {
            self.0
        }
    }
    let mut q = [[0.0; 3]; 3];
    q[1][1] = f64::NAN;
    assert!(nonfinite("process noise Q")(bad(ekf.predict(&Noisy(q), &[0.0; 2], 0.1))));
    q[1][1] = 1.0;
    q[0][1] = 0.5;
    assert!(matches!(
        bad(ukf.predict(&Noisy(q), &[0.0; 2], 0.1)),
        KalmanError::Linalg(LinalgError::NotSymmetric { what: "process noise Q", row: 0, col: 1, .. })
    ));
    let q = [[0.0, 0.0, 0.0], [0.0, -1e-3, 0.0], [0.0, 0.0, 0.0]];
    assert!(matches!(
        bad(ekf.predict(&Noisy(q), &[0.0; 2], 0.1)),
        KalmanError::Estimate(vesta_estimate::EstimateError::NegativeVariance {
            what: "process noise Q",
            index: 1,
            ..
        })
    ));
    assert_eq!((*ekf.mean(), *ekf.cov(), *ukf.mean(), *ukf.cov()), (em, ec, um, uc), "nothing changed");

    // a prior that is positive semi-definite but singular: the EKF takes it, the
    // sigma points cannot be drawn from it
    let singular = [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut ukf = FixedUkf::new([0.0; 3], singular, pts).unwrap();
    assert!(matches!(
        bad(ukf.predict(&motion, &[1.0, 0.0], 0.1)),
        KalmanError::Linalg(LinalgError::NotPositiveDefinite {
            what: "covariance Σ for the sigma points",
            index: 1
        })
    ));
    let mut ekf = FixedEkf::new([0.0; 3], singular).unwrap();
    ekf.predict(&motion, &[1.0, 0.0], 0.1).unwrap();
    // an innovation covariance that is not positive definite: no noise, no spread
    struct Exact;
    impl MeasurementModel<1, 1> for Exact {
        fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] {
            [x[0] * 2.0]
        }
        fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> {
            [[0.0]]
        }
    }
    let mut e1 = FixedEkf::new([1.0], [[0.0]]).unwrap();
    assert!(matches!(
        bad(e1.update(&Exact, &[2.0])),
        KalmanError::Linalg(LinalgError::NotPositiveDefinite { what: "innovation covariance S", index: 0 })
    ));
    // nothing present: nothing changes
    let mut u1 = FixedUkf::new([1.0], [[1.0]], pts).unwrap();
    assert!(u1.update_partial(&Exact, &[None]).unwrap().is_none());
    assert_eq!(u1.mean(), &[1.0]);
}

/// The extended and unscented smoothers on a linear model are the linear
/// [`crate::rts_smooth`] over the linear [`crate::filter`] (faer, an independent route).
#[test]
fn on_linear_models_the_nonlinear_smoothers_are_the_linear_smoother() {
    use crate::{KalmanFilter, LinearSystem, Observation};
    use vesta_linalg::faer::Col;
    for seed in 0..5u64 {
        let sys = crate::tests::random_system(seed);
        let model = Linear(sys);
        let mut rng = StdRng::seed_from_u64(seed + 77);
        let (m0, p0) = random_prior(&mut rng);
        let obs: Vec<[Option<f64>; 2]> = (0..60)
            .map(|k| {
                let y = [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)];
                match k % 5 {
                    3 => [None, Some(y[1])],
                    4 => [None, None],
                    _ => [Some(y[0]), Some(y[1])],
                }
            })
            .collect();
        let lin = LinearSystem::new(
            vesta_linalg::small::to_faer(sys.a()).as_ref(),
            None,
            vesta_linalg::small::to_faer(sys.c()).as_ref(),
            vesta_linalg::small::to_faer(sys.process_cov()).as_ref(),
            vesta_linalg::small::to_faer(sys.measurement_cov()).as_ref(),
        )
        .unwrap();
        let prior = vesta_estimate::Gaussian::new(
            Col::from_fn(4, |i| m0[i]).as_ref(),
            vesta_linalg::small::to_faer(&p0).as_ref(),
        )
        .unwrap();
        let lobs: Vec<Observation> = obs.iter().map(|y| Observation::Partial(y.to_vec())).collect();
        let lrun = crate::filter(KalmanFilter::new(&prior), |_| &lin, |_| None, &lobs).unwrap();
        let lsmooth = crate::rts_smooth(&lrun, |_| &lin).unwrap();
        let ekf_run = filter(FixedEkf::new(m0, p0).unwrap(), &model, &model, |_| [], 0.1, &obs).unwrap();
        let points = SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 0.0 };
        let ukf_run =
            filter(FixedUkf::new(m0, p0, points).unwrap(), &model, &model, |_| [], 0.1, &obs).unwrap();
        for (name, run, tol) in [("EKF", &ekf_run, 1e-11), ("UKF", &ukf_run, 1e-9)] {
            assert!(
                (run.log_likelihood - lrun.log_likelihood).abs() < tol * (1.0 + lrun.log_likelihood.abs())
            );
            let smooth = rts_smooth(run, &Vector).unwrap();
            for (k, (s, l)) in smooth.iter().zip(&lsmooth).enumerate() {
                let lm: SVec<4> = std::array::from_fn(|i| l.mean[i]);
                let lc: SMat<4, 4> = vesta_linalg::small::from_faer(l.cov.as_ref()).unwrap();
                assert!(
                    rel_diff(&s.mean, &lm) < tol,
                    "{name} seed {seed} step {k}: {:e}",
                    rel_diff(&s.mean, &lm)
                );
                assert!(rel_diff_mat(&s.cov, &lc) < tol, "{name} seed {seed} step {k}");
            }
        }
    }
}

/// On the robot the smoothers know more than the filters: a smaller position error over
/// seeded runs, and the heading still wrapped.
#[test]
fn the_smoothers_improve_on_the_filters_for_the_robot() {
    let motion = Unicycle { q: [2e-3, 2e-3, 2e-4] };
    let sensor = TwoLandmarks { at: [[4.0, 3.0], [-2.0, 5.0]], var: [0.05, 1e-3], wrap: true };
    let (dt, u) = (0.1, [1.0, 0.5]);
    let start = [0.0, 0.0, 2.5];
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let mut rng = StdRng::seed_from_u64(5);
    let mut sq = [0.0f64; 4]; // EKF filtered, smoothed; UKF filtered, smoothed
    for _ in 0..20 {
        let truth = simulate(&mut rng, start, 80, &motion, &sensor, u, dt);
        // the filter's step k measures the state after k predictions; the first is the prior
        let (states, obs): (Vec<[f64; 3]>, Vec<[Option<f64>; 4]>) =
            std::iter::once((start, [None; 4])).chain(truth.iter().map(|(x, y)| (*x, y.map(Some)))).unzip();
        let ekf =
            filter(FixedEkf::new(start, p0).unwrap().with_space(POSE), &motion, &sensor, |_| u, dt, &obs)
                .unwrap();
        let ukf = filter(
            FixedUkf::new(start, p0, points).unwrap().with_space(POSE),
            &motion,
            &sensor,
            |_| u,
            dt,
            &obs,
        )
        .unwrap();
        for (i, run) in [&ekf, &ukf].into_iter().enumerate() {
            let smooth = rts_smooth(run, &POSE).unwrap();
            for (k, x) in states.iter().enumerate() {
                let e = |m: &SVec<3>| (m[0] - x[0]).powi(2) + (m[1] - x[1]).powi(2);
                sq[2 * i] += e(&run.filtered[k].mean);
                sq[2 * i + 1] += e(&smooth[k].mean);
                assert!(smooth[k].mean[2] > -PI && smooth[k].mean[2] <= PI);
            }
        }
    }
    println!(
        "squared position error, filtered vs smoothed: EKF {:.3} vs {:.3}, UKF {:.3} vs {:.3}",
        sq[0], sq[1], sq[2], sq[3]
    );
    assert!(sq[1] < 0.8 * sq[0] && sq[3] < 0.8 * sq[2], "{sq:?}");
}

#[test]
fn sequences_refuse_bad_runs() {
    let model = Linear(crate::tests::random_system(1));
    let p0 = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let ekf = FixedEkf::new([0.0; 4], p0).unwrap();
    assert!(matches!(filter(ekf, &model, &model, |_| [], 0.1, &[]), Err(KalmanError::Sequence { .. })));
    let obs = [[Some(0.1), None], [None, Some(0.2)], [Some(0.0), Some(0.0)]];
    let mut run = filter(ekf, &model, &model, |_| [], 0.1, &obs).unwrap();
    assert_eq!((run.filtered.len(), run.predicted.len(), run.cross.len()), (3, 3, 2));
    run.cross.pop();
    assert!(matches!(rts_smooth(&run, &Vector), Err(KalmanError::Sequence { .. })));
    let mut run = filter(ekf, &model, &model, |_| [], 0.1, &obs).unwrap();
    run.predicted[1].cov[2][1] = f64::NAN;
    assert!(matches!(
        rts_smooth(&run, &Vector),
        Err(KalmanError::Linalg(LinalgError::NonFinite { what: "predicted", row: 2, col: 1 }))
    ));
    let mut run = filter(ekf, &model, &model, |_| [], 0.1, &obs).unwrap();
    run.predicted[2].cov = [[0.0; 4]; 4];
    assert!(matches!(
        rts_smooth(&run, &Vector),
        Err(KalmanError::Linalg(LinalgError::NotPositiveDefinite {
            what: "predicted covariance Σ_{k+1|k}",
            index: 0
        }))
    ));
}

/// A linear system of any size on the general path, written on a generic scalar (its
/// Jacobians come by dual numbers).
struct DynLinear {
    a: vesta_linalg::faer::Mat<f64>,
    c: vesta_linalg::faer::Mat<f64>,
    q: vesta_linalg::faer::Mat<f64>,
    r: vesta_linalg::faer::Mat<f64>,
}

fn mat_vec<S: Real>(m: &vesta_linalg::faer::Mat<f64>, x: &[S]) -> Vec<S> {
    (0..m.nrows())
        .map(|i| {
            let mut acc = S::from_f64(0.0);
            for (j, xj) in x.iter().enumerate() {
                acc += *xj * m[(i, j)];
            }
            acc
        })
        .collect()
}

impl DynProcessModel for DynLinear {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn f<S: Real>(&self, x: &[S], _u: &[f64], _dt: f64) -> Vec<S> {
        mat_vec(&self.a, x)
    }
    fn noise(&self, _x: &[f64], _u: &[f64], _dt: f64) -> vesta_linalg::faer::Mat<f64> {
        self.q.clone()
    }
}

impl DynMeasurementModel for DynLinear {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn measurement_dim(&self) -> usize {
        self.c.nrows()
    }
    fn h<S: Real>(&self, x: &[S]) -> Vec<S> {
        mat_vec(&self.c, x)
    }
    fn noise(&self, _x: &[f64]) -> vesta_linalg::faer::Mat<f64> {
        self.r.clone()
    }
}

#[test]
fn the_general_path_is_the_linear_filter_on_a_linear_model_of_any_size() {
    use crate::{KalmanFilter, LinearSystem};
    use vesta_linalg::faer::{Col, Mat};
    let (n, m) = (7, 3);
    let mut rng = StdRng::seed_from_u64(99);
    let mut draw = || rng.random_range(-1.0..1.0);
    let a = Mat::from_fn(n, n, |_, _| draw());
    let a = &a * (0.95 / a.norm_l2());
    let c = Mat::from_fn(m, n, |_, _| draw());
    let g = Mat::from_fn(n, n, |_, _| draw());
    let mut q = &g * g.transpose() * 0.01;
    vesta_linalg::symmetrize(q.as_mut()).unwrap();
    let r = Mat::from_fn(m, m, |i, j| if i == j { 0.05 } else { 0.0 });
    let sys = LinearSystem::new(a.as_ref(), None, c.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    let model = DynLinear { a, c, q, r };
    let prior = vesta_estimate::Gaussian::new(
        Col::from_fn(n, |i| 0.1 * i as f64).as_ref(),
        Mat::identity(n, n).as_ref(),
    )
    .unwrap();
    let mut kf = KalmanFilter::new(&prior);
    let mut ekf = Ekf::new(&prior);
    let mut ukf = Ukf::new(&prior, SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 0.0 }).unwrap();
    let mut worst = [0.0f64; 2];
    for step in 0..50 {
        let y: Vec<Option<f64>> = (0..m).map(|i| (step % 3 != 0 || i == 1).then(&mut draw)).collect();
        let a = kf.update_partial(&sys, &y).unwrap().unwrap();
        let b = ekf.update_partial(&model, &y).unwrap().unwrap();
        let c = ukf.update_partial(&model, &y).unwrap().unwrap();
        assert_eq!((&a.present, a.dim()), (&b.present, b.dim()));
        assert!((a.log_likelihood() - b.log_likelihood()).abs() < 1e-10 * (1.0 + a.log_likelihood().abs()));
        assert!((a.log_likelihood() - c.log_likelihood()).abs() < 1e-8 * (1.0 + a.log_likelihood().abs()));
        kf.predict(&sys, None).unwrap();
        ekf.predict(&model, None, 0.1).unwrap();
        ukf.predict(&model, None, 0.1).unwrap();
        let scale = 1.0 + kf.cov().norm_max();
        worst[0] =
            worst[0].max((ekf.mean() - kf.mean()).norm_max()).max((ekf.cov() - kf.cov()).norm_max() / scale);
        worst[1] =
            worst[1].max((ukf.mean() - kf.mean()).norm_max()).max((ukf.cov() - kf.cov()).norm_max() / scale);
    }
    println!(
        "7 states, 3 measurements, 50 steps: general EKF within {:.1e}, UKF within {:.1e}",
        worst[0], worst[1]
    );
    assert!(worst[0] < 1e-12 && worst[1] < 1e-10, "{worst:?}");
}

#[test]
fn the_general_path_gives_the_fixed_paths_answers_on_the_robot() {
    use vesta_linalg::faer::{Col, Mat};
    let motion = super::Unicycle { noise_density: [2e-3, 2e-3, 2e-4] };
    let sensor = super::RangeBearing::<2, 4>::new([[4.0, 3.0], [-2.0, 5.0]], 0.01, 1e-3).unwrap();
    let (dmotion, dsensor) = (AsDyn::<_, 3, 2>::new(motion), AsDyn::<_, 3, 4>::new(sensor));
    let pose = DynAngles::new(vec![false, false, true]);
    let start = [0.0, 0.0, 3.0];
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
    let prior = vesta_estimate::Gaussian::new(
        Col::from_fn(3, |i| start[i]).as_ref(),
        Mat::from_fn(3, 3, |i, j| p0[i][j]).as_ref(),
    )
    .unwrap();
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let mut fe = FixedEkf::new(start, p0).unwrap().with_space(POSE);
    let mut fu = FixedUkf::new(start, p0, points).unwrap().with_space(POSE);
    let mut ge = Ekf::new(&prior).with_space(pose.clone()).unwrap().with_iterations(1, 0.0).unwrap();
    let mut gu = Ukf::new(&prior, points).unwrap().with_space(pose).unwrap();
    let mut rng = StdRng::seed_from_u64(4);
    let truth = simulate(
        &mut rng,
        start,
        80,
        &Unicycle { q: [2e-3, 2e-3, 2e-4] },
        &TwoLandmarks { at: [[4.0, 3.0], [-2.0, 5.0]], var: [0.01, 1e-3], wrap: true },
        [1.0, 0.5],
        0.1,
    );
    let mut worst = 0.0f64;
    for (_, y) in &truth {
        let u = Col::from_fn(2, |i| [1.0, 0.5][i]);
        fe.predict(&motion, &[1.0, 0.5], 0.1).unwrap();
        fu.predict(&motion, &[1.0, 0.5], 0.1).unwrap();
        ge.predict(&dmotion, Some(u.as_ref()), 0.1).unwrap();
        gu.predict(&dmotion, Some(u.as_ref()), 0.1).unwrap();
        let a = fe.update(&sensor, y).unwrap();
        fu.update(&sensor, y).unwrap();
        let b = ge.update(&dsensor, Col::from_fn(4, |i| y[i]).as_ref()).unwrap();
        gu.update(&dsensor, Col::from_fn(4, |i| y[i]).as_ref()).unwrap();
        assert!((a.nis - b.nis).abs() < 1e-9 * (1.0 + a.nis));
        for i in 0..3 {
            worst = worst
                .max(wrap_angle(fe.mean()[i] - ge.mean()[i]).abs())
                .max(wrap_angle(fu.mean()[i] - gu.mean()[i]).abs());
            for j in 0..3 {
                worst = worst
                    .max((fe.cov()[i][j] - ge.cov()[(i, j)]).abs())
                    .max((fu.cov()[i][j] - gu.cov()[(i, j)]).abs());
            }
        }
    }
    println!("robot, 80 steps: general and fixed paths within {worst:.1e}");
    assert!(worst < 1e-12, "{worst:e}");
}

#[test]
fn the_general_path_refuses_models_of_the_wrong_shape() {
    use vesta_linalg::faer::{Col, Mat, col};
    fn bad<T>(r: crate::Result<T>) -> KalmanError {
        r.map(|_| ()).unwrap_err()
    }
    let dim = |what: &'static str| move |e: KalmanError| matches!(e, KalmanError::Linalg(LinalgError::DimensionMismatch { what: w, .. }) if w == what);
    /// A 3-state model that returns what it is told to.
    struct Shapes {
        out: usize,
        jac: Option<(usize, usize)>,
        q: usize,
        n: usize,
    }
    impl DynProcessModel for Shapes {
        fn state_dim(&self) -> usize {
            self.n
        }
        fn f<S: Real>(&self, x: &[S], _u: &[f64], _dt: f64) -> Vec<S> {
            (0..self.out).map(|i| x[i % x.len()]).collect()
        }
        fn noise(&self, _x: &[f64], _u: &[f64], _dt: f64) -> Mat<f64> {
            Mat::identity(self.q, self.q)
        }
        fn jacobian(&self, _x: &[f64], _u: &[f64], _dt: f64) -> Option<Mat<f64>> {
            self.jac.map(|(r, c)| Mat::zeros(r, c))
        }
    }
    let prior = vesta_estimate::Gaussian::standard(3);
    let mut ekf = Ekf::new(&prior);
    let mut ukf = Ukf::new(&prior, SigmaPoints::Julier { kappa: 0.0 }).unwrap();
    let ok = Shapes { out: 3, jac: None, q: 3, n: 3 };
    ekf.predict(&ok, None, 1.0).unwrap();
    ukf.predict(&ok, None, 1.0).unwrap();
    let (m0, c0) = (ekf.mean().to_owned(), ekf.cov().to_owned());
    assert!(dim("rows of the Jacobian F")(bad(ekf.predict(&Shapes { jac: Some((2, 3)), ..ok }, None, 1.0))));
    assert!(dim("columns of the Jacobian F")(bad(ekf.predict(
        &Shapes { jac: Some((3, 4)), ..ok },
        None,
        1.0
    ))));
    assert!(dim("length of f(x, u, dt)")(bad(ekf.predict(&Shapes { out: 4, ..ok }, None, 1.0))));
    assert!(dim("length of f(x, u, dt)")(bad(ukf.predict(&Shapes { out: 2, ..ok }, None, 1.0))));
    assert!(dim("rows of Q")(bad(ekf.predict(&Shapes { q: 2, ..ok }, None, 1.0))));
    assert!(dim("state of the process model")(bad(ukf.predict(&Shapes { n: 4, ..ok }, None, 1.0))));
    assert!(dim("control input u")(bad(ekf.predict(&ok, Some(col![1.0].as_ref()), 1.0))));
    assert_eq!((ekf.mean().to_owned(), ekf.cov().to_owned()), (m0, c0), "nothing changed");
    // measurements: a wrong length, and models of the wrong shape
    let sensor = DynLinear {
        a: Mat::identity(3, 3),
        c: Mat::from_fn(2, 3, |i, j| f64::from(u8::from(i == j))),
        q: Mat::identity(3, 3),
        r: Mat::identity(2, 2),
    };
    assert!(dim("measurement y")(bad(ekf.update(&sensor, Col::zeros(3).as_ref()))));
    assert!(dim("measurement y")(bad(ukf.update_partial(&sensor, &[Some(1.0)]))));
    let wrong_r = DynLinear { r: Mat::identity(3, 3), ..sensor };
    assert!(dim("rows of R")(bad(ekf.update(&wrong_r, Col::zeros(2).as_ref()))));
    let nan = DynLinear { r: Mat::from_fn(2, 2, |i, j| if i == j { f64::NAN } else { 0.0 }), ..wrong_r };
    assert!(matches!(
        bad(ukf.update(&nan, Col::zeros(2).as_ref())),
        KalmanError::Linalg(LinalgError::NonFinite { what: "measurement noise R", .. })
    ));
    // a covariance that is not positive definite: no sigma points
    let singular =
        vesta_estimate::Gaussian::new(Col::zeros(2).as_ref(), Mat::from_fn(2, 2, |_, _| 1.0).as_ref())
            .unwrap();
    let mut u2 = Ukf::new(&singular, SigmaPoints::Julier { kappa: 1.0 }).unwrap();
    let two = DynLinear {
        a: Mat::identity(2, 2),
        c: Mat::identity(2, 2),
        q: Mat::identity(2, 2),
        r: Mat::identity(2, 2),
    };
    assert!(matches!(
        bad(u2.predict(&two, None, 1.0)),
        KalmanError::Linalg(LinalgError::NotPositiveDefinite {
            what: "covariance Σ for the sigma points",
            index: 1
        })
    ));
}

/// `y = x + v`, `v ~ N(0, r)`.
struct Direct1(f64);

impl MeasurementModel<1, 1> for Direct1 {
    fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] {
        *x
    }
    fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> {
        [[self.0]]
    }
}

/// Found in review: `Σ − K S Kᵀ` of a wide prior and a precise measurement came back as a
/// negative variance, `Ok`; and Julier's `κ < 0` an indefinite predicted covariance. The
/// Joseph form through the sigma points' linearisation (the default) gets the first right,
/// as the EKF's does; the conditioning form reports it, the estimate kept.
#[test]
fn the_ukf_never_returns_a_covariance_that_is_not_positive_definite() {
    use vesta_estimate::CovarianceForm;
    let points = SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 2.0 };
    let (p0, r) = (7e9, 1e-6);
    // the exact posterior variance: 1 / (1/P + 1/R)
    let exact = 1.0 / (1.0 / p0 + 1.0 / r);
    let mut ukf = FixedUkf::new([0.0], [[p0]], points).unwrap();
    ukf.update(&Direct1(r), &[1.0]).unwrap();
    assert!((ukf.cov()[0][0] - exact).abs() < 1e-6 * exact, "Joseph: {} vs {exact}", ukf.cov()[0][0]);
    let mut plain = FixedUkf::new([0.0], [[p0]], points).unwrap().with_form(CovarianceForm::Conditioning);
    let outcome = plain.update(&Direct1(r), &[1.0]);
    println!(
        "P = {p0:e}, R = {r:e}: Joseph {:e}, conditioning form {:?}",
        ukf.cov()[0][0],
        outcome.as_ref().map(|_| plain.cov()[0][0])
    );
    // the difference loses the answer to cancellation: badly off, or refused
    match outcome {
        Ok(_) => assert!(
            plain.cov()[0][0] > 0.0 && (plain.cov()[0][0] - exact).abs() > 0.1 * exact,
            "the conditioning form was expected to lose this one: {}",
            plain.cov()[0][0]
        ),
        Err(e) => {
            assert!(
                matches!(
                    e,
                    KalmanError::Linalg(LinalgError::NotPositiveDefinite {
                        what: "posterior covariance",
                        ..
                    })
                ),
                "{e}"
            );
            assert_eq!(plain.cov(), &[[p0]], "the estimate is kept");
        }
    }
    let mut ekf = FixedEkf::new([0.0], [[p0]]).unwrap();
    ekf.update(&Direct1(r), &[1.0]).unwrap();
    assert!((ekf.cov()[0][0] - exact).abs() < 1e-6 * exact, "EKF Joseph: {}", ekf.cov()[0][0]);
    // the general path too
    let prior = vesta_estimate::Gaussian::new(
        vesta_linalg::faer::col![0.0].as_ref(),
        vesta_linalg::faer::mat![[p0]].as_ref(),
    )
    .unwrap();
    let sensor = AsDyn::<_, 1, 1>::new(Direct1(r));
    let mut g = Ukf::new(&prior, points).unwrap();
    g.update(&sensor, vesta_linalg::faer::col![1.0].as_ref()).unwrap();
    assert!((g.cov()[(0, 0)] - exact).abs() < 1e-6 * exact, "general Joseph: {}", g.cov()[(0, 0)]);
    let mut gp = Ukf::new(&prior, points).unwrap().with_form(CovarianceForm::Conditioning);
    if gp.update(&sensor, vesta_linalg::faer::col![1.0].as_ref()).is_ok() {
        assert!(gp.cov()[(0, 0)] > 0.0);
    }
    // κ = −0.9 (n + κ = 0.1 > 0 is allowed): x + 5x³ from N(0.5, 1) has a negative
    // unscented variance
    struct Cubic;
    impl ProcessModel<1, 0> for Cubic {
        fn f<S: Real>(&self, x: &[S; 1], _u: &[f64; 0], _dt: f64) -> [S; 1] {
            [x[0] + x[0] * x[0] * x[0] * 5.0]
        }
        fn noise(&self, _x: &[f64; 1], _u: &[f64; 0], _dt: f64) -> SMat<1, 1> {
            [[0.0]]
        }
    }
    let mut j = FixedUkf::new([0.5], [[1.0]], SigmaPoints::Julier { kappa: -0.9 }).unwrap();
    assert!(matches!(
        j.predict(&Cubic, &[], 1.0),
        Err(KalmanError::Linalg(LinalgError::NotPositiveDefinite { what: "predicted covariance", .. }))
    ));
    assert_eq!((j.mean(), j.cov()), (&[0.5], &[[1.0]]));
}

/// Found in review: with Merwe's α = 0.5 (W₀ = −3) and a heading of variance 3, the
/// circular mean pointed the other way. About the centre, with the chart mean when the
/// resultant turns away, the heading stays where it is.
#[test]
fn a_wide_heading_keeps_its_mean_under_a_negative_centre_weight() {
    struct Still;
    impl ProcessModel<1, 0> for Still {
        fn f<S: Real>(&self, x: &[S; 1], _u: &[f64; 0], _dt: f64) -> [S; 1] {
            *x
        }
        fn noise(&self, _x: &[f64; 1], _u: &[f64; 0], _dt: f64) -> SMat<1, 1> {
            [[0.0]]
        }
    }
    /// A compass: the heading, wrapped.
    struct Compass;
    const ONE_ANGLE: Angles<1> = Angles::new([true]);
    impl MeasurementModel<1, 1> for Compass {
        fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] {
            *x
        }
        fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> {
            [[0.01]]
        }
        fn residual(&self, y: &[f64; 1], p: &[f64; 1]) -> [f64; 1] {
            ONE_ANGLE.difference(y, p)
        }
        fn mean(&self, p: &WeightedPoints<'_, 1>) -> [f64; 1] {
            ONE_ANGLE.mean(p)
        }
    }
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    assert_eq!(points.weights(1).unwrap().mean_center, -3.0);
    let mut ukf = FixedUkf::new([0.3], [[3.0]], points).unwrap().with_space(ONE_ANGLE);
    ukf.predict(&Still, &[], 1.0).unwrap();
    assert!((ukf.mean()[0] - 0.3).abs() < 1e-12, "mean {}", ukf.mean()[0]);
    assert!((ukf.cov()[0][0] - 3.0).abs() < 1e-9, "variance {}", ukf.cov()[0][0]);
    let inn = ukf.update(&Compass, &[0.3]).unwrap();
    assert!(inn.residual[0].abs() < 1e-12 && (ukf.mean()[0] - 0.3).abs() < 1e-12, "{:?}", inn.residual);
    // the same through a weighted-points call: W₀ = −3, four points at ±1.5 rad
    let others = [[0.3 + 1.5], [0.3 + 1.5], [0.3 - 1.5], [0.3 - 1.5]];
    let mean = ONE_ANGLE.mean(&WeightedPoints::new(&[0.3], &others, -3.0, 1.0));
    assert!((mean[0] - 0.3).abs() < 1e-12, "{mean:?}");
    // a spread past π wraps: refused
    let mut wide = FixedUkf::new([0.0], [[20.0]], SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 2.0 })
        .unwrap()
        .with_space(ONE_ANGLE);
    assert!(matches!(wide.predict(&Still, &[], 1.0), Err(KalmanError::SigmaPointsWrap { index: 0, .. })));
}

/// Found in review: a small α (a large negative W₀) cancelled the digits of a large mean.
#[test]
fn a_small_alpha_keeps_a_large_mean() {
    let mean = [1e6, -2e6, 3e6];
    let cov = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    struct Still3;
    impl ProcessModel<3, 0> for Still3 {
        fn f<S: Real>(&self, x: &[S; 3], _u: &[f64; 0], _dt: f64) -> [S; 3] {
            *x
        }
        fn noise(&self, _x: &[f64; 3], _u: &[f64; 0], _dt: f64) -> SMat<3, 3> {
            [[0.0; 3]; 3]
        }
    }
    for alpha in [1e-3, 1e-4, 1e-6] {
        let mut ukf = FixedUkf::new(mean, cov, SigmaPoints::Merwe { alpha, beta: 2.0, kappa: 0.0 }).unwrap();
        ukf.predict(&Still3, &[], 1.0).unwrap();
        for i in 0..3 {
            assert!((ukf.mean()[i] - mean[i]).abs() < 1e-9 * 1e6, "α {alpha}: {:?}", ukf.mean());
        }
    }
}

/// Found in review: the iterated EKF stopped at a tolerance of prior deviations, 37
/// posterior deviations from the mode when the measurement is precise.
#[test]
fn the_iterated_ekf_stops_in_posterior_deviations() {
    struct Cube;
    impl MeasurementModel<1, 1> for Cube {
        fn h<S: Real>(&self, x: &[S; 1]) -> [S; 1] {
            [x[0] * x[0] * x[0]]
        }
        fn noise(&self, _x: &[f64; 1]) -> SMat<1, 1> {
            [[1e-6]]
        }
    }
    let (mu, p, r, y) = (1.0, 1.0, 1e-6, 8.0);
    let g = |x: f64| (x - mu) / p - 3.0 * x * x * (y - x * x * x) / r;
    let (mut lo, mut hi) = (1.5, 2.5);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let mode = 0.5 * (lo + hi);
    let mut ekf = FixedEkf::new([mu], [[p]]).unwrap().with_iterations(100, 0.1).unwrap();
    ekf.update(&Cube, &[y]).unwrap();
    let sd = ekf.cov()[0][0].sqrt();
    assert!(
        (ekf.mean()[0] - mode).abs() < sd,
        "{} vs {mode}: {} sd",
        ekf.mean()[0],
        (ekf.mean()[0] - mode) / sd
    );
}

/// Found in review: a constant at a singular point (√0, asin 1) gave NaN derivatives, 0 · ∞.
#[test]
fn constants_have_zero_derivatives_everywhere() {
    type D = Dual<2>;
    let x = D::variable(0.3, 0);
    for (name, c) in [
        ("sqrt 0", D::from_f64(0.0).sqrt()),
        ("asin 1", D::from_f64(1.0).asin()),
        ("acos 1", D::from_f64(1.0).acos()),
        ("ln 0", D::from_f64(0.0).ln()),
        ("powf 0^0.5", D::from_f64(0.0).powf(0.5)),
        ("hypot 0 0", D::from_f64(0.0).hypot(D::from_f64(0.0))),
        ("atan2 0 0", D::from_f64(0.0).atan2(D::from_f64(0.0))),
    ] {
        assert_eq!(c.du, [0.0, 0.0], "{name}");
    }
    // x + √k · y with k = 0: the Jacobian is [1, 0]
    let (_, j) = jacobian(|v: &[D; 2]| [v[0] + D::from_f64(0.0).sqrt() * v[1]], &[0.3, 0.7]);
    assert_eq!(j, [[1.0, 0.0]]);
    assert_eq!(x.powi(i32::MIN).du[1], 0.0, "no overflow in n − 1");
}

/// Found in review: a user's manifold returning vectors of the wrong length panicked.
#[test]
fn a_manifold_of_the_wrong_length_is_an_error() {
    struct Short;
    impl DynManifold for Short {
        fn difference(&self, a: &[f64], b: &[f64]) -> Vec<f64> {
            DynVector.difference(&a[1..], &b[1..])
        }
        fn add(&self, x: &[f64], dx: &[f64]) -> Vec<f64> {
            DynVector.add(x, dx)
        }
    }
    #[derive(Debug)]
    struct Long;
    impl DynManifold for Long {
        fn difference(&self, a: &[f64], b: &[f64]) -> Vec<f64> {
            DynVector.difference(a, b)
        }
        fn add(&self, x: &[f64], dx: &[f64]) -> Vec<f64> {
            let mut v = DynVector.add(x, dx);
            v.push(0.0);
            v
        }
    }
    let prior = vesta_estimate::Gaussian::standard(2);
    let model = DynLinear {
        a: vesta_linalg::faer::Mat::identity(2, 2),
        c: vesta_linalg::faer::Mat::identity(2, 2),
        q: vesta_linalg::faer::Mat::identity(2, 2),
        r: vesta_linalg::faer::Mat::identity(2, 2),
    };
    let dim = |e: KalmanError| matches!(e, KalmanError::Linalg(LinalgError::DimensionMismatch { .. }));
    let mut u = Ukf::new(&prior, SigmaPoints::Julier { kappa: 1.0 }).unwrap().with_space(Short).unwrap();
    assert!(dim(u.predict(&model, None, 1.0).unwrap_err()));
    assert!(dim(u.update(&model, vesta_linalg::faer::col![0.0, 0.0].as_ref()).unwrap_err()));
    assert!(dim(Ekf::new(&prior).with_space(Long).unwrap_err()));
    assert!(DynVector.mean(&[], &[]).is_empty() && DynAngles::new(vec![true]).mean(&[], &[]).is_empty());
}

#[test]
fn filters_start_from_a_gaussian_as_fixed_kalman_does() {
    let g = vesta_estimate::Gaussian::new(
        vesta_linalg::faer::col![1.0, 2.0].as_ref(),
        vesta_linalg::faer::mat![[2.0, 0.5], [0.5, 1.0]].as_ref(),
    )
    .unwrap();
    let e = FixedEkf::<2>::from_gaussian(&g).unwrap();
    let u = FixedUkf::<2>::from_gaussian(&g, SigmaPoints::Julier { kappa: 1.0 }).unwrap();
    assert_eq!((e.mean(), e.cov()), (&[1.0, 2.0], &[[2.0, 0.5], [0.5, 1.0]]));
    assert_eq!((u.mean(), u.cov()), (e.mean(), e.cov()));
    assert!(matches!(
        FixedEkf::<3>::from_gaussian(&g),
        Err(KalmanError::Linalg(LinalgError::DimensionMismatch { expected: 3, got: 2, .. }))
    ));
}

/// The general path's sequences and smoother: the linear filter and smoother on a linear
/// model of 5 states, and the fixed path's on the robot.
#[test]
fn the_general_smoothers_are_the_linear_and_the_fixed_ones() {
    use crate::{KalmanFilter, LinearSystem, Observation};
    use vesta_linalg::faer::{Col, Mat};
    let (n, m) = (5, 2);
    let mut rng = StdRng::seed_from_u64(12);
    let mut draw = || rng.random_range(-1.0..1.0);
    let a: Mat<f64> = Mat::from_fn(n, n, |_, _| draw());
    let a: Mat<f64> = &a * (0.9 / a.norm_l2());
    let c: Mat<f64> = Mat::from_fn(m, n, |_, _| draw());
    let q = Mat::from_fn(n, n, |i, j| if i == j { 0.05 } else { 0.0 });
    let r = Mat::from_fn(m, m, |i, j| if i == j { 0.1 } else { 0.0 });
    let sys = LinearSystem::new(a.as_ref(), None, c.as_ref(), q.as_ref(), r.as_ref()).unwrap();
    let model = DynLinear { a, c, q, r };
    let prior = vesta_estimate::Gaussian::standard(n);
    let obs: Vec<Observation> = (0..40)
        .map(|k| match k % 7 {
            3 => Observation::Missing,
            5 => Observation::Partial(vec![None, Some(draw())]),
            _ => Observation::Full(Col::from_fn(m, |_| draw())),
        })
        .collect();
    let lrun = crate::filter(KalmanFilter::new(&prior), |_| &sys, |_| None, &obs).unwrap();
    let lsmooth = crate::rts_smooth(&lrun, |_| &sys).unwrap();
    let e = filter_dyn(Ekf::new(&prior), &model, &model, |_| None, 0.1, &obs).unwrap();
    let u = filter_dyn(
        Ukf::new(&prior, SigmaPoints::Merwe { alpha: 1.0, beta: 2.0, kappa: 0.0 }).unwrap(),
        &model,
        &model,
        |_| None,
        0.1,
        &obs,
    )
    .unwrap();
    for (name, run, tol) in [("EKF", &e, 1e-12), ("UKF", &u, 1e-10)] {
        assert!(
            (run.run.log_likelihood - lrun.log_likelihood).abs() < tol * (1.0 + lrun.log_likelihood.abs())
        );
        let s = rts_smooth_dyn(run, &DynVector).unwrap();
        for (k, (a, b)) in s.iter().zip(&lsmooth).enumerate() {
            let d = (&a.mean - &b.mean).norm_max().max((&a.cov - &b.cov).norm_max());
            assert!(d < tol, "{name} step {k}: {d:e}");
        }
    }
    // the robot, through AsDyn, against the fixed path
    let motion = super::Unicycle { noise_density: [2e-3, 2e-3, 2e-4] };
    let sensor = super::RangeBearing::<2, 4>::new([[4.0, 3.0], [-2.0, 5.0]], 0.01, 1e-3).unwrap();
    let start = [0.0, 0.0, 2.8];
    let p0 = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
    let mut rng = StdRng::seed_from_u64(8);
    let truth = simulate(
        &mut rng,
        start,
        60,
        &Unicycle { q: [2e-3, 2e-3, 2e-4] },
        &TwoLandmarks { at: [[4.0, 3.0], [-2.0, 5.0]], var: [0.01, 1e-3], wrap: true },
        [1.0, 0.5],
        0.1,
    );
    let fobs: Vec<[Option<f64>; 4]> = truth.iter().map(|(_, y)| y.map(Some)).collect();
    let gobs: Vec<Observation> =
        truth.iter().map(|(_, y)| Observation::Full(Col::from_fn(4, |i| y[i]))).collect();
    let points = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };
    let fixed = filter(
        FixedUkf::new(start, p0, points).unwrap().with_space(POSE),
        &motion,
        &sensor,
        |_| [1.0, 0.5],
        0.1,
        &fobs,
    )
    .unwrap();
    let fs = rts_smooth(&fixed, &POSE).unwrap();
    let gprior = vesta_estimate::Gaussian::new(
        Col::from_fn(3, |i| start[i]).as_ref(),
        Mat::from_fn(3, 3, |i, j| p0[i][j]).as_ref(),
    )
    .unwrap();
    let pose = DynAngles::new(vec![false, false, true]);
    let g = filter_dyn(
        Ukf::new(&gprior, points).unwrap().with_space(pose.clone()).unwrap(),
        &AsDyn::<_, 3, 2>::new(motion),
        &AsDyn::<_, 3, 4>::new(sensor),
        |_| Some(Col::from_fn(2, |i| [1.0, 0.5][i])),
        0.1,
        &gobs,
    )
    .unwrap();
    let gs = rts_smooth_dyn(&g, &pose).unwrap();
    let mut worst = 0.0f64;
    for (a, b) in fs.iter().zip(&gs) {
        for i in 0..3 {
            worst = worst.max(wrap_angle(a.mean[i] - b.mean[i]).abs());
            for j in 0..3 {
                worst = worst.max((a.cov[i][j] - b.cov[(i, j)]).abs());
            }
        }
    }
    assert!(worst < 1e-12, "general vs fixed smoother: {worst:e}");
    // a broken run is refused
    let mut bad = g.clone();
    bad.cross.pop();
    assert!(matches!(rts_smooth_dyn(&bad, &pose), Err(KalmanError::Sequence { .. })));
    assert!(matches!(
        filter_dyn(
            Ekf::new(&gprior),
            &AsDyn::<_, 3, 2>::new(motion),
            &AsDyn::<_, 3, 4>::new(sensor),
            |_| None,
            0.1,
            &[]
        ),
        Err(KalmanError::Sequence { .. })
    ));
}

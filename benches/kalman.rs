//! vesta-kalman on the peer kit's scenario (`kalman_cv_100k`): a 2-D constant-velocity
//! target, dt 0.1, q 0.5, r 0.25, 100,000 steps, update with `y_0` first, then predict
//! and update; the measurements simulated here with a seeded generator (the kit's are
//! numpy draws of the same model). Throughput is in filter steps. Plus a 64-state,
//! 16-measurement system on the general path.

use criterion::{Criterion, Throughput, criterion_group};
use rand::SeedableRng;
use rand::rngs::StdRng;
use std::hint::black_box;
use vesta_estimate::Gaussian;
use vesta_kalman::{ConstantVelocity, FixedKalman, FixedSystem, KalmanFilter, LinearSystem};
use vesta_linalg::faer::{Col, Mat};
use vesta_linalg::small;

/// The kit's model (`kalman_model` in `make_inputs.py`).
fn kit_system() -> LinearSystem {
    LinearSystem::constant_velocity(&ConstantVelocity::default()).expect("valid model")
}

/// The whole scenario on the fixed-size path: update with `y_0`, then predict and update.
fn run_fixed(sys: &FixedSystem<4, 2, 0>, ys: &[[f64; 2]]) -> [f64; 4] {
    let mut kf = FixedKalman::new([0.0, 0.0, 1.0, 0.5], small::identity()).expect("valid prior");
    let mut acc = [0.0; 4];
    for (k, y) in ys.iter().enumerate() {
        if k > 0 {
            kf.predict(sys, &[]).expect("finite");
        }
        kf.update(sys, y).expect("SPD innovation");
        for i in 0..4 {
            acc[i] += kf.mean()[i];
        }
    }
    acc
}

fn kalman(c: &mut Criterion) {
    let sys = kit_system();
    let prior =
        Gaussian::new((Col::from_fn(4, |i| [0.0, 0.0, 1.0, 0.5][i])).as_ref(), Mat::identity(4, 4).as_ref())
            .expect("SPD");
    let sim = sys.simulate(&prior, 100_000, |_| None, &mut StdRng::seed_from_u64(20240602)).expect("valid");
    let ys: Vec<[f64; 2]> = sim.measurements.iter().map(|y| [y[0], y[1]]).collect();
    let fixed = FixedSystem::<4, 2, 0>::try_from(&sys).expect("4 states, 2 measurements");

    let mut g = c.benchmark_group("kalman_cv_100k");
    g.throughput(Throughput::Elements(ys.len() as u64));
    g.sample_size(20);
    g.bench_function("fixed_joseph", |b| b.iter(|| run_fixed(black_box(&fixed), black_box(&ys))));
    g.throughput(Throughput::Elements(10_000));
    g.bench_function("general_joseph_first_10k", |b| {
        b.iter(|| {
            let mut kf = KalmanFilter::new(&prior);
            for (k, y) in sim.measurements[..10_000].iter().enumerate() {
                if k > 0 {
                    kf.predict(&sys, None).expect("valid");
                }
                kf.update(&sys, black_box(y.as_ref())).expect("SPD");
            }
            kf.mean()[0]
        });
    });
    g.finish();

    // 64 states, 16 measurements: a chain of 32 constant-velocity axes, every fourth
    // position measured, on the general path
    let (n, m) = (64, 16);
    let dt = 0.05;
    let a = Mat::from_fn(n, n, |i, j| {
        if i == j {
            1.0
        } else if j == i + 1 && i % 2 == 0 {
            dt
        } else {
            0.0
        }
    });
    let cm = Mat::from_fn(m, n, |i, j| if j == 4 * i { 1.0 } else { 0.0 });
    let sw = Mat::from_fn(n, n, |i, j| if i == j { 1e-3 } else { 0.0 });
    let sv = Mat::from_fn(m, m, |i, j| if i == j { 0.1 } else { 0.0 });
    let big = LinearSystem::new(a.as_ref(), None, cm.as_ref(), sw.as_ref(), sv.as_ref()).expect("valid");
    let prior = Gaussian::new(Col::zeros(n).as_ref(), Mat::identity(n, n).as_ref()).expect("SPD");
    let sim = big.simulate(&prior, 200, |_| None, &mut StdRng::seed_from_u64(64)).expect("valid");
    let mut g = c.benchmark_group("kalman_n64_m16");
    g.throughput(Throughput::Elements(sim.measurements.len() as u64));
    g.sample_size(10);
    g.bench_function("general_joseph", |b| {
        b.iter(|| {
            let mut kf = KalmanFilter::new(&prior);
            for y in &sim.measurements {
                kf.predict(&big, None).expect("valid");
                kf.update(&big, black_box(y.as_ref())).expect("SPD");
            }
            kf.mean()[0]
        });
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = kalman
}

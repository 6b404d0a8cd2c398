//! The extended and unscented filters (`vesta_kalman::nonlinear`) on issue #15's robot: a
//! unicycle (3 states, speed and turn-rate input, dt 0.1) measured by range and bearing
//! to 2 landmarks (4 components), the scenario of `tests/fixtures/nonlinear_robot.csv`
//! (landmarks (−2, 3) and (3, −2), noise densities 1e-3, 1e-3, 2e-4, variances 0.01 and
//! 1e-3, Merwe's sigma points α 0.5, β 2, κ 0). One step is a prediction and an update
//! with the 4 components; throughput is in steps. `benches/peers/nonlinear_peers.py` times
//! filterpy's `ExtendedKalmanFilter` and `UnscentedKalmanFilter` on the same scenario.
//!
//! The path and measurements are simulated here with a seeded generator (1,000 steps,
//! driving circles so the heading crosses ±π).

use criterion::{BatchSize, Criterion, Throughput, criterion_group};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use std::hint::black_box;
use vesta_kalman::Gaussian;
use vesta_kalman::faer::{Col, Mat};
use vesta_kalman::nonlinear::{
    AsDyn, DynAngles, Ekf, FixedEkf, FixedUkf, MeasurementModel, ProcessModel, RangeBearing, SigmaPoints,
    Ukf, Unicycle, wrap_angle,
};

const STEPS: usize = 1000;
const DT: f64 = 0.1;
const X0: [f64; 3] = [0.0, 0.0, std::f64::consts::PI - 0.5];
const P0: [[f64; 3]; 3] = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.005]];
const POINTS: SigmaPoints = SigmaPoints::Merwe { alpha: 0.5, beta: 2.0, kappa: 0.0 };

fn models() -> (Unicycle, RangeBearing<2, 4>) {
    let sensor = RangeBearing::new([[-2.0, 3.0], [3.0, -2.0]], 0.01, 1e-3).expect("valid sensor");
    (Unicycle { noise_density: [1e-3, 1e-3, 2e-4] }, sensor)
}

/// Inputs and measurements of `STEPS` steps.
fn scenario() -> Vec<([f64; 2], [f64; 4])> {
    let (motion, sensor) = models();
    let mut rng = StdRng::seed_from_u64(15);
    let mut gauss = || -> f64 { StandardNormal.sample(&mut rng) };
    let mut x = X0;
    (0..STEPS)
        .map(|k| {
            let u = [1.0 + 0.2 * (0.05 * k as f64).sin(), 0.4];
            x = motion.f(&x, &u, DT);
            for (v, q) in x.iter_mut().zip(motion.noise_density) {
                *v += (q * DT).sqrt() * gauss();
            }
            x[2] = wrap_angle(x[2]);
            let mut z = sensor.h(&x);
            for (i, v) in z.iter_mut().enumerate() {
                *v += if i % 2 == 0 { 0.1 } else { 1e-3f64.sqrt() } * gauss();
            }
            z[1] = wrap_angle(z[1]);
            z[3] = wrap_angle(z[3]);
            (u, z)
        })
        .collect()
}

fn nonlinear(c: &mut Criterion) {
    let (motion, sensor) = models();
    let data = scenario();
    let mut g = c.benchmark_group("nonlinear_robot_3x4");
    g.throughput(Throughput::Elements(STEPS as u64));
    g.bench_function("fixed_ekf_step", |b| {
        b.iter_batched(
            || FixedEkf::new(X0, P0).expect("valid prior").with_space(Unicycle::POSE),
            |mut ekf| {
                for (u, z) in &data {
                    ekf.predict(&motion, u, DT).expect("predicts");
                    black_box(ekf.update(&sensor, z).expect("updates"));
                }
                ekf
            },
            BatchSize::SmallInput,
        );
    });
    g.bench_function("fixed_ukf_step", |b| {
        b.iter_batched(
            || FixedUkf::new(X0, P0, POINTS).expect("valid prior").with_space(Unicycle::POSE),
            |mut ukf| {
                for (u, z) in &data {
                    ukf.predict(&motion, u, DT).expect("predicts");
                    black_box(ukf.update(&sensor, z).expect("updates"));
                }
                ukf
            },
            BatchSize::SmallInput,
        );
    });
    g.bench_function("fixed_iekf3_step", |b| {
        b.iter_batched(
            || {
                FixedEkf::new(X0, P0)
                    .and_then(|f| f.with_iterations(3, 0.0))
                    .expect("valid prior")
                    .with_space(Unicycle::POSE)
            },
            |mut ekf| {
                for (u, z) in &data {
                    ekf.predict(&motion, u, DT).expect("predicts");
                    black_box(ekf.update(&sensor, z).expect("updates"));
                }
                ekf
            },
            BatchSize::SmallInput,
        );
    });
    // the general path (faer, sizes at run time) on the same models through AsDyn, the
    // data as faer vectors
    let (dm, ds) = (AsDyn::<_, 3, 2>::new(motion), AsDyn::<_, 3, 4>::new(sensor));
    let cols: Vec<(Col<f64>, Col<f64>)> =
        data.iter().map(|(u, z)| (Col::from_fn(2, |i| u[i]), Col::from_fn(4, |i| z[i]))).collect();
    let prior =
        Gaussian::new(Col::from_fn(3, |i| X0[i]).as_ref(), Mat::from_fn(3, 3, |i, j| P0[i][j]).as_ref())
            .expect("valid prior");
    let pose = DynAngles::new(vec![false, false, true]);
    g.bench_function("general_ekf_step", |b| {
        b.iter_batched(
            || Ekf::new(&prior).with_space(pose.clone()).expect("a valid manifold"),
            |mut ekf| {
                for (u, z) in &cols {
                    ekf.predict(&dm, Some(u.as_ref()), DT).expect("predicts");
                    black_box(ekf.update(&ds, z.as_ref()).expect("updates"));
                }
                ekf
            },
            BatchSize::SmallInput,
        );
    });
    g.bench_function("general_ukf_step", |b| {
        b.iter_batched(
            || Ukf::new(&prior, POINTS).and_then(|f| f.with_space(pose.clone())).expect("valid prior"),
            |mut ukf| {
                for (u, z) in &cols {
                    ukf.predict(&dm, Some(u.as_ref()), DT).expect("predicts");
                    black_box(ukf.update(&ds, z.as_ref()).expect("updates"));
                }
                ukf
            },
            BatchSize::SmallInput,
        );
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default();
    targets = nonlinear
}

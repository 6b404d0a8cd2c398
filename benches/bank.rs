//! The filter bank (`KalmanBank`) on issue #16's scenarios: the peer kit's 2-D
//! constant-velocity model (4 states, 2 position measurements, dt 0.1, q 0.5, r 0.25,
//! the Joseph form), 10,000 filters x 1,000 steps and 100 filters x 100,000 steps.
//! Throughput is in filter-steps (one update and one prediction of one filter), so
//! criterion's "elem/s" is filter-steps per second and its time per iteration divided by
//! the count is the time per filter-step. Beside each: `FixedKalman` looped over the
//! filters on the same data, and the bank on rayon's threads (the `_2threads` names; the
//! machine has two cores), and the bank's dense kernel on the same kinematic model
//! (`bank_run_dense_kernel`). `benches/peers/bank_peers.py` times simdkalman and a
//! vectorised numpy filter on the same scenario.
//!
//! The measurements are made here with a seeded generator: each target moves at a
//! constant velocity (drawn per filter), measured with noise of variance 0.25.

use criterion::{BatchSize, Criterion, Throughput, criterion_group};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use std::hint::black_box;
use vesta_kalman::small::{self, SVec};
use vesta_kalman::{ConstantVelocity, FixedKalman, FixedSystem, KalmanBank, LinearSystem};

type Sys = FixedSystem<4, 2, 0>;

fn kit_system() -> Sys {
    let sys = LinearSystem::constant_velocity(&ConstantVelocity::default()).expect("valid model");
    Sys::try_from(&sys).expect("4 states, 2 measurements")
}

/// `steps × filters` measurements, step-major (`ys[t * filters + i]`).
fn measurements(filters: usize, steps: usize, seed: u64) -> Vec<SVec<2>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.5).expect("σ = 0.5");
    let speed = Normal::new(0.0, 1.0).expect("σ = 1");
    let v: Vec<[f64; 2]> = (0..filters).map(|_| [speed.sample(&mut rng), speed.sample(&mut rng)]).collect();
    let mut ys = Vec::with_capacity(filters * steps);
    for t in 0..steps {
        let time = t as f64 * 0.1;
        for vi in &v {
            ys.push([vi[0] * time + noise.sample(&mut rng), vi[1] * time + noise.sample(&mut rng)]);
        }
    }
    ys
}

fn prior() -> FixedKalman<4, 2, 0> {
    FixedKalman::new([0.0; 4], small::identity()).expect("valid prior")
}

fn bank_of(sys: &Sys, filters: usize) -> KalmanBank<4, 2, 0> {
    let mut bank = KalmanBank::shared(sys);
    for _ in 0..filters {
        bank.push(&prior()).expect("same form");
    }
    bank
}

/// `FixedKalman` looped over the filters, step by step (update, then predict).
fn fixed_loop(sys: &Sys, filters: &mut [FixedKalman<4, 2, 0>], ys: &[SVec<2>]) -> f64 {
    let n = filters.len();
    for step in ys.chunks_exact(n) {
        for (kf, y) in filters.iter_mut().zip(step) {
            kf.update(sys, y).expect("SPD innovation");
            kf.predict(sys, &[]).expect("finite");
        }
    }
    filters.iter().map(|kf| kf.mean()[0]).sum()
}

fn bank(c: &mut Criterion) {
    let sys = kit_system();
    // two threads, whatever the machine, as the `_2threads` names say
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("a pool of two threads");
    for (filters, steps, name) in
        [(10_000usize, 1_000usize, "bank_10k_filters_x1000"), (100, 100_000, "bank_100_filters_x100k")]
    {
        let ys = measurements(filters, steps, 20261218);
        let fresh = bank_of(&sys, filters);
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements((filters * steps) as u64));
        g.sample_size(10);
        g.measurement_time(std::time::Duration::from_secs(8));
        // the tracker's way: one call per step
        g.bench_function("bank_step", |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |bank| {
                    for step in ys.chunks_exact(filters) {
                        bank.step(black_box(step), None, None).expect("finite");
                    }
                },
                BatchSize::LargeInput,
            );
        });
        // offline: every step in one call, each block of filters through all of them
        g.bench_function("bank_run", |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |bank| bank.run(black_box(&ys), None, None).expect("finite"),
                BatchSize::LargeInput,
            );
        });
        // the same, with the dense kernel (the model is kinematic: `BankStructure`)
        let dense = fresh.clone().with_dense_kernel();
        g.bench_function("bank_run_dense_kernel", |b| {
            b.iter_batched_ref(
                || dense.clone(),
                |bank| bank.run(black_box(&ys), None, None).expect("finite"),
                BatchSize::LargeInput,
            );
        });
        g.bench_function("bank_par_step_2threads", |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |bank| {
                    pool.install(|| {
                        for step in ys.chunks_exact(filters) {
                            bank.par_step(black_box(step), None, None).expect("finite");
                        }
                    });
                },
                BatchSize::LargeInput,
            );
        });
        g.bench_function("bank_par_run_2threads", |b| {
            b.iter_batched_ref(
                || fresh.clone(),
                |bank| pool.install(|| bank.par_run(black_box(&ys), None, None).expect("finite")),
                BatchSize::LargeInput,
            );
        });
        g.bench_function("fixed_kalman_loop", |b| {
            b.iter_batched_ref(
                || vec![prior(); filters],
                |kfs| fixed_loop(&sys, kfs, black_box(&ys)),
                BatchSize::LargeInput,
            );
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500));
    targets = bank
}

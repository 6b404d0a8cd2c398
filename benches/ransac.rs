//! vesta-ransac on the peer kit's case (`ransac_line_10k`): 10,000 2-D points, 4,000 on
//! `y = 0.7 x + 3` (noise σ = 0.05 in y, x uniform in [−10, 10]) and 6,000 outliers
//! uniform in [−10, 10] × [−10, 20], shuffled, built here the same way with a seeded
//! generator; 1,000 fixed iterations, threshold 0.15, and the final refit (as
//! `skimage.measure.ransac` refits). Throughput is in trials. Plus a plane in 100,000
//! 3-D points.

use criterion::{Criterion, Throughput, criterion_group};
use glam::{DVec2, DVec3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::hint::black_box;
use vesta_ransac::{LineEstimator, PlaneEstimator, RansacParams, Scoring, ransac};

/// The kit's point set, regenerated (`make_ransac` in `make_inputs.py`).
fn line_points() -> Vec<DVec2> {
    let mut rng = StdRng::seed_from_u64(20240601);
    let noise = Normal::new(0.0, 0.05).expect("σ > 0");
    let mut pts: Vec<DVec2> = (0..4000)
        .map(|_| {
            let x = rng.random_range(-10.0..10.0);
            DVec2::new(x, 0.7 * x + 3.0 + noise.sample(&mut rng))
        })
        .collect();
    pts.extend((0..6000).map(|_| DVec2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..20.0))));
    for i in (1..pts.len()).rev() {
        pts.swap(i, rng.random_range(0..=i));
    }
    pts
}

/// 40,000 points on the plane `z = 0.1 x − 0.2 y + 1` (noise σ = 0.01) and 60,000
/// uniform in [−5, 5]³.
fn plane_points() -> Vec<DVec3> {
    let mut rng = StdRng::seed_from_u64(3);
    let noise = Normal::new(0.0, 0.01).expect("σ > 0");
    let mut pts: Vec<DVec3> = (0..40_000)
        .map(|_| {
            let (x, y) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            DVec3::new(x, y, 0.1 * x - 0.2 * y + 1.0 + noise.sample(&mut rng))
        })
        .collect();
    pts.extend((0..60_000).map(|_| {
        DVec3::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0))
    }));
    pts
}

fn bench(c: &mut Criterion) {
    let pts = line_points();
    let mut g = c.benchmark_group("ransac_line_10k");
    g.throughput(Throughput::Elements(1000));
    g.sample_size(30);
    let params = RansacParams::new(0.15, 1000).with_refit(true);
    g.bench_function("fixed_1000_refit", |b| {
        b.iter(|| {
            ransac(&LineEstimator, black_box(&pts), &params, &mut StdRng::seed_from_u64(0)).expect("valid")
        });
    });
    let msac = params.with_scoring(Scoring::Msac);
    g.bench_function("fixed_1000_msac_refit", |b| {
        b.iter(|| {
            ransac(&LineEstimator, black_box(&pts), &msac, &mut StdRng::seed_from_u64(0)).expect("valid")
        });
    });
    g.finish();
    // adaptive termination: as many trials as N(0.99, w, 2) asks (about 26 here)
    let mut g = c.benchmark_group("ransac_line_10k_adaptive");
    g.sample_size(30);
    let adaptive = params.with_confidence(0.99);
    g.bench_function("adaptive_0.99_refit", |b| {
        b.iter(|| {
            ransac(&LineEstimator, black_box(&pts), &adaptive, &mut StdRng::seed_from_u64(0)).expect("valid")
        });
    });
    g.finish();

    let pts = plane_points();
    let mut g = c.benchmark_group("ransac_plane_100k");
    g.throughput(Throughput::Elements(1000));
    g.sample_size(10);
    let params = RansacParams::new(0.03, 1000).with_refit(true);
    g.bench_function("fixed_1000_refit", |b| {
        b.iter(|| {
            ransac(&PlaneEstimator, black_box(&pts), &params, &mut StdRng::seed_from_u64(0)).expect("valid")
        });
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}

//! vesta-estimate on the peer kit's case (`condexp_n4_m1000`): a state of n = 4 observed
//! through m = 1000 stacked scalar measurements `Y = H X + e`, `e ~ N(0, 0.5 I)`, built
//! here the same way (seeded). The dense route conditions on the prebuilt joint (the
//! kit hands scipy the prebuilt `Σyy` too); the information form starts from the prior.

use criterion::{Criterion, criterion_group};
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use std::hint::black_box;
use vesta_estimate::{Gaussian, InformationEstimator, JointGaussian};
use vesta_linalg::faer::{Col, Mat};

/// The kit's construction: `Σxx = G Gᵀ + n I`, `H` standard normal, `μx` standard
/// normal, `x = μx + chol(Σxx) z`, `y = H x + √0.5 e`.
fn case() -> (Gaussian, Mat<f64>, Col<f64>) {
    let (n, m) = (4, 1000);
    let mut rng = StdRng::seed_from_u64(20240603);
    let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
    let g = Mat::from_fn(n, n, |_, _| draw());
    let mut sxx = &g * g.transpose() + Mat::<f64>::identity(n, n) * n as f64;
    vesta_linalg::symmetrize(sxx.as_mut()).expect("square");
    let h = Mat::from_fn(m, n, |_, _| draw());
    let prior =
        Gaussian::new((Col::from_fn(n, |_| draw())).as_ref(), sxx.as_ref()).expect("SPD by construction");
    let mut rng = StdRng::seed_from_u64(7);
    let x = prior.sample(&mut rng);
    let hx = &h * &x;
    let y = Col::from_fn(m, |i| {
        let e: f64 = StandardNormal.sample(&mut rng);
        hx[i] + 0.5f64.sqrt() * e
    });
    (prior, h, y)
}

fn estimate(c: &mut Criterion) {
    let (prior, h, y) = case();
    let m = h.nrows();
    let ree = Mat::from_fn(m, m, |i, j| if i == j { 0.5 } else { 0.0 });
    let joint = JointGaussian::from_linear(&prior, h.as_ref(), ree.as_ref()).expect("valid");
    let mut g = c.benchmark_group("condexp_n4_m1000");
    g.bench_function("dense_condition_cholesky", |b| {
        b.iter(|| joint.condition(black_box(y.as_ref())).expect("SPD"));
    });
    let variances = vec![0.5; m];
    g.bench_function("information_form", |b| {
        b.iter(|| {
            let mut est = InformationEstimator::new(&prior).expect("SPD prior");
            est.add_independent(h.as_ref(), &variances, black_box(y.as_ref())).expect("valid");
            est.estimate().expect("SPD")
        });
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = estimate
}

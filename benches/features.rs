//! vesta-features at 1080p and 4K, single-threaded (the `_2threads` groups on rayon's
//! threads), against what `../shared/peers/bench.sh`
//! times: `cv2.GaussianBlur(3x3)`, `cv2.Sobel` x2 + `cv2.magnitude`,
//! `cv2.cornerHarris(blockSize=3, ksize=3, k=0.04, BORDER_CONSTANT)`, and
//! scikit-image's `corner_harris(sigma=1)` + `corner_peaks`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use std::hint::black_box;
use vesta_benches::{SIZES, camera, resize_bilinear};
use vesta_conv::{Border, Image, ImageView};
use vesta_features::{
    Corner, CornerParams, HarrisParams, Refinement, Smoothing, Window, detect_corners, gradient_magnitude,
    gradient_magnitude_into, harris_response, smooth_into,
};

fn features(c: &mut Criterion) {
    let cam = camera();
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.04 };
    let gauss1 = HarrisParams::default();
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        let mut out = Image::zeros(rows, cols);
        let px = Throughput::Elements((rows * cols) as u64);
        let mut g = c.benchmark_group("smooth_gaussian3_zeropad");
        g.throughput(px.clone());
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                smooth_into(black_box(&img), Smoothing::Gaussian3, Border::Zero, &mut out).expect("valid");
            });
        });
        g.finish();
        let mut g = c.benchmark_group("sobel_magnitude_zeropad");
        g.throughput(px.clone());
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| gradient_magnitude_into(black_box(&img), Border::Zero, &mut out).expect("valid"));
        });
        g.finish();
        // the allocating call beside its _into twin (each pixel written once, no zero-fill)
        let mut g = c.benchmark_group("sobel_magnitude_zeropad_alloc");
        g.throughput(px.clone());
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| gradient_magnitude(black_box(&img), Border::Zero).expect("valid"));
        });
        g.finish();
        // the same on rayon's threads (bitwise identical, tests/par.rs)
        let mut g = c.benchmark_group("sobel_magnitude_zeropad_2threads");
        g.throughput(px.clone());
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                vesta_features::par::gradient_magnitude_into(black_box(&img), Border::Zero, &mut out)
                    .expect("valid");
            });
        });
        g.finish();
        for (name, params) in [("harris_box3_zeropad", box3), ("harris_gauss1_zeropad", gauss1)] {
            let mut g = c.benchmark_group(name);
            g.throughput(px.clone());
            g.bench_function(BenchmarkId::from_parameter(label), |b| {
                b.iter(|| harris_response(black_box(&img), &params, Border::Zero).expect("valid"));
            });
            g.finish();
        }
        let mut g = c.benchmark_group("harris_box3_zeropad_2threads");
        g.throughput(px.clone());
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| {
                vesta_features::par::harris_response(black_box(&img), &box3, Border::Zero).expect("valid")
            });
        });
        g.finish();
        // the full detection: Harris (Gaussian σ = 1 window, as skimage) + selection with
        // a minimum distance of 5 px and a 1 % quality level (as corner_peaks(md5, tr.01))
        // the parabola refinement, the cheap one, as corner_peaks has none
        let params =
            CornerParams { harris: gauss1, refinement: Refinement::Parabola, ..CornerParams::default() };
        type Detect = fn(ImageView<'_>, &CornerParams, Border) -> vesta_features::Result<Vec<Corner>>;
        let detects: [(&str, Detect); 2] = [
            ("corners_harris_gauss1", |i, p, b| detect_corners(i, p, b)),
            ("corners_harris_gauss1_2threads", |i, p, b| vesta_features::par::detect_corners(i, p, b)),
        ];
        for (name, detect) in detects {
            let mut g = c.benchmark_group(name);
            g.throughput(px.clone());
            g.sample_size(15);
            g.bench_function(BenchmarkId::from_parameter(label), |b| {
                b.iter(|| detect(black_box(img.view()), &params, Border::Zero).expect("valid"));
            });
            g.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = features
}

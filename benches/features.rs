//! vesta-features at 1080p and 4K, single-threaded (the `_2threads` groups on rayon's
//! threads), against what `../shared/peers/bench.sh`
//! times: `cv2.GaussianBlur(3x3)`, `cv2.Sobel` x2 + `cv2.magnitude`,
//! `cv2.cornerHarris(blockSize=3, ksize=3, k=0.04, BORDER_CONSTANT)`, and
//! scikit-image's `corner_harris(sigma=1)` + `corner_peaks`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use std::hint::black_box;
use vesta_benches::{SIZES, camera, resize_bilinear};
use vesta_conv::{Border, Image, ImageView, Pyramid};
use vesta_features::{
    Corner, CornerParams, HarrisParams, Refinement, Smoothing, TrackParams, Window, detect_corners,
    gradient_magnitude, gradient_magnitude_into, harris_response, smooth_into, track_features,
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

/// Pyramidal Lucas–Kanade (issue #17's scenario): the 1,000 strongest corners of the
/// 1080p photograph tracked into a copy moved by (1.3, −2.7) px (bilinear resampling),
/// 21 × 21 windows, 3 levels, OpenCV's other defaults; throughput in points. The
/// pyramids are built outside the loop (`track_1000_corners`) and inside it
/// (`_with_pyramids`, as `cv2.calcOpticalFlowPyrLK` given two images).
/// `benches/peers/track_peers.py` times OpenCV on the same scenario.
fn track(c: &mut Criterion) {
    let prev = resize_bilinear(&camera(), 1080, 1920);
    let next = Image::from_fn(1080, 1920, |r, col| {
        vesta_conv::sample_bilinear(prev.view(), (r as f64 - 1.3).max(0.0), (col as f64 + 2.7).min(1919.0))
            .unwrap_or(0.0)
    });
    let params = CornerParams::default().with_max_corners(1000).with_min_distance(10.0);
    let corners = detect_corners(&prev, &params, Border::Reflect101).expect("valid");
    let (pp, np) = (
        Pyramid::build(prev.view(), 3, Border::Reflect101).expect("valid"),
        Pyramid::build(next.view(), 3, Border::Reflect101).expect("valid"),
    );
    let lk = TrackParams::default();
    let mut g = c.benchmark_group("track_1000_corners");
    g.throughput(Throughput::Elements(corners.len() as u64));
    g.bench_function(BenchmarkId::from_parameter("1080p"), |b| {
        b.iter(|| track_features(&pp, &np, black_box(&corners), None, &lk).expect("valid"));
    });
    g.finish();
    let mut g = c.benchmark_group("track_1000_corners_with_pyramids");
    g.throughput(Throughput::Elements(corners.len() as u64));
    g.bench_function(BenchmarkId::from_parameter("1080p"), |b| {
        b.iter(|| {
            let pp = Pyramid::build(prev.view(), 3, Border::Reflect101).expect("valid");
            let np = Pyramid::build(next.view(), 3, Border::Reflect101).expect("valid");
            track_features(&pp, &np, black_box(&corners), None, &lk).expect("valid")
        });
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = features, track
}

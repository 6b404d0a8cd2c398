//! vesta-conv: the operations that `../shared/peers/bench.sh` times in OpenCV and scipy,
//! on the same inputs (the camera photograph at 1080p and 4K), single-threaded, plus the
//! threaded path for reference.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use std::hint::black_box;
use vesta_benches::{SIZES, camera, resize_bilinear};
use vesta_conv::{
    Border, Image, Kernel, Pyramid, SeparableKernel, convolve, convolve_into, kernels, par, pyr_down,
};

/// `arange(1, 10).reshape(3, 3) / 45`: no symmetry, so a missing flip would show.
fn asym3() -> Kernel {
    Kernel::new(3, 3, (1..=9).map(|v| v as f32 / 45.0).collect()).expect("valid kernel")
}

/// A named operation writing its result into a preallocated output.
type Case = (&'static str, Box<dyn Fn(&Image, &mut Image)>);

/// An allocating call under test.
type AllocCase = Box<dyn Fn(&Image) -> Image>;

fn conv(c: &mut Criterion) {
    let cam = camera();
    let cases: Vec<Case> = vec![
        ("conv3x3_zeropad_asym", {
            let k = asym3();
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss3x3_zeropad", {
            let k = kernels::gaussian3();
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss3x3_zeropad_separable", {
            let k = kernels::gaussian3().separate().expect("rank 1");
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss_sigma2_zeropad", {
            let k = kernels::gaussian(2.0).expect("valid sigma");
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        // a rank-1 Kernel matrix: separated automatically (5x5 and up) or kept whole
        ("gauss5x5_kernel_auto", {
            let k = kernels::gaussian_with_radius(1.0, 2).expect("valid sigma").to_kernel();
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss5x5_kernel_full", {
            let k = kernels::gaussian_with_radius(1.0, 2).expect("valid sigma").to_kernel().never_separate();
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss3x5_kernel_full", {
            let k = SeparableKernel::new(vec![0.25, 0.5, 0.25], vec![0.1, 0.2, 0.4, 0.2, 0.1])
                .expect("valid")
                .to_kernel();
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss3x5_separable", {
            let k =
                SeparableKernel::new(vec![0.25, 0.5, 0.25], vec![0.1, 0.2, 0.4, 0.2, 0.1]).expect("valid");
            Box::new(move |i, o| convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
        ("gauss_sigma2_zeropad_2threads", {
            let k = kernels::gaussian(2.0).expect("valid sigma");
            Box::new(move |i, o| par::convolve_into(i, &k, Border::Zero, o).expect("valid"))
        }),
    ];
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        let mut out = Image::zeros(rows, cols);
        for (name, run) in &cases {
            let mut g = c.benchmark_group(*name);
            g.throughput(Throughput::Elements((rows * cols) as u64));
            g.bench_function(BenchmarkId::from_parameter(label), |b| {
                b.iter(|| run(black_box(&img), &mut out));
            });
            g.finish();
        }
        // the allocating calls beside their _into twins above (each pixel written once)
        let alloc: [(&str, AllocCase); 3] = [
            ("conv3x3_zeropad_asym_alloc", {
                let k = asym3();
                Box::new(move |i| convolve(i, &k, Border::Zero).expect("valid"))
            }),
            ("gauss3x3_zeropad_alloc", {
                let k = kernels::gaussian3();
                Box::new(move |i| convolve(i, &k, Border::Zero).expect("valid"))
            }),
            ("gauss_sigma2_zeropad_alloc", {
                let k = kernels::gaussian(2.0).expect("valid sigma");
                Box::new(move |i| convolve(i, &k, Border::Zero).expect("valid"))
            }),
        ];
        for (name, run) in &alloc {
            let mut g = c.benchmark_group(*name);
            g.throughput(Throughput::Elements((rows * cols) as u64));
            g.bench_function(BenchmarkId::from_parameter(label), |b| {
                b.iter(|| run(black_box(&img)));
            });
            g.finish();
        }
    }
}

/// Gaussian pyramids (`pyr_down`, `Pyramid::build` with 3 levels above the image, as
/// `cv2.buildOpticalFlowPyramid(maxLevel = 3)` builds its images), Reflect101 as OpenCV's
/// default; throughput in input pixels. `benches/peers/pyramid_peers.py` times
/// `cv2.pyrDown` and `cv2.buildOpticalFlowPyramid` on the kit's same images.
fn pyramid(c: &mut Criterion) {
    let cam = camera();
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        let mut g = c.benchmark_group("pyr_down");
        g.throughput(Throughput::Elements((rows * cols) as u64));
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| pyr_down(black_box(img.view()), Border::Reflect101).expect("valid"));
        });
        g.finish();
        let mut g = c.benchmark_group("pyramid_3_levels");
        g.throughput(Throughput::Elements((rows * cols) as u64));
        g.bench_function(BenchmarkId::from_parameter(label), |b| {
            b.iter(|| Pyramid::build(black_box(img.view()), 3, Border::Reflect101).expect("valid"));
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = conv, pyramid
}

//! 8-bit input (issue #14): each of the kit's image operations on the kit's 8-bit
//! photograph (`camera_<size>_u8.png`: the `f32` image rounded to bytes), read directly
//! (`bytes_<op>/direct`) and converted first with `Image::from_luma8`
//! (`bytes_<op>/convert_first`), the same bits. `benches/peers/u8_peers.py` times
//! OpenCV's calls on the same `CV_8U` images.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use std::hint::black_box;
use vesta_benches::{SIZES, byte_pairs, camera, resize_bilinear};

fn byte_groups(c: &mut Criterion) {
    let cam = camera();
    for (label, rows, cols) in SIZES {
        let bytes = resize_bilinear(&cam, rows, cols).to_luma8();
        for p in byte_pairs() {
            let mut g = c.benchmark_group(format!("bytes_{}", p.name));
            g.throughput(Throughput::Elements((rows * cols) as u64));
            g.bench_function(BenchmarkId::new("direct", label), |b| b.iter(|| (p.direct)(black_box(&bytes))));
            g.bench_function(BenchmarkId::new("convert_first", label), |b| {
                b.iter(|| (p.convert_first)(black_box(&bytes)));
            });
            g.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = byte_groups
}

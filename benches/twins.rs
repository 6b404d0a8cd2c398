//! Every allocating call of `vesta-conv` and `vesta-features` beside its `_into` twin
//! (issue #14), at 1080p and 4K on the kit's inputs: group `twin_<operation>`, functions
//! `alloc/<size>` and `into/<size>`. Criterion times the two one after the other;
//! `cargo run --release -p vesta-benches --example twins` interleaves them, which the
//! ratios in `benches/README.md` come from.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use std::hint::black_box;
use vesta_benches::{SIZES, camera, resize_bilinear, twins};
use vesta_conv::Image;

fn twin_groups(c: &mut Criterion) {
    let cam = camera();
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        for t in twins() {
            let mut outs: Vec<Image> = (0..t.outputs).map(|_| Image::zeros(rows, cols)).collect();
            let mut g = c.benchmark_group(format!("twin_{}", t.name));
            g.throughput(Throughput::Elements((rows * cols) as u64));
            g.bench_function(BenchmarkId::new("alloc", label), |b| b.iter(|| (t.alloc)(black_box(&img))));
            g.bench_function(BenchmarkId::new("into", label), |b| {
                b.iter(|| (t.into)(black_box(&img), &mut outs));
            });
            g.finish();
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = twin_groups
}

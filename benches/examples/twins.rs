//! Each allocating call against its `_into` twin, interleaved (issue #14's "at most 5 %
//! more"): the two are timed in alternating rounds on the same input, so that the
//! machine's drift (large on shared 2-vCPU hosts) falls on both alike. Per round, a few
//! calls of each (the order swapped every round); the table gives the median per-call
//! time of each and the median of the per-round ratios.
//!
//! `cargo run --release -p vesta-benches --example twins [-- FILTER [ROUNDS]]`

use std::time::Instant;
use vesta_benches::{SIZES, camera, resize_bilinear, twins};
use vesta_conv::Image;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let filter = args.next().unwrap_or_default();
    let rounds: usize = args.next().map_or(30, |r| r.parse().expect("ROUNDS is a count"));
    let cam = camera();
    println!("| operation | size | allocating | `_into` | ratio (median of {rounds} rounds) |");
    println!("|---|---|---|---|---|");
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        for t in twins().into_iter().filter(|t| t.name.contains(filter.as_str())) {
            let mut outs: Vec<Image> = (0..t.outputs).map(|_| Image::zeros(rows, cols)).collect();
            // calls per round: about 20 ms of each
            let start = Instant::now();
            (t.into)(&img, &mut outs);
            (t.alloc)(&img);
            let calls = ((0.02 / (start.elapsed().as_secs_f64() / 2.0)) as usize).clamp(1, 50);
            let (mut ta, mut ti, mut ratio) = (vec![], vec![], vec![]);
            for r in 0..rounds + 2 {
                let mut time = |alloc: bool| {
                    let s = Instant::now();
                    for _ in 0..calls {
                        if alloc { (t.alloc)(&img) } else { (t.into)(&img, &mut outs) }
                    }
                    s.elapsed().as_secs_f64() / calls as f64
                };
                let (a, i) = if r % 2 == 0 {
                    let a = time(true);
                    (a, time(false))
                } else {
                    let i = time(false);
                    (time(true), i)
                };
                if r >= 2 {
                    // the first two rounds warm caches and the allocator
                    ta.push(a);
                    ti.push(i);
                    ratio.push(a / i);
                }
            }
            println!(
                "| {} | {label} | {:.3} ms | {:.3} ms | **{:.3}** |",
                t.name,
                median(&mut ta) * 1e3,
                median(&mut ti) * 1e3,
                median(&mut ratio)
            );
        }
    }
}

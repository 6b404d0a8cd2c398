//! Two forms of each image operation timed in alternating rounds on the same input, so
//! that the machine's drift (large on shared 2-vCPU hosts) falls on both alike:
//! - `twins`: each allocating call against its `_into` twin (issue #14: "at most 5 %
//!   more"); the ratio is allocating / `_into`;
//! - `threads`: each single-threaded call against its threaded twin (`par`, feature
//!   `rayon`; issue #14: "≥ 1.85x on 2 cores at 4K"); the ratio is one thread / all.
//!   Beside it, in the same rounds, the machine's own ceiling for that operation: two
//!   single-threaded copies run at once on two threads, `2 · t(one) / t(two copies)`
//!   (what two independent jobs would gain; on a shared VM it can be well below 2).
//! - `threads_into`: the same with the `_into` forms, so that what fresh memory costs the
//!   allocating calls (page faults, which threads take in turn) is left out.
//! - `bytes`: each operation on an 8-bit image read directly (`ImageView<'_, u8>`)
//!   against the same call on the image converted to `f32` beforehand (the conversion not
//!   counted: what reading bytes costs over reading floats); the ratio is bytes / `f32`.
//!   (Against converting first, conversion counted, criterion's `bytes_<op>` groups.)
//!
//! Per round, enough calls of each for about 20 ms, the order swapped every round, after
//! two rounds of warm-up; the table gives the median per-call time of each and the median
//! of the per-round ratios.
//!
//! `cargo run --release -p vesta-benches --example interleaved -- twins|threads|threads_into|bytes [FILTER [ROUNDS]]`

use std::time::Instant;
use vesta_benches::{SIZES, byte_pairs, camera, resize_bilinear, thread_into_pairs, thread_pairs, twins};
use vesta_conv::Image;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Times `a` and `b` (and `c`, if given) in alternating rounds: the median ms of `a` and
/// of `b`, the median of the rounds' `a / b`, and that of `2a / c`.
fn interleave(
    rounds: usize,
    mut a: impl FnMut(),
    mut b: impl FnMut(),
    mut c: Option<&mut dyn FnMut()>,
) -> (f64, f64, f64, f64) {
    let start = Instant::now();
    a();
    b();
    let calls = ((0.04 / start.elapsed().as_secs_f64()) as usize).clamp(1, 50);
    let (mut ta, mut tb, mut ratio, mut ceiling) = (vec![], vec![], vec![], vec![]);
    let time = |f: &mut dyn FnMut()| {
        let s = Instant::now();
        for _ in 0..calls {
            f();
        }
        s.elapsed().as_secs_f64() / calls as f64
    };
    for r in 0..rounds + 2 {
        let (x, y) = if r % 2 == 0 {
            let x = time(&mut a);
            (x, time(&mut b))
        } else {
            let y = time(&mut b);
            (time(&mut a), y)
        };
        let z = c.as_mut().map(|c| time(&mut **c));
        if r >= 2 {
            ta.push(x);
            tb.push(y);
            ratio.push(x / y);
            if let Some(z) = z {
                ceiling.push(2.0 * x / z);
            }
        }
    }
    let ceiling = if ceiling.is_empty() { f64::NAN } else { median(&mut ceiling) };
    (median(&mut ta) * 1e3, median(&mut tb) * 1e3, median(&mut ratio), ceiling)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "twins".into());
    let filter = args.next().unwrap_or_default();
    let rounds: usize = args.next().map_or(30, |r| r.parse().expect("ROUNDS is a count"));
    let cam = camera();
    let (a, b, r) = match mode.as_str() {
        "twins" => ("allocating", "`_into`", "allocating / `_into`"),
        "threads" | "threads_into" => {
            ("one thread", format!("{} threads", rayon::current_num_threads()).leak() as &str, "speed-up")
        }
        "bytes" => ("8-bit, read directly", "`f32` input", "bytes / `f32`"),
        other => panic!("mode is twins, threads, threads_into or bytes, not {other}"),
    };
    if !mode.starts_with("threads") {
        println!("| operation | size | {a} | {b} | {r} (median of {rounds} rounds) |");
        println!("|---|---|---|---|---|");
    } else {
        println!("| operation | size | {a} | {b} | {r} (median of {rounds} rounds) | two copies at once |");
        println!("|---|---|---|---|---|---|");
    }
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        let row = |name: &str, (x, y, q, c): (f64, f64, f64, f64)| {
            if c.is_nan() {
                println!("| {name} | {label} | {x:.3} ms | {y:.3} ms | **{q:.3}** |");
            } else {
                println!("| {name} | {label} | {x:.3} ms | {y:.3} ms | **{q:.2}x** | {c:.2}x |");
            }
        };
        if mode == "bytes" {
            let bytes = img.to_luma8();
            for p in byte_pairs().into_iter().filter(|p| p.name.contains(filter.as_str())) {
                let floats = Image::from_luma8(&bytes);
                row(p.name, interleave(rounds, || (p.direct)(&bytes), || (p.on_f32)(&floats), None));
            }
        } else if mode == "threads_into" {
            for p in thread_into_pairs().into_iter().filter(|p| p.name.contains(filter.as_str())) {
                let one = &p.one;
                let [mut o1, mut o2, mut o3, mut o4] = [0; 4].map(|_| Image::zeros(rows, cols));
                let mut copies = || {
                    std::thread::scope(|s| {
                        s.spawn(|| one(&img, &mut o3));
                        one(&img, &mut o4);
                    });
                };
                row(
                    p.name,
                    interleave(rounds, || one(&img, &mut o1), || (p.all)(&img, &mut o2), Some(&mut copies)),
                );
            }
        } else if mode == "twins" {
            for t in twins().into_iter().filter(|t| t.name.contains(filter.as_str())) {
                let mut outs: Vec<Image> = (0..t.outputs).map(|_| Image::zeros(rows, cols)).collect();
                row(t.name, interleave(rounds, || (t.alloc)(&img), || (t.into)(&img, &mut outs), None));
            }
        } else {
            for p in thread_pairs().into_iter().filter(|p| p.name.contains(filter.as_str())) {
                let one = &p.one;
                let mut copies = || {
                    std::thread::scope(|s| {
                        s.spawn(|| one(&img));
                        one(&img);
                    });
                };
                row(p.name, interleave(rounds, || one(&img), || (p.all)(&img), Some(&mut copies)));
            }
        }
    }
}

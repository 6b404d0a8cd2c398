//! How far the σ = 2 Gaussian and Harris can fall on this machine, measured rather than
//! guessed (issue #14): each call is timed beside variants that do less work through the
//! same pipeline, in alternating rounds on the kit's photograph at 1080p and 4K, so that
//! the machine's drift falls on all alike.
//!
//! - `separable`: `convolve_into` with symmetric separable kernels of 1, 3, …, 17 taps
//!   (σ = 2 has 17). A kernel of `2r + 1` taps costs the pipeline's floor (the 1-tap
//!   kernel: read, ring, write) plus `r` mirrored pairs per pass; the table gives the
//!   time per pair (least squares over `r = 1 ..= 8`) beside the arithmetic limit of a
//!   pair (one fused multiply-add per pixel and pass, 16 `f32` a cycle) and its load
//!   limit (two loads of 8 pixels per pass, 2 a cycle).
//! - `harris`: `harris_response_into` with box windows of 1, 3 and 5 pixels, beside the
//!   fused gradient magnitude (the Sobel pass alone) and a plain copy of the image.
//!
//! Per round, 10 calls of each, the order reversed every other round, after two rounds of
//! warm-up; the table gives the median per-call time.
//!
//! `cargo run --release -p vesta-benches --example floors -- [separable|harris] [ROUNDS] [CLOCK_GHZ]`

use std::time::Instant;
use vesta_benches::{SIZES, camera, resize_bilinear};
use vesta_conv::{Border, Image, SeparableKernel, convolve_into};
use vesta_features::{HarrisParams, Window, gradient_magnitude_into, harris_response_into};

/// Median ms per call of each of `calls`, timed in alternating rounds.
fn sweep(rounds: usize, calls: &mut [Box<dyn FnMut() + '_>]) -> Vec<f64> {
    let mut times = vec![vec![]; calls.len()];
    for round in 0..rounds + 2 {
        for i in 0..calls.len() {
            let j = if round % 2 == 0 { i } else { calls.len() - 1 - i };
            let start = Instant::now();
            for _ in 0..10 {
                calls[j]();
            }
            if round >= 2 {
                times[j].push(start.elapsed().as_secs_f64() * 1e3 / 10.0);
            }
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect()
}

/// The slope of the least-squares line through `(x, y)`.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "separable".into());
    let rounds: usize = args.next().map_or(10, |r| r.parse().expect("ROUNDS is a count"));
    let ghz: f64 = args.next().map_or(2.445, |c| c.parse().expect("CLOCK_GHZ is a number"));
    let cam = camera();
    if mode == "separable" {
        println!(
            "| size | 1, 3, 5, …, 17 taps (ms) | per pair | arithmetic limit of a pair | load limit of a pair |"
        );
        println!("|---|---|---|---|---|");
    } else {
        println!("| size | box 1 | box 3 | box 5 | gradient magnitude | copy |");
        println!("|---|---|---|---|---|---|");
    }
    for (label, rows, cols) in SIZES {
        let img = resize_bilinear(&cam, rows, cols);
        let mut out = Image::zeros(rows, cols);
        let px = (rows * cols) as f64;
        match mode.as_str() {
            "separable" => {
                let kernels: Vec<SeparableKernel> = (0..=8)
                    .map(|r: i32| {
                        let taps = (-r..=r).map(|i| 1.0 / (1.0 + i.abs() as f32)).collect();
                        SeparableKernel::symmetric(taps).expect("finite odd taps")
                    })
                    .collect();
                let out = std::cell::RefCell::new(&mut out);
                let mut calls: Vec<Box<dyn FnMut() + '_>> = kernels
                    .iter()
                    .map(|k| {
                        let (img, out) = (&img, &out);
                        Box::new(move || {
                            convolve_into(img, k, Border::Zero, out.borrow_mut().view_mut()).expect("valid");
                        }) as Box<dyn FnMut()>
                    })
                    .collect();
                let t = sweep(rounds, &mut calls);
                let r: Vec<f64> = (1..=8).map(f64::from).collect();
                let per_pair = slope(&r, &t[1..]);
                // a pair is one FMA per pixel in each of the two passes (16 a cycle), and
                // two loads of 8 pixels in each (2 a cycle)
                let fma = 2.0 * px / 16.0 / (ghz * 1e6);
                let loads = 2.0 * px / 8.0 / (ghz * 1e6);
                let times = t.iter().map(|t| format!("{t:.3}")).collect::<Vec<_>>().join(" / ");
                println!("| {label} | {times} | {per_pair:.3} ms | {fma:.3} ms | {loads:.3} ms |");
            }
            "harris" => {
                let out = std::cell::RefCell::new(&mut out);
                let (img, out) = (&img, &out);
                let harris = |side: usize| {
                    Box::new(move || {
                        let p = HarrisParams::default().with_window(Window::Box { side });
                        harris_response_into(img, &p, Border::Zero, &mut **out.borrow_mut()).expect("valid");
                    }) as Box<dyn FnMut()>
                };
                let mut calls = vec![
                    harris(1),
                    harris(3),
                    harris(5),
                    Box::new(move || {
                        gradient_magnitude_into(img, Border::Zero, &mut **out.borrow_mut()).expect("valid");
                    }) as Box<dyn FnMut()>,
                    Box::new(move || out.borrow_mut().data_mut().copy_from_slice(img.data())),
                ];
                let t = sweep(rounds, &mut calls);
                println!(
                    "| {label} | {} |",
                    t.iter().map(|t| format!("{t:.3} ms")).collect::<Vec<_>>().join(" | ")
                );
            }
            other => panic!("mode is separable or harris, not {other}"),
        }
    }
}

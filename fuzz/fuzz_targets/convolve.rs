//! Convolution and correlation of arbitrary small images with arbitrary kernels, 2-D or
//! separable, under every border rule: never a panic; for finite input the output is
//! finite and matches a naive `f64` sum of the homework's equation 3 within the rounding
//! bound. Images up to 20 rows, so that the separable filters' blocks of 8 output rows
//! and their remainders are reached.
#![no_main]

use arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_conv::{Border, Image, Kernel, SeparableKernel, convolve, correlate};

fn border(u: &mut Unstructured<'_>) -> Result<Border> {
    Ok(match u.int_in_range(0..=5)? {
        0 => Border::Zero,
        1 => Border::Constant(f32::from(u.int_in_range(-8i8..=8)?) / 4.0),
        2 => Border::Replicate,
        3 => Border::Reflect,
        4 => Border::Reflect101,
        _ => Border::Wrap,
    })
}

/// `I(p, q)` under `border`, by the rules' definitions, independently of the engine.
fn read(img: &Image, p: isize, q: isize, border: Border) -> f64 {
    fn fold(i: isize, n: isize, border: Border) -> Option<isize> {
        if (0..n).contains(&i) {
            return Some(i);
        }
        match border {
            Border::Zero | Border::Constant(_) => None,
            Border::Replicate => Some(i.clamp(0, n - 1)),
            Border::Wrap => Some(i.rem_euclid(n)),
            Border::Reflect => {
                let m = i.rem_euclid(2 * n);
                Some(if m < n { m } else { 2 * n - 1 - m })
            }
            _ => {
                if n == 1 {
                    return Some(0);
                }
                let m = i.rem_euclid(2 * n - 2);
                Some(if m < n { m } else { 2 * n - 2 - m })
            }
        }
    }
    let (r, c) = (img.rows() as isize, img.cols() as isize);
    match (fold(p, r, border), fold(q, c, border)) {
        (Some(a), Some(b)) => f64::from(img[(a as usize, b as usize)]),
        _ => match border {
            Border::Constant(v) => f64::from(v),
            _ => 0.0,
        },
    }
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let (rows, cols) = (u.int_in_range(0..=20usize)?, u.int_in_range(0..=40usize)?);
    let (kh, kw) = (u.int_in_range(0..=7usize)?, u.int_in_range(0..=7usize)?);
    let mut pixels = Vec::with_capacity(rows * cols);
    for _ in 0..rows * cols {
        pixels.push(f32::from(u.int_in_range(-100i16..=100)?) / 50.0);
    }
    let mut taps = Vec::with_capacity(kh * kw);
    for _ in 0..kh * kw {
        taps.push(f32::from(u.int_in_range(-100i16..=100)?) / 25.0);
    }
    let border = border(u)?;
    let Ok(img) = Image::new(rows, cols, pixels) else { return Ok(()) };
    let flip = bool::arbitrary(u)?;
    let (kernel, out, sep_tol) = if bool::arbitrary(u)? {
        // a separable filter: a column and a row of taps (the 2-D taps' first kh and kw)
        let (col, row) = (taps.iter().take(kh).copied().collect(), taps.iter().rev().take(kw).copied().collect());
        let Ok(sk) = SeparableKernel::new(col, row) else { return Ok(()) };
        let out = if flip { convolve(&img, &sk, border) } else { correlate(&img, &sk, border) };
        let abs: f64 = sk.col().iter().chain(sk.row()).map(|v| f64::from(v.abs())).sum();
        // two passes, each rounded, and the outer product rounded to f32 for the reference
        (sk.to_kernel(), out, (kh + kw + 4) as f64 * f64::from(f32::EPSILON) * abs * abs * 2.0)
    } else {
        let Ok(kernel) = Kernel::new(kh, kw, taps) else { return Ok(()) };
        let out = if flip { convolve(&img, &kernel, border) } else { correlate(&img, &kernel, border) };
        (kernel, out, 0.0)
    };
    let Ok(out) = out else { return Ok(()) };
    let (m, n) = ((kh / 2) as isize, (kw / 2) as isize);
    let abs: f64 = kernel.data().iter().map(|v| f64::from(v.abs())).sum();
    let tol = (kh * kw + 2) as f64 * f64::from(f32::EPSILON) * abs * 2.0 + 1e-6 + sep_tol;
    for x in 0..rows as isize {
        for y in 0..cols as isize {
            let mut want = 0.0;
            for i in -m..=m {
                for j in -n..=n {
                    let (p, q) = if flip { (x - i, y - j) } else { (x + i, y + j) };
                    want += f64::from(kernel.at(i, j)) * read(&img, p, q, border);
                }
            }
            let got = f64::from(out[(x as usize, y as usize)]);
            assert!(got.is_finite(), "non-finite output at ({x}, {y})");
            // a separated rank-1 kernel rounds differently: its own documented bound
            let tol = if kernel.separable().is_some() { tol + 1e-5 * abs * 2.0 } else { tol };
            assert!((got - want).abs() <= tol, "({x}, {y}): {got} vs {want}");
        }
    }
    Ok(())
}

use arbitrary::Arbitrary;

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

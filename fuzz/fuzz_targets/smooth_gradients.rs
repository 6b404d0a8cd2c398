//! Smoothing and gradients of arbitrary images under every border: never a panic; for
//! finite input finite output; the fused magnitude is `hypot(∇h, ∇v)` of the gradients.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_features::{Border, Image, Smoothing, gradient_magnitude, gradient_orientation, gradients, smooth};

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let (rows, cols) = (u.int_in_range(0..=12usize)?, u.int_in_range(0..=70usize)?);
    let mut pixels = Vec::with_capacity(rows * cols);
    for _ in 0..rows * cols {
        pixels.push(f32::from(i16::arbitrary(u)?) / 1000.0);
    }
    let border = [Border::Zero, Border::Replicate, Border::Reflect, Border::Reflect101, Border::Wrap]
        [u.int_in_range(0..=4usize)?];
    let smoothing = match u.int_in_range(0..=2)? {
        0 => Smoothing::Gaussian3,
        1 => Smoothing::Average3,
        // any σ, the absurd ones included: an error or a result, never a hang
        _ => Smoothing::Gaussian { sigma: f64::from(u.int_in_range(-10i32..=2_000_000)?) / 1000.0 },
    };
    let Ok(img) = Image::new(rows, cols, pixels) else { return Ok(()) };
    if let Ok(s) = smooth(&img, smoothing, border) {
        assert!(s.data().iter().all(|v| v.is_finite()));
    }
    let (Ok(g), Ok(m), Ok(o)) =
        (gradients(&img, border), gradient_magnitude(&img, border), gradient_orientation(&img, border))
    else {
        return Ok(());
    };
    for p in 0..m.data().len() {
        let (h, v) = (f64::from(g.h.data()[p]), f64::from(g.v.data()[p]));
        let mag = f64::from(m.data()[p]);
        assert!(mag.is_finite() && mag >= 0.0);
        assert!((mag - h.hypot(v)).abs() <= 1e-5 * (1.0 + mag), "{mag} vs hypot({h}, {v})");
        assert!(o.data()[p].abs() <= std::f32::consts::PI + 1e-6);
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

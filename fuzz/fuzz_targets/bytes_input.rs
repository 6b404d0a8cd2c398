//! 8-bit input and write-once outputs (issue #14) on arbitrary images, kernels and
//! borders: filtering, the gradients, Harris, Shi–Tomasi and the structure tensor of an
//! `ImageView<'_, u8>` give the bits of the same call on `Image::from_luma8` of it (or the
//! same error), allocating or into an image of sevens, on one thread or on all.
#![no_main]

use arbitrary::{Arbitrary, Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use vesta_conv::{Border, Image, ImageView, Kernel, SeparableKernel, par};
use vesta_features::{self as f, HarrisParams, Window, par as fpar};

fn same<T: PartialEq + std::fmt::Debug, E: std::fmt::Debug>(a: std::result::Result<T, E>, b: std::result::Result<T, E>) {
    match (a, b) {
        (Ok(a), Ok(b)) => assert_eq!(a, b),
        (Err(a), Err(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}")),
        (a, b) => panic!("{a:?} against {b:?}"),
    }
}

fn bits(a: &Image, b: &Image) {
    assert_eq!((a.rows(), a.cols()), (b.rows(), b.cols()));
    for (x, y) in a.data().iter().zip(b.data()) {
        assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{x} against {y}");
    }
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let (rows, cols) = (u.int_in_range(0..=12usize)?, u.int_in_range(0..=90usize)?);
    let mut bytes = vec![0u8; rows * cols];
    u.fill_buffer(&mut bytes)?;
    let border = match u.int_in_range(0..=5)? {
        0 => Border::Zero,
        1 => Border::Constant(f32::from(u.int_in_range(-8i8..=8)?) / 4.0),
        2 => Border::Replicate,
        3 => Border::Reflect,
        4 => Border::Reflect101,
        _ => Border::Wrap,
    };
    let view = ImageView::new(rows, cols, &bytes[..]).expect("rows · cols bytes");
    let conv = view.to_image();
    let (kh, kw) = (2 * u.int_in_range(0..=3usize)? + 1, 2 * u.int_in_range(0..=3usize)? + 1);
    let mut taps = vec![0.0f32; kh * kw];
    for t in &mut taps {
        *t = f32::from(u.int_in_range(-100i16..=100)?) / 25.0;
    }
    let k = Kernel::new(kh, kw, taps).expect("odd sides");
    let s = SeparableKernel::new(k.data()[..kh].to_vec(), k.data()[kh * kw - kw..].to_vec()).expect("odd sides");
    same(vesta_conv::convolve(view, &k, border), vesta_conv::convolve(&conv, &k, border));
    same(par::correlate(view, &s, border), vesta_conv::correlate(&conv, &s, border));
    if let Ok(want) = vesta_conv::convolve(&conv, &s, border) {
        let mut out = Image::filled(rows, cols, 7.0);
        vesta_conv::convolve_into(view, &s, border, &mut out).expect("as the allocating call");
        bits(&out, &want);
        par::convolve_into(&conv, &s, border, &mut out).expect("as the allocating call");
        bits(&out, &want);
    }
    same(f::gradients(view, border), f::gradients(&conv, border));
    same(fpar::gradient_magnitude(view, border), f::gradient_magnitude(&conv, border));
    let window = match u.int_in_range(0..=2)? {
        0 => Window::Box { side: 2 * u.int_in_range(0..=3usize)? + 1 },
        1 => Window::Gaussian { sigma: f64::from(u.int_in_range(1u8..=30)?) / 10.0 },
        _ => Window::default(),
    };
    let params = HarrisParams::default().with_window(window).with_k(f64::from(u.int_in_range(1u8..=24)?) / 100.0);
    same(f::harris_response(view, &params, border), f::harris_response(&conv, &params, border));
    same(fpar::shi_tomasi_response(view, window, border), f::shi_tomasi_response(&conv, window, border));
    same(f::structure_tensor(view, window, border), f::structure_tensor(&conv, window, border));
    if let Ok(want) = f::harris_response(&conv, &params, border) {
        let mut out = Image::filled(rows, cols, 7.0);
        fpar::harris_response_into(view, &params, border, &mut out).expect("as the allocating call");
        bits(&out, &want);
    }
    let _ = bool::arbitrary(u)?;
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});

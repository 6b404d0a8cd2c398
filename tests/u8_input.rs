//! 8-bit input (issue #14): every filter, the gradients and Harris read an
//! `ImageView<'_, u8>` as `v / 255` row by row, and give the bits of the same call on the
//! image converted first with `Image::from_luma8`, on one thread and on all, under every
//! border rule. The expected side is the f32 path, which the other tests check against
//! hand-computed and independent answers.

use proptest::prelude::*;
use vesta_conv::image::GrayImage;
use vesta_conv::{Border, Image, ImageView, Kernel, SeparableKernel, convolve, correlate, kernels, par};
use vesta_features::{self as f, HarrisParams, Smoothing, Window, par as fpar};
use vesta_tests::{BORDERS, xorshift};

/// Random bytes of a random shape (tall enough, at times, for several thread bands).
fn bytes() -> impl Strategy<Value = GrayImage> {
    (1u32..200, 1u32..120, any::<u64>()).prop_map(|(r, c, seed)| {
        let mut next = xorshift(seed);
        GrayImage::from_fn(c, r, |_, _| vesta_conv::image::Luma([(next() >> 56) as u8]))
    })
}

fn borders() -> impl Strategy<Value = Border> {
    (0usize..BORDERS.len() + 1).prop_map(|b| BORDERS.get(b).copied().unwrap_or(Border::Constant(0.3)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn filters_read_bytes_as_their_conversion(g in bytes(), border in borders(), m in 0usize..3, n in 0usize..3) {
        let (view, conv) = (ImageView::from_luma8(&g), Image::from_luma8(&g));
        let full = Kernel::new(2 * m + 1, 2 * n + 1, (0..(2 * m + 1) * (2 * n + 1)).map(|v| (v as f32 * 0.9).sin()).collect()).unwrap();
        let sep = SeparableKernel::new(vec![0.25; 2 * m + 1], (0..2 * n + 1).map(|v| v as f32 - 0.5).collect()).unwrap();
        let gauss = kernels::gaussian(0.8 + m as f64).unwrap();
        prop_assert_eq!(convolve(view, &full, border).unwrap(), convolve(&conv, &full, border).unwrap());
        prop_assert_eq!(correlate(view, &sep, border).unwrap(), correlate(&conv, &sep, border).unwrap());
        let expected = convolve(&conv, &gauss, border).unwrap();
        prop_assert_eq!(&convolve(view, &gauss, border).unwrap(), &expected);
        prop_assert_eq!(&par::convolve(view, &gauss, border).unwrap(), &expected);
        let mut out = Image::filled(conv.rows(), conv.cols(), 7.0);
        vesta_conv::convolve_into(view, &gauss, border, &mut out).unwrap();
        prop_assert_eq!(&out, &expected);
        let mut out = Image::filled(conv.rows(), conv.cols(), 7.0);
        par::convolve_into(view, &gauss, border, &mut out).unwrap();
        prop_assert_eq!(&out, &expected);
        prop_assert_eq!(f::smooth(view, Smoothing::Average3, border).unwrap(), f::smooth(&conv, Smoothing::Average3, border).unwrap());
    }

    #[test]
    fn gradients_and_harris_read_bytes_as_their_conversion(g in bytes(), border in borders(), w in 0usize..3) {
        let (view, conv) = (ImageView::from_luma8(&g), Image::from_luma8(&g));
        prop_assert_eq!(f::gradients(view, border).unwrap(), f::gradients(&conv, border).unwrap());
        prop_assert_eq!(fpar::gradients(view, border).unwrap(), f::gradients(&conv, border).unwrap());
        let magnitude = f::gradient_magnitude(&conv, border).unwrap();
        prop_assert_eq!(&f::gradient_magnitude(view, border).unwrap(), &magnitude);
        prop_assert_eq!(&fpar::gradient_magnitude(view, border).unwrap(), &magnitude);
        let mut out = Image::filled(conv.rows(), conv.cols(), 7.0);
        f::gradient_magnitude_into(view, border, &mut out).unwrap();
        prop_assert_eq!(&out, &magnitude);
        prop_assert_eq!(f::gradient_orientation(view, border).unwrap(), f::gradient_orientation(&conv, border).unwrap());
        let window = [Window::Box { side: 3 }, Window::Gaussian { sigma: 1.0 }, Window::Box { side: 5 }][w];
        let params = HarrisParams::default().with_window(window);
        let harris = f::harris_response(&conv, &params, border).unwrap();
        prop_assert_eq!(&f::harris_response(view, &params, border).unwrap(), &harris);
        prop_assert_eq!(&fpar::harris_response(view, &params, border).unwrap(), &harris);
        let mut out = Image::filled(conv.rows(), conv.cols(), 7.0);
        fpar::harris_response_into(view, &params, border, &mut out).unwrap();
        prop_assert_eq!(&out, &harris);
        prop_assert_eq!(f::shi_tomasi_response(view, window, border).unwrap(), f::shi_tomasi_response(&conv, window, border).unwrap());
        prop_assert_eq!(f::structure_tensor(view, window, border).unwrap(), f::structure_tensor(&conv, window, border).unwrap());
    }
}

/// The conversion itself, by hand: 0 → 0, 255 → 1, 51 → 0.2 (to the f32 nearest 51/255).
#[test]
fn bytes_read_as_a_fraction_of_255() {
    let bytes = [0u8, 51, 255];
    let view = ImageView::new(1, 3, &bytes[..]).unwrap();
    // a 1x1 identity kernel reads each pixel as the filters see it
    let id = Kernel::new(1, 1, vec![1.0]).unwrap();
    let out = convolve(view, &id, Border::Zero).unwrap();
    assert_eq!(out.data(), &[0.0, 0.2, 1.0]);
    assert_eq!(view.to_image(), out);
    // the border constant is a value of the converted image, not a byte: the kernel
    // F(0, −1) = 1 convolves to out(y) = I(y + 1), which reads the constant past the end
    let k = Kernel::new(1, 3, vec![1.0, 0.0, 0.0]).unwrap();
    let shifted = convolve(view, &k, Border::Constant(0.5)).unwrap();
    assert_eq!(shifted.data(), &[0.2, 1.0, 0.5]);
}

/// A byte buffer of the wrong length is refused, as an f32 one is.
#[test]
fn a_short_byte_buffer_is_an_error() {
    let e = ImageView::new(2, 3, &[0u8; 5][..]).unwrap_err();
    assert!(matches!(e, vesta_conv::ConvError::BufferLength { expected: 6, got: 5, .. }), "{e:?}");
    let e = f::gradients(ImageView::new(0, 3, &[0u8; 0][..]).unwrap(), Border::Zero).unwrap_err();
    assert!(matches!(e, f::FeaturesError::Conv(vesta_conv::ConvError::EmptyImage { .. })), "{e:?}");
}

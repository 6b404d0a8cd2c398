//! The threaded filters (`vesta_conv::par` and `vesta_features::par`, feature `rayon`)
//! give the same bits as the single-threaded ones, for every border and both kernel kinds
//! and for the gradients, on images tall enough to be split into several bands.

use proptest::prelude::*;
use vesta_conv::{Image, Kernel, SeparableKernel, convolve, correlate, kernels, par};
use vesta_tests::BORDERS;

fn image() -> impl Strategy<Value = Image> {
    (1usize..300, 1usize..160, any::<u64>()).prop_map(|(r, c, seed)| {
        // a cheap deterministic fill: proptest shrinks the seed and the shape
        let mut s = seed | 1;
        Image::from_fn(r, c, |_, _| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32 - 0.5
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn threads_change_no_bit(img in image(), b in 0usize..6, m in 0usize..3, n in 0usize..4) {
        let border = BORDERS[b];
        let k = Kernel::new(2 * m + 1, 2 * n + 1, (0..(2 * m + 1) * (2 * n + 1)).map(|v| (v as f32 * 0.7).cos()).collect()).unwrap();
        prop_assert_eq!(par::convolve(&img, &k, border).unwrap(), convolve(&img, &k, border).unwrap());
        prop_assert_eq!(par::correlate(&img, &k, border).unwrap(), correlate(&img, &k, border).unwrap());
        let s = SeparableKernel::new(vec![0.2; 2 * m + 1], (0..2 * n + 1).map(|v| v as f32 - 1.0).collect()).unwrap();
        prop_assert_eq!(par::convolve(&img, &s, border).unwrap(), convolve(&img, &s, border).unwrap());
        let g = kernels::gaussian(1.0 + m as f64).unwrap();
        prop_assert_eq!(par::convolve(&img, &g, border).unwrap(), convolve(&img, &g, border).unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The threaded gradients (`vesta_features::par`) give the single-threaded bits.
    #[test]
    fn threaded_gradients_change_no_bit(img in image(), b in 0usize..6) {
        use vesta_features::{gradient_magnitude, gradient_orientation, gradients, par as fpar};
        let border = BORDERS[b];
        prop_assert_eq!(fpar::gradients(&img, border).unwrap(), gradients(&img, border).unwrap());
        prop_assert_eq!(fpar::gradient_magnitude(&img, border).unwrap(), gradient_magnitude(&img, border).unwrap());
        prop_assert_eq!(fpar::gradient_orientation(&img, border).unwrap(), gradient_orientation(&img, border).unwrap());
        let mut out = Image::zeros(img.rows(), img.cols());
        fpar::gradient_magnitude_into(&img, border, &mut out).unwrap();
        prop_assert_eq!(out, gradient_magnitude(&img, border).unwrap());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The threaded Harris and Shi–Tomasi responses and corner detection
    /// (`vesta_features::par`) give the single-threaded bits, for box and Gaussian windows.
    #[test]
    fn threaded_corners_change_no_bit(img in image(), b in 0usize..6, w in 0usize..3) {
        use vesta_features::{CornerParams, HarrisParams, Window, detect_corners, harris_response, par as fpar, shi_tomasi_response};
        let border = BORDERS[b];
        let window = [Window::Box { side: 3 }, Window::Gaussian { sigma: 1.0 }, Window::Box { side: 7 }][w];
        let params = HarrisParams::default().with_window(window);
        prop_assert_eq!(fpar::harris_response(&img, &params, border).unwrap(), harris_response(&img, &params, border).unwrap());
        prop_assert_eq!(fpar::shi_tomasi_response(&img, window, border).unwrap(), shi_tomasi_response(&img, window, border).unwrap());
        let cp = CornerParams { harris: params, ..CornerParams::default() };
        let (a, s) = (fpar::detect_corners(&img, &cp, border), detect_corners(&img, &cp, border));
        prop_assert_eq!(format!("{a:?}"), format!("{s:?}"));
    }
}

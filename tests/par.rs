//! The threaded filters (`vesta_conv::par` and `vesta_features::par`, feature `rayon`)
//! give the same bits as the single-threaded ones, for every border and both kernel kinds
//! and for the gradients, on images tall enough to be split into several bands; and
//! every allocating call gives the bits of its `_into` twin, on one thread and on all
//! (the allocating calls write through `ImageBuilder`, the twins into the caller's image).

use proptest::prelude::*;
use vesta_conv::{Image, Kernel, SeparableKernel, convolve, correlate, kernels, par};
use vesta_tests::{BORDERS, xorshift};

fn image() -> impl Strategy<Value = Image> {
    (1usize..300, 1usize..160, any::<u64>()).prop_map(|(r, c, seed)| {
        // a cheap deterministic fill: proptest shrinks the seed and the shape
        let mut next = xorshift(seed);
        Image::from_fn(r, c, |_, _| (next() >> 40) as f32 / (1u64 << 24) as f32 - 0.5)
    })
}

/// `convolve_into` on one thread and on all, into an image of sevens, gives `convolve`.
fn twins_agree<F: vesta_conv::Filter>(img: &Image, k: &F, border: vesta_conv::Border) -> bool {
    let alloc = convolve(img, k, border).unwrap();
    let mut out = Image::filled(img.rows(), img.cols(), 7.0);
    vesta_conv::convolve_into(img, k, border, &mut out).unwrap();
    let one = out == alloc;
    let mut out = Image::filled(img.rows(), img.cols(), 7.0);
    par::convolve_into(img, k, border, &mut out).unwrap();
    one && out == alloc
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
        // the _into twins, started from a non-zero image so that a pixel left unwritten shows
        prop_assert!(twins_agree(&img, &k, border));
        prop_assert!(twins_agree(&img, &s, border));
        prop_assert!(twins_agree(&img, &g, border));
        let mut out = Image::filled(img.rows(), img.cols(), 7.0);
        vesta_conv::correlate_into(&img, &g, border, &mut out).unwrap();
        prop_assert_eq!(&out, &correlate(&img, &g, border).unwrap());
        par::correlate_into(&img, &s, border, &mut out).unwrap();
        prop_assert_eq!(&out, &par::correlate(&img, &s, border).unwrap());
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
        let fresh = || Image::filled(img.rows(), img.cols(), 7.0);
        let mut out = fresh();
        fpar::gradient_magnitude_into(&img, border, &mut out).unwrap();
        prop_assert_eq!(&out, &gradient_magnitude(&img, border).unwrap());
        let mut out = fresh();
        vesta_features::gradient_magnitude_into(&img, border, &mut out).unwrap();
        prop_assert_eq!(&out, &gradient_magnitude(&img, border).unwrap());
        let orientation = gradient_orientation(&img, border).unwrap();
        let mut out = fresh();
        vesta_features::gradient_orientation_into(&img, border, &mut out).unwrap();
        prop_assert_eq!(&out, &orientation);
        let mut out = fresh();
        fpar::gradient_orientation_into(&img, border, &mut out).unwrap();
        prop_assert_eq!(&out, &orientation);
        let g = gradients(&img, border).unwrap();
        let (mut h, mut v) = (fresh(), fresh());
        vesta_features::gradients_into(&img, border, &mut h, &mut v).unwrap();
        prop_assert_eq!((&h, &v), (&g.h, &g.v));
        let (mut h, mut v) = (fresh(), fresh());
        fpar::gradients_into(&img, border, &mut h, &mut v).unwrap();
        prop_assert_eq!((&h, &v), (&g.h, &g.v));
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
        let fresh = || Image::filled(img.rows(), img.cols(), 7.0);
        let harris = harris_response(&img, &params, border).unwrap();
        let shi = shi_tomasi_response(&img, window, border).unwrap();
        let mut out = fresh();
        vesta_features::harris_response_into(&img, &params, border, &mut out).unwrap();
        prop_assert_eq!(&out, &harris);
        let mut out = fresh();
        fpar::harris_response_into(&img, &params, border, &mut out).unwrap();
        prop_assert_eq!(&out, &harris);
        let mut out = fresh();
        vesta_features::shi_tomasi_response_into(&img, window, border, &mut out).unwrap();
        prop_assert_eq!(&out, &shi);
        let mut out = fresh();
        fpar::shi_tomasi_response_into(&img, window, border, &mut out).unwrap();
        prop_assert_eq!(&out, &shi);
        let m = vesta_features::structure_tensor(&img, window, border).unwrap();
        let mut into = vesta_features::StructureTensor { a: fresh(), b: fresh(), c: fresh() };
        vesta_features::structure_tensor_into(&img, window, border, &mut into).unwrap();
        prop_assert_eq!(&into, &m);
        // the structure tensor's three images, against the response computed from them
        // (a Harris response is the formula of the tensor's entries at each pixel)
        let m = vesta_features::structure_tensor(&img, window, border).unwrap();
        let k = params.k as f32;
        for (i, &r) in harris.data().iter().enumerate() {
            let (a, b, c) = (m.a.data()[i], m.b.data()[i], m.c.data()[i]);
            let t = a + b;
            prop_assert_eq!(r, a.mul_add(b, -(c * c)) - k * t * t);
        }
        let cp = CornerParams { harris: params, ..CornerParams::default() };
        let (a, s) = (fpar::detect_corners(&img, &cp, border), detect_corners(&img, &cp, border));
        prop_assert_eq!(format!("{a:?}"), format!("{s:?}"));
    }
}

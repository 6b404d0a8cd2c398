//! Bad input, crate by crate: each public entry point walked through empty, tiny, huge,
//! overflowing, mismatched, non-finite and degenerate arguments, and the error variant
//! (or the documented `None`) asserted. A panic anywhere fails the test, and the tests run
//! in the debug profile, where integer overflow panics too.

use std::fmt::Debug;

/// Collects the probes that did not give what they should, and fails with all of them.
#[derive(Default)]
struct Table {
    failures: Vec<String>,
    probes: usize,
}

impl Table {
    /// `result` must be an error for which `ok` holds.
    fn err<T: Debug, E: Debug>(&mut self, name: &str, result: Result<T, E>, ok: impl Fn(&E) -> bool) {
        self.probes += 1;
        match result {
            Err(e) if ok(&e) => {}
            other => self.failures.push(format!("{name}: got {other:?}")),
        }
    }

    /// `value` must hold.
    fn holds(&mut self, name: &str, value: bool) {
        self.probes += 1;
        if !value {
            self.failures.push(format!("{name}: does not hold"));
        }
    }

    fn finish(self, krate: &str) {
        eprintln!("{krate}: {} bad inputs tried", self.probes);
        assert!(self.failures.is_empty(), "{krate}:\n{}", self.failures.join("\n"));
    }
}

#[test]
fn linalg() {
    use vesta_linalg::faer::{Mat, col, mat};
    use vesta_linalg::{Cholesky, LinalgError as E, *};
    let mut t = Table::default();
    t.err("cholesky of a 2x3", Cholesky::new(Mat::<f64>::zeros(2, 3).as_ref()), |e| {
        matches!(e, E::NotSquare { .. })
    });
    t.err("cholesky with NaN", Cholesky::new(mat![[1.0, f64::NAN], [f64::NAN, 1.0]].as_ref()), |e| {
        matches!(e, E::NonFinite { row: 0, col: 1, .. })
    });
    t.err("cholesky, asymmetric", Cholesky::new(mat![[1.0, 0.5], [0.0, 1.0]].as_ref()), |e| {
        matches!(e, E::NotSymmetric { .. })
    });
    t.err("cholesky, indefinite", Cholesky::new(mat![[1.0, 2.0], [2.0, 1.0]].as_ref()), |e| {
        matches!(e, E::NotPositiveDefinite { index: 1, .. })
    });
    let id = Mat::<f64>::identity(2, 2);
    for tol in [f64::NAN, -1.0, f64::INFINITY] {
        t.err("check_symmetric, bad tolerance", check_symmetric(id.as_ref(), tol), |e| {
            matches!(e, E::InvalidTolerance { .. })
        });
    }
    t.err(
        "check_symmetric, NaN tolerance on an asymmetric matrix",
        check_symmetric(mat![[1.0, 9.0], [0.0, 1.0]].as_ref(), f64::NAN),
        |e| matches!(e, E::InvalidTolerance { .. }),
    );
    t.err("dot of unequal lengths", dot(&[1.0, 2.0], &[1.0]), |e| matches!(e, E::DimensionMismatch { .. }));
    t.err("weighted_dot of unequal lengths", weighted_dot(&[1.0], &[1.0, 2.0], &[1.0]), |e| {
        matches!(e, E::DimensionMismatch { .. })
    });
    t.err("sample_mean of nothing", sample_mean(Mat::<f64>::zeros(0, 3).as_ref()), |e| {
        matches!(e, E::TooFewSamples { .. })
    });
    t.err("sample_covariance of one", sample_covariance(mat![[1.0, 2.0]].as_ref()), |e| {
        matches!(e, E::TooFewSamples { needed: 2, got: 1, .. })
    });
    t.err("sample_covariance with NaN", sample_covariance(mat![[1.0], [f64::NAN]].as_ref()), |e| {
        matches!(e, E::NonFinite { what: "samples", .. })
    });
    let big = mat![[1e308], [-1e308], [1e308]];
    t.err("sample_covariance overflowing", sample_covariance(big.as_ref()), |e| {
        matches!(e, E::Overflow { .. })
    });
    t.err("sample_mean overflowing", sample_mean(mat![[1.7e308], [1.7e308]].as_ref()), |e| {
        matches!(e, E::Overflow { what: "sample mean" })
    });
    let chol = Cholesky::new(id.as_ref()).unwrap();
    t.err("inv_quad_form with NaN", chol.inv_quad_form(col![f64::NAN, 0.0].as_ref()), |e| {
        matches!(e, E::NonFinite { .. })
    });
    t.err("inv_quad_form, wrong length", chol.inv_quad_form(col![1.0].as_ref()), |e| {
        matches!(e, E::DimensionMismatch { .. })
    });
    t.err("solve_vec, wrong length", chol.solve_vec(col![1.0, 2.0, 3.0].as_ref()), |e| {
        matches!(e, E::DimensionMismatch { .. })
    });
    t.err("quad_form, wrong length", quad_form(id.as_ref(), col![1.0].as_ref()), |e| {
        matches!(e, E::DimensionMismatch { .. })
    });
    t.err("congruence, wrong shape", congruence(mat![[1.0]].as_ref(), id.as_ref()), |e| {
        matches!(e, E::DimensionMismatch { .. })
    });
    let mut s = [[1.0, 0.0], [0.0, 1.0]];
    t.err("small cholesky of a block larger than the matrix", small::cholesky_in_place(&mut s, 3), |e| {
        matches!(e, E::DimensionMismatch { .. })
    });
    t.err("named error", check_finite(mat![[f64::NAN]].as_ref()).named("Σw"), |e| {
        e.to_string() == "Σw entry (0, 0) is not finite"
    });
    // found in review: the slice kernels and small products returned Ok(NaN) or Ok(∞)
    t.err("dot, NaN", dot(&[f64::NAN], &[1.0]), |e| matches!(e, E::NonFinite { what: "u", .. }));
    t.err("dot, overflow", dot(&[1e200], &[1e200]), |e| matches!(e, E::Overflow { .. }));
    t.err("weighted_dot, ∞·0", weighted_dot(&[f64::INFINITY], &[0.0], &[1.0]), |e| {
        matches!(e, E::NonFinite { what: "w", .. })
    });
    t.err("quad_form, NaN", quad_form(id.as_ref(), col![f64::NAN, 0.0].as_ref()), |e| {
        matches!(e, E::NonFinite { what: "vector", .. })
    });
    t.err("quad_form, overflow", quad_form(id.as_ref(), col![1e200, 0.0].as_ref()), |e| {
        matches!(e, E::Overflow { .. })
    });
    t.err("congruence, overflow", congruence(mat![[1e200]].as_ref(), mat![[1.0]].as_ref()), |e| {
        matches!(e, E::Overflow { .. })
    });
    t.err("congruence, NaN", congruence(mat![[f64::NAN]].as_ref(), mat![[1.0]].as_ref()), |e| {
        matches!(e, E::NonFinite { what: "A", .. })
    });
    t.err("solve_vec, NaN", chol.solve_vec(col![f64::NAN, 0.0].as_ref()), |e| {
        matches!(e, E::NonFinite { what: "right-hand side", .. })
    });
    let tiny = Cholesky::new(mat![[1e-300]].as_ref()).unwrap();
    t.err("solve_vec, overflow", tiny.solve_vec(col![1e300].as_ref()), |e| matches!(e, E::Overflow { .. }));
    t.err("solve_lower_in_place, overflow", tiny.solve_lower_in_place(mat![[1e300]].as_mut()), |e| {
        matches!(e, E::Overflow { .. })
    });
    t.err("inv_quad_form, overflow", chol.inv_quad_form(col![1e200, 0.0].as_ref()), |e| {
        matches!(e, E::Overflow { .. })
    });
    t.finish("vesta-linalg");
}

#[test]
fn conv() {
    use vesta_conv::{ConvError as E, *};
    let mut t = Table::default();
    t.err("Image::new, short buffer", Image::new(2, 3, vec![0.0; 5]), |e| {
        matches!(e, E::BufferLength { .. })
    });
    t.err("ImageView::new, rows · cols overflows", ImageView::<f32>::new(usize::MAX, 2, &[]), |e| {
        matches!(e, E::BufferLength { .. })
    });
    t.err("Kernel::new, rows · cols overflows", Kernel::new(usize::MAX, 3, vec![]), |e| {
        matches!(e, E::TooLarge { .. })
    });
    t.err("Kernel::new, empty", Kernel::new(0, 3, vec![]), |e| matches!(e, E::EmptyKernel { .. }));
    t.err("Kernel::new, even", Kernel::new(2, 3, vec![0.0; 6]), |e| matches!(e, E::EvenKernel { .. }));
    t.err("Kernel::new, NaN", Kernel::new(1, 3, vec![0.0, f32::NAN, 0.0]), |e| {
        matches!(e, E::NonFiniteKernel { row: 0, col: 1 })
    });
    t.err("Kernel::new, wrong length", Kernel::new(3, 3, vec![0.0; 8]), |e| {
        matches!(e, E::BufferLength { .. })
    });
    t.err("SeparableKernel, even", SeparableKernel::new(vec![1.0; 2], vec![1.0]), |e| {
        matches!(e, E::EvenKernel { .. })
    });
    for sigma in [0.0, -1.0, f64::NAN, f64::INFINITY, 1.1e6] {
        t.err("gaussian, bad sigma", kernels::gaussian(sigma), |e| matches!(e, E::InvalidSigma { .. }));
    }
    t.err("gaussian_with_radius, huge radius", kernels::gaussian_with_radius(1.0, usize::MAX), |e| {
        matches!(e, E::TooLarge { .. })
    });
    let tiny = kernels::gaussian(1e-300).unwrap();
    t.holds("gaussian of a tiny sigma has finite taps (the delta)", tiny.row() == [1.0]);
    let small = kernels::gaussian_with_radius(1e-200, 3).unwrap();
    t.holds(
        "gaussian_with_radius of a tiny sigma is a delta",
        small.row() == [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    );
    t.err("box_filter(0)", kernels::box_filter(0), |e| matches!(e, E::EmptyKernel { .. }));
    t.err("box_filter(4)", kernels::box_filter(4), |e| matches!(e, E::EvenKernel { .. }));
    t.err("box_filter(huge)", kernels::box_filter(usize::MAX), |e| matches!(e, E::TooLarge { .. }));
    let img = Image::filled(4, 4, 0.5);
    let k3 = kernels::gaussian3();
    t.err("convolve, empty image", convolve(&Image::zeros(0, 5), &k3, Border::Zero), |e| {
        matches!(e, E::EmptyImage { .. })
    });
    t.err("convolve, NaN border constant", convolve(&img, &k3, Border::Constant(f32::NAN)), |e| {
        matches!(e, E::NonFiniteBorder { .. })
    });
    let wide = kernels::gaussian(300.0).unwrap(); // 2,401 taps on a 4x4 image
    t.err("convolve, kernel far wider than the image", convolve(&img, &wide, Border::Reflect), |e| {
        matches!(e, E::KernelTooLarge { .. })
    });
    let mut out = Image::zeros(4, 5);
    t.err("convolve_into, wrong output", convolve_into(&img, &k3, Border::Zero, &mut out), |e| {
        matches!(e, E::ShapeMismatch { .. })
    });
    t.err("BorderedRows, no rows", BorderedRows::new(img.view(), Border::Zero, 1, 0), |e| {
        matches!(e, E::EmptyWindow)
    });
    t.err(
        "BorderedRows, padding overflows",
        BorderedRows::new(img.view(), Border::Zero, usize::MAX, 3),
        |e| matches!(e, E::TooLarge { .. }),
    );
    t.err(
        "BorderedRows, window far taller than the image",
        BorderedRows::new(img.view(), Border::Zero, 1, 5000),
        |e| matches!(e, E::KernelTooLarge { .. }),
    );
    t.err("RowRing, too many slots", RowRing::new(usize::MAX, 2), |e| matches!(e, E::TooLarge { .. }));
    t.err("RowRing, too wide", RowRing::new(3, usize::MAX), |e| matches!(e, E::TooLarge { .. }));
    t.err("RowRing, more than the limit", RowRing::new(1 << 20, 1 << 10), |e| {
        matches!(e, E::TooLarge { .. })
    });
    let mut row = [0.0f32; 4];
    t.err("filter_row, no taps", filter_row(&[0.0; 4], &[], &mut row), |e| {
        matches!(e, E::EmptyKernel { .. })
    });
    t.err("filter_row, NaN tap", filter_row(&[0.0; 6], &[1.0, f32::NAN, 1.0], &mut row), |e| {
        matches!(e, E::NonFiniteKernel { .. })
    });
    t.err("filter_row, short source", filter_row(&[0.0; 5], &[1.0; 3], &mut row), |e| {
        matches!(e, E::BufferLength { .. })
    });
    t.holds("filter_row, even taps", filter_row(&[1.0; 5], &[1.0, 1.0], &mut row).is_ok() && row == [2.0; 4]);
    let mut ring = RowRing::new(2, 4).unwrap();
    let rows = ring.advance(0, |_, buf| buf.fill(1.0));
    t.err("combine_rows, window of the wrong size", combine_rows(rows, &[1.0; 3], &mut row), |e| {
        matches!(e, E::WindowSize { expected: 3, got: 2 })
    });
    t.holds("combine_rows, even taps", combine_rows(rows, &[0.5, 0.5], &mut row).is_ok() && row == [1.0; 4]);
    t.err("combine_rows, rows too short", combine_rows(rows, &[1.0; 2], &mut [0.0; 5]), |e| {
        matches!(e, E::BufferLength { .. })
    });
    t.err("separate_with, NaN tolerance", k3.separate_with(f64::NAN), |e| {
        matches!(e, E::InvalidTolerance { .. })
    });
    // mirror periods of axes longer than isize::MAX / 2 overflowed
    for b in [Border::Reflect, Border::Reflect101, Border::Wrap, Border::Replicate] {
        t.holds("map_index on the longest axis", b.map_index(-1, usize::MAX).is_some_and(|p| p < usize::MAX));
        t.holds("map_index far out", b.map_index(isize::MIN, usize::MAX / 2 + 7).is_some());
        t.holds(
            "map_index inside a long axis",
            b.map_index(isize::MAX, usize::MAX) == Some(isize::MAX as usize),
        );
    }
    t.err("check_kernel_fits", check_kernel_fits(img.view(), 1027, 1), |e| {
        matches!(e, E::KernelTooLarge { .. })
    });
    // found in review: a window at isize::MAX overflowed `first + a`
    let mut rows = BorderedRows::new(img.view(), Border::Wrap, 1, 3).unwrap();
    t.holds("BorderedRows::window(isize::MAX)", rows.window(isize::MAX).row(2).len() == rows.width());
    let mut ring = RowRing::new(3, 4).unwrap();
    t.holds("RowRing::advance(isize::MAX)", ring.advance(isize::MAX, |_, b| b.fill(1.0)).row(2) == [1.0; 4]);
    // pyramids and sub-pixel reads
    let empty = vesta_conv::ImageView::new(0, 3, &[]).unwrap();
    t.err("pyr_down, empty image", vesta_conv::pyr_down(empty, Border::Reflect101), |e| {
        matches!(e, ConvError::EmptyImage { .. })
    });
    t.err(
        "pyr_down, NaN border constant",
        vesta_conv::pyr_down(Image::zeros(2, 2).view(), Border::Constant(f32::NAN)),
        |e| matches!(e, ConvError::NonFiniteBorder { .. }),
    );
    t.err(
        "Pyramid::build, usize::MAX levels",
        vesta_conv::Pyramid::build(Image::zeros(2, 2).view(), usize::MAX, Border::Zero),
        |e| matches!(e, ConvError::TooLarge { .. }),
    );
    t.holds(
        "pyr_down of a 1 x 1 image is 1 x 1",
        vesta_conv::pyr_down(Image::filled(1, 1, 3.0).view(), Border::Wrap).is_ok_and(|o| o.data() == [3.0]),
    );
    t.holds(
        "sample_bilinear outside is None",
        vesta_conv::sample_bilinear(Image::zeros(3, 3).view(), 2.5, 0.0).is_none(),
    );
    t.holds(
        "sample_bilinear at NaN is None",
        vesta_conv::sample_bilinear(Image::zeros(3, 3).view(), f64::NAN, f64::NAN).is_none(),
    );
    t.holds(
        "sample_bilinear of an empty image is None",
        vesta_conv::sample_bilinear(empty, 0.0, 0.0).is_none(),
    );
    t.finish("vesta-conv");
}

#[test]
fn features() {
    use vesta_features::{ConvError, FeaturesError as E, *};
    let mut t = Table::default();
    let img = Image::filled(8, 8, 0.5);
    let empty = Image::zeros(0, 0);
    // smooth with the largest σ on a tiny image: a typed error at once (it used not to return)
    t.err(
        "smooth, σ = 10⁶ on a 3x3 image",
        smooth(&Image::zeros(3, 3), Smoothing::Gaussian { sigma: 1e6 }, Border::Zero),
        |e| matches!(e, E::Conv(ConvError::KernelTooLarge { .. })),
    );
    t.err("smooth, bad σ", smooth(&img, Smoothing::Gaussian { sigma: f64::NAN }, Border::Zero), |e| {
        matches!(e, E::Conv(ConvError::InvalidSigma { .. }))
    });
    t.err("gradients, empty", gradients(&empty, Border::Zero), |e| {
        matches!(e, E::Conv(ConvError::EmptyImage { .. }))
    });
    t.err("gradient_magnitude, NaN border", gradient_magnitude(&img, Border::Constant(f32::NAN)), |e| {
        matches!(e, E::Conv(ConvError::NonFiniteBorder { .. }))
    });
    let mut wrong = Image::zeros(8, 7);
    let mut right = Image::zeros(8, 8);
    t.err(
        "gradients_into, wrong h",
        gradients_into(&img, Border::Zero, &mut wrong, &mut Image::zeros(8, 8)),
        |e| matches!(e, E::Conv(ConvError::ShapeMismatch { got_cols: 7, .. })),
    );
    t.err("gradients_into, wrong v", gradients_into(&img, Border::Zero, &mut right, &mut wrong), |e| {
        matches!(e, E::Conv(ConvError::ShapeMismatch { got_cols: 7, .. }))
    });
    t.err(
        "gradient_orientation_into, wrong output",
        gradient_orientation_into(&img, Border::Zero, &mut wrong),
        |e| matches!(e, E::Conv(ConvError::ShapeMismatch { .. })),
    );
    t.err(
        "harris_response_into, wrong output",
        harris_response_into(&img, &HarrisParams::default(), Border::Zero, &mut wrong),
        |e| matches!(e, E::Conv(ConvError::ShapeMismatch { .. })),
    );
    let mut m = StructureTensor { a: Image::zeros(8, 8), b: Image::zeros(8, 8), c: Image::zeros(7, 8) };
    t.err(
        "structure_tensor_into, wrong c",
        structure_tensor_into(&img, Window::default(), Border::Zero, &mut m),
        |e| matches!(e, E::Conv(ConvError::ShapeMismatch { got_rows: 7, .. })),
    );
    t.err(
        "shi_tomasi_response_into, empty image and output",
        shi_tomasi_response_into(&empty, Window::default(), Border::Zero, &mut Image::zeros(0, 0)),
        |e| matches!(e, E::Conv(ConvError::EmptyImage { .. })),
    );
    let h = |window| HarrisParams { window, k: 0.04 };
    t.err("harris, even box", harris_response(&img, &h(Window::Box { side: 4 }), Border::Zero), |e| {
        matches!(e, E::InvalidWindow { side: 4 })
    });
    // found in review: a huge box side reached `vec!` before any size check
    for side in [usize::MAX, (1 << 40) + 1] {
        t.err("harris, huge box", harris_response(&img, &h(Window::Box { side }), Border::Zero), |e| {
            matches!(e, E::Conv(ConvError::TooLarge { .. }))
        });
        t.err("Window::taps, huge box", Window::Box { side }.taps(), |e| {
            matches!(e, E::Conv(ConvError::TooLarge { .. }))
        });
    }
    t.err(
        "harris, window far larger than the image",
        harris_response(&img, &h(Window::Gaussian { sigma: 1e4 }), Border::Zero),
        |e| matches!(e, E::Conv(ConvError::KernelTooLarge { .. })),
    );
    for k in [0.0, 0.25, f64::NAN, -1.0] {
        t.err(
            "detect_corners, bad k",
            detect_corners(&img, &CornerParams::default().with_k(k), Border::Zero),
            |e| matches!(e, E::InvalidK { .. }),
        );
    }
    t.err(
        "detect_corners, quality above 1",
        detect_corners(&img, &CornerParams::default().with_quality_level(1.5), Border::Zero),
        |e| matches!(e, E::InvalidParameter { name: "quality_level", .. }),
    );
    t.err(
        "detect_corners, NaN distance",
        detect_corners(&img, &CornerParams::default().with_min_distance(f64::NAN), Border::Zero),
        |e| matches!(e, E::InvalidParameter { name: "min_distance", .. }),
    );
    t.err(
        "detect_corners, radius-0 refinement",
        detect_corners(
            &img,
            &CornerParams::default().with_refinement(Refinement::Gradient { radius: 0 }),
            Border::Zero,
        ),
        |e| matches!(e, E::InvalidParameter { .. }),
    );
    let mut r = Image::zeros(9, 9);
    r[(4, 4)] = 1.0;
    r[(1, 1)] = 0.5;
    let whole =
        select_corners(r.view(), &Selection::default().with_nms_radius(usize::MAX).with_min_distance(0.0));
    t.holds(
        "select_corners, nms radius usize::MAX keeps the one maximum",
        whole.is_ok_and(|c| c.len() == 1 && c[0].row == 4.0),
    );
    let corner = |row, col| Corner { row, col, response: 1.0 };
    t.err(
        "refine_corners, NaN position",
        refine_corners(&img, img.view(), &[corner(f32::NAN, 1.0)], Refinement::default(), Border::Zero),
        |e| matches!(e, E::InvalidParameter { name: "corner position", .. }),
    );
    let far = refine_corners(&img, img.view(), &[corner(1e30, -1e30)], Refinement::default(), Border::Zero);
    t.holds("refine_corners, a position far outside keeps it", far.is_ok_and(|c| c[0].row == 1e30));
    let far = refine_corners(&img, img.view(), &[corner(1e30, 3.0)], Refinement::Quadratic, Border::Zero);
    t.holds("refine_corners on the response, far outside: clamped, no panic", far.is_ok());
    // found by fuzzing (fuzz/fuzz_targets/corners.rs): the gradient method could move a
    // corner near the frame out of the image; it now keeps its position
    let mut edge = Image::zeros(6, 6);
    for row in 0..6 {
        edge[(row, 0)] = 1.0;
    }
    let kept = refine_corners(
        &edge,
        edge.view(),
        &[corner(0.0, 0.0)],
        Refinement::Gradient { radius: 5 },
        Border::Zero,
    );
    t.holds(
        "refine_corners keeps corners inside the image",
        kept.is_ok_and(|c| c[0].row >= -0.5 && c[0].col >= -0.5),
    );
    t.err(
        "refine_corners, response of another shape",
        refine_corners(&img, empty.view(), &[], Refinement::Parabola, Border::Zero),
        |e| matches!(e, E::ShapeMismatch { what: "response", .. }),
    );
    t.err(
        "refine_corners, empty image",
        refine_corners(&empty, empty.view(), &[corner(0.0, 0.0)], Refinement::Parabola, Border::Zero),
        |e| matches!(e, E::Conv(ConvError::EmptyImage { .. })),
    );
    for bad in
        [EdgeThreshold::Absolute(f32::NAN), EdgeThreshold::Absolute(-1.0), EdgeThreshold::Quantile(2.0)]
    {
        t.err("edge_points, bad threshold", edge_points(img.view(), bad, 0), |e| {
            matches!(e, E::InvalidParameter { .. })
        });
    }
    t.holds(
        "edge_points, margin beyond the image",
        edge_points(img.view(), EdgeThreshold::Absolute(0.0), usize::MAX).is_ok_and(|p| p.is_empty()),
    );
    t.holds(
        "edge_points of an all-NaN image",
        edge_points(Image::filled(2, 2, f32::NAN).view(), EdgeThreshold::Quantile(0.5), 0)
            .is_ok_and(|p| p.is_empty()),
    );
    // found in review: a response overflowing f32 (contrast 10¹⁰) was skipped silently
    let step = Image::from_fn(20, 20, |_, c| if c < 10 { 0.0 } else { 1e10 });
    t.err(
        "detect_corners, response overflows",
        detect_corners(&step, &CornerParams::default(), Border::Zero),
        |e| matches!(e, E::NonFiniteResponse { .. }),
    );
    let mut nan = Image::zeros(5, 5);
    nan[(2, 3)] = f32::NAN;
    t.err("select_corners, NaN response", select_corners(nan.view(), &Selection::default()), |e| {
        matches!(e, E::NonFiniteResponse { row: 2, col: 3 })
    });
    // an empty image that claims usize::MAX rows of nothing: no loop over its rows (found
    // in review: edge_points walked 2⁶⁴ empty rows)
    let tall = ImageView::new(usize::MAX, 0, &[]).unwrap();
    let p = CornerParams::default();
    t.holds(
        "edge_points, tall empty",
        edge_points(tall, EdgeThreshold::Absolute(0.0), 0).is_ok_and(|v| v.is_empty()),
    );
    t.holds(
        "edge_points, tall empty, quantile",
        edge_points(tall, EdgeThreshold::Quantile(0.5), 0).is_ok_and(|v| v.is_empty()),
    );
    t.holds("select_corners, tall empty", select_corners(tall, &p.selection).is_ok_and(|v| v.is_empty()));
    t.holds("detect_corners, tall empty", detect_corners(tall, &p, Border::Zero).is_ok_and(|v| v.is_empty()));
    t.holds("gradients, tall empty", gradients(tall, Border::Zero).is_err());
    t.holds("harris, tall empty", harris_response(tall, &HarrisParams::default(), Border::Zero).is_err());
    t.holds("smooth, tall empty", smooth(tall, Smoothing::Gaussian3, Border::Zero).is_err());
    t.err("refine_corners, tall empty", refine_corners(tall, tall, &[], p.refinement, Border::Zero), |e| {
        matches!(e, E::Conv(ConvError::EmptyImage { .. }))
    });
    t.holds("Image::from_fn, tall empty", Image::from_fn(usize::MAX, 0, |_, _| 1.0).is_empty());
    t.holds("to_luma8, tall empty", tall.to_luma8().is_empty());
    t.finish("vesta-features");
}

#[test]
fn ransac() {
    use vesta_ransac::rand::{SeedableRng, rngs::StdRng};
    use vesta_ransac::{RansacError as E, *};
    let mut t = Table::default();
    let rng = &mut StdRng::seed_from_u64(1);
    let pts: Vec<DVec2> = (0..10).map(|i| DVec2::new(f64::from(i), 0.0)).collect();
    let p = RansacParams::default();
    t.err("ransac, one point", ransac(&LineEstimator, &pts[..1], &p, rng), |e| {
        matches!(e, E::TooFewPoints { needed: 2, got: 1 })
    });
    t.err("ransac, no points", ransac(&LineEstimator, &[], &p, rng), |e| matches!(e, E::TooFewPoints { .. }));
    let mut nan = pts.clone();
    nan[3].y = f64::NAN;
    t.err("ransac, NaN point", ransac(&LineEstimator, &nan, &p, rng), |e| {
        matches!(e, E::NonFinite { index: 3 })
    });
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        t.err("ransac, bad threshold", ransac(&LineEstimator, &pts, &p.with_threshold(d), rng), |e| {
            matches!(e, E::InvalidParameter { what: "threshold", .. })
        });
    }
    t.err("ransac, no iterations", ransac(&LineEstimator, &pts, &p.with_max_iterations(0), rng), |e| {
        matches!(e, E::InvalidParameter { what: "max_iterations", .. })
    });
    t.err("ransac, confidence above 1", ransac(&LineEstimator, &pts, &p.with_confidence(1.5), rng), |e| {
        matches!(e, E::InvalidParameter { what: "confidence", .. })
    });
    t.err("sequential, one point", sequential(&LineEstimator, &pts[..1], &p, 3, rng), |e| {
        matches!(e, E::TooFewPoints { .. })
    });
    let tc = TrialCount { confidence: 0.99, inlier_ratio: 0.5, sample_size: 2 };
    t.err("trial_count, NaN confidence", trial_count(&TrialCount { confidence: f64::NAN, ..tc }), |e| {
        matches!(e, E::InvalidParameter { .. })
    });
    t.err("trial_count, ratio above 1", trial_count(&TrialCount { inlier_ratio: 1.5, ..tc }), |e| {
        matches!(e, E::InvalidParameter { .. })
    });
    t.holds("Line2::new, subnormal normal", Line2::new(DVec2::new(1e-310, 0.0), 1.0).is_none());
    t.holds("Line2::new, NaN", Line2::new(DVec2::new(f64::NAN, 1.0), 0.0).is_none());
    t.holds(
        "Line2::new, offset overflowing once normalised",
        Line2::new(DVec2::new(1e-300, 0.0), 1e300).is_none(),
    );
    t.holds("Line2::through one point twice", Line2::through(DVec2::ONE, DVec2::ONE).is_none());
    t.holds("Plane3::new, zero normal", Plane3::new(DVec3::ZERO, 1.0).is_none());
    t.holds(
        "Circle2::through collinear points",
        Circle2::through(DVec2::ZERO, DVec2::X, DVec2::X * 2.0).is_none(),
    );
    t.holds(
        "ransac on coincident points: no consensus, not a panic",
        ransac(&LineEstimator, &[DVec2::ONE; 5], &p, rng).is_ok_and(|f| f.is_none()),
    );
    // found in review: the slope form gave Some(NaN) for a near-vertical line or a NaN t
    t.holds(
        "slope_form_squared_distance, m = 1e200",
        slope_form_squared_distance(DVec2::ZERO, DVec2::new(1e-200, 1.0), DVec2::X).is_none(),
    );
    t.holds("slope_form_point, NaN t", slope_form_point(DVec2::ZERO, DVec2::ONE, f64::NAN).is_none());
    t.finish("vesta-ransac");
}

#[test]
fn estimate() {
    use vesta_estimate::faer::{Col, Mat, col, mat};
    use vesta_estimate::{EstimateError as E, LinalgError as L, *};
    let mut t = Table::default();
    let id = Mat::<f64>::identity(2, 2);
    let zero = Col::<f64>::zeros(2);
    t.err("Gaussian, mean of the wrong length", Gaussian::new(col![0.0].as_ref(), id.as_ref()), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    t.err("Gaussian, NaN mean", Gaussian::new(col![f64::NAN, 0.0].as_ref(), id.as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "mean", .. }))
    });
    t.err("Gaussian, asymmetric", Gaussian::new(zero.as_ref(), mat![[1.0, 0.5], [0.0, 1.0]].as_ref()), |e| {
        matches!(e, E::Linalg(L::NotSymmetric { what: "covariance", .. }))
    });
    t.err(
        "Gaussian, negative variance",
        Gaussian::new(zero.as_ref(), mat![[1.0, 0.0], [0.0, -1.0]].as_ref()),
        |e| matches!(e, E::NotPositiveSemiDefinite { what: "covariance", .. }),
    );
    t.err("Gaussian, not square", Gaussian::new(zero.as_ref(), Mat::<f64>::zeros(2, 3).as_ref()), |e| {
        matches!(e, E::Linalg(L::NotSquare { what: "covariance", .. }))
    });
    let g = Gaussian::new(zero.as_ref(), id.as_ref()).unwrap();
    t.err("mahalanobis, NaN point", g.mahalanobis(col![f64::NAN, 0.0].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "point x", .. }))
    });
    t.err("log_pdf, NaN point", g.log_pdf(col![0.0, f64::INFINITY].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { .. }))
    });
    t.err("log_pdf, wrong length", g.log_pdf(col![0.0].as_ref()), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    let singular = Gaussian::new(zero.as_ref(), mat![[1.0, 1.0], [1.0, 1.0]].as_ref()).unwrap();
    t.err("mahalanobis, singular", singular.mahalanobis(zero.as_ref()), |e| matches!(e, E::Singular { .. }));
    t.err("marginal, index out of range", g.marginal(&[2]), |e| {
        matches!(e, E::InvalidIndex { index: 2, .. })
    });
    t.err("marginal, repeated index", g.marginal(&[0, 0]), |e| matches!(e, E::InvalidIndex { .. }));
    t.err("affine, NaN map", g.affine(mat![[f64::NAN, 0.0]].as_ref(), col![0.0].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "A", .. }))
    });
    t.err("from_samples, one sample", Gaussian::from_samples(mat![[1.0, 2.0]].as_ref()), |e| {
        matches!(e, E::Linalg(L::TooFewSamples { .. }))
    });
    t.err(
        "from_samples, overflowing",
        Gaussian::from_samples(mat![[1e308], [-1e308], [1e308]].as_ref()),
        |e| matches!(e, E::Linalg(L::Overflow { .. })),
    );
    let j = JointGaussian::from_linear(&g, mat![[1.0, 0.0]].as_ref(), mat![[1.0]].as_ref()).unwrap();
    t.err("condition, NaN observation", j.condition(col![f64::NAN].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "observation y", .. }))
    });
    t.err(
        "from_linear, H of the wrong width",
        JointGaussian::from_linear(&g, mat![[1.0]].as_ref(), mat![[1.0]].as_ref()),
        |e| matches!(e, E::Linalg(L::DimensionMismatch { what: "columns of H", .. })),
    );
    t.err(
        "from_linear, NaN R",
        JointGaussian::from_linear(&g, mat![[1.0, 0.0]].as_ref(), mat![[f64::NAN]].as_ref()),
        |e| matches!(e, E::Linalg(L::NonFinite { what: "R", .. })),
    );
    let h = mat![[1.0, 0.0]];
    let r = mat![[1.0]];
    t.err(
        "condition_linear, NaN mean",
        condition_linear(
            col![f64::NAN, 0.0].as_ref(),
            id.as_ref(),
            h.as_ref(),
            r.as_ref(),
            col![1.0].as_ref(),
            CovarianceForm::Joseph,
        ),
        |e| matches!(e, E::Linalg(L::NonFinite { what: "mean", .. })),
    );
    t.err(
        "condition_linear, singular S",
        condition_linear(
            zero.as_ref(),
            Mat::<f64>::zeros(2, 2).as_ref(),
            h.as_ref(),
            mat![[0.0]].as_ref(),
            col![1.0].as_ref(),
            CovarianceForm::Joseph,
        ),
        |e| matches!(e, E::Linalg(L::NotPositiveDefinite { index: 0, .. })),
    );
    t.err("InformationEstimator, singular prior", InformationEstimator::new(&singular), |e| {
        matches!(e, E::Singular { what: "prior" })
    });
    let mut est = InformationEstimator::new(&g).unwrap();
    t.err(
        "add_independent, zero variance",
        est.add_independent(h.as_ref(), &[0.0], col![1.0].as_ref()),
        |e| matches!(e, E::Linalg(L::NotPositiveDefinite { what: "variances", .. })),
    );
    t.err("add, NaN measurement", est.add(h.as_ref(), r.as_ref(), col![f64::NAN].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "measurement y", .. }))
    });
    // found by fuzzing (fuzz/fuzz_targets/conditioning.rs): finite input, overflowing result
    t.err("mahalanobis of a point near f64::MAX", g.mahalanobis(col![1e300, -1e300].as_ref()), |e| {
        matches!(e, E::Linalg(L::Overflow { .. }))
    });
    t.err(
        "condition_linear overflowing",
        condition_linear(
            zero.as_ref(),
            id.as_ref(),
            mat![[1e200, 0.0]].as_ref(),
            r.as_ref(),
            col![1e300].as_ref(),
            CovarianceForm::Joseph,
        ),
        |e| matches!(e, E::Linalg(L::Overflow { .. })),
    );
    t.err("stationary_car, no measurements", stationary_car(&g, id.as_ref(), id.as_ref(), &[]), |e| {
        matches!(e, E::Empty)
    });
    // found in review: Λ = Σ₀⁻¹ of a subnormal prior was infinite and reported later as
    // a failed factorisation
    let sub = Gaussian::new(col![0.0].as_ref(), mat![[1e-310]].as_ref()).unwrap();
    t.err("InformationEstimator, Σ₀⁻¹ overflows", InformationEstimator::new(&sub), |e| {
        matches!(e, E::Linalg(L::Overflow { .. }))
    });
    let mut est =
        InformationEstimator::new(&Gaussian::new(col![0.0].as_ref(), mat![[1.0]].as_ref()).unwrap()).unwrap();
    t.err(
        "InformationEstimator::add, Λ overflows",
        est.add(mat![[1.0]].as_ref(), mat![[1e-320]].as_ref(), col![0.0].as_ref()),
        |e| matches!(e, E::Linalg(L::Overflow { .. }) | E::Linalg(L::NotPositiveDefinite { .. })),
    );
    t.err(
        "InformationEstimator::add_independent, Λ overflows",
        est.add_independent(mat![[1e200]].as_ref(), &[1.0], col![0.0].as_ref()),
        |e| matches!(e, E::Linalg(L::Overflow { .. })),
    );
    t.holds(
        "a failed add leaves the estimator",
        est.count() == 0 && est.estimate().is_ok_and(|g| g.cov()[(0, 0)] == 1.0),
    );
    t.finish("vesta-estimate");
}

#[test]
fn kalman() {
    use vesta_kalman::faer::{Col, Mat, col, mat};
    use vesta_kalman::{KalmanError as E, LinalgError as L, *};
    let mut t = Table::default();
    let id = Mat::<f64>::identity(2, 2);
    let c = mat![[1.0, 0.0]];
    let r = mat![[1.0]];
    t.err(
        "LinearSystem, C of the wrong width",
        LinearSystem::new(id.as_ref(), None, mat![[1.0]].as_ref(), id.as_ref(), r.as_ref()),
        |e| matches!(e, E::Linalg(L::DimensionMismatch { what: "columns of C", .. })),
    );
    t.err(
        "LinearSystem, NaN in A",
        LinearSystem::new(
            mat![[f64::NAN, 0.0], [0.0, 1.0]].as_ref(),
            None,
            c.as_ref(),
            id.as_ref(),
            r.as_ref(),
        ),
        |e| matches!(e, E::Linalg(L::NonFinite { what: "A", .. })),
    );
    t.err(
        "LinearSystem, Σw not square",
        LinearSystem::new(id.as_ref(), None, c.as_ref(), Mat::<f64>::zeros(2, 3).as_ref(), r.as_ref()),
        |e| matches!(e, E::Linalg(L::DimensionMismatch { what: "columns of Σw", .. })),
    );
    t.err(
        "LinearSystem, negative Σv",
        LinearSystem::new(id.as_ref(), None, c.as_ref(), id.as_ref(), mat![[-1.0]].as_ref()),
        |e| matches!(e, E::Estimate(EstimateError::NotPositiveSemiDefinite { what: "Σv", .. })),
    );
    let cv = ConstantVelocity::default();
    for bad in [
        cv.with_axes(0),
        cv.with_axes(usize::MAX),
        cv.with_dt(0.0),
        cv.with_dt(f64::NAN),
        cv.with_accel_psd(-1.0),
        cv.with_meas_var(0.0),
    ] {
        t.err("constant_velocity, bad parameter", LinearSystem::constant_velocity(&bad), |e| {
            matches!(e, E::InvalidParameter { .. })
        });
    }
    let sys = LinearSystem::new(id.as_ref(), None, c.as_ref(), id.as_ref(), r.as_ref()).unwrap();
    let prior = Gaussian::new(Col::<f64>::zeros(2).as_ref(), id.as_ref()).unwrap();
    let mut rng = <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(1);
    t.err("simulate, more steps than memory", sys.simulate(&prior, usize::MAX, |_| None, &mut rng), |e| {
        matches!(e, E::InvalidParameter { what: "steps", .. })
    });
    let mut kf = KalmanFilter::new(&prior);
    t.err("update, NaN", kf.update(&sys, col![f64::NAN].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "measurement y", .. }))
    });
    t.err("update, wrong length", kf.update(&sys, col![1.0, 2.0].as_ref()), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    t.err("update_partial, wrong length", kf.update_partial(&sys, &[None, None]), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    let huge =
        LinearSystem::new(mat![[1e200, 0.0], [0.0, 1.0]].as_ref(), None, c.as_ref(), id.as_ref(), r.as_ref())
            .unwrap();
    let before = kf.mean().to_owned();
    t.err("predict, covariance overflowing", kf.predict(&huge, None), |e| {
        matches!(e, E::Linalg(L::Overflow { what: "predicted covariance" }))
    });
    t.holds("a failed predict leaves the estimate", kf.mean() == before.as_ref());
    // found by fuzzing (fuzz/fuzz_targets/kalman.rs): near f64::MAX an off-diagonal entry of
    // the predicted covariance overflowed while the diagonal stayed finite
    let near_max =
        LinearSystem::new(mat![[1.0, 1.0], [0.0, 1.0]].as_ref(), None, c.as_ref(), id.as_ref(), r.as_ref())
            .unwrap();
    let mut kf_max = KalmanFilter::new(
        &Gaussian::new(Col::<f64>::zeros(2).as_ref(), mat![[1e308, -1.7e308], [-1.7e308, 1.7e308]].as_ref())
            .unwrap_or_else(|_| prior.clone()),
    );
    let r_max = kf_max.predict(&near_max, None);
    t.holds(
        "predict near f64::MAX: an error or a finite estimate",
        r_max.is_err()
            || vesta_kalman::faer::Mat::<f64>::from_fn(2, 2, |i, j| kf_max.cov()[(i, j)])
                .norm_max()
                .is_finite(),
    );
    t.err("nees, NaN truth", kf.state().nees(col![f64::NAN, 0.0].as_ref()), |e| {
        matches!(e, E::Linalg(L::NonFinite { .. }))
    });
    let fsys = FixedSystem::<2, 1, 0>::try_from(&huge).unwrap();
    let mut fk = FixedKalman::<2, 1, 0>::new([0.0; 2], small::identity()).unwrap();
    t.err("fixed predict, covariance overflowing", fk.predict(&fsys, &[]), |e| {
        matches!(e, E::Linalg(L::Overflow { what: "predicted covariance" }))
    });
    // found in review: a finite diagonal vouched for NaN off-diagonal entries
    let skew = FixedSystem::<2, 1, 0>::new(
        [[1e50, 0.0], [1e160, -1e160]],
        [[], []],
        [[1.0, 0.0]],
        [[0.0; 2]; 2],
        [[1.0]],
    )
    .unwrap();
    let mut fk = FixedKalman::<2, 1, 0>::new([0.0; 2], [[1e100, 1e100], [1e100, 1e100]]).unwrap();
    t.err("fixed predict, NaN off the diagonal", fk.predict(&skew, &[]), |e| {
        matches!(e, E::Linalg(L::Overflow { what: "predicted covariance" }))
    });
    // found by fuzzing (fuzz/fuzz_targets/kalman.rs): an innovation covariance that
    // overflows to ∞ passed the Cholesky pivot test and gave a log-likelihood of −∞
    let steep =
        LinearSystem::new(id.as_ref(), None, mat![[1e200, 0.0]].as_ref(), id.as_ref(), r.as_ref()).unwrap();
    let fsteep = FixedSystem::<2, 1, 0>::try_from(&steep).unwrap();
    let mut fk = FixedKalman::<2, 1, 0>::new([0.0; 2], [[1e200, 0.0], [0.0, 1.0]]).unwrap();
    t.err("fixed update, S overflowing", fk.update(&fsteep, &[1.0]), |e| {
        matches!(e, E::Linalg(L::Overflow { .. }))
    });
    t.holds("a failed fixed update leaves the estimate", fk.cov()[0][0] == 1e200);
    t.err("FixedSystem, dimension", FixedSystem::<3, 1, 0>::try_from(&sys), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    t.err("FixedKalman::from_gaussian, dimension", FixedKalman::<3, 1, 0>::from_gaussian(&prior), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    // a hand-built run with estimates of two shapes
    let est = |n: usize| StateEstimate { mean: Col::zeros(n), cov: Mat::identity(n, n) };
    let run = FilterRun {
        predicted: vec![est(2), est(3)],
        filtered: vec![est(2), est(2)],
        innovations: vec![None, None],
        log_likelihood: 0.0,
    };
    t.err("rts_smooth, inconsistent run", rts_smooth(&run, |_| &sys), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { .. }))
    });
    // found by fuzzing (fuzz/fuzz_targets/kalman.rs): a huge smoother gain overflowed to Ok(∞)
    let one =
        LinearSystem::new(mat![[1.0]].as_ref(), None, mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), r.as_ref())
            .unwrap();
    let e1 = |m: f64, v: f64| StateEstimate { mean: col![m], cov: mat![[v]] };
    let steep = FilterRun {
        predicted: vec![e1(0.0, 1.0), e1(1.0, 1e-300)],
        filtered: vec![e1(0.0, 1e300), e1(2.0, 1.0)],
        innovations: vec![None, None],
        log_likelihood: 0.0,
    };
    t.err("rts_smooth, overflowing gain", rts_smooth(&steep, |_| &one), |e| {
        matches!(e, E::Linalg(L::Overflow { .. }))
    });
    let empty = FilterRun { predicted: vec![], filtered: vec![], innovations: vec![], log_likelihood: 0.0 };
    t.err("rts_smooth, empty run", rts_smooth(&empty, |_| &sys), |e| matches!(e, E::Sequence { .. }));
    t.err("filter, no observations", filter(KalmanFilter::new(&prior), |_| &sys, |_| None, &[]), |e| {
        matches!(e, E::Sequence { .. })
    });
    t.err("chi_square_quantile, p = 1", chi_square_quantile(2, 1.0), |e| {
        matches!(e, E::InvalidParameter { .. })
    });
    t.err("chi_square_quantile, no degrees of freedom", chi_square_quantile(0, 0.5), |e| {
        matches!(e, E::InvalidParameter { .. })
    });
    // found in review: large dof hung (log Γ by a loop of dof/2 steps, series without end)
    t.err("chi_square_quantile, dof = usize::MAX", chi_square_quantile(usize::MAX, 0.5), |e| {
        matches!(e, E::InvalidParameter { .. })
    });
    t.holds(
        "chi_square_quantile, dof = 10⁶",
        chi_square_quantile(1_000_000, 0.5).is_ok_and(|q| (q - 999_999.33).abs() < 0.1),
    );
    // found in review: a 1e200 deviation gave NEES Ok(∞)
    t.err("nees, overflow", kf.state().nees(col![1e200, 0.0].as_ref()), |e| {
        matches!(e, E::Linalg(L::Overflow { .. }))
    });
    // found in review: simulate aborted on allocation (the cap counted values, not bytes)
    let one =
        LinearSystem::new(mat![[1.0]].as_ref(), None, mat![[1.0]].as_ref(), mat![[1.0]].as_ref(), r.as_ref())
            .unwrap();
    let p1 = Gaussian::new(col![0.0].as_ref(), mat![[1.0]].as_ref()).unwrap();
    t.err("simulate, 2³⁰ steps of a scalar system", one.simulate(&p1, 1 << 30, |_| None, &mut rng), |e| {
        matches!(e, E::InvalidParameter { what: "steps", .. })
    });
    // parameters in range whose products overflow are blamed by name
    for (cv, what) in [
        (ConstantVelocity::default().with_dt(1e103), "dt"),
        (ConstantVelocity::default().with_dt(10.0).with_accel_psd(f64::MAX), "accel_psd"),
    ] {
        t.err(
            "constant_velocity, overflowing product",
            LinearSystem::constant_velocity(&cv),
            |e| matches!(e, E::InvalidParameter { what: w, .. } if *w == what),
        );
    }
    // found in review: a hand-built run's last step was never checked
    let bad_last = FilterRun {
        predicted: vec![StateEstimate { mean: col![0.0, 0.0], cov: id.clone() }],
        filtered: vec![StateEstimate { mean: col![f64::NAN, 0.0], cov: id.clone() }],
        innovations: vec![None],
        log_likelihood: 0.0,
    };
    t.err("rts_smooth, NaN last step", rts_smooth(&bad_last, |_| &sys), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "filtered", .. }))
    });
    // the filter bank: each bad input names the filter (and the step) at fault
    let fsys = FixedSystem::<2, 1, 0>::try_from(&sys).unwrap();
    let mut bank = KalmanBank::shared(&fsys);
    for i in 0..10 {
        bank.push(&FixedKalman::new([f64::from(i), 0.0], small::identity()).unwrap()).unwrap();
    }
    let mut ys = vec![[1.0]; 10];
    ys[6] = [f64::NAN];
    t.err("KalmanBank::step, NaN in one filter", bank.step(&ys, None, None), |e| {
        matches!(e, E::InFilter { filter: 6, step: 0, .. })
    });
    t.err("KalmanBank::update, too few measurements", bank.update(&ys[..9], None), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { expected: 10, got: 9, .. }))
    });
    t.err(
        "KalmanBank::update, masks of the wrong length",
        bank.update(&[[1.0]; 10], Some(&[[true]; 11])),
        |e| matches!(e, E::Linalg(L::DimensionMismatch { .. })),
    );
    t.err("KalmanBank::run, not a whole number of steps", bank.run(&[[1.0]; 25], None, None), |e| {
        matches!(e, E::Sequence { .. })
    });
    t.err("KalmanBank::mean, past the last filter", bank.mean(10), |e| {
        matches!(e, E::NoSuchFilter { index: 10, len: 10 })
    });
    t.err("KalmanBank::swap_remove, past the last filter", bank.swap_remove(usize::MAX), |e| {
        matches!(e, E::NoSuchFilter { .. })
    });
    t.err(
        "KalmanBank::push_with_system, shared bank",
        bank.push_with_system(&bank.filter(0).unwrap(), &fsys),
        |e| matches!(e, E::Bank { .. }),
    );
    let huge1 = FixedSystem::<2, 1, 0>::try_from(&huge).unwrap();
    let mut per = KalmanBank::per_filter();
    per.push_with_system(&bank.filter(0).unwrap(), &fsys).unwrap();
    per.push_with_system(&bank.filter(1).unwrap(), &huge1).unwrap();
    t.err(
        "KalmanBank::predict, one filter overflowing",
        per.predict(None),
        |e| matches!(e, E::FiltersFailed { failures } if failures.len() == 1 && failures[0].filter == 1),
    );
    t.finish("vesta-kalman");
}

#[test]
fn kalman_nonlinear() {
    use vesta_kalman::faer::{Col, Mat, col};
    use vesta_kalman::nonlinear::*;
    use vesta_kalman::{Gaussian, KalmanError as E, LinalgError as L, SMat};
    let mut t = Table::default();
    let p0 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let motion = Unicycle { noise_density: [1e-3, 1e-3, 1e-4] };
    let sensor = RangeBearing::<2, 4>::new([[1.0, 2.0], [-3.0, 1.0]], 0.01, 1e-3).unwrap();
    t.err("FixedEkf::new, NaN mean", FixedEkf::new([f64::NAN, 0.0, 0.0], p0), |e| {
        matches!(e, E::Linalg(L::NonFinite { .. }))
    });
    t.err(
        "FixedEkf::new, negative variance",
        FixedEkf::new([0.0; 3], [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        |e| matches!(e, E::Estimate(_)),
    );
    t.err(
        "FixedUkf::new, alpha 0",
        FixedUkf::new([0.0; 3], p0, SigmaPoints::Merwe { alpha: 0.0, beta: 2.0, kappa: 0.0 }),
        |e| matches!(e, E::InvalidParameter { what: "alpha", .. }),
    );
    t.err(
        "FixedUkf::new, kappa = -n",
        FixedUkf::new([0.0; 3], p0, SigmaPoints::Julier { kappa: -3.0 }),
        |e| matches!(e, E::InvalidParameter { what: "kappa", .. }),
    );
    t.err(
        "SigmaPoints::weights, beta NaN",
        SigmaPoints::Merwe { alpha: 1.0, beta: f64::NAN, kappa: 0.0 }.weights(3),
        |e| matches!(e, E::InvalidParameter { what: "beta", .. }),
    );
    t.err(
        "FixedEkf::with_iterations, 0",
        FixedEkf::new([0.0; 3], p0).unwrap().with_iterations(0, 0.0),
        |e| matches!(e, E::InvalidParameter { what: "max_iterations", .. }),
    );
    t.err("RangeBearing::new, M != 2L", RangeBearing::<2, 3>::new([[0.0; 2]; 2], 0.01, 1e-3), |e| {
        matches!(e, E::InvalidParameter { what: "measurement size M", .. })
    });
    t.err(
        "RangeBearing::new, infinite landmark",
        RangeBearing::<1, 2>::new([[f64::INFINITY, 0.0]], 0.01, 1e-3),
        |e| matches!(e, E::InvalidParameter { what: "landmark", .. }),
    );
    t.err(
        "RangeBearing::new, zero bearing variance",
        RangeBearing::<1, 2>::new([[1.0, 0.0]], 0.01, 0.0),
        |e| matches!(e, E::InvalidParameter { what: "bearing_var", .. }),
    );
    let mut ekf = FixedEkf::new([0.0; 3], p0).unwrap().with_space(Unicycle::POSE);
    let mut ukf = FixedUkf::new([0.0; 3], p0, SigmaPoints::Julier { kappa: 0.0 }).unwrap();
    t.err("FixedEkf::predict, NaN input", ekf.predict(&motion, &[f64::NAN, 0.0], 0.1), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "control input u", .. }))
    });
    t.err("FixedUkf::predict, infinite dt", ukf.predict(&motion, &[1.0, 0.0], f64::INFINITY), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "time step dt", .. }))
    });
    t.err("FixedEkf::update, NaN measurement", ekf.update(&sensor, &[1.0, f64::NAN, 1.0, 1.0]), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "measurement y", row: 1, .. }))
    });
    t.err(
        "FixedUkf::update_partial, infinite component",
        ukf.update_partial(&sensor, &[None, Some(f64::INFINITY), None, None]),
        |e| matches!(e, E::Linalg(L::NonFinite { what: "measurement y", row: 1, .. })),
    );
    t.holds(
        "FixedEkf::update_partial, nothing present is Ok(None)",
        matches!(ekf.update_partial(&sensor, &[None; 4]), Ok(None)),
    );
    // a robot at a landmark: the bearing's derivative is 0/0
    let at_landmark = RangeBearing::<1, 2>::new([[0.0, 0.0]], 0.01, 1e-3).unwrap();
    t.err("FixedEkf::update, at the landmark", ekf.update(&at_landmark, &[0.0, 0.0]), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "Jacobian H of the measurement model", .. }))
    });
    // huge but finite: the predicted covariance overflows and is reported, never Ok(∞)
    let huge = [[1e300, 0.0, 0.0], [0.0, 1e300, 0.0], [0.0, 0.0, 1.0]];
    struct Stretch;
    impl ProcessModel<3, 2> for Stretch {
        fn f<S: Real>(&self, x: &[S; 3], _u: &[f64; 2], _dt: f64) -> [S; 3] {
            [x[0] * 1e10, x[1], x[2]]
        }
        fn noise(&self, _x: &[f64; 3], _u: &[f64; 2], _dt: f64) -> SMat<3, 3> {
            [[0.0; 3]; 3]
        }
    }
    let mut big = FixedEkf::new([0.0; 3], huge).unwrap();
    t.err("FixedEkf::predict, covariance overflows", big.predict(&Stretch, &[0.0; 2], 1.0), |e| {
        matches!(e, E::Linalg(L::Overflow { what: "predicted covariance" }))
    });
    let mut bigu = FixedUkf::new([0.0; 3], huge, SigmaPoints::Julier { kappa: 0.0 }).unwrap();
    t.err("FixedUkf::predict, sigma point overflows", bigu.predict(&Stretch, &[0.0; 2], 1.0), |e| {
        matches!(
            e,
            E::Linalg(L::NonFinite { what: "process model f(x, u, dt)", .. }) | E::Linalg(L::Overflow { .. })
        )
    });
    t.err("nonlinear::filter, no observations", filter(ekf, &motion, &sensor, |_| [0.0; 2], 0.1, &[]), |e| {
        matches!(e, E::Sequence { .. })
    });
    let mut run = filter(ekf, &motion, &sensor, |_| [1.0, 0.0], 0.1, &[[None; 4], [None; 4]]).unwrap();
    run.filtered[0].mean[2] = f64::NAN;
    t.err("nonlinear::rts_smooth, NaN in the run", rts_smooth(&run, &Unicycle::POSE), |e| {
        matches!(e, E::Linalg(L::NonFinite { what: "filtered", .. }))
    });
    t.holds("wrap_angle(NaN) is NaN (documented)", wrap_angle(f64::NAN).is_nan());
    t.holds("wrap_angle(1e300) is in (−π, π]", {
        let w = wrap_angle(1e300);
        w > -std::f64::consts::PI && w <= std::f64::consts::PI
    });
    t.holds(
        "check_jacobian of a NaN entry reports NaN",
        check_jacobian(|x: &[f64; 1]| [x[0]], &[[f64::NAN]], &[0.0]).error.is_nan(),
    );
    // the general path: shapes are checked
    let prior = Gaussian::standard(3);
    let (dm, ds) = (AsDyn::<_, 3, 2>::new(motion), AsDyn::<_, 3, 4>::new(sensor));
    let mut g = Ekf::new(&prior);
    t.err("Ekf::predict, input of the wrong length", g.predict(&dm, Some(col![1.0].as_ref()), 0.1), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { what: "control input u", .. }))
    });
    t.err("Ekf::update, measurement of the wrong length", g.update(&ds, Col::zeros(3).as_ref()), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { what: "measurement y", .. }))
    });
    let mut g4 = Ukf::new(&Gaussian::standard(4), SigmaPoints::Julier { kappa: 0.0 }).unwrap();
    t.err("Ukf::predict, model of another state size", g4.predict(&dm, None, 0.1), |e| {
        matches!(e, E::Linalg(L::DimensionMismatch { what: "state of the process model", .. }))
    });
    let singular = Gaussian::new(Col::zeros(3).as_ref(), Mat::from_fn(3, 3, |_, _| 1.0).as_ref()).unwrap();
    let mut gs = Ukf::new(&singular, SigmaPoints::Julier { kappa: 0.0 }).unwrap();
    t.err("Ukf::update, covariance not positive definite", gs.update(&ds, Col::zeros(4).as_ref()), |e| {
        matches!(e, E::Linalg(L::NotPositiveDefinite { what: "covariance Σ for the sigma points", .. }))
    });
    t.finish("vesta-kalman nonlinear");
}

/// The words a user reads: each message names the argument at fault and says what is
/// wrong with it in the terms of the maths (a NaN is a NaN, a negative variance is a
/// negative variance), not in the terms of the step that tripped over it.
#[test]
fn messages() {
    use vesta_kalman::faer::{Mat, col, mat};
    use vesta_kalman::*;
    let i2 = Mat::<f64>::identity(2, 2);
    let z = col![0.0, 0.0];
    let nan = mat![[f64::NAN, 0.0], [0.0, 1.0]];
    let neg = mat![[-1.0, 0.0], [0.0, 1.0]];
    let system = |sw: Mat<f64>, sv: Mat<f64>, c: Mat<f64>| {
        LinearSystem::new(i2.as_ref(), None, c.as_ref(), sw.as_ref(), sv.as_ref()).unwrap_err().to_string()
    };
    let condition = |mean: &vesta_kalman::faer::Col<f64>, cov: &Mat<f64>, h: &Mat<f64>, r: &Mat<f64>| {
        let y = col![1.0, 2.0];
        vesta_estimate::condition_linear(
            mean.as_ref(),
            cov.as_ref(),
            h.as_ref(),
            r.as_ref(),
            y.as_ref(),
            CovarianceForm::Joseph,
        )
        .unwrap_err()
        .to_string()
    };
    let cases = [
        // Σw and Σv are told apart
        (system(nan.clone(), i2.clone(), i2.clone()), "Σw entry (0, 0) is not finite"),
        (system(i2.clone(), nan.clone(), i2.clone()), "Σv entry (0, 0) is not finite"),
        (
            system(i2.clone(), neg.clone(), i2.clone()),
            "Σv is not positive semi-definite: smallest eigenvalue -1e0",
        ),
        // a NaN in C or H is a NaN, not a failed pivot
        (system(i2.clone(), i2.clone(), nan.clone()), "C entry (0, 0) is not finite"),
        (condition(&z, &i2, &nan, &i2), "H entry (0, 0) is not finite"),
        // R's faults are R's, not the innovation covariance's
        (condition(&z, &i2, &i2, &nan), "R entry (0, 0) is not finite"),
        (condition(&z, &i2, &i2, &neg), "R entry (0, 0) is a variance and is negative: -1e0"),
        (condition(&z, &neg, &i2, &i2), "covariance entry (0, 0) is a variance and is negative: -1e0"),
        // an off-diagonal NaN of the prior is blamed on the prior, not on an overflow
        (
            condition(&z, &mat![[1.0, f64::NAN], [f64::NAN, 1.0]], &i2, &i2),
            "covariance entry (0, 1) is not finite",
        ),
        (condition(&col![f64::NAN, 0.0], &i2, &i2, &i2), "mean entry (0, 0) is not finite"),
        // a zero variance is allowed; the singular result is called singular where it matters
        (
            Gaussian::new(z.as_ref(), Mat::zeros(2, 2).as_ref())
                .unwrap()
                .log_pdf(z.as_ref())
                .unwrap_err()
                .to_string(),
            "covariance is singular: no density",
        ),
    ];
    let wrong: Vec<String> = cases
        .iter()
        .filter(|(got, want)| got != want)
        .map(|(got, want)| format!("want {want:?}\n got {got:?}"))
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

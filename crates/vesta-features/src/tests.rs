//! Tests by construction: flat images, ramps, step edges and checkerboards whose
//! gradients and corners are known exactly, with seeded noise where it matters.

use crate::*;
use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use vesta_conv::{convolve, kernels};

fn noisy(img: &Image, sigma: f32, seed: u64) -> Image {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = Normal::new(0.0f32, sigma).unwrap();
    Image::from_fn(img.rows(), img.cols(), |x, y| img[(x, y)] + n.sample(&mut rng))
}

/// A checkerboard of `n × n` squares of `s` pixels, values 0 and 1. Square edges lie
/// between pixels, so the interior corners are at `(k·s − ½, l·s − ½)`, `k, l ∈ 1..n`.
fn checkerboard(n: usize, s: usize) -> Image {
    Image::from_fn(n * s, n * s, |x, y| ((x / s + y / s) % 2) as f32)
}

fn interior_corners(n: usize, s: usize) -> Vec<(f32, f32)> {
    let mut v = Vec::new();
    for k in 1..n {
        for l in 1..n {
            v.push(((k * s) as f32 - 0.5, (l * s) as f32 - 0.5));
        }
    }
    v
}

/// Every expected corner is matched by exactly one detection within `tol`, and every
/// detection matches an expected corner.
fn assert_matches(found: &[Corner], want: &[(f32, f32)], tol: f32) {
    for &(r, c) in want {
        let hits = found.iter().filter(|k| (k.row - r).hypot(k.col - c) <= tol).count();
        let nearest =
            found.iter().min_by(|a, b| (a.row - r).hypot(a.col - c).total_cmp(&(b.row - r).hypot(b.col - c)));
        assert_eq!(hits, 1, "corner ({r}, {c}): {hits} detections within {tol}; nearest {nearest:?}");
    }
    for k in found {
        assert!(
            want.iter().any(|&(r, c)| (k.row - r).hypot(k.col - c) <= tol),
            "spurious corner at ({}, {}) with response {}",
            k.row,
            k.col,
            k.response
        );
    }
}

#[test]
fn flat_image_is_unchanged_away_from_the_border() {
    let flat = Image::filled(12, 15, 0.7);
    for s in [Smoothing::Gaussian3, Smoothing::Average3, Smoothing::Gaussian { sigma: 1.3 }] {
        let out = smooth(&flat, s, Border::Zero).unwrap();
        let r = s.radius().unwrap();
        for x in r..12 - r {
            for y in r..15 - r {
                assert!((out[(x, y)] - 0.7).abs() < 2e-7, "{s:?} at ({x}, {y})");
            }
        }
        // and the zero padding darkens the frame, as it must
        assert!(out[(0, 0)] < 0.7);
    }
}

/// The homework's Q2 in numbers: on a noisy vertical step edge, per unit of remaining
/// noise, the Gaussian keeps the edge sharper than the average.
#[test]
fn gaussian_keeps_edges_sharper_than_the_average() {
    let (rows, cols, edge) = (200, 40, 20);
    let clean = Image::from_fn(rows, cols, |_, y| if y >= edge { 1.0 } else { 0.0 });
    let img = noisy(&clean, 0.1, 7);
    let measure = |s: Smoothing| {
        let out = smooth(&img, s, Border::Replicate).unwrap();
        // noise left: standard deviation in the flat left half, away from the edge
        let flat: Vec<f64> =
            (0..rows).flat_map(|x| (2..12).map(move |y| (x, y))).map(|p| f64::from(out[p])).collect();
        let mean = flat.iter().sum::<f64>() / flat.len() as f64;
        let sd = (flat.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (flat.len() - 1) as f64).sqrt();
        // sharpness: the mean jump between the two pixels that straddle the edge
        let jump =
            (0..rows).map(|x| f64::from(out[(x, edge)] - out[(x, edge - 1)])).sum::<f64>() / rows as f64;
        (sd, jump)
    };
    let (sd_g, jump_g) = measure(Smoothing::Gaussian3);
    let (sd_a, jump_a) = measure(Smoothing::Average3);
    // in theory: noise factor √(Σw²) = 0.375 (Gaussian) vs 0.333 (average); jump 1/2 vs 1/3
    assert!((sd_g / 0.1 - 0.375).abs() < 0.04, "{sd_g}");
    assert!((sd_a / 0.1 - 0.333).abs() < 0.04, "{sd_a}");
    assert!((jump_g - 0.5).abs() < 0.02 && (jump_a - 1.0 / 3.0).abs() < 0.02, "{jump_g} {jump_a}");
    assert!(
        jump_g / sd_g > 1.2 * (jump_a / sd_a),
        "edge per noise: gaussian {} average {}",
        jump_g / sd_g,
        jump_a / sd_a
    );
}

#[test]
fn fused_gradients_equal_the_convolutions() {
    // integer image: every sum is exact, so the fused pass and the convolutions agree bitwise
    let img = Image::from_fn(37, 70, |x, y| ((x * 7 + y * 13) % 11) as f32);
    for b in [Border::Zero, Border::Reflect101, Border::Replicate, Border::Wrap, Border::Constant(3.0)] {
        let g = gradients(&img, b).unwrap();
        assert_eq!(g.h, convolve(&img, &kernels::sobel_h(), b).unwrap(), "{b:?}");
        assert_eq!(g.v, convolve(&img, &kernels::sobel_v(), b).unwrap(), "{b:?}");
        let m = gradient_magnitude(&img, b).unwrap();
        let o = gradient_orientation(&img, b).unwrap();
        for p in 0..img.data().len() {
            let (h, v) = (g.h.data()[p], g.v.data()[p]);
            assert!((m.data()[p] - h.hypot(v)).abs() <= 1e-6 * h.hypot(v), "{b:?}");
            assert_eq!(o.data()[p], v.atan2(h));
        }
    }
}

#[test]
fn ramp_has_constant_gradient_inside() {
    // I(x, y) = 0.3x + 0.4y: ∇h = −8·0.4, ∇v = −8·0.3, magnitude 8·0.5 = 4
    let ramp = Image::from_fn(20, 50, |x, y| 0.3 * x as f32 + 0.4 * y as f32);
    let m = gradient_magnitude(&ramp, Border::Zero).unwrap();
    let o = gradient_orientation(&ramp, Border::Zero).unwrap();
    for x in 1..19 {
        for y in 1..49 {
            assert!((m[(x, y)] - 4.0).abs() < 2e-4, "({x}, {y}) {}", m[(x, y)]);
            assert!((o[(x, y)] - (-0.3f32).atan2(-0.4)).abs() < 1e-4);
        }
    }
    // the zero border is an edge: the frame differs
    assert!((m[(0, 10)] - 4.0).abs() > 1.0);
}

#[test]
fn response_signs() {
    let img = checkerboard(4, 12);
    let r = harris_response(&img, &HarrisParams::default(), Border::Replicate).unwrap();
    let st = shi_tomasi_response(&img, Window::default(), Border::Replicate).unwrap();
    // corner between pixels 11 and 12
    assert!(r[(11, 11)] > 0.0 && st[(11, 11)] > 0.0);
    // on an edge, halfway between corners
    assert!(r[(11, 5)] < 0.0, "{}", r[(11, 5)]);
    assert!(st[(11, 5)].abs() < 1e-3 * st[(11, 11)]);
    // flat: the centre of a square
    assert!(r[(5, 5)].abs() < 1e-6 * r[(11, 11)] && st[(5, 5)].abs() < 1e-6);
}

#[test]
fn box_window_matches_its_definition() {
    // structure tensor with a 3x3 box, against the gradient images summed by hand
    let img = Image::from_fn(9, 11, |x, y| ((x * x + 3 * y) % 7) as f32 * 0.25);
    let b = Border::Reflect;
    let t = structure_tensor(&img, Window::Box { side: 3 }, b).unwrap();
    // everything as on the extended image: gradients of the image padded by the rule
    let read = |p: isize, q: isize| {
        let (i, j) = (b.map_index(p, 9).unwrap(), b.map_index(q, 11).unwrap());
        f64::from(img[(i, j)])
    };
    let grad = |p: isize, q: isize| {
        let s = [1.0, 2.0, 1.0];
        let mut h = 0.0;
        let mut v = 0.0;
        for i in -1..=1isize {
            h += s[(i + 1) as usize] * (read(p - i, q - 1) - read(p - i, q + 1));
            v += s[(i + 1) as usize] * (read(p - 1, q - i) - read(p + 1, q - i));
        }
        (h, v)
    };
    for x in 0..9isize {
        for y in 0..11isize {
            let (mut a, mut bb, mut c) = (0.0, 0.0, 0.0);
            for u in -1..=1 {
                for w in -1..=1 {
                    let (h, v) = grad(x + u, y + w);
                    a += h * h / 9.0;
                    bb += v * v / 9.0;
                    c += h * v / 9.0;
                }
            }
            let p = (x as usize, y as usize);
            let tol = 1e-4 * (1.0 + a.abs() + bb.abs());
            assert!((f64::from(t.a[p]) - a).abs() < tol, "A at {p:?}: {} vs {a}", t.a[p]);
            assert!((f64::from(t.b[p]) - bb).abs() < tol);
            assert!((f64::from(t.c[p]) - c).abs() < tol);
        }
    }
}

#[test]
fn checkerboard_corners_are_found_to_a_quarter_pixel() {
    let (n, s) = (8, 10);
    let want = interior_corners(n, s);
    let params = CornerParams::default().with_min_distance(4.0).with_refinement(Refinement::Parabola);
    let blurred = smooth(&checkerboard(n, s), Smoothing::Gaussian { sigma: 1.0 }, Border::Replicate).unwrap();
    let gauss = |sigma| HarrisParams { window: Window::Gaussian { sigma }, k: 0.04 };
    let box3 = HarrisParams { window: Window::Box { side: 3 }, k: 0.05 };
    // The integration window must be wider than the derivative scale (Sobel's own plus
    // the blur): a narrower one splits a blurred X-junction's response into a ring of
    // four peaks about 1.5 px from the corner, on the diagonals. So the sharp board is
    // tested with small windows, the blurred boards (blur σ = 1) with σ = 2.
    // The parabola fit is exact on the symmetric peaks of clean boards; on noisy ones the
    // gradient method (cornerSubPix's) is needed for a quarter pixel.
    let gradient = CornerParams { refinement: Refinement::Gradient { radius: 3 }, ..params };
    let cases = [
        ("sharp", checkerboard(n, s), vec![gauss(1.0), gauss(2.0), box3], vec![params, gradient]),
        ("blurred", blurred.clone(), vec![gauss(2.0)], vec![params, gradient]),
        ("blurred and noisy", noisy(&blurred, 0.02, 11), vec![gauss(2.0)], vec![gradient]),
        ("noisy", noisy(&checkerboard(n, s), 0.05, 12), vec![gauss(1.0), gauss(2.0)], vec![gradient]),
    ];
    for (name, img, windows, selections) in cases {
        for harris in windows {
            for select in &selections {
                let found =
                    detect_corners(&img, &CornerParams { harris, ..*select }, Border::Replicate).unwrap();
                assert_eq!(found.len(), want.len(), "{name} {harris:?} {select:?}");
                assert_matches(&found, &want, 0.25);
            }
        }
    }
}

#[test]
fn rotating_the_board_rotates_the_corners() {
    // a board with unequal squares so that the rotation is not a symmetry
    let img = Image::from_fn(60, 84, |x, y| ((x / 12 + y / 14) % 2) as f32);
    let rot = Image::from_fn(84, 60, |x, y| img[(59 - y, x)]); // 90° clockwise: (x, y) ← (59 − y, x)
    let p = CornerParams::default().with_min_distance(4.0);
    let a = detect_corners(&img, &p, Border::Replicate).unwrap();
    let b = detect_corners(&rot, &p, Border::Replicate).unwrap();
    assert_eq!(a.len(), 4 * 5);
    // (r, c) in the original is (c, 59 − r) in the rotated image
    let mapped: Vec<(f32, f32)> = a.iter().map(|k| (k.col, 59.0 - k.row)).collect();
    assert_matches(&b, &mapped, 1e-3);
}

#[test]
fn empty_and_constant_images_have_no_corners() {
    let p = CornerParams::default();
    assert!(detect_corners(&Image::zeros(0, 0), &p, Border::Zero).unwrap().is_empty());
    assert!(detect_corners(&Image::filled(30, 30, 0.4), &p, Border::Replicate).unwrap().is_empty());
    assert!(select_corners(Image::zeros(0, 7).view(), &p.selection).unwrap().is_empty());
}

#[test]
fn selection_rules() {
    // hand-made response: two peaks 3 px apart, one weak peak, a plateau of two
    let mut r = Image::zeros(20, 20);
    r[(5, 5)] = 10.0;
    r[(5, 8)] = 9.0;
    r[(15, 15)] = 0.05; // below 1 % of the maximum
    r[(12, 3)] = 4.0;
    r[(12, 4)] = 4.0; // plateau: the first in raster order wins
    let none = Selection { min_distance: 0.0, ..Selection::default() };
    let got: Vec<(f32, f32)> =
        select_corners(r.view(), &none).unwrap().iter().map(|k| (k.row, k.col)).collect();
    assert_eq!(got, [(5.0, 5.0), (5.0, 8.0), (12.0, 3.0)]);
    let spaced = Selection { min_distance: 4.0, ..none };
    let got: Vec<(f32, f32)> =
        select_corners(r.view(), &spaced).unwrap().iter().map(|k| (k.row, k.col)).collect();
    assert_eq!(got, [(5.0, 5.0), (12.0, 3.0)]);
    let one = Selection { max_corners: Some(1), ..none };
    assert_eq!(select_corners(r.view(), &one).unwrap().len(), 1);
    // the margin excludes candidates, not neighbours: (12, 3) is excluded and still
    // suppresses its plateau twin (12, 4)
    let margin = Selection { margin: Some(4), ..none };
    let got: Vec<(f32, f32)> =
        select_corners(r.view(), &margin).unwrap().iter().map(|k| (k.row, k.col)).collect();
    assert_eq!(got, [(5.0, 5.0), (5.0, 8.0)]);
}

#[test]
fn refinements_find_the_vertex() {
    // R = 10 − (x − 7.3)² − 2(y − 4.6)² − c (x − 7.3)(y − 4.6)
    let quad = |c: f32| {
        Image::from_fn(15, 12, move |x, y| {
            let (dx, dy) = (x as f32 - 7.3, y as f32 - 4.6);
            10.0 - dx * dx - 2.0 * dy * dy - c * dx * dy
        })
    };
    let at = |img: &Image, refinement| {
        let peak = select_corners(img.view(), &Selection::default()).unwrap();
        let k = refine_corners(img, img.view(), &peak, refinement, Border::Zero).unwrap()[0];
        (k.row, k.col)
    };
    let near = |(r, c): (f32, f32)| (r - 7.3).abs() < 1e-4 && (c - 4.6).abs() < 1e-4;
    // no cross term: both are exact
    assert!(near(at(&quad(0.0), Refinement::Parabola)));
    assert!(near(at(&quad(0.0), Refinement::Quadratic)));
    // with a cross term only the 2-D fit is
    assert!(near(at(&quad(1.0), Refinement::Quadratic)));
    assert!(!near(at(&quad(1.0), Refinement::Parabola)));
    assert_eq!(at(&quad(1.0), Refinement::None), (7.0, 5.0));
}

#[test]
fn bad_input_is_typed() {
    let img = Image::filled(5, 5, 1.0);
    let e = Image::zeros(0, 3);
    assert!(matches!(gradients(&e, Border::Zero).unwrap_err(), FeaturesError::Conv(_)));
    assert!(matches!(
        harris_response(&e, &HarrisParams::default(), Border::Zero).unwrap_err(),
        FeaturesError::Conv(_)
    ));
    for sigma in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            smooth(&img, Smoothing::Gaussian { sigma }, Border::Zero).unwrap_err(),
            FeaturesError::Conv(ConvError::InvalidSigma { .. })
        ));
        let h = HarrisParams { window: Window::Gaussian { sigma }, k: 0.04 };
        assert!(matches!(
            harris_response(&img, &h, Border::Zero).unwrap_err(),
            FeaturesError::Conv(ConvError::InvalidSigma { .. })
        ));
    }
    for side in [0, 2, 4] {
        let h = HarrisParams { window: Window::Box { side }, k: 0.04 };
        assert_eq!(
            harris_response(&img, &h, Border::Zero).unwrap_err(),
            FeaturesError::InvalidWindow { side }
        );
    }
    for k in [0.0, -0.1, 0.25, 1.0, f64::NAN] {
        assert!(matches!(
            detect_corners(&img, &CornerParams::default().with_k(k), Border::Zero).unwrap_err(),
            FeaturesError::InvalidK { .. }
        ));
    }
    let q = Selection { quality_level: 1.5, ..Selection::default() };
    assert!(matches!(
        select_corners(img.view(), &q).unwrap_err(),
        FeaturesError::InvalidParameter { name: "quality_level", .. }
    ));
    let d = Selection { min_distance: f64::NAN, ..Selection::default() };
    assert!(matches!(
        select_corners(img.view(), &d).unwrap_err(),
        FeaturesError::InvalidParameter { name: "min_distance", .. }
    ));
}

/// Rows of the tensor finished in blocks (the default) and one at a time (forced with
/// `FORCE_ONE_ROW`) give the same bits: for heights that leave every remainder of a
/// block, widths below, at and beyond a vector chunk, every window kind, output and border.
#[test]
fn blocks_of_rows_give_the_row_by_row_bits() {
    let windows = [Window::Box { side: 1 }, Window::Box { side: 3 }, Window::Gaussian { sigma: 1.0 }];
    for (rows, cols) in (1..=11).map(|r| (r, 37)).chain([(5, 1), (12, 32), (20, 70)]) {
        let img = Image::from_fn(rows, cols, |x, y| (((x * 7919 + y * 104729) % 1000) as f32 / 1000.0) - 0.3);
        for w in windows {
            for b in [
                Border::Zero,
                Border::Constant(0.7),
                Border::Replicate,
                Border::Reflect,
                Border::Reflect101,
                Border::Wrap,
            ] {
                let p = HarrisParams::default().with_window(w);
                let run = || {
                    let m = structure_tensor(&img, w, b).unwrap();
                    let mut into = m.clone();
                    structure_tensor_into(&img, w, b, &mut into).unwrap();
                    let h = harris_response(&img, &p, b).unwrap();
                    let mut h_into = Image::zeros(rows, cols);
                    harris_response_into(&img, &p, b, &mut h_into).unwrap();
                    let s = shi_tomasi_response(&img, w, b).unwrap();
                    [m.a, m.b, m.c, into.a, into.b, into.c, h, h_into, s]
                };
                crate::harris::FORCE_ONE_ROW.with(|f| f.set(true));
                let one = run();
                crate::harris::FORCE_ONE_ROW.with(|f| f.set(false));
                let blocks = run();
                for (k, (o, g)) in one.iter().zip(&blocks).enumerate() {
                    let same = o.data().iter().zip(g.data()).all(|(p, q)| p.to_bits() == q.to_bits());
                    assert!(
                        same && o.data().len() == g.data().len(),
                        "output {k}, {w:?} on {rows}x{cols}, {b:?}"
                    );
                }
            }
        }
    }
}

/// An image so wide that the ring for blocks of rows would exceed `MAX_RING_VALUES`, but
/// the ring for rows one at a time would not, is filtered one row at a time (found in
/// review: blocks made such images an error they were not before).
#[test]
fn rows_too_wide_for_blocks_go_one_by_one() {
    // (1 + BLOCK − 1) · 3 · cols + 16 > 2²⁸ ≥ 1 · 3 · cols + 16
    let cols = (vesta_conv::MAX_RING_VALUES - 16) / (3 * crate::harris::BLOCK) + 1;
    let img = Image::from_fn(1, cols, |_, c| if c == cols / 2 { 1.0 } else { 0.0 });
    let p = HarrisParams::default().with_window(Window::Box { side: 1 });
    let r = harris_response(&img, &p, Border::Replicate).unwrap();
    // a lone bright pixel: its own gradient is 0 (Sobel skips the centre), its
    // neighbours' is not; for one row ∇v = 0, so the response is −k·(∇h²)²
    assert_eq!(r[(0, cols / 2)], 0.0);
    assert!(r[(0, cols / 2 + 1)] < 0.0 && r[(0, 0)] == 0.0);
}

#[test]
fn flat_images_of_any_finite_level_have_no_gradient() {
    // found in review: ∇h summed 2b + a + c before subtracting, inf − inf = NaN near f32::MAX
    for level in [1.0f32, 1e30, 3e38, -f32::MAX] {
        let img = Image::filled(9, 40, level);
        let g = gradients(&img, Border::Replicate).unwrap();
        assert!(g.h.data().iter().chain(g.v.data()).all(|&v| v == 0.0), "level {level}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// ∇h and ∇v are one stencil on transposed neighbourhoods: transposing the image
    /// swaps them, bit for bit, under every border.
    #[test]
    fn transposing_swaps_the_gradients(
        (rows, cols, data) in (1usize..20, 1usize..90).prop_flat_map(|(r, c)| (Just(r), Just(c), proptest::collection::vec(-1.0f32..1.0, r * c))),
        b in 0usize..6,
    ) {
        let border = [Border::Zero, Border::Constant(0.25), Border::Replicate, Border::Reflect, Border::Reflect101, Border::Wrap][b];
        let img = Image::new(rows, cols, data).unwrap();
        let t = Image::from_fn(cols, rows, |x, y| img[(y, x)]);
        let (g, gt) = (gradients(&img, border).unwrap(), gradients(&t, border).unwrap());
        let swap = |m: &Image| Image::from_fn(rows, cols, |x, y| m[(y, x)]);
        prop_assert_eq!(swap(&gt.v), g.h);
        prop_assert_eq!(swap(&gt.h), g.v);
    }

    /// The fused magnitude agrees with the two convolutions on any image, within the
    /// rounding of a 6-term sum per gradient.
    #[test]
    fn fused_magnitude_matches_convolutions(
        (rows, cols, data) in (1usize..20, 1usize..90).prop_flat_map(|(r, c)| (Just(r), Just(c), proptest::collection::vec(-1.0f32..1.0, r * c))),
        b in 0usize..4,
    ) {
        let border = [Border::Zero, Border::Reflect, Border::Reflect101, Border::Wrap][b];
        let img = Image::new(rows, cols, data).unwrap();
        let m = gradient_magnitude(&img, border).unwrap();
        let h = convolve(&img, &kernels::sobel_h(), border).unwrap();
        let v = convolve(&img, &kernels::sobel_v(), border).unwrap();
        for p in 0..m.data().len() {
            let want = f64::from(h.data()[p]).hypot(f64::from(v.data()[p]));
            prop_assert!((f64::from(m.data()[p]) - want).abs() <= 16.0 * f64::from(f32::EPSILON) * 8.0);
        }
    }

    /// Harris is invariant to adding a constant and scales as the 4th power of contrast.
    #[test]
    fn harris_offset_and_scale(seed in any::<u64>(), offset in -1.0f32..1.0) {
        let img = noisy(&checkerboard(3, 6), 0.1, seed);
        let h = HarrisParams::default();
        let r = harris_response(&img, &h, Border::Reflect).unwrap();
        let shifted = Image::from_fn(18, 18, |x, y| img[(x, y)] + offset);
        let doubled = Image::from_fn(18, 18, |x, y| 2.0 * img[(x, y)]);
        let rs = harris_response(&shifted, &h, Border::Reflect).unwrap();
        let rd = harris_response(&doubled, &h, Border::Reflect).unwrap();
        let scale = r.data().iter().fold(0.0f32, |a, v| a.max(v.abs()));
        for p in 0..r.data().len() {
            prop_assert!((rs.data()[p] - r.data()[p]).abs() <= 1e-3 * scale);
            prop_assert!((rd.data()[p] - 16.0 * r.data()[p]).abs() <= 16.0 * 1e-5 * scale);
        }
    }
}

/// A checkerboard of `s`-pixel squares rotated by `theta` about the image centre,
/// rendered by averaging 8x8 samples per pixel (pixel `(r, c)` covers
/// `[r − ½, r + ½] × [c − ½, c + ½]`), values 0.2 and 0.8; with its inner corners, the
/// grid points `(k·s, l·s)` of the board mapped into the image, that lie at least
/// `inset` pixels inside it.
fn rotated_board(size: usize, s: f64, theta: f64, inset: f64) -> (Image, Vec<(f32, f32)>) {
    let (sin, cos) = theta.sin_cos();
    let centre = (size as f64 - 1.0) / 2.0;
    let value = |r: f64, c: f64| {
        // board coordinates: the inverse rotation of the offset from the centre
        let (u, v) = (cos * (r - centre) + sin * (c - centre), -sin * (r - centre) + cos * (c - centre));
        if ((u / s).floor() + (v / s).floor()).rem_euclid(2.0) == 0.0 { 0.8 } else { 0.2 }
    };
    let n: u32 = 8;
    let img = Image::from_fn(size, size, |r, c| {
        let mut sum = 0.0;
        for a in 0..n {
            for b in 0..n {
                let (dr, dc) =
                    ((f64::from(a) + 0.5) / f64::from(n) - 0.5, (f64::from(b) + 0.5) / f64::from(n) - 0.5);
                sum += value(r as f64 + dr, c as f64 + dc);
            }
        }
        (sum / f64::from(n * n)) as f32
    });
    let mut corners = Vec::new();
    let k_max = (size as f64 / s).ceil() as i64 + 1;
    for k in -k_max..=k_max {
        for l in -k_max..=k_max {
            let (u, v) = (k as f64 * s, l as f64 * s);
            let (r, c) = (centre + cos * u - sin * v, centre + sin * u + cos * v);
            let inside = |p: f64| p >= inset && p <= size as f64 - 1.0 - inset;
            if inside(r) && inside(c) {
                corners.push((r as f32, c as f32));
            }
        }
    }
    (img, corners)
}

#[test]
fn defaults_find_blurred_noisy_rotated_corners_to_a_tenth_of_a_pixel() {
    // 16 px squares at 20°, a blur of σ = 1, noise of σ = 0.01 (1.7 % of the 0.6
    // contrast), and nothing but the defaults
    let (sharp, want) = rotated_board(160, 16.0, 20f64.to_radians(), 12.0);
    assert!(want.len() >= 50, "{} corners in the test image", want.len());
    let blurred = smooth(&sharp, Smoothing::Gaussian { sigma: 1.0 }, Border::Replicate).unwrap();
    let img = noisy(&blurred, 0.01, 2024);
    let found = detect_corners(&img, &CornerParams::default(), Border::default()).unwrap();
    let mut errors: Vec<f32> = want
        .iter()
        .filter_map(|&(r, c)| found.iter().map(|k| (k.row - r).hypot(k.col - c)).min_by(f32::total_cmp))
        .filter(|&d| d < 2.0)
        .collect();
    assert_eq!(errors.len(), want.len(), "every inner corner is found");
    errors.sort_by(f32::total_cmp);
    let median = errors[errors.len() / 2];
    eprintln!("defaults on the rotated board: median {median} px, worst {}", errors[errors.len() - 1]);
    assert!(median < 0.1, "median error {median} px (worst {})", errors[errors.len() - 1]);
    // the old default, a parabola through the response, is nowhere near: this test can fail
    let parabola = CornerParams::default().with_refinement(Refinement::Parabola);
    let found = detect_corners(&img, &parabola, Border::default()).unwrap();
    let mut old: Vec<f32> = want
        .iter()
        .filter_map(|&(r, c)| found.iter().map(|k| (k.row - r).hypot(k.col - c)).min_by(f32::total_cmp))
        .collect();
    old.sort_by(f32::total_cmp);
    assert!(old[old.len() / 2] > 0.3, "parabola median {}", old[old.len() / 2]);
}

#[test]
fn the_default_margin_keeps_the_frame_out() {
    // a bright image under zero padding: its frame is an edge and its four image
    // corners are Harris corners of the zero-extended plane
    let img = Image::filled(40, 50, 0.8);
    let with_frame = detect_corners(&img, &CornerParams::default().with_margin(0), Border::Zero).unwrap();
    assert_eq!(with_frame.len(), 4, "{with_frame:?}");
    assert!(detect_corners(&img, &CornerParams::default(), Border::Zero).unwrap().is_empty());
}

#[test]
fn edge_points_are_col_row_points() {
    let g = Image::from_fn(6, 7, |r, c| (r * 7 + c) as f32);
    // the top 3 of 42 values (39, 40, 41: row 5, columns 4..7) lie above the 39/42 quantile
    let top = edge_points(g.view(), EdgeThreshold::Quantile(39.0 / 42.0), 0).unwrap();
    assert_eq!(top, vec![glam::DVec2::new(4.0, 5.0), glam::DVec2::new(5.0, 5.0), glam::DVec2::new(6.0, 5.0)]);
    assert_eq!(
        edge_points(g.view(), EdgeThreshold::Absolute(41.0), 0).unwrap(),
        vec![glam::DVec2::new(6.0, 5.0)]
    );
    // the margin drops the outer ring
    assert!(
        edge_points(g.view(), EdgeThreshold::Absolute(0.0), 1)
            .unwrap()
            .iter()
            .all(|p| p.x >= 1.0 && p.y <= 4.0)
    );
    assert_eq!(edge_points(g.view(), EdgeThreshold::Quantile(0.0), 0).unwrap().len(), 41);
    for bad in
        [EdgeThreshold::Quantile(1.5), EdgeThreshold::Quantile(f64::NAN), EdgeThreshold::Absolute(-1.0)]
    {
        assert!(matches!(edge_points(g.view(), bad, 0), Err(FeaturesError::InvalidParameter { .. })));
    }
    // a corner is the same point
    let k = Corner { row: 5.0, col: 6.0, response: 1.0 };
    assert_eq!(k.to_point(), glam::DVec2::new(6.0, 5.0));
}

#[test]
fn refinement_needs_a_response_of_the_image_shape() {
    let img = Image::filled(6, 6, 0.5);
    let corners = [Corner { row: 2.0, col: 2.0, response: 1.0 }];
    let e = refine_corners(&img, Image::zeros(6, 5).view(), &corners, Refinement::Parabola, Border::Zero);
    assert!(matches!(e, Err(FeaturesError::ShapeMismatch { what: "response", got_cols: 5, .. })));
    // an empty image is an error, not a panic, whatever the refinement
    let empty = Image::zeros(0, 0);
    for r in [Refinement::Parabola, Refinement::Quadratic, Refinement::None, Refinement::default()] {
        let e = refine_corners(&empty, empty.view(), &corners, r, Border::Zero);
        assert!(matches!(e, Err(FeaturesError::Conv(ConvError::EmptyImage { .. }))), "{r:?}");
    }
    let e = refine_corners(&img, img.view(), &corners, Refinement::Gradient { radius: 0 }, Border::Zero);
    assert!(matches!(e, Err(FeaturesError::InvalidParameter { name: "refinement radius", .. })));
    // a corner refined with None keeps its position
    assert_eq!(refine_corners(&img, img.view(), &corners, Refinement::None, Border::Zero).unwrap(), corners);
}
